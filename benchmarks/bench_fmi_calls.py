"""Cost of one FMI call through each export library: the f16sim library vs pythonfmu 0.7.0's.

    python benchmarks/bench_fmi_calls.py [--steps 5000] [--repeats 5] [--fmu Actuators]

The same FMU is built twice (fmus/export: `f16sim` and `pythonfmu` libraries) and instantiated
side by side in this process; fmi2SetReal (6 inputs), fmi2DoStep and fmi2GetReal (6 outputs) are
called through fmpy's ctypes functions, the libraries alternating every repeat so that machine
noise hits both alike. Reported: medians in microseconds per call, fmpy's ctypes call included.
"""
from __future__ import annotations

import argparse
import ctypes
import statistics
import tempfile
import time

from timing import machine

from f16sim.fmus.build import build_fmu
from f16sim.fmus.export import export_library
from f16sim.orchestrator.cosim.fmu_instance import FmuInstance

CALLS = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")


def timed_calls(instance: FmuInstance, steps: int, first_step: int) -> dict[str, float]:
    """Microseconds per call of each of CALLS, `steps` calls each, on the raw library functions."""
    md = instance.model_description
    inputs = [v.valueReference for v in md.modelVariables if v.causality == "input"][:6]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"][:6]
    library, component = instance.slave.dll, instance.slave.component
    in_refs, in_values = (ctypes.c_uint * len(inputs))(*inputs), (ctypes.c_double * len(inputs))(*[0.01] * len(inputs))
    out_refs, out_values = (ctypes.c_uint * len(outputs))(*outputs), (ctypes.c_double * len(outputs))()
    h = ctypes.c_double(1e-3)
    spent = {}
    start = time.perf_counter()
    for _ in range(steps):
        library.fmi2SetReal(component, in_refs, len(inputs), in_values)
    spent["fmi2SetReal"] = time.perf_counter() - start
    start = time.perf_counter()
    for k in range(first_step, first_step + steps):
        library.fmi2DoStep(component, ctypes.c_double(k * 1e-3), h, 1)
    spent["fmi2DoStep"] = time.perf_counter() - start
    start = time.perf_counter()
    for _ in range(steps):
        library.fmi2GetReal(component, out_refs, len(outputs), out_values)
    spent["fmi2GetReal"] = time.perf_counter() - start
    instance.time = (first_step + steps) * 1e-3
    return {call: seconds / steps * 1e6 for call, seconds in spent.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--fmu", default="Actuators")
    args = parser.parse_args()
    instances = {}
    for kind in ("f16sim", "pythonfmu"):
        path = build_fmu(args.fmu, tempfile.mkdtemp(prefix=f"bench_{kind}_"), library=export_library(kind)).path
        instances[kind] = FmuInstance(path, instance_name=kind).initialize()
    results = {kind: {call: [] for call in CALLS} for kind in instances}
    for repeat in range(args.repeats):
        for kind, instance in instances.items():
            for call, us in timed_calls(instance, args.steps, repeat * args.steps).items():
                results[kind][call].append(us)
    print(machine())
    print(f"{args.fmu}: {args.steps} calls x {args.repeats} repeats, us per call (median), fmpy ctypes included")
    print(f"{'library':10}" + "".join(f"{call:>14}" for call in CALLS))
    for kind, calls in results.items():
        print(f"{kind:10}" + "".join(f"{statistics.median(calls[call]):14.2f}" for call in CALLS))
    for instance in instances.values():
        instance.close()


if __name__ == "__main__":
    main()
