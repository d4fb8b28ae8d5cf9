"""The co-simulation master: steps the components of a SystemDescription at a fixed step.

Two ways to run the same components, in the same order, with the same inputs:
- `fmi`:         each FMU through fmpy's low-level FMI calls (ctypes arrays built once);
- `monolithic`:  each FMU's facade class instantiated in this process and called directly,
                 without the FMI binary and ctypes: the same Python code, so the results are
                 bit-identical, and the baseline for the FMI overhead.

Coupling (documented in docs/master.md):
- gauss-seidel (default): components step in system order; an input whose source comes earlier
  in the order sees that source's output at t + h (already stepped), one whose source comes later
  sees it at t.
- jacobi: every input sees its source's output at t.
Commands are evaluated at t and, like every input, held constant over [t, t + h].
"""
from __future__ import annotations

import ctypes
import importlib
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from operator import itemgetter
from pathlib import Path
from typing import Callable

import numpy as np

from ...fmus.build import FMU_FOLDERS
from .system import COMMANDS, BindingError, SystemDescription, bound_parameters

SCHEMES = ("gauss-seidel", "jacobi")
WARNING = 1  # fmi2Warning: a status above it is a failure


class StepFailure(RuntimeError):
    """A component refused a step; carries its name and its own error messages."""

    def __init__(self, component: str, message: str):
        super().__init__(f"{component}: {message}")
        self.component = component


# -- one component, two bindings ---------------------------------------------------------------
class FmiComponent:
    """An FMU through fmpy's raw FMI functions, with value-reference arrays built once."""

    def __init__(self, name: str, fmu_path: Path):
        # fmpy is imported with the first FMU, not with this module: a scenario's validation reads
        # SCHEMES and StopCondition here and loads no FMU (tests/test_profiles_and_scenarios.py).
        from .fmu_instance import FmuInstance

        self.name = name
        self.instance = FmuInstance(fmu_path, instance_name=name)
        self.variables = self.instance.variables

    def parameter_values(self) -> dict:
        """Parameter name -> the value the FMU holds (read through fmi2Get*: after initialisation,
        the value it received or its own default, bit for bit)."""
        names = [v.name for v in self.variables.values() if v.causality == "parameter"]
        convert = {"Real": float, "Integer": int, "Boolean": bool,
                   "String": lambda b: b.decode() if isinstance(b, bytes) else str(b)}
        return {name: convert[self.variables[name].type](value)
                for name, value in zip(names, self.instance.get(*names))}

    def initialize(self, parameters: dict, inputs: dict, start_time: float) -> None:
        from .fmu_instance import FmuError

        try:
            self.instance.initialize(parameters, inputs, start_time)
        except FmuError as exc:
            raise StepFailure(self.name, str(exc).split(": ", 1)[-1]) from exc

    def bind(self, inputs: list[str], live: list[str], recorded: list[str]) -> None:
        """Prepare the hot loop: `live` outputs are read every step, `recorded` at record steps."""
        slave = self.instance.slave
        component = slave.component
        # The shared library's own functions (fmpy has set their argtypes): one ctypes call each,
        # without fmpy's two Python layers; the status is checked here instead.
        set_real, get_real, do_step = slave.dll.fmi2SetReal, slave.dll.fmi2GetReal, slave.dll.fmi2DoStep
        failed = self._failed
        n_in = len(inputs)
        in_refs = (ctypes.c_uint * n_in)(*self.instance.value_references(*inputs))
        in_values = (ctypes.c_double * n_in)()

        def getter(names):
            n = len(names)
            refs = (ctypes.c_uint * n)(*self.instance.value_references(*names))
            values = (ctypes.c_double * n)()

            def get():
                if get_real(component, refs, n, values) > WARNING:
                    failed("fmi2GetReal")
                return values[:]
            return get

        def set_inputs(values):
            in_values[:] = values
            if set_real(component, in_refs, n_in, in_values) > WARNING:
                failed("fmi2SetReal")

        def step(t: float, h: float):
            if do_step(component, t, h, 1) > WARNING:
                failed("fmi2DoStep")

        self.set_inputs = set_inputs if n_in else (lambda values: None)
        self.step = step
        self.get_live, self.get_recorded = getter(live), getter(recorded)

    def _failed(self, call: str):
        errors = self.instance.errors()
        raise StepFailure(self.name, errors[-1] if errors else f"{call} returned an error status")

    def reset(self) -> None:
        """fmi2Reset: back to the state right after instantiation (the suite's FMUs re-create their
        model object), ready for another initialize(); the log of the previous run is dropped."""
        self.instance.messages.clear()
        try:
            self.instance.slave.reset()
        except Exception as exc:  # fmpy raises for a non-OK status
            errors = self.instance.errors()
            raise StepFailure(self.name, f"fmi2Reset refused: {errors[-1] if errors else exc}") from exc
        self.instance.messages.clear()
        self.instance.time = 0.0

    def close(self) -> None:
        self.instance.close()


