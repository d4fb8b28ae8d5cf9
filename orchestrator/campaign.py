"""Monte Carlo campaigns: one scenario flown many times with drawn seeds and dispersed parameters.

    from f16sim.orchestrator.campaign import run_campaign
    result = run_campaign("monte-carlo-elevator-doublet", runs=20)     # Dask LocalCluster
    result = run_campaign(path, serial=True)                           # in this process, no Dask

The pieces, in the order a run meets them (docs/campaign.md):
- the spec: the scenario's [campaign] and [dispersions.<Component>] tables (`campaign_spec`,
  called by scenario.from_dict), validated against the FMUs' variables;
- the draws: run i's random inputs are a pure function of (campaign seed, i) (`draw_run`): each
  drawn quantity has its own numpy SeedSequence(campaign seed, spawn_key=(i, crc32(key))), so a
  run's values depend on nothing else: not on the worker, the order of completion, the other
  runs, or the other dispersions declared;
- the worker side (`run_one`): a per-process cache, keyed by FMU source digest, of built FMU paths
  and FMI instances, reused across runs with fmi2Reset (simulate(..., instances=...)); a Dask
  WorkerPlugin closes them when the worker stops (fmi2FreeInstance for every instance, as a
  host should);
- the client side (`run_campaign`): a Dask LocalCluster (one single-threaded process per core),
  an existing scheduler, or the serial path (same run function, no Dask); results are written as
  runs complete (`CampaignWriter`), so an interrupted campaign keeps its finished runs.
"""
from __future__ import annotations

import csv
import json
import math
import os
import platform
import socket
import threading
import time
import traceback
import zlib
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Callable

import numpy as np

from ..fmus.build import DEFAULT_BUILD_DIR, build_fmu
from .cosim.master import FmiComponent, simulate
from .scenario.profiles import ScenarioError

DISTRIBUTIONS = ("normal", "uniform", "list")
SEED_RANGE = (0, 2**31 - 1)  # the suite's FMUs take seeds in [0, 2147483647]
DEFAULT_SIGNALS = ("Airframe.alpha", "Airframe.q", "Airframe.theta", "Airframe.load_factor",
                   "Airframe.altitude", "Airframe.airspeed")
CAMPAIGN_KEYS = {"runs", "seed", "seeds", "signals", "metrics", "percentiles"}
FORMATS = ("csv", "parquet")
# Columns of the metrics table that are text; every other column is a number (or a Boolean
# parameter value) or empty.
TEXT_COLUMNS = ("status", "stop_reason", "error", "worker")
# Columns that differ between two executions of the same campaign (who ran it, how fast).
EXECUTION_COLUMNS = ("wall_time_s", "worker")


# -- the spec --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Dispersion:
    """One dispersed parameter: `key` = "Component.parameter", drawn per run from `distribution`."""

    key: str
    distribution: str  # normal (mean, std), uniform (low, high) or list (the values)
    arguments: tuple

    def draw(self, rng: np.random.Generator):
        if self.distribution == "normal":
            return float(rng.normal(*self.arguments))
        if self.distribution == "uniform":
            return float(rng.uniform(*self.arguments))
        return self.arguments[int(rng.integers(len(self.arguments)))]


@dataclass(frozen=True)
class CampaignSpec:
    runs: int
    seed: int  # the campaign seed
    seeds: tuple[str, ...]  # integer seed parameters drawn per run ("Component.parameter")
    dispersions: tuple[Dispersion, ...]
    signals: tuple[str, ...]  # saved for every run, drawn with percentile bands
    metrics: tuple[str, ...]  # min, max and final value of each in the metrics table
    percentiles: tuple[float, ...]

    @property
    def drawn(self) -> tuple[str, ...]:
        """The per-run columns of drawn values: seeds, then dispersed parameters."""
        return self.seeds + tuple(d.key for d in self.dispersions)


def _whole(where: str, value, low: int, high: float = math.inf) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ScenarioError(f"{where} = {value!r}: expected an integer in [{low}, {high}]")
    return value


