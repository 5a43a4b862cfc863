import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tractive.errors import InfeasibleDemandError, InvalidInputError
from tractive.paper.drivetrain import operating_mode, simulate_drivetrain, speed_torque_quadrant, trapezoid_j
from tractive.paper.profiles import BreakpointTable, time_grid
from tractive.paper.scenarios import get_scenario
from tractive.vehicle.presets import load_vehicle

PAPER = load_vehicle("mercedes_c_class_paper")

LOSS_KEYS = ("battery_internal_loss_j", "motor_copper_loss_j")


@pytest.fixture(scope="module")
def paper_pi():
    return get_scenario("paper").run()


@pytest.fixture(scope="module")
def paper_exact():
    return get_scenario("paper").run(gain="exact")


def test_ledger_balances_to_rounding_with_the_exact_gain(paper_exact):
    # With the closed-form gain every sample satisfies E I_L = V_L I_L + R I_L^2 and
    # V_H I_H = T w + Ra I^2 + L I dI/dt exactly, and every term is integrated by the same linear
    # quadrature: the residual is floating-point rounding only (about 1e-16 per operation on ~1e4
    # samples), so 1e-10 of the throughput is a strict bound.
    ledger = paper_exact.ledger
    assert abs(ledger.residual_j) < 1e-10 * ledger.throughput_j
    assert abs(paper_exact.summary["converter_loss_j"]) < 1e-10 * ledger.throughput_j


def test_pi_residual_is_the_loops_error_energy(paper_pi):
    # E I_L - R I_L^2 - V_L I_L = -I_L * B_err at every sample, so the ledger residual must equal
    # the integral of -I_L B_err, up to rounding.
    ts = paper_pi.timeseries
    expected = trapezoid_j(ts.time_s, -ts.battery_current_a * ts.battery_voltage_error_v)
    assert paper_pi.ledger.residual_j == pytest.approx(expected, rel=1e-9, abs=1e-6)


def test_pi_residual_is_small(paper_pi):
    # After start-up the loop's error stays near 1 V against a 200 V EMF, so the energy it leaves
    # unaccounted for is of order 1/200 = 0.5 % of the battery's throughput: bound it there.
    s = paper_pi.summary
    assert abs(s["energy_balance_residual_relative"]) < 0.005


def test_losses_are_never_negative(paper_pi):
    for key in LOSS_KEYS:
        assert paper_pi.summary[key] >= 0.0
    assert abs(paper_pi.summary["converter_loss_j"]) < 1e-6


def test_regeneration_charges_the_battery(paper_pi):
    ts = paper_pi.timeseries
    regen = (ts["mode"] == "regenerating").to_numpy()
    i_l = ts["battery_current_a"].to_numpy()
    soc = ts["soc"].to_numpy()
    # the motor current reverses with the torque; the battery current reverses when the shaft power
    # returned exceeds the copper loss, and the SOC then rises
    assert np.all(ts["motor_current_a"].to_numpy()[regen] < 0)
    charging = i_l[1:] < 0
    assert charging.sum() > 0.8 * regen.sum()
    assert np.all(np.diff(soc)[charging & (i_l[:-1] < 0)] > 0)
    assert paper_pi.summary["battery_regen_energy_j"] > 0


def test_time_step_convergence():
    # Halving the step changes the converged figures only at second order (trapezoid) and the
    # PI loop's tracking at first order of h * rate; 10 ms against 1 ms agrees to 0.1 %.
    coarse = get_scenario("paper").run(time_step_s=0.01).summary
    fine = get_scenario("paper").run(time_step_s=0.001).summary
    for key in ("converter_gain_mean", "battery_chemical_energy_j", "motor_shaft_energy_motoring_j",
                "battery_internal_loss_j"):
        assert coarse[key] == pytest.approx(fine[key], rel=1e-3)


def test_infeasible_demand_is_reported_with_time():
    weak = PAPER.replace(**{"battery.internal_resistance_ohm": 0.2})  # E^2/4R = 50 kW < 77 kW peak
    with pytest.raises(InfeasibleDemandError, match=r"exceeds what the battery can deliver.*limit of E_B\^2/\(4 R_B\) = 50.0 kW"):
        get_scenario("paper").run(vehicle=weak)


@pytest.mark.parametrize("changes, message", [
    ({"motor.type": "constant_efficiency", "motor.efficiency": 0.9}, "needs motor.type = 'pmdc'"),
    ({"battery.emf_v": None, "battery.ocv_soc": [0.0, 1.0], "battery.ocv_v": [190.0, 210.0]}, "constant EMF"),
    ({"controller": None}, "needs the PI loop's gains"),
])
def test_vehicles_without_the_papers_drivetrain_are_refused(changes, message):
    data = PAPER.to_dict()
    for key, value in changes.items():
        section, _, field = key.partition(".")
        if not field:
            data.pop(section)
        elif value is None:
            data[section].pop(field)
        else:
            data[section][field] = value
    from tractive.vehicle.params import vehicle_from_dict

    with pytest.raises(InvalidInputError, match=message):
        get_scenario("paper").run(vehicle=vehicle_from_dict(data))


