"""PNG plots of a run: the document's figures 6-10 and overview sheets.

    fig06_alpha.png, fig07_yaw_rate.png, fig08_pitch_rate.png, fig09_body_w.png, fig10_altitude.png
    states.png       the document's 22 states, each titled with its quantity and unit
    actuators.png    per channel: the command the actuator received (dashed, on top) and the position
                     over the whole run, a zoom on the manoeuvre (or on the largest tracking error),
                     and the tracking error position - command, where lag and overshoot show. In
                     closed loop the command is the controller's output; for aircraft = "nasa_f16"
                     the throttle and the engine thrust replace the unused thrust channel.
    turbulence.png   turbulence velocities and gust rates (says so when turbulence is off)
    sensors.png      IMU readings drawn over the truth, and measured - truth split into the
                     sensor's lag (a fitted delay) and the rest (noise, bias) beside the true bias
    autopilot.png    an autopilot's commands (Commands.altitude_command, equivalent_airspeed_command,
                     course_command) vs the flown altitude, equivalent airspeed, heading and track
    ground_track.png the path over the ground: north vs east position (equal scales), with the
                     start and end marked
    controller.png   closed loop (a controller with the example's outputs): reference vs response,
                     controller commands vs actuator positions
    <Name>.png       a component that is not one of the suite's FMUs (a controller, an estimator
                     brought as an FMU): its recorded outputs, and what it drives, if actuators,
                     is the command on actuators.png
    ground_track.png, nasa_results.png   round-Earth runs, and NESC scenarios against NASA's
                     results (earth_plots.py)
Angles are drawn in deg (the unit users read), everything else in SI. A line with more samples
than its panel has pixel columns is drawn as its envelope at the panel's resolution (`envelope`):
in each pixel column the samples holding the data's minimum and maximum there, so the line spans
in every column what the whole line would, every peak kept, for a fraction of the drawing time.
Each plot is a job (drawing.py): write_plots draws them one after the other or, given workers, in
processes forked from this one, the same files either way.
"""
from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from ...fmus.common.channels import ACTUATOR_CHANNELS  # noqa: E402
from .outputs import PlotError  # noqa: E402

RAD_UNITS = {"rad": "deg", "rad/s": "deg/s"}
DPI = 110
# The envelope's columns when no panel gives them (envelope without `pixels`).
ENVELOPE_BUCKETS = 1000
# One style for every plot, in force while the figures are built and drawn: a grid on every panel
# (set per panel after the fact, it visits each of the panel's ticks again). Text is drawn as
# written: scenario names and units come from files (a `$` would start mathtext, which refuses
# what it cannot parse), and the suite's own labels use Unicode symbols, never TeX.
STYLE = {"axes.grid": True, "grid.alpha": 0.3, "text.parse_math": False, "text.usetex": False}
Y_TICKS = 5  # at most Y_TICKS + 1 ticks on a y axis: enough to read a 1.6-inch panel

DOCUMENT_FIGURES = [  # (file, signal, title) as the document's section 12
    ("fig06_alpha.png", "Airframe.alpha", "Angle of attack (document fig. 6)"),
    ("fig07_yaw_rate.png", "Airframe.r", "Yaw rate r (document fig. 7)"),
    ("fig08_pitch_rate.png", "Airframe.q", "Pitch rate q (document fig. 8)"),
    ("fig09_body_w.png", "Airframe.w", "Body velocity w (document fig. 9)"),
    ("fig10_altitude.png", "Airframe.altitude", "Altitude h (document fig. 10)"),
]
STATES = {  # the document's 22 states (Airframe outputs) -> the quantity as users name it
    "airspeed": "airspeed V", "alpha": "angle of attack α", "beta": "sideslip β",
    "flight_path_angle": "flight-path angle γ", "velocity_bank_angle": "velocity bank angle μ",
    "course_angle": "course angle χ", "p": "roll rate p", "q": "pitch rate q", "r": "yaw rate r",
    "phi": "bank angle φ", "theta": "pitch attitude θ", "psi": "heading ψ",
    "q0": "quaternion q0", "q1": "quaternion q1", "q2": "quaternion q2", "q3": "quaternion q3",
    "x_N": "north position x_N", "y_E": "east position y_E", "z_D": "down position z_D",
    "u": "body velocity u", "v": "body velocity v", "w": "body velocity w",
}
QUANTITIES = {**{f"Airframe.{k}": v for k, v in STATES.items()},
              "Airframe.altitude": "altitude h"}
