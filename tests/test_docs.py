"""Every command the README and docs/ show runs as it stands; the component pages' variable
tables are those ``fmus/_documentation.py`` generates; every link of the pages leads somewhere.

In the suite each command of a ```` ```sh ```` block (continued lines joined; one line may hold
several commands joined by ``&&``, ``;`` or ``|``) is checked cheaply:

- its program exists: ``orchestrate``, ``python -m MODULE``, ``python FILE.py`` of this
  repository, or a tool on the PATH (a host of the shared folder, or one an earlier command of
  the same page builds);
- its arguments parse (``orchestrator.cli.parser()`` for ``orchestrate``; the module's own
  ``main(argv)`` up to its ``parse_args`` for ``python -m ...`` and ``python FILE.py``), and
  ``python -c`` code compiles;
- every file or scenario it names exists, or an earlier command of the same page writes it
  (``vss-check --model`` reads what ``identify`` wrote);
- a command that reads a scenario (a sweep file's, a comparison's cases') passes
  ``orchestrate validate`` with the same ``--set`` values;
- it writes only into ``results/`` or ``/tmp`` (a build into ``build/``, the tables into
  ``docs/components``).

By hand, every command runs literally, block by block (one shell per block), in a scratch copy
of the repository beside the shared folder, and the exit code and wall time of each are reported:

    python tests/test_docs.py --run-all [--timeout SECONDS] [--keep]

It skips the installation (``python3 -m venv``, ``. .venv/bin/activate``, ``pip install``) and
the whole suite (``python -m pytest`` without a file), which ``.ci/run`` runs; the scratch copy
uses this Python and its installed packages.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import importlib
import importlib.util
import io
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

if __name__ == "__main__":
    sys.path[:0] = [str(Path(__file__).resolve().parent), str(Path(__file__).resolve().parents[1])]

import pytest  # noqa: E402

from conftest import ROOT, SHARED, not_shared  # noqa: E402

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
FENCE = re.compile(r"^(?P<indent>[ \t]*)```sh[ \t]*\n(?P<body>.*?)^(?P=indent)```[ \t]*$", re.MULTILINE | re.DOTALL)
SUBSTITUTION = "__SUBSTITUTION__"
"""What stands for a ``$(...)`` in a command's words (its command is checked on its own)."""
SETUP = (("python3", "-m", "venv"), (".",), ("source",), ("pip", "install"), ("python", "-m", "pip"))
"""Commands that install, not run, the project: checked for nothing but their program."""
EXTERNAL = {"cc", "gcc", "unzip", "mkdir", "printf", "env", "objdump", "ldd", "dask", "pip", "python3"}
"""Programs the pages may use that are not this repository's (each must be on the PATH)."""
BUILTINS = {".", "source", "cd", "export"}
DEFAULT_OUT = {"run": "", "identify": "-identify", "sweep": "-sweep", "tune": "-tune", "vss-check": "-vss"}
"""The suffix of each command's default result folder, ``results/<scenario name><suffix>``
(``orchestrator/commands``; ``compare``: ``results/<file name>``, ``line-study``: ``results/line-study``)."""
WRITE_OPTIONS = {"-o", "-d", "--output-file", "--resultFile", "--out"}
"""Options of the other programs whose value is a file or folder they write."""


@dataclass(frozen=True)
class Command:
    """One command of a page: its line, its text as shown, and its simple commands' words."""

    page: Path
    line: int
    block: int
    text: str
    parts: tuple[tuple[str, ...], ...]
    raw_parts: tuple[str, ...]
    substitutions: tuple[str, ...] = ()

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


# --- reading the pages ------------------------------------------------------------------------
def shell_split(text: str) -> tuple[list[str], list[str]]:
    """``text`` cut at ``&&``, ``||``, ``;`` and ``|`` outside quotes and ``$(...)``, a comment
    dropped; and the commands inside ``$(...)``, each replaced by :data:`SUBSTITUTION`."""
    parts, substitutions, buf, quote, i = [], [], "", None, 0
    while i < len(text):
        ch = text[i]
        if quote:
            buf += ch
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote, buf = ch, buf + ch
        elif text.startswith("$(", i):
            end = _closing(text, i + 2)
            substitutions.append(text[i + 2:end])
            buf, i = buf + SUBSTITUTION, end + 1
            continue
        elif ch == "#" and (not buf or buf[-1].isspace()):
            break
        elif text.startswith("&&", i) or text.startswith("||", i):
            parts, buf, i = parts + [buf], "", i + 2
            continue
        elif ch in ";|":
            parts, buf = parts + [buf], ""
        else:
            buf += ch
        i += 1
    return [p.strip() for p in parts + [buf] if p.strip()], substitutions


