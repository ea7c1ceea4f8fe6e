"""The page inside every FMU, ``documentation/index.html``, generated when the FMU is built.

It is written from the declarations the model description comes from, so nothing is written
twice: the variables (name, causality, type, unit, start value, description) are read from the
slave's own model description (:meth:`ComponentSlave.to_xml`), and the rest from the model
class it wraps: ``DESCRIPTION``, the module and class docstrings (the governing equations with
the thesis's equation numbers), the parameter rules of its ``Parameters`` dataclass, its TLM
ports, ``FEEDTHROUGH`` and whether it runs at a fixed step.

The page is self-contained (an inline style sheet; no scripts, images or links out of the page)
and well-formed XML as well as HTML, so it can be checked strictly. Each variable is one table
row carrying ``data-name``, ``data-causality`` and ``data-unit``, which a test compares with
the model description.

The same variable tables, as Markdown, are the parameter tables of the component pages in
``docs/components/``: ``python -m fmus._documentation --markdown docs/components`` writes them
between the markers a page holds for a component (:data:`BEGIN`, :data:`END`), and
``--check`` says whether the committed tables are those it would write.
"""

from __future__ import annotations

import argparse
import html
import importlib
import inspect
import re
import sys
import textwrap
from pathlib import Path
from xml.etree.ElementTree import Element

from models import interface

from ._component import ComponentSlave

CAUSALITIES = {
    "parameter": "Parameters",
    "calculatedParameter": "Calculated parameters",
    "input": "Inputs",
    "output": "Outputs",
}
"""The tables of variables, in page order (a causality not listed here fails the build)."""

PARAMETER_CHECK = ("<p>The parameters are checked when initialisation ends, against these rules and the "
                   "component's rules that involve several parameters: each one broken is logged at error level, "
                   "naming the parameter, its value and the rule, and <code>fmi2ExitInitializationMode</code> "
                   "fails.</p>")

STYLE = """
body { font-family: sans-serif; max-width: 60em; margin: 2em auto; padding: 0 1em; line-height: 1.4; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; }
pre { background: #f6f6f6; padding: 0.5em 1em; overflow-x: auto; }
code { font-size: 95%; }
"""


def index_html(slave_class: type[ComponentSlave]) -> str:
    """The documentation page of the FMU built from ``slave_class``."""
    slave = slave_class(instance_name="documentation")
    model = slave.model_class
    xml = slave.to_xml()
    name = xml.get("modelName")
    variables = _variables(slave, xml)
    body = [f"<h1>{_e(name)}</h1>", f"<p class=\"summary\">{_e(model.DESCRIPTION)}</p>",
            _contents(bool(model.ports())),
            '<h2 id="model">Model</h2>', _rest(inspect.getdoc(sys.modules[model.__module__]))]
    implementation = inspect.getdoc(model).split("\n\n", 1)[1:]  # the first paragraph is a summary
    if implementation:
        body += ["<h3>Implementation</h3>", _rest(implementation[0])]
    if model.ports():
        body += ['<h2 id="ports">Ports</h2>', _ports(model), _tlm_coupling()]
    body += ['<h2 id="step">Step</h2>', _step_rule(variables), _feedthrough(model)]
    body += ['<h2 id="variables">Variables</h2>']
    for causality, title in CAUSALITIES.items():
        rows = [v for v in variables if v["causality"] == causality]
        if rows:
            body += [f'<h3 id="{causality}">{title}</h3>', _table(causality, rows)]
            if causality == "parameter":
                body.append(PARAMETER_CHECK)
    body += ['<h2 id="fmi">FMI</h2>', _fmi(xml)]
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n"
            f"<title>{_e(name)}: {_e(model.DESCRIPTION)}</title>\n<style>{STYLE}</style>\n</head>\n"
            "<body>\n" + "\n".join(body) + "\n</body>\n</html>\n")


def _variables(slave: ComponentSlave, xml: Element) -> list[dict]:
    """Each variable of the model description with what the tables show."""
    fields = {f.name: f for f in slave.model_class.Parameters.declarations()}
    ports = slave.model_class.ports()
    getters = {v.name: v.getter for v in slave.vars.values()}
    found = []
    for sv in xml.find("ModelVariables"):
        typed = sv[0]
        causality = sv.get("causality")
        if causality not in CAUSALITIES:
            raise ValueError(f"{xml.get('modelName')}: variable {sv.get('name')} has causality {causality!r}, "
                             f"which fmus/_documentation.py has no table for")
        variable = {"name": sv.get("name"), "causality": causality, "type": typed.tag,
                    "unit": typed.get("unit") or "", "start": typed.get("start"),
                    "description": sv.get("description") or ""}
        port = variable["name"].rpartition(".")[0]
        variable["port"] = port if port in ports else ""
        if variable["name"] in fields:
            rule = fields[variable["name"]].metadata["rule"]
            variable["rule"] = rule.text.removeprefix("must be ")
            if rule.choices:  # an Integer numbering names: the names with their numbers
                variable["choices"] = rule.choices
                variable["rule"] = "one of " + ", ".join(f"{n} = {c}" for n, c in enumerate(rule.choices, start=1))
        if causality == "calculatedParameter":
            variable["value"] = float(getters[variable["name"]]())
        found.append(variable)
    return found


