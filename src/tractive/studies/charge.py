"""Charging: time, energy from the grid and losses of an AC or DC charge between two SOCs.

::

    from tractive.studies.charge import charge, parse_charger
    result = charge(load_vehicle("chevrolet_bolt_2017"), 0.1, 0.8, parse_charger("dc:150"))
    result.summary["duration_s"], result.ledger.to_frame(), result.timeseries

or ``tractive charge --vehicle chevrolet_bolt_2017 --from 0.1 --to 0.8 --charger dc:150``.

The pack is the vehicle's: EMF ``E(soc)`` (or the OCV table) behind ``R(soc)``, current ``I``
taken positive *into* the pack here, terminal voltage ``V = E + I R``. At every SOC the current is
the smallest of three limits, which makes the usual constant-current / constant-voltage charge:

- **power** (``'power'``): the terminal power ``V I = P`` allowed at that SOC, i.e.
  ``I = (sqrt(E^2 + 4 R P) - E) / (2 R)``. AC (``ac:KW``): the supply's rating and the on-board
  charger's ``onboard_charger_power_w`` (AC side), times ``onboard_charger_efficiency``. DC
  (``dc:KW``): the station's rating (DC output), the vehicle's ``max_dc_power_w`` (default:
  ``battery.max_charge_power_w``) times the power curve against SOC (``dc_power_curve_*`` of
  ``[charging]``; default: full power to SOC 0.5, then linearly to 0.5 of it at SOC 0.8 and 0.1 at
  SOC 1, the common shape: the peak between about 10 and 50 %, a marked taper above 80 %, see
  docs/charging.md). Either way never above ``battery.max_charge_power_w``. A vehicle without
  either DC limit takes the station's power throughout; its own curve is refused (a fraction of no
  limit would be ignored). A target at or past a SOC where the curve is 0 is refused (the current
  falls to 0 there);
- **current** (``'current'``): ``max_charge_current_a`` of ``[charging]`` (constant current);
- **voltage** (``'voltage'``): the terminal voltage held at ``max_voltage_v``, ``I = (V_max - E) / R``,
  which falls as ``E`` rises (constant voltage). Default: the voltage at which a full pack takes
  C/20, ``OCV(1) + R(1) Q / 20`` (:func:`default_voltage_limit_v`); none for a constant-EMF pack.

The SOC moves by ``dsoc/dt = I / Q`` (``Q`` the capacity in coulombs), so the time is
``t = integral Q / I dsoc``, integrated by the trapezoidal rule on a grid of SOC that holds every
breakpoint of the tables and every point where the limit changes: exact where ``1 / I`` is linear
in SOC (a constant current), and to about 1e-7 on the CV phase. A target the constant-voltage
phase can only approach (where its current has fallen below C/20) is refused.

Energy ledger (each term the same quadrature of a power per unit current, so it balances per
interval): energy from the grid = charger loss (the on-board charger for AC, the station for DC,
``dc_charger_efficiency``) + the battery's internal loss ``R I^2`` + the energy stored at the EMF
``Q integral E dsoc``. The car's auxiliary load is not drawn while charging.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from tractive._checks import check_scalar, keyword_hints
from tractive.errors import InvalidInputError
from tractive.output.results import EnergyLedger, LedgerEntry, Summary
from tractive.vehicle.params import Charging, Vehicle
from tractive.output.text import format_rows

__all__ = [
    "CHARGER_KINDS",
    "DEFAULT_DC_CURVE_SOC",
    "DEFAULT_DC_CURVE_FRACTION",
    "CHARGE_FILES",
    "Charger",
    "ChargeResult",
    "parse_charger",
    "charging_parameters",
    "default_voltage_limit_v",
    "charge",
    "format_charge",
    "write_charge",
    "charging_table_markdown",
]

CHARGER_KINDS = ("ac", "dc")
#: Default DC power curve: SOC breakpoints and the fraction of the vehicle's DC power at each.
DEFAULT_DC_CURVE_SOC = (0.0, 0.5, 0.8, 1.0)
DEFAULT_DC_CURVE_FRACTION = (1.0, 1.0, 0.5, 0.1)
#: A target is out of reach where the constant-voltage current has fallen below capacity / this [h].
TERMINATION_HOURS = 20.0
#: Files written by :func:`write_charge`.
CHARGE_FILES = ("charge.json", "charge_timeseries.csv", "charge_ledger.csv", "charge.png")
_GRID_POINTS = 4000
_BISECTIONS = 60


@dataclass(frozen=True)
class Charger:
    """A charging point: ``kind`` ``'ac'`` (supply to the on-board charger) or ``'dc'`` (a DC
    station), with its rated power [W] (AC: drawn from the supply; DC: delivered to the car)."""

    kind: str
    power_w: float

    def __post_init__(self) -> None:
        if self.kind not in CHARGER_KINDS:
            raise InvalidInputError(f"charger kind {self.kind!r} is not known; allowed: {', '.join(CHARGER_KINDS)}")
        object.__setattr__(self, "power_w", check_scalar("charger power", self.power_w, "W", gt=0.0, le=5e6))

    @property
    def label(self) -> str:
        """``'ac:11'`` or ``'dc:150'`` (kW)."""
        return f"{self.kind}:{self.power_w / 1e3:g}"


def parse_charger(text: str) -> Charger:
    """A charger from ``'ac:KW'`` or ``'dc:KW'`` (power in kW, > 0), e.g. ``'ac:11'``, ``'dc:150'``."""
    if not isinstance(text, str) or ":" not in text:
        raise InvalidInputError(f"--charger {text!r} must be ac:KW or dc:KW (power in kW), e.g. ac:11 or dc:150")
    kind, _, kw = text.strip().partition(":")
    kind = kind.strip().lower()
    if kind not in CHARGER_KINDS:
        raise InvalidInputError(f"--charger {text!r}: the kind must be ac or dc, e.g. ac:11 or dc:150")
    try:
        value = float(kw)
    except ValueError:
        raise InvalidInputError(f"--charger {text!r}: the power must be a number of kW, e.g. ac:11 or dc:150") from None
    if not math.isfinite(value) or value <= 0.0:
        raise InvalidInputError(f"--charger {text!r}: the charger power must be > 0 kW, got {kw.strip()} kW")
    if value > 5000.0:
        raise InvalidInputError(f"--charger {text!r}: the charger power must be <= 5000 kW")
    return Charger(kind, value * 1e3)


def default_voltage_limit_v(vehicle: Vehicle) -> float:
    """Voltage of the constant-voltage phase when ``[charging]`` gives none [V].

    The terminal voltage at which a full pack (SOC 1) takes the termination current C/20:
    ``OCV(1) + R(1) Q / 20``, so that every SOC up to 1 is reachable. A pack with a constant EMF
    (no OCV table) has no voltage that rises with charge: no voltage limit (infinite).
    """
    b = vehicle.battery
    if b.emf_v is not None:
        return math.inf
    return float(b.emf_at(1.0) + b.resistance_at(1.0) * b.capacity_ah / TERMINATION_HOURS)


def charging_parameters(vehicle: Vehicle) -> Charging:
    """The vehicle's ``[charging]`` table, or its documented defaults when it has none."""
    return vehicle.charging if vehicle.charging is not None else Charging()


