"""NASA's F-16 under NASA's own control law (F16Control in the controller slot) on the flat Earth:
the trim against the values NASA's simulation gives (the control model's trim inputs and design
point), and each autopilot mode's steady state against its command (NESC cases 13.1-13.4 as
the check-case report defines their steps: altitude +100 ft at 5 s, airspeed -5 KEAS at 5 s,
heading +15 deg at 15 s, a 2000 ft lateral offset at 20 s).

The autopilot's outer loops are proportional, so a captured value differs from its command by what
the new flight condition asks of the inner loops; the tolerances below bound that residual.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmu_harness import built_fmu

from f16sim.fmus import daveml
from f16sim.fmus.registry import DAVEML_FMUS
from f16sim.orchestrator.cosim.nesc_autopilot import (DESIGN_ALTITUDE, DESIGN_TRUE_AIRSPEED, FT, KT,
                                                      STICK_TO_ELEVATOR, NescRun,
                                                      nesc_autopilot_run, step_profile)
from f16sim.fmus.build import FMUS_DIR

DEG = math.pi / 180.0
RECORD = {"Airframe": ["altitude", "psi", "phi", "course_angle", "y_E", "x_N"],
          "NescFeedback": ["equivalentAirspeed"], "F16Control": ["elevatorDeflection", "powerLeverAngle"]}


def fly(run: NescRun, duration: float, mode: str = "monolithic", fmu_paths=None):
    result = run.simulate(duration, mode, fmu_paths, record=RECORD, decimation=100)
    assert result.stop_reason == "completed", result.stop_reason
    return result


def test_the_suites_trim_matches_the_trim_inputs_and_design_point_of_nasas_control_model():
    """F16_control.dml's trimmedPilotControl_* and design alpha come from NASA's simulation at the
    same condition; the suite's trim of NASA's F-16 reproduces them to 4 significant digits (the
    atmosphere and gravity models differ slightly, as the file's revision D says)."""
    model = daveml.load(FMUS_DIR / DAVEML_FMUS["F16Control"])
    run = nesc_autopilot_run()
    published = {v: model.variables[v].initial_value for v in ("longStkTrim", "throttleTrim", "trimmedAlpha")}
    assert run.commands["trim_stick"].constant == pytest.approx(published["longStkTrim"], rel=1e-4)
    assert run.commands["trim_throttle"].constant == pytest.approx(published["throttleTrim"], rel=1e-4)
    assert run.trim.alpha / DEG == pytest.approx(published["trimmedAlpha"], rel=1e-4)
    assert run.trim.controls["elevator"] == pytest.approx(STICK_TO_ELEVATOR * published["longStkTrim"], rel=1e-4)


def test_trimmed_flight_under_the_autopilot_stays_trimmed():
    """Case 11's condition on the flat Earth: 20 s with every command at the trim: altitude within
    0.01 ft, equivalent airspeed within 0.01 kt, wings level (the trim is a residual of 1e-10)."""
    run = nesc_autopilot_run()
    result = fly(run, 20.0)
    s = result.signals
    assert np.max(np.abs(s["Airframe.altitude"] - DESIGN_ALTITUDE)) < 0.01 * FT
    assert np.max(np.abs(s["NescFeedback.equivalentAirspeed"][1:] - run.equivalent_airspeed)) < 0.01 * KT
    assert np.max(np.abs(s["Airframe.phi"])) < 1e-6


def test_altitude_step_is_captured():
    """13.1: +100 ft at 5 s. After 40 s the altitude is within 1 ft of the command: a level flight
    100 ft higher needs 0.3 % more alpha, which the proportional altitude loop (0.05 deg of pitch per
    ft) asks for with < 0.2 ft of error; the overshoot stays under 10 %."""
    run = nesc_autopilot_run({"altitude_command": step_profile(
        "altitude_command", "m", DESIGN_ALTITUDE, DESIGN_ALTITUDE + 100 * FT, 5.0)})
    result = fly(run, 40.0)
    h = (result.signals["Airframe.altitude"] - DESIGN_ALTITUDE) / FT
    assert abs(h[result.time >= 5.0][0]) < 0.01  # nothing moves before the step
    assert abs(h[-1] - 100.0) < 1.0
    assert h.max() < 110.0


def test_airspeed_step_is_captured():
    """13.2: -5 KEAS at 5 s. After 40 s the equivalent airspeed is within 0.05 kt (1 % of the step)
    of the command (the LQR's throttle loop on the airspeed error), the altitude within 5 ft (the
    slower flight needs more alpha: the proportional altitude loop settles a few feet low)."""
    base = nesc_autopilot_run()
    target = base.equivalent_airspeed - 5 * KT
    run = nesc_autopilot_run({"equivalent_airspeed_command": step_profile(
        "equivalent_airspeed_command", "m/s", base.equivalent_airspeed, target, 5.0)})
    result = fly(run, 40.0)
    assert abs(result.signals["NescFeedback.equivalentAirspeed"][-1] - target) < 0.05 * KT
    assert abs(result.signals["Airframe.altitude"][-1] - DESIGN_ALTITUDE) < 5 * FT


def test_heading_step_is_captured():
    """13.3: +15 deg at 15 s, heading hold (no lateral-deviation feedback). After 50 s heading and
    ground track are within 0.01 deg of 15 deg, wings level within 0.01 deg, and the heading
    overshoots by less than 0.5 deg (the turn is flown at the model's bank command limit, 30 deg,
    rolled out on the track error)."""
    run = nesc_autopilot_run({"course_command": step_profile("course_command", "rad", 0.0, 15 * DEG, 15.0)})
    result = fly(run, 50.0)
    s = result.signals
    assert abs(s["Airframe.psi"][-1] - 15 * DEG) < 0.01 * DEG
    assert abs(s["Airframe.course_angle"][-1] - 15 * DEG) < 0.01 * DEG
    assert abs(s["Airframe.phi"][-1]) < 0.01 * DEG
    assert np.max(s["Airframe.psi"]) < 15.5 * DEG


def test_lateral_offset_is_captured():
    """13.4: the course line moved 2000 ft to the right at 20 s (lateral-deviation feedback on).
    After 100 s the track is within 1 ft (0.05 %) of the new line, back on the north course."""
    run = nesc_autopilot_run({"course_offset": step_profile("course_offset", "m", 0.0, 2000 * FT, 20.0)},
                             track_line=True)
    result = fly(run, 100.0)
    s = result.signals
    assert abs(s["Airframe.y_E"][-1] - 2000 * FT) < 1.0 * FT
    assert abs(s["Airframe.course_angle"][-1]) < 0.01 * DEG
    assert abs(s["Airframe.altitude"][-1] - DESIGN_ALTITUDE) < 1.0 * FT


def test_the_fmus_fly_the_same_numbers_as_the_facades():
    """The same 2 s (an altitude step at 0.5 s) through FMI (the four FMUs built) and in process:
    bit-identical, as every system of the suite is in both modes."""
    run = nesc_autopilot_run({"altitude_command": step_profile(
        "altitude_command", "m", DESIGN_ALTITUDE, DESIGN_ALTITUDE + 100 * FT, 0.5)})
    paths = {model: built_fmu(model) for model in run.system.components.values()}
    fmi = fly(run, 2.0, "fmi", paths)
    monolithic = fly(run, 2.0)
    for name, values in monolithic.signals.items():
        assert np.array_equal(fmi.signals[name], values), name


def test_the_feedback_model_computes_equivalent_airspeed_track_deviation_and_the_aileron_sign():
    """NescFeedback (the suite's S-119 model) against closed forms: Ve = V sqrt(rho / 1.225 kg/m3)
    (ISA sea level), the signed distance right of the course line -x sin(chi) + y cos(chi) - d, and
    the aileron negated, the navigators' latitude and longitude about the origin (1 nmi per minute
    of arc); its checkData passed at build. 1e-12 relative: rounding of the forms."""
    from f16sim.fmus.build import build_fmu
    from fmu_harness import FmuInstance

    assert build_fmu("NescFeedback", built_fmu("NescFeedback").parent).self_test.startswith(
        "checkData self-test passed: 2 static shots")
    rng = np.random.default_rng(13)
    with FmuInstance(built_fmu("NescFeedback")) as instance:
        instance.initialize()
        for _ in range(20):
            V, rho, x, y, chi, d, ail = (rng.uniform(50, 300), rng.uniform(0.3, 1.3), rng.uniform(-1e4, 1e4),
                                         rng.uniform(-1e4, 1e4), rng.uniform(-math.pi, math.pi),
                                         rng.uniform(-700, 700), rng.uniform(-0.4, 0.4))
            instance.set({"trueAirspeed": V, "airDensity": rho, "northPosition": x, "eastPosition": y,
                          "courseLineBearing": chi, "courseLineOffset": d, "aileronDeflectionLeftRoll": ail})
            instance.step(1e-3)
            ve, deviation, aileron = instance.get("equivalentAirspeed", "lateralDeviation",
                                                  "aileronDeflectionRightRoll")
            assert ve == pytest.approx(V * math.sqrt(rho / 1.225), rel=1e-12)
            assert deviation == pytest.approx(-x * math.sin(chi) + y * math.cos(chi) - d, rel=1e-12, abs=1e-9)
            assert aileron == -ail
        instance.set({"originLatitude": 0.1, "originLongitude": math.pi})  # tunable
        instance.step(1e-3)
        latitude, longitude = instance.get("navigationLatitude", "navigationLongitude")
        nav = 1852.0 * 10800 / math.pi  # 1 nmi per minute of arc
        assert latitude == pytest.approx(0.1 + x / nav, rel=1e-12)
        assert longitude == pytest.approx(math.pi + y / (nav * math.cos(latitude)), rel=1e-12)


def test_the_plots_draw_commanded_vs_flown_and_the_ground_track(tmp_path, monkeypatch):
    """autopilot.png: per mode the command (dashed, the profile's values) and the flown signal;
    ground_track.png: north vs east at equal scales, ending 2000 ft east of the start (13.4)."""
    from f16sim.orchestrator.io import plots

    run = nesc_autopilot_run({"course_offset": step_profile("course_offset", "m", 0.0, 2000 * FT, 2.0)},
                             track_line=True)
    result = run.simulate(60.0, decimation=100)
    figures = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path: figures.__setitem__(path.name, fig))
    written = plots.write_plots(tmp_path, result.time, result.signals, result.units, "nesc 13.4")
    assert {p.name for p in written} >= {"autopilot.png", "ground_track.png"}
    panels = [ax for ax in figures["autopilot.png"].axes if ax.get_visible()]
    assert [ax.get_title() for ax in panels] == ["altitude h (m)", "equivalent airspeed (m/s)",
                                                 "heading ψ (deg)", "track (course angle χ) (deg)"]
    for ax in panels:
        command, flown = ax.get_lines()
        assert command.get_linestyle() == "--" and flown.get_linestyle() == "-"
    heading_command = panels[2].get_lines()[0].get_ydata()
    assert np.allclose(heading_command, 0.0)  # the course held (deg: drawn in the unit users read)
    (track,) = [line for line in figures["ground_track.png"].axes[0].get_lines() if len(line.get_xdata()) > 2]
    assert track.get_xdata()[-1] == pytest.approx(2000 * FT, abs=1.0 * FT)  # east, m
    assert figures["ground_track.png"].axes[0].get_aspect() == 1.0
    for fig in figures.values():
        plots.plt.close(fig)


