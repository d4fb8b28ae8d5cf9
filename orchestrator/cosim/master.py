"""The co-simulation master: steps the components of a SystemDescription at a fixed step.

Two ways to run the same components, in the same order, with the same inputs, one step path each:
- `fmi`:         each FMU instantiated through fmpy (fmi_component.py); a step of all of them is one
                 call of the C stepper (stepping.py), which makes their fmi2SetReal, fmi2DoStep and
                 fmi2GetReal on whole vectors (every array built once); where it cannot be had
                 (no C compiler, F16SIM_KERNELS=plain) the same calls are made from Python;
- `monolithic`:  each FMU's facade class instantiated in this process and called directly,
                 without the FMI binary and ctypes, all of them stepped by one call of
                 in_process_stepping.step_all (compiled where the kernels are): the same Python
                 code, so the results are bit-identical, and the baseline for the FMI overhead.

Coupling (documented in docs/master.md):
- gauss-seidel (default): components step in system order; an input whose source comes earlier
  in the order sees that source's output at t + h (already stepped), one whose source comes later
  sees it at t.
- jacobi: every input sees its source's output at t.
Commands are evaluated at t and, like every input, held constant over [t, t + h].

A run: `RunPlan.of` (order, bus and record layout, stop checks), `_initialize` (loops closed by
one extra sweep), `_loop` (the steps, flown in blocks by compiled code: fly_block.py, stepper.c's
f16sim_fly; docs/master.md, "Blocks of steps"), `_result` (the RunResult).
"""
from __future__ import annotations

import math
import signal
import threading
import time
from dataclasses import dataclass, field
from operator import attrgetter
from pathlib import Path
from typing import Callable, NoReturn

import numpy as np

from ...fmus.common.steps import COMMUNICATION_STEP
from ...fmus.registry import facade_class
from . import fly_block, in_process_stepping  # compiled where the kernels are (this package's __init__)
from .budget import check_memory, record_need, record_rows
from .component import Bus, Component, StepFailure, Wiring
from .fmi_component import FmiComponent
from .stepping import fmi_flight
from .system import COMMANDS, BindingError, Connection, SystemDescription, bound_parameters

SCHEMES = ("gauss-seidel", "jacobi")
step_all = in_process_stepping.step_all
IN_PROCESS_STEPPING = ("Python step loop" if in_process_stepping.__file__.endswith(".py")
                       else "compiled step loop")
PROGRESS_STEPS = fly_block.BLOCK_STEPS  # progress is reported after every step k with k % 1000 == 0


# -- the in-process component (the FMI one: fmi_component.py) --------------------------------------
class InProcessComponent:
    """The FMU's facade class called directly in this process (no FMI binary, no ctypes). The
    inputs are set and the outputs read as the f16sim export library does for an FMI call
    (fmus/export): in the slots of the facade's values block (fmus/common/exchange.py), copied
    from and to the bus, a float64 array as through FMI (in_process_stepping.step_all)."""


    def __init__(self, name: str, model: str):
        self.name = name
        self._facade = facade_class(model)
        self.slave = self._facade(instance_name=name, resources=None)
        self.variables = {v.name: v for v in self.slave.vars.values()}
        self._binding = None

    def real_outputs(self) -> list[str]:
        return facade_real_outputs(self.variables)

    def unit_of(self, variable: str) -> str:
        return (self.slave.unit_of(variable) or "") if variable in self.variables else ""

    def parameter_values(self) -> dict:
        """Parameter name -> the value the facade holds (after initialisation: the value it
        received or its own default)."""
        return {v.name: getattr(self.slave, v.name) for v in self.variables.values()
                if v.causality.name == "parameter"}

    def reset(self) -> None:
        """As fmi2Reset in pythonfmu: a new facade object, bound as the old one was."""
        self.slave = self._facade(instance_name=self.name, resources=None)
        if self._binding is not None:
            self.bind(*self._binding)

    def initialize(self, parameters: dict, inputs: dict, start_time: float) -> None:
        s = self.slave
        s.setup_experiment(start_time, None, None)
        s.enter_initialization_mode()
        for name, value in {**parameters, **inputs}.items():
            ref = [self.variables[name].value_reference]
            kind = type(self.variables[name]).__name__
            {"Real": s.set_real, "Integer": s.set_integer, "Boolean": s.set_boolean,
             "String": s.set_string}[kind](ref, [value])
        s.exit_initialization_mode()
        self._raise_logged_error()

    def _raise_logged_error(self) -> None:
        errors = [m.msg for m in self.slave.log_queue if int(m.status) >= 3]
        self.slave.log_queue.clear()
        if errors:
            raise StepFailure(self.name, errors[-1])

    def bind(self, wiring: Wiring, bus: np.ndarray) -> None:
        self._binding = (wiring, bus)
        s = self.slave
        first, slots = wiring.live_first, s._slots
        live = (tuple(slots[n] for n in wiring.live), tuple(range(first, first + len(wiring.live))))
        outputs = (tuple(slots[n] for n in wiring.outputs), tuple(range(first, first + len(wiring.outputs))))
        # What in_process_stepping.step_all needs of this component (its docstring).
        self.entry = (s, in_process_stepping.block_view(s._values), s.log_queue, tuple(slots[n] for n in wiring.inputs),
                      tuple(wiring.sources.tolist()), live, outputs)
        read_all = _getter(attrgetter, wiring.outputs)
        all_span = slice(wiring.live_first, wiring.live_first + len(wiring.outputs))

        def read_outputs() -> None:
            if read_all is not None:
                bus[all_span] = read_all(s)

        self.read_outputs = read_outputs

    def refused(self) -> NoReturn:
        """The facade refused a step: its logged error as a StepFailure."""
        self._raise_logged_error()
        raise StepFailure(self.name, "step refused")

    def close(self) -> None:
        pass


