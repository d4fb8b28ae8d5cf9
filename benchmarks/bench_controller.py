"""Speed of the example controller: control law alone vs the FMU through fmpy, side by side.

    python benchmarks/bench_controller.py [--steps 5000] [--repeats 7]

Reports microseconds per 1 ms step and the real-time factor (simulated time / wall time), medians
over the repeats; core and FMU are measured alternately so machine noise hits both alike.
"""
from __future__ import annotations

import math
import time

from f16sim.fmus.controller.core import PILOT_CHANNELS, ControlLaw, Measurements
from f16sim.fmus.controller.fmu import ATTITUDE_INPUTS, RATE_INPUTS
from timing import H, arguments, core_and_fmu, report

INPUTS = list(RATE_INPUTS) + list(ATTITUDE_INPUTS) + [f"pilot_{c}" for c in PILOT_CHANNELS]
OUTPUTS = [f"{c}_cmd" for c in PILOT_CHANNELS]


def values(k: int) -> list[float]:
    s = 0.02 * math.sin(0.01 * k)  # slowly varying rates and attitudes
    return [s, -s, 0.5 * s, 0.1 * s, 0.05 + s, 0.0, -0.02, 0.0, 0.0, 0.0, 13e3]


def time_core(steps: int) -> float:
    law = ControlLaw()
    start = time.perf_counter()
    for k in range(steps):
        v = values(k)
        law.step(Measurements(*v[:5]), dict(zip(PILOT_CHANNELS, v[5:])), H)
    return time.perf_counter() - start


def main() -> None:
    args = arguments(__doc__)
    report(core_and_fmu("Controller", time_core, INPUTS, OUTPUTS, values, args.steps, args.repeats),
           args.steps)


if __name__ == "__main__":
    main()
