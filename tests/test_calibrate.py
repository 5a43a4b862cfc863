"""Calibration from measured runs: reading, fitting, uncertainty, identifiability, the CLI function.

The measured runs here are synthetic: the package simulates a vehicle of known parameters and the
battery current is given 2 % gaussian noise (seeded). The simulation reports the mean power of each
step between samples, a measured run the values at the sample instants; the synthetic samples are
made from the step means by :func:`tractive.studies.calibrate.sample_power_w`, the same conversion the fit
applies to its own simulation, so the model is exactly right for these data and only the noise
stands between the fit and the true values. (The dynamometer runs in the project's shared data are
never read here; see scripts/calibrate_measured.py.)
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tractive.cycles import MeasuredRun, read_measured_csv
from tractive.cli.studies import calibrate_cli
from tractive.studies.calibrate import DEFAULT_PARAMETERS, PARAMETERS, UndeterminedParametersError, calibrate, evaluate_run, format_report, road_load_form, sample_power_w
from tractive.cycles import DriveCycle, load_cycle
from tractive.errors import InvalidInputError
from tractive.vehicle.presets import load_vehicle
from tractive.chain.simulate import simulate
from tractive.vehicle.params import read_vehicle_toml, vehicle_from_dict

TRUE = {
    "road_load.a_n": 180.0,
    "road_load.b_n_per_m_per_s": 3.0,
    "road_load.c_n_per_m2_per_s2": 0.42,
    "body.mass_kg": 1850.0,
    "motor.efficiency_scale": 1.02,
    "regen.max_fraction": 0.8,
    "regen.max_deceleration_m_per_s2": 1.0,
    "regen.fade_speed_m_per_s": 4.5,
    "auxiliary.power_w": 400.0,
}
# where each fit starts: every fitted value wrong by 5-35 %
PERTURBED = {
    "road_load.a_n": 130.0,
    "road_load.b_n_per_m_per_s": 1.0,
    "road_load.c_n_per_m2_per_s2": 0.35,
    "body.mass_kg": 1700.0,
    "motor.efficiency_scale": 0.97,
    "regen.max_fraction": 0.6,
    "regen.max_deceleration_m_per_s2": 1.3,
    "regen.fade_speed_m_per_s": 3.0,
    "auxiliary.power_w": 150.0,
}


def constant_speed(kmh: float, seconds: int = 600) -> DriveCycle:
    t = np.arange(seconds + 1, dtype=float)
    return DriveCycle(f"constant_{kmh:g}kmh", t, np.full(t.size, kmh / 3.6))


def synthetic_run(vehicle, cycle, rng, noise=0.02) -> MeasuredRun:
    """What a logger would record on ``vehicle`` driving ``cycle``: instant values, noisy current."""
    ts = simulate(vehicle, cycle).timeseries
    h = np.diff(ts["time_s"].to_numpy())
    power = sample_power_w(ts["battery_power_w"].to_numpy()[1:], h)
    volts = sample_power_w(ts["battery_voltage_v"].to_numpy()[1:], h)
    current = power / volts * (1.0 + noise * rng.standard_normal(power.size))
    return MeasuredRun(cycle.name, ts["time_s"], ts["speed_m_per_s"], volts, current)


@pytest.fixture(scope="module")
def true_vehicle():
    return road_load_form(load_vehicle("chevrolet_bolt_2017")).replace(**TRUE)


@pytest.fixture(scope="module")
def runs(true_vehicle):
    rng = np.random.default_rng(20240611)
    cycles = [load_cycle("udds"), load_cycle("hwfet"), constant_speed(100.0)]
    return [synthetic_run(true_vehicle, c, rng) for c in cycles]


def perturbed_base(true_vehicle, keys):
    return true_vehicle.replace(**{k: PERTURBED[k] for k in keys})


def write_run(run: MeasuredRun, path, *, sign=1.0, speed="speed_m_per_s"):
    speeds = run.speed_m_per_s * (3.6 if speed == "speed_kmh" else 1.0)
    frame = pd.DataFrame({"time_s": run.time_s, speed: speeds, "battery_voltage_v": run.battery_voltage_v,
                          "battery_current_a": sign * run.battery_current_a})
    frame.to_csv(path, index=False, float_format="%.12g")
    return path


def assert_recovered(cal, keys, max_relative_se):
    for k in keys:
        p = cal.report["parameters"][k]
        true = TRUE[k]
        assert p["std_error"] is not None, k
        assert abs(p["value"] - true) < 3.0 * p["std_error"], (k, p["value"], true, p["std_error"])
        assert p["std_error"] < max_relative_se * abs(true), (k, p["std_error"])


# -- the fit recovers known parameters ------------------------------------------------------------


def test_recovers_road_load_efficiency_and_aux_within_their_uncertainty(true_vehicle, runs):
    keys = ("road_load.a_n", "road_load.b_n_per_m_per_s", "road_load.c_n_per_m2_per_s2", "motor.efficiency_scale",
            "auxiliary.power_w")
    base = perturbed_base(true_vehicle, keys)
    cal = calibrate(runs, base, parameters=keys)
    assert cal.keys == keys
    # meaningful: the standard errors are small against the values (B, the weakest, ~15 %)
    assert_recovered(cal, keys, max_relative_se=0.2)
    for k in ("road_load.a_n", "road_load.c_n_per_m2_per_s2", "motor.efficiency_scale", "auxiliary.power_w"):
        assert cal.report["parameters"][k]["std_error"] < 0.06 * abs(TRUE[k]), k
    # the start was far off; the fitted vehicle reproduces every run's energy within 0.3 %
    for r in cal.report["runs"]:
        assert abs(r["energy_error_percent"]) < 0.3, r
    assert 1.0 <= cal.report["condition_number"] < 1e5


def test_default_parameters_recover_mass_and_regeneration(true_vehicle, runs):
    base = perturbed_base(true_vehicle, DEFAULT_PARAMETERS)
    cal = calibrate(runs, base)
    assert cal.keys == DEFAULT_PARAMETERS
    assert_recovered(cal, DEFAULT_PARAMETERS, max_relative_se=0.06)
    rep = cal.report
    mass = rep["parameters"]["body.mass_kg"]
    assert mass["inertial_mass_kg"] == pytest.approx(cal.vehicle.body.inertial_mass_kg)
    assert mass["inertial_mass_kg"] > mass["value"]  # the wheels' inertia comes on top
    assert set(rep["correlation"]) == set(DEFAULT_PARAMETERS)
    for a in DEFAULT_PARAMETERS:
        assert rep["correlation"][a][a] == pytest.approx(1.0)
        for b in DEFAULT_PARAMETERS:
            assert rep["correlation"][a][b] == pytest.approx(rep["correlation"][b][a])
            assert -1.0 <= rep["correlation"][a][b] <= 1.0
    assert np.allclose(np.sqrt(np.diag(cal.covariance)), cal.std_errors)
    # the noise level: 2 % of the current, far below the signal
    for r in rep["runs"]:
        assert 0 < r["rms_residual_w"] < 0.05 * r["rms_measured_power_w"]
    json.dumps(rep, allow_nan=False)


def test_without_noise_the_fit_is_exact(true_vehicle):
    rng = np.random.default_rng(1)
    clean = [synthetic_run(true_vehicle, c, rng, noise=0.0) for c in (load_cycle("udds"), constant_speed(110.0))]
    keys = ("road_load.a_n", "road_load.c_n_per_m2_per_s2", "body.mass_kg", "motor.efficiency_scale",
            "auxiliary.power_w")
    cal = calibrate(clean, perturbed_base(true_vehicle, keys), parameters=keys)
    for k in keys:
        assert cal.report["parameters"][k]["value"] == pytest.approx(TRUE[k], rel=1e-6), k


def test_fitted_vehicle_is_the_base_with_the_fitted_values(true_vehicle, runs, tmp_path):
    keys = ("road_load.a_n", "road_load.c_n_per_m2_per_s2", "auxiliary.power_w")
    base = perturbed_base(true_vehicle, keys)
    cal = calibrate(runs, base, parameters=["a", "c", "aux"], name="fitted car")
    v = cal.vehicle
    assert v.name == "fitted car" and "Calibrated" in v.description
    for k in keys:
        assert PARAMETERS[k].value(v) == cal.report["parameters"][k]["value"]
    for k in set(TRUE) - set(keys):
        assert PARAMETERS[k].value(v) == PARAMETERS[k].value(base)
    assert v.motor == base.motor and v.battery == base.battery and v.transmission == base.transmission
    back = read_vehicle_toml(v.write_toml(tmp_path / "fitted.toml"))
    assert back == v


def test_evaluate_run_of_the_true_vehicle(true_vehicle, runs):
    for run in runs:
        ev = evaluate_run(true_vehicle, run)
        assert abs(ev["energy_error_percent"]) < 0.3
        assert ev["energy_measured_j"] == pytest.approx(run.energy_j)
        assert ev["distance_m"] == pytest.approx(run.distance_m)


def test_road_load_form_keeps_the_road_load():
    v = load_vehicle("chevrolet_bolt_2017")
    rl = road_load_form(v)
    assert rl.road_load is not None and rl.body.drag_coefficient is None
    assert rl.road_load.c_n_per_m2_per_s2 == pytest.approx(0.5 * 1.225 * 0.29 * 2.845)
    assert rl.road_load.a_n == pytest.approx(0.0073 * v.body.mass_kg * 9.81)
    a = simulate(v, load_cycle("udds")).summary["battery_terminal_energy_j"]
    b = simulate(rl, load_cycle("udds")).summary["battery_terminal_energy_j"]
    assert b == pytest.approx(a, rel=1e-12)
    assert road_load_form(rl) is rl


# -- refusals: what the data cannot determine ------------------------------------------------------


def test_constant_speed_runs_cannot_determine_the_mass(true_vehicle):
    rng = np.random.default_rng(2)
    runs = [synthetic_run(true_vehicle, constant_speed(kmh), rng) for kmh in (50.0, 80.0, 120.0)]
    with pytest.raises(InvalidInputError) as exc:
        calibrate(runs, true_vehicle, parameters=["a", "c", "mass"])
    msg = str(exc.value)
    assert "body.mass_kg" in msg and "no acceleration" in msg and "add such a run" in msg.lower()
    # the default set also needs braking for the regeneration share
    with pytest.raises(UndeterminedParametersError, match=r"body\.mass_kg, regen\.max_fraction") as exc:
        calibrate(runs, true_vehicle)
    # the keys are on the error as data (a caller holds them and fits again without reading the text)
    assert exc.value.parameters == ("body.mass_kg", "regen.max_fraction", "regen.max_deceleration_m_per_s2",
                                    "regen.fade_speed_m_per_s")
    assert isinstance(exc.value, InvalidInputError)
    import pickle

    again = pickle.loads(pickle.dumps(exc.value))  # as it comes back from a worker process
    assert again.parameters == exc.value.parameters and str(again) == str(exc.value)
    # without mass and regeneration share the same runs do determine the road load
    cal = calibrate(runs, true_vehicle.replace(**{"road_load.a_n": 150.0}), parameters=["a", "c"])
    assert cal.report["parameters"]["road_load.a_n"]["value"] == pytest.approx(180.0, rel=0.05)


def test_blending_deceleration_is_found_from_a_base_without_one(true_vehicle, runs):
    # the base sets no limit: the fit starts at half the hardest measured deceleration
    base = true_vehicle.replace(**{"regen.max_deceleration_m_per_s2": None})
    cal = calibrate(runs, base, parameters=["regen_decel", "fade"])
    assert_recovered(cal, ("regen.max_deceleration_m_per_s2", "regen.fade_speed_m_per_s"), max_relative_se=0.1)
    assert cal.report["parameters"]["regen.max_deceleration_m_per_s2"]["base_value"] is None  # not set
    assert "not set" in format_report(cal.report)
    json.dumps(cal.report, allow_nan=False)


def test_recovers_the_copper_loss_of_a_loss_model_motor(true_vehicle):
    """A load-dependent efficiency: k_c T^2 fitted together with the road load and the mass."""
    motor = {"type": "loss_model", "max_power_w": 150e3, "max_torque_n_m": 360.0, "max_speed_rad_per_s": 1466.0,
             "copper_loss_w_per_n2_m2": 0.08, "iron_loss_w_per_rad_per_s": 0.5, "constant_loss_w": 150.0}
    # mu 1: with mu 0.8 the Bolt's grip holds it at t = 50 s on US06 (a trace miss; calibration needs the trace)
    truth = true_vehicle.replace(motor=motor, **{"performance.tyre_friction_coefficient": 1.0})
    rng = np.random.default_rng(11)
    runs = [synthetic_run(truth, c, rng) for c in (load_cycle("udds"), load_cycle("us06"), constant_speed(100.0))]
    keys = ("road_load.a_n", "road_load.c_n_per_m2_per_s2", "body.mass_kg", "motor.copper_loss_w_per_n2_m2")
    base = truth.replace(**{"road_load.a_n": 130.0, "road_load.c_n_per_m2_per_s2": 0.35, "body.mass_kg": 1700.0,
                            "motor.copper_loss_w_per_n2_m2": 0.03})
    cal = calibrate(runs, base, parameters=["a", "c", "mass", "copper"])
    p = cal.report["parameters"]
    true = {"road_load.a_n": 180.0, "road_load.c_n_per_m2_per_s2": 0.42, "body.mass_kg": 1850.0,
            "motor.copper_loss_w_per_n2_m2": 0.08}
    for k in keys:
        assert abs(p[k]["value"] - true[k]) < 3.0 * p[k]["std_error"], (k, p[k])
        assert p[k]["std_error"] < 0.1 * true[k], (k, p[k])
    # the other motor types have no copper coefficient: refused, saying why
    with pytest.raises(InvalidInputError, match="not a loss_model motor"):
        calibrate(runs, true_vehicle.replace(**{"performance.tyre_friction_coefficient": 1.0}), parameters=["a", "copper"])


def test_gentle_braking_cannot_determine_the_blending_deceleration(true_vehicle):
    t = np.arange(0.0, 141.0)
    speed = np.interp(t, [0, 40, 80, 140], [0.0, 20.0, 20.0, 2.0])  # braking at 0.3 m/s^2 only
    run = synthetic_run(true_vehicle, DriveCycle("gentle", t, speed), np.random.default_rng(5))
    with pytest.raises(InvalidInputError, match=r"regen\.max_deceleration_m_per_s2 .*no braking as hard as the limit"):
        calibrate([run], true_vehicle, parameters=["a", "regen_decel"])


def test_road_load_efficiency_and_regeneration_together_are_refused():
    # with a constant-efficiency motor, road load x k, efficiency x k, regeneration share / k^2 is
    # the same battery power: the normalised J^T J is singular
    data = road_load_form(load_vehicle("chevrolet_bolt_2017")).to_dict()
    for key in ("power_fraction", "efficiency_by_power_fraction"):
        data["motor"].pop(key)
    data["motor"].update(type="constant_efficiency", efficiency=0.9)
    vehicle = vehicle_from_dict(data)
    rng = np.random.default_rng(3)
    runs = [synthetic_run(vehicle, load_cycle(n), rng) for n in ("udds", "hwfet")]
    with pytest.raises(InvalidInputError) as exc:
        calibrate(runs, vehicle, parameters=["a", "c", "mass", "efficiency", "regen"])
    msg = str(exc.value)
    assert "cannot tell apart" in msg and "motor.efficiency_scale" in msg and "regen.max_fraction" in msg
    assert "condition number" in msg and "leave motor.efficiency_scale out" in msg


def test_all_seven_parameters_are_refused_with_an_efficiency_map(true_vehicle, runs):
    # only the shape of the power-fraction map separates them: nearly singular, refused too
    with pytest.raises(InvalidInputError, match="cannot tell apart.*motor.efficiency_scale.*fix one of them"):
        calibrate(runs, perturbed_base(true_vehicle, TRUE), parameters=list(TRUE))


def test_runs_at_two_speeds_cannot_separate_rolling_resistance_from_aux(true_vehicle):
    rng = np.random.default_rng(4)
    runs = [synthetic_run(true_vehicle, constant_speed(kmh), rng) for kmh in (50.0, 100.0)]
    with pytest.raises(InvalidInputError, match=r"cannot tell apart road_load\.a_n.*auxiliary\.power_w"):
        calibrate(runs, true_vehicle, parameters=["a", "c", "aux"])


def test_too_little_data(true_vehicle):
    run = synthetic_run(true_vehicle, load_cycle("udds").segment(0, 40), np.random.default_rng(5))
    with pytest.raises(InvalidInputError, match="too little data: 4 energy window"):
        calibrate([run], true_vehicle)


def test_reversed_current_sign_is_caught(true_vehicle, runs, tmp_path):
    udds = runs[0]
    path = write_run(udds, tmp_path / "logger.csv", sign=-1.0)
    wrong = read_measured_csv(path)
    assert wrong.energy_j == pytest.approx(-udds.energy_j, rel=1e-9)
    with pytest.raises(InvalidInputError, match="current sign is probably reversed.*discharge-negative"):
        calibrate([wrong], true_vehicle, parameters=["a"])
    right = read_measured_csv(path, current_sign="discharge-negative")
    assert right.energy_j == pytest.approx(udds.energy_j, rel=1e-9)
    np.testing.assert_allclose(right.battery_current_a, udds.battery_current_a, rtol=1e-11)


def test_a_voltage_or_current_logged_a_thousand_times_off_is_refused(true_vehicle, runs, tmp_path, capsys):
    import dataclasses
    import re

    from tractive.cli.main import main
    from tractive.studies.calibrate import check_run_fits_pack, energy_traces, validate_measured

    udds = runs[0]
    # the Bolt's pack (its file): OCV 328.48 to 401.47 V, 0.0315 ohm
    lo, hi, ohm = 328.481224881, 401.472, 0.0315488470352
    assert (min(true_vehicle.battery.ocv_v), max(true_vehicle.battery.ocv_v)) == (lo, hi)
    median = float(np.median(udds.battery_voltage_v))
    for factor, cause in ((1000.0, r"Logged in mV\? \(1000 times too large"), (1e-3, r"Logged in kV\? \(1000 times too small"),
                          (2.0, "Logged in mV"), (0.49 * lo / median, "Logged in kV")):
        off = dataclasses.replace(udds, battery_voltage_v=udds.battery_voltage_v * factor)
        message = (rf"^measured run 'udds': median battery voltage {median * factor:.6g} V is far outside the pack voltage "
                   rf"of vehicle '.*' \(open-circuit {lo:.4g} to {hi:.4g} V\); allowed: {0.5 * lo:.4g} to {1.5 * hi:.4g} V "
                   rf".*{cause}.*another pack")
        for call in (lambda: validate_measured(true_vehicle, [off]), lambda: energy_traces(true_vehicle, off),
                     lambda: calibrate([off], true_vehicle, parameters=["a"]), lambda: evaluate_run(true_vehicle, off)):
            with pytest.raises(InvalidInputError, match=message):
                call()
    # inside the bounds the check passes (the run is then simulated as given)
    for factor in (0.51 * lo / median, 1.49 * hi / median):
        check_run_fits_pack(dataclasses.replace(udds, battery_voltage_v=udds.battery_voltage_v * factor), true_vehicle)
    # a current in mA: above the short-circuit current E/R, which no pack passes
    short_circuit = hi / ohm
    milli = dataclasses.replace(udds, battery_current_a=udds.battery_current_a * 1000.0)
    peak = int(np.argmax(np.abs(milli.battery_current_a)))
    with pytest.raises(InvalidInputError, match=rf"^measured run 'udds': battery current {milli.battery_current_a[peak]:.6g} A at "
                       rf"t = {udds.time_s[peak]:g} s is above the short-circuit current .*, {re.escape(f'{short_circuit:.4g}')} A .*mA"):
        validate_measured(true_vehicle, [milli])
    for amps, refused in ((0.99 * short_circuit, False), (-1.01 * short_circuit, True)):
        current = udds.battery_current_a.copy()
        current[5] = amps
        one = dataclasses.replace(udds, battery_current_a=current)
        if refused:
            with pytest.raises(InvalidInputError, match="short-circuit current"):
                check_run_fits_pack(one, true_vehicle)
        else:
            check_run_fits_pack(one, true_vehicle)
    with pytest.raises(InvalidInputError, match="^vehicle must be a tractive Vehicle, got str"):
        check_run_fits_pack(udds, "chevrolet_bolt_2017")
    # the command line: one line naming the file, status 2
    vehicle_file = true_vehicle.write_toml(tmp_path / "true.toml")
    path = write_run(dataclasses.replace(udds, battery_voltage_v=udds.battery_voltage_v * 1000.0), tmp_path / "mv.csv")
    for args in (["validate", "--vehicle", str(vehicle_file)],
                 ["calibrate", "--base", str(vehicle_file), "--out", str(tmp_path / "fit.toml"), "--parameters", "a"]):
        assert main([*args, "--measured", str(path)]) == 2
        err = capsys.readouterr().err
        assert f"measured run 'mv' ({path})" in err and "Logged in mV?" in err and err.count("\n") == 1
    assert not (tmp_path / "fit.toml").exists()


def test_bad_arguments(true_vehicle, runs):
    with pytest.raises(InvalidInputError, match=r"unknown calibration parameter 'mas'.*did you mean 'mass'"):
        calibrate(runs, true_vehicle, parameters=["mas"])
    with pytest.raises(InvalidInputError, match="named twice"):
        calibrate(runs, true_vehicle, parameters=["a", "road_load.a_n"])
    with pytest.raises(InvalidInputError, match="at least one measured run"):
        calibrate([], true_vehicle)
    with pytest.raises(InvalidInputError, match="distinct names"):
        calibrate([runs[0], runs[0]], true_vehicle)
    with pytest.raises(InvalidInputError, match="window_s"):
        calibrate(runs, true_vehicle, window_s=0.0)
    # a window longer than a run: refused by the fit and by the check alike, naming the shortest run
    from tractive.studies.calibrate import validate_measured

    shortest = min(runs, key=lambda r: r.duration_s)
    long = shortest.duration_s + 1.0
    message = (rf"^window_s = {long:g} s is longer than measured run '{shortest.name}' \({shortest.duration_s:g} s\)"
               rf".*allowed: above 0 s up to {shortest.duration_s:g} s")
    with pytest.raises(InvalidInputError, match=message):
        calibrate(runs, true_vehicle, window_s=long)
    with pytest.raises(InvalidInputError, match=message):
        validate_measured(true_vehicle, runs, window_s=long)
    with pytest.raises(InvalidInputError, match=message):
        evaluate_run(true_vehicle, shortest, window_s=long)
    assert evaluate_run(true_vehicle, shortest, window_s=shortest.duration_s)["windows"] == 1
    with pytest.raises(InvalidInputError, match="current_sign must be one of"):
        read_measured_csv("whatever.csv", current_sign="negative")


# -- reading measured CSV files -------------------------------------------------------------------


def test_read_measured_csv_round_trip_and_speed_in_kmh(runs, tmp_path):
    run = runs[1]
    back = read_measured_csv(write_run(run, tmp_path / "hwfet.csv", speed="speed_kmh"))
    assert back.name == "hwfet" and back.source.endswith("hwfet.csv")
    np.testing.assert_allclose(back.speed_m_per_s, run.speed_m_per_s, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(back.battery_power_w, run.battery_power_w, rtol=1e-10)
    assert back.energy_j == pytest.approx(run.energy_j, rel=1e-10)


def test_any_sample_rate(true_vehicle, tmp_path):
    # a 2 Hz log with a pause in logging (uneven steps) reads and fits
    rng = np.random.default_rng(6)
    cycle = load_cycle("udds").resample(0.5)
    keep = np.ones(cycle.n_samples, dtype=bool)
    keep[101:105] = False
    cycle = DriveCycle("udds_2hz", cycle.time_s[keep], cycle.speed_m_per_s[keep])
    run = read_measured_csv(write_run(synthetic_run(true_vehicle, cycle, rng), tmp_path / "udds_2hz.csv"))
    cal = calibrate([run], true_vehicle.replace(**{"road_load.a_n": 150.0}), parameters=["a"])
    p = cal.report["parameters"]["road_load.a_n"]
    assert abs(p["value"] - 180.0) < 3 * p["std_error"]


GOOD = "time_s,speed_kmh,battery_voltage_v,battery_current_a\n0,0,390,0.1\n1,3.6,389.5,10\n2,7.2,389,20\n"


@pytest.mark.parametrize("text, message", [
    ("time_s,speed_kmh,battery_voltage_v\n0,0,390\n1,3.6,389\n",
     r"has no column 'battery_current_a'.*columns found: time_s, speed_kmh, battery_voltage_v"),
    ("time_s,speed_kmh,battery_voltage_v,battery_curent_a\n0,0,390,1\n1,3.6,389,2\n",
     r"no column 'battery_current_a' \(did you mean 'battery_curent_a'\?\)"),
    ("time_s,battery_voltage_v,battery_current_a\n0,390,1\n1,389,2\n", "has no speed column"),
    ("speed_kmh,battery_voltage_v,battery_current_a\n0,390,1\n1,389,2\n", "has no time column 'time_s'"),
    (GOOD.replace("1,3.6,389.5,10", "1,3.6,389.5,nan"), r"NaN \(missing value\) in column 'battery_current_a' at row 2 \(line 3\)"),
    (GOOD.replace("2,7.2,389,20", "2,7.2,NaN,20"), r"NaN \(missing value\) in column 'battery_voltage_v' at row 3 \(line 4\)"),
    (GOOD.replace("1,3.6,389.5,10", "1,3.6,389.5"), r"empty cell in column 'battery_current_a' at row 2 \(line 3\)"),
    (GOOD.replace("1,3.6,389.5,10", "1,3.6,389.5,10,7"), "cannot be read as CSV"),
    (GOOD.replace("1,3.6,389.5,10", "1,3.6,389.5,ten"), r"non-numeric value 'ten' in column 'battery_current_a' at row 2"),
    (GOOD.replace("2,7.2", "1,7.2"), r"time_s must increase: 1 s at row 3 \(line 4\) repeats 1 s at row 2"),
    (GOOD.replace("2,7.2", "0.5,7.2"), r"time_s must increase: 0.5 s at row 3 \(line 4\) is before 1 s"),
    (GOOD.replace("1,3.6,389.5", "1,3.6,-389.5"), r"battery_voltage_v must be > 0, got -389.5 V at row 2 \(line 3\)"),
    (GOOD.replace("1,3.6,", "1,-3.6,"), "negative speed"),
    ("time_s,speed_kmh,battery_voltage_v,battery_current_a\n0,0,390,1\n", "at least 2 samples"),
    ("time_s,speed_kmh,battery_voltage_v,battery_current_a,battery_current_a\n0,0,390,1,1\n1,3.6,389,2,2\n",
     "column 'battery_current_a' appears more than once"),
    ("", "is empty"),
    ("time_s;speed_kmh;battery_voltage_v;battery_current_a\n0;0;390;1\n1;3.6;389;2\n",
     r"has no column 'battery_voltage_v' .*; the header is separated by ';': the reader expects commas"),
    ("time [s],speed [km/h],voltage [V],current [A]\n0,0,390,1\n1,3.6,389,2\n",
     r"no column 'battery_voltage_v': column\(s\) 'time \[s\]', .* give their unit in brackets"),
    (GOOD.replace("389.5,10", "1e300,1e10"), r"battery power V \* I overflows at row 2 \(line 3\)"),
    ('time_s,speed_kmh,"battery\nvolts",battery_current_a\n0,0,390,1\n1,3.6,389,2\n',
     r"no column 'battery_voltage_v'.*columns found: time_s, speed_kmh, battery\\nvolts, battery_current_a"),
])
def test_bad_measured_csv(tmp_path, text, message):
    path = tmp_path / "run.csv"
    path.write_text(text)
    with pytest.raises(InvalidInputError, match=message) as exc:
        read_measured_csv(path)
    assert f"measured file '{path}'" in str(exc.value)
    assert "\n" not in str(exc.value)


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(InvalidInputError, match="not found"):
        read_measured_csv(tmp_path / "nope.csv")
    with pytest.raises(InvalidInputError, match="is a directory"):
        read_measured_csv(tmp_path)


def test_blank_lines_are_skipped_and_row_numbers_stay_file_lines(tmp_path):
    path = tmp_path / "run.csv"
    path.write_text(GOOD.replace("1,3.6,389.5,10\n", "\n1,3.6,389.5,10\n").replace("2,7.2,389,20", "2,7.2,389,"))
    with pytest.raises(InvalidInputError, match=r"empty cell in column 'battery_current_a' at row 4 \(line 5\)"):
        read_measured_csv(path)
    path.write_text(GOOD.replace("1,3.6,389.5,10\n", "\n1,3.6,389.5,10\n"))
    run = read_measured_csv(path)
    assert run.time_s.tolist() == [0.0, 1.0, 2.0]
    assert run.battery_current_a.tolist() == [0.1, 10.0, 20.0]


def test_measured_run_checks_its_arrays():
    t = np.arange(5.0)
    ok = dict(time_s=t, speed_m_per_s=np.ones(5), battery_voltage_v=np.full(5, 390.0), battery_current_a=np.ones(5))
    run = MeasuredRun("r", **ok)
    assert not run.battery_current_a.flags.writeable
    assert run.cycle.distance_m == pytest.approx(4.0)
    with pytest.raises(InvalidInputError, match="battery_current_a has 4 values but time_s has 5"):
        MeasuredRun("r", **dict(ok, battery_current_a=np.ones(4)))
    with pytest.raises(InvalidInputError, match=r"battery power V \* I overflows at t = 1 s \(index 1\)"):
        MeasuredRun("r", **dict(ok, battery_current_a=[1.0, 1e306, 1.0, 1.0, 1.0], battery_voltage_v=np.full(5, 1e3)))
    with pytest.raises(InvalidInputError, match=r"battery_voltage_v is not finite \(nan\) at t = 2 s"):
        MeasuredRun("r", **dict(ok, battery_voltage_v=[390.0, 390.0, np.nan, 390.0, 390.0]))
    with pytest.raises(InvalidInputError, match="strictly increasing"):
        MeasuredRun("r", **dict(ok, time_s=[0.0, 1.0, 1.0, 2.0, 3.0]))
    with pytest.raises(InvalidInputError, match="must be >= 0"):
        MeasuredRun("r", **dict(ok, speed_m_per_s=[0.0, -1.0, 0.0, 0.0, 0.0]))


# -- the function behind `tractive calibrate` ------------------------------------------------------


@pytest.fixture(scope="module")
def csv_runs(runs, tmp_path_factory):
    folder = tmp_path_factory.mktemp("measured")
    return [write_run(r, folder / f"{r.name}.csv", sign=-1.0) for r in runs]


def test_calibrate_cli_writes_the_vehicle_and_prints_a_report(true_vehicle, csv_runs, tmp_path, capsys):
    base_file = perturbed_base(true_vehicle, DEFAULT_PARAMETERS).write_toml(tmp_path / "base.toml")
    out = tmp_path / "fitted.toml"
    report = calibrate_cli([str(p) for p in csv_runs], str(base_file), str(out), "discharge-negative", False, False)
    text = capsys.readouterr().out
    assert "road_load.a_n" in text and "condition number" in text and f"wrote {out}" in text
    assert report["out"] == str(out)
    fitted = read_vehicle_toml(out)
    for k in DEFAULT_PARAMETERS:
        assert PARAMETERS[k].value(fitted) == pytest.approx(report["parameters"][k]["value"])
        p = report["parameters"][k]
        assert abs(p["value"] - TRUE[k]) < 3 * p["std_error"], k
    assert [r["name"] for r in report["runs"]] == ["udds", "hwfet", "constant_100kmh"]

    # an existing file is kept (and nothing is fitted) unless force
    before = out.read_text()
    with pytest.raises(InvalidInputError, match="exists; pass --force") as exc:
        calibrate_cli([str(p) for p in csv_runs], str(base_file), str(out), "discharge-negative", False, False)
    assert exc.value.exit_code == 2 and out.read_text() == before
    again = calibrate_cli([str(csv_runs[0]), str(csv_runs[2])], str(base_file), str(out), "discharge-negative",
                          True, True, parameters="a,c,aux")
    printed = json.loads(capsys.readouterr().out)
    assert printed["out"] == str(out) and set(printed["parameters"]) == set(again["parameters"])
    assert list(printed["parameters"]) == ["road_load.a_n", "road_load.c_n_per_m2_per_s2", "auxiliary.power_w"]
    assert read_vehicle_toml(out).road_load.a_n == pytest.approx(again["parameters"]["road_load.a_n"]["value"])


def test_calibrate_cli_errors(csv_runs, tmp_path):
    out = str(tmp_path / "fitted.toml")
    with pytest.raises(InvalidInputError, match="at least one measured run"):
        calibrate_cli([], "chevrolet_bolt_2017", out, "discharge-positive", False, False)
    with pytest.raises(InvalidInputError, match="unknown vehicle preset"):
        calibrate_cli([str(csv_runs[0])], "no_such_car", out, "discharge-positive", False, False)
    with pytest.raises(InvalidInputError, match="current_sign must be one of"):
        calibrate_cli([str(csv_runs[0])], "chevrolet_bolt_2017", out, "backwards", False, False)
    with pytest.raises(InvalidInputError, match="is a folder"):
        calibrate_cli([str(csv_runs[0])], "chevrolet_bolt_2017", str(tmp_path), "discharge-positive", False, False)
    with pytest.raises(InvalidInputError, match="does not exist"):
        calibrate_cli([str(csv_runs[0])], "chevrolet_bolt_2017", str(tmp_path / "x" / "f.toml"), "discharge-positive",
                      False, False)
    # the files log discharge as negative: read as they are, the sign check refuses them
    with pytest.raises(InvalidInputError, match="current sign is probably reversed"):
        calibrate_cli([str(csv_runs[0])], "chevrolet_bolt_2017", out, "discharge-positive", False, False)
    assert not (tmp_path / "fitted.toml").exists()
    import os
    from unittest import mock

    with mock.patch.object(os, "access", lambda path, mode: False), \
            pytest.raises(InvalidInputError, match="of --out is not writable"):  # before the fit
        calibrate_cli([str(csv_runs[0])], "chevrolet_bolt_2017", out, "discharge-negative", False, False)


def test_calibrate_command_line(true_vehicle, csv_runs, tmp_path, capsys):
    from tractive.cli.main import main

    base_file = tmp_path / "base.toml"
    true_vehicle.write_toml(base_file)
    out = tmp_path / "fitted.toml"
    args = ["calibrate", "--base", str(base_file), "--out", str(out), "--current-sign", "discharge-negative"]
    for p in csv_runs:
        args += ["--measured", str(p)]
    assert main(args + ["--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert out.exists() and report["out"] == str(out)
    # the file exists now: refused without --force, one line, status 2
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "exists" in err and err.count("\n") == 1 and "Traceback" not in err
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,speed_kmh,battery_voltage_v\n0,0,400\n1,1,400\n")
    assert main(["calibrate", "--base", str(base_file), "--out", str(tmp_path / "x.toml"), "--measured", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "battery_current_a" in err and err.count("\n") == 1


# -- checking a vehicle against measured runs (tractive validate --measured) -------------------------


def test_validate_measured_reports_the_energy_error(true_vehicle, runs):
    from tractive.studies.calibrate import validate_measured

    good = validate_measured(true_vehicle, runs)
    assert [r["name"] for r in good["runs"]] == [r.name for r in runs]
    # the vehicle that made the runs: only the 2 % current noise is left, which averages out
    assert good["statistics"]["max_abs_energy_error_percent"] < 0.3
    # 20 % more drag: each run's error is what the simulated terminal energy says, independently
    draggy = true_vehicle.replace(**{"road_load.c_n_per_m2_per_s2": 1.2 * 0.42})
    bad = validate_measured(draggy, runs)
    for run, row in zip(runs, bad["runs"]):
        measured = np.trapezoid(run.battery_power_w, run.time_s)
        expected = 100.0 * (simulate(draggy, run.cycle).summary["battery_terminal_energy_j"] - measured) / measured
        assert row["energy_error_percent"] > 1.0
        assert row["energy_error_percent"] == pytest.approx(expected, abs=0.05)
    errors = [abs(r["energy_error_percent"]) for r in bad["runs"]]
    assert bad["statistics"]["mean_abs_energy_error_percent"] == pytest.approx(np.mean(errors))
    assert bad["statistics"]["max_abs_energy_error_percent"] == pytest.approx(max(errors))


def test_validate_command_with_measured_runs(true_vehicle, csv_runs, tmp_path, capsys):
    from tractive.studies.calibrate import MEASURED_REPORT_FILES
    from tractive.cli.main import main

    vehicle_file = true_vehicle.write_toml(tmp_path / "car.toml")
    out = tmp_path / "report"
    args = ["validate", "--vehicle", str(vehicle_file), "--current-sign", "discharge-negative", "--out", str(out)]
    for p in csv_runs:
        args += ["--measured", str(p)]
    assert main(args) == 0
    text = capsys.readouterr().out
    assert "|energy error|: mean" in text and "wrote 3 files" in text
    assert sorted(p.name for p in out.iterdir()) == sorted(MEASURED_REPORT_FILES)
    report = json.loads((out / "measured_validation.json").read_text())
    assert report["statistics"]["n_runs"] == len(csv_runs)
    before = (out / "measured_validation.csv").read_bytes()
    # the report is there: refused without --force, and the files are kept
    assert main(args) == 2
    assert "--force" in capsys.readouterr().err
    assert (out / "measured_validation.csv").read_bytes() == before
    # the files count discharge as negative: read the other way, the sign is caught
    assert main(["validate", "--vehicle", str(vehicle_file), "--measured", str(csv_runs[0])]) == 2
    assert "current sign is probably reversed" in capsys.readouterr().err
    # and a file that counts discharge as positive, read as negative: the hint is the other convention,
    # not the one given (it said "use --current-sign discharge-negative")
    us06 = Path(__file__).resolve().parents[1] / "examples" / "measured" / "us06.csv"
    assert main(["validate", "--vehicle", "tesla_model_3_rwd_2022", "--measured", str(us06),
                 "--current-sign", "discharge-negative"]) == 2
    err = capsys.readouterr().err
    assert "read the file with the other sign convention" in err and err.count("\n") == 1
    # half of the pair is an error that says what is missing
    assert main(["validate", "--vehicle", str(vehicle_file)]) == 2
    assert "--measured" in capsys.readouterr().err
    assert main(["validate", "--measured", str(csv_runs[0])]) == 2
    assert "--vehicle" in capsys.readouterr().err
    # options of the measured check are refused for the preset validation rather than ignored
    assert main(["validate", "--repair"]) == 2
    assert "--repair applies to measured runs only" in capsys.readouterr().err
    # a vehicle that cannot follow a run is named, with status 2
    weak = true_vehicle.replace(**{"motor.max_power_w": 20e3}).write_toml(tmp_path / "weak.toml")
    assert main(["validate", "--vehicle", str(weak), "--current-sign", "discharge-negative",
                 "--measured", str(csv_runs[0])]) == 2
    err = capsys.readouterr().err
    assert "cannot follow" in err and "Traceback" not in err and err.count("\n") == 1
    assert "on_limit" not in err and "on-limit" not in err  # options validate does not have
    # --window longer than a run: validate refuses it as calibrate does, with status 2 and one line
    longest = max(pd.read_csv(p)["time_s"].iloc[-1] for p in csv_runs) + 10.0
    for args in (["validate", "--vehicle", str(vehicle_file)],
                 ["calibrate", "--base", str(vehicle_file), "--out", str(tmp_path / "w.toml"), "--parameters", "a"]):
        assert main([*args, "--current-sign", "discharge-negative", "--window", f"{longest:g}",
                     "--measured", *map(str, csv_runs)]) == 2
        err = capsys.readouterr().err
        assert f"window_s = {longest:g} s is longer than measured run" in err and "allowed: above 0 s up to" in err
        assert err.count("\n") == 1


def test_measured_run_repair_fills_the_electrical_columns(runs, tmp_path, capsys):
    from tractive.cli.main import main

    run = runs[0]
    path = write_run(run, tmp_path / "logged.csv")
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    k = 101  # data row k is file line k + 1
    cells = lines[k + 1].split(",")
    cells[header.index("battery_current_a")] = "nan"
    cells[header.index("battery_voltage_v")] = ""
    lines[k + 1] = ",".join(cells)
    lines.insert(k + 2, lines[k + 2])  # a repeated sample
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InvalidInputError, match="--repair"):
        read_measured_csv(path)
    fixed = read_measured_csv(path, repair=True)
    np.testing.assert_array_equal(fixed.time_s, run.time_s)
    keep = np.arange(run.time_s.size) != k
    # (the file holds 12 significant digits)
    np.testing.assert_allclose(fixed.battery_current_a[keep], run.battery_current_a[keep], rtol=1e-11, atol=1e-9)
    # 1 Hz samples: the filled value is the mean of its neighbours
    assert fixed.battery_current_a[k] == pytest.approx(0.5 * (run.battery_current_a[k - 1] + run.battery_current_a[k + 1]))
    assert fixed.battery_voltage_v[k] == pytest.approx(0.5 * (run.battery_voltage_v[k - 1] + run.battery_voltage_v[k + 1]))
    assert "filled 1 missing value(s) of 'battery_current_a'" in fixed.source and "merged 1 row(s)" in fixed.source
    # the commands say on stderr what they changed
    car = tmp_path / "car.toml"
    load_vehicle("chevrolet_bolt_2017").write_toml(car)
    assert main(["validate", "--vehicle", str(car), "--measured", str(path), "--repair"]) == 0
    captured = capsys.readouterr()
    assert "note: " in captured.err and "filled 1 missing value(s)" in captured.err and "|energy error|" in captured.out


# -- thermal models in the calibration ------------------------------------------------------------

THERMAL_TRUE = {"cabin.conductance_w_per_k": 120.0, "cabin.solar_load_w": 250.0, "cabin.initial_offset_k": 4.0,
                "hvac.ac_carnot_fraction": 0.08, "warm_up.rolling_resistance_temperature_coefficient_per_k": 0.012,
                "regen.max_deceleration_m_per_s2": 1.0, "regen.fade_speed_m_per_s": 4.5, "regen.max_fraction": 0.8}
THERMAL_START = {"cabin.conductance_w_per_k": 90.0, "cabin.solar_load_w": 100.0, "cabin.initial_offset_k": 0.0,
                 "hvac.ac_carnot_fraction": 0.167, "warm_up.rolling_resistance_temperature_coefficient_per_k": 0.008}


def synthetic_thermal_run(vehicle, cycle, rng, noise=0.01) -> MeasuredRun:
    """A logged run with its ambient temperature and the HVAC's power (exact), noisy current."""
    ts = simulate(vehicle, cycle).timeseries
    h = np.diff(ts["time_s"].to_numpy())
    power = sample_power_w(ts["battery_power_w"].to_numpy()[1:], h)
    volts = sample_power_w(ts["battery_voltage_v"].to_numpy()[1:], h)
    current = power / volts * (1.0 + noise * rng.standard_normal(power.size))
    hvac = sample_power_w(ts["hvac_power_w"].to_numpy()[1:], h)
    return MeasuredRun(cycle.name, ts["time_s"], ts["speed_m_per_s"], volts, current,
                       ambient_temperature_c=cycle.ambient_temperature_c, hvac_power_w=hvac)


