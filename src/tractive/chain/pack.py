"""Vehicle variants as the kernel's arrays, made from the parameter declarations.

The kernel reads every variant's parameters from one row of a float matrix. Its columns are
declared once, in :data:`PARAMETER_COLUMNS`: a name (the constant the kernel indexes with: ``MI``,
``M``, ...), a description, and how the column follows from the vehicle's declared fields. The
same declaration packs one vehicle, a list of vehicles and a base vehicle with variations: each
derivation works on arrays of field values, one per variant (:class:`FieldArrays`), so a varied
mass changes the inertial mass and the coast-down mapping as the vehicle file would. The rules
between fields (the scaled peak efficiency, the start SOC in its window, limits that default to
others) are those of :mod:`tractive.vehicle.params`, applied to the arrays.

Tables (motor maps, OCV and resistance against SOC) are laid end to end in a second matrix, one
row per variant; their offsets and lengths are the ``*_X``, ``*_Y``, ``*_N`` columns.
"""

from __future__ import annotations

import dataclasses
import weakref
from collections.abc import Callable
from types import MappingProxyType

import numpy as np

from tractive._checks import check_numbers, describe_range, describe_value, suggest
from tractive.errors import InvalidInputError
from tractive.physics.roadload import inertial_mass_kg
from tractive.physics.thermal import SPECIFIC_HEAT_AIR_J_PER_KG_K
from tractive.vehicle.params import (DRIVEN_AXLES, HEATERS, PACK_CABIN_CONDUCTANCE_W_PER_K_PER_KWH,
                                     PACK_CONDUCTANCE_W_PER_K_PER_KWH, PACK_HEAT_CAPACITY_J_PER_K_PER_KWH, SECTIONS,
                                     SHIFT_RULES, SPECIFIC_GAS_CONSTANT_AIR_J_PER_KG_K, STANDARD_PRESSURE_PA, Vehicle,
                                     check_efficiency_scale, check_heat_pump_min_ambient, check_soc_in_window,
                                     limit_or_default, road_load_form, run_ambient_temperature_k)

__all__ = ["PARAMETER_COLUMNS", "COLUMN_NUMBERS", "N_PARAMS", "MOTOR_TYPE_CODES", "VARIABLE_PARAMETERS", "FieldArrays",
           "VariantArrays", "pack_variants", "validate_variations", "SHIFT_RULE_CODES", "DRIVEN_AXLE_CODES",
           "VARIABLE_CHOICES", "choice_codes", "file_value"]

MOTOR_TYPE_CODES = MappingProxyType({"constant_efficiency": 0, "power_fraction_map": 1, "speed_torque_map": 2, "pmdc": 3,
                                     "loss_model": 4})


class FieldArrays:
    """Every declared numeric field of ``n`` variants as an array, keyed ``'section.key'``.

    A field a vehicle leaves unset is NaN. Two keys hold the value in effect rather than the one
    written, as the vehicle's own rules give it: ``ambient.air_density_kg_per_m3`` (from
    temperature and pressure, or the default) and ``battery.initial_soc`` (``soc_max`` when unset).
    """

    def __init__(self, columns: dict, n: int, *, scalar: bool = False):
        self._columns, self.n, self.scalar = columns, n, scalar
        self._road_load = None

    @classmethod
    def of(cls, vehicles: list[Vehicle]) -> FieldArrays:
        """The fields of these vehicles; of one vehicle as plain numbers (``scalar``), which the same
        derivations take and a single run packs faster."""
        if len(vehicles) == 1:
            return cls(dict(zip(_FIELD_KEYS, _field_values(vehicles[0]))), 1, scalar=True)
        values = np.array([_field_values(v) for v in vehicles])  # one row per vehicle, one column per key
        return cls({k: values[:, i] for i, k in enumerate(_FIELD_KEYS)}, len(vehicles))

    @property
    def road_load(self) -> tuple:
        """(Cr0, Cr1, drag area) of every variant (vehicle.params.road_load_form), made once."""
        if self._road_load is None:
            f = self
            self._road_load = road_load_form(
                f["body.mass_kg"], f["ambient.gravity_m_per_s2"], f["ambient.air_density_kg_per_m3"], f["road_load.a_n"],
                f["road_load.b_n_per_m_per_s"], f["road_load.c_n_per_m2_per_s2"], f["body.rolling_resistance_coefficient"],
                f["body.rolling_resistance_speed_coefficient_s_per_m"], f["body.drag_coefficient"], f["body.frontal_area_m2"])
        return self._road_load

    def with_variations(self, variations: dict[str, np.ndarray], n: int) -> FieldArrays:
        """These fields (of one vehicle) for ``n`` variants, the varied ones replaced."""
        columns = {k: np.broadcast_to(v, (n,)) for k, v in self._columns.items()}
        columns.update(variations)
        return FieldArrays(columns, n)

    def __getitem__(self, key: str) -> np.ndarray:
        return self._columns[key]


_EFFECTIVE = {"ambient.air_density_kg_per_m3": lambda v: v.ambient.density_kg_per_m3,
              "battery.initial_soc": lambda v: v.battery.start_soc,
              # thermal models: the pack's EMF at mid SOC (its energy per A h, for the per-kWh defaults),
              # whether the density is given (held) or follows the temperature, and the sections present
              "battery.mid_emf_v": lambda v: float(v.battery.emf_at(0.5)),
              "ambient.density_given": lambda v: 0.0 if v.ambient.air_density_kg_per_m3 is None else 1.0,
              "has.cabin": lambda v: float(v.cabin is not None), "has.hvac": lambda v: float(v.hvac is not None),
              "has.pack_thermal": lambda v: float(v.pack_thermal is not None),
              "has.warm_up": lambda v: float(v.warm_up is not None)}
