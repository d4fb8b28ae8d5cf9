"""Fly a scenario: build the FMUs if needed, run the master, write the run folder and plots.

    from f16sim.orchestrator.run import run_scenario
    result, folder = run_scenario("document")           # a bundled name or a TOML path
"""
from __future__ import annotations

import os
import shutil
import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from ..fmus import kernels
from ..fmus.build import (DEFAULT_BUILD_DIR, build_all, fmu_folder, is_archived, package_name, recorded_digest,
                          source_digest)
from .cosim.budget import TooLarge
from .cosim.master import RunResult, _CtrlC
from .cosim.ports import external_fmu, fmu_file
from .io.outputs import DiskFull, Interrupted, OutputFolder, disk_full, drawn_into, is_disk_full, staging_folder
from .io.outputs import PlotError, plots_counted
from .io.results import RunRecord, claim_run_folder, run_status, run_summary, write_timeseries
from .provenance import machine, versions
from .scenario import schema as scenarios


def run_scenario(which: str | Path | scenarios.Scenario, out: Path | None = None,
                 runs_dir: Path = Path("runs"), mode: str = "fmi", build_dir: Path = DEFAULT_BUILD_DIR,
                 plots: bool = True, progress: Callable[[float], None] | None = None,
                 log: Callable[[str], None] | None = None,
                 nasa_results: Path | None = None) -> tuple[RunResult, Path]:
    """Run a scenario and write its folder (default runs/<timestamp>-<name>/); return both.

    Refused before anything is built or written (ScenarioError): a record that would not fit in
    memory or a run folder that would not fit on its disk (Scenario.preflight). The folder is
    checked before anything is built (results.claim_run_folder: an `out` that holds
    anything but a previous run of the same scenario the suite wrote is refused with
    OutputFolderError); the previous run's files are removed once the FMUs are built, and run.json
    is written (status "running") before the first step. A run that stops early (stop condition,
    FMU error, Ctrl-C) still writes everything it recorded; result.stop_reason says why and when,
    run.json's status and reason how the run ended. After Ctrl-C during the flight the plots are
    not drawn (`f16sim plot FOLDER` draws them). Raised: Interrupted (Ctrl-C before the first step:
    nothing recorded, or while drawing: the data and the plots drawn kept), DiskFull (the data as
    far as written kept, run.json says "failed"). log(line): what the run does that takes time
    before the first step (building FMUs). nasa_results: a folder of NASA's check-case results,
    drawn under a nesc-<case> scenario's (io/earth_plots.py).
    """
    sc = which if isinstance(which, scenarios.Scenario) else scenarios.load(which)
    foreign = [m for m in sc.system.components.values() if external_fmu(m) is not None]
    if mode != "fmi" and foreign:
        raise scenarios.ScenarioError(f"{sc.name}: mode {mode!r} runs the suite's FMUs in this process; "
                                      f"{external_fmu(foreign[0]).name} is not one of them: fly it in mode 'fmi'")
    started = datetime.now(timezone.utc)
    folder = Path(out) if out else Path(runs_dir) / f"{started:%Y%m%dT%H%M%S}-{sc.name}"
    if out is None and folder.exists() and any(folder.iterdir()):
        folder = folder.with_name(folder.name + f"-{time.monotonic_ns() % 10**6}")
    sc.preflight(folder)  # a record or a folder that cannot fit: refused before anything is written
    output = claim_run_folder(folder, sc.name)
    try:
        fmu_paths, digests, libraries = _built_fmus(sc, mode, build_dir, log)
        info = {"scenario": sc.resolved(), "mode": mode, "started_utc": started.isoformat(),
                "seeds": {f"{c}.{k}": v for c, ps in sc.parameters.items() for k, v in ps.items()
                          if "seed" in k},
                "system": system_record(sc.system),
                "fmu_source_digests": digests, "fmu_export_libraries": libraries, "versions": versions(),
                "machine": machine()}
        output.clear()  # the previous run's files: from here on, this run's
        record = RunRecord(output, info)
        result = sc.simulate(fmu_paths, mode=mode, progress=progress)
    except BaseException as exc:  # a build that failed, a run refused before its first step
        _nothing_recorded(output)  # (StepFailure), Ctrl-C before it, a full disk at run.json
        if isinstance(exc, KeyboardInterrupt):
            raise Interrupted("interrupted before the first step; nothing was recorded") from None
        if is_disk_full(exc):
            raise disk_full(folder / "run.json") from None
        if isinstance(exc, TooLarge):  # the master's own check: memory taken since the preflight
            raise scenarios.ScenarioError(f"{sc.name}: {exc}") from None
        raise
    for channel, profile in sc.commands.items():
        result.units.setdefault(f"Commands.{channel}", profile.unit)
        if not result.units[f"Commands.{channel}"]:
            result.units[f"Commands.{channel}"] = profile.unit
    summary = {**run_summary(result), "parameters": result.parameters}  # every value each FMU received
    status = run_status(result)
    # The plots begin in a process of their own, drawing while this one writes the data.
    background = _begin_drawing(output, result, sc, nasa_results) if plots and status != "interrupted" else None
    try:
        return _write_and_draw(output, record, result, sc, folder, status, summary, plots, background,
                               nasa_results)
    finally:
        if background is not None:
            background.stop()  # nothing left running (done already when the plots were drawn)
            shutil.rmtree(staging_folder(output), ignore_errors=True)


