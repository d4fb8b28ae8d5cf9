"""Airframe physics core against independent references: closed forms, invariants, RK4 order,
the power theorem, the standard wind-axis equations, and the aerodynamic equations 61-79 written
out literally (numpy, divisions by V kept) in this file."""
from __future__ import annotations

import copy
import math
import pickle
import re

import numpy as np
import pytest
from f16sim.fmus.airframe.aircraft_data import F16_DOCUMENT as AC
from f16sim.fmus.airframe.aircraft_data import STANDARD_GRAVITY as G
from f16sim.fmus.airframe.core import (
    DEFAULT_INPUTS,
    INPUT_NAMES,
    OUTPUT_NAMES,
    AirframeModel,
    InitialCondition,
    document_scenario_commands,
)
from f16sim.fmus.airframe.nasa_f16 import nasa_f16_aircraft
from f16sim.fmus.common.errors import InputError, ParameterError
from flight_references import short_period_approximation

EPS = np.finfo(float).eps
RHO0 = 1.225  # kg/m^3, sea-level ISA (the environment supplies the real value in the suite)
A0 = 340.294  # m/s


def inputs(**values) -> list[float]:
    """Input vector in INPUT_NAMES order: DEFAULT_INPUTS with the named entries replaced."""
    unknown = set(values) - set(INPUT_NAMES)
    assert not unknown, unknown
    return [values.get(n, d) for n, d in zip(INPUT_NAMES, DEFAULT_INPUTS)]


def scenario_inputs(**extra) -> list[float]:
    return inputs(**{**document_scenario_commands(RHO0), "density": RHO0, **extra})


# -- independent references (numpy, straight from the equations) ------------------------------------
def r1(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, s], [0, -s, c]])


def r2(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])


def r3(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]])


def c_bw(alpha, beta):
    """Wind-to-body matrix (fmus/airframe/README.md, "Frames and state")."""
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    return np.array([[ca * cb, -ca * sb, -sa], [sb, cb, 0], [sa * cb, -sa * sb, ca]])


