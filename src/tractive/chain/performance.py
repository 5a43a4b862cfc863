"""Full-throttle performance: acceleration times, top speed and gradeability (a forward simulation).

The backward chain (:mod:`tractive.chain.simulate`) asks what a cycle costs; this module asks what
the vehicle can do with the accelerator to the floor. At every speed the drive force at the
wheels is the smallest of what the limits allow:

- **motor**: torque ``T <= max_torque_n_m`` and shaft power ``T omega <= max_power_w``, nothing
  above ``max_speed_rad_per_s`` (``omega = v G / r``, the reduction ``G`` of ``[transmission]``);
  wheel force ``F = T G eta_t / r``. With a gearbox every gear is tried and the one with the
  largest drive force taken (the first of equals): the driver shifts at the best acceleration;
- **battery**: terminal power ``P = P_motor,electrical / eta_converter + P_aux`` at most
  ``min(max_discharge_power_w, E^2 / (4 R))`` (the most a source of EMF ``E`` behind ``R`` can
  give); the current follows from ``E I - R I^2 = P`` and the terminal voltage sags to
  ``V = E - I R``. ``E`` and ``R`` are the pack's at the starting SOC (default: the battery's
  start SOC), held through the run: a 0-100 km/h run draws well under 1 % of a pack;
- **traction**: the driven tyres push with at most ``mu N`` (``[performance]``), ``N`` the load
  on the driven axle, ``N = f m g cos(a) -/+ (m a + m g sin(a)) h / L`` for front/rear drive
  (static share ``f``, load transfer to the rear when accelerating or climbing), ``N = m g cos(a)``
  for all-wheel drive (an ideal split between the axles). With ``a = (F - F_road) / m_i`` this is
  linear in ``F``; front drive, on the flat, with no road load, it gives the grip-limited
  acceleration ``a = mu f g / (1 + mu h / L)`` (rear: ``mu (1 - f) g / (1 - mu h / L)``, all: ``mu g``).

The road load is that of :mod:`tractive.physics.roadload` (aerodynamic drag with the ambient wind,
rolling resistance ``(Cr0 + Cr1 v) m g cos(a)``, grade ``m g sin(a)``) plus ``body.extra_force_n``;
the inertial mass ``m_i`` carries the rotating-mass allowance. The aerodynamic forces' own effect
on the axle loads (lift, pitching moment) is left out.

Because the drive force depends on speed only (the battery state is held), the acceleration run
is the autonomous equation ``m_i dv/dt = F(v) - F_road(v)``, integrated in speed rather than time:
``t(v) = integral m_i / (F - F_road) dv`` and ``s(v) = integral m_i v / (F - F_road) dv`` by the
trapezoidal rule on a grid of 0.01 m/s that contains every reported speed and the motor's base
speed (in every gear). It is exact where ``1 / a`` is linear in speed: constant force (``t = m v / F``) and
constant power without drag (``t = m v^2 / (2 P)``). The time series is that run resampled in
time. Top speed is where the drive force at full throttle meets the road load on the flat (or
the motor's top speed in the top gear, whichever is lower); the gradeability at a speed is the steepest grade on
which the drive force still balances the road load there; from standstill, the steepest grade on
which the vehicle can start.

Outputs (:func:`run_performance`): 0-100 km/h, 0-60 mph (also with the one-foot rollout that US
magazines subtract), 80-120 km/h, top speed and what sets it, gradeability at a speed and from
standstill, the launch acceleration and the limit that holds it, the peak battery power and
current and the lowest terminal voltage. A speed the vehicle cannot reach (at or above its top
speed) gives ``None``; the run goes to the motor's top speed, or to just below a top speed where
the drive force meets the road load and on to any reported speed below it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from tractive._checks import check_numbers, check_scalar, keyword_hints
from tractive.errors import InvalidInputError
from tractive.output.results import Summary
from tractive.physics.motor import electrical_power_w
from tractive.physics.roadload import aerodynamic_drag_force_n, grade_force_n, rolling_resistance_force_n
from tractive.units import M_PER_S_PER_KMH
from tractive.vehicle.params import Performance, Vehicle

__all__ = [
    "LIMITS",
    "GRADE_SEARCH_LIMIT_DEG",
    "MPH_M_PER_S",
    "ROLLOUT_M",
    "PerformanceResult",
    "performance_parameters",
    "road_load_n",
    "full_throttle",
    "acceleration_run",
    "top_speed",
    "gradeability",
    "run_performance",
]

#: What can hold the drive force at full throttle, in the order they are tested.
LIMITS = ("motor torque", "motor power", "battery power", "traction", "motor speed")
#: One mile per hour [m/s] (exact).
MPH_M_PER_S = 0.44704
#: The rollout US magazines subtract from a 0-60 mph time: the first foot of travel [m].
ROLLOUT_M = 0.3048
#: Speed step of the acceleration integral [m/s].
SPEED_STEP_M_PER_S = 0.01
#: Time step of the returned time series [s].
TIME_STEP_S = 0.05
#: A speed just above standstill: where rolling resistance already acts [m/s].
_CREEP_M_PER_S = 1e-9
#: Steepest grade searched for the gradeability [deg] (about 173 %): a result of it means "at least".
GRADE_SEARCH_LIMIT_DEG = 60.0
_MAX_GRADE_RAD = math.radians(GRADE_SEARCH_LIMIT_DEG)
_BISECTIONS = 60


@dataclass(frozen=True)
class PerformanceResult:
    """Full-throttle figures of a vehicle.

    Attributes
    ----------
    summary
        The figures (see :func:`run_performance`); times in s, speeds in km/h, grades in % and deg.
    timeseries
        The 0-to-top acceleration run in time: ``time_s``, ``speed_m_per_s``, ``distance_m``,
        ``acceleration_m_per_s2``, ``drive_force_n``, ``road_load_n``, ``traction_limit_n``,
        ``limit``, ``motor_speed_rad_per_s``, ``motor_torque_n_m``, ``motor_shaft_power_w``,
        ``battery_power_w``, ``battery_current_a``, ``battery_voltage_v``, ``gear``.
    """

    summary: dict
    timeseries: pd.DataFrame


def performance_parameters(vehicle: Vehicle) -> Performance:
    """The vehicle's ``[performance]`` table, or its documented defaults when it has none."""
    return vehicle.performance if vehicle.performance is not None else Performance()


