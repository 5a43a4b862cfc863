"""Exception types raised by tractive.

Every error the package raises on purpose derives from :class:`TractiveError`, so a caller (and
the command line) can tell a problem with the input or the physics from a bug.

- :class:`InvalidInputError`: a parameter, table, file or option is not acceptable. The message
  names the quantity, the value, its unit and what is allowed.
- :class:`InfeasibleDemandError`: the input is well-formed but asks for something the modelled
  hardware cannot do (for example more electrical power than the battery can transfer).
"""

from __future__ import annotations

__all__ = ["TractiveError", "InvalidInputError", "InfeasibleDemandError"]


class TractiveError(Exception):
    """Base class of every error raised on purpose by tractive."""

    #: Process exit status used by the command line for this kind of error.
    exit_code: int = 1


class InvalidInputError(TractiveError, ValueError):
    """A parameter, table, file or option is not acceptable."""

    exit_code = 2


class InfeasibleDemandError(TractiveError):
    """A well-formed demand that the modelled hardware cannot meet."""

    exit_code = 3