def _signal_list(where: str, value, variables: dict) -> tuple[str, ...]:
    if not isinstance(value, list) or not value:
        raise ScenarioError(f"{where} = {value!r}: expected a non-empty list of \"Component.output\"")
    for s in value:
        component, _, name = str(s).partition(".")
        v = variables.get(component, {}).get(name)
        if v is None or v.causality.name != "output":
            raise ScenarioError(f"{where}: {s!r} is not an output 'Component.variable' of "
                                f"{', '.join(variables)}")
    return tuple(dict.fromkeys(str(s) for s in value))


def _parameter(where: str, key: str, variables: dict):
    component, _, name = key.partition(".")
    if component not in variables:
        raise ScenarioError(f"{where}: no component {component!r}; components: {', '.join(variables)}")
    v = variables[component].get(name)
    if v is None or v.causality.name != "parameter":
        known = sorted(n for n, x in variables[component].items() if x.causality.name == "parameter")
        raise ScenarioError(f"{where}: {component} has no parameter {name!r}; its parameters: "
                            f"{', '.join(known)}")
    return v


def _dispersion(where: str, key: str, spec, variable) -> Dispersion:
    from .scenario.schema import _number, _parameter_value

    if not isinstance(spec, dict) or len(spec) != 1:
        raise ScenarioError(f"{where} = {spec!r}: expected one of {{normal = [mean, std]}}, "
                            f"{{uniform = [low, high]}}, {{list = [values]}}")
    (distribution, arguments), = spec.items()
    if distribution not in DISTRIBUTIONS:
        raise ScenarioError(f"{where} = {spec!r}: unknown distribution {distribution!r}; allowed: "
                            f"{', '.join(DISTRIBUTIONS)}")
    where = f"{where}.{distribution}"
    kind = type(variable).__name__
    if not isinstance(arguments, list):
        raise ScenarioError(f"{where} = {arguments!r}: expected a list")
    if distribution == "list":
        if not arguments:
            raise ScenarioError(f"{where} = []: expected at least one value")
        return Dispersion(key, distribution, tuple(_parameter_value(f"{where}[{i}]", variable, a)
                                                   for i, a in enumerate(arguments)))
    if kind != "Real":
        raise ScenarioError(f"{where}: {key} is an {kind} parameter; a normal or uniform draw is "
                            f"Real: use {{list = [...]}}")
    if len(arguments) != 2:
        names = "[mean, std]" if distribution == "normal" else "[low, high]"
        raise ScenarioError(f"{where} = {arguments!r}: expected two numbers {names}")
    a, b = (_number(f"{where}[{i}]", x) for i, x in enumerate(arguments))
    if distribution == "normal" and b < 0:
        raise ScenarioError(f"{where} = {arguments!r}: std = {b!r} must be >= 0")
    if distribution == "uniform" and a > b:
        raise ScenarioError(f"{where} = {arguments!r}: low = {a!r} must be <= high = {b!r}")
    return Dispersion(key, distribution, (a, b))


