"""Vehicle definition: validated parameter objects, loaded from and written to TOML.

A vehicle file has a few top-level strings and one table per component, in the order energy
flows (see ``docs/vehicle-file.md`` for every key)::

    name = "Example hatchback"
    [body]          mass, drag, frontal area, rolling resistance, wheels
    [road_load]     optional: coast-down coefficients A, B, C instead of drag and rolling
    [transmission]  gear ratio and efficiency, or a gearbox: ratios, efficiencies, shift rule
    [motor]         type and limits; efficiency (constant, map by power fraction, map by speed
                    and torque) or the paper's PMDC motor constants
    [regen]         regenerative-braking strategy
    [battery]       pack capacity, EMF or OCV(SOC), resistance or R(SOC), SOC window, limits
                    (or cells in series and parallel with cell tables)
    [auxiliary]     constant auxiliary load
    [ambient]       air density (or temperature and pressure), wind, gravity
    [controller]    optional: PI gains of the converter (the paper's time-domain run)

Every value is checked when the object is made: a bad value raises
:class:`~tractive.errors.InvalidInputError` naming the key, the value, the unit and the allowed
range; an unknown key is refused with the nearest valid key suggested. Variants are made by
:meth:`Vehicle.replace` (``vehicle.replace(**{"body.mass_kg": 1800.0})``), never by mutation.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, ClassVar

import numpy as np

from tractive.errors import InvalidInputError
from tractive.physics.roadload import coastdown_to_road_load, inertial_mass_kg, road_load_force_n
from tractive._checks import (Validated, check_table, describe_value, from_mapping, integer, keyword_hints, printable,
                              quantity, suggest, table)

__all__ = [
    "Body",
    "CoastDown",
    "Transmission",
    "SHIFT_RULES",
    "check_gearbox",
    "Motor",
    "RegenBraking",
    "BatteryPack",
    "PIController",
    "Auxiliary",
    "Ambient",
    "Cabin",
    "HVAC",
    "PackThermal",
    "WarmUp",
    "THERMAL_SECTIONS",
    "check_thermal_sections",
    "with_thermal_defaults",
    "run_ambient_temperature_k",
    "Vehicle",
    "MOTOR_TYPES",
    "SECTIONS",
    "OPTIONAL_SECTIONS",
    "TOP_LEVEL_KEYS",
    "check_efficiency_scale",
    "MIN_CHARGER_EFFICIENCY",
    "CHARGER_EFFICIENCY_REASON",
    "MIN_PART_EFFICIENCY",
    "PART_EFFICIENCY_REASON",
    "check_soc_in_window",
    "check_heat_pump_min_ambient",
    "limit_or_default",
    "air_density_kg_per_m3",
    "road_load_form",
    "SPECIFIC_GAS_CONSTANT_AIR_J_PER_KG_K",
    "read_vehicle_toml",
    "vehicle_from_dict",
    "pack_from_cells",
    "dumps_toml",
]

#: Specific gas constant of dry air [J/(kg K)].
SPECIFIC_GAS_CONSTANT_AIR_J_PER_KG_K = 287.05
#: Air density when a vehicle file gives neither a density nor temperature and pressure [kg/m^3].
DEFAULT_AIR_DENSITY_KG_PER_M3 = 1.225
#: Standard sea-level pressure and temperature (ISA), at which dry air has the default density [Pa, K].
STANDARD_PRESSURE_PA = 101325.0
STANDARD_TEMPERATURE_K = 288.15
#: Lowest charger efficiency allowed (exclusive): a charger that delivers less than half the power it
#: draws turns more into heat than into charge; on-board chargers and DC stations convert about
#: 85-97 %. A value such as 1e-9 (or a percentage read as a fraction of one) is a mistake.
MIN_CHARGER_EFFICIENCY = 0.5
#: Why, as said in the message of a charger efficiency outside (0.5, 1].
CHARGER_EFFICIENCY_REASON = ("a charger delivering less than half the power it draws would turn more into heat than "
                             "into charge; chargers convert about 85-97 %")
#: Lowest efficiency of a part that passes power on, the reduction gear, the motor's converter
#: (inverter) and the PTC heater: the same bound as the chargers'. Each turns well over nine tenths
#: of its input into its output (gears 95-99 %, inverters 90-99.5 %, a resistive heater's heat about
#: all of its power); a value such as 1e-9, or a percentage read wrongly, is a mistake. (A motor's own
#: efficiency map may hold low values at the edges of its range, and is not bounded so; a constant motor efficiency
#: stands for the drive over a cycle and is.)
MIN_PART_EFFICIENCY = 0.5
#: Why, as said in the message of such an efficiency outside (0.5, 1].
PART_EFFICIENCY_REASON = ("a gear, inverter or resistive heater that turned more than half of its input into heat "
                          "would be no part of a car; gears convert 95-99 %, inverters 90-99.5 %, a PTC heater "
                          "about all of its power into heat")
#: Why a constant motor efficiency is bounded as the parts are: it stands for the drive over a whole cycle.
CONSTANT_MOTOR_EFFICIENCY_REASON = ("a constant efficiency stands for the motor over a whole drive cycle, where the "
                                    "drive units of cars average 80-95 %; one of 0.5 or less is a mistake (a percentage "
                                    "read as a fraction?) or a motor map's edge, which a power_fraction_map or "
                                    "speed_torque_map motor holds")


# -- the rules between fields, written once: the objects below apply them to their values, the
# -- batch engine (tractive.chain.pack) to arrays of variants. ``where`` names the variant.

def _first(mask) -> int | None:
    mask = np.atleast_1d(mask)
    return int(np.argmax(mask)) if mask.any() else None


def _variant(where: str, i: int, n: int) -> str:
    return f" ({where} {i})" if n > 1 or where != "variant" else ""


def check_efficiency_scale(efficiency_scale, peak_efficiency, *, where: str = "variant") -> None:
    """The scaled peak efficiency of an efficiency-model motor must stay at or below 1."""
    if peak_efficiency is None:
        return
    scale = np.atleast_1d(np.asarray(efficiency_scale, dtype=float))
    i = _first(scale * peak_efficiency > 1.0 + 1e-12)
    if i is not None:
        raise InvalidInputError(f"motor.efficiency_scale = {scale[i]:g}{_variant(where, i, scale.size)} lifts the peak "
                                f"efficiency {peak_efficiency:g} above 1; allowed: <= {1.0 / peak_efficiency:.6g}")


def check_soc_in_window(soc, soc_min, soc_max, *, key: str = "battery.initial_soc", where: str = "variant") -> None:
    """A start SOC must lie in the usable window ``soc_min`` to ``soc_max``."""
    s = np.atleast_1d(np.asarray(soc, dtype=float))
    i = _first((s < soc_min) | (s > soc_max))
    if i is not None:
        raise InvalidInputError(f"{key} = {s[i]:g}{_variant(where, i, s.size)} is outside the SOC window "
                                f"{soc_min:g} to {soc_max:g}")


def check_heat_pump_min_ambient(heat_pump, min_ambient_k, set_point_k, deadband_k, number=lambda i: i) -> None:
    """A heat pump's lowest working ambient must be below the temperature it heats the cabin to, the
    dead band's low edge ``set_point_k - deadband_k`` (it heats only at ambients below that edge: at
    or above it the heat pump would never work). ``heat_pump`` true (or 1) where the heater is a
    heat pump; ``number(i)`` names value ``i`` as a variant of a batch (``None``: a single vehicle)."""
    hp, low_ambient, set_point, band = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, dtype=float)) for a in (
        heat_pump, min_ambient_k, set_point_k, deadband_k)))
    edge = set_point - band
    i = _first((hp != 0.0) & ~(low_ambient < edge))
    if i is not None:
        n = number(i)
        where = "" if n is None else f" (variant {n})"
        raise InvalidInputError(f"hvac.heat_pump_min_ambient_k = {low_ambient[i]:g} K{where} must be below "
                                f"hvac.set_point_k - hvac.deadband_k = {edge[i]:g} K, the temperature the heat pump heats "
                                "the cabin to (at or above it the heat pump would never heat)")


def limit_or_default(limit, default):
    """An optional limit (None or NaN: not given) in effect: the limit, else the default."""
    if limit is None:
        return default
    if isinstance(limit, float):
        return default if limit != limit else limit  # NaN: not given
    return np.where(np.isnan(limit), default, limit)


def road_load_form(mass_kg, gravity_m_per_s2, air_density, a_n, b_n_per_m_per_s, c_n_per_m2_per_s2,
                   rolling_resistance_coefficient, rolling_resistance_speed_coefficient_s_per_m, drag_coefficient,
                   frontal_area_m2):
    """``(Cr0, Cr1, drag area)``, the road load in the form the chain uses: the coast-down mapping
    (``A = Cr0 m g``, ``B = Cr1 m g``, ``C = rho Cd A / 2``) where coefficients are given (``a_n``
    not None or NaN), else the body's own coefficients. Scalars or arrays of variants."""
    if np.ndim(a_n) == 0 and (a_n is None or np.isnan(a_n)):
        return rolling_resistance_coefficient, rolling_resistance_speed_coefficient_s_per_m, drag_coefficient * frontal_area_m2
    coast = coastdown_to_road_load(a_n, b_n_per_m_per_s, c_n_per_m2_per_s2, mass_kg, gravity_m_per_s2, air_density)
    if np.ndim(a_n) == 0:
        return coast
    body = (rolling_resistance_coefficient, rolling_resistance_speed_coefficient_s_per_m, drag_coefficient * frontal_area_m2)
    return tuple(np.where(np.isnan(a_n), b, c) for b, c in zip(body, coast))


