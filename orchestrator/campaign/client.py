"""The client side of a campaign (`run_campaign`): a Dask LocalCluster (one single-threaded process
per core), an existing scheduler, or the serial path (the same run function, no Dask); results are
written as runs complete (store.CampaignWriter), so an interrupted campaign keeps its finished runs.
"""
from __future__ import annotations

import json
import math
import os
import time
import zlib
from dataclasses import asdict, dataclass, field, replace
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from ...fmus.build import DEFAULT_BUILD_DIR, build_fmu
from ..provenance import machine, versions
from ..scenario import schema as scenarios
from ..scenario.campaign_spec import CampaignSpec
from ..scenario.values import ScenarioError, integer
from .draws import draw_run
from .store import FORMATS, CampaignWriter, require_pyarrow
from .worker import CACHE, InstanceCachePlugin, close_instances, run_one, time_grid


@dataclass
class CampaignResult:
    folder: Path
    records: list[dict]  # per run (run_one's records), in run order
    totals: dict
    interrupted: bool = False
    cluster: dict = field(default_factory=dict)

    @property
    def failed(self) -> list[int]:
        return [r["run"] for r in self.records if r["status"] == "failed"]


def _job(sc, spec: CampaignSpec, source_path: Path | None, build_dir: Path | None,
         digests: dict[str, str]) -> dict:
    """What a worker needs to fly any run of the campaign: plain data, the scenario's TOML as read
    with the campaign's runs and seed (overrides included)."""
    source = {**sc.source, "campaign": {**sc.source.get("campaign", {}), "runs": spec.runs,
                                        "seed": spec.seed}}
    key = zlib.crc32(json.dumps(source, sort_keys=True, default=str).encode())
    return {"source": source, "base_dir": str(source_path.parent if source_path else Path(".")),
            "name": sc.name, "scenario_key": f"{sc.name}-{key:08x}", "seed": spec.seed,
            "build_dir": str(build_dir) if build_dir else None, "digests": digests}


def _load(which):
    """(Scenario, its TOML file or None) from a bundled name, a TOML path or the TOML's data (a
    dict). Not from a Scenario object: workers rebuild the scenario from its TOML data, so changes
    made to a loaded Scenario would not reach them."""
    if isinstance(which, dict):
        return scenarios.from_dict(which), None
    if isinstance(which, scenarios.Scenario):
        raise TypeError("run_campaign: pass the scenario's name, TOML path or TOML data (a dict), "
                        "not a loaded Scenario: the workers load it from its TOML")
    path = scenarios.scenario_path(which)
    return scenarios.load(path), path.resolve()


def _overridden(spec: CampaignSpec, runs: int | None, seed: int | None) -> CampaignSpec:
    if runs is not None:
        spec = replace(spec, runs=integer("--runs", runs, 1))
    if seed is not None:
        spec = replace(spec, seed=integer("--seed", seed, 0))
    return spec


