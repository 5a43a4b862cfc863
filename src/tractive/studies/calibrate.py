"""Calibration: fit a vehicle's energy parameters to measured runs (dynamometer or data logger).

A measured run is a speed trace with the battery's terminal voltage and current
(:func:`read_measured_csv`). :func:`calibrate` simulates the *measured* speed trace with a base
vehicle and adjusts a fixed set of parameters (:data:`PARAMETERS`) so that the simulated battery
terminal energy matches the measured one, window by window, in the least-squares sense
(:func:`scipy.optimize.least_squares`, bounded, with parameter scaling). The uncertainty of the
fitted values comes from the Jacobian at the solution; a parameter the runs cannot determine is
refused with a message that says which data would determine it. See ``docs/calibration.md`` for
the method and the results on a real car.

Parameters (names are vehicle keys, as :meth:`Vehicle.replace` takes them; short aliases in
brackets):

- ``road_load.a_n``, ``road_load.b_n_per_m_per_s``, ``road_load.c_n_per_m2_per_s2`` (``a``,
  ``b``, ``c``): coast-down coefficients ``F = A + B v + C v^2``. A base vehicle given by drag and
  rolling coefficients is first converted to this form (``A = Cr0 m g``, ``B = Cr1 m g``,
  ``C = rho Cd A / 2``), which gives the same road load;
- ``body.mass_kg`` (``mass``): the mass, which with a ``[road_load]`` table acts only through the
  inertia (and the grade, if the runs have one). The effective inertial mass is
  ``rotating_mass_factor * mass + wheels * J / r^2`` with the base's rotating-inertia terms, and
  is reported beside it;
- ``motor.efficiency_scale`` (``efficiency``): multiplier on the motor's efficiency model, the
  drivetrain-efficiency handle (the transmission and converter efficiencies stay as in the base);
- ``motor.copper_loss_w_per_n2_m2`` (``copper``), ``motor.constant_loss_w`` (``constant_loss``):
  the torque-dependent and the constant loss of a ``loss_model`` motor (load-dependent
  efficiency). Its speed-dependent iron and windage losses are not offered: with a fixed gear
  they act on battery power as A and C do, and the fit could not tell them apart;
- ``regen.max_fraction`` (``regen``): the share of wheel braking power the motor takes;
- ``regen.max_deceleration_m_per_s2`` (``regen_decel``): blended braking, the hardest braking the
  motor does alone (its braking force is at most mass times this; friction brakes beyond). A base
  without this limit starts the fit at half the hardest measured deceleration;
- ``regen.fade_speed_m_per_s`` (``fade``): the speed below which regeneration fades to zero;
- ``auxiliary.power_w`` (``aux``): constant auxiliary load;
- the thermal models (a base vehicle with the table; ``docs/thermal.md``): the cabin's conductance,
  heat capacity, start above ambient and sun (``cabin_ua``, ``cabin_c``, ``cabin_offset``,
  ``solar``), the HVAC's set point, electrical limit and A/C and heat-pump COP (``set_point``,
  ``hvac_max``, ``ac_cop``, ``hp_cop``), the pack's Arrhenius B, the temperature of its full charge
  limit, its start above ambient and heat capacity (``arrhenius``, ``charge_full``, ``pack_offset``,
  ``pack_c``), and the cold car's tyre, cold-road and oil coefficients and warm-up distance
  (``tyre_cold``, ``cold_road``, ``oil_cold``, ``warm_up``).

HVAC first (``hvac_first=True``, ``--hvac-first``): when the runs log the HVAC's electrical power
(``hvac_power_w``, or ``heating_power_w``/``aircon_power_w``) and the base has an ``[hvac]``
table, the HVAC model (:data:`DEFAULT_HVAC_PARAMETERS`, those the logs determine) is fitted to the
logged HVAC energy of each window first, and held while the rest is fitted to the battery energy.

Thermal defaults: runs whose mean ambient temperatures span at least 5 K give the base the thermal
tables it lacks, with their documented defaults (``thermal``, ``--thermal/--no-thermal``), and the
default fit adds the cold road's coefficient and the A/C's COP (:data:`DEFAULT_THERMAL_PARAMETERS`);
one the runs do not determine (no A/C in them) is held and said so.

Battery power alone cannot tell a higher road load from a lower efficiency: in motoring the
battery sees road load / efficiency, in braking road load * efficiency * regeneration share, so a
change of road load and mass by a factor k, of the efficiency by k and of the regeneration share
by 1/k^2 gives the same battery power (exactly so for a constant-efficiency motor; an efficiency
map breaks the tie only through its shape). :data:`DEFAULT_PARAMETERS` therefore fits A, C, the
mass, the regeneration model (share, blending deceleration, fade speed) and the auxiliary load and
holds the base's efficiency model; fit
``motor.efficiency_scale`` instead of the regeneration share (or of the road load) when that is
known. B is held by default as well: over the speeds of usual test runs it trades against A and
C, and a free B makes predictions for other cycles unstable (``docs/calibration.md``).

Identifiability is checked at the start and at the solution: a parameter whose column of the
Jacobian is (nearly) zero, or a set whose normalised ``J^T J`` is near-singular, is refused with
an :class:`~tractive.errors.InvalidInputError` naming the parameters and the data that would
determine them.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping, Sequence
from types import MappingProxyType

import numpy as np

from tractive._checks import check_memory, check_scalar, suggest
from tractive._checks import printable
from tractive.cycles.csv import MeasuredRun
from tractive.errors import InfeasibleDemandError, InvalidInputError
from tractive.units import ZERO_CELSIUS_K
from tractive.vehicle.params import Vehicle, vehicle_from_dict, with_thermal_defaults

__all__ = [
    "Parameter",
    "PARAMETERS",
    "DEFAULT_PARAMETERS",
    "DEFAULT_HVAC_PARAMETERS",
    "DEFAULT_THERMAL_PARAMETERS",
    "fit_hvac",
    "DEFAULT_WINDOW_S",
    "Calibration",
    "road_load_form",
    "calibrate",
    "evaluate_run",
    "validate_measured",
    "energy_traces",
    "MEASURED_REPORT_FILES",
    "format_report",
    "format_measured",
    "sample_power_w",
    "standstill_power_w",
    "MEASURED_VOLTAGE_FACTORS",
    "check_run_fits_pack",
    "check_window",
    "UndeterminedParametersError",
    "resolve_parameters",
]

#: Length of the energy windows of the residual [s].
DEFAULT_WINDOW_S = 10.0

# Identifiability thresholds. A parameter whose change by its scale changes the weighted
# residual by less than _MIN_SENSITIVITY of the weighted measured signal has no effect on the
# data. A normalised J^T J (columns of unit length) whose condition number exceeds _MAX_CONDITION
# leaves a combination of parameters undetermined: its standard error is sqrt(_MAX_CONDITION) ~ 300
# times that of a well-separated parameter. Fits that the data support come out at 1e1-1e4 (A, B,
# C, mass, efficiency and aux on urban, highway and steady runs: ~1e4); road load, efficiency scale
# and regeneration share together, which only the shape of an efficiency map separates, at ~2e5;
# exactly degenerate sets at 1e15 and more.
_MIN_SENSITIVITY = 1e-4
_MAX_CONDITION = 1e5
_NULL_COVER = 0.98  # an undetermined direction is named by the parameters making up 98 % of it
# Relative finite-difference step, as a fraction of each parameter's scale.
_FD_STEP = 1e-4


# --------------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One fittable parameter: its vehicle key, unit, meaning and what determines it."""

    key: str
    alias: str
    unit: str
    description: str
    determined_by: str
    unset: float = math.inf  # what a vehicle that leaves it out has: no limit, or (losses) zero

    def value(self, vehicle: Vehicle) -> float:
        """The vehicle's value (:attr:`unset` when the vehicle leaves it out)."""
        section, _, field = self.key.partition(".")
        table = getattr(vehicle, section)
        if table is None:
            raise InvalidInputError(f"calibration parameter {self.key} needs a base vehicle with a [{section}] table "
                                    "(an empty table takes the documented defaults)")
        value = getattr(table, field)
        if value is None and self.key == "pack_thermal.heat_capacity_j_per_k":
            from tractive.chain import pack

            return float(pack.pack_variants([vehicle]).params[0, pack.COLUMN_NUMBERS["PK_C"]])
        return self.unset if value is None else float(value)


