"""The master's step path for FMUs through FMI: one C call per block of steps (stepper.c), or its
fallback.

Through FMI, a step of the F-16 system is twelve calls into the FMUs' libraries: fmi2SetReal,
fmi2DoStep and fmi2GetReal for each of the four FMUs, with the inputs gathered from the bus
between them. Made from Python, every one of those calls goes through ctypes' argument
conversion, and the gathering through numpy: a cost of the same order as the compiled FMUs' own
steps (docs/performance.md counts it). `stepper.c` makes the same calls, in the same
order, on the same values, from a C loop; its `f16sim_fly` flies a whole block of such steps
(fly_block.py says what a block does), so that the master's cost is one ctypes call per block.
Where it cannot be had, `fmi_flight` makes the same calls from Python (each FMU's own,
fmi_component.FmiComponent.advance) in the plain fly_block.fly: the run is bit-identical
(tests/test_master.py, tests/test_fly_block.py).

The path is chosen as the physics kernels' (fmus/kernels.py, F16SIM_KERNELS): `plain` -> the
Python path; `auto` -> the C stepper where a C compiler is found, else the Python path, saying why;
`compiled` -> the C stepper or an error. The library is compiled once per source version into the
user's cache (fmus/native.py: the suite's one compiler set-up, and a cache only the user can write
to whose libraries are checked against their recorded SHA-256 before loading; a plain C file, no
Python headers needed: about 0.2 s). The ctypes structs below mirror stepper.c's; the library
reports its compiler's layout of them (f16sim_stepper_layout) and is used only when the mirrors
match it field for field (`layout_problem`), else the run steps through Python, saying which field
differs. RunResult.stepping and run.json say which path a run took.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass
from pathlib import Path

from ...fmus import kernels, native

SOURCE = Path(__file__).with_name("stepper.c")
CACHE_KIND = "stepper"  # its folder in the user's cache
LIBRARY_FILE = "f16sim_stepper.so"
LIBRARY = native.CLibrary(LIBRARY_FILE, (SOURCE,), "the master's stepper")
CALL_NAMES = ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")  # stepper.c's CALL_* codes


class FmuCalls(ctypes.Structure):
    """stepper.c's f16sim_fmu_calls: what the loop needs of one FMU (addresses as integers)."""

    _fields_ = [("component", ctypes.c_void_p), ("set_real", ctypes.c_void_p),
                ("do_step", ctypes.c_void_p), ("get_real", ctypes.c_void_p),
                ("n_inputs", ctypes.c_size_t), ("input_refs", ctypes.c_void_p),
                ("input_sources", ctypes.c_void_p), ("input_values", ctypes.c_void_p),
                ("output_refs", ctypes.c_void_p), ("n_live", ctypes.c_size_t),
                ("n_outputs", ctypes.c_size_t), ("output_first", ctypes.c_ssize_t)]


class SystemCalls(ctypes.Structure):
    """stepper.c's f16sim_system: every FMU in order, the bus, and the Jacobi copy of it."""

    _fields_ = [("fmus", ctypes.POINTER(FmuCalls)), ("n_fmus", ctypes.c_size_t),
                ("bus", ctypes.c_void_p), ("copy", ctypes.c_void_p), ("bus_size", ctypes.c_size_t),
                ("jacobi", ctypes.c_int)]


class Flight(ctypes.Structure):
    """stepper.c's f16sim_flight: a block of steps (fly_block.py names what each field means)."""

    _fields_ = [("t0", ctypes.c_double), ("h", ctypes.c_double), ("first", ctypes.c_ssize_t),
                ("last", ctypes.c_ssize_t), ("decimation", ctypes.c_ssize_t),
                ("n_commands", ctypes.c_size_t), ("command_positions", ctypes.c_void_p),
                ("command_values", ctypes.c_void_p), ("n_checks", ctypes.c_size_t),
                ("check_positions", ctypes.c_void_p), ("below", ctypes.c_void_p),
                ("above", ctypes.c_void_p), ("inclusive", ctypes.c_void_p),
                ("n_columns", ctypes.c_size_t), ("sources", ctypes.c_void_p), ("block", ctypes.c_void_p),
                ("block_columns", ctypes.c_size_t), ("state", ctypes.c_void_p),
                ("interrupted", ctypes.c_void_p), ("stop_on_nan", ctypes.c_int)]


# The ctypes mirrors of stepper.c's structs, by their C names: held to the compiled layout
# (`layout_problem`) before the library is used.
MIRRORS: dict[str, type[ctypes.Structure]] = {"f16sim_fmu_calls": FmuCalls, "f16sim_system": SystemCalls,
                                              "f16sim_flight": Flight}


class LayoutEntry(ctypes.Structure):
    """stepper.c's f16sim_layout_entry: a struct's name and size, or a field's name, offset, size."""

    _fields_ = [("name", ctypes.c_char_p), ("offset", ctypes.c_size_t), ("size", ctypes.c_size_t)]


