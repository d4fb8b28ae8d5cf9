"""The `f16sim` command: run, plot, list-scenarios, describe."""
from __future__ import annotations

import json

from f16sim.orchestrator.cli import main

SHORT = """
name = "short-doublet"
duration = 1.0
base_commands = "document"
[commands.elevator_deg]
type = "doublet"
start = 0.2
width = 0.2
amplitude = 1.0
[turbulence]
level = "light"
seed = 7
[recording]
decimation = 5
"""


def test_run_writes_data_plots_and_a_summary(tmp_path, capsys):
    (tmp_path / "short.toml").write_text(SHORT)
    out = tmp_path / "run"
    assert main(["run", str(tmp_path / "short.toml"), "--out", str(out),
                 "--build-dir", str(tmp_path / "fmus")]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("completed; simulated 1.000 s") and "real-time factor" in printed
    assert "alpha" in printed and f"results: {out}" in printed
    for f in ("timeseries.csv", "timeseries.mat", "run.json", "fig06_alpha.png", "fig10_altitude.png",
              "states.png", "actuators.png", "turbulence.png", "sensors.png"):
        assert (out / f).stat().st_size > 0, f
    record = json.loads((out / "run.json").read_text())
    assert record["seeds"]["Environment.seed"] == 7 and record["scenario"]["name"] == "short-doublet"
    assert record["versions"]["pythonfmu"] == "0.7.0"
    for png in out.glob("*.png"):
        png.unlink()
    assert main(["plot", str(out)]) == 0
    assert (out / "fig08_pitch_rate.png").exists()


def test_a_record_names_a_package_that_is_not_installed_instead_of_failing():
    from importlib.metadata import version

    from f16sim.orchestrator.provenance import versions

    record = versions("pyarrow", "f16sim-no-such-package")
    assert record["f16sim-no-such-package"] == "not installed"
    assert record["fmpy"] == version("fmpy") and record["pyarrow"] == version("pyarrow")
    assert list(record)[-1] == "python"


def test_a_bad_scenario_is_refused_with_exit_code_2(tmp_path, capsys):
    (tmp_path / "bad.toml").write_text('duration = 1.0\n[turbulence]\nlevel = "extreme"\n')
    assert main(["run", str(tmp_path / "bad.toml")]) == 2
    assert "turbulence.level = 'extreme'" in capsys.readouterr().err


def test_list_scenarios_and_describe(capsys, tmp_path):
    assert main(["list-scenarios"]) == 0
    listing = capsys.readouterr().out
    assert "document" in listing and "rudder-doublet-turbulence" in listing
    assert main(["describe", "Actuators", "--build-dir", str(tmp_path)]) == 0
    text = capsys.readouterr().out
    assert "elevator_cmd" in text and "rad" in text and "N/s" in text


def test_a_parameter_the_fmu_would_refuse_is_refused_before_anything_is_built(tmp_path, capsys):
    """The Airframe's own check (its parameters path, run when the scenario is read) refuses the
    scenario in one line: exit 2, no traceback, no FMU built, no run folder."""
    (tmp_path / "heavy.toml").write_text("duration = 1.0\n[parameters.Airframe]\nmass = -5.0\n")
    assert main(["run", str(tmp_path / "heavy.toml"), "--out", str(tmp_path / "run"),
                 "--build-dir", str(tmp_path / "fmus")]) == 2
    err = capsys.readouterr().err
    assert "mass = -5 is outside the allowed range" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "fmus").exists() or not any((tmp_path / "fmus").iterdir())
    assert not (tmp_path / "run").exists()


def test_the_console_command_flies_in_its_own_process_and_exits_zero(tmp_path):
    import subprocess
    import sys

    (tmp_path / "short.toml").write_text(SHORT)
    p = subprocess.run([sys.executable, "-m", "f16sim.orchestrator.cli", "run", str(tmp_path / "short.toml"),
                        "--out", str(tmp_path / "run"), "--no-plots", "--build-dir", str(tmp_path / "fmus")],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("completed; simulated 1.000 s") and (tmp_path / "run" / "timeseries.csv").exists()


def test_a_bad_kernel_choice_is_named_with_the_allowed_ones_and_exit_2_without_a_traceback(tmp_path):
    """F16SIM_KERNELS (the physics kernels and the master's stepper, docs/kernels.md) misspelt:
    `run` stops before building anything and says what the choices are."""
    import os
    import subprocess
    import sys

    (tmp_path / "short.toml").write_text(SHORT)
    p = subprocess.run([sys.executable, "-m", "f16sim.orchestrator.cli", "run", str(tmp_path / "short.toml"),
                        "--out", str(tmp_path / "run"), "--no-plots", "--build-dir", str(tmp_path / "fmus")],
                       capture_output=True, text=True, env={**os.environ, "F16SIM_KERNELS": "fastest"})
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.splitlines()[-1] == ("f16sim run: F16SIM_KERNELS = 'fastest' is not a kernel choice; "
                                         "allowed: auto, compiled, plain")
    assert not (tmp_path / "run").exists() and not (tmp_path / "fmus").exists()


def test_an_fmu_refusing_its_parameters_at_initialisation_is_one_line_and_exit_1(tmp_path, capsys,
                                                                                 monkeypatch):
    """The FMU's own refusal, should a value pass the scenario's check (here the check is switched
    off): the run stops at initialisation with the FMU's words, exit 1, no traceback."""
    from f16sim.orchestrator.scenario import schema

    monkeypatch.setattr(schema, "models_from_parameters", lambda model, values: None)
    (tmp_path / "wobbly.toml").write_text("duration = 1.0\n[parameters.Sensors]\naccel_wn = -5.0\n")
    assert main(["run", str(tmp_path / "wobbly.toml"), "--out", str(tmp_path / "run"), "--no-plots",
                 "--mode", "monolithic"]) == 1
    err = capsys.readouterr().err
    assert "Sensors: accel_wn = -5 is outside the allowed range" in err and "Traceback" not in err