#: Choice fields that the thermal columns read, as the number of their choice.
_CHOICE_FIELDS = {"hvac.heater": HEATERS, "cabin.start": ("ambient", "set_point")}

# -- gearbox and traction: the values in effect of [transmission] and [performance] -----------------
#: Shift rule -> its code in the SHIFT column.
SHIFT_RULE_CODES = MappingProxyType({rule: i for i, rule in enumerate(SHIFT_RULES)})
#: Driven axle -> its code (front, rear, all).
DRIVEN_AXLE_CODES = MappingProxyType({axle: i for i, axle in enumerate(DRIVEN_AXLES)})
_EFFECTIVE.update({
    # the first gear's (a fixed reduction's) ratio and efficiency, however the file gives them
    "transmission.gear_ratio": lambda v: v.transmission.ratios[0],
    "transmission.efficiency": lambda v: v.transmission.efficiencies[0],
    "transmission.gear_count": lambda v: v.transmission.gear_count,
    "transmission.shift_rule": lambda v: SHIFT_RULE_CODES[v.transmission.rule],
    "performance.driven_axle": lambda v: np.nan if v.performance is None else DRIVEN_AXLE_CODES[v.performance.driven_axle],
})


def _driven_axle_share(f: FieldArrays) -> np.ndarray:
    """Static share of the weight on the driven axle: front f, rear 1 - f, all-wheel drive 1."""
    axle, front = f["performance.driven_axle"], f["performance.front_weight_fraction"]
    return np.where(axle == DRIVEN_AXLE_CODES["front"], front, np.where(axle == DRIVEN_AXLE_CODES["rear"], 1.0 - front, 1.0))


def _load_transfer_sign(f: FieldArrays) -> np.ndarray:
    """Sign of the load transfer off the driven axle when accelerating: front +1, rear -1, all 0."""
    axle = f["performance.driven_axle"]
    return np.where(axle == DRIVEN_AXLE_CODES["front"], 1.0, np.where(axle == DRIVEN_AXLE_CODES["rear"], -1.0, 0.0))


#: The numeric fields of every section, (section, field) in order, and their keys.
_NUMERIC = tuple((section, f.name) for section, cls in SECTIONS.items() for f in dataclasses.fields(cls)
                 if "tractive" in f.metadata or "tractive_int" in f.metadata)
_DECLARED_KEYS = tuple(f"{s}.{n}" for s, n in _NUMERIC)
#: Values in effect that are no declared numeric field (a code, a count), after the declared ones.
_EXTRA_KEYS = tuple(k for k in _EFFECTIVE if k not in _DECLARED_KEYS)
_FIELD_KEYS = _DECLARED_KEYS + ("motor.type",) + _EXTRA_KEYS + tuple(_CHOICE_FIELDS)
_EFFECTIVE_AT = {_FIELD_KEYS.index(k): effective for k, effective in _EFFECTIVE.items() if k in _DECLARED_KEYS}
_EXTRA = tuple(_EFFECTIVE[k] for k in _EXTRA_KEYS)


_NUMERIC_BY_SECTION = tuple((s, tuple(n for sec, n in _NUMERIC if sec == s)) for s in SECTIONS)


def _field_values(vehicle: Vehicle) -> list[float]:
    """The vehicle's values of :data:`_FIELD_KEYS` (NaN where unset)."""
    out = []
    for section, names in _NUMERIC_BY_SECTION:
        obj = getattr(vehicle, section)
        if obj is None:
            out.extend([np.nan] * len(names))
            continue
        values = vars(obj)
        out.extend(np.nan if values[n] is None else float(values[n]) for n in names)
    for i, effective in _EFFECTIVE_AT.items():
        out[i] = float(effective(vehicle))
    out.append(float(MOTOR_TYPE_CODES[vehicle.motor.type]))
    out.extend(float(effective(vehicle)) for effective in _EXTRA)
    for key, choices in _CHOICE_FIELDS.items():
        section, _, name = key.partition(".")
        obj = getattr(vehicle, section)
        out.append(np.nan if obj is None else float(choices.index(getattr(obj, name))))
    return out


def _road_load_form(f: FieldArrays, part: int) -> np.ndarray:
    """Cr0, Cr1 or the drag area (``part`` 0, 1, 2) of every variant (vehicle.params.road_load_form)."""
    return f.road_load[part]


def _field(key: str, default: float | None = None) -> Callable[[FieldArrays], np.ndarray]:
    if default is None:
        return lambda f: f[key]
    return lambda f: limit_or_default(f[key], default)


@dataclasses.dataclass(frozen=True)
class Column:
    """One column of the parameter matrix: the kernel's name for it, what it is, how it is made
    (``None``: written by the table packing)."""

    name: str
    description: str
    derive: Callable[[FieldArrays], np.ndarray] | None


_TABLE = None  # offsets and lengths of the variant's tables in its row of the table matrix

