#!/usr/bin/env python
"""Fuzz campaign against tractive's file loaders: random and mutated files.

Every loader of the package is given random files and mutations of valid ones. Each load must
end in one of two ways:

- the loader returns an object that satisfies its invariants (a :class:`DriveCycle` with finite,
  strictly increasing time and finite non-negative speed; a :class:`Vehicle` that round-trips
  through TOML; ...), agrees with an independent strict reading of the file (no cell or key is
  silently coerced or dropped), and, for a mutation that does not change the meaning of the file
  (a BOM, CRLF line ends, blank lines, reordered keys, ...), equals what the unmutated file gives;
- or it raises :class:`tractive.errors.TractiveError` with a non-empty one-line message that holds
  no traceback.

Anything else is a failure: another exception type (a numpy ``RuntimeWarning`` counts, warnings
are raised as errors during the load), a bad message, an object that breaks an invariant, a
result that disagrees with the file, or a load slower than :data:`SLOW_S` seconds.

The same engine runs the bounded campaign of ``tests/test_fuzz_loaders.py`` (seconds, in CI).
This script runs it with a larger budget and prints a tally by mutation kind and outcome::

    .venv/bin/python scripts/fuzz_long.py --count 10000 --seed 1 --markdown   # the run in docs/robustness.md
    .venv/bin/python scripts/fuzz_long.py --count 2000 --target vehicle_toml --save-failures out/fuzz

``--count`` is the number of fuzzed inputs per target. The exit status is 1 if any input failed.
See ``docs/robustness.md`` for the results.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import csv
import dataclasses
import io
import math
import random
import re
import signal
import sys
import tempfile
import time
import tomllib
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import tractive
from tractive.cycles import DriveCycle, load_cycle, read_cycle_csv
from tractive.cycles.cycle import SPEED_COLUMNS
from tractive.errors import TractiveError
from tractive.vehicle.params import Vehicle, read_vehicle_toml

try:  # the measured-data loader (tractive.studies.calibrate, written alongside this campaign)
    from tractive.cycles import MeasuredRun, read_measured_csv
except ImportError:  # pragma: no cover - an older checkout
    MeasuredRun = None
    read_measured_csv = None

# ------------------------------------------------------------------------------------------------
# Sweep specifications: the loader, and the example spec of the project as the seed.
from tractive.studies.sweep.run import SweepSpec, read_sweep_spec  # noqa: E402

SWEEP_LOADER: Callable[[Path], Any] | None = read_sweep_spec
SWEEP_SUFFIX = ".toml"
SWEEP_SEEDS: list[bytes] = [(Path(__file__).resolve().parents[1] / "examples" / "sweep_capacity_mass.toml").read_bytes()]
# ------------------------------------------------------------------------------------------------

#: A load slower than this (seconds) is a failure (a hang or a pathological slow path).
SLOW_S = 5.0
#: A load is interrupted (and counted as a hang) after this many seconds, where SIGALRM exists.
HANG_S = 30.0
#: Longest acceptable error message (characters).
MAX_MESSAGE = 2000

DATA = Path(tractive.__file__).parent / "data"

OK_OUTCOMES = ("loaded", "TractiveError")


# ================================================================================================
# Seeds: valid files
# ================================================================================================


def _cycle_csv_bytes(cycle: DriveCycle, columns: str) -> bytes:
    t, v, g = (list(map(float, a)) for a in (cycle.time_s, cycle.speed_m_per_s, cycle.grade_rad))
    buf = io.StringIO()
    if columns == "grade":
        buf.write("time_s,speed_kmh,grade\n")
        for a, b, c in zip(t, v, g):
            buf.write(f"{a!r},{b * 3.6!r},{math.tan(c)!r}\n")
    elif columns == "grade_rad":
        buf.write("time_s,speed_m_per_s,grade_rad,notes\n")
        for i, (a, b, c) in enumerate(zip(t, v, g)):
            buf.write(f"{a!r},{b!r},{c!r},{'stop' if b == 0 else ''}\n")
    elif columns == "elevation_m":
        buf.write("time_s,speed_mps,elevation_m\n")
        ta, va = np.array(t), np.array(v)
        dist = np.concatenate(([0.0], np.cumsum(0.5 * (va[1:] + va[:-1]) * np.diff(ta))))
        z = [float(x) for x in 100.0 + 0.03 * dist - 20.0 * np.sin(dist / 700.0)]
        for a, b, c in zip(t, v, z):
            buf.write(f"{a!r},{b!r},{c!r}\n")
    return buf.getvalue().encode()


@dataclasses.dataclass(frozen=True)
class Seed:
    name: str
    data: bytes


def cycle_seeds() -> list[Seed]:
    """Every built-in cycle CSV, plus short files with each kind of grade column."""
    seeds = [Seed(p.name, p.read_bytes()) for p in sorted((DATA / "cycles").glob("*.csv"))]
    udds = load_cycle("udds").segment(0.0, 200.0)
    hilly = DriveCycle("hilly", udds.time_s, udds.speed_m_per_s, 0.04 * np.sin(udds.time_s / 20.0))
    for columns in ("grade", "grade_rad", "elevation_m"):
        seeds.append(Seed(f"udds200_{columns}.csv", _cycle_csv_bytes(hilly, columns)))
    seeds.append(Seed("small_lenient.csv", b"\xef\xbb\xbf Time_s , Speed_KMH ,comment\n0,0,start\n\n1,18,\n2,36,x\n3,0,end\n"))
    return seeds


def vehicle_seeds() -> list[Seed]:
    """Every preset vehicle TOML file, and one with a loss-model motor and blended braking (keys no
    preset uses)."""
    from tractive.vehicle.presets import load_vehicle

    seeds = [Seed(p.name, p.read_bytes()) for p in sorted((DATA / "vehicles").glob("*.toml"))]
    m = load_vehicle("tesla_model_3_rwd_2022")
    loss = m.replace(motor={"type": "loss_model", "max_power_w": 239e3, "max_torque_n_m": 570.0,
                            "max_speed_rad_per_s": 1466.0, "copper_loss_w_per_n2_m2": 0.05,
                            "iron_loss_w_per_rad_per_s": 0.8, "windage_loss_w_per_rad3_per_s3": 1e-7,
                            "constant_loss_w": 150.0},
                     **{"regen.max_deceleration_m_per_s2": 1.2})
    seeds.append(Seed("loss_model_blended.toml", loss.to_toml().encode("utf-8")))
    return seeds


def measured_seeds() -> list[Seed]:
    """Short measured runs made by simulating presets (terminal voltage and current columns)."""
    from tractive.vehicle.presets import load_vehicle
    from tractive.chain.simulate import simulate

    out = []
    for vname, cname, span, speed_col in (("chevrolet_bolt_2017", "udds", 240.0, "speed_m_per_s"),
                                          ("nissan_leaf_24kwh_2016", "hwfet", 120.0, "speed_kmh")):
        ts = simulate(load_vehicle(vname), load_cycle(cname).segment(0.0, span)).timeseries
        buf = io.StringIO()
        buf.write(f"time_s,{speed_col},battery_voltage_v,battery_current_a\n")
        factor = 3.6 if speed_col == "speed_kmh" else 1.0
        for t, v, u, i in zip(ts["time_s"], ts["speed_m_per_s"], ts["battery_voltage_v"], ts["battery_current_a"]):
            buf.write(f"{t:.6g},{v * factor:.6g},{u:.6g},{i:.6g}\n")
        out.append(Seed(f"{vname}_{cname}.csv", buf.getvalue().encode()))
    return out


# ================================================================================================
# Mutations
# ================================================================================================

NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][+-]?\d+)?")
BAD_NUMBERS = [b"NaN", b"nan", b"inf", b"-inf", b"+inf", b"Infinity", b"-1", b"-0.0", b"-1e9", b"1e308",
               b"-1e308", b"1e400", b"-1e400", b"1" + b"0" * 400, b"1e-320", b"0", b"9" * 30, b"0x10", b"1_000",
               b"1,5", "\u0661\u0662".encode(), b"1e", b".", b"--1", b"1.2.3", b"1d5"]
WRONG_TYPES_TOML = [b'"text"', b'"1.5"', b"[{v}]", b"[[{v}]]", b"{{x = {v}}}", b"true", b"1979-05-27",
                    b"1979-05-27T07:32:00Z", b"[]", b'[{v}, "a"]', b"{{}}", b"{{a = {{b = {v}}}}}", b"[true, false]"]
WRONG_TYPES_CSV = [b"abc", b"true", b'"1,5"', b"[1]", b"{1}", b"", b" ", b"None", b"null", b"#1", b"'1'"]

# Mutations that keep the meaning of the file: the loader must give what the seed gives.
NEUTRAL = {"bom", "crlf", "blank_lines", "reorder_keys", "add_comment", "pad_whitespace", "extra_column",
           "swap_columns"}


_BOM = b"\xef\xbb\xbf"


def _keep_bom(mutation):
    """A mutation of the file's structure applied after a leading BOM, which stays in front."""
    def wrapped(data, rnd, fmt):
        if data.startswith(_BOM):
            return _BOM + mutation(data[len(_BOM):], rnd, fmt)
        return mutation(data, rnd, fmt)

    wrapped.__name__ = mutation.__name__
    wrapped.__doc__ = mutation.__doc__
    return wrapped


