"""Actuator physics: six identical channels, document section 4 (eqs 18-30, Table 1).

One channel, for a command u_cmd:

    u     = clip(u_cmd, position_min, position_max)                       (eqs 25-30)
    u_d   = delay(u): first-order Pade (1 - tau s/2)/(1 + tau s/2)        (eq 19)
            or a pure transport delay e^(-tau s) (ring buffer)
    x'' = wn^2 (gain u_d - x) - 2 zeta wn x'                              (eq 18)

with the rate x' held within +-rate_limit and the position x within [position_min, position_max]
by saturating integrators (limits inside the loop: no wind-up).

Discretisation: between limit events the linear part (delay state + second order) is advanced by
its exact zero-order-hold map (the command is held over a step, as a co-simulation master holds
it), so an unsaturated channel equals scipy.signal.cont2discrete(method="zoh") of the same transfer
function. While the rate limit is active the position moves at exactly +-rate_limit; the switch
into and out of the rate limit is resolved at the internal step (at most 1 ms).

State per channel (explicit): the delay state (Pade) or the delay line (transport), position,
rate. Units are SI: rad and rad/s for surfaces and nozzles, N and N/s for thrust.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.channels import ACTUATOR_CHANNELS
from ..common.delay import DelayLine
from ..common.errors import InputError, ParameterError, check_finite, check_range
from ..common.parameters import check_declared, declarations, parameter, required
from ..common.steps import MAX_INTERNAL_STEP  # larger steps are sub-stepped
from ..common.units import DEG

PADE = "pade"
TRANSPORT = "transport"
DELAY_MODELS = (PADE, TRANSPORT)


@dataclass(frozen=True)
class ChannelParameters:
    """Parameters of one actuator channel (one row of Table 1). SI units; see `unit`.

    Field names are the suffixes of the FMU parameters (`elevator_wn`, ...), so error messages
    name the variable a user sets.
    """

    name: str  # channel name: aileron, elevator, rudder, nozzle_yaw, nozzle_pitch, thrust
    unit: str  # position unit: "rad" or "N"
    # The FMU parameters <name>_<field>: unit, description, allowed range ("{unit}": rad or N).
    # position_max >= position_min: a range that depends on another field, checked in validate.
    position_min: float = required("{unit}", "lower position limit (Table 1)")
    position_max: float = required("{unit}", "upper position limit (Table 1)")
    rate_limit: float = required("{unit}/s", "rate limit magnitude (Table 1)",  # inf: none
                                 low=0.0, low_open=True)
    wn: float = required("rad/s", "natural frequency wn of the second-order actuator (eq 18, "
                         "Table 1)", low=0.0, low_open=True, high_open=True)
    zeta: float = required("1", "damping ratio zeta of the second-order actuator (eq 18, Table 1)",
                           low=0.0, high_open=True)
    delay: float = required("s", "command time delay tau (eqs 18-19, Table 1)", low=0.0,
                            high_open=True)
    gain: float = parameter(1.0, "1", "steady-state gain K (eq 18)", low=0.0, low_open=True,
                            high_open=True)

    @property
    def rate_unit(self) -> str:
        return f"{self.unit}/s"

    @property
    def rest_position_limits(self) -> tuple[float, float]:
        """The positions the channel can rest at: K u for a command u within the position limits,
        and within the stops (rad or N). A trim's control positions must lie here."""
        return (max(self.position_min, self.gain * self.position_min),
                min(self.position_max, self.gain * self.position_max))

    def check_rest_position(self, position: float) -> None:
        """Raise ParameterError naming <channel>_initial_position unless the channel can rest there."""
        low, high = self.rest_position_limits
        check_range(ParameterError, f"{self.name}_initial_position", position, low, high, self.unit)

    def validate(self) -> "ChannelParameters":
        """Raise ParameterError naming the first non-physical parameter; return self if all are fine."""
        n = self.name
        check_finite(ParameterError, f"{n}_position_min", self.position_min, "a finite position")
        check_range(ParameterError, f"{n}_position_max", self.position_max,
                    self.position_min, math.inf, self.unit, high_open=True)
        check_declared(ParameterError, self, prefix=f"{n}_")
        return self