#: The parameter matrix, column by column, in order.
PARAMETER_COLUMNS = (
    Column("MI", "inertial mass f m + n J / r^2 [kg]", lambda f: inertial_mass_kg(
        f["body.mass_kg"], f["body.rotating_mass_factor"], f["body.wheel_inertia_kg_m2"], f["body.wheel_count"],
        f["body.wheel_radius_m"])),
    Column("M", "mass [kg]", _field("body.mass_kg")),
    Column("CDA", "drag area Cd A [m^2]", lambda f: _road_load_form(f, 2)),
    Column("CR0", "rolling coefficient Cr0", lambda f: _road_load_form(f, 0)),
    Column("CR1", "speed part of the rolling coefficient Cr1 [s/m]", lambda f: _road_load_form(f, 1)),
    Column("RHO", "air density [kg/m^3]", _field("ambient.air_density_kg_per_m3")),
    Column("WIND", "head wind [m/s]", _field("ambient.wind_speed_m_per_s")),
    Column("G", "gravity [m/s^2]", _field("ambient.gravity_m_per_s2")),
    Column("FA", "extra force [N]", _field("body.extra_force_n")),
    Column("RW", "wheel radius [m]", _field("body.wheel_radius_m")),
    Column("GR", "gear ratio", _field("transmission.gear_ratio")),
    Column("ETA_T", "transmission efficiency", _field("transmission.efficiency")),
    Column("RF", "largest regeneration share", _field("regen.max_fraction")),
    Column("RFADE", "regeneration fade speed [m/s]", _field("regen.fade_speed_m_per_s")),
    Column("PMAX", "peak motor power [W]", _field("motor.max_power_w")),
    Column("TMAX", "peak motor torque [N m]", _field("motor.max_torque_n_m")),
    Column("WMAX", "top motor speed [rad/s]", _field("motor.max_speed_rad_per_s")),
    Column("PREG", "peak regeneration power [W]", lambda f: limit_or_default(f["motor.max_regen_power_w"],
                                                                             f["motor.max_power_w"])),
    Column("TREG", "peak regeneration torque [N m]", lambda f: limit_or_default(f["motor.max_regen_torque_n_m"],
                                                                                f["motor.max_torque_n_m"])),
    Column("ESCALE", "efficiency scale", _field("motor.efficiency_scale")),
    Column("ETA_C", "converter efficiency", _field("motor.converter_efficiency")),
    Column("MTYPE", "motor type code (MOTOR_TYPE_CODES)", _field("motor.type")),
    Column("ECONST", "constant motor efficiency", _field("motor.efficiency", 1.0)),
    Column("KM", "PMDC motor constant [V s/rad]", _field("motor.motor_constant_v_s_per_rad", 1.0)),
    Column("RA", "PMDC armature resistance [ohm]", _field("motor.armature_resistance_ohm", 0.0)),
    Column("AUX", "auxiliary load [W]", _field("auxiliary.power_w")),
    Column("QAS", "charge capacity [A s]", lambda f: f["battery.capacity_ah"] * 3600.0),
    Column("SOC0", "start SOC", _field("battery.initial_soc")),
    Column("PDIS", "discharge power limit [W]", _field("battery.max_discharge_power_w", np.inf)),
    Column("PCHG", "charge power limit [W]", _field("battery.max_charge_power_w", np.inf)),
    Column("SOCMIN", "lowest usable SOC", _field("battery.soc_min")),
    Column("SOCMAX", "highest usable SOC", _field("battery.soc_max")),
    *(Column(name, "table layout", _TABLE) for name in (
        "PF_X", "PF_Y", "PF_N", "ST_W", "ST_NW", "ST_T", "ST_NT", "ST_E", "OC_X", "OC_Y", "OC_N", "RS_X", "RS_Y", "RS_N")),
    Column("RDEC", "blending deceleration [m/s^2]", _field("regen.max_deceleration_m_per_s2", np.inf)),
    Column("KC", "copper loss [W/(N m)^2]", _field("motor.copper_loss_w_per_n2_m2", 0.0)),
    Column("KI", "iron loss [W/(rad/s)]", _field("motor.iron_loss_w_per_rad_per_s", 0.0)),
    Column("KW", "windage loss [W/(rad/s)^3]", _field("motor.windage_loss_w_per_rad3_per_s3", 0.0)),
    Column("C0", "constant motor loss [W]", _field("motor.constant_loss_w", 0.0)),
    # -- gearbox: number of gears, shift rule, the gears' tables (ratios, efficiencies, shift speeds)
    Column("NG", "number of gears", _field("transmission.gear_count")),
    Column("SHIFT", "shift rule code (SHIFT_RULE_CODES)", _field("transmission.shift_rule")),
    *(Column(name, "table layout", _TABLE) for name in ("GB_R", "GB_E", "GB_U", "GB_D")),
    # -- traction: grip of the driven axle, mu N = TR_S cos(a) - TR_K (m a + m g sin(a)) [N] with
    # -- TR_S = mu s m g and TR_K = mu k h / L ([performance]; TR_S = inf, no limit, without the table)
    Column("TR_S", "grip of the driven axle at rest on the flat, mu s m g [N] (inf: no traction limit)",
           lambda f: np.where(np.isnan(f["performance.tyre_friction_coefficient"]), np.inf,
                              f["performance.tyre_friction_coefficient"] * _driven_axle_share(f) * f["body.mass_kg"]
                              * f["ambient.gravity_m_per_s2"])),
    Column("TR_K", "load transfer off the driven axle times mu, mu k h / L (k: +1 front, -1 rear, 0 all)",
           lambda f: f["performance.tyre_friction_coefficient"] * _load_transfer_sign(f) * f["performance.cg_height_m"]
           / f["performance.wheelbase_m"]),
)
# -- thermal models (cabin and HVAC, pack temperature, the cold car): appended columns --------------