@dataclass(frozen=True)
class ChargeResult:
    """A charge from one SOC to another.

    Attributes
    ----------
    summary
        ``duration_s``, ``grid_energy_j``, ``battery_terminal_energy_j``, ``stored_energy_j``,
        ``charger_loss_j``, ``battery_internal_loss_j``, the limits in effect, the SOC where the
        constant-voltage phase starts, the time in each phase, ...
    timeseries
        ``time_s``, ``soc``, ``current_a``, ``terminal_voltage_v``, ``emf_v``,
        ``terminal_power_w``, ``grid_power_w``, ``limit`` (``'power'``, ``'current'``,
        ``'voltage'``).
    ledger
        :class:`~tractive.output.results.EnergyLedger`: grid supply against charger loss,
        battery internal loss and stored energy.
    """

    summary: dict
    timeseries: pd.DataFrame
    ledger: EnergyLedger


def _limits(vehicle: Vehicle, charger: Charger):
    """Terminal-power limit as a function of SOC, its efficiency from the grid, and a description."""
    c = charging_parameters(vehicle)
    b = vehicle.battery
    pack = math.inf if b.max_charge_power_w is None else b.max_charge_power_w
    if charger.kind == "ac":
        ac = min(charger.power_w, c.onboard_charger_power_w)
        p_term = min(ac * c.onboard_charger_efficiency, pack)
        return (lambda soc: np.full(np.shape(soc), p_term)), c.onboard_charger_efficiency, {
            "onboard_charger_power_w": c.onboard_charger_power_w,
            "onboard_charger_efficiency": c.onboard_charger_efficiency,
            "ac_power_limit_w": ac}, ()
    vehicle_dc = c.max_dc_power_w if c.max_dc_power_w is not None else pack
    if c.dc_power_curve_soc is not None and math.isinf(vehicle_dc):
        # a fraction of no limit is no limit: the file's curve would be ignored (and a fraction of 0 made NaN)
        raise InvalidInputError(f"{vehicle.name}: the DC power curve (charging.dc_power_curve_fraction) is a fraction of "
                                "the vehicle's DC power, and the vehicle gives none; set charging.max_dc_power_w (or "
                                "battery.max_charge_power_w)")
    curve_soc = c.dc_power_curve_soc if c.dc_power_curve_soc is not None else DEFAULT_DC_CURVE_SOC
    curve_frac = c.dc_power_curve_fraction if c.dc_power_curve_fraction is not None else DEFAULT_DC_CURVE_FRACTION

    def p_term(soc):
        return np.minimum(np.minimum(charger.power_w, vehicle_dc * np.interp(soc, curve_soc, curve_frac)), pack)

    return p_term, c.dc_charger_efficiency, {
        "vehicle_max_dc_power_w": None if math.isinf(vehicle_dc) else vehicle_dc,
        "dc_power_curve_soc": list(curve_soc), "dc_power_curve_fraction": list(curve_frac),
        "dc_power_curve_source": "vehicle file" if c.dc_power_curve_soc is not None else "default",
        "dc_charger_efficiency": c.dc_charger_efficiency}, tuple(curve_soc)


