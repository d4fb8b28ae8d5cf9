"""The Airframe's Earth model option: which equations of motion fly, and the geodetic outputs of both.

    earth_model = flat     the report's flat, non-rotating Earth with constant gravity `gravity`
                           (core.AirframeModel, the default: unchanged);
                  wgs84    the rotating WGS-84 ellipsoid with J2 gravitation (round_earth.py);
                  sphere   a round Earth of NASA's check-case radius with 1/r^2 gravitation
                           (round_earth.py), rotating at earth_rotation_rate (0: not rotating).

Both round Earths turn at `earth_rotation_rate` (WGS-84's omega_e by default). The start point is
`initial_latitude`, `initial_longitude` (geodetic, common/earth.GeodeticOrigin) with the initial
condition's x_N, y_E as offsets from it and -z_D as the height above the ellipsoid.

Outputs: core.OUTPUT_NAMES, then round_earth.GEODETIC_OUTPUT_NAMES on every Earth model, so the FMU
declares one set of variables whatever the option. On the flat Earth the geodetic outputs are the
flat position mapped onto WGS-84 about the start point (common/earth.flat_to_geodetic, the
linearised "flat Earth to LLA" mapping), its ECEF position and velocity (C_en [v_N, v_E, v_D]), and
the flat Earth's gravity [0, 0, g] in NED (`FlatGeodesy`); the equations of motion are the flat
core's. Compiled with the airframe's kernels (earth_option.pxd): the geodetic outputs run every step.
"""
from __future__ import annotations

import math
import math as libm  # the C library's functions; C calls where compiled (earth_option.pxd)
from dataclasses import dataclass
from typing import Sequence

from ..common import earth
from ..common.earth import WGS84_ROTATION_RATE, GeodeticOrigin, Planet
from ..common.errors import ParameterError
from ..common.parameters import check_declared, parameter
from . import core, round_earth
from .core import INPUT_NAMES, OUTPUT_NAMES, AirframeModel
from .round_earth import GEODETIC_OUTPUT_NAMES, RoundEarthAirframeModel

EARTH_MODELS = ("flat", "wgs84", "sphere")
ALL_OUTPUT_NAMES: tuple[str, ...] = OUTPUT_NAMES + GEODETIC_OUTPUT_NAMES
# The slots of the outputs in a values block (INPUT_NAMES, then ALL_OUTPUT_NAMES): the first
# output's, the first geodetic output's.
_FIRST = len(INPUT_NAMES)
_GEODETIC_FIRST = _FIRST + len(OUTPUT_NAMES)
TWO_PI = 2.0 * math.pi  # a full turn of longitude (rad)
# Where the flat core's outputs that the geodetic ones derive from are (OUTPUT_NAMES order).
_X_N, _Y_E, _ALTITUDE, _V_NORTH = (OUTPUT_NAMES.index(n) for n in
                                   ("x_N", "y_E", "altitude", "velocity_north"))
_WGS84 = earth.wgs84()


@dataclass(frozen=True)
class EarthChoice:
    """The Airframe FMU's parameters that choose the Earth (module docstring). Default, unit,
    description, allowed range; `planet` checks them."""

    earth_model: str = parameter("flat", "1", "Earth model: 'flat' (the report's flat, non-rotating "
                                 "Earth, gravity = the gravity parameter), 'wgs84' (rotating WGS-84 "
                                 "ellipsoid, J2 gravitation) or 'sphere' (round Earth of radius "
                                 "6371007.18 m, 1/r^2 gravitation)")
    earth_rotation_rate: float = parameter(WGS84_ROTATION_RATE, "rad/s", "rotation rate omega_e "
                                           "of the round Earth (wgs84, sphere; 0: not rotating); "
                                           "WGS-84's by default", low=0.0, high_open=True)

    def planet(self) -> Planet | None:
        """The round Earth chosen (common/earth.Planet), None for the flat Earth; ParameterError
        naming a parameter out of range."""
        check_declared(ParameterError, self)
        if self.earth_model == "flat":
            return None
        if self.earth_model == "wgs84":
            return earth.wgs84(self.earth_rotation_rate)
        if self.earth_model == "sphere":
            return earth.sphere(rotation_rate=self.earth_rotation_rate)
        raise ParameterError(f"earth_model = {self.earth_model!r}: expected one of "
                             f"{', '.join(map(repr, EARTH_MODELS))}")


