"""The FMUs as other tools use them (issue 7): FMU state, reset, several instances, re-instantiation.

Every check here goes through the FMI binary (fmpy's FMU2Slave calls), and every comparison is
exact (numpy.array_equal): the FMUs are deterministic programs, so the same state and the same
inputs must give the same bits; any tolerance would hide a state that was not restored.
"""
from __future__ import annotations

import zipfile

import numpy as np
import pytest
from fmu_harness import FmuInstance, built_fmu, model_variables

from f16sim.fmus.build import FMU_FOLDERS

STEP = 1e-3
# Parameters that make every random process run: moderate turbulence (the environment's noise
# generator and its filters), the IMU's default noise and bias processes.
PARAMETERS = {"Environment": {"turbulence_intensity": 2, "seed": 7}, "Sensors": {"seed": 11},
              "Actuators": {}, "Airframe": {}, "Controller": {}}


def _inputs(instance: FmuInstance) -> list[tuple[str, float]]:
    return [(n, float(v.start)) for n, v in instance.variables.items() if v.causality == "input"]


def _real_outputs(instance: FmuInstance) -> list[str]:
    return [n for n, v in instance.variables.items() if v.causality == "output" and v.type == "Real"]


def _run(instance: FmuInstance, n_steps: int) -> np.ndarray:
    """Step with inputs that vary with time around their start values (deterministic in t); an
    input that starts at 0 moves within [0, 0.02], inside every declared range (throttle: [0, 1])."""
    inputs, outputs = _inputs(instance), _real_outputs(instance)
    record = np.empty((n_steps, len(outputs)))
    for k in range(n_steps):
        t = instance.time
        instance.set({name: start * (1.0 + 0.05 * np.sin(7.0 * t + j)) if start
                      else 0.01 * (1.0 + np.sin(5.0 * t + j)) for j, (name, start) in enumerate(inputs)})
        instance.step(STEP)
        record[k] = instance.get(*outputs)
    return record


def _new(name: str) -> FmuInstance:
    return FmuInstance(built_fmu(name)).initialize(parameters=PARAMETERS[name])


@pytest.mark.parametrize("name", list(FMU_FOLDERS))
def test_capabilities_declared(name):
    root, _, _ = model_variables(built_fmu(name))
    cs = root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true"
    assert cs.get("canSerializeFMUstate") == "true"


@pytest.mark.parametrize("name", list(FMU_FOLDERS))
def test_state_restored_in_place_and_from_bytes(name):
    """Save at t1, run to t2, restore, rerun -> identical; the serialised state, deserialised in a
    second instance of the same FMU, gives the same continuation too (RNG state included)."""
    with _new(name) as first, _new(name) as second:
        _run(first, 40)
        t1 = first.time
        state = first.slave.getFMUstate()
        serialised = first.slave.serializeFMUstate(state)
        continuation = _run(first, 60)
        # The continuation must be a moving record, or equality would prove nothing.
        assert np.ptp(continuation, axis=0).max() > 0

        first.slave.setFMUstate(state)
        first.time = t1
        assert np.array_equal(_run(first, 60), continuation)
        first.slave.setFMUstate(state)  # a state can be restored more than once
        first.time = t1
        assert np.array_equal(_run(first, 60), continuation)

        _run(second, 5)  # a different history, overwritten by the state
        restored = second.slave.deSerializeFMUstate(serialised)
        second.slave.setFMUstate(restored)
        second.time = t1
        assert np.array_equal(_run(second, 60), continuation)
        first.slave.freeFMUstate(state)
        second.slave.freeFMUstate(restored)


@pytest.mark.parametrize("name", ["Environment", "Sensors"])
def test_restored_state_carries_the_random_generator(name):
    """The two FMUs with noise: the continuation after restoring differs from a fresh run with the
    same inputs from the same time on, so the equality above really covers the generator."""
    with _new(name) as inst:
        _run(inst, 40)
        t1 = inst.time
        state = inst.slave.getFMUstate()
        continuation = _run(inst, 60)
        inst.slave.setFMUstate(state)
        inst.time = t1
        again = _run(inst, 60)
        inst.slave.freeFMUstate(state)
    with _new(name) as fresh:
        fresh.time = t1  # same inputs as the continuation, but the generator at its start
        other = _run(fresh, 60)
    assert np.array_equal(again, continuation)
    assert not np.array_equal(other, continuation)


@pytest.mark.parametrize("name", list(FMU_FOLDERS))
def test_reset_reruns_identically(name):
    """fmi2Reset, then the same parameters and inputs: the same run, bit for bit."""
    with _new(name) as inst:
        first = _run(inst, 50)
        inst.slave.reset()
        inst.initialize(parameters=PARAMETERS[name])
        assert np.array_equal(_run(inst, 50), first)


def test_several_instances_interleaved_equal_solo_runs():
    """Two IMUs with different seeds stepped in turn in one process: each equals its solo run
    (no shared state between instances), and the two differ (the seeds act)."""
    def solo(seed):
        with FmuInstance(built_fmu("Sensors")).initialize(parameters={"seed": seed}) as inst:
            return _run(inst, 80)

    a_alone, b_alone = solo(1), solo(2)
    with FmuInstance(built_fmu("Sensors")).initialize(parameters={"seed": 1}) as a, \
            FmuInstance(built_fmu("Sensors")).initialize(parameters={"seed": 2}) as b:
        rows_a, rows_b = [], []
        for _ in range(8):
            rows_a.append(_run(a, 10))
            rows_b.append(_run(b, 10))
    assert np.array_equal(np.vstack(rows_a), a_alone)
    assert np.array_equal(np.vstack(rows_b), b_alone)
    assert not np.array_equal(a_alone, b_alone)


@pytest.mark.parametrize("name", list(FMU_FOLDERS))
def test_free_and_reinstantiate(name):
    """A tool rerunning a simulation: instantiate, run, free, three times in one process."""
    runs = []
    for _ in range(3):
        with _new(name) as inst:
            runs.append(_run(inst, 30))
    assert all(np.array_equal(r, runs[0]) for r in runs[1:])


@pytest.mark.parametrize("name", list(FMU_FOLDERS))
def test_runtime_requirements_stated(name):
    """resources/requirements.txt is a pip requirements file with the packages the FMU imports
    (pythonfmu for the binary, numpy everywhere), and the description says the same."""
    from packaging.requirements import Requirement

    fmu = built_fmu(name)
    with zipfile.ZipFile(fmu) as z:
        text = z.read("resources/requirements.txt").decode()
    requirements = [Requirement(line) for line in text.splitlines() if line and not line.startswith("#")]
    names = {r.name for r in requirements}
    assert {"pythonfmu", "numpy"} <= names
    assert str(next(r for r in requirements if r.name == "pythonfmu").specifier) == "==0.7.0"
    assert "CPython >=3.11" in text
    root, _, _ = model_variables(fmu)
    description = root.get("description")
    assert "Runtime requirements: CPython >=3.11" in description
    assert all(str(r) in description for r in requirements)
