"""Property tests of the physics and of the vehicle file (Hypothesis).

Random valid vehicles are presets with their main parameters redrawn within sensible ranges
(:func:`vehicles`); random valid cycles are piecewise-linear speed traces with random grades and
time steps (:func:`cycles`). The properties:

- the energy ledger balances: ``|residual| <= 1e-9 * throughput``;
- every loss is >= 0, as a total and in every step;
- regeneration never creates energy: the energy into the battery while braking is at most the
  braking energy at the wheels;
- the SOC stays within ``[soc_min, soc_max]``, or the summary says it left the window (and when);
  a pack too small for the cycle raises InfeasibleDemandError naming the empty battery, and with
  on_limit="continue" runs to the end with the summary naming when and where the pack ran out;
- ``Vehicle.to_toml`` -> ``read_vehicle_toml`` gives back an equal vehicle;
- road load rises with speed on the flat in still air, and is zero at rest on the flat.

The whole file runs in a few seconds (``max_examples`` below); ``deadline=None`` because a first
simulation may be slow to warm up.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from tractive.cycles import DriveCycle
from tractive.errors import InfeasibleDemandError, TractiveError
from tractive.vehicle.presets import list_presets, load_vehicle
from tractive.physics.roadload import coastdown_force_n, interval_energy_terms_j, tractive_force_n
from tractive.chain.simulate import simulate
from tractive.vehicle.params import Vehicle, read_vehicle_toml

# derandomize: the same examples on every run, so CI gives one verdict (long random campaigns:
# scripts/fuzz_long.py)
SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)

# Bases of the random vehicles: a FASTSim preset with a power-fraction motor map, one with a
# resistance-against-SOC table and measured cells, and the paper's PMDC motor.
BASES = ("chevrolet_bolt_2017", "nissan_leaf_2013_measured_cells", "mercedes_c_class_paper", "tesla_model_s60_2wd_2016")

# no subnormals: a power of 1e-313 W is no input a user has, and products of such lose their digits
finite = dict(allow_nan=False, allow_infinity=False, allow_subnormal=False)


def between(lo: float, hi: float):
    return st.floats(min_value=lo, max_value=hi, **finite)


@st.composite
def vehicles(draw, bases=BASES) -> Vehicle:
    """A preset with mass, drag, area, rolling coefficient, gear ratio, efficiencies, auxiliary
    load, regeneration share and fade speed, battery capacity and SOC window drawn at random."""
    base = load_vehicle(draw(st.sampled_from(bases)))
    peak = base.motor.peak_efficiency or 1.0
    if base.road_load is not None:  # a preset with coast-down coefficients: draw those instead of drag and rolling
        road = {"road_load.a_n": draw(between(50.0, 400.0)), "road_load.b_n_per_m_per_s": draw(between(0.0, 8.0)),
                "road_load.c_n_per_m2_per_s2": draw(between(0.2, 1.2))}
    else:
        road = {"body.drag_coefficient": draw(between(0.15, 0.6)), "body.frontal_area_m2": draw(between(1.5, 3.5)),
                "body.rolling_resistance_coefficient": draw(between(0.004, 0.02))}
    if base.transmission.gear_ratio is not None:  # one reduction (a gearbox preset, the Taycan's, keeps its gears)
        gears = {"transmission.gear_ratio": base.transmission.gear_ratio * draw(between(0.7, 1.3)),
                 "transmission.efficiency": draw(between(0.85, 1.0))}
    else:
        gears = {}
    changes = {
        "body.mass_kg": draw(between(800.0, 3000.0)),
        **road,
        **gears,
        "motor.efficiency_scale": draw(between(0.85, min(1.0, 1.0 / peak))),
        "auxiliary.power_w": draw(between(0.0, 3000.0)),
        "regen.max_fraction": draw(between(0.0, 1.0)),
        "regen.fade_speed_m_per_s": draw(between(0.0, 10.0)),
        "battery.capacity_ah": draw(between(0.5, 10.0) | between(10.0, 300.0)),
        "battery.soc_min": draw(between(0.0, 0.4)),
        "battery.soc_max": draw(between(0.6, 1.0)),
    }
    return base.replace(**changes)


@st.composite
def cycles(draw, max_knots: int = 8) -> DriveCycle:
    """A piecewise-linear speed trace (knots every 5-60 s, accelerations within -3..+2.5 m/s^2,
    speed 0-35 m/s), sampled at a random step of 0.1-2 s, with grades within +-8 % (linear
    between knots)."""
    n_knots = draw(st.integers(min_value=2, max_value=max_knots))
    spans = draw(st.lists(between(5.0, 60.0), min_size=n_knots - 1, max_size=n_knots - 1))
    speeds = [draw(st.sampled_from([0.0, 0.0, 5.0]) | between(0.0, 20.0))]
    for span in spans:
        dv = draw(between(-3.0 * span, 2.5 * span))
        speeds.append(float(np.clip(speeds[-1] + dv, 0.0, 35.0)))
    grades = draw(st.lists(between(-0.08, 0.08), min_size=n_knots, max_size=n_knots))
    knots = np.concatenate(([0.0], np.cumsum(spans)))
    dt = draw(between(0.1, 2.0))
    t = np.arange(0.0, knots[-1] + 1e-9, dt)
    if t.size < 2:
        t = np.array([0.0, knots[-1]])
    return DriveCycle(
        "random",
        t,
        np.interp(t, knots, speeds),
        grade_rad=np.arctan(np.interp(t, knots, grades)),
        source="hypothesis",
    )


def run(vehicle: Vehicle, cycle: DriveCycle, on_limit: str):
    """The simulation result, or None when it stops with InfeasibleDemandError (checked here)."""
    try:
        return simulate(vehicle, cycle, on_limit=on_limit)
    except InfeasibleDemandError as exc:
        message = str(exc)
        assert message and "\n" not in message
        event("InfeasibleDemandError: " + ("empty or overfull battery" if "battery is" in message else "a limit"))
        return None


LOSS_KEYS = ("battery_internal_loss_j", "aux_energy_j", "converter_loss_j", "motor_loss_j", "transmission_loss_j",
             "friction_brake_energy_j")
LOSS_COLUMNS = ("battery_internal_loss_w", "aux_power_w", "converter_loss_w", "motor_loss_w", "transmission_loss_w",
                "friction_brake_power_w")

on_limits = st.sampled_from(["error", "error", "error", "continue"])


# --------------------------------------------------------------------------------------------------
# Energy
# --------------------------------------------------------------------------------------------------


@settings(max_examples=40, **SETTINGS)
@given(vehicles(), cycles(), on_limits)
def test_energy_ledger_balances(vehicle, cycle, on_limit):
    result = run(vehicle, cycle, on_limit)
    assume(result is not None)
    ledger = result.ledger
    assert ledger.throughput_j >= 0.0
    assert abs(ledger.residual_j) <= 1e-9 * ledger.throughput_j  # exactly 0 for a run with no energy at all


@settings(max_examples=40, **SETTINGS)
@given(vehicles(), cycles(), on_limits)
def test_losses_are_never_negative(vehicle, cycle, on_limit):
    result = run(vehicle, cycle, on_limit)
    assume(result is not None)
    scale = 1e-12 * max(1.0, result.ledger.throughput_j)
    for key in LOSS_KEYS:
        assert result.ledger[key] >= -scale, key
    ts = result.timeseries
    power_scale = 1e-9 * max(1.0, float(np.abs(ts["wheel_power_w"]).max()), float(np.abs(ts["battery_power_w"]).max()))
    for col in LOSS_COLUMNS:
        assert float(ts[col].min()) >= -power_scale, col


@settings(max_examples=40, **SETTINGS)
@given(vehicles(), cycles(), on_limits)
def test_regeneration_never_creates_energy(vehicle, cycle, on_limit):
    result = run(vehicle, cycle, on_limit)
    assume(result is not None)
    s = result.summary
    braking_at_wheels = -s["wheel_energy_negative_j"]
    tol = 1e-9 * max(1.0, result.ledger.throughput_j)
    assert s["regen_energy_j"] >= 0.0
    assert s["regen_energy_j"] <= braking_at_wheels + tol
    assert s["motor_regen_shaft_energy_j"] <= braking_at_wheels + tol
    # step by step: charging power never exceeds the braking power at the wheels
    ts = result.timeseries
    charging = -np.minimum(ts["battery_power_w"].to_numpy(), 0.0)
    braking = -np.minimum(ts["wheel_power_w"].to_numpy(), 0.0)
    assert np.all(charging <= braking + 1e-9 * max(1.0, float(braking.max())))


# --------------------------------------------------------------------------------------------------
# State of charge
# --------------------------------------------------------------------------------------------------


@settings(max_examples=40, **SETTINGS)
@given(vehicles(), cycles(), on_limits)
def test_soc_stays_in_window_or_the_run_says_why(vehicle, cycle, on_limit):
    result = run(vehicle, cycle, on_limit)
    assume(result is not None)
    b = vehicle.battery
    soc = result.timeseries["soc"].to_numpy()
    s = result.summary
    inside = bool(np.all((soc >= b.soc_min - 1e-12) & (soc <= b.soc_max + 1e-12)))
    event("SOC stays in the window" if inside else "SOC leaves the window")
    # beyond 0..1 the run raises instead, or with on_limit='continue' the summary says when
    out = (soc < 0.0) | (soc > 1.0)
    if on_limit == "error" or not out.any():
        assert not out.any() and s["battery_out_of_charge_at_s"] is None
    else:
        assert s["battery_out_of_charge_at_s"] == float(result.timeseries["time_s"].iloc[int(np.argmax(out))])
    if inside:
        assert s["soc_window_left"] is False and s["soc_window_left_at_s"] is None
    else:
        assert s["soc_window_left"] is True
        k = int(np.argmax((soc < b.soc_min - 1e-12) | (soc > b.soc_max + 1e-12)))
        assert s["soc_window_left_at_s"] == pytest.approx(float(result.timeseries["time_s"].iloc[k]))
    assert s["soc_min_reached"] == pytest.approx(float(soc.min()))


@settings(max_examples=30, **SETTINGS)
@given(vehicles(), cycles(), st.data())
def test_soc_leaving_the_window_is_reported(vehicle, cycle, data):
    """A pack sized so that the cycle ends below soc_min (but above 0): the summary says the window was left."""
    b = vehicle.battery
    assume(b.soc_min >= 0.05)
    big = run(vehicle.replace(**{"battery.capacity_ah": 1e4}), cycle, "error")
    assume(big is not None)
    used_ah = (big.summary["soc_start"] - big.summary["soc_end"]) * 1e4
    assume(used_ah > 1e-3)
    end_soc = data.draw(between(0.3 * b.soc_min, 0.8 * b.soc_min), label="end_soc")
    sized = vehicle.replace(**{"battery.capacity_ah": used_ah / (b.start_soc - end_soc)})
    result = run(sized, cycle, "error")
    assume(result is not None)
    soc = result.timeseries["soc"].to_numpy()
    assert soc[-1] < b.soc_min and soc[-1] > 0.0
    s = result.summary
    assert s["soc_window_left"] is True
    k = int(np.argmax((soc < b.soc_min - 1e-12) | (soc > b.soc_max + 1e-12)))
    assert s["soc_window_left_at_s"] == pytest.approx(float(result.timeseries["time_s"].iloc[k]))


@settings(max_examples=15, **SETTINGS)
@given(vehicles(), between(8.0, 20.0), between(600.0, 1800.0))
def test_empty_battery_raises_infeasible_demand(vehicle, speed, duration):
    """A steady drive on the flat with a pack far too small for it: the run stops, naming the empty battery."""
    small = vehicle.replace(**{"battery.capacity_ah": 0.01})
    t = np.arange(0.0, duration + 1.0, 1.0)
    v = np.minimum(speed, t * 0.2)  # a gentle start (within every preset's power limits), then constant speed
    cycle = DriveCycle("steady", t, v)
    with pytest.raises(InfeasibleDemandError) as err:
        simulate(small, cycle)
    message = str(err.value)
    assert "empty (SOC below 0)" in message and "\n" not in message
    # with on_limit='continue' the run goes on to the end of the cycle and the summary says when and
    # where the pack ran out (the time the error names); the ledger still closes
    at = float(re.search(r"at t = (\S+) s", message).group(1))
    r = simulate(small, cycle, on_limit="continue")
    s = r.summary
    assert s["battery_out_of_charge_at_s"] == pytest.approx(at, rel=1e-5) and s["soc_min_reached"] < 0.0
    assert s["duration_s"] == cycle.time_s[-1] - cycle.time_s[0] and s["distance_m"] == pytest.approx(s["cycle_distance_m"])
    ts = r.timeseries
    k = int(np.searchsorted(ts["time_s"].to_numpy(), s["battery_out_of_charge_at_s"]))
    assert ts["soc"].iloc[k] < 0.0 <= ts["soc"].iloc[k - 1]
    assert s["battery_out_of_charge_distance_m"] == ts["distance_m"].iloc[k]
    assert abs(r.ledger.residual_j) <= 1e-9 * r.ledger.throughput_j


# --------------------------------------------------------------------------------------------------
# The vehicle file
# --------------------------------------------------------------------------------------------------

# Any text a user may put in the name, description and source, control characters included.
texts = st.text(min_size=1, max_size=40)


@settings(max_examples=60, **SETTINGS)
@given(vehicles(bases=tuple(list_presets())), texts, st.text(max_size=60), st.text(max_size=60))
def test_toml_round_trip(vehicle, name, description, source):
    assume(name.strip())
    vehicle = vehicle.replace(name=name, description=description, source=source)
    text = vehicle.to_toml()
    back = read_vehicle_toml(text, is_text=True)
    assert back == vehicle
    assert back.to_toml() == text


@settings(max_examples=60, **SETTINGS)
@given(st.sampled_from(list_presets()), st.text(min_size=1, max_size=40))
def test_preset_round_trip_through_replace_and_toml(name, new_name):
    """Every preset, renamed to any text: a round trip through TOML gives the same vehicle, or
    the new name is refused with a TractiveError (a blank name)."""
    base = load_vehicle(name)
    try:
        renamed = base.replace(name=new_name)
    except TractiveError:
        assert not new_name.strip()
        return
    assert read_vehicle_toml(renamed.to_toml(), is_text=True) == renamed


# --------------------------------------------------------------------------------------------------
# Road load
# --------------------------------------------------------------------------------------------------

speed_lists = st.lists(st.integers(min_value=0, max_value=60_000), min_size=2, max_size=30, unique=True)


@settings(max_examples=100, **SETTINGS)
@given(speed_lists, between(300.0, 40_000.0), between(0.0, 1.5), between(0.3, 12.0), between(0.0, 0.05),
       between(1.0, 1.2), between(0.5, 1.5))
def test_road_load_rises_with_speed_on_the_flat_in_still_air(milli, mass, cd, area, cr, factor, rho):
    v = np.sort(np.array(milli, dtype=float)) / 1000.0  # 0 to 60 m/s, distinct by >= 1 mm/s
    f = tractive_force_n(v, 0.0, mass_kg=mass, drag_coefficient=cd, frontal_area_m2=area,
                         rolling_resistance_coefficient=cr, air_density_kg_per_m3=rho, wind_speed_m_per_s=0.0,
                         grade_rad=0.0, rotating_mass_factor=factor)
    assert np.all(np.diff(f) >= 0.0)
    if cd * area >= 0.01:  # with drag, strictly (a drag area of 0.01 m^2 is still resolved at 1 mm/s apart)
        assert np.all(np.diff(f[v > 0]) > 0.0)
    assert np.all(f >= 0.0)


@settings(max_examples=100, **SETTINGS)
@given(speed_lists, between(0.0, 1e4), between(0.0, 1e3), between(0.0, 100.0))
def test_coastdown_road_load_rises_with_speed(milli, a, b, c):
    v = np.sort(np.array(milli, dtype=float)) / 1000.0
    f = coastdown_force_n(v, a, b, c)
    assert np.all(np.diff(f) >= 0.0)
    assert coastdown_force_n(0.0, a, b, c) == 0.0


@settings(max_examples=60, **SETTINGS)
@given(vehicles(bases=tuple(list_presets())))
def test_vehicle_road_load_rises_with_speed_and_is_zero_at_rest(vehicle):
    """The simulation's road load (steady speed, flat, still air): zero at rest, rising with speed."""
    vehicle = vehicle.replace(**{"ambient.wind_speed_m_per_s": 0.0, "body.extra_force_n": 0.0,
                                 "body.rolling_resistance_speed_coefficient_s_per_m": 0.0})
    rl = vehicle.road_load_coefficients
    v = np.linspace(0.0, 50.0, 101)
    terms = interval_energy_terms_j(
        v, v, 1.0, inertial_mass_kg=vehicle.body.inertial_mass_kg, mass_kg=vehicle.body.mass_kg,
        drag_area_m2=rl["drag_area_m2"], rolling_resistance_coefficient=rl["cr0"],
        rolling_resistance_speed_coefficient_s_per_m=rl["cr1"], air_density_kg_per_m3=rl["air_density_kg_per_m3"],
        wind_speed_m_per_s=0.0, grade_rad=0.0, gravity_m_per_s2=vehicle.ambient.gravity_m_per_s2)
    power = terms.total_j  # J over 1 s at constant speed: the road-load power
    assert power[0] == 0.0
    force = power[1:] / v[1:]
    assert np.all(np.diff(force) > 0.0)