def run_campaign(which, *, runs: int | None = None, seed: int | None = None, workers: int | None = None,
                 scheduler: str | None = None, serial: bool = False, client=None, fmt: str = "csv",
                 out: Path | None = None, runs_dir: Path = Path("runs"),
                 build_dir: Path = DEFAULT_BUILD_DIR, plots: bool = True,
                 progress: Callable[[int, int, int], None] | None = None) -> CampaignResult:
    """Fly the scenario's campaign (a bundled name, a TOML path or the TOML's data as a dict).

    runs, seed: override [campaign] runs and seed. Where: `serial` (this process, no Dask),
    `client` (a distributed.Client), `scheduler` (an address: an existing cluster; its workers
    build the FMUs into their own build folder) or, by default, a LocalCluster of `workers`
    single-threaded processes (default: one per core), started and closed here.
    progress(done, failed, total) after each run. Results under runs/<timestamp>-<name>-campaign/
    (or `out`), written as runs complete.
    """
    sc, source_path = _load(which)
    if sc.campaign is None:
        raise ScenarioError(f"{sc.name}: no [campaign] or [dispersions] table; a campaign scenario "
                            f"declares them (docs/campaign.md)")
    spec = _overridden(sc.campaign, runs, seed)
    if workers is not None:
        integer("--workers", workers, 1)
    sc.campaign = spec
    if fmt not in FORMATS:
        raise ScenarioError(f"--format {fmt!r}: expected one of {', '.join(FORMATS)}")
    if fmt == "parquet":
        require_pyarrow()
    digests = {}
    for model in sorted(set(sc.system.components.values())):
        digests[model] = build_fmu(model, build_dir).digest  # the client's build; workers check it
    remote = scheduler is not None and client is None and not serial
    job = _job(sc, spec, source_path, None if remote else Path(build_dir).resolve(), digests)
    started = datetime.now(timezone.utc)
    folder = Path(out) if out else Path(runs_dir) / f"{started:%Y%m%dT%H%M%S}-{sc.name}-campaign"
    if out is None and folder.exists():
        folder = folder.with_name(folder.name + f"-{time.monotonic_ns() % 10**6}")
    info = {"scenario": sc.resolved(), "campaign": _spec_record(spec), "started_utc": started.isoformat(),
            "fmu_source_digests": digests, "versions": versions("dask", "distributed", "pyarrow"),
            "machine": f"{machine()}, {os.cpu_count()} cores",
            "seed_derivation": "run i, quantity key: numpy PCG64(SeedSequence(campaign seed, "
                               "spawn_key=(i, zlib.crc32(key))))"}
    setup_start = time.perf_counter()
    records: dict[int, dict] = {}
    interrupted = False
    own_cluster = own_client = None
    try:
        if serial:
            cluster = {"kind": "serial", "workers": 1, "process": os.getpid()}
        else:
            from distributed import Client

            if client is None and scheduler is not None:
                client = own_client = connect(scheduler)
            elif client is None:
                own_cluster = local_cluster(workers or os.cpu_count() or 1)
                client = own_client = Client(own_cluster)
            client.register_plugin(InstanceCachePlugin(), name=InstanceCachePlugin.name)
            cluster = _describe(client, "scheduler" if remote else ("local" if own_cluster else "client"))
        cluster["start_up_s"] = time.perf_counter() - setup_start  # not in the runs' wall time
        info["cluster"] = cluster
        writer = CampaignWriter(folder, spec, time_grid(sc), fmt, info)
        wall_start = time.perf_counter()
        try:
            for record in _execute(job, spec.runs, serial, client):
                records[record["run"]] = record
                writer.add(record)
                if progress is not None:
                    failed = sum(r["status"] == "failed" for r in records.values())
                    progress(len(records), failed, spec.runs)
        except KeyboardInterrupt:
            interrupted = True
        wall = time.perf_counter() - wall_start
        totals = _totals(records, spec.runs, wall, interrupted)
        units = next((r["units"] for r in records.values() if r.get("units")), {})
        writer.finish(totals, units, plots)
    finally:
        if serial:
            close_instances()
        if own_client is not None:
            own_client.close()
        if own_cluster is not None:
            own_cluster.close()
    return CampaignResult(folder, [records[i] for i in sorted(records)], totals, interrupted, cluster)


# How long a scheduler address may take to answer: a live scheduler answers in milliseconds, even
# across a network; dask's default (30 s) only delays the message about a wrong address.
SCHEDULER_CONNECT_TIMEOUT = 5.0  # s


class SchedulerError(ConnectionError):
    """No Dask scheduler answered at the address given (--scheduler)."""


def connect(scheduler: str):
    """A distributed.Client of the scheduler at `scheduler`; SchedulerError (one line) if none answers."""
    from distributed import Client

    try:
        return Client(scheduler, timeout=SCHEDULER_CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise SchedulerError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                             f"{SCHEDULER_CONNECT_TIMEOUT:g} s ({reason[:160]})") from None


# Dask's statistical profiler samples a worker's task thread every 10 ms from the worker's event
# loop, holding the GIL: it doubles the worker's CPU time outside the task thread, by 5-20 ms a
# run (about 1.4 % of a core while a worker flies; time.process_time - time.thread_time in the
# worker, 10 runs each way), for profiles that only a dashboard would show, and a campaign's
# LocalCluster has none.
WORKER_CONFIG = {"distributed.worker.profile.enabled": False}


