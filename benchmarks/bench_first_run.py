"""The whole `f16sim run`, as a user types it: from empty caches, from a warm cache, and JSBSim's.

    python benchmarks/bench_first_run.py [--runs 3] [--scenario document] [--mode fmi] [--warm-only]

Each run is the command `f16sim run SCENARIO` (plots on) in a child process, timed from start to
exit: start-up, building or copying the FMUs, flying, writing the run folder and the plots.

- cold:        a fresh working folder and a fresh per-user cache (XDG_CACHE_HOME pointed at a new
               temporary folder): everything the first run after installation compiles and builds;
- new folder:  a fresh working folder, the cache the cold run left (the FMUs copied from it);
- warm:        the same working folder again (the FMUs in build/fmus up to date).

--warm-only leaves out the cold run: the two warm kinds take the user's own cache, filled first by
one run that is not timed.

Beside them, JSBSim's F-16 (pip install 'f16sim[bench]'; skipped with a message when missing)
flying the same duration at the scenario's step in a child process of its own, whole (start-up,
model load, trim, flight) and its flight loop alone (benchmarks/jsbsim_reference.py's set-up).

The three kinds alternate within each turn, so that machine noise hits all alike; medians over
the turns are reported with the CPU seconds of the child and its own children (user + system;
less sensitive than wall time to other work on the machine), the machine's load (`uptime`) before
and after, and what the cold run said about what it built (its stderr).
"""
from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

JSBSIM_REFERENCE = Path(__file__).with_name("jsbsim_reference.py")


def load() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def timed(command: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float, subprocess.CompletedProcess]:
    """(wall seconds, CPU seconds of the child and its children, the finished process)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed in {cwd}:\n{done.stderr[-3000:]}")
    return wall, cpu, done


def f16sim_command(scenario: str, mode: str) -> list[str]:
    return [sys.executable, "-m", "f16sim.orchestrator.cli", "run", scenario, "--mode", mode]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3, help="turns (each: cold, new folder, warm, JSBSim)")
    parser.add_argument("--scenario", default="document")
    parser.add_argument("--mode", choices=("fmi", "monolithic"), default="fmi")
    parser.add_argument("--warm-only", action="store_true",
                        help="no cold run: the warm kinds from the user's own cache (filled first, untimed)")
    args = parser.parse_args()

    from f16sim.orchestrator.scenario import schema
    sc = schema.load(args.scenario)
    try:
        import jsbsim  # noqa: F401
        have_jsbsim = True
    except ImportError:
        have_jsbsim = False

    base_env = {k: v for k, v in os.environ.items() if k not in ("F16SIM_BUILD_DIR", "MPLBACKEND")}
    kinds = ("new folder", "warm") if args.warm_only else ("cold", "new folder", "warm")
    walls = {k: [] for k in kinds} | ({"JSBSim whole": [], "JSBSim loop": []} if have_jsbsim else {})
    cpus = {k: [] for k in walls}
    said, compiled = "", []  # compiled: the kernel modules each cold run left in its cache
    print(f"load before: {load()}")
    with tempfile.TemporaryDirectory(prefix="bench_first_run_") as tmp:
        root = Path(tmp)
        command = f16sim_command(args.scenario, args.mode)
        if args.warm_only:
            (root / "prime").mkdir()
            timed(command, root / "prime", base_env)  # the user's cache holds this version's FMUs
        for turn in range(args.runs):
            if args.warm_only:
                env = base_env
            else:
                cache = root / f"cache-{turn}"
                cache.mkdir(mode=0o700)
                env = dict(base_env, XDG_CACHE_HOME=str(cache))
            for kind, folder in (("cold", root / f"cold-{turn}"), ("new folder", root / f"new-{turn}"),
                                 ("warm", root / f"new-{turn}")):
                if kind not in kinds:
                    continue
                folder.mkdir(exist_ok=True)
                wall, cpu, done = timed(command, folder, env)
                walls[kind].append(wall)
                cpus[kind].append(cpu)
                if kind == "cold":
                    said = done.stderr.strip()
                    compiled.append(len(list((cache / "f16sim" / "kernels").glob("[!.]*"))))
            if have_jsbsim:
                wall, cpu, done = timed([sys.executable, str(JSBSIM_REFERENCE), str(sc.step), str(sc.duration)],
                                        root, base_env)
                walls["JSBSim whole"].append(wall)
                cpus["JSBSim whole"].append(cpu)
                walls["JSBSim loop"].append(float(done.stdout.split()[-1]))
                cpus["JSBSim loop"].append(float("nan"))
    print(f"load after:  {load()}")
    print(f"machine: {platform.machine()} {os.cpu_count()} cores, Python {platform.python_version()}; "
          f"`f16sim run {args.scenario} --mode {args.mode}` ({sc.duration:g} s at {sc.step * 1e3:g} ms, "
          f"plots on); medians of {args.runs}")
    for kind, times in walls.items():
        cpu = statistics.median(cpus[kind])
        cpu_text = "" if cpu != cpu else f"  {cpu:6.1f} s CPU"
        print(f"{kind:>13}: {statistics.median(times):6.1f} s wall{cpu_text}  "
              f"(min {min(times):.1f}, max {max(times):.1f})")
    if have_jsbsim:
        for kind in kinds:
            ratio = statistics.median(a / b for a, b in zip(walls[kind], walls["JSBSim whole"]))
            print(f"{kind} / JSBSim whole (paired): {ratio:.1f}x")
    else:
        print("JSBSim: not installed, its runs are skipped (pip install 'f16sim[bench]')")
    if not args.warm_only:
        print(f"kernel modules the cold runs compiled: {', '.join(map(str, compiled))}")
        print("the cold run said:\n  " + "\n  ".join(said.splitlines()))


if __name__ == "__main__":
    main()