def campaign_spec(table, dispersions, variables: dict, recorded: dict | None = None) -> CampaignSpec:
    """The validated [campaign] and [dispersions.<Component>] tables (called by scenario.from_dict).

    variables: component name -> its FMU's variables; recorded: the scenario's recording.signals
    (per component), the default of `signals` when given.
    """
    from .scenario.schema import _check_keys, _number

    if not isinstance(table, dict):
        raise ScenarioError(f"campaign = {table!r}: expected a table with {', '.join(sorted(CAMPAIGN_KEYS))}")
    _check_keys("campaign.", table, CAMPAIGN_KEYS)
    runs = _whole("campaign.runs", table.get("runs", 20), 1)
    seed = _whole("campaign.seed", table.get("seed", 0), 0)
    if not isinstance(dispersions, dict):
        raise ScenarioError(f"dispersions = {dispersions!r}: expected tables like [dispersions.Airframe]")
    drawn = []
    for component, parameters in dispersions.items():
        if not isinstance(parameters, dict):
            raise ScenarioError(f"dispersions.{component} = {parameters!r}: expected a table "
                                f"parameter = {{distribution = [...]}}")
        for name, spec in parameters.items():
            key = f"{component}.{name}"
            variable = _parameter(f"dispersions.{key}", key, variables)
            drawn.append(_dispersion(f"dispersions.{key}", key, spec, variable))
    dispersed = {d.key for d in drawn}
    # By default every parameter named "seed" (turbulence, sensors) is drawn per run, unless it is
    # dispersed (a list of seeds); seeds = [] keeps the scenario's seeds in every run.
    default_seeds = [f"{c}.{n}" for c, vs in variables.items() for n, v in vs.items()
                     if n == "seed" and v.causality.name == "parameter"]
    seeds = table.get("seeds", [s for s in default_seeds if s not in dispersed])
    if not isinstance(seeds, list):
        raise ScenarioError(f"campaign.seeds = {seeds!r}: expected a list of integer parameters "
                            f"\"Component.parameter\" (default: {', '.join(default_seeds)})")
    for s in seeds:
        v = _parameter(f"campaign.seeds: {s!r}", str(s), variables)
        if type(v).__name__ != "Integer":
            raise ScenarioError(f"campaign.seeds: {s!r} is not an Integer parameter")
        if s in dispersed:
            raise ScenarioError(f"campaign.seeds: {s!r} is also in [dispersions]; keep one")
    if recorded:
        default_signals = [f"{c}.{v}" for c, vs in recorded.items() for v in vs]
    else:
        default_signals = [s for s in DEFAULT_SIGNALS
                           if s.partition(".")[2] in variables.get(s.partition(".")[0], {})]
    signals = _signal_list("campaign.signals", table.get("signals", default_signals), variables)
    metrics = _signal_list("campaign.metrics", table.get("metrics", list(signals)), variables)
    percentiles = table.get("percentiles", [5.0, 50.0, 95.0])
    if not isinstance(percentiles, list) or not percentiles:
        raise ScenarioError(f"campaign.percentiles = {percentiles!r}: expected a non-empty list of "
                            f"numbers in [0, 100]")
    percentiles = tuple(sorted(_number(f"campaign.percentiles[{i}]", p, 0.0, 100.0)
                               for i, p in enumerate(percentiles)))
    return CampaignSpec(runs, seed, tuple(dict.fromkeys(str(s) for s in seeds)), tuple(drawn),
                        signals, metrics, percentiles)


# -- the draws ---------------------------------------------------------------------------------
def run_generator(campaign_seed: int, run_index: int, key: str) -> np.random.Generator:
    """The random stream of quantity `key` ("Component.parameter") in run `run_index`:
    PCG64(SeedSequence(campaign_seed, spawn_key=(run_index, crc32(key))))."""
    sequence = np.random.SeedSequence(campaign_seed, spawn_key=(run_index, zlib.crc32(key.encode())))
    return np.random.Generator(np.random.PCG64(sequence))


def draw_run(spec: CampaignSpec, campaign_seed: int, run_index: int) -> dict[str, object]:
    """Run `run_index`'s drawn values, "Component.parameter" -> value: a pure function of its
    arguments (seeds first, then the dispersions in their declared order)."""
    values: dict[str, object] = {}
    for key in spec.seeds:
        values[key] = int(run_generator(campaign_seed, run_index, key).integers(SEED_RANGE[0],
                                                                                SEED_RANGE[1] + 1))
    for d in spec.dispersions:
        values[d.key] = d.draw(run_generator(campaign_seed, run_index, d.key))
    return values


# -- the worker side -------------------------------------------------------------------------------
# One run at a time per process: the instances below are not for concurrent use, and the GIL makes
# threads no faster (start workers with --nthreads 1; more processes instead).
_LOCK = threading.Lock()
_SCENARIOS: dict[str, object] = {}  # the job's scenario key -> the Scenario, loaded once
_FMU_PATHS: dict[tuple[str, str], Path] = {}  # (model, source digest) -> the built .fmu
_INSTANCES: dict[tuple[str, str, str], FmiComponent] = {}  # (instance, model, digest) -> instance
_COUNTS = {"instantiated": 0, "runs": 0}  # this process's totals, for the tests and the record


