"""The run plots show what they compare: checked by what is drawn (lines, styles, labels, axis
limits), on synthetic runs whose signals are known exactly."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from f16sim.orchestrator.io import plots
from f16sim.orchestrator.cli import main

DT = 0.001
TIME = np.arange(0.0, 10.0 + DT / 2, DT)  # 10 001 samples, as a 10 s run at 1 ms
DEG = math.pi / 180


def lagged(command: np.ndarray, tau: float = 0.05) -> np.ndarray:
    """A first-order lag of the command (exact ZOH recursion): a position that trails it."""
    a = math.exp(-DT / tau)
    out = np.empty_like(command)
    out[0] = command[0]
    for k in range(1, len(command)):
        out[k] = a * out[k - 1] + (1 - a) * command[k - 1]
    return out


def doublet(start=2.0, width=0.5, amplitude=2 * DEG, offset=-2.3 * DEG) -> np.ndarray:
    return offset + amplitude * (((TIME >= start) & (TIME < start + width)).astype(float)
                                 - ((TIME >= start + width) & (TIME < start + 2 * width)))


def run_signals(closed_loop=False, aircraft="document", turbulence=True):
    """A run's recorded signals with the suite's names and units."""
    rng = np.random.default_rng(1)
    signals, units = {}, {}

    def add(name, values, unit):
        signals[name], units[name] = np.asarray(values, dtype=float), unit

    pilot = {c: np.zeros_like(TIME) for c in plots.CHANNELS}
    pilot["elevator"] = doublet()
    pilot["thrust"] = np.full_like(TIME, 1.0 if aircraft == "nasa_f16" else 13590.0)
    for c, values in pilot.items():
        add(f"Commands.{c}", values, "N" if c == "thrust" else "rad")
    add("Commands.throttle", np.where(TIME < 5, 0.4, 0.5) if aircraft == "nasa_f16" else 0 * TIME, "1")
    received = dict(pilot)
    if closed_loop:  # the controller adds its own, different command on top of the pilot's
        for c in ("aileron", "elevator", "rudder"):
            received[c] = pilot[c] + 0.5 * DEG * np.sin(2 * math.pi * 0.7 * TIME)
            add(f"Controller.{c}_cmd", received[c], "rad")
        for c in ("nozzle_yaw", "nozzle_pitch", "thrust"):
            add(f"Controller.{c}_cmd", received[c], "N" if c == "thrust" else "rad")
        add("Controller.pitch_attitude_reference", np.full_like(TIME, 3 * DEG), "rad")
        add("Controller.bank_angle_reference", np.zeros_like(TIME), "rad")
    for c, values in received.items():
        add(f"Actuators.{c}", lagged(values), "N" if c == "thrust" else "rad")
    for state, unit in (("airspeed", "m/s"), ("alpha", "rad"), ("beta", "rad"), ("flight_path_angle", "rad"),
                        ("velocity_bank_angle", "rad"), ("course_angle", "rad"), ("p", "rad/s"),
                        ("q", "rad/s"), ("r", "rad/s"), ("phi", "rad"), ("theta", "rad"), ("psi", "rad"),
                        ("q0", "1"), ("q1", "1"), ("q2", "1"), ("q3", "1"), ("x_N", "m"), ("y_E", "m"),
                        ("z_D", "m"), ("u", "m/s"), ("v", "m/s"), ("w", "m/s")):
        add(f"Airframe.{state}", np.sin(TIME + len(state)), unit)
    add("Airframe.altitude", 1000 + 10 * TIME, "m")
    for a in "xyz":
        add(f"Airframe.thrust_force_{a}", {"x": 8000.0, "y": 0.0, "z": -600.0}[a] + 0 * TIME, "N")
        truth = np.sin(3 * TIME) + (9.81 if a == "z" else 0)
        add(f"Airframe.specific_force_{a}", truth, "m/s2")
        add(f"Sensors.specific_force_{a}_measured", truth + 0.02 + 0.3 * rng.standard_normal(len(TIME)), "m/s2")
        add(f"Sensors.accel_bias_{a}_truth", np.full_like(TIME, 0.02), "m/s2")
        add(f"Sensors.angular_rate_{a}_measured", signals[f"Airframe.{'pqr'['xyz'.index(a)]}"]
            + 0.01 * rng.standard_normal(len(TIME)), "rad/s")
        add(f"Sensors.gyro_bias_{a}_truth", np.zeros_like(TIME), "rad/s")
    for a in "uvw":
        add(f"Environment.turbulence_{a}", rng.standard_normal(len(TIME)) if turbulence else 0 * TIME, "m/s")
    for a in "pqr":
        add(f"Environment.gust_{a}", 0.01 * rng.standard_normal(len(TIME)) if turbulence else 0 * TIME, "rad/s")
    return signals, units


@pytest.fixture
def drawn(monkeypatch):
    """file name -> the figure as it was saved (kept open for inspection): drawn in this process."""
    monkeypatch.setenv("F16SIM_PLOT_WORKERS", "1")
    figures = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path: figures.__setitem__(path.name, fig))
    yield figures
    for fig in figures.values():
        plots.plt.close(fig)


def visible_axes(fig):
    return [ax for ax in fig.axes if ax.get_visible()]


def row(fig, ylabel):
    """The actuators sheet's three panels of the channel whose first panel has this y label."""
    axes = visible_axes(fig)
    first = next(i for i, ax in enumerate(axes) if ax.get_ylabel() == ylabel)
    return axes[first:first + 3]


