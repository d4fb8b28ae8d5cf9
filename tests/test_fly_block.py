"""The master's block loops (fly_block.py, stepper.c's f16sim_fly) against the per-step loop they
replace: the same stop at the same step, the same recorded rows, bit for bit.

Two references, both independent of the block loops:
- `reference_loop`: the master's loop as it was, one Python iteration per step (commands, step,
  record, NaN check, stop predicates, progress), kept here verbatim; the master flown with it and
  with its blocks must give equal RunResults, on every step path (in-process compiled and plain,
  FMI with the C stepper and without), for stops inside a block and at its edges, on recorded and
  unrecorded steps, Python predicates, a failing FMU mid-block.
- toy FMUs made of ctypes callbacks, stepped by f16sim_fly (C) and by the plain fly_block.fly
  (Python) through the same FMI-shaped calls: equal outcome, state and record block, for a NaN, a
  refused call, a stop, an interrupt flag raised mid-block.
"""
from __future__ import annotations

import ctypes
import importlib.util
import math
import time
from pathlib import Path

import numpy as np
import pytest
from f16sim.fmus import kernels, native
from f16sim.orchestrator.cosim import fly_block, master, stepping
from f16sim.orchestrator.cosim.component import StepFailure
from f16sim.orchestrator.cosim.master import Outside, StopCondition, simulate
from f16sim.orchestrator.cosim.system import Connection, SystemDescription
from fmu_harness import built_fmu

CHAIN = SystemDescription(
    {"A": "Actuators", "B": "Actuators"},
    [Connection("Commands.elevator", "A.elevator_cmd"), Connection("A.elevator", "B.elevator_cmd"),
     Connection("Commands.rudder", "A.rudder_cmd")])
H = 1e-3


# -- the reference: the master's per-step loop ----------------------------------------------------
def reference_loop(plan, components, bus, recording):
    """master._loop as it was before blocks: one Python iteration per step."""
    t0, h, n_steps, decimation = plan.start_time, plan.step, plan.n_steps, plan.decimation
    varying_commands = [(i, plan.command_functions[i]) for i in plan.varying_commands]
    checks = plan.checks
    value_at = bus.item if isinstance(bus, np.ndarray) else bus.__getitem__
    step, stepping_path = reference_stepper(plan, components, bus)
    readers = [components[name].read_outputs for name in plan.order]
    stop_on_nan, progress = plan.stop_on_nan, plan.progress
    store = recording.store

    def store_off_grid(t):
        for read_outputs in readers:
            read_outputs()
        store(t, bus)

    store(t0, bus)
    t = t0
    stop_reason, failed = "completed", False
    wall_start = time.perf_counter()
    k = 0
    interrupt = master._CtrlC()
    try:
        for k in range(n_steps):
            if interrupt.pressed:
                raise KeyboardInterrupt
            t = t0 + k * h
            for i, command in varying_commands:
                bus[i] = command(t)
            recorded = (k + 1) % decimation == 0
            step(t, h, recorded)
            t = t0 + (k + 1) * h
            if recorded:
                store(t, bus)
                if stop_on_nan:
                    bad = recording.nan_in_last_row()
                    if len(bad):
                        raise master._Stop(f"NaN in {', '.join(plan.signal_names[j] for j in bad[:5])}",
                                           recorded=True)
            for i, predicate, reason in checks:
                if predicate(value_at(i)):
                    raise master._Stop(reason, recorded=recorded)
            if progress is not None and k % 1000 == 0:
                progress((k + 1) / n_steps)
        if n_steps % decimation:
            store_off_grid(t)
    except master._Stop as stop:
        stop_reason = f"stopped at t = {t:.4f} s: {stop}"
        if not stop.recorded:
            store_off_grid(t)
    except StepFailure as exc:
        stop_reason, failed = f"failed at t = {t:.4f} s: {exc}", True
    except KeyboardInterrupt:
        stop_reason, failed = f"interrupted at t = {t:.4f} s", True
    finally:
        interrupt.restore()
    return master._Outcome(stop_reason, failed, t, k + 1 if not failed else k,
                           time.perf_counter() - wall_start, stepping_path)


