"""Tests of tractive.vehicle.presets and the vehicle files shipped in tractive/data/vehicles.

The expected values below are literals copied from the project's reference table
(fastsim_bev_parameters.csv) and from the paper; the tests never read the reference data set
itself, only the package's own files.
"""

from __future__ import annotations

import csv
import io
import math
import re
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tractive import InvalidInputError
from tractive.vehicle.presets import list_presets, load_vehicle, preset_table
from tractive.vehicle.params import Vehicle, dumps_toml, read_vehicle_toml

DATA = resources.files("tractive") / "data"
VEHICLES = DATA / "vehicles"
RPM = 2.0 * math.pi / 60.0

# Straight from fastsim_bev_parameters.csv (mass: mass_kg_override if given, else
# mass_kg_fastsim3_total). kW and kWh as in the file.
FASTSIM_ROWS = {
    "chevrolet_bolt_2017": dict(
        mass_kg=1757.77, drag_coef=0.29, frontal_area_m2=2.845, wheel_rr_coef=0.0073, wheel_radius_m=0.336,
        wheel_inertia_kg_m2=0.815, num_wheels=4, motor_max_kw=150.0, battery_max_kw=160.0, battery_kwh=60.0,
        min_soc=0.05, max_soc=0.98, trans_eff=0.98, aux_kw=0.25, max_regen=0.98, motor_eff_map=None),
    "renault_zoe_ze50_r135_2022": dict(
        mass_kg=1600.0, drag_coef=0.33, frontal_area_m2=2.5121646, wheel_rr_coef=0.009, wheel_radius_m=0.31045,
        wheel_inertia_kg_m2=0.815, num_wheels=4, motor_max_kw=100.0, battery_max_kw=1000.0, battery_kwh=54.66,
        min_soc=0.029, max_soc=0.98, trans_eff=0.92, aux_kw=0.25, max_regen=0.98, motor_eff_map=None),
    "ford_f150_lightning_4wd_2022": dict(
        mass_kg=2728.358, drag_coef=0.44, frontal_area_m2=3.435086194, wheel_rr_coef=0.0065, wheel_radius_m=0.4169,
        wheel_inertia_kg_m2=0.815, num_wheels=4, motor_max_kw=317.6686403, battery_max_kw=333.5520723, battery_kwh=98.0,
        min_soc=0.05, max_soc=0.98, trans_eff=0.98, aux_kw=0.2, max_regen=0.98,
        motor_eff_map=[0.84, 0.86, 0.88, 0.9, 0.91, 0.92, 0.94, 0.95, 0.95, 0.94, 0.93]),
}
FASTSIM_DEFAULT_MAP = (0.84, 0.86, 0.88, 0.90, 0.91, 0.92, 0.94, 0.95, 0.95, 0.94, 0.93)
POWER_FRACTION_GRID = (0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0)
EXTRA_PRESETS = {"mercedes_c_class_paper", "nissan_leaf_2013_measured_cells", "bmw_i3_60ah_2014"}


def _cell_table():
    """The shipped Leaf cell table: (soc, ocv_v, r0_dis_ohm), SOC increasing, measured rows only."""
    text = (DATA / "battery" / "nissan_leaf_2013_cell_hppc25C_ocv_r0.csv").read_text(encoding="utf-8")
    rows = sorted((float(r["soc"]), float(r["ocv_v"]), float(r["r0_dis_ohm"]))
                  for r in csv.DictReader(io.StringIO(text)) if r["ocv_v"])
    return tuple(np.array(c) for c in zip(*rows))


def _readme_table_names() -> list[str]:
    text = (VEHICLES / "README.md").read_text(encoding="utf-8")
    return re.findall(r"^\| `([a-z0-9_]+)` \|", text, flags=re.MULTILINE)


# --------------------------------------------------------------------------------------------------
# The library of presets
# --------------------------------------------------------------------------------------------------

def test_list_presets_is_sorted_and_matches_files():
    names = list_presets()
    assert names == sorted(names)
    assert len(names) == 88  # 14 FASTSim rows, 71 from the EPA test car list, the paper's car, the cell car, the i3
    assert EXTRA_PRESETS | set(FASTSIM_ROWS) <= set(names)
    stems = sorted(p.name[:-5] for p in VEHICLES.iterdir() if p.name.endswith(".toml"))
    assert names == stems
    for name in names:
        assert re.fullmatch(r"[a-z0-9]+(_[a-z0-9]+)*", name), name


@pytest.mark.parametrize("name", list_presets())
def test_preset_loads_and_round_trips(name):
    v = load_vehicle(name)
    assert isinstance(v, Vehicle)
    assert v.name and v.description and v.source
    assert read_vehicle_toml(v.to_toml(), is_text=True) == v
    # The shipped file is the canonical text of the vehicle (as the build script writes it); the
    # paper's car is written by hand, with its reasoning in comments: the same once they are stripped.
    text = (VEHICLES / f"{name}.toml").read_text(encoding="utf-8")
    if name == "mercedes_c_class_paper":
        text = "\n".join(line for line in text.splitlines() if line and not line.startswith("#")) + "\n"
        assert text == v.to_toml().replace("\n\n", "\n")
    else:
        assert text == v.to_toml()


def test_presets_are_cached():
    assert load_vehicle("chevrolet_bolt_2017") is load_vehicle("chevrolet_bolt_2017")
    assert load_vehicle("Chevrolet Bolt 2017") is load_vehicle("chevrolet_bolt_2017")


