"""The Earth the suite's FMUs share: the radius of the geopotential altitude.

The 1976 US Standard Atmosphere defines its layers on the geopotential altitude H, which a geometric
altitude h maps to by H = r0 h / (r0 + h), r0 = 6356766 m (the standard's effective Earth radius).
The Environment's ISA takes H; the Airframe outputs both h = -z_D and H (so the two FMUs agree on
the air without either shipping the other's folder).
"""
from __future__ import annotations

EARTH_RADIUS = 6356766.0  # r0, m (US Standard Atmosphere 1976)


def geopotential_altitude(geometric_altitude: float) -> float:
    """H = r0 h / (r0 + h) (m): the geopotential altitude the ISA formulas take, of a geometric
    altitude h (m; the airframe's h = -z_D). Below 20 km the two differ by at most 63 m."""
    return EARTH_RADIUS * geometric_altitude / (EARTH_RADIUS + geometric_altitude)
