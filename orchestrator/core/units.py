"""Unit strings in scenarios (``"10 in"``, ``"500 psi"``, ``"57 us"``) to SI numbers, with pint.

An FMU declares each variable's unit by name and defines the name by SI base-unit exponents
(``UnitDefinitions/Unit/BaseUnit``); the target of a conversion is built from those exponents,
so any FMU that defines its units is understood, whatever it calls them.

pint evaluates what it is given as an expression, so a value is first checked against a small
grammar (:func:`check_quantity`): an optional number, then unit names, numbers, ``*``, ``/``,
``^`` or ``**`` with a small exponent, and balanced parentheses, at most :data:`MAX_TEXT`
characters. Numbers are finite, exponents at most :data:`MAX_EXPONENT`, and a value in SI at
most :data:`MAX_MAGNITUDE` in size: anything else gets a clear error and never reaches pint.
"""

from __future__ import annotations

import functools
import math
import re
import reprlib
from dataclasses import dataclass
from typing import Any

MAX_TEXT = 200
MAX_EXPONENT = 12
MAX_PARENTHESES = 8
MAX_MAGNITUDE = 1e15
"""Largest size of a value in SI: beyond it no quantity of a servo system lies, and the
physics (``dp**2`` in the orifice law, say) would overflow or lose every digit."""
_TOKEN = re.compile(r"\s*(?:(?P<number>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[^\W\d]\w*|%)"
                    r"|(?P<op>\*\*|[*/^()+-]))")

BASE_UNITS = {"kg": "kilogram", "m": "meter", "s": "second", "A": "ampere", "K": "kelvin", "mol": "mole",
              "cd": "candela", "rad": "radian"}


@functools.lru_cache(maxsize=1)
def registry():
    """The pint unit registry (built once: it takes about half a second).

    Returns
    -------
    pint.UnitRegistry
        The same registry on every call, so that its quantities can be combined.
    """
    import pint

    return pint.UnitRegistry()


@dataclass(frozen=True)
class Unit:
    """An FMU unit: its name and its SI base-unit exponents and factor.

    Attributes
    ----------
    name : str
        As the model description names it (``"Pa"``, ``"m3/s"``, ``"1"``).
    exponents : tuple of (str, int)
        ``(base unit, power)`` over ``kg``, ``m``, ``s``, ``A``, ``K``, ``mol``, ``cd``, ``rad``:
        ``(("kg", 1), ("m", -1), ("s", -2))`` for Pa.
    factor : float
        One of this unit in the base units (``BaseUnit`` ``factor``: 1 for SI units).
    """

    name: str
    exponents: tuple[tuple[str, int], ...] = ()
    factor: float = 1.0

    @property
    def dimensionless(self) -> bool:
        """Whether every exponent is 0 (radians aside)."""
        return all(base == "rad" or power == 0 for base, power in self.exponents)

    def pint_unit(self):
        """The target of a conversion to this unit.

        Returns
        -------
        pint.Unit
            The product of the base units to their powers (the factor is not in it), in :func:`registry`.
        """
        ureg = registry()
        unit = ureg.dimensionless
        for base, power in self.exponents:
            if power:
                unit = unit * getattr(ureg, BASE_UNITS[base]) ** power
        return unit

    def same_dimension(self, other: "Unit") -> bool:
        """Whether two units measure the same quantity.

        Parameters
        ----------
        other : Unit

        Returns
        -------
        bool
            Whether ``other`` has the same base-unit exponents (whatever the names and factors).
        """
        return {b: p for b, p in self.exponents if p} == {b: p for b, p in other.exponents if p}


_DIMENSIONS = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[current]": "A", "[temperature]": "K",
               "[substance]": "mol", "[luminosity]": "cd"}


