"""Many vehicle variants over one or more cycles in one call (the batch engine's Python face).

:func:`simulate_batch` takes a base vehicle and arrays of parameter values (or a list of
vehicles), runs the engine kernel (:mod:`tractive.chain.kernel`) over each cycle in chunks of variants,
and returns one table row per variant and cycle. Memory stays bounded by the chunk size: only the
summaries are kept, plus full results for the variants asked for in ``series_for``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from tractive.chain import kernel as engine
from tractive.chain import pack
from tractive.cycles.cycle import DriveCycle
from tractive.errors import InfeasibleDemandError, InvalidInputError
from tractive._checks import check_flag, check_memory, describe_value, is_integer_number, keyword_hints
from tractive._progress import Progress
from tractive.chain.simulate import (BYTES_PER_SAMPLE, ON_LIMIT_ADVICE, check_limit_advice, check_run_arguments,
                                     raise_for_kernel_problems, simulation_result)
from tractive.vehicle.params import Vehicle

__all__ = ["BatchResult", "simulate_batch", "BATCH_COLUMNS"]

#: Summary columns of a batch table (beside ``variant``, ``cycle`` and the varied parameters).
BATCH_COLUMNS = (
    "distance_m", "duration_s", "consumption_wh_per_km", "battery_terminal_energy_j", "battery_chemical_energy_j",
    "battery_internal_loss_j", "wheel_energy_positive_j", "wheel_energy_negative_j", "regen_energy_j",
    "friction_brake_energy_j", "aux_energy_j", "motor_loss_j", "transmission_loss_j", "converter_loss_j",
    "energy_balance_residual_j", "soc_end", "soc_min_reached", "trace_miss_s",
    "limited_steps_in_cycle", "battery_out_of_charge_at_s", "status", "hvac_energy_j", "pack_heater_energy_j",
)

# memory per variant of a chunk [bytes]: the parameter and table matrices, the summary and the table
_BYTES_PER_VARIANT = 2_000

# the uses of the ledger in the order of simulate()'s EnergyLedger: the residual is their sum taken
# from the left, so another order (HVAC and pack heater last) rounds differently on a thermal run
_LEDGER_USES = ("battery_internal_loss_j", "aux_energy_j", "hvac_energy_j", "pack_heater_energy_j", "converter_loss_j",
                "motor_loss_j", "transmission_loss_j", "friction_brake_energy_j", "wheel_energy_positive_j",
                "wheel_energy_negative_j")


@dataclass(frozen=True)
class BatchResult:
    """Table of a batch (one row per variant and cycle) and the full results asked for."""

    table: pd.DataFrame
    results: dict = field(default_factory=dict)


def _chunk_table(summary: np.ndarray, cycle: DriveCycle, start: int) -> dict:
    col = {name: summary[:, i] for i, name in enumerate(engine.SUMMARY_COLUMNS)}
    n = summary.shape[0]
    residual = col["battery_chemical_energy_j"] - sum(col[k] for k in _LEDGER_USES)
    distance = col["distance_m"]
    with np.errstate(divide="ignore", invalid="ignore"):
        # the expression of simulate()'s summary, so that a batch row and a single run agree to the last bit
        consumption = np.where(distance > 0, col["battery_terminal_energy_j"] / 3600.0 / (distance / 1e3), np.nan)
    limited_unresolved = col["unresolved_steps"] > 0
    out_of_charge = np.isfinite(col["battery_out_of_charge_at_s"])
    status = np.where(out_of_charge, "out_of_charge",
                      np.where(limited_unresolved, "infeasible", np.where(col["trace_miss_s"] > 0, "trace_miss", "ok")))
    table = {
        "variant": np.arange(start, start + n),
        "cycle": np.full(n, cycle.name, dtype=object),
        "distance_m": distance,
        "duration_s": np.full(n, float(cycle.time_s[-1] - cycle.time_s[0])),
        "consumption_wh_per_km": consumption,
        "energy_balance_residual_j": residual,
        "status": status,
    }
    for key in BATCH_COLUMNS:
        if key not in table and key in col:
            table[key] = col[key]
    return table


@keyword_hints
def simulate_batch(vehicles, cycles, variations: dict | None = None, *, on_limit: str = "continue",
                   chunk_size: int = 20_000, series_for=(), progress: bool = False,
                   limit_advice: str = ON_LIMIT_ADVICE, first_variant: int = 0) -> BatchResult:
    """Simulate many vehicle variants over one or more cycles.

    Parameters
    ----------
    vehicles
        A base :class:`~tractive.vehicle.params.Vehicle` (with ``variations``) or a list of vehicles.
    cycles
        A :class:`~tractive.cycles.cycle.DriveCycle` or a list of them.
    variations
        ``{'section.key': values}``, one value per variant (or one for all); the keys allowed are
        :data:`tractive.chain.pack.VARIABLE_PARAMETERS`.
    on_limit
        ``'continue'`` (default): a variant that cannot follow a cycle runs at its achievable speed
        and its row says so (``status``, ``trace_miss_s``). ``'error'``: the first such variant
        raises :class:`InfeasibleDemandError`.
    chunk_size
        Variants per kernel call; memory grows with it, not with the batch.
    series_for
        Variant indices whose full :class:`~tractive.output.results.SimulationResult` to keep, in
        ``results[(variant, cycle_name)]``.
    progress
        Show the progress over chunks and cycles on stderr (a bar on a terminal, else a line a
        second) when there is more than one.
    limit_advice
        The end of the :class:`InfeasibleDemandError` message under ``on_limit='error'``: what the
        user can do about it (default :data:`~tractive.chain.simulate.ON_LIMIT_ADVICE`; a caller
        that offers no ``on_limit`` option passes its own).
    first_variant
        The number that error messages give the first variant (default 0): a caller that runs a
        part of a larger design passes the part's start, so that a message names the variant in it.
        The table's ``variant`` column and ``series_for`` count from 0 as before.

    Returns
    -------
    BatchResult
        ``table``: one row per variant and cycle, with the varied parameters as columns.
    """
    if not isinstance(cycles, (DriveCycle, list, tuple)):
        raise InvalidInputError(f"cycles must be a DriveCycle or a list of them, got {describe_value(cycles, 60)}"
                                + (" (load a built-in cycle or a CSV file with tractive.load_cycle)"
                                   if isinstance(cycles, str) else ""))
    cycle_list = [cycles] if isinstance(cycles, DriveCycle) else list(cycles)
    if not cycle_list:
        raise InvalidInputError("no cycles given")
    for c in cycle_list:
        check_run_arguments(c, on_limit)
    check_limit_advice(limit_advice)
    if not is_integer_number(chunk_size) or chunk_size < 1:
        raise InvalidInputError(f"chunk_size must be a whole number >= 1, got {chunk_size!r}")
    chunk_size = int(chunk_size)
    if not is_integer_number(first_variant) or first_variant < 0:
        raise InvalidInputError(f"first_variant must be a whole number >= 0, got {first_variant!r}")
    check_flag("progress", progress)
    if isinstance(vehicles, Vehicle):
        base, vehicle_list = vehicles, None
        if variations is not None and not isinstance(variations, dict):
            raise InvalidInputError(f"variations must be a mapping of 'section.key' to values, got "
                                    f"{type(variations).__name__}")
        variations = dict(variations or {})
        empty = [k for k, v in variations.items() if np.size(v) == 0]
        if empty:
            raise InvalidInputError(f"variation {empty[0]!r} has no values: an empty batch; give at least one value")
        n = max((np.size(v) for v in variations.values()), default=1)
    else:
        if not isinstance(vehicles, (list, tuple)):
            raise InvalidInputError(f"vehicles must be a Vehicle or a non-empty list of Vehicles, got "
                                    f"{describe_value(vehicles, 60)}")
        vehicle_list = list(vehicles)
        if variations:
            raise InvalidInputError("give either a list of vehicles or a base vehicle with variations, not both")
        if not vehicle_list or not all(isinstance(v, Vehicle) for v in vehicle_list):
            raise InvalidInputError("vehicles must be a Vehicle or a non-empty list of Vehicles")
        base, n = None, len(vehicle_list)
    check_memory(min(n, chunk_size), _BYTES_PER_VARIANT, f"a chunk of {min(n, chunk_size):,} variants",
                 "use a smaller chunk_size")
    if is_integer_number(series_for):
        series_for = (series_for,)  # one variant
    try:
        wanted = list(series_for)
    except TypeError:
        wanted = None
    if wanted is None or not all(is_integer_number(i) for i in wanted):
        # a float (0.5 was variant 0) or a string ("1") is no variant number
        raise InvalidInputError(f"series_for must be variant numbers (whole numbers), got {series_for!r:.80}")
    series_for = sorted(set(int(i) for i in wanted))
    for c in cycle_list:  # the kernel's per-step buffer, and the full results asked for
        check_memory(c.n_samples, 27 * 8 + len(series_for) * BYTES_PER_SAMPLE,
                     f"a batch over {c.name!r} ({c.n_samples:,} samples)", "resample the cycle to a longer time step")
    if any(not 0 <= i < n for i in series_for):
        raise InvalidInputError(f"series_for holds a variant outside 0..{n - 1}")

    # validate every variation once, up front, for the whole batch
    if base is not None:
        pack.validate_variations(base, variations, n, first_variant=int(first_variant))
    parts, results = [], {}
    steps = -(-n // chunk_size) * len(cycle_list)
    bar = Progress(steps, label="batch", unit="chunk", items="runs", enabled=progress and steps > 1)
    for start in range(0, n, chunk_size):
        stop = min(n, start + chunk_size)
        if base is not None:
            chunk_vars = {k: ((pack.choice_codes(k, v, n) if k in pack.VARIABLE_CHOICES else np.asarray(v, dtype=float))
                              [start:stop] if np.size(v) > 1 else v) for k, v in variations.items()}
            arrays = pack.pack_variants(base, chunk_vars, n=stop - start)
        else:
            arrays = pack.pack_variants(vehicle_list[start:stop])
        wanted = [i - start for i in series_for if start <= i < stop]
        for cycle in cycle_list:
            columns = engine.series_columns_for(arrays, wanted)
            summary, series = engine.run_kernel(arrays, cycle, on_limit=on_limit, series_for=wanted, series_columns=columns)
            if on_limit == "error":
                for j in range(summary.shape[0]):
                    if summary[j, engine.SUMMARY_COLUMNS.index("limited_steps_in_cycle")] > 0:
                        raise_for_kernel_problems(summary[j], cycle, on_limit, 0.0, 0.0,
                                                  label=f"variant {first_variant + start + j} on {cycle.name}: ",
                                                  limit_advice=limit_advice)
            table = _chunk_table(summary, cycle, start)
            for key, values in (variations or {}).items():
                table[key] = (pack.choice_codes(key, values, n) if key in pack.VARIABLE_CHOICES
                              else np.broadcast_to(np.asarray(values, dtype=float), (n,)))[start:stop]
            parts.append(pd.DataFrame(table))
            bar.step(items=stop - start)
            for slot, j in enumerate(wanted):
                vehicle = _variant_vehicle(base, vehicle_list, variations, start + j, n)
                steps = int(summary[j, engine.SUMMARY_COLUMNS.index("steps_done")])
                try:
                    raise_for_kernel_problems(summary[j], cycle, on_limit, vehicle.battery.capacity_ah,
                                              vehicle.battery.start_soc)
                except InfeasibleDemandError:
                    continue  # the table row carries the status; no full result for it
                results[(start + j, cycle.name)] = simulation_result(vehicle, cycle, None, summary[j], series[slot, :steps],
                                                           float(arrays.params[j, pack.COLUMN_NUMBERS["SOC0"]]),
                                                           columns=columns)
    table = pd.concat(parts, ignore_index=True).sort_values("variant", kind="stable", ignore_index=True)
    return BatchResult(table=table, results=results)


def _variant_vehicle(base, vehicle_list, variations, i: int, n: int) -> Vehicle:
    """The Vehicle of variant ``i`` (for its full result)."""
    if vehicle_list is not None:
        return vehicle_list[i]
    codes = {k: pack.choice_codes(k, v, n) if k in pack.VARIABLE_CHOICES else np.broadcast_to(np.asarray(v, dtype=float), (n,))
             for k, v in variations.items()}
    return base.replace(**{k: pack.file_value(k, float(v[i])) for k, v in codes.items()})