def air_density_kg_per_m3(density_kg_per_m3=None, temperature_k=None, pressure_pa=None):
    """Air density in effect: as given, else from temperature and pressure (ideal gas; the standard
    pressure 101325 Pa when only the temperature is given), else 1.225."""
    if density_kg_per_m3 is not None:
        return density_kg_per_m3
    if temperature_k is not None:
        pressure = STANDARD_PRESSURE_PA if pressure_pa is None else pressure_pa
        return pressure / (SPECIFIC_GAS_CONSTANT_AIR_J_PER_KG_K * temperature_k)
    return DEFAULT_AIR_DENSITY_KG_PER_M3


def run_ambient_temperature_k(temperature_k=None):
    """Ambient temperature of a run over a cycle without one [K]: the vehicle file's
    ``ambient.temperature_k``, else 288.15 K (15 degC, the temperature of the default density)."""
    return STANDARD_TEMPERATURE_K if temperature_k is None else temperature_k


@dataclass(frozen=True)
class Body(Validated):
    """Mass, aerodynamics, rolling resistance and wheels."""

    section: ClassVar[str] = "body"
    mass_kg: float = quantity("kg", gt=0.0, le=1e5, description="Vehicle test mass (with driver and load)")
    wheel_radius_m: float = quantity("m", ge=0.05, le=2.0, description="Rolling radius of the driven wheels")
    drag_coefficient: float | None = quantity("", ge=0.0, le=3.0, default=None,
                                              description="Aerodynamic drag coefficient Cd (eq. 1)")
    frontal_area_m2: float | None = quantity("m^2", gt=0.0, le=50.0, default=None,
                                             description="Frontal area A (eq. 1)")
    rolling_resistance_coefficient: float | None = quantity("", ge=0.0, le=0.5, default=None,
                                                            description="Rolling-resistance coefficient Cr0 (eq. 2)")
    rolling_resistance_speed_coefficient_s_per_m: float = quantity(
        "s/m", ge=-0.01, le=0.01, default=0.0,
        description="Speed-dependent part Cr1 of the rolling coefficient: Cr = Cr0 + Cr1 * speed")
    rotating_mass_factor: float = quantity("", ge=1.0, le=2.0, default=1.0,
                                           description="Factor on m a for rotating inertia (1: none beyond the wheels)")
    wheel_inertia_kg_m2: float = quantity("kg m^2", ge=0.0, le=100.0, default=0.0,
                                          description="Rotational inertia of one wheel (adds J / r^2 per wheel)")
    wheel_count: int = integer(ge=1, le=32, default=4, description="Number of wheels carrying wheel_inertia_kg_m2")
    extra_force_n: float = quantity("N", ge=-1e6, le=1e6, default=0.0, description="Extra external force F_a (towing, trailer), eq. 6")

    @property
    def inertial_mass_kg(self) -> float:
        """Mass that resists acceleration: ``f m + n J / r^2`` [kg]."""
        return inertial_mass_kg(self.mass_kg, self.rotating_mass_factor, self.wheel_inertia_kg_m2, self.wheel_count,
                                self.wheel_radius_m)


@dataclass(frozen=True)
class CoastDown(Validated):
    """Road-load coefficients of a coast-down test, ``F = A + B v + C v^2`` (SI units)."""

    section: ClassVar[str] = "road_load"
    a_n: float = quantity("N", ge=0.0, le=1e5, description="Constant term A")
    b_n_per_m_per_s: float = quantity("N/(m/s)", ge=-1e3, le=1e3, description="Linear term B (may be slightly negative)")
    c_n_per_m2_per_s2: float = quantity("N/(m/s)^2", ge=0.0, le=1e2, description="Quadratic term C")


SHIFT_RULES = ("best_efficiency", "speed_thresholds")


@dataclass(frozen=True)
class Transmission(Validated):
    """Reduction between motor and wheels: one fixed ratio, or a gearbox of N gears with a shift rule.

    One gear: ``gear_ratio`` and ``efficiency``. A gearbox: ``gear_ratios`` (first gear the highest
    ratio, strictly decreasing) and ``gear_efficiencies``, one per gear, and a ``shift_rule``:
    ``best_efficiency`` (default: in every step the gear with the least battery power among those
    within the motor's limits) or ``speed_thresholds`` (shift up from gear k to k + 1 when the speed
    exceeds ``upshift_speeds_m_per_s[k]``, down when it falls below ``downshift_speeds_m_per_s[k]``;
    each downshift speed below its upshift speed, so the gear is held in the band between them).
    """

    section: ClassVar[str] = "transmission"
    gear_ratio: float | None = quantity("", gt=0.0, le=100.0, default=None,
                                        description="Motor speed / wheel speed (one gear; or gear_ratios)")
    efficiency: float | None = quantity("", gt=MIN_PART_EFFICIENCY, le=1.0, default=None, reason=PART_EFFICIENCY_REASON,
                                        description="Efficiency in both directions of power flow (one gear)")
    gear_ratios: tuple | None = table("", gt=0.0, le=100.0, min_size=1, default=None,
                                      description="Ratio of each gear of a gearbox, first gear first, strictly decreasing")
    gear_efficiencies: tuple | None = table("", gt=MIN_PART_EFFICIENCY, le=1.0, min_size=1, default=None,
                                            description="Efficiency of each gear, both directions (one per gear_ratios)")
    shift_rule: str | None = dataclasses.field(default=None, metadata={
        "choices": SHIFT_RULES, "description": "Shift rule of a gearbox: " + ", ".join(SHIFT_RULES)
                                               + " (default best_efficiency)"})
    upshift_speeds_m_per_s: tuple | None = table(
        "m/s", gt=0.0, min_size=1, increasing=True, default=None,
        description="speed_thresholds: shift from gear k to k + 1 above the k-th speed (one fewer than gears)")
    downshift_speeds_m_per_s: tuple | None = table(
        "m/s", ge=0.0, min_size=1, increasing=True, default=None,
        description="speed_thresholds: shift from gear k + 1 to k below the k-th speed, each below its upshift speed")

    def __post_init__(self) -> None:
        if self.shift_rule is not None and self.shift_rule not in SHIFT_RULES:
            hint = suggest(self.shift_rule, SHIFT_RULES) if isinstance(self.shift_rule, str) else ""
            raise InvalidInputError(f"transmission.shift_rule = {describe_value(self.shift_rule)} is not known{hint}; "
                                    f"allowed: {', '.join(SHIFT_RULES)}")
        super().__post_init__()
        check_gearbox(self.gear_ratio, self.efficiency, self.gear_ratios, self.gear_efficiencies, self.shift_rule,
                      self.upshift_speeds_m_per_s, self.downshift_speeds_m_per_s)

    @property
    def ratios(self) -> tuple:
        """Ratio of every gear, first gear first (one for a fixed reduction)."""
        return (self.gear_ratio,) if self.gear_ratios is None else self.gear_ratios

    @property
    def efficiencies(self) -> tuple:
        """Efficiency of every gear, in the order of :attr:`ratios`."""
        return (self.efficiency,) if self.gear_efficiencies is None else self.gear_efficiencies

    @property
    def gear_count(self) -> int:
        """Number of gears (1 for a fixed reduction)."""
        return len(self.ratios)

    @property
    def rule(self) -> str:
        """The shift rule in effect."""
        return self.shift_rule or SHIFT_RULES[0]


def check_gearbox(gear_ratio, efficiency, gear_ratios, gear_efficiencies, shift_rule, upshift, downshift) -> None:
    """The rules between the keys of ``[transmission]`` (one gear or a gearbox, lengths, order, bands)."""
    one = (gear_ratio is not None, efficiency is not None)
    box = (gear_ratios is not None, gear_efficiencies is not None)
    if any(one) and any(box):
        raise InvalidInputError("give either transmission.gear_ratio and efficiency (one gear) or "
                                "transmission.gear_ratios and gear_efficiencies (a gearbox), not both")
    if not all(one) and not all(box):
        if any(one):
            need = "transmission.efficiency" if one[0] else "transmission.gear_ratio"
        elif any(box):
            need = "transmission.gear_efficiencies" if box[0] else "transmission.gear_ratios"
        else:
            need = "transmission.gear_ratio and efficiency (or gear_ratios and gear_efficiencies)"
        raise InvalidInputError(f"{need} is required in [transmission]")
    n = 1 if all(one) else len(gear_ratios)
    if all(box):
        if len(gear_efficiencies) != n:
            raise InvalidInputError(f"transmission.gear_ratios has {n} values but transmission.gear_efficiencies has "
                                    f"{len(gear_efficiencies)}; give one efficiency per gear")
        for k in range(1, n):
            if not gear_ratios[k] < gear_ratios[k - 1]:
                raise InvalidInputError(f"transmission.gear_ratios must be strictly decreasing (first gear the highest "
                                        f"ratio); it is not at index {k} ({gear_ratios[k - 1]:g} then {gear_ratios[k]:g})")
    thresholds = (upshift is not None, downshift is not None)
    if (shift_rule or SHIFT_RULES[0]) != "speed_thresholds":
        if any(thresholds):
            raise InvalidInputError("transmission.upshift_speeds_m_per_s and downshift_speeds_m_per_s go with "
                                    "shift_rule = 'speed_thresholds'; give that rule or leave them out")
        return
    if n == 1:
        if any(thresholds):
            raise InvalidInputError("transmission: a single gear has no shift speeds; leave out "
                                    "upshift_speeds_m_per_s and downshift_speeds_m_per_s")
        return
    if not all(thresholds):
        raise InvalidInputError(f"shift_rule = 'speed_thresholds' needs transmission.upshift_speeds_m_per_s and "
                                f"downshift_speeds_m_per_s, {n - 1} each for {n} gears")
    for key, speeds in (("upshift_speeds_m_per_s", upshift), ("downshift_speeds_m_per_s", downshift)):
        if len(speeds) != n - 1:
            raise InvalidInputError(f"transmission.{key} has {len(speeds)} value(s); {n} gears need {n - 1} "
                                    "(one per shift between neighbouring gears)")
    for k in range(n - 1):
        if not downshift[k] < upshift[k]:
            raise InvalidInputError(
                f"transmission.downshift_speeds_m_per_s[{k}] = {downshift[k]:g} m/s is not below "
                f"upshift_speeds_m_per_s[{k}] = {upshift[k]:g} m/s: the hysteresis band between gears {k + 1} and "
                f"{k + 2} must have the downshift speed below the upshift speed")


