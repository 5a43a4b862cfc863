"""Tests of tractive.studies.charge: CC-CV charges against their closed forms, the ledger, the
AC and DC limits, the files written and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tractive.errors import InvalidInputError
from tractive.studies.charge import (CHARGE_FILES, DEFAULT_DC_CURVE_FRACTION, DEFAULT_DC_CURVE_SOC, Charger, charge,
                                     charging_parameters, parse_charger, write_charge)
from tractive.vehicle.params import Charging, vehicle_from_dict
from tractive.vehicle.presets import load_vehicle

CAPACITY_AH = 100.0
Q = CAPACITY_AH * 3600.0


def pack_vehicle(battery: dict, charging: dict | None = None):
    data = {
        "name": "pack",
        "body": {"mass_kg": 1500.0, "wheel_radius_m": 0.3, "drag_coefficient": 0.3, "frontal_area_m2": 2.0,
                 "rolling_resistance_coefficient": 0.01},
        "transmission": {"gear_ratio": 9.0, "efficiency": 0.97},
        "motor": {"type": "constant_efficiency", "efficiency": 0.9, "max_power_w": 100e3, "max_torque_n_m": 250.0,
                  "max_speed_rad_per_s": 1200.0},
        "regen": {"max_fraction": 0.5, "fade_speed_m_per_s": 2.0},
        "battery": {"capacity_ah": CAPACITY_AH, "soc_min": 0.0, "soc_max": 1.0, **battery},
        "auxiliary": {"power_w": 0.0},
    }
    if charging is not None:
        data["charging"] = charging
    return vehicle_from_dict(data)


FLAT_CURVE = {"dc_power_curve_soc": [0.0, 1.0], "dc_power_curve_fraction": [1.0, 1.0], "max_dc_power_w": 1e6}


def test_constant_emf_pack_at_constant_power():
    e, r, p = 360.0, 0.1, 50e3
    car = pack_vehicle({"emf_v": e, "internal_resistance_ohm": r}, {**FLAT_CURVE, "dc_charger_efficiency": 0.94,
                                                                      "max_voltage_v": 450.0})
    res = charge(car, 0.2, 0.7, Charger("dc", p))
    i = (math.sqrt(e * e + 4.0 * r * p) - e) / (2.0 * r)  # (E + I R) I = P
    t = Q * 0.5 / i
    s = res.summary
    assert s["duration_s"] == pytest.approx(t, rel=1e-12)
    assert s["stored_energy_j"] == pytest.approx(Q * 0.5 * e, rel=1e-12)
    assert s["battery_internal_loss_j"] == pytest.approx(i * i * r * t, rel=1e-12)
    assert s["battery_terminal_energy_j"] == pytest.approx(p * t, rel=1e-12)
    assert s["grid_energy_j"] == pytest.approx(p * t / 0.94, rel=1e-12)
    assert s["constant_voltage_from_soc"] is None
    np.testing.assert_allclose(res.timeseries["current_a"], i, rtol=1e-12)


def test_constant_emf_pack_at_constant_voltage():
    # the voltage limit holds below E + I_P R: I = (V_max - E) / R, constant with a constant EMF
    e, r, v_max = 360.0, 0.1, 370.0
    car = pack_vehicle({"emf_v": e, "internal_resistance_ohm": r}, {**FLAT_CURVE, "max_voltage_v": v_max})
    res = charge(car, 0.1, 0.9, Charger("dc", 150e3))
    i = (v_max - e) / r
    assert res.summary["duration_s"] == pytest.approx(Q * 0.8 / i, rel=1e-12)
    assert set(res.timeseries["limit"]) == {"voltage"}
    np.testing.assert_allclose(res.timeseries["terminal_voltage_v"], v_max, rtol=1e-12)


def test_cc_cv_charge_of_a_linear_emf_pack_against_its_closed_form():
    # E = E0 + k soc; constant current I_c until E + I_c R = V_max, then V_max held:
    # Q dsoc/dt = (V_max - E0 - k soc) / R  ->  soc(t) = s_inf - (s_inf - s_cv) exp(-k t / (Q R))
    e0, k, r, i_c, v_max = 320.0, 80.0, 0.08, 150.0, 400.0
    car = pack_vehicle({"ocv_soc": [0.0, 1.0], "ocv_v": [e0, e0 + k], "internal_resistance_ohm": r},
                       {**FLAT_CURVE, "max_charge_current_a": i_c, "max_voltage_v": v_max})
    s0, s1 = 0.1, 0.9
    res = charge(car, s0, s1, Charger("dc", 500e3))
    s_inf = (v_max - e0) / k
    s_cv = (v_max - i_c * r - e0) / k
    t_cc = Q * (s_cv - s0) / i_c
    t_cv = Q * r / k * math.log((s_inf - s_cv) / (s_inf - s1))
    s = res.summary
    assert s["constant_voltage_from_soc"] == pytest.approx(s_cv, abs=1e-12)
    assert s["time_current_limited_s"] == pytest.approx(t_cc, rel=1e-9)
    assert s["time_voltage_limited_s"] == pytest.approx(t_cv, rel=1e-6)
    assert s["duration_s"] == pytest.approx(t_cc + t_cv, rel=1e-6)
    ts = res.timeseries
    cv = ts["limit"] == "voltage"
    np.testing.assert_allclose(ts.loc[cv, "current_a"], (v_max - e0 - k * ts.loc[cv, "soc"]) / r, rtol=1e-12)
    # the SOC against time in the CV phase is the exponential
    t = ts.loc[cv, "time_s"].to_numpy() - t_cc
    np.testing.assert_allclose(ts.loc[cv, "soc"], s_inf - (s_inf - s_cv) * np.exp(-k * t / (Q * r)), rtol=1e-6)
    # stored energy: Q integral (E0 + k s) ds
    assert s["stored_energy_j"] == pytest.approx(Q * (e0 * (s1 - s0) + 0.5 * k * (s1 * s1 - s0 * s0)), rel=1e-12)


@pytest.mark.parametrize("spec", ["ac:7.4", "ac:22", "dc:50", "dc:150", "dc:350"])
def test_ledger_closes(spec):
    res = charge(load_vehicle("chevrolet_bolt_2017"), 0.1, 0.8, parse_charger(spec))
    led = res.ledger
    assert abs(led.residual_j) < 1e-12 * led.throughput_j
    s = res.summary
    assert s["grid_energy_j"] == pytest.approx(s["charger_loss_j"] + s["battery_internal_loss_j"] + s["stored_energy_j"],
                                               rel=1e-12)
    assert s["battery_terminal_energy_j"] == pytest.approx(s["battery_internal_loss_j"] + s["stored_energy_j"],
                                                           rel=1e-12)
    # stored energy is the pack's EMF integrated over the SOC swing, whatever the currents were
    b = load_vehicle("chevrolet_bolt_2017").battery
    soc = np.linspace(0.1, 0.8, 200001)
    emf = b.emf_at(soc)
    exact = b.capacity_ah * 3600.0 * float(np.sum(0.5 * (emf[1:] + emf[:-1]) * np.diff(soc)))
    assert s["stored_energy_j"] == pytest.approx(exact, rel=1e-9)
    assert np.all(np.diff(res.timeseries["time_s"]) > 0)


def test_ac_charge_is_held_by_the_supply_or_the_onboard_charger():
    car = load_vehicle("chevrolet_bolt_2017")
    c = charging_parameters(car)
    res = charge(car, 0.2, 0.6, parse_charger("ac:22"))
    ac = min(22e3, c.onboard_charger_power_w)
    power = res.timeseries.loc[res.timeseries["limit"] == "power", "grid_power_w"]
    np.testing.assert_allclose(power, ac, rtol=1e-12)
    assert res.summary["charger_loss_j"] == pytest.approx(
        res.summary["grid_energy_j"] * (1.0 - c.onboard_charger_efficiency), rel=1e-12)
    slow = charge(car, 0.2, 0.6, parse_charger("ac:3.7"))
    np.testing.assert_allclose(slow.timeseries["grid_power_w"], 3.7e3, rtol=1e-12)
    # both held by their AC power all the way (no CV below SOC 0.6): the time goes inversely with the AC
    # power, to within the pack's R I^2, a little larger at the higher power
    assert set(res.timeseries["limit"]) == set(slow.timeseries["limit"]) == {"power"}
    assert slow.summary["duration_s"] / res.summary["duration_s"] == pytest.approx(ac / 3.7e3, rel=0.01)


def test_dc_power_follows_the_default_curve():
    car = pack_vehicle({"emf_v": 380.0, "internal_resistance_ohm": 0.05}, {"max_dc_power_w": 100e3,
                                                                           "max_voltage_v": 500.0})
    res = charge(car, 0.1, 0.95, Charger("dc", 80e3))
    ts = res.timeseries
    expected = np.minimum(80e3, 100e3 * np.interp(ts["soc"], DEFAULT_DC_CURVE_SOC, DEFAULT_DC_CURVE_FRACTION))
    np.testing.assert_allclose(ts["terminal_power_w"], expected, rtol=1e-12)
    assert res.summary["dc_power_curve_source"] == "default"


def test_preset_charging_table_without_one_uses_defaults():
    car = pack_vehicle({"emf_v": 380.0, "internal_resistance_ohm": 0.05})
    assert charging_parameters(car) == Charging()
    res = charge(car, 0.1, 0.5, parse_charger("dc:50"))
    assert res.summary["charging_defaults"] is True
    assert res.summary["vehicle_max_dc_power_w"] is None  # no battery.max_charge_power_w either: the station sets it


def test_write_charge(tmp_path):
    res = charge(load_vehicle("chevrolet_bolt_2017"), 0.1, 0.8, parse_charger("dc:50"))
    written = write_charge(res, tmp_path / "out")
    assert sorted(p.name for p in written) == sorted(CHARGE_FILES)
    data = json.loads((tmp_path / "out" / "charge.json").read_text())
    assert data["duration_s"] == pytest.approx(res.summary["duration_s"])
    assert abs(data["ledger"]["energy_balance_residual_j"]) < 1e-6
    with pytest.raises(InvalidInputError, match="already holds charge.json"):
        write_charge(res, tmp_path / "out")
    assert len(write_charge(res, tmp_path / "out", overwrite=True)) == len(CHARGE_FILES)


@pytest.mark.parametrize("text, words", [
    ("dc:0", "> 0 kW"), ("ac:-3", "> 0 kW"), ("dc:abc", "number of kW"), ("xx:11", "ac or dc"),
    ("ac", "ac:KW or dc:KW"), ("dc:inf", "> 0 kW"), ("dc:9000", "<= 5000 kW"),
])
def test_bad_charger_spec(text, words):
    with pytest.raises(InvalidInputError, match=words):
        parse_charger(text)


def test_a_level_1_charger_below_c_over_20_charges():
    # 1.4 kW (120 V, 12 A) into the Bolt's 161 A h pack is about 3.4 A, below C/20 (8 A): it was refused
    # as if the constant-voltage phase had ended
    car = load_vehicle("chevrolet_bolt_2017")
    slow = charge(car, 0.2, 0.8, parse_charger("ac:1.4"))
    s = slow.summary
    assert set(slow.timeseries["limit"]) == {"power"}
    assert s["duration_s"] == pytest.approx(s["grid_energy_j"] / 1.4e3, rel=1e-9)  # the grid power held all the way
    assert slow.timeseries["current_a"].max() < car.battery.capacity_ah / 20
    # the energy stored at the EMF is Q times the integral of E over the SOC, whatever the charger
    assert s["stored_energy_j"] == pytest.approx(charge(car, 0.2, 0.8, parse_charger("ac:7.2")).summary["stored_energy_j"],
                                                 rel=1e-9)
    # the end of the constant-voltage phase is still refused with a weak charger
    low = pack_vehicle({"ocv_soc": [0.0, 1.0], "ocv_v": [320.0, 400.0], "internal_resistance_ohm": 0.08},
                       {"max_voltage_v": 380.0})
    with pytest.raises(InvalidInputError, match="out of reach"):
        charge(low, 0.1, 0.9, parse_charger("ac:1.4"))


def test_bad_charges():
    bolt = load_vehicle("chevrolet_bolt_2017")
    with pytest.raises(InvalidInputError, match="must be above --from 0.9"):
        charge(bolt, 0.9, 0.1, parse_charger("ac:11"))
    with pytest.raises(InvalidInputError, match=r"--from \(soc_from\) = 0.01 is out of range; allowed: 0.05 to 0.98 "
                       r"\(the battery's SOC window"):
        charge(bolt, 0.01, 0.5, parse_charger("ac:11"))
    # a target above 1 is told the window, not "0 to 1" (which then refused 1 as outside the window)
    for high in (1.2, 1.0):
        with pytest.raises(InvalidInputError, match=rf"--to \(soc_to\) = {high:g} is out of range; allowed: 0.05 to 0.98"):
            charge(bolt, 0.1, high, parse_charger("ac:11"))
    with pytest.raises(InvalidInputError, match="soc_to"):
        charge(bolt, 0.1, "full", parse_charger("ac:11"))
    with pytest.raises(InvalidInputError, match="charger power"):
        Charger("dc", 0.0)
    with pytest.raises(InvalidInputError, match="Charger"):
        charge(bolt, 0.1, 0.8, "dc:50")
    # a voltage limit the EMF reaches before the target: the CV current dies away
    low = pack_vehicle({"ocv_soc": [0.0, 1.0], "ocv_v": [320.0, 400.0], "internal_resistance_ohm": 0.08},
                       {"max_voltage_v": 380.0})
    with pytest.raises(InvalidInputError, match="out of reach.*allowed: --to up to 0.74"):
        charge(low, 0.1, 0.9, parse_charger("dc:50"))
    with pytest.raises(InvalidInputError, match="no current flows"):
        charge(low, 0.8, 0.9, parse_charger("dc:50"))


def test_a_charger_efficiency_below_one_half_is_refused(capsys):
    from tractive.cli.main import main

    for key in ("onboard_charger_efficiency", "dc_charger_efficiency"):
        with pytest.raises(InvalidInputError, match=rf"^charging.{key} = 1e-09 is out of range; allowed: > 0.5 and <= 1 "
                           r"\(a charger delivering less than half the power it draws would turn more into heat"):
            Charging(**{key: 1e-9})
        assert getattr(Charging(**{key: 0.51}), key) == 0.51
    assert main(["charge", "--vehicle", "chevrolet_bolt_2017", "--from", "0.2", "--to", "0.8", "--charger", "ac:11",
                 "--set", "charging.onboard_charger_efficiency=0.05"]) == 2
    err = capsys.readouterr().err
    assert "charging.onboard_charger_efficiency = 0.05 is out of range" in err and err.count("\n") == 1


def test_bad_charging_tables():
    with pytest.raises(InvalidInputError, match="go together"):
        Charging(dc_power_curve_soc=(0.0, 1.0))
    with pytest.raises(InvalidInputError, match="pair up"):
        Charging(dc_power_curve_soc=(0.0, 0.5, 1.0), dc_power_curve_fraction=(1.0, 0.5))
    with pytest.raises(InvalidInputError, match="charging.onboard_charger_power_w = 0"):
        Charging(onboard_charger_power_w=0.0)
    with pytest.raises(InvalidInputError, match="strictly increasing"):
        Charging(dc_power_curve_soc=(0.5, 0.2), dc_power_curve_fraction=(1.0, 0.5))


def test_default_voltage_limit_lets_a_full_pack_take_c_over_20():
    from tractive.studies.charge import default_voltage_limit_v

    car = pack_vehicle({"ocv_soc": [0.0, 1.0], "ocv_v": [320.0, 400.0], "internal_resistance_ohm": 0.08})
    v_max = default_voltage_limit_v(car)
    assert v_max == pytest.approx(400.0 + 0.08 * CAPACITY_AH / 20.0)
    res = charge(car, 0.5, 1.0, parse_charger("dc:100"))
    assert res.timeseries["current_a"].iloc[-1] == pytest.approx(CAPACITY_AH / 20.0, rel=1e-9)
    assert res.summary["voltage_limit_v"] == pytest.approx(v_max)
    constant = pack_vehicle({"emf_v": 380.0, "internal_resistance_ohm": 0.05})
    assert default_voltage_limit_v(constant) == math.inf
    assert charge(constant, 0.1, 1.0, parse_charger("dc:50")).summary["voltage_limit_v"] is None


def test_a_keyword_typo_names_the_parameter():
    with pytest.raises(TypeError, match=r"'soc_form' \(did you mean 'soc_from'\?\)"):
        charge(load_vehicle("chevrolet_bolt_2017"), soc_form=0.1, soc_to=0.8, charger=parse_charger("dc:50"))


def test_a_dc_power_curve_that_falls_to_zero_ends_the_charge_there():
    # P = P_max (1 - soc) / (1 - 0.5) above 0.5 on a constant-EMF pack: the current falls to 0 at
    # the curve's zero and the time to it diverges; a target at or past it was a divide-by-zero
    # (exit 3, "out of the range of numbers"), one short of it charges
    e, r = 400.0, 0.001
    car = pack_vehicle({"emf_v": e, "internal_resistance_ohm": r},
                       {"dc_power_curve_soc": [0.0, 0.5, 0.9], "dc_power_curve_fraction": [1.0, 1.0, 0.0],
                        "max_dc_power_w": 100e3})
    for target in (0.9, 0.95):
        with pytest.raises(InvalidInputError, match=rf"SOC {target:g} is out of reach at dc:150: the vehicle's DC power "
                           r"curve falls to 0 at SOC 0.9 .*allowed: --to below 0.9"):
            charge(car, 0.1, target, parse_charger("dc:150"))
    s = charge(car, 0.1, 0.85, parse_charger("dc:150")).summary
    assert s["duration_s"] > charge(car, 0.1, 0.5, parse_charger("dc:150")).summary["duration_s"]
    assert math.isfinite(s["duration_s"]) and abs(s["energy_balance_residual_j"]) < 1e-6 * s["grid_energy_j"]
    gap = pack_vehicle({"emf_v": e, "internal_resistance_ohm": r},
                       {"dc_power_curve_soc": [0.0, 0.3, 1.0], "dc_power_curve_fraction": [0.0, 1.0, 1.0],
                        "max_dc_power_w": 100e3})
    with pytest.raises(InvalidInputError, match="no current flows at SOC 0: the vehicle's DC power curve is 0 there"):
        charge(gap, 0.0, 0.5, parse_charger("dc:150"))


def test_a_dc_power_curve_without_a_dc_limit_is_refused_not_ignored():
    # the curve is a fraction of the vehicle's DC power; with none (no max_dc_power_w, no
    # battery.max_charge_power_w) it was a fraction of infinity: the charge ran at the station's
    # full power throughout (12.8 min for 0.1 -> 0.9 where the curve halves the power from 0.5),
    # and a fraction of 0 gave NaN (exit 3)
    pack = {"emf_v": 400.0, "internal_resistance_ohm": 0.001}
    curve = {"dc_power_curve_soc": [0.0, 0.5, 1.0], "dc_power_curve_fraction": [1.0, 1.0, 0.5]}
    with pytest.raises(InvalidInputError, match=r"DC power curve .* is a fraction of the vehicle's DC power, and the "
                       r"vehicle gives none; set charging.max_dc_power_w \(or battery.max_charge_power_w\)"):
        charge(pack_vehicle(pack, curve), 0.1, 0.9, parse_charger("dc:150"))
    # with a limit the curve holds: P(soc) = 150 kW (1 - (soc - 0.5)) above 0.5, against the closed form
    # t = Q integral 1 / I dsoc, I = P / E with R -> 0 (R = 1e-9 ohm)
    car = pack_vehicle({"emf_v": 400.0, "internal_resistance_ohm": 1e-9}, {**curve, "max_dc_power_w": 150e3})
    t = charge(car, 0.5, 0.9, parse_charger("dc:150")).summary["duration_s"]
    # integral of E / (P0 (1.5 - soc)) from 0.5 to 0.9 = E / P0 ln(1 / 0.6)
    assert t == pytest.approx(Q * 400.0 / 150e3 * math.log(1.0 / 0.6), rel=1e-6)
    # the default curve of a vehicle without a DC limit: the station's power throughout (documented)
    bare = charge(pack_vehicle(pack), 0.1, 0.9, parse_charger("dc:150")).summary
    assert bare["peak_terminal_power_w"] == pytest.approx(150e3) and bare["time_power_limited_s"] == bare["duration_s"]


def test_the_report_says_what_of_the_vehicle_held_the_power():
    from tractive.studies.charge import format_charge

    def last(car, spec):
        return format_charge(charge(car, 0.1, 0.8, parse_charger(spec))).splitlines()[-1]

    bolt = load_vehicle("chevrolet_bolt_2017")  # [charging]: 7.2 kW on board, 55 kW DC
    assert "55 kW, default power curve" in last(bolt, "dc:150") and "defaults" not in last(bolt, "dc:150")
    assert "on-board charger 7.2 kW at 0.9" in last(bolt, "ac:11")
    # no DC limit anywhere: the station's power throughout, which the report did not say
    bare = pack_vehicle({"emf_v": 400.0, "internal_resistance_ohm": 0.01})
    assert last(bare, "dc:150").endswith("none given: the station's power at every SOC (defaults: no [charging] table)")
