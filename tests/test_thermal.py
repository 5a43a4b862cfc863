"""Thermal models: cabin and HVAC, pack temperature, the cold car (tractive.physics.thermal), and
the chain with them (heat balances, ledger, batches, bad input)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tractive.chain import kernel as engine
from tractive.chain import pack
from tractive.chain.batch import simulate_batch
from tractive.chain.simulate import simulate
from tractive.cycles.cycle import DriveCycle
from tractive.cycles.library import load_cycle
from tractive.errors import InvalidInputError
from tractive.physics import thermal
from tractive.vehicle.params import read_vehicle_toml
from tractive.vehicle.presets import load_vehicle

C0 = 273.15
#: Every thermal model on, defaults otherwise, a PTC heater and a pack heater.
ALL_ON = {"cabin.heat_capacity_j_per_k": 74400.0, "hvac.heater": "ptc", "pack_thermal.heater_max_power_w": 2000.0,
          "warm_up.tyre_warm_rise_k": 15.0}


def thermal_vehicle(preset="bmw_i3_60ah_2014", **changes):
    return load_vehicle(preset).replace(**{**ALL_ON, **changes})


def summary_row(vehicle, cycle, **kw):
    s, _ = engine.run_kernel(pack.pack_variants([vehicle]), cycle, **kw)
    return dict(zip(engine.SUMMARY_COLUMNS, s[0]))


# -- the scalar physics ----------------------------------------------------------------------------

def test_floating_cabin_relaxes_to_its_steady_state():
    c, g, q, ta = 74400.0, 150.0, 300.0, 266.15
    t = 300.0
    for _ in range(20000):
        t, hv = thermal.cabin_step(t, ta, 1.0, c, g, q, False, 295.0, 0.5, 882.0, 5e3, 5e3)
        assert hv == 0.0
    assert t == pytest.approx(ta + q / g, abs=1e-9)


def test_backward_euler_cabin_converges_to_the_exponential():
    c, g, q, ta, t0 = 74400.0, 150.0, 0.0, 266.15, 293.15
    tau = c / g
    errors = []
    for h in (10.0, 1.0, 0.1):
        t = t0
        for _ in range(int(round(600.0 / h))):
            t, _ = thermal.cabin_step(t, ta, h, c, g, q, False, 0.0, 0.0, 0.0, 0.0, 0.0)
        errors.append(abs(t - (ta + (t0 - ta) * math.exp(-600.0 / tau))))
    # first order: ten times shorter steps, ten times smaller error; 0.01 K at 1 s steps
    assert errors[1] < errors[0] / 8 and errors[2] < errors[1] / 8 and errors[1] < 0.015


@pytest.mark.parametrize("h", [0.5, 1.0, 5.0, 30.0])
@pytest.mark.parametrize("t0", [263.15, 290.0, 295.0, 296.0, 320.0])
def test_one_cabin_step_balances_its_heat(h, t0):
    """C (t1 - t0) = h (G (T_amb - t1) + fixed + hvac) in every branch (floating, held, saturated)."""
    c, g, fixed, ta = 74400.0, 150.0, 170.0, 268.15
    for max_heat in (0.0, 800.0, 15e3):
        t1, q = thermal.cabin_step(t0, ta, h, c, g, fixed, True, 295.15, 0.5, 882.0, max_heat, 3000.0)
        assert c * (t1 - t0) == pytest.approx(h * (g * (ta - t1) + fixed + q), rel=1e-12, abs=1e-6)
        assert -3000.0 - 1e-9 <= q <= max_heat + 1e-9


def test_hvac_holds_the_edge_of_its_dead_band_with_the_holding_load():
    c, g, fixed = 74400.0, 150.0, 70.0
    for ta, edge, sign in ((266.15, 295.15 - 0.5, 1.0), (308.15, 295.15 + 0.5, -1.0)):
        t = ta
        for _ in range(3600):
            t, q = thermal.cabin_step(t, ta, 1.0, c, g, fixed, True, 295.15, 0.5, 882.0, 15e3, 15e3)
        assert t == pytest.approx(edge, abs=1e-9)
        assert q == pytest.approx(g * (edge - ta) - fixed, rel=1e-9)
        assert sign * q > 0.0


def test_hvac_within_its_dead_band_is_off():
    t1, q = thermal.cabin_step(295.3, 294.0, 1.0, 74400.0, 150.0, 0.0, True, 295.15, 0.5, 882.0, 1e4, 1e4)
    assert q == 0.0 and 294.65 < t1 < 295.65


def test_saturated_heater_gives_its_limit():
    t1, q = thermal.cabin_step(250.0, 250.0, 1.0, 74400.0, 150.0, 0.0, True, 295.15, 0.5, 882.0, 5000.0, 5000.0)
    assert q == 5000.0
    assert t1 == pytest.approx((74400.0 * 250.0 + 150.0 * 250.0 + 5000.0) / (74400.0 + 150.0), rel=1e-14)


def test_cabin_conductance_rises_linearly_with_speed():
    assert thermal.cabin_conductance_w_per_k(58.2, 2.47, 0.0) == 58.2
    assert thermal.cabin_conductance_w_per_k(58.2, 2.47, 20.0) == pytest.approx(58.2 + 49.4)
    assert thermal.cabin_conductance_w_per_k(58.2, 2.47, -20.0) == pytest.approx(58.2 + 49.4)  # reversing
    speeds = np.array([0.0, 10.0, 30.0])
    assert np.allclose(thermal.cabin_conductance_w_per_k(50.0, 3.0, speeds), [50.0, 80.0, 140.0])


def test_no_heating_where_the_fixed_heat_keeps_the_cabin_warm_enough():
    """Mild weather: G (T_low - T_amb) <= Q_fixed, so the cabin's steady state is at or above the
    band's low edge: a cold cabin is left to warm up by itself (the step is the floating one)."""
    c, g, fixed, ta = 74400.0, 60.0, 300.0, 290.15  # steady state 295.15 K, low edge 294.65 K
    for t0 in (285.0, 290.15, 294.0):
        held = thermal.cabin_step(t0, ta, 5.0, c, g, fixed, True, 295.15, 0.5, 882.0, 5e3, 5e3)
        free = thermal.cabin_step(t0, ta, 5.0, c, g, fixed, False, 295.15, 0.5, 882.0, 5e3, 5e3)
        assert held == free and held[1] == 0.0
    t = 285.0
    for _ in range(20000):
        t, q = thermal.cabin_step(t, ta, 5.0, c, g, fixed, True, 295.15, 0.5, 882.0, 5e3, 5e3)
        assert q == 0.0
    assert t == pytest.approx(ta + fixed / g, abs=1e-9)  # 295.15 K, within the band: no HVAC ever
    # a little colder, the holding load is positive and the heater holds the low edge with it
    ta = 289.15
    for _ in range(3000):
        t, q = thermal.cabin_step(t, ta, 5.0, c, g, fixed, True, 295.15, 0.5, 882.0, 5e3, 5e3)
    assert t == pytest.approx(294.65, abs=1e-9) and q == pytest.approx(g * (294.65 - ta) - fixed, rel=1e-9)


