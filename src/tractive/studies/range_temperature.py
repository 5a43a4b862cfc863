"""Range against ambient temperature, with the HVAC on and off.

:func:`range_against_temperature` runs :func:`tractive.chain.range.estimate_range` for a vehicle at
each ambient temperature (the cycle given that temperature, :meth:`DriveCycle.with_ambient_temperature`),
twice: with the cabin's HVAC holding its set point, and without HVAC (the cabin floats; the pack,
tyres, drivetrain and air density still follow the temperature). A vehicle without the thermal
tables gets the documented defaults (:func:`with_thermal_defaults`: ``[cabin]``, ``[hvac]``,
``[pack_thermal]``, ``[warm_up]``, each as an empty table), and the result says which. The car is
soaked at the ambient temperature (cabin and pack start there) unless ``preconditioned`` (the cabin
at its set point at the start).

Each range is compared with the range at :data:`REFERENCE_TEMPERATURE_C` (75 degF, the reference
of AAA's 2019 test of five battery-electric cars, which measured 41 % less range at 20 degF with
the heater on and 17 % less at 95 degF with the A/C on); ``docs/thermal.md`` sets the presets'
figures beside AAA's and FASTSim 3.1's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from tractive._checks import check_numbers, keyword_hints
from tractive.chain.range import estimate_range
from tractive.cycles.cycle import DriveCycle
from tractive.errors import InvalidInputError
from tractive.vehicle.params import Vehicle, vehicle_from_dict
from tractive.vehicle.params import with_thermal_defaults as _with_thermal_defaults

__all__ = ["DEFAULT_TEMPERATURES_C", "REFERENCE_TEMPERATURE_C", "RangeTemperatureResult", "with_thermal_defaults",
           "without_hvac", "range_against_temperature", "format_range_temperature"]

#: Ambient temperatures of the table [degC]: -20 to 40 in steps of 5.
DEFAULT_TEMPERATURES_C = tuple(float(t) for t in range(-20, 45, 5))
#: Reference of the range changes [degC]: 75 degF (AAA 2019).
REFERENCE_TEMPERATURE_C = (75.0 - 32.0) / 1.8
#: Coldest and hottest ambient temperatures accepted [degC] (as a cycle's ambient column).
_RANGE_C = (-60.0, 60.0)


@dataclass(frozen=True)
class RangeTemperatureResult:
    """Range against temperature.

    Attributes
    ----------
    table
        One row per ambient temperature: ``ambient_temperature_c``; ``range_hvac_on_km``,
        ``range_hvac_off_km``; their change against the reference in % (``change_hvac_on_percent``,
        ``change_hvac_off_percent``, both against the same mode at the reference temperature);
        ``consumption_hvac_on_wh_per_km``, ``consumption_hvac_off_wh_per_km`` (battery terminal
        energy over the range's distance); ``hvac_share_percent`` (the HVAC's share of the battery
        energy with it on).
    reference
        The same figures at :data:`REFERENCE_TEMPERATURE_C`.
    vehicle
        The vehicle run (with the defaults it was given).
    defaulted
        The thermal tables the vehicle did not have and that were added with their defaults.
    """

    table: pd.DataFrame
    reference: dict
    vehicle: Vehicle
    defaulted: tuple[str, ...]
    cycle: str
    preconditioned: bool


def with_thermal_defaults(vehicle: Vehicle) -> tuple[Vehicle, tuple[str, ...]]:
    """The vehicle with every thermal table it lacks added with its defaults, and their names
    (:func:`tractive.vehicle.params.with_thermal_defaults`)."""
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"vehicle must be a tractive Vehicle, got {type(vehicle).__name__}")
    return _with_thermal_defaults(vehicle)


def without_hvac(vehicle: Vehicle) -> Vehicle:
    """The vehicle without its [hvac] table (the cabin floats); a preconditioned start is dropped."""
    data = vehicle.to_dict()
    data.pop("hvac", None)
    if "cabin" in data and data["cabin"].get("start") == "set_point":
        data["cabin"]["start"] = "ambient"
    return vehicle_from_dict(data)


def _one(vehicle: Vehicle, cycle: DriveCycle, ambient_c: float, on_limit: str) -> dict:
    result = estimate_range(vehicle, cycle.with_ambient_temperature(ambient_c), on_limit=on_limit)
    s = result.summary
    ledger = result.simulation.ledger
    terminal = s["battery_terminal_energy_j"]
    # the HVAC's share over the whole run (the run ends a step or so after the end of range)
    hvac_share = ledger["hvac_energy_j"] / ledger["battery_terminal_energy_j"] if ledger["battery_terminal_energy_j"] else 0.0
    return {"range_km": s["range_km"], "consumption_wh_per_km": terminal / 3.6 / s["range_m"],
            "hvac_share_percent": 100.0 * hvac_share}


@keyword_hints
def range_against_temperature(vehicle: Vehicle, cycle: DriveCycle, temperatures_c=DEFAULT_TEMPERATURES_C, *,
                              preconditioned: bool = False, on_limit: str = "continue") -> RangeTemperatureResult:
    """Range of ``vehicle`` on ``cycle`` repeated, at each ambient temperature, HVAC on and off.

    Parameters
    ----------
    vehicle
        The vehicle; thermal tables it lacks are added with their defaults.
    cycle
        A cycle without an ambient temperature column (each run gives it one temperature).
    temperatures_c
        Ambient temperatures [degC], each within -60 to 60.
    preconditioned
        Start with the cabin at the HVAC set point (HVAC on only).
    on_limit
        As for :func:`~tractive.chain.range.estimate_range` (default: run at the achievable speed).
    """
    if not isinstance(cycle, DriveCycle):
        raise InvalidInputError(f"cycle must be a tractive DriveCycle, got {type(cycle).__name__}")
    if cycle.ambient_temperature_c is not None:
        raise InvalidInputError(f"cycle '{cycle.name}' has its own ambient_temperature_c; range against temperature "
                                "gives each run one temperature: use a cycle without that column")
    try:
        check_numbers("temperatures", temperatures_c, "degC")  # "20" or True were taken as 20 and 1 degC
        temps = np.atleast_1d(np.asarray(temperatures_c, dtype=float))
    except (TypeError, ValueError):
        raise InvalidInputError(f"temperatures must be numbers [degC], got {temperatures_c!r:.60}") from None
    if temps.ndim != 1:
        raise InvalidInputError(f"temperatures must be a list of numbers [degC], got an array of shape {temps.shape}")
    if temps.size == 0:
        raise InvalidInputError("give at least one ambient temperature [degC]")
    bad = ~((temps >= _RANGE_C[0]) & (temps <= _RANGE_C[1]))
    if bad.any():
        raise InvalidInputError(f"ambient temperature {temps[np.argmax(bad)]:g} degC is outside {_RANGE_C[0]:g} to "
                                f"{_RANGE_C[1]:g} degC")
    values, counts = np.unique(temps, return_counts=True)
    if (counts > 1).any():  # the same runs twice, and a table with two rows of one temperature
        raise InvalidInputError(f"ambient temperature {values[np.argmax(counts > 1)]:g} degC is given more than once; "
                                "give each temperature once")
    if not isinstance(preconditioned, bool):
        raise InvalidInputError(f"preconditioned must be True or False, got {preconditioned!r}")
    full, added = with_thermal_defaults(vehicle)
    if preconditioned:
        full = full.replace(**{"cabin.start": "set_point", "cabin.initial_offset_k": 0.0})
    off = without_hvac(full)
    ref_on = _one(full, cycle, REFERENCE_TEMPERATURE_C, on_limit)
    ref_off = _one(off, cycle, REFERENCE_TEMPERATURE_C, on_limit)
    rows = []
    for t in temps:
        on, no = _one(full, cycle, float(t), on_limit), _one(off, cycle, float(t), on_limit)
        rows.append({"ambient_temperature_c": float(t), "range_hvac_on_km": on["range_km"],
                     "range_hvac_off_km": no["range_km"],
                     "change_hvac_on_percent": 100.0 * (on["range_km"] / ref_on["range_km"] - 1.0),
                     "change_hvac_off_percent": 100.0 * (no["range_km"] / ref_off["range_km"] - 1.0),
                     "consumption_hvac_on_wh_per_km": on["consumption_wh_per_km"],
                     "consumption_hvac_off_wh_per_km": no["consumption_wh_per_km"],
                     "hvac_share_percent": on["hvac_share_percent"]})
    reference = {"ambient_temperature_c": REFERENCE_TEMPERATURE_C, "range_hvac_on_km": ref_on["range_km"],
                 "range_hvac_off_km": ref_off["range_km"],
                 "consumption_hvac_on_wh_per_km": ref_on["consumption_wh_per_km"],
                 "consumption_hvac_off_wh_per_km": ref_off["consumption_wh_per_km"]}
    return RangeTemperatureResult(table=pd.DataFrame(rows), reference=reference, vehicle=full, defaulted=added,
                                  cycle=cycle.name, preconditioned=preconditioned)


def format_range_temperature(result: RangeTemperatureResult) -> str:
    """The table as aligned text."""
    ref = result.reference
    lines = [f"  {result.vehicle.name} on repeated {result.cycle}"
             + (" (cabin preconditioned)" if result.preconditioned else " (soaked at the ambient temperature)")]
    if result.defaulted:
        lines.append(f"  thermal tables with their defaults (docs/thermal.md): {', '.join(result.defaulted)}")
    lines += [f"  reference {ref['ambient_temperature_c']:.1f} degC: {ref['range_hvac_on_km']:.1f} km with HVAC, "
              f"{ref['range_hvac_off_km']:.1f} km without", "",
              f"  {'ambient degC':>12} {'HVAC on km':>10} {'change %':>9} {'HVAC off km':>11} {'change %':>9} "
              f"{'on Wh/km':>9} {'off Wh/km':>9} {'HVAC share %':>12}"]
    for r in result.table.itertuples():
        lines.append(f"  {r.ambient_temperature_c:>12.1f} {r.range_hvac_on_km:>10.1f} {r.change_hvac_on_percent:>+9.1f} "
                     f"{r.range_hvac_off_km:>11.1f} {r.change_hvac_off_percent:>+9.1f} "
                     f"{r.consumption_hvac_on_wh_per_km:>9.1f} {r.consumption_hvac_off_wh_per_km:>9.1f} "
                     f"{r.hvac_share_percent:>12.1f}")
    return "\n".join(lines)
