"""The co-simulation master: FMI equals in-process bit for bit, coupling semantics, stops, results."""
from __future__ import annotations

import ctypes
import json
import math

import numpy as np
import pytest
from f16sim.orchestrator.scenario import schema as scenario
from f16sim.fmus import kernels, native
from f16sim.orchestrator.cosim import stepping
from f16sim.orchestrator.cosim.master import SCHEMES, StopCondition, simulate
from f16sim.orchestrator.io.results import mat_name, read_timeseries
from f16sim.orchestrator.run import run_scenario
from f16sim.orchestrator.cosim.system import Connection, SystemDescription
from fmu_harness import built_fmu
from scipy.io import loadmat

MODELS = ("Actuators", "Environment", "Airframe", "Sensors")


@pytest.fixture(scope="module")
def fmu_paths():
    return {m: built_fmu(m) for m in MODELS}


def short(name: str, duration: float, **overrides) -> scenario.Scenario:
    sc = scenario.load(name)
    sc.duration = duration
    for component, values in overrides.items():
        sc.parameters[component].update(values)
    return sc


def fly(sc, fmu_paths, mode, **kw):
    kw.setdefault("stop_conditions", sc.stop_conditions)
    return simulate(sc.system, fmu_paths, duration=sc.duration, step=sc.step, commands=sc.commands,
                    parameters=sc.parameters, decimation=sc.decimation, mode=mode, scheme=sc.scheme,
                    **kw)


@pytest.mark.parametrize("scheme", ["gauss-seidel", "jacobi"])
def test_fmi_cosimulation_equals_the_in_process_models_bit_for_bit(fmu_paths, scheme):
    """All four FMUs, turbulence and sensor noise on: the FMI path adds no arithmetic."""
    sc = short("elevator-doublet-turbulence", 3.0)
    sc.scheme = scheme
    fmi, mono = fly(sc, fmu_paths, "fmi"), fly(sc, fmu_paths, "monolithic")
    assert fmi.stop_reason == mono.stop_reason == "completed"
    loop = "Python" if kernels.in_process().kind == kernels.PLAIN else "compiled"
    assert mono.stepping == f"in-process, {loop} step loop"  # in_process_stepping.step_all
    assert fmi.signals.keys() == mono.signals.keys() and len(fmi.time) == 301
    for name in fmi.signals:
        assert np.array_equal(fmi.signals[name], mono.signals[name]), name
    # The record is not trivially constant: turbulence and the doublet moved the aircraft.
    assert np.ptp(fmi.signals["Environment.turbulence_w"]) > 0.1
    assert np.ptp(fmi.signals["Sensors.angular_rate_y_measured"]) > 0.01


def _without_the_c_stepper(monkeypatch) -> None:
    """The C stepper's fallback from here on, as on a machine with no C compiler."""
    monkeypatch.setattr(stepping, "_LIBRARY", None)
    monkeypatch.setattr(native, "c_compiler", lambda: None)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_the_c_stepper_makes_the_runs_of_its_python_fallback_bit_for_bit(fmu_paths, scheme, monkeypatch):
    """stepping.py: one C call per step makes the FMI calls its fallback makes from Python (set,
    step, get per FMU, in order), on the same values: every recorded value is equal, and each run
    says which path it took. With F16SIM_KERNELS=plain both take the Python path, and say so."""
    sc = short("elevator-doublet-turbulence", 2.0)
    sc.scheme = scheme
    c_run = fly(sc, fmu_paths, "fmi")
    _without_the_c_stepper(monkeypatch)
    python_run = fly(sc, fmu_paths, "fmi")
    if kernels.requested() == kernels.PLAIN:
        assert c_run.stepping == python_run.stepping == "Python per-FMU calls (F16SIM_KERNELS=plain)"
    else:
        assert c_run.stepping == "C stepper"
        assert python_run.stepping == "Python per-FMU calls (no C compiler found)"
    assert c_run.stop_reason == python_run.stop_reason == "completed" and len(c_run.time) == 201
    for name in c_run.signals:
        assert np.array_equal(c_run.signals[name], python_run.signals[name]), name
    assert np.ptp(c_run.signals["Environment.turbulence_w"]) > 0.1


