"""The fuzz's strategies (tests/fuzz.py): each makes one case, a command line and the paths it may write.

- ``scenario``: a shipped scenario's text mutated (values, lines, keys, bytes) and random ``--set``
  changes, for ``validate`` or ``run`` (issue 11's strategy);
- ``tags``: scenario values with YAML tags, fitting or not (``!!float 100 lb``, ``!!binary``, ``!!set``);
- ``names``: comparison files whose case names escape their folder, and ``--out`` names that are
  too long, hidden, ``..``, a file, a user's folder, a copy of a result, a look-alike of one;
- ``fmu_dir``: ``--fmu-dir`` that is a user's folder of FMUs, ``/``, ``/proc``, a file, below a
  file, a folder of corrupt FMUs, an empty or missing folder, for ``list``, ``validate`` and ``run``;
- ``identify``, ``line_study``, ``tune``: the analyses' numeric options with values from
  :data:`NUMBERS` (non-finite, huge, tiny, negative, malformed);
- ``sweep``: malformed and duplicate ``--grid`` axes, ``--workers`` counts, and ``--scheduler``
  addresses (malformed, refused, a server that is not a Dask scheduler).
"""

from __future__ import annotations

import random
import re
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ["step_response.yaml", "pulse_test.yaml", "pid_velocity.yaml", "vss_position.yaml", "lumped_lines.yaml",
             "rig_position_table_vii.yaml", "pid_position.yaml"]
MAX_STEPS = 1500
"""Runs are capped here (``--set max_steps``), so that a case that runs stays short."""
VALUES = [
    "0", "-1", "1", "2", "4", "7", "100000000", "-5", "3.5", "1e300", "-1e-300", "1.0e+300", "1.0e-300", ".nan",
    ".inf", "-.inf", "1e6 s", "1 s", "20 ms", "57 us", "1 ns", "1 ms", "0.5 us", "10 in", "100 in", "-10 in", "0 in",
    "10 psi", "500 psi", "1e300 psi", "-500 psi", "5 mA", "1e300 mA", "-20 mA", "0.5 in^3", "0.5 (in^3", "0.5 in^3)",
    "__import__('os') in", "10**400 in", "9**9**9 in", "1e15 m", "1e-15 kg", "100 lb", "1e-12 m", "2 kHz", "3 m/s",
    "12.98 mA/(in/s)", "6.25 mA/in", "1 furlong", "10 furlongz", "'10 in'", "''", "\"\"", "' '", "[1, 2]", "{a: 1}",
    "[[[[[[[]]]]]]]", "*nope", "&x 3", "!!python/object/apply:os.system ['true']", "!!binary aGVsbG8=", "null",
    "~", "yes", "no", "true", "auto", "steady", "unsteady", "none", "zielke", "trikha", "step", "sine", "trapezoid",
    "ramp", "constant", "incremental", "positional", "error", "measurement", "\"\\x00\"", "é", "∞ in", "x" * 3000,
    "2024-01-01", "0x1F", "0o17", "1_000", "+5", "5e", "e5", "1e", ".", "-", "%", "@", "`", "|", ">",
    "-1e15 Pa", "1e15", "1e9 Pa", "-101325 Pa", "-2 bar",
]
PLAUSIBLE = ["5 mA", "10 mA", "-10 mA", "20 mA", "20 in", "100 in", "200 in", "0.125 in", "1 in", "1", "2", "8",
             "16", "0", "unsteady", "none", "steady", "trikha", "sine", "ramp", "trapezoid", "step", "200 psi",
             "1000 psi", "50 kg", "1 kg", "0.2", "0.01", "1 ms", "0.1 ms", "26 ms", "2 in^3", "0.01 s", "10 ms",
             "positional", "error", "3", "0.5 mm/s", "1e-9 m3/(s*Pa)"]
