"""Filter tuning: process and sensor noise of the estimator, with defaults per system.

Tuning is not hardware: a :class:`~kitewind.data_formats.systems.System` says what the kite
is, a :class:`Tuning` how much the filter trusts its model and each sensor. Defaults exist
per system preset (:data:`PRESETS`), and a system that is no preset gets its topology's
(:func:`default_tuning`); a user gives a YAML/JSON file with the keys of
:class:`Tuning` (``kitewind estimate --tuning FILE``) or keyword overrides.

Keys
----
Process noise (square roots per step at ``rate``; random walks scale with ``sqrt(rate /
filter rate)``, the white acceleration noise with the inverse): ``position`` [m],
``velocity`` [m/s], ``acceleration`` [m/s^2], ``wind`` [m/s], ``c_L``, ``c_D`` [-], ``c_u``
[rad], ``shear_exponent`` [-], ``veer`` [rad/m], ``airspeed_scale`` [-], ``c_L_depower``,
``c_D_depower`` [-], ``line_turn`` [rad], ``steering_offset`` [-], ``gravity_roll`` [-],
``radial_speed_offset`` [m/s].

Sensor noise (standard deviations, SI, angles in rad): ``tether_length`` [m],
``tether_angle`` [rad], ``tether_force`` [N], ``tether_reelout_speed`` [m/s],
``acceleration`` [m/s^2], ``airspeed_squared`` [m^2/s^2], ``gps_position`` [m],
``gps_velocity`` [m/s].
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml

from ..exceptions import ConfigurationError
from ..model import spec

if TYPE_CHECKING:
    from ..data_formats.systems import System

__all__ = ["DEFAULT_PROCESS_NOISE", "DEFAULT_SENSOR_NOISE", "PAPER_PROCESS_NOISE", "PRESETS",
           "SUSPENDED_CONTROL_UNIT_PRESET", "Tuning", "default_tuning", "load_tuning"]

#: Sensor standard deviations of the paper's table (SI units; angles in rad).
DEFAULT_SENSOR_NOISE: dict[str, float] = {
    "tether_length": 0.5,  # [m]
    "tether_angle": math.radians(0.5),  # [rad] elevation and azimuth
    "tether_force": 100.0,  # [N]
    "tether_reelout_speed": 0.05,  # [m/s] drum encoder (not in the paper's table)
    "acceleration": 1.0,  # [m/s^2]
    "airspeed_squared": 50.0,  # [m^2/s^2] |v_a|^2
    "gps_position": 3.0,  # [m]
    "gps_velocity": 1.0,  # [m/s]
}

#: Process-noise square roots per step at 100 Hz in the paper's table (for reproduction:
#: ``Tuning(process_noise=PAPER_PROCESS_NOISE)``).
PAPER_PROCESS_NOISE: dict[str, float] = {
    "position": 0.0, "velocity": 0.1, "acceleration": 50.0, "wind": 2e-4,
    "c_L": 5e-4, "c_D": 1e-5, "c_u": 5e-5,
    "shear_exponent": 0.0, "veer": 0.0, "airspeed_scale": 0.0,
    "c_L_depower": 0.0, "c_D_depower": 0.0, "line_turn": 0.0, "steering_offset": 0.0,
    "gravity_roll": 0.0, "radial_speed_offset": 0.0,
}

#: kitewind's defaults: process-noise square roots per step at 100 Hz. Tuned on simulated
#: pumping flights (docs/validation.md). Against the paper's table: the acceleration and
#: velocity noise are 10x and 5x smaller (the model's one-step error is about 2 m/s^2 with
#: 5 % turbulence, so 50 m/s^2 leaves the dynamics almost unused and lets the velocity run
#: away), the wind 20x larger (the paper's 2e-4 cannot follow a 3 m/s step in minutes), c_L
#: 6x and c_D 30x larger (they must follow the depower changes of a pumping cycle).
DEFAULT_PROCESS_NOISE: dict[str, float] = {
    "position": 0.0,  # [m]
    "velocity": 0.02,  # [m/s]
    "acceleration": 5.0,  # [m/s^2]
    "wind": 4e-3,  # [m/s]
    "c_L": 3e-3,  # [-]
    "c_D": 3e-4,  # [-]
    "c_u": 5e-5,  # [rad]
    # shape of the wind profile (a random walk's spread after N steps is sqrt(N) times its
    # per-step value: 600 x in an hour at 100 Hz): the shear exponent steady over a cycle
    # (0.02 in two minutes) and free over an hour (docs/validation.md, the profile section);
    # the veer held over a flight
    "shear_exponent": 2e-4,  # [-]: 0.12 per hour at 100 Hz
    "veer": 2e-8,  # [rad/m]: 0.07 deg/100 m per hour
    "airspeed_scale": 2e-6,  # [-]: 0.0012 per hour
    # the depowered coefficients, as slow as the powered ones
    "c_L_depower": 3e-3,  # [-]
    "c_D_depower": 3e-4,  # [-]
    # what the quasi-static line misses (its dynamics, the drag coefficient): 0.3 deg per
    # square-root second
    "line_turn": 5e-4,  # [rad]
    # the kite's trim: steady over a flight
    "steering_offset": 5e-6,  # [-]: 0.003 per hour
    "gravity_roll": 2e-5,  # [-]: 0.012 per hour
    # the wing's radial speed about the drum's: 0.5 m/s stationary over its 2-s time
    # (sigma sqrt(2 dt / tau) per step)
    "radial_speed_offset": 0.05,  # [m/s]
}


@dataclass(frozen=True)
class Tuning:
    """Process and sensor noise of the estimator.

    Parameters
    ----------
    process_noise : dict
        Square roots per step at ``rate``, keys of :data:`DEFAULT_PROCESS_NOISE`. [SI]
    sensor_noise : dict
        Standard deviations, keys of :data:`DEFAULT_SENSOR_NOISE`. [SI]
    rate : float
        Filter rate at which ``process_noise`` applies. [Hz]
    name : str
        Where the numbers come from.
    """

    process_noise: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_PROCESS_NOISE))
    sensor_noise: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_SENSOR_NOISE))
    rate: float = 100.0
    name: str = "default"

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str = "<dict>",
                  base: Tuning | None = None) -> Tuning:
        """Build a tuning from a mapping, over ``base`` (default: the defaults).

        Raises
        ------
        ConfigurationError
            On an unknown key or a non-finite or negative value.
        """
        base = base or cls()
        known = {"process_noise", "sensor_noise", "rate", "name"}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigurationError(f"{source}: unknown tuning key(s) {unknown}; known: "
                                     f"{sorted(known)}")
        out: dict[str, Any] = {"rate": float(data.get("rate", base.rate)),
                               "name": str(data.get("name", base.name))}
        for key, defaults in (("process_noise", DEFAULT_PROCESS_NOISE),
                              ("sensor_noise", DEFAULT_SENSOR_NOISE)):
            given = data.get(key) or {}
            if not isinstance(given, dict):
                raise ConfigurationError(f"{source}: {key} must be a mapping")
            bad = sorted(set(given) - set(defaults))
            if bad:
                raise ConfigurationError(
                    f"{source}: unknown {key} key(s) {bad}; known: {sorted(defaults)}")
            merged = {**getattr(base, key)}
            for k, v in given.items():
                try:
                    value = float(v)
                except (TypeError, ValueError):
                    raise ConfigurationError(f"{source}: {key}.{k} must be a number, "
                                             f"got {v!r}") from None
                if not math.isfinite(value) or value < 0:
                    raise ConfigurationError(f"{source}: {key}.{k} must be finite and >= 0")
                merged[k] = value
            out[key] = merged
        if not out["rate"] > 0:
            raise ConfigurationError(f"{source}: rate must be positive")
        return cls(**out)

    def replace(self, **changes: Any) -> Tuning:
        """Copy with some fields changed (dict fields merged over the current ones)."""
        merged = {k: ({**getattr(self, k), **v} if isinstance(v, dict) else v)
                  for k, v in changes.items()}
        return replace(self, **merged)

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (for the results summary)."""
        return {"name": self.name, "rate": self.rate,
                "process_noise": dict(self.process_noise),
                "sensor_noise": dict(self.sensor_noise)}

    def process_noise_sqrt(self, layout: spec.Layout, *, rate: float) -> np.ndarray:
        """Diagonal square root of the per-step process noise at filter ``rate``.

        A random walk keeps its variance per second, so its per-step root scales with
        ``sqrt(self.rate / rate)``; the acceleration is re-evaluated from the model every
        step, its noise is white, and a white acceleration keeps the velocity diffusion
        ``sigma_a^2 dt`` when ``sigma_a`` scales with ``sqrt(rate)``: the inverse factor.
        """
        walk = math.sqrt(self.rate / rate)
        diag = [self.process_noise[s.noise_key] * (walk if s.walk else 1.0 / walk)
                for s in layout.states]
        return np.diag(np.array(diag))

    def measurement_std(self) -> np.ndarray:
        """Sensor standard deviations in the model's channel order. [SI]"""
        return np.array([self.sensor_noise[c.noise_key] if c.noise_key else 0.0
                         for c in spec.CHANNELS])


