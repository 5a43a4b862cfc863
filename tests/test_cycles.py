"""Tests of tractive.cycles.cycle: the DriveCycle type, the built-in cycle library and CSV input/output."""

from __future__ import annotations

import dataclasses
import math
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tractive import InvalidInputError
from tractive.cycles import WLTC_PHASES, DriveCycle, concatenate, cycle_table, list_cycles, load_cycle, read_cycle_csv, write_cycle_csv

KMH = 1000.0 / 3600.0  # m/s per km/h

# --------------------------------------------------------------------------------------------------
# Built-in cycles against the reference figures
# --------------------------------------------------------------------------------------------------

# Copied from the reference data set's cycles/STATS.csv: name, rows, t_end_s, distance_km,
# vmax_kmh, vavg_kmh. Those figures are integrals of the same files, rounded for the table.
STATS = [
    ("wltc_class1", 1612, 1611, 11.4277, 64.4, 25.54),
    ("wltc_class2", 1801, 1800, 22.6491, 123.1, 45.3),
    ("wltc_class3a", 1801, 1800, 23.1936, 131.3, 46.39),
    ("wltc_class3b", 1801, 1800, 23.2663, 131.3, 46.53),
    ("nedc", 1180, 1179, 11.0132, 120.0, 33.63),
    ("udds", 1370, 1369, 11.9904, 91.25, 31.53),
    ("hwfet", 766, 765, 16.5068, 96.4, 77.68),
    ("us06", 601, 600, 12.8876, 129.23, 77.33),
    ("ftp75", 1875, 1874, 17.7697, 91.25, 34.14),
    ("sc03", 601, 600, 5.7606, 88.19, 34.56),
    ("japan_10_15_mode", 661, 660, 4.1636, 69.97, 22.71),
    ("la92", 1436, 1435, 15.7974, 108.15, 39.63),
    ("artemis_urban", 994, 993, 4.8698, 57.7, 17.65),
    ("artemis_rural", 1082, 1081, 17.2725, 111.5, 57.52),
    ("artemis_motorway_150", 1068, 1067, 29.545, 150.4, 99.68),
    ("artemis_motorway_130", 1068, 1067, 28.7358, 131.8, 96.95),
]

# Tolerances: STATS rounds the distance to 4 decimals of a km, so the file's integral is within
# half a unit of the last digit, 0.05 m (artemis_motorway_130 integrates to 28735.75002 m, which
# STATS gives as 28.7358 km: 0.04998 m away), plus 1e-6 m for floating-point summation.
# Speeds are rounded to at most 2 decimals of a km/h (half a unit: 0.005 km/h); the entries with
# 1 decimal are exact values of the files (the file maxima are within 2e-5 km/h of them), so
# 0.005 km/h covers every entry. Times and row counts are exact.
DIST_TOL_M = 0.05 + 1e-6
SPEED_TOL_KMH = 0.005


@pytest.mark.parametrize(("name", "rows", "t_end_s", "distance_km", "vmax_kmh", "vavg_kmh"), STATS)
def test_builtin_cycle_matches_stats(name, rows, t_end_s, distance_km, vmax_kmh, vavg_kmh):
    c = load_cycle(name)
    assert c.name == name
    assert c.n_samples == rows
    assert c.time_s[0] == 0.0
    assert c.duration_s == t_end_s
    assert c.time_step_s == 1.0
    assert c.distance_m == pytest.approx(distance_km * 1000.0, abs=DIST_TOL_M)
    assert c.max_speed_m_per_s / KMH == pytest.approx(vmax_kmh, abs=SPEED_TOL_KMH)
    assert c.mean_speed_m_per_s / KMH == pytest.approx(vavg_kmh, abs=SPEED_TOL_KMH)
    assert np.all(c.grade_rad == 0.0)
    assert c.source


def test_stats_table_covers_every_builtin_cycle():
    assert sorted(row[0] for row in STATS) == sorted(list_cycles())


def test_list_cycles_names_and_packaged_files():
    expected = [
        "wltc_class1", "wltc_class2", "wltc_class3a", "wltc_class3b", "nedc", "udds", "ftp75", "hwfet",
        "us06", "sc03", "la92", "japan_10_15_mode", "artemis_urban", "artemis_rural",
        "artemis_motorway_130", "artemis_motorway_150",
    ]  # fmt: skip
    assert list_cycles() == expected
    folder = resources.files("tractive") / "data" / "cycles"
    stems = sorted(p.name[:-4] for p in folder.iterdir() if p.name.endswith(".csv"))
    assert stems == sorted(expected)
    licences = {p.name for p in (folder / "licenses").iterdir()}
    assert {
        "ADVISOR_license.txt",
        "JRCSTU_wltp_LICENSE_EUPL-1.1.txt",
        "NREL_fastsim_bd9111bb_LICENSE_Apache-2.0.txt",
        "carculator-utils_1.3.5_LICENSE_BSD-3.txt",
    } <= licences
    readme = (folder / "README.md").read_text(encoding="utf-8")
    for name in expected:
        assert f"{name}.csv" in readme


def test_package_does_not_read_shared_reference_data():
    package = Path(resources.files("tractive"))
    for module in package.rglob("*.py"):
        assert "/work/shared" not in module.read_text(encoding="utf-8"), module
    assert "shared" not in str(resources.files("tractive"))


def test_cycle_table():
    table = cycle_table()
    assert list(table.columns) == [
        "name", "duration_s", "distance_m", "max_speed_m_per_s", "mean_speed_m_per_s", "phases", "source",
    ]  # fmt: skip
    assert list(table["name"]) == list_cycles()
    row = table.set_index("name").loc["wltc_class3b"]
    assert row["phases"] == "low,medium,high,extra_high"
    assert row["duration_s"] == 1800.0
    assert row["distance_m"] == pytest.approx(23266.3, abs=DIST_TOL_M)
    assert table.set_index("name").loc["wltc_class1", "phases"] == "low,medium,low3"
    assert table.set_index("name").loc["udds", "phases"] == ""
    assert (table["source"].str.len() > 0).all()