PARAMETERS: Mapping[str, Parameter] = MappingProxyType({p.key: p for p in (
    Parameter("road_load.a_n", "a", "N", "coast-down constant term A",
              "runs that move; A is told apart from the auxiliary load by standstill or low-speed driving"),
    Parameter("road_load.b_n_per_m_per_s", "b", "N/(m/s)", "coast-down linear term B",
              "runs at several clearly different speeds (three or more, e.g. urban, highway and a constant high speed)"),
    Parameter("road_load.c_n_per_m2_per_s2", "c", "N/(m/s)^2", "coast-down quadratic term C",
              "runs at several clearly different speeds, including high speed"),
    Parameter("body.mass_kg", "mass", "kg", "mass (effective inertial mass with the base's rotating-inertia terms)",
              "a run with acceleration and deceleration"),
    Parameter("motor.efficiency_scale", "efficiency", "", "multiplier on the motor's efficiency model",
              "a known road load (fix A, B, C from a coast-down) or a known regeneration share"),
    Parameter("motor.copper_loss_w_per_n2_m2", "copper", "W/(N m)^2", "copper-loss coefficient k_c of a loss_model motor",
              "runs with accelerations or braking of different strength (the loss grows with torque squared)", 0.0),
    Parameter("motor.constant_loss_w", "constant_loss", "W", "constant loss C of a loss_model motor while it turns",
              "runs with standstill and driving at several speeds (C acts like an auxiliary load that stops at rest)", 0.0),
    Parameter("regen.max_fraction", "regen", "", "share of wheel braking power taken by the motor",
              "a run with braking above the regeneration fade speed"),
    Parameter("regen.max_deceleration_m_per_s2", "regen_decel", "m/s^2",
              "hardest braking the motor does alone (blended braking; friction brakes beyond it)",
              "runs with decelerations both gentler and harder than the limit (a city cycle)"),
    Parameter("regen.fade_speed_m_per_s", "fade", "m/s", "speed below which regeneration fades out to standstill",
              "runs that brake to a stop (a city cycle)"),
    Parameter("auxiliary.power_w", "aux", "W", "constant auxiliary electrical load",
              "standstill in a run, or runs at several speeds"),
    # thermal models (the base vehicle needs the table; docs/thermal.md)
    Parameter("cabin.conductance_w_per_k", "cabin_ua", "W/K", "conductance of the cabin to ambient",
              "runs with heating or cooling at several ambient temperatures (the HVAC's holding load)"),
    Parameter("cabin.heat_capacity_j_per_k", "cabin_c", "J/K", "heat capacity of the cabin",
              "runs that start with the cabin far from its set point (the warm-up or cool-down)"),
    Parameter("cabin.initial_offset_k", "cabin_offset", "K", "cabin temperature above ambient at the start",
              "runs whose HVAC works hard at the start (a cold or hot cabin)"),
    Parameter("cabin.solar_load_w", "solar", "W", "solar heat into the cabin",
              "runs with cooling (A/C) and with heating"),
    Parameter("hvac.set_point_k", "set_point", "K", "cabin set point", "runs with steady heating or cooling"),
    Parameter("hvac.max_power_w", "hvac_max", "W", "largest electrical power of the HVAC",
              "runs that start with a cold cabin (the heater at its limit)"),
    Parameter("hvac.ac_carnot_fraction", "ac_cop", "", "A/C COP as a fraction of the Carnot COP",
              "runs with the A/C running (ambient above the set point)"),
    Parameter("hvac.heat_pump_carnot_fraction", "hp_cop", "", "heat pump COP as a fraction of the Carnot COP",
              "runs with the heat pump heating"),
    Parameter("pack_thermal.resistance_activation_temperature_k", "arrhenius", "K",
              "Arrhenius B of the battery resistance", "runs at clearly different pack temperatures with high currents"),
    Parameter("pack_thermal.charge_full_temperature_k", "charge_full", "K",
              "pack temperature from which the full charge (regeneration) power is taken",
              "runs with strong braking at several pack temperatures (a cold pack recuperates less)"),
    Parameter("pack_thermal.initial_offset_k", "pack_offset", "K", "pack temperature above ambient at the start",
              "runs with strong braking with a cold pack"),
    Parameter("pack_thermal.heat_capacity_j_per_k", "pack_c", "J/K", "heat capacity of the pack",
              "long runs with high currents (the pack warming)"),
    Parameter("warm_up.rolling_resistance_temperature_coefficient_per_k", "tyre_cold", "1/K",
              "relative change of rolling resistance per kelvin below the reference",
              "runs at several ambient temperatures"),
    Parameter("warm_up.cold_road_coefficient_per_k", "cold_road", "1/K",
              "rolling resistance per kelvin of ambient below the reference that does not warm up (winter tyres, "
              "wet roads)", "runs at several ambient temperatures, some below the reference", 0.0),
    Parameter("warm_up.drivetrain_viscous_share", "oil_cold", "", "share of the transmission loss that follows oil viscosity",
              "runs at several ambient temperatures"),
    Parameter("warm_up.warm_up_distance_m", "warm_up", "m", "distance constant of the warm-up of tyres and oil",
              "cold runs, long and short"),
)})
_THERMAL_KEYS = tuple(k for k in PARAMETERS if k.partition(".")[0] in ("cabin", "hvac", "pack_thermal", "warm_up"))
#: HVAC parameters fitted first to logged HVAC power (those the logs determine; the others are held).
#: Steady heating and cooling determine the conductance (at rest; its rise with speed is held) and
#: the A/C's COP. The sun's heat and the cabin's start temperature differ from trip to trip (a car
#: parked in the sun or in a garage): fitted too, they made the conductance of fits on seven of the
#: eight shared BMW i3 trips range over 68-218 W/K (docs/real-roads.md), so they are held; the set
#: point trades against that heat and the heat capacity against the start temperature: held too.
DEFAULT_HVAC_PARAMETERS = ("cabin.conductance_w_per_k", "hvac.ac_carnot_fraction")
#: Thermal parameters added to :data:`DEFAULT_PARAMETERS` when the base has their table and the
#: runs span ambient temperatures at least :data:`THERMAL_SPAN_K` apart (those the runs determine).
DEFAULT_THERMAL_PARAMETERS = ("warm_up.cold_road_coefficient_per_k", "hvac.ac_carnot_fraction")
THERMAL_SPAN_K = 5.0
_ALIASES = {p.alias: p.key for p in PARAMETERS.values()}

#: Parameters fitted when none are named: coast-down A and C, mass, the regeneration model (share,
#: blending deceleration, fade speed) and the auxiliary load (B is held at the base's value: battery
#: energy determines it poorly, see the module docstring).
DEFAULT_PARAMETERS = ("road_load.a_n", "road_load.c_n_per_m2_per_s2", "body.mass_kg", "regen.max_fraction",
                      "regen.max_deceleration_m_per_s2", "regen.fade_speed_m_per_s", "auxiliary.power_w")


class UndeterminedParametersError(InvalidInputError):
    """The runs cannot determine some fitted parameters: each has no effect on their battery energy.

    ``parameters`` holds their keys (in the documented order), so that a caller can hold them at the
    base's values and fit again without reading the message.
    """

    def __init__(self, message: str, parameters: Sequence[str]) -> None:
        super().__init__(message)
        self.parameters = tuple(parameters)

    def __reduce__(self):  # pickled with its keys (to and from worker processes)
        return type(self), (str(self), self.parameters)


def resolve_parameters(parameters) -> tuple[str, ...]:
    """Keys of :data:`PARAMETERS` from keys or aliases (a sequence, or one string separated by commas or
    spaces), in the documented order; ``None``: :data:`DEFAULT_PARAMETERS`. An unknown or repeated
    name is an :class:`InvalidInputError` naming it."""
    if parameters is None:
        return DEFAULT_PARAMETERS
    if isinstance(parameters, str):
        parameters = [p for p in parameters.replace(",", " ").split() if p]
    names = []
    for p in parameters:
        if not isinstance(p, str):
            raise InvalidInputError(f"parameter names must be strings, got {p!r}")
        key = _ALIASES.get(p.strip().lower(), p.strip())
        if key not in PARAMETERS:
            valid = list(PARAMETERS) + list(_ALIASES)
            raise InvalidInputError(f"unknown calibration parameter '{p}'{suggest(p, valid)}; valid: "
                                    + ", ".join(f"{k} ({v.alias})" for k, v in PARAMETERS.items()))
        if key in names:
            raise InvalidInputError(f"calibration parameter '{key}' is named twice")
        names.append(key)
    if not names:
        raise InvalidInputError("no calibration parameters named; choose from " + ", ".join(PARAMETERS))
    # keep the documented order
    return tuple(k for k in PARAMETERS if k in names)


#: Priors used when none are given (``priors=None``): C within 5 % of the base's value, for a base
#: whose C comes from the car's published drag coefficient and frontal area (a Cd given to two digits
#: and a frontal area to a few per cent make about 5 %). Applied when C is fitted; ``priors={}``
#: fits without any. Battery energy alone trades C against A, the regeneration and the losses that
#: grow with speed (docs/calibration.md, "Priors").
DEFAULT_PRIORS = {"road_load.c_n_per_m2_per_s2": 0.05}


def _resolve_priors(priors, keys: tuple[str, ...]) -> tuple[list[str], list[float]]:
    """The keys and relative sigmas of ``priors`` (``{key or alias: relative sigma}``), each a fitted
    parameter with a sigma above 0; ``None``: those of :data:`DEFAULT_PRIORS` that are fitted."""
    if priors is None:
        priors = {k: sg for k, sg in DEFAULT_PRIORS.items() if k in keys}
    if not isinstance(priors, Mapping):
        raise InvalidInputError(f"priors must be a mapping of parameter to relative sigma, got {type(priors).__name__}")
    out_keys, out_sigmas = [], []
    for name, sigma in priors.items():
        key = resolve_parameters([name])[0]
        if key not in keys:
            raise InvalidInputError(f"prior on {name}: not among the fitted parameters ({', '.join(keys)})")
        if key in out_keys:
            raise InvalidInputError(f"prior on {key} given twice")
        out_keys.append(key)
        out_sigmas.append(check_scalar(f"prior sigma of {key} (a fraction of the base's value)", sigma, gt=0.0,
                                       le=10.0))
    return out_keys, out_sigmas


def road_load_form(vehicle: Vehicle) -> Vehicle:
    """The vehicle with its road load as ``[road_load]`` coast-down coefficients.

    ``A = Cr0 m g``, ``B = Cr1 m g``, ``C = rho Cd A / 2`` with the vehicle's own mass, gravity and
    air density, so the road load is the same; a vehicle that already has ``[road_load]`` is
    returned unchanged.
    """
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"base vehicle must be a tractive Vehicle, got {type(vehicle).__name__}")
    if vehicle.road_load is not None:
        return vehicle
    rl = vehicle.road_load_coefficients
    weight = vehicle.body.mass_kg * vehicle.ambient.gravity_m_per_s2
    data = vehicle.to_dict()
    body = data["body"]
    for key in ("drag_coefficient", "frontal_area_m2", "rolling_resistance_coefficient"):
        body.pop(key, None)
    body["rolling_resistance_speed_coefficient_s_per_m"] = 0.0
    data["road_load"] = {"a_n": rl["cr0"] * weight, "b_n_per_m_per_s": rl["cr1"] * weight,
                         "c_n_per_m2_per_s2": 0.5 * rl["air_density_kg_per_m3"] * rl["drag_area_m2"]}
    return vehicle_from_dict(data)


