"""Unit strings in scenarios (``"10 in"``, ``"500 psi"``, ``"57 us"``) to SI numbers, with pint.

An FMU declares each variable's unit by name and defines the name by SI base-unit exponents
(``UnitDefinitions/Unit/BaseUnit``); the target of a conversion is built from those exponents,
so any FMU that defines its units is understood, whatever it calls them.

pint evaluates what it is given as an expression, so a value is first checked against a small
grammar (:func:`~orchestrator.core.quantity_text.check_quantity`, here too): an optional number,
then unit names, numbers, ``*``, ``/``, ``^`` or ``**`` with a small exponent, and balanced
parentheses, at most :data:`MAX_TEXT` characters. Numbers are finite, exponents at most
:data:`MAX_EXPONENT`, and a value in SI at most :data:`MAX_MAGNITUDE` in size: anything else gets
a clear error and never reaches pint.

pint takes most of a second to import and load its units, so it is loaded only for a text that
needs it: a number and one of the units of :data:`KNOWN_UNITS` (every unit the shipped scenarios
write) is the number times pint's own factor, the same float pint gives; a unit template of SI
base units (:func:`templated`) is worked out here, as pint would.
"""

from __future__ import annotations

import functools
import math
import re
import reprlib
from dataclasses import dataclass
from typing import Any

from .quantity_text import MAX_EXPONENT, MAX_PARENTHESES, MAX_TEXT, UnitProblem, check_quantity
from .quantity_text import tokens as _tokens

MAX_MAGNITUDE = 1e15
"""Largest size of a value in SI: beyond it no quantity of a servo system lies, and the
physics (``dp**2`` in the orifice law, say) would overflow or lose every digit."""

BASE_UNITS = {"kg": "kilogram", "m": "meter", "s": "second", "A": "ampere", "K": "kelvin", "mol": "mole",
              "cd": "candela", "rad": "radian"}
_DECIMAL = r"(?:0|[1-9]\d*)(?:\.\d*)?(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?"
_NUMBER = re.compile(rf"\s*(?P<sign>[-+]?)\s*(?P<number>{_DECIMAL})(?:\s*/\s*(?P<over>{_DECIMAL}))?")
"""A number as :func:`_known_to_si` reads it: signed, a fraction too (``5/32 in``)."""
_KNOWN_BY_DIMENSION = {
    (("m", 1),): {"in": 0.0254, "mm": 0.001, "cm": 0.01, "um": 1e-06, "nm": 1e-09, "m": 1.0, "ft": 0.30479999999999996},
    (("m", 2),): {"in^2": 0.00064516, "mm^2": 1e-06, "cm^2": 0.0001, "m^2": 1.0},
    (("m", 3),): {"in^3": 1.6387063999999996e-05, "cm^3": 1.0000000000000002e-06, "mm^3": 1e-09, "m^3": 1.0,
                  "L": 0.0010000000000000002, "mL": 1.0000000000000002e-06},
    (("kg", 1),): {"lb": 0.4535923700000001, "kg": 1.0, "g": 0.001},
    (("kg", 1), ("m", 1), ("s", -2)): {"lbf": 4.4482216152605005, "N": 1.0, "kN": 1000.0},
    (("kg", 1), ("m", -1), ("s", -2)): {"psi": 6894.7572931683635, "Pa": 1.0, "kPa": 1000.0, "MPa": 1000000.0,
                                        "bar": 100000.0},
    (("s", 1),): {"s": 1.0, "ms": 0.001, "us": 1e-06, "ns": 1e-09, "min": 60.0, "h": 3600.0},
    (("s", -1),): {"Hz": 1.0, "kHz": 1000.0, "MHz": 1000000.0},
    (("A", 1),): {"A": 1.0, "mA": 0.001, "uA": 1e-06},
    (("m", 1), ("s", -1)): {"in/s": 0.0254, "mm/s": 0.001, "m/s": 1.0},
    (("m", 1), ("s", -2)): {"m/s^2": 1.0, "in/s^2": 0.0254},
    (("m", 3), ("s", -1)): {"L/min": 1.666666666666667e-05, "m^3/s": 1.0, "in^3/s": 1.6387063999999996e-05,
                            "cm^3/s": 1.0000000000000002e-06},
    (("kg", 1), ("m", -1), ("s", -1)): {"Pa*s": 1.0, "lbf*s/in^2": 6894.7572931683635},
    (("kg", 1), ("m", -3)): {"lbf*s^2/in^4": 10686895.178201323, "kg/m^3": 1.0},
    (("kg", 1), ("s", -2)): {"N/m": 1.0, "lbf/in": 175.12683524647645},
    (("kg", 1), ("s", -1)): {"N*s/m": 1.0, "lbf*s/in": 175.12683524647645},
    (("m", -1), ("A", 1)): {"A/m": 1.0, "mA/in": 0.03937007874015749, "mA/(in/s)/s": 0.03937007874015749},
    (("m", -1), ("s", 1), ("A", 1)): {"A*s/m": 1.0, "A/(m/s)": 1.0, "mA*s/in": 0.03937007874015749,
                                      "mA/(in/s)": 0.03937007874015749},
    (("m", -1), ("s", 2), ("A", 1)): {"A*s/(m/s)": 1.0, "mA*s/(in/s)": 0.03937007874015749},
    (("m", -1), ("s", -1), ("A", 1)): {"A/m/s": 1.0},
    (("s", -1), ("A", 1)): {"A/s": 1.0, "mA/s": 0.001},
}
KNOWN_UNITS = {name: (dict(dimension), factor) for dimension, units in _KNOWN_BY_DIMENSION.items()
               for name, factor in units.items()}
