"""Built-in scenarios, starting with the paper's case (Ramasamy et al., section 4).

The paper simulates a Mercedes-Benz C-Class saloon (Tables 1 and 3) driven by two lookup tables
of motor speed and torque. It does not give the drivetrain parameters (Km, Ra, L_H, E_B, R_B, Kp,
Ki); the values below are chosen to be physically plausible for that car and consistent with
what the paper's figures show. Each one carries its reasoning; ``docs/paper.md`` has the whole
account. None is fitted to the paper's figures by a search: the one figure that follows almost
directly from a parameter, the mean converter gain of 4.0, is a consequence of Km and E_B read
off the paper's own clues (docs/model.md).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tractive._checks import check_memory, check_scalar, describe_value, keyword_hints, suggest
from tractive._files import special_file_kind
from tractive.errors import InvalidInputError
from tractive.output.results import DrivetrainResult
from tractive.paper.drivetrain import drivetrain_parameters, simulate_drivetrain
from tractive.paper.profiles import PAPER_SPEED_TABLE_RPM, PAPER_TORQUE_TABLE_N_M, BreakpointTable, time_grid
from tractive.units import rpm_to_rad_per_s
from tractive.vehicle.params import Vehicle
from tractive.vehicle.presets import load_vehicle

__all__ = [
    "Scenario",
    "PAPER_VEHICLE_PRESET",
    "list_scenarios",
    "get_scenario",
    "run_scenario",
    "run_paper",
    "read_scenario_toml",
    "scenario_from_dict",
]

#: The vehicle of the paper's case: the preset ``mercedes_c_class_paper``, the one place where its
#: constants are written (paper Tables 1 and 3, and the drivetrain parameters the paper leaves
#: open, each with its reasoning in ``tractive/data/vehicles/mercedes_c_class_paper.toml`` and
#: ``docs/paper.md``).
PAPER_VEHICLE_PRESET = "mercedes_c_class_paper"

#: Peak memory of the paper's model per time step [bytes]: the demand, the PI loop's arrays and the
#: result's time series (measured: 395 bytes a step with tracemalloc, the paper's case at 1 ms).
PAPER_BYTES_PER_STEP = 512

#: Steady speeds on a flat road at which a scenario with a vehicle reports its road load.
ROAD_LOAD_REPORT_SPEEDS_KMH = (50, 100, 130)


@dataclass(frozen=True)
class Scenario:
    """A named demand (motor speed and torque tables) on a vehicle's drivetrain.

    ``vehicle`` is a preset name, a vehicle file or a :class:`~tractive.vehicle.params.Vehicle` with
    the paper's drivetrain (:func:`tractive.paper.drivetrain.drivetrain_parameters`).
    ``road_load_report`` adds the vehicle's steady road load at :data:`ROAD_LOAD_REPORT_SPEEDS_KMH`
    to the summary (and its road-load figure).
    """

    name: str
    description: str
    speed_table_rpm: BreakpointTable
    torque_table_n_m: BreakpointTable
    vehicle: Vehicle | str | Path = PAPER_VEHICLE_PRESET
    time_step_s: float = 0.01
    road_load_report: bool = False
    notes: dict = field(default_factory=dict)

    def demand(self, time_step_s: float | None = None):
        """Sample the demand tables: ``(time_s, speed_rad_per_s, torque_n_m)``."""
        step = self.time_step_s if time_step_s is None else time_step_s
        start = max(self.speed_table_rpm.start_s, self.torque_table_n_m.start_s)
        end = min(self.speed_table_rpm.end_s, self.torque_table_n_m.end_s)
        if isinstance(step, (int, float)) and math.isfinite(step) and step > 0:  # else time_grid names the problem
            check_memory((end - start) / step + 1, PAPER_BYTES_PER_STEP,
                         f"scenario {self.name!r} at a time step of {step:g} s ({(end - start) / step + 1:.3g} steps)",
                         "choose a longer time step (--time-step)")
            # a step longer than a segment of a table passes over its breakpoints (a step of 50 s
            # samples the paper's torque only where it is 0 and gave 0 kWh of shaft work)
            shortest, table = min((float(np.diff(tb.time_s).min()), tb.name)
                                  for tb in (self.speed_table_rpm, self.torque_table_n_m))
            if step > shortest * (1.0 + 1e-9):
                raise InvalidInputError(
                    f"time step {step:g} s is longer than the shortest segment of the {table} table of scenario "
                    f"{self.name!r} ({shortest:g} s): the samples would pass over its breakpoints; allowed: up to "
                    f"{shortest:g} s (--time-step)")
        t = time_grid(start, end, step)
        return t, rpm_to_rad_per_s(self.speed_table_rpm(t)), self.torque_table_n_m(t)

    def resolved_vehicle(self) -> Vehicle:
        """The scenario's vehicle, loaded when given by name or file."""
        return self.vehicle if isinstance(self.vehicle, Vehicle) else load_vehicle(self.vehicle)

    @keyword_hints
    def run(self, *, time_step_s: float | None = None, gain: str = "pi", vehicle: Vehicle | None = None) -> DrivetrainResult:
        """Simulate the scenario; ``vehicle`` replaces the scenario's own when given."""
        t, w, tq = self.demand(time_step_s)
        car = vehicle if vehicle is not None else self.resolved_vehicle()
        result = simulate_drivetrain(t, w, tq, car, gain=gain, name=self.name)
        if self.road_load_report:
            for speed_kmh in ROAD_LOAD_REPORT_SPEEDS_KMH:
                v = speed_kmh / 3.6
                force = float(car.road_load_force_n(v))
                result.summary[f"road_load_force_at_{speed_kmh}_kmh_n"] = force
                result.summary[f"road_load_power_at_{speed_kmh}_kmh_w"] = force * v
        return result


