"""What a run record says about the software and the machine that produced it (run.json,
campaign.json): reproducing a result starts from these."""
from __future__ import annotations

import platform
from importlib.metadata import PackageNotFoundError, version

# The packages every run depends on; a record names their versions and Python's.
PACKAGES = ("f16sim", "pythonfmu", "fmpy", "numpy", "scipy")


def versions(*extra: str) -> dict[str, str]:
    """Package -> installed version for PACKAGES and `extra` ("not installed" for one that is
    not), then "python"."""
    out = {}
    for package in PACKAGES + extra:
        try:
            out[package] = version(package)
        except PackageNotFoundError:
            out[package] = "not installed"
    out["python"] = platform.python_version()
    return out


def machine() -> str:
    """"<architecture> <system>, <host name>", e.g. "x86_64 Linux, build-3"."""
    return f"{platform.machine()} {platform.system()}, {platform.node()}"
