"""Compiled and plain physics kernels (fmus/kernels.py): the same numbers, and the right path taken.

The compiled path is Cython's build of the same Python sources; both must give bit-identical
results (no tolerance: the module docstring says why they can, so any difference is a bug). The
suite's other tests run on whichever path F16SIM_KERNELS selects (CI runs them on both).
"""
from __future__ import annotations

import importlib.machinery
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from f16sim.fmus import build, kernels, native
from f16sim.orchestrator.cosim.fmu_instance import FmuInstance
from fmu_harness import built_fmu

RUNS = Path(__file__).with_name("kernel_runs.py")
WHY_NOT = kernels.why_not_compiled()
ASKED = os.environ.get(kernels.ENVIRONMENT_VARIABLE, "auto").strip().lower()
needs_compiler = pytest.mark.skipif(bool(WHY_NOT) and ASKED != kernels.COMPILED,
                                    reason=f"compiled kernels cannot be built here: {WHY_NOT}")


def kernel_run(path: str) -> dict:
    env = dict(os.environ, **{kernels.ENVIRONMENT_VARIABLE: path})
    done = subprocess.run([sys.executable, str(RUNS)], capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


@needs_compiler
def test_compiled_kernels_give_bit_identical_numbers():
    plain, compiled = kernel_run(kernels.PLAIN), kernel_run(kernels.COMPILED)
    assert plain["kernels"] == kernels.PLAIN and compiled["kernels"] == kernels.COMPILED
    # The run really used the extension modules on one path and the .py files on the other.
    assert all(f.endswith(".py") for f in plain["files"].values())
    assert all(f.endswith(".so") for f in compiled["files"].values()), compiled["files"]
    assert set(compiled["files"]) == {f"f16sim.fmus.{r[:-3].replace('/', '.')}"
                                      for rs in kernels.KERNEL_MODULES.values() for r in rs}
    for physics in ("airframe", "environment", "sensors", "actuators", "step_block"):
        assert len(plain[physics]) > 30000
        assert compiled[physics] == plain[physics], physics


def test_this_process_uses_the_path_asked_for():
    """CI's run with F16SIM_KERNELS=compiled fails here if the compiled path was silently not taken."""
    used = kernels.in_process()
    if ASKED == kernels.COMPILED:
        assert used.kind == kernels.COMPILED, used.describe()
    elif ASKED == kernels.PLAIN:
        assert used.kind == kernels.PLAIN
    from f16sim.fmus.airframe import core
    assert core.__file__.endswith(".so" if used.kind == kernels.COMPILED else ".py")


def test_compiled_airframe_model_and_load_models_are_extension_types():
    """core.pxd and aircraft.pxd took effect (a class left a Python class by a mismatch between a
    .py and its .pxd would give the same numbers, only at several times the cost): the model and
    the document's load models have no instance dictionary, their fields are C fields."""
    if kernels.in_process().kind != kernels.COMPILED:
        pytest.skip("the plain path: the classes are Python classes")
    from f16sim.fmus.airframe.aircraft import LinearAerodynamics, ThrustInput
    from f16sim.fmus.airframe.core import AirframeModel

    model = AirframeModel()
    assert type(model.aircraft.aerodynamics) is LinearAerodynamics
    assert type(model.aircraft.engine) is ThrustInput
    for instance in (model, model.aircraft.aerodynamics, model.aircraft.engine):
        assert not hasattr(instance, "__dict__"), type(instance)


def test_a_module_is_recompiled_when_a_declarations_file_beside_it_changes(tmp_path):
    """airframe/core.pxd cimports airframe/aircraft.pxd: core's compiled module depends on it, so
    its cache key must change with every .pxd of its folder (a stale core would read the load
    models' fields at the wrong offsets)."""
    source = tmp_path / "core.py"
    source.write_text("X = 1.0\n")
    neighbour = tmp_path / "aircraft.pxd"
    neighbour.write_text("cdef class Aerodynamics:\n    pass\n")
    before = kernels._module_digest("package.core", source)
    neighbour.write_text("cdef class Aerodynamics:\n    cdef double span\n")
    assert kernels._module_digest("package.core", source) != before
    assert kernels.folder_declarations(source) == [neighbour]


def test_unknown_choice_is_refused_by_name(monkeypatch, capsys):
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, "fast")
    with pytest.raises(kernels.KernelError, match="F16SIM_KERNELS = 'fast' .*allowed: auto, compiled, plain"):
        kernels.resolve()
    assert build.main(["Actuators", "--out", "/nonexistent/never-written"]) == 2
    assert "F16SIM_KERNELS = 'fast'" in capsys.readouterr().err


def test_without_cython_auto_is_plain_with_the_reason_and_compiled_is_an_error(monkeypatch):
    monkeypatch.setattr(kernels, "_cython_version", lambda: None)
    assert kernels.resolve("auto") == (kernels.PLAIN, "Cython is not installed")
    with pytest.raises(kernels.KernelError, match="Cython is not installed"):
        kernels.resolve("compiled")
    monkeypatch.setattr(kernels, "_cython_version", lambda: "3")
    monkeypatch.setattr(native, "c_compiler", lambda: None)  # the one compiler look-up of every native part
    assert kernels.resolve("auto") == (kernels.PLAIN, "no C compiler (cc, gcc or clang) found")


