"""Tests of tractive.studies.epa and the reference data in tractive/data/reference.

Only the package's own files are read (never the project's shared data set).
"""

from __future__ import annotations

import json
import math
from importlib import resources

import numpy as np
import pandas as pd
import pytest

from tractive import InvalidInputError
from tractive.vehicle.presets import list_presets
from tractive.cli.studies import validate_cli
from tractive.studies.epa import SPLITS, split_of, CHARGER_EFFICIENCY, CONSUMPTION_CYCLES, PROCEDURE_CYCLES, REPORT_FILES, charger_sensitivity, consumption_table, dc_to_ac_wh_per_km, epa_result_to_wh_per_km, error_statistics, kwh_per_100mi_to_wh_per_km, load_epa_reference, load_preset_references, mpge_to_wh_per_km, reference_points, run_validation, validate_preset, write_report

REFERENCE = resources.files("tractive") / "data" / "reference"
FIRST_COLUMNS = ["preset", "cycle", "predicted_dc_wh_per_km", "predicted_ac_wh_per_km", "reference_ac_wh_per_km",
                 "reference_n", "error_pct", "match_note"]


@pytest.fixture(scope="module")
def validation() -> pd.DataFrame:
    return run_validation()


# -- reference files ---------------------------------------------------------------------------

def test_reference_files_load():
    epa = load_epa_reference()
    assert len(epa) == 238
    for col in ("make", "model", "test_vehicle_id", "test_procedure", "etw_lb", "target_A_lbf", "target_B_lbf_per_mph",
                "target_C_lbf_per_mph2", "rnd_adj_fe_raw", "etw_kg", "target_A_N"):
        assert col in epa.columns
    assert set(PROCEDURE_CYCLES) <= set(epa["test_procedure"])
    assert epa["test_vehicle_id"].map(type).eq(str).all()  # ids such as 202202 stay text
    refs = load_preset_references()
    assert list(refs.columns) == ["preset", "epa_make", "epa_model", "epa_test_vehicle_id", "match", "flag", "match_note"]
    assert len(refs) >= 8
    assert refs["preset"].is_unique
    assert set(refs["match"]) <= {"same", "other_model_year", "variant", "other_model_year_other_pack"}
    assert set(refs["flag"]) <= {"", "reference_suspect"}
    assert (refs["match_note"].str.len() > 20).all()


def test_reference_readme_states_origin_and_caution():
    text = (REFERENCE / "README.md").read_text(encoding="utf-8")
    for words in ("US EPA", "public", "domain", "MPGe", "kWh/100 mi", "wall", "not stated"):
        assert words in text


def test_every_mapped_preset_exists_and_selects_epa_rows():
    presets = set(list_presets())
    epa = load_epa_reference()
    for ref in load_preset_references().itertuples(index=False):
        assert ref.preset in presets
        sel = epa[(epa["make"] == ref.epa_make) & (epa["model"] == ref.epa_model)
                  & (epa["test_vehicle_id"] == ref.epa_test_vehicle_id)]
        for procedure in PROCEDURE_CYCLES:
            assert sel[(sel["test_procedure"] == procedure)]["rnd_adj_fe_raw"].notna().any(), (ref.preset, procedure)


def test_the_expected_matches_are_there():
    refs = load_preset_references().set_index("preset")
    assert len(refs) >= 40
    assert refs.loc["tesla_model_3_rwd_2022", "epa_model"] == "Model 3 RWD"
    assert refs.loc["volvo_xc40_recharge_twin_2022", "epa_model"] == "XC40 Recharge twin"
    assert refs.loc["volvo_c40_recharge_2023", "epa_model"] == "C40 Recharge twin"
    assert refs.loc["polestar_2_long_range_dual_motor_2023", "epa_model"] == "Polestar2 Dual Motor"
    assert refs.loc["mini_cooper_se_hardtop_2_door_2022", "epa_model"] == "MINI COOPER SE HARDTOP 2 DOOR"
    assert refs.loc["hyundai_ioniq_5_long_range_rwd_2022", "epa_test_vehicle_id"] == "NE-U267EA136R"
    assert refs.loc["chevrolet_bolt_ev_2022", "flag"] == "reference_suspect"
    assert refs.loc["mercedes_eqs_450_plus_2022", "flag"] == "reference_suspect"
    # the 40 kWh LEAF (ETW 3875 lb) and the LEAF PLUS (4250 lb) are separate presets
    assert refs.loc["nissan_leaf_40kwh_2022", "epa_test_vehicle_id"] == "KWB115"
    assert refs.loc["nissan_leaf_plus_2022", "epa_test_vehicle_id"] == "KWC511"
    # presets of other model years or generations are no longer compared: their cars have their own presets
    for name in ("bmw_ix_xdrive40_2021", "chevrolet_bolt_2017", "nissan_leaf_24kwh_2016", "nissan_leaf_2013_measured_cells"):
        assert name not in refs.index


