"""The built-in drive cycles: package data, listed and loaded by name (WLTC phases too)."""

from __future__ import annotations

import dataclasses
import functools
import io
import re
import types
from collections.abc import Mapping
from importlib import resources
from typing import Any

import pandas as pd

from tractive._checks import check_flag, keyword_hints, suggest
from tractive._files import special_file_kind
from tractive.cycles.csv import parse_cycle

__all__ = ["WLTC_PHASES", "list_cycles", "cycle_table", "load_cycle"]
from tractive.cycles.cycle import DriveCycle
from tractive.errors import InvalidInputError

# --------------------------------------------------------------------------------------------------
# Built-in library
# --------------------------------------------------------------------------------------------------

_JRC = "JRCSTU/wltp@18650f37 wltp/cycles/{} (EUPL-1.1)"
_FASTSIM = "NREL/fastsim@bd9111bb python/fastsim/resources/cycles/{} (Apache-2.0)"
_ADVISOR = "NREL ADVISOR via sateesh12/impact-of-uc-on-li-ion@d8096cb advisor/data/drive_cycle/{} (ADVISOR licence)"
_CARCULATOR = "carculator-utils 1.3.5 carculator_utils/data/driving_cycles/car.csv column '{}' (BSD-3-Clause)"

# name -> source, in the order of list_cycles(); see data/cycles/README.md.
_BUILTIN: Mapping[str, str] = types.MappingProxyType(
    {
        "wltc_class1": _JRC.format("V_class1.txt"),
        "wltc_class2": _JRC.format("V_class2.txt"),
        "wltc_class3a": _JRC.format("V_class3a.txt"),
        "wltc_class3b": _JRC.format("V_class3b.txt"),
        "nedc": _JRC.format("V_nedc.txt"),
        "udds": _FASTSIM.format("udds.csv"),
        "ftp75": _FASTSIM.format("udds.csv") + ", constructed: UDDS then its samples t = 1..505 s (no soak)",
        "hwfet": _FASTSIM.format("hwfet.csv"),
        "us06": _FASTSIM.format("us06.csv"),
        "sc03": _ADVISOR.format("CYC_SC03.mat"),
        "la92": _ADVISOR.format("CYC_LA92.mat"),
        "japan_10_15_mode": _ADVISOR.format("CYC_1015.mat") + ", interpolated to 1 Hz",
        "artemis_urban": _CARCULATOR.format("CADC Urban"),
        "artemis_rural": _CARCULATOR.format("CADC Road"),
        "artemis_motorway_130": _CARCULATOR.format("CADC Motorway 130"),
        "artemis_motorway_150": _CARCULATOR.format("CADC Motorway"),
    }
)

# WLTC phase boundaries (s), per cycle, in driving order. A phase is the inclusive segment
# between its boundaries, so neighbouring phases share their boundary sample and the phase
# distances add up to the cycle's.
#
# Checked against the packaged files: the speed is exactly 0 at every boundary and around it.
# Classes 2, 3a and 3b stand still over t = 567-600 s, 986-1026 s, 1452-1478 s and 1795-1800 s;
# class 1 over 567-599 s, 986-1033 s and 1589-1611 s. In class 1 the samples 1022-1611 s are
# identical to 0-589 s (the third phase repeats the low phase). Class 3b phase distances from the
# file: 3.0945, 4.7559, 7.1617, 8.2541 km (GTR 15: 3.095, 4.756, 7.162, 8.254 km).
_P4 = {"low": (0.0, 589.0), "medium": (589.0, 1022.0), "high": (1022.0, 1477.0), "extra_high": (1477.0, 1800.0)}
WLTC_PHASES: Mapping[str, Mapping[str, tuple[float, float]]] = types.MappingProxyType(
    {
        "wltc_class1": types.MappingProxyType({"low": (0.0, 589.0), "medium": (589.0, 1022.0), "low3": (1022.0, 1611.0)}),
        "wltc_class2": types.MappingProxyType(dict(_P4)),
        "wltc_class3a": types.MappingProxyType(dict(_P4)),
        "wltc_class3b": types.MappingProxyType(dict(_P4)),
    }
)
del _P4


def list_cycles() -> list[str]:
    """Names of the built-in cycles (the stems of the packaged CSV files)."""
    return list(_BUILTIN)


def _normalise(word: str) -> str:
    return re.sub(r"[\s\-]+", "_", word.strip().lower())


