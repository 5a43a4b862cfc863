"""Tables and figures of a finished sweep (see :mod:`tractive.studies.sweep.run` and ``docs/sweeps.md``).

:func:`sweep_report` reads a sweep folder and writes into ``<out_dir>/_report/``:

- a grid: ``grid_<parameter>.csv`` (per cycle and value of the parameter: mean, min and max of the
  consumption and of the range over all the other parameters) and ``grid_<parameter>.png``; with
  two or more parameters also ``grid_heatmap.png`` (mean consumption and range over the first two,
  on the first cycle);
- a Monte Carlo design: ``mc_percentiles.csv`` (per cycle: mean, std and the 5/25/50/75/95th
  percentiles of consumption and range), ``mc_sensitivity.csv`` (standardised regression
  coefficients of consumption and of range on every parameter, ranked, with the R^2 of the linear fit),
  ``mc_tornado.png`` and ``mc_consumption.png`` (histograms).

A sweep whose vehicle ran its HVAC, or that varies the ambient temperature, the cabin or the HVAC,
reports the HVAC energy per km (``hvac_energy_wh_per_km``) as a third metric in all of these.

The range is the shortcut of :mod:`tractive.chain.range`: the variant's usable battery energy (the base
vehicle's, scaled with ``battery.capacity_ah``) over its consumption on one cycle. Rows without a
consumption (no distance) are left out of the statistics.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from tractive.chain.pack import VARIABLE_CHOICES
from tractive.errors import InvalidInputError
from tractive._checks import keyword_hints
from tractive._checks import check_flag
from tractive._files import as_path, atomic_write, prepare_output_dir
from tractive.output.figures.common import figures as figure_factory
from tractive.output.figures.common import save_png
from tractive.output.report import SWEEP_METRIC_LABELS
from tractive.studies.sweep.run import read_manifest, read_sweep_table
from tractive.vehicle.schema import parameter_unit, parameter_units

__all__ = ["sweep_report", "sweep_html_report", "standardised_regression_coefficients", "REPORT_DIR", "HTML_REPORT"]

#: Folder of a sweep's report, beside its part files (``_``-prefixed: readers of the dataset skip it).
REPORT_DIR = "_report"
#: File name of the interactive report in :data:`REPORT_DIR`.
HTML_REPORT = "report.html"
_PERCENTILES = (5, 25, 50, 75, 95)
_METRICS = ("consumption_wh_per_km", "range_km")
#: HVAC electrical energy per km [Wh/km], a metric of sweeps of vehicles with a cabin and HVAC.
HVAC_METRIC = "hvac_energy_wh_per_km"
_THERMAL_PREFIXES = ("ambient.temperature_k", "cabin.", "hvac.")


def standardised_regression_coefficients(x: pd.DataFrame, y) -> tuple[pd.Series, float]:
    """SRCs of ``y`` on the columns of ``x`` (least squares on standardised data) and the fit's R^2.

    A column that does not vary gets 0. For a near-linear model ``sum(src**2)`` is close to R^2.
    """
    y = np.asarray(y, dtype=float)
    xs = x.to_numpy(dtype=float)
    sx, sy = xs.std(axis=0), y.std()
    if sy == 0 or len(y) < 2:
        return pd.Series(0.0, index=x.columns), float("nan")
    keep = sx > 0
    z = (xs[:, keep] - xs[:, keep].mean(axis=0)) / sx[keep]
    zy = (y - y.mean()) / sy
    coef, *_ = np.linalg.lstsq(z, zy, rcond=None)
    src = np.zeros(xs.shape[1])
    src[keep] = coef
    r2 = 1.0 - float(np.sum((zy - z @ coef) ** 2)) / float(np.sum(zy ** 2))
    return pd.Series(src, index=x.columns), r2


def sobol_indices(y, samples: int, n_parameters: int) -> tuple[np.ndarray, np.ndarray]:
    """First- and total-order Sobol indices from a ``saltelli`` design's outputs.

    ``y`` holds the model output in design order: A (``samples`` rows), B, then A with column i
    from B for each parameter i. First order (Saltelli et al. 2010):
    ``S_i = mean(f_B (f_ABi - f_A)) / V``; total order (Jansen 1999):
    ``ST_i = mean((f_A - f_ABi)^2) / (2 V)``, with ``V`` the variance of f over A and B.
    """
    y = np.asarray(y, dtype=float)
    n, d = samples, n_parameters
    if y.size != n * (d + 2):
        raise InvalidInputError(f"a saltelli design of {n} samples and {d} parameters has {n * (d + 2)} outputs, got {y.size}")
    f_a, f_b = y[:n], y[n:2 * n]
    var = float(np.var(np.concatenate([f_a, f_b]), ddof=1))
    if var == 0.0:
        return np.zeros(d), np.zeros(d)
    first, total = np.empty(d), np.empty(d)
    for i in range(d):
        f_abi = y[(2 + i) * n:(3 + i) * n]
        first[i] = np.mean(f_b * (f_abi - f_a)) / var
        total[i] = 0.5 * np.mean((f_a - f_abi) ** 2) / var
    return first, total


def _sobol(table: pd.DataFrame, params: list[str], spec: dict, out: Path, figures: bool, overwrite: bool,
           name: str = "sweep") -> tuple[list, pd.DataFrame]:
    samples = int(spec["monte_carlo"]["samples"])
    rows = []
    for cycle, part in table.groupby("cycle", sort=False):
        part = part.sort_values("variant")
        for m in _METRICS:
            y = part[m].to_numpy(dtype=float)
            if y.size != samples * (len(params) + 2) or not np.all(np.isfinite(y)):
                continue  # a variant without a figure (it could not run the cycle): no indices
            first, total = sobol_indices(y, samples, len(params))
            rows += [{"cycle": cycle, "metric": m, "parameter": p, "first_order": float(s1), "total_order": float(st)}
                     for p, s1, st in zip(params, first, total)]
    frame = pd.DataFrame(rows, columns=["cycle", "metric", "parameter", "first_order", "total_order"])
    files = [_save_csv(frame, out / "mc_sobol.csv", overwrite)]
    if figures and not frame.empty:
        plt = figure_factory
        groups = list(frame.groupby(["metric", "cycle"], sort=False))
        fig, axes = plt.subplots(1, len(groups), figsize=(5 * len(groups), 0.45 * len(params) + 2.2),
                                 layout="constrained", squeeze=False)
        for ax, ((m, cycle), g) in zip(axes[0], groups):
            y = np.arange(len(g))
            ax.barh(y - 0.2, g["first_order"], height=0.4, label="first order")
            ax.barh(y + 0.2, g["total_order"], height=0.4, label="total order")
            ax.set_yticks(y, g["parameter"])
            ax.set_xlabel("Sobol index [-]")
            ax.set_title(f"{m} on {cycle}")
            ax.legend(fontsize=8)
        fig.suptitle(f"{name}: Sobol indices")
        files.append(_save_fig(fig, out / "mc_sobol.png", overwrite))
    return files, frame


def _save_fig(fig, path: Path, overwrite: bool) -> Path:
    return save_png(fig, path, overwrite, dpi=110)


def _save_csv(frame: pd.DataFrame, path: Path, overwrite: bool) -> Path:
    return atomic_write(path, lambda fh: frame.to_csv(fh, index=False, float_format="%.8g"), overwrite=overwrite)


def _axis(key: str) -> str:
    """Axis label of a parameter: its key and its unit from the parameter declarations (a choice:
    its numbers and names)."""
    if key in VARIABLE_CHOICES:
        return f"{key} ({', '.join(f'{i} = {c}' for i, c in enumerate(VARIABLE_CHOICES[key]))})"
    return f"{key} [{parameter_unit(key) or '-'}]"


def _choice_ticks(ax, key: str, axis: str = "x") -> None:
    """Ticks of a choice parameter's axis at its numbers, named."""
    if key in VARIABLE_CHOICES:
        names = VARIABLE_CHOICES[key]
        (ax.set_xticks if axis == "x" else ax.set_yticks)(range(len(names)), names)