# -- conversions -------------------------------------------------------------------------------

def test_mpge_conversion_by_hand():
    assert mpge_to_wh_per_km(150.0) == pytest.approx(33705.0 / 150.0 / 1.609344, rel=1e-15)
    assert mpge_to_wh_per_km(150.0) == pytest.approx(139.622107, abs=1e-6)
    assert mpge_to_wh_per_km(185.3) == pytest.approx(113.023832, abs=1e-6)  # Tesla Model 3 RWD, UDDS


def test_kwh_per_100mi_conversion_by_hand():
    assert kwh_per_100mi_to_wh_per_km(25.0) == pytest.approx(25.0 * 10.0 / 1.609344, rel=1e-15)
    assert kwh_per_100mi_to_wh_per_km(25.0) == pytest.approx(155.342798, abs=1e-6)


def test_epa_result_unit_is_inferred_from_the_magnitude():
    assert epa_result_to_wh_per_km(150.0) == (pytest.approx(139.622107, abs=1e-6), "MPGe")
    assert epa_result_to_wh_per_km(25.0) == (pytest.approx(155.342798, abs=1e-6), "kWh/100mi")
    for ambiguous in (55.0, 5.0, 400.0):
        with pytest.raises(InvalidInputError, match="refusing to guess"):
            epa_result_to_wh_per_km(ambiguous)
    with pytest.raises(InvalidInputError):
        epa_result_to_wh_per_km(-120.0)
    with pytest.raises(InvalidInputError):
        mpge_to_wh_per_km(0.0)


def test_dc_to_ac():
    assert CHARGER_EFFICIENCY == 0.88
    assert dc_to_ac_wh_per_km(88.0) == pytest.approx(100.0, rel=1e-15)
    assert dc_to_ac_wh_per_km(90.0, 0.9) == pytest.approx(100.0, rel=1e-15)
    for bad in (0.0, 1e-9, 0.5, 1.2, math.nan):
        with pytest.raises(InvalidInputError, match="charger_efficiency .*allowed: > 0.5 and <= 1"):
            dc_to_ac_wh_per_km(90.0, bad)
    with pytest.raises(InvalidInputError, match=r"charger_efficiency = 0.3 is out of range.*heat"):
        consumption_table(0.3)
    with pytest.raises(InvalidInputError, match=r"charger_efficiency = 0.3 is out of range"):
        charger_sensitivity(pd.DataFrame(), efficiencies=(0.3, 0.88))


def test_reference_points_average_several_results():
    pts = reference_points().set_index(["preset", "cycle"])
    leaf = pts.loc[("nissan_leaf_40kwh_2022", "udds")]
    assert leaf["reference_n"] == 2
    # the two UDDS results of test vehicle KWB115 in the EPA list: 174.0 and 177.1 MPGe
    expected = np.mean([33705.0 / 174.0 / 1.609344, 33705.0 / 177.1 / 1.609344])
    assert leaf["reference_ac_wh_per_km"] == pytest.approx(expected, rel=1e-12)
    assert leaf["reference_min_ac_wh_per_km"] < leaf["reference_ac_wh_per_km"] < leaf["reference_max_ac_wh_per_km"]
    m3 = pts.loc[("tesla_model_3_rwd_2022", "hwfet")]
    assert m3["reference_n"] == 1
    assert m3["reference_ac_wh_per_km"] == pytest.approx(33705.0 / 170.1 / 1.609344, rel=1e-12)


# -- held-out split ----------------------------------------------------------------------------

def test_split_alternates_in_alphabetical_order():
    assert SPLITS == ("development", "held_out")
    assert split_of(["c", "a", "b", "d"]) == {"a": "development", "b": "held_out", "c": "development", "d": "held_out"}
    assert split_of(["b", "a", "a"]) == {"a": "development", "b": "held_out"}  # duplicates count once
    assert split_of([]) == {}