def _scale_and_bounds(base: Vehicle, key: str) -> tuple[float, float, float]:
    """Typical size (for scaling and finite differences) and bounds of a parameter."""
    x0 = PARAMETERS[key].value(base)
    if key == "road_load.a_n":
        return max(abs(x0), 50.0), 0.0, 1e4
    if key == "road_load.b_n_per_m_per_s":
        return max(abs(x0), 2.0), -200.0, 200.0
    if key == "road_load.c_n_per_m2_per_s2":
        return max(abs(x0), 0.1), 0.0, 10.0
    if key == "body.mass_kg":
        return x0, 0.2 * x0, min(5.0 * x0, 1e5)
    if key == "motor.efficiency_scale":
        peak = base.motor.peak_efficiency
        return 1.0, 0.2, (1.0 / peak) * (1.0 - 1e-9) if peak is not None else 2.0
    if key == "motor.copper_loss_w_per_n2_m2":
        return max(abs(x0), 0.01), 0.0, 1e3
    if key == "motor.constant_loss_w":
        return max(abs(x0), 100.0), 0.0, 1e5
    if key == "regen.max_fraction":
        return 0.5, 0.0, 1.0
    if key == "regen.max_deceleration_m_per_s2":
        return 1.0, 0.05, 20.0
    if key == "regen.fade_speed_m_per_s":
        return 2.0, 0.0, 20.0
    if key == "auxiliary.power_w":
        return max(abs(x0), 200.0), 0.0, 2e4
    thermal = {"cabin.conductance_w_per_k": (50.0, 1.0, 1000.0), "cabin.heat_capacity_j_per_k": (5e4, 1e4, 1e6),
               "cabin.initial_offset_k": (5.0, -20.0, 40.0), "cabin.solar_load_w": (200.0, 0.0, 3000.0),
               "hvac.set_point_k": (2.0, 291.15, 299.15), "hvac.max_power_w": (2000.0, 500.0, 5e4),
               "hvac.ac_carnot_fraction": (0.1, 0.02, 1.0), "hvac.heat_pump_carnot_fraction": (0.1, 0.02, 1.0),
               "pack_thermal.resistance_activation_temperature_k": (1000.0, 0.0, 1e4),
               "pack_thermal.initial_offset_k": (3.0, -20.0, 40.0), "pack_thermal.heat_capacity_j_per_k": (5e4, 1e4, 1e7),
               "warm_up.rolling_resistance_temperature_coefficient_per_k": (0.005, 0.0, 0.03),
               "warm_up.cold_road_coefficient_per_k": (0.01, 0.0, 0.1),
               "warm_up.drivetrain_viscous_share": (0.3, 0.0, 1.0), "warm_up.warm_up_distance_m": (5000.0, 100.0, 1e5)}
    if key in thermal:
        return thermal[key]
    if key == "pack_thermal.charge_full_temperature_k":
        return 5.0, base.pack_thermal.charge_zero_temperature_k + 1.0, 323.15
    raise AssertionError(key)  # pragma: no cover


def _apply(base: Vehicle, keys: Sequence[str], x: np.ndarray) -> Vehicle:
    data = base.to_dict()
    for key, value in zip(keys, x):
        section, _, field = key.partition(".")
        data[section][field] = float(value)
    return vehicle_from_dict(data)


# --------------------------------------------------------------------------------------------------
# Residual: measured minus simulated battery energy over consecutive windows
# --------------------------------------------------------------------------------------------------


#: Memory of a fit per energy window and fitted parameter [bytes]: the columns of the Jacobian and
#: the least-squares solver's copies of them (SVD), and per window for the window energies.
_BYTES_PER_WINDOW_PARAMETER = 64
_BYTES_PER_WINDOW = 128


def check_window(runs, window_s) -> float:
    """``window_s`` as a float, refused unless it is above 0 and no longer than the shortest run:
    a run shorter than one window would give a single window of its own length, not of
    ``window_s`` (the same rule for ``calibrate`` and ``validate``)."""
    window_s = check_scalar("window_s", window_s, "s", gt=0.0)
    short = min(runs, key=lambda r: r.duration_s)
    if window_s > short.duration_s:
        raise InvalidInputError(
            f"window_s = {window_s:g} s is longer than measured run '{printable(short.name)}' ({short.duration_s:g} s): "
            f"the run would not hold one window of that length; allowed: above 0 s up to {short.duration_s:g} s, the "
            "duration of the shortest run (--window)")
    return window_s


def check_window_memory(runs, window_s: float, n_parameters: int) -> None:
    """Refuse a window so short (or runs so long) that the windows would not fit the memory budget,
    before any window array is made."""
    count = sum((float(r.time_s[-1]) - float(r.time_s[0])) / window_s + 1.0 for r in runs)  # inf for 1e-300 s
    check_memory(count, _BYTES_PER_WINDOW + n_parameters * _BYTES_PER_WINDOW_PARAMETER,
                 f"energy windows of {window_s:g} s over the measured runs ({count:.3g} windows)",
                 "choose a longer window (--window), at least the runs' sample step")


def _window_index(time: np.ndarray, window_s: float) -> np.ndarray:
    """Window number of each step (``time[i]`` to ``time[i+1]``): consecutive windows of about
    ``window_s``; a last window shorter than half of that joins the one before. Windows that hold
    no step (a window shorter than the sample step, or a gap in the log) are left out, so that
    every window has a length and an energy (numbered 0, 1, ... without holes)."""
    start = time[:-1] - time[0]
    idx = np.floor(start / window_s + 1e-9).astype(int)
    last = idx[-1]
    if last > 0 and time[-1] - (time[0] + last * window_s) < 0.5 * window_s:
        idx[idx == last] = last - 1
    if idx[0] > 0 or np.any(np.diff(idx) > 1):  # some windows are empty: number the others consecutively
        _, idx = np.unique(idx, return_inverse=True)
    return idx


@dataclasses.dataclass(frozen=True)
class _Prepared:
    run: MeasuredRun
    window: np.ndarray         # window number of each step
    n_windows: int
    window_s: np.ndarray       # length of each window [s]
    measured_j: np.ndarray     # measured energy per window [J]
    scale_j: float             # RMS of measured window energies [J]


def _prepare(run: MeasuredRun, window_s: float) -> _Prepared:
    t = run.time_s
    h = np.diff(t)
    e_step = _step_energy_j(run.battery_power_w, h)
    idx = _window_index(t, window_s)
    n = int(idx[-1]) + 1
    measured = np.bincount(idx, weights=e_step, minlength=n)
    lengths = np.bincount(idx, weights=h, minlength=n)
    scale = float(np.sqrt(np.mean(measured**2)))
    if not scale > 0.0:
        raise InvalidInputError(f"measured run '{printable(run.name)}' has no battery power (V * I is zero throughout)")
    return _Prepared(run, idx, n, lengths, measured, scale)


def _run_list(runs, empty_message: str) -> list[MeasuredRun]:
    """``runs`` (one MeasuredRun or several) as a non-empty list of MeasuredRun."""
    if isinstance(runs, MeasuredRun):
        runs = [runs]
    runs = list(runs)
    if not runs:
        raise InvalidInputError(empty_message)
    for i, r in enumerate(runs):
        if not isinstance(r, MeasuredRun):
            raise InvalidInputError(f"run {i} is not a MeasuredRun, got {type(r).__name__}")
    return runs


def check_current_sign_of_run(prep: _Prepared, simulated_j: np.ndarray, who: str) -> None:
    """Refuse a run that charges the battery on balance while the vehicle needs energy to drive it."""
    measured, simulated = float(prep.measured_j.sum()), float(simulated_j.sum())
    if measured < 0.0 < simulated and prep.run.distance_m > 0.0:
        raise InvalidInputError(
            f"measured run '{printable(prep.run.name)}' charges the battery on balance ({measured / 3.6e6:.3g} kWh) while the "
            f"{who} needs {simulated / 3.6e6:.3g} kWh to drive it: the current sign is probably reversed; "
            "read the file with the other sign convention (current_sign='discharge-negative' or 'discharge-positive', "
            "--current-sign)")


#: Bounds of a measured run's median battery voltage, as factors of the lowest and highest
#: open-circuit voltage of the vehicle's pack (over SOC 0 to 1). Below half the EMF a pack gives
#: less power the more current it passes (its maximum power point is at half its EMF), and a charge
#: raises a cell at most to about 1.2-1.5 times its OCV (4.2 V over 3.0-3.6 V NMC, 3.65 V over
#: 2.5-3.3 V LFP); the median of a run, mostly at moderate currents, is far inside both. A voltage
#: logged in mV (or kV) is 1000 times outside them.
MEASURED_VOLTAGE_FACTORS = (0.5, 1.5)


