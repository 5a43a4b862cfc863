import math

import numpy as np
import pytest

from tractive.cycles import DriveCycle, list_cycles, load_cycle
from tractive.errors import InfeasibleDemandError, InvalidInputError
from tractive.chain.simulate import simulate
from tractive.vehicle.params import read_vehicle_toml

CAR_TOML = """
name = "Test hatchback"
[body]
mass_kg = 1600
wheel_radius_m = 0.33
drag_coefficient = 0.28
frontal_area_m2 = 2.3
rolling_resistance_coefficient = 0.008
wheel_inertia_kg_m2 = 0.8
[transmission]
gear_ratio = 8.0
efficiency = 0.97
[motor]
type = "power_fraction_map"
max_power_w = 150e3
max_torque_n_m = 350
max_speed_rad_per_s = 1400
power_fraction = [0.00, 0.02, 0.04, 0.06, 0.08, 0.10, 0.20, 0.40, 0.60, 0.80, 1.00]
efficiency_by_power_fraction = [0.84, 0.86, 0.88, 0.9, 0.91, 0.92, 0.94, 0.95, 0.95, 0.94, 0.93]
[regen]
max_fraction = 0.95
fade_speed_m_per_s = 2.0
[battery]
cells_in_series = 96
cells_in_parallel = 2
cell_capacity_ah = 33.1
cell_ocv_soc = [0.0, 0.5, 1.0]
cell_ocv_v = [3.5, 3.9, 4.18]
cell_resistance_ohm = 0.00157
soc_min = 0.05
soc_max = 0.95
[auxiliary]
power_w = 300
"""

CAR = read_vehicle_toml(CAR_TOML, is_text=True)


def _independent_wheel_energy(vehicle_params, t, v, subdivisions=64):
    """Wheel energy of a piecewise-linear speed trace by brute force: each step cut into many
    sub-steps, the road-load force F = m_i a + Cr m g sign(v) + 1/2 rho CdA v|v| evaluated at
    their midpoints, times speed (written here from the formula, not from the package)."""
    m, m_i, cr, cda, rho, g = vehicle_params
    pos = neg = 0.0
    for k in range(t.size - 1):
        h = t[k + 1] - t[k]
        a = (v[k + 1] - v[k]) / h
        s = (np.arange(subdivisions) + 0.5) / subdivisions
        vv = v[k] + s * (v[k + 1] - v[k])
        force = m_i * a + cr * m * g * np.sign(vv) + 0.5 * rho * cda * vv * np.abs(vv)
        e = float(np.sum(force * vv) * h / subdivisions)
        if e > 0:
            pos += e
        else:
            neg += e
    return pos, neg


@pytest.mark.parametrize("cycle_name", ["udds", "hwfet", "wltc_class3b"])
def test_wheel_energy_matches_an_independent_calculation(cycle_name):
    cycle = load_cycle(cycle_name)
    r = simulate(CAR, cycle)
    m_i = 1600 + 4 * 0.8 / 0.33**2
    pos, neg = _independent_wheel_energy((1600, m_i, 0.008, 0.28 * 2.3, 1.225, 9.81), cycle.time_s, cycle.speed_m_per_s)
    # the issue asks for 0.5 %; the midpoint sums with 64 sub-steps are far closer than that
    assert r.summary["wheel_energy_positive_j"] == pytest.approx(pos, rel=5e-3)
    assert r.summary["wheel_energy_negative_j"] == pytest.approx(neg, rel=5e-3)
    assert r.summary["wheel_energy_positive_j"] == pytest.approx(pos, rel=1e-4)


@pytest.mark.parametrize("cycle_name", list_cycles())
def test_ledger_balances_on_every_cycle(cycle_name):
    r = simulate(CAR, load_cycle(cycle_name))
    led = r.ledger
    # every ledger identity holds per step (E I - R I^2 = P_terminal is solved exactly), so the
    # residual is floating-point rounding over ~2000 steps: 1e-9 of the throughput is strict
    assert abs(led.residual_j) < 1e-9 * led.throughput_j
    for key in ("battery_internal_loss_j", "motor_loss_j", "transmission_loss_j", "friction_brake_energy_j",
                "aux_energy_j", "converter_loss_j"):
        assert led[key] >= -1e-9, key
    # regeneration never creates energy: what reaches the battery is less than the braking energy
    assert r.summary["regen_energy_j"] <= -led["wheel_energy_negative_j"] + led["aux_energy_j"]
    assert r.summary["distance_m"] == pytest.approx(load_cycle(cycle_name).distance_m, rel=1e-12)


