"""Writing and reading a run's folder: time series (CSV with units, MATLAB .mat) and run.json.

    runs/<timestamp>-<scenario>/
        timeseries.csv    header row of signal names, second row of units, then samples
        timeseries.mat    one variable per signal (dots become double underscores) plus `time`
        run.json          resolved scenario, seeds, FMU digests and versions, stop reason, wall time
        *.png             the plots (orchestrator/io/plots.py)

`--out` to an existing folder: an empty one is used; a previous run folder of the same scenario
is replaced whole (its data and plots removed first, so no old plot stays beside new data);
anything else is refused (`prepare_run_folder`), so a run never mixes with other files.
"""
from __future__ import annotations

import csv
import json
import os
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.io import savemat

from ..cosim.master import RunResult


RUN_FILES = ("timeseries.csv", "timeseries.mat", "run.json")


class RunFolderError(ValueError):
    """A folder that is not a readable run folder: the message names the folder and what is wrong."""


class OutputFolderError(ValueError):
    """A run folder that cannot or must not be written: the message names the folder and why."""


def mat_name(signal: str) -> str:
    """A MATLAB-valid variable name for a signal ("Airframe.alpha" -> "Airframe__alpha")."""
    name = re.sub(r"\W", "_", signal.replace(".", "__"))
    return name[:63]


def write_run(folder: Path, result: RunResult, info: dict) -> Path:
    """Write the run's files into `folder` (created); returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = list(result.signals)
    # The .mat file is written beside the CSV, in a thread: most of its time is zlib compressing,
    # which runs without the GIL, while the CSV's float formatting holds it.
    with ThreadPoolExecutor(max_workers=1) as mat_writer:
        mat = mat_writer.submit(savemat, folder / "timeseries.mat",
                                {"time": result.time, **{mat_name(n): result.signals[n] for n in names}},
                                do_compression=True)
        with open(folder / "timeseries.csv", "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["time", *names])
            writer.writerow(["s", *(result.units.get(n, "") for n in names)])
            columns = np.column_stack([result.time, *(result.signals[n] for n in names)]) if names \
                else result.time[:, None]
            _write_rows(f, columns)
        mat.result()  # raises what savemat raised
    summary = {
        "stop_reason": result.stop_reason,
        "failed": result.failed,
        "stop_time_s": result.stop_time,
        "steps": result.steps,
        "wall_time_s": result.wall_time,
        "real_time_factor": result.real_time_factor,
        "stepping": result.stepping,  # the C stepper or the Python calls (orchestrator/cosim/stepping.py)
        "units": result.units,
        **info,
    }
    (folder / "run.json").write_text(json.dumps(summary, indent=2, default=str))
    return folder


def _write_rows(f, columns: np.ndarray, rows_per_write: int = 4096) -> None:
    """The samples as csv.writer writes them, byte for byte: each float's repr, comma-separated,
    CRLF line ends. Joined directly: a float's repr never needs quoting, and the writer's per-field
    quoting checks cost a third of the time. A few thousand rows per write keep the memory small."""
    for start in range(0, len(columns), rows_per_write):
        f.writelines([",".join(map(repr, row)) + "\r\n"
                      for row in columns[start:start + rows_per_write].tolist()])


def prepare_run_folder(folder: Path, scenario_name: str) -> None:
    """Before a run: create `folder`, or clear the previous run of the same scenario in it.

    Refused (OutputFolderError): a path that is a file, a folder that cannot be created or
    written, and a non-empty folder that is not a run folder of `scenario_name`.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputFolderError(f"--out {folder}: is a file, not a folder")
    if folder.is_dir() and any(folder.iterdir()):
        previous = _run_record(folder)
        name = (previous.get("scenario") or {}).get("name") if previous else None
        if name != scenario_name:
            what = (f"a run folder of scenario {name!r}" if previous else
                    "not a run folder")
            raise OutputFolderError(f"--out {folder}: not empty and {what}; a run replaces only a "
                                    f"previous run of the same scenario ({scenario_name!r}): choose a "
                                    f"new or empty folder")
        for path in folder.iterdir():  # the previous run's files, so nothing old stays
            if path.name in RUN_FILES or path.suffix == ".png":
                path.unlink()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if not os.access(folder, os.W_OK | os.X_OK):
            raise PermissionError(13, "Permission denied")
    except OSError as exc:
        raise OutputFolderError(f"--out {folder}: cannot create or write the folder: "
                                f"{exc.strerror or exc}") from None