def test_the_gnc_model_circles_the_equator_date_line_point_at_the_guidance_radius():
    """Case 16's guidance on the flat Earth (F16Gnc, its equator / date-line navigator, the start
    3 nmi south of the target heading east, the navigators' latitude and longitude from NescFeedback):
    a steady counter-clockwise circle about the target. Radius: the guidance's 3 nmi plus the
    cross-track offset its proportional loops hold in a steady turn: the bank of a 3-nmi circle at
    the design speed, atan(V^2 / (g R)) = 28.6 deg, needs a track error of 2.9 deg (10 deg of bank
    per deg) and so 286 ft outside the circle (0.01 deg of course per ft), more while the inner loop
    falls short of its bank command; the test allows 1 to 2 times that. Steady: the radius varies
    by less than 2 ft over the last revolution; centred on the target within 20 ft."""
    nmi, g = 1852.0, 9.80665
    nav_radius = 1852.0 * 10800 / math.pi
    run = nesc_autopilot_run(controller="F16Gnc", heading=math.pi / 2, origin=(-3 * nmi / nav_radius, math.pi))
    result = run.simulate(300.0, record={"Airframe": ["x_N", "y_E", "psi"]}, decimation=100)
    assert result.stop_reason == "completed"
    late = result.time >= 100.0
    north, east = result.signals["Airframe.x_N"][late] - 3 * nmi, result.signals["Airframe.y_E"][late]
    # least-squares circle: x^2 + y^2 = 2 a x + 2 b y + c
    a, b, c = np.linalg.lstsq(np.column_stack([2 * north, 2 * east, np.ones_like(north)]),
                              north ** 2 + east ** 2, rcond=None)[0]
    radius = np.hypot(north, east)
    bank = math.atan(DESIGN_TRUE_AIRSPEED ** 2 / (g * 3 * nmi))
    offset = math.degrees(bank) / (10.0 * 0.01) * FT  # m
    assert math.hypot(a, b) < 20 * FT
    assert 3 * nmi + offset <= radius.mean() <= 3 * nmi + 2 * offset, radius.mean() / nmi
    assert np.ptp(radius) < 2 * FT
    psi = np.unwrap(result.signals["Airframe.psi"][late])
    assert np.all(np.diff(psi) < 0)  # counter-clockwise: the heading decreases