_FOUR_QUADRANT_SPEED = BreakpointTable(
    "motor speed", "rpm", np.array([0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]),
    np.array([0.0, 1500.0, 1500.0, 0.0, -800.0, -800.0, 0.0]),
)
_FOUR_QUADRANT_TORQUE = BreakpointTable(
    "motor torque", "N m", np.array([0.0, 5.0, 15.0, 20.0, 28.0, 32.0, 38.0, 45.0, 55.0, 60.0]),
    np.array([0.0, 300.0, 100.0, -250.0, -250.0, -200.0, -150.0, 120.0, 150.0, 0.0]),
)

_SCENARIOS = {
    "paper": Scenario(
        name="paper",
        description="Ramasamy et al. section 4: Mercedes-Benz C-Class, speed and torque lookup tables, 0-100 s",
        speed_table_rpm=PAPER_SPEED_TABLE_RPM,
        torque_table_n_m=PAPER_TORQUE_TABLE_N_M,
        road_load_report=True,
    ),
    "four-quadrant": Scenario(
        name="four-quadrant",
        description="The paper's drivetrain driven forward and in reverse, motoring and braking in all four quadrants",
        speed_table_rpm=_FOUR_QUADRANT_SPEED,
        torque_table_n_m=_FOUR_QUADRANT_TORQUE,
    ),
}


_SCENARIO_KEYS = ("name", "description", "time_step_s", "vehicle", "speed_table", "torque_table")


def _table_from(data, section: str, value_key: str, name: str, unit: str) -> BreakpointTable:
    table = data.get(section)
    if not isinstance(table, dict):
        raise InvalidInputError(f"scenario needs a [{section}] table with time_s and {value_key}")
    unknown = [k for k in table if k not in ("time_s", value_key)]
    if unknown:
        raise InvalidInputError(f"unknown key '{section}.{unknown[0]}'{suggest(unknown[0], ('time_s', value_key))}; "
                                f"valid keys: time_s, {value_key}")
    for key in ("time_s", value_key):
        if key not in table:
            raise InvalidInputError(f"[{section}] needs {key}")
    return BreakpointTable(name, unit, table["time_s"], table[value_key])


