"""Runs every compiled kernel through its physics once; prints the numbers (exactly, as float hex).

    F16SIM_KERNELS=plain python tests/kernel_runs.py        (or compiled)

tests/test_kernels.py runs this script on both paths, each in its own interpreter (the path is
chosen at import), and compares the outputs bit for bit. The inputs reach every branch the
kernels have: turbulence, wind and all six controls on the airframe (the document's data set and
NASA's, a model pickled and restored mid-run, the derivative at a state set from outside; the
round-Earth model on WGS-84 and on a sphere, the same way, and the flat Earth's geodetic outputs);
altitude and airspeed changes and several noise blocks in the environment; sample-and-hold and
noise blocks crossed every few steps in the IMU; rate limits, position stops and both delay
models in the actuators; the FMI steps of the Sensors, Actuators, Environment and Airframe cores on a values
block (step_block), the flat Earth's geodetic outputs written into it.
"""
from __future__ import annotations

import json
import math
import pickle
import sys

H = 1e-3
STEPS = 1500


def airframe() -> list[float]:
    from f16sim.fmus.airframe.core import DEFAULT_INPUTS, INPUT_NAMES, AirframeModel, document_scenario_commands
    from f16sim.fmus.airframe.nasa_f16 import nasa_f16_aircraft

    commands = document_scenario_commands(1.225)
    base = [commands.get(n, d) for n, d in zip(INPUT_NAMES, DEFAULT_INPUTS)]
    values = []
    for model, steps in ((AirframeModel(inputs=base), STEPS), (AirframeModel(nasa_f16_aircraft(), inputs=base), 300)):
        for k in range(steps):
            t = k * H
            inputs = list(base)
            for i, name in enumerate(INPUT_NAMES[:15]):  # controls, turbulence, gusts, wind
                inputs[i] += 0.02 * math.sin((i + 1) * 3.0 * t)
            inputs[INPUT_NAMES.index("throttle")] = 0.5 + 0.3 * math.sin(2.0 * t)
            model.step(inputs, H if k % 7 else 2.5 * H)  # sub-stepped steps too
            values += model.output_values()
            if k == steps // 2:  # an FMU state: the model pickled and restored (core.pxd's C fields)
                model = pickle.loads(pickle.dumps(model))
        # The derivative at a state set from outside (trim and linearisation do so), and the
        # inputs and state read back.
        model.state = [v * 1.01 for v in model.state]
        values += model.derivative(model.state) + list(model.inputs) + model.state
    return values + round_earth()


def round_earth() -> list[float]:
    """The round-Earth model (round_earth.py, common/earth.py) on WGS-84 and on a non-rotating
    sphere, with the same varying inputs, sub-stepped steps, an FMU state mid-run and the
    derivative at a state set from outside."""
    from f16sim.fmus.airframe.aircraft import document_aircraft
    from f16sim.fmus.airframe.aircraft_data import F16_DOCUMENT
    from f16sim.fmus.airframe.core import DEFAULT_INPUTS, INPUT_NAMES, InitialCondition, document_scenario_commands
    from f16sim.fmus.airframe.round_earth import RoundEarthAirframeModel
    from f16sim.fmus.common import earth

    commands = document_scenario_commands(1.225)
    base = [commands.get(n, d) for n, d in zip(INPUT_NAMES, DEFAULT_INPUTS)]
    values = []
    for planet in (earth.wgs84(), earth.sphere(rotation_rate=0.0)):
        model = RoundEarthAirframeModel(document_aircraft(F16_DOCUMENT), InitialCondition(psi=0.7, z_D=-500.0),
                                        planet, earth.GeodeticOrigin(0.6, -1.1), base)
        for k in range(600):
            t = k * H
            inputs = list(base)
            for i, name in enumerate(INPUT_NAMES[:15]):  # controls, turbulence, gusts, wind
                inputs[i] += 0.02 * math.sin((i + 1) * 3.0 * t)
            model.step(inputs, H if k % 7 else 2.5 * H)
            values += model.output_values()
            if k == 300:
                model = pickle.loads(pickle.dumps(model))
        model.state = [v * 1.0001 for v in model.state]
        values += model.derivative(model.state) + list(model.inputs) + model.state
        values += earth.ecef_to_geodetic(planet, 1e6, -2e6, 5.5e6)
    # The flat Earth's geodetic outputs (earth_option.py) along a flat core's flight.
    from f16sim.fmus.airframe.core import AirframeModel
    from f16sim.fmus.airframe.earth_option import FlatGeodesy, output_values

    flat = AirframeModel(inputs=base)
    geodesy = pickle.loads(pickle.dumps(FlatGeodesy(earth.GeodeticOrigin(-0.4, 2.0), 9.81)))
    for k in range(300):
        flat.step(base, H)
        values += output_values(flat, geodesy)
    return values


def environment() -> list[float]:
    from f16sim.fmus.environment.core import EnvironmentModel, EnvironmentParameters
    from f16sim.fmus.environment.turbulence import MODERATE, TurbulenceParameters

    values = []
    for low in (False, True):  # medium/high and low-altitude scales
        model = EnvironmentModel(EnvironmentParameters(
            wind_speed=5.0, wind_direction=0.3,
            turbulence=TurbulenceParameters(turbulence_intensity=MODERATE, seed=3)))
        altitude = 100.0 if low else 5000.0
        model.reset(altitude, 200.0, H)
        for k in range(STEPS):  # crosses the 1024-row noise block
            model.step(altitude + 0.5 * k, 200.0 + 10.0 * math.sin(k * H), H)
            values += model.outputs.values()
    return values