def _contents(has_ports: bool) -> str:
    entries = [("model", "Model")] + ([("ports", "Ports")] if has_ports else [])
    entries += [("step", "Step"), ("variables", "Variables"), ("fmi", "FMI")]
    return "<nav><p>" + " | ".join(f'<a href="#{key}">{title}</a>' for key, title in entries) + "</p></nav>"


def _ports(model) -> str:
    """One row per TLM port: its type, what it takes in and gives out, and what it connects to."""
    connect = {"C": "a Q-type port (valve, cylinder, source)", "Q": "a C-type port (a line or a volume)"}
    rows = ["<tr><th>Port</th><th>TLM type</th><th>Inputs</th><th>Outputs</th><th>Connect to</th></tr>"]
    for port, kind in model.ports().items():
        ins = ", ".join(_code(v.name) for v in model.INPUTS if v.name.startswith(f"{port}."))
        outs = ", ".join(_code(v.name) for v in model.OUTPUTS if v.name.startswith(f"{port}."))
        optional = any(v.name == f"{port}.Zc" and v.start == interface.OPTIONAL_PORT_IMPEDANCE for v in model.INPUTS)
        to = connect[kind] + (", or nothing (optional: Zc stays 0 and the port is ideal)" if optional else "")
        rows.append(f"<tr><td>{_code(port)}</td><td>{kind}-type</td><td>{ins}</td><td>{outs}</td>"
                    f"<td>{_e(to)}</td></tr>")
    return '<table class="ports">\n' + "\n".join(rows) + "\n</table>"


def _tlm_coupling() -> str:
    """The TLM conventions, quoted from the docstring of :mod:`models.interface` from its
    paragraph "TLM ports" on (the paragraphs before it are about the Python interface)."""
    text = inspect.getdoc(interface)
    start = text.find("\n\nTLM ports")
    if start < 0:
        raise ValueError("the docstring of models.interface has no paragraph 'TLM ports ...', which the FMU "
                         "documentation quotes")
    return _rest(text[start:])


def _step_rule(variables: list[dict]) -> str:
    """A fixed-step component (one with the calculated parameter ``communication_step``) refuses
    any other step; every other component takes any step."""
    step = next((v for v in variables if v["name"] == "communication_step"), None)
    if step is None:
        return ('<p class="step-rule">Any communication step size: the inputs are held over the step (see '
                "the model above for how they are used within it), and the outputs are those at its end.</p>")
    return ('<p class="step-rule">Fixed step. Every <code>fmi2DoStep</code> must take the step this component '
            f"needs, the calculated parameter <code>communication_step</code> ({_e(step['description'])}; "
            f"{step['value']:.6g} s with the default parameters), within a relative "
            f"{interface.STEP_RELATIVE_TOLERANCE:g} or {interface.STEP_ABSOLUTE_TOLERANCE:g} s, or the "
            "component fits itself to the first step, if it can; after that, a master's last step may be "
            "shorter (to the stop time it gave, or any shorter step where it gave none), and a step of at most "
            f"{interface.ROUNDING_STEP:g} s is a no-op. Another step is refused (<code>fmi2Discard</code>) with "
            "a message naming the step needed. A master sets <code>time_step</code> to its own step before "
            "initialisation ends.</p>")


def _feedthrough(model) -> str:
    if not model.FEEDTHROUGH:
        return "<p>No output depends on an input at the same communication point (no direct feed-through).</p>"
    items = "".join(f"<li>{_code(out)} depends on {', '.join(_code(d) for d in deps)}</li>"
                    for out, deps in model.FEEDTHROUGH.items())
    return ("<p>Direct feed-through (the dependencies in <code>ModelStructure/Outputs</code>); no other output "
            f"depends on an input at the same communication point:</p><ul>{items}</ul>")


