"""The interactive HTML report: the data in the page are the result's, the ledger flows balance, the
provenance hashes are those of the inputs, and a real browser renders every kind without errors."""

import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import tractive
from tractive.errors import InvalidInputError

pytest.importorskip("plotly")

from tractive.output.report import (comparison_report, cycle_sha256, ledger_flows, measured_report,  # noqa: E402
                                    range_report, read_report_data, read_report_figures, run_report, stride_for,
                                    vehicle_sha256)

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def bolt_wltc():
    return tractive.simulate(tractive.load_vehicle("chevrolet_bolt_2017"), tractive.load_cycle("wltc_class3b"))


@pytest.fixture(scope="module")
def cold_bolt_udds():
    """The Bolt with the thermal models' default tables, on UDDS at -7 degC (heater on, pack cold)."""
    from tractive.vehicle.params import with_thermal_defaults

    vehicle, _ = with_thermal_defaults(tractive.load_vehicle("chevrolet_bolt_2017"))
    return tractive.simulate(vehicle, tractive.load_cycle("udds").with_ambient_temperature(-7.0))


def traces_from_columns(figures):
    """Every trace that names a result column, with its figure."""
    return [t for f in figures for t in f["data"] if isinstance(t.get("meta"), dict) and "column" in t["meta"]]


def assert_traces_are_the_columns(figures, frame, expected_columns):
    traces = traces_from_columns(figures)
    seen = set()
    for t in traces:
        m = t["meta"]
        stride = m["stride"]
        y = frame[m["column"]].to_numpy(dtype=float)[::stride] * m["scale"] + m.get("offset", 0.0)
        x = frame[m["x"]].to_numpy(dtype=float)[::stride] * m["x_scale"]
        np.testing.assert_array_equal(np.asarray(t["y"], dtype=float), y, err_msg=m["column"])
        np.testing.assert_array_equal(np.asarray(t["x"], dtype=float), x, err_msg=m["column"])
        seen.add(m["column"])
    assert expected_columns <= seen, expected_columns - seen


def test_a_run_report_holds_the_result(tmp_path, bolt_wltc):
    r = bolt_wltc
    path = tmp_path / "run.html"
    text = run_report(r, path)
    assert path.read_text(encoding="utf-8") == text
    assert "cdn" not in text.lower().split("<script type=\"text/javascript\">")[0]  # nothing fetched: inlined
    assert not re.search(r"<script[^>]+src=", text)
    data = read_report_data(path)
    assert data["kind"] == "run" and data["result_type"] == "SimulationResult"
    assert data["summary"] == json.loads(json.dumps(r.summary))
    assert [(e["key"], e["energy_j"]) for e in data["ledger"]] == [(e.key, e.energy_j) for e in r.ledger.entries]
    assert data["parameters"] == json.loads(json.dumps(r.parameters))
    figures = read_report_figures(path)
    assert_traces_are_the_columns(figures, r.timeseries, {
        "speed_m_per_s", "cycle_speed_m_per_s", "wheel_power_w", "motor_shaft_power_w", "friction_brake_power_w",
        "battery_power_w", "battery_current_a", "battery_voltage_v", "soc"})
    # every sample of an 1800 s run is there, and the motor's operating points too
    assert stride_for(len(r.timeseries)) == 1
    points = [t for t in figures[2]["data"] if t.get("mode") == "markers"]
    assert sum(len(t["x"]) for t in points) == len(r.timeseries)


def test_a_run_with_the_thermal_models_shows_its_temperatures_and_hvac_power(tmp_path, cold_bolt_udds):
    r = cold_bolt_udds
    figures = read_report_figures(run_report(r, tmp_path / "cold.html"))
    assert_traces_are_the_columns(figures, r.timeseries, {
        "ambient_temperature_k", "cabin_temperature_k", "pack_temperature_k", "hvac_power_w"})
    by_column = {t["meta"]["column"]: t for t in traces_from_columns(figures[:1])}
    # drawn in degC: the ambient is the cycle's -7 degC, the cabin warms from it towards the set point
    np.testing.assert_allclose(by_column["ambient_temperature_k"]["y"], -7.0, atol=1e-9)
    cabin = np.asarray(by_column["cabin_temperature_k"]["y"])
    assert cabin[0] < 0.0 < cabin[-1] and by_column["cabin_temperature_k"]["yaxis"] == "y6"
    assert max(by_column["hvac_power_w"]["y"]) > 1.0  # kW of heating on a cold start