def test_preset_table():
    table = preset_table()
    assert isinstance(table, pd.DataFrame)
    assert list(table["name"]) == list_presets()
    assert list(table.columns) == ["name", "title", "mass_kg", "drag_coefficient", "frontal_area_m2", "coast_down",
                                   "motor_type", "max_power_w", "usable_energy_j", "source"]
    bolt = table.set_index("name").loc["chevrolet_bolt_2017"]
    assert bolt["title"] == "2017 Chevrolet Bolt"
    assert bolt["mass_kg"] == 1757.77
    assert bolt["drag_coefficient"] == 0.29
    assert bolt["motor_type"] == "power_fraction_map"
    assert bolt["max_power_w"] == 150e3
    assert bolt["usable_energy_j"] == load_vehicle("chevrolet_bolt_2017").battery.usable_energy_j
    assert table.set_index("name").loc["mercedes_c_class_paper", "motor_type"] == "pmdc"
    assert table["usable_energy_j"].gt(0).all()


# --------------------------------------------------------------------------------------------------
# FASTSim presets against the source table
# --------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(FASTSIM_ROWS))
def test_fastsim_values_match_the_source(name):
    row = FASTSIM_ROWS[name]
    v = load_vehicle(name)
    assert v.body.mass_kg == row["mass_kg"]
    assert v.body.drag_coefficient == row["drag_coef"]
    assert v.body.frontal_area_m2 == row["frontal_area_m2"]
    assert v.body.rolling_resistance_coefficient == row["wheel_rr_coef"]
    assert v.body.wheel_radius_m == row["wheel_radius_m"]
    assert v.body.wheel_inertia_kg_m2 == row["wheel_inertia_kg_m2"]
    assert v.body.wheel_count == row["num_wheels"]
    assert v.body.rotating_mass_factor == 1.0
    assert v.road_load is None
    assert v.transmission.efficiency == row["trans_eff"]
    assert v.transmission.gear_ratio == 9.0
    assert v.motor.type == "power_fraction_map"
    assert v.motor.max_power_w == pytest.approx(row["motor_max_kw"] * 1e3, rel=1e-12)
    assert v.motor.max_torque_n_m == pytest.approx(row["motor_max_kw"] * 1e3 / (4000 * RPM), rel=1e-10)
    assert v.motor.max_speed_rad_per_s == pytest.approx(14000 * RPM, rel=1e-10)
    assert v.motor.regen_power_limit_w == v.motor.max_power_w
    assert v.motor.regen_torque_limit_n_m == v.motor.max_torque_n_m
    assert v.motor.power_fraction == POWER_FRACTION_GRID
    expected_map = FASTSIM_DEFAULT_MAP if row["motor_eff_map"] is None else tuple(row["motor_eff_map"])
    assert v.motor.efficiency_by_power_fraction == pytest.approx(expected_map, abs=1e-12)
    assert v.regen.max_fraction == row["max_regen"]
    assert v.regen.fade_speed_m_per_s == 3.0
    assert v.battery.soc_min == row["min_soc"]
    assert v.battery.soc_max == row["max_soc"]
    assert v.battery.max_discharge_power_w == pytest.approx(row["battery_max_kw"] * 1e3, rel=1e-12)
    assert v.battery.max_charge_power_w == v.battery.max_discharge_power_w
    assert v.battery.cells_in_series == 96
    assert v.battery.cells_in_parallel is None
    assert v.auxiliary.power_w == pytest.approx(row["aux_kw"] * 1e3, rel=1e-12)
    assert v.ambient.wind_speed_m_per_s == 0.0
    assert v.ambient.density_kg_per_m3 == 1.225
    assert "fastsim_bev_parameters.csv" in v.source and "LICENSE-fastsim-data.txt" in v.source


@pytest.mark.parametrize("name", sorted(FASTSIM_ROWS))
def test_fastsim_usable_energy_matches_kwh_times_soc_window(name):
    # capacity_ah is chosen so that the energy at the OCV between SOC 0 and 1 is battery_kwh. The
    # OCV is not flat (3.42 V per cell at SOC 0 to 4.18 V at SOC 1), so the energy between
    # soc_min and soc_max is not exactly battery_kwh x (soc_max - soc_min): a window that leaves
    # out the low-voltage bottom holds a little more than its share. For these windows the excess
    # is below 0.5 %; with this OCV table even a window of 0.8 of the range at either end
    # (0-0.8 or 0.2-1) is off by less than 2 %. So 3 % allows for the OCV shape with margin, and
    # still catches a wrong unit, a wrong cell count or an SOC window that was not applied.
    row = FASTSIM_ROWS[name]
    expected_j = row["battery_kwh"] * 3.6e6 * (row["max_soc"] - row["min_soc"])
    assert load_vehicle(name).battery.usable_energy_j == pytest.approx(expected_j, rel=0.03)


def test_fastsim_pack_has_the_leaf_cell_ocv_shape():
    soc, ocv, _ = _cell_table()
    bat = load_vehicle("chevrolet_bolt_2017").battery
    inside = np.clip(soc, 0.0, 1.0)
    np.testing.assert_allclose(bat.emf_at(inside), 96 * ocv, rtol=1e-10)
    assert bat.ocv_soc[0] == 0.0 and bat.ocv_soc[-1] == 1.0
    # SOC 0 is extrapolated linearly from the lowest measured segment.
    slope = (ocv[1] - ocv[0]) / (soc[1] - soc[0])
    assert bat.ocv_v[0] == pytest.approx(96 * (ocv[0] - soc[0] * slope), rel=1e-10)


