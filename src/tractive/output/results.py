"""Result objects: the energy ledger and the drivetrain simulation result.

A result holds the sampled time series, an energy ledger in which every power that matters has
its energy integral, and a summary of scalar figures. Writing files and drawing figures is
delegated to :mod:`tractive._files` and :mod:`tractive.output.figures.paper`; nothing here computes physics.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from tractive._checks import keyword_hints, printable, suggest
from tractive.errors import InvalidInputError

__all__ = ["UnknownKeyError", "Summary", "LedgerEntry", "EnergyLedger", "Result", "DrivetrainResult", "SimulationResult", "MODES", "TIMESERIES_COLUMNS"]

class UnknownKeyError(InvalidInputError, KeyError):
    """A column or ledger entry a result does not have: an :class:`~tractive.errors.InvalidInputError`
    naming the nearest key and the ones there are, and a :class:`KeyError` as any lookup's."""

    def __str__(self) -> str:  # a KeyError would show its message in quotes
        return str(self.args[0]) if self.args else ""


def unknown_key(what: str, key, keys) -> UnknownKeyError:
    """The error for ``key``, not among ``keys`` (named ``what``: 'column', 'ledger entry')."""
    keys = [str(k) for k in keys]
    return UnknownKeyError(f"no {what} {printable(repr(key))}{suggest(key, keys)}; there are: {', '.join(keys)}")


class Summary(dict):
    """A result's summary: a plain ``dict`` whose lookup of a key it lacks raises
    :class:`UnknownKeyError` (a ``KeyError``) naming the nearest key (``.get`` is unchanged)."""

    def __missing__(self, key):
        raise unknown_key("summary key", key, self)


#: Operating-mode labels of each sample (four-quadrant operation, see :func:`tractive.paper.drivetrain.operating_mode`).
MODES = ("motoring", "regenerating", "idle")


@dataclass(frozen=True)
class LedgerEntry:
    """One line of an energy ledger.

    ``side`` is ``'supply'`` (energy entering the balance), ``'use'`` (energy leaving it: work,
    losses, storage) or ``'info'`` (an intermediate figure shown for reference and not summed).
    """

    key: str
    energy_j: float
    side: str
    description: str


@dataclass(frozen=True)
class EnergyLedger:
    """Energy ledger of a run: supplies, uses and the residual of the balance between them.

    ``residual_j = sum(supply) - sum(use)``; for a physically consistent run it is zero up to
    rounding and the quadrature of the sampled powers.
    """

    entries: tuple[LedgerEntry, ...]

    def __post_init__(self) -> None:
        for e in self.entries:
            if e.side not in ("supply", "use", "info"):
                raise InvalidInputError(f"ledger entry {e.key}: side must be supply, use or info, got {e.side!r}")

    def __getitem__(self, key: str) -> float:
        """The energy of the entry ``key`` [J]; an unknown key raises :class:`UnknownKeyError` (a
        ``KeyError``) naming the nearest entry."""
        for e in self.entries:
            if e.key == key:
                return e.energy_j
        raise unknown_key("ledger entry", key, [e.key for e in self.entries])

    @property
    def supply_j(self) -> float:
        """Sum of the supply entries [J]."""
        return float(sum(e.energy_j for e in self.entries if e.side == "supply"))

    @property
    def use_j(self) -> float:
        """Sum of the use entries [J]."""
        return float(sum(e.energy_j for e in self.entries if e.side == "use"))

    @property
    def residual_j(self) -> float:
        """Balance residual ``supply - use`` [J]."""
        return self.supply_j - self.use_j

    @property
    def throughput_j(self) -> float:
        """Sum of the magnitudes of the balance entries [J], the scale against which the residual is judged."""
        return float(sum(abs(e.energy_j) for e in self.entries if e.side != "info"))

    def as_dict(self) -> dict[str, float]:
        """Mapping of every entry key to its energy [J], plus ``energy_balance_residual_j``."""
        out = {e.key: float(e.energy_j) for e in self.entries}
        out["energy_balance_residual_j"] = self.residual_j
        return out

    def to_frame(self) -> pd.DataFrame:
        """The ledger as a table: key, side, energy_j, energy_kwh, description."""
        rows = [(e.key, e.side, e.energy_j, e.energy_j / 3.6e6, e.description) for e in self.entries]
        rows.append(("energy_balance_residual_j", "residual", self.residual_j, self.residual_j / 3.6e6,
                     "supply minus use"))
        return pd.DataFrame(rows, columns=["key", "side", "energy_j", "energy_kwh", "description"])