def test_a_run_without_the_thermal_models_has_no_temperature_panel(bolt_wltc):
    figures = read_report_figures(run_report(bolt_wltc))
    columns = {t["meta"]["column"] for t in traces_from_columns(figures)}
    assert not columns & {"ambient_temperature_k", "cabin_temperature_k", "hvac_power_w"}
    assert "temperature" not in json.dumps(figures[0]["layout"])


def test_provenance_hashes_are_those_of_the_inputs(tmp_path, bolt_wltc):
    cycle = tractive.load_cycle("wltc_class3b")
    vehicle = tractive.load_vehicle("chevrolet_bolt_2017")
    prov = read_report_data(run_report(bolt_wltc))["provenance"]
    h = hashlib.sha256(b"wltc_class3b")
    for arr in (cycle.time_s, cycle.speed_m_per_s, cycle.grade_rad):
        h.update(np.asarray(arr, dtype="<f8").tobytes())
    assert prov["cycle_sha256"] == h.hexdigest() == cycle_sha256(cycle.name, cycle.time_s, cycle.speed_m_per_s,
                                                                 cycle.grade_rad)
    assert prov["vehicle_sha256"] == hashlib.sha256(json.dumps(vehicle.to_dict(), sort_keys=True).encode()).hexdigest()
    assert prov["tractive_version"] == tractive.__version__
    other = tractive.simulate(vehicle.replace(**{"body.mass_kg": 1900.0}), cycle)
    assert read_report_data(run_report(other))["provenance"]["vehicle_sha256"] != prov["vehicle_sha256"]
    assert vehicle_sha256(other.parameters["vehicle"]) != prov["vehicle_sha256"]


def _balance(flows):
    nodes = {}
    for a, b, v in flows:
        assert v > 0
        nodes.setdefault(a, [0.0, 0.0])[1] += v
        nodes.setdefault(b, [0.0, 0.0])[0] += v
    return nodes


@pytest.mark.parametrize("which", ["simulation", "paper"])
def test_the_ledger_flows_balance_at_every_node(bolt_wltc, which):
    r = bolt_wltc if which == "simulation" else tractive.run_paper()
    flows = ledger_flows(r.ledger)
    nodes = _balance(flows)
    scale = r.ledger.throughput_j
    for name, (inflow, outflow) in nodes.items():
        if inflow and outflow:  # an inner node passes on what it takes
            assert inflow == pytest.approx(outflow, abs=1e-12 * scale), name
    # every non-zero ledger entry is one flow of its magnitude, or the total out of its node (the battery)
    magnitudes = [v for _, _, v in flows] + [outflow for inflow, outflow in nodes.values() if not inflow]
    for e in r.ledger.entries:
        if e.side != "info" and e.energy_j != 0.0:
            assert min(abs(m - abs(e.energy_j)) for m in magnitudes) <= 1e-12 * scale, e.key
    sources = sum(o for i, o in nodes.values() if not i)
    sinks = sum(i for i, o in nodes.values() if not o)
    assert sources == pytest.approx(sinks, abs=1e-12 * scale)
    # the figure in the page carries the same flows
    sankey = read_report_figures(run_report(r))[1]["data"][0]
    assert sankey["type"] == "sankey"
    np.testing.assert_allclose(np.asarray(sankey["link"]["value"], dtype=float), [v / 3.6e6 for *_, v in flows])


def test_the_paper_report_holds_its_series(tmp_path):
    r = tractive.run_paper()
    figures = read_report_figures(run_report(r, tmp_path / "paper.html"))
    assert_traces_are_the_columns(figures, r.timeseries, {
        "motor_speed_rad_per_s", "motor_torque_n_m", "motor_current_a", "battery_current_a", "motor_voltage_v",
        "battery_voltage_v", "converter_gain", "converter_gain_exact", "battery_voltage_error_v", "soc"})
    data = read_report_data(tmp_path / "paper.html")
    assert data["result_type"] == "DrivetrainResult" and data["summary"]["scenario"] == "paper"


def test_a_long_run_is_shown_every_stride_samples():
    bolt = tractive.load_vehicle("chevrolet_bolt_2017")
    long = tractive.load_cycle("wltc_class3b").repeat(12)
    r = tractive.simulate(bolt, long)
    stride = stride_for(len(r.timeseries))
    assert stride == 2 and len(r.timeseries) // stride <= 20_000
    figures = read_report_figures(run_report(r))
    assert all(t["meta"]["stride"] == 2 for t in traces_from_columns(figures))
    assert_traces_are_the_columns(figures, r.timeseries, {"soc", "battery_power_w"})


