"""Figures of a drivetrain run (matplotlib figures outside pyplot; the caller's backend is left alone).

The paper's Figures 5-8 (motor-controller voltage and current, battery-voltage error, controller
gain), a four-quadrant speed-torque map of the run, an energy-flow chart of the ledger and, when
the run carries a vehicle, its road-load curve. No physics is computed here beyond evaluating the
road-load functions for the curve.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tractive.output.figures.common import MODE_COLOURS, figures, save_png
from tractive.physics.roadload import road_load_force_n
from tractive.vehicle.params import vehicle_from_dict
from tractive.units import J_PER_KWH, rad_per_s_to_rpm

__all__ = ["figure_names", "every_figure_name", "plot_result", "plot_drivetrain_result", "result_figures", "drivetrain_figures"]

_BASE_FIGURES = [
    "fig5_motor_controller_voltage.png",
    "fig6_motor_controller_current.png",
    "fig7_battery_voltage_error.png",
    "fig8_controller_gain.png",
    "four_quadrant.png",
    "energy_flow.png",
]

def figure_names(result) -> list[str]:
    """File names of the figures :func:`plot_result` writes for ``result``."""
    from tractive.output.results import SimulationResult

    if isinstance(result, SimulationResult):
        from tractive.output.figures.cycle import CYCLE_FIGURES

        return list(CYCLE_FIGURES)
    names = list(_BASE_FIGURES)
    if "road_load_force_at_50_kmh_n" in result.summary:  # the run reports its vehicle's road load
        names.append("road_load.png")
    return names


def every_figure_name() -> list[str]:
    """File names of the figures of every kind of result: a drive cycle's (``simulate``) and a
    drivetrain run's (``paper``, ``scenario``), with its road-load curve."""
    from tractive.output.figures.cycle import CYCLE_FIGURES

    return list(dict.fromkeys([*CYCLE_FIGURES, *_BASE_FIGURES, "road_load.png"]))


def _shade_regen(ax, t, mode):
    regen = mode == "regenerating"
    if regen.any():
        ax.fill_between(t, 0, 1, where=regen, transform=ax.get_xaxis_transform(), color="tab:green",
                        alpha=0.08, linewidth=0, label="regenerating")


def plot_result(result, out_dir, *, overwrite: bool = False) -> list[Path]:
    """Draw the figures of any result into ``out_dir``."""
    from tractive.output.results import SimulationResult

    if isinstance(result, SimulationResult):
        from tractive.output.figures.cycle import plot_simulation_result

        return plot_simulation_result(result, out_dir, overwrite=overwrite)
    return plot_drivetrain_result(result, out_dir, overwrite=overwrite)


def result_figures(result) -> dict:
    """The figures of any result as ``{file name without .png: Figure}`` (nothing written)."""
    from tractive.output.results import SimulationResult

    if isinstance(result, SimulationResult):
        from tractive.output.figures.cycle import simulation_figures

        return simulation_figures(result)
    return drivetrain_figures(result)


def plot_drivetrain_result(result, out_dir, *, overwrite: bool = False) -> list[Path]:
    """Draw every figure of ``result`` into ``out_dir``; returns the paths written."""
    out = Path(out_dir)
    return [save_png(fig, out / f"{name}.png", overwrite) for name, fig in drivetrain_figures(result).items()]