def _vehicle(vehicle) -> Vehicle:
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"vehicle must be a tractive Vehicle, got {type(vehicle).__name__}")
    return vehicle


def road_load_n(vehicle: Vehicle, speed_m_per_s, grade_rad=0.0) -> np.ndarray:
    """Road load at steady speed [N]: drag, rolling resistance, grade and ``body.extra_force_n``.

    Rolling resistance acts from the first movement (it is evaluated just above standstill at
    ``v = 0``), so the result is what the drive force must exceed to start or keep moving.
    """
    v = np.maximum(np.asarray(speed_m_per_s, dtype=float), _CREEP_M_PER_S)
    rl = vehicle.road_load_coefficients
    body, amb = vehicle.body, vehicle.ambient
    g = amb.gravity_m_per_s2
    force = rolling_resistance_force_n(v, body.mass_kg, rl["cr0"], grade_rad, g)
    force = force + rl["cr1"] * v * body.mass_kg * g * np.cos(grade_rad)
    if rl["drag_area_m2"] > 0.0:
        force = force + aerodynamic_drag_force_n(v, rl["air_density_kg_per_m3"], rl["drag_area_m2"], 1.0,
                                                 amb.wind_speed_m_per_s)
    return np.asarray(force + grade_force_n(body.mass_kg, grade_rad, g) + body.extra_force_n, dtype=float)


def _battery_state(vehicle: Vehicle, soc):
    b = vehicle.battery
    s = b.start_soc if soc is None else check_scalar("soc", soc, "", ge=b.soc_min, le=b.soc_max)
    emf = float(b.emf_at(s))
    res = float(b.resistance_at(s))
    limit = emf * emf / (4.0 * res)
    if b.max_discharge_power_w is not None:
        limit = min(limit, b.max_discharge_power_w)
    return s, emf, res, limit


def _terminal_power_w(vehicle, w_m, torque):
    m = vehicle.motor
    p_elec = electrical_power_w(m, w_m, torque)
    p_dc = np.where(p_elec >= 0.0, p_elec / m.converter_efficiency, p_elec * m.converter_efficiency)
    return p_elec, p_dc + vehicle.auxiliary.power_w


@keyword_hints
def full_throttle(vehicle: Vehicle, speed_m_per_s, grade_rad=0.0, *, soc: float | None = None) -> dict:
    """Drive force and the state of the drivetrain at full throttle, at each speed.

    Parameters
    ----------
    vehicle
        The vehicle; grip and geometry from its ``[performance]`` table (defaults without one).
    speed_m_per_s : array_like
        Speeds [m/s], >= 0.
    grade_rad : float
        Road grade [rad], uphill positive.
    soc : float, optional
        State of charge whose EMF and resistance hold (default: the battery's start SOC).

    Returns
    -------
    dict of ndarray
        ``drive_force_n`` (at the contact patch), ``road_load_n``, ``net_force_n``,
        ``acceleration_m_per_s2``, ``traction_limit_n``, ``driven_axle_load_n`` (at the achieved
        acceleration; the total for all-wheel drive), ``limit`` (one of :data:`LIMITS`),
        ``motor_speed_rad_per_s``, ``motor_torque_n_m``, ``motor_shaft_power_w``,
        ``motor_electrical_power_w``, ``battery_power_w``, ``battery_current_a``,
        ``battery_voltage_v``, ``battery_emf_v``, ``gear`` (1 the first; with a gearbox the gear
        with the largest drive force, the first of equals).
    """
    vehicle = _vehicle(vehicle)
    check_numbers("speed_m_per_s", speed_m_per_s, "m/s")
    try:
        v = np.atleast_1d(np.asarray(speed_m_per_s, dtype=float))
    except (TypeError, ValueError):
        raise InvalidInputError(f"speed_m_per_s must be numeric [m/s], got {speed_m_per_s!r:.60}") from None
    if not np.all(np.isfinite(v)) or np.any(v < 0.0):
        bad = v[~(np.isfinite(v) & (v >= 0.0))][0]
        raise InvalidInputError(f"speed_m_per_s must be finite and >= 0 m/s, got {bad:g} m/s")
    theta = check_scalar("grade_rad", grade_rad, "rad", gt=-math.pi / 2, lt=math.pi / 2)
    tr = vehicle.transmission
    gears = [_in_gear(vehicle, v, theta, soc, ratio, eta) for ratio, eta in zip(tr.ratios, tr.efficiencies)]
    if len(gears) == 1:
        return {**gears[0], "gear": np.ones(v.shape, dtype=np.int64)}
    # a gearbox: at every speed the gear with the largest drive force (the first of equals; the top
    # gear where every gear is beyond the motor's top speed)
    force = np.array([g["drive_force_n"] for g in gears])
    best = np.argmax(force, axis=0)
    beyond = np.all(np.array([g["limit"] == "motor speed" for g in gears]), axis=0)
    best[beyond] = len(gears) - 1
    out = {key: np.choose(best, [g[key] for g in gears]) for key in gears[0]}
    out["limit"] = np.asarray(out["limit"], dtype=object)
    out["gear"] = best.astype(np.int64) + 1
    return out


