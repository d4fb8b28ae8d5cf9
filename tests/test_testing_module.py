"""f16sim.orchestrator.testing, the public module for testing one FMU alone: inputs by name with
the suite's command profiles and units, records with units, and checks that fail when they must.

(test_fmu_state.py runs the same checks on every suite FMU, where they must pass.)
"""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from fmu_harness import build_python_fmu, built_fmu

from f16sim.orchestrator import testing
from f16sim.orchestrator.scenario.profiles import ScenarioError

DEG = math.pi / 180

# An FMU that is not deterministic: its output is drawn from a generator seeded by the operating
# system at every initialisation. Every rerun and every reset must be caught.
UNSEEDED = '''
import random

from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Unseeded(Fmi2Slave):
    description = "test FMU: output from an unseeded random generator"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.u, self.y = 0.0, 0.0
        self.register_variable(Real("u", causality=Fmi2Causality.input))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        self._generator = random.Random()  # seeded from os.urandom

    def do_step(self, current_time, step_size):
        self.y = self.u + self._generator.random()
        return True
'''


@pytest.fixture(scope="module")
def unseeded(tmp_path_factory):
    return build_python_fmu(UNSEEDED, tmp_path_factory.mktemp("unseeded"))


def test_a_profile_in_degrees_drives_an_input_in_radians():
    """A constant 2 deg command: the elevator settles at 2 deg, recorded in rad with its unit
    (second order wn 75 rad/s, zeta 0.6: settled to 1e-12 within 1 s; gain 1)."""
    with testing.load_fmu(built_fmu("Actuators")) as fmu:
        rec = testing.record(fmu, duration=1.0, step=1e-3, outputs=["elevator", "elevator_rate"],
                             inputs={"elevator_cmd": testing.command_profile("constant", "deg", value=2.0)})
    assert rec.time[0] == 0.0 and len(rec.time) == 1001 and rec.time[-1] == pytest.approx(1.0)
    assert rec.units == {"elevator": "rad", "elevator_rate": "rad/s"}
    assert rec["elevator"][0] == 0.0
    assert rec["elevator"][-1] == pytest.approx(2 * DEG, abs=1e-12)
    assert rec.array().shape == (1001, 2)


def test_a_scenario_table_and_a_profile_object_give_the_same_bits():
    doublet = {"start": 0.05, "width": 0.1, "amplitude": 3.0}
    records = []
    for given in (testing.command_profile("doublet", "deg", **doublet),
                  {"type": "doublet", "unit": "deg", **doublet}):
        with testing.load_fmu(built_fmu("Actuators")) as fmu:
            records.append(testing.record(fmu, n_steps=300, inputs={"rudder_cmd": given},
                                          outputs=["rudder"]))
    assert np.array_equal(records[0]["rudder"], records[1]["rudder"])
    assert records[0]["rudder"].max() > 2 * DEG and records[0]["rudder"].min() < -2 * DEG  # it moved


def test_a_table_without_unit_is_in_the_input_s_unit_and_rides_on_its_start():
    """Environment airspeed starts at 200 m/s: a 10 m/s step gives 210 m/s, and the dynamic
    pressure output is rho V^2 / 2 of it (eq 43), to round-off."""
    with testing.load_fmu("Environment", build_dir=built_fmu("Environment").parent) as fmu:
        rec = testing.record(fmu, n_steps=20, outputs=["density", "dynamic_pressure"],
                             inputs={"airspeed": {"type": "step", "start": 0.005, "amplitude": 10.0}})
    assert rec["dynamic_pressure"][0] == pytest.approx(0.5 * rec["density"][0] * 200.0**2, rel=1e-14)
    assert rec["dynamic_pressure"][-1] == pytest.approx(0.5 * rec["density"][-1] * 210.0**2, rel=1e-14)
    assert rec.units["dynamic_pressure"] == "Pa"


