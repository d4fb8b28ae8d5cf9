"""Real-time factor of the exported SSP archive in libcosim and fmpy's SSP master, beside ours.

    python benchmarks/bench_ssp.py [--runs 3] [--duration 10]

The document scenario (its constant base commands; exported with `f16sim export-ssp`), at 1 ms.
Our master (Jacobi and Gauss-Seidel, recording at the scenario's 100 Hz) runs in this process;
libcosim (stepping only, outputs read at the end) and fmpy-SSP (which reads every connector at
every step, by design) each in a child process (orchestrator/io/ssp_hosts.py). Wall time is the
stepping loop only, except for fmpy-SSP,
whose simulate_ssp includes instantiating and initialising the four FMUs (fmpy has no separate
loop): its figure is therefore slightly pessimistic. Medians over the runs.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import platform
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from f16sim.fmus.build import build_fmu
from f16sim.orchestrator.scenario import schema as scenario
from f16sim.orchestrator.cosim.master import simulate
from f16sim.orchestrator.io.ssp import export_ssp


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--duration", type=float, default=10.0)
    args = parser.parse_args()
    sc = scenario.load("document")
    sc = dataclasses.replace(sc, duration=args.duration)
    steps = round(sc.duration / sc.step)
    tmp = Path(tempfile.mkdtemp(prefix="bench_ssp_"))
    paths = {m: build_fmu(m, tmp).path for m in sc.system.components.values()}
    archive = export_ssp(tmp / "document.ssp", sc, build_dir=tmp)
    walls: dict[str, list[float]] = {k: [] for k in ("master jacobi", "master gauss-seidel",
                                                     "libcosim", "fmpy-SSP")}
    for _ in range(args.runs):
        for scheme in ("jacobi", "gauss-seidel"):
            r = simulate(sc.system, paths, duration=sc.duration, step=sc.step, commands=sc.commands,
                         parameters=sc.parameters, decimation=sc.decimation, scheme=scheme)
            walls[f"master {scheme}"].append(r.wall_time)
        for tool, key in (("libcosim", "libcosim"), ("fmpy", "fmpy-SSP")):
            out = tmp / f"{tool}.npz"
            subprocess.run([sys.executable, "-m", "f16sim.orchestrator.io.ssp_hosts", tool, str(archive),
                            str(steps), str(out), "--no-record"], check=True)
            with np.load(out) as data:
                walls[key].append(float(data["wall_time"]))
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}")
    print(f"document scenario, {sc.duration:g} s at {sc.step * 1e3:g} ms ({steps} steps), "
          f"median of {args.runs} runs")
    print(f"{'master':22} {'us/step':>9} {'real-time factor':>17}")
    for key, values in walls.items():
        wall = statistics.median(values)
        print(f"{key:22} {wall / steps * 1e6:9.1f} {sc.duration / wall:17.2f}")


if __name__ == "__main__":
    main()
