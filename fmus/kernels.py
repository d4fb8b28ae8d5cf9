"""Compiled physics kernels: the suite's own Python sources, compiled by Cython where that can be done.

There is one source of the physics, the readable Python of the FMU folders. The modules that run
every step (KERNEL_MODULES: the airframe's derivative and RK4 step over the flat and the round
Earth, the tabulated load models, the Dryden filters, the ISA, the IMU chain, the actuator
channels, the delay line) are compiled as they are by Cython into C extension modules; the classes
and functions declared in a Cython declarations file beside their module (the `.pxd` files of the
FMU folders, which also give the C types of a function's locals with @cython.locals;
docs/kernels.md) become extension types with C fields and C functions; nothing else changes. Where the compiled module is not there, Python imports the .py
beside it: the plain path is the same code.

Same numbers on both paths: Cython keeps Python's order of operations and IEEE double arithmetic,
the math functions are the same C library's, and the C compiler is told not to contract a*b + c
into fused multiply-adds (-ffp-contract=off) nor to reassociate (no -ffast-math; the flags are
fmus/native.py's, shared by every library the suite compiles); powers are
written math.pow (Python's own function on both paths). The results are bit-identical
(tests/test_kernels.py runs both paths side by side; docs/kernels.md has the rules for kernel code).

Which path (`F16SIM_KERNELS`, read by build-fmus and by the in-process import):
  auto      compiled where Cython and a C compiler are available, otherwise plain, saying why;
  compiled  compiled, or an error naming what is missing;
  plain     the Python sources as they are.

Inside an FMU (fmus/build.py, `compile_fmu_package`) each extension module carries the FMU's
digest-named package path (f16sim_airframe_<digest>.airframe.core), so no two FMUs or versions share
a module; its file name carries this interpreter's ABI tag (core.cpython-311-x86_64-linux-gnu.so),
so another Python version ignores it and imports the .py. The FMU's runtime requirements do not
change: Cython is needed only to build. In-process (the orchestrator's monolithic mode, the tests)
`use_in_process` (f16sim.fmus calls it on import) puts a finder in front of the package import,
so `f16sim.fmus.airframe.core` is the compiled module: on the first import of a kernel module all
of them are compiled, once per source version, into the user's cache (fmus/native.py: a folder
only the user can write to, each library checked against the SHA-256 recorded when it was
built), or taken from it. A process that never imports them compiles nothing (build-fmus); an FMI
run, whose physics runs inside the FMUs, takes the plain modules for the facades' declarations
(`use_plain_in_process`, orchestrator/cli.py). Code of the suite outside fmus/ that wants the
same treatment asks for it with `compile_in_process` (the orchestrator's in-process step loop:
orchestrator/cosim/__init__.py); this module knows no path outside fmus/.
"""
from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from . import native

FMUS_DIR = Path(__file__).resolve().parent
ENVIRONMENT_VARIABLE = "F16SIM_KERNELS"
AUTO, COMPILED, PLAIN = "auto", "compiled", "plain"
CHOICES = (AUTO, COMPILED, PLAIN)

# The modules compiled per FMU folder, paths relative to fmus/ (each FMU holds its folder and common/).
KERNEL_MODULES: dict[str, tuple[str, ...]] = {
    "actuators": ("actuators/core.py", "common/delay.py"),
    "airframe": ("airframe/core.py", "airframe/aircraft.py", "airframe/table_loads.py", "airframe/round_earth.py",
                 "airframe/earth_option.py", "common/earth.py", "common/exchange.py"),
    "environment": ("environment/core.py", "environment/turbulence.py", "environment/atmosphere.py",
                    "common/exchange.py"),
    "sensors": ("sensors/core.py",),  # its delay is a ring of the axis itself (sensors/core.py)
    "controller": (),  # a few gains and sums per step: not worth a compiler
}

