"""The round-Earth equations of motion (fmus/airframe/round_earth.py) against invariants: energy and
angular momentum of a drag-free body on a non-rotating sphere, torque-free rotation, a body held at
rest on the rotating WGS-84 Earth, the flat-Earth core in the limit of a very large sphere."""
from __future__ import annotations

import copy
import dataclasses
import math

import pytest

from f16sim.fmus.airframe import earth_option, round_earth
from f16sim.fmus.airframe.aircraft import document_aircraft
from f16sim.fmus.airframe.aircraft_data import F16_DOCUMENT
from f16sim.fmus.airframe.core import (DEFAULT_INPUTS, INPUT_NAMES, OUTPUT_NAMES, AirframeModel,
                                       InitialCondition, quaternion_from_euler)
from f16sim.fmus.common import earth

NAMES = OUTPUT_NAMES + round_earth.GEODETIC_OUTPUT_NAMES
DOCUMENT = document_aircraft(F16_DOCUMENT)


def _inputs(**values) -> tuple[float, ...]:
    given = dict(zip(INPUT_NAMES, DEFAULT_INPUTS)) | values
    return tuple(given[name] for name in INPUT_NAMES)


VACUUM = _inputs(density=0.0)  # no air: no aerodynamic loads


def _outputs(model) -> dict[str, float]:
    return dict(zip(NAMES, model.output_values()))


def _energy_and_momentum(model, gm):
    vx, vy, vz, *_, x, y, z = model.state
    r = math.sqrt(x * x + y * y + z * z)
    return (0.5 * (vx * vx + vy * vy + vz * vz) - gm / r,
            (y * vz - z * vy, z * vx - x * vz, x * vy - y * vx))


def test_drag_free_body_on_a_non_rotating_sphere_keeps_its_energy_and_angular_momentum():
    """A point in the 1/r^2 field, 100 s at 10 ms steps on a suborbital arc (V 7 km/s, climbing):
    specific energy and angular momentum are constants of the motion. RK4's error at
    omega dt = 1e-5 is far below rounding: 1e-11 relative (both ~1e7 .. 1e10 in size)."""
    planet = earth.sphere(rotation_rate=0.0)
    model = round_earth.RoundEarthAirframeModel(
        DOCUMENT, InitialCondition(airspeed=7000.0, alpha=0.0, theta=0.2, z_D=-10000.0), planet,
        inputs=VACUUM, max_internal_step=0.01)
    e0, h0 = _energy_and_momentum(model, planet.gm)
    for _ in range(10000):
        model.step(VACUUM, 0.01)
    e1, h1 = _energy_and_momentum(model, planet.gm)
    assert _outputs(model)["altitude"] > 100e3  # it went somewhere
    assert e1 == pytest.approx(e0, rel=1e-11)
    assert h1 == pytest.approx(h0, rel=1e-11)


def test_torque_free_tumbling_keeps_the_inertial_angular_momentum_and_the_rotational_energy():
    """The document's inertia (Ixz != 0) tumbling at about 1 rad/s, 5 s at 1 ms in vacuum:
    H_i = C_bi^T J omega and omega . J omega / 2 are constant (RK4 at omega dt = 1e-3: 1e-9)."""
    model = round_earth.RoundEarthAirframeModel(
        DOCUMENT, InitialCondition(p=0.8, q=-0.5, r=0.6), earth.wgs84(), inputs=VACUUM)
    ac = DOCUMENT

    def invariants():
        _, _, _, p, q, r, q0, q1, q2, q3, *_ = model.state
        h_b = (ac.Ixx * p - ac.Ixz * r, ac.Iyy * q, ac.Izz * r - ac.Ixz * p)
        c = round_earth.matrix_of_quaternion(q0, q1, q2, q3)
        h_i = tuple(c[i] * h_b[0] + c[3 + i] * h_b[1] + c[6 + i] * h_b[2] for i in range(3))
        return h_i, 0.5 * (p * h_b[0] + q * h_b[1] + r * h_b[2])

    h0, t0 = invariants()
    for _ in range(5000):
        model.step(VACUUM, 0.001)
    h1, t1 = invariants()
    assert h1 == pytest.approx(h0, rel=1e-9, abs=1e-9 * max(map(abs, h0)))
    assert t1 == pytest.approx(t0, rel=1e-9)
    # The quaternion relative to NED (an output) is the Euler angles' quaternion, and of unit norm.
    out = _outputs(model)
    q_ned = [out[k] for k in ("q0", "q1", "q2", "q3")]
    q_euler = quaternion_from_euler(out["phi"], out["theta"], out["psi"])
    sign = 1.0 if q_ned[0] * q_euler[0] >= 0 else -1.0
    assert q_ned == pytest.approx([sign * v for v in q_euler], abs=1e-12)
    assert math.fsum(v * v for v in q_ned) == pytest.approx(1.0, abs=1e-14)


