"""Ctrl-C at any moment, as a user presses it: SIGINT to the process group of `f16sim run` and
`f16sim plot` started as a user starts them, at start-up, while the FMUs build, during the
flight, while the plots are drawn. Every time: exit 130, one line on stderr saying
"interrupted ...", no traceback, what was recorded kept and run.json saying what happened.

The moments are found by watching the process (its loaded libraries, its stderr, the files it
writes), not by sleeping: on a loaded machine a fixed delay lands anywhere."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from f16sim.orchestrator.campaign import read_metrics
from f16sim.orchestrator.io.outputs import MANIFEST, TEMPORARY, png_whole
from f16sim.orchestrator.io.results import read_timeseries

LONG = """
name = "long"
duration = 600.0
base_commands = "document"
[recording]
decimation = 10
"""  # monolithic: about 18 times faster than real time, so half a minute of flight to interrupt
# The plots drawn by two processes whatever the machine's load (io/drawing.py): Ctrl-C reaches both.
TWO_DRAWING = {**os.environ, "F16SIM_PLOT_WORKERS": "2"}
SHORT = LONG.replace("duration = 600.0", "duration = 0.5").replace('"long"', '"short"')


def start(*args, cwd: Path, env: dict | None = None) -> subprocess.Popen:
    """The command in its own process group, as a shell starts a job."""
    return subprocess.Popen([sys.executable, "-m", "f16sim.orchestrator.cli", *map(str, args)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True,
                            env=env)


def wait_for(p: subprocess.Popen, ready, what: str, timeout: float = 180.0) -> None:
    deadline = time.monotonic() + timeout
    while not ready():
        assert p.poll() is None, f"ended before {what}: {p.communicate()}"
        assert time.monotonic() < deadline, f"no {what} after {timeout} s"
        time.sleep(0.01)


def ctrl_c(p: subprocess.Popen) -> tuple[str, list[str]]:
    """SIGINT to the job's process group (what the terminal does on Ctrl-C); (stdout, stderr lines)."""
    os.killpg(p.pid, signal.SIGINT)
    out, err = p.communicate(timeout=180)
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert p.returncode == 130, (p.returncode, err)
    return out, err.strip().splitlines()


def loaded(p: subprocess.Popen, library: str) -> bool:
    try:
        return library in Path(f"/proc/{p.pid}/maps").read_text()
    except OSError:
        return False


