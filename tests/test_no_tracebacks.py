"""Inputs that once ended in a traceback end in one line on stderr and exit 2, or in a normal run:
an airspeed whose forces overflow, a run.json of the wrong types, text that matplotlib would read
as mathtext, a TOML file nested deeper than the parser's recursion, a scheduler address where
another service listens. Each is run as a user runs it, the console command in its own process."""
from __future__ import annotations

import json
import math
import re
import socket
import threading
import time

import pytest
from f16sim.orchestrator.analysis.trim import FlightCondition, TrimError, trim
from f16sim.orchestrator.campaign import client as campaign_client
from f16sim.orchestrator.scenario import schema as scenario
from f16sim.orchestrator.scenario.values import ScenarioError
from short_runs import tiny_toml
from test_cli_errors import f16sim, one_line_error

MATHTEXT = r"x$\frac{a}{b$"  # an unbalanced mathtext expression: matplotlib's parser refuses it
MATHTEXT_NAME = "x$^{a$"  # the same for a scenario name, which may not hold a backslash


# -- trim: forces beyond the largest double -----------------------------------------------------------

@pytest.mark.parametrize("airspeed", [1e308, 1e200, 1e154])
def test_a_trim_whose_forces_overflow_is_refused_naming_the_condition(airspeed):
    """qbar = rho V^2 / 2 with rho ~ 1.1 kg/m^3 overflows a double (1.8e308) from V ~ 1.8e154 m/s:
    no residual is finite, so no scan point and no solver step exists."""
    with pytest.raises(TrimError, match=re.escape(f"V = {airspeed:g} m/s, h = 1000 m: the forces and "
                                                  f"moments overflow")):
        trim(FlightCondition(airspeed, 1000.0))


def test_trim_airspeed_1e308_is_one_line_from_the_trim_command_and_from_a_scenario(tmp_path):
    one_line_error(f16sim("trim", "--airspeed", "1e308", "--altitude", "1000"), 2,
                   "f16sim trim:", "V = 1e+308 m/s", "overflow")
    path = tmp_path / "fast.toml"
    path.write_text('initial_condition = "trim"\nduration = 0.1\n[trim]\nairspeed = 1e308\naltitude = 1000.0\n')
    one_line_error(f16sim("run", path, "--out", tmp_path / "out"), 2,
                   "scenario refused: fast.toml: trim: no equilibrium for V = 1e+308 m/s", "overflow")
    assert not (tmp_path / "out").exists()


# -- run.json of the wrong types: `plot`, and `run --out` on such a folder ----------------------------

def _run_folder(folder, record_text: str):
    folder.mkdir()
    (folder / "timeseries.csv").write_text("time,Airframe.alpha\ns,rad\n0.0,0.05\n0.001,0.04\n")
    (folder / "run.json").write_text(record_text)
    return folder


@pytest.mark.parametrize("record, words", [
    ({"scenario": ["my-scenario"]}, ("run.json: scenario = ['my-scenario']: expected a table",)),
    ({"scenario": {"name": 7}}, ("run.json: scenario.name = 7: expected a string",)),
    ({"scenario": {"name": "a", "parameters": {"Airframe": {"aircraft": ["nasa_f16"]}}}},
     ("run.json: scenario.parameters.Airframe.aircraft = ['nasa_f16']: expected a string",)),
    ({"scenario": {"name": "a", "parameters": "Airframe"}},
     ("run.json: scenario.parameters = 'Airframe': expected a table",)),
])
def test_plot_of_a_run_json_of_the_wrong_types_is_one_line_naming_the_key(tmp_path, record, words):
    folder = _run_folder(tmp_path / "run", json.dumps(record))
    one_line_error(f16sim("plot", folder), 2, "f16sim plot:", *words)
    assert not list(folder.glob("*.png"))


def test_run_out_on_a_folder_with_such_a_run_json_refuses_and_deletes_nothing(tmp_path):
    folder = _run_folder(tmp_path / "run", json.dumps({"scenario": ["tiny"]}))
    path = tmp_path / "tiny.toml"
    path.write_text(tiny_toml("tiny"))
    # Refused by the output-folder policy already (run.json is not in a manifest of the suite's),
    # before its content is read: one line, nothing deleted.
    one_line_error(f16sim("run", path, "--out", folder), 2, f"--out {folder}: not empty and not a run folder")
    assert sorted(p.name for p in folder.iterdir()) == ["run.json", "timeseries.csv"]


def test_a_run_json_nested_deeper_than_the_json_decoder_recurses_is_not_a_record(tmp_path):
    """json's C decoder raises RecursionError (not ValueError) for arrays nested ~100k deep: the
    folder is then a folder without a usable record, plotted under its own name, and refused as
    --out for another scenario."""
    folder = _run_folder(tmp_path / "deep", '{"scenario": ' + "[" * 100_000 + "]" * 100_000 + "}")
    p = f16sim("plot", folder)
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    path = tmp_path / "tiny.toml"
    path.write_text(tiny_toml("tiny"))
    # plot recorded its plots as a run of the folder's own name: refused for another scenario
    one_line_error(f16sim("run", path, "--out", folder), 2, "replaces only a previous run of the same scenario")