def test_without_a_c_compiler_the_master_steps_through_python_and_says_why(fmu_paths, monkeypatch):
    """The tested fallback of the C stepper: no compiler found, or one that fails -> the Python
    path, the run's `stepping` names the reason and the numbers are those of the stepper;
    F16SIM_KERNELS=compiled then refuses in one line naming what is missing."""
    reference = fly(short("document", 0.3), fmu_paths, "fmi")
    monkeypatch.setattr(stepping, "_LIBRARY", None)
    monkeypatch.setattr(native, "c_compiler", lambda: None)
    monkeypatch.setenv("F16SIM_KERNELS", "auto")
    fallback = fly(short("document", 0.3), fmu_paths, "fmi")
    assert fallback.stepping == "Python per-FMU calls (no C compiler found)"
    for name in reference.signals:
        assert np.array_equal(fallback.signals[name], reference.signals[name]), name
    # A compiler that fails (here one that says nothing): the Python path too, saying so.
    monkeypatch.setattr(stepping, "_LIBRARY", None)
    monkeypatch.setattr(native, "c_compiler", lambda: "/bin/false")
    failing = fly(short("document", 0.3), fmu_paths, "fmi")
    assert failing.stepping == ("Python per-FMU calls (compiling the master's stepper failed: "
                                "/bin/false exited with 1)")
    monkeypatch.setattr(native, "c_compiler", lambda: None)
    monkeypatch.setattr(stepping, "_LIBRARY", None)
    monkeypatch.setenv("F16SIM_KERNELS", "compiled")
    with pytest.raises(kernels.KernelError, match="stepper cannot be compiled here .*no C compiler found"):
        fly(short("document", 0.3), fmu_paths, "fmi")


def _mirror(fields: list[tuple]) -> type[ctypes.Structure]:
    return type("Mirror", (ctypes.Structure,), {"_fields_": fields})


def test_the_c_stepper_is_refused_when_its_structs_and_their_ctypes_mirrors_differ(
        fmu_paths, monkeypatch):
    """stepper.c reports how its compiler laid out its structs (f16sim_stepper_layout); the
    library is used only when stepping.py's ctypes mirrors match it field by field (name, offset,
    size). A mirror with a field of the wrong size, two fields swapped or a field missing is
    refused, naming the field; the run then steps through Python, saying why, and
    F16SIM_KERNELS=compiled refuses in one line."""
    monkeypatch.setattr(stepping, "_LIBRARY", None)
    monkeypatch.setenv("F16SIM_KERNELS", "auto")
    state, loaded = stepping.library()
    if loaded is None:
        pytest.skip(f"no C stepper here: {state.reason}")
    compiled = stepping.compiled_layout(loaded)
    assert stepping.layout_difference(compiled, stepping.mirrors_layout()) is None
    assert [row[0] for row in compiled][:3] == ["f16sim_fmu_calls", "f16sim_fmu_calls.component",
                                               "f16sim_fmu_calls.set_real"]
    fields = list(stepping.FmuCalls._fields_)
    narrow = [(n, ctypes.c_uint32 if n == "n_inputs" else k) for n, k in fields]
    swapped = [fields[0], fields[3], fields[2], fields[1], *fields[4:]]  # set_real <-> get_real
    short_of_one = fields[:-1]
    systems = {"f16sim_system": stepping.SystemCalls}
    for mirror, expected in [
            (narrow, "stepper.c has f16sim_fmu_calls.n_inputs (offset 32, 8 bytes), stepping.py "
                     "f16sim_fmu_calls.n_inputs (offset 32, 4 bytes)"),
            (swapped, "stepper.c has f16sim_fmu_calls.set_real (offset 8, 8 bytes), stepping.py "
                      "f16sim_fmu_calls.get_real (offset 8, 8 bytes)"),
            (short_of_one, "stepper.c has f16sim_fmu_calls (offset 0, 96 bytes), stepping.py "
                           "f16sim_fmu_calls (offset 0, 88 bytes)")]:
        mirrors = {"f16sim_fmu_calls": _mirror(mirror), **systems}
        assert expected in stepping.layout_difference(compiled, stepping.mirrors_layout(mirrors))
    # A short table (an entry missing at the end) is named too.
    assert stepping.layout_difference(compiled[:-1], stepping.mirrors_layout()).endswith(
        "stepper.c has nothing, stepping.py f16sim_flight.stop_on_nan (offset 152, 4 bytes)")

    reference = fly(short("document", 0.3), fmu_paths, "fmi")
    monkeypatch.setattr(stepping, "MIRRORS", {"f16sim_fmu_calls": _mirror(narrow), **systems})
    monkeypatch.setattr(stepping, "_LIBRARY", None)
    refused = fly(short("document", 0.3), fmu_paths, "fmi")
    assert refused.stepping.startswith("Python per-FMU calls (the C stepper's structs differ from "
                                       "their ctypes mirrors in stepping.py: stepper.c has "
                                       "f16sim_fmu_calls.n_inputs")
    for name in reference.signals:
        assert np.array_equal(refused.signals[name], reference.signals[name]), name
    monkeypatch.setattr(stepping, "_LIBRARY", None)
    monkeypatch.setenv("F16SIM_KERNELS", "compiled")
    with pytest.raises(kernels.KernelError, match="structs differ from their ctypes mirrors"):
        stepping.library()


