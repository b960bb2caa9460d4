"""A small synthetic flight log that ships with the package (``kitewind/data/example.mcap``).

A tiny kinematic generator, not a physical simulation: the kite flies a figure-eight
(lemniscate in azimuth/elevation) on a sphere whose radius is the tether length, reeling
out slowly during the figure-eights and reeling in quickly in between (pumping cycles).
Velocity and acceleration are exact time derivatives of the path; force and airspeed are
plausible closed-form functions of the motion in a steady wind. The point-mass simulator
(``kitewind.simulation``) will replace it for anything quantitative.

Regenerate the shipped file with ``python -m kitewind.data_formats.example``.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd

from ._streams import make_frame
from .flightlog import FlightLog, Site
from .mcap_log import write_mcap
from .systems import load_system

#: Start of the example flight. [UTC]
START: str = "2024-06-01T12:00:00Z"
#: Wind of the example: speed [m/s] and direction FROM, clockwise from north [rad].
WIND_SPEED: float = 8.0
WIND_DIRECTION: float = 1.5 * math.pi  # from the west
#: Pumping cycle: reel-out and reel-in durations [s], speeds [m/s].
REEL_OUT_TIME, REEL_IN_TIME = 60.0, 24.0
REEL_OUT_SPEED, REEL_IN_SPEED = 2.0, -5.0
#: Shortest tether length. [m]
MIN_LENGTH: float = 200.0
#: Figure-eight period. [s]
FIGURE_PERIOD: float = 20.0


def _tether_length(t: np.ndarray) -> np.ndarray:
    cycle = REEL_OUT_TIME + REEL_IN_TIME
    tau = np.mod(t, cycle)
    out = REEL_OUT_SPEED * np.minimum(tau, REEL_OUT_TIME)
    back = REEL_IN_SPEED * np.clip(tau - REEL_OUT_TIME, 0.0, REEL_IN_TIME)
    return MIN_LENGTH + out + back  # back to MIN_LENGTH at the end of each cycle


def _path(t: np.ndarray) -> tuple[np.ndarray, ...]:
    """Kite position in ENU (x east, y north, z up) on the sphere |x| = L. [m]"""
    w = 2 * math.pi / FIGURE_PERIOD
    downwind = WIND_DIRECTION - math.pi  # azimuth the wind blows TO, from north
    phi0 = math.pi / 2 - downwind  # same direction as a math angle from +x (east)
    phi = phi0 + 0.45 * np.sin(w * t)
    theta = 0.55 + 0.12 * np.sin(2 * w * t)
    length = _tether_length(t)
    x = length * np.cos(theta) * np.cos(phi)
    y = length * np.cos(theta) * np.sin(phi)
    z = length * np.sin(theta)
    return x, y, z, length, theta, phi


def make_example_log(*, duration: float = 180.0, seed: int = 0) -> FlightLog:
    """Make the synthetic example log.

    Parameters
    ----------
    duration : float, optional
        Length of the log. [s]
    seed : int, optional
        Seed of the measurement noise.

    Returns
    -------
    FlightLog
        Streams ``tether`` (10 Hz), ``steering`` (10 Hz), ``kite_acceleration`` (10 Hz),
        ``airspeed`` (10 Hz), ``gps`` (5 Hz), ``anemometer`` (1 Hz), ``flight_phase``
        (10 Hz) and ``truth`` (10 Hz); site ENU, system ``ek30``.
    """
    rng = np.random.default_rng(seed)
    t0 = pd.Timestamp(START).value

    def grid(rate: float) -> np.ndarray:
        return np.arange(0.0, duration, 1.0 / rate)

    def kinematics(t: np.ndarray, h: float = 1e-3) -> dict[str, np.ndarray]:
        p = np.array(_path(t)[:3])
        pp, pm = np.array(_path(t + h)[:3]), np.array(_path(t - h)[:3])
        v = (pp - pm) / (2 * h)
        a = (pp - 2 * p + pm) / h**2
        return {"p": p, "v": v, "a": a}

    wind = WIND_SPEED * np.array([-math.sin(WIND_DIRECTION), -math.cos(WIND_DIRECTION), 0.0])

    def ns(t: np.ndarray) -> np.ndarray:
        return t0 + np.round(t * 1e9).astype(np.int64)

    streams = {}
    t = grid(10.0)
    k = kinematics(t)
    x, y, z, length, theta, phi = _path(t)
    reel = (_tether_length(t + 1e-3) - _tether_length(t - 1e-3)) / 2e-3
    apparent = wind[:, None] - k["v"]
    airspeed = np.linalg.norm(apparent, axis=0)
    force = np.where(reel > 0, 0.5 * 1.225 * 12.8 * 0.8 * airspeed**2 * 0.35, 800.0)
    noise = rng.normal
    streams["tether"] = make_frame(ns(t), {
        "tether_length": length + noise(0, 0.1, len(t)),
        "tether_reelout_speed": reel + noise(0, 0.05, len(t)),
        "tether_force": force + noise(0, 50, len(t)),
        "tether_elevation": theta + noise(0, 0.005, len(t)),
        "tether_azimuth": phi + noise(0, 0.005, len(t)),
    })
    w = 2 * math.pi / FIGURE_PERIOD
    streams["steering"] = make_frame(ns(t), {
        "steering_input": np.clip(0.6 * np.cos(w * t), -1, 1),
        "depower_input": np.where(reel > 0, 0.2, 0.6),
    })
    streams["kite_acceleration"] = make_frame(ns(t), {
        f"acceleration_{c}": k["a"][i] + noise(0, 0.5, len(t)) for i, c in enumerate("xyz")
    })
    streams["airspeed"] = make_frame(ns(t), {"airspeed": airspeed + noise(0, 0.3, len(t))})
    streams["flight_phase"] = make_frame(ns(t), {
        "flight_phase": np.where(reel > 0, "pp-ro", "pp-ri").astype(object),
        "cycle": (t // (REEL_OUT_TIME + REEL_IN_TIME)).astype(np.int64) + 1,
    })
    streams["truth"] = make_frame(ns(t), {
        "position_x": x, "position_y": y, "position_z": z,
        "velocity_x": k["v"][0], "velocity_y": k["v"][1], "velocity_z": k["v"][2],
        "wind_speed": np.full(len(t), WIND_SPEED),
        "wind_direction": np.full(len(t), WIND_DIRECTION),
    })
    tg = grid(5.0)
    kg = kinematics(tg)
    streams["gps"] = make_frame(ns(tg), {
        **{f"gps_position_{c}": kg["p"][i] + noise(0, 1.0, len(tg)) for i, c in enumerate("xyz")},
        **{f"gps_velocity_{c}": kg["v"][i] + noise(0, 0.3, len(tg)) for i, c in enumerate("xyz")},
    })
    ta = grid(1.0)
    streams["anemometer"] = make_frame(ns(ta), {
        "ground_wind_speed": 0.6 * WIND_SPEED + noise(0, 0.5, len(ta)),
        "ground_wind_direction": np.mod(WIND_DIRECTION + noise(0, 0.05, len(ta)), 2 * math.pi),
    })
    site = Site(name="synthetic example site", latitude=53.0, longitude=8.0, elevation=0.0,
                x_axis_azimuth=math.pi / 2, anemometer_height=10.0)
    metadata = {
        "generator": "kitewind.data_formats.example (kinematic figure-eight, not a simulation)",
        "seed": seed,
        "wind_speed": WIND_SPEED,
        "wind_direction": WIND_DIRECTION,
    }
    return FlightLog(streams=streams, site=site, system=load_system("ek30"), format="memory",
                     metadata=metadata)


def example_log_path() -> Path:
    """Path of the example log shipped inside the package (``kitewind/data/example.mcap``)."""
    return Path(str(resources.files("kitewind") / "data" / "example.mcap"))


def write_example(path: str | Path | None = None) -> Path:
    """(Re)generate the example log with :func:`make_example_log` and :func:`write_mcap`."""
    return write_mcap(make_example_log(), path if path is not None else example_log_path())


if __name__ == "__main__":  # pragma: no cover
    print(write_example())
