"""Multi-speed transmissions: the gear the chain takes, against closed forms, the ledger and the rules."""

import numpy as np
import pytest

from tractive.chain.batch import simulate_batch
from tractive.chain.kernel import PARALLEL_MIN_VARIANTS
from tractive.chain.simulate import simulate
from tractive.cycles import DriveCycle, list_cycles, load_cycle
from tractive.errors import InvalidInputError
from tractive.vehicle.params import read_vehicle_toml, vehicle_from_dict
from tractive.vehicle.presets import load_vehicle

BOLT = load_vehicle("chevrolet_bolt_2017")
TWO_SPEED = {"gear_ratios": [12.0, 7.0], "gear_efficiencies": [0.96, 0.98]}
THRESHOLDS = {**TWO_SPEED, "shift_rule": "speed_thresholds", "upshift_speeds_m_per_s": [15.0],
              "downshift_speeds_m_per_s": [10.0]}

# A car without drag, on the flat, with a loss-model motor (copper k_c T^2 and iron k_i omega losses)
# behind an ideal converter and a constant-EMF pack: in gear g at mean speed v with the wheel force F,
# omega = G v / r, T = F r / (G eta), and the electrical power is F v / eta + k_c T^2 + k_i omega.
K_C, K_I = 0.2, 0.1
R_WHEEL, MASS, CR, GRAV = 0.3, 1500.0, 0.01, 9.81


def _loss_car(transmission: dict) -> dict:
    return {
        "name": "loss-model car",
        "body": {"mass_kg": MASS, "wheel_radius_m": R_WHEEL, "drag_coefficient": 0.0, "frontal_area_m2": 2.0,
                 "rolling_resistance_coefficient": CR},
        "transmission": transmission,
        "motor": {"type": "loss_model", "max_power_w": 300e3, "max_torque_n_m": 2000.0, "max_speed_rad_per_s": 3000.0,
                  "copper_loss_w_per_n2_m2": K_C, "iron_loss_w_per_rad_per_s": K_I},
        "regen": {"max_fraction": 0.9, "fade_speed_m_per_s": 2.0},
        "battery": {"capacity_ah": 200.0, "soc_min": 0.05, "soc_max": 0.95, "emf_v": 400.0,
                    "internal_resistance_ohm": 0.05},
        "auxiliary": {"power_w": 0.0},
        "ambient": {"gravity_m_per_s2": GRAV},
    }


def _ramp(accel: float, seconds: int) -> DriveCycle:
    t = np.arange(seconds + 1, dtype=float)
    return DriveCycle(name="ramp", time_s=t, speed_m_per_s=accel * t)


def _speeds(points, h=1.0) -> DriveCycle:
    """A cycle through the given speeds, linearly, one sample every ``h`` seconds (0.5 m/s per sample)."""
    v = [points[0]]
    for a, b in zip(points[:-1], points[1:]):
        n = max(int(round(abs(b - a) / 0.5)), 1)
        v.extend(np.linspace(a, b, n + 1)[1:])
    v = np.array(v)
    return DriveCycle(name="speeds", time_s=np.arange(v.size) * h, speed_m_per_s=v)


# -- the rules --------------------------------------------------------------------------------------

def test_a_one_gear_list_is_the_fixed_reduction_bit_for_bit():
    listed = BOLT.replace(transmission={"gear_ratios": [9.0], "gear_efficiencies": [0.98]})
    for name in ("wltc_class3b", "us06"):
        a = simulate(BOLT, load_cycle(name), on_limit="continue")
        b = simulate(listed, load_cycle(name), on_limit="continue")
        assert a.timeseries.equals(b.timeseries)
        assert [e.energy_j for e in a.ledger.entries] == [e.energy_j for e in b.ledger.entries]
        assert (a.timeseries["gear"] == 1).all()


