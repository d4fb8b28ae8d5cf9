"""The Actuators FMU's parameters -> the channels they describe: the one path from parameter values
to the six `ChannelParameters`, the delay model and the initial positions.

The FMU facade (fmu.py) calls `actuators_from_parameters` with its parameter values at
initialisation; the trim (orchestrator/analysis/trim.py, through a scenario's values) and the
linearisation take their limits and gains from `actuator_channels_from_parameters`. A parameter
left out takes its FMU default (`PARAMETER_DEFAULTS`: Table 1 and the switches the facade
declares).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from ..common.parameters import with_defaults
from .core import PADE, PARAMETER_FIELDS, TABLE_1, TRANSPORT, ChannelParameters


def rest_position(p: ChannelParameters) -> float:
    """Where a channel rests by default: 0 if the limits allow it, else the nearest limit."""
    return min(max(0.0, p.position_min), p.position_max)


# Every Actuators parameter and its default (the FMU's start value), in declaration order.
PARAMETER_DEFAULTS: dict[str, float | bool] = {
    **{name: value for p in TABLE_1 for name, value in
       [*((f"{p.name}_{f}", getattr(p, f)) for f in PARAMETER_FIELDS),
        (f"{p.name}_initial_position", rest_position(p))]},
    "initial_position_from_command": True,
    "transport_delay": False,
}


@dataclass(frozen=True)
class ActuatorSetup:
    """What `core.ActuatorSystem` is built and started from. SI units."""

    channels: tuple[ChannelParameters, ...]  # validated, in TABLE_1 order
    delay_model: str  # PADE or TRANSPORT
    initial_position_from_command: bool  # True: at rest at the command at t = 0
    initial_positions: tuple[float, ...]  # otherwise: at rest here (rad, thrust N)


def _complete(values: Mapping[str, object]) -> dict[str, object]:
    return with_defaults("Actuators", values, PARAMETER_DEFAULTS)


def actuator_channels_from_parameters(values: Mapping[str, object]) -> tuple[ChannelParameters, ...]:
    """The six channels (TABLE_1 order) these parameter values describe, validated: a value out of
    range raises ParameterError naming the parameter (e.g. elevator_position_max)."""
    p = _complete(values)
    return tuple(ChannelParameters(row.name, row.unit,
                                   **{f: p[f"{row.name}_{f}"] for f in PARAMETER_FIELDS}).validate()
                 for row in TABLE_1)


def actuators_from_parameters(values: Mapping[str, object]) -> ActuatorSetup:
    """The channels, delay model and initial positions of these parameter values."""
    p = _complete(values)
    return ActuatorSetup(actuator_channels_from_parameters(p),
                         TRANSPORT if p["transport_delay"] else PADE,
                         p["initial_position_from_command"],
                         tuple(p[f"{row.name}_initial_position"] for row in TABLE_1))