def _pack_kwh(f: FieldArrays) -> np.ndarray:
    return f["battery.capacity_ah"] * f["battery.mid_emf_v"] / 1000.0


def _density_times_temperature(f: FieldArrays) -> np.ndarray:
    """rho T of the density in effect (0 where the file gives the density: it is then held)."""
    t_file = np.where(np.isnan(f["ambient.temperature_k"]), run_ambient_temperature_k(), f["ambient.temperature_k"])
    return np.where(f["ambient.density_given"] > 0.0, 0.0, f["ambient.air_density_kg_per_m3"] * t_file)


def _on(key: str) -> Callable[[FieldArrays], np.ndarray]:
    return lambda f: f[key] + 0.0


def _pack_default(key: str, per_kwh: float) -> Callable[[FieldArrays], np.ndarray]:
    return lambda f: limit_or_default(f[key], per_kwh * _pack_kwh(f))


def _charge_reference_w(f: FieldArrays) -> np.ndarray:
    regen = limit_or_default(f["motor.max_regen_power_w"], f["motor.max_power_w"])
    return limit_or_default(f["pack_thermal.max_charge_power_w"], limit_or_default(f["battery.max_charge_power_w"], regen))


def _cabin_start_k(f: FieldArrays) -> np.ndarray:
    """Fixed start temperature of the cabin (NaN: ambient plus the offset at the start)."""
    return np.where(f["cabin.start"] == 1.0, f["hvac.set_point_k"], f["cabin.initial_temperature_k"])


_THERMAL_COLUMNS = (
    Column("TAMB", "ambient temperature of runs over cycles without one [K]",
           lambda f: np.where(np.isnan(f["ambient.temperature_k"]), run_ambient_temperature_k(), f["ambient.temperature_k"])),
    Column("RHOT", "air density times its temperature (0: given, held) [kg K/m^3]", _density_times_temperature),
    Column("TH_ON", "1: some thermal model is on", lambda f: np.maximum(np.maximum(f["has.cabin"], f["has.pack_thermal"]),
                                                                         f["has.warm_up"])),
    Column("CAB_ON", "1: a cabin", _on("has.cabin")),
    Column("CAB_C", "cabin heat capacity [J/K]", _field("cabin.heat_capacity_j_per_k", 1.0)),
    Column("CAB_G", "cabin conductance to ambient, shell and fresh air [W/K]", lambda f: limit_or_default(
        f["cabin.conductance_w_per_k"] + SPECIFIC_HEAT_AIR_J_PER_KG_K * f["cabin.ventilation_kg_per_s"], 0.0)),
    Column("CAB_Q", "solar and occupant heat into the cabin [W]",
           lambda f: limit_or_default(f["cabin.solar_load_w"] + f["cabin.occupant_load_w"], 0.0)),
    Column("CAB_GV", "rise of the cabin conductance with speed [W/K/(m/s)]",
           _field("cabin.conductance_speed_w_per_k_per_m_per_s", 0.0)),
    Column("CAB_T0", "cabin start temperature (NaN: ambient + CAB_DT0) [K]", _cabin_start_k),
    Column("CAB_DT0", "cabin start above ambient [K]", _field("cabin.initial_offset_k", 0.0)),
    Column("HV_ON", "1: an HVAC", _on("has.hvac")),
    Column("HV_SET", "set point [K]", _field("hvac.set_point_k", 295.15)),
    Column("HV_DB", "half dead band [K]", _field("hvac.deadband_k", 0.0)),
    Column("HV_K", "controller gain [W/K]", _field("hvac.gain_w_per_k", 0.0)),
    Column("HV_HP", "1: heat pump", _field("hvac.heater", 0.0)),
    Column("HV_QMAX", "largest HVAC heat flow [W]", _field("hvac.max_heat_flow_w", 0.0)),
    Column("HV_PMAX", "largest HVAC electrical power [W]", _field("hvac.max_power_w", 0.0)),
    Column("HV_ETA", "PTC efficiency", _field("hvac.ptc_efficiency", 1.0)),
    Column("HV_HPF", "heat pump fraction of Carnot", _field("hvac.heat_pump_carnot_fraction", 1.0)),
    Column("HV_HPT", "heat pump lowest ambient [K]", _field("hvac.heat_pump_min_ambient_k", 0.0)),
    Column("HV_ACF", "A/C fraction of Carnot", _field("hvac.ac_carnot_fraction", 1.0)),
    Column("PK_ON", "1: pack temperature", _on("has.pack_thermal")),
    Column("PK_C", "pack heat capacity [J/K]", _pack_default("pack_thermal.heat_capacity_j_per_k",
                                                             PACK_HEAT_CAPACITY_J_PER_K_PER_KWH)),
    Column("PK_G", "pack conductance to ambient [W/K]", _pack_default("pack_thermal.conductance_w_per_k",
                                                                      PACK_CONDUCTANCE_W_PER_K_PER_KWH)),
    Column("PK_GC", "pack conductance to the cabin [W/K]", _pack_default("pack_thermal.cabin_conductance_w_per_k",
                                                                         PACK_CABIN_CONDUCTANCE_W_PER_K_PER_KWH)),
    Column("PK_T0", "pack start temperature (NaN: ambient + PK_DT0) [K]", _field("pack_thermal.initial_temperature_k")),
    Column("PK_DT0", "pack start above ambient [K]", _field("pack_thermal.initial_offset_k", 0.0)),
    Column("PK_B", "Arrhenius B of the resistance [K]", _field("pack_thermal.resistance_activation_temperature_k", 0.0)),
    Column("PK_TREF", "temperature of the battery's resistance [K]",
           _field("pack_thermal.resistance_reference_temperature_k", 298.15)),
    Column("PK_PCH", "charge limit of a warm pack [W]", _charge_reference_w),
    Column("PK_TZ", "no charge at or below [K]", _field("pack_thermal.charge_zero_temperature_k", 0.0)),
    Column("PK_TF", "full charge from [K]", _field("pack_thermal.charge_full_temperature_k", 1.0)),
    Column("PK_SOC", "charge taper from SOC", _field("pack_thermal.charge_taper_soc", 1.0)),
    Column("PK_HMAX", "pack heater power [W]", _field("pack_thermal.heater_max_power_w", 0.0)),
    Column("PK_HT", "pack heater target [K]", _field("pack_thermal.heater_target_temperature_k", 0.0)),
    Column("WU_ON", "1: the cold car (tyres, drivetrain)", _on("has.warm_up")),
    Column("WU_TREF", "reference temperature of the warm car [K]", _field("warm_up.reference_temperature_k", 293.15)),
    Column("WU_KT", "rolling resistance per kelvin [1/K]",
           _field("warm_up.rolling_resistance_temperature_coefficient_per_k", 0.0)),
    Column("WU_KW", "cold road: rolling resistance per kelvin of ambient below the reference [1/K]",
           _field("warm_up.cold_road_coefficient_per_k", 0.0)),
    Column("WU_RT", "warm tyre rise [K]", _field("warm_up.tyre_warm_rise_k", 0.0)),
    Column("WU_S", "viscous share of the drivetrain loss", _field("warm_up.drivetrain_viscous_share", 0.0)),
    Column("WU_B", "oil viscosity coefficient [1/K]", _field("warm_up.oil_viscosity_coefficient_per_k", 0.0)),
    Column("WU_RO", "warm oil rise [K]", _field("warm_up.oil_warm_rise_k", 0.0)),
    Column("WU_L", "warm-up distance [m]", _field("warm_up.warm_up_distance_m", 1.0)),
)
PARAMETER_COLUMNS = PARAMETER_COLUMNS + _THERMAL_COLUMNS

