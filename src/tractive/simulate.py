"""The backward simulation chain: drive cycle -> road load -> wheels -> transmission -> motor ->
converter -> battery, for every time step.

:func:`simulate` composes the component modules over a :class:`~tractive.cycles.DriveCycle` and a
:class:`~tractive.vehicle.Vehicle` and returns a :class:`~tractive.results.SimulationResult`.

Time steps. Row ``i`` of the result describes the step that *ends* at sample ``i`` (from
``t[i-1]`` to ``t[i]``): speed is linear within the step, so powers are the exact means over the
step (:func:`tractive.roadload.interval_energy_terms_j`), motor speed and torque are taken at the
step's mean speed, and SOC is the value at the end of the step. Row 0 is the initial state, with
zero power.

Braking. Negative wheel power is shared between the motor and the friction brakes: the motor
takes ``regen.max_fraction`` of it, faded linearly to zero below ``regen.fade_speed_m_per_s``,
within the motor's regeneration power and torque limits and the battery's charge-power limit; the
friction brakes take the rest.

Battery. The terminal power sets the current through ``E(soc) I - R(soc) I^2 = P``. SOC depends
on the current of every earlier step, so the chain iterates the whole SOC trajectory to a fixed
point (each pass vectorised over time; it contracts by about the relative change of the EMF over
the run, and stops at a change below 1e-12).

Limits. A step whose demand exceeds the motor's power, torque or speed, or the battery's power
limit, is a trace miss. With ``on_limit='error'`` (default) the run stops with an
:class:`~tractive.errors.InfeasibleDemandError` saying when, which limit and by how much. With
``on_limit='continue'`` the vehicle follows the cycle as closely as its limits allow: in a
limited step it reaches the highest speed it can, and from there it tries to regain the cycle's
speed (without making up the lost distance); the summary reports the time off the trace.

Energy ledger (every term the sum over steps of a mean power times the step length, so the
balance holds per step and the residual is rounding): battery chemical energy ``E I`` =
internal loss ``R I^2`` + auxiliary + converter loss + motor loss + transmission loss +
friction-brake energy + net wheel energy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import battery as bat
from . import motor as mot
from .cycles import DriveCycle
from .errors import InfeasibleDemandError, InvalidInputError
from .results import EnergyLedger, LedgerEntry, SimulationResult
from .roadload import interval_energy_terms_j
from .vehicle import Vehicle

__all__ = ["simulate", "ON_LIMIT_CHOICES"]

ON_LIMIT_CHOICES = ("error", "continue")

_SOC_TOLERANCE = 1e-12
_SOC_MAX_ITERATIONS = 60
# A demand is over a limit only when it exceeds it by more than this fraction, so that a speed
# found by bisection onto a limit is not reported as over it by one rounding unit.
_LIMIT_SLACK = 1e-9


@dataclass(frozen=True)
class _Steps:
    """Per-step quantities of the chain (arrays of length n-1)."""

    h: np.ndarray
    v0: np.ndarray
    v1: np.ndarray
    v_mean: np.ndarray
    grade: np.ndarray
    terms: object
    p_wheel: np.ndarray
    w_motor: np.ndarray
    p_shaft: np.ndarray
    t_motor: np.ndarray
    p_wheel_motor: np.ndarray
    p_elec: np.ndarray
    p_dc: np.ndarray
    p_term: np.ndarray


def _road(vehicle: Vehicle, v0, v1, h, grade):
    rl = vehicle.road_load_coefficients
    amb = vehicle.ambient
    return interval_energy_terms_j(
        v0, v1, h,
        inertial_mass_kg=vehicle.body.inertial_mass_kg,
        mass_kg=vehicle.body.mass_kg,
        drag_area_m2=rl["drag_area_m2"],
        rolling_resistance_coefficient=rl["cr0"],
        rolling_resistance_speed_coefficient_s_per_m=rl["cr1"],
        air_density_kg_per_m3=rl["air_density_kg_per_m3"],
        wind_speed_m_per_s=amb.wind_speed_m_per_s,
        grade_rad=grade,
        extra_force_n=vehicle.body.extra_force_n,
        gravity_m_per_s2=amb.gravity_m_per_s2,
    )


def _regen_share(vehicle: Vehicle, v_mean):
    """Fraction of the wheel braking power offered to the motor, by speed [-]."""
    r = vehicle.regen
    if r.fade_speed_m_per_s > 0.0:
        return r.max_fraction * np.clip(v_mean / r.fade_speed_m_per_s, 0.0, 1.0)
    return np.full(np.shape(v_mean), r.max_fraction)


def _dc_power(vehicle: Vehicle, w_motor, p_shaft):
    """Motor electrical power and the converter's battery-side power for a shaft power [W]."""
    with np.errstate(divide="ignore", invalid="ignore"):
        torque = np.where(w_motor > 0.0, p_shaft / np.where(w_motor > 0.0, w_motor, 1.0), 0.0)
    p_elec = mot.electrical_power_w(vehicle.motor, w_motor, torque)
    eta_c = vehicle.motor.converter_efficiency
    p_dc = np.where(p_elec >= 0.0, p_elec / eta_c, p_elec * eta_c)
    return torque, p_elec, p_dc


