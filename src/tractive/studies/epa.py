"""Validation report: every preset against the reference figures the package ships.

The reference figures are the US EPA 2022 Test Car List results of the charge-depleting UDDS and
highway tests (``tractive/data/reference/``, written by ``scripts/build_reference.py``; see the
README there and ``docs/validation.md``). Presets are compared only where
``preset_references.csv`` maps them to the same car, or plausibly the same::

    from tractive.studies.epa import run_validation, write_report
    frame = run_validation()           # one row per (mapped preset, cycle)
    write_report("out/validation")     # validation.csv/.json/.png and consumption.csv

or ``tractive validate --out out/validation`` (``--force`` to replace, ``--json``).

What is compared with what. The EPA figure of a charge-depleting test is taken as raw
(unadjusted) wall-to-wheels energy per distance, i.e. AC energy from the charger after the test
divided by the distance driven: ``Wh/km = 33705 / MPGe / 1.609344`` for MPGe-like values, and
``Wh/km = kWh/100 mi * 10 / 1.609344`` for kWh/100 mi-like values. tractive predicts the energy
at the battery terminals (DC, net of regeneration, ``consumption_wh_per_km``); it is turned into
wall energy by dividing by a charger (wall-to-battery) efficiency, :data:`CHARGER_EFFICIENCY` =
0.88: the ratio of battery energy to wall energy measured in the EPA certification charging of
two 2021 Tesla Model Y (77.702 kWh to the battery for 87.868 kWh from the wall, 0.884; 81.052
for 92.213 kWh, 0.879; Car and Driver, "EVs Explained: Charging Losses", citing Tesla's EPA
certification documents), the same kind of test as the references. The error moves nearly one
for one with that efficiency (``charger_sensitivity``). Nothing in any preset is tuned to these
figures.

Held-out split (:func:`split_of`), fixed before any error of the presets built for it was
computed: the presets mapped in ``preset_references.csv``, in alphabetical order of their names,
are numbered from 1; odd numbers are the ``development`` half (every default and rule of the
presets may be chosen on it), even numbers the ``held_out`` half (only reported).
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tractive.errors import InvalidInputError
from tractive._checks import check_scalar, suggest
from tractive.output.figures.validation import validation_figure_png
from tractive.vehicle.params import CHARGER_EFFICIENCY_REASON, MIN_CHARGER_EFFICIENCY, Vehicle

__all__ = [
    "CHARGER_EFFICIENCY",
    "WH_PER_GALLON_GASOLINE_EQUIVALENT",
    "KM_PER_MILE",
    "PROCEDURE_CYCLES",
    "CONSUMPTION_CYCLES",
    "REPORT_FILES",
    "mpge_to_wh_per_km",
    "kwh_per_100mi_to_wh_per_km",
    "epa_result_to_wh_per_km",
    "dc_to_ac_wh_per_km",
    "check_charger_efficiency",
    "cycle_summary",
    "load_epa_reference",
    "load_preset_references",
    "reference_points",
    "consumption_table",
    "run_validation",
    "validate_preset",
    "format_preset_validation",
    "error_statistics",
    "charger_sensitivity",
    "write_report",
    "SPLITS",
    "split_of",
]

#: Wall-to-battery-terminal efficiency used to turn predicted DC energy into AC (wall) energy: the
#: battery-to-wall energy ratio of EPA certification charging, 0.884 and 0.879 for two 2021 Tesla
#: Model Y (Car and Driver, "EVs Explained: Charging Losses", citing Tesla's EPA certification
#: documents), rounded to 0.88. Fixed before the comparison was run.
CHARGER_EFFICIENCY = 0.88
#: The two halves of the held-out split (:func:`split_of`).
SPLITS = ("development", "held_out")
#: Energy of one US gallon of gasoline equivalent as defined for MPGe [Wh].
WH_PER_GALLON_GASOLINE_EQUIVALENT = 33705.0
#: One mile [km] (exact).
KM_PER_MILE = 1.609344
#: EPA test procedure -> tractive's built-in cycle.
PROCEDURE_CYCLES = {"Charge Depleting UDDS": "udds", "Charge Depleting Highway": "hwfet"}
#: Cycles of the consumption table of every preset.
CONSUMPTION_CYCLES = ("udds", "hwfet", "wltc_class3b")
#: Files written by :func:`write_report`.
REPORT_FILES = ("validation.csv", "validation.json", "validation.png", "consumption.csv")
#: Charger efficiencies of the sensitivity table.
SENSITIVITY_EFFICIENCIES = (0.80, 0.82, 0.84, 0.86, 0.88, 0.90, 0.92)


def split_of(presets) -> dict[str, str]:
    """The held-out split of the mapped presets: preset name -> ``'development'`` or ``'held_out'``.

    The names are sorted alphabetically and numbered from 1; odd numbers form the development
    half (where the presets' defaults and rules may be chosen), even numbers the held-out half
    (reported only). Fixed before any error of the presets built for it was computed.
    """
    names = sorted(set(presets))
    return {name: SPLITS[i % 2] for i, name in enumerate(names)}

# magnitude bands of the EPA results (the data file's caution: ~80-190 MPGe-like, ~15-40 kWh/100 mi-like)
_KWH_PER_100MI_BAND = (10.0, 50.0)
_MPGE_BAND = (60.0, 250.0)
_FORCE_SPEED_KMH = 80.0

_EPA_FILE = "epa_2022_test_car_list_bev.csv"
_REFERENCES_FILE = "preset_references.csv"


# -- conversions -----------------------------------------------------------------------------

def mpge_to_wh_per_km(mpge: float) -> float:
    """Energy per distance [Wh/km] of a figure in miles per gallon equivalent (33.705 kWh)."""
    v = check_scalar("MPGe", mpge, "mi/gal-equivalent", gt=0.0)
    return WH_PER_GALLON_GASOLINE_EQUIVALENT / v / KM_PER_MILE


def kwh_per_100mi_to_wh_per_km(kwh_per_100mi: float) -> float:
    """Energy per distance [Wh/km] of a figure in kWh per 100 miles."""
    v = check_scalar("kWh/100 mi", kwh_per_100mi, "kWh/100 mi", gt=0.0)
    return v * 1000.0 / 100.0 / KM_PER_MILE


def epa_result_to_wh_per_km(value: float) -> tuple[float, str]:
    """An EPA test-car-list result (published as "MPG") as energy per distance [Wh/km].

    The unit is inferred from the magnitude: 60-250 is taken as MPGe, 10-50 as kWh/100 mi;
    anything else is refused as ambiguous. Returns ``(wh_per_km, kind)`` with ``kind`` one of
    ``'MPGe'``, ``'kWh/100mi'``.
    """
    v = check_scalar("EPA result", value, "", gt=0.0)
    if _MPGE_BAND[0] <= v <= _MPGE_BAND[1]:
        return mpge_to_wh_per_km(v), "MPGe"
    if _KWH_PER_100MI_BAND[0] <= v <= _KWH_PER_100MI_BAND[1]:
        return kwh_per_100mi_to_wh_per_km(v), "kWh/100mi"
    raise InvalidInputError(f"EPA result {v:g} is neither MPGe-like ({_MPGE_BAND[0]:g}-{_MPGE_BAND[1]:g}) nor "
                            f"kWh/100 mi-like ({_KWH_PER_100MI_BAND[0]:g}-{_KWH_PER_100MI_BAND[1]:g}); refusing to guess")


def check_charger_efficiency(charger_efficiency) -> float:
    """``charger_efficiency`` as a float, refused outside (0.5, 1] with the reason
    (:data:`tractive.vehicle.params.MIN_CHARGER_EFFICIENCY`)."""
    return check_scalar("charger_efficiency", charger_efficiency, "", gt=MIN_CHARGER_EFFICIENCY, le=1.0,
                        reason=CHARGER_EFFICIENCY_REASON)


def dc_to_ac_wh_per_km(dc_wh_per_km: float, charger_efficiency: float = CHARGER_EFFICIENCY) -> float:
    """Wall (AC) energy per distance from battery-terminal (DC) energy: ``DC / charger_efficiency``."""
    eta = check_charger_efficiency(charger_efficiency)
    return float(dc_wh_per_km) / eta


# -- reference data ----------------------------------------------------------------------------

def _reference_dir():
    return resources.files("tractive") / "data" / "reference"


def _read_csv(name: str, **kwargs) -> pd.DataFrame:
    ref = _reference_dir() / name
    try:
        with ref.open("r", encoding="utf-8") as fh:
            return pd.read_csv(fh, **kwargs)
    except OSError as exc:  # pragma: no cover - only for a broken installation
        raise InvalidInputError(f"reference file {name} cannot be read: {exc}") from exc


def load_epa_reference() -> pd.DataFrame:
    """The shipped EPA 2022 test car list, battery-electric rows (``data/reference``)."""
    return _read_csv(_EPA_FILE, dtype={"test_vehicle_id": str, "test_number": str, "make": str, "model": str})


def load_preset_references() -> pd.DataFrame:
    """The mapping of presets to EPA rows: preset, epa_make, epa_model, epa_test_vehicle_id, match, flag, match_note."""
    return _read_csv(_REFERENCES_FILE, dtype=str, keep_default_na=False)


def reference_points() -> pd.DataFrame:
    """One row per mapped (preset, cycle): the EPA results converted to wall energy per distance.

    Where several results exist (repeated tests or several test vehicles), the reference is the
    mean of the converted values [Wh/km]; the minimum and maximum show the spread.
    ``epa_coastdown_sets`` lists the distinct ``(etw_lb, target_A_lbf, target_B_lbf_per_mph,
    target_C_lbf_per_mph2)`` of the rows used.
    """
    epa = load_epa_reference()
    refs = load_preset_references()
    split = split_of(refs["preset"])
    rows = []
    for ref in refs.itertuples(index=False):
        sel = epa[(epa["make"] == ref.epa_make) & (epa["model"] == ref.epa_model)]
        if ref.epa_test_vehicle_id:
            sel = sel[sel["test_vehicle_id"] == ref.epa_test_vehicle_id]
        for procedure, cycle in PROCEDURE_CYCLES.items():
            tests = sel[(sel["test_procedure"] == procedure) & sel["rnd_adj_fe_raw"].notna()]
            if tests.empty:
                raise InvalidInputError(f"{ref.preset}: no {procedure!r} result in the reference data")
            converted = [epa_result_to_wh_per_km(x) for x in tests["rnd_adj_fe_raw"]]
            wh = np.array([c[0] for c in converted])
            kinds = sorted({c[1] for c in converted})
            coeffs = tests[["etw_lb", "target_A_lbf", "target_B_lbf_per_mph", "target_C_lbf_per_mph2"]].drop_duplicates()
            rows.append({
                "preset": ref.preset,
                "cycle": cycle,
                "epa_procedure": procedure,
                "epa_make": ref.epa_make,
                "epa_model": ref.epa_model,
                "epa_test_vehicle_id": ref.epa_test_vehicle_id,
                "match": ref.match,
                "flag": ref.flag,
                "match_note": ref.match_note,
                "split": split[ref.preset],
                "reference_values": ";".join(f"{x:g}" for x in tests["rnd_adj_fe_raw"]),
                "reference_unit": "/".join(kinds),
                "reference_n": int(wh.size),
                "reference_ac_wh_per_km": float(wh.mean()),
                "reference_min_ac_wh_per_km": float(wh.min()),
                "reference_max_ac_wh_per_km": float(wh.max()),
                "etw_kg": float(tests["etw_kg"].mean()),
                "epa_coastdown_sets": [tuple(float(x) for x in r) for r in coeffs.itertuples(index=False)],
            })
    return pd.DataFrame(rows)


# -- predictions -------------------------------------------------------------------------------

def cycle_summary(vehicle, cycle_name: str, cache: dict | None = None, *, limit_advice: str | None = None) -> dict:
    """Summary of :func:`tractive.simulate` of ``vehicle`` on the built-in cycle ``cycle_name``,
    from the full pack; with ``cache`` (a dict) each (vehicle, cycle) is simulated once.
    ``limit_advice``: the end of the message of a vehicle that cannot follow the cycle (default:
    :func:`tractive.simulate`'s)."""
    return _simulate(vehicle, cycle_name, cache, limit_advice=limit_advice)


def _simulate(vehicle, cycle_name: str, cache: dict | None = None, *, limit_advice: str | None = None) -> dict:
    from tractive.cycles.library import load_cycle
    from tractive.chain.simulate import ON_LIMIT_ADVICE, simulate

    advice = ON_LIMIT_ADVICE if limit_advice is None else limit_advice
    if cache is None:
        return simulate(vehicle, load_cycle(cycle_name), limit_advice=advice).summary
    key = (vehicle, cycle_name)  # vehicles are immutable and hashable
    if key not in cache:
        cache[key] = simulate(vehicle, load_cycle(cycle_name), limit_advice=advice).summary
    return cache[key]


def _force_n(vehicle, speed_kmh: float) -> float:
    """Steady wheel force on the flat in still air at ``speed_kmh`` from the vehicle's road-load terms [N]."""
    return float(vehicle.road_load_force_n(speed_kmh / 3.6, wind_speed_m_per_s=0.0))


def consumption_table(charger_efficiency: float = CHARGER_EFFICIENCY, *, _references: pd.DataFrame | None = None,
                      _cache: dict | None = None) -> pd.DataFrame:
    """Every preset on UDDS, HWFET and WLTC class 3b, with the reference where one exists.

    Columns: preset, vehicle, cycle, predicted_dc_wh_per_km (battery terminal, net),
    predicted_chemical_wh_per_km (battery chemical energy, i.e. including the battery's internal
    loss), predicted_ac_wh_per_km (DC / charger efficiency), reference_ac_wh_per_km, reference_n,
    error_pct (AC prediction against the reference), flag, match_note.
    """
    from tractive.vehicle.presets import list_presets, load_vehicle

    eta = check_charger_efficiency(charger_efficiency)
    refs = reference_points() if _references is None else _references
    by_key = {(r["preset"], r["cycle"]): r for r in refs.to_dict(orient="records")}
    rows = []
    for name in list_presets():
        vehicle = load_vehicle(name)
        for cycle in CONSUMPTION_CYCLES:
            s = _simulate(vehicle, cycle, _cache)
            dc = s["consumption_wh_per_km"]
            ref = by_key.get((name, cycle))
            ac = dc / eta
            rows.append({
                "preset": name,
                "vehicle": vehicle.name,
                "cycle": cycle,
                "predicted_dc_wh_per_km": dc,
                "predicted_chemical_wh_per_km": s["consumption_chemical_wh_per_km"],
                "predicted_ac_wh_per_km": ac,
                "reference_ac_wh_per_km": ref["reference_ac_wh_per_km"] if ref else math.nan,
                "reference_n": ref["reference_n"] if ref else 0,
                "error_pct": 100.0 * (ac / ref["reference_ac_wh_per_km"] - 1.0) if ref else math.nan,
                "flag": ref["flag"] if ref else "",
                "match_note": ref["match_note"] if ref else "",
            })
    return pd.DataFrame(rows)


_VALIDATION_COLUMNS = [
    "preset", "cycle", "predicted_dc_wh_per_km", "predicted_ac_wh_per_km", "reference_ac_wh_per_km", "reference_n",
    "error_pct", "match_note", "split", "match", "flag", "reference_min_ac_wh_per_km", "reference_max_ac_wh_per_km",
    "reference_spread_pct", "reference_values", "reference_unit", "epa_make", "epa_model", "epa_test_vehicle_id",
    "epa_procedure", "preset_mass_kg", "etw_kg", "preset_force_80kmh_n", "epa_target_force_80kmh_n",
    "predicted_ac_epa_road_load_wh_per_km", "error_epa_road_load_pct", "charger_efficiency",
]


def run_validation(charger_efficiency: float = CHARGER_EFFICIENCY, *, _references: pd.DataFrame | None = None,
                   _cache: dict | None = None, _vehicles: dict | None = None) -> pd.DataFrame:
    """Predicted against reference for every preset mapped in ``preset_references.csv``.

    One row per (preset, cycle) with, first, preset, cycle, predicted_dc_wh_per_km (battery
    terminal), predicted_ac_wh_per_km (DC / ``charger_efficiency``), reference_ac_wh_per_km (mean
    of the EPA results, converted), reference_n (how many results), error_pct
    (``100 (AC / reference - 1)``), match_note; then the match class and flag, the spread of the
    reference, the EPA rows used, the preset's mass against the EPA test weight, the steady road
    load at 80 km/h of the preset and of the EPA target coefficients, and a diagnostic run of the
    preset with the EPA road load and test weight in place of its own
    (``predicted_ac_epa_road_load_wh_per_km``, :func:`tractive.vehicle.coastdown.vehicle_with_coastdown`;
    the mean over the distinct coefficient sets of the rows used).
    """
    from tractive.vehicle.coastdown import coastdown_to_si, vehicle_with_coastdown
    from tractive.vehicle.presets import load_vehicle

    eta = check_charger_efficiency(charger_efficiency)
    refs = reference_points() if _references is None else _references
    rows = []
    for ref in refs.to_dict(orient="records"):
        vehicle = (_vehicles or {}).get(ref["preset"]) or load_vehicle(ref["preset"])
        dc = _simulate(vehicle, ref["cycle"], _cache)["consumption_wh_per_km"]
        ac = dc / eta
        epa_ac, epa_force = [], []
        for etw_lb, a, b, c in ref["epa_coastdown_sets"]:
            variant = vehicle_with_coastdown(vehicle, a, b, c, etw_lb, units="imperial")
            epa_ac.append(_simulate(variant, ref["cycle"])["consumption_wh_per_km"] / eta)
            a_n, b_si, c_si = coastdown_to_si(a, b, c, units="imperial")
            v80 = _FORCE_SPEED_KMH / 3.6
            epa_force.append(a_n + b_si * v80 + c_si * v80 * v80)
        reference = ref["reference_ac_wh_per_km"]
        epa_ac_mean = float(np.mean(epa_ac))
        rows.append({
            **{k: x for k, x in ref.items() if k != "epa_coastdown_sets"},
            "predicted_dc_wh_per_km": dc,
            "predicted_ac_wh_per_km": ac,
            "error_pct": 100.0 * (ac / reference - 1.0),
            "reference_spread_pct": 100.0 * (ref["reference_max_ac_wh_per_km"] - ref["reference_min_ac_wh_per_km"]) / reference,
            "preset_mass_kg": vehicle.body.mass_kg,
            "preset_force_80kmh_n": _force_n(vehicle, _FORCE_SPEED_KMH),
            "epa_target_force_80kmh_n": float(np.mean(epa_force)),
            "predicted_ac_epa_road_load_wh_per_km": epa_ac_mean,
            "error_epa_road_load_pct": 100.0 * (epa_ac_mean / reference - 1.0),
            "charger_efficiency": eta,
        })
    return pd.DataFrame(rows, columns=_VALIDATION_COLUMNS)


def validate_preset(preset: str, vehicle=None, charger_efficiency: float = CHARGER_EFFICIENCY) -> pd.DataFrame:
    """One preset against its EPA reference: the rows of :func:`run_validation` for ``preset``.

    ``vehicle``: the preset changed (``Vehicle.replace``, ``tractive validate --vehicle NAME --set
    ...``) in its place, to see how a change moves the error; default the preset itself. A name
    that is no preset, or a preset with no EPA reference, is an :class:`InvalidInputError` that
    names the presets with one.
    """
    from tractive.vehicle.presets import list_presets

    if not isinstance(preset, str):
        raise InvalidInputError(f"preset must be a preset name, got {type(preset).__name__}")
    if vehicle is not None and not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"vehicle must be a tractive Vehicle, got {type(vehicle).__name__}")
    refs = reference_points()
    mine = refs[refs["preset"] == preset]
    if mine.empty:
        with_reference = sorted(set(refs["preset"]))
        what = "has no EPA reference" if preset in list_presets() else "is not a preset"
        raise InvalidInputError(f"'{preset}' {what}{suggest(preset, with_reference)}; the {len(with_reference)} presets "
                                f"with one: {', '.join(with_reference)}")
    return run_validation(charger_efficiency, _references=mine.reset_index(drop=True),
                          _vehicles=None if vehicle is None else {preset: vehicle})


def format_preset_validation(frame: pd.DataFrame, vehicle_name: str) -> str:
    """A short text table of :func:`validate_preset`'s rows."""
    first = frame.iloc[0]
    lines = [f"{vehicle_name} against the EPA 2022 test car list ({first['epa_make']} {first['epa_model']}; "
             f"{'held-out' if first['split'] == 'held_out' else 'development'} half of the validation)",
             f"  {'cycle':<7} {'predicted Wh/km':>16} {'EPA Wh/km':>10} {'error %':>8} {'tests':>6}  (wall energy, "
             f"charger efficiency {first['charger_efficiency']:g})"]
    for row in frame.itertuples(index=False):
        lines.append(f"  {row.cycle:<7} {row.predicted_ac_wh_per_km:>16.1f} {row.reference_ac_wh_per_km:>10.1f} "
                     f"{row.error_pct:>+8.1f} {row.reference_n:>6d}")
    for note in dict.fromkeys(x for x in frame["match_note"] if x):
        lines.append(f"  note: {note}")
    if first["flag"]:
        lines.append(f"  flag: {first['flag']} (left out of the validation's statistics; docs/validation.md)")
    return "\n".join(lines)


def _stats(errors: np.ndarray, frame: pd.DataFrame) -> dict[str, Any]:
    if errors.size == 0:
        return {"n_points": 0}
    k = int(np.argmax(np.abs(errors)))
    return {
        "n_points": int(errors.size),
        "mean_abs_error_pct": float(np.mean(np.abs(errors))),
        "max_abs_error_pct": float(np.max(np.abs(errors))),
        "mean_error_pct": float(np.mean(errors)),
        "rms_error_pct": float(np.sqrt(np.mean(errors**2))),
        "max_abs_error_at": f"{frame['preset'].iloc[k]} on {frame['cycle'].iloc[k]}",
    }


def _statistics(frame: pd.DataFrame, column: str) -> dict[str, Any]:
    unflagged = frame[frame["flag"] == ""]
    out = {
        "all": _stats(frame[column].to_numpy(dtype=float), frame),
        "excluding_flagged": _stats(unflagged[column].to_numpy(dtype=float), unflagged),
        "by_cycle": {},
    }
    for cycle, part in unflagged.groupby("cycle", sort=False):
        out["by_cycle"][str(cycle)] = _stats(part[column].to_numpy(dtype=float), part)
    return out


def error_statistics(frame: pd.DataFrame, column: str = "error_pct") -> dict[str, Any]:
    """Mean and maximum of |error| (and the signed mean, the bias), overall, without the points
    flagged ``reference_suspect``, and by cycle (without flagged points); ``by_split`` holds the
    same for each half of the held-out split (:func:`split_of`)."""
    out = _statistics(frame, column)
    if "split" in frame.columns:
        out["by_split"] = {name: _statistics(frame[frame["split"] == name], column) for name in SPLITS}
    return out


def charger_sensitivity(frame: pd.DataFrame, efficiencies=SENSITIVITY_EFFICIENCIES) -> pd.DataFrame:
    """Error statistics for other charger efficiencies (the AC prediction is DC / efficiency)."""
    rows = []
    for eta in efficiencies:
        e = check_charger_efficiency(eta)
        err = 100.0 * (frame["predicted_dc_wh_per_km"] / e / frame["reference_ac_wh_per_km"] - 1.0)
        ok = (frame["flag"] == "").to_numpy()
        rows.append({
            "charger_efficiency": e,
            "mean_error_pct": float(err.mean()),
            "mean_abs_error_pct": float(err.abs().mean()),
            "max_abs_error_pct": float(err.abs().max()),
            "mean_error_excluding_flagged_pct": float(err[ok].mean()),
            "mean_abs_error_excluding_flagged_pct": float(err[ok].abs().mean()),
            "max_abs_error_excluding_flagged_pct": float(err[ok].abs().max()),
        })
    return pd.DataFrame(rows)


# -- report ------------------------------------------------------------------------------------

def _method(charger_efficiency: float) -> dict[str, Any]:
    return {
        "reference": "US EPA 2022 Test Car List, charge-depleting UDDS and highway results "
                     "(tractive/data/reference/epa_2022_test_car_list_bev.csv), mapped by preset_references.csv",
        "reference_taken_as": "raw (unadjusted) wall-to-wheels (AC) energy per distance",
        "mpge_to_wh_per_km": f"{WH_PER_GALLON_GASOLINE_EQUIVALENT:g} / MPGe / {KM_PER_MILE}",
        "kwh_per_100mi_to_wh_per_km": f"kWh/100mi * 10 / {KM_PER_MILE}",
        "prediction": "battery-terminal (DC) net energy per distance over one cycle from the full pack, "
                      "tractive.simulate, preset unchanged",
        "dc_to_ac": "AC = DC / charger_efficiency",
        "charger_efficiency": charger_efficiency,
        "cycles": dict(PROCEDURE_CYCLES),
        "several_results": "mean of the converted values [Wh/km]; min and max give the spread",
        "error_pct": "100 * (predicted AC / reference AC - 1)",
        "split": "mapped presets in alphabetical order of their names, numbered from 1: odd = development "
                 "(defaults and rules chosen there), even = held_out (reported only); fixed before the errors were seen",
    }


def build_report(charger_efficiency: float) -> tuple[pd.DataFrame, pd.DataFrame, dict[str, Any]]:
    refs = reference_points()
    cache: dict = {}
    frame = run_validation(charger_efficiency, _references=refs, _cache=cache)
    consumption = consumption_table(charger_efficiency, _references=refs, _cache=cache)
    from tractive.studies.label import label_validation

    summary = {
        "method": _method(charger_efficiency),
        "statistics": error_statistics(frame),
        "statistics_with_epa_road_load": error_statistics(frame, "error_epa_road_load_pct"),
        "charger_efficiency_sensitivity": charger_sensitivity(frame).to_dict(orient="records"),
        "points": frame.to_dict(orient="records"),
        "label": label_validation(charger_efficiency, cache=cache, references=refs),
    }
    return frame, consumption, summary


def write_report(out_dir, overwrite: bool = False, *, charger_efficiency: float = CHARGER_EFFICIENCY) -> list[Path]:
    """Write validation.csv, validation.json, validation.png and consumption.csv into ``out_dir``.

    validation.json holds the method and constants, the mean and maximum absolute error (all
    points, without flagged references, by cycle), the same with the EPA road load, the charger
    efficiency sensitivity, every point and the ``label`` section (label figures of every mapped
    preset against the test car list and the published label,
    :func:`tractive.studies.label.label_validation`). Refuses to replace an existing file unless
    ``overwrite`` (checked before anything is computed or written).
    """
    from tractive._files import atomic_write, prepare_output_dir, write_json

    out = prepare_output_dir(out_dir, REPORT_FILES, overwrite=overwrite)
    frame, consumption, summary = build_report(charger_efficiency)
    return write_report_files(out, frame, consumption, summary, overwrite, charger_efficiency, atomic_write, write_json)


def write_report_files(out, frame, consumption, summary, overwrite, charger_efficiency, atomic_write, write_json) -> list[Path]:
    def csv_writer(df):
        return lambda fh: df.to_csv(fh, index=False, float_format="%.6g")

    return [
        atomic_write(out / "validation.csv", csv_writer(frame), overwrite=overwrite),
        write_json(summary, out / "validation.json", overwrite=overwrite),
        validation_figure_png(frame, error_statistics(frame), out / "validation.png", overwrite=overwrite, charger_efficiency=charger_efficiency),
        atomic_write(out / "consumption.csv", csv_writer(consumption), overwrite=overwrite),
    ]


def format_text(frame: pd.DataFrame, consumption: pd.DataFrame, summary: dict) -> str:
    lines = [f"Presets against the EPA 2022 test car list (AC = DC / {summary['method']['charger_efficiency']:g})",
             "",
             f"  {'preset':<46} {'cycle':<6} {'DC':>6} {'AC':>6} {'ref AC':>7} {'n':>2} {'error':>7}  {'split':<11} flag"]
    for r in frame.itertuples(index=False):
        lines.append(f"  {r.preset:<46} {r.cycle:<6} {r.predicted_dc_wh_per_km:6.1f} {r.predicted_ac_wh_per_km:6.1f} "
                     f"{r.reference_ac_wh_per_km:7.1f} {r.reference_n:2d} {r.error_pct:+6.1f}%  {r.split:<11} {r.flag or ''}")

    def line(st, label):
        if not st.get("n_points"):
            return f"  |error| {label}: no points"
        return (f"  |error| {label}: mean {st['mean_abs_error_pct']:.1f} %, max {st['max_abs_error_pct']:.1f} % "
                f"({st['max_abs_error_at']}), bias {st['mean_error_pct']:+.1f} %, n = {st['n_points']}")

    s = summary["statistics"]
    for key, label in (("all", "all points"), ("excluding_flagged", "without flagged references")):
        lines.append(line(s[key], label))
    for name, part in s.get("by_split", {}).items():
        for cycle, st in part["by_cycle"].items():
            lines.append(line(st, f"{name}, {cycle}, without flagged"))
    lines += ["", "Consumption of every preset, battery terminal [Wh/km]:", "",
              f"  {'preset':<38} {'udds':>6} {'hwfet':>6} {'wltc3b':>6}"]
    pivot = consumption.pivot(index="preset", columns="cycle", values="predicted_dc_wh_per_km")
    for name, r in pivot.iterrows():
        lines.append(f"  {name:<38} {r['udds']:6.1f} {r['hwfet']:6.1f} {r['wltc_class3b']:6.1f}")
    if "label" in summary:
        from tractive.studies.label import format_label_validation

        lines += ["", format_label_validation(summary["label"])]
    return "\n".join(lines)