def facade_real_outputs(variables: dict) -> list[str]:
    """The Real outputs among a facade's variables (name -> pythonfmu variable), in their order."""
    return [n for n, v in variables.items() if v.causality.name == "output" and type(v).__name__ == "Real"]


def commands_read(system: SystemDescription) -> tuple[str, ...]:
    """The commands the system reads ("Commands.<name>" connections), sorted: the first positions
    of the bus and of a recorded sample."""
    return tuple(sorted({c.source_variable for c in system.connections if c.source_component == COMMANDS}))


def _getter(kind, keys):
    """itemgetter or attrgetter of `keys` that returns a tuple for one key too; None for none."""
    if not keys:
        return None
    if len(keys) == 1:
        single = kind(keys[0])
        return lambda source: (single(source),)
    return kind(*keys)


# -- the run ---------------------------------------------------------------------------------------
@dataclass
class RunResult:
    time: np.ndarray
    signals: dict[str, np.ndarray]  # "Component.variable" -> samples
    units: dict[str, str]
    stop_reason: str  # "completed" or why it stopped
    stop_time: float
    failed: bool
    wall_time: float
    steps: int
    # Per component, every parameter value it holds after initialisation: its own default, or the
    # value the system description, the caller or a binding gave it (orchestrator/cosim/system.py),
    # read back from the component. run.json.
    parameters: dict[str, dict] = field(default_factory=dict)
    stepping: str = ""  # the step path the run took, in words (master._stepper)

    @property
    def real_time_factor(self) -> float:
        return (self.stop_time - float(self.time[0]) if len(self.time) else 0.0) / max(self.wall_time, 1e-12)


@dataclass(frozen=True)
class Outside:
    """The stop test "value below `below` or above `above`" (or equal to either, `inclusive`): a
    predicate the master's compiled block loops check without calling Python (fly_block.py). A
    NaN is neither below nor above anything."""

    below: float = -math.inf
    above: float = math.inf
    inclusive: bool = False

    def __call__(self, value: float) -> bool:
        if self.inclusive:
            return value <= self.below or value >= self.above
        return value < self.below or value > self.above


@dataclass(frozen=True)
class StopCondition:
    """Stop the run when `predicate(value)` holds for the output `signal` ("Component.variable").
    An `Outside` predicate is checked inside the block loop; any other callable is called from
    Python after every step (the run then flies one step per block)."""

    signal: str
    predicate: Callable[[float], bool]
    reason: str  # e.g. "altitude below 0 m (ground crossing)"