MOTOR_TYPES = ("constant_efficiency", "power_fraction_map", "speed_torque_map", "pmdc", "loss_model")

_MOTOR_REQUIRED = {
    "constant_efficiency": ("efficiency",),
    "power_fraction_map": ("power_fraction", "efficiency_by_power_fraction"),
    "speed_torque_map": ("map_speed_rad_per_s", "map_torque_n_m", "map_efficiency"),
    "pmdc": ("motor_constant_v_s_per_rad", "armature_resistance_ohm"),
    "loss_model": ("copper_loss_w_per_n2_m2",),
}


@dataclass(frozen=True)
class Motor(Validated):
    """Traction motor with its limits and its efficiency model.

    ``type`` selects the efficiency model: ``constant_efficiency``; ``power_fraction_map``
    (efficiency against |shaft power| / peak power, as FASTSim's BEV motors);
    ``speed_torque_map`` (efficiency on a grid of speed and |torque|, bilinear); or ``pmdc``
    (the paper's permanent-magnet DC motor, eqs. 9-11: loss ``Ra (T / Km)^2``); or
    ``loss_model``, a physical loss model of motor and inverter, load- and speed-dependent
    (Larminie and Lowry, *Electric Vehicle Technology Explained*, sec. 7.3):
    ``P_loss = k_c T^2 + k_i omega + k_w omega^3 + C`` (copper, iron, windage, constant; ``C``
    while the motor turns), the same loss in motoring and regeneration. For the efficiency models
    the same efficiency applies in motoring (electrical = shaft / efficiency) and regeneration
    (electrical = shaft * efficiency). ``efficiency_scale`` multiplies the efficiency (a
    calibration handle; not used by the physical pmdc and loss_model types); the scaled
    efficiency must stay at or below 1.
    """

    section: ClassVar[str] = "motor"
    type: str = dataclasses.field(metadata={"choices": MOTOR_TYPES,
                                  "description": "Efficiency model: " + ", ".join(MOTOR_TYPES)})
    max_power_w: float = quantity("W", gt=0.0, le=5e6, description="Peak shaft power, motoring")
    max_torque_n_m: float = quantity("N m", gt=0.0, le=2e4, description="Peak shaft torque, motoring")
    max_speed_rad_per_s: float = quantity("rad/s", gt=0.0, le=1e4, description="Top motor speed")
    max_regen_power_w: float | None = quantity("W", gt=0.0, le=5e6, default=None,
                                               description="Peak shaft power in regeneration (default: max_power_w)")
    max_regen_torque_n_m: float | None = quantity("N m", gt=0.0, le=2e4, default=None,
                                                  description="Peak shaft torque in regeneration (default: max_torque_n_m)")
    efficiency: float | None = quantity("", gt=MIN_PART_EFFICIENCY, le=1.0, default=None, reason=CONSTANT_MOTOR_EFFICIENCY_REASON,
                                        description="Constant efficiency (type constant_efficiency)")
    power_fraction: tuple | None = table("", ge=0.0, le=1.0, min_size=2, increasing=True, default=None,
                                         description="Breakpoints of |shaft power| / max_power_w (type power_fraction_map)")
    efficiency_by_power_fraction: tuple | None = table("", gt=0.0, le=1.0, min_size=2, default=None,
                                                       description="Efficiency at each power_fraction breakpoint")
    map_speed_rad_per_s: tuple | None = table("rad/s", ge=0.0, le=1e4, min_size=2, increasing=True, default=None,
                                              description="Speed axis of the efficiency map (type speed_torque_map)")
    map_torque_n_m: tuple | None = table("N m", ge=0.0, le=2e4, min_size=2, increasing=True, default=None,
                                         description="|Torque| axis of the efficiency map")
    map_efficiency: tuple | None = table("", gt=0.0, le=1.0, ndim=2, default=None,
                                         description="Efficiency map, one row per speed, one column per torque")
    motor_constant_v_s_per_rad: float | None = quantity("V s/rad", gt=0.0, le=100.0, default=None,
                                                        description="PMDC motor constant Km (type pmdc), eqs. 9-10")
    armature_resistance_ohm: float | None = quantity("ohm", ge=0.0, le=100.0, default=None,
                                                     description="PMDC armature resistance Ra (type pmdc), eq. 11")
    armature_inductance_h: float | None = quantity(
        "H", ge=0.0, le=10.0, default=None,
        description="PMDC armature inductance L_H (type pmdc; default 0), eq. 11: used by the paper's time-domain "
                    "run; the drive-cycle chain takes each step at steady state, where it stores no energy")
    copper_loss_w_per_n2_m2: float | None = quantity("W/(N m)^2", ge=0.0, le=1e3, default=None,
                                                     description="Copper loss k_c T^2 (type loss_model)")
    iron_loss_w_per_rad_per_s: float | None = quantity("W/(rad/s)", ge=0.0, le=1e3, default=None,
                                                       description="Iron loss k_i omega (type loss_model; default 0)")
    windage_loss_w_per_rad3_per_s3: float | None = quantity("W/(rad/s)^3", ge=0.0, le=1.0, default=None,
                                                            description="Windage loss k_w omega^3 (type loss_model; default 0)")
    constant_loss_w: float | None = quantity("W", ge=0.0, le=1e5, default=None,
                                             description="Constant loss C while the motor turns (type loss_model; default 0)")
    efficiency_scale: float = quantity("", gt=0.0, le=2.0, default=1.0, description="Multiplier on the efficiency (calibration)")
    converter_efficiency: float = quantity("", gt=MIN_PART_EFFICIENCY, le=1.0, default=1.0, reason=PART_EFFICIENCY_REASON,
                                           description="Efficiency of the converter/inverter between battery and motor")

    def __post_init__(self) -> None:
        if self.type not in MOTOR_TYPES:
            hint = suggest(self.type, MOTOR_TYPES) if isinstance(self.type, str) else ""
            raise InvalidInputError(f"motor.type = {describe_value(self.type)} is not known{hint}; "
                                    f"allowed: {', '.join(MOTOR_TYPES)}")
        super().__post_init__()
        for key in _MOTOR_REQUIRED[self.type]:
            if getattr(self, key) is None:
                raise InvalidInputError(f"motor.{key} is required for motor.type = {self.type!r}")
        if self.type == "power_fraction_map" and len(self.power_fraction) != len(self.efficiency_by_power_fraction):
            raise InvalidInputError(
                f"motor.power_fraction has {len(self.power_fraction)} values but motor.efficiency_by_power_fraction "
                f"has {len(self.efficiency_by_power_fraction)}; they must pair up")
        if self.type == "speed_torque_map":
            shape = (len(self.map_speed_rad_per_s), len(self.map_torque_n_m))
            got = (len(self.map_efficiency), len(self.map_efficiency[0]))
            if got != shape:
                raise InvalidInputError(f"motor.map_efficiency must have {shape[0]} rows (speeds) of {shape[1]} values "
                                        f"(torques), got {got[0]} x {got[1]}")
        check_efficiency_scale(self.efficiency_scale, self.peak_efficiency)

    @property
    def peak_efficiency(self) -> float | None:
        """Highest unscaled efficiency of the model (None for the PMDC motor, whose loss is physical)."""
        if self.type == "constant_efficiency":
            return self.efficiency
        if self.type == "power_fraction_map":
            return max(self.efficiency_by_power_fraction)
        if self.type == "speed_torque_map":
            return max(max(row) for row in self.map_efficiency)
        return None

    @property
    def regen_power_limit_w(self) -> float:
        """Peak shaft power in regeneration [W]."""
        return limit_or_default(self.max_regen_power_w, self.max_power_w)

    @property
    def regen_torque_limit_n_m(self) -> float:
        """Peak shaft torque in regeneration [N m]."""
        return limit_or_default(self.max_regen_torque_n_m, self.max_torque_n_m)