def test_split_of_the_mapped_presets(validation):
    names = sorted(load_preset_references()["preset"])
    split = split_of(names)
    assert [split[n] for n in names[:4]] == ["development", "held_out", "development", "held_out"]
    counts = pd.Series(split).value_counts()
    assert abs(counts.get("development", 0) - counts.get("held_out", 0)) <= 1
    assert (validation["split"] == validation["preset"].map(split)).all()
    stats = error_statistics(validation)
    for name in SPLITS:
        part = validation[(validation["split"] == name) & (validation["flag"] == "")]
        for cycle in ("udds", "hwfet"):
            errors = part[part["cycle"] == cycle]["error_pct"].to_numpy()
            st = stats["by_split"][name]["by_cycle"][cycle]
            assert st["n_points"] == errors.size
            assert st["mean_error_pct"] == pytest.approx(errors.mean())
            assert st["max_abs_error_pct"] == pytest.approx(np.abs(errors).max())


# -- validation run ----------------------------------------------------------------------------

def test_run_validation_has_a_row_per_mapped_preset_and_cycle(validation):
    assert list(validation.columns[:len(FIRST_COLUMNS)]) == FIRST_COLUMNS
    mapped = set(load_preset_references()["preset"])
    assert set(validation["preset"]) == mapped
    assert len(validation) == 2 * len(mapped)
    assert set(validation["cycle"]) == {"udds", "hwfet"}
    for col in ("predicted_dc_wh_per_km", "predicted_ac_wh_per_km", "reference_ac_wh_per_km", "error_pct",
                "predicted_ac_epa_road_load_wh_per_km", "error_epa_road_load_pct"):
        assert np.isfinite(validation[col].to_numpy(dtype=float)).all(), col
    assert (validation["reference_n"] >= 1).all()
    np.testing.assert_allclose(validation["predicted_ac_wh_per_km"], validation["predicted_dc_wh_per_km"] / 0.88, rtol=1e-12)
    np.testing.assert_allclose(validation["error_pct"],
                               100 * (validation["predicted_ac_wh_per_km"] / validation["reference_ac_wh_per_km"] - 1),
                               rtol=1e-12)
    # plausibility, not a target: every prediction within a factor of 2 of its reference
    assert (validation["error_pct"].abs() < 50).all()


def test_validate_preset_is_the_validation_of_that_preset(validation):
    name = "kia_ev6_long_range_rwd_2022"
    one = validate_preset(name)
    pd.testing.assert_frame_equal(one, validation[validation["preset"] == name].reset_index(drop=True))
    # a change moves the prediction as simulate says: the same cycles with 1 kW more auxiliary load
    import tractive

    changed = tractive.load_vehicle(name).replace(**{"auxiliary.power_w": 1000.0})
    more = validate_preset(name, changed)
    for row, base in zip(more.itertuples(), one.itertuples()):
        dc = tractive.simulate(changed, tractive.load_cycle(row.cycle)).summary["consumption_wh_per_km"]
        assert row.predicted_dc_wh_per_km == pytest.approx(dc, rel=1e-12)
        assert row.predicted_dc_wh_per_km > base.predicted_dc_wh_per_km
        assert row.reference_ac_wh_per_km == base.reference_ac_wh_per_km


def test_validate_preset_refuses_what_has_no_reference():
    with pytest.raises(InvalidInputError, match=r"'bmw_i3_60ah_2014' has no EPA reference; the \d+ presets with one: audi"):
        validate_preset("bmw_i3_60ah_2014")
    with pytest.raises(InvalidInputError, match=r"'kia_ev6_long_range_rwd' is not a preset.*did you mean"):
        validate_preset("kia_ev6_long_range_rwd")
    with pytest.raises(InvalidInputError, match="vehicle must be a tractive Vehicle"):
        validate_preset("kia_ev6_long_range_rwd_2022", "kia")


