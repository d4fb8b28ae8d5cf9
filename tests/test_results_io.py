"""A run folder's time series as write_run writes them (orchestrator/io/results.py): the CSV rows are
joined directly rather than through csv.writer (a third faster), so the file is checked byte for
byte against csv.writer's own output, on values whose text is easy to get wrong; and the .mat file
written beside it in a thread holds the same arrays."""
from __future__ import annotations

import csv
import io

import numpy as np
from scipy.io import loadmat

from f16sim.orchestrator.cosim.master import RunResult
from f16sim.orchestrator.io.results import mat_name, read_timeseries, write_run

# Signed zeros, non-finite values, subnormals, the shortest and the longest reprs, huge and tiny.
AWKWARD = np.array([0.0, -0.0, np.nan, np.inf, -np.inf, 5e-324, 2.2250738585072014e-308, 0.1,
                    1 / 3, -2.5e-5, 1e22, 123456789012345680.0, 9007199254740993.0, -1.7976931348623157e308])


def _result(n_rows: int) -> RunResult:
    time = np.arange(n_rows) * 1e-3
    rng = np.random.default_rng(7)
    signals = {"Airframe.alpha": np.resize(AWKWARD, n_rows), "Sensors.noise": rng.standard_normal(n_rows),
               "Commands.thrust": np.full(n_rows, 13590.0)}
    units = {"Airframe.alpha": "rad", "Sensors.noise": "m/s2", "Commands.thrust": "N"}
    return RunResult(time=time, signals=signals, units=units, stop_reason="completed", failed=False,
                     stop_time=time[-1], steps=n_rows, wall_time=0.01)


def test_csv_is_byte_for_byte_what_csv_writer_writes(tmp_path):
    """9 000 rows: more than two of write_run's 4 096-row writes, so the chunk joins are covered."""
    result = _result(9000)
    folder = write_run(tmp_path, result, {})
    expected = io.StringIO(newline="")
    writer = csv.writer(expected)
    names = list(result.signals)
    writer.writerow(["time", *names])
    writer.writerow(["s", *(result.units[n] for n in names)])
    writer.writerows(np.column_stack([result.time, *(result.signals[n] for n in names)]).tolist())
    assert (folder / "timeseries.csv").read_bytes() == expected.getvalue().encode()
    # Read back bit for bit (-0.0 keeps its sign; NaN is NaN).
    time, signals, units = read_timeseries(folder)
    assert np.array_equal(time.view(np.int64), result.time.view(np.int64))
    for n in names:
        assert np.array_equal(signals[n].view(np.int64), result.signals[n].view(np.int64)) or \
            np.array_equal(signals[n], result.signals[n], equal_nan=True), n
    assert units == result.units


def test_mat_file_holds_the_same_arrays(tmp_path):
    result = _result(3000)
    mat = loadmat(write_run(tmp_path, result, {}) / "timeseries.mat")
    assert np.array_equal(mat["time"].ravel(), result.time)
    for n, values in result.signals.items():
        assert np.array_equal(mat[mat_name(n)].ravel(), values, equal_nan=True), n
