"""The Earth the suite's FMUs share: geopotential altitude, and the round Earth's geometry and gravity.

Geopotential altitude. The 1976 US Standard Atmosphere defines its layers on the geopotential
altitude H, which a geometric altitude h maps to by H = r0 h / (r0 + h), r0 = 6356766 m (the
standard's effective Earth radius). The Environment's ISA takes H; the Airframe outputs both h and
H (so the two FMUs agree on the air without either shipping the other's folder).

Round Earth (the Airframe's `earth_model` = wgs84 or sphere). A `Planet` is an ellipsoid of
revolution about its spin axis z: semi-major axis a, flattening f (f = 0: a sphere), gravitational
parameter GM, second zonal harmonic J2 and rotation rate omega_e. Frames (Stevens, Lewis & Johnson,
"Aircraft Control and Simulation", 3rd ed., sections 1.6-1.7; NIMA TR8350.2, "WGS 84"):

- ECEF: origin at the centre, z along the spin axis, x through latitude 0, longitude 0; it turns
  at omega_e about z relative to the inertial frame ECI, which coincides with it at t = 0.
- Geodetic latitude phi (the angle of the ellipsoid's normal with the equator), longitude lambda
  (east), height h above the ellipsoid along the normal:
      x = (N + h) cos phi cos lambda,  y = (N + h) cos phi sin lambda,  z = (N (1 - e^2) + h) sin phi
  with e^2 = f (2 - f) and N = a / sqrt(1 - e^2 sin^2 phi), the prime-vertical radius of curvature
  (TR8350.2 eq 4-14). The inverse is Heikkinen's closed form (Heikkinen 1982; as given by Zhu,
  IEEE Trans. AES 30(3), 1994), exact to rounding at every height: no iteration.
- Local NED at (phi, lambda): north, east, down unit vectors, the columns of
      C_en = [[-sin phi cos lambda, -sin lambda, -cos phi cos lambda],
              [-sin phi sin lambda,  cos lambda, -cos phi sin lambda],
              [ cos phi,             0,          -sin phi]]
  (NED to ECEF; Stevens, Lewis & Johnson eq 1.6-19 transposed).
- Gravitation (the attraction of the Earth's mass; "gravity" adds the centrifugal term, which the
  inertial equations of motion do not use) of the J2 field, at r = |[x, y, z]| (any frame whose z is
  the spin axis: the field is symmetric about it), with k = 3/2 J2 (a / r)^2:
      g_x = -GM x / r^3 (1 + k (1 - 5 z^2 / r^2)),  g_y likewise,
      g_z = -GM z / r^3 (1 + k (3 - 5 z^2 / r^2))
  (the gradient of U = GM/r (1 - J2 (a/r)^2 (3 sin^2(geocentric latitude) - 1) / 2); J2 = 0 gives
  the point mass's 1/r^2 field of the sphere).

Constants: WGS-84 (NIMA TR8350.2 table 3.1; J2 as JSBSim's FGInertial and NASA's check cases give
it); the sphere of NASA's check cases 4-5 has the mean radius 20 902 255.199 ft = 6 371 007.18 m
(NASA/TM-2015-218675; nasa/simupy-flight nesc_case04.py) and WGS-84's GM and omega_e.
"""
from __future__ import annotations

import math
import math as libm  # the C library's functions; C calls where compiled (earth.pxd)
from dataclasses import dataclass

from .errors import ParameterError
from .parameters import check_declared, parameter

EARTH_RADIUS = 6356766.0  # r0, m (US Standard Atmosphere 1976)


def geopotential_altitude(geometric_altitude: float) -> float:
    """H = r0 h / (r0 + h) (m): the geopotential altitude the ISA formulas take, of a geometric
    altitude h (m; the airframe's h = -z_D). Below 20 km the two differ by at most 63 m."""
    return EARTH_RADIUS * geometric_altitude / (EARTH_RADIUS + geometric_altitude)


def geometric_altitude(geopotential: float) -> float:
    """h = r0 H / (r0 - H) (m): the inverse of `geopotential_altitude`."""
    return EARTH_RADIUS * geopotential / (EARTH_RADIUS - geopotential)