#: Column name -> its number, for the kernel.
COLUMN_NUMBERS = MappingProxyType({c.name: i for i, c in enumerate(PARAMETER_COLUMNS)})
N_PARAMS = len(PARAMETER_COLUMNS)
_N = COLUMN_NUMBERS

#: Parameters that a batch may vary, as ``'section.key'``: each is a declared field that the
#: columns above are made from.
VARIABLE_PARAMETERS = (
    "body.mass_kg", "body.drag_coefficient", "body.frontal_area_m2", "body.rolling_resistance_coefficient",
    "body.rolling_resistance_speed_coefficient_s_per_m", "body.rotating_mass_factor", "body.wheel_inertia_kg_m2",
    "body.wheel_radius_m", "body.extra_force_n", "road_load.a_n", "road_load.b_n_per_m_per_s",
    "road_load.c_n_per_m2_per_s2", "transmission.gear_ratio", "transmission.efficiency", "motor.max_power_w",
    "motor.max_torque_n_m", "motor.max_speed_rad_per_s", "motor.efficiency_scale", "motor.converter_efficiency",
    "motor.copper_loss_w_per_n2_m2", "motor.iron_loss_w_per_rad_per_s", "motor.windage_loss_w_per_rad3_per_s3",
    "motor.constant_loss_w", "regen.max_fraction", "regen.fade_speed_m_per_s", "regen.max_deceleration_m_per_s2",
    "battery.capacity_ah", "battery.initial_soc", "auxiliary.power_w", "ambient.air_density_kg_per_m3",
    "ambient.wind_speed_m_per_s",
    # thermal models (each needs its table in the base vehicle)
    "ambient.temperature_k", "cabin.heat_capacity_j_per_k", "cabin.conductance_w_per_k", "cabin.ventilation_kg_per_s",
    "cabin.solar_load_w", "cabin.occupant_load_w", "cabin.initial_offset_k", "hvac.heater", "hvac.set_point_k",
    "hvac.deadband_k", "hvac.gain_w_per_k", "hvac.max_heat_flow_w", "hvac.max_power_w", "hvac.ptc_efficiency",
    "hvac.heat_pump_carnot_fraction", "hvac.heat_pump_min_ambient_k", "hvac.ac_carnot_fraction",
    "pack_thermal.heat_capacity_j_per_k", "pack_thermal.conductance_w_per_k", "pack_thermal.cabin_conductance_w_per_k",
    "pack_thermal.initial_offset_k", "pack_thermal.resistance_activation_temperature_k",
    "pack_thermal.max_charge_power_w", "pack_thermal.charge_zero_temperature_k",
    "pack_thermal.charge_full_temperature_k", "pack_thermal.charge_taper_soc", "pack_thermal.heater_max_power_w",
    "pack_thermal.heater_target_temperature_k", "warm_up.reference_temperature_k",
    "warm_up.rolling_resistance_temperature_coefficient_per_k", "warm_up.tyre_warm_rise_k",
    "warm_up.drivetrain_viscous_share", "warm_up.oil_viscosity_coefficient_per_k", "warm_up.oil_warm_rise_k",
    "warm_up.warm_up_distance_m", "cabin.conductance_speed_w_per_k_per_m_per_s", "warm_up.cold_road_coefficient_per_k",
)


