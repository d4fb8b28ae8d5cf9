"""The Environment FMU in isolation: built from source, loaded with fmpy, stepped, compared with the core."""
from __future__ import annotations

import math

import numpy as np
import pytest
from f16sim.fmus.environment.core import (
    OUTPUT_NAMES,
    EnvironmentModel,
    EnvironmentParameters,
)
from f16sim.fmus.environment.turbulence import PARAMETER_NAMES, TurbulenceParameters
from f16sim.orchestrator.cosim.fmu_instance import FmuError
from fmpy import read_model_description
from fmu_harness import FmuInstance, built_fmu, model_variables, run_steps

H = 1e-3
TURBULENCE_OUTPUTS = ["turbulence_u", "turbulence_v", "turbulence_w", "gust_p", "gust_q", "gust_r"]


def inputs(k: int) -> dict[str, float]:
    """A climb through every turbulence regime (low, blended, medium altitude) with varying speed."""
    return {"altitude": 50.0 + 0.4 * k, "airspeed": 180.0 + 40.0 * math.sin(k / 400)}


@pytest.fixture(scope="module")
def environment_fmu():
    return built_fmu("Environment")


def core_record(parameters: dict, n: int) -> np.ndarray:
    """The core on the same parameters and inputs: outputs at t = 0, then after each step."""
    turbulence = TurbulenceParameters(**{k: v for k, v in parameters.items() if k in PARAMETER_NAMES})
    wind = {k: v for k, v in parameters.items() if k not in PARAMETER_NAMES}
    model = EnvironmentModel(EnvironmentParameters(**wind, turbulence=turbulence))
    model.reset(**inputs(0), step_size=H)  # the FMU's stationary draw assumes the suite's 1 ms
    rows = [list(model.outputs.values())]
    for k in range(n):
        model.step(**inputs(k), step_size=H)
        rows.append(list(model.outputs.values()))
    return np.array(rows)


def fmu_record(fmu_path, parameters: dict, n: int) -> np.ndarray:
    with FmuInstance(fmu_path) as fmu:
        fmu.initialize(parameters=parameters, inputs=inputs(0))
        first = np.array([fmu.get(*OUTPUT_NAMES)])
        return np.vstack([first, run_steps(fmu, n, H, list(OUTPUT_NAMES), inputs=lambda k, t: inputs(k))])


def test_model_description_declares_units_descriptions_and_structure(environment_fmu):
    root, variables, by_name = model_variables(environment_fmu)
    outputs = [variables[int(u.get("index")) - 1].get("name") for u in root.find("ModelStructure/Outputs")]
    assert outputs == list(OUTPUT_NAMES)
    expected_units = {"temperature": "K", "pressure": "Pa", "density": "kg/m3", "speed_of_sound": "m/s",
                      "mach": "1", "dynamic_pressure": "Pa", "turbulence_u": "m/s", "gust_q": "rad/s",
                      "wind_down": "m/s", "altitude": "m", "airspeed": "m/s", "wingspan": "m",
                      "wind_direction": "rad", "explicit_length_v": "m", "explicit_sigma_w": "m/s"}
    for name, unit in expected_units.items():
        assert by_name[name].find("Real").get("unit") == unit, name
    altitude = by_name["altitude"]
    assert altitude.get("causality") == "input" and "GEOPOTENTIAL" in altitude.get("description")
    real = altitude.find("Real")
    assert (float(real.get("min")), float(real.get("max"))) == (-5000.0, 84852.0)
    assert float(by_name["airspeed"].find("Real").get("min")) == 0.0
    level = by_name["turbulence_intensity"]
    assert level.get("causality") == "parameter" and level.find("Integer").get("start") == "1"
    assert "0 none, 1 light, 2 moderate, 3 severe" in level.get("description")
    assert by_name["seed"].find("Integer") is not None
    for switch in ("use_explicit_turbulence", "turbulence_stationary_start", "angular_gusts_from_document"):
        assert by_name[switch].find("Boolean") is not None, switch
    assert float(root.find("DefaultExperiment").get("stepSize")) == H


def test_output_start_values_are_the_outputs_after_default_initialisation(environment_fmu):
    md = read_model_description(str(environment_fmu))
    starts = {v.name: float(v.start) for v in md.modelVariables if v.causality == "output"}
    with FmuInstance(environment_fmu) as fmu:
        fmu.initialize()
        got = dict(zip(OUTPUT_NAMES, fmu.get(*OUTPUT_NAMES)))
    assert got == pytest.approx(starts, rel=1e-15, abs=0)  # start values are printed with 16 digits


