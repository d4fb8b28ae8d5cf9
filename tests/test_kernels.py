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


def small_package(root: Path, modules: dict[str, str]) -> dict[str, Path]:
    """Sources of a package `pkg` under `root`: dotted name -> file, from relative path -> text."""
    sources = {}
    for relative, text in modules.items():
        path = root / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        sources[f"pkg.{relative[:-3].replace('/', '.')}"] = path
    return sources


@needs_compiler
def test_a_failing_module_in_a_batch_is_named_and_nothing_of_it_is_cached(tmp_path, monkeypatch):
    """Cython runs once for several modules (a lane); when that fails, the message names the module
    that failed, not the lane, and the modules that compile are still cached whole or not at all."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    monkeypatch.setattr(kernels, "COMPILERS", 1)  # one lane: all three in one Cython process
    sources = small_package(tmp_path / "src", {"a/good.py": "X = 1.0\n", "a/broken.py": "def broken(:\n",
                                               "b/other.py": "def twice(x):\n    return 2.0 * x\n"})
    with pytest.raises(kernels.KernelError, match=r"compiling the kernel pkg\.a\.broken failed"):
        kernels.compiled_modules(sources)
    assert kernels._cached("pkg.a.broken", sources["pkg.a.broken"]) is None


@needs_compiler
def test_a_source_edited_while_its_kernels_compile_gives_the_compiled_modules_read(tmp_path, monkeypatch):
    """The in-process build compiles in a child what this process read: a source edited meanwhile
    (an editor, a checkout) cannot leave the process without the entries it looks up after the
    build ("not in the cache after its build"); the next build compiles the new text anew."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    sources = small_package(tmp_path / "src", {"a/core.py": "def twice(x):\n    return 2.0 * x\n"})
    child = kernels._compile_in_child

    def edited_meanwhile(staged):  # while the child compiles what it read
        child(staged)
        sources["pkg.a.core"].write_text("def twice(x):\n    return x + x\n")

    monkeypatch.setattr(kernels, "_compile_in_child", edited_meanwhile)
    monkeypatch.setattr(kernels._FINDER, "modules", {})  # this process's finder as it was, afterwards
    took = kernels._compiled_in_process(sources, kernels.COMPILED)
    assert took.kind == kernels.COMPILED and took.modules == ("pkg.a.core",), took
    assert kernels._cached("pkg.a.core", sources["pkg.a.core"]) is None  # the new text: not built yet


@needs_compiler
def test_building_the_airframe_compiles_no_kernel_of_the_building_process(tmp_path):
    """An FMU's build child imports the Airframe's cores (for its DaveML models) as plain Python:
    a build from an empty cache compiles the Airframe's kernel modules and DaveML models under its
    package name, and not the 13 in-process ones besides (f16sim.fmus.*)."""
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    env = dict(os.environ, XDG_CACHE_HOME=str(cache), **{kernels.ENVIRONMENT_VARIABLE: "compiled"})
    script = ("import sys; from f16sim.fmus import build; "
              "r = build.build_fmu('Airframe', sys.argv[1]); print(r.kernels)")
    done = subprocess.run([sys.executable, "-c", script, str(tmp_path / "out")], capture_output=True,
                          text=True, env=env, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    entries = [e for e in (cache / "f16sim" / "kernels").iterdir() if not e.name.startswith(".")]
    compiled_in_fmu = int(done.stdout.split("Cython")[1].split(": ")[1].split()[0])  # "...: 9 modules)"
    assert compiled_in_fmu == len(kernels.KERNEL_MODULES["airframe"]) + 2, done.stdout  # + aero, propulsion
    assert len(entries) == compiled_in_fmu, sorted(e.name for e in entries)
