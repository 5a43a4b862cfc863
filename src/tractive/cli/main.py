"""The ``tractive`` command line: thin over the Python API, no physics here.

Exit status: 0 success (also when the reader of the output closes it early, as ``| head`` does);
2 invalid input (a bad option, file, parameter or unknown name, a name or path too long, an output
that cannot be written, standard output included); 3 infeasible demand (the hardware cannot do
what is asked); 1 an internal error. Errors print one line on stderr, with over-long words (paths)
cut in the middle; ``--debug`` shows the traceback as well. A RuntimeWarning (a number that
overflowed or became NaN somewhere) is an error with status 3, never a line of warning text.
"""

from __future__ import annotations

import errno
import json
import os
import re
import sys
import traceback
import warnings

import click

from tractive import __version__
from tractive.errors import InfeasibleDemandError, InvalidInputError, TractiveError
from tractive.output.text import format_rows

__all__ = ["main", "cli"]

EXIT_OK = 0
EXIT_INTERNAL_ERROR = 1
EXIT_INVALID_INPUT = InvalidInputError.exit_code

#: What ``tractive`` alone prints (on stderr, exit status 2).
SHORT_USAGE = ("usage: tractive COMMAND [OPTIONS]   (simulate, range, sweep, calibrate, validate, paper, ...)\n"
               "       tractive --help for the commands, tractive COMMAND --help for one of them")
# errors of writing to standard output that are the output's, not the program's
_OUTPUT_ERRORS = (errno.ENOSPC, errno.EIO, errno.EFBIG, errno.EDQUOT, errno.EBADF, errno.EINVAL)
_LONG_WORD = re.compile(r"\S{121,}")


def _shorten(message: str, limit: int = 1000) -> str:
    """A message on one line with words over 120 characters (paths, names) cut in the middle."""
    text = " ".join(_LONG_WORD.sub(lambda m: f"{m[0][:58]}...{m[0][-58:]}", str(message)).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _echo_error(text: str) -> None:
    """One line on stderr; a closed or full stderr is not a reason for a traceback."""
    try:
        click.echo(_shorten(text), err=True)
    except OSError:
        pass


def _silence_stdout() -> None:
    """Point standard output at the null device, so that Python's flush at exit cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


def _os_error_status(exc: OSError) -> int | None:
    """The exit status and message of an OSError that is the user's or the output's doing, else None."""
    if isinstance(exc, BrokenPipeError) or exc.errno == errno.EPIPE:  # the reader closed early (`| head`)
        _silence_stdout()
        return EXIT_OK
    if exc.errno == errno.ENAMETOOLONG:
        from tractive._files import describe_path

        where = f": {describe_path(exc.filename)}" if exc.filename else ""
        _echo_error(f"error: a file name or path is too long{where} (the system allows 255 bytes a name, "
                    "4096 a path)")
        return EXIT_INVALID_INPUT
    if exc.errno in _OUTPUT_ERRORS and exc.filename is None:
        _silence_stdout()
        _echo_error(f"error: cannot write the output: {os.strerror(exc.errno).lower()}")
        return EXIT_INVALID_INPUT
    return None


class _Group(click.Group):
    """Click group that turns tractive's errors into one line on stderr and an exit status."""

    def invoke(self, ctx):
        debug = bool(ctx.params.get("debug"))
        try:
            return super().invoke(ctx)
        except TractiveError as exc:
            if debug:
                traceback.print_exc()
            _echo_error(f"error: {exc}")
            ctx.exit(exc.exit_code)
        except (click.exceptions.Exit, click.exceptions.Abort, click.ClickException):
            raise
        except RuntimeWarning as exc:  # raised as an error (see main): a number overflowed or became NaN
            if debug:
                traceback.print_exc()
            _echo_error(f"error: a computation went out of the range of numbers ({exc}): the inputs are beyond "
                        "what the model can represent; check the magnitudes of the parameters")
            ctx.exit(InfeasibleDemandError.exit_code)
        except OSError as exc:
            status = _os_error_status(exc)
            if status is None:
                self._internal(exc, debug)
            if debug and status != EXIT_OK:
                traceback.print_exc()
            ctx.exit(status)
        except Exception as exc:  # noqa: BLE001 - the last line of defence of the command line
            self._internal(exc, debug)

    @staticmethod
    def _internal(exc: BaseException, debug: bool) -> None:
        if debug:
            traceback.print_exc()
        hint = "" if debug else " (run with --debug for the traceback)"
        _echo_error(f"internal error: {type(exc).__name__}: {exc}{hint}")
        click.get_current_context().exit(EXIT_INTERNAL_ERROR)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="tractive")
@click.option("--debug", is_flag=True, help="Show the traceback of an error.")
def cli(debug: bool) -> None:
    """tractive: electric-vehicle drivetrain energy simulation."""


def _dumps(data) -> str:
    """``data`` as indented JSON for stdout; a NaN or infinity is refused (as in the files)."""
    from tractive._files import jsonable

    return json.dumps(jsonable(data), indent=2, allow_nan=False)


def _notice_compile(parallel: bool = False) -> None:
    """One line on stderr when the next run compiles the engine (an empty or stale numba cache)."""
    from tractive.chain.simulate import COMPILE_NOTICE, engine_needs_compiling

    if engine_needs_compiling(parallel):
        click.echo(COMPILE_NOTICE, err=True)


def _check_html(html, force: bool, inputs=(), out=None) -> None:
    """Refuse ``--html`` before the run (not after its results are written): an existing file
    without ``--force``, an input of the run, or a file of ``--out``'s result."""
    if html is not None:
        from tractive._files import check_report_file

        check_report_file(html, overwrite=force, inputs=[i for i in inputs if i is not None], out_dirs=[out])


def _write_html(make, path, force: bool) -> None:
    """Write an HTML report through ``make(path, overwrite)`` and say where."""
    make(path, force)
    click.echo(f"wrote report {path}")


_HTML_HELP = ("Also write an interactive report (one self-contained HTML file, opens offline; needs the 'report' "
              "extra: plotly) to this file.")
_SET_HELP = ("Change one vehicle parameter, SECTION.KEY=VALUE (VALUE in TOML: 1800, 0.3, \"text\", [1, 2]); "
             "repeatable; checked as in a vehicle file.")


def _set_option(f):
    return click.option("--set", "settings", multiple=True, metavar="SECTION.KEY=VALUE", help=_SET_HELP)(f)


def apply_settings(vehicle, settings):
    """``vehicle`` with the ``--set SECTION.KEY=VALUE`` changes applied (values parsed as TOML)."""
    import tomllib

    changes = {}
    for item in settings or ():
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InvalidInputError(f"--set {item!r}: give SECTION.KEY=VALUE, e.g. --set body.mass_kg=1800")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except ValueError:
            if text.strip().startswith(("[", "{", '"', "'")) or not text.strip():
                raise InvalidInputError(f"--set {key}: {text.strip()!r} is not a TOML value") from None
            value = text.strip()  # a bare word: a string (as name=My car)
        if key in changes and changes[key] != value:
            raise InvalidInputError(f"--set {key} is given twice ({changes[key]!r} and {value!r}); give it once")
        if isinstance(value, dict) and "." not in key and getattr(vehicle, key, None) is not None:
            raise InvalidInputError(f"--set {key}={{...}} would replace the vehicle's whole [{key}] table, its other keys "
                                    f"taking their defaults; set keys one by one (--set {key}.KEY=VALUE)")
        changes[key] = value
    if not changes:
        return vehicle
    try:
        return vehicle.replace(**changes)
    except InvalidInputError as exc:
        raise InvalidInputError(f"--set: {exc}") from None