def _write_and_draw(output: OutputFolder, record: RunRecord, result: RunResult, sc: scenarios.Scenario,
                    folder: Path, status: str, summary: dict, plots: bool, background,
                    nasa_results: Path | None) -> tuple[RunResult, Path]:
    """The data written, then the plots drawn (or taken from `background`, drawing meanwhile),
    run.json ended with what happened."""
    held = _CtrlC()  # Ctrl-C while the data is written: noted, acted on once it is all on disk
    try:
        write_timeseries(output, result)
    except DiskFull as exc:
        record.end("failed", f"{exc}; the data is kept as far as it was written", plots=[], **summary)
        raise
    finally:
        held.restore()
    if status == "interrupted" or held.pressed:
        reason = (f"{result.stop_reason}" if status == "interrupted" else
                  f"interrupted while the data was written (written whole, {result.stop_reason})")
        record.end("interrupted", f"{reason}; plots not drawn: f16sim plot {folder} draws them", plots=[],
                   **summary)
        if status != "interrupted":
            raise Interrupted(f"interrupted: the data is in {folder}, plots not drawn (f16sim plot {folder})")
        return result, folder
    drawn = []
    if plots:
        try:
            drawn = drawn_into(output, (lambda staging: background.wait()) if background is not None
                               else _drawing(result, sc, nasa_results))
        except Interrupted as exc:
            drawn = plots_counted(len(exc.kept))
            record.end("interrupted", f"interrupted while drawing the plots ({drawn}); f16sim plot {folder} "
                       f"draws them all", plots=[p.name for p in exc.kept], **summary)
            raise Interrupted(f"interrupted while drawing the plots: the data is in {folder}, {drawn} "
                              f"(f16sim plot {folder} draws them all)") from None
        except PlotError as exc:  # one plot failed: the data and the other plots are kept
            record.end(status, f"{exc}; the data is kept, the other plots too", plots=[p.name for p in exc.drawn],
                       **summary)
            raise
        except OSError as exc:
            if not is_disk_full(exc):
                raise
            full = disk_full(Path(exc.filename or folder))
            record.end("failed", f"{full}; the data is kept, the plots drawn so far too",
                       plots=sorted(p.name for p in output.path.glob("*.png")), **summary)
            raise full from None
    record.end(status, None if status == "completed" else result.stop_reason,
               plots=[p.name for p in drawn], **summary)
    return result, folder


def _drawing(result: RunResult, sc: scenarios.Scenario, nasa_results: Path | None = None):
    """draw(folder): the run's plots into `folder` (plots.write_plots, a process per core)."""
    record = system_record(sc.system)

    def draw(staging: Path) -> list[Path]:
        from .io.drawing import plot_workers
        from .io.plots import write_plots  # matplotlib (about 0.45 s to import) only when plotting

        return write_plots(
            staging, result.time, result.signals, result.units, title=sc.name, workers=plot_workers(),
            aircraft=sc.parameters.get("Airframe", {}).get("aircraft", "document"),
            drives=record["connections"], own=tuple(record["not_of_the_suite"]),
            earth_model=sc.parameters.get("Airframe", {}).get("earth_model", "flat"), nasa_results=nasa_results)
    return draw