# --------------------------------------------------------------------------------------------------
# The two presets that are not rows of the FASTSim table
# --------------------------------------------------------------------------------------------------

def test_leaf_measured_cells_pack():
    soc, ocv, r0 = _cell_table()
    v = load_vehicle("nissan_leaf_2013_measured_cells")
    bat = v.battery
    assert (bat.cells_in_series, bat.cells_in_parallel) == (96, 2)
    assert bat.capacity_ah == pytest.approx(2 * 31.23, rel=1e-12)
    assert (bat.soc_min, bat.soc_max) == (0.05, 0.95)
    assert bat.internal_resistance_ohm is None
    assert float(bat.resistance_at(0.5)) == pytest.approx(96 / 2 * np.interp(0.5, soc, r0), rel=1e-10)
    assert float(bat.resistance_at(0.3)) == pytest.approx(96 / 2 * np.interp(0.3, soc, r0), rel=1e-10)
    assert float(bat.emf_at(0.5)) == pytest.approx(96 * np.interp(0.5, soc, ocv), rel=1e-10)
    # Everything else is the FASTSim "2016 Leaf 24 kWh" row.
    base = load_vehicle("nissan_leaf_24kwh_2016")
    assert v.body == base.body and v.motor == base.motor and v.transmission == base.transmission
    assert v.body.mass_kg == 1612.897 and v.motor.max_power_w == 80e3


def test_c_class_paper_preset():
    v = load_vehicle("mercedes_c_class_paper")
    assert v.body.mass_kg == 1625.0
    assert v.body.drag_coefficient == 0.26
    assert v.body.frontal_area_m2 == 2.2
    assert v.body.rolling_resistance_coefficient == 0.013
    assert v.body.wheel_radius_m == 0.317
    assert v.ambient.wind_speed_m_per_s == 1.25
    assert v.ambient.gravity_m_per_s2 == 9.81
    assert v.ambient.density_kg_per_m3 == 1.225
    m = v.motor
    assert m.type == "pmdc"
    assert (m.motor_constant_v_s_per_rad, m.armature_resistance_ohm) == (3.0, 0.1)
    assert m.max_torque_n_m == 550.0
    assert m.max_power_w == pytest.approx(384.87 * 745.7, rel=1e-5)
    assert m.max_speed_rad_per_s == pytest.approx(6000 * RPM, rel=1e-10)
    # 250 km/h at 6000 rpm through the one fixed ratio and the 0.317 m wheel.
    top_speed_kmh = m.max_speed_rad_per_s / v.transmission.gear_ratio * v.body.wheel_radius_m * 3.6
    assert top_speed_kmh == pytest.approx(250.0, rel=1e-9)
    assert v.transmission.efficiency == 0.97
    assert (v.regen.max_fraction, v.regen.fade_speed_m_per_s) == (0.9, 3.0)
    bat = v.battery
    assert (bat.cells_in_series, bat.cells_in_parallel) == (51, 3)
    assert bat.capacity_ah == pytest.approx(3 * 31.23, rel=1e-12)
    assert bat.internal_resistance_ohm == pytest.approx(51 * 1.57e-3 / 3, rel=1e-10)
    assert (bat.soc_min, bat.soc_max) == (0.1, 0.9)
    assert bat.emf_v == 200.0 and bat.start_soc == 0.5  # the paper's constant EMF, read at 50 % SOC
    assert m.armature_inductance_h == 0.005
    c = v.controller
    assert (c.proportional_gain_per_v, c.integral_gain_per_v_s, c.initial_integrator) == (1e-3, 0.2, 0.1)
    assert v.auxiliary.power_w == 300.0


# --------------------------------------------------------------------------------------------------
# load_vehicle with files, and its errors
# --------------------------------------------------------------------------------------------------

def test_load_vehicle_by_path(tmp_path):
    bolt = load_vehicle("chevrolet_bolt_2017")
    path = tmp_path / "my_car.toml"
    path.write_text(bolt.to_toml(), encoding="utf-8")
    assert load_vehicle(path) == bolt
    assert load_vehicle(str(path)) == bolt
    other = tmp_path / "vehicle_without_suffix"
    other.write_text(bolt.replace(**{"body.mass_kg": 1900.0}).to_toml(), encoding="utf-8")
    assert load_vehicle(str(other)).body.mass_kg == 1900.0


def test_load_vehicle_missing_toml_file(tmp_path):
    with pytest.raises(InvalidInputError, match="does not exist"):
        load_vehicle(str(tmp_path / "nowhere.toml"))


@pytest.mark.parametrize("typed, nearest", [
    ("chevrolet_bolt", "chevrolet_bolt_2017"),
    ("tesla_model_3_rwd_2021", "tesla_model_3_rwd_2022"),
    ("c_class", "mercedes_c_class_paper"),
])
def test_unknown_preset_names_the_nearest(typed, nearest):
    with pytest.raises(InvalidInputError) as info:
        load_vehicle(typed)
    message = str(info.value)
    assert f"nearest preset: '{nearest}'" in message
    assert f"presets: {len(list_presets())} presets, nearest " in message
    assert "list_presets()" in message and len(message) < 600


def test_load_vehicle_rejects_a_non_string():
    with pytest.raises(InvalidInputError, match="preset name or a file path"):
        load_vehicle(42)


def _write_variant(tmp_path, edit) -> Path:
    data = load_vehicle("chevrolet_bolt_2017").to_dict()
    edit(data)
    path = tmp_path / "variant.toml"
    path.write_text(dumps_toml(data), encoding="utf-8")
    return path


