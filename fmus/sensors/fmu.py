"""FMI facade of the IMU: declares the variables, calls `core.InertialMeasurementUnit`.

Variables (axes x, y, z = body axes FRD):
- inputs  specific_force_<a> (m/s2), angular_rate_<a> (rad/s): the true values
- outputs specific_force_<a>_measured, angular_rate_<a>_measured: the measurements;
          accel_bias_<a>_truth, gyro_bias_<a>_truth: the bias contained in each measurement;
          accel_scale_factor_<a>_truth, gyro_scale_factor_<a>_truth: the scale factor of this run
- parameters (section 10.3 defaults) accel_wn, accel_zeta, gyro_time_constant and, per sensor
  s in accel, gyro: s_scale_factor_tolerance, s_bias_time_constant, s_bias_sigma, s_noise_psd,
  s_delay, s_scale_factor_<a>; and seed, use_explicit_scale_factor, output_sample_period.
"""
from __future__ import annotations

from operator import attrgetter

from ..common.fmi_frame import SuiteSlave
from ..common.parameters import declarations
from .core import (ACCEL_WN, ACCEL_ZETA, ACCELEROMETER, AXES, DEFAULT_SEED, GYRO_TIME_CONSTANT,
                   GYROSCOPE, MAX_SEED, InertialMeasurementUnit, SensorParameters, accelerometer,
                   gyroscope)

_SENSORS = (ACCELEROMETER, GYROSCOPE)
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
        self._inputs = [f"{p.quantity}_{a}" for p in _SENSORS for a in AXES]
        self._input_values = attrgetter(*self._inputs)  # the six true inputs in one call per step
        self._measured = [f"{name}_measured" for name in self._inputs]
        self._bias = [f"{p.name}_bias_{a}_truth" for p in _SENSORS for a in AXES]
        self._scale = [f"{p.name}_scale_factor_{a}_truth" for p in _SENSORS for a in AXES]

        for p in _SENSORS:
            for a in AXES:
                self.declare_input(f"{p.quantity}_{a}", 0.0, p.unit,
                                   _TRUE_TEXT[p.quantity].format(a=a, rate=_RATE[a]))
        for p in _SENSORS:
            for a in AXES:
                self.declare_output(f"{p.quantity}_{a}_measured", 0.0, p.unit,
                                    f"measured {p.quantity.replace('_', ' ')} along body {a} "
                                    f"(eq {p.output_equation})")
        for p in _SENSORS:
            for a in AXES:
                self.declare_output(f"{p.name}_bias_{a}_truth", 0.0, p.unit,
                                    f"truth: the bias b(t - T) contained in {p.quantity}_{a}_measured")
        for p in _SENSORS:
            for a in AXES:
                self.declare_output(f"{p.name}_scale_factor_{a}_truth", 1.0, "1",
                                    f"truth: the scale factor K of {p.quantity}_{a}_measured "
                                    "in this run (drawn or explicit)")

        self.declare_parameter("seed", DEFAULT_SEED, "1",
                               "seed of the random streams (scale factors, biases, noise); the same "
                               "seed gives bit-identical outputs", min=0, max=MAX_SEED)
        self.declare_parameter("use_explicit_scale_factor", False, "1",
                               "false: each axis's scale factor is drawn once per run, uniform in "
                               "1 +- <sensor>_scale_factor_tolerance; true: <sensor>_scale_factor_<axis>")
        self.declare_parameter("output_sample_period", 0.0, "s",
                               "sample period of the outputs (sample and hold), a whole multiple of "
                               "the step; 0: every step", min=0.0)
        self.declare_parameter("accel_wn", ACCEL_WN, "rad/s",
                               "accelerometer natural frequency wn (eq 87, section 10.3.1)", min=0.0)
        self.declare_parameter("accel_zeta", ACCEL_ZETA, "1",
                               "accelerometer damping ratio zeta (eq 87, section 10.3.1)", min=0.0)
        self.declare_parameter("gyro_time_constant", GYRO_TIME_CONSTANT, "s",
                               "gyroscope dynamics time constant tau_gyro,d (eq 89, section 10.3.2)",
                               min=0.0)
        for p in _SENSORS:
            s = p.name
            for field, d in declarations(SensorParameters).items():
                self.declare_parameter(f"{s}_{field}", getattr(p, field), d.unit_of(p),
                                       d.description_of(p), min=d.fmi_min, max=d.fmi_max)
            for a in AXES:
                self.declare_parameter(f"{s}_scale_factor_{a}", 1.0, "1",
                                       f"{s}: scale factor K of axis {a}, used when "
                                       "use_explicit_scale_factor is true", min=0.0)

    def initialize_model(self) -> None:
        accel = accelerometer(self.accel_wn, self.accel_zeta, **self._chain_values("accel"))
        gyro = gyroscope(self.gyro_time_constant, **self._chain_values("gyro"))
        explicit = (self.values(f"{p.name}_scale_factor_{a}" for p in _SENSORS for a in AXES)
                    if self.use_explicit_scale_factor else None)
        initial = self.values(self._inputs)
        self._imu = InertialMeasurementUnit(accel, gyro, int(self.seed), initial[:3], initial[3:],
                                            explicit, float(self.output_sample_period))
        for name, value in zip(self._scale, self._imu.scale_factors):
            setattr(self, name, value)
        self._publish()

    def _chain_values(self, s: str) -> dict[str, float]:
        return {f: float(getattr(self, f"{s}_{f}")) for f in declarations(SensorParameters)}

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
