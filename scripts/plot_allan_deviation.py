"""Allan deviation of a static IMU record against the IEEE Std 952 curve, drawn to a PNG.

    python scripts/plot_allan_deviation.py allan.png [--seed 10] [--samples 4000000]

For the accelerometer and the gyroscope (document section 10.3 defaults), one axis held at zero
true input is recorded twice through the sensor core's vectorised record path (bit for bit the
step path's samples, see SensorAxis.zero_input_record): at the suite's 1 ms step, and with a 0.1 s
output sample period for a record long enough (default 4e6 samples = 4.6 days) to resolve the bias
at tau ~ 1000 s. The non-overlapping Allan deviation (IEEE Std 952 eq C.1) of both is plotted with
error bars of one standard error, 1/sqrt(2 (K - 1)) for K clusters, over the theoretical curve
N^2/tau + first-order Gauss-Markov (IEEE 952 Annex C) and its white-noise line N/sqrt(tau), which
reads the noise density N at tau = 1 s.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from f16sim.fmus.sensors.core import ACCELEROMETER, GYROSCOPE, SensorAxis  # noqa: E402
from f16sim.orchestrator.analysis.allan import allan_deviation, ieee952_allan_variance  # noqa: E402

RECORDS = ((1e-3, "1 ms step"), (0.1, "0.1 s sample period"))
STREAMS = {"accel": 0, "gyro": 3}  # the x axis of each sensor in the IMU


def cluster_sizes(n_samples: int, min_clusters: int = 10) -> np.ndarray:
    """Log-spaced cluster sizes (10 per decade) leaving at least min_clusters clusters."""
    sizes = np.unique(np.round(np.logspace(0, np.log10(n_samples / min_clusters), 60)).astype(int))
    return sizes[sizes >= 1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("png", type=Path, help="output PNG file")
    parser.add_argument("--seed", type=int, default=10)
    parser.add_argument("--samples", type=int, default=4_000_000, help="samples per record")
    args = parser.parse_args()

    fig, axes = plt.subplots(1, 2, figsize=(13, 5.5))
    for ax, params in zip(axes, (ACCELEROMETER, GYROSCOPE)):
        n_density = params.noise_density
        tau_all = []
        for (ts, label), colour in zip(RECORDS, ("tab:blue", "tab:orange")):
            axis = SensorAxis(params, "x", args.seed, STREAMS[params.name])
            samples, _ = axis.zero_input_record(args.samples, ts)
            tau, adev, clusters = allan_deviation(samples, ts, cluster_sizes(args.samples))
            se = 1.0 / np.sqrt(2.0 * (clusters - 1))
            ax.errorbar(tau, adev, yerr=adev * se, fmt="o", ms=3, color=colour, alpha=0.8,
                        label=f"record, {label} ({args.samples:.0e} samples)")
            tau_all.append(tau)
        tau = np.logspace(np.log10(min(t.min() for t in tau_all)),
                          np.log10(max(t.max() for t in tau_all)), 400)
        theory = np.sqrt(ieee952_allan_variance(tau, params.noise_psd, params.bias_sigma,
                                                params.bias_time_constant))
        ax.loglog(tau, theory, "k-", lw=1.5, label="IEEE 952: white noise + Gauss-Markov bias")
        white = tau <= 30.0  # the line's extension beyond the bias's rise only squeezes the plot
        ax.loglog(tau[white], n_density / np.sqrt(tau[white]), "k--", lw=1,
                  label=f"white-noise line N/sqrt(tau), N = {n_density:g} {params.unit}/sqrt(Hz)")
        rise = tau >= 0.1
        ax.loglog(tau[rise], np.sqrt(ieee952_allan_variance(tau[rise], 0.0, params.bias_sigma,
                                                            params.bias_time_constant)),
                  ":", color="grey", lw=1, label=f"bias alone (sigma_b {params.bias_sigma:g}, "
                                                 f"tau_b {params.bias_time_constant:g} s)")
        ax.plot([1.0], [n_density], "r*", ms=12, label="N at tau = 1 s")
        ax.set_xlabel("averaging time tau (s)")
        ax.set_ylabel(f"Allan deviation ({params.unit})")
        ax.set_title(f"{'Accelerometer' if params.name == 'accel' else 'Gyroscope'} "
                     f"(section 10.3, seed {args.seed})")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7.5, loc="lower left")
    fig.tight_layout()
    args.png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.png, dpi=130)
    print(f"wrote {args.png}")


if __name__ == "__main__":
    main()
