"""PNG plots of a round-Earth run, and of a NESC check-case scenario against NASA's results.

    ground_track.png  latitude against longitude (the ground track, deg) and the altitude against
                      time, for runs with the Airframe's earth_model = wgs84 or sphere
    nasa_results.png  scenario nesc-<case> (NASA/TM-2015-218675 check case <case>) drawn over
                      NASA's simulations' results: altitude, latitude, longitude, Euler angles
                      and body rates; only when a folder of those results is given
                      (Atmos_<case>_sim_<n>.csv or .csv.gz, English units, as NASA publishes them
                      with nasa/simupy-flight)

Both are drawn by plots.write_plots with the run's other plots.
"""
from __future__ import annotations

import csv
import gzip
import math
import re
from pathlib import Path

import matplotlib
import numpy as np

from . import plots

FT = 0.3048  # m per ft (exact)
DEG = math.pi / 180.0
# Airframe output -> (NASA's column, factor to the output's SI unit, quantity as users name it)
NASA_COLUMNS = {
    "altitude": ("altitudeMsl_ft", FT, "altitude h"),
    "latitude": ("latitude_deg", DEG, "geodetic latitude"),
    "longitude": ("longitude_deg", DEG, "longitude"),
    "phi": ("eulerAngle_deg_Roll", DEG, "roll angle φ"),
    "theta": ("eulerAngle_deg_Pitch", DEG, "pitch angle θ"),
    "psi": ("eulerAngle_deg_Yaw", DEG, "yaw angle ψ"),
    "p": ("bodyAngularRateWrtEi_deg_s_Roll", DEG, "roll rate p"),
    "q": ("bodyAngularRateWrtEi_deg_s_Pitch", DEG, "pitch rate q"),
    "r": ("bodyAngularRateWrtEi_deg_s_Yaw", DEG, "yaw rate r"),
}
NASA_STYLE = dict(color="0.55", linewidth=2.4, zorder=2)  # NASA's simulations, under ours
OURS_STYLE = dict(color="tab:blue", linewidth=1.1, zorder=3)
_CASE = re.compile(r"^nesc-(\d\d(?:p\d)?)$")  # 01 .. 16, and the sub-cases 13p1 .. 13p4


def nasa_results(folder: Path, case: str) -> dict[str, tuple[np.ndarray, dict[str, np.ndarray]]]:
    """NASA's simulations of check case `case` ("01".."16", "13p1") in `folder`: simulation number ->
    (time in s, {Airframe output name: values in SI}); empty if the folder has none."""
    runs = {}
    for path in sorted(Path(folder).glob(f"Atmos_{case}_sim_*.csv*")):
        opener = gzip.open if path.suffix == ".gz" else open
        with opener(path, "rt", newline="") as f:
            rows = list(csv.DictReader(f))
        if not rows:
            continue
        time = np.array([float(row["time"]) for row in rows])
        values = {name: np.array([float(row[column] or "nan") * factor for row in rows])
                  for name, (column, factor, _) in NASA_COLUMNS.items() if column in rows[0]}
        runs[path.name.split("_sim_")[1].split(".")[0]] = (time, values)
    return runs


GEODETIC = ("Airframe.latitude", "Airframe.longitude", "Airframe.altitude")


def has_geodetic(signals) -> bool:
    """Whether the run recorded what ground_track draws."""
    return all(n in signals for n in GEODETIC)


def ground_track(path: Path, time, signals, units, title: str) -> bool:
    """ground_track.png (module docstring); False if the run recorded no latitude and longitude."""
    names = GEODETIC
    if not has_geodetic(signals):
        return False
    fig, axes = plots._grid(1, 2, panel=(4.2, 3.2), top=0.6, bottom=0.6, wspace=1.0)
    track, height = axes[0]
    track.plot(np.degrees(signals[names[1]]), np.degrees(signals[names[0]]), linewidth=1.2)
    track.plot(np.degrees(signals[names[1]][:1]), np.degrees(signals[names[0]][:1]), "o",
               color="tab:green", label="start")
    track.set_xlabel("longitude (deg)")
    track.set_ylabel("geodetic latitude (deg)")
    track.ticklabel_format(useOffset=False)
    plots._panel_title(track, "ground track")
    plots._line(height, time, signals[names[2]], linewidth=1.2)
    height.set_xlabel("time (s)")
    height.set_ylabel(plots.axis_label("altitude h above the ellipsoid", units.get(names[2], "m")))
    plots._panel_title(height, "altitude")
    plots._title(fig, f"Ground track and altitude  {title}")
    plots._save(fig, path)
    return True


def against_nasa(path: Path, time, signals, units, title: str, nasa_folder: Path | None) -> bool:
    """nasa_results.png (module docstring) for a scenario named nesc-<case>; False when the run is
    no such scenario, no folder is given or it holds no results of that case."""
    match = _CASE.match(title)
    if nasa_folder is None or match is None:
        return False
    runs = nasa_results(nasa_folder, match.group(1))
    shown = [n for n in NASA_COLUMNS if f"Airframe.{n}" in signals]
    if not runs or not shown:
        return False
    fig, axes = plots._grid(math.ceil(len(shown) / 3), 3, top=0.6, bottom=0.8, sharex=True)
    # The panels' time range: this run's and NASA's together, widened as autoscaling does.
    first = min([time[0]] + [t[0] for t, _ in runs.values() if len(t)])
    last = max([time[-1]] + [t[-1] for t, _ in runs.values() if len(t)])
    margin = matplotlib.rcParams["axes.xmargin"] * (last - first)
    view = (first - margin, last + margin)
    legend = {}
    for ax, name in zip(axes.flat, shown):
        values, unit = plots._signal(signals, units, f"Airframe.{name}")
        for nasa_time, nasa in runs.values():
            if name in nasa:
                nasa_values, _ = plots._display(nasa[name], units.get(f"Airframe.{name}", ""))
                legend.setdefault("NASA's simulations", ax.plot(nasa_time, nasa_values, **NASA_STYLE)[0])
        legend.setdefault("this run", plots._line(ax, time, values, view, **OURS_STYLE))
        plots._panel_title(ax, plots.axis_label(NASA_COLUMNS[name][2], unit))
    for ax in list(axes.flat)[len(shown):]:
        ax.set_visible(False)
    plots._label_bottom_panels(axes, len(shown))
    plots._legend(fig, legend)
    plots._title(fig, f"Check case {match.group(1)} of NASA/TM-2015-218675 against NASA's "
                      f"{len(runs)} simulations  {title}")
    plots._save(fig, path)
    return True