def _closing(text: str, start: int) -> int:
    """The index of the ``)`` that closes the ``$(`` before ``start``."""
    depth, quote = 1, None
    for j in range(start, len(text)):
        ch = text[j]
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
            if depth == 0:
                return j
    raise ValueError(f"no ')' closes the '$(' in {text!r}")


def page_commands(page: Path) -> list[Command]:
    """Every command of the ```sh blocks of ``page``, in order."""
    text = page.read_text(encoding="utf-8")
    found = []
    for block, fence in enumerate(FENCE.finditer(text)):
        first = text.count("\n", 0, fence.start("body")) + 1
        lines = fence.group("body").splitlines()
        k = 0
        while k < len(lines):
            start, joined = k, lines[k][len(fence.group("indent")):]
            while joined.endswith("\\") and k + 1 < len(lines):
                k += 1
                joined = joined[:-1] + " " + lines[k].strip()
            k += 1
            command = make_command(page, first + start, block, joined)
            if command is not None:
                found.append(command)
    return found


def make_command(page: Path, line: int, block: int, text: str) -> Command | None:
    """The command of one shell line (continued lines joined), None if it has none."""
    raw, substitutions = shell_split(text)
    if not raw:
        return None
    return Command(page, line, block, text.strip(), tuple(tuple(shlex.split(p)) for p in raw), tuple(raw),
                   tuple(substitutions))


def commands() -> list[Command]:
    return [c for page in PAGES for c in page_commands(page)]


COMMANDS = commands()


# --- what a command runs, reads and writes -----------------------------------------------------
def words_of(part: tuple[str, ...]) -> tuple[list[str], list[str]]:
    """A simple command's words without its assignments, ``env`` and redirections; and the files
    its redirections write."""
    words, redirected, skip = [], [], False
    for k, word in enumerate(part):
        if skip:
            skip = False
        elif word in (">", ">>", "2>", "&>", "<"):
            skip = True
            if word != "<" and k + 1 < len(part):
                redirected.append(part[k + 1])
        elif re.fullmatch(r"\d?>&\d", word):
            continue
        else:
            words.append(word)
    while words and (re.match(r"^[A-Za-z_]\w*=", words[0]) or words[0] == "env"):
        words.pop(0)
        while words and words[0].startswith("-") and len(words) > 1:  # env's options
            words.pop(0)
    return words, redirected


def is_setup(words: list[str]) -> bool:
    return any(tuple(words[:len(s)]) == s for s in SETUP)


def is_whole_suite(words: list[str]) -> bool:
    return words[:3] == ["python", "-m", "pytest"] and not any(w.startswith("tests/") for w in words[3:])


@functools.lru_cache(maxsize=1)
def cli_parser() -> argparse.ArgumentParser:
    from orchestrator import cli

    return cli.parser()


def orchestrate_args(words: list[str]):
    """``orchestrate``'s arguments parsed by the CLI's own parser (AssertionError if they fail)."""
    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            return cli_parser().parse_args(words[1:])
    except SystemExit:
        raise AssertionError(f"orchestrate does not accept {shlex.join(words[1:])}: {err.getvalue()}") from None


def orchestrate_writes(args) -> list[str]:
    """The result folder or file an ``orchestrate`` command writes (as the user typed it)."""
    if getattr(args, "output", None) is not None and args.command.startswith("export"):
        return [str(args.output)]
    if args.command in DEFAULT_OUT:
        return [str(args.out) if args.out is not None else f"results/{args.scenario.stem}{DEFAULT_OUT[args.command]}"]
    if args.command == "compare":
        return [str(args.out) if args.out is not None else f"results/{args.comparison.stem}"]
    if args.command == "line-study":
        return [str(args.out)]
    return []


