"""Airframe physics: 6-DOF rigid body over a flat, non-rotating Earth, with aerodynamics and thrust.

Frames (README.md, "Frames and state"): NED inertial, FRD body at the CG, wind axes along the air-relative
velocity. Quaternion q = [q0, q1, q2, q3] (scalar first), attitude of the body relative to NED;
C_bn(q) is the NED-to-body direction cosine matrix (Stevens & Lewis form).

Integrated state (13): body inertial velocity u, v, w (m/s); body rates p, q, r (rad/s);
quaternion q0..q3 (-); NED position x_N, y_E, z_D (m). Equations (README.md, "Equations",
which replace the document's eqs 1-17: docs/deviations.md):

    [u_r, v_r, w_r] = [u, v, w] - (turbulence_body + C_bn wind_NED)       eqs 49-51
    V = |v_r|, alpha = atan2(w_r, u_r), beta = asin(v_r / V)              eqs 52-54
    p_r, q_r, r_r = p - p_gust, q - q_gust, r - r_gust                    eqs 58-60
    F_aero, M_aero = aircraft.aerodynamics(...)  (document: eqs 61-73)    aircraft.py
    T_E = aircraft.engine(thrust, throttle, h, Mach)  (document: thrust)
    T_b = zeta_f T_E [cos dz cos dy, cos dz sin dy, sin dz]               eqs 74-76
    M_T = r_T x T_b                                                       eqs 77-79
    d[u,v,w]/dt = (F_aero + T_b)/m + C_bn [0, 0, g] - omega x [u, v, w]
    d(omega)/dt = J^-1 (M_aero + M_T - omega x J omega)
    dq/dt       = 1/2 q (x) [0, p, q, r]                                  eq 13
    d[x_N, y_E, z_D]/dt = C_bn^T [u, v, w]

The aircraft (aircraft.py) is a data set: the document's (linear derivatives, Table 2) or NASA's
F-16 (DaveML tables, nasa_f16.py). Its aerodynamic loads vanish with the airspeed, so V = 0 (a body
dropped from rest) is a valid state. At V = 0 the wind axes are undefined; alpha = beta = 0 is
reported (C_bw = I).

Integration: classic RK4 at an internal step of at most 1 ms (document section 11), larger
communication steps sub-stepped, inputs held over the step, quaternion renormalised after every
internal step. Float arithmetic on scalars (on 3-vectors several times faster than numpy in
Python). The module is also compiled (fmus/kernels.py: same source, same numbers); the C types of
that build are declared in core.pxd, not here (docs/kernels.md).

The document's 22 "states" (V, alpha, beta, gamma, mu, chi, p, q, r, phi, theta, psi, q0..q3,
x_N, y_E, z_D, u, v, w) are outputs computed from the 13 integrated states (`AirframeModel.outputs`).
"""
from __future__ import annotations

import math
import math as libm  # the C library's math functions; C calls where compiled (core.pxd)
from dataclasses import dataclass, fields
from typing import Sequence

from ..common.channels import ACTUATOR_CHANNELS
from ..common.earth import geopotential_altitude
from ..common.errors import InputError, ParameterError, check_finite
from ..common.parameters import Declaration, check_declared, declared, parameter
from ..common.steps import MAX_INTERNAL_STEP  # the RK4 step's default ceiling; larger steps are sub-stepped
from .aircraft import Aircraft, document_aircraft
from .aircraft_data import F16_DOCUMENT, STANDARD_GRAVITY, AircraftData

# Inputs, in the order `AirframeModel.step` takes them. The six actuator positions carry the
# Actuators FMU's output names so a master can connect by name. `throttle` (0..1) drives the engine
# of a data set with an engine model (nasa_f16); the document's engine is the `thrust` input.
INPUT_NAMES: tuple[str, ...] = (
    *ACTUATOR_CHANNELS,
    "turbulence_u", "turbulence_v", "turbulence_w", "gust_p", "gust_q", "gust_r",
    "wind_north", "wind_east", "wind_down", "density", "speed_of_sound", "throttle",
)
_N_INPUTS = len(INPUT_NAMES)  # the first output's slot in a values block (common/exchange.py)
# Sea-level ISA values for the inputs a host has not set yet (all others 0).
SEA_LEVEL_DENSITY = 1.225  # kg/m^3
SEA_LEVEL_SPEED_OF_SOUND = 340.294  # m/s
DEFAULT_INPUTS: tuple[float, ...] = (0.0,) * 15 + (SEA_LEVEL_DENSITY, SEA_LEVEL_SPEED_OF_SOUND, 0.0)

# The least speed of sound accepted, m/s. The Mach number V/a needs a > 0, and FMI can only state
# a closed minimum: a positive floor far below any gas an aircraft flies in (air has a = 1 m/s at
# 2.5 mK; the ISA's coldest air, at 84.852 km, 274 m/s).
MIN_SPEED_OF_SOUND = 1.0

