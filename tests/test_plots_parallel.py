"""Plots drawn side by side (io/drawing.py): the same files as drawn one after the other, byte
for byte; a plot that fails in a child is one line naming the file, the others kept; no child
left running."""
from __future__ import annotations

import json
import multiprocessing

import numpy as np
import pytest
from f16sim.orchestrator.cli import main
from f16sim.orchestrator.io import drawing, plots
from f16sim.orchestrator.io.outputs import PlotError, png_whole
from test_plots import TIME, run_signals


def test_drawn_side_by_side_the_files_are_those_drawn_one_after_the_other(tmp_path):
    signals, units = run_signals(closed_loop=True)
    (tmp_path / "serial").mkdir()
    (tmp_path / "parallel").mkdir()
    serial = plots.write_plots(tmp_path / "serial", TIME, signals, units, title="t", workers=1)
    parallel = plots.write_plots(tmp_path / "parallel", TIME, signals, units, title="t", workers=2)
    assert [p.name for p in parallel] == [p.name for p in serial] and len(serial) >= 10
    for one, other in zip(serial, parallel):
        assert one.read_bytes() == other.read_bytes(), one.name  # Agg draws the same pixels
    assert not multiprocessing.active_children()


def _fails(path):
    raise ValueError("no such signal\nsecond line of the message")


def test_a_job_failing_in_a_child_is_one_line_and_the_others_are_drawn(tmp_path):
    ok = [drawing.Job(f"{n}.txt", lambda n=n: [tmp_path / f"{n}.txt"] if (tmp_path / f"{n}.txt").write_text(n)
                      else []) for n in "abc"]
    jobs = ok[:1] + [drawing.Job("bad.png", lambda: _fails(tmp_path / "bad.png"), panels=5)] + ok[1:]
    with pytest.raises(PlotError) as caught:
        drawing.draw_all(jobs, workers=2)
    assert str(caught.value) == "drawing bad.png failed: ValueError: no such signal"
    assert [p.name for p in caught.value.drawn] == ["a.txt", "b.txt", "c.txt"]
    assert not multiprocessing.active_children()


def test_f16sim_plot_says_a_failed_plot_in_one_line_and_keeps_the_others(tmp_path, monkeypatch, capsys):
    signals, units = run_signals()
    folder = tmp_path / "run"
    folder.mkdir()
    names = list(signals)
    rows = np.column_stack([TIME[::10], *(signals[n][::10] for n in names)])
    with open(folder / "timeseries.csv", "w") as f:
        f.write(",".join(["time", *names]) + "\n" + ",".join(["s", *(units[n] for n in names)]) + "\n")
        np.savetxt(f, rows, delimiter=",", fmt="%.17g")
    (folder / "run.json").write_text(json.dumps({"scenario": {"name": "s"}}))
    monkeypatch.setenv(drawing.WORKERS_VARIABLE, "2")
    monkeypatch.setattr(plots, "_sensors", lambda *args: _fails(args[0]))  # in place before the fork
    assert main(["plot", str(folder)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["f16sim plot: drawing sensors.png failed: ValueError: no such signal"]
    pngs = sorted(p.name for p in folder.glob("*.png"))
    assert "states.png" in pngs and "sensors.png" not in pngs and all(png_whole(folder / p) for p in pngs)


@pytest.mark.parametrize("value", ["0", "two", "-1"])
def test_a_worker_count_that_is_no_count_is_one_line(value, monkeypatch):
    monkeypatch.setenv(drawing.WORKERS_VARIABLE, value)
    with pytest.raises(PlotError, match=f"F16SIM_PLOT_WORKERS='{value}': expected a whole number"):
        drawing.plot_workers()
