"""Speed of the actuators: physics core alone vs the FMU through fmpy, side by side in one run.

    python benchmarks/bench_actuators.py [--steps 5000] [--repeats 7]

Reports microseconds per 1 ms step and the real-time factor (simulated time / wall time), medians
over the repeats; core and FMU are measured alternately so machine noise hits both alike.
"""
from __future__ import annotations

import time

from f16sim.fmus.actuators.core import CHANNEL_NAMES, TABLE_1, ActuatorSystem
from timing import H, arguments, core_and_fmu, report


def commands(k: int) -> list[float]:
    s = 0.05 if (k // 500) % 2 else -0.05  # a square wave: linear motion and rate limiting
    return [s, -s, s, s, -s, 60e3 + 1e6 * s]


def time_core(steps: int) -> float:
    system = ActuatorSystem(TABLE_1)
    system.reset_to_commands(commands(0))
    start = time.perf_counter()
    for k in range(steps):
        system.step(commands(k), H)
        system.positions, system.rates
    return time.perf_counter() - start


def main() -> None:
    args = arguments(__doc__)
    inputs = [f"{c}_cmd" for c in CHANNEL_NAMES]
    outputs = [n for c in CHANNEL_NAMES for n in (c, f"{c}_rate")]
    report(core_and_fmu("Actuators", time_core, inputs, outputs, commands, args.steps, args.repeats),
           args.steps)

if __name__ == "__main__":
    main()