@pytest.fixture(scope="module")
def thermal_truth():
    from tractive.vehicle.params import with_thermal_defaults

    return with_thermal_defaults(road_load_form(load_vehicle("bmw_i3_60ah_2014")))[0].replace(**THERMAL_TRUE)


@pytest.fixture(scope="module")
def thermal_runs(thermal_truth):
    rng = np.random.default_rng(7)
    cycles = [DriveCycle("udds_cold", *_cycle_arrays("udds"), ambient_temperature_c=-5.0),
              DriveCycle("hwfet_mild", *_cycle_arrays("hwfet"), ambient_temperature_c=8.0),
              DriveCycle("udds_hot", *_cycle_arrays("udds"), ambient_temperature_c=33.0),
              DriveCycle("hwfet_hot", *_cycle_arrays("hwfet"), ambient_temperature_c=30.0)]
    return [synthetic_thermal_run(thermal_truth, c, rng) for c in cycles]


def _cycle_arrays(name):
    c = load_cycle(name)
    return c.time_s, c.speed_m_per_s


def test_hvac_fit_recovers_the_cabin_from_logged_hvac_power(thermal_truth, thermal_runs):
    from tractive.studies.calibrate import fit_hvac

    start = thermal_truth.replace(**{k: v for k, v in THERMAL_START.items() if k.startswith(("cabin", "hvac"))})
    keys = ("cabin.conductance_w_per_k", "cabin.solar_load_w", "cabin.initial_offset_k", "hvac.ac_carnot_fraction")
    fitted, report = fit_hvac(thermal_runs, start, parameters=keys)
    for key in keys:
        assert report["parameters"][key]["value"] == pytest.approx(THERMAL_TRUE[key], rel=1e-3, abs=1e-3), key
    for r in report["runs"]:
        assert r["hvac_energy_fitted_j"] == pytest.approx(r["hvac_energy_logged_j"], rel=1e-4)