class InProcessComponent:
    """The FMU's facade class called directly in this process (no FMI binary, no ctypes)."""

    def __init__(self, name: str, model: str):
        self.name = name
        folder = FMU_FOLDERS[model]
        self._facade = getattr(importlib.import_module(f"f16sim.fmus.{folder}.fmu"), model)
        self.slave = self._facade(instance_name=name, resources=None)
        self.variables = {v.name: v for v in self.slave.vars.values()}
        self._binding = None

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

    def _refs(self, names):
        return [self.variables[n].value_reference for n in names]

    def initialize(self, parameters: dict, inputs: dict, start_time: float) -> None:
        s = self.slave
        s.setup_experiment(start_time, None, None)
        s.enter_initialization_mode()
        for name, value in {**parameters, **inputs}.items():
            ref = self._refs([name])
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

    def bind(self, inputs: list[str], live: list[str], recorded: list[str]) -> None:
        self._binding = (inputs, live, recorded)
        s = self.slave
        in_refs, live_refs, recorded_refs = self._refs(inputs), self._refs(live), self._refs(recorded)
        set_real, get_real, do_step = s.set_real, s.get_real, s.do_step

        def step(t: float, h: float):
            if not do_step(t, h):
                self._raise_logged_error()
                raise StepFailure(self.name, "step refused")
            s.log_queue.clear()

        self.set_inputs = (lambda values: set_real(in_refs, values)) if inputs else (lambda values: None)
        self.step = step
        self.get_live = lambda: get_real(live_refs)
        self.get_recorded = lambda: get_real(recorded_refs)

    def close(self) -> None:
        pass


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

    @property
    def real_time_factor(self) -> float:
        return (self.stop_time - float(self.time[0]) if len(self.time) else 0.0) / max(self.wall_time, 1e-12)


@dataclass(frozen=True)
class StopCondition:
    """Stop the run when `predicate(value)` holds for the output `signal` ("Component.variable")."""

    signal: str
    predicate: Callable[[float], bool]
    reason: str  # e.g. "altitude below 0 m (ground crossing)"