def test_load_cycle_is_cached_and_immutable():
    a = load_cycle("udds")
    assert load_cycle("udds") is a
    assert load_cycle(" UDDS ") is a
    with pytest.raises(ValueError):
        a.speed_m_per_s[10] = 99.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.name = "other"  # type: ignore[misc]
    assert load_cycle("udds").speed_m_per_s[10] != 99.0


def test_a_folder_given_as_the_cycle_is_named_a_folder(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "trips").mkdir()
    with pytest.raises(InvalidInputError, match="drive cycle 'trips' is a folder, not a cycle CSV file"):
        load_cycle("trips")
    (tmp_path / "udds").mkdir()  # a folder does not hide a built-in cycle of its name
    assert load_cycle("udds") is load_cycle(" UDDS ")
    (tmp_path / "trip.csv").write_text("time_s,speed_kmh\n0,0\n1,1\n")
    with pytest.raises(InvalidInputError, match="phase 'low' applies to built-in WLTC cycles, not to the file trip.csv"):
        load_cycle("trip.csv:low")


def test_load_cycle_unknown_name_suggests_and_lists():
    with pytest.raises(InvalidInputError) as err:
        load_cycle("wltc_clas3b")
    msg = str(err.value)
    assert "unknown drive cycle 'wltc_clas3b'" in msg
    assert "did you mean 'wltc_class3b'" in msg
    assert "valid names:" in msg and "artemis_motorway_150" in msg and "japan_10_15_mode" in msg
    assert "\n" not in msg
    with pytest.raises(InvalidInputError, match="cycle name must be a string"):
        load_cycle(3)  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------------
# WLTC phases
# --------------------------------------------------------------------------------------------------

PHASE_DURATIONS = {
    "wltc_class1": {"low": 589, "medium": 433, "low3": 589},
    "wltc_class2": {"low": 589, "medium": 433, "high": 455, "extra_high": 323},
    "wltc_class3a": {"low": 589, "medium": 433, "high": 455, "extra_high": 323},
    "wltc_class3b": {"low": 589, "medium": 433, "high": 455, "extra_high": 323},
}


@pytest.mark.parametrize("name", sorted(PHASE_DURATIONS))
def test_wltc_phases_durations_and_distances(name):
    full = load_cycle(name)
    phases = WLTC_PHASES[name]
    assert list(phases) == list(PHASE_DURATIONS[name])
    bounds = [b for p in phases.values() for b in p]
    assert bounds[0] == 0.0 and bounds[-1] == full.duration_s
    assert all(phases_end == next_start for phases_end, next_start in zip(bounds[1:-1:2], bounds[2::2]))
    total = 0.0
    for phase, expected in PHASE_DURATIONS[name].items():
        p = load_cycle(name, phase=phase)
        assert p.name == f"{name}:{phase}"
        assert p.time_s[0] == 0.0
        assert p.duration_s == expected
        assert p.n_samples == expected + 1
        # at rest at both ends: the data confirm each boundary is a standstill
        assert p.speed_m_per_s[0] == 0.0 and p.speed_m_per_s[-1] == 0.0
        total += p.distance_m
    # neighbouring phases share their boundary sample, so the trapezoid sums exactly
    assert total == pytest.approx(full.distance_m, rel=1e-12)


def test_wltc_class1_third_phase_repeats_low():
    low = load_cycle("wltc_class1:low")
    low3 = load_cycle("wltc_class1:low3")
    np.testing.assert_array_equal(low.speed_m_per_s, low3.speed_m_per_s)


# WLTP (GTR 15) class 3b phase distances in km, given to 3 decimals: the file's phases must be
# within half a unit of the last digit (0.5 m); the largest gap is the low phase, 3094.53 m.
GTR15_CLASS3B_KM = {"low": 3.095, "medium": 4.756, "high": 7.162, "extra_high": 8.254}


@pytest.mark.parametrize(("phase", "km"), sorted(GTR15_CLASS3B_KM.items()))
def test_wltc_class3b_phase_distance_vs_gtr15(phase, km):
    assert load_cycle("wltc_class3b", phase).distance_m == pytest.approx(km * 1000.0, abs=0.5)


def test_phase_spellings_and_errors():
    a = load_cycle("wltc_class3b:extra_high")
    assert load_cycle("wltc_class3b", phase="extra-high") is a
    assert load_cycle("WLTC_Class3b:Extra-High") is a
    assert load_cycle("wltc_class3b:extra-high", phase="extra_high") is a
    with pytest.raises(InvalidInputError, match="two different phases"):
        load_cycle("wltc_class3b:low", phase="high")
    with pytest.raises(InvalidInputError, match="'udds' has no phases"):
        load_cycle("udds:low")
    with pytest.raises(InvalidInputError) as err:
        load_cycle("wltc_class2", phase="hihg")
    assert "unknown phase 'hihg'" in str(err.value)
    assert "did you mean 'high'" in str(err.value)
    assert "valid phases: low, medium, high, extra_high" in str(err.value)
    with pytest.raises(InvalidInputError, match="valid phases: low, medium, low3"):
        load_cycle("wltc_class1", phase="extra_high")


# --------------------------------------------------------------------------------------------------
# DriveCycle
# --------------------------------------------------------------------------------------------------


def trapezoid_cycle(name="trap"):
    """Rest, ramp to 10 m/s, cruise, ramp down, rest: 0-20 s at 1 s."""
    t = np.arange(21.0)
    v = np.interp(t, [0, 2, 7, 13, 18, 20], [0, 0, 10, 10, 0, 0])
    return DriveCycle(name, t, v, source="test")


def test_properties_of_a_simple_trace():
    c = trapezoid_cycle()
    # ramps 2 x 0.5 * 10 m/s * 5 s, cruise 10 m/s * 6 s
    assert c.distance_m == pytest.approx(110.0, rel=1e-15)
    assert c.duration_s == 20.0
    assert c.n_samples == 21
    assert c.max_speed_m_per_s == 10.0
    assert c.mean_speed_m_per_s == pytest.approx(5.5)
    assert c.time_step_s == 1.0
    np.testing.assert_array_equal(c.grade_rad, np.zeros(21))
    uneven = DriveCycle("u", [0.0, 1.0, 3.0, 3.5, 10.0], [0, 2, 2, 0, 0])
    assert uneven.time_step_s == 1.5
    assert uneven.distance_m == pytest.approx(1.0 + 4.0 + 0.5)
    assert "n_samples=21" in repr(c)