@dataclass(frozen=True)
class RegenBraking(Validated):
    """How braking is shared between the motor (regeneration) and the friction brakes.

    The motor may take ``max_fraction`` of the braking power at the wheels, faded linearly to
    zero below ``fade_speed_m_per_s`` (regeneration vanishes at standstill), and never more than
    the motor's regeneration limits and the battery's charge limit allow; the friction brakes take
    the rest. With ``max_deceleration_m_per_s2`` the braking is blended as most cars do it: the
    motor brakes up to the force that decelerates the vehicle's mass at that rate
    (``m a_max``, at the wheels, before the share and fade), and harder braking goes to the
    friction brakes.
    """

    section: ClassVar[str] = "regen"
    max_fraction: float = quantity("", ge=0.0, le=1.0, description="Largest share of wheel braking power the motor takes")
    fade_speed_m_per_s: float = quantity("m/s", ge=0.0, le=50.0,
                                         description="Below this speed the share falls linearly to zero at standstill")
    max_deceleration_m_per_s2: float | None = quantity(
        "m/s^2", gt=0.0, le=20.0, default=None,
        description="Hardest braking the motor does alone: its braking force is at most mass times this "
                    "(default: no such limit)")


@dataclass(frozen=True)
class BatteryPack(Validated):
    """Battery pack: EMF (or OCV against SOC) behind a resistance (or resistance against SOC).

    Give either ``emf_v`` or the pair ``ocv_soc``/``ocv_v``, and either
    ``internal_resistance_ohm`` or ``resistance_soc``/``resistance_ohm``; tables are
    interpolated linearly and held constant beyond their ends. Current is positive on discharge.
    """

    section: ClassVar[str] = "battery"
    capacity_ah: float = quantity("A h", gt=0.0, le=1e5, description="Charge capacity between SOC 0 and 1")
    soc_min: float = quantity("", ge=0.0, le=1.0, description="Lowest usable state of charge")
    soc_max: float = quantity("", ge=0.0, le=1.0, description="Highest usable state of charge")
    emf_v: float | None = quantity("V", gt=0.0, le=2000.0, default=None, description="Constant EMF E_B (eq. 14)")
    ocv_soc: tuple | None = table("", ge=0.0, le=1.0, min_size=2, increasing=True, default=None,
                                  description="SOC breakpoints of the open-circuit voltage table")
    ocv_v: tuple | None = table("V", gt=0.0, le=2000.0, min_size=2, default=None, description="Open-circuit voltage at ocv_soc")
    internal_resistance_ohm: float | None = quantity("ohm", gt=0.0, le=10.0, default=None,
                                                     description="Constant internal resistance R_B (eq. 14)")
    resistance_soc: tuple | None = table("", ge=0.0, le=1.0, min_size=2, increasing=True, default=None,
                                         description="SOC breakpoints of the resistance table")
    resistance_ohm: tuple | None = table("ohm", gt=0.0, le=10.0, min_size=2, default=None, description="Internal resistance at resistance_soc")
    initial_soc: float | None = quantity("", ge=0.0, le=1.0, default=None, description="SOC at the start (default: soc_max)")
    max_discharge_power_w: float | None = quantity("W", gt=0.0, le=1e8, default=None, description="Terminal power limit, discharge")
    max_charge_power_w: float | None = quantity("W", gt=0.0, le=1e8, default=None, description="Terminal power limit, charge")
    cells_in_series: int | None = integer(ge=1, le=10000, default=None, description="Cells in series (record only)")
    cells_in_parallel: int | None = integer(ge=1, le=10000, default=None, description="Cells in parallel (record only)")

    def __post_init__(self) -> None:
        super().__post_init__()
        _one_of(self, "emf_v", ("ocv_soc", "ocv_v"))
        _one_of(self, "internal_resistance_ohm", ("resistance_soc", "resistance_ohm"))
        if not self.soc_min < self.soc_max:
            raise InvalidInputError(f"battery.soc_min = {self.soc_min:g} must be below battery.soc_max = {self.soc_max:g}")
        if self.initial_soc is not None:
            check_soc_in_window(self.initial_soc, self.soc_min, self.soc_max)

    @property
    def start_soc(self) -> float:
        """SOC at the start of a run."""
        return limit_or_default(self.initial_soc, self.soc_max)

    def emf_at(self, soc) -> np.ndarray:
        """Open-circuit voltage at ``soc`` [V]."""
        if self.emf_v is not None:
            return np.full(np.shape(soc), self.emf_v)
        return np.interp(soc, self.ocv_soc, self.ocv_v)

    def resistance_at(self, soc) -> np.ndarray:
        """Internal resistance at ``soc`` [ohm]."""
        if self.internal_resistance_ohm is not None:
            return np.full(np.shape(soc), self.internal_resistance_ohm)
        return np.interp(soc, self.resistance_soc, self.resistance_ohm)

    @property
    def usable_energy_j(self) -> float:
        """Energy at the EMF between soc_min and soc_max, ``Q * integral E(soc) dsoc`` [J]."""
        s = np.linspace(self.soc_min, self.soc_max, 401)
        e = self.emf_at(s)
        return float(self.capacity_ah * 3600.0 * np.sum(0.5 * (e[1:] + e[:-1]) * np.diff(s)))


def _one_of(obj, scalar: str, pair: tuple[str, str]) -> None:
    sec = type(obj).section
    has_scalar = getattr(obj, scalar) is not None
    has = [getattr(obj, k) is not None for k in pair]
    if has_scalar and any(has):
        raise InvalidInputError(f"give either {sec}.{scalar} or {sec}.{pair[0]}/{sec}.{pair[1]}, not both")
    if not has_scalar and not all(has):
        raise InvalidInputError(f"{sec}.{scalar} (or the pair {sec}.{pair[0]}, {sec}.{pair[1]}) is required")
    if all(has) and len(getattr(obj, pair[0])) != len(getattr(obj, pair[1])):
        raise InvalidInputError(f"{sec}.{pair[0]} and {sec}.{pair[1]} must have the same length, got "
                                f"{len(getattr(obj, pair[0]))} and {len(getattr(obj, pair[1]))}")


@dataclass(frozen=True)
class PIController(Validated):
    """Gains of the PI loop that sets the converter gain K from the battery-voltage error (eq. 16).

    Used by the paper's time-domain run (:mod:`tractive.paper`); the drive-cycle chain solves the
    loop's steady state, the converter gain in closed form, and needs no gains.
    """

    section: ClassVar[str] = "controller"
    proportional_gain_per_v: float = quantity("1/V", ge=0.0, le=1.0, description="Proportional gain Kp, eq. 16")
    integral_gain_per_v_s: float = quantity("1/(V s)", gt=0.0, le=1e3, description="Integral gain Ki, eq. 16")
    initial_integrator: float = quantity("", gt=0.0, le=100.0, default=0.1,
                                         description="Integrator state (= converter gain) at t = 0 (paper: 0.1)")


@dataclass(frozen=True)
class Auxiliary(Validated):
    """Constant electrical load beside the drivetrain (HVAC, electronics), drawn from the battery."""

    section: ClassVar[str] = "auxiliary"
    power_w: float = quantity("W", ge=0.0, le=1e5, description="Auxiliary electrical load")


@dataclass(frozen=True)
class Ambient(Validated):
    """Air and gravity. Air density is given directly or from temperature and pressure (ideal gas)."""

    section: ClassVar[str] = "ambient"
    air_density_kg_per_m3: float | None = quantity("kg/m^3", gt=0.0, le=5.0, default=None,
                                                   description="Air density (default 1.225, or from temperature and pressure)")
    temperature_k: float | None = quantity(
        "K", ge=213.15, le=333.15, default=None,
        description="Air temperature: sets the density (with pressure_pa, default 101325 Pa) and is the ambient of "
                    "the thermal models on cycles without an ambient_temperature_c column (default 288.15 K)")
    pressure_pa: float | None = quantity("Pa", gt=1e4, le=2e5, default=None,
                                         description="Air pressure (needs temperature_k)")
    wind_speed_m_per_s: float = quantity("m/s", ge=-60.0, le=60.0, default=0.0,
                                         description="Head-wind speed (negative: tail wind), eq. 1")
    gravity_m_per_s2: float = quantity("m/s^2", gt=0.0, le=30.0, default=9.81, description="Gravitational acceleration")

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.pressure_pa is not None and self.temperature_k is None:
            raise InvalidInputError("ambient.pressure_pa needs ambient.temperature_k (the density follows from both)")
        if self.pressure_pa is not None and self.air_density_kg_per_m3 is not None:
            raise InvalidInputError("give ambient.air_density_kg_per_m3 or temperature_k/pressure_pa, not both")

    @property
    def density_kg_per_m3(self) -> float:
        """Air density in effect [kg/m^3]."""
        return air_density_kg_per_m3(self.air_density_kg_per_m3, self.temperature_k, self.pressure_pa)

    @property
    def run_temperature_k(self) -> float:
        """Ambient temperature of runs over cycles without one [K] (:func:`run_ambient_temperature_k`)."""
        return run_ambient_temperature_k(self.temperature_k)


_SECTIONS: dict[str, type] = {
    "body": Body,
    "road_load": CoastDown,
    "transmission": Transmission,
    "motor": Motor,
    "controller": PIController,
    "regen": RegenBraking,
    "battery": BatteryPack,
    "auxiliary": Auxiliary,
    "ambient": Ambient,
}
_OPTIONAL_SECTIONS = ("road_load", "ambient", "controller")
#: The sections of a vehicle file and their parameter classes, in the order energy flows.
SECTIONS = MappingProxyType(_SECTIONS)
#: Sections a vehicle file may leave out.
OPTIONAL_SECTIONS = _OPTIONAL_SECTIONS
#: The top-level string keys of a vehicle file.
TOP_LEVEL_KEYS = ("name", "description", "source")
_TOP_LEVEL = TOP_LEVEL_KEYS


