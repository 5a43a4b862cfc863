import itertools
import re
from pathlib import Path
import json
import os
import sys

import numpy as np
import pandas as pd
import pytest

from tractive.chain.batch import simulate_batch
from tractive.errors import InvalidInputError
from tractive.studies.sweep.run import MANIFEST, MAX_VARIANTS, read_sweep_spec, read_sweep_table, run_sweep, sweep_spec_from_dict

pytest.importorskip("pyarrow")

GRID = """
name = "capacity x mass"
vehicle = "chevrolet_bolt_2017"
cycles = ["hwfet", "udds"]
chunk_size = 4
[grid]
"battery.capacity_ah" = [120, 160, 200]
"body.mass_kg" = { start = 1500, stop = 2100, num = 4 }
"""

MC = """
vehicle = "chevrolet_bolt_2017"
cycles = ["hwfet"]
[monte_carlo]
samples = 64
seed = 1
method = "{method}"
[monte_carlo.parameters]
"body.mass_kg" = {{ distribution = "uniform", low = 1500, high = 2100 }}
"body.drag_coefficient" = {{ distribution = "normal", mean = 0.29, std = 0.01 }}
"auxiliary.power_w" = {{ distribution = "truncated_normal", mean = 300, std = 200, low = 0, high = 600 }}
"battery.capacity_ah" = {{ distribution = "triangular", low = 120, mode = 150, high = 200 }}
"transmission.gear_ratio" = {{ distribution = "lognormal", median = 7.05, sigma = 0.05 }}
"""


def write(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def spec_of(tmp_path, text):
    return read_sweep_spec(write(tmp_path, text))


def batch_table(spec):
    design = spec.design()
    return simulate_batch(spec.vehicle, list(spec.cycles), {k: design[k].to_numpy() for k in design}).table


# -- the specification ------------------------------------------------------------------------------

def test_grid_design_is_the_cartesian_product(tmp_path):
    spec = spec_of(tmp_path, GRID)
    design = spec.design()
    masses = np.linspace(1500, 2100, 4)
    expected = list(itertools.product([120.0, 160.0, 200.0], masses))
    assert list(design.columns) == ["battery.capacity_ah", "body.mass_kg"]
    assert [tuple(r) for r in design.itertuples(index=False)] == expected
    assert spec.n_variants == 12 and spec.n_chunks == 3
    assert [c.name for c in spec.cycles] == ["hwfet", "udds"]
    assert spec.to_dict()["grid"]["body.mass_kg"] == list(masses)


def test_step_ranges_and_relative_paths(tmp_path):
    (tmp_path / "sub").mkdir()
    from tractive.cycles import load_cycle, write_cycle_csv

    write_cycle_csv(load_cycle("wltc_class3b:low"), tmp_path / "sub" / "mine.csv")
    text = GRID.replace('cycles = ["hwfet", "udds"]', 'cycles = ["mine.csv"]').replace(
        "num = 4", "step = 200")
    spec = read_sweep_spec(write(tmp_path / "sub", text))
    assert spec.cycles[0].name == "mine"
    assert list(spec.design()["body.mass_kg"].unique()) == [1500.0, 1700.0, 1900.0, 2100.0]


@pytest.mark.parametrize("edit, message", [
    (lambda t: t + 'chunk_sise = 3\n', "unknown key 'chunk_sise' (did you mean 'chunk_size'?)"),
    (lambda t: t.replace("[grid]", "[monte_carlo]\nsamples = 4\n[grid]"), "not both"),
    (lambda t: t.split("[grid]")[0], "neither is given"),
    (lambda t: t.replace('"body.mass_kg"', '"body.mass_kilo"'),
     "'body.mass_kilo' cannot be varied (did you mean 'body.mass_kg'?)"),
    (lambda t: t.replace("[120, 160, 200]", "[]"), "grid.battery.capacity_ah is an empty list"),
    (lambda t: t.replace("[120, 160, 200]", "[120, 120]"), "repeats a value"),
    (lambda t: t.replace("[120, 160, 200]", '"120"'), "must be a list of numbers or a range table"),
    (lambda t: t.replace("[120, 160, 200]", "[120, true]"), "capacity_ah[1] must be a finite number"),
    (lambda t: t.replace("stop = 2100", "stop = 1500"), "start and stop are equal"),
    (lambda t: t.replace("num = 4", "num = 0"), "num = 0 must be >= 1"),
    (lambda t: t.replace("num = 4", "num = 1"), "num = 1 gives one value, but start (1500) and stop (2100) differ"),
    (lambda t: t.replace("num = 4", "num = 4, step = 1"), "must be a list or {start, stop, num}"),
    (lambda t: t.replace("num = 4", "step = -100"), "step -100 does not lead from 1500 to 2100"),
    (lambda t: t.replace("num = 4", "nums = 4"), "unknown key of grid.body.mass_kg 'nums'"),
    (lambda t: t.replace("[120, 160, 200]", "[120, -5]"), "grid.battery.capacity_ah: battery.capacity_ah = -5"),
    (lambda t: t.replace("chunk_size = 4", "chunk_size = 0"), "chunk_size must be a whole number >= 1"),
    (lambda t: t.replace('"hwfet", "udds"', '"hwfet", "hwfet"'), "'hwfet' is given twice"),
    (lambda t: t.replace('"hwfet", "udds"', '"hwfett"'), "unknown drive cycle 'hwfett'"),
    (lambda t: t.replace('cycles = ["hwfet", "udds"]', ""), "cycles is missing"),
    (lambda t: t.replace("chevrolet_bolt_2017", "chevrolet_bolt_2071"), "vehicle: unknown vehicle preset"),
    (lambda t: t + "on_limit = 'stop'\n", "on_limit must be 'continue' or 'error'"),
    (lambda t: t + "= = =\n", "not valid TOML"),
    (lambda t: t + "x = " + "[" * 2000 + "]" * 2000 + "\n", "nested too deeply"),
    (lambda t: t.replace("[120, 160, 200]", "[120, 1" + "0" * 400 + "]"), "capacity_ah[1] must be a finite number"),
    (lambda t: t.replace("num = 4", "num = 10_000_000_000"), f"is too many; a sweep holds at most {MAX_VARIANTS:,}"),
    (lambda t: t.replace("num = 4", "step = 1e-300"), "gives too many values"),
    (lambda t: t.replace("start = 1500, stop = 2100", "start = -1e308, stop = 1e308"), "body.mass_kg = "),
    (lambda t: t.replace("[120, 160, 200]", "{ start = 1, stop = 1e4, num = 10000 }").replace("num = 4", "num = 10000"),
     f"[grid] holds 1e+08 variants; a sweep holds at most {MAX_VARIANTS:,}"),
    (lambda t: t.replace("chevrolet_bolt_2017", "x" * 5000), "vehicle: "),
    (lambda t: t.replace('"hwfet", "udds"', '"' + "y" * 5000 + '"'), "cycles: "),
])
def test_grid_errors(tmp_path, edit, message):
    text = edit(GRID)
    if "on_limit" in text:  # keys after [grid] would land in the table: put it on top
        text = "on_limit = 'stop'\n" + text.replace("on_limit = 'stop'\n", "")
    if "chunk_sise" in text:
        text = "chunk_sise = 3\n" + text.replace("chunk_sise = 3\n", "")
    with pytest.raises(InvalidInputError) as info:
        spec_of(tmp_path, text)
    text = str(info.value)
    assert message in text and "\n" not in text and text.startswith("sweep spec '")


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace('"sobol"', '"sobolev"'), "unknown monte_carlo.method 'sobolev' (did you mean 'sobol'?)"),
    (lambda t: t.replace("samples = 64", "samples = 0"), "monte_carlo.samples must be a whole number >= 1"),
    (lambda t: t.replace("samples = 64", "samples = -3"), "monte_carlo.samples must be a whole number >= 1"),
    (lambda t: t.replace("samples = 64", "samples = 100"), "Sobol sampling needs a power of 2 (64 or 128)"),
    (lambda t: t.replace("samples = 64\n", ""), "needs samples"),
    (lambda t: t.replace("seed = 1", "seed = -1"), "monte_carlo.seed must be a whole number from 0"),
    (lambda t: t.replace("samples = 64", "samples = 1_000_000_000_000"), "is too many"),
    (lambda t: t.replace("seed = 1", "sed = 1"), "unknown key of [monte_carlo] 'sed' (did you mean 'seed'?)"),
    (lambda t: t.replace('"uniform"', '"uniformly"'), "unknown distribution 'uniformly' (did you mean 'uniform'?)"),
    (lambda t: t.replace("std = 0.01", "sd = 0.01"), "unknown key of monte_carlo.parameters.body.drag_coefficient"),
    (lambda t: t.replace("mean = 0.29, std = 0.01", "mean = 0.29"), "missing std"),
    (lambda t: t.replace("std = 0.01", "std = 0"), "std = 0 must be > 0"),
    (lambda t: t.replace("low = 1500, high = 2100", "low = 2100, high = 1500"), "low (2100) must be below high"),
    (lambda t: t.replace("mode = 150", "mode = 250"), "mode (250) must lie between low and high"),
    (lambda t: t.replace('"body.drag_coefficient" = {', '"body.drag_coefficient" = 3 #'), "must be a table"),
    (lambda t: t.replace("mean = 0.29, std = 0.01", "mean = 0.29, std = 0.2"),
     "monte_carlo: body.drag_coefficient = "),
    (lambda t: t.split("[monte_carlo.parameters]")[0], "must give at least one parameter"),
    (lambda t: t.replace("std = 0.01", "std = 1e308"), "body.drag_coefficient = "),
    (lambda t: t.replace("low = 1500, high = 2100", "low = -1e308, high = 1e308"), "body.mass_kg = "),
])
def test_monte_carlo_errors(tmp_path, edit, message):
    with pytest.raises(InvalidInputError) as info:
        spec_of(tmp_path, edit(MC.format(method="sobol")))
    assert message in str(info.value) and "\n" not in str(info.value)


