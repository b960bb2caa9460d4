"""Align a flight log's streams to the estimator's uniform clock.

Each sample goes to the nearest clock tick only; if several samples of one variable fall on
the same tick, the one nearest to the tick wins. A slow sensor is *not* held between its
samples: ticks without a sample are NaN, and :meth:`Timeline.mask` says where a measurement
is available. Gaps stay gaps. Text columns (``flight_phase``) go to :attr:`Timeline.labels`,
forward-filled (labels only).

A slow stream (fewer samples than :data:`SPARSE_SHARE` of the ticks: a 10 Hz GPS or a 1 Hz
anemometer on a 100 Hz clock) is held as its samples' ticks and values and expanded, NaN
between them, each time it is read: the same arrays, at 1.6 B per tick of a 10 Hz stream
on a 100 Hz clock instead of 8 (a 10-hour day's six GPS and two anemometer streams: 220 MiB
less).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
import pandas as pd

from ..exceptions import ConfigurationError
from ..nomenclature import GROUND_STREAMS
from ._streams import median_period
from .flightlog import FlightLog

#: A stream with fewer samples than this share of the clock's ticks is held as its samples.
SPARSE_SHARE = 0.25


class _Samples(NamedTuple):
    """A slow stream's samples as the clock places them (NaN left out): their ticks
    (increasing) and values."""

    ticks: np.ndarray
    values: np.ndarray


class StreamValues(Mapping):
    """Variable name to float64 array ``(N,)`` on the clock (the arrays are read-only).

    A mapping like a dict of arrays; a slow stream is stored as its samples and expanded
    (NaN between them) on each read, so keep the array while you use it rather than read
    it again per step. :meth:`discard` lets go of streams.
    """

    def __init__(self, n: int, items: Mapping[str, np.ndarray | _Samples] | None = None):
        self._n = int(n)
        if isinstance(items, StreamValues):  # as held, not expanded
            items = items._items
        self._items: dict[str, np.ndarray | _Samples] = dict(items or {})

    def __getitem__(self, key: str) -> np.ndarray:
        item = self._items[key]
        if not isinstance(item, _Samples):
            return item
        out = np.full(self._n, np.nan)
        out[item.ticks] = item.values
        out.flags.writeable = False
        return out

    def __iter__(self) -> Iterator[str]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: object) -> bool:
        return key in self._items

    def __repr__(self) -> str:
        return f"StreamValues({list(self._items)})"

    def any_finite(self, key: str) -> bool:
        """Whether ``key`` has a finite sample (without expanding a slow stream)."""
        item = self._items[key]
        if isinstance(item, _Samples):
            return bool(np.isfinite(item.values).any())
        return bool(np.isfinite(item).any())

    def sparse(self, key: str) -> bool:
        """Whether ``key`` is held as its samples."""
        return isinstance(self._items[key], _Samples)

    def discard(self, names: Iterable[str]) -> None:
        """Let go of the streams ``names`` (those held): for a caller that hands the
        timeline over, so that a long log's memory goes back as its streams are used."""
        if isinstance(names, str):
            raise TypeError("discard takes a collection of names, not one name")
        for name in names:
            self._items.pop(name, None)

    def select(self, names: Iterable[str]) -> StreamValues:
        """The streams ``names`` that this holds, as they are held (no expansion)."""
        if isinstance(names, str):
            raise TypeError("select takes a collection of names, not one name")
        wanted = set(names)
        return StreamValues(self._n, {k: v for k, v in self._items.items() if k in wanted})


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
    values : StreamValues (a mapping of str to ndarray)
        Variable name to float64 array of shape ``(N,)``: the sample nearest to each tick,
        NaN where no sample falls on the tick. Read-only: for a stream that is exactly on
        the clock (one sample per tick) the array shares memory with the log's frame; a
        slow stream is expanded from its samples on each read. A plain dict given here is
        wrapped.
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
    values: StreamValues
    labels: dict[str, np.ndarray] = field(default_factory=dict)
    streams: dict[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.values, StreamValues):
            object.__setattr__(self, "values", StreamValues(len(self.time), self.values))

    def __len__(self) -> int:
        return len(self.time)

    def select(self, names: Iterable[str], *, labels: bool = False) -> Timeline:
        """This timeline with only the streams ``names`` (those it has), held as they are;
        the labels only if ``labels``."""
        names = set(names)
        return Timeline(time=self.time, rate=self.rate, dt=self.dt,
                        values=self.values.select(names),
                        labels=dict(self.labels) if labels else {},
                        streams={k: v for k, v in self.streams.items() if k in names})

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
        return variable in self.values and self.values.any_finite(variable)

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


#: Samples per block of :func:`_nearest_ticks` and :func:`_tick_distance` (their
#: temporaries stay at a few MiB).
_BLOCK = 1 << 18


