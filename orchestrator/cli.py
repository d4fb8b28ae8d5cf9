"""`f16sim`: the suite's command line.

    f16sim run [SCENARIO] [--out DIR] [--mode fmi|monolithic] [--no-plots]   fly (default: document)
    f16sim plot RUN_FOLDER                                                   redraw a run's plots
    f16sim list-scenarios                                                    the bundled scenarios
    f16sim describe [FMU ...]                                                variables with units
    f16sim build-fmus [--out DIR] [--force] [NAME ...] [--daveml MODEL.dml [--name N]]  build the FMUs
    f16sim trim --airspeed V --altitude H [--gamma-deg G] [--turn-rate-deg-s W] [--aircraft A] [--out DIR]
                                                                             trim and modes
    f16sim linearize --airspeed V --altitude H [...] --out DIR [--actuators] [--sensors]
                                                                             + A, B, C, D files
    f16sim export-ssp [SCENARIO] [--out FILE.ssp]                            SSP 1.0 archive
    f16sim campaign SCENARIO [--runs N] [--seed S] [--workers K] [--scheduler ADDRESS] [--serial]
                    [--format csv|parquet] [--out DIR] [--no-plots]          Monte Carlo on Dask
    f16sim --version                                                         the suite's version

An ordinary mistake (a bad scenario, an unknown FMU, a folder that is not a run, an `--out` that
must not be written: orchestrator/io/outputs.py, an unreachable scheduler) is one line on stderr
and a non-zero exit, never a traceback: 2 for what the command line or the scenario asked, 1 for a
run that failed (a full disk among the reasons). Ctrl-C at any moment: one line saying what was
kept, exit 130.
"""
from __future__ import annotations

import argparse
import math
import os
import shutil
import sys
import textwrap
from pathlib import Path

SUMMARY_SIGNALS = [  # (signal, label, to display, unit)
    ("Airframe.airspeed", "airspeed V", 1.0, "m/s"),
    ("Airframe.altitude", "altitude h", 1.0, "m"),
    ("Airframe.alpha", "alpha", 180 / math.pi, "deg"),
    ("Airframe.beta", "beta", 180 / math.pi, "deg"),
    ("Airframe.theta", "theta", 180 / math.pi, "deg"),
    ("Airframe.phi", "phi", 180 / math.pi, "deg"),
    ("Airframe.q", "pitch rate q", 180 / math.pi, "deg/s"),
    ("Airframe.r", "yaw rate r", 180 / math.pi, "deg/s"),
    ("Airframe.load_factor", "load factor", 1.0, "-"),
]


def _run(args) -> int:
    from .cosim.master import StepFailure
    from .io.outputs import DiskFull
    from .scenario.values import ScenarioError
    from .run import ProgressBar, run_scenario

    bar = ProgressBar(f"{args.scenario}", force=args.progress)
    try:
        result, folder = run_scenario(args.scenario, out=args.out, mode=args.mode,
                                      build_dir=args.build_dir, plots=not args.no_plots, progress=bar,
                                      log=lambda line: print(line, file=sys.stderr, flush=True),
                                      nasa_results=args.nasa_results)
    except ScenarioError as exc:
        bar.close()
        for line in str(exc).splitlines() or [""]:  # an SSP archive's mistakes: one line each
            print(f"f16sim run: scenario refused: {line}", file=sys.stderr)
        return 2
    except (StepFailure, DiskFull) as exc:  # refused at initialisation: nothing was recorded; or
        bar.close()                        # the disk filled: the data kept as far as written
        print(f"f16sim run: {exc}", file=sys.stderr)
        return 1
    except BaseException:
        bar.close()
        raise
    bar.close()
    print(f"{result.stop_reason}; simulated {result.stop_time:.3f} s in {result.wall_time:.2f} s wall "
          f"(real-time factor {result.real_time_factor:.1f}, mode {args.mode}"
          f"{', ' + result.stepping if args.mode == 'fmi' else ''})")
    print(f"{'':14}{'final':>12}{'min':>12}{'max':>12}")
    for name, label, factor, unit in SUMMARY_SIGNALS:
        if name in result.signals and len(result.signals[name]):
            v = result.signals[name] * factor
            print(f"{label:14}{v[-1]:12.4g}{v.min():12.4g}{v.max():12.4g}  {unit}")
    print(f"results: {folder}")
    if result.stop_reason.startswith("interrupted"):
        print(f"f16sim run: {result.stop_reason}: the data recorded until then is in {folder}; plots not "
              f"drawn (f16sim plot {folder} draws them)", file=sys.stderr)
        return 130  # the shell's code for Ctrl-C, given as an exit status: the run ended cleanly
    return 1 if result.failed else 0


