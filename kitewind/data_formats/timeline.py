"""Align a flight log's streams to the estimator's uniform clock.

Each sample goes to the nearest clock tick only; if several samples of one variable fall on
the same tick, the one nearest to the tick wins. A slow sensor is *not* held between its
samples: ticks without a sample are NaN, and :meth:`Timeline.mask` says where a measurement
is available. Gaps stay gaps. Text columns (``flight_phase``) go to :attr:`Timeline.labels`,
forward-filled (labels only).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..exceptions import ConfigurationError
from ..nomenclature import GROUND_STREAMS
from ._streams import median_period, time_ns
from .flightlog import FlightLog


@dataclass(frozen=True)
class Timeline:
    """Streams of a flight log sampled on one uniform clock.

    Parameters
    ----------
    time : DatetimeIndex
        Clock ticks, tz-aware UTC, length ``N``, spacing ``dt``.
    rate : float
        Clock rate. [Hz]
    dt : float
        Clock period ``1 / rate``. [s]
    values : dict of str to ndarray
        Variable name to float64 array of shape ``(N,)``: the sample nearest to each tick,
        NaN where no sample falls on the tick. Read-only: for a stream that is exactly on
        the clock (one sample per tick) the array shares memory with the log's frame.
    labels : dict of str to ndarray
        Text variables (``flight_phase``) to object arrays of shape ``(N,)``, forward-filled.
    streams : dict of str to str
        Variable name to the stream it came from. A variable carried by two streams
        (``tether_force`` in ``tether`` and ``truth``) keeps its bare name for the first and
        is keyed ``"<stream>.<variable>"`` (``"truth.tether_force"``) for the others.
    """

    time: pd.DatetimeIndex
    rate: float
    dt: float
    values: dict[str, np.ndarray]
    labels: dict[str, np.ndarray] = field(default_factory=dict)
    streams: dict[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.time)

    def mask(self, variable: str) -> np.ndarray:
        """Bool array ``(N,)``: whether ``variable`` has a (finite) sample at each tick.

        Raises
        ------
        KeyError
            If the timeline does not carry ``variable``.
        """
        return np.isfinite(self.values[variable])

    def available(self, variable: str) -> bool:
        """Whether ``variable`` has at least one sample on the timeline."""
        return variable in self.values and bool(np.isfinite(self.values[variable]).any())

    @property
    def seconds(self) -> np.ndarray:
        """Float array ``(N,)``: time since ``time[0]``. [s]"""
        return np.arange(len(self.time)) * self.dt


def stream_rate(frame: pd.DataFrame) -> float:
    """Nominal rate of a stream, from its median sample period. [Hz] (NaN if < 2 samples)"""
    period = median_period(frame.index)
    if not math.isfinite(period) or period <= 0:
        return math.nan
    return float(f"{1.0 / period:.9g}")


def _utc(value: object, name: str) -> int:
    try:
        stamp = pd.Timestamp(value)
    except (ValueError, TypeError) as exc:
        raise ConfigurationError(f"{name} {value!r} is not a time: {exc}") from None
    if stamp.tzinfo is None:
        stamp = stamp.tz_localize("UTC")
    return int(stamp.tz_convert("UTC").as_unit("ns").value)


def _nearest(idx: np.ndarray, dist: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Place ``values`` on ticks ``idx`` (non-decreasing), the nearest sample per tick winning."""
    out = np.full(n, np.nan)
    if not len(idx):
        return out
    new_group = np.r_[True, idx[1:] != idx[:-1]]
    if new_group.all():
        out[idx] = values
        return out
    starts = np.flatnonzero(new_group)
    gid = np.cumsum(new_group) - 1
    best = np.minimum.reduceat(dist, starts)
    cand = np.flatnonzero(dist == best[gid])
    g = gid[cand]
    keep = cand[np.r_[True, g[1:] != g[:-1]]]
    out[idx[keep]] = values[keep]
    return out


def _column_keys(frames: dict[str, pd.DataFrame]) -> dict[tuple[str, str], str]:
    """The timeline's name of each ``(stream, column)``: a variable carried by two streams
    (``tether_force`` in ``tether`` and ``truth``) keeps the bare name in the first, later
    ones are keyed ``"<stream>.<variable>"``."""
    keys: dict[tuple[str, str], str] = {}
    taken: set[str] = set()
    for stream, frame in frames.items():
        for c in frame.columns:
            key = c if c not in taken else f"{stream}.{c}"
            keys[stream, c] = key
            taken.add(key)
    return keys


def log_variables(log: FlightLog) -> dict[str, bool]:
    """The variables :func:`build_timeline` would make of a log, each with whether it has a
    sample (what :meth:`Timeline.available` would say; False for labels), without building
    the timeline."""
    frames = {k: f for k, f in log.streams.items() if len(f)}
    out: dict[str, bool] = {}
    for (stream, c), key in _column_keys(frames).items():
        column = frames[stream][c].to_numpy()
        out[key] = (column.dtype.kind in "fiub"
                    and bool(np.isfinite(np.asarray(column, dtype=np.float64)).any()))
    return out