def _lines(data: bytes) -> list[bytes]:
    return data.splitlines(keepends=True)


def _pick_line(rnd: random.Random, lines: list[bytes]) -> int:
    return rnd.randrange(len(lines)) if lines else 0


def m_delete_line(data, rnd, fmt):
    lines = _lines(data)
    if lines:
        del lines[_pick_line(rnd, lines)]
    return b"".join(lines)


def m_duplicate_line(data, rnd, fmt):
    lines = _lines(data)
    if lines:
        i = _pick_line(rnd, lines)
        lines.insert(i, lines[i])
    return b"".join(lines)


def m_swap_lines(data, rnd, fmt):
    lines = _lines(data)
    if len(lines) >= 2:
        i = rnd.randrange(len(lines))
        j = min(len(lines) - 1, i + 1) if rnd.random() < 0.5 else rnd.randrange(len(lines))
        lines[i], lines[j] = lines[j], lines[i]
    return b"".join(lines)


def m_flip_char(data, rnd, fmt):
    if not data:
        return b"\x00"
    b = bytearray(data)
    for _ in range(rnd.choice((1, 1, 1, 2, 5))):
        i = rnd.randrange(len(b))
        r = rnd.random()
        if r < 0.4:
            b[i] ^= 1 << rnd.randrange(8)
        elif r < 0.8:
            b[i] = rnd.choice(b"0123456789.-+eE,=[]{}\"'#\n\r\t ;x_")
        else:
            b[i] = rnd.randrange(256)
    return bytes(b)


def m_bad_number(data, rnd, fmt):
    spans = [m.span() for m in NUMBER.finditer(data)]
    if not spans:
        return data + rnd.choice(BAD_NUMBERS)
    a, b = rnd.choice(spans)
    return data[:a] + rnd.choice(BAD_NUMBERS) + data[b:]


def m_truncate(data, rnd, fmt):
    return data[: rnd.randrange(len(data) + 1)] if data else data


def _typo(word: bytes, rnd: random.Random) -> bytes:
    """A near-miss of ``word`` that differs from it."""
    for _ in range(20):
        new = _edit(word, rnd)
        if new != word:
            return new
    return word + b"x"


def _edit(word: bytes, rnd: random.Random) -> bytes:
    w = bytearray(word)
    r = rnd.randrange(8)
    if r == 0 and len(w) > 1:
        del w[rnd.randrange(len(w))]
    elif r == 1 and len(w) > 1:
        i = rnd.randrange(len(w) - 1)
        w[i], w[i + 1] = w[i + 1], w[i]
    elif r == 2:
        i = rnd.randrange(len(w))
        w.insert(i, w[i])
    elif r == 3:
        w[rnd.randrange(len(w))] = rnd.choice(b"abcdefghijklmnopqrstuvwxyz_")
    elif r == 4:
        return bytes(w).upper()
    elif r == 5:
        return bytes(w) + b"s"
    elif r == 6:
        return bytes(w).replace(b"_", b"-", 1) if b"_" in w else bytes(w) + b"_"
    else:
        return bytes(w).replace(b"_", b"", 1) if b"_" in w else bytes(w)[:-1] or b"x"
    return bytes(w) or b"x"


TOML_KEY = re.compile(rb"(?m)^[ \t]*([A-Za-z0-9_-]+)[ \t]*=")
TOML_SECTION = re.compile(rb"(?m)^[ \t]*\[([A-Za-z0-9_.-]+)\]")
TOML_VALUE = re.compile(rb"(?m)^([ \t]*[A-Za-z0-9_-]+[ \t]*=[ \t]*)(.*)$")


@_keep_bom
def m_key_typo(data, rnd, fmt):
    if fmt == "csv":
        lines = _lines(data)
        if not lines:
            return data
        header = lines[0].rstrip(b"\r\n")
        cells = header.split(b",")
        i = rnd.randrange(len(cells))
        if cells[i].strip():
            cells[i] = _typo(cells[i].strip(), rnd)
        lines[0] = b",".join(cells) + lines[0][len(header):]
        return b"".join(lines)
    spans = [m.span(1) for m in TOML_KEY.finditer(data)] + [m.span(1) for m in TOML_SECTION.finditer(data)]
    if not spans:
        return data
    a, b = rnd.choice(spans)
    return data[:a] + _typo(data[a:b], rnd) + data[b:]


def m_wrong_type(data, rnd, fmt):
    if fmt == "csv":
        spans = [m.span() for m in NUMBER.finditer(data)]
        if not spans:
            return data
        a, b = rnd.choice(spans)
        return data[:a] + rnd.choice(WRONG_TYPES_CSV) + data[b:]
    matches = list(TOML_VALUE.finditer(data))
    if not matches:
        return data
    m = rnd.choice(matches)
    value = m.group(2).strip()
    scalar = value if NUMBER.fullmatch(value) else b"1.0"
    new = rnd.choice(WRONG_TYPES_TOML).replace(b"{v}", scalar).replace(b"{{", b"{").replace(b"}}", b"}")
    return data[: m.start(2)] + new + data[m.end(2):]