#: Limit code of the constant-voltage phase in :func:`_current` (0 power, 1 current).
_VOLTAGE = 2


def _current(vehicle, soc, p_limit, i_max, v_max):
    """(current, limit code) at each SOC: the smallest of the power, current and voltage limits."""
    b = vehicle.battery
    e = b.emf_at(soc)
    r = b.resistance_at(soc)
    i_p = (np.sqrt(e * e + 4.0 * r * p_limit(soc)) - e) / (2.0 * r)
    i_v = (v_max - e) / r
    i = np.minimum(np.minimum(i_p, i_max), i_v)
    code = np.where(i == i_v, 2, np.where(i == i_max, 1, 0))
    return i, code, e, r


def _refine_switches(vehicle, grid, codes, p_limit, i_max, v_max):
    """Insert the SOC of every change of limit between grid points (bisection)."""
    extra = []
    for k in np.flatnonzero(codes[1:] != codes[:-1]):
        lo, hi = float(grid[k]), float(grid[k + 1])
        c_lo = codes[k]
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if _current(vehicle, np.array([mid]), p_limit, i_max, v_max)[1][0] == c_lo:
                lo = mid
            else:
                hi = mid
        extra.append(hi)
    return extra


@keyword_hints
def charge(vehicle: Vehicle, soc_from: float, soc_to: float, charger: Charger) -> ChargeResult:
    """Charge ``vehicle`` from ``soc_from`` to ``soc_to`` at ``charger`` (see the module docstring).

    Raises
    ------
    InvalidInputError
        If the SOCs are not numbers within the battery's SOC window with ``soc_from < soc_to``, the
        charger is not a :class:`Charger`, no current can flow at ``soc_from`` (the voltage limit
        at or below the EMF) or the target is beyond what the constant-voltage phase reaches.
    """
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"vehicle must be a tractive Vehicle, got {type(vehicle).__name__}")
    if not isinstance(charger, Charger):
        raise InvalidInputError(f"charger must be a Charger (parse_charger('ac:11')), got {type(charger).__name__}")
    b = vehicle.battery
    window = "the battery's SOC window, battery.soc_min to battery.soc_max"
    # the window is what is allowed (a --to of 1.2 was told "allowed: 0 to 1", and 1 then refused)
    s0 = check_scalar("--from (soc_from)", soc_from, "", ge=b.soc_min, le=b.soc_max, reason=window)
    s1 = check_scalar("--to (soc_to)", soc_to, "", ge=b.soc_min, le=b.soc_max, reason=window)
    if not s0 < s1:
        raise InvalidInputError(f"a charge goes up: --to {s1:g} must be above --from {s0:g}")
    c = charging_parameters(vehicle)
    i_term = b.capacity_ah / TERMINATION_HOURS
    v_max = c.max_voltage_v if c.max_voltage_v is not None else default_voltage_limit_v(vehicle)
    i_max = math.inf if c.max_charge_current_a is None else c.max_charge_current_a
    p_limit, eta, limits, curve_points = _limits(vehicle, charger)

    e0 = float(b.emf_at(s0))
    if v_max <= e0:
        raise InvalidInputError(f"no current flows at SOC {s0:g}: the voltage limit {v_max:g} V is at or below the "
                                f"EMF {e0:g} V there (charging.max_voltage_v)")
    breakpoints = [x for x in (*(b.ocv_soc or ()), *(b.resistance_soc or ()), *curve_points) if s0 < x < s1]
    grid = np.unique(np.concatenate([np.linspace(s0, s1, _GRID_POINTS + 1), breakpoints]))
    codes = _current(vehicle, grid, p_limit, i_max, v_max)[1]
    grid = np.unique(np.concatenate([grid, _refine_switches(vehicle, grid, codes, p_limit, i_max, v_max)]))
    current, codes, emf, res = _current(vehicle, grid, p_limit, i_max, v_max)
    # C/20 ends the constant-voltage phase only: a weak charger's constant power below C/20 (a 1.4 kW
    # Level 1 supply into a 60 kWh pack gives 3.4 A) still charges (it was refused). The tolerance:
    # the default limit gives exactly C/20 at SOC 1.
    if codes[-1] == _VOLTAGE and current[-1] < i_term * (1.0 - 1e-9):
        reach = _reachable_soc(vehicle, s0, s1, p_limit, i_max, v_max, i_term)
        raise InvalidInputError(
            f"SOC {s1:g} is out of reach: at the voltage limit {v_max:.5g} V the current falls below C/{TERMINATION_HOURS:g} "
            f"({i_term:.3g} A) at SOC {reach:.4g}; allowed: --to up to {math.floor(reach * 1000) / 1000:g}")

    stopped = np.flatnonzero(~(current > 0.0))
    if stopped.size:  # a DC power curve at 0: the current falls to 0 there and the charge never gets past it
        z = float(grid[stopped[0]])
        if z <= s0:
            raise InvalidInputError(f"no current flows at SOC {s0:g}: the vehicle's DC power curve is 0 there "
                                    "(charging.dc_power_curve_fraction)")
        raise InvalidInputError(f"SOC {s1:g} is out of reach at {charger.label}: the vehicle's DC power curve falls to 0 "
                                f"at SOC {z:.6g} (charging.dc_power_curve_fraction); allowed: --to below {z:.6g}")

    q = b.capacity_ah * 3600.0  # [C]
    volt = emf + current * res
    p_term = volt * current
    p_grid = p_term / eta

    def integral(per_coulomb):
        """Cumulative trapezoid of ``Q * f(soc) dsoc`` (f a power per unit current) [J or s]."""
        f = q * per_coulomb
        return np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(grid))])

    time = integral(1.0 / current)
    stored = integral(emf)[-1]
    internal = integral(current * res)[-1]
    terminal = integral(volt)[-1]
    grid_j = integral(volt / eta)[-1]
    charger_loss = integral(volt / eta - volt)[-1]
    names = np.array(["power", "current", "voltage"], dtype=object)[codes]
    steps = np.diff(time)
    # an interval is in the phase of its first point (a switch point belongs to the phase it starts)
    phase_time = {name: float(steps[names[:-1] == name].sum()) for name in ("power", "current", "voltage")}
    cv = np.flatnonzero(codes == 2)
    charger_name = "on-board charger" if charger.kind == "ac" else "DC station"
    ledger = EnergyLedger((
        LedgerEntry("grid_energy_j", grid_j, "supply", "Energy drawn from the grid"),
        LedgerEntry("charger_loss_j", charger_loss, "use", f"Loss in the {charger_name}"),
        LedgerEntry("battery_internal_loss_j", internal, "use", "Loss in the battery's internal resistance, R I^2"),
        LedgerEntry("stored_energy_j", stored, "use", "Energy stored in the pack at its EMF, Q integral E dsoc"),
        LedgerEntry("battery_terminal_energy_j", terminal, "info", "Energy into the battery terminals"),
    ))
    duration = float(time[-1])
    summary = {
        "vehicle": vehicle.name,
        "charger": charger.label,
        "charger_kind": charger.kind,
        "charger_power_w": charger.power_w,
        "soc_from": s0,
        "soc_to": s1,
        "duration_s": duration,
        "duration_min": duration / 60.0,
        "grid_energy_j": grid_j,
        "grid_energy_kwh": grid_j / 3.6e6,
        "battery_terminal_energy_j": terminal,
        "stored_energy_j": stored,
        "charger_loss_j": charger_loss,
        "battery_internal_loss_j": internal,
        "energy_balance_residual_j": ledger.residual_j,
        "efficiency_grid_to_stored": stored / grid_j,
        "mean_grid_power_w": grid_j / duration,
        "peak_grid_power_w": float(p_grid.max()),
        "peak_terminal_power_w": float(p_term.max()),
        "peak_current_a": float(current.max()),
        "max_terminal_voltage_v": float(volt.max()),
        "voltage_limit_v": None if math.isinf(v_max) else v_max,
        "current_limit_a": None if math.isinf(i_max) else i_max,
        "battery_max_charge_power_w": b.max_charge_power_w,
        "constant_voltage_from_soc": float(grid[cv[0]]) if cv.size else None,
        "time_power_limited_s": phase_time["power"],
        "time_current_limited_s": phase_time["current"],
        "time_voltage_limited_s": phase_time["voltage"],
        "charging_defaults": vehicle.charging is None,
        **limits,
    }
    timeseries = pd.DataFrame({"time_s": time, "soc": grid, "current_a": current, "terminal_voltage_v": volt,
                               "emf_v": emf, "terminal_power_w": p_term, "grid_power_w": p_grid,
                               "limit": names.astype(str)})
    return ChargeResult(summary=Summary(summary), timeseries=timeseries, ledger=ledger)