def templated(template: str, signal: Unit) -> Unit:
    """The unit ``template`` means with ``M`` standing for ``signal``: ``"A/M"`` with m/s is
    A.s/m, named ``"A/(m/s)"``.

    Parameters
    ----------
    template : str
        A unit expression in ``M`` (``"A/M"``, ``"M"``), from a model description's vendor annotation.
    signal : Unit
        The instance's signal unit.

    Returns
    -------
    Unit
        Named as ``template`` with ``M`` replaced, with the exponents and factor it comes to.
    """
    ureg = registry()
    name = signal.name if template == "M" or re.fullmatch(r"\w+", signal.name) else f"({signal.name})"
    quantity = (ureg.parse_expression(template, M=signal.factor * ureg.Quantity(1, signal.pint_unit()))
                * ureg.dimensionless).to_base_units()
    exponents = tuple((_DIMENSIONS[d], int(p)) for d, p in quantity.dimensionality.items())
    return Unit(re.sub(r"\bM\b", name, template), exponents, float(quantity.magnitude))


class UnitProblem(ValueError):
    """A value that is not a quantity of the expected dimension; the message says why."""


def _tokens(text: str) -> list[tuple[str, str]]:
    tokens, at = [], 0
    while at < len(text):
        m = _TOKEN.match(text, at)
        if not m or m.end() == at:
            if text[at:].strip() == "":
                break
            where = at + len(text[at:]) - len(text[at:].lstrip())
            raise UnitProblem(f"{text!r} is not a quantity: unexpected {text[where]!r} at character {where + 1} "
                              f"(a value is a number and a unit such as '10 in' or '0.5 in^3')")
        kind = m.lastgroup
        tokens.append((kind, m.group(kind)))
        at = m.end()
    return tokens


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
    tokens = _tokens(text)
    if not tokens:
        raise UnitProblem("the value is empty: give a number or a quantity such as '10 in'")
    at = 0
    if at < len(tokens) and tokens[at] in (("op", "-"), ("op", "+")):
        at += 1
    depth, expect_term, after_power = 0, True, False
    while at < len(tokens):
        kind, value = tokens[at]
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
            at = _exponent(text, tokens, at + 1)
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
    if expect_term and len(tokens) > 1:
        raise UnitProblem(f"{text!r} is not a quantity: it ends in an operator")


def _exponent(text: str, tokens: list[tuple[str, str]], at: int) -> int:
    """Check the exponent after ``^``/``**`` (a number, signed, or ``(a/b)``); return the index after it."""
    closing = False
    if at < len(tokens) and tokens[at] == ("op", "("):
        closing, at = True, at + 1
    if at < len(tokens) and tokens[at] in (("op", "-"), ("op", "+")):
        at += 1
    if at >= len(tokens) or tokens[at][0] != "number":
        raise UnitProblem(f"{text!r} is not a quantity: an exponent must be a number, e.g. 'in^3'")
    if abs(float(tokens[at][1])) > MAX_EXPONENT:
        raise UnitProblem(f"{text!r}: the exponent {tokens[at][1]} is larger than {MAX_EXPONENT}")
    at += 1
    if closing:
        if at + 1 < len(tokens) and tokens[at] == ("op", "/") and tokens[at + 1][0] == "number":
            if float(tokens[at + 1][1]) == 0:
                raise UnitProblem(f"{text!r}: an exponent divides by zero")
            at += 2
        if at >= len(tokens) or tokens[at] != ("op", ")"):
            raise UnitProblem(f"{text!r} is not a quantity: unbalanced parentheses in an exponent")
        at += 1
    return at


def bounded(value: float, text: object) -> float:
    """``value`` if it is finite and at most :data:`MAX_MAGNITUDE` in size.

    Parameters
    ----------
    value : float
        A value in SI.
    text : object
        The value as written, for the message.

    Returns
    -------
    float
        ``value``.

    Raises
    ------
    UnitProblem
        If ``value`` is not finite or is larger than :data:`MAX_MAGNITUDE` in size.
    """
    if not math.isfinite(value):
        raise UnitProblem(f"{text!r} is not a finite number")
    if abs(value) > MAX_MAGNITUDE:
        raise UnitProblem(f"{text!r} is {value:.3g} in SI units, beyond the range of this tool "
                          f"(at most {MAX_MAGNITUDE:g} in size)")
    return value