def test_best_efficiency_shifts_where_the_battery_powers_of_the_two_gears_cross():
    g1, g2, e1, e2 = 12.0, 7.0, 0.97, 0.98
    car = vehicle_from_dict(_loss_car({"gear_ratios": [g1, g2], "gear_efficiencies": [e1, e2]}))
    accel = 0.2
    force = MASS * accel + CR * MASS * GRAV  # constant: no drag, no wheel inertia
    # P1(v) = P2(v): F v (1/e1 - 1/e2) + k_i v (G1 - G2) / r = k_c F^2 r^2 (1/(G2 e2)^2 - 1/(G1 e1)^2)
    crossing = (K_C * force ** 2 * R_WHEEL ** 2 * (1 / (g2 * e2) ** 2 - 1 / (g1 * e1) ** 2)
                / (force * (1 / e1 - 1 / e2) + K_I * (g1 - g2) / R_WHEEL))
    assert 3.0 < crossing < 20.0  # inside the ramp, well away from its ends
    run = simulate(car, _ramp(accel, 120))
    ts = run.timeseries.iloc[1:]
    v_mean = ts["time_s"].to_numpy() * accel - 0.5 * accel
    assert np.min(np.abs(v_mean - crossing)) > 1e-3  # no step sits on the crossing
    expected = np.where(v_mean < crossing, 1, 2)
    np.testing.assert_array_equal(ts["gear"].to_numpy(), expected)
    # and the chain's electrical power in the chosen gear is the closed form, the cheaper of the two
    def p_elec(g, e, v):
        return force * v / e + K_C * (force * R_WHEEL / (g * e)) ** 2 + K_I * g * v / R_WHEEL
    best = np.minimum(p_elec(g1, e1, v_mean), p_elec(g2, e2, v_mean))
    np.testing.assert_allclose(ts["motor_electrical_power_w"], best, rtol=1e-12)


def test_best_efficiency_keeps_clear_of_the_motors_top_speed():
    # gear 1 alone would need more than the motor's top speed on the motorway cycle
    low = BOLT.replace(**{"transmission.gear_ratio": 14.0})
    assert simulate(low, load_cycle("artemis_motorway_130"), on_limit="continue").summary["trace_miss_s"] > 0
    box = BOLT.replace(transmission={"gear_ratios": [14.0, 9.0], "gear_efficiencies": [0.98, 0.98]})
    run = simulate(box, load_cycle("artemis_motorway_130"))
    ts = run.timeseries
    top = BOLT.motor.max_speed_rad_per_s * BOLT.body.wheel_radius_m / 14.0
    v = ts["speed_m_per_s"].to_numpy()
    fast = 0.5 * (v[:-1] + v[1:]) > top  # the motor speed is that of the step's mean speed
    assert fast.any() and (ts["gear"].iloc[1:][fast] == 2).all()
    assert (ts["motor_speed_rad_per_s"] <= BOLT.motor.max_speed_rad_per_s).all()


def test_speed_thresholds_hold_the_gear_in_the_band():
    car = BOLT.replace(transmission=THRESHOLDS)
    # up through the band, back into it, out below it, back into it, out above it
    run = simulate(car, _speeds([0.0, 20.0, 12.0, 14.0, 8.0, 14.0, 16.0]))
    ts = run.timeseries.iloc[1:]
    v = ts["speed_m_per_s"].to_numpy()
    v_mean = 0.5 * (np.concatenate([[0.0], v[:-1]]) + v)
    gear = ts["gear"].to_numpy()
    assert (gear[v_mean > 15.0] == 2).all() and (gear[v_mean < 10.0] == 1).all()
    band = (v_mean > 10.0) & (v_mean < 15.0)
    first_up = int(np.argmax(v_mean > 15.0))
    first_down = first_up + int(np.argmax(v_mean[first_up:] < 10.0))
    # before the first upshift the band is in gear 1, between the upshift and the downshift in gear 2,
    # after the downshift in gear 1 again until the speed is above 15 m/s
    assert (gear[:first_up][band[:first_up]] == 1).all()
    assert (gear[first_up:first_down][band[first_up:first_down]] == 2).all()
    second_up = first_down + int(np.argmax(v_mean[first_down:] > 15.0))
    assert (gear[first_down:second_up][band[first_down:second_up]] == 1).all()
    assert band[first_up:first_down].sum() > 5 and band[first_down:second_up].sum() > 5  # the band is visited
    # three shifts in all: up, down, up (the ramp down from 20 to 12 m/s stays in gear 2)
    assert np.count_nonzero(np.diff(gear)) == 3


