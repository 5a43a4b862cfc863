"""Parameter sweeps: a TOML specification, a design of variants, and a resumable chunked run.

A sweep specification names a base vehicle, one or more cycles and either a grid (the cartesian
product of lists or ranges of values) or a Monte Carlo design (a distribution per parameter, a
sample count, a seed and a sampling method from :mod:`scipy.stats.qmc`)::

    name = "capacity x mass"
    vehicle = "chevrolet_bolt_2017"        # preset or vehicle TOML path (relative to this file)
    cycles = ["wltc_class3b", "udds"]      # built-in names, 'wltc_class3b:low', or CSV paths
    chunk_size = 5000
    [grid]
    "battery.capacity_ah" = [120, 160, 200]
    "body.mass_kg" = { start = 1500, stop = 2100, num = 7 }

:func:`read_sweep_spec` checks it (one-line :class:`~tractive.errors.InvalidInputError` naming the
key); :meth:`SweepSpec.design` gives one row per variant; :func:`run_sweep` runs the design in
chunks through :func:`tractive.chain.batch.simulate_batch`, one Parquet file per chunk, and can resume an
interrupted run. See ``docs/sweeps.md``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
import stat
import sys
import time
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from tractive.chain import pack
from tractive.chain.kernel import set_kernel_threads
from tractive.errors import InvalidInputError
from tractive._checks import check_memory, describe_value, keyword_hints, suggest
from tractive._files import describe_path, special_file_kind
from tractive._progress import Progress

__all__ = ["SweepSpec", "MonteCarlo", "Distribution", "read_sweep_spec", "sweep_spec_from_dict", "run_sweep",
           "read_sweep_table", "read_manifest", "MANIFEST", "LEGACY_MANIFEST", "DISTRIBUTIONS", "METHODS"]

#: Name of the manifest file of a sweep's output folder (``_``-prefixed, as the Hive convention names
#: the files beside a dataset's parts: pandas, pyarrow and dask read the folder as one table).
MANIFEST = "_sweep.json"
#: Manifest name of folders written before it was ``_``-prefixed (read, and renamed on a resume).
LEGACY_MANIFEST = "sweep.json"
_REPORT_DIRS = ("_report", "report")  # the report folder, then its name in older folders
_FORMAT_VERSION = 1
_TOP_KEYS = ("name", "description", "vehicle", "cycles", "chunk_size", "on_limit", "pack_specific_energy_wh_per_kg",
             "grid", "monte_carlo")
_MC_KEYS = ("samples", "seed", "method", "parameters")
METHODS = ("sobol", "latin_hypercube", "random", "saltelli")
#: Distributions of a Monte Carlo parameter and their keys.
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncated_normal": ("mean", "std", "low", "high"),
    "lognormal": ("median", "sigma"),
    "triangular": ("low", "mode", "high"),
}
_DEFAULT_CHUNK = 5000
#: Seconds to wait for a dask scheduler to answer before giving up.
SCHEDULER_TIMEOUT_S = 3.0
#: Most variants a sweep may hold (the design is built in memory).
MAX_VARIANTS = 5_000_000
_U_EPS = 2.0 ** -53  # keeps uniform draws off 0 and 1 so that no ppf is infinite


# -- the specification ----------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Distribution:
    """A distribution of one Monte Carlo parameter: ``kind`` of :data:`DISTRIBUTIONS`, its numbers."""

    kind: str
    args: tuple[tuple[str, float], ...]

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Values at the quantiles ``u`` (in (0, 1))."""
        from scipy import stats

        a = dict(self.args)
        if self.kind == "uniform":
            return a["low"] + u * (a["high"] - a["low"])
        if self.kind == "normal":
            return stats.norm.ppf(u, loc=a["mean"], scale=a["std"])
        if self.kind == "truncated_normal":
            lo, hi = (a["low"] - a["mean"]) / a["std"], (a["high"] - a["mean"]) / a["std"]
            return stats.truncnorm.ppf(u, lo, hi, loc=a["mean"], scale=a["std"])
        if self.kind == "lognormal":
            return stats.lognorm.ppf(u, a["sigma"], scale=a["median"])
        if self.kind == "triangular":
            width = a["high"] - a["low"]
            return stats.triang.ppf(u, (a["mode"] - a["low"]) / width, loc=a["low"], scale=width)
        raise AssertionError(self.kind)  # pragma: no cover - checked when parsed

    def to_dict(self) -> dict:
        return {"distribution": self.kind, **dict(self.args)}


@dataclasses.dataclass(frozen=True)
class MonteCarlo:
    """A Monte Carlo design: ``samples`` draws of every parameter's distribution."""

    samples: int
    seed: int
    method: str
    parameters: tuple[tuple[str, Distribution], ...]

    @property
    def n_variants(self) -> int:
        """Rows of the design: ``samples``, or ``samples * (parameters + 2)`` for ``saltelli``."""
        d = len(self.parameters)
        return self.samples * (d + 2) if self.method == "saltelli" else self.samples

    def uniforms(self) -> np.ndarray:
        """The ``(variants, parameters)`` matrix of uniform draws in (0, 1), deterministic for the seed.

        ``saltelli``: a scrambled Sobol sequence in twice the dimensions splits into two independent
        matrices A and B (``samples`` rows each); the design is A, B, then for every parameter i the
        matrix A with column i taken from B (Saltelli 2010), from which the report estimates first-
        and total-order Sobol indices.
        """
        from scipy.stats import qmc

        d = len(self.parameters)
        if self.method == "saltelli":
            ab = qmc.Sobol(2 * d, scramble=True, rng=self.seed).random_base2(int(math.log2(self.samples)))
            a, b = ab[:, :d], ab[:, d:]
            blocks = [a, b]
            for i in range(d):
                mixed = a.copy()
                mixed[:, i] = b[:, i]
                blocks.append(mixed)
            return np.clip(np.vstack(blocks), _U_EPS, 1.0 - _U_EPS)
        if self.method == "sobol":
            u = qmc.Sobol(d, scramble=True, rng=self.seed).random_base2(int(math.log2(self.samples)))
        elif self.method == "latin_hypercube":
            u = qmc.LatinHypercube(d, rng=self.seed).random(self.samples)
        else:
            u = np.random.default_rng(self.seed).random((self.samples, d))
        return np.clip(u, _U_EPS, 1.0 - _U_EPS)