def test_no_cooling_of_a_warm_cabin_in_the_cold():
    """A cabin above the band in winter (stood in a garage) cools down by itself: no A/C."""
    c, g, fixed, ta = 74400.0, 60.0, 70.0, 270.15
    t1, q = thermal.cabin_step(300.0, ta, 5.0, c, g, fixed, True, 295.15, 0.5, 882.0, 5e3, 5e3)
    assert q == 0.0 and t1 == thermal.cabin_step(300.0, ta, 5.0, c, g, fixed, False, 0.0, 0.0, 0.0, 0.0, 0.0)[0]
    # in the heat the same cabin is cooled
    t1, q = thermal.cabin_step(300.0, 305.15, 5.0, c, g, fixed, True, 295.15, 0.5, 882.0, 5e3, 5e3)
    assert q < 0.0


def test_cold_road_factor():
    assert thermal.cold_road_factor(0.015, 293.15, 293.15) == 1.0
    assert thermal.cold_road_factor(0.015, 293.15, 303.15) == 1.0  # nothing gained above the reference
    assert thermal.cold_road_factor(0.015, 293.15, 273.15) == pytest.approx(1.3)
    assert thermal.cold_road_factor(0.0, 293.15, 253.15) == 1.0


def test_cop_curves_are_a_fraction_of_carnot_and_fall_with_the_lift():
    assert thermal.heating_cop(0.167, 295.15, 266.15) == pytest.approx(0.167 * 295.15 / 29.0)
    assert thermal.cooling_cop(0.167, 295.15, 308.15) == pytest.approx(0.167 * 295.15 / 13.0)
    assert thermal.heating_cop(0.167, 295.15, 293.15) == pytest.approx(0.167 * 295.15 / 5.0)  # lift at least 5 K
    cops = thermal.heating_cop_curve(np.array([253.15, 263.15, 273.15, 283.15]))
    assert np.all(np.diff(cops) > 0)
    cool = thermal.cooling_cop_curve(np.array([303.15, 313.15, 323.15]))
    assert np.all(np.diff(cool) < 0)
    # heat pump below its lowest ambient, or worse than the PTC heater: the PTC heater
    assert thermal.hvac_heating_cop(True, 0.95, 0.167, 263.15, 294.65, 258.15) == 0.95
    assert thermal.hvac_heating_cop(True, 0.95, 0.05, 233.15, 294.65, 240.15) == 0.95
    assert thermal.hvac_heating_cop(False, 0.95, 0.167, 263.15, 294.65, 280.15) == 0.95
    assert thermal.hvac_heating_cop(True, 0.95, 0.167, 263.15, 294.65, 280.15) == pytest.approx(0.167 * 294.65 / 14.5)


def test_pack_step_balances_and_relaxes():
    c, g, ta = 60e3, 20.0, 266.15
    t1 = thermal.pack_step(280.0, ta, 5.0, c, g, 400.0)
    assert c * (t1 - 280.0) == pytest.approx(5.0 * (400.0 - g * (t1 - ta)), abs=4 * 2.3e-16 * 280.0 * c)
    t = 280.0
    for _ in range(20000):
        t = thermal.pack_step(t, ta, 5.0, c, g, 400.0)
    assert t == pytest.approx(ta + 400.0 / g, rel=1e-10)


