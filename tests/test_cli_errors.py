"""What a user sees from `f16sim` on ordinary mistakes and in its text output, run as a user runs it:
the console command in its own process. A mistake is one line on stderr naming what is wrong and
a non-zero exit, never a traceback; a refused run writes nothing."""
from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import time
from importlib.metadata import version
from pathlib import Path

import pytest
from short_runs import tiny_toml
from f16sim.orchestrator.scenario import schema as scenario
from f16sim.orchestrator.scenario.profiles import ScenarioError


def f16sim(*args, cwd: Path | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "f16sim.orchestrator.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env={**os.environ, **(env or {})})


def one_line_error(p: subprocess.CompletedProcess, code: int, *words: str) -> str:
    """The process failed with `code` and said so in exactly one stderr line holding every word."""
    assert "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert p.returncode == code and len(lines) == 1, (p.returncode, p.stderr)
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def test_plot_refuses_what_is_not_a_run_folder_in_one_line(tmp_path):
    (tmp_path / "a-file.txt").write_text("not a run\n")
    (tmp_path / "empty").mkdir()
    campaign = tmp_path / "campaign"
    campaign.mkdir()
    (campaign / "campaign.json").write_text("{}")
    truncated = tmp_path / "truncated"
    truncated.mkdir()
    # a run whose CSV was cut mid-row (a full disk, a copy interrupted)
    (truncated / "timeseries.csv").write_text("time,Airframe.alpha\ns,rad\n0.0,0.05\n0.001,0.04\n0.00")
    half_header = tmp_path / "half-header"
    half_header.mkdir()
    (half_header / "timeseries.csv").write_text("time,Airframe.alpha\n")
    for path, words in ((tmp_path / "missing", ["missing", "no such folder"]),
                        (tmp_path / "a-file.txt", ["a-file.txt", "is a file"]),
                        (tmp_path / "empty", ["empty", "not a run folder"]),
                        (campaign, ["campaign folder"]),
                        (truncated, ["timeseries.csv", "line 5", "truncated"]),
                        (half_header, ["timeseries.csv", "a row of units"])):
        one_line_error(f16sim("plot", path), 2, "f16sim plot:", *words)
    assert list(campaign.iterdir()) == [campaign / "campaign.json"]  # nothing drawn into it


@pytest.mark.parametrize("command", ["describe", "build-fmus"])
def test_an_unknown_fmu_name_is_one_line_listing_the_fmus(tmp_path, command):
    line = one_line_error(f16sim(command, "Bogus", *(["--out", tmp_path] if command == "build-fmus" else [])),
                          2, f"f16sim {command}: unknown FMU 'Bogus'")
    for name in ("Actuators", "Environment", "Airframe", "Sensors", "Controller"):
        assert name in line
    assert not list(tmp_path.iterdir())  # nothing built


def test_an_out_folder_that_cannot_be_created_is_refused_before_the_run(tmp_path):
    (tmp_path / "tiny.toml").write_text(tiny_toml("tiny"))
    (tmp_path / "a-file").write_text("")
    start = time.perf_counter()
    p = f16sim("run", tmp_path / "tiny.toml", "--out", tmp_path / "a-file" / "run", "--mode", "monolithic")
    one_line_error(p, 2, "f16sim run: --out", str(tmp_path / "a-file" / "run"), "Not a directory")
    p = f16sim("run", tmp_path / "tiny.toml", "--out", tmp_path / "a-file", "--mode", "monolithic")
    one_line_error(p, 2, "is a file")
    assert time.perf_counter() - start < 20  # refused before flying (each start-up about 1 s)


def test_out_replaces_a_previous_run_of_the_same_scenario_whole_and_refuses_anything_else(tmp_path):
    for name in ("alpha", "bravo"):
        (tmp_path / f"{name}.toml").write_text(tiny_toml(name))
    out = tmp_path / "run"
    p = f16sim("run", tmp_path / "alpha.toml", "--out", out, "--mode", "monolithic")
    assert p.returncode == 0, p.stderr
    assert (out / "actuators.png").exists() and (out / "fig06_alpha.png").exists()
    first = json.loads((out / "run.json").read_text())["started_utc"]
    # The same scenario again, without plots: the old run's PNGs must not stay beside the new data.
    p = f16sim("run", tmp_path / "alpha.toml", "--out", out, "--mode", "monolithic", "--no-plots")
    assert p.returncode == 0, p.stderr
    assert sorted(f.name for f in out.iterdir()) == [".f16sim-manifest.json", "run.json", "timeseries.csv",
                                                     "timeseries.mat"]
    assert json.loads((out / "run.json").read_text())["started_utc"] != first
    # Another scenario into it: refused, the folder untouched.
    before = {f.name: f.read_bytes() for f in out.iterdir()}
    p = f16sim("run", tmp_path / "bravo.toml", "--out", out, "--mode", "monolithic")
    one_line_error(p, 2, str(out), "'alpha'", "'bravo'", "new or empty folder")
    assert {f.name: f.read_bytes() for f in out.iterdir()} == before
    # A folder of other files: refused, the files untouched.
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "todo.txt").write_text("keep me")
    one_line_error(f16sim("run", tmp_path / "alpha.toml", "--out", notes, "--mode", "monolithic"),
                   2, str(notes), "not a run folder")
    assert [f.name for f in notes.iterdir()] == ["todo.txt"]


