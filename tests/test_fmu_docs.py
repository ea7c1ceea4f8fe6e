"""The documentation page inside every built FMU: it opens as a page, is self-contained, and lists
exactly the variables of the model description, each with its causality, unit and description."""

from __future__ import annotations

import inspect
import re
import sys
import zipfile
from html.parser import HTMLParser
from xml.etree import ElementTree

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import models
from fmus import SLAVES

NAMES = sorted(SLAVES)
PAGE = "documentation/index.html"


def page(fmu_dir, name: str) -> str:
    with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
        return z.read(PAGE).decode("utf-8")


def text(element) -> str:
    """The element's text with whitespace collapsed, as a browser shows it."""
    return " ".join("".join(element.itertext()).split())


class _Tags(HTMLParser):
    """Every start tag with its attributes, as a browser's parser reads them."""

    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))


@pytest.mark.parametrize("name", NAMES)
def test_the_page_opens_with_the_models_name_and_description(fmu_dir, name):
    html = page(fmu_dir, name)
    assert html.startswith("<!DOCTYPE html>")
    root = ElementTree.fromstring(html)  # well-formed as XML too, so strictly checked
    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    assert root.tag == "html"
    assert root.find("head/meta").get("charset") == "utf-8"
    assert text(root.find("head/title")) == f"{name}: {md.description}"
    assert text(root.find("body/h1")) == name
    parser = _Tags()
    parser.feed(html)
    parser.close()
    assert [tag for tag, _ in parser.tags[:3]] == ["html", "head", "meta"]


@pytest.mark.parametrize("name", NAMES)
def test_the_page_lists_every_variable_of_the_model_description(fmu_dir, name):
    root = ElementTree.fromstring(page(fmu_dir, name))
    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    listed = {}
    for table in root.iter("table"):
        if table.get("class") != "variables":
            continue
        for row in table.iter("tr"):
            if "data-name" not in row.attrib:
                continue  # the header
            variable = row.get("data-name")
            assert variable not in listed, f"{variable} is listed twice"
            assert row.get("data-causality") == table.get("data-causality")
            assert text(row.find("td[@class='name']")) == variable
            assert text(row.find("td[@class='unit']")) == row.get("data-unit")
            listed[variable] = (row.get("data-causality"), row.get("data-unit"),
                                text(row.find("td[@class='description']")))
    expected = {v.name: (v.causality, v.unit or "", " ".join(v.description.split())) for v in md.modelVariables}
    assert listed == expected


@pytest.mark.parametrize("name", NAMES)
def test_the_page_gives_each_parameter_its_default_and_valid_values(fmu_dir, name):
    root = ElementTree.fromstring(page(fmu_dir, name))
    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    rows = {row.get("data-name"): row for row in root.iter("tr") if row.get("data-causality") == "parameter"}
    for v in md.modelVariables:
        if v.causality != "parameter":
            continue
        shown = text(rows[v.name].find("td[@class='default']"))
        if v.type == "Real":
            assert float(shown) == pytest.approx(float(v.start), rel=1e-5)
        elif v.declaredType is not None:  # a choice: its name and the number the FMU takes
            assert shown.endswith(f" ({v.start})") and f"{v.start} = {shown.split(' (')[0]}" in v.description
        else:
            assert shown == v.start
        assert text(rows[v.name].find("td[@class='valid-values']"))


@pytest.mark.parametrize("name", NAMES)
def test_the_page_has_the_equations_with_the_thesis_numbers_and_the_port_roles(fmu_dir, name):
    root = ElementTree.fromstring(page(fmu_dir, name))
    shown = text(root)
    model = models.COMPONENTS[name]
    module_doc = " ".join(inspect.getdoc(sys.modules[model.__module__]).split())
    equations = set(re.findall(r"\beqs? \d+(?:-\d+)?", module_doc))
    assert equations <= set(re.findall(r"\beqs? \d+(?:-\d+)?", shown))
    if name in ("Line", "Cylinder", "Servovalve", "PIDController", "VSSController"):
        assert equations, f"the {name} model's docstring cites no thesis equation"

    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    causality = {v.name: v.causality for v in md.modelVariables}
    kinds = {n[:-2]: "C-type" if c == "output" else "Q-type" for n, c in causality.items() if n.endswith(".c")}
    table = next((t for t in root.iter("table") if t.get("class") == "ports"), None)
    rows = [[text(td) for td in tr.findall("td")] for tr in table.iter("tr")][1:] if table is not None else []
    assert {port: kind for port, kind, *_ in rows} == kinds
    for port, kind, inputs, outputs, _ in rows:  # C-type publishes c, Zc; Q-type publishes p, q
        published = ("c", "Zc") if kind == "C-type" else ("p", "q")
        assert outputs == ", ".join(f"{port}.{v}" for v in published)
        assert inputs == ", ".join(f"{port}.{v}" for v in ("p", "q", "c", "Zc") if v not in published)


@pytest.mark.parametrize("name", NAMES)
def test_the_step_rule_says_whether_the_step_is_fixed(fmu_dir, name):
    root = ElementTree.fromstring(page(fmu_dir, name))
    md = read_model_description(str(fmu_dir / f"{name}.fmu"))
    rule = text(root.find(".//p[@class='step-rule']"))
    fixed = "communication_step" in {v.name for v in md.modelVariables}
    assert rule.startswith("Fixed step.") == fixed
    if fixed:
        assert "communication_step" in rule and "time_step" in rule


@pytest.mark.parametrize("name", NAMES)
def test_the_page_is_self_contained(fmu_dir, name):
    html = page(fmu_dir, name)
    parser = _Tags()
    parser.feed(html)
    ids = {attrs["id"] for _, attrs in parser.tags if "id" in attrs}
    for tag, attrs in parser.tags:
        assert tag not in ("script", "link", "img", "iframe", "object", "embed"), tag
        assert "src" not in attrs
        if "href" in attrs:
            assert attrs["href"].startswith("#") and attrs["href"][1:] in ids, attrs["href"]
    assert "url(" not in html and "@import" not in html


@pytest.mark.parametrize("name", NAMES)
def test_an_fmu_with_its_page_passes_fmpy_validation(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []
