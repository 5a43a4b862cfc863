"""The one CSV reader: drive cycles, logged trips and measured runs (speed with battery voltage and
current), with the repair of logged files, the grade from a logged altitude, positions, the ambient
temperature, GPX tracks (:func:`read_gpx`), and the cycle writer.

Grade from a logged altitude (``elevation_m``)
----------------------------------------------
Logged altitude (GPS, barometric or map-matched) jitters by tenths of a metre, moves while the car
stands, comes in steps of the logger's resolution and now and then jumps. Differencing it sample by
sample gives grades steeper than any road. The reader therefore derives the grade in four steps,
each one reported in the cycle's ``source`` (:func:`repair_note` gives the line the commands print):

1. **Jumps.** An altitude change between two samples, while moving, larger than
   :data:`ALTITUDE_JUMP_M` plus :data:`MAX_ROAD_GRADE` times the distance travelled is no road
   (a tunnel, where the logger holds its altitude and finds it again at the far end, or a spike):
   it is spread over :data:`ALTITUDE_JUMP_SPREAD_M` of road centred on it (the jumps' offset
   averaged over that window, as in step 3), so the trip's net climb is kept exactly and a spike
   that goes up and comes back leaves only a bump of its height times its length over the
   window; the note says how many, the largest and their net. With or without ``repair``.
2. **Standstill.** Altitude changes over intervals in which the vehicle stands (both speeds below
   :data:`STANDSTILL_SPEED_M_PER_S`) are ignored, however large: a standing car does not climb.
3. **Smoothing over distance.** The altitude, as a function of the distance travelled (piecewise
   linear between samples), is averaged over a window of ``grade_smoothing_m`` metres of road
   centred on each sample (default :data:`DEFAULT_GRADE_SMOOTHING_M`). Beyond the trip's ends the
   profile is continued by point reflection about its end points, so the window keeps its
   length, a constant slope stays exact and the net climb of the trip is kept exactly.
   ``grade_smoothing_m=0`` uses the altitude as logged.
4. **Bound.** The grade of each interval is ``arcsin(d_smoothed_altitude / d_distance)`` (the
   distance is along the road), given to the sample that starts it and carried over intervals
   without movement. A smoothed profile steeper than vertical is refused; grades steeper than
   :data:`MAX_ROAD_GRADE` (rise over run) are clipped to it, and the note says how many samples.

Without ``elevation_m`` none of this applies (``grade`` and ``grade_rad`` are taken as given).

Blank cells
-----------
Without ``repair`` a blank cell is refused, except in the two slowly varying channels a logger
writes beside the trace, ``elevation_m`` and ``ambient_temperature_c``: there a blank is filled
by linear interpolation in time over gaps up to :data:`DEFAULT_MAX_GAP_S` (longer gaps and gaps at
an end are refused) and the note says so. ``repair=True`` fills every column of the trace.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tractive._checks import as_finite_array, check_flag, check_scalar, keyword_hints, printable, suggest
from tractive._files import as_path, atomic_write, describe_path, os_error, special_file_kind
from tractive.cycles.cycle import (
    AMBIENT_COLUMN,
    AMBIENT_TEMPERATURE_RANGE_C,
    GRADE_COLUMNS,
    LATITUDE_COLUMN,
    LONGITUDE_COLUMN,
    SPEED_COLUMNS,
    TIME_COLUMN,
    HALF_PI,
    DriveCycle,
    checked_vector,
    read_only_array,
)
from tractive.errors import InvalidInputError
from tractive.units import M_PER_S_PER_KMH

__all__ = [
    "read_cycle_csv",
    "write_cycle_csv",
    "repair_note",
    "check_grade_smoothing",
    "parse_cycle",
    "DEFAULT_MAX_GAP_S",
    "MeasuredRun",
    "read_measured_csv",
    "check_current_sign",
    "CURRENT_SIGNS",
    "MEASURED_COLUMNS",
    "HVAC_COLUMNS",
    "read_gpx",
    "DEFAULT_GRADE_SMOOTHING_M",
    "MAX_ROAD_GRADE",
    "ALTITUDE_JUMP_M",
    "ALTITUDE_JUMP_SPREAD_M",
    "STANDSTILL_SPEED_M_PER_S",
    "POSITION_DISTANCE_RTOL",
    "POSITION_DISTANCE_ATOL_M",
    "EARTH_RADIUS_M",
    "haversine_m",
]

# Two speed columns of one file agree if they differ by at most this much (m/s) plus the relative
# part below. The built-in files give km/h to 4 decimals and m/s to 5 (difference <= 5e-6 m/s);
# 0.01 m/s (0.036 km/h) also covers user files rounded to 2 decimals, while a unit mix-up (a factor
# 3.6) or a different trace is caught.
_SPEED_AGREE_ATOL = 0.01
_SPEED_AGREE_RTOL = 1e-3

#: Default length [m] of road over which a logged altitude is averaged before the grade is taken
#: from it. On the BMW i3 trips the project develops with (docs/real-roads.md), whose altitude
#: ramps with time rather than distance, the steepest grade falls from 8-18 % (5 m) to 1-3 % as
#: the window grows to 100-150 m and changes little beyond, while the total climb and the
#: simulated trip energy change by under 3 % and 0.2 % between 5 and 300 m
#: (docs/figures/real-roads/grade_smoothing.png). 150 m is also shorter than the vertical curves
#: of roads built for 50 km/h and more, so real crests and dips are kept.
DEFAULT_GRADE_SMOOTHING_M = 150.0
#: Steepest grade (rise over run) a road is taken to have. The steepest public streets (Baldwin
#: Street, Dunedin; Ffordd Pen Llech, Harlech) reach about 35 % over a few tens of metres; mountain
#: passes and motorways stay below 20 % and 8 %. Averaged over the default smoothing length
#: nothing driven exceeds 30 %; a steeper grade is an artefact and is clipped (and reported).
MAX_ROAD_GRADE = 0.30
#: Steepest grade a cycle file's ``grade`` column (rise over run) may give (45 degrees): beyond any
#: road, so a larger value is a percentage, refused.
MAX_GRADE_COLUMN = 1.0
#: Steepest angle a cycle file's ``grade_rad`` column may give [rad]: the same 45 degrees (100 %),
#: so a grade logged in degrees (3 degrees read as 3 rad, or 1.2 as 257 %) is refused.
MAX_GRADE_RAD_COLUMN = math.atan(MAX_GRADE_COLUMN)
#: An altitude change between two samples of more than this [m] plus MAX_ROAD_GRADE times the
#: distance travelled, while moving, is a jump (a spike or a step of the logger), not road: spread
#: over ALTITUDE_JUMP_SPREAD_M of road and reported. The i3 trips change by at most 0.2 m per second; a GPS fix that changes
#: satellites moves by a few metres.
ALTITUDE_JUMP_M = 5.0
#: Length of road [m] over which an altitude jump (above) is spread. A logger that loses its fix
#: in a tunnel (0.3-3 km) holds the altitude and jumps at the far end; over 1000 m a step of 30 m
#: is a grade of 3 %, and a one-sample spike of 100 m at 50 km/h leaves a bump of 1.4 m.
ALTITUDE_JUMP_SPREAD_M = 1000.0
#: Below this speed [m/s] at both ends of an interval the vehicle stands, and an altitude change
#: over the interval is ignored (0.1 m/s is 0.36 km/h, below what speedometers show).
STANDSTILL_SPEED_M_PER_S = 0.1
#: Mean radius of the Earth [m] (IUGG), for the haversine distance between positions.
EARTH_RADIUS_M = 6_371_008.8
#: Positions and speed agree when the distance along the positions and the distance integrated
#: from the speed differ by at most this fraction of the latter plus POSITION_DISTANCE_ATOL_M,
#: at every sample (intervals at standstill left out of the positions' distance, where GPS
#: positions wander). Speedometers read a few per cent high and 1 Hz positions cut corners by
#: well under 1 %; a unit mix-up (radians, km/h as m/s), swapped or shifted columns are far off.
POSITION_DISTANCE_RTOL = 0.10
POSITION_DISTANCE_ATOL_M = 100.0


# --------------------------------------------------------------------------------------------------
# CSV files
# --------------------------------------------------------------------------------------------------


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _where(index: int) -> str:
    # Blank lines are kept while parsing, so index i is file line i + 2 (line 1 is the header).
    return f"row {index + 1} (line {index + 2})"


def _speed_text(column: str, value_m_per_s: float) -> str:
    if column == "speed_kmh":
        return f"{value_m_per_s / M_PER_S_PER_KMH:g} km/h ({value_m_per_s:g} m/s)"
    return f"{value_m_per_s:g} m/s"


# A cell is a plain decimal number: ASCII digits, an optional sign, point and exponent. Python's
# float() alone would also take '1_000' (1000), non-ASCII digits and 'infinity'.
_PLAIN_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


#: Cells that ``repair`` reads as a missing value (compared ignoring case): empty, NaN, NA, null.
MISSING_CELLS = ("", "nan", "na", "n/a", "null", "none")


def _numbers(frame: pd.DataFrame, column: str, label: str, *, missing_as_nan: bool = False,
             where=_where) -> np.ndarray:
    """Cells of ``column`` as finite floats; the first bad cell is reported with its row.

    With ``missing_as_nan`` the cells of :data:`MISSING_CELLS` become NaN instead of an error.
    """
    cells = [str(s).strip() for s in frame[column].to_numpy(dtype=object)]
    name = printable(column, 40)
    parsed = []
    for idx, cell in zip(frame.index, cells):
        if _PLAIN_NUMBER.fullmatch(cell):
            v = float(cell)
            if math.isfinite(v):
                parsed.append(v)
                continue
            raise InvalidInputError(f"{label}: value {cell[:40]!r} in column '{name}' at {where(idx)} is beyond the "
                                    "range of a float (infinite)")
        if missing_as_nan and cell.lower() in MISSING_CELLS:
            parsed.append(math.nan)
            continue
        hint = "; --repair (repair=True) cleans gaps in logged data" if not missing_as_nan else ""
        if cell == "":
            raise InvalidInputError(f"{label}: empty cell in column '{name}' at {where(idx)}{hint}")
        try:
            v = float(cell)
        except ValueError:
            v = None
        if v is not None and math.isnan(v):
            raise InvalidInputError(f"{label}: NaN (missing value) in column '{name}' at {where(idx)}{hint}")
        if v is not None and math.isinf(v):
            raise InvalidInputError(f"{label}: infinite value {cell[:40]!r} in column '{name}' at {where(idx)}")
        raise InvalidInputError(f"{label}: non-numeric value {cell[:40]!r} in column '{name}' at {where(idx)}; "
                                "expected a plain decimal number such as 12.5 or 1e-3")
    return np.array(parsed, dtype=float)


#: Longest gap [s] (between the samples on either side) that ``repair`` fills by interpolation.
DEFAULT_MAX_GAP_S = 5.0


_TRACE_COLUMNS = (*SPEED_COLUMNS, *GRADE_COLUMNS, LATITUDE_COLUMN, LONGITUDE_COLUMN, AMBIENT_COLUMN)


def _repair_frame(frame: pd.DataFrame, label: str, extra_columns=(), max_gap_s: float = DEFAULT_MAX_GAP_S,
                  where=_where):
    """Clean a logged table before it is parsed: the rows it keeps, and one note per kind of change.

    Of the columns a trace uses (time, speed, grade, positions, ambient temperature and
    ``extra_columns``): a row without a time
    is dropped; rows that repeat the time of the row before are merged into one, each column the
    mean of its values there; a missing cell (:data:`MISSING_CELLS`) is filled by linear
    interpolation in time when the samples on either side are at most ``max_gap_s`` apart. Rows
    are never reordered, and a gap at the start or the end, a longer gap or a column without any
    value is refused. Other columns are dropped; problems it does not handle (a missing column,
    text in a cell, ...) are left for the parser to report.
    """
    columns = {str(c).strip().lower(): c for c in frame.columns}
    renamed = [m.group(1) for m in (re.fullmatch(r"(.+)\.\d+", k) for k in columns) if m and m.group(1) in columns]
    if TIME_COLUMN not in columns or len(columns) != len(frame.columns) or renamed:
        return frame, []  # the parser says what is wrong with the header
    keep = [TIME_COLUMN] + [c for c in (*_TRACE_COLUMNS, *extra_columns) if c in columns]
    data = {k: _numbers(frame, columns[k], label, missing_as_nan=True, where=where) for k in keep}
    idx = frame.index.to_numpy()
    notes = []
    has_time = ~np.isnan(data[TIME_COLUMN])
    others = np.zeros(idx.size, dtype=bool)
    for k in keep[1:]:
        others |= ~np.isnan(data[k])
    dropped = ~has_time & others  # (rows with nothing at all are blank lines, skipped as always)
    if dropped.any():
        notes.append(f"dropped {int(dropped.sum())} row(s) without a time (first at {where(idx[dropped][0])})")
    idx = idx[has_time]
    data = {k: v[has_time] for k, v in data.items()}
    t = data[TIME_COLUMN]
    if t.size == 0:
        return frame.iloc[0:0][[columns[k] for k in keep]], notes
    step = np.diff(t)
    if (step < 0).any():
        i = int(np.argmax(step < 0))
        raise InvalidInputError(f"{label}: {TIME_COLUMN} goes back from {t[i]:g} s at {where(idx[i])} to "
                                f"{t[i + 1]:g} s at {where(idx[i + 1])}; repair merges repeated times and fills "
                                "gaps but does not reorder rows")
    starts = np.flatnonzero(np.r_[True, step > 0])
    if starts.size < t.size:
        groups = np.repeat(np.arange(starts.size), np.diff(np.r_[starts, t.size]))
        for k in keep[1:]:
            v = data[k]
            ok = ~np.isnan(v)
            total = np.bincount(groups, weights=np.where(ok, v, 0.0), minlength=starts.size)
            count = np.bincount(groups, weights=ok.astype(float), minlength=starts.size)
            with np.errstate(invalid="ignore", divide="ignore"):
                data[k] = np.where(count > 0, total / np.where(count > 0, count, 1.0), np.nan)
        repeated = int(t.size - starts.size)
        first = int(np.flatnonzero(np.diff(groups) == 0)[0]) + 1
        notes.append(f"merged {repeated} row(s) that repeat the time of the row before (first at {where(idx[first])}; "
                     "values averaged)")
        data[TIME_COLUMN] = t[starts]
        idx = idx[starts]
        t = data[TIME_COLUMN]
    for k in keep[1:]:
        note = _fill_gaps(t, data[k], printable(columns[k], 40), label, idx, max_gap_s, where)
        if note:
            notes.append(note)
    repaired = pd.DataFrame({columns[k]: [repr(float(x)) for x in data[k]] for k in keep}, index=idx)
    return repaired, notes


def _fill_gaps(t: np.ndarray, v: np.ndarray, name: str, label: str, idx, max_gap_s: float, where,
               hint: str = "", filler: str = "repair fills") -> str | None:
    """Fill the NaN of ``v`` (in place) by linear interpolation in time ``t`` where the samples on
    either side are at most ``max_gap_s`` apart; the note saying so (None: nothing missing).
    A column without values, a gap at an end or a longer gap is refused (``hint`` ends the message)."""
    miss = np.isnan(v)
    if not miss.any():
        return None
    if miss.all():
        raise InvalidInputError(f"{label}: column '{name}' has no values to fill its gaps from")
    if miss[0] or miss[-1]:
        i = 0 if miss[0] else t.size - 1
        raise InvalidInputError(f"{label}: missing value in column '{name}' at {where(idx[i])} cannot be filled: "
                                f"no value {'before' if miss[0] else 'after'} it{hint}")
    good = np.flatnonzero(~miss)
    pos = np.searchsorted(good, np.flatnonzero(miss))
    after, before = good[pos], good[pos - 1]
    gaps = t[after] - t[before]
    worst = int(np.argmax(gaps))
    if gaps[worst] > max_gap_s:
        raise InvalidInputError(f"{label}: column '{name}' has no value for {gaps[worst]:g} s from {where(idx[before[worst]])} "
                                f"to {where(idx[after[worst]])}, longer than the {max_gap_s:g} s {filler}{hint}")
    v[miss] = np.interp(t[miss], t[good], v[good])
    return (f"filled {int(miss.sum())} missing value(s) of '{name}' by linear interpolation in time "
            f"(longest gap {gaps[worst]:g} s)")


_REPAIRED = " (repaired: "
_GRADE_NOTE = " (grade from elevation_m: "
_POSITIONS_NOTE = " (positions: "
_UNREAD_NOTE = " (columns not read: "
#: Names of columns that look like a grade or an altitude, or like the air temperature, under a name
#: the reader does not know (``grade_percent``, ``altitude_m``, ``temperature_c``): without a column it
#: knows for that quantity, the road is taken as level or the air at the default temperature, and a
#: note names them.
_GRADE_LIKE = re.compile(r"(^|[_ ])(grade|slope|gradient|incline|elevation|elev|altitude|alt|height)([_ ]|$)")
_AMBIENT_LIKE = re.compile(r"(^|[_ ])(ambient|outside|outdoor)([_ ]|$)|^(air[_ ]?)?(temp|temperature)([_ ]|$)")


def _repaired_source(source: str, notes: list, marker: str = _REPAIRED) -> str:
    return f"{source}{marker}{'; '.join(notes)})" if notes else source


def repair_note(source: str) -> str | None:
    """The line to show a user for a trace whose reading changed or derived something: a repair
    (``repair=True``), the grade from ``elevation_m`` or the check of the positions (None when
    there is nothing to say)."""
    return (f"note: {source}" if any(m in source for m in (_REPAIRED, _GRADE_NOTE, _POSITIONS_NOTE, _UNREAD_NOTE))
            else None)


def _unread_columns(columns, grade_cols) -> list[str]:
    """Notes on columns that look like a grade, an altitude or the air temperature under a name the
    reader does not know, where it read no column of that quantity."""
    notes = []
    if not grade_cols:
        like = [c for c in columns if _GRADE_LIKE.search(c)]
        if like:
            notes.append(f"{', '.join(repr(printable(c, 40)) for c in like)}: the grade is read from "
                         f"{', '.join(GRADE_COLUMNS)} only, so the road is taken as level; rename the column to use it")
    if AMBIENT_COLUMN not in columns:
        like = [c for c in columns if _AMBIENT_LIKE.search(c)]
        if like:
            notes.append(f"{', '.join(repr(printable(c, 40)) for c in like)}: the ambient temperature is read from "
                         f"{AMBIENT_COLUMN} (degC) only; rename the column to use it")
    return notes


def haversine_m(latitude_deg: np.ndarray, longitude_deg: np.ndarray) -> np.ndarray:
    """Great-circle distance [m] between consecutive positions (degrees), on a sphere of
    :data:`EARTH_RADIUS_M` (within 0.5 % of the WGS 84 ellipsoid)."""
    lat = np.radians(np.asarray(latitude_deg, dtype=float))
    lon = np.radians(np.asarray(longitude_deg, dtype=float))
    a = np.sin(np.diff(lat) / 2.0) ** 2 + np.cos(lat[:-1]) * np.cos(lat[1:]) * np.sin(np.diff(lon) / 2.0) ** 2
    return 2.0 * EARTH_RADIUS_M * np.arcsin(np.sqrt(np.clip(a, 0.0, 1.0)))


def _speed_from_positions(time: np.ndarray, distance_m: np.ndarray) -> np.ndarray:
    """Per-sample speed [m/s] from the distances between consecutive positions.

    Each sample takes the distance of its two neighbouring intervals over their time,
    ``(d[i-1] + d[i]) / (t[i+1] - t[i-1])`` (the first and last sample their one interval); for
    evenly spaced samples the trapezoidal distance of these speeds is the positions' distance
    exactly.
    """
    dt = np.diff(time)
    v = np.empty(time.size)
    v[0] = distance_m[0] / dt[0]
    v[-1] = distance_m[-1] / dt[-1]
    v[1:-1] = (distance_m[:-1] + distance_m[1:]) / (dt[:-1] + dt[1:])
    return v


def _check_positions(speed: np.ndarray, time: np.ndarray, step_m: np.ndarray, label: str, idx, where) -> str:
    """Compare the distance along the positions with the one integrated from the speed; the note."""
    along = 0.5 * (speed[1:] + speed[:-1]) * np.diff(time)
    standing = (speed[1:] < STANDSTILL_SPEED_M_PER_S) & (speed[:-1] < STANDSTILL_SPEED_M_PER_S)
    by_speed = np.concatenate([[0.0], np.cumsum(along)])
    by_position = np.concatenate([[0.0], np.cumsum(np.where(standing, 0.0, step_m))])
    off = np.abs(by_position - by_speed) - (POSITION_DISTANCE_RTOL * by_speed + POSITION_DISTANCE_ATOL_M)
    if (off > 0).any():
        i = int(np.argmax(off > 0))
        raise InvalidInputError(
            f"{label}: the positions ({LATITUDE_COLUMN}, {LONGITUDE_COLUMN}) and the speed disagree: by {where(idx[i])} "
            f"the positions cover {by_position[i]:.4g} m and the speed {by_speed[i]:.4g} m, more than "
            f"{POSITION_DISTANCE_RTOL:.0%} + {POSITION_DISTANCE_ATOL_M:g} m apart; check the units (degrees, "
            "the speed column's unit) and that the columns belong to the same samples")
    total_p, total_v = by_position[-1], by_speed[-1]
    rel = f" ({100 * (total_p / total_v - 1):+.1f} %)" if total_v > 0 else ""
    return (f"{total_p / 1e3:.3f} km along the positions against {total_v / 1e3:.3f} km from the speed{rel}, "
            f"within the {POSITION_DISTANCE_RTOL:.0%} + {POSITION_DISTANCE_ATOL_M:g} m allowed")


def _check_time_gaps(time: np.ndarray, speed: np.ndarray, label: str, idx, max_gap_s: float, where) -> None:
    """Refuse a gap in time while moving: longer than ``max_gap_s`` and ten times the median step."""
    step = np.diff(time)
    if step.size < 2:
        return
    moving = (speed[:-1] > 0) | (speed[1:] > 0)
    gap = moving & (step > max_gap_s) & (step > 10.0 * np.median(step))
    if gap.any():
        i = int(np.argmax(gap))
        raise InvalidInputError(
            f"{label}: {TIME_COLUMN} jumps from {time[i]:g} s at {where(idx[i])} to {time[i + 1]:g} s at "
            f"{where(idx[i + 1])} while the vehicle moves ({speed[i]:g} and {speed[i + 1]:g} m/s): a gap of "
            f"{step[i]:g} s in a trace sampled every {np.median(step):g} s, longer than the {max_gap_s:g} s repair "
            "fills; what the vehicle did then is unknown: split the trip there (DriveCycle.segment) or fill the gap")


def _profile_mean(s: np.ndarray, z: np.ndarray, length_m: float) -> np.ndarray:
    """Mean of the piecewise-linear profile z(s) over [s_i - h, s_i + h] at every s_i, with
    ``h = min(length_m / 2, s_end - s_0)``, exact (the integral of z is piecewise quadratic).

    Beyond its ends the profile is continued by point reflection about the end points
    (``z(s_0 - u) = 2 z(s_0) - z(s_0 + u)``, likewise at the end), so the window keeps its length up
    to the ends, a straight profile stays straight and the mean at each end is the end's altitude:
    the net climb is kept exactly. ``s`` is non-decreasing and ``z`` equal wherever ``s`` repeats.
    """
    knots, first = np.unique(s, return_index=True)
    if knots.size < 2:
        return z.copy()
    base = float(z[first[0]])
    zk = z[first] - base  # integrate about the start altitude: fewer digits lost
    h = min(0.5 * length_m, float(knots[-1] - knots[0]))
    ks = np.concatenate([2 * knots[0] - knots[:0:-1], knots, 2 * knots[-1] - knots[-2::-1]])
    kz = np.concatenate([2 * zk[0] - zk[:0:-1], zk, 2 * zk[-1] - zk[-2::-1]])
    ds = np.diff(ks)
    with np.errstate(divide="ignore", invalid="ignore"):  # knots so far out that their reflections coincide
        slope = np.where(ds > 0.0, np.diff(kz) / ds, 0.0)  # (a pane of no length: its slope is never used)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (kz[:-1] + kz[1:]) * ds)])

    def integral(x: np.ndarray) -> np.ndarray:
        k = np.clip(np.searchsorted(ks, x, side="right") - 1, 0, ks.size - 2)
        u = x - ks[k]
        return cum[k] + kz[k] * u + 0.5 * slope[k] * u * u

    return base + (integral(s + h) - integral(s - h)) / (2.0 * h)


def _grade_from_elevation(time: np.ndarray, speed: np.ndarray, elevation: np.ndarray, *,
                          smoothing_m: float = DEFAULT_GRADE_SMOOTHING_M, repair: bool = False,
                          label: str = "", idx=None, where=_where) -> tuple[np.ndarray, list[str]]:
    """Per-sample grade (rad) from a logged altitude, and the notes of what was done (see the module
    docstring: jumps, standstill, smoothing over distance, bound)."""
    idx = np.arange(time.size) if idx is None else np.asarray(idx)
    prefix = f"{label}: " if label else ""
    dist = 0.5 * (speed[1:] + speed[:-1]) * np.diff(time)  # finite: DriveCycle checks the distance first
    notes: list[str] = []
    with np.errstate(over="ignore", invalid="ignore"):
        rise = np.diff(elevation)
    if not np.isfinite(rise).all():
        k = int(np.argmax(~np.isfinite(rise)))
        raise InvalidInputError(f"{prefix}elevation_m changes from {elevation[k]:g} m at {where(idx[k])} to "
                                f"{elevation[k + 1]:g} m at {where(idx[k + 1])}: beyond the range of a float, no altitude")
    standing = (speed[:-1] < STANDSTILL_SPEED_M_PER_S) & (speed[1:] < STANDSTILL_SPEED_M_PER_S)
    jump = ~standing & ~(np.abs(rise) <= ALTITUDE_JUMP_M + MAX_ROAD_GRADE * dist)
    if jump.any():
        big = int(np.argmax(np.where(jump, np.abs(rise), -1.0)))
        notes.append(f"spread {int(jump.sum())} altitude jump(s) of more than the {ALTITUDE_JUMP_M:g} m + "
                     f"{MAX_ROAD_GRADE:.0%} of the distance a logged road allows over {ALTITUDE_JUMP_SPREAD_M:g} m of "
                     f"road (largest {rise[big]:+.3g} m between {where(idx[big])} and {where(idx[big + 1])}; net "
                     f"{rise[jump].sum():+.3g} m kept)")
    moved_z = np.where(standing, rise, 0.0)
    if np.abs(moved_z).sum() > 0:
        notes.append(f"ignored {np.abs(moved_z).sum():.3g} m of altitude change (net {moved_z.sum():+.3g} m) over "
                     f"{int((moved_z != 0).sum())} interval(s) at standstill")
    step = np.where(standing | jump, 0.0, rise)
    z = elevation[0] + np.concatenate([[0.0], np.cumsum(step)])
    moving = dist > 0
    if not moving.any():
        return np.zeros(time.size), notes
    s = np.concatenate([[0.0], np.cumsum(dist)])
    if jump.any():  # the jumps' offset, a step at each, spread over the road about it (net kept: see _profile_mean)
        z = z + _profile_mean(s, np.concatenate([[0.0], np.cumsum(np.where(jump, rise, 0.0))]), ALTITUDE_JUMP_SPREAD_M)
    if smoothing_m > 0:
        z = _profile_mean(s, z, smoothing_m)
        notes.append(f"altitude averaged over {smoothing_m:g} m of road")
    else:
        notes.append("altitude not smoothed (grade_smoothing_m = 0)")
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(moving, np.diff(z) / np.where(moving, dist, 1.0), np.nan)
    steep = moving & ~(np.abs(ratio) < 1.0)
    if steep.any():
        k = int(np.argmax(steep))
        raise InvalidInputError(
            f"{prefix}elevation_m changes by {np.diff(z)[k]:+g} m between {where(idx[k])} and {where(idx[k + 1])} "
            f"(after spreading jumps and ignoring changes at standstill) while the vehicle travels only {dist[k]:g} m: steeper than vertical; "
            "smooth the elevation (grade_smoothing_m) or give grade instead")
    limit = MAX_ROAD_GRADE / math.sqrt(1.0 + MAX_ROAD_GRADE**2)  # sin of the steepest angle
    clipped = moving & (np.abs(ratio) > limit)
    if clipped.any():
        notes.append(f"clipped {int(clipped.sum())} of {time.size} samples to the steepest road grade "
                     f"(|grade| <= {MAX_ROAD_GRADE:.0%})")
    interval = np.arcsin(np.clip(ratio, -limit, limit))
    carried = pd.Series(interval).ffill().bfill().to_numpy()
    return np.append(carried, carried[-1]), notes


_OTHER_DELIMITERS = {";": "semicolons", "\t": "tabs", "|": "vertical bars"}
#: A column name with a unit in brackets, 'speed [km/h]' or 'time (s)'.
_BRACKETED_UNIT = re.compile(r".*\S\s*(\[[^\]]*\]|\([^)]*\))")


def _delimiter_error(header: str, label: str) -> InvalidInputError | None:
    """The error for a header separated by something other than commas (a spreadsheet's ';' export),
    or for a comment line in its place (a logger's notes above the header), else None."""
    if header.lstrip().startswith("#"):
        return InvalidInputError(f"{label} starts with a comment line ({printable(header.strip(), 60)!r}): the first "
                                 "line must be the header (time_s,speed_kmh,...); remove the comment lines")
    if "," in header:
        return None
    for sep in _OTHER_DELIMITERS:
        if sep in header:
            return InvalidInputError(
                f"{label} cannot be read as CSV: the header is separated by {sep!r}: the reader expects commas (and a "
                "decimal point: time_s,speed_kmh then 0,12.5)")
    return None


def _first_line(source: Any) -> str:
    """The header line of a file (at most 64 KiB of it), '' when there is none or it cannot be read."""
    try:
        with open(source, "rb") as fh:
            return fh.read(65536).split(b"\n", 1)[0].decode("utf-8", "replace").removeprefix("\ufeff")
    except (OSError, TypeError, ValueError):
        return ""


def _read_table(source: Any, label: str) -> pd.DataFrame:
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a ParserWarning (ragged row, ...) is an error here
            frame = pd.read_csv(
                source,
                dtype=object,  # cells as Python strings; dtype=str builds an Arrow string array per column
                na_filter=False,
                skip_blank_lines=False,
                index_col=False,
                encoding="utf-8-sig",
            )
    except pd.errors.EmptyDataError:
        frame = pd.DataFrame()
    except Exception as exc:
        if isinstance(source, (str, os.PathLike)) and (hint := _delimiter_error(_first_line(source), label)):
            raise hint from exc
        raise InvalidInputError(f"{label} cannot be read as CSV: {_one_line(exc)}") from exc
    if len(frame.columns) == 1 and str(frame.columns[0]).lstrip().startswith("#"):
        raise _delimiter_error(str(frame.columns[0]), label)
    if len(frame.columns) == 0:
        raise InvalidInputError(
            f"{label} is empty (or its first line is blank): expected a CSV header line with column '{TIME_COLUMN}'"
        )
    frame = frame.fillna("")
    return frame


def _blank_rows(frame: pd.DataFrame, first: Any) -> np.ndarray:
    """Rows whose cells are all blank (blank lines), which are skipped; the index keeps the line numbers.

    Only rows with a blank cell in column ``first`` can be blank, so only those are looked at
    across all columns (a file may have thousands of columns).
    """
    blank = np.array([not str(c).strip() for c in frame[first].to_numpy(dtype=object)], dtype=bool)
    rows = np.flatnonzero(blank)
    if rows.size:
        blank[rows] = [not any(str(c).strip() for c in cells) for cells in frame.iloc[rows].to_numpy(dtype=object)]
    return blank


def _cycle_from_table(frame: pd.DataFrame, *, label: str, name: str, source: str,
                      grade_smoothing_m: float = DEFAULT_GRADE_SMOOTHING_M, repair: bool = False,
                      check_gaps: bool = False, max_gap_s: float = DEFAULT_MAX_GAP_S, where=_where) -> DriveCycle:
    columns: dict[str, str] = {}
    for col in frame.columns:
        key = str(col).strip().lower()
        if key in columns:
            raise InvalidInputError(f"{label}: column '{printable(key)}' appears more than once")
        columns[key] = col
    with_units = [str(c) for c in frame.columns if _BRACKETED_UNIT.fullmatch(str(c).strip())]
    no_speed = not any(c in columns for c in SPEED_COLUMNS) and not (LATITUDE_COLUMN in columns
                                                                     and LONGITUDE_COLUMN in columns)
    if with_units and (TIME_COLUMN not in columns or no_speed):
        shown = ", ".join(f"'{printable(c, 40)}'" for c in with_units[:4])
        raise InvalidInputError(
            f"{label}: column(s) {shown} give their unit in brackets; tractive's column names hold the unit "
            f"themselves: {TIME_COLUMN}, and {' or '.join(SPEED_COLUMNS)} (see docs/cycles.md); rename them")
    known = (TIME_COLUMN, *_TRACE_COLUMNS)
    for key in columns:
        m = re.fullmatch(r"(.+)\.\d+", key)  # pandas renames a repeated header 'x' to 'x.1'
        if m and m.group(1) in known and m.group(1) in columns:
            raise InvalidInputError(f"{label}: column '{m.group(1)}' appears more than once")
    found = printable(", ".join(str(c) for c in frame.columns), 300)

    if TIME_COLUMN not in columns:
        sep = next((c for c in ";\t|" if len(columns) == 1 and TIME_COLUMN in next(iter(columns)).split(c)), None)
        hint = f"; the header is separated by {sep!r}: the reader expects commas" if sep else ""
        raise InvalidInputError(
            f"{label} has no time column '{TIME_COLUMN}'{suggest(TIME_COLUMN, columns)} (columns found: {found}){hint}"
        )
    positions = [c for c in (LATITUDE_COLUMN, LONGITUDE_COLUMN) if c in columns]
    if len(positions) == 1:
        other = LONGITUDE_COLUMN if positions[0] == LATITUDE_COLUMN else LATITUDE_COLUMN
        raise InvalidInputError(f"{label} has '{positions[0]}' but no '{other}'; positions need both (degrees)")
    speed_cols = [c for c in SPEED_COLUMNS if c in columns]
    if not speed_cols and not positions:
        raise InvalidInputError(
            f"{label} has no speed column; accepted names: {', '.join(SPEED_COLUMNS)}, or positions "
            f"({LATITUDE_COLUMN}, {LONGITUDE_COLUMN}) to take the speed from (columns found: {found})"
        )
    grade_cols = [c for c in GRADE_COLUMNS if c in columns]
    if len(grade_cols) > 1:
        raise InvalidInputError(
            f"{label} has more than one grade column ({', '.join(grade_cols)}); give only one of {', '.join(GRADE_COLUMNS)}"
        )

    frame = frame.loc[~_blank_rows(frame, columns[TIME_COLUMN])]
    if len(frame) == 0:
        raise InvalidInputError(f"{label} has a header but no data rows")
    if len(frame) < 2:
        raise InvalidInputError(f"{label} needs at least 2 samples (data rows), got {len(frame)}")

    def numbers(col: str) -> np.ndarray:
        return _numbers(frame, columns[col], label, where=where)

    time = numbers(TIME_COLUMN)
    speeds = {c: numbers(c) * SPEED_COLUMNS[c] for c in speed_cols}
    idx = frame.index.to_numpy()
    filled = []

    def context(col: str) -> np.ndarray:
        """A slowly varying channel logged beside the trace (altitude, air temperature): a blank cell in
        it is filled from its neighbours over a short gap, and reported (the trace's own columns are not)."""
        values = _numbers(frame, columns[col], label, missing_as_nan=True, where=where)
        if (np.diff(time) > 0).all():  # else the time check below reports it (numbers() refused non-finite)
            note = _fill_gaps(time, values, printable(columns[col], 40), label, idx, max_gap_s, where,
                              "; give the values or leave the column out", "gap filled without --repair")
            if note:
                filled.append(note)
        elif np.isnan(values).any():
            return numbers(col)  # the parser's message for the first blank
        return values

    grade_raw = (context(grade_cols[0]) if grade_cols[0] == "elevation_m" else numbers(grade_cols[0])) \
        if grade_cols else None

    with np.errstate(over="ignore", invalid="ignore"):  # an overflow to inf is reported by DriveCycle
        step = np.diff(time)
    if not (step > 0).all():
        i = int(np.argmax(~(step > 0)))
        what = "repeats" if time[i + 1] == time[i] else "is before"
        hint = "; --repair (repair=True) merges repeated times" if time[i + 1] == time[i] else ""
        raise InvalidInputError(
            f"{label}: {TIME_COLUMN} must increase: {time[i + 1]:g} s at {where(idx[i + 1])} "
            f"{what} {time[i]:g} s at {where(idx[i])}{hint}"
        )

    step_m = None
    if positions:
        lat, lon = numbers(LATITUDE_COLUMN), numbers(LONGITUDE_COLUMN)
        for values, col, bound in ((lat, LATITUDE_COLUMN, 90.0), (lon, LONGITUDE_COLUMN, 180.0)):
            bad = ~(np.abs(values) <= bound)
            if bad.any():
                i = int(np.argmax(bad))
                raise InvalidInputError(f"{label}: {col} {values[i]:g} at {where(idx[i])} is not between -{bound:g} and "
                                        f"{bound:g} degrees")
        step_m = haversine_m(lat, lon)
    if speed_cols:
        main = speed_cols[0]
        speed = speeds[main]
    else:
        main = "speed_m_per_s"
        with np.errstate(over="ignore", invalid="ignore"):
            speed = _speed_from_positions(time, step_m)
    for other in speed_cols[1:]:
        with np.errstate(over="ignore", invalid="ignore"):
            diff = np.abs(speeds[other] - speed)
        bad = ~(diff <= _SPEED_AGREE_ATOL + _SPEED_AGREE_RTOL * np.maximum(np.abs(speed), np.abs(speeds[other])))
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidInputError(
                f"{label}: speed columns '{main}' and '{other}' disagree at {where(idx[i])}: "
                f"{_speed_text(main, speed[i])} vs {_speed_text(other, speeds[other][i])}"
            )
    if (speed < 0).any():
        i = int(np.argmax(speed < 0))
        raise InvalidInputError(f"{label}: negative speed {_speed_text(main, speed[i])} in column '{main}' at {where(idx[i])}")

    ambient = None
    if AMBIENT_COLUMN in columns:
        ambient = context(AMBIENT_COLUMN)
        lo, hi = AMBIENT_TEMPERATURE_RANGE_C
        bad = ~((ambient >= lo) & (ambient <= hi))
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidInputError(
                f"{label}: {AMBIENT_COLUMN} {ambient[i]:g} degC at {where(idx[i])} is outside {lo:g} to {hi:g} degC, the "
                "air temperatures cars are driven in (kelvin or Fahrenheit, or a sensor's error code?)")

    grade = None
    if grade_raw is None:
        grade = np.zeros(time.size)
    elif grade_cols[0] == "grade":
        bad = ~(np.abs(grade_raw) <= MAX_GRADE_COLUMN)
        if bad.any():  # a percentage, most likely
            i = int(np.argmax(bad))
            raise InvalidInputError(
                f"{label}: grade {grade_raw[i]:g} at {where(idx[i])} would be {100 * grade_raw[i]:g} % (rise over run); "
                f"grade is a fraction, 5 % is 0.05; allowed: -{MAX_GRADE_COLUMN:g} to {MAX_GRADE_COLUMN:g} (45 degrees; "
                "the steepest streets reach about 0.35)")
        grade = np.arctan(grade_raw)
    elif grade_cols[0] == "grade_rad":  # up to 45 degrees, as write_cycle_csv writes it
        bad = ~(np.abs(grade_raw) <= MAX_GRADE_RAD_COLUMN)
        if bad.any():  # degrees, most likely
            i = int(np.argmax(bad))
            g = float(grade_raw[i])
            steep = (f"would be {100 * math.tan(g):.4g} % ({math.degrees(g):.4g} degrees)" if abs(g) < HALF_PI
                     else "is not between -pi/2 and pi/2")
            raise InvalidInputError(
                f"{label}: grade_rad {g:g} at {where(idx[i])} {steep}; grade_rad is an angle in radians, not degrees "
                f"({g:g} degrees is {math.radians(g):.4g} rad); allowed: -{MAX_GRADE_RAD_COLUMN:.6g} to "
                f"{MAX_GRADE_RAD_COLUMN:.6g} (45 degrees, 100 %; the steepest streets reach about 0.34)")
        grade = grade_raw
    try:
        DriveCycle(name=name, time_s=time, speed_m_per_s=speed, source=source)  # time and distance first
    except InvalidInputError as exc:
        raise InvalidInputError(f"{label}: {exc}") from None
    source = _repaired_source(source, filled)
    source = _repaired_source(source, _unread_columns(columns, grade_cols), _UNREAD_NOTE)
    logged = bool(positions) or AMBIENT_COLUMN in columns or (bool(grade_cols) and grade_cols[0] == "elevation_m")
    if check_gaps or logged:  # a logged trip (not a piecewise-linear cycle, which may have any spacing)
        _check_time_gaps(time, speed, label, idx, max_gap_s, where)
    if step_m is not None:
        note = _check_positions(speed, time, step_m, label, idx, where)
        if not speed_cols:
            note = f"speed from the positions (no speed column): {note}"
        source = _repaired_source(source, [note], _POSITIONS_NOTE)
    if grade_cols and grade_cols[0] == "elevation_m":
        grade, notes = _grade_from_elevation(time, speed, grade_raw, smoothing_m=grade_smoothing_m, repair=repair,
                                             label=label, idx=idx, where=where)
        source = _repaired_source(source, notes, _GRADE_NOTE)
    try:
        return DriveCycle(name=name, time_s=time, speed_m_per_s=speed, grade_rad=grade, source=source,
                          ambient_temperature_c=ambient)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{label}: {exc}") from None


def parse_cycle(handle: Any, *, label: str, name: str, source: str) -> DriveCycle:
    """Parse a cycle CSV (a path or a text buffer); errors name ``label``."""
    return _cycle_from_table(_read_table(handle, label), label=label, name=name, source=source)


def _check_input_file(p: Path, label: str) -> None:
    """Refuse a path that does not exist or is a folder, naming it."""
    try:
        if not p.exists():
            raise InvalidInputError(f"{label} not found")
        if p.is_dir():
            raise InvalidInputError(f"{label} is a directory, not a {'GPX' if label.startswith('GPX') else 'CSV'} file")
    except OSError as exc:  # a name too long for the system, ...
        raise os_error(exc, "read", p) from None
    if (kind := special_file_kind(p)) is not None:  # a device, or a named pipe whose reading would wait
        raise InvalidInputError(f"{label} is a {kind}, not a regular file")


def check_grade_smoothing(grade_smoothing_m: Any, name: str = "grade_smoothing_m") -> float:
    """``grade_smoothing_m`` as a float, refused outside 0 to 100 km of road (``name`` in the message)."""
    return check_scalar(name, grade_smoothing_m, "m", ge=0.0, le=100_000.0)


@keyword_hints
def read_cycle_csv(path: str | os.PathLike[str], name: str | None = None, *, repair: bool = False,
                   max_gap_s: float = DEFAULT_MAX_GAP_S,
                   grade_smoothing_m: float = DEFAULT_GRADE_SMOOTHING_M) -> DriveCycle:
    """Read a speed trace from a CSV file.

    Columns (names are matched ignoring case and surrounding spaces; other columns are ignored, and one
    that looks like a grade, an altitude or the air temperature under another name is named in the
    source's note, :func:`repair_note`):

    - ``time_s``: sample times (s), strictly increasing, any spacing;
    - speed, one or more of ``speed_m_per_s``, ``speed_mps`` (m/s) or ``speed_kmh`` (km/h). The
      first present in that order is used; any other given must agree with it (within 0.01 m/s
      plus 0.1 %);
      Without a speed column, positions (below) give the speed;
    - grade, optional, at most one of ``grade`` (rise over run, a fraction; converted with
      arctan; at most 1, 45 degrees), ``grade_rad`` (angle, rad; at most
      :data:`MAX_GRADE_RAD_COLUMN`, the same 45 degrees: a larger value is a grade in degrees) or ``elevation_m`` (a logged altitude, m: the grade is
      derived robustly, see the module docstring: jumps spread, changes at standstill ignored,
      the altitude averaged over ``grade_smoothing_m`` metres of road, the grade bounded to
      :data:`MAX_ROAD_GRADE`; over intervals without movement the grade of the last movement is
      carried, or before any movement that of the first). Without one the road is level;
    - ``latitude_deg`` and ``longitude_deg``, optional, together (WGS 84 degrees): the distance
      along them (haversine, :func:`haversine_m`) must agree with the speed's within
      :data:`POSITION_DISTANCE_RTOL` plus :data:`POSITION_DISTANCE_ATOL_M` at every sample;
      without a speed column the speed is taken from them;
    - ``ambient_temperature_c``, optional: outside air temperature per sample (degC, within
      :data:`~tractive.cycles.cycle.AMBIENT_TEMPERATURE_RANGE_C`), kept on the cycle.

    Blank lines are skipped. ``name`` defaults to the file name without its extension.

    ``repair=True`` cleans a logged trace first (rows without a time dropped, repeated times
    merged, missing cells filled by linear interpolation over gaps up to ``max_gap_s``; see
    ``docs/cycles.md``). A gap in time while moving, longer than ``max_gap_s``
    and ten times the median step, is refused with ``repair`` and in logged trips (files with
    ``elevation_m``, positions or ``ambient_temperature_c``); other cycles may have any spacing.
    What it changed, and what the grade from ``elevation_m`` and the position check did, is
    appended to the cycle's ``source`` (:func:`repair_note`).

    Raises
    ------
    InvalidInputError
        A one-line message naming the file and the column or row: the file is missing,
        unreadable, empty or not CSV; the time or speed column is missing; two speed columns
        disagree; a cell is empty or NaN (a blank in ``elevation_m`` or ``ambient_temperature_c``
        over at most :data:`DEFAULT_MAX_GAP_S` is filled, see the module docstring), infinite or
        not a plain decimal number (ASCII digits with
        an optional sign, point and exponent, such as ``12.5`` or ``1e-3``: ``1_000``, non-ASCII
        digits and ``infinity`` are refused); the time does not increase; a speed is negative;
        more than one grade column is given; the time span or the distance is too large to
        compute with (it overflows); an altitude beyond the range of a float; positions
        out of range or disagreeing with the speed; an ambient temperature out of range.
    """
    if isinstance(path, pd.DataFrame):
        raise InvalidInputError("read_cycle_csv reads a file; a table in memory is a cycle through "
                                "DriveCycle(name, time_s=frame['time_s'], speed_m_per_s=frame['speed_m_per_s'])")
    p = as_path(path, "cycle file")
    label = f"cycle file '{p}'"
    repair = check_flag("repair", repair)
    _check_input_file(p, label)
    smoothing = check_grade_smoothing(grade_smoothing_m)
    if name is None:
        name = p.stem
    if not repair:
        return _cycle_from_table(_read_table(p, label), label=label, name=name, source=str(p),
                                 grade_smoothing_m=smoothing)
    max_gap_s = check_scalar("max_gap_s", max_gap_s, "s", gt=0.0)
    frame, notes = _repair_frame(_read_table(p, label), label, max_gap_s=max_gap_s)
    return _cycle_from_table(frame, label=label, name=name, source=_repaired_source(str(p), notes),
                             grade_smoothing_m=smoothing, repair=True, check_gaps=True, max_gap_s=max_gap_s)


@keyword_hints
def write_cycle_csv(cycle: DriveCycle, path: str | os.PathLike[str], overwrite: bool = False) -> Path:
    """Write ``cycle`` as CSV (time_s, speed_m_per_s, speed_kmh, grade_rad, and ambient_temperature_c
    when the cycle has one) and return the path.

    Values are written with full precision, so :func:`read_cycle_csv` gives back the same
    samples. The file is written into a temporary file in the same folder and renamed into place,
    so a half-written cycle never has the final name. An existing file is kept
    (:class:`InvalidInputError`) unless ``overwrite`` is true, and only a regular file is replaced.
    A cycle with a grade steeper than 45 degrees, which :func:`read_cycle_csv` refuses, is refused.
    """
    if not isinstance(cycle, DriveCycle):
        raise InvalidInputError(f"write_cycle_csv needs a DriveCycle, got {type(cycle).__name__}")
    steep = np.abs(cycle.grade_rad) > MAX_GRADE_RAD_COLUMN
    if steep.any():  # a file read_cycle_csv would refuse
        i = int(np.argmax(steep))
        raise InvalidInputError(
            f"cannot write cycle '{printable(cycle.name)}' as CSV: its grade {cycle.grade_rad[i]:g} rad at t = "
            f"{cycle.time_s[i]:g} s is steeper than a cycle file's grade_rad may be; allowed: -{MAX_GRADE_RAD_COLUMN:.6g} "
            f"to {MAX_GRADE_RAD_COLUMN:.6g} rad (45 degrees, 100 %)")
    p = as_path(path, "cycle file")
    check_flag("overwrite", overwrite)
    try:
        if p.is_dir():
            raise InvalidInputError(f"cannot write cycle file '{describe_path(p)}': it is a directory")
        if p.exists() and not overwrite:
            raise InvalidInputError(f"cycle file '{describe_path(p)}' already exists; pass overwrite=True to replace it")
    except OSError as exc:
        raise os_error(exc, "write cycle file", p) from None

    def write(fh) -> None:
        cycle.to_frame().to_csv(fh, index=False)

    try:  # a temporary file renamed into place (without overwrite, linked: never over another file)
        atomic_write(p, write, overwrite=overwrite)
    except InvalidInputError as exc:
        if "exists; pass --force" in str(exc):
            raise InvalidInputError(f"cycle file '{describe_path(p)}' already exists; pass overwrite=True to replace "
                                    "it") from None
        raise InvalidInputError(f"cannot write cycle file: {_one_line(exc)}") from None
    return p


#: Accepted values of ``current_sign``: how the logger signs the battery current.
CURRENT_SIGNS = ("discharge-positive", "discharge-negative")
#: Columns a measured CSV must have besides ``time_s`` and a speed column.
MEASURED_COLUMNS = ("battery_voltage_v", "battery_current_a")
#: Optional HVAC columns of a measured run (W, electrical, >= 0): ``hvac_power_w``, or the heater's
#: and the A/C's apart (``heating_power_w``, ``aircon_power_w``), summed.
HVAC_COLUMNS = ("hvac_power_w", "heating_power_w", "aircon_power_w")
_MAX_HVAC_POWER_W = 1e5

# --------------------------------------------------------------------------------------------------
# Measured runs
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class MeasuredRun:
    """A measured run: speed trace and battery terminal voltage and current, one value per sample.

    Parameters
    ----------
    name
        Name of the run (for reports).
    time_s
        Sample times (s), finite and strictly increasing, any spacing; at least 2 samples.
    speed_m_per_s
        Measured vehicle speed (m/s), finite and >= 0.
    battery_voltage_v
        Battery terminal voltage (V), finite and > 0.
    battery_current_a
        Battery current (A), positive on discharge (tractive's convention).
    grade_rad
        Road grade (rad) per sample; ``None`` (default) for a level road or a dynamometer.
    source
        Where the data come from (free text).
    ambient_temperature_c
        Ambient temperature (degC) per sample, or one number; ``None`` (default) when not given.
        Carried on :attr:`cycle`.
    hvac_power_w
        Logged electrical power of the cabin's heating and cooling (W, >= 0) per sample; ``None``
        (default) when not logged. The calibration can fit the HVAC model to it first.

    Notes
    -----
    The speed trace is simulated as a :class:`~tractive.cycles.cycle.DriveCycle` (:attr:`cycle`):
    speed linear between samples. The measured terminal power is ``V * I`` per sample
    (:attr:`battery_power_w`), integrated by the trapezoidal rule.
    """

    name: str
    time_s: np.ndarray
    speed_m_per_s: np.ndarray
    battery_voltage_v: np.ndarray
    battery_current_a: np.ndarray
    grade_rad: np.ndarray | None = None
    source: str = ""
    ambient_temperature_c: np.ndarray | None = None
    hvac_power_w: np.ndarray | None = None
    cycle: DriveCycle = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InvalidInputError(f"MeasuredRun.name must be a non-empty string, got {self.name!r}")
        who = f"measured run '{printable(self.name)}'"
        time = as_finite_array(f"{who} time_s", self.time_s, "s", min_size=1)
        if time.size < 2:
            raise InvalidInputError(f"{who} needs at least 2 samples, got {time.size}")
        step = np.diff(time)
        if not (step > 0).all():
            i = int(np.argmax(~(step > 0)))
            raise InvalidInputError(f"{who} time_s must be strictly increasing: time_s[{i + 1}] = {time[i + 1]:g} s "
                                    f"after time_s[{i}] = {time[i]:g} s")
        n = time.size
        arrays = {}
        for label, unit in (("speed_m_per_s", "m/s"), ("battery_voltage_v", "V"), ("battery_current_a", "A")):
            arrays[label] = checked_vector(f"{who} {label}", getattr(self, label), unit, n, time)
        volts = arrays["battery_voltage_v"]
        if (volts <= 0).any():
            i = int(np.argmax(volts <= 0))
            raise InvalidInputError(f"{who} battery_voltage_v must be > 0, got {volts[i]:g} V at t = {time[i]:g} s (index {i})")
        with np.errstate(over="ignore", invalid="ignore"):
            bad = ~np.isfinite(volts * arrays["battery_current_a"])
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidInputError(f"{who} battery power V * I overflows at t = {time[i]:g} s (index {i}): "
                                    f"{volts[i]:g} V times {arrays['battery_current_a'][i]:g} A")
        if self.grade_rad is not None and np.ndim(self.grade_rad) != 0:
            checked_vector(f"{who} grade_rad", self.grade_rad, "rad", n, time)
        if self.hvac_power_w is not None:
            hvac = checked_vector(f"{who} hvac_power_w", self.hvac_power_w, "W", n, time)
            bad = (hvac < 0) | (hvac > _MAX_HVAC_POWER_W)
            if bad.any():
                i = int(np.argmax(bad))
                raise InvalidInputError(f"{who} hvac_power_w = {hvac[i]:g} W at t = {time[i]:g} s (index {i}) is out of "
                                        f"range; allowed: 0 to {_MAX_HVAC_POWER_W:g} W")
            object.__setattr__(self, "hvac_power_w", read_only_array(hvac))
        try:
            cycle = DriveCycle(name=self.name, time_s=time, speed_m_per_s=arrays["speed_m_per_s"],
                               grade_rad=self.grade_rad, source=self.source,
                               ambient_temperature_c=self.ambient_temperature_c)
        except InvalidInputError as exc:
            raise InvalidInputError(f"{who}: {exc}") from None
        for label, values in arrays.items():
            object.__setattr__(self, label, read_only_array(values))
        object.__setattr__(self, "time_s", read_only_array(time))
        object.__setattr__(self, "speed_m_per_s", cycle.speed_m_per_s)
        object.__setattr__(self, "grade_rad", cycle.grade_rad)
        object.__setattr__(self, "ambient_temperature_c", cycle.ambient_temperature_c)
        object.__setattr__(self, "cycle", cycle)

    @property
    def battery_power_w(self) -> np.ndarray:
        """Measured battery terminal power ``V * I`` per sample (W, discharge positive)."""
        return self.battery_voltage_v * self.battery_current_a

    @property
    def energy_j(self) -> float:
        """Measured net battery terminal energy (J): trapezoidal integral of ``V * I``."""
        return float(np.trapezoid(self.battery_power_w, self.time_s))

    @property
    def distance_m(self) -> float:
        """Distance of the measured speed trace (m)."""
        return self.cycle.distance_m

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample (s)."""
        return self.cycle.duration_s

    def __repr__(self) -> str:
        return (f"MeasuredRun(name={self.name!r}, n_samples={self.time_s.size}, duration_s={self.duration_s:g}, "
                f"distance_m={self.distance_m:.6g}, energy_j={self.energy_j:.6g})")


def check_current_sign(current_sign: Any) -> str:
    if current_sign not in CURRENT_SIGNS:
        raise InvalidInputError(f"current_sign must be one of {', '.join(CURRENT_SIGNS)}, got {current_sign!r}"
                                f"{suggest(str(current_sign), CURRENT_SIGNS)}")
    return current_sign


@keyword_hints
def read_measured_csv(path: str | os.PathLike[str], current_sign: str = "discharge-positive",
                      name: str | None = None, *, repair: bool = False, max_gap_s: float = DEFAULT_MAX_GAP_S,
                      grade_smoothing_m: float = DEFAULT_GRADE_SMOOTHING_M) -> MeasuredRun:
    """Read a measured run from a CSV file.

    Columns (matched ignoring case and surrounding spaces; others are ignored): ``time_s``
    (strictly increasing, any sample rate); a speed column ``speed_m_per_s``, ``speed_mps`` or
    ``speed_kmh`` (as for :func:`read_cycle_csv`, which also reads the optional grade or
    ``elevation_m``, position and ``ambient_temperature_c`` columns); ``battery_voltage_v``
    (terminal voltage, V) and ``battery_current_a`` (A); optionally the HVAC's electrical power,
    ``hvac_power_w`` or ``heating_power_w`` and/or ``aircon_power_w`` (summed; W, >= 0). A gap in
    time longer than ``max_gap_s`` while moving is refused (the measured energy across it would be
    a guess).

    Parameters
    ----------
    path
        The CSV file.
    current_sign
        ``'discharge-positive'`` (default, tractive's convention) or ``'discharge-negative'``
        for loggers that count discharge current as negative; the current is then negated.
    name
        Name of the run (default: the file name without its extension).
    repair, max_gap_s
        Clean a logged file first, as :func:`read_cycle_csv` does (rows without a time dropped,
        repeated times merged, gaps up to ``max_gap_s`` interpolated, for the voltage and current
        too); what changed is appended to the run's ``source``.
    grade_smoothing_m
        Length of road [m] over which ``elevation_m`` is averaged (as for :func:`read_cycle_csv`).

    Raises
    ------
    InvalidInputError
        A one-line message naming the file and the column or row: a missing file or column, an
        empty, NaN or non-numeric cell, a row with too many fields, time not increasing, a
        negative speed, a voltage not above 0, or an unknown ``current_sign``.
    """
    sign = check_current_sign(current_sign)
    smoothing = check_grade_smoothing(grade_smoothing_m)
    repair = check_flag("repair", repair)
    p = as_path(path, "measured file")
    label = f"measured file '{printable(str(p))}'"
    _check_input_file(p, label)
    frame = _read_table(p, label)
    columns = {str(c).strip().lower(): c for c in frame.columns}
    shown = [printable(str(c)) for c in frame.columns]
    found = ", ".join(shown[:20]) + (f", ... ({len(shown)} columns)" if len(shown) > 20 else "")
    for col in MEASURED_COLUMNS:
        if f"{col}.1" in columns:  # pandas renames a repeated header 'x' to 'x.1'
            raise InvalidInputError(f"{label}: column '{col}' appears more than once")
        with_units = [str(c) for c in frame.columns if _BRACKETED_UNIT.fullmatch(str(c).strip())]
        if col not in columns and with_units:
            raise InvalidInputError(
                f"{label} has no column '{col}': column(s) {', '.join(repr(printable(c, 40)) for c in with_units[:4])} "
                f"give their unit in brackets; tractive's column names hold the unit themselves: {TIME_COLUMN}, a speed "
                f"column ({' or '.join(SPEED_COLUMNS)}), {', '.join(MEASURED_COLUMNS)}; rename them")
        sep = next((c for c in ";\t|" if len(columns) == 1 and col in next(iter(columns)).split(c)), None)
        if col not in columns and sep:
            raise InvalidInputError(f"{label} has no column '{col}' (columns found: {found}); the header is separated by "
                                    f"{sep!r}: the reader expects commas")
        if col not in columns:
            raise InvalidInputError(f"{label} has no column '{col}'{printable(suggest(col, columns))} (columns found: "
                                    f"{found}); a measured run needs time_s, a speed column and "
                                    f"{', '.join(MEASURED_COLUMNS)}")
    run_name = p.stem if name is None else name
    source = str(p)
    hvac_cols = [c for c in HVAC_COLUMNS if c in columns]
    if "hvac_power_w" in hvac_cols and len(hvac_cols) > 1:
        raise InvalidInputError(f"{label}: give hvac_power_w or heating_power_w/aircon_power_w, not both")
    if repair:
        max_gap_s = check_scalar("max_gap_s", max_gap_s, "s", gt=0.0)
        frame, notes = _repair_frame(frame, label, MEASURED_COLUMNS + tuple(hvac_cols), max_gap_s)
        source = _repaired_source(source, notes)
    if not repair:
        max_gap_s = check_scalar("max_gap_s", max_gap_s, "s", gt=0.0)
    cycle = _cycle_from_table(frame, label=label, name=run_name, source=source, grade_smoothing_m=smoothing,
                              repair=repair, check_gaps=True, max_gap_s=max_gap_s)
    # the same rows as the cycle reader keeps: lines whose cells are all blank are skipped
    blank = np.ones(len(frame), dtype=bool)
    for col in frame.columns:
        blank &= frame[col].astype(str).str.strip().to_numpy() == ""
    rows = frame.loc[~blank]
    voltage = _numbers(rows, columns["battery_voltage_v"], label)
    current = _numbers(rows, columns["battery_current_a"], label)
    if (voltage <= 0).any():
        i = int(np.argmax(voltage <= 0))
        raise InvalidInputError(f"{label}: battery_voltage_v must be > 0, got {voltage[i]:g} V at "
                                f"{_where(rows.index[i])}")
    with np.errstate(over="ignore", invalid="ignore"):
        bad = ~np.isfinite(voltage * current)
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidInputError(f"{label}: battery power V * I overflows at {_where(rows.index[i])}: "
                                f"{voltage[i]:g} V times {current[i]:g} A")
    if sign == "discharge-negative":
        current = -current
    hvac = None
    for col in hvac_cols:
        values = _numbers(rows, columns[col], label)
        bad = (values < 0) | (values > _MAX_HVAC_POWER_W)
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidInputError(f"{label}: {col} = {values[i]:g} W at {_where(rows.index[i])} is out of range; "
                                    f"allowed: 0 to {_MAX_HVAC_POWER_W:g} W")
        hvac = values if hvac is None else hvac + values
    return MeasuredRun(name=run_name, time_s=cycle.time_s, speed_m_per_s=cycle.speed_m_per_s,
                       battery_voltage_v=voltage, battery_current_a=current, grade_rad=cycle.grade_rad,
                       source=cycle.source, ambient_temperature_c=cycle.ambient_temperature_c, hvac_power_w=hvac)




# --------------------------------------------------------------------------------------------------
# GPX tracks
# --------------------------------------------------------------------------------------------------

#: Local names of the GPX extension elements read as the ambient temperature (degC): Garmin's
#: TrackPointExtension ``atemp`` (v1 and v2), as written by Garmin and most other loggers.
GPX_TEMPERATURE_TAGS = ("atemp",)


def _gpx_point(i: int) -> str:
    return f"track point {i + 1}"


def _gpx_temperature(point) -> str:
    for ext in point.extensions or ():
        for el in ext.iter():
            if str(el.tag).rsplit("}", 1)[-1].lower() in GPX_TEMPERATURE_TAGS and (el.text or "").strip():
                return el.text.strip()
    return ""


@keyword_hints
def read_gpx(path: str | os.PathLike[str], name: str | None = None, *, repair: bool = False,
             max_gap_s: float = DEFAULT_MAX_GAP_S, grade_smoothing_m: float = DEFAULT_GRADE_SMOOTHING_M) -> DriveCycle:
    """Read a recorded GPX track as a drive cycle (needs the ``gpx`` extra: ``pip install tractive[gpx]``).

    The points of every track and segment, in file order, are the samples: time from the point
    times (seconds after the first), speed from the positions (haversine distance over time, see
    :func:`read_cycle_csv` without a speed column), the grade from the points' elevation (as
    ``elevation_m``: jumps, standstill, smoothing over ``grade_smoothing_m`` metres, bound) and the
    ambient temperature from the Garmin ``atemp`` extension when the points carry it. Waypoints and
    routes are ignored. ``repair`` and ``max_gap_s`` are as for :func:`read_cycle_csv` (a point
    without an elevation or temperature is then filled from its neighbours); errors name the
    track point (counted from 1 in file order).

    Raises
    ------
    InvalidInputError
        The file is missing, not GPX or has no track points; a point has no time (a planned
        route, not a recording); the times do not increase; elevations or temperatures are given
        for some points only (without ``repair``); and every error of :func:`read_cycle_csv`.
    """
    p = as_path(path, "GPX file")
    repair = check_flag("repair", repair)
    label = f"GPX file '{printable(str(p))}'"
    _check_input_file(p, label)
    smoothing = check_grade_smoothing(grade_smoothing_m)
    try:
        import gpxpy
        import gpxpy.gpx
    except ImportError:
        raise InvalidInputError(f"{label}: reading GPX needs the gpxpy package: pip install 'tractive[gpx]'") from None
    try:
        with open(p, encoding="utf-8-sig") as fh:
            track = gpxpy.parse(fh)
    except (gpxpy.gpx.GPXException, ValueError, UnicodeDecodeError, OSError) as exc:
        raise InvalidInputError(f"{label} cannot be read as GPX: {_one_line(exc)}") from None
    points = [pt for trk in track.tracks for seg in trk.segments for pt in seg.points]
    if not points:
        raise InvalidInputError(f"{label} has no track points (waypoints and routes are not drive cycles)")
    for i, pt in enumerate(points):
        if pt.time is None:
            raise InvalidInputError(f"{label}: {_gpx_point(i)} has no time; a drive cycle needs a recorded track "
                                    "with a time at every point (a planned route has none)")
    t0 = points[0].time
    try:
        seconds = [(pt.time - t0).total_seconds() for pt in points]
    except TypeError:
        raise InvalidInputError(f"{label}: the track mixes times with and without a time zone") from None
    table = {TIME_COLUMN: [repr(float(s)) for s in seconds],
             LATITUDE_COLUMN: [repr(float(pt.latitude)) for pt in points],
             LONGITUDE_COLUMN: [repr(float(pt.longitude)) for pt in points]}
    if any(pt.elevation is not None for pt in points):
        table["elevation_m"] = ["" if pt.elevation is None else repr(float(pt.elevation)) for pt in points]
    temps = [_gpx_temperature(pt) for pt in points]
    if any(temps):
        table[AMBIENT_COLUMN] = temps
    frame = pd.DataFrame(table, dtype=object)
    cycle_name = p.stem if name is None else name
    source = str(p)
    if repair:
        max_gap_s = check_scalar("max_gap_s", max_gap_s, "s", gt=0.0)
        frame, notes = _repair_frame(frame, label, max_gap_s=max_gap_s, where=_gpx_point)
        source = _repaired_source(source, notes)
    return _cycle_from_table(frame, label=label, name=cycle_name, source=source, grade_smoothing_m=smoothing,
                             repair=repair, check_gaps=repair, max_gap_s=max_gap_s, where=_gpx_point)
