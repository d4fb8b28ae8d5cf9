"""The compilers considered for the physics kernels, side by side on the Airframe kernel (issue 18).

    python benchmarks/bench_kernel_candidates.py [--steps 5000] [--repeats 5]

One RK4 step of the document's airframe at 1 ms plus all its outputs, as the FMU computes them, with
light time-varying turbulence, timed on:

- plain Python: the sources as they are (F16SIM_KERNELS=plain);
- Cython: the same sources compiled by fmus/kernels.py (what the suite uses);
- mypyc: the same sources compiled by mypyc into a temporary folder (needs mypy installed);
- numba: the derivative and RK4 step ported to @njit functions on float arrays (numba cannot
  compile the model's class or its aerodynamics closure as they are, so this is a port written for
  the measurement only; needs numba installed). Its JIT warm-up is timed in a fresh process with an
  empty cache, as every FMU instance would pay it (pythonfmu extracts each instance into a new
  temporary folder, and numba's on-disk cache is keyed by the source file's path).

Each candidate runs in its own interpreter, in turn within every repeat (medians reported); the
final state is printed as float hex so that identical numbers are visible.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

COMMON = textwrap.dedent('''
    import json, math, sys, time
    H = 1e-3
    def inputs_for(names, base, k):
        values = list(base)
        values[names.index("turbulence_w")] = 2.0 * math.sin(0.013 * k)
        return values
''')

# The suite's model (plain, Cython or mypyc build of the same source): step and outputs.
MODEL = COMMON + textwrap.dedent('''
    start = time.perf_counter()
    core = __import__(sys.argv[1], fromlist=["AirframeModel"])
    imported = time.perf_counter() - start
    commands = core.document_scenario_commands(1.225)
    base = [commands.get(n, d) for n, d in zip(core.INPUT_NAMES, core.DEFAULT_INPUTS)]
    model = core.AirframeModel(inputs=inputs_for(core.INPUT_NAMES, base, 0))
    steps = int(sys.argv[2])
    start = time.perf_counter()
    for k in range(steps):
        model.step(inputs_for(core.INPUT_NAMES, base, k), H)
        model.output_values()
    print(json.dumps({"seconds": time.perf_counter() - start, "start_up": imported,
                      "state": [float(x).hex() for x in model.state], "file": core.__file__}))
''')

# The numba port: the same equations as fmus/airframe/core.py and aircraft.py for the document's
# data set (linear aerodynamics, thrust = the thrust input), on float arrays.
NUMBA = COMMON + textwrap.dedent('''
    start = time.perf_counter()
    import numpy as np
    from numba import njit
    from f16sim.fmus.airframe.aircraft_data import F16_DOCUMENT as ac
    from f16sim.fmus.airframe.core import AirframeModel, DEFAULT_INPUTS, INPUT_NAMES, document_scenario_commands

    @njit(cache=True)
    def derivative(x, held, k):
        u, v, w, p, q, r, q0, q1, q2, q3 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7], x[8], x[9]
        da, de, dr, thrust = held[0], held[1], held[2], held[3]
        ex, ey, ez, emx, emy, emz = held[5], held[6], held[7], held[8], held[9], held[10]
        tu, tv, tw, pg, qg, rg, wn, we, wd, rho = held[11], held[12], held[13], held[14], held[15], held[16], held[17], held[18], held[19], held[20]
        m, ixx, iyy, izz, ixz, i11, i22, i13, i33, g = k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8], k[9]
        s, b, c = k[10], k[11], k[12]
        a0, a1, a2, a3 = q0 * q0, q1 * q1, q2 * q2, q3 * q3
        c11, c12, c13 = a0 + a1 - a2 - a3, 2.0 * (q1 * q2 + q0 * q3), 2.0 * (q1 * q3 - q0 * q2)
        c21, c22, c23 = 2.0 * (q1 * q2 - q0 * q3), a0 - a1 + a2 - a3, 2.0 * (q2 * q3 + q0 * q1)
        c31, c32, c33 = 2.0 * (q1 * q3 + q0 * q2), 2.0 * (q2 * q3 - q0 * q1), a0 - a1 - a2 + a3
        u_r = u - (tu + c11 * wn + c12 * we + c13 * wd)
        v_r = v - (tv + c21 * wn + c22 * we + c23 * wd)
        w_r = w - (tw + c31 * wn + c32 * we + c33 * wd)
        vxz = math.sqrt(u_r * u_r + w_r * w_r)
        speed = math.sqrt(vxz * vxz + v_r * v_r)
        ca, sa = (u_r / vxz, w_r / vxz) if vxz > 0.0 else (1.0, 0.0)
        if speed > 0.0:
            cb, sb = vxz / speed, v_r / speed
            beta = math.asin(max(-1.0, min(1.0, sb)))
        else:
            cb, sb, beta = 1.0, 0.0, 0.0
        alpha = math.atan2(w_r, u_r)
        p_r, q_r, r_r = p - pg, q - qg, r - rg
        qs = 0.5 * rho * speed * speed * s
        rate = 0.25 * rho * speed * s
        lift = qs * (k[13] + k[14] * alpha + k[15] * de) + rate * c * k[16] * q_r
        drag = qs * (k[17] + k[18] * alpha * alpha + k[19] * abs(de))
        side = qs * (k[20] * beta + k[21] * da + k[22] * dr) + rate * b * (k[23] * p_r + k[24] * r_r)
        roll = qs * b * (k[25] * beta + k[26] * da + k[27] * dr) + rate * b * b * (k[28] * p_r + k[29] * r_r)
        pitch = qs * c * (k[30] + k[31] * alpha + k[32] * de) + rate * c * c * k[33] * q_r
        yaw = qs * b * (k[34] * beta + k[35] * da + k[36] * dr) + rate * b * b * (k[37] * p_r + k[38] * r_r)
        fx = -drag * ca * cb - side * ca * sb + lift * sa
        fy = -drag * sb + side * cb
        fz = -drag * sa * cb - side * sa * sb - lift * ca
        tx, ty, tz, mtx, mty, mtz = thrust * ex, thrust * ey, thrust * ez, thrust * emx, thrust * emy, thrust * emz
        d = np.empty(13)
        d[0] = (fx + tx) / m + g * c13 - (q * w - r * v)
        d[1] = (fy + ty) / m + g * c23 - (r * u - p * w)
        d[2] = (fz + tz) / m + g * c33 - (p * v - q * u)
        hx, hy, hz = ixx * p - ixz * r, iyy * q, izz * r - ixz * p
        mx = roll + mtx - (q * hz - r * hy)
        my = pitch + mty - (r * hx - p * hz)
        mz = yaw + mtz - (p * hy - q * hx)
        d[3], d[4], d[5] = i11 * mx + i13 * mz, i22 * my, i13 * mx + i33 * mz
        d[6], d[7] = 0.5 * (-q1 * p - q2 * q - q3 * r), 0.5 * (q0 * p + q2 * r - q3 * q)
        d[8], d[9] = 0.5 * (q0 * q - q1 * r + q3 * p), 0.5 * (q0 * r + q1 * q - q2 * p)
        d[10] = c11 * u + c21 * v + c31 * w
        d[11] = c12 * u + c22 * v + c32 * w
        d[12] = c13 * u + c23 * v + c33 * w
        return d

    @njit(cache=True)
    def rk4(x, held, k, dt):
        k1 = derivative(x, held, k)
        k2 = derivative(x + 0.5 * dt * k1, held, k)
        k3 = derivative(x + 0.5 * dt * k2, held, k)
        k4 = derivative(x + dt * k3, held, k)
        new = x + dt / 6.0 * (k1 + 2.0 * (k2 + k3) + k4)
        new[6:10] /= math.sqrt(new[6] ** 2 + new[7] ** 2 + new[8] ** 2 + new[9] ** 2)
        return new

    commands = document_scenario_commands(1.225)
    base = [commands.get(n, d) for n, d in zip(INPUT_NAMES, DEFAULT_INPUTS)]
    model = AirframeModel(inputs=inputs_for(INPUT_NAMES, base, 0))  # for set_inputs and outputs
    names = ("CL0 CL_alpha CL_de CL_q CD0 CD_alpha2 CD_de CY_beta CY_da CY_dr CY_p CY_r Cl_beta Cl_da "
             "Cl_dr Cl_p Cl_r Cm0 Cm_alpha Cm_de Cm_q Cn_beta Cn_da Cn_dr Cn_p Cn_r").split()
    constants = np.array([*model._mass_data, ac.wing_area, ac.wing_span, ac.mean_chord,
                          *(getattr(ac, n) for n in names)])
    x = np.array(model.state)
    rk4(x, np.array(model._held, dtype=float), constants, H)  # the JIT warm-up (or the cache load)
    start_up = time.perf_counter() - start
    steps = int(sys.argv[2])
    start = time.perf_counter()
    for k in range(steps):
        model.set_inputs(inputs_for(INPUT_NAMES, base, k))
        x = rk4(x, np.array(model._held, dtype=float), constants, H)
        model.state = x.tolist()
        model.output_values()
    print(json.dumps({"seconds": time.perf_counter() - start, "start_up": start_up,
                      "state": [float(v).hex() for v in x], "file": "numba port"}))
''')


def mypyc_build(folder: Path) -> str | None:
    """Compile a copy of the airframe's modules with mypyc into `folder`; the module name, or None."""
    if shutil.which("mypyc") is None:
        return None
    package = folder / "mypyc_f16"
    package.mkdir()
    (package / "__init__.py").write_text("")
    for sub in ("common", "airframe"):
        shutil.copytree(ROOT / "fmus" / sub, package / sub, ignore=shutil.ignore_patterns("__pycache__"))
    sources = [f"mypyc_f16/{m}" for m in ("airframe/core.py", "airframe/aircraft.py",
                                          "airframe/aircraft_data.py", "common/errors.py")]
    done = subprocess.run(["mypyc", *sources], cwd=folder, capture_output=True, text=True)
    if done.returncode != 0:
        print(f"mypyc failed:\n{done.stdout[-2000:]}{done.stderr[-2000:]}")
        return None
    return "mypyc_f16.airframe.core"


