"""The FMI frame every FMU of the suite stands on: pythonfmu's Fmi2Slave, completed.

pythonfmu 0.7.0 writes no units, no min/max, and an incomplete ModelStructure. `SuiteSlave` adds:

- variables declared by role (`declare_parameter`, `declare_input`, `declare_output`), each with
  its SI unit and a description (both required) and min/max where physics bounds it; parameters
  fixed, or tunable where a facade reads them at every step (`tunable=True`);
- `UnitDefinitions` with the FMI base-unit exponents of every unit used (see units.py; a facade
  whose units come from a model file declares others with `declare_unit`);
- outputs with initial="exact", and a ModelStructure whose Outputs and InitialUnknowns follow the
  FMI 2.0 rules (section 2.2.8);
- a DefaultExperiment with the suite's 1 ms step;
- the FMI 2.0 co-simulation state machine (`Phase`): each call is allowed only in the states the
  standard allows it in, and an output, or a fixed parameter after initialisation, cannot be set;
  a refused call changes nothing, logs why (naming the call or the variable) and answers fmi2Error;
- fmi2DoStep takes a step size 0 < h <= the model's largest step (`largest_step`: finite, and at
  most MAX_INTERNAL_STEPS internal steps), answers fmi2Warning for a step that logged a warning,
  and fmi2Discard for a step the model could not complete;
- error reporting that survives every host: a `ModelError` raised by a core during initialisation
  or a step is sent through the FMU's logger with status fmi2Error and the message first (pythonfmu
  turns an escaping exception into fmi2Fatal with an empty category, which some hosts drop).
  Refused parameters fail fmi2ExitInitializationMode with fmi2Error; a failed step returns
  fmi2Discard, and every later step is refused with the message again: the instance is failed.
  Each method answers with an `FmiAnswer`, the fmi2Status the f16sim export library returns; with
  pythonfmu's library (which only tests do_step's answer for truth and ignores the others) a
  refused call is logged and changes nothing, and a refused step is fmi2Discard.
- with pythonfmu's own export library (the fallback of fmus/export), the exit fix that library
  lacks (`_finalize_pythonfmu_first`).
- FMU state (fmi2GetFMUstate/SetFMUstate/SerializeFMUstate, built with canGetAndSetFMUstate and
  canSerializeFMUstate): the state is everything the facade holds (see `_get_fmu_state`), the FMI
  state machine's phase included; it is marked with the build (`BUILD`) and refused by any other.

A facade subclasses SuiteSlave, declares its variables in __init__, builds its physics core from the
parameter values in `initialize_model()` and advances it in `step_model()`. It holds no physics.
"""
from __future__ import annotations

import copy
import ctypes
import importlib.machinery
import math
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
from .exchange import BlockVariable, new_block
from .steps import COMMUNICATION_STEP
from .units import BASE_UNIT_EXPONENTS

# The most internal steps one communication step may take: 1000 s at the cores' 1 ms, seconds of
# computing for a compiled core, not hours. A longer step is refused before it starts (a
# step of 1e300 s would never end), so the host can take a shorter one.
MAX_INTERNAL_STEPS = 10**6

# The build this code belongs to: the digest-named package of the FMU (fmus/build.py), "f16sim"
# in process. An FMU state carries it and is refused by any other build.
BUILD = __name__.partition(".")[0]
_STATE_HEADER = b"f16sim FMU state of "  # the serialised form: header, BUILD, newline, pickle


class FmiAnswer(int):
    """What a frame method answers: an fmi2Status (its int value, returned by the f16sim export
    library). Its truth is what pythonfmu's library makes of a do_step answer: true when the step
    was taken (fmi2OK, fmi2Warning), false otherwise (fmi2Discard)."""
    __slots__ = ()

    def __bool__(self) -> bool:
        return self <= _TAKEN  # int's comparison: this runs at every step a Python host makes

    def __repr__(self) -> str:
        return f"FmiAnswer({Fmi2Status(int(self)).name})"


