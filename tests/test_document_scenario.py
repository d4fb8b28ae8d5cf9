"""The default scenario (`document`, what `f16sim run` flies) is the document's section 11 set-up.

The reference is section 11 itself ("Simulation Setup"), its numbers written out below, not the
scenario file: the values the FMUs actually start from (their modelDescription start values,
overridden by the scenario's parameters) and their outputs at t = 0 are compared with them item by
item, so the default cannot drift from the document unnoticed. Where the suite departs from
section 11 on purpose, the test asserts the documented replacement and that docs/deviations.md
states it.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from fmu_harness import FmuInstance, built_fmu, model_variables

from f16sim.fmus.environment.turbulence import INTENSITY_NAMES, turbulence_scales
from f16sim.orchestrator.scenario import schema as scenario
from f16sim.orchestrator.cli import main
from f16sim.orchestrator.cosim.master import simulate

DEVIATIONS = (Path(__file__).parents[1] / "docs" / "deviations.md").read_text()

# Document section 11, "Simulation Setup", as printed:
#   Integrator: RK4, dt = 0.001 s, T = 50 s.
#   Initial: V = 200 m/s, alpha = 0.05 rad, beta = 0, p = q = r = 0.   u = 200, v = w = 0.
#   Euler (0, 0.05, 0), xE, yE, zE = (0, 0, 10), quaternion from Euler.
#   Aircraft: m = 9000 kg; Ixx = 12875, Iyy = 15673, Izz = 20552, Ixz = 1031, g = 9.80.
#   the nozzle loss coefficient zeta_f = 1.  S = 30.  b = 9.5.  c = 3.5.  Engine offset (-0.5, 0, 0) m.
#   Turbulence: Dryden model with light intensity, filter initialisation at zero states.
SECTION_11_STEP, SECTION_11_DURATION = 0.001, 50.0
SECTION_11_AIRCRAFT = {"mass": 9000.0, "Ixx": 12875.0, "Iyy": 15673.0, "Izz": 20552.0, "Ixz": 1031.0,
                       "nozzle_loss": 1.0, "wing_area": 30.0, "wing_span": 9.5, "mean_chord": 3.5,
                       "engine_x": -0.5, "engine_y": 0.0, "engine_z": 0.0}
SECTION_11_INITIAL = {"airspeed": 200.0, "alpha": 0.05, "beta": 0.0, "p": 0.0, "q": 0.0, "r": 0.0,
                      "phi": 0.0, "theta": 0.05, "psi": 0.0, "x_N": 0.0, "y_E": 0.0, "altitude": 10.0}
SECTION_11_GRAVITY = 9.80
LIGHT_W20 = 15 * 1852.0 / 3600.0  # m/s: MIL-F-8785C light turbulence, wind at 20 ft = 15 kt


@pytest.fixture(scope="module")
def document():
    return scenario.load("document")


def _effective(sc: scenario.Scenario, component: str) -> dict:
    """The values an FMU starts from: its declared start values with the scenario's on top."""
    _, variables, _ = model_variables(built_fmu(sc.system.components[component]))
    start = {}
    for v in variables:
        element = v[0]
        if v.get("causality") == "parameter" and element.get("start") is not None:
            text = element.get("start")
            start[v.get("name")] = {"Real": float, "Integer": int, "Boolean": lambda s: s == "true",
                                    "String": str}[element.tag](text)
    return {**start, **sc.parameters[component]}


def test_f16sim_run_flies_the_document_scenario_by_default(monkeypatch):
    """`f16sim run` without a scenario hands "document" to run_scenario."""
    from f16sim.orchestrator import run
    from f16sim.orchestrator.scenario.profiles import ScenarioError

    asked = []

    def record_and_stop(which, **kwargs):
        asked.append(which)
        raise ScenarioError("stopped by the test")

    monkeypatch.setattr(run, "run_scenario", record_and_stop)
    assert main(["run", "--no-plots"]) == 2
    assert asked == ["document"]


def test_integrator_step_and_duration_are_section_11(document):
    assert document.step == SECTION_11_STEP and document.duration == SECTION_11_DURATION
    # RK4 at 1 ms: the communication step is 1 ms and the Airframe's RK4 never sub-steps below it.
    assert _effective(document, "Airframe")["max_internal_step"] == SECTION_11_STEP


def test_aircraft_data_are_section_11(document):
    airframe = _effective(document, "Airframe")
    assert airframe["aircraft"] == "document"
    for name, value in SECTION_11_AIRCRAFT.items():
        assert airframe[name] == value, name
    # Deviation (docs/deviations.md): one g, standard gravity, instead of section 11's 9.80.
    assert airframe["gravity"] == 9.80665 != SECTION_11_GRAVITY
    assert "9.80665" in DEVIATIONS and "9.80" in DEVIATIONS