def simulate(system: SystemDescription, fmu_paths: dict[str, Path] | None, *,
             duration: float, step: float = COMMUNICATION_STEP, start_time: float = 0.0,
             commands: dict[str, Callable[[float], float]] | None = None,
             parameters: dict[str, dict] | None = None,
             record: dict[str, list[str]] | None = None, decimation: int = 1,
             stop_conditions: list[StopCondition] = (), stop_on_nan: bool = True,
             mode: str = "fmi", scheme: str = "gauss-seidel",
             progress: Callable[[float], None] | None = None,
             instances: dict[str, FmiComponent] | None = None,
             consistent_initialization: bool = True) -> RunResult:
    """Run `system` for `duration` s at `step` s.

    fmu_paths: model name -> .fmu (mode "fmi"); ignored in mode "monolithic".
    commands: command name -> function of t (SI); a connection "Commands.<name>" feeds it.
    parameters: per component, extra parameter values (over the system description's); the
    system's parameter bindings are applied on top (system.bound_parameters; a contradicting or
    refused value raises StepFailure naming the component). RunResult.parameters records every
    parameter value each component received.
    record: per component, the outputs to record (default: every Real output).
    stop_conditions: checked after every step; stop_on_nan: stop when a recorded value is NaN.
    A failure part-way returns what was recorded, with the reason and the time.
    instances: component name -> an FmiComponent already instantiated (mode "fmi"; fmu_paths is
    then not used): each is reset (fmi2Reset) before the run and left open afterwards, so that
    many runs reuse one instantiation (a Monte Carlo campaign, orchestrator/campaign/). A reused
    instance gives the same run as a fresh one, bit for bit (tests/test_campaign.py).
    consistent_initialization: initialise every component with the initial outputs of its sources,
    loops included (docs/master.md, "Initialisation"); False: in order only, a component whose
    source comes later keeps its input start values (as fmpy's SSP master does; for comparisons).
    RunResult.stepping says which step path the run took (docs/master.md, "Stepping").
    """
    if scheme not in SCHEMES:
        raise ValueError(f"scheme = {scheme!r}: expected one of {SCHEMES}")
    if mode not in ("fmi", "monolithic"):
        raise ValueError(f"mode = {mode!r}: expected 'fmi' or 'monolithic'")
    commands = commands or {}
    n_steps = int(round(duration / step))
    if not math.isclose(n_steps * step, duration, rel_tol=1e-9):
        raise ValueError(f"duration = {duration} s is not a whole number of steps of {step} s")
    reused = instances is not None
    if reused:
        missing = sorted(set(system.components) - set(instances))
        if mode != "fmi" or missing:
            raise ValueError(f"instances: expected an FmiComponent for every component in mode 'fmi'; "
                             f"mode = {mode!r}, missing: {', '.join(missing) or 'none'}")
    try:
        given = bound_parameters(system, parameters)
    except BindingError as exc:
        raise StepFailure(exc.component, str(exc)) from exc
    components: dict[str, Component] = {}
    try:
        for name, model in system.components.items():
            if reused:
                components[name] = instances[name]
                components[name].reset()
            else:
                components[name] = (FmiComponent(name, fmu_paths[model]) if mode == "fmi"
                                     else InProcessComponent(name, model))
        plan = RunPlan.of(system, components, commands, record, stop_conditions, n_steps=n_steps,
                          step=step, start_time=start_time, decimation=decimation,
                          stop_on_nan=stop_on_nan, jacobi=scheme == "jacobi", progress=progress)
        bus, recording = plan.bind(components)
        received = _initialize(plan, components, bus, given, consistent_initialization)
        outcome = _loop(plan, components, bus, recording)
        return _result(plan, components, recording, outcome, received)
    finally:
        if not reused:  # reused instances belong to the caller
            for c in components.values():
                c.close()