def _format_summary(result) -> str:
    s = result.summary
    kwh = 3.6e6
    rows = [
        ("scenario", s["scenario"], ""),
        ("duration", f"{s['duration_s']:.1f}", "s"),
        ("time step", f"{s['time_step_s']:g}", "s"),
        ("converter gain from", "the PI loop" if s["gain_method"] == "pi" else "its closed form", ""),
        ("shaft work, motoring", f"{s['motor_shaft_energy_motoring_j'] / kwh:.4f}", "kWh"),
        ("shaft work, regenerating", f"{s['motor_shaft_energy_regen_j'] / kwh:.4f}", "kWh"),
        ("battery chemical energy (net)", f"{s['battery_chemical_energy_j'] / kwh:.4f}", "kWh"),
        ("battery terminal energy (net)", f"{s['battery_terminal_energy_j'] / kwh:.4f}", "kWh"),
        ("motor copper loss", f"{s['motor_copper_loss_j'] / kwh:.4f}", "kWh"),
        ("battery internal loss", f"{s['battery_internal_loss_j'] / kwh:.4f}", "kWh"),
        ("converter loss", f"{s['converter_loss_j'] / kwh:.4f}", "kWh"),
        ("energy balance residual", f"{s['energy_balance_residual_j'] / kwh:+.5f}", "kWh"),
        ("energy balance residual, of the throughput", f"{100 * s['energy_balance_residual_relative']:+.3f}", "%"),
        ("converter gain K, mean (closed form)", f"{s['converter_gain_mean']:.3f} ({s['converter_gain_exact_mean']:.3f})", "-"),
        ("battery-voltage error at t = 0", f"{s['battery_voltage_error_initial_v']:.1f}", "V"),
        ("battery-voltage error after start-up, max |.|", f"{s['battery_voltage_error_settled_max_abs_v']:.2f}", "V"),
        ("motor current, min", f"{s['motor_current_min_a']:.1f}", "A"),
        ("motor current, max", f"{s['motor_current_max_a']:.1f}", "A"),
        ("SOC, start", f"{s['soc_start']:.4f}", "-"),
        ("SOC, end", f"{s['soc_end']:.4f}", "-"),
    ]
    return format_rows(rows)


def _run_and_write(name: str, out: str | None, time_step: float, gain: str, force: bool, figures: bool,
                   as_json: bool, html: str | None = None) -> None:
    from tractive.paper.scenarios import get_scenario

    _check_html(html, force, [name], out)
    scenario = get_scenario(name)
    result = scenario.run(time_step_s=time_step, gain=gain)
    written = []
    if out is not None:
        written = result.save(out, overwrite=force, figures=figures, inputs=[name])
    if html is not None:
        from tractive.output.report import run_report

        run_report(result, html, overwrite=force)
    if as_json:
        click.echo(_dumps(result.summary))
        return
    click.echo(_format_summary(result))
    if written:
        click.echo(f"wrote {len(written)} files to {out}")
    if html is not None:
        click.echo(f"wrote report {html}")


_common = [
    click.option("--out", "out", type=click.Path(file_okay=False), default=None,
                 help="Folder for summary.json, timeseries.csv, ledger.csv and the figures."),
    click.option("--time-step", type=float, default=None, help="Sampling step [s] (default: the scenario's, 0.01)."),
    click.option("--gain", type=click.Choice(["pi", "exact"]), default="pi", show_default=True,
                 help="Converter gain from the PI loop (as the paper) or from its closed form."),
    click.option("--force", is_flag=True, help="Replace files already in the output folder."),
    click.option("--no-figures", is_flag=True, help="Skip the PNG figures."),
    click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout."),
    click.option("--html", "html", type=click.Path(dir_okay=False), default=None, help=_HTML_HELP),
]


def _with_common(f):
    for option in reversed(_common):
        f = option(f)
    return f


@cli.command("paper")
@_with_common
def paper_cmd(out, time_step, gain, force, no_figures, as_json, html):
    """Run the paper's case (Mercedes-Benz C-Class, section 4) and write its results."""
    _run_and_write("paper", out, time_step, gain, force, not no_figures, as_json, html)


@cli.command("scenario")
@click.argument("name")
@_with_common
def scenario_cmd(name, out, time_step, gain, force, no_figures, as_json, html):
    """Run a built-in scenario by NAME (see `tractive scenarios`), or a scenario TOML file
    (speed and torque tables, motor, battery and controller; see docs/paper.md)."""
    _run_and_write(name, out, time_step, gain, force, not no_figures, as_json, html)


@cli.command("scenarios")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list.")
def scenarios_cmd(as_json):
    """List the built-in scenarios."""
    from tractive.paper.scenarios import get_scenario, list_scenarios

    items = [{"name": n, "description": get_scenario(n).description} for n in list_scenarios()]
    if as_json:
        click.echo(json.dumps(items, indent=2))
    else:
        for item in items:
            click.echo(f"{item['name']:<16} {item['description']}")


@cli.command("cycles")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list of objects.")
def cycles_cmd(as_json):
    """List the built-in drive cycles with duration, distance and maximum speed."""
    from tractive.cycles.library import cycle_table

    table = cycle_table()
    if as_json:
        cols = ["name", "duration_s", "distance_m", "max_speed_m_per_s", "mean_speed_m_per_s", "phases", "source"]
        records = table[cols].to_dict(orient="records")
        for r in records:
            r["phases"] = [p for p in str(r["phases"]).split(",") if p]
        click.echo(json.dumps(records, indent=2))
        return
    click.echo(f"{'name':<22} {'duration s':>10} {'distance km':>11} {'max km/h':>8}  phases")
    for r in table.itertuples():
        click.echo(f"{r.name:<22} {r.duration_s:>10.0f} {r.distance_m / 1e3:>11.3f} {r.max_speed_m_per_s * 3.6:>8.1f}  {r.phases}")


def _is_file(value: str) -> bool:
    """Whether ``value`` names a file; a name the system cannot take (too long, a NUL) is none."""
    from pathlib import Path

    try:
        return Path(value).is_file()
    except (OSError, ValueError):
        return False


def _load_cycle_arg(value: str, repair: bool = False, grade_smoothing_m: float | None = None,
                    ambient_temperature_c: float | None = None):

    from tractive.cycles.csv import (DEFAULT_GRADE_SMOOTHING_M, check_grade_smoothing, read_cycle_csv, read_gpx,
                                     repair_note)
    from tractive.cycles.library import load_cycle

    if grade_smoothing_m is not None:  # checked for every cycle, not only for those with an elevation_m
        check_grade_smoothing(grade_smoothing_m, "grade_smoothing_m (--grade-smoothing-m)")
    smoothing = DEFAULT_GRADE_SMOOTHING_M if grade_smoothing_m is None else grade_smoothing_m
    if value.lower().endswith(".gpx"):
        cycle = read_gpx(value, repair=repair, grade_smoothing_m=smoothing)
    elif value.lower().endswith(".csv") or _is_file(value):
        cycle = read_cycle_csv(value, repair=repair, grade_smoothing_m=smoothing)
    else:
        cycle = load_cycle(value)
    if (note := repair_note(cycle.source)) is not None:
        click.echo(note, err=True)  # what --repair changed in the file, and how the grade was derived
    if ambient_temperature_c is not None:
        if cycle.ambient_temperature_c is not None:
            raise InvalidInputError(f"--ambient-temperature sets one temperature for a cycle without one, but {value} has "
                                    "an ambient_temperature_c column; give one or the other")
        cycle = cycle.with_ambient_temperature(ambient_temperature_c)
    return cycle


