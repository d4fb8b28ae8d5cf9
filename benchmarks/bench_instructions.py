"""Instructions per step, counted by valgrind's callgrind: figures a shared, noisy machine repeats to
well under a per cent, where wall-clock medians scatter by 30 %.

    python benchmarks/bench_instructions.py [--fmu Airframe ...] [--in-process] [--steps 1000]
    python benchmarks/bench_instructions.py --system [--steps 1000]

Per FMU (default: every FMU of CASES), each built from the current sources, instantiated and
initialised (the Environment with moderate turbulence), then stepped as the master steps it:
- through FMI: the shared library's own functions, fmi2SetReal of inputs that change every step,
  fmi2DoStep, fmi2GetReal of every Real output, the ctypes calls from Python included;
- `--in-process`: the facade as the in-process master steps it (master.InProcessComponent bound
  to a bus of its inputs and every Real output, one call of in_process_stepping.step_all: the
  inputs copied in, do_step, every Real output copied onto the bus).
Only the stepping loop is counted (callgrind collects inside functools.reduce, which runs it; 20
warm-up steps with a first step's imports run before), not imports, the build or instantiation.

`--system`: a whole co-simulation step of the document scenario in moderate turbulence with the
sensors on (benchmarks/bench_cosim.py's case), through FMI and in-process, each by the master's
step path of that mode (the C stepper through FMI where it can be had; the lines say which).
Counted over the whole process, as the difference of a run of 200 + `--steps` steps and one of
200 steps, so that start-up cancels.

OpenBLAS runs on one thread in every counted process: its waiting threads otherwise add a count
that differs from run to run (a solve at an FMU's first step wakes them). Needs valgrind (skipped
with a message when missing).
"""
from __future__ import annotations

import argparse
import ctypes
import functools
import math
import os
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
    # all six inputs set every step, two of them changing
    "Sensors": ({}, {"specific_force_z": -9.8, "angular_rate_y": 0.02, "specific_force_x": 1.0,
                     "specific_force_y": 0.1, "angular_rate_x": 0.01, "angular_rate_z": 0.0}),
    "Actuators": ({}, {"thrust_cmd": 20000.0, "elevator_cmd": -0.03, "aileron_cmd": 0.01,
                       "rudder_cmd": 0.0, "nozzle_yaw_cmd": 0.0, "nozzle_pitch_cmd": 0.0}),
}
# --system: (label, master mode)
SYSTEM_RUNS = (("through FMI", "fmi"), ("in-process", "monolithic"))
SYSTEM_BASE_STEPS = 200


def _input_values(base: list[float], k: int) -> list[float]:
    """The inputs of step k: a climb and a slowly changing second input, as in a coupled run."""
    values = list(base)
    values[0] += 0.01 * k
    values[1] += 1e-3 * math.sin(k / 400)
    return values


def _counted_loop(step, steps: int) -> None:
    """20 warm-up steps (a first step's imports), then `steps` inside functools.reduce."""
    time = 0.0
    for k in range(20):
        time = step(time, k)
    functools.reduce(step, range(steps), time)


def _fmi_stepping(fmu_path: str, name: str, steps: int) -> None:
    from f16sim.orchestrator.cosim.fmu_instance import FmuInstance

    parameters, inputs = CASES[name]
    fmu = FmuInstance(Path(fmu_path), instance_name=name)
    fmu.initialize(parameters=parameters, inputs={})
    slave, names, base = fmu.slave, list(inputs), list(inputs.values())
    outputs = [v.valueReference for v in fmu.variables.values()
               if v.causality == "output" and v.type == "Real"]
    in_refs = (ctypes.c_uint * len(names))(*fmu.value_references(*names))
    in_values = (ctypes.c_double * len(names))()
    out_refs = (ctypes.c_uint * len(outputs))(*outputs)
    out_values = (ctypes.c_double * len(outputs))()
    set_real, get_real, do_step = slave.dll.fmi2SetReal, slave.dll.fmi2GetReal, slave.dll.fmi2DoStep

    def step(time: float, k: int) -> float:
        in_values[:] = _input_values(base, k)
        set_real(slave.component, in_refs, len(names), in_values)
        do_step(slave.component, ctypes.c_double(time), ctypes.c_double(1e-3), 1)
        get_real(slave.component, out_refs, len(outputs), out_values)
        return time + 1e-3

    _counted_loop(step, steps)