def no_process_left(p: subprocess.Popen, timeout: float = 10.0) -> bool:
    """Whether the job's process group is empty (within `timeout`: a child may still be exiting)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            os.killpg(p.pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


def run_json(folder: Path) -> dict:
    return json.loads((folder / "run.json").read_text())


def staging(folder: Path) -> list[Path]:
    return [d for d in folder.glob(f".drawing.*{TEMPORARY}") if any(d.glob("*.png"))]


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to see the imports")
def test_ctrl_c_during_start_up_is_one_line_and_leaves_nothing(tmp_path):
    """While the command imports numpy (before anything is built or written)."""
    (tmp_path / "long.toml").write_text(LONG)
    p = start("run", "long.toml", "--out", "run", "--mode", "monolithic", cwd=tmp_path)
    wait_for(p, lambda: loaded(p, "numpy"), "numpy loaded", timeout=60)
    _, lines = ctrl_c(p)
    assert len(lines) == 1 and lines[0].startswith("f16sim run: interrupted"), lines
    assert not (tmp_path / "run").exists()


def test_ctrl_c_while_the_fmus_build_is_one_line_and_leaves_no_run_folder(tmp_path):
    (tmp_path / "long.toml").write_text(LONG)
    # An empty user cache: the FMUs are built, not copied from an earlier build.
    p = start("run", "long.toml", "--out", "run", "--build-dir", "fmus", cwd=tmp_path,
              env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")})
    wait_for(p, lambda: p.stderr.readline().startswith("building the"), "build announced")
    time.sleep(0.3)  # inside the first build's child process
    _, lines = ctrl_c(p)
    assert lines == ["f16sim run: interrupted before the first step; nothing was recorded"], lines
    assert not (tmp_path / "run").exists()


def test_ctrl_c_in_flight_keeps_the_data_skips_the_plots_and_then_plot_draws_them(tmp_path):
    """run.json says "running" from before the first step; Ctrl-C in flight: "interrupted",
    the data up to then written, no plots drawn (the line says how to draw them). Then `f16sim
    plot` interrupted while drawing: one line, the folder keeps only whole plots, all recorded."""
    (tmp_path / "long.toml").write_text(LONG)
    out = tmp_path / "run"
    # --progress: the bar's first drawing (at the first step, on stderr) says the flight has begun
    p = start("run", "long.toml", "--out", out, "--mode", "monolithic", "--progress", cwd=tmp_path)
    wait_for(p, lambda: p.stderr.read(1) == "[", "the progress bar")
    assert run_json(out)["status"] == "running"
    time.sleep(0.3)
    stdout, lines = ctrl_c(p)
    lines = [line for line in lines if not line.startswith("long.toml [")]  # the bar's, redrawn after \r
    assert len(lines) == 1 and lines[0].startswith("f16sim run: interrupted at t = "), lines
    assert f"plots not drawn (f16sim plot {out} draws them)" in lines[0]
    record = run_json(out)
    assert record["status"] == "interrupted" and record["plots"] == [] and record["stop_reason"] in lines[0]
    assert 0 < record["stop_time_s"] < 600 and "f16sim plot" in record["reason"]
    time_s, signals, _ = read_timeseries(out)
    assert time_s[-1] == pytest.approx(record["stop_time_s"], abs=0.01)  # recorded every 10 ms
    assert not list(out.glob("*.png"))

    p = start("plot", out, cwd=tmp_path, env=TWO_DRAWING)
    wait_for(p, lambda: staging(out), "a first plot drawn")
    _, lines = ctrl_c(p)
    assert no_process_left(p)
    assert len(lines) == 1 and lines[0].startswith("f16sim plot: interrupted while drawing"), lines
    pngs = sorted(out.glob("*.png"))
    assert all(png_whole(png) for png in pngs) and not list(out.glob(f"*{TEMPORARY}"))
    assert f"{len(pngs)} plot" in lines[0]
    listed = json.loads((out / MANIFEST).read_text())["files"]
    assert {png.name for png in pngs} <= listed.keys()


def test_ctrl_c_while_the_run_draws_its_plots(tmp_path):
    """The data is whole; run.json lists only the plots drawn whole, and says "interrupted"."""
    (tmp_path / "short.toml").write_text(SHORT)
    out = tmp_path / "run"
    p = start("run", "short.toml", "--out", out, "--mode", "monolithic", cwd=tmp_path, env=TWO_DRAWING)
    wait_for(p, lambda: out.exists() and staging(out), "a first plot drawn")
    _, lines = ctrl_c(p)
    assert no_process_left(p)  # the processes drawing beside it stopped with it
    assert len(lines) == 1 and lines[0].startswith("f16sim run: interrupted while drawing the plots"), lines
    record = run_json(out)
    pngs = sorted(png.name for png in out.glob("*.png"))
    assert record["status"] == "interrupted" and record["plots"] == pngs
    assert all(png_whole(out / png) for png in pngs) and not list(out.glob(f"*{TEMPORARY}"))
    assert record["stop_reason"] == "completed" and "while drawing the plots" in record["reason"]
    time_s, _, _ = read_timeseries(out)
    assert time_s[-1] == pytest.approx(0.5)


@pytest.mark.parametrize("where", [["--serial"], ["--workers", "2"]])
def test_ctrl_c_during_a_campaign_keeps_its_runs_in_one_line(tmp_path, where):
    """After two runs are on disk. On a LocalCluster the terminal's SIGINT reaches the workers
    too: they ignore it (the client closes them), so the one line is the client's."""
    from fmu_harness import built_fmu

    build_dir = built_fmu("Airframe").parent
    for model in ("Actuators", "Environment", "Sensors"):
        built_fmu(model)
    out = tmp_path / "campaign"
    p = start("campaign", "monte-carlo-elevator-doublet", "--runs", "40", *where, "--no-plots", "--out", out,
              "--build-dir", build_dir, cwd=tmp_path)
    metrics = out / "metrics.csv"
    wait_for(p, lambda: metrics.exists() and metrics.read_bytes().count(b"\n") >= 3, "two runs recorded")
    stdout, lines = ctrl_c(p)
    assert len(lines) == 1 and lines[0].startswith("f16sim campaign: interrupted: "), lines
    info = json.loads((out / "campaign.json").read_text())
    assert info["state"] == "interrupted" and info["totals"]["interrupted"]
    done = info["totals"]["done"]
    assert 2 <= done < 40 and f"{done} runs recorded in {out}, {40 - done} not run" in lines[0]
    rows = read_metrics(out)  # the table in run order: each run recorded once, whole
    assert len(rows) == done and len({r["run"] for r in rows}) == done
    assert all(r["status"] == "completed" for r in rows)


def test_closing_the_campaigns_own_cluster_shows_no_shutdown_warning_of_dask():
    """On a loaded machine a worker still inside a run when the cluster closes is killed by its
    nanny, which logs "Worker process still alive after 4.0 seconds, killing" in the client's
    process: a second and third line after the client's one. Closing the campaign's own cluster
    shows Dask's errors only, and leaves the loggers' levels as they were."""
    import logging

    from f16sim.orchestrator.campaign.client import _close_quietly

    seen = []

    class Keep(logging.Handler):
        def emit(self, record):
            seen.append((record.levelno, record.getMessage()))

    nanny = logging.getLogger("distributed.nanny")
    handler = Keep(level=logging.DEBUG)
    nanny.addHandler(handler)
    before = (logging.getLogger("distributed").level, nanny.level)

    class Cluster:
        def close(self):
            nanny.warning("Worker process still alive after 4.0 seconds, killing")
            nanny.error("a real failure")

    try:
        _close_quietly(Cluster())
        assert seen == [(logging.ERROR, "a real failure")]
        assert (logging.getLogger("distributed").level, nanny.level) == before
    finally:
        nanny.removeHandler(handler)


def test_ctrl_c_while_the_data_is_written_lets_it_be_written_whole(tmp_path):
    """200 s at 10 ms: 20 000 rows, a few seconds of writing. Ctrl-C once the CSV has begun: the
    data is finished (a second Ctrl-C would stop at once), then the run ends "interrupted"."""
    (tmp_path / "long.toml").write_text(LONG.replace("duration = 600.0", "duration = 200.0"))
    out = tmp_path / "run"
    p = start("run", "long.toml", "--out", out, "--mode", "monolithic", cwd=tmp_path)
    wait_for(p, lambda: (out / "timeseries.csv").exists(), "the CSV begun")
    _, lines = ctrl_c(p)
    assert lines == [f"f16sim run: interrupted: the data is in {out}, plots not drawn (f16sim plot {out})"]
    record = run_json(out)
    assert record["status"] == "interrupted" and "while the data was written" in record["reason"]
    time_s, _, _ = read_timeseries(out)
    assert time_s[-1] == pytest.approx(200.0) and len(time_s) == 20_001
    assert not list(out.glob("*.png"))