def _chain(vehicle: Vehicle, v0, v1, h, grade) -> _Steps:
    """Road load to battery terminal power for steps of linear speed (vectorised)."""
    terms = _road(vehicle, v0, v1, h, grade)
    p_wheel = terms.total_j / h
    v_mean = 0.5 * (v0 + v1)
    w_motor = vehicle.transmission.gear_ratio * np.abs(v_mean) / vehicle.body.wheel_radius_m
    eta_t = vehicle.transmission.efficiency
    m = vehicle.motor
    # braking: the motor's share, within its regeneration limits
    regen_wheel = np.where(p_wheel < 0.0, p_wheel * _regen_share(vehicle, np.abs(v_mean)), 0.0)
    regen_limit = np.minimum(m.regen_power_limit_w, m.regen_torque_limit_n_m * w_motor)
    regen_shaft = np.maximum(regen_wheel * eta_t, -regen_limit)
    p_shaft = np.where(p_wheel > 0.0, p_wheel / eta_t, regen_shaft)
    torque, p_elec, p_dc = _dc_power(vehicle, w_motor, p_shaft)
    p_term = p_dc + vehicle.auxiliary.power_w
    charge_limit = vehicle.battery.max_charge_power_w
    if charge_limit is not None and np.any(p_term < -charge_limit):
        p_shaft = _limit_charging(vehicle, w_motor, p_shaft, -charge_limit)
        torque, p_elec, p_dc = _dc_power(vehicle, w_motor, p_shaft)
        p_term = p_dc + vehicle.auxiliary.power_w
    p_wheel_motor = np.where(p_shaft > 0.0, p_wheel, p_shaft / eta_t)
    return _Steps(h, v0, v1, v_mean, grade, terms, p_wheel, w_motor, p_shaft, torque, p_wheel_motor, p_elec, p_dc, p_term)


def _limit_charging(vehicle: Vehicle, w_motor, p_shaft, p_term_min):
    """Reduce regeneration where the battery would be charged beyond its limit (bisection)."""
    out = p_shaft.copy()
    aux = vehicle.auxiliary.power_w
    over = (p_shaft < 0.0) & (_dc_power(vehicle, w_motor, p_shaft)[2] + aux < p_term_min)
    if not over.any():
        return out
    lo = p_shaft[over]            # too much regeneration
    hi = np.zeros_like(lo)        # none: always within the limit
    w = w_motor[over]
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ok = _dc_power(vehicle, w, mid)[2] + aux >= p_term_min
        hi = np.where(ok, mid, hi)
        lo = np.where(ok, lo, mid)
    out[over] = hi
    return out