@dataclass(frozen=True)
class RunPlan:
    """Everything a run needs that is known before any component is initialised: the order, the
    commands, each component's wiring on the bus and in the record block, the signals recorded and
    the stop checks."""

    order: tuple[str, ...]
    connections: dict[str, tuple[Connection, ...]]  # component -> the connections into it
    command_names: tuple[str, ...]
    command_functions: tuple[Callable[[float], float], ...]
    varying_commands: tuple[int, ...]  # the commands (bus positions) not constant: set every step
    command_vectors: tuple  # per varying command, its profile of a time array (numpy), or None
    wiring: dict[str, Wiring]
    bus_position: dict[tuple[str, str], int]  # (component or Commands, output) -> bus position
    signal_names: tuple[str, ...]  # the record block's columns
    record_sources: np.ndarray  # the bus position of each column (intp)
    checks: tuple[tuple[int, Callable[[float], bool], str], ...]  # (bus position, predicate, reason)
    n_steps: int
    step: float
    start_time: float
    decimation: int
    stop_on_nan: bool
    jacobi: bool  # every input sees its source at t (else Gauss-Seidel)
    progress: Callable[[float], None] | None

    @classmethod
    def of(cls, system: SystemDescription, components: dict[str, Component], commands: dict,
           record: dict[str, list[str]] | None, stop_conditions, **settings) -> "RunPlan":
        order = tuple(system.order)
        command_names = commands_read(system)
        missing = [n for n in command_names if n not in commands]
        if missing:
            raise ValueError(f"no command profile for {', '.join(missing)}")
        watched = [tuple(s.signal.split(".", 1)) for s in stop_conditions]
        # Live outputs: what others read, what stop conditions watch; read every step.
        live = {name: list(dict.fromkeys([c.source_variable for c in system.connections
                                          if c.source_component == name]
                                         + [v for comp, v in watched if comp == name]))
                for name in order}
        recorded = {name: list(record.get(name, []) if record else components[name].real_outputs())
                    for name in order}
        outputs = {name: list(dict.fromkeys(live[name] + recorded[name])) for name in order}
        position = {(COMMANDS, n): i for i, n in enumerate(command_names)}
        live_first, record_first = {}, {}
        bus_end = column = len(command_names)
        for name in order:
            live_first[name], record_first[name] = bus_end, column
            position.update({(name, v): bus_end + i for i, v in enumerate(outputs[name])})
            bus_end += len(outputs[name])
            column += len(recorded[name])
        connections = {name: tuple(system.inputs_of(name)) for name in order}
        wiring = {name: Wiring(
            inputs=tuple(c.target_variable for c in connections[name]),
            sources=np.array([position[(c.source_component, c.source_variable)]
                              for c in connections[name]], dtype=np.intp),
            live=tuple(live[name]), live_first=live_first[name],
            recorded=tuple(recorded[name]), record_first=record_first[name],
            outputs=tuple(outputs[name])) for name in order}
        signal_names = tuple([f"{COMMANDS}.{n}" for n in command_names]
                             + [f"{name}.{v}" for name in order for v in recorded[name]])
        record_sources = np.array([position[(COMMANDS, n)] for n in command_names]
                                  + [position[(name, v)] for name in order for v in recorded[name]],
                                  dtype=np.intp)
        checks = tuple((position[w], s.predicate, s.reason) for w, s in zip(watched, stop_conditions))
        functions = tuple(getattr(commands[n], "function", commands[n]) for n in command_names)
        # A profile that says it is constant (scenario/profiles.py) is written once, at t0.
        varying = tuple(i for i, n in enumerate(command_names)
                        if getattr(commands[n], "constant", None) is None)
        # A profile that gives its values at many times at once (scenario/profiles.py), each
        # bit-identical to its value at one time, is evaluated for a whole block in one call.
        vectors = tuple(getattr(commands[command_names[i]], "vector", None) for i in varying)
        return cls(order, connections, command_names, functions, varying, vectors, wiring, position,
                   signal_names, record_sources, checks, **settings)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
        """The stop checks as the block loops' data (bus positions, below, above, inclusive), or
        None when one of them is a Python predicate (not an Outside)."""
        if not all(isinstance(p, Outside) for _, p, _ in self.checks):
            return None
        return (np.array([i for i, _, _ in self.checks], dtype=np.intp),
                np.array([p.below for _, p, _ in self.checks], dtype=float),
                np.array([p.above for _, p, _ in self.checks], dtype=float),
                np.array([p.inclusive for _, p, _ in self.checks], dtype=np.int8))

    @property
    def bus_size(self) -> int:
        return len(self.command_names) + sum(len(w.outputs) for w in self.wiring.values())

    def bind(self, components: dict[str, Component]) -> tuple[Bus, "_Recording"]:
        """The bus and the record block, allocated once, and every component bound to them."""
        rows, columns = record_rows(self.n_steps, self.decimation), len(self.record_sources)
        check_memory(f"recording {rows} samples of {columns} signals", record_need(columns).of(rows),
                     "record every n-th step (decimation) or fewer signals")
        bus = np.zeros(self.bus_size)
        recording = _Recording(rows, self.record_sources)
        for name in self.order:
            components[name].bind(self.wiring[name], bus)
        return bus, recording


