"""Drive cycles: speed-time traces with an optional road grade and ambient temperature.

A :class:`DriveCycle` is an immutable, validated trace ``time_s``, ``speed_m_per_s`` and
``grade_rad`` (one value per sample), with an optional ``ambient_temperature_c`` per sample.
Speed, grade and temperature are taken to vary linearly between samples, so
:attr:`DriveCycle.distance_m` is the trapezoidal integral of speed, which is exact for that
interpretation.

Built-in cycles (WLTC classes 1-3b, NEDC, UDDS, FTP-75, HWFET, US06, SC03, LA92, Japan 10-15 mode
and the four Artemis/CADC cycles) ship as package data; see :func:`list_cycles`,
:func:`cycle_table` and :func:`load_cycle`. Their origins and licences are listed in
``tractive/data/cycles/README.md``. User traces are read with :func:`read_cycle_csv` and written
with :func:`write_cycle_csv`.

Joining rule (:meth:`DriveCycle.repeat`, :meth:`DriveCycle.concat`, :func:`concatenate`)
------------------------------------------------------------------------------------------
Cycles are joined end to end, the next one shifted in time so that time keeps increasing:

- if the earlier cycle *ends* at rest and the next one *starts* at rest (speed exactly 0 at both
  samples), those two samples are the same moment of standstill and are merged: the next cycle's
  first sample is dropped and its remaining samples follow at their own spacing, so the gap at the
  join is the next cycle's first time step. The merged sample keeps the earlier cycle's grade
  (and ambient temperature).
  The distance of the result is then exactly the sum of the distances (``repeat(n)`` gives ``n``
  times the distance), because no time is added or removed;
- otherwise both samples are kept and the next cycle's first sample comes one sample step (the
  earlier cycle's :attr:`~DriveCycle.time_step_s`) after the earlier cycle's last one. Speed is
  linear across that added step, which adds ``(v_end + v_start) / 2 * step`` of distance.

The ambient temperature joins the same way; cycles with and without one cannot be joined (give
each one with :meth:`DriveCycle.with_ambient_temperature`).
"""

from __future__ import annotations

import dataclasses
import math
import types
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import pandas as pd

from tractive._checks import as_finite_array, check_memory, check_numbers, check_scalar, is_integer_number, keyword_hints
from tractive.errors import InvalidInputError
from tractive.units import M_PER_S_PER_KMH

# memory of a cycle while it is built [bytes per sample]: time, speed and grade, the interpolation
# or concatenation temporaries and the distance computed by the constructor
_BYTES_PER_SAMPLE = 96

__all__ = [
    "DriveCycle",
    "concatenate",
    "TIME_COLUMN",
    "SPEED_COLUMNS",
    "GRADE_COLUMNS",
    "read_only_array",
    "HALF_PI",
    "checked_vector",
    "LATITUDE_COLUMN",
    "LONGITUDE_COLUMN",
    "AMBIENT_COLUMN",
    "AMBIENT_TEMPERATURE_RANGE_C",
]

#: Name of the time column of a cycle CSV file (s).
TIME_COLUMN = "time_s"
#: Accepted speed columns of a cycle CSV file, in order of preference, with their factor to m/s.
SPEED_COLUMNS: Mapping[str, float] = types.MappingProxyType(
    {"speed_m_per_s": 1.0, "speed_mps": 1.0, "speed_kmh": M_PER_S_PER_KMH}
)
#: Accepted grade columns of a cycle CSV file (at most one may be present).
GRADE_COLUMNS = ("grade", "grade_rad", "elevation_m")
#: Optional position columns of a cycle CSV file (degrees, WGS 84): both or neither.
LATITUDE_COLUMN = "latitude_deg"
LONGITUDE_COLUMN = "longitude_deg"
#: Optional per-sample ambient (outside air) temperature column of a cycle CSV file (degC).
AMBIENT_COLUMN = "ambient_temperature_c"
#: Accepted ambient temperatures (degC), inclusive: beyond the coldest (about -60 degC in
#: inhabited places) and hottest (about 55 degC) air temperatures cars are driven in; a value
#: outside is a unit or logging error (kelvin, Fahrenheit, a sensor's error code).
AMBIENT_TEMPERATURE_RANGE_C = (-60.0, 60.0)


HALF_PI = math.pi / 2.0


# --------------------------------------------------------------------------------------------------
# DriveCycle
# --------------------------------------------------------------------------------------------------


