"""The native library inside the suite's FMUs: the f16sim export library, or pythonfmu's as fallback.

An FMU built with pythonfmu carries pythonfmu's prebuilt `libpythonfmu-export` as its binary. Its
0.7.0 release crashes at process exit in C hosts (a use-after-free in its library destructor,
Python finalised from a C++ static destructor after scipy's extension modules are gone), needs
`LD_PRELOAD` of libpython in every non-Python host, and answers every Python exception with
fmi2Fatal after freeing the instance's objects. This package holds the replacement, two small C
libraries compiled here at build time (README.md beside this file):

- `loader.c` -> `binaries/linux64/<model>.so`: no link to Python; finds the Python the FMU was
  built with (resources/f16sim_python.txt, or `$F16SIM_PYTHON`), loads its libpython if the host
  has none, then loads the bridge;
- `bridge.c` -> `binaries/linux64/f16sim_bridge.so`: the FMI 2.0 functions over the same Python
  class (a pythonfmu Fmi2Slave), with a sound interpreter lifetime and fmi2Error semantics.

Which library an FMU gets (`F16SIM_EXPORT_LIBRARY` or `build-fmus --export-library`):
  auto      the f16sim library where it can be compiled (Linux x86_64, a C compiler, a shared
            libpython), otherwise pythonfmu's, saying why;
  f16sim    the f16sim library, or an error;
  pythonfmu pythonfmu 0.7.0's prebuilt library (only this platform's binary is shipped), with the
            in-FMU exit fix of fmus/common/fmi_frame.py; C hosts then need libpython preloaded.
"""
from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCES = ("f16sim_bridge.h", "loader.c", "bridge.c")
BRIDGE_FILE = "f16sim_bridge.so"          # F16SIM_BRIDGE_FILE in f16sim_bridge.h
PYTHON_CONFIG = "f16sim_python.txt"       # read by loader.c, in the FMU's resources/
ENVIRONMENT_VARIABLE = "F16SIM_EXPORT_LIBRARY"
CHOICES = ("auto", "f16sim", "pythonfmu")
PLATFORM = "linux64"                      # the only platform the f16sim library is built for

F16SIM, PYTHONFMU = "f16sim", "pythonfmu"


class ExportLibraryError(RuntimeError):
    """The f16sim export library was asked for and cannot be built here."""


@dataclass(frozen=True)
class ExportLibrary:
    """What goes into binaries/: the f16sim pair (loader, bridge) or pythonfmu's binary."""
    kind: str                     # F16SIM or PYTHONFMU
    digest: str                   # of what decides the binary's content (sources, Python, kind)
    loader: Path | None = None
    bridge: Path | None = None
    fallback_reason: str = ""     # why pythonfmu's library was taken in "auto"

    def describe(self) -> str:
        if self.kind == F16SIM:
            return "f16sim export library (any host, no set-up)"
        why = f"; {self.fallback_reason}" if self.fallback_reason else ""
        return f"pythonfmu 0.7.0 export library (C hosts must preload libpython{why})"


