"""Tests of tractive.cycles.csv on logged trips: the grade from a jittery altitude (jumps, standstill,
smoothing over distance, bound), positions, the ambient temperature, GPX tracks, and bad input.

Every trip here is synthetic, with a known altitude profile: the grade and the climbing energy are
checked against the analytic values.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tractive import InvalidInputError
from tractive.chain.simulate import simulate
from tractive.cli.main import main
from tractive.cycles import DriveCycle, concatenate, load_cycle, read_cycle_csv, read_measured_csv, write_cycle_csv
from tractive.cycles.csv import (ALTITUDE_JUMP_M, DEFAULT_GRADE_SMOOTHING_M, EARTH_RADIUS_M, MAX_ROAD_GRADE,
                                 haversine_m, read_gpx, repair_note)
from tractive.vehicle.presets import load_vehicle

SLOPE = 0.04  # rise over run of the synthetic hill


def trip(seed: int = 0, *, jitter_m: float = 0.3, stop_drift_m: float = 0.0, slope: float = SLOPE):
    """A 1 Hz trip of about 4 km: start at rest, drive, stop for 60 s, drive, stop; the altitude is a
    constant slope along the road plus uniform jitter (also while standing, and drifting by
    ``stop_drift_m`` during the middle stop). Returns the frame and the exact altitude profile."""
    rng = np.random.default_rng(seed)
    leg = np.concatenate([np.linspace(0, 15, 16), np.full(120, 15.0), np.linspace(15, 0, 16)])
    speed = np.concatenate([[0.0] * 5, leg, [0.0] * 60, leg * 0.8, [0.0] * 5])
    time = np.arange(speed.size, dtype=float)
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]))])
    # along the road: a rise of slope / sqrt(1 + slope^2) per metre (the grade angle is atan(slope))
    exact = 500.0 + math.sin(math.atan(slope)) * dist
    logged = exact + rng.uniform(-jitter_m, jitter_m, size=speed.size)
    stop = np.flatnonzero((speed == 0) & (time > 100) & (time < 300))
    logged[stop] += np.linspace(0.0, stop_drift_m, stop.size)
    logged[stop[-1] + 1:] += stop_drift_m  # the logger's offset stays after the stop
    frame = pd.DataFrame({"time_s": time, "speed_m_per_s": speed, "elevation_m": logged})
    return frame, exact


def write_frame(tmp_path: Path, frame: pd.DataFrame, name: str = "trip.csv") -> Path:
    p = tmp_path / name
    frame.to_csv(p, index=False)
    return p


def climb_m(cycle: DriveCycle, *, chain: bool = True) -> float:
    """Net climb: sin of each step's grade times its distance, summed. The chain takes a step's
    grade as the mean of its two samples'; the reader gives each interval's grade to the sample
    that starts it (``chain=False`` sums those)."""
    v, t, g = cycle.speed_m_per_s, cycle.time_s, cycle.grade_rad
    step = 0.5 * (g[1:] + g[:-1]) if chain else g[:-1]
    return float(np.sum(np.sin(step) * 0.5 * (v[1:] + v[:-1]) * np.diff(t)))


# -- grade from a jittery altitude ---------------------------------------------------------------


def test_constant_slope_with_jitter_gives_the_slope_and_its_climb(tmp_path):
    frame, exact = trip()
    c = read_cycle_csv(write_frame(tmp_path, frame))
    moving = c.speed_m_per_s > 0
    # jitter of +-0.3 m every 10-15 m, differenced sample by sample, is a grade of several per cent;
    # averaged over 150 m it is a fraction of one (within the last half-window, where the end's own
    # jitter is kept, up to 2 x 0.3 m / 75 m)
    np.testing.assert_allclose(np.tan(c.grade_rad[moving]), SLOPE, atol=2 * 0.3 / 75)
    raw = read_cycle_csv(write_frame(tmp_path, frame), grade_smoothing_m=5)
    assert np.abs(np.tan(raw.grade_rad[moving]) - SLOPE).max() > 0.03
    # the net climb is the logged one exactly (ends kept, no change at standstill here beyond jitter)
    standing = (frame.speed_m_per_s.to_numpy()[1:] < 0.1) & (frame.speed_m_per_s.to_numpy()[:-1] < 0.1)
    logged = frame.elevation_m.to_numpy()
    expected = logged[-1] - logged[0] - np.diff(logged)[standing].sum()
    assert climb_m(c, chain=False) == pytest.approx(expected, abs=1e-9)
    assert climb_m(c) == pytest.approx(expected, abs=0.1)  # the chain's mean of two samples: 0.05 m here
    assert abs(climb_m(c) - (exact[-1] - exact[0])) < 2 * 0.3 + 0.6 + 0.02  # jitter at the ends and stops
    assert "altitude averaged over 150 m of road" in c.source
    assert repair_note(c.source) is not None


def test_constant_slope_energy_matches_the_analytic_climb(tmp_path):
    frame, exact = trip(jitter_m=0.0)
    c = read_cycle_csv(write_frame(tmp_path, frame))
    vehicle = load_vehicle("chevrolet_bolt_2017")
    s = simulate(vehicle, c).summary
    m, g = vehicle.body.mass_kg, vehicle.ambient.gravity_m_per_s2
    assert s["grade_energy_j"] == pytest.approx(m * g * (exact[-1] - exact[0]), rel=1e-9)
    # the same as the exact grade given directly
    given = DriveCycle("given", c.time_s, c.speed_m_per_s, grade_rad=math.atan(SLOPE))
    s2 = simulate(vehicle, given).summary
    assert s["battery_terminal_energy_j"] == pytest.approx(s2["battery_terminal_energy_j"], rel=1e-9)


def test_altitude_change_at_standstill_is_ignored_and_reported(tmp_path):
    frame, _ = trip(jitter_m=0.0, slope=0.0, stop_drift_m=3.0)
    c = read_cycle_csv(write_frame(tmp_path, frame))
    np.testing.assert_allclose(c.grade_rad, 0.0, atol=1e-12)  # the 3 m drift while standing is no hill
    assert "ignored 3 m of altitude change (net +3 m)" in c.source


def test_a_100_m_spike_is_spread_to_a_small_bump_and_reported(tmp_path):
    frame, exact = trip(jitter_m=0.0)
    spiked = frame.copy()
    spiked.loc[50, "elevation_m"] += 100.0
    p = write_frame(tmp_path, spiked)
    for c in (read_cycle_csv(p), read_cycle_csv(p, repair=True)):  # the same with or without repair
        note = repair_note(c.source)
        assert "spread 2 altitude jump(s)" in note and "over 1000 m of road" in note and str(p) in note
        # the largest is the way up (100 m and the road's 0.6 m); the net is the road's climb over the
        # spike's two intervals (2 x 15 m x the slope), kept
        assert "largest +101 m between row 50 (line 51) and row 51 (line 52); net +1.2 m kept" in note
        # the spike's triangle (100 m high over 2 x 15 m of road, 1500 m^2) averaged over 1000 m of
        # road is a bump of at most 1.5 m on the road's profile; the road's own 1.2 m over those two
        # intervals is spread with it (off by at most half of it)
        v, g = c.speed_m_per_s, c.grade_rad
        z = np.concatenate([[0.0], np.cumsum(np.sin(g[:-1]) * 0.5 * (v[1:] + v[:-1]))])
        bump = z - (exact - exact[0])
        road = 2 * 15 * math.sin(math.atan(SLOPE))
        assert 1.0 < np.abs(bump).max() <= (1.5 + road / 2) * 1.001
        assert np.abs(np.tan(g)).max() < SLOPE + 0.03  # no steep grade left
        # the net climb is the road's exactly (the spike goes up and comes back)
        assert climb_m(c, chain=False) == pytest.approx(exact[-1] - exact[0], abs=1e-9)
    np.testing.assert_array_equal(read_cycle_csv(p).grade_rad, read_cycle_csv(p, repair=True).grade_rad)


def test_a_tunnel_step_is_spread_over_1000_m_and_its_climb_kept(tmp_path):
    # a logger that holds its altitude through a tunnel and finds it again 30 m higher at the far end
    frame, exact = trip(jitter_m=0.0, slope=0.0)
    moving = np.flatnonzero(frame.speed_m_per_s.to_numpy() == 15.0)
    k = moving[moving.size // 2]
    frame.loc[k + 1:, "elevation_m"] += 30.0
    c = read_cycle_csv(write_frame(tmp_path, frame))
    assert "spread 1 altitude jump(s)" in c.source and "net +30 m kept" in c.source
    assert climb_m(c, chain=False) == pytest.approx(30.0, abs=1e-9)
    # a ramp of 30 m over 1000 m of road centred on the jump: 3 % there, level beyond 500 m from it
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (c.speed_m_per_s[1:] + c.speed_m_per_s[:-1]))])
    at = 0.5 * (dist[k] + dist[k + 1])
    grade = np.tan(c.grade_rad[:-1])
    mid = 0.5 * (dist[1:] + dist[:-1])
    near = (np.abs(mid - at) < 500.0 - 75.0 - 15.0) & (np.diff(dist) > 0)
    far = (np.abs(mid - at) > 500.0 + 75.0 + 15.0) & (np.diff(dist) > 0)
    np.testing.assert_allclose(grade[near], 30.0 / 1000.0, rtol=1e-3)
    np.testing.assert_allclose(grade[far], 0.0, atol=1e-12)
    # through the command line, as a logged trip is predicted: it runs, and the note says what was done
    assert main(["simulate", "--vehicle", "bmw_i3_60ah_2014", "--cycle", str(tmp_path / "trip.csv"), "--json",
                 "--on-limit", "continue"]) == 0


def test_an_altitude_jump_at_standstill_is_ignored_as_standstill(tmp_path, capsys):
    # the logger's altitude jumps by 100 m while the car stands (a fix found again in a car park)
    frame, exact = trip(jitter_m=0.0)
    standing = frame.copy()
    standing.loc[2:, "elevation_m"] += 100.0
    c = read_cycle_csv(write_frame(tmp_path, standing, "standing.csv"))
    assert "ignored 100 m of altitude change (net +100 m) over 1 interval(s) at standstill" in c.source
    assert "altitude jump" not in c.source
    assert climb_m(c, chain=False) == pytest.approx(exact[-1] - exact[0], abs=1e-9)


def test_an_altitude_beyond_a_float_is_refused(tmp_path):
    text = "time_s,speed_m_per_s,elevation_m\n0,10,-1e308\n1,10,1e308\n2,10,0\n"
    (tmp_path / "huge.csv").write_text(text)
    with pytest.raises(InvalidInputError, match=r"elevation_m changes from -1e\+308 m at row 1 \(line 2\) .* beyond the range of a float"):
        read_cycle_csv(tmp_path / "huge.csv")


def test_a_speed_that_puts_the_profile_beyond_float_spacing_gives_no_warning(tmp_path):
    # found by the mutation campaign: at 1e30 m/s the reflected profile's knots coincide, and the
    # smoothing divided by zero (a RuntimeWarning on the user's terminal); the pane has no length
    path = tmp_path / "fast.csv"
    path.write_text("time_s,speed_m_per_s,elevation_m\n0,0,100\n1,1,100.5\n2,2,101\n3,1e30,102\n4,1,102.5\n5,0,103\n")
    cycle = read_cycle_csv(path)  # filterwarnings = error: a warning fails the test
    assert np.isfinite(cycle.grade_rad).all()


def test_grade_is_bounded_and_the_clipping_reported(tmp_path):
    # 8 m up over 20 m (40 %), a road nowhere; each step is below the jump threshold
    text = "time_s,speed_m_per_s,elevation_m\n0,10,0\n1,10,4\n2,10,8\n3,10,8\n4,10,8\n"
    c = read_cycle_csv(write_frame(tmp_path, pd.read_csv(__import__("io").StringIO(text))), grade_smoothing_m=0)
    assert np.tan(c.grade_rad).max() == pytest.approx(MAX_ROAD_GRADE, rel=1e-12)
    assert "clipped 2 of 5 samples to the steepest road grade (|grade| <= 30%)" in c.source


def test_grade_smoothing_option_is_checked(tmp_path):
    frame, _ = trip()
    p = write_frame(tmp_path, frame)
    with pytest.raises(InvalidInputError, match="grade_smoothing_m"):
        read_cycle_csv(p, grade_smoothing_m=-1.0)
    with pytest.raises(InvalidInputError, match="grade_smoothing_m"):
        read_cycle_csv(p, grade_smoothing_m=float("nan"))
    assert DEFAULT_GRADE_SMOOTHING_M == 150.0 and ALTITUDE_JUMP_M == 5.0


def test_measured_run_gets_the_same_grade(tmp_path):
    frame, _ = trip()
    frame["battery_voltage_v"] = 360.0
    frame["battery_current_a"] = 10.0
    frame["ambient_temperature_c"] = -7.0
    p = write_frame(tmp_path, frame)
    run = read_measured_csv(p, grade_smoothing_m=300)
    cyc = read_cycle_csv(p, grade_smoothing_m=300)
    np.testing.assert_array_equal(run.grade_rad, cyc.grade_rad)
    np.testing.assert_array_equal(run.ambient_temperature_c, np.full(frame.shape[0], -7.0))
    assert run.cycle.ambient_temperature_c is not None
    assert "averaged over 300 m" in run.source


# -- positions ------------------------------------------------------------------------------------


def northward(frame: pd.DataFrame, scale: float = 1.0) -> pd.DataFrame:
    """Positions along a meridian from 48 N 11.5 E at the trip's distance times ``scale``."""
    v = frame.speed_m_per_s.to_numpy()
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]))]) * scale
    out = frame.copy()
    out["latitude_deg"] = 48.0 + np.degrees(dist / EARTH_RADIUS_M)
    out["longitude_deg"] = 11.5
    return out


