#!/usr/bin/env python
"""Choose the presets' undetermined defaults on the development half of the validation split.

    PYTHONPATH=src .venv/bin/python scripts/choose_preset_defaults.py

    PYTHONPATH=src .venv/bin/python scripts/choose_preset_defaults.py --at-chosen-braking

For every combination of the candidates in scripts/build_presets.py (NOLOAD_SCALING, DRAG_CANDIDATES,
INVERTER_CANDIDATES, REGEN_CANDIDATES, AUX_CANDIDATES) it simulates the presets of the development
half only (tractive.studies.epa.split_of; flagged references left out) on UDDS and HWFET and prints
bias, mean |error| and worst |error| per cycle. ``--at-chosen-braking`` holds the braking and the
auxiliary load at REGEN_DEFAULT and AUX_DEFAULT (the no-load and inverter candidates only). The
held-out half is never simulated here.
"""

import argparse
import itertools
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from tractive.studies.epa import reference_points, CHARGER_EFFICIENCY
from tractive.vehicle.presets import load_vehicle
from tractive.chain.simulate import simulate
from tractive.cycles.library import load_cycle
import build_presets as bp
parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("--at-chosen-braking", action="store_true",
                    help="hold braking and auxiliary load at their chosen defaults")
args = parser.parse_args()
regen_candidates = ({bp.REGEN_DEFAULT: bp.REGEN_CANDIDATES[bp.REGEN_DEFAULT]} if args.at_chosen_braking
                    else bp.REGEN_CANDIDATES)
aux_candidates = {bp.AUX_DEFAULT: bp.AUX_CANDIDATES[bp.AUX_DEFAULT]} if args.at_chosen_braking else bp.AUX_CANDIDATES
refs = reference_points()
dev = refs[(refs["split"] == "development") & (refs["flag"] == "")]
specs = {s["name"]: s for s in bp.EPA_PRESETS}
# the drive system of each car's EPA rows (the packaged copy of the test car list), for R-drive-units
epa = bp.read_epa(Path(__file__).resolve().parent.parent / "src/tractive/data/reference/epa_2022_test_car_list_bev.csv")
units = {name: bp.drive_units(bp._epa_rows(epa, specs[name])[0]["drive"]) for name in dev["preset"].unique()}
cyc = {c: load_cycle(c) for c in ("udds", "hwfet")}
rows = []
for (nk, nv), ik, dk in itertools.product(bp.NOLOAD_SCALING.items(), bp.INVERTER_CANDIDATES, bp.DRAG_CANDIDATES):
    maps, conv = {}, {}
    for name in dev["preset"].unique():
        v = load_vehicle(name); m = v.motor
        mt = bp._value(specs[name], "motor"); mt = mt[0] if mt else bp.DEFAULT_MOTOR
        maps[name] = bp.motor_map(mt, m.max_power_w, m.max_speed_rad_per_s, m.max_torque_n_m, bp.BASE_SPEED_RAD_S, nv,
                                  bp.inverter_in_map(ik), dk, units[name])[2]
        semi = bp._value(specs[name], "inverter")
        conv[name] = bp.inverter_efficiency(semi[0] if semi else bp.DEFAULT_INVERTER, ik)
    for (rk, rv), (ak, av) in itertools.product(regen_candidates.items(), aux_candidates.items()):
        errs = {"udds": [], "hwfet": []}
        for r in dev.itertuples():
            v = load_vehicle(r.preset).replace(**{f"regen.{k}": x for k, x in rv.items()}, **{
                "auxiliary.power_w": av, "motor.map_efficiency": maps[r.preset],
                "motor.converter_efficiency": conv[r.preset]})
            dc = simulate(v, cyc[r.cycle]).summary["consumption_wh_per_km"]
            errs[r.cycle].append(100 * (dc / CHARGER_EFFICIENCY / r.reference_ac_wh_per_km - 1))
        out = []
        for c, e in errs.items():
            e = np.array(e); out.append(f"{c}: bias {e.mean():+5.1f} mean {np.abs(e).mean():4.1f} worst {np.abs(e).max():4.1f}")
        print(f"{nk:20s} {ik:17s} {dk:13s} {rk:22s} {ak:24s}", " | ".join(out), flush=True)
