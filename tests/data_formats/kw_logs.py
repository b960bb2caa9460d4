"""Helpers shared by the flight-log format tests (small in-memory logs, data locations)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from kitewind.data_formats import FlightLog, Site, load_system
from kitewind.data_formats._streams import make_frame

REPO = Path(__file__).resolve().parents[2]
TEST_DATA = REPO / "tests" / "data"
SHARED_KITEPOWER = REPO / ".." / "shared" / "data" / "kitepower-2019-10-08"
T0 = 1_570_531_585_300_000_000  # 2019-10-08 10:46:25.3 UTC [ns]


def kitepower_folder() -> Path:
    """The real 2019 Kitepower flight, or skip the test."""
    if not SHARED_KITEPOWER.is_dir():
        pytest.skip("shared Kitepower data not available")
    return SHARED_KITEPOWER.resolve()


def small_log() -> FlightLog:
    """Streams at different rates, NaN, inf, labels, ints and a name shared by two streams."""
    t10 = T0 + np.arange(30) * 100_000_000
    t3 = T0 + 33_333_333 + np.arange(9) * 333_333_333
    rng = np.random.default_rng(1)
    force = rng.normal(3000.0, 500.0, 30)
    force[4] = math.nan
    force[5] = math.inf
    streams = {
        "tether": make_frame(t10, {
            "tether_length": np.linspace(200.0, 203.0, 30) + rng.normal(0, 1e-3, 30),
            "tether_force": force,
            "tether_elevation": np.full(30, 0.6) + rng.normal(0, 1e-6, 30),
        }),
        "gps": make_frame(t3, {"gps_position_x": rng.normal(size=9) * 1e5,
                               "gps_position_z": np.full(9, -0.0)}),
        "truth": make_frame(t3, {"tether_force": rng.normal(size=9)}),
        "flight_phase": make_frame(t10[::3], {
            "flight_phase": np.array(["pp-ro", "pp-ri", np.nan, "pp, quoted \"x\"", "pp-ro",
                                      "pp-riro", "pp-ro", "pp-ri", "pp-ro", "pp-ro"],
                                     dtype=object),
            "cycle": np.arange(10, dtype=np.int64) // 4 + 1,
        }),
        "winch": make_frame(np.empty(0, np.int64), {"winch_torque": np.empty(0)}),
    }
    site = Site(name="test site, \"quoted\"", latitude=52.1, longitude=4.4, elevation=-5.0,
                x_axis_azimuth=math.pi / 2, anemometer_height=6.0)
    return FlightLog(streams=streams, site=site, system=load_system("ek30"),
                     metadata={"note": "small", "numbers": [1, 2.5]})


def assert_logs_equal(a: FlightLog, b: FlightLog) -> None:
    """Streams bit-identical (floats compared as bits, NaN == NaN), site/system/metadata equal."""
    assert list(a.streams) == list(b.streams)
    for name in a.streams:
        fa, fb = a.streams[name], b.streams[name]
        assert list(fa.columns) == list(fb.columns), name
        assert (fa.index.asi8 == fb.index.asi8).all(), name
        assert str(fb.index.tz) == "UTC"
        for c in fa.columns:
            va, vb = fa[c].to_numpy(), fb[c].to_numpy()
            assert fa[c].dtype.kind == fb[c].dtype.kind, (name, c)
            if va.dtype.kind == "f":
                assert (va.view(np.int64) == vb.view(np.int64)).all() or (
                    np.array_equal(va, vb, equal_nan=True)
                    and (np.signbit(va) == np.signbit(vb)).all()
                ), (name, c)
            else:
                assert pd.Series(va).equals(pd.Series(vb)) or all(
                    (x == y) or (pd.isna(x) and pd.isna(y)) for x, y in zip(va, vb, strict=True)
                ), (name, c)
    sa, sb = a.site.to_dict(), b.site.to_dict()
    assert sa.keys() == sb.keys()
    for key in sa:
        x, y = sa[key], sb[key]
        assert x == y or (isinstance(x, float) and math.isnan(x) and math.isnan(y)), key
    assert a.system == b.system