def _run_record(folder: Path) -> dict | None:
    try:
        record = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


@dataclass
class RunFolder:
    """What `f16sim plot` needs from a run folder."""

    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    scenario_name: str
    aircraft: str


def read_run(folder: Path) -> RunFolder:
    """A run folder's time series and, from run.json, its scenario's name and aircraft.

    Raises RunFolderError for a missing path, a file, a folder without timeseries.csv (a
    campaign folder says so) or a damaged CSV.
    """
    folder = Path(folder)
    if not folder.exists():
        raise RunFolderError(f"{folder}: no such folder")
    if not folder.is_dir():
        raise RunFolderError(f"{folder}: is a file; expected a run folder (runs/<timestamp>-<scenario>/)")
    if not (folder / "timeseries.csv").is_file():
        kind = ("a campaign folder (its plots are drawn by f16sim campaign)"
                if (folder / "campaign.json").exists() else "not a run folder")
        raise RunFolderError(f"{folder}: {kind}; a run folder holds timeseries.csv and run.json")
    time, signals, units = read_timeseries(folder)
    record = _run_record(folder) or {}
    scenario = record.get("scenario") or {}
    aircraft = ((scenario.get("parameters") or {}).get("Airframe") or {}).get("aircraft", "document")
    return RunFolder(time, signals, units, str(scenario.get("name", folder.name)), str(aircraft))


def read_timeseries(folder: Path) -> tuple[np.ndarray, dict[str, np.ndarray], dict[str, str]]:
    """(time, signals, units) from a run folder's timeseries.csv (as write_run writes it).

    A folder from anywhere may be damaged: anything that is not that layout (no file, not text, a
    missing header or units row, a row of the wrong length, a value that is not a number) raises
    RunFolderError naming the file, the line and the problem."""
    path = Path(folder) / "timeseries.csv"
    where = repr(str(path)) if not str(path).isprintable() else str(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.reader(f)
            names, units = next(reader, None), next(reader, None)
            if not names or names[0] != "time":
                raise RunFolderError(f"{where}: line 1: expected the header 'time,<signal>,...', got "
                                     f"{_shown(names)}")
            if units is None or len(units) != len(names):
                raise RunFolderError(f"{where}: line 2: expected {len(names)} units (one per column) "
                                     f"in a row of units, got {_shown(units)}")
            rows = []
            for line, row in enumerate(reader, start=3):
                if len(row) != len(names):
                    raise RunFolderError(f"{where}: line {line}: {len(row)} values, expected "
                                         f"{len(names)}, one per column (a truncated or edited file?)")
                try:
                    rows.append([float(x) for x in row])
                except ValueError:
                    bad = next(x for x in row if not _is_number(x))
                    raise RunFolderError(f"{where}: line {line}: {_shown(bad)} is not a number") from None
    except FileNotFoundError:
        raise RunFolderError(f"{where}: no such file (not a run folder?)") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise RunFolderError(f"{where}: cannot read: {' '.join(str(exc).split())}") from None
    if not rows:
        raise RunFolderError(f"{where}: no samples")
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    signals = {n: data[:, j] for j, n in enumerate(names) if n != "time"}
    return data[:, 0], signals, dict(zip(names[1:], units[1:]))


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _shown(value, limit: int = 80) -> str:
    """A value from the file for a one-line message: repr (escapes newlines), shortened."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."