_GRADE_SMOOTHING_HELP = ("Length of road [m] over which a logged elevation_m is averaged before the grade is taken from "
                         "it (default 150; 0: as logged; see docs/cycles.md).")
_AMBIENT_HELP = ("Ambient temperature [degC] for every sample of a cycle without an ambient_temperature_c column "
                 "(carried on the cycle; see docs/real-roads.md).")


_THERMAL_HELP = ("Give the vehicle the thermal tables it lacks ([cabin], [hvac], [pack_thermal], [warm_up]) with "
                 "their documented defaults, as range-temperature and calibrate do (docs/thermal.md); --set applies "
                 "after them.")


def _weather_vehicle(vehicle_arg, settings, thermal: bool):
    """The vehicle of a run: loaded, with the thermal tables it lacks at their defaults if ``thermal``
    (said on stderr), then the ``--set`` changes."""
    vehicle = _load_vehicle_arg(vehicle_arg)
    if thermal:
        from tractive.vehicle.params import with_thermal_defaults

        vehicle, added = with_thermal_defaults(vehicle)
        if added:
            click.echo(f"note: {vehicle.name}: {', '.join(f'[{s}]' for s in added)} added with their documented "
                       "defaults (docs/thermal.md)", err=True)
    return apply_settings(vehicle, settings)


def _note_weather(vehicle, cycle) -> None:
    """Say on stderr when a cycle's ambient temperature meets a vehicle without thermal models: then
    only the air density follows it (no heater, A/C, cold pack or cold tyres)."""
    from tractive.vehicle.params import THERMAL_SECTIONS

    if cycle.ambient_temperature_c is not None and all(getattr(vehicle, s) is None for s in THERMAL_SECTIONS):
        click.echo(f"note: {vehicle.name} has no thermal tables ({', '.join(f'[{s}]' for s in THERMAL_SECTIONS)}): "
                   "only the air density follows the ambient temperature (no heating, A/C, cold pack or cold "
                   "tyres); --thermal adds them with their defaults (docs/thermal.md)", err=True)


_REPAIR_HELP = ("Clean a logged CSV first: drop rows without a time, merge repeated times, fill gaps of up to 5 s by "
                "linear interpolation (reported on stderr; see docs/cycles.md).")


def _load_vehicle_arg(value: str):
    from tractive.vehicle.presets import load_vehicle

    return load_vehicle(value)


def _format_simulation(s: dict) -> str:
    kwh = 3.6e6
    rows = [
        ("vehicle / cycle", f"{s['vehicle']} / {s['cycle']}", ""),
        ("distance", f"{s['distance_m'] / 1e3:.3f}", "km"),
        ("duration", f"{s['duration_s']:.0f}", "s"),
        ("wheel energy, driving / braking", f"{s['wheel_energy_positive_j'] / kwh:.3f} / {s['wheel_energy_negative_j'] / kwh:.3f}", "kWh"),
        ("battery terminal energy (net)", f"{s['battery_terminal_energy_j'] / kwh:.3f}", "kWh"),
        ("regenerated into the battery", f"{s['regen_energy_j'] / kwh:.3f}", "kWh"),
        ("friction brakes", f"{s['friction_brake_energy_j'] / kwh:.3f}", "kWh"),
        ("consumption", "n/a" if s["consumption_wh_per_km"] is None else f"{s['consumption_wh_per_km']:.1f}", "Wh/km"),
        ("SOC start -> end", f"{s['soc_start']:.4f} -> {s['soc_end']:.4f}", ""),
        ("time off the trace", f"{s['trace_miss_s']:.0f}", "s"),
        ("energy balance residual", f"{s['energy_balance_residual_j']:.3g}", "J"),
    ]
    return format_rows(rows)


def _note_continued(s: dict) -> None:
    """One line on stderr for each thing ``--on-limit continue`` went past: a trace miss, a pack out of charge."""
    if s["trace_miss_s"] > 0:
        click.echo(f"note: the vehicle could not follow the cycle for {s['trace_miss_s']:g} s (up to "
                   f"{s['trace_miss_max_speed_deficit_m_per_s'] * 3.6:.3g} km/h below it): it drove at the speed its "
                   f"limits allow, {s['distance_m'] / 1e3:.2f} of the cycle's {s['cycle_distance_m'] / 1e3:.2f} km "
                   "(trace_miss_s)", err=True)
    if s.get("battery_out_of_charge_at_s") is not None:
        from tractive.chain.simulate import pack_state

        state = pack_state(s["soc_min_reached"])
        click.echo(f"warning: the pack is {state} at t = {s['battery_out_of_charge_at_s']:g} s, after "
                   f"{s['battery_out_of_charge_distance_m'] / 1e3:.2f} km (start SOC {s['soc_start']:.4g}); the run went on "
                   "to the end of the cycle, so the energies are what the cycle needs, not what this pack can give "
                   "(battery_out_of_charge_at_s)", err=True)


@cli.command("simulate")
@click.option("--vehicle", "vehicle_arg", required=True, help="Preset name (see `tractive vehicles`) or a vehicle TOML file.")
@click.option("--cycle", "cycle_arg", required=True, help="Built-in cycle (see `tractive cycles`; 'wltc_class3b:low' for a phase) or a CSV file.")
@click.option("--out", type=click.Path(file_okay=False), default=None, help="Folder for summary.json, the time series, ledger.csv and figures.")
@click.option("--format", "fmt", type=click.Choice(["csv", "parquet"]), default="csv", show_default=True, help="Time-series file format.")
@click.option("--on-limit", type=click.Choice(["error", "continue"]), default="error", show_default=True,
              help="When the vehicle cannot follow the cycle: stop with an error, or continue at the achievable speed "
                   "(and past a pack out of charge), saying so on stderr and in the summary.")
@click.option("--initial-soc", type=float, default=None, help="SOC at the start (default: the battery's).")
@click.option("--force", is_flag=True, help="Replace files already in the output folder.")
@click.option("--no-figures", is_flag=True, help="Skip the PNG figures.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout.")
@click.option("--repair", is_flag=True, help=_REPAIR_HELP)
@click.option("--grade-smoothing-m", type=float, default=None, help=_GRADE_SMOOTHING_HELP)
@click.option("--ambient-temperature", "ambient_c", type=float, default=None, help=_AMBIENT_HELP)
@click.option("--thermal", is_flag=True, help=_THERMAL_HELP)
@_set_option
@click.option("--html", "html", type=click.Path(dir_okay=False), default=None, help=_HTML_HELP)
def simulate_cmd(vehicle_arg, cycle_arg, out, fmt, on_limit, initial_soc, force, no_figures, as_json, repair,
                 grade_smoothing_m, ambient_c, thermal, settings, html):
    """Simulate a vehicle over a drive cycle: battery energy, Wh/km, SOC."""
    from tractive.chain.simulate import simulate

    _check_html(html, force, [vehicle_arg, cycle_arg], out)
    vehicle = _weather_vehicle(vehicle_arg, settings, thermal)
    cycle = _load_cycle_arg(cycle_arg, repair, grade_smoothing_m, ambient_c)
    _note_weather(vehicle, cycle)
    _notice_compile()
    result = simulate(vehicle, cycle, on_limit=on_limit, initial_soc=initial_soc)
    _note_continued(result.summary)
    written = (result.save(out, overwrite=force, figures=not no_figures, fmt=fmt, inputs=[vehicle_arg, cycle_arg])
               if out else [])
    if html is not None:
        from tractive.output.report import run_report

        run_report(result, html, overwrite=force)
        written_html = f"wrote report {html}"
    else:
        written_html = None
    if as_json:
        click.echo(_dumps(result.summary))
        return
    click.echo(_format_simulation(result.summary))
    if written:
        click.echo(f"wrote {len(written)} files to {out}")
    if written_html:
        click.echo(written_html)