def test_jacobi_delays_a_chained_input_by_exactly_one_step():
    """Actuator A drives actuator B. Gauss-Seidel: B sees A at t + h; Jacobi: at t. B is linear and
    time-invariant while unsaturated, so its Jacobi response is its Gauss-Seidel response one step
    later, exactly."""
    system = SystemDescription(
        {"A": "Actuators", "B": "Actuators"},
        [Connection("Commands.elevator", "A.elevator_cmd"), Connection("A.elevator", "B.elevator_cmd")])
    commands = {"elevator": lambda t: 0.0 if t < 0.01 else 0.02}
    runs = {s: simulate(system, None, duration=0.2, commands=commands, mode="monolithic", scheme=s,
                        record={"B": ["elevator"]}) for s in ("gauss-seidel", "jacobi")}
    gs, jacobi = runs["gauss-seidel"].signals["B.elevator"], runs["jacobi"].signals["B.elevator"]
    assert np.ptp(gs) > 0.01
    assert np.array_equal(jacobi[1:], gs[:-1])


@pytest.mark.parametrize("mode", ["fmi", "monolithic"])
def test_initialisation_closes_the_airframe_environment_loop(fmu_paths, mode):
    """Trimmed level flight at 1000 m in still air: with the loop closed at initialisation the
    environment starts from the airframe's altitude, so the recorded t = 0 sample (air data, load
    factor) is the trim's and equals the next samples to round-off (the trim residual is < 1e-8).
    Initialised in order only, the environment first sees its altitude input's start value (0 m),
    and the airframe's t = 0 outputs use sea-level air: the density is 10 % off and the first
    sample jumps."""
    sc = short("trimmed-level", 0.003)
    sc.decimation = 1
    record = {"Environment": ["density"], "Airframe": ["dynamic_pressure", "load_factor"]}
    kw = dict(record=record, stop_conditions=[])
    closed = fly(sc, fmu_paths, mode, **kw)
    sequential = fly(sc, fmu_paths, mode, consistent_initialization=False, **kw)
    for name in ("Environment.density", "Airframe.dynamic_pressure", "Airframe.load_factor"):
        values = closed.signals[name]
        assert abs(values[0] - values[1]) <= 1e-9 * abs(values[1]), name
        assert abs(sequential.signals[name][0] - values[1]) > 1e-3 * abs(values[1]), name
        # After the first step both initialisations fly the same (the loop is closed by then).
        assert np.array_equal(sequential.signals[name][1:], values[1:]), name


def test_ground_crossing_stops_the_run_and_keeps_what_was_recorded(fmu_paths, tmp_path):
    """docs/deviations.md: with all surfaces at zero the document set-up reaches the ground after ~1.7 s
    (in still air, as SPEC states it)."""
    sc = short("document-still-air", 5.0)
    sc.source = {}
    sc.commands = scenario._commands({"base_commands": "zero"}, tmp_path, sc.parameters["Airframe"])
    result, folder = run_scenario(sc, out=tmp_path / "run", plots=False)
    assert "ground crossing" in result.stop_reason and not result.failed
    assert 1.2 < result.stop_time < 2.2
    altitude = result.signals["Airframe.altitude"]
    assert altitude[-1] < 0.0 <= altitude[-2]  # the crossing sample is the last one kept
    t, signals, units = read_timeseries(folder)
    assert np.array_equal(t, result.time) and units["Airframe.altitude"] == "m"
    assert np.array_equal(signals["Airframe.alpha"], result.signals["Airframe.alpha"])
    mat = loadmat(folder / "timeseries.mat")
    assert np.array_equal(mat[mat_name("Airframe.altitude")].ravel(), altitude)
    record = json.loads((folder / "run.json").read_text())
    assert "ground crossing" in record["stop_reason"] and record["fmu_source_digests"].keys() == set(MODELS)