#: Columns of :attr:`DrivetrainResult.timeseries`: name -> (unit, description).
TIMESERIES_COLUMNS: dict[str, tuple[str, str]] = {
    "time_s": ("s", "Sample time"),
    "motor_speed_rad_per_s": ("rad/s", "Motor shaft speed demand (positive forward)"),
    "motor_torque_n_m": ("N m", "Motor torque demand (positive forward; negative with positive speed = regeneration)"),
    "motor_shaft_power_w": ("W", "Shaft power T*omega (positive motoring, negative regenerating)"),
    "motor_voltage_v": ("V", "Motor terminal voltage V_H = converter high-side voltage, eq. 11"),
    "motor_current_a": ("A", "Motor armature current I_H = converter high-side current, eq. 9"),
    "motor_back_emf_v": ("V", "Motor back-EMF Km*omega, eq. 10"),
    "converter_gain": ("-", "Converter gain K from the PI loop, eq. 16"),
    "converter_gain_exact": ("-", "Converter gain K* from the closed form (docs/model.md)"),
    "battery_voltage_v": ("V", "Battery terminal voltage V_L = V_H / K, eq. 12"),
    "battery_current_a": ("A", "Battery current I_L = K I_H, eq. 13 (positive on discharge)"),
    "battery_emf_v": ("V", "Battery EMF E_B (actual)"),
    "battery_emf_calculated_v": ("V", "EMF implied by the converter's low side, V_L + I_L R_B, eq. 15"),
    "battery_voltage_error_v": ("V", "Battery-voltage error E_calc - E_B (Fig. 7 sign; positive: K too small)"),
    "battery_power_w": ("W", "Battery terminal power V_L I_L (positive on discharge)"),
    "soc": ("-", "State of charge by coulomb counting (0-1)"),
    "mode": ("-", "Operating mode: motoring, regenerating or idle"),
    "quadrant": ("-", "Speed-torque quadrant: 1 (+w,+T), 2 (+w,-T), 3 (-w,-T), 4 (-w,+T), 0 when speed or torque is 0"),
}


