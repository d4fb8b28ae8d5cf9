"""Example flight-control law: pitch SAS with pitch-attitude hold, roll damper with bank-angle
hold, washed-out yaw damper. Pure Python, explicit state, no FMI imports.

Sign conventions are those of the airframe (orchestrator/analysis/linearize.py B matrix at 200 m/s, 1000 m):
a positive elevator pitches nose down (dq/dt per rad elevator < 0), a positive aileron rolls right
(dp/dt > 0), a positive rudder yaws left (dr/dt < 0). Hence, with errors e = measured - reference:

    elevator_cmd = pilot_elevator + K_q q_m + K_theta (theta - theta_ref) + K_i * integral(theta - theta_ref)
    aileron_cmd  = pilot_aileron  - K_p p_m - K_phi (phi - phi_ref)
    rudder_cmd   = pilot_rudder   + K_r (r_m - r_lowpass)      (washout r_m * T_w s / (T_w s + 1))
    nozzle_yaw_cmd, nozzle_pitch_cmd, thrust_cmd = the pilot's (passed through)

q_m, p_m, r_m are the measured (noisy, biased, delayed) IMU rates (rad/s); theta, phi the attitude
(rad). theta_ref is the pitch attitude at engagement (`engage`; the FMU engages at
initialisation, else the first step engages); phi_ref a parameter.
The rate biases are harmless: the attitude integrator absorbs the pitch one, the bank-angle hold
the roll one, the washout the yaw one. Gains and their derivation: README.md.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..common.errors import InputError, ParameterError, check_finite, check_range

PILOT_CHANNELS = ("aileron", "elevator", "rudder", "nozzle_yaw", "nozzle_pitch", "thrust")


GAIN_UNITS = {"pitch_rate_gain": "s", "pitch_attitude_gain": "1", "pitch_integral_gain": "1/s",
              "pitch_integral_limit": "rad", "roll_rate_gain": "s", "bank_angle_gain": "1",
              "yaw_rate_gain": "s"}


@dataclass(frozen=True)
class Gains:
    """Control-law gains (SI). Defaults derived in README.md from the linear model."""

    pitch_rate_gain: float = 0.05  # K_q: elevator rad per rad/s of measured pitch rate (s)
    pitch_attitude_gain: float = 0.5  # K_theta: elevator rad per rad of pitch-attitude error (1)
    pitch_integral_gain: float = 0.2  # K_i: elevator rad per rad.s of integrated error (1/s)
    pitch_integral_limit: float = 0.1  # |K_i * integral| bound (rad): anti-windup
    roll_rate_gain: float = 0.05  # K_p: aileron rad per rad/s of measured roll rate (s)
    bank_angle_gain: float = 0.5  # K_phi: aileron rad per rad of bank-angle error (1)
    yaw_rate_gain: float = 0.3  # K_r: rudder rad per rad/s of washed-out measured yaw rate (s)
    yaw_washout_time_constant: float = 1.0  # T_w (s)
    bank_angle_reference: float = 0.0  # phi_ref (rad)

    def validate(self) -> Gains:
        for name, unit in GAIN_UNITS.items():
            check_range(ParameterError, name, getattr(self, name), 0.0, 100.0, unit)
        check_range(ParameterError, "yaw_washout_time_constant", self.yaw_washout_time_constant,
                    1e-3, 1e3, "s")
        check_range(ParameterError, "bank_angle_reference", self.bank_angle_reference,
                    -math.pi / 2, math.pi / 2, "rad")
        return self


@dataclass
class ControllerState:
    """Explicit state: engaged flag, pitch reference (rad), integral of theta error (rad.s),
    low-pass of the measured yaw rate (rad/s; r_m minus it is the washed-out rate)."""

    engaged: bool = False
    pitch_attitude_reference: float = 0.0
    pitch_error_integral: float = 0.0
    yaw_rate_lowpass: float = 0.0


@dataclass(frozen=True)
class Measurements:
    """What the law reads at the sample time (rad/s, rad)."""

    roll_rate: float
    pitch_rate: float
    yaw_rate: float
    bank_angle: float
    pitch_attitude: float


class ControlLaw:
    """The discrete control law, sampled every step h; `step` returns the six commands."""

    def __init__(self, gains: Gains = Gains()):
        self.gains = gains.validate()
        self.state = ControllerState()

    def engage(self, m: Measurements) -> None:
        """Hold the pitch attitude of `m`, centre the washout on its yaw rate, clear the integral."""
        self.state = ControllerState(True, m.pitch_attitude, 0.0, m.yaw_rate)

    def step(self, m: Measurements, pilot: dict[str, float], h: float) -> dict[str, float]:
        """Commands (rad; thrust N) from the measurements and pilot commands at t; then advance
        the state over [t, t + h] (forward Euler integral, exact ZOH low-pass)."""
        g, s = self.gains, self.state
        for name, value in vars(m).items():
            check_finite(InputError, name, value, "a finite number")
        if not s.engaged:
            self.engage(m)
        pitch_error = m.pitch_attitude - s.pitch_attitude_reference
        integral_term = min(max(g.pitch_integral_gain * s.pitch_error_integral, -g.pitch_integral_limit),
                            g.pitch_integral_limit)
        commands = dict(pilot)
        commands["elevator"] = (pilot["elevator"] + g.pitch_rate_gain * m.pitch_rate
                                + g.pitch_attitude_gain * pitch_error + integral_term)
        commands["aileron"] = (pilot["aileron"] - g.roll_rate_gain * m.roll_rate
                               - g.bank_angle_gain * (m.bank_angle - g.bank_angle_reference))
        commands["rudder"] = pilot["rudder"] + g.yaw_rate_gain * (m.yaw_rate - s.yaw_rate_lowpass)
        # State update; the integral stops where its term saturates (anti-windup).
        if abs(g.pitch_integral_gain * s.pitch_error_integral) < g.pitch_integral_limit or \
                pitch_error * s.pitch_error_integral < 0.0:
            s.pitch_error_integral += pitch_error * h
        s.yaw_rate_lowpass += (1.0 - math.exp(-h / g.yaw_washout_time_constant)) * (m.yaw_rate - s.yaw_rate_lowpass)
        return commands