def variable_parameters_text() -> str:
    """:data:`VARIABLE_PARAMETERS` grouped by section for a one-line message:
    ``body.(mass_kg, drag_coefficient, ...), road_load.(a_n, ...), ...``."""
    groups: dict[str, list[str]] = {}
    for key in VARIABLE_PARAMETERS:
        section, _, field = key.partition(".")
        groups.setdefault(section, []).append(field)
    return ", ".join(f"{section}.({', '.join(fields)})" for section, fields in groups.items())
#: Variable choice parameters: a batch gives the number of the choice (or, in Python, its name).
VARIABLE_CHOICES = MappingProxyType({"hvac.heater": HEATERS})
_LOSS_MODEL_KEYS = ("motor.copper_loss_w_per_n2_m2", "motor.iron_loss_w_per_rad_per_s",
                    "motor.windage_loss_w_per_rad3_per_s3", "motor.constant_loss_w")
_BODY_AERO_KEYS = ("body.drag_coefficient", "body.frontal_area_m2", "body.rolling_resistance_coefficient")
_GEARBOX_KEYS = ("transmission.gear_ratio", "transmission.efficiency")  # of a fixed reduction only


def _declaration(key: str) -> dict:
    section, _, name = key.partition(".")
    return next(f.metadata["tractive"] for f in dataclasses.fields(SECTIONS[section]) if f.name == name)


for _key in VARIABLE_PARAMETERS:  # every variable parameter is a declared field (checked at import)
    if _key not in VARIABLE_CHOICES:
        _declaration(_key)


def file_value(key: str, value: float):
    """A variation's value as the vehicle file writes it (the name of a choice given by its number)."""
    return VARIABLE_CHOICES[key][int(value)] if key in VARIABLE_CHOICES else value


@dataclasses.dataclass(frozen=True)
class VariantArrays:
    """Vehicle variants as the kernel's arrays: a parameter matrix and a table matrix.

    Row ``j`` of ``tables`` holds variant ``j``'s motor map and OCV and resistance tables end to
    end; their offsets and lengths are columns of ``params``.
    """

    params: np.ndarray
    tables: np.ndarray

    @property
    def n(self) -> int:
        return self.params.shape[0]


def _matrix(fields: FieldArrays) -> np.ndarray:
    values = [0.0 if column.derive is None else column.derive(fields) for column in PARAMETER_COLUMNS]
    if fields.scalar:
        return np.array([values], dtype=float)
    params = np.empty((fields.n, N_PARAMS))
    for i, value in enumerate(values):
        params[:, i] = value
    return params


def _vehicle_tables(v: Vehicle) -> dict:
    """The tables of one vehicle (placeholders where its models need none)."""
    m, b = v.motor, v.battery
    one = np.array([0.0, 1.0])
    return {
        "pf_x": np.asarray(m.power_fraction) if m.type == "power_fraction_map" else one,
        "pf_y": np.asarray(m.efficiency_by_power_fraction) if m.type == "power_fraction_map" else np.ones(2),
        "st_w": np.asarray(m.map_speed_rad_per_s) if m.type == "speed_torque_map" else one,
        "st_t": np.asarray(m.map_torque_n_m) if m.type == "speed_torque_map" else one,
        "st_e": np.asarray(m.map_efficiency) if m.type == "speed_torque_map" else np.ones((2, 2)),
        "oc_x": one if b.emf_v is not None else np.asarray(b.ocv_soc),
        "oc_y": np.full(2, b.emf_v) if b.emf_v is not None else np.asarray(b.ocv_v),
        "rs_x": one if b.internal_resistance_ohm is not None else np.asarray(b.resistance_soc),
        "rs_y": np.full(2, b.internal_resistance_ohm) if b.internal_resistance_ohm is not None else np.asarray(b.resistance_ohm),
        **_gearbox_tables(v),
    }


def _gearbox_tables(v: Vehicle) -> dict:
    """The gears' ratios and efficiencies, and the shift speeds of the speed_thresholds rule (none else)."""
    tr = v.transmission
    thresholds = tr.rule == "speed_thresholds" and tr.gear_count > 1
    return {"gb_r": np.asarray(tr.ratios, dtype=float), "gb_e": np.asarray(tr.efficiencies, dtype=float),
            "gb_u": np.asarray(tr.upshift_speeds_m_per_s if thresholds else (), dtype=float),
            "gb_d": np.asarray(tr.downshift_speeds_m_per_s if thresholds else (), dtype=float)}


_TABLE_COLUMNS = (("PF_X", "pf_x"), ("PF_Y", "pf_y"), ("ST_W", "st_w"), ("ST_T", "st_t"), ("ST_E", "st_e"),
                  ("OC_X", "oc_x"), ("OC_Y", "oc_y"), ("RS_X", "rs_x"), ("RS_Y", "rs_y"))
_LENGTH_COLUMNS = (("PF_N", "pf_x"), ("ST_NW", "st_w"), ("ST_NT", "st_t"), ("OC_N", "oc_x"), ("RS_N", "rs_x"))
_TABLE_COLUMNS += (("GB_R", "gb_r"), ("GB_E", "gb_e"), ("GB_U", "gb_u"), ("GB_D", "gb_d"))  # gearbox (lengths: NG)