def test_speed_thresholds_shift_several_gears_in_one_step():
    box = {"gear_ratios": [14.0, 10.0, 7.0], "gear_efficiencies": [0.97, 0.975, 0.98], "shift_rule": "speed_thresholds",
           "upshift_speeds_m_per_s": [8.0, 16.0], "downshift_speeds_m_per_s": [5.0, 12.0]}
    car = BOLT.replace(transmission=box)
    cycle = DriveCycle(name="jumps", time_s=np.array([0.0, 10.0, 20.0, 30.0, 40.0]),
                       speed_m_per_s=np.array([0.0, 40.0, 40.0, 0.0, 0.0]))
    gear = simulate(car, cycle, on_limit="continue").timeseries["gear"].tolist()
    # mean speeds 20, 40, 20, 0: third gear at once, held, held (20 > 12), first at standstill
    assert gear == [1, 3, 3, 3, 1]


# -- the ledger with the gear losses ----------------------------------------------------------------

@pytest.mark.parametrize("transmission", [TWO_SPEED, THRESHOLDS], ids=["best_efficiency", "speed_thresholds"])
@pytest.mark.parametrize("cycle_name", list_cycles())
def test_ledger_balances_with_the_gear_losses(transmission, cycle_name):
    car = BOLT.replace(transmission=transmission)
    run = simulate(car, load_cycle(cycle_name), on_limit="continue")
    ledger = run.ledger
    assert abs(ledger.residual_j) < 1e-9 * ledger.throughput_j
    ts = run.timeseries.iloc[1:]
    eta = np.array(transmission["gear_efficiencies"])[ts["gear"].to_numpy() - 1]
    shaft = ts["motor_shaft_power_w"].to_numpy()
    # the loss of the gear in use: P_shaft (1 - eta) driving, P_shaft (1 / eta - 1) braking
    expected = np.where(shaft > 0, shaft * (1 - eta), shaft * (1 - 1 / eta))
    np.testing.assert_allclose(ts["transmission_loss_w"], expected, rtol=1e-12, atol=1e-9)
    h = np.diff(run.timeseries["time_s"].to_numpy())
    assert ledger["transmission_loss_j"] == pytest.approx(float(np.sum(expected * h)), rel=1e-12)
    assert set(ts["gear"]) <= {1, 2}
    if cycle_name == "wltc_class3b":
        assert set(ts["gear"]) == {1, 2}  # both gears are used


LOSS_MOTOR = {"type": "loss_model", "max_power_w": 150e3, "max_torque_n_m": 360.0, "max_speed_rad_per_s": 1466.0,
              "copper_loss_w_per_n2_m2": 0.05, "iron_loss_w_per_rad_per_s": 0.6,
              "windage_loss_w_per_rad3_per_s3": 2e-7, "constant_loss_w": 150.0}


