"""Instructions per in-process step of an FMU's facade, counted by valgrind's callgrind: the
in-process counterpart of bench_instructions.py (same FMUs, parameters and inputs), without the
FMI binary and ctypes.

    python benchmarks/bench_facade_instructions.py [--fmu Sensors] [--fmu Actuators] [--steps 1000]

Each facade is instantiated and initialised as the orchestrator's in-process mode does
(master.InProcessComponent), then stepped as its advance() steps it: the inputs written into the
facade's attributes, do_step, every Real output read back. Only the stepping loop is counted
(callgrind collects inside functools.reduce; the 20 warm-up steps, with a first step's imports,
run before it). Needs valgrind (skipped with a message when missing).
"""
from __future__ import annotations

import argparse
import functools
import math
import shutil
import subprocess
import sys
import tempfile
from operator import attrgetter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_instructions import CASES  # noqa: E402  the same parameters and inputs as through FMI


def _stepping(name: str, steps: int) -> None:
    """Step the facade `steps` times inside functools.reduce (the part callgrind counts)."""
    from f16sim.orchestrator.cosim.master import InProcessComponent

    parameters, inputs = CASES[name]
    component = InProcessComponent(name, name)
    component.initialize(parameters, {}, 0.0)
    slave = component.slave
    attributes, names, base = vars(slave), list(inputs), list(inputs.values())
    read_outputs, do_step = attrgetter(*component.real_outputs()), slave.do_step

    def step(time: float, k: int) -> float:
        values = list(base)  # a climb and a slowly changing second input, as bench_instructions
        values[0] += 0.01 * k
        values[1] += 1e-3 * math.sin(k / 400)
        attributes.update(zip(names, values))
        if not do_step(time, 1e-3):
            raise RuntimeError(f"{name}: the step at t = {time:g} s failed")
        read_outputs(slave)
        return time + 1e-3

    time = 0.0
    for k in range(20):  # warm, not counted
        time = step(time, k)
    functools.reduce(step, range(steps), time)


def _counted(name: str, steps: int) -> int:
    with tempfile.TemporaryDirectory(prefix="bench_facade_instructions_") as tmp:
        out = Path(tmp) / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        "--toggle-collect=functools_reduce", sys.executable, __file__, "--child",
                        name, str(steps)], check=True, capture_output=True)
        for line in out.read_text().splitlines():
            if line.startswith(("summary:", "totals:")):
                return int(line.split()[1])
    raise RuntimeError("callgrind wrote no instruction total")


def main() -> None:
    if len(sys.argv) == 4 and sys.argv[1] == "--child":
        _stepping(sys.argv[2], int(sys.argv[3]))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", action="append", choices=sorted(CASES),
                        help="the FMU to count (repeatable; default all)")
    parser.add_argument("--steps", type=int, default=1000, help="counted steps per FMU (>= 100)")
    args = parser.parse_args()
    if args.steps < 100:
        parser.error(f"--steps = {args.steps} is too few to count; at least 100")
    if shutil.which("valgrind") is None:
        print("valgrind is not installed: no instruction counts (e.g. apt-get install valgrind)")
        return
    from f16sim.fmus import kernels

    for name in args.fmu or sorted(CASES):
        total = _counted(name, args.steps) - _counted(name, 0)
        print(f"{name:>11}: {total / args.steps:9,.0f} instructions per in-process step "
              f"(set inputs, do_step, read all Real outputs; {kernels.in_process().describe()})")


if __name__ == "__main__":
    main()
