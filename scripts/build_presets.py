#!/usr/bin/env python
"""Build tractive's vehicle presets and battery-cell data from the project's reference data.

Run once at development time, from anywhere::

    .venv/bin/python scripts/build_presets.py            # write src/tractive/data/{vehicles,battery}
    .venv/bin/python scripts/build_presets.py --check    # only compare; exit 1 if anything differs

It reads ``../shared/data`` (relative to the repository root; ``--shared`` to change) and writes:

- ``src/tractive/data/vehicles/<preset>.toml``: one vehicle file per preset (20 from the FASTSim
  parameter table, plus ``mercedes_c_class_paper``, ``nissan_leaf_2013_measured_cells`` and
  ``bmw_i3_60ah_2014`` from public specifications),
  ``README.md`` (attribution table and every rule for a value the source lacks) and
  ``LICENSE-fastsim-data.txt``;
- ``src/tractive/data/battery/``: the measured Nissan Leaf 2013 cell table, its licence and a
  README.

The package never reads the shared data itself. The output is deterministic: the same input
gives byte-identical files (no dates, sorted file names, floats written by ``repr``). Stale
``*.toml`` files in the vehicles directory are removed.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from tractive.vehicle.params import Vehicle, pack_from_cells, read_vehicle_toml, vehicle_from_dict

REPO = Path(__file__).resolve().parent.parent
DEFAULT_SHARED = REPO.parent / "shared" / "data"
DEFAULT_OUT = REPO / "src" / "tractive" / "data"

FASTSIM_CSV = "vehicles/fastsim_bev_parameters.csv"
FASTSIM_LICENSE = "vehicles/LICENSE-fastsim-data.txt"
CELL_CSV = "battery/nissan_leaf_2013_cell_hppc25C_ocv_r0.csv"
CELL_LICENSE = "battery/LICENSE-nissan-leaf-data.txt"

RAD_PER_S_PER_RPM = 2.0 * math.pi / 60.0

# -- rules for what the FASTSim table does not give (each one is repeated in the README) -------------
GEAR_RATIO = 9.0                   # typical single-speed BEV reduction (about 7.5-10.5)
BASE_SPEED_RPM = 4000.0            # peak torque = peak power / base speed
MAX_SPEED_RPM = 14000.0
REGEN_FADE_SPEED_M_PER_S = 3.0     # approximates FASTSim's logistic regen fade (half near 2.5 m/s)
CELLS_IN_SERIES = 96
CELL_RATED_CAPACITY_AH = 33.1      # rated capacity of the 2013 Leaf cell (resistance-capacity product)
CELL_MEASURED_CAPACITY_AH = 31.23  # measured to 3.0 V in the HPPC test (31.234 Ah in the table)
#: FASTSim's default BEV motor efficiency map, given explicitly by three rows of the same table.
DEFAULT_MOTOR_EFF_MAP = (0.84, 0.86, 0.88, 0.90, 0.91, 0.92, 0.94, 0.95, 0.95, 0.94, 0.93)
#: The power-fraction grid that every row giving one gives.
DEFAULT_POWER_FRACTION_GRID = (0.0, 0.02, 0.04, 0.06, 0.08, 0.10, 0.20, 0.40, 0.60, 0.80, 1.00)
UNLIMITED_BATTERY_KW = 1000.0      # at or above: the source means "no limit" (still written)

#: CSV ``vehicle`` column -> (preset name, human name). Names are lowercase slugs, year last.
FASTSIM_PRESETS = {
    "2017 CHEVROLET Bolt": ("chevrolet_bolt_2017", "2017 Chevrolet Bolt"),
    "2016 CHEVROLET Spark EV": ("chevrolet_spark_ev_2016", "2016 Chevrolet Spark EV"),
    "2016 Leaf 24 kWh": ("nissan_leaf_24kwh_2016", "2016 Nissan Leaf 24 kWh"),
    "2016 Nissan Leaf 30 kWh": ("nissan_leaf_30kwh_2016", "2016 Nissan Leaf 30 kWh"),
    "2016 MITSUBISHI i-MiEV": ("mitsubishi_i_miev_2016", "2016 Mitsubishi i-MiEV"),
    "2016 TESLA Model S60 2WD": ("tesla_model_s60_2wd_2016", "2016 Tesla Model S60 2WD"),
    "2022 Renault Zoe ZE50 R135": ("renault_zoe_ze50_r135_2022", "2022 Renault Zoe ZE50 R135"),
    "2022 Tesla Model 3 RWD": ("tesla_model_3_rwd_2022", "2022 Tesla Model 3 RWD"),
    "2022 Tesla Model Y RWD": ("tesla_model_y_rwd_2022", "2022 Tesla Model Y RWD"),
    "2022 Volvo XC40 Recharge twin": ("volvo_xc40_recharge_twin_2022", "2022 Volvo XC40 Recharge Twin"),
    "2022 Ford F-150 Lightning 4WD": ("ford_f150_lightning_4wd_2022", "2022 Ford F-150 Lightning 4WD"),
    "BYD ATTO 3": ("byd_atto_3_2023", "2023 BYD Atto 3"),
    "2022 MINI Cooper SE Hardtop 2 door": ("mini_cooper_se_hardtop_2_door_2022", "2022 MINI Cooper SE Hardtop 2 Door"),
    "2021 BMW iX xDrive40": ("bmw_ix_xdrive40_2021", "2021 BMW iX xDrive40"),
    "2021 Cupra Born": ("cupra_born_2021", "2021 Cupra Born"),
    "2023 Volvo C40 Recharge": ("volvo_c40_recharge_2023", "2023 Volvo C40 Recharge"),
    "2023 Polestar 2 Long range Dual motor": ("polestar_2_long_range_dual_motor_2023",
                                              "2023 Polestar 2 Long Range Dual Motor"),
    "2022 Renault Megane E-Tech": ("renault_megane_e_tech_2022", "2022 Renault Megane E-Tech"),
    "2024 BYD Dolphin Active": ("byd_dolphin_active_2024", "2024 BYD Dolphin Active"),
    "2024 VinFast VF e34": ("vinfast_vf_e34_2024", "2024 VinFast VF e34"),
}

#: Driven axle of each car as sold (the [performance] table; every other grip and geometry value is
#: the documented default unless a source is given in PRESET_EXTRAS).
DRIVEN_AXLES = {
    "chevrolet_bolt_2017": "front", "chevrolet_spark_ev_2016": "front", "nissan_leaf_24kwh_2016": "front",
    "nissan_leaf_30kwh_2016": "front", "nissan_leaf_2013_measured_cells": "front", "mitsubishi_i_miev_2016": "rear",
    "tesla_model_s60_2wd_2016": "rear", "renault_zoe_ze50_r135_2022": "front", "tesla_model_3_rwd_2022": "rear",
    "tesla_model_y_rwd_2022": "rear", "volvo_xc40_recharge_twin_2022": "all", "ford_f150_lightning_4wd_2022": "all",
    "byd_atto_3_2023": "front", "mini_cooper_se_hardtop_2_door_2022": "front", "bmw_ix_xdrive40_2021": "all",
    "cupra_born_2021": "rear", "volvo_c40_recharge_2023": "all", "polestar_2_long_range_dual_motor_2023": "all",
    "renault_megane_e_tech_2022": "front", "byd_dolphin_active_2024": "front", "vinfast_vf_e34_2024": "front",
}
#: Published values for [performance] and [charging]: preset -> (tables, where they were read).
PRESET_EXTRAS = {
    "chevrolet_bolt_2017": (
        {"charging": {"onboard_charger_power_w": 7200.0, "max_dc_power_w": 55000.0}},
        "7.2 kW on-board charger (CNET review of the 2017 Bolt EV, autorepairstore.com/blog/autos/"
        "2017-chevrolet-bolt-ev-review-cnet/); 55 kW maximum DC rate (InsideEVs charging test of a 2017 Bolt EV, "
        "inkl.com/news/how-long-does-it-take-to-charge-a-chevrolet-bolt-ev)"),
    "mini_cooper_se_hardtop_2_door_2022": (
        {"performance": {"front_weight_fraction": 0.58},
         "charging": {"onboard_charger_power_w": 7400.0, "max_dc_power_w": 50000.0}},
        "58/42 front/rear weight (currentev.com/blog/the-2022-mini-cooper-electric-hatchback-offers-only-110-miles-"
        "of-range-but-it-s-among-the-most-affordable-e-vs); AC up to 7.4 kW and DC up to 50 kW (US specification, "
        "automototale.com/car-reviews/2020-mini-cooper-se-affordable-electric-fun)"),
    "chevrolet_spark_ev_2016": (
        {"performance": {"front_weight_fraction": 0.5}},
        "close to 50/50 weight distribution (Engadget test drive, electric-vehiclenews.com/2013/07/"
        "engadget-test-drive-spark-ev-video.html)"),
    "nissan_leaf_24kwh_2016": (
        {"performance": {"wheelbase_m": 2.7}},
        "wheelbase 106.3 in (topspeed.com/cars/nissan/2016-nissan-leaf-ar171170.html)"),
    "nissan_leaf_30kwh_2016": (
        {"performance": {"wheelbase_m": 2.7}},
        "wheelbase 106.3 in (topspeed.com/cars/nissan/2016-nissan-leaf-ar171170.html)"),
    "nissan_leaf_2013_measured_cells": (
        {"performance": {"wheelbase_m": 2.7}},
        "wheelbase 106.3 in, as the 2016 Leaf (topspeed.com/cars/nissan/2016-nissan-leaf-ar171170.html)"),
    "volvo_xc40_recharge_twin_2022": (
        {"charging": {"max_dc_power_w": 150000.0}},
        "DC fast charging up to 150 kW (timesherald.com/2021/09/15/2022-volvo-xc40-recharge-improves-range-"
        "efficiency/)"),
    "volvo_c40_recharge_2023": (
        {"performance": {"wheelbase_m": 2.703}, "charging": {"max_dc_power_w": 150000.0}},
        "wheelbase 106.4 in (ev-resource.com/reviews/smart-stylish-and-super-fun-reviewing-the-2023-volvo-c40-"
        "recharge); 150 kW DC fast charging (viraltechnologies.net/2022-volvo-c40-recharge)"),
}

LEAF_CELLS_BASE_ROW = "2016 Leaf 24 kWh"
FASTSIM_SOURCE = "NREL FASTSim vehicle database"
FASTSIM_LICENCE = "FASTSim licence, BSD-style (LICENSE-fastsim-data.txt)"
CELL_SOURCE = ("ORNL HPPC test of a 2013 Nissan Leaf cell at 25 degC (doi:10.5281/zenodo.2580327, "
               "via github batterysim/nissan-leaf-data, MIT)")


def clean(x: float) -> float:
    """Round to 12 significant digits: drops binary noise such as 0.9400000000000001."""
    return float(f"{x:.12g}")


# -- inputs --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class CellTable:
    """The measured cell, SOC increasing; the OCV table is extended to SOC 0."""

    ocv_soc: tuple[float, ...]       # with SOC 0 added
    ocv_v: tuple[float, ...]
    r_soc: tuple[float, ...]         # measured points only
    r0_dis_ohm: tuple[float, ...]
    soc_0_ocv_v: float               # the extrapolated value at SOC 0
    measured_soc_min: float
    mean_ocv_v: float                # mean OCV over SOC 0-1 (exact: the table is piecewise linear)
    mean_r0_dis_ohm: float
    mean_r30_dis_ohm: float


def read_cell_table(path: Path) -> CellTable:
    rows = []
    with path.open(newline="", encoding="utf-8") as fh:
        for row in csv.DictReader(fh):
            if row["ocv_v"].strip():          # the last row (SOC 0 at 3.0 V) has no OCV
                rows.append((min(float(row["soc"]), 1.0), float(row["ocv_v"]), float(row["r0_dis_ohm"]),
                             float(row["r_30s_dis_ohm"])))
    rows.sort()
    soc = [r[0] for r in rows]
    ocv = [r[1] for r in rows]
    r0 = [r[2] for r in rows]
    # Extend to SOC 0 along the lowest measured segment (linear extrapolation).
    slope = (ocv[1] - ocv[0]) / (soc[1] - soc[0])
    ocv0 = clean(ocv[0] - soc[0] * slope)
    ocv_soc = (0.0, *soc)
    ocv_v = (ocv0, *ocv)
    mean_ocv = sum(0.5 * (ocv_v[i] + ocv_v[i + 1]) * (ocv_soc[i + 1] - ocv_soc[i]) for i in range(len(ocv_v) - 1))
    return CellTable(ocv_soc=tuple(ocv_soc), ocv_v=tuple(ocv_v), r_soc=tuple(soc), r0_dis_ohm=tuple(r0),
                     soc_0_ocv_v=ocv0, measured_soc_min=soc[0], mean_ocv_v=mean_ocv,
                     mean_r0_dis_ohm=sum(r0) / len(r0), mean_r30_dis_ohm=sum(r[3] for r in rows) / len(rows))


def _num(text: str) -> float | None:
    text = text.strip()
    return float(text) if text else None


def _list(text: str) -> tuple[float, ...] | None:
    text = text.strip()
    return tuple(clean(float(x)) for x in json.loads(text)) if text else None


_LIST_COLUMNS = ("motor_eff_map", "motor_pwr_out_frac_grid")


def read_fastsim(path: Path) -> list[dict]:
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    out = []
    for i, row in enumerate(rows, start=1):
        rec = {k: row[k] if k == "vehicle" else _list(row[k]) if k in _LIST_COLUMNS else _num(row[k]) for k in row}
        rec["row"] = i
        out.append(rec)
    names = [r["vehicle"] for r in out]
    if sorted(names) != sorted(FASTSIM_PRESETS):
        raise SystemExit(f"{path}: rows {sorted(set(names) ^ set(FASTSIM_PRESETS))} do not match FASTSIM_PRESETS")
    return out


# -- presets -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Preset:
    name: str
    vehicle: Vehicle
    source_row: str
    source: str
    licence: str
    notes: str


def _cleaned(d: dict) -> dict:
    return {k: (clean(v) if isinstance(v, float) else tuple(clean(x) for x in v) if isinstance(v, tuple) else v)
            for k, v in d.items()}


def _fastsim_sections(row: dict) -> tuple[dict, list[str]]:
    """Body, transmission, motor, regen and auxiliary tables of a FASTSim row, with the notes."""
    notes = []
    if row["mass_kg_override"] is not None:
        mass = row["mass_kg_override"]
        notes.append("mass: the database's mass override")
    else:
        mass = row["mass_kg_fastsim3_total"]
        notes.append(f"mass: FASTSim 3 total, including its {row['cargo_kg']:g} kg cargo allowance")
    grid = row["motor_pwr_out_frac_grid"]
    eff = row["motor_eff_map"]
    if eff is None:
        eff = DEFAULT_MOTOR_EFF_MAP
        notes.append("motor map: FASTSim's default BEV map (none in the row)")
    if grid is None:
        grid = DEFAULT_POWER_FRACTION_GRID
        notes.append("power-fraction grid: FASTSim's default (none in the row)")
    max_power = row["motor_max_kw"] * 1e3
    sections = {
        "body": {
            "mass_kg": mass,
            "wheel_radius_m": row["wheel_radius_m"],
            "drag_coefficient": row["drag_coef"],
            "frontal_area_m2": row["frontal_area_m2"],
            "rolling_resistance_coefficient": row["wheel_rr_coef"],
            "rotating_mass_factor": 1.0,
            "wheel_inertia_kg_m2": row["wheel_inertia_kg_m2"],
            "wheel_count": int(row["num_wheels"]),
        },
        "transmission": {"gear_ratio": GEAR_RATIO, "efficiency": row["trans_eff"]},
        "motor": {
            "type": "power_fraction_map",
            "max_power_w": max_power,
            "max_torque_n_m": max_power / (BASE_SPEED_RPM * RAD_PER_S_PER_RPM),
            "max_speed_rad_per_s": MAX_SPEED_RPM * RAD_PER_S_PER_RPM,
            "power_fraction": tuple(grid),
            "efficiency_by_power_fraction": tuple(eff),
        },
        "regen": {"max_fraction": row["max_regen"], "fade_speed_m_per_s": REGEN_FADE_SPEED_M_PER_S},
        "auxiliary": {"power_w": row["aux_kw"] * 1e3},
    }
    return {k: _cleaned(v) for k, v in sections.items()}, notes


def _fastsim_source(row: dict) -> str:
    return (f"{FASTSIM_SOURCE}: fastsim_bev_parameters.csv data row {row['row']} (vehicle = '{row['vehicle']}'); "
            f"{FASTSIM_LICENCE}")


_COMMON_ASSUMPTIONS = (
    f"Not in the source, assumed for every FASTSim preset: a single-speed reduction of {GEAR_RATIO}, motor base "
    f"speed {BASE_SPEED_RPM:g} rpm (peak torque = peak power / base speed) and top speed {MAX_SPEED_RPM:g} rpm, "
    f"regeneration fading linearly to zero below {REGEN_FADE_SPEED_M_PER_S:g} m/s, and a {CELLS_IN_SERIES}-cell "
    "series pack with the open-circuit-voltage shape of a measured 2013 Nissan Leaf cell, scaled to the stated "
    "energy, and that cell's resistance-capacity product."
)


def fastsim_preset(row: dict, cell: CellTable) -> Preset:
    name, title = FASTSIM_PRESETS[row["vehicle"]]
    sections, notes = _fastsim_sections(row)
    kwh = row["battery_kwh"]
    capacity = kwh * 1e3 / (CELLS_IN_SERIES * cell.mean_ocv_v)
    resistance = CELLS_IN_SERIES * cell.mean_r0_dis_ohm * CELL_RATED_CAPACITY_AH / capacity
    power = row["battery_max_kw"] * 1e3
    if row["battery_max_kw"] >= UNLIMITED_BATTERY_KW:
        notes.append(f"battery power {row['battery_max_kw']:g} kW in the source: effectively unlimited")
    sections["battery"] = _cleaned({
        "capacity_ah": capacity,
        "soc_min": row["min_soc"],
        "soc_max": row["max_soc"],
        "ocv_soc": cell.ocv_soc,
        "ocv_v": tuple(CELLS_IN_SERIES * v for v in cell.ocv_v),
        "internal_resistance_ohm": resistance,
        "max_discharge_power_w": power,
        "max_charge_power_w": power,
        "cells_in_series": CELLS_IN_SERIES,
    })
    description = (
        f"{title}: battery-electric, {row['motor_max_kw']:g} kW motor, {kwh:g} kWh battery "
        f"(SOC {row['min_soc']:g}-{row['max_soc']:g}); parameters from {FASTSIM_SOURCE}. "
        + "Row-specific: " + "; ".join(notes) + ". " + _COMMON_ASSUMPTIONS
        + " See tractive/data/vehicles/README.md."
    )
    data = {"name": title, "description": description, "source": _fastsim_source(row), **sections}
    return Preset(name=name, vehicle=vehicle_from_dict(data, where=name), source_row=f"row {row['row']}: "
                  f"`{row['vehicle']}`", source=f"{FASTSIM_SOURCE} (`fastsim_bev_parameters.csv`)",
                  licence="FASTSim licence, BSD-style (`LICENSE-fastsim-data.txt`)", notes="; ".join(notes))


def leaf_cells_preset(row: dict, cell: CellTable) -> Preset:
    ns, npar = CELLS_IN_SERIES, 2
    sections, notes = _fastsim_sections(row)
    power = row["battery_max_kw"] * 1e3
    sections["battery"] = _cleaned(pack_from_cells(
        cells_in_series=ns, cells_in_parallel=npar, cell_capacity_ah=CELL_MEASURED_CAPACITY_AH,
        cell_ocv_soc=cell.ocv_soc, cell_ocv_v=cell.ocv_v,
        cell_resistance_soc=cell.r_soc, cell_resistance_ohm=cell.r0_dis_ohm,
        soc_min=0.05, soc_max=0.95, max_discharge_power_w=power, max_charge_power_w=power))
    title = "2013 Nissan Leaf, measured cells"
    description = (
        "2013 Nissan Leaf with a pack of the measured cell: 96 in series, 2 in parallel (the Leaf's 96s2p). "
        "OCV(SOC) is 96 x the measured cell OCV, resistance(SOC) 96/2 x the cell's 0.5 s ohmic resistance on "
        f"discharge, capacity 2 x {CELL_MEASURED_CAPACITY_AH:g} Ah (the cell's capacity measured to 3.0 V), SOC "
        "window 0.05-0.95. Body, transmission efficiency, motor, regeneration and auxiliary load are those of the "
        f"FASTSim '{row['vehicle']}' row (" + "; ".join(notes) + "), with the same assumptions as the FASTSim "
        f"presets: gear ratio {GEAR_RATIO}, base speed {BASE_SPEED_RPM:g} rpm, top speed {MAX_SPEED_RPM:g} rpm, "
        f"regeneration fade {REGEN_FADE_SPEED_M_PER_S:g} m/s. See tractive/data/vehicles/README.md."
    )
    source = f"{_fastsim_source(row)}. Battery: {CELL_SOURCE}, nissan_leaf_2013_cell_hppc25C_ocv_r0.csv"
    data = {"name": title, "description": description, "source": source, **sections}
    return Preset(name="nissan_leaf_2013_measured_cells", vehicle=vehicle_from_dict(data, where="leaf"),
                  source_row=f"row {row['row']}: `{row['vehicle']}` (all but the battery); cell table",
                  source=f"{FASTSIM_SOURCE}; ORNL Leaf cell (`../battery/`)",
                  licence="FASTSim licence (`LICENSE-fastsim-data.txt`); MIT (`../battery/LICENSE-nissan-leaf-data.txt`)",
                  notes="pack of 96s2p measured cells")


#: The paper's car is written by hand in its vehicle file, the one place its constants are (each
#: reasoned there); this script lists it in the README and does not write it.
C_CLASS_FILE = DEFAULT_OUT / "vehicles" / "mercedes_c_class_paper.toml"


def c_class_preset(cell: CellTable) -> Preset:
    """The paper's car, read from its hand-maintained file."""
    return Preset(name="mercedes_c_class_paper", vehicle=read_vehicle_toml(C_CLASS_FILE),
                  source_row="paper Tables 1 and 3; drivetrain reasoned in the file", source="Ramasamy et al.; ORNL Leaf cell",
                  licence="values from a publication; cell data MIT (`../battery/LICENSE-nissan-leaf-data.txt`)",
                  notes="see below")




