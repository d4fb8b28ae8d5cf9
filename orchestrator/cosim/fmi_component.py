"""An FMU as a component of the master's run: instantiated through fmpy, bound to the run's bus.

fmpy instantiates and initialises the FMU (fmu_instance.py). `bind` then prepares the calls of
the hot loop on whole vectors whose value-reference arrays are built once, reading into and
writing from the bus in place (no Python list per call): `calls`, what the C stepper
(stepping.py) needs to make the FMU's fmi2SetReal, fmi2DoStep and fmi2GetReal of a step, and the
same three calls made from Python through ctypes (`advance`, `advance_recorded`), the path of a
run where the C stepper cannot be had.
"""
from __future__ import annotations

import ctypes
from pathlib import Path
from typing import NoReturn

import numpy as np

from .component import StepFailure, Wiring
from .stepping import FmuCalls

WARNING = 1  # fmi2Warning: a status above it is a failure


# The fmi2 functions the Python calls make, every pointer as a plain address (c_void_p): they pass
# addresses computed once (value-reference arrays, the bus, rows of the record block) as ints,
# which ctypes converts without building an object per call. PYFUNCTYPE: called holding the GIL,
# where fmpy's binding (CFUNCTYPE) releases it for the call and the suite's FMUs, Python inside,
# take it straight back. (ctypes would raise a Python error an FMU left set; the suite's export
# library reports every error as a status and clears it, fmus/export/bridge.c.)
_SET_OR_GET_REAL = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t,
                                     ctypes.c_void_p)
_DO_STEP = ctypes.PYFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int)


def _address(function) -> int:
    """The address of the shared library's function behind fmpy's ctypes binding."""
    return ctypes.cast(function, ctypes.c_void_p).value


def _raw(function, prototype):
    """The shared library's function behind fmpy's ctypes binding, with `prototype`'s argtypes."""
    return prototype(_address(function))


class FmiComponent:
    """An FMU through fmpy's FMI binding: fmpy instantiates and initialises it; a step calls the
    library's fmi2SetReal, fmi2DoStep and fmi2GetReal directly, from the C stepper or from Python."""


    def __init__(self, name: str, fmu_path: Path):
        from .fmu_instance import FmuError, FmuInstance  # fmpy: only where an FMU runs, not to validate a scenario

        self.name = name
        try:
            self.instance = FmuInstance(fmu_path, instance_name=name)
        except FmuError as exc:  # fmi2Instantiate refused: the FMU's own message
            logged = str(exc).split(": ", 1)[-1].split("\n[", 1)[0]  # without fmpy's own exception
            raise StepFailure(name, f"fmi2Instantiate failed: {logged}") from exc
        self.variables = self.instance.variables

    def real_outputs(self) -> list[str]:
        return [n for n, v in self.variables.items() if v.causality == "output" and v.type == "Real"]

    def unit_of(self, variable: str) -> str:
        """The variable's unit: its own, else its declared type's (as Simulink writes it)."""
        v = self.variables.get(variable)
        if v is None:
            return ""
        return v.unit or (v.declaredType.unit if v.declaredType is not None else None) or ""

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
            raise StepFailure(self.name, str(exc).split(": ", 1)[-1].split("\n[", 1)[0]) from exc

    def bind(self, wiring: Wiring, bus: np.ndarray) -> None:
        """The FMU's calls of a step on `bus`: `calls` for the C stepper, `advance` (the live
        outputs read) and `advance_recorded` (all of them) from Python, and `read_outputs`.
        advance(source, t, h) gathers the inputs from `source` (the bus, or Jacobi's copy of it),
        sets them, steps over [t, t + h] and reads the outputs into the bus, as stepper.c does."""
        slave = self.instance.slave
        component = slave.component
        set_real = _raw(slave.dll.fmi2SetReal, _SET_OR_GET_REAL)
        get_real = _raw(slave.dll.fmi2GetReal, _SET_OR_GET_REAL)
        do_step = _raw(slave.dll.fmi2DoStep, _DO_STEP)
        failed = self.refused

        in_refs = _references(self.instance, wiring.inputs)
        n_in, in_refs_at = len(wiring.inputs), ctypes.addressof(in_refs)
        in_values = np.empty(n_in)  # the input vector, gathered from the bus in one call
        in_values_at, sources = in_values.ctypes.data, wiring.sources
        out_refs = _references(self.instance, wiring.outputs)  # live first: a prefix reads them
        out_refs_at, outputs_at = ctypes.addressof(out_refs), bus.ctypes.data + wiring.live_first * bus.itemsize
        self._keep = (in_refs, in_values, out_refs, set_real, get_real, do_step, bus, sources)
        # The same calls, on the same arrays, for the C stepper, which steps every FMU in one call.
        self.calls = FmuCalls(component, _address(slave.dll.fmi2SetReal), _address(slave.dll.fmi2DoStep),
                              _address(slave.dll.fmi2GetReal), n_in, in_refs_at, sources.ctypes.data,
                              in_values_at, out_refs_at, len(wiring.live), len(wiring.outputs),
                              wiring.live_first)

        def advancing(n_read: int):
            """advance(source, t, h): set the inputs, step, read the first n_read outputs."""
            def advance(source: np.ndarray, t: float, h: float) -> None:
                if n_in:
                    source.take(sources, out=in_values)
                    if set_real(component, in_refs_at, n_in, in_values_at) > WARNING:
                        failed("fmi2SetReal")
                if do_step(component, t, h, 1) > WARNING:
                    failed("fmi2DoStep")
                if n_read and get_real(component, out_refs_at, n_read, outputs_at) > WARNING:
                    failed("fmi2GetReal")
            return advance

        def read_outputs() -> None:
            if wiring.outputs and get_real(component, out_refs_at, len(wiring.outputs), outputs_at) > WARNING:
                failed("fmi2GetReal")

        self.advance = advancing(len(wiring.live))
        self.advance_recorded = advancing(len(wiring.outputs))
        self.read_outputs = read_outputs

    def refused(self, call: str) -> NoReturn:
        """The FMU answered `call` with a failure: its last logged error as a StepFailure."""
        errors = self.instance.errors()
        raise StepFailure(self.name, errors[-1] if errors else f"{call} returned an error status")

    def reset(self) -> None:
        """fmi2Reset: back to the state right after instantiation (the suite's export library sets
        the FMU state it took then), ready for another initialize(); the log of the previous run is
        dropped. The instance keeps its address, so a binding stays valid."""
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


def _references(instance, names) -> ctypes.Array:
    """The value references of `names` as a C array (at least one element: a valid address)."""
    return (ctypes.c_uint * max(len(names), 1))(*instance.value_references(*names))