def scenario_from_dict(data: dict, *, where: str = "scenario", base_dir=".") -> Scenario:
    """A :class:`Scenario` from a mapping (a parsed scenario TOML file).

    Keys: ``name``, optional ``description`` and ``time_step_s``; ``vehicle``, a preset name or a
    vehicle file (relative to ``base_dir``, the scenario file's folder) with the paper's
    drivetrain, default :data:`PAPER_VEHICLE_PRESET`; ``[speed_table]`` (``time_s``, ``speed_rpm``)
    and ``[torque_table]`` (``time_s``, ``torque_n_m``).
    """
    if not isinstance(data, dict):
        raise InvalidInputError(f"{where} must be a table")
    for key in data:
        if key not in _SCENARIO_KEYS:
            hint = " (the drivetrain's parameters live in a vehicle file: vehicle = \"FILE.toml\")" \
                if key in ("motor", "battery", "controller") else ""
            raise InvalidInputError(f"unknown key '{key}' in {where}{suggest(key, _SCENARIO_KEYS)}{hint}; "
                                    f"valid keys: {', '.join(_SCENARIO_KEYS)}")
    vehicle_ref = data.get("vehicle", PAPER_VEHICLE_PRESET)
    if not isinstance(vehicle_ref, str) or not vehicle_ref:
        raise InvalidInputError(f"{where}: vehicle must be a preset name or a vehicle file, got {vehicle_ref!r}")
    candidate = Path(base_dir) / vehicle_ref
    vehicle = load_vehicle(candidate if vehicle_ref.lower().endswith(".toml") else vehicle_ref)
    drivetrain_parameters(vehicle, "exact")  # refused here, naming the file, if it is not the paper's kind
    name = data.get("name", "scenario")
    if not isinstance(name, str) or not name:
        raise InvalidInputError("scenario name must be a non-empty string")
    step = check_scalar("time_step_s", data.get("time_step_s", 0.01), "s", gt=0.0)
    speed = _table_from(data, "speed_table", "speed_rpm", "motor speed", "rpm")
    torque = _table_from(data, "torque_table", "torque_n_m", "motor torque", "N m")
    if (speed.start_s, speed.end_s) != (torque.start_s, torque.end_s):  # else cut to their overlap, unsaid
        raise InvalidInputError(f"[speed_table] spans {speed.start_s:g} to {speed.end_s:g} s and [torque_table] "
                                f"{torque.start_s:g} to {torque.end_s:g} s; give both over the same times")
    return Scenario(
        name=name,
        description=str(data.get("description", "")),
        speed_table_rpm=speed,
        torque_table_n_m=torque,
        vehicle=vehicle,
        time_step_s=step,
    )


def read_scenario_toml(path) -> Scenario:
    """Read a scenario file (see :func:`scenario_from_dict`); errors name the file and the key."""
    p = Path(path)
    if (kind := special_file_kind(p)) is not None:  # a folder, a device, a pipe (whose reading would wait)
        raise InvalidInputError(f"scenario file {p} is a {kind}, not a regular file")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InvalidInputError(f"scenario file {p} does not exist") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidInputError(f"cannot read scenario file {p}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InvalidInputError(f"{p} is not valid TOML: {exc}") from None
    try:
        return scenario_from_dict(data, where=str(p), base_dir=p.parent)
    except InvalidInputError as exc:
        raise InvalidInputError(f"{p}: {exc}") from None


def list_scenarios() -> list[str]:
    """Names of the built-in scenarios."""
    return list(_SCENARIOS)


def get_scenario(name: str) -> Scenario:
    """The built-in scenario called ``name`` (or a scenario TOML file); an unknown name raises."""
    if not isinstance(name, str):
        raise InvalidInputError(f"scenario must be a name or a scenario TOML file, got {describe_value(name, 60)}; "
                                f"built-in scenarios: {', '.join(_SCENARIOS)}")
    if name.lower().endswith(".toml"):
        return read_scenario_toml(name)
    try:
        return _SCENARIOS[name]
    except KeyError:
        raise InvalidInputError(
            f"unknown scenario {name!r}{suggest(str(name), _SCENARIOS)}; built-in scenarios: {', '.join(_SCENARIOS)}"
        ) from None


def run_scenario(name: str, *, time_step_s: float | None = None, **options) -> DrivetrainResult:
    """Run a built-in scenario by name, or a scenario file (options as in :meth:`Scenario.run`)."""
    return get_scenario(name).run(time_step_s=time_step_s, **options)


@keyword_hints
def run_paper(*, time_step_s: float = 0.01, gain: str = "pi") -> DrivetrainResult:
    """Run the paper's case (section 4) and return its result: one call for the whole reproduction."""
    return run_scenario("paper", time_step_s=time_step_s, gain=gain)
