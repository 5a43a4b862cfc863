"""The paper's case (Ramasamy et al., section 4) against what the paper reports."""

import numpy as np
import pytest
from scipy import integrate

from tractive import run_paper
from tractive.errors import InvalidInputError
from tractive.paper.scenarios import get_scenario, list_scenarios

KWH = 3.6e6

# The paper's lookup tables, written out here so that the reference energy is independent of the
# package's own tables.
SPEED_T, SPEED_RPM = [0, 20, 50, 85, 100], [0, 2000, 5000, 1000, 2000]
TORQUE_T, TORQUE_NM = [0, 10, 20, 40, 55, 80, 100], [0, 550, 330, 160, -220, 130, 0]


def _shaft_power_w(t):
    return np.interp(t, TORQUE_T, TORQUE_NM) * np.interp(t, SPEED_T, SPEED_RPM) * 2 * np.pi / 60


def _reference_shaft_energy_j():
    # T(t) w(t) is quadratic between breakpoints; integrate each piece with quad, splitting at the
    # torque's zero crossings so that motoring and regeneration are separated exactly.
    zeros = [40 + 15 * 160 / 380, 55 + 25 * 220 / 350]
    edges = sorted(set(SPEED_T) | set(TORQUE_T) | set(zeros))
    pos = neg = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        e, _ = integrate.quad(_shaft_power_w, a, b, epsabs=0, epsrel=1e-12)
        if e >= 0:
            pos += e
        else:
            neg += e
    return pos, neg


@pytest.fixture(scope="module")
def result():
    return run_paper()


def test_reference_integration_gives_the_documented_figures():
    pos, neg = _reference_shaft_energy_j()
    assert pos / KWH == pytest.approx(0.797, abs=5e-4)
    assert neg / KWH == pytest.approx(-0.324, abs=5e-4)


def test_shaft_work_matches_the_tables(result):
    pos, neg = _reference_shaft_energy_j()
    s = result.summary
    # the issue asks for 1 %; the 10 ms trapezoid is in fact within 1e-4 of the exact integral
    assert s["motor_shaft_energy_motoring_j"] == pytest.approx(pos, rel=1e-2)
    assert s["motor_shaft_energy_regen_j"] == pytest.approx(neg, rel=1e-2)
    assert s["motor_shaft_energy_motoring_j"] == pytest.approx(pos, rel=1e-4)
    assert s["motor_shaft_energy_regen_j"] == pytest.approx(neg, rel=1e-4)


def test_mean_gain_is_four(result):
    # The paper reports an average K of 4.0, i.e. between 3.95 and 4.05 at its precision.
    assert abs(result.summary["converter_gain_mean"] - 4.0) < 0.05


def test_gain_rises_with_speed_demand(result):
    ts = result.timeseries
    r = np.corrcoef(ts["converter_gain"], ts["motor_speed_rad_per_s"])[0, 1]
    assert r > 0.99


def test_startup_transient_then_near_zero(result):
    ts = result.timeseries
    err = ts["battery_voltage_error_v"].to_numpy()
    # Fig. 7: about -200 V at t = 0 (V_H = I_H = 0 there, only L dI/dt, so E_calc is ~1 V)
    assert err[0] == pytest.approx(-200.0, abs=1.0)
    # "then close to zero": after the loop catches up, within 1 % of the 200 V EMF
    s = result.summary
    assert s["startup_transient_end_s"] < 0.5
    assert s["battery_voltage_error_settled_max_abs_v"] < 2.0


def test_error_sign_follows_the_demand(result):
    ts = result.timeseries
    settled = ts["time_s"].to_numpy() > result.summary["startup_transient_end_s"]
    err = ts["battery_voltage_error_v"].to_numpy()[settled]
    t = ts["time_s"].to_numpy()[settled]
    mode = ts["mode"].to_numpy()[settled]
    # the paper: positive while motoring (up to ~46 s), negative in regeneration
    assert np.all(err[(t < 46.0) & (mode == "motoring")] > 0)
    assert np.mean(err[mode == "regenerating"] < 0) > 0.8
    # the cause: an integrating loop lags a rising K* (error > 0) and a falling one (error < 0)
    k_star = ts["converter_gain_exact"].to_numpy()[settled]
    rising = np.gradient(k_star, t)
    clear = np.abs(rising) > 0.01
    assert np.mean(np.sign(err[clear]) == np.sign(rising[clear])) > 0.95


