"""FMI facade of the airframe: declares the variables, calls `core.AirframeModel`. No physics here.

Variables:
- inputs: the six actuator positions (aileron, elevator, rudder, nozzle_yaw, nozzle_pitch, thrust:
  the Actuators FMU's output names), turbulence_u/v/w (body), gust_p/q/r, wind_north/east/down,
  density, speed_of_sound (the environment's outputs);
- outputs: the document's 22 states, altitude, ground velocity NED, specific force, load factor,
  dynamic pressure, Mach, lift/drag/side force, aerodynamic and thrust forces and moments in body
  axes, geodetic latitude and longitude, ECEF position and velocity, local gravity (NED), and
  `below_ground` (h < 0: logged once as a warning, and that step answers fmi2Warning; there is no
  ground model); on every Earth model (earth_option.py);
- parameters: `aircraft` (the data set: "document", the default, or "nasa_f16"), `aero_model`
  (nasa_f16: another S-119 aerodynamic model by path) and `cg_position` (nasa_f16: CG in fractions
  of the MAC); every field of `aircraft_data.AircraftData` under its own name (document defaults;
  with nasa_f16 only engine_x/y/z and nozzle_loss apply), gravity, the initial condition
  (initial_<...>), max_internal_step, the Earth model (earth_model, earth_rotation_rate,
  initial_latitude, initial_longitude) and the files of a DaveML vehicle (inertia_model,
  propulsion_model, aero_settings); each declared once, next to its physics, and listed in
  parameters.PARAMETERS.
"""
from __future__ import annotations

from pythonfmu.enums import Fmi2Status

from ..common.channels import ACTUATOR_CHANNELS
from ..common.fmi_frame import SuiteSlave
from ..common.earth import GeodeticOrigin
from .core import BOUNDED_INPUTS, DEFAULT_INPUTS, INPUT_NAMES, AirframeModel
from .earth_option import (ALL_OUTPUT_NAMES, FlatGeodesy, airframe_model, block_view, flat_geodesy,
                           model_block_view, output_values)
from .parameters import PARAMETER_DEFAULTS, PARAMETERS, airframe_from_parameters

# name -> (unit, description, min, max); the actuator positions in ACTUATOR_CHANNELS order
INPUTS: dict[str, tuple[str, str, float | None, float | None]] = {
    **dict(zip(ACTUATOR_CHANNELS, (
        ("rad", "aileron deflection da (Actuators output; eqs 67, 71, 73)", None, None),
        ("rad", "elevator deflection de (Actuators output; eqs 65, 66, 72)", None, None),
        ("rad", "rudder deflection dr (Actuators output; eqs 67, 71, 73)", None, None),
        ("rad", "nozzle yaw deflection dy (Actuators output; eqs 74-76)", None, None),
        ("rad", "nozzle pitch deflection dz (Actuators output; eqs 74-76)", None, None),
        ("N", "engine thrust T_E (Actuators output; eqs 74-76)", None, None)), strict=True)),
    "turbulence_u": ("m/s", "turbulence velocity u_turb, body x (eq 49)", None, None),
    "turbulence_v": ("m/s", "turbulence velocity v_turb, body y (eq 50)", None, None),
    "turbulence_w": ("m/s", "turbulence velocity w_turb, body z (eq 51)", None, None),
    "gust_p": ("rad/s", "gust roll rate p_gust (eq 58)", None, None),
    "gust_q": ("rad/s", "gust pitch rate q_gust (eq 59)", None, None),
    "gust_r": ("rad/s", "gust yaw rate r_gust (eq 60)", None, None),
    "wind_north": ("m/s", "steady wind velocity, north component (NED)", None, None),
    "wind_east": ("m/s", "steady wind velocity, east component (NED)", None, None),
    "wind_down": ("m/s", "steady wind velocity, down component (NED)", None, None),
    **{name: (d.unit, d.description, d.fmi_min, d.fmi_max) for name, d in BOUNDED_INPUTS.items()},
}