def test_a_comparison_report(tmp_path, bolt_wltc):
    leaf = tractive.simulate(tractive.load_vehicle("nissan_leaf_24kwh_2016"), tractive.load_cycle("udds"))
    text = comparison_report([bolt_wltc, leaf], tmp_path / "cmp.html")
    data = read_report_data(text)
    assert data["kind"] == "comparison" and data["labels"] == [bolt_wltc.name, leaf.name]
    assert [run["summary"]["consumption_wh_per_km"] for run in data["runs"]] == [
        bolt_wltc.summary["consumption_wh_per_km"], leaf.summary["consumption_wh_per_km"]]
    figures = read_report_figures(text)
    series = [t for t in traces_from_columns(figures)]
    for run, name in ((bolt_wltc, bolt_wltc.name), (leaf, leaf.name)):
        mine = [t for t in series if t["name"] == name]
        assert {t["meta"]["column"] for t in mine} == {"speed_m_per_s", "battery_power_w", "soc"}
        assert_traces_are_the_columns([{"data": mine}], run.timeseries, {"soc"})
    bars = figures[1]["data"][0]
    np.testing.assert_array_equal(np.asarray(bars["y"], dtype=float), [bolt_wltc.summary["consumption_wh_per_km"],
                                                                       leaf.summary["consumption_wh_per_km"]])


def test_a_measured_report(tmp_path):
    from tractive.cycles.csv import read_measured_csv
    from tractive.studies.calibrate import energy_traces

    vehicle = tractive.load_vehicle("tesla_model_3_rwd_2022")
    run = read_measured_csv(ROOT / "examples" / "measured" / "udds.csv")
    sim = tractive.simulate(vehicle, run.cycle, on_limit="continue")
    t, measured_j, simulated_j = energy_traces(vehicle, run)
    text = measured_report(vehicle.name, [{"run": run, "simulation": sim, "energy": (t, measured_j, simulated_j)}],
                           tmp_path / "m.html")
    fig = read_report_figures(text)[0]
    measured = {tr["meta"]["measured"]: tr for tr in fig["data"] if "measured" in (tr.get("meta") or {})}
    np.testing.assert_array_equal(measured["battery_power_w"]["y"], np.asarray(run.battery_power_w) * 1e-3)
    np.testing.assert_array_equal(measured["battery_voltage_v"]["y"], np.asarray(run.battery_voltage_v))
    assert_traces_are_the_columns([fig], sim.timeseries, {"battery_power_w", "battery_current_a"})
    energy = [tr for tr in fig["data"] if tr.get("yaxis") == "y5"]
    np.testing.assert_allclose(energy[0]["y"][-1], measured_j[-1] / 3.6e6)
    assert read_report_data(text)["runs"][0]["name"] == run.name


def test_a_range_report(tmp_path):
    r = tractive.estimate_range(tractive.load_vehicle("nissan_leaf_24kwh_2016"), tractive.load_cycle("udds"))
    text = range_report(r, tmp_path / "range.html")
    data = read_report_data(text)
    assert data["kind"] == "range" and data["summary"]["range_km"] == r.summary["range_km"]
    figures = read_report_figures(text)
    assert_traces_are_the_columns(figures[:1], r.soc_trace, {"soc"})
    assert_traces_are_the_columns(figures[1:], r.simulation.timeseries, {"soc", "battery_power_w"})


def test_bad_input(tmp_path, bolt_wltc, monkeypatch):
    with pytest.raises(InvalidInputError, match="needs a tractive result"):
        run_report({"summary": {}})
    path = tmp_path / "r.html"
    path.write_text("mine")
    with pytest.raises(InvalidInputError, match="already holds|exists"):
        run_report(bolt_wltc, path)
    assert path.read_text() == "mine"
    with pytest.raises(InvalidInputError, match="is a folder"):
        run_report(bolt_wltc, tmp_path)
    run_report(bolt_wltc, tmp_path / "new" / "r.html")  # the folder is made
    assert (tmp_path / "new" / "r.html").is_file()
    (tmp_path / "file").write_text("x")
    with pytest.raises(InvalidInputError, match="cannot create the folder"):
        run_report(bolt_wltc, tmp_path / "file" / "r.html")
    with pytest.raises(InvalidInputError, match="not a tractive report"):
        read_report_data("<html></html>")
    monkeypatch.setitem(sys.modules, "plotly", None)
    monkeypatch.setitem(sys.modules, "plotly.graph_objects", None)
    with pytest.raises(InvalidInputError, match=r"pip install 'tractive\[report\]'"):
        run_report(bolt_wltc)