def test_drive_cycle_copies_and_is_read_only():
    t = np.arange(5.0)
    v = np.array([0.0, 1.0, 2.0, 1.0, 0.0])
    c = DriveCycle("x", t, v, grade_rad=0.01)
    v[2] = 50.0
    assert c.speed_m_per_s[2] == 2.0
    np.testing.assert_array_equal(c.grade_rad, np.full(5, 0.01))
    for arr in (c.time_s, c.speed_m_per_s, c.grade_rad):
        assert not arr.flags.writeable
    assert c == DriveCycle("x", t.tolist(), [0, 1, 2, 1, 0], grade_rad=[0.01] * 5)
    assert hash(c) == hash(DriveCycle("x", t, [0, 1, 2, 1, 0], grade_rad=0.01))
    assert c != DriveCycle("y", t, [0, 1, 2, 1, 0], grade_rad=0.01)
    assert DriveCycle("z", [0, 1], [-0.0, 0.0]).speed_m_per_s[0].tobytes() == np.float64(0.0).tobytes()


@pytest.mark.parametrize(
    ("kwargs", "fragments"),
    [
        ({"time_s": [0.0], "speed_m_per_s": [0.0]}, ["at least 2 samples", "got 1"]),
        ({"time_s": [0.0, np.nan, 2.0], "speed_m_per_s": [0, 0, 0]}, ["time_s", "non-finite", "index 1"]),
        ({"time_s": [0.0, 1.0, 1.0, 2.0], "speed_m_per_s": [0, 0, 0, 0]}, ["strictly increasing", "time_s[2] = 1 s repeats time_s[1] = 1 s"]),
        ({"time_s": [0.0, 2.0, 1.0], "speed_m_per_s": [0, 0, 0]}, ["strictly increasing", "time_s[2] = 1 s goes back from time_s[1] = 2 s"]),
        ({"time_s": [0.0, 1.0, 2.0], "speed_m_per_s": [0, 1]}, ["speed_m_per_s has 2 values but time_s has 3", "equal lengths"]),
        ({"time_s": [0.0, 1.0, 2.0], "speed_m_per_s": [0, np.inf, 1]}, ["speed_m_per_s is not finite", "t = 1 s"]),
        ({"time_s": [0.0, 1.0, 2.5], "speed_m_per_s": [0, 1, -0.5]}, ["speed_m_per_s must be >= 0", "-0.5 m/s", "t = 2.5 s"]),
        ({"time_s": [0.0, 1.0], "speed_m_per_s": [0, 1], "grade_rad": [0.0, 2.0]}, ["grade_rad must be between -pi/2 and pi/2", "t = 1 s"]),
        ({"time_s": [0.0, 1.0], "speed_m_per_s": [0, 1], "grade_rad": [0.0, np.nan]}, ["grade_rad is not finite", "t = 1 s"]),
        ({"time_s": [0.0, 1.0], "speed_m_per_s": [0, 1], "grade_rad": [0.0]}, ["grade_rad has 1 values but time_s has 2"]),
        ({"time_s": [0.0, 1.0], "speed_m_per_s": [0, 1], "grade_rad": 1.6}, ["grade_rad", "out of range"]),
        ({"time_s": [[0.0, 1.0]], "speed_m_per_s": [0, 1]}, ["time_s must be a 1-dimensional array"]),
        ({"time_s": ["a", "b"], "speed_m_per_s": [0, 1]}, ["time_s must be numeric"]),
        ({"time_s": [0.0, 1.0], "speed_m_per_s": [[0, 1]]}, ["speed_m_per_s must be a 1-dimensional array"]),
    ],
)
def test_drive_cycle_rejects_bad_input(kwargs, fragments):
    with pytest.raises(InvalidInputError) as err:
        DriveCycle(name="bad", **kwargs)
    msg = str(err.value)
    assert "DriveCycle 'bad'" in msg
    for fragment in fragments:
        assert fragment in msg


def test_drive_cycle_rejects_bad_name():
    with pytest.raises(InvalidInputError, match="name must be a non-empty string"):
        DriveCycle("", [0, 1], [0, 0])
    with pytest.raises(InvalidInputError, match="source must be a string"):
        DriveCycle("a", [0, 1], [0, 0], source=None)  # type: ignore[arg-type]


def test_repeat_at_rest_merges_the_join():
    c = trapezoid_cycle()
    r = c.repeat(3)
    assert r.name == "trapx3"
    assert r.distance_m == pytest.approx(3 * c.distance_m, rel=1e-14)
    assert r.duration_s == 3 * c.duration_s
    assert r.n_samples == 3 * (c.n_samples - 1) + 1
    assert np.all(np.diff(r.time_s) == 1.0)
    np.testing.assert_array_equal(r.speed_m_per_s[20:41], c.speed_m_per_s)
    assert c.repeat(1) == c
    u = load_cycle("udds")
    assert u.repeat(3).distance_m == pytest.approx(3 * u.distance_m, rel=1e-12)
    assert u.repeat(3, name="u3").name == "u3"


def test_repeat_not_at_rest_adds_one_step():
    c = DriveCycle("cruise", [0.0, 1.0, 2.0], [5.0, 5.0, 5.0])
    r = c.repeat(2)
    np.testing.assert_array_equal(r.time_s, [0, 1, 2, 3, 4, 5])
    assert r.distance_m == pytest.approx(2 * c.distance_m + 5.0)  # the added second at 5 m/s


@pytest.mark.parametrize("n", [0, -1, 1.5, True, "2"])
def test_repeat_rejects_bad_count(n):
    with pytest.raises(InvalidInputError, match="repeat count n"):
        trapezoid_cycle().repeat(n)