def m_nested_table(data, rnd, fmt):
    if fmt == "csv":  # a JSON-ish or nested cell, and a header cell that is itself "a,b" in quotes
        return m_wrong_type(data, rnd, fmt) if rnd.random() < 0.5 else data.replace(b"time_s", b'"time_s,x"', 1)
    sections = [m.group(1) for m in TOML_SECTION.finditer(data)] or [b"body"]
    sec = rnd.choice(sections)
    choice = rnd.randrange(5)
    if choice == 0:
        return data + b"\n[" + sec + b".extra]\nkey = 1\n"
    if choice == 1:
        return data + b"\n[[" + sec + b"]]\nkey = 1\n"
    if choice == 2:
        return data.replace(b"[" + sec + b"]", b"[" + sec + b"]\ninner = {a = {b = {c = 1}}}", 1)
    if choice == 3:
        depth = rnd.choice((10, 100, 400, 2000))
        return data.replace(b"[" + sec + b"]", b"[" + sec + b"]\ndeep = " + b"[" * depth + b"]" * depth, 1)
    depth = rnd.choice((10, 100, 400, 2000))
    return data.replace(b"[" + sec + b"]", b"[" + sec + b"]\ndeep = " + b"{a=" * depth + b"1" + b"}" * depth, 1)


def m_empty(data, rnd, fmt):
    return rnd.choice([b"", b" ", b"\n", b"\n\n\n", b"\xef\xbb\xbf", b"\t\r\n", _lines(data)[0] if data else b""])


def m_bom(data, rnd, fmt):
    return b"\xef\xbb\xbf" + data


def m_utf16(data, rnd, fmt):
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return b"\xff\xfe" + data
    return text.encode(rnd.choice(["utf-16", "utf-16-be", "utf-32"]))


def m_non_utf8(data, rnd, fmt):
    r = rnd.randrange(3)
    if r == 0:
        i = rnd.randrange(len(data) + 1)
        return data[:i] + bytes(rnd.randrange(0x80, 0x100) for _ in range(rnd.randint(1, 4))) + data[i:]
    if r == 1:  # a Latin-1 file: a degree sign or an accented letter
        i = rnd.randrange(len(data) + 1)
        return data[:i] + rnd.choice([b"\xb0", b"\xe9", b"\xfc"]) + data[i:]
    return data.replace(b"\n", b"\xc3\n", 1)  # a truncated multi-byte sequence


def m_crlf(data, rnd, fmt):
    return data.replace(b"\r\n", b"\n").replace(b"\n", b"\r\n")


def m_cr_only(data, rnd, fmt):
    return data.replace(b"\r\n", b"\n").replace(b"\n", b"\r")


def m_blank_lines(data, rnd, fmt):
    lines = _lines(data)
    for _ in range(rnd.randint(1, 4)):
        lines.insert(rnd.randint(1, len(lines)) if lines else 0, b"\n")
    return b"".join(lines)


@_keep_bom
def m_pad_whitespace(data, rnd, fmt):
    if fmt == "csv":
        return re.sub(rb"([^,\r\n]+)", lambda m: b" " + m.group(1) + b" " if rnd.random() < 0.3 else m.group(1), data)
    return re.sub(rb"(?m)^([A-Za-z0-9_-]+)[ \t]*=[ \t]*", rb"\1   =   ", data)


def m_control_chars(data, rnd, fmt):
    """A control or odd character inside a value (TOML: in the name string; CSV: in a cell)."""
    ch = rnd.choice([b"\\u0001", b"\\u001b", b"\\r", b"\\u007f", b"\\t", b"\\u2028", b"\\n", b"\\u0000", b"\\\\", b'\\"'])
    if fmt == "toml":
        return re.sub(rb'(?m)^(name\s*=\s*")', lambda m: m.group(1) + ch, data, count=1)
    raw = {b"\\u0001": b"\x01", b"\\u001b": b"\x1b", b"\\r": b"\r", b"\\u007f": b"\x7f", b"\\t": b"\t",
           b"\\u2028": "\u2028".encode(), b"\\n": b"\n", b"\\u0000": b"\x00", b"\\\\": b"\\", b'\\"': b'"'}[ch]
    i = rnd.randrange(len(data) + 1)
    return data[:i] + raw + data[i:]


@_keep_bom
def m_swap_columns(data, rnd, fmt):
    """CSV: swap two columns in every row (header and data): the same table, so the same result."""
    if fmt != "csv":
        return m_reorder_keys(data, rnd, fmt)
    rows = data.split(b"\n")
    width = rows[0].count(b",") + 1 if rows else 1
    if width < 2:
        return data
    i, j = rnd.sample(range(width), 2)
    out = []
    for row in rows:
        end = b"\r" if row.endswith(b"\r") else b""
        cells = row[: len(row) - len(end)].split(b",")
        if len(cells) == width:
            cells[i], cells[j] = cells[j], cells[i]
        out.append(b",".join(cells) + end)
    return b"\n".join(out)


@_keep_bom
def m_swap_header(data, rnd, fmt):
    """CSV: swap two names in the header only (the columns change meaning)."""
    if fmt != "csv":
        return m_swap_lines(data, rnd, fmt)
    lines = _lines(data)
    if not lines:
        return data
    header = lines[0].rstrip(b"\r\n")
    cells = header.split(b",")
    if len(cells) >= 2:
        i, j = rnd.sample(range(len(cells)), 2)
        cells[i], cells[j] = cells[j], cells[i]
    lines[0] = b",".join(cells) + lines[0][len(header):]
    return b"".join(lines)


@_keep_bom
def m_reorder_keys(data, rnd, fmt):
    """TOML: shuffle the key lines within each table (the same document)."""
    if fmt == "csv":
        return m_swap_columns(data, rnd, fmt)
    blocks, current = [], []
    for line in _lines(data):
        if TOML_SECTION.match(line):
            blocks.append(current)
            current = [line]
        else:
            current.append(line)
    blocks.append(current)
    out = []
    for block in blocks:
        head = [ln for ln in block[:1] if TOML_SECTION.match(ln)]
        body = [ln if ln.endswith(b"\n") else ln + b"\n" for ln in block[len(head):] if ln.strip()]
        rnd.shuffle(body)
        out.extend(head + body + [b"\n"])
    return b"".join(out)


@_keep_bom
def m_add_comment(data, rnd, fmt):
    if fmt == "csv":  # tractive's CSV has no comments: an extra column instead
        return m_extra_column(data, rnd, fmt)
    return re.sub(rb"(?m)^(\[[^\]\n]+\])[ \t]*$", rb"\1  # a comment, [not] = a table", data) + b"\n# the end\n"


@_keep_bom
def m_extra_column(data, rnd, fmt):
    if fmt != "csv":
        return m_add_comment(data, rnd, fmt)
    lines = _lines(data)
    out = []
    for k, line in enumerate(lines):
        body = line.rstrip(b"\r\n")
        end = line[len(body):]
        if k == 0:
            out.append(body + b",remark" + end)
        elif body.strip():
            out.append(body + b"," + rnd.choice([b"", b"x", b"nan", b"-1", b'"a,b"']) + end)
        else:
            out.append(line)
    return b"".join(out)


