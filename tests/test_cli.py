import json
import re
import subprocess
from pathlib import Path
import sys

import pandas as pd
import pytest

from tractive.cli.main import main

SUMMARY_KEYS = [
    "motor_shaft_energy_motoring_j", "motor_shaft_energy_regen_j", "battery_chemical_energy_j",
    "battery_terminal_energy_j", "motor_copper_loss_j", "battery_internal_loss_j", "converter_loss_j",
    "energy_balance_residual_j", "converter_gain_mean",
]
TIMESERIES_COLUMNS = [
    "time_s", "motor_speed_rad_per_s", "motor_torque_n_m", "motor_voltage_v", "motor_current_a",
    "battery_voltage_v", "battery_current_a", "converter_gain", "converter_gain_exact",
    "battery_voltage_error_v", "soc", "mode",
]
FIGURES = [
    "fig5_motor_controller_voltage.png", "fig6_motor_controller_current.png", "fig7_battery_voltage_error.png",
    "fig8_controller_gain.png", "four_quadrant.png", "energy_flow.png", "road_load.png",
]


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    assert main(["paper", "--out", str(out)]) == 0
    return out


def test_paper_writes_summary_timeseries_and_figures(paper_dir):
    summary = json.loads((paper_dir / "summary.json").read_text())
    for key in SUMMARY_KEYS:
        assert isinstance(summary[key], float), key
    assert summary["motor_shaft_energy_regen_j"] < 0
    ts = pd.read_csv(paper_dir / "timeseries.csv")
    for col in TIMESERIES_COLUMNS:
        assert col in ts.columns, col
    assert set(ts["mode"]) == {"motoring", "regenerating", "idle"}
    for name in FIGURES:
        data = (paper_dir / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    ledger = pd.read_csv(paper_dir / "ledger.csv")
    assert "energy_balance_residual_j" in set(ledger["key"])
    # no temporary file is left behind by the atomic writes
    assert not list(paper_dir.glob("*.part"))


def test_prints_a_summary_table(tmp_path, capsys):
    assert main(["paper", "--no-figures", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"shaft work, motoring +0.7966 +kWh", out)


def test_refuses_to_overwrite_without_force(paper_dir, capsys):
    before = (paper_dir / "summary.json").stat().st_mtime_ns
    assert main(["paper", "--out", str(paper_dir)]) == 2
    err = capsys.readouterr().err
    assert "already holds" in err and "--force" in err and "Traceback" not in err
    assert (paper_dir / "summary.json").stat().st_mtime_ns == before
    assert main(["paper", "--force", "--out", str(paper_dir)]) == 0


def test_force_does_not_leave_an_earlier_result_s_files_beside_a_new_one(tmp_path, capsys):
    out = tmp_path / "run"
    bolt = ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", str(out)]
    leaf = ["simulate", "--vehicle", "nissan_leaf_24kwh_2016", "--cycle", "hwfet", "--out", str(out), "--force"]
    assert main(bolt + ["--format", "parquet"]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # the Bolt's timeseries.parquet would stay beside the Leaf's summary (and `tractive report` read it),
    # and its figures beside a run without figures
    for extra, stale in (([], "timeseries.parquet"), (["--no-figures", "--format", "parquet"], "speed.png")):
        assert main(leaf + extra) == 2
        err = capsys.readouterr().err
        assert f"holds {stale}" in err and "of an earlier result" in err and err.count("\n") == 1, err
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert main(leaf + ["--format", "parquet"]) == 0  # the same files: replaced
    assert json.loads((out / "summary.json").read_text())["vehicle"] == "2016 Nissan Leaf 24 kWh"


def test_a_run_of_another_kind_is_not_written_beside_an_earlier_result(tmp_path, capsys):
    from tractive.output.figures.cycle import CYCLE_FIGURES

    out = tmp_path / "run"
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", str(out)]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    # the paper's summary and figures would sit beside the Bolt's speed.png, soc.png ... (and `tractive
    # report` read both); --force replaces files, it does not mix two runs
    assert main(["paper", "--out", str(out), "--force"]) == 2
    err = capsys.readouterr().err
    assert f"holds {CYCLE_FIGURES[0]}" in err and "another kind of run" in err and err.count("\n") == 1, err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    # and the other way round
    paper = tmp_path / "paper"
    assert main(["paper", "--out", str(paper)]) == 0
    capsys.readouterr()
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", str(paper), "--force"]) == 2
    assert "fig5_motor_controller_voltage.png" in capsys.readouterr().err
    assert main(["paper", "--out", str(paper), "--force"]) == 0  # the same kind of run: replaced


def test_json_output(capsys):
    assert main(["paper", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["converter_gain_mean"] == pytest.approx(4.0, abs=0.05)


@pytest.mark.parametrize(
    "argv, code, message",
    [
        (["scenario", "papr"], 2, "unknown scenario 'papr' (did you mean 'paper'?)"),
        (["paper", "--time-step", "-1"], 2, "time step = -1 s is out of range"),
        (["paper", "--time-step", "abc"], 2, "is not a valid float"),
        (["paper", "--gain", "fast"], 2, "'fast' is not one of"),
    ],
)
def test_bad_input_gives_one_line_and_status(argv, code, message, capsys):
    assert main(argv) == code
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


def test_unwritable_output_folder(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    assert main(["paper", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err
    assert "cannot create output folder" in err and "Traceback" not in err
    assert main(["paper", "--out", str(blocker)]) == 2
    assert "is a file" in capsys.readouterr().err


def test_lists(capsys):
    assert main(["scenarios", "--json"]) == 0
    names = [s["name"] for s in json.loads(capsys.readouterr().out)]
    assert names[0] == "paper"
    assert main(["cycles", "--json"]) == 0
    cycles = json.loads(capsys.readouterr().out)
    assert {"name", "duration_s", "distance_m", "max_speed_m_per_s"} <= set(cycles[0])
    assert len(cycles) == 16


def test_console_entry_point_runs_in_a_subprocess(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "tractive", "scenario", "nope"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "error: unknown scenario" in proc.stderr
    debug = subprocess.run([sys.executable, "-m", "tractive", "--debug", "scenario", "nope"], capture_output=True, text=True)
    assert debug.returncode == 2 and "Traceback" in debug.stderr


SIM_KEYS = [
    "distance_m", "duration_s", "wheel_energy_positive_j", "wheel_energy_negative_j", "battery_terminal_energy_j",
    "battery_chemical_energy_j", "regen_energy_j", "friction_brake_energy_j", "aux_energy_j",
    "energy_balance_residual_j", "consumption_wh_per_km", "soc_start", "soc_end", "trace_miss_s",
]


def test_simulate_writes_summary_series_and_figures(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", str(out)]) == 0
    assert "consumption" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    for key in SIM_KEYS:
        assert key in summary, key
    assert 50 < summary["consumption_wh_per_km"] < 300
    ts = pd.read_csv(out / "timeseries.csv")
    assert {"time_s", "speed_m_per_s", "battery_current_a", "soc", "motor_torque_n_m"} <= set(ts.columns)
    for name in ("speed.png", "power_flow.png", "battery.png", "soc.png", "motor_map.png", "energy_flow.png"):
        assert (out / name).read_bytes()[:4] == b"\x89PNG"


def test_simulate_parquet_and_json(tmp_path, capsys):
    out = tmp_path / "pq"
    assert main(["simulate", "--vehicle", "tesla_model_3_rwd_2022", "--cycle", "wltc_class3b:low", "--out", str(out),
                 "--format", "parquet", "--no-figures", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    ts = pd.read_parquet(out / "timeseries.parquet")
    assert summary["duration_s"] == pytest.approx(ts["time_s"].iloc[-1])


def test_simulate_a_user_cycle_and_vehicle_file(tmp_path, capsys):
    cycle = tmp_path / "trip.csv"
    cycle.write_text("time_s,speed_kmh,grade\n0,0,0\n10,50,0.02\n60,50,0.02\n70,0,0\n")
    from tractive.vehicle.presets import load_vehicle

    car = tmp_path / "car.toml"
    load_vehicle("nissan_leaf_24kwh_2016").write_toml(car)
    assert main(["simulate", "--vehicle", str(car), "--cycle", str(cycle), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["distance_m"] == pytest.approx(50 / 3.6 * (5 + 50 + 5))


@pytest.mark.parametrize(
    "argv, code, message",
    [
        (["simulate", "--vehicle", "chevrolet_bolt", "--cycle", "udds"], 2, "nearest preset: 'chevrolet_bolt_2017'"),
        (["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udsd"], 2, "did you mean 'udds'"),
        (["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "missing.csv"], 2, "missing.csv"),
        (["simulate", "--vehicle", "nope.toml", "--cycle", "udds"], 2, "does not exist"),
        (["simulate", "--vehicle", "mitsubishi_i_miev_2016", "--cycle", "us06"], 3, "cannot follow the cycle"),
    ],
)
def test_simulate_bad_input(argv, code, message, capsys):
    assert main(argv) == code
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and err.count("\n") == 1


def test_simulate_bad_vehicle_file(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    from tractive.vehicle.presets import load_vehicle

    text = load_vehicle("chevrolet_bolt_2017").to_toml().replace("mass_kg = 1757.77", "mass_kgg = 1757.77")
    bad.write_text(text)
    assert main(["simulate", "--vehicle", str(bad), "--cycle", "udds"]) == 2
    err = capsys.readouterr().err
    assert "unknown key 'body.mass_kgg' (did you mean 'mass_kg'?)" in err
    bad.write_text(text.replace("mass_kgg = 1757.77", "mass_kg = -5"))
    assert main(["simulate", "--vehicle", str(bad), "--cycle", "udds"]) == 2
    assert "body.mass_kg = -5 kg is out of range" in capsys.readouterr().err
    bad.write_text("name = 'x'\n[body\n")
    assert main(["simulate", "--vehicle", str(bad), "--cycle", "udds"]) == 2
    assert "is not valid TOML" in capsys.readouterr().err


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("[regen]", "[regn]"), "unknown key 'regn' in the file (did you mean 'regen'?)"),
    (lambda t: t.split("\n", 1)[1], 'the file needs a name = "..."'),
    (lambda t: t.replace("[auxiliary]\npower_w = 250.0\n", ""), "the file has no [auxiliary] table"),
])
def test_a_bad_vehicle_file_is_named_once(tmp_path, capsys, edit, message):
    from tractive.vehicle.presets import load_vehicle

    bad = tmp_path / "bad.toml"
    bad.write_text(edit(load_vehicle("chevrolet_bolt_2017").to_toml()))
    assert main(["simulate", "--vehicle", str(bad), "--cycle", "udds"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count(str(bad)) == 1 and err.count("\n") == 1, err


def test_range_json(capsys, tmp_path):
    assert main(["range", "--vehicle", "nissan_leaf_24kwh_2016", "--cycle", "udds", "--json", "--out", str(tmp_path)]) == 0
    s = json.loads(capsys.readouterr().out)
    assert {"range_km", "usable_energy_j", "cycles_completed"} <= set(s)
    assert 80 < s["range_km"] < 250
    assert (tmp_path / "soc_trace.csv").exists()


def test_vehicles_list(capsys):
    assert main(["vehicles", "--json"]) == 0
    names = [v["name"] for v in json.loads(capsys.readouterr().out)]
    assert "mercedes_c_class_paper" in names and len(names) >= 20


EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "paper_scenario.toml"


def test_scenario_file_reproduces_the_paper(capsys):
    assert main(["scenario", str(EXAMPLE), "--json"]) == 0
    from_file = json.loads(capsys.readouterr().out)
    assert main(["paper", "--json"]) == 0
    built_in = json.loads(capsys.readouterr().out)
    # the same tables on the same vehicle file: the same run (the built-in one also reports road load)
    assert from_file.pop("scenario") == "paper-from-file" and built_in.pop("scenario") == "paper"
    assert {k: v for k, v in built_in.items() if not k.startswith("road_load_")} == from_file


PAPER_VEHICLE_FILE = Path(__file__).resolve().parents[1] / "src" / "tractive" / "data" / "vehicles" / "mercedes_c_class_paper.toml"


@pytest.mark.parametrize("edit, message", [
    (("time_s = [0, 20, 50, 85, 100]", "time_s = [0, 50, 20, 85, 100]"), "unsorted breakpoint at index 2"),
    (("time_s = [0, 20, 50, 85, 100]", "time_s = [0, 20, 20, 85, 100]"), "duplicate breakpoint at index 2"),
    (("time_s = [0, 10, 20, 40, 55, 80, 100]", "time_s = [200, 210, 220, 240, 255, 280, 300]"),
     "[speed_table] spans 0 to 100 s and [torque_table] 200 to 300 s; give both over the same times"),
    (("time_s = [0, 10, 20, 40, 55, 80, 100]", "time_s = [50, 60, 70, 80, 90, 95, 100]"), "[torque_table] 50 to 100 s"),
    (("speed_rpm = [0, 2000, 5000, 1000, 2000]", "speed_rpm = [0, nan, 5000, 1000, 2000]"), "non-finite value"),
    (('vehicle = "mercedes_c_class_paper"', 'vehicle = "chevrolet_bolt_2017"'), "needs motor.type = 'pmdc'"),
    (('vehicle = "mercedes_c_class_paper"', 'vehicle = "mercedes_c_class_papr"'), "nearest preset: 'mercedes_c_class_paper'"),
    (('vehicle = "mercedes_c_class_paper"', 'vehicle = "mercedes_c_class_paper"\n[motor]\narmature_resistance_ohm = 0.1'),
     "the drivetrain's parameters live in a vehicle file"),
])
def test_bad_scenario_files(tmp_path, capsys, edit, message):
    text = EXAMPLE.read_text().replace(*edit)
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    code = main(["scenario", str(bad)])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and "Traceback" not in err and err.count("\n") == 1


@pytest.mark.parametrize("edit, message", [
    (("internal_resistance_ohm = 0.026690000000000002", "internal_resistance_ohm = -0.02669"),
     "internal_resistance_ohm = -0.02669 ohm is out of range"),
    (("mass_kg = 1625.0", "mass_kg = -1625.0"), "mass_kg = -1625 kg is out of range"),
    (("emf_v = 200.0", "emf_vv = 200.0"), "unknown key 'battery.emf_vv' (did you mean 'emf_v'?)"),
    (("emf_v = 200.0", "emf_v = 20.0"), "exceeds what the battery can deliver"),
    (("[controller]", "[controler]"), "unknown key 'controler'"),
])
def test_bad_vehicle_of_a_scenario(tmp_path, capsys, edit, message):
    car = PAPER_VEHICLE_FILE.read_text()
    assert edit[0] in car
    (tmp_path / "car.toml").write_text(car.replace(*edit))
    (tmp_path / "scenario.toml").write_text(EXAMPLE.read_text().replace('vehicle = "mercedes_c_class_paper"',
                                                                        'vehicle = "car.toml"'))
    code = main(["scenario", str(tmp_path / "scenario.toml")])
    err = capsys.readouterr().err
    assert code == (3 if "deliver" in message else 2)
    assert message in err and "Traceback" not in err and err.count("\n") == 1


@pytest.mark.parametrize("args, fragment", [
    (["simulate", "--vehicle", "chevrolet_bolt_2017"], "Missing option '--cycle'. (see 'tractive simulate --help')"),
    (["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--on-limit", "maybe"], "'maybe' is not one of"),
    (["nonsense"], "No such command 'nonsense'. (see 'tractive --help')"),
    (["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--bogus"], "No such option '--bogus'"),
])
def test_usage_errors_are_one_line_too(args, fragment, capsys):
    from tractive.cli.main import main

    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and fragment in err and err.count("\n") == 1


def test_help_and_version_exit_zero(capsys):
    from tractive.cli.main import main

    assert main(["--help"]) == 0 and "Commands:" in capsys.readouterr().out
    assert main(["simulate", "--help"]) == 0 and "--vehicle" in capsys.readouterr().out
    assert main(["--version"]) == 0 and "version" in capsys.readouterr().out


# -- conveniences: --set, vehicle show/export, --html, report, the compile notice -----------------

def test_set_changes_a_parameter_as_the_file_would(capsys):
    import tractive

    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--json",
                 "--set", "body.mass_kg=1900", "--set", "auxiliary.power_w=500"]) == 0
    got = json.loads(capsys.readouterr().out)
    bolt = tractive.load_vehicle("chevrolet_bolt_2017").replace(**{"body.mass_kg": 1900.0, "auxiliary.power_w": 500.0})
    want = tractive.simulate(bolt, tractive.load_cycle("udds")).summary
    assert got["consumption_wh_per_km"] == want["consumption_wh_per_km"]
    assert main(["range", "--vehicle", "nissan_leaf_24kwh_2016", "--cycle", "udds", "--json",
                 "--set", "battery.soc_min=0.2"]) == 0
    assert json.loads(capsys.readouterr().out)["soc_end"] == 0.2


@pytest.mark.parametrize("setting, message", [
    ("body.mass_kilo=1900", "unknown key 'body.mass_kilo' (did you mean 'body.mass_kg'?)"),
    ("body.mass_kg=-3", "body.mass_kg = -3 kg is out of range"),
    ("body.mass_kg", "give SECTION.KEY=VALUE"),
    ("bodi.mass_kg=1", "unknown section 'bodi'"),
    ("body.mass_kg=[1, 2", "is not a TOML value"),
    ("motor.type=\"pmdcc\"", "motor.type = 'pmdcc' is not known"),
    ("mass_kg=1900", "a parameter is named with its section, here 'body.mass_kg'"),
])
def test_set_errors_are_one_line(setting, message, capsys):
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--set", setting]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


@pytest.mark.parametrize("cycle", ["udds", "hwfet"])
def test_grade_smoothing_is_checked_for_a_cycle_without_elevation_too(cycle, capsys):
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", cycle, "--grade-smoothing-m", "-5"]) == 2
    err = capsys.readouterr().err
    assert "grade_smoothing_m (--grade-smoothing-m) = -5 m is out of range; allowed: 0 to 100000 m" in err and err.count("\n") == 1


def test_set_of_a_whole_table_the_vehicle_has_is_refused(capsys):
    argv = ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--json"]
    # it would have reset regen.fade_speed_m_per_s (and every other key of [regen]) to its default, unsaid
    assert main(argv + ["--set", "regen={max_fraction=0.5}"]) == 2
    err = capsys.readouterr().err
    assert "would replace the vehicle's whole [regen] table" in err and "--set regen.KEY=VALUE" in err
    # a table the vehicle lacks is added (an empty one takes the documented defaults)
    assert main(argv + ["--set", "cabin={}", "--set", "hvac={heater=\"heat_pump\"}"]) == 0
    assert json.loads(capsys.readouterr().out)["hvac_energy_j"] >= 0.0


def test_set_of_one_key_twice_with_two_values_is_refused(capsys):
    argv = ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--json"]
    assert main(argv + ["--set", "body.mass_kg=1800", "--set", "body.mass_kg = 1900"]) == 2
    err = capsys.readouterr().err
    assert "--set body.mass_kg is given twice (1800 and 1900); give it once" in err and err.count("\n") == 1
    assert main(argv + ["--set", "body.mass_kg=1800", "--set", "body.mass_kg=1800.0"]) == 0  # the same value


def test_set_on_label_performance_charge_and_range_temperature_is_the_changed_vehicle(capsys):
    import tractive
    from tractive.chain.performance import run_performance
    from tractive.studies.charge import charge, parse_charger
    from tractive.studies.label import label_figures
    from tractive.studies.range_temperature import range_against_temperature
    from tractive.vehicle.params import with_thermal_defaults

    bolt = tractive.load_vehicle("chevrolet_bolt_2017")
    heavy = bolt.replace(**{"body.mass_kg": 2100.0})
    assert main(["label", "--vehicle", "chevrolet_bolt_2017", "--json", "--set", "body.mass_kg=2100"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["us_unadjusted_city_kwh_per_100mi"] == label_figures(heavy)["us_unadjusted_city_kwh_per_100mi"]
    assert got["us_unadjusted_city_kwh_per_100mi"] > label_figures(bolt)["us_unadjusted_city_kwh_per_100mi"]
    weak = bolt.replace(**{"motor.max_power_w": 80e3})
    assert main(["performance", "--vehicle", "chevrolet_bolt_2017", "--json", "--set", "motor.max_power_w=80000"]) == 0
    assert json.loads(capsys.readouterr().out)["acceleration_0_100_kmh_s"] == \
        run_performance(weak).summary["acceleration_0_100_kmh_s"] > run_performance(bolt).summary["acceleration_0_100_kmh_s"]
    big = bolt.replace(**{"battery.capacity_ah": 200.0})
    assert main(["charge", "--vehicle", "chevrolet_bolt_2017", "--from", "0.2", "--to", "0.8", "--charger", "ac:7",
                 "--json", "--set", "battery.capacity_ah=200"]) == 0
    assert json.loads(capsys.readouterr().out)["grid_energy_j"] == \
        charge(big, 0.2, 0.8, parse_charger("ac:7")).summary["grid_energy_j"]
    # a thermal table the vehicle lacks takes its defaults first, so that --set can change it
    assert main(["range-temperature", "--vehicle", "chevrolet_bolt_2017", "--temperatures", "-7", "--json",
                 "--set", "hvac.set_point_k=291.15"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["thermal_tables_defaulted"] == ["cabin", "hvac", "pack_thermal", "warm_up"]
    cool, _ = with_thermal_defaults(bolt)
    want = range_against_temperature(cool.replace(**{"hvac.set_point_k": 291.15}), tractive.load_cycle("udds"), [-7.0])
    assert got["rows"] == json.loads(json.dumps(want.table.to_dict(orient="records")))
    assert main(["label", "--vehicle", "chevrolet_bolt_2017", "--set", "body.mass_kg=-1"]) == 2
    assert "body.mass_kg = -1 kg is out of range" in capsys.readouterr().err


def test_a_cold_run_without_thermal_tables_says_so_and_thermal_adds_them(capsys):
    import tractive
    from tractive.vehicle.params import with_thermal_defaults

    assert main(["range", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--ambient-temperature", "-7",
                 "--json"]) == 0
    out = capsys.readouterr()
    notes = [line for line in out.err.splitlines() if line.startswith("note:")]
    assert len(notes) == 1 and "has no thermal tables" in notes[0] and "--thermal adds them" in notes[0], out.err
    plain = json.loads(out.out)
    assert main(["range", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--ambient-temperature", "-7",
                 "--thermal", "--json"]) == 0
    out = capsys.readouterr()
    assert "has no thermal tables" not in out.err and "added with their documented defaults" in out.err
    cold = json.loads(out.out)
    bolt, _ = with_thermal_defaults(tractive.load_vehicle("chevrolet_bolt_2017"))
    want = tractive.estimate_range(bolt, tractive.load_cycle("udds").with_ambient_temperature(-7.0)).summary
    assert cold["range_km"] == want["range_km"] < 0.8 * plain["range_km"]  # the heater and the cold car
    # --set applies after the defaults; a cycle without an ambient temperature gives no note
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--thermal", "--json",
                 "--set", "hvac.set_point_k=291.15"]) == 0
    assert "has no thermal tables" not in capsys.readouterr().err
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--json"]) == 0
    assert "note:" not in capsys.readouterr().err


def test_set_on_validate_applies_to_one_vehicle_only(capsys):
    runs = Path(__file__).resolve().parents[1] / "examples" / "measured"
    assert main(["validate", "--vehicle", "tesla_model_3_rwd_2022", "--measured", str(runs / "us06.csv"), "--json",
                 "--set", "body.mass_kg=2000"]) == 0
    heavy = json.loads(capsys.readouterr().out)
    assert main(["validate", "--vehicle", "tesla_model_3_rwd_2022", "--measured", str(runs / "us06.csv"), "--json"]) == 0
    base = json.loads(capsys.readouterr().out)
    assert heavy["runs"][0]["energy_simulated_j"] > base["runs"][0]["energy_simulated_j"]
    assert main(["validate", "--set", "body.mass_kg=2000"]) == 2
    assert "--set changes one vehicle: give it with --vehicle PRESET" in capsys.readouterr().err
    assert main(["validate", "--set", "body.mass_kg=1900", "--window", "5"]) == 2
    assert "--window, --set apply to measured runs only: give them with" in capsys.readouterr().err


def test_vehicle_export_round_trips_and_refuses_to_overwrite(tmp_path, capsys):
    import tractive

    assert main(["vehicle", "export", "chevrolet_bolt_2017"]) == 0
    text = capsys.readouterr().out
    assert tractive.read_vehicle_toml(text, is_text=True) == tractive.load_vehicle("chevrolet_bolt_2017")
    out = tmp_path / "mine.toml"
    assert main(["vehicle", "export", "chevrolet_bolt_2017", "--out", str(out), "--set", "body.mass_kg=1800"]) == 0
    assert tractive.load_vehicle(out).body.mass_kg == 1800.0
    out.write_text("mine")
    assert main(["vehicle", "export", "chevrolet_bolt_2017", "--out", str(out)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err and out.read_text() == "mine"
    assert main(["vehicle", "export", "chevrolet_bolt_2017", "--out", str(out), "--force"]) == 0
    assert main(["vehicle", "show", "chevrolet_bolt_2017"]) == 0
    shown = capsys.readouterr().out
    assert "[battery]" in shown and "capacity_ah" in shown and " A h" in shown and "mass_kg" in shown
    assert main(["vehicle", "show", "no_such_car"]) == 2


def test_html_on_the_commands_and_tractive_report(tmp_path, capsys):
    pytest.importorskip("plotly")
    from tractive.output.report import read_report_data

    html = tmp_path / "sim.html"
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", str(tmp_path / "run"),
                 "--no-figures", "--html", str(html)]) == 0
    direct = read_report_data(html)
    assert main(["report", str(tmp_path / "run")]) == 0
    again = read_report_data(tmp_path / "run" / "report.html")
    assert again["summary"] == direct["summary"] and again["provenance"]["cycle_sha256"] == direct["provenance"]["cycle_sha256"]
    assert main(["report", str(tmp_path / "run")]) == 2  # exists
    assert main(["simulate", "--vehicle", "nissan_leaf_24kwh_2016", "--cycle", "udds", "--out", str(tmp_path / "leaf"),
                 "--no-figures"]) == 0
    assert main(["report", str(tmp_path / "run"), str(tmp_path / "leaf")]) == 2
    assert "needs --out" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "run"), str(tmp_path / "leaf"), "--out", str(tmp_path / "cmp.html")]) == 0
    assert read_report_data(tmp_path / "cmp.html")["kind"] == "comparison"
    assert main(["range", "--vehicle", "nissan_leaf_24kwh_2016", "--cycle", "udds", "--out", str(tmp_path / "range"),
                 "--html", str(tmp_path / "range.html")]) == 0
    assert main(["report", str(tmp_path / "range")]) == 0
    assert read_report_data(tmp_path / "range" / "report.html")["kind"] == "range"
    assert main(["paper", "--html", str(tmp_path / "paper.html")]) == 0
    assert read_report_data(tmp_path / "paper.html")["result_type"] == "DrivetrainResult"
    assert main(["report", str(tmp_path)]) == 2
    assert "holds no saved result" in capsys.readouterr().err


def _refused(argv, capsys, fragment):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1, err


def test_html_is_checked_before_the_run_and_never_replaces_a_result_or_an_input(tmp_path, capsys):
    cycle = tmp_path / "trip.csv"
    cycle.write_text("time_s,speed_m_per_s\n0,0\n1,1\n2,2\n3,1\n4,0\n")
    mine = tmp_path / "mine.html"
    mine.write_text("mine")
    run = ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", str(cycle), "--no-figures"]
    # an existing --html without --force: refused before anything is written into --out
    _refused(run + ["--out", str(tmp_path / "new"), "--html", str(mine)], capsys, "exists; pass --force")
    assert not (tmp_path / "new").exists() and mine.read_text() == "mine"
    _refused(["range", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", str(tmp_path / "r"),
              "--html", str(mine)], capsys, "exists; pass --force")
    assert not (tmp_path / "r").exists()
    # a file of the result, or an input, even with --force
    assert main(run + ["--out", str(tmp_path / "run")]) == 0
    summary = (tmp_path / "run" / "summary.json").read_text()
    capsys.readouterr()
    _refused(run + ["--out", str(tmp_path / "run"), "--force", "--html", str(tmp_path / "run" / "summary.json")],
             capsys, "would replace a file of the result in")
    _refused(run + ["--force", "--html", str(cycle)], capsys, "--html " + str(cycle) + " is one of the run's inputs")
    _refused(["paper", "--out", str(tmp_path / "run"), "--force", "--html", str(tmp_path / "run" / "ledger.csv")],
             capsys, "would replace a file of the result in")
    _refused(["report", str(tmp_path / "run"), "--force", "--out", str(tmp_path / "run" / "summary.json")],
             capsys, "would replace a file of the result in")
    assert (tmp_path / "run" / "summary.json").read_text() == summary
    assert cycle.read_text().startswith("time_s,")


def test_validate_html_is_not_a_measured_run_and_is_reported_alone(tmp_path, capsys):
    pytest.importorskip("plotly")
    measured = tmp_path / "run.csv"
    measured.write_text((Path(__file__).resolve().parents[1] / "examples" / "measured" / "us06.csv").read_text())
    argv = ["validate", "--vehicle", "tesla_model_3_rwd_2022", "--measured", str(measured)]
    _refused(argv + ["--html", str(measured), "--force"], capsys, "is one of the run's inputs")
    assert measured.read_text().startswith("time_s,")
    assert main(argv + ["--html", str(tmp_path / "v.html")]) == 0
    out = capsys.readouterr().out
    assert f"wrote report {tmp_path / 'v.html'}" in out and "None" not in out


def test_the_compile_notice(monkeypatch, capsys):
    import tractive.chain.simulate as sim

    monkeypatch.setattr(sim, "engine_needs_compiling", lambda parallel=False: True)
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--json"]) == 0
    err = capsys.readouterr().err
    assert err.startswith("compiling the simulation engine") and err.count("\n") == 1
    monkeypatch.undo()
    assert not sim.engine_needs_compiling()  # compiled now, in this process
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--json"]) == 0
    assert "note:" not in capsys.readouterr().err


def test_an_empty_or_stale_numba_cache_is_seen(monkeypatch):
    import types

    import tractive.chain.kernel as engine
    from tractive.chain.simulate import engine_needs_compiling

    def dispatcher(signatures, index):
        cache_file = types.SimpleNamespace(_load_index=lambda: index)
        return types.SimpleNamespace(signatures=signatures, _cache=types.SimpleNamespace(_cache_file=cache_file))

    monkeypatch.setattr(engine, "_kernel_serial", dispatcher([], {}))  # nothing compiled, nothing fresh on disk
    assert engine_needs_compiling() is True
    monkeypatch.setattr(engine, "_kernel_serial", dispatcher([], {("sig",): "entry"}))  # cached on disk
    assert engine_needs_compiling() is False
    monkeypatch.setattr(engine, "_kernel_serial", dispatcher(["float64[:]"], {}))  # compiled in this process
    assert engine_needs_compiling() is False
    monkeypatch.setattr(engine, "_kernel_parallel", lambda *a: None)  # NUMBA_DISABLE_JIT: a plain function
    assert engine_needs_compiling(parallel=True) is False


# -- label, performance and charge ------------------------------------------------------------------

def test_label_json_has_the_label_keys(capsys):
    from tractive.studies.label import LABEL_KEYS

    assert main(["label", "--vehicle", "chevrolet_bolt_2017", "--json"]) == 0
    label = json.loads(capsys.readouterr().out)
    for key in LABEL_KEYS:
        assert isinstance(label[key], float), key
    assert main(["label", "--vehicle", "chevrolet_bolt_2017"]) == 0
    assert "MPGe" in capsys.readouterr().out
    assert main(["label", "--vehicle", "chevrolet_bolt_2017", "--charger-efficiency", "1.5"]) == 2
    assert "charger_efficiency" in capsys.readouterr().err


def test_performance_command(tmp_path, capsys):
    assert main(["performance", "--vehicle", "mini_cooper_se_hardtop_2_door_2022", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["acceleration_0_60_mph_s"] < s["acceleration_0_100_kmh_s"]
    assert s["performance"]["driven_axle"] == "front"
    out = tmp_path / "perf"
    assert main(["performance", "--vehicle", "chevrolet_bolt_2017", "--out", str(out)]) == 0
    assert "0-100 km/h" in capsys.readouterr().out
    ts = pd.read_csv(out / "performance_timeseries.csv")
    assert {"time_s", "speed_m_per_s", "limit", "battery_voltage_v"} <= set(ts.columns)
    assert main(["performance", "--vehicle", "chevrolet_bolt_2017", "--out", str(out)]) == 2  # no --force
    assert main(["performance", "--vehicle", "chevrolet_bolt_2017", "--grade-speed", "-3"]) == 2
    assert "--grade-speed" in capsys.readouterr().err


def test_a_gradeability_at_the_end_of_the_search_is_printed_as_a_bound(tmp_path, capsys):
    # all-wheel drive on tyres of mu 2 starts up tan(a) = 2 - Cr (63 deg); the search ends at 60 deg,
    # which was printed as the answer, 173.2 %
    import math

    from tractive.chain.performance import GRADE_SEARCH_LIMIT_DEG
    from tractive.vehicle.presets import load_vehicle

    grippy = load_vehicle("chevrolet_bolt_2017").replace(**{
        "performance.tyre_friction_coefficient": 2.0, "performance.driven_axle": "all",
        "motor.max_torque_n_m": 5000.0})
    path = tmp_path / "grippy.toml"
    grippy.write_toml(path)
    assert main(["performance", "--vehicle", str(path), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["gradeability_standstill_deg"] == pytest.approx(GRADE_SEARCH_LIMIT_DEG)
    assert GRADE_SEARCH_LIMIT_DEG < math.degrees(math.atan(2.0 - 0.02))  # tan(a) = mu - Cr, Cr below 0.02
    assert main(["performance", "--vehicle", str(path)]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if "steepest start" in x)
    assert "at least 173.2 % (60.0 deg), the steepest searched" in line
    assert main(["performance", "--vehicle", "chevrolet_bolt_2017"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if "steepest start" in x)
    assert "at least" not in line and "37.2 % (20.4 deg)" in line


def test_charge_command(tmp_path, capsys):
    out = tmp_path / "charge"
    args = ["charge", "--vehicle", "chevrolet_bolt_2017", "--from", "0.1", "--to", "0.8", "--charger", "dc:150"]
    assert main(args + ["--out", str(out)]) == 0
    assert "energy from the grid" in capsys.readouterr().out
    assert sorted(p.name for p in out.iterdir()) == sorted(["charge.json", "charge_timeseries.csv",
                                                            "charge_ledger.csv", "charge.png"])
    summary = json.loads((out / "charge.json").read_text())
    assert summary["charger"] == "dc:150" and summary["peak_terminal_power_w"] <= 55000.0 + 1e-6  # the Bolt's 55 kW
    assert main(args + ["--out", str(out)]) == 2  # refused without --force
    assert main(args + ["--json"]) == 0
    assert json.loads(capsys.readouterr().out)["ledger"]["energy_balance_residual_j"] == pytest.approx(0.0, abs=1e-3)


@pytest.mark.parametrize("command, name", [
    (["performance"], "performance.json"),
    (["charge", "--from", "0.1", "--to", "0.8", "--charger", "ac:11", "--no-figures"], "charge.json"),
    (["range-temperature", "--temperatures", "22"], "range_temperature.csv"),
])
def test_a_result_file_is_never_written_over_the_vehicle_file_it_was_made_from(command, name, tmp_path, capsys):
    # a vehicle file named as a result file, and --out its folder with --force: the result replaced
    # the vehicle file (simulate and range refuse that; these did not)
    from tractive.vehicle.presets import load_vehicle

    text = load_vehicle("chevrolet_bolt_2017").to_toml()
    vehicle = tmp_path / name
    vehicle.write_text(text, encoding="utf-8")
    assert main([command[0], "--vehicle", str(vehicle), *command[1:], "--out", str(tmp_path), "--force"]) == 2
    err = capsys.readouterr().err
    assert "is one of the run's inputs" in err and err.count("\n") == 1
    assert vehicle.read_text(encoding="utf-8") == text


def test_range_temperature_refuses_an_existing_result_before_its_runs(tmp_path, capsys, monkeypatch):
    import tractive.studies.range_temperature as rt

    (tmp_path / "range_temperature.json").write_text("{}", encoding="utf-8")

    def no_run(*args, **kwargs):
        raise AssertionError("the ranges were run before the output folder was checked")

    monkeypatch.setattr(rt, "range_against_temperature", no_run)
    assert main(["range-temperature", "--vehicle", "chevrolet_bolt_2017", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "already holds range_temperature.json" in err and err.count("\n") == 1
    assert (tmp_path / "range_temperature.json").read_text(encoding="utf-8") == "{}"


@pytest.mark.parametrize("args, fragment", [
    (["--from", "0.9", "--to", "0.1", "--charger", "ac:11"], "must be above --from 0.9"),
    (["--from", "0.1", "--to", "0.8", "--charger", "ac:0"], "> 0 kW"),
    (["--from", "0.1", "--to", "0.8", "--charger", "11"], "ac:KW or dc:KW"),
    (["--from", "0.1", "--to", "1.5", "--charger", "dc:50"], "--to (soc_to) = 1.5"),
    (["--from", "x", "--to", "0.8", "--charger", "dc:50"], "'x' is not a valid float"),
])
def test_bad_charges_are_one_line_errors(args, fragment, capsys):
    assert main(["charge", "--vehicle", "chevrolet_bolt_2017", *args]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1 and "Traceback" not in err


def test_friction_coefficient_of_3_is_refused(tmp_path, capsys):
    from tractive.vehicle.presets import load_vehicle

    text = load_vehicle("chevrolet_bolt_2017").to_toml().replace("tyre_friction_coefficient = 0.8",
                                                                  "tyre_friction_coefficient = 3.0")
    path = tmp_path / "grippy.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["performance", "--vehicle", str(path)]) == 2
    err = capsys.readouterr().err
    assert "performance.tyre_friction_coefficient = 3" in err and "> 0 and <= 2" in err


def test_measured_runs_listed_after_one_option_as_a_shell_pattern_gives_them(tmp_path, monkeypatch, capsys):
    # `--measured trip*.csv`: the shell gives the first file to the option and the rest as arguments
    runs = Path(__file__).resolve().parents[1] / "examples" / "measured"
    monkeypatch.chdir(runs)
    names = ["hwfet.csv", "steady_100kmh.csv", "udds.csv"]
    repeated = [a for n in names for a in ("--measured", n)]
    assert main(["calibrate", *repeated, "--base", "tesla_model_3_rwd_2022", "--out", str(tmp_path / "a.toml"),
                 "--parameters", "a,c", "--json"]) == 0
    one = json.loads(capsys.readouterr().out)
    assert main(["calibrate", "--measured", *names, "--base", "tesla_model_3_rwd_2022", "--out", str(tmp_path / "b.toml"),
                 "--parameters", "a,c", "--json"]) == 0
    other = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in other["runs"]] == [r["name"] for r in one["runs"]] == ["hwfet", "steady_100kmh", "udds"]
    assert (tmp_path / "a.toml").read_text().replace("a.toml", "") == (tmp_path / "b.toml").read_text().replace("b.toml", "")
    assert main(["validate", "--vehicle", str(tmp_path / "b.toml"), "--measured", "us06.csv", "udds.csv", "--json"]) == 0
    assert [r["name"] for r in json.loads(capsys.readouterr().out)["runs"]] == ["us06", "udds"]
    # files without --measured are not taken for runs silently
    assert main(["calibrate", "udds.csv", "--base", "tesla_model_3_rwd_2022", "--out", str(tmp_path / "c.toml")]) == 2
    err = capsys.readouterr().err
    assert "give the measured runs with --measured" in err and err.count("\n") == 1
    assert main(["calibrate", "--base", "tesla_model_3_rwd_2022", "--out", str(tmp_path / "c.toml")]) == 2
    assert "give at least one measured run" in capsys.readouterr().err
    assert not (tmp_path / "c.toml").exists()


def test_on_limit_continue_goes_past_an_empty_pack_and_an_unreachable_speed(tmp_path, capsys):
    import numpy as np

    # 1 Hz, 20 minutes: a gentle start to 200 km/h on the flat (beyond the Bolt's top speed)
    t = np.arange(0.0, 1201.0)
    kmh = np.minimum(200.0, t * 2.0)
    pd.DataFrame({"time_s": t, "speed_kmh": kmh}).to_csv(tmp_path / "fast.csv", index=False)
    args = ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", str(tmp_path / "fast.csv"), "--json"]
    assert main(args) == 3  # the default stops at the limit
    assert "cannot follow the cycle" in capsys.readouterr().err
    assert main([*args, "--on-limit", "continue"]) == 0
    captured = capsys.readouterr()
    s = json.loads(captured.out)
    assert s["trace_miss_s"] > 1000 and s["distance_m"] < s["cycle_distance_m"]
    assert s["battery_out_of_charge_at_s"] is None
    (note,) = [line for line in captured.err.splitlines() if "follow the cycle" in line]
    assert "warning" not in captured.err
    assert note.startswith(f"note: the vehicle could not follow the cycle for {s['trace_miss_s']:g} s")
    # a pack of 2 A h cannot finish it: the run goes on, and the JSON and one line on stderr say where it ran out
    small = [*args, "--on-limit", "continue", "--set", "battery.capacity_ah=2"]
    assert main(small) == 0
    captured = capsys.readouterr()
    s = json.loads(captured.out)
    assert s["duration_s"] == 1200.0 and s["soc_end"] < 0.0
    at, where = s["battery_out_of_charge_at_s"], s["battery_out_of_charge_distance_m"]
    assert 0.0 < at < 1200.0 and 0.0 < where < s["distance_m"]
    warning = captured.err.strip().splitlines()[-1]
    assert warning.startswith(f"warning: the pack is empty (SOC below 0) at t = {at:g} s, after {where / 1e3:.2f} km")
    assert abs(s["energy_balance_residual_relative"]) < 1e-9
    # three hours down a 6 % slope from the top of the SOC window: regen fills it, in the words simulate uses for an error
    t = np.arange(0.0, 3 * 3600.0)
    pd.DataFrame({"time_s": t, "speed_kmh": 54.0, "grade": -0.06}).to_csv(tmp_path / "down.csv", index=False)
    down = ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", str(tmp_path / "down.csv"), "--json"]
    assert main(down) == 3
    assert "the battery is overfull (SOC above 1) at t = " in capsys.readouterr().err
    assert main([*down, "--on-limit", "continue"]) == 0
    captured = capsys.readouterr()
    at = json.loads(captured.out)["battery_out_of_charge_at_s"]
    assert captured.err.strip().splitlines()[-1].startswith(f"warning: the pack is overfull (SOC above 1) at t = {at:g} s")
