"""Sensor setups of the paper: which measurements each one may use.

A setup names the measurements it may use; :func:`resolve_setup` intersects that with what a
log actually has, so a ``gps`` run on a log without GPS says so instead of failing. The
setup ``auto`` (the default) is the richest setup the log has sensors for
(:func:`choose_setup`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..exceptions import ConfigurationError
from ..model import spec

#: Setup name -> measurement channels it may use (paper, introduction), from the spec.
SETUPS: dict[str, tuple[str, ...]] = dict(spec.SETUPS)

#: The log variable each measurement channel is computed from (from the spec).
SOURCE_VARIABLE: dict[str, str] = {c.name: c.source for c in spec.CHANNELS}

#: The setup name that picks the richest setup a log has sensors for.
AUTO = "auto"


def choose_setup(available: set[str] | frozenset[str]) -> str:
    """The richest setup whose own sensors the log has.

    ``gps`` when the log has a GPS position or velocity, else ``airborne`` when it has a
    kite accelerometer or a pitot, else ``ground``. On every simulated log of
    docs/validation.md the richer setup is the more accurate one (the Kitepower topology's
    7 m/s flight: ground +0.62 … +0.74 m/s, gps −0.09 … +0.05), and on the 2019 Kitepower
    flight the two agree within 0.11 m/s.

    Parameters
    ----------
    available : set of str
        Log variables with at least one finite sample.
    """
    names = list(SETUPS)  # from the poorest to the richest
    for k in range(len(names) - 1, 0, -1):
        own = set(SETUPS[names[k]]) - set(SETUPS[names[k - 1]])
        if any(SOURCE_VARIABLE[c] in available for c in own):
            return names[k]
    return names[0]


@dataclass(frozen=True)
class SetupSelection:
    """A setup resolved against one log.

    Parameters
    ----------
    name : str
        Setup name (``ground``, ``airborne``, ``gps``).
    used : tuple of str
        Channels the setup names and the log has.
    missing : tuple of str
        Channels the setup names that the log lacks.
    """

    name: str
    used: tuple[str, ...]
    missing: tuple[str, ...]


def resolve_setup(name: str, available: set[str] | frozenset[str]) -> SetupSelection:
    """Intersect setup ``name`` with the variables a log has.

    Parameters
    ----------
    name : str
        One of :data:`SETUPS`, or ``auto`` (:func:`choose_setup`).
    available : set of str
        Log variables with at least one finite sample.

    Raises
    ------
    ConfigurationError
        If the setup is unknown or the log has neither tether angle.
    """
    if name == AUTO:
        name = choose_setup(available)
    if name not in SETUPS:
        raise ConfigurationError(f"unknown setup {name!r}; choose one of "
                                 f"{', '.join((AUTO, *SETUPS))}")
    used = tuple(c for c in SETUPS[name] if SOURCE_VARIABLE[c] in available)
    missing = tuple(c for c in SETUPS[name] if c not in used)
    if not any(c in used for c in ("tether_elevation", "tether_azimuth")):
        raise ConfigurationError(
            "the log has no tether angle measurements (tether_elevation, tether_azimuth): "
            "the estimator needs them in every setup"
        )
    return SetupSelection(name=name, used=used, missing=missing)