def _in_process_stepping(name: str, steps: int) -> None:
    import numpy as np

    from f16sim.orchestrator.cosim.component import Wiring
    from f16sim.orchestrator.cosim import in_process_stepping
    from f16sim.orchestrator.cosim.master import InProcessComponent, step_all

    parameters, inputs = CASES[name]
    component = InProcessComponent(name, name)
    component.initialize(parameters, {}, 0.0)
    names, base, outputs = tuple(inputs), list(inputs.values()), tuple(component.real_outputs())
    # The bus of the master's in-process runs: the inputs, then every output; bound as it binds.
    size = len(names) + len(outputs)
    bus = [0.0] * size if component.bus_kind == "list" else np.zeros(size)
    component.bind(Wiring(inputs=names, sources=np.arange(len(names), dtype=np.intp), live=(),
                          live_first=len(names), recorded=outputs, record_first=0, outputs=outputs), bus)
    entries, first, view = (component.entry,), len(names), in_process_stepping.block_view(bus)

    def step(time: float, k: int) -> float:
        bus[:first] = _input_values(base, k)
        if step_all(entries, view, view, time, 1e-3, True) >= 0:
            raise RuntimeError(f"{name}: the step at t = {time:g} s failed")
        return time + 1e-3

    _counted_loop(step, steps)


def _system_run(mode: str, steps: int) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from bench_cosim import document_with_turbulence, fly

    from f16sim.fmus.build import build_fmu

    sc = document_with_turbulence(steps * 1e-3)
    paths = {} if mode == "monolithic" else {
        m: build_fmu(m, os.environ["BENCH_BUILD_DIR"]).path for m in sorted(set(sc.system.components.values()))}
    result = fly(sc, paths, mode)
    if result.stop_reason != "completed":
        raise RuntimeError(result.stop_reason)


def _counted(child: list[str], loop_only: bool) -> int:
    """Callgrind's instruction total of this script run as `--child *child`."""
    with tempfile.TemporaryDirectory(prefix="bench_instructions_") as tmp:
        out = Path(tmp) / "callgrind.out"
        subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}",
                        *(["--toggle-collect=functools_reduce"] if loop_only else []),
                        sys.executable, __file__, "--child", *child],
                       check=True, capture_output=True, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
        for line in out.read_text().splitlines():
            if line.startswith(("summary:", "totals:")):
                return int(line.split()[1])
    raise RuntimeError("callgrind wrote no instruction total")


def _child(args: list[str]) -> None:
    kind, *rest = args
    if kind == "fmi":
        _fmi_stepping(rest[0], rest[1], int(rest[2]))
    elif kind == "in-process":
        _in_process_stepping(rest[0], int(rest[1]))
    else:
        _system_run(rest[0], int(rest[1]))


def main() -> None:
    if len(sys.argv) > 2 and sys.argv[1] == "--child":
        _child(sys.argv[2:])
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu", action="append", choices=sorted(CASES),
                        help="the FMU to count (repeatable; default all)")
    parser.add_argument("--in-process", action="store_true", help="the facades in-process, not through FMI")
    parser.add_argument("--system", action="store_true", help="a whole co-simulation step, through FMI and in-process")
    parser.add_argument("--steps", type=int, default=1000, help="counted steps (>= 100)")
    args = parser.parse_args()
    if args.steps < 100:
        parser.error(f"--steps = {args.steps} is too few to count; at least 100")
    if args.system and (args.fmu or args.in_process):
        parser.error("--system counts the whole system: without --fmu and --in-process")
    if shutil.which("valgrind") is None:
        print("valgrind is not installed: no instruction counts (e.g. apt-get install valgrind)")
        return
    from f16sim.fmus import kernels
    from f16sim.fmus.build import build_fmu

    build_dir = tempfile.mkdtemp(prefix="bench_instructions_")
    os.environ["BENCH_BUILD_DIR"] = build_dir
    if args.system:
        for model in sorted(CASES):  # built before counting: both counted runs find them built
            build_fmu(model, build_dir)
        from f16sim.orchestrator.cosim import master, stepping

        # The path each counted run takes, as this process decides it with the same environment.
        step_paths = {"fmi": stepping.library()[0].describe(), "monolithic": master.IN_PROCESS_STEPPING}
        for label, mode in SYSTEM_RUNS:
            long = _counted(["system", mode, str(SYSTEM_BASE_STEPS + args.steps)], False)
            total = long - _counted(["system", mode, str(SYSTEM_BASE_STEPS)], False)
            print(f"{label:>11}: {total / args.steps:9,.0f} instructions per co-simulation step "
                  f"({step_paths[mode]}; document scenario, moderate turbulence; "
                  f"{kernels.in_process().describe()})")
        return
    for name in args.fmu or sorted(CASES):
        if args.in_process:
            total = _counted(["in-process", name, str(args.steps)], True) - _counted(["in-process", name, "0"], True)
            where = f"in-process step (set inputs, do_step, read all Real outputs; {kernels.in_process().describe()})"
        else:
            built = build_fmu(name, build_dir)
            total = (_counted(["fmi", str(built.path), name, str(args.steps)], True)
                     - _counted(["fmi", str(built.path), name, "0"], True))
            where = f"FMI step (set inputs, doStep, get all Real outputs; {built.kernels})"
        print(f"{name:>11}: {total / args.steps:9,.0f} instructions per {where}")


if __name__ == "__main__":
    main()