#: Default tunings per system preset name.
PRESETS: dict[str, Tuning] = {
    "ek30": Tuning(name="ek30 (kitewind defaults, docs/validation.md)"),
    # The 2019 log's angles and distance come from the kite GPS, so their noise is GPS
    # position noise at 200-300 m range, not that of ground encoders. The real LEI kite
    # deforms and its 19 kg control unit swings below the wing (Schelbergen & Schmehl 2024),
    # which the point mass does not model: with the EK30 defaults (5 m/s^2) the filter
    # trusted the model too much and diverged on this flight; 20 m/s^2 and 0.05 m/s were the
    # best of a small grid (docs/validation.md).
    "kitepower-v3": Tuning(
        name="kitepower-v3 (GPS-derived angles, docs/validation.md)",
        sensor_noise={**DEFAULT_SENSOR_NOISE, "tether_length": 2.0, "tether_angle": 0.01,
                      "tether_force": 200.0, "acceleration": 2.0, "airspeed_squared": 50.0,
                      "gps_position": 3.0, "gps_velocity": 1.0},
        process_noise={**DEFAULT_PROCESS_NOISE, "acceleration": 20.0, "velocity": 0.05}),
}


#: The preset whose tuning a system that is no preset gets when it has a suspended control
#: unit (``kcu_mass > 0``): the Kitepower topology's logs take their angles and distance
#: from the kite's GPS, and the point mass does not model the unit swinging below the wing.
SUSPENDED_CONTROL_UNIT_PRESET = "kitepower-v3"