def run(script: str, module: str, steps: int, env: dict, cwd: Path) -> dict:
    path = cwd / f"candidate_{abs(hash(script))}.py"  # a file: numba caches only functions in files
    path.write_text(script)
    done = subprocess.run([sys.executable, str(path), module, str(steps)], capture_output=True,
                          text=True, env=env, cwd=cwd)
    if done.returncode != 0:
        raise SystemExit(f"{module}: {done.stderr[-3000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    folder = Path(tempfile.mkdtemp(prefix="kernel_candidates_"))
    base_env = dict(os.environ, PYTHONPATH=str(folder))
    candidates = {
        "plain Python": (MODEL, "f16sim.fmus.airframe.core", dict(base_env, F16SIM_KERNELS="plain")),
        "Cython (suite)": (MODEL, "f16sim.fmus.airframe.core", dict(base_env, F16SIM_KERNELS="compiled")),
    }
    module = mypyc_build(folder)
    if module:
        candidates["mypyc"] = (MODEL, module, dict(base_env, F16SIM_KERNELS="plain"))
    else:
        print("mypyc: not installed or failed, skipped")
    try:
        import numba  # noqa: F401
        candidates["numba port"] = (NUMBA, "numba", dict(base_env, F16SIM_KERNELS="plain"))
    except ImportError:
        print("numba: not installed, skipped")
    results: dict[str, list[dict]] = {name: [] for name in candidates}
    for repeat in range(args.repeats):
        for name, (script, module, env) in candidates.items():
            # numba: a fresh cache folder each repeat, as a new FMU instance has (its path changes).
            env = dict(env, NUMBA_CACHE_DIR=str(folder / f"numba_cache_{repeat}"))
            results[name].append(run(script, module, args.steps, env, folder))
    plain_state = results["plain Python"][0]["state"]
    print(f"Airframe kernel (RK4 step + outputs, document data set, 1 ms), {args.steps} steps, "
          f"median of {args.repeats}, each in its own process:")
    for name, runs in results.items():
        per_step = statistics.median(r["seconds"] for r in runs) / args.steps * 1e6
        start_up = statistics.median(r["start_up"] for r in runs)
        same = "bit-identical to plain" if runs[0]["state"] == plain_state else "differs from plain"
        print(f"  {name:>15}: {per_step:7.2f} us/step  import/JIT {start_up:5.2f} s  final state {same}")


if __name__ == "__main__":
    main()