PARAMETER_FIELDS = tuple(declarations(ChannelParameters))  # position_min, ..., gain

# Table 1 of the document (the text's eqs 18-22 use zeta 0.7 and tau 8 ms for all of
# surfaces and nozzles; Table 1 holds, see docs/deviations.md).
_SURFACE = dict(unit="rad", position_min=-25 * DEG, position_max=25 * DEG, rate_limit=80 * DEG,
                wn=75.0, zeta=0.6, delay=0.008)
_NOZZLE = dict(unit="rad", position_min=-15 * DEG, position_max=15 * DEG, rate_limit=60 * DEG,
               wn=75.0, zeta=0.7, delay=0.005)
_THRUST = dict(unit="N", position_min=1.0, position_max=130e3, rate_limit=50e3,
               wn=50.0, zeta=0.8, delay=0.012)

# The rows of Table 1 in ACTUATOR_CHANNELS order: three surfaces, two nozzles, the thrust.
TABLE_1: tuple[ChannelParameters, ...] = tuple(
    ChannelParameters(name, **row) for name, row in
    zip(ACTUATOR_CHANNELS, (_SURFACE, _SURFACE, _SURFACE, _NOZZLE, _NOZZLE, _THRUST), strict=True))
CHANNEL_NAMES = tuple(p.name for p in TABLE_1)


def linear_model(p: ChannelParameters, delay_model: str) -> tuple[np.ndarray, np.ndarray]:
    """Continuous (A, B) of the channel's linear part, state [z, x, x'] (delay, position, rate).

    Pade (tau > 0): z' = (2/tau)(u - z) and u_d = 2 z - u, which is (1 - tau s/2)/(1 + tau s/2) u.
    Transport delay or tau = 0: the second order is driven by its (already delayed) input
    directly, and z is unused (z' = 0, no coupling).
    """
    w2, c = p.wn**2, 2.0 * p.zeta * p.wn
    if delay_model == PADE and p.delay > 0.0:
        k = 2.0 / p.delay
        a = np.array([[-k, 0.0, 0.0], [0.0, 0.0, 1.0], [2.0 * p.gain * w2, -w2, -c]])
        b = np.array([k, 0.0, -p.gain * w2])
    else:
        a = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -w2, -c]])
        b = np.array([0.0, 0.0, p.gain * w2])
    return a, b


def variable_names(p: ChannelParameters) -> tuple[str, str, str]:
    """The Actuators FMU's variables of a channel: its command input, position and rate outputs."""
    return f"{p.name}_cmd", p.name, f"{p.name}_rate"