def _nearest_ticks(t: np.ndarray, t0: int, dt_ns: float) -> np.ndarray:
    """Each sample's nearest tick, ``rint((t - t0) / dt_ns)``, computed block by block."""
    idx = np.empty(t.size, dtype=np.int64)
    for a in range(0, t.size, _BLOCK):
        idx[a:a + _BLOCK] = np.rint((t[a:a + _BLOCK] - t0) / dt_ns)
    return idx


def _tick_distance(t: np.ndarray, idx: np.ndarray, t0: int, dt_ns: float) -> np.ndarray:
    """Each sample's distance from its tick ``idx``. [ticks]"""
    dist = np.empty(t.size)
    for a in range(0, t.size, _BLOCK):
        dist[a:a + _BLOCK] = np.abs((t[a:a + _BLOCK] - t0) / dt_ns - idx[a:a + _BLOCK])
    return dist


def _nearest_samples(idx: np.ndarray, dist: np.ndarray) -> np.ndarray | None:
    """Which of the samples on ticks ``idx`` (non-decreasing) win their tick, the nearest
    one per tick: their positions, or None when every sample has a tick of its own."""
    if not len(idx):
        return None
    new_group = np.r_[True, idx[1:] != idx[:-1]]
    if new_group.all():
        return None
    starts = np.flatnonzero(new_group)
    gid = np.cumsum(new_group) - 1
    best = np.minimum.reduceat(dist, starts)
    cand = np.flatnonzero(dist == best[gid])
    g = gid[cand]
    return cand[np.r_[True, g[1:] != g[:-1]]]


def _nearest(idx: np.ndarray, dist: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    """Place ``values`` on ticks ``idx`` (non-decreasing), the nearest sample per tick winning."""
    out = np.full(n, np.nan)
    keep = _nearest_samples(idx, dist)
    if keep is None:
        out[idx] = values
    else:
        out[idx[keep]] = values[keep]
    return out


def _nearest_sparse(idx: np.ndarray, dist: np.ndarray, values: np.ndarray) -> _Samples:
    """:func:`_nearest`'s result held as its samples."""
    keep = _nearest_samples(idx, dist)
    if keep is None:  # the caller's arrays are its own (boolean-index) copies
        return _Samples(idx, values)
    return _Samples(idx[keep], values[keep])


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

    values: dict[str, np.ndarray | _Samples] = {}
    labels: dict[str, np.ndarray] = {}
    streams: dict[str, str] = {}
    keys = _column_keys(frames)
    for stream, frame in frames.items():
        cols = [(c, keys[stream, c]) for c in frame.columns]
        cols = [(c, key) for c, key in cols
                if wanted is None or c in wanted or key in wanted]
        if not cols:
            continue
        t = frame.index.as_unit("ns").asi8  # read only: not modified below
        order = None
        if len(t) > 1 and np.any(t[1:] < t[:-1]):
            order = np.argsort(t, kind="stable")
            t = t[order]
        idx_all = _nearest_ticks(t, t0, dt_ns)
        inside = (idx_all >= 0) & (idx_all < n)
        # fast path: every sample on its own tick inside the clock (a regular stream)
        distinct = bool(inside.all()) and (len(t) < 2 or bool(np.all(idx_all[1:] > idx_all[:-1])))
        # the stream is on the clock itself (one sample per tick, every tick)
        on_clock = distinct and len(idx_all) == n and (n == 0 or idx_all[0] == 0)
        # the distance to the tick, only where two samples may share one
        dist_all = None if distinct else _tick_distance(t, idx_all, t0, dt_ns)
        slow = int(np.count_nonzero(inside)) < SPARSE_SHARE * n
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
                if distinct and slow:
                    # as the dense path: NaN is no sample, +-inf stays; the stream's
                    # columns share one ticks array when they have no NaN
                    have = ~np.isnan(v)
                    values[key] = (_Samples(idx_all, v.copy()) if have.all()
                                   else _Samples(idx_all[have], v[have]))
                    continue
                if distinct:
                    out = np.full(n, np.nan)
                    out[idx_all] = v  # NaN samples stay NaN: same as no sample
                    values[key] = out
                    continue
                ok = inside & np.isfinite(v)
                if slow:
                    values[key] = _nearest_sparse(idx_all[ok], dist_all[ok], v[ok])
                    continue
                values[key] = _nearest(idx_all[ok], dist_all[ok], v[ok], n)
            else:
                ok = inside & pd.notna(column)
                if dist_all is None:
                    dist_all = _tick_distance(t, idx_all, t0, dt_ns)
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
        for a in (array if isinstance(array, _Samples) else (array,)):
            a.flags.writeable = False
    time = pd.DatetimeIndex(ticks.astype("datetime64[ns]"), name="time").tz_localize("UTC")
    return Timeline(time=time, rate=rate, dt=1.0 / rate, values=StreamValues(n, values),
                    labels=labels, streams=streams)
