"""Open-loop command profiles: functions of time in the units users think in, converted once to SI.

A profile is declared in a scenario as a table under [commands], keyed by channel and unit:

    [commands.elevator_deg]           # surfaces and nozzles in deg, thrust in N or kN
    type = "doublet"
    start = 1.0                       # s
    width = 0.5                       # s, duration of each half
    amplitude = 2.0                   # deg
    offset = "trim"                   # or a number in the key's unit; default: the channel's base

Types and their keys (times in s, values in the key's unit):
- constant:  value
- step:      start, amplitude                                   (offset + amplitude after start)
- pulse:     start, width, amplitude
- doublet:   start, width, amplitude                            (+a for width, -a for width)
- 3-2-1-1:   start, width, amplitude                            (+a 3w, -a 2w, +a w, -a w)
- sine:      amplitude, frequency (Hz), phase (deg), start
- chirp:     amplitude, f0, f1 (Hz), duration, start            (linear frequency sweep)
- table:     file (CSV: time,value rows, header optional), linearly interpolated, held at the ends

Every profile adds to an offset (default 0, or the scenario's base command for the channel).
"""
from __future__ import annotations

import csv
import math
from array import array
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from ...fmus.common.units import DEG
from .values import ScenarioError, number

# The largest command table read (file = "...csv"): a command every millisecond for 1000 s, and
# 64 bytes a row (two floats written in full take 50). Interpolated every step, a profile needs no
# finer sampling than the step.
TABLE_MAX_ROWS = 1_000_000
TABLE_MAX_BYTES = 64 * TABLE_MAX_ROWS
# Key suffix -> factor to SI and the SI unit.
UNIT_SUFFIXES: dict[str, tuple[float, str]] = {
    "deg": (DEG, "rad"),
    "rad": (1.0, "rad"),
    "N": (1.0, "N"),
    "kN": (1e3, "N"),
    "pct": (0.01, "1"),  # throttle in per cent of the lever's travel
}

PROFILE_KEYS: dict[str, dict[str, bool]] = {  # type -> key -> required
    "constant": {"value": True},
    "step": {"start": True, "amplitude": True},
    "pulse": {"start": True, "width": True, "amplitude": True},
    "doublet": {"start": True, "width": True, "amplitude": True},
    "3-2-1-1": {"start": True, "width": True, "amplitude": True},
    "sine": {"amplitude": True, "frequency": True, "phase": False, "start": False},
    "chirp": {"amplitude": True, "f0": True, "f1": True, "duration": True, "start": False},
    "table": {"file": True},
}
COMMON_KEYS = {"type", "offset"}
PROFILE_KEY_MEANINGS = {  # key -> (unit, meaning), for docs/scenarios.md; "key" = the table key's unit
    "type": ("-", "the profile's shape"),
    "offset": ("key", 'the level the profile adds to: a number, or "trim" (the default): the '
               "channel's base command"),
    "value": ("key", "the command's value"),
    "start": ("s", "when the profile starts, >= 0 (default 0 where optional)"),
    "width": ("s", "the duration of one segment, > 0"),
    "amplitude": ("key", "the deflection from the offset"),
    "frequency": ("Hz", "the sine's frequency"),
    "phase": ("deg", "the sine's phase at start (default 0)"),
    "f0": ("Hz", "the chirp's frequency at start"),
    "f1": ("Hz", "the chirp's frequency at start + duration"),
    "duration": ("s", "the chirp's length, > 0 (the offset before and after)"),
    "file": ("-", "a CSV file of time,value rows (relative to the scenario file), time increasing; "
             f"linearly interpolated, held at the ends; at most {TABLE_MAX_ROWS:,} rows and "
             f"{TABLE_MAX_BYTES // 10**6} MB"),
}


