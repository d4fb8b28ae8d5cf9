"""The aircraft data sets by name: what the Airframe FMU's `aircraft` parameter selects.

    document   the source document: Table 2 linear derivatives, section 11 mass data, thrust = the
               thrust input (aircraft.document_aircraft)
    nasa_f16   NASA's F-16 in DaveML: nonlinear aero tables, engine from the throttle input, mass
               properties with the CG position (nasa_f16.nasa_f16_aircraft)
"""
from __future__ import annotations

from ..common.errors import ParameterError, check_range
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


def build_aircraft(name: str, data: AircraftData, cg_position: float = REFERENCE_CG,
                   aero_model: str = "") -> Aircraft:
    """The `Aircraft` of data set `name`. data: the AircraftData parameters (all of them apply to
    the document; for nasa_f16 only the engine position and nozzle loss, which the NASA files do
    not give). cg_position (fraction of the MAC) and aero_model (path; "" for the bundled file)
    apply to nasa_f16."""
    # Checked whatever the data set, so that a bad value never waits for the day it is used.
    check_range(ParameterError, "cg_position", cg_position, 0.0, 1.0, "1 (fraction of the MAC)")
    if name == "document":
        return document_aircraft(data)
    if name == "nasa_f16":
        return nasa_f16_aircraft(cg_position, aero_model or None,
                                 (data.engine_x, data.engine_y, data.engine_z), data.nozzle_loss)
    raise ParameterError(f"aircraft = {name!r}: expected one of {', '.join(map(repr, DATA_SETS))}")
