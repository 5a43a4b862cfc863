"""The backward simulation chain: drive cycle -> road load -> wheels -> transmission -> motor ->
converter -> battery, for every time step.

:func:`simulate` runs the chain for one :class:`~tractive.vehicle.params.Vehicle` over a
:class:`~tractive.cycles.cycle.DriveCycle` and returns a :class:`~tractive.output.results.SimulationResult`. The
chain itself is the batch engine's kernel (:mod:`tractive.chain.kernel`) run for a batch of one, so a
single run and a batch of variants give the same numbers.

Time steps. Row ``i`` of the result describes the step that *ends* at sample ``i`` (from
``t[i-1]`` to ``t[i]``): speed is linear within the step, so powers are the exact means over the
step (:func:`tractive.physics.roadload.interval_energy_terms_j`), motor speed and torque are taken at the
step's mean speed, and SOC is the value at the end of the step. Row 0 is the initial state, with
zero power.

Braking. Negative wheel power is shared between the motor and the friction brakes: the motor
takes ``regen.max_fraction`` of it, faded linearly to zero below ``regen.fade_speed_m_per_s``,
within the motor's regeneration power and torque limits and the battery's charge-power limit; the
friction brakes take the rest.

Battery. The terminal power sets the current through ``E(soc) I - R(soc) I^2 = P``, with the EMF
and resistance at the step's mid-step SOC (solved directly within one piece of the OCV table,
else iterated to a fixed point within each step).

Gears. A gearbox (``transmission.gear_ratios``) takes in every step the gear of its shift rule:
the least battery power among the gears within the motor's limits (``best_efficiency``), or
speed thresholds with hysteresis (``speed_thresholds``); the time series has the ``gear``.

Limits. A step whose demand exceeds the motor's power, torque or speed, the battery's power
limit or, for a vehicle with a ``[performance]`` table, the grip of the driven tyres (``mu`` times
the driven axle's load with the load transfer of the step's acceleration and grade), is a trace miss. With ``on_limit='error'`` (default) the run stops with an
:class:`~tractive.errors.InfeasibleDemandError` saying when, which limit and by how much. With
``on_limit='continue'`` the vehicle follows the cycle as closely as its limits allow: in a
limited step it reaches the highest speed it can, and from there it tries to regain the cycle's
speed (without making up the lost distance); the summary reports the time off the trace.

Energy ledger (every term the sum over steps of a mean power times the step length, so the
balance holds per step and the residual is rounding): battery chemical energy ``E I`` =
internal loss ``R I^2`` + auxiliary + converter loss + motor loss + transmission loss +
friction-brake energy + net wheel energy.
"""

from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from tractive._checks import check_memory, check_scalar, describe_value, keyword_hints
from tractive.chain import kernel as engine
from tractive.chain import pack
from tractive.cycles.cycle import DriveCycle
from tractive.errors import InfeasibleDemandError, InvalidInputError
from tractive.output.results import MODES, EnergyLedger, LedgerEntry, SimulationResult
from tractive.vehicle.params import Vehicle

__all__ = ["simulate", "ON_LIMIT_CHOICES", "check_run_arguments", "check_vehicle", "raise_for_kernel_problems",
           "ON_LIMIT_ADVICE", "check_limit_advice", "pack_state",
           "engine_needs_compiling", "COMPILE_NOTICE", "BYTES_PER_SAMPLE", "THERMAL_COLUMNS", "THERMAL_SUMMARY",
           "uses_thermal_models"]

ON_LIMIT_CHOICES = ("error", "continue")

#: Peak memory of a run per sample of its cycle [bytes]: the kernel's per-step series (27 floats),
#: the result's time series (26 floats and two small columns) and the cycle. Measured: 450 bytes
#: per sample (tracemalloc, a day-long trace at 10 Hz); 512 with a margin.
BYTES_PER_SAMPLE = 512

_MODE_DTYPE = pd.CategoricalDtype(list(MODES))

