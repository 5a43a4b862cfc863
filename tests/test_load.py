"""Reading saved results back (tractive.output.load): the same numbers and dtypes, and a folder that
is empty, partial, cut short or edited refused with one line instead of read as a shorter run."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pandas as pd
import pytest

import tractive
from tractive.errors import InvalidInputError
from tractive.output.load import folder_kind, read_range, read_result


@pytest.fixture(scope="module")
def bolt():
    return tractive.simulate(tractive.load_vehicle("chevrolet_bolt_2017"), tractive.load_cycle("udds"))


@pytest.fixture(scope="module")
def saved(bolt, tmp_path_factory):
    folder = tmp_path_factory.mktemp("saved") / "bolt"
    bolt.save(folder, figures=False)
    return folder


def copy(saved, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(saved, out)
    return out


def test_a_csv_folder_reads_back_with_the_results_dtypes(bolt, saved):
    back = read_result(saved)
    ts, bt = bolt.timeseries, back.timeseries
    assert list(bt.columns) == list(ts.columns)
    # CSV made time_s, grade_rad and the zero powers int64 before; every float column is float again
    assert {c: str(bt[c].dtype) for c in bt.columns if c != "mode"} == {c: str(ts[c].dtype) for c in ts.columns
                                                                        if c != "mode"}
    for c in ts.columns:
        if ts[c].dtype.kind == "f":  # 10 significant digits in the file
            np.testing.assert_allclose(bt[c].to_numpy(), ts[c].to_numpy(), rtol=1e-9, atol=1e-12, err_msg=c)
    assert (bt["mode"].astype(str) == ts["mode"].astype(str)).all()
    assert back.summary == json.loads(json.dumps(bolt.summary)) and back.ledger == bolt.ledger


def test_a_parquet_folder_and_the_papers_read_back_exactly(bolt, tmp_path):
    bolt.save(tmp_path / "pq", figures=False, fmt="parquet")
    pd.testing.assert_frame_equal(read_result(tmp_path / "pq").timeseries, bolt.timeseries, check_column_type=False)
    paper = tractive.run_paper()
    paper.save(tmp_path / "paper", figures=False)
    back = read_result(tmp_path / "paper").timeseries
    assert back["quadrant"].dtype == paper.timeseries["quadrant"].dtype == np.int8
    assert all(back[c].dtype == np.float64 for c in back.columns if c not in ("mode", "quadrant"))


def _cut_rows(folder, keep):
    path = folder / "timeseries.csv"
    lines = path.read_text().splitlines(keepends=True)
    path.write_text("".join(lines[:keep]))


@pytest.mark.parametrize(("damage", "message"), [
    (lambda f: _cut_rows(f, 1000), "spans 998 s but summary.json says the run lasted 1369 s"),  # at a row boundary
    (lambda f: (f / "timeseries.csv").write_text((f / "timeseries.csv").read_text()[:50_000]), "is empty at row"),
    (lambda f: _cut_rows(f, 1), "holds no rows"),
    (lambda f: (f / "timeseries.csv").write_text(""), "timeseries.csv is empty"),
    (lambda f: pd.read_csv(f / "timeseries.csv").drop(columns=["soc"]).to_csv(f / "timeseries.csv", index=False),
     "lacks the column(s) soc"),
    (lambda f: pd.read_csv(f / "ledger.csv").drop(index=6).to_csv(f / "ledger.csv", index=False),
     "ledger.csv no longer balances as it was saved"),
    (lambda f: (f / "ledger.csv").write_text(""), "ledger.csv is empty"),
    (lambda f: (f / "summary.json").write_text("[1, 2]"), "not a tractive summary"),
])
def test_a_damaged_folder_is_refused_in_one_line(saved, tmp_path, damage, message):
    # before: a cut file gave a report of a shorter run (rc 0), an empty one an internal error
    folder = copy(saved, tmp_path)
    damage(folder)
    with pytest.raises(InvalidInputError) as err:
        read_result(folder)
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_cut_range_trace_is_refused(tmp_path):
    r = tractive.estimate_range(tractive.load_vehicle("nissan_leaf_24kwh_2016"), tractive.load_cycle("udds"))
    folder = tmp_path / "range"
    folder.mkdir()
    (folder / "range.json").write_text(json.dumps(r.summary))
    text = r.soc_trace.to_csv(index=False)
    (folder / "soc_trace.csv").write_text(text)
    back = read_range(folder)
    assert back.summary == r.summary and back.soc_trace["time_s"].dtype == np.float64
    (folder / "soc_trace.csv").write_text(text[: len(text) // 2 - 3])
    with pytest.raises(InvalidInputError, match="soc_trace.csv: .* is empty at row|soc_trace.csv ends at t = "):
        read_range(folder)
    lines = text.splitlines(keepends=True)
    (folder / "soc_trace.csv").write_text("".join(lines[: len(lines) // 2]))  # at a row boundary
    with pytest.raises(InvalidInputError, match="the trace is cut short"):
        read_range(folder)


def test_a_folder_that_is_no_path_is_one_line():
    for call in (folder_kind, read_result, read_range):
        with pytest.raises(InvalidInputError, match="folder must be a file path"):
            call(3)


def test_the_columns_a_saved_run_must_hold_are_columns_of_a_run():
    """RUN_COLUMNS is written out here (output cannot import the chain): every name must be a column of
    what simulate() gives, with and without the thermal models, so that a saved run always reads back."""
    from tractive.output.load import RUN_COLUMNS
    from tractive.vehicle.params import with_thermal_defaults

    bolt = tractive.load_vehicle("chevrolet_bolt_2017")
    for vehicle in (bolt, with_thermal_defaults(bolt)[0]):
        columns = set(tractive.simulate(vehicle, tractive.load_cycle("udds")).timeseries.columns)
        assert set(RUN_COLUMNS) <= columns, sorted(set(RUN_COLUMNS) - columns)