def reference_stepper(plan, components, bus):
    """One step of every component, per call: step_all in-process, the C stepper's f16sim_step_all
    or each FMU's calls from Python through FMI."""
    ordered = [components[name] for name in plan.order]
    if all(isinstance(c, master.InProcessComponent) for c in ordered):
        entries = tuple(c.entry for c in ordered)

        def step(t, h, recorded):
            failed = master.step_all(entries, bus.copy() if plan.jacobi else bus, bus, t, h, recorded)
            if failed >= 0:
                ordered[failed].refused()
        return step, "reference"
    if stepping.library()[0].native:
        native_stepper = stepping.SystemStepper([c.calls for c in ordered], bus, plan.jacobi)

        def step(t, h, recorded):
            failed = native_stepper.step_all(native_stepper.address, t, h, recorded)
            if failed >= 0:
                ordered[failed // 3].refused(stepping.CALL_NAMES[failed % 3])
        step.keep = native_stepper
        return step, "reference"

    def step(t, h, recorded):
        source = bus.copy() if plan.jacobi else bus
        for c in ordered:
            (c.advance_recorded if recorded else c.advance)(source, t, h)
    return step, "reference"


def plain_fly_block():
    """fly_block.py as plain Python, also where the kernels compiled it."""
    if not fly_block.COMPILED:
        return fly_block
    spec = importlib.util.spec_from_file_location("f16sim.orchestrator.cosim._plain_fly_block",  # the source beside master.py
                                                  Path(master.__file__).with_name("fly_block.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


PATHS = ["in-process", "in-process plain", "fmi", "fmi without C"]


@pytest.fixture(params=PATHS)
def path(request, monkeypatch):
    """The step path, set up as a machine without a compiler (or with F16SIM_KERNELS=plain) has it."""
    if request.param == "in-process plain" and fly_block.COMPILED:
        monkeypatch.setattr(master, "fly_block", plain_fly_block())
    if request.param == "fmi without C":
        monkeypatch.setattr(stepping, "_LIBRARY", None)
        monkeypatch.setattr(native, "c_compiler", lambda: None)
    return request.param


def flown(path, monkeypatch, duration, stops=(), decimation=1, commands=None, progress=None):
    """(the blocks' RunResult, the reference loop's) of the A -> B actuator chain."""
    commands = {"elevator": lambda t: 0.02 * (t > 0.01), "rudder": lambda t: 0.0, **(commands or {})}
    mode = "monolithic" if path.startswith("in-process") else "fmi"
    paths = {"Actuators": built_fmu("Actuators")} if mode == "fmi" else None

    def run(calls):
        return simulate(CHAIN, paths, duration=duration, commands=commands, decimation=decimation,
                        stop_conditions=list(stops), mode=mode, progress=calls.append if progress else None)

    block_calls, reference_calls = [], []
    blocks = run(block_calls)
    with monkeypatch.context() as m:
        m.setattr(master, "_loop", reference_loop)
        reference = run(reference_calls)
    assert block_calls == reference_calls
    return blocks, reference


def assert_same_run(blocks, reference):
    assert blocks.stop_reason == reference.stop_reason
    assert (blocks.failed, blocks.steps, blocks.stop_time) == (reference.failed, reference.steps, reference.stop_time)
    assert np.array_equal(blocks.time, reference.time)
    assert blocks.signals.keys() == reference.signals.keys()
    for name, values in reference.signals.items():
        assert np.array_equal(blocks.signals[name], values, equal_nan=True), name


def command_step_at(k: int):
    """An elevator command of 0.02 rad from step k on (t0 + k h), 0 before it."""
    t_k = k * H
    return {"elevator": lambda t: 0.02 if t >= t_k else 0.0}


@pytest.mark.parametrize("k_stop, decimation", [
    (57, 10),     # inside the second block, a step not recorded: its sample is taken off the grid
    (59, 10),     # inside a block, a recorded step
    (1000, 7),    # the last step of a block (progress is reported after it), not recorded
    (1001, 1),    # the first step of the next block, recorded
])
def test_a_bound_stops_at_the_step_the_per_step_loop_stops_at(path, monkeypatch, k_stop, decimation):
    """Commands.elevator steps up at step k_stop; its stop check is an Outside bound, checked in
    the block loop. The stop is at k_stop exactly (steps = k_stop + 1) and the record is the
    reference's, the sample off the grid included."""
    stops = [StopCondition("Commands.elevator", Outside(above=0.01), "elevator commanded"),
             StopCondition("B.elevator", Outside(below=-1.0, above=1.0), "never")]
    blocks, reference = flown(path, monkeypatch, 1.2, stops, decimation, command_step_at(k_stop),
                              progress=True)
    assert_same_run(blocks, reference)
    assert blocks.steps == k_stop + 1 and "elevator commanded" in blocks.stop_reason
    assert blocks.time[-1] == (k_stop + 1) * H and len(blocks.time) == (k_stop + 1) // decimation + 1 + (
        (k_stop + 1) % decimation != 0)


def test_a_python_predicate_stops_where_its_bound_does(path, monkeypatch):
    """A stop given as a Python callable (checked every step from Python) and the same test as an
    Outside bound stop at the same step, with the same record; the path says so."""
    elevator_high = [StopCondition("B.elevator", lambda v: v > 0.01, "B.elevator high")]
    bound = [StopCondition("B.elevator", Outside(above=0.01), "B.elevator high")]
    by_python, reference = flown(path, monkeypatch, 1.2, elevator_high, 3)
    assert_same_run(by_python, reference)
    by_bound, _ = flown(path, monkeypatch, 1.2, bound, 3)
    assert_same_run(by_bound, reference)
    assert 20 < by_bound.steps < 1000 and by_python.stepping.endswith(", stop checks in Python every step")
    assert not by_bound.stepping.endswith("every step")


def test_a_completed_run_off_the_decimation_grid_records_the_reference_rows(path, monkeypatch):
    """2345 steps (three blocks and part of a fourth), every 10th recorded, the last off the grid;
    the progress calls are the reference's (asserted in `flown`)."""
    blocks, reference = flown(path, monkeypatch, 2.345, decimation=10, progress=True)
    assert_same_run(blocks, reference)
    assert blocks.stop_reason == "completed" and len(blocks.time) == 236


def test_an_fmu_that_fails_mid_block_ends_the_run_as_the_reference_does(path, monkeypatch):
    """The rudder command turns NaN at step 1300 (inside the third block): the actuators refuse
    it; the run fails at that step keeping every sample before it."""
    blocks, reference = flown(path, monkeypatch, 2.0, decimation=4,
                              commands={"rudder": lambda t: math.nan if t >= 1.3 else 0.0})
    assert_same_run(blocks, reference)
    assert blocks.failed and blocks.stop_reason.startswith("failed at t = 1.3000 s: A: rudder_cmd = nan")


def test_a_nan_output_stops_the_run_where_the_reference_stops(path, monkeypatch):
    """B's actuator facade (in-process) puts out a NaN elevator from t = 0.3 s, an output read by
    no one, so only on recorded steps: the NaN check of the first recorded row after it stops the
    run there (step 304, t = 0.305 s, every 5th step recorded), as the reference does."""
    if not path.startswith("in-process"):
        pytest.skip("the FMUs' outputs cannot be made NaN from outside; the C twin's NaN check is "
                    "test_the_c_block_loop_flies_toy_fmus_as_the_plain_one")
    plain_class = master.facade_class

    def poisoned(model):
        base = plain_class(model)

        class Poisoned(base):
            def do_step(self, current_time, step_size):
                answer = super().do_step(current_time, step_size)
                if current_time >= 0.3 and self.instance_name == "B":
                    self.elevator = math.nan
                return answer
        return Poisoned
    monkeypatch.setattr(master, "facade_class", poisoned)
    blocks, reference = flown(path, monkeypatch, 1.0, decimation=5)
    assert_same_run(blocks, reference)
    assert blocks.stop_reason.startswith("stopped at t = 0.3050 s: NaN in B.elevator")


# -- the C block loop and the plain one on toy FMUs made of callbacks -----------------------------
SET_OR_GET = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.POINTER(ctypes.c_uint), ctypes.c_size_t,
                              ctypes.POINTER(ctypes.c_double))
DO_STEP = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)


