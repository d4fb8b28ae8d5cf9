"""Environment physics: ISA atmosphere, Dryden turbulence with angular gusts, steady wind.

Inputs (held over a step): geopotential altitude H (m) and true airspeed V (m/s).
Outputs (OUTPUT_NAMES, SI): temperature, pressure, density, speed of sound (eqs 36-44, atmosphere.py),
Mach number M = V / a (eq 45), dynamic pressure qbar = rho V^2 / 2 (eq 43), turbulence velocities
u, v, w in body axes (eqs 46-48) and gust rates p, q, r (MIL-HDBK-1797, turbulence.py), and the
steady wind as a NED vector.

Steady wind: speed W and the direction psi_w it blows FROM, clockwise from north (0 = from the north,
pi/2 = from the east), so the air moves towards psi_w + pi:
    wind_north = -W cos(psi_w),  wind_east = -W sin(psi_w),  wind_down = 0.
A linear wind shear (NASA/TM-2015-218675 check case 8) makes the speed a linear function of the
geometric altitude h (converted back from the geopotential input, common/earth.geometric_altitude):
W(h) = W + dW/dh (h - h_ref), negative where the wind blows the other way; dW/dh = 0 (the default)
is the steady wind.
The airframe rotates it into body axes (C_bn); the environment does not know the attitude.

Bad inputs raise InputError naming the input: altitude outside [-5000, 84852] m or NaN, airspeed
negative, NaN or infinite. V = 0 is allowed (Mach 0; the turbulence filters use 1 m/s).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..common.earth import geometric_altitude
from ..common.errors import InputError, ParameterError, check_finite, check_range
from ..common.parameters import check_declared, parameter
from ..common.steps import COMMUNICATION_STEP
from .atmosphere import isa_values
from .turbulence import DrydenTurbulence, TurbulenceParameters

INPUT_NAMES = ("altitude", "airspeed")  # the order `step` takes them
_N_INPUTS = len(INPUT_NAMES)  # the first output's slot in the values block
OUTPUT_NAMES = (
    "temperature", "pressure", "density", "speed_of_sound", "mach", "dynamic_pressure",
    "turbulence_u", "turbulence_v", "turbulence_w", "gust_p", "gust_q", "gust_r",
    "wind_north", "wind_east", "wind_down",
)


@dataclass(frozen=True)
class EnvironmentParameters:
    """Parameters of the environment. Field names are the FMU parameter names."""

    wind_speed: float = parameter(0.0, "m/s", "steady wind speed (zero by default)", low=0.0,
                                  high_open=True)
    wind_direction: float = parameter(0.0, "rad", "direction the steady wind blows FROM, clockwise "
                                      "from north (0 from the north, pi/2 from the east)")
    wind_shear: float = parameter(0.0, "1/s", "linear wind shear dW/dh: the wind speed changes by "
                                  "this much per metre of geometric altitude above "
                                  "wind_shear_altitude (same direction; 0: a steady wind)")
    wind_shear_altitude: float = parameter(0.0, "m", "geometric altitude at which the sheared "
                                           "wind's speed is wind_speed")
    turbulence: TurbulenceParameters = field(default_factory=TurbulenceParameters)

    def validate(self) -> "EnvironmentParameters":
        check_declared(ParameterError, self)
        check_finite(ParameterError, "wind_direction", self.wind_direction, "any finite angle in rad")
        check_finite(ParameterError, "wind_shear", self.wind_shear, "any finite value in 1/s")
        check_finite(ParameterError, "wind_shear_altitude", self.wind_shear_altitude, "a finite altitude in m")
        self.turbulence.validate()
        return self


def steady_wind_ned(speed: float, direction_from: float) -> tuple[float, float, float]:
    """NED wind vector (m/s) of a wind of `speed` blowing from `direction_from` (rad from north)."""
    # 0.0 - x rather than -x: no negative zeros in still air.
    return (0.0 - speed * math.cos(direction_from), 0.0 - speed * math.sin(direction_from), 0.0)


def check_airspeed(airspeed: float) -> float:
    return check_range(InputError, "airspeed", airspeed, 0.0, math.inf, "m/s", high_open=True)


class EnvironmentModel:
    """The environment at the aircraft: reset() at t = 0, then step() once per communication step.

    After either, `output_values` holds the value of every output (OUTPUT_NAMES order) at the end
    of the step, and `outputs` maps their names to them. Where the module is compiled, the model is
    an extension type (core.pxd) and the FMI step (`step_block`) one C call into it.
    """

    def __init__(self, params: EnvironmentParameters = EnvironmentParameters()):
        self.params = params.validate()
        self.turbulence = DrydenTurbulence(params.turbulence)
        self._wind = steady_wind_ned(params.wind_speed, params.wind_direction)
        self._wind_shear, self._wind_shear_altitude = params.wind_shear, params.wind_shear_altitude
        self.output_values: tuple[float, ...] = ()

    @property
    def outputs(self) -> dict[str, float]:
        """Every output by name (OUTPUT_NAMES), SI units."""
        return dict(zip(OUTPUT_NAMES, self.output_values))

    def reset(self, altitude: float, airspeed: float, step_size: float = COMMUNICATION_STEP) -> None:
        """Initial outputs for the inputs at t = 0; the turbulence filters start from their stationary
        distribution for this altitude, airspeed and step (or from zero, see TurbulenceParameters)."""
        air = isa_values(altitude)  # checks the altitude before the turbulence uses it
        check_airspeed(airspeed)
        self.turbulence.reset(altitude, airspeed, step_size)
        self._shear_wind(altitude)
        self._publish(air, airspeed)

    def step(self, altitude: float, airspeed: float, step_size: float) -> None:
        """Advance by step_size (s) with altitude (m, geopotential) and airspeed (m/s) held."""
        air = isa_values(altitude)
        if not 0.0 <= airspeed < math.inf:  # one comparison per step; the check gives the message
            check_airspeed(airspeed)
        self.turbulence.step(altitude, airspeed, step_size)
        if self._wind_shear != 0.0:
            self._shear_wind(altitude)
        self._publish(air, airspeed)

    def step_block(self, values, step_size: float) -> None:
        """One FMI step: advance by step_size (s) with the inputs read from the values block
        (INPUT_NAMES order), then write the outputs into it after them (OUTPUT_NAMES order;
        common/exchange.py)."""
        self.step(values[0], values[1], step_size)
        self.write_block(values)

    def write_block(self, values) -> None:
        """Write every output into its slot of the values block (OUTPUT_NAMES order, after the
        inputs)."""
        outputs = self.output_values
        for i in range(len(outputs)):
            values[_N_INPUTS + i] = outputs[i]

    def _shear_wind(self, altitude: float) -> None:
        """The sheared wind at geopotential altitude H (module docstring); none without shear."""
        if self._wind_shear != 0.0:
            self._wind = steady_wind_ned(self.params.wind_speed + self._wind_shear * (
                geometric_altitude(altitude) - self._wind_shear_altitude), self.params.wind_direction)

    def _publish(self, air: tuple, airspeed: float) -> None:
        """The outputs from the ISA values (isa_values) and the turbulence after a step."""
        temperature, pressure, density, speed_of_sound = air
        self.output_values = (temperature, pressure, density, speed_of_sound,
                              airspeed / speed_of_sound,  # eq 45
                              0.5 * density * airspeed * airspeed,  # eq 43
                              *self.turbulence.outputs, *self._wind)


def block_view(values):
    """`values`, a values block, as this module's step_block takes it fastest
    (common/exchange.py: made once per instance)."""
    return values
