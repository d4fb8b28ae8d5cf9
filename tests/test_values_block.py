"""Each FMU instance's values block (fmus/common/exchange.py): one C double per Real input and
output, laid out in the core's order, read and written by name through the facade's attributes,
settable as the FMI state machine says, and carried by the FMU state.

The facades are used in this process (the f16sim export library reads the same block; the FMI
side is tests/test_fmi_rules.py, tests/test_fmu_state.py and tests/test_master.py). Every
comparison is exact: a slot holds the double that was written, nothing is computed.
"""
from __future__ import annotations

import pytest
from pythonfmu import Fmi2Causality, Real

from f16sim.fmus.actuators.core import TABLE_1
from f16sim.fmus.actuators.core import block_layout as actuator_layout
from f16sim.fmus.airframe.core import INPUT_NAMES as AIRFRAME_INPUTS
from f16sim.fmus.airframe.earth_option import ALL_OUTPUT_NAMES as AIRFRAME_OUTPUTS
from f16sim.fmus.common.fmi_frame import ERROR, SuiteSlave
from f16sim.fmus.environment import core as environment
from f16sim.fmus.registry import DAVEML_FMUS, FMU_FOLDERS, facade_class
from f16sim.fmus.sensors.core import AXES
from f16sim.fmus.sensors.core import block_layout as imu_layout
from f16sim.fmus.sensors.parameters import SENSORS

# The layout each core steps on: its inputs, then its outputs, in its own order.
CORE_LAYOUTS = {
    "Airframe": AIRFRAME_INPUTS + AIRFRAME_OUTPUTS,
    "Environment": environment.INPUT_NAMES + environment.OUTPUT_NAMES,
    "Actuators": sum(actuator_layout(TABLE_1), ()),
    "Sensors": sum(imu_layout([(p, a) for p in SENSORS for a in AXES]), ()),
}


def _facade(name: str) -> SuiteSlave:
    return facade_class(name)(instance_name=name, resources=None)


def _real(slave: SuiteSlave, causality) -> list[str]:
    return [v.name for v in slave.vars.values() if isinstance(v, Real) and v.causality == causality]


def _by_slot(slave: SuiteSlave) -> list[str]:
    return sorted(slave._slots, key=slave._slots.get)


@pytest.mark.parametrize("name", list(FMU_FOLDERS) + list(DAVEML_FMUS))
def test_every_real_input_and_output_has_one_slot(name):
    """The block holds exactly the declared Real inputs, then the Real outputs, one slot each;
    the parameters stay attributes."""
    slave = _facade(name)
    inputs, outputs = _real(slave, Fmi2Causality.input), _real(slave, Fmi2Causality.output)
    by_slot = _by_slot(slave)
    assert sorted(by_slot[:len(inputs)]) == sorted(inputs)
    assert sorted(by_slot[len(inputs):]) == sorted(outputs)
    assert len(slave._values) == len(by_slot) == len(inputs) + len(outputs)
    assert {slave.vars[vr].name: slot for vr, slot in slave._real_slots.items()} == slave._slots
    parameters = _real(slave, Fmi2Causality.parameter)
    assert all(p in vars(slave) and p not in slave._slots for p in parameters)


@pytest.mark.parametrize("name", list(CORE_LAYOUTS))
def test_the_block_is_laid_out_in_the_cores_order(name):
    assert tuple(_by_slot(_facade(name))) == CORE_LAYOUTS[name]


@pytest.mark.parametrize("name", list(FMU_FOLDERS) + list(DAVEML_FMUS))
def test_a_name_reads_and_writes_its_slot(name):
    """By name (getattr/setattr, get_real, values) a variable is its slot, and its name is no
    longer in the instance dictionary."""
    slave = _facade(name)
    for k, (variable, slot) in enumerate(slave._slots.items()):
        assert variable not in vars(slave)
        setattr(slave, variable, 0.25 + k)
        assert slave._values[slot] == 0.25 + k
        slave._values[slot] = -1.5 * k
        assert getattr(slave, variable) == -1.5 * k
    vrs = list(slave._real_slots)
    assert slave.get_real(vrs) == [slave._values[slave._real_slots[vr]] for vr in vrs]
    names = list(slave._slots)
    assert slave.values(names) == [slave._values[slave._slots[n]] for n in names]


