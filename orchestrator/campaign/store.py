"""A campaign's folder: the metrics table, the signals of every run on a common grid, campaign.json
and the percentile-band plots, written as runs complete (CampaignWriter) and read back
(read_metrics, read_signals).
"""
from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import numpy as np

from ..scenario.campaign_spec import CampaignSpec
from ..scenario.values import ScenarioError

FORMATS = ("csv", "parquet")
# Columns of the metrics table that are text; every other column is a number (or a Boolean
# parameter value) or empty.
TEXT_COLUMNS = ("status", "stop_reason", "error", "worker")
# Columns that differ between two executions of the same campaign (who ran it, how fast).
EXECUTION_COLUMNS = ("wall_time_s", "worker")


def metrics_columns(spec: CampaignSpec) -> list[str]:
    """The metrics table's columns, in order."""
    return (["run", "status", *spec.drawn]
            + [f"{s}.{m}" for s in spec.metrics for m in ("min", "max", "final")]
            + ["stop_time_s", "wall_time_s", "worker", "stop_reason", "error"])


def _row(record: dict) -> dict:
    return {"run": record["run"], "status": record["status"], **record["drawn"], **record["metrics"],
            "stop_time_s": record["stop_time_s"], "wall_time_s": record["wall_time_s"],
            "worker": record["worker"], "stop_reason": record["stop_reason"], "error": record["error"]}


def require_pyarrow():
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
            require_pyarrow()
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
            # Stored into the shared file mapping, which the kernel writes back even if this
            # process dies: the same durability as the journal's flush, without an msync per run
            # (7 signals: 24 ms a run, 3 % of a 10 s run on the serial path). finish() syncs.
            for s, values in zip(self.spec.signals, record["signals"]):
                self.signals[s][record["run"]] = values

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
            pa, pq = require_pyarrow()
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
        _, pq = require_pyarrow()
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


def write_band_plots(folder: Path, grid: np.ndarray, signals: dict[str, np.ndarray],
                     units: dict[str, str], percentiles: tuple[float, ...], title: str = "") -> list[Path]:
    """bands_<signal>.png per signal: over the runs that flew each time (NaN rows left out), the
    min-max envelope, the band between each pair of percentiles (outermost palest), the median
    or middle percentile as a line. Angles in deg, like the run plots."""
    import matplotlib.pyplot as plt

    from ..io.plots import _display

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