def test_a_scenario_takes_a_bundled_daveml_fmu_by_name_in_the_controller_slot(tmp_path):
    """[controller] model = "F16Control": the slot's checks run on its interface (its facade's
    ports); with only two feedback connections, every input nothing feeds is named in one line."""
    from f16sim.orchestrator.scenario.schema import load
    from f16sim.orchestrator.scenario.values import ScenarioError

    path = tmp_path / "slot.toml"
    path.write_text('name = "slot"\nduration = 1.0\naircraft = "nasa_f16"\n[controller]\nmodel = "F16Control"\n'
                    'inputs = { altitudeMsl = "Airframe.altitude", angleOfAttack = "Airframe.alpha" }\n'
                    'outputs = { elevatorDeflection = "Actuators.elevator_cmd" }\n')
    with pytest.raises(ScenarioError) as refused:
        load(path)
    message = str(refused.value)
    assert "\n" not in message and "controller F16Control: required inputs not connected: altitudeMslCommand," in message
    assert "altitudeMsl," not in message and "angleOfAttack," not in message


def test_on_the_wgs84_earth_the_altitude_step_is_captured():
    """13.1 as NASA flies it: on the rotating WGS-84 Earth from 10 013 ft over KFFA (36.019 deg N,
    75.674 deg W) at 400 ft/s north and 400 ft/s east, trimmed for the round Earth's specific
    force of level flight (level_flight_gravity): within 0.05 ft before the step. After 40 s within 1 ft of +100 ft (as on the flat Earth),
    the overshoot under 10 %, the latitude and longitude moved north-east by the distance flown
    (V t / sqrt(2) each way, within 1 %)."""
    from f16sim.fmus.common import earth

    latitude, longitude = 36.01916667 * DEG, -75.67444444 * DEG
    airspeed = 400 * math.sqrt(2) * FT
    run = nesc_autopilot_run({"altitude_command": step_profile(
        "altitude_command", "m", DESIGN_ALTITUDE, DESIGN_ALTITUDE + 100 * FT, 5.0)}, heading=45 * DEG,
        airspeed=airspeed, airframe={"earth_model": "wgs84", "initial_latitude": latitude,
                                     "initial_longitude": longitude})
    result = run.simulate(40.0, record={"Airframe": ["altitude", "latitude", "longitude"]}, decimation=100)
    assert result.stop_reason == "completed"
    s = result.signals
    h = (s["Airframe.altitude"] - DESIGN_ALTITUDE) / FT
    assert np.max(np.abs(h[result.time < 5.0])) < 0.05
    assert abs(h[-1] - 100.0) < 1.0 and h.max() < 110.0
    north_radius, east_radius = earth.radii_of_curvature(earth.wgs84(), latitude)
    leg = airspeed * 40.0 / math.sqrt(2)
    moved_north = (s["Airframe.latitude"][-1] - latitude) * (north_radius + DESIGN_ALTITUDE)
    moved_east = (s["Airframe.longitude"][-1] - longitude) * (east_radius + DESIGN_ALTITUDE) * math.cos(latitude)
    assert moved_north == pytest.approx(leg, rel=0.01) and moved_east == pytest.approx(leg, rel=0.01)