def simulate(system: SystemDescription, fmu_paths: dict[str, Path] | None, *,
             duration: float, step: float = 1e-3, start_time: float = 0.0,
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
    many runs reuse one instantiation (a Monte Carlo campaign, orchestrator/campaign.py). A reused
    instance gives the same run as a fresh one, bit for bit (tests/test_campaign.py).
    consistent_initialization: initialise every component with the initial outputs of its sources,
    loops included (docs/master.md, "Initialisation"); False: in order only, a component whose
    source comes later keeps its input start values (as fmpy's SSP master does; for comparisons).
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
    components = {}
    try:
        for name, model in system.components.items():
            if reused:
                components[name] = instances[name]
                components[name].reset()
            else:
                components[name] = (FmiComponent(name, fmu_paths[model]) if mode == "fmi"
                                     else InProcessComponent(name, model))
        return _run(system, components, n_steps, step, start_time, commands, given,
                    record, decimation, stop_conditions, stop_on_nan, scheme, progress,
                    consistent_initialization)
    finally:
        if not reused:  # reused instances belong to the caller
            for c in components.values():
                c.close()


def _real_outputs(component) -> list[str]:
    out = []
    for name, v in component.variables.items():
        causality = getattr(v, "causality", None)
        causality = getattr(causality, "name", causality)
        kind = getattr(v, "type", type(v).__name__)
        if causality == "output" and kind == "Real":
            out.append(name)
    return out


def _run(system, components, n_steps, h, t0, commands, parameters, record, decimation,
         stop_conditions, stop_on_nan, scheme, progress, consistent_initialization=True) -> RunResult:
    order = system.order
    command_names = sorted({c.source_variable for c in system.connections if c.source_component == COMMANDS})
    missing = [n for n in command_names if n not in commands]
    if missing:
        raise ValueError(f"no command profile for {', '.join(missing)}")

    # Per component: the outputs read every step ("live": what others read, what stop conditions
    # watch) and the outputs recorded (read at record steps only).
    live = {name: list(dict.fromkeys(
        [c.source_variable for c in system.connections if c.source_component == name]
        + [s.signal.split(".", 1)[1] for s in stop_conditions if s.signal.split(".", 1)[0] == name]))
        for name in order}
    recorded = {name: (record.get(name, []) if record else _real_outputs(components[name]))
                for name in order}
    # The bus: one flat list of every value that crosses a connection, commands first, then each
    # component's live outputs. An input plan is a tuple of bus positions, gathered at C speed.
    n_commands = len(command_names)
    position = {(COMMANDS, n): i for i, n in enumerate(command_names)}
    spans = {}
    for name in order:
        first = n_commands + sum(len(live[o]) for o in order[:order.index(name)])
        spans[name] = (first, first + len(live[name]))
        position.update({(name, v): first + i for i, v in enumerate(live[name])})
    bus: list = [None] * (n_commands + sum(len(v) for v in live.values()))
    gathers = []
    for name in order:
        conns = system.inputs_of(name)
        components[name].bind([c.target_variable for c in conns], live[name], recorded[name])
        plan = [position[(c.source_component, c.source_variable)] for c in conns]
        gathers.append(_gatherer(plan))

    # Initialisation: the commands at t0, then each component in order with the initial outputs of
    # the components before it; an input whose source comes later (the airframe -> environment
    # loop) keeps its start value in this first pass. To close the loops, one more sweep in order
    # resets and initialises again every component whose initial inputs now differ (the F-16:
    # environment, airframe and sensors; a controller, and the actuators it drives). One sweep,
    # not a fixed point: the environment's turbulence state depends on the airspeed it is given,
    # and the airframe's air-relative airspeed on the turbulence, so a fixed point would be reached
    # only to round-off, after a number of sweeps that depends on the whole system.
    bus[:n_commands] = [commands[n](t0) for n in command_names]
    used: dict[str, dict] = {}  # component -> the inputs it was initialised with

    def initialize(name: str) -> None:
        inputs = {c.target_variable: bus[position[(c.source_component, c.source_variable)]]
                  for c in system.inputs_of(name)}
        used[name] = {k: v for k, v in inputs.items() if v is not None}
        components[name].initialize(parameters[name], used[name], t0)
        first, end = spans[name]
        bus[first:end] = components[name].get_live()

    def stale(name: str) -> bool:
        return any(bus[position[(c.source_component, c.source_variable)]] != used[name].get(c.target_variable)
                   for c in system.inputs_of(name))

    for name in order:
        initialize(name)
    for name in order if consistent_initialization else ():
        if stale(name):
            components[name].reset()
            initialize(name)
    received = {name: components[name].parameter_values() for name in order}

    signal_names = [f"{COMMANDS}.{n}" for n in command_names] + [
        f"{name}.{v}" for name in order for v in recorded[name]]
    n_records = n_steps // decimation + 2  # + t0, + a final or stopping sample off the grid
    data = np.full((n_records, len(signal_names)), np.nan)
    times = np.empty(n_records)
    record_getters = [components[name].get_recorded for name in order]

    def store(r: int, t: float):
        times[r] = t
        row = bus[:n_commands]
        for get in record_getters:
            row.extend(get())
        data[r] = row

    checks = [(position[tuple(s.signal.split(".", 1))], s.predicate, s.reason) for s in stop_conditions]
    store(0, t0)
    rows, t = 1, t0
    stop_reason, failed = "completed", False
    wall_start = time.perf_counter()
    steppers = [(components[name].set_inputs, gather, components[name].step,
                 components[name].get_live, *spans[name]) for name, gather in zip(order, gathers)]
    jacobi = scheme == "jacobi"
    command_functions = [getattr(commands[n], "function", commands[n]) for n in command_names]
    k = 0
    interrupt = _CtrlC()
    try:
        for k in range(n_steps):
            if interrupt.pressed:
                raise KeyboardInterrupt
            t = t0 + k * h
            bus[:n_commands] = [f(t) for f in command_functions]
            source = bus[:] if jacobi else bus  # Jacobi: every input sees the values at t
            for set_inputs, gather, step, get_live, first, end in steppers:
                if gather is not None:
                    set_inputs(gather(source))
                step(t, h)
                if end > first:
                    bus[first:end] = get_live()
            t = t0 + (k + 1) * h
            if (k + 1) % decimation == 0:
                store(rows, t)
                rows += 1
                if stop_on_nan and np.isnan(data[rows - 1]).any():
                    bad = [signal_names[j] for j in np.flatnonzero(np.isnan(data[rows - 1]))]
                    raise _Stop(f"NaN in {', '.join(bad[:5])}", recorded=True)
            for i, predicate, reason in checks:
                if predicate(bus[i]):
                    raise _Stop(reason, recorded=(k + 1) % decimation == 0)
            if progress is not None and k % 1000 == 0:
                progress((k + 1) / n_steps)
        if n_steps % decimation:
            store(rows, t)
            rows += 1
    except _Stop as stop:
        stop_reason = f"stopped at t = {t:.4f} s: {stop}"
        if not stop.recorded:  # keep the sample that triggered the stop
            store(rows, t)
            rows += 1
    except StepFailure as exc:
        stop_reason, failed = f"failed at t = {t:.4f} s: {exc}", True
    except KeyboardInterrupt:
        stop_reason, failed = f"interrupted at t = {t:.4f} s", True
    finally:
        interrupt.restore()
    wall = time.perf_counter() - wall_start
    units = {}
    for name in signal_names:
        comp, var = name.split(".", 1)
        units[name] = _unit(components.get(comp), var)
    return RunResult(times[:rows].copy(), {n: data[:rows, j].copy() for j, n in enumerate(signal_names)},
                     units, stop_reason, t, failed, wall, k + 1 if not failed else k, received)


def _gatherer(plan: list[int]):
    """A function bus -> the values at the plan's positions (a tuple), or None for no inputs."""
    if not plan:
        return None
    if len(plan) == 1:
        single = plan[0]
        return lambda bus: (bus[single],)
    return itemgetter(*plan)


class _CtrlC:
    """Ctrl-C during the stepping loop, taken between steps, never inside an FMU's code.

    Python raises KeyboardInterrupt wherever the main thread is when SIGINT arrives: in an FMU
    instance, that is inside its Python code, called from its native library, which then fails the
    FMI call mid-step. This handler only notes the signal; the loop stops at the next step boundary
    with every component whole, and the run ends "interrupted" like any other stop, keeping what it
    recorded. Installed only in the main thread (signal handlers cannot be set elsewhere, e.g. in a
    Dask worker's task thread); a second Ctrl-C raises KeyboardInterrupt at once, as usual.
    """

    def __init__(self):
        self.pressed = False
        self._installed = threading.current_thread() is threading.main_thread()
        if self._installed:
            self._previous = signal.signal(signal.SIGINT, self._note)

    def _note(self, signum, frame):
        if self.pressed:
            raise KeyboardInterrupt
        self.pressed = True

    def restore(self) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            self._installed = False


class _Stop(Exception):
    def __init__(self, reason: str, recorded: bool):
        super().__init__(reason)
        self.recorded = recorded


def _unit(component, variable: str) -> str:
    if component is None:
        return ""
    v = component.variables.get(variable)
    if v is None:
        return ""
    unit = getattr(v, "unit", None)
    if unit is None and hasattr(component, "slave"):  # in-process: the facade's declared unit
        unit = component.slave.unit_of(variable)
    return unit or ""