# Python semantics kept: language level 3, Python division (ZeroDivisionError, float results),
# bounds and wrap-around checks as in Python; `binding` keeps functions introspectable and picklable.
CYTHON_DIRECTIVES = ("language_level=3", "binding=True", "embedsignature=True")
COMPILERS = 2  # Cython processes and C compilers at a time: this machine's cores
# What compiling one module costs, as the first run announces it (docs/kernels.md, "What compiling
# costs": Cython's C and the C compiler, per module, measured on a 2-core x86-64 machine).
COMPILE_COST = "1 to 4 s of CPU"
CACHE_KIND = "kernels"  # the kernels' folder in the user's cache (native.cache_folder)


class KernelError(native.NativeBuildError):
    """Compiled kernels were asked for (F16SIM_KERNELS=compiled) and cannot be built here."""


@dataclass(frozen=True)
class Kernels:
    """What a build or an import took: the compiled modules, or the plain sources and why."""

    kind: str  # COMPILED or PLAIN
    modules: tuple[str, ...] = ()  # dotted names of the compiled modules
    reason: str = ""  # why plain

    def describe(self) -> str:
        if self.kind == COMPILED:
            return f"compiled kernels (Cython {_cython_version()}: {len(self.modules)} modules)"
        return f"plain Python kernels ({self.reason})" if self.reason else "plain Python kernels"


def requested(choice: str | None = None) -> str:
    """The path asked for: `choice`, else $F16SIM_KERNELS, else auto; KernelError if unknown."""
    value = (choice or os.environ.get(ENVIRONMENT_VARIABLE) or AUTO).strip().lower()
    if value not in CHOICES:
        raise KernelError(f"{ENVIRONMENT_VARIABLE} = {value!r} is not a kernel choice; allowed: "
                          f"{', '.join(CHOICES)}")
    return value


def _cython_version() -> str | None:
    try:
        from importlib.metadata import version
        return version("Cython")
    except Exception:  # not installed (PackageNotFoundError) or broken metadata
        return None


def why_not_compiled() -> str:
    """Empty if the kernels can be compiled here, else the reason."""
    if _cython_version() is None or importlib.util.find_spec("Cython") is None:
        return "Cython is not installed"
    return native.toolchain_problem() or native.cache_problem()


def resolve(choice: str | None = None) -> tuple[str, str]:
    """(COMPILED or PLAIN, reason for PLAIN) for the request `choice` (see `requested`)."""
    wanted = requested(choice)
    if wanted == PLAIN:
        return PLAIN, f"{ENVIRONMENT_VARIABLE}=plain"
    reason = why_not_compiled()
    if reason and wanted == COMPILED:
        raise KernelError(f"compiled kernels cannot be built here ({ENVIRONMENT_VARIABLE}=compiled): {reason}")
    return (PLAIN, reason) if reason else (COMPILED, "")


def build_key(choice: str | None = None) -> str:
    """What of the kernel choice goes into an FMU's source digest: the path and the compiler set-up."""
    kind, _ = resolve(choice)
    if kind == PLAIN:
        return PLAIN
    return f"{COMPILED} cython={_cython_version()} {native.toolchain_key()}"


def folder_declarations(source: Path) -> list[Path]:
    """The Cython declarations files beside `source`, read by the compiled build only: its own
    (`core.pxd` beside `core.py`: C types of a class's fields; it may not exist) and those of its
    neighbours, which it may cimport (airframe/core.pxd cimports the load models of aircraft.pxd)."""
    return sorted(source.parent.glob("*.pxd"))


@dataclass(frozen=True)
class _Source:
    """A kernel module's source as read once: its cache digest and its build are of the same bytes
    (a source edited while the kernels compile gives the next build a new digest, never an entry
    whose digest names other code)."""

    module: str  # the dotted name it is compiled as
    path: Path  # the file it was read from (for messages)
    text: bytes
    declarations: tuple[tuple[str, bytes], ...]  # (file name, bytes) of the .pxd files beside it
    digest: str

    @property
    def file_name(self) -> str:
        return _file_name(self.module)