"""Values a user might well set: most of them run."""
KEYS = ["length", "diameter", "sections", "friction", "weighting", "time_step", "thesis_grid_step", "initial_pressure",
        "amplitude", "kind", "offset", "period", "start_time", "supply_pressure", "port_volume_A", "mass",
        "friction_coefficient", "chamber_volume_A", "stroke", "Kp", "Ki", "Kd", "sample_time", "saturation", "form",
        "order", "c1", "noise_std", "noise_seed", "volume", "pressure", "flow", "bulk_modulus", "nope"]
TOP_KEYS = ["stop_time", "start_time", "step", "output_interval", "max_steps", "description", "record"]
TAGS = ["!!float", "!!int", "!!str", "!!bool", "!!null", "!!binary", "!!timestamp", "!!set", "!!omap", "!!seq", "!!map",
        "!!python/tuple", "!mine", "!!merge", "!<tag:yaml.org,2002:float>", "!!pairs"]
NUMBERS = ["0", "-1", "1", "2", "1e-320", "1e-300", "1e-12", "1e-6", "0.5", "3", "20", "100", "1e6", "1e12", "1e15",
           "1e308", "inf", "-inf", "nan", "NaN", "1e400", "-0", "", " ", "abc", "1,2", "0x10", "1_0"]
UNITS = {"s": ["s", "ms", "us", "ns", "ps", "min", "h", "Hz", "m"], "Hz": ["Hz", "kHz", "MHz", "GHz", "1/s", "s"],
         "m": ["m", "in", "mm", "um", "km", "nm", "s"], "A": ["A", "mA", "uA", "kA", "V"]}
NAMES = ["..", ".", "a/b", "../x", "/abs", "a\\b", "tab\there", "nl\nx", "\x00", ".hidden", "x" * 201, "é" * 120,
         " .. ", "*..*", "ok", "open loop", "PID", "-", "--", "a" * 150, "con", "nul", "case.yaml"]
ADDRESSES = ["bogus", "tcp://", "tcp://127.0.0.1", "tcp://127.0.0.1:1", "tcp://127.0.0.1:99999", "tcp://[::1]:1",
             "inproc://x", "tls://127.0.0.1:1", "ws://127.0.0.1:1", "http://127.0.0.1:1", "tcp://256.1.1.1:8786",
             "tcp://nonexistent.invalid:8786", "127.0.0.1:1", "", " ", "tcp://127.0.0.1:-5", "FAKE", "FAKE", "FAKE"]
"""Dask addresses; FAKE is a local TCP server that answers with text (not a Dask scheduler)."""


@dataclass
class Case:
    """One command line, the strategy that made it, and the paths it may write (else: nothing)."""

    strategy: str
    args: list[str]
    outputs: list[str] = field(default_factory=list)
    """Paths relative to the case's folder that the command may write: a result folder or an export."""
    data: bytes = b""
    """The mutated scenario, for the report."""


def instances(text: str) -> list[str]:
    found = re.findall(r"^  (\w+):", text, flags=re.M)
    return found or ["valve"]


def short_text(name: str) -> str:
    text = (ROOT / "scenarios" / name).read_text()
    return re.sub(r"^stop_time: .*$", "stop_time: 20 ms", text, flags=re.M)


