"""Driving range: repeat a cycle from a full pack until the usable SOC window is spent.

:func:`estimate_range` runs the cycle back to back from ``soc_max`` (the battery's EMF and
resistance following the SOC) and stops where the SOC reaches ``soc_min``; the range is the
distance driven to that instant (interpolated within the step). Beside it comes the regulatory
shortcut, usable energy divided by the consumption of a single cycle from a full pack, so that a
user sees how much the SOC-dependent voltage and resistance change the answer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tractive._checks import check_memory, keyword_hints
from tractive.cycles.cycle import DriveCycle
from tractive.errors import InvalidInputError
from tractive.output.results import Summary
from tractive.chain.simulate import BYTES_PER_SAMPLE, check_run_arguments, check_vehicle, simulate
from tractive.vehicle.params import Vehicle

__all__ = ["RangeResult", "estimate_range"]

_MAX_REPEATS = 10_000


@dataclass(frozen=True)
class RangeResult:
    """Range of a vehicle on a repeated cycle.

    Attributes
    ----------
    summary
        ``range_km``, ``range_m``, ``usable_energy_j``, ``cycles_completed``, ``energy_used_j``
        (chemical), ``battery_terminal_energy_j``, ``shortcut_range_km``, ``single_cycle_consumption_wh_per_km``, ...
        (every key in docs/simulation.md, "Range")
    soc_trace
        Table of ``time_s``, ``distance_m``, ``soc`` over the whole run, up to the end of range.
    simulation
        The full :class:`~tractive.output.results.SimulationResult` of the repeated cycle.
    """

    summary: dict
    soc_trace: object
    simulation: object


@keyword_hints
def estimate_range(vehicle: Vehicle, cycle: DriveCycle, *, on_limit: str = "error") -> RangeResult:
    """Range of ``vehicle`` driving ``cycle`` repeatedly from ``soc_max`` down to ``soc_min``.

    Consumption and the shortcut range are taken over the distance the vehicle drove, which is
    less than the cycle's when it misses the trace (``on_limit='continue'``).

    Raises
    ------
    InvalidInputError
        If the cycle covers no distance or the vehicle does not move on it, if one cycle uses no
        net energy (the range would be unbounded), or if the run would need more than 10,000
        repetitions or more memory than the budget (:data:`tractive._checks.MEMORY_BUDGET_BYTES`).
    InfeasibleDemandError
        If the vehicle cannot follow the cycle and ``on_limit='error'``.
    """
    import pandas as pd

    check_vehicle(vehicle)
    check_run_arguments(cycle, on_limit)
    if not cycle.distance_m > 0.0:
        raise InvalidInputError(f"cycle {cycle.name!r} covers no distance (its speed is 0 throughout): a range on it "
                                "is undefined; give a cycle that moves")
    b = vehicle.battery
    full = vehicle.replace(**{"battery.initial_soc": b.soc_max})
    first = simulate(full, cycle, on_limit=on_limit)
    driven_m = first.summary["distance_m"]
    if not driven_m > 0.0:
        raise InvalidInputError(f"{vehicle.name} does not move on {cycle.name} (distance driven 0 m of "
                                f"{cycle.distance_m:g} m; it misses the trace for {first.summary['trace_miss_s']:g} s): "
                                "it has no range on it")
    used_soc = b.soc_max - first.summary["soc_end"]
    if used_soc <= 0.0:
        raise InvalidInputError(
            f"one {cycle.name} cycle uses no net charge (SOC {b.soc_max:g} -> {first.summary['soc_end']:.6g}): "
            "the range on it is unbounded"
        )
    window = b.soc_max - b.soc_min
    # enough repetitions to cross soc_min: the estimate from one cycle plus a margin for the lower
    # voltage (higher current) at low SOC
    repeats = math.ceil(window / used_soc * 1.25) + 1
    if repeats > _MAX_REPEATS:
        raise InvalidInputError(f"{cycle.name} would need about {repeats} repetitions to empty the pack; "
                                f"allowed: at most {_MAX_REPEATS}")
    while True:
        _check_memory(cycle, repeats)
        long = cycle.repeat(repeats, name=f"{cycle.name} x{repeats}")
        sim = simulate(full, long, on_limit=on_limit, stop_at_soc=b.soc_min)
        soc = sim.timeseries["soc"].to_numpy()
        if soc[-1] <= b.soc_min:
            break
        repeats *= 2
        if repeats > _MAX_REPEATS:
            raise InvalidInputError(f"{cycle.name} needs more than {_MAX_REPEATS} repetitions to empty the pack")

    ts = sim.timeseries
    t = ts["time_s"].to_numpy()
    d = ts["distance_m"].to_numpy()
    k = int(np.argmax(soc <= b.soc_min))  # first sample at or below the window's end
    frac = (soc[k - 1] - b.soc_min) / (soc[k - 1] - soc[k]) if soc[k - 1] != soc[k] else 1.0
    range_m = float(d[k - 1] + frac * (d[k] - d[k - 1]))
    end_time = float(t[k - 1] + frac * (t[k] - t[k - 1]))
    steps = np.diff(t)

    # energy up to the end of range: each step weighted by the part of it driven before then
    weights = steps * np.clip((end_time - t[:-1]) / steps, 0.0, 1.0)
    chem = float(np.sum(ts["battery_emf_v"].to_numpy()[1:] * ts["battery_current_a"].to_numpy()[1:] * weights))
    terminal = float(np.sum(ts["battery_power_w"].to_numpy()[1:] * weights))
    first_terminal_j = first.summary["battery_terminal_energy_j"]
    usable = b.usable_energy_j
    # the shortcut: usable energy over the consumption of one cycle, per metre the vehicle drove
    shortcut_m = usable / (first_terminal_j / driven_m) if first_terminal_j > 0.0 else math.inf
    completed, fraction = _repetitions(cycle, d, range_m, driven_m)
    summary = {
        "vehicle": vehicle.name,
        "cycle": cycle.name,
        "range_km": range_m / 1e3,
        "range_m": range_m,
        "time_s": end_time,
        "cycles_completed": completed,
        "cycles_fraction": fraction,
        "soc_start": b.soc_max,
        "soc_end": b.soc_min,
        "usable_energy_j": usable,
        "energy_used_j": chem,
        "battery_terminal_energy_j": terminal,
        "battery_internal_loss_j": chem - terminal,
        "single_cycle_distance_m": driven_m,
        "single_cycle_consumption_wh_per_km": first_terminal_j / 3600.0 / (driven_m / 1e3),
        "shortcut_range_km": shortcut_m / 1e3,
        "shortcut_minus_simulated_km": (shortcut_m - range_m) / 1e3,
        "trace_miss_s": sim.summary["trace_miss_s"],
    }
    bad = [key for key, value in summary.items() if isinstance(value, float) and not math.isfinite(value)]
    if bad:
        raise InvalidInputError(f"the range of {vehicle.name} on {cycle.name} is not finite ({bad[0]} = "
                                f"{summary[bad[0]]}): the cycle takes no net energy from the terminals")
    keep = t <= end_time
    trace = pd.DataFrame({"time_s": t[keep], "distance_m": d[keep], "soc": soc[keep]})
    return RangeResult(summary=Summary(summary), soc_trace=trace, simulation=sim)


def _check_memory(cycle: DriveCycle, repeats: int) -> None:
    """Refuse a repeated cycle whose run would exceed the memory budget, before it is built."""
    check_memory(repeats * cycle.n_samples, BYTES_PER_SAMPLE,
                 f"the range run ({repeats:,} repetitions of {cycle.name!r}, {cycle.n_samples:,} samples each)",
                 "resample the cycle to a longer time step")


def _repetitions(cycle: DriveCycle, distance_m: np.ndarray, range_m: float, driven_m: float) -> tuple[int, float]:
    """Whole repetitions of ``cycle`` driven within ``range_m``, and the count with its fraction.

    A repetition ends at the sample where the next one starts (the joining rule of
    :func:`tractive.cycles.cycle.concatenate`); it counts as completed when the distance driven at
    its end is within the range. The fraction of the current repetition is its distance so far
    over the distance driven on one cycle (the cycle's own distance when the trace is followed).
    """
    n = cycle.n_samples
    rest_to_rest = cycle.speed_m_per_s[0] == 0.0 and cycle.speed_m_per_s[-1] == 0.0
    per = n - 1 if rest_to_rest else n
    ends = np.arange(n - 1, distance_m.size, per)  # sample index of the end of each repetition
    done = int(np.count_nonzero(distance_m[ends] <= range_m))
    start_m = float(distance_m[ends[done - 1]]) if done else 0.0
    return done, done + (range_m - start_m) / driven_m