def test_hvac_fit_by_default_fits_the_conductance_and_the_ac(thermal_truth, thermal_runs):
    from tractive.studies.calibrate import DEFAULT_HVAC_PARAMETERS, fit_hvac

    assert DEFAULT_HVAC_PARAMETERS == ("cabin.conductance_w_per_k", "hvac.ac_carnot_fraction")
    start = thermal_truth.replace(**{"cabin.conductance_w_per_k": 90.0, "hvac.ac_carnot_fraction": 0.167})
    fitted, report = fit_hvac(thermal_runs, start)
    assert set(report["parameters"]) == set(DEFAULT_HVAC_PARAMETERS)
    for key in DEFAULT_HVAC_PARAMETERS:
        assert report["parameters"][key]["value"] == pytest.approx(THERMAL_TRUE[key], rel=1e-3), key
    assert fitted.cabin.solar_load_w == 250.0 and fitted.cabin.initial_offset_k == 4.0  # held


def test_thermal_parameters_join_the_fit_to_battery_energy(thermal_truth, thermal_runs):
    keys = ["a", "c", "aux", "tyre_cold", "ac_cop", "cabin_ua"]
    start = {k: THERMAL_START[k] for k in ("cabin.conductance_w_per_k", "hvac.ac_carnot_fraction",
                                           "warm_up.rolling_resistance_temperature_coefficient_per_k")}
    base = thermal_truth.replace(**start, **{"road_load.a_n": 70.0, "auxiliary.power_w": 150.0})
    cal = calibrate(thermal_runs, base, parameters=keys)
    p = cal.report["parameters"]
    for key in ("warm_up.rolling_resistance_temperature_coefficient_per_k", "hvac.ac_carnot_fraction",
                "cabin.conductance_w_per_k"):
        assert abs(p[key]["value"] - THERMAL_TRUE[key]) < 3 * p[key]["std_error"] + 1e-9, key
        assert p[key]["std_error"] < 0.25 * THERMAL_TRUE[key], key