# -- optional sections of the full-throttle tests and of charging ---------------------------------
# (read by tractive.chain.performance and tractive.studies.charge; nothing else uses them)

DRIVEN_AXLES = ("front", "rear", "all")


@dataclass(frozen=True)
class Performance(Validated):
    """Grip and geometry for the full-throttle tests (acceleration, top speed, gradeability).

    The driven tyres can push with at most ``mu`` times the load on the driven axle: the static
    share of the weight plus the load transfer ``(m a + m g sin(grade)) h / L`` (to the rear axle
    when accelerating or climbing), or the whole weight for ``driven_axle = "all"``. Defaults:
    ``mu = 0.8``, the upper end of published peak coefficients of dry asphalt and the lower end of
    dry concrete (docs/performance.md); centre-of-gravity height 0.53 m and wheelbase 2.6 m, the
    values FASTSim uses for its passenger cars; front axle share 0.55, between a front-engined car
    (about 0.6) and a car with its pack under the floor (about 0.5); front-wheel drive.
    """

    section: ClassVar[str] = "performance"
    tyre_friction_coefficient: float = quantity("", gt=0.0, le=2.0, default=0.8,
                                                description="Peak tyre-road friction coefficient mu of the driven tyres")
    driven_axle: str = dataclasses.field(default="front", metadata={
        "choices": DRIVEN_AXLES, "description": "Driven axle: " + ", ".join(DRIVEN_AXLES) + " (all-wheel drive)"})
    cg_height_m: float = quantity("m", gt=0.0, le=3.0, default=0.53, description="Height of the centre of gravity")
    wheelbase_m: float = quantity("m", gt=0.5, le=10.0, default=2.6, description="Distance between the axles")
    front_weight_fraction: float = quantity("", gt=0.0, lt=1.0, default=0.55,
                                            description="Share of the weight on the front axle at rest, on the flat")

    def __post_init__(self) -> None:
        if self.driven_axle not in DRIVEN_AXLES:
            hint = suggest(self.driven_axle, DRIVEN_AXLES) if isinstance(self.driven_axle, str) else ""
            raise InvalidInputError(f"performance.driven_axle = {describe_value(self.driven_axle)} is not known{hint}; "
                                    f"allowed: {', '.join(DRIVEN_AXLES)}")
        super().__post_init__()
        lift = self.tyre_friction_coefficient * self.cg_height_m / self.wheelbase_m
        if self.driven_axle == "rear" and lift >= 1.0:
            raise InvalidInputError(
                f"performance: tyre_friction_coefficient x cg_height_m / wheelbase_m = {lift:.3g} with rear-wheel drive; "
                "the front wheels would lift before the tyres slip; allowed: < 1")


@dataclass(frozen=True)
class Charging(Validated):
    """On-board (AC) charger and DC fast-charging limits of the vehicle.

    DC charging power is the smallest of the station's rating, ``max_dc_power_w`` times the
    curve ``dc_power_curve_fraction`` against ``dc_power_curve_soc`` (linear, held at the ends;
    default: full power to SOC 0.5, then down to 0.5 of it at 0.8 and 0.1 at 1), the battery's
    ``max_charge_power_w`` and ``max_charge_current_a``; the terminal voltage never exceeds
    ``max_voltage_v`` (constant voltage; default: the open-circuit voltage at SOC 1 plus the drop of a
    C/20 current, none for a constant EMF).
    """

    section: ClassVar[str] = "charging"
    onboard_charger_power_w: float = quantity("W", gt=0.0, le=1e6, default=11000.0,
                                              description="Largest AC power the on-board charger draws from the supply")
    onboard_charger_efficiency: float = quantity("", gt=MIN_CHARGER_EFFICIENCY, le=1.0, default=0.9,
                                                 reason=CHARGER_EFFICIENCY_REASON,
                                                 description="On-board charger efficiency, AC in to battery terminals")
    max_dc_power_w: float | None = quantity("W", gt=0.0, le=5e6, default=None,
                                            description="Largest DC fast-charging power the vehicle accepts "
                                                        "(default: battery.max_charge_power_w)")
    dc_power_curve_soc: tuple | None = table("", ge=0.0, le=1.0, min_size=2, increasing=True, default=None,
                                             description="SOC breakpoints of the DC power curve")
    dc_power_curve_fraction: tuple | None = table("", ge=0.0, le=1.0, min_size=2, default=None,
                                                  description="DC power at each dc_power_curve_soc, as a fraction "
                                                              "of max_dc_power_w")
    dc_charger_efficiency: float = quantity("", gt=MIN_CHARGER_EFFICIENCY, le=1.0, default=0.95,
                                            reason=CHARGER_EFFICIENCY_REASON,
                                            description="Efficiency of the DC station, grid to its output")
    max_charge_current_a: float | None = quantity("A", gt=0.0, le=1e5, default=None,
                                                  description="Largest charging current (default: no limit)")
    max_voltage_v: float | None = quantity("V", gt=0.0, le=2000.0, default=None,
                                           description="Terminal voltage held in the constant-voltage phase "
                                                       "(default: OCV at SOC 1 + R x C/20; none for a constant EMF)")

    def __post_init__(self) -> None:
        super().__post_init__()
        given = (self.dc_power_curve_soc is not None, self.dc_power_curve_fraction is not None)
        if any(given) and not all(given):
            raise InvalidInputError("charging.dc_power_curve_soc and charging.dc_power_curve_fraction go together; "
                                    "give both or neither")
        if all(given) and len(self.dc_power_curve_soc) != len(self.dc_power_curve_fraction):
            raise InvalidInputError(f"charging.dc_power_curve_soc has {len(self.dc_power_curve_soc)} values but "
                                    f"charging.dc_power_curve_fraction has {len(self.dc_power_curve_fraction)}; "
                                    "they must pair up")


_SECTIONS.update(performance=Performance, charging=Charging)
_OPTIONAL_SECTIONS += ("performance", "charging")


# -- optional sections of the thermal models: cabin and HVAC, pack temperature, the cold car ----------
# (read by tractive.chain.pack into the kernel's columns; the physics is tractive.physics.thermal and
# docs/thermal.md gives the sources of the defaults)

CABIN_STARTS = ("ambient", "set_point")
HEATERS = ("ptc", "heat_pump")
#: FASTSim 3.1's 2020 Chevrolet Bolt EV (``2020 Chevrolet Bolt EV thrml.yaml``): pack heat capacity,
#: conductance to ambient and to the cabin per kWh of pack energy (193.5 kJ/K, 58.3 W/K and 1.21 W/K
#: for 66 kWh; its Nissan Leaf has the same ratios), the defaults of [pack_thermal] [J/K/kWh, W/K/kWh].
PACK_HEAT_CAPACITY_J_PER_K_PER_KWH = 2932.0
PACK_CONDUCTANCE_W_PER_K_PER_KWH = 0.883
PACK_CABIN_CONDUCTANCE_W_PER_K_PER_KWH = 0.0183


def _choice(section: str, key: str, value, allowed) -> None:
    if value not in allowed:
        hint = suggest(value, allowed) if isinstance(value, str) else ""
        raise InvalidInputError(f"{section}.{key} = {describe_value(value)} is not known{hint}; allowed: {', '.join(allowed)}")


@dataclass(frozen=True)
class Cabin(Validated):
    """Lumped cabin: heat capacity, conductance to ambient, fresh-air ventilation, solar and occupant heat.

    ``C dT/dt = (UA + m_vent c_p) (T_amb - T) + Q_solar + Q_occupants + Q_pack + Q_hvac`` with
    ``UA = UA_0 + UA_v |v|``. Defaults: FASTSim 3.1's 2020 Chevrolet Bolt EV: heat capacity
    74.4 kJ/K; conductance 58.2 W/K + 2.47 W/K per m/s, the straight line through its
    speed-dependent exchange with ambient while moving (flat-plate forced convection in series
    with the shell; on UDDS at -7 degC, fastsim 3.1.0), whose calibration holds the ventilation too
    (hence no separate fresh air by default); one occupant's sensible heat, 70 W (ASHRAE Handbook
    Fundamentals, seated light work); no sun. The cabin starts at the ambient temperature plus ``initial_offset_k``
    (``start = "ambient"``), at the HVAC set point (``start = "set_point"``: preconditioned), or at
    ``initial_temperature_k``.
    """

    section: ClassVar[str] = "cabin"
    heat_capacity_j_per_k: float = quantity("J/K", ge=1e4, le=1e7, default=74400.0,
                                            description="Heat capacity of the cabin air and interior")
    conductance_w_per_k: float = quantity("W/K", ge=0.0, le=2000.0, default=58.2,
                                          description="Conductance of the cabin shell to ambient UA at rest")
    conductance_speed_w_per_k_per_m_per_s: float = quantity(
        "W/K/(m/s)", ge=0.0, le=100.0, default=2.47,
        description="Rise of the cabin's conductance with speed: UA = conductance_w_per_k + this x |v|")
    ventilation_kg_per_s: float = quantity("kg/s", ge=0.0, le=1.0, default=0.0,
                                           description="Fresh-air mass flow through the cabin (heat m c_p (T_amb - T))")
    solar_load_w: float = quantity("W", ge=0.0, le=5000.0, default=0.0, description="Solar heat into the cabin")
    occupant_load_w: float = quantity("W", ge=0.0, le=2000.0, default=70.0,
                                      description="Sensible heat of the occupants")
    start: str = dataclasses.field(default="ambient", metadata={
        "choices": CABIN_STARTS, "description": "Cabin temperature at the start: ambient (+ initial_offset_k) or "
                                               "set_point (preconditioned)"})
    initial_offset_k: float = quantity("K", ge=-30.0, le=50.0, default=0.0,
                                       description="With start = ambient: the cabin this much warmer than ambient at "
                                                   "the start (a garage, the sun)")
    initial_temperature_k: float | None = quantity("K", ge=213.15, le=353.15, default=None,
                                                   description="Cabin temperature at the start (instead of start)")

    def __post_init__(self) -> None:
        _choice("cabin", "start", self.start, CABIN_STARTS)
        super().__post_init__()
        if self.initial_temperature_k is not None and (self.start != "ambient" or self.initial_offset_k != 0.0):
            raise InvalidInputError("cabin.initial_temperature_k sets the start temperature; it cannot be given with "
                                    "cabin.start = 'set_point' or cabin.initial_offset_k")
        if self.start == "set_point" and self.initial_offset_k != 0.0:
            raise InvalidInputError(f"cabin.initial_offset_k = {self.initial_offset_k:g} K is the start above the ambient "
                                    "of cabin.start = 'ambient'; with cabin.start = 'set_point' the cabin starts at the "
                                    "set point: give one of them")