_TAKEN = int(Fmi2Status.warning)  # the worst answer of a step that was taken
OK, WARNING, DISCARD, ERROR = (FmiAnswer(s) for s in (Fmi2Status.ok, Fmi2Status.warning,
                                                        Fmi2Status.discard, Fmi2Status.error))


class Phase:
    """The states of the FMI 2.0 co-simulation state machine (standard section 4.2.4) an instance
    can be in, and what each allows."""
    INSTANTIATED = "instantiated (before fmi2EnterInitializationMode)"
    INITIALIZATION = "in initialization mode"
    STEPPING = "initialised (stepping)"
    FAILED = "failed (its initialisation or a step failed)"
    TERMINATED = "terminated"

    # call -> the phases it is allowed in (the getters, the FMU state functions, fmi2Reset and
    # fmi2FreeInstance are allowed in every phase)
    CALLS = {"fmi2SetupExperiment": (INSTANTIATED,), "fmi2EnterInitializationMode": (INSTANTIATED,),
             "fmi2ExitInitializationMode": (INITIALIZATION,), "fmi2DoStep": (STEPPING,),
             "fmi2Terminate": (STEPPING, FAILED)}
    # causality -> the phases a variable of it can be set in (parameters before initialisation,
    # a tunable one while stepping too: `_tunable_now`; an output is computed by the FMU: its
    # start value is its value after initialisation)
    SETTABLE = {Fmi2Causality.parameter: (INSTANTIATED, INITIALIZATION),
                Fmi2Causality.input: (INSTANTIATED, INITIALIZATION, STEPPING)}


