"""The FMI frame every FMU of the suite stands on: pythonfmu's Fmi2Slave, completed.

pythonfmu 0.7.0 writes no units, no min/max, and an incomplete ModelStructure. `SuiteSlave` adds:

- variables declared by role (`declare_parameter`, `declare_input`, `declare_output`), each with
  its SI unit and a description (both required) and min/max where physics bounds it;
- `UnitDefinitions` with the FMI base-unit exponents of every unit used (see units.py);
- outputs with initial="exact", and a ModelStructure whose Outputs and InitialUnknowns follow the
  FMI 2.0 rules (section 2.2.8);
- a DefaultExperiment with the suite's 1 ms step;
- error reporting that survives every host: a `ModelError` raised by a core during initialisation
  or a step is sent through the FMU's logger with status fmi2Error and the message first (pythonfmu
  turns an escaping exception into fmi2Fatal with an empty category, which some hosts drop).
  Refused parameters fail fmi2ExitInitializationMode with fmi2Error (the f16sim export library maps
  the False returned here; pythonfmu's library ignores it, and the first step reports instead); a
  failed step returns fmi2Discard, and every later step repeats the message: the instance is failed.
- with pythonfmu's own export library (the fallback of fmus/export), the exit fix that library
  lacks (`_finalize_pythonfmu_first`).
- FMU state (fmi2GetFMUstate/SetFMUstate/SerializeFMUstate, built with canGetAndSetFMUstate and
  canSerializeFMUstate): the state is everything the facade holds (see `_get_fmu_state`).

A facade subclasses SuiteSlave, declares its variables in __init__, builds its physics core from the
parameter values in `initialize_model()` and advances it in `step_model()`. It holds no physics.
"""
from __future__ import annotations

import copy
import ctypes
import os
import pickle
import sys
import traceback
from abc import abstractmethod
from pathlib import Path
from typing import Optional
from xml.etree.ElementTree import Element, SubElement

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from .errors import ModelError
from .units import BASE_UNIT_EXPONENTS

COMMUNICATION_STEP = 1e-3  # s, the suite's default step (document section 11)