# NASA's F-16 check cases 11-16 as bundled scenarios (orchestrator/cosim/nesc_cases.py): the set-ups
# of the report, restated here from it (position, velocity relative to the Earth; the controller).
NESC_F16_SETUPS = {  # case -> (latitude deg, longitude deg, altitude ft, V_N ft/s, V_E ft/s, duration s, controller)
    "11": (36.01916667, -75.67444444, 10013.0, 400.0, 400.0, 180.0, "F16Control"),
    "13p1": (36.01916667, -75.67444444, 10013.0, 400.0, 400.0, 20.0, "F16Control"),
    "13p2": (36.01916667, -75.67444444, 10013.0, 400.0, 400.0, 20.0, "F16Control"),
    "13p3": (36.01916667, -75.67444444, 10013.0, 400.0, 400.0, 30.0, "F16Control"),
    "13p4": (36.01916667, -75.67444444, 10013.0, 400.0, 400.0, 60.0, "F16Control"),
    "15": (89.95, -45.0, 10000.0, 0.0, 563.643, 180.0, "F16Gnc"),
    "16": (0.0, -179.95, 10000.0, 563.643, 0.0, 180.0, "F16Gnc"),
}
OMEGA_E = 7.292115e-5  # rad/s, WGS-84


@pytest.mark.parametrize("case", list(NESC_F16_SETUPS))
def test_each_bundled_nesc_f16_scenario_loads_with_the_reports_set_up(case):
    """`f16sim run nesc-<case>` flies the case: WGS-84, the start position and velocity, wings level
    and trimmed (alpha from the trim, beta 0), CG at 25 % MAC, the controller and its modes, the
    duration of NASA's results, every 0.1 s recorded. Exact: the values are the report's."""
    from f16sim.orchestrator.scenario.schema import load

    latitude, longitude, altitude, north, east, duration, controller = NESC_F16_SETUPS[case]
    sc = load(f"nesc-{case}")
    airframe = sc.parameters["Airframe"]
    assert sc.name == f"nesc-{case}" and sc.duration == duration and sc.decimation == 100
    assert set(sc.system.components) == {"Environment", "Airframe", "NescFeedback", controller}
    assert airframe["earth_model"] == "wgs84" and airframe["cg_position"] == 0.25
    assert airframe["initial_latitude"] == pytest.approx(latitude * DEG, rel=1e-15, abs=1e-15)
    assert airframe["initial_longitude"] == pytest.approx(longitude * DEG, rel=1e-15)
    assert -airframe["initial_z_D"] == pytest.approx(altitude * FT, rel=1e-12)
    assert airframe["initial_airspeed"] == pytest.approx(math.hypot(north, east) * FT, rel=1e-12)
    assert airframe["initial_psi"] == pytest.approx(math.atan2(east, north), abs=1e-12)
    assert airframe["initial_phi"] == 0.0 and abs(airframe["initial_beta"]) < 1e-9
    on = 0.0 if case == "11" else 1.0  # case 11: unaugmented
    assert sc.commands["sas_on"].constant == on and sc.commands["autopilot_on"].constant == on
    if controller == "F16Gnc":
        assert sc.commands["circle_pole"].constant == (1.0 if case == "15" else 0.0)
        assert {c.source for c in sc.system.connections if c.target_component == "F16Gnc"} >= {
            "Airframe.latitude", "Airframe.longitude"}