@cli.command("range")
@click.option("--vehicle", "vehicle_arg", required=True, help="Preset name or vehicle TOML file.")
@click.option("--cycle", "cycle_arg", required=True, help="Built-in cycle or CSV file, repeated until the pack is empty.")
@click.option("--on-limit", type=click.Choice(["error", "continue"]), default="error", show_default=True)
@click.option("--out", type=click.Path(file_okay=False), default=None, help="Folder for range.json and soc_trace.csv.")
@click.option("--force", is_flag=True, help="Replace files already in the output folder.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary as JSON on stdout.")
@click.option("--repair", is_flag=True, help=_REPAIR_HELP)
@click.option("--grade-smoothing-m", type=float, default=None, help=_GRADE_SMOOTHING_HELP)
@click.option("--ambient-temperature", "ambient_c", type=float, default=None, help=_AMBIENT_HELP)
@click.option("--thermal", is_flag=True, help=_THERMAL_HELP)
@_set_option
@click.option("--html", "html", type=click.Path(dir_okay=False), default=None, help=_HTML_HELP)
def range_cmd(vehicle_arg, cycle_arg, on_limit, out, force, as_json, repair, grade_smoothing_m, ambient_c, thermal,
              settings, html):
    """Range from a full pack to the end of the SOC window, and the regulatory shortcut beside it."""
    from tractive._files import atomic_write, check_finite_table, jsonable, output_set, write_json
    from tractive.chain.range import estimate_range

    _check_html(html, force, [vehicle_arg, cycle_arg], out)
    vehicle = _weather_vehicle(vehicle_arg, settings, thermal)
    cycle = _load_cycle_arg(cycle_arg, repair, grade_smoothing_m, ambient_c)
    _note_weather(vehicle, cycle)
    _notice_compile()
    result = estimate_range(vehicle, cycle, on_limit=on_limit)
    s = result.summary
    if out:  # both files or neither
        jsonable(s, "range")
        check_finite_table(result.soc_trace, "soc_trace.csv")
        with output_set(out, ["range.json", "soc_trace.csv"], overwrite=force, inputs=[vehicle_arg, cycle_arg]) as stage:
            write_json(s, stage / "range.json")
            atomic_write(stage / "soc_trace.csv", lambda fh: result.soc_trace.to_csv(fh, index=False))
    if html is not None:
        from tractive.output.report import range_report

        range_report(result, html, overwrite=force)
    if as_json:
        click.echo(_dumps(s))
        return
    click.echo(f"  {s['vehicle']} on repeated {s['cycle']}")
    click.echo(f"  range (simulated, SOC {s['soc_start']:.3g} -> {s['soc_end']:.3g})  {s['range_km']:.1f} km"
               f"  ({s['cycles_fraction']:.2f} cycles)")
    click.echo(f"  range (usable energy / one-cycle consumption)  {s['shortcut_range_km']:.1f} km")
    click.echo(f"  usable energy {s['usable_energy_j'] / 3.6e6:.2f} kWh, one-cycle consumption "
               f"{s['single_cycle_consumption_wh_per_km']:.1f} Wh/km")
    if html is not None:
        click.echo(f"wrote report {html}")


@cli.command("range-temperature")
@click.option("--vehicle", "vehicle_arg", required=True, help="Preset name or vehicle TOML file.")
@click.option("--cycle", "cycle_arg", default="udds", show_default=True,
              help="Built-in cycle or CSV file (without an ambient_temperature_c column), repeated until the pack is empty.")
@click.option("--temperatures", default="-20:40:5", show_default=True,
              help="Ambient temperatures [degC]: FROM:TO:STEP or a comma-separated list.")
@click.option("--preconditioned", is_flag=True, help="Start with the cabin at the HVAC set point (default: soaked at ambient).")
@click.option("--on-limit", type=click.Choice(["error", "continue"]), default="continue", show_default=True)
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="Folder for range_temperature.csv, range_temperature.json and range_temperature.png.")
@click.option("--force", is_flag=True, help="Replace files already in the output folder.")
@click.option("--json", "as_json", is_flag=True, help="Print the table as JSON on stdout.")
@_set_option
def range_temperature_cmd(vehicle_arg, cycle_arg, temperatures, preconditioned, on_limit, out, force, as_json,
                          settings):
    """Range against ambient temperature, HVAC on and off (thermal tables the vehicle lacks take their defaults)."""
    from tractive._files import atomic_write, check_not_inputs, prepare_output_dir, write_json
    from tractive.studies.range_temperature import format_range_temperature, range_against_temperature

    import dataclasses

    from tractive.vehicle.params import with_thermal_defaults

    names = ["range_temperature.csv", "range_temperature.json", "range_temperature.png"]
    temps = _temperature_list(temperatures)
    folder = None
    if out:  # refused before the runs (an existing result was found only after all of them), and never an input
        folder = prepare_output_dir(out, names, overwrite=force)
        check_not_inputs([folder / n for n in names], [vehicle_arg, cycle_arg])
    # the thermal tables the vehicle lacks take their defaults first, so that --set can change them
    vehicle, added = with_thermal_defaults(_load_vehicle_arg(vehicle_arg))
    result = range_against_temperature(apply_settings(vehicle, settings), _load_cycle_arg(cycle_arg),
                                       temps, preconditioned=preconditioned, on_limit=on_limit)
    result = dataclasses.replace(result, defaulted=added)
    record = {"vehicle": result.vehicle.name, "cycle": result.cycle, "preconditioned": result.preconditioned,
              "thermal_tables_defaulted": list(result.defaulted), "reference": result.reference,
              "rows": result.table.to_dict(orient="records")}
    if folder is not None:
        from tractive.output.figures.common import save_png
        from tractive.output.figures.thermal import range_temperature_figure

        atomic_write(folder / names[0], lambda fh: result.table.to_csv(fh, index=False, float_format="%.6g"),
                     overwrite=force)
        write_json(record, folder / names[1], overwrite=force)
        save_png(range_temperature_figure(result.table, title=f"{result.vehicle.name} on repeated {result.cycle}"),
                 folder / names[2], force)
    if as_json:
        click.echo(_dumps(record))
        return
    click.echo(format_range_temperature(result))
    if out:
        click.echo(f"wrote 3 files to {out}")