def test_typo_key_is_named_with_suggestion(tmp_path):
    def edit(d):
        d["body"]["mass_kgg"] = d["body"].pop("mass_kg")

    with pytest.raises(InvalidInputError) as info:
        load_vehicle(_write_variant(tmp_path, edit))
    message = str(info.value)
    assert "mass_kgg" in message
    assert "did you mean 'mass_kg'" in message


def test_negative_mass_names_the_key_and_range(tmp_path):
    def edit(d):
        d["body"]["mass_kg"] = -1.0

    with pytest.raises(InvalidInputError) as info:
        load_vehicle(_write_variant(tmp_path, edit))
    message = str(info.value)
    assert "body.mass_kg" in message
    assert "> 0 kg and <= 100000 kg" in message


def test_a_folder_given_as_the_vehicle_is_named_a_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "cars").mkdir()
    with pytest.raises(InvalidInputError, match="vehicle 'cars' is a folder, not a vehicle TOML file or a preset"):
        load_vehicle("cars")
    for blank in ("", "  "):  # not the current folder, nor a preset 'nearest' to nothing
        with pytest.raises(InvalidInputError, match=f"vehicle '{blank}' is blank; give a preset name"):
            load_vehicle(blank)


def test_replace_with_a_key_without_its_section_names_the_section():
    bolt = load_vehicle("chevrolet_bolt_2017")
    with pytest.raises(InvalidInputError, match="named with its section, here 'body.mass_kg'$"):
        bolt.replace(mass_kg=2000.0)
    with pytest.raises(InvalidInputError, match="'transmission.efficiency' or 'motor.efficiency'"):
        bolt.replace(efficiency=0.9)
    with pytest.raises(InvalidInputError, match="unknown key 'heft' in vehicle; valid keys: name,"):
        bolt.replace(heft=2000.0)
    assert bolt.replace(name="renamed").name == "renamed"  # a top-level key needs no section


# --------------------------------------------------------------------------------------------------
# Package data: attribution and licences
# --------------------------------------------------------------------------------------------------

def test_every_vehicle_file_is_in_the_readme_table():
    listed = _readme_table_names()
    assert len(listed) == len(set(listed))
    files = sorted(p.name for p in VEHICLES.iterdir() if p.is_file())
    presets = sorted(name[:-5] for name in files if name.endswith(".toml"))
    assert sorted(listed) == presets
    others = set(files) - {f"{p}.toml" for p in presets}
    assert others == {"README.md", "LICENSE-fastsim-data.txt", "provenance.csv"}
    readme = (VEHICLES / "README.md").read_text(encoding="utf-8")
    assert "LICENSE-fastsim-data.txt" in readme
    assert "FASTSim" in (VEHICLES / "LICENSE-fastsim-data.txt").read_text(encoding="utf-8")


def test_battery_data_has_origin_and_licence():
    names = sorted(p.name for p in (DATA / "battery").iterdir() if p.is_file())
    assert names == ["LICENSE-nissan-leaf-data.txt", "README.md", "nissan_leaf_2013_cell_hppc25C_ocv_r0.csv"]
    readme = (DATA / "battery" / "README.md").read_text(encoding="utf-8")
    for needle in ("ORNL", "10.5281/zenodo.2580327",
                   "batterysim/nissan-leaf-data", "MIT"):
        assert needle in readme
    assert "MIT License" in (DATA / "battery" / "LICENSE-nissan-leaf-data.txt").read_text(encoding="utf-8")
    soc, ocv, r0 = _cell_table()
    assert len(soc) == 10 and ocv.max() == 4.182 and ocv.min() == 3.531


def test_cell_keys_and_pack_values_are_not_mixed():
    from tractive.errors import InvalidInputError
    from tractive.vehicle.params import read_vehicle_toml

    text = load_vehicle("chevrolet_bolt_2017").to_toml()
    start = text.index("[battery]")
    end = text.index("[auxiliary]")
    mixed = text[:start] + (
        "[battery]\ncells_in_series = 96\ncells_in_parallel = 2\ncell_capacity_ah = 33.1\ncell_emf_v = 3.7\n"
        "cell_resistance_ohm = 0.0016\ncapacity_ah = 999\nsoc_min = 0.1\nsoc_max = 0.9\n\n"
    ) + text[end:]
    with pytest.raises(InvalidInputError, match="battery.capacity_ah cannot be given with cell keys"):
        read_vehicle_toml(mixed, is_text=True)



# --------------------------------------------------------------------------------------------------
# Presets built from the EPA test car list, and the provenance of every key
# --------------------------------------------------------------------------------------------------

def _provenance() -> pd.DataFrame:
    return pd.read_csv(io.StringIO((VEHICLES / "provenance.csv").read_text(encoding="utf-8")), dtype=str,
                       keep_default_na=False)


def _flat(v: Vehicle) -> dict:
    return {f"{sec}.{k}": x for sec, tab in v.to_dict().items() if isinstance(tab, dict) for k, x in tab.items()}