@dataclass(frozen=True)
class HVAC(Validated):
    """Heating (PTC heater or heat pump) and A/C of the cabin, holding a set point.

    Outside the dead band ``set_point_k +- deadband_k`` the HVAC brings the cabin back to the
    band's edge: the cabin's holding load plus ``gain_w_per_k`` times the remaining difference,
    within ``max_heat_flow_w`` and ``max_power_w`` (electrical). Electrical power is the heat over
    the heater's efficiency or the COP, a fraction of the Carnot COP between cabin and ambient
    (lift at least 5 K): it falls as the lift grows. Defaults: FASTSim 3.1's 2020 Chevrolet Bolt EV
    (22 degC, 0.5 K, 882 W/K, 15 kW heat, 5 kW electrical, 0.167 of Carnot), a PTC heater of
    efficiency 1; a heat pump works down to -10 degC (the PTC heater below, or where it does better).
    """

    section: ClassVar[str] = "hvac"
    heater: str = dataclasses.field(default="ptc", metadata={
        "choices": HEATERS, "description": "Heater: ptc (resistive) or heat_pump (with the PTC heater as backup)"})
    set_point_k: float = quantity("K", ge=283.15, le=308.15, default=295.15, description="Cabin set point")
    deadband_k: float = quantity("K", ge=0.0, le=10.0, default=0.5,
                                 description="Half-width of the band around the set point in which the HVAC is off")
    gain_w_per_k: float = quantity("W/K", ge=0.0, le=1e5, default=882.0,
                                   description="Proportional gain of the controller beyond the holding load")
    max_heat_flow_w: float = quantity("W", ge=0.0, le=1e5, default=15000.0,
                                      description="Largest heat the HVAC gives or takes")
    max_power_w: float = quantity("W", ge=0.0, le=5e4, default=5000.0,
                                  description="Largest electrical power of the HVAC (heater or compressor)")
    ptc_efficiency: float = quantity("", gt=MIN_PART_EFFICIENCY, le=1.0, default=1.0, reason=PART_EFFICIENCY_REASON,
                                     description="Heat per electrical watt of the PTC heater")
    heat_pump_carnot_fraction: float = quantity("", gt=0.0, le=1.0, default=0.167,
                                                description="Heat pump COP as a fraction of the Carnot COP")
    heat_pump_min_ambient_k: float = quantity("K", ge=213.15, le=303.15, default=263.15,
                                              description="Lowest ambient temperature at which the heat pump works")
    ac_carnot_fraction: float = quantity("", gt=0.0, le=1.0, default=0.167,
                                         description="A/C COP as a fraction of the Carnot COP")

    def __post_init__(self) -> None:
        _choice("hvac", "heater", self.heater, HEATERS)
        super().__post_init__()
        check_heat_pump_min_ambient(self.heater == "heat_pump", self.heat_pump_min_ambient_k, self.set_point_k,
                                    self.deadband_k, number=lambda i: None)


@dataclass(frozen=True)
class PackThermal(Validated):
    """Lumped battery pack temperature, temperature-dependent resistance and charge limit, pack heater.

    ``C dT/dt = I^2 R + Q_heater - G (T - T_amb) - G_cab (T - T_cab)``. Defaults (unset): heat
    capacity and conductances per kWh of pack energy as FASTSim 3.1's 2020 Chevrolet Bolt EV
    (2932 J/K, 0.883 W/K to ambient, 0.0183 W/K to the cabin per kWh). Resistance
    ``R(T) = R exp(B (1/T - 1/T_ref))``, the battery's values holding at ``T_ref``; B = 1760 K
    (E_a = 14.6 kJ/mol) fits the loss of FASTSim 3.1's Bolt pack at 0 and 23 degC (1.65 times).
    Charge (regeneration) limit: ``max_charge_power_w`` times a ramp from 0 at
    ``charge_zero_temperature_k`` to 1 at ``charge_full_temperature_k`` and a taper from 1 at
    ``charge_taper_soc`` to 0 at SOC 1. The pack heater (none by default) holds the pack at
    ``heater_target_temperature_k`` (FASTSim 3.1's Bolt: 22 degC less its 15 K dead band).
    """

    section: ClassVar[str] = "pack_thermal"
    heat_capacity_j_per_k: float | None = quantity("J/K", ge=1e3, le=1e8, default=None,
                                                   description="Heat capacity of the pack (default: 2932 J/K per kWh)")
    conductance_w_per_k: float | None = quantity("W/K", ge=0.0, le=1e4, default=None,
                                                 description="Conductance to ambient (default: 0.883 W/K per kWh)")
    cabin_conductance_w_per_k: float | None = quantity("W/K", ge=0.0, le=100.0, default=None,
                                                       description="Conductance to the cabin (default: 0.0183 W/K per kWh)")
    initial_offset_k: float = quantity("K", ge=-30.0, le=50.0, default=0.0,
                                       description="The pack this much warmer than ambient at the start")
    initial_temperature_k: float | None = quantity("K", ge=213.15, le=353.15, default=None,
                                                   description="Pack temperature at the start (instead of ambient)")
    resistance_activation_temperature_k: float = quantity(
        "K", ge=0.0, le=2e4, default=1760.0,
        description="Arrhenius B = E_a / R of the internal resistance: R(T) = R exp(B (1/T - 1/T_ref))")
    resistance_reference_temperature_k: float = quantity("K", ge=253.15, le=333.15, default=298.15,
                                                         description="Temperature at which the battery's resistance holds")
    max_charge_power_w: float | None = quantity("W", gt=0.0, le=5e6, default=None,
                                                description="Charge power limit of a warm pack (default: battery."
                                                            "max_charge_power_w, else the motor's regeneration limit)")
    charge_zero_temperature_k: float = quantity("K", ge=213.15, le=313.15, default=263.15,
                                                description="Pack temperature at and below which it takes no charge")
    charge_full_temperature_k: float = quantity("K", ge=213.15, le=333.15, default=283.15,
                                                description="Pack temperature from which it takes its full charge power")
    charge_taper_soc: float = quantity("", gt=0.0, le=1.0, default=0.9,
                                       description="SOC above which the charge limit falls linearly to 0 at SOC 1 "
                                                   "(1: no taper)")
    heater_max_power_w: float = quantity("W", ge=0.0, le=2e4, default=0.0,
                                         description="Electrical power of the pack heater (0: none)")
    heater_target_temperature_k: float = quantity("K", ge=233.15, le=323.15, default=280.15,
                                                  description="The pack heater holds the pack at this temperature")

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.charge_zero_temperature_k < self.charge_full_temperature_k:
            raise InvalidInputError(f"pack_thermal.charge_zero_temperature_k = {self.charge_zero_temperature_k:g} K must "
                                    f"be below pack_thermal.charge_full_temperature_k = "
                                    f"{self.charge_full_temperature_k:g} K")
        if self.initial_temperature_k is not None and self.initial_offset_k != 0.0:
            raise InvalidInputError("give pack_thermal.initial_temperature_k or pack_thermal.initial_offset_k, not both")