class ToyFmu:
    """x' = -x + u, stepped with explicit Euler; outputs x and x^2 (refs 0, 1), one input u. From
    `nan_from` on its x^2 is NaN; from `fail_from` on its call `fail_call` fails (status 3). Each
    call appends to `calls`, so both loops' call sequences can be compared."""

    def __init__(self, name, nan_from=math.inf, fail_from=math.inf, fail_call="", interrupt=None):
        self.name, self.x, self.u, self.t = name, 0.5, 0.0, 0.0
        self.nan_from, self.fail_from, self.fail_call, self.interrupt = nan_from, fail_from, fail_call, interrupt
        self.calls = []

    def status(self, call):
        return 3 if call == self.fail_call and self.t >= self.fail_from else 0

    def set_real(self, refs, n, values):
        self.u = values[0]
        self.calls.append(("set", self.u))
        return self.status("set")

    def do_step(self, t, h):
        self.t = t
        self.x += h * (-self.x + self.u + math.sin(7 * t))
        self.calls.append(("step", t, h))
        if self.interrupt is not None and t >= self.interrupt[0]:
            self.interrupt[1][0] = 1  # what the master's SIGINT handler does
        return self.status("step")

    def get_real(self, refs, n, values):
        out = [self.x, math.nan if self.t >= self.nan_from else self.x * self.x]
        for i in range(n):
            values[i] = out[refs[i]]
        self.calls.append(("get", n))
        return self.status("get")


