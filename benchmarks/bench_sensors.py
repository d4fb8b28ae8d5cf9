"""Speed of the Sensors (IMU): physics core alone vs the FMU through fmpy, side by side in one run.

    python benchmarks/bench_sensors.py [--steps 5000] [--repeats 7]

Reports microseconds per 1 ms step and the real-time factor (simulated time / wall time), medians
over the repeats; core and FMU are measured alternately so machine noise hits both alike. Both run
the default parameters (noise, bias, 2 ms delay, every step sampled), so the cost of drawing noise
in blocks is included; the share of the block draws alone is reported as well.
"""
from __future__ import annotations

import math
import statistics
import time

from f16sim.fmus.sensors.core import (
    ACCELEROMETER,
    AXES,
    DEFAULT_BLOCK_SIZE,
    BiasAndNoise,
    InertialMeasurementUnit,
    axis_generator,
)
from timing import H, arguments, core_and_fmu, report

INPUTS = [f"specific_force_{a}" for a in AXES] + [f"angular_rate_{a}" for a in AXES]
OUTPUTS = [f"{n}_measured" for n in INPUTS] + [f"{s}_bias_{a}_truth" for s in ("accel", "gyro")
                                               for a in AXES]


def true_inputs(k: int) -> list[float]:
    t = k * H
    return [0.3 * math.sin(3 * t), 0.0, -9.81, 0.1 * math.sin(2 * t), 0.02, 0.0]


def time_core(steps: int) -> float:
    imu = InertialMeasurementUnit(initial_specific_force=true_inputs(0)[:3])
    start = time.perf_counter()
    for k in range(steps):
        u = true_inputs(k)
        imu.step(u[:3], u[3:], H)
        imu.measured, imu.bias_truth
    return time.perf_counter() - start


def time_noise_blocks(steps: int) -> float:
    """Drawing the (bias, noise) blocks that `steps` steps of six axes consume."""
    source = BiasAndNoise(axis_generator(1, 0), ACCELEROMETER, H, 0.0)
    blocks = math.ceil(steps / DEFAULT_BLOCK_SIZE) * 6
    start = time.perf_counter()
    for _ in range(blocks):
        source.next_block()
    return time.perf_counter() - start


def main() -> None:
    args = arguments(__doc__)
    results = core_and_fmu("Sensors", time_core, INPUTS, OUTPUTS, true_inputs, args.steps, args.repeats,
                           extras={"noise": lambda: time_noise_blocks(args.steps)})
    noise_times = results.pop("noise")
    report(results, args.steps)
    noise = statistics.median(noise_times) / args.steps
    print(f"  noise blocks: {noise * 1e6:8.2f} us/step  "
          f"({100 * noise / (statistics.median(results['core']) / args.steps):.0f} % of the core step; "
          f"blocks of {DEFAULT_BLOCK_SIZE} samples, six axes)")

if __name__ == "__main__":
    main()