def test_arrhenius_resistance():
    assert thermal.resistance_factor(298.15, 1760.0, 298.15) == 1.0
    # FASTSim 3.1's Bolt pack: 1.65 times the loss at 0 degC of that at 23 degC
    assert thermal.resistance_factor(273.15, 1760.0, 296.15) == pytest.approx(1.65, abs=0.01)
    assert thermal.resistance_factor(313.15, 1760.0, 298.15) < 1.0


def test_charge_limit_against_temperature_and_soc():
    f = thermal.charge_limit_w
    assert f(50e3, 263.15, 0.5, 263.15, 283.15, 0.9) == 0.0
    assert f(50e3, 250.0, 0.5, 263.15, 283.15, 0.9) == 0.0
    assert f(50e3, 273.15, 0.5, 263.15, 283.15, 0.9) == pytest.approx(25e3)
    assert f(50e3, 300.0, 0.5, 263.15, 283.15, 0.9) == 50e3
    assert f(50e3, 300.0, 0.95, 263.15, 283.15, 0.9) == pytest.approx(25e3)
    assert f(50e3, 300.0, 1.0, 263.15, 283.15, 0.9) == 0.0
    assert f(50e3, 300.0, 0.99, 263.15, 283.15, 1.0) == 50e3  # no taper
    assert f(math.inf, 300.0, 0.5, 263.15, 283.15, 1.0) == math.inf


def test_warm_up_follows_the_distance():
    x, s = 0.0, 0.0
    for _ in range(2000):
        x = thermal.warm_up_step(x, 10.0, 8000.0)
        s += 10.0
    assert x == pytest.approx(1.0 - math.exp(-s / 8000.0), abs=2e-3)
    assert thermal.warm_up_step(1.0, 50.0, 8000.0) == 1.0


def test_cold_car_factors_are_one_for_the_warm_car_at_its_reference():
    assert thermal.rolling_resistance_factor(0.008, 293.15, 293.15, 15.0, 1.0) == 1.0
    assert thermal.drivetrain_loss_factor(0.5, 0.027, 293.15, 293.15, 40.0, 1.0) == 1.0
    # ISO 28580: 0.8 % per kelvin; a cold tyre adds its whole rise
    assert thermal.rolling_resistance_factor(0.008, 293.15, 266.15, 15.0, 1.0) == pytest.approx(1.0 + 0.008 * 27.0)
    assert thermal.rolling_resistance_factor(0.008, 293.15, 266.15, 15.0, 0.0) == pytest.approx(1.0 + 0.008 * 42.0)
    assert thermal.drivetrain_loss_factor(0.5, 0.027, 293.15, 266.15, 40.0, 0.0) == pytest.approx(
        1.0 + 0.5 * (math.exp(0.027 * 67.0) - 1.0))


def test_air_density_at_another_temperature():
    assert thermal.air_density_at_kg_per_m3(1.225 * 288.15, 266.15) == pytest.approx(1.225 * 288.15 / 266.15)


# -- the chain with thermal state ------------------------------------------------------------------

@pytest.mark.parametrize("preset", ["bmw_i3_60ah_2014", "chevrolet_bolt_2017", "tesla_model_3_rwd_2022"])
@pytest.mark.parametrize("ambient_c", [-20.0, -7.0, 22.0, 35.0])
def test_ledger_and_heat_balances_close_with_thermal_state(preset, ambient_c):
    vehicle = thermal_vehicle(preset, **{"hvac.heater": "heat_pump"})
    cycle = load_cycle("udds").with_ambient_temperature(ambient_c)
    run = simulate(vehicle, cycle, on_limit="continue")
    s = run.summary
    assert abs(s["energy_balance_residual_j"]) <= 1e-12 * run.ledger.throughput_j
    p = pack.pack_variants([vehicle]).params[0]
    n = pack.COLUMN_NUMBERS
    # to rounding: the temperature state is rounded to its last bit once per thermal step
    steps = cycle.duration_s / engine.THERMAL_STEP_S + 1
    # cabin: stored heat change = heat in (HVAC, sun and occupants, pack) - heat out (to ambient)
    stored = p[n["CAB_C"]] * (s["cabin_temperature_end_k"] - s["cabin_temperature_start_k"])
    heat_in = s["cabin_heat_from_hvac_j"] + s["cabin_heat_from_loads_j"] + s["cabin_heat_from_pack_j"]
    assert stored == pytest.approx(heat_in - s["cabin_heat_to_ambient_j"], abs=8e-16 * p[n["CAB_C"]] * 330.0 * steps)
    # pack: stored = internal loss + heater - to ambient - to the cabin
    stored = p[n["PK_C"]] * (s["pack_temperature_end_k"] - s["pack_temperature_start_k"])
    heat_in = s["pack_heat_from_losses_j"] + s["pack_heat_from_heater_j"]
    heat_out = s["pack_heat_to_ambient_j"] + s["cabin_heat_from_pack_j"]
    assert stored == pytest.approx(heat_in - heat_out, abs=8e-16 * p[n["PK_C"]] * 330.0 * steps)
    assert abs(stored - (heat_in - heat_out)) < 1e-10 * (heat_in + abs(heat_out))
    # the pack's heat from its losses is the ledger's internal loss; its heater the ledger line
    assert s["pack_heat_from_losses_j"] == pytest.approx(run.ledger["battery_internal_loss_j"], rel=1e-12)
    assert s["pack_heat_from_heater_j"] == pytest.approx(run.ledger["pack_heater_energy_j"], rel=1e-12)
    # HVAC power in the time series integrates to its ledger line
    ts = run.timeseries
    assert np.sum(ts["hvac_power_w"].to_numpy()[1:] * np.diff(ts["time_s"].to_numpy())) == pytest.approx(
        run.ledger["hvac_energy_j"], rel=1e-12, abs=1e-6)