# name -> (unit, description)
OUTPUTS: dict[str, tuple[str, str]] = {
    "airspeed": ("m/s", "V, air-relative speed |v_rel| (eq 52)"),
    "alpha": ("rad", "alpha, angle of attack atan2(w_rel, u_rel) (eq 53)"),
    "beta": ("rad", "beta, sideslip asin(v_rel / V) (eq 54)"),
    "flight_path_angle": ("rad", "gamma, flight-path angle of the air-relative velocity, C_wn = R1(mu) R2(gamma) R3(chi)"),
    "velocity_bank_angle": ("rad", "mu, bank angle about the air-relative velocity, C_wn = R1(mu) R2(gamma) R3(chi)"),
    "course_angle": ("rad", "chi, heading of the air-relative velocity, C_wn = R1(mu) R2(gamma) R3(chi)"),
    "p": ("rad/s", "p, body roll rate relative to the inertial frame"),
    "q": ("rad/s", "q, body pitch rate relative to the inertial frame"),
    "r": ("rad/s", "r, body yaw rate relative to the inertial frame"),
    "phi": ("rad", "phi, Euler roll angle (3-2-1) relative to the local NED frame"),
    "theta": ("rad", "theta, Euler pitch angle (3-2-1) relative to the local NED frame"),
    "psi": ("rad", "psi, Euler yaw angle (3-2-1) relative to the local NED frame"),
    "q0": ("1", "quaternion q0 (scalar), body relative to the local NED frame (eq 13)"),
    "q1": ("1", "quaternion q1, body relative to the local NED frame (eq 13)"),
    "q2": ("1", "quaternion q2, body relative to the local NED frame (eq 13)"),
    "q3": ("1", "quaternion q3, body relative to the local NED frame (eq 13)"),
    "x_N": ("m", "x_N, north position from the start point (document xE)"),
    "y_E": ("m", "y_E, east position from the start point (document yE)"),
    "z_D": ("m", "z_D, down position = -altitude (document zE)"),
    "u": ("m/s", "u, velocity relative to the Earth along body x (flat: inertial)"),
    "v": ("m/s", "v, velocity relative to the Earth along body y (flat: inertial)"),
    "w": ("m/s", "w, velocity relative to the Earth along body z (flat: inertial)"),
    "altitude": ("m", "h, height above the WGS-84 ellipsoid (sphere: above the sphere; flat "
                 "Earth: -z_D)"),
    "geopotential_altitude": ("m", "H = r0 h / (r0 + h), r0 = 6356766 m: the altitude the ISA "
                              "formulas (document eqs 36-41) take"),
    "velocity_north": ("m/s", "ground velocity, north component (C_bn^T [u, v, w])"),
    "velocity_east": ("m/s", "ground velocity, east component (C_bn^T [u, v, w])"),
    "velocity_down": ("m/s", "ground velocity, down component (C_bn^T [u, v, w])"),
    "specific_force_x": ("m/s2", "specific force (accelerometer truth) (F_aero + T)/m, body x"),
    "specific_force_y": ("m/s2", "specific force (accelerometer truth) (F_aero + T)/m, body y"),
    "specific_force_z": ("m/s2", "specific force (accelerometer truth) (F_aero + T)/m, body z"),
    "load_factor": ("1", "normal load factor n = -specific_force_z / g (1 in level flight)"),
    "dynamic_pressure": ("Pa", "qbar = 1/2 rho V^2 (eq 64)"),
    "mach": ("1", "Mach number V / speed_of_sound"),
    "lift": ("N", "lift L = qbar S CL, along -z wind (eqs 61, 65)"),
    "drag": ("N", "drag D = qbar S CD, along -x wind (eqs 62, 66)"),
    "side_force": ("N", "side force Y = qbar S CY, along +y wind (eqs 63, 67)"),
    "aero_force_x": ("N", "aerodynamic force C_bw [-D, Y, -L], body x"),
    "aero_force_y": ("N", "aerodynamic force C_bw [-D, Y, -L], body y"),
    "aero_force_z": ("N", "aerodynamic force C_bw [-D, Y, -L], body z"),
    "aero_moment_x": ("N.m", "aerodynamic rolling moment L_aero about the CG, body x (eq 68)"),
    "aero_moment_y": ("N.m", "aerodynamic pitching moment M_aero about the CG, body y (eq 69)"),
    "aero_moment_z": ("N.m", "aerodynamic yawing moment N_aero about the CG, body z (eq 70)"),
    "thrust_force_x": ("N", "thrust T_x, body x (eq 74)"),
    "thrust_force_y": ("N", "thrust T_y, body y (eq 75)"),
    "thrust_force_z": ("N", "thrust T_z, body z (eq 76)"),
    "thrust_moment_x": ("N.m", "thrust moment L_T = (r_T x T)_x, body x (eq 77)"),
    "thrust_moment_y": ("N.m", "thrust moment M_T = (r_T x T)_y, body y (eq 78)"),
    "thrust_moment_z": ("N.m", "thrust moment N_T = (r_T x T)_z, body z (eq 79)"),
    "latitude": ("rad", "geodetic latitude (flat Earth: x_N mapped onto WGS-84 about the start point)"),
    "longitude": ("rad", "longitude, east (flat Earth: y_E mapped onto WGS-84 about the start point)"),
    "position_ecef_x": ("m", "position in the Earth-centred Earth-fixed frame, x (to latitude 0, longitude 0)"),
    "position_ecef_y": ("m", "position in the Earth-centred Earth-fixed frame, y (to longitude 90 deg E)"),
    "position_ecef_z": ("m", "position in the Earth-centred Earth-fixed frame, z (to the north pole)"),
    "velocity_ecef_x": ("m/s", "velocity relative to the Earth, ECEF x"),
    "velocity_ecef_y": ("m/s", "velocity relative to the Earth, ECEF y"),
    "velocity_ecef_z": ("m/s", "velocity relative to the Earth, ECEF z"),
    "gravity_north": ("m/s2", "local gravitation (J2 or 1/r^2; flat: gravity) in NED, north"),
    "gravity_east": ("m/s2", "local gravitation (J2 or 1/r^2; flat: gravity) in NED, east"),
    "gravity_down": ("m/s2", "local gravitation (J2 or 1/r^2; flat: gravity) in NED, down"),
}


