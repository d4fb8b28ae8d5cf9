"""The Sensors FMU in isolation: built from source, loaded with fmpy, stepped, compared with the core."""
from __future__ import annotations

import math

import numpy as np
import pytest
from f16sim.fmus.sensors.core import (
    AXES,
    InertialMeasurementUnit,
    accelerometer,
    gyroscope,
)
from f16sim.orchestrator.cosim.fmu_instance import FmuError
from fmpy import simulate_fmu
from fmu_harness import (
    FmuInstance,
    assert_parameter_refused,
    built_fmu,
    model_variables,
    run_steps,
)

H = 1e-3
INPUTS = [f"specific_force_{a}" for a in AXES] + [f"angular_rate_{a}" for a in AXES]
MEASURED = [f"{n}_measured" for n in INPUTS]
BIASES = [f"{s}_bias_{a}_truth" for s in ("accel", "gyro") for a in AXES]
SCALES = [f"{s}_scale_factor_{a}_truth" for s in ("accel", "gyro") for a in AXES]
OUTPUTS = MEASURED + BIASES + SCALES


def true_inputs(k: int) -> list[float]:
    """A manoeuvre: 1 g plus a pull-up doublet, a roll, and sines up to 20 Hz (t = k h)."""
    t = k * H
    pull = 20.0 if 0.2 < t < 0.5 else 0.0
    return [0.5 * math.sin(2 * math.pi * 3 * t), 0.1 * math.sin(2 * math.pi * 20 * t),
            -9.81 - pull, 1.5 if t > 0.3 else 0.0, 0.2 * math.cos(5 * t), -0.01 * t]


@pytest.fixture(scope="module")
def sensors_fmu():
    return built_fmu("Sensors")


def test_model_description_units_defaults_and_structure(sensors_fmu):
    root, variables, by_name = model_variables(sensors_fmu)
    # Noise PSDs carry units with integer exponents: (m/s^2)^2/Hz = m^2/s^3, (rad/s)^2/Hz = rad^2/s.
    units = {u.get("name"): u.find("BaseUnit").attrib for u in root.find("UnitDefinitions")}
    assert units["m2/s3"] == {"m": "2", "s": "-3"} and units["rad2/s"] == {"rad": "2", "s": "-1"}
    outputs = [int(u.get("index")) for u in root.find("ModelStructure/Outputs")]
    assert [variables[i - 1].get("name") for i in outputs] == OUTPUTS
    assert [v.get("name") for v in variables if v.get("causality") == "input"] == INPUTS

    def start(name):
        return float(by_name[name].find("*").get("start"))

    def unit(name):
        return by_name[name].find("Real").get("unit")

    # Every section 10.3 parameter, with the document's value (SPEC "Sensors") and its SI unit.
    document = {
        "accel_wn": (100.0, "rad/s"), "accel_zeta": (0.7, "1"),
        "accel_scale_factor_tolerance": (0.005, "1"), "accel_bias_time_constant": (300.0, "s"),
        "accel_bias_sigma": (0.01, "m/s2"), "accel_noise_psd": (0.001**2, "m2/s3"),
        "gyro_time_constant": (0.01, "s"), "gyro_scale_factor_tolerance": (0.002, "1"),
        "gyro_bias_time_constant": (300.0, "s"), "gyro_bias_sigma": (0.001, "rad/s"),
        "gyro_noise_psd": (1e-4**2, "rad2/s"),
    }
    for name, (value, u) in document.items():
        assert by_name[name].get("causality") == "parameter"
        assert (start(name), unit(name)) == (pytest.approx(value, rel=1e-15), u), name
    assert start("accel_delay") == start("gyro_delay") == 0.002  # assumed default (README)
    assert start("output_sample_period") == 0.0
    assert unit("specific_force_x_measured") == "m/s2" and unit("angular_rate_z") == "rad/s"
    assert float(by_name["accel_bias_sigma"].find("Real").get("min")) == 0.0