def test_heat_balances_close_on_a_run_stopped_within_a_thermal_step():
    vehicle = thermal_vehicle()
    cycle = load_cycle("udds").with_ambient_temperature(-7.0)
    run = simulate(vehicle, cycle, stop_at_soc=vehicle.battery.soc_max - 0.0123)
    s = run.summary
    p = pack.pack_variants([vehicle]).params[0]
    stored = p[pack.COLUMN_NUMBERS["CAB_C"]] * (s["cabin_temperature_end_k"] - s["cabin_temperature_start_k"])
    assert stored == pytest.approx(s["cabin_heat_from_hvac_j"] + s["cabin_heat_from_loads_j"] + s["cabin_heat_from_pack_j"]
                                   - s["cabin_heat_to_ambient_j"], rel=1e-10, abs=1e-3)
    assert s["hvac_energy_j"] == pytest.approx(np.sum(run.timeseries["hvac_power_w"].to_numpy()[1:]
                                                      * np.diff(run.timeseries["time_s"].to_numpy())), rel=1e-12)


def test_thermal_step_length_hardly_changes_the_energies():
    vehicle = thermal_vehicle()
    cycle = load_cycle("udds").with_ambient_temperature(-7.0)
    fine = summary_row(vehicle, cycle, thermal_step_s=0.0)
    coarse = summary_row(vehicle, cycle)
    for key in ("battery_terminal_energy_j", "hvac_energy_j", "pack_heater_energy_j"):
        assert coarse[key] == pytest.approx(fine[key], rel=2e-3), key
    assert coarse["cabin_temperature_end_k"] == pytest.approx(fine["cabin_temperature_end_k"], abs=0.01)


def _standstill(hours: float, ambient_c: float) -> DriveCycle:
    t = np.arange(0.0, hours * 3600.0 + 1.0, 1.0)
    return DriveCycle("standstill", t, np.zeros(t.size), ambient_temperature_c=ambient_c)


def test_standing_car_draws_the_cabins_holding_load():
    """Analytic: at standstill the HVAC holds the cabin at set point - dead band with electrical
    power G (T_cab - T_amb) - Q_occupants (PTC heater of efficiency 1) once warm."""
    vehicle = load_vehicle("bmw_i3_60ah_2014").replace(**{"cabin.conductance_w_per_k": 120.0,
                                                          "cabin.ventilation_kg_per_s": 0.01, "hvac.heater": "ptc"})
    run = simulate(vehicle, _standstill(2.0, -7.0))
    ts = run.timeseries
    g = 120.0 + 0.01 * thermal.SPECIFIC_HEAT_AIR_J_PER_KG_K
    edge = 295.15 - 0.5
    assert ts["cabin_temperature_k"].iloc[-1] == pytest.approx(edge, abs=1e-9)
    assert ts["hvac_power_w"].iloc[-1] == pytest.approx(g * (edge - (C0 - 7.0)) - 70.0, rel=1e-9)
    # the first minutes at the heater's limit (5 kW electrical)
    assert ts["hvac_power_w"].iloc[1] == pytest.approx(5000.0)


def _steady(speed_m_per_s: float, hours: float, ambient_c: float) -> DriveCycle:
    t = np.arange(0.0, hours * 3600.0 + 1.0, 1.0)
    return DriveCycle("steady", t, np.minimum(t * 1.0, speed_m_per_s), ambient_temperature_c=ambient_c)


def test_cabin_holding_load_grows_with_speed():
    """Analytic: at a constant speed v the HVAC holds the cabin at the low edge with electrical
    power (G_0 + G_v v) (T_edge - T_amb) - Q_occupants - Q_pack (PTC heater of efficiency 1)."""
    vehicle = load_vehicle("bmw_i3_60ah_2014").replace(**{
        "cabin.conductance_w_per_k": 40.0, "cabin.conductance_speed_w_per_k_per_m_per_s": 3.0, "hvac.heater": "ptc"})
    edge = 295.15 - 0.5
    for v in (6.0, 15.0):
        ts = simulate(vehicle, _steady(v, 1.0, -7.0), on_limit="continue").timeseries
        expected = (40.0 + 3.0 * v) * (edge - (C0 - 7.0)) - 70.0 - ts["pack_to_cabin_heat_w"].iloc[-1]
        assert ts["hvac_power_w"].iloc[-1] == pytest.approx(expected, rel=1e-9)


def test_cold_road_multiplies_the_rolling_resistance():
    """Analytic: at 20 K below the reference a cold-road coefficient K_w multiplies the rolling
    power by 1 + 20 K_w (on top of the tyre's own factor); at the reference it does nothing."""
    base = load_vehicle("bmw_i3_60ah_2014").replace(**{"warm_up.tyre_warm_rise_k": 0.0})
    cold = base.replace(**{"warm_up.cold_road_coefficient_per_k": 0.015})
    for ambient_c, factor in ((0.0, 1.3), (20.0, 1.0), (30.0, 1.0)):
        cycle = _steady(15.0, 0.2, ambient_c)
        a = simulate(base, cycle, on_limit="continue").summary["rolling_energy_j"]
        b = simulate(cold, cycle, on_limit="continue").summary["rolling_energy_j"]
        assert b / a == pytest.approx(factor, rel=1e-12)