def local_cluster(n_workers: int):
    """A Dask LocalCluster for campaigns: `n_workers` single-threaded worker processes (the GIL and
    the per-process instance cache make one thread per process the right shape), no dashboard, no
    worker profiler (WORKER_CONFIG)."""
    import dask
    from distributed import LocalCluster

    with dask.config.set(WORKER_CONFIG):  # each worker's nanny takes the configuration it starts with
        return LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True, dashboard_address=None,
                            scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"})


def _execute(job: dict, runs: int, serial: bool, client):
    """Yield run records as they complete (serial: in run order)."""
    if serial:
        for index in range(runs):
            record = run_one(job, index)
            if record["stop_reason"].startswith("interrupted"):  # Ctrl-C inside the master: the
                raise KeyboardInterrupt                           # run counts as not run
            yield record
        return
    from distributed import as_completed

    token = f"{job['scenario_key']}-{job['seed']}-{time.monotonic_ns()}"
    futures = {client.submit(run_one, job, index, key=f"f16sim-run-{index}-{token}", pure=False): index
               for index in range(runs)}
    try:
        for future in as_completed(futures):
            index = futures[future]
            try:
                record = future.result()
            except Exception as exc:  # the task itself died (a worker lost, a pickling error)
                record = {"run": index, "drawn": draw_run(CACHE.scenario(job).campaign, job["seed"], index),
                          "status": "failed", "stop_reason": "failed: the task did not return",
                          "error": f"{type(exc).__name__}: {exc}", "stop_time_s": math.nan,
                          "metrics": {}, "signals": None, "wall_time_s": math.nan, "worker": "",
                          "stepping_time_s": math.nan, "cpu_time_s": math.nan}
            future.release()
            yield record
    finally:
        client.cancel(list(futures))


def _describe(client, kind: str) -> dict:
    workers = client.scheduler_info().get("workers", {})
    return {"kind": kind, "scheduler": client.scheduler.address, "workers": len(workers),
            "threads": sum(w.get("nthreads", 0) for w in workers.values()),
            "hosts": sorted({w.get("host", "") for w in workers.values()})}


def _totals(records: dict, runs: int, wall: float, interrupted: bool) -> dict:
    statuses = [r["status"] for r in records.values()]
    done = len(records)

    def total(key):  # over the runs that returned (a lost task has no times)
        return math.fsum(r[key] for r in records.values() if math.isfinite(r[key]))
    return {"runs": runs, "done": done, "completed": statuses.count("completed"),
            "stopped": statuses.count("stopped"), "failed": statuses.count("failed"),
            "not_run": runs - done, "interrupted": interrupted, "wall_time_s": wall,
            "runs_per_minute": 60.0 * done / wall if wall > 0 else math.nan,
            # Where the runs' time went, summed over runs (run_one): the runs' own wall time in
            # their workers, the master's stepping loop in it, and the runs' CPU time.
            "runs_wall_time_s": total("wall_time_s"), "stepping_time_s": total("stepping_time_s"),
            "cpu_time_s": total("cpu_time_s")}


def _spec_record(spec: CampaignSpec) -> dict:
    record = asdict(spec)
    record["dispersions"] = [{"key": d.key, d.distribution: list(d.arguments)} for d in spec.dispersions]
    return record


def summary(result: CampaignResult) -> str:
    """The closing line: runs ok / failed, wall time, runs per minute, where."""
    t = result.totals
    where = result.cluster.get("kind", "")
    workers = result.cluster.get("workers", 1)
    line = (f"{t['completed'] + t['stopped']} ok ({t['stopped']} stopped early), {t['failed']} failed "
            f"of {t['runs']} runs in {t['wall_time_s']:.1f} s wall: {t['runs_per_minute']:.1f} runs/min "
            f"({where}, {workers} worker{'s' if workers != 1 else ''}; "
            f"{result.cluster.get('start_up_s', 0.0):.1f} s start-up before)")
    if result.interrupted:
        line += f"; interrupted, {t['not_run']} not run"
    return line
