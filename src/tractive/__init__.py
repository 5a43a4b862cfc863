"""tractive: electric-vehicle drivetrain energy simulation."""

from __future__ import annotations

from .errors import InfeasibleDemandError, InvalidInputError, TractiveError

__version__ = "0.1.0"

__all__ = ["TractiveError", "InvalidInputError", "InfeasibleDemandError", "__version__"]
