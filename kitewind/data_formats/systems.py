"""Kite-system descriptions: masses, areas, tether, drum and sensor noise.

Presets ship as YAML files beside this module (``ek30``, ``kitepower-v3``); a user can pass
their own YAML or JSON file with the same keys. Unknown keys are an error (a typo must not
silently fall back to a default).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import yaml

from ..exceptions import ConfigurationError

_PRESET_DIR = Path(__file__).with_name("systems")

#: Measurement standard deviations of the paper's table (SI units; angles in rad).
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

#: Process-noise square roots per step at 100 Hz in the paper's table (for reference and
#: reproduction: ``System.replace(process_noise=PAPER_PROCESS_NOISE)``).
PAPER_PROCESS_NOISE: dict[str, float] = {
    "position": 0.0,  # [m]
    "velocity": 0.1,  # [m/s]
    "acceleration": 50.0,  # [m/s^2]
    "wind": 2e-4,  # [m/s]
    "c_L": 5e-4,  # [-]
    "c_D": 1e-5,  # [-]
    "c_u": 5e-5,  # [rad]
}

#: kitewind's defaults: process-noise square roots per step at ``process_noise_rate``.
#: Tuned on simulated pumping flights (docs/validation.md). Against the paper's table:
#: the acceleration and velocity noise are 10x and 5x smaller (the model's one-step error
#: is about 2 m/s^2 with 5 % turbulence, so 50 m/s^2 leaves the dynamics almost unused and
#: lets the velocity run away), the wind 20x larger (the paper's 2e-4 cannot follow a
#: 3 m/s step in minutes), c_L 6x and c_D 30x larger (they must follow the depower
#: changes of a pumping cycle).
DEFAULT_PROCESS_NOISE: dict[str, float] = {
    "position": 0.0,  # [m]
    "velocity": 0.02,  # [m/s]
    "acceleration": 5.0,  # [m/s^2]
    "wind": 4e-3,  # [m/s]
    "c_L": 3e-3,  # [-]
    "c_D": 3e-4,  # [-]
    "c_u": 5e-5,  # [rad]
}


@dataclass(frozen=True)
class System:
    """Physical description of a tethered-kite system.

    Parameters
    ----------
    name : str
        Preset or user name.
    kite_mass : float
        Mass of the kite including the airborne control unit. [kg]
    kite_area : float
        Aerodynamic reference area of the kite. [m^2]
    kite_volume : float
        Volume of air enclosed by the kite (adds ``rho V`` to the kinetic mass). [m^3]
    tether_diameter : float
        Effective tether diameter for drag. [m]
    tether_density : float
        Tether material density; mass per length is ``density * pi d^2 / 4``. [kg/m^3]
    tether_drag_coefficient : float
        Drag coefficient of the tether cross-section. [-]
    drum_radius : float
        Radius of the main drum. [m]
    drum_inertia : float
        Moment of inertia of the main drum and motor. [kg m^2]
    air_density : float
        Air density used by the model. [kg/m^3]
    lift_coefficient, drag_coefficient, roll_gain : float
        Initial guesses for ``c_L`` [-], ``c_D`` [-] and ``c_u`` [rad per unit steering].
    sensor_noise : dict
        Measurement standard deviations, keys of :data:`DEFAULT_SENSOR_NOISE`. [SI]
    process_noise : dict
        Process-noise square roots per step, keys of :data:`DEFAULT_PROCESS_NOISE`. [SI]
    process_noise_rate : float
        Filter rate at which ``process_noise`` applies. [Hz]
    line_count : int
        Number of tether lines at the ground (EK30: 3).
    description : str
        Where the numbers come from.
    """

    name: str = "custom"
    kite_mass: float = 6.0
    kite_area: float = 12.8
    kite_volume: float = 0.0
    tether_diameter: float = 0.009
    tether_density: float = 204.3
    tether_drag_coefficient: float = 1.2
    drum_radius: float = 0.2
    drum_inertia: float = 27.0
    air_density: float = 1.225
    lift_coefficient: float = 0.8
    drag_coefficient: float = 0.15
    roll_gain: float = 0.3
    sensor_noise: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_SENSOR_NOISE))
    process_noise: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_PROCESS_NOISE))
    process_noise_rate: float = 100.0
    line_count: int = 1
    description: str = ""

    @property
    def tether_mass_per_length(self) -> float:
        """Tether mass per unit length ``mu``. [kg/m]"""
        return self.tether_density * math.pi * self.tether_diameter**2 / 4.0

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form (for metadata records and JSON)."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, source: str = "<dict>") -> System:
        """Build a system from a mapping; unknown keys and bad values raise.

        Raises
        ------
        ConfigurationError
            On an unknown key, a non-numeric or non-positive physical value.
        """
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ConfigurationError(
                f"{source}: unknown system key(s) {unknown}; known keys: {sorted(known)}"
            )
        data = dict(data)
        for key, defaults in (("sensor_noise", DEFAULT_SENSOR_NOISE),
                              ("process_noise", DEFAULT_PROCESS_NOISE)):
            given = data.get(key) or {}
            bad = sorted(set(given) - set(defaults))
            if bad:
                raise ConfigurationError(
                    f"{source}: unknown {key} key(s) {bad}; known: {sorted(defaults)}"
                )
            data[key] = {**defaults, **{k: float(v) for k, v in given.items()}}
        system = cls(**data)
        for name in ("kite_mass", "kite_area", "tether_diameter", "tether_density",
                     "drum_radius", "drum_inertia", "air_density", "process_noise_rate"):
            value = getattr(system, name)
            if not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
                raise ConfigurationError(
                    f"{source}: {name} must be a positive number, got {value!r}")
        return system

    def replace(self, **changes: Any) -> System:
        """Return a copy with some fields changed."""
        return replace(self, **changes)


def list_presets() -> list[str]:
    """Names of the shipped system presets."""
    return sorted(p.stem for p in _PRESET_DIR.glob("*.yaml"))


def load_system(preset_or_path: str | Path) -> System:
    """Load a system preset by name, or a user's YAML/JSON system file.

    Parameters
    ----------
    preset_or_path : str or Path
        A preset name (see :func:`list_presets`) or a path to a ``.yaml``/``.yml``/``.json``.

    Raises
    ------
    ConfigurationError
        If the preset does not exist, the file cannot be parsed or holds invalid values.
    """
    text_name = str(preset_or_path)
    path = Path(preset_or_path)
    if not path.exists() and (_PRESET_DIR / f"{text_name}.yaml").exists():
        path = _PRESET_DIR / f"{text_name}.yaml"
    if not path.exists():
        raise ConfigurationError(
            f"no system preset or file {text_name!r}; presets: {', '.join(list_presets())}"
        )
    try:
        raw = path.read_text(encoding="utf-8")
        data = json.loads(raw) if path.suffix.lower() == ".json" else yaml.safe_load(raw)
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, yaml.YAMLError) as exc:
        raise ConfigurationError(f"{path}: cannot read system file: {exc}") from exc
    if not isinstance(data, dict):
        raise ConfigurationError(f"{path}: a system file must hold a mapping of keys to values")
    return System.from_dict(data, source=str(path))
