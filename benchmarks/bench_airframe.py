"""Speed of the airframe, both aircraft data sets: physics core alone and the FMU through fmpy.

    python benchmarks/bench_airframe.py [--steps 5000] [--repeats 7]

Runs the document's scenario (section 11 set-up, default commands) with light time-varying
turbulence so every path of the model is exercised, once with the document's linear aerodynamics
and once with NASA's DaveML F-16 (tables, engine model; its inputs are its trim at the same speed
and altitude with the throttle moving). Reports microseconds per 1 ms step and the real-time
factor (simulated time / wall time), medians over the repeats; the four variants are measured in
turn within each repeat so machine noise hits them alike. The core figure includes computing all
outputs each step, as the FMU does; the 50 s document run is also timed on the core alone.
"""
from __future__ import annotations

import math
import statistics
import time

from f16sim.fmus.airframe.core import (
    DEFAULT_INPUTS,
    INPUT_NAMES,
    OUTPUT_NAMES,
    AirframeModel,
    document_scenario_commands,
)
from f16sim.fmus.airframe.nasa_f16 import nasa_f16_aircraft
from f16sim.orchestrator.cosim.fmu_instance import FmuInstance
from f16sim.orchestrator.analysis.trim import FlightCondition, trim
from timing import H, arguments, built, report, time_fmu

RHO = 1.225
COMMANDS = document_scenario_commands(RHO)
BASE = [COMMANDS.get(n, d) for n, d in zip(INPUT_NAMES, DEFAULT_INPUTS)]
TURBULENCE = INPUT_NAMES.index("turbulence_w")


def inputs(k: int, base: list[float] = BASE) -> list[float]:
    values = list(base)
    values[TURBULENCE] = 2.0 * math.sin(0.013 * k)
    return values


# NASA's F-16 at the document's speed and altitude, trimmed, the throttle moving around its trim.
NASA_TRIM = trim(FlightCondition(airspeed=200.0, altitude=10.0), nasa_f16_aircraft())
NASA_BASE = list(NASA_TRIM.inputs())
THROTTLE = INPUT_NAMES.index("throttle")


def nasa_inputs(k: int) -> list[float]:
    values = inputs(k, NASA_BASE)
    values[THROTTLE] = NASA_BASE[THROTTLE] * (1.0 + 0.5 * math.sin(0.007 * k))
    return values


def time_core(model: AirframeModel, steps: int, start: int, values=inputs) -> float:
    begin = time.perf_counter()
    for k in range(start, start + steps):
        model.step(values(k), H)
        model.output_values()
    return time.perf_counter() - begin


def time_core_integration_only(steps: int) -> float:
    model = AirframeModel(inputs=inputs(0))
    begin = time.perf_counter()
    for k in range(steps):
        model.step(inputs(k), H)
    return time.perf_counter() - begin


def main() -> None:
    args = arguments(__doc__)
    fmu_path = built("Airframe")
    variants = {  # label -> (core, FMU parameters, inputs)
        "document": (AirframeModel(inputs=inputs(0)), {}, inputs),
        "nasa_f16": (AirframeModel(nasa_f16_aircraft(), NASA_TRIM.initial_condition(),
                                   inputs=nasa_inputs(0)),
                     {"aircraft": "nasa_f16", **{f"initial_{f}": getattr(NASA_TRIM.initial_condition(), f)
                                                 for f in ("airspeed", "alpha", "theta", "z_D")}},
                     nasa_inputs),
    }
    results = {f"{name} {kind}": [] for name in variants for kind in ("core", "FMU")}
    fmus = {}
    try:
        for name, (_, parameters, values) in variants.items():
            fmus[name] = FmuInstance(fmu_path, instance_name=name).initialize(
                parameters=parameters, inputs=dict(zip(INPUT_NAMES, values(0))))
        for i in range(args.repeats):
            for name, (core, _, values) in variants.items():
                results[f"{name} core"].append(time_core(core, args.steps, i * args.steps, values))
                results[f"{name} FMU"].append(time_fmu(fmus[name], INPUT_NAMES, OUTPUT_NAMES, values,
                                                       args.steps, first=i * args.steps))
    finally:
        for fmu in fmus.values():
            fmu.close()
    document_runs = [time_core_integration_only(50_000) for _ in range(3)]
    report(results, args.steps)
    for name in variants:
        ratios = [f / c for f, c in zip(results[f"{name} FMU"], results[f"{name} core"])]
        print(f"{name}: FMU/core time ratio (paired runs) median {statistics.median(ratios):.2f}")
    ratios = [n / d for n, d in zip(results["nasa_f16 core"], results["document core"])]
    print(f"core nasa_f16/document time ratio (paired runs): median {statistics.median(ratios):.2f}")
    print(f"core, document run 50 s at 1 ms without outputs: median {statistics.median(document_runs):.2f} s "
          f"(of 3)")


if __name__ == "__main__":
    main()