@dataclass(frozen=True)
class WarmUp(Validated):
    """The cold car: rolling resistance and drivetrain loss higher when cold, warming over the first kilometres.

    The vehicle's rolling and drivetrain coefficients hold for a warm car at
    ``reference_temperature_k`` (20 degC, SAE J2263's reference of the coast-down). Rolling
    resistance times ``1 + K_t (T_ref + dT_tyre - T_tyre)`` (ISO 28580's temperature correction,
    K_t = 0.008 /K for car tyres), the tyre at ``T_amb + dT_tyre x``; transmission loss times
    ``1 + s (exp(b (T_ref + dT_oil - T_oil)) - 1)``, the viscous share ``s`` of the loss following
    the oil's viscosity (b = 0.027 /K: a transmission fluid of 30 mm^2/s at 40 degC and 6 at
    100 degC), the oil at ``T_amb + dT_oil x``. The warm-up ``x`` rises from 0 at the start as
    ``dx/ds = (1 - x) / L`` over the distance driven. Tyre and oil rises, the viscous share and
    ``L`` are assumptions to calibrate (docs/thermal.md).
    """

    section: ClassVar[str] = "warm_up"
    reference_temperature_k: float = quantity("K", ge=253.15, le=323.15, default=293.15,
                                              description="Ambient at which the road load and drivetrain hold (warm)")
    rolling_resistance_temperature_coefficient_per_k: float = quantity(
        "1/K", ge=0.0, le=0.03, default=0.008, description="K_t: relative change of rolling resistance per kelvin")
    cold_road_coefficient_per_k: float = quantity(
        "1/K", ge=0.0, le=0.1, default=0.0,
        description="K_w: rolling resistance per kelvin of ambient below the reference that does not warm up "
                    "(winter tyres, wet or slushy roads; 0: none)")
    tyre_warm_rise_k: float = quantity("K", ge=0.0, le=60.0, default=15.0,
                                       description="Warm tyre temperature above ambient")
    drivetrain_viscous_share: float = quantity("", ge=0.0, le=1.0, default=0.5,
                                               description="Share of the transmission loss that follows oil viscosity")
    oil_viscosity_coefficient_per_k: float = quantity("1/K", ge=0.0, le=0.1, default=0.027,
                                                      description="b: viscosity ~ exp(-b T)")
    oil_warm_rise_k: float = quantity("K", ge=0.0, le=100.0, default=40.0,
                                      description="Warm oil temperature above ambient")
    warm_up_distance_m: float = quantity("m", ge=10.0, le=1e6, default=10000.0,
                                         description="Distance constant L of the warm-up of tyres and oil")


_SECTIONS.update(cabin=Cabin, hvac=HVAC, pack_thermal=PackThermal, warm_up=WarmUp)
_OPTIONAL_SECTIONS += ("cabin", "hvac", "pack_thermal", "warm_up")
#: The sections of the thermal models.
THERMAL_SECTIONS = ("cabin", "hvac", "pack_thermal", "warm_up")


def with_thermal_defaults(vehicle, sections=THERMAL_SECTIONS):
    """``(vehicle, added)``: the vehicle with each of ``sections`` it lacks added as an empty table
    (its documented defaults), and the names of those added."""
    data = vehicle.to_dict()
    added = tuple(s for s in sections if s not in data)
    for section in added:
        data[section] = {}
    return (vehicle_from_dict(data) if added else vehicle), added


def check_thermal_sections(vehicle) -> None:
    """The rules between the thermal sections of a vehicle."""
    if vehicle.hvac is not None and vehicle.cabin is None:
        raise InvalidInputError("[hvac] needs a [cabin] table (an empty [cabin] takes the documented defaults)")
    if vehicle.cabin is not None and vehicle.cabin.start == "set_point" and vehicle.hvac is None:
        raise InvalidInputError("cabin.start = 'set_point' needs an [hvac] table (its set point)")


@dataclass(frozen=True)
class Vehicle:
    """A complete vehicle: body, optional coast-down road load, transmission, motor, regeneration
    strategy, battery, auxiliary load, ambient conditions and, for the paper's time-domain run,
    the gains of the converter's PI loop."""

    name: str
    body: Body
    transmission: Transmission
    motor: Motor
    regen: RegenBraking
    battery: BatteryPack
    auxiliary: Auxiliary
    ambient: Ambient = dataclasses.field(default_factory=Ambient)
    road_load: CoastDown | None = None
    controller: PIController | None = None
    performance: Performance | None = None
    charging: Charging | None = None
    cabin: Cabin | None = None
    hvac: HVAC | None = None
    pack_thermal: PackThermal | None = None
    warm_up: WarmUp | None = None
    description: str = ""
    source: str = ""

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise InvalidInputError("name must be a non-empty string")
        aero = [self.body.drag_coefficient, self.body.frontal_area_m2, self.body.rolling_resistance_coefficient]
        if self.road_load is None and any(x is None for x in aero):
            missing = [k for k, x in zip(("drag_coefficient", "frontal_area_m2", "rolling_resistance_coefficient"), aero) if x is None]
            raise InvalidInputError(f"body.{', body.'.join(missing)} required (or a [road_load] table of coast-down "
                                    "coefficients a_n, b_n_per_m_per_s, c_n_per_m2_per_s2)")
        if self.road_load is not None and self.body.rolling_resistance_speed_coefficient_s_per_m != 0.0:
            raise InvalidInputError("body.rolling_resistance_speed_coefficient_s_per_m must be 0 with [road_load]: the "
                                    "coast-down B coefficient is the speed-dependent term")
        if self.road_load is not None and any(x is not None for x in aero):
            raise InvalidInputError("give either [road_load] coast-down coefficients or body drag_coefficient/"
                                    "frontal_area_m2/rolling_resistance_coefficient, not both")
        check_thermal_sections(self)

    # -- road-load coefficients in the one form the simulation uses --------------------------
    @property
    def road_load_coefficients(self) -> dict[str, float]:
        """Cr0, Cr1, drag area Cd*A and air density: coast-down A, B, C mapped onto the same form.

        ``A = Cr0 m g``, ``B = Cr1 m g``, ``C = rho Cd A / 2``.
        """
        rho = self.ambient.density_kg_per_m3
        rl, b = self.road_load, self.body
        cr0, cr1, cda = road_load_form(
            b.mass_kg, self.ambient.gravity_m_per_s2, rho, None if rl is None else rl.a_n,
            None if rl is None else rl.b_n_per_m_per_s, None if rl is None else rl.c_n_per_m2_per_s2,
            b.rolling_resistance_coefficient, b.rolling_resistance_speed_coefficient_s_per_m, b.drag_coefficient,
            b.frontal_area_m2)
        return {"cr0": cr0, "cr1": cr1, "drag_area_m2": cda, "air_density_kg_per_m3": rho}

    def road_load_force_n(self, speed_m_per_s, grade_rad=0.0, *, wind_speed_m_per_s: float | None = None):
        """Steady road load at the wheels [N]: rolling, drag, grade and the extra force (no inertia).

        :func:`tractive.physics.roadload.road_load_force_n` with this vehicle's coefficients; the
        wind is the ambient one unless given (``0.0`` for still air, as a coast-down test).
        """
        rl = self.road_load_coefficients
        wind = self.ambient.wind_speed_m_per_s if wind_speed_m_per_s is None else wind_speed_m_per_s
        return road_load_force_n(speed_m_per_s, self.body.mass_kg, self.ambient.gravity_m_per_s2, rl["cr0"], rl["cr1"],
                                 rl["drag_area_m2"], rl["air_density_kg_per_m3"], wind, grade_rad,
                                 self.body.extra_force_n)

    # -- variants, mappings, files -------------------------------------------------------------
    def replace(self, **changes) -> Vehicle:
        """Copy with changes; keys are ``'section.key'`` (``'body.mass_kg'``) or top-level names."""
        data = self.to_dict()
        for key, value in changes.items():
            section, _, field = key.partition(".")
            if not field:
                if section not in _TOP_LEVEL and section not in _SECTIONS:
                    homes = [f"{name}.{section}" for name, cls in _SECTIONS.items()
                             if section in {f.name for f in dataclasses.fields(cls)}]
                    if homes:  # a parameter named without its section ('mass_kg' for 'body.mass_kg')
                        raise InvalidInputError(f"unknown key {printable(section)!r}: a parameter is named with its "
                                                f"section, here {' or '.join(repr(h) for h in homes)}")
                data[section] = value
                continue
            if section not in _SECTIONS:
                raise InvalidInputError(f"unknown section {section!r} in {key!r}{suggest(section, _SECTIONS)}")
            names = [f.name for f in dataclasses.fields(_SECTIONS[section]) if f.init]
            if section == "battery":
                names += list(_CELL_KEYS)
            if field not in names:  # the nearest key as replace() takes it, 'body.mass_kg', not 'mass_kg'
                raise InvalidInputError(f"unknown key {printable(key)!r}{suggest(key, [f'{section}.{n}' for n in names])}; "
                                        f"valid keys of [{section}]: {', '.join(names)}")
            data.setdefault(section, {})
            data[section][field] = value
        return vehicle_from_dict(data)

    def to_dict(self) -> dict[str, Any]:
        """Nested plain mapping (the TOML structure); unset optional keys are left out."""
        out: dict[str, Any] = {"name": self.name}
        if self.description:
            out["description"] = self.description
        if self.source:
            out["source"] = self.source
        for section in _SECTIONS:
            obj = getattr(self, section)
            if obj is None:
                continue
            out[section] = {k: v for k, v in obj.to_dict().items() if v is not None}
        return out

    def to_toml(self) -> str:
        """The vehicle as TOML text (loads back to an equal vehicle)."""
        return dumps_toml(self.to_dict())

    @keyword_hints
    def write_toml(self, path, *, overwrite: bool = False) -> Path:
        """Write the vehicle file atomically; refuses to replace a file unless ``overwrite``."""
        from tractive._files import atomic_write

        text = self.to_toml()
        return atomic_write(path, lambda fh: fh.write(text), overwrite=overwrite)

    # -- notebooks ----------------------------------------------------------------------------
    def _summary_items(self) -> list[tuple[str, str]]:
        m, b = self.motor, self.battery
        rl = "coast-down A, B, C" if self.road_load is not None else (
            f"Cd {self.body.drag_coefficient:g}, A {self.body.frontal_area_m2:g} m^2, "
            f"Cr {self.body.rolling_resistance_coefficient:g}")
        return [("mass", f"{self.body.mass_kg:g} kg"), ("road load", rl),
                ("motor", f"{m.max_power_w / 1e3:g} kW, {m.max_torque_n_m:.0f} N m, {m.type}"),
                ("gear ratio", " / ".join(f"{r:g}" for r in self.transmission.ratios)),
                ("battery", f"{b.capacity_ah:g} A h, {b.usable_energy_j / 3.6e6:.1f} kWh usable "
                            f"(SOC {b.soc_min:g}-{b.soc_max:g})"),
                ("auxiliary", f"{self.auxiliary.power_w:g} W")]

    def __repr__(self) -> str:
        """One line: name, mass, motor and battery (``to_dict()`` or ``to_toml()`` give every value)."""
        items = dict(self._summary_items())
        return f"Vehicle({self.name!r}: {items['mass']}, motor {items['motor']}, battery {items['battery']})"

    def _repr_html_(self) -> str:
        import html

        rows = "".join(f"<tr><td>{html.escape(k)}</td><td>{html.escape(v)}</td></tr>" for k, v in self._summary_items())
        return (f"<div><b>Vehicle</b> {html.escape(self.name)}<table>{rows}</table><p><small>.to_toml(), .to_dict(), "
                f".replace(**{{'body.mass_kg': ...}})</small></p></div>")