def test_a_nesc_scenario_refuses_a_bad_case_or_key_in_one_line(tmp_path):
    from f16sim.orchestrator.scenario.schema import load
    from f16sim.orchestrator.scenario.values import ScenarioError

    for body, expected in (('[nesc]\ncase = "12"\n', "nesc.case = '12': expected one of '11', '13p1',"),
                           ('[nesc]\ncase = 11\n', "nesc.case = 11: expected one of"),
                           ('[nesc]\ncase = "11"\nheading = 3\n', "nesc.heading: unknown key; allowed: case"),
                           ('aircraft = "nasa_f16"\n[nesc]\ncase = "11"\n', "aircraft: with a [nesc] table"),
                           ('duration = 0.0005\n[nesc]\ncase = "11"\n', "duration = 0.0005: expected a whole"),
                           ('nesc = "11"\n', "nesc = '11': expected a table")):
        path = tmp_path / "case.toml"
        path.write_text(body)
        with pytest.raises(ScenarioError) as refused:
            load(path)
        assert "\n" not in str(refused.value) and expected in str(refused.value), str(refused.value)


def test_a_nesc_scenario_flies_through_the_fmus_as_in_process(tmp_path):
    """2 s of nesc-13p1 (its step moved to 1 s) as `f16sim run` flies it (the FMUs, the run folder,
    the plots) and in process: bit-identical, starting at the case's latitude and longitude."""
    import json

    from f16sim.orchestrator.run import run_scenario
    from f16sim.orchestrator.scenario.schema import load

    path = tmp_path / "short.toml"
    path.write_text('duration = 2.0\n[nesc]\ncase = "13p1"\n[recording]\ndecimation = 100\n'
                    'signals = ["Airframe.altitude", "Airframe.latitude", "Airframe.longitude", '
                    '"F16Control.elevatorDeflection"]\n')
    sc = load(path)
    sc.commands["altitude_command"] = step_profile("altitude_command", "m", DESIGN_ALTITUDE,
                                                   DESIGN_ALTITUDE + 100 * FT, 1.0)
    build_dir = {built_fmu(model).parent for model in sc.system.components.values()}.pop()
    fmi, folder = run_scenario(sc, out=tmp_path / "run", build_dir=build_dir)
    monolithic = sc.simulate(None, mode="monolithic")
    record = json.loads((folder / "run.json").read_text())
    assert record["status"] == "completed" and {"autopilot.png", "ground_track.png"} <= set(record["plots"])
    assert fmi.stop_reason == monolithic.stop_reason == "completed"
    for name, values in monolithic.signals.items():
        assert np.array_equal(fmi.signals[name], values), name
    assert fmi.signals["Airframe.latitude"][0] == pytest.approx(36.01916667 * DEG, rel=1e-12)
    elevator = fmi.signals["F16Control.elevatorDeflection"]
    assert elevator[-1] != elevator[0]  # the step reached the elevator