def _pack_tables(vehicles, params: np.ndarray) -> np.ndarray:
    """Lay every vehicle's tables end to end in one row each; write offsets and lengths to params."""
    per = [_vehicle_tables(v) for v in vehicles]
    width = {k: max(t[k].size for t in per) for k in per[0]}
    offsets, pos = {}, 0
    for _, key in _TABLE_COLUMNS:
        offsets[key] = pos
        pos += width[key]
    tab = np.zeros((len(vehicles), pos))
    for i, t in enumerate(per):
        for k, arr in t.items():
            flat = arr.ravel()
            tab[i, offsets[k]: offsets[k] + flat.size] = flat
        for col, key in _LENGTH_COLUMNS:
            params[i, _N[col]] = t[key].size
    for col, key in _TABLE_COLUMNS:
        params[:, _N[col]] = offsets[key]
    return tab


# One vehicle's arrays, kept while the vehicle lives: vehicles are immutable and packing is pure, so
# a vehicle run again (a cycle after another, a range estimate, a benchmark) is packed once.
_PACKED: dict[int, tuple[weakref.ref, VariantArrays]] = {}


def _packed_vehicle(vehicle: Vehicle) -> VariantArrays:
    key = id(vehicle)
    hit = _PACKED.get(key)
    if hit is None or hit[0]() is not vehicle:
        params = _matrix(FieldArrays.of([vehicle]))
        hit = (weakref.ref(vehicle, lambda _, k=key: _PACKED.pop(k, None)), VariantArrays(params, _pack_tables([vehicle], params)))
        _PACKED[key] = hit
        hit[1].params.flags.writeable = hit[1].tables.flags.writeable = False
    return VariantArrays(params=hit[1].params.copy(), tables=hit[1].tables)


def pack_variants(base, variations: dict | None = None, n: int | None = None) -> VariantArrays:
    """Parameter arrays for ``n`` variants of ``base`` (a Vehicle) or for a list of vehicles.

    ``variations`` maps ``'section.key'`` names (:data:`VARIABLE_PARAMETERS`) to arrays of one value
    per variant; each value is checked against the key's declared range and the rules between
    fields, and every column made from it (inertial mass, drag area, coast-down mapping) follows.
    """
    if isinstance(base, (list, tuple)):
        if variations:
            raise InvalidInputError("give either a list of vehicles or a base vehicle with variations, not both")
        if not base:
            raise InvalidInputError("no vehicles given")
        if len(base) == 1 and isinstance(base[0], Vehicle):
            return _packed_vehicle(base[0])  # its own copy of the parameter row: callers may set the start SOC
        params = _matrix(FieldArrays.of(list(base)))
        return VariantArrays(params=params, tables=_pack_tables(base, params))
    variations = dict(variations or {})
    sizes = {k: np.size(v) for k, v in variations.items()}
    if n is None:
        n = max(sizes.values()) if sizes else 1
    params = _matrix(_checked_fields(base, variations, n))
    table_row = _pack_tables([base], params[:1])  # one vehicle's tables: its layout in the first row, for all
    layout = [_N[c] for c, _ in _TABLE_COLUMNS + _LENGTH_COLUMNS]
    params[:, layout] = params[0, layout]
    return VariantArrays(params=params, tables=np.repeat(table_row, n, axis=0))


def validate_variations(base, variations: dict, n: int, *, first_variant: int = 0, variant_step: int = 1) -> None:
    """Check every value of every variation of ``base`` (ranges and the rules between fields).

    A message names value ``i`` as variant ``first_variant + i * variant_step``: a caller that checks
    a part of a larger design (a slice, or one axis of a grid) passes where the part sits in it."""
    _checked_fields(base, variations, n, number=lambda i: first_variant + i * variant_step)