def _metrics(table: pd.DataFrame, params: list[str]) -> tuple[str, ...]:
    """The metrics of a report: consumption and range, and the HVAC energy per km when the sweep's
    vehicle ran its HVAC or the design varies the ambient temperature, the cabin or the HVAC."""
    if HVAC_METRIC in table and ((table[HVAC_METRIC] != 0).any() or any(p.startswith(_THERMAL_PREFIXES) for p in params)):
        return _METRICS + (HVAC_METRIC,)
    return _METRICS


def _safe(name: str) -> str:
    return name.replace(".", "_")


def _with_range(table: pd.DataFrame, manifest: dict) -> pd.DataFrame:
    energy = float(manifest.get("base_usable_energy_j", float("nan")))
    capacity = float(manifest.get("base_capacity_ah", float("nan")))
    scale = table["battery.capacity_ah"] / capacity if "battery.capacity_ah" in table else 1.0
    with np.errstate(divide="ignore", invalid="ignore"):
        rng = energy * scale / 3.6e3 / table["consumption_wh_per_km"]
    table = table.assign(range_km=np.where(table["consumption_wh_per_km"] > 0, rng, np.nan))
    if "hvac_energy_j" in table:  # (part files of older versions have no HVAC column)
        with np.errstate(divide="ignore", invalid="ignore"):
            per_km = table["hvac_energy_j"] / 3.6e3 / (table["distance_m"] / 1e3)
        table = table.assign(**{HVAC_METRIC: np.where(table["distance_m"] > 0, per_km, np.nan)})
    return table[np.isfinite(table["consumption_wh_per_km"])]