# The inputs with an allowed range (every input must be finite), in INPUT_NAMES order: unit,
# description, range. The core checks them (set_inputs) and the facade declares them from here,
# the FMI min/max being the ranges' finite ends, which are closed.
BOUNDED_INPUTS: dict[str, Declaration] = {
    "density": Declaration("kg/m3", "air density rho (eq 64; from the atmosphere)",
                           0.0, math.inf, high_open=True),
    "speed_of_sound": Declaration("m/s", "speed of sound a (for the Mach number V/a; from the "
                                  f"atmosphere), at least {MIN_SPEED_OF_SOUND:g} m/s",
                                  MIN_SPEED_OF_SOUND, math.inf, high_open=True),
    "throttle": Declaration("1", "throttle (power lever) 0..1, 0.5 = military power, 1 = maximum "
                            "afterburner; drives the engine of aircraft = nasa_f16 (the document's "
                            "engine is the thrust input)", 0.0, 1.0),
}
# Their bounds as plain floats, for set_inputs' one comparison per input (closed lower ends, an
# infinite upper end for density and speed_of_sound, as declared above).
_DENSITY_MIN = BOUNDED_INPUTS["density"].low
_SPEED_OF_SOUND_MIN = BOUNDED_INPUTS["speed_of_sound"].low
_THROTTLE_MIN, _THROTTLE_MAX = BOUNDED_INPUTS["throttle"].low, BOUNDED_INPUTS["throttle"].high


@dataclass(frozen=True)
class InitialCondition:
    """State at t = 0 (document section 11 defaults; README.md, "The document's scenario").

    The body velocity is [u, v, w] = C_bw(alpha, beta) [V, 0, 0], i.e. V, alpha, beta are taken
    relative to the ground (they are the air-relative values in still air). The document's
    "u = 200, v = w = 0" contradicts alpha = 0.05 and is not used. z_D = -10 m is h = 10 m.
    """

    # The Airframe FMU's initial_<field> parameters: default, unit, description, allowed range.
    airspeed: float = parameter(200.0, "m/s", "V0; [u, v, w] = C_bw(alpha0, beta0) [V0, 0, 0] "
                                "(section 11: 200)", low=0.0, high_open=True)
    alpha: float = parameter(0.05, "rad", "alpha0, angle of attack (section 11: 0.05)",
                             low=-math.pi, high=math.pi)
    beta: float = parameter(0.0, "rad", "beta0, sideslip (section 11: 0)",
                            low=-math.pi / 2, high=math.pi / 2)
    p: float = parameter(0.0, "rad/s", "body roll rate p (section 11: 0)")
    q: float = parameter(0.0, "rad/s", "body pitch rate q (section 11: 0)")
    r: float = parameter(0.0, "rad/s", "body yaw rate r (section 11: 0)")
    phi: float = parameter(0.0, "rad", "Euler roll angle phi (section 11: 0)")
    theta: float = parameter(0.05, "rad", "Euler pitch angle theta (section 11: 0.05)",
                             low=-math.pi / 2, high=math.pi / 2)
    psi: float = parameter(0.0, "rad", "Euler yaw angle psi (section 11: 0)")
    x_N: float = parameter(0.0, "m", "north position (section 11: 0)")
    y_E: float = parameter(0.0, "m", "east position (section 11: 0)")
    z_D: float = parameter(-10.0, "m", "down position; section 11's (0, 0, 10) read as h = 10 m, "
                           "so z_D = -10")  # altitude h = -z_D

    def validate(self) -> "InitialCondition":
        """Raise ParameterError naming the first value out of range; return self if all are fine."""
        check_declared(ParameterError, self, prefix="initial_")
        for f in fields(self):
            check_finite(ParameterError, f"initial_{f.name}", getattr(self, f.name), "a finite number")
        return self

    def body_velocity(self) -> tuple[float, float, float]:
        """[u, v, w] = C_bw [V, 0, 0] (m/s)."""
        ca, sa, cb, sb = math.cos(self.alpha), math.sin(self.alpha), math.cos(self.beta), math.sin(self.beta)
        return self.airspeed * ca * cb, self.airspeed * sb, self.airspeed * sa * cb

    def state(self) -> list[float]:
        """The 13 integrated states at t = 0."""
        u, v, w = self.body_velocity()
        return [u, v, w, self.p, self.q, self.r,
                *quaternion_from_euler(self.phi, self.theta, self.psi),
                self.x_N, self.y_E, self.z_D]


# -- kinematics ------------------------------------------------------------------------------------
def quaternion_from_euler(phi: float, theta: float, psi: float) -> tuple[float, float, float, float]:
    """Unit quaternion of the 3-2-1 (yaw psi, pitch theta, roll phi) Euler angles (rad)."""
    cf, sf = math.cos(phi / 2), math.sin(phi / 2)
    ct, st = math.cos(theta / 2), math.sin(theta / 2)
    cp, sp = math.cos(psi / 2), math.sin(psi / 2)
    return (cf * ct * cp + sf * st * sp, sf * ct * cp - cf * st * sp,
            cf * st * cp + sf * ct * sp, cf * ct * sp - sf * st * cp)