def full_line(ax, reference: np.ndarray):
    """The drawn line of `ax` whose data is the reference signal, enveloped at the panel's time
    range and pixels (test_the_drawn_envelope_spans_each_pixel_columns_minimum_to_maximum)."""
    t, v = plots.envelope(TIME, reference, ax.get_xlim(), plots.panel_pixels(ax))
    for line in ax.get_lines():
        if len(line.get_ydata()) == len(v) and np.allclose(line.get_ydata(), v):
            assert np.array_equal(line.get_xdata(), t)
            return line
    raise AssertionError(f"no line with the reference data in {ax.get_ylabel()!r}")


def test_actuators_command_on_top_a_zoom_on_the_manoeuvre_and_the_tracking_error(tmp_path, drawn):
    signals, units = run_signals()
    plots.write_plots(tmp_path, TIME, signals, units, title="doublet")
    fig = drawn["actuators.png"]
    whole, zoom, error = row(fig, "elevator δe (deg)")
    command, position = np.degrees(signals["Commands.elevator"]), np.degrees(signals["Actuators.elevator"])
    for ax in (whole, zoom):
        c, p = full_line(ax, command), full_line(ax, position)
        assert c.get_linestyle() == "--" and p.get_linestyle() == "-"
        assert c.get_zorder() > p.get_zorder() and c.get_color() != p.get_color()  # drawn over it
    assert whole.get_xlim()[0] <= 0.0 and whole.get_xlim()[1] >= 10.0
    low, high = zoom.get_xlim()  # the doublet's edges at 2, 2.5 and 3 s, and its settling
    assert 1.0 < low < 2.0 and 3.2 < high < 5.0
    assert error.get_xlim() == zoom.get_xlim()
    full_line(error, position - command)  # the lag: the error the eye cannot see on 10 s
    assert error.get_ylabel() == "position - command (deg)"
    # The held channels are named with their value instead of flat panels.
    assert len(visible_axes(fig)) == 3
    assert "held constant: aileron 0 deg" in fig._suptitle.get_text()
    assert "thrust 13590 N" in fig._suptitle.get_text()
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert labels == ["position", "command: the pilot's, Commands.<channel>"]