@dataclasses.dataclass(frozen=True, eq=False)
class SweepSpec:
    """A checked sweep specification (see :func:`read_sweep_spec`)."""

    name: str
    vehicle_ref: str
    vehicle: Any
    cycle_refs: tuple[str, ...]
    cycles: tuple
    chunk_size: int = _DEFAULT_CHUNK
    on_limit: str = "continue"
    grid: tuple[tuple[str, tuple[float, ...]], ...] | None = None
    monte_carlo: MonteCarlo | None = None
    description: str = ""
    pack_specific_energy_wh_per_kg: float | None = None

    def __eq__(self, other) -> bool:
        """The same specification: the same plain data, base vehicle and cycles."""
        if not isinstance(other, SweepSpec):
            return NotImplemented
        return (self.to_dict() == other.to_dict() and _vehicle_text(self.vehicle) == _vehicle_text(other.vehicle)
                and _cycles_hash(self.cycles) == _cycles_hash(other.cycles))

    __hash__ = None

    @property
    def kind(self) -> str:
        return "grid" if self.grid is not None else "monte_carlo"

    @property
    def parameters(self) -> list[str]:
        """The varied parameter keys, in design-column order."""
        items = self.grid if self.grid is not None else self.monte_carlo.parameters
        return [k for k, _ in items]

    def design(self) -> pd.DataFrame:
        """One row per variant, one column per parameter (float); the row number is the variant.

        A grid is the cartesian product with the first parameter varying slowest; a Monte Carlo
        design is the same for the same seed on every machine.
        """
        if self.grid is not None:
            axes = np.meshgrid(*(np.asarray(v, dtype=float) for _, v in self.grid), indexing="ij")
            return pd.DataFrame({k: a.ravel() for k, a in zip(self.parameters, axes)}, columns=self.parameters)
        u = self.monte_carlo.uniforms()
        # extreme distribution parameters give inf or nan here; the range check refuses those
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            cols = {k: np.asarray(dist.ppf(u[:, i]), dtype=float)
                    for i, (k, dist) in enumerate(self.monte_carlo.parameters)}
        return pd.DataFrame(cols, columns=self.parameters)

    @property
    def pack_mass_kg_per_ah(self) -> float | None:
        """Mass a pack gains per A h of capacity, ``mean EMF / specific energy`` [kg/(A h)], when the
        spec couples the mass to the capacity (``pack_specific_energy_wh_per_kg``); else None."""
        if self.pack_specific_energy_wh_per_kg is None:
            return None
        b = self.vehicle.battery
        s = np.linspace(0.0, 1.0, 401)
        e = b.emf_at(s)
        mean_emf_v = float(np.sum(0.5 * (e[1:] + e[:-1]) * np.diff(s)))
        return mean_emf_v / self.pack_specific_energy_wh_per_kg

    def kernel_variations(self, design: pd.DataFrame) -> dict:
        """The values the engine runs for rows of the design: the design's columns and, when the spec
        couples pack mass to capacity, ``body.mass_kg`` (the design's or the base vehicle's) plus the
        pack's change of mass, ``(capacity_ah - base capacity_ah) * pack_mass_kg_per_ah``."""
        out = {k: design[k].to_numpy() for k in design.columns}
        per_ah = self.pack_mass_kg_per_ah
        if per_ah is not None:
            base = out.get("body.mass_kg", np.full(len(design), self.vehicle.body.mass_kg))
            out["body.mass_kg"] = base + (out["battery.capacity_ah"] - self.vehicle.battery.capacity_ah) * per_ah
        return out

    @property
    def n_variants(self) -> int:
        if self.grid is not None:
            return math.prod(len(v) for _, v in self.grid)
        return self.monte_carlo.n_variants

    @property
    def n_chunks(self) -> int:
        return -(-self.n_variants // self.chunk_size)

    def to_dict(self) -> dict:
        """The specification as plain data (what the manifest records)."""
        out = {"name": self.name, "description": self.description, "vehicle": self.vehicle_ref,
               "cycles": list(self.cycle_refs), "chunk_size": self.chunk_size, "on_limit": self.on_limit}
        if self.pack_specific_energy_wh_per_kg is not None:
            out["pack_specific_energy_wh_per_kg"] = self.pack_specific_energy_wh_per_kg
        if self.grid is not None:
            out["grid"] = {k: list(v) for k, v in self.grid}
        else:
            mc = self.monte_carlo
            out["monte_carlo"] = {"samples": mc.samples, "seed": mc.seed, "method": mc.method,
                                  "parameters": {k: d.to_dict() for k, d in mc.parameters}}
        return out


def _fail(where: str, message: str) -> InvalidInputError:
    return InvalidInputError(_one_line(f"{where}{message}"))


def _one_line(text) -> str:
    return " ".join(str(text).split())


def _unknown_keys(data: dict, allowed, where: str, what: str) -> None:
    for key in data:
        if key not in allowed:
            raise _fail(where, f"unknown {what} {key!r}{suggest(str(key), allowed)}; allowed: {', '.join(allowed)}")


def _number(value, label: str, where: str) -> float:
    if not isinstance(value, bool) and isinstance(value, (int, float)):
        try:
            v = float(value)
        except OverflowError:
            v = math.inf
        if math.isfinite(v):
            return v
    raise _fail(where, f"{label} must be a finite number, got {describe_value(value)}")


def _integer(value, label: str, where: str, *, ge: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(where, f"{label} must be a whole number, got {describe_value(value)}")
    if value < ge:
        raise _fail(where, f"{label} = {value} must be >= {ge}")
    return value


def _check_key(key, where: str) -> str:
    if key not in pack.VARIABLE_PARAMETERS:
        raise _fail(where, f"parameter {key!r} cannot be varied{suggest(str(key), pack.VARIABLE_PARAMETERS)}; "
                           f"allowed: {pack.variable_parameters_text()}")
    return key


def _choice_number(key: str, value, label: str, where: str) -> float:
    """A grid value of a choice parameter (``hvac.heater``): its name, or its number as the design holds it."""
    choices = pack.VARIABLE_CHOICES[key]
    if isinstance(value, str):
        if value not in choices:
            allowed = ", ".join(f"{c!r} ({k})" for k, c in enumerate(choices))
            raise _fail(where, f"{label} = {describe_value(value)} is not known{suggest(value, choices)}; "
                               f"allowed: {allowed}")
        return float(choices.index(value))
    return _number(value, label, where)  # a number: its range (a choice's number) is checked with the design


def _grid_values(key: str, value, where: str, before: int = 1) -> tuple[float, ...]:
    """The values of one grid axis; ``before`` is the product of the axes before it, and the count
    times that is checked against :data:`MAX_VARIANTS` before any value is built."""
    label = f"grid.{key}"

    def check_count(count: int) -> None:
        if count * before > MAX_VARIANTS:
            raise _fail(where, f"[grid] holds {count * before:.6g} variants; a sweep holds at most {MAX_VARIANTS:,} "
                               f"(checked at {label}, before its values are built)")

    if isinstance(value, list):
        if not value:
            raise _fail(where, f"{label} is an empty list; give at least one value")
        check_count(len(value))
        vals = [_choice_number(key, v, f"{label}[{i}]", where) if key in pack.VARIABLE_CHOICES
                else _number(v, f"{label}[{i}]", where) for i, v in enumerate(value)]
        if len(set(vals)) != len(vals):
            raise _fail(where, f"{label} repeats a value")
        return tuple(vals)
    if isinstance(value, dict):
        has_num, has_step = "num" in value, "step" in value
        _unknown_keys(value, ("start", "stop", "num", "step"), where, f"key of {label}")
        if "start" not in value or "stop" not in value or has_num == has_step:
            raise _fail(where, f"{label} must be a list or {{start, stop, num}} or {{start, stop, step}}, "
                               f"got keys {', '.join(value) or 'none'}")
        start, stop = _number(value["start"], f"{label}.start", where), _number(value["stop"], f"{label}.stop", where)
        if has_num:
            num = _integer(value["num"], f"{label}.num", where, ge=1)
            if num > MAX_VARIANTS:
                raise _fail(where, f"{label}.num = {describe_value(num)} is too many; a sweep holds at most "
                                   f"{MAX_VARIANTS:,} variants")
            check_count(num)
            if num > 1 and stop == start:
                raise _fail(where, f"{label}: start and stop are equal ({start:g}) with num = {num}")
            if num == 1 and stop != start:  # linspace would give start alone: both ends are promised
                raise _fail(where, f"{label}: num = 1 gives one value, but start ({start:g}) and stop ({stop:g}) "
                                   "differ and a range holds both ends; give num >= 2, or one value as a list")
            with np.errstate(all="ignore"):  # an overflowing span gives inf, which the range check refuses
                return tuple(float(x) for x in np.linspace(start, stop, num))
        step = _number(value["step"], f"{label}.step", where)
        if step == 0 or (stop - start) * step < 0:
            raise _fail(where, f"{label}: step {step:g} does not lead from {start:g} to {stop:g}")
        steps = (stop - start) / step * (1 + 1e-12) + 1e-9
        if not steps < MAX_VARIANTS:
            raise _fail(where, f"{label}: step {step:g} from {start:g} to {stop:g} gives too many values; "
                               f"a sweep holds at most {MAX_VARIANTS:,} variants")
        count = int(math.floor(steps)) + 1
        check_count(count)
        return tuple(float(start + i * step) for i in range(count))
    raise _fail(where, f"{label} must be a list of numbers or a range table, got {describe_value(value)}")


def _distribution(key: str, value, where: str) -> Distribution:
    label = f"monte_carlo.parameters.{key}"
    if not isinstance(value, dict):
        raise _fail(where, f"{label} must be a table such as {{ distribution = \"uniform\", low = 1, high = 2 }}, "
                           f"got {describe_value(value)}")
    kind = value.get("distribution")
    if kind not in DISTRIBUTIONS:
        raise _fail(where, f"{label}: unknown distribution {kind!r}{suggest(str(kind), DISTRIBUTIONS)}; "
                           f"allowed: {', '.join(DISTRIBUTIONS)}")
    names = DISTRIBUTIONS[kind]
    _unknown_keys({k: v for k, v in value.items() if k != "distribution"}, names, where, f"key of {label} ({kind})")
    missing = [n for n in names if n not in value]
    if missing:
        raise _fail(where, f"{label}: a {kind} distribution needs {', '.join(names)}; missing {', '.join(missing)}")
    a = {n: _number(value[n], f"{label}.{n}", where) for n in names}
    for n in ("std", "sigma", "median"):
        if n in a and a[n] <= 0:
            raise _fail(where, f"{label}.{n} = {a[n]:g} must be > 0")
    if "low" in a and "high" in a and not a["low"] < a["high"]:
        raise _fail(where, f"{label}: low ({a['low']:g}) must be below high ({a['high']:g})")
    if kind == "triangular" and not a["low"] <= a["mode"] <= a["high"]:
        raise _fail(where, f"{label}: mode ({a['mode']:g}) must lie between low and high")
    return Distribution(kind, tuple((n, a[n]) for n in names))


def _monte_carlo(data, where: str) -> MonteCarlo:
    if not isinstance(data, dict):
        raise _fail(where, f"[monte_carlo] must be a table, got {describe_value(data)}")
    _unknown_keys(data, _MC_KEYS, where, "key of [monte_carlo]")
    if "samples" not in data:
        raise _fail(where, "[monte_carlo] needs samples (the number of variants)")
    samples = data["samples"]
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise _fail(where, f"monte_carlo.samples must be a whole number >= 1, got {describe_value(samples)}")
    if samples > MAX_VARIANTS:
        raise _fail(where, f"monte_carlo.samples = {describe_value(samples)} is too many; a sweep holds at most {MAX_VARIANTS:,}")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2 ** 63:
        raise _fail(where, f"monte_carlo.seed must be a whole number from 0 to 2**63 - 1, got {describe_value(seed)}")
    method = data.get("method", "sobol")
    if method not in METHODS:
        raise _fail(where, f"unknown monte_carlo.method {method!r}{suggest(str(method), METHODS)}; "
                           f"allowed: {', '.join(METHODS)}")
    if method in ("sobol", "saltelli") and samples & (samples - 1):
        lo = 1 << (samples.bit_length() - 1)
        raise _fail(where, f"monte_carlo.samples = {samples}: Sobol sampling needs a power of 2 ({lo} or {2 * lo}); "
                           "or use method = \"latin_hypercube\"")
    params = data.get("parameters")
    if not isinstance(params, dict) or not params:
        raise _fail(where, "[monte_carlo.parameters] must give at least one parameter's distribution")
    mc = MonteCarlo(samples, seed, method,
                    tuple((_check_key(k, where), _distribution(k, v, where)) for k, v in params.items()))
    if mc.n_variants > MAX_VARIANTS:
        raise _fail(where, f"monte_carlo gives {mc.n_variants:,} variants; a sweep holds at most {MAX_VARIANTS:,}")
    return mc


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


def _load_cycles(refs, base_dir: Path, where: str):
    from tractive.cycles.csv import read_cycle_csv
    from tractive.cycles.library import load_cycle

    if isinstance(refs, str):
        refs = [refs]
    if not isinstance(refs, list) or not refs or not all(isinstance(r, str) for r in refs):
        raise _fail(where, f"cycles must be a non-empty list of cycle names or CSV paths, got {describe_value(refs)}")
    cycles = []
    for ref in refs:
        path = Path(ref) if Path(ref).is_absolute() else base_dir / ref
        try:
            cycles.append(read_cycle_csv(path) if ref.lower().endswith(".csv") or _is_file(path) else load_cycle(ref))
        except InvalidInputError as exc:
            raise _fail(where, f"cycles: {_one_line(exc)}") from None
        except (OSError, ValueError) as exc:  # a name too long for a file name, a NUL in it
            raise _fail(where, f"cycles: cannot read {describe_value(ref)}: {exc}") from None
    names = [c.name for c in cycles]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup is not None:
        raise _fail(where, f"cycles: {dup!r} is given twice")
    return tuple(refs), tuple(cycles)


@keyword_hints
def sweep_spec_from_dict(data: dict, *, base_dir=".", where: str = "") -> SweepSpec:
    """A :class:`SweepSpec` from a parsed TOML mapping; relative paths are taken from ``base_dir``."""
    from tractive.vehicle.presets import load_vehicle

    if not isinstance(data, dict):
        raise _fail(where, f"a sweep specification must be a table, got {describe_value(data)}")
    base_dir = Path(base_dir)
    _unknown_keys(data, _TOP_KEYS, where, "key")
    if ("grid" in data) == ("monte_carlo" in data):
        raise _fail(where, "give exactly one of [grid] and [monte_carlo]" +
                    (", not both" if "grid" in data else "; neither is given"))
    name = data.get("name", "sweep")
    description = data.get("description", "")
    for label, text in (("name", name), ("description", description)):
        if not isinstance(text, str):
            raise _fail(where, f"{label} must be a string, got {describe_value(text)}")
    vehicle_ref = data.get("vehicle")
    if not isinstance(vehicle_ref, str) or not vehicle_ref:
        raise _fail(where, f"vehicle must name a preset or a vehicle TOML file, got {describe_value(vehicle_ref)}")
    path = Path(vehicle_ref) if Path(vehicle_ref).is_absolute() else base_dir / vehicle_ref
    try:
        vehicle = load_vehicle(path if (vehicle_ref.lower().endswith(".toml") or _is_file(path)) else vehicle_ref)
    except InvalidInputError as exc:
        raise _fail(where, f"vehicle: {_one_line(exc)}") from None
    except (OSError, ValueError) as exc:  # a name too long for a file name, a NUL in it
        raise _fail(where, f"vehicle: cannot read {describe_value(vehicle_ref)}: {exc}") from None
    if "cycles" not in data:
        raise _fail(where, "cycles is missing: give a list of cycle names or CSV paths")
    cycle_refs, cycles = _load_cycles(data["cycles"], base_dir, where)
    chunk_size = data.get("chunk_size", _DEFAULT_CHUNK)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise _fail(where, f"chunk_size must be a whole number >= 1, got {describe_value(chunk_size)}")
    on_limit = data.get("on_limit", "continue")
    if on_limit not in ("continue", "error"):
        raise _fail(where, f"on_limit must be 'continue' or 'error', got {describe_value(on_limit)}")
    specific = data.get("pack_specific_energy_wh_per_kg")
    if specific is not None:
        specific = _number(specific, "pack_specific_energy_wh_per_kg", where)
        if not 10.0 <= specific <= 2000.0:
            raise _fail(where, f"pack_specific_energy_wh_per_kg = {specific:g} is out of range; allowed: 10 to 2000 "
                               "Wh/kg (cells are about 150-300, packs 100-200)")
    grid = mc = None
    if "grid" in data:
        if not isinstance(data["grid"], dict) or not data["grid"]:
            raise _fail(where, "[grid] must give at least one parameter")
        axes, total = [], 1
        for k, v in data["grid"].items():  # each axis counted against what the others leave, before it is built
            values = _grid_values(_check_key(k, where), v, where, before=total)
            axes.append((k, values))
            total *= len(values)
        grid = tuple(axes)
    else:
        mc = _monte_carlo(data["monte_carlo"], where)
    spec = SweepSpec(name=name, description=description, vehicle_ref=vehicle_ref, vehicle=vehicle,
                     cycle_refs=cycle_refs, cycles=cycles, chunk_size=chunk_size, on_limit=on_limit, grid=grid,
                     monte_carlo=mc, pack_specific_energy_wh_per_kg=specific)
    if specific is not None:
        if "battery.capacity_ah" not in spec.parameters:
            raise _fail(where, "pack_specific_energy_wh_per_kg couples the mass to battery.capacity_ah, which the "
                               "design does not vary; vary it or leave the key out")
        _validate(spec, spec.kernel_variations(spec.design()), where, "pack_specific_energy_wh_per_kg (the mass "
                  "with the pack's change)")
    if grid is not None:
        for k, (key, values) in enumerate(grid):  # each axis alone: the message names the value's first variant
            _validate(spec, {key: np.asarray(values)}, where, f"grid.{key}",
                      variant_step=math.prod(len(v) for _, v in grid[k + 1:]))
    else:
        design = spec.design()
        _validate(spec, {k: design[k].to_numpy() for k in design.columns}, where, "monte_carlo")
    return spec


#: Variants checked at a time (the check builds a parameter matrix of this many rows, pack.N_PARAMS columns).
_VALIDATE_SLICE = 65_536


def _validate(spec: SweepSpec, variations: dict, where: str, label: str, variant_step: int = 1) -> None:
    """Check every value against its range, in slices, so that the check's parameter matrix stays
    small (``n x pack.N_PARAMS`` floats at once, 103 columns: 4.1 GB at 5,000,000 variants).

    Value ``i`` is variant ``i * variant_step`` of the sweep: 1 for the whole design, the product of
    the later axes' lengths for one axis of a grid (its value ``i`` first appears in that variant)."""
    n = max(np.size(v) for v in variations.values())
    for start in range(0, n, _VALIDATE_SLICE):
        stop = min(n, start + _VALIDATE_SLICE)
        part = {k: (np.asarray(v)[start:stop] if np.size(v) > 1 else v) for k, v in variations.items()}
        try:
            pack.validate_variations(spec.vehicle, part, stop - start, first_variant=start * variant_step,
                                     variant_step=variant_step)
        except InvalidInputError as exc:
            message = str(exc)
            normal = label == "monte_carlo" and any(d.kind == "normal" for _, d in spec.monte_carlo.parameters)
            hint = " (a normal distribution is unbounded: try truncated_normal)" if normal else ""
            raise _fail(where, f"{label}: {message}{hint}") from None


@keyword_hints
def read_sweep_spec(path) -> SweepSpec:
    """Read and check a sweep specification TOML file.

    Raises
    ------
    InvalidInputError
        One line, naming the file and the key: an unknown key (with the nearest valid one), both
        or neither of ``[grid]`` and ``[monte_carlo]``, a parameter that cannot be varied, an empty
        list, a bad range, an unknown distribution or method, a non-positive sample count, or a
        value outside the parameter's range.
    """
    from tractive._files import as_path

    p = as_path(path, "sweep spec")
    where = f"sweep spec '{p}': "
    if (kind := special_file_kind(p)) is not None:  # a device, or a pipe whose reading would wait
        raise InvalidInputError(f"{where}is a {kind}, not a regular file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise InvalidInputError(f"{where}cannot be read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InvalidInputError(_one_line(f"{where}not UTF-8 text: {exc}")) from None
    try:
        data = tomllib.loads(text.removeprefix("\ufeff"))  # a byte-order mark, as some Windows editors write
    except ValueError as exc:  # TOMLDecodeError, or an integer of more than 4300 digits
        raise InvalidInputError(_one_line(f"{where}not valid TOML: {exc}")) from None
    except RecursionError:  # arrays or inline tables nested a few hundred deep
        raise InvalidInputError(f"{where}not valid TOML: arrays or inline tables are nested too deeply") from None
    return sweep_spec_from_dict(data, base_dir=p.parent, where=where)


# -- running ----------------------------------------------------------------------------------------

def _part_name(i: int) -> str:
    return f"part-{i:05d}.parquet"


def _fingerprint(spec: SweepSpec, design: pd.DataFrame) -> dict:
    """Everything that decides the numbers of a sweep, hashed."""
    h = hashlib.sha256()
    h.update(json.dumps(list(design.columns)).encode())
    h.update(np.ascontiguousarray(design.to_numpy(dtype="<f8")).tobytes())
    return {"design_hash": h.hexdigest(), "vehicle_hash": hashlib.sha256(_vehicle_text(spec.vehicle).encode()).hexdigest(),
            "cycles_hash": _cycles_hash(spec.cycles)}


def _vehicle_text(vehicle) -> str:
    """Every field of the vehicle, as the dataclass repr writes them (``Vehicle(name=..., body=Body(...))``):
    what the vehicle hash is made from (``Vehicle.__repr__`` itself is a short summary)."""
    fields = ", ".join(f"{f.name}={getattr(vehicle, f.name)!r}" for f in dataclasses.fields(vehicle) if f.repr)
    return f"{type(vehicle).__qualname__}({fields})"


def _cycles_hash(cycles) -> str:
    h = hashlib.sha256()
    for c in cycles:
        h.update(c.name.encode())
        for arr in (c.time_s, c.speed_m_per_s, c.grade_rad):
            h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
        if c.ambient_temperature_c is not None:  # the thermal models' ambient (a cycle without one hashes as before)
            h.update(b"ambient_temperature_c")
            h.update(np.ascontiguousarray(c.ambient_temperature_c, dtype="<f8").tobytes())
    return h.hexdigest()


def _manifest_fields(spec: SweepSpec, design: pd.DataFrame) -> dict:
    from tractive import __version__

    return {"format": _FORMAT_VERSION, "tractive_version": __version__, "on_limit": spec.on_limit, "spec": spec.to_dict(),
            "pack_specific_energy_wh_per_kg": spec.pack_specific_energy_wh_per_kg,
            "pack_mass_kg_per_ah": spec.pack_mass_kg_per_ah,
            "n_variants": len(design), "n_cycles": len(spec.cycles),
            "cycle_names": [c.name for c in spec.cycles],
            "base_capacity_ah": spec.vehicle.battery.capacity_ah,
            "base_usable_energy_j": spec.vehicle.battery.usable_energy_j, "chunk_size": spec.chunk_size,
            "n_chunks": spec.n_chunks, "parameters": list(design.columns), **_fingerprint(spec, design)}


def _manifest(spec: SweepSpec, design: pd.DataFrame) -> dict:
    manifest = _manifest_fields(spec, design)
    manifest["sweep_hash"] = _sweep_hash(manifest)
    return manifest


_MATCH_KEYS = ("format", "tractive_version", "on_limit", "pack_specific_energy_wh_per_kg", "n_variants", "n_cycles", "cycle_names", "chunk_size", "n_chunks", "parameters", "design_hash",
               "vehicle_hash", "cycles_hash")


# Memory of a sweep [bytes], measured (peak resident size less that of an idle process; docs/robustness.md):
# per variant and parameter (the design, its copies while it is built and hashed), per row of the
# result (a variant on a cycle: the table's columns, the Parquet tables read back and the sorted
# copy), per variant of a chunk in flight (the kernel's parameter and table matrices, its summary
# and the chunk's table), and a margin for the chunk's cycles and pyarrow's buffers.
_BYTES_PER_VARIANT_PARAMETER = 40
_BYTES_PER_ROW = 750
_BYTES_PER_CHUNK_VARIANT = 1_000


def check_sweep_memory(n_variants: int, n_parameters: int, n_cycles: int, chunk_size: int, workers: int = 1) -> None:
    """Refuse a sweep whose design, result table and chunks in flight exceed the memory budget.

    Raises
    ------
    InvalidInputError
        Naming the sizes and the budget (:data:`tractive._checks.MEMORY_BUDGET_BYTES`).
    """
    in_flight = min(chunk_size, n_variants) * max(1, workers)
    need = (n_variants * n_parameters * _BYTES_PER_VARIANT_PARAMETER + n_variants * n_cycles * _BYTES_PER_ROW
            + in_flight * n_cycles * _BYTES_PER_CHUNK_VARIANT)
    check_memory(need, 1, f"a sweep of {n_variants:,} variants x {n_cycles} cycle(s) x {n_parameters} parameter(s) "
                          f"in chunks of {chunk_size:,}",
                 "use fewer variants, cycles or a smaller chunk_size, or split the sweep into several")


def _chunk_rows(spec: SweepSpec, i: int) -> int:
    return (min(spec.n_variants, (i + 1) * spec.chunk_size) - i * spec.chunk_size) * len(spec.cycles)


#: Key of the Parquet metadata that tags a part file with the hash of its sweep (``sweep_hash``).
_TAG_KEY = b"tractive.sweep_hash"


def _sweep_hash(manifest: dict) -> str:
    """The hash of everything that decides a sweep's numbers (the keys a resume must match)."""
    return hashlib.sha256(json.dumps({k: manifest.get(k) for k in _MATCH_KEYS}, sort_keys=True).encode()).hexdigest()


def _part_state(path: Path, rows: int, tag: str | None) -> str:
    """``'done'``, or why not: ``'missing'``, ``'incomplete'`` (truncated, not Parquet, other row
    count, not a regular file) or ``'foreign'`` (tagged with another sweep's hash, or untagged)."""
    import pyarrow.parquet as pq

    try:
        st = os.lstat(path)
    except OSError:
        return "missing"
    if not stat.S_ISREG(st.st_mode):
        return "incomplete"
    try:
        meta = pq.read_metadata(path)
    except Exception:  # noqa: BLE001 - truncated or not Parquet: not done
        return "incomplete"
    if meta.num_rows != rows:
        return "incomplete"
    if tag is not None and (meta.metadata or {}).get(_TAG_KEY) != tag.encode():
        return "foreign"
    return "done"


def _part_complete(path: Path, rows: int, tag: str | None = None) -> bool:
    """A part file exists, its Parquet footer says it holds ``rows`` rows, and it carries ``tag``."""
    return _part_state(path, rows, tag) == "done"


def _compute_chunk(vehicle, cycles, variations: dict, start: int, on_limit: str) -> pd.DataFrame:
    """Rows of one chunk (variant numbers from ``start``): variant, cycle, parameters, summaries."""
    from tractive.chain.batch import BATCH_COLUMNS, simulate_batch

    table = simulate_batch(vehicle, list(cycles), variations, on_limit=on_limit, first_variant=start,  # numbered in the sweep
                           chunk_size=max(1, max(np.size(v) for v in variations.values())),
                           limit_advice='. Set on_limit = "continue" in the spec to run such variants at the '
                                        "achievable speed (their rows say so)").table  # the spec's key
    table["variant"] = table["variant"].to_numpy() + start
    cols = ["variant", "cycle", *variations, *(c for c in BATCH_COLUMNS if c in table.columns and c not in variations)]
    return table[cols]


def _with_design_columns(frame: pd.DataFrame, design: pd.DataFrame) -> pd.DataFrame:
    """A chunk's rows with the design's own columns and the mass simulated (pack coupling) beside them."""
    simulated = frame["body.mass_kg"].to_numpy()
    frame = frame.drop(columns=[c for c in frame.columns if c == "body.mass_kg" or c in design.columns])
    rows = frame["variant"].to_numpy()
    at = 2
    for k in design.columns:
        frame.insert(at, k, design[k].to_numpy()[rows])
        at += 1
    frame.insert(at, "simulated_mass_kg", simulated)
    return frame


def max_local_workers() -> int:
    """Most local worker processes a sweep starts: one a core (at least 2, the default of
    :func:`run_sweep`); more would only share the cores, each holding its own interpreter, numba
    and chunk."""
    return max(2, os.cpu_count() or 1)


def _init_worker(threads: int, parent_pid: int | None = None) -> None:  # pragma: no cover - in the workers
    if parent_pid is not None:
        _die_with_parent(parent_pid)
    warnings.simplefilter("error", RuntimeWarning)  # a number gone wrong is an error, not a line on stderr
    set_kernel_threads(threads)


#: prctl(2) option that asks the kernel to signal a process when its parent dies (Linux).
_PR_SET_PDEATHSIG = 1


def _die_with_parent(parent_pid: int) -> None:  # pragma: no cover - runs in the worker processes
    """End this worker process when the sweep's process dies, even by SIGKILL.

    On Linux the kernel sends SIGKILL to the worker when its parent dies (``prctl(PR_SET_PDEATHSIG)``).
    Everywhere a watchdog thread also polls ``os.getppid()`` every second and exits when the parent
    has changed (the worker was handed to another process); it runs whenever the compiled kernel
    lets go of the interpreter, so on other systems a worker may finish its chunk first.
    """
    import signal
    import threading

    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before the signal was armed
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="tractive-parent-watchdog", daemon=True).start()


def _progress(total: int, done: int, enabled: bool) -> Progress:
    """Progress of a sweep on stderr (a rich bar on a terminal, else a line a second)."""
    return Progress(total, done=done, label="sweep", unit="chunk", items="variants", enabled=enabled)


def _migrate(out: Path) -> str | None:
    """Rename the manifest (and report folder) of a folder written before they were ``_``-prefixed."""
    legacy, report = out / LEGACY_MANIFEST, out / _REPORT_DIRS[1]
    if not legacy.is_file() or (out / MANIFEST).exists():
        return None
    legacy.rename(out / MANIFEST)
    moved = f"{LEGACY_MANIFEST} -> {MANIFEST}"
    if report.is_dir() and not (out / _REPORT_DIRS[0]).exists():
        report.rename(out / _REPORT_DIRS[0])
        moved += f", {_REPORT_DIRS[1]}/ -> {_REPORT_DIRS[0]}/"
    return f"{out}: renamed {moved}, so that the folder reads as one dataset"


def _make_folder(out: Path) -> None:
    """Create the sweep folder (and its parents): a one-line error if that cannot be done."""
    from tractive._files import os_error

    try:
        if out.exists() and not out.is_dir():
            raise InvalidInputError(f"sweep output {describe_path(out)} exists and is not a folder")
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise os_error(exc, "create sweep folder", out) from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InvalidInputError(f"sweep folder {describe_path(out)} is not writable")


def _prepare(out: Path, manifest: dict, *, resume: bool, overwrite: bool) -> None:
    """Check what the (locked) folder holds against ``manifest``, clear it if asked, write the manifest."""
    from tractive._files import check_replaceable, write_json
    note = _migrate(out)
    if note is not None:
        sys.stderr.write(note + "\n")
    existing = out / MANIFEST
    parts = sorted(out.glob("part-*.parquet"))
    if check_replaceable(existing, overwrite=True):
        try:
            old = json.loads(existing.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            old = {}
        if not isinstance(old, dict):
            old = {}
        differs = [k for k in _MATCH_KEYS if old.get(k) != manifest.get(k)]
        if differs and not overwrite:
            raise InvalidInputError(f"{out} holds a different sweep ({', '.join(differs)} differ); choose another "
                                    "folder or pass --force (overwrite=True) to replace it")
        if not differs and not resume and not overwrite:
            raise InvalidInputError(f"{out} already holds this sweep; resume it, or pass --force (overwrite=True) "
                                    "to run it again from the start")
        if differs or not resume:
            _clear(out, parts)
    elif parts:
        if not overwrite:
            raise InvalidInputError(f"{out} holds part files but no {MANIFEST}; choose another folder or pass "
                                    "--force (overwrite=True) to replace them")
        _clear(out, parts)
    for stale in out.glob(".part-*.parquet.*.part"):  # temporary files of an interrupted write
        if stale.is_file() and not stale.is_symlink():
            stale.unlink(missing_ok=True)
    write_json(manifest, existing, overwrite=True)


def _clear(out: Path, parts) -> None:
    """Remove the part files and the report of a previous sweep (nothing else of the folder).

    Only regular files are removed, and nothing is followed through a link: a part file or a
    report folder that is a link (or anything but a regular file or a folder) is refused, before
    anything is removed.
    """
    from tractive._files import check_replaceable

    victims = [p for p in parts if check_replaceable(p, overwrite=True)]
    reports = []
    for report in (out / name for name in _REPORT_DIRS):
        st = report.lstat() if os.path.lexists(report) else None
        if st is None:
            continue
        if not stat.S_ISDIR(st.st_mode):
            kind = "symbolic link" if stat.S_ISLNK(st.st_mode) else "file"
            raise InvalidInputError(f"{report} is a {kind}, not the report folder of a sweep; tractive does not "
                                    "remove files through it: remove it yourself or choose another folder")
        reports.append(report)
        for pattern in ("grid_*.csv", "grid_*.png", "mc_*.csv", "mc_*.png", "report.html"):
            victims += [f for f in report.glob(pattern) if check_replaceable(f, overwrite=True)]
    for f in victims:
        f.unlink()
    for report in reports:
        if not any(report.iterdir()):
            report.rmdir()


def _main_is_importable() -> bool:
    """Whether spawned worker processes can re-import ``__main__`` (not so for ``python -`` or ``-c``)."""
    path = getattr(sys.modules.get("__main__"), "__file__", None)
    return path is None or os.path.exists(path)


def _write_part(frame: pd.DataFrame, path: Path, tag: str | None = None) -> None:
    """Write one chunk's rows, tagged (Parquet metadata) with the hash of its sweep."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from tractive._files import atomic_write

    table = pa.Table.from_pandas(frame, preserve_index=False)
    if tag is not None:
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), _TAG_KEY: tag.encode()})
    atomic_write(path, lambda fh: pq.write_table(table, fh), overwrite=True, mode="wb")


#: Schemes of a dask scheduler address (``tls`` for a cluster that accepts encrypted connections only).
SCHEDULER_SCHEMES = ("tcp", "tls", "ucx", "ws", "wss")
_ADDRESS = re.compile(r"(?:(?P<scheme>[A-Za-z][A-Za-z0-9+.-]*)://)?(?P<host>\[[0-9A-Fa-f:.]+\]|[^\s:/\[\]]+):(?P<port>[0-9]{1,5})")
#: Keys of the ``security`` mapping of :func:`run_sweep` (those of ``distributed.Security``).
SECURITY_KEYS = ("tls_ca_file", "tls_client_cert", "tls_client_key", "require_encryption")


def check_scheduler_address(address: str) -> str:
    """Refuse a malformed dask scheduler address (``SCHEME://HOST:PORT``); returns it."""
    m = _ADDRESS.fullmatch(address) if isinstance(address, str) else None
    scheme = (m.group("scheme") or "tcp").lower() if m else None
    if m is None or scheme not in SCHEDULER_SCHEMES or not 0 < int(m.group("port")) < 65536:
        raise InvalidInputError(f"scheduler address {describe_value(address)} is malformed; give SCHEME://HOST:PORT "
                                f"with SCHEME one of {', '.join(SCHEDULER_SCHEMES)} and PORT from 1 to 65535, such "
                                "as tcp://10.0.0.5:8786 or tls://scheduler.example.org:8786")
    return address


def _security(security, distributed):
    """``security`` as a ``distributed.Security`` (None: dask's configuration decides)."""
    if security is None or isinstance(security, distributed.Security):
        return security
    if not isinstance(security, dict):
        raise InvalidInputError(f"security must be None, a distributed.Security or a mapping of "
                                f"{', '.join(SECURITY_KEYS)}, got {describe_value(security)}")
    _unknown_keys(security, SECURITY_KEYS, "", "security option")
    files = {k: v for k, v in security.items() if k != "require_encryption" and v is not None}
    for key, path in files.items():
        if not isinstance(path, (str, os.PathLike)) or not os.path.isfile(path):
            raise InvalidInputError(f"security {key} = {describe_value(path)} is not a file (a PEM certificate or key)")
    return distributed.Security(**{k: os.fspath(v) for k, v in files.items()},
                                require_encryption=bool(security.get("require_encryption", bool(files))))


def _probe_scheduler(address: str, security=None) -> None:
    """Connect to ``address`` once and take its dask handshake, all within a deadline.

    ``distributed.Client`` bounds the connection by its timeout but not the handshake after it, so
    a server that accepts the connection and does not answer as a dask scheduler (a web server on
    that port) would hang it, or make it read a garbage frame length (a ``MemoryError``)."""
    import asyncio
    import threading

    from distributed.comm import connect
    from distributed.security import Security

    args = (security or Security()).get_connection_args("client")
    outcome: list = []

    async def probe() -> None:
        comm = await connect(address, timeout=f"{SCHEDULER_TIMEOUT_S:g}s", **args)
        await comm.close()

    def run() -> None:
        try:
            asyncio.run(asyncio.wait_for(probe(), 2 * SCHEDULER_TIMEOUT_S))
            outcome.append(None)
        except BaseException as exc:  # noqa: BLE001 - reported below, in the caller's thread
            outcome.append(exc)

    thread = threading.Thread(target=run, name="tractive-scheduler-probe", daemon=True)
    thread.start()
    thread.join(2 * SCHEDULER_TIMEOUT_S + 2.0)
    exc = outcome[0] if outcome else TimeoutError()
    if exc is None:
        return
    from distributed.comm.core import CommClosedError

    if isinstance(exc, CommClosedError):  # an OSError: it accepted, then hung up
        raise InvalidInputError(f"the dask scheduler {describe_path(address)} accepted the connection and closed it "
                                "without a dask handshake; is a dask scheduler listening at that address (and not "
                                "another service)?") from None
    if isinstance(exc, (TimeoutError, asyncio.TimeoutError)):  # an OSError too: before it
        raise InvalidInputError(f"the dask scheduler {describe_path(address)} accepted the connection but gave no dask "
                                f"handshake within {2 * SCHEDULER_TIMEOUT_S:g} s; is a dask scheduler listening at "
                                "that address (and not another service)?") from None
    if isinstance(exc, OSError):  # nothing listens, the host is unknown, TLS refused
        raise InvalidInputError(_one_line(f"cannot connect to the dask scheduler {describe_path(address)} within "
                                          f"{SCHEDULER_TIMEOUT_S:g} s: {exc or type(exc).__name__}")) from None
    raise InvalidInputError(_one_line(f"the dask scheduler {describe_path(address)} did not answer as a dask scheduler "
                                      f"({type(exc).__name__}: {exc}); is a dask scheduler listening at that address "
                                      "(and not another service)?")) from None


def _dask_client(scheduler, security=None):
    try:
        import distributed
    except ImportError:
        raise InvalidInputError("a dask scheduler needs dask.distributed: pip install 'tractive[dask]'") from None
    if isinstance(scheduler, distributed.Client):
        if security is not None:
            raise InvalidInputError("security applies to a scheduler address; a distributed.Client has its own")
        return scheduler, False
    if isinstance(scheduler, str):
        check_scheduler_address(scheduler)
        sec = _security(security, distributed)
        if scheduler.lower().startswith("tls://") and sec is None and not distributed.Security().require_encryption \
                and distributed.Security().tls_ca_file is None:
            raise InvalidInputError(f"scheduler {describe_value(scheduler)} uses TLS: give the certificates "
                                    "(--tls-ca-file, --tls-cert, --tls-key; security= in Python) or set them in "
                                    "dask's configuration (distributed.comm.tls)")
        _probe_scheduler(scheduler, sec)
        try:
            return distributed.Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S:g}s", **({"security": sec} if sec is not None else {})), True
        except (OSError, TimeoutError) as exc:
            raise InvalidInputError(_one_line(f"cannot connect to the dask scheduler {describe_path(scheduler)} within "
                                              f"{SCHEDULER_TIMEOUT_S:g} s: "
                                              f"{exc}")) from None
        except (ValueError, TypeError) as exc:  # what dask says of an address or TLS setting it cannot use
            raise InvalidInputError(_one_line(f"cannot use the dask scheduler {describe_path(scheduler)}: "
                                              f"{exc}")) from None
    raise InvalidInputError(f"scheduler must be None, a 'tcp://host:port' address or a distributed.Client, "
                            f"got {describe_value(scheduler)}")


@keyword_hints
def run_sweep(spec: SweepSpec, out_dir, *, scheduler=None, progress: bool = True, resume: bool = True,
              overwrite: bool = False, workers: int = 2, security=None) -> pd.DataFrame:
    """Run a sweep in chunks, one Parquet file per chunk, and return the whole table.

    Parameters
    ----------
    spec
        A :class:`SweepSpec` (see :func:`read_sweep_spec`).
    out_dir
        Folder for ``_sweep.json`` (the manifest) and ``part-00000.parquet`` ... (one per chunk of
        ``spec.chunk_size`` variants, all cycles; each written under a temporary name and renamed,
        and tagged with the sweep's hash). The folder is locked while the sweep runs: a second
        sweep into it is refused.
    scheduler
        ``None``: local, in this process for a single chunk, else a process pool of ``workers``
        (which end when this process ends, even when it is killed).
        A ``'tcp://host:port'`` or ``'tls://host:port'`` address or a ``distributed.Client``: chunks
        run as dask tasks (the rows come back to this process, which writes the files).
    progress
        Progress on stderr (done/total chunks, variants per second, time left: a bar on a terminal,
        else a line a second), and on a resume how many chunks were kept.
    resume
        Keep the chunks a previous run of the same sweep finished (their files are complete and
        carry this sweep's hash) and run only the rest. A folder holding another sweep is refused
        unless ``overwrite``.
    overwrite
        Replace what the folder holds (another sweep, or this one when ``resume`` is false).
    security
        With a scheduler address: a ``distributed.Security``, or a mapping of ``tls_ca_file``,
        ``tls_client_cert``, ``tls_client_key`` (PEM files) and ``require_encryption``; None leaves
        it to dask's configuration (``distributed.comm.tls``). See ``docs/sweeps.md``.

    Returns
    -------
    pandas.DataFrame
        One row per variant and cycle, sorted by variant and then by the order of the cycles in
        the spec: ``variant``, ``cycle``, the parameters, then the summary columns of
        :func:`tractive.chain.batch.simulate_batch`.
    """
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise InvalidInputError("sweep output is Parquet and needs pyarrow: pip install 'tractive[parquet]'") from None
    if not isinstance(spec, SweepSpec):
        raise InvalidInputError(f"spec must be a SweepSpec (see read_sweep_spec), got {describe_value(spec)}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InvalidInputError(f"workers must be a whole number >= 1, got {describe_value(workers)}")
    if scheduler is None and workers > max_local_workers():  # each a process with numba loaded
        raise InvalidInputError(f"workers = {workers} (--workers) local processes is more than this machine's "
                                f"{os.cpu_count() or 1} cores; allowed: 1 to {max_local_workers()}")
    if scheduler is not None and not isinstance(scheduler, str) and security is not None:
        raise InvalidInputError("security applies to a scheduler address; a distributed.Client has its own")
    if isinstance(scheduler, str):
        check_scheduler_address(scheduler)
    check_sweep_memory(spec.n_variants, len(spec.parameters), len(spec.cycles), spec.chunk_size,
                       workers if scheduler is None else 1)
    from tractive._checks import check_flag
    from tractive._files import as_path, folder_lock

    resume, overwrite, progress = (check_flag(k, v) for k, v in (("resume", resume), ("overwrite", overwrite),
                                                                  ("progress", progress)))
    out = as_path(out_dir, "sweep folder")
    _make_folder(out)

    with folder_lock(out, "sweep"):
        design = spec.design()
        manifest = _manifest(spec, design)
        _prepare(out, manifest, resume=resume, overwrite=overwrite)
        _run_chunks(spec, design, out, manifest["sweep_hash"], scheduler, security, progress, workers)
        return _read_table(out)


def _run_chunks(spec: SweepSpec, design: pd.DataFrame, out: Path, tag: str, scheduler, security, progress: bool,
                workers: int) -> None:
    todo = [i for i in range(spec.n_chunks) if not _part_complete(out / _part_name(i), _chunk_rows(spec, i), tag)]
    kept = spec.n_chunks - len(todo)
    if kept and progress:
        sys.stderr.write(f"sweep: resumed in {out}: kept {kept} of {spec.n_chunks} chunks already done, "
                         f"{len(todo)} to run\n")
    bar = _progress(spec.n_chunks, kept, progress)

    def args(i: int):
        start = i * spec.chunk_size
        block = design.iloc[start: start + spec.chunk_size]
        return (spec.vehicle, spec.cycles, spec.kernel_variations(block), start, spec.on_limit)

    def finish(i: int, frame: pd.DataFrame) -> None:
        if spec.pack_mass_kg_per_ah is not None:
            frame = _with_design_columns(frame, design)
        _write_part(frame, out / _part_name(i), tag)
        bar.step(len(frame) // len(spec.cycles))

    if not todo:
        pass
    elif scheduler is not None:
        client, own = _dask_client(scheduler, security)
        try:
            from distributed import as_completed

            futures = {client.submit(_compute_chunk, *args(i), pure=False): i for i in todo}
            try:
                for future in as_completed(futures):
                    finish(futures[future], future.result())
                    future.release()
            except BaseException:
                client.cancel(list(futures))
                raise
        finally:
            if own:
                client.close()
    elif len(todo) == 1 or workers == 1 or not _main_is_importable():
        for i in todo:
            finish(i, _compute_chunk(*args(i)))
    else:
        import concurrent.futures as cf
        import multiprocessing

        n = min(workers, len(todo))
        threads = max(1, (os.cpu_count() or 1) // n)
        with cf.ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"),
                                    initializer=_init_worker, initargs=(threads, os.getpid())) as pool:
            futures = {pool.submit(_compute_chunk, *args(i)): i for i in todo}
            try:
                for future in cf.as_completed(futures):
                    finish(futures[future], future.result())
            except BaseException:
                for f in futures:
                    f.cancel()
                raise


def read_manifest(out_dir) -> dict:
    """The manifest of a sweep folder (``_sweep.json``, or ``sweep.json`` of an older folder)."""
    from tractive._files import as_path

    out = as_path(out_dir, "sweep folder")
    for name in (MANIFEST, LEGACY_MANIFEST):
        try:
            manifest = json.loads((out / name).read_text(encoding="utf-8"))
        except FileNotFoundError:
            continue
        except (OSError, ValueError):
            break
        if isinstance(manifest, dict):
            return manifest
        break
    raise InvalidInputError(f"{out} holds no readable {MANIFEST}: not a sweep folder")


def read_sweep_table(out_dir) -> pd.DataFrame:
    """The table of a finished sweep folder (every chunk's file), sorted by variant and cycle.

    Raises
    ------
    InvalidInputError
        If the folder holds no manifest, if a sweep is running in it, or if a chunk is missing,
        incomplete or from another sweep (its hash tag is not the manifest's).
    """
    from tractive._files import as_path, folder_lock

    out = as_path(out_dir, "sweep folder")
    read_manifest(out)  # a folder that is no sweep's is refused before it is locked
    with folder_lock(out, "sweep"):  # refused while a sweep writes into the folder
        return _read_table(out)


def _read_table(out: Path) -> pd.DataFrame:
    import pyarrow as pa
    import pyarrow.parquet as pq

    manifest = read_manifest(out)
    try:
        n_chunks, chunk, n_var, n_cyc = (manifest[k] for k in ("n_chunks", "chunk_size", "n_variants", "n_cycles"))
        if not all(isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in (n_chunks, chunk, n_var, n_cyc)):
            raise TypeError("counts")
    except (KeyError, TypeError):
        raise InvalidInputError(f"{out} holds no readable {MANIFEST}: not a sweep folder") from None
    tag = manifest.get("sweep_hash")  # None in folders written before parts were tagged
    if tag is not None and tag != _sweep_hash(manifest):
        raise InvalidInputError(f"{out / MANIFEST} has been edited (its sweep_hash does not match its contents): "
                                "run the sweep again")
    tables = []
    for i in range(n_chunks):
        path = out / _part_name(i)
        rows = (min(n_var, (i + 1) * chunk) - i * chunk) * n_cyc
        state = _part_state(path, rows, tag)
        if state == "foreign":
            raise InvalidInputError(f"{path} belongs to another sweep (its hash tag is not the one of {MANIFEST}): "
                                    "run the sweep again to redo that chunk")
        if state != "done":
            raise InvalidInputError(f"{path} is missing or incomplete: run the sweep again to finish it")
        tables.append(pq.read_table(path))
    frame = pa.concat_tables(tables).to_pandas()
    order = manifest.get("cycle_names") or sorted(frame["cycle"].unique())
    rank = frame["cycle"].map({name: k for k, name in enumerate(order)})
    frame = frame.assign(_rank=rank.to_numpy()).sort_values(["variant", "_rank"], kind="stable", ignore_index=True)
    return frame.drop(columns="_rank")