Layout = list[tuple[str, int, int]]  # (struct or struct.field, offset, size in bytes)


def mirrors_layout(mirrors: dict[str, type[ctypes.Structure]] = MIRRORS) -> Layout:
    """The layout ctypes gives the mirrors, in stepper.c's table order (f16sim_stepper_layout)."""
    rows = []
    for c_name, structure in mirrors.items():
        rows.append((c_name, 0, ctypes.sizeof(structure)))
        rows += [(f"{c_name}.{name}", getattr(structure, name).offset, ctypes.sizeof(kind))
                 for name, kind, *_ in structure._fields_]
    return rows


def compiled_layout(loaded: ctypes.CDLL) -> Layout:
    """The layout the C compiler gave stepper.c's structs, as the library reports it."""
    report = loaded.f16sim_stepper_layout
    report.argtypes = [ctypes.POINTER(ctypes.c_size_t)]
    report.restype = ctypes.POINTER(LayoutEntry)
    n = ctypes.c_size_t()
    table = report(ctypes.byref(n))
    rows, struct = [], ""
    for entry in table[:n.value]:
        name = entry.name.decode()
        if name in MIRRORS:  # a struct's entry; its fields follow
            struct = name
            rows.append((name, 0, entry.size))
        else:
            rows.append((f"{struct}.{name}", entry.offset, entry.size))
    return rows


def layout_difference(compiled: Layout, mirrors: Layout) -> str | None:
    """The first entry in which the compiled structs and their ctypes mirrors differ, in words."""
    def said(row):
        return "nothing" if row is None else f"{row[0]} (offset {row[1]}, {row[2]} bytes)"

    for k in range(max(len(compiled), len(mirrors))):
        c = compiled[k] if k < len(compiled) else None
        py = mirrors[k] if k < len(mirrors) else None
        if c != py:
            return (f"the C stepper's structs differ from their ctypes mirrors in stepping.py: "
                    f"stepper.c has {said(c)}, stepping.py {said(py)}")
    return None


def layout_problem(loaded: ctypes.CDLL) -> str | None:
    """Why the loaded stepper cannot be given the mirrors' structs, or None when it can."""
    try:
        compiled = compiled_layout(loaded)
    except AttributeError:
        return "the C stepper library reports no struct layout (f16sim_stepper_layout)"
    return layout_difference(compiled, mirrors_layout(MIRRORS))


@dataclass(frozen=True)
class Stepping:
    """The path the master's FMI steps take: the C stepper, or the per-FMU Python calls and why."""

    native: bool
    reason: str = ""  # why not native

    def describe(self) -> str:
        return "C stepper" if self.native else f"Python per-FMU calls ({self.reason})"


_LIBRARY: tuple[Stepping, ctypes.PyDLL | None] | None = None


def _compiled() -> Path:
    """The stepper library from the user's cache, verified, or compiled into it now."""
    return native.built_libraries(CACHE_KIND, (LIBRARY,))[LIBRARY_FILE]


def library() -> tuple[Stepping, ctypes.PyDLL | None]:
    """(the path, the loaded stepper library or None), decided once per process."""
    global _LIBRARY
    if _LIBRARY is not None:
        return _LIBRARY
    wanted = kernels.requested()
    compiler = native.c_compiler()
    if wanted == kernels.PLAIN:
        _LIBRARY = Stepping(False, f"{kernels.ENVIRONMENT_VARIABLE}=plain"), None
    elif compiler is None:
        if wanted == kernels.COMPILED:
            raise kernels.KernelError(f"the master's stepper cannot be compiled here "
                                      f"({kernels.ENVIRONMENT_VARIABLE}=compiled): no C compiler found")
        _LIBRARY = Stepping(False, "no C compiler found"), None
    else:
        try:
            # PyDLL: called holding the GIL, which the suite's FMUs (Python inside) need anyway.
            loaded = ctypes.PyDLL(str(_compiled()))
        except (native.NativeBuildError, OSError) as exc:  # a failing compiler, a refused cache
            if wanted == kernels.COMPILED:
                raise kernels.KernelError(str(exc)) from exc
            _LIBRARY = Stepping(False, str(exc).splitlines()[0]), None
        else:
            problem = layout_problem(loaded)
            if problem is not None:
                if wanted == kernels.COMPILED:
                    raise kernels.KernelError(problem)
                _LIBRARY = Stepping(False, problem), None
                return _LIBRARY
            loaded.f16sim_step_all.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                               ctypes.c_int]
            loaded.f16sim_step_all.restype = ctypes.c_int
            loaded.f16sim_fly.argtypes = [ctypes.c_void_p, ctypes.c_void_p]
            loaded.f16sim_fly.restype = ctypes.c_int
            _LIBRARY = Stepping(True), loaded
    return _LIBRARY


