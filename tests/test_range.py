import pytest

from tractive.cycles import load_cycle
from tractive.errors import InvalidInputError
from tractive.vehicle.presets import load_vehicle
from tractive.chain.range import estimate_range
from tractive.cycles import DriveCycle


@pytest.mark.parametrize("preset, cycle", [("nissan_leaf_24kwh_2016", "udds"), ("chevrolet_bolt_2017", "hwfet"),
                                           ("mini_cooper_se_hardtop_2_door_2022", "wltc_class3b")])
def test_range_uses_exactly_the_usable_energy(preset, cycle):
    r = estimate_range(load_vehicle(preset), load_cycle(cycle))
    s = r.summary
    # conservation: the chemical energy drawn from soc_max to soc_min is Q * integral E(soc) dsoc,
    # whatever the currents were; 1e-5 covers the 401-point quadrature of the usable energy
    assert s["energy_used_j"] == pytest.approx(s["usable_energy_j"], rel=1e-5)
    assert r.soc_trace["soc"].iloc[-1] >= load_vehicle(preset).battery.soc_min - 1e-9
    # the shortcut ignores the SOC-dependent voltage and resistance; on these packs it differs by
    # a few percent at most
    assert s["shortcut_range_km"] == pytest.approx(s["range_km"], rel=0.05)
    assert s["cycles_completed"] == int(s["range_m"] // load_cycle(cycle).distance_m)


def test_range_needs_net_consumption():
    import numpy as np

    downhill = DriveCycle("downhill", np.arange(0.0, 101.0), np.full(101, 15.0), grade_rad=np.full(101, -0.1))
    with pytest.raises(InvalidInputError, match="uses no net charge"):
        estimate_range(load_vehicle("chevrolet_bolt_2017"), downhill)


def test_every_key_of_a_range_summary_is_documented_and_every_documented_one_is_there():
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "simulation.md").read_text(encoding="utf-8")
    start = text.index("Its summary (`range.json`")
    part = text[start:text.index("\n\n", start)].split(":", 1)[1]
    r = estimate_range(load_vehicle("nissan_leaf_24kwh_2016"), load_cycle("udds"))
    assert set(r.summary) == set(re.findall(r"`([a-z][a-z0-9_]*)`", part))
    assert list(r.soc_trace.columns) == ["time_s", "distance_m", "soc"]