def test_haversine_along_a_meridian_and_a_parallel():
    lat = np.array([0.0, 1.0])
    assert haversine_m(lat, np.zeros(2))[0] == pytest.approx(EARTH_RADIUS_M * math.pi / 180, rel=1e-12)
    # along the parallel at 60 degrees, a short step is cos(60) of the equator's
    d = haversine_m(np.array([60.0, 60.0]), np.array([0.0, 0.001]))[0]
    assert d == pytest.approx(EARTH_RADIUS_M * math.radians(0.001) * 0.5, rel=1e-6)


def test_positions_are_checked_against_the_speed(tmp_path):
    frame, _ = trip()
    c = read_cycle_csv(write_frame(tmp_path, northward(frame)))
    assert "along the positions against" in c.source and "3.672 km from the speed (-0.0 %)" in c.source
    with pytest.raises(InvalidInputError, match="positions .* and the speed disagree"):
        read_cycle_csv(write_frame(tmp_path, northward(frame, scale=1 / 3.6), "kmh.csv"))
    only = northward(frame).drop(columns="longitude_deg")
    with pytest.raises(InvalidInputError, match="has 'latitude_deg' but no 'longitude_deg'"):
        read_cycle_csv(write_frame(tmp_path, only, "only.csv"))
    bad = northward(frame)
    bad.loc[7, "latitude_deg"] = 95.0
    with pytest.raises(InvalidInputError, match=r"latitude_deg 95 at row 8 \(line 9\) is not between -90 and 90"):
        read_cycle_csv(write_frame(tmp_path, bad, "bad.csv"))