class _Recording:
    """The record block, allocated once for the whole run: one row per signal, and the time row
    (budget.record_need), so that each signal is one contiguous array, given to the RunResult
    without a copy. Sample n is column n, written from the bus by the block loops (fly_block.py,
    stepper.c's f16sim_fly) or here (`store`: the first sample and one off the grid);
    `state[fly_block.ROWS]` counts the samples, shared with the block loops."""

    def __init__(self, n_rows: int, sources: np.ndarray):
        # np.empty: the memory of rows never written (a run that stops early) is never touched.
        self.block = np.empty((len(sources) + 1, n_rows))  # row 0: time
        self.state = np.zeros(3, dtype=np.intp)  # fly_block.STEP, ROWS, DETAIL
        self.sources = sources
        # np.take: the bus, or the in-process view of it (in_process_stepping.block_view)
        self.gather = (lambda bus: np.take(bus, sources)) if len(sources) else None

    @property
    def rows(self) -> int:
        return int(self.state[fly_block.ROWS])

    def store(self, t: float, bus: Bus) -> None:
        row = self.rows
        self.block[0, row] = t
        if self.gather is not None:
            self.block[1:, row] = self.gather(bus)
        self.state[fly_block.ROWS] = row + 1

    def nan_in_last_row(self) -> np.ndarray:
        return np.flatnonzero(np.isnan(self.block[1:, self.rows - 1]))

    def finished(self) -> tuple[np.ndarray, np.ndarray]:
        """(times, signals as rows): every sample stored, views of the block."""
        return self.block[0, :self.rows], self.block[1:, :self.rows]


def _initialize(plan: RunPlan, components: dict[str, Component], bus: Bus,
                parameters: dict[str, dict], consistent: bool) -> dict[str, dict]:
    """Initialise every component; return the parameter values each then holds.

    The commands at t0, then each component in order with the initial outputs of the components
    before it; an input whose source comes later (the airframe -> environment loop) keeps its
    start value in this first pass. To close the loops, one more sweep in order resets and
    initialises again every component whose initial inputs now differ (the F-16: environment,
    airframe and sensors; a controller, and the actuators it drives). One sweep, not a fixed
    point: the environment's turbulence state depends on the airspeed it is given, and the
    airframe's air-relative airspeed on the turbulence, so a fixed point would be reached only to
    round-off, after a number of sweeps that depends on the whole system.
    """
    t0 = plan.start_time
    bus[:len(plan.command_names)] = [f(t0) for f in plan.command_functions]
    known = {COMMANDS}  # components whose outputs are on the bus
    used: dict[str, dict] = {}  # component -> the inputs it was initialised with

    def current_inputs(name: str) -> dict:
        return {c.target_variable: float(bus[plan.bus_position[(c.source_component, c.source_variable)]])
                for c in plan.connections[name] if c.source_component in known}

    def initialize(name: str) -> None:
        used[name] = current_inputs(name)
        components[name].initialize(parameters[name], used[name], t0)
        components[name].read_outputs()
        known.add(name)

    for name in plan.order:
        initialize(name)
    for name in plan.order if consistent else ():
        if current_inputs(name) != used[name]:
            components[name].reset()
            initialize(name)
    return {name: components[name].parameter_values() for name in plan.order}


@dataclass(frozen=True)
class _Outcome:
    stop_reason: str
    failed: bool
    stop_time: float
    steps: int
    wall_time: float
    stepping: str  # the path the steps took, in words (_stepper)


