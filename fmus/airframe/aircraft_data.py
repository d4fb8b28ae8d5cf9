"""Every number that describes the aircraft, in one place: mass data, geometry, engine, aerodynamics.

A different aircraft is a different `AircraftData` instance, not a code change. The default,
`F16_DOCUMENT`, is the source document's data set: section 11 (mass, inertia, geometry, engine
offset, nozzle loss) and Table 2 (stability and control derivatives, section 7). Table 2 omits
CL0, CD0, Cm0, CD_de and CY_da, which eqs 65-67 and 72 use; their defaults and reasons are given
below (SPEC.md, "Aerodynamics").

Units are SI; derivatives per rad (force and moment derivatives with respect to the
non-dimensional rates p b/(2V), q c/(2V), r b/(2V) are dimensionless). Field names are the FMU
parameter names, so an error message names the variable a user sets.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from ..common.errors import ParameterError, check_finite, check_range

# One gravitational acceleration for the whole airframe (m/s^2). The document's section 11 gives
# 9.80; ISA (ICAO Doc 7488) and the atmosphere's hydrostatic equation use the standard 9.80665.
# The standard value is the default so the airframe and the atmosphere agree; it is a parameter.
STANDARD_GRAVITY = 9.80665


def check_mass_properties(mass: float, Ixx: float, Iyy: float, Izz: float, Ixz: float) -> None:
    """Raise ParameterError unless m > 0 and J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]] is
    positive definite (Sylvester: Ixx, Iyy, Izz > 0 and Ixx Izz - Ixz^2 > 0)."""
    inf = math.inf
    check_range(ParameterError, "mass", mass, 0.0, inf, "kg", low_open=True, high_open=True)
    for name, value in (("Ixx", Ixx), ("Iyy", Iyy), ("Izz", Izz)):
        check_range(ParameterError, name, value, 0.0, inf, "kg.m2", low_open=True, high_open=True)
    bound = math.sqrt(Ixx * Izz)
    check_range(ParameterError, "Ixz", Ixz, -bound, bound, "kg.m2 (sqrt(Ixx Izz): the inertia "
                "matrix must be positive definite)", low_open=True, high_open=True)



@dataclass(frozen=True, slots=True)
class AircraftData:
    """Mass properties, geometry, engine installation and aerodynamic coefficients of one aircraft."""

    # -- mass and inertia (section 11) ------------------------------------------------------------
    mass: float  # m (kg)
    Ixx: float  # roll moment of inertia (kg m^2)
    Iyy: float  # pitch moment of inertia (kg m^2)
    Izz: float  # yaw moment of inertia (kg m^2)
    Ixz: float  # product of inertia; J = [[Ixx, 0, -Ixz], [0, Iyy, 0], [-Ixz, 0, Izz]] (kg m^2)
    # -- geometry (section 11) --------------------------------------------------------------------
    wing_area: float  # S (m^2)
    wing_span: float  # b (m)
    mean_chord: float  # c-bar, mean aerodynamic chord (m)
    # -- engine (sections 8, 11) ------------------------------------------------------------------
    engine_x: float  # thrust point relative to the CG, body x (m) (document "xE")
    engine_y: float  # body y (m)
    engine_z: float  # body z (m)
    nozzle_loss: float  # zeta_f, combined nozzle loss coefficient (-) (eqs 74-76)
    # -- lift, eq 65 ------------------------------------------------------------------------------
    CL0: float  # lift coefficient at alpha = 0 (-)
    CL_alpha: float  # (1/rad)
    CL_q: float  # per unit q c/(2V) (-)
    CL_de: float  # per rad of elevator (1/rad)
    # -- drag, eq 66 ------------------------------------------------------------------------------
    CD0: float  # zero-lift drag coefficient (-)
    CD_alpha2: float  # coefficient of alpha^2 (1/rad^2; Table 2 "CD_alpha")
    CD_de: float  # coefficient of |elevator| (1/rad)
    # -- side force, eq 67 ------------------------------------------------------------------------
    CY_beta: float  # (1/rad)
    CY_p: float  # per unit p b/(2V) (-)
    CY_r: float  # per unit r b/(2V) (-)
    CY_da: float  # per rad of aileron (1/rad)
    CY_dr: float  # per rad of rudder (1/rad)
    # -- rolling moment, eq 71 --------------------------------------------------------------------
    Cl_beta: float  # (1/rad)
    Cl_p: float  # per unit p b/(2V) (-)
    Cl_r: float  # per unit r b/(2V) (-)
    Cl_da: float  # (1/rad)
    Cl_dr: float  # (1/rad)
    # -- pitching moment, eq 72 -------------------------------------------------------------------
    Cm0: float  # pitching moment coefficient at alpha = 0 (-)
    Cm_alpha: float  # (1/rad)
    Cm_q: float  # per unit q c/(2V) (-)
    Cm_de: float  # (1/rad)
    # -- yawing moment, eq 73 ---------------------------------------------------------------------
    Cn_beta: float  # (1/rad)
    Cn_p: float  # per unit p b/(2V) (-)
    Cn_r: float  # per unit r b/(2V) (-)
    Cn_da: float  # (1/rad)
    Cn_dr: float  # (1/rad)

    def validate(self) -> "AircraftData":
        """Raise ParameterError naming the first non-physical value; return self if all are fine."""
        inf = math.inf
        check_mass_properties(self.mass, self.Ixx, self.Iyy, self.Izz, self.Ixz)
        for name in ("wing_area", "wing_span", "mean_chord"):
            check_range(ParameterError, name, getattr(self, name), 0.0, inf,
                        "m2" if name == "wing_area" else "m", low_open=True, high_open=True)
        check_range(ParameterError, "nozzle_loss", self.nozzle_loss, 0.0, 1.0, "1")
        for f in fields(self):
            check_finite(ParameterError, f.name, getattr(self, f.name), "a finite number")
        return self


# Section 11 and Table 2 of the source document.
F16_DOCUMENT = AircraftData(
    mass=9000.0, Ixx=12875.0, Iyy=15673.0, Izz=20552.0, Ixz=1031.0,
    wing_area=30.0, wing_span=9.5, mean_chord=3.5,
    engine_x=-0.5, engine_y=0.0, engine_z=0.0, nozzle_loss=1.0,
    # Table 2 gives no CL0; zero (symmetric section, no source for another value).
    CL0=0.0, CL_alpha=5.8, CL_q=8.0, CL_de=0.40,
    # Table 2 gives no CD0: 0.02 is a typical fighter zero-lift drag (SPEC.md). No CD_de: zero.
    CD0=0.02, CD_alpha2=0.15, CD_de=0.0,
    # No CY_da in Table 2: zero.
    CY_beta=-0.75, CY_p=0.05, CY_r=0.30, CY_da=0.0, CY_dr=0.15,
    Cl_beta=-0.12, Cl_p=-0.40, Cl_r=0.15, Cl_da=0.15, Cl_dr=0.01,
    # No Cm0 in Table 2: zero, so alpha = 0 is the no-elevator pitch balance.
    Cm0=0.0, Cm_alpha=-1.2, Cm_q=-12.0, Cm_de=-1.5,
    Cn_beta=0.10, Cn_p=-0.05, Cn_r=-0.20, Cn_da=0.01, Cn_dr=-0.12,
)

# Descriptions (for the FMU variables and the README); "Table 2" marks a published value.
FIELD_TEXT: dict[str, str] = {
    "mass": "aircraft mass m (section 11)",
    "Ixx": "roll moment of inertia Ixx (section 11)",
    "Iyy": "pitch moment of inertia Iyy (section 11)",
    "Izz": "yaw moment of inertia Izz (section 11)",
    "Ixz": "product of inertia Ixz, J = [[Ixx,0,-Ixz],[0,Iyy,0],[-Ixz,0,Izz]] (section 11)",
    "wing_area": "reference wing area S (section 11)",
    "wing_span": "wing span b (section 11)",
    "mean_chord": "mean aerodynamic chord c (section 11)",
    "engine_x": "thrust point relative to the CG, body x (section 11 engine offset, eqs 77-79 xE)",
    "engine_y": "thrust point relative to the CG, body y (eqs 77-79 yE)",
    "engine_z": "thrust point relative to the CG, body z (eqs 77-79 zE)",
    "nozzle_loss": "combined nozzle loss coefficient zeta_f (eqs 74-76, section 11)",
    "CL0": "lift coefficient at zero alpha, eq 65 (not in Table 2; default 0)",
    "CL_alpha": "lift curve slope CL_alpha, eq 65 (Table 2)",
    "CL_q": "lift due to pitch rate, per q c/(2V), eq 65 (Table 2)",
    "CL_de": "lift due to elevator CL_de, eq 65 (Table 2)",
    "CD0": "zero-lift drag coefficient, eq 66 (not in Table 2; default 0.02, typical fighter)",
    "CD_alpha2": "drag coefficient of alpha^2, eq 66 (Table 2 CD_alpha)",
    "CD_de": "drag due to |elevator|, eq 66 (not in Table 2; default 0)",
    "CY_beta": "side force due to sideslip, eq 67 (Table 2)",
    "CY_p": "side force due to roll rate, per p b/(2V), eq 67 (Table 2)",
    "CY_r": "side force due to yaw rate, per r b/(2V), eq 67 (Table 2)",
    "CY_da": "side force due to aileron, eq 67 (not in Table 2; default 0)",
    "CY_dr": "side force due to rudder, eq 67 (Table 2)",
    "Cl_beta": "rolling moment due to sideslip (dihedral effect), eq 71 (Table 2)",
    "Cl_p": "roll damping, per p b/(2V), eq 71 (Table 2)",
    "Cl_r": "rolling moment due to yaw rate, per r b/(2V), eq 71 (Table 2)",
    "Cl_da": "rolling moment due to aileron, eq 71 (Table 2)",
    "Cl_dr": "rolling moment due to rudder, eq 71 (Table 2)",
    "Cm0": "pitching moment coefficient at zero alpha, eq 72 (not in Table 2; default 0)",
    "Cm_alpha": "pitch stiffness Cm_alpha, eq 72 (Table 2)",
    "Cm_q": "pitch damping, per q c/(2V), eq 72 (Table 2)",
    "Cm_de": "elevator pitch effectiveness, eq 72 (Table 2)",
    "Cn_beta": "yawing moment due to sideslip (weathercock), eq 73 (Table 2)",
    "Cn_p": "yawing moment due to roll rate, per p b/(2V), eq 73 (Table 2)",
    "Cn_r": "yaw damping, per r b/(2V), eq 73 (Table 2)",
    "Cn_da": "yawing moment due to aileron (adverse yaw), eq 73 (Table 2)",
    "Cn_dr": "yawing moment due to rudder, eq 73 (Table 2)",
}

# FMU units of each field (coefficients: "1" for per-unit-rate terms, "1/rad" per rad).
FIELD_UNITS: dict[str, str] = {
    "mass": "kg", "Ixx": "kg.m2", "Iyy": "kg.m2", "Izz": "kg.m2", "Ixz": "kg.m2",
    "wing_area": "m2", "wing_span": "m", "mean_chord": "m",
    "engine_x": "m", "engine_y": "m", "engine_z": "m", "nozzle_loss": "1",
    **{name: "1" for name in ("CL0", "CD0", "Cm0", "CL_q", "CY_p", "CY_r", "Cl_p", "Cl_r", "Cm_q",
                              "Cn_p", "Cn_r")},
    **{name: "1/rad" for name in ("CL_alpha", "CL_de", "CD_de", "CY_beta", "CY_da", "CY_dr",
                                  "Cl_beta", "Cl_da", "Cl_dr", "Cm_alpha", "Cm_de", "Cn_beta",
                                  "Cn_da", "Cn_dr")},
    "CD_alpha2": "1/rad2",
}
FIELD_NAMES = tuple(f.name for f in fields(AircraftData))
assert set(FIELD_TEXT) == set(FIELD_NAMES) == set(FIELD_UNITS)
