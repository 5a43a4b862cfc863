"""Tests of tractive.studies.label: the agencies' arithmetic checked by hand from the cycle
summaries, the label range against a full depletion, the comparison with the EPA figures."""

from __future__ import annotations

import math

import pytest

from tractive.chain.range import estimate_range
from tractive.chain.simulate import simulate
from tractive.cycles.library import load_cycle
from tractive.errors import InvalidInputError
from tractive.studies.label import (CHARGER_EFFICIENCY, LABEL_KEYS, format_label, kwh_per_100mi_to_mpge,
                                    label_figures, label_validation, load_published_labels)
from tractive.studies.epa import load_preset_references, mpge_to_wh_per_km
from tractive.vehicle.presets import list_presets, load_vehicle

MILE_KM = 1.609344


@pytest.fixture(scope="module")
def bolt_label():
    return label_figures(load_vehicle("chevrolet_bolt_2017"))


def test_label_keys(bolt_label):
    for key in LABEL_KEYS:
        assert isinstance(bolt_label[key], float) and math.isfinite(bolt_label[key]), key
    assert bolt_label["charger_efficiency"] == CHARGER_EFFICIENCY


def test_label_arithmetic_from_the_cycle_runs(bolt_label):
    bolt = load_vehicle("chevrolet_bolt_2017")
    city = simulate(bolt, load_cycle("udds")).summary
    hwy = simulate(bolt, load_cycle("hwfet")).summary
    wltc = simulate(bolt, load_cycle("wltc_class3b")).summary
    # unadjusted: DC Wh/km at the wall, in kWh per 100 miles
    unadj_city = city["consumption_wh_per_km"] / CHARGER_EFFICIENCY * MILE_KM / 10.0
    unadj_hwy = hwy["consumption_wh_per_km"] / CHARGER_EFFICIENCY * MILE_KM / 10.0
    assert bolt_label["us_unadjusted_city_kwh_per_100mi"] == pytest.approx(unadj_city, rel=1e-12)
    assert bolt_label["us_unadjusted_highway_kwh_per_100mi"] == pytest.approx(unadj_hwy, rel=1e-12)
    # two-cycle derating: fuel economy x 0.7, i.e. energy / 0.7
    assert bolt_label["us_adjusted_city_kwh_per_100mi"] == pytest.approx(unadj_city / 0.7, rel=1e-12)
    assert bolt_label["us_city_mpge"] == pytest.approx(0.7 * 3370.5 / unadj_city, rel=1e-12)
    combined = 0.55 * unadj_city / 0.7 + 0.45 * unadj_hwy / 0.7
    assert bolt_label["us_adjusted_combined_kwh_per_100mi"] == pytest.approx(combined, rel=1e-12)
    # combined MPGe is the 55/45 harmonic mean of city and highway MPGe
    harmonic = 1.0 / (0.55 / bolt_label["us_city_mpge"] + 0.45 / bolt_label["us_highway_mpge"])
    assert bolt_label["us_combined_mpge"] == pytest.approx(harmonic, rel=1e-12)
    # the MPGe definition, checked against the package's other conversion: Wh/km of an MPGe figure
    assert mpge_to_wh_per_km(bolt_label["us_combined_mpge"]) == pytest.approx(
        bolt_label["us_adjusted_combined_kwh_per_100mi"] * 10.0 / MILE_KM, rel=1e-12)
    # range: usable energy over the battery's chemical consumption, x 0.7, 55/45 harmonic
    usable_wh = bolt.battery.usable_energy_j / 3600.0
    r_city = 0.7 * usable_wh / city["consumption_chemical_wh_per_km"] / MILE_KM
    r_hwy = 0.7 * usable_wh / hwy["consumption_chemical_wh_per_km"] / MILE_KM
    assert bolt_label["us_label_range_mi"] == pytest.approx(1.0 / (0.55 / r_city + 0.45 / r_hwy), rel=1e-12)
    # WLTP: no derating
    assert bolt_label["wltp_combined_kwh_per_100km"] == pytest.approx(wltc["consumption_wh_per_km"] / CHARGER_EFFICIENCY / 10.0,
                                                                      rel=1e-12)
    assert bolt_label["wltp_range_km"] == pytest.approx(usable_wh / wltc["consumption_chemical_wh_per_km"], rel=1e-12)


def test_combined_range_weights_city_and_highway_as_the_published_bolt_label():
    # the published 2017 Bolt label: city 256 mi, highway 220 mi, combined 238 mi; the 55/45
    # harmonic mean of 256 and 220 is 238.3 (the arithmetic mean would be 239.8)
    assert 1.0 / (0.55 / 256.0 + 0.45 / 220.0) == pytest.approx(238.0, abs=0.5)