def _soc_trajectory(vehicle: Vehicle, p_term, h, soc0):
    """Fixed point of SOC, EMF, resistance and current over the steps."""
    b = vehicle.battery
    q_as = b.capacity_ah * 3600.0
    soc_mid = np.full(p_term.shape, soc0)
    for _ in range(_SOC_MAX_ITERATIONS):
        emf = b.emf_at(soc_mid)
        res = b.resistance_at(soc_mid)
        current = bat.current_for_power_a(p_term, emf, res)
        charge = current * h
        soc_end = soc0 - np.cumsum(charge) / q_as
        new_mid = soc_end + 0.5 * charge / q_as
        if not np.all(np.isfinite(new_mid)):
            break  # a step beyond the battery's power limit: reported by the limit check
        change = float(np.max(np.abs(new_mid - soc_mid))) if new_mid.size else 0.0
        soc_mid = new_mid
        if change < _SOC_TOLERANCE:
            break
    emf = b.emf_at(soc_mid)
    res = b.resistance_at(soc_mid)
    current = bat.current_for_power_a(p_term, emf, res)
    soc_end = soc0 - np.cumsum(current * h) / q_as
    return emf, res, current, soc_end


_LIMIT_NAMES = ("motor power", "motor torque", "motor speed", "battery power")


def _shortfalls(vehicle: Vehicle, s: _Steps, emf, res, slack: float = 1.0 + _LIMIT_SLACK):
    """How far each step's demand exceeds each limit (0 where within), in the limit's unit.

    ``slack`` is the factor on each limit below which a demand counts as within it.
    """
    m, b = vehicle.motor, vehicle.battery
    motoring = s.p_shaft > 0.0
    p_batt_max = bat.max_power_w(emf, res)
    if b.max_discharge_power_w is not None:
        p_batt_max = np.minimum(p_batt_max, b.max_discharge_power_w)
    return {
        "motor power": np.where(motoring & (s.p_shaft > m.max_power_w * slack), s.p_shaft - m.max_power_w, 0.0),
        "motor torque": np.where(motoring & (s.t_motor > m.max_torque_n_m * slack), s.t_motor - m.max_torque_n_m, 0.0),
        "motor speed": np.where(s.w_motor > m.max_speed_rad_per_s * slack, s.w_motor - m.max_speed_rad_per_s, 0.0),
        "battery power": np.where(s.p_term > p_batt_max * slack, s.p_term - p_batt_max, 0.0),
    }


_LIMIT_UNITS = {"motor power": ("kW", 1e-3), "motor torque": ("N m", 1.0), "motor speed": ("rad/s", 1.0),
                "battery power": ("kW", 1e-3)}


def _raise_trace_miss(t_end, over: dict) -> None:
    parts = []
    first_time = np.inf
    for name, excess in over.items():
        bad = excess > 0.0
        if not bad.any():
            continue
        unit, scale = _LIMIT_UNITS[name]
        k = int(np.argmax(excess))
        first_time = min(first_time, float(t_end[bad][0]))
        parts.append(f"{name} exceeded in {int(bad.sum())} step(s) from t = {t_end[bad][0]:g} s, "
                     f"worst by {excess[k] * scale:.3g} {unit} at t = {t_end[k]:g} s")
    raise InfeasibleDemandError(
        "the vehicle cannot follow the cycle: " + "; ".join(parts)
        + ". Use on_limit='continue' (--on-limit continue) to run at the achievable speed"
    )


def _achievable_trace(vehicle: Vehicle, t, v_cycle, grade, emf, res, limited):
    """Speed the vehicle reaches when it follows the cycle as closely as its limits allow."""
    v = v_cycle.copy()
    n = t.size
    first = int(np.argmax(limited))
    for k in range(first, n - 1):
        if v[k] == v_cycle[k] and not limited[k]:
            continue
        h = np.array([t[k + 1] - t[k]])
        g = np.array([grade[k]])
        e, r = emf[k:k + 1], res[k:k + 1]

        def within(v1):
            s = _chain(vehicle, np.array([v[k]]), np.array([v1]), h, g)
            # strict limits here, so that the speed found lies within them, not within the slack
            return not any(float(x[0]) > 0.0 for x in _shortfalls(vehicle, s, e, r, slack=1.0).values())

        target = v_cycle[k + 1]
        if within(target):
            v[k + 1] = target
            continue
        lo, hi = 0.0, target
        if not within(lo):
            # even coasting down to rest is over a limit (e.g. the motor's speed limit): brake to
            # the speed limit's value at most; fall back to the previous speed scaled down
            lo = min(v[k], target)
            while lo > 0.0 and not within(lo):
                lo *= 0.5
            if not within(lo):
                lo = 0.0
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            if within(mid):
                lo = mid
            else:
                hi = mid
        v[k + 1] = lo
    return v


