"""Declared, checked parameters for the component models.

Each component has a frozen dataclass of parameters. Every field is declared with
:func:`param`, which records its SI unit, a description and the rule a physical value obeys.
:meth:`Parameters.problems` lists every rule broken (all of them, not the first one);
:meth:`Parameters.check` raises :class:`ParameterError` with that list. The FMU slaves and the
orchestrator both read the declarations, so a parameter's unit and description are written
once, here beside the physics.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from typing import Any, Callable, ClassVar, Sequence

from . import constants as k


@dataclass(frozen=True)
class Rule:
    """A condition a parameter value must meet, with the text that explains it.

    Parameters
    ----------
    test : callable
        ``test(value) -> bool``: whether ``value`` meets the rule.
    text : str
        What the rule asks, e.g. ``"must be > 0"``.
    minimum, maximum : float or None, optional
        The inclusive bounds the rule implies, if any (an FMU declares them as ``min``/``max``).
    choices : tuple of str, optional
        The values allowed, where the rule is a choice among names (:func:`one_of`): an FMU
        declares such a parameter as an FMI Enumeration whose items are these, numbered from 1.
    """

    test: Callable[[Any], bool]
    text: str
    minimum: float | None = None
    maximum: float | None = None
    choices: tuple[str, ...] = ()

    def __call__(self, value: Any) -> bool:
        return bool(self.test(value))

    def explain(self, value: Any) -> str:
        """What ``value`` breaks.

        Parameters
        ----------
        value : object
            A value the rule rejects.

        Returns
        -------
        str
            The bound it is beyond where the rule has two, else the rule's text.
        """
        if self.minimum is not None and self.maximum is not None and _finite(value):
            return f"must be >= {self.minimum:g}" if value < self.minimum else f"must be <= {self.maximum:g}"
        return self.text


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


POSITIVE = Rule(lambda v: _finite(v) and v > 0, "must be > 0")
NONNEGATIVE = Rule(lambda v: _finite(v) and v >= 0, "must be >= 0", minimum=0)
FINITE = Rule(_finite, "must be a finite number")


def at_least(limit: float) -> Rule:
    """Rule: the value is a finite number >= ``limit``.

    Parameters
    ----------
    limit : float
        The smallest value allowed.

    Returns
    -------
    Rule
        With ``minimum = limit``.
    """
    return Rule(lambda v: _finite(v) and v >= limit, f"must be >= {limit:g}", minimum=limit)


def between(low: float, high: float) -> Rule:
    """Rule: the value is a finite number from ``low`` to ``high``.

    Parameters
    ----------
    low, high : float
        The inclusive bounds.

    Returns
    -------
    Rule
        Whose explanation names the bound a value is beyond.
    """
    return Rule(lambda v: _finite(v) and low <= v <= high, f"must be from {low:g} to {high:g}", low, high)


MAX_PRESSURE = 1e9
"""The highest pressure a parameter may give [Pa] (10 000 bar): ten times any hydraulic system's, near
the oil's own bulk modulus, beyond which the oil models here mean nothing."""
GAUGE_PRESSURE = Rule(lambda v: _finite(v) and -k.ATMOSPHERIC_PRESSURE <= v <= MAX_PRESSURE,
                      f"must be a gauge pressure from {-k.ATMOSPHERIC_PRESSURE:g} Pa (vacuum at the standard "
                      f"atmosphere) to {MAX_PRESSURE:g} Pa", -k.ATMOSPHERIC_PRESSURE, MAX_PRESSURE)
"""A gauge pressure a component starts at or imposes: not below vacuum, not beyond :data:`MAX_PRESSURE`."""


def one_of(*choices: str) -> Rule:
    """Rule: the value is one of the given strings.

    Parameters
    ----------
    *choices : str
        The values allowed, in the order the message lists them.

    Returns
    -------
    Rule
        ``"must be one of 'a', 'b'"``, with ``choices``.
    """
    return Rule(lambda v: v in choices, "must be one of " + ", ".join(repr(c) for c in choices), choices=choices)


def param(default: Any, unit: str, description: str, rule: Rule = FINITE) -> Any:
    """Declare a parameter field of a :class:`Parameters` dataclass.

    Parameters
    ----------
    default : object
        The default value (SI).
    unit : str
        SI unit, ``"1"`` if dimensionless, ``""`` for integers and strings.
    description : str
        One line, for the model description and the documentation page.
    rule : Rule, optional
        What a physical value obeys (default: a finite number).

    Returns
    -------
    dataclasses.Field
        The field, with ``unit``, ``description`` and ``rule`` in its metadata.
    """
    return field(default=default, metadata={"unit": unit, "description": description, "rule": rule})