# the float columns of a run's time series: six of the cycle, then these kernel series
_STEP_COLUMNS = ("wheel_power_w", "aero_power_w", "rolling_power_w", "grade_power_w", "inertia_power_w",
                 "friction_brake_power_w", "transmission_loss_w", "motor_speed_rad_per_s", "motor_torque_n_m",
                 "motor_shaft_power_w", "motor_electrical_power_w", "motor_loss_w", "converter_loss_w",
                 "aux_power_w", "battery_power_w", "battery_current_a", "battery_voltage_v", "battery_emf_v",
                 "battery_internal_loss_w", "soc")
_FLOAT_COLUMNS = ("time_s", "speed_m_per_s", "cycle_speed_m_per_s", "grade_rad", "distance_m",
                  "acceleration_m_per_s2") + _STEP_COLUMNS
# column labels as a plain object index: pandas would otherwise build an Arrow string index for
# each run, which costs more than the rest of the table
_COLUMNS = pd.Index(_FLOAT_COLUMNS + ("mode", "trace_miss", "gear"), dtype=object)


@functools.lru_cache(maxsize=16)
def _step_positions(columns: tuple[str, ...]) -> tuple[int, ...]:
    """Where the step columns of the time series stand among the kernel's kept outputs ``columns``."""
    return tuple(columns.index(k) for k in _STEP_COLUMNS)
_FLOAT_PLACEMENT = np.arange(len(_FLOAT_COLUMNS))
_MODE_PLACEMENT = np.array([len(_FLOAT_COLUMNS)])
_MISS_PLACEMENT = np.array([len(_FLOAT_COLUMNS) + 1])
_GEAR_PLACEMENT = np.array([len(_FLOAT_COLUMNS) + 2])
# thermal models: the columns a vehicle with [cabin], [pack_thermal] or [warm_up] adds after the float columns
THERMAL_COLUMNS = ("ambient_temperature_k", "cabin_temperature_k", "hvac_heat_w", "hvac_power_w", "pack_temperature_k",
                   "pack_heater_power_w", "pack_to_cabin_heat_w", "battery_charge_limit_w", "rolling_resistance_factor",
                   "transmission_efficiency", "warm_up", "battery_resistance_ohm")
_THERMAL_FLOAT_COLUMNS = _FLOAT_COLUMNS + THERMAL_COLUMNS
_THERMAL_COLUMN_INDEX = pd.Index(_THERMAL_FLOAT_COLUMNS + ("mode", "trace_miss", "gear"), dtype=object)
_THERMAL_PLACEMENT = (np.arange(len(_THERMAL_FLOAT_COLUMNS)), np.array([len(_THERMAL_FLOAT_COLUMNS)]),
                      np.array([len(_THERMAL_FLOAT_COLUMNS) + 1]), np.array([len(_THERMAL_FLOAT_COLUMNS) + 2]))
#: Summary figures of the thermal models (their heat balances: stored = in - out).
THERMAL_SUMMARY = ("cabin_heat_from_hvac_j", "cabin_heat_from_loads_j", "cabin_heat_from_pack_j",
                   "cabin_heat_to_ambient_j", "cabin_temperature_start_k", "cabin_temperature_end_k",
                   "pack_heat_from_losses_j", "pack_heat_from_heater_j", "pack_heat_to_ambient_j",
                   "pack_temperature_start_k", "pack_temperature_end_k")


def uses_thermal_models(vehicle: Vehicle) -> bool:
    """True for a vehicle with a [cabin], [pack_thermal] or [warm_up] table."""
    return vehicle.cabin is not None or vehicle.pack_thermal is not None or vehicle.warm_up is not None


try:  # pandas >= 3: a frame straight from its blocks
    from pandas.api.internals import create_dataframe_from_blocks as _frame_from_blocks
except ImportError:  # pragma: no cover - pandas 2
    _frame_from_blocks = None