def _temperature_list(text: str) -> list[float]:
    """``FROM:TO:STEP`` or ``a,b,c`` as a list of temperatures [degC]."""
    import math

    try:
        if ":" in text:
            parts = [float(x) for x in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            lo, hi, step = parts
            if not (math.isfinite(lo) and math.isfinite(hi) and math.isfinite(step)) or step <= 0 or hi < lo:
                raise ValueError
            n = int(math.floor((hi - lo) / step + 1e-9)) + 1
            if n > 1000:
                raise InvalidInputError(f"--temperatures {text} gives {n} temperatures; allowed: at most 1000")
            return [lo + i * step for i in range(n)]
        return [float(x) for x in text.split(",") if x.strip()]
    except InvalidInputError:  # a ValueError too, but its own message
        raise
    except ValueError:
        raise InvalidInputError(f"--temperatures {text!r} is not FROM:TO:STEP (STEP > 0, TO >= FROM) or a list of "
                                "numbers such as -7,22,35") from None


def _format_performance(s: dict) -> str:
    from tractive.chain.performance import GRADE_SEARCH_LIMIT_DEG

    def f(x, fmt="{:.2f}"):
        return "-" if x is None else fmt.format(x)

    def grade(key):  # the search's end is a bound, not the answer (a 200 % start was shown as 173.2 %)
        deg = s[f"{key}_deg"]
        text = f"{f(s[f'{key}_pct'], '{:.1f}')} % ({f(deg, '{:.1f}')} deg)"
        return text if deg is None or deg < GRADE_SEARCH_LIMIT_DEG * (1.0 - 1e-9) else \
            f"at least {text}, the steepest searched"

    perf = s["performance"]
    rows = [
        ("vehicle", s["vehicle"], ""),
        ("0-60 mph (from 1 ft rollout)", f"{f(s['acceleration_0_60_mph_s'])} ({f(s['acceleration_0_60_mph_rollout_s'])})", "s"),
        ("0-100 km/h", f(s["acceleration_0_100_kmh_s"]), "s"),
        ("80-120 km/h", f(s["acceleration_80_120_kmh_s"]), "s"),
        ("top speed", f"{s['top_speed_kmh']:.1f} ({s['top_speed_limit']})", "km/h"),
        ("steepest start", grade("gradeability_standstill"), ""),
        (f"steepest grade at {s['gradeability_speed_kmh']:g} km/h", grade("gradeability_at_speed"), ""),
        ("launch", f"{s['launch_acceleration_m_per_s2']:.2f} m/s^2, held by {s['launch_limit']}", ""),
        ("grip-limited up to", f"{s['traction_limited_until_kmh']:.0f}", "km/h"),
        ("battery: peak power / current / lowest voltage",
         f"{f(s['battery_peak_power_w'] and s['battery_peak_power_w'] / 1e3, '{:.1f}')} kW / "
         f"{f(s['battery_peak_current_a'], '{:.0f}')} A / {f(s['battery_min_voltage_v'], '{:.1f}')} V", ""),
        ("grip", f"mu {perf['tyre_friction_coefficient']:g}, {perf['driven_axle']}-wheel drive"
         + (" (defaults: no [performance] table)" if s["performance_defaults"] else ""), ""),
    ]
    return format_rows(rows)


@cli.command("performance")
@click.option("--vehicle", "vehicle_arg", required=True, help="Preset name or vehicle TOML file.")
@click.option("--grade-speed", type=float, default=100.0, show_default=True,
              help="Speed of the 'steepest grade held' figure [km/h].")
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="Folder for performance.json and performance_timeseries.csv (the 0-to-top run).")
@click.option("--force", is_flag=True, help="Replace files already in the output folder.")
@click.option("--json", "as_json", is_flag=True, help="Print the figures as JSON on stdout.")
@_set_option
def performance_cmd(vehicle_arg, grade_speed, out, force, as_json, settings):
    """Full-throttle figures: 0-100 km/h, 0-60 mph, 80-120 km/h, top speed, gradeability (see docs/performance.md)."""
    from tractive._files import atomic_write, check_not_inputs, jsonable, prepare_output_dir, write_json
    from tractive.chain.performance import run_performance

    names = ["performance.json", "performance_timeseries.csv"]
    folder = prepare_output_dir(out, names, overwrite=force) if out else None
    if folder is not None:  # --force replaced a vehicle file of that name with the result
        check_not_inputs([folder / n for n in names], [vehicle_arg])
    result = run_performance(apply_settings(_load_vehicle_arg(vehicle_arg), settings), grade_speed_kmh=grade_speed)
    if folder is not None:
        write_json(result.summary, folder / names[0], overwrite=force)
        atomic_write(folder / names[1], lambda fh: result.timeseries.to_csv(fh, index=False, float_format="%.8g"),
                     overwrite=force)
    if as_json:
        click.echo(json.dumps(jsonable(result.summary), indent=2))
        return
    click.echo(_format_performance(result.summary))
    if folder is not None:
        click.echo(f"wrote {len(names)} files to {out}")


@cli.command("label")
@click.option("--vehicle", "vehicle_arg", required=True, help="Preset name or vehicle TOML file.")
@click.option("--charger-efficiency", type=float, default=None,
              help="Wall-to-battery efficiency, above 0.5 up to 1 (default 0.88, as tractive validate: "
                   "docs/validation.md).")
@click.option("--json", "as_json", is_flag=True, help="Print the figures as JSON on stdout.")
@_set_option
def label_cmd(vehicle_arg, charger_efficiency, as_json, settings):
    """US label (two-cycle: city, highway, combined kWh/100 mi and MPGe, range) and WLTP figures, at the wall
    (see docs/label.md)."""
    from tractive._files import jsonable
    from tractive.studies.label import CHARGER_EFFICIENCY, format_label, label_figures

    eta = CHARGER_EFFICIENCY if charger_efficiency is None else charger_efficiency
    label = label_figures(apply_settings(_load_vehicle_arg(vehicle_arg), settings), charger_efficiency=eta)
    if as_json:
        click.echo(json.dumps(jsonable(label), indent=2))
        return
    click.echo(format_label(label))


@cli.command("charge")
@click.option("--vehicle", "vehicle_arg", required=True, help="Preset name or vehicle TOML file.")
@click.option("--from", "soc_from", type=float, required=True, help="SOC at the start (0-1, within the battery's window).")
@click.option("--to", "soc_to", type=float, required=True, help="SOC at the end (above --from).")
@click.option("--charger", "charger_arg", required=True,
              help="ac:KW (supply to the on-board charger) or dc:KW (a DC station), e.g. ac:11 or dc:150.")
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="Folder for charge.json, charge_timeseries.csv, charge_ledger.csv and charge.png.")
@click.option("--force", is_flag=True, help="Replace files already in the output folder.")
@click.option("--no-figures", is_flag=True, help="Skip charge.png.")
@click.option("--json", "as_json", is_flag=True, help="Print the summary and the ledger as JSON on stdout.")
@_set_option
def charge_cmd(vehicle_arg, soc_from, soc_to, charger_arg, out, force, no_figures, as_json, settings):
    """Charge from one SOC to another: time, energy from the grid, charger and battery losses (see docs/charging.md)."""
    from tractive._files import check_not_inputs, jsonable, prepare_output_dir
    from tractive.studies.charge import CHARGE_FILES, charge, format_charge, parse_charger, write_charge

    charger = parse_charger(charger_arg)
    if out:
        names = CHARGE_FILES if not no_figures else CHARGE_FILES[:3]
        folder = prepare_output_dir(out, names, overwrite=force)
        check_not_inputs([folder / n for n in names], [vehicle_arg])  # --force replaced such a vehicle file
    result = charge(apply_settings(_load_vehicle_arg(vehicle_arg), settings), soc_from, soc_to, charger)
    written = write_charge(result, out, overwrite=force, figure=not no_figures) if out else []
    if as_json:
        click.echo(json.dumps(jsonable(dict(result.summary, ledger=result.ledger.as_dict())), indent=2))
        return
    click.echo(format_charge(result))
    if written:
        click.echo(f"wrote {len(written)} files to {out}")