def test_concat_and_concatenate():
    a = trapezoid_cycle("a")
    b = DriveCycle("b", [5.0, 6.0, 7.0], [0.0, 3.0, 0.0], grade_rad=[0.1, 0.1, 0.1], source="other")
    ab = a.concat(b)
    assert ab.name == "a+b"
    assert ab.source == "test; other"
    np.testing.assert_array_equal(ab.time_s[-3:], [20.0, 21.0, 22.0])
    assert ab.grade_rad[20] == 0.0  # merged sample keeps the earlier cycle's grade
    assert ab.grade_rad[21] == 0.1
    assert ab.distance_m == pytest.approx(a.distance_m + b.distance_m, rel=1e-14)
    assert concatenate([a, b]) == ab
    assert concatenate([a, a, a]) == a.repeat(3, name="a+a+a")
    assert concatenate([a, b], name="mix").name == "mix"
    moving = DriveCycle("m", [0.0, 0.5, 1.0], [1.0, 1.0, 1.0])
    joined = moving.concat(DriveCycle("n", [0.0, 2.0], [0.0, 2.0]))  # not both at rest at the join
    np.testing.assert_array_equal(joined.time_s, [0.0, 0.5, 1.0, 1.5, 3.5])
    with pytest.raises(InvalidInputError, match="at least one DriveCycle"):
        concatenate([])
    with pytest.raises(InvalidInputError, match="item 1 is not a DriveCycle"):
        concatenate([a, "udds"])  # type: ignore[list-item]


def test_segment():
    c = trapezoid_cycle()
    s = c.segment(2, 7)
    np.testing.assert_array_equal(s.time_s, np.arange(6.0))
    np.testing.assert_array_equal(s.speed_m_per_s, [0, 2, 4, 6, 8, 10])
    assert s.distance_m == pytest.approx(25.0)
    assert s.name == "trap[2-7 s]"
    kept = c.segment(2.5, 7, rebase=False, name="part")
    np.testing.assert_array_equal(kept.time_s, [3.0, 4.0, 5.0, 6.0, 7.0])
    assert kept.name == "part"
    parts = [c.segment(0, 5), c.segment(5, 13), c.segment(13, 20)]
    assert sum(p.distance_m for p in parts) == pytest.approx(c.distance_m, rel=1e-14)
    assert c.segment(0, 20) == dataclasses.replace(c, name="trap[0-20 s]")


@pytest.mark.parametrize(
    ("start", "end", "fragment"),
    [
        (5, 5, "is empty"),
        (7, 3, "is empty"),
        (-1, 5, "outside cycle 'trap'"),
        (5, 20.5, "outside cycle 'trap'"),
        (3.2, 3.8, "holds 0 sample(s)"),
        (3.5, 4.5, "holds 1 sample(s)"),
    ],
)
def test_segment_errors(start, end, fragment):
    with pytest.raises(InvalidInputError) as err:
        trapezoid_cycle().segment(start, end)
    assert fragment in str(err.value)


def test_resample_keeps_distance_of_piecewise_linear_trace():
    for c in (trapezoid_cycle(), load_cycle("wltc_class3b"), load_cycle("us06")):
        r = c.resample(0.5)
        assert r.time_step_s == 0.5
        assert r.n_samples == 2 * c.n_samples - 1
        assert r.time_s[-1] == c.time_s[-1]
        assert r.distance_m == pytest.approx(c.distance_m, rel=1e-9)
        np.testing.assert_array_equal(r.speed_m_per_s[::2], c.speed_m_per_s)


def test_resample_does_not_extrapolate():
    c = trapezoid_cycle()
    r = c.resample(3.0)
    np.testing.assert_array_equal(r.time_s, [0, 3, 6, 9, 12, 15, 18])  # 21 s would be past the end
    np.testing.assert_array_equal(r.speed_m_per_s, np.interp(r.time_s, c.time_s, c.speed_m_per_s))
    fine = DriveCycle("g", [0.0, 1.0], [0.0, 1.0], grade_rad=[0.0, 0.1]).resample(0.1)
    assert fine.n_samples == 11
    assert fine.time_s[-1] == 1.0
    assert fine.grade_rad[5] == pytest.approx(0.05)
    with pytest.raises(InvalidInputError, match="longer than cycle"):
        c.resample(25.0)
    with pytest.raises(InvalidInputError, match="time_step_s"):
        c.resample(0.0)


def test_to_frame():
    c = DriveCycle("f", [0.0, 1.0, 2.0], [0.0, 10.0, 0.0], grade_rad=[0.0, 0.02, 0.0])
    frame = c.to_frame()
    assert list(frame.columns) == ["time_s", "speed_m_per_s", "speed_kmh", "grade_rad"]
    np.testing.assert_allclose(frame["speed_kmh"], [0.0, 36.0, 0.0])
    np.testing.assert_array_equal(frame["grade_rad"], [0.0, 0.02, 0.0])
    frame.loc[1, "speed_m_per_s"] = 99.0
    assert c.speed_m_per_s[1] == 10.0


# --------------------------------------------------------------------------------------------------
# CSV input and output
# --------------------------------------------------------------------------------------------------


def write_text(tmp_path: Path, text: str, name: str = "cycle.csv") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def test_csv_round_trip(tmp_path):
    c = DriveCycle("rt", [0.0, 0.7, 1.9, 3.0], [0.0, 1.0 / 3.0, 12.345678901234567, 0.0], grade_rad=[0.0, 0.01, -0.02, 0.0])
    p = write_cycle_csv(c, tmp_path / "rt.csv")
    assert p == tmp_path / "rt.csv"
    assert p.read_text().splitlines()[0] == "time_s,speed_m_per_s,speed_kmh,grade_rad"
    back = read_cycle_csv(p)
    assert back == dataclasses.replace(c, source=str(p))
    assert read_cycle_csv(str(p), name="other").name == "other"