_LIMIT_UNITS = {"motor power": ("kW", 1e-3), "motor torque": ("N m", 1.0), "motor speed": ("rad/s", 1.0),
                "battery power": ("kW", 1e-3), "traction": ("N", 1.0)}
#: How a limit is named in a trace-miss message.
_LIMIT_LABELS = {"traction": "traction (the grip of the driven tyres, [performance])"}


#: The end of a trace-miss message under ``on_limit='error'``: what to do about it.
ON_LIMIT_ADVICE = ". Use on_limit='continue' (--on-limit continue) to run at the achievable speed"


#: What the command line says on stderr before a run that compiles the engine.
COMPILE_NOTICE = ("compiling the simulation engine (first run after installing or updating tractive; about 10-20 s, "
                  "then cached on disk)...")

# The kernel's entry points (numba dispatchers): serial for small batches and single runs, parallel
# for batches of PARALLEL_MIN_VARIANTS or more.
_KERNEL_ENTRIES = {False: "_kernel_serial", True: "_kernel_parallel"}


def engine_needs_compiling(parallel: bool = False) -> bool:
    """Whether the next run will compile the engine: its entry point has no compiled signature in
    this process and numba's disk cache holds none that is fresh for the installed kernel source.

    ``parallel``: the entry point of large batches (sweeps) rather than that of single runs. False
    when numba runs the kernel as Python (``NUMBA_DISABLE_JIT=1``) or the cache cannot be read.
    """
    dispatcher = getattr(engine, _KERNEL_ENTRIES[bool(parallel)], None)
    if dispatcher is None or not hasattr(dispatcher, "signatures"):
        return False
    if dispatcher.signatures:
        return False
    try:
        return not dispatcher._cache._cache_file._load_index()  # {} when empty or stale
    except Exception:  # noqa: BLE001 - numba's cache internals: when unreadable, say nothing
        return False


def check_vehicle(vehicle) -> None:
    """Refuse anything but a Vehicle (a preset name or a path is loaded with ``load_vehicle`` first)."""
    if not isinstance(vehicle, Vehicle):
        hint = " (load a preset or a file with tractive.vehicle.presets.load_vehicle)" if isinstance(vehicle, str) else ""
        raise InvalidInputError(f"vehicle must be a tractive Vehicle, got {type(vehicle).__name__}{hint}")


def check_run_arguments(cycle, on_limit: str) -> None:
    """Refuse a cycle that is not a DriveCycle and an unknown ``on_limit``."""
    if not isinstance(cycle, DriveCycle):
        hint = " (load a built-in cycle or a CSV file with tractive.load_cycle)" if isinstance(cycle, str) else ""
        raise InvalidInputError(f"cycle must be a tractive DriveCycle, got {type(cycle).__name__}{hint}")
    if on_limit not in ON_LIMIT_CHOICES:
        raise InvalidInputError(f"on_limit must be one of {', '.join(ON_LIMIT_CHOICES)}, got {on_limit!r}")


def pack_state(soc_min_reached: float) -> str:
    """How a pack that ran out of charge is named in messages: ``'empty (SOC below 0)'`` when the
    lowest SOC reached (``soc_min_reached``, a fraction) is below 0, else ``'overfull (SOC above 1)'``."""
    return "empty (SOC below 0)" if soc_min_reached < 0.0 else "overfull (SOC above 1)"


def check_limit_advice(limit_advice) -> None:
    """Refuse a ``limit_advice`` that is not a string."""
    if not isinstance(limit_advice, str):
        raise InvalidInputError(f"limit_advice must be a string (the end of a trace-miss message), got "
                                f"{type(limit_advice).__name__}")