# == presets built from the EPA 2022 test car list ====================================================
#
# Every value of these presets is either copied from a source (the EPA test of the car, a FASTSim row
# of the same car, or a published figure in scripts/preset_sources.py) or filled by one of the RULES
# below. The README lists the rules; ``provenance.csv`` names, for every key of every preset, which.

from preset_sources import EPA_PRESETS, FAMILIES, SOURCES  # noqa: E402

EPA_CSV = "vehicles/epa_2022_test_car_list_electric.csv"
EPA_PROCEDURES = ("Charge Depleting UDDS", "Charge Depleting Highway")
N_PER_LBF = 4.4482216152605
M_PER_S_PER_MPH = 0.44704
KG_PER_LB = 0.45359237
W_PER_HP = 745.69987158227022       # mechanical horsepower

#: Rules for values the sources do not give. Each is applied in one place below; the text is the README's.
RULES = {
    "R-mass": "body.mass_kg = the EPA equivalent test weight (ETW) of the test rows, lb x 0.45359237; the mean where "
              "the rows differ",
    "R-road-load": "[road_load] a_n, b_n_per_m_per_s, c_n_per_m2_per_s2 = the EPA target coefficients A, B, C of the "
                   "test rows in SI (1 lbf = 4.4482216152605 N, 1 mph = 0.44704 m/s); the mean of the coefficient "
                   "sets of the rows used as the reference where a test vehicle has several (each row counts once, "
                   "as in the reference)",
    "R-power": "motor.max_power_w = the EPA rated horsepower of the test rows x 745.7 W; where that is not a "
               "plausible power (below 60 hp, as the Kona and Niro rows) and a source gives the power, the "
               "source's; otherwise the power of the platform sibling of R-battery-energy (Niro: Kona)",
    "R-base-speed": "motor.max_torque_n_m = max_power_w / base speed, with the base speed of the EPA's generic "
                    "150 kW electric drive unit (ALPHA map package, 2023): 150 kW / 312 N m = 480.8 rad/s "
                    "(4591 rpm); motor.max_speed_rad_per_s = that unit's 15000 rpm; regeneration limits unset "
                    "(equal to the motoring limits)",
    "R-gear": "transmission.gear_ratio = the published ratio where a source gives one, else 9.5, the ratio of the "
              "EPA's generic 150 kW electric drive unit",
    "R-gearbox": "a car with a published two-speed gearbox (Porsche Taycan; Audi e-tron GT, whose gearbox is the "
                 "Taycan's) has transmission.gear_ratios = the published ratios (first gear first), "
                 "gear_efficiencies = the R-trans-eff value for each gear, and shift_rule = best_efficiency: in the "
                 "Normal mode a test is driven in, second gear is prioritized and first gear is used when demanded "
                 "(taycan_shift, taycan_gearbox), which the rule approximates by taking, at every step, the gear that "
                 "draws the least battery power within the motor's limits; the front axle's single ratio (8.05, "
                 "equal to second gear) is not modelled separately (one equivalent motor, R-motor-type)",
    "R-trans-eff": "transmission.efficiency = 0.98, the value of 18 of the 20 FASTSim rows",
    "R-wheel": "body.wheel_radius_m = the rolling radius of the published tyre where a source gives the model's "
               "tyre sizes (R-tyre), else the FASTSim row's where the preset has one, else 0.35 m (the rolling radius "
               "of a 235/55 R19 or 255/45 R20 tyre, typical of these cars); body.wheel_inertia_kg_m2 = 0.815 "
               "(FASTSim's value in every row) for each driven wheel (wheel_count 2 or 4: the wheels the "
               "dynamometer turns); body.rotating_mass_factor = 1",
    "R-tyre": "the tyre of a preset: of the sizes the source lists for the model, the one of the rim size the "
              "EPA model name gives (Model S Plaid 19 and 21 in), else the smallest rim (the standard fitment of the "
              "base trim; the source's trim where it names one, as the Mach-E's); the rear tyre where front and rear "
              "differ (the rear axle carries the primary motor of every such car here); rolling radius = unloaded "
              "radius (rim diameter / 2 + width x aspect ratio) x 0.98, the factor of the i3 preset (a radial tyre "
              "rolls at 97-98 % of its unloaded radius)",
    "R-motor-type": "the motor type (PMSM, induction, separately excited) a source gives, else PMSM (the type of "
                    "most sourced cars); all-wheel-drive cars are one equivalent motor of the primary motor's "
                    "type, rated at the car's total power",
    "R-motor-map": "motor.type = speed_torque_map; the map is the loss model of the motor type "
                   "(motor_loss_w) evaluated on a fixed grid of speed and torque fractions: efficiency = shaft "
                   "power / (shaft power + loss); at zero speed or torque, where the efficiency is undefined, the "
                   "value of the next grid point",
    "R-inverter": "motor.converter_efficiency and the constant c_0 of the motor map, by the candidate of "
                  "INVERTER_DEFAULT (see the README: chosen on the development half). `lumped`: the map is of motor and "
                  "inverter together (c_0 stands for the inverter) and the converter efficiency is 1. `split_*`: the map "
                  "is the motor's alone (no c_0) and the converter efficiency is the inverter's: 0.995 for a "
                  "silicon-carbide MOSFET inverter (Lucid's published 99.5 %, lucid_inverter) where a source says the "
                  "car's primary drive unit has one (Tesla Model 3 and Model Y, tesla_sic, tesla_my_drive_unit; Lucid "
                  "Air, lucid_inverter; the E-GMP cars' rear axle, egmp_sic), else a silicon IGBT inverter, lower by the "
                  "published drive-cycle gain of SiC over Si IGBT (sic_gain: 3-5 %; egmp_sic: 5 % more range): 0.965 or "
                  "0.945; all-wheel-drive cars take the primary (rear) axle's inverter, as the motor type (R-motor-type)",
    "R-battery-energy": "pack energy: the source's gross and usable kWh; with only one of them the other follows "
                        "from the median usable/gross ratio of the sourced pairs; with neither, the pack of the "
                        "nearest sourced car of the same family or platform sibling (Polestar 2 single motor: the "
                        "dual motor's FASTSim row, the same 78 kWh battery by polestar2_single). A variant's own "
                        "published pack comes first, then its FASTSim row, then its family's (the Model 3 RWD has "
                        "its own LFP pack, not the Long Range's; the Model Y RWD has no published pack at hand and "
                        "takes its FASTSim row)",
    "R-battery-cells": "cells in series: the published count where a source gives one, else 96 for a pack of "
                       "the 400-V class, 192 for the 800-V class (voltage from the source; 400-V class where none "
                       "is given); OCV(SOC) = cells x the cell OCV of R-chemistry; capacity_ah "
                       "= gross kWh / (cells x mean cell OCV); SOC window centred, its width the usable/gross "
                       "ratio; internal resistance from the Leaf cell's resistance-capacity product, as for the "
                       "FASTSim presets",
    "R-chemistry": "the cell's OCV(SOC) by chemistry: where a source says the pack is LFP (lithium iron "
                   "phosphate: the Model 3 RWD, m3_lfp_pack, m3_lfp_cells), the published pseudo-OCV of a "
                   "LiFePO4/graphite cell (lfp_ocv: Lithium Werks APR18650M1B, 2.01-3.60 V, mean 3.2683 V, flat "
                   "near 3.28-3.35 V over SOC 0.3-0.98); every other pack the measured Leaf cell's OCV (the "
                   "NMC/layered-oxide curve, mean 3.88805 V)",
    "R-battery-power": "battery.max_discharge_power_w = battery.max_charge_power_w = motor.max_power_w / 0.9, so "
                       "that the motor, not the battery, limits (the published DC charging power goes into "
                       "[charging], R-charging; DC charging is limited by the smaller of the two)",
    "R-charging": "[charging] onboard_charger_power_w and max_dc_power_w = the published AC and DC charging powers "
                  "where a source gives them (the table is left out where none is published); the other keys of "
                  "the table are the vehicle file's documented defaults",
    "R-regen": "regen.max_fraction, regen.fade_speed_m_per_s, regen.max_deceleration_m_per_s2: the braking of "
               "REGEN_DEFAULT (see the README: chosen on the development half of the validation from measured or "
               "published braking)",
    "R-aux": "auxiliary.power_w: AUX_DEFAULT (see the README: from the dynamometer runs' or the road trips' "
             "standstill power or a published value, chosen on the development half)",
}