def test_a_body_held_at_rest_on_the_rotating_earth_stays_at_rest_and_its_imu_sees_earth_rate():
    """At 45 deg N, 100 m on WGS-84, the nozzle turned to thrust along body -z, the body's z axis along
    the plumb line, the thrust holding it against gravitation and the centrifugal term, body rates = the Earth's rate: for 60 s the body stays where it is
    (1e-5 m: rounding of ECI coordinates of 6e6 m over 6000 steps), its attitude relative to NED
    does not change (1e-12 rad), the gyro truth p, q, r is the Earth's rate in body axes and the
    accelerometer truth minus the local effective gravity (1e-12)."""
    planet = earth.wgs84()
    lat, lon, height = math.radians(45.0), math.radians(10.0), 100.0
    origin = earth.GeodeticOrigin(lat, lon)
    omega = planet.rotation_rate
    x, y, z = earth.geodetic_to_ecef(planet, lat, lon, height)
    g = earth.gravitation(planet, x, y, z)
    g_eff = (g[0] + omega ** 2 * x, g[1] + omega ** 2 * y, g[2])  # gravitation + centrifugal, ECEF
    c_en = earth.ned_to_ecef_matrix(lat, lon)
    g_n = [sum(c_en[k][i] * g_eff[k] for k in range(3)) for i in range(3)]  # C_ne g_eff
    # Body z along g_eff (the plumb line): psi = phi = 0, theta from its north and down components.
    assert abs(g_n[1]) < 1e-12
    theta = math.atan2(g_n[0], g_n[2])
    c_bn = round_earth.matrix_of_quaternion(*quaternion_from_euler(0.0, theta, 0.0))
    omega_n = (omega * math.cos(lat), 0.0, -omega * math.sin(lat))
    rates = [sum(c_bn[3 * i + k] * omega_n[k] for k in range(3)) for i in range(3)]
    sphere_ac = dataclasses.replace(DOCUMENT, Ixx=1000.0, Iyy=1000.0, Izz=1000.0, Ixz=0.0,
                                    engine_x=0.0)
    support = sphere_ac.mass * math.sqrt(sum(v * v for v in g_n))
    inputs = _inputs(density=0.0, thrust=support, nozzle_pitch=-math.pi / 2)
    model = round_earth.RoundEarthAirframeModel(
        sphere_ac, InitialCondition(airspeed=0.0, alpha=0.0, theta=theta, z_D=-height,
                                    p=rates[0], q=rates[1], r=rates[2]),
        planet, origin, inputs=inputs, max_internal_step=0.01)
    start = _outputs(model)
    for _ in range(6000):
        model.step(inputs, 0.01)
    end = _outputs(model)
    moved = math.dist([start[f"position_ecef_{a}"] for a in "xyz"], [end[f"position_ecef_{a}"] for a in "xyz"])
    assert moved < 1e-5
    assert math.hypot(*(end[f"velocity_ecef_{a}"] for a in "xyz")) < 1e-6
    assert end["altitude"] == pytest.approx(height, abs=1e-5)
    assert (end["latitude"], end["longitude"]) == pytest.approx((lat, lon), abs=1e-12)
    assert [end[k] for k in ("phi", "theta", "psi")] == pytest.approx([0.0, theta, 0.0], abs=1e-12)
    assert [end[k] for k in ("p", "q", "r")] == pytest.approx(rates, abs=1e-15)
    specific_force = [end[f"specific_force_{a}"] for a in "xyz"]
    assert specific_force == pytest.approx([-sum(c_bn[3 * i + k] * g_n[k] for k in range(3))
                                            for i in range(3)], abs=1e-12)