def test_speed_from_positions_keeps_their_distance(tmp_path):
    frame, _ = trip(jitter_m=0.0)
    pos = northward(frame).drop(columns="speed_m_per_s")
    c = read_cycle_csv(write_frame(tmp_path, pos))
    lat = pos.latitude_deg.to_numpy()
    assert c.distance_m == pytest.approx(haversine_m(lat, np.full(lat.size, 11.5)).sum(), rel=1e-12)
    assert "speed from the positions" in c.source


# -- ambient temperature --------------------------------------------------------------------------


def test_ambient_column_is_read_and_checked(tmp_path):
    text = "time_s,speed_kmh,ambient_temperature_c\n0,0,-5\n1,10,-5.5\n2,0,-6\n"
    c = read_cycle_csv(write_frame(tmp_path, pd.read_csv(__import__("io").StringIO(text))))
    np.testing.assert_array_equal(c.ambient_temperature_c, [-5.0, -5.5, -6.0])
    p = tmp_path / "cold.csv"
    p.write_text("time_s,speed_kmh,ambient_temperature_c\n0,0,-5\n1,10,-300\n2,0,-6\n")
    with pytest.raises(InvalidInputError, match=r"ambient_temperature_c -300 degC at row 2 \(line 3\) is outside -60 to 60"):
        read_cycle_csv(p)
    # a short blank in the air temperature (a slowly varying channel) is filled from its neighbours
    # and reported, with or without repair; a long one, or one at an end, is refused
    p.write_text("time_s,speed_kmh,ambient_temperature_c\n0,0,-5\n1,10,nan\n2,0,-6\n")
    for filled in (read_cycle_csv(p), read_cycle_csv(p, repair=True)):
        np.testing.assert_array_equal(filled.ambient_temperature_c, [-5.0, -5.5, -6.0])
        assert "filled 1 missing value(s) of 'ambient_temperature_c'" in filled.source
        assert repair_note(filled.source) is not None
    rows = "".join(f"{t},10,{'' if 1 <= t <= 8 else -5}\n" for t in range(12))
    p.write_text("time_s,speed_kmh,ambient_temperature_c\n" + rows)
    with pytest.raises(InvalidInputError, match=r"'ambient_temperature_c' has no value for 9 s from row 1 .* longer "
                                                r"than the 5 s gap filled without --repair; give the values"):
        read_cycle_csv(p)
    p.write_text("time_s,speed_kmh,ambient_temperature_c\n0,0,\n1,10,-5\n2,0,-6\n")
    with pytest.raises(InvalidInputError, match=r"missing value in column 'ambient_temperature_c' at row 1 \(line 2\) "
                                                r"cannot be filled: no value before it"):
        read_cycle_csv(p)
    # the trace itself is not filled without repair
    p.write_text("time_s,speed_kmh,ambient_temperature_c\n0,0,-5\n1,,-5\n2,0,-6\n")
    with pytest.raises(InvalidInputError, match=r"empty cell in column 'speed_kmh' at row 2 .*--repair"):
        read_cycle_csv(p)