def mutate(rng: random.Random, text: str) -> bytes:
    """One to three random edits of a scenario's text."""
    lines = text.split("\n")
    for _ in range(rng.randint(1, 3)):
        kind = rng.random()
        k = rng.randrange(len(lines)) if lines else 0
        if kind < 0.45 and lines:
            candidates = [i for i, line in enumerate(lines) if re.match(r"^\s*[-\w.]+:\s*\S", line)]
            if candidates:
                i = rng.choice(candidates)
                head = re.match(r"^(\s*[-\w.]+:\s*)", lines[i]).group(1)
                lines[i] = head + rng.choice(VALUES)
        elif kind < 0.52 and lines:
            del lines[k]
        elif kind < 0.58 and lines:
            lines.insert(k, lines[k])
        elif kind < 0.63 and len(lines) > 1:
            j = rng.randrange(len(lines))
            lines[k], lines[j] = lines[j], lines[k]
        elif kind < 0.70 and lines:
            lines[k] = " " * rng.randint(0, 3) + lines[k].lstrip() if rng.random() < 0.5 else "  " + lines[k]
        elif kind < 0.76 and lines:
            m = re.match(r"^(\s*)(\w{3,})(:.*)$", lines[k])
            if m:
                key = list(m.group(2))
                a = rng.randrange(len(key) - 1)
                key[a], key[a + 1] = key[a + 1], key[a]
                lines[k] = m.group(1) + "".join(key) + m.group(3)
        elif kind < 0.82 and lines:
            m = re.search(r"\[(\w+\.\w+(?:\.\w+)?), (\w+\.\w+(?:\.\w+)?)\]", lines[k])
            if m:
                ref = rng.choice(["valve.A", "valve.B", "valve.i", "line_a.a", "line_a.b", "cylinder.A", "signal.y",
                                  "cylinder.v", "nothing.x", "valve.A.p", m.group(1)])
                lines[k] = lines[k].replace(m.group(2), ref, 1)
        elif kind < 0.88:
            lines.insert(k, rng.choice(["x: 1", "components: {}", "- [a.b, c.d]", "record: 5", "record: []",
                                        "plant: {numerator: [1], denominator: [1, 2]}", "output_interval: 1 ms",
                                        "max_steps: 10", "description: " + "y" * rng.choice([10, 2500]), "&a b: *a",
                                        "? [1, 2]\n: 3"]))
        elif kind < 0.93:
            cut = rng.randrange(max(1, len("\n".join(lines))))
            return "\n".join(lines)[:cut].encode()
        else:
            data = "\n".join(lines).encode()
            at = rng.randrange(len(data) + 1)
            junk = rng.choice([b"\xff\xfe", b"\xe9", b"\x00", b"\xef\xbb\xbf", b"\t", b"\r", b"\x1b[31m", b"\xc3"])
            return data[:at] + junk + data[at:]
    return "\n".join(lines).encode()


def overrides(rng: random.Random, text: str) -> list[str]:
    found = []
    for _ in range(rng.choice([0, 0, 1, 1, 2, 3])):
        value = rng.choice(PLAUSIBLE if rng.random() < 0.5 else VALUES)
        if rng.random() < 0.2:
            found.append(f"{rng.choice(TOP_KEYS)}={value}")
        else:
            found.append(f"{rng.choice(instances(text))}.{rng.choice(KEYS)}={value}")
    if rng.random() < 0.05:
        found.append(rng.choice(["nonsense", "a.b.c=1", "=5", "valve.=1", ".x=1", "line_a.length="]))
    return found


def sets(args: list[str]) -> list[str]:
    return [a for s in args for a in ("--set", s)]


def run_or_validate(rng: random.Random, strategy: str, path: str, text: str, data: bytes = b"") -> Case:
    extra = sets(overrides(rng, text))
    if rng.random() < 0.4:
        return Case(strategy, ["run", path, *extra, "--set", f"max_steps={MAX_STEPS}", "--out", "out"], ["out"], data)
    return Case(strategy, ["validate", path, *extra], [], data)


def scenario_case(rng: random.Random, folder: Path) -> Case:
    text = short_text(rng.choice(SCENARIOS))
    data = mutate(rng, text) if rng.random() < 0.7 else text.encode()  # else only --set changes
    (folder / "case.yaml").write_bytes(data)
    return run_or_validate(rng, "scenario", "case.yaml", text, data)


def tags_case(rng: random.Random, folder: Path) -> Case:
    text = short_text(rng.choice(SCENARIOS))
    lines = text.split("\n")
    candidates = [i for i, line in enumerate(lines) if re.match(r"^\s*[-\w.]+:\s*[^\s{\[#]", line)]
    for _ in range(rng.randint(1, 2)):
        i = rng.choice(candidates)
        head, value = re.match(r"^(\s*[-\w.]+:\s*)(.*)$", lines[i]).groups()
        lines[i] = f"{head}{rng.choice(TAGS)} {value if rng.random() < 0.7 else rng.choice(VALUES)}"
    data = "\n".join(lines).encode()
    (folder / "case.yaml").write_bytes(data)
    return run_or_validate(rng, "tags", "case.yaml", text, data)