def _snapshot(module: str, source: Path) -> _Source:
    """`source` read once (with its folder's declarations) as the module `module`, and its digest."""
    text = Path(source).read_bytes()
    declarations = tuple((pxd.name, pxd.read_bytes()) for pxd in folder_declarations(Path(source)))
    h = hashlib.sha256()
    h.update(f"{module}\n{build_key(COMPILED)}\n{' '.join(CYTHON_DIRECTIVES)}\n{sys.version}\n".encode())
    h.update(Path(__file__).read_bytes())  # the recipe (compiled_module) itself
    h.update(Path(native.__file__).read_bytes())  # and how a library is compiled and cached
    h.update(text + b"\0")
    for name, data in declarations:  # its own and those it may cimport
        h.update(name.encode() + b"\0" + data + b"\0")
    return _Source(module, Path(source), text, declarations, h.hexdigest()[:20])


def _module_digest(module: str, source: Path) -> str:
    return _snapshot(module, source).digest


def _file_name(module: str) -> str:
    """The extension module's file name: core.cpython-311-x86_64-linux-gnu.so for a.b.core."""
    return module.rpartition(".")[2] + importlib.machinery.EXTENSION_SUFFIXES[0]


def _cached_entry(source: _Source) -> Path | None:
    entry = native.cached(CACHE_KIND, source.digest, (source.file_name,))
    return entry / source.file_name if entry else None


def _cached(module: str, source: Path) -> Path | None:
    """The compiled `module` from the user's cache, verified; None if it is not built yet."""
    return _cached_entry(_snapshot(module, source))


def _module_name(package: str, relative: str) -> str:
    """The dotted name of the module at path `relative` (a/b.py) in `package`: package.a.b."""
    return f"{package}.{relative[:-3].replace('/', '.')}"


def _fits(root: Path, source: _Source) -> bool:
    """Whether `source` can be staged under `root` beside what is there: its module file is not
    there yet, and any declarations file of the same name beside it has the same bytes."""
    python_file = root.joinpath(*source.module.split(".")).with_suffix(".py")
    return not python_file.exists() and all(
        not python_file.with_name(name).exists() or python_file.with_name(name).read_bytes() == data
        for name, data in source.declarations)


def _staged(root: Path, source: _Source) -> Path:
    """`source` written under `root` at its package path (a/b/c.py for a.b.c, each folder a package
    with its declarations beside it; see _fits): Cython takes the module's full name from that path,
    looks for its declarations there and names the file so (relative to `root`) in tracebacks.
    Returns the .py file."""
    python_file = root.joinpath(*source.module.split(".")).with_suffix(".py")
    python_file.parent.mkdir(parents=True, exist_ok=True)
    for package in python_file.relative_to(root).parents:
        if package != Path("."):
            (root / package / "__init__.py").touch()
    python_file.write_bytes(source.text)
    for name, data in source.declarations:
        python_file.with_name(name).write_bytes(data)
    return python_file


def _cython(root: Path, python_files: list[Path], what: str) -> None:
    """Cython's C of each of `python_files` (staged by _staged under `root`) beside it, in one
    process: Cython's start-up and the loading of its utility code, most of a small module's
    time, are paid once (about a second each, against 0.3 to 0.8 s of the module's own)."""
    native.run_build_step([sys.executable, "-m", "cython", "-3", *(f"-X{d}" for d in CYTHON_DIRECTIVES),
                           *(str(f.relative_to(root)) for f in python_files)], what, cwd=root)


def _compiled_from_c(source: _Source, c_file: Path) -> Path:
    """The extension module of `source` compiled from its C `c_file` into the user's cache (or
    found there, built by another process meanwhile)."""
    def build(stage: Path) -> None:
        native.compile_library([c_file], stage / source.file_name, f"the kernel {source.module}",
                               includes=[native.python_headers()], cwd=stage)

    return native.built_once(CACHE_KIND, source.digest, (source.file_name,), build) / source.file_name


def compiled_module(module: str, source: Path) -> Path:
    """The extension module `module` (dotted name) compiled from `source`, from the user's cache or
    built into it now (native.built_once); KernelError if that cannot be done."""
    return compiled_modules({module: source})[module]


def _lanes(sources: list[_Source], count: int) -> list[list[_Source]]:
    """`sources` in `count` lanes of about equal size, each largest first (the longest C compiles
    start first: the shortest tail)."""
    lanes: list[list[_Source]] = [[] for _ in range(count)]
    for source in sorted(sources, key=lambda s: -len(s.text)):
        min(lanes, key=lambda lane: sum(len(s.text) for s in lane)).append(source)
    return [lane for lane in lanes if lane]