def _grid_tables(table: pd.DataFrame, params: list[str], metrics=_METRICS) -> dict:
    """Per parameter: per cycle and value, mean, min and max of each metric over the other parameters
    (a choice parameter's number followed by its name, ``hvac.heater_name``)."""
    tables = {}
    for p in params:
        g = table.groupby(["cycle", p], sort=True)[list(metrics)].agg(["mean", "min", "max"])
        g.columns = [f"{m}_{s}" for m, s in g.columns]
        g = g.reset_index()
        if p in VARIABLE_CHOICES:
            g.insert(2, f"{p}_name", [VARIABLE_CHOICES[p][int(v)] for v in g[p]])
        tables[p] = g
    return tables


def _grid(table: pd.DataFrame, params: list[str], out: Path, figures: bool, overwrite: bool,
          name: str = "sweep") -> tuple[list, dict]:
    metrics = _metrics(table, params)
    tables = _grid_tables(table, params, metrics)
    files = [_save_csv(g, out / f"grid_{_safe(p)}.csv", overwrite) for p, g in tables.items()]
    if not figures:
        return files, tables
    plt = figure_factory
    what = "consumption, range and HVAC energy" if HVAC_METRIC in metrics else "consumption and range"
    for p, g in tables.items():
        fig, axes = plt.subplots(1, len(metrics), figsize=(5 * len(metrics), 4), layout="constrained")
        for cycle, part in g.groupby("cycle", sort=False):
            for ax, m in zip(axes, metrics):
                line, = ax.plot(part[p], part[f"{m}_mean"], marker="o", label=cycle)
                if len(params) > 1:
                    ax.fill_between(part[p], part[f"{m}_min"], part[f"{m}_max"], color=line.get_color(), alpha=0.15)
        for ax, m in zip(axes, metrics):
            ax.set_ylabel(SWEEP_METRIC_LABELS[m])
            ax.set_xlabel(_axis(p))
            _choice_ticks(ax, p)
            ax.grid(alpha=0.3)
        axes[0].legend(title="cycle (band: min-max over the others)" if len(params) > 1 else "cycle")
        fig.suptitle(f"{name}: {what} against {p}")
        files.append(_save_fig(fig, out / f"grid_{_safe(p)}.png", overwrite))
    if len(params) >= 2:
        first = table["cycle"].iloc[0]
        fig, axes = plt.subplots(1, len(metrics), figsize=(6 * len(metrics), 4.8), layout="constrained")
        labels = {"consumption_wh_per_km": "consumption [Wh/km]", "range_km": "range [km]", HVAC_METRIC: "HVAC energy [Wh/km]"}
        for ax, m in zip(axes, metrics):
            label = labels[m]
            pivot = table[table["cycle"] == first].pivot_table(index=params[1], columns=params[0], values=m,
                                                               aggfunc="mean")
            mesh = ax.pcolormesh(pivot.columns, pivot.index, pivot.to_numpy(), shading="nearest", cmap="viridis")
            if min(pivot.shape) >= 2 and not {params[0], params[1]} & set(VARIABLE_CHOICES):  # no levels between choices
                cs = ax.contour(pivot.columns, pivot.index, pivot.to_numpy(), colors="white", linewidths=0.8)
                ax.clabel(cs, fmt="%.0f", fontsize=8)
            fig.colorbar(mesh, ax=ax, label=f"{label} on {first}")
            ax.set_xlabel(_axis(params[0]))
            ax.set_ylabel(_axis(params[1]))
            _choice_ticks(ax, params[0])
            _choice_ticks(ax, params[1], "y")
            ax.set_title(f"mean {label.split(' [')[0]}")
        fig.suptitle(f"{name}: {what} over {params[0]} and {params[1]} on {first}")
        files.append(_save_fig(fig, out / "grid_heatmap.png", overwrite))
    return files, tables


