import numpy as np
import pytest

from tractive.chain.batch import simulate_batch
from tractive.cycles import load_cycle
from tractive.chain.kernel import PARALLEL_MIN_VARIANTS
from tractive.errors import InfeasibleDemandError, InvalidInputError
from tractive.vehicle.presets import load_vehicle
from tractive.chain.simulate import simulate

BOLT = load_vehicle("chevrolet_bolt_2017")
KEYS = ("battery_terminal_energy_j", "battery_chemical_energy_j", "wheel_energy_positive_j", "wheel_energy_negative_j",
        "friction_brake_energy_j", "regen_energy_j", "soc_end", "distance_m")


def test_batch_equals_single_runs():
    n = PARALLEL_MIN_VARIANTS + 6  # large enough for the parallel kernel
    rng = np.random.default_rng(7)
    variations = {
        "body.mass_kg": rng.uniform(1400, 2400, n),
        "body.drag_coefficient": rng.uniform(0.22, 0.36, n),
        "transmission.gear_ratio": rng.uniform(7, 11, n),
        "motor.efficiency_scale": rng.uniform(0.95, 1.05, n),
        "auxiliary.power_w": rng.uniform(0, 2000, n),
        "battery.capacity_ah": rng.uniform(100, 250, n),
        "regen.max_fraction": rng.uniform(0.5, 1.0, n),
        "regen.max_deceleration_m_per_s2": rng.uniform(0.5, 3.0, n),
    }
    cycles = [load_cycle("udds"), load_cycle("us06")]
    table = simulate_batch(BOLT, cycles, variations).table
    assert len(table) == 2 * n
    for i in (0, 13, n - 1):
        vehicle = BOLT.replace(**{k: float(v[i]) for k, v in variations.items()})
        for cycle in cycles:
            single = simulate(vehicle, cycle, on_limit="continue").summary
            row = table[(table.variant == i) & (table.cycle == cycle.name)].iloc[0]
            for key in KEYS:
                # the same kernel on the same numbers: equal to the last bits
                assert row[key] == single[key], (i, cycle.name, key)
            assert row["consumption_wh_per_km"] == single["consumption_wh_per_km"], (i, cycle.name)


def test_a_list_of_vehicles_and_full_results():
    vehicles = [load_vehicle(n) for n in ("chevrolet_bolt_2017", "tesla_model_3_rwd_2022", "mercedes_c_class_paper")]
    r = simulate_batch(vehicles, load_cycle("wltc_class3b"), series_for=[2])
    assert list(r.table["variant"]) == [0, 1, 2]
    full = r.results[(2, "wltc_class3b")]
    single = simulate(vehicles[2], load_cycle("wltc_class3b"))
    np.testing.assert_array_equal(full.timeseries["soc"], single.timeseries["soc"])
    assert (r.table["energy_balance_residual_j"].abs() < 1e-9 * r.table["battery_chemical_energy_j"].abs().max()).all()


def test_chunks_do_not_change_the_answer():
    variations = {"body.mass_kg": np.linspace(1500, 2300, 50)}
    a = simulate_batch(BOLT, load_cycle("hwfet"), variations, chunk_size=7).table
    b = simulate_batch(BOLT, load_cycle("hwfet"), variations).table
    np.testing.assert_array_equal(a["battery_terminal_energy_j"], b["battery_terminal_energy_j"])


def test_limits_in_a_batch():
    weak = {"motor.max_power_w": np.array([30e3, 150e3])}
    grippy = BOLT.replace(**{"performance.tyre_friction_coefficient": 1.0})  # mu 0.8: held by grip at t = 50 s
    t = simulate_batch(grippy, load_cycle("us06"), weak).table
    assert list(t["status"]) == ["trace_miss", "ok"]
    with pytest.raises(InfeasibleDemandError, match="variant 0 on us06: the vehicle cannot follow"):
        simulate_batch(grippy, load_cycle("us06"), weak, on_limit="error")
    with pytest.raises(InfeasibleDemandError, match=r"variant 0 on us06: .* s; lower the demand$") as err:
        simulate_batch(grippy, load_cycle("us06"), weak, on_limit="error", limit_advice="; lower the demand")
    assert "on_limit" not in str(err.value)
    with pytest.raises(InvalidInputError, match="^limit_advice must be a string"):
        simulate_batch(grippy, load_cycle("us06"), weak, limit_advice=None)


