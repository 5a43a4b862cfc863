"""Hostile use of the command line and the Python API, by class of failure (docs/robustness.md).

A careful user and an unlucky one: two runs into one folder, a full disk, a killed sweep, links and
devices where files belong, values that pass their bounds but not the physics, inputs that ask for
gigabytes, names too long for the system, outputs that cannot be written. The test functions are
named ``test_<class>_<case>``; ``scripts/hostile_table.py`` runs this module and prints the table
of docs/robustness.md (cases, classes, passed). The classes:

- ``transaction``: output folders shared by two runs, or stopped half-way;
- ``outside``: writing where it should not (through a link, over a device, over an input);
- ``numbers``: numbers from nowhere (range, bounds, SOC, non-finite outputs);
- ``memory``: small inputs that allocate gigabytes, run in subprocesses under an address-space
  limit (``RLIMIT_AS``), where each must be refused before it allocates;
- ``exit``: exit status and messages of the command line, and the Python API's error types.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tractive._checks import MEMORY_BUDGET_BYTES
from tractive.chain.batch import simulate_batch
from tractive.chain.range import estimate_range
from tractive.chain.simulate import simulate
from tractive.cli.main import main
from tractive.cycles import DriveCycle, load_cycle
from tractive.cycles.csv import write_cycle_csv
from tractive.errors import InvalidInputError, TractiveError
from tractive.vehicle.presets import load_vehicle

pytest.importorskip("pyarrow")

SRC = Path(__file__).resolve().parents[1] / "src"
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
BOLT = load_vehicle("chevrolet_bolt_2017")
LEAF = load_vehicle("nissan_leaf_24kwh_2016")
LONG = "x" * 5000
SWEEP = """
vehicle = "chevrolet_bolt_2017"
cycles = ["udds"]
chunk_size = 2
[grid]
"body.mass_kg" = [{masses}]
"""


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(SRC), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def _sweep_spec(tmp_path: Path, masses=(1500, 1600, 1700, 1800), name="spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(SWEEP.format(masses=", ".join(str(m) for m in masses)), encoding="utf-8")
    return path


def _result_files(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir()) if folder.exists() else []


def _enospc_after_half(frame, path, *args, **kwargs):
    """A stand-in for write_timeseries on a disk that fills up half-way through the file."""
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(frame.to_csv(index=False)[:1000])
    raise OSError(errno.ENOSPC, "No space left on device", str(path))


# ============================== transaction: shared folders, interrupted writes ===================

def test_transaction_two_saves_into_one_folder_at_once(tmp_path, monkeypatch):
    import tractive.output.save as save

    a, b = simulate(BOLT, load_cycle("udds")), simulate(LEAF, load_cycle("hwfet"))
    out = tmp_path / "out"
    real = save.write_timeseries
    entered, release = threading.Event(), threading.Event()

    def slow(*args, **kwargs):  # the first save stops half-way, holding what it has written
        if threading.current_thread().name == "first":
            entered.set()
            assert release.wait(30)
        return real(*args, **kwargs)

    monkeypatch.setattr(save, "write_timeseries", slow)
    errors = []
    first = threading.Thread(target=lambda: a.save(out, overwrite=True, figures=False), name="first")
    first.start()
    assert entered.wait(30)
    try:
        with pytest.raises(InvalidInputError, match="in use by another tractive run"):
            b.save(out, overwrite=True, figures=False)
    except BaseException as exc:  # noqa: BLE001 - release the first save before failing
        errors.append(exc)
    release.set()
    first.join(30)
    if errors:
        raise errors[0]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["vehicle"] == BOLT.name and summary["cycle"] == "udds"
    assert len(pd.read_csv(out / "timeseries.csv")) == len(a.timeseries)


def test_transaction_full_disk_leaves_no_half_result(tmp_path, monkeypatch):
    import tractive.output.save as save

    r = simulate(BOLT, load_cycle("udds"))
    out = tmp_path / "new" / "out"
    monkeypatch.setattr(save, "write_timeseries", _enospc_after_half)
    with pytest.raises(InvalidInputError, match="no space left on the device") as info:
        r.save(out, figures=False)
    assert "\n" not in str(info.value)
    assert _result_files(out) == [] and _result_files(out.parent) == []  # no folder, no staging left
    monkeypatch.undo()
    written = r.save(out, figures=False)  # the rerun is not refused
    assert sorted(p.name for p in written) == _result_files(out)


def test_transaction_full_disk_keeps_the_old_result_and_the_users_files(tmp_path, monkeypatch):
    import tractive.output.save as save

    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    simulate(LEAF, load_cycle("hwfet")).save(out, figures=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    monkeypatch.setattr(save, "write_timeseries", _enospc_after_half)
    with pytest.raises(InvalidInputError, match="no space left"):
        simulate(BOLT, load_cycle("udds")).save(out, overwrite=True, figures=False)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


@pytest.mark.parametrize("where", ["ctrl-c", "figures"])
def test_transaction_ctrl_c_or_a_failing_figure_leaves_nothing(tmp_path, monkeypatch, where):
    import tractive.output.results as results
    import tractive.output.save as save

    r = simulate(BOLT, load_cycle("udds"))
    out = tmp_path / "out"
    if where == "ctrl-c":
        def interrupted(*args, **kwargs):
            raise KeyboardInterrupt

        monkeypatch.setattr(save, "write_timeseries", interrupted)
        with pytest.raises(KeyboardInterrupt):
            r.save(out)
    else:
        monkeypatch.setattr(results.Result, "plot", lambda self, out_dir, **kw: 1 / 0)
        with pytest.raises(ZeroDivisionError):
            r.save(out)
    assert _result_files(out) == [] and _result_files(tmp_path) == []


def test_transaction_range_out_is_both_files_or_neither(tmp_path, monkeypatch, capsys):
    import tractive._files as files

    real = files.atomic_write

    def full(path, write, **kwargs):
        if Path(path).name == "soc_trace.csv":
            raise files.os_error(OSError(errno.ENOSPC, "No space left on device"), "write", path)
        return real(path, write, **kwargs)

    monkeypatch.setattr(files, "atomic_write", full)
    out = tmp_path / "range"
    assert main(["range", "--vehicle", "chevrolet_bolt_2017", "--cycle", "hwfet", "--out", str(out)]) == 2
    assert "no space left" in capsys.readouterr().err
    assert _result_files(out) == []


def test_transaction_write_cycle_csv_without_overwrite_is_atomic(tmp_path, monkeypatch):
    path = tmp_path / "c.csv"
    real = pd.DataFrame.to_csv

    def half(self, fh=None, *args, **kwargs):
        fh.write("time_s,speed_m_per_s\n0,0\n1,")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_csv", half)
    with pytest.raises(InvalidInputError, match="no space left"):
        write_cycle_csv(load_cycle("udds"), path)
    monkeypatch.setattr(pd.DataFrame, "to_csv", real)
    assert _result_files(tmp_path) == []


def test_transaction_a_killed_save_leaves_no_staging_folder_behind(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    stale = out / ".tractive-staging-abc123"  # what a SIGKILL during a save into an existing folder leaves
    stale.mkdir()
    (stale / "summary.json").write_text("{}")
    simulate(BOLT, load_cycle("udds")).save(out, figures=False)
    assert not stale.exists()


def _sweep_spec_obj(tmp_path, masses, name):
    from tractive.studies.sweep.run import read_sweep_spec

    return read_sweep_spec(_sweep_spec(tmp_path, masses, name))


def test_transaction_two_sweeps_racing_in_one_folder(tmp_path, monkeypatch):
    import tractive.studies.sweep.run as run

    a = _sweep_spec_obj(tmp_path, (1500, 1600, 1700, 1800), "a.toml")
    b = _sweep_spec_obj(tmp_path, (1900, 2000, 2100, 2200), "b.toml")
    reference = run.run_sweep(a, tmp_path / "reference", progress=False, workers=1)
    out = tmp_path / "out"
    real = run._compute_chunk
    entered, release = threading.Event(), threading.Event()

    def slow(*args):
        if threading.current_thread().name == "first":
            entered.set()
            assert release.wait(30)
        return real(*args)

    monkeypatch.setattr(run, "_compute_chunk", slow)
    first = threading.Thread(target=lambda: run.run_sweep(a, out, progress=False, workers=1, overwrite=True),
                             name="first")
    first.start()
    assert entered.wait(30)
    errors = []
    try:
        with pytest.raises(InvalidInputError, match="in use by another sweep"):
            run.run_sweep(b, out, progress=False, workers=1, overwrite=True)
        with pytest.raises(InvalidInputError, match="in use by another sweep"):
            run.read_sweep_table(out)  # nor read while it is written
    except BaseException as exc:  # noqa: BLE001 - release the first sweep before failing
        errors.append(exc)
    release.set()
    first.join(60)
    if errors:
        raise errors[0]
    pd.testing.assert_frame_equal(run.read_sweep_table(out), reference)


def test_transaction_a_part_of_another_sweep_is_refused_and_redone(tmp_path):
    import tractive.studies.sweep.run as run

    a = _sweep_spec_obj(tmp_path, (1500, 1600, 1700, 1800), "a.toml")
    b = _sweep_spec_obj(tmp_path, (1900, 2000, 2100, 2200), "b.toml")
    ta = run.run_sweep(a, tmp_path / "a", progress=False, workers=1)
    run.run_sweep(b, tmp_path / "b", progress=False, workers=1)
    victim = tmp_path / "a" / "part-00001.parquet"
    victim.write_bytes((tmp_path / "b" / "part-00001.parquet").read_bytes())  # the same row count
    with pytest.raises(InvalidInputError, match="part-00001.parquet belongs to another sweep"):
        run.read_sweep_table(tmp_path / "a")
    pd.testing.assert_frame_equal(run.run_sweep(a, tmp_path / "a", progress=False, workers=1), ta)  # resumed


def _children(pid: int) -> list[int]:
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                out.append(int(entry))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_transaction_sigkill_of_a_sweep_ends_its_workers(tmp_path):
    spec = tmp_path / "long.toml"
    spec.write_text('vehicle = "chevrolet_bolt_2017"\ncycles = ["udds", "hwfet"]\nchunk_size = 500\n[grid]\n'
                    '"body.mass_kg" = { start = 1000, stop = 2500, num = 30000 }\n', encoding="utf-8")
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "tractive", "sweep", str(spec), "--out", str(out), "--workers", "2",
                             "--quiet"], env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers = []
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not list(out.glob("part-*.parquet")):  # the workers compute
            assert proc.poll() is None, "the sweep ended before it could be killed"
            time.sleep(0.1)
        workers = _children(proc.pid)
        assert len(workers) >= 2
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(_alive(w) for w in workers):
            time.sleep(0.1)
        assert not [w for w in workers if _alive(w)], "worker processes outlived the killed sweep"
    finally:
        if proc.poll() is None:
            proc.kill()
        for w in workers:  # on a failure, do not leave them running
            if _alive(w):
                os.kill(w, signal.SIGKILL)


# ============================== outside: links, devices, inputs ===================================

def test_outside_sweep_force_does_not_delete_through_a_linked_report_folder(tmp_path):
    spec = _sweep_spec(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    mine = tmp_path / "mine"
    mine.mkdir()
    for name in ("grid_results.csv", "grid_plot.png", "mc_notes.csv"):
        (mine / name).write_text("precious")
    from tractive.studies.sweep.report import REPORT_DIR

    (out / REPORT_DIR).symlink_to(mine, target_is_directory=True)
    other = _sweep_spec(tmp_path, (1900, 2000), "other.toml")
    assert main(["sweep", str(other), "--out", str(out), "--force", "--quiet"]) == 2
    assert sorted(p.name for p in mine.iterdir()) == ["grid_plot.png", "grid_results.csv", "mc_notes.csv"]
    assert (out / REPORT_DIR).is_symlink()


def test_outside_the_report_is_not_written_through_a_linked_report_folder(tmp_path):
    from tractive.studies.sweep.report import REPORT_DIR

    spec = _sweep_spec(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "grid_body_mass_kg.csv").write_text("precious")
    (out / REPORT_DIR).symlink_to(mine, target_is_directory=True)
    assert main(["sweep-report", str(out), "--force", "--no-figures"]) == 2
    assert main(["sweep", str(spec), "--out", str(out), "--report", "--force", "--quiet"]) == 2
    assert [p.name for p in mine.iterdir()] == ["grid_body_mass_kg.csv"]
    assert (mine / "grid_body_mass_kg.csv").read_text() == "precious"


def test_outside_force_does_not_replace_a_device_or_pipe_given_as_out(tmp_path, capsys):
    fifo = tmp_path / "fitted.toml"
    os.mkfifo(fifo)
    measured = EXAMPLES / "measured" / "udds.csv"
    assert main(["calibrate", "--measured", str(measured), "--base", "chevrolet_bolt_2017", "--out", str(fifo),
                 "--force"]) == 2
    assert "is a named pipe, not a regular file" in capsys.readouterr().err
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


@pytest.fixture
def no_hang():
    """Fail (rather than wait for ever) when a test blocks, e.g. on opening a named pipe."""
    def fail(signum, frame):
        raise TimeoutError("blocked for 20 s")

    previous = signal.signal(signal.SIGALRM, fail)
    signal.alarm(20)
    yield
    signal.alarm(0)
    signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("kind", ["named pipe", "device"])
def test_outside_inputs_that_are_pipes_or_devices_are_refused_without_reading(tmp_path, capsys, no_hang, kind):
    def special(name):
        if kind == "device":  # a link to one, with the suffix the command expects
            (tmp_path / name).symlink_to("/dev/null")
        else:
            os.mkfifo(tmp_path / name)  # reading one would wait for a writer
        return str(tmp_path / name)

    bolt = ["--vehicle", "chevrolet_bolt_2017"]
    cases = [
        (["simulate", *bolt, "--cycle", special("trip.csv")], "cycle file"),
        (["simulate", "--vehicle", special("car.toml"), "--cycle", "udds"], "vehicle file"),
        (["validate", *bolt, "--measured", special("run.csv")], "measured file"),
        (["scenario", special("case.toml")], "scenario file"),
        (["sweep-design", special("spec.toml")], "sweep spec"),
    ]
    if kind == "device":  # and the device itself, without a suffix
        cases += [(["simulate", *bolt, "--cycle", "/dev/null"], "cycle file"),
                  (["simulate", "--vehicle", "/dev/null", "--cycle", "udds"], "vehicle file")]
    for argv, what in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert what in err and f"is a {kind}, not a regular file" in err and err.count("\n") == 1, err


def test_outside_force_does_not_replace_a_link_in_the_output_folder(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    elsewhere = tmp_path / "elsewhere.csv"
    elsewhere.write_text("mine")
    (out / "timeseries.csv").symlink_to(elsewhere)
    argv = ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", str(out), "--force",
            "--no-figures"]
    assert main(argv) == 2
    assert "timeseries.csv is a symbolic link" in capsys.readouterr().err
    assert (out / "timeseries.csv").is_symlink() and elsewhere.read_text() == "mine"
    assert _result_files(out) == ["timeseries.csv"]


def test_outside_calibrate_refuses_an_out_that_is_one_of_its_measured_files(tmp_path, capsys):
    measured = tmp_path / "run.csv"
    measured.write_bytes((EXAMPLES / "measured" / "udds.csv").read_bytes())
    before = measured.read_bytes()
    assert main(["calibrate", "--measured", str(measured), "--base", "chevrolet_bolt_2017", "--out",
                 str(tmp_path / "." / "run.csv"), "--force"]) == 2
    assert "is one of the run's inputs" in capsys.readouterr().err
    assert measured.read_bytes() == before


def test_outside_simulate_refuses_to_write_over_its_cycle_file(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    cycle = out / "timeseries.csv"
    write_cycle_csv(load_cycle("udds"), cycle)
    before = cycle.read_bytes()
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", str(cycle), "--out", str(out), "--force",
                 "--no-figures"]) == 2
    assert "is one of the run's inputs" in capsys.readouterr().err
    assert cycle.read_bytes() == before


def test_outside_a_linked_part_file_is_refused_not_removed(tmp_path):
    spec = _sweep_spec(tmp_path)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--quiet"]) == 0
    mine = tmp_path / "mine.parquet"
    mine.write_bytes((out / "part-00000.parquet").read_bytes())
    (out / "part-00000.parquet").unlink()
    (out / "part-00000.parquet").symlink_to(mine)
    assert main(["sweep", str(_sweep_spec(tmp_path, (1900, 2000), "o.toml")), "--out", str(out), "--force",
                 "--quiet"]) == 2
    assert (out / "part-00000.parquet").is_symlink() and mine.exists()


# ============================== numbers from nowhere ===============================================

def test_numbers_range_over_the_distance_driven():
    heavy = BOLT.replace(**{"body.mass_kg": 1e5})  # misses the trace: drives 1.2 km of the 12 km
    sim = simulate(heavy, load_cycle("udds"), on_limit="continue").summary
    s = estimate_range(heavy, load_cycle("udds"), on_limit="continue").summary
    assert s["single_cycle_consumption_wh_per_km"] == pytest.approx(sim["consumption_wh_per_km"], rel=1e-12)
    assert s["single_cycle_distance_m"] == pytest.approx(sim["distance_m"], rel=1e-12)
    # the shortcut and the simulation now agree as they do on a car that follows the trace
    assert s["shortcut_range_km"] == pytest.approx(s["range_km"], rel=0.05)


@pytest.mark.parametrize("case", ["cannot move", "standstill", "string"])
def test_numbers_range_refuses_what_has_no_range(case):
    if case == "cannot move":
        vehicle, cycle, message = BOLT.replace(**{"motor.max_torque_n_m": 1e-3}), load_cycle("udds"), "does not move"
    elif case == "standstill":
        vehicle, cycle, message = BOLT, DriveCycle("parked", np.arange(0.0, 5.0), np.zeros(5)), "covers no distance"
    else:
        vehicle, cycle, message = "chevrolet_bolt_2017", load_cycle("udds"), "must be a tractive Vehicle"
    with pytest.raises(InvalidInputError, match=message):
        estimate_range(vehicle, cycle, on_limit="continue")


@pytest.mark.parametrize("key, value", [("battery.ocv_v", [1e200] * 4), ("body.wheel_radius_m", 1e-300),
                                        ("battery.resistance_ohm", [1e200] * 4), ("body.extra_force_n", 1e300),
                                        ("battery.max_discharge_power_w", 1e300)])
def test_numbers_values_that_break_the_physics_are_refused(key, value):
    section, _, name = key.partition(".")
    data = BOLT.to_dict()
    if name in ("ocv_v", "resistance_ohm"):
        data["battery"] = {k: v for k, v in data["battery"].items()
                           if k not in ("emf_v", "internal_resistance_ohm", "ocv_soc", "ocv_v", "resistance_soc",
                                        "resistance_ohm")}
        data["battery"].update(ocv_soc=[0.0, 0.3, 0.6, 1.0], ocv_v=[350.0, 370.0, 385.0, 400.0],
                               resistance_soc=[0.0, 0.3, 0.6, 1.0], resistance_ohm=[0.1] * 4)
    data[section][name] = value
    from tractive.vehicle.params import vehicle_from_dict

    with pytest.raises(InvalidInputError, match=name):
        vehicle_from_dict(data)


@pytest.mark.parametrize("edit", ["mass_kg = 1625.0/mass_kg = 1e308", "emf_v = 200.0/emf_v = 1e308"])
def test_numbers_no_nan_or_infinity_is_written_or_printed(tmp_path, capsys, edit):
    old, new = edit.split("/")
    preset = SRC / "tractive" / "data" / "vehicles" / "mercedes_c_class_paper.toml"
    text = preset.read_text()
    assert old in text
    (tmp_path / "car.toml").write_text(text.replace(old, new))
    scenario = tmp_path / "s.toml"
    scenario.write_text((EXAMPLES / "paper_scenario.toml").read_text()
                        .replace('vehicle = "mercedes_c_class_paper"', 'vehicle = "car.toml"'))
    out = tmp_path / "out"
    status = main(["scenario", str(scenario), "--out", str(out), "--no-figures", "--json"])
    captured = capsys.readouterr()
    assert status in (2, 3)
    assert "NaN" not in captured.out and "Infinity" not in captured.out
    assert _result_files(out) == []
    assert len(captured.err.strip().splitlines()) == 1 and "Warning" not in captured.err


@pytest.mark.parametrize("stop", [2.0, -0.5, float("nan"), 0.99, 0.01, "0.5"])
def test_numbers_stop_at_soc_is_checked(stop):
    with pytest.raises(InvalidInputError, match="stop_at_soc"):
        simulate(BOLT, load_cycle("udds"), stop_at_soc=stop)


def test_numbers_a_start_soc_below_the_window_is_refused(capsys):
    with pytest.raises(InvalidInputError, match="below the battery's usable window"):
        simulate(BOLT, load_cycle("udds"), initial_soc=0.01)
    assert main(["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--initial-soc", "0.01"]) == 2


def test_numbers_a_non_finite_summary_is_not_written(tmp_path):
    import dataclasses

    r = simulate(BOLT, load_cycle("udds"))
    bad = dataclasses.replace(r, summary={**r.summary, "consumption_wh_per_km": float("nan")})
    with pytest.raises(InvalidInputError, match="non-finite number \\(nan\\) at summary.consumption_wh_per_km"):
        bad.save(tmp_path / "out", figures=False)
    assert _result_files(tmp_path) == []
    ts = r.timeseries.copy()
    ts.loc[5, "battery_power_w"] = np.inf
    with pytest.raises(InvalidInputError, match="battery_power_w is not finite at row 5"):
        dataclasses.replace(r, timeseries=ts).save(tmp_path / "out2", figures=False)


# ============================== memory: under an address-space limit ==============================

# the interpreter with numpy, numba, pandas and the CLI loaded takes about 2 GiB of address space
# (thread stacks, the compiler); on top of that the budget and a margin
_LIMIT = 2 * 2**30 + MEMORY_BUDGET_BYTES + 2**29


def _limited(code: str) -> list:
    """A Python command running ``code`` under the limit; at exit it prints its peak resident size."""
    head = (f"import atexit, resource\nresource.setrlimit(resource.RLIMIT_AS, ({_LIMIT}, {_LIMIT}))\n"
            "atexit.register(lambda: print('MAXRSS', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss))\n")
    return [sys.executable, "-c", head + code]


def _cli(*argv) -> str:
    return f"import sys\nfrom tractive.cli.main import main\nsys.exit(main({list(argv)!r}))\n"


def _memory_cases(tmp: Path) -> dict:
    measured = (EXAMPLES / "measured" / "udds.csv").read_text().splitlines()
    head = measured[0].split(",")
    t = head.index("time_s")
    rows = [r.split(",") for r in measured[1:]]
    for r in rows:
        r[t] = repr(float(r[t]) * 1e6)
    (tmp / "slow.csv").write_text("\n".join([measured[0], *(",".join(r) for r in rows)]) + "\n")
    # a creep at 0.3 m/s for 2000 s, logged at 10 Hz, by a car without auxiliary load: a pack lasts
    # about 2,000 of them (tens of millions of samples)
    t = np.round(np.arange(0.0, 2000.05, 0.1), 1)
    creep = DriveCycle("creep", t, np.r_[0.0, np.full(t.size - 2, 0.3), 0.0])
    write_cycle_csv(creep, tmp / "creep.csv", overwrite=True)
    BOLT.replace(**{"auxiliary.power_w": 0.0}).write_toml(tmp / "no_aux.toml", overwrite=True)
    from tractive.studies.sweep.run import MAX_VARIANTS

    (tmp / "max.toml").write_text('vehicle = "chevrolet_bolt_2017"\ncycles = ["udds"]\n[grid]\n'
                                  f'"body.mass_kg" = {{ start = 1000, stop = 2500, num = {MAX_VARIANTS} }}\n')
    (tmp / "axes.toml").write_text('vehicle = "chevrolet_bolt_2017"\ncycles = ["udds"]\n[grid]\n'
                                   '"body.mass_kg" = { start = 1000, stop = 2500, num = 40000000 }\n'
                                   '"auxiliary.power_w" = { start = 0, stop = 900, num = 40000000 }\n')
    (tmp / "mc.toml").write_text('vehicle = "chevrolet_bolt_2017"\ncycles = ["udds", "hwfet", "us06"]\n'
                                 f'chunk_size = {MAX_VARIANTS}\n[monte_carlo]\nsamples = {MAX_VARIANTS}\n'
                                 'method = "random"\n[monte_carlo.parameters]\n'
                                 '"body.mass_kg" = { distribution = "uniform", low = 1000, high = 2000 }\n')
    udds = str(EXAMPLES / "measured" / "udds.csv")
    small, budget = 2**30, MEMORY_BUDGET_BYTES  # peak resident size allowed: a refusal allocates next to nothing
    api = ("from tractive.cycles import load_cycle\nfrom tractive.errors import InvalidInputError\n"
           "from tractive.vehicle.presets import load_vehicle\nfrom tractive.chain.simulate import simulate\n"
           "try:\n    {}\nexcept InvalidInputError as e:\n    print(e)\n")
    return {  # name: (code, exit status, text in the output, largest peak resident size [bytes])
        # the documented maximum of variants is read and checked within the budget (no n x 51 matrix)
        "grid at the maximum of variants": (
            "from tractive.studies.sweep.run import read_sweep_spec\n"
            f"spec = read_sweep_spec({str(tmp / 'max.toml')!r})\nprint('read', spec.n_variants)\n", 0, "read", budget),
        "two grid axes over the limit": (_cli("sweep-design", str(tmp / "axes.toml")), 2, "sweep holds at most", small),
        "the maximum of variants x 3 cycles in one chunk": (
            _cli("sweep", str(tmp / "mc.toml"), "--out", str(tmp / "mc"), "--quiet"), 2, "memory budget", budget),
        "measured-run window of 1e-6 s": (
            _cli("calibrate", "--measured", udds, "--base", "chevrolet_bolt_2017", "--out", str(tmp / "f.toml"),
                 "--window", "1e-6"), 2, "memory budget", small),
        "measured-run sample times x 1e6": (
            _cli("validate", "--vehicle", "chevrolet_bolt_2017", "--measured", str(tmp / "slow.csv")), 2,
            "memory budget", small),
        "paper --time-step at the minimum": (_cli("paper", "--time-step", "2e-6"), 2, "memory budget", small),
        "range on thousands of repetitions of a long creep": (
            _cli("range", "--vehicle", str(tmp / "no_aux.toml"), "--cycle", str(tmp / "creep.csv")), 2,
            "memory budget", small),
        "a cycle resampled to 1e-300 s": (api.format("load_cycle('udds').resample(1e-300)"), 0, "memory budget", small),
        "a cycle repeated a million times": (api.format("load_cycle('udds').repeat(10**6)"), 0, "memory budget", small),
        "a cycle resampled to 0.1 ms, then simulated": (
            api.format("simulate(load_vehicle('chevrolet_bolt_2017'), load_cycle('udds').resample(1e-4))"), 0,
            "memory budget", budget),
    }


@pytest.fixture(scope="module")
def memory_runs(tmp_path_factory):
    """Every memory case at once, each in its own interpreter under the address-space limit."""
    tmp = tmp_path_factory.mktemp("memory")
    procs = {name: (subprocess.Popen(_limited(code), env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, cwd=tmp), case)
             for name, (code, *case) in _memory_cases(tmp).items()}
    results = {}
    for name, (proc, case) in procs.items():
        try:
            out, err = proc.communicate(timeout=300)
        except subprocess.TimeoutExpired:  # it did not refuse: it is computing
            proc.kill()
            out, err = proc.communicate()
            err += "\n(timed out after 300 s)"
        results[name] = (proc.returncode, out, err, *case)
    return results


MEMORY_CASES = ["grid at the maximum of variants", "two grid axes over the limit",
                "the maximum of variants x 3 cycles in one chunk", "measured-run window of 1e-6 s",
                "measured-run sample times x 1e6", "paper --time-step at the minimum",
                "range on thousands of repetitions of a long creep", "a cycle resampled to 1e-300 s",
                "a cycle repeated a million times",
                "a cycle resampled to 0.1 ms, then simulated"]


@pytest.mark.parametrize("case", MEMORY_CASES)
def test_memory_sizes_are_checked_before_allocation(memory_runs, case):
    code, out, err, status, text, most = memory_runs[case]
    assert "MemoryError" not in err and "Traceback" not in err, err[-2000:]
    assert code == status, (out[-500:], err[-2000:])
    assert text in out + err
    assert len(err.strip().splitlines()) <= 1
    peak = int(out.rsplit("MAXRSS", 1)[1]) * 1024
    assert peak < most, f"peak resident size {peak / 2**20:.0f} MiB"


# ============================== exit status and messages ==========================================

@pytest.mark.parametrize("argv", [
    ["simulate", "--vehicle", LONG, "--cycle", "udds"],
    ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", LONG],
    ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", LONG + ".csv"],
    ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", LONG],
    ["simulate", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", "/".join(["y" * 200] * 30)],
    ["range", "--vehicle", "chevrolet_bolt_2017", "--cycle", "udds", "--out", LONG],
    ["calibrate", "--measured", LONG, "--base", "chevrolet_bolt_2017", "--out", "fitted.toml"],
    ["validate", "--vehicle", "chevrolet_bolt_2017", "--measured", LONG],
    ["sweep", LONG, "--out", "o"],
    ["scenario", LONG],
])
def test_exit_names_and_paths_too_long_are_one_short_line(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1 and len(err) < 1100
    assert "internal error" not in err


@pytest.mark.parametrize("out", ["file/sweep", "/proc/tractive-sweep"])
def test_exit_an_unwritable_sweep_folder_is_status_2(tmp_path, capsys, out, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("x")
    assert main(["sweep", str(_sweep_spec(tmp_path)), "--out", out, "--quiet"]) == 2
    assert capsys.readouterr().err.startswith("error: cannot create sweep folder")


@pytest.mark.parametrize("address", ["tcp://", "foo", "tcp://host:notaport", "tcp://host:99999", "bogus://host:1",
                                     "tls://127.0.0.1:1"])
def test_exit_a_malformed_scheduler_is_status_2(tmp_path, capsys, address):
    assert main(["sweep", str(_sweep_spec(tmp_path)), "--out", str(tmp_path / "o"), "--scheduler", address,
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and len(err.strip().splitlines()) == 1


def _run(args, **kwargs):
    return subprocess.run([sys.executable, "-m", "tractive", *args], env=_env(), capture_output=True, text=True,
                          timeout=120, **kwargs)


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("args", [["--help"], ["--version"], ["cycles"], ["vehicle-schema"]])
def test_exit_output_to_a_full_device(args):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "tractive", *args], env=_env(), stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == ["error: cannot write the output: no space left on device"]


@pytest.mark.parametrize("args", [["--help"], ["vehicle-schema"], ["cycles", "--json"]])
def test_exit_a_reader_that_closes_early_is_no_error(args):
    proc = subprocess.Popen([sys.executable, "-m", "tractive", *args], env=_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()  # before anything is written, as `| head -c 0` does
    with proc.stderr:
        err = proc.stderr.read().decode()
    assert proc.wait(60) == 0 and err == ""


def test_exit_tractive_alone_prints_a_short_usage():
    proc = _run([])
    assert proc.returncode == 2 and proc.stdout == ""
    assert 1 <= len(proc.stderr.strip().splitlines()) <= 3 and "tractive --help" in proc.stderr


def test_exit_runtime_warnings_never_reach_stderr():
    # a number that overflows inside a run (here made to happen in simulate) is one line, exit 3
    code = ("import sys, warnings\nimport tractive.chain.simulate as s\nreal = s.simulate\n"
            "def simulate(*args, **kwargs):\n"
            "    warnings.warn('overflow encountered in multiply', RuntimeWarning)\n"
            "    return real(*args, **kwargs)\n"
            "s.simulate = simulate\nfrom tractive.cli.main import main\n"
            "sys.exit(main(['simulate', '--vehicle', 'chevrolet_bolt_2017', '--cycle', 'udds']))\n")
    proc = subprocess.run([sys.executable, "-c", code], env=_env(), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3 and proc.stdout == ""
    assert "Warning" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert "overflow encountered in multiply" in proc.stderr


@pytest.mark.parametrize("call, error", [
    (lambda: estimate_range("chevrolet_bolt_2017", load_cycle("udds")), "must be a tractive Vehicle"),
    (lambda: simulate_batch("chevrolet_bolt_2017", load_cycle("udds")), "Vehicle"),
    (lambda: simulate_batch(BOLT, load_cycle("udds"), {"body.mass_kg": []}), "empty batch"),
    (lambda: simulate_batch(BOLT, load_cycle("udds"), [1, 2]), "variations must be a mapping"),
    (lambda: load_cycle("udds").resample(1e-300), "memory budget"),
    (lambda: simulate(BOLT, load_cycle("udds"), stop_at_soc="x"), "stop_at_soc"),
    (lambda: simulate_batch(BOLT, load_cycle("udds"), series_for=["a"]), "series_for must be variant numbers"),
    (lambda: write_cycle_csv(load_cycle("udds"), Path("/tmp") / LONG), "too long"),
])
def test_exit_the_python_api_raises_tractive_errors(call, error):
    with pytest.raises(TractiveError, match=error):
        call()


def test_exit_tls_options_need_a_scheduler(tmp_path, capsys):
    ca = tmp_path / "ca.pem"
    ca.write_text("-----BEGIN CERTIFICATE-----\n")
    assert main(["sweep", str(_sweep_spec(tmp_path)), "--out", str(tmp_path / "o"), "--tls-ca-file", str(ca),
                 "--quiet"]) == 2
    assert "give --scheduler tls://" in capsys.readouterr().err