def close_instances() -> int:
    """Close every cached FMU instance of this process (the worker plugin's teardown, the serial
    path's end); returns how many were closed."""
    with _LOCK:
        n = len(_INSTANCES)
        for instance in _INSTANCES.values():
            instance.close()
        _INSTANCES.clear()
        return n


def worker_counts() -> dict[str, int]:
    """This process's FMU instances: held now, instantiated so far; runs flown so far."""
    return {"held": len(_INSTANCES), **_COUNTS}


def _scenario(job: dict):
    from .scenario import schema as scenarios

    sc = _SCENARIOS.get(job["scenario_key"])
    if sc is None:
        sc = scenarios.from_dict(job["source"], Path(job["base_dir"]), job["name"])
        _SCENARIOS[job["scenario_key"]] = sc
    return sc


def _instances(system, job: dict) -> dict[str, FmiComponent]:
    """The system's components, instantiated once per process and reused."""
    build_dir = Path(job["build_dir"]) if job["build_dir"] else DEFAULT_BUILD_DIR
    components = {}
    for name, model in system.components.items():
        digest = job["digests"][model]
        path = _FMU_PATHS.get((model, digest))
        if path is None:
            built = build_fmu(model, build_dir)  # cached by digest, atomic: safe for many workers
            if built.digest != digest:
                raise RuntimeError(f"{model}: this worker's f16sim FMU sources (digest {built.digest}) "
                                   f"differ from the client's ({digest}); install the same f16sim")
            path = _FMU_PATHS[(model, digest)] = built.path
        key = (name, model, digest)
        if key not in _INSTANCES:
            _INSTANCES[key] = FmiComponent(name, path)
            _COUNTS["instantiated"] += 1
        components[name] = _INSTANCES[key]
    return components


def _discard(system, job: dict) -> None:
    """Close and forget the system's instances after a failure: their state is not trusted."""
    for name, model in system.components.items():
        instance = _INSTANCES.pop((name, model, job["digests"].get(model)), None)
        if instance is not None:
            instance.close()


