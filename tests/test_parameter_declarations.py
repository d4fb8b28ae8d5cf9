"""Each parameter declared once (issue 17, item 3): the range a core's validation enforces and the
min/max its FMU declares are one declaration (fmus/common/parameters.py). Checked at the edges:
a value just outside a declared end is refused by the core, naming the FMU parameter; the end
itself is refused exactly when the range is open there (a step of 1e-9 relative, or 1 for an
Integer, is far above round-off and far below any physical margin); and the built FMU's
modelDescription.xml carries the same finite ends as min/max, with the declared unit.
"""
from __future__ import annotations

import dataclasses
import math

import pytest
from fmu_harness import built_fmu, model_variables

from f16sim.fmus.actuators.core import TABLE_1
from f16sim.fmus.airframe.aircraft_data import F16_DOCUMENT
from f16sim.fmus.airframe.core import InitialCondition
from f16sim.fmus.common.errors import ParameterError
from f16sim.fmus.common.parameters import declarations
from f16sim.fmus.environment.core import EnvironmentParameters
from f16sim.fmus.environment.turbulence import TurbulenceParameters
from f16sim.fmus.sensors.core import ACCELEROMETER, GYROSCOPE

# (FMU model, a default instance of the dataclass, the FMU parameter name's prefix)
OWNERS = [("Airframe", F16_DOCUMENT, ""), ("Airframe", InitialCondition(), "initial_"),
          *[("Actuators", p, f"{p.name}_") for p in TABLE_1],
          ("Environment", TurbulenceParameters(), ""),
          ("Environment", EnvironmentParameters(), ""),
          ("Sensors", ACCELEROMETER, "accel_"), ("Sensors", GYROSCOPE, "gyro_")]
CASES = [(model, owner, prefix, name) for model, owner, prefix in OWNERS
         for name, d in declarations(type(owner)).items() if d.bounded]


def _refused(owner, name: str, value) -> str | None:
    """The core's message for `owner` with `name` = value, or None if it accepts it."""
    try:
        dataclasses.replace(owner, **{name: value}).validate()
    except ParameterError as exc:
        return str(exc)
    return None


def _outside(end: float, integer: bool, direction: int):
    return end + direction if integer else end + direction * max(1.0, abs(end)) * 1e-9


@pytest.mark.parametrize("model, owner, prefix, name", CASES,
                         ids=[f"{m}.{p}{n}" for m, _, p, n in CASES])
def test_the_core_refuses_what_the_declaration_excludes(model, owner, prefix, name):
    d = declarations(type(owner))[name]
    integer = isinstance(getattr(owner, name), int)
    for end, is_open, direction in ((d.low, d.low_open, -1), (d.high, d.high_open, +1)):
        if not math.isfinite(end):
            continue
        message = _refused(owner, name, _outside(end, integer, direction))
        assert message is not None and message.startswith(f"{prefix}{name} = "), (name, message)
        at_end = _refused(owner, name, int(end) if integer else end)
        assert (at_end is not None) == is_open, (name, end, at_end)


@pytest.mark.parametrize("model", sorted({m for m, _, _ in OWNERS}))
def test_the_fmu_declares_the_same_unit_and_finite_ends(model):
    _, variables, _ = model_variables(built_fmu(model))
    declared = {v.get("name"): v[0] for v in variables if v.get("causality") == "parameter"}
    checked = 0
    for m, owner, prefix in OWNERS:
        if m != model:
            continue
        for name, d in declarations(type(owner)).items():
            element = declared[prefix + name]
            for attribute, end in (("min", d.fmi_min), ("max", d.fmi_max)):
                text = element.get(attribute)
                # The frame writes min/max with 16 significant digits: equal to 1e-15 relative.
                assert (text is None) == (end is None), (prefix + name, attribute)
                if end is not None:
                    assert float(text) == pytest.approx(end, rel=1e-15, abs=0.0), (prefix + name, attribute)
            if element.tag == "Real":
                assert element.get("unit") == d.unit_of(owner), prefix + name
            checked += 1
    assert checked >= 10
