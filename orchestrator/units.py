"""Unit strings in scenarios (``"10 in"``, ``"500 psi"``, ``"57 us"``) to SI numbers, with pint.

An FMU declares each variable's unit by name and defines the name by SI base-unit exponents
(``UnitDefinitions/Unit/BaseUnit``); the target of a conversion is built from those exponents,
so any FMU that defines its units is understood, whatever it calls them.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from typing import Any

BASE_UNITS = {"kg": "kilogram", "m": "meter", "s": "second", "A": "ampere", "K": "kelvin", "mol": "mole",
              "cd": "candela", "rad": "radian"}


@functools.lru_cache(maxsize=1)
def registry():
    """The pint unit registry (built once: it takes about half a second)."""
    import pint

    return pint.UnitRegistry()


@dataclass(frozen=True)
class Unit:
    """An FMU unit: its name and its SI base-unit exponents and factor."""

    name: str
    exponents: tuple[tuple[str, int], ...] = ()
    factor: float = 1.0

    @property
    def dimensionless(self) -> bool:
        return all(base == "rad" or power == 0 for base, power in self.exponents)

    def pint_unit(self):
        ureg = registry()
        unit = ureg.dimensionless
        for base, power in self.exponents:
            if power:
                unit = unit * getattr(ureg, BASE_UNITS[base]) ** power
        return unit

    def same_dimension(self, other: "Unit") -> bool:
        return {b: p for b, p in self.exponents if p} == {b: p for b, p in other.exponents if p}


_DIMENSIONS = {"[mass]": "kg", "[length]": "m", "[time]": "s", "[current]": "A", "[temperature]": "K",
               "[substance]": "mol", "[luminosity]": "cd"}


def templated(template: str, signal: Unit) -> Unit:
    """The unit ``template`` means with ``M`` standing for ``signal``: ``"A/M"`` with m/s is
    A.s/m, named ``"A/(m/s)"``."""
    ureg = registry()
    name = signal.name if template == "M" or re.fullmatch(r"\w+", signal.name) else f"({signal.name})"
    quantity = (ureg.parse_expression(template, M=signal.factor * ureg.Quantity(1, signal.pint_unit()))
                * ureg.dimensionless).to_base_units()
    exponents = tuple((_DIMENSIONS[d], int(p)) for d, p in quantity.dimensionality.items())
    return Unit(re.sub(r"\bM\b", name, template), exponents, float(quantity.magnitude))


class UnitProblem(ValueError):
    """A value that is not a quantity of the expected dimension; the message says why."""


def to_si(value: Any, unit: Unit) -> float:
    """The number, in ``unit``, that ``value`` means.

    ``value`` is a number (taken as already in ``unit``) or a string with a unit (``"10 in"``,
    ``"500 psi"``); a string without a unit is a number. Raises :class:`UnitProblem` if the
    string does not parse or its dimension is not ``unit``'s.
    """
    if isinstance(value, bool):
        raise UnitProblem(f"{value!r} is not a number")
    if isinstance(value, (int, float)):
        return float(value)
    if not isinstance(value, str):
        raise UnitProblem(f"{value!r} is not a number or a quantity such as '10 in'")
    import pint

    ureg = registry()
    try:
        quantity = ureg.Quantity(value.strip())
    except (pint.errors.PintError, SyntaxError, ValueError, TypeError, AttributeError) as e:
        raise UnitProblem(f"{value!r} is not a quantity pint understands ({type(e).__name__}: {e})") from None
    if not isinstance(quantity, ureg.Quantity):
        return float(quantity)
    if quantity.unitless:  # "1e-3": a number YAML read as text (it wants "1.0e-3"), in SI
        return float(quantity.magnitude)
    target = unit.pint_unit()
    try:
        # 15 significant digits drop the binary noise of the decimal factors ("57 us" is 5.7e-05,
        # not 5.6999999999999996e-05); they change a value by less than 1e-15 of itself.
        return float(f"{float(quantity.to(target).magnitude) / unit.factor:.15g}")
    except pint.errors.DimensionalityError:
        expected = f"{unit.name}" if unit.name not in ("", "1") else "no unit"
        raise UnitProblem(f"{value!r} has the dimension {quantity.dimensionality}, but {expected} "
                          f"({target.dimensionality if not unit.dimensionless else 'dimensionless'}) "
                          f"is expected") from None
    except pint.errors.PintError as e:
        raise UnitProblem(f"{value!r} cannot be converted to {unit.name}: {e}") from None