@pytest.mark.parametrize("inputs, error, message", [
    ({"elevator_cmd": testing.command_profile("constant", "kN", value=1.0)}, ValueError,
     "input elevator_cmd: the profile is in 'N', the input takes 'rad'"),
    ({"elevator_cmd": {"type": "step", "unit": "furlong", "start": 0, "amplitude": 1}}, ValueError,
     "input elevator_cmd: unit = 'furlong': expected the input's unit 'rad' or one of deg"),
    ({"elevator": 0.1}, KeyError, "'elevator' is a output, not an input"),
    ({"flap_cmd": 0.1}, KeyError, "has no variable 'flap_cmd'"),
    ({"elevator_cmd": {"type": "doublet", "unit": "deg", "start": 0, "width": -1, "amplitude": 1}},
     ScenarioError, "width = -1.0: expected > 0 s"),
])
def test_bad_inputs_are_refused_by_name(inputs, error, message):
    with testing.load_fmu(built_fmu("Actuators")) as fmu:
        with pytest.raises(error, match=re.escape(message)):
            testing.record(fmu, n_steps=1, inputs=inputs)


def test_loading_refuses_an_unknown_fmu_by_name():
    with pytest.raises(FileNotFoundError, match="Autopilot: no such FMU file, and not one of the suite's"):
        testing.load_fmu("Autopilot")


def test_a_refused_initialisation_frees_the_instance_and_raises_the_fmu_s_message():
    with pytest.raises(testing.FmuError, match="elevator_wn = -1 is outside the allowed range"):
        testing.load_fmu(built_fmu("Actuators"), parameters={"elevator_wn": -1.0})


def test_assert_parameter_refused_fails_on_an_accepted_value_and_on_the_wrong_message():
    fmu = built_fmu("Actuators")
    testing.assert_parameter_refused(fmu, "elevator_wn", -1.0, "elevator_wn = -1 is outside the allowed range")
    with pytest.raises(AssertionError, match="elevator_wn = 50.0 was accepted at initialisation"):
        testing.assert_parameter_refused(fmu, "elevator_wn", 50.0, "anything")
    with pytest.raises(AssertionError, match="but the message lacks 'elevator_wn must be positive'"):
        testing.assert_parameter_refused(fmu, "elevator_wn", -1.0, "elevator_wn must be positive")


def test_the_checks_catch_an_fmu_that_is_not_deterministic(unseeded):
    with pytest.raises(AssertionError, match=r"Unseeded.fmu: run 2 differs from run 1: y after step 1"):
        testing.assert_bit_identical_rerun(unseeded, n_steps=10)
    with pytest.raises(AssertionError, match=r"Unseeded.fmu: after fmi2Reset the run differs: y after step 1"):
        testing.assert_reset_reruns(unseeded, n_steps=10)
    with pytest.raises(AssertionError, match="does not declare canGetAndSetFMUstate"):
        testing.assert_state_round_trip(unseeded)


def test_a_check_on_a_record_that_does_not_move_refuses_to_pass():
    """No inputs: the actuators rest at zero, and equal zeros would prove nothing."""
    with pytest.raises(AssertionError, match="no output moved, so equality would prove nothing"):
        testing.assert_bit_identical_rerun(built_fmu("Actuators"), inputs={}, n_steps=20)
    rows = testing.assert_bit_identical_rerun(built_fmu("Actuators"), n_steps=20)  # exciting_inputs
    assert np.ptp(rows, axis=0).max() > 0


def test_exciting_inputs_stay_inside_the_declared_ranges():
    """The Airframe's throttle is declared in [0, 1] and starts at 0; every input's values over
    10 s stay inside its [min, max]."""
    with testing.load_fmu(built_fmu("Airframe")) as fmu:
        functions = testing.exciting_inputs(fmu)
        assert set(functions) == {n for n, v in fmu.variables.items() if v.causality == "input"}
        for name, f in functions.items():
            v = fmu.variables[name]
            values = np.array([f(t) for t in np.arange(0.0, 10.0, 1e-2)])
            assert np.ptp(values) > 0, name
            assert v.min is None or values.min() >= float(v.min), name
            assert v.max is None or values.max() <= float(v.max), name