def _monte_carlo(table: pd.DataFrame, params: list[str], out: Path, figures: bool, overwrite: bool,
                 name: str = "sweep"):
    rows, sens = [], []
    metrics = _metrics(table, params)
    for cycle, part in table.groupby("cycle", sort=False):
        for m in metrics:
            v = part[m].dropna().to_numpy()
            row = {"cycle": cycle, "metric": m, "n": v.size, "mean": v.mean(), "std": v.std(ddof=1) if v.size > 1 else 0.0}
            row.update({f"p{q}": float(np.percentile(v, q)) for q in _PERCENTILES})
            rows.append(row)
        for m in metrics:
            ok = part[m].notna()
            src, r2 = standardised_regression_coefficients(part.loc[ok, params], part.loc[ok, m])
            order = src.abs().sort_values(ascending=False, kind="stable").index
            for rank, p in enumerate(order, start=1):
                sens.append({"cycle": cycle, "metric": m, "parameter": p, "src": float(src[p]), "rank": rank, "r2": r2})
    percentiles, sensitivity = pd.DataFrame(rows), pd.DataFrame(sens)
    files = [_save_csv(percentiles, out / "mc_percentiles.csv", overwrite),
             _save_csv(sensitivity, out / "mc_sensitivity.csv", overwrite)]
    if figures:
        plt = figure_factory
        cycles = list(dict.fromkeys(sensitivity["cycle"]))
        labels = ("consumption", "range", "HVAC energy")
        fig, axes = plt.subplots(len(metrics), len(cycles), figsize=(5 * len(cycles), len(metrics) * (0.45 * len(params) + 1.6)),
                                 layout="constrained", squeeze=False)
        for row, (m, label) in enumerate(zip(metrics, labels)):
            for ax, cycle in zip(axes[row], cycles):
                s = sensitivity[(sensitivity["cycle"] == cycle) & (sensitivity["metric"] == m)]
                s = s.sort_values("rank", ascending=False)
                colours = ["tab:red" if v > 0 else "tab:blue" for v in s["src"]]
                ax.barh(s["parameter"], s["src"], color=colours)
                ax.axvline(0, color="black", linewidth=0.8)
                ax.set_title(f"{label} on {cycle} (R² = {s['r2'].iloc[0]:.3f})")
                ax.set_xlabel(f"standardised regression coefficient of {label} [-]")
        fig.suptitle(f"{name}: sensitivity of consumption and range (standardised regression coefficients)")
        files.append(_save_fig(fig, out / "mc_tornado.png", overwrite))
        fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
        for cycle, part in table.groupby("cycle", sort=False):
            ax.hist(part["consumption_wh_per_km"], bins=40, alpha=0.5, label=cycle)
        ax.set_xlabel("consumption [Wh/km]")
        ax.set_ylabel("variants [-]")
        ax.set_title(f"{name}: distribution of the consumption")
        ax.legend()
        files.append(_save_fig(fig, out / "mc_consumption.png", overwrite))
    return files, percentiles, sensitivity