def test_actuators_in_closed_loop_draw_the_controllers_command(tmp_path, drawn):
    signals, units = run_signals(closed_loop=True)
    plots.write_plots(tmp_path, TIME, signals, units, title="closed")
    fig = drawn["actuators.png"]
    whole, _, error = row(fig, "elevator δe (deg)")
    received = np.degrees(signals["Controller.elevator_cmd"])
    assert full_line(whole, received).get_linestyle() == "--"
    full_line(error, np.degrees(signals["Actuators.elevator"]) - received)
    with pytest.raises(AssertionError):  # the pilot's command is not what is drawn
        full_line(whole, np.degrees(signals["Commands.elevator"]))
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert "command: the controller's output Controller.<channel>_cmd (closed loop)" in labels
    assert {"aileron δa (deg)", "rudder δr (deg)"} <= {ax.get_ylabel() for ax in fig.axes}
    # The closed-loop sheet: reference dashed over the response.
    pitch = next(ax for ax in drawn["controller.png"].axes if ax.get_title() == "pitch attitude θ (deg)")
    assert full_line(pitch, np.degrees(signals["Controller.pitch_attitude_reference"])).get_linestyle() == "--"


def test_actuators_for_nasa_f16_show_throttle_and_engine_thrust_not_the_thrust_channel(tmp_path, drawn):
    signals, units = run_signals(aircraft="nasa_f16")
    plots.write_plots(tmp_path, TIME, signals, units, title="nasa", aircraft="nasa_f16")
    fig = drawn["actuators.png"]
    ylabels = [ax.get_ylabel() for ax in visible_axes(fig)]
    assert "thrust T (N)" not in ylabels and "thrust" not in fig._suptitle.get_text()
    throttle = next(ax for ax in fig.axes if ax.get_ylabel() == "throttle command (%)")
    full_line(throttle, 100 * signals["Commands.throttle"])
    engine = next(ax for ax in fig.axes if ax.get_ylabel() == "engine thrust |T| (kN)")
    full_line(engine, np.full_like(TIME, math.hypot(8000.0, 600.0) / 1e3))  # |(T_x, T_y, T_z)|
    assert engine.get_xlim()[1] >= 10.0  # the whole run, not the zoom


def test_sensors_reading_on_top_and_measured_minus_truth_split_into_lag_and_the_rest(tmp_path, drawn):
    """The reading is drawn over the truth (the truth a wide light band under it). measured - truth
    is drawn as its two parts: the lag, truth(t - tau) - truth with tau fitted, and the rest,
    measured - truth(t - tau). Reference: readings made as the truth delayed by a known 15 ms
    (a whole number of samples: np.interp is then exact) plus bias and white noise of sigma
    0.05 m/s^2. The least-squares delay of a signal u in white noise has the standard deviation
    sigma / (rms(u') sqrt(N)) (linearised: the residual changes by u' dtau); the fit must land
    within 4 of them plus its grid step (a tenth of the sample interval)."""
    signals, units = run_signals()
    lag, SIGMA = 0.015, 0.05
    for a in "xyz":
        truth = signals[f"Airframe.specific_force_{a}"]
        bias = signals[f"Sensors.accel_bias_{a}_truth"]
        noise = SIGMA * np.random.default_rng(7).standard_normal(len(TIME))
        signals[f"Sensors.specific_force_{a}_measured"] = np.interp(TIME - lag, TIME, truth) + bias + noise
    plots.write_plots(tmp_path, TIME, signals, units, title="imu")
    fig = drawn["sensors.png"]
    assert all(ax.get_legend() is None for ax in fig.axes)
    assert [t.get_text() for t in fig.legends[0].get_texts()] == [
        "measured", "truth", "lag: truth(t - τ) - truth",
        "the rest: measured - truth(t - τ) (noise, bias, scale factor)", "bias (truth)"]
    titles = {ax.get_title(): ax for ax in fig.axes}
    assert len(titles) == 18
    for a in "xyz":
        truth_values = signals[f"Airframe.specific_force_{a}"]
        measured_values = signals[f"Sensors.specific_force_{a}_measured"]
        spread = SIGMA / (np.sqrt(np.mean(np.gradient(truth_values, TIME) ** 2)) * np.sqrt(len(TIME)))
        assert plots.fitted_lag(TIME, truth_values, measured_values) == pytest.approx(lag, abs=4 * spread + DT / 10)
        ax = titles[f"specific force f_{a} (m/s2)"]
        truth = full_line(ax, truth_values)
        measured = full_line(ax, measured_values)
        assert measured.get_zorder() > truth.get_zorder() and measured.get_linewidth() < truth.get_linewidth()
        delayed = np.interp(TIME - plots.fitted_lag(TIME, truth_values, measured_values), TIME, truth_values)
        lag_panel = next(t for t in titles if t.startswith(f"f_{a} lag, τ = 15."))
        full_line(titles[lag_panel], delayed - truth_values)
        rest = titles[f"f_{a} noise and bias (m/s2)"]
        full_line(rest, measured_values - delayed)
        full_line(rest, signals[f"Sensors.accel_bias_{a}_truth"])
    # the gyro readings of run_signals have no lag (truth + noise of 0.01 rad/s): tau within the
    # spread of its estimate, about 0.1 ms here
    assert any(t.startswith("ω_y (q) lag, τ = 0.") for t in titles)
    full_line(titles["angular rate ω_y (q) (deg/s)"], np.degrees(signals["Airframe.q"]))