def test_ac_draws_the_heat_over_its_cop():
    vehicle = load_vehicle("bmw_i3_60ah_2014").replace(**{"cabin.solar_load_w": 400.0, "hvac.ac_carnot_fraction": 0.2})
    run = simulate(vehicle, _standstill(2.0, 35.0))
    ts = run.timeseries
    edge = 295.15 + 0.5
    heat = vehicle.cabin.conductance_w_per_k * ((C0 + 35.0) - edge) + 400.0 + 70.0
    cop = 0.2 * edge / ((C0 + 35.0) - edge)
    assert ts["hvac_heat_w"].iloc[-1] == pytest.approx(-heat, rel=1e-9)
    assert ts["hvac_power_w"].iloc[-1] == pytest.approx(heat / cop, rel=1e-9)


def test_a_heat_pump_uses_less_than_a_ptc_heater_until_it_is_too_cold():
    def hvac(heater, ambient_c):
        v = load_vehicle("bmw_i3_60ah_2014").replace(**{"cabin.occupant_load_w": 70.0, "hvac.heater": heater})
        return simulate(v, load_cycle("udds").with_ambient_temperature(ambient_c)).ledger["hvac_energy_j"]

    assert hvac("heat_pump", 0.0) < 0.8 * hvac("ptc", 0.0)
    assert hvac("heat_pump", -15.0) == pytest.approx(hvac("ptc", -15.0), rel=1e-12)  # below -10 degC: PTC


def test_preconditioned_cabin_needs_less_heating():
    cycle = load_cycle("udds").with_ambient_temperature(-7.0)
    cold = simulate(thermal_vehicle(), cycle)
    warm = simulate(thermal_vehicle(**{"cabin.start": "set_point"}), cycle)
    assert warm.timeseries["cabin_temperature_k"].iloc[0] == 295.15
    # it saves most of the heat that warms the cabin from ambient (a cold cabin loses less meanwhile)
    saved = cold.ledger["hvac_energy_j"] - warm.ledger["hvac_energy_j"]
    assert 0.5 * 74400.0 * 29.0 < saved < 74400.0 * 29.0


def test_cold_pack_has_more_resistance_and_recuperates_less():
    vehicle = load_vehicle("bmw_i3_60ah_2014").replace(**{"pack_thermal.heater_max_power_w": 0.0})
    cycle = load_cycle("udds")
    warm = simulate(vehicle, cycle.with_ambient_temperature(25.0))
    cold = simulate(vehicle, cycle.with_ambient_temperature(-8.0))
    assert cold.summary["regen_energy_j"] < 0.8 * warm.summary["regen_energy_j"]
    assert cold.ledger["friction_brake_energy_j"] > warm.ledger["friction_brake_energy_j"]
    ratio = cold.timeseries["battery_resistance_ohm"].iloc[1] / vehicle.battery.internal_resistance_ohm
    assert ratio == pytest.approx(thermal.resistance_factor(C0 - 8.0, 1760.0, 298.15), rel=1e-12)
    limit = cold.timeseries["battery_charge_limit_w"].to_numpy()[1:]
    assert np.all(-cold.timeseries["battery_power_w"].to_numpy()[1:] <= limit * (1 + 1e-9) + 1e-6)


def test_pack_heater_holds_its_target():
    vehicle = load_vehicle("bmw_i3_60ah_2014").replace(**{"pack_thermal.heater_max_power_w": 3000.0})
    run = simulate(vehicle, _standstill(3.0, -15.0))
    assert run.timeseries["pack_temperature_k"].iloc[-1] == pytest.approx(280.15, abs=1e-3)
    assert run.ledger["pack_heater_energy_j"] > 0.0


def test_cold_car_rolls_and_drives_with_more_loss_then_warms():
    vehicle = load_vehicle("bmw_i3_60ah_2014").replace(**{"warm_up.tyre_warm_rise_k": 15.0})
    cycle = load_cycle("hwfet")
    cold = simulate(vehicle, cycle.with_ambient_temperature(-7.0))
    ref = simulate(vehicle, cycle.with_ambient_temperature(20.0))
    assert cold.ledger["rolling_energy_j"] > ref.ledger["rolling_energy_j"]
    assert cold.ledger["transmission_loss_j"] > ref.ledger["transmission_loss_j"]
    f = cold.timeseries["rolling_resistance_factor"].to_numpy()
    assert f[1] == pytest.approx(1.0 + 0.008 * (20.0 + 7.0 + 15.0), rel=1e-12) and np.all(np.diff(f[1:]) <= 1e-15)


