"""Checks applied to input at the boundary of the package.

Parameter objects are frozen dataclasses whose dimensional fields are declared with
:func:`quantity`, which records the unit, the allowed range and a one-line description. The
mixin :class:`Validated` checks every such field once, when the object is made, and raises
:class:`~tractive.errors.InvalidInputError` naming the field, the value, the unit and the range.
The same metadata feeds the parameter reference in the docs and :func:`from_mapping`, which builds
an object from a mapping (a parsed TOML table) and suggests the nearest valid key for a typo.
"""

from __future__ import annotations

import dataclasses
import functools
import difflib
import inspect
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from tractive.errors import InvalidInputError

__all__ = [
    "quantity",
    "table",
    "integer",
    "Validated",
    "from_mapping",
    "describe_range",
    "check_scalar",
    "as_finite_array",
    "check_numbers",
    "check_flag",
    "keyword_hints",
    "suggest",
    "key_numbers",
    "describe_value",
    "printable",
    "MEMORY_BUDGET_BYTES",
    "check_memory",
]

#: The memory one tractive run may use [bytes]: 4 GiB. Every count that sets the size of an array
#: (samples of a run, variants of a sweep, windows of a fit, steps of the paper's model, repetitions
#: of a range run) is checked against it, with the bytes per item measured for that array, before
#: anything is allocated (docs/robustness.md, "Memory").
MEMORY_BUDGET_BYTES = 4 * 2**30


def quantity(
    unit: str = "",
    *,
    description: str = "",
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    default: Any = dataclasses.MISSING,
    reason: str = "",
):
    """Declare a validated numeric dataclass field.

    Parameters
    ----------
    unit
        SI unit of the field, for messages and docs ('' for a dimensionless quantity).
    description
        One line for the parameter reference.
    gt, ge, lt, le
        Open (``gt``, ``lt``) and closed (``ge``, ``le``) bounds of the allowed range.
    default
        Default value; leave unset for a value that every object must state.
    reason
        Why the range is what it is, said in the message of a value outside it (optional).
    """
    meta = {"unit": unit, "description": description, "gt": gt, "ge": ge, "lt": lt, "le": le}
    if reason:
        meta["reason"] = reason
    return dataclasses.field(default=default, metadata={"tractive": meta})


def table(
    unit: str = "",
    *,
    description: str = "",
    ge: float | None = None,
    le: float | None = None,
    gt: float | None = None,
    min_size: int = 1,
    increasing: bool = False,
    ndim: int = 1,
    default: Any = dataclasses.MISSING,
):
    """Declare a validated table field (a tuple of numbers, or a tuple of tuples for ``ndim=2``).

    Values are checked finite and within the bounds; ``increasing`` demands strictly increasing
    values (a breakpoint axis). The field is stored as a tuple so that objects stay hashable.
    """
    meta = {"unit": unit, "description": description, "ge": ge, "le": le, "gt": gt, "lt": None,
            "min_size": min_size, "increasing": increasing, "ndim": ndim}
    return dataclasses.field(default=default, metadata={"tractive_table": meta})


def integer(*, description: str = "", ge: int | None = None, le: int | None = None, default: Any = dataclasses.MISSING):
    """Declare a validated whole-number field (a count)."""
    return dataclasses.field(default=default, metadata={"tractive_int": {"description": description, "ge": ge, "le": le}})


def describe_value(value: Any, limit: int = 80) -> str:
    """``repr(value)`` for a message: one line, at most ``limit`` characters, and never raising (an
    integer too long to convert to text, or a structure nested too deeply, is named by its type)."""
    try:
        text = " ".join(repr(value).split())  # a table's repr spans lines
    except (ValueError, RecursionError):
        text = f"<{type(value).__name__} too large to show>"
    except Exception:  # noqa: BLE001 - a repr that fails: a message must not
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_memory(count: float, bytes_each: float, what: str, advice: str = "") -> None:
    """Refuse ``count`` items of ``bytes_each`` bytes when they exceed :data:`MEMORY_BUDGET_BYTES`.

    Raises
    ------
    InvalidInputError
        One line: what would be allocated, how much, the budget and, from ``advice``, what to do.
    """
    need = float(count) * float(bytes_each)
    if not need <= MEMORY_BUDGET_BYTES:  # also refuses a count of inf or nan
        size = f"{need / 2**30:.3g} GiB" if math.isfinite(need) else "more memory than any machine has"
        most = f"at most {int(MEMORY_BUDGET_BYTES // bytes_each):,} fit in " if bytes_each > 1 else ""
        raise InvalidInputError(f"{what} would need about {size} ({most}the memory budget of "
                                f"{MEMORY_BUDGET_BYTES / 2**30:g} GiB){'; ' + advice if advice else ''}")


