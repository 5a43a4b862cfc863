"""Interactive HTML reports: one self-contained file per run, comparison, range estimate or sweep.

Each report is a single HTML file that opens offline: plotly.js is inlined (no CDN, no network),
the figures are plotly figures (zoom, pan, hover; the time series of a run share their time axis,
so zooming one zooms them all), and the page carries its data twice, for people and for programs:

- ``<script type="application/json" id="tractive-data">``: the kind of report, the provenance
  (package versions, SHA-256 of the vehicle and of the cycle), the summary, the ledger and the
  parameters, in SI units;
- ``<script type="application/json" id="tractive-figures">``: the plotly figures; every trace
  drawn from a result column names it in ``meta`` (``{"column": ..., "scale": ...}``: the
  plotted values are the column times ``scale``, every ``stride``-th sample).

:func:`read_report_data` and :func:`read_report_figures` parse them back out of a file.

Kinds: :func:`run_report` (a :class:`~tractive.output.results.SimulationResult` or the paper's
:class:`~tractive.output.results.DrivetrainResult`), :func:`comparison_report` (several runs:
vehicles or cycles), :func:`measured_report` (measured runs against their simulation),
:func:`range_report` (a range estimate) and :func:`sweep_page` (a parameter sweep). Plotly is the
optional extra ``report`` (``pip install 'tractive[report]'``). No physics is computed here
beyond evaluating the motor's efficiency map for its picture.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import math
import platform
from pathlib import Path

import numpy as np
import pandas as pd

from tractive._checks import check_flag, keyword_hints
from tractive._files import as_path, atomic_write
from tractive.errors import InvalidInputError
from tractive.units import ZERO_CELSIUS_K

__all__ = ["run_report", "comparison_report", "measured_report", "range_report", "sweep_page", "ledger_flows",
           "cycle_sha256", "vehicle_sha256", "provenance", "read_report_data", "read_report_figures",
           "decode_arrays", "display_unit", "stride_for", "MAX_POINTS", "RESIDUAL_SHOWN",
           "REPORT_KINDS", "SWEEP_METRIC_LABELS"]

#: Most samples a trace of a time series holds; longer runs are shown every ``stride``-th sample.
MAX_POINTS = 20_000
#: Smallest balance residual, relative to the ledger's throughput, drawn as a flow of its own.
RESIDUAL_SHOWN = 1e-9
#: The kinds of report (``kind`` in the embedded data).
REPORT_KINDS = ("run", "comparison", "measured", "range", "sweep")
_DATA_ID = "tractive-data"
_FIGURES_ID = "tractive-figures"
_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22",
            "#17becf")
_MODE_COLOURS = {"motoring": "#1f77b4", "regenerating": "#2ca02c", "idle": "#7f7f7f"}
_RPM_PER_RAD_PER_S = 60.0 / (2.0 * math.pi)


def _plotly():
    try:
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
    except ImportError:
        raise InvalidInputError("the HTML report needs plotly: pip install 'tractive[report]'") from None
    return go, make_subplots


# -- provenance ---------------------------------------------------------------------------------

def cycle_sha256(name: str, time_s, speed_m_per_s, grade_rad) -> str:
    """SHA-256 of a cycle: its name (UTF-8), then time, speed and grade as little-endian float64.

    The same digest as the ``cycles_hash`` of a one-cycle sweep manifest whose cycle has no
    ambient temperature column (a sweep's hash holds that column too, so that a changed temperature
    is not taken for the same cycle).
    """
    h = hashlib.sha256()
    h.update(str(name).encode())
    for arr in (time_s, speed_m_per_s, grade_rad):
        h.update(np.ascontiguousarray(arr, dtype="<f8").tobytes())
    return h.hexdigest()


def vehicle_sha256(vehicle_dict: dict) -> str:
    """SHA-256 of a vehicle's parameters: its nested mapping as JSON with sorted keys."""
    return hashlib.sha256(json.dumps(_plain(vehicle_dict), sort_keys=True).encode()).hexdigest()


def provenance(**extra) -> dict:
    """Versions of tractive, Python and the libraries that made a report, and ``extra``."""
    from tractive._version import __version__

    out = {"tractive_version": __version__, "python_version": platform.python_version(),
           "numpy_version": np.__version__, "pandas_version": pd.__version__}
    try:
        import plotly

        out["plotly_version"] = plotly.__version__
    except ImportError:  # pragma: no cover - checked before any report is made
        pass
    out.update(extra)
    return out


def _run_provenance(result) -> dict:
    from tractive.output.results import SimulationResult

    ts = result.timeseries
    if isinstance(result, SimulationResult):
        vehicle = result.parameters.get("vehicle", {})
        return provenance(vehicle=result.summary.get("vehicle"), vehicle_sha256=vehicle_sha256(vehicle),
                          cycle=result.summary.get("cycle"),
                          cycle_sha256=cycle_sha256(result.summary.get("cycle", ""), ts["time_s"],
                                                    ts["cycle_speed_m_per_s"], ts["grade_rad"]))
    h = hashlib.sha256()
    for c in ("time_s", "motor_speed_rad_per_s", "motor_torque_n_m"):
        h.update(np.ascontiguousarray(ts[c], dtype="<f8").tobytes())
    return provenance(scenario=result.summary.get("scenario", result.name),
                      parameters_sha256=vehicle_sha256(result.parameters), demand_sha256=h.hexdigest())


# -- reading a report back ----------------------------------------------------------------------

def _script_json(text: str, element_id: str):
    marker = f'<script type="application/json" id="{element_id}">'
    start = text.find(marker)
    if start < 0:
        raise InvalidInputError(f"not a tractive report: no {element_id} block")
    start += len(marker)
    end = text.find("</script>", start)
    try:
        return json.loads(text[start:end if end >= 0 else len(text)])
    except ValueError as exc:  # cut short or edited
        raise InvalidInputError(f"the {element_id} block of the report is not valid JSON (the file is cut short or "
                                f"edited): {exc}") from None