@dataclass(frozen=True)
class Problem:
    """One broken rule: which parameter, its value and unit, and what is wrong.

    Parameters
    ----------
    name : str
        The parameter's name.
    value : object
        Its value.
    unit : str
        Its unit (left out of the message if ``""`` or ``"1"``).
    text : str
        What is wrong, e.g. ``"must be > 0"``.
    """

    name: str
    value: Any
    unit: str
    text: str

    def __str__(self) -> str:
        shown = f"{self.value!r}" if isinstance(self.value, str) else f"{self.value:g}"
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        return f"{self.name} = {shown}{unit}: {self.text}"


class ParameterError(ValueError):
    """Raised for non-physical parameters; ``problems`` lists every one found.

    Parameters
    ----------
    component : str
        The component's name, which opens the message.
    problems : sequence of Problem
        Every broken rule.
    """

    def __init__(self, component: str, problems: Sequence[Problem]):
        self.component = component
        self.problems = list(problems)
        super().__init__(f"{component}: " + "; ".join(str(p) for p in self.problems))


@dataclass(frozen=True)
class Parameters:
    """Base of the parameter dataclasses: checking and introspection.

    A subclass's fields are its parameters, each declared with :func:`param`: that declaration
    (unit, description, rule) is the parameter's documentation, which :meth:`declarations`
    gives to the FMU's model description and documentation page.
    """

    component: ClassVar[str] = "component"

    @classmethod
    def declarations(cls) -> list[dataclasses.Field]:
        """The parameter fields.

        Returns
        -------
        list of dataclasses.Field
            In declaration order, each with the metadata of :func:`param`.
        """
        return list(fields(cls))

    def problems(self) -> list[Problem]:
        """Every broken rule, first per field, then the component's cross-field checks.

        Returns
        -------
        list of Problem
            Empty if the parameters are physical. The cross-field checks run only when every
            field passes its own rule.
        """
        found = []
        for f in fields(self):
            value = getattr(self, f.name)
            rule: Rule = f.metadata["rule"]
            kind = f.type if isinstance(f.type, type) else {"int": int, "float": float, "str": str}.get(f.type)
            if kind is int and not (isinstance(value, int) and not isinstance(value, bool)):
                found.append(Problem(f.name, value, f.metadata["unit"], "must be an integer"))
            elif not rule(value):
                found.append(Problem(f.name, value, f.metadata["unit"], rule.explain(value)))
        if not found:
            try:
                found.extend(self._cross_checks())
            except ArithmeticError as e:  # a value so small or large that its powers under- or overflow
                name = self._most_extreme()
                unit = next(f.metadata["unit"] for f in fields(self) if f.name == name)
                found.append(Problem(name, getattr(self, name), unit,
                                     f"the model's arithmetic fails with it ({type(e).__name__}: {e}): a value this "
                                     f"far from its default is beyond what the model computes"))
        return found

    def _most_extreme(self) -> str:
        """The float field whose value is the most orders of magnitude from its default (the likely
        cause of an arithmetic failure)."""
        def distance(f) -> float:
            value, default = getattr(self, f.name), f.default
            if not (_finite(value) and _finite(default) and value and default):
                return -1.0
            return abs(math.log10(abs(value)) - math.log10(abs(default)))

        return max((f for f in fields(self) if isinstance(getattr(self, f.name), float)), key=distance).name

    def _cross_checks(self) -> list[Problem]:
        """Checks that involve several fields; run only when every field passes its own rule."""
        return []

    def check(self) -> "Parameters":
        """Check every rule.

        Returns
        -------
        Parameters
            ``self``, if every rule holds.

        Raises
        ------
        ParameterError
            Listing every problem of :meth:`problems`.
        """
        found = self.problems()
        if found:
            raise ParameterError(self.component, found)
        return self

    def replace(self, **changes: Any) -> "Parameters":
        """A copy with some fields changed (not checked).

        Parameters
        ----------
        **changes
            New values by field name.

        Returns
        -------
        Parameters
            A new object of the same class.
        """
        return dataclasses.replace(self, **changes)
