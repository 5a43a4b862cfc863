"""Label figures: what the US and European agencies print, from simulations of their test cycles.

::

    from tractive.studies.label import label_figures
    label = label_figures(load_vehicle("chevrolet_bolt_2017"))
    label["us_combined_mpge"], label["us_label_range_mi"], label["wltp_range_km"]

or ``tractive label --vehicle chevrolet_bolt_2017 [--json]``. Every energy figure is at the wall
(AC) unless its name says ``_dc``; nothing is rounded as the agencies round.

US (EPA, 40 CFR part 600 with SAE J1634)
----------------------------------------
1. **Unadjusted city and highway**: :func:`tractive.simulate` of one UDDS (city) and one HWFET
   (highway) from the full pack; the battery-terminal (DC) consumption is turned into wall energy
   by a charger efficiency, ``AC = DC / eta``, :data:`CHARGER_EFFICIENCY` (0.88) as in
   ``tractive validate`` (FASTSim's ``charger_eff``, the database the presets come from; it stands
   for the whole wall-to-battery path: on-board charger, charging loss in the pack and the car's
   draw while charging; measured wall-to-battery efficiencies are about 0.85-0.90).
2. **Adjusted** (what the label shows): the two-cycle method's derating, unadjusted energy
   divided by 0.7 (the fuel economy multiplied by 0.7), which EPA applies to battery-electric
   vehicles in place of the five-cycle tests when only UDDS and HWFET are run. The five-cycle
   formula (cold-FTP at -7 degC with the heater, SC03 at 35 degC with the A/C, US06) is not
   computed: it would rest on the thermal tables' defaults (FASTSim's Bolt), not on the car.
3. **Combined**: 55 % city, 45 % highway, weighted on energy per distance
   (``kWh/100 mi = 0.55 city + 0.45 highway``; the MPGe is the harmonic mean with the same weights).
4. **MPGe**: ``33.705 kWh per gallon equivalent / (kWh per mile)``.
5. **Label range**: the simple method (SAE J1634's ratio of usable battery energy to consumption,
   without the shortened multi-cycle test itself): ``range = UBE / consumption`` per cycle, times
   0.7, city and highway combined 55/45 harmonically (which is usable energy over the combined
   consumption). The usable energy is the pack's energy between ``soc_min`` and ``soc_max``
   (:attr:`~tractive.vehicle.params.BatteryPack.usable_energy_j`, at the EMF) and the consumption
   the cycle's battery chemical energy per distance (terminal energy plus the pack's internal loss
   at that cycle's currents), i.e. the battery's own accounting of the J1634 ratio of DC energy
   delivered over the depletion to DC energy per mile. The full depletion (``tractive range``)
   gives the unadjusted city range to within about 1 % on the presets.

Europe (WLTP, UN GTR No. 15 / UN Regulation No. 154, EU Regulation 2017/1151 Annex XXI)
-----------------------------------------------------------------------------------------
``wltp_combined_wh_per_km``: WLTC class 3b (the class of every modern car: power-to-mass above
34 W/kg, top speed of the cycle 131 km/h) at the wall through the same charger efficiency (WLTP's
``EC = E_AC / PER``); ``wltp_range_km`` (the pure electric range, ``PER = UBE / EC_DC``): usable
energy over the cycle's battery consumption, no derating.

Performance: ``acceleration_0_60_mph_s``, ``acceleration_0_100_kmh_s``, ``top_speed_kmh`` from
:func:`tractive.chain.performance.run_performance`.

Sources (the method, not numbers to match): US EPA and NHTSA, *Revisions and Additions to Motor
Vehicle Fuel Economy Label*, Final rule, 76 FR 39478 (6 July 2011), with 40 CFR 600.116-12 and
600.210-12; SAE J1634 (2017 and 2021 revisions: the multi-cycle and shortened multi-cycle tests);
UN Regulation No. 154 (WLTP, OJ L 423, 26.11.2021) and Commission Regulation (EU) 2017/1151. The
links are in docs/label.md.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from tractive._checks import check_flag, check_scalar, keyword_hints
from tractive.errors import InfeasibleDemandError, InvalidInputError
from tractive.studies.epa import (CHARGER_EFFICIENCY, KM_PER_MILE, WH_PER_GALLON_GASOLINE_EQUIVALENT, cycle_summary,
                                  load_preset_references, reference_points)
from tractive.studies.epa import check_charger_efficiency
from tractive.studies.range_temperature import without_hvac
from tractive.vehicle.params import Vehicle
from tractive.output.text import format_rows

__all__ = [
    "CHARGER_EFFICIENCY",
    "TWO_CYCLE_FACTOR",
    "CITY_WEIGHT",
    "LABEL_CYCLES",
    "LABEL_KEYS",
    "kwh_per_100mi_to_mpge",
    "label_figures",
    "format_label",
    "load_published_labels",
    "label_validation",
    "format_label_validation",
    "label_table_markdown",
    "acceleration_table_markdown",
]

#: The two-cycle method's derating of the unadjusted fuel economy of a battery-electric vehicle.
TWO_CYCLE_FACTOR = 0.7
#: Weight of the city figure in the combined one (highway: 1 - this).
CITY_WEIGHT = 0.55
#: The cycles of the label: US city, US highway, WLTP.
LABEL_CYCLES = {"city": "udds", "highway": "hwfet", "wltp": "wltc_class3b"}
#: Keys of :func:`label_figures` that every caller may count on.
LABEL_KEYS = (
    "us_unadjusted_city_kwh_per_100mi", "us_unadjusted_highway_kwh_per_100mi", "us_adjusted_city_kwh_per_100mi",
    "us_adjusted_highway_kwh_per_100mi", "us_adjusted_combined_kwh_per_100mi", "us_combined_mpge",
    "us_label_range_mi", "wltp_combined_kwh_per_100km", "wltp_range_km", "acceleration_0_60_mph_s",
    "acceleration_0_100_kmh_s", "top_speed_kmh",
)
_PUBLISHED_FILE = "epa_label_published.csv"


def kwh_per_100mi_to_mpge(kwh_per_100mi: float) -> float:
    """Miles per gallon equivalent of a consumption in kWh per 100 miles (33.705 kWh per gallon)."""
    v = check_scalar("kWh/100 mi", kwh_per_100mi, "kWh/100 mi", gt=0.0)
    return WH_PER_GALLON_GASOLINE_EQUIVALENT / 1000.0 * 100.0 / v


def _kwh_per_100mi(wh_per_km: float) -> float:
    return wh_per_km * KM_PER_MILE / 10.0


@keyword_hints
def label_figures(vehicle: Vehicle, *, charger_efficiency: float = CHARGER_EFFICIENCY, performance: bool = True,
                  cache: dict | None = None) -> dict[str, Any]:
    """The US and WLTP label figures of ``vehicle`` (see the module docstring).

    Parameters
    ----------
    vehicle
        The vehicle, simulated on UDDS, HWFET and WLTC class 3b, each from its full pack
        (``battery.soc_max``, whatever its ``initial_soc``) and with the climate control off (its
        ``[hvac]`` left out, the cabin floating: the tests run so), at its own ambient temperature.
    charger_efficiency
        Wall-to-battery efficiency (0-1], default :data:`CHARGER_EFFICIENCY` (0.88).
    performance
        Add the acceleration and top-speed figures (:func:`~tractive.chain.performance.run_performance`).
    cache
        A mapping shared with :mod:`tractive.studies.epa` that keeps the cycle summaries of
        vehicles already simulated.

    Returns
    -------
    dict
        :data:`LABEL_KEYS` and more: the unadjusted and adjusted city and highway figures in kWh/100 mi
        and MPGe, the adjusted combined kWh/100 mi (and Wh/km), the city, highway and combined label
        range (mi and km), the WLTP figures, the DC and chemical consumptions they come from, the
        usable energy, the constants and the method.
    """
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"vehicle must be a tractive Vehicle, got {type(vehicle).__name__}")
    eta = check_charger_efficiency(charger_efficiency)
    check_flag("performance", performance)
    if cache is not None and not isinstance(cache, dict):
        raise InvalidInputError(f"cache must be a dict (or None), got {type(cache).__name__}")
    b = vehicle.battery
    # the label's tests start from a full pack, whatever SOC the vehicle file starts a run at (a
    # file's initial_soc of 0.5 gave the consumption at half charge, and one near soc_min no label)
    full = vehicle if b.start_soc == b.soc_max else vehicle.replace(**{"battery.initial_soc": b.soc_max})
    if full.hvac is not None:
        # the two-cycle tests run with the climate control off (the 0.7 derating stands for it): a
        # vehicle's [hvac] would heat or cool its cabin through them and raise every figure
        full = without_hvac(full)
    runs = {}
    for key, name in LABEL_CYCLES.items():
        try:
            # not "use on_limit='continue'": a label drives the whole trace
            runs[key] = cycle_summary(full, name, cache, limit_advice="; a label needs the trace followed throughout")
        except InfeasibleDemandError as exc:
            raise InfeasibleDemandError(f"{vehicle.name} cannot drive {name} as the label test does: {exc}") from None
    dc = {k: s["consumption_wh_per_km"] for k, s in runs.items()}
    chem = {k: s["consumption_chemical_wh_per_km"] for k, s in runs.items()}
    for key, value in chem.items():
        if value is None or not value > 0.0:
            raise InvalidInputError(f"{vehicle.name} uses no net energy on {LABEL_CYCLES[key]}: no label figure")
    usable_wh = vehicle.battery.usable_energy_j / 3600.0
    unadj = {k: _kwh_per_100mi(dc[k] / eta) for k in ("city", "highway")}
    adj = {k: v / TWO_CYCLE_FACTOR for k, v in unadj.items()}
    combined = CITY_WEIGHT * adj["city"] + (1.0 - CITY_WEIGHT) * adj["highway"]
    range_km = {k: TWO_CYCLE_FACTOR * usable_wh / chem[k] for k in ("city", "highway")}
    combined_range_km = 1.0 / (CITY_WEIGHT / range_km["city"] + (1.0 - CITY_WEIGHT) / range_km["highway"])
    wltp_wh_per_km = dc["wltp"] / eta
    out: dict[str, Any] = {
        "vehicle": vehicle.name,
        "charger_efficiency": eta,
        "us_unadjusted_city_kwh_per_100mi": unadj["city"],
        "us_unadjusted_highway_kwh_per_100mi": unadj["highway"],
        "us_unadjusted_city_mpge": kwh_per_100mi_to_mpge(unadj["city"]),
        "us_unadjusted_highway_mpge": kwh_per_100mi_to_mpge(unadj["highway"]),
        "us_adjusted_city_kwh_per_100mi": adj["city"],
        "us_adjusted_highway_kwh_per_100mi": adj["highway"],
        "us_adjusted_combined_kwh_per_100mi": combined,
        "us_adjusted_combined_wh_per_km": combined * 10.0 / KM_PER_MILE,
        "us_city_mpge": kwh_per_100mi_to_mpge(adj["city"]),
        "us_highway_mpge": kwh_per_100mi_to_mpge(adj["highway"]),
        "us_combined_mpge": kwh_per_100mi_to_mpge(combined),
        "us_label_range_city_mi": range_km["city"] / KM_PER_MILE,
        "us_label_range_highway_mi": range_km["highway"] / KM_PER_MILE,
        "us_label_range_mi": combined_range_km / KM_PER_MILE,
        "us_label_range_km": combined_range_km,
        "wltp_combined_wh_per_km": wltp_wh_per_km,
        "wltp_combined_kwh_per_100km": wltp_wh_per_km / 10.0,
        "wltp_range_km": usable_wh / chem["wltp"],
        "usable_energy_kwh": usable_wh / 1000.0,
        "city_dc_wh_per_km": dc["city"],
        "highway_dc_wh_per_km": dc["highway"],
        "wltp_dc_wh_per_km": dc["wltp"],
        "city_chemical_wh_per_km": chem["city"],
        "highway_chemical_wh_per_km": chem["highway"],
        "wltp_chemical_wh_per_km": chem["wltp"],
        "two_cycle_factor": TWO_CYCLE_FACTOR,
        "city_weight": CITY_WEIGHT,
        "wh_per_gallon_equivalent": WH_PER_GALLON_GASOLINE_EQUIVALENT,
        "range_method": "simple: usable energy / cycle consumption (battery chemical), x 0.7, 55/45 harmonic",
    }
    if performance:
        from tractive.chain.performance import run_performance

        s = run_performance(vehicle).summary
        out.update({k: s[k] for k in ("acceleration_0_60_mph_s", "acceleration_0_100_kmh_s",
                                      "acceleration_0_60_mph_rollout_s", "acceleration_80_120_kmh_s",
                                      "top_speed_kmh", "top_speed_limit")})
    return out


def format_label(label: dict) -> str:
    """A text report of :func:`label_figures`."""
    def f(x, fmt):
        return "-" if x is None else format(x, fmt)

    rows = [
        ("vehicle", label["vehicle"], ""),
        ("US city / highway, unadjusted", f"{label['us_unadjusted_city_kwh_per_100mi']:.1f} / "
         f"{label['us_unadjusted_highway_kwh_per_100mi']:.1f}", "kWh/100 mi"),
        ("US city / highway / combined, label", f"{label['us_adjusted_city_kwh_per_100mi']:.1f} / "
         f"{label['us_adjusted_highway_kwh_per_100mi']:.1f} / {label['us_adjusted_combined_kwh_per_100mi']:.1f}",
         "kWh/100 mi"),
        ("US city / highway / combined, label", f"{label['us_city_mpge']:.0f} / {label['us_highway_mpge']:.0f} / "
         f"{label['us_combined_mpge']:.0f}", "MPGe"),
        ("US label range", f"{label['us_label_range_mi']:.0f} mi ({label['us_label_range_km']:.0f} km)", ""),
        ("WLTP combined", f"{label['wltp_combined_kwh_per_100km']:.1f}", "kWh/100 km"),
        ("WLTP range", f"{label['wltp_range_km']:.0f}", "km"),
        ("usable energy", f"{label['usable_energy_kwh']:.1f}", "kWh"),
    ]
    if "acceleration_0_60_mph_s" in label:
        rows += [("0-60 mph / 0-100 km/h", f"{f(label['acceleration_0_60_mph_s'], '.1f')} / "
                  f"{f(label['acceleration_0_100_kmh_s'], '.1f')}", "s"),
                 ("top speed", f"{label['top_speed_kmh']:.0f}", "km/h")]
    rows.append(("(at the wall: charger efficiency", f"{label['charger_efficiency']:g})", ""))
    return format_rows(rows)


# -- against published figures ---------------------------------------------------------------------

def load_published_labels() -> pd.DataFrame:
    """Published US label figures of the cars the presets are (``data/reference/epa_label_published.csv``).

    Columns: preset, car, model_year, combined_mpge, city_mpge, highway_mpge, range_mi,
    acceleration_0_60_mph_s, acceleration_source, source (where the label figures were read);
    an empty cell is a figure not found.
    """
    from importlib import resources

    ref = resources.files("tractive") / "data" / "reference" / _PUBLISHED_FILE
    with ref.open("r", encoding="utf-8") as fh:
        frame = pd.read_csv(fh, dtype={"preset": str, "car": str, "source": str, "acceleration_source": str})
    for col in ("car", "source", "acceleration_source"):
        frame[col] = frame[col].fillna("")
    return frame


#: Label figures compared with the EPA test car list, and how the reference is made from its results.
_TEST_CAR_FIGURES = ("us_unadjusted_city_kwh_per_100mi", "us_unadjusted_highway_kwh_per_100mi",
                     "us_adjusted_combined_kwh_per_100mi", "us_combined_mpge")


def _stats(pred: np.ndarray, ref: np.ndarray, presets) -> dict:
    if pred.size == 0:
        return {"n_points": 0}
    err = 100.0 * (pred / ref - 1.0)
    k = int(np.argmax(np.abs(err)))
    return {"n_points": int(pred.size), "mean_abs_error_pct": float(np.mean(np.abs(err))),
            "max_abs_error_pct": float(np.max(np.abs(err))), "max_abs_error_at": str(presets[k]),
            "bias_pct": float(np.mean(err)), "bias": float(np.mean(pred - ref))}


def label_validation(charger_efficiency: float = CHARGER_EFFICIENCY, *, cache: dict | None = None,
                     references: pd.DataFrame | None = None) -> dict[str, Any]:
    """Label figures of every preset with an EPA reference beside the published ones.

    Two references. (1) The EPA 2022 test car list (``preset_references.csv``, as in
    :func:`tractive.studies.epa.run_validation`): its raw city (UDDS) and highway results, taken
    as wall energy, and the label figures the same two-cycle method makes of them (``/ 0.7``,
    55/45). (2) The published label (``epa_label_published.csv``): combined MPGe and range of the
    car the preset is, where found.

    Returns ``{"rows": [...], "statistics": {...}, "published_statistics": {...}, "method": {...}}``;
    each row holds the predicted figures, the references, ``error_pct`` and ``difference`` (predicted
    minus published) of each; statistics give the mean |error|, the maximum, the bias in % and
    in the figure's unit, all points and without the flagged (``reference_suspect``) references.
    """
    from tractive.vehicle.presets import load_vehicle

    eta = check_charger_efficiency(charger_efficiency)
    cache = {} if cache is None else cache
    refs = reference_points() if references is None else references
    published = load_published_labels().set_index("preset")
    rows = []
    for preset in load_preset_references()["preset"]:
        part = refs[refs["preset"] == preset].set_index("cycle")
        label = label_figures(load_vehicle(preset), charger_efficiency=eta, cache=cache, performance=False)
        ref_city = _kwh_per_100mi(float(part.loc["udds", "reference_ac_wh_per_km"]))
        ref_hwy = _kwh_per_100mi(float(part.loc["hwfet", "reference_ac_wh_per_km"]))
        ref_comb = CITY_WEIGHT * ref_city / TWO_CYCLE_FACTOR + (1.0 - CITY_WEIGHT) * ref_hwy / TWO_CYCLE_FACTOR
        reference = dict(zip(_TEST_CAR_FIGURES, (ref_city, ref_hwy, ref_comb, kwh_per_100mi_to_mpge(ref_comb))))
        row: dict[str, Any] = {"preset": preset, "flag": str(part["flag"].iloc[0]),
                               "epa_model": f"{part['epa_make'].iloc[0]} {part['epa_model'].iloc[0]}"}
        for key in _TEST_CAR_FIGURES:
            row[key] = label[key]
            row[f"{key}_test_car_list"] = reference[key]
            row[f"{key}_error_pct"] = 100.0 * (label[key] / reference[key] - 1.0)
        row["us_label_range_mi"] = label["us_label_range_mi"]
        if preset in published.index:
            pub = published.loc[preset]
            row["published_car"] = f"{pub['model_year']} {pub['car']}"
            for key, col in (("us_combined_mpge", "combined_mpge"), ("us_label_range_mi", "range_mi")):
                value = float(pub[col]) if pd.notna(pub[col]) else math.nan
                row[f"{key}_published"] = value
                row[f"{key}_published_error_pct"] = 100.0 * (row[key] / value - 1.0) if value > 0 else math.nan
            row["published_source"] = str(pub["source"])
        rows.append(row)
    frame = pd.DataFrame(rows)
    ok = (frame["flag"] == "").to_numpy()
    stats = {}
    for key in _TEST_CAR_FIGURES:
        pred, ref = frame[key].to_numpy(float), frame[f"{key}_test_car_list"].to_numpy(float)
        stats[key] = {"all": _stats(pred, ref, frame["preset"].to_numpy()),
                      "excluding_flagged": _stats(pred[ok], ref[ok], frame["preset"].to_numpy()[ok])}
    pub_stats = {}
    for key in ("us_combined_mpge", "us_label_range_mi"):
        col = f"{key}_published"
        if col not in frame:
            continue
        have = frame[col].notna().to_numpy()
        pub_stats[key] = _stats(frame[key].to_numpy(float)[have], frame[col].to_numpy(float)[have],
                                frame["preset"].to_numpy()[have])
    method = {
        "charger_efficiency": eta,
        "test_car_list_reference": "EPA 2022 test car list raw UDDS and highway results as wall energy; adjusted "
                                   "= raw / 0.7; combined = 0.55 city + 0.45 highway (kWh/100 mi)",
        "published_reference": f"published label figures, data/reference/{_PUBLISHED_FILE}",
        "error_pct": "100 * (predicted / reference - 1)",
        "bias": "mean of predicted minus reference, in the figure's unit",
    }
    records = [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
               for r in frame.to_dict(orient="records")]  # a figure not published: null in JSON, empty in CSV
    return {"rows": records, "statistics": stats, "published_statistics": pub_stats, "method": method}


def format_label_validation(result: dict) -> str:
    """Text table of :func:`label_validation`."""
    lines = ["Label figures against the EPA 2022 test car list (two-cycle method on its raw results) and the "
             "published label", "",
             f"  {'preset':<38} {'combined kWh/100mi':>18} {'ref':>6} {'error':>7}  {'MPGe':>5} {'label':>5}  "
             f"{'range mi':>8} {'label':>5}  flag"]
    for r in result["rows"]:
        pub_mpge = r.get("us_combined_mpge_published")
        pub_range = r.get("us_label_range_mi_published")
        pub_mpge = math.nan if pub_mpge is None else pub_mpge
        pub_range = math.nan if pub_range is None else pub_range
        lines.append(
            f"  {r['preset']:<38} {r['us_adjusted_combined_kwh_per_100mi']:>18.1f} "
            f"{r['us_adjusted_combined_kwh_per_100mi_test_car_list']:>6.1f} "
            f"{r['us_adjusted_combined_kwh_per_100mi_error_pct']:>+6.1f}%  {r['us_combined_mpge']:>5.0f} "
            f"{'-' if not pub_mpge == pub_mpge else format(pub_mpge, '.0f'):>5}  {r['us_label_range_mi']:>8.0f} "
            f"{'-' if not pub_range == pub_range else format(pub_range, '.0f'):>5}  {r['flag']}")
    st = result["statistics"]["us_adjusted_combined_kwh_per_100mi"]
    for key, text in (("all", "all points"), ("excluding_flagged", "without flagged references")):
        s = st[key]
        lines.append(f"  combined kWh/100 mi, {text}: mean |error| {s['mean_abs_error_pct']:.1f} %, bias "
                     f"{s['bias_pct']:+.1f} % ({s['bias']:+.2f} kWh/100 mi), n = {s['n_points']}")
    for key, unit in (("us_combined_mpge", "MPGe"), ("us_label_range_mi", "mi")):
        s = result["published_statistics"].get(key)
        if s and s["n_points"]:
            lines.append(f"  against the published label, {key}: mean |error| {s['mean_abs_error_pct']:.1f} %, bias "
                         f"{s['bias_pct']:+.1f} % ({s['bias']:+.1f} {unit}), n = {s['n_points']}")
    return "\n".join(lines)


# -- the tables of docs/label.md and docs/performance.md (written by scripts/docs_tables.py) -------------

def _cell(x, fmt: str = ".1f") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def label_table_markdown(result: dict | None = None) -> str:
    """Markdown tables of :func:`label_validation`: predicted beside the EPA figures and the published label."""
    result = label_validation() if result is None else result
    lines = [
        "| preset | city, unadj. | ref | error | highway, unadj. | ref | error | combined, label | ref | error "
        "| MPGe | label MPGe | error | range mi | label range | error |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in result["rows"]:
        name = f"`{r['preset']}`" + (" (flagged)" if r["flag"] else "")
        cells = [name]
        for key in ("us_unadjusted_city_kwh_per_100mi", "us_unadjusted_highway_kwh_per_100mi",
                    "us_adjusted_combined_kwh_per_100mi"):
            cells += [_cell(r[key]), _cell(r[f"{key}_test_car_list"]), _cell(r[f"{key}_error_pct"], "+.1f") + " %"]
        for key in ("us_combined_mpge", "us_label_range_mi"):
            pub = r.get(f"{key}_published")
            err = r.get(f"{key}_published_error_pct")
            cells += [_cell(r[key], ".0f"), _cell(pub, ".0f"), "-" if err is None else _cell(err, "+.1f") + " %"]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", "| figure | reference | points | mean \\|error\\| | max \\|error\\| | bias (predicted - published) |",
              "|---|---|---:|---:|---:|---:|"]
    names = {"us_unadjusted_city_kwh_per_100mi": ("city, unadjusted", "kWh/100 mi"),
             "us_unadjusted_highway_kwh_per_100mi": ("highway, unadjusted", "kWh/100 mi"),
             "us_adjusted_combined_kwh_per_100mi": ("combined, label", "kWh/100 mi"),
             "us_combined_mpge": ("combined MPGe", "MPGe")}
    for key, (text, unit) in names.items():
        for part, which in (("all", "test car list, all"), ("excluding_flagged", "test car list, without flagged")):
            s = result["statistics"][key][part]
            lines.append(f"| {text} | {which} | {s['n_points']} | {s['mean_abs_error_pct']:.1f} % | "
                         f"{s['max_abs_error_pct']:.1f} % ({s['max_abs_error_at']}) | {s['bias_pct']:+.1f} % "
                         f"({s['bias']:+.2f} {unit}) |")
    for key, text, unit in (("us_combined_mpge", "combined MPGe", "MPGe"), ("us_label_range_mi", "label range", "mi")):
        s = result["published_statistics"].get(key, {"n_points": 0})
        if s["n_points"]:
            lines.append(f"| {text} | published label | {s['n_points']} | {s['mean_abs_error_pct']:.1f} % | "
                         f"{s['max_abs_error_pct']:.1f} % ({s['max_abs_error_at']}) | {s['bias_pct']:+.1f} % "
                         f"({s['bias']:+.1f} {unit}) |")
    return "\n".join(lines) + "\n"


def acceleration_table_markdown() -> str:
    """Markdown table of the predicted 0-60 mph times beside the published ones (``epa_label_published.csv``)."""
    from tractive.chain.performance import run_performance
    from tractive.vehicle.presets import load_vehicle

    pub = load_published_labels()
    pub = pub[pub["acceleration_0_60_mph_s"].notna()]
    lines = ["| preset | drive | launch held by | 0-60 mph | from 1 ft rollout | published | error | 0-100 km/h "
             "| top speed km/h |",
             "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    errors, diffs = [], []
    for row in pub.itertuples(index=False):
        s = run_performance(load_vehicle(row.preset)).summary
        t, ref = s["acceleration_0_60_mph_s"], float(row.acceleration_0_60_mph_s)
        errors.append(100.0 * (t / ref - 1.0))
        diffs.append(t - ref)
        lines.append(f"| `{row.preset}` | {s['performance']['driven_axle']} | {s['launch_limit']} | {t:.2f} | "
                     f"{s['acceleration_0_60_mph_rollout_s']:.2f} | {ref:.1f} | {errors[-1]:+.0f} % | "
                     f"{_cell(s['acceleration_0_100_kmh_s'], '.2f')} | {s['top_speed_kmh']:.0f} |")
    err = np.array(errors)
    lines += ["", f"Over the {err.size} presets: mean |error| {np.mean(np.abs(err)):.0f} %, bias "
                  f"{np.mean(err):+.0f} % ({np.mean(diffs):+.2f} s, predicted minus published, without rollout)."]
    return "\n".join(lines) + "\n"