@pytest.mark.parametrize("name", list(FMU_FOLDERS))
def test_the_settable_bytes_follow_the_state_machine(name):
    """One byte per slot, 1 exactly while its variable can be set (the frame's `_settable`):
    an input until it fails or terminates, an output never."""
    slave = _facade(name)
    inputs = set(_real(slave, Fmi2Causality.input))

    def settable() -> set[str]:
        assert {n for n, s in slave._slots.items() if slave._settable_slots[s]} == (
            slave._settable & set(slave._slots))
        return {n for n, s in slave._slots.items() if slave._settable_slots[s]}

    assert settable() == inputs
    slave.setup_experiment(0.0, None, None)
    slave.enter_initialization_mode()
    assert settable() == inputs
    slave.exit_initialization_mode()
    assert settable() == inputs
    assert slave.do_step(0.0, 1e-3)
    slave.terminate()
    assert settable() == set()


def test_the_fmu_state_restores_the_block_in_place():
    """fmi2SetFMUstate writes the saved values into the same block (whose memory the export
    library holds) and the run goes on bit for bit as from the moment it was saved."""
    slave = _facade("Airframe")
    slave.setup_experiment(0.0, None, None)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    block = slave._values
    elevator = slave._slots["elevator"]
    for k in range(20):
        block[elevator] = -0.04 + 1e-3 * k
        assert slave.do_step(k * 1e-3, 1e-3)
    state, saved = slave._get_fmu_state(), block.tolist()
    runs = []
    for _ in range(2):
        for k in range(20, 40):
            block[elevator] = -0.04 + 1e-3 * k
            assert slave.do_step(k * 1e-3, 1e-3)
        runs.append(block.tolist())
        slave._set_fmu_state(state)
        assert slave._values is block and block.tolist() == saved
    assert runs[0] == runs[1] and runs[0] != saved


class _Small(SuiteSlave):
    """Two inputs and an output, laid out by the test."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.declare_input("a", 1.0, "m", "input a")
        self.declare_input("b", 2.0, "m", "input b")
        self.declare_output("y", 3.0, "m", "output y")

    def initialize_model(self) -> None:
        pass

    def step_model(self, current_time: float, step_size: float) -> None:
        self.y = self.a + self.b


@pytest.mark.parametrize("inputs, outputs, named", [
    (("a",), ("y",), "['a']"),  # b left out
    (("a", "b", "b"), ("y",), "['a', 'b', 'b']"),  # b twice
    (("a", "y"), ("b",), "['a', 'y']"),  # an output among the inputs
])
def test_a_layout_that_is_not_the_declared_variables_is_refused(inputs, outputs, named):
    slave = _Small(instance_name="small", resources=None)
    with pytest.raises(ValueError, match=__import__("re").escape(named)):
        slave.exchange_block(inputs, outputs)
    assert len(slave._values) == 0 and slave._slots == {}


def test_a_facade_stepping_by_name_steps_on_its_slots():
    """The default layout is the declaration order; a facade that computes by name (as the
    controller does) reads and writes the slots; a state with another number of values is
    refused."""
    slave = _Small(instance_name="small", resources=None)
    slave.exchange_block()
    assert _by_slot(slave) == ["a", "b", "y"] and slave._values.tolist() == [1.0, 2.0, 3.0]
    slave.setup_experiment(0.0, None, None)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    slave._values[1] = 4.5
    assert slave.do_step(0.0, 1e-3)
    assert slave._values.tolist() == [1.0, 4.5, 5.5]
    state = slave._get_fmu_state()
    state["block"] = state["block"][:2]
    assert slave._set_fmu_state(state) == ERROR
    assert "holds 2 values" in slave.log_queue[-1].msg