def compiled_modules(sources: dict[str, Path]) -> dict[str, Path]:
    """compiled_module for each dotted name -> source: those not in the user's cache yet generated
    by Cython in one process per lane (COMPILERS lanes), each lane's C then compiled in a pool of
    COMPILERS compilers as soon as its lane is done, largest first."""
    snapshots = {name: _snapshot(name, path) for name, path in sources.items()}
    try:
        found = {name: _cached_entry(s) for name, s in snapshots.items()}
        missing = [s for name, s in snapshots.items() if found[name] is None]
        if missing:
            found.update(_built(missing))
    except KernelError:
        raise
    except native.NativeBuildError as exc:  # the compiler's failure, or a cache refused
        raise KernelError(str(exc)) from None
    return {name: found[name] for name in sources}


def _built(missing: list[_Source]) -> dict[str, Path]:
    """The extension modules of `missing` built into the user's cache: Cython in one process per
    lane, then each lane's C files compiled in the pool of compilers as soon as its lane is done."""
    workers = max(1, min(COMPILERS, os.cpu_count() or 1))
    lanes = _lanes(missing, workers)
    with tempfile.TemporaryDirectory(dir=native.cache_folder(CACHE_KIND), prefix=".cython-") as work, \
            ThreadPoolExecutor(max_workers=workers) as compilers, \
            ThreadPoolExecutor(max_workers=len(lanes)) as generators:
        trees: list[tuple[Path, list[tuple[_Source, Path]]]] = []  # (root, [(source, staged .py)])
        for k, lane in enumerate(lanes):
            lane_trees: dict[Path, list[tuple[_Source, Path]]] = {}
            for source in lane:  # one tree per lane, unless two modules' declarations clash
                root = next((r for r in lane_trees if _fits(r, source)), Path(work) / f"{k}-{len(lane_trees)}")
                lane_trees.setdefault(root, []).append((source, _staged(root, source)))
            trees += lane_trees.items()

        def generate(root: Path, tree: list[tuple[_Source, Path]]) -> list:
            try:
                _cython(root, [python_file for _, python_file in tree], "the kernels")
            except native.NativeBuildError:  # which module failed: each alone, the first failing one says
                for source, python_file in tree:
                    _cython(root, [python_file], f"the kernel {source.module}")
            return [(s.module, compilers.submit(_compiled_from_c, s, f.with_suffix(".c"))) for s, f in tree]

        generating = [generators.submit(generate, root, tree) for root, tree in trees]
        compiling = [pair for future in generating for pair in future.result()]
        return {module: future.result() for module, future in compiling}


def fmu_sources(package: str, folder: str, source_root: Path = FMUS_DIR) -> dict[str, Path]:
    """The kernel modules of FMU folder `folder` packaged as `package`: dotted name -> source."""
    return {_module_name(package, relative): source_root / relative for relative in KERNEL_MODULES.get(folder, ())}


def uncached(sources: dict[str, Path], choice: str | None = None) -> list[str]:
    """The modules of `sources` (dotted name -> source) a build would compile now: those not in the
    user's cache yet; none where the kernels are plain (or the cache refused)."""
    try:
        if resolve(choice)[0] == PLAIN:
            return []
        return [name for name, source in sources.items() if _cached(name, source) is None]
    except native.NativeBuildError:
        return []


def compile_ahead(sources: dict[str, Path], choice: str | None = None) -> str:
    """Compile the kernel modules `sources` (dotted name -> source) into the user's cache in one
    pool, so that the FMU builds that follow find them there; '' or why that was not done (the
    builds then take the path compile_fmu_package takes, and say so)."""
    kind, reason = resolve(choice)
    if kind == PLAIN or not sources:
        return reason
    try:
        compiled_modules(sources)
    except KernelError as exc:
        return str(exc).splitlines()[0]
    return ""


