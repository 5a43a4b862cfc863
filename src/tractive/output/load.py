"""Reading back what the commands saved: a result folder (``simulate``/``paper --out``) or a range folder.

:func:`read_result` rebuilds a :class:`~tractive.output.results.SimulationResult` or
:class:`~tractive.output.results.DrivetrainResult` from ``summary.json``, ``ledger.csv``,
``timeseries.csv`` (or ``.parquet``) and ``parameters.json``; :func:`read_range` a range estimate
from ``range.json`` and ``soc_trace.csv``. :func:`folder_kind` tells which a folder holds.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from tractive._files import as_path
from tractive.errors import InvalidInputError
from tractive.output.results import (MODES, TIMESERIES_COLUMNS, DrivetrainResult, EnergyLedger, LedgerEntry,
                                     SimulationResult, Summary)

__all__ = ["read_result", "read_range", "folder_kind", "SavedRange", "SWEEP_MANIFESTS", "RUN_COLUMNS"]

#: Manifest names of a sweep folder (the current one first, then the one of older folders).
SWEEP_MANIFESTS = ("_sweep.json", "sweep.json")


@dataclass(frozen=True)
class SavedRange:
    """A range estimate read from its folder: ``summary`` and ``soc_trace`` (no full simulation)."""

    summary: dict
    soc_trace: pd.DataFrame
    simulation: None = None


#: Columns of a saved time series that are not floats (every other one is read back as float64).
_WHOLE_COLUMNS = {"gear": "int64", "quadrant": "int8"}
_TEXT_COLUMNS = ("mode", "trace_miss", "limit")
#: Columns a saved run's time series must hold (what the reports and the readers of a run use).
RUN_COLUMNS = ("time_s", "speed_m_per_s", "cycle_speed_m_per_s", "grade_rad", "distance_m", "wheel_power_w",
               "friction_brake_power_w", "transmission_loss_w", "motor_speed_rad_per_s", "motor_torque_n_m",
               "motor_shaft_power_w", "motor_electrical_power_w", "motor_loss_w", "converter_loss_w", "aux_power_w",
               "battery_power_w", "battery_current_a", "battery_voltage_v", "battery_emf_v",
               "battery_internal_loss_w", "soc", "mode")


def folder_kind(folder) -> str:
    """``'run'``, ``'range'`` or ``'sweep'``: what a saved folder holds (by its files)."""
    p = as_path(folder, "result folder")
    if not p.is_dir():
        raise InvalidInputError(f"{p} is not a folder")
    if any((p / m).is_file() for m in SWEEP_MANIFESTS):
        return "sweep"
    if (p / "range.json").is_file():
        return "range"
    if (p / "summary.json").is_file():
        return "run"
    raise InvalidInputError(f"{p} holds no saved result: expected summary.json (simulate, paper, scenario --out), "
                            "range.json (range --out) or _sweep.json (sweep --out)")


def _json(path: Path) -> dict:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidInputError(f"{path} is missing") from None
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"cannot read {path}: {exc}") from None
    if not isinstance(data, dict):
        raise InvalidInputError(f"{path} is not a tractive summary: it holds a JSON {type(data).__name__}, not an object")
    return data


def _table(path: Path, required, what: str) -> pd.DataFrame:
    """A saved CSV table, refused when it is empty, cut short or lacks one of ``required``."""
    try:
        frame = pd.read_csv(path)
    except FileNotFoundError:
        raise InvalidInputError(f"{path} is missing") from None
    except pd.errors.EmptyDataError:
        raise InvalidInputError(f"{path} is empty: the {what} was not saved completely; save it again") from None
    except (OSError, ValueError, UnicodeDecodeError) as exc:  # ParserError is a ValueError
        raise InvalidInputError(f"cannot read {path}: {' '.join(str(exc).split())}") from None
    return _checked_frame(frame, path, required, what)


def _checked_frame(frame: pd.DataFrame, path: Path, required, what: str) -> pd.DataFrame:
    missing = [c for c in required if c not in frame.columns]
    if missing:
        raise InvalidInputError(f"{path} lacks the column(s) {', '.join(missing)}: not a complete tractive {what}")
    if frame.empty:
        raise InvalidInputError(f"{path} holds no rows: the {what} was not saved completely; save it again")
    for name in frame.columns:  # a row cut short leaves empty cells (a column empty throughout is a model's
        column = frame[name]     # temperature the vehicle lacks)
        if name in _TEXT_COLUMNS or not column.isna().any() or column.isna().all():
            continue
        row = int(column.isna().to_numpy().argmax())
        raise InvalidInputError(f"{path}: {name} is empty at row {row + 1} of {len(frame)}: the file is cut short or "
                                f"edited; save the {what} again")
    return frame


def _as_saved(ts: pd.DataFrame) -> pd.DataFrame:
    """The dtypes the result had: CSV reads a float column of whole numbers (time, a zero grade) as integers."""
    for name in ts.columns:
        kind = ts[name].dtype.kind
        if name in _WHOLE_COLUMNS:
            if kind in "iuf":
                ts[name] = ts[name].astype(_WHOLE_COLUMNS[name])
        elif kind in "iu":
            ts[name] = ts[name].astype("float64")
    return ts


def read_result(folder):
    """The result saved in ``folder`` by :meth:`~tractive.output.results.Result.save`.

    Raises
    ------
    InvalidInputError
        If a file is missing, unreadable, empty or cut short (a row with empty cells, a time
        series shorter than the summary's duration, a ledger that no longer balances), or lacks
        a column of the result.
    """
    p = as_path(folder, "result folder")
    summary = _json(p / "summary.json")
    parameters = _json(p / "parameters.json") if (p / "parameters.json").is_file() else {}
    cls = DrivetrainResult if "scenario" in summary else SimulationResult
    required = RUN_COLUMNS if cls is SimulationResult else tuple(TIMESERIES_COLUMNS)
    if (p / "timeseries.parquet").is_file():
        try:
            ts = pd.read_parquet(p / "timeseries.parquet")
        except ImportError:
            raise InvalidInputError("reading timeseries.parquet needs pyarrow: pip install 'tractive[parquet]'") from None
        except (OSError, ValueError) as exc:  # a truncated or foreign file (pyarrow's errors are these)
            raise InvalidInputError(f"cannot read {p / 'timeseries.parquet'}: {' '.join(str(exc).split())}") from None
        ts = _checked_frame(ts, p / "timeseries.parquet", required, "time series")
    elif (p / "timeseries.csv").is_file():
        ts = _as_saved(_table(p / "timeseries.csv", required, "time series"))
    else:
        raise InvalidInputError(f"{p} holds no timeseries.csv or timeseries.parquet")
    name = "timeseries.parquet" if (p / "timeseries.parquet").is_file() else "timeseries.csv"
    duration = summary.get("duration_s")
    if isinstance(duration, (int, float)) and not isinstance(duration, bool):
        span = float(ts["time_s"].iloc[-1] - ts["time_s"].iloc[0])
        if not math.isclose(span, float(duration), rel_tol=1e-8, abs_tol=1e-6):
            raise InvalidInputError(f"{p / name} spans {span:g} s but summary.json says the run lasted {duration:g} s: "
                                    "the time series is cut short or belongs to another run; save the result again")
    if "mode" in ts:
        ts["mode"] = pd.Categorical(ts["mode"].astype(str), categories=list(MODES))
    table = _table(p / "ledger.csv", ("key", "side", "energy_j"), "ledger")
    try:
        entries = tuple(LedgerEntry(str(r.key), float(r.energy_j), str(r.side),
                                    "" if pd.isna(getattr(r, "description", None)) else str(r.description))
                        for r in table.itertuples() if r.side != "residual")
        ledger = EnergyLedger(entries)
    except (AttributeError, TypeError, ValueError) as exc:
        raise InvalidInputError(f"cannot read {p / 'ledger.csv'}: {exc}") from None
    saved = table.loc[table["side"] == "residual", "energy_j"]
    if len(saved) and not math.isclose(ledger.residual_j, float(saved.iloc[0]), rel_tol=0.0,
                                       abs_tol=1e-9 * max(ledger.throughput_j, 1.0)):
        raise InvalidInputError(f"{p / 'ledger.csv'} no longer balances as it was saved (residual {ledger.residual_j:g} J "
                                f"against {float(saved.iloc[0]):g} J): a row is missing or edited; save the result again")
    name = summary.get("scenario") if cls is DrivetrainResult else f"{summary.get('vehicle')} on {summary.get('cycle')}"
    return cls(timeseries=ts, ledger=ledger, summary=summary, name=str(name), parameters=parameters)


def read_range(folder) -> SavedRange:
    """The range estimate saved in ``folder`` by ``tractive range --out``.

    Raises
    ------
    InvalidInputError
        If ``range.json`` or ``soc_trace.csv`` is missing, unreadable, empty or cut short.
    """
    p = as_path(folder, "range folder")
    summary = _json(p / "range.json")
    trace = _as_saved(_table(p / "soc_trace.csv", ("time_s", "distance_m", "soc"), "range estimate"))
    end = summary.get("time_s")
    t = trace["time_s"].to_numpy(dtype=float)
    step = float(np.max(np.diff(t))) if t.size > 1 else 0.0
    if isinstance(end, (int, float)) and not isinstance(end, bool) and not float(end) - t[-1] <= step * (1 + 1e-9):
        # the trace holds every sample up to the end of range: its last is within one step of it
        raise InvalidInputError(f"{p / 'soc_trace.csv'} ends at t = {t[-1]:g} s but range.json's range ends at "
                                f"{float(end):g} s: the trace is cut short; save the range again")
    return SavedRange(summary=Summary(summary), soc_trace=trace)