def _loop(plan: RunPlan, components: dict[str, Component], bus: Bus,
          recording: _Recording) -> _Outcome:
    """Step from the initial state to the end or to a stop; every recorded row is kept.

    The steps are flown in blocks (fly_block.py): the varying commands of a block evaluated first,
    then its steps without a return to Python unless one stops, fails or is interrupted. A block
    ends after every step k with k % PROGRESS_STEPS == 0, where progress is reported. With a stop
    check that is a Python predicate, every block is one step and the checks are made here."""
    t0, h, n_steps, decimation = plan.start_time, plan.step, plan.n_steps, plan.decimation
    bounds = plan.bounds
    python_checks = plan.checks if bounds is None else ()
    block_steps = 1 if python_checks else PROGRESS_STEPS
    commands = np.zeros((block_steps, len(plan.varying_commands)))
    interrupted = np.zeros(1, dtype=np.intc)  # set by the SIGINT handler (_CtrlC), read every step
    # Bound after initialisation (an in-process component re-binds when it is reset).
    fly, refuse, stepping = _flight(plan, components, bus, recording, commands, interrupted,
                                    bounds if bounds is not None else _NO_CHECKS)
    if python_checks:
        stepping += ", stop checks in Python every step"
    readers = [components[name].read_outputs for name in plan.order]
    value_at = bus.item
    progress, state = plan.progress, recording.state
    fill = _command_filler(plan, commands)

    def store_off_grid(t: float) -> None:
        """A sample after a step not recorded: the outputs only recorded are read first."""
        for read_outputs in readers:
            read_outputs()
        recording.store(t, bus)

    recording.store(t0, bus)
    t = t0
    stop_reason, failed = "completed", False
    wall_start = time.perf_counter()
    k = 0
    interrupt = _CtrlC(interrupted)
    try:
        first = 0
        while first < n_steps:
            # the next block ends after the next step k with k % PROGRESS_STEPS == 0
            last = min(n_steps, first + 1 if python_checks else first - (first - 1) % block_steps + block_steps)
            fill(first, last)
            try:
                outcome = fly(first, last)
            except BaseException:  # raised inside a step: the run was at step state[STEP]
                k = int(state[fly_block.STEP])
                t = t0 + k * h
                raise
            k = int(state[fly_block.STEP])
            if outcome == fly_block.DONE:
                k = last - 1
                t = t0 + last * h
            elif outcome == fly_block.INTERRUPTED:
                t = t0 + k * h if k else t0
                raise KeyboardInterrupt
            elif outcome == fly_block.FAILED:
                t = t0 + k * h
                refuse(int(state[fly_block.DETAIL]))  # raises the component's StepFailure
            else:
                t = t0 + (k + 1) * h
                if outcome == fly_block.NAN:
                    bad = recording.nan_in_last_row()
                    raise _Stop(f"NaN in {', '.join(plan.signal_names[j] for j in bad[:5])}", recorded=True)
                raise _Stop(plan.checks[int(state[fly_block.DETAIL])][2], recorded=(k + 1) % decimation == 0)
            for i, predicate, reason in python_checks:
                if predicate(value_at(i)):
                    raise _Stop(reason, recorded=(k + 1) % decimation == 0)
            if progress is not None and k % PROGRESS_STEPS == 0:
                progress((k + 1) / n_steps)
            first = last
        if n_steps % decimation:
            store_off_grid(t)
    except _Stop as stop:
        stop_reason = f"stopped at t = {t:.4f} s: {stop}"
        if not stop.recorded:  # keep the sample that triggered the stop
            store_off_grid(t)
    except StepFailure as exc:
        stop_reason, failed = f"failed at t = {t:.4f} s: {exc}", True
    except KeyboardInterrupt:
        stop_reason, failed = f"interrupted at t = {t:.4f} s", True
    finally:
        interrupt.restore()
    return _Outcome(stop_reason, failed, t, k + 1 if not failed else k, time.perf_counter() - wall_start,
                    stepping)


_NO_CHECKS = (np.zeros(0, dtype=np.intp), np.zeros(0), np.zeros(0), np.zeros(0, dtype=np.int8))


def _command_filler(plan: RunPlan, values: np.ndarray) -> Callable[[int, int], None]:
    """fill(first, last): row k - first of `values` set to the varying commands of step k, each
    its profile at t0 + k h (the expression every step's time is), for k in first .. last - 1."""
    t0, h = plan.start_time, plan.step
    columns = [(c, plan.command_functions[i], vector)
               for c, (i, vector) in enumerate(zip(plan.varying_commands, plan.command_vectors))]

    def fill(first: int, last: int) -> None:
        n = last - first
        times = None
        for c, function, vector in columns:
            if vector is not None and n > 1:  # (numpy's overhead exceeds one call's)
                if times is None:
                    times = t0 + np.arange(first, last) * h
                values[:n, c] = vector(times)
            else:
                values[:n, c] = [function(t0 + k * h) for k in range(first, last)]
    return fill


