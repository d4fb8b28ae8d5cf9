"""Writing and reading a run's folder: time series (CSV with units, MATLAB .mat) and run.json.

    runs/<timestamp>-<scenario>/
        run.json          resolved scenario, seeds, FMU digests and versions; status, stop reason,
                          wall time; the plots drawn
        timeseries.csv    header row of signal names, second row of units, then samples
        timeseries.mat    one variable per signal (dots become double underscores) plus `time`
        *.png             the plots (orchestrator/io/plots.py)
        .f16sim-manifest.json   what the suite wrote here (orchestrator/io/outputs.py)

run.json is written before the first step, with status "running", and rewritten when the run
ends: "completed" (to its end or a stop condition), "failed" (an FMU error, a full disk) or
"interrupted" (Ctrl-C), with the reason. `--out` to an existing folder (claim_run_folder): an empty
one is used; a previous run of the same scenario that the suite wrote is replaced whole (its files
removed first, so no old plot stays beside new data); anything else is refused, so a run never
mixes with other files and nothing the suite did not write is removed.
"""
from __future__ import annotations

import csv
import json
import re
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..cosim.master import RunResult
from .outputs import OutputFolder, OutputFolderError, disk_full, is_disk_full  # noqa: F401 (re-exported)

RUN = "run"  # the kind of output folder a run writes (outputs.OutputFolder)
# Bytes of white space after run.json's first version: room for its last one (status, reason,
# stop time) to be written in place when the disk fills while the time series are written.
RUN_JSON_RESERVE = 16384


class RunFolderError(ValueError):
    """A folder that is not a readable run folder: the message names the folder and what is wrong."""


def mat_name(signal: str) -> str:
    """A MATLAB-valid variable name for a signal ("Airframe.alpha" -> "Airframe__alpha")."""
    name = re.sub(r"\W", "_", signal.replace(".", "__"))
    return name[:63]


def claim_run_folder(folder: Path, scenario_name: str) -> OutputFolder:
    """Before a run: the folder, created, or checked to hold nothing but a previous run of the
    same scenario the suite wrote (OutputFolder.claim; OutputFolderError otherwise). Nothing in it
    is removed yet: OutputFolder.clear, when the run is about to write."""
    return OutputFolder.claim(folder, RUN, scenario_name)


class RunRecord:
    """A run's run.json from its start to its end (module docstring)."""

    def __init__(self, output: OutputFolder, info: dict):
        self.output, self.record = output, {"status": "running", **info}
        output.write_text("run.json", self._text(self.record), reserve=RUN_JSON_RESERVE)

    def end(self, status: str, reason: str | None = None, **fields) -> None:
        """The last version: status, the reason where it is not "completed", and `fields`. On a full
        disk the whole record is written over the first version if it fits there, else the first
        version's content with the status, the reason and the stop."""
        self.record.update(status=status, **({"reason": reason} if reason else {}), **fields)
        try:
            self.output.write_text("run.json", self._text(self.record))
        except OSError as exc:
            if not is_disk_full(exc):
                raise
            short = {k: v for k, v in self.record.items() if k not in ("units", "parameters")}
            self.output.write_text("run.json", self._text(short))

    @staticmethod
    def _text(record: dict) -> str:
        return json.dumps(record, indent=2, default=str)


def run_summary(result: RunResult) -> dict:
    """What run.json says of the flight itself."""
    return {"stop_reason": result.stop_reason, "failed": result.failed, "stop_time_s": result.stop_time,
            "steps": result.steps, "wall_time_s": result.wall_time,
            "real_time_factor": result.real_time_factor,
            "stepping": result.stepping,  # the C stepper or the Python calls (orchestrator/cosim/stepping.py)
            "units": result.units}


def run_status(result: RunResult) -> str:
    if result.stop_reason.startswith("interrupted"):
        return "interrupted"
    return "failed" if result.failed else "completed"


def write_run(folder: Path, result: RunResult, info: dict) -> Path:
    """A whole run folder at once (claimed, run.json, the time series); returns the folder."""
    output = claim_run_folder(folder, (info.get("scenario") or {}).get("name"))
    output.clear()
    record = RunRecord(output, info)
    write_timeseries(output, result)
    record.end(run_status(result), **run_summary(result))
    return output.path


def _savemat(*args, **kwargs) -> None:
    """scipy.io.savemat, imported when a file is written: scipy.io brings scipy.sparse (about
    0.1 s), which a run needs only once its flight has ended, while its plots are being drawn."""
    from scipy.io import savemat
    savemat(*args, **kwargs)


