"""The Sensors FMU's parameters -> the IMU they describe: the one path from parameter values to the
two sensor chains, the seed, the explicit scale factors and the output sample period.

Every parameter is declared once in core.py (unit, description, range, default: field metadata of
ImuSettings, AccelerometerFilter, GyroscopeFilter, SensorParameters with the section 10.3 values
of ACCELEROMETER and GYROSCOPE, ExplicitScaleFactors); `PARAMETERS` lists them under their FMU
names, in the order the facade (fmu.py) declares them. The facade calls `imu_from_parameters` with
its parameter values at initialisation; an in-process tool calls the same function with a
scenario's values. A parameter left out takes its FMU default (`PARAMETER_DEFAULTS`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from ..common.errors import ParameterError
from ..common.parameters import FmuParameter, check_declared, declarations, fmu_parameters, with_defaults
from .core import (ACCELEROMETER, AXES, GYROSCOPE, AccelerometerFilter, ExplicitScaleFactors,
                   GyroscopeFilter, ImuSettings, SensorParameters, accelerometer, gyroscope)

SENSORS = (ACCELEROMETER, GYROSCOPE)
# Per sensor: the function that builds its chain and the dataclass of its filter's parameters.
FAMILIES = {"accel": (accelerometer, AccelerometerFilter), "gyro": (gyroscope, GyroscopeFilter)}

# Every Sensors parameter: the IMU-wide settings, the two filters, then per sensor its error chain
# and its explicit scale factors.
PARAMETERS: tuple[FmuParameter, ...] = (
    *fmu_parameters(ImuSettings()),
    *(q for s in SENSORS for q in fmu_parameters(FAMILIES[s.name][1](), f"{s.name}_")),
    *(q for s in SENSORS for q in (*fmu_parameters(s, f"{s.name}_"),
                                   *fmu_parameters(ExplicitScaleFactors(), f"{s.name}_scale_factor_",
                                                   owner=s))),
)
PARAMETER_DEFAULTS: dict[str, object] = {q.name: q.default for q in PARAMETERS}


@dataclass(frozen=True)
class ImuSetup:
    """What `core.InertialMeasurementUnit` is built from. SI units."""

    accel: SensorParameters  # validated
    gyro: SensorParameters  # validated
    seed: int
    scale_factors: tuple[float, ...] | None  # six explicit K (accel x y z, gyro x y z), None: drawn
    sample_period: float  # s, 0: every step


def imu_from_parameters(values: Mapping[str, object]) -> ImuSetup:
    """The IMU these parameter values describe, every value checked: one out of range raises
    ParameterError naming the parameter (e.g. accel_wn = -5 is outside the allowed range)."""
    p = with_defaults("Sensors", values, PARAMETER_DEFAULTS)
    check_declared(ParameterError, ImuSettings(**{f: p[f] for f in declarations(ImuSettings)}))
    chains = {}
    for s, (build, dynamics) in FAMILIES.items():
        fields = (*declarations(dynamics), *declarations(SensorParameters))
        chains[s] = build(**{f: p[f"{s}_{f}"] for f in fields})
    explicit = None
    if p["use_explicit_scale_factor"]:
        for s in FAMILIES:
            check_declared(ParameterError, ExplicitScaleFactors(*(p[f"{s}_scale_factor_{a}"] for a in AXES)),
                           prefix=f"{s}_scale_factor_")
        explicit = tuple(p[f"{s}_scale_factor_{a}"] for s in FAMILIES for a in AXES)
    return ImuSetup(chains["accel"], chains["gyro"], p["seed"], explicit, p["output_sample_period"])
