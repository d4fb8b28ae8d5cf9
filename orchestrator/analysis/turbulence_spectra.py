"""Dryden turbulence for analysis: the analytic spectra and long records at constant inputs.

Not shipped in the Environment FMU (it steps `DrydenTurbulence.step` only); used by the tests,
scripts/plot_turbulence_psd.py and the benchmarks.

- `dryden_psd`: the one-sided PSDs per rad/s, |H(j omega)|^2, of the filters the FMU runs
  (MIL-HDBK-1797 forms, fmus/environment/turbulence.py; document eqs 46-48).
- `run_vectorised`: n steps of a `DrydenTurbulence` at constant altitude, airspeed and step in one
  call (scipy.signal.lfilter per lag), with the noise rows and the recursion of n calls of step():
  equal to them within rounding (tests/test_environment_core.py bounds the difference).
"""
from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from f16sim.fmus.environment.turbulence import (
    MIN_FILTER_AIRSPEED,
    SQRT3,
    DrydenTurbulence,
    TurbulenceScales,
    dryden_filters,
)


def dryden_psd(omega: np.ndarray, scales: TurbulenceScales, airspeed: float,
               wingspan: float) -> dict[str, np.ndarray]:
    """Analytic one-sided PSDs per rad/s, |H(j omega)|^2, of u, v, w (m^2/s^2 per rad/s) and
    p, q, r ((rad/s)^2 per rad/s) at circular frequencies omega (rad/s); V floored like the filters.
    With T = 2 L/V: |(1 + sqrt(3) T j omega)/(1 + T j omega)^2|^2
    = (1 + 3 (T omega)^2)/(1 + (T omega)^2)^2."""
    f = dryden_filters(scales, airspeed, wingspan)
    v = max(airspeed, MIN_FILTER_AIRSPEED)
    omega = np.asarray(omega, dtype=float)

    def lateral(gain, t):  # the v and w form (eqs 47-48)
        return gain**2 * (1.0 + 3.0 * (t * omega) ** 2) / (1.0 + (t * omega) ** 2) ** 2

    psd_v, psd_w = lateral(f.c_v, f.t_v), lateral(f.c_w, f.t_w)
    return {
        "u": f.c_u**2 / (1.0 + (f.t_u * omega) ** 2),
        "v": psd_v,
        "w": psd_w,
        "p": f.c_p**2 / (1.0 + (f.t_p * omega) ** 2),
        "q": (omega / v) ** 2 / (1.0 + (f.t_p * omega) ** 2) * psd_w,
        "r": (omega / v) ** 2 / (1.0 + (f.t_r * omega) ** 2) * psd_v,
    }


def run_vectorised(turbulence: DrydenTurbulence, n_steps: int, altitude: float, airspeed: float,
                   step_size: float) -> np.ndarray:
    """n_steps steps of `turbulence` at constant altitude (m), airspeed (m/s) and step (s),
    vectorised; returns the outputs (u, v, w, p, q, r) after each step, shape (n_steps, 6), and
    leaves `turbulence` where n_steps calls of its step() would have left it (same noise rows;
    values equal within rounding: only the order of the operations differs)."""
    c = turbulence.coefficients(altitude, airspeed, step_size)
    if n_steps <= 0:
        return np.empty((0, 6))
    noise = turbulence.take_noise(n_steps)
    (x_u, x_v1, x_v2, x_w1, x_w2, x_p, x_q, x_r), n_old = turbulence.filter_state

    def lag(a, k, old_input, inputs, x0):  # x[j+1] = a x[j] + k (in[j] + in[j+1])
        return lfilter([k, k], [1.0, -a], inputs, zi=[a * x0 + k * old_input])[0]

    u = lag(c.a_u, c.g_u, n_old[0], noise[:, 0], x_u)
    v1 = lag(c.a_v, c.g_v, n_old[1], noise[:, 1], x_v1)
    v2 = lag(c.a_v, c.k_v, x_v1, v1, x_v2)
    w1 = lag(c.a_w, c.g_w, n_old[2], noise[:, 2], x_w1)
    w2 = lag(c.a_w, c.k_w, x_w1, w1, x_w2)
    p = lag(c.a_p, c.g_p, n_old[3], noise[:, 3], x_p)
    v = SQRT3 * v1 + (1.0 - SQRT3) * v2
    w = SQRT3 * w1 + (1.0 - SQRT3) * w2
    q = lag(c.a_p, c.k_p, SQRT3 * x_w1 + (1.0 - SQRT3) * x_w2, w, x_q)
    r = lag(c.a_r, c.k_r, SQRT3 * x_v1 + (1.0 - SQRT3) * x_v2, v, x_r)
    states = (u, v1, v2, w1, w2, p, q, r)
    outputs = np.empty((n_steps, 6))
    for column, values in enumerate(turbulence.output_values(states)):
        outputs[:, column] = values
    turbulence.set_filter_state([s[-1] for s in states], noise[-1])
    return outputs
