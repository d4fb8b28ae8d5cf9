"""Speed of the full four-FMU co-simulation vs the same models in-process (the FMI overhead).

    python benchmarks/bench_cosim.py [--runs 5] [--duration 50] [--profile] [--scenario NAME]

The document scenario with moderate turbulence and the sensors on, at 1 ms (or any scenario by
name or path, as it is, e.g. nasa-f16-elevator-doublet-turbulence). FMI and monolithic
runs alternate so that machine noise hits both alike; medians are reported, and the FMI/monolithic
ratio is the median of the per-pair ratios. --profile adds where the time goes per FMU.
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time

from f16sim.fmus.build import build_fmu
from f16sim.orchestrator import master, scenario


def document_with_turbulence(duration: float) -> scenario.Scenario:
    sc = scenario.load("document")
    sc.duration = duration
    sc.parameters["Environment"]["turbulence_intensity"] = 2  # moderate
    return sc


def fly(sc, paths, mode, **kw):
    return master.simulate(sc.system, paths, duration=sc.duration, step=sc.step, commands=sc.commands,
                           parameters=sc.parameters, decimation=sc.decimation,
                           stop_conditions=sc.stop_conditions, mode=mode, **kw)


def profile(sc, paths, mode) -> dict[tuple[str, str], float]:
    """Seconds spent per component and call (set_inputs, step, get_live), by wrapping the bound calls."""
    totals: dict[tuple[str, str], float] = {}
    classes = (master.FmiComponent, master.InProcessComponent)
    originals = {cls: cls.bind for cls in classes}

    def timed_bind(self, *args):
        originals[type(self)](self, *args)
        for attr in ("set_inputs", "step", "get_live"):
            call, key = getattr(self, attr), (self.name, attr)
            totals[key] = 0.0

            def timed(*a, call=call, key=key):
                start = time.perf_counter()
                result = call(*a)
                totals[key] += time.perf_counter() - start
                return result
            setattr(self, attr, timed)

    for cls in classes:
        cls.bind = timed_bind
    try:
        result = fly(sc, paths, mode)
    finally:
        for cls, bind in originals.items():
            cls.bind = bind
    totals[("master", "total")] = result.wall_time
    return {k: v / result.steps for k, v in totals.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--duration", type=float, default=50.0)
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--scenario", help="a scenario instead of the document's in turbulence")
    args = parser.parse_args()
    if args.scenario:
        sc = scenario.load(args.scenario)
        sc.duration = args.duration
    else:
        sc = document_with_turbulence(args.duration)
    build_dir = tempfile.mkdtemp(prefix="bench_cosim_")
    paths = {m: build_fmu(m, build_dir).path for m in sc.system.components.values()}
    walls = {"fmi": [], "monolithic": []}
    for _ in range(args.runs):
        for mode in walls:
            result = fly(sc, paths, mode)
            assert result.stop_reason == "completed", result.stop_reason
            walls[mode].append(result.wall_time)
    steps = round(args.duration / sc.step)
    print(f"machine: {platform.machine()} {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"{args.duration:g} s at {sc.step * 1e3:g} ms, "
          + (f"scenario {sc.name}" if args.scenario else "moderate turbulence, sensors on"))
    for mode, times in walls.items():
        wall = statistics.median(times)
        print(f"{mode:>11}: {wall:6.2f} s wall  {wall / steps * 1e6:6.1f} us/step  real-time factor "
              f"{args.duration / wall:5.1f}  (median of {args.runs}; min {min(times):.2f} s)")
    ratios = [f / m for f, m in zip(walls["fmi"], walls["monolithic"])]
    print(f"FMI overhead (fmi / monolithic, paired runs): median {statistics.median(ratios):.2f}")
    if args.profile:
        for mode in walls:
            per_step = profile(sc, paths, mode)
            print(f"\nwhere the time goes, {mode} (us per step):")
            for (component, call), seconds in sorted(per_step.items(), key=lambda kv: -kv[1]):
                print(f"  {component:12} {call:10} {seconds * 1e6:7.1f}")


if __name__ == "__main__":
    main()
