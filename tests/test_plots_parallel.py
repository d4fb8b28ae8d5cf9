"""Plots drawn side by side (io/drawing.py): the same files as drawn one after the other, byte
for byte; a plot that fails in a child is one line naming the file, the others kept; no child
left running."""
from __future__ import annotations

import json
import multiprocessing
import os
import time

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


def _alive(pid: int) -> bool:
    try:
        status = open(f"/proc/{pid}/status").read()
    except OSError:
        return False
    return "\nState:\tZ" not in status  # a zombie has ended


def test_drawing_beside_other_work_gives_the_files_and_a_failure_in_one_line(tmp_path):
    signals, units = run_signals()
    (tmp_path / "a").mkdir()
    background = drawing.Background(lambda: plots.write_plots(tmp_path / "a", TIME, signals, units, workers=2))
    files = background.wait()
    assert [p.name for p in files][:6] == ["fig06_alpha.png", "fig07_yaw_rate.png", "fig08_pitch_rate.png",
                                          "fig09_body_w.png", "fig10_altitude.png", "states.png"]
    assert all(png_whole(p) for p in files) and not _alive(background.pid)
    failing = drawing.Background(lambda: _fails(tmp_path / "x.png"))
    with pytest.raises(PlotError, match=r"^drawing the plots failed: ValueError: no such signal$"):
        failing.wait()


def _sleepers(record):
    """Two jobs that sleep in a pool of two, after writing their process ids to `record`."""
    def sleep(n):
        (record / f"{n}.pid").write_text(str(os.getpid()))
        time.sleep(60)
        return []
    return drawing.draw_all([drawing.Job(f"{n}.png", lambda n=n: sleep(n)) for n in "ab"], workers=2)


def test_stopping_the_drawing_ends_it_and_its_pool_at_once(tmp_path):
    background = drawing.Background(lambda: _sleepers(tmp_path))
    deadline = time.monotonic() + 60
    while len(list(tmp_path.glob("*.pid"))) < 2:
        assert time.monotonic() < deadline, "the pool did not start"
        time.sleep(0.05)
    pool = [int(p.read_text()) for p in tmp_path.glob("*.pid")]
    started = time.monotonic()
    background.stop()
    assert time.monotonic() - started < 30  # not the sleepers' minute
    assert not _alive(background.pid)
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in pool) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not any(_alive(pid) for pid in pool)


@pytest.mark.parametrize("load, expected", [(0.3, "cores"), (1.5, "cores"), (40.0, 1)])
def test_one_process_per_core_unless_other_work_keeps_every_core_busy(load, expected, monkeypatch):
    """The load average counts this process too: a run alone on the machine has a load of about
    1, and draws on every core; other work that fills them leaves one drawing process."""
    monkeypatch.delenv(drawing.WORKERS_VARIABLE, raising=False)
    monkeypatch.setattr(drawing, "cores", lambda: 2)
    monkeypatch.setattr(os, "getloadavg", lambda: (load, load, load))
    assert drawing.plot_workers() == (2 if expected == "cores" else expected)
    monkeypatch.setenv(drawing.WORKERS_VARIABLE, "3")
    assert drawing.plot_workers() == 3  # said: as said, whatever the load