def raise_for_kernel_problems(row: np.ndarray, cycle: DriveCycle, on_limit: str, capacity_ah: float, soc0: float,
                              label: str = "", *, out_of_charge: bool = True,
                              limit_advice: str = ON_LIMIT_ADVICE) -> None:
    """Raise the error a kernel summary row calls for: a trace miss (``on_limit='error'``, or a
    step that no speed could satisfy) or, unless ``out_of_charge`` is false, a battery out of charge.

    ``limit_advice`` ends the message of a trace miss under ``on_limit='error'`` (what to do about
    it; default :data:`ON_LIMIT_ADVICE`): a caller whose user has no ``--on-limit`` option passes
    its own (or ``""``)."""
    def col(name):
        return row[engine.SUMMARY_COLUMNS.index(name)]

    counts = [col("limit_count_" + n.replace(" ", "_")) for n in engine.LIMIT_NAMES]
    if any(c > 0 for c in counts) and (on_limit == "error" or col("unresolved_steps") > 0):
        parts = []
        for name, count in zip(engine.LIMIT_NAMES, counts):
            if count == 0:
                continue
            key = name.replace(" ", "_")
            unit, scale = _LIMIT_UNITS[name]
            parts.append(f"{_LIMIT_LABELS.get(name, name)} exceeded in {int(count)} step(s) from t = {col('limit_first_s_' + key):g} s, "
                         f"worst by {col('limit_worst_' + key) * scale:.3g} {unit} at t = {col('limit_worst_s_' + key):g} s")
        advice = limit_advice if on_limit == "error" else ", even at the lowest speed it could reach"
        raise InfeasibleDemandError(f"{label}the vehicle cannot follow the cycle: " + "; ".join(parts) + advice)
    empty_at = col("battery_out_of_charge_at_s")
    if out_of_charge and np.isfinite(empty_at):
        state = pack_state(col("soc_min_reached"))
        raise InfeasibleDemandError(
            f"{label}the battery is {state} at t = {empty_at:g} s: the cycle needs more charge than the pack can "
            f"give or take (capacity {capacity_ah:g} A h, start SOC {soc0:g}); use a shorter cycle or a larger pack"
        )


@keyword_hints
def simulate(vehicle: Vehicle, cycle: DriveCycle, *, on_limit: str = "error", initial_soc: float | None = None,
             stop_at_soc: float | None = None, name: str | None = None,
             limit_advice: str = ON_LIMIT_ADVICE) -> SimulationResult:
    """Simulate ``vehicle`` over ``cycle`` with the backward chain.

    Parameters
    ----------
    vehicle
        The vehicle (:func:`tractive.vehicle.presets.load_vehicle` loads presets and files).
    cycle
        The drive cycle (:func:`tractive.cycles.library.load_cycle` loads built-in cycles).
    on_limit
        ``'error'``: a demand beyond the motor's, battery's or tyres' limits raises
        :class:`InfeasibleDemandError`, and so does a pack that runs out of charge (SOC below 0,
        or above 1). ``'continue'``: run at the achievable speed and report the trace miss; a pack
        that runs out of charge is reported too (``battery_out_of_charge_at_s`` and
        ``battery_out_of_charge_distance_m`` in the summary) and the run goes on to the end of the
        cycle, so the energies are what the whole cycle needs (beyond that point the battery
        model is extrapolated: read them as the cycle's demand, not as what the pack can give).
    initial_soc
        SOC at the start (default: the battery's ``initial_soc``, else its ``soc_max``).
    stop_at_soc
        End the run at the first step where the SOC has fallen to this value (used by the range
        estimate); the run is cut there. Allowed: from ``battery.soc_min`` up to, not including,
        the start SOC.
    name
        Name of the run (default: ``'<vehicle> on <cycle>'``).
    limit_advice
        The end of the :class:`InfeasibleDemandError` message of a trace miss under
        ``on_limit='error'``: what the user can do about it (default :data:`ON_LIMIT_ADVICE`, which
        names ``on_limit='continue'``; a caller that offers no such option passes its own, or ``""``).

    Returns
    -------
    SimulationResult
    """
    check_vehicle(vehicle)
    check_run_arguments(cycle, on_limit)
    check_limit_advice(limit_advice)
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise InvalidInputError(f"name must be a non-empty string (or None for '<vehicle> on <cycle>'), got "
                                f"{describe_value(name)}")
    b = vehicle.battery
    # a numpy number is a number (np.float32, np.int64); a string, a bool or an array is not
    soc0 = b.start_soc if initial_soc is None else check_scalar("initial_soc", initial_soc, ge=0.0, le=1.0)
    if soc0 < b.soc_min:
        raise InvalidInputError(f"initial_soc = {soc0:g} is below the battery's usable window (battery.soc_min = "
                                f"{b.soc_min:g}); allowed: {b.soc_min:g} to 1")
    if stop_at_soc is not None:
        if isinstance(stop_at_soc, bool) or not isinstance(stop_at_soc, (int, float, np.integer, np.floating)):
            raise InvalidInputError(f"stop_at_soc must be a number (from battery.soc_min = {b.soc_min:g} up to, not "
                                    f"including, the start SOC {soc0:g}), got {describe_value(stop_at_soc)}")
        if not b.soc_min <= stop_at_soc < soc0:
            raise InvalidInputError(f"stop_at_soc = {describe_value(stop_at_soc)} is out of range; allowed: from "
                                    f"battery.soc_min = {b.soc_min:g} up to, not including, the start SOC {soc0:g}")
    check_memory(cycle.n_samples, BYTES_PER_SAMPLE, f"a run over {cycle.name!r} ({cycle.n_samples:,} samples)",
                 "resample the cycle to a longer time step or split it")
    arrays = pack.pack_variants([vehicle])
    arrays.params[0, pack.COLUMN_NUMBERS["SOC0"]] = float(soc0)
    columns = engine.series_columns_for(arrays, (0,))
    summary, series = engine.run_kernel(arrays, cycle, on_limit=on_limit, stop_at_soc=stop_at_soc, series_for=(0,),
                                        series_columns=columns)
    row = summary[0]
    raise_for_kernel_problems(row, cycle, on_limit, b.capacity_ah, float(soc0), out_of_charge=on_limit == "error",
                              limit_advice=limit_advice)
    steps = int(row[engine.SUMMARY_COLUMNS.index("steps_done")])
    return simulation_result(vehicle, cycle, name, row, series[0, :steps], float(soc0), columns=columns)