def drivetrain_figures(result) -> dict:
    """Every figure of a drivetrain result, ``{name: Figure}`` in the order of :func:`figure_names`."""
    plt = figures
    made = {}
    ts = result.timeseries
    t = ts["time_s"].to_numpy()
    mode = ts["mode"].to_numpy()
    title = f"{result.name}: "

    def new(ylabel, what):
        fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
        ax.set_xlabel("time [s]")
        ax.set_ylabel(ylabel)
        ax.set_title(title + what)
        ax.grid(True, alpha=0.3)
        return fig, ax

    fig, ax = new("voltage [V]", "motor-controller voltage (paper Fig. 5)")
    ax.plot(t, ts["motor_voltage_v"], label="high side (motor) V_H")
    ax.plot(t, ts["battery_voltage_v"], label="low side (battery) V_L")
    _shade_regen(ax, t, mode)
    ax.legend()
    made[_BASE_FIGURES[0].removesuffix('.png')] = fig

    fig, ax = new("current [A]", "motor-controller current (paper Fig. 6)")
    ax.plot(t, ts["motor_current_a"], label="high side (motor) I_H")
    ax.plot(t, ts["battery_current_a"], label="low side (battery) I_L, discharge +")
    ax.axhline(0.0, color="k", linewidth=0.8)
    _shade_regen(ax, t, mode)
    ax.legend()
    made[_BASE_FIGURES[1].removesuffix('.png')] = fig

    err = ts["battery_voltage_error_v"].to_numpy()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6), layout="constrained", sharex=True)
    ax1.plot(t, err)
    ax1.set_ylabel("error [V]")
    ax1.set_title(title + "battery-voltage error E_calc - E_B (paper Fig. 7)")
    after = t > result.summary.get("startup_transient_end_s", t[0])
    ax2.plot(t[after], err[after], color="tab:orange")
    ax2.axhline(0.0, color="k", linewidth=0.8)
    ax2.set_ylabel("error after start-up [V]")
    ax2.set_xlabel("time [s]")
    for a in (ax1, ax2):
        a.grid(True, alpha=0.3)
        _shade_regen(a, t, mode)
    made[_BASE_FIGURES[2].removesuffix('.png')] = fig

    fig, ax = new("converter gain K [-]", "controller gain (paper Fig. 8)")
    k = ts["converter_gain"].to_numpy()
    ax.plot(t, k, label="PI loop K")
    ax.plot(t, ts["converter_gain_exact"], "--", label="closed form K*")
    mean_k = result.summary["converter_gain_mean"]
    ax.axhline(mean_k, color="gray", linestyle=":", label=f"time mean {mean_k:.2f}")
    ax.legend()
    made[_BASE_FIGURES[3].removesuffix('.png')] = fig

    fig, ax = plt.subplots(figsize=(6.5, 6), layout="constrained")
    rpm = rad_per_s_to_rpm(ts["motor_speed_rad_per_s"].to_numpy())
    tq = ts["motor_torque_n_m"].to_numpy()
    for m, colour in MODE_COLOURS.items():
        sel = mode == m
        if sel.any():
            ax.scatter(rpm[sel], tq[sel], s=4, color=colour, label=m)
    ax.axhline(0.0, color="k", linewidth=0.8)
    ax.axvline(0.0, color="k", linewidth=0.8)
    lim_w = max(np.abs(rpm).max(), 1.0) * 1.1
    lim_t = max(np.abs(tq).max(), 1.0) * 1.1
    ax.set_xlim(-lim_w, lim_w)
    ax.set_ylim(-lim_t, lim_t)
    for x, y, label in ((0.75, 0.93, "Q1 forward motoring"), (0.75, 0.05, "Q2 forward braking"),
                        (0.03, 0.05, "Q3 reverse motoring"), (0.03, 0.93, "Q4 reverse braking")):
        ax.text(x, y, label, transform=ax.transAxes, fontsize=8, color="0.3")
    ax.set_xlabel("motor speed [rpm]")
    ax.set_ylabel("motor torque [N m]")
    ax.set_title(title + "four-quadrant operating points")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    made[_BASE_FIGURES[4].removesuffix('.png')] = fig

    made[_BASE_FIGURES[5].removesuffix(".png")] = _energy_flow_figure(plt, result)
    if "road_load_force_at_50_kmh_n" in result.summary:
        made["road_load"] = _road_load_figure(plt, result)
    return made


#: Colours and legend labels of ledger entries by category.
LEDGER_COLOURS = {
    "supply": ("tab:blue", "supply"),
    "loss": ("tab:orange", "losses"),
    "brake": ("tab:red", "friction brakes"),
    "aux": ("tab:olive", "auxiliary load"),
    "work_pos": ("tab:purple", "work, driving / motoring"),
    "work_neg": ("tab:green", "work, braking / regenerating (negative)"),
    "info": ("tab:gray", "reference (not summed)"),
    "residual": ("black", "balance residual"),
}


