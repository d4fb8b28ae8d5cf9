"""Writing and reading a run's folder: time series (CSV with units, MATLAB .mat) and run.json.

    runs/<timestamp>-<scenario>/
        timeseries.csv    header row of signal names, second row of units, then samples
        timeseries.mat    one variable per signal (dots become double underscores) plus `time`
        run.json          resolved scenario, seeds, FMU digests and versions, stop reason, wall time
"""
from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import numpy as np
from scipy.io import savemat

from .master import RunResult


def mat_name(signal: str) -> str:
    """A MATLAB-valid variable name for a signal ("Airframe.alpha" -> "Airframe__alpha")."""
    name = re.sub(r"\W", "_", signal.replace(".", "__"))
    return name[:63]


def write_run(folder: Path, result: RunResult, info: dict) -> Path:
    """Write the run's files into `folder` (created); returns the folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    names = list(result.signals)
    with open(folder / "timeseries.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["time", *names])
        writer.writerow(["s", *(result.units.get(n, "") for n in names)])
        columns = np.column_stack([result.time, *(result.signals[n] for n in names)]) if names else \
            result.time[:, None]
        writer.writerows(columns.tolist())
    savemat(folder / "timeseries.mat",
            {"time": result.time, **{mat_name(n): result.signals[n] for n in names}},
            do_compression=True)
    summary = {
        "stop_reason": result.stop_reason,
        "failed": result.failed,
        "stop_time_s": result.stop_time,
        "steps": result.steps,
        "wall_time_s": result.wall_time,
        "real_time_factor": result.real_time_factor,
        "units": result.units,
        **info,
    }
    (folder / "run.json").write_text(json.dumps(summary, indent=2, default=str))
    return folder


class RunFolderError(ValueError):
    """A run folder that cannot be read: the one-line message names the file, the line, the problem."""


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
                raise RunFolderError(f"{where}: line 2: expected {len(names)} units (one per "
                                     f"column), got {_shown(units)}")
            rows = []
            for line, row in enumerate(reader, start=3):
                if len(row) != len(names):
                    raise RunFolderError(f"{where}: line {line}: {len(row)} values, expected "
                                         f"{len(names)} (one per column)")
                try:
                    rows.append([float(x) for x in row])
                except ValueError:
                    bad = next(x for x in row if not _is_number(x))
                    raise RunFolderError(f"{where}: line {line}: {_shown(bad)} is not a number") from None
    except FileNotFoundError:
        raise RunFolderError(f"{where}: no such file (not a run folder?)") from None
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise RunFolderError(f"{where}: cannot read: {' '.join(str(exc).split())}") from None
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