@_keep_bom
def m_duplicate_key(data, rnd, fmt):
    if fmt == "csv":
        lines = _lines(data)
        if not lines:
            return data
        header = lines[0].rstrip(b"\r\n")
        cells = header.split(b",")
        name = rnd.choice(cells).strip()
        variant = rnd.choice([name, name.upper(), b" " + name])
        lines[0] = header + b"," + variant + lines[0][len(header):]
        for k in range(1, len(lines)):
            body = lines[k].rstrip(b"\r\n")
            if body.strip():
                lines[k] = body + b",0" + lines[k][len(body):]
        return b"".join(lines)
    keys = [m for m in TOML_VALUE.finditer(data)]
    if not keys:
        return data
    m = rnd.choice(keys)
    return data[: m.end()] + b"\n" + m.group(0) + data[m.end():]


@_keep_bom
def m_remove_part(data, rnd, fmt):
    """CSV: delete a column; TOML: delete a table (header and keys)."""
    if fmt == "csv":
        rows = data.split(b"\n")
        width = rows[0].count(b",") + 1 if rows else 1
        i = rnd.randrange(width)
        out = []
        for row in rows:
            cells = row.split(b",")
            if len(cells) == width:
                del cells[i]
            out.append(b",".join(cells))
        return b"\n".join(out)
    spans = [m.start() for m in TOML_SECTION.finditer(data)]
    if not spans:
        return data
    k = rnd.randrange(len(spans))
    end = spans[k + 1] if k + 1 < len(spans) else len(data)
    return data[: spans[k]] + data[end:]


#: Columns added to a CSV header by the "big" mutation.
WIDE_HEADER = 2000


def m_big(data, rnd, fmt):
    """Size: many repeated lines, a very long line or a very long key/column name."""
    r = rnd.randrange(3)
    if r == 0 and fmt == "csv":
        lines = _lines(data)
        return b"".join(lines[:2]) + b"".join(lines[1:2] * 50_000)
    if r == 1:
        name = b"x" * rnd.choice((1000, 100_000))
        if fmt == "csv":
            lines = _lines(data)
            return lines[0].rstrip(b"\r\n") + b"," + name + b"\n" + b"".join(lines[1:]) if lines else name
        return data.replace(b"[body]", b"[body]\n" + name + b" = 1", 1)
    if fmt == "csv":  # load time grows with header width x rows: pandas pads every short row to the width
        return data.replace(b"time_s", b"time_s," + b",".join(b"c%d" % i for i in range(WIDE_HEADER)), 1)
    return data + b"\n[extra]\n" + b"".join(b"k%d = %d\n" % (i, i) for i in range(20_000))


def m_random_bytes(data, rnd, fmt):
    n = rnd.choice((0, 1, 10, 100, 1000, 10_000))
    return bytes(rnd.randrange(256) for _ in range(n))


CSV_VOCAB = ["time_s", "speed_kmh", "speed_m_per_s", "speed_mps", "grade", "grade_rad", "elevation_m",
             "battery_voltage_v", "battery_current_a", "Time_S", " speed_kmh ", "x", "", "time"]
CELL_VOCAB = ["0", "1", "2.5", "-1", "1e3", "1e308", "1e400", "nan", "inf", "", " ", "abc", "0.1", "3", "10",
              "100", "-0", "1e-320", '"1,5"', "350", "-20", "0.05"]


def m_random_structured(data, rnd, fmt):
    """A random file built from the format's own vocabulary (column names, keys, values)."""
    if fmt == "csv":
        cols = [rnd.choice(CSV_VOCAB) for _ in range(rnd.randint(1, 6))]
        lines = [",".join(cols)]
        t = 0.0
        for _ in range(rnd.randint(0, 30)):
            cells = []
            for c in cols:
                if c.strip().lower() == "time_s" and rnd.random() < 0.8:
                    t += rnd.choice((1.0, 0.5, 0.1, 0.0, -1.0, 2.0))
                    cells.append(repr(t))
                else:
                    cells.append(rnd.choice(CELL_VOCAB))
            lines.append(",".join(cells[: len(cells) + rnd.choice((0, 0, 0, 0, -1, 1))] or [""]))
        return ("\n".join(lines) + rnd.choice(["", "\n", "\n\n"])).encode()
    sections = ["body", "transmission", "motor", "regen", "battery", "auxiliary", "ambient", "road_load", "bodyy"]
    keys = ["mass_kg", "wheel_radius_m", "drag_coefficient", "frontal_area_m2", "rolling_resistance_coefficient",
            "gear_ratio", "efficiency", "type", "max_power_w", "max_torque_n_m", "max_speed_rad_per_s",
            "max_fraction", "fade_speed_m_per_s", "capacity_ah", "soc_min", "soc_max", "emf_v",
            "internal_resistance_ohm", "power_w", "a_n", "b_n_per_m_per_s", "c_n_per_m2_per_s2", "ocv_soc",
            "ocv_v", "cells_in_series", "cells_in_parallel", "cell_capacity_ah", "cell_emf_v", "cell_resistance_ohm"]
    values = ["1", "0", "-1", "1.5", "0.9", "1e308", "inf", "nan", "-inf", '"constant_efficiency"', '"pmdc"', '"x"',
              "[0.0, 1.0]", "[1, 2, 3]", "[]", "true", "{a = 1}", "1979-05-27", "96", "300.0", "2000", "0.3",
              "1" + "0" * 30]
    out = [f'name = "{rnd.choice(["car", "", " ", "x" * 50])}"'] if rnd.random() < 0.9 else []
    for sec in rnd.sample(sections, rnd.randint(0, len(sections))):
        out.append(f"[{sec}]")
        for key in rnd.sample(keys, rnd.randint(0, 8)):
            out.append(f"{key} = {rnd.choice(values)}")
    return ("\n".join(out) + "\n").encode()


def m_stacked(data, rnd, fmt):
    """Two to four mutations in a row."""
    kinds = [k for k in MUTATIONS if k not in ("stacked", "random_bytes", "random_structured", "big")]
    for _ in range(rnd.randint(2, 4)):
        data = MUTATIONS[rnd.choice(kinds)](data, rnd, fmt)
    return data