def c_bn_of(q):
    """C_bn from a unit quaternion as the rotation of NED into body: R(q)^T, with R(q) the
    body-to-NED rotation matrix of the quaternion q0 + q1 i + q2 j + q3 k (Hamilton product)."""
    q0, q1, q2, q3 = q
    rotation = np.array([
        [1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
        [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
        [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)]])
    return rotation.T


def inertia_matrix(ac=AC):
    return np.array([[ac.Ixx, 0, -ac.Ixz], [0, ac.Iyy, 0], [-ac.Ixz, 0, ac.Izz]])


def reference_aero(ac, rho, v_rel, rates_rel, da, de, dr):
    """Eqs 52-54 and 61-73 as printed (rate terms p b/(2V) etc., V > 0): returns
    (V, alpha, beta, L, D, Y, F_body, M_body)."""
    u, v, w = v_rel
    p, q, r = rates_rel
    V = math.sqrt(u * u + v * v + w * w)
    alpha, beta = math.atan2(w, u), math.asin(v / V)
    qbar = 0.5 * rho * V**2  # eq 64
    S, b, c = ac.wing_area, ac.wing_span, ac.mean_chord
    CL = ac.CL0 + ac.CL_alpha * alpha + ac.CL_q * q * c / (2 * V) + ac.CL_de * de  # eq 65
    CD = ac.CD0 + ac.CD_alpha2 * alpha**2 + ac.CD_de * abs(de)  # eq 66
    CY = (ac.CY_beta * beta + ac.CY_p * p * b / (2 * V) + ac.CY_r * r * b / (2 * V)
          + ac.CY_da * da + ac.CY_dr * dr)  # eq 67
    Cl = (ac.Cl_beta * beta + ac.Cl_p * p * b / (2 * V) + ac.Cl_r * r * b / (2 * V)
          + ac.Cl_da * da + ac.Cl_dr * dr)  # eq 71
    Cm = ac.Cm0 + ac.Cm_alpha * alpha + ac.Cm_q * q * c / (2 * V) + ac.Cm_de * de  # eq 72
    Cn = (ac.Cn_beta * beta + ac.Cn_p * p * b / (2 * V) + ac.Cn_r * r * b / (2 * V)
          + ac.Cn_da * da + ac.Cn_dr * dr)  # eq 73
    L, D, Y = qbar * S * CL, qbar * S * CD, qbar * S * CY  # eqs 61-63
    force = c_bw(alpha, beta) @ np.array([-D, Y, -L])
    moment = qbar * S * np.array([b * Cl, c * Cm, b * Cn])  # eqs 68-70
    return V, alpha, beta, L, D, Y, force, moment


def random_flight_state(rng, model):
    """Put `model` in a random but plausible flight state (rates, attitude, velocity)."""
    initial = InitialCondition(
        airspeed=rng.uniform(80, 300), alpha=rng.uniform(-0.2, 0.3), beta=rng.uniform(-0.2, 0.2),
        p=rng.uniform(-1, 1), q=rng.uniform(-0.5, 0.5), r=rng.uniform(-0.5, 0.5),
        phi=rng.uniform(-3, 3), theta=rng.uniform(-1.4, 1.4), psi=rng.uniform(-3, 3),
        x_N=rng.uniform(-1e3, 1e3), y_E=rng.uniform(-1e3, 1e3), z_D=rng.uniform(-5e3, -100))
    model.state = initial.state()
    return initial


def random_controls(rng) -> dict:
    return dict(aileron=rng.uniform(-0.4, 0.4), elevator=rng.uniform(-0.4, 0.4),
                rudder=rng.uniform(-0.4, 0.4), nozzle_yaw=rng.uniform(-0.26, 0.26),
                nozzle_pitch=rng.uniform(-0.26, 0.26), thrust=rng.uniform(1, 130e3))


def run(model, n, h, inp):
    for _ in range(n):
        model.step(inp, h)


# -- free fall ---------------------------------------------------------------------------------------
def test_free_fall_equals_the_closed_form():
    """No air (rho = 0), no thrust, no rotation: the NED velocity grows by g t, the position is the
    parabola. The solution is polynomial of degree 2 in t, which RK4 integrates exactly, so only
    rounding remains: tolerance 4 N eps |x| (at most ~4 rounding errors of relative size eps per
    step and component, accumulated linearly over the N steps)."""
    initial = InitialCondition(airspeed=200.0, alpha=0.05, beta=0.02, phi=0.2,
                               theta=0.05, psi=0.3, z_D=-3000.0)
    model = AirframeModel(initial=initial, inputs=inputs(density=0.0))
    n, h = 10_000, 1e-3
    run(model, n, h, inputs(density=0.0))
    t = n * h
    c_bn = c_bn_of(model.state[6:10])
    v0_ned = c_bn.T @ np.array(initial.body_velocity())
    v_ned = v0_ned + np.array([0, 0, G]) * t
    position = np.array([initial.x_N, initial.y_E, initial.z_D]) + v0_ned * t + 0.5 * np.array([0, 0, G]) * t**2
    out = model.outputs()
    got_v = np.array([out["velocity_north"], out["velocity_east"], out["velocity_down"]])
    got_x = np.array(model.state[10:13])
    assert np.allclose(got_v, v_ned, rtol=0, atol=4 * n * EPS * np.abs(v_ned).max())
    assert np.allclose(got_x, position, rtol=0, atol=4 * n * EPS * np.abs(position).max())
    # Attitude untouched (no torque, no rate) and body velocity = C_bn v_ned.
    assert np.allclose(model.state[6:10], initial.state()[6:10], rtol=0, atol=4 * EPS)
    assert np.allclose(model.state[0:3], c_bn @ v_ned, rtol=0, atol=4 * n * EPS * np.abs(v_ned).max())
    # Free fall: the accelerometer reads zero.
    assert [out[f"specific_force_{a}"] for a in "xyz"] == [0.0, 0.0, 0.0]


def test_body_dropped_from_rest_in_air_gives_no_nan():
    """V = 0 at t = 0 with air present: all loads vanish with V (rate terms written as
    1/4 rho V S b^2 Cl_p p), so the first outputs are exact zeros and the body starts in free fall."""
    initial = InitialCondition(airspeed=0.0, alpha=0.0, theta=0.0, z_D=-1000.0)
    model = AirframeModel(initial=initial, inputs=inputs(density=RHO0))
    out = model.outputs()
    assert all(math.isfinite(v) for v in out.values())
    assert out["airspeed"] == out["alpha"] == out["beta"] == 0.0
    assert out["lift"] == out["drag"] == out["aero_moment_y"] == 0.0
    model.step(inputs(density=RHO0), 1e-3)
    # After 1 ms: w = g t up to drag, which is below rho (g t)^2 S CD / (2 m) ~ 1e-7 of g t.
    assert model.state[2] == pytest.approx(G * 1e-3, rel=1e-6)
    run(model, 3000, 1e-3, inputs(density=RHO0))  # 3 s of tumbling fall through the air
    out = model.outputs()
    assert all(math.isfinite(v) for v in out.values())
    assert 0 < out["airspeed"] <= G * 3.001  # drag only slows the fall


# -- torque-free rotation ----------------------------------------------------------------------------
def test_torque_free_tumbling_conserves_energy_momentum_and_quaternion_norm():
    """No air, no thrust: the rotational kinetic energy 1/2 w^T J w and the angular momentum in
    inertial axes C_bn^T J w are constant (Euler's equations, non-principal axes since Ixz != 0).
    RK4 is the 4th-degree Taylor polynomial of the exact flow, so its local relative error is
    (|w| h)^5 / 5! to leading order and the drift over N steps is at most N (|w| h)^5 / 120
    (here 30000 (2.3e-3)^5 / 120 = 1.6e-11); rounding adds ~100 sqrt(N) eps = 4e-12. The quaternion
    norm after renormalisation is 1 to a few eps."""
    initial = InitialCondition(airspeed=0.0, p=1.0, q=-0.5, r=2.0,
                               phi=0.3, theta=-0.2, psi=1.0, z_D=-1e6)
    model = AirframeModel(initial=initial, inputs=inputs(density=0.0))
    J = inertia_matrix()

    def invariants():
        w = np.array(model.state[3:6])
        return 0.5 * w @ J @ w, c_bn_of(model.state[6:10]).T @ J @ w

    energy0, momentum0 = invariants()
    n, h = 30_000, 1e-3
    w_max = np.linalg.norm(model.state[3:6])
    bound = n * (w_max * h) ** 5 / 120 + 100 * math.sqrt(n) * EPS
    norms = []
    for _ in range(30):
        run(model, n // 30, h, inputs(density=0.0))
        norms.append(math.sqrt(sum(x * x for x in model.state[6:10])))
    energy, momentum = invariants()
    assert abs(energy / energy0 - 1) < bound
    assert np.linalg.norm(momentum - momentum0) / np.linalg.norm(momentum0) < bound
    assert np.max(np.abs(np.array(norms) - 1)) <= 4 * EPS
    # The body really tumbled: the rates changed by O(1) (a trivial spin would prove nothing).
    assert np.linalg.norm(np.array(model.state[3:6]) - [1.0, -0.5, 2.0]) > 0.5


# -- integrator order ------------------------------------------------------------------------------
def test_rk4_error_falls_16_fold_when_the_step_halves():
    """Classic RK4 is 4th order: e(h) = C h^4 (1 + O(h)), so e(2h)/e(h) = 16 within a few percent
    at these steps (the O(h) correction is ~ lambda h with lambda ~ 15 rad/s the short-period
    frequency: <= 6 % at h = 4 ms). The reference at h/16 adds < 1 %. Window 16 +- 15 %."""
    initial = InitialCondition(p=0.5, r=0.2, q=0.3)
    inp = scenario_inputs(aileron=0.02, rudder=-0.01)
    final = {}
    for h in (4e-3, 2e-3, 1e-3, 0.25e-3):
        model = AirframeModel(initial=initial, inputs=inp, max_internal_step=h)
        run(model, round(1.0 / h), h, inp)
        final[h] = np.array(model.state)
    scale = np.array([200, 200, 200, 1, 1, 1, 1, 1, 1, 1, 200, 200, 200])  # per-state units
    error = {h: np.linalg.norm((final[h] - final[0.25e-3]) / scale) for h in (4e-3, 2e-3, 1e-3)}
    assert error[1e-3] > 1e3 * EPS  # truncation error, not rounding, is measured
    for coarse, fine in ((4e-3, 2e-3), (2e-3, 1e-3)):
        assert 16 * 0.85 < error[coarse] / error[fine] < 16 * 1.15, error


def test_a_long_communication_step_is_sub_stepped_at_1_ms():
    """One 4 ms step = four 1 ms RK4 steps with the same held inputs: the same arithmetic,
    hence bit-identical."""
    inp = scenario_inputs(turbulence_w=3.0, wind_north=5.0, gust_q=0.01)
    one, four = AirframeModel(inputs=inp), AirframeModel(inputs=inp)
    for _ in range(50):
        one.step(inp, 4e-3)
        for _ in range(4):
            four.step(inp, 1e-3)
    assert one.state == four.state


# -- power theorem -----------------------------------------------------------------------------------
def test_energy_balance_in_still_air():
    """d/dt(1/2 m |v|^2 + 1/2 w^T J w + m g h) = (F_aero + T).v + (M_aero + M_T).w: gravity and
    the gyroscopic and transport terms do no work. Checked at 50 random states and controls from
    the model's state derivative. Each side is a sum of ~100 rounded operations: tolerance
    1e-12 (~4500 eps) of the largest power term; a sign or factor error is O(1)."""
    rng = np.random.Generator(np.random.PCG64(5))
    J = inertia_matrix()
    model = AirframeModel()
    for _ in range(50):
        random_flight_state(rng, model)
        model.set_inputs(inputs(**random_controls(rng), density=rng.uniform(0.3, 1.3),
                                gust_p=rng.uniform(-0.1, 0.1), gust_q=rng.uniform(-0.1, 0.1),
                                gust_r=rng.uniform(-0.1, 0.1)))
        d = model.derivative(model.state)
        out = model.outputs()
        v, w = np.array(model.state[0:3]), np.array(model.state[3:6])
        energy_rate = AC.mass * v @ d[0:3] + w @ J @ d[3:6] + AC.mass * G * (-d[12])
        force = np.array([out[f"aero_force_{a}"] + out[f"thrust_force_{a}"] for a in "xyz"])
        moment = np.array([out[f"aero_moment_{a}"] + out[f"thrust_moment_{a}"] for a in "xyz"])
        power = force @ v + moment @ w
        scale = (np.linalg.norm(force) * np.linalg.norm(v) + np.linalg.norm(moment) * np.linalg.norm(w)
                 + AC.mass * G * np.linalg.norm(v) + AC.mass * np.linalg.norm(v) ** 2 * np.linalg.norm(w))
        assert abs(energy_rate - power) <= 1e-12 * scale


# -- kinematics and aerodynamics --------------------------------------------------------------------
def test_wind_axes_euler_angles_and_quaternion_agree():
    """At random states with wind and turbulence: C_bw(alpha, beta) R1(mu) R2(gamma) R3(chi) and
    R1(phi) R2(theta) R3(psi) both equal C_bn of the quaternion (independent construction from the
    Hamilton rotation matrix); the Euler rates of eqs 10-12 equal the quaternion's (eq 13) rate
    mapped through the Euler extraction (central difference, step 1e-6: truncation 1e-12,
    rounding eps/1e-6 = 2e-10, tolerance 1e-8). Matrix elements are <= 1 and each is ~10
    operations: tolerance 1e-13."""
    rng = np.random.Generator(np.random.PCG64(11))
    model = AirframeModel()
    for _ in range(40):
        random_flight_state(rng, model)
        model.set_inputs(inputs(**random_controls(rng), turbulence_u=rng.normal(0, 5),
                                turbulence_v=rng.normal(0, 5), turbulence_w=rng.normal(0, 5),
                                wind_north=rng.normal(0, 10), wind_east=rng.normal(0, 10),
                                wind_down=rng.normal(0, 2)))
        out = model.outputs()
        q = np.array(model.state[6:10])
        c_bn = c_bn_of(q)
        c_wn = r1(out["velocity_bank_angle"]) @ r2(out["flight_path_angle"]) @ r3(out["course_angle"])
        assert np.allclose(c_bw(out["alpha"], out["beta"]) @ c_wn, c_bn, rtol=0, atol=1e-13)
        euler = (out["phi"], out["theta"], out["psi"])
        assert np.allclose(r1(euler[0]) @ r2(euler[1]) @ r3(euler[2]), c_bn, rtol=0, atol=1e-13)
        # The air-relative velocity is V along the wind x axis.
        wind_body = (np.array([out["u"], out["v"], out["w"]]) - np.array(model.inputs[6:9])
                     - c_bn @ np.array(model.inputs[12:15]))
        assert np.allclose(c_bw(out["alpha"], out["beta"]).T @ wind_body, [out["airspeed"], 0, 0],
                           rtol=0, atol=1e-12 * out["airspeed"])

        # Euler rates (eqs 10-12) vs the quaternion derivative (eq 13).
        p, qr, r = model.state[3:6]
        phi, theta, _ = euler
        rates = [p + qr * math.sin(phi) * math.tan(theta) + r * math.cos(phi) * math.tan(theta),
                 qr * math.cos(phi) - r * math.sin(phi),
                 (qr * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)]
        dq = np.array(model.derivative(model.state)[6:10])

        def euler_of(quaternion):
            c = c_bn_of(quaternion / np.linalg.norm(quaternion))
            return np.array([math.atan2(c[1, 2], c[2, 2]), -math.asin(c[0, 2]), math.atan2(c[0, 1], c[0, 0])])

        step = 1e-6
        difference = euler_of(q + step * dq) - euler_of(q - step * dq)
        difference = (difference + math.pi) % (2 * math.pi) - math.pi  # across the atan2 cut at +-pi
        numeric = difference / (2 * step)
        assert np.allclose(numeric, rates, rtol=0, atol=1e-8 * (1 + np.abs(rates).max()))


def test_aerodynamic_loads_equal_equations_61_to_79_as_printed():
    """Forces and moments at random states (with turbulence and gust rates) against eqs 52-54,
    61-73 evaluated literally with the p b/(2V) rate terms, and eqs 74-79 for the thrust.
    Both are ~20 operations per load: tolerance 1e-12 relative to the largest load."""
    rng = np.random.Generator(np.random.PCG64(3))
    model = AirframeModel()
    for _ in range(50):
        random_flight_state(rng, model)
        rho, controls = rng.uniform(0.3, 1.3), random_controls(rng)
        turbulence, gust = rng.normal(0, 5, 3), rng.normal(0, 0.05, 3)
        model.set_inputs(inputs(**controls, density=rho, turbulence_u=turbulence[0],
                                turbulence_v=turbulence[1], turbulence_w=turbulence[2],
                                gust_p=gust[0], gust_q=gust[1], gust_r=gust[2]))
        out = model.outputs()
        V, alpha, beta, L, D, Y, force, moment = reference_aero(
            AC, rho, np.array(model.state[0:3]) - turbulence, np.array(model.state[3:6]) - gust,
            controls["aileron"], controls["elevator"], controls["rudder"])
        assert [out["airspeed"], out["alpha"], out["beta"]] == pytest.approx([V, alpha, beta], rel=1e-14)
        scale = max(abs(L), abs(D), abs(Y))
        assert np.allclose([out["lift"], out["drag"], out["side_force"]], [L, D, Y], rtol=0, atol=1e-12 * scale)
        assert np.allclose([out[f"aero_force_{a}"] for a in "xyz"], force, rtol=0, atol=1e-12 * scale)
        assert np.allclose([out[f"aero_moment_{a}"] for a in "xyz"], moment, rtol=0,
                           atol=1e-12 * np.abs(moment).max())
        assert out["dynamic_pressure"] == pytest.approx(0.5 * rho * V**2, rel=1e-14)
        # Thrust, eqs 74-79: T = zeta_f T_E [cdz cdy, cdz sdy, sdz] at r_T = (-0.5, 0, 0).
        te, dy, dz = controls["thrust"], controls["nozzle_yaw"], controls["nozzle_pitch"]
        thrust = AC.nozzle_loss * te * np.array([math.cos(dz) * math.cos(dy), math.cos(dz) * math.sin(dy),
                                                 math.sin(dz)])
        arm = np.array([AC.engine_x, AC.engine_y, AC.engine_z])
        assert np.allclose([out[f"thrust_force_{a}"] for a in "xyz"], thrust, rtol=0, atol=1e-12 * te)
        assert np.allclose([out[f"thrust_moment_{a}"] for a in "xyz"], np.cross(arm, thrust), rtol=0,
                           atol=1e-12 * te)
        # Specific force = (F_aero + T)/m, load factor = -f_z / g.
        f = (force + thrust) / AC.mass
        assert np.allclose([out[f"specific_force_{a}"] for a in "xyz"], f, rtol=0, atol=1e-12 * np.abs(f).max())
        assert out["load_factor"] == pytest.approx(-f[2] / G, rel=1e-12, abs=1e-12)
        assert out["mach"] == pytest.approx(V / A0, rel=1e-15)


def test_airspeed_alpha_beta_rates_match_the_wind_axis_force_equations():
    """Still air: V', alpha', beta' obtained from the model's body-axis derivative (chain rule of
    eqs 52-54) equal the standard wind-axis force equations (Stevens & Lewis, flat Earth), with
    L, D, Y from eqs 61-67 evaluated here:
      m V'   = -D + Tx ca cb + Ty sb + Tz sa cb - m g sin(gamma)
      alpha' = q - tan(beta)(p ca + r sa) + (-L - Tx sa + Tz ca + m g cos(gamma) cos(mu)) / (m V cb)
      beta'  = p sa - r ca + (Y - Tx ca sb + Ty cb - Tz sa sb + m g cos(gamma) sin(mu)) / (m V)
    (the document's eqs 1-3 without the 0.1 division guard). Tolerance 1e-10 of the largest term:
    the two sides share no code and differ only by rounding (~100 operations, amplified by the
    1/(m V) factor and the subtraction of terms of up to ~10x the result)."""
    rng = np.random.Generator(np.random.PCG64(8))
    model = AirframeModel()
    m = AC.mass
    for _ in range(40):
        random_flight_state(rng, model)
        rho, controls = rng.uniform(0.3, 1.3), random_controls(rng)
        model.set_inputs(inputs(**controls, density=rho))
        out = model.outputs()
        u, v, w, p, q, r = model.state[0:6]
        du, dv, dw = model.derivative(model.state)[0:3]
        V = math.sqrt(u * u + v * v + w * w)
        dV = (u * du + v * dv + w * dw) / V
        dalpha = (u * dw - w * du) / (u * u + w * w)
        dbeta = (dv * V - v * dV) / (V * math.sqrt(u * u + w * w))
        _, alpha, beta, L, D, Y, _, _ = reference_aero(AC, rho, (u, v, w), (p, q, r), controls["aileron"],
                                                       controls["elevator"], controls["rudder"])
        ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
        te, dy, dz = controls["thrust"], controls["nozzle_yaw"], controls["nozzle_pitch"]
        tx, ty, tz = te * math.cos(dz) * math.cos(dy), te * math.cos(dz) * math.sin(dy), te * math.sin(dz)
        gamma, mu = out["flight_path_angle"], out["velocity_bank_angle"]
        wind_axes = [
            (-D + tx * ca * cb + ty * sb + tz * sa * cb - m * G * math.sin(gamma)) / m,
            q - math.tan(beta) * (p * ca + r * sa)
            + (-L - tx * sa + tz * ca + m * G * math.cos(gamma) * math.cos(mu)) / (m * V * cb),
            p * sa - r * ca + (Y - tx * ca * sb + ty * cb - tz * sa * sb + m * G * math.cos(gamma) * math.sin(mu)) / (m * V),
        ]
        scale = (abs(D) + abs(L) + abs(Y) + te + m * G) / m
        assert dV == pytest.approx(wind_axes[0], abs=1e-10 * scale)
        assert dalpha == pytest.approx(wind_axes[1], abs=1e-10 * (scale / V + abs(p) + abs(q) + abs(r)))
        assert dbeta == pytest.approx(wind_axes[2], abs=1e-10 * (scale / V + abs(p) + abs(q) + abs(r)))


@pytest.mark.parametrize("channel, moment, sign, expected", [
    # Positive elevator (trailing edge down): nose down, Cm_de < 0; DM = qbar S c Cm_de de.
    ("elevator", "aero_moment_y", -1, lambda qs, d, T: qs * AC.mean_chord * AC.Cm_de * d),
    # Positive aileron: right wing down, Cl_da > 0; DL = qbar S b Cl_da da.
    ("aileron", "aero_moment_x", +1, lambda qs, d, T: qs * AC.wing_span * AC.Cl_da * d),
    # Positive rudder: nose left, Cn_dr < 0; DN = qbar S b Cn_dr dr.
    ("rudder", "aero_moment_z", -1, lambda qs, d, T: qs * AC.wing_span * AC.Cn_dr * d),
    # Nozzle pitch dz > 0: thrust component +z at the tail (x_E = -0.5 m): nose up, M_T = -x_E T sin dz.
    ("nozzle_pitch", "thrust_moment_y", +1, lambda qs, d, T: -AC.engine_x * T * math.sin(d)),
    # Nozzle yaw dy > 0: thrust component +y at the tail: nose left, N_T = x_E T sin dy.
    ("nozzle_yaw", "thrust_moment_z", -1, lambda qs, d, T: AC.engine_x * T * math.sin(d)),
])
def test_controls_give_moments_of_the_sign_and_size_of_the_coefficients(channel, moment, sign, expected):
    """A 3 deg deflection at the document's initial state (V = 200 m/s, alpha = 0.05, rho = 1.225,
    T = 50 kN): the moment change equals the coefficient (Table 2) or the engine arm times the
    thrust component, and the body starts to rotate that way (sign of the rate derivative).
    Tolerance 1e-10 relative: a difference of two loads of the same size, each rounded."""
    deflection, thrust = 3 * math.pi / 180, 50e3
    base = AirframeModel(inputs=inputs(density=RHO0, thrust=thrust))
    moved = AirframeModel(inputs=inputs(density=RHO0, thrust=thrust, **{channel: deflection}))
    qs = 0.5 * RHO0 * 200.0**2 * AC.wing_area
    change = moved.outputs()[moment] - base.outputs()[moment]
    assert change == pytest.approx(expected(qs, deflection, thrust), rel=1e-10)
    assert math.copysign(1, change) == sign
    axis = {"x": 3, "y": 4, "z": 5}[moment[-1]]
    rate_change = moved.derivative(moved.state)[axis] - base.derivative(base.state)[axis]
    assert math.copysign(1, rate_change) == sign
    if channel == "elevator":  # and the lift it adds: DL = qbar S CL_de de
        lift_change = moved.outputs()["lift"] - base.outputs()["lift"]
        assert lift_change == pytest.approx(qs * AC.CL_de * deflection, rel=1e-10)


# -- the document's scenario ---------------------------------------------------------------------------
def test_document_scenario_commands_balance_the_initial_pitch_moment_and_drag():
    """de0 = -(Cm0 + Cm_alpha alpha0)/Cm_de = -(0 - 1.2 * 0.05)/(-1.5) = -0.04 rad (-2.29 deg), and
    T = D0 = qbar S (CD0 + CD_alpha2 alpha0^2): at t = 0 the aerodynamic pitching moment is zero
    (to rounding, 1e-12 of qbar S c) and the thrust equals the drag exactly."""
    cmd = document_scenario_commands(RHO0)
    assert cmd["elevator"] == pytest.approx(-0.04, rel=1e-15)
    assert math.degrees(cmd["elevator"]) == pytest.approx(-2.2918, abs=1e-4)
    qs = 0.5 * RHO0 * 200.0**2 * AC.wing_area
    assert cmd["thrust"] == pytest.approx(qs * (0.02 + 0.15 * 0.05**2), rel=1e-15)
    assert {k: v for k, v in cmd.items() if k not in ("elevator", "thrust")} == dict.fromkeys(
        ("aileron", "rudder", "nozzle_yaw", "nozzle_pitch"), 0.0)
    out = AirframeModel(inputs=scenario_inputs()).outputs()
    assert abs(out["aero_moment_y"]) < 1e-12 * qs * AC.mean_chord
    assert out["thrust_force_x"] == pytest.approx(out["drag"], rel=1e-14)


def test_document_setup_taken_literally_has_no_pitch_balance():
    """Surfaces at zero (Cm0 = 0): the nose-down moment Cm_alpha alpha0 pitches the aircraft over
    and it reaches the ground from h = 10 m after about 1.7 s (docs/deviations.md), which is why the scenario
    needs the default commands. Window 1.5-1.9 s around SPEC's "about 1.7 s"."""
    inp = inputs(density=RHO0)
    model = AirframeModel(inputs=inp)
    assert model.outputs()["aero_moment_y"] < 0  # nose down at t = 0
    while not model.below_ground and model.time < 5.0:
        model.step(inp, 1e-3)
    assert 1.5 < model.time < 1.9


def test_document_scenario_flies_50_s_with_the_open_loop_oscillations():
    """Section 11 set-up with the default commands (docs/deviations.md): 50 s at 1 ms, no NaN, always above
    ground; open-loop oscillatory response: a damped short-period overshoot of alpha within the
    first second and a phugoid in which the pitch rate reverses (climb, then dive, then pull-up
    again) at least twice. The lateral motion is not excited (no turbulence here): it stays
    exactly zero, since every lateral force and moment is odd in beta, p, r, phi and the
    lateral controls."""
    inp = scenario_inputs()
    model = AirframeModel(inputs=inp)
    names = ("alpha", "q", "altitude", "airspeed", "flight_path_angle")
    record = np.empty((50_000, len(names)))
    everything_finite = True
    for k in range(50_000):
        model.step(inp, 1e-3)
        out = model.outputs()
        record[k] = [out[n] for n in names]
        if k % 1000 == 999:
            everything_finite &= all(math.isfinite(v) for v in out.values())
    assert everything_finite and np.isfinite(record).all()
    alpha, q, altitude = record[:, 0], record[:, 1], record[:, 2]
    assert altitude.min() > 0 and not model.below_ground
    # Short period: alpha drops below its settled value, then recovers (an overshoot).
    first = alpha[:1000]
    assert first.min() < first[-1] - 5e-4 and np.argmin(first) < 500
    # Phugoid: pitch rate reversals and a large altitude and speed exchange.
    reversals = np.count_nonzero(np.diff(np.sign(q[1000:])) != 0)
    assert reversals >= 2
    assert altitude.max() > 1000 and record[:, 3].min() < 100
    # Symmetric flight stays exactly symmetric (no sideslip, roll or yaw is ever generated).
    u, v, w, p, q_, r, q0, q1, q2, q3 = model.state[:10]
    assert v == p == r == q1 == q3 == model.state[11] == 0.0


# -- bad values --------------------------------------------------------------------------------------
@pytest.mark.parametrize("make, message", [
    (lambda: AirframeModel(AC.__class__(**{**_fields(AC), "mass": 0.0})), "mass = 0 is outside the allowed range (0, inf) kg"),
    (lambda: AirframeModel(AC.__class__(**{**_fields(AC), "Iyy": -1.0})), "Iyy = -1 is outside the allowed range (0, inf) kg.m2"),
    (lambda: AirframeModel(AC.__class__(**{**_fields(AC), "Ixz": 2e4})), "Ixz = 20000 is outside the allowed range (-16266.7, 16266.7) kg.m2"),
    (lambda: AirframeModel(initial=InitialCondition(airspeed=-1.0)), "initial_airspeed = -1 is outside the allowed range [0, inf) m/s"),
    (lambda: AirframeModel(gravity=math.nan), "gravity = nan is outside the allowed range"),
    (lambda: AirframeModel(AC.__class__(**{**_fields(AC), "Cm_q": math.nan})), "Cm_q = nan is not a finite number"),
])
def test_non_physical_parameters_are_refused_by_name_value_and_range(make, message):
    with pytest.raises(ParameterError) as err:
        make()
    assert message in str(err.value)


def _fields(ac):
    return {name: getattr(ac, name) for name in ac.__dataclass_fields__}


@pytest.mark.parametrize("name, value, message", [
    ("elevator", math.nan, "elevator = nan is not a finite number"),
    ("wind_down", math.inf, "wind_down = inf is not a finite number"),
    ("density", -0.1, "density = -0.1 is outside the allowed range [0, inf) kg/m3"),
    ("speed_of_sound", 0.0, "speed_of_sound = 0 is outside the allowed range [1, inf) m/s"),
    ("speed_of_sound", 0.5, "speed_of_sound = 0.5 is outside the allowed range [1, inf) m/s"),
    ("throttle", 1.5, "throttle = 1.5 is outside the allowed range [0, 1]"),
])
def test_bad_inputs_are_refused_by_name(name, value, message):
    model = AirframeModel(inputs=scenario_inputs(throttle=0.4, gust_p=0.01))
    before, held = list(model.state), model.inputs
    with pytest.raises(InputError, match=re.escape(message)):
        model.step(inputs(**{name: value}), 1e-3)
    assert model.state == before  # nothing advanced
    assert model.inputs == held  # the inputs held before stay held


@pytest.mark.parametrize("aircraft", ["document", "nasa_f16"])
def test_a_pickled_or_deep_copied_model_continues_bit_for_bit(aircraft):
    """An FMU state pickles and deep-copies the model (fmus/common/fmi_frame.py). A copy taken
    mid-run, nozzle moved and disturbances on, must continue exactly as the original (no
    tolerance: the same program on the same numbers), on the compiled path (an extension type
    with C fields, core.pxd) as on the plain one."""
    def inputs_at(k: int) -> list[float]:
        return scenario_inputs(turbulence_w=0.5 * math.sin(k / 7), gust_q=0.01 * math.cos(k / 5),
                               nozzle_pitch=0.001 * k, throttle=0.6)

    model = AirframeModel(nasa_f16_aircraft() if aircraft == "nasa_f16" else AC, inputs=inputs_at(0))
    for k in range(40):
        model.step(inputs_at(k), 1e-3 if k % 3 else 2.5e-3)
    copies = [pickle.loads(pickle.dumps(model)), copy.deepcopy(model)]
    for other in copies:
        assert type(other) is AirframeModel and other.aircraft.name == aircraft
        assert (other.state, other.time, other.inputs) == (model.state, model.time, model.inputs)
        assert other.output_values() == model.output_values()
    at_copy = model.state
    runs = []
    for m in (model, *copies):
        for k in range(40, 80):
            m.step(inputs_at(k), 1e-3)
        runs.append((m.state, m.time, m.output_values()))
    assert runs[0] == runs[1] == runs[2]
    assert max(abs(a - b) for a, b in zip(at_copy, model.state)) > 1e-3  # the continuation moved


def test_state_and_inputs_read_back_as_set_and_wrong_lengths_are_refused():
    model = AirframeModel()
    state = [200.0, 1.0, 10.0, 0.1, 0.2, 0.3, 0.5, 0.5, 0.5, 0.5, 10.0, 20.0, -300.0]
    model.state = state
    assert model.state == state and model.derivative(state) == model.derivative(tuple(state))
    held = scenario_inputs(nozzle_yaw=0.02, throttle=0.3, wind_east=4.0)
    model.set_inputs(held)
    assert model.inputs == tuple(held)
    with pytest.raises(ValueError, match="12 state values given, 13 expected"):
        model.state = state[:12]
    with pytest.raises(ValueError, match="17 inputs given, 18 expected"):
        model.set_inputs(held[:17])
    assert model.state == state and model.inputs == tuple(held)  # nothing changed


@pytest.mark.parametrize("aircraft, unused", [("document", {"throttle", "speed_of_sound"}),
                                              ("nasa_f16", {"thrust"})])
def test_every_input_is_held_under_its_own_name(aircraft, unused):
    """The held inputs are named fields (core.HeldInputs), filled in INPUT_NAMES order: 18
    distinct values, each in its range, read back unchanged (no two swapped), and each input moves
    the derivative (eqs 49-79) but those the data set's equations do not take: the document's
    engine is the `thrust` input and its loads take no Mach number, NASA's engine takes `throttle`
    and the Mach number. The speed of sound moves the Mach output (M = V/a, exactly). Setting the
    first inputs again gives the first derivative exactly."""
    values = [0.01 * (k + 1) for k in range(len(INPUT_NAMES))]
    values[INPUT_NAMES.index("thrust")] = 20000.0
    values[INPUT_NAMES.index("density")] = 1.1
    values[INPUT_NAMES.index("speed_of_sound")] = 320.0
    model = AirframeModel(nasa_f16_aircraft() if aircraft == "nasa_f16" else AC, inputs=values)
    assert model.inputs == tuple(values)
    base = model.derivative(model.state)
    for k, name in enumerate(INPUT_NAMES):
        changed = list(values)
        changed[k] *= 1.5
        model.set_inputs(changed)
        assert model.inputs == tuple(changed)
        assert (model.derivative(model.state) == base) == (name in unused), name
        if name == "speed_of_sound":
            out = model.outputs()
            assert out["mach"] == out["airspeed"] / changed[k]
    model.set_inputs(values)
    assert model.derivative(model.state) == base


def test_an_fmi_step_reads_and_writes_the_values_block():
    """step_block (the facade's one call per step) is step with the inputs read from the first
    slots of the values block (INPUT_NAMES order), then every output written into the slots after
    them (OUTPUT_NAMES order): bit for bit the values of a twin stepped with step() and read with
    outputs(); a bad input in the block is refused by name, with nothing advanced."""
    from f16sim.fmus.common.exchange import new_block

    held = dict(zip(INPUT_NAMES, scenario_inputs(throttle=0.4, gust_p=0.01)))
    in_block, twin = AirframeModel(inputs=list(held.values())), AirframeModel(inputs=list(held.values()))
    block = new_block(len(INPUT_NAMES) + len(OUTPUT_NAMES))
    for i, value in enumerate(held.values()):
        block[i] = value
    in_block.write_block(block)

    def outputs() -> dict:
        return dict(zip(OUTPUT_NAMES, block[len(INPUT_NAMES):].tolist()))

    assert outputs() == twin.outputs()
    elevator = INPUT_NAMES.index("elevator")
    for k in range(50):
        block[elevator] = held["elevator"] + 1e-3 * k
        in_block.step_block(block, 1e-3)
        twin.step(block[:len(INPUT_NAMES)].tolist(), 1e-3)
        assert outputs() == twin.outputs()
        assert in_block.below_ground is False
    assert in_block.state == twin.state and in_block.inputs == twin.inputs
    block[INPUT_NAMES.index("density")] = -1.0
    before = in_block.state
    with pytest.raises(InputError, match=re.escape("density = -1 is outside the allowed range")):
        in_block.step_block(block, 1e-3)
    assert in_block.state == before


def test_output_set_holds_the_document_22_states():
    document_22 = ("airspeed", "alpha", "beta", "flight_path_angle", "velocity_bank_angle", "course_angle",
                   "p", "q", "r", "phi", "theta", "psi",
                   "q0", "q1", "q2", "q3", "x_N", "y_E", "z_D", "u", "v", "w")
    assert OUTPUT_NAMES[:22] == document_22
    out = AirframeModel().outputs()
    # Section 11 initial condition: V = 200, alpha = 0.05, theta = 0.05 -> level flight path, h = 10 m.
    assert out["airspeed"] == pytest.approx(200.0, rel=1e-15)
    assert out["alpha"] == pytest.approx(0.05, rel=1e-14)
    assert out["theta"] == pytest.approx(0.05, rel=1e-14)
    assert out["flight_path_angle"] == pytest.approx(0.0, abs=1e-15)
    assert out["altitude"] == 10.0


def test_geopotential_altitude_is_the_integral_of_gravity_over_geometric_height():
    """H is defined by g0 dH = g(z) dz with inverse-square gravity, g(z) = g0 (r0 / (r0 + z))^2
    (US Standard Atmosphere 1976, r0 = 6 356 766 m); integrated numerically here, it must equal
    the closed form the airframe outputs (quad's error is ~1e-12 relative)."""
    from scipy.integrate import quad

    r0 = 6356766.0
    for h in (10.0, 10_000.0, 20_000.0):
        model = AirframeModel(initial=InitialCondition(z_D=-h))
        expected, _ = quad(lambda z: (r0 / (r0 + z)) ** 2, 0.0, h, epsabs=0.0, epsrel=1e-13)
        assert model.outputs()["geopotential_altitude"] == pytest.approx(expected, rel=1e-11)


# -- linear check ------------------------------------------------------------------------------------
def test_elevator_pulse_shows_the_short_period_of_the_linearised_approximation():
    """Trim level flight at 200 m/s (alpha, elevator, thrust solve u' = w' = q' = 0), apply a
    0.2 deg elevator pulse for 50 ms, and fit the free pitch-rate response to a damped sinusoid
    plus a quadratic (the phugoid is ~250 times slower and looks like a slow drift over 1.45 s).
    Reference: the short-period approximation from the derivatives (wind-axis alpha' equation,
    pitch equation; Stevens & Lewis, Etkin):
      alpha' = Z_a alpha + Z_q q,  q' = M_a alpha + M_q q
      Z_a = -(qbar S CL_alpha + T cos alpha0)/(m V),  Z_q = 1 - rho S c CL_q/(4 m),
      M_a = qbar S c Cm_alpha / Iyy,  M_q = qbar S c^2 Cm_q / (2 V Iyy)
      wn^2 = Z_a M_q - M_a Z_q,  2 zeta wn = -(Z_a + M_q).
    The approximation neglects the coupling with speed and flight path, of relative order
    (w_phugoid / w_sp)^2 ~ 2e-5, and the pulse's nonlinearity (alpha excursion ~1e-3 rad, effects
    ~1e-3 relative at most): tolerance 1e-3 on wn and zeta (a few percent would do for a mode estimate)."""
    from scipy.optimize import fsolve, least_squares

    V, rho = 200.0, RHO0

    def level(alpha):
        return InitialCondition(airspeed=V, alpha=alpha, theta=alpha, z_D=-1000.0)

    def trim_residual(z):
        alpha, elevator, thrust = z
        model = AirframeModel(initial=level(alpha), inputs=inputs(elevator=elevator, thrust=thrust, density=rho))
        d = model.derivative(model.state)
        return [d[0], d[2], d[4]]

    alpha0, de0, thrust = fsolve(trim_residual, [0.02, 0.0, 15e3], xtol=1e-14)
    assert np.abs(trim_residual([alpha0, de0, thrust])).max() < 1e-10

    model = AirframeModel(initial=level(alpha0), inputs=inputs(elevator=de0, thrust=thrust, density=rho))
    pulse, n_pulse, n = math.radians(0.2), 50, 1500
    q = np.empty(n)
    for k in range(n):
        model.step(inputs(elevator=de0 + (pulse if k < n_pulse else 0.0), thrust=thrust, density=rho), 1e-3)
        q[k] = model.state[4]
    t, y = np.arange(n - n_pulse) * 1e-3, q[n_pulse - 1:-1]  # free response from the pulse's end

    def basis(sigma, wd):
        e = np.exp(sigma * t)
        return np.column_stack([e * np.cos(wd * t), e * np.sin(wd * t), np.ones_like(t), t, t * t])

    def residual(z):
        b = basis(*z)
        return b @ np.linalg.lstsq(b, y, rcond=None)[0] - y

    fit = least_squares(residual, [-5.0, 10.0], xtol=1e-15, ftol=1e-15)
    assert np.sqrt(np.mean(fit.fun**2)) < 1e-5 * np.abs(y).max()  # the model describes the record
    sigma, wd = fit.x
    wn_fit, zeta_fit = math.hypot(sigma, wd), -sigma / math.hypot(sigma, wd)

    wn, zeta = short_period_approximation(AC, rho, V, alpha0, thrust)
    assert wn_fit == pytest.approx(wn, rel=1e-3)  # ~15.2 rad/s
    assert zeta_fit == pytest.approx(zeta, rel=1e-3)  # ~0.64