def test_every_key_of_every_preset_is_traceable():
    """Fails if a preset file holds a parameter that has no source or documented rule."""
    prov = _provenance()
    assert list(prov.columns) == ["preset", "key", "origin"]
    assert not prov.duplicated(["preset", "key"]).any()
    readme = (VEHICLES / "README.md").read_text(encoding="utf-8")
    rules = set(re.findall(r"`([A-Z]-[a-z0-9-]+)`", readme))
    sources = set(re.findall(r"^- `([a-z0-9_]+)`: ", readme, flags=re.MULTILINE))
    known_sources = sources | {"epa", "fastsim", "ORNL", "paper"}
    by_preset = {name: set(part["key"]) for name, part in prov.groupby("preset")}
    assert set(by_preset) == set(list_presets())
    for name in list_presets():
        keys = set(_flat(load_vehicle(name)))
        assert keys == by_preset[name], (name, keys ^ by_preset[name])
    for origin in prov["origin"]:
        parts = [p.strip() for p in origin.split(";") if p.strip()]
        assert parts, origin
        for part in parts:
            kind, _, what = part.partition(":")
            assert kind in ("source", "rule"), origin
            ident = what.split(" ")[0]
            if kind == "rule":
                assert ident in rules or ident == "defaults", (origin, ident)
            else:
                assert ident in known_sources, (origin, ident)


EPA_KG_PER_LB = 0.45359237
N_PER_LBF = 4.4482216152605
MPH = 0.44704


def _epa_rows(ref) -> pd.DataFrame:
    epa = pd.read_csv(io.StringIO((DATA / "reference" / "epa_2022_test_car_list_bev.csv").read_text(encoding="utf-8")),
                      dtype={"test_vehicle_id": str, "make": str, "model": str})
    sel = epa[(epa["make"] == ref.epa_make) & (epa["model"] == ref.epa_model)
              & (epa["test_vehicle_id"] == ref.epa_test_vehicle_id)
              & epa["test_procedure"].isin(["Charge Depleting UDDS", "Charge Depleting Highway"])
              & epa["rnd_adj_fe_raw"].notna()]
    assert len(sel) >= 2
    return sel


def _references():
    text = (DATA / "reference" / "preset_references.csv").read_text(encoding="utf-8")
    return pd.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)


def test_epa_presets_carry_their_test_weight_and_road_load():
    refs = _references()
    assert len(refs) >= 40
    for ref in refs.itertuples(index=False):
        v = load_vehicle(ref.preset)
        rows = _epa_rows(ref)
        assert v.body.mass_kg == pytest.approx(rows["etw_lb"].mean() * EPA_KG_PER_LB, rel=1e-9)
        assert v.road_load.a_n == pytest.approx(rows["target_A_lbf"].mean() * N_PER_LBF, rel=1e-9)
        assert v.road_load.b_n_per_m_per_s == pytest.approx(rows["target_B_lbf_per_mph"].mean() * N_PER_LBF / MPH,
                                                            rel=1e-9, abs=1e-12)
        assert v.road_load.c_n_per_m2_per_s2 == pytest.approx(rows["target_C_lbf_per_mph2"].mean() * N_PER_LBF / MPH**2,
                                                              rel=1e-9)
        # the SI columns of the EPA file (converted independently, rounded) agree
        assert v.road_load.a_n == pytest.approx(rows["target_A_N"].mean(), rel=2e-3)
        hp = float(rows["rated_hp"].iloc[0])
        if hp >= 60:
            assert v.motor.max_power_w == pytest.approx(hp * 745.69987158227022, rel=1e-9)
        driven = 2 if rows["drive"].iloc[0].startswith("2-Wheel") else 4
        assert v.body.wheel_count == driven


def _loss(c, motor, power, w, t, base):
    # the README's loss model, written out independently of the build script: the chosen no-load losses are
    # those of the 150 kW reference unit at half the coefficients (s = 0, m = 0.5), and the map is the motor's
    # alone (rule R-inverter, split: no c_0, the inverter is motor.converter_efficiency)
    x, y = t / (power / base), w / base
    flux = min(1.0, 1.0 / y**2)
    p_nl = 150e3 * 0.5
    frac = c["c_fe"] * y**1.5 + c["c_w"] * y**3
    if motor == "induction":
        frac += c["c_mag"] * flux
    if motor == "eesm":
        frac += c["c_field"] * (0.25 + 0.75 * min(x, 1.0)) ** 2 * flux
    return power * c["c_cu"] * x * x + p_nl * frac


COEFFICIENTS = {
    "pmsm": {"c_cu": 0.035, "c_fe": 0.006, "c_w": 0.0015, "c_0": 0.004},
    "induction": {"c_cu": 0.050, "c_fe": 0.006, "c_w": 0.0015, "c_0": 0.004, "c_mag": 0.006},
    "eesm": {"c_cu": 0.035, "c_fe": 0.004, "c_w": 0.0015, "c_0": 0.004, "c_field": 0.010},
}


@pytest.mark.parametrize("name, motor", [("hyundai_ioniq_5_long_range_rwd_2022", "pmsm"),
                                         ("audi_e_tron_55_sportback_2022", "induction"),
                                         ("bmw_i4_edrive40_18in_2022", "eesm")])
def test_motor_map_is_the_documented_loss_model(name, motor):
    readme = (VEHICLES / "README.md").read_text(encoding="utf-8")
    assert "Chosen: `reference_unit_half` (s = 0, m = 0.5)" in readme
    assert "Chosen: `split_sic_gain_5`." in readme
    assert "Chosen: `added`" in readme  # the drive unit's drag at zero torque is in the map (DRAG_CANDIDATES)
    m = load_vehicle(name).motor
    assert m.type == "speed_torque_map"
    base = 150e3 / 312.0
    assert m.max_torque_n_m == pytest.approx(m.max_power_w / base, rel=1e-10)
    table = np.array(m.map_efficiency)
    assert (table > 0).all() and (table < 1).all()
    for i in range(1, len(m.map_speed_rad_per_s)):
        for j in range(1, len(m.map_torque_n_m)):
            w, t = m.map_speed_rad_per_s[i], m.map_torque_n_m[j]
            expected = w * t / (w * t + _loss(COEFFICIENTS[motor], motor, m.max_power_w, w, t, base))
            assert table[i, j] == pytest.approx(expected, rel=1e-9)
    # at light load the induction and separately excited maps lose more than the PMSM one of the same power
    assert table[:, 0].tolist() == table[:, 1].tolist()  # zero torque: the next grid point's value