@pytest.mark.parametrize("where, text, message", [
    ("[initial_condition]\naltitude = -50.0\n", "initial_condition.altitude = -50.0", "[0.0, inf]"),
    ("[parameters.Airframe]\ninitial_z_D = 50.0\n", "parameters.Airframe.initial_z_D = 50.0",
     "below the ground"),
])
def test_a_start_below_the_ground_is_refused_and_nothing_is_written(tmp_path, where, text, message):
    (tmp_path / "low.toml").write_text("duration = 1.0\n" + where)
    out = tmp_path / "run"
    one_line_error(f16sim("run", tmp_path / "low.toml", "--out", out, "--mode", "monolithic"), 2,
                   "scenario refused", text, message)
    assert not out.exists()


def test_a_trim_below_the_ground_is_refused_and_ground_level_is_allowed():
    with pytest.raises(ScenarioError, match=r"trim.altitude = -10.0: expected a value in \[0.0, inf\]"):
        scenario.from_dict({"initial_condition": "trim", "trim": {"airspeed": 200.0, "altitude": -10.0}})
    # 0 m is the ground itself: a start there is allowed (the ground stop acts on altitude < 0).
    sc = scenario.from_dict({"duration": 1.0, "initial_condition": {"altitude": 0.0}})
    assert sc.parameters["Airframe"]["initial_z_D"] == 0.0


def test_an_unreachable_scheduler_fails_fast_in_one_line_naming_the_address(tmp_path):
    from fmu_harness import built_fmu

    build_dir = built_fmu("Airframe").parent  # the session's FMUs: no build in the timing
    start = time.perf_counter()
    p = f16sim("campaign", "monte-carlo-elevator-doublet", "--runs", "2", "--scheduler", "tcp://127.0.0.1:1",
               "--out", tmp_path / "campaign", "--build-dir", build_dir)
    elapsed = time.perf_counter() - start
    one_line_error(p, 2, "f16sim campaign: --scheduler tcp://127.0.0.1:1", "no Dask scheduler answered")
    # dask's own default waits 30 s; the suite's 5 s timeout plus start-up and the FMU check (~3 s)
    assert elapsed < 20, elapsed
    assert not (tmp_path / "campaign").exists()


def test_version_and_help_texts():
    p = f16sim("--version")
    assert p.returncode == 0 and p.stdout.strip() == f"f16sim {version('f16sim')}"
    plot_help = f16sim("plot", "--help").stdout
    assert re.search(r"folder\s+a folder `f16sim run` wrote", plot_help), plot_help
    describe_help = " ".join(f16sim("describe", "--help").stdout.split())
    assert "--build-dir BUILD_DIR where FMUs are built" in describe_help, describe_help