def pack_from_cells(*, cells_in_series: int, cells_in_parallel: int, cell_capacity_ah: float, cell_ocv_soc=None,
                    cell_ocv_v=None, cell_emf_v=None, cell_resistance_ohm=None, cell_resistance_soc=None,
                    **pack) -> dict:
    """Pack-level battery keys from cell data: ``E = Ns e``, ``R = Ns r / Np``, ``Q = Np q``.

    Returns a mapping for :class:`BatteryPack` (``pack`` passes the SOC window and limits through).
    """
    from tractive._checks import check_integer, check_scalar

    ns = check_integer("battery.cells_in_series", cells_in_series, {"ge": 1, "le": 10000})
    npar = check_integer("battery.cells_in_parallel", cells_in_parallel, {"ge": 1, "le": 10000})
    q = check_scalar("battery.cell_capacity_ah", cell_capacity_ah, "A h", gt=0.0)
    out = dict(pack, cells_in_series=ns, cells_in_parallel=npar, capacity_ah=npar * q)
    if cell_emf_v is not None:
        out["emf_v"] = ns * check_scalar("battery.cell_emf_v", cell_emf_v, "V", gt=0.0)
    elif cell_ocv_soc is not None and cell_ocv_v is not None:
        meta = {"unit": "V", "gt": 0.0, "ge": None, "le": None, "min_size": 2, "increasing": False, "ndim": 1}
        out["ocv_soc"] = cell_ocv_soc
        out["ocv_v"] = tuple(ns * v for v in check_table("battery.cell_ocv_v", cell_ocv_v, meta))
    else:
        raise InvalidInputError("battery.cell_emf_v or battery.cell_ocv_soc/cell_ocv_v is required with cells_in_series")
    if cell_resistance_ohm is None:
        raise InvalidInputError("battery.cell_resistance_ohm is required with cells_in_series")
    if cell_resistance_soc is not None:
        meta = {"unit": "ohm", "gt": 0.0, "ge": None, "le": None, "min_size": 2, "increasing": False, "ndim": 1}
        out["resistance_soc"] = cell_resistance_soc
        out["resistance_ohm"] = tuple(ns * r / npar for r in check_table("battery.cell_resistance_ohm", cell_resistance_ohm, meta))
    else:
        out["internal_resistance_ohm"] = ns * check_scalar("battery.cell_resistance_ohm", cell_resistance_ohm, "ohm", gt=0.0) / npar
    return out


_CELL_KEYS = ("cell_capacity_ah", "cell_ocv_soc", "cell_ocv_v", "cell_emf_v", "cell_resistance_ohm", "cell_resistance_soc")


def vehicle_from_dict(data: dict, *, where: str = "vehicle") -> Vehicle:
    """Build a :class:`Vehicle` from a nested mapping (a parsed TOML document)."""
    if not isinstance(data, dict):
        raise InvalidInputError(f"{where} must be a table, got {type(data).__name__}")
    valid = list(_TOP_LEVEL) + list(_SECTIONS)
    for key in data:
        if key not in valid:
            raise InvalidInputError(f"unknown key '{printable(key)}' in {where}{suggest(key, valid)}; "
                                    f"valid keys: {', '.join(valid)}")
    if "name" not in data:
        raise InvalidInputError(f"{where} needs a name = \"...\"")
    for key in ("name", "description", "source"):
        if key in data and not isinstance(data[key], str):
            raise InvalidInputError(f"{key} must be a string, got {describe_value(data[key], 60)}")
    parts: dict[str, Any] = {}
    for section, cls in _SECTIONS.items():
        if section not in data:
            if section in _OPTIONAL_SECTIONS:
                continue
            raise InvalidInputError(f"{where} has no [{section}] table; it is required")
        table_ = data[section]
        if not isinstance(table_, dict):
            raise InvalidInputError(f"[{section}] must be a table of key = value, got {type(table_).__name__}")
        if section == "battery" and any(k in table_ for k in _CELL_KEYS):
            table_ = pack_from_cells(**_check_cell_keys(table_))
        parts[section] = from_mapping(cls, table_, where=section)
    return Vehicle(name=data["name"], description=data.get("description", ""), source=data.get("source", ""), **parts)


def _check_cell_keys(table_: dict) -> dict:
    names = [f.name for f in dataclasses.fields(BatteryPack)] + list(_CELL_KEYS)
    for key in table_:
        if key not in names:
            raise InvalidInputError(f"unknown key 'battery.{printable(key)}'{suggest(key, names)}; "
                                    f"valid keys: {', '.join(names)}")
    if "cells_in_series" not in table_ or "cells_in_parallel" not in table_:
        raise InvalidInputError("battery cell keys need battery.cells_in_series and battery.cells_in_parallel")
    pack_level = [k for k in ("capacity_ah", "emf_v", "ocv_soc", "ocv_v", "internal_resistance_ohm", "resistance_soc",
                              "resistance_ohm") if k in table_]
    if pack_level:
        raise InvalidInputError(f"battery.{', battery.'.join(pack_level)} cannot be given with cell keys: the pack "
                                "values follow from the cells; give either pack values or cell values")
    return dict(table_)


@keyword_hints
def read_vehicle_toml(path_or_text, *, is_text: bool = False) -> Vehicle:
    """Read a vehicle file (or TOML text with ``is_text=True``); errors name the file and key."""
    if is_text:
        text, label = path_or_text, "vehicle text"
        if not isinstance(text, str):
            raise InvalidInputError(f"vehicle text must be a string, got {type(text).__name__}")
    else:
        from tractive._files import as_path, special_file_kind

        path = as_path(path_or_text, "vehicle file")
        label = str(path)

        if (kind := special_file_kind(path)) is not None:  # a folder, a device, a pipe (whose reading would wait)
            raise InvalidInputError(f"vehicle file {path} is a {kind}, not a regular file")
        try:
            text = path.read_bytes().decode("utf-8")  # as written: no newline translation, same as is_text=True
        except FileNotFoundError:
            raise InvalidInputError(f"vehicle file {path} does not exist") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InvalidInputError(f"cannot read vehicle file {path}: {exc}") from None
    text = text.removeprefix("\ufeff")  # a byte-order mark, as some Windows editors write
    try:
        data = tomllib.loads(text)
    except ValueError as exc:  # TOMLDecodeError, or an integer of more than 4300 digits
        raise InvalidInputError(f"{label} is not valid TOML: {' '.join(str(exc).split())}") from None
    except RecursionError:  # arrays or inline tables nested a few hundred deep
        raise InvalidInputError(f"{label} is not valid TOML: arrays or inline tables are nested too deeply") from None
    try:
        # the label prefixes the message once, below
        return vehicle_from_dict(data, where="the text" if is_text else "the file")
    except InvalidInputError as exc:
        raise InvalidInputError(f"{label}: {exc}") from None


# -- a small TOML writer for the structures above (tomllib reads, the standard library has no writer)

# TOML basic strings must escape the quote, the backslash and every control character but tab.
_TOML_ESCAPES = {"\\": "\\\\", '"': '\\"', "\n": "\\n", "\r": "\\r", "\b": "\\b", "\f": "\\f"}
_TOML_CONTROL = frozenset(chr(i) for i in range(0x20) if i != 0x09) | {"\x7f"}


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise InvalidInputError(f"cannot write a non-finite number ({value}) to TOML")
        return repr(value)
    if isinstance(value, str):
        chars = (_TOML_ESCAPES.get(c) or (f"\\u{ord(c):04x}" if c in _TOML_CONTROL else c) for c in value)
        return '"' + "".join(chars) + '"'
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise InvalidInputError(f"cannot write {type(value).__name__} to TOML")


def dumps_toml(data: dict) -> str:
    """TOML text of a mapping of scalars and one level of tables (as :meth:`Vehicle.to_dict` gives)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append("")
            lines.append(f"[{k}]")
            lines.extend(f"{kk} = {_toml_value(vv)}" for kk, vv in v.items())
    return "\n".join(lines) + "\n"