def test_a_byte_order_mark_is_accepted_and_bad_utf8_refused(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + GRID.encode())
    assert read_sweep_spec(path) == spec_of(tmp_path, GRID)
    path.write_bytes(GRID.encode() + b"# \xff\n")
    with pytest.raises(InvalidInputError, match="not UTF-8 text"):
        read_sweep_spec(path)


def test_missing_file_and_not_a_table(tmp_path):
    with pytest.raises(InvalidInputError, match="cannot be read"):
        read_sweep_spec(tmp_path / "nope.toml")
    with pytest.raises(InvalidInputError, match="must be a table"):
        sweep_spec_from_dict([1, 2])


@pytest.mark.parametrize("method", ["sobol", "latin_hypercube", "random"])
def test_monte_carlo_is_deterministic_and_in_bounds(tmp_path, method):
    spec = spec_of(tmp_path, MC.format(method=method))
    a, b = spec.design(), spec.design()
    pd.testing.assert_frame_equal(a, b)
    again = spec_of(tmp_path, MC.format(method=method)).design()
    pd.testing.assert_frame_equal(a, again)
    other = spec_of(tmp_path, MC.format(method=method).replace("seed = 1", "seed = 2")).design()
    assert not np.array_equal(a.to_numpy(), other.to_numpy())
    assert a.shape == (64, 5) and np.isfinite(a.to_numpy()).all()
    assert a["body.mass_kg"].between(1500, 2100).all()
    assert a["auxiliary.power_w"].between(0, 600).all()
    assert a["battery.capacity_ah"].between(120, 200).all()
    assert a["body.drag_coefficient"].mean() == pytest.approx(0.29, abs=0.005)
    assert a["transmission.gear_ratio"].median() == pytest.approx(7.05, rel=0.02)
    if method != "random":  # stratified: every 1/64th of the mass range holds one sample
        bins = np.floor((a["body.mass_kg"] - 1500) / 600 * 64).astype(int)
        assert sorted(bins) == list(range(64))


# -- running ----------------------------------------------------------------------------------------

def test_a_run_in_process_equals_simulate_batch(tmp_path):
    spec = spec_of(tmp_path, GRID.replace("chunk_size = 4", "chunk_size = 100"))
    assert spec.n_chunks == 1
    table = run_sweep(spec, tmp_path / "out", progress=False)
    direct = batch_table(spec)
    assert list(table.columns[:4]) == ["variant", "cycle", "battery.capacity_ah", "body.mass_kg"]
    pd.testing.assert_frame_equal(table, direct[table.columns])
    assert sorted(os.listdir(tmp_path / "out")) == [MANIFEST, "part-00000.parquet"]
    manifest = json.loads((tmp_path / "out" / MANIFEST).read_text())
    assert manifest["n_chunks"] == 1 and manifest["spec"]["name"] == "capacity x mass"
    pd.testing.assert_frame_equal(read_sweep_table(tmp_path / "out"), table)


def test_chunks_in_worker_processes_equal_simulate_batch(tmp_path):
    spec = spec_of(tmp_path, MC.format(method="latin_hypercube").replace("cycles = [\"hwfet\"]",
                                                                         "cycles = [\"hwfet\", \"udds\"]\nchunk_size = 40"))
    table = run_sweep(spec, tmp_path / "out", progress=False, workers=2)
    assert spec.n_chunks == 2 and len(table) == 128
    pd.testing.assert_frame_equal(table, batch_table(spec)[table.columns])


