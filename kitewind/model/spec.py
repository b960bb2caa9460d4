"""The estimator's state space as data: states, measurement channels and their layout.

Everything that depends on the order of the state or the measurement vector is generated
from the two tables below: the index constants the compiled kernels use (``I_*``, ``Z_*``),
the state and channel names, the results columns, the sensor setups, the noise keys, the
initial standard deviations and the bounds. Adding a state is one :class:`StateSpec` entry
plus the kernel lines that use it; adding a channel is one :class:`ChannelSpec` entry plus
its line in the measurement kernel.

Core and optional states
------------------------
The first :data:`N_CORE` states are always present, at fixed indices (compile-time constants
in the kernels). Optional states (the wind profile's shape and veer, the pitot scale) are
appended in table order only when a run needs them; their indices live in the parameter
vector (``P_I_*`` of :mod:`kitewind.model.pointmass`, ``-1`` when absent), so one compiled
kernel serves every layout. :class:`Layout` describes one run's state vector.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "CHANNELS", "CHANNEL_NAMES", "Layout", "N_CORE", "NZ", "OPTIONAL_STATES", "SETUPS",
    "STATES", "ChannelSpec", "StateSpec", "channel", "state",
]


@dataclass(frozen=True)
class StateSpec:
    """One scalar state.

    Parameters
    ----------
    name : str
        Name (results column; ``<name>_std`` is its standard deviation).
    unit : str
        SI unit of the state inside the filter.
    initial_std : float
        Default initial standard deviation. [unit]
    noise_key : str
        Key of the process-noise table (:mod:`kitewind.estimation.tuning`).
    lower, upper : float
        Box for the mean after each update (``nan``: unbounded). [unit]
    optional : bool
        Appended only when a run uses it (see :class:`Layout`).
    walk : bool
        True for a random walk (its per-step noise scales with ``sqrt(1/rate)``); False for
        white noise re-drawn every step (the acceleration).
    prior : float
        Start value of an optional state (the core states start from the start-up's
        estimate). [unit]
    description : str
        One line for the docs.
    """

    name: str
    unit: str
    initial_std: float
    noise_key: str
    lower: float = math.nan
    upper: float = math.nan
    optional: bool = False
    walk: bool = True
    prior: float = 0.0
    description: str = ""


@dataclass(frozen=True)
class ChannelSpec:
    """One measurement channel (a row of the model's full measurement vector).

    Parameters
    ----------
    name : str
        Channel name.
    unit : str
        Unit of the channel in the filter.
    source : str
        Log variable it is computed from (a :mod:`kitewind.nomenclature` name).
    transform : {"identity", "square"}
        How the log variable becomes the channel value.
    angle : bool
        Residuals are wrapped to ``(-pi, pi]``.
    noise_key : str
        Key of the sensor-noise table (:mod:`kitewind.estimation.tuning`).
    setups : tuple of str
        Sensor setups that may use the channel.
    description : str
        What the model predicts for it.
    noise_of : str
        For an auxiliary output (never measured): the channel whose model standard
        deviation it is (the filter adds it in quadrature to that channel's sensor noise).
    offset_of : str
        For an auxiliary output: the channel it corrects additively, evaluated once at the
        prior mean and applied to every sigma point (a correction the filter does not
        learn from).
    noise_scale_of : str
        For an auxiliary output: the channel whose sensor noise it multiplies (evaluated at
        the prior mean): a sensor whose noise, in the units of its reading, follows a state.
    """

    name: str
    unit: str
    source: str
    transform: str
    angle: bool
    noise_key: str
    setups: tuple[str, ...]
    description: str = ""
    noise_of: str = ""
    offset_of: str = ""
    noise_scale_of: str = ""


_G = ("ground", "airborne", "gps")
_A = ("airborne", "gps")
_P = ("gps",)

#: The states, core first (fixed indices), then the optional ones in their appended order.
STATES: tuple[StateSpec, ...] = (
    StateSpec("position_x", "m", 2.0, "position", description="kite position, ground frame x"),
    StateSpec("position_y", "m", 2.0, "position", description="kite position, ground frame y"),
    StateSpec("position_z", "m", 2.0, "position", description="kite position, ground frame z"),
    StateSpec("velocity_x", "m/s", 3.0, "velocity", lower=-120.0, upper=120.0,
              description="kite velocity x"),
    StateSpec("velocity_y", "m/s", 3.0, "velocity", lower=-120.0, upper=120.0,
              description="kite velocity y"),
    StateSpec("velocity_z", "m/s", 3.0, "velocity", lower=-120.0, upper=120.0,
              description="kite velocity z"),
    StateSpec("acceleration_x", "m/s^2", 5.0, "acceleration", walk=False,
              lower=-500.0, upper=500.0,
              description="kinematic kite acceleration x"),
    StateSpec("acceleration_y", "m/s^2", 5.0, "acceleration", walk=False,
              lower=-500.0, upper=500.0,
              description="kinematic kite acceleration y"),
    StateSpec("acceleration_z", "m/s^2", 5.0, "acceleration", walk=False,
              lower=-500.0, upper=500.0,
              description="kinematic kite acceleration z"),
    StateSpec("wind_x", "m/s", 3.0, "wind",
              description="horizontal wind at the kite (at the profile's reference height "
                          "when the profile states are on), ground frame x"),
    StateSpec("wind_y", "m/s", 3.0, "wind", description="same, ground frame y"),
    StateSpec("c_L", "-", 0.3, "c_L", lower=0.02, upper=3.0, description="lift coefficient"),
    StateSpec("c_D", "-", 0.05, "c_D", lower=0.005, upper=1.5,
              description="drag coefficient"),
    StateSpec("c_u", "rad", 0.2, "c_u", description="roll angle per unit steering input"),
    # optional states, appended in this order when used
    StateSpec("shear_exponent", "-", 0.1, "shear_exponent", lower=-0.2, upper=0.8,
              optional=True, prior=0.14,
              description="power-law shear exponent of the wind profile"),
    StateSpec("veer", "rad/m", math.radians(5.0) / 100.0, "veer",
              lower=-math.radians(60.0) / 100.0, upper=math.radians(60.0) / 100.0,
              optional=True,
              description="clockwise turn of the wind direction per metre of height"),
    StateSpec("airspeed_scale", "-", 0.2, "airspeed_scale", lower=0.4, upper=1.6,
              optional=True, prior=1.0, description="pitot reading over true airspeed"),
    StateSpec("c_L_depower", "-", 0.4, "c_L_depower", lower=-3.0, upper=1.0, optional=True,
              prior=-0.3,
              description="change of c_L from powered (depower input 0) to fully depowered "
                          "(1)"),
    StateSpec("c_D_depower", "-", 0.08, "c_D_depower", lower=-1.0, upper=1.0, optional=True,
              prior=-0.03,
              description="change of c_D from powered to fully depowered"),
    StateSpec("steering_offset", "-", 0.1, "steering_offset", lower=-0.5, upper=0.5,
              optional=True,
              description="steering input at which the kite flies straight (trim): the roll "
                          "is c_u (u - offset)"),
    StateSpec("gravity_roll", "-", 0.5, "gravity_roll", lower=-0.5, upper=1.5,
              optional=True, prior=0.5,
              description="fraction of the weight's component along the span that the "
                          "wing's passive roll in its bridle carries"),
    StateSpec("radial_speed_offset", "m/s", 0.5, "radial_speed_offset", lower=-5.0,
              upper=5.0, optional=True,
              description="the kite's speed away from the station minus the drum's reel-out "
                          "speed (the wing swinging about its suspended control unit, the "
                          "line's stretch and sag): a Gauss-Markov process of 2 s"),
    StateSpec("elevation_turn", "rad", math.radians(2.0), "line_turn",
              lower=-math.radians(25.0), upper=math.radians(25.0), optional=True,
              description="elevation of the line at the ground minus the chord's"),
    StateSpec("azimuth_turn", "rad", math.radians(2.0), "line_turn",
              lower=-math.radians(25.0), upper=math.radians(25.0), optional=True,
              description="azimuth of the line at the ground minus the chord's"),
)

#: Number of core states (always present, fixed indices).
N_CORE: int = sum(not s.optional for s in STATES)
#: Names of the optional states, in appended order.
OPTIONAL_STATES: tuple[str, ...] = tuple(s.name for s in STATES if s.optional)

#: The measurement channels, in the order of the model's full measurement vector.
CHANNELS: tuple[ChannelSpec, ...] = (
    ChannelSpec("tether_length", "m", "tether_length", "identity", False, "tether_length", _G,
                "|x|, the kite's distance (reel-speed mode makes it an input)"),
    ChannelSpec("tether_elevation", "rad", "tether_elevation", "identity", True,
                "tether_angle", _G, "elevation of the line at the ground (chord or sagged)"),
    ChannelSpec("tether_azimuth", "rad", "tether_azimuth", "identity", True, "tether_angle",
                _G, "azimuth of the line at the ground"),
    ChannelSpec("tether_force", "N", "tether_force", "identity", False, "tether_force", _G,
                "tension at the ground station"),
    ChannelSpec("acceleration_x", "m/s^2", "acceleration_x", "identity", False,
                "acceleration", _A, "kinematic acceleration x"),
    ChannelSpec("acceleration_y", "m/s^2", "acceleration_y", "identity", False,
                "acceleration", _A, "kinematic acceleration y"),
    ChannelSpec("acceleration_z", "m/s^2", "acceleration_z", "identity", False,
                "acceleration", _A, "kinematic acceleration z"),
    ChannelSpec("airspeed_squared", "m^2/s^2", "airspeed", "square", False, "airspeed_squared",
                _A, "pitot reading squared, (scale |w - v|)^2"),
    ChannelSpec("gps_position_x", "m", "gps_position_x", "identity", False, "gps_position",
                _P, "kite position x"),
    ChannelSpec("gps_position_y", "m", "gps_position_y", "identity", False, "gps_position",
                _P, "kite position y"),
    ChannelSpec("gps_position_z", "m", "gps_position_z", "identity", False, "gps_position",
                _P, "kite position z"),
    ChannelSpec("gps_velocity_x", "m/s", "gps_velocity_x", "identity", False, "gps_velocity",
                _P, "kite velocity x"),
    ChannelSpec("gps_velocity_y", "m/s", "gps_velocity_y", "identity", False, "gps_velocity",
                _P, "kite velocity y"),
    ChannelSpec("gps_velocity_z", "m/s", "gps_velocity_z", "identity", False, "gps_velocity",
                _P, "kite velocity z"),
    ChannelSpec("tether_reelout_speed", "m/s", "tether_reelout_speed", "identity", False,
                "tether_reelout_speed", _G, "radial kite speed r . v"),
    # auxiliary outputs: the line model's own uncertainty of the ground angles (a fraction of
    # the modelled sag), never measured
    ChannelSpec("tether_elevation_model_std", "rad", "", "identity", False, "", (),
                "model standard deviation of the elevation", noise_of="tether_elevation"),
    ChannelSpec("tether_azimuth_model_std", "rad", "", "identity", False, "", (),
                "model standard deviation of the azimuth", noise_of="tether_azimuth"),
    # auxiliary outputs: the line model's turn of the ground angles from the chord, for the
    # filter to apply at the prior mean (frozen line model)
    ChannelSpec("tether_elevation_sag", "rad", "", "identity", False, "", (),
                "line elevation at the ground minus the chord's", offset_of="tether_elevation"),
    ChannelSpec("tether_azimuth_sag", "rad", "", "identity", False, "", (),
                "line azimuth at the ground minus the chord's", offset_of="tether_azimuth"),
    # auxiliary output: what the point mass misses of the ground force (a share of the
    # weight the line carries), never measured
    ChannelSpec("tether_force_model_std", "N", "", "identity", False, "", (),
                "model standard deviation of the ground force", noise_of="tether_force"),
    # auxiliary output: the pitot's noise follows its scale (the reading's fluctuations are
    # the flow's at the probe, in the reading's units), never measured
    ChannelSpec("airspeed_squared_noise_scale", "-", "", "identity", False, "", (),
                "factor on the pitot's noise: the scale squared",
                noise_scale_of="airspeed_squared"),
)

#: Channel names in measurement-vector order.
CHANNEL_NAMES: tuple[str, ...] = tuple(c.name for c in CHANNELS)
#: Size of the full measurement vector.
NZ: int = len(CHANNELS)
#: Setup -> channels it may use (paper, introduction), in measurement-vector order.
SETUPS: dict[str, tuple[str, ...]] = {
    s: tuple(c.name for c in CHANNELS if s in c.setups) for s in _G
}

_STATE_INDEX = {s.name: i for i, s in enumerate(STATES)}
_CHANNEL_INDEX = {c.name: i for i, c in enumerate(CHANNELS)}


def state(name: str) -> StateSpec:
    """The spec of state ``name``. Raises KeyError for an unknown name."""
    return STATES[_STATE_INDEX[name]]


def channel(name: str) -> ChannelSpec:
    """The spec of channel ``name``. Raises KeyError for an unknown name."""
    return CHANNELS[_CHANNEL_INDEX[name]]


def core_index(name: str) -> int:
    """Fixed index of a core state."""
    i = _STATE_INDEX[name]
    if STATES[i].optional:
        raise KeyError(f"{name} is optional: its index depends on the layout")
    return i


def channel_index(name: str) -> int:
    """Index of a channel in the full measurement vector."""
    return _CHANNEL_INDEX[name]


def _span(first: str, count: int) -> slice:
    i = core_index(first)
    return slice(i, i + count)


# ---------------------------------------------------------------- generated constants
I_POSITION = _span("position_x", 3)
I_VELOCITY = _span("velocity_x", 3)
I_ACCELERATION = _span("acceleration_x", 3)
I_WIND = _span("wind_x", 2)
I_CL = core_index("c_L")
I_CD = core_index("c_D")
I_CU = core_index("c_u")

Z_LENGTH = channel_index("tether_length")
Z_ELEVATION = channel_index("tether_elevation")
Z_AZIMUTH = channel_index("tether_azimuth")
Z_FORCE = channel_index("tether_force")
Z_ACCELERATION = slice(channel_index("acceleration_x"), channel_index("acceleration_z") + 1)
Z_AIRSPEED_SQUARED = channel_index("airspeed_squared")
Z_GPS_POSITION = slice(channel_index("gps_position_x"), channel_index("gps_position_z") + 1)
Z_GPS_VELOCITY = slice(channel_index("gps_velocity_x"), channel_index("gps_velocity_z") + 1)
Z_REELOUT_SPEED = channel_index("tether_reelout_speed")
Z_ELEVATION_MODEL_STD = channel_index("tether_elevation_model_std")
Z_AZIMUTH_MODEL_STD = channel_index("tether_azimuth_model_std")
Z_ELEVATION_SAG = channel_index("tether_elevation_sag")
Z_AZIMUTH_SAG = channel_index("tether_azimuth_sag")
Z_FORCE_MODEL_STD = channel_index("tether_force_model_std")
Z_AIRSPEED_NOISE_SCALE = channel_index("airspeed_squared_noise_scale")
#: ``noise_from`` of the filter: channel -> index of its model-std output, -1 for none.
NOISE_FROM = np.full(len(CHANNELS), -1, dtype=np.int64)
#: ``offset_from`` of the filter: channel -> index of its frozen additive correction.
OFFSET_FROM = np.full(len(CHANNELS), -1, dtype=np.int64)
#: ``noise_scale_from`` of the filter: channel -> index of its noise factor, -1 for none.
NOISE_SCALE_FROM = np.full(len(CHANNELS), -1, dtype=np.int64)
for _i, _c in enumerate(CHANNELS):
    if _c.noise_of:
        NOISE_FROM[channel_index(_c.noise_of)] = _i
    if _c.offset_of:
        OFFSET_FROM[channel_index(_c.offset_of)] = _i
    if _c.noise_scale_of:
        NOISE_SCALE_FROM[channel_index(_c.noise_scale_of)] = _i

#: Channels whose residuals wrap.
ANGLE_MASK = np.array([c.angle for c in CHANNELS], dtype=np.bool_)


@dataclass(frozen=True)
class Layout:
    """The state vector of one run: the core states plus the optional ones it uses.

    Parameters
    ----------
    optional : tuple of str
        Optional states in use (any subset of :data:`OPTIONAL_STATES`; stored in table
        order whatever the given order).
    """

    optional: tuple[str, ...] = ()
    states: tuple[StateSpec, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        unknown = sorted(set(self.optional) - set(OPTIONAL_STATES))
        if unknown:
            raise ValueError(f"unknown optional state(s) {unknown}; known: "
                             f"{', '.join(OPTIONAL_STATES)}")
        ordered = tuple(n for n in OPTIONAL_STATES if n in self.optional)
        object.__setattr__(self, "optional", ordered)
        object.__setattr__(self, "states", STATES[:N_CORE] + tuple(state(n) for n in ordered))

    @property
    def n(self) -> int:
        """Length of the state vector."""
        return len(self.states)

    @property
    def names(self) -> tuple[str, ...]:
        """State names in vector order."""
        return tuple(s.name for s in self.states)

    def index(self, name: str) -> int:
        """Index of state ``name`` in this layout, ``-1`` when absent."""
        try:
            return self.names.index(name)
        except ValueError:
            return -1

    def initial_std(self, overrides: dict[str, float] | None = None) -> np.ndarray:
        """Initial standard deviations in vector order (``overrides`` by state name)."""
        o = overrides or {}
        return np.array([o.get(s.name, s.initial_std) for s in self.states])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` boxes in vector order (NaN: unbounded)."""
        return (np.array([s.lower for s in self.states]),
                np.array([s.upper for s in self.states]))
