"""Fly a scenario: build the FMUs if needed, run the master, write the run folder and plots.

    from f16sim.orchestrator.run import run_scenario
    result, folder = run_scenario("document")           # a bundled name or a TOML path
"""
from __future__ import annotations

import sys
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

from ..fmus.build import DEFAULT_BUILD_DIR, build_fmu, recorded_digest, source_digest
from .cosim.master import RunResult
from .io.results import prepare_run_folder, write_run
from .provenance import machine, versions
from .scenario import schema as scenarios


def run_scenario(which: str | Path | scenarios.Scenario, out: Path | None = None,
                 runs_dir: Path = Path("runs"), mode: str = "fmi", build_dir: Path = DEFAULT_BUILD_DIR,
                 plots: bool = True, progress: Callable[[float], None] | None = None,
                 log: Callable[[str], None] | None = None) -> tuple[RunResult, Path]:
    """Run a scenario and write its folder (default runs/<timestamp>-<name>/); return both.

    The folder is checked before the run (results.prepare_run_folder: an `out` that holds
    anything but a previous run of the same scenario is refused with OutputFolderError).
    A run that stops early (stop condition, FMU error, Ctrl-C) still writes everything it
    recorded; result.stop_reason says why and when. log(line): what the run does that takes
    time before the first step (building FMUs).
    """
    sc = which if isinstance(which, scenarios.Scenario) else scenarios.load(which)
    started = datetime.now(timezone.utc)
    folder = Path(out) if out else Path(runs_dir) / f"{started:%Y%m%dT%H%M%S}-{sc.name}"
    if out is None and folder.exists() and any(folder.iterdir()):
        folder = folder.with_name(folder.name + f"-{time.monotonic_ns() % 10**6}")
    prepare_run_folder(folder, sc.name)
    try:
        fmu_paths, digests, libraries = _built_fmus(sc, mode, build_dir, log)
        result = sc.simulate(fmu_paths, mode=mode, progress=progress)
    except BaseException:  # a build that failed, a run refused before its first step (StepFailure)
        if not any(folder.iterdir()):
            folder.rmdir()  # nothing was recorded: leave no empty run folder behind
        raise
    for channel, profile in sc.commands.items():
        result.units.setdefault(f"Commands.{channel}", profile.unit)
        if not result.units[f"Commands.{channel}"]:
            result.units[f"Commands.{channel}"] = profile.unit
    info = {"scenario": sc.resolved(), "mode": mode, "started_utc": started.isoformat(),
            "parameters": result.parameters,  # every value each FMU received (system.py, bindings)
            "seeds": {f"{c}.{k}": v for c, ps in sc.parameters.items() for k, v in ps.items()
                      if "seed" in k},
            "fmu_source_digests": digests, "fmu_export_libraries": libraries, "versions": versions(),
            "machine": machine()}
    write_run(folder, result, info)
    if plots:
        from .io.plots import write_plots  # matplotlib (about 0.45 s to import) only when plotting

        write_plots(folder, result.time, result.signals, result.units, title=sc.name,
                    aircraft=sc.parameters["Airframe"].get("aircraft", "document"))
    return result, folder


def announce_builds(models: list[str], build_dir: Path, log: Callable[[str], None] | None) -> None:
    """Say which FMUs build_fmu is about to build (a few seconds of apparent silence otherwise)."""
    stale = [m for m in models if recorded_digest(Path(build_dir) / f"{m}.fmu") != source_digest(m)]
    if stale and log is not None:
        log(f"building the {', '.join(stale)} FMU{'s' if len(stale) > 1 else ''} into {build_dir} "
            f"(new or changed sources; about a second per FMU)")


def _built_fmus(sc: scenarios.Scenario, mode: str, build_dir: Path, log: Callable[[str], None] | None
                ) -> tuple[dict[str, Path], dict[str, str], dict[str, str]]:
    """(FMU paths, source digests, export libraries) per model, built first where the sources
    changed (mode "fmi")."""
    fmu_paths, digests, libraries = {}, {}, {}
    if mode != "fmi":
        return fmu_paths, digests, libraries
    models = sorted(set(sc.system.components.values()))
    announce_builds(models, build_dir, log)
    for model in models:
        built = build_fmu(model, build_dir)
        fmu_paths[model], digests[model], libraries[model] = built.path, built.digest, built.export_library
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