def split_unit(key: str) -> tuple[str, float, str]:
    """'elevator_deg' -> ('elevator', DEG, 'rad')."""
    base, _, suffix = key.rpartition("_")
    if not base or suffix not in UNIT_SUFFIXES:
        raise ScenarioError(f"commands.{key}: the key must end in a unit, one of "
                            f"{', '.join('_' + s for s in UNIT_SUFFIXES)} (e.g. elevator_deg, thrust_kN)")
    factor, si = UNIT_SUFFIXES[suffix]
    return base, factor, si


def _window(t: float, start: float, segments: list[tuple[float, float]]) -> float:
    """Value of a piecewise-constant sequence of (duration, level) starting at `start`."""
    if t < start:
        return 0.0
    edge = start
    for duration, level in segments:
        edge += duration
        if t < edge:
            return level
    return 0.0


def _window_at(times: np.ndarray, start: float, segments: list[tuple[float, float]]) -> np.ndarray:
    """_window at every time of `times`, each value bit-identical to _window's: the same edges,
    summed in the same order, the level of the first segment whose edge lies beyond t."""
    levels = np.zeros(len(times))
    lower = edge = start
    for duration, level in segments:
        edge += duration
        levels[(times >= lower) & (times < edge)] = level
        lower = edge
    return levels


@dataclass(frozen=True)
class Profile:
    """A command as a function of time (SI), built from one [commands.<key>] table."""

    channel: str
    unit: str
    function: Callable[[float], float]
    constant: float | None = None  # the value, when the profile is one for all t (the master
    #                                then writes it once, not every step)
    # The profile at every time of a numpy array, each value bit-identical to function's (only
    # IEEE arithmetic and comparisons: no sine, whose numpy and C-library values may differ in the
    # last bit); the master evaluates a block's commands with it. None: function, time by time.
    vector: Callable[[np.ndarray], np.ndarray] | None = None

    def __call__(self, t: float) -> float:
        return self.function(t)


def build_profile(key: str, spec: dict, base_dir: Path, base_value: float = 0.0) -> Profile:
    """Validate one [commands.<key>] table and return its SI profile.

    `base_value` (SI) is used when `offset` is "trim" or absent, so a doublet rides on the
    scenario's base command (for instance the document's elevator that holds alpha).
    """
    where = f"commands.{key}"
    channel, factor, si = split_unit(key)
    if not isinstance(spec, dict):
        raise ScenarioError(f"{where} = {spec!r}: expected a table with a 'type' key")
    kind = spec.get("type")
    if kind not in PROFILE_KEYS:
        raise ScenarioError(f"{where}.type = {kind!r}: expected one of {', '.join(PROFILE_KEYS)}")
    allowed = set(PROFILE_KEYS[kind]) | ({"type"} if kind == "constant" else COMMON_KEYS)
    for k in spec:
        if k not in allowed:
            raise ScenarioError(f"{where}.{k}: unknown key for type {kind!r}; allowed: {', '.join(sorted(allowed))}")
    for k, required in PROFILE_KEYS[kind].items():
        if required and k not in spec:
            raise ScenarioError(f"{where}: type {kind!r} needs the key {k!r}")

    offset_spec = spec.get("offset", "trim")
    offset = base_value if offset_spec == "trim" else number(f"{where}.offset", spec["offset"]) * factor
    num = lambda k, d=None: number(f"{where}.{k}", spec.get(k, d))  # noqa: E731

    if kind == "constant":
        value = num("value") * factor
        return Profile(channel, si, lambda t: value, constant=value)
    if kind == "table":
        times, values = _read_table(where, base_dir / str(spec["file"]))
        values = values * factor
        return Profile(channel, si, lambda t: offset + float(np.interp(t, times, values)),
                       vector=lambda t: offset + np.interp(t, times, values))

    amplitude = num("amplitude") * factor
    start = num("start", 0.0)
    if start < 0:
        raise ScenarioError(f"{where}.start = {start}: expected >= 0 s")
    if kind in ("pulse", "doublet", "3-2-1-1"):
        width = num("width")
        if width <= 0:
            raise ScenarioError(f"{where}.width = {width}: expected > 0 s")
        pattern = {"pulse": [(1, 1)], "doublet": [(1, 1), (1, -1)],
                   "3-2-1-1": [(3, 1), (2, -1), (1, 1), (1, -1)]}[kind]
        segments = [(n * width, s * amplitude) for n, s in pattern]
        return Profile(channel, si, lambda t: offset + _window(t, start, segments),
                       vector=lambda t: offset + _window_at(t, start, segments))
    if kind == "step":
        return Profile(channel, si, lambda t: offset + (amplitude if t >= start else 0.0),
                       vector=lambda t: offset + np.where(t >= start, amplitude, 0.0))
    if kind == "sine":
        omega = 2 * math.pi * num("frequency")
        phase = num("phase", 0.0) * DEG
        return Profile(channel, si, lambda t: offset + (amplitude * math.sin(omega * (t - start) + phase)
                                                        if t >= start else 0.0))
    # chirp: linear sweep f0 -> f1 over `duration`, phase = 2 pi (f0 tau + (f1 - f0) tau^2 / (2 T))
    f0, f1, duration = num("f0"), num("f1"), num("duration")
    if duration <= 0:
        raise ScenarioError(f"{where}.duration = {duration}: expected > 0 s")

    def chirp(t: float) -> float:
        tau = t - start
        if tau < 0 or tau > duration:
            return offset
        return offset + amplitude * math.sin(2 * math.pi * (f0 * tau + (f1 - f0) * tau**2 / (2 * duration)))

    return Profile(channel, si, chirp)


