"""FMI facade of the IMU: declares the variables, calls `core.InertialMeasurementUnit`.

Variables (axes x, y, z = body axes FRD):
- inputs  specific_force_<a> (m/s2), angular_rate_<a> (rad/s): the true values
- outputs specific_force_<a>_measured, angular_rate_<a>_measured: the measurements;
          accel_bias_<a>_truth, gyro_bias_<a>_truth: the bias contained in each measurement;
          accel_scale_factor_<a>_truth, gyro_scale_factor_<a>_truth: the scale factor of this run
- parameters (section 10.3 defaults) seed, use_explicit_scale_factor, output_sample_period,
  accel_wn, accel_zeta, gyro_time_constant and, per sensor s in accel, gyro:
  s_scale_factor_tolerance, s_bias_time_constant, s_bias_sigma, s_noise_psd, s_delay,
  s_scale_factor_<a>; each declared once in core.py (unit, description, range, default) and listed
  under its FMU name in parameters.py.
"""
from __future__ import annotations

from ..common.fmi_frame import SuiteSlave
from .core import AXES, InertialMeasurementUnit, block_layout, block_view, variable_names
from .parameters import PARAMETER_DEFAULTS, PARAMETERS, SENSORS, imu_from_parameters

_TRUE_TEXT = {"specific_force": "true specific force along body {a} (non-gravitational "
                                "acceleration (F_aero + T)/m)",
              "angular_rate": "true body angular rate about body {a} ({rate})"}
_RATE = {"x": "p", "y": "q", "z": "r"}


class Sensors(SuiteSlave):
    author = "f16sim"
    requires = ("numpy", "scipy")
    description = ("F-16 IMU, document section 10: accelerometer and gyroscope triads, each axis "
                   "y = K H{u(t - T)} + b(t - T) + n(t - T) (eq 80): dynamic filter, scale factor, "
                   "first-order Gauss-Markov bias, white noise, pure delay; seeded, optional sample "
                   "and hold")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._imu: InertialMeasurementUnit | None = None
        # (input, measured, bias, scale factor) per axis: accelerometer x, y, z, gyroscope x, y, z
        names = [(p, a, variable_names(p, a)) for p in SENSORS for a in AXES]
        self._inputs = [true for _, _, (true, _, _, _) in names]

        for p, a, (true, _, _, _) in names:
            self.declare_input(true, 0.0, p.unit, _TRUE_TEXT[p.quantity].format(a=a, rate=_RATE[a]))
        for p, a, (_, measured, _, _) in names:
            self.declare_output(measured, 0.0, p.unit, f"measured {p.quantity.replace('_', ' ')} "
                                f"along body {a} (eq {p.output_equation})")
        for p, a, (_, measured, bias, _) in names:
            self.declare_output(bias, 0.0, p.unit, f"truth: the bias b(t - T) contained in {measured}")
        for p, a, (_, measured, _, scale) in names:
            self.declare_output(scale, 1.0, "1", f"truth: the scale factor K of {measured} in this "
                                "run (drawn or explicit)")

        self.declare_parameters(PARAMETERS)  # declared once, in core.py (see parameters.py)
        # the core's order (InertialMeasurementUnit.step_block)
        self.exchange_block(*block_layout([(p, a) for p in SENSORS for a in AXES]))
        self._views["core"] = block_view(self._values)

    def initialize_model(self) -> None:
        setup = imu_from_parameters({name: getattr(self, name) for name in PARAMETER_DEFAULTS})
        initial = self.values(self._inputs)
        self._imu = InertialMeasurementUnit(setup.accel, setup.gyro, setup.seed, initial[:3],
                                            initial[3:], setup.scale_factors, setup.sample_period)
        self._imu.write_block(self._values)  # the scale factors too

    def step_model(self, current_time: float, step_size: float) -> None:
        self._imu.step_block(self._views["core"], step_size)  # reads the true inputs, writes the outputs
