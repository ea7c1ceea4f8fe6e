"""The component types the orchestrator can use, read from the FMUs' model descriptions.

The orchestrator knows components only through their FMUs: variables by name, causality, type
and unit; TLM ports from the naming convention (DESIGN section 2: a port ``X`` is C-type if
``X.c`` and ``X.Zc`` are outputs and ``X.p``, ``X.q`` inputs, Q-type the other way round);
direct feed-through from ``ModelStructure/Outputs``; a Q-type port whose ``Zc`` input starts at 0
is optional (it may stay unconnected: the component then keeps an ideal boundary there, as a
valve's supply and tank ports P and T). Two further conventions make a component take part in
choosing the step:

- a parameter ``time_step`` [s]: the component runs at a fixed step; the orchestrator sets it to
  the master's step and checks the calculated parameter ``communication_step``;
- a calculated parameter ``wave_travel_time`` [s] with an integer parameter ``sections``: a line,
  whose section count follows from the step (``step: auto``, DESIGN section 3).

A unit-generic component (a source, a controller) declares the unit of each such variable as a
template in terms of the signal unit ``M`` in its model description's vendor annotation
(:mod:`.annotations`): ``<Tool name="servo-line"><Metadata><UnitTemplates><Template variable="Kp" unit="A/M"/>``.
A choice parameter (a line's ``friction``, a source's ``kind``) is an FMI Integer whose names the
same annotation lists (``<Metadata><Choices><Choice variable="kind"><Item name="step" value="2"/>``):
a scenario gives the name, the FMU gets the number.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from models.interface import OPTIONAL_PORT_IMPEDANCE

from .annotations import read_choices, read_unit_templates
from .units import Unit

PORT_VARIABLES = ("p", "q", "c", "Zc")


@dataclass(frozen=True)
class Variable:
    """One FMU variable as the orchestrator sees it.

    Attributes
    ----------
    name : str
        The structured name (``A.p``, ``supply_pressure``).
    causality : str
        FMI causality: ``parameter``, ``calculatedParameter``, ``input``, ``output``, ``local``, ...
    type : str
        FMI type: ``Real``, ``Integer``, ``Boolean`` or ``String``.
    unit : Unit or None
        Its unit as the model description defines it, ``None`` if it declares none.
    start : object
        The start value (float for a Real, int for an Integer, the name for a choice), or ``None``.
    description : str
    minimum, maximum : float or None
        The bounds the model description declares (``min``, ``max``), if any.
    items : dict[str, int]
        A choice parameter's names -> its values (an Integer whose names the vendor annotation
        lists, :func:`read_choices`); empty for the others.
    """

    name: str
    causality: str
    type: str
    unit: Unit | None
    start: object
    description: str
    minimum: float | None = None
    maximum: float | None = None
    """The bounds the model description declares (``min``, ``max``), if any."""
    items: dict[str, int] = field(default_factory=dict, hash=False)
    """A choice's names -> values (a scenario gives the name, the FMU takes the value)."""