def _checked_fields(base: Vehicle, variations: dict, n: int, number=lambda i: i) -> FieldArrays:
    """The base's fields for ``n`` variants with the variations, each checked (``number(i)``: the
    variant number that a message gives value ``i``)."""
    out = {}
    for key, values in variations.items():
        if key not in VARIABLE_PARAMETERS:
            raise InvalidInputError(f"{describe_value(key)} cannot be varied in a batch{suggest(key, VARIABLE_PARAMETERS)}; "
                                    f"allowed: {variable_parameters_text()}")
        if key.startswith("road_load.") and base.road_load is None:
            raise InvalidInputError(f"{key} needs a base vehicle with a [road_load] table")
        if key in _LOSS_MODEL_KEYS and base.motor.type != "loss_model":
            raise InvalidInputError(f"{key} can be varied only for a base vehicle whose motor.type is 'loss_model' "
                                    f"(this one: {base.motor.type!r})")
        if key in _BODY_AERO_KEYS and base.road_load is not None:
            raise InvalidInputError(f"{key} cannot be varied: the base vehicle uses coast-down coefficients")
        if key in _GEARBOX_KEYS and base.transmission.gear_count > 1:
            raise InvalidInputError(f"{key} cannot be varied for a base vehicle with a gearbox "
                                    f"({base.transmission.gear_count} gears); give a list of vehicles instead")
        if np.size(values) not in (1, n):
            raise InvalidInputError(f"variation {key!r} has {np.size(values)} values; every variation needs 1 or {n}")
        section = key.partition(".")[0]
        if section in ("cabin", "hvac", "pack_thermal", "warm_up") and getattr(base, section) is None:
            raise InvalidInputError(f"{key} can be varied only for a base vehicle with a [{section}] table")
        fixed = _fixed_start(base, key)
        if fixed:
            raise InvalidInputError(f"{key} can be varied only for a base vehicle whose {section} starts at the ambient "
                                    f"temperature (this one starts at {fixed})")
        if key in VARIABLE_CHOICES:
            out[key] = choice_codes(key, values, n, number=number)
            continue
        check_numbers(f"variation {key}", values, _declaration(key)["unit"])
        try:
            arr = np.broadcast_to(np.asarray(values, dtype=float), (n,)).copy()
        except (TypeError, ValueError):
            raise InvalidInputError(f"variation {key} must be numbers, got {values!r:.60}") from None
        meta = _declaration(key)
        bad = ~np.isfinite(arr)
        for bound, test in (("gt", np.less_equal), ("ge", np.less), ("lt", np.greater_equal), ("le", np.greater)):
            if meta[bound] is not None:
                bad |= test(arr, meta[bound])
        if bad.any():
            i = int(np.argmax(bad))
            allowed = describe_range(meta["gt"], meta["ge"], meta["lt"], meta["le"], meta["unit"])
            why = f" ({meta['reason']})" if meta.get("reason") else ""
            raise InvalidInputError(f"{key} = {arr[i]:g} (variant {number(i)}) is out of range; allowed: {allowed}{why}")
        out[key] = arr
    if "ambient.temperature_k" in out:
        # the density in effect follows a varied temperature as vehicle.params.air_density_kg_per_m3 has it
        a = base.ambient
        t = out["ambient.temperature_k"]
        out["ambient.air_density_kg_per_m3"] = (
            np.full(n, a.air_density_kg_per_m3) if a.air_density_kg_per_m3 is not None
            else (STANDARD_PRESSURE_PA if a.pressure_pa is None else a.pressure_pa) / (SPECIFIC_GAS_CONSTANT_AIR_J_PER_KG_K * t))
        if "ambient.air_density_kg_per_m3" in variations:
            raise InvalidInputError("vary ambient.air_density_kg_per_m3 or ambient.temperature_k, not both")
    elif "ambient.air_density_kg_per_m3" in out:
        if base.ambient.pressure_pa is not None:  # refused by Vehicle too: the density follows from both
            raise InvalidInputError(f"ambient.air_density_kg_per_m3 cannot be varied for a base vehicle that gives "
                                    f"ambient.pressure_pa = {base.ambient.pressure_pa:g} Pa (its density follows from "
                                    "temperature and pressure); vary ambient.temperature_k, or use a base without "
                                    "pressure_pa")
        out["ambient.density_given"] = np.ones(n)  # a density given is held, as in a vehicle file
    fields = FieldArrays.of([base]).with_variations(out, n)
    _check_thermal_rules(base, fields, number)
    if "motor.efficiency_scale" in out:
        check_efficiency_scale(out["motor.efficiency_scale"], base.motor.peak_efficiency)
    if "battery.initial_soc" in out:
        check_soc_in_window(out["battery.initial_soc"], base.battery.soc_min, base.battery.soc_max)
    return fields


def _fixed_start(base: Vehicle, key: str) -> str:
    """What fixes the start temperature of the cabin or pack where ``key`` is its offset above the
    ambient (which then has no effect); empty where it follows the ambient."""
    if key == "cabin.initial_offset_k":
        if base.cabin.initial_temperature_k is not None:
            return f"cabin.initial_temperature_k = {base.cabin.initial_temperature_k:g} K"
        if base.cabin.start != "ambient":
            return f"the set point, cabin.start = {base.cabin.start!r}"
    if key == "pack_thermal.initial_offset_k" and base.pack_thermal.initial_temperature_k is not None:
        return f"pack_thermal.initial_temperature_k = {base.pack_thermal.initial_temperature_k:g} K"
    return ""


def choice_codes(key: str, values, n: int, number=lambda i: i) -> np.ndarray:
    """A choice variation as the numbers of its choices (names or numbers given)."""
    choices = VARIABLE_CHOICES[key]
    raw = np.broadcast_to(np.asarray(values, dtype=object), (n,))
    codes = np.empty(n)
    for i, v in enumerate(raw):
        if isinstance(v, str) and v in choices:
            codes[i] = choices.index(v)
        elif not isinstance(v, (bool, np.bool_, str)) and isinstance(v, (int, float, np.integer, np.floating)) \
                and float(v) in range(len(choices)):
            codes[i] = float(v)
        else:
            allowed = ", ".join(f"{c!r} ({k})" for k, c in enumerate(choices))
            raise InvalidInputError(f"{key} = {v!r} (variant {number(i)}) is not known; allowed: {allowed}")
    return codes


def _check_thermal_rules(base: Vehicle, fields: FieldArrays, number=lambda i: i) -> None:
    """The rules between thermal fields that variations can break (vehicle.params's own checks)."""
    if base.hvac is not None:
        check_heat_pump_min_ambient(fields["hvac.heater"], fields["hvac.heat_pump_min_ambient_k"],
                                    fields["hvac.set_point_k"], fields["hvac.deadband_k"], number=number)
    if base.pack_thermal is not None:
        zero, full = fields["pack_thermal.charge_zero_temperature_k"], fields["pack_thermal.charge_full_temperature_k"]
        bad = ~(np.broadcast_to(zero, (fields.n,)) < np.broadcast_to(full, (fields.n,)))
        if bad.any():
            i = int(np.argmax(bad))
            raise InvalidInputError(f"pack_thermal.charge_zero_temperature_k = {np.broadcast_to(zero, (fields.n,))[i]:g} K "
                                    f"(variant {number(i)}) must be below pack_thermal.charge_full_temperature_k = "
                                    f"{np.broadcast_to(full, (fields.n,))[i]:g} K")