def _table(causality: str, rows: list[dict]) -> str:
    columns = {
        "parameter": ("Type", "Unit", "Default", "Valid values", "Description"),
        "calculatedParameter": ("Unit", "With the defaults", "Description"),
        "input": ("Unit", "Start", "Port", "Description"),
        "output": ("Unit", "Port", "Description"),
    }[causality]
    cells = {
        "Type": lambda v: _e(v["type"]),
        "Unit": lambda v: _e(v["unit"]),
        "Default": lambda v: _start(v),
        "Start": lambda v: _start(v),
        "Valid values": lambda v: _e(v.get("rule", "")),
        "With the defaults": lambda v: f"{v['value']:.6g}",
        "Port": lambda v: _code(v["port"]) if v["port"] else "",
        "Description": lambda v: _e(v["description"]),  # as in the model description, verbatim
    }
    lines = ["<tr><th>Name</th>" + "".join(f"<th>{c}</th>" for c in columns) + "</tr>"]
    for v in rows:
        lines.append(f'<tr data-name="{_e(v["name"])}" data-causality="{causality}" data-unit="{_e(v["unit"])}">'
                     f'<td class="name">{_code(v["name"])}</td>'
                     + "".join(f'<td class="{c.lower().replace(" ", "-")}">{cells[c](v)}</td>' for c in columns)
                     + "</tr>")
    return f'<table class="variables" data-causality="{causality}">\n' + "\n".join(lines) + "\n</table>"


def _start(v: dict) -> str:
    if v["start"] is None:
        return ""
    if v["type"] == "Real":
        return _e(f"{float(v['start']):.6g}")
    if v.get("choices"):
        return f'{_code(v["choices"][int(v["start"]) - 1])} ({_e(v["start"])})'
    return _code(v["start"]) if v["type"] == "String" else _e(v["start"])


def _fmi(xml: Element) -> str:
    cs = xml.find("CoSimulation")
    rows = "".join(f"<tr><td>{_code(key)}</td><td>{_e(value)}</td></tr>" for key, value in cs.attrib.items())
    return (f"<p>FMI {_e(xml.get('fmiVersion'))} co-simulation, {_e(xml.get('generationTool'))}, version "
            f"{_e(xml.get('version'))}. The FMU runs the Python model packed in its resources, in the host's "
            "Python, which needs numpy. Its whole state (the model's internal states, not only its variables) "
            "can be saved, restored and serialised, for masters that roll back a step.</p>"
            f'<table class="capabilities"><tr><th>CoSimulation attribute</th><th>Value</th></tr>{rows}</table>')


# --- docstrings to HTML ------------------------------------------------------------------------
_SPAN = re.compile(r"(``.+?``|:\w+:`[^`]+`|`[^`]+`)")


def _rest(text: str) -> str:
    """The subset of reStructuredText the model docstrings use: paragraphs, indented blocks
    (equations, as ``<pre>``), ``- `` lists, ``code``, roles like :mod:`x` and **bold**."""
    out = []
    for block in re.split(r"\n\s*\n", text.strip()):
        lines = block.split("\n")
        if all(line.startswith("    ") for line in lines):
            out.append("<pre>" + _e(textwrap.dedent(block)) + "</pre>")
        elif lines[0].startswith("- "):
            items = re.split(r"\n- ", "\n" + block)[1:]
            out.append("<ul>" + "".join(f"<li>{_inline(' '.join(i.split()))}</li>" for i in items) + "</ul>")
        else:
            out.append(f"<p>{_inline(' '.join(block.split()))}</p>")
    return "\n".join(out)