class Airframe(SuiteSlave):
    author = "f16sim"
    requires = ()
    requires_for = {"numpy": "an aero_model (DaveML file) with ungridded tables",
                    "scipy": "an aero_model (DaveML file) with ungridded tables"}
    description = ("F-16 airframe, document sections 3, 7, 8: 6-DOF rigid body (13 states, RK4 at "
                   "<= 1 ms) with vectored thrust and gravity over a flat Earth, or a rotating "
                   "WGS-84 or spherical Earth, and a selectable aircraft: the document's linear "
                   "aerodynamics (Table 2), NASA's nonlinear DaveML F-16 (aero, engine, mass "
                   "properties) or any DaveML vehicle; outputs the document's 22 states, the "
                   "loads and the geodetic position")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._model = None  # core.AirframeModel or round_earth.RoundEarthAirframeModel
        self._geodesy = None  # earth_option.FlatGeodesy on the flat Earth
        self._reported_below_ground = False
        for (name, (unit, text, low, high)), start in zip(INPUTS.items(), DEFAULT_INPUTS):
            self.declare_input(name, start, unit, text, min=low, max=high)
        # Output start values: the default initial condition in the default inputs.
        default = AirframeModel()
        for name, value in zip(ALL_OUTPUT_NAMES,
                               output_values(default, FlatGeodesy(GeodeticOrigin(), default.gravity))):
            unit, text = OUTPUTS[name]
            self.declare_output(name, value, unit, text)
        self.declare_output("below_ground", False, "1",
                            "true when altitude < 0 (no ground model; a warning is logged once)")
        self.declare_parameters(PARAMETERS)  # declared once, in the cores (see parameters.py)
        self.exchange_block(INPUT_NAMES, ALL_OUTPUT_NAMES)  # the cores' order (step_block)
        self._views["geodesy"] = block_view(self._values)

    def initialize_model(self) -> None:
        setup = airframe_from_parameters({name: getattr(self, name) for name in PARAMETER_DEFAULTS})
        self._model = airframe_model(setup, self.values(INPUT_NAMES))
        self._views["model"] = model_block_view(self._model, self._values)
        self._geodesy = flat_geodesy(setup)  # the flat Earth's geodetic outputs; None on a round one
        self._reported_below_ground = False
        self._write_outputs()
        self._report_below_ground(0.0)

    def step_model(self, current_time: float, step_size: float) -> None:
        self._model.step_block(self._views["model"], step_size)  # reads the inputs, writes the outputs
        if self._geodesy is not None:
            self._geodesy.write_block(self._views["geodesy"])
        self.below_ground = self._model.below_ground
        if self.below_ground:
            self._report_below_ground(current_time + step_size)

    def _write_outputs(self) -> None:
        self._model.write_block(self._values)
        if self._geodesy is not None:
            self._geodesy.write_block(self._values)
        self.below_ground = self._model.below_ground

    def internal_step(self) -> float:
        return self._model.max_internal_step

    def _report_below_ground(self, time: float) -> None:
        if self.below_ground and not self._reported_below_ground:
            self._reported_below_ground = True
            # A warning, and fmi2DoStep answers fmi2Warning: the equations still hold (flat Earth,
            # no ground), so the step is complete and whether to go on is the master's choice
            # (fmi2Discard would forbid any further step; docs/interop.md).
            self.log(f"below_ground: altitude = {self.altitude:.6g} m < 0 at t = {time:.6g} s; "
                     "the airframe has no ground model: from here on it flies through the ground "
                     "plane, which is not physical", Fmi2Status.warning)