def test_resume_after_an_interrupted_chunk(tmp_path, capsys):
    spec = spec_of(tmp_path, GRID)
    out = tmp_path / "out"
    first = run_sweep(spec, out, workers=1)
    assert "sweep: 3/3 chunks in" in capsys.readouterr().err
    parts = sorted(out.glob("part-*.parquet"))
    assert len(parts) == 3
    mtimes = {p.name: p.stat().st_mtime_ns for p in parts}
    # an interrupted chunk: its file gone, a temporary file of the write left, and a truncated copy
    victim = out / "part-00001.parquet"
    data = victim.read_bytes()
    victim.unlink()
    (out / ".part-00002.parquet.x1y2.part").write_bytes(data[:100])
    broken = out / "part-00002.parquet"
    broken.write_bytes(data[: len(data) // 2])
    with pytest.raises(InvalidInputError, match="part-00001.parquet is missing or incomplete"):
        read_sweep_table(out)
    again = run_sweep(spec, out, workers=1)
    err = capsys.readouterr().err
    assert "sweep: 3/3 chunks" in err and "kept 1 of 3 chunks already done, 2 to run" in err
    pd.testing.assert_frame_equal(again, first)
    assert (out / "part-00000.parquet").stat().st_mtime_ns == mtimes["part-00000.parquet"]
    assert victim.exists() and broken.stat().st_size > len(data) // 2
    assert not list(out.glob(".part-*"))
    # everything done: nothing runs, nothing is rewritten
    before = {p.name: p.stat().st_mtime_ns for p in out.glob("part-*.parquet")}
    pd.testing.assert_frame_equal(run_sweep(spec, out), first)
    assert capsys.readouterr().err == f"sweep: resumed in {out}: kept 3 of 3 chunks already done, 0 to run\n"
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("part-*.parquet")} == before


def test_a_folder_of_another_sweep_is_refused(tmp_path):
    out = tmp_path / "out"
    spec = spec_of(tmp_path, GRID.replace("chunk_size = 4", "chunk_size = 100"))
    run_sweep(spec, out, progress=False)
    other = spec_of(tmp_path, GRID.replace("chunk_size = 4", "chunk_size = 100").replace("200]", "210]"))
    with pytest.raises(InvalidInputError, match="holds a different sweep \\(design_hash differ\\)"):
        run_sweep(other, out, progress=False)
    with pytest.raises(InvalidInputError, match="already holds this sweep"):
        run_sweep(spec, out, progress=False, resume=False)
    table = run_sweep(other, out, progress=False, overwrite=True)
    assert table["battery.capacity_ah"].max() == 210
    (out / MANIFEST).unlink()
    with pytest.raises(InvalidInputError, match="holds part files but no _sweep.json"):
        run_sweep(other, out, progress=False)
    (tmp_path / "file").write_text("x")
    with pytest.raises(InvalidInputError, match="is not a folder"):
        run_sweep(other, tmp_path / "file", progress=False)
    with pytest.raises(InvalidInputError, match="not a sweep folder"):
        read_sweep_table(tmp_path)


def test_bad_run_arguments(tmp_path, monkeypatch):
    spec = spec_of(tmp_path, GRID)
    with pytest.raises(InvalidInputError, match="spec must be a SweepSpec"):
        run_sweep({"a": 1}, tmp_path / "out")
    with pytest.raises(InvalidInputError, match="workers must be"):
        run_sweep(spec, tmp_path / "out", workers=0)
    monkeypatch.setattr(os, "cpu_count", lambda: 4)
    with pytest.raises(InvalidInputError, match="workers = 1000 .* more than this machine's 4 cores; allowed: 1 to 4"):
        run_sweep(spec, tmp_path / "out", workers=1000)  # a thousand processes, each with numba loaded
    assert not (tmp_path / "out").exists()
    monkeypatch.undo()
    with pytest.raises(InvalidInputError, match="scheduler must be None"):
        run_sweep(spec, tmp_path / "out", scheduler=3, progress=False)
    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(InvalidInputError, match=r"pip install 'tractive\[dask\]'"):
        run_sweep(spec, tmp_path / "out2", scheduler="tcp://127.0.0.1:1", progress=False)


def test_dask_local_cluster_equals_the_local_run(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = spec_of(tmp_path, GRID)
    local = run_sweep(spec, tmp_path / "local", progress=False, workers=1)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, protocol="tcp",
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = run_sweep(spec, tmp_path / "dask", scheduler=client, progress=False)
        assert cluster.scheduler_address.startswith("tcp://")
        by_address = run_sweep(spec, tmp_path / "tcp", scheduler=cluster.scheduler_address, progress=False)
        failing = spec_of(tmp_path, GRID.replace("[grid]", 'on_limit = "error"\n[grid]\n"motor.max_power_w" = [150e3, 5e3]')
                          .replace('"hwfet", "udds"', '"us06"'))
        from tractive.errors import InfeasibleDemandError

        with pytest.raises(InfeasibleDemandError, match="^variant "):
            run_sweep(failing, tmp_path / "fail", scheduler=client, progress=False)
    pd.testing.assert_frame_equal(remote, local)
    pd.testing.assert_frame_equal(by_address, local)


# -- report -----------------------------------------------------------------------------------------

def test_grid_report(tmp_path):
    from tractive.studies.sweep.report import sweep_report

    spec = spec_of(tmp_path, GRID.replace("chunk_size = 4", "chunk_size = 100"))
    table = run_sweep(spec, tmp_path / "out", progress=False)
    report = sweep_report(tmp_path / "out")
    names = sorted(p.name for p in report["files"])
    assert names == ["grid_battery_capacity_ah.csv", "grid_battery_capacity_ah.png", "grid_body_mass_kg.csv",
                     "grid_body_mass_kg.png", "grid_heatmap.png"]
    assert report["kind"] == "grid" and report["status"] == {"ok": 24}
    mass = pd.read_csv(tmp_path / "out" / "_report" / "grid_body_mass_kg.csv")
    assert len(mass) == 2 * 4
    hw = table[(table.cycle == "hwfet") & (table["body.mass_kg"] == 1500)]
    row = mass[(mass.cycle == "hwfet") & (mass["body.mass_kg"] == 1500)].iloc[0]
    assert row["consumption_wh_per_km_mean"] == pytest.approx(hw["consumption_wh_per_km"].mean(), rel=1e-6)
    assert row["consumption_wh_per_km_max"] == pytest.approx(hw["consumption_wh_per_km"].max(), rel=1e-6)
    cap = pd.read_csv(tmp_path / "out" / "_report" / "grid_battery_capacity_ah.csv")
    assert cap.groupby("cycle")["range_km_mean"].is_monotonic_increasing.all()  # more charge, more range
    with pytest.raises(InvalidInputError, match="already holds a report"):
        sweep_report(tmp_path / "out")
    assert len(sweep_report(tmp_path / "out", overwrite=True, figures=False)["files"]) == 2


def test_monte_carlo_report_ranks_the_sensitivities(tmp_path):
    from tractive.studies.sweep.report import standardised_regression_coefficients, sweep_report

    spec = spec_of(tmp_path, MC.format(method="sobol").replace("samples = 64", "samples = 128"))
    run_sweep(spec, tmp_path / "out", progress=False)
    report = sweep_report(tmp_path / "out")
    assert sorted(p.name for p in report["files"]) == ["mc_consumption.png", "mc_percentiles.csv",
                                                       "mc_sensitivity.csv", "mc_tornado.png"]
    s = report["sensitivity"]
    assert set(s["metric"]) == {"consumption_wh_per_km", "range_km"}
    ranges = s[s.metric == "range_km"].sort_values("rank")
    assert ranges["parameter"].iloc[0] == "battery.capacity_ah"  # the charge decides the range
    s = s[s.metric == "consumption_wh_per_km"]
    # on the highway: mass (1500-2100 kg) and drag matter, the pack's charge barely does
    top = list(s.sort_values("rank")["parameter"])
    assert set(top[:2]) == {"body.mass_kg", "body.drag_coefficient"}
    assert s.set_index("parameter").loc["body.mass_kg", "src"] > 0
    assert s["r2"].iloc[0] > 0.95
    p = report["percentiles"].set_index("metric").loc["consumption_wh_per_km"]
    assert p["p5"] < p["p50"] < p["p95"]
    # the SRC of an exactly linear model: its coefficients times std(x)/std(y)
    rng = np.random.default_rng(0)
    x = pd.DataFrame({"a": rng.normal(size=500), "b": rng.normal(size=500) * 3, "c": np.ones(500)})
    src, r2 = standardised_regression_coefficients(x, 2 * x["a"] - x["b"])
    sy = (2 * x["a"] - x["b"]).std(ddof=0)
    assert src["a"] == pytest.approx(2 * x["a"].std(ddof=0) / sy) and src["c"] == 0 and r2 == pytest.approx(1)


def test_a_grid_value_out_of_range_names_the_first_variant_that_holds_it(tmp_path):
    """An axis is checked alone; its value i first appears in variant i x (the product of the later
    axes' lengths), the number sweep-design prints for it."""
    text = """
vehicle = "chevrolet_bolt_2017"
cycles = ["udds"]
[grid]
"battery.initial_soc" = [0.5, 0.9, 1.5]
"body.mass_kg" = [1500, 1600]
"auxiliary.power_w" = [0, 100, 200]
"""
    with pytest.raises(InvalidInputError, match=r"battery.initial_soc = 1.5 \(variant 12\) is out of range"):
        spec_of(tmp_path, text)
    design = spec_of(tmp_path, text.replace("1.5]", "0.7]")).design()
    assert design["battery.initial_soc"].iloc[12] == 0.7 and (design["battery.initial_soc"].iloc[:12] != 0.7).all()
    with pytest.raises(InvalidInputError, match=r"auxiliary.power_w = -5 \(variant 1\) is out of range"):
        spec_of(tmp_path, text.replace("1.5]", "0.7]").replace("[0, 100, 200]", "[0, -5]"))


def test_on_limit_error_stops_the_sweep_and_keeps_the_finished_chunks(tmp_path):
    from tractive.errors import InfeasibleDemandError

    text = """
vehicle = "chevrolet_bolt_2017"
cycles = ["hwfet"]
chunk_size = 1
on_limit = "error"
[grid]
"motor.max_power_w" = [150e3, 5e3]
"""  # (on US06 the Bolt's grip holds it at t = 50 s: a trace miss at full power too)
    spec = spec_of(tmp_path, text)
    out = tmp_path / "out"
    with pytest.raises(InfeasibleDemandError, match="^variant 1 on hwfet: .*Set on_limit = \"continue\" in the spec") as err:
        run_sweep(spec, out, progress=False, workers=1)
    assert "--on-limit" not in str(err.value)  # an option the sweep command does not have
    assert sorted(p.name for p in out.glob("part-*")) == ["part-00000.parquet"]
    relaxed = spec_of(tmp_path, text.replace('"error"', '"continue"'))
    with pytest.raises(InvalidInputError, match="on_limit differ"):
        run_sweep(relaxed, out, progress=False)
    table = run_sweep(relaxed, out, progress=False, overwrite=True, workers=1)
    assert list(table["status"]) == ["ok", "trace_miss"]


def test_overwriting_a_sweep_removes_its_report(tmp_path, monkeypatch):
    from tractive.studies.sweep import run as sweep_module
    from tractive.studies.sweep.report import sweep_report

    out = tmp_path / "out"
    spec = spec_of(tmp_path, GRID)
    monkeypatch.setattr(sweep_module, "_main_is_importable", lambda: False)  # e.g. `python -c`: no pool
    run_sweep(spec, out, progress=False)
    sweep_report(out, figures=False)
    (out / "_report" / "notes.txt").write_text("mine")
    run_sweep(spec, out, progress=False, resume=False, overwrite=True)
    assert sorted(p.name for p in (out / "_report").iterdir()) == ["notes.txt"]


def test_progress_is_a_rich_bar_on_a_terminal(tmp_path, monkeypatch):
    import io

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen = Terminal()
    monkeypatch.setattr(sys, "stderr", screen)
    run_sweep(spec_of(tmp_path, GRID), tmp_path / "out", workers=1)
    text = screen.getvalue()
    assert "sweep" in text and "3/3" in text and "chunks" in text
    assert "sweep: 3/3 chunks in" not in text  # the bar, not the plain line of a log


def test_a_killed_sweep_resumes_to_the_same_table(tmp_path):
    """Start a sweep in another process, kill it once a chunk is on disk, resume, compare."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from tractive.studies.sweep.run import read_sweep_spec, read_sweep_table, run_sweep

    spec_file = tmp_path / "spec.toml"
    spec_file.write_text(
        'name = "kill test"\nvehicle = "chevrolet_bolt_2017"\ncycles = ["udds", "hwfet"]\nchunk_size = 40\n'
        '[grid]\n"body.mass_kg" = { start = 1500, stop = 2300, num = 40 }\n'
        '"auxiliary.power_w" = [0, 500, 1000, 1500, 2000, 2500, 3000, 3500, 4000, 4500]\n'
    )
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "tractive", "sweep", str(spec_file), "--out", str(out), "--quiet"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None and not list(out.glob("part-*.parquet")):
        time.sleep(0.05)
    if proc.poll() is None:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before = sorted(p.name for p in out.glob("part-*.parquet"))
    assert done_before, "the sweep wrote no chunk before it was killed"
    assert len(done_before) < 10, "the sweep finished before it could be killed: make it longer"
    mtimes = {p.name: p.stat().st_mtime_ns for p in out.glob("part-*.parquet")}
    spec = read_sweep_spec(spec_file)
    resumed = run_sweep(spec, out, progress=False)
    # the chunks finished before the kill are kept, not recomputed
    for name in done_before:
        assert (out / name).stat().st_mtime_ns == mtimes[name]
    fresh = run_sweep(spec, tmp_path / "fresh", progress=False)
    pd.testing.assert_frame_equal(resumed, fresh)
    pd.testing.assert_frame_equal(read_sweep_table(out), fresh)
    assert not list(out.glob("*.tmp")) and not list(out.glob(".*part*"))


def test_sobol_estimators_on_an_additive_model():
    """f = 2 x1 + x2 with x uniform on (0, 1): V1 = 4/12, V2 = 1/12, so S1 = 0.8, S2 = 0.2, and with
    no interactions the total-order indices equal the first-order ones."""
    from tractive.studies.sweep.run import sweep_spec_from_dict
    from tractive.studies.sweep.report import sobol_indices

    spec = sweep_spec_from_dict({
        "name": "s", "vehicle": "chevrolet_bolt_2017", "cycles": ["udds"],
        "monte_carlo": {"samples": 4096, "seed": 3, "method": "saltelli", "parameters": {
            "body.mass_kg": {"distribution": "uniform", "low": 1500, "high": 1600},
            "auxiliary.power_w": {"distribution": "uniform", "low": 0, "high": 100}}}})
    design = spec.design()
    assert len(design) == spec.n_variants == 4096 * 4
    x1 = (design["body.mass_kg"].to_numpy() - 1500) / 100
    x2 = design["auxiliary.power_w"].to_numpy() / 100
    first, total = sobol_indices(2 * x1 + x2, 4096, 2)
    # quasi-random estimates at N = 4096 are good to about 0.01
    np.testing.assert_allclose(first, [0.8, 0.2], atol=0.02)
    np.testing.assert_allclose(total, [0.8, 0.2], atol=0.02)
    # the A and B blocks are independent draws; AB_i takes column i from B
    n = 4096
    np.testing.assert_array_equal(design.iloc[2 * n:3 * n, 0].to_numpy(), design.iloc[n:2 * n, 0].to_numpy())
    np.testing.assert_array_equal(design.iloc[2 * n:3 * n, 1].to_numpy(), design.iloc[:n, 1].to_numpy())


def test_sobol_indices_of_a_sweep(tmp_path):
    from tractive.studies.sweep.run import run_sweep, sweep_spec_from_dict
    from tractive.studies.sweep.report import sweep_report

    spec = sweep_spec_from_dict({
        "name": "sobol", "vehicle": "chevrolet_bolt_2017", "cycles": ["udds"],
        "monte_carlo": {"samples": 256, "seed": 1, "method": "saltelli", "parameters": {
            "body.mass_kg": {"distribution": "uniform", "low": 1500, "high": 2300},
            "body.drag_coefficient": {"distribution": "uniform", "low": 0.28, "high": 0.30},
            "auxiliary.power_w": {"distribution": "uniform", "low": 0, "high": 100}}}})
    run_sweep(spec, tmp_path, progress=False)
    report = sweep_report(tmp_path)
    sobol = report["sobol"]
    c = sobol[(sobol.metric == "consumption_wh_per_km")].set_index("parameter")
    # mass spans +-23 %, drag +-3.4 %, aux a few W: mass must dominate UDDS consumption
    assert c.loc["body.mass_kg", "first_order"] > 0.8
    assert c.loc["auxiliary.power_w", "total_order"] < 0.05
    assert (c["total_order"] >= c["first_order"] - 0.05).all()
    assert (tmp_path / "_report" / "mc_sobol.csv").exists() and (tmp_path / "_report" / "mc_sobol.png").exists()


def test_saltelli_needs_a_power_of_two():
    from tractive.studies.sweep.run import sweep_spec_from_dict

    with pytest.raises(InvalidInputError, match="needs a power of 2"):
        sweep_spec_from_dict({"name": "s", "vehicle": "chevrolet_bolt_2017", "cycles": ["udds"],
                              "monte_carlo": {"samples": 100, "method": "saltelli", "parameters": {
                                  "body.mass_kg": {"distribution": "uniform", "low": 1500, "high": 1600}}}})


# -- the folder as a dataset, older folders, pack mass coupled to capacity, scheduler timeout -------

from tractive.studies.sweep.report import sweep_report  # noqa: E402

def test_the_folder_reads_as_one_dataset(tmp_path):
    import pyarrow.dataset as ds

    spec = spec_of(tmp_path, GRID)
    out = tmp_path / "out"
    table = run_sweep(spec, out, progress=False, workers=1)
    sweep_report(out, figures=False)
    assert (out / "_sweep.json").is_file() and (out / "_report").is_dir()
    by_pandas = pd.read_parquet(out).sort_values(["variant", "cycle"], ignore_index=True)
    mine = table.sort_values(["variant", "cycle"], ignore_index=True)
    pd.testing.assert_frame_equal(by_pandas[mine.columns], mine, check_dtype=False)
    assert ds.dataset(out, format="parquet").count_rows() == len(table)
    dd = pytest.importorskip("dask.dataframe")
    assert len(dd.read_parquet(out).compute()) == len(table)


def test_an_older_folder_is_read_and_renamed_on_resume(tmp_path, capsys):
    spec = spec_of(tmp_path, GRID)
    out = tmp_path / "out"
    first = run_sweep(spec, out, progress=False, workers=1)
    sweep_report(out, figures=False)
    (out / "_sweep.json").rename(out / "sweep.json")  # as an older version wrote it
    (out / "_report").rename(out / "report")
    pd.testing.assert_frame_equal(read_sweep_table(out), first)
    again = run_sweep(spec, out, workers=1)
    err = capsys.readouterr().err
    assert "renamed sweep.json -> _sweep.json, report/ -> _report/" in err and "kept 3 of 3 chunks" in err
    assert (out / "_sweep.json").is_file() and not (out / "sweep.json").exists() and (out / "_report").is_dir()
    pd.testing.assert_frame_equal(again, first)


def test_pack_mass_follows_capacity(tmp_path):
    import tractive

    text = GRID.replace('chunk_size = 4', 'chunk_size = 4\npack_specific_energy_wh_per_kg = 150')
    spec = spec_of(tmp_path, text)
    bolt = spec.vehicle
    s = np.linspace(0.0, 1.0, 100_001)
    mean_emf = float(np.mean(bolt.battery.emf_at(s)))  # independent of the spec's quadrature
    assert spec.pack_mass_kg_per_ah == pytest.approx(mean_emf / 150.0, rel=1e-5)
    table = run_sweep(spec, tmp_path / "out", progress=False, workers=1)
    want = table["body.mass_kg"] + (table["battery.capacity_ah"] - bolt.battery.capacity_ah) * spec.pack_mass_kg_per_ah
    np.testing.assert_allclose(table["simulated_mass_kg"], want, rtol=0, atol=1e-9)
    # each row is the vehicle with that mass and capacity, simulated on its own
    row = table[(table["battery.capacity_ah"] == 200) & (table["body.mass_kg"] == 1500) & (table["cycle"] == "udds")]
    v = bolt.replace(**{"battery.capacity_ah": 200.0, "body.mass_kg": float(row["simulated_mass_kg"].iloc[0])})
    direct = tractive.simulate(v, tractive.load_cycle("udds"))
    assert row["consumption_wh_per_km"].iloc[0] == pytest.approx(direct.summary["consumption_wh_per_km"], rel=1e-12)
    # the consumption now depends on the capacity at a fixed body mass
    fixed = table[(table["body.mass_kg"] == 1500) & (table["cycle"] == "udds")]
    assert fixed["consumption_wh_per_km"].is_monotonic_increasing and fixed["consumption_wh_per_km"].nunique() == 3
    manifest = json.loads((tmp_path / "out" / MANIFEST).read_text())
    assert manifest["pack_specific_energy_wh_per_kg"] == 150 and manifest["spec"]["pack_specific_energy_wh_per_kg"] == 150
    # another specific energy is another sweep
    with pytest.raises(InvalidInputError, match="holds a different sweep \\(pack_specific_energy_wh_per_kg"):
        run_sweep(spec_of(tmp_path, text.replace("= 150", "= 200")), tmp_path / "out", progress=False)


@pytest.mark.parametrize("edit, message", [
    ("pack_specific_energy_wh_per_kg = 5", "pack_specific_energy_wh_per_kg = 5 is out of range; allowed: 10 to 2000"),
    ("pack_specific_energy_wh_per_kg = \"150\"", "must be a finite number"),
    ("pack_specific_energy_wh_per_kg = 10", "(the mass with the pack's change)"),
])
def test_pack_coupling_errors(tmp_path, edit, message):
    text = GRID.replace('chunk_size = 4', 'chunk_size = 4\n' + edit).replace("num = 4 }", "num = 4 }\n")
    text = text.replace("[120, 160, 200]", "[120, 160, 20000]") if edit.endswith("= 10") else text
    with pytest.raises(InvalidInputError, match=re.escape(message)):
        spec_of(tmp_path, text)
    no_capacity = GRID.replace('chunk_size = 4', 'chunk_size = 4\npack_specific_energy_wh_per_kg = 150').replace(
        '"battery.capacity_ah" = [120, 160, 200]\n', "")
    with pytest.raises(InvalidInputError, match="which the design does not vary"):
        spec_of(tmp_path, no_capacity)


def test_the_shipped_capacity_example_couples_the_mass():
    spec = read_sweep_spec(Path(__file__).resolve().parents[1] / "examples" / "sweep_capacity_mass.toml")
    assert spec.pack_specific_energy_wh_per_kg == 140 and "battery.capacity_ah" in spec.parameters


def test_an_unreachable_scheduler_fails_within_seconds_naming_it(tmp_path):
    import socket
    import time

    pytest.importorskip("distributed")
    with socket.socket() as s:  # a port that was free a moment ago: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    spec = spec_of(tmp_path, GRID)
    start = time.perf_counter()
    with pytest.raises(InvalidInputError, match=f"cannot connect to the dask scheduler tcp://127.0.0.1:{port} within 3 s"):
        run_sweep(spec, tmp_path / "out", scheduler=f"tcp://127.0.0.1:{port}", progress=False)
    assert time.perf_counter() - start < 8.0


def test_a_service_that_is_no_dask_scheduler_is_refused_within_seconds(tmp_path):
    """A server that accepts the connection and then says nothing, sends bytes that are no dask
    frame, or hangs up: one line naming the address, within the deadline, never a hang or a
    MemoryError from a garbage frame length."""
    import socket
    import threading
    import time

    pytest.importorskip("distributed")
    spec = spec_of(tmp_path, GRID)

    def serve(reply):
        server = socket.socket()
        server.bind(("127.0.0.1", 0))
        server.listen(4)

        def answer():
            while True:
                try:
                    conn, _ = server.accept()
                except OSError:
                    return
                if reply is None:
                    conn.close()
                else:
                    conn.sendall(reply)  # and keep the connection open
        if reply != "silent":
            threading.Thread(target=answer, daemon=True).start()
        return server

    cases = [("silent", "accepted the connection but gave no dask handshake within 6 s"),
             (b"HTTP/1.0 400 Bad request\r\n\r\n" * 4, "did not answer as a dask scheduler"),
             (None, "accepted the connection and closed it without a dask handshake")]
    for reply, message in cases:
        server = serve(reply)
        address = "tcp://127.0.0.1:%d" % server.getsockname()[1]
        start = time.perf_counter()
        try:
            with pytest.raises(InvalidInputError, match=re.escape(f"the dask scheduler {address} ") + ".*" + message):
                run_sweep(spec, tmp_path / "out", scheduler=address, progress=False)
        finally:
            server.close()
        assert time.perf_counter() - start < 10.0
        assert not (tmp_path / "out" / "part-00000.parquet").exists()


def test_tls_scheduler_gets_the_security_options(tmp_path, monkeypatch, capsys):
    """--scheduler tls://... with --tls-ca-file/--tls-cert/--tls-key reaches distributed.Client as a
    Security that requires encryption (the client is a stand-in: no network)."""
    distributed = pytest.importorskip("distributed")
    from tractive.cli.main import main

    seen = {}

    class Client:
        def __init__(self, address, **kwargs):
            seen.update(kwargs, address=address)
            raise OSError("stand-in client: no connection")

    monkeypatch.setattr(distributed, "Client", Client)
    probed = []  # the probe of the handshake gets the same address and security
    from tractive.studies.sweep import run as sweep_run

    monkeypatch.setattr(sweep_run, "_probe_scheduler", lambda address, security: probed.append((address, security)))
    pem = {name: tmp_path / f"{name}.pem" for name in ("ca", "cert", "key")}
    for p in pem.values():
        p.write_text("-----BEGIN CERTIFICATE-----\n")
    spec = write(tmp_path, GRID)
    status = main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--scheduler", "tls://scheduler.example:8786",
                   "--tls-ca-file", str(pem["ca"]), "--tls-cert", str(pem["cert"]), "--tls-key", str(pem["key"]),
                   "--quiet"])
    assert status == 2 and "cannot connect to the dask scheduler" in capsys.readouterr().err
    security = seen["security"]
    assert probed == [(seen["address"], security)]
    assert seen["address"] == "tls://scheduler.example:8786" and security.require_encryption
    assert (security.tls_ca_file, security.tls_client_cert, security.tls_client_key) == \
        tuple(str(pem[k]) for k in ("ca", "cert", "key"))
    # the Python API takes the same as a mapping, and refuses an unknown key
    with pytest.raises(InvalidInputError, match="unknown security option 'tls_ca'"):
        run_sweep(read_sweep_spec(spec), tmp_path / "o2", scheduler="tls://h:1", security={"tls_ca": "x"},
                  progress=False)


def test_sweep_design_out_refuses_an_existing_file_without_force(tmp_path, capsys):
    from tractive.cli.main import main

    spec = write(tmp_path, GRID)
    out = tmp_path / "design.csv"
    out.write_text("mine\n")
    assert main(["sweep-design", str(spec), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "exists; pass --force" in err and err.count("\n") == 1
    assert out.read_text() == "mine\n"
    assert main(["sweep-design", str(spec), "--out", str(out), "--force"]) == 0
    design = pd.read_csv(out, index_col="variant")
    assert len(design) == read_sweep_spec(spec).n_variants
    assert main(["sweep-design", str(spec), "--out", str(spec), "--force"]) == 2  # the spec is not an output
    assert "is one of the run's inputs" in capsys.readouterr().err and spec.read_text() == GRID


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"overwrite": "no"}, "overwrite must be True or False, got 'no'"),
    ({"resume": "no"}, "resume must be True or False"),
    ({"progress": None}, "progress must be True or False"),
])
def test_flags_are_booleans_not_truthy_strings(tmp_path, kwargs, message):
    # overwrite="no" replaced another sweep's folder, resume="no" resumed: a string is true to Python
    spec = spec_of(tmp_path, GRID)
    with pytest.raises(InvalidInputError, match=message):
        run_sweep(spec, tmp_path / "out", workers=1, **kwargs)
    assert not (tmp_path / "out").exists()


def test_a_folder_or_spec_that_is_no_path_is_one_line(tmp_path):
    with pytest.raises(InvalidInputError, match="sweep folder must be a file path .*NoneType"):
        run_sweep(spec_of(tmp_path, GRID), None, workers=1)
    with pytest.raises(InvalidInputError, match="sweep spec must be a file path .*int"):
        read_sweep_spec(3)
    with pytest.raises(InvalidInputError, match="sweep folder must be a file path"):
        read_sweep_table(3)
    with pytest.raises(TypeError, match=r"'worker' \(did you mean 'workers'\?\)"):
        run_sweep(spec_of(tmp_path, GRID), tmp_path / "o", worker=1)


# -- thermal variables in sweeps --------------------------------------------------------------------

THERMAL_GRID = """
vehicle = "car.toml"
cycles = ["cold.csv", "hwfet"]
chunk_size = 5
[grid]
"hvac.heater" = ["ptc", "heat_pump"]
"ambient.temperature_k" = [213.15, 283.15, 333.15]
"hvac.set_point_k" = [283.15, 308.15]
"""

THERMAL_MC = """
vehicle = "car.toml"
cycles = ["cold.csv", "hwfet"]
chunk_size = 5
[monte_carlo]
samples = 8
seed = 3
[monte_carlo.parameters]
"ambient.temperature_k" = { distribution = "uniform", low = 253.15, high = 313.15 }
"cabin.solar_load_w" = { distribution = "uniform", low = 0, high = 800 }
"pack_thermal.conductance_w_per_k" = { distribution = "uniform", low = 0, high = 200 }
"hvac.heat_pump_carnot_fraction" = { distribution = "uniform", low = 0.1, high = 0.4 }
"warm_up.tyre_warm_rise_k" = { distribution = "triangular", low = 0, mode = 15, high = 60 }
"""


def thermal_files(tmp_path, ambient_c=None):
    """A Bolt with every thermal table (a pack heater too, a heat pump) and a 10-minute UDDS CSV that
    carries its own ambient temperature (-10 to 5 degC), beside a spec."""
    from tractive.cycles.library import load_cycle
    from tractive.vehicle.params import with_thermal_defaults
    from tractive.vehicle.presets import load_vehicle

    car = with_thermal_defaults(load_vehicle("chevrolet_bolt_2017"))[0].replace(
        **{"pack_thermal.heater_max_power_w": 2000.0, "hvac.heater": "heat_pump"})
    (tmp_path / "car.toml").write_text(car.to_toml(), encoding="utf-8")
    udds = load_cycle("udds").segment(0, 600)
    ambient = np.linspace(-10.0, 5.0, udds.n_samples) if ambient_c is None else np.full(udds.n_samples, ambient_c)
    pd.DataFrame({"time_s": udds.time_s, "speed_m_per_s": udds.speed_m_per_s,
                  "ambient_temperature_c": ambient}).to_csv(tmp_path / "cold.csv", index=False)
    return car


def assert_rows_are_single_runs(spec, table):
    """Every row of a sweep is the single run of its variant made with Vehicle.replace, bit for bit."""
    from tractive.chain import pack
    from tractive.chain.simulate import simulate

    assert len(table) == spec.n_variants * len(spec.cycles)
    cycles = {c.name: c for c in spec.cycles}
    for _, row in table.iterrows():
        vehicle = spec.vehicle.replace(**{k: pack.file_value(k, row[k]) for k in spec.parameters})
        single = simulate(vehicle, cycles[row["cycle"]], on_limit="continue").summary
        compared = [c for c in table.columns if c in single and c != "cycle"]
        assert "hvac_energy_j" in compared and len(compared) >= 20
        for c in compared:
            want = np.nan if single[c] is None else single[c]
            assert row[c] == want or (np.isnan(row[c]) and np.isnan(want)), (row["variant"], row["cycle"], c)


def test_thermal_grid_and_monte_carlo_rows_are_the_single_runs(tmp_path):
    """A grid of the heater (by name), the ambient temperature at both ends of its range and the set
    point at both of its, and a Monte Carlo design of five thermal keys, over a cycle with its own
    ambient temperature and one without: every row, in this process and in worker processes, is
    simulate() of the variant built with Vehicle.replace (the cycle's own temperature wins on it)."""
    thermal_files(tmp_path)
    grid = read_sweep_spec(write(tmp_path, THERMAL_GRID))
    assert list(grid.design()["hvac.heater"]) == [0.0] * 6 + [1.0] * 6  # the names as their numbers
    local = run_sweep(grid, tmp_path / "grid", progress=False, workers=1)
    assert_rows_are_single_runs(grid, local)
    pool = run_sweep(grid, tmp_path / "grid-pool", progress=False, workers=2)
    pd.testing.assert_frame_equal(pool, local)
    # on the cycle with its own ambient temperature the varied one does nothing; on the other it acts
    cold = local[(local.cycle == "cold") & (local["hvac.heater"] == 1) & (local["hvac.set_point_k"] == 308.15)]
    assert cold["hvac_energy_j"].nunique() == 1
    hw = local[(local.cycle == "hwfet") & (local["hvac.heater"] == 1) & (local["hvac.set_point_k"] == 308.15)]
    assert hw["hvac_energy_j"].nunique() == 3
    mc = read_sweep_spec(write(tmp_path, THERMAL_MC))
    assert_rows_are_single_runs(mc, run_sweep(mc, tmp_path / "mc", progress=False, workers=1))


def test_thermal_sweep_on_a_dask_worker_process_equals_the_local_run(tmp_path):
    """A real scheduler with a worker in its own process (the vehicle, its thermal tables and the
    cycles pickled to it): the same table as the local run, to the last bit."""
    distributed = pytest.importorskip("distributed")
    thermal_files(tmp_path)
    spec = read_sweep_spec(write(tmp_path, THERMAL_GRID))
    local = run_sweep(spec, tmp_path / "local", progress=False, workers=1)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, protocol="tcp",
                                  dashboard_address=None) as cluster:
        remote = run_sweep(spec, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    pd.testing.assert_frame_equal(remote, local)


def test_a_cycle_whose_ambient_temperature_changed_is_another_sweep(tmp_path):
    """The cycle's ambient temperature decides the thermal rows: a sweep over a CSV whose
    ambient_temperature_c was changed is refused as another sweep (it was resumed from the old
    parts, every row the old temperature's)."""
    thermal_files(tmp_path)
    text = THERMAL_GRID.replace('"hwfet"', '"udds"').replace("chunk_size = 5", "chunk_size = 100")
    out = tmp_path / "out"
    first = run_sweep(read_sweep_spec(write(tmp_path, text)), out, progress=False)
    thermal_files(tmp_path, ambient_c=20.0)
    warm = read_sweep_spec(write(tmp_path, text))
    with pytest.raises(InvalidInputError, match=r"holds a different sweep \(cycles_hash differ\)"):
        run_sweep(warm, out, progress=False)
    again = run_sweep(warm, out, progress=False, overwrite=True)
    cold_rows, warm_rows = (t[t.cycle == "cold"]["hvac_energy_j"].to_numpy() for t in (first, again))
    assert (warm_rows < cold_rows).all()  # 20 degC needs less heat than -10 to 5 degC at every set point


@pytest.mark.parametrize("body, message", [
    ('"hvac.heater" = ["ptc", "gas"]', "grid.hvac.heater[1] = 'gas' is not known; allowed: 'ptc' (0), 'heat_pump' (1)"),
    ('"hvac.heater" = ["heat-pump"]', "is not known (did you mean 'heat_pump'?)"),
    ('"hvac.heater" = [0, 2]', "hvac.heater = 2.0 (variant 1) is not known; allowed: 'ptc' (0), 'heat_pump' (1)"),
    ('"hvac.set_point_k" = [295.15, 400]', "grid.hvac.set_point_k: hvac.set_point_k = 400 (variant 1) is out of range; "
                                           "allowed: 283.15 to 308.15 K"),
    ('"pack_thermal.conductance_w_per_k" = [-1, 5]', "pack_thermal.conductance_w_per_k = -1 (variant 0) is out of "
                                                     "range; allowed: 0 to 10000 W/K"),
])
def test_thermal_values_out_of_range_are_refused_when_the_spec_is_read(tmp_path, body, message):
    thermal_files(tmp_path)
    with pytest.raises(InvalidInputError) as err:
        read_sweep_spec(write(tmp_path, f'vehicle = "car.toml"\ncycles = ["hwfet"]\n[grid]\n{body}\n'))
    assert message in str(err.value) and "\n" not in str(err.value)


def test_a_thermal_key_on_a_base_without_its_table_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match=r"cabin.solar_load_w can be varied only for a base vehicle with a "
                                                r"\[cabin\] table"):
        read_sweep_spec(write(tmp_path, 'vehicle = "chevrolet_bolt_2017"\ncycles = ["hwfet"]\n[grid]\n'
                                        '"cabin.solar_load_w" = [0, 500]\n'))


def test_the_report_of_a_thermal_sweep_holds_the_hvac_energy_and_names_the_heater(tmp_path):
    """sweep-report on thermal variables: the HVAC energy per km beside consumption and range in
    every grid table and figure and in the Monte Carlo statistics (it was not reported at all), the
    heater's numbers named; a sweep without thermal models reports as before."""
    from tractive.studies.sweep.report import _axis, sweep_report

    thermal_files(tmp_path)
    spec = read_sweep_spec(write(tmp_path, THERMAL_GRID))
    table = run_sweep(spec, tmp_path / "grid", progress=False, workers=1)
    report = sweep_report(tmp_path / "grid")
    heater = pd.read_csv(tmp_path / "grid" / "_report" / "grid_hvac_heater.csv")
    assert list(heater.columns[:3]) == ["cycle", "hvac.heater", "hvac.heater_name"]
    assert list(heater["hvac.heater_name"]) == ["ptc", "heat_pump"] * 2
    for cycle in ("cold", "hwfet"):
        for code in (0, 1):
            rows = table[(table.cycle == cycle) & (table["hvac.heater"] == code)]
            per_km = rows["hvac_energy_j"] / 3600.0 / (rows["distance_m"] / 1000.0)  # Wh per km of each row
            got = heater[(heater.cycle == cycle) & (heater["hvac.heater"] == code)].iloc[0]
            assert got["hvac_energy_wh_per_km_mean"] == pytest.approx(per_km.mean(), rel=1e-7)
            assert got["hvac_energy_wh_per_km_max"] == pytest.approx(per_km.max(), rel=1e-7)
    cold = heater[heater.cycle == "cold"].set_index("hvac.heater_name")
    assert cold.loc["heat_pump", "hvac_energy_wh_per_km_mean"] < cold.loc["ptc", "hvac_energy_wh_per_km_mean"]
    assert "hvac_energy_wh_per_km_mean" in report["tables"]["hvac.set_point_k"]
    assert _axis("hvac.heater") == "hvac.heater (0 = ptc, 1 = heat_pump)"
    assert _axis("hvac.set_point_k") == "hvac.set_point_k [K]"
    assert {p.name for p in report["files"]} >= {"grid_hvac_heater.png", "grid_heatmap.png"}
    mc = read_sweep_spec(write(tmp_path, THERMAL_MC))
    run_sweep(mc, tmp_path / "mc", progress=False, workers=1)
    stats = sweep_report(tmp_path / "mc", figures=False)
    assert set(stats["percentiles"]["metric"]) == {"consumption_wh_per_km", "range_km", "hvac_energy_wh_per_km"}
    assert set(stats["sensitivity"]["metric"]) == {"consumption_wh_per_km", "range_km", "hvac_energy_wh_per_km"}
    plain = run_sweep(spec_of(tmp_path, GRID.replace("chunk_size = 4", "chunk_size = 100")), tmp_path / "plain",
                      progress=False)
    assert (plain["hvac_energy_j"] == 0).all()
    assert "hvac_energy_wh_per_km_mean" not in sweep_report(tmp_path / "plain", figures=False)["tables"]["body.mass_kg"]


def test_the_html_report_of_a_thermal_sweep_shows_the_hvac_energy(tmp_path):
    """tractive report FOLDER of a sweep: the HVAC energy per km beside consumption and range where the
    sweep runs its HVAC (it showed consumption and range only), with the grid's mean of each value."""
    pytest.importorskip("plotly")
    from tractive.output.report import read_report_data
    from tractive.studies.sweep.report import sweep_html_report

    thermal_files(tmp_path)
    table = run_sweep(read_sweep_spec(write(tmp_path, THERMAL_GRID)), tmp_path / "grid", progress=False, workers=1)
    data = read_report_data(sweep_html_report(tmp_path / "grid").read_text())
    assert list(data["metrics"]) == ["consumption_wh_per_km", "range_km", "hvac_energy_wh_per_km"]
    for cycle, part in table.groupby("cycle"):
        per_km = part["hvac_energy_j"] / 3600.0 / (part["distance_m"] / 1000.0)
        got = data["metrics"]["hvac_energy_wh_per_km"][cycle]
        assert got["min"] == pytest.approx(per_km.min(), rel=1e-9) and got["max"] == pytest.approx(per_km.max(), rel=1e-9)
    run_sweep(spec_of(tmp_path, GRID.replace("chunk_size = 4", "chunk_size = 100")), tmp_path / "plain", progress=False)
    plain = read_report_data(sweep_html_report(tmp_path / "plain").read_text())
    assert list(plain["metrics"]) == ["consumption_wh_per_km", "range_km"]  # no HVAC: as before
