"""Airframe physics over a round, rotating Earth (the `earth_model` = wgs84 or sphere options).

The same rigid body, loads and RK4 as the flat-Earth core (core.py), integrated in the Earth-centred
inertial frame ECI, as JSBSim (FGPropagate) and the six simulations of NASA's check cases
(NASA/TM-2015-218675) do; the Earth's geometry and gravitation are common/earth.py's (`Planet`).
Equations (Stevens, Lewis & Johnson, "Aircraft Control and Simulation", 3rd ed., section 1.7,
eqs 1.7-18 to 1.7-21 in ECI; Zipfel, "Modeling and Simulation of Aerospace Vehicle Dynamics",
ch. 10; README.md, "Round Earth"):

    state: v_i = [vx, vy, vz] inertial velocity (ECI, m/s); omega = [p, q, r] body rates relative
           to the inertial frame (rad/s); q_bi = [q0..q3] attitude of the body relative to ECI;
           r_i = [x, y, z] position (ECI, m)           (13 values, the flat core's layout)
    C_bi(q_bi)                                          the flat core's C_bn formula, ECI for NED
    v_air_b = C_bi (v_i - omega_e x r_i - wind_i) - turbulence_b     air-relative velocity
    V, alpha, beta, p_r, q_r, r_r, F_aero, M_aero, T_b, M_T          as core.py (eqs 49-79)
    d v_i / dt     = C_bi^T (F_aero + T_b) / m + g(r_i)              (g: J2 or 1/r^2 gravitation)
    d omega / dt   = J^-1 (M_aero + M_T - omega x J omega)
    d q_bi / dt    = 1/2 q_bi (x) [0, p, q, r]
    d r_i / dt     = v_i

ECI coincides with ECEF at t = 0; ECEF turns by theta_E = omega_e t about z. omega_e x r_i is the
Earth's surface velocity, so v_i - omega_e x r_i is the velocity relative to the Earth (in ECI
axes). The gravitation field is symmetric about the spin axis, so it is evaluated in ECI directly.

Held over an RK4 step (the inputs are held over it anyway): the steady wind, given in the local
NED frame, is rotated into ECI once per RK4 step at the step's start (the local frame turns by at
most omega_e dt + V dt / R, 1e-7 rad in 1 ms), and the engine's altitude is the step start's.

The pieces that do not depend on the Earth are core.py's: the 13 states in its layout (so its RK4
stages `_advanced` and `_rk4_step` serve both), C(q) (`matrix_of_quaternion`), the inputs checked
and held by core.HeldInputs, the air data and loads from the air-relative velocity in a
core.LoadsAtState, the rotational equation of a core.MassProperties, and the wind-axis forces and
flight-path and Euler angles of the outputs (`wind_axes_and_attitude`).

Compiled like the flat core where the kernels are (fmus/kernels.py): round_earth.pxd declares the C
types (the model an extension type whose state and planet constants are C tuples, its held inputs,
loads and mass core.pxd's extension types, the derivative and the local frame C functions, the
locals C doubles), so this file holds the equations alone. An RK4 step's calls are C calls but one: common/earth.geodetic_of_ecef, compiled in its own
module, at the step's start (a .pxd cimports from its own folder only).

Outputs (OUTPUT_NAMES of core.py, then GEODETIC_OUTPUT_NAMES): the same names with these meanings
on the round Earth: the Euler angles, quaternion, flight-path angles and NED velocities relative to
the local NED frame at the vehicle (geodetic); p, q, r relative to the inertial frame (what a gyro
measures: the Earth rate included); u, v, w the velocity relative to the Earth in body axes; the
specific force (F_aero + T) / m (what an accelerometer measures); altitude = height above the
ellipsoid; x_N, y_E, z_D the flat-Earth coordinates of the position (common/earth.geodetic_to_flat
about the initial latitude and longitude, z_D = -altitude), so the same numbers mean the same on
both Earths near the start point. Added: geodetic latitude and longitude, the ECEF position and the
velocity relative to the Earth in ECEF axes, the gravitation in local NED.
"""
from __future__ import annotations

import math
import math as libm  # the C library's math functions; C calls where compiled (round_earth.pxd)
from typing import Sequence