def test_road_load_terms_add_up_to_the_wheel_energy():
    led = simulate(CAR, load_cycle("wltc_class3b")).ledger
    terms = led["aero_energy_j"] + led["rolling_energy_j"] + led["grade_energy_j"] + led["inertia_energy_j"]
    assert terms == pytest.approx(led["wheel_energy_positive_j"] + led["wheel_energy_negative_j"], rel=1e-12)
    # a cycle that starts and ends at rest on the flat has no net kinetic or potential energy
    assert abs(led["inertia_energy_j"]) < 1e-6 * led["wheel_energy_positive_j"]


def test_constant_slope_costs_m_g_h():
    t = np.arange(0.0, 601.0)
    v = np.full(t.size, 20.0)
    flat = DriveCycle("flat", t, v)
    slope = 0.03
    hill = DriveCycle("hill", t, v, grade_rad=np.full(t.size, math.atan(slope)))
    e_flat = simulate(CAR, flat).ledger
    e_hill = simulate(CAR, hill).ledger
    climb = 20.0 * 600.0 * math.sin(math.atan(slope))  # height gained [m]
    assert e_hill["grade_energy_j"] == pytest.approx(1600 * 9.81 * climb, rel=1e-12)
    # rolling resistance acts on the normal force m g cos(alpha)
    assert e_hill["rolling_energy_j"] == pytest.approx(e_flat["rolling_energy_j"] * math.cos(math.atan(slope)), rel=1e-12)


def test_coast_down_coefficients_equal_the_body_they_come_from():
    m, g, rho = 1600, 9.81, 1.225
    coast = CAR.replace(**{"body.drag_coefficient": None, "body.frontal_area_m2": None,
                           "body.rolling_resistance_coefficient": None,
                           "road_load": {"a_n": 0.008 * m * g, "b_n_per_m_per_s": 0.0,
                                         "c_n_per_m2_per_s2": 0.5 * rho * 0.28 * 2.3}})
    cycle = load_cycle("udds")
    a, b = simulate(CAR, cycle).summary, simulate(coast, cycle).summary
    for key in ("wheel_energy_positive_j", "wheel_energy_negative_j", "battery_terminal_energy_j"):
        assert b[key] == pytest.approx(a[key], rel=1e-12)


def test_a_caller_gives_its_own_advice_for_a_trace_miss():
    from tractive.chain.simulate import ON_LIMIT_ADVICE

    weak = CAR.replace(**{"motor.max_power_w": 40e3})
    cycle = load_cycle("us06")
    with pytest.raises(InfeasibleDemandError) as default:
        simulate(weak, cycle)
    assert str(default.value).endswith(ON_LIMIT_ADVICE)
    with pytest.raises(InfeasibleDemandError) as own:
        simulate(weak, cycle, limit_advice="; raise motor.max_power_w")
    assert str(own.value) == str(default.value).removesuffix(ON_LIMIT_ADVICE) + "; raise motor.max_power_w"
    with pytest.raises(InfeasibleDemandError) as none:
        simulate(weak, cycle, limit_advice="")
    assert "on_limit" not in str(none.value) and str(none.value).endswith(" s")
    with pytest.raises(InvalidInputError, match="^limit_advice must be a string .*got int$"):
        simulate(CAR, cycle, limit_advice=3)


