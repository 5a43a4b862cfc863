"""Range against ambient temperature (tractive.studies.range_temperature) and its command."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tractive.chain.range import estimate_range
from tractive.cli.main import main
from tractive.cycles.library import load_cycle
from tractive.errors import InvalidInputError
from tractive.studies.range_temperature import (REFERENCE_TEMPERATURE_C, range_against_temperature, with_thermal_defaults,
                                                without_hvac)
from tractive.vehicle.presets import load_vehicle


@pytest.fixture(scope="module")
def leaf_table():
    return range_against_temperature(load_vehicle("nissan_leaf_2013_measured_cells"), load_cycle("udds"),
                                     [-15.0, -7.0, 10.0, 23.9, 35.0])


def test_each_row_is_the_range_of_that_temperature(leaf_table):
    vehicle, added = with_thermal_defaults(load_vehicle("nissan_leaf_2013_measured_cells"))
    assert added == ("cabin", "hvac", "pack_thermal", "warm_up") == leaf_table.defaulted
    row = leaf_table.table.iloc[1]
    on = estimate_range(vehicle, load_cycle("udds").with_ambient_temperature(-7.0), on_limit="continue")
    off = estimate_range(without_hvac(vehicle), load_cycle("udds").with_ambient_temperature(-7.0), on_limit="continue")
    assert row.range_hvac_on_km == pytest.approx(on.summary["range_km"], rel=1e-12)
    assert row.range_hvac_off_km == pytest.approx(off.summary["range_km"], rel=1e-12)
    ref = leaf_table.reference["range_hvac_on_km"]
    assert row.change_hvac_on_percent == pytest.approx(100 * (row.range_hvac_on_km / ref - 1), rel=1e-12)


def test_cold_and_hvac_shorten_the_range(leaf_table):
    t = leaf_table.table
    # heating costs range, more the colder; without HVAC the cold costs less
    assert np.all(t.range_hvac_on_km <= t.range_hvac_off_km * (1 + 1e-9))
    cold = t.set_index("ambient_temperature_c")
    assert cold.loc[-15.0, "range_hvac_on_km"] < cold.loc[-7.0, "range_hvac_on_km"] < cold.loc[10.0, "range_hvac_on_km"]
    assert cold.loc[-7.0, "hvac_share_percent"] > 25.0
    # the A/C costs range at 35 degC, and at the reference the HVAC hardly runs
    assert cold.loc[35.0, "range_hvac_on_km"] < cold.loc[35.0, "range_hvac_off_km"]
    assert abs(cold.loc[23.9, "change_hvac_on_percent"]) < 1.0
    assert REFERENCE_TEMPERATURE_C == pytest.approx(23.889, abs=1e-3)


def test_preconditioning_saves_range_in_the_cold():
    v, c = load_vehicle("nissan_leaf_2013_measured_cells"), load_cycle("udds")
    soaked = range_against_temperature(v, c, [-7.0]).table.range_hvac_on_km[0]
    warm = range_against_temperature(v, c, [-7.0], preconditioned=True).table.range_hvac_on_km[0]
    assert warm > soaked


@pytest.mark.parametrize("kwargs, message", [
    ({"temperatures_c": [-70.0]}, "outside -60 to 60"),
    ({"temperatures_c": []}, "at least one"),
    ({"temperatures_c": ["cold"]}, "must be numbers"),
    ({"temperatures_c": [-7.0, 22.0, -7.0]}, "-7 degC is given more than once"),
    ({"preconditioned": "yes"}, "preconditioned must be True or False"),
    ({"temperatures_c": ["20"]}, "must be numbers"),  # was 20 degC
    ({"temperatures_c": [True]}, "must be numbers"),  # was 1 degC
    ({"temperatures_c": [[-7.0, 22.0]]}, "a list of numbers [degC], got an array of shape (1, 2)"),  # "at least one"
])
def test_bad_input(kwargs, message):
    with pytest.raises(InvalidInputError, match=re.escape(message)):
        range_against_temperature(load_vehicle("chevrolet_bolt_2017"), load_cycle("udds"), **kwargs)


def test_a_cycle_with_its_own_temperature_is_refused():
    with pytest.raises(InvalidInputError, match="has its own ambient_temperature_c"):
        range_against_temperature(load_vehicle("chevrolet_bolt_2017"), load_cycle("udds").with_ambient_temperature(5.0))


def test_command(capsys, tmp_path):
    assert main(["range-temperature", "--vehicle", "nissan_leaf_2013_measured_cells", "--temperatures=-7,22,35", "--json",
                 "--out", str(tmp_path)]) == 0
    record = json.loads(capsys.readouterr().out)
    assert [r["ambient_temperature_c"] for r in record["rows"]] == [-7.0, 22.0, 35.0]
    assert record["thermal_tables_defaulted"] == ["cabin", "hvac", "pack_thermal", "warm_up"]
    assert {p.name for p in tmp_path.iterdir()} == {"range_temperature.csv", "range_temperature.json",
                                                    "range_temperature.png"}
    assert main(["range-temperature", "--vehicle", "nissan_leaf_2013_measured_cells", "--temperatures", "0:10:5"]) == 0
    text = capsys.readouterr().out
    assert "HVAC on km" in text and "thermal tables with their defaults" in text


@pytest.mark.parametrize("spec", ["5:1:1", "a:b:c", "0:10", "0:10:0", "-7,x"])
def test_command_refuses_bad_temperatures(capsys, spec):
    assert main(["range-temperature", "--vehicle", "chevrolet_bolt_2017", f"--temperatures={spec}"]) == 2
    err = capsys.readouterr().err
    assert "--temperatures" in err and err.count("\n") == 1


def test_command_says_how_many_temperatures_a_range_gives(capsys):
    assert main(["range-temperature", "--vehicle", "chevrolet_bolt_2017", "--temperatures=0:40:0.01"]) == 2
    err = capsys.readouterr().err
    assert "--temperatures 0:40:0.01 gives 4001 temperatures; allowed: at most 1000" in err and err.count("\n") == 1


def test_range_at_an_ambient_temperature_on_the_command_line(capsys):
    assert main(["range", "--vehicle", "nissan_leaf_2013_measured_cells", "--cycle", "udds", "--json"]) == 0
    warm = json.loads(capsys.readouterr().out)["range_km"]
    assert main(["range", "--vehicle", "nissan_leaf_2013_measured_cells", "--cycle", "udds", "--json",
                 "--ambient-temperature", "-7"]) == 0
    cold = json.loads(capsys.readouterr().out)["range_km"]
    assert cold < warm  # the air is denser (no thermal tables: nothing else)
    assert main(["range", "--vehicle", "nissan_leaf_2013_measured_cells", "--cycle", "udds",
                 "--ambient-temperature", "-300"]) == 2
    assert "ambient_temperature_c = -300 degC is out of range" in capsys.readouterr().err


def test_a_keyword_typo_names_the_parameter():
    with pytest.raises(TypeError, match=r"'temperatures' \(did you mean 'temperatures_c'\?\)"):
        range_against_temperature(load_vehicle("chevrolet_bolt_2017"), load_cycle("udds"), temperatures=[0.0])