from ..common import earth
from ..common.earth import GeodeticOrigin, Planet, geodetic_of_ecef
from ..common.errors import ParameterError
from ..common.parameters import declared
from ..common.steps import MAX_INTERNAL_STEP
from .aircraft import Aircraft
from .core import (DEFAULT_INPUTS, INPUT_NAMES, OUTPUT_NAMES, AirframeSettings, HeldInputs, InitialCondition,
                   LoadsAtState, MassProperties, _advanced, _rk4_step,
                   matrix_of_quaternion, quaternion_from_euler, wind_axes_and_attitude)

# The outputs both Earth models add to core.OUTPUT_NAMES (units and descriptions: fmu.py).
GEODETIC_OUTPUT_NAMES: tuple[str, ...] = (
    "latitude", "longitude", "position_ecef_x", "position_ecef_y", "position_ecef_z",
    "velocity_ecef_x", "velocity_ecef_y", "velocity_ecef_z",
    "gravity_north", "gravity_east", "gravity_down",
)
_ALL_OUTPUT_NAMES = OUTPUT_NAMES + GEODETIC_OUTPUT_NAMES  # output_values' order
_N_INPUTS = len(INPUT_NAMES)  # the first output's slot in a values block (common/exchange.py)
TWO_PI = 2.0 * math.pi  # a full turn of longitude (rad)


def quaternion_from_matrix(c11: float, c12: float, c13: float, c21: float, c22: float, c23: float,
                           c31: float, c32: float, c33: float) -> tuple[float, float, float, float]:
    """The unit quaternion (scalar first, q0 >= 0) of a direction cosine matrix in the flat core's
    C_bn(q) form (Stevens & Lewis), by Shepperd's method (the largest of the four squares first)."""
    t0, t1, t2, t3 = (1.0 + c11 + c22 + c33, 1.0 + c11 - c22 - c33, 1.0 - c11 + c22 - c33,
                      1.0 - c11 - c22 + c33)
    if t0 >= t1 and t0 >= t2 and t0 >= t3:
        s = 2.0 * libm.sqrt(t0)
        a, b, c, d = 0.25 * s, (c23 - c32) / s, (c31 - c13) / s, (c12 - c21) / s
    elif t1 >= t2 and t1 >= t3:
        s = 2.0 * libm.sqrt(t1)
        a, b, c, d = (c23 - c32) / s, 0.25 * s, (c12 + c21) / s, (c31 + c13) / s
    elif t2 >= t3:
        s = 2.0 * libm.sqrt(t2)
        a, b, c, d = (c31 - c13) / s, (c12 + c21) / s, 0.25 * s, (c23 + c32) / s
    else:
        s = 2.0 * libm.sqrt(t3)
        a, b, c, d = (c12 - c21) / s, (c31 + c13) / s, (c23 + c32) / s, 0.25 * s
    if a >= 0.0:
        return a, b, c, d
    return -a, -b, -c, -d


def _product(a, b):
    """The 3x3 matrix product a b, both row by row (9 values), written out."""
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = a
    b11, b12, b13, b21, b22, b23, b31, b32, b33 = b
    return (a11 * b11 + a12 * b21 + a13 * b31, a11 * b12 + a12 * b22 + a13 * b32,
            a11 * b13 + a12 * b23 + a13 * b33,
            a21 * b11 + a22 * b21 + a23 * b31, a21 * b12 + a22 * b22 + a23 * b32,
            a21 * b13 + a22 * b23 + a23 * b33,
            a31 * b11 + a32 * b21 + a33 * b31, a31 * b12 + a32 * b22 + a33 * b32,
            a31 * b13 + a32 * b23 + a33 * b33)


def _transposed(a):
    a11, a12, a13, a21, a22, a23, a31, a32, a33 = a
    return (a11, a21, a31, a12, a22, a32, a13, a23, a33)


def _ned_to_eci(latitude: float, longitude: float, theta: float):
    """C_in row by row (9 values): local NED at (latitude, longitude) -> ECI, the Earth turned by
    theta = omega_e t about z: C_ie(theta) C_en (common/earth.ned_to_ecef_matrix), written out.
    The longitude in ECI is longitude + theta, so C_in is C_en at that longitude."""
    lam = longitude + theta
    sf, cf, sl, cl = libm.sin(latitude), libm.cos(latitude), libm.sin(lam), libm.cos(lam)
    return (-sf * cl, -sl, -cf * cl, -sf * sl, cl, -cf * sl, cf, 0.0, -sf)


