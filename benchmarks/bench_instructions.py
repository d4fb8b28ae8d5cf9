"""Instructions per FMI step of the Airframe and Environment FMUs, counted by valgrind's callgrind:
a figure a shared, noisy machine repeats to well under a per cent, where wall-clock medians
scatter by 30 %.

    python benchmarks/bench_instructions.py [--fmu Airframe] [--fmu Environment] [--steps 1000]

Each FMU is built from the current sources, instantiated and initialised (the Environment with
moderate turbulence), then stepped as the master steps it, through the shared library's own
functions (fmi2SetReal of inputs that change every step, fmi2DoStep, fmi2GetReal of every Real
output), under callgrind. Only the stepping loop is counted (callgrind collects inside
functools.reduce, which runs it), so imports, the build and instantiation are not in the figure;
the ctypes calls from Python are. Needs valgrind (skipped with a message when missing).
"""
from __future__ import annotations

import argparse
import ctypes
import functools
import math
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

# name -> (parameters, inputs that change every step and their base values)
CASES = {
    "Environment": ({"turbulence_intensity": 2}, {"altitude": 3000.0, "airspeed": 200.0}),
    "Airframe": ({}, {"turbulence_u": 0.0, "turbulence_w": 0.0, "gust_q": 0.0, "density": 0.9,
                      "speed_of_sound": 330.0, "thrust": 20000.0, "elevator": -0.04}),
    # Sensors and Actuators (engineer B, issue 18): all six inputs set every step, two of them changing
    "Sensors": ({}, {"specific_force_z": -9.8, "angular_rate_y": 0.02, "specific_force_x": 1.0,
                     "specific_force_y": 0.1, "angular_rate_x": 0.01, "angular_rate_z": 0.0}),
    "Actuators": ({}, {"thrust_cmd": 20000.0, "elevator_cmd": -0.03, "aileron_cmd": 0.01,
                       "rudder_cmd": 0.0, "nozzle_yaw_cmd": 0.0, "nozzle_pitch_cmd": 0.0}),
}


def _stepping(fmu_path: str, name: str, steps: int) -> None:
    """Step the FMU `steps` times inside functools.reduce (the part callgrind counts)."""
    from f16sim.orchestrator.cosim.fmu_instance import FmuInstance

    parameters, inputs = CASES[name]
    fmu = FmuInstance(Path(fmu_path), instance_name=name)
    fmu.initialize(parameters=parameters, inputs={})
    slave, names = fmu.slave, list(inputs)
    outputs = [v.valueReference for v in fmu.variables.values()
               if v.causality == "output" and v.type == "Real"]
    in_refs = (ctypes.c_uint * len(names))(*fmu.value_references(*names))
    in_values = (ctypes.c_double * len(names))()
    out_refs = (ctypes.c_uint * len(outputs))(*outputs)
    out_values = (ctypes.c_double * len(outputs))()
    set_real, get_real, do_step = slave.dll.fmi2SetReal, slave.dll.fmi2GetReal, slave.dll.fmi2DoStep
    base = list(inputs.values())

    def step(time: float, k: int) -> float:
        values = list(base)  # a climb and a slowly changing second input, as in a coupled run
        values[0] += 0.01 * k
        values[1] += 1e-3 * math.sin(k / 400)
        in_values[:] = values
        set_real(slave.component, in_refs, len(names), in_values)
        do_step(slave.component, ctypes.c_double(time), ctypes.c_double(1e-3), 1)
        get_real(slave.component, out_refs, len(outputs), out_values)
        return time + 1e-3

    time = 0.0
    for k in range(20):  # warm (outside reduce: a first step's imports are not counted)
        time = step(time, k)
    functools.reduce(step, range(steps), 20e-3)


def _counted(fmu_path: Path, name: str, steps: int) -> int:
    with tempfile.TemporaryDirectory(prefix="bench_instructions_") as tmp:
        out = Path(tmp) / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        "--toggle-collect=functools_reduce", sys.executable, __file__, "--child",
                        str(fmu_path), name, str(steps)], check=True, capture_output=True)
        for line in out.read_text().splitlines():
            if line.startswith(("summary:", "totals:")):
                return int(line.split()[1])
    raise RuntimeError("callgrind wrote no instruction total")


def main() -> None:
    if len(sys.argv) == 5 and sys.argv[1] == "--child":
        _stepping(sys.argv[2], sys.argv[3], int(sys.argv[4]))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", action="append", choices=sorted(CASES),
                        help="the FMU to count (repeatable; default both)")
    parser.add_argument("--steps", type=int, default=1000, help="counted steps per FMU (>= 100)")
    args = parser.parse_args()
    if args.steps < 100:
        parser.error(f"--steps = {args.steps} is too few to count; at least 100")
    if shutil.which("valgrind") is None:
        print("valgrind is not installed: no instruction counts (e.g. apt-get install valgrind)")
        return
    from f16sim.fmus.build import build_fmu

    build_dir = tempfile.mkdtemp(prefix="bench_instructions_")
    for name in args.fmu or sorted(CASES):
        built = build_fmu(name, build_dir)
        total = _counted(built.path, name, args.steps) - _counted(built.path, name, 0)
        print(f"{name:>11}: {total / args.steps:9,.0f} instructions per FMI step "
              f"(set inputs, doStep, get all Real outputs; {built.kernels})")


if __name__ == "__main__":
    main()
