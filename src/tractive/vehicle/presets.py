"""Built-in vehicle presets: ready-made vehicle files shipped with the package.

The presets live in ``tractive/data/vehicles/`` as ordinary vehicle TOML files (the name of a
preset is the file stem); ``data/vehicles/README.md`` gives the origin of each and the rules used
for values its source does not give. They are written by ``scripts/build_presets.py``::

    from tractive.vehicle.presets import list_presets, load_vehicle, preset_table
    list_presets()                        # ['bmw_ix_xdrive40_2021', ...]
    bolt = load_vehicle("chevrolet_bolt_2017")
    mine = load_vehicle("my_car.toml")    # any vehicle file works too
    heavier = bolt.replace(**{"body.mass_kg": 1900.0})

Parsed presets are cached: :class:`~tractive.vehicle.params.Vehicle` is immutable, so every call for the
same name returns the same object.
"""

from __future__ import annotations

import difflib
import functools
import os
from importlib import resources
from pathlib import Path

import pandas as pd

from tractive._checks import keyword_hints
from tractive._files import special_file_kind
from tractive.errors import InvalidInputError
from tractive.vehicle.params import Vehicle, read_vehicle_toml

__all__ = ["list_presets", "preset_table", "load_vehicle"]

_SUFFIX = ".toml"


def _directory():
    return resources.files("tractive") / "data" / "vehicles"


@functools.lru_cache(maxsize=1)
def _names() -> tuple[str, ...]:
    return tuple(sorted(entry.name[: -len(_SUFFIX)] for entry in _directory().iterdir()
                        if entry.is_file() and entry.name.endswith(_SUFFIX)))


def list_presets() -> list[str]:
    """Names of the built-in vehicle presets, sorted."""
    return list(_names())


@functools.lru_cache(maxsize=None)
def _load_preset(name: str) -> Vehicle:
    ref = _directory() / f"{name}{_SUFFIX}"
    try:
        text = ref.read_text(encoding="utf-8")
    except OSError as exc:  # pragma: no cover - only for a broken installation
        raise InvalidInputError(f"built-in vehicle preset '{name}' cannot be read: {exc}") from exc
    try:
        return read_vehicle_toml(text, is_text=True)
    except InvalidInputError as exc:  # pragma: no cover - the shipped files are tested
        raise InvalidInputError(f"built-in vehicle preset '{name}': {exc}") from None


def _normalise(name: str) -> str:
    return "_".join(name.strip().lower().replace("-", " ").split())


def _unknown(name: str) -> InvalidInputError:
    names = _names()
    key = _normalise(name)
    # A name that contains what was typed ("bolt") is nearer than any mere spelling neighbour.
    containing = [n for n in names if key and key in n]
    close = difflib.get_close_matches(key, containing or names, n=1, cutoff=0.0)
    hint = f" (nearest preset: '{close[0]}')" if close else ""
    nearest = difflib.get_close_matches(key, names, n=_LISTED, cutoff=0.0)
    listed = ", ".join(names) if len(names) <= _LISTED else (
        f"{len(names)} presets, nearest {', '.join(nearest)}; all: tractive.vehicle.presets.list_presets()")
    return InvalidInputError(
        f"unknown vehicle preset '{name}'{hint}; a vehicle file must exist or end in {_SUFFIX}; "
        f"presets: {listed}"
    )


#: Up to this many presets are named in the error for an unknown name; beyond, the nearest ones.
_LISTED = 8


@keyword_hints
def load_vehicle(name_or_path: str | os.PathLike) -> Vehicle:
    """A vehicle from a preset name or from a vehicle TOML file.

    Parameters
    ----------
    name_or_path
        A name from :func:`list_presets` (case, spaces and ``-`` are not significant), or the path
        of a vehicle file: a :class:`os.PathLike`, or a string that names an existing file or ends
        in ``.toml``.

    Raises
    ------
    InvalidInputError
        For an unknown preset (naming the nearest one and listing them all), a missing file, or a
        vehicle file with an unknown key or a value out of range (naming the key).
    """
    if isinstance(name_or_path, os.PathLike):
        return read_vehicle_toml(name_or_path)
    if not isinstance(name_or_path, str):
        raise InvalidInputError(f"vehicle must be a preset name or a file path, got {name_or_path!r:.80}")
    if name_or_path.lower().endswith(_SUFFIX) or _is_file(name_or_path):
        return read_vehicle_toml(name_or_path)
    key = _normalise(name_or_path)
    if not key:
        raise InvalidInputError(f"vehicle {name_or_path!r} is blank; give a preset name (tractive.vehicle.presets."
                                "list_presets()) or a vehicle TOML file")
    if key not in _names():
        if special_file_kind(name_or_path) == "folder":
            raise InvalidInputError(f"vehicle {name_or_path!r} is a folder, not a vehicle TOML file or a preset name "
                                    "(tractive.vehicle.presets.list_presets())")
        raise _unknown(name_or_path)
    return _load_preset(key)


def _is_file(name: str) -> bool:
    """Whether ``name`` is a file (or a device or pipe, which the reader refuses by name); a name the
    system cannot take (too long, a NUL in it) is not one."""
    try:
        return bool(name.strip()) and Path(name).exists() and not Path(name).is_dir()
    except (OSError, ValueError):
        return False


def preset_table() -> pd.DataFrame:
    """One row per preset: name, title, mass_kg, drag_coefficient, frontal_area_m2, coast_down
    (``(A, B, C)`` in SI units for a coast-down road load, else None; drag_coefficient and
    frontal_area_m2 are NaN then), motor_type, max_power_w, usable_energy_j
    (:attr:`~tractive.vehicle.params.BatteryPack.usable_energy_j`) and source."""
    rows = []
    for name in _names():
        v = _load_preset(name)
        rl = v.road_load
        rows.append({
            "name": name,
            "title": v.name,
            "mass_kg": v.body.mass_kg,
            "drag_coefficient": float("nan") if v.body.drag_coefficient is None else v.body.drag_coefficient,
            "frontal_area_m2": float("nan") if v.body.frontal_area_m2 is None else v.body.frontal_area_m2,
            "coast_down": None if rl is None else (rl.a_n, rl.b_n_per_m_per_s, rl.c_n_per_m2_per_s2),
            "motor_type": v.motor.type,
            "max_power_w": v.motor.max_power_w,
            "usable_energy_j": v.battery.usable_energy_j,
            "source": v.source,
        })
    return pd.DataFrame(rows, columns=["name", "title", "mass_kg", "drag_coefficient", "frontal_area_m2", "coast_down",
                                       "motor_type", "max_power_w", "usable_energy_j", "source"])