CHANNELS = {channel: f"{channel.replace('_', ' ')} {symbol}" for channel, symbol in  # "aileron δa"
            zip(ACTUATOR_CHANNELS, ("δa", "δe", "δr", "δy", "δp", "T"), strict=True)}
COMMAND_STYLE = dict(color="black", linestyle="--", linewidth=1.1, zorder=3)  # on top of the position
POSITION_STYLE = dict(color="tab:orange", linewidth=1.8, zorder=2)
# The reading is what a sensors sheet is looked at for: drawn on top, thin; the truth under it,
# wide and light, shows as a band wherever the reading leaves it.
MEASURED_STYLE = dict(color="tab:blue", linewidth=0.8, zorder=3)
TRUTH_STYLE = dict(color="0.6", linewidth=2.6, zorder=2)
LAG_STYLE = dict(color="tab:purple", linewidth=1.1, zorder=3)
REST_STYLE = dict(color="tab:red", linewidth=0.7, alpha=0.7, zorder=2)
LONGEST_LAG = 0.1  # s: the longest sensor lag fitted (the document's IMU: 12-16 ms)


def _display(values: np.ndarray, unit: str) -> tuple[np.ndarray, str]:
    if unit in RAD_UNITS:
        return np.degrees(values), RAD_UNITS[unit]
    return values, unit


def axis_label(quantity: str, unit: str) -> str:
    """'angle of attack α (deg)'; a dimensionless quantity reads '(-)', never '(1)'."""
    return f"{quantity} ({'-' if unit in ('', '1') else unit})"


