"""One step of every FMU as one C call: the master's stepper (stepper.c), where it can be compiled.

Through FMI, a step of the F-16 system is twelve calls into the FMUs' libraries: fmi2SetReal,
fmi2DoStep and fmi2GetReal for each of the four FMUs, with the inputs gathered from the bus
between them. Made from Python, every one of those calls goes through ctypes' argument
conversion, and the gathering through numpy: about 1.5 us per FMU per step on the suite's
machine, against FMUs that cost 3-10 us a step. `stepper.c` makes the same calls, in the same
order, on the same values, from a C loop that the master calls once per step, so the run is
bit-identical to the Python path (tests/test_master.py) and the host's cost per step is one
ctypes call.

The path is chosen as the physics kernels' (fmus/kernels.py, F16SIM_KERNELS): `plain` -> the
Python path; `auto` -> the C stepper where a C compiler is found, else the Python path, saying why;
`compiled` -> the C stepper or an error. The library is compiled once per source version into the
kernels' per-user cache (a plain C file, no Python headers needed: about 0.2 s). RunResult.stepping
and run.json say which path a run took.
"""
from __future__ import annotations

import ctypes
import hashlib
import subprocess
from dataclasses import dataclass
from pathlib import Path

from ...fmus import kernels

SOURCE = Path(__file__).with_name("stepper.c")
C_FLAGS = ("-O2", "-fPIC", "-shared")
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


@dataclass(frozen=True)
class Stepping:
    """The path the master's FMI steps take: the C stepper, or the per-FMU Python calls and why."""

    native: bool
    reason: str = ""  # why not native

    def describe(self) -> str:
        return "C stepper" if self.native else f"Python per-FMU calls ({self.reason})"


_LIBRARY: tuple[Stepping, ctypes.PyDLL | None] | None = None


def _compiled(compiler: str) -> Path:
    """The stepper library from the kernels' cache, or compiled into it now (kernels.built_once)."""
    digest = hashlib.sha256(SOURCE.read_bytes() + f"\0{compiler}\0{' '.join(C_FLAGS)}".encode()).hexdigest()[:20]
    target = kernels.cache_directory() / digest / "f16sim_stepper.so"

    def build(stage: Path) -> Path:
        built = stage / target.name
        done = subprocess.run([compiler, *C_FLAGS, str(SOURCE), "-o", str(built)],
                              capture_output=True, text=True)
        if done.returncode != 0:
            said = (done.stderr or done.stdout).strip().splitlines()
            raise kernels.KernelError(f"compiling the master's stepper failed: "
                                      f"{said[0] if said else f'{compiler} exited with {done.returncode}'}")
        return built

    return kernels.built_once(target, build)


def library() -> tuple[Stepping, ctypes.PyDLL | None]:
    """(the path, the loaded stepper library or None), decided once per process."""
    global _LIBRARY
    if _LIBRARY is not None:
        return _LIBRARY
    wanted = kernels.requested()
    compiler = kernels.c_compiler()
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
            loaded = ctypes.PyDLL(str(_compiled(compiler)))
        except (kernels.KernelError, OSError) as exc:
            if wanted == kernels.COMPILED:
                raise kernels.KernelError(str(exc)) from exc
            _LIBRARY = Stepping(False, str(exc).splitlines()[0]), None
        else:
            loaded.f16sim_step_all.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
                                               ctypes.c_int]
            loaded.f16sim_step_all.restype = ctypes.c_int
            _LIBRARY = Stepping(True), loaded
    return _LIBRARY


class SystemStepper:
    """step(t, h, recorded) -> -1, or the code of the first failed call (CALL_NAMES[code % 3] of
    the FMU number code // 3): every FMU of `calls` (in order) stepped by the C stepper. The
    arrays the addresses in `calls` point into belong to the components (FmiComponent.bind)."""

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