@dataclass(frozen=True)
class ComponentType:
    """A component type: one FMU and what its model description says.

    Attributes
    ----------
    name : str
        The FMU's model name (``Line``, ``Servovalve``), as a scenario's ``type`` gives it.
    fmu : Path
        The ``.fmu`` file.
    description : str
    variables : dict[str, Variable]
        Every variable by name, in the model description's order.
    ports : dict[str, str]
        TLM port name -> ``"C"`` or ``"Q"`` (DESIGN section 2).
    feedthrough : dict[str, tuple of str]
        Output name -> the inputs it depends on directly (``ModelStructure/Outputs``).
    unit_templates : dict[str, str]
        Variable name -> its unit in terms of the signal unit M (``"A/M"``), from the vendor annotation.
    """

    name: str
    fmu: Path
    description: str
    variables: dict[str, Variable]
    ports: dict[str, str]
    feedthrough: dict[str, tuple[str, ...]]
    unit_templates: dict[str, str] = field(default_factory=dict)
    """Variable name -> its unit in terms of the signal unit M (``"A/M"``), from the vendor annotation."""

    def names(self, causality: str) -> list[str]:
        """The names of the variables of one FMI causality, in the model description's order.

        Parameters
        ----------
        causality : str
            ``"parameter"``, ``"calculatedParameter"``, ``"input"``, ``"output"``, ...

        Returns
        -------
        list of str
        """
        return [v.name for v in self.variables.values() if v.causality == causality]

    @property
    def parameters(self) -> list[str]:
        """The names of the parameters."""
        return self.names("parameter")

    @property
    def inputs(self) -> list[str]:
        """The names of the inputs (port variables too)."""
        return self.names("input")

    @property
    def outputs(self) -> list[str]:
        """The names of the outputs (port variables too)."""
        return self.names("output")

    @property
    def calculated(self) -> list[str]:
        """The names of the calculated parameters (a line's ``wave_travel_time``)."""
        return self.names("calculatedParameter")

    def max_of(self, name: str, default: float) -> float:
        """The declared maximum of variable ``name``, or ``default``.

        Parameters
        ----------
        name : str
            A variable, which need not exist.
        default : float
            What to return without a declared maximum (``math.inf``).

        Returns
        -------
        float
            In the variable's unit, SI.
        """
        v = self.variables.get(name)
        return v.maximum if v is not None and v.maximum is not None else default

    @property
    def optional_ports(self) -> list[str]:
        """The Q-type ports that may stay unconnected (a valve's P and T): their ``Zc`` input
        starts at 0, which no connected C-type component publishes, so the component sees that
        nothing is connected and keeps its own ideal boundary there."""
        return [p for p, kind in self.ports.items()
                if kind == "Q" and self.variables[f"{p}.Zc"].start == OPTIONAL_PORT_IMPEDANCE]

    def port_of(self, name: str) -> str | None:
        """The TLM port a variable belongs to.

        Parameters
        ----------
        name : str
            A variable name (``"A.p"``).

        Returns
        -------
        str or None
            The port (``"A"``), or ``None`` for a variable of no port (a signal).
        """
        port, _, var = name.rpartition(".")
        return port if port in self.ports and var in PORT_VARIABLES else None

    @property
    def signal_inputs(self) -> list[str]:
        """The inputs that belong to no TLM port (a valve's current ``i``)."""
        return [n for n in self.inputs if self.port_of(n) is None]

    @property
    def signal_outputs(self) -> list[str]:
        """The outputs that belong to no TLM port (a cylinder's position ``x``)."""
        return [n for n in self.outputs if self.port_of(n) is None]

    @property
    def fixed_step(self) -> bool:
        """Runs at a step set by the parameter ``time_step`` (a line or a volume)."""
        return "time_step" in self.parameters and "communication_step" in self.calculated

    @property
    def is_line(self) -> bool:
        """Chooses its section count from the step."""
        return self.fixed_step and "wave_travel_time" in self.calculated and "sections" in self.parameters

    @property
    def unit_generic(self) -> bool:
        """A source with no unit of its own (its outputs all have unit "1" and it has no ports):
        its "1"-unit parameters and outputs take the unit of the inputs it drives."""
        outs = [self.variables[n] for n in self.outputs]
        return not self.ports and bool(outs) and all(v.unit is not None and v.unit.name == "1" for v in outs)

    def unit_template(self, name: str) -> str | None:
        """The unit, in terms of the signal unit ``M``, of a "1"-unit variable of a generic
        component, as its model description's vendor annotation declares it.

        Parameters
        ----------
        name : str
            A variable of this type.

        Returns
        -------
        str or None
            The template (``"A/M"``), or ``None`` unless the variable's unit is "1" and it has one.

        Raises
        ------
        KeyError
            If the type has no variable ``name``.
        """
        v = self.variables[name]
        if v.unit is None or v.unit.name != "1":
            return None
        return self.unit_templates.get(name)


