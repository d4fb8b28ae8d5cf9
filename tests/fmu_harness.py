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




def build_python_fmu(script: str, dest: Path) -> Path:
    """Build a small pythonfmu FMU of a test from its script text (the class named as the file,
    `class <Name>(Fmi2Slave)`), in a child process as fmus/build.py does; return the .fmu path."""
    import re
    import subprocess
    import sys

    name = re.search(r"^class (\w+)\(", script, re.MULTILINE).group(1)
    dest.mkdir(parents=True, exist_ok=True)
    source = dest / f"{name}.py"
    # The first line balances pythonfmu 0.7.0's loader, which drops one reference to the entry
    # module's namespace per instantiation (ENTRY_MODULE in fmus/build.py).
    source.write_text('globals().setdefault("_references_taken_for_pythonfmu_loader", []).append(globals())\n'
                      + script)
    proc = subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(source), "-d", str(dest)],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return dest / f"{name}.fmu"


__all__ = ["FmuInstance", "assert_parameter_refused", "build_python_fmu", "built_fmu", "model_variables",
           "run_steps"]
