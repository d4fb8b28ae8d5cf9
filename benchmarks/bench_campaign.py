"""Monte Carlo campaign throughput: runs per minute serially, on 1 and on 2 local Dask workers.

    python benchmarks/bench_campaign.py [--runs 24] [--repeats 5] [--duration 10] [--memory-runs 1000]

The bundled campaign scenario (monte-carlo-elevator-doublet: trim, doublet, moderate turbulence,
dispersed mass, inertia and stability, drawn seeds) with `--duration` s of flight per run. Both
LocalClusters (1 and 2 single-threaded worker processes) are started once and warmed up (each
worker builds its FMU instances in its first run and reuses them after); then the serial path, 1
worker and 2 workers alternate in every repeat with the same run flown alone (as `f16sim run`
flies it: fresh FMU instances, the scenario's own recording) and JSBSim's F-16 (the same flight
time at 1 ms in moderate turbulence, benchmarks/jsbsim_reference.py), so that machine noise hits all
alike. Reported: medians over the repeats of runs per minute (the campaign's whole wall time:
scheduling, the runs, writing the results) and the real-time factor per worker it gives (s of
flight per s of wall per worker), and the 2-worker/1-worker speed-up as the median of per-repeat
ratios. Then where a run's time goes, from the runs' own records (run_one): the run's wall time in
its worker; the share of it in the master's stepping loop (the simulation) and the time per run
outside it (the instances' reset, their initialisation, the parameters, the results); the run's
CPU time and the real-time factor that CPU time gives (what an unloaded core would reach: other
users' load on a shared machine stretches wall times, not CPU times); and the campaign's cost per
run outside the runs (scheduling, transfers, writing the results, idle workers at the end). The
comparison lines set a worker's run beside the run alone (its stepping loop, which `f16sim run`
reports, and its whole CPU time) and beside JSBSim (wall and CPU real-time factors), each a median
of per-repeat ratios. The step paths the workers' runs took are printed from campaign.json.
Every campaign's metrics are checked equal to the serial ones. `--memory-runs N`: then N runs of
1 s of flight on the 1-worker cluster, in campaigns of 100, the worker's resident memory after each.
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
import tomllib
from pathlib import Path

from jsbsim_reference import jsbsim_flight
from timing import machine

from f16sim.fmus.build import build_fmu
from f16sim.orchestrator import campaign
from f16sim.orchestrator.scenario import schema as scenario


def same_results(a: Path, b: Path) -> bool:
    """The two campaign folders hold the same metrics (bit for bit, execution columns aside)."""
    def rows(folder):
        return [{k: repr(v) for k, v in r.items() if k not in campaign.EXECUTION_COLUMNS}
                for r in campaign.read_metrics(folder)]
    return rows(a) == rows(b)


def time_breakdown(results: list, flight: float) -> str:
    """A run's wall time in its worker, the stepping loop's share of it, its CPU time and the
    real-time factor of that, and the campaign's time per run outside the runs (medians over the
    campaigns `results`)."""
    def median(f):
        return statistics.median(f(r.totals, r.cluster["workers"]) for r in results)
    run = median(lambda t, n: t["runs_wall_time_s"] / t["done"])
    share = median(lambda t, n: t["stepping_time_s"] / t["runs_wall_time_s"])
    set_up = median(lambda t, n: (t["runs_wall_time_s"] - t["stepping_time_s"]) / t["done"])
    cpu = median(lambda t, n: t["cpu_time_s"] / t["done"])
    outside = median(lambda t, n: (t["wall_time_s"] * n - t["runs_wall_time_s"]) / t["done"])
    return (f"run {run:.3f} s wall in its worker, {100 * share:.1f} % of it stepping "
            f"({1e3 * set_up:.1f} ms not: reset, initialisation, results); "
            f"CPU {cpu:.3f} s ({flight / cpu:.1f}x real time); {1e3 * outside:.0f} ms per run outside the runs")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # 24: a campaign has a fixed cost (the first runs scheduled, the last worker's tail) that a
    # few short runs do not outweigh, and the 2-worker speed-up would measure it instead of the
    # workers (docs/campaign.md).
    parser.add_argument("--runs", type=int, default=24, help="runs per campaign (default 24)")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--duration", type=float, default=10.0, help="s of flight per run")
    parser.add_argument("--memory-runs", type=int, default=0,
                        help="then this many 1 s runs on one worker, its memory every 100 (default: none)")
    args = parser.parse_args()
    for name in ("runs", "repeats", "duration"):
        if not getattr(args, name) > 0:
            parser.error(f"--{name} {getattr(args, name)}: must be > 0")
    from distributed import Client

    data = tomllib.loads((scenario.SCENARIO_DIR / "monte-carlo-elevator-doublet.toml").read_text())
    data["duration"] = args.duration
    data["campaign"]["runs"] = args.runs
    work = Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    build_dir = work / "fmus"
    for model in set(scenario.from_dict(data).system.components.values()):
        build_fmu(model, build_dir)

    clients, startup = {}, {}
    for n in (1, 2):
        start = time.perf_counter()
        cluster = campaign.local_cluster(n)
        clients[n] = Client(cluster)
        startup[n] = time.perf_counter() - start

    counter = iter(range(10**6))

    def fly(where: str):
        kwargs = {"serial": True} if where == "serial" else {"client": clients[int(where[0])]}
        result = campaign.run_campaign(data, out=work / f"c{next(counter)}", build_dir=build_dir,
                                       plots=False, **kwargs)
        assert result.totals["completed"] + result.totals["stopped"] == args.runs, result.totals
        return result

    alone_scenario = scenario.from_dict(data)
    alone_paths = {m: build_fmu(m, build_dir).path for m in set(alone_scenario.system.components.values())}

    def fly_alone() -> tuple[float, float, str]:
        """(stepping loop wall s, whole run CPU s, step path) of the run flown as f16sim run does."""
        cpu = time.thread_time()
        result = alone_scenario.simulate(alone_paths)
        return result.wall_time, time.thread_time() - cpu, result.stepping

    jsbsim_run = jsbsim_flight(args.duration, alone_scenario.step)
    labels = ["serial", "1 worker", "2 workers"]
    reference = fly("serial")
    for label in labels[1:]:
        fly(label)  # warm-up: instances built in every worker
    rates = {label: [] for label in labels}
    results = {label: [] for label in labels}
    alone, jsbsim = [], []
    for _ in range(args.repeats):
        for label in labels:
            result = fly(label)
            assert same_results(result.folder, reference.folder), label
            rates[label].append(result.totals["runs_per_minute"])
            results[label].append(result)
        alone.append(fly_alone())
        if jsbsim_run:
            jsbsim.append(jsbsim_run())
    memory = worker_memory(clients[1], data, work, build_dir, args.memory_runs) if args.memory_runs else []
    for client in clients.values():
        cluster = client.cluster
        client.close()
        cluster.close()

    print(machine())
    print(f"campaign: {args.runs} runs x {args.duration:g} s of flight at 1 ms (4 FMUs), "
          f"{args.repeats} repeats; LocalCluster start-up {startup[1]:.1f} s (1 worker), "
          f"{startup[2]:.1f} s (2 workers), not counted")
    for label in labels:
        r = rates[label]
        workers = results[label][0].cluster["workers"]
        print(f"{label:>10}: {statistics.median(r):7.1f} runs/min  (median of {len(r)}; "
              f"min {min(r):.1f}, max {max(r):.1f}; {60 / statistics.median(r):.2f} s per run); "
              f"{statistics.median(r) * args.duration / 60 / workers:.1f}x real time per worker")
    print("where a run's time goes (medians over the repeats):")
    for label in labels:
        print(f"{label:>10}: {time_breakdown(results[label], args.duration)}")
    ratios = [b / a for a, b in zip(rates["1 worker"], rates["2 workers"])]
    overhead = [s / a for s, a in zip(rates["serial"], rates["1 worker"])]
    print(f"2 workers / 1 worker (paired): median speed-up {statistics.median(ratios):.2f}; "
          f"serial / 1 worker: {statistics.median(overhead):.2f}")
    paths = {label: results[label][-1].totals.get("stepping", {}) for label in labels}
    print("step paths of the runs: " + "; ".join(f"{label} {paths[label]}" for label in labels)
          + f"; alone {alone[-1][2]}")
    worker_runs = [(r.totals["runs_wall_time_s"] / r.totals["done"], r.totals["cpu_time_s"] / r.totals["done"])
                   for r in results["1 worker"]]
    print(f"a run in 1 worker / the run alone (paired): wall {statistics.median(w / a[0] for (w, _), a in zip(worker_runs, alone)):.2f} "
          f"of its stepping loop ({statistics.median(a[0] for a in alone):.3f} s, what f16sim run reports), "
          f"CPU {statistics.median(c / a[1] for (_, c), a in zip(worker_runs, alone)):.2f} of its whole CPU time "
          f"({statistics.median(a[1] for a in alone):.3f} s)")
    if jsbsim:
        cpus = jsbsim_run.cpu_times
        print(f"JSBSim, the same {args.duration:g} s: {statistics.median(jsbsim):.3f} s wall "
              f"({args.duration / statistics.median(jsbsim):.1f}x real time), CPU {statistics.median(cpus):.3f} s "
              f"({args.duration / statistics.median(cpus):.1f}x); a run in 1 worker / JSBSim's (paired): "
              f"wall {statistics.median(w / j for (w, _), j in zip(worker_runs, jsbsim)):.2f}, "
              f"CPU {statistics.median(c / j for (_, c), j in zip(worker_runs, cpus)):.2f}")
    else:
        print("JSBSim: not installed, its side-by-side run is skipped (pip install 'f16sim[bench]')")
    if memory:
        growth = (memory[-1][1] - memory[0][1]) / (memory[-1][0] - memory[0][0])
        print("worker resident memory (runs done: MB): " + ", ".join(f"{n}: {rss / 2**20:.1f}" for n, rss in memory)
              + f"; {growth / 1024:.2f} kB per run from run {memory[0][0]} to {memory[-1][0]}")


def worker_memory(client, data: dict, work: Path, build_dir: Path, runs: int) -> list[tuple[int, int]]:
    """(runs done, the one worker's resident bytes) after each campaign of 100 runs of 1 s."""
    import psutil

    short = {**data, "duration": 1.0, "campaign": {**data["campaign"], "runs": 100}}
    samples = []
    for k in range(0, runs, 100):
        short["campaign"]["seed"] = 1000 + k  # other draws every campaign
        campaign.run_campaign(short, out=work / f"m{k}", build_dir=build_dir, plots=False, client=client)
        rss = client.run(lambda: psutil.Process().memory_info().rss)
        samples.append((k + 100, next(iter(rss.values()))))
    return samples


if __name__ == "__main__":
    main()
