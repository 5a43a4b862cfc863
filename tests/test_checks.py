"""The checks at the package's boundary (tractive._checks): numbers that are not numbers, flags that
are not booleans, and keyword typos."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tractive._checks import as_finite_array, check_flag, check_numbers, is_integer_number, keyword_hints, suggest
from tractive.errors import InvalidInputError


@pytest.mark.parametrize(("values", "what"), [
    (["1.5", "2"], "text"),
    ("12", "text"),
    (np.array(["1", "2"]), "text"),
    (pd.Series(["1", "2"], dtype="string"), "text"),
    ([0, "1"], "text"),
    ([True, False], "true/false values"),
    (np.array([1.0, 2.0]) > 1.0, "true/false values"),
    ([1.0, True], "true/false values"),
    (np.array([1 + 1j, 2]), "complex numbers"),
    (pd.date_range("2024-01-01", periods=3, freq="s"), "dates and times"),
    (pd.to_timedelta([0, 1, 2], unit="s"), "durations"),
])
def test_what_numpy_would_turn_into_floats_silently_is_refused(values, what):
    # each of these converts to a float array without a word (and a complex one drops its imaginary part)
    with pytest.raises(InvalidInputError, match=f"x must be numeric \\[s\\], got {what}"):
        check_numbers("x", values, "s")
    with pytest.raises(InvalidInputError, match=what):
        as_finite_array("x", values, "s")


def test_a_date_column_is_told_how_to_give_seconds():
    with pytest.raises(InvalidInputError, match=r"seconds since the start .*total_seconds\(\)"):
        as_finite_array("time_s", pd.Series(pd.date_range("2024-01-01", periods=3, freq="s")), "s")


@pytest.mark.parametrize("values", [[1, 2], np.arange(3), np.arange(3.0), pd.Series([1.0, 2.0]),
                                    pd.array([1, 2], dtype="Int64"), [np.float32(1.0), 2], (1, 2.5)])
def test_numbers_of_any_numeric_type_pass(values):
    check_numbers("x", values)
    np.testing.assert_array_equal(as_finite_array("x", values), np.asarray(values, dtype=float))


@pytest.mark.parametrize("value", ["no", "False", 0, 1, None, np.array(True), [True]])
def test_a_flag_is_true_or_false(value):
    with pytest.raises(InvalidInputError, match="overwrite must be True or False"):
        check_flag("overwrite", value)


def test_a_flag_of_numpy_is_a_bool():
    assert check_flag("x", np.True_) is True and check_flag("x", False) is False


def test_an_unknown_keyword_names_the_nearest_one():
    @keyword_hints
    def run(vehicle, cycle, *, on_limit="error", initial_soc=None):
        """Doc."""
        return vehicle, on_limit

    assert run(1, 2, on_limit="continue") == (1, "continue")
    assert run.__doc__ == "Doc." and run.__name__ == "run"
    with pytest.raises(TypeError, match=r"run\(\) got an unexpected keyword argument 'onlimit' \(did you mean "
                                        r"'on_limit'\?\); allowed: vehicle, cycle, on_limit, initial_soc"):
        run(1, 2, onlimit="continue")
    with pytest.raises(TypeError, match="missing 1 required positional argument"):  # Python's own, unchanged
        run(1)


def test_a_type_error_from_inside_the_function_is_left_alone():
    @keyword_hints
    def broken(x, *, y=1):
        return x + "a"

    with pytest.raises(TypeError, match="unsupported operand"):
        broken(1, y=2)


def test_suggest_takes_any_key():
    assert suggest("body.mass", ["body.mass_kg", "x"]) == " (did you mean 'body.mass_kg'?)"
    assert suggest(3, ["body.mass_kg"]) == "" and suggest("a", [3, "b"]) == ""


@pytest.mark.parametrize("value, expected", [(3, True), (np.int64(3), True), (0, True), (True, False), (np.bool_(True), False),
                                             (3.0, False), (np.float64(3.0), False), ("3", False), (None, False)])
def test_is_integer_number_takes_integers_only(value, expected):
    # a count or a variant number: a bool or a whole float is not one (True was variant 1, 3.0 a chunk)
    assert is_integer_number(value) is expected