@dataclass
class Catalog:
    """Every component type found in a folder of FMUs, by model name.

    ``name in catalog`` and ``catalog[name]`` look a type up by its model name.

    Attributes
    ----------
    folder : Path
        The folder of ``.fmu`` files.
    types : dict[str, ComponentType]
        By model name.
    """

    folder: Path
    types: dict[str, ComponentType] = field(default_factory=dict)

    @classmethod
    def from_folder(cls, folder: Path, option: str = "--fmu-dir") -> "Catalog":
        """Read every ``*.fmu`` in ``folder`` (not its subfolders), in name order.

        Parameters
        ----------
        folder : Path
            The folder of FMUs (:func:`orchestrator.core.runner.default_fmu_dir`).
        option : str, optional
            Where the folder was given, for the messages (``--fmu-dir``, ``$SERVO_FMU_DIR``).

        Returns
        -------
        Catalog
            Its types; a later FMU of the same model name replaces an earlier one.

        Raises
        ------
        ~orchestrator.core.errors.ScenarioError
            Located at ``option``: the folder does not exist, is not a folder, cannot be read or
            holds no FMU; or an FMU in it cannot be read (each named).
        """
        from .errors import Location, Problem, ScenarioError

        def problem(message: str) -> Problem:
            return Problem(Location(option, None, str(folder)), message)

        hint = f"{option} names a folder of FMUs: build them with python build_fmus.py --dest DIR, or leave " \
               f"{option} out for build/fmus"
        try:
            if not Path(folder).is_dir():
                raise ScenarioError([problem(f"{'is not a folder' if Path(folder).exists() else 'does not exist'}; "
                                             f"{hint}")])
            fmus = sorted(p for p in Path(folder).glob("*.fmu") if p.is_file())
        except OSError as e:
            raise ScenarioError([problem(f"cannot be read ({e.strerror or e}); {hint}")]) from None
        if not fmus:
            raise ScenarioError([problem(f"holds no FMUs (*.fmu); {hint}")])
        catalog, problems = cls(Path(folder)), []
        for fmu in fmus:
            try:
                t = read_component_type(fmu)
            except Exception as e:  # noqa: BLE001 - FMPy raises what the archive or its XML makes it
                problems.append(problem(f"{fmu.name} cannot be read as an FMU ({type(e).__name__}: "
                                        f"{str(e)[:200] or 'no detail'}); rebuild it or move it away"))
                continue
            catalog.types[t.name] = t
        if problems:
            raise ScenarioError(problems)
        return catalog

    def __contains__(self, name: str) -> bool:
        return name in self.types

    def __getitem__(self, name: str) -> ComponentType:
        return self.types[name]


_DESCRIPTIONS: dict[tuple[str, int, int], object] = {}


def model_description(fmu: Path):
    """FMPy's model description of the ``.fmu`` file ``fmu``, read once per process and version
    of the file (the catalog reads it, the FMU backend instantiates from it): not to be changed."""
    from fmpy import read_model_description

    stat = Path(fmu).stat()
    key = (str(Path(fmu).resolve()), stat.st_mtime_ns, stat.st_size)
    if key not in _DESCRIPTIONS:
        _DESCRIPTIONS[key] = read_model_description(str(fmu))
    return _DESCRIPTIONS[key]


def read_component_type(fmu: Path) -> ComponentType:
    """Read one FMU's model description into a :class:`ComponentType`.

    Feed-through from ``ModelStructure/Outputs``: an output without a dependency list depends on
    every input. Unit templates: :func:`read_unit_templates`.

    Parameters
    ----------
    fmu : Path
        The FMU, read with FMPy.

    Returns
    -------
    ComponentType
    """
    md = model_description(fmu)
    choices = read_choices(fmu)
    units = {}
    for u in md.unitDefinitions:
        b = u.baseUnit
        exps = tuple((name, int(getattr(b, name) or 0)) for name in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                     if b is not None and getattr(b, name))
        units[u.name] = Unit(u.name, exps, float(b.factor) if b is not None and b.factor else 1.0)
    variables = {}
    for v in md.modelVariables:
        unit = units.get(v.unit) if v.unit else None
        if v.unit and unit is None:
            unit = Unit(v.unit)
        start = v.start
        if v.type == "Real" and start is not None:
            start = float(start)
        elif v.type == "Integer" and start is not None:
            start = int(start)
        items = choices.get(v.name, {}) if v.type == "Integer" else {}
        if items:  # a choice: its start by name
            start = next((name for name, value in items.items() if value == start), start)
        bounds = [float(b) if b is not None else None for b in (v.min, v.max)]
        variables[v.name] = Variable(v.name, v.causality, v.type, unit, start, v.description or "", *bounds,
                                     items=items)
    ports = {}
    for name in variables:
        port, _, var = name.rpartition(".")
        if not port or var != "c":
            continue
        names = [f"{port}.{x}" for x in PORT_VARIABLES]
        if not all(n in variables for n in names):
            continue
        caus = {x: variables[f"{port}.{x}"].causality for x in PORT_VARIABLES}
        if caus == {"p": "input", "q": "input", "c": "output", "Zc": "output"}:
            ports[port] = "C"
        elif caus == {"p": "output", "q": "output", "c": "input", "Zc": "input"}:
            ports[port] = "Q"
    inputs = [n for n, v in variables.items() if v.causality == "input"]
    feedthrough = {}
    for unknown in md.outputs:
        deps = unknown.dependencies
        feedthrough[unknown.variable.name] = tuple(inputs) if deps is None else tuple(
            d.name for d in deps if d.causality == "input")
    return ComponentType(md.modelName, Path(fmu), md.description or "", variables, ports, feedthrough,
                         read_unit_templates(fmu))
