"""The Actuators FMU in isolation: built from source, loaded with fmpy, stepped, compared with the core."""
from __future__ import annotations

import math

import numpy as np
import pytest
from f16sim.fmus.actuators.core import (
    CHANNEL_NAMES,
    PADE,
    TABLE_1,
    TRANSPORT,
    ActuatorSystem,
)
from f16sim.orchestrator.cosim.fmu_instance import FmuError
from fmu_harness import (
    FmuInstance,
    assert_parameter_refused,
    built_fmu,
    model_variables,
    run_steps,
)

DEG = math.pi / 180
H = 1e-3
OUTPUTS = [n for c in CHANNEL_NAMES for n in (c, f"{c}_rate")]


def doublet_commands(k: int) -> list[float]:
    """A command history that exercises every regime: small moves, rate limit, position stop."""
    t = k * H
    surface = 2 * DEG if t < 0.05 else (40 * DEG if t < 0.45 else -10 * DEG)
    return [surface, -surface, 0.5 * surface, 0.3 * surface, -0.3 * surface,
            20e3 if t < 0.1 else 130e3]


@pytest.fixture(scope="module")
def actuators_fmu():
    return built_fmu("Actuators")


def test_model_description_declares_units_descriptions_and_structure(actuators_fmu):
    root, variables, by_name = model_variables(actuators_fmu)
    outputs = [int(u.get("index")) for u in root.find("ModelStructure/Outputs")]
    assert [variables[i - 1].get("name") for i in outputs] == OUTPUTS
    assert by_name["elevator"].find("Real").get("unit") == "rad"
    assert by_name["thrust_rate"].find("Real").get("unit") == "N/s"
    assert float(by_name["elevator_wn"].find("Real").get("min")) == 0.0
    assert float(by_name["elevator_position_max"].find("Real").get("start")) == pytest.approx(25 * DEG)


@pytest.mark.parametrize("transport", [False, True])
def test_fmu_equals_core_bit_for_bit(actuators_fmu, transport):
    n = 700
    core = ActuatorSystem(TABLE_1, TRANSPORT if transport else PADE)
    core.reset_to_commands(doublet_commands(0))
    expected = np.empty((n, 12))
    for k in range(n):
        core.step(doublet_commands(k), H)
        expected[k] = [x for pr in zip(core.positions, core.rates) for x in pr]

    commands = [f"{c}_cmd" for c in CHANNEL_NAMES]
    with FmuInstance(actuators_fmu) as fmu:
        fmu.initialize(parameters={"transport_delay": transport},
                       inputs=dict(zip(commands, doublet_commands(0))))
        got = run_steps(fmu, n, H, OUTPUTS, inputs=lambda k, t: dict(zip(commands, doublet_commands(k))))
    assert np.array_equal(got, expected)
    # The record really reached the rate limit and the position stop.
    assert np.isclose(np.abs(got[:, 1]).max(), 80 * DEG)
    assert got[:, 0].max() == 25 * DEG  # aileron held at its stop, exactly


def test_starts_at_rest_at_first_command_and_parameters_apply(actuators_fmu):
    with FmuInstance(actuators_fmu) as fmu:
        fmu.initialize(parameters={"elevator_position_max": 10 * DEG},
                       inputs={"elevator_cmd": -3 * DEG, "thrust_cmd": 40e3})
        assert fmu.get("elevator", "elevator_rate", "thrust") == [-3 * DEG, 0.0, 40e3]
        fmu.set({"elevator_cmd": 30 * DEG})
        for _ in range(1000):
            fmu.step(H)
        assert fmu.value("elevator") == 10 * DEG  # the overridden stop, exactly
    with FmuInstance(actuators_fmu) as fmu:
        fmu.initialize(parameters={"initial_position_from_command": False,
                                   "rudder_initial_position": 5 * DEG})
        run_steps(fmu, 10, H, ["rudder"], inputs=lambda k, t: {"rudder_cmd": 5 * DEG})
        assert fmu.get("rudder", "rudder_rate") == pytest.approx([5 * DEG, 0.0], abs=1e-15)


@pytest.mark.parametrize("parameter, value, expected", [
    ("elevator_wn", -1.0, "elevator_wn = -1 is outside the allowed range (0, inf) rad/s"),
    ("aileron_zeta", -0.1, "aileron_zeta = -0.1 is outside the allowed range [0, inf)"),
    ("thrust_delay", -0.01, "thrust_delay = -0.01 is outside the allowed range [0, inf) s"),
    ("rudder_position_min", 1.0, "rudder_position_max = 0.436332 is outside the allowed range"),
])
def test_non_physical_parameter_is_refused_with_its_name_value_and_range(actuators_fmu, parameter,
                                                                         value, expected):
    assert_parameter_refused(actuators_fmu, parameter, value, expected)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_command_is_an_fmi_error_naming_the_input(actuators_fmu, bad):
    with FmuInstance(actuators_fmu) as fmu:
        fmu.initialize()
        fmu.step(H)
        fmu.set({"nozzle_pitch_cmd": bad})
        with pytest.raises(FmuError, match=r"nozzle_pitch_cmd = (nan|inf|-inf) is not a finite number; "
                                           r"allowed: any finite value, clipped to \[-0.261799, 0.261799\] rad"):
            fmu.step(H)
        assert fmu.messages[-1].status == "ERROR" and fmu.messages[-1].category == "logStatusError"