def test_first_variant_numbers_the_messages_of_a_part_of_a_larger_design():
    """A caller running variants 40.. of its design passes first_variant=40: messages name them so,
    the table still counts from 0."""
    weak = {"motor.max_power_w": np.array([30e3, 150e3])}
    grippy = BOLT.replace(**{"performance.tyre_friction_coefficient": 1.0})
    with pytest.raises(InfeasibleDemandError, match="^variant 40 on us06: the vehicle cannot follow"):
        simulate_batch(grippy, load_cycle("us06"), weak, on_limit="error", first_variant=40)
    with pytest.raises(InvalidInputError, match=r"body.mass_kg = -1 \(variant 41\) is out of range"):
        simulate_batch(BOLT, load_cycle("hwfet"), {"body.mass_kg": [1500, -1]}, first_variant=40)
    assert list(simulate_batch(grippy, load_cycle("us06"), weak, first_variant=40).table["variant"]) == [0, 1]
    for bad in (-1, 1.5, True, "3"):
        with pytest.raises(InvalidInputError, match="^first_variant must be a whole number >= 0"):
            simulate_batch(BOLT, load_cycle("hwfet"), {"body.mass_kg": [1500]}, first_variant=bad)


@pytest.mark.parametrize("variations, message", [
    ({"body.mass_kg": [1500, -1]}, r"body.mass_kg = -1 \(variant 1\) is out of range; allowed: > 0 kg"),
    ({"body.mas_kg": [1500]}, "cannot be varied in a batch .did you mean 'body.mass_kg'"),
    ({"body.mass_kg": [1, 2], "auxiliary.power_w": [1, 2, 3]}, "has 2 values; every variation needs 1 or 3"),
    ({"motor.efficiency_scale": [1.2]}, "lifts the peak efficiency"),
    ({"body.mass_kg": [np.nan]}, "out of range"),
])
def test_bad_variations(variations, message):
    with pytest.raises(InvalidInputError, match=message):
        simulate_batch(BOLT, load_cycle("udds"), variations)


def test_loss_model_coefficients_vary_in_a_batch():
    motor = {"type": "loss_model", "max_power_w": 150e3, "max_torque_n_m": 360.0, "max_speed_rad_per_s": 1466.0,
             "copper_loss_w_per_n2_m2": 0.05, "iron_loss_w_per_rad_per_s": 0.6, "constant_loss_w": 100.0}
    base = BOLT.replace(motor=motor)
    variations = {"motor.copper_loss_w_per_n2_m2": [0.02, 0.1], "motor.windage_loss_w_per_rad3_per_s3": [0.0, 2e-7],
                  "motor.constant_loss_w": [0.0, 300.0]}
    table = simulate_batch(base, load_cycle("udds"), variations).table
    for i in range(2):
        single = simulate(base.replace(**{k: v[i] for k, v in variations.items()}), load_cycle("udds")).summary
        for key in KEYS:
            assert table.iloc[i][key] == single[key], (i, key)
    assert table.iloc[1]["motor_loss_j"] > table.iloc[0]["motor_loss_j"]
    with pytest.raises(InvalidInputError, match="only for a base vehicle whose motor.type is 'loss_model'"):
        simulate_batch(BOLT, load_cycle("udds"), {"motor.copper_loss_w_per_n2_m2": [0.1]})


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"variations": {"body.mass_kg": ["1500", "1600"]}}, "variation body.mass_kg must be numeric [kg], got text"),
    ({"variations": {"body.mass_kg": [True]}}, "got true/false values"),  # was a car of 1 kg
    ({"variations": {3: [1500]}}, "3 cannot be varied in a batch"),  # was a TypeError from difflib
    ({"series_for": [0.5]}, "series_for must be variant numbers (whole numbers)"),  # was variant 0
    ({"series_for": "0"}, "series_for must be variant numbers"),
    ({"progress": "no"}, "progress must be True or False"),
])
def test_bad_batch_arguments_are_one_line(kwargs, message):
    with pytest.raises(InvalidInputError) as err:
        simulate_batch(BOLT, load_cycle("udds").segment(0, 60), **kwargs)
    assert message in str(err.value)


@pytest.mark.parametrize(("vehicles", "cycles", "message"), [
    (BOLT, None, "cycles must be a DriveCycle or a list of them, got None"),
    (BOLT, "udds", "(load a built-in cycle or a CSV file with tractive.load_cycle)"),
    (None, load_cycle("udds"), "vehicles must be a Vehicle or a non-empty list of Vehicles, got None"),
])
def test_vehicles_and_cycles_that_are_neither_are_named(vehicles, cycles, message):
    with pytest.raises(InvalidInputError) as err:  # None was a TypeError from inside list()
        simulate_batch(vehicles, cycles)
    assert message in str(err.value)