def initial_state(planet: Planet, initial, origin: GeodeticOrigin) -> tuple[float, ...]:
    """The 13 ECI states at t = 0 of a core.InitialCondition (ECI = ECEF at t = 0).

    Position: geodetic (latitude, longitude) = common/earth.flat_to_geodetic of (x_N, y_E) about
    the origin (initial_latitude, initial_longitude), height -z_D. Velocity relative to the Earth: C_bw(alpha,
    beta) [V, 0, 0] in body axes; attitude: the Euler angles relative to the local NED frame; body
    rates p, q, r relative to the inertial frame.
    """
    lat, lon = earth.flat_to_geodetic(planet, origin.latitude, origin.longitude,
                                      initial.x_N, initial.y_E)
    x, y, z = earth.geodetic_to_ecef(planet, lat, lon, -initial.z_D)
    c_bn = tuple(matrix_of_quaternion(*quaternion_from_euler(initial.phi, initial.theta, initial.psi)))
    c_bi = tuple(_product(c_bn, _transposed(_ned_to_eci(lat, lon, 0.0))))  # C_bn C_ne, ECI = ECEF now
    u, v, w = initial.body_velocity()
    # Earth-relative velocity in ECEF = C_bi^T [u, v, w]; inertial: + omega_e x r.
    ve = [c_bi[i] * u + c_bi[3 + i] * v + c_bi[6 + i] * w for i in range(3)]
    omega = planet.rotation_rate
    return (ve[0] - omega * y, ve[1] + omega * x, ve[2], initial.p, initial.q, initial.r,
            *quaternion_from_matrix(*c_bi), x, y, z)