def _read_text(path_or_html: str | Path) -> str:
    if isinstance(path_or_html, str) and path_or_html.lstrip().startswith("<"):
        return path_or_html
    p = as_path(path_or_html, "report")
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InvalidInputError(f"report {p} does not exist") from None
    except IsADirectoryError:
        raise InvalidInputError(f"report {p} is a folder; give the report's .html file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"cannot read report {p}: {exc}") from None


@keyword_hints
def read_report_data(path_or_html) -> dict:
    """The data block of a report (a file path, or the HTML text itself)."""
    return _script_json(_read_text(path_or_html), _DATA_ID)


def decode_arrays(obj):
    """Replace plotly's typed arrays (``{"dtype": "f8", "bdata": base64}``) by numpy arrays, recursively."""
    if isinstance(obj, dict):
        if set(obj) >= {"dtype", "bdata"}:
            arr = np.frombuffer(base64.b64decode(obj["bdata"]), dtype=np.dtype(obj["dtype"]).newbyteorder("<"))
            return arr.reshape(obj["shape"]) if "shape" in obj and isinstance(obj["shape"], list) else arr
        return {k: decode_arrays(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [decode_arrays(v) for v in obj]
    return obj


@keyword_hints
def read_report_figures(path_or_html) -> list[dict]:
    """The plotly figures of a report (``data`` and ``layout``), typed arrays decoded to numpy."""
    return [decode_arrays(f) for f in _script_json(_read_text(path_or_html), _FIGURES_ID)]


# -- the page -----------------------------------------------------------------------------------

_CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0;color:#222;background:#fafafa}
header{background:#1f3b57;color:#fff;padding:14px 24px}header h1{margin:0;font-size:1.35em}
header p{margin:4px 0 0;opacity:.8;font-size:.9em}main{padding:8px 24px 40px;max-width:1500px}
section{background:#fff;border:1px solid #e3e3e3;border-radius:6px;margin:14px 0;padding:10px 16px}
h2{font-size:1.1em;margin:6px 0 8px}p.note{color:#555;font-size:.88em;margin:2px 0 8px}
table{border-collapse:collapse;font-size:.86em}td,th{padding:2px 10px;border-bottom:1px solid #eee;text-align:left}
td.num{text-align:right;font-variant-numeric:tabular-nums}.cols{display:flex;flex-wrap:wrap;gap:24px}
details pre{font-size:.8em;max-height:420px;overflow:auto;background:#f4f4f4;padding:8px}code{font-size:.9em}
"""

_BOOT = """
(function () {
  var figures = JSON.parse(document.getElementById("tractive-figures").textContent);
  var config = {responsive: true, displaylogo: false, toImageButtonOptions: {format: "png", scale: 2}};
  Promise.all(figures.map(function (f, i) {
    return Plotly.newPlot("tractive-figure-" + i, f.data, f.layout, config);
  })).then(function () {
    document.body.setAttribute("data-rendered", String(figures.length));
    console.log("tractive report rendered " + figures.length + " figures");
  });
})();
"""


def _json_script(element_id: str, payload) -> str:
    text = json.dumps(payload, allow_nan=False, separators=(",", ":")).replace("</", "<\\/")
    return f'<script type="application/json" id="{element_id}">{text}</script>'


def _plain(value):
    """JSON-safe copy: numpy scalars and arrays to Python, non-finite numbers to None."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        return v if math.isfinite(v) else None
    return value


class _Page:
    """Sections of HTML and figures, rendered into one self-contained file."""

    def __init__(self, title: str, subtitle: str = ""):
        self.title, self.subtitle = title, subtitle
        self.parts: list[str] = []
        self.figures: list[dict] = []

    def section(self, heading: str, body: str = "", note: str = "") -> None:
        note_html = f'<p class="note">{html.escape(note)}</p>' if note else ""
        self.parts.append(f"<section><h2>{html.escape(heading)}</h2>{note_html}{body}</section>")

    def figure(self, heading: str, fig, note: str = "", height: int | None = None) -> None:
        import plotly.io as pio

        i = len(self.figures)
        if height is not None:
            fig.update_layout(height=height)
        self.figures.append(json.loads(pio.to_json(fig, validate=False)))
        self.section(heading, f'<div class="fig" id="tractive-figure-{i}"></div>', note)

    def render(self, data: dict) -> str:
        from plotly.offline import get_plotlyjs

        head = (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
                f'<meta name="viewport" content="width=device-width, initial-scale=1">'
                f"<title>{html.escape(self.title)}</title><style>{_CSS}</style>"
                f'<script type="text/javascript">{get_plotlyjs()}</script></head>')
        body = (f"<body><header><h1>{html.escape(self.title)}</h1><p>{html.escape(self.subtitle)}</p></header>"
                f"<main>{''.join(self.parts)}</main>"
                f"{_json_script(_DATA_ID, _plain(data))}{_json_script(_FIGURES_ID, self.figures)}"
                f"<script>{_BOOT}</script></body></html>\n")
        return head + body


def _finish(page: _Page, data: dict, path, overwrite: bool) -> str:
    text = page.render(data)
    if path is not None:
        p = as_path(path, "report file")
        if p.is_dir():
            raise InvalidInputError(f"{p} is a folder; give a file name such as report.html")
        if p.exists() and not overwrite:
            raise InvalidInputError(f"{p} exists; choose another file or pass --force (overwrite=True) to replace it")
        try:
            p.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InvalidInputError(f"cannot create the folder of {p}: {exc.strerror or exc}") from None
        atomic_write(p, lambda fh: fh.write(text), overwrite=overwrite)
    return text


# -- tables -------------------------------------------------------------------------------------

# key suffix -> (unit shown, factor from the SI value)
_SUFFIX_UNITS = (("_wh_per_km", "Wh/km", 1.0), ("_percent", "%", 1.0), ("_m_per_s", "km/h", 3.6), ("_relative", "%", 100.0),
                 ("_j", "kWh", 1.0 / 3.6e6), ("_km", "km", 1.0), ("_m", "km", 1e-3), ("_s", "s", 1.0),
                 ("_w", "kW", 1e-3), ("_v", "V", 1.0), ("_a", "A", 1.0), ("_ah", "A h", 1.0), ("_kg", "kg", 1.0))


def display_unit(key: str) -> tuple[str, float]:
    """Unit in which a summary value is shown, and the factor from its SI value (by its key's suffix)."""
    for suffix, unit, factor in _SUFFIX_UNITS:
        if key.endswith(suffix):
            return unit, factor
    return "", 1.0


def _fmt(value, factor: float = 1.0) -> str:
    if value is None:
        return "-"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)) and factor == 1.0:
        return f"{int(value):,}"
    if isinstance(value, (float, np.floating, int, np.integer)):
        v = float(value) * factor
        if not math.isfinite(v):
            return "-"
        return f"{v:.6g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.3e}"
    return html.escape(str(value))


def _summary_table(summary: dict) -> str:
    rows = []
    for key, value in summary.items():
        if isinstance(value, (dict, list)):
            continue
        unit, factor = display_unit(key) if isinstance(value, (float, int, np.floating, np.integer)) \
            and not isinstance(value, bool) else ("", 1.0)
        rows.append(f'<tr><td><code>{html.escape(key)}</code></td><td class="num">{_fmt(value, factor)}</td>'
                    f"<td>{unit}</td></tr>")
    return f"<table><tr><th>key</th><th>value</th><th>unit</th></tr>{''.join(rows)}</table>"


def _multi_table(columns: list[str], summaries: list[dict]) -> str:
    keys = list(dict.fromkeys(k for s in summaries for k, v in s.items() if not isinstance(v, (dict, list))))
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    rows = []
    for key in keys:
        sample = next((s[key] for s in summaries if s.get(key) is not None), None)
        numeric = isinstance(sample, (float, int, np.floating, np.integer)) and not isinstance(sample, bool)
        unit, factor = display_unit(key) if numeric else ("", 1.0)
        cells = "".join(f'<td class="num">{_fmt(s.get(key), factor)}</td>' for s in summaries)
        rows.append(f"<tr><td><code>{html.escape(key)}</code></td><td>{unit}</td>{cells}</tr>")
    return f"<table><tr><th>key</th><th>unit</th>{head}</tr>{''.join(rows)}</table>"


def _kv_table(items) -> str:
    rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td><code>{html.escape(str(v))}</code></td></tr>"
                   for k, v in items)
    return f"<table>{rows}</table>"


def _parameters_block(parameters: dict) -> str:
    text = html.escape(json.dumps(_plain(parameters), indent=2))
    return f"<details><summary>all parameters (JSON, SI units)</summary><pre>{text}</pre></details>"


def _ledger_table(ledger) -> str:
    rows = "".join(
        f'<tr><td><code>{html.escape(e.key)}</code></td><td>{e.side}</td><td class="num">{e.energy_j / 3.6e6:+.5f}</td>'
        f"<td>{html.escape(e.description)}</td></tr>" for e in ledger.entries)
    rows += (f'<tr><td><code>energy_balance_residual_j</code></td><td>residual</td>'
             f'<td class="num">{ledger.residual_j / 3.6e6:+.3e}</td><td>supply minus use</td></tr>')
    return f"<table><tr><th>entry</th><th>side</th><th>kWh</th><th>what</th></tr>{rows}</table>"


# -- figures ------------------------------------------------------------------------------------

def stride_for(n: int, max_points: int = MAX_POINTS) -> int:
    """Every how many samples a trace of ``n`` samples is drawn so that it holds at most ``max_points``."""
    return max(1, -(-int(n) // int(max_points)))


def _trace(go, ts, column, scale, name, stride, *, shape="linear", colour=None, visible=True, group=None,
           dash=None, x="time_s", x_scale=1.0, showlegend=True, offset=0.0):
    """A line of ``column * scale + offset`` against ``x``; its meta says how it was made from the column."""
    y = ts[column].to_numpy(dtype=float)[::stride] * scale + offset
    xs = ts[x].to_numpy(dtype=float)[::stride] * x_scale
    line = {"shape": shape, "width": 1.2}
    if colour:
        line["color"] = colour
    if dash:
        line["dash"] = dash
    return go.Scatter(x=xs, y=y, name=name, mode="lines", line=line, visible=True if visible else "legendonly",
                      legendgroup=group, showlegend=showlegend,
                      meta={"column": column, "scale": scale, "offset": offset, "stride": stride, "x": x,
                            "x_scale": x_scale})


def _stacked(make_subplots, rows: list[tuple[str, float]], title: str):
    """A figure of ``len(rows)`` panels (y-axis title, relative height) sharing one time axis."""
    total = sum(h for _, h in rows)
    fig = make_subplots(rows=len(rows), cols=1, shared_xaxes=True, vertical_spacing=0.025,
                        row_heights=[h / total for _, h in rows])
    for i, (label, _) in enumerate(rows, start=1):
        fig.update_yaxes(title_text=label, row=i, col=1)
    fig.update_xaxes(title_text="time [s]", row=len(rows), col=1)
    # the whole trace name in the hover (plotly cuts it at 15 characters: two runs of one vehicle, or
    # "battery terminals" and "battery terminal voltage", were the same "battery term...")
    fig.update_layout(title=title, template="plotly_white", hovermode="x unified", hoverlabel={"namelength": -1},
                      legend={"groupclick": "toggleitem"}, margin={"l": 70, "r": 20, "t": 60, "b": 50})
    return fig


#: The thermal columns of a run with the thermal models (kelvin, drawn in degC): column, name, colour.
_TEMPERATURES = (("ambient_temperature_k", "ambient", "#7f7f7f"), ("cabin_temperature_k", "cabin", "#ff7f0e"),
                 ("pack_temperature_k", "pack", "#2ca02c"))
#: Their powers, drawn in the power panel: column, name, colour.
_THERMAL_POWERS = (("hvac_power_w", "HVAC (electrical)", "#e377c2"), ("pack_heater_power_w", "pack heater", "#8c564b"))


def has_thermal_columns(timeseries) -> bool:
    """Whether a run's time series holds the thermal models' temperatures (a vehicle with their tables)."""
    return all(column in timeseries for column, _, _ in _TEMPERATURES)


def _simulation_timeseries(go, make_subplots, result, stride: int):
    ts = result.timeseries
    thermal = has_thermal_columns(ts)
    rows = [("speed [km/h]", 1.0), ("power [kW]", 1.6), ("battery current [A]", 1.0),
            ("battery voltage [V]", 1.0), ("state of charge [%]", 1.0)]
    if thermal:
        rows.append(("temperature [°C]", 1.0))
    fig = _stacked(make_subplots, rows, f"{result.name}: time series (zoom one panel, all follow)")
    add = fig.add_trace
    add(_trace(go, ts, "cycle_speed_m_per_s", 3.6, "cycle speed", stride, colour="#999999"), row=1, col=1)
    add(_trace(go, ts, "speed_m_per_s", 3.6, "achieved speed", stride, colour="#1f77b4"), row=1, col=1)
    powers = (("wheel_power_w", 1e-3, "wheels (road load)", "#1f77b4", True),
              ("motor_shaft_power_w", 1e-3, "motor shaft", "#2ca02c", True),
              ("motor_electrical_power_w", 1e-3, "motor electrical", "#17becf", True),
              ("battery_power_w", 1e-3, "battery terminals (discharge +)", "#ff7f0e", True),
              ("friction_brake_power_w", -1e-3, "friction brakes (shown negative)", "#d62728", True),
              ("aux_power_w", 1e-3, "auxiliary load", "#bcbd22", True),
              ("motor_loss_w", 1e-3, "motor loss", "#9467bd", False),
              ("converter_loss_w", 1e-3, "converter loss", "#8c564b", False),
              ("transmission_loss_w", 1e-3, "transmission loss", "#e377c2", False),
              ("battery_internal_loss_w", 1e-3, "battery internal loss", "#7f7f7f", False))
    for column, scale, name, colour, visible in powers:
        add(_trace(go, ts, column, scale, name, stride, shape="vh", colour=colour, visible=visible), row=2, col=1)
    if thermal:
        for column, name, colour in _THERMAL_POWERS:
            if column in ts:
                add(_trace(go, ts, column, 1e-3, name, stride, shape="vh", colour=colour), row=2, col=1)
        for column, name, colour in _TEMPERATURES:
            add(_trace(go, ts, column, 1.0, name, stride, colour=colour, offset=-ZERO_CELSIUS_K), row=6, col=1)
    add(_trace(go, ts, "battery_current_a", 1.0, "battery current (discharge +)", stride, shape="vh",
               colour="#ff7f0e"), row=3, col=1)
    add(_trace(go, ts, "battery_voltage_v", 1.0, "battery terminal voltage", stride, shape="vh", colour="#9467bd"),
        row=4, col=1)
    add(_trace(go, ts, "battery_emf_v", 1.0, "battery EMF", stride, shape="vh", colour="#222222"), row=4, col=1)
    add(_trace(go, ts, "soc", 100.0, "state of charge", stride, colour="#1f77b4"), row=5, col=1)
    battery = result.parameters.get("vehicle", {}).get("battery", {})
    for key in ("soc_min", "soc_max"):
        if key in battery:
            fig.add_hline(y=100.0 * battery[key], line={"color": "#d62728", "dash": "dash", "width": 1}, row=5, col=1)
    return fig


def _drivetrain_timeseries(go, make_subplots, result, stride: int):
    ts = result.timeseries
    rows = [("motor speed [rpm]", 1.0), ("motor torque [N m]", 1.0), ("power [kW]", 1.2), ("current [A]", 1.2),
            ("voltage [V]", 1.2), ("converter gain K [-]", 1.0), ("battery-voltage error [V]", 1.0),
            ("state of charge [%]", 0.8)]
    fig = _stacked(make_subplots, rows, f"{result.name}: time series (zoom one panel, all follow)")
    add = fig.add_trace
    add(_trace(go, ts, "motor_speed_rad_per_s", _RPM_PER_RAD_PER_S, "motor speed", stride), row=1, col=1)
    add(_trace(go, ts, "motor_torque_n_m", 1.0, "motor torque", stride, colour="#2ca02c"), row=2, col=1)
    add(_trace(go, ts, "motor_shaft_power_w", 1e-3, "motor shaft", stride, colour="#2ca02c"), row=3, col=1)
    add(_trace(go, ts, "battery_power_w", 1e-3, "battery terminals", stride, colour="#ff7f0e"), row=3, col=1)
    add(_trace(go, ts, "motor_current_a", 1.0, "motor current I_H", stride, colour="#1f77b4"), row=4, col=1)
    add(_trace(go, ts, "battery_current_a", 1.0, "battery current I_L", stride, colour="#ff7f0e"), row=4, col=1)
    add(_trace(go, ts, "motor_voltage_v", 1.0, "motor voltage V_H", stride, colour="#1f77b4"), row=5, col=1)
    add(_trace(go, ts, "battery_voltage_v", 1.0, "battery voltage V_L", stride, colour="#ff7f0e"), row=5, col=1)
    add(_trace(go, ts, "battery_emf_v", 1.0, "battery EMF E_B", stride, colour="#222222", dash="dot"), row=5, col=1)
    add(_trace(go, ts, "motor_back_emf_v", 1.0, "motor back-EMF", stride, colour="#17becf", visible=False),
        row=5, col=1)
    add(_trace(go, ts, "converter_gain", 1.0, "gain K (PI loop)", stride, colour="#9467bd"), row=6, col=1)
    add(_trace(go, ts, "converter_gain_exact", 1.0, "gain K* (closed form)", stride, colour="#222222", dash="dash"),
        row=6, col=1)
    add(_trace(go, ts, "battery_voltage_error_v", 1.0, "E_calc - E_B", stride, colour="#d62728"), row=7, col=1)
    add(_trace(go, ts, "soc", 100.0, "state of charge", stride, colour="#1f77b4"), row=8, col=1)
    return fig


def _label(key: str) -> str:
    return key.removesuffix("_j").replace("_", " ")


def ledger_flows(ledger) -> list[tuple[str, str, float]]:
    """The ledger as flows ``(from, to, energy_j)``, every one positive, that balance at every node.

    Supplies flow into a hub (the drivetrain), uses flow out of it; a negative entry (energy given
    back: braking at the wheels, shaft work while regenerating) flows the other way. Where the
    ledger has a battery with a positive net chemical energy and its internal loss, the battery
    comes first: chemical energy -> internal loss and terminals. The residual closes the balance
    where it exceeds :data:`RESIDUAL_SHOWN` of the throughput (else it is rounding, not drawn).
    """
    entries = [e for e in ledger.entries if e.side != "info"]
    energies = {e.key: e.energy_j for e in entries}
    hub = "drivetrain"
    flows: list[tuple[str, str, float]] = []
    skip = set()
    chem, loss = energies.get("battery_chemical_energy_j"), energies.get("battery_internal_loss_j")
    if chem is not None and loss is not None and chem > 0 and 0 <= loss < chem:
        hub = "battery terminals"
        flows.append(("battery, chemical (net)", "battery internal loss", loss))
        flows.append(("battery, chemical (net)", hub, chem - loss))
        skip = {"battery_chemical_energy_j", "battery_internal_loss_j"}
    for e in entries:
        if e.key in skip or e.energy_j == 0.0:
            continue
        label = _label(e.key)
        if e.side == "supply":
            flows.append((label, hub, e.energy_j) if e.energy_j > 0 else (hub, label + " (stored)", -e.energy_j))
        else:
            flows.append((hub, label, e.energy_j) if e.energy_j > 0 else (label + " (given back)", hub, -e.energy_j))
    residual = ledger.residual_j
    if abs(residual) <= RESIDUAL_SHOWN * ledger.throughput_j:
        return flows  # rounding: too small to draw
    if residual > 0:
        flows.append((hub, "balance residual", residual))
    else:
        flows.append(("balance residual", hub, -residual))
    return flows


def _sankey(go, result):
    flows = ledger_flows(result.ledger)
    nodes = list(dict.fromkeys([a for a, _, _ in flows] + [b for _, b, _ in flows]))
    index = {n: i for i, n in enumerate(nodes)}
    values_kwh = [v / 3.6e6 for _, _, v in flows]
    fig = go.Figure(go.Sankey(
        valueformat=".4f", valuesuffix=" kWh",
        node={"label": nodes, "pad": 18, "thickness": 16, "line": {"width": 0.5, "color": "#444"}},
        link={"source": [index[a] for a, _, _ in flows], "target": [index[b] for _, b, _ in flows],
              "value": values_kwh},
        meta={"flows_j": [[a, b, v] for a, b, v in flows]}))
    fig.update_layout(title=f"{result.name}: energy ledger as flows [kWh]", template="plotly_white",
                      margin={"l": 20, "r": 20, "t": 60, "b": 20})
    return fig


def _motor_map(go, result, stride: int):
    from tractive.output.motor_map import efficiency_grid, torque_envelope
    from tractive.vehicle.params import vehicle_from_dict

    motor = vehicle_from_dict(result.parameters["vehicle"]).motor
    ts = result.timeseries
    fig = go.Figure()
    if motor.type == "speed_torque_map":
        ws = np.asarray(motor.map_speed_rad_per_s, dtype=float)
        tm = np.asarray(motor.map_torque_n_m, dtype=float)
        eta = np.asarray(motor.map_efficiency, dtype=float).T * motor.efficiency_scale
        fields = [(ws, tm, eta), (ws, -tm, eta)]
    else:
        w, t_d, eta_d, t_r, eta_r = efficiency_grid(motor, motor.max_speed_rad_per_s, speeds=121, torques=81)
        fields = [(w, t_d, eta_d), (w, t_r, eta_r)]
    for k, (speeds, torques, eta) in enumerate(fields):
        z = np.ma.filled(np.ma.masked_invalid(np.ma.asarray(eta, dtype=float)), np.nan) * 100.0
        fig.add_trace(go.Contour(x=speeds * _RPM_PER_RAD_PER_S, y=torques, z=z, colorscale="YlOrBr",
                                 contours={"showlabels": True}, opacity=0.8, showscale=k == 0,
                                 colorbar={"title": {"text": "efficiency [%]"}}, name="efficiency",
                                 hovertemplate="%{x:.0f} rpm, %{y:.0f} N m: %{z:.1f} %<extra></extra>"))
    w_env = np.linspace(0.0, motor.max_speed_rad_per_s, 300)[1:]
    drive, regen = torque_envelope(motor, w_env)
    rpm_env = np.concatenate(([0.0], w_env * _RPM_PER_RAD_PER_S))
    fig.add_trace(go.Scatter(x=rpm_env, y=np.concatenate(([motor.max_torque_n_m], drive)), mode="lines",
                             line={"color": "black"}, name="limit, motoring"))
    fig.add_trace(go.Scatter(x=rpm_env, y=-np.concatenate(([motor.regen_torque_limit_n_m], regen)), mode="lines",
                             line={"color": "black", "dash": "dash"}, name="limit, regenerating"))
    mode = ts["mode"].astype(str).to_numpy()[::stride]
    rpm = ts["motor_speed_rad_per_s"].to_numpy(dtype=float)[::stride] * _RPM_PER_RAD_PER_S
    tq = ts["motor_torque_n_m"].to_numpy(dtype=float)[::stride]
    for m, colour in _MODE_COLOURS.items():
        sel = mode == m
        if sel.any():
            fig.add_trace(go.Scatter(x=rpm[sel], y=tq[sel], mode="markers", name=f"{m} ({int(sel.sum())} steps)",
                                     marker={"size": 4, "color": colour}))
    fig.update_layout(title=f"{result.name}: motor operating points over the efficiency map (motor '{motor.type}')",
                      template="plotly_white", xaxis_title="motor speed [rpm]", yaxis_title="motor torque [N m]",
                      legend={"orientation": "h", "y": -0.15})
    return fig


def _four_quadrant(go, result, stride: int):
    ts = result.timeseries
    mode = ts["mode"].astype(str).to_numpy()[::stride]
    rpm = ts["motor_speed_rad_per_s"].to_numpy(dtype=float)[::stride] * _RPM_PER_RAD_PER_S
    tq = ts["motor_torque_n_m"].to_numpy(dtype=float)[::stride]
    fig = go.Figure()
    for m, colour in _MODE_COLOURS.items():
        sel = mode == m
        if sel.any():
            fig.add_trace(go.Scatter(x=rpm[sel], y=tq[sel], mode="markers", name=m, marker={"size": 4, "color": colour}))
    fig.add_hline(y=0, line={"color": "black", "width": 1})
    fig.add_vline(x=0, line={"color": "black", "width": 1})
    fig.update_layout(title=f"{result.name}: four-quadrant operating points", template="plotly_white",
                      xaxis_title="motor speed [rpm]", yaxis_title="motor torque [N m]")
    return fig


# -- reports ------------------------------------------------------------------------------------

def _check_result(result):
    from tractive.output.results import Result

    if not isinstance(result, Result):
        raise InvalidInputError(f"a report needs a tractive result (SimulationResult or DrivetrainResult), "
                                f"got {type(result).__name__}")


def _ledger_data(ledger) -> list[dict]:
    return [{"key": e.key, "side": e.side, "energy_j": e.energy_j, "description": e.description}
            for e in ledger.entries]


@keyword_hints
def run_report(result, path=None, *, overwrite: bool = False) -> str:
    """The report of one run: time series, ledger flows, operating points, summary, parameters.

    Parameters
    ----------
    result
        A :class:`~tractive.output.results.SimulationResult` (vehicle over a cycle) or a
        :class:`~tractive.output.results.DrivetrainResult` (the paper's model).
    path
        HTML file to write (refused if it exists, unless ``overwrite``; its folder is made if
        needed); ``None`` writes nothing.

    Returns
    -------
    str
        The HTML text.
    """
    go, make_subplots = _plotly()
    _check_result(result)
    check_flag("overwrite", overwrite)
    from tractive.output.results import SimulationResult

    simulation = isinstance(result, SimulationResult)
    stride = stride_for(len(result.timeseries))
    prov = _run_provenance(result)
    page = _Page(f"tractive: {result.name}", f"tractive {prov['tractive_version']} · run report")
    if simulation:
        s = result.summary
        head = [("vehicle", s.get("vehicle")), ("cycle", s.get("cycle"))]
    else:
        head = [("scenario", result.summary.get("scenario"))]
    page.section("Run and provenance", "<div class='cols'>" + _kv_table(head + [
        (k, v) for k, v in prov.items() if k not in ("vehicle", "cycle", "scenario")]) + "</div>",
        "SHA-256 of the vehicle's parameters (JSON, sorted keys) and of the cycle's samples (name, time, speed, "
        "grade as float64), so that two reports can be told apart or matched." if simulation else
        "SHA-256 of the drivetrain's parameters (JSON, sorted keys) and of the demand (time, motor speed and "
        "torque as float64).")
    note = "" if stride == 1 else f"1 in {stride} of {len(result.timeseries):,} samples shown."
    if simulation:
        thermal = has_thermal_columns(result.timeseries)
        page.figure("Time series", _simulation_timeseries(go, make_subplots, result, stride),
                    "Powers, current and voltage are means over each step (drawn as steps ending at the sample); "
                    "click a legend entry to show or hide a trace (losses start hidden). "
                    + ("Temperatures: ambient, cabin and pack of the thermal models (docs/thermal.md). " if thermal else
                       "Temperatures are not modelled (the vehicle has no [cabin]/[pack_thermal] tables). ")
                    + note, height=1350 if thermal else 1150)
    else:
        page.figure("Time series", _drivetrain_timeseries(go, make_subplots, result, stride), note, height=1500)
    page.figure("Energy ledger", _sankey(go, result),
                "Supplies flow in, uses flow out; energy given back (braking at the wheels, regenerated shaft work) "
                "flows in from the right-hand side of the balance.", height=520)
    page.section("Ledger table", _ledger_table(result.ledger))
    if simulation:
        page.figure("Motor operating points", _motor_map(go, result, stride), height=650)
    else:
        page.figure("Motor operating points", _four_quadrant(go, result, stride), height=600)
    page.section("Summary", _summary_table(result.summary), "SI values in the data; shown here in the unit given.")
    page.section("Parameters", _parameters_block(result.parameters))
    data = {"kind": "run", "result_type": type(result).__name__, "name": result.name, "provenance": prov,
            "summary": result.summary, "ledger": _ledger_data(result.ledger),
            "ledger_residual_j": result.ledger.residual_j, "parameters": result.parameters,
            "samples": len(result.timeseries), "stride": stride}
    return _finish(page, data, path, overwrite)


@keyword_hints
def comparison_report(results, path=None, *, labels=None, overwrite: bool = False) -> str:
    """The report of several runs side by side (vehicles, cycles or both).

    ``labels`` names each run (default: the results' names). Shows speed, battery power and SOC of
    every run over time, consumption and the ledger entries as bars, and the summaries as one table.
    """
    go, make_subplots = _plotly()
    check_flag("overwrite", overwrite)
    from tractive.output.results import Result

    try:
        if isinstance(results, (Result, str, dict)):
            raise TypeError
        results = list(results)
    except TypeError:
        raise InvalidInputError(f"a comparison needs a list of results, got {type(results).__name__}"
                                + (" (for one run: run_report)" if isinstance(results, Result) else "")) from None
    if len(results) < 1:
        raise InvalidInputError("a comparison needs at least one result")
    for r in results:
        _check_result(r)
    if labels is not None and not isinstance(labels, (list, tuple)):
        raise InvalidInputError(f"labels must be a list of names, one per result, got {type(labels).__name__}")
    labels = [r.name for r in results] if labels is None else [str(x) for x in labels]
    if len(labels) != len(results):
        raise InvalidInputError(f"{len(labels)} labels for {len(results)} results")
    if len(set(labels)) < len(labels):
        labels = [f"{lab} ({i + 1})" for i, lab in enumerate(labels)]
    from tractive.output.results import SimulationResult

    simulation = all(isinstance(r, SimulationResult) for r in results)
    page = _Page("tractive: comparison of " + ", ".join(labels), f"tractive {provenance()['tractive_version']} · "
                 f"comparison of {len(results)} runs")
    provs = [_run_provenance(r) for r in results]
    keys = list(dict.fromkeys(k for p in provs for k in p))
    page.section("Runs and provenance", _multi_table(labels, [{k: p.get(k) for k in keys} for p in provs]))
    if simulation:
        rows = [("speed [km/h]", 1.0), ("battery power [kW]", 1.3), ("state of charge [%]", 1.0)]
        series = (("speed_m_per_s", 3.6, "vh"), ("battery_power_w", 1e-3, "vh"), ("soc", 100.0, "linear"))
    else:
        rows = [("motor speed [rpm]", 1.0), ("battery power [kW]", 1.3), ("state of charge [%]", 1.0)]
        series = (("motor_speed_rad_per_s", _RPM_PER_RAD_PER_S, "linear"), ("battery_power_w", 1e-3, "linear"),
                  ("soc", 100.0, "linear"))
    fig = _stacked(make_subplots, rows, "time series of every run (zoom one panel, all follow)")
    fig.update_layout(hovermode="x")
    for k, (r, lab) in enumerate(zip(results, labels)):
        stride = stride_for(len(r.timeseries))
        colour = _COLOURS[k % len(_COLOURS)]
        for row, (column, scale, shape) in enumerate(series, start=1):
            fig.add_trace(_trace(go, r.timeseries, column, scale, lab, stride, shape=shape, colour=colour,
                                 group=lab, showlegend=row == 1), row=row, col=1)
    page.figure("Time series", fig, height=800)
    if simulation:
        cons = [r.summary.get("consumption_wh_per_km") for r in results]
        bar = go.Figure(go.Bar(x=labels, y=[np.nan if c is None else c for c in cons],
                               marker_color=[_COLOURS[k % len(_COLOURS)] for k in range(len(results))],
                               meta={"summary_key": "consumption_wh_per_km"}))
        bar.update_layout(title="consumption at the battery terminals", yaxis_title="consumption [Wh/km]",
                          template="plotly_white")
        page.figure("Consumption", bar, height=420)
    entries = list(dict.fromkeys(e.key for r in results for e in r.ledger.entries if e.side != "info"))
    ledger_fig = go.Figure()
    for k, (r, lab) in enumerate(zip(results, labels)):
        have = {e.key: e.energy_j for e in r.ledger.entries}
        ledger_fig.add_trace(go.Bar(x=[_label(e) for e in entries], y=[have.get(e, np.nan) / 3.6e6 for e in entries],
                                    name=lab, marker_color=_COLOURS[k % len(_COLOURS)]))
    ledger_fig.update_layout(barmode="group", title="energy ledger of every run", yaxis_title="energy [kWh]",
                             template="plotly_white")
    page.figure("Energy ledgers", ledger_fig, height=480)
    page.section("Summaries", _multi_table(labels, [r.summary for r in results]))
    data = {"kind": "comparison", "labels": labels, "provenance": provenance(), "runs": [
        {"label": lab, "name": r.name, "result_type": type(r).__name__, "provenance": p, "summary": r.summary,
         "ledger": _ledger_data(r.ledger), "parameters": r.parameters}
        for r, lab, p in zip(results, labels, provs)]}
    return _finish(page, data, path, overwrite)


@keyword_hints
def measured_report(vehicle_name: str, comparisons, path=None, *, statistics: dict | None = None,
                    overwrite: bool = False) -> str:
    """Measured runs against the simulation of the same vehicle over their speed traces.

    Parameters
    ----------
    vehicle_name
        The vehicle checked.
    comparisons
        One mapping per run: ``run`` (a :class:`~tractive.cycles.csv.MeasuredRun`), ``simulation``
        (the :class:`~tractive.output.results.SimulationResult` of the vehicle over ``run.cycle``),
        optionally ``energy`` (``(time_s, measured_j, simulated_j)``, cumulative terminal energy) and
        ``row`` (the run's figures: energy error, consumption, RMS residual).
    statistics
        Figures over all runs, shown as a table.
    """
    go, make_subplots = _plotly()
    check_flag("overwrite", overwrite)
    comparisons = list(comparisons)
    if not comparisons:
        raise InvalidInputError("give at least one measured run to compare")
    page = _Page(f"tractive: {vehicle_name} against measured runs",
                 f"tractive {provenance()['tractive_version']} · measured runs against the simulation")
    if statistics:
        page.section("Over all runs", _summary_table(statistics))
    runs_data = []
    for c in comparisons:
        run, sim = c["run"], c["simulation"]
        ts = sim.timeseries
        stride = stride_for(max(len(ts), np.size(run.time_s)))
        rows = [("speed [km/h]", 1.0), ("battery power [kW]", 1.3), ("battery current [A]", 1.0),
                ("battery voltage [V]", 1.0), ("terminal energy [kWh]", 1.0)]
        fig = _stacked(make_subplots, rows, f"{run.name}: measured against simulated ({vehicle_name})")
        t = np.asarray(run.time_s, dtype=float)[::stride]
        measured = {"speed_m_per_s": (np.asarray(run.speed_m_per_s), 3.6, 1),
                    "battery_power_w": (np.asarray(run.battery_power_w), 1e-3, 2),
                    "battery_current_a": (np.asarray(run.battery_current_a), 1.0, 3),
                    "battery_voltage_v": (np.asarray(run.battery_voltage_v), 1.0, 4)}
        for column, (values, scale, row) in measured.items():
            fig.add_trace(go.Scatter(x=t, y=values[::stride] * scale, name="measured", mode="lines",
                                     line={"color": "#222222", "width": 1.2}, legendgroup="measured",
                                     showlegend=row == 1, meta={"measured": column, "scale": scale, "stride": stride}),
                          row=row, col=1)
            shape = "linear" if column == "speed_m_per_s" else "vh"
            fig.add_trace(_trace(go, ts, column, scale, "simulated", stride, shape=shape, colour="#ff7f0e",
                                 group="simulated", showlegend=row == 1), row=row, col=1)
        if c.get("energy") is not None:
            te, em, es = (np.asarray(a, dtype=float)[::stride] for a in c["energy"])
            fig.add_trace(go.Scatter(x=te, y=em / 3.6e6, name="measured", mode="lines", line={"color": "#222222"},
                                     legendgroup="measured", showlegend=False), row=5, col=1)
            fig.add_trace(go.Scatter(x=te, y=es / 3.6e6, name="simulated", mode="lines", line={"color": "#ff7f0e"},
                                     legendgroup="simulated", showlegend=False), row=5, col=1)
        row = c.get("row") or {}
        note = ", ".join(f"{k} {_fmt(v)}" for k, v in row.items() if k in (
            "energy_error_percent", "consumption_measured_wh_per_km", "consumption_simulated_wh_per_km",
            "rms_residual_w"))
        page.figure(f"Run {run.name}", fig, note, height=1000)
        runs_data.append({"name": run.name, "row": row, "summary": sim.summary,
                          "cycle_sha256": cycle_sha256(run.cycle.name, run.cycle.time_s, run.cycle.speed_m_per_s,
                                                       run.cycle.grade_rad)})
    first = comparisons[0]["simulation"]
    vehicle = first.parameters.get("vehicle", {})
    page.section("Vehicle", _parameters_block(vehicle))
    data = {"kind": "measured", "vehicle": vehicle_name,
            "provenance": provenance(vehicle=vehicle_name, vehicle_sha256=vehicle_sha256(vehicle)),
            "statistics": statistics or {}, "runs": runs_data}
    return _finish(page, data, path, overwrite)


@keyword_hints
def range_report(range_result, path=None, *, overwrite: bool = False) -> str:
    """The report of a range estimate: range and shortcut, SOC against distance, the repeated run.

    ``range_result`` is a :class:`~tractive.chain.range.RangeResult` (``summary``, ``soc_trace``
    and ``simulation``); a ``simulation`` of ``None`` (a saved range folder) leaves out the time
    series and the ledger.
    """
    go, make_subplots = _plotly()
    check_flag("overwrite", overwrite)
    if not (hasattr(range_result, "summary") and hasattr(range_result, "soc_trace")):
        raise InvalidInputError(f"a range report needs a range estimate (tractive.estimate_range, or a saved one: "
                                f"tractive.output.load.read_range), got {type(range_result).__name__}")
    s, trace, sim = range_result.summary, range_result.soc_trace, getattr(range_result, "simulation", None)
    extra = {"vehicle": s.get("vehicle"), "cycle": s.get("cycle")}
    if sim is not None:
        prov = _run_provenance(sim)
        prov["cycle_repeated"] = s.get("cycle")
    else:
        prov = provenance(**extra)
    page = _Page(f"tractive: range of {s.get('vehicle')} on repeated {s.get('cycle')}",
                 f"tractive {prov['tractive_version']} · range estimate")
    headline = (f"<p><b>{s['range_km']:.1f} km</b> simulated (SOC {s['soc_start']:.3g} to {s['soc_end']:.3g}, "
                f"{s['cycles_fraction']:.2f} cycles); <b>{s['shortcut_range_km']:.1f} km</b> by the shortcut "
                f"(usable energy {s['usable_energy_j'] / 3.6e6:.2f} kWh over the one-cycle consumption "
                f"{s['single_cycle_consumption_wh_per_km']:.1f} Wh/km).</p>")
    page.section("Range", headline + _kv_table([(k, v) for k, v in prov.items()]))
    stride = stride_for(len(trace))
    fig = go.Figure()
    fig.add_trace(go.Scatter(x=trace["distance_m"].to_numpy(dtype=float)[::stride] * 1e-3,
                             y=trace["soc"].to_numpy(dtype=float)[::stride] * 100.0, mode="lines", name="SOC",
                             meta={"column": "soc", "scale": 100.0, "stride": stride, "x": "distance_m",
                                   "x_scale": 1e-3}))
    fig.add_hline(y=100.0 * s["soc_end"], line={"color": "#d62728", "dash": "dash"},
                  annotation_text="end of the usable window")
    left = s["range_km"] <= s["shortcut_range_km"]
    fig.add_vline(x=s["range_km"], line={"color": "#1f77b4", "dash": "dot"}, annotation_text="range",
                  annotation_position="top left" if left else "top right")
    fig.add_vline(x=s["shortcut_range_km"], line={"color": "#7f7f7f", "dash": "dot"}, annotation_text="shortcut",
                  annotation_position="bottom right" if left else "bottom left")
    fig.update_layout(title="state of charge against distance", xaxis_title="distance [km]",
                      yaxis_title="state of charge [%]", template="plotly_white")
    page.figure("State of charge", fig, height=480)
    if sim is not None:
        st = stride_for(len(sim.timeseries))
        note = "" if st == 1 else f"1 in {st} of {len(sim.timeseries):,} samples shown."
        page.figure("Time series of the repeated cycle", _simulation_timeseries(go, make_subplots, sim, st), note,
                    height=1150)
        page.figure("Energy ledger of the repeated run", _sankey(go, sim),
                    "Up to the step in which the SOC reaches the end of the window.", height=520)
    page.section("Summary", _summary_table(s))
    data = {"kind": "range", "provenance": prov, "summary": s, "soc_stride": stride,
            "simulation_summary": None if sim is None else sim.summary,
            "ledger": None if sim is None else _ledger_data(sim.ledger),
            "parameters": None if sim is None else sim.parameters}
    return _finish(page, data, path, overwrite)


def _axis_label(key: str, units: dict) -> str:
    unit = units.get(key, "")
    return f"{key} [{unit or '-'}]"


#: The metrics of a sweep's report, with what each is and its unit (the axes of its figures and pages).
SWEEP_METRIC_LABELS = {"consumption_wh_per_km": "consumption [Wh/km]",
                       "range_km": "range, usable energy / consumption [km]",
                       "hvac_energy_wh_per_km": "HVAC energy [Wh/km]"}


def _metric_names(metrics) -> str:
    names = [SWEEP_METRIC_LABELS[m].split(" [")[0].split(",")[0] for m in metrics]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


@keyword_hints
def sweep_page(table: pd.DataFrame, manifest: dict, path=None, *, units: dict | None = None,
               aggregates: dict | None = None, max_rows: int = 500, overwrite: bool = False,
               metrics=("consumption_wh_per_km", "range_km")) -> str:
    """The report of a parameter sweep.

    Parameters
    ----------
    table
        One row per variant and cycle with the parameters, ``consumption_wh_per_km`` and
        ``range_km`` (rows without a consumption left out).
    manifest
        The sweep's manifest (its ``spec``, ``parameters`` and hashes).
    units
        Unit of every parameter key (for the axes).
    aggregates
        ``{parameter: DataFrame}`` of a grid (per cycle and value: mean, min and max of each metric).
    max_rows
        Rows of the table shown in the page (the first ones, by variant).
    metrics
        The columns shown against the parameters: consumption and range, and
        ``hvac_energy_wh_per_km`` for a sweep that runs its HVAC (those of the table among them).
    """
    go, make_subplots = _plotly()
    units = dict(units or {})
    params = list(manifest.get("parameters", []))
    spec = manifest.get("spec", {})
    kind = "grid" if "grid" in spec else "monte_carlo"
    name = spec.get("name") or "sweep"
    prov = provenance(**{k: manifest.get(k) for k in ("design_hash", "vehicle_hash", "cycles_hash")},
                      vehicle=spec.get("vehicle"), cycles=", ".join(manifest.get("cycle_names", [])),
                      sweep_made_with=manifest.get("tractive_version"))
    page = _Page(f"tractive: sweep {name}", f"tractive {prov['tractive_version']} · "
                 f"{'grid' if kind == 'grid' else 'Monte Carlo'} sweep of {manifest.get('n_variants')} variants")
    page.section("Sweep and provenance", _kv_table([("description", spec.get("description", ""))]
                                                    + list(prov.items())))
    unknown = [m for m in metrics if m not in SWEEP_METRIC_LABELS]
    if unknown:
        raise InvalidInputError(f"unknown sweep metric {unknown[0]!r}; allowed: {', '.join(SWEEP_METRIC_LABELS)}")
    metrics = [m for m in metrics if m in table]
    # the colour bars of the heatmaps, each at the right of its own plot
    bar_x = {col: (col - 0.1) / len(metrics) if col < len(metrics) else 1.0 for col in range(1, len(metrics) + 1)}
    cycles = list(dict.fromkeys(table["cycle"])) if len(table) else []
    if kind == "grid" and aggregates:
        for p, g in aggregates.items():
            fig = make_subplots(rows=1, cols=len(metrics), horizontal_spacing=0.1)
            for k, cycle in enumerate(cycles):
                part = g[g["cycle"] == cycle]
                colour = _COLOURS[k % len(_COLOURS)]
                for col, m in enumerate(metrics, start=1):
                    x = part[p].to_numpy(dtype=float)
                    if len(params) > 1:
                        fig.add_trace(go.Scatter(x=np.concatenate([x, x[::-1]]),
                                                 y=np.concatenate([part[f"{m}_max"].to_numpy(dtype=float),
                                                                   part[f"{m}_min"].to_numpy(dtype=float)[::-1]]),
                                                 fill="toself", mode="lines", line={"width": 0}, fillcolor=colour,
                                                 opacity=0.15,
                                                 showlegend=False, hoverinfo="skip", legendgroup=cycle), row=1, col=col)
                    fig.add_trace(go.Scatter(x=x, y=part[f"{m}_mean"].to_numpy(dtype=float), mode="lines+markers",
                                             name=cycle, line={"color": colour}, legendgroup=cycle,
                                             showlegend=col == 1, meta={"parameter": p, "metric": m, "cycle": cycle}),
                                  row=1, col=col)
                    fig.update_xaxes(title_text=_axis_label(p, units), row=1, col=col)
                    fig.update_yaxes(title_text=SWEEP_METRIC_LABELS[m], row=1, col=col)
            band = " (band: min to max over the other parameters)" if len(params) > 1 else ""
            fig.update_layout(title=f"{name}: {_metric_names(metrics)} against {p}{band}", template="plotly_white")
            page.figure(f"Against {p}", fig, height=460)
        if len(params) >= 2 and cycles:
            first = cycles[0]
            fig = make_subplots(rows=1, cols=len(metrics), horizontal_spacing=0.14)
            for col, m in enumerate(metrics, start=1):
                pivot = table[table["cycle"] == first].pivot_table(index=params[1], columns=params[0], values=m,
                                                                   aggfunc="mean")
                fig.add_trace(go.Heatmap(x=pivot.columns.to_numpy(dtype=float), y=pivot.index.to_numpy(dtype=float),
                                         z=pivot.to_numpy(dtype=float), colorscale="Viridis",
                                         colorbar={"title": {"text": SWEEP_METRIC_LABELS[m].split(" [")[0]},
                                                   "x": bar_x[col]},
                                         name=m), row=1, col=col)
                fig.update_xaxes(title_text=_axis_label(params[0], units), row=1, col=col)
                fig.update_yaxes(title_text=_axis_label(params[1], units), row=1, col=col)
            fig.update_layout(title=f"{name}: mean {_metric_names(metrics)} (left to right) on {first}",
                              template="plotly_white")
            page.figure("Over the first two parameters", fig, height=520)
    else:
        sample = table if len(table) <= 5000 else table.iloc[:: -(-len(table) // 5000)]
        for p in params:
            fig = make_subplots(rows=1, cols=len(metrics), horizontal_spacing=0.1)
            for k, cycle in enumerate(cycles):
                part = sample[sample["cycle"] == cycle]
                for col, m in enumerate(metrics, start=1):
                    fig.add_trace(go.Scatter(x=part[p].to_numpy(dtype=float), y=part[m].to_numpy(dtype=float),
                                             mode="markers", marker={"size": 4, "color": _COLOURS[k % len(_COLOURS)],
                                                                     "opacity": 0.5},
                                             name=cycle, legendgroup=cycle, showlegend=col == 1), row=1, col=col)
                    fig.update_xaxes(title_text=_axis_label(p, units), row=1, col=col)
                    fig.update_yaxes(title_text=SWEEP_METRIC_LABELS[m], row=1, col=col)
            fig.update_layout(title=f"{name}: {_metric_names(metrics)} against {p} (each point a variant)",
                              template="plotly_white")
            page.figure(f"Against {p}", fig, height=440)
        hist = go.Figure()
        for k, cycle in enumerate(cycles):
            hist.add_trace(go.Histogram(x=table.loc[table["cycle"] == cycle, "consumption_wh_per_km"].to_numpy(dtype=float),
                                        name=cycle, opacity=0.6, marker_color=_COLOURS[k % len(_COLOURS)], nbinsx=40))
        hist.update_layout(barmode="overlay", title=f"{name}: distribution of the consumption",
                           xaxis_title="consumption [Wh/km]", yaxis_title="variants", template="plotly_white")
        page.figure("Distribution", hist, height=420)
    shown = table.iloc[:max_rows]
    columns = ["variant", "cycle", *params, *metrics, *(c for c in ("status",) if c in shown)]
    cells = [shown[c].to_numpy() for c in columns]
    values = [[_fmt(v) if not isinstance(v, str) else v for v in col] for col in cells]
    header = [f"{c} [{units[c]}]" if c in units and units[c] else c for c in columns]
    tab = go.Figure(go.Table(header={"values": header, "align": "left"}, cells={"values": values, "align": "right"}))
    tab.update_layout(title=f"{name}: the first {len(shown)} of {len(table)} rows", margin={"t": 50, "l": 10, "r": 10})
    page.figure("Table", tab, height=520)
    page.section("Specification", _parameters_block(spec))
    data = {"kind": "sweep", "provenance": prov, "manifest": manifest, "units": units, "rows": len(table),
            "metrics": {m: {c: {"min": float(table.loc[table["cycle"] == c, m].min()),
                                "max": float(table.loc[table["cycle"] == c, m].max())} for c in cycles}
                        for m in metrics}}
    return _finish(page, data, path, overwrite)
