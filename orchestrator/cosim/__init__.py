"""How a system is flown: the system description, FMU instances by name, the fixed-step master.

The in-process master's step loop (in_process_stepping.py, fly_block.py, with their Cython declarations) is
compiled by the physics kernels' rules where they are compiled (fmus/kernels.py,
`compile_in_process`: on its first import; plain Python otherwise). This package asks for it as
it is imported, before any of its modules can import the loop; COMPILED_MODULES names it.
"""
from pathlib import Path as _Path

from ...fmus import kernels as _kernels

COMPILED_MODULES = ("in_process_stepping", "fly_block")  # modules of this package compiled in-process
_kernels.compile_in_process(
    __name__, {f"{__name__}.{module}": _Path(__file__).with_name(f"{module}.py") for module in COMPILED_MODULES})
