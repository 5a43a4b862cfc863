"""What the study commands do (calibrate, validate): read the inputs, run the study, print and write.

Kept apart from :mod:`tractive.cli.main` (the click commands) so that each stays short; the
studies themselves (:mod:`tractive.studies`) neither print nor parse options.
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

import click
import numpy as np
import pandas as pd

from tractive._files import (atomic_write, check_not_inputs, check_replaceable, check_report_file, describe_path,
                             jsonable, os_error, prepare_output_dir, write_json)
from tractive.cycles.csv import (DEFAULT_GRADE_SMOOTHING_M, MeasuredRun, check_current_sign, read_measured_csv,
                                 repair_note)
from tractive.errors import InvalidInputError
from tractive.output.figures.measured import measured_energy_png
from tractive.studies.calibrate import (DEFAULT_WINDOW_S, MEASURED_REPORT_FILES, calibrate, energy_traces,
                                        format_measured, format_report, validate_measured)
from tractive.studies.epa import CHARGER_EFFICIENCY, REPORT_FILES, build_report, format_text, write_report_files
from tractive.vehicle.params import Vehicle
from tractive.vehicle.presets import load_vehicle

__all__ = ["calibrate_cli", "validate_measured_cli", "validate_cli"]


def _measured_paths(measured_paths) -> list:
    """``--measured`` as a non-empty list of paths (one path alone is a list of one)."""
    if isinstance(measured_paths, (str, os.PathLike)):
        measured_paths = [measured_paths]
    measured_paths = list(measured_paths or [])
    if not measured_paths:
        raise InvalidInputError("give at least one measured run (--measured FILE.csv)")
    return measured_paths


def _read_runs(measured_paths, current_sign: str, repair: bool, grade_smoothing_m: float | None = None,
               ambient_temperature_c: float | None = None) -> list[MeasuredRun]:
    """Read the ``--measured`` files; say on stderr what was changed or derived in each (repair,
    grade from elevation); give runs without an ambient temperature ``ambient_temperature_c``."""
    smoothing = DEFAULT_GRADE_SMOOTHING_M if grade_smoothing_m is None else grade_smoothing_m
    runs = [read_measured_csv(p, current_sign=current_sign, repair=repair, grade_smoothing_m=smoothing)
            for p in measured_paths]
    for r in runs:
        if (note := repair_note(r.source)) is not None:
            click.echo(note, err=True)
    if ambient_temperature_c is not None:
        for p, r in zip(measured_paths, runs):
            if r.ambient_temperature_c is not None:
                raise InvalidInputError(f"--ambient-temperature sets one temperature for runs without one, but {p} has an "
                                        "ambient_temperature_c column; give one or the other")
        runs = [dataclasses.replace(r, ambient_temperature_c=ambient_temperature_c) for r in runs]
    return runs


def calibrate_cli(measured_paths, base, out, current_sign="discharge-positive", force=False, as_json=False, *,
                  parameters=None, window_s: float = DEFAULT_WINDOW_S, repair: bool = False,
                  grade_smoothing_m: float | None = None, ambient_temperature_c: float | None = None,
                  hvac_first: bool = False, thermal: bool | None = None, priors=None) -> dict:
    """What ``tractive calibrate`` does: read the runs, fit, write the vehicle file, print the report.

    Parameters
    ----------
    measured_paths
        One or more measured CSV files (``--measured``, repeatable).
    base
        Preset name or vehicle TOML file of the base vehicle (``--base``).
    out
        Vehicle TOML file to write (``--out``); an existing file is kept unless ``force``.
    current_sign
        ``'discharge-positive'`` or ``'discharge-negative'`` (``--current-sign``).
    force
        Replace ``out`` if it exists (``--force``).
    as_json
        Print the report as JSON instead of a table (``--json``).
    parameters, window_s
        As for :func:`calibrate`.
    repair
        Clean the files first (:func:`read_measured_csv` ``repair``); what changed is printed on stderr.
    grade_smoothing_m
        Length of road [m] over which ``elevation_m`` is averaged (default: the reader's, 150 m).
    ambient_temperature_c
        Ambient temperature [degC] given to runs without an ``ambient_temperature_c`` column.
    hvac_first
        Fit the HVAC model to the runs' logged HVAC power first (``--hvac-first``; :func:`calibrate`).
    thermal
        Give the base the thermal tables it lacks (``--thermal/--no-thermal``; default: when the runs
        span ambient temperatures; :func:`calibrate`).
    priors
        ``{key: relative sigma}`` (``--prior KEY=SIGMA``; :func:`calibrate`).

    Returns the report (with ``out`` added). Raises :class:`InvalidInputError` (exit status 2)
    for bad input, before any fitting when ``out`` exists without ``force``.
    """
    measured_paths = _measured_paths(measured_paths)
    if out is None:
        raise InvalidInputError("give the vehicle file to write (--out FITTED.toml)")
    out_path = Path(os.fspath(out))
    try:
        if out_path.is_dir():
            raise InvalidInputError(f"--out {describe_path(out_path)} is a folder; give a vehicle file name such as "
                                    "fitted.toml")
        check_replaceable(out_path, overwrite=force)
        if not out_path.parent.exists():
            raise InvalidInputError(f"folder {describe_path(out_path.parent)} of --out does not exist")
        if not os.access(out_path.parent, os.W_OK | os.X_OK):  # found before the fit, not after it
            raise InvalidInputError(f"folder {describe_path(out_path.parent)} of --out is not writable")
    except OSError as exc:
        raise os_error(exc, "write", out_path) from None
    check_not_inputs([out_path], [*measured_paths, *([base] if not isinstance(base, Vehicle) else [])])
    check_current_sign(current_sign)
    vehicle = load_vehicle(base) if not isinstance(base, Vehicle) else base
    runs = _read_runs(measured_paths, current_sign, repair, grade_smoothing_m, ambient_temperature_c)
    result = calibrate(runs, vehicle, parameters=parameters, window_s=window_s, hvac_first=hvac_first, thermal=thermal,
                       priors=priors)
    written = result.vehicle.write_toml(out_path, overwrite=force)
    report = dict(result.report, out=str(written))
    if as_json:
        click.echo(json.dumps(report, indent=2, allow_nan=False, default=_json_default))
    else:
        click.echo(format_report(report))
        click.echo(f"  wrote {written}")
    return report


def validate_measured_cli(measured_paths, vehicle, out=None, current_sign: str = "discharge-positive",
                          force: bool = False, as_json: bool = False, *, window_s: float = DEFAULT_WINDOW_S,
                          repair: bool = False, grade_smoothing_m: float | None = None,
                          ambient_temperature_c: float | None = None, html=None) -> dict:
    """What ``tractive validate --vehicle V --measured F.csv ...`` does: predict every measured run
    with the vehicle (preset name, TOML file or Vehicle), print the errors and, with ``out``, write
    :data:`MEASURED_REPORT_FILES` there (existing files refused unless ``force``); with ``html``,
    the interactive report of the measured runs against their simulation."""
    measured_paths = _measured_paths(measured_paths)
    if vehicle is None:
        raise InvalidInputError("give the vehicle to check against the measured runs (--vehicle PRESET or FILE.toml)")
    check_current_sign(current_sign)
    if html is not None:
        check_report_file(html, overwrite=force, out_dirs=[out],
                          inputs=[*measured_paths, *([vehicle] if not isinstance(vehicle, Vehicle) else [])])
    folder = prepare_output_dir(out, MEASURED_REPORT_FILES, overwrite=force) if out is not None else None
    if folder is not None:
        check_not_inputs([folder / n for n in MEASURED_REPORT_FILES],
                         [*measured_paths, *([vehicle] if not isinstance(vehicle, Vehicle) else [])])
    v = load_vehicle(vehicle) if not isinstance(vehicle, Vehicle) else vehicle
    runs = _read_runs(measured_paths, current_sign, repair, grade_smoothing_m, ambient_temperature_c)
    names = [r.name for r in runs]
    if len(set(names)) < len(names):
        runs = [dataclasses.replace(r, name=f"{r.name} ({i + 1})") for i, r in enumerate(runs)]
    result = validate_measured(v, runs, window_s=window_s)
    written = []
    if folder is not None:
        table = pd.DataFrame(result["runs"])
        written = [atomic_write(folder / MEASURED_REPORT_FILES[0],
                                lambda fh: table.to_csv(fh, index=False, float_format="%.6g"), overwrite=force),
                   write_json(result, folder / MEASURED_REPORT_FILES[1], overwrite=force),
                   measured_energy_png(v.name, [(r.name, *energy_traces(v, r)) for r in runs], result,
                                       folder / MEASURED_REPORT_FILES[2], force)]
    if html is not None:
        from tractive.chain.simulate import simulate
        from tractive.output.report import measured_report

        comparisons = [{"run": r, "simulation": simulate(v, r.cycle, on_limit="continue", name=f"{v.name} on {r.name}"),
                        "energy": energy_traces(v, r), "row": row} for r, row in zip(runs, result["runs"])]
        measured_report(v.name, comparisons, html, statistics=result["statistics"], overwrite=force)
        written.append(Path(html))
    result = dict(result, written=[str(p) for p in written])
    if as_json:
        click.echo(json.dumps(jsonable(result), indent=2))
    else:
        click.echo(format_measured(result))
        if written and out is not None:
            click.echo(f"  wrote {len(written)} files to {out}")
        elif written:  # the report alone
            click.echo(f"  wrote report {html}")
    return result


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def validate_preset_cli(preset: str, vehicle=None, as_json: bool = False) -> list[dict]:
    """Body of ``tractive validate --vehicle PRESET``: the preset (or ``vehicle``, the preset
    changed by ``--set``) against its EPA reference, printed as a table or, with ``as_json``, as a
    JSON list of :func:`~tractive.studies.epa.validate_preset`'s rows; returns those rows."""
    from tractive.studies.epa import format_preset_validation, validate_preset
    from tractive.vehicle.presets import load_vehicle

    frame = validate_preset(preset, vehicle)
    rows = frame.to_dict(orient="records")
    if as_json:
        click.echo(json.dumps(jsonable(rows), indent=2))
    else:
        click.echo(format_preset_validation(frame, (vehicle or load_vehicle(preset)).name
                                            + (" (changed by --set)" if vehicle is not None else "")))
    return rows


def validate_cli(out: str | None = None, force: bool = False, as_json: bool = False) -> dict:
    """Body of ``tractive validate``: run the validation, print it, write the report if ``out``.

    Prints a text table (or, with ``as_json``, the content of validation.json plus the files
    written) on stdout and returns that same mapping. With ``out`` the four report files are
    written there; existing files are refused (:class:`InvalidInputError`, exit status 2) unless
    ``force``.
    """
    folder = prepare_output_dir(out, REPORT_FILES, overwrite=force) if out is not None else None
    frame, consumption, summary = build_report(CHARGER_EFFICIENCY)
    written = []
    if folder is not None:
        written = write_report_files(folder, frame, consumption, summary, force, CHARGER_EFFICIENCY, atomic_write, write_json)
    result = dict(summary, written=[str(p) for p in written])
    if as_json:
        click.echo(json.dumps(jsonable(result), indent=2))
    else:
        click.echo(format_text(frame, consumption, summary))
        if written:
            click.echo(f"wrote {len(written)} files to {out}")
    return result