def test_a_saved_folder_reads_back_to_the_same_report(tmp_path, bolt_wltc):
    from tractive.output.load import folder_kind, read_result

    bolt_wltc.save(tmp_path / "run", figures=False)
    back = read_result(tmp_path / "run")
    assert folder_kind(tmp_path / "run") == "run" and type(back) is type(bolt_wltc)
    pd.testing.assert_frame_equal(back.timeseries, bolt_wltc.timeseries, check_exact=False, rtol=1e-9,
                                  check_dtype=False, check_categorical=False, check_index_type=False,
                                  check_column_type=False)
    assert back.ledger.residual_j == pytest.approx(bolt_wltc.ledger.residual_j, abs=1e-6)
    a, b = read_report_data(run_report(back)), read_report_data(run_report(bolt_wltc))
    assert a["summary"] == b["summary"] and a["provenance"]["vehicle_sha256"] == b["provenance"]["vehicle_sha256"]
    with pytest.raises(InvalidInputError, match="holds no saved result"):
        folder_kind(tmp_path)


# -- in a real browser ----------------------------------------------------------------------------

def open_in_chromium(html: Path, png: Path, profile: Path, height: int = 2400) -> list[str]:
    """Open ``html`` in headless Chromium, screenshot it into ``png``; return the console messages."""
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
           "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
           f"--screenshot={png}", f"--window-size=1400,{height}", "--virtual-time-budget=15000",
           "--enable-logging=stderr", "--v=0", html.resolve().as_uri()]
    for attempt in range(2):  # a headless browser now and then hangs on a loaded machine: once more, anew
        shutil.rmtree(profile, ignore_errors=True)
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, stdin=subprocess.DEVNULL)
            break
        except subprocess.TimeoutExpired:
            if attempt:
                raise
    return [line for line in done.stderr.splitlines() if ":CONSOLE" in line]


def _sweep_html(tmp_path):
    from tractive.studies.sweep.report import sweep_html_report
    from tractive.studies.sweep.run import read_sweep_spec, run_sweep

    spec = tmp_path / "spec.toml"
    spec.write_text('vehicle = "chevrolet_bolt_2017"\ncycles = ["udds"]\npack_specific_energy_wh_per_kg = 150\n'
                    '[grid]\n"battery.capacity_ah" = [120, 160, 200]\n"body.mass_kg" = [1600, 1800]\n')
    run_sweep(read_sweep_spec(spec), tmp_path / "sweep", progress=False)
    return sweep_html_report(tmp_path / "sweep")


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (apt-get install chromium; .ci/run installs it)")
@pytest.mark.parametrize("kind", ["run", "thermal run", "paper", "comparison", "measured", "range", "sweep"])
def test_every_kind_renders_in_chromium_without_console_errors(tmp_path, kind, bolt_wltc, cold_bolt_udds):
    html = tmp_path / f"{kind.replace(' ', '_')}.html"
    if kind == "run":
        run_report(bolt_wltc, html)
    elif kind == "thermal run":
        run_report(cold_bolt_udds, html)
    elif kind == "paper":
        run_report(tractive.run_paper(), html)
    elif kind == "comparison":
        leaf = tractive.simulate(tractive.load_vehicle("nissan_leaf_24kwh_2016"), tractive.load_cycle("wltc_class3b"))
        comparison_report([bolt_wltc, leaf], html)
    elif kind == "measured":
        from tractive.cycles.csv import read_measured_csv

        vehicle = tractive.load_vehicle("tesla_model_3_rwd_2022")
        run = read_measured_csv(ROOT / "examples" / "measured" / "hwfet.csv")
        measured_report(vehicle.name, [{"run": run, "simulation": tractive.simulate(vehicle, run.cycle)}], html)
    elif kind == "range":
        range_report(tractive.estimate_range(tractive.load_vehicle("nissan_leaf_24kwh_2016"),
                                             tractive.load_cycle("udds")), html)
    else:
        html = _sweep_html(tmp_path)
    png = html.with_suffix(".png")
    console = open_in_chromium(html, png, tmp_path / "profile")
    n_figures = len(read_report_figures(html))
    rendered = [line for line in console if f"tractive report rendered {n_figures} figures" in line]
    others = [line for line in console if line not in rendered]
    assert rendered, f"the page did not finish drawing; console: {console}"
    assert not others, others
    assert png.stat().st_size > 50_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (apt-get install chromium; .ci/run installs it)")