def _inline(text: str) -> str:
    """Escape ``text``, with code spans and roles as ``<code>`` and ``**bold**`` as ``<strong>``."""
    parts = []
    for k, part in enumerate(_SPAN.split(text)):
        if k % 2 and part.startswith(":"):  # :role:`target`, :role:`~a.b` shown as b
            target = part.split("`")[1]
            parts.append(_code(target[1:].rsplit(".", 1)[-1] if target.startswith("~") else target))
        elif k % 2:
            parts.append(_code(part.strip("`")))
        else:
            parts.append(re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", _e(part)))
    return "".join(parts)


def _code(text: str) -> str:
    return f"<code>{_e(text)}</code>"


def _e(text) -> str:
    return html.escape(str(text), quote=True)


# --- the variable tables as Markdown, for docs/components ------------------------------------------
COMMAND = "python -m fmus._documentation --markdown docs/components"
BEGIN = "<!-- BEGIN variables of {name}: generated by " + COMMAND + "; do not edit by hand -->"
END = "<!-- END variables of {name} -->"
_REGION = re.compile(r"<!-- BEGIN variables of (\w+)[^>]*-->\n(.*?)<!-- END variables of (\w+) -->", re.DOTALL)

MARKDOWN_COLUMNS = {
    "parameter": ("Unit", "Default", "Valid values", "Meaning"),
    "calculatedParameter": ("Unit", "With the defaults", "Meaning"),
    "input": ("Unit", "Start", "Port", "Meaning"),
    "output": ("Unit", "Port", "Meaning"),
}
"""The columns of each Markdown table: those of the page's tables, the type left out (a default
is shown as its type is written: ``4``, ``0.254``, ``steady``)."""


def markdown_tables(slave_class: type[ComponentSlave]) -> str:
    """The variables of the FMU built from ``slave_class`` as Markdown tables, one per causality,
    with the rows, units, defaults, rules and descriptions of ``index_html``'s tables."""
    slave = slave_class(instance_name="documentation")
    variables = _variables(slave, slave.to_xml())
    parts = []
    for causality, title in CAUSALITIES.items():
        rows = [v for v in variables if v["causality"] == causality]
        if rows:
            parts += [f"### {title}", "", _markdown_table(causality, rows), ""]
    return "\n".join(parts)


def _markdown_table(causality: str, rows: list[dict]) -> str:
    columns = MARKDOWN_COLUMNS[causality]
    cells = {
        "Unit": lambda v: _md(v["unit"]),
        "Default": _md_start,
        "Start": _md_start,
        "Valid values": lambda v: _md(v.get("rule", "")),
        "With the defaults": lambda v: f"{v['value']:.6g}",
        "Port": lambda v: f"`{v['port']}`" if v["port"] else "",
        "Meaning": lambda v: _md(" ".join(v["description"].split())),
    }
    lines = ["| Name | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    lines += [f"| `{v['name']}` | " + " | ".join(cells[c](v) for c in columns) + " |" for v in rows]
    return "\n".join(lines)


def _md_start(v: dict) -> str:
    if v["start"] is None:
        return ""
    if v["type"] == "Real":
        return f"{float(v['start']):.6g}"
    if v.get("choices"):
        return f"`{v['choices'][int(v['start']) - 1]}` ({v['start']})"
    return f"`{v['start']}`" if v["type"] == "String" else _md(v["start"])


def _md(text) -> str:
    """``text`` for a Markdown table cell: Markdown's own characters escaped, ``<`` as ``&lt;``."""
    return re.sub(r"([\\`*_\[\]|])", r"\\\1", str(text)).replace("<", "&lt;")


def slave_classes() -> dict[str, type[ComponentSlave]]:
    """Every component's slave class, by FMU model name."""
    from . import SLAVES

    return {name: getattr(importlib.import_module(f"{__package__}.{module}"), name) for name, module in SLAVES.items()}


def updated_pages(folder: Path) -> dict[Path, tuple[str, str]]:
    """Each Markdown page of ``folder`` with its text now and with its variable tables generated.

    Raises
    ------
    ValueError
        When a component has no region in the pages or more than one, or a region names no
        component or ends with another's marker.
    """
    classes = slave_classes()
    pages, seen = {}, {}
    for path in sorted(Path(folder).glob("*.md")):
        text = path.read_text(encoding="utf-8")

        def generated(match: re.Match) -> str:
            name, end = match.group(1), match.group(3)
            if name != end or name not in classes:
                raise ValueError(f"{path}: the region of {name!r} ends with the marker of {end!r}" if name != end
                                 else f"{path}: {name!r} is not a component ({', '.join(classes)})")
            if name in seen:
                raise ValueError(f"{name}: its variables are in {seen[name]} and in {path}; give them one place")
            seen[name] = path
            return BEGIN.format(name=name) + "\n" + markdown_tables(classes[name]) + END.format(name=name)

        pages[path] = (text, _REGION.sub(generated, text))
    missing = [name for name in classes if name not in seen]
    if missing:
        raise ValueError(f"no page of {folder} has the variables of {', '.join(missing)}: add the lines "
                         f"{BEGIN.format(name=missing[0])!r} and {END.format(name=missing[0])!r} where they go")
    return pages


def main(argv: list[str] | None = None) -> int:
    """``python -m fmus._documentation --markdown DIR [--check]``: write (or check) the variable
    tables of the component pages in ``DIR``; exit 0 done (or up to date), 1 a page is out of
    date (``--check``), 2 the pages lack a component's markers."""
    parser = argparse.ArgumentParser(prog="python -m fmus._documentation",
                                     description="Write each component's variable tables into its page in DIR.")
    parser.add_argument("--markdown", type=Path, required=True, metavar="DIR", help="folder of the component pages")
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if a page is out of date")
    args = parser.parse_args(argv)
    try:
        pages = updated_pages(args.markdown)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    stale = [path for path, (now, generated) in pages.items() if now != generated]
    for path in stale:
        if args.check:
            print(f"{path}: its variable tables are out of date: run {COMMAND}", file=sys.stderr)
        else:
            path.write_text(pages[path][1], encoding="utf-8")
            print(f"wrote {path}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