NASA_RESULTS_HELP = ("a folder of NASA's check-case results (Atmos_<case>_sim_<n>.csv[.gz], as "
                     "published with nasa/simupy-flight): a nesc-<case> scenario is drawn over them "
                     "(nasa_results.png)")


def _plot(args) -> int:
    from .io.drawing import plot_workers
    from .io.outputs import OutputFolder, drawn_into
    from .io.plots import write_plots
    from .io.results import RUN, RunFolderError, read_run

    try:
        run = read_run(args.folder)
    except RunFolderError as exc:
        print(f"f16sim plot: {exc}", file=sys.stderr)
        return 2
    # Drawn aside and moved in: a plot replaces only a file the folder's manifest lists.
    for path in drawn_into(OutputFolder.existing(args.folder, RUN, run.scenario_name), lambda staging: write_plots(
            staging, run.time, run.signals, run.units, title=run.scenario_name, aircraft=run.aircraft, workers=plot_workers(),
            drives=run.drives, own=run.own, earth_model=run.earth_model,
            nasa_results=args.nasa_results)):
        print(path)
    return 0


def _list(args) -> int:
    from .scenario import schema as scenario

    names = scenario.bundled()
    width = max(map(len, names))
    indent = width + 12  # the name, two spaces, " 50.0 s", two spaces
    columns = max(60, shutil.get_terminal_size((100, 24)).columns) - indent
    for name in names:
        sc = scenario.load(name)
        # two lines at most, cut between words and said so; `f16sim run NAME` records it whole
        lines = textwrap.wrap(" ".join(sc.description.split()), columns, max_lines=2,
                              break_on_hyphens=False, placeholder=" ...") or [""]
        print(f"{name:{width}}  {sc.duration:6.1f} s  {lines[0]}")
        for line in lines[1:]:
            print(" " * indent + line)
    return 0


def _describe(args) -> int:
    from fmpy import read_model_description

    from ..fmus import build, registry
    from .run import announce_builds

    names = args.names or list(registry.FMU_FOLDERS)
    if _unknown_fmus("describe", names):
        return 2
    announce_builds(names, args.build_dir, lambda line: print(line, file=sys.stderr, flush=True))
    for name in names:
        md = read_model_description(str(build.build_fmu(name, args.build_dir).path))
        print(f"{name}: {md.description}")
        for v in md.modelVariables:
            unit = v.unit or ("" if v.type != "Real" else "1")
            bounds = ""
            if v.min is not None or v.max is not None:
                bounds = f" [{v.min if v.min is not None else ''}, {v.max if v.max is not None else ''}]"
            print(f"  {v.causality:9} {v.name:32} {v.type:7} {unit:8} start={v.start}{bounds}  {v.description}")
        print()
    return 0


def _unknown_fmus(command: str, names: list[str]) -> bool:
    """Say so (one line) and return True when a name is not one of the suite's FMUs."""
    from ..fmus import registry

    known = [*registry.FMU_FOLDERS, *registry.DAVEML_FMUS]
    unknown = [n for n in names if n not in known]
    if unknown:
        print(f"f16sim {command}: unknown FMU {', '.join(map(repr, unknown))}; the FMUs: "
              f"{', '.join(known)}", file=sys.stderr)
    return bool(unknown)


