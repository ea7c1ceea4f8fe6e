"""The text of a quantity as a scenario writes it (``"10 in"``, ``"0.5 in^3"``, ``"-3 mA"``):
its tokens and the small grammar it must follow before pint or :mod:`orchestrator.core.units`
reads it.

The grammar (:func:`check_quantity`): an optional sign and number, then unit names, numbers,
``*``, ``/``, ``^`` or ``**`` with a small exponent, and balanced parentheses, at most
:data:`MAX_TEXT` characters; numbers finite, exponents at most :data:`MAX_EXPONENT`. Anything
else gets a clear error (:class:`UnitProblem`) and never reaches pint, which evaluates what it
is given as an expression.
"""

from __future__ import annotations

import math
import re

MAX_TEXT = 200
MAX_EXPONENT = 12
MAX_PARENTHESES = 8
_TOKEN = re.compile(r"\s*(?:(?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[^\W\d]\w*|%)"
                    r"|(?P<op>\*\*|[*/^()+-]))")


class UnitProblem(ValueError):
    """A value that is not a quantity of the expected dimension; the message says why."""


def tokens(text: str) -> list[tuple[str, str]]:
    """The tokens of ``text``: ``("number" | "name" | "op", text)`` each, white space left out.

    Raises
    ------
    UnitProblem
        At a character that begins no token, saying where.
    """
    found, at = [], 0
    while at < len(text):
        m = _TOKEN.match(text, at)
        if not m or m.end() == at:
            if text[at:].strip() == "":
                break
            where = at + len(text[at:]) - len(text[at:].lstrip())
            raise UnitProblem(f"{text!r} is not a quantity: unexpected {text[where]!r} at character {where + 1} "
                              f"(a value is a number and a unit such as '10 in' or '0.5 in^3')")
        kind = m.lastgroup
        found.append((kind, m.group(kind)))
        at = m.end()
    return found


def check_quantity(text: str) -> None:
    """Check ``text`` against the grammar of the module docstring, before pint sees it.

    Parameters
    ----------
    text : str
        A value as written (``"10 in"``, ``"0.5 in^3"``, ``"-3 mA"``).

    Raises
    ------
    UnitProblem
        Unless ``text`` is ``[sign] [number] [unit expression]`` in that grammar, saying what is
        wrong (and where, for an unexpected character).
    """
    if len(text) > MAX_TEXT:
        raise UnitProblem(f"a value is at most {MAX_TEXT} characters; this one is {len(text)}")
    found = tokens(text)
    if not found:
        raise UnitProblem("the value is empty: give a number or a quantity such as '10 in'")
    at = 0
    if at < len(found) and found[at] in (("op", "-"), ("op", "+")):
        at += 1
    depth, expect_term, after_power = 0, True, False
    while at < len(found):
        kind, value = found[at]
        if kind in ("number", "name"):
            if kind == "number" and not math.isfinite(float(value)):
                raise UnitProblem(f"{text!r}: the number {value} is not finite")
            after_power = False
            expect_term = False
        elif value == "(":
            depth += 1
            if depth > MAX_PARENTHESES:
                raise UnitProblem(f"{text!r}: parentheses nested more than {MAX_PARENTHESES} deep")
            expect_term = True
        elif value == ")":
            if depth == 0 or expect_term:
                raise UnitProblem(f"{text!r} is not a quantity: unbalanced or empty parentheses")
            depth -= 1
            after_power = False
        elif value in ("^", "**"):
            if expect_term or after_power:
                raise UnitProblem(f"{text!r} is not a quantity: {value!r} must follow a unit, once")
            at = _exponent(text, found, at + 1)
            after_power = True
            continue
        elif value in ("*", "/"):
            if expect_term:
                raise UnitProblem(f"{text!r} is not a quantity: {value!r} must stand between two units")
            expect_term = True
        else:  # a sign inside the expression
            raise UnitProblem(f"{text!r} is not a quantity: {value!r} is allowed only before the number")
        at += 1
    if depth:
        raise UnitProblem(f"{text!r} is not a quantity: unbalanced parentheses")
    if expect_term and len(found) > 1:
        raise UnitProblem(f"{text!r} is not a quantity: it ends in an operator")


def _exponent(text: str, found: list[tuple[str, str]], at: int) -> int:
    """Check the exponent after ``^``/``**`` (a number, signed, or ``(a/b)``); return the index after it."""
    closing = False
    if at < len(found) and found[at] == ("op", "("):
        closing, at = True, at + 1
    if at < len(found) and found[at] in (("op", "-"), ("op", "+")):
        at += 1
    if at >= len(found) or found[at][0] != "number":
        raise UnitProblem(f"{text!r} is not a quantity: an exponent must be a number, e.g. 'in^3'")
    if abs(float(found[at][1])) > MAX_EXPONENT:
        raise UnitProblem(f"{text!r}: the exponent {found[at][1]} is larger than {MAX_EXPONENT}")
    at += 1
    if closing:
        if at + 1 < len(found) and found[at] == ("op", "/") and found[at + 1][0] == "number":
            if float(found[at + 1][1]) == 0:
                raise UnitProblem(f"{text!r}: an exponent divides by zero")
            at += 2
        if at >= len(found) or found[at] != ("op", ")"):
            raise UnitProblem(f"{text!r} is not a quantity: unbalanced parentheses in an exponent")
        at += 1
    return at