# -- the round Earth ---------------------------------------------------------------------------------
WGS84_SEMI_MAJOR_AXIS = 6378137.0  # a, m
WGS84_FLATTENING = 1.0 / 298.257223563  # f
WGS84_GM = 3.986004418e14  # m^3/s^2, with the atmosphere's mass
WGS84_J2 = 1.08262668e-3  # second zonal harmonic (JSBSim FGInertial; NASA's simulations: 1.08262982e-3)
WGS84_ROTATION_RATE = 7.292115e-5  # omega_e, rad/s
NESC_SPHERE_RADIUS = 20902255.199 * 0.3048  # m, the spherical Earth of NASA's check cases 4-5


@dataclass(frozen=True)
class Planet:
    """An ellipsoid of revolution with a J2 gravitation field, turning about its z axis (SI)."""

    semi_major_axis: float  # a, m
    flattening: float  # f (0: a sphere of radius a)
    gm: float  # GM, m^3/s^2
    j2: float  # J2 (0: the 1/r^2 field of a point mass)
    rotation_rate: float  # omega_e, rad/s (0: not rotating)

    @property
    def eccentricity_squared(self) -> float:
        """e^2 = f (2 - f)."""
        return self.flattening * (2.0 - self.flattening)

    @property
    def semi_minor_axis(self) -> float:
        """b = a (1 - f), m."""
        return self.semi_major_axis * (1.0 - self.flattening)


def wgs84(rotation_rate: float = WGS84_ROTATION_RATE) -> Planet:
    """The WGS-84 ellipsoid with J2 gravitation."""
    return Planet(WGS84_SEMI_MAJOR_AXIS, WGS84_FLATTENING, WGS84_GM, WGS84_J2, rotation_rate)


def sphere(radius: float = NESC_SPHERE_RADIUS, rotation_rate: float = WGS84_ROTATION_RATE) -> Planet:
    """A round Earth of `radius` (m) with the 1/r^2 gravitation of WGS-84's GM."""
    return Planet(radius, 0.0, WGS84_GM, 0.0, rotation_rate)


def radii_of_curvature(planet: Planet, latitude: float) -> tuple[float, float]:
    """(M, N) (m) at geodetic latitude (rad): the meridian radius M = a (1 - e^2) / W^3 and the
    prime-vertical radius N = a / W, W = sqrt(1 - e^2 sin^2 phi) (TR8350.2 eqs 4-14, 4-15)."""
    e2 = planet.eccentricity_squared
    s = math.sin(latitude)
    w = math.sqrt(1.0 - e2 * s * s)
    return planet.semi_major_axis * (1.0 - e2) / (w * w * w), planet.semi_major_axis / w


def geodetic_to_ecef(planet: Planet, latitude: float, longitude: float, height: float
                     ) -> tuple[float, float, float]:
    """ECEF position (m) of geodetic latitude, longitude (rad) and height above the ellipsoid (m)."""
    _, n = radii_of_curvature(planet, latitude)
    cf, sf = math.cos(latitude), math.sin(latitude)
    return ((n + height) * cf * math.cos(longitude), (n + height) * cf * math.sin(longitude),
            (n * (1.0 - planet.eccentricity_squared) + height) * sf)


def ecef_to_geodetic(planet: Planet, x: float, y: float, z: float) -> tuple[float, float, float]:
    """(latitude, longitude, height) (rad, rad, m) of an ECEF position (m): Heikkinen's closed form
    (`geodetic_of_ecef`)."""
    return geodetic_of_ecef(planet.semi_major_axis, planet.flattening, x, y, z)


def geodetic_of_ecef(a: float, flattening: float, x: float, y: float, z: float
                     ) -> tuple[float, float, float]:
    """(latitude, longitude, height) (rad, rad, m) of an ECEF position (m) on the ellipsoid of
    semi-major axis a (m) and flattening f: Heikkinen's closed form, exact to rounding at every
    height (no iteration). On a sphere (f = 0) the geocentric latitude atan2(z, p) and h = r - a.
    At the centre of the Earth (p = z = 0) the latitude is 0 and the height -b.

    On doubles only, as the round-Earth airframe's step takes it (compiled: earth.pxd declares its C
    types; sqrt, cbrt and atan2 the C library's, as Python's math module calls them).
    """
    p = libm.sqrt(x * x + y * y)
    longitude = libm.atan2(y, x)
    if flattening == 0.0:
        return libm.atan2(z, p), longitude, libm.sqrt(p * p + z * z) - a
    b = a * (1.0 - flattening)
    e2 = flattening * (2.0 - flattening)
    ep2 = (a * a - b * b) / (b * b)  # second eccentricity squared e'^2
    if p == 0.0:  # on the axis: a pole (Heikkinen's G vanishes at the centre)
        return (libm.copysign(0.5 * math.pi, z) if z != 0.0 else 0.0), longitude, libm.fabs(z) - b
    f_ = 54.0 * b * b * z * z
    g = p * p + (1.0 - e2) * z * z - e2 * (a * a - b * b)
    c = e2 * e2 * f_ * p * p / (g * g * g)
    ss = libm.cbrt(1.0 + c + libm.sqrt(c * c + 2.0 * c))
    k = ss + 1.0 + 1.0 / ss
    big_p = f_ / (3.0 * k * k * g * g)
    q = libm.sqrt(1.0 + 2.0 * e2 * e2 * big_p)
    r0 = (-big_p * e2 * p / (1.0 + q)
          + libm.sqrt(max(0.0, 0.5 * a * a * (1.0 + 1.0 / q)
                          - big_p * (1.0 - e2) * z * z / (q * (1.0 + q)) - 0.5 * big_p * p * p)))
    pe = p - e2 * r0
    u = libm.sqrt(pe * pe + z * z)
    v = libm.sqrt(pe * pe + (1.0 - e2) * z * z)
    z0 = b * b * z / (a * v)
    return libm.atan2(z + ep2 * z0, p), longitude, u * (1.0 - b * b / (a * v))