def _reachable_soc(vehicle, s0, s1, p_limit, i_max, v_max, i_term) -> float:
    lo, hi = s0, s1
    for _ in range(_BISECTIONS):
        mid = 0.5 * (lo + hi)
        current, code = _current(vehicle, np.array([mid]), p_limit, i_max, v_max)[:2]
        if code[0] != _VOLTAGE or current[0] >= i_term:
            lo = mid
        else:
            hi = mid
    return lo


def format_charge(result: ChargeResult) -> str:
    """A short text report of a charge."""
    s = result.summary
    kwh = 3.6e6
    rows = [
        ("vehicle / charger", f"{s['vehicle']} / {s['charger_kind'].upper()} {s['charger_power_w'] / 1e3:g} kW", ""),
        ("SOC", f"{s['soc_from']:g} -> {s['soc_to']:g}", ""),
        ("time", f"{s['duration_min']:.1f}", "min"),
        ("energy from the grid", f"{s['grid_energy_j'] / kwh:.3f}", "kWh"),
        ("charger loss", f"{s['charger_loss_j'] / kwh:.3f}", "kWh"),
        ("battery internal loss", f"{s['battery_internal_loss_j'] / kwh:.3f}", "kWh"),
        ("stored in the pack", f"{s['stored_energy_j'] / kwh:.3f}", "kWh"),
        ("energy balance residual", f"{s['energy_balance_residual_j']:.3g}", "J"),
        ("peak power from the grid", f"{s['peak_grid_power_w'] / 1e3:.1f}", "kW"),
        ("constant voltage from SOC", "-" if s["constant_voltage_from_soc"] is None
         else f"{s['constant_voltage_from_soc']:.3f} ({s['voltage_limit_v']:.1f} V)", ""),
    ]
    # what held the power, so that a limit the vehicle file lacks is seen (a preset without any DC
    # limit took 150 kW from 10 to 80 % and said nothing of it)
    if s["charger_kind"] == "ac":
        limit = (f"on-board charger {s['onboard_charger_power_w'] / 1e3:g} kW at "
                 f"{s['onboard_charger_efficiency']:g}")
    elif s["vehicle_max_dc_power_w"] is None:
        limit = "none given: the station's power at every SOC"
    else:
        limit = f"{s['vehicle_max_dc_power_w'] / 1e3:g} kW, {s['dc_power_curve_source']} power curve"
    rows.append(("vehicle's charging limit", limit + (" (defaults: no [charging] table)" if s["charging_defaults"]
                                                      else ""), ""))
    return format_rows(rows)