def clock_rate(log: FlightLog, rate: float | None = None) -> float:
    """The clock rate :func:`build_timeline` uses: ``rate`` checked, or by default the rate
    of the fastest ground stream (``tether``, ``winch``), without one the fastest stream.
    [Hz]

    Raises
    ------
    ConfigurationError
        If ``rate`` is not positive, the log holds no samples, or no stream has two.
    """
    frames = {k: f for k, f in log.streams.items() if len(f)}
    if not frames:
        raise ConfigurationError("the log holds no samples")
    if rate is None:
        candidates = [stream_rate(frames[s]) for s in GROUND_STREAMS if s in frames]
        candidates = [r for r in candidates if math.isfinite(r)]
        if not candidates:
            candidates = [r for r in map(stream_rate, frames.values()) if math.isfinite(r)]
        if not candidates:
            raise ConfigurationError("cannot infer a clock rate (every stream has one sample); "
                                     "pass rate=")
        rate = max(candidates)
    if not (isinstance(rate, int | float) and math.isfinite(rate) and rate > 0):
        raise ConfigurationError(f"rate must be a positive number of Hz, got {rate!r}")
    return float(rate)


def build_timeline(
    log: FlightLog,
    *,
    rate: float | None = None,
    start: object = None,
    end: object = None,
    variables: Iterable[str] | None = None,
) -> Timeline:
    """Sample a flight log's streams on a uniform clock.

    Parameters
    ----------
    log : FlightLog
        The log.
    rate : float, optional
        Clock rate. [Hz] Default: the rate of the fastest ground stream (``tether``,
        ``winch``); without one, the fastest stream.
    start, end : str or Timestamp, optional
        First and last clock time (naive times are UTC). Default: the log's first and last
        sample. [UTC]
    variables : iterable of str, optional
        Variables to keep (default all).

    Returns
    -------
    Timeline
        Values, masks and labels on the clock.

    Raises
    ------
    ConfigurationError
        If ``rate`` is not positive, ``end`` precedes ``start``, a requested variable is not
        in the log, or the log holds no samples.
    """
    frames = {k: f for k, f in log.streams.items() if len(f)}
    rate = clock_rate(log, rate)
    dt_ns = 1e9 / rate
    t0 = _utc(start, "start") if start is not None else int(log.start.value)
    t1 = _utc(end, "end") if end is not None else int(log.end.value)
    if t1 < t0:
        raise ConfigurationError("end precedes start")
    # the last tick is the one nearest to ``end``, so every sample in [start, end] has a tick
    n = int(math.floor((t1 - t0) / dt_ns + 0.5)) + 1
    ticks = t0 + np.round(np.arange(n) * dt_ns).astype(np.int64)
    wanted = set(variables) if variables is not None else None

    values: dict[str, np.ndarray] = {}
    labels: dict[str, np.ndarray] = {}
    streams: dict[str, str] = {}
    keys = _column_keys(frames)
    for stream, frame in frames.items():
        cols = [(c, keys[stream, c]) for c in frame.columns]
        cols = [(c, key) for c, key in cols
                if wanted is None or c in wanted or key in wanted]
        if not cols:
            continue
        t = time_ns(frame.index)
        order = None
        if len(t) > 1 and np.any(np.diff(t) < 0):
            order = np.argsort(t, kind="stable")
            t = t[order]
        offset = (t - t0) / dt_ns
        idx_all = np.rint(offset).astype(np.int64)
        inside = (idx_all >= 0) & (idx_all < n)
        dist_all = np.abs(offset - idx_all)
        del offset
        # fast path: every sample on its own tick inside the clock (a regular stream)
        distinct = bool(inside.all()) and (len(t) < 2 or bool(np.all(np.diff(idx_all) > 0)))
        # the stream is on the clock itself (one sample per tick, every tick)
        on_clock = distinct and len(idx_all) == n and (n == 0 or idx_all[0] == 0)
        for c, key in cols:
            column = frame[c].to_numpy()
            if order is not None:
                column = column[order]
            streams[key] = stream
            if column.dtype.kind in "fiub":
                v = np.asarray(column, dtype=np.float64)
                if on_clock and order is None:
                    view = v.view()  # no copy: shares memory with the log, read-only
                    view.flags.writeable = False
                    values[key] = view
                    continue
                if distinct:
                    out = np.full(n, np.nan)
                    out[idx_all] = v  # NaN samples stay NaN: same as no sample
                    values[key] = out
                    continue
                ok = inside & np.isfinite(v)
                values[key] = _nearest(idx_all[ok], dist_all[ok], v[ok], n)
            else:
                ok = inside & pd.notna(column)
                placed = np.full(n, None, dtype=object)
                placed_vals = _nearest(idx_all[ok], dist_all[ok],
                                       np.flatnonzero(ok).astype(np.float64), n)
                have = np.isfinite(placed_vals)
                placed[have] = column[placed_vals[have].astype(np.int64)]
                labels[key] = pd.Series(placed).ffill().to_numpy(dtype=object)
    if wanted is not None:
        missing = sorted(wanted - set(values) - set(labels))
        if missing:
            raise ConfigurationError(f"variable(s) {missing} not in the log")
    for array in values.values():
        array.flags.writeable = False
    time = pd.DatetimeIndex(ticks.astype("datetime64[ns]"), name="time").tz_localize("UTC")
    return Timeline(time=time, rate=rate, dt=1.0 / rate, values=values, labels=labels,
                    streams=streams)