def compile_fmu_package(package_dir: Path, package: str, folder: str, choice: str | None = None) -> Kernels:
    """Compile the kernels of FMU folder `folder` inside its staged package `package_dir` (named
    `package`): each extension module lands beside its .py. Falls back to plain (unless compiled
    was asked for) when that cannot be done, with the reason."""
    kind, reason = resolve(choice)
    if kind == PLAIN:
        return Kernels(PLAIN, reason=reason)
    if not KERNEL_MODULES.get(folder):
        return Kernels(PLAIN, reason="it has no compiled kernel modules")
    sources = fmu_sources(package, folder, package_dir)
    try:
        built = compiled_modules(sources)  # all or nothing: no half-compiled FMU
    except KernelError as exc:
        if requested(choice) == COMPILED:
            raise
        return Kernels(PLAIN, reason=str(exc).splitlines()[0])
    for name, extension in built.items():  # the bytes checked against the cache's record
        sources[name].with_name(extension.name).write_bytes(native.verified_bytes(extension))
    return Kernels(COMPILED, tuple(sources))


# -- in-process ---------------------------------------------------------------------------------------
class _KernelFinder(importlib.abc.MetaPathFinder):
    """Finds the compiled modules in the cache, before the packages' .py files. A module of a group
    asked for (`_PENDING`) has its group compiled, or taken from the cache, when it is first imported."""

    def __init__(self):
        self.modules: dict[str, Path] = {}  # dotted name -> the verified extension module

    def find_spec(self, fullname, path=None, target=None):
        group = next((g for g, sources in _PENDING.items() if fullname in sources), None)
        if group is not None:
            _settle(group)
        location = self.modules.get(fullname)
        if location is None:
            return None
        loader = importlib.machinery.ExtensionFileLoader(fullname, str(location))
        return importlib.util.spec_from_file_location(fullname, location, loader=loader)


_FINDER = _KernelFinder()
_PENDING: dict[str, dict[str, Path]] = {}  # group -> its modules (dotted name -> source), not yet settled
_SETTLED: dict[str, Kernels] = {}  # group -> the path its modules took
KERNELS = "kernels"  # the group of fmus/'s own kernel modules (KERNEL_MODULES)
_PLAIN_REASON: str | None = None  # why every group is plain in this process (use_plain_in_process)


def _compiled_in_process(sources: dict[str, Path], choice: str | None) -> Kernels:
    """The modules `sources` (dotted name -> source) compiled (or taken from the user's cache) and
    found by the finder in this process; plain with the reason where that cannot be done (KernelError
    if compiled was asked for)."""
    kind, reason = resolve(choice)
    if kind == PLAIN:
        return Kernels(PLAIN, reason=reason)
    try:
        snapshots = {name: _snapshot(name, source) for name, source in sources.items()}
        missing = [s for s in snapshots.values() if _cached_entry(s) is None]
        if missing:  # a pause of half a minute on a 2-core machine deserves a word
            print(f"f16sim: compiling {len(missing)} kernel module{'s' if len(missing) > 1 else ''} "
                  f"for this process (once per source version; {ENVIRONMENT_VARIABLE}=plain skips this)",
                  file=sys.stderr)
            # The child compiles the bytes read here (staged copies, same digests), so that a source
            # edited meanwhile cannot make the entries looked up below differ from those it built.
            with tempfile.TemporaryDirectory(dir=native.cache_folder(CACHE_KIND), prefix=".sources-") as work:
                _compile_in_child({s.module: _staged(Path(work) / f"m{i}", s) for i, s in enumerate(missing)})
        modules = {}
        for name, snapshot in snapshots.items():
            modules[name] = _cached_entry(snapshot)
            if modules[name] is None:
                raise native.NativeBuildError(f"compiling the kernel {name} failed: it is not in the cache "
                                              f"after its build")
    except native.NativeBuildError as exc:  # a failing compiler; the cache refused since resolve()
        if requested(choice) == COMPILED:
            raise KernelError(str(exc)) from None
        return Kernels(PLAIN, reason=str(exc).splitlines()[0])
    already = [m for m in modules if m in sys.modules]
    if already:  # imported as plain Python before the finder could act: mixing would be confusing
        return Kernels(PLAIN, reason=f"{already[0]} was imported before the kernels were set up")
    _FINDER.modules.update(modules)
    return Kernels(COMPILED, tuple(modules))


