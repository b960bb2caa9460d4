"""Exceptions and warnings raised by kitewind.

Errors a user can cause with a bad file or option derive from :class:`KitewindError`; the
CLI turns them into one line on stderr and exit code 1. Recoverable data problems (a gap, a
NaN run, a truncated file that was partly read) are reported with :class:`KitewindWarning`.
"""

from __future__ import annotations


class KitewindError(Exception):
    """Base class of every error kitewind raises on purpose."""


class FormatError(KitewindError, ValueError):
    """A file is not in the expected format (names the file, line or column)."""


class UnknownFormatError(FormatError):
    """No reader recognised a file; the message lists the formats tried."""


class MissingColumnError(FormatError, KeyError):
    """A required column or field is absent from a file."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ConfigurationError(KitewindError, ValueError):
    """An option, system file or scenario file is invalid."""


class EstimationError(KitewindError, RuntimeError):
    """The estimator cannot run on the given data (for example no flying part found)."""


class SimulationDiverged(KitewindError, RuntimeError):
    """A simulation left its physical envelope (the kite hit the ground, a line went slack,
    the state became non-finite).

    The rigid-body simulator sets ``raw`` to the raw table up to the failure (for diagnosis).
    """

    raw = None


class KitewindWarning(UserWarning):
    """A recoverable data problem: the result is still computed, with the problem stated."""


class UnitWarning(KitewindWarning):
    """A value range suggests wrong units (for example degrees where radians are expected)."""