def test_air_density_follows_the_cycles_ambient_temperature():
    """A vehicle without thermal tables: drag at -7 degC is 288.15 / 266.15 that at 15 degC."""
    vehicle = load_vehicle("chevrolet_bolt_2017")
    cycle = load_cycle("hwfet")
    base = simulate(vehicle, cycle)
    cold = simulate(vehicle, cycle.with_ambient_temperature(-7.0))
    same = simulate(vehicle, cycle.with_ambient_temperature(15.0))
    assert cold.ledger["aero_energy_j"] == pytest.approx(base.ledger["aero_energy_j"] * 288.15 / 266.15, rel=1e-12)
    assert same.ledger["aero_energy_j"] == pytest.approx(base.ledger["aero_energy_j"], rel=1e-12)
    assert cold.ledger["hvac_energy_j"] == 0.0 and "cabin_temperature_k" not in cold.timeseries
    # a density given in the file is held
    fixed = vehicle.replace(**{"ambient.air_density_kg_per_m3": 1.2})
    assert simulate(fixed, cycle.with_ambient_temperature(-7.0)).ledger["aero_energy_j"] == pytest.approx(
        simulate(fixed, cycle).ledger["aero_energy_j"], rel=1e-14)


def test_vehicle_temperature_is_the_ambient_without_a_cycle_column():
    vehicle = thermal_vehicle(**{"ambient.temperature_k": C0 - 7.0})
    cycle = load_cycle("udds")
    a = simulate(vehicle, cycle)
    b = simulate(thermal_vehicle(), cycle.with_ambient_temperature(-7.0))
    # the same to the density: 101325 Pa / (R 266.15 K) against the default 1.225 kg/m^3 taken at
    # 288.15 K (which differs from 101325 Pa / (R 288.15 K) by 3.5e-5)
    for key in ("hvac_energy_j", "pack_heater_energy_j", "battery_terminal_energy_j"):
        assert a.ledger[key] == pytest.approx(b.ledger[key], rel=1e-5), key
    assert a.ledger["aero_energy_j"] == pytest.approx(b.ledger["aero_energy_j"], rel=4e-5)


def test_thermal_tables_with_no_effect_give_the_vehicles_own_result():
    vehicle = load_vehicle("tesla_model_3_rwd_2022")
    cycle = load_cycle("wltc_class3b")
    off = simulate(vehicle, cycle)
    quiet = vehicle.replace(**{"warm_up.rolling_resistance_temperature_coefficient_per_k": 0.0,
                               "warm_up.drivetrain_viscous_share": 0.0, "cabin.occupant_load_w": 0.0})
    on = simulate(quiet, cycle)
    for entry in off.ledger.entries:
        assert on.ledger[entry.key] == pytest.approx(entry.energy_j, rel=1e-12, abs=1e-6), entry.key


@pytest.mark.parametrize("variations", [
    {"ambient.temperature_k": np.array([253.15, 266.15, 295.15, 308.15])},
    {"hvac.heater": np.array([0.0, 1.0, 1.0, 0.0]), "ambient.temperature_k": 268.15},
    {"hvac.heater": ["ptc", "heat_pump", "ptc", "heat_pump"], "hvac.set_point_k": np.array([293.15, 295.15, 297.15, 291.15])},
    {"cabin.conductance_w_per_k": np.array([80.0, 120.0, 150.0, 300.0]),
     "pack_thermal.heat_capacity_j_per_k": np.array([5e4, 1e5, 2e5, 4e5]),
     "pack_thermal.conductance_w_per_k": np.array([5.0, 20.0, 40.0, 80.0])},
    {"hvac.heat_pump_carnot_fraction": np.array([0.1, 0.15, 0.2, 0.3]), "hvac.heater": "heat_pump",
     "ambient.temperature_k": 270.0},
])
def test_batch_rows_equal_single_runs_for_thermal_variables(variations):
    base = thermal_vehicle()
    cycle = load_cycle("udds")
    batch = simulate_batch(base, cycle, variations, series_for=(2,))
    for i, row in batch.table.iterrows():
        changes = {k: pack.file_value(k, float(pack.choice_codes(k, v, 4)[i]) if k in pack.VARIABLE_CHOICES
                                      else float(np.broadcast_to(v, 4)[i])) for k, v in variations.items()}
        single = simulate(base.replace(**changes), cycle, on_limit="continue")
        for key in ("battery_terminal_energy_j", "hvac_energy_j", "pack_heater_energy_j"):
            assert row[key] == pytest.approx(single.summary[key], rel=1e-13, abs=1e-9), (i, key)
    full = batch.results[(2, cycle.name)]
    assert "cabin_temperature_k" in full.timeseries


