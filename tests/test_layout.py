"""The models' layout: one package per component of several modules, whose imports go one way
(no circle through any import, a TYPE_CHECKING or a function's lazy one too), and the names the
parameters offer are the strategies the models choose from."""

from __future__ import annotations

from test_house import _graph

from models.line.cavitation import LINE_CAVITIES
from models.line.parameters import DVCM_FRICTIONS, FRICTION_MODELS
from models.line.unsteady import LINE_FRICTIONS


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, found = {}, {}, [], []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = stack[stack.index(v):]
            del stack[stack.index(v):]
            if len(component) > 1:
                found.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return found


def test_no_import_circle_among_the_models():
    """``from .. import constants`` names the package ``models``, whose ``__init__`` imports every
    component: that edge is a module's, not the package's, and is left out."""
    graph = _graph()
    models = {m: {d for d in deps if d in graph and d.startswith("models.")}
              for m, deps in graph.items() if m.startswith("models.")}
    assert _circles(models) == []


def test_the_line_parameters_name_the_strategies_the_line_chooses_from():
    assert tuple(LINE_FRICTIONS) == FRICTION_MODELS
    assert tuple(LINE_CAVITIES) == DVCM_FRICTIONS
