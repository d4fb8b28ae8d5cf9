"""Allan variance of the IMU error model: the IEEE Std 952 reference curve and the estimator.

Analysis helpers for tests, scripts and benchmarks (tests/test_sensors_core.py,
scripts/plot_allan_deviation.py): they read records of the Sensors core (fmus/sensors/core.py,
`SensorAxis.zero_input_record`) and never run inside the FMU, so the FMU does not ship them.
Units: those of the record (m/s^2 accelerometer, rad/s gyroscope); times in s.
"""
from __future__ import annotations

import math

import numpy as np


def ieee952_allan_variance(tau, noise_psd: float, bias_sigma: float, bias_time_constant: float):
    """Allan variance (unit^2) of white noise of PSD N^2 plus a first-order Gauss-Markov bias.

    IEEE Std 952-1997, Annex C: white noise N^2/tau; exponentially correlated noise of low-frequency
    PSD (q_c T_c)^2 = 2 sigma_b^2 T_c and correlation time T_c:
        (q_c T_c)^2 / tau * [1 - T_c/(2 tau) (3 - 4 exp(-tau/T_c) + exp(-2 tau/T_c))].
    Continuous-time averaging; a record sampled at Ts agrees with it once tau >> Ts.
    """
    tau = np.asarray(tau, dtype=float)
    variance = noise_psd / tau
    if bias_sigma > 0.0 and math.isfinite(bias_time_constant):
        x = tau / bias_time_constant
        # 3 - 4 e^-x + e^-2x = 2x - (2/3)x^3 + ...: written with expm1 to keep digits at small x.
        bracket = -4.0 * np.expm1(-x) + np.expm1(-2.0 * x)
        variance = variance + (2.0 * bias_sigma**2 * bias_time_constant / tau
                               * (1.0 - bracket / (2.0 * x)))
    return variance


def allan_deviation(samples: np.ndarray, sample_time: float, cluster_sizes) -> tuple:
    """Non-overlapping Allan deviation (IEEE Std 952 eq C.1) of an evenly sampled record.

    For each cluster size m: the record is cut into K = N // m consecutive clusters of m samples,
    sigma^2(m Ts) = 1/(2 (K - 1)) sum (mean_(j+1) - mean_j)^2. Returns (tau, sigma, K) arrays.
    """
    samples = np.asarray(samples, dtype=float)
    taus, sigmas, counts = [], [], []
    for m in cluster_sizes:
        m = int(m)
        k = len(samples) // m
        if k < 2:
            raise ValueError(f"cluster size {m} leaves fewer than two clusters")
        means = samples[:k * m].reshape(k, m).mean(axis=1)
        taus.append(m * sample_time)
        sigmas.append(math.sqrt(0.5 * np.mean(np.diff(means) ** 2)))
        counts.append(k)
    return np.array(taus), np.array(sigmas), np.array(counts)