def block_layout(channels: tuple[ChannelParameters, ...]) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The values block of an ActuatorSystem of `channels` (common/exchange.py): the inputs, each
    channel's command; the outputs, each channel's position then rate (ActuatorSystem.step_block)."""
    names = [variable_names(p) for p in channels]
    return (tuple(command for command, _, _ in names),
            tuple(name for _, position, rate in names for name in (position, rate)))


class ActuatorChannel:
    """One rate- and position-limited second-order actuator with a command delay (eq 18).

    `position` (rad or N) and `rate` (rad/s or N/s) are the achieved values after the last step.
    Where the module is compiled, the channel is an extension type (core.pxd): its state, limits
    and step map are C doubles, and the system calls its step as a C function.
    """

    def __init__(self, params: ChannelParameters, delay_model: str = PADE,
                 max_internal_step: float = MAX_INTERNAL_STEP):
        if delay_model not in DELAY_MODELS:
            raise ParameterError(f"delay_model = {delay_model!r} is not one of {DELAY_MODELS}")
        self.params = params.validate()
        self.command_name, self.position_name, self.rate_name = variable_names(params)
        self.delay_model = delay_model
        self.max_internal_step = max_internal_step
        # The limits and gain as plain floats, read every sub-step (C doubles where compiled).
        self._low, self._high = params.position_min, params.position_max
        self._gain, self._rate_limit = params.gain, params.rate_limit
        a, b = linear_model(params, delay_model)
        self._a, self._b = a, b
        self._acceleration = (*a[2].tolist(), float(b[2]))  # row of x'' = f(z, x, x', u)
        self._uses_delay_line = delay_model == TRANSPORT and params.delay > 0.0
        self._maps: dict[float, tuple[tuple[float, ...], ...]] = {}
        self._delay_line: DelayLine | None = None
        self._step_size = math.nan  # the communication step the sub-steps below are planned for
        self.reset_to_command(0.0 if params.position_min <= 0.0 <= params.position_max
                              else params.position_min)

    # -- state -------------------------------------------------------------------------------------
    def reset_to_command(self, command: float) -> None:
        """Put the channel at rest where a constant `command` (after clipping) has brought it."""
        p = self.params
        self._check_command(command)
        u = min(max(command, p.position_min), p.position_max)
        self._delay_state = u  # z (Pade) at rest: the input itself
        self.position = min(max(p.gain * u, p.position_min), p.position_max)
        self.rate = 0.0
        self._rest_input = u
        self._delay_line = None  # rebuilt at the first step, when the step size is known

    def reset_to_position(self, position: float) -> None:
        """Put the channel at rest at `position`; the command history is taken as position / gain."""
        self.params.check_rest_position(position)
        self.reset_to_command(position / self.params.gain)

    # -- dynamics ------------------------------------------------------------------------------------
    def step(self, command: float, h: float) -> None:
        """Advance by `h` seconds with `command` held constant; sub-steps at most max_internal_step."""
        if command - command != 0.0:  # NaN or +-inf (inf - inf is NaN): the check says which
            self._check_command(command)
        u: float = min(max(command, self._low), self._high)
        if h != self._step_size:
            self._plan(h)
        dt: float = self._substep_size
        for _ in range(self._substeps):
            self._substep(self._delayed(u, dt) if self._uses_delay_line else u, dt)

    def _plan(self, h: float) -> None:
        """Sub-steps of a communication step h: as few as keep each at most max_internal_step, and
        the exact ZOH map of one of them."""
        self._substeps = max(1, math.ceil(h / self.max_internal_step - 1e-9))
        self._substep_size = h / self._substeps
        ((self._a_zz, _, _), (self._a_xz, self._a_xx, self._a_xv),
         (self._a_vz, self._a_vx, self._a_vv)) = self._discrete_map(self._substep_size)
        self._step_size = h

    def _check_command(self, command: float) -> None:
        if not math.isfinite(command):
            p = self.params
            raise InputError(f"{p.name}_cmd = {command} is not a finite number; allowed: any finite "
                             f"value, clipped to [{p.position_min:.6g}, {p.position_max:.6g}] {p.unit}")

    def _delayed(self, u: float, dt: float) -> float:
        line = self._delay_line
        if line is None:
            line = self._delay_line = DelayLine(self.params.delay, dt, self._rest_input)
        elif not math.isclose(line.sample_time, dt, rel_tol=1e-9):  # hosts jitter steps by ulps
            raise InputError(f"step size = {dt:.6g} s differs from the first step "
                             f"{line.sample_time:.6g} s; the transport delay of "
                             f"{self.params.name} needs a constant step (or use the Pade delay)")
        return line.push(u)

    def _discrete_map(self, dt: float) -> tuple[tuple[float, ...], ...]:
        """Ad of the exact ZOH map for a step dt (cached per step size).

        Keyed on dt rounded to 1e-12 s: hosts that jitter the step by a few ulps reuse one map
        instead of filling the cache (the map changes by ~1e-13 relative across such a jitter).
        """
        key = round(dt, 12)
        ad = self._maps.get(key)
        if ad is None:
            from ..common.lti import zoh  # scipy, imported at the first step: the channel names
            # and Table 1 are read without it (the system description, scenario validation)
            ad = self._maps[key] = tuple(map(tuple, zoh(self._a, self._b, key)[0].tolist()))
        return ad

    def _substep(self, u: float, dt: float) -> None:
        """One internal step of dt with the held (delayed) input u, by the map Ad(dt) of `_plan`.

        The `float` declarations make the locals C doubles where the module is compiled
        (fmus/kernels.py); in plain Python they are annotations only."""
        c_z: float; c_x: float; c_v: float; c_u: float  # noqa: E702
        z: float = self._delay_state
        x: float = self.position
        v: float = self.rate
        gain: float = self._gain
        limit: float = self._rate_limit
        # Advance the deviation from the equilibrium of the held input (z = u, x = K u, x' = 0):
        # the same map as Ad s + Bd u, since Bd u = (I - Ad) s_eq, but a channel at rest stays
        # exactly at rest instead of drifting by rounding.
        x_eq: float = gain * u
        dz: float = z - u
        dx: float = x - x_eq
        z_new: float = u + self._a_zz * dz
        x_new: float = x_eq + self._a_xz * dz + self._a_xx * dx + self._a_xv * v
        v_new: float = self._a_vz * dz + self._a_vx * dx + self._a_vv * v
        if abs(v) >= limit:
            # On the rate limit: stay there while the dynamics push further into it.
            c_z, c_x, c_v, c_u = self._acceleration
            if (c_z * z + c_x * x + c_v * v + c_u * u) * v > 0.0:
                v_new = v
                x_new = x + v * dt
        if abs(v_new) > limit:
            # Reaches the limit within this step: the position moves at most limit * dt.
            v_new = math.copysign(limit, v_new)
            x_new = x + min(max(x_new - x, -limit * dt), limit * dt)
        # Position stops: the position integrator saturates; reaching a stop ends the motion.
        if x_new >= self._high:
            x_new, v_new = self._high, 0.0
        elif x_new <= self._low:
            x_new, v_new = self._low, 0.0
        self._delay_state, self.position, self.rate = z_new, x_new, v_new


class ActuatorSystem:
    """The six channels U = [da, de, dr, dy, dz, T_E] (eq 24), each one ActuatorChannel."""

    def __init__(self, params: tuple[ChannelParameters, ...] = TABLE_1, delay_model: str = PADE):
        self.channels = tuple(ActuatorChannel(p, delay_model) for p in params)

    def reset_to_commands(self, commands) -> None:
        """Every channel at rest where its constant command has brought it."""
        for channel, command in zip(self.channels, commands, strict=True):
            channel.reset_to_command(command)

    def reset_to_positions(self, positions) -> None:
        """Every channel at rest at the given position."""
        for channel, position in zip(self.channels, positions, strict=True):
            channel.reset_to_position(position)

    def step(self, commands, h: float) -> None:
        """Advance all channels by `h` s with the commands (SI) held constant."""
        for channel, command in zip(self.channels, commands, strict=True):
            channel.step(command, h)

    def step_block(self, values, h: float) -> None:
        """One FMI step: advance all channels by `h` s with their commands read from the values
        block, then write their positions and rates into it (`block_layout`; common/exchange.py)."""
        channel: ActuatorChannel
        for k in range(len(self.channels)):
            channel = self.channels[k]
            channel.step(values[k], h)
        self.write_block(values)

    def write_block(self, values) -> None:
        """Write every channel's position and rate into its slots of the values block."""
        channel: ActuatorChannel
        n = len(self.channels)
        for k in range(n):
            channel = self.channels[k]
            values[n + 2 * k] = channel.position
            values[n + 2 * k + 1] = channel.rate

    @property
    def positions(self) -> list[float]:
        return [c.position for c in self.channels]

    @property
    def rates(self) -> list[float]:
        return [c.rate for c in self.channels]


def block_view(values):
    """`values`, a values block, as this module's step_block takes it fastest
    (common/exchange.py: made once per instance)."""
    return values