def sensors() -> list[float]:
    from f16sim.fmus.sensors.core import InertialMeasurementUnit

    values = []
    for period, block in ((0.0, 64), (0.004, 5)):
        imu = InertialMeasurementUnit(seed=7, initial_specific_force=(0.0, 0.0, -9.81),
                                      sample_period=period, block_size=block)
        for k in range(STEPS):
            t = k * H
            imu.step((0.3 * math.sin(3 * t), -0.2, -9.81 + math.cos(7 * t)),
                     (0.1 * math.sin(2 * t), 0.02, -0.05 * t), H)
            values += imu.measured + imu.bias_truth
    return values


def actuators() -> list[float]:
    from f16sim.fmus.actuators.core import PADE, TRANSPORT, ActuatorSystem

    values = []
    for model in (PADE, TRANSPORT):
        system = ActuatorSystem(delay_model=model)
        system.reset_to_commands([0.0, 0.0, 0.0, 0.0, 0.0, 50e3])
        for k in range(STEPS):
            square = 1.0 if (k // 200) % 2 else -1.0  # steps beyond the stops, at the rate limit
            system.step([0.6 * square, 0.1 * math.sin(0.01 * k), -0.2 * square, 0.3 * square,
                         0.05, 80e3 + 60e3 * square], H)
            values += system.positions + system.rates
    return values


def step_block() -> list[float]:
    """The Sensors, Actuators, Environment and Airframe cores' FMI steps (step_block) on a values
    block laid out as their facades lay it out (common/exchange.py): inputs read from its first
    slots, outputs written into the slots after them; the flat Earth's geodetic outputs the same."""
    from f16sim.fmus.actuators.core import PADE, TABLE_1, TRANSPORT, ActuatorSystem
    from f16sim.fmus.actuators.core import block_layout as actuator_layout
    from f16sim.fmus.airframe import core as airframe_core
    from f16sim.fmus.airframe.earth_option import ALL_OUTPUT_NAMES, FlatGeodesy
    from f16sim.fmus.common.earth import GeodeticOrigin
    from f16sim.fmus.common.exchange import new_block
    from f16sim.fmus.environment.core import INPUT_NAMES, OUTPUT_NAMES, EnvironmentModel, EnvironmentParameters
    from f16sim.fmus.environment.turbulence import SEVERE, TurbulenceParameters
    from f16sim.fmus.sensors.core import InertialMeasurementUnit
    from f16sim.fmus.sensors.core import block_layout as imu_layout

    values = []
    imu = InertialMeasurementUnit(seed=5, sample_period=0.002, block_size=7)
    inputs, outputs = imu_layout([(axis.params, axis.axis) for axis in imu.axes])
    block = new_block(len(inputs) + len(outputs))
    imu.write_block(block)
    for k in range(STEPS):
        for i in range(len(inputs)):
            block[i] = (i - 2.5) * math.sin((i + 1) * k * H)
        imu.step_block(block, H)
        values += block[len(inputs):].tolist()
    for model in (PADE, TRANSPORT):
        system = ActuatorSystem(delay_model=model)
        inputs, outputs = actuator_layout(TABLE_1)
        block = new_block(len(inputs) + len(outputs))
        system.write_block(block)
        for k in range(STEPS):
            square = 1.0 if (k // 150) % 2 else -1.0  # beyond the stops, at the rate limit
            for i in range(len(inputs)):
                block[i] = (0.5 * square + 0.1 * math.sin(i * k * H)) * (1e5 if i == 5 else 1.0)
            system.step_block(block, H)
            values += block[len(inputs):].tolist()
    for altitude in (50.0, 400.0, 9000.0):  # low, between low and medium, medium/high scales
        environment = EnvironmentModel(EnvironmentParameters(
            turbulence=TurbulenceParameters(turbulence_intensity=SEVERE, seed=9)))
        environment.reset(altitude, 150.0, H)
        block = new_block(len(INPUT_NAMES) + len(OUTPUT_NAMES))
        environment.write_block(block)
        for k in range(STEPS // 3):
            block[0], block[1] = altitude + 0.3 * k, 150.0 + 20.0 * math.sin(k * H)
            environment.step_block(block, H)
            values += block[len(INPUT_NAMES):].tolist()
    airframe = airframe_core.AirframeModel()
    geodesy = FlatGeodesy(GeodeticOrigin(), airframe.gravity)
    names = airframe_core.INPUT_NAMES + ALL_OUTPUT_NAMES
    block = new_block(len(names))
    for i, value in enumerate(airframe_core.DEFAULT_INPUTS):
        block[i] = value
    airframe.write_block(block)
    geodesy.write_block(block)
    for k in range(STEPS // 3):
        for name, value in (("elevator", -0.04 + 0.01 * math.sin(k * H * 7)), ("thrust", 2e4),
                            ("turbulence_w", math.sin(k * H * 3)), ("gust_q", 0.01 * math.cos(k * H))):
            block[names.index(name)] = value
        airframe.step_block(block, H)
        geodesy.write_block(block)
        values += block[len(airframe_core.INPUT_NAMES):].tolist()
    return values


def main() -> None:
    from f16sim.fmus import kernels

    runs = {"airframe": airframe, "environment": environment, "sensors": sensors, "actuators": actuators,
            "step_block": step_block}
    report = {name: [float(v).hex() for v in run()] for name, run in runs.items()}
    report["kernels"] = kernels.in_process().kind
    names = {f"f16sim.fmus.{r[:-3].replace('/', '.')}" for rs in kernels.KERNEL_MODULES.values() for r in rs}
    report["files"] = {name: sys.modules[name].__file__ for name in sorted(names)}  # all imported above
    json.dump(report, sys.stdout)


if __name__ == "__main__":
    main()