def test_numpy_whole_numbers_and_one_variant_number_are_taken():
    cycle = load_cycle("udds").segment(0, 60)
    one = simulate_batch(BOLT, cycle, {"body.mass_kg": [1500.0, 1600.0]}, chunk_size=np.int64(1), series_for=1)
    assert list(one.results) == [(1, cycle.name)] and len(one.table) == 2
    assert one.results[(1, cycle.name)].summary["battery_terminal_energy_j"] == one.table["battery_terminal_energy_j"][1]
    with pytest.raises(TypeError, match=r"'variation' \(did you mean 'variations'\?\)"):
        simulate_batch(BOLT, cycle, variation={"body.mass_kg": [1500.0]})


def test_efficiencies_of_the_parts_that_pass_power_on_are_above_one_half():
    """The reduction gear, the inverter and the PTC heater pass on well over half of their input; an
    efficiency at or below 0.5 (1e-9, a percentage read wrongly) is refused, in a vehicle and as a
    batch variation, with the reason; a value just above is a vehicle."""
    from tractive.vehicle.params import MIN_PART_EFFICIENCY, with_thermal_defaults

    thermal = with_thermal_defaults(BOLT)[0]
    for key in ("motor.converter_efficiency", "transmission.efficiency", "hvac.ptc_efficiency"):
        for bad in (1e-9, MIN_PART_EFFICIENCY):
            with pytest.raises(InvalidInputError, match=rf"{key} = {bad:g} is out of range; allowed: > 0\.5 and <= 1 "
                                                        r"\(a gear, inverter or resistive heater"):
                thermal.replace(**{key: bad})
        assert thermal.replace(**{key: 0.51}) is not None
        with pytest.raises(InvalidInputError, match=rf"{key} = 0\.2 \(variant 1\) is out of range; allowed: > 0\.5 and "
                                                    r"<= 1 \(a gear, inverter"):
            simulate_batch(thermal, load_cycle("udds"), {key: [0.9, 0.2]})
    with pytest.raises(InvalidInputError, match=r"gear_efficiencies\[0\] = 0\.3 is out of range"):
        BOLT.replace(transmission={"gear_ratios": [12.0, 7.0], "gear_efficiencies": [0.3, 0.97]})


# -- thermal variables: every one, at its bounds, equal to the single run of Vehicle.replace --------

from tractive.chain import pack  # noqa: E402
from tractive.vehicle.params import THERMAL_SECTIONS, with_thermal_defaults  # noqa: E402

#: The thermal variables of a batch: the ambient temperature and the keys of the four tables.
THERMAL_VARIABLES = tuple(k for k in pack.VARIABLE_PARAMETERS
                          if k == "ambient.temperature_k" or k.partition(".")[0] in THERMAL_SECTIONS)
#: Every thermal model on (a pack heater, the cold car), in the cold and in the heat.
THERMAL_BASE = with_thermal_defaults(BOLT)[0].replace(**{"pack_thermal.heater_max_power_w": 2000.0})
#: Bounds that a rule between fields narrows (charge_zero_temperature_k < charge_full_temperature_k at its default).
_RULE_BOUNDS = {"pack_thermal.charge_zero_temperature_k": (None, 283.0),
                "pack_thermal.charge_full_temperature_k": (263.5, None)}


def _same(batch_value, single_value) -> bool:
    """Equal to the last bit (a summary's None is the table's NaN)."""
    if single_value is None:
        return bool(np.isnan(batch_value))
    if isinstance(single_value, str):
        return batch_value == single_value
    return batch_value == single_value or (np.isnan(batch_value) and np.isnan(single_value))


def _bound_values(key: str) -> list:
    """Both ends of the key's declared range (the nearest number inside an open end) and a value between."""
    if key in pack.VARIABLE_CHOICES:
        return ["ptc", "heat_pump", 1, 0.0]  # names as text and numbers, as a batch takes them
    meta = pack._declaration(key)
    lo = meta["ge"] if meta["ge"] is not None else np.nextafter(meta["gt"], np.inf)
    hi = meta["le"] if meta["le"] is not None else np.nextafter(meta["lt"], -np.inf)
    rule_lo, rule_hi = _RULE_BOUNDS.get(key, (None, None))
    lo, hi = rule_lo if rule_lo is not None else lo, rule_hi if rule_hi is not None else hi
    return [lo, lo + (hi - lo) / 3.0, hi]