def test_cold_road_coefficient_is_recovered(thermal_truth):
    """A car whose rolling resistance rises by 1.2 % per kelvin below 20 degC (not warming up): the
    default thermal parameter recovers it from runs at several ambient temperatures."""
    truth = thermal_truth.replace(**{"warm_up.cold_road_coefficient_per_k": 0.012})
    rng = np.random.default_rng(11)
    cycles = [DriveCycle("udds_cold", *_cycle_arrays("udds"), ambient_temperature_c=-5.0),
              DriveCycle("hwfet_cool", *_cycle_arrays("hwfet"), ambient_temperature_c=5.0),
              DriveCycle("udds_mild", *_cycle_arrays("udds"), ambient_temperature_c=20.0),
              DriveCycle("hwfet_hot", *_cycle_arrays("hwfet"), ambient_temperature_c=30.0)]
    runs = [synthetic_thermal_run(truth, c, rng) for c in cycles]
    base = truth.replace(**{"warm_up.cold_road_coefficient_per_k": 0.0, "road_load.a_n": 70.0})
    cal = calibrate(runs, base, parameters=["a", "c", "aux", "cold_road"])
    p = cal.report["parameters"]["warm_up.cold_road_coefficient_per_k"]
    assert abs(p["value"] - 0.012) < 3 * p["std_error"] and p["std_error"] < 0.002