def toy_system(fmus):
    """Bus: [command, A.x, A.x^2, B.x, B.x^2]; A's input the command, B's input A.x; the x^2 are
    read only on recorded steps. Returns what both loops need, for a fresh pair of arrays."""
    bus = np.zeros(5)
    keep = []
    calls = []
    for k, f in enumerate(fmus):
        functions = (SET_OR_GET(lambda c, r, n, v, f=f: f.set_real(r, n, v)),
                     DO_STEP(lambda c, t, h, no, f=f: f.do_step(t, h)),
                     SET_OR_GET(lambda c, r, n, v, f=f: f.get_real(r, n, v)))
        arrays = (np.zeros(1, dtype=np.uintc), np.array([0 if k == 0 else 1], dtype=np.intp), np.zeros(1),
                  np.array([0, 1], dtype=np.uintc))
        keep += [functions, arrays]
        address = lambda fn: ctypes.cast(fn, ctypes.c_void_p).value  # noqa: E731
        calls.append(stepping.FmuCalls(None, address(functions[0]), address(functions[1]), address(functions[2]),
                                       1, arrays[0].ctypes.data, arrays[1].ctypes.data, arrays[2].ctypes.data,
                                       arrays[3].ctypes.data, 1, 2, 1 + 2 * k))
    return bus, calls, keep


def python_step_all(fmus, source, bus, t, h, recorded):
    """f16sim_step_all's calls on the toy FMUs, from Python: the same order and values."""
    for k, f in enumerate(fmus):
        values = (ctypes.c_double * 2)()
        values[0] = source[0 if k == 0 else 1]
        refs = (ctypes.c_uint * 2)(0, 1)
        if f.set_real(refs, 1, values) > 1:
            return 3 * k
        if f.do_step(t, h) > 1:
            return 3 * k + 1
        n = 2 if recorded else 1
        out = (ctypes.c_double * 2)()
        failed = f.get_real(refs, n, out) > 1
        bus[1 + 2 * k:1 + 2 * k + n] = out[:n]
        if failed:
            return 3 * k + 2
    return -1


