"""Bounded fuzz campaign against every file loader (seconds; the long one is scripts/fuzz_long.py).

Loaders: cycle CSV (:func:`tractive.cycles.read_cycle_csv`), vehicle TOML
(:func:`tractive.vehicle.params.read_vehicle_toml`, from a file and from text), measured-data CSV
(:func:`tractive.cycles.read_measured_csv`) and, once it exists, the sweep specification (see
the marked place in ``scripts/fuzz_long.py``).

Inputs: (a) random bytes and text from Hypothesis, and random files built from each format's
own vocabulary; (b) mutations of valid files (the built-in cycles, the preset vehicles and
simulated measured runs): lines deleted, duplicated or swapped, columns swapped, characters
flipped, NaN/inf/negative/huge numbers, truncation, near-miss key typos, values of the wrong type,
nested tables, empty files, BOMs, UTF-16, non-UTF-8 bytes, control characters, very large files.

Every load must either return a valid object (invariants checked, compared with an independent
strict reading of the file, and for a mutation that keeps the meaning equal to what the
unmutated file gives) or raise TractiveError with a non-empty one-line message without a
traceback, within ``SLOW_S`` seconds. The engine (mutations, oracles, classification) lives in
``scripts/fuzz_long.py`` and is shared with the long campaign.
"""

from __future__ import annotations

import importlib.util
import json
import math
import os
import random
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tractive.cycles import read_cycle_csv
from tractive.errors import InvalidInputError, TractiveError
from tractive.vehicle.presets import list_presets, load_vehicle
from tractive.vehicle.params import dumps_toml, read_vehicle_toml

_ENGINE_PATH = Path(__file__).resolve().parents[1] / "scripts" / "fuzz_long.py"
_spec = importlib.util.spec_from_file_location("tractive_fuzz_engine", _ENGINE_PATH)
F = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = F  # dataclasses in the engine look their module up here
_spec.loader.exec_module(F)

#: Seed of the bounded campaign (fixed, so CI is reproducible; set TRACTIVE_FUZZ_SEED to explore).
SEED = int(os.environ.get("TRACTIVE_FUZZ_SEED", "0"))
#: Mutated inputs per mutation kind and target in the bounded campaign.
PER_KIND = 4

HYPOTHESIS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

@pytest.fixture(scope="module")
def campaign():
    return F.Campaign()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def _report(failures) -> str:
    return "\n".join(f"[{f.target} / {f.kind} / {f.seed}] {f.outcome}: {f.detail[:300]} -- input {f.data[:200]!r}"
                     for f in failures[:10])


def assert_ok(outcome):
    assert outcome.ok, _report([outcome])


# --------------------------------------------------------------------------------------------------
# (b) the bounded mutation campaign: every kind of mutation on every loader
# --------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("target_name", F.available_targets())
def test_bounded_mutation_campaign(campaign, target_name):
    target = F.TARGETS[target_name]
    kinds = F.FORMAT_KINDS[target.fmt]
    rnd = random.Random(f"{SEED}-{target_name}")
    start = time.perf_counter()
    before = len(campaign.failures)
    for kind in kinds:
        for _ in range(PER_KIND):
            seed = rnd.choice(campaign.seeds[target_name])
            campaign.case(target, kind, seed, random.Random(rnd.getrandbits(64)))
    failures = campaign.failures[before:]
    assert not failures, _report(failures)
    counts = {o: sum(n for (t, _, oo), n in campaign.tally.items() if t == target_name and oo == o)
              for o in F.OK_OUTCOMES}
    assert counts["loaded"] > 0 and counts["TractiveError"] > 0, counts  # both paths are exercised
    assert time.perf_counter() - start < 60.0


@settings(max_examples=150, **HYPOTHESIS)
@given(st.sampled_from(F.available_targets()), st.integers(min_value=0, max_value=10_000),
       st.sampled_from(sorted(F.MUTATIONS)), st.randoms(use_true_random=False))
def test_mutated_files(campaign, target_name, which, kind, rnd):
    target = F.TARGETS[target_name]
    if kind not in F.FORMAT_KINDS[target.fmt]:
        kind = "stacked"
    seeds = campaign.seeds[target_name]
    assert_ok(campaign.case(target, kind, seeds[which % len(seeds)], rnd))