def test_hvac_first_then_the_rest(thermal_truth, thermal_runs):
    base = thermal_truth.replace(**{k: THERMAL_START[k] for k in ("cabin.conductance_w_per_k", "hvac.ac_carnot_fraction",
                                                                  "warm_up.rolling_resistance_temperature_coefficient_per_k")})
    cal = calibrate(thermal_runs, base, hvac_first=True)
    hv = cal.report["hvac_fit"]["parameters"]
    assert hv["cabin.conductance_w_per_k"]["value"] == pytest.approx(120.0, rel=2e-3)
    assert "cabin.conductance_w_per_k" not in cal.report["parameters"]
    assert cal.vehicle.cabin.conductance_w_per_k == pytest.approx(120.0, rel=2e-3)
    # every parameter of the first fit is held in the second (the A/C COP is also a default thermal
    # parameter of the fit to battery energy, and is not fitted twice)
    assert "hvac.ac_carnot_fraction" in hv
    for key, entry in hv.items():
        assert key not in cal.report["parameters"], key
        assert PARAMETERS[key].value(cal.vehicle) == pytest.approx(entry["value"], rel=1e-12), key
    text = format_report(cal.report)
    assert "HVAC model fitted to the logged HVAC power first" in text


def test_thermal_tables_are_added_when_the_runs_span_ambient_temperatures(thermal_runs):
    base = road_load_form(load_vehicle("bmw_i3_60ah_2014"))
    cal = calibrate(thermal_runs, base, parameters=["a", "c", "aux", "tyre_cold"])
    assert cal.vehicle.cabin is not None and cal.vehicle.warm_up is not None
    assert any("added with their documented defaults" in n for n in cal.report["notes"])
    assert "warm_up.rolling_resistance_temperature_coefficient_per_k" in cal.report["parameters"]
    plain = calibrate(thermal_runs, base, parameters=["a", "c", "aux"], thermal=False)
    assert plain.vehicle.cabin is None and plain.vehicle.warm_up is None
    # one temperature for all runs: no thermal tables unless asked for
    same = [r for r in thermal_runs if r.name.endswith("hot")]
    assert calibrate(same, base, parameters=["a", "c", "aux"]).vehicle.cabin is None