def test_the_fitted_lag_of_a_constant_truth_is_zero():
    assert plots.fitted_lag(TIME, np.full_like(TIME, 9.81), 9.81 + np.sin(TIME)) == 0.0


def test_states_readable_titles_with_units_and_time_under_every_column(tmp_path, drawn):
    signals, units = run_signals()
    plots.write_plots(tmp_path, TIME, signals, units, title="states")
    fig = drawn["states.png"]
    axes = visible_axes(fig)
    titles = [ax.get_title() for ax in axes]
    assert len(titles) == 22
    for title in ("flight-path angle γ (deg)", "north position x_N (m)", "quaternion q0 (-)",
                  "roll rate p (deg/s)", "airspeed V (m/s)"):
        assert title in titles
    assert not any("_angle" in t or "(1)" in t for t in titles)
    # Every column's lowest panel carries the time axis with its tick labels.
    columns = {}
    for ax in axes:
        columns.setdefault(round(ax.get_position().x0, 3), []).append(ax)
    assert len(columns) == 3
    for column in columns.values():
        lowest = min(column, key=lambda ax: ax.get_position().y0)
        assert lowest.get_xlabel() == "time (s)"
        assert lowest.xaxis.get_tick_params()["labelbottom"] is True
        assert all(ax.get_xlabel() == "" for ax in column if ax is not lowest)
    assert fig._suptitle.get_text() == "The 22 states  states"


@pytest.mark.parametrize("file, ylabel", [
    ("fig06_alpha.png", "angle of attack α (deg)"), ("fig07_yaw_rate.png", "yaw rate r (deg/s)"),
    ("fig08_pitch_rate.png", "pitch rate q (deg/s)"), ("fig09_body_w.png", "body velocity w (m/s)"),
    ("fig10_altitude.png", "altitude h (m)")])
def test_document_figures_name_the_quantity_on_the_y_axis(tmp_path, drawn, file, ylabel):
    signals, units = run_signals()
    plots.write_plots(tmp_path, TIME, signals, units, title="doc")
    assert drawn[file].axes[0].get_ylabel() == ylabel


def test_turbulence_off_is_said_in_the_figure_and_on_is_not(tmp_path, drawn):
    signals, units = run_signals(turbulence=False)
    plots.write_plots(tmp_path, TIME, signals, units, title="calm")
    fig = drawn["turbulence.png"]
    assert fig._suptitle.get_text().startswith("Turbulence off")
    assert sum(t.get_text() == "turbulence off" for ax in fig.axes for t in ax.texts) == 6
    signals, units = run_signals(turbulence=True)
    plots.write_plots(tmp_path, TIME, signals, units, title="rough")
    fig = drawn["turbulence.png"]
    assert fig._suptitle.get_text().startswith("Turbulence (body axes)")
    assert not any(ax.texts for ax in fig.axes)