def test_weak_motor_is_a_trace_miss():
    weak = CAR.replace(**{"motor.max_power_w": 40e3})
    cycle = load_cycle("us06")
    with pytest.raises(InfeasibleDemandError, match=r"motor power exceeded in \d+ step\(s\) from t = "):
        simulate(weak, cycle)
    r = simulate(weak, cycle, on_limit="continue")
    s = r.summary
    assert s["trace_miss_s"] > 0 and s["distance_m"] < cycle.distance_m
    assert r.timeseries["motor_shaft_power_w"].max() <= 40e3 * (1 + 1e-6)
    # where the vehicle is not limited it keeps to the trace
    ts = r.timeseries
    assert (ts["speed_m_per_s"] <= ts["cycle_speed_m_per_s"] + 1e-9).all()
    assert abs(r.ledger.residual_j) < 1e-9 * r.ledger.throughput_j


def test_battery_charge_limit_sends_the_rest_to_the_friction_brakes():
    limited = CAR.replace(**{"battery.max_charge_power_w": 10e3})
    cycle = load_cycle("us06")
    free = simulate(CAR, cycle)
    r = simulate(limited, cycle)
    assert r.timeseries["battery_power_w"].min() >= -10e3 * (1 + 1e-9)
    assert r.summary["friction_brake_energy_j"] > free.summary["friction_brake_energy_j"]
    assert abs(r.ledger.residual_j) < 1e-9 * r.ledger.throughput_j


def test_regeneration_fades_at_low_speed():
    ts = simulate(CAR, load_cycle("udds")).timeseries
    slow_braking = (ts["wheel_power_w"] < 0) & (ts["speed_m_per_s"] < 0.5)
    assert slow_braking.sum() > 10
    # below the fade speed most of the braking goes to the friction brakes
    assert (ts.loc[slow_braking, "friction_brake_power_w"] > 0).all()


def test_soc_follows_the_current():
    r = simulate(CAR, load_cycle("wltc_class3b"))
    ts = r.timeseries
    q = 2 * 33.1 * 3600
    dt = np.diff(ts["time_s"].to_numpy())
    expected = 0.95 - np.cumsum(ts["battery_current_a"].to_numpy()[1:] * dt) / q
    np.testing.assert_allclose(ts["soc"].to_numpy()[1:], expected, rtol=0, atol=1e-12)
    # and the EMF follows the OCV table at the SOC of each step
    assert ts["battery_emf_v"].iloc[-1] == pytest.approx(96 * np.interp(ts["soc"].iloc[-1], [0, 0.5, 1], [3.5, 3.9, 4.18]), rel=1e-4)


def test_soc_window_is_reported_when_left():
    low = CAR.replace(**{"battery.initial_soc": 0.08})
    s = simulate(low, load_cycle("udds")).summary  # uses about 0.044 of SOC: ends below soc_min 0.05
    assert s["soc_window_left"] and s["soc_window_left_at_s"] > 0


@pytest.mark.parametrize("motor", [
    {"type": "constant_efficiency", "efficiency": 0.9},
    {"type": "pmdc", "motor_constant_v_s_per_rad": 1.2, "armature_resistance_ohm": 0.02},
    {"type": "speed_torque_map", "map_speed_rad_per_s": [0, 500, 1400], "map_torque_n_m": [0, 175, 350],
     "map_efficiency": [[0.8, 0.85, 0.85], [0.88, 0.95, 0.93], [0.85, 0.92, 0.9]]},
])
def test_other_motor_models(motor):
    base = {k: v for k, v in CAR.to_dict()["motor"].items()
            if k in ("max_power_w", "max_torque_n_m", "max_speed_rad_per_s")}
    car = CAR.replace(motor={**base, **motor})
    r = simulate(car, load_cycle("udds"))
    led = r.ledger
    assert abs(led.residual_j) < 1e-9 * led.throughput_j
    assert led["motor_loss_j"] > 0
    ts = r.timeseries
    drive = ts["motor_shaft_power_w"] > 0
    if motor["type"] == "constant_efficiency":
        np.testing.assert_allclose(ts.loc[drive, "motor_electrical_power_w"], ts.loc[drive, "motor_shaft_power_w"] / 0.9)
    if motor["type"] == "pmdc":
        current = ts["motor_torque_n_m"] / 1.2
        np.testing.assert_allclose(ts["motor_loss_w"], 0.02 * current**2, rtol=1e-12, atol=1e-9)