def test_on_a_very_large_sphere_the_round_earth_model_flies_as_the_flat_one():
    """A non-rotating sphere of radius R = 1e10 m whose gravitation at the start is the flat model's
    g: 2 s of the document's set-up with wind, turbulence and gust inputs agree with the flat core
    to the curvature's effects, which shrink as 1/R (V^2 t / R = 8e-6 m/s, 400 m / R = 4e-8 rad of
    frame tilt; the rounding of ECI coordinates of 1e10 m, 2e-6 m a step): 2e-4 m, 1e-7 rad,
    1e-5 m/s. The same loads, wind rotation and Euler angles as the flat model, on both Earths."""
    radius = 1e10
    g = 9.80665
    planet = earth.Planet(radius, 0.0, g * (radius + 1000.0) ** 2, 0.0, 0.0)
    inputs = _inputs(elevator=-0.04, thrust=15000.0, aileron=0.01, rudder=-0.005,
                     turbulence_u=1.0, turbulence_v=-0.5, turbulence_w=0.3, gust_p=0.01,
                     wind_north=3.0, wind_east=-4.0, wind_down=0.5)
    initial = InitialCondition(psi=0.4, phi=0.1, z_D=-1000.0)
    flat = AirframeModel(DOCUMENT, initial, g, inputs)
    flat_names = OUTPUT_NAMES
    rnd = round_earth.RoundEarthAirframeModel(DOCUMENT, initial, planet, inputs=inputs)
    for _ in range(2000):
        flat.step(inputs, 0.001)
        rnd.step(inputs, 0.001)
    a, b = dict(zip(flat_names, flat.output_values())), _outputs(rnd)
    for key in ("x_N", "y_E", "z_D", "altitude"):
        assert b[key] == pytest.approx(a[key], abs=2e-4), key
    for key in ("phi", "theta", "psi", "alpha", "beta", "flight_path_angle", "course_angle",
                "velocity_bank_angle", "p", "q", "r"):
        assert b[key] == pytest.approx(a[key], abs=1e-7), key
    for key in ("airspeed", "u", "v", "w", "velocity_north", "velocity_east", "velocity_down"):
        assert b[key] == pytest.approx(a[key], abs=1e-5), key
    assert b["gravity_down"] == pytest.approx(g, rel=1e-5)


def test_a_copied_model_continues_bit_identically():
    """An FMU state (pickle/deepcopy) restores the round-Earth model: the copy and the original
    give the same outputs, bit for bit, after further steps."""
    inputs = _inputs(elevator=-0.04, thrust=15000.0, wind_east=5.0)
    model = round_earth.RoundEarthAirframeModel(DOCUMENT, InitialCondition(), earth.wgs84(),
                                                earth.GeodeticOrigin(0.5, 0.2), inputs=inputs)
    for _ in range(50):
        model.step(inputs, 0.001)
    twin = copy.deepcopy(model)
    for m in (model, twin):
        for _ in range(50):
            m.step(inputs, 0.001)
    assert twin.output_values() == model.output_values()


@pytest.mark.parametrize("values, message", [
    ({"earth_model": "round"}, r"^earth_model = 'round': expected one of 'flat', 'wgs84', 'sphere'"),
    ({"earth_model": "wgs84", "earth_rotation_rate": -1e-5},
     r"^earth_rotation_rate = -1e-05 is outside the allowed range \[0, inf\) rad/s"),
    ({"earth_model": "wgs84", "initial_latitude": 2.0}, r"^initial_latitude = 2 is outside"),
    ({"initial_longitude": math.nan}, r"^initial_longitude = nan is outside"),
])
def test_bad_earth_parameters_are_refused_naming_them(values, message):
    from f16sim.fmus.airframe.parameters import airframe_from_parameters
    from f16sim.fmus.common.errors import ParameterError

    with pytest.raises(ParameterError, match=message):
        airframe_from_parameters(values)