def _resolve(name: Any, phase: Any) -> tuple[str, str | None]:
    if not isinstance(name, str):
        raise InvalidInputError(f"cycle name must be a string, got {name!r}")
    base, sep, inline_phase = name.partition(":")
    key = _normalise(base)
    if key not in _BUILTIN:
        raise InvalidInputError(
            f"unknown drive cycle '{base.strip()}'{suggest(key, _BUILTIN)}; valid names: {', '.join(_BUILTIN)}"
        )
    wanted = None
    for p in ([inline_phase] if sep else []) + ([phase] if phase is not None else []):
        if not isinstance(p, str):
            raise InvalidInputError(f"phase must be a string, got {p!r}")
        p = _normalise(p)
        if wanted is not None and p != wanted:
            raise InvalidInputError(f"two different phases asked for cycle '{key}': '{wanted}' and '{p}'")
        wanted = p
    if wanted is None:
        return key, None
    phases = WLTC_PHASES.get(key)
    if phases is None:
        raise InvalidInputError(f"cycle '{key}' has no phases; phases are defined for {', '.join(WLTC_PHASES)}")
    if wanted not in phases:
        raise InvalidInputError(
            f"unknown phase '{wanted}' of cycle '{key}'{suggest(wanted, phases)}; valid phases: {', '.join(phases)}"
        )
    return key, wanted


@functools.lru_cache(maxsize=None)
def _load_builtin(key: str) -> DriveCycle:
    ref = resources.files("tractive") / "data" / "cycles" / f"{key}.csv"
    try:
        text = ref.read_text(encoding="utf-8")
    except OSError as exc:  # pragma: no cover - only for a broken installation
        raise InvalidInputError(f"built-in cycle file '{key}.csv' cannot be read: {exc}") from exc
    return parse_cycle(io.StringIO(text), label=f"built-in cycle file '{key}.csv'", name=key, source=_BUILTIN[key])


@functools.lru_cache(maxsize=None)
def _load_phase(key: str, phase: str) -> DriveCycle:
    start, end = WLTC_PHASES[key][phase]
    cycle = _load_builtin(key).segment(start, end, name=f"{key}:{phase}")
    return dataclasses.replace(cycle, source=f"{cycle.source}; phase {phase}, {start:g}-{end:g} s")


@keyword_hints
def load_cycle(name, phase: str | None = None, *, repair: bool = False) -> DriveCycle:
    """Load a built-in drive cycle, one WLTC phase of it, or a cycle CSV file.

    Parameters
    ----------
    name
        One of :func:`list_cycles` (case and ``-``/``_`` are not significant), optionally with a
        phase after a colon: ``'wltc_class3b:low'``; or the path of a cycle CSV file (a
        :class:`pathlib.Path`, or a string ending in ``.csv`` or naming an existing file), read by
        :func:`tractive.cycles.csv.read_cycle_csv`, as :func:`tractive.load_vehicle` takes a file.
    phase
        A phase of a WLTC cycle (see :data:`WLTC_PHASES`; ``'extra-high'`` is accepted for
        ``'extra_high'``). The phase's time starts at 0.
    repair
        For a CSV file: clean it first (see :func:`tractive.cycles.csv.read_cycle_csv`).

    Notes
    -----
    The parsed cycles are cached; the same immutable object is returned on every call.

    Raises
    ------
    InvalidInputError
        For an unknown cycle or phase (suggesting the closest name and listing the valid ones).
    """
    check_flag("repair", repair)
    if _is_path(name):
        if phase is not None:
            raise InvalidInputError(f"phase {phase!r} applies to built-in WLTC cycles, not to the file {name}")
        from tractive.cycles.csv import read_cycle_csv

        return read_cycle_csv(name, repair=repair)
    try:
        key, ph = _resolve(name, phase)
    except InvalidInputError:
        if special_file_kind(name) == "folder":
            raise InvalidInputError(f"drive cycle {name!r} is a folder, not a cycle CSV file or a built-in cycle "
                                    "name (tractive.list_cycles())") from None
        head, colon, _ = name.partition(":") if isinstance(name, str) else ("", "", "")
        if colon and _is_path(head):
            raise InvalidInputError(f"phase {name[len(head) + 1:]!r} applies to built-in WLTC cycles, not to the file "
                                    f"{head}") from None
        raise
    return _load_builtin(key) if ph is None else _load_phase(key, ph)


def _is_path(name) -> bool:
    """A cycle file rather than a built-in name: a path object, a ``.csv`` name or an existing file."""
    import os
    from pathlib import PurePath

    if isinstance(name, PurePath):
        return True
    if not isinstance(name, str):
        return False
    if name.lower().endswith(".csv"):
        return True
    try:  # a regular file, or a device or pipe, which the reader refuses by name
        return os.path.exists(name) and not os.path.isdir(name)
    except (OSError, ValueError):  # a NUL in the name, a name too long
        return False


def cycle_table() -> pd.DataFrame:
    """Summary of the built-in cycles: name, duration_s, distance_m, max_speed_m_per_s,
    mean_speed_m_per_s, phases (comma-joined, '' if none) and source."""
    rows = []
    for key in _BUILTIN:
        c = _load_builtin(key)
        rows.append(
            {
                "name": key,
                "duration_s": c.duration_s,
                "distance_m": c.distance_m,
                "max_speed_m_per_s": c.max_speed_m_per_s,
                "mean_speed_m_per_s": c.mean_speed_m_per_s,
                "phases": ",".join(WLTC_PHASES.get(key, {})),
                "source": c.source,
            }
        )
    return pd.DataFrame(rows)