def ned_to_ecef_matrix(latitude: float, longitude: float) -> tuple[tuple[float, float, float], ...]:
    """C_en (rows of the matrix): a NED vector at (latitude, longitude) (rad) -> its ECEF components."""
    sf, cf = math.sin(latitude), math.cos(latitude)
    sl, cl = math.sin(longitude), math.cos(longitude)
    return ((-sf * cl, -sl, -cf * cl),
            (-sf * sl, cl, -cf * sl),
            (cf, 0.0, -sf))


def gravitation(planet: Planet, x: float, y: float, z: float) -> tuple[float, float, float]:
    """The J2 gravitational acceleration (m/s^2) at position [x, y, z] (m) in a frame with z along
    the spin axis (ECEF or ECI; module docstring)."""
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    mu_r3 = planet.gm / (r2 * r)
    k = 1.5 * planet.j2 * planet.semi_major_axis * planet.semi_major_axis / r2
    zz = 5.0 * z * z / r2
    radial = mu_r3 * (1.0 + k * (1.0 - zz))
    return -radial * x, -radial * y, -mu_r3 * (1.0 + k * (3.0 - zz)) * z


def flat_to_geodetic(planet: Planet, origin_latitude: float, origin_longitude: float,
                     x_north: float, y_east: float) -> tuple[float, float]:
    """(latitude, longitude) (rad) of a point x_north, y_east (m) from an origin on a flat Earth
    tangent at the origin: dphi = x_N / M, dlambda = y_E / (N cos phi0), M and N at the origin's
    latitude (the "Flat Earth to LLA" mapping of MATLAB's Aerospace Blockset, linearised)."""
    m, n = radii_of_curvature(planet, origin_latitude)
    return (origin_latitude + x_north / m,
            math.remainder(origin_longitude + y_east / (n * math.cos(origin_latitude)), 2.0 * math.pi))


def geodetic_to_flat(planet: Planet, origin_latitude: float, origin_longitude: float,
                     latitude: float, longitude: float) -> tuple[float, float]:
    """(x_N, y_E) (m): the inverse of `flat_to_geodetic`. The longitude difference is taken in
    [-pi, pi], so that y_E stays continuous where a flight crosses the date line."""
    m, n = radii_of_curvature(planet, origin_latitude)
    return ((latitude - origin_latitude) * m,
            math.remainder(longitude - origin_longitude, 2.0 * math.pi) * n * math.cos(origin_latitude))


@dataclass(frozen=True)
class GeodeticOrigin:
    """The Airframe's start point on the Earth (FMU parameters initial_latitude, initial_longitude):
    the geodetic position of x_N = y_E = 0, about which x_N, y_E and the latitude and longitude map
    into each other (`flat_to_geodetic`) on both Earth models."""

    latitude: float = parameter(0.0, "rad", "geodetic latitude of the point x_N = y_E = 0",
                                low=-math.pi / 2, high=math.pi / 2)
    longitude: float = parameter(0.0, "rad", "longitude (east) of the point x_N = y_E = 0",
                                 low=-math.pi, high=math.pi)

    def validate(self) -> "GeodeticOrigin":
        """Raise ParameterError naming a value out of range (NaN included); return self."""
        check_declared(ParameterError, self, prefix="initial_")
        return self
