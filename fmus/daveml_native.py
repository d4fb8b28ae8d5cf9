"""DaveML models compiled for this process: the typed rendition (fmus/daveml/typed.py) of a function
that `daveml.Model.compile` generated, compiled by the kernels' Cython build into the user's cache.

`build(typed)` is the builder f16sim.fmus gives fmus/daveml/typed.py in-process: it writes the
rendition's module and declarations into a private folder and has `kernels.compiled_module`
compile them (cached by the digest of both texts, of the compiler set-up and of the recipe; the
cache's safety rules: fmus/native.py). It follows the kernels' path: with the plain kernels
(F16SIM_KERNELS=plain, or no compiler) the DaveML functions stay the Python ones too.
`compile_into_package` puts the compiled models of the bundled NASA files into an Airframe FMU's
staged package (fmus/build.py), under its daveml package, so the FMU needs no compiler to use them.
"""
from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
import tempfile
from pathlib import Path

from . import kernels, native
from .daveml.typed import TypedModule, typed_module

_LOADED: dict[str, object] = {}  # module name -> the loaded extension module


def _written(folder: Path, typed: TypedModule) -> Path:
    """The rendition's module and declarations written into the empty `folder`: its source file."""
    source = folder / f"{typed.name}.py"
    source.write_text(typed.python)
    source.with_suffix(".pxd").write_text(typed.declarations)
    return source


def _compiled_files(typed: dict[str, TypedModule]) -> dict[str, Path]:
    """The cached extension modules (module name -> file) built from the renditions `typed`, all
    in one kernel build, each from its own folder (KernelError if they cannot be)."""
    with tempfile.TemporaryDirectory(prefix="f16sim_daveml_") as folder:
        sources = {}
        for i, (module, rendition) in enumerate(typed.items()):
            (Path(folder) / str(i)).mkdir()
            sources[module] = _written(Path(folder) / str(i), rendition)
        return kernels.compiled_modules(sources)


def _compiled_file(module: str, typed: TypedModule) -> Path:
    """The cached extension module `module` built from `typed` (KernelError if it cannot be)."""
    return _compiled_files({module: typed})[module]


def build(typed: TypedModule) -> tuple[object | None, str]:
    """(the compiled module of `typed`, "") in this process, or (None, why not)."""
    choice = kernels.in_process()
    if choice.kind != kernels.COMPILED:
        return None, f"the kernels are plain: {choice.reason or kernels.PLAIN}"
    name = f"{__name__.rpartition('.')[0]}.daveml.{typed.name}"
    if name in _LOADED:
        return _LOADED[name], ""
    try:
        location = _compiled_file(name, typed)
    except native.NativeBuildError as exc:  # a failing compiler, a refused cache
        if kernels.requested() == kernels.COMPILED:
            raise
        reason = str(exc).splitlines()[0]
        print(f"f16sim: a DaveML model runs as Python: {reason}", file=sys.stderr)
        return None, reason
    loader = importlib.machinery.ExtensionFileLoader(name, str(location))
    spec = importlib.util.spec_from_file_location(name, location, loader=loader)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    _LOADED[name] = module
    return module, ""


def _bundled_renditions(package: str) -> dict[str, TypedModule]:
    """The Airframe FMU package `package`'s compiled DaveML models: module name -> rendition."""
    from .airframe.nasa_f16 import bundled_functions
    return {f"{package}.daveml.{t.name}": t for t in map(typed_module, bundled_functions())}


def ahead_sources(package: str, folder: str, into: Path) -> dict[str, Path]:
    """The DaveML models the build of FMU folder `folder` (packaged as `package`) compiles, written
    under `into` as compile_into_package writes them (the same digests), for kernels.compile_ahead
    to compile with the kernels: module name -> source. None but the Airframe's; none either where
    reading the models would compile this process's own kernels first (they are not settled yet:
    the Airframe's build then compiles them itself)."""
    if folder != "airframe" or not kernels.is_settled(kernels.KERNELS):
        return {}
    sources = {}
    for module, rendition in _bundled_renditions(package).items():
        (into / module).mkdir(parents=True)
        sources[module] = _written(into / module, rendition)
    return sources


def compile_into_package(package_dir: Path, package: str, folder: str,
                         compiled: kernels.Kernels) -> kernels.Kernels:
    """The Airframe's bundled DaveML models compiled into its staged FMU package (beside its
    daveml package's modules) when its kernels are compiled; `compiled` with their names added."""
    if folder != "airframe" or compiled.kind != kernels.COMPILED:
        return compiled
    try:
        built = _compiled_files(_bundled_renditions(package))
    except kernels.KernelError as exc:  # the FMU works without them, at the Python speed
        if kernels.requested() == kernels.COMPILED:
            raise
        print(f"f16sim: the Airframe's DaveML models run as Python: {str(exc).splitlines()[0]}",
              file=sys.stderr)
        return compiled
    for location in built.values():
        (package_dir / "daveml" / location.name).write_bytes(native.verified_bytes(location))
    return kernels.Kernels(kernels.COMPILED, compiled.modules + tuple(built))