@pytest.mark.parametrize("motor", [None, LOSS_MOTOR], ids=["power_fraction_map", "loss_model"])
def test_adding_a_gear_never_costs_energy(motor):
    # the fixed reduction plus a longer gear of the same efficiency: the best of the two in every step
    fixed = BOLT if motor is None else BOLT.replace(motor=motor)
    box = fixed.replace(transmission={"gear_ratios": [9.0, 6.0], "gear_efficiencies": [0.98, 0.98]})
    for name in ("hwfet", "wltc_class3b"):
        one = simulate(fixed, load_cycle(name)).summary["battery_terminal_energy_j"]
        two = simulate(box, load_cycle(name))
        if motor is None:
            # efficiency by power fraction does not depend on the gear: a tie in every step, gear 1 kept
            assert two.summary["battery_terminal_energy_j"] == one and (two.timeseries["gear"] == 1).all()
        else:
            # iron, windage and constant losses grow with motor speed: the longer gear saves at light load
            assert two.summary["battery_terminal_energy_j"] < 0.995 * one and (two.timeseries["gear"] == 2).any()


# -- batches ----------------------------------------------------------------------------------------

def test_batches_with_gearboxes_equal_single_runs():
    vehicles = [BOLT, BOLT.replace(transmission=TWO_SPEED), BOLT.replace(transmission=THRESHOLDS),
                BOLT.replace(transmission={"gear_ratios": [14.0, 10.0, 7.0], "gear_efficiencies": [0.97, 0.975, 0.98]})]
    cycle = load_cycle("wltc_class3b")
    for n in (1, PARALLEL_MIN_VARIANTS // len(vehicles) + 1):  # the serial and the parallel kernel
        batch = simulate_batch(vehicles * n, cycle, series_for=(0, 1, 2, 3))
        for i, v in enumerate(vehicles):
            single = simulate(v, cycle)
            row = batch.table.iloc[i]
            assert row["battery_terminal_energy_j"] == single.summary["battery_terminal_energy_j"]
            assert batch.results[(i, cycle.name)].timeseries["gear"].equals(single.timeseries["gear"])


def test_varied_parameters_of_a_gearbox_vehicle():
    base = BOLT.replace(transmission=TWO_SPEED)
    masses = np.array([1500.0, 1900.0])
    table = simulate_batch(base, load_cycle("udds"), {"body.mass_kg": masses}).table
    for m, energy in zip(masses, table["battery_terminal_energy_j"]):
        single = simulate(base.replace(**{"body.mass_kg": m}), load_cycle("udds"))
        assert energy == single.summary["battery_terminal_energy_j"]
    with pytest.raises(InvalidInputError, match="transmission.gear_ratio cannot be varied for a base vehicle with a "
                                                "gearbox .2 gears."):
        simulate_batch(base, load_cycle("udds"), {"transmission.gear_ratio": [7.0, 8.0]})


# -- bad input --------------------------------------------------------------------------------------

@pytest.mark.parametrize("transmission, message", [
    ({"gear_ratios": [7.0, 12.0], "gear_efficiencies": [0.97, 0.97]},
     r"gear_ratios must be strictly decreasing .first gear the highest ratio.; it is not at index 1 \(7 then 12\)"),
    ({"gear_ratios": [12.0, 12.0], "gear_efficiencies": [0.97, 0.97]}, "strictly decreasing"),
    ({"gear_ratios": [12.0, 7.0], "gear_efficiencies": [0.97, 1.2]},
     r"transmission.gear_efficiencies\[1\] = 1.2 is out of range; allowed: > 0.5 and <= 1"),
    ({"gear_ratios": [12.0, 7.0], "gear_efficiencies": [0.0, 0.97]}, r"gear_efficiencies\[0\] = 0 is out of range"),
    ({"gear_ratios": [12.0, 7.0], "gear_efficiencies": [0.97]},
     "gear_ratios has 2 values but transmission.gear_efficiencies has 1; give one efficiency per gear"),
    ({"gear_ratios": [12.0, -7.0], "gear_efficiencies": [0.97, 0.97]}, r"gear_ratios\[1\] = -7 is out of range"),
    ({"gear_ratios": [12.0, 7.0]}, "transmission.gear_efficiencies is required"),
    ({"gear_ratio": 9.0}, "transmission.efficiency is required"),
    ({}, "transmission.gear_ratio and efficiency .or gear_ratios and gear_efficiencies. is required"),
    ({"gear_ratio": 9.0, "efficiency": 0.97, **TWO_SPEED}, "not both"),
    ({**TWO_SPEED, "shift_rule": "fastest"}, "shift_rule = 'fastest' is not known; allowed: best_efficiency, "
                                             "speed_thresholds"),
    ({**TWO_SPEED, "shift_rule": "speed_thresholds"}, "needs transmission.upshift_speeds_m_per_s and "
                                                      "downshift_speeds_m_per_s, 1 each for 2 gears"),
    ({**THRESHOLDS, "downshift_speeds_m_per_s": [16.0]},
     r"downshift_speeds_m_per_s\[0\] = 16 m/s is not below upshift_speeds_m_per_s\[0\] = 15 m/s"),
    ({**THRESHOLDS, "downshift_speeds_m_per_s": [15.0]}, "is not below"),
    ({**THRESHOLDS, "upshift_speeds_m_per_s": [15.0, 20.0]}, "has 2 value.s.; 2 gears need 1"),
    ({"gear_ratios": [14.0, 10.0, 7.0], "gear_efficiencies": [0.97] * 3, "shift_rule": "speed_thresholds",
      "upshift_speeds_m_per_s": [16.0, 8.0], "downshift_speeds_m_per_s": [5.0, 12.0]},
     r"upshift_speeds_m_per_s must be strictly increasing"),
    ({"gear_ratios": [14.0, 10.0, 7.0], "gear_efficiencies": [0.97] * 3, "shift_rule": "speed_thresholds",
      "upshift_speeds_m_per_s": [8.0, 16.0], "downshift_speeds_m_per_s": [9.0, 12.0]}, r"\[0\] = 9 m/s is not below"),
    ({**TWO_SPEED, "upshift_speeds_m_per_s": [15.0], "downshift_speeds_m_per_s": [10.0]},
     "go with shift_rule = 'speed_thresholds'"),
    ({"gear_ratio": 9.0, "efficiency": 0.97, "shift_rule": "speed_thresholds", "upshift_speeds_m_per_s": [15.0],
      "downshift_speeds_m_per_s": [10.0]}, "a single gear has no shift speeds"),
])
def test_bad_gearboxes_are_refused(transmission, message):
    with pytest.raises(InvalidInputError, match=message):
        BOLT.replace(transmission=transmission)


def test_a_gearbox_in_a_vehicle_file_round_trips():
    car = BOLT.replace(transmission=THRESHOLDS)
    back = read_vehicle_toml(car.to_toml(), is_text=True)
    assert back == car and back.transmission.gear_count == 2 and back.transmission.rule == "speed_thresholds"
    assert "shift_rule" not in BOLT.to_toml()  # a fixed reduction's file is as before
    with pytest.raises(InvalidInputError, match="transmission.gear_ratios must be strictly decreasing"):
        read_vehicle_toml(car.to_toml().replace("gear_ratios = [12.0, 7.0]", "gear_ratios = [7.0, 12.0]"), is_text=True)


def test_compiled_gearbox_equals_its_python_source():
    """Both rules and the traction limit, compiled (this process) and as plain Python (a subprocess)."""
    import json
    import os
    import subprocess
    import sys

    code = ("import json, tractive; b = tractive.load_vehicle('chevrolet_bolt_2017'); c = tractive.load_cycle('us06'); "
            f"out = [tractive.simulate(b.replace(transmission=t), c, on_limit='continue').ledger['battery_chemical_energy_j'] "
            f"for t in ({TWO_SPEED!r}, {THRESHOLDS!r})]; print(json.dumps(out))")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    cycle = load_cycle("us06")
    for t, python in zip((TWO_SPEED, THRESHOLDS), json.loads(out)):
        compiled = simulate(BOLT.replace(transmission=t), cycle, on_limit="continue").ledger["battery_chemical_energy_j"]
        assert compiled == pytest.approx(python, rel=1e-13)