def libpython() -> Path | None:
    """This interpreter's shared libpython, or None if it was built without one."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        return None
    name = sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")
    path = Path(sysconfig.get_config_var("LIBDIR") or "") / (name or "")
    return path if path.is_file() else None


def python_config_text() -> str:
    """resources/f16sim_python.txt: the Python an FMU runs in when the host has none."""
    return ("# The Python this FMU was built with (f16sim build-fmus). A host without Python of its own\n"
            "# gets this interpreter; set F16SIM_PYTHON to a python executable to use another one.\n"
            f"version = {sys.version_info.major}.{sys.version_info.minor}\n"
            f"executable = {sys.executable}\n"
            f"library = {libpython()}\n")


def _compiler() -> str | None:
    configured = (sysconfig.get_config_var("CC") or "").split()
    for candidate in ([configured[0]] if configured else []) + ["cc", "gcc", "clang"]:
        found = shutil.which(candidate)
        if found:
            return found
    return None


def _fmi_headers() -> Path:
    import fmpy  # ships the FMI 2.0 headers (fmi2Functions.h, ...) in its c-code folder
    return Path(fmpy.__file__).resolve().parent / "c-code"


def toolchain_problem() -> str:
    """Empty if a C extension for this Python can be compiled here (a C compiler and Python.h),
    else what is missing. Shared with the physics kernels (fmus/kernels.py)."""
    if _compiler() is None:
        return "no C compiler (cc, gcc or clang) found"
    if not (Path(sysconfig.get_paths()["include"]) / "Python.h").is_file():
        return "the Python headers (Python.h) are not installed"
    return ""


def _why_not_compiled() -> str:
    """Empty if the f16sim library can be compiled here, else the reason."""
    if sys.platform != "linux" or platform.machine() not in ("x86_64", "AMD64"):
        return f"the f16sim library is built for linux64 only, this is {sys.platform} {platform.machine()}"
    if libpython() is None:
        return "this Python has no shared libpython (built without --enable-shared)"
    return toolchain_problem()


def _digest(compiler: str) -> str:
    h = hashlib.sha256()
    for name in SOURCES:
        h.update((HERE / name).read_bytes())
    h.update(f"{compiler}\n{sys.version}\n{sys.executable}\n{libpython()}\n".encode())
    return h.hexdigest()[:16]


def _compile(cache: Path, compiler: str, digest: str) -> tuple[Path, Path]:
    """Compile loader and bridge into cache/<digest>/ (once; concurrent builders race safely)."""
    target = cache / digest
    loader, bridge = target / "loader.so", target / BRIDGE_FILE
    if loader.is_file() and bridge.is_file():
        return loader, bridge
    cache.mkdir(parents=True, exist_ok=True)
    common = ["-std=c11", "-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall",
              "-Wno-format-truncation", f"-I{HERE}", f"-I{_fmi_headers()}"]
    with tempfile.TemporaryDirectory(dir=cache, prefix=".compile-") as tmp:
        stage = Path(tmp) / "out"
        stage.mkdir()
        commands = [
            [compiler, *common, str(HERE / "loader.c"), "-o", str(stage / "loader.so"), "-ldl"],
            # No -lpython: the bridge takes the Python C API from the process (the host's
            # interpreter, or the libpython the loader loaded with RTLD_GLOBAL).
            [compiler, *common, f"-I{sysconfig.get_paths()['include']}", str(HERE / "bridge.c"),
             "-o", str(stage / BRIDGE_FILE)],
        ]
        for command in commands:
            done = subprocess.run(command, capture_output=True, text=True)
            if done.returncode != 0:
                raise ExportLibraryError(f"compiling the f16sim export library failed:\n"
                                         f"{' '.join(command)}\n{done.stderr.strip()}")
        try:
            os.replace(stage, target)
        except OSError:
            if not (loader.is_file() and bridge.is_file()):  # another builder won the race
                raise
    return loader, bridge


def _default_cache() -> Path:
    """Compiled libraries, shared by every build of this user (keyed by digest, so never stale)."""
    return Path(tempfile.gettempdir()) / f"f16sim-export-{os.getuid()}"


def export_library(requested: str | None = None, cache: Path | None = None) -> ExportLibrary:
    """The export library for this build: `requested` (or $F16SIM_EXPORT_LIBRARY, or "auto")."""
    choice = (requested or os.environ.get(ENVIRONMENT_VARIABLE) or "auto").strip().lower()
    if choice not in CHOICES:
        raise ExportLibraryError(f"{ENVIRONMENT_VARIABLE} / --export-library = {choice!r}: "
                                 f"allowed are {', '.join(CHOICES)}")
    from importlib.metadata import version
    stock = ExportLibrary(PYTHONFMU, f"pythonfmu-{version('pythonfmu')}-{sys.platform}")
    if choice == PYTHONFMU:
        return stock
    reason = _why_not_compiled()
    if not reason:
        compiler = _compiler()
        digest = _digest(compiler)
        try:
            loader, bridge = _compile(Path(cache) if cache else _default_cache(), compiler, digest)
            return ExportLibrary(F16SIM, f"f16sim-{digest}", loader, bridge)
        except ExportLibraryError as exc:
            if choice == F16SIM:
                raise
            reason = str(exc).splitlines()[0]
    if choice == F16SIM:
        raise ExportLibraryError(f"the f16sim export library cannot be built here: {reason}")
    return ExportLibrary(PYTHONFMU, stock.digest, fallback_reason=reason)
