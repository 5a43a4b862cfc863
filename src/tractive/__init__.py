"""tractive: electric-vehicle drivetrain energy simulation.

The most used names are importable from the package itself::

    import tractive
    result = tractive.run_paper()          # the paper's case, one call
    result.summary["converter_gain_mean"]
    result.save("out/paper")               # summary.json, timeseries.csv, figures

Physics lives in one module per component (:mod:`tractive.roadload`, :mod:`tractive.motor`,
:mod:`tractive.controller`, :mod:`tractive.battery`), composed by :mod:`tractive.drivetrain`.
"""

from __future__ import annotations

from .battery import Battery
from .controller import PIController
from .cycles import DriveCycle, list_cycles, load_cycle, read_cycle_csv
from .drivetrain import Drivetrain, simulate_drivetrain
from .errors import InfeasibleDemandError, InvalidInputError, TractiveError
from .motor import PMDCMotor
from .presets import list_presets, load_vehicle
from .profiles import BreakpointTable
from .range import estimate_range
from .results import DrivetrainResult, EnergyLedger
from .roadload import RoadLoadParameters
from .scenarios import get_scenario, list_scenarios, run_paper, run_scenario
from .simulate import simulate
from .vehicle import Vehicle, read_vehicle_toml

__version__ = "0.1.0"

__all__ = [
    "Battery",
    "BreakpointTable",
    "DriveCycle",
    "Drivetrain",
    "DrivetrainResult",
    "EnergyLedger",
    "InfeasibleDemandError",
    "InvalidInputError",
    "PIController",
    "PMDCMotor",
    "RoadLoadParameters",
    "TractiveError",
    "__version__",
    "get_scenario",
    "list_cycles",
    "list_scenarios",
    "load_cycle",
    "read_cycle_csv",
    "run_paper",
    "run_scenario",
    "simulate_drivetrain",
    "simulate",
    "estimate_range",
    "list_presets",
    "load_vehicle",
    "read_vehicle_toml",
    "Vehicle",
]