def _in_gear(vehicle: Vehicle, v: np.ndarray, theta: float, soc, gear_ratio: float, efficiency: float) -> dict:
    """:func:`full_throttle` in one gear of ratio ``gear_ratio`` and efficiency ``efficiency``."""
    perf = performance_parameters(vehicle)
    body, motor = vehicle.body, vehicle.motor
    _, emf, res, p_batt_max = _battery_state(vehicle, soc)
    g = vehicle.ambient.gravity_m_per_s2
    m, m_i = body.mass_kg, body.inertial_mass_kg
    ratio = gear_ratio / body.wheel_radius_m  # motor rad/s per m/s, and wheel N per motor N m (before losses)

    w_m = v * ratio
    over_speed = w_m > motor.max_speed_rad_per_s * (1.0 + 1e-12)  # rounding of v G / r at the top speed
    with np.errstate(divide="ignore"):
        t_power = np.where(w_m > 0.0, motor.max_power_w / np.where(w_m > 0.0, w_m, 1.0), np.inf)
    t_motor = np.where(over_speed, 0.0, np.minimum(motor.max_torque_n_m, t_power))
    limit = np.where(t_motor < motor.max_torque_n_m, "motor power", "motor torque").astype(object)
    limit[over_speed] = "motor speed"

    # battery: the largest torque whose terminal power stays within the limit (bisection)
    _, p_term = _terminal_power_w(vehicle, w_m, t_motor)
    battery_held = p_term > p_batt_max
    if np.any(battery_held):
        lo = np.zeros(int(battery_held.sum()))
        hi = t_motor[battery_held].copy()
        w_b = w_m[battery_held]
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            ok = _terminal_power_w(vehicle, w_b, mid)[1] <= p_batt_max
            lo = np.where(ok, mid, lo)
            hi = np.where(ok, hi, mid)
        t_motor = t_motor.copy()
        t_motor[battery_held] = lo
        limit[battery_held] = "battery power"
    f_motor = t_motor * ratio * efficiency

    # traction: mu times the driven axle's load, with the load transfer at the resulting acceleration
    f_road = road_load_n(vehicle, v, theta)
    mu, h_l = perf.tyre_friction_coefficient, perf.cg_height_m / perf.wheelbase_m
    weight = m * g
    if perf.driven_axle == "all":
        f_trac = np.full(v.shape, mu * weight * math.cos(theta))
    else:
        sign, share = (1.0, perf.front_weight_fraction) if perf.driven_axle == "front" else \
            (-1.0, 1.0 - perf.front_weight_fraction)
        f_trac = mu * (share * weight * math.cos(theta) - sign * h_l * (weight * math.sin(theta) - m / m_i * f_road)) \
            / (1.0 + sign * mu * m / m_i * h_l)
        f_trac = np.maximum(f_trac, 0.0)
    grip_held = (f_trac < f_motor) & ~over_speed
    f_drive = np.where(grip_held, f_trac, f_motor)
    limit[grip_held] = "traction"
    t_motor = np.where(grip_held, f_drive / (ratio * efficiency), t_motor)

    p_elec, p_term = _terminal_power_w(vehicle, w_m, t_motor)
    disc = np.maximum(emf * emf - 4.0 * res * p_term, 0.0)
    current = 2.0 * p_term / (emf + np.sqrt(disc))
    accel = (f_drive - f_road) / m_i
    if perf.driven_axle == "all":
        axle = np.full(v.shape, weight * math.cos(theta))
    else:
        axle = share * weight * math.cos(theta) - sign * (m * accel + weight * math.sin(theta)) * h_l
    return {
        "drive_force_n": f_drive,
        "road_load_n": f_road,
        "net_force_n": f_drive - f_road,
        "acceleration_m_per_s2": accel,
        "traction_limit_n": f_trac,
        "driven_axle_load_n": axle,
        "limit": limit,
        "motor_speed_rad_per_s": w_m,
        "motor_torque_n_m": t_motor,
        "motor_shaft_power_w": t_motor * w_m,
        "motor_electrical_power_w": p_elec,
        "battery_power_w": p_term,
        "battery_current_a": current,
        "battery_voltage_v": emf - current * res,
        "battery_emf_v": np.full(v.shape, emf),
    }


def _net_force(vehicle, v, grade, soc) -> float:
    return float(full_throttle(vehicle, [v], grade, soc=soc)["net_force_n"][0])


