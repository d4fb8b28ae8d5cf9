"""The suite's tests test each FMU in isolation with the package's public testing module,
f16sim.orchestrator.testing (the one users test their own FMUs with); this file only gives the
tests one private build folder per session.

    fmu = built_fmu("Actuators")                      # built once per test session, into a temp dir
    with FmuInstance(fmu) as inst:                    # fmpy FMU2Slave, variables by name
        inst.initialize(parameters={...}, inputs={...})
        record = run_steps(inst, 100, 1e-3, outputs=["elevator"], inputs=lambda k, t: {...})
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from f16sim.orchestrator import testing
from f16sim.orchestrator.testing import (FmuInstance, assert_parameter_refused, model_variables,
                                         run_steps)

_BUILD_DIR = Path(tempfile.mkdtemp(prefix="f16sim_test_fmus_"))


def built_fmu(name: str) -> Path:
    """Path to `name`.fmu built from the current sources (rebuilt only if they changed)."""
    return testing.fmu_path(name, _BUILD_DIR)


__all__ = ["FmuInstance", "assert_parameter_refused", "built_fmu", "model_variables", "run_steps"]
