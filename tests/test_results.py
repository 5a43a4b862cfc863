"""Results in a notebook: a short repr, an HTML summary, and figures returned without a folder."""

import sys

import pytest
from matplotlib.figure import Figure

import tractive
from tractive.output.figures.cycle import CYCLE_FIGURES


@pytest.fixture(scope="module")
def run():
    return tractive.simulate(tractive.load_vehicle("chevrolet_bolt_2017"), tractive.load_cycle("udds"))


def test_a_short_repr_and_an_html_summary(run):
    text = repr(run)
    assert text.startswith("SimulationResult('2017 Chevrolet Bolt on udds': samples 1,370")
    assert f"consumption {run.summary['consumption_wh_per_km']:.1f} Wh/km" in text
    assert len(text) < 300 and "\n" not in text  # not the whole DataFrame
    html = run._repr_html_()
    assert "<table>" in html and "consumption" in html and "battery_chemical_energy_j" in html
    paper = tractive.run_paper()
    assert repr(paper).startswith("DrivetrainResult('paper': samples 10,001, duration 100 s")


def test_plot_without_a_folder_returns_figures_and_leaves_the_backend(run, tmp_path):
    before = sys.modules.get("matplotlib.pyplot")
    backend = None if before is None else before.get_backend()
    figures = run.plot()
    assert list(figures) == [n.removesuffix(".png") for n in CYCLE_FIGURES]
    assert all(isinstance(f, Figure) for f in figures.values())
    assert figures["speed"].axes[0].get_title().endswith("speed trace")
    assert sys.modules.get("matplotlib.pyplot") is before  # pyplot not imported by the figures
    if before is not None:
        assert before.get_backend() == backend
    paper = tractive.run_paper().plot()
    assert "fig5_motor_controller_voltage" in paper and "road_load" in paper
    # with a folder: the files, as before
    written = run.plot(tmp_path)
    assert sorted(p.name for p in written) == sorted(CYCLE_FIGURES)


def test_vehicle_and_cycle_reprs():
    bolt = tractive.load_vehicle("chevrolet_bolt_2017")
    text = repr(bolt)
    assert text.startswith("Vehicle('2017 Chevrolet Bolt': 1757.77 kg, motor 150 kW") and "A h" in text
    assert len(text) < 200
    assert "<table>" in bolt._repr_html_() and "usable" in bolt._repr_html_()
    cycle = tractive.load_cycle("udds")
    assert "11.990 km" in cycle._repr_html_() and "level" in cycle._repr_html_()
    assert repr(cycle).startswith("DriveCycle(name='udds'")


def test_a_vehicle_repr_no_longer_decides_the_sweep_hash():
    """The sweep's vehicle hash reads every field, so two vehicles with one value apart differ."""
    from tractive.studies.sweep.run import _vehicle_text

    bolt = tractive.load_vehicle("chevrolet_bolt_2017")
    other = bolt.replace(**{"body.drag_coefficient": bolt.body.drag_coefficient + 1e-9})
    assert repr(bolt).split(",")[0] == repr(other).split(",")[0]
    assert _vehicle_text(bolt) != _vehicle_text(other)
    assert _vehicle_text(bolt).startswith("Vehicle(name='2017 Chevrolet Bolt', body=Body(mass_kg=")


def test_a_column_ledger_entry_or_summary_key_it_lacks_names_the_nearest(run):
    from tractive.output.results import UnknownKeyError

    for lookup, message in ((lambda: run.column("speed_kmh"), "no column 'speed_kmh' (did you mean 'speed_m_per_s'?)"),
                            (lambda: run.ledger["motor_losses_j"], "no ledger entry 'motor_losses_j' (did you mean "
                                                                  "'motor_loss_j'?)"),
                            (lambda: run.summary["consumption_wh_km"], "no summary key 'consumption_wh_km' (did you "
                                                                       "mean 'consumption_wh_per_km'?)")):
        with pytest.raises(UnknownKeyError) as err:  # a bare KeyError from pandas or the ledger before
            lookup()
        assert str(err.value).startswith(message) and "; there are: " in str(err.value)
        assert isinstance(err.value, KeyError) and isinstance(err.value, tractive.InvalidInputError)
    assert run.summary.get("nothing") is None and isinstance(run.summary, dict)
    assert run.column("soc")[0] == run.summary["soc_start"]


def test_every_result_kind_has_a_summary_that_names_a_missing_key():
    from tractive.chain.performance import run_performance
    from tractive.output.results import UnknownKeyError
    from tractive.studies.charge import charge, parse_charger

    bolt, udds = tractive.load_vehicle("chevrolet_bolt_2017"), tractive.load_cycle("udds")
    for summary, typo in ((tractive.estimate_range(bolt, udds).summary, "range"),
                          (run_performance(bolt).summary, "acceleration_0_100_s"),
                          (charge(bolt, 0.2, 0.8, parse_charger("dc:50")).summary, "duration"),
                          (tractive.run_paper().summary, "converter_gain")):
        with pytest.raises(UnknownKeyError, match=f"no summary key '{typo}' \\(did you mean"):
            summary[typo]
