"""A parameter declared once, next to the physics: unit, description and allowed range as
dataclass field metadata. The core's validation and the facade's FMI declaration both read it.

    @dataclass(frozen=True)
    class InitialCondition:
        airspeed: float = parameter(200.0, "m/s", "V0 ...", low=0.0, high_open=True)

    check_declared(ParameterError, self, prefix="initial_")         # in validate()

Each FMU lists its parameters once, in fmus/<model>/parameters.py, as `FmuParameter`s read from
these declarations (`fmu_parameters`), with the `*_from_parameters` function that builds the core
from their values; its facade declares them in one line, `self.declare_parameters(PARAMETERS)`
(fmi_frame.SuiteSlave), and passes its values to that function in `initialize_model`.

The range is the one `errors.check_range` checks, open or closed at each end; the FMI min/max
are its finite ends (FMI's min and max are closed: an open end such as mass > 0 is declared as
min = 0, and the core refuses 0 itself). A unit or description may name an attribute of the same
object in braces ("{unit}/s"): an actuator channel's rate is rad/s or N/s by its own `unit` field,
a sensor's description names its own section.
"""
from __future__ import annotations

import math
from dataclasses import MISSING, Field, dataclass, field, fields
from typing import Iterator, NamedTuple

from .errors import ModelError, ParameterError, check_range

_KEY = "f16sim.parameter"


@dataclass(frozen=True)
class Declaration:
    """What a parameter is: unit, description, allowed range [low, high] (either end open)."""

    unit: str
    description: str
    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False

    @property
    def bounded(self) -> bool:
        """Whether there is a range to check (not the whole real line, infinities included)."""
        return (math.isfinite(self.low) or math.isfinite(self.high) or self.low_open
                or self.high_open)

    @property
    def fmi_min(self) -> float | None:
        return self.low if math.isfinite(self.low) else None

    @property
    def fmi_max(self) -> float | None:
        return self.high if math.isfinite(self.high) else None

    def unit_of(self, owner) -> str:
        """The unit, with any {attribute} filled in from `owner` (an instance of the dataclass)."""
        return self.unit.format_map(_Attributes(owner))

    def description_of(self, owner) -> str:
        """The description, with any {attribute} (or {attribute:format}) filled in from `owner`."""
        return self.description.format_map(_Attributes(owner))

    def check(self, error: type[ModelError], name: str, value: float, unit: str | None = None) -> float:
        """`value` if within the range, else `error` naming `name`, the value and the range."""
        if self.bounded:
            check_range(error, name, value, self.low, self.high, self.unit if unit is None else unit,
                        low_open=self.low_open, high_open=self.high_open)
        return value


class _Attributes(dict):
    """str.format_map's view of an object: {name} is getattr(owner, name), properties included."""

    def __init__(self, owner):
        super().__init__()
        self._owner = owner

    def __missing__(self, key: str):
        return getattr(self._owner, key)


def parameter(default=MISSING, unit: str = "1", description: str = "", *, low: float = -math.inf,
              high: float = math.inf, low_open: bool = False, high_open: bool = False) -> Field:
    """A dataclass field with its Declaration (no default: a required field)."""
    if not description:
        raise ValueError("a declared parameter needs a description")
    return field(default=default, metadata={
        _KEY: Declaration(unit, description, low, high, low_open, high_open)})


def required(unit: str, description: str, **bounds) -> Field:
    """A declared field without a default (e.g. AircraftData's: a data set gives every value)."""
    return parameter(MISSING, unit, description, **bounds)


def declared(cls_or_field, name: str | None = None) -> Declaration:
    """The Declaration of field `name` of a dataclass (or of a dataclasses.Field)."""
    f = cls_or_field if name is None else next(f for f in fields(cls_or_field) if f.name == name)
    return f.metadata[_KEY]


def declarations(cls) -> dict[str, Declaration]:
    """Field name -> Declaration, in field order, of every declared field of a dataclass."""
    return {f.name: f.metadata[_KEY] for f in fields(cls) if _KEY in f.metadata}


def check_declared(error: type[ModelError], owner, prefix: str = "", skip=()) -> None:
    """Check every declared, bounded field of `owner` in field order (the FMU parameter name is
    prefix + field name); fields in `skip` are checked elsewhere (a range that depends on another
    field)."""
    for name, d in declarations(type(owner)).items():
        if name not in skip:
            d.check(error, prefix + name, getattr(owner, name), d.unit_of(owner))


class FmuParameter(NamedTuple):
    """One FMU parameter as its facade declares it: name, start value and Declaration, with the
    unit and description read for `owner` (the object whose attributes fill their {braces}); the
    FMU's description is `context` with the declared one in place of its "{}" (e.g. the channel
    it belongs to: "elevator: {}")."""

    name: str
    default: object
    declaration: Declaration
    owner: object
    context: str = "{}"

    @property
    def unit(self) -> str:
        return self.declaration.unit_of(self.owner)

    @property
    def description(self) -> str:
        return self.context.replace("{}", self.declaration.description_of(self.owner))


def fmu_parameters(values, prefix: str = "", owner=None, context: str = "{}") -> Iterator[FmuParameter]:
    """The declared fields of the dataclass instance `values` as FMU parameters prefix + field, in
    field order, each with its value in `values` as the default; `owner` fills the braces of units
    and descriptions (default: `values` itself), `context` frames each description."""
    for name, d in declarations(type(values)).items():
        yield FmuParameter(prefix + name, getattr(values, name), d, values if owner is None else owner,
                           context)


def with_defaults(component: str, values, defaults: dict) -> dict:
    """Every parameter of `defaults` (name -> the FMU's default), `values` over them, each value
    converted to its default's type (float, int, bool, str), as the FMU holds it; a name the
    component does not have raises ParameterError."""
    unknown = sorted(set(values) - set(defaults))
    if unknown:
        raise ParameterError(f"{component} has no parameter {unknown[0]!r}")
    return {name: type(default)(values[name]) if name in values else default
            for name, default in defaults.items()}