def fly_toys(make_fmus, native_loop, n_steps=2500, decimation=3, checks=((3, -1.0, 0.9, 0),), t0=0.25):
    """Fly a toy pair in blocks as the master does; (outcomes, state, record block, calls)."""
    fmus, interrupted = make_fmus()
    bus, calls, keep = toy_system(fmus)
    block = np.full((6, n_steps + 2), -7.0)
    state = np.zeros(3, dtype=np.intp)
    commands = np.zeros((fly_block.BLOCK_STEPS, 1))
    positions = np.array([c[0] for c in checks], dtype=np.intp)
    below, above = np.array([c[1] for c in checks]), np.array([c[2] for c in checks])
    inclusive = np.array([c[3] for c in checks], dtype=np.int8)
    arrays = dict(t0=t0, h=H, decimation=decimation, command_positions=np.array([0], dtype=np.intp),
                  command_values=commands, check_positions=positions, below=below, above=above,
                  inclusive=inclusive, sources=np.arange(5, dtype=np.intp), block=block, state=state,
                  interrupted=interrupted, stop_on_nan=True)
    if native_loop:
        flight = stepping.BlockFlight(stepping.SystemStepper(calls, bus, False), **arrays)
        fly = flight.fly
    else:
        plain = plain_fly_block()

        def fly(first, last):
            return plain.fly(python_step_all, fmus, bus, False, t0, H, first, last, decimation,
                             arrays["command_positions"], commands, positions, below, above, inclusive,
                             arrays["sources"], lambda b: b.take(arrays["sources"]), block, state,
                             interrupted, True)
    outcomes, first = [], 0
    while first < n_steps:
        last = min(n_steps, first + fly_block.BLOCK_STEPS)
        commands[:last - first, 0] = [0.8 * math.cos(t0 + k * H) for k in range(first, last)]
        outcomes.append(fly(first, last))
        if outcomes[-1] != fly_block.DONE:
            break
        first = last
    del keep
    return outcomes, state.copy(), block[:, :state[fly_block.ROWS]].copy(), [f.calls for f in fmus]


def needs_c_stepper():
    if not stepping.library()[0].native:
        pytest.skip(f"no C stepper here: {stepping.library()[0].reason}")


@pytest.mark.parametrize("case, expected", [
    ("completes", [fly_block.DONE] * 3),
    ("stops", [fly_block.DONE, fly_block.STOPPED]),
    ("nan", [fly_block.DONE, fly_block.NAN]),
    ("fails in do_step", [fly_block.DONE, fly_block.DONE, fly_block.FAILED]),
    ("fails in get", [fly_block.FAILED]),
    ("interrupted", [fly_block.DONE, fly_block.INTERRUPTED]),
])
def test_the_c_block_loop_flies_toy_fmus_as_the_plain_one(case, expected):
    """The same outcomes per block, the same state (the step each block ended at, the samples, the
    detail: the failed call's code or the check's index), every recorded sample equal bit for bit
    (NaN included), and the same calls with the same arguments in the same order."""
    needs_c_stepper()
    if kernels.requested() == kernels.PLAIN:
        pytest.skip("F16SIM_KERNELS=plain: no C stepper")

    def make():
        flag = np.zeros(1, dtype=np.intc)
        a, b = {"completes": (ToyFmu("A"), ToyFmu("B", fail_from=9.0, fail_call="step")),
                "stops": (ToyFmu("A"), ToyFmu("B")),
                "nan": (ToyFmu("A"), ToyFmu("B", nan_from=1.7504)),
                "fails in do_step": (ToyFmu("A"), ToyFmu("B", fail_from=2.3, fail_call="step")),
                "fails in get": (ToyFmu("A", fail_from=0.4, fail_call="get"), ToyFmu("B")),
                "interrupted": (ToyFmu("A", interrupt=(1.5, flag)), ToyFmu("B"))}[case]
        return (a, b), flag

    checks = ((3, -1.0, 0.63, 0),) if case == "stops" else ((3, -1.0, 0.9, 1), (4, -1.0, 5.0, 0))
    c_run, python_run = (fly_toys(make, native_loop, checks=checks) for native_loop in (True, False))
    assert c_run[0] == python_run[0] == expected
    assert np.array_equal(c_run[1], python_run[1])
    assert c_run[2].tobytes() == python_run[2].tobytes()  # every bit, NaN's too
    assert c_run[3] == python_run[3]
    step, rows, detail = c_run[1]
    samples = c_run[2]
    assert np.array_equal(samples[0], 0.25 + np.arange(1, rows + 1) * 3 * H)  # recorded every 3rd step
    if case == "nan":
        assert math.isnan(samples[5, -1]) and not np.isnan(samples[:, :-1]).any()
        assert 0.25 + (step + 1) * H >= 1.7504 and (step + 1) % 3 == 0
    if case.startswith("fails"):
        assert detail == {"fails in do_step": 3 + 1, "fails in get": 2}[case]
    if case == "stops":
        assert detail == 0 and c_run[3][1][-1][0] == "get"  # B stepped and read at the stop
    if case == "interrupted":
        assert step == 1251  # A raised the flag in step 1250 (t = 1.5 s); the loop saw it before step 1251