def envelope(time: np.ndarray, values: np.ndarray, view: tuple[float, float] | None = None,
             pixels: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The line as a panel can show it: per pixel column of the panel, the samples holding the
    data's minimum and maximum in that column, in time order.

    view: the panel's time range (left, right), by default the data's widened by matplotlib's
    margin (axes.xmargin), which is what autoscaling gives; pixels: (left edge, width) of the
    panel in pixels of the saved image (panel_pixels), by default ENVELOPE_BUCKETS columns. Every
    extreme is kept (a one-sample peak still reaches its height) and every point kept is a sample
    at its own time: per pixel column the line drawn spans exactly the data's minimum to maximum.
    Of the samples outside the view only the nearest on each side stay (the line runs on to the
    panel's edge), and the first and the last sample always do (the autoscaled limits stay the
    data's). A line of at most two samples per column, or holding NaN, is returned unchanged.
    """
    n = len(values)
    left, width = pixels if pixels is not None else (0.0, float(ENVELOPE_BUCKETS))
    if n <= 2 * width or not np.all(np.isfinite(values)):
        return time, values
    if view is None:
        margin = matplotlib.rcParams["axes.xmargin"] * (time[-1] - time[0])
        view = (time[0] - margin, time[-1] + margin)
    start, stop = np.searchsorted(time, view[0], "left"), np.searchsorted(time, view[1], "right")
    shown = values[start:stop]
    if len(shown) == 0 or view[1] <= view[0]:
        return time, values
    column = np.floor(left + (time[start:stop] - view[0]) * (width / (view[1] - view[0]))).astype(np.int64)
    firsts = np.flatnonzero(np.r_[True, column[1:] != column[:-1]])
    group = np.repeat(np.arange(len(firsts)), np.diff(np.r_[firsts, len(shown)]))
    kept = [np.array([0, n - 1, max(start - 1, 0), min(stop, n - 1)])]
    for extreme in (np.minimum.reduceat(shown, firsts), np.maximum.reduceat(shown, firsts)):
        at = np.flatnonzero(shown == extreme[group])  # the first sample of each column at its extreme
        kept.append(start + at[np.r_[True, group[at][1:] != group[at][:-1]]])
    index = np.unique(np.concatenate(kept))
    return time[index], values[index]


def panel_pixels(ax) -> tuple[float, float]:
    """(left edge, width) of a panel in pixels of the saved image (the layout is fixed: _grid)."""
    image_width = ax.figure.get_figwidth() * DPI
    box = ax.get_position()
    return box.x0 * image_width, box.width * image_width


def _line(ax, time, values, view: tuple[float, float] | None = None, **style):
    """values over time drawn as their envelope at the panel's resolution; view: the panel's time
    range when it is not the whole run's (a zoom)."""
    return ax.plot(*envelope(time, values, view, panel_pixels(ax)), **style)[0]


def _signal(signals, units, name):
    """(values in display units, display unit) of a recorded signal."""
    return _display(signals[name], units.get(name, ""))


def _is_constant(values: np.ndarray) -> bool:
    return len(values) == 0 or bool(np.all(values == values[0]))


def _label_bottom_panels(axes: np.ndarray, used: int) -> None:
    """Time tick labels and "time (s)" under the last used panel of every column."""
    rows, columns = axes.shape
    for column in range(columns):
        last = max((r for r in range(rows) if r * columns + column < used), default=None)
        if last is not None:
            axes[last, column].set_xlabel("time (s)")
            axes[last, column].tick_params(labelbottom=True)


class TicksInView(MaxNLocator):
    """The round tick values matplotlib's default locator chooses (steps 1, 2, 2.5, 5, 10), only
    those inside the view. matplotlib builds a tick (three lines and two texts) for every value the
    locator returns, also for the one beyond each end of the axis that is never drawn, and building
    and drawing ticks is half of a sheet's drawing time."""

    def __init__(self, nbins):
        super().__init__(nbins=nbins, steps=[1, 2, 2.5, 5, 10])

    def tick_values(self, vmin: float, vmax: float) -> np.ndarray:
        ticks = super().tick_values(vmin, vmax)
        low, high = min(vmin, vmax), max(vmin, vmax)
        margin = 1e-10 * (high - low)  # a tick on an end, rounded, is still inside
        return ticks[(ticks >= low - margin) & (ticks <= high + margin)]


def _grid(rows: int, columns: int, panel=(3.6, 1.6), left=0.8, right=0.25, top=0.75, bottom=0.75,
          wspace=0.8, hspace=0.5, **shared):
    """A figure of rows x columns panels placed in inches (panel size and margins). A fixed layout:
    matplotlib's tight or constrained layout draws every figure once more just to measure it."""
    width = left + right + columns * panel[0] + (columns - 1) * wspace
    height = top + bottom + rows * panel[1] + (rows - 1) * hspace
    fig, axes = plt.subplots(rows, columns, figsize=(width, height), squeeze=False, **shared)
    fig.subplots_adjust(left=left / width, right=1 - right / width, bottom=bottom / height,
                        top=1 - top / height, wspace=wspace / panel[0], hspace=hspace / panel[1])
    for ax in axes.flat:
        ax.xaxis.set_major_locator(TicksInView(nbins="auto"))
        ax.yaxis.set_major_locator(TicksInView(nbins=Y_TICKS))
    return fig, axes


def _title(fig, text: str, fontsize: float = 12) -> None:
    """The figure's title in its top margin, 0.1 inch from the edge whatever the figure's height."""
    fig.suptitle(text, y=1 - 0.1 / fig.get_figheight(), va="top", fontsize=fontsize)


def _legend(fig, lines: dict) -> None:
    """One legend for the figure, under the panels, never on the data."""
    fig.legend(lines.values(), lines.keys(), loc="lower center", ncols=len(lines), fontsize=8,
               frameon=False)


def _panel_title(ax, text: str) -> None:
    """A panel's title just above it. Placed by hand (y = 1): matplotlib's automatic placement
    measures every tick label of the panel again at each draw, a third of the drawing time."""
    ax.set_title(text, fontsize=9, y=1.0)


def _save(fig, path: Path) -> None:
    # zlib level 3 instead of PIL's 6: a third less encoding time for files 7 % larger.
    fig.savefig(path, dpi=DPI, pil_kwargs={"compress_level": 3})
    plt.close(fig)


def _sheet(path: Path, time, signals, units, groups, title, columns=3, note="") -> bool:
    """A grid of panels; groups: (signal names, legend labels or None, quantity)."""
    groups = [g for g in groups if any(n in signals for n in g[0])]
    if not groups:
        return False
    rows = math.ceil(len(groups) / columns)
    legend = {}
    fig, axes = _grid(rows, columns, top=0.6, bottom=0.75 if any(g[1] for g in groups) else 0.5,
                      sharex=True)
    for ax, (names, labels, quantity) in zip(axes.flat, groups):
        unit = ""
        for i, name in enumerate(n for n in names if n in signals):
            values, unit = _signal(signals, units, name)
            style = [COMMAND_STYLE, POSITION_STYLE][i % 2] if labels else dict(linewidth=1.0)
            line = _line(ax, time, values, **style)
            if labels:
                legend.setdefault(labels[names.index(name)], line)
        _panel_title(ax, axis_label(quantity, unit))
        if note:
            ax.text(0.5, 0.75, note, transform=ax.transAxes, ha="center", va="center", fontsize=11,
                    color="tab:red", bbox=dict(facecolor="white", edgecolor="tab:red"))
    for ax in list(axes.flat)[len(groups):]:
        ax.set_visible(False)
    _label_bottom_panels(axes, len(groups))
    if legend:  # one legend for the sheet, outside the data
        _legend(fig, legend)
    _title(fig, title)
    _save(fig, path)
    return True


def _manoeuvre_window(time, commands: list[np.ndarray], errors: list[np.ndarray]) -> tuple[float, float]:
    """The time window the zoom panels show: where the commands change, when that is a short part
    of the run (a doublet, a step); else 2 s around the largest tracking error (closed loop)."""
    span = time[-1] - time[0]
    changes = [time[1:][np.diff(c) != 0] for c in commands]
    changes = np.concatenate(changes) if changes else np.array([])
    if len(changes) and changes.max() - changes.min() < 0.5 * span:
        first, last = changes.min(), changes.max()
        width = last - first
        return max(time[0], first - 0.2 * width - 0.2), min(time[-1], last + 0.5 * width + 0.8)
    relative = [np.abs(e) / (np.abs(e).max() or 1.0) for e in errors]
    peak = time[int(np.argmax(np.max(relative, axis=0)))] if relative else time[0]
    start = min(max(time[0], peak - 1.0), max(time[0], time[-1] - 2.0))
    return start, min(time[-1], start + 2.0)


def _actuators(path: Path, time, signals, units, title: str, aircraft: str,
               drives: dict[str, str] | None = None) -> bool:
    """Commands vs positions per channel: the whole run, a zoom, the tracking error. drives:
    "Actuators.<channel>_cmd" -> the signal feeding it (the system's connections); without it, a
    recorded <Controller>.elevator_cmd marks the closed loop by the example's names."""
    controller = next((n.split(".", 1)[0] for n in signals if n.endswith(".elevator_cmd")
                       and not n.startswith("Actuators.")), None)
    feeding = {c: (drives or {}).get(f"Actuators.{c}_cmd") for c in CHANNELS}
    closed = sorted({f.split(".", 1)[0] for f in feeding.values() if f and not f.startswith("Commands.")})
    if drives is not None:
        source = (f"command: what drives it, {', '.join(closed)}'s output where closed-loop, else the pilot's"
                  if closed else "command: the pilot's, Commands.<channel>")
    else:
        source = (f"command: the controller's output {controller}.<channel>_cmd (closed loop)" if controller
                  else "command: the pilot's, Commands.<channel>")
    rows, constant, command_names = [], [], {}
    engine = aircraft == "nasa_f16" and "Commands.throttle" in signals and "Airframe.thrust_force_x" in signals
    for channel, quantity in CHANNELS.items():
        if channel == "thrust" and aircraft == "nasa_f16":
            continue  # NASA's engine takes the throttle; the thrust channel is not flown
        command_name = command_names[channel] = (
            (feeding[channel] or f"Commands.{channel}") if drives is not None
            else f"{controller}.{channel}_cmd" if controller else f"Commands.{channel}")
        position_name = f"Actuators.{channel}"
        if command_name not in signals or position_name not in signals:
            continue
        command, unit = _signal(signals, units, command_name)
        position, _ = _signal(signals, units, position_name)
        held = _is_constant(command) and _is_constant(position)
        (constant if held else rows).append((channel, quantity, unit, command, position))
    if not rows and not engine:  # nothing moves: one panel per held channel, no zoom
        return _sheet(path, time, signals, units,
                      [([command_names[c], f"Actuators.{c}"], ["command", "position"], CHANNELS[c])
                       for c, *_ in constant],
                      f"Commands vs actuator positions: every channel held constant  {title}")
    window = _manoeuvre_window(time, [r[3] for r in rows], [r[4] - r[3] for r in rows])
    count = len(rows) + engine
    fig, axes = _grid(count, 3, left=0.9, wspace=0.95, hspace=0.4, top=0.85 if constant else 0.65)
    for r in range(len(rows)):  # the channels: column 0 the whole run, columns 1 and 2 the zoom
        for column, leader in ((0, axes[0, 0]), (1, axes[0, 1]), (2, axes[0, 1])):
            if axes[r, column] is not leader:
                axes[r, column].sharex(leader)
    lines = {}
    for ax_row, (_, quantity, unit, command, position) in zip(axes, rows):
        for ax, view in ((ax_row[0], None), (ax_row[1], window)):
            lines["position"] = _line(ax, time, position, view, **POSITION_STYLE)
            lines[source] = _line(ax, time, command, view, **COMMAND_STYLE)
        error = position - command
        _line(ax_row[2], time, error, window, color="tab:red", linewidth=1.0)
        inside = (time >= window[0]) & (time <= window[1])
        for ax, shown in ((ax_row[1], np.concatenate([command[inside], position[inside]])),
                          (ax_row[2], error[inside])):
            if len(shown):  # y limits of what the zoom shows, not of the whole run
                pad = 0.08 * (shown.max() - shown.min()) or 0.5
                ax.set_ylim(shown.min() - pad, shown.max() + pad)
        ax_row[2].axhline(0.0, color="black", linewidth=0.6)
        ax_row[0].set_ylabel(axis_label(quantity, unit), fontsize=9)
        ax_row[2].set_ylabel(axis_label("position - command", unit), fontsize=9)
    if engine:
        ax_row = axes[-1]
        throttle = 100 * signals["Commands.throttle"]
        thrust = np.sqrt(sum(signals[f"Airframe.thrust_force_{a}"] ** 2 for a in "xyz")) / 1e3
        _line(ax_row[0], time, throttle, **COMMAND_STYLE)
        ax_row[0].set_ylabel(axis_label("throttle command", "%"), fontsize=9)
        _line(ax_row[1], time, thrust, (time[0], time[-1]), color="tab:green", linewidth=1.4)
        ax_row[1].set_ylabel(axis_label("engine thrust |T|", "kN"), fontsize=9)
        ax_row[2].set_visible(False)
    _panel_title(axes[0, 0], "whole run")
    if rows:
        _panel_title(axes[0, 1], f"zoom {window[0]:.2f}-{window[1]:.2f} s")
        _panel_title(axes[0, 2], "tracking error in the zoom: lag, overshoot, rate limit")
        axes[0, 1].set_xlim(*window)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    if engine:
        axes[-1, 1].set_xlim(time[0], time[-1])  # the engine row: the whole run
        if rows:
            axes[-2, 2].set_xlabel("time (s)")
    if lines:
        _legend(fig, lines)
    _title(fig, f"Commands vs actuator positions  {title}"
                 + ("\nheld constant: " + ", ".join(f"{channel} {position[0]:.6g} {unit}"
                                                     for channel, _, unit, _, position in constant)
                    if constant else ""), fontsize=11)
    _save(fig, path)
    return True


def fitted_lag(time: np.ndarray, truth: np.ndarray, measured: np.ndarray) -> float:
    """The delay tau (s) in [0, LONGEST_LAG] for which the truth delayed, truth(t - tau), is
    closest to the reading (the least variance of their difference, on a grid of the sample
    interval refined to a tenth of it around the best): the
    sensor's filter and delay act on slow motion as a pure delay of their group delay, which
    white noise and a slow bias do not change. 0 for a constant truth (no lag to see)."""
    if len(time) < 3 or np.ptp(truth) == 0.0:
        return 0.0
    dt = float(np.median(np.diff(time)))
    inside = time >= time[0] + LONGEST_LAG  # where every candidate's delayed truth is known

    def best(candidates: np.ndarray) -> float:
        # The variance, not the sum of squares: a bias offsets the difference without being lag.
        costs = [np.var(measured[inside] - np.interp(time[inside] - tau, time, truth)) for tau in candidates]
        return float(candidates[int(np.argmin(costs))])

    coarse = best(np.arange(0.0, LONGEST_LAG + dt / 2, dt))  # every sample interval, then a tenth
    return best(np.clip(coarse + np.arange(-10, 11) * dt / 10, 0.0, LONGEST_LAG))


def _sensors(path: Path, time, signals, units, title: str) -> bool:
    """Each IMU axis, three panels: the reading drawn over the truth; the sensor's lag,
    truth(t - tau) - truth(t) with tau fitted (fitted_lag); and the rest of measured - truth,
    measured - truth(t - tau): noise, bias and scale factor, beside the true bias. The two lower
    panels add up to measured - truth."""
    axes_spec = ([(f"Airframe.specific_force_{a}", f"Sensors.specific_force_{a}_measured",
                   f"Sensors.accel_bias_{a}_truth", f"f_{a}", "specific force") for a in "xyz"]
                 + [(f"Airframe.{r}", f"Sensors.angular_rate_{a}_measured", f"Sensors.gyro_bias_{a}_truth",
                     f"ω_{a} ({r})", "angular rate") for r, a in zip("pqr", "xyz")])
    present = [s for s in axes_spec if s[0] in signals and s[1] in signals]
    if not present:
        return False
    groups = [present[:3], present[3:]]
    groups = [g for g in groups if g]
    fig, axes = _grid(3 * len(groups), 3, top=0.6, sharex=True)
    legend = {}
    for g, group in enumerate(groups):
        for column, (truth_name, measured_name, bias_name, symbol, quantity) in enumerate(group):
            reading, lagged, rest = (axes[3 * g + row, column] for row in range(3))
            truth, unit = _signal(signals, units, truth_name)
            measured, _ = _signal(signals, units, measured_name)
            legend["measured"] = _line(reading, time, measured, **MEASURED_STYLE)
            legend["truth"] = _line(reading, time, truth, **TRUTH_STYLE)
            _panel_title(reading, axis_label(f"{quantity} {symbol}", unit))
            lag = fitted_lag(time, truth, measured)
            delayed = np.interp(time - lag, time, truth)
            legend["lag: truth(t - τ) - truth"] = _line(lagged, time, delayed - truth, **LAG_STYLE)
            _panel_title(lagged, axis_label(f"{symbol} lag, τ = {1e3 * lag:.1f} ms (fitted)", unit))
            legend["the rest: measured - truth(t - τ) (noise, bias, scale factor)"] = _line(
                rest, time, measured - delayed, **REST_STYLE)
            if bias_name in signals:
                legend["bias (truth)"] = _line(rest, time, _signal(signals, units, bias_name)[0],
                                               color="black", linestyle="--", linewidth=1.1, zorder=4)
            _panel_title(rest, axis_label(f"{symbol} noise and bias", unit))
        for column in range(len(group), 3):
            for row in range(3):
                axes[3 * g + row, column].set_visible(False)
    _label_bottom_panels(axes, axes.size)
    _legend(fig, legend)
    _title(fig, f"IMU readings vs truth; measured - truth = lag + noise and bias  {title}")
    _save(fig, path)
    return True


# The autopilot sheet: (command, the flown signals that answer it, quantity); the equivalent airspeed
# from whichever component the run recorded it.
AUTOPILOT = (("Commands.altitude_command", ("Airframe.altitude",), "altitude h"),
             ("Commands.equivalent_airspeed_command", ("NescFeedback.equivalentAirspeed",
                                                       "Airframe.equivalent_airspeed"), "equivalent airspeed"),
             ("Commands.course_command", ("Airframe.psi",), "heading ψ"),
             ("Commands.course_command", ("Airframe.course_angle",), "track (course angle χ)"))


def _autopilot(path: Path, time, signals, units, title: str) -> bool:
    groups = []
    for command, flown, quantity in AUTOPILOT:
        answer = next((n for n in flown if n in signals), None)
        if command in signals and answer is not None:
            groups.append(([command, answer], ["commanded", "flown"], quantity))
    return bool(groups) and _sheet(path, time, signals, units, groups,
                                   f"Autopilot: commanded vs flown  {title}", columns=2)


def _ground_track(path: Path, signals, title: str) -> bool:
    if "Airframe.x_N" not in signals or "Airframe.y_E" not in signals:
        return False
    north, east = signals["Airframe.x_N"], signals["Airframe.y_E"]
    fig, ((ax,),) = _grid(1, 1, panel=(5.0, 5.0), left=0.9, top=0.45, bottom=0.6)
    every = max(1, len(north) // (2 * ENVELOPE_BUCKETS))  # a path, not a function of time: thinned
    ax.plot(np.append(east[::every], east[-1]), np.append(north[::every], north[-1]), linewidth=1.2)
    ax.plot(east[:1], north[:1], "o", color="tab:green", label="start")
    ax.plot(east[-1:], north[-1:], "s", color="tab:red", label="end")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east position y_E (m)")
    ax.set_ylabel("north position x_N (m)")
    ax.legend(fontsize=8, frameon=False)
    _panel_title(ax, f"Ground track  {title}")
    _save(fig, path)
    return True


def write_plots(folder: Path, time: np.ndarray, signals: dict[str, np.ndarray],
                units: dict[str, str], title: str = "", aircraft: str = "document",
                drives: dict[str, str] | None = None, own: tuple[str, ...] = (),
                earth_model: str = "flat", nasa_results: Path | None = None, workers: int = 1) -> list[Path]:
    """Draw every plot whose signals the run recorded; return the files written.

    `title` names the run (the scenario's name); `aircraft` is the Airframe's data set, which
    decides whether the engine is the thrust channel ("document") or the throttle ("nasa_f16").
    `drives`: input "Component.variable" -> the signal connected to it (the run's system), which
    says what commands each actuator; `own`: the components that are not the suite's FMUs, each
    drawn on a sheet of its own (<Name>.png). `earth_model`: the Airframe's (a round Earth gets a
    ground track); `nasa_results`: a folder of NASA's check-case results, drawn under a
    nesc-<case> scenario (earth_plots.py). `workers`: processes drawing side by side (drawing.py;
    1: one plot after the other, here; drawing.cores() for one per core): the same files either
    way. A plot that fails raises PlotError (one line) once the others are drawn.
    """
    from . import drawing, earth_plots

    folder = Path(folder)
    with plt.rc_context(STYLE):  # in force in the forked children too
        round_track = earth_model != "flat" and earth_plots.has_geodetic(signals)
        jobs = _suite_jobs(folder, time, signals, units, title, aircraft, drives, flat_track=not round_track)
        last = [drawing.Job("ground_track.png", lambda: _drawn(
                    folder / "ground_track.png", earth_plots.ground_track, time, signals, units, title), 2)
                ] if round_track else []  # on a round Earth: latitude and longitude, in place of x_N, y_E
        last.append(drawing.Job("nasa_results.png", lambda: _drawn(
            folder / "nasa_results.png", earth_plots.against_nasa, time, signals, units, title, nasa_results), 9))
        failed = None
        try:
            done = drawing.draw_all(jobs + last, workers)
        except PlotError as exc:
            failed, done = exc, exc.drawn
        ends = {job.name for job in last}
        suite, tail = [p for p in done if p.name not in ends], [p for p in done if p.name in ends]
        try:  # the components' sheets: named once the suite's are known
            mine = drawing.draw_all(_own_jobs(folder, time, signals, units, title, drives, own,
                                              {p.name.lower() for p in done}), workers)
        except PlotError as exc:
            failed, mine = failed or exc, exc.drawn
        if failed is not None:  # said once every other plot is drawn
            failed.drawn = suite + mine + tail
            raise failed
        return suite + mine + tail


def _drawn(path: Path, draw, *args) -> list[Path]:
    """[path] if draw(path, *args) drew it, else []."""
    return [path] if draw(path, *args) else []


OWN_SHEET_PANELS = 12  # a component's sheet: its first outputs, in recorded order


def _document_figure(path: Path, time, signals, units, name: str, caption: str, title: str) -> bool:
    fig, ((ax,),) = _grid(1, 1, panel=(6.0, 2.6), left=0.85, top=0.35, bottom=0.55)
    values, unit = _signal(signals, units, name)
    _line(ax, time, values, linewidth=1.0)
    _panel_title(ax, f"{caption}  {title}")
    ax.set_ylabel(axis_label(QUANTITIES[name], unit))
    ax.set_xlabel("time (s)")
    _save(fig, path)
    return True


def _controllers(folder: Path, time, signals, units, title: str) -> list[Path]:
    written = []
    for controller in sorted({n.split(".", 1)[0] for n in signals if n.endswith(".pitch_attitude_reference")}):
        if _sheet(folder / "controller.png", time, signals, units,
                  [([f"{controller}.pitch_attitude_reference", "Airframe.theta"], ["reference", "response"],
                    "pitch attitude θ"),
                   ([f"{controller}.bank_angle_reference", "Airframe.phi"], ["reference", "response"],
                    "bank angle φ")],
                  f"Closed loop ({controller}): reference vs response  {title}", columns=2):
            written.append(folder / "controller.png")
    return written


def _suite_jobs(folder: Path, time, signals, units, title: str, aircraft: str,
                drives: dict[str, str] | None, flat_track: bool = True) -> list:
    """The suite's plots as drawing jobs, in the order their files are listed."""
    from .drawing import Job

    jobs = [Job(file, lambda file=file, name=name, caption=caption: _drawn(
                folder / file, _document_figure, time, signals, units, name, caption, title))
            for file, name, caption in DOCUMENT_FIGURES if name in signals]
    jobs.append(Job("states.png", lambda: _drawn(
        folder / "states.png", _sheet, time, signals, units,
        [([f"Airframe.{s}"], None, quantity) for s, quantity in STATES.items()], f"The 22 states  {title}"),
        len(STATES)))
    jobs.append(Job("actuators.png", lambda: _drawn(
        folder / "actuators.png", _actuators, time, signals, units, title, aircraft, drives), 3 * len(CHANNELS)))
    turbulence = ([f"Environment.turbulence_{a}" for a in "uvw"] + [f"Environment.gust_{a}" for a in "pqr"])
    off = all(n not in signals or not np.any(signals[n]) for n in turbulence)
    jobs.append(Job("turbulence.png", lambda: _drawn(
        folder / "turbulence.png", _sheet, time, signals, units,
        [([f"Environment.turbulence_{a}"], None, f"turbulence velocity {a}_g") for a in "uvw"]
        + [([f"Environment.gust_{a}"], None, f"gust rate {a}_g") for a in "pqr"],
        ("Turbulence off: every component is zero" if off else "Turbulence (body axes)") + f"  {title}",
        3, "turbulence off" if off else ""), len(turbulence)))
    jobs.append(Job("sensors.png", lambda: _drawn(folder / "sensors.png", _sensors, time, signals, units, title),
                    18))
    jobs.append(Job("autopilot.png", lambda: _drawn(
        folder / "autopilot.png", _autopilot, time, signals, units, title), len(AUTOPILOT)))
    if flat_track and "Commands.course_command" in signals:
        jobs.append(Job("ground_track.png", lambda: _drawn(folder / "ground_track.png", _ground_track, signals, title)))
    jobs.append(Job("controller.png", lambda: _controllers(folder, time, signals, units, title), 2))
    return jobs


def _own_jobs(folder: Path, time, signals, units, title: str, drives: dict[str, str] | None,
              own: tuple[str, ...], taken: set[str]) -> list:
    """A sheet for each component not of the suite, under a name no other sheet has taken."""
    from .drawing import Job

    jobs, taken = [], set(taken)
    driven = {source: target for target, source in (drives or {}).items()}
    for name in own:
        sheet = folder / (f"{name}.png" if f"{name}.png".lower() not in taken else f"{name}_outputs.png")
        outputs = [n for n in signals if n.startswith(f"{name}.")][:OWN_SHEET_PANELS]
        if not outputs:
            continue  # nothing recorded: no sheet, and its name stays free
        taken.add(sheet.name.lower())
        jobs.append(Job(sheet.name, lambda sheet=sheet, name=name, outputs=outputs: _drawn(
            sheet, _sheet, time, signals, units,
            [([n], None, n.split(".", 1)[1] + (f" -> {driven[n]}" if n in driven else "")) for n in outputs],
            f"{name}: its outputs  {title}"), len(outputs)))
    return jobs
