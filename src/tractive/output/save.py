"""Saving a result: summary, ledger, time series, parameters and figures into one folder.

:func:`save_result` writes the whole set as one transaction (:func:`tractive._files.output_set`):
into a staging folder first, then moved into place, so a reader (and a rerun) finds all of a
result or none of it, and a second run saving into the same folder at the same time is refused.
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

from tractive._files import atomic_write, check_finite_table, describe_path, jsonable, output_set, write_json
from tractive.errors import InvalidInputError
from tractive.output.figures.paper import every_figure_name, figure_names

__all__ = ["write_timeseries", "save_result", "RESULT_FILES"]

#: Files written by :func:`save_result` (figures come in addition).
RESULT_FILES = ("summary.json", "ledger.csv", "timeseries.csv", "parameters.json")


def write_timeseries(frame: pd.DataFrame, path, *, overwrite: bool = False, fmt: str = "csv") -> Path:
    """Write a time-series table as CSV or Parquet, atomically."""
    if fmt == "csv":
        return atomic_write(path, lambda fh: frame.to_csv(fh, index=False, float_format="%.10g"), overwrite=overwrite)
    if fmt == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise InvalidInputError(
                "Parquet output needs pyarrow: pip install 'tractive[parquet]'"
            ) from None
        return atomic_write(path, lambda fh: frame.to_parquet(fh, index=False), overwrite=overwrite, mode="wb")
    raise InvalidInputError(f"unknown output format {fmt!r}; allowed: csv, parquet")


def save_result(result, out_dir, *, overwrite: bool = False, figures: bool = True, fmt: str = "csv",
                inputs=()) -> list[Path]:
    """Write a result's summary, ledger, time series, parameters and figures into ``out_dir``.

    All or nothing: the files are written into a staging folder and moved into ``out_dir`` only
    when every one is complete; the folder is locked meanwhile.

    Parameters
    ----------
    inputs
        Paths of the files the run read; a result file that is one of them is refused.

    Raises
    ------
    InvalidInputError
        If a file is there and ``overwrite`` is false, or is anything but a regular file, if one
        is an input, if another run is writing into the folder, if a value to be written is not
        finite, or if the files cannot be written (then nothing of them is left).
    """
    if fmt not in ("csv", "parquet"):
        raise InvalidInputError(f"unknown output format {fmt!r}; allowed: csv, parquet")
    series = "timeseries.parquet" if fmt == "parquet" else "timeseries.csv"
    files = [n if n != "timeseries.csv" else series for n in RESULT_FILES]
    names = files + (figure_names(result) if figures else [])
    # files of an earlier result that this one would not replace (the other time-series format, the
    # figures with figures=False, the figures of another kind of run: simulate's beside paper's): the
    # folder would mix two runs, and a report read the stale series or figures
    others = [n for n in (*RESULT_FILES, "timeseries.parquet", *every_figure_name()) if n not in names]
    stale = [n for n in others if os.path.lexists(os.path.join(os.fspath(out_dir), n))]
    if stale:
        raise InvalidInputError(f"{describe_path(out_dir)} holds {', '.join(stale)} of an earlier result, which this "
                                "run would not replace (another --format, --no-figures, or another kind of run: "
                                "simulate writes other figures than paper and scenario); remove them or choose "
                                "another folder")
    # every number checked before anything is written
    jsonable(result.summary, "summary")
    jsonable(result.parameters, "parameters")
    ledger = result.ledger.to_frame()
    check_finite_table(ledger, "ledger.csv")
    check_finite_table(result.timeseries, series, empty_columns_ok=True)  # the temperature of a model it lacks
    with output_set(out_dir, names, overwrite=overwrite, inputs=inputs) as stage:
        written = [
            write_json(result.summary, stage / "summary.json"),
            atomic_write(stage / "ledger.csv", lambda fh: ledger.to_csv(fh, index=False)),
            write_timeseries(result.timeseries, stage / series, fmt=fmt),
            write_json(result.parameters, stage / "parameters.json"),
        ]
        if figures:
            written += result.plot(stage)
    out = Path(out_dir)
    return [out / p.name for p in written]