@pytest.mark.parametrize("preset", ["chevrolet_bolt_2017", "nissan_leaf_24kwh_2016", "tesla_model_3_rwd_2022"])
def test_simple_range_agrees_with_a_full_depletion(preset):
    # the unadjusted city range (usable energy / one-cycle consumption) against repeated UDDS from
    # soc_max to soc_min: the pack's lower voltage at low SOC costs up to about 1 %
    v = load_vehicle(preset)
    label = label_figures(v, performance=False)
    simple_km = label["us_label_range_city_mi"] / 0.7 * MILE_KM
    depleted_km = estimate_range(v, load_cycle("udds")).summary["range_km"]
    assert simple_km == pytest.approx(depleted_km, rel=0.02)
    assert simple_km >= depleted_km


def test_charger_efficiency_scales_the_wall_figures_only():
    bolt = load_vehicle("chevrolet_bolt_2017")
    a = label_figures(bolt, performance=False)
    b = label_figures(bolt, charger_efficiency=0.9, performance=False)
    assert b["us_adjusted_combined_kwh_per_100mi"] == pytest.approx(a["us_adjusted_combined_kwh_per_100mi"] * CHARGER_EFFICIENCY / 0.9)
    assert b["us_label_range_mi"] == a["us_label_range_mi"]  # the range is DC-side
    with pytest.raises(InvalidInputError, match="charger_efficiency"):
        label_figures(bolt, charger_efficiency=1.2)
    for bad in (1e-9, 0.5, 0.05):  # 0.05: a percentage of 5 read as a fraction, or a typo; no charger converts so little
        with pytest.raises(InvalidInputError, match=rf"^charger_efficiency = {bad:g} is out of range; allowed: > 0.5 and "
                           r"<= 1 \(a charger delivering less than half the power it draws"):
            label_figures(bolt, charger_efficiency=bad, performance=False)
    assert label_figures(bolt, charger_efficiency=0.51, performance=False)["charger_efficiency"] == 0.51
    with pytest.raises(InvalidInputError, match="Vehicle"):
        label_figures("chevrolet_bolt_2017")


def test_performance_keys(bolt_label):
    assert bolt_label["acceleration_0_60_mph_s"] < bolt_label["acceleration_0_100_kmh_s"]
    assert 100.0 < bolt_label["top_speed_kmh"] < 300.0
    assert "acceleration_0_60_mph_s" not in label_figures(load_vehicle("chevrolet_bolt_2017"), performance=False)


def test_mpge_conversion():
    assert kwh_per_100mi_to_mpge(33.705) == pytest.approx(100.0)
    with pytest.raises(InvalidInputError):
        kwh_per_100mi_to_mpge(0.0)


def test_a_car_that_cannot_follow_a_label_cycle_is_told_so_without_an_option_label_lacks(capsys):
    from tractive.cli.main import main
    from tractive.errors import InfeasibleDemandError

    weak = load_vehicle("chevrolet_bolt_2017").replace(**{"motor.max_power_w": 5000.0})
    with pytest.raises(InfeasibleDemandError, match="cannot drive udds as the label test does: .*motor power exceeded"):
        label_figures(weak, performance=False)
    assert main(["label", "--vehicle", "chevrolet_bolt_2017", "--set", "motor.max_power_w=5000"]) == 3
    err = capsys.readouterr().err
    assert "a label needs the trace followed throughout" in err and "on-limit" not in err and err.count("\n") == 1


def test_every_preset_has_a_label():
    for name in list_presets():
        label = label_figures(load_vehicle(name), performance=False)
        assert 50.0 < label["us_combined_mpge"] < 200.0, name
        assert label["us_adjusted_city_kwh_per_100mi"] > label["us_unadjusted_city_kwh_per_100mi"]
        assert "acceleration_0_60_mph_s" not in label


def test_label_validation_against_the_test_car_list():
    result = label_validation()
    rows = {r["preset"]: r for r in result["rows"]}
    assert set(rows) == set(load_preset_references()["preset"])
    m3 = rows["tesla_model_3_rwd_2022"]
    # the reference: the EPA result (185.3 MPGe on UDDS, 170.1 on HWFET) as wall energy, through
    # the same two-cycle method
    city, hwy = 3370.5 / 185.3, 3370.5 / 170.1
    assert m3["us_unadjusted_city_kwh_per_100mi_test_car_list"] == pytest.approx(city, rel=1e-9)
    assert m3["us_adjusted_combined_kwh_per_100mi_test_car_list"] == pytest.approx((0.55 * city + 0.45 * hwy) / 0.7,
                                                                                   rel=1e-9)
    assert m3["us_combined_mpge_published"] == 132.0
    assert m3["us_label_range_mi_published"] == 272.0
    err = 100.0 * (m3["us_adjusted_combined_kwh_per_100mi"] / m3["us_adjusted_combined_kwh_per_100mi_test_car_list"]
                   - 1.0)
    assert m3["us_adjusted_combined_kwh_per_100mi_error_pct"] == pytest.approx(err)
    st = result["statistics"]["us_adjusted_combined_kwh_per_100mi"]
    assert st["all"]["n_points"] == len(rows)
    flagged = sum(1 for r in rows.values() if r["flag"])
    assert flagged >= 1  # the Bolt EV reference is flagged (docs/validation.md)
    assert st["excluding_flagged"]["n_points"] == len(rows) - flagged
    # presets with both a test-car-list reference and a published label (the published labels name the
    # older FASTSim presets; since the EPA-built presets took over the comparison, five of them remain)
    assert result["published_statistics"]["us_label_range_mi"]["n_points"] >= 5