#: Braking defaults (candidates documented in the README; the choice is made on the development half only).
REGEN_CANDIDATES = {
    "measured_car": {"max_fraction": 1.0, "fade_speed_m_per_s": 4.3, "max_deceleration_m_per_s2": 0.9},
    "audi_e_tron_published": {"max_fraction": 1.0, "fade_speed_m_per_s": 10.0 / 3.6,
                              "max_deceleration_m_per_s2": 0.3 * 9.80665},
    # the BMW i3's braking fitted on its eight road trips (`tractive calibrate --measured real_driving/*.csv
    # --base bmw_i3_60ah_2014`, every default: share 0.970, blending 1.52 m/s^2, fade 3.96 m/s)
    "i3_trips_fitted": {"max_fraction": 0.97, "fade_speed_m_per_s": 3.96, "max_deceleration_m_per_s2": 1.52},
}
REGEN_DEFAULT = "measured_car"
#: The BMW i3's 12 V and control load, measured on its summer road trips (real_driving/, the development data):
#: the median, over every second at standstill (below 0.5 km/h, and for two seconds either side) of the
#: summer trips (tripa*), of the battery power less the logged heater and A/C power; ``trips_standstill_w``
#: computes it from the trips and ``build`` checks it against this value.
I3_TRIPS_STANDSTILL_W = 353.0
I3_TRIPS_STANDSTILL_SECONDS = 667
AUX_CANDIDATES = {"measured_car_standstill": 0.0, "fastsim_rows": 250.0, "i3_trips_standstill": I3_TRIPS_STANDSTILL_W}
AUX_DEFAULT = "i3_trips_standstill"
REAL_DRIVING_DIR = "real_driving"


def trips_standstill_w(folder: Path) -> tuple[float, int]:
    """Median battery power less heater and A/C power [W] at standstill over the summer trips in ``folder``,
    and the number of seconds it is taken over."""
    values = []
    for path in sorted(folder.glob("bmw_i3_tripa*.csv")):
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        still = [float(r["speed_kmh"]) < 0.5 for r in rows]
        for i in range(2, len(rows) - 2):
            if all(still[i - 2:i + 3]):
                r = rows[i]
                values.append(float(r["battery_power_w"]) - float(r["heating_power_w"]) - float(r["aircon_power_w"]))
    if not values:
        raise SystemExit(f"{folder}: no summer trip with standstill seconds")
    return _median(values), len(values)

BASE_SPEED_RAD_S = 150e3 / 312.0
EPA_MAX_SPEED_RAD_S = 15000.0 * RAD_PER_S_PER_RPM
DEFAULT_GEAR = 9.5
EPA_TRANS_EFF = 0.98
DEFAULT_WHEEL_RADIUS_M = 0.35
ROLLING_RADIUS_FACTOR = 0.98         # rolling / unloaded radius of a radial tyre (as the i3 preset)
GEARBOX_SHIFT_RULE = "best_efficiency"
WHEEL_INERTIA_KG_M2 = 0.815
DEFAULT_MOTOR = "pmsm"
PLAUSIBLE_HP = 60.0
BATTERY_POWER_MARGIN = 0.9

#: One loss model per motor type, P_loss = P_rated * (c_cu x^2 + c_fe y^1.5 + c_w y^3 + c_0 + type term),
#: x = torque / rated torque (max_torque_n_m), y = speed / base speed. The terms: copper (stator and, for the
#: induction motor, rotor) with the square of torque; iron (hysteresis and eddy current) with speed^1.5;
#: windage and friction with speed^3; a constant (inverter switching, control); for the induction motor the
#: magnetising current's copper loss, constant up to base speed and falling with the flux (1/y^2) above it;
#: for the separately excited motor the rotor's field loss, (0.25 + 0.75 x)^2 (excitation rising with torque)
#: and falling with the flux above base speed. Loss terms and their speed and torque dependence: Roshandel et
#: al., "Losses in Efficiency Maps of Electric Vehicles: An Overview", Energies 14 (2021); the form is that of
#: Larminie and Lowry, Electric Vehicle Technology Explained, sec. 7.3 (as tractive's loss_model motor).
MOTOR_LOSS_COEFFICIENTS = {
    "pmsm": {"c_cu": 0.035, "c_fe": 0.006, "c_w": 0.0015, "c_0": 0.004},
    "induction": {"c_cu": 0.050, "c_fe": 0.006, "c_w": 0.0015, "c_0": 0.004, "c_mag": 0.006},
    "eesm": {"c_cu": 0.035, "c_fe": 0.004, "c_w": 0.0015, "c_0": 0.004, "c_field": 0.010},
}
MOTOR_TYPE_NAMES = {"pmsm": "permanent-magnet synchronous", "induction": "induction",
                    "eesm": "separately (electrically) excited synchronous"}
#: Reference unit of the no-load losses: the EPA's generic 150 kW electric drive unit.
REFERENCE_POWER_W = 150e3
#: Candidates for the scaling of the no-load losses with rated power, (exponent s, magnitude m, per drive
#: unit): proportional to power (s = 1), to its square root, or those of the 150 kW unit whatever the power
#: (s = 0); each at the coefficients above (m = 1) and at half of them; for the car as one unit (False).
NOLOAD_SCALING = {"proportional": (1.0, 1.0, False), "square_root": (0.5, 1.0, False),
                  "reference_unit": (0.0, 1.0, False), "proportional_half": (1.0, 0.5, False),
                  "square_root_half": (0.5, 0.5, False), "reference_unit_half": (0.0, 0.5, False)}
#: The same candidates per drive unit (rule R-drive-units): a car with n drive units has n sets of no-load
#: losses (each unit's rotor, bearings, gear mesh and inverter turn or idle whether it gives torque or not),
#: each of a unit of P / n, ``P_nl = n x 150 kW x (P / (n x 150 kW))^s x m``; a car with one unit is as above.
NOLOAD_SCALING.update({f"{k}_per_drive_unit": (s_exp, m, True) for k, (s_exp, m, _) in list(NOLOAD_SCALING.items())})
NOLOAD_DEFAULT = "reference_unit_half"
#: The inverter (rule R-inverter). ``lumped``: the map is of motor and inverter together (the constant c_0
#: stands for the inverter) and motor.converter_efficiency = 1, whatever the semiconductor. The others split
#: the inverter out: the map is the motor's alone (the loss model without c_0) and motor.converter_efficiency
#: is the inverter's drive-cycle efficiency by semiconductor: a silicon-carbide MOSFET inverter (where a source
#: says the car's primary drive unit has one) at Lucid's published 99.5 % (lucid_inverter), a silicon IGBT
#: inverter (every other car) that much lower by the published drive-cycle gain of SiC over Si IGBT: 3 or 5
#: points (sic_gain: 3-5 %; egmp_sic: SiC at the rear axle gave the E-GMP cars 5 % more range).
SIC_INVERTER_EFFICIENCY = 0.995
INVERTER_CANDIDATES = {"lumped": None,
                       "split_sic_gain_3": {"sic": SIC_INVERTER_EFFICIENCY, "si_igbt": SIC_INVERTER_EFFICIENCY - 0.03},
                       "split_sic_gain_5": {"sic": SIC_INVERTER_EFFICIENCY, "si_igbt": SIC_INVERTER_EFFICIENCY - 0.05}}
INVERTER_DEFAULT = "split_sic_gain_5"
#: The drive unit's drag in the road load (rule R-motor-map). The EPA target coefficients come from a coast-down
#: on the road in neutral, with the motor turning and its inverter off: the drag the spinning drive unit puts on
#: the car at zero torque is already in A, B and C. ``added``: the map's loss at zero torque is added on top of
#: the road load; ``in_road_load``: the map's loss is the loss over that drag (the loss model minus the part
#: present with the inverter off: windage and friction for every type, and the magnets' iron loss of a
#: permanent-magnet motor; the induction motor's and the separately excited motor's iron loss need the
#: excitation the inverter provides, the constant c_0 and the magnetising or field loss likewise).
DRAG_CANDIDATES = {"added": False, "in_road_load": True}
DRAG_DEFAULT = "added"
DEFAULT_INVERTER = "si_igbt"
INVERTER_NAMES = {"sic": "silicon-carbide MOSFET", "si_igbt": "silicon IGBT"}


def inverter_efficiency(semiconductor: str, candidate: str | None = None) -> float:
    """motor.converter_efficiency of an inverter of that semiconductor under an R-inverter candidate."""
    table = INVERTER_CANDIDATES[INVERTER_DEFAULT if candidate is None else candidate]
    return 1.0 if table is None else clean(table[semiconductor])


def inverter_in_map(candidate: str | None = None) -> bool:
    """Whether the motor map carries the inverter's constant loss c_0 (the ``lumped`` candidate)."""
    return INVERTER_CANDIDATES[INVERTER_DEFAULT if candidate is None else candidate] is None