@settings(max_examples=60, **SETTINGS)
@given(between(300.0, 40_000.0), between(0.0, 1.5), between(0.3, 12.0), between(0.0, 0.05), between(1.0, 1.2))
def test_zero_tractive_force_at_rest_on_the_flat(mass, cd, area, cr, factor):
    f = tractive_force_n(0.0, 0.0, mass_kg=mass, drag_coefficient=cd, frontal_area_m2=area,
                         rolling_resistance_coefficient=cr, grade_rad=0.0, wind_speed_m_per_s=0.0,
                         rotating_mass_factor=factor)
    assert float(f) == 0.0


@settings(max_examples=20, **SETTINGS)
@given(vehicles(), between(1.0, 600.0))
def test_standing_still_on_the_flat_draws_only_the_auxiliary_load(vehicle, duration):
    vehicle = vehicle.replace(**{"ambient.wind_speed_m_per_s": 0.0, "body.extra_force_n": 0.0,
                                 "battery.capacity_ah": 300.0})  # 3 kW for 600 s would empty a small pack
    cycle = DriveCycle("rest", np.linspace(0.0, duration, 11), np.zeros(11))
    result = simulate(vehicle, cycle)
    ts = result.timeseries
    assert np.all(ts["wheel_power_w"] == 0.0)
    assert np.all(ts["motor_shaft_power_w"] == 0.0)
    assert np.all(ts["battery_power_w"].iloc[1:] == vehicle.auxiliary.power_w)
    assert result.ledger["wheel_energy_positive_j"] == 0.0 and result.ledger["wheel_energy_negative_j"] == 0.0
    assert math.isclose(result.ledger["aux_energy_j"], vehicle.auxiliary.power_w * duration, rel_tol=1e-12)
