"""The Airframe FMU's parameters -> the models they describe: the one path from parameter values to
an `Aircraft`, an `InitialCondition`, gravity and the RK4 step.

The FMU facade (fmu.py) calls `airframe_from_parameters` with its parameter values at
initialisation; every in-process tool calls the same function with a scenario's values (trim,
scenario validation: orchestrator/scenario/schema.py), and the system description's wingspan binding
calls `wing_span_from_parameters` (orchestrator/cosim/system.py). A parameter left out takes its FMU
default (`PARAMETER_DEFAULTS`, the start values the facade declares), so a scenario's few
overrides give the aircraft the FMU would build.
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Mapping

from ..common.parameters import with_defaults
from .aircraft import Aircraft
from .aircraft_data import F16_DOCUMENT, FIELD_NAMES, STANDARD_GRAVITY, AircraftData
from .core import MAX_INTERNAL_STEP, InitialCondition
from .data_sets import build_aircraft
from .nasa_f16 import REFERENCE_CG

INITIAL_FIELDS = tuple(f.name for f in fields(InitialCondition))  # the initial_<field> parameters
_DEFAULT_INITIAL = InitialCondition()

# Every Airframe parameter and its default (the FMU's start value), in declaration order.
PARAMETER_DEFAULTS: dict[str, str | float] = {
    "aircraft": "document", "aero_model": "", "cg_position": REFERENCE_CG,
    **{name: getattr(F16_DOCUMENT, name) for name in FIELD_NAMES},
    "gravity": STANDARD_GRAVITY,
    **{f"initial_{name}": getattr(_DEFAULT_INITIAL, name) for name in INITIAL_FIELDS},
    "max_internal_step": MAX_INTERNAL_STEP,
}


@dataclass(frozen=True)
class AirframeSetup:
    """What `core.AirframeModel` is built from. SI units."""

    aircraft: Aircraft
    initial: InitialCondition
    gravity: float  # m/s^2
    max_internal_step: float  # s


def _complete(values: Mapping[str, object]) -> dict[str, object]:
    return with_defaults("Airframe", values, PARAMETER_DEFAULTS)


def aircraft_from_parameters(values: Mapping[str, object]) -> Aircraft:
    """The `Aircraft` the Airframe FMU flies with these parameter values (validated: a value out of
    range raises ParameterError naming the parameter)."""
    p = _complete(values)
    data = AircraftData(**{name: p[name] for name in FIELD_NAMES})
    return build_aircraft(p["aircraft"], data, p["cg_position"], p["aero_model"])


def airframe_from_parameters(values: Mapping[str, object]) -> AirframeSetup:
    """The aircraft, initial condition, gravity and largest RK4 step of these parameter values."""
    p = _complete(values)
    return AirframeSetup(aircraft_from_parameters(p),
                         InitialCondition(**{f: p[f"initial_{f}"] for f in INITIAL_FIELDS}),
                         p["gravity"], p["max_internal_step"])


def wing_span_from_parameters(values: Mapping[str, object]) -> float:
    """b (m) of the aircraft these parameters select: the document's wing_span, or the reference
    span of the DaveML aerodynamic model (nasa_f16: 30 ft = 9.144 m)."""
    return aircraft_from_parameters(values).wing_span