def test_pi_gain_agrees_with_closed_form_after_transient(result):
    ts = result.timeseries
    settled = ts["time_s"].to_numpy() > 1.0
    k = ts["converter_gain"].to_numpy()[settled]
    k_star = ts["converter_gain_exact"].to_numpy()[settled]
    # linearised, the gap is K* * err / E_B: with |err| < 2 V that is under 1 %
    assert np.max(np.abs(k - k_star) / k_star) < 0.01


def test_current_reverses_in_regeneration(result):
    ts = result.timeseries
    regen = ts["mode"] == "regenerating"
    assert (ts.loc[regen, "motor_current_a"] < 0).all()
    assert (ts.loc[ts["mode"] == "motoring", "motor_current_a"] > 0).all()
    # regeneration spans the torque's negative stretch, 46.3 s to 70.7 s
    t_regen = ts.loc[regen, "time_s"]
    assert t_regen.min() == pytest.approx(40 + 15 * 160 / 380, abs=0.011)
    assert t_regen.max() == pytest.approx(55 + 25 * 220 / 350, abs=0.011)


def test_scenarios_listed_and_unknown_refused():
    assert {"paper", "four-quadrant"} <= set(list_scenarios())
    with pytest.raises(InvalidInputError, match="unknown scenario 'papr' \\(did you mean 'paper'\\?\\)"):
        get_scenario("papr")


@pytest.mark.parametrize("step_s", [10.5, 50.0, 100.0, 1e9])
def test_a_time_step_longer_than_a_table_segment_is_refused(step_s):
    # at 50 s the samples fall where the torque table is 0: 0 kWh of shaft work against 0.797
    with pytest.raises(InvalidInputError, match=r"shortest segment of the motor torque table .*allowed: up to 10 s"):
        run_paper(time_step_s=step_s, gain="exact")


def test_the_longest_time_step_allowed_still_samples_every_segment():
    pos, _ = _reference_shaft_energy_j()
    s = run_paper(time_step_s=10.0, gain="exact").summary  # every breakpoint of the torque table is a sample
    assert s["motor_shaft_energy_motoring_j"] == pytest.approx(pos, rel=1e-2)


def test_road_load_of_the_c_class(result):
    # 100 km/h on the flat with the 1.25 m/s head wind: drag 1/2 1.225 2.2 0.26 (27.78+1.25)^2 and
    # rolling 0.013 1625 9.81, written out by hand
    v = 100 / 3.6
    expected = 0.5 * 1.225 * 2.2 * 0.26 * (v + 1.25) ** 2 + 0.013 * 1625 * 9.81
    assert result.summary["road_load_force_at_100_kmh_n"] == pytest.approx(expected, rel=1e-12)


def test_a_scenario_that_is_no_name_and_an_option_typo_are_named():
    from tractive.paper.scenarios import run_scenario

    for bad in (["paper"], None, 3):  # a list was a TypeError (unhashable) from the lookup
        with pytest.raises(InvalidInputError, match="scenario must be a name or a scenario TOML file"):
            get_scenario(bad)
    with pytest.raises(TypeError, match=r"'gian' \(did you mean 'gain'\?\); allowed: time_step_s, gain, vehicle"):
        run_scenario("paper", gian="exact")
    with pytest.raises(TypeError, match=r"'time_step' \(did you mean 'time_step_s'\?\)"):
        run_paper(time_step=0.1)


def test_every_summary_key_and_column_of_outputs_md_is_there_and_no_other():
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "outputs.md").read_text(encoding="utf-8")

    def rows(start, end):
        part = text[text.index(start):text.index(end)]
        return re.findall(r"^\| `([a-z][a-z0-9_]*)` \|", part, re.M)

    r = run_paper()
    assert set(r.summary) == set(rows("## `summary.json`", "## `timeseries.csv`"))
    assert list(r.timeseries.columns) == rows("## `timeseries.csv`", "## `ledger.csv`")  # in file order
    ledger = text[text.index("Rows, in order:"):text.index("## `parameters.json`")]
    assert [e.key for e in r.ledger.entries] + ["energy_balance_residual_j"] == re.findall(r"`([a-z_]+_j)`", ledger)