def time_grid(sc) -> np.ndarray:
    """The record times of a complete run (master.simulate with the scenario's decimation): t0 and
    every `decimation`-th step, plus the last step when the steps are not a whole number of those."""
    n_steps = int(round(sc.duration / sc.step))
    marks = list(range(0, n_steps + 1, sc.decimation))
    if n_steps % sc.decimation:
        marks.append(n_steps)
    return np.array([0.0 + m * sc.step for m in marks])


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
    itself propagates (the client then records it for the run)."""
    with _LOCK:
        start = time.perf_counter()
        _COUNTS["runs"] += 1
        sc = _scenario(job)
        spec = sc.campaign
        drawn = draw_run(spec, job["seed"], index)
        record = {"run": index, "drawn": drawn, "status": "failed", "stop_reason": "", "error": "",
                  "stop_time_s": math.nan, "metrics": {}, "signals": None,
                  "worker": f"{socket.gethostname()}:{os.getpid()}"}
        parameters = {c: dict(p) for c, p in sc.parameters.items()}
        for key, value in drawn.items():
            component, _, name = key.partition(".")
            parameters[component][name] = value
        wanted = list(dict.fromkeys(spec.signals + spec.metrics))
        record_spec: dict[str, list[str]] = {}
        for s in wanted:
            component, _, name = s.partition(".")
            record_spec.setdefault(component, []).append(name)
        try:
            instances = _instances(sc.system, job)
            result = simulate(sc.system, None, duration=sc.duration, step=sc.step, commands=sc.commands,
                              parameters=parameters, record=record_spec, decimation=sc.decimation,
                              stop_conditions=sc.stop_conditions, stop_on_nan=sc.stop_on_nan,
                              scheme=sc.scheme, instances=instances)
        except Exception as exc:  # refused at initialisation (a drawn value out of range), or worse
            _discard(sc.system, job)
            record.update(stop_reason=f"failed at initialisation: {exc}",
                          error=f"{type(exc).__name__}: {exc}",
                          wall_time_s=time.perf_counter() - start)
            if not isinstance(exc, (RuntimeError, ValueError)):
                record["error"] += "\n" + traceback.format_exc(limit=5)
            return record
        if result.failed:
            _discard(sc.system, job)
        grid = time_grid(sc)
        record.update(
            status="failed" if result.failed else ("completed" if result.stop_reason == "completed"
                                                   else "stopped"),
            stop_reason=result.stop_reason, stop_time_s=result.stop_time,
            error=result.stop_reason if result.failed else "",
            signals=np.array([_on_grid(result.time, result.signals[s], grid) for s in spec.signals]),
            units={s: result.units.get(s, "") for s in spec.signals},
            metrics=_metrics(result, spec.metrics),
            wall_time_s=time.perf_counter() - start)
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


def write_band_plots(folder: Path, grid: np.ndarray, signals: dict[str, np.ndarray],
                     units: dict[str, str], percentiles: tuple[float, ...], title: str = "") -> list[Path]:
    """bands_<signal>.png per signal: over the runs that flew each time (NaN rows left out), the
    min-max envelope, the band between each pair of percentiles (outermost palest), the median
    or middle percentile as a line. Angles in deg, like the run plots."""
    import matplotlib.pyplot as plt

    from .io.plots import _display

    written = []
    pairs = [(percentiles[i], percentiles[-1 - i]) for i in range(len(percentiles) // 2)]
    middle = percentiles[len(percentiles) // 2] if len(percentiles) % 2 else None
    for name, runs in signals.items():
        flown = runs[~np.isnan(runs).all(axis=1)]
        if not len(flown):
            continue
        values, unit = _display(flown, units.get(name, ""))
        counted = np.isfinite(values).any(axis=0)  # grid times that at least one run reached
        t, v = grid[counted], values[:, counted]
        fig, ax = plt.subplots(figsize=(7, 3.5))
        ax.fill_between(t, np.nanmin(v, axis=0), np.nanmax(v, axis=0), color="tab:blue", alpha=0.12,
                        linewidth=0, label="min-max")
        for k, (low, high) in enumerate(pairs):
            ax.fill_between(t, np.nanpercentile(v, low, axis=0), np.nanpercentile(v, high, axis=0),
                            color="tab:blue", alpha=0.2 + 0.15 * k, linewidth=0, label=f"{low:g}-{high:g} %")
        if middle is not None:
            ax.plot(t, np.nanpercentile(v, middle, axis=0), color="tab:blue", linewidth=1.2,
                    label=f"{middle:g} %")
        ax.set_xlabel("time (s)")
        ax.set_ylabel(unit)
        ax.set_title(f"{name}: {len(flown)} runs  {title}", fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
        fig.tight_layout()
        path = Path(folder) / f"bands_{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)
    return written


try:
    from distributed import WorkerPlugin
except ImportError:  # pragma: no cover - distributed is a dependency; the serial path needs none
    WorkerPlugin = object


class InstanceCachePlugin(WorkerPlugin):
    """Closes the worker's cached FMU instances when the worker stops (fmi2FreeInstance while
    Python is alive, as a host should)."""

    name = "f16sim-campaign-instances"
    # Registering it again (every campaign on the same cluster) must not replace it: a replaced
    # plugin is torn down, which would close the instances the workers are meant to keep.
    idempotent = True

    def teardown(self, worker) -> None:
        close_instances()


# -- the results folder -----------------------------------------------------------------------------
def metrics_columns(spec: CampaignSpec) -> list[str]:
    """The metrics table's columns, in order."""
    return (["run", "status", *spec.drawn]
            + [f"{s}.{m}" for s in spec.metrics for m in ("min", "max", "final")]
            + ["stop_time_s", "wall_time_s", "worker", "stop_reason", "error"])


def _row(record: dict) -> dict:
    return {"run": record["run"], "status": record["status"], **record["drawn"], **record["metrics"],
            "stop_time_s": record["stop_time_s"], "wall_time_s": record["wall_time_s"],
            "worker": record["worker"], "stop_reason": record["stop_reason"], "error": record["error"]}