def test_plot_of_a_run_folder_is_titled_with_its_scenario_and_knows_its_aircraft(tmp_path, drawn):
    signals, units = run_signals(aircraft="nasa_f16")
    folder = tmp_path / "20260101T000000-some-folder-name"
    folder.mkdir()
    names = ["Airframe.alpha", "Commands.throttle", "Commands.elevator", "Actuators.elevator",
             *(f"Airframe.thrust_force_{a}" for a in "xyz")]
    rows = np.column_stack([TIME[::10], *(signals[n][::10] for n in names)])
    with open(folder / "timeseries.csv", "w") as f:
        f.write(",".join(["time", *names]) + "\n" + ",".join(["s", *(units[n] for n in names)]) + "\n")
        np.savetxt(f, rows, delimiter=",", fmt="%.17g")
    (folder / "run.json").write_text(json.dumps(
        {"scenario": {"name": "my-scenario", "parameters": {"Airframe": {"aircraft": "nasa_f16"}}}}))
    assert main(["plot", str(folder)]) == 0
    assert "my-scenario" in drawn["fig06_alpha.png"].axes[0].get_title()
    assert "some-folder-name" not in drawn["fig06_alpha.png"].axes[0].get_title()
    assert any(ax.get_ylabel() == "throttle command (%)" for ax in drawn["actuators.png"].axes)


def test_the_envelope_keeps_every_extreme_and_the_picture():
    rng = np.random.default_rng(3)
    time = np.arange(50_001) * 1e-3
    values = np.cumsum(rng.standard_normal(len(time)))
    values[12_345] += 1e3  # a one-sample spike between two pixels must still be drawn
    t, v = plots.envelope(time, values)
    assert len(v) <= 2 * plots.ENVELOPE_BUCKETS + 50 and np.all(np.diff(t) >= 0)
    assert v.max() == values.max() and v.min() == values.min()
    # Every kept point is a sample of the signal, at its own time.
    index = np.searchsorted(time, t)
    assert np.array_equal(values[index], v)
    # Over any stretch of two pixel columns (the default: ENVELOPE_BUCKETS columns over the data's
    # time range widened by matplotlib's 5 % margin), the drawn extremes are the signal's.
    left, right = time[0] - 0.05 * time[-1], time[-1] * 1.05
    column = np.floor((time - left) * (plots.ENVELOPE_BUCKETS / (right - left)))
    for start in range(0, 50_000, 2_500):
        stretch = (column >= column[start]) & (column < column[start] + 2)
        inside = (t >= time[stretch][0]) & (t <= time[stretch][-1])
        assert v[inside].max() == values[stretch].max()
        assert v[inside].min() == values[stretch].min()
    short = np.arange(100.0)
    assert plots.envelope(short, short)[1] is short  # nothing to thin out