@pytest.mark.parametrize(
    "t, w, tq, message",
    [
        ([0, 1, 2], [0, np.nan, 1], [0, 1, 1], "speed_rad_per_s contains a non-finite value"),
        ([0, 1, 2], [0, 1], [0, 1, 1], "equal lengths"),
        ([0, 2, 1], [0, 1, 1], [0, 1, 1], "strictly increasing"),
        ([0], [0], [0], "at least 2"),
    ],
)
def test_bad_demand(t, w, tq, message):
    with pytest.raises(InvalidInputError, match=message):
        simulate_drivetrain(t, w, tq, PAPER)


def test_unknown_gain_method():
    with pytest.raises(InvalidInputError, match="gain must be 'pi' or 'exact'"):
        simulate_drivetrain([0, 1], [0, 1], [0, 1], PAPER, gain="fast")


def test_modes_and_quadrants():
    p = np.array([0.0, 5.0, -5.0, 1e-15])
    assert list(operating_mode(p)) == ["idle", "motoring", "regenerating", "idle"]
    q = speed_torque_quadrant([1, 1, -1, -1, 0, 1], [1, -1, -1, 1, 1, 0])
    assert list(q) == [1, 2, 3, 4, 0, 0]


def test_four_quadrant_scenario_visits_every_quadrant():
    r = get_scenario("four-quadrant").run()
    ts = r.timeseries
    assert set(ts["quadrant"].unique()) >= {1, 2, 3, 4}
    k = ts["converter_gain"].to_numpy()
    w = ts["motor_speed_rad_per_s"].to_numpy()
    assert np.all(k[w < -1.0] < 0)  # converter polarity follows the direction
    # regeneration charges the battery in forward braking (Q2) and reverse braking (Q4)
    i_l = ts["battery_current_a"].to_numpy()
    for quadrant in (2, 4):
        assert (i_l[ts["quadrant"].to_numpy() == quadrant] < 0).any()
    exact = get_scenario("four-quadrant").run(gain="exact")
    assert abs(exact.ledger.residual_j) < 1e-10 * exact.ledger.throughput_j


tables = st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=8)


@settings(max_examples=40, deadline=None)
@given(
    speeds=tables,
    torques=tables,
    km=st.floats(0.5, 5.0),
    ra=st.floats(0.0, 0.5),
    la=st.floats(0.0, 0.02),
    emf=st.floats(100.0, 800.0),
    r_b=st.floats(0.005, 0.2),
)
def test_random_drivetrains_balance_and_stay_physical(speeds, torques, km, ra, la, emf, r_b):
    dt = PAPER.replace(**{"motor.motor_constant_v_s_per_rad": km, "motor.armature_resistance_ohm": ra,
                          "motor.armature_inductance_h": la, "battery.emf_v": emf, "battery.internal_resistance_ohm": r_b,
                          "battery.capacity_ah": 50.0, "controller.proportional_gain_per_v": 1e-4,
                          "controller.integral_gain_per_v_s": 0.05})
    n = min(len(speeds), len(torques))
    times = np.linspace(0.0, 30.0, n)
    t = time_grid(0.0, 30.0, 0.05)
    # scale so that the electrical demand stays within half the battery's limit
    w = BreakpointTable("speed", "rad/s", times, np.array(speeds[:n]) * 300.0)(t)
    tq = BreakpointTable("torque", "N m", times, np.array(torques[:n]) * 300.0)(t)
    p_max = float(np.max(np.abs(w * tq))) + 1e-9
    scale = min(1.0, np.sqrt(0.25 * emf**2 / (4 * r_b) / p_max))
    w, tq = w * scale, tq * scale
    try:
        exact = simulate_drivetrain(t, w, tq, dt, gain="exact")
    except InfeasibleDemandError:
        return  # copper loss or the inductor term pushed the demand past the limit: reported, fine
    led = exact.ledger
    assert abs(led.residual_j) <= 1e-9 * max(led.throughput_j, 1.0)
    for key in LOSS_KEYS:
        assert exact.summary[key] >= 0.0
    pi = simulate_drivetrain(t, w, tq, dt)
    assert np.isfinite(pi.timeseries.select_dtypes("number").to_numpy()).all()


def test_a_keyword_typo_names_the_parameter():
    from tractive.paper.drivetrain import simulate_drivetrain

    with pytest.raises(TypeError, match=r"'torque_nm' \(did you mean 'torque_n_m'\?\)"):
        simulate_drivetrain([0.0, 1.0], [0.0, 1.0], torque_nm=[0.0, 1.0], vehicle=None)
