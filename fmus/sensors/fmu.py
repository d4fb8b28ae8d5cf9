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

from operator import attrgetter

from ..common.fmi_frame import SuiteSlave
from .core import AXES, InertialMeasurementUnit
from .parameters import PARAMETER_DEFAULTS, PARAMETERS, SENSORS, imu_from_parameters

_TRUE_TEXT = {"specific_force": "true specific force along body {a} (non-gravitational "
                                "acceleration (F_aero + T)/m)",
              "angular_rate": "true body angular rate about body {a} ({rate})"}
_RATE = {"x": "p", "y": "q", "z": "r"}


class Sensors(SuiteSlave):
    author = "f16sim"
    description = ("F-16 IMU, document section 10: accelerometer and gyroscope triads, each axis "
                   "y = K H{u(t - T)} + b(t - T) + n(t - T) (eq 80): dynamic filter, scale factor, "
                   "first-order Gauss-Markov bias, white noise, pure delay; seeded, optional sample "
                   "and hold")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._imu: InertialMeasurementUnit | None = None
        self._inputs = [f"{p.quantity}_{a}" for p in SENSORS for a in AXES]
        self._input_values = attrgetter(*self._inputs)  # the six true inputs in one call per step
        self._measured = [f"{name}_measured" for name in self._inputs]
        self._bias = [f"{p.name}_bias_{a}_truth" for p in SENSORS for a in AXES]
        self._scale = [f"{p.name}_scale_factor_{a}_truth" for p in SENSORS for a in AXES]

        for p in SENSORS:
            for a in AXES:
                self.declare_input(f"{p.quantity}_{a}", 0.0, p.unit,
                                   _TRUE_TEXT[p.quantity].format(a=a, rate=_RATE[a]))
        for p in SENSORS:
            for a in AXES:
                self.declare_output(f"{p.quantity}_{a}_measured", 0.0, p.unit,
                                    f"measured {p.quantity.replace('_', ' ')} along body {a} "
                                    f"(eq {p.output_equation})")
        for p in SENSORS:
            for a in AXES:
                self.declare_output(f"{p.name}_bias_{a}_truth", 0.0, p.unit,
                                    f"truth: the bias b(t - T) contained in {p.quantity}_{a}_measured")
        for p in SENSORS:
            for a in AXES:
                self.declare_output(f"{p.name}_scale_factor_{a}_truth", 1.0, "1",
                                    f"truth: the scale factor K of {p.quantity}_{a}_measured "
                                    "in this run (drawn or explicit)")

        self.declare_parameters(PARAMETERS)  # declared once, in core.py (see parameters.py)

    def initialize_model(self) -> None:
        setup = imu_from_parameters({name: getattr(self, name) for name in PARAMETER_DEFAULTS})
        initial = self.values(self._inputs)
        self._imu = InertialMeasurementUnit(setup.accel, setup.gyro, setup.seed, initial[:3],
                                            initial[3:], setup.scale_factors, setup.sample_period)
        for name, value in zip(self._scale, self._imu.scale_factors):
            setattr(self, name, value)
        self._publish()

    def step_model(self, current_time: float, step_size: float) -> None:
        true = self._input_values(self)
        self._imu.step(true[:3], true[3:], step_size)
        self._publish()

    def _publish(self) -> None:
        # The outputs are plain instance attributes (SuiteSlave.get_real reads them by name).
        outputs = vars(self)
        for axis, measured, bias in zip(self._imu.axes, self._measured, self._bias):
            outputs[measured] = axis.measured
            outputs[bias] = axis.bias_truth