@cli.command("vehicles")
@click.option("--json", "as_json", is_flag=True, help="Print a JSON list of objects.")
def vehicles_cmd(as_json):
    """List the vehicle presets."""
    from tractive.vehicle.presets import preset_table

    table = preset_table()
    if as_json:
        click.echo(json.dumps(table.to_dict(orient="records"), indent=2, default=str))
        return
    for r in table.to_dict(orient="records"):
        click.echo(f"{r['name']:<40} {r.get('title', '')}")


@cli.group("vehicle")
def vehicle_group():
    """Look at a vehicle (preset or file): `tractive vehicle show NAME`, `tractive vehicle export NAME`."""


@vehicle_group.command("show")
@click.argument("name")
@_set_option
@click.option("--json", "as_json", is_flag=True, help="Print the vehicle's parameters as JSON.")
def vehicle_show_cmd(name, settings, as_json):
    """Print the parameters of vehicle NAME (preset name or TOML file) with their units."""
    vehicle = apply_settings(_load_vehicle_arg(name), settings)
    if as_json:
        click.echo(json.dumps(vehicle.to_dict(), indent=2))
        return
    from tractive.vehicle.schema import parameter_units

    units = parameter_units()
    data = vehicle.to_dict()
    click.echo(f"{data['name']}")
    for key in ("description", "source"):
        if data.get(key):
            click.echo(f"  {key}: {data[key]}")
    for section, values in data.items():
        if not isinstance(values, dict):
            continue
        click.echo(f"[{section}]")
        width = max(len(k) for k in values)
        for key, value in values.items():
            unit = units.get(f"{section}.{key}", "")
            text = value if not isinstance(value, (list, tuple)) else f"[{len(value)} values]"
            click.echo(f"  {key:<{width}}  {text}{'' if unit in ('', '-') else ' ' + unit}")


@vehicle_group.command("export")
@click.argument("name")
@_set_option
@click.option("--out", type=click.Path(dir_okay=False), default=None, help="Vehicle TOML file to write (default: stdout).")
@click.option("--force", is_flag=True, help="Replace --out if it exists.")
def vehicle_export_cmd(name, settings, out, force):
    """Write vehicle NAME (a preset, or a file) as a vehicle TOML file to start from: to stdout, or --out FILE."""
    vehicle = apply_settings(_load_vehicle_arg(name), settings)
    if out is None:
        click.echo(vehicle.to_toml(), nl=False)
        return
    from pathlib import Path

    if Path(out).exists() and not force:
        raise InvalidInputError(f"{out} exists; pass --force to replace it")
    if not Path(out).parent.exists():
        raise InvalidInputError(f"folder {Path(out).parent} of --out does not exist")
    vehicle.write_toml(out, overwrite=force)
    click.echo(f"wrote {out}", err=True)


def _measured_args(measured, more, required: bool = True) -> list:
    """The runs of ``--measured`` and the file arguments after it (``--measured trip*.csv`` gives the
    shell's list of files: the first to the option, the rest as arguments)."""
    if more and not measured:
        raise InvalidInputError(f"{more[0]} is not an option's value: give the measured runs with --measured "
                                "FILE.csv [FILE.csv ...]")
    if required and not measured:
        raise InvalidInputError("give at least one measured run (--measured FILE.csv)")
    return [*measured, *more]


@cli.command("calibrate")
@click.option("--measured", "measured", multiple=True, type=click.Path(dir_okay=False),
              help="Measured run CSV (time_s, speed_m_per_s or speed_kmh, battery_voltage_v, battery_current_a); repeat "
                   "for more runs, or list them after it (--measured trip*.csv).")
@click.argument("more_measured", nargs=-1, metavar="[RUN.csv]...", type=click.Path(dir_okay=False))
@click.option("--base", required=True, help="Vehicle to start from: preset name or TOML file.")
@click.option("--out", required=True, type=click.Path(dir_okay=False), help="Vehicle TOML file to write.")
@click.option("--current-sign", type=click.Choice(["discharge-positive", "discharge-negative"]), default="discharge-positive",
              show_default=True, help="Sign convention of battery_current_a in the files.")
@click.option("--parameters", default=None,
              help="Comma-separated parameters to fit (default: a, c, mass, regen, regen_decel, fade, aux; see docs/calibration.md).")
@click.option("--window", "window_s", type=float, default=10.0, show_default=True, help="Energy-window length of the fit [s].")
@click.option("--force", is_flag=True, help="Replace the output file if it exists.")
@click.option("--json", "as_json", is_flag=True, help="Print the report as JSON on stdout.")
@click.option("--repair", is_flag=True, help=_REPAIR_HELP)
@click.option("--grade-smoothing-m", type=float, default=None, help=_GRADE_SMOOTHING_HELP)
@click.option("--ambient-temperature", "ambient_c", type=float, default=None,
              help="Ambient temperature [degC] of runs without an ambient_temperature_c column.")
@click.option("--hvac-first", is_flag=True,
              help="Fit the base's cabin and HVAC model to the runs' logged HVAC power (hvac_power_w, or heating_power_w "
                   "and aircon_power_w) first, then the rest to battery energy (see docs/thermal.md).")
@click.option("--thermal/--no-thermal", "thermal", default=None,
              help="Give the base the thermal tables it lacks ([cabin], [hvac], [pack_thermal], [warm_up] with their "
                   "defaults); default: when the runs' ambient temperatures span 5 K or more.")
@click.option("--prior", "prior_items", multiple=True, metavar="KEY=SIGMA",
              help="A Gaussian prior on a fitted parameter around the base's value, SIGMA a fraction of it; "
                   "repeatable; given, these replace the default (c=0.05: C within 5 % of the base's Cd x A).")
@click.option("--no-prior", "no_prior", is_flag=True,
              help="Fit without any prior (not even the default c=0.05): the runs alone.")
def calibrate_cmd(measured, more_measured, base, out, current_sign, parameters, window_s, force, as_json, repair,
                  grade_smoothing_m, ambient_c, hvac_first, thermal, prior_items, no_prior):
    """Fit road load, mass, regeneration and auxiliary load (and thermal parameters) to measured runs; write a vehicle file.

    The runs are the --measured files and any RUN.csv after them (as a shell pattern gives them).
    """
    from tractive.cli.studies import calibrate_cli

    measured = _measured_args(measured, more_measured)
    keys = [p.strip() for p in parameters.split(",") if p.strip()] if parameters else None
    priors = _prior_args(prior_items, no_prior)
    _notice_compile()
    calibrate_cli(measured, base, out, current_sign, force, as_json, parameters=keys, window_s=window_s,
                  repair=repair, grade_smoothing_m=grade_smoothing_m, ambient_temperature_c=ambient_c,
                  hvac_first=hvac_first, thermal=thermal, priors=priors)