def airframe_model(setup, inputs: Sequence[float]):
    """The equations of motion of a parameters.AirframeSetup: core.AirframeModel on the flat Earth,
    round_earth.RoundEarthAirframeModel on a round one, with these inputs held."""
    if setup.planet is None:
        return AirframeModel(setup.aircraft, setup.initial, setup.gravity, inputs,
                             setup.max_internal_step)
    return RoundEarthAirframeModel(setup.aircraft, setup.initial, setup.planet, setup.origin,
                                   inputs, setup.max_internal_step)


def model_block_view(model, values):
    """`values`, a values block, as `model` (an `airframe_model`) takes it fastest: its module's
    block_view (common/exchange.py)."""
    if isinstance(model, RoundEarthAirframeModel):
        return round_earth.block_view(values)
    return core.block_view(values)


def flat_geodesy(setup) -> "FlatGeodesy | None":
    """The flat Earth's geodetic outputs of a parameters.AirframeSetup (None on a round Earth,
    whose model has its own)."""
    return FlatGeodesy(setup.origin, setup.gravity) if setup.planet is None else None


def output_values(model, geodesy) -> tuple:
    """Every output (ALL_OUTPUT_NAMES order, SI) of a model `airframe_model` built; geodesy: its
    `flat_geodesy` (None: a round Earth's model, which gives them all)."""
    values = model.output_values()
    if geodesy is None:
        return values
    return values + geodesy.values(values[_X_N], values[_Y_E], values[_ALTITUDE], values[_V_NORTH],
                                   values[_V_NORTH + 1], values[_V_NORTH + 2])


class FlatGeodesy:
    """GEODETIC_OUTPUT_NAMES on the flat Earth (module docstring) about the start point `origin`
    (common/earth.GeodeticOrigin) with the flat Earth's `gravity` (m/s^2). The start point's radii
    of curvature are computed once; `values` runs every step (compiled: earth_option.pxd)."""

    def __init__(self, origin: GeodeticOrigin, gravity: float):
        self.origin, self.gravity = origin, gravity
        m, n = earth.radii_of_curvature(_WGS84, origin.latitude)
        self._constants = (origin.latitude, origin.longitude, m, n * math.cos(origin.latitude),
                           _WGS84.semi_major_axis, _WGS84.eccentricity_squared)

    def __reduce__(self):
        return FlatGeodesy, (self.origin, self.gravity)

    def write_block(self, values) -> None:
        """GEODETIC_OUTPUT_NAMES into their slots of the values block (the facade's, laid out as
        INPUT_NAMES then ALL_OUTPUT_NAMES; common/exchange.py), from the flat core's outputs there
        (x_N, y_E, altitude, velocity_north/east/down), after the core's own write_block."""
        geodetic = self.values(values[_FIRST + _X_N], values[_FIRST + _Y_E],
                               values[_FIRST + _ALTITUDE], values[_FIRST + _V_NORTH],
                               values[_FIRST + _V_NORTH + 1], values[_FIRST + _V_NORTH + 2])
        for i in range(len(geodetic)):
            values[_GEODETIC_FIRST + i] = geodetic[i]

    def values(self, x_n: float, y_e: float, altitude: float, v_n: float, v_e: float, v_d: float
               ) -> tuple:
        """(latitude, longitude, ECEF position, ECEF velocity, gravity NED) of the flat position
        x_n, y_e (m), altitude (m) and NED velocity (m/s): common/earth.flat_to_geodetic, then
        geodetic_to_ecef and C_en, written out."""
        lat0, lon0, m, n_cos, a, e2 = self._constants
        lat, lon = lat0 + x_n / m, libm.remainder(lon0 + y_e / n_cos, TWO_PI)  # in [-pi, pi]
        sf, cf, sl, cl = libm.sin(lat), libm.cos(lat), libm.sin(lon), libm.cos(lon)
        n = a / libm.sqrt(1.0 - e2 * sf * sf)
        return (lat, lon, (n + altitude) * cf * cl, (n + altitude) * cf * sl,
                (n * (1.0 - e2) + altitude) * sf,
                -sf * cl * v_n - sl * v_e - cf * cl * v_d,  # C_en [v_N, v_E, v_D]
                -sf * sl * v_n + cl * v_e - cf * sl * v_d,
                cf * v_n - sf * v_d,
                0.0, 0.0, self.gravity)


def block_view(values):
    """`values`, a values block, as this module's step_block takes it fastest
    (common/exchange.py: made once per instance)."""
    return values