def test_the_first_fmi_run_says_it_copies_an_fmu_and_the_next_one_does_not(tmp_path):
    """A new build folder: the FMUs built before (by the session, in its own folder) are copied
    from the user's cache, not built again, and the run says so once."""
    import shutil

    from fmu_harness import built_fmu

    (tmp_path / "tiny.toml").write_text(tiny_toml("tiny"))
    build_dir = tmp_path / "fmus"
    build_dir.mkdir()
    for model in ("Actuators", "Environment", "Sensors"):  # up to date: copies of the session's builds
        shutil.copy(built_fmu(model), build_dir)
    built_fmu("Airframe")  # built in the session's folder (or found there): kept in the user's cache
    first = f16sim("run", tmp_path / "tiny.toml", "--out", tmp_path / "one", "--no-plots",
                   "--build-dir", build_dir)
    assert first.returncode == 0, first.stderr
    assert first.stderr.strip() == (f"copying the Airframe FMU into {build_dir} from the user's cache "
                                    f"of FMUs built before")
    second = f16sim("run", tmp_path / "tiny.toml", "--out", tmp_path / "two", "--no-plots",
                    "--build-dir", build_dir)
    assert second.returncode == 0 and second.stderr == "", second.stderr


def test_list_scenarios_keeps_its_columns_and_cuts_descriptions_between_words():
    columns = 90
    p = f16sim("list-scenarios", env={"COLUMNS": str(columns)})
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    names = scenario.bundled()
    starts = [i for i, line in enumerate(lines) if not line.startswith(" ")]
    assert [lines[i].split()[0] for i in starts] == names
    width = max(map(len, names))
    for i, name in zip(starts, names):
        sc = scenario.load(name)
        head = lines[i]
        # the duration column at the same place on every line, whatever the name's length
        assert head[width:width + 12] == f"  {sc.duration:6.1f} s  ", head
        end = starts[starts.index(i) + 1] if i != starts[-1] else len(lines)
        shown = " ".join([head[width + 12:], *(line.strip() for line in lines[i + 1:end])]).split()
        words = sc.description.split()
        if shown[-1] == "...":  # shortened: between two words, and said so
            shown = shown[:-1]
            assert len(shown) < len(words)
        assert shown == words[:len(shown)], (name, shown)
        assert all(len(line) <= columns for line in lines[i:end])


def test_trim_of_nasa_f16_prints_no_thrust_channel_and_names_the_unstable_root():
    p = f16sim("trim", "--airspeed", "150", "--altitude", "3000", "--aircraft", "nasa_f16")
    assert p.returncode == 0, p.stderr
    rows = {line.split()[0]: line for line in p.stdout.splitlines() if line.startswith("  ")}
    assert "thrust" not in rows  # the engine takes the throttle: the thrust channel is unused
    assert "throttle" in rows and "engine thrust" in p.stdout
    (unstable,) = [line for line in p.stdout.splitlines() if "UNSTABLE" in line]
    eigenvalue = float(unstable.split()[4])  # "short period, real root  0.13689 ..."
    assert eigenvalue > 0
    doubling = float(re.search(r"doubles in ([\d.]+) s", unstable).group(1))
    assert doubling == pytest.approx(math.log(2) / eigenvalue, rel=2e-3)  # printed to 3 digits
    assert unstable.split()[6] == "-"  # a real root has no damping ratio
    for line in p.stdout.splitlines()[-7:]:  # the seven modes, each with its word
        assert re.search(r"  (stable|UNSTABLE, doubles in [\d.]+ s|neutral)$", line), line


def test_an_infeasible_trim_gives_its_residual_with_a_unit():
    p = f16sim("trim", "--airspeed", "30", "--altitude", "3000")
    line = one_line_error(p, 2, "no equilibrium", "alpha at its upper limit")
    assert re.search(r"largest residual \w' = [-\d.e+]+ (m/s\^2|rad/s\^2)\)$", line), line


def test_a_closed_pipe_is_not_a_traceback():
    p = subprocess.run(f"{sys.executable} -m f16sim.orchestrator.cli list-scenarios | head -1",
                       shell=True, capture_output=True, text=True)
    assert p.stdout.startswith("aileron-doublet") and "Traceback" not in p.stderr, p.stderr