def test_the_ledger_uses_of_a_batch_row_are_summed_in_the_order_of_the_ledger():
    from tractive.chain.batch import _LEDGER_USES

    ledger = simulate(THERMAL_BASE, load_cycle("udds").segment(0, 60)).ledger
    assert _LEDGER_USES == tuple(e.key for e in ledger.entries if e.side == "use")


@pytest.mark.parametrize("ambient_k", [266.15, 308.15])
@pytest.mark.parametrize("key", THERMAL_VARIABLES)
def test_every_thermal_variable_at_its_bounds_equals_the_single_run_bit_for_bit(key, ambient_k):
    """Each thermal key of VARIABLE_PARAMETERS, at both ends of its range: every column of the batch
    row is the single run's summary of the variant made with Vehicle.replace, to the last bit (the
    balance residual was summed in another order, and differed in its last bits)."""
    base = THERMAL_BASE.replace(**{"ambient.temperature_k": ambient_k})
    cycle = load_cycle("udds")
    values = _bound_values(key)
    table = simulate_batch(base, cycle, {key: values}).table
    assert len(table) == len(values)
    for i, value in enumerate(values):
        file_value = pack.file_value(key, pack.choice_codes(key, [value], 1)[0]) if key in pack.VARIABLE_CHOICES \
            else value
        row = table.iloc[i]
        try:
            single = simulate(base.replace(**{key: file_value}), cycle, on_limit="continue").summary
        except InfeasibleDemandError:  # a demand no speed meets: the row says so, as documented
            assert row["status"] == "infeasible", (key, value)
            continue
        compared = [c for c in table.columns if c in single and c not in ("cycle",)]
        assert len(compared) >= 20
        for column in compared:
            assert _same(row[column], single[column]), (key, value, column, row[column], single[column])


@pytest.mark.parametrize("section", ["cabin", "pack_thermal"])
def test_an_offset_beside_a_start_temperature_is_refused_as_the_vehicle_refuses_it(section):
    """A base whose table gives initial_temperature_k refuses an initial_offset_k beside it
    (Vehicle.replace does); the batch took the varied offset and dropped it, every row the same."""
    base = THERMAL_BASE.replace(**{f"{section}.initial_temperature_k": 290.0})
    key = f"{section}.initial_offset_k"
    with pytest.raises(InvalidInputError, match="initial_temperature_k"):
        base.replace(**{key: 20.0})
    for values in ([0.0, 20.0], [0.0]):  # the offset does nothing there: not a variable of such a base at all
        with pytest.raises(InvalidInputError) as err:
            simulate_batch(base, load_cycle("udds"), {key: values})
        assert str(err.value) == (f"{key} can be varied only for a base vehicle whose {section} starts at the ambient "
                                  f"temperature (this one starts at {section}.initial_temperature_k = 290 K)")


def test_a_density_is_not_varied_beside_a_pressure_as_the_vehicle_refuses_it():
    """A base with temperature_k and pressure_pa takes its density from them: Vehicle.replace refuses
    a density beside them, and so does the batch (it held each varied density instead)."""
    base = BOLT.replace(**{"ambient.temperature_k": 266.15, "ambient.pressure_pa": 90000.0})
    with pytest.raises(InvalidInputError, match="not both"):
        base.replace(**{"ambient.air_density_kg_per_m3": 1.3})
    with pytest.raises(InvalidInputError, match=r"^ambient.air_density_kg_per_m3 cannot be varied for a base vehicle "
                                                r"that gives ambient.pressure_pa = 90000 Pa"):
        simulate_batch(base, load_cycle("udds"), {"ambient.air_density_kg_per_m3": [1.1, 1.3]})
    held = simulate_batch(BOLT, load_cycle("udds"), {"ambient.air_density_kg_per_m3": [1.3]}).table  # no pressure: held
    assert held["battery_terminal_energy_j"][0] == simulate(
        BOLT.replace(**{"ambient.air_density_kg_per_m3": 1.3}), load_cycle("udds")).summary["battery_terminal_energy_j"]


def test_batch_columns_are_the_columns_a_batch_table_has():
    """BATCH_COLUMNS names the summary columns of a batch table: every one of them is there (it listed a
    soc_start that no table had)."""
    from tractive.chain.batch import BATCH_COLUMNS
    from tractive.vehicle.params import with_thermal_defaults

    for base in (BOLT, with_thermal_defaults(BOLT)[0]):
        table = simulate_batch(base, load_cycle("udds"), {"body.mass_kg": [1600.0, 1700.0]}).table
        assert set(BATCH_COLUMNS) <= set(table.columns), set(BATCH_COLUMNS) - set(table.columns)