def test_epa_preset_batteries_and_braking():
    for ref in _references().itertuples(index=False):
        v = load_vehicle(ref.preset)
        bat = v.battery
        # R-battery-cells: the published count (the Model 3 RWD's 106 LFP cells), else 96 or 192 by voltage class
        assert bat.cells_in_series in ((106,) if ref.preset == "tesla_model_3_rwd_2022" else (96, 192))
        assert 0.0 <= bat.soc_min < bat.soc_max <= 1.0
        assert bat.usable_energy_j / 3.6e6 > 20.0
        assert (v.regen.max_fraction, v.regen.fade_speed_m_per_s, v.regen.max_deceleration_m_per_s2) == (1.0, 4.3, 0.9)
        assert v.auxiliary.power_w == 353.0  # R-aux: the i3 summer trips' standstill power
        assert set(v.transmission.efficiencies) == {0.98}
    kona = load_vehicle("hyundai_kona_electric_2022")
    assert kona.motor.max_power_w == 150e3 and kona.transmission.gear_ratio == 7.981
    assert load_vehicle("chevrolet_bolt_ev_2022").transmission.gear_ratio == 7.05
    # the owner's manuals' ratios (9.03:1 Model 3, 9:1 Model Y)
    assert load_vehicle("tesla_model_3_long_range_awd_2022").transmission.gear_ratio == 9.03
    assert load_vehicle("tesla_model_y_performance_awd_2022").transmission.gear_ratio == 9.0


# Rule R-inverter: a silicon-carbide inverter where a source says so, at Lucid's published 99.5 %; a silicon
# IGBT inverter elsewhere, lower by the published 5-point drive-cycle gain of SiC (3-5 %; 5 % more range)
SIC_PRESETS = ["tesla_model_3_rwd_2022", "tesla_model_3_long_range_awd_2022", "tesla_model_y_rwd_2022",
               "tesla_model_y_performance_awd_2022", "lucid_air_grand_touring_2022", "lucid_air_dream_range_2022",
               "hyundai_ioniq_5_long_range_awd_2022", "kia_ev6_standard_range_rwd_2022"]
IGBT_PRESETS = ["porsche_taycan_rwd_2022", "audi_e_tron_s_2022", "bmw_i4_m50_20in_2022", "tesla_model_s_plaid_21in_2022",
                "volkswagen_id4_pro_2022", "chevrolet_bolt_euv_2022", "hyundai_kona_electric_2022"]


def test_inverter_efficiency_by_semiconductor():
    prov = _provenance()
    origin = dict(zip(zip(prov["preset"], prov["key"]), prov["origin"]))
    for name in SIC_PRESETS:
        assert load_vehicle(name).motor.converter_efficiency == 0.995, name
        first = origin[(name, "motor.converter_efficiency")].split("; ")[0]  # the car's own SiC source first
        assert first in ("source:tesla_sic", "source:lucid_inverter", "source:egmp_sic"), (name, first)
    for name in IGBT_PRESETS:
        assert load_vehicle(name).motor.converter_efficiency == pytest.approx(0.995 - 0.05, rel=1e-12), name
    for name in SIC_PRESETS + IGBT_PRESETS:
        assert "rule:R-inverter (split_sic_gain_5)" in origin[(name, "motor.converter_efficiency")]
    readme = (VEHICLES / "README.md").read_text(encoding="utf-8")
    assert "99.5 %" in readme and "3-5 %" in readme
    # the chain takes the inverter's loss as the converter's: a SiC car's converter loss is about a tenth of
    # that of the same car with the IGBT inverter (0.5 % against 5.5 % of the motor's electrical power)
    from tractive.chain.simulate import simulate
    from tractive.cycles import load_cycle

    v = load_vehicle("tesla_model_3_rwd_2022")
    sic = simulate(v, load_cycle("hwfet")).summary
    igbt = simulate(v.replace(**{"motor.converter_efficiency": 0.945}), load_cycle("hwfet")).summary
    assert igbt["converter_loss_j"] > 8 * sic["converter_loss_j"] > 0
    assert igbt["consumption_wh_per_km"] > sic["consumption_wh_per_km"] * 1.04


# Porsche Taycan and Audi e-tron GT: the published two-speed rear gearbox (15.5:1 and 8.05:1)
TWO_SPEED_PRESETS = ["porsche_taycan_rwd_2022", "porsche_taycan_turbo_s_cross_turismo_2022", "audi_e_tron_gt_2022",
                     "audi_rs_e_tron_gt_2022"]


@pytest.mark.parametrize("name", TWO_SPEED_PRESETS)
def test_two_speed_presets_carry_the_published_ratios(name):
    t = load_vehicle(name).transmission
    assert t.gear_ratio is None and t.ratios == (15.5, 8.05)
    assert t.efficiencies == (0.98, 0.98) and t.rule == "best_efficiency"
    v = load_vehicle(name)
    assert v.name in repr(v) and "15.5 / 8.05" in v._repr_html_()