def ledger_category(entry) -> str:
    """Category of a ledger entry for :data:`LEDGER_COLOURS`."""
    if entry.side in ("supply", "info"):
        return entry.side
    if "loss" in entry.key:
        return "loss"
    if "friction" in entry.key or "brake" in entry.key:
        return "brake"
    if entry.key.startswith("aux"):
        return "aux"
    return "work_neg" if entry.energy_j < 0 else "work_pos"


def ledger_figure(plt, result, *, xlabel: str):
    """Horizontal bar chart of a ledger: every supply, use and reference entry, and the residual."""
    from matplotlib.patches import Patch

    ledger = result.ledger
    labels, values, cats = [], [], []
    for e in ledger.entries:
        labels.append(e.key.removesuffix("_j").replace("_", " ") + (" (reference)" if e.side == "info" else ""))
        values.append(e.energy_j / J_PER_KWH)
        cats.append(ledger_category(e))
    labels.append("balance residual")
    values.append(ledger.residual_j / J_PER_KWH)
    cats.append("residual")
    fig, ax = plt.subplots(figsize=(9, 0.32 * len(labels) + 1.8), layout="constrained")
    y = np.arange(len(labels))
    ax.barh(y, values, color=[LEDGER_COLOURS[c][0] for c in cats])
    span = max(abs(v) for v in values) or 1.0
    for yi, v in enumerate(values):
        ax.text(v + (0.02 if v >= 0 else -0.02) * span, yi, f"{v:+.4f} kWh", va="center",
                ha="left" if v >= 0 else "right", fontsize=8)
    ax.set_xlim(-span * 0.8 if min(values) < 0 else -0.05 * span, span * 1.3)
    ax.set_yticks(y, labels)
    ax.invert_yaxis()
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.set_xlabel(xlabel)
    ax.set_title(f"{result.name}: energy ledger")
    ax.grid(True, axis="x", alpha=0.3)
    used = [c for c in LEDGER_COLOURS if c in cats and c != "residual"]
    ax.legend(handles=[Patch(color=LEDGER_COLOURS[c][0], label=LEDGER_COLOURS[c][1]) for c in used],
              loc="best", fontsize=8)
    return fig


def _energy_flow_figure(plt, result):
    return ledger_figure(plt, result, xlabel="energy [kWh]  (supply = losses + storage + shaft work + residual)")


def _road_load_figure(plt, result):
    vehicle = vehicle_from_dict(result.parameters)
    speed_kmh = np.linspace(0.0, 250.0, 251)
    v = speed_kmh / 3.6
    rl, g, m = vehicle.road_load_coefficients, vehicle.ambient.gravity_m_per_s2, vehicle.body.mass_kg
    wind = vehicle.ambient.wind_speed_m_per_s
    drag = road_load_force_n(v, m, g, 0.0, 0.0, rl["drag_area_m2"], rl["air_density_kg_per_m3"], wind)
    roll = road_load_force_n(v, m, g, rl["cr0"], rl["cr1"], 0.0, rl["air_density_kg_per_m3"])
    total = vehicle.road_load_force_n(v)
    fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
    ax.plot(speed_kmh, drag, label="aerodynamic drag (eq. 1)")
    ax.plot(speed_kmh, roll, label="rolling resistance (eq. 2)")
    ax.plot(speed_kmh, total, "k", label="total, flat road, steady speed")
    ax.set_xlabel("vehicle speed [km/h]")
    ax.set_ylabel("force [N]")
    ax2 = ax.twinx()
    ax2.plot(speed_kmh, total * v / 1e3, "k:", label="wheel power")
    ax2.set_ylabel("wheel power at steady speed [kW]")
    ax.set_title(f"road load, head wind {wind:g} m/s")
    ax.grid(True, alpha=0.3)
    lines = ax.get_legend_handles_labels()
    lines2 = ax2.get_legend_handles_labels()
    ax.legend(lines[0] + lines2[0], lines[1] + lines2[1], loc="upper left")
    return fig