@pytest.mark.parametrize("parameters", [
    {},
    {"seed": 123, "use_explicit_scale_factor": True, "accel_scale_factor_y": 1.01,
     "gyro_scale_factor_z": 0.98, "output_sample_period": 0.005, "accel_delay": 0.003,
     "gyro_delay": 0.0, "gyro_noise_psd": 4e-8, "accel_wn": 80.0},
], ids=["defaults", "explicit-K-sample-and-hold"])
def test_fmu_equals_core_bit_for_bit(sensors_fmu, parameters):
    n = 2000
    p = dict(parameters)
    explicit = None
    if p.get("use_explicit_scale_factor"):
        explicit = [p.get(f"{s}_scale_factor_{a}", 1.0) for s in ("accel", "gyro") for a in AXES]
    core = InertialMeasurementUnit(
        accelerometer(wn=p.get("accel_wn", 100.0), delay=p.get("accel_delay", 0.002)),
        gyroscope(noise_psd=p.get("gyro_noise_psd", 1e-8), delay=p.get("gyro_delay", 0.002)),
        seed=p.get("seed", 10), initial_specific_force=true_inputs(0)[:3],
        initial_angular_rate=true_inputs(0)[3:], scale_factors=explicit,
        sample_period=p.get("output_sample_period", 0.0))
    expected = np.empty((n + 1, 18))
    expected[0] = core.measured + core.bias_truth + core.scale_factors
    for k in range(n):
        u = true_inputs(k)
        core.step(u[:3], u[3:], H)
        expected[k + 1] = core.measured + core.bias_truth + core.scale_factors

    with FmuInstance(sensors_fmu) as fmu:
        fmu.initialize(parameters=parameters, inputs=dict(zip(INPUTS, true_inputs(0))))
        initial = fmu.get(*OUTPUTS)
        got = run_steps(fmu, n, H, OUTPUTS, inputs=lambda k, t: dict(zip(INPUTS, true_inputs(k))))
    assert np.array_equal(np.vstack([initial, got]), expected)
    if not parameters:
        # The record is a real measurement, with noise of the documented size: after t = 0.5 s the
        # z input is constant, so step-to-step changes of specific_force_z_measured are noise
        # differences, std sqrt(2) N / sqrt(h) = 0.0447 m/s^2. 500 differences (MA(1), rho = -1/2):
        # se of the std sqrt((1 + 2 rho^2) / (2 n)) = 3.9 %; 4 se = 16 %.
        steady = got[1500:, 2]
        assert np.std(np.diff(steady)) == pytest.approx(math.sqrt(2) * 0.001 / math.sqrt(H), rel=0.16)
    if explicit:
        assert list(got[0, 12:]) == explicit  # K as set, exactly
        # Sample and hold at 5 ms: samples at steps 5, 10, ...; the accelerometer (delay 3 steps)
        # shows them at steps 8, 13, ..., the gyroscope (no delay) at steps 5, 10, ... got[i] is
        # after step i + 1, so np.diff index i (got[i + 1] vs got[i]) changes at step i + 2.
        for column, delay_steps in ((0, 3), (3, 0)):
            changes = np.flatnonzero(np.diff(got[:, column])) + 2  # step numbers of the changes
            assert set(changes % 5) == {delay_steps % 5}
            assert len(changes) == len(range(5 + delay_steps, n + 1, 5))


def test_fmpy_simulate_fmu_gives_the_same_record_as_the_suite_host(sensors_fmu):
    """Another master (fmpy's own simulate_fmu, which steps by differences of communication points,
    jittered by ulps) gives the same outputs, bit for bit (SPEC: identical under every master)."""
    n, inputs = 600, dict(zip(INPUTS, [0.2, -0.1, -9.81, 0.05, 0.0, -0.02]))
    result = simulate_fmu(str(sensors_fmu), stop_time=n * H, step_size=H, output_interval=H,
                          start_values=inputs, output=MEASURED + BIASES)
    assert len(result) == n + 1 and result["time"][-1] == pytest.approx(n * H)
    with FmuInstance(sensors_fmu) as fmu:
        fmu.initialize(inputs=inputs)
        ours = np.vstack([fmu.get(*MEASURED, *BIASES),
                          run_steps(fmu, n, H, MEASURED + BIASES)])
    assert np.array_equal(np.column_stack([result[name] for name in MEASURED + BIASES]), ours)