def _build_fmus(args) -> int:
    from ..fmus import build
    from .io.outputs import OutputFolder

    if _unknown_fmus("build-fmus", args.names):
        return 2

    def built_here(path: Path) -> bool:
        """An FMU the suite built (its build record inside) or a build's staging left-over: a build
        folder is shared with every command's --build-dir, whose builds write no manifest."""
        model = path.name.removeprefix(".").split(".fmu")[0]
        if "/" in path.relative_to(out).as_posix() or not build.FMU_NAME.fullmatch(model):
            return False  # a DaveML FMU may have any plain name (build.daveml_fmu_name)
        return path.name == f".{model}.fmu.{path.name.split('.')[-2]}.tmp" or (
            path.name == f"{model}.fmu" and build.recorded_digest(path) is not None)

    out = Path(args.out)
    output = OutputFolder.claim(out, "FMU build", ours=built_here)
    daveml = ["--daveml", str(args.daveml)] if args.daveml is not None else []
    daveml += ["--name", args.name] if args.name is not None else []  # alone: refused by build.main
    code = build.main([*args.names, "--out", str(out), *daveml] + (["--force"] if args.force else [])
                      + (["--export-library", args.export_library] if args.export_library else []))
    built = list(args.names or ([] if args.daveml is not None else build.fmu_names()))
    if args.daveml is not None and code == 0:
        built.append(build.daveml_fmu_name(args.daveml, args.name))
    output.done(*(f"{n}.fmu" for n in built if (out / f"{n}.fmu").is_file()))
    return code


def _trim(args) -> int:
    from .analysis.linearize import linearize, modes, modes_report, save_modes, with_actuators, with_sensors
    from ..fmus.airframe.parameters import aircraft_from_parameters
    from ..fmus.common.errors import ParameterError
    from .analysis.trim import DEG, FlightCondition, TrimError, save_trim, trim
    from .io.outputs import OutputFolder

    # checked before the trim: a folder that must not be written is refused before any work
    output = OutputFolder.claim(args.out, "linear model") if args.out is not None else None
    try:
        aircraft = aircraft_from_parameters({"aircraft": args.aircraft, "cg_position": args.cg_position})
        result = trim(FlightCondition(
            airspeed=args.airspeed, altitude=args.altitude, flight_path_angle=args.gamma_deg * DEG,
            turn_rate=args.turn_rate_deg_s * DEG,
            sideslip=None if args.sideslip_deg is None else args.sideslip_deg * DEG,
            nozzle_pitch=args.nozzle_pitch_deg * DEG, alpha_max=args.alpha_max_deg * DEG), aircraft)
    except (TrimError, ParameterError) as exc:
        if output is not None:
            output.discard()  # no trim: no folder made for it stays behind
        print(f"f16sim {args.command}: {exc}", file=sys.stderr)
        return 2
    print(result.report())
    lin = linearize(result)
    found = modes(lin)
    print("modes (airframe, 12-state linearisation; Richardson error estimate of A "
          f"{lin.accuracy['A']:.1e}):")
    print(modes_report(found))
    if output is not None:
        out = output.path
        model, added = lin, []
        if getattr(args, "actuators", False):
            model, added = with_actuators(model), added + ["actuator"]
        if getattr(args, "sensors", False):
            model, added = with_sensors(model), added + ["sensor"]
        output.clear()  # a previous linear model's files: none stays beside the new ones
        with output.atomic("trim.json") as staged:
            save_trim(result, staged)
        with output.atomic("modes.json") as staged_json, output.atomic("modes.csv") as staged_csv:
            save_modes(found, staged_json, staged_csv)
        for name, save in (("linear_model.npz", model.save_npz), ("linear_model.mat", model.save_mat)):
            with output.atomic(name) as staged, open(staged, "wb") as f:
                save(f)  # a file object: np.savez would add ".npz" to the temporary's name
        print(f"written: {out}/trim.json, modes.json, modes.csv, linear_model.npz, linear_model.mat"
              + (f" (with {' and '.join(added)} dynamics)" if added else ""))
    return 0


def _export_ssp(args) -> int:
    from .scenario import schema as scenarios
    from .scenario.values import ScenarioError
    from .io.ssp import ExportError, export_ssp

    try:
        sc = scenarios.load(args.scenario)
        path = export_ssp(args.out or Path(f"{sc.name}.ssp"), sc, build_dir=args.build_dir,
                          option="--out" if args.out else "the default file")
    except (ExportError, ScenarioError, FileNotFoundError) as exc:
        print(f"f16sim export-ssp: {exc}", file=sys.stderr)
        return 2
    print(f"written: {path} (SystemStructure.ssd, {len(sc.system.components)} FMUs, a parameter set "
          f"per component; {sc.duration:g} s at {sc.step:g} s)")
    return 0