@pytest.mark.parametrize("c_stepper", [True, False])
def test_an_fmu_error_part_way_names_the_fmu_and_variable_and_keeps_the_record(fmu_paths, c_stepper,
                                                                               monkeypatch):
    """On either FMI step path (the C stepper, its Python fallback)."""
    if not c_stepper:
        _without_the_c_stepper(monkeypatch)
    sc = short("document", 1.0)
    sc.commands["rudder"] = lambda t: math.nan if t >= 0.5 else 0.0
    result = fly(sc, fmu_paths, "fmi")
    assert result.failed
    assert result.stop_reason.startswith("failed at t = 0.5000 s: Actuators: rudder_cmd = nan")
    assert 0.49 <= result.time[-1] <= 0.5 and not np.isnan(result.signals["Airframe.alpha"]).any()


def test_envelope_stop_condition(fmu_paths):
    sc = short("document", 2.0)
    result = fly(sc, fmu_paths, "monolithic", stop_conditions=[
        StopCondition("Airframe.altitude", lambda h: h > 20.0, "altitude above 20 m")])
    assert result.stop_reason.startswith("stopped at t = ") and "altitude above 20 m" in result.stop_reason
    assert result.signals["Airframe.altitude"][-1] > 20.0 >= result.signals["Airframe.altitude"][-2]


def test_the_run_plan_puts_each_component_in_one_piece_on_the_bus_and_in_the_record():
    """What the loop's vector calls rely on (master.RunPlan): commands first, then each component's
    live outputs (those read by another, or watched by a stop condition) in one piece, in order;
    every input's bus position is its source's; the record block's columns follow the same
    layout with the recorded outputs."""
    from f16sim.orchestrator.cosim.master import RunPlan

    system = SystemDescription(
        {"A": "Actuators", "B": "Actuators"},
        [Connection("Commands.rudder", "A.rudder_cmd"), Connection("Commands.elevator", "A.elevator_cmd"),
         Connection("A.elevator", "B.elevator_cmd"), Connection("A.rudder", "B.aileron_cmd"),
         Connection("B.aileron", "A.aileron_cmd")])
    stop = StopCondition("B.rudder_rate", lambda v: v > 1.0, "rudder too fast")
    record = {"A": ["rudder", "elevator"], "B": ["aileron"]}
    plan = RunPlan.of(system, {}, {"rudder": abs, "elevator": abs}, record, [stop], n_steps=10,
                      step=1e-3, start_time=0.0, decimation=1, stop_on_nan=True, jacobi=False,
                      progress=None)
    assert plan.command_names == ("elevator", "rudder")
    a, b = plan.wiring["A"], plan.wiring["B"]
    assert (a.live, a.live_first) == (("elevator", "rudder"), 2)
    assert (b.live, b.live_first) == (("aileron", "rudder_rate"), 4) and plan.bus_size == 6
    assert a.inputs == ("rudder_cmd", "elevator_cmd", "aileron_cmd") and list(a.sources) == [1, 0, 4]
    assert b.inputs == ("elevator_cmd", "aileron_cmd") and list(b.sources) == [2, 3]
    assert plan.checks[0][0] == 5 and plan.checks[0][2] == "rudder too fast"
    assert plan.signal_names == ("Commands.elevator", "Commands.rudder", "A.rudder", "A.elevator",
                                 "B.aileron")
    assert (a.record_first, b.record_first) == (2, 4)
    # One read per step serves the bus and the record: each component's outputs on the bus are its
    # live ones, then those only recorded; a record column is gathered from its bus position.
    assert (a.outputs, b.outputs) == (a.live, b.live) and list(plan.record_sources) == [0, 1, 3, 2, 4]
    record["B"] = ["aileron", "elevator"]  # B.elevator is read by no one: recorded only
    plan = RunPlan.of(system, {}, {"rudder": abs, "elevator": abs}, record, [stop], n_steps=10,
                      step=1e-3, start_time=0.0, decimation=1, stop_on_nan=True, jacobi=False,
                      progress=None)
    b = plan.wiring["B"]
    assert b.outputs == ("aileron", "rudder_rate", "elevator") and b.live_first == 4 and plan.bus_size == 7
    assert list(plan.record_sources) == [0, 1, 3, 2, 4, 6] and plan.checks[0][0] == 5