def other_writes(words: list[str]) -> list[str]:
    """What a program that is not ``orchestrate`` writes: the values of :data:`WRITE_OPTIONS`,
    ``mkdir``'s folders, a build's folder."""
    found = []
    for k, word in enumerate(words):
        name, eq, value = word.partition("=")
        if eq and name in WRITE_OPTIONS:
            found.append(value)
        elif word in WRITE_OPTIONS and k + 1 < len(words):
            found.append(words[k + 1])
    if words and words[0] == "mkdir":
        found += [w for w in words[1:] if not w.startswith("-")]
    if words[:2] == ["python", "build_fmus.py"]:
        found.append("build/fmus")
    return found


@functools.lru_cache(maxsize=None)
def writes(command: Command) -> tuple[str, ...]:
    found = []
    for part in command.parts:
        words, redirected = words_of(part)
        found += redirected
        if words and words[0] == "orchestrate":
            found += orchestrate_writes(orchestrate_args(words))
        elif words:
            found += other_writes(words)
    return tuple(found)


def written_before(command: Command) -> list[str]:
    """What the commands before ``command`` on its page write."""
    earlier = [c for c in COMMANDS if c.page == command.page and c.line < command.line]
    return [w for c in earlier for w in writes(c)]


def produced(path: str, command: Command) -> bool:
    return any(path == w or path.startswith(w.rstrip("/") + "/") for w in written_before(command))


def local(path: str) -> Path:
    """A path as a page names it: relative to the repository, ``../shared`` the shared folder."""
    if path.startswith("../shared/"):
        return SHARED / path.removeprefix("../shared/")
    return Path(path) if path.startswith("/") else ROOT / path


def must_exist(path: str, command: Command) -> None:
    if produced(path, command):
        return
    if path.startswith("../shared/") and not_shared(local(path)):
        pytest.skip(not_shared(local(path)))
    assert local(path).exists(), f"{command.where}: {path} does not exist and no earlier command of the page writes it"


# --- the checks of one command -----------------------------------------------------------------
class _Parsed(Exception):
    """Raised by the patched ``parse_args`` once a program's arguments have parsed."""


def parses(module, argv: list[str], where: str) -> None:
    """``module.main(argv)`` gets as far as its ``parse_args`` and that accepts ``argv``."""
    original = argparse.ArgumentParser.parse_args

    def parse_args(self, args=None, namespace=None):
        original(self, args, namespace)
        raise _Parsed

    err = io.StringIO()
    argparse.ArgumentParser.parse_args = parse_args
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            module.main(argv)
    except _Parsed:
        return
    except SystemExit:
        raise AssertionError(f"{where}: {module.__name__} does not accept {shlex.join(argv)}: {err.getvalue()}")
    finally:
        argparse.ArgumentParser.parse_args = original
    raise AssertionError(f"{where}: {module.__name__}.main returned without parsing its arguments")