def read_only_array(arr: np.ndarray) -> np.ndarray:
    out = np.array(arr, dtype=float, copy=True)
    out.flags.writeable = False
    return out


def checked_vector(label: str, values: Any, unit: str, n: int, time: np.ndarray) -> np.ndarray:
    """``values`` as a float vector of length ``n``; a non-finite entry is reported by its time."""
    check_numbers(label, values, unit)
    try:
        raw = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raw = None  # as_finite_array below raises the error
    if raw is not None and raw.ndim == 1:
        if raw.size != n:
            raise InvalidInputError(f"{label} has {raw.size} values but time_s has {n}; they must have equal lengths")
        bad = ~np.isfinite(raw)
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidInputError(f"{label} is not finite ({raw[i]}) at t = {time[i]:g} s (index {i})")
    return as_finite_array(label, values, unit, min_size=n)


@dataclasses.dataclass(frozen=True)
class DriveCycle:
    """A validated, immutable speed-time trace.

    Parameters
    ----------
    name
        Short name of the cycle (for reports).
    time_s
        Sample times (s), finite and strictly increasing; at least 2 samples. They need not start
        at 0 nor be evenly spaced.
    speed_m_per_s
        Vehicle speed at each sample (m/s), finite and >= 0.
    grade_rad
        Road grade angle at each sample (rad, positive uphill), finite with ``|grade| < pi/2``.
        ``None`` (the default) means a level road; a single number applies to every sample.
    source
        Where the trace comes from (free text).
    ambient_temperature_c
        Ambient (outside air) temperature at each sample (degC), finite and within
        :data:`AMBIENT_TEMPERATURE_RANGE_C`; a single number applies to every sample. ``None``
        (the default) means not given. It is carried through :meth:`segment`, :meth:`resample`,
        :meth:`repeat`, :meth:`concat` and :func:`~tractive.cycles.csv.write_cycle_csv`.

    Notes
    -----
    The arrays are stored as read-only float copies. Speed, grade and temperature are taken as
    linear between samples.

    Raises
    ------
    InvalidInputError
        Naming the problem: too few samples, a non-finite or non-increasing time (with the index
        and times), a negative or non-finite speed or an out-of-range grade (with the time), or
        arrays of different lengths.
    """

    name: str
    time_s: np.ndarray
    speed_m_per_s: np.ndarray
    grade_rad: np.ndarray | None = None
    source: str = ""
    ambient_temperature_c: np.ndarray | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InvalidInputError(f"DriveCycle.name must be a non-empty string, got {self.name!r}")
        if not isinstance(self.source, str):
            raise InvalidInputError(f"DriveCycle.source must be a string, got {self.source!r}")
        who = f"DriveCycle '{self.name}'"

        time = as_finite_array(f"{who} time_s", self.time_s, "s", min_size=0)
        if time.size < 2:
            raise InvalidInputError(f"{who} needs at least 2 samples, got {time.size}")
        with np.errstate(over="ignore", invalid="ignore"):
            step = np.diff(time)
            span = time[-1] - time[0]
        if (step > 0).all() and not (np.isfinite(step).all() and np.isfinite(span)):
            raise InvalidInputError(
                f"{who} time_s spans {time[0]:g} to {time[-1]:g} s: too long a span to compute with (the time "
                "differences overflow)"
            )
        if not (step > 0).all():
            i = int(np.argmax(~(step > 0)))
            what = "repeats" if time[i + 1] == time[i] else "goes back from"
            raise InvalidInputError(
                f"{who} time_s must be strictly increasing: time_s[{i + 1}] = {time[i + 1]:g} s "
                f"{what} time_s[{i}] = {time[i]:g} s"
            )

        n = time.size
        speed = checked_vector(f"{who} speed_m_per_s", self.speed_m_per_s, "m/s", n, time)
        if (speed < 0).any():
            i = int(np.argmax(speed < 0))
            raise InvalidInputError(
                f"{who} speed_m_per_s must be >= 0, got {speed[i]:g} m/s at t = {time[i]:g} s (index {i})"
            )
        speed = speed + 0.0  # turns -0.0 into 0.0
        with np.errstate(over="ignore", invalid="ignore"):
            distance = float(np.trapezoid(speed, time))
        if not math.isfinite(distance):
            raise InvalidInputError(
                f"{who} speed_m_per_s up to {speed.max():g} m/s over {time[-1] - time[0]:g} s gives a distance "
                "too large to compute with (it overflows)"
            )

        if self.grade_rad is None:
            grade = np.zeros(n)
        elif np.ndim(self.grade_rad) == 0:
            g = check_scalar(f"{who} grade_rad", self.grade_rad, "rad", gt=-HALF_PI, lt=HALF_PI)
            grade = np.full(n, g)
        else:
            grade = checked_vector(f"{who} grade_rad", self.grade_rad, "rad", n, time)
        bad = ~(np.abs(grade) < HALF_PI)
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidInputError(
                f"{who} grade_rad must be between -pi/2 and pi/2 rad (exclusive), got {grade[i]:g} rad "
                f"at t = {time[i]:g} s (index {i})"
            )

        ambient = checked_ambient(f"{who} ambient_temperature_c", self.ambient_temperature_c, n, time)

        object.__setattr__(self, "time_s", read_only_array(time))
        object.__setattr__(self, "speed_m_per_s", read_only_array(speed))
        object.__setattr__(self, "grade_rad", read_only_array(grade))
        object.__setattr__(self, "ambient_temperature_c", None if ambient is None else read_only_array(ambient))

    # The generated methods would compare and hash arrays element-wise; compare values instead.
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, DriveCycle):
            return NotImplemented
        return (
            self.name == other.name
            and self.source == other.source
            and np.array_equal(self.time_s, other.time_s)
            and np.array_equal(self.speed_m_per_s, other.speed_m_per_s)
            and np.array_equal(self.grade_rad, other.grade_rad)
            and _same_optional(self.ambient_temperature_c, other.ambient_temperature_c)
        )

    def __hash__(self) -> int:
        ambient = None if self.ambient_temperature_c is None else self.ambient_temperature_c.tobytes()
        return hash((self.name, self.source, self.time_s.tobytes(), self.speed_m_per_s.tobytes(), self.grade_rad.tobytes(),
                     ambient))

    def __repr__(self) -> str:
        return (
            f"DriveCycle(name={self.name!r}, n_samples={self.n_samples}, duration_s={self.duration_s:g}, "
            f"distance_m={self.distance_m:.6g}, max_speed_m_per_s={self.max_speed_m_per_s:.6g})"
        )

    def _repr_html_(self) -> str:
        import html

        rows = [("samples", f"{self.n_samples:,}"), ("duration", f"{self.duration_s:g} s"),
                ("distance", f"{self.distance_m / 1e3:.3f} km"), ("max speed", f"{self.max_speed_m_per_s * 3.6:.1f} km/h"),
                ("mean speed", f"{self.mean_speed_m_per_s * 3.6:.1f} km/h"),
                ("grade", "level" if not np.any(self.grade_rad) else
                 f"{np.degrees(self.grade_rad.min()):.2f} to {np.degrees(self.grade_rad.max()):.2f} deg")]
        body = "".join(f"<tr><td>{k}</td><td>{html.escape(v)}</td></tr>" for k, v in rows)
        source = f"<p><small>{html.escape(self.source)}</small></p>" if self.source else ""
        return f"<div><b>DriveCycle</b> {html.escape(self.name)}<table>{body}</table>{source}</div>"

    # ---------------------------------------------------------------------------- properties

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.time_s.size)

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample (s)."""
        return float(self.time_s[-1] - self.time_s[0])

    @property
    def distance_m(self) -> float:
        """Distance travelled (m): trapezoidal integral, exact for speed linear between samples."""
        return float(np.trapezoid(self.speed_m_per_s, self.time_s))

    @property
    def max_speed_m_per_s(self) -> float:
        """Highest speed (m/s)."""
        return float(self.speed_m_per_s.max())

    @property
    def mean_speed_m_per_s(self) -> float:
        """Mean speed including stops, distance / duration (m/s)."""
        return self.distance_m / self.duration_s

    @property
    def time_step_s(self) -> float:
        """Median spacing of the samples (s)."""
        return float(np.median(np.diff(self.time_s)))

    # ---------------------------------------------------------------------------- operations

    def repeat(self, n: int, *, name: str | None = None) -> DriveCycle:
        """The cycle driven ``n`` times in a row (``n >= 1``), joined by the module's joining rule.

        For a cycle that starts and ends at rest the result has exactly ``n`` times the distance
        and duration.
        """
        if not is_integer_number(n):
            raise InvalidInputError(f"repeat count n must be a whole number >= 1, got {n!r}")
        check_scalar("repeat count n", n, ge=1)
        check_memory(int(n) * self.n_samples, _BYTES_PER_SAMPLE, f"cycle '{self.name}' repeated {int(n):,} times "
                     f"({int(n) * self.n_samples:,} samples)", "repeat it fewer times or resample it")
        return concatenate([self] * int(n), name=name or (self.name if n == 1 else f"{self.name}x{int(n)}"))

    def concat(self, other: DriveCycle, *, name: str | None = None) -> DriveCycle:
        """This cycle followed by ``other``, joined by the module's joining rule."""
        return concatenate([self, other], name=name)

    def segment(self, start_s: float, end_s: float, *, name: str | None = None, rebase: bool = True) -> DriveCycle:
        """The samples with ``start_s <= time_s <= end_s`` (both ends inclusive).

        ``start_s`` and ``end_s`` are on this cycle's own time axis. With ``rebase`` (the default)
        the time of the result starts at 0. Consecutive segments that share a boundary sample
        have distances that add up to the distance of their union.

        Raises
        ------
        InvalidInputError
            If the range is empty or reversed, reaches outside the cycle, or holds fewer than two
            samples.
        """
        a = check_scalar("segment start_s", start_s, "s")
        b = check_scalar("segment end_s", end_s, "s")
        t = self.time_s
        tol = 1e-9 * max(1.0, abs(float(t[0])), abs(float(t[-1])))
        if not b > a:
            raise InvalidInputError(f"segment of '{self.name}' is empty: end_s = {b:g} s must be after start_s = {a:g} s")
        if a < t[0] - tol or b > t[-1] + tol:
            raise InvalidInputError(
                f"segment {a:g}-{b:g} s is outside cycle '{self.name}', which runs from {t[0]:g} to {t[-1]:g} s"
            )
        keep = (t >= a - tol) & (t <= b + tol)
        if keep.sum() < 2:
            raise InvalidInputError(
                f"segment {a:g}-{b:g} s of cycle '{self.name}' holds {int(keep.sum())} sample(s); at least 2 are needed"
            )
        time = t[keep]
        if rebase:
            time = time - time[0]
        return DriveCycle(
            name=name or f"{self.name}[{a:g}-{b:g} s]",
            time_s=time,
            speed_m_per_s=self.speed_m_per_s[keep],
            grade_rad=self.grade_rad[keep],
            source=self.source,
            ambient_temperature_c=None if self.ambient_temperature_c is None else self.ambient_temperature_c[keep],
        )

    def resample(self, time_step_s: float) -> DriveCycle:
        """The cycle on a uniform grid ``t0, t0 + dt, ...`` that stays within the cycle.

        Speed and grade are interpolated linearly; nothing is extrapolated, so if the duration is
        not a multiple of ``time_step_s`` the tail after the last grid point is dropped. Distance is
        kept exactly when every original sample time lies on the new grid (for example 1 s to
        0.5 s).
        """
        dt = check_scalar("resample time_step_s", time_step_s, "s", gt=0)
        t0, t1 = float(self.time_s[0]), float(self.time_s[-1])
        steps = (t1 - t0) / dt + 1e-9  # inf for a step of 1e-300 s
        check_memory(steps + 1, _BYTES_PER_SAMPLE, f"cycle '{self.name}' resampled to {dt:g} s "
                     f"({steps + 1:.3g} samples)", "choose a longer time step")
        n = int(math.floor(steps)) + 1
        if n < 2:
            raise InvalidInputError(
                f"resample time_step_s = {dt:g} s is longer than cycle '{self.name}' ({t1 - t0:g} s)"
            )
        grid = np.minimum(t0 + dt * np.arange(n), t1)
        return DriveCycle(
            name=self.name,
            time_s=grid,
            speed_m_per_s=np.interp(grid, self.time_s, self.speed_m_per_s),
            grade_rad=np.interp(grid, self.time_s, self.grade_rad),
            source=self.source,
            ambient_temperature_c=(None if self.ambient_temperature_c is None
                                   else np.interp(grid, self.time_s, self.ambient_temperature_c)),
        )

    def with_ambient_temperature(self, temperature_c: Any) -> DriveCycle:
        """The same cycle with an ambient temperature (degC): one number for every sample, or one per sample.

        Raises :class:`InvalidInputError` for a value that is not finite or outside
        :data:`AMBIENT_TEMPERATURE_RANGE_C`.
        """
        return dataclasses.replace(self, ambient_temperature_c=temperature_c)

    def to_frame(self) -> pd.DataFrame:
        """The samples as a DataFrame: time_s, speed_m_per_s, speed_kmh, grade_rad and, when the cycle
        has one, ambient_temperature_c."""
        columns = {
            "time_s": np.array(self.time_s),
            "speed_m_per_s": np.array(self.speed_m_per_s),
            "speed_kmh": self.speed_m_per_s / M_PER_S_PER_KMH,
            "grade_rad": np.array(self.grade_rad),
        }
        if self.ambient_temperature_c is not None:
            columns[AMBIENT_COLUMN] = np.array(self.ambient_temperature_c)
        return pd.DataFrame(columns)