def out_name(rng: random.Random) -> tuple[str, list[str]]:
    """An ``--out`` and what the command may write: a fresh name, or one of the sandbox's places."""
    choice = rng.choice(["fresh", "fresh", "long", "hidden", "dots", "file", "users", "copy", "look-alike",
                         "marker", "nested", "parent", "leftover"])
    named = {"long": "o" * rng.choice([200, 240, 250, 300]), "hidden": ".out", "dots": rng.choice(["..", "."]),
             "file": "home/notes.txt", "users": "home/myfmus", "copy": "home/earlier-copy",
             "look-alike": "home/look-alike", "marker": "home/marker", "nested": "out/a/b",
             "parent": "home", "leftover": "home/.x.incomplete-4194999"}
    path = named.get(choice, "out")
    return path, ([path] if choice in ("fresh", "long", "hidden", "nested") else [])


def names_case(rng: random.Random, folder: Path) -> Case:
    out, outputs = out_name(rng)
    if rng.random() < 0.5:
        labels = [rng.choice(NAMES) for _ in range(rng.randint(1, 3))]
        body = "".join(f"  {json_text(label)}: {{scenario: s.yaml, set: {{stop_time: 2 ms}}}}\n" for label in labels)
        (folder / "c.yaml").write_text(f"variable: cylinder.v\nreference: 1 in/s\ncases:\n{body}", encoding="utf-8")
        return Case("names", ["compare", "c.yaml", "--out", out], outputs)
    command = rng.choice(["run", "identify", "line-study", "vss-check"])
    args = {"run": ["run", "s.yaml"], "identify": ["identify", "s.yaml"],
            "line-study": ["line-study", "--stop-time", "2 ms"],
            "vss-check": ["vss-check", str(ROOT / "scenarios" / "vss_position.yaml"), "--plant", "1.45e6/1,35,4.69e5",
                          "--set", "stop_time=2 ms"]}[command]
    return Case("names", [*args, "--out", out], outputs)


def json_text(label: str) -> str:
    import json

    return json.dumps(label)


def fmu_dir_case(rng: random.Random, folder: Path) -> Case:
    target = rng.choice(["home/myfmus", "home/corrupt", "home/empty", "newfmus", "home/notes.txt",
                         "home/notes.txt/x", "/", "/proc", "/sys/servo-line-x", "/dev", "home"])
    command = rng.choice(["list", "validate", "run", "identify", "export-ssp"])
    args = {"list": ["list"], "validate": ["validate", "s.yaml"], "run": ["run", "s.yaml", "--out", "out"],
            "identify": ["identify", "s.yaml", "--out", "out"], "export-ssp": ["export-ssp", "s.yaml", "-o", "x.ssp"]}
    return Case("fmu_dir", [*args[command], "--fmu-dir", target], ["out", "x.ssp", "newfmus"])


def number(rng: random.Random, unit: str | None) -> str:
    value = rng.choice(NUMBERS)
    if unit is None or rng.random() < 0.1:
        return value
    return f"{value} {rng.choice(UNITS[unit])}".strip() if value.strip() else value


GOOD = {"--fmax": ["500 Hz", "2 kHz"], "--estimation-step": ["1 ms", "0.5 ms"], "--estimation-start": ["0 s", "1 ms"],
        "--current": ["5 mA", "10 mA"], "--p0": ["1e6", "1e4"], "--band-db": ["20", "10"],
        "--length": ["100 in", "20 in"], "--diameter": ["0.25 in"], "--fdm-step": ["0.1 ms", "0.5 ms"],
        "--stop-time": ["5 ms", "20 ms"], "--sections": ["8", "4"], "--fdm-sections": ["4", "8"],
        "--ftol": ["0.1"], "--max-evaluations": ["2", "3"], "--step-current": ["5 mA"], "--workers": ["1"]}
"""Values of the analyses' options that work, so that some cases run to the end."""