class SuiteSlave(Fmi2Slave):
    """pythonfmu slave with units, ranges, complete ModelStructure and logged errors."""

    default_experiment = DefaultExperiment(start_time=0.0, step_size=COMMUNICATION_STEP)
    # The third-party packages the facade's code imports at run time (import names, which are
    # also their pip names), and {package: when} for those only some parameter values need. Each
    # facade states its own; the build reads them from its source (fmus/build.py,
    # declared_requirements) into resources/requirements.txt and the check at instantiation
    # (common/requirements.py). tests/test_host_setup.py holds them to what a run imports.
    requires: tuple[str, ...] = ()
    requires_for: dict[str, str] = {}

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._type_attributes: dict[str, dict[str, str]] = {}  # name -> unit/min/max of its type element
        self._real_names: dict[int, str] = {}  # value reference -> attribute, for get/set_real
        self._causality: dict[str, Fmi2Causality] = {}  # variable name -> its causality
        self._tunable: set[str] = set()  # the parameters that can be set while stepping too
        self._units: dict[str, dict[str, int]] = {}  # units a facade declares beyond BASE_UNIT_EXPONENTS
        # The names of the variables that can be set now (Phase.SETTABLE): one set object for the
        # instance's life, updated in place, which the f16sim library reads for fmi2SetReal.
        self._settable: set[str] = set()
        # The values block (common/exchange.py): one C double per Real input and output, laid out
        # by `exchange_block`; variable name -> slot, value reference -> slot, and one byte per
        # slot, 1 while its variable can be set (kept with `_settable`; the f16sim library reads
        # both buffers). One object each for the instance's life: the library holds their memory.
        self._values = new_block(0)
        self._slots: dict[str, int] = {}
        self._real_slots: dict[int, int] = {}
        self._settable_slots = bytearray()
        # The block as the facade's compiled cores take it (their modules' `block_view`, made once:
        # common/exchange.py), by the facade's name for each; not part of the FMU state.
        self._views: dict[str, object] = {}
        self._failure: Optional[str] = None
        self._phase = Phase.INSTANTIATED
        self._largest_step = 0.0  # s, the longest step allowed now (_enter)
        # Everything in the instance dict from here on (variable values, the physics core, the
        # facade's bookkeeping, `_failure`, `_phase`, `_largest_step`) is the FMU state; these
        # names are the frame's own.
        self._frame_attributes = (frozenset(vars(self)) - {"_failure", "_phase", "_largest_step"}
                                  | {"_frame_attributes"})
        _finalize_pythonfmu_first(self.resources, type(self).__name__)
        _import_from_this_extraction(self.resources)
        foreign = _kernels_for_another_python(self.resources)
        if foreign:
            self.log(f"the compiled kernels ({', '.join(foreign)}) are built for another CPython than "
                     f"this {sys.version.split()[0]}: their plain-Python modules beside them run "
                     f"instead (the same results, slower)", Fmi2Status.ok, "logAll")

    # -- declaring variables -------------------------------------------------------------------
    def declare_parameter(self, name: str, start, unit: str, description: str,
                          min: float | None = None, max: float | None = None,
                          tunable: bool = False) -> None:
        """A fixed parameter (set before initialisation), or with `tunable` one that can also be
        set between steps (the facade reads it at each step). Real, Integer, Boolean or String by
        `start`."""
        if tunable:
            self._tunable.add(name)
        self._declare(name, start, unit, description, Fmi2Causality.parameter,
                      Fmi2Variability.tunable if tunable else Fmi2Variability.fixed, None, min, max)

    def declare_unit(self, name: str, exponents: dict[str, int]) -> None:
        """A unit beyond those of fmus/common/units.py, by its FMI base-unit exponents (a facade
        whose units come from a model file); one name, one set of exponents."""
        known = BASE_UNIT_EXPONENTS.get(name, self._units.get(name))
        if known is not None and known != exponents:
            raise ValueError(f"unit {name!r}: exponents {exponents} differ from {known}")
        self._units[name] = dict(exponents)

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
            if unit not in BASE_UNIT_EXPONENTS and unit not in self._units:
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
        self._causality[name] = causality
        if self._phase in Phase.SETTABLE.get(causality, ()) or self._tunable_now(name):
            self._settable.add(name)

    def exchange_block(self, inputs: tuple | None = None, outputs: tuple | None = None) -> None:
        """Lay out the values block (common/exchange.py): slot i holds inputs[i], slot
        len(inputs) + j outputs[j]; by default the Real inputs, then the Real outputs, in their
        declaration order. A core's own order (its INPUT_NAMES, OUTPUT_NAMES) is given to it here,
        and must name every Real input and output declared, each once. Called once, after the
        declarations; each variable's value moves from the instance dictionary into its slot, and
        its name reads and writes the slot from then on (BlockVariable)."""
        if self._slots:
            raise ValueError("the values block is laid out already")
        declared = {causality: [n for n, c in self._causality.items()
                                if c == causality and self._real(n)]
                    for causality in (Fmi2Causality.input, Fmi2Causality.output)}
        layout = []
        for causality, given in ((Fmi2Causality.input, inputs), (Fmi2Causality.output, outputs)):
            names = declared[causality] if given is None else list(given)
            if sorted(names) != sorted(declared[causality]):
                raise ValueError(f"the values block's {causality.name}s {names} are not the Real "
                                 f"{causality.name}s declared, each once: {declared[causality]}")
            layout += names
        vrs = {name: vr for vr, name in self._real_names.items()}
        block = new_block(len(layout))
        cls = type(self)
        for slot, name in enumerate(layout):
            block[slot] = self.__dict__.pop(name)
            self._slots[name] = slot
            self._real_slots[vrs[name]] = slot
            if not isinstance(cls.__dict__.get(name), BlockVariable):
                setattr(cls, name, BlockVariable(name))
        self._values = block
        self._settable_slots = bytearray(len(layout))
        self._enter(self._phase)

    def _real(self, name: str) -> bool:
        return name in self._real_names.values()

    # -- setting variables: called by pythonfmu's library for every fmi2Set<Type>; the f16sim
    # library writes the values block itself for a variable whose slot is settable now
    # (`_settable_slots`, fmus/export), and calls set_real for the others, which refuses them here --
    def get_real(self, vrs):
        names = self._real_names
        try:
            return [float(getattr(self, names[vr])) for vr in vrs]
        except KeyError as exc:
            raise TypeError(f"Variable with valueReference={exc.args[0]} is not of type Real!") from None

    def set_real(self, vrs, values) -> FmiAnswer:
        return self._set("fmi2SetReal", Real, vrs, values)

    def set_integer(self, vrs, values) -> FmiAnswer:
        return self._set("fmi2SetInteger", Integer, vrs, values)

    def set_boolean(self, vrs, values) -> FmiAnswer:
        return self._set("fmi2SetBoolean", Boolean, vrs, values)

    def set_string(self, vrs, values) -> FmiAnswer:
        return self._set("fmi2SetString", String, vrs, values)

    def _set(self, call: str, kind: type, vrs, values) -> FmiAnswer:
        """Set every value, or, if one of the variables cannot be set now, none (logged why)."""
        names = []
        for vr in vrs:
            variable = self.vars.get(vr)
            if not isinstance(variable, kind):
                raise TypeError(f"Variable with valueReference={vr} is not of type {kind.__name__}!")
            name = variable.name
            if name not in self._settable:
                return self._refuse(f"{call}: {name} {self._why_not_settable(name)}; nothing was set")
            names.append(name)
        for name, value in zip(names, values):
            setattr(self, name, value)
        return OK

    def _why_not_settable(self, name: str) -> str:
        causality = self._causality[name]
        if causality == Fmi2Causality.output:
            return ("is an output: the FMU computes it (its start value is its value after "
                    "initialisation), it cannot be set")
        if (causality == Fmi2Causality.parameter and name not in self._tunable
                and self._phase in Phase.SETTABLE[Fmi2Causality.input]):
            return ("is a fixed parameter: it can be set only before fmi2ExitInitializationMode "
                    f"(the instance is {self._phase})")
        if self._phase == Phase.FAILED and self._failure is not None:
            return f"cannot be set: the instance failed: {self._failure}"
        return f"cannot be set: the instance is {self._phase}"

    def _enter(self, phase: str) -> None:
        """Go to `phase` of the FMI state machine; the variables settable there become settable."""
        self._phase = phase
        # the longest step allowed now: none outside the stepping phase, so that one comparison
        # in do_step covers the phase and the step size (the internal step is fixed from here on)
        self._largest_step = min(self.largest_step(), sys.float_info.max) if phase == Phase.STEPPING else 0.0
        self._settable.clear()
        self._settable.update(name for name, causality in self._causality.items()
                              if phase in Phase.SETTABLE.get(causality, ()) or self._tunable_now(name))
        flags, settable = self._settable_slots, self._settable
        for name, slot in self._slots.items():
            flags[slot] = name in settable

    def _tunable_now(self, name: str) -> bool:
        """A tunable parameter while stepping (FMI 2.0: settable in Initialized too)."""
        return self._phase == Phase.STEPPING and name in self._tunable

    def _refuse(self, message: str) -> FmiAnswer:
        """Refuse the call being made: logged with fmi2Error, nothing changed."""
        self.log(message, Fmi2Status.error)
        return ERROR

    def _allowed(self, call: str) -> bool:
        """True if `call` is allowed in the current phase; else logs why it is refused."""
        if self._phase in Phase.CALLS[call]:
            return True
        if self._phase == Phase.FAILED and self._failure is not None:
            self.log(f"{call} refused: the instance failed: {self._failure}", Fmi2Status.error)
        else:
            allowed = " or ".join(Phase.CALLS[call])
            self.log(f"{call} is not allowed now: the instance is {self._phase}; FMI 2.0 allows it "
                     f"only when it is {allowed}", Fmi2Status.error)
        return False

    # -- modelDescription ----------------------------------------------------------------------
    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        root = super().to_xml(model_options)
        variables = root.find("ModelVariables")
        for scalar in variables:
            scalar[0].attrib.update(self._type_attributes[scalar.get("name")])  # <Real>/<Integer>

        units = SubElement(Element("x"), "UnitDefinitions")
        for unit in sorted({a["unit"] for a in self._type_attributes.values() if "unit" in a}):
            exponents = {k: str(v) for k, v in BASE_UNIT_EXPONENTS.get(unit, self._units.get(unit, {})).items()}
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

    def setup_experiment(self, start_time: float, stop_time: float | None,
                         tolerance: float | None) -> FmiAnswer:
        return OK if self._allowed("fmi2SetupExperiment") else ERROR

    def enter_initialization_mode(self) -> FmiAnswer:
        if not self._allowed("fmi2EnterInitializationMode"):
            return ERROR
        self._enter(Phase.INITIALIZATION)
        return OK

    def exit_initialization_mode(self) -> FmiAnswer:
        """fmi2Error if the core refused the parameters or initial inputs; logged why."""
        if not self._allowed("fmi2ExitInitializationMode"):
            return ERROR
        try:
            self.initialize_model()
        except Exception as exc:
            self._fail(exc, "initialisation")
            return ERROR
        self._enter(Phase.STEPPING)
        return OK

    def largest_step(self) -> float:
        """The longest communication step (s) the model takes: MAX_INTERNAL_STEPS of its internal
        step (`internal_step`), or any finite step if it takes each step whole."""
        internal = self.internal_step()
        return math.inf if internal is None else MAX_INTERNAL_STEPS * internal

    def internal_step(self) -> float | None:
        """The longest internal step (s) a facade sub-steps a communication step into (after
        initialisation), or None if it takes a communication step in one piece."""
        return None

    def do_step(self, current_time: float, step_size: float) -> FmiAnswer:
        if not 0.0 < step_size <= self._largest_step:  # 0 outside the stepping phase; NaN and inf fail
            if not self._allowed("fmi2DoStep"):
                return ERROR  # before initialisation, after a failure (said again), or terminated
            largest = self.largest_step()
            allowed = f"(0, {largest:g}] s" if largest < math.inf else "(0, inf) s"
            return self._refuse(f"fmi2DoStep: step size = {step_size!r} s is outside the allowed "
                                f"range {allowed}; the instance is unchanged")
        logged = len(self.log_queue)
        try:
            self.step_model(current_time, step_size)
        except Exception as exc:
            self._fail(exc, f"the step from t = {current_time:.6g} s")
            return DISCARD
        if len(self.log_queue) == logged:  # the usual step: nothing logged
            return OK
        warned = any(m.status == Fmi2Status.warning for m in self.log_queue[logged:])
        return WARNING if warned else OK

    def terminate(self) -> FmiAnswer:
        if not self._allowed("fmi2Terminate"):
            return ERROR
        self._enter(Phase.TERMINATED)
        return OK

    def _fail(self, exc: Exception, stage: str) -> None:
        """Remember and log why the instance failed: a model error as is, a bug with its traceback."""
        if isinstance(exc, ModelError):
            message = f"{exc} (in {stage})"
        else:
            message = (f"{type(exc).__name__}: {exc} (internal error in {stage})\n"
                       f"{traceback.format_exc()}")
        self._failure = message
        self._enter(Phase.FAILED)
        self.log(message, Fmi2Status.error)


    # -- FMU state (called by pythonfmu's binary) --------------------------------------------------
    # The state is the whole dynamic content of the instance: a copy of the values block (every
    # Real input and output; restored in place, as the f16sim library holds its memory), and in
    # one deep copy every other FMI variable's value, the physics core (filter states, delay
    # lines, integrator state, numpy Generators with their bit-generator state, buffered noise
    # blocks and the position in them), and the facade's flags (failure, warnings given). One
    # copy of all of it keeps the references
    # between them (the actuators' output table points into the core's channels) and leaves
    # nothing for a facade to forget, and the phase of the FMI state machine (a state saved
    # before initialisation takes the instance back there). A state can be restored any number
    # of times: restoring copies it again. fmi2Reset: the f16sim library sets the state taken at
    # instantiation (a new slave only if that state could not be taken), pythonfmu's library
    # constructs a new slave.
    def _get_fmu_state(self) -> dict:
        return {"fmu": type(self).__name__, "build": BUILD, "block": new_block(0) + self._values,
                "attributes": copy.deepcopy({k: v for k, v in vars(self).items()
                                             if k not in self._frame_attributes})}

    def _set_fmu_state(self, state: dict) -> FmiAnswer:
        if not isinstance(state, dict) or (state.get("fmu"), state.get("build")) != (type(self).__name__, BUILD):
            return self._refuse("fmi2SetFMUstate: " + _not_this_build(
                f"the state of {state.get('fmu')!r} of build {state.get('build')!r}"
                if isinstance(state, dict) else f"a {type(state).__name__}", type(self).__name__))
        block = state.get("block")
        if block is None or len(block) != len(self._values):
            return self._refuse(f"fmi2SetFMUstate: the state holds {len(block or ())} values of "
                                f"inputs and outputs, {type(self).__name__} has {len(self._values)}")
        attributes = copy.deepcopy(state["attributes"])
        self._values[:] = block  # in place: the f16sim library holds the block's memory
        # Exactly the saved state: an attribute made since it was taken (a core built at
        # initialisation, when the state is from before) goes, as it was not there then.
        for name in [k for k in vars(self) if k not in self._frame_attributes and k not in attributes]:
            delattr(self, name)
        vars(self).update(attributes)
        self._enter(self._phase)  # the phase saved: what can be set follows it
        return OK

    # Serialised with pickle, not JSON: the state holds numpy arrays and Generators, which pickle
    # restores bit for bit. A header names the build; bytes of another build (or none) are
    # refused before they are unpickled. This guards against mistakes, not attacks: a header can
    # be written by anyone, and unpickling bytes from elsewhere can run code (docs/security.md).
    @staticmethod
    def _fmu_state_to_bytes(state: dict) -> bytes:
        return _STATE_HEADER + BUILD.encode() + b"\n" + pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @classmethod
    def _fmu_state_from_bytes(cls, state: bytes) -> dict:
        data = bytes(state)
        header, _, pickled = data.partition(b"\n")
        if header != _STATE_HEADER + BUILD.encode():
            saved = (repr(header[len(_STATE_HEADER):][:80].decode("utf-8", "replace"))
                     if header.startswith(_STATE_HEADER) else "no f16sim build (not an f16sim FMU state)")
            raise ValueError(_not_this_build(f"bytes of {saved}", cls.__name__))
        return pickle.loads(pickled)

    # The f16sim export library calls, beyond pythonfmu's public Fmi2Slave API (the constructor,
    # the FMI methods, `log`), only methods defined in this frame: the four FMU state methods
    # above and this one, which pythonfmu 0.7.0 also has (private; its library calls it too).
    def _get_log_queue(self) -> list:
        """The messages `log` queued since the last FMI call, which the library sends to the host."""
        return self.log_queue

    def unit_of(self, name: str) -> str | None:
        """The declared unit of a Real variable (None for other types)."""
        return self._type_attributes.get(name, {}).get("unit")

    # -- helpers for facades -----------------------------------------------------------------------
    def values(self, names) -> list:
        """Current values of the named variables (facade-side bulk read)."""
        return [getattr(self, n) for n in names]


def _not_this_build(what: str, this: str) -> str:
    return (f"{what} cannot be set in {this} of build {BUILD!r}: an FMU state restores only into "
            "the FMU, of the same sources, that saved it")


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


def _kernels_for_another_python(resources: str | None) -> list[str]:
    """The compiled kernel modules of this FMU that this interpreter cannot load: their file name
    carries another CPython's ABI tag (core.cpython-311-x86_64-linux-gnu.so in a 3.12), so Python
    imports the .py beside each instead (fmus/kernels.py)."""
    root = __name__.partition(".")[0]
    if resources is None or root == "f16sim":
        return []
    package = Path(resources) / root
    loadable = set(importlib.machinery.EXTENSION_SUFFIXES)
    return sorted(f.relative_to(package).as_posix() for f in package.rglob("*.cpython-*.so")
                  if "." + f.name.split(".", 1)[1] not in loadable)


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