@keyword_hints
def sweep_report(out_dir, *, figures: bool = True, overwrite: bool = False) -> dict:
    """Write the report of the sweep in ``out_dir`` into ``out_dir/_report/``; return a summary.

    Returns
    -------
    dict
        ``kind`` ('grid' or 'monte_carlo'), ``n_variants``, ``status`` (rows per status),
        ``files`` (paths written) and, for a grid, ``tables`` ({parameter: DataFrame}); for Monte
        Carlo, ``percentiles`` and ``sensitivity`` (DataFrames).

    Raises
    ------
    InvalidInputError
        If ``out_dir`` is not a finished sweep, or the report files exist and ``overwrite`` is false.
    """
    check_flag("figures", figures)
    check_flag("overwrite", overwrite)
    folder = as_path(out_dir, "sweep folder")
    table = read_sweep_table(folder)
    manifest = read_manifest(folder)
    spec, params = manifest["spec"], list(manifest["parameters"])
    name = spec.get("name") or folder.name
    kind = "grid" if "grid" in spec else "monte_carlo"
    out = folder / REPORT_DIR
    if out.exists() and not overwrite and any(p.name != HTML_REPORT for p in out.iterdir()):
        raise InvalidInputError(f"{out} already holds a report; pass --force (overwrite=True) to replace it")
    prepare_output_dir(out, [], overwrite=True, link_ok=False)
    status = {str(k): int(v) for k, v in table["status"].value_counts().items()}
    data = _with_range(table, manifest)
    if data.empty:
        raise InvalidInputError(f"{folder}: no variant has a consumption (every row lacks distance)")
    summary = {"kind": kind, "n_variants": int(manifest["n_variants"]), "status": status}
    if kind == "grid":
        files, tables = _grid(data, params, out, figures, overwrite, name)
        summary["tables"] = tables
    else:
        files, percentiles, sensitivity = _monte_carlo(data, params, out, figures, overwrite, name)
        summary.update(percentiles=percentiles, sensitivity=sensitivity)
        if spec["monte_carlo"].get("method") == "saltelli":
            sobol_files, sobol = _sobol(data, params, spec, out, figures, overwrite, name)
            files += sobol_files
            summary["sobol"] = sobol
    summary["files"] = files
    return summary


@keyword_hints
def sweep_html_report(out_dir, path=None, *, overwrite: bool = False) -> Path:
    """Write the interactive HTML report of the sweep in ``out_dir`` (default file:
    ``out_dir/_report/report.html``); returns its path.

    The page holds the consumption and range (and the HVAC energy per km of a sweep that runs its
    HVAC, as :func:`sweep_report`) against every parameter (per cycle; for a grid the
    mean and the min-max band over the other parameters, and a heatmap over the first two), for a
    Monte Carlo design every variant as a point and the distribution of the consumption, and the
    first rows of the table; axes carry the parameters' units. Needs the ``report`` extra (plotly).
    """
    from tractive.output.report import sweep_page

    check_flag("overwrite", overwrite)
    folder = as_path(out_dir, "sweep folder")
    table = read_sweep_table(folder)
    manifest = read_manifest(folder)
    params = list(manifest["parameters"])
    data = _with_range(table, manifest)
    if data.empty:
        raise InvalidInputError(f"{folder}: no variant has a consumption (every row lacks distance)")
    metrics = _metrics(data, params)
    aggregates = _grid_tables(data, params, metrics) if "grid" in manifest["spec"] else None
    if path is None:
        path = prepare_output_dir(folder / REPORT_DIR, [HTML_REPORT], overwrite=overwrite, link_ok=False) / HTML_REPORT
    units = {k: v for k, v in parameter_units().items() if k in params}
    sweep_page(data, manifest, path, units=units, aggregates=aggregates, overwrite=overwrite, metrics=metrics)
    return Path(path)