def _require_pyarrow():
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise ScenarioError("--format parquet needs pyarrow: pip install 'f16sim[parquet]' "
                            "(or pip install pyarrow); --format csv needs nothing") from None
    return pyarrow, pyarrow.parquet


class CampaignWriter:
    """The campaign folder, written as runs complete:

        metrics.csv | metrics.parquet   one row per run (metrics_columns), in run order at the end;
                                        while running, rows are appended in completion order to
                                        metrics.csv (csv) or metrics.partial.csv (parquet)
        signals/<signal>.npy            float64 (runs, len(time)): row i is run i on the common
                                        grid, NaN where the run did not fly (failed, stopped,
                                        not run yet); np.load(...) reads it
        signals/time.npy                the common time grid (s)
        campaign.json                   scenario, seeds, versions, cluster, totals
        bands_<signal>.png              percentile bands and min/max vs time (write_band_plots)
    """

    def __init__(self, folder: Path, spec: CampaignSpec, grid: np.ndarray, fmt: str, info: dict):
        if fmt not in FORMATS:
            raise ValueError(f"format = {fmt!r}: expected one of {', '.join(FORMATS)}")
        if fmt == "parquet":
            _require_pyarrow()
        self.folder, self.spec, self.grid, self.format, self.info = Path(folder), spec, grid, fmt, info
        self.folder.mkdir(parents=True, exist_ok=True)
        (self.folder / "signals").mkdir(exist_ok=True)
        np.save(self.folder / "signals" / "time.npy", grid)
        self.signals = {s: np.lib.format.open_memmap(self.folder / "signals" / f"{s}.npy", mode="w+",
                                                     dtype=np.float64, shape=(spec.runs, len(grid)))
                        for s in spec.signals}
        for array in self.signals.values():
            array[:] = np.nan
            array.flush()
        self.columns = metrics_columns(spec)
        self.journal = self.folder / ("metrics.csv" if fmt == "csv" else "metrics.partial.csv")
        self._journal = open(self.journal, "w", newline="")
        self._csv = csv.DictWriter(self._journal, self.columns)
        self._csv.writeheader()
        self.rows: dict[int, dict] = {}
        self._write_info({"state": "running"})

    def add(self, record: dict) -> None:
        row = _row(record)
        self.rows[record["run"]] = row
        self._csv.writerow(_csv_row(row))
        self._journal.flush()
        if record["signals"] is not None:
            for s, values in zip(self.spec.signals, record["signals"]):
                self.signals[s][record["run"]] = values
                self.signals[s].flush()

    def finish(self, totals: dict, units: dict[str, str], plots: bool) -> Path:
        """The table in run order (csv rewritten atomically, or parquet), campaign.json, plots."""
        self._journal.close()
        rows = [self.rows[i] for i in sorted(self.rows)]
        if self.format == "csv":
            staged = self.folder / ".metrics.csv.tmp"
            write_metrics_csv(staged, self.columns, rows)
            os.replace(staged, self.folder / "metrics.csv")
            table = self.folder / "metrics.csv"
        else:
            pa, pq = _require_pyarrow()
            table = self.folder / "metrics.parquet"
            pq.write_table(pa.Table.from_pylist([{c: _null_nan(r.get(c)) for c in self.columns}
                                                 for r in rows]), table)
            self.journal.unlink()
        for array in self.signals.values():
            array.flush()
        self._write_info({"state": "finished", "totals": totals, "metrics_file": table.name,
                          "signal_units": {s: units.get(s, "") for s in self.spec.signals}})
        if plots and rows:
            write_band_plots(self.folder, self.grid, read_signals(self.folder)[1], units,
                             self.spec.percentiles, title=self.info.get("scenario", {}).get("name", ""))
        return table

    def _write_info(self, extra: dict) -> None:
        staged = self.folder / ".campaign.json.tmp"
        staged.write_text(json.dumps({**self.info, **extra}, indent=2, default=str))
        os.replace(staged, self.folder / "campaign.json")


def _null_nan(value):
    return None if isinstance(value, float) and math.isnan(value) else value


def _csv_row(row: dict) -> dict:
    # repr of a float is its shortest exact decimal form, so the CSV reads back bit for bit.
    return {k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()}