def test_builtin_cycle_round_trip(tmp_path):
    c = load_cycle("wltc_class3b:medium")
    back = read_cycle_csv(write_cycle_csv(c, tmp_path / "m.csv"), name=c.name)
    np.testing.assert_array_equal(back.speed_m_per_s, c.speed_m_per_s)
    np.testing.assert_array_equal(back.time_s, c.time_s)


def test_write_refuses_to_overwrite(tmp_path):
    p = write_text(tmp_path, "keep me")
    c = trapezoid_cycle()
    with pytest.raises(InvalidInputError, match="already exists; pass overwrite=True"):
        write_cycle_csv(c, p)
    assert p.read_text() == "keep me"
    write_cycle_csv(c, p, overwrite=True)
    assert read_cycle_csv(p).n_samples == 21
    with pytest.raises(InvalidInputError, match="is a directory"):
        write_cycle_csv(c, tmp_path)
    with pytest.raises(InvalidInputError, match="cannot write cycle file"):
        write_cycle_csv(c, tmp_path / "missing_dir" / "x.csv")
    with pytest.raises(InvalidInputError, match="needs a DriveCycle"):
        write_cycle_csv("udds", tmp_path / "y.csv")  # type: ignore[arg-type]


def test_kmh_and_m_per_s_give_the_same_cycle(tmp_path):
    kmh = read_cycle_csv(write_text(tmp_path, "time_s,speed_kmh\n0,0\n1,36\n2,72\n3,0\n", "a.csv"), name="c")
    mps = read_cycle_csv(write_text(tmp_path, "time_s,speed_m_per_s\n0,0\n1,10\n2,20\n3,0\n", "b.csv"), name="c")
    short = read_cycle_csv(write_text(tmp_path, "time_s,speed_mps\n0,0\n1,10\n2,20\n3,0\n", "d.csv"), name="c")
    np.testing.assert_allclose(kmh.speed_m_per_s, mps.speed_m_per_s, rtol=1e-15)
    np.testing.assert_array_equal(mps.speed_m_per_s, short.speed_m_per_s)
    np.testing.assert_array_equal(kmh.time_s, mps.time_s)
    assert kmh.distance_m == pytest.approx(mps.distance_m, rel=1e-15)


def test_speed_column_preference(tmp_path):
    # all three agree within rounding: speed_m_per_s is used as given
    p = write_text(tmp_path, "time_s,speed_kmh,speed_mps,speed_m_per_s\n0,0,0,0\n1,3.6,1.0001,1.00004\n")
    assert read_cycle_csv(p).speed_m_per_s[1] == 1.00004
    q = write_text(tmp_path, "time_s,speed_kmh,speed_mps\n0,0,0\n1,3.6,1.0001\n", "q.csv")
    assert read_cycle_csv(q).speed_m_per_s[1] == 1.0001


def test_grade_columns(tmp_path):
    frac = read_cycle_csv(write_text(tmp_path, "time_s,speed_m_per_s,grade\n0,0,0.05\n1,1,-0.1\n", "f.csv"))
    np.testing.assert_allclose(frac.grade_rad, np.arctan([0.05, -0.1]), rtol=1e-15)
    rad = read_cycle_csv(write_text(tmp_path, "time_s,speed_m_per_s,grade_rad\n0,0,0.05\n1,1,-0.1\n", "r.csv"))
    np.testing.assert_array_equal(rad.grade_rad, [0.05, -0.1])


def test_elevation_constant_slope_gives_arcsin_slope(tmp_path):
    slope = 0.06
    t = np.array([0.0, 1.0, 2.0, 4.0, 5.0, 6.0, 7.0, 9.5, 10.0, 11.0])
    v = np.array([0.0, 0.0, 3.0, 8.0, 0.0, 0.0, 5.0, 12.0, 0.0, 0.0])  # stops at start, middle, end
    dist = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))])
    elevation = 120.0 + slope * dist
    frame = pd.DataFrame({"time_s": t, "speed_m_per_s": v, "elevation_m": elevation})
    p = tmp_path / "hill.csv"
    frame.to_csv(p, index=False)
    c = read_cycle_csv(p)
    # the distance is along the road, so a rise of slope * distance is a slope angle arcsin(slope)
    np.testing.assert_allclose(c.grade_rad, np.full(t.size, math.asin(slope)), rtol=1e-9)


def test_elevation_grade_is_per_interval_and_carried_at_rest(tmp_path):
    # 10 m up over the first 100 m, then level 100 m, then a stop (elevation noise while
    # stopped is ignored), then 5 m down over 50 m
    text = (
        "time_s,speed_m_per_s,elevation_m\n"
        "0,10,0\n10,10,10\n20,10,10\n21,0,10\n30,0,10.4\n31,0,10.4\n"
    )
    c = read_cycle_csv(write_text(tmp_path, text), grade_smoothing_m=0)  # the altitude as logged
    d20 = 5.0  # 20 -> 21 s decelerating from 10 to 0 m/s
    expected = [math.asin(0.1), 0.0, math.asin(0.0 / d20), 0.0, 0.0, 0.0]
    np.testing.assert_allclose(c.grade_rad, expected, atol=1e-15)
    # (20 % down: steeper than MAX_ROAD_GRADE would be clipped)
    down = "time_s,speed_m_per_s,elevation_m\n0,0,50\n5,0,50.3\n6,10,50\n11,10,40\n12,0,40\n"
    g = read_cycle_csv(write_text(tmp_path, down, "down.csv"), grade_smoothing_m=0).grade_rad
    # 0->5 s at rest: takes the first moving interval's grade (5 -> 6 s: -0.3 m over 5 m)
    assert g[0] == pytest.approx(math.asin(-0.3 / 5.0))
    assert g[1] == pytest.approx(math.asin(-0.3 / 5.0))
    assert g[2] == pytest.approx(math.asin(-10.0 / 50.0))
    assert g[4] == g[3] == pytest.approx(math.asin(0.0 / 5.0))
    cliff = "time_s,speed_m_per_s,elevation_m\n0,1,0\n1,1,5\n"
    with pytest.raises(InvalidInputError, match="steeper than vertical"):
        read_cycle_csv(write_text(tmp_path, cliff, "cliff.csv"))
    still = read_cycle_csv(write_text(tmp_path, "time_s,speed_m_per_s,elevation_m\n0,0,1\n1,0,2\n", "s.csv"))
    np.testing.assert_array_equal(still.grade_rad, [0.0, 0.0])


