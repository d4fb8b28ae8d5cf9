"""FMI facade of the environment: declares the variables, calls `core.EnvironmentModel`.

Inputs altitude (geopotential, m) and airspeed (m/s); outputs the ISA state, Mach, dynamic
pressure, Dryden turbulence u/v/w (body axes), gust rates p/q/r and the steady wind (NED); the
parameters: the fields of turbulence.TurbulenceParameters and core.EnvironmentParameters, declared
once there, under their names; parameters.py lists them.
"""
from __future__ import annotations

from ..common.fmi_frame import SuiteSlave
from ..common.steps import COMMUNICATION_STEP
from .atmosphere import MAX_ALTITUDE, MIN_ALTITUDE
from .core import INPUT_NAMES, OUTPUT_NAMES, EnvironmentModel, EnvironmentParameters, block_view
from .parameters import PARAMETER_DEFAULTS, PARAMETERS, environment_from_parameters
from .turbulence import MIN_FILTER_AIRSPEED

_OUTPUTS = {
    "temperature": ("K", "ISA static temperature T (eqs 36, 38, 40)"),
    "pressure": ("Pa", "ISA static pressure P (eqs 37, 39, 41)"),
    "density": ("kg/m3", "air density rho = P/(R T) (eq 42)"),
    "speed_of_sound": ("m/s", "speed of sound a = sqrt(gamma R T) (eq 44)"),
    "mach": ("1", "Mach number M = V/a (eq 45)"),
    "dynamic_pressure": ("Pa", "dynamic pressure qbar = rho V^2/2 of the airspeed input (eq 43)"),
    "turbulence_u": ("m/s", "Dryden turbulence velocity along body x (u_turb, eq 46)"),
    "turbulence_v": ("m/s", "Dryden turbulence velocity along body y (v_turb, eq 47)"),
    "turbulence_w": ("m/s", "Dryden turbulence velocity along body z (w_turb, eq 48)"),
    "gust_p": ("rad/s", "turbulence roll rate p_gust of the air (MIL-HDBK-1797 H_p; p_rel = p - p_gust)"),
    "gust_q": ("rad/s", "turbulence pitch rate q_gust of the air (MIL-HDBK-1797 H_q; q_rel = q - q_gust)"),
    "gust_r": ("rad/s", "turbulence yaw rate r_gust of the air (MIL-HDBK-1797 H_r; r_rel = r - r_gust)"),
    "wind_north": ("m/s", "steady wind, north component (NED)"),
    "wind_east": ("m/s", "steady wind, east component (NED)"),
    "wind_down": ("m/s", "steady wind, down component (NED; zero: horizontal wind)"),
}


class Environment(SuiteSlave):
    author = "f16sim"
    requires = ("numpy", "scipy")
    description = ("F-16 environment, document sections 5-6: ISA atmosphere (eqs 31-45, standard "
                   "layers to 84.852 km), Dryden turbulence u/v/w and gust rates p/q/r "
                   "(MIL-HDBK-1797, seeded, Tustin at the step), steady wind (NED)")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._model: EnvironmentModel | None = None
        self.declare_input("altitude", 10.0, "m",
                           f"GEOPOTENTIAL altitude H above mean sea level, valid "
                           f"[{MIN_ALTITUDE:g}, {MAX_ALTITUDE:g}] m (ISA eqs 36-41 take geopotential "
                           "altitude; from geometric z: H = r0 z/(r0 + z), r0 = 6356766 m)",
                           min=MIN_ALTITUDE, max=MAX_ALTITUDE)
        self.declare_input("airspeed", 200.0, "m/s",
                           "true airspeed V (eqs 43, 45, 46-48); >= 0, the turbulence filters use "
                           f"max(V, {MIN_FILTER_AIRSPEED:g} m/s)", min=0.0)
        # Start values of the outputs (initial="exact"): their values after initialisation with
        # the default parameters and inputs.
        defaults = EnvironmentParameters()
        at_start = EnvironmentModel(defaults)
        at_start.reset(self.altitude, self.airspeed, COMMUNICATION_STEP)
        for name in OUTPUT_NAMES:
            unit, text = _OUTPUTS[name]
            self.declare_output(name, at_start.outputs[name], unit, text)
        self.declare_parameters(PARAMETERS)  # declared once, in the cores (see parameters.py)
        self.exchange_block(INPUT_NAMES, OUTPUT_NAMES)  # the core's order (EnvironmentModel.step_block)
        self._views["core"] = block_view(self._values)

    def initialize_model(self) -> None:
        self._model = EnvironmentModel(environment_from_parameters(
            {name: getattr(self, name) for name in PARAMETER_DEFAULTS}))
        # The step size is unknown before the first step: the stationary draw assumes the suite's.
        self._model.reset(self.altitude, self.airspeed, COMMUNICATION_STEP)
        self._model.write_block(self._values)

    def step_model(self, current_time: float, step_size: float) -> None:
        self._model.step_block(self._views["core"], step_size)  # reads the inputs, writes the outputs