"""Units as scenarios write them (no number in them but exponents) -> their SI base-unit exponents
and the factor to those that pint computes (``Quantity("1 <unit>").to(<SI>).magnitude``); a number
in such a unit is the number times the factor, as in pint (``tests/test_startup.py`` checks each)."""


@functools.lru_cache(maxsize=1)
def registry():
    """The pint unit registry (built once, when a text needs pint: it takes most of a second).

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
_ORDER = list(BASE_UNITS)
"""A templated unit's exponents in this order (a model description's ``BaseUnit`` attributes)."""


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
    name = signal.name if template == "M" or re.fullmatch(r"\w+", signal.name) else f"({signal.name})"
    exponents = _base_template(template, signal)
    exponents, factor = (exponents, 1.0) if exponents is not None else _pint_template(template, signal)
    return Unit(re.sub(r"\bM\b", name, template), tuple(sorted(exponents, key=lambda e: _ORDER.index(e[0]))), factor)


def _pint_template(template: str, signal: Unit) -> tuple[tuple[tuple[str, int], ...], float]:
    """:func:`templated`'s exponents and factor, by pint."""
    ureg = registry()
    quantity = (ureg.parse_expression(template, M=signal.factor * ureg.Quantity(1, signal.pint_unit()))
                * ureg.dimensionless).to_base_units()
    return tuple((_DIMENSIONS[d], int(p)) for d, p in quantity.dimensionality.items()), float(quantity.magnitude)


def _base_template(template: str, signal: Unit) -> tuple[tuple[str, int], ...] | None:
    """The exponents of ``template`` (SI base units, ``M`` and ``1``, ``*``, ``/``, ``^``
    integers, parentheses) with ``M`` an SI ``signal`` (factor 1, no radian, kg at most to the
    first power: pint's factor is then 1); None for another template, which pint works out."""
    if signal.factor != 1.0 or any(b == "rad" or (b == "kg" and abs(p) > 1) for b, p in signal.exponents if p):
        return None
    try:
        tokens, at = _tokens(template) + [("end", "")], 0
    except UnitProblem:
        return None

    def factor() -> dict | None:  # a unit, M or a bracket, to an integer power
        nonlocal at
        (kind, value), at = tokens[at], at + 1
        found = (product() if value == "(" else {b: p for b, p in signal.exponents if p} if value == "M" else
                 {value: 1} if kind == "name" and value in _ORDER[:-1] else {} if value == "1" else None)
        if value == "(":
            found, at = (found if tokens[at] == ("op", ")") else None), at + 1
        if found is not None and tokens[at][1] in ("^", "**"):
            power, at = tokens[at + 1][1], at + 2
            found = {b: p * int(power) for b, p in found.items()} if power.isdigit() and int(power) else None
        return found

    def product() -> dict | None:  # factors multiplied and divided, left to right
        nonlocal at
        found = factor()
        while found is not None and tokens[at][1] in ("*", "/"):
            sign, at = (1 if tokens[at][1] == "*" else -1), at + 1
            other = factor()
            for base, power in (other or {}).items():
                found[base] = found.get(base, 0) + sign * power
                if found[base] == 0:
                    del found[base]
            found = found if other is not None else None
        return found

    found = product()
    return tuple(found.items()) if found is not None and tokens[at][0] == "end" else None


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
    known = _known_to_si(value, unit)
    return known if known is not None else _pint_to_si(value, unit)


def _known_to_si(value: str, unit: Unit) -> float | None:
    """A number (or a fraction of two) alone, or in one of :data:`KNOWN_UNITS` of ``unit``'s
    dimension, in SI as pint gives it (an integer stays one until it is divided or multiplied,
    as in pint); None for anything else, which pint converts (or explains)."""
    text = value.strip()
    found = _NUMBER.match(text)
    if found is None:
        return None
    number, over = (None if w is None else int(w) if w.isdigit() else float(w) for w in found.group("number", "over"))
    if over is not None:
        if not over:
            return None
        number = number / over
    number = -number if found["sign"] == "-" else number
    rest = text[found.end():].strip()
    if not rest:
        return bounded(float(number), value)
    if rest not in KNOWN_UNITS or KNOWN_UNITS[rest][0] != {b: p for b, p in unit.exponents if p}:
        return None
    try:
        si = float(f"{float(number * KNOWN_UNITS[rest][1]) / unit.factor:.15g}")
    except (OverflowError, ArithmeticError):
        return None
    return bounded(si, value)


def _pint_to_si(value: str, unit: Unit) -> float:
    """:func:`to_si` of a checked text, by pint."""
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