def printable(text: Any, limit: int = 80) -> str:
    """``text`` (a key or column name read from a file) for a message: control and other
    non-printable characters escaped (so the message stays on one line), at most ``limit`` characters."""
    s = "".join(c if c.isprintable() else repr(c)[1:-1] for c in str(text)[: limit + 1])
    return s if len(s) <= limit else s[: limit - 3] + "..."


def _integer_text(v: int) -> str:
    return str(v) if v.bit_length() <= 128 else f"an integer of about {int(v.bit_length() * math.log10(2))} digits"


def _non_number(value: Any, ndim: int) -> Any:
    """The first element of a list-like table that is a string or a boolean (not a number), else None."""
    rows = [value] if ndim == 1 else [r for r in value if isinstance(r, (list, tuple))]
    for row in rows:
        if isinstance(row, (list, tuple)):
            for x in row:
                if isinstance(x, (str, bytes, bool, np.bool_)):
                    return x
    return None


def check_table(name: str, value: Any, meta: dict) -> tuple:
    """Check a table field's value against its declaration and return it as a tuple."""
    unit = meta["unit"]
    if isinstance(value, (str, bytes)) or value is None:
        raise InvalidInputError(f"{name} must be a list of numbers [{unit or '-'}], got {describe_value(value)}")
    if isinstance(value, (list, tuple)):
        bad = _non_number(value, meta["ndim"])
        if bad is not None:
            raise InvalidInputError(f"{name} must be a list of numbers [{unit or '-'}], got {describe_value(bad, 40)} "
                                    f"in {describe_value(value)}")
    arr = as_finite_array(name, value, unit, ndim=meta["ndim"], min_size=meta["min_size"])
    if meta["ndim"] == 2 and min(arr.shape) < 1:
        raise InvalidInputError(f"{name} must not be empty")
    u = f" {unit}" if unit else ""
    bounds = dict(gt=meta["gt"], ge=meta["ge"], le=meta["le"])
    bad = np.zeros(arr.shape, dtype=bool)
    if meta["gt"] is not None:
        bad |= ~(arr > meta["gt"])
    if meta["ge"] is not None:
        bad |= ~(arr >= meta["ge"])
    if meta["le"] is not None:
        bad |= ~(arr <= meta["le"])
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = idx[0] if len(idx) == 1 else idx
        raise InvalidInputError(
            f"{name}[{where}] = {arr[idx]:g}{u} is out of range; allowed: {describe_range(**bounds, unit=unit)}"
        )
    if meta["increasing"] and arr.ndim == 1 and arr.size > 1 and not np.all(np.diff(arr) > 0):
        k = int(np.argmax(np.diff(arr) <= 0)) + 1
        raise InvalidInputError(f"{name} must be strictly increasing; it is not at index {k} ({arr[k - 1]:g} then {arr[k]:g})")
    if arr.ndim == 1:
        return tuple(float(x) for x in arr)
    return tuple(tuple(float(x) for x in row) for row in arr)


def is_integer_number(value: Any) -> bool:
    """Whether ``value`` is a Python or numpy integer (not a bool, not a float that happens to be whole)."""
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def check_integer(name: str, value: Any, meta: dict) -> int:
    """Check a whole-number field."""
    if not is_integer_number(value) and not (isinstance(value, float) and value.is_integer()):
        raise InvalidInputError(f"{name} must be a whole number, got {describe_value(value)}")
    v = int(value)
    if (meta["ge"] is not None and v < meta["ge"]) or (meta["le"] is not None and v > meta["le"]):
        raise InvalidInputError(f"{name} = {_integer_text(v)} is out of range; "
                                f"allowed: {describe_range(ge=meta['ge'], le=meta['le'])}")
    return v


def describe_range(gt=None, ge=None, lt=None, le=None, unit: str = "") -> str:
    """Human-readable form of an allowed range, e.g. ``'> 0 kg'`` or ``'0 to 1'``."""
    u = f" {unit}" if unit else ""
    low = f"> {gt:g}" if gt is not None else (f">= {ge:g}" if ge is not None else None)
    high = f"< {lt:g}" if lt is not None else (f"<= {le:g}" if le is not None else None)
    if ge is not None and le is not None:
        return f"{ge:g} to {le:g}{u}"
    if low and high:
        return f"{low}{u} and {high}{u}"
    if low:
        return f"{low}{u}"
    if high:
        return f"{high}{u}"
    return f"any finite value{u}"


