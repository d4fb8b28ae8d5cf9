"""JSBSim's F-16, the benchmarks' yardstick: its bundled C++ `f16` model trimmed at 10 000 ft and
200 m/s, MIL-SPEC Dryden turbulence on (moderate), stepped at the suite's step.

    from jsbsim_reference import jsbsim_flight        # in-process: a timer of the stepping loop
    python benchmarks/jsbsim_reference.py STEP DURATION   # one whole flight in this process; prints the loop's wall s

JSBSim comes with pip install 'f16sim[bench]'; jsbsim_flight returns None without it.
"""
from __future__ import annotations

import sys
import time

FT = 0.3048  # m
KNOT = 1852.0 / 3600.0  # m/s
INITIAL_CONDITION = {"ic/h-sl-ft": 10000.0, "ic/vt-fps": 200.0 / FT, "ic/alpha-rad": 0.05,
                     "ic/theta-rad": 0.05}
THROTTLE = 0.6  # the trim's starting guess
TURBULENCE = {"atmosphere/turb-type": 3,  # MIL-SPEC Dryden
              "atmosphere/turbulence/milspec/windspeed_at_20ft_fps": 30.0 * KNOT / FT,
              "atmosphere/turbulence/milspec/severity": 4}  # probability of exceedance 1e-3: moderate


def trimmed_f16(jsbsim, step: float):
    """A JSBSim FGFDMExec of the `f16` at `step` s, trimmed at INITIAL_CONDITION (JSBSim raises if
    the trim fails), turbulence on."""
    jsbsim.FGJSBBase().debug_lvl = 0  # no start-up banner
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    fdm.load_model("f16")
    fdm.set_dt(step)
    for name, value in INITIAL_CONDITION.items():
        fdm[name] = value
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    fdm["fcs/throttle-cmd-norm"] = THROTTLE
    fdm["simulation/do_simple_trim"] = 1
    for name, value in TURBULENCE.items():
        fdm[name] = value
    return fdm


def jsbsim_flight(duration: float, step: float):
    """A function timing one JSBSim F-16 run of `duration` s at `step` s (wall seconds of the
    stepping loop; the CPU time of each run's loop is appended to its `cpu_times`), or None when
    jsbsim is not installed."""
    try:
        import jsbsim
    except ImportError:
        return None

    def run() -> float:
        fdm = trimmed_f16(jsbsim, step)
        steps = round(duration / step)
        start, cpu = time.perf_counter(), time.thread_time()
        for _ in range(steps):
            fdm.run()
        run.cpu_times.append(time.thread_time() - cpu)  # the loop's CPU time, for CPU comparisons
        return time.perf_counter() - start

    run.cpu_times = []
    return run


if __name__ == "__main__":
    # One whole flight (start-up, model load, trim, flight) for a child process to time; the last
    # line printed is the stepping loop's wall time in s.
    print(jsbsim_flight(float(sys.argv[2]), float(sys.argv[1]))())