def _prior_args(items, no_prior: bool = False) -> dict | None:
    """``--prior KEY=SIGMA`` options as ``{key: sigma}``; ``{}`` for ``--no-prior``; None (the
    calibration's default priors) without either."""
    from tractive._checks import key_numbers

    if no_prior and items:
        raise InvalidInputError("--no-prior and --prior contradict each other; give one of them")
    if no_prior:
        return {}
    return key_numbers(items, "--prior", "c=0.05") or None


#: validate's options that depend on the mode (all presets, one preset, measured runs): parameter -> flag.
_VALIDATE_FLAGS = {"out": "--out", "current_sign": "--current-sign", "window_s": "--window", "repair": "--repair",
                   "grade_smoothing_m": "--grade-smoothing-m", "ambient_c": "--ambient-temperature",
                   "settings": "--set", "html": "--html", "force": "--force"}


@cli.command("validate")
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="Folder for the report: validation.csv/.json/.png and consumption.csv, or with --measured "
                   "measured_validation.csv/.json/.png.")
@click.option("--vehicle", default=None, help="With --measured: the vehicle to check (preset name or TOML file); alone: "
                                             "a preset against its EPA reference (with --set: changed).")
@click.option("--measured", "measured", multiple=True, type=click.Path(dir_okay=False),
              help="Measured run CSV (as for calibrate) to predict with --vehicle; repeat for more runs, or list them "
                   "after it (--measured trip*.csv).")
@click.argument("more_measured", nargs=-1, metavar="[RUN.csv]...", type=click.Path(dir_okay=False))
@click.option("--current-sign", type=click.Choice(["discharge-positive", "discharge-negative"]), default="discharge-positive",
              show_default=True, help="With --measured: sign convention of battery_current_a in the files.")
@click.option("--window", "window_s", type=float, default=10.0, show_default=True,
              help="With --measured: window of the RMS residual [s].")
@click.option("--force", is_flag=True, help="Replace files already in the output folder.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON on stdout.")
@click.option("--repair", is_flag=True, help="With --measured: " + _REPAIR_HELP)
@click.option("--grade-smoothing-m", type=float, default=None, help="With --measured: " + _GRADE_SMOOTHING_HELP)
@click.option("--ambient-temperature", "ambient_c", type=float, default=None,
              help="With --measured: ambient temperature [degC] of runs without an ambient_temperature_c column.")
@click.option("--set", "settings", multiple=True, metavar="SECTION.KEY=VALUE", help="With --vehicle: " + _SET_HELP)
@click.option("--html", "html", type=click.Path(dir_okay=False), default=None,
              help="With --measured: " + _HTML_HELP)
def validate_cmd(out, vehicle, measured, more_measured, current_sign, window_s, force, as_json, repair, grade_smoothing_m,
                 ambient_c, settings, html):
    """Run the presets that have reference figures (EPA 2022 test car list, shipped with the package)
    against them; with --vehicle PRESET, that one (--set: changed); with --vehicle and --measured,
    predict measured runs with one vehicle and report the errors."""
    measured = _measured_args(measured, more_measured, required=False)
    ctx = click.get_current_context()
    # the options given on the command line, by the name they are given with
    shown = [flag for name, flag in _VALIDATE_FLAGS.items()
             if ctx.get_parameter_source(name) == click.core.ParameterSource.COMMANDLINE]
    if vehicle is not None and not measured:
        # one preset against its EPA reference
        from tractive.cli.studies import validate_preset_cli

        wrong = [g for g in shown if g != "--set"]
        if wrong:
            raise InvalidInputError(f"{', '.join(wrong)}: not with --vehicle alone, which checks a preset against its "
                                    "EPA reference and prints it (--json, --set); give --measured FILE.csv to check "
                                    "the vehicle against measured runs")
        if vehicle.lower().endswith(".toml") or os.path.sep in vehicle:
            raise InvalidInputError(f"--vehicle {vehicle} without --measured: a vehicle file has no EPA reference "
                                    "(--vehicle alone checks a preset against its own; change it with --set); give "
                                    "--measured FILE.csv to check the file against measured runs")
        changed = apply_settings(_load_vehicle_arg(vehicle), settings) if settings else None
        _notice_compile()
        validate_preset_cli(vehicle, changed, as_json)
        return
    if measured or vehicle is not None:
        from tractive.cli.studies import validate_measured_cli

        if vehicle is None:
            raise InvalidInputError("give the vehicle to check against the measured runs (--vehicle PRESET or FILE.toml)")
        v = apply_settings(_load_vehicle_arg(vehicle), settings)
        _notice_compile()
        validate_measured_cli(list(measured), v, out, current_sign, force, as_json, window_s=window_s,
                              repair=repair, grade_smoothing_m=grade_smoothing_m, ambient_temperature_c=ambient_c,
                              html=html)
        return
    measured_only = [g for g in shown if g not in ("--out", "--force")]
    if measured_only == ["--set"]:
        raise InvalidInputError("--set changes one vehicle: give it with --vehicle PRESET (the preset against its EPA "
                                "reference) or with --vehicle and --measured FILE.csv")
    if measured_only:
        verb, them = ("apply", "them") if len(measured_only) > 1 else ("applies", "it")
        raise InvalidInputError(f"{', '.join(measured_only)} {verb} to measured runs only: give {them} with --vehicle "
                                "and --measured FILE.csv")
    from tractive.cli.studies import validate_cli

    validate_cli(out, force, as_json)


@cli.command("vehicle-schema")
def vehicle_schema_cmd():
    """Print the JSON Schema of the vehicle file (every key, unit and range)."""
    from tractive.vehicle.schema import vehicle_json_schema

    click.echo(json.dumps(vehicle_json_schema(), indent=2))


@cli.command("sweep")
@click.argument("spec_path", metavar="SPEC", type=click.Path(dir_okay=False))
@click.option("--out", required=True, type=click.Path(file_okay=False),
              help="Folder for _sweep.json and part-NNNNN.parquet (one file per chunk; pandas, pyarrow and dask "
                   "read the folder as one dataset).")
@click.option("--scheduler", default=None,
              help="dask.distributed scheduler address (tcp://host:port, or tls://host:port with the --tls options); "
                   "default: local.")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Local worker processes (default: half the cores, each running the compiled kernel on two "
                   "threads; on a 2-core machine that is 1, i.e. this process; at most one a core).")
@click.option("--no-resume", is_flag=True, help="Do not keep the chunks a previous run of this sweep finished.")
@click.option("--force", is_flag=True, help="Replace what the folder holds (another sweep, or this one with --no-resume).")
@click.option("--quiet", is_flag=True, help="No progress line on stderr.")
@click.option("--report", "with_report", is_flag=True, help="Write the report (tables and figures) afterwards.")
@click.option("--html", "html", type=click.Path(dir_okay=False), default=None,
              help="Also write the interactive report (HTML, needs the 'report' extra: plotly) to this file.")
@click.option("--tls-ca-file", type=click.Path(dir_okay=False), default=None,
              help="With --scheduler tls://...: the CA certificate (PEM) that signed the scheduler's certificate.")
@click.option("--tls-cert", type=click.Path(dir_okay=False), default=None,
              help="With --scheduler tls://...: this client's certificate (PEM).")
@click.option("--tls-key", type=click.Path(dir_okay=False), default=None,
              help="With --scheduler tls://...: this client's private key (PEM; may be in --tls-cert's file).")