@pytest.mark.parametrize("mode", ["fmi", "monolithic"])
def test_a_decimated_run_records_the_samples_of_the_full_run_bit_for_bit(fmu_paths, mode):
    """On steps not recorded the master reads only the live outputs; on recorded steps, on the
    final sample off the grid (137 steps, every 10th kept) and on a stop between grid points it
    reads all of them. So every row of a decimated run, the outputs only recorded (the rates)
    included, is the full run's row at the same time, bit for bit: a value left from an earlier
    step would differ (the actuators move throughout: asserted)."""
    system = SystemDescription(
        {"A": "Actuators", "B": "Actuators"},
        [Connection("Commands.elevator", "A.elevator_cmd"), Connection("A.elevator", "B.elevator_cmd")])
    paths = {"Actuators": fmu_paths["Actuators"]}

    def run(decimation, stops=()):
        return simulate(system, paths, duration=0.137, commands={"elevator": lambda t: 0.02 * (t > 0.01)},
                        decimation=decimation, stop_conditions=list(stops), mode=mode)

    full = run(1)
    assert len(full.time) == 138 and "B.elevator_rate" in full.signals
    assert np.all(np.diff(full.signals["B.elevator_rate"][30:]) != 0)  # moving every step
    kept = [*range(0, 138, 10), 137]
    decimated = run(10)
    assert decimated.stop_reason == "completed" and np.array_equal(decimated.time, full.time[kept])
    for name, values in full.signals.items():
        assert np.array_equal(decimated.signals[name], values[kept]), name
    elevator = full.signals["B.elevator"]
    assert elevator[57] > elevator[56] >= elevator[:56].max()
    threshold = (elevator[56] + elevator[57]) / 2  # first exceeded at step 57, off the grid
    stopped = run(10, [StopCondition("B.elevator", lambda v: v > threshold, "B.elevator high")])
    assert "B.elevator high" in stopped.stop_reason and stopped.steps == 57
    kept = [*range(0, 57, 10), 57]
    assert np.array_equal(stopped.time, full.time[kept])
    for name, values in full.signals.items():
        assert np.array_equal(stopped.signals[name], values[kept]), name


@pytest.mark.parametrize("mode", ["fmi", "monolithic"])
def test_every_recorded_command_is_its_profile_at_the_start_of_the_step(fmu_paths, mode):
    """The master writes a profile that says it is constant once, at t0, and evaluates the others
    every step (a doublet elevator here, the other six channels constant). A sample at t = (k+1) h
    holds the commands the step from t = k h was taken with, the first sample those at t0: so each
    column equals its profile there, bit for bit, whichever way it was written."""
    sc = short("elevator-doublet-turbulence", 2.5)
    assert sc.commands["elevator"].constant is None
    assert all(p.constant is not None for c, p in sc.commands.items() if c != "elevator")
    sc.decimation = 1
    result = fly(sc, fmu_paths, mode)
    step_start = np.concatenate([[0.0], np.arange(len(result.time) - 1) * sc.step])
    for channel, profile in sc.commands.items():
        column = result.signals.get(f"Commands.{channel}")
        if column is None:  # a channel no FMU reads is not on the bus
            continue
        assert np.array_equal(column, [profile(t) for t in step_start]), channel
    assert np.ptp(result.signals["Commands.elevator"]) > 0.03  # the +-1 deg doublet is in the record


def test_importing_the_master_loads_neither_fmpy_nor_scipy():
    """Scenario validation imports the master (its schemes and stop conditions): fmpy is loaded
    only where an FMU is instantiated, scipy only at an actuator's first step."""
    import subprocess
    import sys

    code = ("import sys, f16sim.orchestrator.cosim.master; "
            "print(' '.join(m for m in ('fmpy', 'scipy') if m in sys.modules))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert loaded.stdout.strip() == ""