def _campaign(args) -> int:
    from .campaign import SchedulerError, run_campaign, summary
    from .io.outputs import DiskFull
    from .scenario.values import ScenarioError
    from .run import ProgressBar

    bar = ProgressBar(f"{args.scenario}", force=args.progress)

    def progress(done: int, failed: int, total: int) -> None:
        bar.label = f"{args.scenario}: {done}/{total} runs, {failed} failed"
        bar(done / total)

    try:
        result = run_campaign(args.scenario, runs=args.runs, seed=args.seed, workers=args.workers,
                              scheduler=args.scheduler, serial=args.serial, fmt=args.format, out=args.out,
                              build_dir=args.build_dir, plots=not args.no_plots, progress=progress)
    except (ScenarioError, SchedulerError) as exc:
        bar.close()
        print(f"f16sim campaign: {exc}", file=sys.stderr)
        return 2
    except DiskFull as exc:
        bar.close()
        print(f"f16sim campaign: {exc}", file=sys.stderr)
        return 1
    except BaseException:
        bar.close()
        raise
    bar.close()
    for record in result.records:
        if record["status"] == "failed":
            print(f"run {record['run']} failed: {record['error'].splitlines()[0]}", file=sys.stderr)
    print(summary(result))
    print(f"results: {result.folder}")
    if result.interrupted:
        print(f"f16sim campaign: interrupted: {result.totals['done']} runs recorded in {result.folder}, "
              f"{result.totals['not_run']} not run", file=sys.stderr)
        return 130
    return 1 if result.failed else 0


def _add_trim_arguments(p, out_required: bool) -> None:
    from ..fmus.airframe.data_sets import DATA_SETS
    from ..fmus.airframe.nasa_f16 import REFERENCE_CG

    p.add_argument("--airspeed", type=float, required=True, help="airspeed V (m/s)")
    p.add_argument("--altitude", type=float, required=True, help="geometric altitude h (m)")
    p.add_argument("--gamma-deg", type=float, default=0.0, help="flight-path angle (deg, climb > 0)")
    p.add_argument("--turn-rate-deg-s", type=float, default=0.0,
                   help="steady coordinated turn rate (deg/s, right > 0)")
    p.add_argument("--sideslip-deg", type=float, help="steady sideslip (deg) instead of coordinated")
    p.add_argument("--nozzle-pitch-deg", type=float, default=0.0, help="fixed nozzle pitch (deg)")
    p.add_argument("--alpha-max-deg", type=float, default=25.0, help="alpha bound (deg)")
    p.add_argument("--aircraft", choices=DATA_SETS, default="document",
                   help="aircraft data set (default: document)")
    p.add_argument("--cg-position", type=float, default=REFERENCE_CG,
                   help="nasa_f16: CG position, fraction of the MAC (default 0.35)")
    p.add_argument("--out", type=Path, required=out_required,
                   help="folder for trim.json, modes.json/.csv, linear_model.npz/.mat")
    p.set_defaults(handler=_trim)


def main(argv: list[str] | None = None) -> int:
    """The command's exit status. Ctrl-C anywhere (the imports, a build, the flight, the writing,
    the plots) ends in one line, "f16sim <command>: interrupted ...", saying what was kept, and 130."""
    try:
        return _main(argv)
    except KeyboardInterrupt as exc:
        from .io.outputs import Interrupted

        words = [a for a in (sys.argv[1:] if argv is None else argv) if not str(a).startswith("-")]
        command = f"f16sim {words[0]}" if words else "f16sim"
        print(f"{command}: {exc if isinstance(exc, Interrupted) else 'interrupted'}", file=sys.stderr)
        return 130


def _fmi_run(argv: list[str]) -> bool:
    """Whether `argv` is `run` through FMI (the default mode), read before the parser is built
    (building it imports physics modules: the aircraft data sets for trim's choices)."""
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("command", nargs="?")
    pre.add_argument("--mode", default="fmi")
    known, _ = pre.parse_known_args(argv)
    return known.command == "run" and known.mode == "fmi"