def write_timeseries(output: OutputFolder, result: RunResult) -> None:
    """timeseries.csv and timeseries.mat into the folder, each noted in its manifest before its
    first byte. A full disk raises DiskFull naming the file, what was written, what was needed and
    what is free; what was written stays (the CSV's rows up to the last whole one read back)."""
    names = list(result.signals)
    csv_path, mat_path = output.begin("timeseries.csv"), output.begin("timeseries.mat")
    columns = [result.time, *(result.signals[n] for n in names)]
    # The .mat file is written beside the CSV, in a thread: most of its time is zlib compressing,
    # which runs without the GIL, while the CSV's float formatting holds it.
    failure = None
    with ThreadPoolExecutor(max_workers=1) as mat_writer:
        mat = mat_writer.submit(_savemat, mat_path,
                                {"time": result.time, **{mat_name(n): result.signals[n] for n in names}},
                                do_compression=True)
        written = _RowCount()
        try:
            with open(csv_path, "w", newline="") as f:
                writer = csv.writer(f)
                writer.writerow(["time", *names])
                writer.writerow(["s", *(result.units.get(n, "") for n in names)])
                _write_rows(f, columns, written=written)
        except OSError as exc:
            if not is_disk_full(exc):
                raise
            failure = disk_full(csv_path, exc, written.estimate(len(result.time)))
        try:
            mat.result()  # raises what savemat raised
        except OSError as exc:
            if not is_disk_full(exc):
                raise
            failure = failure or disk_full(mat_path, exc, sum(c.nbytes for c in columns))  # at most: uncompressed
    output.done("timeseries.csv", "timeseries.mat")
    if failure is not None:
        raise failure


class _RowCount:
    """Rows formatted and their characters, to say how large the whole CSV would have been."""

    def __init__(self):
        self.rows = self.chars = 0

    def estimate(self, rows: int) -> float | None:
        return self.chars * rows / self.rows if self.rows else None


def _write_rows(f, columns: list[np.ndarray], rows_per_write: int = 4096, written: _RowCount | None = None) -> None:
    """The samples as csv.writer writes them, byte for byte: each float's repr, comma-separated,
    CRLF line ends. Joined directly: a float's repr never needs quoting, and the writer's per-field
    quoting checks cost a third of the time. A few thousand rows at a time, stacked from the
    columns as they are written: no copy of the whole record (cosim/budget.run_memory_need)."""
    for start in range(0, len(columns[0]), rows_per_write):
        rows = np.column_stack([c[start:start + rows_per_write] for c in columns])
        lines = [",".join(map(repr, row)) + "\r\n" for row in rows.tolist()]
        if written is not None:
            written.rows += len(lines)
            written.chars += sum(map(len, lines))
        f.writelines(lines)


def _run_record(folder: Path) -> dict | None:
    """run.json's content; None when there is none, or it is not a JSON object (the C decoder
    raises RecursionError for arrays nested too deep)."""
    try:
        record = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError, RecursionError):
        return None
    return record if isinstance(record, dict) else None


def _recorded(folder: Path, record: dict, key: str, kind: type):
    """The value at the dotted `key` of a run record (None when a part is absent); a value of
    another type than the record's writer gives (tables on the way, `kind` at the end) raises
    RunFolderError naming the file, the key and the value."""
    parts, value = key.split("."), record
    for depth, part in enumerate(parts, start=1):
        if part not in value:
            return None
        value = value[part]
        expected = kind if depth == len(parts) else dict
        if not isinstance(value, expected):
            raise RunFolderError(f"{folder / 'run.json'}: {'.'.join(parts[:depth])} = {_shown(value)}: "
                                 f"expected {'a table' if expected is dict else 'a string'}")
    return value


@dataclass
class RunFolder:
    """What `f16sim plot` needs from a run folder."""

    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str]
    scenario_name: str
    aircraft: str
    drives: dict[str, str] | None = None  # input -> the output connected to it (run.json's system)
    own: tuple[str, ...] = ()  # the components that are not the suite's FMUs
    earth_model: str = "flat"  # the Airframe's


def read_run(folder: Path) -> RunFolder:
    """A run folder's time series and, from run.json, its scenario's name, aircraft and Earth model.

    Raises RunFolderError for a missing path, a file, a folder without timeseries.csv (a
    campaign folder says so), a damaged CSV or a run.json whose name or aircraft is not a string.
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
    name = _recorded(folder, record, "scenario.name", str)
    aircraft = _recorded(folder, record, "scenario.parameters.Airframe.aircraft", str)
    system = record.get("system") if isinstance(record.get("system"), dict) else {}
    drives, own = system.get("connections"), system.get("not_of_the_suite", [])
    if drives is not None and not (isinstance(drives, dict) and all(
            isinstance(k, str) and isinstance(v, str) for k, v in drives.items())):
        raise RunFolderError(f"{folder / 'run.json'}: system.connections = {_shown(drives)}: expected a table "
                             f"input = \"Component.output\"")
    if not (isinstance(own, list) and all(isinstance(n, str) and n.isidentifier() for n in own)):
        raise RunFolderError(f"{folder / 'run.json'}: system.not_of_the_suite = {_shown(own)}: expected a list "
                             f"of component names")
    earth_model = _recorded(folder, record, "scenario.parameters.Airframe.earth_model", str)
    return RunFolder(time, signals, units, folder.name if name is None else name,
                     "document" if aircraft is None else aircraft, drives, tuple(own),
                     "flat" if earth_model is None else earth_model)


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