def test_drive_cycle_carries_the_ambient_temperature(tmp_path):
    udds = load_cycle("udds")
    assert udds.ambient_temperature_c is None
    cold = udds.with_ambient_temperature(-7.0)
    np.testing.assert_array_equal(cold.ambient_temperature_c, np.full(udds.n_samples, -7.0))
    assert cold != udds and cold == udds.with_ambient_temperature(-7)
    assert hash(cold) == hash(udds.with_ambient_temperature(-7.0))
    ramp = udds.with_ambient_temperature(np.linspace(0, 10, udds.n_samples))
    seg = ramp.segment(100, 200)
    np.testing.assert_array_equal(seg.ambient_temperature_c, ramp.ambient_temperature_c[100:201])
    twice = ramp.repeat(2)  # UDDS starts and ends at rest: one sample merged, keeping the first cycle's
    assert twice.n_samples == 2 * udds.n_samples - 1
    np.testing.assert_array_equal(twice.ambient_temperature_c[: udds.n_samples], ramp.ambient_temperature_c)
    np.testing.assert_array_equal(twice.ambient_temperature_c[udds.n_samples:], ramp.ambient_temperature_c[1:])
    joined = cold.concat(ramp)
    assert joined.ambient_temperature_c[0] == -7.0 and joined.ambient_temperature_c[-1] == 10.0
    assert ramp.resample(0.5).ambient_temperature_c[1] == pytest.approx(0.5 * (ramp.ambient_temperature_c[1]))
    with pytest.raises(InvalidInputError, match="has an ambient temperature and 'udds' has none"):
        concatenate([cold, udds])
    back = read_cycle_csv(write_cycle_csv(ramp, tmp_path / "ramp.csv"))
    np.testing.assert_array_equal(back.ambient_temperature_c, ramp.ambient_temperature_c)
    for bad, fragment in ((-300.0, "out of range; allowed: -60 to 60 degC"), (float("nan"), "not finite"),
                          (np.r_[np.full(10, 5.0), np.nan, np.full(udds.n_samples - 11, 5.0)], "at t = 10 s (index 10)")):
        with pytest.raises(InvalidInputError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
            udds.with_ambient_temperature(bad)


# -- bad logged input -----------------------------------------------------------------------------


def test_time_going_back_and_gaps(tmp_path):
    frame, _ = trip()
    back = frame.copy()
    back.loc[40, "time_s"] = 30.0
    p = write_frame(tmp_path, back, "back.csv")
    with pytest.raises(InvalidInputError, match=r"time_s must increase: 30 s at row 41 .* is before 39 s"):
        read_cycle_csv(p)
    with pytest.raises(InvalidInputError, match="goes back from 39 s .* does not reorder rows"):
        read_cycle_csv(p, repair=True)
    gap = frame.drop(index=range(40, 100)).reset_index(drop=True)  # 60 s missing while driving
    p = write_frame(tmp_path, gap, "gap.csv")
    for repair in (False, True):  # a logged trip (it has elevation_m)
        with pytest.raises(InvalidInputError, match=r"time_s jumps from 39 s .* to 100 s .* a gap of 61 s"):
            read_cycle_csv(p, repair=repair)
    plain = write_frame(tmp_path, gap.drop(columns="elevation_m"), "plain.csv")
    assert read_cycle_csv(plain).duration_s == frame.time_s.iloc[-1]  # a speed trace may have any spacing
    with pytest.raises(InvalidInputError, match="a gap of 61 s"):
        read_cycle_csv(plain, repair=True)
    gap["battery_voltage_v"] = 360.0
    gap["battery_current_a"] = 5.0
    with pytest.raises(InvalidInputError, match="while the vehicle moves"):
        read_measured_csv(write_frame(tmp_path, gap, "gap_run.csv"))
    holes = frame.copy().astype(object)
    holes.loc[[10, 11], "speed_m_per_s"] = ""
    p = write_frame(tmp_path, holes, "holes.csv")
    with pytest.raises(InvalidInputError, match=r"empty cell in column 'speed_m_per_s' at row 11 .*--repair"):
        read_cycle_csv(p)
    assert "filled 2 missing value(s) of 'speed_m_per_s'" in read_cycle_csv(p, repair=True).source


# -- GPX ------------------------------------------------------------------------------------------

GPX_HEAD = ('<?xml version="1.0" encoding="UTF-8"?>\n<gpx version="1.1" creator="test" '
            'xmlns="http://www.topografix.com/GPX/1/1" '
            'xmlns:gpxtpx="http://www.garmin.com/xmlschemas/TrackPointExtension/v1">\n<trk><trkseg>\n')


def gpx_text(n: int = 120, *, step_m: float = 10.0, slope: float = 0.05, temperature: bool = True,
             drop_time: int | None = None) -> str:
    rows = []
    for i in range(n):
        lat = 48.0 + math.degrees(i * step_m / EARTH_RADIUS_M)
        ele = 500.0 + slope * i * step_m
        time = "" if i == drop_time else f"<time>2024-01-15T08:{i // 60:02d}:{i % 60:02d}Z</time>"
        ext = (f"<extensions><gpxtpx:TrackPointExtension><gpxtpx:atemp>{-3.0 + 0.01 * i:.2f}</gpxtpx:atemp>"
               "</gpxtpx:TrackPointExtension></extensions>") if temperature else ""
        rows.append(f'<trkpt lat="{lat:.9f}" lon="11.5"><ele>{ele:.3f}</ele>{time}{ext}</trkpt>')
    return GPX_HEAD + "\n".join(rows) + "\n</trkseg></trk>\n</gpx>\n"


def test_read_gpx_speed_elevation_and_temperature(tmp_path):
    p = tmp_path / "ride.gpx"
    p.write_text(gpx_text())
    c = read_gpx(p)
    assert c.name == "ride" and c.n_samples == 120 and c.duration_s == 119.0
    np.testing.assert_allclose(c.speed_m_per_s, 10.0, rtol=1e-5)  # positions written to 1e-9 degrees
    assert c.distance_m == pytest.approx(1190.0, rel=1e-5)
    # rise 0.05 per metre of horizontal distance: along the road that is a sine of 0.05 (to 1e-3)
    np.testing.assert_allclose(np.sin(c.grade_rad), 0.05, rtol=2e-6)
    np.testing.assert_allclose(c.ambient_temperature_c, -3.0 + 0.01 * np.arange(120), atol=1e-12)
    p.write_text(gpx_text(temperature=False))
    assert read_gpx(p).ambient_temperature_c is None
    p.write_text(gpx_text(drop_time=5))
    with pytest.raises(InvalidInputError, match="track point 6 has no time"):
        read_gpx(p)
    p.write_text("<gpx><notclosed>")
    with pytest.raises(InvalidInputError, match="cannot be read as GPX"):
        read_gpx(p)
    p.write_text(GPX_HEAD + "</trkseg></trk></gpx>")
    with pytest.raises(InvalidInputError, match="has no track points"):
        read_gpx(p)


def test_a_gpx_folder_is_not_called_a_csv_file(tmp_path):
    (tmp_path / "ride.gpx").mkdir()
    with pytest.raises(InvalidInputError, match="GPX file '.*ride.gpx' is a directory, not a GPX file"):
        read_gpx(tmp_path / "ride.gpx")


def test_gpx_missing_elevation_names_the_point(tmp_path):
    text = gpx_text().replace("<ele>501.000</ele>", "", 1)  # point 3 (i = 2) loses its elevation
    p = tmp_path / "ride.gpx"
    p.write_text(text)
    for ride in (read_gpx(p), read_gpx(p, repair=True)):  # a point without elevation is filled and reported
        assert "filled 1 missing value(s) of 'elevation_m'" in ride.source
    text = gpx_text().replace("<ele>500.000</ele>", "", 1)  # the first point: nothing before it to fill from
    p.write_text(text)
    with pytest.raises(InvalidInputError, match="missing value in column 'elevation_m' at track point 1 cannot be filled"):
        read_gpx(p)


# -- command line ---------------------------------------------------------------------------------


def test_cli_options(tmp_path, capsys):
    frame, _ = trip()
    p = write_frame(tmp_path, frame)
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", str(p), "--json",
                 "--grade-smoothing-m", "200", "--ambient-temperature", "-7"]) == 0
    out = capsys.readouterr()
    assert "altitude averaged over 200 m of road" in out.err
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--ambient-temperature", "-300"]) == 2
    assert "ambient_temperature_c = -300 degC is out of range; allowed: -60 to 60 degC" in capsys.readouterr().err
    assert main(["range", "--vehicle", "chevrolet_bolt_2017", "--cycle", str(p), "--grade-smoothing-m", "-5"]) == 2
    assert "grade_smoothing_m" in capsys.readouterr().err
    frame["ambient_temperature_c"] = 20.0
    q = write_frame(tmp_path, frame, "warm.csv")
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", str(q), "--ambient-temperature", "5"]) == 2
    assert "has an ambient_temperature_c column" in capsys.readouterr().err
    g = tmp_path / "ride.gpx"
    g.write_text(gpx_text(slope=0.02))
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", str(g), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["distance_m"] == pytest.approx(1190.0, rel=1e-5)
    assert main(["validate", "--grade-smoothing-m", "100"]) == 2
    assert "applies to measured runs only" in capsys.readouterr().err