def simulation_result(vehicle: Vehicle, cycle: DriveCycle, name, row: np.ndarray, per_step: np.ndarray, soc0: float,
                      columns=engine.SERIES_COLUMNS):
    """The SimulationResult of one variant: its time series from the kernel's per-step outputs
    (``columns``: which, in order), its ledger and summary from the kernel's accumulators (so a single
    run and a batch row agree to the bit)."""
    n = per_step.shape[0] + 1
    t = np.asarray(cycle.time_s, dtype=float)[:n]
    h = np.diff(t)
    v_cycle = np.asarray(cycle.speed_m_per_s, dtype=float)[:n]
    col = {c: per_step[:, i] for i, c in enumerate(columns)}
    emf0 = float(vehicle.battery.emf_at(soc0))
    _check_finite(per_step, t, columns)
    thermal = uses_thermal_models(vehicle)
    float_columns = _THERMAL_FLOAT_COLUMNS if thermal else _FLOAT_COLUMNS

    # one float block in pandas' own layout (a row per column), filled in place
    block = np.empty((len(float_columns), n))
    block[0] = t
    block[1, 0] = v_cycle[0]
    block[1, 1:] = col["speed_m_per_s"]
    v = block[1]
    block[2] = v_cycle
    block[3] = np.asarray(cycle.grade_rad, dtype=float)[:n]
    block[4:, 0] = 0.0
    np.cumsum(col["distance_step_m"], out=block[4, 1:])
    block[5, 1:] = np.diff(v) / h
    for i, c in enumerate(_step_positions(columns), start=6):
        block[i, 1:] = per_step[:, c]  # column by column: no temporary copy (a day at 10 Hz stays small)
    for c, value in (("battery_voltage_v", emf0), ("battery_emf_v", emf0), ("soc", soc0)):
        block[_FLOAT_COLUMNS.index(c), 0] = value
    if thermal:
        _thermal_block(block, col, row)
    p_shaft = col["motor_shaft_power_w"]
    codes = np.full(n, MODES.index("idle"), dtype=np.int8)
    codes[1:][p_shaft > 0.0] = MODES.index("motoring")
    codes[1:][p_shaft < 0.0] = MODES.index("regenerating")
    mode = pd.Categorical.from_codes(codes, dtype=_MODE_DTYPE)
    miss = np.zeros(n, dtype=bool)
    miss[1:] = (v_cycle[1:] - v[1:]) > engine.MISS_TOLERANCE_M_PER_S
    gear = np.ones(n, dtype=np.int64)  # the first gear at the start
    gear[1:] = col["gear"]
    columns = (_THERMAL_COLUMN_INDEX if thermal else _COLUMNS).view()  # a new Index on the shared labels
    if _frame_from_blocks is not None:
        # the four blocks as they are (inserting columns into a frame costs ten times more)
        placement = _THERMAL_PLACEMENT if thermal else (_FLOAT_PLACEMENT, _MODE_PLACEMENT, _MISS_PLACEMENT, _GEAR_PLACEMENT)
        ts = _frame_from_blocks([(block, placement[0]), (mode, placement[1]), (miss[None, :], placement[2]),
                                 (gear[None, :], placement[3])], index=pd.RangeIndex(n), columns=columns)
    else:
        ts = pd.DataFrame(block.T, columns=columns[:-3], copy=False)
        ts["mode"] = mode
        ts["trace_miss"] = miss
        ts["gear"] = gear
    # the ledger from the kernel's accumulators, so that a single run and a batch agree to the bit
    s = {c: float(row[i]) for i, c in enumerate(engine.SUMMARY_COLUMNS)}
    ledger = EnergyLedger(tuple(
        LedgerEntry(key, s[key], side, text) for key, side, text in (
            ("battery_chemical_energy_j", "supply", "Energy from the battery's chemical store, E I (net)"),
            ("battery_internal_loss_j", "use", "Ohmic loss in the battery, R I^2"),
            ("aux_energy_j", "use", "Auxiliary load"),
            ("hvac_energy_j", "use", "Cabin heating and cooling (HVAC electrical energy)"),
            ("pack_heater_energy_j", "use", "Pack heater"),
            ("converter_loss_j", "use", "Converter/inverter loss"),
            ("motor_loss_j", "use", "Motor loss (electrical minus shaft power)"),
            ("transmission_loss_j", "use", "Transmission loss"),
            ("friction_brake_energy_j", "use", "Braking energy taken by the friction brakes"),
            ("wheel_energy_positive_j", "use", "Wheel energy while driving (tractive)"),
            ("wheel_energy_negative_j", "use", "Wheel energy while braking (negative)"),
            ("battery_terminal_energy_j", "info", "Energy at the battery terminals (net, discharge positive)"),
            ("aero_energy_j", "info", "Wheel energy against aerodynamic drag (eq. 1)"),
            ("rolling_energy_j", "info", "Wheel energy against rolling resistance (eq. 2)"),
            ("grade_energy_j", "info", "Wheel energy against gradient (eq. 3; net)"),
            ("inertia_energy_j", "info", "Change of kinetic energy (eq. 4; net)"),
        )
    ))
    distance_m = s["distance_m"]
    terminal = ledger["battery_terminal_energy_j"]
    window_at = s["soc_window_left_at_s"]
    empty_at = s["battery_out_of_charge_at_s"]
    empty_k = int(np.searchsorted(t, empty_at)) if np.isfinite(empty_at) else None
    summary = {
        "vehicle": vehicle.name,
        "cycle": cycle.name,
        "distance_m": s["distance_m"],
        "cycle_distance_m": float(cycle.distance_m),
        "duration_s": float(t[-1] - t[0]),
        **ledger.as_dict(),
        "energy_balance_residual_relative": ledger.residual_j / ledger.throughput_j if ledger.throughput_j else 0.0,
        "regen_energy_j": s["regen_energy_j"],
        "motor_regen_shaft_energy_j": s["motor_regen_shaft_energy_j"],
        "consumption_wh_per_km": terminal / 3600.0 / (distance_m / 1e3) if distance_m > 0 else None,
        "consumption_chemical_wh_per_km": (ledger["battery_chemical_energy_j"] / 3600.0 / (distance_m / 1e3)
                                           if distance_m > 0 else None),
        "soc_start": soc0,
        "soc_end": s["soc_end"],
        "soc_min_reached": s["soc_min_reached"],
        "soc_window_left": bool(np.isfinite(window_at)),
        "soc_window_left_at_s": float(window_at) if np.isfinite(window_at) else None,
        "battery_out_of_charge_at_s": float(empty_at) if empty_k is not None else None,
        "battery_out_of_charge_distance_m": float(block[_FLOAT_COLUMNS.index("distance_m"), empty_k]) if empty_k is not None else None,
        "trace_miss_s": s["trace_miss_s"],
        "trace_miss_max_speed_deficit_m_per_s": s["trace_miss_max_speed_deficit_m_per_s"],
        "limited_steps_in_cycle": int(s["limited_steps_in_cycle"]),
        "max_motor_power_w": s["max_motor_power_w"],
        "max_battery_power_w": s["max_battery_power_w"],
        "min_battery_voltage_v": s["min_battery_voltage_v"],
        "max_battery_current_a": s["max_battery_current_a"],
    }
    if thermal:  # the temperatures of a model the vehicle lacks (a [cabin] without a [pack_thermal]) are None
        summary.update({k: s[k] if not k.endswith("_k") or np.isfinite(s[k]) else None for k in THERMAL_SUMMARY})
    return SimulationResult(timeseries=ts, ledger=ledger, summary=summary, name=name or f"{vehicle.name} on {cycle.name}",
                            parameters={"vehicle": vehicle.to_dict(), "cycle": cycle.name})