def test_initial_state_is_section_11_as_flown(document):
    """The Airframe FMU's outputs at t = 0 with the scenario's parameters: the flown state."""
    airframe = _effective(document, "Airframe")
    with FmuInstance(built_fmu("Airframe")) as fmu:
        fmu.initialize(parameters=document.parameters["Airframe"])
        names = list(SECTION_11_INITIAL) + ["u", "v", "w", "q0", "q1", "q2", "q3"]
        state = dict(zip(names, fmu.get(*names)))
    for name, value in SECTION_11_INITIAL.items():
        assert state[name] == pytest.approx(value, abs=1e-12), name
    assert airframe["initial_z_D"] == -10.0  # (0, 0, 10) read as h = 10 m, z down
    # Deviation (docs/deviations.md): "u = 200, v = w = 0" contradicts alpha = 0.05; V and alpha
    # are taken, u = V cos(alpha), w = V sin(alpha), v = 0.
    assert state["u"] == pytest.approx(200 * math.cos(0.05), rel=1e-14)
    assert state["w"] == pytest.approx(200 * math.sin(0.05), rel=1e-14) and state["v"] == 0.0
    assert "u = 200, v = w = 0" in DEVIATIONS
    # "Quaternion from Euler": the 3-2-1 (psi, theta, phi) quaternion of (0, 0.05, 0), scalar first.
    assert [state[f"q{i}"] for i in range(4)] == pytest.approx(
        [math.cos(0.025), 0.0, math.sin(0.025), 0.0], abs=1e-15)


def test_turbulence_is_light_dryden_from_zero_state_with_fixed_seeds(document):
    environment = _effective(document, "Environment")
    assert INTENSITY_NAMES[environment["turbulence_intensity"]] == "light"
    assert environment["use_explicit_turbulence"] is False  # the MIL-F-8785C levels, not explicit
    assert environment["turbulence_stationary_start"] is False  # "filter initialisation at zero states"
    assert environment["wingspan"] == SECTION_11_AIRCRAFT["wing_span"]  # the gust filters' b
    # Fixed seeds, set in the scenario itself (not left to the FMUs' defaults).
    assert isinstance(document.parameters["Environment"]["seed"], int)
    assert isinstance(document.parameters["Sensors"]["seed"], int)
    # "Light" is MIL-F-8785C's: at low altitude sigma_w = 0.1 W20 with W20 = 15 kt.
    assert turbulence_scales(10.0, environment["turbulence_intensity"]).sigma_w == pytest.approx(
        0.1 * LIGHT_W20, rel=1e-12)
    # Zero state: the Environment FMU with the scenario's parameters outputs no turbulence at t = 0,
    # and turbulence after it.
    names = [f"turbulence_{a}" for a in "uvw"] + [f"gust_{a}" for a in "pqr"]
    with FmuInstance(built_fmu("Environment")) as fmu:
        fmu.initialize(parameters=document.parameters["Environment"],
                       inputs={"altitude": 10.0, "airspeed": 200.0})
        assert fmu.get(*names) == [0.0] * 6
        for _ in range(20):
            fmu.step(1e-3)
        assert all(v != 0.0 for v in fmu.get(*names))


def test_still_air_scenario_is_the_document_s_without_turbulence(document):
    """document-still-air differs from document in the turbulence only, so the still-air tests
    test the document's set-up."""
    still = scenario.load("document-still-air")
    assert (still.duration, still.step, still.decimation) == (document.duration, document.step,
                                                              document.decimation)
    for component in document.parameters:
        if component != "Environment":
            assert still.parameters[component] == document.parameters[component], component
    assert still.parameters["Environment"] == {"turbulence_intensity": 0}
    assert all(still.commands[c](t) == document.commands[c](t) for c in document.commands
               for t in (0.0, 25.0))


@pytest.fixture(scope="module")
def fmus():
    return {m: built_fmu(m) for m in ("Actuators", "Environment", "Airframe", "Sensors")}


def _fly(sc, fmus, mode="fmi"):
    return simulate(sc.system, fmus, duration=sc.duration, step=sc.step, commands=sc.commands,
                    parameters=sc.parameters, decimation=sc.decimation, mode=mode, scheme=sc.scheme,
                    stop_conditions=sc.stop_conditions, stop_on_nan=sc.stop_on_nan)


def test_two_runs_of_the_default_are_bit_identical(document, fmus):
    """Fixed seeds: two runs (2 s, through FMI) give the same bits, in a record that moves."""
    short = dataclasses.replace(document, duration=2.0)
    first, second = _fly(short, fmus), _fly(short, fmus)
    assert first.signals.keys() == second.signals.keys()
    for name in first.signals:
        assert np.array_equal(first.signals[name], second.signals[name]), name
    assert np.ptp(first.signals["Airframe.r"]) > 1e-3  # rad/s: the lateral motion responds


def test_the_document_scenario_flies_its_50_s_in_light_turbulence(document, fmus):
    """Monolithic (bit-identical to FMI, test_master.py): the full 50 s, no ground crossing; the
    lateral motion, exactly zero in still air, responds to the turbulence: beta, p, r and phi
    move by more than a degree (per second). The thresholds are far below what the run shows
    (beta 7 deg, r 14 deg/s, phi 16 deg peak to peak) and far above round-off."""
    result = _fly(document, fmus, mode="monolithic")
    assert result.stop_reason == "completed" and result.time[-1] == pytest.approx(50.0)
    assert result.signals["Airframe.altitude"].min() > 0.0
    deg = math.pi / 180
    for name in ("beta", "p", "r", "phi"):
        assert np.ptp(result.signals[f"Airframe.{name}"]) > 1 * deg, name
    w = result.signals["Environment.turbulence_w"]
    assert w[0] == 0.0 and 0.3 < np.std(w) < 3.0  # m/s: light (sigma_w 0.8 m/s at 10 m, 2.1 m/s at 2000 ft)