@pytest.mark.parametrize("parameter, value, expected", [
    ("accel_bias_sigma", -0.01, "accel_bias_sigma = -0.01 is outside the allowed range [0, inf) m/s2"),
    ("gyro_bias_time_constant", 0.0, "gyro_bias_time_constant = 0 is outside the allowed range (0, inf] s"),
    ("accel_bias_time_constant", -300.0,
     "accel_bias_time_constant = -300 is outside the allowed range (0, inf] s"),
    ("gyro_noise_psd", -1e-8, "gyro_noise_psd = -1e-08 is outside the allowed range [0, inf) rad2/s"),
    ("accel_wn", 0.0, "accel_wn = 0 is outside the allowed range (0, inf) rad/s"),
    ("gyro_time_constant", -0.01, "gyro_time_constant = -0.01 is outside the allowed range (0, inf) s"),
    ("accel_scale_factor_tolerance", 1.5,
     "accel_scale_factor_tolerance = 1.5 is outside the allowed range [0, 1)"),
    ("seed", -4, "seed = -4 is outside the allowed range [0, 2.14748e+09]"),
])
def test_non_physical_parameter_is_an_fmi_error_naming_it(sensors_fmu, parameter, value, expected):
    assert_parameter_refused(sensors_fmu, parameter, value, expected)


def test_explicit_scale_factor_must_be_positive(sensors_fmu):
    with FmuInstance(sensors_fmu) as fmu:
        with pytest.raises(FmuError, match=r"gyro_scale_factor_x = -1 is outside the allowed range \(0, inf\)"):
            fmu.initialize(parameters={"use_explicit_scale_factor": True, "gyro_scale_factor_x": -1.0})


@pytest.mark.parametrize("parameter, value, step, expected", [
    ("gyro_delay", 0.0015, H,
     "gyro_delay = 0.0015 s is outside the allowed values 0, 0.001, 0.002, 0.003, ... s "
     "(whole multiples of the step h = 0.001 s)"),
    ("accel_delay", 0.002, 0.004,  # the default 2 ms delay is no multiple of a 4 ms step
     "accel_delay = 0.002 s is outside the allowed values 0, 0.004, 0.008, 0.012, ... s"),
    ("output_sample_period", 0.0025, H, "output_sample_period = 0.0025 s is outside the allowed values"),
])
def test_delay_or_sample_period_not_a_whole_number_of_steps_is_an_fmi_error(
        sensors_fmu, parameter, value, step, expected):
    with FmuInstance(sensors_fmu) as fmu:
        fmu.initialize(parameters={parameter: value})  # the step is known only at the first step
        with pytest.raises(FmuError) as err:
            fmu.step(step)
        assert expected in str(err.value)


@pytest.mark.parametrize("name", ["specific_force_y", "angular_rate_x"])
@pytest.mark.parametrize("bad", [math.nan, -math.inf])
def test_non_finite_input_is_an_fmi_error_naming_it(sensors_fmu, name, bad):
    with FmuInstance(sensors_fmu) as fmu:
        fmu.initialize()
        fmu.step(H)
        fmu.set({name: bad})
        with pytest.raises(FmuError, match=rf"{name} = {bad} is not a finite number; "
                                           r"allowed: any finite value in (m/s2|rad/s)"):
            fmu.step(H)
        assert fmu.messages[-1].status == "ERROR" and fmu.messages[-1].category == "logStatusError"