def test_validate_one_preset_on_the_command_line(capsys, tmp_path):
    from tractive.cli.main import main

    assert main(["validate", "--vehicle", "kia_ev6_long_range_rwd_2022", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["cycle"] for r in rows] == ["udds", "hwfet"] and all(math.isfinite(r["error_pct"]) for r in rows)
    assert main(["validate", "--vehicle", "kia_ev6_long_range_rwd_2022", "--set", "auxiliary.power_w=1000"]) == 0
    text = capsys.readouterr().out
    assert "(changed by --set) against the EPA 2022 test car list" in text and "udds" in text
    for args, message in ((["--vehicle", "bmw_i3_60ah_2014"], "has no EPA reference"),
                          (["--vehicle", str(tmp_path / "car.toml")], "a vehicle file has no EPA reference"),
                          (["--vehicle", "kia_ev6_long_range_rwd_2022", "--out", str(tmp_path / "x")],
                           "--out: not with --vehicle alone"),
                          (["--out", str(tmp_path / "y"), "--set", "auxiliary.power_w=1"], "--set changes one vehicle")):
        assert main(["validate", *args]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_error_statistics_and_charger_sensitivity(validation):
    stats = error_statistics(validation)
    errors = validation["error_pct"].to_numpy()
    assert stats["all"]["n_points"] == len(validation)
    assert stats["all"]["mean_abs_error_pct"] == pytest.approx(np.mean(np.abs(errors)))
    assert stats["all"]["max_abs_error_pct"] == pytest.approx(np.max(np.abs(errors)))
    flagged = (validation["flag"] != "").sum()
    assert stats["excluding_flagged"]["n_points"] == len(validation) - flagged
    sens = charger_sensitivity(validation).set_index("charger_efficiency")
    assert sens.loc[0.88, "mean_abs_error_pct"] == pytest.approx(stats["all"]["mean_abs_error_pct"])
    # a lower efficiency means more wall energy for the same battery energy
    assert sens.loc[0.80, "mean_error_pct"] > sens.loc[0.90, "mean_error_pct"]


def test_consumption_table_covers_every_preset():
    table = consumption_table()
    assert len(table) == len(list_presets()) * len(CONSUMPTION_CYCLES)
    assert set(table["preset"]) == set(list_presets())
    assert np.isfinite(table["predicted_dc_wh_per_km"].to_numpy(dtype=float)).all()
    assert (table["predicted_chemical_wh_per_km"] >= table["predicted_dc_wh_per_km"]).all()
    wltc = table[table["cycle"] == "wltc_class3b"]
    assert wltc["reference_ac_wh_per_km"].isna().all()  # no WLTP figure in the shipped sources
    has_ref = table[table["reference_ac_wh_per_km"].notna()]
    assert set(has_ref["preset"]) == set(load_preset_references()["preset"])


# -- report ------------------------------------------------------------------------------------

def test_write_report_writes_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "report"
    written = write_report(out)
    assert sorted(p.name for p in written) == sorted(REPORT_FILES)
    assert sorted(p.name for p in out.iterdir()) == sorted(REPORT_FILES)  # no temporary files left
    summary = json.loads((out / "validation.json").read_text())
    for key in ("mean_abs_error_pct", "max_abs_error_pct"):
        assert math.isfinite(summary["statistics"]["all"][key])
        assert math.isfinite(summary["statistics"]["excluding_flagged"][key])
    assert summary["method"]["charger_efficiency"] == 0.88
    frame = pd.read_csv(out / "validation.csv", keep_default_na=False)
    assert list(frame.columns[:len(FIRST_COLUMNS)]) == FIRST_COLUMNS
    assert (out / "validation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    consumption = pd.read_csv(out / "consumption.csv")
    assert len(consumption) == len(list_presets()) * len(CONSUMPTION_CYCLES)

    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(InvalidInputError, match="overwrite=True"):
        write_report(out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert len(write_report(out, overwrite=True)) == len(REPORT_FILES)


def test_write_report_refuses_when_any_one_file_exists(tmp_path):
    (tmp_path / "validation.png").write_bytes(b"mine")
    with pytest.raises(InvalidInputError, match="validation.png"):
        write_report(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["validation.png"]
    assert (tmp_path / "validation.png").read_bytes() == b"mine"


def test_validate_cli_prints_and_returns(tmp_path, capsys):
    result = validate_cli(None, False, True)
    printed = json.loads(capsys.readouterr().out)
    assert printed["statistics"]["all"]["n_points"] == result["statistics"]["all"]["n_points"]
    assert result["written"] == []

    result = validate_cli(str(tmp_path), False, False)
    text = capsys.readouterr().out
    assert "mean" in text and "tesla_model_3_rwd_2022" in text and "wrote 4 files" in text
    assert len(result["written"]) == len(REPORT_FILES)
    with pytest.raises(InvalidInputError, match="force"):
        validate_cli(str(tmp_path), False, False)  # refused before anything is computed