@pytest.mark.parametrize("parameters", [
    {"turbulence_intensity": 3, "seed": 42, "wind_speed": 8.0, "wind_direction": 2.0, "wingspan": 10.0},
    {"use_explicit_turbulence": True, "explicit_sigma_u": 2.5, "explicit_length_w": 30.0,
     "turbulence_stationary_start": False, "angular_gusts_from_document": True, "seed": 7},
])
def test_fmu_equals_core_bit_for_bit(environment_fmu, parameters):
    n = 2500  # 1000 m of climb: low altitude, the 1000-2000 ft blend and medium altitude
    expected = core_record(parameters, n)
    got = fmu_record(environment_fmu, parameters, n)
    assert np.array_equal(got, expected)
    turbulence = got[:, [OUTPUT_NAMES.index(n) for n in TURBULENCE_OUTPUTS]]
    assert np.all(np.std(turbulence[1:], axis=0) > 0)  # the record really has turbulence in it


def test_two_instances_with_one_seed_are_identical_and_another_seed_differs(environment_fmu):
    records = []
    with FmuInstance(environment_fmu, "a") as a, FmuInstance(environment_fmu, "b") as b, \
            FmuInstance(environment_fmu, "c") as c:
        for fmu, seed in ((a, 5), (b, 5), (c, 6)):
            fmu.initialize(parameters={"seed": seed, "turbulence_intensity": 2}, inputs=inputs(0))
        rows = {fmu: [] for fmu in (a, b, c)}
        for k in range(300):  # interleaved, as a master steps them
            for fmu in (a, b, c):
                fmu.set(inputs(k))
                fmu.step(H)
                rows[fmu].append(fmu.get(*TURBULENCE_OUTPUTS))
        records = [np.array(rows[fmu]) for fmu in (a, b, c)]
    assert np.array_equal(records[0], records[1])
    assert not np.any(records[0] == records[2])


def test_intensity_none_gives_exactly_zero_turbulence(environment_fmu):
    with FmuInstance(environment_fmu) as fmu:
        fmu.initialize(parameters={"turbulence_intensity": 0}, inputs=inputs(0))
        assert fmu.get(*TURBULENCE_OUTPUTS) == [0.0] * 6
        record = run_steps(fmu, 1000, H, TURBULENCE_OUTPUTS, inputs=lambda k, t: inputs(k))
    assert np.all(record == 0.0)


@pytest.mark.parametrize("name, value, message", [
    ("airspeed", -1.0, "airspeed = -1 is outside the allowed range [0, inf) m/s"),
    ("airspeed", math.nan, "airspeed = nan is outside the allowed range [0, inf) m/s"),
    ("altitude", math.nan, "altitude = nan is outside the allowed range [-5000, 84852] m (geopotential)"),
    ("altitude", 1.0e5, "altitude = 100000 is outside the allowed range [-5000, 84852] m (geopotential)"),
    ("altitude", -6000.0, "altitude = -6000 is outside the allowed range"),
])
def test_bad_input_fails_the_step_with_its_name_and_range(environment_fmu, name, value, message):
    with FmuInstance(environment_fmu) as fmu:
        fmu.initialize(inputs=inputs(0))
        run_steps(fmu, 5, H, ["temperature"], inputs=lambda k, t: inputs(k))
        fmu.set({name: value})
        with pytest.raises(FmuError) as err:
            fmu.step(H)
        assert message in str(err.value) and "in the step from t = 0.005 s" in str(err.value)
        with pytest.raises(FmuError, match=name):  # and the instance stays failed
            fmu.set(inputs(0))
            fmu.step(H)


@pytest.mark.parametrize("parameters, initial, message", [
    ({"turbulence_intensity": 7}, {}, "turbulence_intensity = 7 is not an intensity level; allowed: 0 (none)"),
    ({"wingspan": 0.0}, {}, "wingspan = 0 is outside the allowed range (0, inf) m"),
    ({"wind_speed": -3.0}, {}, "wind_speed = -3 is outside the allowed range [0, inf) m/s"),
    ({"seed": -1}, {}, "seed = -1 is outside the allowed range [0, 2147483647]"),
    ({}, {"airspeed": -5.0}, "airspeed = -5 is outside the allowed range [0, inf) m/s"),
    ({}, {"altitude": 9.0e4}, "altitude = 90000 is outside the allowed range"),
])
def test_bad_parameter_or_initial_input_fails_initialisation_with_its_name(environment_fmu, parameters,
                                                                           initial, message):
    with FmuInstance(environment_fmu) as fmu:
        with pytest.raises(FmuError) as err:
            fmu.initialize(parameters=parameters, inputs=initial)
        assert message in str(err.value) and "in initialisation" in str(err.value)
