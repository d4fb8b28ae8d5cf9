"""The worker side of a campaign: `run_one` flies one run in this process (a Dask worker, or the
client on the serial path). A worker keeps, per process, the scenario of the job, the built FMUs
and their FMI instances (WorkerCache), reusing the instances across runs with fmi2Reset
(simulate(..., instances=...)); a Dask WorkerPlugin closes them when the worker stops
(fmi2FreeInstance for every instance, as a host should).
"""
from __future__ import annotations

import gc
import math
import os
import socket
import tempfile
import threading
import time
import traceback
from pathlib import Path

import numpy as np

from ...fmus.build import DEFAULT_BUILD_DIR
from ..cosim.fmi_component import FmiComponent
from ..cosim.ports import external_fmu, fmu_file
from ..scenario import schema as scenarios
from .draws import draw_run

try:
    from distributed import WorkerPlugin
except ImportError:  # pragma: no cover - distributed is a dependency; the serial path needs none
    WorkerPlugin = object


SCENARIOS_KEPT = 4  # campaigns interleaved on one cluster, each loading its scenario once


class WorkerCache:
    """What one process keeps between the runs it flies: the job's scenario (loaded once), the
    built FMUs and their instances. One run at a time per process: the instances are not for
    concurrent use, and the GIL makes threads no faster (start workers with --nthreads 1; more
    processes instead); `lock` is held for a whole run."""

    def __init__(self):
        self.lock = threading.Lock()
        self.scenarios: dict[str, scenarios.Scenario] = {}  # the job's scenario key -> the Scenario
        self.fmu_paths: dict[tuple[str, str], Path] = {}  # (model, source digest) -> the built .fmu
        self.instances: dict[tuple[str, str, str], FmiComponent] = {}  # (instance, model, digest)
        self.unpacked: dict[tuple[str, str, str], Path] = {}  # the same key -> its unpacked FMU folder
        self._unpack_root: tempfile.TemporaryDirectory | None = None
        self.totals = {"instantiated": 0, "runs": 0}  # this process's, for the tests and the record

    def scenario(self, job: dict) -> scenarios.Scenario:
        """The job's scenario, loaded once; the SCENARIOS_KEPT last jobs' are kept, so that a worker
        serving campaign after campaign (each its own seed: its own key) stays the same size."""
        key = job["scenario_key"]
        sc = self.scenarios.pop(key, None)
        if sc is None:
            sc = scenarios.from_dict(job["source"], Path(job["base_dir"]), job["name"])
        self.scenarios[key] = sc  # the newest last
        while len(self.scenarios) > SCENARIOS_KEPT:
            del self.scenarios[next(iter(self.scenarios))]
        return sc

    def components(self, system, job: dict) -> dict[str, FmiComponent]:
        """The system's components, instantiated once per process and reused."""
        build_dir = Path(job["build_dir"]) if job["build_dir"] else DEFAULT_BUILD_DIR
        components, created = {}, False
        for name, model in system.components.items():
            digest = job["digests"][model]
            path = self.fmu_paths.get((model, digest))
            if path is None:
                built = fmu_file(model, build_dir)  # cached by digest, atomic: safe for many workers
                if built.digest != digest:
                    if external_fmu(model) is not None:
                        raise RuntimeError(f"{model}: this worker's file (digest {built.digest}) differs from "
                                           f"the client's ({digest}); give every worker the same .fmu")
                    raise RuntimeError(f"{model}: this worker's f16sim FMU sources (digest {built.digest}) "
                                       f"differ from the client's ({digest}); install the same f16sim")
                path = self.fmu_paths[(model, digest)] = built.path
            key = (name, model, digest)
            if key not in self.instances:
                self.instances[key] = FmiComponent(name, self._unpacked_folder(key, path))
                self.totals["instantiated"] += 1
                created = True
            components[name] = self.instances[key]
        if created:
            self._freeze_long_lived()
        return components

    def _unpacked_folder(self, key: tuple[str, str, str], fmu: Path) -> Path:
        """The folder instance `key` is instantiated from: the .fmu unpacked once per process and kept
        until the process ends. An instance made again (the serial path's next campaign, after a
        failed run) then loads the binary and the Python modules it already loaded, from the same
        path; a new folder each time would map another copy of each, which cannot be unloaded (its
        Python extension modules), a few hundred kB a time for the process's life. One folder per
        instance, not per model: two instances of one model keep their own binaries, as
        FmiComponent's own unpacking gives them."""
        folder = self.unpacked.get(key)
        if folder is None:
            from fmpy import extract  # fmpy: only where an FMU runs

            if self._unpack_root is None:  # removed at the process's exit (its finaliser)
                self._unpack_root = tempfile.TemporaryDirectory(prefix="f16sim-campaign-")
            folder = Path(extract(str(fmu), str(Path(self._unpack_root.name) / str(len(self.unpacked)))))
            self.unpacked[key] = folder
        return folder

    @staticmethod
    def _freeze_long_lived() -> None:
        """Move every object alive now (modules, the scenario, the FMU instances: what lives as long
        as the process) out of the cyclic garbage collector's view. Its full collections otherwise
        traverse every one of those objects (over a hundred thousand) each time, for nothing; the
        runs' own objects are still collected as usual. gc.collect first: garbage is not frozen.
        close() unfreezes."""
        gc.collect()
        gc.freeze()

    def discard(self, system, job: dict) -> None:
        """Close and forget the system's instances after a failure: their state is not trusted."""
        for name, model in system.components.items():
            instance = self.instances.pop((name, model, job["digests"].get(model)), None)
            if instance is not None:
                instance.close()

    def close(self) -> int:
        """Close every instance held, and give the objects frozen with them back to the garbage
        collector (the serial path ends here, in the caller's process); returns how many were closed."""
        with self.lock:
            n = len(self.instances)
            for instance in self.instances.values():
                instance.close()
            self.instances.clear()
            gc.unfreeze()
            return n

    def counts(self) -> dict[str, int]:
        return {"held": len(self.instances), **self.totals}