def test_bad_arguments():
    with pytest.raises(InvalidInputError, match="on_limit must be one of"):
        simulate(CAR, load_cycle("udds"), on_limit="clip")
    with pytest.raises(InvalidInputError, match="initial_soc"):
        simulate(CAR, load_cycle("udds"), initial_soc=1.5)
    with pytest.raises(InvalidInputError, match="must be a tractive DriveCycle, got str \\(load a built-in cycle"):
        simulate(CAR, "udds")
    with pytest.raises(InvalidInputError, match="initial_soc must be a number \\(0 to 1\\), got '0.5'"):
        simulate(CAR, load_cycle("udds"), initial_soc="0.5")
    with pytest.raises(InvalidInputError, match="initial_soc = 1.5 is out of range; allowed: 0 to 1"):
        simulate(CAR, load_cycle("udds"), initial_soc=1.5)


def _presets():
    from tractive.vehicle.presets import list_presets

    return list_presets()


@pytest.mark.parametrize("preset", _presets())
def test_ledger_balances_for_every_preset_on_every_cycle(preset):
    from tractive.vehicle.presets import load_vehicle

    vehicle = load_vehicle(preset)
    for cycle_name in list_cycles():
        r = simulate(vehicle, load_cycle(cycle_name), on_limit="continue")
        led = r.ledger
        # identities hold per step; only rounding remains (see test_ledger_balances_on_every_cycle)
        assert abs(led.residual_j) < 1e-9 * led.throughput_j, cycle_name
        assert led["friction_brake_energy_j"] >= -1e-9 and led["motor_loss_j"] > 0, cycle_name
        assert r.summary["regen_energy_j"] <= -led["wheel_energy_negative_j"] + led["aux_energy_j"], cycle_name
        # and against the time series' own integral and the ledger's other identities (docs/simulation.md)
        scale, ts = led.throughput_j, r.timeseries
        terminal = float(np.sum(ts["battery_power_w"].to_numpy()[1:] * np.diff(ts["time_s"].to_numpy())))
        assert terminal == pytest.approx(led["battery_terminal_energy_j"], abs=1e-9 * scale), cycle_name
        assert led["battery_chemical_energy_j"] == pytest.approx(
            led["battery_terminal_energy_j"] + led["battery_internal_loss_j"], abs=1e-12 * scale), cycle_name
        wheel = led["wheel_energy_positive_j"] + led["wheel_energy_negative_j"]
        parts = sum(led[k] for k in ("aero_energy_j", "rolling_energy_j", "grade_energy_j", "inertia_energy_j"))
        assert wheel == pytest.approx(parts, abs=1e-12 * scale), cycle_name


def test_an_empty_battery_is_refused():
    long = load_cycle("hwfet").repeat(60)  # about 1000 km
    with pytest.raises(InfeasibleDemandError, match=r"the battery is empty \(SOC below 0\) at t = "):
        simulate(CAR, long)


def test_a_pack_charged_beyond_full_is_refused_with_the_same_words_as_the_cli():
    from tractive.chain.simulate import pack_state

    assert pack_state(-0.01) == "empty (SOC below 0)" and pack_state(0.2) == "overfull (SOC above 1)"
    t = np.arange(0.0, 3600.0 * 3, 1.0)  # three hours down a 6 % slope at 15 m/s from a full pack: regen fills it
    downhill = DriveCycle("downhill", t, np.full(t.size, 15.0), grade_rad=np.full(t.size, -math.atan(0.06)))
    with pytest.raises(InfeasibleDemandError, match=r"the battery is overfull \(SOC above 1\) at t = "):
        simulate(CAR, downhill, initial_soc=1.0)


def test_stop_at_soc_cuts_the_run():
    long = load_cycle("hwfet").repeat(20)
    r = simulate(CAR, long, stop_at_soc=0.5)
    soc = r.timeseries["soc"].to_numpy()
    assert soc[-1] <= 0.5 < soc[-2]
    assert r.summary["distance_m"] < long.distance_m