def simulate(vehicle: Vehicle, cycle: DriveCycle, *, on_limit: str = "error", initial_soc: float | None = None,
             stop_at_soc: float | None = None, name: str | None = None) -> SimulationResult:
    """Simulate ``vehicle`` over ``cycle`` with the backward chain.

    Parameters
    ----------
    vehicle
        The vehicle (:func:`tractive.presets.load_vehicle` loads presets and files).
    cycle
        The drive cycle (:func:`tractive.cycles.load_cycle` loads built-in cycles).
    on_limit
        ``'error'``: a demand beyond the motor's or battery's limits raises
        :class:`InfeasibleDemandError`. ``'continue'``: run at the achievable speed and report
        the trace miss.
    initial_soc
        SOC at the start (default: the battery's ``initial_soc``, else its ``soc_max``).
    stop_at_soc
        End the run at the first sample where the SOC has fallen to this value (used by the
        range estimate); the cycle is cut there.
    name
        Name of the run (default: ``'<vehicle> on <cycle>'``).

    Returns
    -------
    SimulationResult
    """
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"vehicle must be a tractive Vehicle, got {type(vehicle).__name__}")
    if not isinstance(cycle, DriveCycle):
        raise InvalidInputError(f"cycle must be a tractive DriveCycle, got {type(cycle).__name__}")
    if on_limit not in ON_LIMIT_CHOICES:
        raise InvalidInputError(f"on_limit must be one of {', '.join(ON_LIMIT_CHOICES)}, got {on_limit!r}")
    b = vehicle.battery
    soc0 = b.start_soc if initial_soc is None else float(initial_soc)
    if not 0.0 <= soc0 <= 1.0:
        raise InvalidInputError(f"initial_soc = {soc0:g} is out of range; allowed: 0 to 1")

    t = np.asarray(cycle.time_s, dtype=float)
    v_cycle = np.asarray(cycle.speed_m_per_s, dtype=float)
    grade_samples = np.asarray(cycle.grade_rad, dtype=float)
    grade = 0.5 * (grade_samples[:-1] + grade_samples[1:])
    h = np.diff(t)

    v = v_cycle
    steps = _chain(vehicle, v[:-1], v[1:], h, grade)
    emf, res, current, soc_end = _soc_trajectory(vehicle, steps.p_term, h, soc0)
    over = _shortfalls(vehicle, steps, emf, res)
    limited = np.zeros(h.shape, dtype=bool)
    for excess in over.values():
        limited |= excess > 0.0
    if limited.any():
        if on_limit == "error":
            _raise_trace_miss(t[1:], over)
        v = _achievable_trace(vehicle, t, v_cycle, grade, emf, res, limited)
        steps = _chain(vehicle, v[:-1], v[1:], h, grade)
        emf, res, current, soc_end = _soc_trajectory(vehicle, steps.p_term, h, soc0)
        over_after = _shortfalls(vehicle, steps, emf, res)
        if any((x > 0.0).any() for x in over_after.values()):
            _raise_trace_miss(t[1:], over_after)

    if stop_at_soc is not None and np.any(soc_end <= stop_at_soc):
        k = int(np.argmax(soc_end <= stop_at_soc)) + 1  # sample index where the SOC is reached
        if k < t.size - 1:
            part = DriveCycle(cycle.name, t[: k + 1], v_cycle[: k + 1], grade_samples[: k + 1], source=cycle.source)
            return simulate(vehicle, part, on_limit=on_limit, initial_soc=soc0, stop_at_soc=stop_at_soc, name=name)
    empty = (soc_end < 0.0) | (soc_end > 1.0)
    if stop_at_soc is not None:
        empty[-1:] = False  # the step that crosses the stop is kept, for the caller to interpolate
    if empty.any():
        k = int(np.argmax(empty))
        state = "empty (SOC below 0)" if soc_end[k] < 0.0 else "overfull (SOC above 1)"
        raise InfeasibleDemandError(
            f"the battery is {state} at t = {t[k + 1]:g} s: the cycle needs more charge than the pack can give or "
            f"take (capacity {b.capacity_ah:g} A h, start SOC {soc0:g}); use a shorter cycle or a larger pack"
        )
    return _result(vehicle, cycle, name, t, v, v_cycle, grade_samples, steps, emf, res, current, soc0, soc_end, limited)