MAP_SPEED_FRACTIONS = (0.0, 0.01, 0.02, 0.04, 0.07, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
MAP_TORQUE_FRACTIONS = (0.0, 0.01, 0.02, 0.04, 0.07, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)


def drive_units(drive: str) -> int:
    """Number of drive units (rule R-drive-units) from the EPA row's drive system: one for a 2-wheel drive,
    two (one per axle) for 4-wheel, all-wheel or part-time 4-wheel drive."""
    return 1 if drive.strip().startswith("2-Wheel") else 2


def motor_loss_w(motor: str, power_w: float, speed_rad_s: float, torque_n_m: float, base_speed_rad_s: float,
                 noload=None, with_inverter: bool | None = None, drag: str | None = None, units: int = 1) -> float:
    """Loss of the motor type's model [W] at a shaft operating point (the one loss model per type).

    The torque-dependent copper term scales with the rated power (``P c_cu x^2``: the same loss fraction at
    the same fraction of rated torque); the no-load terms (iron, windage, constant, magnetising or field
    loss) are those of the 150 kW reference unit scaled by ``(P / 150 kW)^s`` and a magnitude ``m``
    (``NOLOAD_SCALING``: the exponent and magnitude chosen on the development half, see the README).
    ``with_inverter`` False leaves out the constant c_0, which stands for the inverter when the map is of
    motor and inverter together (rule R-inverter; default: as INVERTER_DEFAULT). ``drag`` (a DRAG_CANDIDATES
    key, default DRAG_DEFAULT) ``in_road_load`` leaves out the drag present with the inverter off, which the
    coast-down road load already holds. ``units``: the car's drive units, for a per-unit candidate
    (R-drive-units; the copper term is the same for any split of the torque between like units).
    """
    s_exp, magnitude, per_unit = NOLOAD_SCALING[NOLOAD_DEFAULT] if noload is None else noload
    n = units if per_unit else 1
    if with_inverter is None:
        with_inverter = inverter_in_map()
    c = MOTOR_LOSS_COEFFICIENTS[motor]
    x = torque_n_m / (power_w / base_speed_rad_s)
    y = speed_rad_s / base_speed_rad_s
    flux = min(1.0, 1.0 / (y * y)) if y > 0 else 1.0
    p_noload = n * REFERENCE_POWER_W * (power_w / (n * REFERENCE_POWER_W)) ** s_exp * magnitude
    drag_in_road_load = DRAG_CANDIDATES[DRAG_DEFAULT if drag is None else drag]
    iron = 0.0 if drag_in_road_load and motor == "pmsm" else c["c_fe"] * y**1.5
    windage = 0.0 if drag_in_road_load else c["c_w"] * y**3
    frac = iron + windage + (c["c_0"] if with_inverter else 0.0)
    if motor == "induction":
        frac += c["c_mag"] * flux
    elif motor == "eesm":
        frac += c["c_field"] * (0.25 + 0.75 * min(x, 1.0)) ** 2 * flux
    return power_w * c["c_cu"] * x * x + p_noload * frac


def motor_map(motor: str, power_w: float, max_speed: float, max_torque: float, base_speed: float, noload=None,
              with_inverter: bool | None = None, drag: str | None = None, units: int = 1):
    """Speed axis, torque axis and efficiency table of a motor type's loss model."""
    speeds = [max_speed * f for f in MAP_SPEED_FRACTIONS]
    torques = [max_torque * f for f in MAP_TORQUE_FRACTIONS]
    table = []
    for i, w in enumerate(speeds):
        row = []
        for j, t in enumerate(torques):
            ww = speeds[1] if i == 0 else w
            tt = torques[1] if j == 0 else t
            shaft = ww * tt
            row.append(clean(shaft / (shaft + motor_loss_w(motor, power_w, ww, tt, base_speed, noload, with_inverter, drag,
                                                                   units))))
        table.append(tuple(row))
    return tuple(clean(x) for x in speeds), tuple(clean(x) for x in torques), tuple(table)


def read_epa(path: Path) -> list[dict]:
    with path.open(newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _epa_rows(epa: list[dict], spec: dict) -> list[dict]:
    rows = [r for r in epa if r["make"] == spec["epa_make"] and r["model"] == spec["epa_model"]
            and r["test_vehicle_id"] == spec["epa_test_vehicle_id"] and r["test_procedure"] in EPA_PROCEDURES
            and r["rnd_adj_fe_raw"].strip()]
    if not rows:
        raise SystemExit(f"{spec['name']}: no EPA rows for {spec['epa_make']} / {spec['epa_model']} / "
                         f"{spec['epa_test_vehicle_id']}")
    return rows


def _value(spec: dict, key: str):
    """(value, source key) from the preset, else its family, else None."""
    if key in spec["values"]:
        return spec["values"][key]
    return FAMILIES[spec["family"]].get(key)


def _median(xs):
    xs = sorted(xs)
    n = len(xs)
    return xs[n // 2] if n % 2 else 0.5 * (xs[n // 2 - 1] + xs[n // 2])


def usable_ratio() -> float:
    """Median usable/gross ratio of the packs for which a source gives both (rule R-battery-energy)."""
    pairs = set()
    for spec in EPA_PRESETS:
        g, u = _value(spec, "battery_kwh"), _value(spec, "usable_kwh")
        if g and u:
            pairs.add((g[0], u[0]))
    return _median([u / g for g, u in pairs])


PACK_SIBLINGS = {"tesla_model_x": "tesla_model_s_long_range_2022", "niro": "hyundai_kona_electric_2022",
                 "q4": "volkswagen_id4_awd_pro_2022", "etron_gt": "porsche_taycan_4s_performance_battery_plus_2022",
                 "polestar2": "polestar_2_long_range_dual_motor_2023"}


@dataclass
class Provenance:
    rows: list

    def add(self, preset: str, keys, origin: str) -> None:
        for k in ([keys] if isinstance(keys, str) else keys):
            self.rows.append((preset, k, origin))


def _pack(spec: dict, fastsim_by_name: dict, ratio: float, seen=()) -> tuple[float, float, str]:
    """Gross kWh, usable kWh and their origin."""
    row = fastsim_by_name.get(spec["values"].get("fastsim_row"))
    own = [spec["values"].get(k) for k in ("battery_kwh", "usable_kwh")]
    g, u = _value(spec, "battery_kwh"), _value(spec, "usable_kwh")
    if row is not None and own == [None, None]:
        return row["battery_kwh"], row["battery_kwh"] * (row["max_soc"] - row["min_soc"]), \
            f"source:fastsim battery_kwh, min_soc, max_soc (row {row['row']})"
    if g and u:
        return g[0], u[0], f"source:{g[1]}; source:{u[1]}"
    if g:
        return g[0], g[0] * ratio, f"source:{g[1]}; rule:R-battery-energy"
    if u:
        return u[0] / ratio, u[0], f"source:{u[1]}; rule:R-battery-energy"
    sibling = PACK_SIBLINGS.get(spec["family"])
    if sibling is None or sibling in seen:
        raise SystemExit(f"{spec['name']}: no pack energy and no sibling")
    other = next(s for s in EPA_PRESETS if s["name"] == sibling)
    gg, uu, _ = _pack(other, fastsim_by_name, ratio, seen + (sibling,))
    same = _value(spec, "same_pack")
    return gg, uu, (f"source:{same[1]}; " if same else "") + f"rule:R-battery-energy ({sibling})"


def tyre_rolling_radius_m(size: str) -> float:
    """Rolling radius [m] of a tyre size such as ``255/45R19`` (or ``265/35ZR21``): rule R-tyre."""
    width, rest = size.split("/")
    aspect, rim = rest.replace("ZR", "R").split("R")
    unloaded = float(rim) * 0.0254 / 2.0 + float(width) / 1000.0 * float(aspect) / 100.0
    return unloaded * ROLLING_RADIUS_FACTOR


def preset_tyre(spec: dict) -> tuple[str, str] | None:
    """(tyre size, source key) of a preset by rule R-tyre, or None where no source gives the model's tyres."""
    tyres = _value(spec, "tyres")
    if not tyres:
        return None
    sizes, source = tyres
    rim = _value(spec, "tyre_rim_in")
    chosen = sizes[rim[0]] if rim else sizes[min(sizes)]
    return chosen[-1], source


def epa_preset(spec: dict, epa: list[dict], fastsim_by_name: dict, cell: CellTable, prov: Provenance) -> Preset:
    name = spec["name"]
    rows = _epa_rows(epa, spec)
    n = len(rows)
    etw_lb = sum(float(r["etw_lb"]) for r in rows) / n
    a = sum(float(r["target_A_lbf"]) for r in rows) / n * N_PER_LBF
    b = sum(float(r["target_B_lbf_per_mph"]) for r in rows) / n * N_PER_LBF / M_PER_S_PER_MPH
    c = sum(float(r["target_C_lbf_per_mph2"]) for r in rows) / n * N_PER_LBF / M_PER_S_PER_MPH**2
    mass = etw_lb * KG_PER_LB
    prov.add(name, "body.mass_kg", "source:epa etw_lb; rule:R-mass")
    prov.add(name, ["road_load.a_n", "road_load.b_n_per_m_per_s", "road_load.c_n_per_m2_per_s2"],
             "source:epa target_A_lbf, target_B_lbf_per_mph, target_C_lbf_per_mph2; rule:R-road-load")
    hp = float(rows[0]["rated_hp"])
    drive = rows[0]["drive"]
    awd = not drive.startswith("2-Wheel")
    override = _value(spec, "power_kw")
    if hp >= PLAUSIBLE_HP:
        power = hp * W_PER_HP
        prov.add(name, "motor.max_power_w", "source:epa rated_hp; rule:R-power")
    elif override:
        power = override[0] * 1e3
        prov.add(name, "motor.max_power_w", f"source:{override[1]}; rule:R-power")
    else:
        sib = next(x for x in EPA_PRESETS if x["name"] == PACK_SIBLINGS[spec["family"]])
        sib_power = _value(sib, "power_kw")
        power = sib_power[0] * 1e3
        prov.add(name, "motor.max_power_w", f"source:{sib_power[1]} ({sib['name']}); rule:R-power")
    mtype = _value(spec, "motor")
    motor = mtype[0] if mtype else DEFAULT_MOTOR
    prov.add(name, ["motor.type", "motor.map_speed_rad_per_s", "motor.map_torque_n_m", "motor.map_efficiency"],
             (f"source:{mtype[1]}; " if mtype else "") + "rule:R-motor-type; rule:R-motor-map")
    torque = power / BASE_SPEED_RAD_S
    prov.add(name, ["motor.max_torque_n_m", "motor.max_speed_rad_per_s"], "rule:R-base-speed")
    speeds, torques, table = motor_map(motor, power, EPA_MAX_SPEED_RAD_S, torque, BASE_SPEED_RAD_S,
                                       units=drive_units(drive))
    prov.add(name, "motor.efficiency_scale", "rule:R-motor-map (1)")
    semi = _value(spec, "inverter")
    semiconductor = semi[0] if semi else DEFAULT_INVERTER
    converter = inverter_efficiency(semiconductor)
    parts = ([f"source:{semi[1]}"] if semi else []) + ([] if inverter_in_map() else [
        "source:lucid_inverter", "source:sic_gain", "source:egmp_sic"]) + [f"rule:R-inverter ({INVERTER_DEFAULT})"]
    prov.add(name, "motor.converter_efficiency", "; ".join(dict.fromkeys(parts)))
    gear = _value(spec, "gear_ratio")
    gearbox = _value(spec, "gear_ratios")
    if gearbox:
        transmission = {"gear_ratios": tuple(gearbox[0]), "gear_efficiencies": (EPA_TRANS_EFF,) * len(gearbox[0]),
                        "shift_rule": GEARBOX_SHIFT_RULE}
        prov.add(name, "transmission.gear_ratios", f"source:{gearbox[1]}; rule:R-gearbox")
        prov.add(name, "transmission.gear_efficiencies", "rule:R-trans-eff; rule:R-gearbox")
        prov.add(name, "transmission.shift_rule", "source:taycan_shift; source:taycan_gearbox; rule:R-gearbox")
    else:
        transmission = {"gear_ratio": gear[0] if gear else DEFAULT_GEAR, "efficiency": EPA_TRANS_EFF}
        prov.add(name, "transmission.gear_ratio", (f"source:{gear[1]}; " if gear else "") + "rule:R-gear")
        prov.add(name, "transmission.efficiency", "rule:R-trans-eff")
    row = fastsim_by_name.get(spec["values"].get("fastsim_row"))
    tyre = preset_tyre(spec)
    if tyre:
        radius = tyre_rolling_radius_m(tyre[0])
        prov.add(name, "body.wheel_radius_m", f"source:{tyre[1]} ({tyre[0]}); rule:R-tyre; rule:R-wheel")
    else:
        radius = row["wheel_radius_m"] if row else DEFAULT_WHEEL_RADIUS_M
        prov.add(name, "body.wheel_radius_m", (f"source:fastsim wheel_radius_m (row {row['row']}); " if row else "")
                 + "rule:R-wheel")
    prov.add(name, ["body.rotating_mass_factor", "body.wheel_inertia_kg_m2", "body.wheel_count",
                    "body.extra_force_n", "body.rolling_resistance_speed_coefficient_s_per_m"],
             "source:epa drive; rule:R-wheel (extra force 0, no Cr1: the coast-down B is the speed term)")
    ratio = usable_ratio()
    gross, usable, pack_origin = _pack(spec, fastsim_by_name, ratio)
    volt = _value(spec, "voltage_v")
    chem = _value(spec, "chemistry")
    lfp = bool(chem) and chem[0] == "lfp"
    cell_soc, cell_ocv = (LFP_OCV_SOC, LFP_OCV_V) if lfp else (cell.ocv_soc, cell.ocv_v)
    count = _value(spec, "cells_in_series")
    ns = count[0] if count else (192 if volt and volt[0] >= 600.0 else 96)
    capacity = gross * 1e3 / (ns * _mean_ocv(cell_soc, cell_ocv))
    width = min(usable / gross, 1.0)
    soc_min = (1.0 - width) / 2.0
    resistance = ns * cell.mean_r0_dis_ohm * CELL_RATED_CAPACITY_AH / capacity
    bpower = power / BATTERY_POWER_MARGIN
    prov.add(name, ["battery.capacity_ah", "battery.soc_min", "battery.soc_max"],
             pack_origin + "; rule:R-battery-cells")
    prov.add(name, "battery.cells_in_series", (f"source:{count[1]}; " if count else "")
             + (f"source:{volt[1]}; " if volt and not count else "") + "rule:R-battery-cells")
    prov.add(name, ["battery.ocv_soc", "battery.ocv_v"],
             f"source:{chem[1]}; source:lfp_ocv; rule:R-chemistry" if lfp
             else "rule:R-chemistry; rule:R-battery-cells; source:ORNL Leaf cell (../battery/)")
    prov.add(name, "battery.internal_resistance_ohm", "rule:R-battery-cells; source:ORNL Leaf cell (../battery/)")
    prov.add(name, ["battery.max_discharge_power_w", "battery.max_charge_power_w"], "rule:R-battery-power")
    regen = REGEN_CANDIDATES[REGEN_DEFAULT]
    prov.add(name, ["regen.max_fraction", "regen.fade_speed_m_per_s", "regen.max_deceleration_m_per_s2"],
             f"rule:R-regen ({REGEN_DEFAULT})")
    prov.add(name, "auxiliary.power_w", f"rule:R-aux ({AUX_DEFAULT})")
    prov.add(name, ["ambient.wind_speed_m_per_s", "ambient.gravity_m_per_s2"], "rule:defaults (still air, 9.81)")
    wheels = 4 if awd else 2
    sections = {
        "body": {"mass_kg": mass, "wheel_radius_m": radius, "rotating_mass_factor": 1.0,
                 "wheel_inertia_kg_m2": WHEEL_INERTIA_KG_M2, "wheel_count": wheels},
        "road_load": {"a_n": a, "b_n_per_m_per_s": b, "c_n_per_m2_per_s2": c},
        "transmission": transmission,
        "motor": {"type": "speed_torque_map", "max_power_w": power, "max_torque_n_m": torque,
                  "max_speed_rad_per_s": EPA_MAX_SPEED_RAD_S, "converter_efficiency": converter,
                  "map_speed_rad_per_s": speeds,
                  "map_torque_n_m": torques, "map_efficiency": table},
        "regen": dict(regen),
        "battery": {"capacity_ah": capacity, "soc_min": soc_min, "soc_max": soc_min + width,
                    "ocv_soc": tuple(cell_soc), "ocv_v": tuple(ns * v for v in cell_ocv),
                    "internal_resistance_ohm": resistance, "max_discharge_power_w": bpower,
                    "max_charge_power_w": bpower, "cells_in_series": ns},
        "auxiliary": {"power_w": AUX_CANDIDATES[AUX_DEFAULT]},
    }
    charging = {}
    for key, field in (("charge_ac_kw", "onboard_charger_power_w"), ("charge_dc_kw", "max_dc_power_w")):
        published = _value(spec, key)
        if published:
            charging[field] = published[0] * 1e3
            prov.add(name, f"charging.{field}", f"source:{published[1]}; rule:R-charging")
    if charging:
        sections["charging"] = charging
    sections = {k: _cleaned(v) if k != "motor" else {**_cleaned({kk: vv for kk, vv in v.items() if kk != "map_efficiency"}),
                                                      "map_efficiency": v["map_efficiency"]}
                for k, v in sections.items()}
    tests = ", ".join(sorted({r["test_number"] for r in rows}))
    description = (
        f"{spec['title']}: the EPA 2022 test car (test vehicle {spec['epa_test_vehicle_id']}, {drive}): test weight "
        f"{etw_lb:g} lb and target road load from the EPA rows, {power / 1e3:.0f} kW, "
        f"{MOTOR_TYPE_NAMES[motor]} motor map from the type's loss model"
        + ("" if inverter_in_map() else f", {INVERTER_NAMES[semiconductor]} inverter (converter efficiency {converter:g})")
        + f", {gross:.4g} kWh pack ({usable:.4g} kWh usable), "
        f"{ns} cells in series" + (" (LFP: the LiFePO4 cell's OCV curve)" if lfp else "") + ", "
        + (f"two-speed gearbox {' / '.join(f'{r:g}' for r in gearbox[0])} (shift rule {GEARBOX_SHIFT_RULE})"
           if gearbox else f"reduction {transmission['gear_ratio']:g}")
        + (f", {tyre[0]} tyres (rolling radius {radius:.4f} m)" if tyre else "")
        + ". Every key's origin is in tractive/data/vehicles/provenance.csv; rules in "
        "tractive/data/vehicles/README.md." + (f" Note: {spec['note']}." if spec["note"] else ""))
    used = sorted({o.split(":", 1)[1].split(" ")[0].rstrip(";") for pn, _key, orig in prov.rows if pn == name
                   for o in orig.split("; ") if o.startswith("source:")} - {"ORNL", "epa", "fastsim"})
    source = (f"{SOURCES['epa']}: {spec['epa_make']} / {spec['epa_model']} / {spec['epa_test_vehicle_id']}, tests "
              f"{tests}" + (f"; {SOURCES['fastsim']}, row {row['row']} ({row['vehicle']})" if row else "")
              + "".join(f"; {SOURCES[k]}" for k in used) + f"; rules: {SOURCES['alpha_edu']}")
    data = {"name": spec["title"], "description": description, "source": source, **sections}
    vehicle = vehicle_from_dict(data, where=name)
    given = {k for _n, k, _o in prov.rows if _n == name}
    for key in flat_keys(vehicle):
        if key.startswith("charging.") and key not in given:
            prov.add(name, key, "rule:defaults (the vehicle file's charging defaults); rule:R-charging")
    return Preset(name=name, vehicle=vehicle,
                  source_row=f"EPA {spec['epa_make']} / {spec['epa_model']} / {spec['epa_test_vehicle_id']}",
                  source="US EPA 2022 Test Car List" + ("; FASTSim row" if row else "") + "; published figures",
                  licence="public domain (EPA); sources cited", notes=spec["note"] or "-")


# -- BMW i3 (60 Ah), 2014, from public specifications ------------------------------------------------

I3_NAME = "bmw_i3_60ah_2014"
I3_TITLE = "2014 BMW i3 (60 Ah)"
#: (value, source) of every number of the i3 preset; repeated in its description and the README.
I3_SPEC = {
    "curb_mass_kg": (1195.0, "BMW: 1195 kg unladen (DIN) for the i3 without range extender, 1270 kg EU "
                             "(with the 75 kg driver); BMW i3 launch specifications, July 2013"),
    "driver_kg": (75.0, "the EU kerb mass's driver (Directive 2007/46/EC)"),
    "drag_coefficient": (0.29, "BMW: Cd 0.29 for the i3 without range extender (0.30 with it)"),
    "frontal_area_m2": (2.38, "CdA 0.690 m2 as commonly quoted for the i3 BEV, / Cd 0.29"),
    "tyre": ("155/70 R19", "BMW: 155/70 R19 low-rolling-resistance tyres on 19-inch wheels (standard)"),
    "rolling_radius_factor": (0.98, "a radial tyre rolls at 97-98 % of its unloaded radius (deflection under "
                                    "load, less at speed); 98 % puts 152.4 km/h at 11400 rpm and 9.665:1, the "
                                    "stated 150 km/h limit as the car's own speed signal reads it (the logged i3 "
                                    "trips of docs/real-roads.md reach 152.2 km/h)"),
    "rolling_resistance_coefficient": (0.0070, "not published: EU tyre-label classes A-B (6.5-7.7 N/kN) of "
                                               "low-rolling-resistance tyres; a value to calibrate"),
    "wheel_inertia_kg_m2": (0.815, "not published: the FASTSim presets' per-wheel value"),
    "gear_ratio": (9.665, "BMW: single-speed reduction 9.665:1"),
    "transmission_efficiency": (0.97, "not published: a typical single-stage helical reduction"),
    "max_power_w": (125e3, "BMW: 125 kW (170 hp) peak, hybrid-synchronous motor"),
    "max_torque_n_m": (250.0, "BMW: 250 N m peak"),
    "max_speed_rpm": (11400.0, "BMW: 11400 rpm top motor speed (top speed limited to 150 km/h)"),
    "cells_in_series": (96, "BMW / Samsung SDI: 96 prismatic 60 Ah NMC cells in series (8 modules of 12)"),
    "cell_capacity_ah": (60.0, "Samsung SDI 60 Ah cell (nominal)"),
    "nominal_v": (360.0, "96 x 3.75 V, the pack's stated nominal voltage (about 360 V); gross energy 21.6 kWh "
                         "(BMW: about 22 kWh, 18.8 kWh usable)"),
    "usable_kwh": (18.8, "BMW: 18.8 kWh usable of 21.6 kWh; the window is taken symmetric (not published)"),
    "aux_w": (300.0, "not published: 12 V loads (pumps, electronics, lights) without heating or A/C"),
    "regen_fraction": (0.9, "not published: strong lift-off regeneration ('one-pedal' driving, BMW); a value to "
                            "calibrate"),
    "max_regen_power_w": (50e3, "not published by BMW: the regeneration limit of about 50 kW that owners and "
                                "reviews report; a value to calibrate"),
}
#: OCV(SOC) per cell typical of a graphite / NMC-111 cell (the i3 60 Ah cell's chemistry): 3.0 V at
#: SOC 0 (the discharge cut-off region), 4.17 V at SOC 1, a slope of about 0.07 V per 10 % in the middle.
#: A representative curve, not a measurement of this cell; its mean over SOC 0-1 is 3.75 V, so 96 cells
#: give the pack's 360 V nominal.
NMC_OCV_SOC = (0.0, 0.02, 0.05, 0.10, 0.20, 0.30, 0.40, 0.50, 0.60, 0.70, 0.80, 0.90, 1.0)
NMC_OCV_V = (3.00, 3.30, 3.45, 3.53, 3.60, 3.64, 3.68, 3.72, 3.79, 3.87, 3.95, 4.05, 4.17)


#: OCV(SOC) per cell of a LiFePO4/graphite cell (rule R-chemistry): the published pseudo-OCV breakpoints of the
#: Lithium Werks APR18650M1B cell (source lfp_ocv: Sunil et al., IEEE TIM 2025), used only where a source says a
#: pack is LFP. Its mean over SOC 0-1 is 3.2683 V per cell (the 3.2-3.3 V nominal voltage of LFP cells).
LFP_OCV_SOC = (0.0, 0.0033, 0.0117, 0.0267, 0.0534, 0.0885, 0.2972, 0.9833, 0.995, 1.0)
LFP_OCV_V = (2.0102, 2.4177, 2.7405, 2.9299, 3.0872, 3.1942, 3.2772, 3.3511, 3.418, 3.5981)


def _mean_ocv(soc, ocv) -> float:
    return sum(0.5 * (ocv[i] + ocv[i + 1]) * (soc[i + 1] - soc[i]) for i in range(len(ocv) - 1))


def i3_preset(cell: CellTable) -> Preset:
    s = {k: v for k, (v, _) in I3_SPEC.items()}
    width, aspect, rim_in = 0.155, 0.70, 19.0
    unloaded = rim_in * 0.0254 / 2 + width * aspect
    radius = unloaded * s["rolling_radius_factor"]
    ns, q = s["cells_in_series"], s["cell_capacity_ah"]
    mean_ocv = _mean_ocv(NMC_OCV_SOC, NMC_OCV_V)
    gross_kwh = ns * q * mean_ocv / 1e3
    window = s["usable_kwh"] / gross_kwh
    soc_min, soc_max = 0.5 - window / 2, 0.5 + window / 2
    cell_r = cell.mean_r0_dis_ohm * CELL_RATED_CAPACITY_AH / q
    sections = {
        "body": {
            "mass_kg": s["curb_mass_kg"] + s["driver_kg"],
            "wheel_radius_m": radius,
            "drag_coefficient": s["drag_coefficient"],
            "frontal_area_m2": s["frontal_area_m2"],
            "rolling_resistance_coefficient": s["rolling_resistance_coefficient"],
            "rotating_mass_factor": 1.0,
            "wheel_inertia_kg_m2": s["wheel_inertia_kg_m2"],
            "wheel_count": 4,
        },
        "transmission": {"gear_ratio": s["gear_ratio"], "efficiency": s["transmission_efficiency"]},
        "motor": {
            "type": "power_fraction_map",
            "max_power_w": s["max_power_w"],
            "max_torque_n_m": s["max_torque_n_m"],
            "max_speed_rad_per_s": s["max_speed_rpm"] * RAD_PER_S_PER_RPM,
            "max_regen_power_w": s["max_regen_power_w"],
            "power_fraction": DEFAULT_POWER_FRACTION_GRID,
            "efficiency_by_power_fraction": DEFAULT_MOTOR_EFF_MAP,
        },
        "regen": {"max_fraction": s["regen_fraction"], "fade_speed_m_per_s": REGEN_FADE_SPEED_M_PER_S},
        "battery": pack_from_cells(cells_in_series=ns, cells_in_parallel=1, cell_capacity_ah=q,
                                   cell_ocv_soc=NMC_OCV_SOC, cell_ocv_v=NMC_OCV_V, cell_resistance_ohm=cell_r,
                                   soc_min=soc_min, soc_max=soc_max),
        "auxiliary": {"power_w": s["aux_w"]},
    }
    sections = {k: _cleaned(v) for k, v in sections.items()}
    top_kmh = s["max_speed_rpm"] * RAD_PER_S_PER_RPM / s["gear_ratio"] * radius * 3.6
    description = (
        f"{I3_TITLE}, the original battery-electric i3 (no range extender) with the 96-cell 60 Ah pack, from public "
        f"specifications. Mass {s['curb_mass_kg']:g} kg (DIN) + {s['driver_kg']:g} kg driver; Cd {s['drag_coefficient']:g}, "
        f"frontal area {s['frontal_area_m2']:g} m2; 155/70 R19 tyres: unloaded radius {unloaded:.4f} m, rolling radius "
        f"{s['rolling_radius_factor']:g} x that = {radius:.4f} m; rolling resistance {s['rolling_resistance_coefficient']:g} "
        f"(assumed); reduction {s['gear_ratio']:g}:1, efficiency {s['transmission_efficiency']:g} (assumed); motor "
        f"{s['max_power_w'] / 1e3:g} kW / {s['max_torque_n_m']:g} N m, {s['max_speed_rpm']:g} rpm ({top_kmh:.1f} km/h), "
        "with FASTSim's default BEV efficiency map (not published for this motor); regeneration up to "
        f"{s['regen_fraction']:g} of the braking power and {s['max_regen_power_w'] / 1e3:g} kW, fading below "
        f"{REGEN_FADE_SPEED_M_PER_S:g} m/s (assumed). Battery: {ns} cells in series of {q:g} Ah with an OCV table "
        f"typical of NMC (mean {mean_ocv:.4g} V per cell: {ns * mean_ocv:.1f} V nominal, {gross_kwh:.2f} kWh), SOC window "
        f"{soc_min:.4f}-{soc_max:.4f} ({s['usable_kwh']:g} kWh usable, symmetric: assumed), resistance "
        f"{ns:d} x {cell_r * 1e3:.4g} mOhm (the measured Leaf cell's resistance-capacity product, as for the FASTSim "
        f"presets); auxiliary load {s['aux_w']:g} W (assumed). No heater or A/C. Sources per value in "
        "tractive/data/vehicles/README.md."
    )
    source = "Public specifications of the BMW i3 (60 Ah): " + "; ".join(
        f"{k}: {why}" for k, (_, why) in I3_SPEC.items()) + f". Cell resistance: {CELL_SOURCE}"
    data = {"name": I3_TITLE, "description": description, "source": source, **sections}
    return Preset(name=I3_NAME, vehicle=vehicle_from_dict(data, where=I3_NAME),
                  source_row="public specifications", source="BMW technical data (2013-2014), see below",
                  licence="facts (specifications); cell data MIT (`../battery/LICENSE-nissan-leaf-data.txt`)",
                  notes="see below")


def i3_readme(vehicle: Vehicle, cell: CellTable) -> list[str]:
    s = {k: v for k, (v, _) in I3_SPEC.items()}
    lines = [
        "",
        f"## `{I3_NAME}`",
        "",
        f"The {I3_TITLE}: the first battery-electric i3 (sold 2013-2016, without range extender), the car of the",
        "logged trips in `docs/real-roads.md`. Every value and its source (BMW's published technical data where",
        "there is one; otherwise marked *assumed*, to be calibrated on measured runs), rule `I-i3`:",
        "",
        "- `bmw_i3_spec`: BMW's i3 technical data and the press figures in the table below (`I3_SPEC` in",
        "  `scripts/build_presets.py`).",
        "",
        "| key | value | source |",
        "|---|---|---|",
    ]
    b, m, bat = vehicle.body, vehicle.motor, vehicle.battery
    rows = [
        ("body.mass_kg", f"{b.mass_kg:g} kg", f"{s['curb_mass_kg']:g} kg + {s['driver_kg']:g} kg: "
         + I3_SPEC["curb_mass_kg"][1] + "; " + I3_SPEC["driver_kg"][1]),
        ("body.drag_coefficient", f"{b.drag_coefficient:g}", I3_SPEC["drag_coefficient"][1]),
        ("body.frontal_area_m2", f"{b.frontal_area_m2:g} m2", I3_SPEC["frontal_area_m2"][1]),
        ("body.wheel_radius_m", f"{b.wheel_radius_m:.4f} m", "155/70 R19: 241.3 mm rim radius + 108.5 mm sidewall = "
         "349.8 mm unloaded; " + I3_SPEC["rolling_radius_factor"][1] + "; " + I3_SPEC["tyre"][1]),
        ("body.rolling_resistance_coefficient", f"{b.rolling_resistance_coefficient:g}",
         "*assumed*: " + I3_SPEC["rolling_resistance_coefficient"][1]),
        ("body.wheel_inertia_kg_m2", f"{b.wheel_inertia_kg_m2:g} kg m2", "*assumed*: " + I3_SPEC["wheel_inertia_kg_m2"][1]),
        ("transmission.gear_ratio", f"{vehicle.transmission.gear_ratio:g}", I3_SPEC["gear_ratio"][1]),
        ("transmission.efficiency", f"{vehicle.transmission.efficiency:g}", "*assumed*: " + I3_SPEC["transmission_efficiency"][1]),
        ("motor.max_power_w, max_torque_n_m", f"{m.max_power_w:g} W, {m.max_torque_n_m:g} N m",
         I3_SPEC["max_power_w"][1] + "; " + I3_SPEC["max_torque_n_m"][1]),
        ("motor.max_speed_rad_per_s", f"{m.max_speed_rad_per_s:.5g} rad/s", I3_SPEC["max_speed_rpm"][1]),
        ("motor efficiency map", "FASTSim default", "*assumed*: no map published; FASTSim's default BEV map, as the "
         "FASTSim presets without one"),
        ("motor.max_regen_power_w", f"{m.max_regen_power_w:g} W", "*assumed*: " + I3_SPEC["max_regen_power_w"][1]),
        ("regen.max_fraction, fade_speed_m_per_s", f"{vehicle.regen.max_fraction:g}, {vehicle.regen.fade_speed_m_per_s:g} m/s",
         "*assumed*: " + I3_SPEC["regen_fraction"][1] + "; fade as the FASTSim presets"),
        ("battery.cells_in_series, capacity_ah", f"{bat.cells_in_series}, {bat.capacity_ah:g} A h",
         I3_SPEC["cells_in_series"][1] + "; " + I3_SPEC["cell_capacity_ah"][1]),
        ("battery.ocv_v", f"96 x {list(NMC_OCV_V)} V at SOC {list(NMC_OCV_SOC)}",
         "*assumed*: a curve typical of graphite/NMC-111 cells (not a measurement of this cell), mean "
         f"{_mean_ocv(NMC_OCV_SOC, NMC_OCV_V):.4g} V per cell; " + I3_SPEC["nominal_v"][1]),
        ("battery.soc_min, soc_max", f"{bat.soc_min:.4f}, {bat.soc_max:.4f}", I3_SPEC["usable_kwh"][1]),
        ("battery.internal_resistance_ohm", f"{bat.internal_resistance_ohm:.4g} ohm", "*assumed*: 96 x r x 33.1 Ah / "
         f"60 Ah with r = {cell.mean_r0_dis_ohm * 1e3:.4g} mOhm, the measured Leaf cell's resistance-capacity "
         "product (as the FASTSim presets); no figure is published for the i3 cell"),
        ("auxiliary.power_w", f"{vehicle.auxiliary.power_w:g} W", "*assumed*: " + I3_SPEC["aux_w"][1]),
    ]
    lines += [f"| `{k}` | {v} | {why} |" for k, v, why in rows]
    lines += [
        "",
        f"Its usable energy is {bat.usable_energy_j / 3.6e6:.2f} kWh. The preset has no `[cabin]`, `[hvac]`, `[pack_thermal]`",
        "or `[warm_up]` table (nothing published for the i3 gives them), so as shipped it is a summer car: `--thermal`",
        "or `tractive calibrate` on runs across the seasons add the tables with their documented defaults; see",
        "`docs/real-roads.md` for what it gives on the logged trips, before and after calibration.",
    ]
    return lines


# -- READMEs -------------------------------------------------------------------------------------

def _fastsim_regen_fade() -> tuple[float, float, float]:
    """FASTSim 2's regen fade: speed of half effect [mph], equivalent linear fade speed [m/s], gain of ours."""
    n = 200_000
    v = [20.0 * i / n for i in range(n + 1)]
    frac = [1.0 / (1.0 + 500.0 * math.exp(-0.99 * (x / 0.44704 + 1.0))) for x in v]
    lost = sum(0.5 * ((1 - frac[i]) * v[i] + (1 - frac[i + 1]) * v[i + 1]) * (v[i + 1] - v[i]) for i in range(n))
    half_mph = math.log(500.0) / 0.99 - 1.0
    v0 = 50.0 / 3.6
    gain = (lost - REGEN_FADE_SPEED_M_PER_S**2 / 6.0) / (0.5 * v0**2)
    return half_mph, math.sqrt(6.0 * lost), gain


def vehicles_readme(presets: list[Preset], rows: list[dict], cell: CellTable, epa: list[dict]) -> str:
    by_name = {p.name: p.vehicle for p in presets}
    fastsim = [by_name[FASTSIM_PRESETS[r["vehicle"]][0]] for r in rows]
    wheel_speed = MAX_SPEED_RPM * RAD_PER_S_PER_RPM / GEAR_RATIO
    top_kmh = sorted(wheel_speed * v.body.wheel_radius_m * 3.6 for v in fastsim)
    bolt_torque = by_name["chevrolet_bolt_2017"].motor.max_torque_n_m
    dev = max(abs(v.battery.usable_energy_j / (r["battery_kwh"] * 3.6e6 * (r["max_soc"] - r["min_soc"])) - 1.0)
              for v, r in zip(fastsim, rows))
    r30_ratio = cell.mean_r30_dis_ohm / cell.mean_r0_dis_ohm
    leaf = by_name["nissan_leaf_2013_measured_cells"]
    leaf_kwh = leaf.battery.usable_energy_j / 3.6e6
    c_class = by_name["mercedes_c_class_paper"]
    fade_half, fade_equivalent, fade_gain = _fastsim_regen_fade()
    n_no_map = sum(r["motor_eff_map"] is None for r in rows)
    n_no_grid = sum(r["motor_pwr_out_frac_grid"] is None for r in rows)
    n_unlimited = sum(r["battery_max_kw"] >= UNLIMITED_BATTERY_KW for r in rows)
    lines = [
        "# Vehicle presets",
        "",
        "Vehicle files shipped with tractive, loaded by `tractive.vehicle.presets.load_vehicle(name)` (the name is the",
        "file stem; `tractive.vehicle.presets.list_presets()` lists them). They are written by",
        "`scripts/build_presets.py` from the project's reference data; do not edit them by hand, change the",
        "script and run it again (`--check` verifies that the files are up to date). Each file's `description`",
        "repeats the assumptions that apply to it, and `source` names its origin.",
        "",
        "| preset | vehicle | source row | source | licence | notes |",
        "|---|---|---|---|---|---|",
    ]
    for p in presets:
        lines.append(f"| `{p.name}` | {p.vehicle.name} | {p.source_row} | {p.source} | {p.licence} | {p.notes} |")
    mean_r = cell.mean_r0_dis_ohm
    lines += [
        "",
        "Source rows count the data rows of `fastsim_bev_parameters.csv` from 1 (line 2 of the file). That table",
        "holds modelling parameters of 20 battery-electric vehicles as curated in NREL FASTSim's vehicle database;",
        f"its licence is in `LICENSE-fastsim-data.txt` beside these files. {FASTSIM_SOURCE} rows are redistributed",
        "here as derived parameters; FASTSim is a trademark of the Alliance for Sustainable Energy, and these",
        "files are not FASTSim.",
        "",
        f"## Rules for the {len(rows)} FASTSim presets",
        "",
        "Taken from the row:",
        "",
        "- `body.mass_kg` = `mass_kg_override` when present, else `mass_kg_fastsim3_total` (FASTSim 3's total,",
        "  which includes its 136 kg cargo allowance).",
        "- `body.drag_coefficient` = `drag_coef`, `body.frontal_area_m2` = `frontal_area_m2`,",
        "  `body.rolling_resistance_coefficient` = `wheel_rr_coef`, `body.wheel_radius_m` = `wheel_radius_m`,",
        "  `body.wheel_inertia_kg_m2` = `wheel_inertia_kg_m2` (per wheel), `body.wheel_count` = `num_wheels`;",
        "  `body.rotating_mass_factor` = 1.0 (FASTSim models only the wheels' inertia).",
        "- `transmission.efficiency` = `trans_eff`.",
        "- `motor.type` = `power_fraction_map`, `motor.power_fraction` = `motor_pwr_out_frac_grid`,",
        "  `motor.efficiency_by_power_fraction` = `motor_eff_map`, `motor.max_power_w` = `motor_max_kw` x 1000.",
        "- `regen.max_fraction` = `max_regen`.",
        "- `battery.soc_min` = `min_soc`, `battery.soc_max` = `max_soc`, `battery.max_discharge_power_w` =",
        "  `battery.max_charge_power_w` = `battery_max_kw` x 1000.",
        "- `auxiliary.power_w` = `aux_kw` x 1000.",
        "",
        "Not in the source, and how each is filled:",
        "",
        f"- `F-gear`: `transmission.gear_ratio` = {GEAR_RATIO} for every vehicle: a typical single-speed BEV reduction",
        "  (production BEVs use about 7.5-10.5). With a power-fraction efficiency map the efficiency does not",
        "  depend on motor speed, so the ratio matters only through the motor's torque and speed limits below.",
        f"- `F-map`: `motor.type` = `power_fraction_map`; `motor.efficiency_by_power_fraction`: {n_no_map} of the {len(rows)} rows give no `motor_eff_map`; they get",
        f"  {list(DEFAULT_MOTOR_EFF_MAP)}, the map that the three rows which give one",
        "  (Tesla Model Y, Ford F-150 Lightning, MINI Cooper SE) state explicitly: FASTSim's default BEV motor map.",
        f"- `F-grid`: `motor.power_fraction`: {n_no_grid} rows give no grid either; they get",
        f"  {list(DEFAULT_POWER_FRACTION_GRID)}, the grid of every row that gives one.",
        f"- `F-torque`: `motor.max_torque_n_m` = `max_power_w` / ({BASE_SPEED_RPM:g} rpm in rad/s): a base speed of",
        f"  {BASE_SPEED_RPM:g} rpm, typical of these motors (for the Bolt: {bolt_torque:.0f} N m; the published",
        "  figure is 360 N m).",
        f"- `F-speed`: `motor.max_speed_rad_per_s` = {MAX_SPEED_RPM:g} rpm in rad/s: with the ratio of {GEAR_RATIO} that is",
        f"  {top_kmh[0]:.0f}-{top_kmh[-1]:.0f} km/h on these wheels, above every built-in drive cycle.",
        "- Regeneration limits (`motor.max_regen_power_w`, `motor.max_regen_torque_n_m`) are left unset, which",
        "  means equal to the motoring limits.",
        f"- `F-fade`: `regen.fade_speed_m_per_s` = {REGEN_FADE_SPEED_M_PER_S:g}: FASTSim fades regeneration with a logistic",
        "  curve, `max_regen / (1 + 500 exp(-0.99 (mph + 1)))` (its default `regen_a`, `regen_b`), that",
        f"  reaches half its maximum at {fade_half:.1f} mph ({fade_half * 0.44704:.1f} m/s) and 99 % by 10 mph",
        "  (4.5 m/s); tractive's linear fade to zero below 3 m/s approximates it. It is not an exact match: in",
        "  a stop at constant deceleration the logistic curve forgoes as much braking energy as a linear fade",
        f"  below {fade_equivalent:.1f} m/s would, so the presets recover slightly more at very low speed",
        f"  (for a stop from 50 km/h, {fade_gain * 100:.1f} % more of the braking energy before the other losses).",
        f"- `F-battery`: FASTSim gives only energy, SOC window and power. The pack is {CELLS_IN_SERIES} cells in series",
        "  with the *shape* of the measured 2013 Nissan Leaf cell's OCV(SOC) (`../battery/`):",
        f"  `ocv_v` = {CELLS_IN_SERIES} x cell OCV at `ocv_soc`. The measured table covers SOC",
        f"  {cell.measured_soc_min:g}-1 (its top point, SOC 1.0002 from coulomb counting, is taken as 1.0); it is",
        "  extended to SOC 0 by extrapolating its lowest segment linearly, to",
        f"  {cell.soc_0_ocv_v:g} V per cell (holding 3.531 V would overstate the voltage of the steep low-SOC knee;",
        "  the 3.0 V discharge cut-off is a loaded voltage, below any OCV).",
        f"  The mean cell OCV over SOC 0-1 is then {cell.mean_ocv_v:.6g} V, and",
        f"  `capacity_ah` = `battery_kwh` x 1000 / ({CELLS_IN_SERIES} x {cell.mean_ocv_v:.6g} V), so that the",
        "  energy at the OCV between SOC 0 and 1 is the stated `battery_kwh`. Between `min_soc` and `max_soc`",
        f"  the usable energy (`BatteryPack.usable_energy_j`) is within {dev * 100:.2f} % of `battery_kwh` x",
        "  (`max_soc` - `min_soc`) for these windows: not exactly, because the OCV is not flat.",
        "- `F-resistance`: `battery.internal_resistance_ohm` keeps the measured cell's resistance-capacity product:",
        f"  R = {CELLS_IN_SERIES} x r x c / `capacity_ah`, with r = {mean_r * 1e3:.4g} mOhm (mean of the",
        f"  table's `r0_dis_ohm`, 0.5 s ohmic resistance on discharge) and c = {CELL_RATED_CAPACITY_AH:g} Ah",
        "  (rated). This is a pack built of Leaf-like cells of whatever size gives the stated energy; it leaves",
        f"  out interconnects and the slower polarisation (the 30 s resistance is {r30_ratio:.2g} times higher).",
        f"- `F-unlimited`: `battery_max_kw` of {UNLIMITED_BATTERY_KW:g} kW or more ({n_unlimited} rows) is the database's way of",
        "  saying \"no limit\"; the value is still written, and is far above what the motor can use.",
        f"- `F-cells`: `battery.cells_in_series` = {CELLS_IN_SERIES} (a record only); `cells_in_parallel` is left unset",
        "  because the equivalent number of Leaf cells in parallel is fractional.",
        "- `F-ambient`: `[ambient]`: the defaults (no wind, gravity 9.81 m/s2, air density 1.225 kg/m3).",
        "- `F-rotating`: `body.rotating_mass_factor` = 1.0 (FASTSim models only the wheels' inertia); `F-defaults`: "
        "the file format's defaults for `body.extra_force_n` (0), `body.rolling_resistance_speed_coefficient_s_per_m` (0), "
        "`motor.efficiency_scale` (1) and `motor.converter_efficiency` (1).",
        "- Numbers derived by the script are rounded to 12 significant digits (this also removes binary noise",
        "  such as 0.9400000000000001 in one row's map).",
        "",
        "## `[performance]` and `[charging]`",
        "",
        "Every FASTSim preset and `nissan_leaf_2013_measured_cells` state `performance.driven_axle`, the drive",
        "layout of the car as sold (front, rear, or `all` for the two-motor cars and the F-150's 4WD);",
        "`mercedes_c_class_paper` has no `[performance]` table (the paper gives none). The other grip and",
        "geometry keys keep the documented defaults (`docs/vehicle-file.md`) unless a published value is given",
        "below. `[charging]` is given only where a published charging power was found; without one",
        "`tractive charge` uses the defaults (11 kW on-board charger, DC power up to `battery.max_charge_power_w`,",
        "which for the FASTSim presets is the database's battery power, not a published charging rate).",
        "",
        "| preset | values | where they were read |",
        "|---|---|---|",
    ]
    for name, (tables, where) in sorted(PRESET_EXTRAS.items()):
        values = "; ".join(f"`{sec}.{k}` = {v:g}" for sec, vals in tables.items() for k, v in vals.items())
        lines.append(f"| {name} | {values} | {where} |")  # (no backticks: the first table lists the files)
    lines += [
        "",
        "## `nissan_leaf_2013_measured_cells`",
        "",
        f"Everything but the battery is the `{LEAF_CELLS_BASE_ROW}` row with the rules above. The battery (`L-cells`) is",
        "96 in series, 2 in parallel (96s2p, the 2013 Leaf's layout) of the measured cell (`../battery/`):",
        "",
        "- `ocv_v` = 96 x cell OCV (the table extended to SOC 0 as above);",
        "- `resistance_ohm` = 96 / 2 x cell `r0_dis_ohm` at the measured SOCs (held beyond them);",
        f"- `capacity_ah` = 2 x {CELL_MEASURED_CAPACITY_AH:g} Ah, the capacity measured to 3.0 V (rated: 33.1 Ah);",
        "- SOC window 0.05-0.95; power limits `battery_max_kw` of the row (86 kW).",
        "",
        f"Its usable energy is {leaf_kwh:.1f} kWh, below the row's 24 kWh x 0.9 = 21.6 kWh: the row's 24 kWh is",
        "the nameplate, the cell's capacity is the one measured in the test (31.23 of 33.1 Ah rated).",
        "",
        "## `mercedes_c_class_paper`",
        "",
        "The case of Ramasamy et al. (see `docs/paper.md`), rule `C-class`: written by hand in its vehicle file,",
        "where each value is reasoned; the paper's time-domain run (`tractive paper`) and the drive-cycle chain",
        "both read it:",
        "",
        "- body: mass 1625 kg, Cd 0.26, frontal area 2.2 m2 (paper Table 3), rolling resistance 0.013 (Table 2's",
        "  concrete/asphalt value); wheel radius 0.317 m (225/45 R17: 215.9 mm",
        "  rim radius + 101.25 mm sidewall); no wheel inertia, rotating-mass factor 1;",
        "- ambient: 1.25 m/s head wind (Table 3's \"velocity\"), gravity 9.81 m/s2, air density 1.225 kg/m3;",
        "- motor: PMDC, Km 3.0 V s/rad, Ra 0.1 ohm, L 5 mH; peak torque 550 N m (the",
        "  peak of the paper's torque table; Table 1 says 529 N m); peak power 384.87 bhp x 745.69987 W/bhp;",
        "  top speed 6000 rpm;",
        "- transmission: the 9-speed automatic is represented by one fixed ratio,",
        f"  6000 rpm / (250 km/h / 0.317 m) = {c_class.transmission.gear_ratio:.4g}, so that the Table 1 top speed",
        "  falls at the top motor speed;",
        "  efficiency 0.97. One ratio cannot give the launch torque at the wheels of a multi-speed box;",
        "- regeneration: up to 0.9 of the braking power, fading below 3 m/s (not in the paper);",
        "- battery: 51 in series, 3 in parallel of the measured Leaf cell, as the paper's model a constant EMF",
        "  of 200 V (51 x 3.92 V, the cell's OCV at 50 % SOC) behind R = 51 x 1.57 mOhm / 3,",
        "  Q = 3 x 31.23 Ah, starting at 50 % SOC; SOC window 0.1-0.9 (not in the paper);",
        "- controller: PI gains Kp 1e-3 /V, Ki 0.2 /(V s), integrator starting at 0.1 (the paper's time-domain run);",
        "- auxiliary load 300 W (not in the paper).",
    ]
    lines += i3_readme(by_name[I3_NAME], cell)
    lines.append("")
    lines += [
        "## Performance and charging tables",
        "",
        "Rule `P-extras`: a preset's `[performance]` and `[charging]` tables hold the published figures below; every",
        "other key of those tables is the vehicle file's documented default (`docs/vehicle-file.md`).",
        "",
        "- `published_extras`: the drive layouts of `DRIVEN_AXLES` and the figures of `PRESET_EXTRAS` in",
        "  `scripts/build_presets.py`, each with the page it was read from.",
        "",
    ]
    lines += epa_readme_section(presets, epa)
    return "\n".join(lines)


def epa_readme_section(presets: list[Preset], epa: list[dict]) -> list[str]:
    by_name = {p.name: p.vehicle for p in presets}
    lines = [
        "## Presets built from the EPA 2022 test car list",
        "",
        f"{len(EPA_PRESETS)} presets, one per EPA test vehicle and model name of the battery-electric cars in the "
        "2022 Test Car List (`../reference/`), each built from its own test: the equivalent test weight and the",
        "target road-load coefficients of the rows it is compared with, the rated power and drive of those rows,",
        "and the published figures of `scripts/preset_sources.py` (each with its source). Everything else follows",
        "one of the rules below. `provenance.csv` names, for every key of every preset file (these and the others),",
        "its origin: `source:<key>` (a source below, or `epa`, `fastsim`, the ORNL cell, the paper) and/or",
        "`rule:<id>` (a rule of this README); `tests/test_presets.py` fails if a key has no origin or names an",
        "unknown rule or source, and `scripts/build_presets.py --check` that the files are what the sources and",
        "rules give.",
        "",
        "| preset | EPA make / model / test vehicle | drive | motor | power kW | pack kWh (usable) | cells | ratio |",
        "|---|---|---|---|---:|---:|---:|---:|",
    ]
    for spec in EPA_PRESETS:
        v = by_name[spec["name"]]
        mt = _value(spec, "motor")
        usable = v.battery.usable_energy_j / 3.6e6
        gross = v.battery.capacity_ah * _mean_ocv(v.battery.ocv_soc, v.battery.ocv_v) / 1e3
        drive = _epa_rows(epa, spec)[0]["drive"]
        lines.append(f"| {spec['name']} | {spec['epa_make']} / {spec['epa_model']} / {spec['epa_test_vehicle_id']} "
                     f"| {drive} | {(mt[0] if mt else DEFAULT_MOTOR)}{'' if mt else ' (rule)'} | "
                     f"{v.motor.max_power_w / 1e3:.0f} | {gross:.1f} ({usable:.1f}) | {v.battery.cells_in_series} | "
                     f"{' / '.join(f'{r:g}' for r in v.transmission.ratios)} |")
    lines += ["", "### Rules", ""]
    for key, text in RULES.items():
        lines.append(f"- `{key}`: {text}.")
    lines += [
        "",
        "### Motor maps: one loss model per motor type",
        "",
        "`P_loss = P c_cu x^2 + P_nl (c_fe y^1.5 + c_w y^3 + c_0 + type term)`, with `x` = torque / rated torque,",
        "`y` = speed / base speed, `P` the rated power. The copper loss (stator, and the induction motor's rotor)",
        "goes with the square of torque; iron loss (hysteresis and eddy currents) with speed^1.5; windage and",
        "friction with speed^3; a constant (inverter, control). Type terms: induction, the magnetising current's",
        "copper loss `c_mag`, constant up to base speed and falling with the flux (`1/y^2`) above it; separately",
        "excited, the rotor field loss `c_field (0.25 + 0.75 x)^2`, falling with the flux above base speed. The",
        "loss terms and their dependence on speed and torque follow Roshandel et al., \"Losses in Efficiency Maps",
        "of Electric Vehicles: An Overview\", Energies 14 (2021); the form is Larminie and Lowry's (Electric",
        "Vehicle Technology Explained, sec. 7.3), as tractive's `loss_model` motor. The coefficients are this",
        "project's choice, one set per type, fixed before the validation:",
        "",
        "| type | c_cu | c_fe | c_w | c_0 | type term |",
        "|---|---:|---:|---:|---:|---|",
    ]
    for mt, c in MOTOR_LOSS_COEFFICIENTS.items():
        extra = ", ".join(f"{k} = {v:g}" for k, v in c.items() if k not in ("c_cu", "c_fe", "c_w", "c_0")) or "-"
        lines.append(f"| {MOTOR_TYPE_NAMES[mt]} | {c['c_cu']:g} | {c['c_fe']:g} | {c['c_w']:g} | {c['c_0']:g} | {extra} |")
    s_exp, mag, per_unit = NOLOAD_SCALING[NOLOAD_DEFAULT]
    lines += [
        "",
        "No-load losses: `P_nl = 150 kW x (P / 150 kW)^s x m`, or per drive unit (R-drive-units: n units of "
        "P / n each, `P_nl = n x 150 kW x (P / (n x 150 kW))^s x m`). Candidates (s, m): "
        + ", ".join(f"`{k}` ({v[0]:g}, {v[1]:g})" for k, v in NOLOAD_SCALING.items())
        + f". Chosen: `{NOLOAD_DEFAULT}` (s = {s_exp:g}, m = {mag:g}"
        + (", per drive unit" if per_unit else "") + ").",
        "",
        "Braking candidates: " + "; ".join(
            f"`{k}`: share {v['max_fraction']:g}, fade {v['fade_speed_m_per_s']:.3g} m/s, blending "
            f"{v['max_deceleration_m_per_s2']:.3g} m/s^2" for k, v in REGEN_CANDIDATES.items())
        + " (`measured_car`: the dynamometer car calibrated in docs/calibration.md; `audi_e_tron_published`: "
        f"{SOURCES['etron_braking']}; `i3_trips_fitted`: the BMW i3 calibrated on its eight road trips, "
        f"docs/real-roads.md). Chosen: `{REGEN_DEFAULT}`.",
        "",
        "Inverter candidates (`R-inverter`): " + "; ".join(
            f"`{k}`: " + ("map of motor and inverter, converter efficiency 1" if v is None else
                          "map of the motor alone (no c_0), converter efficiency " + ", ".join(
                              f"{INVERTER_NAMES[semi]} {eta:g}" for semi, eta in v.items()))
            for k, v in INVERTER_CANDIDATES.items()) + f". Chosen: `{INVERTER_DEFAULT}`.",
        "",
        "Drive-unit drag candidates: `added` (the map's whole loss on top of the road load) and `in_road_load` (the "
        "map's loss less the drag present with the inverter off, which the EPA coast-down that gives A, B and C "
        "already holds: windage and friction for every type and the magnets' iron loss of a permanent-magnet motor). "
        f"Chosen: `{DRAG_DEFAULT}`: `in_road_load` lowered every development car, most the ones already predicted "
        "low, and no combination with it reached the chosen one's sum (below).",
        "",
        "Auxiliary-load candidates: " + ", ".join(f"`{k}` {v:g} W" for k, v in AUX_CANDIDATES.items())
        + " (`measured_car_standstill`: the dynamometer runs' mean standstill power, -10.5 W over 213 s, taken as 0; "
        "`fastsim_rows`: the value of the FASTSim rows; `i3_trips_standstill`: the BMW i3's road trips in summer, the "
        f"median over {I3_TRIPS_STANDSTILL_SECONDS} seconds at standstill of the battery power less the logged heater and A/C power, the car's "
        f"12 V and control load with the climate control's own loads taken out). Chosen: `{AUX_DEFAULT}`.",
        "",
        "How the choice was made: `scripts/choose_preset_defaults.py` simulates the development half of the",
        "validation split (`tractive.studies.epa.split_of`; the held-out half is not simulated) for every",
        "combination of candidates and prints bias, mean |error| and worst |error| per cycle; the combination with",
        "the smallest sum over UDDS and HWFET of mean |error| + |bias| was taken. docs/validation.md gives the table.",
        "The grid maps (`R-motor-map`) use the speed fractions "
        f"{list(MAP_SPEED_FRACTIONS)} of the top speed and the torque fractions {list(MAP_TORQUE_FRACTIONS)} of the",
        "peak torque.",
        "",
        "### Sources",
        "",
    ]
    for key, text in SOURCES.items():
        lines.append(f"- `{key}`: {text}")
    lines += ["", "### Published charging powers (`[charging]`, rule R-charging)", "",
              "| preset | DC kW | AC kW | source |", "|---|---:|---:|---|"]
    for spec in EPA_PRESETS:
        dc, ac = _value(spec, "charge_dc_kw"), _value(spec, "charge_ac_kw")
        if dc or ac:
            lines.append(f"| {spec['name']} | {dc[0] if dc else '-'} | {ac[0] if ac else '-'} | "
                         f"{', '.join(sorted({x[1] for x in (dc, ac) if x}))} |")
    lines.append("")
    return lines


def battery_readme(cell: CellTable) -> str:
    return "\n".join([
        "# Battery cell data",
        "",
        "`nissan_leaf_2013_cell_hppc25C_ocv_r0.csv`: a measured 2013 Nissan Leaf cell (33.1 Ah rated) in an HPPC",
        "test at 25 degC. Origin: Oak Ridge National Laboratory (ORNL), doi:10.5281/zenodo.2580327, via github",
        "batterysim/nissan-leaf-data (MIT licence, `LICENSE-nissan-leaf-data.txt`). The table is derived from",
        "the test's time series and copied unchanged from the project's reference data.",
        "",
        "Columns: `ah_discharged` (A h, from full), `soc` (coulomb-counted; 31.234 Ah to 3.0 V = SOC 0),",
        "`ocv_v` (open-circuit voltage at the end of each one-hour rest), `rest_before_s`, `r0_dis_ohm` and",
        "`r0_chg_ohm` (ohmic resistance from the first 0.5 s of the 30 A discharge and charge pulses),",
        "`r_30s_dis_ohm` (resistance at the end of the 30 s discharge pulse), `dt_first_sample_s`. The last",
        "row (SOC 0) has no measurement.",
        "",
        "Used by the vehicle presets (`../vehicles/README.md`): the OCV(SOC) shape of every FASTSim preset",
        f"(extended to SOC 0 by linear extrapolation: {cell.soc_0_ocv_v:g} V; the top SOC 1.0002 taken as 1.0),",
        "the cell pack of `nissan_leaf_2013_measured_cells` (96s2p); `mercedes_c_class_paper` (51s3p) takes its",
        "EMF and resistance at 50 % SOC.",
        "",
    ])


# -- build / check -------------------------------------------------------------------------------

FASTSIM_KEY_ORIGINS = {
    "body.mass_kg": "source:fastsim mass_kg_override or mass_kg_fastsim3_total",
    "body.wheel_radius_m": "source:fastsim wheel_radius_m", "body.drag_coefficient": "source:fastsim drag_coef",
    "body.frontal_area_m2": "source:fastsim frontal_area_m2",
    "body.rolling_resistance_coefficient": "source:fastsim wheel_rr_coef",
    "body.wheel_inertia_kg_m2": "source:fastsim wheel_inertia_kg_m2", "body.wheel_count": "source:fastsim num_wheels",
    "body.rotating_mass_factor": "rule:F-rotating", "body.extra_force_n": "rule:F-defaults",
    "body.rolling_resistance_speed_coefficient_s_per_m": "rule:F-defaults",
    "transmission.gear_ratio": "rule:F-gear", "transmission.efficiency": "source:fastsim trans_eff",
    "motor.type": "rule:F-map", "motor.max_power_w": "source:fastsim motor_max_kw",
    "motor.max_torque_n_m": "rule:F-torque", "motor.max_speed_rad_per_s": "rule:F-speed",
    "motor.power_fraction": "source:fastsim motor_pwr_out_frac_grid; rule:F-grid",
    "motor.efficiency_by_power_fraction": "source:fastsim motor_eff_map; rule:F-map",
    "motor.efficiency_scale": "rule:F-defaults", "motor.converter_efficiency": "rule:F-defaults",
    "regen.max_fraction": "source:fastsim max_regen", "regen.fade_speed_m_per_s": "rule:F-fade",
    "battery.capacity_ah": "source:fastsim battery_kwh; rule:F-battery", "battery.soc_min": "source:fastsim min_soc",
    "battery.soc_max": "source:fastsim max_soc", "battery.ocv_soc": "rule:F-battery; source:ORNL Leaf cell",
    "battery.ocv_v": "rule:F-battery; source:ORNL Leaf cell", "battery.internal_resistance_ohm": "rule:F-resistance",
    "battery.max_discharge_power_w": "source:fastsim battery_max_kw; rule:F-unlimited",
    "battery.max_charge_power_w": "source:fastsim battery_max_kw; rule:F-unlimited",
    "battery.cells_in_series": "rule:F-cells", "auxiliary.power_w": "source:fastsim aux_kw",
    "ambient.wind_speed_m_per_s": "rule:F-ambient", "ambient.gravity_m_per_s2": "rule:F-ambient",
}
LEAF_CELL_KEYS = ("battery.capacity_ah", "battery.soc_min", "battery.soc_max", "battery.ocv_soc", "battery.ocv_v",
                  "battery.resistance_soc", "battery.resistance_ohm", "battery.max_discharge_power_w",
                  "battery.max_charge_power_w", "battery.cells_in_series", "battery.cells_in_parallel")


def flat_keys(vehicle: Vehicle) -> list[str]:
    """Every key of a vehicle file as section.key (the top-level strings excluded)."""
    return [f"{sec}.{k}" for sec, tab in vehicle.to_dict().items() if isinstance(tab, dict) for k in tab]


def legacy_provenance(p: Preset, prov: Provenance) -> None:
    for key in flat_keys(p.vehicle):
        if p.name == "mercedes_c_class_paper":
            origin = "source:paper (Ramasamy et al., reasoned in the file); rule:C-class"
        elif p.name == "nissan_leaf_2013_measured_cells" and key in LEAF_CELL_KEYS:
            origin = "source:ORNL Leaf cell; rule:L-cells"
        elif p.name == I3_NAME:
            origin = "source:bmw_i3_spec; rule:I-i3"
        else:
            origin = FASTSIM_KEY_ORIGINS[key]
        prov.add(p.name, key, origin)


def provenance_csv(prov: Provenance) -> bytes:
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["preset", "key", "origin"])
    for row in sorted(prov.rows):
        w.writerow(row)
    return buf.getvalue().encode("utf-8")


def _with_extras(p: Preset, prov: Provenance) -> Preset:
    """The preset with its [performance] (driven axle, published geometry) and [charging] tables, and
    the provenance of their keys (published, or the vehicle file's documented defaults)."""
    tables: dict[str, dict] = {}
    if p.name in DRIVEN_AXLES:
        tables["performance"] = {"driven_axle": DRIVEN_AXLES[p.name]}
    for section, values in PRESET_EXTRAS.get(p.name, ({}, ""))[0].items():
        tables.setdefault(section, {}).update(values)
    if not tables:
        return p
    data = p.vehicle.to_dict()
    data.update(tables)
    vehicle = vehicle_from_dict(data, where=p.name)
    for key in flat_keys(vehicle):
        section, _, name = key.partition(".")
        if section in tables:
            given = name in tables[section]
            prov.add(p.name, key, "source:published_extras; rule:P-extras" if given else "rule:defaults")
    return dataclasses.replace(p, vehicle=vehicle)


def build(shared: Path) -> tuple[dict[str, bytes], list[Preset]]:
    """All output files, as paths relative to the data directory -> content."""
    cell = read_cell_table(shared / CELL_CSV)
    rows = read_fastsim(shared / FASTSIM_CSV)
    epa = read_epa(shared / EPA_CSV)
    standstill, seconds = trips_standstill_w(shared / REAL_DRIVING_DIR)
    if (round(standstill), seconds) != (I3_TRIPS_STANDSTILL_W, I3_TRIPS_STANDSTILL_SECONDS):
        raise SystemExit(f"the summer trips' standstill power is {standstill:.1f} W over {seconds} s, not "
                         "I3_TRIPS_STANDSTILL_W over I3_TRIPS_STANDSTILL_SECONDS")
    by_vehicle = {r["vehicle"]: r for r in rows}
    taken = {spec["values"]["fastsim_row"] for spec in EPA_PRESETS if "fastsim_row" in spec["values"]}
    presets = [fastsim_preset(r, cell) for r in rows if r["vehicle"] not in taken]
    base = next(r for r in rows if r["vehicle"] == LEAF_CELLS_BASE_ROW)
    presets += [c_class_preset(cell), leaf_cells_preset(base, cell), i3_preset(cell)]
    prov = Provenance([])
    for p in presets:
        legacy_provenance(p, prov)
    presets += [epa_preset(spec, epa, by_vehicle, cell, prov) for spec in EPA_PRESETS]
    presets = [_with_extras(p, prov) for p in presets]
    presets.sort(key=lambda p: p.name)
    if len({p.name for p in presets}) != len(presets):
        raise SystemExit("duplicate preset names")
    files: dict[str, bytes] = {}
    for p in presets:
        if p.name == "mercedes_c_class_paper":
            continue  # hand-maintained (C_CLASS_FILE)
        text = p.vehicle.to_toml()
        if read_vehicle_toml(text, is_text=True) != p.vehicle:
            raise SystemExit(f"{p.name}: the TOML text does not load back to the same vehicle")
        files[f"vehicles/{p.name}.toml"] = text.encode("utf-8")
        missing = set(flat_keys(p.vehicle)) - {k for n, k, _ in prov.rows if n == p.name}
        if missing:
            raise SystemExit(f"{p.name}: keys without provenance: {sorted(missing)}")
    files["vehicles/provenance.csv"] = provenance_csv(prov)
    files["vehicles/README.md"] = vehicles_readme(presets, [r for r in rows if r["vehicle"] not in taken], cell,
                                                   epa).encode("utf-8")
    files["vehicles/LICENSE-fastsim-data.txt"] = (shared / FASTSIM_LICENSE).read_bytes()
    files["battery/nissan_leaf_2013_cell_hppc25C_ocv_r0.csv"] = (shared / CELL_CSV).read_bytes()
    files["battery/LICENSE-nissan-leaf-data.txt"] = (shared / CELL_LICENSE).read_bytes()
    files["battery/README.md"] = battery_readme(cell).encode("utf-8")
    return files, presets


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shared", type=Path, default=DEFAULT_SHARED, help="reference data directory (default: %(default)s)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="package data directory (default: %(default)s)")
    parser.add_argument("--check", action="store_true", help="compare with the files on disk; write nothing")
    args = parser.parse_args(argv)
    files, presets = build(args.shared)
    stale = sorted(p.relative_to(args.out).as_posix() for p in (args.out / "vehicles").glob("*.toml")
                   if p.relative_to(args.out).as_posix() not in files and p.name != C_CLASS_FILE.name) \
        if (args.out / "vehicles").is_dir() else []
    differ = [rel for rel, data in sorted(files.items())
              if not (args.out / rel).is_file() or (args.out / rel).read_bytes() != data]
    if args.check:
        for rel in differ:
            print(f"differs: {rel}")
        for rel in stale:
            print(f"stale: {rel}")
        return 1 if differ or stale else 0
    for rel in stale:
        (args.out / rel).unlink()
    for rel, data in sorted(files.items()):
        path = args.out / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if rel in differ:
            path.write_bytes(data)
    for p in presets:
        if read_vehicle_toml(args.out / "vehicles" / f"{p.name}.toml") != p.vehicle:
            raise SystemExit(f"{p.name}: the written file does not load back to the same vehicle")
    print(f"{len(presets)} presets; {len(differ)} file(s) written, {len(stale)} stale removed, in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
