"""MCAP <-> CSV <-> MCAP round trips are lossless (property-based)."""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from kw_logs import assert_logs_equal, small_log

from kitewind.data_formats import FlightLog, Site, read_csv, read_mcap, write_csv, write_mcap
from kitewind.data_formats._streams import make_frame
from kitewind.exceptions import KitewindWarning

_floats = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True, width=64).map(
    lambda x: np.nan if x != x else x  # NaN payloads are not kept: one canonical NaN
)
_labels = st.one_of(st.none(), st.text(
    alphabet=st.characters(blacklist_categories=("Cs", "Cc")), min_size=1, max_size=8))


@st.composite
def _times(draw, n):
    start = draw(st.integers(0, 7_000_000_000_000_000_000))
    steps = draw(st.lists(st.integers(1, 10**10), min_size=n, max_size=n))
    return start + np.cumsum(np.array([0, *steps[1:]], dtype=np.int64))[:n]


@st.composite
def logs(draw):
    streams = {}
    for stream, columns in (("tether", ["tether_force", "tether_length"]),
                            ("gps", ["gps_position_x"]),
                            ("truth", ["tether_force"])):
        if not draw(st.booleans()):
            continue
        n = draw(st.integers(0, 12))
        t = draw(_times(n))
        streams[stream] = make_frame(t, {
            c: np.array(draw(st.lists(_floats, min_size=n, max_size=n)), dtype=np.float64)
            for c in columns})
    if draw(st.booleans()):
        n = draw(st.integers(1, 8))
        t = draw(_times(n))
        streams["flight_phase"] = make_frame(t, {
            "flight_phase": np.array([np.nan if x is None else x
                                      for x in draw(st.lists(_labels, min_size=n, max_size=n))],
                                     dtype=object),
            "cycle": np.array(draw(st.lists(st.integers(-2**62, 2**62), min_size=n, max_size=n)),
                              dtype=np.int64),
        })
    if not streams:
        streams["airspeed"] = make_frame(np.array([5], np.int64), {"airspeed": np.array([1.0])})
    site = Site(name=draw(st.text(max_size=10)), latitude=draw(st.floats(-90, 90)),
                longitude=draw(st.floats(-180, 180)))
    return FlightLog(streams=streams, site=site)


def _quiet(fn, *args):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KitewindWarning)
        return fn(*args)


@settings(max_examples=60, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(log=logs())
def test_mcap_csv_mcap_is_bit_exact(tmp_path, log):
    a = write_mcap(log, tmp_path / "a.mcap", block_seconds=2.0)
    from_mcap = _quiet(read_mcap, a)
    assert_logs_equal(log, from_mcap)
    b = write_csv(from_mcap, tmp_path / "b.csv")
    from_csv = _quiet(read_csv, b)
    assert_logs_equal(log, from_csv)
    c = write_mcap(from_csv, tmp_path / "c.mcap", block_seconds=None)
    assert_logs_equal(log, _quiet(read_mcap, c))


def test_small_log_through_csv_and_mcap(tmp_path):
    log = small_log()
    back = _quiet(read_mcap, write_mcap(_quiet(read_csv, write_csv(log, tmp_path / "a.csv")),
                                        tmp_path / "a.mcap"))
    assert_logs_equal(log, back)
    assert back.metadata == log.metadata