def _pad(x) -> np.ndarray:
    """Per-step values as per-sample rows: row 0 (the initial state) is zero."""
    return np.concatenate(([0.0], np.asarray(x, dtype=float)))


def _result(vehicle, cycle, name, t, v, v_cycle, grade_samples, s: _Steps, emf, res, current, soc0, soc_end, limited):
    h = s.h
    aux = np.full(h.shape, vehicle.auxiliary.power_w)
    terminal_v = bat.terminal_voltage_v(emf, current, res)
    p_internal = bat.internal_loss_w(current, res)
    p_chem = bat.chemical_power_w(emf, current)
    friction = s.p_wheel_motor - s.p_wheel + 0.0  # + 0.0 turns -0.0 into 0.0
    trans_loss = s.p_shaft - s.p_wheel_motor
    motor_loss = s.p_elec - s.p_shaft
    conv_loss = s.p_dc - s.p_elec
    mode = np.where(s.p_shaft > 0.0, "motoring", np.where(s.p_shaft < 0.0, "regenerating", "idle"))
    miss = (v_cycle - v) > 1e-6
    distance = np.concatenate(([0.0], np.cumsum(0.5 * (s.v0 + s.v1) * h)))

    ts = pd.DataFrame({
        "time_s": t,
        "speed_m_per_s": v,
        "cycle_speed_m_per_s": v_cycle,
        "grade_rad": grade_samples,
        "distance_m": distance,
        "acceleration_m_per_s2": _pad((s.v1 - s.v0) / h),
        "wheel_power_w": _pad(s.p_wheel),
        "aero_power_w": _pad(s.terms.aero_j / h),
        "rolling_power_w": _pad(s.terms.rolling_j / h),
        "grade_power_w": _pad(s.terms.grade_j / h),
        "inertia_power_w": _pad(s.terms.inertia_j / h),
        "friction_brake_power_w": _pad(friction),
        "transmission_loss_w": _pad(trans_loss),
        "motor_speed_rad_per_s": _pad(s.w_motor),
        "motor_torque_n_m": _pad(s.t_motor),
        "motor_shaft_power_w": _pad(s.p_shaft),
        "motor_electrical_power_w": _pad(s.p_elec),
        "motor_loss_w": _pad(motor_loss),
        "converter_loss_w": _pad(conv_loss),
        "aux_power_w": _pad(aux),
        "battery_power_w": _pad(s.p_term),
        "battery_current_a": _pad(current),
        "battery_voltage_v": np.concatenate(([float(vehicle.battery.emf_at(soc0))], terminal_v)),
        "battery_emf_v": np.concatenate(([float(vehicle.battery.emf_at(soc0))], emf)),
        "battery_internal_loss_w": _pad(p_internal),
        "soc": np.concatenate(([soc0], soc_end)),
        "mode": np.concatenate((["idle"], mode)),
        "trace_miss": np.concatenate(([False], miss[1:])),
    })
    _check_finite(ts)

    def total(p):
        return float(np.sum(p * h))

    wheel_pos = total(np.maximum(s.p_wheel, 0.0))
    wheel_neg = total(np.minimum(s.p_wheel, 0.0))
    ledger = EnergyLedger((
        LedgerEntry("battery_chemical_energy_j", total(p_chem), "supply", "Energy from the battery's chemical store, E I (net)"),
        LedgerEntry("battery_internal_loss_j", total(p_internal), "use", "Ohmic loss in the battery, R I^2"),
        LedgerEntry("aux_energy_j", total(aux), "use", "Auxiliary load"),
        LedgerEntry("converter_loss_j", total(conv_loss), "use", "Converter/inverter loss"),
        LedgerEntry("motor_loss_j", total(motor_loss), "use", "Motor loss (electrical minus shaft power)"),
        LedgerEntry("transmission_loss_j", total(trans_loss), "use", "Transmission loss"),
        LedgerEntry("friction_brake_energy_j", total(friction), "use", "Braking energy taken by the friction brakes"),
        LedgerEntry("wheel_energy_positive_j", wheel_pos, "use", "Wheel energy while driving (tractive)"),
        LedgerEntry("wheel_energy_negative_j", wheel_neg, "use", "Wheel energy while braking (negative)"),
        LedgerEntry("battery_terminal_energy_j", total(s.p_term), "info", "Energy at the battery terminals (net, discharge positive)"),
        LedgerEntry("aero_energy_j", total(s.terms.aero_j / h), "info", "Wheel energy against aerodynamic drag (eq. 1)"),
        LedgerEntry("rolling_energy_j", total(s.terms.rolling_j / h), "info", "Wheel energy against rolling resistance (eq. 2)"),
        LedgerEntry("grade_energy_j", total(s.terms.grade_j / h), "info", "Wheel energy against gradient (eq. 3; net)"),
        LedgerEntry("inertia_energy_j", total(s.terms.inertia_j / h), "info", "Change of kinetic energy (eq. 4; net)"),
    ))
    distance_m = float(distance[-1])
    terminal = ledger["battery_terminal_energy_j"]
    b = vehicle.battery
    soc = ts["soc"].to_numpy()
    outside = (soc < b.soc_min - 1e-12) | (soc > b.soc_max + 1e-12)
    miss_time = float(np.sum(h[miss[1:]]))
    summary = {
        "vehicle": vehicle.name,
        "cycle": cycle.name,
        "distance_m": distance_m,
        "cycle_distance_m": float(cycle.distance_m),
        "duration_s": float(t[-1] - t[0]),
        **ledger.as_dict(),
        "energy_balance_residual_relative": ledger.residual_j / ledger.throughput_j if ledger.throughput_j else 0.0,
        "regen_energy_j": -total(np.minimum(s.p_term, 0.0)),
        "motor_regen_shaft_energy_j": -total(np.minimum(s.p_shaft, 0.0)),
        "consumption_wh_per_km": terminal / 3600.0 / (distance_m / 1e3) if distance_m > 0 else float("nan"),
        "consumption_chemical_wh_per_km": ledger["battery_chemical_energy_j"] / 3600.0 / (distance_m / 1e3) if distance_m > 0 else float("nan"),
        "soc_start": float(soc0),
        "soc_end": float(soc[-1]),
        "soc_min_reached": float(soc.min()),
        "soc_window_left": bool(outside.any()),
        "soc_window_left_at_s": float(t[np.argmax(outside)]) if outside.any() else None,
        "trace_miss_s": miss_time,
        "trace_miss_max_speed_deficit_m_per_s": float(np.max(v_cycle - v)),
        "limited_steps_in_cycle": int(limited.sum()),
        "max_motor_power_w": float(np.max(s.p_shaft)) if s.p_shaft.size else 0.0,
        "max_battery_power_w": float(np.max(s.p_term)) if s.p_term.size else 0.0,
        "min_battery_voltage_v": float(np.min(terminal_v)) if terminal_v.size else float("nan"),
        "max_battery_current_a": float(np.max(current)) if current.size else 0.0,
    }
    if not np.isfinite(summary["consumption_wh_per_km"]):
        summary["consumption_wh_per_km"] = None
        summary["consumption_chemical_wh_per_km"] = None
    return SimulationResult(timeseries=ts, ledger=ledger, summary=summary, name=name or f"{vehicle.name} on {cycle.name}",
                            parameters={"vehicle": vehicle.to_dict(), "cycle": cycle.name})


def _check_finite(ts: pd.DataFrame) -> None:
    for col in ts.columns:
        if ts[col].dtype.kind == "f":
            values = ts[col].to_numpy()
            bad = ~np.isfinite(values)
            if bad.any():
                k = int(np.argmax(bad))
                raise InfeasibleDemandError(
                    f"{col} is not finite at t = {ts['time_s'].iloc[k]:g} s (step {k}); the demand is beyond what "
                    "the model can represent there"
                )