# -- text from files drawn as written, never as mathtext ----------------------------------------------

def test_a_scenario_name_and_a_unit_that_read_as_mathtext_are_drawn_as_written(tmp_path):
    path = tmp_path / "math.toml"
    path.write_text(tiny_toml(MATHTEXT_NAME))
    from fmu_harness import built_fmu

    out = tmp_path / "out"
    p = f16sim("run", path, "--out", out, "--build-dir", built_fmu("Airframe").parent)
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    assert (out / "fig06_alpha.png").is_file() and (out / "sensors.png").is_file()
    # the units row of the CSV, edited: `plot` reads it as the y labels' units
    csv = (out / "timeseries.csv").read_text().split("\n")
    names, units = csv[0].split(","), csv[1].split(",")
    units[names.index("Airframe.q")] = MATHTEXT
    (out / "timeseries.csv").write_text("\n".join([csv[0], ",".join(units), *csv[2:]]))
    p = f16sim("plot", out)
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr


def test_the_plots_draw_dollar_signs_literally(tmp_path, monkeypatch):
    """What matplotlib would render of the title: the text itself, not a parsed expression."""
    import numpy as np
    from f16sim.orchestrator.io import plots

    figures = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path: figures.__setitem__(path.name, fig))
    time_s = np.linspace(0.0, 1.0, 11)
    plots.write_plots(tmp_path, time_s, {"Airframe.q": np.sin(time_s)}, {"Airframe.q": MATHTEXT}, title=MATHTEXT)
    fig = figures["fig08_pitch_rate.png"]
    with plots.plt.rc_context(plots.STYLE):
        fig.canvas.draw()  # raises ValueError if any text is parsed as mathtext
    ax = fig.axes[0]
    assert ax.get_title().endswith(MATHTEXT) and ax.get_ylabel() == f"pitch rate q ({MATHTEXT})"
    plots.plt.close(fig)


# -- TOML nested deeper than tomllib's recursion ------------------------------------------------------

@pytest.mark.parametrize("value", ["[" * 100_000 + "]" * 100_000, "{b=" * 100_000 + "1" + "}" * 100_000])
def test_a_scenario_nested_100k_deep_is_one_line_before_parsing(tmp_path, value):
    path = tmp_path / "deep.toml"
    path.write_text(f'name = "deep"\na = {value}\n')
    one_line_error(f16sim("run", path), 2, "scenario refused: deep.toml: line 2: arrays or inline tables "
                   f"nested deeper than {scenario.MAX_NESTING} levels")


def test_brackets_in_strings_and_comments_do_not_count_and_the_bound_is_exact(tmp_path):
    """The nesting count skips every kind of TOML string and comments; MAX_NESTING levels are
    read, one more is refused. tomllib itself is the reference for what the file holds."""
    import tomllib

    deep = "[" * 40
    text = (f'name = "{deep}"\ndescription = """\n{deep}\n"""\n# {deep}\n'
            f"lit = '{deep}'\nml = '''\n{deep}'''\nesc = \"\\\"{deep}\"\n")
    scenario._check_nesting("t.toml", text)
    assert tomllib.loads(text)["name"] == deep
    at_bound = "a = " + "[" * scenario.MAX_NESTING + "]" * scenario.MAX_NESTING
    scenario._check_nesting("t.toml", at_bound)
    assert tomllib.loads(at_bound)["a"]
    with pytest.raises(ScenarioError, match="line 1: arrays or inline tables nested deeper"):
        scenario._check_nesting("t.toml", "a = " + "[" * (scenario.MAX_NESTING + 1))
    for name in scenario.bundled():  # every bundled scenario passes
        scenario.load(name)


def test_a_scenario_file_larger_than_the_bound_is_refused_unread(tmp_path, monkeypatch):
    monkeypatch.setattr(scenario, "MAX_SCENARIO_BYTES", 1000)
    path = tmp_path / "big.toml"
    path.write_text("name = 'big'\n" + "# padding\n" * 200)
    with pytest.raises(ScenarioError, match="big.toml: larger than 1000 bytes"):
        scenario.load(path)


# -- a scheduler address where another service listens ------------------------------------------------

class _Server:
    """A TCP server on the loopback interface that greets each connection with `greeting` (an SSH
    server's banner) or says nothing (an HTTP server waiting for its request); connections stay
    open until the test ends."""

    def __init__(self, greeting: bytes):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.address = "tcp://127.0.0.1:%d" % self.sock.getsockname()[1]
        self.greeting, self.connections = greeting, []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.connections.append(conn)
            if self.greeting:
                conn.sendall(self.greeting)

    def close(self):
        self.sock.close()
        for conn in self.connections:
            conn.close()