def default_tuning(system: System | str) -> Tuning:
    """The default tuning of a system.

    Parameters
    ----------
    system : System or str
        The system, or a preset name. A preset gets its own tuning; any other system the
        tuning of its topology: a system with a suspended control unit (``kcu_mass > 0``)
        the Kitepower preset's (:data:`SUSPENDED_CONTROL_UNIT_PRESET`), else kitewind's
        defaults. A system file that copies a preset under another name (the same kite
        with other masses, say) is tuned as the preset's topology, not as the EK30: by
        name alone it would get the EK30's tuning, 0.2 m/s further off on the simulated
        Kitepower topology (docs/validation.md, item 20).
    """
    name = system if isinstance(system, str) else str(system.name)
    if name in PRESETS:
        return PRESETS[name]
    if not isinstance(system, str) and system.kcu_mass > 0:
        base = PRESETS[SUSPENDED_CONTROL_UNIT_PRESET]
        return replace(base, name=f"{base.name}, for a system with a suspended control unit")
    return Tuning()


def load_tuning(path: str | Path, *, base: Tuning | None = None) -> Tuning:
    """Read a tuning YAML/JSON file (keys of :class:`Tuning`), over ``base``.

    Raises
    ------
    ConfigurationError
        If the file is missing, unreadable or holds invalid values.
    """
    path = Path(path)
    try:
        raw = path.read_text(encoding="utf-8")
        data = json.loads(raw) if path.suffix.lower() == ".json" else yaml.safe_load(raw)
    except FileNotFoundError:
        raise ConfigurationError(f"{path}: no such tuning file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, yaml.YAMLError) as exc:
        raise ConfigurationError(f"{path}: cannot read tuning file: {exc}") from exc
    if not isinstance(data, dict):
        raise ConfigurationError(f"{path}: a tuning file must hold a mapping")
    return Tuning.from_dict(data, source=str(path), base=base)