def test_thermal_calibration_bad_input(thermal_runs, runs):
    base = road_load_form(load_vehicle("bmw_i3_60ah_2014"))
    with pytest.raises(InvalidInputError, match=r"needs a base vehicle with a \[cabin\] table"):
        calibrate(thermal_runs, base, parameters=["a", "cabin_ua"], thermal=False)
    with pytest.raises(InvalidInputError, match="hvac_first fits the base vehicle's HVAC model"):
        calibrate(thermal_runs, base, hvac_first=True, thermal=False)
    with pytest.raises(InvalidInputError, match="needs runs that log the HVAC"):
        calibrate(runs, load_vehicle("chevrolet_bolt_2017").replace(**{"cabin.occupant_load_w": 70.0, "hvac.heater": "ptc"}),
                  hvac_first=True)
    with pytest.raises(InvalidInputError, match="thermal must be True, False or None"):
        calibrate(thermal_runs, base, thermal="yes")


def test_read_measured_csv_reads_the_hvac_columns(tmp_path, runs):
    run = runs[0]
    n = run.time_s.size
    frame = pd.DataFrame({"time_s": run.time_s, "speed_m_per_s": run.speed_m_per_s, "battery_voltage_v": run.battery_voltage_v,
                          "battery_current_a": run.battery_current_a, "heating_power_w": np.full(n, 1000.0),
                          "aircon_power_w": np.linspace(0.0, 200.0, n)})
    frame.to_csv(tmp_path / "hvac.csv", index=False)
    r = read_measured_csv(tmp_path / "hvac.csv")
    np.testing.assert_allclose(r.hvac_power_w, 1000.0 + np.linspace(0.0, 200.0, n))
    frame.assign(hvac_power_w=1.0).to_csv(tmp_path / "both.csv", index=False)
    with pytest.raises(InvalidInputError, match="give hvac_power_w or heating_power_w/aircon_power_w, not both"):
        read_measured_csv(tmp_path / "both.csv")
    frame.assign(heating_power_w=-5.0).to_csv(tmp_path / "neg.csv", index=False)
    with pytest.raises(InvalidInputError, match="heating_power_w = -5 W .* out of range"):
        read_measured_csv(tmp_path / "neg.csv")
    with pytest.raises(InvalidInputError, match="hvac_power_w"):
        MeasuredRun("x", run.time_s, run.speed_m_per_s, run.battery_voltage_v, run.battery_current_a,
                    hvac_power_w=np.full(n, np.nan))