def _flown(case: str, duration: float, record: dict):
    from f16sim.orchestrator.cosim.nesc_cases import nesc_case_run

    run = nesc_case_run(case)
    result = run.simulate(duration, record=record, decimation=100)
    assert result.stop_reason == "completed"
    return run, result


def test_on_wgs84_the_airspeed_heading_and_offset_steps_are_captured_and_the_wings_hold_the_coriolis_force():
    """13.2, 13.3, 13.4 on the rotating WGS-84 Earth, in process, longer than NASA's runs to settle.
    13.2: after 40 s the equivalent airspeed within 0.05 kt of -5 KEAS, the altitude within 5 ft (as
    on the flat Earth). 13.3: after 50 s heading and track within 0.05 deg of 60 deg. Holding a
    constant course over the rotating Earth takes a steady left bank (northern hemisphere): the
    Coriolis acceleration 2 omega_e V sin(lat) and the rhumb line's turn V V_E tan(lat) / (N + h)
    against gravity, 0.10 deg here; the wings hold it within 10 %. 13.4: after 100 s 2000 ft right
    of the original course line within 10 ft (the flat coordinates x_N, y_E about the start, the
    deviation NescFeedback feeds back), back on the 45 deg course within 0.05 deg."""
    from f16sim.fmus.common import earth

    run, speed = _flown("13p2", 40.0, {"NescFeedback": ["equivalentAirspeed"], "Airframe": ["altitude"]})
    assert run.commands["equivalent_airspeed_command"](0.0) == run.equivalent_airspeed  # the trim's
    assert abs(speed.signals["NescFeedback.equivalentAirspeed"][-1] - (run.equivalent_airspeed - 5 * KT)) < 0.05 * KT
    assert abs(speed.signals["Airframe.altitude"][-1] - DESIGN_ALTITUDE) < 5 * FT

    _, turn = _flown("13p3", 50.0, {"Airframe": ["psi", "course_angle", "phi", "airspeed"]})
    s = turn.signals
    assert abs(s["Airframe.psi"][-1] - 60 * DEG) < 0.05 * DEG
    assert abs(s["Airframe.course_angle"][-1] - 60 * DEG) < 0.05 * DEG
    latitude, g = 36.01916667 * DEG, 9.80665
    V = s["Airframe.airspeed"][-1]
    _, normal_radius = earth.radii_of_curvature(earth.wgs84(), latitude)
    lateral = 2 * OMEGA_E * V * math.sin(latitude) + V * V * math.sin(60 * DEG) * math.tan(latitude) / (
        normal_radius + DESIGN_ALTITUDE)
    assert s["Airframe.phi"][-1] == pytest.approx(-math.atan(lateral / g), rel=0.10)

    _, step = _flown("13p4", 100.0, {"Airframe": ["x_N", "y_E", "course_angle"]})
    s = step.signals
    deviation = -s["Airframe.x_N"][-1] * math.sin(45 * DEG) + s["Airframe.y_E"][-1] * math.cos(45 * DEG)
    assert abs(deviation - 2000 * FT) < 10 * FT
    assert abs(s["Airframe.course_angle"][-1] - 45 * DEG) < 0.05 * DEG