def to_si(value: Any, unit: Unit) -> float:
    """The number, in ``unit``, that ``value`` means.

    Parameters
    ----------
    value : int, float or str
        A number (taken as already in ``unit``) or a string with a unit (``"10 in"``,
        ``"500 psi"``); a string without a unit is a number.
    unit : Unit
        The unit wanted (an FMU variable's), SI for the project's FMUs.

    Returns
    -------
    float
        Rounded to 15 significant digits after a conversion.

    Raises
    ------
    UnitProblem
        If ``value`` is a boolean or another type, if the string does not parse or its dimension
        is not ``unit``'s, or if the value is not finite or beyond :data:`MAX_MAGNITUDE`.
    """
    if isinstance(value, bool):
        raise UnitProblem(f"{value!r} is not a number")
    if isinstance(value, int):
        if abs(value) > MAX_MAGNITUDE:
            raise UnitProblem(f"{value!r} is beyond the range of this tool (at most {MAX_MAGNITUDE:g} in size)")
        return float(value)
    if isinstance(value, float):
        return bounded(value, value)
    if not isinstance(value, str):
        raise UnitProblem(f"{short_repr(value)} is not a number or a quantity such as '10 in'")
    return _text_to_si(value, unit)


@functools.lru_cache(maxsize=4096)
def _text_to_si(value: str, unit: Unit) -> float:
    """:func:`to_si` of a quantity as text; remembered, since a system changed by
    :meth:`~orchestrator.core.system.System.with_parameters` converts its texts again (a
    :class:`UnitProblem` is raised each time, not remembered)."""
    check_quantity(value.strip())
    import pint

    ureg = registry()
    try:
        quantity = ureg.Quantity(value.strip())
    except (pint.errors.PintError, SyntaxError, ValueError, TypeError, AttributeError, ArithmeticError,
            AssertionError) as e:
        raise UnitProblem(f"{value!r} is not a quantity pint understands ({type(e).__name__}: {e})") from None
    if not isinstance(quantity, ureg.Quantity):
        return bounded(float(quantity), value)
    if quantity.units == ureg.dimensionless:  # "1e-3": a number YAML read as text (it wants "1.0e-3"), in SI
        return bounded(float(quantity.magnitude), value)
    target = unit.pint_unit()
    try:
        # 15 significant digits drop the binary noise of the decimal factors ("57 us" is 5.7e-05,
        # not 5.6999999999999996e-05); they change a value by less than 1e-15 of itself.
        si = float(f"{float(quantity.to(target).magnitude) / unit.factor:.15g}")
    except (OverflowError, ValueError, ArithmeticError) as e:
        raise UnitProblem(f"{value!r} cannot be converted to {unit.name}: {e}") from None
    except pint.errors.DimensionalityError:
        expected = f"{unit.name}" if unit.name not in ("", "1") else "no unit"
        raise UnitProblem(f"{value!r} has the dimension {quantity.dimensionality}, but {expected} "
                          f"({target.dimensionality if not unit.dimensionless else 'dimensionless'}) "
                          f"is expected") from None
    except pint.errors.PintError as e:
        raise UnitProblem(f"{value!r} cannot be converted to {unit.name}: {e}") from None
    return bounded(si, value)


def short_repr(value: object) -> str:
    """``repr(value)``, cut short: a value as written can be large (a nested YAML list).

    Parameters
    ----------
    value : object
        Any value.

    Returns
    -------
    str
        At most 80 characters, ``...`` at the end where it was cut.
    """
    text = reprlib.repr(value)
    return text if len(text) <= 80 else text[:77] + "..."