def matrix_of_quaternion(q0: float, q1: float, q2: float, q3: float
                         ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """C(q) row by row (9 values), Stevens & Lewis: C_bn, NED to body, of the attitude quaternion
    (on the round Earth, round_earth.py, C_bi of the attitude relative to ECI)."""
    a0, a1, a2, a3 = q0 * q0, q1 * q1, q2 * q2, q3 * q3
    return (a0 + a1 - a2 - a3, 2.0 * (q1 * q2 + q0 * q3), 2.0 * (q1 * q3 - q0 * q2),
            2.0 * (q1 * q2 - q0 * q3), a0 - a1 + a2 - a3, 2.0 * (q2 * q3 + q0 * q1),
            2.0 * (q1 * q3 + q0 * q2), 2.0 * (q2 * q3 - q0 * q1), a0 - a1 - a2 + a3)


def euler_321(c11: float, c12: float, c13: float, c23: float, c33: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a matrix R1(roll) R2(pitch) R3(yaw) from its elements (rad)."""
    return libm.atan2(c23, c33), -libm.asin(max(-1.0, min(1.0, c13))), libm.atan2(c12, c11)


def euler_rates(p: float, q: float, r: float, phi: float, theta: float) -> tuple[float, float, float]:
    """(phi', theta', psi') (rad/s) of the 3-2-1 Euler angles from the body rates p, q, r (rad/s):
    phi' = p + tan(theta) (q sin phi + r cos phi), theta' = q cos phi - r sin phi,
    psi' = (q sin phi + r cos phi) / cos theta; singular at theta = +-90 deg."""
    sf, cf = math.sin(phi), math.cos(phi)
    return p + math.tan(theta) * (q * sf + r * cf), q * cf - r * sf, (q * sf + r * cf) / math.cos(theta)


# -- loads -------------------------------------------------------------------------------------------
def thrust_loads(ac: Aircraft, thrust: float, nozzle_yaw: float, nozzle_pitch: float
                 ) -> tuple[float, float, float, float, float, float]:
    """Thrust force T_b (N, eqs 74-76) and its moment r_T x T_b (N m, eqs 77-79), body axes.

    nozzle_pitch = dz and nozzle_yaw = dy (rad), sections 4.2 and 8.1; thrust = T_E (N).
    """
    t = ac.nozzle_loss * thrust
    tx = t * math.cos(nozzle_pitch) * math.cos(nozzle_yaw)
    ty = t * math.cos(nozzle_pitch) * math.sin(nozzle_yaw)
    tz = t * math.sin(nozzle_pitch)
    x, y, z = ac.engine_x, ac.engine_y, ac.engine_z
    return tx, ty, tz, y * tz - z * ty, z * tx - x * tz, x * ty - y * tx


class HeldInputs:
    """The inputs held over a step, under their INPUT_NAMES names (SI, rad), and what follows from
    them for the whole step: the thrust force and moment per newton of T_E (eqs 74-79). `hold`
    checks and fills them, for the flat and the round Earth (round_earth.py) alike."""

    def __init__(self):
        self.aileron = self.elevator = self.rudder = 0.0  # da, de, dr
        self.nozzle_yaw = self.nozzle_pitch = math.nan  # dy, dz; NaN: no thrust axis computed yet
        self.thrust = self.throttle = 0.0  # T_E (N, document engine); power lever (nasa_f16 engine)
        self.turbulence_u = self.turbulence_v = self.turbulence_w = 0.0  # body axes (eqs 49-51)
        self.gust_p = self.gust_q = self.gust_r = 0.0  # eqs 58-60
        self.wind_north = self.wind_east = self.wind_down = 0.0  # steady wind, NED
        self.density, self.speed_of_sound = SEA_LEVEL_DENSITY, SEA_LEVEL_SPEED_OF_SOUND
        # T_b / T_E = zeta_f [cos dz cos dy, cos dz sin dy, sin dz] and (r_T x T_b) / T_E
        self.thrust_axis_x = self.thrust_axis_y = self.thrust_axis_z = 0.0
        self.thrust_arm_l = self.thrust_arm_m = self.thrust_arm_n = 0.0

    def hold(self, aircraft: Aircraft, inputs: Sequence[float]) -> None:
        """Check the inputs (INPUT_NAMES order) and hold them: each finite, density, speed of
        sound and throttle within BOUNDED_INPUTS (InputError naming the first that is not); on an
        error the inputs held before stay held. The thrust axis is the aircraft's (eqs 74-79)."""
        if len(inputs) != len(INPUT_NAMES):
            raise ValueError(f"{len(inputs)} inputs given, {len(INPUT_NAMES)} expected: {INPUT_NAMES}")
        (da, de, dr, dy, dz, thrust, tu, tv, tw, pg, qg, rg, wn, we, wd,
         rho, speed_of_sound, throttle) = inputs
        self._hold(aircraft, da, de, dr, dy, dz, thrust, tu, tv, tw, pg, qg, rg, wn, we, wd,
                   rho, speed_of_sound, throttle)

    def hold_block(self, aircraft: Aircraft, values) -> None:
        """`hold` of the inputs in the first slots of a values block (INPUT_NAMES order,
        common/exchange.py)."""
        self._hold(aircraft, values[0], values[1], values[2], values[3], values[4], values[5],
                   values[6], values[7], values[8], values[9], values[10], values[11], values[12],
                   values[13], values[14], values[15], values[16], values[17])

    def _hold(self, aircraft: Aircraft, da: float, de: float, dr: float, dy: float, dz: float,
              thrust: float, tu: float, tv: float, tw: float, pg: float, qg: float, rg: float,
              wn: float, we: float, wd: float, rho: float, speed_of_sound: float,
              throttle: float) -> None:
        """`hold` of the inputs one by one (INPUT_NAMES order)."""
        # NaN or inf somewhere: the sum is not finite (one sum is cheaper than 18 checks).
        if not libm.isfinite(da + de + dr + dy + dz + thrust + tu + tv + tw + pg + qg + rg + wn + we
                             + wd + rho + speed_of_sound + throttle):
            for name, value in zip(INPUT_NAMES, (da, de, dr, dy, dz, thrust, tu, tv, tw, pg, qg, rg,
                                                 wn, we, wd, rho, speed_of_sound, throttle)):
                check_finite(InputError, name, value, "any finite value")
        # All finite now: the hard ranges are one comparison each (the checks give the message).
        if not (rho >= _DENSITY_MIN and speed_of_sound >= _SPEED_OF_SOUND_MIN
                and _THROTTLE_MIN <= throttle <= _THROTTLE_MAX):
            for name, value in zip(BOUNDED_INPUTS, (rho, speed_of_sound, throttle)):
                BOUNDED_INPUTS[name].check(InputError, name, value)
        if dy != self.nozzle_yaw or dz != self.nozzle_pitch:  # the nozzle moved: a new thrust axis
            (self.thrust_axis_x, self.thrust_axis_y, self.thrust_axis_z,
             self.thrust_arm_l, self.thrust_arm_m, self.thrust_arm_n) = thrust_loads(aircraft, 1.0, dy, dz)
        self.aileron, self.elevator, self.rudder, self.nozzle_yaw, self.nozzle_pitch = da, de, dr, dy, dz
        self.thrust, self.throttle = thrust, throttle
        self.turbulence_u, self.turbulence_v, self.turbulence_w = tu, tv, tw
        self.gust_p, self.gust_q, self.gust_r = pg, qg, rg
        self.wind_north, self.wind_east, self.wind_down = wn, we, wd
        self.density, self.speed_of_sound = rho, speed_of_sound

    def values(self) -> tuple[float, ...]:
        """The inputs held, in INPUT_NAMES order."""
        return tuple([getattr(self, name) for name in INPUT_NAMES])


class LoadsAtState:
    """What the derivative and the outputs take from one state with the held inputs (SI, body
    axes): C_bn row by row (c11 .. c33), the air data (airspeed V, alpha, beta and their cosines
    and sines), the aerodynamic force and moment (aero_x/y/z, aero_l/m/n: L, M, N about the CG)
    and the thrust force and moment (thrust_x/y/z, thrust_l/m/n). `AirframeModel` keeps one and
    `_loads_at` overwrites it, so that a derivative builds no object."""

    def __init__(self):
        self.c11 = self.c12 = self.c13 = self.c21 = self.c22 = self.c23 = 0.0
        self.c31 = self.c32 = self.c33 = 0.0
        self.airspeed = self.alpha = self.beta = 0.0
        self.cos_alpha = self.sin_alpha = self.cos_beta = self.sin_beta = 0.0
        self.aero_x = self.aero_y = self.aero_z = self.aero_l = self.aero_m = self.aero_n = 0.0
        self.thrust_x = self.thrust_y = self.thrust_z = 0.0
        self.thrust_l = self.thrust_m = self.thrust_n = 0.0

    def air_data_and_loads(self, held: HeldInputs, aerodynamics, engine, u_r: float, v_r: float,
                           w_r: float, p: float, q: float, r: float, altitude: float) -> None:
        """Fill the air data and the loads from the air-relative velocity [u_r, v_r, w_r] (m/s,
        body axes, eqs 49-51), the body rates p, q, r (rad/s) and the engine's altitude (m), with
        the held inputs: the same for the flat and the round Earth (round_earth.py)."""
        # V, alpha, beta (eqs 52-54); cos/sin of alpha and beta from the components (no trig calls).
        # At V = 0: alpha = beta = 0 (C_bw = I); along the y axis (u_r = w_r = 0): alpha = 0.
        vxz = libm.sqrt(u_r * u_r + w_r * w_r)
        speed = libm.sqrt(vxz * vxz + v_r * v_r)
        if vxz > 0.0:
            ca, sa = u_r / vxz, w_r / vxz
        else:
            ca, sa = 1.0, 0.0
        if speed > 0.0:
            cb, sb = vxz / speed, v_r / speed
            # |sb| <= 1 holds in floating point (sqrt(fl(x^2)) = |x|); the clamp guards underflow.
            beta = libm.asin(sb) if -1.0 <= sb <= 1.0 else libm.asin(max(-1.0, min(1.0, sb)))
        else:
            cb, sb, beta = 1.0, 0.0, 0.0
        alpha = libm.atan2(w_r, u_r)
        # Aerodynamic loads about the CG, body axes, with the air-relative rates of eqs 58-60.
        (self.aero_x, self.aero_y, self.aero_z, self.aero_l, self.aero_m, self.aero_n) = aerodynamics.loads(
            held.density, speed, alpha, beta, ca, sa, cb, sb,
            p - held.gust_p, q - held.gust_q, r - held.gust_r, held.aileron, held.elevator, held.rudder)
        # Engine thrust T_E at the altitude and Mach, along the held thrust axis.
        t_e = engine.thrust(held.thrust, held.throttle, altitude, speed / held.speed_of_sound)
        self.thrust_x, self.thrust_y, self.thrust_z = (
            t_e * held.thrust_axis_x, t_e * held.thrust_axis_y, t_e * held.thrust_axis_z)
        self.thrust_l, self.thrust_m, self.thrust_n = (
            t_e * held.thrust_arm_l, t_e * held.thrust_arm_m, t_e * held.thrust_arm_n)
        self.airspeed, self.alpha, self.beta = speed, alpha, beta
        self.cos_alpha, self.sin_alpha, self.cos_beta, self.sin_beta = ca, sa, cb, sb


class MassProperties:
    """Mass m (kg) and inertia J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]] (kg m^2) of an
    aircraft, with the elements of J^-1 the rotational equation takes (inv_xx, inv_yy, inv_xz,
    inv_zz; J^-1 has the same pattern as J, with +inv_xz off the diagonal)."""

    def __init__(self, aircraft: Aircraft):
        ac = aircraft
        self.mass, self.ixx, self.iyy, self.izz, self.ixz = ac.mass, ac.Ixx, ac.Iyy, ac.Izz, ac.Ixz
        delta = ac.Ixx * ac.Izz - ac.Ixz * ac.Ixz
        self.inv_xx, self.inv_yy = ac.Izz / delta, 1.0 / ac.Iyy
        self.inv_xz, self.inv_zz = ac.Ixz / delta, ac.Ixx / delta

    def angular_acceleration(self, at: LoadsAtState, p: float, q: float, r: float
                             ) -> tuple[float, float, float]:
        """d[p, q, r]/dt = J^-1 (M_aero + M_T - omega x J omega) (rad/s^2), the moments those of
        `at` and omega = [p, q, r] (rad/s); the same for the flat and the round Earth."""
        hx, hy, hz = self.ixx * p - self.ixz * r, self.iyy * q, self.izz * r - self.ixz * p
        mx = at.aero_l + at.thrust_l - (q * hz - r * hy)
        my = at.aero_m + at.thrust_m - (r * hx - p * hz)
        mz = at.aero_n + at.thrust_n - (p * hy - q * hx)
        return self.inv_xx * mx + self.inv_xz * mz, self.inv_yy * my, self.inv_xz * mx + self.inv_zz * mz


def wind_axes_and_attitude(at: LoadsAtState, c11: float, c12: float, c13: float, c21: float,
                           c22: float, c23: float, c31: float, c32: float, c33: float
                           ) -> tuple[float, float, float, float, float, float, float, float, float]:
    """(lift, drag, side force) (N), (gamma, mu, chi) and (phi, theta, psi) (rad) from the air data
    and aerodynamic force of `at` and the body's attitude C_bn (NED -> body, row by row): the
    outputs both Earth models compute alike (on the round Earth C_bn is relative to local NED)."""
    ca, sa, cb, sb = at.cos_alpha, at.sin_alpha, at.cos_beta, at.sin_beta
    fx, fy, fz = at.aero_x, at.aero_y, at.aero_z
    # Lift, drag, side force: the aerodynamic force in wind axes, C_bw^T F_aero = [-D, Y, -L].
    drag = -(ca * cb * fx + sb * fy + sa * cb * fz)
    side = -ca * sb * fx + cb * fy - sa * sb * fz
    lift = sa * fx - ca * fz
    # Wind axes in NED: C_wn = C_bw^T C_bn = R1(mu) R2(gamma) R3(chi); rows = C_bw columns.
    w11 = ca * cb * c11 + sb * c21 + sa * cb * c31
    w12 = ca * cb * c12 + sb * c22 + sa * cb * c32
    w13 = ca * cb * c13 + sb * c23 + sa * cb * c33
    w23 = -ca * sb * c13 + cb * c23 - sa * sb * c33
    w33 = -sa * c13 + ca * c33
    mu, gamma, chi = euler_321(w11, w12, w13, w23, w33)
    phi, theta, psi = euler_321(c11, c12, c13, c23, c33)
    return lift, drag, side, gamma, mu, chi, phi, theta, psi


# -- integration -------------------------------------------------------------------------------------
# The 13 states and their derivatives travel as tuples (u, v, w, p, q, r, q0, q1, q2, q3, x_N, y_E,
# z_D); where compiled they are C structs (core.pxd, `State`), so an RK4 step builds no object.
def _advanced(x, h: float, d):
    """The RK4 stage state x + h d (13 values), written out element by element: twice as fast as a
    list comprehension in plain Python, and C arithmetic on the struct where compiled."""
    u, v, w, p, q, r, q0, q1, q2, q3, x_n, y_e, z_d = x
    du, dv, dw, dp, dq, dr, dq0, dq1, dq2, dq3, dx_n, dy_e, dz_d = d
    return (u + h * du, v + h * dv, w + h * dw, p + h * dp, q + h * dq, r + h * dr,
            q0 + h * dq0, q1 + h * dq1, q2 + h * dq2, q3 + h * dq3,
            x_n + h * dx_n, y_e + h * dy_e, z_d + h * dz_d)


def _rk4_step(x, k1, k2, k3, k4, dt: float):
    """The classic RK4 step x + dt/6 (k1 + 2 (k2 + k3) + k4) from the four stage derivatives, in
    that order of operations (x + h d with h = 1 is exactly x + d), the quaternion renormalised:
    RK4 keeps |q| = 1 only to its truncation error."""
    slope = _advanced(_advanced(k1, 2.0, _advanced(k2, 1.0, k3)), 1.0, k4)
    u, v, w, p, q, r, q0, q1, q2, q3, x_n, y_e, z_d = _advanced(x, dt / 6.0, slope)
    norm = libm.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    return u, v, w, p, q, r, q0 / norm, q1 / norm, q2 / norm, q3 / norm, x_n, y_e, z_d


# -- the model ---------------------------------------------------------------------------------------
OUTPUT_NAMES: tuple[str, ...] = (
    "airspeed", "alpha", "beta", "flight_path_angle", "velocity_bank_angle", "course_angle",
    "p", "q", "r", "phi", "theta", "psi", "q0", "q1", "q2", "q3", "x_N", "y_E", "z_D", "u", "v", "w",
    "altitude", "geopotential_altitude", "velocity_north", "velocity_east", "velocity_down",
    "specific_force_x", "specific_force_y", "specific_force_z", "load_factor",
    "dynamic_pressure", "mach", "lift", "drag", "side_force",
    "aero_force_x", "aero_force_y", "aero_force_z", "aero_moment_x", "aero_moment_y", "aero_moment_z",
    "thrust_force_x", "thrust_force_y", "thrust_force_z",
    "thrust_moment_x", "thrust_moment_y", "thrust_moment_z",
)


@dataclass(frozen=True)
class AirframeSettings:
    """The Airframe FMU's parameters of the model itself (the aircraft and the initial condition
    aside): gravity and the RK4 step. Default, unit, description, allowed range; AirframeModel
    checks its arguments against them."""

    gravity: float = parameter(STANDARD_GRAVITY, "m/s2", "gravitational acceleration g (standard "
                               "9.80665; the document's section 11 uses 9.80)", low=0.0, high_open=True)
    max_internal_step: float = parameter(MAX_INTERNAL_STEP, "s", "largest RK4 step; longer "
                                         "communication steps are sub-stepped (section 11: 1 ms)",
                                         low=0.0, low_open=True, high_open=True)


class AirframeModel:
    """The 13-state rigid-body airframe, advanced by classic RK4 with the inputs held over a step.

    Inputs (INPUT_NAMES order; rad, N, m/s, rad/s, kg/m^3, -): aileron, elevator, rudder deflections;
    nozzle yaw dy and nozzle pitch dz; engine thrust T_E; turbulence velocity in body axes;
    gust rates p, q, r; steady wind in NED; air density; speed of sound; throttle (0..1).

    aircraft: an `Aircraft` (aircraft.py), or an `AircraftData`, which is the document's data set.
    `state` (13 values, module docstring) and `time` (s) may be read and set.

    The derivative is evaluated 4 times per 1 ms step; everything constant over the step (the
    thrust axis, the disturbances) is computed once, in `set_inputs`. Where compiled, core.pxd
    makes this an extension type whose RK4 step makes no Python call (docs/kernels.md).
    """

    def __init__(self, aircraft: Aircraft | AircraftData = F16_DOCUMENT,
                 initial: InitialCondition = InitialCondition(),
                 gravity: float = STANDARD_GRAVITY,
                 inputs: Sequence[float] = DEFAULT_INPUTS,
                 max_internal_step: float = MAX_INTERNAL_STEP):
        self.aircraft = (document_aircraft(aircraft) if isinstance(aircraft, AircraftData)
                         else aircraft.validate())
        self.initial = initial.validate()
        self.gravity = declared(AirframeSettings, "gravity").check(ParameterError, "gravity", gravity)
        self.max_internal_step = declared(AirframeSettings, "max_internal_step").check(
            ParameterError, "max_internal_step", max_internal_step)
        self._aerodynamics, self._engine = self.aircraft.aerodynamics, self.aircraft.engine
        self._mass = MassProperties(self.aircraft)
        self._held = HeldInputs()
        self._at_state = LoadsAtState()
        self.state = initial.state()
        self.time = 0.0
        self.set_inputs(inputs)

    # Pickling and deep copies (FMU state serialisation): the model is rebuilt from its parameters
    # (the aircraft pickles as its recipe) with its inputs, then given its state and time; every
    # other field follows from these exactly.
    def __reduce__(self):
        return (_restored_model, (self.aircraft, self.initial, self.gravity, self.inputs,
                                  self.max_internal_step, self.state, self.time))

    @property
    def state(self) -> list[float]:
        """The 13 integrated states (module docstring; SI): a new list, assign to set them."""
        return list(self._state)

    @state.setter
    def state(self, x: Sequence[float]) -> None:
        self._state = _state_tuple(x)

    # -- inputs ---------------------------------------------------------------------------------------
    def set_inputs(self, inputs: Sequence[float]) -> None:
        """Check and hold the inputs (INPUT_NAMES order) until the next call (`HeldInputs.hold`);
        on an error the inputs held before stay held."""
        self._held.hold(self.aircraft, inputs)

    @property
    def inputs(self) -> tuple[float, ...]:
        """The inputs held (INPUT_NAMES order), as set by `set_inputs`."""
        return self._held.values()

    # -- dynamics -------------------------------------------------------------------------------------
    def derivative(self, x: Sequence[float]) -> list[float]:
        """d(state)/dt at state x (13 values, SI) with the held inputs."""
        return list(self._evaluate(_state_tuple(x)))

    def _loads_at(self, x):
        """The model's LoadsAtState, filled for state x (13 values) with the held inputs."""
        u, v, w, p, q, r, q0, q1, q2, q3, _, _, z_d = x
        held, at = self._held, self._at_state
        # C_bn(q): NED vector -> body vector, row by row.
        c11, c12, c13, c21, c22, c23, c31, c32, c33 = matrix_of_quaternion(q0, q1, q2, q3)

        # Air-relative velocity, eqs 49-51 with the steady wind rotated into body axes.
        wn, we, wd = held.wind_north, held.wind_east, held.wind_down
        u_r = u - (held.turbulence_u + c11 * wn + c12 * we + c13 * wd)
        v_r = v - (held.turbulence_v + c21 * wn + c22 * we + c23 * wd)
        w_r = w - (held.turbulence_w + c31 * wn + c32 * we + c33 * wd)
        at.air_data_and_loads(held, self._aerodynamics, self._engine, u_r, v_r, w_r, p, q, r, -z_d)
        at.c11, at.c12, at.c13, at.c21, at.c22, at.c23 = c11, c12, c13, c21, c22, c23
        at.c31, at.c32, at.c33 = c31, c32, c33
        return at

    def _evaluate(self, x):
        """d(state)/dt (13 values) at state x (13 values) with the held inputs."""
        u, v, w, p, q, r, q0, q1, q2, q3, _, _, _ = x
        at, j = self._loads_at(x), self._mass
        m, g = j.mass, self.gravity
        # Translation: (F_aero + T)/m + C_bn [0, 0, g] - omega x v
        du = (at.aero_x + at.thrust_x) / m + g * at.c13 - (q * w - r * v)
        dv = (at.aero_y + at.thrust_y) / m + g * at.c23 - (r * u - p * w)
        dw = (at.aero_z + at.thrust_z) / m + g * at.c33 - (p * v - q * u)
        # Rotation: J^-1 (M - omega x J omega)
        dp, dq, dr = j.angular_acceleration(at, p, q, r)
        return (
            du, dv, dw, dp, dq, dr,
            # Quaternion, eq 13: dq/dt = 1/2 q (x) [0, p, q, r]
            0.5 * (-q1 * p - q2 * q - q3 * r), 0.5 * (q0 * p + q2 * r - q3 * q),
            0.5 * (q0 * q - q1 * r + q3 * p), 0.5 * (q0 * r + q1 * q - q2 * p),
            # Position: C_bn^T [u, v, w]
            at.c11 * u + at.c21 * v + at.c31 * w, at.c12 * u + at.c22 * v + at.c32 * w,
            at.c13 * u + at.c23 * v + at.c33 * w,
        )

    def step(self, inputs: Sequence[float], h: float) -> None:
        """Advance by h seconds with `inputs` (INPUT_NAMES order) held; RK4 sub-steps <= max_internal_step."""
        self.set_inputs(inputs)
        self._advance(h)

    def _advance(self, h: float) -> None:
        """Advance by h seconds with the inputs held; RK4 sub-steps <= max_internal_step."""
        n_sub = max(1, int(libm.ceil(h / self.max_internal_step - 1e-9)))
        dt = h / n_sub
        for _ in range(n_sub):
            self._rk4(dt)
        self.time += h

    def _rk4(self, dt: float) -> None:
        """One classic RK4 step of dt seconds (document section 11)."""
        half = 0.5 * dt
        x = self._state
        k1 = self._evaluate(x)
        k2 = self._evaluate(_advanced(x, half, k1))
        k3 = self._evaluate(_advanced(x, half, k2))
        k4 = self._evaluate(_advanced(x, dt, k3))
        self._state = _rk4_step(x, k1, k2, k3, k4, dt)

    def step_block(self, values, h: float) -> None:
        """One FMI step: advance by h seconds with the inputs read from the values block
        (INPUT_NAMES order), then write the outputs into it after them (OUTPUT_NAMES order;
        common/exchange.py). `below_ground` is the facade's to read."""
        self._held.hold_block(self.aircraft, values)
        self._advance(h)
        self.write_block(values)

    def write_block(self, values) -> None:
        """Write every output (OUTPUT_NAMES) into its slot of the values block, after the inputs."""
        outputs = self.output_values()
        for i in range(len(outputs)):
            values[_N_INPUTS + i] = outputs[i]

    # -- outputs --------------------------------------------------------------------------------------
    @property
    def below_ground(self) -> bool:
        """True when the altitude h = -z_D is below 0 (there is no ground model)."""
        return self._state[12] > 0.0

    def outputs(self) -> dict[str, float]:
        """Every output by name (OUTPUT_NAMES) at the current state and held inputs, SI units."""
        return dict(zip(OUTPUT_NAMES, self.output_values()))

    def output_values(self) -> tuple[float, ...]:
        """Every output at the current state and held inputs, in OUTPUT_NAMES order, SI units.

        A tuple, not a dict: the facade publishes it every step (`outputs` gives the names).
        """
        u, v, w, p, q, r, q0, q1, q2, q3, x_n, y_e, z_d = self._state
        at = self._loads_at(self._state)
        c11, c12, c13, c21, c22, c23 = at.c11, at.c12, at.c13, at.c21, at.c22, at.c23
        c31, c32, c33 = at.c31, at.c32, at.c33
        fx, fy, fz, speed = at.aero_x, at.aero_y, at.aero_z, at.airspeed
        lift, drag, side, gamma, mu, chi, phi, theta, psi = wind_axes_and_attitude(
            at, c11, c12, c13, c21, c22, c23, c31, c32, c33)
        m, g = self._mass.mass, self.gravity
        f_x, f_y, f_z = (fx + at.thrust_x) / m, (fy + at.thrust_y) / m, (fz + at.thrust_z) / m
        return (
            speed, at.alpha, at.beta, gamma, mu, chi,
            p, q, r, phi, theta, psi, q0, q1, q2, q3, x_n, y_e, z_d, u, v, w,
            -z_d,  # altitude
            geopotential_altitude(-z_d),  # the altitude the Environment's ISA takes
            # ground velocity NED: C_bn^T [u, v, w]
            c11 * u + c21 * v + c31 * w, c12 * u + c22 * v + c32 * w, c13 * u + c23 * v + c33 * w,
            f_x, f_y, f_z,
            -f_z / g if g > 0.0 else 0.0,  # load factor
            0.5 * self._held.density * speed * speed,  # dynamic pressure, eq 64
            speed / self._held.speed_of_sound,  # Mach
            lift, drag, side, fx, fy, fz, at.aero_l, at.aero_m, at.aero_n,
            at.thrust_x, at.thrust_y, at.thrust_z, at.thrust_l, at.thrust_m, at.thrust_n,
        )


def _state_tuple(x: Sequence[float]) -> tuple:
    """The 13 states as a tuple of floats; ValueError naming the count otherwise."""
    values = tuple(map(float, x))
    if len(values) != 13:
        raise ValueError(f"{len(values)} state values given, 13 expected (u, v, w, p, q, r, q0..q3, "
                         "x_N, y_E, z_D)")
    return values


def _restored_model(aircraft: Aircraft, initial: InitialCondition, gravity: float,
                    inputs: tuple, max_internal_step: float, state: list, time: float) -> AirframeModel:
    """An AirframeModel as `AirframeModel.__reduce__` recorded it (an unpickled FMU state)."""
    model = AirframeModel(aircraft, initial, gravity, inputs, max_internal_step)
    model.state, model.time = state, time
    return model


def document_scenario_commands(density: float, aircraft: AircraftData = F16_DOCUMENT,
                               initial: InitialCondition = InitialCondition()) -> dict[str, float]:
    """Constant actuator positions of the document's scenario (section 11 set-up, docs/deviations.md "The run").

    The document gives no commands; with all surfaces at zero its set-up has no pitch balance.
    The elevator holds the initial alpha in moment balance at q = 0,
    de0 = -(Cm0 + Cm_alpha alpha0) / Cm_de (eq 72; -2.3 deg with the document's data), and the
    thrust equals the initial drag D0 = qbar S CD(alpha0, de0) (eqs 62, 64, 66). Not a trim: the
    lift exceeds the weight, and the aircraft climbs into a phugoid. density in kg/m^3 at the
    initial altitude; returns rad and N by INPUT_NAMES channel name.
    """
    ac = aircraft
    elevator = -(ac.Cm0 + ac.Cm_alpha * initial.alpha) / ac.Cm_de
    drag_coefficient = ac.CD0 + ac.CD_alpha2 * initial.alpha ** 2 + ac.CD_de * abs(elevator)
    thrust = 0.5 * density * initial.airspeed ** 2 * ac.wing_area * drag_coefficient
    return dict.fromkeys(ACTUATOR_CHANNELS, 0.0) | {"elevator": elevator, "thrust": thrust}


def block_view(values):
    """`values`, a values block, as this module's step_block takes it fastest
    (common/exchange.py: made once per instance)."""
    return values