class SystemStepper:
    """step(t, h, recorded) -> -1, or the code of the first failed call (CALL_NAMES[code % 3] of
    the FMU number code // 3): every FMU of `calls` (in order) stepped by the C stepper. The
    arrays the addresses in `calls` point into belong to the components
    (fmi_component.FmiComponent.bind)."""

    def __init__(self, calls: list[FmuCalls], bus, jacobi: bool):
        stepping, loaded = library()
        if loaded is None:
            raise RuntimeError(f"the C stepper is not available: {stepping.reason}")
        self._fmus = (FmuCalls * len(calls))(*calls)
        self._copy = bus.copy()
        self._system = SystemCalls(self._fmus, len(calls), bus.ctypes.data, self._copy.ctypes.data,
                                   len(bus), int(jacobi))
        self._bus = bus
        self.address = ctypes.addressof(self._system)
        self.step_all = loaded.f16sim_step_all
        self.fly_steps = loaded.f16sim_fly


class BlockFlight:
    """fly(first, last) -> the outcome (fly_block.py's codes): the steps first .. last - 1 flown by
    stepper.c's f16sim_fly, the FMUs stepped as `stepper` steps them. The arrays (numpy, their
    types as f16sim_flight's fields) are the master's, kept alive here as long as the flight;
    `command_values` holds the block's varying commands, a row per step, filled before each block."""

    def __init__(self, stepper: SystemStepper, *, t0: float, h: float, decimation: int,
                 command_positions, command_values, check_positions, below, above, inclusive,
                 sources, block, state, interrupted, stop_on_nan: bool):
        arrays = (command_positions, command_values, check_positions, below, above, inclusive,
                  sources, block, state, interrupted)
        if not all(a.flags.c_contiguous for a in arrays):
            raise ValueError("f16sim_fly reads every array of a block as contiguous")
        self._keep = (stepper, arrays)
        self._flight = Flight(t0, h, 0, 0, decimation, len(command_positions), command_positions.ctypes.data,
                              command_values.ctypes.data, len(check_positions), check_positions.ctypes.data,
                              below.ctypes.data, above.ctypes.data, inclusive.ctypes.data, len(sources),
                              sources.ctypes.data, block.ctypes.data, block.shape[1], state.ctypes.data,
                              interrupted.ctypes.data, int(stop_on_nan))
        self._fly, self._system, self._address = stepper.fly_steps, stepper.address, ctypes.addressof(self._flight)

    def fly(self, first: int, last: int) -> int:
        self._flight.first, self._flight.last = first, last
        return self._fly(self._system, self._address)


def fmi_flight(components: list, bus, jacobi: bool, plain_fly, **block):
    """(fly(first, last) -> outcome, refuse(detail), the path in words) for FMUs bound to `bus`
    (fmi_component.FmiComponent, in order): blocks of steps flown by stepper.c's f16sim_fly where
    `library()` has it, else by `plain_fly` (fly_block.fly, plain) with each FMU's calls made from
    Python. `block`: the block's arrays and settings (BlockFlight). refuse(detail) raises the
    StepFailure of the FMU whose call failed; on the Python path a failed call raises it at once,
    the FMUs after it not stepped."""
    stepping = library()[0]
    if stepping.native:
        flight = BlockFlight(SystemStepper([c.calls for c in components], bus, jacobi), **block)

        def refuse(code: int) -> None:
            components[code // len(CALL_NAMES)].refused(CALL_NAMES[code % len(CALL_NAMES)])
        return flight.fly, refuse, stepping.describe()

    # a step not recorded: the live outputs read; a recorded one: all of them
    entries = (tuple(c.advance for c in components), tuple(c.advance_recorded for c in components))
    b = block
    fixed = (_python_step_all, entries, bus, jacobi, b["t0"], b["h"])
    rest = (b["decimation"], b["command_positions"], b["command_values"], b["check_positions"], b["below"],
            b["above"], b["inclusive"], b["sources"], _gather_numpy(b["sources"]),
            b["block"], b["state"], b["interrupted"], b["stop_on_nan"])

    def fly(first: int, last: int) -> int:
        return plain_fly(*fixed, first, last, *rest)

    def refuse(detail: int) -> None:  # never called: the Python calls raise their failure
        raise RuntimeError(f"step_all reported {detail} on the Python path")
    return fly, refuse, stepping.describe()


def _python_step_all(entries: tuple, source, bus, t: float, h: float, recorded: bool) -> int:
    """in_process_stepping.step_all's contract for FMUs through FMI, each FMU's calls from Python
    (FmiComponent.advance and advance_recorded; a failed call raises its StepFailure)."""
    for advance in entries[recorded]:
        advance(source, t, h)
    return -1


def _gather_numpy(sources):
    """The bus values at `sources` (a numpy bus), for the plain loop's record."""
    return lambda bus: bus.take(sources)
