"""The paper's drivetrain run: motor speed and torque demand -> PMDC motor -> converter -> battery.

:func:`simulate_drivetrain` composes the component functions of :mod:`tractive.physics.motor`,
:mod:`tractive.paper.controller` and :mod:`tractive.physics.battery` over sampled demand and returns one
:class:`~tractive.output.results.DrivetrainResult` with its energy ledger.

Energy ledger (discharge-positive battery current, every term the trapezoidal integral of a
sampled power, so that the sample-wise identities carry over to the integrals):

- supply: ``battery_chemical_energy_j`` = integral of ``E_B I_L``;
- use: ``battery_internal_loss_j`` (``I_L^2 R_B``), ``converter_loss_j`` (``V_L I_L - V_H I_H``,
  zero for the ideal converter), ``motor_copper_loss_j`` (``I_H^2 Ra``),
  ``inductor_energy_change_j`` (``L I dI/dt``), ``motor_shaft_energy_motoring_j`` and
  ``motor_shaft_energy_regen_j`` (``T omega`` split by sign; regeneration negative);
- info: ``battery_terminal_energy_j`` (``V_L I_L``).

At every sample ``E_B I_L - I_L^2 R_B - V_L I_L = -I_L B_err``: the battery balance closes exactly
when the PI loop has no error. The residual of the ledger is therefore the integral of
``-I_L B_err``, the energy the loop's transient error leaves unaccounted for, plus rounding; with
the closed-form gain (``gain='exact'``) it is rounding only.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from tractive.physics import battery as bat
from tractive.physics import converter as conv
from tractive.paper import controller as ctl
from tractive.physics import motor as mot
from tractive.errors import InvalidInputError
from tractive.output.results import DrivetrainResult, EnergyLedger, LedgerEntry
from tractive.physics.roadload import tractive_energy_j
from tractive._checks import as_finite_array, keyword_hints
from tractive.vehicle.params import Vehicle

__all__ = ["drivetrain_parameters", "simulate_drivetrain", "operating_mode", "speed_torque_quadrant", "trapezoid_j"]


def drivetrain_parameters(vehicle: Vehicle, gain: str = "pi") -> dict:
    """The constants of the paper's drivetrain taken from a vehicle, or an error naming what is missing.

    The paper's model is a PMDC motor (``motor.type = 'pmdc'``: Km, Ra and L_H), a battery of
    constant EMF behind a constant resistance (``battery.emf_v``, ``battery.internal_resistance_ohm``)
    and, for ``gain='pi'``, the PI gains of the ``[controller]`` table.
    """
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"the drivetrain run needs a tractive Vehicle, got {type(vehicle).__name__}")
    m, b = vehicle.motor, vehicle.battery
    if m.type != "pmdc":
        raise InvalidInputError(f"the paper's drivetrain run needs motor.type = 'pmdc' (the paper's PMDC motor); "
                                f"{vehicle.name!r} has {m.type!r}")
    if b.emf_v is None or b.internal_resistance_ohm is None:
        raise InvalidInputError("the paper's drivetrain run needs a battery of constant EMF and resistance "
                                "(battery.emf_v and battery.internal_resistance_ohm), not OCV or resistance tables")
    if gain == "pi" and vehicle.controller is None:
        raise InvalidInputError("gain='pi' needs the PI loop's gains: a [controller] table with "
                                "proportional_gain_per_v and integral_gain_per_v_s (or use gain='exact')")
    return {"km": m.motor_constant_v_s_per_rad, "ra": m.armature_resistance_ohm, "la": m.armature_inductance_h or 0.0,
            "e_b": b.emf_v, "r_b": b.internal_resistance_ohm, "capacity_ah": b.capacity_ah, "soc0": b.start_soc,
            "controller": vehicle.controller}


def operating_mode(shaft_power_w, *, relative_tolerance: float = 1e-9) -> np.ndarray:
    """Label each sample ``'motoring'``, ``'regenerating'`` or ``'idle'`` from the shaft power.

    Idle where ``|T omega|`` is at most ``relative_tolerance`` times the run's peak shaft power
    (exact zeros, and values that differ from zero by rounding only).
    """
    p = np.asarray(shaft_power_w, dtype=float)
    scale = float(np.max(np.abs(p))) if p.size else 0.0
    tol = relative_tolerance * scale
    return np.where(p > tol, "motoring", np.where(p < -tol, "regenerating", "idle"))


def speed_torque_quadrant(speed_rad_per_s, torque_n_m) -> np.ndarray:
    """Quadrant of the speed-torque plane: 1 (+,+), 2 (+,-), 3 (-,-), 4 (-,+); 0 on an axis."""
    w = np.sign(np.asarray(speed_rad_per_s, dtype=float))
    t = np.sign(np.asarray(torque_n_m, dtype=float))
    q = np.zeros(np.broadcast(w, t).shape, dtype=np.int8)
    q[(w > 0) & (t > 0)] = 1
    q[(w > 0) & (t < 0)] = 2
    q[(w < 0) & (t < 0)] = 3
    q[(w < 0) & (t > 0)] = 4
    return q


def trapezoid_j(time_s, power_w) -> float:
    """Trapezoidal integral of a sampled power [J]."""
    p = np.asarray(power_w, dtype=float)
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(time_s)))


@keyword_hints
def simulate_drivetrain(
    time_s,
    speed_rad_per_s,
    torque_n_m,
    vehicle: Vehicle,
    *,
    gain: str = "pi",
    name: str = "drivetrain",
) -> DrivetrainResult:
    """Simulate the drivetrain over sampled motor speed and torque demand.

    Parameters
    ----------
    time_s
        Sample times [s], strictly increasing.
    speed_rad_per_s
        Motor speed demand [rad/s] (any sign: four-quadrant operation).
    torque_n_m
        Motor torque demand [N m] (any sign).
    vehicle
        A vehicle with the paper's drivetrain: a PMDC motor, a constant-EMF battery and, for
        ``gain='pi'``, a ``[controller]`` table (:func:`drivetrain_parameters`).
    gain
        ``'pi'`` (default): the converter gain comes from the PI loop of eq. 16, as in the paper.
        ``'exact'``: the closed-form gain, for which the battery balance closes at every sample.
    name
        Scenario name carried into the result.

    Returns
    -------
    DrivetrainResult

    Raises
    ------
    InvalidInputError
        Non-finite, mismatched or unsorted input.
    InfeasibleDemandError
        Where the electrical power demand exceeds ``E_B^2 / (4 R_B)``.
    """
    if gain not in ("pi", "exact"):
        raise InvalidInputError(f"gain must be 'pi' or 'exact', got {gain!r}")
    t = as_finite_array("time_s", time_s, "s", min_size=2)
    w = as_finite_array("speed_rad_per_s", speed_rad_per_s, "rad/s")
    tq = as_finite_array("torque_n_m", torque_n_m, "N m")
    if not (t.shape == w.shape == tq.shape):
        raise InvalidInputError(
            f"time_s, speed_rad_per_s and torque_n_m must have equal lengths, got {t.size}, {w.size}, {tq.size}"
        )
    steps = np.diff(t)
    if (steps <= 0).any():
        k = int(np.argmax(steps <= 0)) + 1
        raise InvalidInputError(f"time_s must be strictly increasing; it is not at index {k} (t = {t[k]:g} s)")

    d = drivetrain_parameters(vehicle, gain)
    km, ra, la, e_b, r_b = d["km"], d["ra"], d["la"], d["e_b"], d["r_b"]

    # Motor (eqs. 9-11): current follows torque, voltage follows speed.
    i_h = mot.armature_current_a(tq, km)
    di_dt = np.gradient(i_h, t)
    v_h = mot.terminal_voltage_v(i_h, di_dt, w, km, ra, la)
    p_shaft = mot.shaft_power_w(tq, w)

    # Closed-form gain (also checks that the battery can deliver the demand at every sample).
    k_exact = conv.exact_gain(v_h, i_h, e_b, r_b, time_s=t)

    if gain == "pi":
        loop = ctl.run_pi_loop(t, v_h, i_h, e_b, r_b, d["controller"])
        k = loop.gain
        b_err = loop.error_v
    else:
        k = k_exact
        b_err = np.zeros_like(t)

    # Converter (eqs. 12-13). Where K = 0 (standstill, converter idle) no current flows and the
    # low side sits at the EMF implied by the loop's state.
    i_l = conv.low_side_current_a(i_h, k)
    with np.errstate(divide="ignore", invalid="ignore"):
        v_l = np.where(k != 0.0, v_h / np.where(k != 0.0, k, 1.0), e_b + b_err)
    e_calc = bat.emf_from_terminal_v(v_l, i_l, r_b)
    soc = bat.soc_from_current(t, i_l, d["capacity_ah"], d["soc0"])
    mode = operating_mode(p_shaft)
    quadrant = speed_torque_quadrant(w, tq)

    ts = pd.DataFrame(
        {
            "time_s": t,
            "motor_speed_rad_per_s": w,
            "motor_torque_n_m": tq,
            "motor_shaft_power_w": p_shaft,
            "motor_voltage_v": v_h,
            "motor_current_a": i_h,
            "motor_back_emf_v": mot.back_emf_v(w, km),
            "converter_gain": k,
            "converter_gain_exact": k_exact,
            "battery_voltage_v": v_l,
            "battery_current_a": i_l,
            "battery_emf_v": np.full_like(t, e_b),
            "battery_emf_calculated_v": e_calc,
            "battery_voltage_error_v": b_err,
            "battery_power_w": v_l * i_l,
            "soc": soc,
            "mode": mode,
            "quadrant": quadrant,
        }
    )
    non_finite = [col for col in ts.columns if ts[col].dtype.kind == "f" and not np.isfinite(ts[col]).all()]
    if non_finite:
        col = non_finite[0]
        k0 = int(np.argmax(~np.isfinite(ts[col].to_numpy())))
        raise InvalidInputError(f"{col} is not finite at t = {t[k0]:g} s (sample {k0}); check the parameters")

    shaft = tractive_energy_j(t, p_shaft)  # split exactly at the zero crossings of the sampled power
    shaft_pos, shaft_neg = shaft.positive_j, shaft.negative_j
    settled = _startup_end_index(b_err)
    p_term = v_l * i_l
    ledger = EnergyLedger(
        (
            LedgerEntry("battery_chemical_energy_j", trapezoid_j(t, bat.chemical_power_w(e_b, i_l)), "supply",
                        "Energy drawn from the battery's chemical store, E_B I_L (net; charging negative)"),
            LedgerEntry("battery_internal_loss_j", trapezoid_j(t, bat.internal_loss_w(i_l, r_b)), "use",
                        "Ohmic loss in the battery's internal resistance, I_L^2 R_B"),
            LedgerEntry("converter_loss_j", trapezoid_j(t, p_term - v_h * i_h), "use",
                        "Converter loss, V_L I_L - V_H I_H (zero: the converter is ideal)"),
            LedgerEntry("motor_copper_loss_j", trapezoid_j(t, mot.copper_loss_w(i_h, ra)), "use",
                        "Armature copper loss, I_H^2 Ra"),
            LedgerEntry("inductor_energy_change_j", trapezoid_j(t, mot.inductor_power_w(i_h, di_dt, la)), "use",
                        "Change of the energy stored in the armature inductance, L I dI/dt"),
            LedgerEntry("motor_shaft_energy_motoring_j", shaft_pos, "use", "Shaft work while motoring, T w > 0"),
            LedgerEntry("motor_shaft_energy_regen_j", shaft_neg, "use", "Shaft work while regenerating, T w < 0 (negative)"),
            LedgerEntry("battery_terminal_energy_j", trapezoid_j(t, p_term), "info",
                        "Energy through the battery terminals, V_L I_L (net; charging negative)"),
        )
    )

    summary = {
        "scenario": name,
        "gain_method": gain,
        "duration_s": float(t[-1] - t[0]),
        "time_step_s": float(f"{np.median(steps):.12g}"),
        "samples": int(t.size),
        **ledger.as_dict(),
        "motor_shaft_energy_net_j": shaft_pos + shaft_neg,
        "energy_balance_residual_relative": ledger.residual_j / ledger.throughput_j if ledger.throughput_j else 0.0,
        "battery_regen_energy_j": -tractive_energy_j(t, p_term).negative_j,
        "converter_gain_mean": _time_mean(t, k),
        "converter_gain_exact_mean": _time_mean(t, k_exact),
        "converter_gain_max": float(np.max(k)),
        "battery_voltage_error_initial_v": float(b_err[0]),
        "startup_transient_end_s": float(t[settled]),
        "battery_voltage_error_settled_max_abs_v": float(np.max(np.abs(b_err[settled:]))),
        "battery_voltage_error_max_v": float(np.max(b_err)),
        "battery_voltage_error_min_v": float(np.min(b_err)),
        "motor_voltage_max_v": float(np.max(np.abs(v_h))),
        "motor_current_max_a": float(np.max(i_h)),
        "motor_current_min_a": float(np.min(i_h)),
        "motor_shaft_power_max_w": float(np.max(p_shaft)),
        "motor_shaft_power_min_w": float(np.min(p_shaft)),
        "battery_current_max_a": float(np.max(i_l)),
        "battery_current_min_a": float(np.min(i_l)),
        "battery_max_power_w": float(bat.max_power_w(e_b, r_b)),
        "soc_start": float(soc[0]),
        "soc_end": float(soc[-1]),
        "time_motoring_s": _time_in(t, mode == "motoring"),
        "time_regenerating_s": _time_in(t, mode == "regenerating"),
        "time_idle_s": _time_in(t, mode == "idle"),
    }
    return DrivetrainResult(timeseries=ts, ledger=ledger, summary=summary, name=name, parameters=vehicle.to_dict())


def _startup_end_index(error_v: np.ndarray) -> int:
    """Index at which the loop's start-up transient ends: the first sign change of the error.

    The loop starts from the integrator's initial value, away from the consistent gain; the
    first time the error changes sign (or reaches zero) the loop has caught up with the
    closed-form gain. With no sign change at all the whole run counts as settled from sample 0.
    """
    s = np.sign(error_v)
    change = np.nonzero(s[1:] != s[0])[0]
    return int(change[0]) + 1 if change.size else 0


def _time_mean(t: np.ndarray, x: np.ndarray) -> float:
    """Time average of a sampled quantity (trapezoidal) [same unit as x]."""
    return trapezoid_j(t, x) / float(t[-1] - t[0])


def _time_in(t: np.ndarray, mask: np.ndarray) -> float:
    """Time spent in the samples where ``mask`` holds, each sample weighted by half its two intervals [s]."""
    h = np.diff(t)
    weight = np.zeros_like(t)
    weight[:-1] += 0.5 * h
    weight[1:] += 0.5 * h
    return float(np.sum(weight[mask]))
