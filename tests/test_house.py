"""The house rules: layers that hold through every import (lazy ones too), modules and functions of
a size a person can read."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("models", "fmus", "orchestrator")
MAX_MODULE_LINES = 400
MAX_FUNCTION_LINES = 60


def _modules() -> dict[str, Path]:
    """Every module of the project by dotted name (``orchestrator.core.master``, ``build_fmus``)."""
    found = {"build_fmus": ROOT / "build_fmus.py"}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            found[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return found


def _imported(name: str, path: Path) -> set[str]:
    """What a module imports, anywhere in it (a function's lazy import too), as absolute names."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[:len(package.split(".")) - node.level + 1] if node.level else []
            module = ".".join(base + ([node.module] if node.module else []))
            found.add(module)
            found |= {f"{module}.{a.name}" for a in node.names}  # "from . import runner" is a module
    return found


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph = {}
    for name, path in modules.items():
        imported = _imported(name, path)
        internal = {m for m in imported if m in modules}
        external = {m.split(".")[0] for m in imported if m.split(".")[0] not in modules and m not in modules
                    and m.split(".")[0] not in PACKAGES}
        graph[name] = internal | {f"external:{e}" for e in external}
    return graph


def _reached(graph: dict[str, set[str]], start: str, stop: frozenset[str] = frozenset()) -> set[str]:
    """Every module and external package ``start`` reaches, through project modules other than ``stop``."""
    seen, todo = set(), [start]
    while todo:
        for m in graph.get(todo.pop(), ()):
            if m not in seen:
                seen.add(m)
                if m not in stop:
                    todo.append(m)
    return seen


def _layer(graph, prefix: str) -> list[str]:
    return [m for m in graph if m == prefix or m.startswith(prefix + ".")]


def _forbidden(graph, prefix: str, names: set[str], stop: frozenset[str] = frozenset()) -> dict[str, set[str]]:
    found = {}
    for m in _layer(graph, prefix):
        bad = {r for r in _reached(graph, m, stop)
               if any(r == n or r.startswith(n + ".") or r == f"external:{n}" for n in names)}
        if bad:
            found[m] = bad
    return found


def test_the_graph_sees_lazy_and_relative_imports():
    """The test's own premise: the runner's lazy ``import build_fmus`` and the master's relative
    imports are edges (so the rules below are not vacuous)."""
    graph = _graph()
    assert "build_fmus" in graph["orchestrator.core.runner"]
    assert "orchestrator.core.exchange" in graph["orchestrator.core.master"]
    assert "external:pythonfmu" in _reached(graph, "orchestrator.core.runner")  # through build_fmus


def test_models_are_plain_physics_through_every_import():
    assert _forbidden(_graph(), "models", {"fmpy", "pythonfmu", "fmus", "orchestrator", "build_fmus"}) == {}


def test_the_slaves_know_only_the_models_through_every_import():
    assert _forbidden(_graph(), "fmus", {"fmpy", "orchestrator", "build_fmus"}) == {}


def test_the_orchestrator_reaches_the_fmus_only_by_building_them():
    """The orchestrator runs the FMUs through FMPy; it reaches pythonfmu and the slaves only through
    ``build_fmus`` (building the FMUs on demand, ``orchestrator.core.runner``, and the benchmark's
    stock binaries), never at run time."""
    graph = _graph()
    assert _forbidden(graph, "orchestrator", {"pythonfmu", "fmus"}, stop=frozenset({"build_fmus"})) == {}
    bridges = {m for m in _layer(graph, "orchestrator") if "build_fmus" in graph[m]}
    assert bridges == {"orchestrator.core.runner", "orchestrator.benchmark"}


def test_the_orchestrators_core_knows_no_analysis_export_or_command():
    """core <- analyses, exports <- commands <- cli: nothing imports upwards."""
    graph = _graph()
    assert _forbidden(graph, "orchestrator.core", {"orchestrator.analyses", "orchestrator.exports",
                                                   "orchestrator.commands", "orchestrator.cli"}) == {}
    assert _forbidden(graph, "orchestrator.analyses", {"orchestrator.commands", "orchestrator.cli",
                                                       "orchestrator.exports"}) == {}
    assert _forbidden(graph, "orchestrator.exports", {"orchestrator.commands", "orchestrator.cli",
                                                      "orchestrator.analyses"}) == {}


def test_no_module_is_over_400_lines_and_no_function_over_60():
    long_modules, long_functions = [], []
    for name, path in _modules().items():
        text = path.read_text()
        if text.count("\n") > MAX_MODULE_LINES:
            long_modules.append(f"{name}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > MAX_FUNCTION_LINES:
                    long_functions.append(f"{name}.{node.name} (line {node.lineno}): {length} lines")
    assert long_modules == [] and long_functions == []


def test_every_command_module_is_a_command():
    """Adding a command is one file in orchestrator/commands: the CLI finds it; each has the parts."""
    from orchestrator import cli

    modules = cli.command_modules()
    names = [m.NAME for m in modules]
    assert len(names) == len(set(names)) == len([p for p in (ROOT / "orchestrator" / "commands").glob("*.py")
                                                 if p.name != "__init__.py"])
    assert {"run", "identify", "sweep", "tune", "compare", "calibrate", "vss-check", "line-study", "export-ssp",
            "export-fmu", "validate", "list"} == set(names)
    for m in modules:
        assert callable(m.add_arguments) and callable(m.run) and m.HELP, m.__name__


def test_every_result_json_is_written_strict():
    """A result's JSON goes through orchestrator.core.strict_json.write_json (no NaN, no
    Infinity, which are not JSON); only the tool's own markers, of integers and text, are written
    directly."""
    direct = []
    for name, path in _modules().items():
        if name.startswith("orchestrator") and name not in ("orchestrator.core.strict_json",
                                                            "orchestrator.core.ownership"):
            for number, line in enumerate(path.read_text().splitlines(), 1):
                if "write_text(json.dumps(" in line or "json.dump(" in line:
                    direct.append(f"{name}:{number}")
    assert direct == []
