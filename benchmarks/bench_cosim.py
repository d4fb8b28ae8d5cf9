"""Speed of the full four-FMU co-simulation vs the same models in-process, and vs JSBSim's F-16.

    python benchmarks/bench_cosim.py [--runs 5] [--duration 50] [--scenario NAME] [--earth wgs84]
    F16SIM_KERNELS=plain python benchmarks/bench_cosim.py     (the plain-Python physics; see fmus/kernels.py)

The document scenario with moderate turbulence and the sensors on, at 1 ms (or any scenario by
name or path, as it is, e.g. nasa-f16-elevator-doublet-turbulence). FMI (stepped by the master's C
stepper, or by its Python fallback where the stepper cannot be had: the line `step paths` says
which), monolithic and JSBSim runs alternate so that machine noise hits all alike; medians are
reported, and each ratio is the median of the per-turn ratios. Where the time of a step goes per
FMU: benchmarks/bench_instructions.py.

JSBSim (pip install 'f16sim[bench]', skipped with a message when missing): its F-16 as
benchmarks/jsbsim_reference.py sets it up, the same duration at the scenario's step; only the
stepping loop is timed, as only the run is timed here.

--earth wgs84 (or sphere): the same scenario also with the Airframe's earth_model set so, in the
same turns, and the round Earth's step cost relative to the flat one's (paired runs, per mode).
"""
from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile

from jsbsim_reference import jsbsim_flight

from f16sim.fmus import kernels
from f16sim.fmus.build import build_fmu
from f16sim.orchestrator.cosim import master
from f16sim.orchestrator.scenario import schema as scenario


def document_with_turbulence(duration: float) -> scenario.Scenario:
    sc = scenario.load("document")
    sc.duration = duration
    sc.parameters["Environment"]["turbulence_intensity"] = 2  # moderate
    return sc


def fly(sc, paths, mode, parameters=None, **kw):
    return master.simulate(sc.system, paths, duration=sc.duration, step=sc.step, commands=sc.commands,
                           parameters=parameters or sc.parameters, decimation=sc.decimation,
                           stop_conditions=sc.stop_conditions, mode=mode, **kw)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--duration", type=float, default=50.0)
    parser.add_argument("--scenario", help="a scenario instead of the document's in turbulence")
    parser.add_argument("--earth", choices=["wgs84", "sphere"],
                        help="also fly the scenario on this round Earth and compare the step costs")
    args = parser.parse_args()
    if args.scenario:
        sc = scenario.load(args.scenario)
        sc.duration = args.duration
    else:
        sc = document_with_turbulence(args.duration)
    build_dir = tempfile.mkdtemp(prefix="bench_cosim_")
    builds = [build_fmu(m, build_dir) for m in sorted(set(sc.system.components.values()))]
    paths = {b.name: b.path for b in builds}
    compiled = [b.name for b in builds if b.kernels.startswith("compiled")]
    kernel_paths = f"compiled in {len(compiled)} of {len(builds)} ({', '.join(compiled) or 'none'})"
    jsbsim_run = jsbsim_flight(args.duration, sc.step)
    walls = {mode: [] for mode in ("fmi", "monolithic")} | ({"JSBSim": []} if jsbsim_run else {})
    round_parameters = None
    if args.earth:
        round_parameters = {**sc.parameters, "Airframe": {**sc.parameters["Airframe"],
                                                          "earth_model": args.earth}}
        walls |= {f"{mode} {args.earth}": [] for mode in ("fmi", "monolithic")}
    took = {}  # mode -> the step path its runs took (RunResult.stepping)
    for _ in range(args.runs):
        for label in walls:
            if label == "JSBSim":
                walls[label].append(jsbsim_run())
                continue
            mode, _, earth_model = label.partition(" ")
            result = fly(sc, paths, mode, round_parameters if earth_model else None)
            assert result.stop_reason == "completed", result.stop_reason
            walls[label].append(result.wall_time)
            took[label] = result.stepping
    steps = round(args.duration / sc.step)
    print(f"machine: {platform.machine()} {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"{args.duration:g} s at {sc.step * 1e3:g} ms, "
          + (f"scenario {sc.name}" if args.scenario else "moderate turbulence, sensors on"))
    print(f"kernels: FMUs {kernel_paths}; in-process {kernels.in_process().describe()}")
    print(f"step paths: fmi {took['fmi']}; monolithic {took['monolithic']}")
    for label, times in walls.items():
        wall = statistics.median(times)
        print(f"{label:>17}: {wall:6.2f} s wall  {wall / steps * 1e6:6.1f} us/step  real-time factor "
              f"{args.duration / wall:5.1f}  (median of {args.runs}; min {min(times):.2f} s)")

    def paired(a: str, b: str) -> float:
        return statistics.median(x / y for x, y in zip(walls[a], walls[b]))
    print(f"FMI overhead (fmi / monolithic, paired runs): median {paired('fmi', 'monolithic'):.2f}")
    if args.earth:
        print(f"{args.earth} / flat step cost (paired runs): fmi {paired(f'fmi {args.earth}', 'fmi'):.2f}, "
              f"monolithic {paired(f'monolithic {args.earth}', 'monolithic'):.2f}")
    if jsbsim_run:
        print(f"time / JSBSim's (paired runs): fmi {paired('fmi', 'JSBSim'):.1f}x, "
              f"monolithic {paired('monolithic', 'JSBSim'):.1f}x")
    else:
        print("JSBSim: not installed, its side-by-side run is skipped (pip install 'f16sim[bench]')")


if __name__ == "__main__":
    main()