def _begin_drawing(output: OutputFolder, result: RunResult, sc: scenarios.Scenario,
                   nasa_results: Path | None):
    """The plots drawn into the output's staging folder by a forked process (io/drawing.Background)
    while the data is written; None where this process cannot fork (no os.fork, or not its main
    thread): then they are drawn after the data."""
    import threading

    if not hasattr(os, "fork") or threading.current_thread() is not threading.main_thread():
        return None
    from .io.drawing import Background

    staging = staging_folder(output)
    staging.mkdir(exist_ok=True)
    draw = _drawing(result, sc, nasa_results)
    return Background(lambda: draw(staging))


def system_record(system) -> dict:
    """The run's system as run.json records it: each component's FMU (a suite FMU's name, or the
    path of the .fmu), each input -> the output connected to it, and the components that are not
    the suite's FMUs (what `f16sim plot` draws a sheet of)."""
    return {"components": dict(system.components),
            "connections": {c.target: c.source for c in system.connections},
            "not_of_the_suite": [n for n, m in system.components.items() if external_fmu(m) is not None]}


def _nothing_recorded(output: OutputFolder) -> None:
    """A run that ends before its first step leaves no run folder (nor a run.json without data)."""
    try:
        if "run.json" in output.files:
            output.forget("run.json")
        output.discard()
    except OSError:
        pass


def announce_builds(models: list[str], build_dir: Path, log: Callable[[str], None] | None) -> None:
    """Say which FMUs build_all is about to build, with how many kernel modules it compiles for
    them (a long silence otherwise: that is most of a first run), and which it copies from the
    user's cache of FMUs built before."""
    digests = {m: source_digest(m) for m in models}
    stale = [m for m in models if recorded_digest(Path(build_dir) / f"{m}.fmu") != digests[m]]
    copied = [m for m in stale if is_archived(m, digests[m])]
    built = [m for m in stale if m not in copied]
    if built and log is not None:
        to_compile = kernels.uncached({name: source for m in built for name, source in
                                       kernels.fmu_sources(package_name(m, digests[m]), fmu_folder(m)).items()})
        daveml = " and the Airframe's DaveML models" if "Airframe" in built else ""
        compiling = (f"{len(to_compile)} kernel module{'s' if len(to_compile) > 1 else ''}{daveml} to compile "
                     f"first, {kernels.COMPILE_COST} each, two at a time, once per source version (later "
                     f"runs, from any folder, copy the FMUs); {kernels.ENVIRONMENT_VARIABLE}=plain skips this"
                     if to_compile else "their kernels are in the user's cache")
        log(f"building the {', '.join(built)} FMU{'s' if len(built) > 1 else ''} into {build_dir} "
            f"(new or changed sources; {compiling})")
    if copied and log is not None:
        log(f"copying the {', '.join(copied)} FMU{'s' if len(copied) > 1 else ''} into {build_dir} "
            f"from the user's cache of FMUs built before")


def _built_fmus(sc: scenarios.Scenario, mode: str, build_dir: Path, log: Callable[[str], None] | None
                ) -> tuple[dict[str, Path], dict[str, str], dict[str, str]]:
    """(FMU paths, source digests, export libraries) per model, built first where the sources
    changed (mode "fmi")."""
    fmu_paths, digests, libraries = {}, {}, {}
    if mode != "fmi":
        return fmu_paths, digests, libraries
    models = sorted(set(sc.system.components.values()))
    suite_models = [m for m in models if external_fmu(m) is None]
    announce_builds(suite_models, build_dir, log)
    for built in build_all(build_dir, names=suite_models) if suite_models else ():
        fmu_paths[built.name], digests[built.name], libraries[built.name] = built.path, built.digest, built.export_library
    for model in models:
        if external_fmu(model) is not None:  # an FMU not of the suite, flown as it is
            fmu = fmu_file(model, build_dir)
            fmu_paths[model], digests[model], libraries[model] = fmu.path, fmu.digest, fmu.export_library
    return fmu_paths, digests, libraries


class ProgressBar:
    """A one-line text progress bar on stderr (only when stderr is a terminal, or forced)."""

    def __init__(self, label: str, force: bool = False, width: int = 30):
        self.label, self.width = label, width
        self.enabled = force or sys.stderr.isatty()
        self.start = time.perf_counter()

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        filled = int(self.width * fraction)
        elapsed = time.perf_counter() - self.start
        sys.stderr.write(f"\r{self.label} [{'#' * filled}{'.' * (self.width - filled)}] "
                         f"{100 * fraction:5.1f} %  {elapsed:6.1f} s")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