@dataclass(frozen=True)
class Result:
    """A run's time series, energy ledger and summary, with writers and figures.

    Attributes
    ----------
    timeseries
        One row per sample, SI columns (see the docs for every column).
    ledger
        :class:`EnergyLedger` of the run.
    summary
        Scalar figures (SI units, energies in J); see the docs for every key.
    name
        Name of the run.
    parameters
        The parameters of the run as a nested mapping (written beside the results).
    """

    timeseries: pd.DataFrame
    ledger: EnergyLedger
    summary: dict[str, Any]
    name: str = "run"
    parameters: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if isinstance(self.summary, dict) and not isinstance(self.summary, Summary):
            object.__setattr__(self, "summary", Summary(self.summary))

    @keyword_hints
    def to_csv(self, path, *, overwrite: bool = False) -> None:
        """Write the time series to CSV (refuses to replace an existing file unless ``overwrite``)."""
        from tractive.output.save import write_timeseries

        write_timeseries(self.timeseries, path, overwrite=overwrite)

    @keyword_hints
    def to_parquet(self, path, *, overwrite: bool = False) -> None:
        """Write the time series to Parquet (needs the ``parquet`` extra: pyarrow)."""
        from tractive.output.save import write_timeseries

        write_timeseries(self.timeseries, path, overwrite=overwrite, fmt="parquet")

    @keyword_hints
    def save(self, out_dir, *, overwrite: bool = False, figures: bool = True, fmt: str = "csv", inputs=()) -> list:
        """Write summary.json, ledger.csv, the time series and (optionally) the figures to ``out_dir``,
        all or none of them (:func:`tractive.output.save.save_result`)."""
        from tractive.output.save import save_result

        return save_result(self, out_dir, overwrite=overwrite, figures=figures, fmt=fmt, inputs=inputs)

    @keyword_hints
    def plot(self, out_dir=None, *, overwrite: bool = False):
        """The figures of this run.

        Without ``out_dir``: a mapping of figure name to :class:`matplotlib.figure.Figure`, made
        outside pyplot (the caller's backend is left alone; in a notebook, show one by leaving it
        as a cell's value). With ``out_dir``: the figures written there as PNG files (existing
        files refused unless ``overwrite``), and the paths written are returned.
        """
        if out_dir is None:
            from tractive.output.figures.paper import result_figures

            return result_figures(self)
        from tractive.output.figures.paper import plot_result

        return plot_result(self, out_dir, overwrite=overwrite)

    def _headline(self) -> list[tuple[str, str]]:
        """A few figures of the run, formatted, for its repr and notebook summary."""
        s = self.summary
        out = [("samples", f"{len(self.timeseries):,}"), ("duration", f"{s.get('duration_s', float('nan')):g} s")]
        if "distance_m" in s:
            out.append(("distance", f"{s['distance_m'] / 1e3:.3f} km"))
        if s.get("consumption_wh_per_km") is not None:
            out.append(("consumption", f"{s['consumption_wh_per_km']:.1f} Wh/km"))
        if "battery_terminal_energy_j" in s:
            out.append(("battery terminal energy", f"{s['battery_terminal_energy_j'] / 3.6e6:.4f} kWh"))
        if "soc_start" in s and "soc_end" in s:
            out.append(("SOC", f"{s['soc_start']:.4f} -> {s['soc_end']:.4f}"))
        if s.get("trace_miss_s"):
            out.append(("off the trace", f"{s['trace_miss_s']:.0f} s"))
        return out

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}: " + ", ".join(f"{k} {v}" for k, v in self._headline()) + ")"

    def _repr_html_(self) -> str:
        import html

        rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in self._headline())
        ledger = "".join(f"<tr><td><code>{html.escape(e.key)}</code></td><td>{e.side}</td>"
                         f"<td style='text-align:right'>{e.energy_j / 3.6e6:+.4f}</td></tr>" for e in self.ledger.entries)
        return (f"<div><b>{html.escape(type(self).__name__)}</b> {html.escape(self.name)}"
                f"<table>{rows}</table><details><summary>energy ledger [kWh]</summary><table>{ledger}"
                f"<tr><td>balance residual</td><td></td><td style='text-align:right'>{self.ledger.residual_j / 3.6e6:+.2e}"
                f"</td></tr></table></details><p><small>.timeseries ({len(self.timeseries.columns)} columns), .ledger, "
                f".summary ({len(self.summary)} keys), .plot(), .save(folder)</small></p></div>")

    def column(self, name: str) -> np.ndarray:
        """One time-series column as a numpy array; an unknown name raises :class:`UnknownKeyError`
        (a ``KeyError``) naming the nearest column and listing them."""
        if not isinstance(name, str) or name not in self.timeseries.columns:
            raise unknown_key("column", name, self.timeseries.columns)
        return self.timeseries[name].to_numpy()


class DrivetrainResult(Result):
    """Result of a drivetrain run driven by motor speed and torque demand (the paper's model);
    columns as in :data:`TIMESERIES_COLUMNS`."""


class SimulationResult(Result):
    """Result of a vehicle over a drive cycle (the backward chain of :mod:`tractive.chain.simulate`)."""