def test_batch_rows_equal_single_runs_to_the_last_bit_with_every_thermal_model_on():
    """Every number of a batch row is the single run's, bit for bit, the energy balance's residual
    too (the batch summed the ledger's uses in another order, so with HVAC and pack heater energy
    the residual differed in its last bits)."""
    base = thermal_vehicle(**{"cabin.solar_load_w": 200.0})
    cycle = load_cycle("udds")
    variations = {"ambient.temperature_k": np.array([253.15, 263.15, 270.0, 303.15]),
                  "hvac.heater": ["ptc", "heat_pump", "heat_pump", "ptc"],
                  "hvac.set_point_k": np.array([291.15, 293.15, 295.15, 297.15]),
                  "hvac.heat_pump_carnot_fraction": np.array([0.1, 0.15, 0.2, 0.25]),
                  "hvac.ac_carnot_fraction": np.array([0.05, 0.1, 0.15, 0.2]),
                  "cabin.conductance_w_per_k": np.array([30.0, 60.0, 90.0, 120.0]),
                  "pack_thermal.conductance_w_per_k": np.array([1.0, 5.0, 20.0, 0.0]),
                  "pack_thermal.heat_capacity_j_per_k": np.array([2e4, 5e4, 1e5, 4e5]),
                  "hvac.max_power_w": np.array([1000.0, 2000.0, 3000.0, 4000.0])}
    batch = simulate_batch(base, cycle, variations)
    for i, row in batch.table.iterrows():
        changes = {k: pack.file_value(k, float(pack.choice_codes(k, v, 4)[i]) if k in pack.VARIABLE_CHOICES
                                      else float(np.broadcast_to(v, 4)[i])) for k, v in variations.items()}
        single = simulate(base.replace(**changes), cycle, on_limit="continue").summary
        assert single["hvac_energy_j"] > 0.0 and single["pack_heater_energy_j"] > 0.0 or i == 3
        for key, value in single.items():
            if key in row.index and isinstance(value, float):
                assert row[key] == value or (math.isnan(row[key]) and math.isnan(value)), (i, key, row[key], value)


def test_compiled_thermal_kernel_equals_its_python_source():
    import json
    import os
    import subprocess
    import sys

    code = ("import json, tractive; v = tractive.load_vehicle('bmw_i3_60ah_2014').replace(**{'cabin.solar_load_w': 0.0, 'hvac.heater': 'heat_pump', "
            "'pack_thermal.heater_max_power_w': 2000.0, 'warm_up.tyre_warm_rise_k': 15.0}); "
            "c = tractive.load_cycle('wltc_class3b:low').with_ambient_temperature(-7.0); r = tractive.simulate(v, c); "
            "print(json.dumps({e.key: e.energy_j for e in r.ledger.entries}))")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    python_ledger = json.loads(out)
    vehicle = load_vehicle("bmw_i3_60ah_2014").replace(**{"cabin.solar_load_w": 0.0, "hvac.heater": "heat_pump",
                                                          "pack_thermal.heater_max_power_w": 2000.0,
                                                          "warm_up.tyre_warm_rise_k": 15.0})
    run = simulate(vehicle, load_cycle("wltc_class3b:low").with_ambient_temperature(-7.0))
    for entry in run.ledger.entries:
        assert entry.energy_j == pytest.approx(python_ledger[entry.key], rel=1e-13, abs=1e-9), entry.key


# -- bad input -------------------------------------------------------------------------------------

BASE_TOML = load_vehicle("bmw_i3_60ah_2014").to_toml()


@pytest.mark.parametrize("extra, message", [
    ('[cabin]\n[hvac]\nheater = "gas"\n', "hvac.heater = 'gas' is not known"),
    ('[cabin]\n[hvac]\nset_point_k = 400\n', "hvac.set_point_k"),
    ('[cabin]\n[hvac]\nset_point_k = nan\n', "hvac.set_point_k"),
    ('[hvac]\n', "[hvac] needs a [cabin] table"),
    ('[cabin]\nstart = "set_point"\n', "needs an [hvac] table"),
    ('[cabin]\nstart = "hot"\n', "cabin.start"),
    ('[cabin]\nheat_capacity_j_per_k = -5\n', "cabin.heat_capacity_j_per_k"),
    ('[cabin]\ninitial_temperature_k = 290\nstart = "set_point"\n[hvac]\n', "cabin.initial_temperature_k"),
    # an offset from the ambient that a preconditioned start would have ignored
    ('[cabin]\nstart = "set_point"\ninitial_offset_k = 10\n[hvac]\n',
     "cabin.initial_offset_k = 10 K is the start above the ambient of cabin.start = 'ambient'"),
    ('[pack_thermal]\ncharge_zero_temperature_k = 290\ncharge_full_temperature_k = 280\n', "must be below"),
    ('[pack_thermal]\ninitial_temperature_k = 10\n', "pack_thermal.initial_temperature_k"),
    ('[warm_up]\nwarm_up_distance_m = 0\n', "warm_up.warm_up_distance_m"),
    ('[warm_up]\ncold_road_coefficient_per_k = -0.01\n', "warm_up.cold_road_coefficient_per_k"),
    ('[cabin]\nconductance_speed_w_per_k_per_m_per_s = -2\n', "cabin.conductance_speed_w_per_k_per_m_per_s"),
    ('[cabin]\nconductance_speed_w_per_k_per_m_per_s = nan\n', "cabin.conductance_speed_w_per_k_per_m_per_s"),
    ('[cabin]\nsolar_lod_w = 5\n', "did you mean 'solar_load_w'"),
    # a heat pump that never works: its lowest ambient at or above the temperature it heats the cabin to
    ('[cabin]\n[hvac]\nheater = "heat_pump"\nheat_pump_min_ambient_k = 300\n',
     "hvac.heat_pump_min_ambient_k = 300 K must be below hvac.set_point_k - hvac.deadband_k = 294.65 K"),
    ('[cabin]\n[hvac]\nheater = "heat_pump"\nheat_pump_min_ambient_k = 294.65\n', "must be below"),
])
def test_bad_thermal_tables_are_refused(extra, message):
    text = BASE_TOML.replace("[ambient]", extra + "\n[ambient]")
    with pytest.raises(InvalidInputError, match=None) as info:
        read_vehicle_toml(text, is_text=True)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("variations, message", [
    ({"cabin.conductance_w_per_k": [100.0, 200.0]}, "[cabin] table"),
    ({"ambient.temperature_k": [100.0, 290.0]}, "ambient.temperature_k = 100"),
    ({"ambient.temperature_k": [np.nan, 290.0]}, "ambient.temperature_k = nan"),
])
def test_bad_thermal_variations_are_refused(variations, message):
    with pytest.raises(InvalidInputError) as info:
        pack.validate_variations(load_vehicle("chevrolet_bolt_2017"), variations, 2)
    assert message in str(info.value)