def _flight(plan: RunPlan, components: dict[str, Component], bus: Bus, recording: _Recording,
            commands: np.ndarray, interrupted: np.ndarray, checks: tuple):
    """(fly(first, last) -> outcome, refuse(detail), the path in words): the steps of a block
    flown and checked as fly_block.py says. In-process: fly_block.fly (compiled with the kernels)
    calling in_process_stepping.step_all for all facades. FMUs through FMI: stepping.py's path,
    stepper.c's f16sim_fly, or without it fly_block.fly making each FMU's calls from Python.
    refuse(detail) raises the failed component's StepFailure."""
    ordered = [components[name] for name in plan.order]
    positions, below, above, inclusive = checks
    block = dict(t0=plan.start_time, h=plan.step, decimation=plan.decimation,
                 command_positions=np.array(plan.varying_commands, dtype=np.intp), command_values=commands,
                 check_positions=positions, below=below, above=above, inclusive=inclusive,
                 sources=plan.record_sources, block=recording.block, state=recording.state,
                 interrupted=interrupted, stop_on_nan=plan.stop_on_nan)
    if not all(isinstance(c, InProcessComponent) for c in ordered):
        return fmi_flight(ordered, bus, plan.jacobi, fly_block.fly, **block)
    b = block
    bus_view = in_process_stepping.block_view(bus)  # made once per run (in_process_stepping.py)
    fixed = (step_all, tuple(c.entry for c in ordered), bus_view, plan.jacobi, b["t0"], b["h"])
    rest = (b["decimation"], b["command_positions"], commands, positions, below, above, inclusive,
            b["sources"], recording.gather, recording.block, recording.state, interrupted, b["stop_on_nan"])
    fly_steps = fly_block.fly

    def fly(first: int, last: int) -> int:
        return fly_steps(*fixed, first, last, *rest)

    def refuse(detail: int) -> None:
        ordered[detail].refused()
    return fly, refuse, f"in-process, {IN_PROCESS_STEPPING}"


def _result(plan: RunPlan, components: dict[str, Component], recording: _Recording,
            outcome: _Outcome, received: dict[str, dict]) -> RunResult:
    times, signals = recording.finished()
    units = {}
    for name in plan.signal_names:
        component, variable = name.split(".", 1)
        units[name] = components[component].unit_of(variable) if component in components else ""
    return RunResult(times, dict(zip(plan.signal_names, signals)),
                     units, outcome.stop_reason, outcome.stop_time, outcome.failed, outcome.wall_time,
                     outcome.steps, received, outcome.stepping)



class _CtrlC:
    """Ctrl-C during the stepping loop, taken between steps, never inside an FMU's code.

    Python raises KeyboardInterrupt wherever the main thread is when SIGINT arrives: in an FMU
    instance, that is inside its Python code, called from its native library, which then fails the
    FMI call mid-step. This handler only notes the signal, also in `flag`, which the block loops
    read before every step (fly_block.py; Python runs the handler inside a Python FMU's step, or
    at the latest when the block returns); the loop stops at the next step boundary with every
    component whole, and the run ends "interrupted" like any other stop, keeping what it
    recorded. Installed only in the main thread (signal handlers cannot be set elsewhere, e.g. in a
    Dask worker's task thread); a second Ctrl-C raises KeyboardInterrupt at once, as usual.
    """

    def __init__(self, flag: np.ndarray | None = None):
        self.pressed = False
        # the block loops' view of `pressed` (fly_block.py): one C int
        self._flag = np.zeros(1, dtype=np.intc) if flag is None else flag
        self._installed = threading.current_thread() is threading.main_thread()
        if self._installed:
            self._previous = signal.signal(signal.SIGINT, self._note)

    def _note(self, signum, frame):
        if self.pressed:
            raise KeyboardInterrupt
        self.pressed = True
        self._flag[0] = 1

    def restore(self) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False


class _Stop(Exception):
    def __init__(self, reason: str, recorded: bool):
        super().__init__(reason)
        self.recorded = recorded