def _thermal_block(block: np.ndarray, col: dict, row: np.ndarray) -> None:
    """The thermal columns of a run: row 0 the start (temperatures at their start values, no power)."""
    start = len(_FLOAT_COLUMNS)
    for i, c in enumerate(THERMAL_COLUMNS, start=start):
        block[i, 1:] = col[c]
    block[start:, 0] = 0.0
    summary = dict(zip(engine.SUMMARY_COLUMNS, row))
    first = {"ambient_temperature_k": col["ambient_temperature_k"][0],
             "cabin_temperature_k": summary["cabin_temperature_start_k"],
             "pack_temperature_k": summary["pack_temperature_start_k"],
             **{k: col[k][0] for k in ("battery_charge_limit_w", "rolling_resistance_factor", "transmission_efficiency",
                                       "battery_resistance_ohm")}}
    for key, value in first.items():
        block[_THERMAL_FLOAT_COLUMNS.index(key), 0] = value
    for key in ("cabin_temperature_k", "pack_temperature_k"):  # NaN where the model is off
        if not np.isfinite(first[key]):
            block[_THERMAL_FLOAT_COLUMNS.index(key)] = np.nan


def _check_finite(per_step: np.ndarray, t: np.ndarray, columns=engine.SERIES_COLUMNS) -> None:
    """Refuse a run with a non-finite value, naming the quantity and the time."""
    if np.isfinite(per_step).all():
        return
    bad = ~np.isfinite(per_step)
    if "battery_charge_limit_w" in columns:  # inf: no charge limit (thermal models)
        c = columns.index("battery_charge_limit_w")
        bad[:, c] = np.isnan(per_step[:, c])
    if bad.any():
        k, c = (int(x) for x in np.argwhere(bad)[0])
        raise InfeasibleDemandError(
            f"{columns[c]} is not finite at t = {t[k + 1]:g} s (step {k + 1}); the demand is beyond "
            "what the model can represent there"
        )