class RoundEarthAirframeModel:
    """The airframe over a round, rotating Earth (module docstring): core.AirframeModel's inputs
    (INPUT_NAMES, checked against the same declarations) and RK4 at <= max_internal_step with the
    inputs held, with the 13 states in ECI and the outputs relative to the local NED frame.

    aircraft: an aircraft.Aircraft; initial: a core.InitialCondition; planet: a common/earth.Planet
    (earth.wgs84(), earth.sphere(...)); origin: the start point (common/earth.GeodeticOrigin).
    `state` is the ECI state (module docstring); `time` (s) is also the Earth's rotation since t = 0.
    """

    def __init__(self, aircraft: Aircraft, initial: InitialCondition, planet: Planet,
                 origin: GeodeticOrigin = GeodeticOrigin(), inputs: Sequence[float] = DEFAULT_INPUTS,
                 max_internal_step: float = MAX_INTERNAL_STEP):
        self.aircraft = aircraft.validate()
        self.initial = initial.validate()
        self.planet = planet
        self.origin = origin.validate()
        self.max_internal_step = declared(AirframeSettings, "max_internal_step").check(
            ParameterError, "max_internal_step", max_internal_step)
        self._aerodynamics, self._engine = self.aircraft.aerodynamics, self.aircraft.engine
        self._mass = MassProperties(self.aircraft)
        self._held = HeldInputs()
        self._at_state = LoadsAtState()
        # GM, 3/2 J2 a^2 (the J2 term's constant), omega_e, a, f
        self._planet_data = (planet.gm, 1.5 * planet.j2 * planet.semi_major_axis ** 2,
                             planet.rotation_rate, planet.semi_major_axis, planet.flattening)
        # The start point's flat-Earth mapping (common/earth.geodetic_to_flat): lat0, lon0, M, N cos lat0
        m, n = earth.radii_of_curvature(planet, self.origin.latitude)
        self._origin_data = (self.origin.latitude, self.origin.longitude, m,
                             n * math.cos(self.origin.latitude))
        self._state = initial_state(planet, self.initial, self.origin)
        self.time = 0.0
        self._frame_held = (0.0, 0.0, 0.0, -self.initial.z_D)
        # (time, height) of the last outputs: below_ground after output_values at the same state
        # needs no second geodetic conversion; NaN: none (the state setter clears it too).
        self._output_height = (math.nan, 0.0)
        self.set_inputs(inputs)
        self._hold_frame()

    def __reduce__(self):
        return (_restored_round_model, (self.aircraft, self.initial, self.planet, self.origin,
                                        self.inputs, self.max_internal_step, self.state, self.time))

    @property
    def state(self) -> list[float]:
        """The 13 ECI states (module docstring; SI): a new list, assign to set them."""
        return list(self._state)

    @state.setter
    def state(self, x: Sequence[float]) -> None:
        self._state = _state_tuple(x)
        self._output_height = (math.nan, 0.0)

    # -- inputs ---------------------------------------------------------------------------------------
    def set_inputs(self, inputs: Sequence[float]) -> None:
        """Check and hold the inputs (core.INPUT_NAMES order) until the next call, as
        core.AirframeModel does (core.HeldInputs.hold)."""
        self._held.hold(self.aircraft, inputs)

    @property
    def inputs(self) -> tuple[float, ...]:
        """The inputs held (core.INPUT_NAMES order), as set by `set_inputs`."""
        return self._held.values()

    # -- what an RK4 step holds ----------------------------------------------------------------------
    def _local_frame(self, x, time: float):
        """(latitude, longitude, height, C_in row by row: 12 values) at ECI state x and time t."""
        theta = self._planet_data[2] * time
        c, s = libm.cos(theta), libm.sin(theta)
        px, py = x[10], x[11]
        # ECEF position = C_ie^T r_i
        lat, lon, height = geodetic_of_ecef(self._planet_data[3], self._planet_data[4],
                                            c * px + s * py, -s * px + c * py, x[12])
        i11, i12, i13, i21, i22, i23, i31, i32, i33 = _ned_to_eci(lat, lon, theta)
        return lat, lon, height, i11, i12, i13, i21, i22, i23, i31, i32, i33

    def _hold_frame(self) -> None:
        """The held NED wind in ECI and the engine's altitude at the current state (module docstring)."""
        _, _, height, i11, i12, i13, i21, i22, i23, i31, i32, i33 = self._local_frame(self._state, self.time)
        wn, we, wd = self._held.wind_north, self._held.wind_east, self._held.wind_down
        self._frame_held = (i11 * wn + i12 * we + i13 * wd, i21 * wn + i22 * we + i23 * wd,
                            i31 * wn + i32 * we + i33 * wd, height)

    def step(self, inputs: Sequence[float], h: float) -> None:
        """Advance by h seconds with `inputs` (INPUT_NAMES order) held; RK4 sub-steps
        <= max_internal_step, the local frame taken at the start of each."""
        self.set_inputs(inputs)
        self._advance(h)

    def _advance(self, h: float) -> None:
        """Advance by h seconds with the inputs held, as `step` does."""
        n_sub = max(1, int(libm.ceil(h / self.max_internal_step - 1e-9)))
        dt = h / n_sub
        t0 = self.time
        for i in range(n_sub):
            self.time = t0 + i * dt
            self._hold_frame()
            self._rk4(dt)
        self.time = t0 + h

    def _rk4(self, dt: float) -> None:
        """One classic RK4 step of dt seconds, the quaternion renormalised: core.py's stages on
        the ECI state, which has the flat state's layout (the quaternion at the same places)."""
        half = 0.5 * dt
        x = self._state
        k1 = self._evaluate(x)
        k2 = self._evaluate(_advanced(x, half, k1))
        k3 = self._evaluate(_advanced(x, half, k2))
        k4 = self._evaluate(_advanced(x, dt, k3))
        self._state = _rk4_step(x, k1, k2, k3, k4, dt)

    def step_block(self, values, h: float) -> None:
        """One FMI step: advance by h seconds with the inputs read from the values block
        (INPUT_NAMES order), then write the outputs into it after them (core.OUTPUT_NAMES, then
        GEODETIC_OUTPUT_NAMES; common/exchange.py), as core.AirframeModel.step_block does."""
        self._held.hold_block(self.aircraft, values)
        self._advance(h)
        self.write_block(values)

    def write_block(self, values) -> None:
        """Write every output into its slot of the values block, after the inputs."""
        outputs = self.output_values()
        for i in range(len(outputs)):
            values[_N_INPUTS + i] = outputs[i]

    def derivative(self, x: Sequence[float]) -> list[float]:
        """d(state)/dt at ECI state x (13 values, SI) with the held inputs and frame."""
        return list(self._evaluate(_state_tuple(x)))

    # -- dynamics -------------------------------------------------------------------------------------
    def _loads_at(self, x, frame):
        """The model's core.LoadsAtState, filled for ECI state x with the held inputs (C_bi in the
        place of C_bn); frame: the wind in ECI (3) and the engine's altitude."""
        vx, vy, vz, p, q, r, q0, q1, q2, q3, px, py, pz = x
        held, at = self._held, self._at_state
        wix, wiy, wiz, height = frame
        omega = self._planet_data[2]
        # C_bi(q), the flat core's formula.
        c11, c12, c13, c21, c22, c23, c31, c32, c33 = matrix_of_quaternion(q0, q1, q2, q3)
        # Air-relative velocity in ECI: v_i - omega_e x r_i - wind_i, omega_e x r = (-w y, w x, 0).
        ax, ay, az = vx + omega * py - wix, vy - omega * px - wiy, vz - wiz
        u_r = c11 * ax + c12 * ay + c13 * az - held.turbulence_u
        v_r = c21 * ax + c22 * ay + c23 * az - held.turbulence_v
        w_r = c31 * ax + c32 * ay + c33 * az - held.turbulence_w
        at.air_data_and_loads(held, self._aerodynamics, self._engine, u_r, v_r, w_r, p, q, r, height)
        at.c11, at.c12, at.c13, at.c21, at.c22, at.c23 = c11, c12, c13, c21, c22, c23
        at.c31, at.c32, at.c33 = c31, c32, c33
        return at

    def _evaluate(self, x):
        """d(state)/dt (13 values, ECI) at ECI state x with the held inputs (module docstring)."""
        vx, vy, vz, p, q, r, q0, q1, q2, q3, px, py, pz = x
        at, j = self._loads_at(x, self._frame_held), self._mass
        m = j.mass
        gm, j2_a2 = self._planet_data[0], self._planet_data[1]
        # Specific force in body axes, to ECI: C_bi^T f_b.
        sx, sy, sz = (at.aero_x + at.thrust_x) / m, (at.aero_y + at.thrust_y) / m, (at.aero_z + at.thrust_z) / m
        # Gravitation (common/earth.gravitation, written out: it runs 4 times per step).
        r2 = px * px + py * py + pz * pz
        mu_r3 = gm / (r2 * libm.sqrt(r2))
        k = j2_a2 / r2
        zz = 5.0 * pz * pz / r2
        radial = mu_r3 * (1.0 + k * (1.0 - zz))
        # Rotation: J^-1 (M - omega x J omega)
        dp, dq, dr = j.angular_acceleration(at, p, q, r)
        return (
            at.c11 * sx + at.c21 * sy + at.c31 * sz - radial * px,
            at.c12 * sx + at.c22 * sy + at.c32 * sz - radial * py,
            at.c13 * sx + at.c23 * sy + at.c33 * sz - mu_r3 * (1.0 + k * (3.0 - zz)) * pz,
            dp, dq, dr,
            0.5 * (-q1 * p - q2 * q - q3 * r), 0.5 * (q0 * p + q2 * r - q3 * q),
            0.5 * (q0 * q - q1 * r + q3 * p), 0.5 * (q0 * r + q1 * q - q2 * p),
            vx, vy, vz,
        )

    # -- outputs --------------------------------------------------------------------------------------
    @property
    def below_ground(self) -> bool:
        """True when the height above the ellipsoid is below 0 (there is no ground model)."""
        if self._output_height[0] == self.time:
            return self._output_height[1] < 0.0
        return self._local_frame(self._state, self.time)[2] < 0.0

    def output_values(self) -> tuple[float, ...]:
        """Every output at the current state and held inputs, core.OUTPUT_NAMES then
        GEODETIC_OUTPUT_NAMES, SI units (module docstring)."""
        x = self._state
        vx, vy, vz, p, q, r, q0, q1, q2, q3, px, py, pz = x
        lat, lon, height, i11, i12, i13, i21, i22, i23, i31, i32, i33 = self._local_frame(x, self.time)
        self._output_height = (self.time, height)
        c_in = (i11, i12, i13, i21, i22, i23, i31, i32, i33)
        c11, c12, c13, c21, c22, c23, c31, c32, c33 = _product(matrix_of_quaternion(q0, q1, q2, q3), c_in)
        # The wind at this instant, in the frame of this instant.
        wn, we, wd = self._held.wind_north, self._held.wind_east, self._held.wind_down
        frame = (i11 * wn + i12 * we + i13 * wd, i21 * wn + i22 * we + i23 * wd,
                 i31 * wn + i32 * we + i33 * wd, height)
        at = self._loads_at(x, frame)
        fx, fy, fz, speed = at.aero_x, at.aero_y, at.aero_z, at.airspeed
        omega = self._planet_data[2]
        # Earth-relative velocity: ECI, then NED (C_in^T), then body (C_bn).
        ax, ay, az = vx + omega * py, vy - omega * px, vz
        v_n = i11 * ax + i21 * ay + i31 * az
        v_e = i12 * ax + i22 * ay + i32 * az
        v_d = i13 * ax + i23 * ay + i33 * az
        u = c11 * v_n + c12 * v_e + c13 * v_d
        v = c21 * v_n + c22 * v_e + c23 * v_d
        w = c31 * v_n + c32 * v_e + c33 * v_d
        lift, drag, side, gamma, mu, chi, phi, theta, psi = wind_axes_and_attitude(
            at, c11, c12, c13, c21, c22, c23, c31, c32, c33)
        # Gravitation (as _evaluate), in local NED.
        r2 = px * px + py * py + pz * pz
        mu_r3 = self._planet_data[0] / (r2 * libm.sqrt(r2))
        k = self._planet_data[1] / r2
        zz = 5.0 * pz * pz / r2
        radial = mu_r3 * (1.0 + k * (1.0 - zz))
        gx, gy, gz = -radial * px, -radial * py, -mu_r3 * (1.0 + k * (3.0 - zz)) * pz
        g_n = i11 * gx + i21 * gy + i31 * gz
        g_e = i12 * gx + i22 * gy + i32 * gz
        g_d = i13 * gx + i23 * gy + i33 * gz
        m = self._mass.mass
        f_x, f_y, f_z = (fx + at.thrust_x) / m, (fy + at.thrust_y) / m, (fz + at.thrust_z) / m
        # x_N, y_E: common/earth.geodetic_to_flat about the start point, written out.
        x_n = (lat - self._origin_data[0]) * self._origin_data[2]
        y_e = libm.remainder(lon - self._origin_data[1], TWO_PI) * self._origin_data[3]  # across the date line
        # ECEF position and Earth-relative velocity: C_ie^T (turned back by theta).
        c, s = libm.cos(omega * self.time), libm.sin(omega * self.time)
        # The attitude relative to NED as a quaternion (unpacked: a C tuple where compiled).
        n0, n1, n2, n3 = quaternion_from_matrix(c11, c12, c13, c21, c22, c23, c31, c32, c33)
        return (
            speed, at.alpha, at.beta, gamma, mu, chi,
            p, q, r, phi, theta, psi, n0, n1, n2, n3,
            x_n, y_e, -height, u, v, w,
            height, earth.geopotential_altitude(height), v_n, v_e, v_d,
            f_x, f_y, f_z, -f_z / libm.sqrt(g_n * g_n + g_e * g_e + g_d * g_d),
            0.5 * self._held.density * speed * speed, speed / self._held.speed_of_sound,
            lift, drag, side, fx, fy, fz, at.aero_l, at.aero_m, at.aero_n,
            at.thrust_x, at.thrust_y, at.thrust_z, at.thrust_l, at.thrust_m, at.thrust_n,
            lat, lon, c * px + s * py, -s * px + c * py, pz,
            c * ax + s * ay, -s * ax + c * ay, az,
            g_n, g_e, g_d,
        )


def _state_tuple(x: Sequence[float]) -> tuple:
    """The 13 ECI states as a tuple of floats; ValueError naming the count otherwise."""
    values = tuple(map(float, x))
    if len(values) != 13:
        raise ValueError(f"{len(values)} state values given, 13 expected (vx, vy, vz, p, q, r, "
                         "q0..q3, x, y, z in ECI)")
    return values


def _restored_round_model(aircraft, initial, planet, origin, inputs, max_internal_step, state, time):
    """A RoundEarthAirframeModel as its __reduce__ recorded it (an unpickled FMU state)."""
    model = RoundEarthAirframeModel(aircraft, initial, planet, origin, inputs, max_internal_step)
    model.state, model.time = state, time
    model._hold_frame()
    return model


def block_view(values):
    """`values`, a values block, as this module's step_block takes it fastest
    (common/exchange.py: made once per instance)."""
    return values