CACHE = WorkerCache()  # this process's (a Dask worker process runs many tasks)


def close_instances() -> int:
    """Close every cached FMU instance of this process (the worker plugin's teardown, the serial
    path's end); returns how many were closed."""
    return CACHE.close()


def worker_counts() -> dict[str, int]:
    """This process's FMU instances: held now, instantiated so far; runs flown so far."""
    return CACHE.counts()


def time_grid(sc) -> np.ndarray:
    """The record times of a complete run (master.simulate with the scenario's decimation): t0 and
    every `decimation`-th step, plus the last step when the steps are not a whole number of those."""
    marks = np.arange(0, sc.n_steps + 1, sc.decimation)
    if sc.n_steps % sc.decimation:
        marks = np.append(marks, sc.n_steps)
    return 0.0 + marks * sc.step


def grid_samples(sc) -> int:
    """len(time_grid(sc)), without building it."""
    return sc.n_steps // sc.decimation + 1 + (sc.n_steps % sc.decimation > 0)


def recorded_signals(spec) -> dict[str, list[str]]:
    """What a campaign's run records, per component: the signals saved and those the metrics need."""
    record: dict[str, list[str]] = {}
    for s in dict.fromkeys(spec.signals + spec.metrics):
        component, _, name = s.partition(".")
        record.setdefault(component, []).append(name)
    return record


def _on_grid(result_time: np.ndarray, values: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """The samples taken at grid times (a run that stopped early: NaN after its stop; a stopping
    sample between grid points is left out here and kept in the metrics)."""
    out = np.full(len(grid), np.nan)
    n = min(len(result_time), len(grid))
    on = np.flatnonzero(result_time[:n] == grid[:n])
    out[on] = values[on]
    return out


def run_one(job: dict, index: int) -> dict:
    """Fly run `index` of the campaign `job` in this process: the worker-side entry point (also the
    serial one). A run the FMUs refuse (a drawn value out of range) or that fails part-way is
    returned with status "failed" and its error, not raised; only an error loading the scenario
    itself propagates (the client then records it for the run). Besides the table's wall_time_s,
    the record keeps where that time went: stepping_time_s (the master's stepping loop, the
    simulation proper) and cpu_time_s (this thread's CPU time, which other processes' load on a
    shared machine does not inflate; benchmarks/bench_campaign.py), and stepping, the step path
    the run took (RunResult.stepping, as run.json says it)."""
    with CACHE.lock:
        start, cpu_start = time.perf_counter(), time.thread_time()
        CACHE.totals["runs"] += 1
        sc = CACHE.scenario(job)
        spec = sc.campaign
        drawn = draw_run(spec, job["seed"], index)
        record = {"run": index, "drawn": drawn, "status": "failed", "stop_reason": "", "error": "",
                  "stop_time_s": math.nan, "metrics": {}, "signals": None, "stepping_time_s": 0.0,
                  "stepping": "", "worker": f"{socket.gethostname()}:{os.getpid()}"}
        parameters = {c: dict(p) for c, p in sc.parameters.items()}
        for key, value in drawn.items():
            component, _, name = key.partition(".")
            parameters[component][name] = value
        try:
            instances = CACHE.components(sc.system, job)
            result = sc.simulate(None, parameters=parameters, record=recorded_signals(spec),
                                 instances=instances)
        except Exception as exc:  # refused at initialisation (a drawn value out of range), or worse
            CACHE.discard(sc.system, job)
            record.update(stop_reason=f"failed at initialisation: {exc}",
                          error=f"{type(exc).__name__}: {exc}",
                          wall_time_s=time.perf_counter() - start, cpu_time_s=time.thread_time() - cpu_start)
            if not isinstance(exc, (RuntimeError, ValueError)):
                record["error"] += "\n" + traceback.format_exc(limit=5)
            return record
        if result.failed:
            CACHE.discard(sc.system, job)
        grid = time_grid(sc)
        record.update(
            status="failed" if result.failed else ("completed" if result.stop_reason == "completed"
                                                   else "stopped"),
            stop_reason=result.stop_reason, stop_time_s=result.stop_time,
            error=result.stop_reason if result.failed else "",
            signals=np.array([_on_grid(result.time, result.signals[s], grid) for s in spec.signals]),
            units={s: result.units.get(s, "") for s in spec.signals},
            metrics=_metrics(result, spec.metrics),
            stepping_time_s=result.wall_time, stepping=result.stepping,
            wall_time_s=time.perf_counter() - start, cpu_time_s=time.thread_time() - cpu_start)
        return record


def _metrics(result, signals) -> dict[str, float]:
    out = {}
    for s in signals:
        values = result.signals[s]
        finite = values[np.isfinite(values)]
        out[f"{s}.min"] = float(finite.min()) if len(finite) else math.nan
        out[f"{s}.max"] = float(finite.max()) if len(finite) else math.nan
        out[f"{s}.final"] = float(values[-1]) if len(values) else math.nan
    return out


class InstanceCachePlugin(WorkerPlugin):
    """Closes the worker's cached FMU instances when the worker stops (fmi2FreeInstance while
    Python is alive, as a host should)."""

    name = "f16sim-campaign-instances"
    # Registering it again (every campaign on the same cluster) must not replace it: a replaced
    # plugin is torn down, which would close the instances the workers are meant to keep.
    idempotent = True

    def teardown(self, worker) -> None:
        close_instances()