def test_cli_measured_runs_take_the_options(tmp_path, capsys):
    frame, _ = trip()
    frame["battery_voltage_v"] = 360.0
    frame["battery_current_a"] = np.where(frame.speed_m_per_s > 0, 40.0, 2.0)
    p = write_frame(tmp_path, frame, "run.csv")
    assert main(["validate", "--vehicle", "chevrolet_bolt_2017", "--measured", str(p), "--json",
                 "--ambient-temperature", "3", "--grade-smoothing-m", "120"]) == 0
    assert "altitude averaged over 120 m of road" in capsys.readouterr().err
    frame["ambient_temperature_c"] = 3.0
    q = write_frame(tmp_path, frame, "run_t.csv")
    assert main(["validate", "--vehicle", "chevrolet_bolt_2017", "--measured", str(q),
                 "--ambient-temperature", "3"]) == 2
    assert "has an ambient_temperature_c column" in capsys.readouterr().err
    run = read_measured_csv(q)
    assert dataclasses.replace(run, ambient_temperature_c=None).ambient_temperature_c is None


def test_a_semicolon_separated_trip_is_refused_naming_the_separator(tmp_path):
    frame, _ = trip()
    frame.to_csv(tmp_path / "semi.csv", index=False, sep=";")
    with pytest.raises(InvalidInputError, match=r"has no time column 'time_s' \(columns found: time_s;speed_m_per_s;"
                                                r"elevation_m\); the header is separated by ';': the reader expects commas$"):
        read_cycle_csv(tmp_path / "semi.csv")
    frame.to_csv(tmp_path / "tab.csv", index=False, sep="\t")
    with pytest.raises(InvalidInputError, match=r"separated by '\\t'"):
        read_cycle_csv(tmp_path / "tab.csv")