#: One line on each mutation kind (for the tally and docs/robustness.md).
KIND_DESCRIPTIONS = {
    "delete_line": "delete one line",
    "duplicate_line": "duplicate one line",
    "swap_lines": "swap two lines (neighbours or any two)",
    "swap_columns": "CSV: swap two columns in every row (same table, must load the same); TOML: reorder keys",
    "swap_header": "CSV: swap two names in the header only (columns change meaning)",
    "reorder_keys": "TOML: shuffle the keys within each table (same document, must load the same)",
    "flip_char": "flip bits of, or replace, 1-5 bytes (digits, punctuation, quotes, newlines, any byte)",
    "bad_number": "replace a number by NaN, inf, -1, -0.0, 1e308, 1e400, a 400-digit integer, 1e-320, 0x10, "
                  "1_000, '1,5', Arabic-Indic digits, '1e', '1.2.3', ...",
    "truncate": "cut the file at a random byte",
    "key_typo": "near-miss typo in a column name, key or table name (deletion, transposition, doubled or "
                "replaced letter, upper case, plural s, - for _, dropped _)",
    "wrong_type": "TOML: a value becomes a string, a quoted number, an array, a nested array, an inline table, a "
                  "boolean, a date, an empty array, a mixed array; CSV: a cell becomes a word, true, a quoted "
                  "'1,5', [1], empty, None, ...",
    "nested_table": "TOML: a sub-table, an array of tables, nested inline tables, arrays or tables nested 10-2000 "
                    "deep; CSV: a nested cell or a quoted header holding a comma",
    "duplicate_key": "a key repeated, or a column repeated (same name, upper case, with a leading space)",
    "remove_part": "CSV: delete a column; TOML: delete a table with its keys",
    "empty": "an empty file, blanks only, a BOM only, or the header line only",
    "bom": "a UTF-8 byte-order mark in front (must load the same)",
    "utf16": "the file re-encoded as UTF-16 (with BOM), UTF-16-BE or UTF-32",
    "non_utf8": "invalid UTF-8: random high bytes, a Latin-1 degree sign or accent, a cut multi-byte sequence",
    "crlf": "Windows line ends (must load the same)",
    "cr_only": "CSV: old Mac line ends (bare CR)",
    "blank_lines": "1-4 blank lines inserted after the first line (must load the same)",
    "pad_whitespace": "CSV: spaces around cells; TOML: spaces around '=' (must load the same)",
    "add_comment": "TOML: comments after table headers and at the end (must load the same)",
    "extra_column": "CSV: an extra column with junk values (ignored: must load the same)",
    "control_chars": "TOML: an escaped control or odd character in the name (\\u0001, \\r, \\u007f, \\u0000, "
                     "\\u2028, ...); CSV: a raw one anywhere",
    "big": "CSV: 50,000 repeated rows, a 100,000-character column name or 2,000 extra header names; TOML: a "
           "100,000-character key or 20,000 extra keys",
    "random_bytes": "random bytes (0 to 10,000), in place of the file",
    "random_structured": "a random file from the format's own vocabulary (column names, keys, values, "
                         "ragged rows)",
    "stacked": "two to four of the above in a row",
}

MUTATIONS: dict[str, Callable[[bytes, random.Random, str], bytes]] = {
    "delete_line": m_delete_line,
    "duplicate_line": m_duplicate_line,
    "swap_lines": m_swap_lines,
    "swap_columns": m_swap_columns,
    "swap_header": m_swap_header,
    "reorder_keys": m_reorder_keys,
    "flip_char": m_flip_char,
    "bad_number": m_bad_number,
    "truncate": m_truncate,
    "key_typo": m_key_typo,
    "wrong_type": m_wrong_type,
    "nested_table": m_nested_table,
    "duplicate_key": m_duplicate_key,
    "remove_part": m_remove_part,
    "empty": m_empty,
    "bom": m_bom,
    "utf16": m_utf16,
    "non_utf8": m_non_utf8,
    "crlf": m_crlf,
    "cr_only": m_cr_only,
    "blank_lines": m_blank_lines,
    "pad_whitespace": m_pad_whitespace,
    "add_comment": m_add_comment,
    "extra_column": m_extra_column,
    "control_chars": m_control_chars,
    "big": m_big,
    "random_bytes": m_random_bytes,
    "random_structured": m_random_structured,
    "stacked": m_stacked,
}

#: Mutations that only make sense for one format (the others map onto a related one).
FORMAT_KINDS = {
    "csv": [k for k in MUTATIONS if k not in ("reorder_keys", "add_comment", "nested_table")],
    "toml": [k for k in MUTATIONS if k not in ("swap_columns", "swap_header", "extra_column", "cr_only")],
}


def neutral(kind: str, fmt: str) -> bool:
    """Whether mutation ``kind`` keeps the meaning of a ``fmt`` file (see :data:`NEUTRAL`)."""
    if kind in ("swap_columns", "extra_column", "pad_whitespace"):
        return fmt == "csv"
    if kind in ("reorder_keys", "add_comment"):
        return fmt == "toml"
    return kind in ("bom", "crlf", "blank_lines")  # blank_lines never puts one before a CSV header


# ================================================================================================
# Independent strict readings (oracles) and invariants
# ================================================================================================

PLAIN_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?", re.ASCII)


class Disagreement(AssertionError):
    """The loader's result breaks an invariant or disagrees with the file."""


def _expect(cond: bool, what: str) -> None:
    if not cond:
        raise Disagreement(what)


def _strict_rows(data: bytes) -> tuple[list[str], list[list[str]]] | None:
    """Header and non-blank rows by the csv module, or None if this reading is inconclusive."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return None
    if "\x00" in text or "\r" in text.replace("\r\n", "\n"):
        return None  # NUL bytes and bare CR line ends: the two CSV readers may legitimately differ
    try:
        rows = list(csv.reader(io.StringIO(text, newline=""), strict=True))
    except csv.Error:
        return None
    if not rows:
        return None
    header = [c.strip().lower() for c in rows[0]]
    body = [r for r in rows[1:] if any(c.strip() for c in r)]
    return header, body


def _column(header, body, name) -> list[str] | None:
    if name not in header:
        return None
    k = header.index(name)
    if any(len(r) != len(header) for r in body):
        return None
    return [r[k].strip() for r in body]


def _check_numbers_match(cells: list[str] | None, values: np.ndarray, factor: float, what: str) -> None:
    if cells is None:
        return
    _expect(len(cells) == values.size, f"{what}: {values.size} values loaded from {len(cells)} rows")
    for k, (cell, v) in enumerate(zip(cells, values)):
        _expect(bool(PLAIN_NUMBER.fullmatch(cell)), f"{what}: cell {cell[:30]!r} (row {k + 1}) is not a plain "
                                                     "decimal number yet the file loaded")
        _expect(float(cell) * factor == v or math.isclose(float(cell) * factor, v, rel_tol=1e-12),
                f"{what}: row {k + 1} holds {cell!r} but {v!r} was loaded")


def _cycle_invariants(cycle: Any) -> None:
    _expect(isinstance(cycle, DriveCycle), f"returned {type(cycle).__name__}, not a DriveCycle")
    t, v, g = cycle.time_s, cycle.speed_m_per_s, cycle.grade_rad
    _expect(t.ndim == v.ndim == g.ndim == 1 and t.size == v.size == g.size >= 2, "array shapes")
    _expect(bool(np.all(np.isfinite(t)) and np.all(np.diff(t) > 0)), "time not finite and strictly increasing")
    _expect(bool(np.all(np.isfinite(v)) and np.all(v >= 0)), "speed not finite and >= 0")
    _expect(bool(np.all(np.abs(g) < math.pi / 2)), "grade not within (-pi/2, pi/2)")
    _expect(math.isfinite(cycle.duration_s) and math.isfinite(cycle.distance_m), "duration or distance not finite")


def _file_values(header, body, name) -> list[float] | None:
    """The plain finite numbers of a column of the strict reading (None without that column)."""
    cells = _column(header, body, name)
    if cells is None:
        return None
    return [float(c) for c in cells if PLAIN_NUMBER.fullmatch(c) and math.isfinite(float(c))]


def _expect_within(values: np.ndarray, file_values: list[float] | None, factor: float, what: str) -> None:
    """Interpolated and averaged values stay within the range of the values in the file."""
    if not file_values:
        return
    lo, hi = min(file_values) * factor, max(file_values) * factor
    tol = 1e-9 * max(abs(lo), abs(hi), 1.0)
    _expect(bool(np.all((values >= lo - tol) & (values <= hi + tol))),
            f"{what}: repaired values leave the range {lo:g} to {hi:g} of the file's values")


def check_cycle_repaired(cycle: Any, data: bytes) -> None:
    """A cycle read with repair=True: the invariants; every time is one of the file's; speeds stay
    within the range of the file's (a mean or an interpolation cannot leave it)."""
    _cycle_invariants(cycle)
    strict = _strict_rows(data)
    if strict is None:
        return
    header, body = strict
    times = _file_values(header, body, "time_s")
    if times is not None:
        allowed = set(times)
        _expect(all(float(x) in allowed for x in cycle.time_s), "repair made up a time that is not in the file")
    for name, factor in SPEED_COLUMNS.items():
        if name in header:
            _expect_within(cycle.speed_m_per_s, _file_values(header, body, name), factor, name)
            break