def _read_table(where: str, path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of a CSV command table; any damage is a ScenarioError naming the key, the
    file, the line and the problem (the file may come from anywhere). Its size is bounded
    (TABLE_MAX_BYTES, TABLE_MAX_ROWS) before it is read and while it is: a file that grows as it
    is read stops at the row limit; a line is at most the csv module's field limit (128 KiB)."""
    if not path.is_file():
        raise ScenarioError(f"{where}.file = {str(path)!r}: no such file")
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise ScenarioError(f"{where}.file: {path.name}: cannot read: {exc}") from None
    if size > TABLE_MAX_BYTES:
        raise ScenarioError(f"{where}.file: {path.name} is {size} bytes, more than the {TABLE_MAX_BYTES} "
                            f"a command table may hold ({TABLE_MAX_ROWS} rows); sample it more coarsely")
    times, values = array("d"), array("d")
    try:
        with open(path, newline="", encoding="utf-8") as f:
            for i, row in enumerate(csv.reader(f)):
                if not row or row[0].strip().startswith("#"):
                    continue
                try:
                    t, v = float(row[0]), float(row[1])
                except (ValueError, IndexError):
                    if i == 0:
                        continue  # a header row
                    raise ScenarioError(f"{where}.file: line {i + 1} of {path.name} is not "
                                        "'time,value'") from None
                if not (math.isfinite(t) and math.isfinite(v)):
                    raise ScenarioError(f"{where}.file: line {i + 1} of {path.name}: time and value "
                                        "must be finite numbers")
                if len(times) == TABLE_MAX_ROWS:
                    raise ScenarioError(f"{where}.file: {path.name} has more than the {TABLE_MAX_ROWS} "
                                        f"rows a command table may hold (line {i + 1}); sample it more "
                                        f"coarsely")
                times.append(t)
                values.append(v)
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ScenarioError(f"{where}.file: {path.name}: cannot read: {exc}") from None
    if len(times) < 2:
        raise ScenarioError(f"{where}.file: {path.name} needs at least two 'time,value' rows")
    times, values = np.frombuffer(times), np.frombuffer(values)
    if np.any(np.diff(times) <= 0):
        raise ScenarioError(f"{where}.file: times in {path.name} must increase strictly")
    return times, values