def check_run_fits_pack(run: MeasuredRun, vehicle: Vehicle) -> None:
    """Refuse a measured run whose voltage or current cannot be that of ``vehicle``'s pack.

    * The median measured battery voltage must lie within :data:`MEASURED_VOLTAGE_FACTORS` of the
      pack's open-circuit voltage range (a voltage logged in mV or kV, or a run of a car with
      another pack voltage, is outside).
    * The largest measured current (either sign) must not exceed the pack's short-circuit current,
      its highest EMF over its lowest internal resistance (at the reference temperature): no pack
      with that EMF and resistance passes more, its terminal voltage would be below 0. A current
      logged in mA is outside it for any run that draws more than about 25 A at some point (the
      presets' short-circuit currents are 3,400 to 29,000 A; their power-limited currents 3 to 30
      times less).

    Raises
    ------
    InvalidInputError
        One line naming the run (and its file), both voltages or currents, the allowed range and
        the likely cause.
    """
    if not isinstance(run, MeasuredRun):
        raise InvalidInputError(f"run must be a MeasuredRun, got {type(run).__name__}")
    if not isinstance(vehicle, Vehicle):
        raise InvalidInputError(f"vehicle must be a tractive Vehicle, got {type(vehicle).__name__}")
    b = vehicle.battery
    socs = np.concatenate([[0.0, 1.0], b.ocv_soc or (), b.resistance_soc or ()])
    emf = b.emf_at(socs)
    lo, hi = float(np.min(emf)), float(np.max(emf))
    who = f"measured run '{printable(run.name)}'" + (f" ({printable(run.source, 100)})" if run.source else "")
    pack = f"vehicle '{printable(vehicle.name)}'"
    volts = float(np.median(run.battery_voltage_v))
    low, high = MEASURED_VOLTAGE_FACTORS[0] * lo, MEASURED_VOLTAGE_FACTORS[1] * hi
    if not low <= volts <= high:
        cause = ("Logged in mV? (1000 times too large: divide battery_voltage_v by 1000)" if volts > high
                 else "Logged in kV? (1000 times too small: multiply battery_voltage_v by 1000)")
        raise InvalidInputError(
            f"{who}: median battery voltage {volts:.6g} V is far outside the pack voltage of {pack} (open-circuit "
            f"{lo:.4g} to {hi:.4g} V); allowed: {low:.4g} to {high:.4g} V ({MEASURED_VOLTAGE_FACTORS[0]:g} x the lowest "
            f"to {MEASURED_VOLTAGE_FACTORS[1]:g} x the highest open-circuit voltage: a pack under load stays above half "
            f"its EMF, one being charged below {MEASURED_VOLTAGE_FACTORS[1]:g} times it). {cause}. Or the run is of a "
            "car with another pack: use a vehicle whose [battery] matches it")
    short_circuit_a = hi / float(np.min(b.resistance_at(socs)))
    amps = np.abs(run.battery_current_a)
    i = int(np.argmax(amps))
    if amps[i] > short_circuit_a:
        raise InvalidInputError(
            f"{who}: battery current {run.battery_current_a[i]:.6g} A at t = {run.time_s[i]:g} s is above the "
            f"short-circuit current of the pack of {pack}, {short_circuit_a:.4g} A (its highest EMF {hi:.4g} V over "
            f"its lowest resistance: no pack with that EMF and resistance passes more); allowed: up to "
            f"{short_circuit_a:.4g} A either way. Logged in mA? (1000 times too large: divide battery_current_a by 1000)")


def _step_energy_j(power_w: np.ndarray, step_s: np.ndarray) -> np.ndarray:
    """Energy of each step from powers at the sample instants (trapezoids) [J]."""
    return 0.5 * (power_w[:-1] + power_w[1:]) * step_s


def _simulated_step_energy_j(vehicle: Vehicle, run: MeasuredRun, fitting: bool = True) -> np.ndarray:
    """Battery terminal energy of each step of ``vehicle`` driving the run's measured trace,
    integrated as the measured energy is (:func:`sample_power_w`, trapezoids) [J].

    A vehicle that cannot follow the trace is an :class:`InvalidInputError` naming the run, worded
    for the vehicle being fitted (``fitting``) or for a vehicle being checked.
    """
    from tractive.chain.simulate import simulate

    try:  # no on_limit advice: the messages below say what to do
        result = simulate(vehicle, run.cycle, on_limit="error", limit_advice="")
    except InfeasibleDemandError as exc:
        reason = str(exc)
        if fitting:
            raise InvalidInputError(
                f"measured run '{printable(run.name)}': the vehicle being fitted cannot follow the measured speed "
                f"({reason}). The base vehicle's motor and battery limits (and its grip, [performance]) must cover what "
                "the measured car did; raise them in the base vehicle file") from None
        raise InvalidInputError(
            f"measured run '{printable(run.name)}': vehicle '{printable(vehicle.name)}' cannot follow the measured "
            f"speed ({reason}); its motor and battery limits (or its grip) are below what the measured car did") from None
    h = np.diff(run.time_s)
    return _step_energy_j(sample_power_w(result.timeseries["battery_power_w"].to_numpy()[1:], h), h)


def _simulate_windows(vehicle: Vehicle, prep: _Prepared, fitting: bool = True) -> np.ndarray:
    return np.bincount(prep.window, weights=_simulated_step_energy_j(vehicle, prep.run, fitting),
                       minlength=prep.n_windows)


def standstill_power_w(runs: MeasuredRun | Iterable[MeasuredRun], *, max_speed_m_per_s: float = 0.05) -> tuple[float, float]:
    """Mean measured battery power while the vehicle stands still, and for how long [W, s].

    Steps whose both samples are at or below ``max_speed_m_per_s`` count; the power is the
    trapezoidal mean over them. With the drivetrain idle, this is the auxiliary load (it may come
    out slightly negative from a current sensor's offset). Returns ``(nan, 0.0)`` if the runs never
    stand still.
    """
    if isinstance(runs, MeasuredRun):
        runs = [runs]
    energy = seconds = 0.0
    for run in runs:
        if not isinstance(run, MeasuredRun):
            raise InvalidInputError(f"standstill_power_w needs MeasuredRun objects, got {type(run).__name__}")
        still = (run.speed_m_per_s[:-1] <= max_speed_m_per_s) & (run.speed_m_per_s[1:] <= max_speed_m_per_s)
        p = run.battery_power_w
        h = np.diff(run.time_s)
        energy += float(np.sum(_step_energy_j(p, h)[still]))
        seconds += float(np.sum(h[still]))
    return (energy / seconds if seconds > 0 else float("nan")), seconds


def sample_power_w(step_power_w, step_s) -> np.ndarray:
    """Power at the sample instants from the mean powers of the steps between them [W].

    The simulation gives the mean power of each step (``t[i]`` to ``t[i+1]``); a measured run
    gives values at the sample instants. The value at an inner sample is the linear
    interpolation between the neighbouring steps' means, placed at their mid-times,
    ``(h[i] P[i-1] + h[i-1] P[i]) / (h[i-1] + h[i])``; the end samples take the first and last
    step's mean. Simulated and measured energies are then both trapezoidal integrals of sample
    values, so they are compared like with like.
    """
    s = np.asarray(step_power_w, dtype=float)
    h = np.asarray(step_s, dtype=float)
    inner = (h[1:] * s[:-1] + h[:-1] * s[1:]) / (h[:-1] + h[1:])
    return np.concatenate((s[:1], inner, s[-1:]))