@pytest.fixture
def ssh_like():
    server = _Server(b"SSH-2.0-OpenSSH_9.6\r\n")  # read by dask as a frame length of 2.82 EiB
    yield server
    server.close()


@pytest.fixture
def silent():
    server = _Server(b"")
    yield server
    server.close()


def test_a_scheduler_address_of_another_service_is_one_line(tmp_path, ssh_like):
    from fmu_harness import built_fmu

    build_dir = built_fmu("Airframe").parent
    p = f16sim("campaign", "monte-carlo-elevator-doublet", "--runs", "2", "--scheduler", ssh_like.address,
               "--out", tmp_path / "campaign", "--build-dir", build_dir, "--no-plots")
    one_line_error(p, 2, f"f16sim campaign: --scheduler {ssh_like.address}: not a Dask scheduler")
    assert not (tmp_path / "campaign").exists()


def test_a_peer_that_never_answers_is_refused_within_the_timeout(silent, monkeypatch):
    """distributed.Client itself waits without end for this peer; the whole identity exchange is
    bounded by SCHEDULER_CONNECT_TIMEOUT (shortened here)."""
    monkeypatch.setattr(campaign_client, "SCHEDULER_CONNECT_TIMEOUT", 0.5)
    start = time.perf_counter()
    with pytest.raises(campaign_client.SchedulerError,
                       match=f"--scheduler {silent.address}: no Dask scheduler answered within 0.5 s"):
        campaign_client.connect(silent.address)
    assert time.perf_counter() - start < 5.0


def test_a_dask_scheduler_passes_the_identity_check():
    from distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=False, protocol="tcp", dashboard_address=":0") as cluster:
        campaign_client.check_scheduler(cluster.scheduler_address)


# -- absurd flight conditions end with the reason, not as "completed" ---------------------------------

def test_a_start_at_5000_m_s_stops_at_the_default_envelope_with_the_reason():
    """At 5000 m/s and the document's alpha the lift is ~ (5000/200)^2 = 625 times the weight:
    the run stops after its first step, naming the limit and how to raise it. Mach 14.7 at 1000 m
    is beyond the Mach limit too; the load factor is checked first."""
    from f16sim.orchestrator.scenario.keys import DEFAULT_LOAD_FACTOR_MAX

    sc = scenario.from_dict({"duration": 1.0, "initial_condition": {"airspeed": 5000.0, "altitude": 1000.0}})
    result = sc.simulate(None, mode="monolithic")
    assert result.stop_reason == (f"stopped at t = 0.0010 s: |load factor| > {DEFAULT_LOAD_FACTOR_MAX:g} "
                                  "(the default envelope; [stop] load_factor_max raises it)")
    assert not result.failed and abs(result.signals["Airframe.load_factor"][-1]) > DEFAULT_LOAD_FACTOR_MAX


def test_the_mach_limit_stops_a_run_the_load_factor_allows_and_set_limits_are_named():
    """At 1100 m/s (Mach 3.2 at 1000 m) the load factor limit raised to 1e4 lets the run go on;
    the default Mach 3 stops it. A scenario's own limit is named as the scenario's."""
    sc = scenario.from_dict({"duration": 0.01, "initial_condition": {"airspeed": 1100.0, "altitude": 1000.0},
                             "stop": {"load_factor_max": 1e4}})
    result = sc.simulate(None, mode="monolithic")
    assert result.stop_reason == ("stopped at t = 0.0010 s: Mach > 3 (the default envelope; [stop] "
                                  "mach_max raises it)")
    sc = scenario.from_dict({"duration": 0.01, "initial_condition": {"airspeed": 1100.0, "altitude": 1000.0},
                             "stop": {"load_factor_max": 1e4, "mach_max": 4.0}})
    assert sc.simulate(None, mode="monolithic").stop_reason == "completed"
    sc = scenario.from_dict({"duration": 0.01, "initial_condition": {"airspeed": 1100.0, "altitude": 1000.0},
                             "stop": {"load_factor_max": 50.0}})
    assert sc.simulate(None, mode="monolithic").stop_reason.endswith("|load factor| > 50 ([stop] load_factor_max)")


def test_each_envelope_limit_keeps_its_own_value_beside_the_defaults():
    """The alpha limit of a [stop] table beside the default load factor and Mach limits: each stop
    condition tests its own limit (0.5 deg for alpha, not the last limit bound, Mach 3)."""
    sc = scenario.from_dict({"duration": 0.01, "stop": {"alpha_max_deg": 0.5}})
    limits = {c.signal: c for c in sc.stop_conditions}
    alpha_1deg, alpha_0p4deg = math.radians(1.0), math.radians(0.4)
    assert limits["Airframe.alpha"].predicate(alpha_1deg) and not limits["Airframe.alpha"].predicate(alpha_0p4deg)
    assert limits["Airframe.mach"].predicate(3.01) and not limits["Airframe.mach"].predicate(2.99)
    assert limits["Airframe.load_factor"].predicate(15.01) and not limits["Airframe.load_factor"].predicate(14.99)
