"""The aircraft data sets by name: what the Airframe FMU's `aircraft` parameter selects.

    document   the source document: Table 2 linear derivatives, section 11 mass data, thrust = the
               thrust input (aircraft.document_aircraft)
    nasa_f16   NASA's F-16 in DaveML: nonlinear aero tables, engine from the throttle input, mass
               properties with the CG position (nasa_f16.nasa_f16_aircraft)
"""
from __future__ import annotations

from dataclasses import dataclass

from ..common.errors import ParameterError
from ..common.parameters import declared, parameter
from .aircraft import Aircraft, document_aircraft
from .aircraft_data import FIELD_NAMES, AircraftData
from .nasa_f16 import REFERENCE_CG, nasa_f16_aircraft

DATA_SETS = ("document", "nasa_f16")
# The document's AircraftData fields that NASA's F-16 uses too: its files give no nozzle position.
NASA_F16_SHARED_FIELDS = ("engine_x", "engine_y", "engine_z", "nozzle_loss")


def unused_parameters(name: str) -> frozenset[str]:
    """The Airframe parameters that data set `name` does not use (setting one is a mistake)."""
    if name == "nasa_f16":
        return frozenset(FIELD_NAMES) - frozenset(NASA_F16_SHARED_FIELDS)
    return frozenset(("cg_position", "aero_model"))


@dataclass(frozen=True)
class AircraftChoice:
    """The Airframe FMU's parameters that choose the aircraft: the data set and, for nasa_f16, its
    aerodynamic model and CG. Default, unit, description, allowed range (build_aircraft checks them)."""

    aircraft: str = parameter("document", "1", "aircraft data set: 'document' (the report's Table 2 "
                              "derivatives and section 11 mass data) or 'nasa_f16' (NASA's DaveML "
                              "F-16: nonlinear aero tables, engine from the throttle input, mass "
                              "properties)")
    aero_model: str = parameter("", "1", "aircraft = nasa_f16: path of another ANSI/AIAA S-119 "
                                "(DaveML) aerodynamic model with the same standard variable names; "
                                "empty: the bundled F16_aero.dml")
    cg_position: float = parameter(REFERENCE_CG, "1", "aircraft = nasa_f16: CG position in fractions "
                                   "of the MAC (0.35 = the moment reference centre of the NASA data)",
                                   low=0.0, high=1.0)


def build_aircraft(name: str, data: AircraftData, cg_position: float = REFERENCE_CG,
                   aero_model: str = "") -> Aircraft:
    """The `Aircraft` of data set `name`. data: the AircraftData parameters (all of them apply to
    the document; for nasa_f16 only the engine position and nozzle loss, which the NASA files do
    not give). cg_position (fraction of the MAC) and aero_model (path; "" for the bundled file)
    apply to nasa_f16."""
    # Checked whatever the data set, so that a bad value never waits for the day it is used.
    declared(AircraftChoice, "cg_position").check(ParameterError, "cg_position", cg_position)
    if name == "document":
        return document_aircraft(data)
    if name == "nasa_f16":
        return nasa_f16_aircraft(cg_position, aero_model or None,
                                 (data.engine_x, data.engine_y, data.engine_z), data.nozzle_loss)
    raise ParameterError(f"aircraft = {name!r}: expected one of {', '.join(map(repr, DATA_SETS))}")