# a keyword typo (grade=, speed=) names the nearest field
DriveCycle.__init__ = keyword_hints(DriveCycle.__init__)


def _same_optional(a: np.ndarray | None, b: np.ndarray | None) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return bool(np.array_equal(a, b))


def checked_ambient(label: str, values: Any, n: int, time: np.ndarray) -> np.ndarray | None:
    """An ambient temperature (degC) as a vector of length ``n`` (a number is repeated), or None.

    A value that is not finite or outside :data:`AMBIENT_TEMPERATURE_RANGE_C` is refused, named by
    its time.
    """
    if values is None:
        return None
    lo, hi = AMBIENT_TEMPERATURE_RANGE_C
    if np.ndim(values) == 0:
        return np.full(n, check_scalar(label, values, "degC", ge=lo, le=hi))
    temp = checked_vector(label, values, "degC", n, time)
    bad = ~((temp >= lo) & (temp <= hi))
    if bad.any():
        i = int(np.argmax(bad))
        raise InvalidInputError(f"{label} must be between {lo:g} and {hi:g} degC, got {temp[i]:g} degC at "
                                f"t = {time[i]:g} s (index {i})")
    return temp


def concatenate(cycles: Iterable[DriveCycle], *, name: str | None = None) -> DriveCycle:
    """Join cycles end to end by the module's joining rule (see the module docstring).

    The result's time starts where the first cycle's does; its name is the names joined by ``+``
    unless ``name`` is given, and its source the distinct sources joined by ``; ``.
    """
    items = list(cycles)
    if not items:
        raise InvalidInputError("concatenate needs at least one DriveCycle, got none")
    for i, c in enumerate(items):
        if not isinstance(c, DriveCycle):
            raise InvalidInputError(f"concatenate: item {i} is not a DriveCycle, got {type(c).__name__}")
    with_ambient = [c.ambient_temperature_c is not None for c in items]
    if any(with_ambient) and not all(with_ambient):
        i = with_ambient.index(not with_ambient[0])
        has, lacks = (items[0], items[i]) if with_ambient[0] else (items[i], items[0])
        raise InvalidInputError(f"concatenate: cycle '{has.name}' has an ambient temperature and '{lacks.name}' has "
                                "none; give every cycle one (DriveCycle.with_ambient_temperature) or none")
    ambients = [items[0].ambient_temperature_c] if with_ambient[0] else None
    times = [items[0].time_s]
    speeds = [items[0].speed_m_per_s]
    grades = [items[0].grade_rad]
    prev = items[0]
    t_end = float(prev.time_s[-1])
    for c in items[1:]:
        if prev.speed_m_per_s[-1] == 0.0 and c.speed_m_per_s[0] == 0.0:
            shift = t_end - float(c.time_s[0])
            times.append(c.time_s[1:] + shift)
            speeds.append(c.speed_m_per_s[1:])
            grades.append(c.grade_rad[1:])
            if ambients is not None:
                ambients.append(c.ambient_temperature_c[1:])
        else:
            shift = t_end + prev.time_step_s - float(c.time_s[0])
            times.append(c.time_s + shift)
            speeds.append(c.speed_m_per_s)
            grades.append(c.grade_rad)
            if ambients is not None:
                ambients.append(c.ambient_temperature_c)
        t_end = float(c.time_s[-1]) + shift
        prev = c
    sources: list[str] = []
    for c in items:
        if c.source and c.source not in sources:
            sources.append(c.source)
    return DriveCycle(
        name=name or "+".join(c.name for c in items),
        time_s=np.concatenate(times),
        speed_m_per_s=np.concatenate(speeds),
        grade_rad=np.concatenate(grades),
        source="; ".join(sources),
        ambient_temperature_c=None if ambients is None else np.concatenate(ambients),
    )