def test_the_earth_model_picks_the_planet_and_flat_stays_the_flat_core():
    """flat (the default) builds the flat core, bit for bit the model the Airframe built before the
    option existed; wgs84 and sphere the round model on their planets."""
    from f16sim.fmus.airframe.earth_option import airframe_model
    from f16sim.fmus.airframe.parameters import airframe_from_parameters

    flat = airframe_from_parameters({})
    assert flat.planet is None and type(airframe_model(flat, DEFAULT_INPUTS)) is AirframeModel
    reference = AirframeModel(DOCUMENT, InitialCondition(), 9.80665, DEFAULT_INPUTS)
    model = airframe_model(flat, DEFAULT_INPUTS)
    for m in (model, reference):
        for _ in range(100):
            m.step(DEFAULT_INPUTS, 0.001)
    assert model.output_values() == reference.output_values()
    wgs = airframe_from_parameters({"earth_model": "wgs84"})
    assert wgs.planet == earth.wgs84()
    sphere = airframe_from_parameters({"earth_model": "sphere", "earth_rotation_rate": 0.0})
    assert sphere.planet == earth.sphere(rotation_rate=0.0)
    assert isinstance(airframe_model(sphere, DEFAULT_INPUTS), round_earth.RoundEarthAirframeModel)


def test_a_flight_across_the_date_line_keeps_y_east_continuous_on_both_earths():
    """West along the equator from 179.999 W at 200 m/s for 1 s: the longitude passes -pi and
    comes back as +pi (0.001 deg is 111 m, crossed after about 0.56 s), while x_N, y_E stay the
    flat coordinates about the start point: y_E falls by V h = 0.2 m a step, with no jump of a
    full turn (2 pi N = 40 075 km). The flat Earth's mapped longitude (FlatGeodesy) stays in
    [-pi, pi] the same way. Tolerance 1e-3 m a step: the course drift of a 1 s flight in still
    air (gravity, a trimless attitude) moves y_E's increment by far less than that."""
    start = math.radians(-179.999)
    inputs = _inputs(thrust=15000.0)
    initial = InitialCondition(airspeed=200.0, psi=-math.pi / 2, z_D=-3000.0)
    model = round_earth.RoundEarthAirframeModel(DOCUMENT, initial, earth.wgs84(),
                                                earth.GeodeticOrigin(0.0, start), inputs=inputs)
    flat = AirframeModel(DOCUMENT, initial, 9.80665, inputs)
    geodesy = earth_option.FlatGeodesy(earth.GeodeticOrigin(0.0, start), 9.80665)
    previous, flat_previous = _outputs(model), dict(zip(OUTPUT_NAMES, flat.output_values()))
    longitudes, flat_longitudes = [previous["longitude"]], []
    for _ in range(1000):
        model.step(inputs, 0.001)
        flat.step(inputs, 0.001)
        now, flat_now = _outputs(model), dict(zip(OUTPUT_NAMES, flat.output_values()))
        assert now["y_E"] - previous["y_E"] == pytest.approx(-0.2, abs=1e-3)
        assert flat_now["y_E"] - flat_previous["y_E"] == pytest.approx(-0.2, abs=1e-3)
        longitudes.append(now["longitude"])
        flat_longitudes.append(geodesy.values(flat_now["x_N"], flat_now["y_E"], 3000.0, 0.0, 0.0, 0.0)[1])
        previous, flat_previous = now, flat_now
    for trace in (longitudes, flat_longitudes):
        assert all(-math.pi <= value <= math.pi for value in trace)
        assert trace[0] < -3.14 and trace[-1] > 3.14  # crossed: from just east of -pi to just west of +pi
    assert earth.geodetic_to_flat(earth.wgs84(), 0.0, start, 0.0, math.radians(179.999))[1] == pytest.approx(
        -earth.radii_of_curvature(earth.wgs84(), 0.0)[1] * math.radians(0.002), rel=1e-9)