# --------------------------------------------------------------------------------------------------
# (a) random bytes and text, and random files from each format's vocabulary
# --------------------------------------------------------------------------------------------------

CSV_TARGETS = [t for t in F.available_targets() if F.TARGETS[t].fmt == "csv"]
TOML_TARGETS = [t for t in F.available_targets() if F.TARGETS[t].fmt == "toml"]


@settings(max_examples=120, **HYPOTHESIS)
@given(st.sampled_from(F.available_targets()), st.binary(max_size=3000))
def test_random_bytes(folder, target_name, data):
    assert_ok(F.run_case(F.TARGETS[target_name], data, kind="random bytes", folder=folder))


@settings(max_examples=120, **HYPOTHESIS)
@given(st.sampled_from(F.available_targets()), st.text(max_size=2000))
def test_random_text(folder, target_name, text):
    assert_ok(F.run_case(F.TARGETS[target_name], text.encode("utf-8", "surrogatepass"), kind="random text",
                         folder=folder))


cells = st.one_of(
    st.sampled_from(F.CELL_VOCAB),
    st.floats().map(repr),
    st.integers(min_value=-10**30, max_value=10**30).map(str),
    st.text(alphabet=st.characters(codec="utf-8", exclude_characters='\r\n",'), max_size=6),
)


@st.composite
def csv_files(draw):
    header = draw(st.lists(st.sampled_from(F.CSV_VOCAB) | st.text(max_size=8), min_size=1, max_size=6))
    n = draw(st.integers(min_value=0, max_value=25))
    monotone = draw(st.booleans())
    rows = []
    for k in range(n):
        row = [str(k * 0.5) if monotone and h.strip().lower() == "time_s" else draw(cells) for h in header]
        if draw(st.integers(0, 20)) == 0:
            row = row[:-1] if draw(st.booleans()) else row + [draw(cells)]
        rows.append(row)
    quote = draw(st.booleans())

    def cell(c):
        return '"' + c.replace('"', '""') + '"' if quote or "," in c or "\n" in c else c

    text = "\n".join(",".join(cell(c) for c in r) for r in [header, *rows]) + draw(st.sampled_from(["", "\n", "\r\n"]))
    return text.encode("utf-8", "surrogatepass")


@settings(max_examples=150, **HYPOTHESIS)
@given(st.sampled_from(CSV_TARGETS), csv_files())
def test_random_csv_from_the_vocabulary(folder, target_name, data):
    assert_ok(F.run_case(F.TARGETS[target_name], data, kind="structured CSV", folder=folder))


SECTIONS = ["body", "transmission", "motor", "regen", "battery", "auxiliary", "ambient", "road_load"]
KEYS = sorted({k for v in (load_vehicle(n) for n in list_presets()[:3]) for s in v.to_dict().values()
               if isinstance(s, dict) for k in s} | {"a_n", "b_n_per_m_per_s", "c_n_per_m2_per_s2", "emf_v",
                                                     "cell_capacity_ah", "cell_emf_v", "cell_resistance_ohm"})

toml_scalars = st.one_of(
    st.floats(),
    st.integers(min_value=-(10**40), max_value=10**40),
    st.text(max_size=12),
    st.booleans(),
    st.sampled_from(["constant_efficiency", "power_fraction_map", "speed_torque_map", "pmdc"]),
)
toml_values = st.recursive(
    toml_scalars,
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.sampled_from(KEYS) | st.text(max_size=6), inner,
                                                                max_size=3),
    max_leaves=6,
)