def load_file(path: Path):
    spec = importlib.util.spec_from_file_location(f"_docs_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def check_python(words: list[str], command: Command) -> None:
    if words[1] == "-c":
        compile(words[2], f"{command.where} (python -c)", "exec")
    elif words[1] == "-m" and words[2] == "pytest":
        for word in words[3:]:
            if not word.startswith("-"):
                must_exist(word.split("::")[0], command)
    elif words[1] == "-m":
        assert importlib.util.find_spec(words[2]) is not None, f"{command.where}: no module {words[2]}"
        parses(importlib.import_module(words[2]), words[3:], command.where)
    else:
        must_exist(words[1], command)
        parses(load_file(local(words[1])), words[2:], command.where)


def check_other(words: list[str], command: Command) -> None:
    program = words[0]
    if "/" in program:
        must_exist(program, command)
    elif program not in BUILTINS:
        assert program in EXTERNAL, f"{command.where}: {program} is neither this repository's nor in EXTERNAL"
        if shutil.which(program) is None:
            pytest.skip(f"{program} is not on the PATH")
    writes_to = set(other_writes(words))
    for word in words[1:]:
        name, eq, value = word.partition("=")
        word = value if eq and name.startswith("-") else word
        if re.fullmatch(r"(\.\./)?[\w.-]+(/[\w.-]+)+/?", word) and word not in writes_to:
            must_exist(word, command)


_VALIDATED: dict[tuple, tuple[int, str]] = {}


def validates(scenario: Path, overrides: list[str], fmu_dir: Path, where: str) -> None:
    """``orchestrate validate SCENARIO --set ...`` exits 0 (each pair checked once a session)."""
    from orchestrator import cli

    key = (str(scenario), tuple(overrides))
    if key not in _VALIDATED:
        out = io.StringIO()
        argv = ["validate", str(scenario), "--fmu-dir", str(fmu_dir)] + [a for o in overrides for a in ("--set", o)]
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            _VALIDATED[key] = cli.main(argv), out.getvalue()
    code, said = _VALIDATED[key]
    assert code == 0, f"{where}: orchestrate validate {scenario} {' '.join(overrides)} exits {code}:\n{said}"


def scenarios_read(args, fmu_dir: Path) -> list[tuple[Path, list[str]]]:
    """The scenarios an ``orchestrate`` command reads, each with its ``--set`` values."""
    if args.command == "compare":
        from orchestrator.analyses import comparison

        return [(case.scenario, case.overrides) for case in comparison.load(args.comparison).cases]
    if not hasattr(args, "scenario"):
        return []
    if args.command == "sweep":
        from orchestrator.analyses.grid_sweep import check
        from orchestrator.commands.sweep import the_sweep

        sweep = the_sweep(args)
        check(sweep, fmu_dir, say=lambda message: None)  # every point's names and units
        return [(sweep.scenario, sweep.texts(sweep.common))]
    return [(args.scenario, args.overrides)]


def check_orchestrate(words: list[str], command: Command, fmu_dir: Path) -> None:
    args = orchestrate_args(words)
    for name in ("scenario", "comparison", "model"):
        if getattr(args, name, None) is not None:
            must_exist(str(getattr(args, name)), command)
    for scenario, overrides in scenarios_read(args, fmu_dir):
        validates(scenario, overrides, fmu_dir, command.where)


def check(command: Command, fmu_dir: Path) -> None:
    for part in command.parts:
        words, _ = words_of(part)
        if not words or is_setup(words) or is_whole_suite(words):
            continue
        if words[0] == "orchestrate":
            check_orchestrate(words, command, fmu_dir)
        elif words[0] == "python":
            check_python(words, command)
        else:
            check_other(words, command)
    for inner in command.substitutions:
        for part in shell_split(inner)[0]:
            words, _ = words_of(tuple(shlex.split(part)))
            if words[0] == "python":
                check_python(words, command)


# --- the tests -----------------------------------------------------------------------------------
def test_the_pages_show_the_commands():
    """The premise of the tests below: the pages' commands are found, the README's first."""
    pages = {c.page for c in COMMANDS}
    assert ROOT / "README.md" in pages and len(pages) >= 6 and len(COMMANDS) >= 40
    first = COMMANDS[0]
    assert first.page == ROOT / "README.md" and first.parts[-1] == ("orchestrate", "run", "scenarios/pulse_test.yaml")
    assert shell_split("a 'b && c' && d $(e 'f)') # g") == (["a 'b && c'", f"d {SUBSTITUTION}"], ["e 'f)'"])


@pytest.mark.parametrize("text, expected", [
    ("orchestrate run scenarios/no_such.yaml", "no_such.yaml does not exist"),
    ("orchestrate run scenarios/pulse_test.yaml --no-such-option", "does not accept"),
    ("orchestrate tune scenarios/pid_velocity.yaml", "does not accept"),  # --method is required
    ("orchestrate run scenarios/pulse_test.yaml --set valve.no_such=1", "exits 2"),
    ("orchestrate run scenarios/pulse_test.yaml --set line_a.sections=-1", "exits 2"),
    ("orchestrate sweep scenarios/pulse_test.yaml --grid valve.no_such=1,2", "no parameter"),
    ("orchestrate vss-check scenarios/vss_position.yaml --model results/no_such-identify/identified.json",
     "no earlier command"),
    ("python -m orchestrator.benchmark --no-such-option", "does not accept"),
    ("python tests/fuzz.py --cases many", "does not accept"),
    ("python -m no_such_module", "no module"),
    ("python -c 'print(('", "never closed"),
    ("cc -o /tmp/x tests/c_host/no_such.c", "no_such.c does not exist"),
    ("frobnicate results/x", "neither this repository's"),
])
def test_the_checks_find_what_is_wrong(text, expected, fmu_dir, monkeypatch):
    """The checker's own premise: each of these fails it, saying why."""
    monkeypatch.chdir(ROOT)
    command = make_command(ROOT / "docs" / "no_such_page.md", 1, 0, text)
    with pytest.raises(Exception) as raised:
        check(command, fmu_dir)
    assert expected in str(raised.value)


@pytest.mark.parametrize("command", COMMANDS, ids=[c.where for c in COMMANDS])
def test_every_command_shown_runs_as_it_stands(command, fmu_dir, monkeypatch):
    monkeypatch.chdir(ROOT)
    check(command, fmu_dir)


@pytest.mark.parametrize("command", COMMANDS, ids=[c.where for c in COMMANDS])
def test_every_command_writes_into_results_or_tmp(command):
    allowed = ("results/", "/tmp/")
    for path in writes(command):
        if path in ("build/fmus", "docs/components"):  # python build_fmus.py; the tables' generator
            continue
        assert path.startswith(allowed) or path == "results", f"{command.where}: writes {path}"


@pytest.mark.parametrize("text, written", [
    ("orchestrate export-ssp scenarios/step_response.yaml -o servo.ssp", "servo.ssp"),
    ("orchestrate run scenarios/pulse_test.yaml --out pulse", "pulse"),
    ("orchestrate identify scenarios/pulse_test.yaml", "results/pulse_test-identify"),
    ("orchestrate compare scenarios/compare_rig.yaml", "results/compare_rig"),
    ("printf 'x' > notes.txt", "notes.txt"),
    ("cc -o fmi2_host tests/c_host/fmi2_host.c", "fmi2_host"),
])
def test_what_a_command_writes_is_found(text, written):
    assert written in writes(make_command(ROOT / "docs" / "no_such_page.md", 1, 0, text))


def test_the_component_tables_are_those_the_declarations_give():
    from fmus._documentation import COMMAND, updated_pages

    pages = updated_pages(ROOT / "docs" / "components")
    stale = [str(path.relative_to(ROOT)) for path, (now, generated) in pages.items() if now != generated]
    assert stale == [], f"out of date: {stale}; run {COMMAND}"


LINK = re.compile(r"!?\[[^\]]*\]\((?P<target>[^)\s]+)\)")


def anchors(page: Path) -> set[str]:
    """The anchors of a page's headings, as GitHub makes them."""
    found = set()
    for heading in re.findall(r"^#+ (.+)$", page.read_text(encoding="utf-8"), re.MULTILINE):
        slug = re.sub(r"[^\w\- ]", "", heading.replace("`", "").strip().lower()).replace(" ", "-")
        found.add(slug)
    return found


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_every_link_leads_to_a_file_and_heading_of_the_repository(page):
    text = FENCE.sub("", page.read_text(encoding="utf-8"))
    for match in LINK.finditer(text):
        target = match.group("target")
        if re.match(r"^[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        resolved = (page.parent / path).resolve() if path else page
        assert resolved.exists(), f"{page.relative_to(ROOT)}: link {target}: {resolved} does not exist"
        if anchor:
            assert resolved.suffix == ".md" and anchor in anchors(resolved), f"{page.relative_to(ROOT)}: {target}"


def test_the_readmes_figure_is_the_pulse_tests_plot():
    figure = ROOT / "docs" / "images" / "pulse_test.png"
    assert "](docs/images/pulse_test.png)" in (ROOT / "README.md").read_text()
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- by hand: every command, literally -----------------------------------------------------------
MARK = "@@docs"


def runnable(command: Command) -> str | None:
    """``command`` as it runs in the scratch copy: without the installation and the whole suite
    (None if nothing is left)."""
    if any(words_of(part)[0][:2] == ["python", "tests/test_docs.py"] for part in command.parts):
        return None  # this very run
    kept = [raw for raw, part in zip(command.raw_parts, command.parts)
            if not (is_setup(words_of(part)[0]) or is_whole_suite(words_of(part)[0]))]
    if len(kept) == len(command.raw_parts):
        return command.text
    return " && ".join(kept) if kept else None


def block_script(block: list[Command]) -> str:
    """One shell for a block: each command, then its exit code and times on file descriptor 3."""
    lines = []
    for n, command in enumerate(block):
        text = runnable(command)
        if text is None:
            lines.append(f"echo '{MARK} {n} skipped' >&3")
            continue
        lines += [f"__start=$(date +%s.%N)", text, f"echo \"{MARK} {n} $? $__start $(date +%s.%N)\" >&3"]
    return "\n".join(lines) + "\n"


def scratch_copy() -> Path:
    """The repository's files (not its .git, .venv, build or results) in a new folder, with the
    shared folder beside it."""
    top = Path(tempfile.mkdtemp(prefix="servo-line-docs-"))
    copy = top / "servo-line"
    shutil.copytree(ROOT, copy, symlinks=True, ignore=shutil.ignore_patterns(
        ".git", ".venv", "build", "results", "__pycache__", ".pytest_cache", "*.egg-info"))
    if SHARED.exists():
        (top / "shared").symlink_to(SHARED)
    return copy


def run_all(timeout: float, keep: bool) -> int:
    copy = scratch_copy()
    env = dict(os.environ, PYTHONPATH=str(copy), PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    blocks: dict[tuple, list[Command]] = {}
    for command in COMMANDS:
        blocks.setdefault((command.page, command.block), []).append(command)
    rows, started = [], time.perf_counter()
    print(f"running the pages' commands in {copy} (the shared folder: {SHARED}"
          f"{'' if SHARED.exists() else ', missing: the commands of its hosts will fail'})", flush=True)
    for k, block in enumerate(blocks.values()):
        marks = copy.parent / "marks.txt"
        with open(marks, "w") as fd3:
            try:
                done = subprocess.run(["bash", "-c", block_script(block)], cwd=copy, env=env, capture_output=True,
                                      text=True, timeout=timeout, pass_fds=(fd3.fileno(),),
                                      preexec_fn=lambda: os.dup2(fd3.fileno(), 3))
                output = done.stdout + done.stderr
            except subprocess.TimeoutExpired as e:
                said = b"".join(x for x in (e.stdout, e.stderr) if x)  # bytes, whatever text=True says
                output = f"(the block took longer than {timeout:g} s)\n{said.decode(errors='replace')}"
        (copy.parent / f"block-{k:02d}.log").write_text(block_script(block) + "\n" + output)
        seen = {}
        for line in marks.read_text().splitlines():
            _, n, *rest = line.split()
            seen[int(n)] = rest
        for n, command in enumerate(block):
            rest = seen.get(n)
            code = "skip" if rest == ["skipped"] else "none" if rest is None else rest[0]
            seconds = float(rest[2]) - float(rest[1]) if rest and len(rest) == 3 else float("nan")
            rows.append((command, code, seconds))
            print(f"{code:>5} {seconds:8.1f} s  {command.where:32} {command.text[:90]}", flush=True)
        if any(seen.get(n, ["1"])[0] not in ("0", "skipped") for n in range(len(block))):
            print("    " + "\n    ".join(output.splitlines()[-25:]), flush=True)
    missing = [(c, w) for c, code, _ in rows if code == "0" for w in writes(c)
               if not (copy / w if not w.startswith("/") else Path(w)).exists()]
    for c, w in missing:
        print(f"  {c.where}: {w} was to be written and is not there")
    ran = [r for r in rows if r[1] != "skip"]
    failed = [r for r in ran if r[1] != "0"]
    print(f"{len(ran)} commands ran ({len(rows) - len(ran)} skipped: the installation, the whole suite, this run), "
          f"{len(failed)} did not exit 0, in {time.perf_counter() - started:.0f} s")
    if keep:
        print(f"kept: {copy}; each block's script and output: {copy.parent}/block-NN.log")
    else:
        shutil.rmtree(copy.parent, ignore_errors=True)
    return 1 if failed or missing else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Run every command of the README and docs/ in a scratch copy.")
    parser.add_argument("--run-all", action="store_true", required=True, help="run them (by hand; takes long)")
    parser.add_argument("--timeout", type=float, default=7200, help="seconds a block may take (default 7200)")
    parser.add_argument("--keep", action="store_true", help="keep the scratch copy and its results")
    args = parser.parse_args(argv)
    return run_all(args.timeout, args.keep)


if __name__ == "__main__":
    sys.exit(main())