def _main(argv: list[str] | None) -> int:
    if _fmi_run(sys.argv[1:] if argv is None else [str(a) for a in argv]):
        # The physics runs in the FMUs: in this process the cores only declare the variables, so
        # the in-process kernels are not compiled for it (fmus/kernels.py, use_plain_in_process).
        from ..fmus import kernels
        kernels.use_plain_in_process("an FMI run: the physics runs in the FMUs' own kernels")
    from ..fmus import build, native, registry
    from ..fmus.common.steps import COMMUNICATION_STEP
    from .io.outputs import DiskFull, OutputFolderError, PlotError, disk_full, is_disk_full

    parser = argparse.ArgumentParser(prog="f16sim", description="F-16 6-DOF co-simulation suite")
    parser.add_argument("--version", action="version", version=f"f16sim {_version()}")
    commands = parser.add_subparsers(dest="command", required=True)

    p = commands.add_parser("run", help="fly a scenario (default: the document's set-up)")
    p.add_argument("scenario", nargs="?", default="document", help="bundled name or TOML file")
    p.add_argument("--out", type=Path, help="run folder (default runs/<timestamp>-<scenario>/)")
    p.add_argument("--mode", choices=["fmi", "monolithic"], default="fmi",
                   help="fmi: the FMUs through fmpy (default); monolithic: the same models in-process")
    p.add_argument("--no-plots", action="store_true", help="write the data only")
    p.add_argument("--build-dir", type=Path, default=build.DEFAULT_BUILD_DIR, help="where FMUs are built")
    p.add_argument("--progress", action="store_true", help="show the progress bar even without a terminal")
    p.add_argument("--nasa-results", type=Path, metavar="DIR", help=NASA_RESULTS_HELP)
    p.set_defaults(handler=_run)

    p = commands.add_parser("plot", help="draw the plots of a run folder")
    p.add_argument("folder", type=Path, help="a folder `f16sim run` wrote (timeseries.csv and run.json)")
    p.add_argument("--nasa-results", type=Path, metavar="DIR", help=NASA_RESULTS_HELP)
    p.set_defaults(handler=_plot)

    p = commands.add_parser("list-scenarios", help="list the bundled scenarios")
    p.set_defaults(handler=_list)

    p = commands.add_parser("describe", help="each FMU's variables, units and ranges")
    p.add_argument("names", nargs="*", help=f"FMUs (default all: {', '.join(registry.FMU_FOLDERS)})")
    p.add_argument("--build-dir", type=Path, default=build.DEFAULT_BUILD_DIR,
                   help="where FMUs are built (built first if their sources changed; default %(default)s)")
    p.set_defaults(handler=_describe)

    p = commands.add_parser("build-fmus", help="build every FMU into a build folder")
    p.add_argument("names", nargs="*", help="FMUs to build (default all: "
                   f"{', '.join([*registry.FMU_FOLDERS, *registry.DAVEML_FMUS])})")
    p.add_argument("--daveml", type=Path, metavar="MODEL.dml",
                   help="build an FMU of any static DaveML (ANSI/AIAA S-119) model: inputs, outputs and "
                        "constants as FMU inputs, outputs and tunable parameters, SI; its checkData "
                        "run as a self-test first (fmus/daveml_fmu/README.md)")
    p.add_argument("--name", help="with --daveml: the FMU's name (default: the model file's stem)")
    p.add_argument("--out", default=str(build.DEFAULT_BUILD_DIR), help="output folder (default %(default)s)")
    p.add_argument("--force", action="store_true", help="rebuild even when up to date")
    p.add_argument("--export-library", choices=("auto", "f16sim", "pythonfmu"), default=None,
                   help="the FMUs' native library: auto (default: f16sim where a C compiler is found), "
                        "f16sim, or pythonfmu's prebuilt one (docs/interop.md)")
    p.set_defaults(handler=_build_fmus)

    p = commands.add_parser("trim", help="trim for a flight condition; print the trim and the modes")
    _add_trim_arguments(p, out_required=False)

    p = commands.add_parser("linearize", help="trim, then write A, B, C, D (.npz, .mat) and the modes")
    _add_trim_arguments(p, out_required=True)
    p.add_argument("--actuators", action="store_true",
                   help="include the actuators' linear dynamics (inputs become the commands)")
    p.add_argument("--sensors", action="store_true",
                   help="append the IMU's filters and delay (outputs <quantity>_<axis>_measured)")

    p = commands.add_parser("export-ssp", help="write the system and a scenario as an SSP 1.0 archive")
    p.add_argument("scenario", nargs="?", default="document",
                   help="bundled name or TOML file; its commands must be constant")
    p.add_argument("--out", type=Path, help="archive to write (default <scenario>.ssp)")
    p.add_argument("--build-dir", type=Path, default=build.DEFAULT_BUILD_DIR, help="where FMUs are built")
    p.set_defaults(handler=_export_ssp)

    p = commands.add_parser("campaign", help="Monte Carlo: many runs of a scenario with drawn seeds and "
                                             "dispersed parameters, on Dask (docs/campaign.md)")
    p.add_argument("scenario", help="bundled name or TOML file with [campaign] / [dispersions]")
    p.add_argument("--runs", type=int, help="number of runs (default: [campaign] runs)")
    p.add_argument("--seed", type=int, help="campaign seed (default: [campaign] seed)")
    p.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    p.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--serial", action="store_true", help="all runs in this process, without Dask")
    p.add_argument("--format", choices=["csv", "parquet"], default="csv",
                   help="metrics table format (parquet needs pyarrow: pip install 'f16sim[parquet]')")
    p.add_argument("--out", type=Path, help="folder (default runs/<timestamp>-<scenario>-campaign/)")
    p.add_argument("--no-plots", action="store_true", help="no percentile-band plots")
    p.add_argument("--build-dir", type=Path, default=build.DEFAULT_BUILD_DIR, help="where FMUs are built")
    p.add_argument("--progress", action="store_true", help="show the progress bar even without a terminal")
    p.set_defaults(handler=_campaign)

    def _check_fmu(args) -> int:  # one FMU alone; the checks and the report: orchestrator/check_fmu.py
        from .check_fmu import command
        return command(args.path, slot=args.slot, n_steps=args.steps, step=args.step_size,
                       build_dir=args.build_dir, scenario=args.scenario)

    p = commands.add_parser("check-fmu", help="check one FMU alone: validation, FMI life cycle, reset, "
                                              "state, clean exit, and with --slot its fit in the system")
    p.add_argument("path", help="the .fmu file (or a suite FMU's name: built from source)")
    p.add_argument("--slot", help="the place in the suite's system it should fit: "
                                  f"{', '.join(registry.FMU_FOLDERS)} (a Controller: a [controller] "
                                  "table's default wiring)")
    p.add_argument("--scenario", type=Path, help="with --slot: wired by this scenario's tables for the slot "
                                                 "([controller] or [components.SLOT]), checked as f16sim run checks it")
    p.add_argument("--steps", type=int, default=1000, help="steps of the life-cycle run (default 1000)")
    p.add_argument("--step-size", type=float, default=COMMUNICATION_STEP,
                   help=f"communication step, s (default {COMMUNICATION_STEP:g})")
    p.add_argument("--build-dir", type=Path, default=build.DEFAULT_BUILD_DIR,
                   help="where a suite FMU given by name is built")
    p.set_defaults(handler=_check_fmu)

    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except BrokenPipeError:  # the reader left (`f16sim list-scenarios | head`): nothing to say
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the unflushed rest goes nowhere
        return 0
    except OSError as exc:  # a path that cannot be read or written: the system's own words
        if is_disk_full(exc) and exc.filename and not isinstance(exc, DiskFull):
            exc = disk_full(Path(exc.filename))  # which file, what was written, what is free
        where = f": {exc.filename}" if exc.filename and not isinstance(exc, DiskFull) else ""
        print(f"f16sim {args.command}: {exc.strerror or exc}{where}", file=sys.stderr)
        return 1
    except PlotError as exc:  # one plot could not be drawn: the others are kept
        print(f"f16sim {args.command}: {exc}", file=sys.stderr)
        return 1
    except (native.NativeBuildError, OutputFolderError) as exc:
        # F16SIM_KERNELS or F16SIM_EXPORT_LIBRARY names no choice, what it asks for cannot be built
        # here, or the cache of compiled libraries was refused; an --out that must not be written
        # (orchestrator/io/outputs.py)
        print(f"f16sim {args.command}: {exc}", file=sys.stderr)
        return 2


def _version() -> str:
    from importlib.metadata import version

    return version("f16sim")


def entry() -> None:
    """The console command."""
    sys.exit(main())


if __name__ == "__main__":
    entry()