# -- a block's commands ----------------------------------------------------------------------------
def test_a_profiles_vector_form_gives_its_value_at_every_time_bit_for_bit(tmp_path):
    """The master evaluates a block's commands by a profile's vector form where it has one: each
    value must be the scalar profile's at t0 + k h, bit for bit, at the edges of every segment too
    (times on the 1 ms grid that land exactly on a start or an edge), and for a table both ways
    numpy interpolates (fewer knots than times, and more)."""
    from f16sim.orchestrator.scenario.profiles import build_profile

    rng = np.random.default_rng(3)
    knots = np.cumsum(rng.uniform(1e-4, 3e-3, 4000))  # more knots than a block has times
    rows = (f"{float(t)!r},{float(v)!r}\n" for t, v in zip(knots, rng.normal(size=4000)))
    (tmp_path / "dense.csv").write_text("".join(rows))
    (tmp_path / "coarse.csv").write_text("time,value\n0,0\n0.3,1.7\n1.1,-0.4\n2.05,3.3\n")
    specs = [("elevator_deg", {"type": "doublet", "start": 1.0, "width": 0.3, "amplitude": 2.0}),
             ("elevator_deg", {"type": "3-2-1-1", "start": 0.5, "width": 0.1, "amplitude": 1.5, "offset": -2.1}),
             ("aileron_deg", {"type": "pulse", "start": 0.7, "width": 0.001, "amplitude": 1.5}),
             ("thrust_kN", {"type": "step", "start": 0.25, "amplitude": 3.0}),
             ("rudder_deg", {"type": "table", "file": "coarse.csv", "offset": 0.3}),
             ("rudder_deg", {"type": "table", "file": "dense.csv"})]
    for t0 in (0.0, 0.25):
        for first, last in ((0, 1), (1, 1001), (1001, 2001), (2001, 4400)):
            times = t0 + np.arange(first, last) * H
            for key, spec in specs:
                profile = build_profile(key, spec, tmp_path, 0.1)
                scalar = [profile(t0 + k * H) for k in range(first, last)]
                assert profile.vector(times).tobytes() == np.array(scalar).tobytes(), (spec, first)
    # sine and chirp have none: numpy's sine may differ from the C library's in the last bit
    for spec in ({"type": "sine", "amplitude": 1.0, "frequency": 2.0},
                 {"type": "chirp", "amplitude": 1.0, "f0": 0.1, "f1": 2.0, "duration": 5.0}):
        assert build_profile("elevator_deg", spec, tmp_path).vector is None