def check_scalar(name: str, value: Any, unit: str = "", *, gt=None, ge=None, lt=None, le=None,
                 reason: str = "") -> float:
    """Return ``value`` as a float after checking that it is a finite number in range.

    Raises
    ------
    InvalidInputError
        Naming ``name``, the value, the unit and the allowed range (with ``reason``, why it is
        that range, when given).
    """
    allowed = describe_range(gt, ge, lt, le, unit) + (f" ({reason})" if reason else "")
    u = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidInputError(f"{name} must be a number ({allowed}), got {describe_value(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer beyond the range of a float
        raise InvalidInputError(f"{name} = {_integer_text(int(value))} is too large; allowed: {allowed}") from None
    if not math.isfinite(v):
        raise InvalidInputError(f"{name} = {v}{u} is not finite; allowed: {allowed}")
    if (
        (gt is not None and not v > gt)
        or (ge is not None and not v >= ge)
        or (lt is not None and not v < lt)
        or (le is not None and not v <= le)
    ):
        raise InvalidInputError(f"{name} = {v:g}{u} is out of range; allowed: {allowed}")
    return v


_NOT_NUMBERS = {"U": ("text", ""), "S": ("text", ""), "b": ("true/false values", ""),
                "c": ("complex numbers", ""),
                "M": ("dates and times", "; give the seconds since the start (for a pandas column: "
                                         "(t - t.iloc[0]).dt.total_seconds())"),
                "m": ("durations", "; give them in seconds (for a pandas column: .dt.total_seconds())")}


def _not_numbers(values: Any) -> tuple[str, str] | None:
    """What makes ``values`` other than plain numbers (text, booleans, complex numbers, dates or
    durations, which numpy would turn into floats without a word) and a hint, or None."""
    if isinstance(values, (list, tuple)):  # numpy makes [1.0, True] a float array: look at the items
        for row in values:
            for x in (row if isinstance(row, (list, tuple)) else (row,)):
                if isinstance(x, (str, bytes)):
                    return _NOT_NUMBERS["U"]
                if isinstance(x, (bool, np.bool_)):
                    return _NOT_NUMBERS["b"]
    try:
        raw = np.asarray(values)
    except (TypeError, ValueError, OverflowError):  # ragged: the float conversion says so
        return None
    if raw.dtype.kind == "O":  # a list that mixes types, or pandas' text: look at the elements
        for x in raw.flat:
            if isinstance(x, (str, bytes)):
                return _NOT_NUMBERS["U"]
            if isinstance(x, (bool, np.bool_)):
                return _NOT_NUMBERS["b"]
            if isinstance(x, complex):
                return _NOT_NUMBERS["c"]
        return None
    return _NOT_NUMBERS.get(raw.dtype.kind)


def check_numbers(name: str, values: Any, unit: str = "") -> None:
    """Refuse array-like ``values`` that are not numbers: text (``"12"``), booleans, complex
    numbers, dates or durations (numpy would convert each to a float silently).

    Raises
    ------
    InvalidInputError
        Naming ``name``, what was given and what is allowed.
    """
    found = _not_numbers(values)
    if found is not None:
        what, hint = found
        raise InvalidInputError(f"{name} must be numeric [{unit or '-'}], got {what} ({describe_value(values, 50)})"
                                f"{hint}")


def check_flag(name: str, value: Any) -> bool:
    """Return ``value`` as a bool after checking that it is ``True`` or ``False`` (not a string such
    as ``"no"``, which Python would take as true)."""
    if not isinstance(value, (bool, np.bool_)):
        raise InvalidInputError(f"{name} must be True or False, got {describe_value(value)}")
    return bool(value)


def keyword_hints(func):
    """Decorate a public function so that an unknown keyword argument names the nearest known one.

    The call is made as it is; only when it fails to bind (a :class:`TypeError` before the body
    runs) is the error replaced by a ``TypeError`` that names the keyword, suggests the closest
    parameter and lists them all.
    """
    params = inspect.signature(func).parameters.values()
    names = [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name != "self"]
    if any(p.kind == p.VAR_KEYWORD for p in params):
        return func

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except TypeError:
            unknown = [k for k in kwargs if k not in names]
            if not unknown:
                raise
            key = unknown[0]
            raise TypeError(f"{func.__qualname__.replace('.__init__', '')}() got an unexpected keyword argument "
                            f"{printable(key)!r}{suggest(key, names)}; allowed: {', '.join(names)}") from None

    return wrapper


def as_finite_array(name: str, values: Any, unit: str = "", *, ndim: int = 1, min_size: int = 1) -> np.ndarray:
    """Return ``values`` as a float array after checking shape and finiteness.

    Raises
    ------
    InvalidInputError
        If the values are not numbers (text, booleans, complex numbers, dates: see
        :func:`check_numbers`), have the wrong number of dimensions, are too few, or contain NaN
        or infinity (the message gives the first offending index).
    """
    check_numbers(name, values, unit)
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} must be numeric [{unit or '-'}], got {describe_value(values)}") from None
    except OverflowError:  # an integer beyond the range of a float
        raise InvalidInputError(f"{name} holds an integer too large for a number [{unit or '-'}]: "
                                f"{describe_value(values)}") from None
    if arr.ndim != ndim:
        raise InvalidInputError(f"{name} must be a {ndim}-dimensional array, got shape {arr.shape}")
    if arr.size < min_size:
        raise InvalidInputError(f"{name} needs at least {min_size} values, got {arr.size}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = np.argwhere(bad)[0]
        where = int(idx[0]) if ndim == 1 else tuple(int(i) for i in idx)
        raise InvalidInputError(f"{name} contains a non-finite value ({arr[tuple(idx)]}) at index {where}")
    return arr


def key_numbers(items, option: str, example: str) -> dict[str, float]:
    """``KEY=NUMBER`` option values (``--prior c=0.05``) as ``{key: number}``; a malformed item or a key
    given twice is refused naming the option and an ``example``."""
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = str(item).partition("=")
        key = key.strip()
        try:
            number = float(value) if sep and key else None
        except ValueError:
            number = None
        if number is None:
            raise InvalidInputError(f"{option} {printable(str(item), 60)!r}: expected KEY=NUMBER (e.g. {example})")
        if key in out:
            raise InvalidInputError(f"{option} {key} given twice")
        out[key] = number
    return out


def suggest(word: str, choices) -> str:
    """Return ``" (did you mean 'x'?)"`` for the closest of ``choices``, or ``""`` (also for a ``word``
    that is not text, such as a number given as a key)."""
    if not isinstance(word, str):
        return ""
    close = difflib.get_close_matches(word, [c for c in choices if isinstance(c, str)], n=1, cutoff=0.6)
    return f" (did you mean '{printable(close[0])}'?)" if close else ""


class Validated:
    """Mixin for frozen dataclasses: checks every :func:`quantity` field after ``__init__``."""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            label = f"{getattr(type(self), 'section', type(self).__name__)}.{f.name}"
            value = getattr(self, f.name)
            if "tractive_table" in f.metadata:
                if value is not None or f.default is not None:
                    object.__setattr__(self, f.name, check_table(label, value, f.metadata["tractive_table"]))
                continue
            if "tractive_int" in f.metadata:
                if value is None and f.default is None:
                    continue
                object.__setattr__(self, f.name, check_integer(label, value, f.metadata["tractive_int"]))
                continue
            meta = f.metadata.get("tractive")
            if meta is None:
                continue
            if value is None and f.default is None:
                continue
            checked = check_scalar(
                label,
                value,
                meta["unit"],
                gt=meta["gt"],
                ge=meta["ge"],
                lt=meta["lt"],
                le=meta["le"],
                reason=meta.get("reason", ""),
            )
            object.__setattr__(self, f.name, checked)

    def replace(self, **changes):
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping of field names to values (nested objects become mappings)."""
        values = vars(self)
        return {name: (v.to_dict() if isinstance(v := values[name], Validated) else v) for name in _field_names(type(self))}


@functools.lru_cache(maxsize=None)
def _field_names(cls) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


def from_mapping(cls, data: Mapping[str, Any], *, where: str = ""):
    """Build a :class:`Validated` dataclass from a mapping, rejecting unknown keys.

    An unknown key raises :class:`InvalidInputError` that names it, suggests the closest valid
    key and lists the valid ones.
    """
    if not isinstance(data, Mapping):
        raise InvalidInputError(f"{where or cls.__name__} must be a table of key = value, got {type(data).__name__}")
    names = [f.name for f in dataclasses.fields(cls) if f.init]
    label = f"{where}." if where else ""
    for key in data:
        if key not in names:
            raise InvalidInputError(
                f"unknown key '{printable(label + str(key))}'{suggest(key, names)}; valid keys: {', '.join(names)}"
            )
    missing = [
        f.name
        for f in dataclasses.fields(cls)
        if f.init and f.name not in data and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise InvalidInputError(f"missing key(s) {', '.join(label + m for m in missing)} in {where or cls.__name__}")
    return cls(**dict(data))