class SuiteSlave(Fmi2Slave):
    """pythonfmu slave with units, ranges, complete ModelStructure and logged errors."""

    default_experiment = DefaultExperiment(start_time=0.0, step_size=COMMUNICATION_STEP)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._type_attributes: dict[str, dict[str, str]] = {}  # name -> unit/min/max of its type element
        self._real_names: dict[int, str] = {}  # value reference -> attribute, for get/set_real
        self._failure: Optional[str] = None
        # Everything in the instance dict from here on (variable values, the physics core, the
        # facade's bookkeeping, `_failure`) is the FMU state; these names are the frame's own.
        self._frame_attributes = frozenset(vars(self)) - {"_failure"} | {"_frame_attributes"}
        _finalize_pythonfmu_first(self.resources, type(self).__name__)
        _import_from_this_extraction(self.resources)

    # -- declaring variables -------------------------------------------------------------------
    def declare_parameter(self, name: str, start, unit: str, description: str,
                          min: float | None = None, max: float | None = None) -> None:
        """A fixed parameter (set before initialisation). Real, Integer, Boolean or String by `start`."""
        self._declare(name, start, unit, description, Fmi2Causality.parameter,
                      Fmi2Variability.fixed, None, min, max)

    def declare_parameters(self, parameters) -> None:
        """Each `common.parameters.FmuParameter` as a parameter: its default, unit, description and
        the finite ends of its declared range as min/max (the facades' one way to declare them)."""
        for q in parameters:
            self.declare_parameter(q.name, q.default, q.unit, q.description,
                                   min=q.declaration.fmi_min, max=q.declaration.fmi_max)

    def declare_input(self, name: str, start: float, unit: str, description: str,
                      min: float | None = None, max: float | None = None) -> None:
        """A continuous Real input, held by the master over each step."""
        self._declare(name, float(start), unit, description, Fmi2Causality.input,
                      Fmi2Variability.continuous, None, min, max)

    def declare_output(self, name: str, start, unit: str, description: str) -> None:
        """An output; its start value is its value after initialisation (initial="exact")."""
        variability = Fmi2Variability.continuous if isinstance(start, float) else Fmi2Variability.discrete
        self._declare(name, start, unit, description, Fmi2Causality.output,
                      variability, Fmi2Initial.exact, None, None)

    def _declare(self, name, start, unit, description, causality, variability, initial, low, high):
        if not description:
            raise ValueError(f"variable {name!r} needs a description")
        attributes = {}
        if isinstance(start, bool):
            kind = Boolean
        elif isinstance(start, str):
            kind = String
        elif isinstance(start, int):
            kind = Integer
        else:
            kind = Real
            start = float(start)
            if unit not in BASE_UNIT_EXPONENTS:
                raise ValueError(f"variable {name!r}: unit {unit!r} is not in fmus/common/units.py")
            attributes["unit"] = unit
        if kind is not Real and unit not in (None, "1"):
            raise ValueError(f"variable {name!r}: only Real variables carry a unit")
        if kind in (Integer, Real):
            number = "{:.16g}" if kind is Real else "{:d}"
            if low is not None:
                attributes["min"] = number.format(low)
            if high is not None:
                attributes["max"] = number.format(high)
        self._type_attributes[name] = attributes
        setattr(self, name, start)
        variable = kind(name, causality=causality, variability=variability, initial=initial,
                        description=description)
        self.register_variable(variable, nested=False)
        if kind is Real:
            self._real_names[variable.value_reference] = name

    # -- fast Real access: called by pythonfmu's library for every fmi2GetReal/fmi2SetReal; the
    # f16sim library reads and writes the attributes named in `_real_names` itself (fmus/export) --
    def get_real(self, vrs):
        values, names = self.__dict__, self._real_names  # variables are plain instance attributes
        try:
            return [float(values[names[vr]]) for vr in vrs]
        except KeyError as exc:
            raise TypeError(f"Variable with valueReference={exc.args[0]} is not of type Real!") from None

    def set_real(self, vrs, values):
        names = self._real_names
        try:
            for vr, value in zip(vrs, values):
                setattr(self, names[vr], value)
        except KeyError as exc:
            raise TypeError(f"Variable with valueReference={exc.args[0]} is not of type Real!") from None

    # -- modelDescription ----------------------------------------------------------------------
    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        variables = root.find("ModelVariables")
        for scalar in variables:
            scalar[0].attrib.update(self._type_attributes[scalar.get("name")])  # <Real>/<Integer>

        units = SubElement(Element("x"), "UnitDefinitions")
        for unit in sorted({a["unit"] for a in self._type_attributes.values() if "unit" in a}):
            exponents = {k: str(v) for k, v in BASE_UNIT_EXPONENTS[unit].items()}
            SubElement(SubElement(units, "Unit", name=unit), "BaseUnit", exponents)
        children = list(root)
        root.insert(children.index(root.find("CoSimulation")) + 1, units)

        root.remove(root.find("ModelStructure"))
        structure = SubElement(root, "ModelStructure")
        indexed = list(enumerate(self.vars.values(), start=1))
        outputs = [i for i, v in indexed if v.causality == Fmi2Causality.output]
        initial_unknowns = [
            i for i, v in indexed
            if (v.causality == Fmi2Causality.output and v.initial != Fmi2Initial.exact)
            or v.causality == Fmi2Causality.calculatedParameter
        ]
        for tag, indices in (("Outputs", outputs), ("InitialUnknowns", initial_unknowns)):
            if indices:
                node = SubElement(structure, tag)
                for i in indices:
                    SubElement(node, "Unknown", index=str(i))
        return root

    # -- life cycle ------------------------------------------------------------------------------
    @abstractmethod
    def initialize_model(self) -> None:
        """Build the physics core from the parameter (and initial input) values."""

    @abstractmethod
    def step_model(self, current_time: float, step_size: float) -> None:
        """Advance the physics core over [current_time, current_time + step_size]."""

    def exit_initialization_mode(self) -> bool:
        """False (fmi2Error) if the core refused the parameters or initial inputs; logged why."""
        try:
            self.initialize_model()
        except Exception as exc:
            self._fail(exc, "initialisation")
            return False
        return True

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._failure is not None:  # failed earlier: refuse, and say why again
            self.log(self._failure, Fmi2Status.error)
            return False
        try:
            self.step_model(current_time, step_size)
        except Exception as exc:
            self._fail(exc, f"the step from t = {current_time:.6g} s")
            return False
        return True

    def _fail(self, exc: Exception, stage: str) -> None:
        """Remember and log why the instance failed: a model error as is, a bug with its traceback."""
        if isinstance(exc, ModelError):
            message = f"{exc} (in {stage})"
        else:
            message = (f"{type(exc).__name__}: {exc} (internal error in {stage})\n"
                       f"{traceback.format_exc()}")
        self._failure = message
        self.log(message, Fmi2Status.error)


    # -- FMU state (called by pythonfmu's binary) --------------------------------------------------
    # The state is the whole dynamic content of the instance, taken in one deep copy: every FMI
    # variable's value, the physics core (filter states, delay lines, integrator state, numpy
    # Generators with their bit-generator state, buffered noise blocks and the position in them),
    # and the facade's flags (failure, warnings given). One copy of all of it keeps the references
    # between them (the actuators' output table points into the core's channels) and leaves
    # nothing for a facade to forget. A state can be restored any number of times: restoring
    # copies it again. fmi2Reset re-creates the instance (pythonfmu calls the constructor again).
    def _get_fmu_state(self) -> dict:
        return {"fmu": type(self).__name__,
                "attributes": copy.deepcopy({k: v for k, v in vars(self).items()
                                             if k not in self._frame_attributes})}

    def _set_fmu_state(self, state: dict) -> None:
        if state.get("fmu") != type(self).__name__:
            raise ValueError(f"an FMU state of {state.get('fmu')!r} cannot be set in "
                             f"{type(self).__name__}")
        attributes = copy.deepcopy(state["attributes"])
        # Exactly the saved state: an attribute made since it was taken (a core built at
        # initialisation, when the state is from before) goes, as it was not there then.
        for name in [k for k in vars(self) if k not in self._frame_attributes and k not in attributes]:
            delattr(self, name)
        vars(self).update(attributes)

    # Serialised with pickle, not JSON: the state holds numpy arrays and Generators, which pickle
    # restores bit for bit. The bytes name the digest-named package of this build (fmus/build.py),
    # so they deserialise only in an FMU of the same code, which is what FMI asks of them.
    @staticmethod
    def _fmu_state_to_bytes(state: dict) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict:
        return pickle.loads(bytes(state))

    def unit_of(self, name: str) -> str | None:
        """The declared unit of a Real variable (None for other types)."""
        return self._type_attributes.get(name, {}).get("unit")

    # -- helpers for facades -----------------------------------------------------------------------
    def values(self, names) -> list:
        """Current values of the named variables (facade-side bulk read)."""
        values = self.__dict__
        return [values[n] for n in names]