def test_two_speed_taycan_shifts_and_uses_second_gear_at_speed():
    from tractive.chain.simulate import simulate
    from tractive.cycles import DriveCycle, load_cycle

    v = load_vehicle("porsche_taycan_rwd_2022")
    gear = simulate(v, load_cycle("us06")).timeseries["gear"].to_numpy()
    assert set(gear.tolist()) == {1, 2}  # it shifts on US06
    # first gear (15.5:1) reaches only 15000 rpm / 15.5 x the wheel radius, about 130 km/h: above it, second
    top_first_gear = v.motor.max_speed_rad_per_s / 15.5 * v.body.wheel_radius_m
    t = np.arange(0.0, 41.0)
    ramp = DriveCycle(name="ramp", time_s=t, speed_m_per_s=np.minimum(1.2 * t, 45.0))
    ts = simulate(v, ramp).timeseries
    speed, gear = ts["speed_m_per_s"].to_numpy(), ts["gear"].to_numpy()
    assert speed.max() > top_first_gear * 1.1
    assert (gear[speed > top_first_gear] == 2).all()
    # the motor turns at the step's mean wheel speed times the ratio of the gear in use
    ratio = np.where(gear == 1, 15.5, 8.05)[1:]
    mean_speed = 0.5 * (speed[1:] + speed[:-1])
    np.testing.assert_allclose(ts["motor_speed_rad_per_s"].to_numpy()[1:], mean_speed / v.body.wheel_radius_m * ratio,
                               rtol=1e-6)


def _rolling_radius(width_mm, aspect_pct, rim_in):
    # rule R-tyre written out: (rim / 2 + sidewall) x 0.98
    return (rim_in * 0.0254 / 2 + width_mm / 1000 * aspect_pct / 100) * 0.98


@pytest.mark.parametrize("name, tyre", [
    ("tesla_model_y_rwd_2022", (255, 45, 19)),                   # smallest listed: 255/45R19
    ("tesla_model_s_plaid_21in_2022", (295, 30, 21)),            # the EPA name's 21 in, rear tyre
    ("tesla_model_s_plaid_19in_2022", (285, 40, 19)),
    ("porsche_taycan_4s_2022", (275, 45, 19)),                   # staggered: the rear
    ("ford_mustang_mach_e_gt_2022", (245, 45, 20)),
    ("ford_mustang_mach_e_standard_range_rwd_2022", (225, 60, 18)),
])
def test_published_tyres_give_the_wheel_radius(name, tyre):
    assert load_vehicle(name).body.wheel_radius_m == pytest.approx(_rolling_radius(*tyre), rel=1e-9)


def test_published_charging_powers_are_in_the_charging_table():
    lucid = load_vehicle("lucid_air_grand_touring_2022").charging
    assert (lucid.onboard_charger_power_w, lucid.max_dc_power_w) == (19.2e3, 300e3)
    etron = load_vehicle("audi_e_tron_s_2022").charging
    assert (etron.onboard_charger_power_w, etron.max_dc_power_w) == (9.6e3, 150e3)
    assert load_vehicle("porsche_taycan_rwd_2022").charging.max_dc_power_w == 225e3       # 79.2 kWh pack
    assert load_vehicle("porsche_taycan_turbo_2022").charging.max_dc_power_w == 270e3     # 93.4 kWh pack
    assert load_vehicle("chevrolet_bolt_euv_2022").charging.onboard_charger_power_w == 11e3
    # no published figure, no table: the documented defaults apply
    assert load_vehicle("volkswagen_id4_pro_2022").charging is None
    assert load_vehicle("kia_ev6_standard_range_rwd_2022").charging is None


def test_bmw_i3_preset_matches_its_public_specifications():
    """The i3 preset against BMW's published figures (docs: data/vehicles/README.md)."""
    from tractive.chain.simulate import simulate
    from tractive.cycles import load_cycle

    v = load_vehicle("bmw_i3_60ah_2014")
    assert v.body.mass_kg == 1195.0 + 75.0
    assert v.body.drag_coefficient * v.body.frontal_area_m2 == pytest.approx(0.69, abs=0.001)
    assert v.transmission.gear_ratio == 9.665
    assert (v.motor.max_power_w, v.motor.max_torque_n_m) == (125e3, 250.0)
    top_kmh = v.motor.max_speed_rad_per_s / v.transmission.gear_ratio * v.body.wheel_radius_m * 3.6
    # the stated (limited) 150 km/h, as the car's speed signal reads it: the logged trips reach 152.2
    assert 152.2 <= top_kmh <= 153.0
    bat = v.battery
    assert (bat.cells_in_series, bat.capacity_ah) == (96, 60.0)
    soc = np.asarray(bat.ocv_soc)
    ocv = np.asarray(bat.ocv_v)
    nominal_v = float(np.sum(0.5 * (ocv[1:] + ocv[:-1]) * np.diff(soc)))
    assert nominal_v == pytest.approx(360.0, rel=0.005)
    assert bat.capacity_ah * nominal_v / 1e3 == pytest.approx(21.6, rel=0.005)
    assert bat.usable_energy_j / 3.6e6 == pytest.approx(18.8, rel=0.01)
    # plausibility on UDDS: the EPA label (137 MPGe city, adjusted, at the wall) is about 107 Wh/km
    # raw at the wall (x 0.7) and about 92 Wh/km at the battery (x 0.86 charger): within 20 %
    s = simulate(v, load_cycle("udds")).summary
    assert s["consumption_wh_per_km"] == pytest.approx(33705.0 / 137 / 1.609344 * 0.7 * 0.86, rel=0.2)