@keyword_hints
def top_speed(vehicle: Vehicle, *, soc: float | None = None) -> tuple[float, str]:
    """Highest steady speed on the flat [m/s] and what sets it.

    Returns ``(speed_m_per_s, limit)``: the speed where the full-throttle drive force meets the
    road load (``limit`` the limit holding the drive force there), or the motor's top speed
    (``'motor speed'``); ``(0.0, limit)`` if the vehicle cannot start on the flat.
    """
    vehicle = _vehicle(vehicle)
    v_motor = vehicle.motor.max_speed_rad_per_s * vehicle.body.wheel_radius_m / vehicle.transmission.ratios[-1]
    grid = np.linspace(0.0, v_motor, max(int(v_motor / 0.05), 2) + 1)
    state = full_throttle(vehicle, grid, soc=soc)
    net = state["net_force_n"]
    if net[0] <= 0.0:
        return 0.0, str(state["limit"][0])
    stalled = np.flatnonzero(net <= 0.0)
    if stalled.size == 0:
        return float(v_motor), "motor speed"
    lo, hi = float(grid[stalled[0] - 1]), float(grid[stalled[0]])
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if _net_force(vehicle, mid, 0.0, soc) > 0.0:
            lo = mid
        else:
            hi = mid
    return lo, str(full_throttle(vehicle, [lo], soc=soc)["limit"][0])


@keyword_hints
def gradeability(vehicle: Vehicle, speed_m_per_s: float = 0.0, *, soc: float | None = None) -> float | None:
    """Steepest grade [rad] on which full throttle still holds ``speed_m_per_s`` (0: can start).

    ``None`` if the speed cannot be held even on the flat (above top speed); at most 60 degrees
    are searched (a result of 60 degrees means "at least").
    """
    vehicle = _vehicle(vehicle)
    v = check_scalar("speed_m_per_s", speed_m_per_s, "m/s", ge=0.0)
    if _net_force(vehicle, v, 0.0, soc) <= 0.0:
        return None
    if _net_force(vehicle, v, _MAX_GRADE_RAD, soc) > 0.0:
        return _MAX_GRADE_RAD
    lo, hi = 0.0, _MAX_GRADE_RAD
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if _net_force(vehicle, v, mid, soc) > 0.0:
            lo = mid
        else:
            hi = mid
    return lo


def _speed_grid(vehicle, v_end, marks):
    base = [vehicle.motor.max_power_w / vehicle.motor.max_torque_n_m * vehicle.body.wheel_radius_m / ratio
            for ratio in vehicle.transmission.ratios]  # base speed of the motor in every gear [m/s]
    n = max(int(math.ceil(v_end / SPEED_STEP_M_PER_S)), 1)
    extra = [x for x in (*marks, *base) if 0.0 < x < v_end]
    return np.unique(np.concatenate([np.linspace(0.0, v_end, n + 1), extra]))


@keyword_hints
def acceleration_run(vehicle: Vehicle, end_speed_m_per_s: float, *, grade_rad: float = 0.0, soc: float | None = None,
                     marks=()) -> dict:
    """Full-throttle run from standstill to ``end_speed_m_per_s``, integrated in speed.

    Returns a mapping of arrays over a speed grid (``speed_m_per_s``, ``time_s``, ``distance_m``,
    ``battery_energy_j`` and every key of :func:`full_throttle`); the grid holds each speed of
    ``marks``. Raises :class:`InvalidInputError` if the end speed is not reachable (at or above
    the speed where the drive force meets the road load).
    """
    vehicle = _vehicle(vehicle)
    v_end = check_scalar("end_speed_m_per_s", end_speed_m_per_s, "m/s", gt=0.0)
    v = _speed_grid(vehicle, v_end, marks)
    state = full_throttle(vehicle, v, grade_rad, soc=soc)
    accel = state["acceleration_m_per_s2"]
    if np.any(accel <= 0.0):
        k = int(np.argmax(accel <= 0.0))
        raise InvalidInputError(f"{vehicle.name} cannot reach {v_end * 3.6:.4g} km/h at full throttle: the drive "
                                f"force meets the road load at {v[k] * 3.6:.4g} km/h")
    inv = 1.0 / accel
    dv = np.diff(v)
    time = np.concatenate([[0.0], np.cumsum(0.5 * (inv[1:] + inv[:-1]) * dv)])
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] * inv[1:] + v[:-1] * inv[:-1]) * dv)])
    p_inv = state["battery_power_w"] * inv
    energy = np.concatenate([[0.0], np.cumsum(0.5 * (p_inv[1:] + p_inv[:-1]) * dv)])
    return {"speed_m_per_s": v, "time_s": time, "distance_m": dist, "battery_energy_j": energy, **state}