def _import_from_this_extraction(resources: str | None) -> None:
    """Point this FMU's package, and each of its subpackages already imported, at the resources
    folder of the instance being created.

    The host's one interpreter imports an FMU's modules once; the package then remembers the
    folder of the first instance, which the host deletes when it frees that instance (fmpy does).
    A module first imported later (a step's lazy import, by a second instance) would be looked
    for in that deleted folder: ModuleNotFoundError. The digest in the package name means any
    instance's folder holds the same code. Namespace subpackages follow their parent's path.
    In process (the installed f16sim package) there is nothing to do.
    """
    root = __name__.partition(".")[0]
    if resources is None or root == "f16sim":
        return
    base = os.path.join(resources, root)
    for name, module in list(sys.modules.items()):
        if not (name == root or name.startswith(root + ".")):  # first: cheap, and most modules fail it
            continue
        path = getattr(module, "__path__", None)
        if isinstance(path, list):
            folder = os.path.join(base, *name.split(".")[1:])
            if folder not in path:
                path.insert(0, folder)


def _finalize_pythonfmu_first(resources: str | None, model_identifier: str) -> None:
    """With pythonfmu 0.7.0's export library: have it end Python first at exit, not last.

    That library keeps the interpreter in a static `std::shared_ptr<PyState>` and resets it from its
    library destructor, which runs after the exit handlers have destroyed that shared_ptr (a
    use-after-free), and finalises Python from a C++ static destructor after the extension modules
    loaded since (scipy's) have destroyed their own statics. Registering its exported
    `finalizePythonInterpreter` with the C library's exit handlers here, after the FMU's imports,
    makes it run before both (exit handlers run last-registered first): Python is finalised while
    every extension is alive, and the destructors later find the shared_ptr empty. Done at every
    instantiation, so it stays after the extensions of every FMU instantiated so far. Nothing to do
    for the f16sim export library (it has no such symbol) or outside an FMU (no library loaded).
    """
    if resources is None or not sys.platform.startswith("linux"):
        return
    binary = Path(resources).parent / "binaries" / "linux64" / f"{model_identifier}.so"
    try:  # RTLD_NOLOAD: only the copy the host has already loaded, never a second one
        library = ctypes.CDLL(str(binary), mode=os.RTLD_NOLOAD)
        finalize = library.finalizePythonInterpreter
    except (OSError, AttributeError):
        return
    libc = ctypes.CDLL(None)
    libc.__cxa_atexit.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
    libc.__cxa_atexit(ctypes.cast(finalize, ctypes.c_void_p), None, None)