def test_calibrate_command_thermal_options(thermal_runs, tmp_path, capsys):
    from tractive.cli.main import main

    paths = []
    for r in thermal_runs:
        frame = pd.DataFrame({"time_s": r.time_s, "speed_m_per_s": r.speed_m_per_s, "battery_voltage_v": r.battery_voltage_v,
                              "battery_current_a": r.battery_current_a, "ambient_temperature_c": r.ambient_temperature_c,
                              "hvac_power_w": r.hvac_power_w})
        frame.to_csv(tmp_path / f"{r.name}.csv", index=False, float_format="%.12g")
        paths += ["--measured", str(tmp_path / f"{r.name}.csv")]
    assert main(["calibrate", *paths, "--base", "bmw_i3_60ah_2014", "--out", str(tmp_path / "a.toml"),
                 "--parameters", "a,c,aux,tyre_cold", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert "warm_up.rolling_resistance_temperature_coefficient_per_k" in report["parameters"]
    assert "[warm_up]" in (tmp_path / "a.toml").read_text()
    assert main(["calibrate", *paths, "--base", "bmw_i3_60ah_2014", "--out", str(tmp_path / "b.toml"),
                 "--parameters", "a,c,aux", "--no-thermal"]) == 0
    assert "[cabin]" not in (tmp_path / "b.toml").read_text()
    capsys.readouterr()
    assert main(["calibrate", *paths, "--base", "bmw_i3_60ah_2014", "--out", str(tmp_path / "c.toml"),
                 "--parameters", "a,c,aux", "--hvac-first", "--no-thermal"]) == 2
    err = capsys.readouterr().err
    assert "hvac_first fits the base vehicle's HVAC model" in err and err.count("\n") == 1


# -- priors (a maximum a posteriori fit) ----------------------------------------------------------


def test_a_prior_moves_the_fit_as_a_gaussian_update(true_vehicle, runs):
    """One prior on C: with the data-only fit's classical variance V of C, the fit moves from the data's
    estimate c_d towards the prior's centre c_0 by the gain V / (V + sigma^2), as the linear-Gaussian
    update of a second, independent measurement of C says."""
    keys = ["road_load.a_n", "road_load.c_n_per_m2_per_s2", "body.mass_kg", "auxiliary.power_w"]
    base = perturbed_base(true_vehicle, keys)
    data = calibrate(runs, base, parameters=keys, priors={})
    c_d = data.report["parameters"]["road_load.c_n_per_m2_per_s2"]["value"]
    var = data.report["parameters"]["road_load.c_n_per_m2_per_s2"]["std_error_classical"] ** 2
    c_0 = base.road_load.c_n_per_m2_per_s2
    for relative in (0.005, 0.02, 0.05):
        sigma = relative * c_0
        cal = calibrate(runs, base, parameters=keys, priors={"c": relative})
        expected = c_d + (c_0 - c_d) * var / (var + sigma**2)
        assert abs(expected - c_d) > 1e-4  # the update is to be seen, not within the tolerance
        assert cal.vehicle.road_load.c_n_per_m2_per_s2 == pytest.approx(expected, abs=0.03 * abs(expected - c_d)), \
            relative
        assert cal.report["priors"] == {"road_load.c_n_per_m2_per_s2": {"relative_sigma": relative, "centre": c_0}}
        assert any(n.startswith("priors (maximum a posteriori fit)") for n in cal.report["notes"])
        if relative == 0.05:  # the default: C within 5 % of the base
            default = calibrate(runs, base, parameters=keys)
            assert default.vehicle == cal.vehicle and default.report["priors"] == cal.report["priors"]
    # a very narrow prior holds C at the base; without priors the fit is the data's
    held = calibrate(runs, base, parameters=keys, priors={"road_load.c_n_per_m2_per_s2": 1e-5})
    assert held.vehicle.road_load.c_n_per_m2_per_s2 == pytest.approx(c_0, rel=1e-4)
    assert data.report["priors"] == {}
    assert not any(n.startswith("priors") for n in data.report["notes"])


def test_the_default_prior_goes_with_c(true_vehicle, runs):
    """The default prior is on C only when C is fitted; a base with C = 0 gets none, and says so."""
    keys = ["road_load.a_n", "auxiliary.power_w"]
    assert calibrate(runs, perturbed_base(true_vehicle, keys), parameters=keys).report["priors"] == {}
    keys = ["road_load.a_n", "road_load.c_n_per_m2_per_s2", "auxiliary.power_w"]
    base = perturbed_base(true_vehicle, keys).replace(**{"road_load.c_n_per_m2_per_s2": 0.0})
    cal = calibrate(runs, base, parameters=keys)
    assert cal.report["priors"] == {}
    assert "no default prior on road_load.c_n_per_m2_per_s2: the base's value is 0" in cal.report["notes"]


def test_bad_priors_are_refused(true_vehicle, runs):
    keys = ["road_load.a_n", "road_load.c_n_per_m2_per_s2", "auxiliary.power_w"]
    base = perturbed_base(true_vehicle, keys)
    for priors, message in [({"mass": 0.1}, "not among the fitted parameters"),
                            ({"c": 0.0}, "prior sigma of road_load.c_n_per_m2_per_s2"),
                            ({"c": float("nan")}, "prior sigma"),
                            ({"c": "0.1"}, "prior sigma"),
                            ({"drag": 0.1}, "unknown calibration parameter"),
                            ([("c", 0.1)], "priors must be a mapping"),
                            ({"c": 0.1, "road_load.c_n_per_m2_per_s2": 0.2}, "given twice")]:
        with pytest.raises(InvalidInputError, match=message):
            calibrate(runs, base, parameters=keys, priors=priors)
    with pytest.raises(InvalidInputError, match="base's value is 0"):
        calibrate(runs, base.replace(**{"auxiliary.power_w": 0.0}), parameters=keys, priors={"aux": 0.1})


def test_calibrate_command_line_prior(true_vehicle, csv_runs, tmp_path, capsys):
    from tractive.cli.main import main

    base_file = tmp_path / "base.toml"
    perturbed_base(true_vehicle, ["road_load.c_n_per_m2_per_s2"]).write_toml(base_file)
    out = tmp_path / "fitted.toml"
    args = ["calibrate", "--measured", *[str(p) for p in csv_runs], "--base", str(base_file), "--out", str(out),
            "--current-sign", "discharge-negative", "--parameters", "a,c,aux", "--force"]
    assert main([*args, "--prior", "c=0.05", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["priors"] == {"road_load.c_n_per_m2_per_s2": {"relative_sigma": 0.05, "centre": 0.35}}
    for bad, message in [("c", "expected KEY=NUMBER (e.g. c=0.05)"), ("c=abc", "expected KEY=NUMBER"), ("=0.1", "expected KEY=NUMBER")]:
        assert main([*args, "--prior", bad]) == 2, bad
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, (bad, err)
    assert main([*args, "--prior", "c=0.1", "--prior", "c=0.2"]) == 2
    assert "given twice" in capsys.readouterr().err
    # without --prior the default (C within 5 %); --no-prior none; both at once refused
    assert main([*args, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["priors"] == report["priors"]
    assert main([*args, "--no-prior", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["priors"] == {}
    assert main([*args, "--no-prior", "--prior", "c=0.05"]) == 2
    assert "--no-prior and --prior contradict" in capsys.readouterr().err


def test_the_cold_road_is_fitted_only_on_runs_that_come_cold_enough(thermal_truth, thermal_runs):
    """The cold road acts below its reference (20 degC): by default it is fitted only when a run's mean
    ambient is THERMAL_SPAN_K below that, else held at the base's value, and the notes say so."""
    from tractive.studies.calibrate import THERMAL_SPAN_K

    base = thermal_truth.replace(**{"road_load.a_n": 70.0})
    warm = [r for r in thermal_runs if r.name.endswith("hot")]  # 30 and 33 degC: a span, none cold
    mild = DriveCycle("udds_mild", *_cycle_arrays("udds"), ambient_temperature_c=20.0 - THERMAL_SPAN_K + 0.5)
    runs = warm + [synthetic_thermal_run(thermal_truth, mild, np.random.default_rng(3))]
    cal = calibrate(runs, base)
    key = "warm_up.cold_road_coefficient_per_k"
    assert key not in cal.report["parameters"]
    assert cal.vehicle.warm_up.cold_road_coefficient_per_k == base.warm_up.cold_road_coefficient_per_k
    assert any(n.startswith(f"held at the base's value: {key} (it acts below 20 degC; the coldest run's mean ambient, "
                            "15.5 degC") for n in cal.report["notes"])
    # a run 5 K or more below the reference: fitted
    assert key in calibrate(thermal_runs, base).report["parameters"]