def check_measured_repaired(run: Any, data: bytes) -> None:
    _expect(MeasuredRun is not None and isinstance(run, MeasuredRun), f"returned {type(run).__name__}")
    check_cycle_repaired(run.cycle, data)
    _expect(bool(np.all(np.isfinite(run.battery_voltage_v)) and np.all(run.battery_voltage_v > 0)), "voltage")
    _expect(run.battery_voltage_v.size == run.time_s.size == run.battery_current_a.size, "lengths")
    strict = _strict_rows(data)
    if strict is None:
        return
    header, body = strict
    _expect_within(run.battery_voltage_v, _file_values(header, body, "battery_voltage_v"), 1.0, "battery_voltage_v")
    _expect_within(run.battery_current_a, _file_values(header, body, "battery_current_a"), 1.0, "battery_current_a")


def check_cycle(cycle: Any, data: bytes) -> None:
    """Invariants of a loaded DriveCycle, and agreement with a strict reading of the file."""
    _cycle_invariants(cycle)
    t, v, g = cycle.time_s, cycle.speed_m_per_s, cycle.grade_rad
    strict = _strict_rows(data)
    if strict is None:
        return
    header, body = strict
    _check_numbers_match(_column(header, body, "time_s"), t, 1.0, "time_s")
    for name, factor in SPEED_COLUMNS.items():
        if name in header:
            _check_numbers_match(_column(header, body, name), v, factor, name)
            break
    for name in ("grade", "grade_rad", "elevation_m"):
        cells = _column(header, body, name)
        if cells is not None:
            _expect(all(PLAIN_NUMBER.fullmatch(c) for c in cells), f"{name}: a cell is not a plain number")
            if name == "grade_rad":
                _check_numbers_match(cells, g, 1.0, name)
            if name == "grade":
                _check_numbers_match(cells, np.tan(g), 1.0, name) if all(abs(float(c)) < 1e6 for c in cells) else None


def check_measured(run: Any, data: bytes) -> None:
    """Invariants of a loaded MeasuredRun, and agreement with a strict reading of the file."""
    _expect(MeasuredRun is not None and isinstance(run, MeasuredRun), f"returned {type(run).__name__}")
    check_cycle(run.cycle, data)
    _expect(bool(np.all(np.isfinite(run.battery_voltage_v)) and np.all(run.battery_voltage_v > 0)), "voltage")
    _expect(bool(np.all(np.isfinite(run.battery_current_a))), "current not finite")
    _expect(run.battery_voltage_v.size == run.time_s.size == run.battery_current_a.size, "lengths")
    with np.errstate(all="ignore"):
        power = run.battery_voltage_v * run.battery_current_a
    _expect(bool(np.all(np.isfinite(power))), "battery power V * I overflows (not finite)")
    strict = _strict_rows(data)
    if strict is None:
        return
    header, body = strict
    _check_numbers_match(_column(header, body, "battery_voltage_v"), run.battery_voltage_v, 1.0, "battery_voltage_v")
    _check_numbers_match(_column(header, body, "battery_current_a"), run.battery_current_a, 1.0, "battery_current_a")


def _same_value(got: Any, given: Any) -> bool:
    if isinstance(given, bool) or isinstance(got, bool):
        return False
    if isinstance(given, (int, float)) and isinstance(got, (int, float)):
        return float(got) == float(given)
    if isinstance(given, str):
        return got == given
    if isinstance(given, list) and isinstance(got, tuple) and len(got) == len(given):
        return all(_same_value(a, b) for a, b in zip(got, given))
    return False


def check_vehicle(vehicle: Any, data: bytes) -> None:
    """Invariants of a loaded Vehicle: TOML round trip, and every key of the file taken as written."""
    _expect(isinstance(vehicle, Vehicle), f"returned {type(vehicle).__name__}, not a Vehicle")
    text = vehicle.to_toml()
    back = read_vehicle_toml(text, is_text=True)
    _expect(back == vehicle, "the vehicle does not round-trip through to_toml / read_vehicle_toml")
    doc = tomllib.loads(data.decode("utf-8-sig"))
    for key in ("name", "description", "source"):
        if key in doc:
            _expect(getattr(vehicle, key) == doc[key], f"top-level {key} not taken as written")
    for section, table in doc.items():
        if not isinstance(table, dict):
            continue
        obj = getattr(vehicle, section)
        for key, given in table.items():
            if key.startswith("cell_") or (section == "battery" and "cell_capacity_ah" in table):
                continue  # cell values become pack values
            got = getattr(obj, key)
            _expect(_same_value(got, given), f"{section}.{key} = {given!r:.60} in the file but {got!r:.60} loaded")


def _check_sweep(spec: Any, data: bytes) -> None:
    _expect(isinstance(spec, SweepSpec), f"the sweep loader returned {type(spec).__name__}")
    design = spec.design()
    _expect(len(design) == spec.n_variants, f"design has {len(design)} rows, spec says {spec.n_variants}")
    values = design.to_numpy(dtype=float)
    _expect(bool(np.all(np.isfinite(values))), "design holds a non-finite value")


# ================================================================================================
# Targets and running one case
# ================================================================================================


@dataclasses.dataclass
class Target:
    name: str
    fmt: str  # "csv" or "toml"
    suffix: str
    load: Callable[[Path, bytes], Any] | None
    check: Callable[[Any, bytes], None]
    seeds: Callable[[], list[Seed]]


def _load_vehicle_file(path: Path, data: bytes) -> Any:
    return read_vehicle_toml(path)


def _load_vehicle_text(path: Path, data: bytes) -> Any:
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        text = data.decode("latin-1")  # a str with the same code points as bytes
    return read_vehicle_toml(text, is_text=True)


def _vehicle_text_check(vehicle: Any, data: bytes) -> None:
    try:
        data.decode("utf-8")
    except UnicodeDecodeError:
        data = data.decode("latin-1").encode("utf-8")
    check_vehicle(vehicle, data)