#: Ratio of the distances to top speed of the speeds added below a power-limited end of the run.
_NEAR_TOP_RATIO = 1.05


def _near_top_speeds(v_top: float, v_end: float) -> np.ndarray:
    """Speeds in the last 1 m/s below ``v_end``, closer together towards ``v_top`` (their distances
    to it a geometric series): where the drive force meets the road load, ``1 / acc`` grows as
    ``1 / (v_top - v)``, which the 0.01 m/s grid would take too coarsely for a speed just below
    top speed (a 0-100 km/h time 14 times too long with the top speed at 100.0001 km/h)."""
    gap = v_top - v_end
    if not gap > 0.0:
        return np.empty(0)
    n = int(math.ceil(math.log((gap + 1.0) / gap) / math.log(_NEAR_TOP_RATIO)))
    speeds = v_top - gap * _NEAR_TOP_RATIO ** np.arange(1, n + 1)
    return speeds[speeds > max(v_end - 1.0, 0.0)]


def _time_at(run: dict, speed: float) -> float | None:
    v = run["speed_m_per_s"]
    if speed > v[-1] + 1e-12:
        return None
    return float(np.interp(speed, v, run["time_s"]))


@keyword_hints
def run_performance(vehicle: Vehicle, *, grade_speed_kmh: float = 100.0, soc: float | None = None) -> PerformanceResult:
    """The full-throttle figures of ``vehicle`` (see the module docstring).

    Parameters
    ----------
    vehicle
        The vehicle.
    grade_speed_kmh
        Speed of the "steepest grade held at a speed" figure [km/h] (default 100).
    soc
        SOC whose EMF and resistance hold (default: the battery's start SOC).

    Returns
    -------
    PerformanceResult
        ``summary`` keys: ``acceleration_0_100_kmh_s``, ``acceleration_0_60_mph_s``,
        ``acceleration_0_60_mph_rollout_s`` (time from the first foot of travel),
        ``acceleration_80_120_kmh_s``, ``top_speed_kmh``, ``top_speed_limit``,
        ``gradeability_standstill_pct`` / ``_deg``, ``gradeability_at_speed_pct`` / ``_deg`` at
        ``gradeability_speed_kmh``, ``launch_acceleration_m_per_s2``, ``launch_limit``,
        ``traction_limited_until_kmh`` (0 if never), ``battery_peak_power_w``,
        ``battery_peak_current_a``, ``battery_min_voltage_v``, ``battery_energy_0_100_kmh_j``,
        ``soc``, the ``performance`` parameters used and ``performance_defaults`` (True when
        the vehicle has no ``[performance]`` table). ``None`` for a speed it cannot reach.
    """
    vehicle = _vehicle(vehicle)
    speed_grade = check_scalar("grade_speed_kmh (--grade-speed)", grade_speed_kmh, "km/h", ge=0.0, le=1000.0) * M_PER_S_PER_KMH
    s0 = _battery_state(vehicle, soc)[0]
    v_top, top_limit = top_speed(vehicle, soc=s0)
    marks = (60.0 * MPH_M_PER_S, 80.0 * M_PER_S_PER_KMH, 100.0 * M_PER_S_PER_KMH, 120.0 * M_PER_S_PER_KMH)
    run = None
    if v_top > 0.0:
        # the motor's top speed is reached in a finite time; a top speed where the drive force meets
        # the road load is not: up to just below it, and on to a reported speed between the two (a
        # top speed of 100.05 km/h gave no 0-100 km/h time, as if the car could not reach it)
        if top_limit == "motor speed":
            end, near_top = v_top, ()
        else:
            end = max(v_top * (1.0 - 1e-3), *(x for x in marks if x < v_top))
            near_top = _near_top_speeds(v_top, end)
        run = acceleration_run(vehicle, end, soc=s0, marks=(*marks, *near_top))
    t = {k: (_time_at(run, x) if run is not None else None) for k, x in zip(("60mph", "80", "100", "120"), marks)}
    rollout = None
    if t["60mph"] is not None:
        t_foot = float(np.interp(ROLLOUT_M, run["distance_m"], run["time_s"]))
        rollout = t["60mph"] - t_foot
    g_start = gradeability(vehicle, 0.0, soc=s0)
    g_speed = gradeability(vehicle, speed_grade, soc=s0)
    perf = performance_parameters(vehicle)
    launch = full_throttle(vehicle, [0.0], soc=s0)
    summary = {
        "vehicle": vehicle.name,
        "acceleration_0_100_kmh_s": t["100"],
        "acceleration_0_60_mph_s": t["60mph"],
        "acceleration_0_60_mph_rollout_s": rollout,
        "acceleration_80_120_kmh_s": None if t["120"] is None or t["80"] is None else t["120"] - t["80"],
        "top_speed_kmh": v_top / M_PER_S_PER_KMH,
        "top_speed_limit": top_limit,
        "gradeability_standstill_pct": None if g_start is None else 100.0 * math.tan(g_start),
        "gradeability_standstill_deg": None if g_start is None else math.degrees(g_start),
        "gradeability_speed_kmh": speed_grade / M_PER_S_PER_KMH,
        "gradeability_at_speed_pct": None if g_speed is None else 100.0 * math.tan(g_speed),
        "gradeability_at_speed_deg": None if g_speed is None else math.degrees(g_speed),
        "launch_acceleration_m_per_s2": float(launch["acceleration_m_per_s2"][0]),
        "launch_limit": str(launch["limit"][0]),
        "traction_limited_until_kmh": 0.0,
        "battery_peak_power_w": None,
        "battery_peak_current_a": None,
        "battery_min_voltage_v": None,
        "battery_energy_0_100_kmh_j": None,
        "soc": s0,
        "performance": perf.to_dict(),
        "performance_defaults": vehicle.performance is None,
    }
    if run is None:
        return PerformanceResult(summary=Summary(summary), timeseries=pd.DataFrame())
    grip = run["limit"] == "traction"
    if grip.any():
        summary["traction_limited_until_kmh"] = float(run["speed_m_per_s"][np.flatnonzero(grip)[-1]]) / M_PER_S_PER_KMH
    summary["battery_peak_power_w"] = float(run["battery_power_w"].max())
    summary["battery_peak_current_a"] = float(run["battery_current_a"].max())
    summary["battery_min_voltage_v"] = float(run["battery_voltage_v"].min())
    if t["100"] is not None:
        summary["battery_energy_0_100_kmh_j"] = float(np.interp(100.0 * M_PER_S_PER_KMH, run["speed_m_per_s"],
                                                                run["battery_energy_j"]))
    return PerformanceResult(summary=Summary(summary), timeseries=_in_time(vehicle, run, s0))


def _in_time(vehicle, run, soc) -> pd.DataFrame:
    t_end = float(run["time_s"][-1])
    time = np.arange(0.0, t_end + 0.5 * TIME_STEP_S, TIME_STEP_S)
    time = time[time <= t_end]
    v = np.interp(time, run["time_s"], run["speed_m_per_s"])
    state = full_throttle(vehicle, v, soc=soc)
    keys = ("acceleration_m_per_s2", "drive_force_n", "road_load_n", "traction_limit_n", "limit",
            "motor_speed_rad_per_s", "motor_torque_n_m", "motor_shaft_power_w", "battery_power_w",
            "battery_current_a", "battery_voltage_v", "gear")
    frame = {"time_s": time, "speed_m_per_s": v, "distance_m": np.interp(time, run["time_s"], run["distance_m"])}
    frame.update({k: state[k] for k in keys})
    out = pd.DataFrame(frame)
    out["limit"] = out["limit"].astype(str)
    return out
