"""The Environment FMU's parameters -> the environment they describe: the one path from parameter
values to a validated `core.EnvironmentParameters` (steady wind and Dryden turbulence).

Every parameter is declared once, as a field of turbulence.TurbulenceParameters or
core.EnvironmentParameters (unit, description, range, default), under its FMU name; `PARAMETERS`
lists them in the order the facade (fmu.py) declares them: the turbulence settings, then the wind.
The facade calls `environment_from_parameters` with its parameter values at initialisation; an
in-process tool calls the same function with a scenario's values. A parameter left out takes its
FMU default (`PARAMETER_DEFAULTS`).
"""
from __future__ import annotations

from typing import Mapping

from ..common.parameters import FmuParameter, declarations, fmu_parameters, with_defaults
from .core import EnvironmentParameters
from .turbulence import TurbulenceParameters

_DEFAULT = EnvironmentParameters()
PARAMETERS: tuple[FmuParameter, ...] = (*fmu_parameters(_DEFAULT.turbulence),
                                        *fmu_parameters(_DEFAULT))
PARAMETER_DEFAULTS: dict[str, object] = {q.name: q.default for q in PARAMETERS}


def environment_from_parameters(values: Mapping[str, object]) -> EnvironmentParameters:
    """The wind and turbulence these parameter values describe, validated: a value out of range
    raises ParameterError naming the parameter (e.g. wind_speed = -3 is outside the allowed range
    [0, inf) m/s)."""
    p = with_defaults("Environment", values, PARAMETER_DEFAULTS)
    turbulence = TurbulenceParameters(**{name: p[name] for name in declarations(TurbulenceParameters)})
    return EnvironmentParameters(**{name: p[name] for name in declarations(EnvironmentParameters)},
                                 turbulence=turbulence).validate()