TARGETS: dict[str, Target] = {
    "cycle_csv": Target("cycle_csv", "csv", ".csv", lambda p, d: read_cycle_csv(p), check_cycle, cycle_seeds),
    "vehicle_toml": Target("vehicle_toml", "toml", ".toml", _load_vehicle_file, check_vehicle, vehicle_seeds),
    "vehicle_toml_text": Target("vehicle_toml_text", "toml", ".toml", _load_vehicle_text, _vehicle_text_check,
                                vehicle_seeds),
    "measured_csv": Target("measured_csv", "csv", ".csv",
                           None if read_measured_csv is None else (lambda p, d: read_measured_csv(p)),
                           check_measured, measured_seeds),
    "cycle_csv_repair": Target("cycle_csv_repair", "csv", ".csv", lambda p, d: read_cycle_csv(p, repair=True),
                               check_cycle_repaired, cycle_seeds),
    "measured_csv_repair": Target("measured_csv_repair", "csv", ".csv",
                                  None if read_measured_csv is None else (lambda p, d: read_measured_csv(p, repair=True)),
                                  check_measured_repaired, measured_seeds),
    "sweep_spec": Target("sweep_spec", "toml", SWEEP_SUFFIX,
                         None if SWEEP_LOADER is None else (lambda p, d: SWEEP_LOADER(p)),
                         _check_sweep, lambda: [Seed(f"sweep{i}", s) for i, s in enumerate(SWEEP_SEEDS)]),
}


def available_targets() -> list[str]:
    return [name for name, t in TARGETS.items() if t.load is not None]


class _Hang(BaseException):
    """Raised by the alarm when a load takes longer than HANG_S (a BaseException: no loader catches it)."""


@contextlib.contextmanager
def _alarm(seconds: float):
    usable = hasattr(signal, "setitimer") and _main_thread()
    if not usable:
        yield
        return

    def handler(signum, frame):
        raise _Hang()

    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, old)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def message_problem(message: str) -> str | None:
    """Why an error message is not acceptable (None if it is)."""
    if not message.strip():
        return "empty message"
    if len(message.splitlines()) != 1 or "\n" in message or "\r" in message:
        return "message spans more than one line"
    if "Traceback" in message:
        return "message holds a traceback"
    if len(message) > MAX_MESSAGE:
        return f"message is {len(message)} characters long"
    return None


@dataclasses.dataclass
class Outcome:
    target: str
    kind: str
    seed: str
    outcome: str  # loaded | TractiveError | other exception | bad message | wrong result | slow | hang
    detail: str
    seconds: float
    data: bytes
    message: str = ""  # the error message of a TractiveError

    @property
    def ok(self) -> bool:
        return self.outcome in OK_OUTCOMES


def run_case(target: Target, data: bytes, *, kind: str = "?", seed: Seed | None = None, folder: Path,
             expected: Any = None) -> Outcome:
    """Load ``data`` with ``target``'s loader and classify what happened.

    ``expected`` is the object the unmutated seed gives, for a mutation that keeps the meaning.
    """
    path = folder / f"case{target.suffix}"
    path.write_bytes(data)
    seed_name = seed.name if seed else "-"
    start = time.perf_counter()
    obj = None
    try:
        with _alarm(HANG_S), warnings.catch_warnings():
            warnings.simplefilter("error")
            obj = target.load(path, data)
    except _Hang:
        return Outcome(target.name, kind, seed_name, "hang", f"no answer after {HANG_S:g} s", HANG_S, data)
    except TractiveError as exc:
        seconds = time.perf_counter() - start
        problem = message_problem(str(exc))
        if problem:
            return Outcome(target.name, kind, seed_name, "bad message", f"{problem}: {str(exc)[:300]!r}", seconds, data)
        if seconds > SLOW_S:
            return Outcome(target.name, kind, seed_name, "slow", f"{seconds:.1f} s", seconds, data)
        if expected is not None:
            return Outcome(target.name, kind, seed_name, "wrong result", "a mutation that keeps the meaning of the file "
                           f"was refused: {type(exc).__name__}: {str(exc)[:200]}", seconds, data)
        return Outcome(target.name, kind, seed_name, "TractiveError", f"{type(exc).__name__}: {str(exc)[:200]}",
                       seconds, data, message=str(exc))
    except Exception as exc:  # noqa: BLE001 - the point of the campaign
        seconds = time.perf_counter() - start
        return Outcome(target.name, kind, seed_name, "other exception", f"{type(exc).__name__}: {str(exc)[:300]}",
                       seconds, data)
    seconds = time.perf_counter() - start
    if seconds > SLOW_S:
        return Outcome(target.name, kind, seed_name, "slow", f"{seconds:.1f} s", seconds, data)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            target.check(obj, data)
            if expected is not None:
                _expect(_equal(obj, expected), "a mutation that keeps the meaning of the file changed the result")
    except Disagreement as exc:
        return Outcome(target.name, kind, seed_name, "wrong result", str(exc), seconds, data)
    except Exception as exc:  # noqa: BLE001
        return Outcome(target.name, kind, seed_name, "wrong result", f"checking the result raised {type(exc).__name__}: "
                       f"{str(exc)[:300]}", seconds, data)
    return Outcome(target.name, kind, seed_name, "loaded", type(obj).__name__, seconds, data)


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, DriveCycle) and isinstance(b, DriveCycle):
        return (np.array_equal(a.time_s, b.time_s) and np.array_equal(a.speed_m_per_s, b.speed_m_per_s)
                and np.allclose(a.grade_rad, b.grade_rad, rtol=0, atol=1e-12))
    if MeasuredRun is not None and isinstance(a, MeasuredRun) and isinstance(b, MeasuredRun):
        return (_equal(a.cycle, b.cycle) and np.array_equal(a.battery_voltage_v, b.battery_voltage_v)
                and np.array_equal(a.battery_current_a, b.battery_current_a))
    return a == b


class Campaign:
    """Seeds and their loaded objects for each target, and a tally of outcomes."""

    def __init__(self, targets: list[str] | None = None):
        self.targets = [TARGETS[t] for t in (targets or available_targets())]
        self.seeds = {t.name: t.seeds() for t in self.targets}
        self.tally: collections.Counter = collections.Counter()
        self.families: collections.Counter = collections.Counter()  # (target, kind, message family)
        self.failures: list[Outcome] = []
        self.max_seconds = 0.0
        self.max_message = 0
        self._folder = Path(tempfile.mkdtemp(prefix="tractive-fuzz-"))
        self._expected: dict[tuple[str, str], Any] = {}
        for t in self.targets:
            for s in self.seeds[t.name]:
                out = run_case(t, s.data, kind="seed", seed=s, folder=self._folder)
                if out.outcome != "loaded":
                    raise RuntimeError(f"seed {s.name} of {t.name} does not load: {out.outcome}: {out.detail}")
                self._expected[(t.name, s.name)] = t.load(self._folder / f"case{t.suffix}", s.data)

    def case(self, target: Target, kind: str, seed: Seed, rnd: random.Random) -> Outcome:
        data = MUTATIONS[kind](seed.data, rnd, target.fmt)
        expected = self._expected[(target.name, seed.name)] if neutral(kind, target.fmt) else None
        return self.record(run_case(target, data, kind=kind, seed=seed, folder=self._folder, expected=expected))

    def random_case(self, target: Target, data: bytes, kind: str) -> Outcome:
        return self.record(run_case(target, data, kind=kind, folder=self._folder))

    def record(self, out: Outcome) -> Outcome:
        self.tally[(out.target, out.kind, out.outcome)] += 1
        self.max_seconds = max(self.max_seconds, out.seconds)
        if out.outcome == "TractiveError":
            self.max_message = max(self.max_message, len(out.message))
            self.families[(out.target, out.kind, message_family(out.message))] += 1
        if not out.ok:
            self.failures.append(out)
        return out

    def run(self, count: int, seed: int = 0, kinds: list[str] | None = None, progress: bool = False) -> None:
        """``count`` mutated inputs per target: the kinds in turn, seeds and positions at random."""
        rnd = random.Random(seed)
        for target in self.targets:
            usable = [k for k in (kinds or FORMAT_KINDS[target.fmt]) if k in FORMAT_KINDS[target.fmt]]
            for i in range(count):
                kind = usable[i % len(usable)]
                s = rnd.choice(self.seeds[target.name])
                self.case(target, kind, s, random.Random(rnd.getrandbits(64)))
                if progress and (i + 1) % 1000 == 0:
                    print(f"  {target.name}: {i + 1}/{count}, failures so far {len(self.failures)}", file=sys.stderr)