def test_lenient_parts_of_the_format(tmp_path):
    text = "\ufeff Time_s , Speed_KMH ,comment,driver\n0,0,start,x\n\n1,18,,y\n2,0,end,z\n\n"
    c = read_cycle_csv(write_text(tmp_path, text, "my_trip.csv"))
    assert c.name == "my_trip"
    np.testing.assert_array_equal(c.time_s, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(c.speed_m_per_s, [0.0, 5.0, 0.0])
    trailing = read_cycle_csv(write_text(tmp_path, "time_s,speed_mps,\n0.5,0,\n1.5,2,\n", "t.csv"))
    assert trailing.time_s[0] == 0.5


def assert_csv_error(path: Path, *fragments: str) -> str:
    with pytest.raises(InvalidInputError) as err:
        read_cycle_csv(path)
    msg = str(err.value)
    assert "\n" not in msg
    assert str(path) in msg
    for fragment in fragments:
        assert fragment in msg, msg
    return msg


def test_csv_missing_or_unreadable(tmp_path):
    assert_csv_error(tmp_path / "nope.csv", "not found")
    assert_csv_error(tmp_path, "is a directory")
    binary = tmp_path / "blob.csv"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n\xff\xfe\x00\x00garbage")
    assert_csv_error(binary, "cannot be read as CSV")


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("", ["is empty"]),
        ("time_s,speed_kmh\n", ["no data rows"]),
        ("time_s,speed_kmh\n0,0\n", ["at least 2 samples", "got 1"]),
        ("time_s,speed_kmh\n0,0\n1,2,3,4\n", ["cannot be read as CSV"]),
        ('{"time_s": [0, 1], "speed_kmh": [0, 1]}\n', ["has no time column 'time_s'"]),
        ("time,speed_kmh\n0,0\n1,1\n", ["has no time column 'time_s'", "did you mean 'time'", "columns found: time, speed_kmh"]),
        ("time_s,speed\n0,0\n1,1\n", ["has no speed column", "accepted names: speed_m_per_s, speed_mps, speed_kmh"]),
        ("time_s,speed_kmh,speed_m_per_s\n0,0,0\n1,36,10\n2,36,36\n", ["'speed_m_per_s' and 'speed_kmh' disagree", "row 3 (line 4)"]),
        ("time_s,speed_kmh\n0,0\n1,fast\n", ["non-numeric value 'fast'", "column 'speed_kmh'", "row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,0\n1,1,5\n2,1\n", ["cannot be read as CSV"]),
        ("time_s,speed_kmh\n0,0\n1,\"1,5\"\n", ["non-numeric value '1,5'", "row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,0\n1,\n2,1\n", ["empty cell in column 'speed_kmh'", "row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,0\n,1\n2,1\n", ["empty cell in column 'time_s'", "row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,0\n1,NaN\n2,1\n", ["NaN", "column 'speed_kmh'", "row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,0\n1,inf\n", ["infinite value 'inf'", "row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,0\n1,1\n1,2\n", ["time_s must increase", "1 s at row 3 (line 4) repeats 1 s at row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,0\n2,1\n1,2\n", ["time_s must increase", "1 s at row 3 (line 4) is before 2 s at row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,0\n1,-3\n", ["negative speed -3", "column 'speed_kmh'", "row 2 (line 3)"]),
        ("time_s,speed_kmh,grade,elevation_m\n0,0,0,0\n1,1,0,0\n", ["more than one grade column (grade, elevation_m)"]),
        ("time_s,speed_kmh,grade_rad\n0,0,0\n1,1,1.6\n", ["grade_rad 1.6", "row 2 (line 3)", "between -pi/2 and pi/2"]),
        ("time_s,speed_kmh,grade_rad\n0,0,0\n1,1,1.2\n", ["grade_rad 1.2 at row 2 (line 3) would be 257.2 % (68.75 degrees)",
                                                         "radians, not degrees", "1.2 degrees is 0.02094 rad",
                                                         "allowed: -0.785398 to 0.785398 (45 degrees, 100 %"]),
        ("time_s,speed_kmh,grade_rad\n0,0,0\n1,1,-0.79\n", ["grade_rad -0.79 at row 2 (line 3) would be -100.9 % (-45.26 degrees)"]),
        ("time_s,speed_kmh,grade\n0,0,0\n1,1,5\n", ["grade 5 at row 2 (line 3) would be 500 %", "5 % is 0.05",
                                                      "allowed: -1 to 1"]),
        ("time_s,speed_kmh,grade\n0,0,0\n1,1,-1.5\n", ["grade -1.5 at row 2 (line 3) would be -150 %"]),
        ("time_s,speed_kmh,grade\n0,0,0\n1,1,steep\n", ["non-numeric value 'steep'", "column 'grade'"]),
        ("time_s,speed_kmh,elevation_m\n0,0,0\n1,1,\n", ["missing value in column 'elevation_m' at row 2 (line 3) cannot be filled: no value after it"]),
        ("time_s,speed_kmh,time_s\n0,0,0\n1,1,1\n", ["column 'time_s' appears more than once"]),
        ("time_s,speed_kmh,TIME_S\n0,0,0\n1,1,1\n", ["column 'time_s' appears more than once"]),
        ("time_s,speed_kmh\n0,0\n\n1,x\n", ["non-numeric value 'x'", "row 3 (line 4)"]),
        ("time_s;speed_kmh\n0;0\n1;1.5\n", ["the header is separated by ';': the reader expects commas"]),
        ("time_s;speed_kmh\n0;0\n1;1,5\n", ["cannot be read as CSV: the header is separated by ';'"]),  # decimal comma
        ("\ufefftime_s\tspeed_kmh\n0\t0\n1\t1\n", ["the header is separated by '\\t'"]),
        ("time_s [s],speed [km/h]\n0,0\n1,1\n", ["column(s) 'time_s [s]', 'speed [km/h]' give their unit in brackets",
                                                  "time_s, and speed_m_per_s or speed_mps or speed_kmh"]),
        ("time_s,speed (km/h)\n0,0\n1,1\n", ["column(s) 'speed (km/h)' give their unit in brackets"]),
        ("# logger v2\n# car: bolt\ntime_s,speed_kmh\n0,0\n1,1\n", ["starts with a comment line ('# logger v2')",
                                                                  "remove the comment lines"]),
    ],
)
def test_csv_bad_content(tmp_path, text, fragments):
    assert_csv_error(write_text(tmp_path, text), *fragments)


def test_an_extra_column_with_a_unit_in_brackets_is_still_ignored(tmp_path):
    c = read_cycle_csv(write_text(tmp_path, "time_s,speed_kmh,notes (free text)\n0,0,a\n1,36,b\n"))
    np.testing.assert_array_equal(c.speed_m_per_s, [0.0, 10.0])


def test_a_grade_column_up_to_45_degrees_loads(tmp_path):
    c = read_cycle_csv(write_text(tmp_path, "time_s,speed_kmh,grade\n0,0,0.35\n1,1,-1\n"))
    np.testing.assert_allclose(c.grade_rad, [math.atan(0.35), -math.pi / 4])
    rad = read_cycle_csv(write_text(tmp_path, f"time_s,speed_kmh,grade_rad\n0,0,{math.atan(1.0)!r}\n1,1,-0.3\n", "r.csv"))
    np.testing.assert_array_equal(rad.grade_rad, [math.atan(1.0), -0.3])  # the same 45 degrees, in radians


def test_a_cycle_steeper_than_a_file_may_be_is_not_written(tmp_path):
    steep = DriveCycle("steep", [0.0, 1.0, 2.0], [0.0, 1.0, 0.0], grade_rad=[0.0, 0.8, 0.0])
    with pytest.raises(InvalidInputError, match=r"^cannot write cycle 'steep' as CSV: its grade 0.8 rad at t = 1 s is "
                       r"steeper .*allowed: -0.785398 to 0.785398 rad"):
        write_cycle_csv(steep, tmp_path / "steep.csv")
    assert not (tmp_path / "steep.csv").exists()


def test_unknown_extra_columns_are_ignored_even_if_bad(tmp_path):
    c = read_cycle_csv(write_text(tmp_path, "time_s,speed_kmh,notes,x\n0,0,,nan\n1,1,hello,-5\n"))
    assert c.n_samples == 2


# --------------------------------------------------------------------------------------------------
# Property: any valid trace survives a write and a read unchanged
# --------------------------------------------------------------------------------------------------

finite = dict(allow_nan=False, allow_infinity=False)


@st.composite
def traces(draw):
    n = draw(st.integers(min_value=2, max_value=40))
    t0 = draw(st.floats(min_value=-1e4, max_value=1e4, **finite))
    steps = draw(st.lists(st.floats(min_value=1e-3, max_value=1e3, **finite), min_size=n - 1, max_size=n - 1))
    time = t0 + np.concatenate([[0.0], np.cumsum(steps)])
    speed = draw(st.lists(st.floats(min_value=0.0, max_value=120.0, **finite), min_size=n, max_size=n))
    grade = draw(st.lists(st.floats(min_value=-math.atan(1.0), max_value=math.atan(1.0), **finite), min_size=n,
                          max_size=n))  # what a file may give (45 degrees)
    return time, np.array(speed), np.array(grade)


@settings(max_examples=60, deadline=None)
@given(traces())
def test_property_csv_round_trip(trace):
    time, speed, grade = trace
    c = DriveCycle("prop", time, speed, grade_rad=grade)
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "prop.csv"
        write_cycle_csv(c, path)
        back = read_cycle_csv(path)
    np.testing.assert_array_equal(back.time_s, c.time_s)
    np.testing.assert_array_equal(back.speed_m_per_s, c.speed_m_per_s)
    np.testing.assert_array_equal(back.grade_rad, c.grade_rad)
    assert back.name == "prop"


# -- repair of logged traces ------------------------------------------------------------------------


def _logged(tmp_path, rows, name="logged.csv", header="time_s,speed_kmh,grade"):
    path = tmp_path / name
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


def test_repair_restores_a_linear_trace(tmp_path):
    """Holes and repeated rows in samples of a straight line: repair gives the line back exactly."""
    t = np.arange(0.0, 21.0)
    v = 3.0 + 1.5 * t   # km/h, linear in time: interpolation is exact
    g = 0.01 + 0.001 * t
    t, v, g = t.tolist(), v.tolist(), g.tolist()
    rows = [f"{a!r},{b!r},{c!r}" for a, b, c in zip(t, v, g)]
    rows[3] = f"{t[3]!r},,{g[3]!r}"                 # empty speed
    rows[4] = f"{t[4]!r},NaN,{g[4]!r}"              # NaN speed next to it: a 3 s gap
    rows[9] = f"{t[9]!r},{v[9]!r},null"             # missing grade
    rows.insert(12, rows[11])                       # the logger wrote a sample twice
    rows.insert(6, f",{v[5]!r},{g[5]!r}")           # a row without a time
    cycle = read_cycle_csv(_logged(tmp_path, rows), repair=True)
    np.testing.assert_array_equal(cycle.time_s, t)
    np.testing.assert_allclose(cycle.speed_m_per_s, np.array(v) / 3.6, rtol=1e-14)
    np.testing.assert_allclose(cycle.grade_rad, np.arctan(g), rtol=1e-14)
    for part in ("dropped 1 row(s) without a time", "merged 1 row(s)", "filled 2 missing value(s) of 'speed_kmh'",
                 "longest gap 3 s", "filled 1 missing value(s) of 'grade'"):
        assert part in cycle.source
    # a clean file is not touched and says nothing
    clean = read_cycle_csv(_logged(tmp_path, [f"{a!r},{b!r},{c!r}" for a, b, c in zip(t, v, g)], "clean.csv"), repair=True)
    assert clean.source == str(tmp_path / "clean.csv")


def test_repeated_times_are_averaged(tmp_path):
    cycle = read_cycle_csv(_logged(tmp_path, ["0,0", "1,10", "1,20", "1,", "2,30"], header="time_s,speed_kmh"), repair=True)
    np.testing.assert_array_equal(cycle.time_s, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(cycle.speed_m_per_s * 3.6, [0.0, 15.0, 30.0])  # the empty cell does not count


@pytest.mark.parametrize("rows, message", [
    (["0,", "1,10", "2,20"], r"missing value in column 'speed_kmh' at row 1 \(line 2\) cannot be filled: no value before it"),
    (["0,0", "1,10", "2,"], "no value after it"),
    (["0,0", "1,", "2,", "9,", "10,20"], r"no value for 10 s from row 1 \(line 2\) to row 5 \(line 6\), longer than the 5 s"),
    (["0,0", "2,10", "1,20"], "time_s goes back from 2 s at row 2.*does not reorder rows"),
    (["0,", "1,", "2,"], "column 'speed_kmh' has no values"),
    (["0,0", "1,fast", "2,20"], "non-numeric value 'fast' in column 'speed_kmh' at row 2"),
])
def test_repair_refuses_what_it_cannot_fill(tmp_path, rows, message):
    with pytest.raises(InvalidInputError, match=message):
        read_cycle_csv(_logged(tmp_path, rows, header="time_s,speed_kmh"), repair=True)


def test_without_repair_a_gap_is_refused_and_repair_is_suggested(tmp_path):
    path = _logged(tmp_path, ["0,0", "1,", "2,20"], header="time_s,speed_kmh")
    with pytest.raises(InvalidInputError, match=r"empty cell in column 'speed_kmh' at row 2 \(line 3\); --repair"):
        read_cycle_csv(path)
    with pytest.raises(InvalidInputError, match="max_gap_s"):
        read_cycle_csv(path, repair=True, max_gap_s=0.0)
    assert read_cycle_csv(path, repair=True, max_gap_s=2.0).speed_m_per_s[1] == pytest.approx(10 / 3.6)
    with pytest.raises(InvalidInputError, match="longer than the 1 s repair fills"):
        read_cycle_csv(path, repair=True, max_gap_s=1.0)


def test_load_cycle_takes_a_csv_file_as_load_vehicle_takes_a_toml_file(tmp_path):
    from pathlib import Path

    from tractive.cycles.csv import read_cycle_csv

    path = tmp_path / "trace.csv"
    path.write_text("time_s,speed_kmh\n0,0\n1,10\n2,20\n3,0\n")
    for ref in (str(path), path):
        c = load_cycle(ref)
        assert c == read_cycle_csv(path) and c.distance_m > 0
    other = tmp_path / "trace.txt"  # an existing file without the suffix
    other.write_text(path.read_text())
    assert load_cycle(str(other)).n_samples == 4
    with pytest.raises(InvalidInputError, match="not found"):
        load_cycle(str(tmp_path / "missing.csv"))
    with pytest.raises(InvalidInputError, match="applies to built-in WLTC cycles"):
        load_cycle(path, phase="low")
    logged = Path(__file__).resolve().parents[1] / "examples" / "logged.csv"
    with pytest.raises(InvalidInputError, match="repair"):
        load_cycle(logged)
    assert "repaired" in load_cycle(logged, repair=True).source


@pytest.mark.parametrize(("kwargs", "fragment"), [
    ({"time_s": pd.date_range("2024-01-01", periods=3, freq="s"), "speed_m_per_s": [0, 1, 0]},
     "time_s must be numeric [s], got dates and times"),
    ({"time_s": pd.to_timedelta([0, 1, 2], unit="s"), "speed_m_per_s": [0, 1, 0]}, "got durations"),
    ({"time_s": [0, 1, 2], "speed_m_per_s": ["0", "1", "0"]}, "speed_m_per_s must be numeric [m/s], got text"),
    ({"time_s": [0, 1, 2], "speed_m_per_s": [False, True, False]}, "got true/false values"),
    ({"time_s": [0, 1, 2], "speed_m_per_s": np.array([0, 1j, 0])}, "got complex numbers"),
    ({"time_s": [], "speed_m_per_s": []}, "needs at least 2 samples, got 0"),
])
def test_drive_cycle_refuses_what_numpy_would_convert_silently(kwargs, fragment):
    # before: a datetime column became nanoseconds (a 2 s trace of 2e6 s), a complex speed lost its
    # imaginary part, text and booleans became numbers
    with pytest.raises(InvalidInputError) as err:
        DriveCycle("bad", **kwargs)
    assert fragment in str(err.value)


def test_a_keyword_typo_names_the_field():
    with pytest.raises(TypeError, match=r"unexpected keyword argument 'grade' \(did you mean 'grade_rad'\?\)"):
        DriveCycle("x", [0, 1], [0, 1], grade=0.01)


@pytest.mark.parametrize(("call", "message"), [
    (lambda: read_cycle_csv(3), "cycle file must be a file path (a str or pathlib.Path), got int"),
    (lambda: read_cycle_csv(None), "got NoneType"),
    (lambda: read_cycle_csv(pd.DataFrame({"time_s": [0, 1], "speed_m_per_s": [0, 1]})), "DriveCycle(name, time_s="),
    (lambda: read_cycle_csv(Path(__file__).resolve().parents[1] / "examples" / "measured" / "udds.csv", repair="no"),
     "repair must be True or False"),
    (lambda: load_cycle("udds", repair="yes"), "repair must be True or False"),
    (lambda: write_cycle_csv(load_cycle("udds"), 3), "cycle file must be a file path"),
])
def test_cycle_files_refuse_what_is_no_path_or_no_flag(call, message):
    with pytest.raises(InvalidInputError) as err:
        call()
    assert message in str(err.value)


def test_a_keyword_typo_of_load_cycle_names_the_parameter():
    with pytest.raises(TypeError, match=r"'repiar' \(did you mean 'repair'\?\)"):
        load_cycle("udds", repiar=True)