def write_metrics_csv(path: Path, columns: list[str], rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, columns)
        writer.writeheader()
        writer.writerows(_csv_row(r) for r in rows)


def _parse(column: str, text: str):
    if column in TEXT_COLUMNS:
        return text
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        return float(text)


def read_metrics(folder: Path) -> list[dict]:
    """The metrics table of a campaign folder (metrics.csv or metrics.parquet, or the partial
    journal of a campaign that stopped part-way), one dict per run, in file order. Missing numbers
    read as NaN (Parquet nulls too), so that both formats read back the same values."""
    folder = Path(folder)
    if (folder / "metrics.parquet").exists():
        _, pq = _require_pyarrow()
        rows = pq.read_table(folder / "metrics.parquet").to_pylist()
        return [{k: (math.nan if v is None and k not in TEXT_COLUMNS else v) for k, v in r.items()}
                for r in rows]
    path = folder / "metrics.csv"
    if not path.exists():
        path = folder / "metrics.partial.csv"
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{k: (math.nan if (v := _parse(k, text)) is None else v) for k, text in r.items()}
            for r in rows]


def read_signals(folder: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(time grid, signal -> array (runs, len(time))) of a campaign folder (the signals its
    campaign.json lists)."""
    folder = Path(folder)
    names = json.loads((folder / "campaign.json").read_text())["campaign"]["signals"]
    return (np.load(folder / "signals" / "time.npy"),
            {s: np.load(folder / "signals" / f"{s}.npy") for s in names})


# -- the client side -------------------------------------------------------------------------------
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


def _versions() -> dict[str, str]:
    out = {}
    for package in ("f16sim", "pythonfmu", "fmpy", "numpy", "scipy", "dask", "distributed", "pyarrow"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:
            out[package] = "not installed"
    out["python"] = platform.python_version()
    return out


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
    from .scenario import schema as scenarios

    if isinstance(which, dict):
        return scenarios.from_dict(which), None
    if isinstance(which, scenarios.Scenario):
        raise TypeError("run_campaign: pass the scenario's name, TOML path or TOML data (a dict), "
                        "not a loaded Scenario: the workers load it from its TOML")
    path = Path(which)
    if not path.suffix and not path.exists():
        path = scenarios.SCENARIO_DIR / f"{path.name}.toml"
    return scenarios.load(path), path.resolve()


def _overridden(spec: CampaignSpec, runs: int | None, seed: int | None) -> CampaignSpec:
    from dataclasses import replace

    if runs is not None:
        spec = replace(spec, runs=_whole("--runs", runs, 1))
    if seed is not None:
        spec = replace(spec, seed=_whole("--seed", seed, 0))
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
        _whole("--workers", workers, 1)
    sc.campaign = spec
    if fmt not in FORMATS:
        raise ScenarioError(f"--format {fmt!r}: expected one of {', '.join(FORMATS)}")
    if fmt == "parquet":
        _require_pyarrow()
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
            "fmu_source_digests": digests, "versions": _versions(),
            "machine": f"{platform.machine()} {platform.system()}, {platform.node()}, {os.cpu_count()} cores",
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


def local_cluster(n_workers: int):
    """A Dask LocalCluster for campaigns: `n_workers` single-threaded worker processes (the GIL and
    the per-process instance cache make one thread per process the right shape), no dashboard."""
    from distributed import LocalCluster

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
                record = {"run": index, "drawn": draw_run(_scenario(job).campaign, job["seed"], index),
                          "status": "failed", "stop_reason": "failed: the task did not return",
                          "error": f"{type(exc).__name__}: {exc}", "stop_time_s": math.nan,
                          "metrics": {}, "signals": None, "wall_time_s": math.nan, "worker": ""}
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
    return {"runs": runs, "done": done, "completed": statuses.count("completed"),
            "stopped": statuses.count("stopped"), "failed": statuses.count("failed"),
            "not_run": runs - done, "interrupted": interrupted, "wall_time_s": wall,
            "runs_per_minute": 60.0 * done / wall if wall > 0 else math.nan}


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