def sweep_run_cmd(spec_path, out, scheduler, workers, no_resume, force, quiet, with_report, html, tls_ca_file,
                  tls_cert, tls_key):
    """Run the parameter sweep of SPEC (TOML: grid or Monte Carlo, see docs/sweeps.md) into --out, in
    chunks, locally or on a Dask cluster; an interrupted run resumes where it stopped."""
    from tractive.studies.sweep.run import read_sweep_spec, run_sweep

    import os

    if workers is None:
        workers = max(1, (os.cpu_count() or 2) // 2)
    tls = {"tls_ca_file": tls_ca_file, "tls_client_cert": tls_cert, "tls_client_key": tls_key}
    security = None
    if any(v is not None for v in tls.values()):
        if scheduler is None:
            raise InvalidInputError("--tls-ca-file, --tls-cert and --tls-key apply to a dask scheduler: give "
                                    "--scheduler tls://HOST:PORT")
        security = {k: v for k, v in tls.items() if v is not None} | {"require_encryption": True}
    _check_html(html, force, [spec_path], out)
    spec = read_sweep_spec(spec_path)
    _notice_compile(parallel=min(spec.chunk_size, spec.n_variants) >= 64)
    table = run_sweep(spec, out, scheduler=scheduler, progress=not quiet, resume=not no_resume, overwrite=force,
                      workers=workers, security=security)
    click.echo(f"{spec.name}: {spec.n_variants} variants x {len(spec.cycles)} cycles = {len(table)} rows "
               f"in {spec.n_chunks} chunks -> {out}")
    ok = table["consumption_wh_per_km"]
    click.echo(f"  consumption {ok.min():.1f} to {ok.max():.1f} Wh/km; status: "
               + ", ".join(f"{k} {v}" for k, v in table["status"].value_counts().items()))
    if with_report:
        from tractive.studies.sweep.report import sweep_report

        written = sweep_report(out, overwrite=force)["files"]
        click.echo(f"wrote {len(written)} report files to {out}/_report")
    if html is not None:
        from tractive.studies.sweep.report import sweep_html_report

        click.echo(f"wrote report {sweep_html_report(out, html, overwrite=force)}")


@cli.command("sweep-report")
@click.argument("out", metavar="FOLDER", type=click.Path(file_okay=False, exists=True))
@click.option("--no-figures", is_flag=True, help="Tables only.")
@click.option("--force", is_flag=True, help="Replace an existing report.")
def sweep_report_cmd(out, no_figures, force):
    """Tables and figures of a finished sweep FOLDER, into FOLDER/_report."""
    from tractive.studies.sweep.report import sweep_report

    written = sweep_report(out, figures=not no_figures, overwrite=force)["files"]
    click.echo(f"wrote {len(written)} files to {out}/_report")


@cli.command("report")
@click.argument("folders", metavar="DIR...", nargs=-1, required=True, type=click.Path(file_okay=False, exists=True))
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="HTML file to write (default: DIR/report.html, for a sweep DIR/_report/report.html; required "
                   "for a comparison of several folders).")
@click.option("--force", is_flag=True, help="Replace the HTML file if it exists.")
def report_cmd(folders, out, force):
    """Write the interactive HTML report of a saved result folder (simulate, paper or scenario --out;
    range --out; a sweep), or, given several result folders, a comparison of their runs."""
    from pathlib import Path

    from tractive.output.load import folder_kind, read_range, read_result
    from tractive.output.report import comparison_report, range_report, run_report

    kinds = [folder_kind(f) for f in folders]
    if out is not None:  # not one of the files it reads (the writer refuses an existing file without --force)
        from tractive._files import check_report_file

        check_report_file(out, overwrite=True, out_dirs=folders, option="--out")
    if len(folders) > 1:
        if any(k != "run" for k in kinds):
            raise InvalidInputError("a comparison takes result folders of simulate, paper or scenario --out; "
                                    + ", ".join(f"{f} holds a {k}" for f, k in zip(folders, kinds) if k != "run"))
        if out is None:
            raise InvalidInputError("a comparison of several folders needs --out FILE.html")
        comparison_report([read_result(f) for f in folders], out, overwrite=force)
    elif kinds[0] == "sweep":
        from tractive.studies.sweep.report import sweep_html_report

        out = sweep_html_report(folders[0], out, overwrite=force)
    else:
        out = out or str(Path(folders[0]) / "report.html")
        if kinds[0] == "range":
            range_report(read_range(folders[0]), out, overwrite=force)
        else:
            run_report(read_result(folders[0]), out, overwrite=force)
    click.echo(f"wrote report {out}")


@cli.command("sweep-design")
@click.argument("spec_path", metavar="SPEC", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), default=None, help="CSV file of the design (default: stdout).")
@click.option("--force", is_flag=True, help="Replace --out if it exists.")
def sweep_design_cmd(spec_path, out, force):
    """Check SPEC and print its design: one row per variant, one column per parameter."""
    from tractive.studies.sweep.run import read_sweep_spec

    if out is not None:
        from tractive._files import check_not_inputs, check_replaceable

        check_replaceable(out, overwrite=force)  # before the design is made
        check_not_inputs([out], [spec_path])
    design = read_sweep_spec(spec_path).design()
    if out is None:
        click.echo(design.to_csv(index_label="variant", float_format="%.10g"), nl=False)
    else:
        from tractive._files import atomic_write

        atomic_write(out, lambda fh: design.to_csv(fh, index_label="variant", float_format="%.10g"), overwrite=force)


def main(argv=None) -> int:
    """Entry point of the ``tractive`` command; returns the exit status."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args:  # a short usage, not the whole help
        try:
            click.echo(SHORT_USAGE, err=True)
        except OSError:
            pass
        return EXIT_INVALID_INPUT
    if "--debug" in args[1:]:  # accept --debug after the subcommand as well as before it
        args.remove("--debug")
        args.insert(0, "--debug")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a number gone wrong is an error, not warning text
        status = _main(args)
    try:
        sys.stdout.flush()  # here, not at exit: a full or closed output is then a message, not a traceback
    except OSError as exc:
        status = _os_error_status(exc)
        if status is None:
            _silence_stdout()
            _echo_error(f"error: cannot write the output: {exc}")
            status = EXIT_INVALID_INPUT
    return status


def _main(args: list[str]) -> int:
    try:
        rv = cli.main(args=args, prog_name="tractive", standalone_mode=False)
    except click.UsageError as exc:  # an unknown option, a bad choice, a missing option: one line too
        where = exc.ctx.command_path if exc.ctx is not None else "tractive"
        _echo_error(f"error: {exc.format_message()} (see '{where} --help')")
        return exc.exit_code
    except click.ClickException as exc:
        _echo_error(f"error: {exc.format_message()}")
        return exc.exit_code
    except click.exceptions.Abort:
        _echo_error("aborted")
        return EXIT_INTERNAL_ERROR
    except SystemExit as exc:
        from click.utils import PacifyFlushWrapper

        if isinstance(sys.stdout, PacifyFlushWrapper):  # click's answer to a closed output (EPIPE): exit 1
            _silence_stdout()
            return EXIT_OK
        return int(exc.code or 0)
    except OSError as exc:  # writing --help or --version to a full or closed output
        status = _os_error_status(exc)
        if status is None:
            raise
        return status
    return rv if isinstance(rv, int) else EXIT_OK


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
