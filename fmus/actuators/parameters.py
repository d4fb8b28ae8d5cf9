"""The Actuators FMU's parameters -> the channels they describe: the one path from parameter values
to the six `ChannelParameters`, the delay model and the initial positions.

The FMU facade (fmu.py) calls `actuators_from_parameters` with its parameter values at
initialisation; the trim (orchestrator/analysis/trim.py, through a scenario's values) and the
linearisation take their limits and gains from `actuator_channels_from_parameters`. A parameter
left out takes its FMU default (`PARAMETER_DEFAULTS`: Table 1, the rest positions and the switches).
Every parameter is declared once (unit, description, range, default): the channels' as fields of
core.ChannelParameters, the initial positions and the switches below; `PARAMETERS` lists them
under their FMU names.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from ..common.parameters import FmuParameter, fmu_parameters, parameter, with_defaults
from .core import PADE, PARAMETER_FIELDS, TABLE_1, TRANSPORT, ChannelParameters


def rest_position(p: ChannelParameters) -> float:
    """Where a channel rests by default: 0 if the limits allow it, else the nearest limit."""
    return min(max(0.0, p.position_min), p.position_max)


@dataclass(frozen=True)
class ChannelStart:
    """Where one channel starts: the FMU parameter <channel>_initial_position ("{unit}": the
    channel's, rad or N). Its range, the positions the channel can rest at, depends on other
    parameters: `ChannelParameters.check_rest_position` checks it (in `actuators_from_parameters`,
    and in the core when a channel is set at rest there)."""

    initial_position: float = parameter(
        0.0, "{unit}", "position at rest at t = 0 (used when initial_position_from_command is false)")


@dataclass(frozen=True)
class ActuatorSwitches:
    """The two switches of the whole actuator system."""

    initial_position_from_command: bool = parameter(
        True, "1", "true: each channel starts at rest at its command at t = 0 (clipped); false: at "
        "its <channel>_initial_position")
    transport_delay: bool = parameter(
        False, "1", "false: first-order Pade delay (document eq 19); true: pure transport delay "
        "(ring buffer; needs a constant step)")


def _channel_parameters(p: ChannelParameters) -> tuple[FmuParameter, ...]:
    """Channel p's parameters <name>_<field> (Table 1 defaults), then its initial position."""
    context = f"{p.name}: {{}}"
    return (*fmu_parameters(p, f"{p.name}_", context=context),
            *fmu_parameters(ChannelStart(rest_position(p)), f"{p.name}_", owner=p, context=context))


# Every Actuators parameter, in the order the facade declares them: per channel of TABLE_1 its
# fields of core.ChannelParameters and its initial position, then the two switches.
PARAMETERS: tuple[FmuParameter, ...] = (*(q for p in TABLE_1 for q in _channel_parameters(p)),
                                        *fmu_parameters(ActuatorSwitches()))
PARAMETER_DEFAULTS: dict[str, float | bool] = {q.name: q.default for q in PARAMETERS}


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
    """The channels, delay model and initial positions of these parameter values, validated: an
    initial position the channel cannot rest at raises ParameterError naming it (unless the
    channels start from the command)."""
    p = _complete(values)
    channels = actuator_channels_from_parameters(p)
    positions = tuple(p[f"{row.name}_initial_position"] for row in TABLE_1)
    if not p["initial_position_from_command"]:
        for channel, position in zip(channels, positions):
            channel.check_rest_position(position)
    return ActuatorSetup(channels, TRANSPORT if p["transport_delay"] else PADE,
                         p["initial_position_from_command"], positions)