@pytest.mark.parametrize("seed", range(5))
def test_every_pixel_columns_minimum_and_maximum_are_kept_and_nothing_else_in_view(seed):
    """Random signals (a random walk, one-sample spikes), views and panel placements: per pixel
    column, computed here from the view and the panel's pixels, the kept samples' extremes are
    the data's exactly; every kept point is a sample at its own time, in time order; in a zoom
    only the nearest sample beyond each side stays, besides the first and the last."""
    rng = np.random.default_rng(seed)
    time = np.sort(rng.uniform(0.0, 60.0, 20_000))
    values = np.cumsum(rng.standard_normal(len(time)))
    values[rng.integers(0, len(time), 20)] += rng.choice([-1e3, 1e3], 20)
    zoom = seed % 2 == 1
    view = (rng.uniform(5, 20), rng.uniform(30, 50)) if zoom else (-3.0, 63.0)
    pixels = (rng.uniform(50, 120), rng.uniform(200, 700))
    t, v = plots.envelope(time, values, view, pixels)
    assert len(v) <= 2 * pixels[1] + 8 and np.all(np.diff(t) > 0)
    index = np.searchsorted(time, t)
    assert np.array_equal(time[index], t) and np.array_equal(values[index], v)
    inside = (time >= view[0]) & (time <= view[1])
    column = np.floor(pixels[0] + (time - view[0]) / (view[1] - view[0]) * pixels[1])
    kept_column = column[index]
    for c in np.unique(column[inside]):
        data = values[inside & (column == c)]
        drawn = v[(kept_column == c) & (t >= view[0]) & (t <= view[1])]
        assert drawn.min() == data.min() and drawn.max() == data.max(), c
    outside = (t < view[0]) | (t > view[1])
    assert outside.sum() <= 4  # the first and last samples, the nearest beyond each side


def test_the_drawn_envelope_spans_each_pixel_columns_minimum_to_maximum(tmp_path, drawn):
    """On the saved sheets, by matplotlib's own transform at the image's resolution: in every pixel
    column of a panel the drawn line reaches the recorded signal's minimum and maximum there, and
    a zoom panel is drawn at its own resolution, not the whole run's."""
    signals, units = run_signals()
    plots.write_plots(tmp_path, TIME, signals, units)
    checked = 0
    for name in ("states.png", "actuators.png", "sensors.png"):
        fig = drawn[name]
        fig.set_dpi(plots.DPI)
        fig.canvas.draw()
        for ax in visible_axes(fig):
            low, high = ax.get_xlim()
            for line in ax.get_lines():
                t, v = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
                full = next((s for s in signals.values() if len(s) == len(TIME) and np.array_equal(
                    np.interp(t, TIME, s), v)), None)
                if full is None or line.get_transform() != ax.transData:
                    continue  # a derived line (a difference, degrees: checked by full_line), axhline
                inside = (TIME >= low) & (TIME <= high)
                x = ax.transData.transform(np.column_stack([TIME, full]))[:, 0]
                column = np.floor(x)
                drawn_column = np.floor(ax.transData.transform(np.column_stack([t, v]))[:, 0])
                shown = (t >= low) & (t <= high)
                # A sample within a millionth of a pixel of a column's edge is in either column,
                # as rounding goes: those two columns are not compared.
                edge = column[inside & (x - column < 1e-6)]
                for c in np.setdiff1d(np.unique(column[inside]), np.r_[edge, edge - 1]):
                    data = full[inside & (column == c)]
                    line_part = v[shown & (drawn_column == c)]
                    assert line_part.min() == data.min() and line_part.max() == data.max(), (name, c)
                checked += 1
    assert checked >= 10


def test_ticks_are_the_default_round_values_inside_each_panel(tmp_path, drawn):
    """matplotlib builds a tick for every value its locator returns, drawn or not; the plots' locator
    (plots.TicksInView) returns only those inside the panel. On the time axis they are exactly the
    ticks of matplotlib's default locator that fall inside the panel (the picture is unchanged); on
    a y axis at most Y_TICKS + 1, inside the panel; and no tick is built beyond those."""
    from matplotlib.ticker import AutoLocator

    signals, units = run_signals()
    plots.write_plots(tmp_path, TIME, signals, units)
    for name, fig in drawn.items():
        fig.canvas.draw()
        for ax in visible_axes(fig):
            low, high = ax.get_xlim()
            default = AutoLocator()
            default.set_axis(ax.xaxis)
            expected = default.tick_values(low, high)
            assert np.array_equal(ax.get_xticks(), expected[(expected >= low) & (expected <= high)]), name
            y_low, y_high = sorted(ax.get_ylim())
            y = ax.get_yticks()
            assert 2 <= len(y) <= plots.Y_TICKS + 1 and y.min() >= y_low and y.max() <= y_high, name
            assert len(ax.xaxis.majorTicks) == len(ax.get_xticks()), name
            assert len(ax.yaxis.majorTicks) == len(y), name