@needs_compiler
def test_a_failing_compilation_falls_back_to_plain_in_auto(tmp_path):
    package = tmp_path / "f16sim_actuators_0123456789abcdef"
    (package / "actuators").mkdir(parents=True)
    (package / "common").mkdir()
    (package / "actuators" / "core.py").write_text("def broken(:\n")
    (package / "common" / "delay.py").write_text("X = 1\n")
    result = kernels.compile_fmu_package(package, package.name, "actuators", "auto")
    assert result.kind == kernels.PLAIN and "compiling the kernel" in result.reason
    assert not list(package.rglob("*.so"))  # all or nothing
    with pytest.raises(kernels.KernelError, match=r"f16sim_actuators_0123456789abcdef\.actuators\.core"):
        kernels.compile_fmu_package(package, package.name, "actuators", "compiled")


def fmu_positions(fmu: Path, steps: int = 300) -> list[float]:
    outputs = ["aileron", "aileron_rate", "elevator", "thrust", "thrust_rate"]
    with FmuInstance(fmu) as instance:
        instance.initialize()
        refs = instance.value_references("aileron_cmd", "thrust_cmd", *outputs)
        record = []
        for k in range(steps):
            instance.slave.setReal(refs[:2], [0.5 if k > 10 else 0.0, 9e4 if k > 50 else 1.0])
            instance.slave.doStep(k * 1e-3, 1e-3)
            record += instance.slave.getReal(refs[2:])
    return record


@needs_compiler
def test_fmu_carries_digest_named_extension_modules_and_matches_the_plain_fmu(tmp_path, monkeypatch):
    compiled = built_fmu("Actuators")  # the session's FMU, built on the path asked for
    info = json.loads(zipfile.ZipFile(compiled).read(f"resources/{build.BUILD_INFO}"))
    if ASKED == kernels.PLAIN:
        pytest.skip("F16SIM_KERNELS=plain: the session's FMUs are plain")
    names = zipfile.ZipFile(compiled).namelist()
    package = info["package"]
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    for relative in kernels.KERNEL_MODULES["actuators"]:
        assert f"resources/{package}/{relative[:-3]}{suffix}" in names  # beside its .py
        assert f"resources/{package}/{relative}" in names
    assert info["kernels"].startswith("compiled kernels")
    monkeypatch.setenv(kernels.ENVIRONMENT_VARIABLE, kernels.PLAIN)
    plain = build.build_fmu("Actuators", tmp_path)
    assert plain.digest != info["source_digest"]  # a plain FMU is never taken for a compiled one
    assert plain.kernels == "plain Python kernels (F16SIM_KERNELS=plain)"
    assert not [n for n in zipfile.ZipFile(plain.path).namelist() if n.endswith(suffix)]
    assert fmu_positions(compiled) == fmu_positions(plain.path)


LAZY_PROBE = """
import json, sys
from f16sim.fmus import kernels
before = {'compiling': bool(kernels._PENDING), 'settled': sorted(kernels._SETTLED)}
if sys.argv[1] == 'fmi-run':
    from f16sim.orchestrator import cli
    assert cli._fmi_run(['run', 'document']) and not cli._fmi_run(['run', 'document', '--mode', 'monolithic'])
    kernels.use_plain_in_process('an FMI run')
from f16sim.orchestrator.cosim import master  # asks for the step loop (a later group)
from f16sim.fmus.airframe import core
print(json.dumps({'before': before, 'core': core.__file__, 'loop': master.IN_PROCESS_STEPPING,
                  'kernels': kernels.in_process().describe()}))
"""


def lazy_probe(how: str) -> dict:
    done = subprocess.run([sys.executable, "-c", LAZY_PROBE, how], capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.splitlines()[-1])


def test_importing_the_package_compiles_nothing_and_an_fmi_run_keeps_every_group_plain():
    """Importing f16sim.fmus only asks for the kernels (build-fmus never imports one, so compiles
    none); an FMI run's declaration makes the kernels and the step loop asked for after it plain,
    and names why."""
    took = lazy_probe("fmi-run")
    assert took["before"] == {"compiling": True, "settled": []}, took
    assert took["core"].endswith(".py") and took["loop"] == "Python step loop", took
    assert took["kernels"] == "plain Python kernels (an FMI run)", took


@needs_compiler
def test_the_first_import_of_a_kernel_compiles_them_where_asked():
    """Without the declaration, the first import of a kernel module takes the compiled path (the
    path asked for: compiled in auto where it can be), and so does the step loop."""
    took = lazy_probe("monolithic")
    if ASKED == kernels.PLAIN:
        assert took["core"].endswith(".py") and took["loop"] == "Python step loop", took
    else:
        assert took["core"].endswith(".so") and took["loop"] == "compiled step loop", took
        assert took["kernels"].startswith("compiled kernels"), took