@pytest.mark.parametrize("values, message", [
    ([0.0, 2.0], "hvac.heater = 2.0 (variant 1) is not known"),
    (["ptc", "gas"], "hvac.heater = 'gas' (variant 1) is not known"),
    ([0.0, 0.5], "hvac.heater = 0.5"),
])
def test_bad_heater_variations_are_refused(values, message):
    with pytest.raises(InvalidInputError) as info:
        pack.validate_variations(thermal_vehicle(), {"hvac.heater": values}, 2)
    assert message in str(info.value)


@pytest.mark.parametrize("variations, message", [
    ({"hvac.heat_pump_min_ambient_k": [263.15, 296.0]}, "hvac.heat_pump_min_ambient_k = 296 K (variant 1) must be below"),
    ({"hvac.set_point_k": [295.15, 290.0], "hvac.heat_pump_min_ambient_k": 290.0}, "(variant 1) must be below"),
    ({"hvac.deadband_k": [0.5, 8.0], "hvac.heat_pump_min_ambient_k": 290.0}, "(variant 1) must be below"),
    ({"hvac.heater": ["ptc", "heat_pump"], "hvac.heat_pump_min_ambient_k": 300.0}, "(variant 1) must be below"),
])
def test_a_heat_pump_that_never_works_is_refused_in_a_batch(variations, message):
    base = thermal_vehicle(**{"hvac.heater": "heat_pump"})
    with pytest.raises(InvalidInputError) as info:
        pack.validate_variations(base, variations, 2)
    assert message in str(info.value)
    # a PTC heater does not use the heat pump's lowest ambient
    pack.validate_variations(thermal_vehicle(), {"hvac.heat_pump_min_ambient_k": [263.15, 300.0]}, 2)


@pytest.mark.parametrize("changes, key, message", [
    ({"cabin.start": "set_point"}, "cabin.initial_offset_k", "cabin.start = 'set_point'"),
    ({"cabin.initial_temperature_k": 280.0}, "cabin.initial_offset_k", "cabin.initial_temperature_k = 280 K"),
    ({"pack_thermal.initial_temperature_k": 280.0}, "pack_thermal.initial_offset_k",
     "pack_thermal.initial_temperature_k = 280 K"),
])
def test_a_start_offset_varied_where_the_start_temperature_is_fixed_is_refused(changes, key, message):
    """The variation had no effect at all (every variant started at the fixed temperature)."""
    with pytest.raises(InvalidInputError) as info:
        pack.validate_variations(thermal_vehicle(**changes), {key: [0.0, 10.0]}, 2)
    assert f"{key} can be varied only for a base vehicle" in str(info.value) and message in str(info.value)
    pack.validate_variations(thermal_vehicle(), {key: [0.0, 10.0]}, 2)


def test_charge_temperatures_varied_across_each_other_are_refused():
    with pytest.raises(InvalidInputError, match="must be below"):
        pack.validate_variations(thermal_vehicle(), {"pack_thermal.charge_zero_temperature_k": [270.0, 290.0]}, 2)


@pytest.mark.parametrize("tables", [("cabin",), ("cabin", "hvac"), ("pack_thermal",), ("warm_up",)])
def test_a_vehicle_with_some_thermal_tables_writes_its_results(tables, tmp_path):
    """The temperature of a model the vehicle lacks is None in the summary and an empty column in
    the file (it was NaN, and --json and --out refused the run)."""
    import json

    import pandas as pd

    from tractive.output.load import read_result

    car = load_vehicle("chevrolet_bolt_2017").replace(**{t: {} for t in tables})
    cycle = load_cycle("udds").with_ambient_temperature(-7.0)
    run = simulate(car, cycle)
    s = run.summary
    for model, key in (("cabin", "cabin_temperature_start_k"), ("pack_thermal", "pack_temperature_start_k")):
        if model in tables:
            assert s[key] is not None and math.isfinite(s[key])
        else:
            assert s[key] is None and s[key.replace("_start_", "_end_")] is None
    json.dumps(s, allow_nan=False)
    run.save(tmp_path / "run", figures=False)
    back = read_result(tmp_path / "run")
    series = pd.read_csv(tmp_path / "run" / "timeseries.csv")
    for model, column in (("cabin", "cabin_temperature_k"), ("pack_thermal", "pack_temperature_k")):
        assert series[column].isna().all() == (model not in tables)
    assert back.summary == json.loads((tmp_path / "run" / "summary.json").read_text())
    assert back.summary["battery_terminal_energy_j"] == pytest.approx(s["battery_terminal_energy_j"], rel=1e-12)