class _Problem:
    """Weighted window-energy residuals of all runs as a function of the parameter vector."""

    def __init__(self, base: Vehicle, keys: tuple[str, ...], preps: list[_Prepared]):
        self.base = base
        self.keys = keys
        self.preps = preps
        # each run has the same say whatever its length and power level: its window residuals are
        # divided by its RMS measured window energy and by the square root of its window count
        self.weights = [1.0 / (pr.scale_j * math.sqrt(pr.n_windows)) for pr in preps]
        self.measured = np.concatenate([pr.measured_j * w for pr, w in zip(preps, self.weights)])
        self.nfev = 0
        self._cache: dict[bytes, np.ndarray] = {}
        self.progress = None  # a tractive._progress.Progress counting the simulations, when asked for
        self.prior = None  # (indices, centres, absolute sigmas, noise scale): the prior's rows, when set

    def set_prior(self, indices, centres, sigmas, noise_scale: float) -> None:
        """Append to the residuals one row per prior, ``noise_scale (x_i - centre_i) / sigma_i``: with the
        residuals' own noise scale, the least-squares solution is the maximum a posteriori one."""
        self.prior = (np.asarray(indices, dtype=int), np.asarray(centres, dtype=float),
                      np.asarray(sigmas, dtype=float), float(noise_scale))
        self._cache.clear()

    def simulated(self, x) -> list[np.ndarray]:
        vehicle = _apply(self.base, self.keys, x)
        return [_simulate_windows(vehicle, pr) for pr in self.preps]

    def residuals(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        key = x.tobytes()
        if key not in self._cache:
            self.nfev += 1
            if self.progress is not None:
                self.progress.step()
            sims = self.simulated(x)
            r = np.concatenate([(s - pr.measured_j) * w for s, pr, w in zip(sims, self.preps, self.weights)])
            if self.prior is not None:
                idx, centre, sigma, noise = self.prior
                r = np.concatenate([r, noise * (x[idx] - centre) / sigma])
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = r
        return self._cache[key]

    def jacobian(self, x, scale, lower, upper, central: bool = False) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        r0 = self.residuals(x)
        jac = np.empty((r0.size, x.size))
        for j in range(x.size):
            h = _FD_STEP * scale[j]
            up_ok = x[j] + h <= upper[j]
            down_ok = x[j] - h >= lower[j]
            if central and up_ok and down_ok:
                xp, xm = x.copy(), x.copy()
                xp[j] += h
                xm[j] -= h
                jac[:, j] = (self.residuals(xp) - self.residuals(xm)) / (2.0 * h)
                continue
            step = h if up_ok else -h
            xs = x.copy()
            xs[j] += step
            jac[:, j] = (self.residuals(xs) - r0) / step
        return jac


# --------------------------------------------------------------------------------------------------
# Identifiability
# --------------------------------------------------------------------------------------------------


def _normalised_normal_matrix(jac: np.ndarray, scale: np.ndarray):
    js = jac * scale
    norms = np.linalg.norm(js, axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        jn = js / np.where(norms > 0, norms, 1.0)
    return norms, jn.T @ jn


def _condition(matrix: np.ndarray) -> float:
    eig = np.linalg.eigvalsh(matrix)
    return float(eig[-1] / eig[0]) if eig[0] > 0 else math.inf


def _check_identifiable(keys, jac, scale, signal_norm, when: str) -> float:
    """Raise if a parameter has no effect or a combination of them is undetermined; return the
    condition number of the normalised J^T J."""
    norms, normal = _normalised_normal_matrix(jac, scale)
    dead = [k for k, s in zip(keys, norms) if not s > _MIN_SENSITIVITY * signal_norm]
    if dead:
        reasons = "; ".join(f"{k} ({PARAMETERS[k].description}) has no effect on the battery energy of these runs"
                            f"{_why_no_effect(k)}: it needs {PARAMETERS[k].determined_by}" for k in dead)
        raise UndeterminedParametersError(
            f"the measured runs cannot determine {', '.join(dead)} ({when}): {reasons}. Add such a run, or leave "
            f"{'it' if len(dead) == 1 else 'them'} out of the fitted parameters (held at the base vehicle's value)",
            dead)
    if len(keys) == 1:
        return 1.0
    eig, vec = np.linalg.eigh(normal)
    cond = float(eig[-1] / eig[0]) if eig[0] > 0 else math.inf
    if cond > _MAX_CONDITION:
        # the parameters that make up every direction the data do not determine
        group_idx: set[int] = set()
        for lam, v in zip(eig, vec.T):
            if lam > eig[-1] / _MAX_CONDITION:
                break
            order = np.argsort(-np.abs(v))
            cover = np.cumsum(v[order] ** 2)
            group_idx.update(int(i) for i in order[: int(np.searchsorted(cover, _NULL_COVER)) + 1])
        group = [k for i, k in enumerate(keys) if i in group_idx]
        advice = _advice_for_group(group)
        raise InvalidInputError(
            f"the measured runs cannot tell apart {', '.join(group)} ({when}; condition number of the normalised "
            f"J^T J {cond:.3g} > {_MAX_CONDITION:.0e}): a change of one is offset by the others. {advice}")
    return cond


def _hardest_deceleration(run: MeasuredRun) -> float:
    """The largest step deceleration of a measured run [m/s^2] (0 when it never slows down)."""
    decel = -np.diff(run.speed_m_per_s) / np.diff(run.time_s)
    return float(max(decel.max(initial=0.0), 0.0))


def _why_no_effect(key: str) -> str:
    return {"body.mass_kg": " (no acceleration or deceleration in the runs)",
            "regen.max_fraction": " (no braking with the motor in the runs)",
            "regen.max_deceleration_m_per_s2": " (no braking as hard as the limit in the runs)",
            "regen.fade_speed_m_per_s": " (no braking at low speed in the runs)",
            "motor.efficiency_scale": " (the base motor's efficiency model does not use efficiency_scale)",
            "motor.copper_loss_w_per_n2_m2": " (the base motor is not a loss_model motor, or no torque in the runs)",
            "motor.constant_loss_w": " (the base motor is not a loss_model motor)"}.get(key, "")


def _advice_for_group(group: list[str]) -> str:
    road = {"road_load.a_n", "road_load.b_n_per_m_per_s", "road_load.c_n_per_m2_per_s2"}
    if "motor.efficiency_scale" in group and (road | {"body.mass_kg", "regen.max_fraction"}) & set(group):
        return ("Battery energy alone cannot separate the drivetrain efficiency from the road load and the "
                "regeneration share; fix one of them: leave motor.efficiency_scale out, or fix the road load "
                "(A, B, C from a coast-down) or regen.max_fraction")
    hints = "; ".join(f"{k} needs {PARAMETERS[k].determined_by}" for k in group)
    return f"Add runs that separate them ({hints}), or leave one of them out of the fitted parameters."


# --------------------------------------------------------------------------------------------------
# The fit
# --------------------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`: the fitted vehicle and the report (a JSON-ready mapping).

    ``report`` holds ``parameters`` (per key: ``value``, ``std_error`` (heteroscedasticity-robust),
    ``std_error_classical`` (``s^2 (J^T J)^-1``), ``base_value``, ``unit``, ``at_bound``; for the
    mass also ``inertial_mass_kg``), ``correlation`` (between the parameters not at a bound),
    ``condition_number`` (of the normalised ``J^T J``), ``runs`` (per run: ``rms_residual_w``,
    energies and ``energy_error_percent``, simulated minus measured), ``notes`` and the fit's
    settings. ``covariance`` and ``std_errors`` are the robust ones, in the order of ``keys``
    (NaN for a parameter at a bound).
    """

    vehicle: Vehicle
    report: dict
    base: Vehicle
    keys: tuple[str, ...]
    values: np.ndarray
    std_errors: np.ndarray
    covariance: np.ndarray


def calibrate(runs: MeasuredRun | Iterable[MeasuredRun], base: Vehicle, *, parameters=None,
              window_s: float = DEFAULT_WINDOW_S, name: str | None = None, progress: bool = False,
              hvac_first: bool = False, hvac_parameters=None, thermal: bool | None = None,
              priors=None) -> Calibration:
    """Fit ``parameters`` of ``base`` to measured runs by least squares on window energies.

    Parameters
    ----------
    runs
        One or more :class:`MeasuredRun` (:func:`read_measured_csv`).
    base
        The starting vehicle: everything not fitted (efficiency map, transmission, limits,
        battery) is taken from it. Its road load is converted to ``[road_load]`` form.
    parameters
        Keys (or aliases) of :data:`PARAMETERS` to fit; default :data:`DEFAULT_PARAMETERS`.
    window_s
        Length of the energy windows of the residual [s].
    name
        Name of the fitted vehicle (default: the base's name with " (calibrated)").
    progress
        Count the simulations of the fit on stderr (a bar on a terminal, else a line a second).
    hvac_first
        Fit the HVAC model to the runs' logged HVAC power first (the runs must log it and the base
        have an ``[hvac]`` table); its parameters are then held in the fit to battery energy.
        Default False: on the shared BMW i3 trips the battery-energy fit alone predicts other trips
        better (docs/real-roads.md).
    hvac_parameters
        The HVAC parameters of that first fit (default: those of :data:`DEFAULT_HVAC_PARAMETERS`
        that the logs determine).
    thermal
        Give the base the thermal tables it lacks (``[cabin]``, ``[hvac]``, ``[pack_thermal]``,
        ``[warm_up]``, with their documented defaults), so that the fitted vehicle models the
        weather: ``None`` (default) when the runs' mean ambient temperatures span at least
        :data:`THERMAL_SPAN_K`, ``True`` always, ``False`` never. The report's notes say which.

    priors
        ``{key: relative sigma}``: a Gaussian prior on a fitted parameter, centred on the base's value
        with that standard deviation as a fraction of it (e.g. ``{"road_load.c_n_per_m2_per_s2":
        0.05}`` where the base's C comes from the car's published drag coefficient and frontal
        area). The fit is then the maximum a posteriori one: a first fit without the priors gives
        the residuals' noise variance ``s^2``, and the second adds one row ``s (x - x_base) /
        (sigma x_base)`` per prior. The standard errors then include the prior. Default (``None``):
        :data:`DEFAULT_PRIORS` on the parameters fitted (C within 5 %); ``{}``: no prior.

    Notes
    -----
    Residual: for every run and every window of ``window_s`` seconds, simulated minus measured
    battery terminal energy; each run's residuals are divided by its RMS measured window energy and
    by the square root of its number of windows, so every run weighs the same. The measured speed
    trace is simulated with ``on_limit='error'``: it is what the car did, so a base vehicle that
    cannot follow it has limits that are wrong for this car.

    Uncertainty: from the Jacobian ``J`` of the weighted residuals at the solution (central
    differences). ``std_error`` is the heteroscedasticity-consistent (sandwich, HC1) standard error
    ``(J^T J)^-1 J^T diag(r^2) J (J^T J)^-1 * n / (n - p)``; ``std_error_classical`` is
    ``s^2 (J^T J)^-1`` with ``s^2 = |r|^2 / (n - p)``. Both take the windows' errors as independent;
    a misfit of the model that persists over many windows makes them too small. A parameter that
    ends at one of its bounds has no standard error and is left out of the covariance.

    Raises
    ------
    InvalidInputError
        No runs, too few windows, a parameter the runs cannot determine (naming it and what data
        would), a base vehicle that cannot follow a measured trace, or a reversed current sign.
    """
    runs = _run_list(runs, "calibration needs at least one measured run, got none")
    names = [r.name for r in runs]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise InvalidInputError(f"measured runs must have distinct names; repeated: {', '.join(dup)}")
    window_s = check_window(runs, window_s)
    keys = resolve_parameters(parameters)
    base_rl = road_load_form(base)
    for r in runs:
        check_run_fits_pack(r, base_rl)
    notes = []
    if thermal is None:
        thermal = _ambient_span_k(runs) >= THERMAL_SPAN_K
    elif not isinstance(thermal, bool):
        raise InvalidInputError(f"thermal must be True, False or None, got {thermal!r}")
    if thermal:
        base_rl, added = with_thermal_defaults(base_rl)
        if added:
            notes.append(f"the base had no [{'], ['.join(added)}] table(s): added with their documented defaults "
                         "(docs/thermal.md)")
    hvac_report = None
    if _wants_hvac_first(runs, base_rl, hvac_first):
        base_rl, hvac_report = fit_hvac(runs, base_rl, parameters=hvac_parameters, window_s=window_s)
        held = [k for k in keys if k in hvac_report["parameters"]]
        if held:
            if parameters is not None:
                raise InvalidInputError(f"{', '.join(held)} are fitted to the logged HVAC power first (hvac_first); "
                                        "leave them out of the parameters, or fit without hvac_first")
        keys = tuple(k for k in keys if k not in held)
    auto_thermal = ()
    if parameters is None:
        # the thermal defaults, less what the HVAC-first fit has fitted (held now, as documented)
        first = () if hvac_report is None else tuple(hvac_report["parameters"])
        auto_keys, auto_notes = _default_thermal_parameters(base_rl, runs)
        auto_thermal = tuple(k for k in auto_keys if k not in first)
        notes += auto_notes
        keys = keys + tuple(k for k in auto_thermal if k not in keys)

    prior_keys, prior_sigmas = _resolve_priors(priors, keys)
    for k in list(prior_keys):
        centre = PARAMETERS[k].value(base_rl)
        if not (math.isfinite(centre) and centre != 0.0):
            if priors is not None:
                raise InvalidInputError(f"prior on {k}: the base's value is {centre:g}; a prior relative to it needs "
                                        "a finite value other than 0")
            # a default prior has nothing to be relative to: the fit goes without it, and says so
            prior_sigmas.pop(prior_keys.index(k))
            prior_keys.remove(k)
            notes.append(f"no default prior on {k}: the base's value is {centre:g}")
    check_window_memory(runs, window_s, len(keys))
    preps = [_prepare(r, window_s) for r in runs]
    n_windows = sum(p.n_windows for p in preps)
    if n_windows <= len(keys):
        raise InvalidInputError(
            f"too little data: {n_windows} energy window(s) of {window_s:g} s in the runs for {len(keys)} parameters; "
            "give longer runs (or a shorter window)")
    problem = _Problem(base_rl, keys, preps)

    bounds = [_scale_and_bounds(base_rl, k) for k in keys]
    scale = np.array([b[0] for b in bounds])
    lower = np.array([b[1] for b in bounds])
    upper = np.array([b[2] for b in bounds])
    x0 = np.array([PARAMETERS[k].value(base_rl) for k in keys])
    if "regen.max_deceleration_m_per_s2" in keys and np.isinf(x0[keys.index("regen.max_deceleration_m_per_s2")]):
        # no limit in the base: start at half the hardest measured deceleration, where it acts
        x0[keys.index("regen.max_deceleration_m_per_s2")] = 0.5 * max(_hardest_deceleration(r) for r in runs)
    x0 = np.clip(x0, lower, upper)

    for pr, s in zip(preps, problem.simulated(x0)):
        check_current_sign_of_run(pr, s, "base vehicle")

    signal = float(np.linalg.norm(problem.measured))
    if auto_thermal:
        # the thermal defaults that these runs cannot determine are held (and said so)
        norms, _ = _normalised_normal_matrix(problem.jacobian(x0, scale, lower, upper), scale)
        dead = [k for k, n in zip(keys, norms) if k in auto_thermal and not n > _MIN_SENSITIVITY * signal]
        if dead:
            notes.append(f"held at the base's values (the runs do not determine them): {', '.join(dead)}")
            keep = [i for i, k in enumerate(keys) if k not in dead]
            keys = tuple(keys[i] for i in keep)
            scale, lower, upper, x0 = scale[keep], lower[keep], upper[keep], x0[keep]
            problem = _Problem(base_rl, keys, preps)
    _check_identifiable(keys, problem.jacobian(x0, scale, lower, upper), scale, signal, "at the base vehicle's values")

    from scipy.optimize import least_squares

    from tractive._progress import Progress

    with Progress(None, label="calibration", unit="simulation", enabled=progress) as bar:
        problem.progress = bar
        fit = least_squares(problem.residuals, x0, jac=lambda x: problem.jacobian(x, scale, lower, upper),
                            bounds=(lower, upper), x_scale=scale, method="trf", xtol=1e-10, ftol=1e-12, gtol=1e-10,
                            max_nfev=200)
        # a prior on a thermal parameter the runs cannot determine went with it (held, and said so)
        prior_sigmas = [sg for k, sg in zip(prior_keys, prior_sigmas) if k in keys]
        prior_keys = [k for k in prior_keys if k in keys]
        if prior_keys:
            # the maximum a posteriori fit: the priors' rows at the first fit's noise scale
            r1 = problem.residuals(fit.x)
            noise = math.sqrt(float(r1 @ r1) / max(r1.size - len(keys), 1))
            idx = [keys.index(k) for k in prior_keys]
            problem.set_prior(idx, x0[idx], np.asarray(prior_sigmas) * np.abs(x0[idx]), noise)
            notes.append("priors (maximum a posteriori fit): " + ", ".join(
                f"{k} within {100 * sg:g} % of the base's {x0[i]:.6g}" for k, sg, i in zip(prior_keys, prior_sigmas, idx)))
            fit = least_squares(problem.residuals, np.clip(fit.x, lower, upper),
                                jac=lambda x: problem.jacobian(x, scale, lower, upper), bounds=(lower, upper),
                                x_scale=scale, method="trf", xtol=1e-10, ftol=1e-12, gtol=1e-10, max_nfev=200)
        problem.progress = None
    x = fit.x
    at_lower = np.isclose(x, lower, rtol=0, atol=1e-6 * scale)
    at_upper = np.isclose(x, upper, rtol=0, atol=1e-6 * scale)
    x = np.where(at_lower, lower, np.where(at_upper, upper, x))  # a value at a bound is the bound
    at_bound = at_lower | at_upper
    jac = problem.jacobian(x, scale, lower, upper, central=True)
    free = ~at_bound
    free_keys = tuple(k for k, f in zip(keys, free) if f)
    # every fitted parameter, also one that ended at a bound: a direction the data do not determine
    # often runs into a bound, and the others then look well determined but are not
    cond = _check_identifiable(keys, jac, scale, signal, "at the fitted values")

    r = problem.residuals(x)
    dof = r.size - int(free.sum())
    s2 = float(r @ r) / dof
    cov = np.full((len(keys), len(keys)), np.nan)
    cov_classical = cov.copy()
    if free_keys:
        jf = jac[:, free]
        bread = np.linalg.inv(jf.T @ jf)
        # classical: s^2 (J^T J)^-1, which takes every weighted residual to have one variance
        cov_classical[np.ix_(free, free)] = s2 * bread
        # heteroscedasticity-consistent (sandwich, HC1): the noise of a window energy grows with
        # its power, so transient windows, which determine the mass and the regeneration share,
        # are noisier than the average; the sandwich uses each window's own residual
        meat = r.copy()
        if problem.prior is not None:  # a prior's row enters with its expected size (the noise scale), not its
            meat[-len(problem.prior[0]):] = problem.prior[3]  # realised one, as its own variance
        jr = jf * meat[:, None]
        cov[np.ix_(free, free)] = bread @ (jr.T @ jr) @ bread * (r.size / dof)
    se = np.sqrt(np.diag(cov))
    se_classical = np.sqrt(np.diag(cov_classical))
    fitted = _apply(base_rl, keys, x)
    fitted = _describe(fitted, base, keys, runs, name)

    report = _report(base_rl, fitted, keys, x, se, se_classical, cov, at_bound, cond, preps, problem, window_s, fit,
                     s2, dof)
    report["notes"] = notes + report["notes"]
    report["priors"] = {k: {"relative_sigma": sg, "centre": float(x0[keys.index(k)])}
                        for k, sg in zip(prior_keys, prior_sigmas)}
    if hvac_report is not None:
        report["hvac_fit"] = hvac_report
    return Calibration(vehicle=fitted, report=report, base=base_rl, keys=keys, values=x, std_errors=se,
                       covariance=cov)


def _describe(fitted: Vehicle, base: Vehicle, keys, runs, name) -> Vehicle:
    data = fitted.to_dict()
    data["name"] = name or f"{base.name} (calibrated)"
    runs_text = ", ".join(r.name for r in runs)
    note = (f"Calibrated by tractive from measured runs {runs_text}: fitted {', '.join(keys)}; every other value "
            f"from the base vehicle '{base.name}'.")
    data["description"] = f"{note} Base: {base.description}" if base.description else note
    sources = "; ".join(r.source for r in runs if r.source)
    data["source"] = f"calibrated to {sources or runs_text}" + (f"; base: {base.source}" if base.source else "")
    return vehicle_from_dict(data)


def _run_metrics(prep: _Prepared, simulated_j: np.ndarray) -> dict:
    run = prep.run
    diff = simulated_j - prep.measured_j
    measured, sim = float(prep.measured_j.sum()), float(simulated_j.sum())
    km = run.distance_m / 1e3
    return {
        "name": run.name,
        "source": run.source,
        "samples": int(run.time_s.size),
        "duration_s": run.duration_s,
        "distance_m": run.distance_m,
        "windows": prep.n_windows,
        "energy_measured_j": measured,
        "energy_simulated_j": sim,
        "energy_error_percent": 100.0 * (sim - measured) / abs(measured) if measured else None,
        "consumption_measured_wh_per_km": measured / 3600.0 / km if km > 0 else None,
        "consumption_simulated_wh_per_km": sim / 3600.0 / km if km > 0 else None,
        "rms_residual_w": float(np.sqrt(np.mean((diff / prep.window_s) ** 2))),
        "rms_measured_power_w": float(np.sqrt(np.mean((prep.measured_j / prep.window_s) ** 2))),
    }


def evaluate_run(vehicle: Vehicle, run: MeasuredRun, *, window_s: float = DEFAULT_WINDOW_S) -> dict:
    """How well ``vehicle`` predicts a measured run: energies, ``energy_error_percent``
    (simulated minus measured, in % of the measured net energy) and ``rms_residual_w`` (RMS over
    windows of the window-mean power difference)."""
    if not isinstance(run, MeasuredRun):
        raise InvalidInputError(f"run must be a MeasuredRun, got {type(run).__name__}")
    window_s = check_window([run], window_s)
    check_run_fits_pack(run, vehicle)
    check_window_memory([run], window_s, 0)
    prep = _prepare(run, window_s)
    simulated = _simulate_windows(vehicle, prep, fitting=False)
    check_current_sign_of_run(prep, simulated, "vehicle")
    return _run_metrics(prep, simulated)


def _report(base, fitted, keys, x, se, se_classical, cov, at_bound, cond, preps, problem, window_s, fit, s2,
            dof) -> dict:
    params = {}
    for i, k in enumerate(keys):
        spec = PARAMETERS[k]
        params[k] = {
            "value": float(x[i]),
            "std_error": None if at_bound[i] else float(se[i]),
            "std_error_classical": None if at_bound[i] else float(se_classical[i]),
            "base_value": spec.value(base) if math.isfinite(spec.value(base)) else None,  # None: not set
            "unit": spec.unit,
            "description": spec.description,
            "at_bound": bool(at_bound[i]),
        }
    if "body.mass_kg" in keys:
        i = keys.index("body.mass_kg")
        f = fitted.body.rotating_mass_factor
        params["body.mass_kg"]["inertial_mass_kg"] = fitted.body.inertial_mass_kg
        params["body.mass_kg"]["inertial_mass_std_error_kg"] = None if at_bound[i] else float(f * se[i])
    free = [k for k, b in zip(keys, at_bound) if not b]
    idx = [keys.index(k) for k in free]
    sd = np.sqrt(np.diag(cov)[idx]) if idx else np.array([])
    corr = {}
    for a, ia in zip(free, idx):
        corr[a] = {b: 1.0 if a == b else float(np.clip(cov[ia, ib] / (sd[free.index(a)] * sd[free.index(b)]), -1.0, 1.0))
                   for b, ib in zip(free, idx)}
    sims = problem.simulated(x)
    runs = [_run_metrics(pr, s) for pr, s in zip(preps, sims)]
    notes = [f"{k} is at its bound ({params[k]['value']:g} {PARAMETERS[k].unit}); no standard error"
             for k, b in zip(keys, at_bound) if b]
    for k in free:
        p = params[k]
        if p["std_error"] is not None and abs(p["std_error"]) > 0.5 * max(abs(p["value"]), 1e-300):
            notes.append(f"{k} is poorly determined: standard error {p['std_error']:.3g} against a value of "
                         f"{p['value']:.3g} {PARAMETERS[k].unit}")
    if fit.status == 0:
        notes.append(f"the optimizer stopped at its evaluation limit before converging: {fit.message}")
    for a in free:
        for b in free:
            if a < b and abs(corr[a][b]) > 0.95:
                notes.append(f"{a} and {b} are strongly correlated (r = {corr[a][b]:+.3f}): the data determine a "
                             "combination of them better than either")
    return {
        "base_vehicle": base.name,
        "fitted_vehicle": fitted.name,
        "parameters": params,
        "correlation": corr,
        "condition_number": cond,
        "runs": runs,
        "window_s": window_s,
        "residual_weighting": "per run: window energy / (RMS measured window energy * sqrt(windows))",
        "residual_variance": s2,
        "degrees_of_freedom": dof,
        "function_evaluations": problem.nfev,
        "optimizer_status": int(fit.status),
        "optimizer_message": str(fit.message),
        "notes": notes,
    }


# --------------------------------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------------------------------


def format_report(report: dict) -> str:
    """The report as a few aligned lines of text."""
    lines = [f"  calibrated {report['fitted_vehicle']!r} from base {report['base_vehicle']!r}", ""]
    if "hvac_fit" in report:  # the HVAC model, fitted first to the logged HVAC power
        hv = report["hvac_fit"]
        lines.append(f"  HVAC model fitted to the logged HVAC power first (condition number {hv['condition_number']:.3g}):")
        for k, p in hv["parameters"].items():
            se = "at bound" if p["std_error"] is None else f"{p['std_error']:.4g}"
            lines.append(f"  {k:<32} {p['value']:>12.5g} {se:>12} {p['base_value']:>12.5g}  {p['unit']}")
        for r in hv["runs"]:
            err = "n/a" if r["hvac_energy_error_percent"] is None else f"{r['hvac_energy_error_percent']:+.1f} %"
            lines.append(f"    {r['name']:<28} HVAC logged {r['hvac_energy_logged_j'] / 3.6e6:.3f} kWh, fitted "
                         f"{r['hvac_energy_fitted_j'] / 3.6e6:.3f} kWh ({err})")
        lines += [f"  note: {n}" for n in hv["notes"]]
        lines.append("")
    lines.append(f"  {'parameter':<32} {'value':>12} {'std. error':>12} {'base':>12}  unit")
    for k, p in report["parameters"].items():
        se = "at bound" if p["std_error"] is None else f"{p['std_error']:.4g}"
        base_text = "not set" if p["base_value"] is None else f"{p['base_value']:.5g}"
        lines.append(f"  {k:<32} {p['value']:>12.5g} {se:>12} {base_text:>12}  {p['unit']}")
        if "inertial_mass_kg" in p:
            se_i = p["inertial_mass_std_error_kg"]
            lines.append(f"  {'  (inertial mass)':<28} {p['inertial_mass_kg']:>12.5g} "
                         f"{'' if se_i is None else f'{se_i:.4g}':>12} {'':>12}  kg")
    lines.append(f"  condition number (normalised J^T J): {report['condition_number']:.3g}")
    lines += ["", f"  {'run':<28} {'measured kWh':>12} {'fitted kWh':>11} {'error %':>8} {'RMS W':>8}"]
    for r in report["runs"]:
        err = "n/a" if r["energy_error_percent"] is None else f"{r['energy_error_percent']:+.2f}"
        lines.append(f"  {r['name']:<28} {r['energy_measured_j'] / 3.6e6:>12.4f} {r['energy_simulated_j'] / 3.6e6:>11.4f} "
                     f"{err:>8} {r['rms_residual_w']:>8.0f}")
    lines += [f"  note: {n}" for n in report["notes"]]
    return "\n".join(lines)


#: Files that :func:`validate_measured_cli` writes into its output folder.
MEASURED_REPORT_FILES = ("measured_validation.csv", "measured_validation.json", "measured_validation.png")


def energy_traces(vehicle: Vehicle, run: MeasuredRun) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cumulative battery terminal energy of a measured run and of ``vehicle`` driving its trace [J].

    Returns ``(time_s, measured_j, simulated_j)``, both integrated alike (trapezoids of the values
    at the sample instants, see :func:`sample_power_w`).
    """
    def cumulative(e_step):
        return np.concatenate([[0.0], np.cumsum(e_step)])

    check_run_fits_pack(run, vehicle)
    measured = _step_energy_j(run.battery_power_w, np.diff(run.time_s))
    return run.time_s, cumulative(measured), cumulative(_simulated_step_energy_j(vehicle, run, fitting=False))


def validate_measured(vehicle: Vehicle, runs: MeasuredRun | Iterable[MeasuredRun], *,
                      window_s: float = DEFAULT_WINDOW_S) -> dict:
    """How well ``vehicle`` predicts measured runs it was not necessarily fitted to.

    Returns ``{"vehicle": name, "runs": [evaluate_run(...) per run], "statistics": {...}}`` with the
    mean and largest absolute energy error (simulated minus measured terminal energy, in % of the
    measured). A vehicle that cannot follow a measured trace is an :class:`InvalidInputError`.
    """
    runs = _run_list(runs, "give at least one measured run (--measured FILE.csv)")
    window_s = check_window(runs, window_s)  # against the shortest of them, before any run is simulated
    rows = [evaluate_run(vehicle, r, window_s=window_s) for r in runs]
    rated = [r for r in rows if r["energy_error_percent"] is not None]  # (a run with no net energy has none)
    worst = max(rated, key=lambda r: abs(r["energy_error_percent"]), default=None)
    errors = np.array([r["energy_error_percent"] for r in rated])
    stats = {"n_runs": len(rows),
             "mean_abs_energy_error_percent": float(np.mean(np.abs(errors))) if rated else None,
             "max_abs_energy_error_percent": float(np.max(np.abs(errors))) if rated else None,
             "max_abs_energy_error_at": worst["name"] if rated else None,
             "mean_energy_error_percent": float(np.mean(errors)) if rated else None}
    return {"vehicle": vehicle.name, "window_s": window_s, "runs": rows, "statistics": stats}


def format_measured(result: dict) -> str:
    lines = [f"  vehicle {result['vehicle']!r} against measured runs (energy error = simulated - measured)", "",
             f"  {'run':<24} {'km':>7} {'measured kWh':>12} {'simulated kWh':>13} {'error %':>8} "
             f"{'Wh/km meas':>10} {'Wh/km sim':>9} {'RMS W':>7}"]
    for r in result["runs"]:
        err = "-" if r["energy_error_percent"] is None else f"{r['energy_error_percent']:+.2f}"
        wm = "-" if r["consumption_measured_wh_per_km"] is None else f"{r['consumption_measured_wh_per_km']:.1f}"
        ws = "-" if r["consumption_simulated_wh_per_km"] is None else f"{r['consumption_simulated_wh_per_km']:.1f}"
        lines.append(f"  {printable(r['name'])[:24]:<24} {r['distance_m'] / 1e3:>7.2f} {r['energy_measured_j'] / 3.6e6:>12.4f} "
                     f"{r['energy_simulated_j'] / 3.6e6:>13.4f} {err:>8} {wm:>10} {ws:>9} {r['rms_residual_w']:>7.0f}")
    st = result["statistics"]
    if st["mean_abs_energy_error_percent"] is not None:
        lines += ["", f"  |energy error|: mean {st['mean_abs_energy_error_percent']:.2f} %, worst "
                      f"{st['max_abs_energy_error_percent']:.2f} % ({printable(st['max_abs_energy_error_at'])}), "
                      f"bias {st['mean_energy_error_percent']:+.2f} %, {st['n_runs']} run(s)"]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------------
# Thermal models: which to fit by default, and the HVAC model fitted first to logged HVAC power
# --------------------------------------------------------------------------------------------------


def _wants_hvac_first(runs: list[MeasuredRun], base: Vehicle, hvac_first) -> bool:
    logged = [r.hvac_power_w is not None for r in runs]
    if not isinstance(hvac_first, bool):
        raise InvalidInputError(f"hvac_first must be True or False, got {hvac_first!r}")
    if hvac_first and base.hvac is None:
        raise InvalidInputError("hvac_first fits the base vehicle's HVAC model: give a base with [cabin] and [hvac] tables")
    if hvac_first and not any(logged):
        raise InvalidInputError("hvac_first needs runs that log the HVAC's power (a hvac_power_w, or heating_power_w "
                                "and aircon_power_w, column)")
    return hvac_first


def _ambient_span_k(runs: list[MeasuredRun]) -> float:
    """The spread of the runs' mean ambient temperatures [K] (0 with fewer than two runs that have one)."""
    means = [float(np.mean(r.ambient_temperature_c)) for r in runs if r.ambient_temperature_c is not None]
    return max(means) - min(means) if len(means) >= 2 else 0.0


def _default_thermal_parameters(base: Vehicle, runs: list[MeasuredRun]) -> tuple[tuple[str, ...], list[str]]:
    """:data:`DEFAULT_THERMAL_PARAMETERS` whose table the base has, when the runs span ambient
    temperatures, and notes on those held.

    The cold road's coefficient acts only below its reference temperature: it is fitted by default
    only when a run's mean ambient is at least :data:`THERMAL_SPAN_K` below that reference. Runs
    that come no colder barely exercise it, and a fit then sets it from a few kelvin, which a
    prediction for winter multiplies (calibrated on the BMW i3's four summer trips, 1-3 K below the
    reference: 0.047 +- 0.087 1/K, and the winter trips predicted 6.8 % high on average; held, 5.6 %).
    """
    if _ambient_span_k(runs) < THERMAL_SPAN_K:
        return (), []
    keys = [k for k in DEFAULT_THERMAL_PARAMETERS if getattr(base, k.partition(".")[0]) is not None]
    notes = []
    cold_road = "warm_up.cold_road_coefficient_per_k"
    if cold_road in keys:
        coldest_c = min(float(np.mean(r.ambient_temperature_c)) for r in runs if r.ambient_temperature_c is not None)
        reference_c = base.warm_up.reference_temperature_k - ZERO_CELSIUS_K
        if coldest_c > reference_c - THERMAL_SPAN_K:
            keys.remove(cold_road)
            notes.append(f"held at the base's value: {cold_road} (it acts below {reference_c:g} degC; the coldest run's "
                         f"mean ambient, {coldest_c:.3g} degC, is not {THERMAL_SPAN_K:g} K below that)")
    return tuple(keys), notes


class _HVACProblem(_Problem):
    """Window residuals of the HVAC's electrical energy, simulated minus logged, all runs scaled alike."""

    def __init__(self, base: Vehicle, keys: tuple[str, ...], preps: list[_Prepared]):
        super().__init__(base, keys, preps)
        everything = np.concatenate([pr.measured_j for pr in preps])
        scale = float(np.sqrt(np.mean(everything ** 2)))
        if not scale > 0.0:
            raise InvalidInputError("the logged HVAC power is zero throughout the runs: nothing to fit the HVAC model to")
        self.weights = [1.0 / (scale * math.sqrt(everything.size)) for _ in preps]
        self.measured = np.concatenate([pr.measured_j * w for pr, w in zip(preps, self.weights)])

    def simulated(self, x) -> list[np.ndarray]:
        from tractive.chain.simulate import simulate

        vehicle = _apply(self.base, self.keys, x)
        out = []
        for pr in self.preps:
            run = simulate(vehicle, pr.run.cycle, on_limit="continue")
            h = np.diff(pr.run.time_s)
            e = _step_energy_j(sample_power_w(run.timeseries["hvac_power_w"].to_numpy()[1:], h), h)
            out.append(np.bincount(pr.window, weights=e, minlength=pr.n_windows))
        return out


def _prepare_hvac(run: MeasuredRun, window_s: float) -> _Prepared:
    t = run.time_s
    h = np.diff(t)
    idx = _window_index(t, window_s)
    n = int(idx[-1]) + 1
    measured = np.bincount(idx, weights=_step_energy_j(run.hvac_power_w, h), minlength=n)
    lengths = np.bincount(idx, weights=h, minlength=n)
    return _Prepared(run, idx, n, lengths, measured, 1.0)


def fit_hvac(runs, base: Vehicle, *, parameters=None, window_s: float = DEFAULT_WINDOW_S) -> tuple[Vehicle, dict]:
    """Fit the HVAC model of ``base`` to the logged HVAC power of the runs (window energies).

    ``parameters``: keys of :data:`PARAMETERS` of the cabin and HVAC (default: those of
    :data:`DEFAULT_HVAC_PARAMETERS` that the logs determine; named ones must be determined).
    Returns the vehicle with the fitted values and a report (values, standard errors, condition
    number, per run the logged and fitted HVAC energy).
    """
    runs = [r for r in _run_list(runs, "the HVAC fit needs at least one measured run") if r.hvac_power_w is not None]
    if not runs:
        raise InvalidInputError("no run logs the HVAC's power (hvac_power_w, or heating_power_w/aircon_power_w)")
    if base.cabin is None or base.hvac is None:
        raise InvalidInputError("the HVAC fit needs a base vehicle with [cabin] and [hvac] tables")
    window_s = check_window(runs, window_s)
    auto = parameters is None
    keys = DEFAULT_HVAC_PARAMETERS if auto else resolve_parameters(parameters)
    wrong = [k for k in keys if k.partition(".")[0] not in ("cabin", "hvac")]
    if wrong:
        raise InvalidInputError(f"the HVAC fit fits cabin and HVAC parameters only, not {', '.join(wrong)}")
    preps = [_prepare_hvac(r, window_s) for r in runs]
    bounds = [_scale_and_bounds(base, k) for k in keys]
    scale, lower, upper = (np.array([b[i] for b in bounds]) for i in range(3))
    x0 = np.clip(np.array([PARAMETERS[k].value(base) for k in keys]), lower, upper)
    problem = _HVACProblem(base, tuple(keys), preps)
    signal = float(np.linalg.norm(problem.measured))
    notes = []
    if auto:
        norms, _ = _normalised_normal_matrix(problem.jacobian(x0, scale, lower, upper), scale)
        dead = [k for k, n in zip(keys, norms) if not n > _MIN_SENSITIVITY * signal]
        if dead:
            notes.append(f"held at the base's values (the HVAC logs do not determine them): {', '.join(dead)}")
            keep = [i for i, k in enumerate(keys) if k not in dead]
            keys = tuple(keys[i] for i in keep)
            scale, lower, upper, x0 = scale[keep], lower[keep], upper[keep], x0[keep]
            problem = _HVACProblem(base, keys, preps)
    _check_identifiable(keys, problem.jacobian(x0, scale, lower, upper), scale, signal,
                        "in the HVAC fit, at the base vehicle's values")
    from scipy.optimize import least_squares

    fit = least_squares(problem.residuals, x0, jac=lambda x: problem.jacobian(x, scale, lower, upper),
                        bounds=(lower, upper), x_scale=scale, method="trf", xtol=1e-10, ftol=1e-12, gtol=1e-10,
                        max_nfev=100)
    x = fit.x
    at_bound = np.isclose(x, lower, rtol=0, atol=1e-6 * scale) | np.isclose(x, upper, rtol=0, atol=1e-6 * scale)
    jac = problem.jacobian(x, scale, lower, upper)
    cond = _check_identifiable(keys, jac, scale, signal, "in the HVAC fit, at the fitted values")
    r = problem.residuals(x)
    free = ~at_bound
    se = np.full(len(keys), np.nan)
    if free.any() and r.size > free.sum():
        jf = jac[:, free]
        se[free] = np.sqrt(np.diag(float(r @ r) / (r.size - free.sum()) * np.linalg.inv(jf.T @ jf)))
    fitted = _apply(base, keys, x)
    sims = problem.simulated(x)
    run_rows = []
    for pr, sim in zip(preps, sims):
        logged, model = float(pr.measured_j.sum()), float(sim.sum())
        run_rows.append({"name": pr.run.name, "hvac_energy_logged_j": logged, "hvac_energy_fitted_j": model,
                         "hvac_energy_error_percent": 100.0 * (model - logged) / logged if logged > 0 else None})
    params = {k: {"value": float(v), "std_error": None if b or not np.isfinite(e) else float(e),
                  "base_value": PARAMETERS[k].value(base), "unit": PARAMETERS[k].unit, "at_bound": bool(b)}
              for k, v, e, b in zip(keys, x, se, at_bound)}
    return fitted, {"parameters": params, "condition_number": cond, "runs": run_rows, "notes": notes,
                    "optimizer_status": int(fit.status)}