@pytest.mark.parametrize("decel, limit", [(2.0, 0.8), (0.5, 0.8)])
def test_blended_braking_limits_the_motor_to_its_deceleration(decel, limit):
    """A stop at constant deceleration with no road load: the motor brakes with at most
    m * a_max (written from the definition), the friction brakes take the rest."""
    car = CAR.replace(**{"body.drag_coefficient": 1e-9, "body.rolling_resistance_coefficient": 0.0,
                         "regen.fade_speed_m_per_s": 0.0, "regen.max_deceleration_m_per_s2": limit})
    v0 = 20.0
    t = np.linspace(0.0, v0 / decel, 401)
    cycle = DriveCycle(name="stop", time_s=t, speed_m_per_s=v0 - decel * t)
    s = simulate(car, cycle).summary
    m_i = 1600 + 4 * 0.8 / 0.33**2
    distance = v0**2 / (2 * decel)
    wheel_braking = 0.5 * m_i * v0**2
    motor_at_wheel = min(wheel_braking, 1600 * limit * distance) * 0.95  # share 0.95
    assert s["wheel_energy_negative_j"] == pytest.approx(-wheel_braking, rel=1e-6)
    assert s["motor_regen_shaft_energy_j"] == pytest.approx(motor_at_wheel * 0.97, rel=1e-6)
    assert s["friction_brake_energy_j"] == pytest.approx(wheel_braking - motor_at_wheel, rel=1e-6)


def test_a_numpy_number_is_a_start_soc_and_text_is_not():
    from tractive.vehicle.presets import load_vehicle

    bolt, cycle = load_vehicle("chevrolet_bolt_2017"), load_cycle("udds").segment(0, 120)
    reference = simulate(bolt, cycle, initial_soc=0.5)
    for soc in (np.float32(0.5), np.int64(1) / 2, np.float64(0.5)):  # np.float32 and np.int64 were refused
        assert simulate(bolt, cycle, initial_soc=soc).summary["soc_end"] == reference.summary["soc_end"]
    assert simulate(bolt, cycle, initial_soc=np.int64(1)).summary["soc_start"] == 1.0
    for bad, message in (("0.5", "initial_soc must be a number"), (np.nan, "initial_soc = nan is not finite"),
                         (True, "initial_soc must be a number")):
        with pytest.raises(InvalidInputError, match=message):
            simulate(bolt, cycle, initial_soc=bad)
    with pytest.raises(InvalidInputError, match="stop_at_soc must be a number .* got '0.5'"):  # was "out of range"
        simulate(bolt, cycle, stop_at_soc="0.5")


@pytest.mark.parametrize("name", [3, "", "  "])
def test_a_run_name_is_text(name):
    from tractive.vehicle.presets import load_vehicle

    with pytest.raises(InvalidInputError, match="name must be a non-empty string"):
        simulate(load_vehicle("chevrolet_bolt_2017"), load_cycle("udds"), name=name)


def test_a_keyword_typo_names_the_parameter():
    from tractive.vehicle.presets import load_vehicle

    with pytest.raises(TypeError, match=r"simulate\(\) got an unexpected keyword argument 'onlimit' \(did you mean "
                                        r"'on_limit'\?\); allowed: vehicle, cycle, on_limit, initial_soc"):
        simulate(load_vehicle("chevrolet_bolt_2017"), load_cycle("udds"), onlimit="continue")


def _documented(start: str, end: str) -> set[str]:
    """The names in backquotes of docs/simulation.md between ``start`` and ``end``."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "simulation.md").read_text(encoding="utf-8")
    part = text[text.index(start):text.index(end, text.index(start))]
    return set(re.findall(r"`([a-z][a-z0-9_]*)`", part.split(":", 1)[1]))


def test_every_summary_key_and_column_is_documented_and_every_documented_one_is_there():
    from tractive.vehicle.presets import load_vehicle

    r = simulate(load_vehicle("chevrolet_bolt_2017"), load_cycle("udds"))
    assert set(r.summary) == _documented("`summary.json` keys (SI", "`timeseries.csv` columns")
    assert set(r.timeseries.columns) == _documented("`timeseries.csv` columns", "## Range")