# Rules R-chemistry and R-battery-energy: a variant's pack is its own source's; an LFP pack has the LFP curve
def _origins():
    text = (DATA / "vehicles" / "provenance.csv").read_text(encoding="utf-8")
    return {(r["preset"], r["key"]): r["origin"] for r in csv.DictReader(io.StringIO(text))}


def _gross_kwh(bat):
    return bat.capacity_ah * np.trapezoid(bat.ocv_v, bat.ocv_soc) / 1e3


@pytest.mark.parametrize(("name", "gross", "usable"), [
    ("tesla_model_3_rwd_2022", 60.5, 57.5),          # m3_lfp_pack, not the Long Range's 82 kWh
    ("tesla_model_3_long_range_awd_2022", 82.0, 75.0),
    ("tesla_model_s_plaid_21in_2022", 100.0, 95.0),
    ("tesla_model_x_long_range_2022", 100.0, 95.0),
    ("audi_q4_e_tron_50_2022", 82.0, 77.0),
    ("audi_e_tron_gt_2022", 93.4, 84.0),
    ("mini_cooper_se_hardtop_2_door_2022", 32.6, 28.9),
    ("volvo_xc40_recharge_twin_2022", 78.0, 75.0),
])
def test_variant_pack_is_its_own_source(name, gross, usable):
    bat = load_vehicle(name).battery
    # gross: the energy at the OCV over SOC 0-1 is the source's figure (capacity_ah = gross / mean OCV)
    assert _gross_kwh(bat) == pytest.approx(gross, rel=1e-9)
    # usable: the centred window's width is usable / gross; the energy in it differs by the OCV's slope only
    assert bat.soc_max - bat.soc_min == pytest.approx(usable / gross, rel=1e-9)
    assert bat.usable_energy_j / 3.6e6 == pytest.approx(usable, rel=0.01)
    origin = _origins()
    assert "rule:R-battery-energy (" not in origin[(name, "battery.capacity_ah")]  # not a sibling's pack


def test_lfp_pack_has_the_lfp_curve():
    lfp = load_vehicle("tesla_model_3_rwd_2022").battery
    ns = lfp.cells_in_series
    assert ns == 106
    cell = np.asarray(lfp.ocv_v) / ns
    # the published LiFePO4 pseudo-OCV (lfp_ocv): 2.01-3.60 V, a plateau of 3.28-3.35 V over SOC 0.30-0.98
    assert cell[0] == pytest.approx(2.0102) and cell[-1] == pytest.approx(3.5981)
    plateau = np.interp(np.linspace(0.3, 0.98, 20), lfp.ocv_soc, cell)
    assert plateau.min() > 3.27 and plateau.max() < 3.36
    mean = np.trapezoid(cell, lfp.ocv_soc)
    assert mean == pytest.approx(3.2683, abs=1e-4)
    # nominal pack voltage 106 x 3.27 V = 346 V, the 339 V class of the published LFP pack, not a 96-cell NMC one
    assert 330.0 < ns * mean < 360.0
    # every other EPA preset keeps the layered-oxide (Leaf) curve: 3.42-4.18 V per cell
    nmc = load_vehicle("tesla_model_3_long_range_awd_2022").battery
    assert np.asarray(nmc.ocv_v)[-1] / nmc.cells_in_series > 4.1
    origin = _origins()
    assert "source:lfp_ocv" in origin[("tesla_model_3_rwd_2022", "battery.ocv_v")]
    lfp_presets = {p for (p, k), o in origin.items() if k == "battery.ocv_v" and "lfp_ocv" in o}
    assert lfp_presets == {"tesla_model_3_rwd_2022"}


def test_vehicle_files_refuse_what_is_no_path_and_a_truthy_overwrite(tmp_path):
    bolt = load_vehicle("chevrolet_bolt_2017")
    with pytest.raises(InvalidInputError, match="vehicle file must be a file path .*got int"):
        read_vehicle_toml(3)
    with pytest.raises(InvalidInputError, match="must be a file path .*got NoneType"):
        bolt.write_toml(None)
    mine = tmp_path / "mine.toml"
    mine.write_text("mine")
    with pytest.raises(InvalidInputError, match="overwrite must be True or False, got 'no'"):
        bolt.write_toml(mine, overwrite="no")  # replaced the file before
    assert mine.read_text() == "mine"
    with pytest.raises(TypeError, match=r"'overwite' \(did you mean 'overwrite'\?\)"):
        bolt.write_toml(mine, overwite=True)


def test_a_keyword_typo_of_load_vehicle_names_the_parameter():
    with pytest.raises(TypeError, match=r"load_vehicle\(\) got an unexpected keyword argument 'name'; allowed: "
                                        r"name_or_path"):
        load_vehicle(name="chevrolet_bolt_2017")


def test_replace_names_the_nearest_key_as_replace_takes_it():
    bolt = load_vehicle("chevrolet_bolt_2017")
    # was "(did you mean 'mass_kg'?)", which replace() refuses in turn
    with pytest.raises(InvalidInputError, match=r"unknown key 'body.mass' \(did you mean 'body.mass_kg'\?\); valid keys "
                                                r"of \[body\]: mass_kg, "):
        bolt.replace(**{"body.mass": 1500.0})
    assert bolt.replace(**{"battery.capacity_ah": 100.0}).battery.capacity_ah == 100.0
