"""The Controller FMU's parameters -> the gains they describe: the one path from parameter values to
a validated `core.Gains`.

Every parameter is declared once, as a field of core.Gains (unit, description, range, default);
`PARAMETERS` lists them under their FMU names (core.PARAMETER_NAMES), in the order the facade
(fmu.py) declares them. The facade calls `gains_from_parameters` at initialisation; an in-process
tool calls the same function with a scenario's values. A parameter left out takes its FMU default.
"""
from __future__ import annotations

from typing import Mapping

from ..common.parameters import FmuParameter, fmu_parameters, with_defaults
from .core import PARAMETER_NAMES, Gains

PARAMETERS: tuple[FmuParameter, ...] = tuple(q._replace(name=PARAMETER_NAMES[q.name])
                                             for q in fmu_parameters(Gains()))
PARAMETER_DEFAULTS: dict[str, float] = {q.name: q.default for q in PARAMETERS}


def gains_from_parameters(values: Mapping[str, object]) -> Gains:
    """The gains these parameter values give, validated: a value out of range raises ParameterError
    naming the parameter (e.g. yaw_rate_gain = -1 is outside the allowed range [0, 100] s)."""
    p = with_defaults("Controller", values, PARAMETER_DEFAULTS)
    return Gains(**{field: p[name] for field, name in PARAMETER_NAMES.items()}).validate()
