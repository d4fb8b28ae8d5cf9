"""Speed of the environment: physics core alone vs the FMU through fmpy, side by side in one run.

    python benchmarks/bench_environment.py [--steps 5000] [--repeats 7]

Reports microseconds per 1 ms step and the real-time factor (simulated time / wall time), medians
over the repeats; core and FMU are measured alternately so machine noise hits both alike. The
inputs change every step (a climb with varying airspeed), as in a coupled run, so the turbulence
filter coefficients and the ISA are recomputed at every step; the vectorised run (orchestrator/analysis/turbulence_spectra.py) used
for long statistical records is timed as well, for reference.
"""
from __future__ import annotations

import math
import time

from f16sim.fmus.environment.core import (
    OUTPUT_NAMES,
    EnvironmentModel,
    EnvironmentParameters,
)
from f16sim.fmus.environment.turbulence import (
    MODERATE,
    DrydenTurbulence,
    TurbulenceParameters,
)
from f16sim.orchestrator.analysis.turbulence_spectra import run_vectorised
from timing import H, arguments, core_and_fmu, report

PARAMETERS = {"turbulence_intensity": MODERATE, "seed": 1}


def inputs(k: int) -> list[float]:
    """altitude (m), airspeed (m/s): a climb from low to medium altitude with a speed oscillation."""
    return [50.0 + 0.4 * k, 180.0 + 40.0 * math.sin(k / 400)]


def time_core(steps: int) -> float:
    model = EnvironmentModel(EnvironmentParameters(turbulence=TurbulenceParameters(**PARAMETERS)))
    model.reset(*inputs(0))
    start = time.perf_counter()
    for k in range(steps):
        model.step(*inputs(k), H)
        model.outputs
    return time.perf_counter() - start


def time_vectorised(steps: int) -> float:
    turbulence = DrydenTurbulence(TurbulenceParameters(**PARAMETERS))
    turbulence.reset(300.0, 200.0, H)
    start = time.perf_counter()
    run_vectorised(turbulence, steps, 300.0, 200.0, H)
    return time.perf_counter() - start


def main() -> None:
    args = arguments(__doc__)
    results = core_and_fmu("Environment", time_core, ("altitude", "airspeed"), OUTPUT_NAMES, inputs,
                           args.steps, args.repeats, parameters=PARAMETERS,
                           extras={"vectorised run": lambda: time_vectorised(100 * args.steps)})
    report(results, {"core": args.steps, "FMU via fmpy": args.steps, "vectorised run": 100 * args.steps})

if __name__ == "__main__":
    main()