@pytest.mark.parametrize("case", ["15", "16"])
def test_on_wgs84_the_gnc_model_circles_its_target_at_the_guidance_radius(case):
    """Cases 15 (the North Pole) and 16 (the equator / date line point) on WGS-84, 180 s in process.
    The navigators steer 3 nmi about the target on their sphere of 1 nmi per minute of arc: the
    radius in minutes of arc (15: the co-latitude; 16: the arc from 0 N 180 E) is 3' plus the
    cross-track offset of the proportional loops in the steady turn, bracketed as on the flat Earth
    (1 to 2 times 286 ft, test_the_gnc_model_circles_the_equator_date_line_point_at_the_guidance_radius).
    Steady after the first minute: the radius varies by less than 0.01' (the navigators' arcs and
    the ellipsoid's differ by its flattening, 0.3 %); the altitude within 10 ft of 10 000 ft (the
    turn's 14 % more lift comes from the proportional altitude loop's error). The circle is flown
    counter-clockwise seen from above: 15 eastward about the pole (the longitude increases), 16 with
    the heading decreasing."""
    _, result = _flown(case, 180.0, {"Airframe": ["latitude", "longitude", "altitude", "psi"]})
    s, late = result.signals, result.time >= 60.0
    latitude, longitude = np.degrees(s["Airframe.latitude"][late]), np.degrees(s["Airframe.longitude"][late])
    arc = (90.0 - latitude) * 60 if case == "15" else np.hypot(latitude, longitude % 360 - 180) * 60
    offset = math.degrees(math.atan((563.643 * FT) ** 2 / (9.80665 * 3 * 1852.0))) / 0.1 * FT / 1852.0  # nmi
    assert 3 + offset <= arc.mean() <= 3 + 2 * offset, arc.mean()
    assert np.ptp(arc) < 0.01
    assert np.max(np.abs(s["Airframe.altitude"][late] - 10000 * FT)) < 10 * FT
    if case == "15":
        assert np.all(np.diff(np.unwrap(np.radians(longitude))) > 0)
    else:
        assert np.all(np.diff(np.unwrap(s["Airframe.psi"][late])) < 0)


def test_on_a_round_earth_the_ground_track_is_the_geodetic_one_drawn_once(tmp_path, monkeypatch):
    """An autopilot run on WGS-84 records both the flat coordinates and the latitude and longitude:
    ground_track.png is listed once and is the latitude-longitude track (x_N, y_E are the flat
    coordinates about the start point, which the ellipsoid's track is not)."""
    from f16sim.orchestrator.io import plots

    time = np.linspace(0.0, 10.0, 101)
    signals = {"Commands.course_command": np.zeros_like(time), "Airframe.x_N": 170.0 * time,
               "Airframe.y_E": np.zeros_like(time), "Airframe.latitude": 170.0 * time / 6.4e6,
               "Airframe.longitude": np.full_like(time, -math.pi + 1e-5), "Airframe.altitude": np.full_like(time, 3e3)}
    units = {"Commands.course_command": "rad", "Airframe.x_N": "m", "Airframe.y_E": "m", "Airframe.latitude": "rad",
             "Airframe.longitude": "rad", "Airframe.altitude": "m"}
    saved = []
    monkeypatch.setattr(plots, "_save", lambda fig, path: saved.append((path.name, fig)))
    written = plots.write_plots(tmp_path, time, signals, units, "nesc-16", earth_model="wgs84")
    assert [p.name for p in written].count("ground_track.png") == 1
    last = [fig for name, fig in saved if name == "ground_track.png"][-1]
    assert last.axes[0].get_xlabel() == "longitude (deg)"
    for _, fig in saved:
        plots.plt.close(fig)