def options(rng: random.Random, table: dict[str, str | None], count: int) -> list[str]:
    chosen = rng.sample(sorted(table), k=min(count, len(table)))
    return [f"{option}={rng.choice(GOOD[option]) if rng.random() < 0.4 else number(rng, table[option])}"
            for option in chosen]


def identify_case(rng: random.Random, folder: Path) -> Case:
    table = {"--fmax": "Hz", "--estimation-step": "s", "--estimation-start": "s", "--current": "A", "--p0": None,
             "--band-db": None}
    args = ["identify", "s.yaml", *options(rng, table, rng.randint(1, 3)), "--out", "out"]
    if rng.random() < 0.3:
        args.append(f"--initial={','.join(rng.choice(NUMBERS) for _ in range(rng.choice([2, 3, 3, 4])))}")
    if rng.random() < 0.2:
        args += [rng.choice(["--input", "--output"]), rng.choice(["valve.i", "cylinder.v", "cylinder.x", "valve.A.p",
                                                                    "nothing.x", "cylinder", "signal.y", ""])]
    return Case("identify", args, ["out"])


def line_study_case(rng: random.Random, folder: Path) -> Case:
    table = {"--length": "m", "--diameter": "m", "--fdm-step": "s", "--stop-time": "s", "--sections": None,
             "--fdm-sections": None}
    args = ["line-study", *options(rng, table, rng.randint(1, 3))]
    if not any(a.startswith("--stop-time") for a in args):
        args.append("--stop-time=5 ms")
    return Case("line_study", [*args, "--out", "out"], ["out"])


def tune_case(rng: random.Random, folder: Path) -> Case:
    table = {"--ftol": None, "--max-evaluations": None, "--step-current": "A", "--workers": None}
    args = ["tune", str(ROOT / "scenarios" / "pid_velocity.yaml"), "--method", rng.choice(["powell", "ziegler-nichols"]),
            *options(rng, table, rng.randint(1, 2)), "--set", "stop_time=2 ms", "--out", "out"]
    if rng.random() < 0.3:
        args.append(f"--start={','.join(rng.choice(NUMBERS) for _ in range(3))}")
    return Case("tune", args, ["out"])


def sweep_case(rng: random.Random, folder: Path, fake: str) -> Case:
    grids = []
    for _ in range(rng.randint(1, 2)):
        names = rng.choice(["signal.amplitude", "line_a.length", "line_a.length,line_b.length", "signal.amplitude,"
                            "signal.amplitude", "line_a.nope", "", "signal.amplitude "])
        values = rng.choice(["4 mA,5 mA", "5 mA,,10 mA", "5 mA,", ",", "", "1 microgram", "10 in,20 in",
                             ",".join(["1 mA"] * 3), "nan mA,1 mA", "inf in"])
        grids += ["--grid", f"{names}={values}"]
    how = rng.random()
    if how < 0.5:
        address = rng.choice(ADDRESSES)
        grids += ["--scheduler", fake if address == "FAKE" else address]
    else:
        grids += ["--workers", rng.choice(["0", "-1", "500", "100000", "1", "1", "abc"])]
    return Case("sweep", ["sweep", "s.yaml", *grids, "--set", "stop_time=2 ms", "--out", "out"], ["out"])


STRATEGIES = {"scenario": 0.34, "tags": 0.1, "names": 0.12, "fmu_dir": 0.1, "identify": 0.1, "line_study": 0.08,
              "tune": 0.04, "sweep": 0.12}
"""Each strategy's share of the cases."""


def make(rng: random.Random, folder: Path, fake: str) -> Case:
    """One case in the sandbox ``folder`` (its cwd); ``fake`` is the address of a server that is not Dask."""
    strategy = rng.choices(list(STRATEGIES), weights=list(STRATEGIES.values()))[0]
    if strategy == "sweep":
        return sweep_case(rng, folder, fake)
    return {"scenario": scenario_case, "tags": tags_case, "names": names_case, "fmu_dir": fmu_dir_case,
            "identify": identify_case, "line_study": line_study_case, "tune": tune_case}[strategy](rng, folder)
