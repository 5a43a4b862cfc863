"""Tests of tractive.chain.performance against closed forms: constant force, constant power,
grip-limited launch, top speed and gradeability; the battery limit with its voltage sag; bad input."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tractive.chain.performance import (MPH_M_PER_S, acceleration_run, full_throttle, gradeability,
                                        performance_parameters, road_load_n, run_performance, top_speed)
from tractive.errors import InvalidInputError
from tractive.vehicle.params import Performance, vehicle_from_dict
from tractive.vehicle.presets import list_presets, load_vehicle

G = 9.81
KMH = 1.0 / 3.6


def make_vehicle(*, mass=1500.0, cd=0.0, area=2.0, cr=0.0, ratio=9.0, radius=0.3, eta_t=1.0, eta_m=1.0,
                 torque=300.0, power=5e6, speed_rpm=20000.0, battery_power=None, emf=400.0, resistance=0.01,
                 aux=0.0, performance=None, transmission=None):
    data = {
        "name": "test car",
        "body": {"mass_kg": mass, "wheel_radius_m": radius, "drag_coefficient": cd, "frontal_area_m2": area,
                 "rolling_resistance_coefficient": cr},
        "transmission": {"gear_ratio": ratio, "efficiency": eta_t},
        "motor": {"type": "constant_efficiency", "efficiency": eta_m, "max_power_w": power, "max_torque_n_m": torque,
                  "max_speed_rad_per_s": speed_rpm * math.pi / 30.0},
        "regen": {"max_fraction": 0.5, "fade_speed_m_per_s": 2.0},
        "battery": {"capacity_ah": 150.0, "soc_min": 0.05, "soc_max": 0.95, "emf_v": emf,
                    "internal_resistance_ohm": resistance},
        "auxiliary": {"power_w": aux},
        "performance": {"tyre_friction_coefficient": 2.0, "driven_axle": "all"} if performance is None else performance,
    }
    if battery_power is not None:
        data["battery"]["max_discharge_power_w"] = battery_power
    if transmission is not None:
        data["transmission"] = transmission
    return vehicle_from_dict(data)


def test_constant_force_gives_v_equal_f_over_m_t():
    car = make_vehicle(torque=300.0, ratio=9.0, radius=0.3, eta_t=0.95)
    force = 300.0 * 9.0 * 0.95 / 0.3  # 8550 N, below mu m g = 29430 N: the motor's torque holds
    run = acceleration_run(car, 30.0, marks=(10.0, 20.0))
    v = run["speed_m_per_s"]
    assert set(run["limit"]) == {"motor torque"}
    np.testing.assert_allclose(run["time_s"], 1500.0 * v / force, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(run["distance_m"], 1500.0 * v * v / (2.0 * force), rtol=1e-9, atol=1e-12)
    s = run_performance(car).summary
    assert s["acceleration_0_100_kmh_s"] == pytest.approx(1500.0 * 100.0 * KMH / force, rel=1e-12)
    assert s["acceleration_0_60_mph_s"] == pytest.approx(1500.0 * 60.0 * MPH_M_PER_S / force, rel=1e-12)
    assert s["acceleration_80_120_kmh_s"] == pytest.approx(1500.0 * 40.0 * KMH / force, rel=1e-9)
    # rollout: the clock starts after the first foot, at v = sqrt(2 F s / m)
    v_foot = math.sqrt(2.0 * force * 0.3048 / 1500.0)
    assert s["acceleration_0_60_mph_rollout_s"] == pytest.approx(1500.0 * (60.0 * MPH_M_PER_S - v_foot) / force,
                                                                 rel=1e-6)


def test_constant_power_gives_t_equal_m_v2_over_2p():
    # torque-limited to the motor's base speed, then constant power: t = m v_b / F + m (v^2 - v_b^2) / (2 P)
    mass, power, torque, ratio, radius, eta_t = 1600.0, 100e3, 1000.0, 9.0, 0.3, 0.9
    car = make_vehicle(mass=mass, power=power, torque=torque, ratio=ratio, radius=radius, eta_t=eta_t)
    f_max = torque * ratio * eta_t / radius
    p_wheel = power * eta_t
    v_base = p_wheel / f_max
    assert f_max < 2.0 * mass * G  # the grip (mu = 2, all-wheel drive) does not hold it
    run = acceleration_run(car, 40.0, marks=(20.0, 30.0))
    for v in (20.0, 30.0, 40.0):
        t = float(np.interp(v, run["speed_m_per_s"], run["time_s"]))
        exact = mass * v_base / f_max + mass * (v * v - v_base * v_base) / (2.0 * p_wheel)
        assert t == pytest.approx(exact, rel=1e-12)
        # and the plain closed form for a start at constant power, to the base-speed correction
        assert t == pytest.approx(mass * v * v / (2.0 * p_wheel), abs=mass * v_base / (2.0 * f_max) * 1.000001)
    assert run["limit"][-1] == "motor power"


def test_a_gearbox_runs_on_at_constant_power_past_the_first_gears_top_speed():
    # gear 1 (12:1) torque-limited to its base speed, then constant power to its top speed; gear 2
    # (6:1) reaches constant power below that (base 10 m/s < 10.47 m/s): the power holds throughout
    mass, power, torque, radius, eta = 1600.0, 100e3, 500.0, 0.3, 0.9
    box = {"gear_ratios": [12.0, 6.0], "gear_efficiencies": [eta, eta]}
    car = make_vehicle(mass=mass, power=power, torque=torque, radius=radius, speed_rpm=4000.0, transmission=box)
    w_max = 4000.0 * math.pi / 30.0
    f_1 = torque * 12.0 * eta / radius
    v_base, v_top_1 = power * eta / f_1, w_max * radius / 12.0
    assert power * radius / (torque * 6.0) < v_top_1
    run = acceleration_run(car, 20.0, marks=(8.0, 15.0))
    for v in (8.0, 15.0, 20.0):
        t = float(np.interp(v, run["speed_m_per_s"], run["time_s"]))
        assert t == pytest.approx(mass * v_base / f_1 + mass * (v * v - v_base * v_base) / (2.0 * power * eta), rel=1e-12)
    v = run["speed_m_per_s"]
    assert (run["gear"][v < v_top_1 * (1 - 1e-9)] == 1).all() and (run["gear"][v > v_top_1 * (1 + 1e-9)] == 2).all()
    assert top_speed(car) == (pytest.approx(w_max * radius / 6.0, rel=1e-12), "motor speed")
    # gear 1 alone stops at its top speed
    single = make_vehicle(mass=mass, power=power, torque=torque, radius=radius, speed_rpm=4000.0, ratio=12.0, eta_t=eta)
    assert top_speed(single)[0] == pytest.approx(v_top_1, rel=1e-12)
    series = run_performance(car).timeseries
    assert set(series["gear"]) == {1, 2}


def test_a_gearbox_shifts_up_where_the_next_gear_pushes_harder():
    # gear 1 at constant power P eta_1 / v; gear 2 torque-limited at T G_2 eta_2 / r: equal at
    # v_s = P eta_1 r / (T G_2 eta_2), below gear 1's top speed
    power, torque, radius, e_1, e_2 = 100e3, 500.0, 0.3, 0.9, 0.95
    box = {"gear_ratios": [12.0, 6.0], "gear_efficiencies": [e_1, e_2]}
    car = make_vehicle(power=power, torque=torque, radius=radius, speed_rpm=4000.0, transmission=box)
    v_s = power * e_1 * radius / (torque * 6.0 * e_2)
    assert power * radius / (torque * 12.0) < v_s < 4000.0 * math.pi / 30.0 * radius / 12.0
    state = full_throttle(car, [v_s * (1 - 1e-6), v_s * (1 + 1e-6)])
    assert state["gear"].tolist() == [1, 2]
    assert state["limit"].tolist() == ["motor power", "motor torque"]
    np.testing.assert_allclose(state["drive_force_n"], [power * e_1 / (v_s * (1 - 1e-6)), torque * 6.0 * e_2 / radius],
                               rtol=1e-12)


def test_a_one_gear_list_performs_as_the_fixed_reduction():
    bolt = load_vehicle("chevrolet_bolt_2017")
    listed = bolt.replace(transmission={"gear_ratios": [9.0], "gear_efficiencies": [0.98]})
    a, b = run_performance(bolt), run_performance(listed)
    assert a.summary == b.summary and a.timeseries.equals(b.timeseries)


@pytest.mark.parametrize("axle, expected", [
    ("front", 0.8 * 0.6 * G / (1.0 + 0.8 * 0.5 / 2.5)),
    ("rear", 0.8 * 0.4 * G / (1.0 - 0.8 * 0.5 / 2.5)),
    ("all", 0.8 * G),
])
def test_grip_limited_acceleration_is_mu_g_times_the_driven_share(axle, expected):
    perf = {"tyre_friction_coefficient": 0.8, "driven_axle": axle, "cg_height_m": 0.5, "wheelbase_m": 2.5,
            "front_weight_fraction": 0.6}
    car = make_vehicle(torque=2000.0, performance=perf)  # 60 kN at the wheels: far beyond the grip
    state = full_throttle(car, [0.0, 5.0, 10.0])
    assert list(state["limit"]) == ["traction"] * 3
    np.testing.assert_allclose(state["acceleration_m_per_s2"], expected, rtol=1e-12)
    # the driven axle carries the static share plus the transfer m a h / L (to the rear)
    share = {"front": 0.6, "rear": 0.4}.get(axle)
    if share is not None:
        sign = 1.0 if axle == "front" else -1.0
        np.testing.assert_allclose(state["driven_axle_load_n"],
                                   1500.0 * G * share - sign * 1500.0 * expected * 0.5 / 2.5, rtol=1e-12)
        np.testing.assert_allclose(state["drive_force_n"], 0.8 * state["driven_axle_load_n"], rtol=1e-12)
    s = run_performance(car).summary
    assert s["launch_limit"] == "traction"
    assert s["acceleration_0_100_kmh_s"] == pytest.approx(100.0 * KMH / expected, rel=1e-9)
    assert s["traction_limited_until_kmh"] > 100.0


def test_traction_limit_with_rolling_resistance_and_rotating_inertia():
    # front drive: F (1 + mu (m/m_i) h/L) = mu (f W - (h/L)(0 - (m/m_i) F_road)), a = (F - F_road) / m_i
    perf = {"tyre_friction_coefficient": 1.0, "driven_axle": "front", "cg_height_m": 0.55, "wheelbase_m": 2.7,
            "front_weight_fraction": 0.58}
    car = make_vehicle(torque=2000.0, cr=0.012, performance=perf)
    car = car.replace(**{"body.wheel_inertia_kg_m2": 1.2})
    m, m_i = 1500.0, car.body.inertial_mass_kg
    assert m_i > m
    f_road = 0.012 * m * G
    f = (0.58 * m * G + 0.55 / 2.7 * m / m_i * f_road) / (1.0 + m / m_i * 0.55 / 2.7)
    state = full_throttle(car, [3.0])
    assert state["drive_force_n"][0] == pytest.approx(f, rel=1e-12)
    assert state["acceleration_m_per_s2"][0] == pytest.approx((f - f_road) / m_i, rel=1e-12)
    assert state["drive_force_n"][0] == pytest.approx(1.0 * state["driven_axle_load_n"][0], rel=1e-12)


def test_battery_power_limit_and_voltage_sag():
    # 60 kW at the terminals with a 2 kW auxiliary load: 58 kW reach the motor (eta 0.9)
    car = make_vehicle(power=200e3, torque=1000.0, eta_m=0.9, battery_power=60e3, aux=2000.0, emf=350.0,
                       resistance=0.1)
    v = np.array([15.0, 25.0])
    state = full_throttle(car, v)
    assert list(state["limit"]) == ["battery power", "battery power"]
    np.testing.assert_allclose(state["battery_power_w"], 60e3, rtol=1e-9)
    np.testing.assert_allclose(state["drive_force_n"] * v, 58e3 * 0.9, rtol=1e-9)
    current = (350.0 - math.sqrt(350.0**2 - 4.0 * 0.1 * 60e3)) / (2.0 * 0.1)
    np.testing.assert_allclose(state["battery_current_a"], current, rtol=1e-12)
    np.testing.assert_allclose(state["battery_voltage_v"], 350.0 - 0.1 * current, rtol=1e-12)
    # without a stated limit the battery gives at most E^2 / (4 R) (here 306 kW, above the motor's need)
    weak = make_vehicle(power=200e3, torque=1000.0, emf=350.0, resistance=0.5)
    p_max = 350.0**2 / (4.0 * 0.5)
    state = full_throttle(weak, [20.0])
    assert state["limit"][0] == "battery power"
    assert state["battery_power_w"][0] == pytest.approx(p_max, rel=1e-9)
    assert state["battery_voltage_v"][0] == pytest.approx(175.0, rel=1e-4)  # half the EMF at maximum power


def test_top_speed_where_power_meets_road_load():
    mass, power, cd, area, cr = 1600.0, 80e3, 0.3, 2.2, 0.01
    car = make_vehicle(mass=mass, power=power, torque=2000.0, cd=cd, area=area, cr=cr, eta_t=0.95)
    v, limit = top_speed(car)
    roots = np.roots([0.5 * 1.225 * cd * area, 0.0, cr * mass * G, -power * 0.95])
    exact = max(r.real for r in roots if abs(r.imag) < 1e-9)
    assert v == pytest.approx(exact, rel=1e-9)
    assert limit == "motor power"
    # a low motor top speed sets it instead
    slow = car.replace(**{"motor.max_speed_rad_per_s": 500.0})
    v, limit = top_speed(slow)
    assert (v, limit) == (pytest.approx(500.0 * 0.3 / 9.0, rel=1e-12), "motor speed")
    s = run_performance(slow).summary
    assert s["top_speed_kmh"] == pytest.approx(500.0 * 0.3 / 9.0 * 3.6, rel=1e-12)
    assert s["acceleration_80_120_kmh_s"] is None  # 60 km/h top speed
    assert s["acceleration_0_100_kmh_s"] is None


def test_a_speed_just_below_top_speed_is_reached():
    # torque-limited, no road load: t = m v / F. With the motor's top speed at 100.05 km/h the run
    # ended at 0.999 of it, and 0-100 km/h was None, "cannot reach"
    mass, torque, ratio, radius = 1500.0, 300.0, 9.0, 0.3
    force = torque * ratio / radius
    for top_kmh in (100.05, 120.01):
        car = make_vehicle(mass=mass, torque=torque, ratio=ratio, radius=radius,
                           speed_rpm=top_kmh * KMH * ratio / radius * 30.0 / math.pi)
        s = run_performance(car).summary
        assert s["top_speed_limit"] == "motor speed"
        assert s["top_speed_kmh"] == pytest.approx(top_kmh, rel=1e-12)
        assert s["acceleration_0_100_kmh_s"] == pytest.approx(mass * 100.0 * KMH / force, rel=1e-9)
    assert s["acceleration_80_120_kmh_s"] == pytest.approx(mass * 40.0 * KMH / force, rel=1e-9)
    # power-limited top speed at 100.05 km/h: constant power P against a drag C v^2 alone, after a
    # torque-limited start; t(v) = m v_b / F + integral of m v / (P - C v^3) from v_b to v, whose
    # integrand grows as 1 / (v_top - v) near the top (quadrature by scipy, to 1e-10)
    from scipy.integrate import quad

    power = 100e3
    for top_kmh in (100.05, 100.0001):
        v_top = top_kmh * KMH
        c = power / v_top ** 3  # C v_top^3 = P
        area = c / (0.5 * 1.225 * 0.3)
        car = make_vehicle(mass=mass, torque=torque, ratio=ratio, radius=radius, power=power, cd=0.3, area=area)
        assert top_speed(car) == (pytest.approx(v_top, rel=1e-9), "motor power")
        v_b = power / force
        f_drag = lambda v: c * v * v  # noqa: E731
        exact = (quad(lambda v: mass / (force - f_drag(v)), 0.0, v_b)[0]
                 + quad(lambda v: mass * v / (power - c * v ** 3), v_b, 100.0 * KMH, limit=200, epsrel=1e-10)[0])
        t = run_performance(car).summary["acceleration_0_100_kmh_s"]
        assert t is not None and t == pytest.approx(exact, rel=1e-3)  # was None; on the 0.01 m/s grid alone, 14 x


@pytest.mark.parametrize("axle", ["all", "front", "rear"])
def test_gradeability_from_standstill_is_grip_limited(axle):
    mu, cr, f, h, wb = 0.9, 0.01, 0.6, 0.5, 2.5
    perf = {"tyre_friction_coefficient": mu, "driven_axle": axle, "cg_height_m": h, "wheelbase_m": wb,
            "front_weight_fraction": f}
    car = make_vehicle(torque=3000.0, cr=cr, performance=perf)
    # at the limit a = 0: mu N = m g (sin + Cr cos), N = m g (share cos -/+ sin h / L)
    exact = {"all": mu - cr, "front": (mu * f - cr) / (1.0 + mu * h / wb),
             "rear": (mu * (1.0 - f) - cr) / (1.0 - mu * h / wb)}[axle]
    assert math.tan(gradeability(car, 0.0)) == pytest.approx(exact, rel=1e-9)


def test_gradeability_at_speed_is_power_limited():
    mass, power, cd, area = 1500.0, 60e3, 0.3, 2.0
    car = make_vehicle(mass=mass, power=power, torque=3000.0, cd=cd, area=area)
    v = 25.0
    drag = 0.5 * 1.225 * cd * area * v * v
    exact = math.asin((power / v - drag) / (mass * G))
    assert gradeability(car, v) == pytest.approx(exact, rel=1e-9)
    assert gradeability(car, 200.0) is None  # above top speed
    s = run_performance(car, grade_speed_kmh=90.0).summary
    assert s["gradeability_at_speed_deg"] == pytest.approx(math.degrees(exact), rel=1e-9)


def test_every_preset_has_figures():
    for name in list_presets():
        s = run_performance(load_vehicle(name)).summary
        assert 2.0 < s["acceleration_0_60_mph_s"] < s["acceleration_0_100_kmh_s"] < 30.0, name
        assert s["acceleration_0_60_mph_rollout_s"] < s["acceleration_0_60_mph_s"]
        assert 100.0 < s["top_speed_kmh"] < 300.0, name
        assert s["gradeability_standstill_pct"] > s["gradeability_at_speed_pct"] > 0.0
        assert s["battery_min_voltage_v"] < load_vehicle(name).battery.emf_at(s["soc"])


def test_time_series_is_the_run_in_time():
    car = load_vehicle("chevrolet_bolt_2017")
    r = run_performance(car)
    ts = r.timeseries
    assert np.all(np.diff(ts["time_s"]) > 0) and np.all(np.diff(ts["speed_m_per_s"]) > 0)
    t100 = float(np.interp(100.0 * KMH, ts["speed_m_per_s"], ts["time_s"]))
    assert t100 == pytest.approx(r.summary["acceleration_0_100_kmh_s"], abs=0.01)
    # acceleration is the derivative of the speed
    a = np.gradient(ts["speed_m_per_s"], ts["time_s"])
    np.testing.assert_allclose(a[5:-5], ts["acceleration_m_per_s2"][5:-5], rtol=0.02)
    assert set(ts["limit"]) <= {"motor torque", "motor power", "battery power", "traction", "motor speed"}


def test_defaults_without_a_performance_table():
    bolt = dataclasses.replace(load_vehicle("chevrolet_bolt_2017"), performance=None)
    assert performance_parameters(bolt) == Performance()
    s = run_performance(bolt).summary
    assert s["performance_defaults"] is True
    assert s["performance"]["tyre_friction_coefficient"] == 0.8


def test_road_load_acts_from_the_first_movement():
    car = make_vehicle(cr=0.01)
    assert road_load_n(car, 0.0) == pytest.approx(0.01 * 1500.0 * G)


@pytest.mark.parametrize("key, value, words", [
    ("performance.tyre_friction_coefficient", 3.0, ["performance.tyre_friction_coefficient = 3", "> 0 and <= 2"]),
    ("performance.tyre_friction_coefficient", 0.0, ["performance.tyre_friction_coefficient = 0", "> 0 and <= 2"]),
    ("performance.driven_axle", "fwd", ["performance.driven_axle = 'fwd'", "front, rear, all"]),
    ("performance.front_weight_fraction", 1.0, ["performance.front_weight_fraction = 1", "< 1"]),
    ("performance.wheelbase_m", -2.0, ["performance.wheelbase_m = -2", "m"]),
])
def test_bad_performance_parameters_are_refused(key, value, words):
    bolt = load_vehicle("chevrolet_bolt_2017")
    with pytest.raises(InvalidInputError) as info:
        bolt.replace(**{key: value})
    for w in words:
        assert w in str(info.value)


def test_a_rear_drive_car_that_would_lift_its_front_is_refused():
    with pytest.raises(InvalidInputError, match="front wheels would lift"):
        Performance(tyre_friction_coefficient=2.0, driven_axle="rear", cg_height_m=1.5, wheelbase_m=2.5)


def test_bad_run_arguments():
    car = make_vehicle()
    with pytest.raises(InvalidInputError, match="speed_m_per_s"):
        full_throttle(car, [-1.0])
    with pytest.raises(InvalidInputError, match="grade_speed_kmh"):
        run_performance(car, grade_speed_kmh=-5.0)
    with pytest.raises(InvalidInputError, match="cannot reach"):
        acceleration_run(car.replace(**{"body.drag_coefficient": 0.3, "motor.max_power_w": 20e3}), 60.0)
    with pytest.raises(InvalidInputError, match="soc"):
        run_performance(car, soc=0.99)  # outside the SOC window 0.05-0.95
    with pytest.raises(InvalidInputError, match="Vehicle"):
        run_performance("chevrolet_bolt_2017")


def test_speeds_that_are_not_numbers_are_named():
    bolt = load_vehicle("chevrolet_bolt_2017")
    with pytest.raises(InvalidInputError, match=r"speed_m_per_s must be numeric \[m/s\], got text"):  # was 10 m/s
        full_throttle(bolt, ["10"])
    with pytest.raises(InvalidInputError, match="must be finite and >= 0 m/s, got -5 m/s"):
        full_throttle(bolt, [1.0, -5.0])
    with pytest.raises(TypeError, match=r"'grade_speed' \(did you mean 'grade_speed_kmh'\?\)"):
        run_performance(bolt, grade_speed=50)