def test_columns_that_look_like_a_grade_or_the_air_temperature_are_named_when_not_read(tmp_path):
    """A grade, an altitude or the air temperature under a name the reader does not know is not read
    (the road level, the air at the default): the note says which columns and the names it reads."""
    t = np.arange(0.0, 60.0)
    v = np.full(t.size, 10.0)
    path = tmp_path / "trip.csv"
    pd.DataFrame({"time_s": t, "speed_m_per_s": v, "grade_percent": 3.0, "Altitude_m": 500.0 + t,
                  "temperature_c": -5.0, "battery_temperature_c": 10.0, "cabin_temp": 20.0}).to_csv(path, index=False)
    c = read_cycle_csv(path)
    assert np.all(c.grade_rad == 0.0) and c.ambient_temperature_c is None
    note = repair_note(c.source)
    assert note is not None
    assert "'grade_percent', 'altitude_m': the grade is read from grade, grade_rad, elevation_m only" in note
    assert "'temperature_c': the ambient temperature is read from ambient_temperature_c (degC) only" in note
    assert "battery_temperature_c" not in note and "cabin_temp" not in note
    # with a column of each quantity read, nothing to say about the others
    pd.DataFrame({"time_s": t, "speed_m_per_s": v, "grade": 0.01, "grade_percent": 1.0, "ambient_temperature_c": 5.0,
                  "temperature_c": 5.0}).to_csv(path, index=False)
    assert repair_note(read_cycle_csv(path).source) is None