def round_earth_signals():
    """run_signals with the Airframe's geodetic outputs: a track north-east from (0.5, 0.2) rad."""
    signals, units = run_signals(turbulence=False)
    for name, values in (("latitude", 0.5 + 1e-5 * TIME), ("longitude", 0.2 + 2e-5 * TIME)):
        signals[f"Airframe.{name}"], units[f"Airframe.{name}"] = values, "rad"
    return signals, units


def test_a_round_earth_run_gets_a_ground_track_and_the_altitude_a_flat_one_does_not(tmp_path, drawn):
    signals, units = round_earth_signals()
    plots.write_plots(tmp_path, TIME, signals, units, title="round", earth_model="flat")
    assert "ground_track.png" not in drawn
    written = plots.write_plots(tmp_path, TIME, signals, units, title="round", earth_model="wgs84")
    assert tmp_path / "ground_track.png" in written
    track, height = visible_axes(drawn["ground_track.png"])
    line = track.get_lines()[0]  # latitude over longitude, in deg
    assert np.allclose(line.get_xdata(), np.degrees(signals["Airframe.longitude"]))
    assert np.allclose(line.get_ydata(), np.degrees(signals["Airframe.latitude"]))
    assert track.get_xlabel() == "longitude (deg)" and "latitude" in track.get_ylabel()
    full_line(height, signals["Airframe.altitude"])


def test_a_nesc_scenario_is_drawn_over_nasas_results_in_si(tmp_path, drawn):
    """A folder of NASA's results (English units, as published): scenario nesc-09 is drawn over
    them, converted to the run's units (1000 ft = 304.8 m, deg as deg); another scenario is not."""
    nasa = tmp_path / "nasa"
    nasa.mkdir()
    nasa_time = np.arange(0.0, 10.05, 0.1)
    columns = {"time": nasa_time, "altitudeMsl_ft": 1000.0 + 10.0 * nasa_time,
               "latitude_deg": 0 * nasa_time, "longitude_deg": 0.01 * nasa_time,
               "eulerAngle_deg_Roll": 0 * nasa_time, "eulerAngle_deg_Pitch": 0.5 + 0 * nasa_time,
               "eulerAngle_deg_Yaw": 90 + 0 * nasa_time, "bodyAngularRateWrtEi_deg_s_Roll": 0 * nasa_time,
               "bodyAngularRateWrtEi_deg_s_Pitch": -0.004 + 0 * nasa_time,
               "bodyAngularRateWrtEi_deg_s_Yaw": 0 * nasa_time}
    lines = [",".join(columns)] + [",".join(repr(float(v[k])) for v in columns.values())
                                   for k in range(len(nasa_time))]
    (nasa / "Atmos_09_sim_01.csv").write_text("\n".join(lines) + "\n")
    signals, units = round_earth_signals()
    plots.write_plots(tmp_path, TIME, signals, units, title="document", nasa_results=nasa)
    assert "nasa_results.png" not in drawn
    written = plots.write_plots(tmp_path, TIME, signals, units, title="nesc-09", earth_model="wgs84",
                                nasa_results=nasa)
    assert tmp_path / "nasa_results.png" in written
    altitude = visible_axes(drawn["nasa_results.png"])[0]
    assert altitude.get_title() == "altitude h (m)"
    theirs = altitude.get_lines()[0]
    assert np.allclose(theirs.get_ydata(), 0.3048 * (1000.0 + 10.0 * nasa_time))
    full_line(altitude, signals["Airframe.altitude"])
    pitch = visible_axes(drawn["nasa_results.png"])[4]
    assert pitch.get_title() == "pitch angle θ (deg)"
    assert np.allclose(pitch.get_lines()[0].get_ydata(), 0.5)