def test_the_console_check_sees_an_error(tmp_path):
    page = tmp_path / "bad.html"
    page.write_text("<html><body><script>undefinedFunction();</script></body></html>")
    console = open_in_chromium(page, tmp_path / "bad.png", tmp_path / "profile", height=200)
    assert any("undefinedFunction is not defined" in line for line in console)


def test_the_ci_script_installs_chromium():
    script = (ROOT / ".ci" / "run").read_text()
    assert "apt-get install" in script and "chromium" in script
    assert os.access(ROOT / ".ci" / "run", os.R_OK)


def test_hover_labels_carry_the_whole_trace_name(bolt_wltc):
    # plotly cuts a trace name at 15 characters in the hover: "battery terminals (discharge +)" and
    # "battery terminal voltage" were both "battery term...", two runs of one car both "2017 Chevrol..."
    run = read_report_figures(run_report(bolt_wltc))[0]
    assert run["layout"]["hoverlabel"]["namelength"] == -1
    other = tractive.simulate(tractive.load_vehicle("chevrolet_bolt_2017").replace(**{"body.mass_kg": 1900.0}),
                              tractive.load_cycle("wltc_class3b"), name="2017 Chevrolet Bolt, 1900 kg")
    figures = read_report_figures(comparison_report([bolt_wltc, other]))
    assert figures[0]["layout"]["hoverlabel"]["namelength"] == -1


_HOVER_SCRIPT = """<script>
(function wait() {
  if (!document.body.getAttribute("data-rendered")) { return setTimeout(wait, 50); }
  var gd = document.getElementById("tractive-figure-0");
  Plotly.Fx.hover(gd, {xval: 547}, ["xy"]);
  setTimeout(function () {
    var texts = Array.prototype.map.call(gd.querySelectorAll(".hoverlayer text"), function (t) { return t.textContent; });
    console.log("hover: " + texts.join(" | "));
  }, 200);
})();
</script></body>"""


@pytest.mark.skipif(CHROMIUM is None, reason="needs Debian's chromium (apt-get install chromium; .ci/run installs it)")
def test_the_hover_of_a_comparison_tells_the_runs_apart_in_chromium(tmp_path):
    bolt, udds = tractive.load_vehicle("chevrolet_bolt_2017"), tractive.load_cycle("udds")
    runs = [tractive.simulate(bolt, udds, name="2017 Chevrolet Bolt, 1758 kg"),
            tractive.simulate(bolt.replace(**{"body.mass_kg": 1900.0}), udds, name="2017 Chevrolet Bolt, 1900 kg")]
    html = tmp_path / "cmp.html"
    html.write_text(comparison_report(runs).replace("</body>", _HOVER_SCRIPT, 1), encoding="utf-8")
    hover = [line for line in open_in_chromium(html, tmp_path / "cmp.png", tmp_path / "profile", height=900)
             if "hover: " in line]
    assert hover, "no hover label was drawn"
    assert "2017 Chevrolet Bolt, 1758 kg" in hover[0] and "2017 Chevrolet Bolt, 1900 kg" in hover[0], hover[0]
    speed = runs[0].timeseries.set_index("time_s")["speed_m_per_s"][547.0] * 3.6
    assert f"{speed:.7g}" in hover[0]  # the value shown is the run's, in km/h


@pytest.mark.parametrize(("call", "message"), [
    (lambda r, p: run_report(r, p, overwrite="no"), "overwrite must be True or False"),  # replaced the file
    (lambda r, p: run_report(r, 3), "report file must be a file path"),
    (lambda r, p: comparison_report(r), "a comparison needs a list of results, got SimulationResult (for one run: "
                                        "run_report)"),
    (lambda r, p: comparison_report([r, r], labels="ab"), "labels must be a list of names"),  # labels 'a', 'b'
    (lambda r, p: range_report(r), "a range report needs a range estimate"),  # an AttributeError
    (lambda r, p: read_report_data(p.parent / "none.html"), "does not exist"),  # FileNotFoundError
    (lambda r, p: read_report_data(p.parent), "is a folder"),
    (lambda r, p: read_report_data('<script type="application/json" id="tractive-data">{"kind": "ru'),
     "is not valid JSON (the file is cut short or edited)"),
])
def test_more_bad_input(tmp_path, bolt_wltc, call, message):
    path = tmp_path / "mine.html"
    path.write_text("mine")
    with pytest.raises(InvalidInputError) as err:
        call(bolt_wltc, path)
    assert message in str(err.value)
    assert path.read_text() == "mine"