def _compile_in_child(sources: dict[str, Path]) -> None:
    """compiled_modules(sources) in a child process, into the user's cache: this runs inside an
    import (the finder's), under Python's import lock, which the pool's threads would wait for.
    NativeBuildError with the child's message (its first line names the module) if it fails."""
    arguments = [f"{name}={source}" for name, source in sources.items()]
    done = subprocess.run([sys.executable, "-c", f"import {__name__} as k; k._compile_main()", *arguments],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise native.NativeBuildError(done.stderr.strip() or f"compiling the kernels failed: the compiling "
                                      f"process exited with {done.returncode}")


def _compile_main() -> None:
    """The child of _compile_in_child: compile the modules name=source of its arguments."""
    try:
        compiled_modules({name: Path(source) for name, _, source in (a.partition("=") for a in sys.argv[1:])})
    except native.NativeBuildError as exc:
        print(exc, file=sys.stderr)
        sys.exit(1)


def _settle(group: str, choice: str | None = None) -> Kernels:
    """The path of `group`: its modules compiled now (or taken from the cache) if not settled yet.
    A failure where compiled was asked for is said in one line and the group is plain (an import
    cannot stop with it; tests/test_kernels.py fails when compiled was asked for and not taken)."""
    if group in _SETTLED:
        return _SETTLED[group]
    sources = _PENDING.pop(group, {})
    try:
        _SETTLED[group] = _compiled_in_process(sources, choice)
    except KernelError as exc:
        print(f"f16sim: {exc}; the plain Python kernels are used", file=sys.stderr)
        _SETTLED[group] = Kernels(PLAIN, reason=str(exc).splitlines()[0])
    return _SETTLED[group]


def compile_in_process(group: str, sources: dict[str, Path]) -> None:
    """Ask for the modules `sources` (dotted name -> source file; Cython declarations beside it) to
    be compiled by the kernels' rules and found in front of their .py files in this process: all of
    `group` on the first import of one of them (so a process that never imports them never compiles
    them), plain Python where the kernels cannot be compiled. For fmus/'s kernels (f16sim.fmus
    asks, on import) and code of the suite outside fmus/ (the orchestrator's in-process step loop);
    must run before the modules are imported."""
    if _PLAIN_REASON is not None:  # use_plain_in_process: every group, also one asked for later
        _SETTLED.setdefault(group, Kernels(PLAIN, reason=_PLAIN_REASON))
    if group not in _SETTLED:
        _PENDING.setdefault(group, {}).update(sources)
    if _FINDER not in sys.meta_path:
        sys.meta_path.insert(0, _FINDER)


def use_in_process() -> None:
    """Ask for fmus/'s kernel modules (KERNEL_MODULES) to be compiled in this process on first
    import (`compile_in_process`; then taken from the user's cache, fmus/native.py). f16sim.fmus
    does it on import; idempotent."""
    parent = __name__.rpartition(".")[0]  # f16sim.fmus
    relatives = sorted({r for modules in KERNEL_MODULES.values() for r in modules})
    compile_in_process(KERNELS, {_module_name(parent, r): FMUS_DIR / r for r in relatives})


def use_plain_in_process(reason: str) -> Kernels:
    """The plain sources in this process for every group not settled yet (and every one asked for
    from now on), for `reason`: f16sim.fmus on a bad F16SIM_KERNELS; an FMI run, whose physics runs
    inside the FMUs (the cores are imported here only for their declarations), so that it
    compiles nothing it does not run (orchestrator/cli.py)."""
    global _PLAIN_REASON
    _PLAIN_REASON = reason
    for group in [KERNELS, *_PENDING]:
        if group not in _SETTLED:
            _PENDING.pop(group, None)
            _SETTLED[group] = Kernels(PLAIN, reason=reason)
    return _SETTLED[KERNELS]


def is_settled(group: str) -> bool:
    """Whether importing a module of `group` now would compile nothing: its path is settled (or it
    was never asked for)."""
    return group in _SETTLED or group not in _PENDING


def in_process() -> Kernels:
    """The kernels this process uses: fmus/'s kernel modules compiled now if they have not been
    (their first import does it otherwise), or why they are plain."""
    return _settle(KERNELS)