def toml_text(value) -> str:
    """TOML for any value of :data:`toml_values` (NaN and infinities as TOML writes them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf") if math.isinf(value) else repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_text(v) for v in value) + "]"
    return "{" + ", ".join(f"{json.dumps(k, ensure_ascii=False)} = {toml_text(v)}" for k, v in value.items()) + "}"


@st.composite
def toml_documents(draw):
    lines = []
    if draw(st.integers(0, 9)):
        lines.append(f"name = {toml_text(draw(st.text(max_size=10) | st.sampled_from(['car'])))}")
    for section in draw(st.lists(st.sampled_from(SECTIONS + ["bodyy", "extra"]), unique=True, max_size=9)):
        lines.append(f"[{section}]")
        for key, value in draw(st.dictionaries(st.sampled_from(KEYS), toml_values, max_size=5)).items():
            lines.append(f"{key} = {toml_text(value)}")
    return ("\n".join(lines) + "\n").encode("utf-8", "surrogatepass")


@settings(max_examples=100, **HYPOTHESIS)
@given(st.sampled_from(TOML_TARGETS), toml_documents())
def test_random_toml_from_the_vocabulary(folder, target_name, data):
    assert_ok(F.run_case(F.TARGETS[target_name], data, kind="structured TOML", folder=folder))


@settings(max_examples=150, **HYPOTHESIS)
@given(st.sampled_from(list_presets()), st.data(), toml_values)
def test_preset_with_one_value_replaced(folder, name, data, value):
    """A preset with any one value (or table) replaced by any TOML value: loads as written or is refused."""
    doc = load_vehicle(name).to_dict()
    paths = [(k,) for k in doc] + [(s, k) for s, t in doc.items() if isinstance(t, dict) for k in t]
    path = data.draw(st.sampled_from(paths))
    if len(path) == 1:
        doc[path[0]] = value
    else:
        doc[path[0]][path[1]] = value
    lines = [f"{k} = {toml_text(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines += [f"[{k}]"] + [f"{kk} = {toml_text(vv)}" for kk, vv in v.items()]
    assert_ok(F.run_case(F.TARGETS["vehicle_toml"], ("\n".join(lines) + "\n").encode("utf-8", "surrogatepass"),
                         kind="one value replaced", folder=folder))


# --------------------------------------------------------------------------------------------------
# The engine's own checks work (a loader bug would be caught)
# --------------------------------------------------------------------------------------------------


def test_classification_catches_each_kind_of_failure(folder):
    def boom(path, data):
        raise KeyError("x")

    def multi(path, data):
        raise InvalidInputError("two\nlines")

    def bad_cycle(path, data):
        return "not a cycle"

    for load, outcome in ((boom, "other exception"), (multi, "bad message"), (bad_cycle, "wrong result")):
        target = F.Target("probe", "csv", ".csv", load, F.check_cycle, list)
        assert F.run_case(target, b"time_s,speed_kmh\n0,0\n1,1\n", folder=folder).outcome == outcome
    lenient = F.Target("probe", "csv", ".csv", lambda p, d: read_cycle_csv(p), F.check_cycle, list)
    assert F.run_case(lenient, b"time_s,speed_kmh\n0,0\n1,1\n", folder=folder).outcome == "loaded"
    assert F.message_problem("fine") is None and F.message_problem("") and F.message_problem("a\u2028b")


# --------------------------------------------------------------------------------------------------
# Regression tests: the loader bugs the campaign found (fixed in cycles.py, vehicle.py, validation.py)
# --------------------------------------------------------------------------------------------------

BOLT = (Path(F.DATA) / "vehicles" / "chevrolet_bolt_2017.toml").read_text(encoding="utf-8")


def one_line_error(call, *fragments):
    with pytest.raises(TractiveError) as err:
        call()
    message = str(err.value)
    assert F.message_problem(message) is None, message
    for fragment in fragments:
        assert fragment in message, message
    return message


@pytest.mark.parametrize(
    ("old", "new", "fragments"),
    [
        # integers beyond the range of a float raised OverflowError
        ("mass_kg = 1757.77", "mass_kg = 1" + "0" * 400, ["body.mass_kg", "about 400 digits", "too large"]),
        ("mass_kg = 1757.77", "mass_kg = 0x" + "f" * 2000, ["body.mass_kg", "too large"]),
        ("power_fraction = [0.0,", "power_fraction = [1" + "0" * 400 + ",", ["motor.power_fraction", "too large"]),
        ("wheel_count = 4", "wheel_count = 0x" + "f" * 5000, ["body.wheel_count", "digits", "out of range"]),
        # an integer of more than 4300 digits made tomllib raise ValueError
        ("mass_kg = 1757.77", "mass_kg = " + "1" * 5000, ["not valid TOML", "4300"]),
        # deeply nested arrays or inline tables raised RecursionError
        ("mass_kg = 1757.77", "mass_kg = " + "[" * 3000 + "]" * 3000, ["not valid TOML", "nested too deeply"]),
        ("mass_kg = 1757.77", "mass_kg = " + "{a=" * 3000 + "1" + "}" * 3000, ["nested too deeply"]),
        # a key with a newline gave a message on two lines
        ("mass_kg = 1757.77", '"mass\\nkg" = 1757.77', ["unknown key 'body.mass\\nkg'", "did you mean 'mass_kg'"]),
        ("[body]", '[body]\n"x\\u0085y" = 1', ["unknown key 'body.x\\x85y'"]),
        # a 100,000-character key gave a 100,000-character message
        ("[body]", "[body]\n" + "x" * 100_000 + " = 1", ["unknown key 'body.xxx", "..."]),
        # strings and booleans in a table were converted to numbers silently
        ("power_fraction = [0.0, 0.02,", 'power_fraction = ["0.0", "0.02",', ["motor.power_fraction", "'0.0'"]),
        ("power_fraction = [0.0, 0.02,", "power_fraction = [false, 0.02,", ["motor.power_fraction", "False"]),
        # a value too long to show is shortened
        ("mass_kg = 1757.77", 'mass_kg = "' + "9" * 10_000 + '"', ["body.mass_kg must be a number", "..."]),
    ],
)
def test_vehicle_file_bad_values_give_one_line_errors(old, new, fragments):
    assert old in BOLT
    message = one_line_error(lambda: read_vehicle_toml(BOLT.replace(old, new, 1), is_text=True), *fragments)
    assert len(message) < 1000


@pytest.mark.parametrize("name", ["a\u0001b", "tab\there", "cr\rlf\n", "del\x7f", "esc\x1b[31m", "nul\x00",
                                  'quote " and \\ backslash', "line\u2028sep", "é ü 日本"])
def test_names_with_control_characters_round_trip(name):
    # to_toml wrote control characters raw, which TOML forbids: the file did not load back
    vehicle = load_vehicle("chevrolet_bolt_2017").replace(name=name, description=name, source=name)
    back = read_vehicle_toml(vehicle.to_toml(), is_text=True)
    assert back == vehicle and back.name == name
    assert read_vehicle_toml(dumps_toml(vehicle.to_dict()), is_text=True) == vehicle


def test_vehicle_file_with_bom_loads_like_without(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + BOLT.encode())
    assert read_vehicle_toml(path) == read_vehicle_toml(BOLT, is_text=True)
    assert read_vehicle_toml("\ufeff" + BOLT, is_text=True) == read_vehicle_toml(BOLT, is_text=True)


def test_vehicle_file_is_read_as_written(tmp_path):
    # newlines were translated when reading a file, so a file and its text could load differently
    path = tmp_path / "cr.toml"
    path.write_bytes(BOLT.replace("\n", "\r").encode())
    one_line_error(lambda: read_vehicle_toml(path), "not valid TOML")
    one_line_error(lambda: read_vehicle_toml(BOLT.replace("\n", "\r"), is_text=True), "not valid TOML")
    crlf = tmp_path / "crlf.toml"
    crlf.write_bytes(BOLT.replace("\n", "\r\n").encode())
    assert read_vehicle_toml(crlf) == read_vehicle_toml(BOLT, is_text=True)
    one_line_error(lambda: read_vehicle_toml(b"name = 1", is_text=True), "must be a string")


def write(tmp_path, data: bytes | str, name: str = "c.csv") -> Path:
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        # Python's float() took these: '1_0' as 10, Arabic-Indic digits as 12, a trailing NUL
        ("time_s,speed_kmh\n0,1_0\n1,1\n", ["non-numeric value '1_0'", "row 1 (line 2)", "plain decimal number"]),
        ("time_s,speed_kmh\n0,\u0661\u0662\n1,1\n", ["non-numeric value", "column 'speed_kmh'"]),
        ("time_s,speed_kmh\n0,1\x00\n1,1\n", ["non-numeric value '1\\x00'"]),
        ("time_s,speed_kmh\n0,1\n1,infinity\n", ["infinite value 'infinity'", "row 2 (line 3)"]),
        ("time_s,speed_kmh\n0,1\n1,1e400\n", ["'1e400'", "beyond the range of a float"]),
        # overflowing arithmetic raised RuntimeWarning, or gave an infinite duration or distance
        ("time_s,speed_m_per_s\n0,1e308\n1,1e308\n", ["distance too large"]),
        ("time_s,speed_m_per_s\n-1e308,1\n1e308,1\n", ["time_s spans", "overflow"]),
        ("time_s,speed_m_per_s,elevation_m\n0,1,1e308\n1,1,-1e308\n", ["elevation_m changes from 1e+308 m", "beyond the range of a float"]),
        ("time_s,speed_m_per_s,speed_kmh\n0,1e308,1e308\n1,-1e308,1\n", ["disagree"]),
        # a grade of 1e17 (arctan rounds to pi/2) was refused without naming the file
        ("time_s,speed_kmh,grade\n0,0,1e17\n1,1,0\n", ["c.csv", "grade 1e+17 at row 1 (line 2)"]),
        # a column name with a newline gave a message on two lines
        ('"tim\ne_s",speed_kmh\n0,0\n1,1\n', ["no time column", "tim\\ne_s"]),
        ('time_s,"speed\x1e",x\n0,0,0\n1,1,1\n', ["no speed column", "speed\\x1e"]),
        # a first line that is blank was reported as an empty file only
        ("\ntime_s,speed_kmh\n0,0\n1,1\n", ["first line is blank"]),
    ],
)
def test_cycle_csv_bad_cells_give_one_line_errors(tmp_path, text, fragments):
    path = write(tmp_path, text)
    message = one_line_error(lambda: read_cycle_csv(path), *fragments)
    assert str(path) in message


def test_cycle_csv_plain_numbers_still_load(tmp_path):
    path = write(tmp_path, "time_s,speed_kmh\n0,+0\n.5,1.\n1e0, 3.6E0 \n2,-0\n")
    cycle = read_cycle_csv(path)
    np.testing.assert_array_equal(cycle.time_s, [0.0, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(cycle.speed_m_per_s, [0.0, 1.0 / 3.6, 1.0, 0.0])


def test_cycle_csv_wide_header_is_not_slow(tmp_path):
    # a header of many names over short rows: every row is padded to the header's width
    data = (F.DATA / "cycles" / "udds.csv").read_bytes()
    wide = data.replace(b"time_s", b"time_s," + b",".join(b"c%d" % i for i in range(2000)), 1)
    path = write(tmp_path, wide)
    start = time.perf_counter()
    one_line_error(lambda: read_cycle_csv(path), "empty cell")
    assert time.perf_counter() - start < F.SLOW_S
    many_rows = data + b"".join(b"%d,0,0\n" % (2000 + k) for k in range(100_000))
    path = write(tmp_path, many_rows, "long.csv")
    start = time.perf_counter()
    assert read_cycle_csv(path).n_samples == 1370 + 100_000
    assert time.perf_counter() - start < F.SLOW_S


# --------------------------------------------------------------------------------------------------
# The measured-data loader (tractive.studies.calibrate): the two problems the campaign found there
# (fixed in calibrate.py by its author), and the cycle-reader fixes it inherits
# --------------------------------------------------------------------------------------------------

needs_calibrate = pytest.mark.skipif(F.read_measured_csv is None, reason="tractive.studies.calibrate is not there")
MEASURED = "time_s,speed_m_per_s,battery_voltage_v,battery_current_a\n0,0,350,1\n1,1,350,2\n2,2,350,3\n"


@needs_calibrate
def test_measured_run_with_overflowing_power_is_refused(tmp_path):
    # a voltage and a current whose product V * I overflows to inf loaded as a valid run
    path = write(tmp_path, MEASURED.replace("350,2", "1e300,1e10"))
    one_line_error(lambda: F.read_measured_csv(path), "overflows")


@needs_calibrate
def test_measured_missing_column_message_is_one_line(tmp_path):
    # the 'has no column' message echoed column names raw: a newline in one broke the line
    path = write(tmp_path, MEASURED.replace("battery_voltage_v", '"battery\nvolts"'))
    one_line_error(lambda: F.read_measured_csv(path), "battery_voltage_v")


@needs_calibrate
def test_measured_file_gets_the_cycle_fixes(tmp_path):
    # read_measured_csv reads cells with the cycle reader's functions, so it gets their fixes
    path = write(tmp_path, MEASURED.replace("350,2", "3_50,2"))
    one_line_error(lambda: F.read_measured_csv(path), "non-numeric value '3_50'", "battery_voltage_v")
    path = write(tmp_path, MEASURED.replace("0,0,350", "-1e308,0,350").replace("2,2,350", "1e308,2,350"))
    one_line_error(lambda: F.read_measured_csv(path), "overflow")