def write_charge(result: ChargeResult, out_dir, *, overwrite: bool = False, figure: bool = True) -> list:
    """Write charge.json, charge_timeseries.csv, charge_ledger.csv and (with ``figure``) charge.png.

    Existing files are refused unless ``overwrite`` (checked before anything is written).
    """
    from tractive._files import atomic_write, prepare_output_dir, write_json
    from tractive.output.figures.charge import charge_figure_png

    names = CHARGE_FILES if figure else CHARGE_FILES[:3]
    out = prepare_output_dir(out_dir, names, overwrite=overwrite)
    written = [
        write_json(dict(result.summary, ledger=result.ledger.as_dict()), out / "charge.json", overwrite=overwrite),
        atomic_write(out / "charge_timeseries.csv",
                     lambda fh: result.timeseries.to_csv(fh, index=False, float_format="%.8g"), overwrite=overwrite),
        atomic_write(out / "charge_ledger.csv",
                     lambda fh: result.ledger.to_frame().to_csv(fh, index=False, float_format="%.8g"),
                     overwrite=overwrite),
    ]
    if figure:
        written.append(charge_figure_png(result.timeseries, result.summary, out / "charge.png", overwrite=overwrite))
    return written


def charging_table_markdown(soc_from: float = 0.1, soc_to: float = 0.8, chargers=("ac:11", "dc:50", "dc:150")) -> str:
    """Markdown table of charge times of every preset with a ``[charging]`` table (docs/charging.md)."""
    from tractive.vehicle.presets import list_presets, load_vehicle

    header = "| preset | on-board charger kW | vehicle DC kW | " + " | ".join(
        f"{c}: min, kWh from grid" for c in chargers) + " |"
    lines = [header, "|---|---:|---:|" + "---:|" * len(chargers)]
    for name in list_presets():
        v = load_vehicle(name)
        if v.charging is None:
            continue
        c = v.charging
        cells = [f"`{name}`", f"{c.onboard_charger_power_w / 1e3:g}",
                 "-" if c.max_dc_power_w is None else f"{c.max_dc_power_w / 1e3:g}"]
        for spec in chargers:
            s = charge(v, soc_from, soc_to, parse_charger(spec)).summary
            cells.append(f"{s['duration_min']:.0f}, {s['grid_energy_kwh']:.1f}")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