def test_published_labels_name_their_sources():
    pub = load_published_labels()
    assert pub["preset"].is_unique and set(pub["preset"]) <= set(list_presets())
    assert (pub["source"].str.len() + pub["acceleration_source"].str.len() > 10).all()
    has_time = pub["acceleration_0_60_mph_s"].notna()
    assert has_time.sum() >= 10
    assert (pub.loc[has_time, "acceleration_source"].str.len() > 10).all()
    has_label = pub["range_mi"].notna() | pub["combined_mpge"].notna()
    assert (pub.loc[has_label, "source"].str.len() > 10).all()


def test_format_label(bolt_label):
    text = format_label(bolt_label)
    assert "MPGe" in text and "WLTP range" in text and "0-60 mph" in text
    # the range's unit stands by its number (it was "216 (348 km) mi")
    line = next(x for x in text.splitlines() if "US label range" in x)
    assert line.split("US label range")[1].strip() == (f"{bolt_label['us_label_range_mi']:.0f} mi "
                                                        f"({bolt_label['us_label_range_km']:.0f} km)")


def test_docs_tables_are_current():
    # regenerate with: PYTHONPATH=src python scripts/docs_tables.py
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("docs_tables", root / "scripts" / "docs_tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for (page, name), table in module.tables().items():
        text = (root / page).read_text(encoding="utf-8")
        assert module.replace_table(text, name, table) == text, f"{page}: {name} is not current"


def test_flags_and_the_cache_are_checked():
    bolt = load_vehicle("chevrolet_bolt_2017")
    with pytest.raises(InvalidInputError, match="performance must be True or False, got 'no'"):  # ran it before
        label_figures(bolt, performance="no")
    with pytest.raises(InvalidInputError, match="cache must be a dict"):  # a TypeError from inside epa before
        label_figures(bolt, performance=False, cache=[])
    with pytest.raises(TypeError, match=r"'charger_eff' \(did you mean 'charger_efficiency'\?\)"):
        label_figures(bolt, charger_eff=0.9)


def test_the_label_runs_start_from_a_full_pack_whatever_the_files_start_soc():
    # a vehicle file's initial_soc sets where its runs start; the label's tests start full. The
    # label of the same car starting at 0.3 (or just above soc_min, where the WLTC empties the
    # pack) is the label of the car starting at soc_max, checked against runs from soc_max
    bolt = load_vehicle("chevrolet_bolt_2017")
    b = bolt.battery
    full = label_figures(bolt, performance=False)
    for soc in (0.3, b.soc_min + 0.01):
        low = label_figures(bolt.replace(**{"battery.initial_soc": soc}), performance=False)
        for key in LABEL_KEYS[:9]:
            assert low[key] == full[key], (soc, key)
    paper = load_vehicle("mercedes_c_class_paper")  # its file starts at SOC 0.5
    assert paper.battery.start_soc < paper.battery.soc_max
    city = simulate(paper.replace(**{"battery.initial_soc": paper.battery.soc_max}), load_cycle("udds")).summary
    label = label_figures(paper, performance=False)
    usable_wh = paper.battery.usable_energy_j / 3600.0
    assert label["city_chemical_wh_per_km"] == city["consumption_chemical_wh_per_km"]
    assert label["us_label_range_city_mi"] == pytest.approx(
        0.7 * usable_wh / city["consumption_chemical_wh_per_km"] / MILE_KM, rel=1e-12)


def test_label_runs_with_the_climate_control_off():
    """The two-cycle tests run without heating or A/C: a vehicle's [hvac] is left out of them."""
    import tractive
    from tractive.studies.range_temperature import without_hvac
    from tractive.vehicle.params import with_thermal_defaults

    cold = with_thermal_defaults(tractive.load_vehicle("chevrolet_bolt_2017"))[0].replace(
        **{"ambient.temperature_k": 273.15})
    assert cold.hvac is not None
    with_table = label_figures(cold, performance=False)
    floating = label_figures(without_hvac(cold), performance=False)
    for key in ("us_combined_mpge", "us_label_range_mi", "wltp_combined_wh_per_km"):
        assert with_table[key] == floating[key], key
    # what the HVAC would have added at 0 degC: the cabin heated through every cycle
    udds = tractive.simulate(cold, tractive.load_cycle("udds"))
    assert udds.summary["hvac_energy_j"] > 0.0
    assert udds.summary["consumption_wh_per_km"] > with_table["city_dc_wh_per_km"] * 1.05