# ================================================================================================
# Command line
# ================================================================================================


_FAMILY_RULES = [
    (re.compile(r"^(?:(?:cycle|measured) file )?'?/\S*case\.(?:csv|toml)'?:?|^vehicle text:?"), ""),
    (re.compile(r"(?:(?:cycle|measured|vehicle) file )?'?/\S*case\.(?:csv|toml)'?"), "<file>"),
    (re.compile(r"\b0x[0-9a-f]+\b"), "<hex>"),
    (re.compile(r"'(?:[^'\\]|\\.)*'|\"(?:[^\"\\]|\\.)*\""), "'...'"),
    (re.compile(r"\(at line \d+, column \d+\)"), ""),
    (re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?", re.I), "N"),
]


def message_family(message: str) -> str:
    """A short, normalised form of an error message (file, quoted values and numbers removed)."""
    text = message
    for pattern, repl in _FAMILY_RULES:
        text = pattern.sub(repl, text)
    text = text.lstrip(" :")
    for stop in (";", " (", ": N"):
        if stop in text[12:]:
            text = text[: 12 + text[12:].index(stop)]
    return " ".join(text.split()[:12])


def format_families(campaign: Campaign, per_kind: int = 3) -> str:
    """The most frequent error-message families for each target and kind."""
    lines = []
    for target in campaign.targets:
        kinds = sorted({k for (t, k, _) in campaign.families if t == target.name})
        lines.append(f"\n{target.name}: most frequent TractiveError messages by kind")
        for kind in kinds:
            fam = [(n, f) for (t, k, f), n in campaign.families.items() if t == target.name and k == kind]
            fam.sort(reverse=True)
            total = sum(n for n, _ in fam)
            top = "; ".join(f"{f} ({100 * n / total:.0f} %)" for n, f in fam[:per_kind])
            lines.append(f"  {kind:<18} {top}")
    return "\n".join(lines)


def format_tally(campaign: Campaign) -> str:
    outcomes = ["loaded", "TractiveError", "other exception", "bad message", "wrong result", "slow", "hang"]
    lines = []
    for target in campaign.targets:
        rows = sorted({k for (t, k, _) in campaign.tally if t == target.name})
        if not rows:
            continue
        lines.append(f"\n{target.name}")
        lines.append(f"  {'kind':<18}" + "".join(f"{o:>16}" for o in outcomes) + f"{'total':>8}")
        totals = collections.Counter()
        for kind in rows:
            counts = [campaign.tally[(target.name, kind, o)] for o in outcomes]
            for o, c in zip(outcomes, counts):
                totals[o] += c
            lines.append(f"  {kind:<18}" + "".join(f"{c:>16}" for c in counts) + f"{sum(counts):>8}")
        lines.append(f"  {'total':<18}" + "".join(f"{totals[o]:>16}" for o in outcomes) + f"{sum(totals.values()):>8}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=5000, help="fuzzed inputs per target (default 5000)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument("--target", action="append", choices=list(TARGETS), help="only this target (repeatable)")
    parser.add_argument("--kind", action="append", choices=list(MUTATIONS), help="only this mutation (repeatable)")
    parser.add_argument("--save-failures", type=Path, default=None, help="folder to write failing inputs into")
    parser.add_argument("--markdown", action="store_true", help="also print the tally as a Markdown table")
    args = parser.parse_args(argv)

    missing = [t for t in (args.target or list(TARGETS)) if TARGETS[t].load is None]
    for t in missing:
        print(f"target {t}: not available (no loader in this version of tractive)")
    targets = [t for t in (args.target or available_targets()) if t not in missing]
    if not targets:
        print("nothing to fuzz")
        return 0
    start = time.perf_counter()
    campaign = Campaign(targets)
    campaign.run(args.count, seed=args.seed, kinds=args.kind, progress=True)
    elapsed = time.perf_counter() - start
    total = sum(campaign.tally.values())
    print(f"tractive {tractive.__version__}: {total} fuzzed inputs ({args.count} per target, seed {args.seed}) "
          f"in {elapsed:.0f} s; slowest load {campaign.max_seconds:.2f} s; longest error message "
          f"{campaign.max_message} characters")
    print(format_tally(campaign))
    print(format_families(campaign))
    if args.markdown:
        print()
        print(markdown_tally(campaign))
    if campaign.failures:
        print(f"\n{len(campaign.failures)} failures; first ones:")
        seen = set()
        for f in campaign.failures:
            key = (f.target, f.outcome, f.detail[:60])
            if key in seen:
                continue
            seen.add(key)
            print(f"  [{f.target} / {f.kind} / {f.seed}] {f.outcome}: {f.detail[:200]}")
            if len(seen) >= 40:
                break
        if args.save_failures:
            args.save_failures.mkdir(parents=True, exist_ok=True)
            for i, f in enumerate(campaign.failures):
                (args.save_failures / f"{i:05d}_{f.target}_{f.kind}{TARGETS[f.target].suffix}").write_bytes(f.data)
            print(f"wrote {len(campaign.failures)} failing inputs to {args.save_failures}")
        return 1
    print("\nno failures")
    return 0


def markdown_tally(campaign: Campaign) -> str:
    """One row per mutation kind; per target 'loaded / TractiveError', then the failures of all targets."""
    names = [t.name for t in campaign.targets]
    bad = ["other exception", "bad message", "wrong result", "slow", "hang"]
    lines = ["| kind | what the input is | " + " | ".join(f"{n} (loaded / error)" for n in names)
             + " | failures |", "|---|---|" + "---:|" * (len(names) + 1)]
    kinds = sorted({k for (_, k, _) in campaign.tally})
    totals = collections.Counter()
    for kind in kinds:
        cells = []
        for n in names:
            ok = [campaign.tally[(n, kind, o)] for o in OK_OUTCOMES]
            totals[(n, "loaded")] += ok[0]
            totals[(n, "TractiveError")] += ok[1]
            cells.append(f"{ok[0]} / {ok[1]}" if sum(ok) else "-")
        failed = sum(campaign.tally[(n, kind, o)] for n in names for o in bad)
        totals["failed"] += failed
        lines.append(f"| {kind} | {KIND_DESCRIPTIONS.get(kind, '')} | " + " | ".join(cells) + f" | {failed} |")
    lines.append("| **total** | | " + " | ".join(f"{totals[(n, 'loaded')]} / {totals[(n, 'TractiveError')]}"
                                              for n in names) + f" | {totals['failed']} |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