def test_the_level_flight_gravity_at_rest_is_wgs84s_normal_gravity():
    """At rest on the ellipsoid the specific force that holds the aircraft is WGS-84's normal
    gravity (Somigliana's formula, NIMA TR8350.2 eq. 4-1): within 2e-5 relative, the J2-only
    gravitation's truncation of the normal field. Flying east adds the Coriolis lift 2 omega V cos(lat)
    and the curvature V^2 / (N + h): exact to rounding."""
    from f16sim.fmus.common import earth
    from f16sim.orchestrator.cosim.nesc_autopilot import level_flight_gravity

    wgs84 = earth.wgs84()
    for latitude in np.radians([0.0, 30.0, 45.0, 60.0, 90.0]):
        s2 = math.sin(latitude) ** 2
        normal = 9.7803253359 * (1 + 0.00193185265241 * s2) / math.sqrt(1 - 0.00669437999013 * s2)
        assert level_flight_gravity(wgs84, latitude, 0.3, 0.0, 0.0, 0.0) == pytest.approx(normal, rel=2e-5)
    latitude, height, V = 0.6, 3000.0, 170.0
    _, normal_radius = earth.radii_of_curvature(wgs84, latitude)
    at_rest = level_flight_gravity(wgs84, latitude, 0.0, height, 0.0, 0.0)
    east = level_flight_gravity(wgs84, latitude, 0.0, height, V, math.pi / 2)
    assert at_rest - east == pytest.approx(2 * OMEGA_E * V * math.cos(latitude) + V * V / (normal_radius + height),
                                           rel=1e-9)


def test_on_wgs84_case_11_flies_trimmed_across_the_earth_unaugmented():
    """Case 11: 180 s with stability augmentation and autopilot off, from the trim for the round
    Earth's level-flight specific force: the altitude within 5 ft of 10 013 ft and the equivalent
    airspeed within 0.1 kt of the trim's (the untrimmed lateral Coriolis and centrifugal terms
    leave a slow spiral of a few tenths of a degree in bank); the aircraft covers V t over the
    ground within 0.5 %, north-east."""
    from f16sim.fmus.common import earth

    run, result = _flown("11", 180.0, {"Airframe": ["altitude", "latitude", "longitude"],
                                       "NescFeedback": ["equivalentAirspeed"]})
    s = result.signals
    assert np.max(np.abs(s["Airframe.altitude"] - DESIGN_ALTITUDE)) < 5 * FT
    assert np.max(np.abs(s["NescFeedback.equivalentAirspeed"][1:] - run.equivalent_airspeed)) < 0.1 * KT
    latitude, longitude = 36.01916667 * DEG, -75.67444444 * DEG
    meridian, normal = earth.radii_of_curvature(earth.wgs84(), latitude)
    north = (s["Airframe.latitude"][-1] - latitude) * (meridian + DESIGN_ALTITUDE)
    east = (s["Airframe.longitude"][-1] - longitude) * (normal + DESIGN_ALTITUDE) * math.cos(latitude)
    assert math.hypot(north, east) == pytest.approx(400 * math.sqrt(2) * FT * 180.0, rel=0.005)
    assert math.atan2(east, north) == pytest.approx(45 * DEG, abs=1 * DEG)


def test_nasas_results_of_a_sub_case_are_drawn_under_its_scenario(tmp_path, monkeypatch):
    """`--nasa-results` names NASA's files Atmos_<case>_sim_<n>.csv; a sub-case's scenario
    (nesc-13p1) finds its own (Atmos_13p1_sim_*), converted to SI (ft -> m), and not case 13p2's."""
    from f16sim.orchestrator.io import earth_plots, plots

    (tmp_path / "Atmos_13p1_sim_02.csv").write_text("time,altitudeMsl_ft\n0.0,10013.0\n1.0,10014.0\n")
    (tmp_path / "Atmos_13p2_sim_02.csv").write_text("time,altitudeMsl_ft\n0.0,1.0\n")
    runs = earth_plots.nasa_results(tmp_path, "13p1")
    assert list(runs) == ["02"] and np.array_equal(runs["02"][1]["altitude"], np.array([10013.0, 10014.0]) * FT)
    monkeypatch.setattr(plots, "_save", lambda fig, path: plots.plt.close(fig))
    time = np.array([0.0, 1.0])
    assert earth_plots.against_nasa(tmp_path / "nasa_results.png", time, {"Airframe.altitude": time + 3052.0},
                                    {"Airframe.altitude": "m"}, "nesc-13p1", tmp_path)
    assert not earth_plots.against_nasa(tmp_path / "nasa_results.png", time, {"Airframe.altitude": time},
                                        {"Airframe.altitude": "m"}, "nesc-13p9x", tmp_path)
