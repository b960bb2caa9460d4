"""Find the flying part of a log (real logs start and end on the ground)."""

from __future__ import annotations

import numpy as np

from ..data_formats.timeline import Timeline

__all__ = ["FLYING_STREAMS", "fill_gaps", "find_flying", "start_under_tension"]


#: The timeline streams :func:`find_flying` and :func:`start_under_tension` read.
FLYING_STREAMS: tuple[str, ...] = ("tether_force", "gps_position_z", "tether_length",
                                   "tether_elevation")


def fill_gaps(values: np.ndarray) -> np.ndarray:
    """Linear interpolation over NaN (inputs may be interpolated; measurements are not)."""
    v = np.asarray(values, dtype=float)
    ok = np.isfinite(v)
    if ok.all() or not ok.any():
        return v.copy()
    idx = np.arange(v.size)
    return np.interp(idx, idx[ok], v[ok])


def find_flying(timeline: Timeline, *, min_force: float, min_height: float,
                max_gap: float = 5.0) -> tuple[int, int] | None:
    """Longest span where the kite flies (tension and height above thresholds).

    Parameters
    ----------
    timeline : Timeline
        The log on the filter clock.
    min_force : float
        Tension below which the kite is not considered flying. [N]
    min_height : float
        Kite height below which the kite is not considered flying. [m]
    max_gap : float
        Dips shorter than this do not split a span. [s]

    Returns
    -------
    tuple of int or None
        ``(start, stop)`` step indices, or None when no span of at least 10 s exists.
    """
    n = len(timeline.time)
    ok = np.ones(n, dtype=bool)
    if timeline.available("tether_force"):
        ok &= fill_gaps(timeline.values["tether_force"]) > min_force
    height = None
    if timeline.available("gps_position_z"):
        height = fill_gaps(timeline.values["gps_position_z"])
    elif timeline.available("tether_length") and timeline.available("tether_elevation"):
        height = fill_gaps(timeline.values["tether_length"]) * np.sin(
            fill_gaps(timeline.values["tether_elevation"]))
    if height is not None:
        ok &= height > min_height
    ok &= np.isfinite(fill_gaps(timeline.values.get("tether_elevation", np.zeros(n))))
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return None
    gap = int(max_gap * timeline.rate)
    # spans of flying steps, short gaps closed
    breaks = np.flatnonzero(np.diff(idx) > gap)
    starts = np.concatenate([[idx[0]], idx[breaks + 1]])
    stops = np.concatenate([idx[breaks] + 1, [idx[-1] + 1]])
    best = int(np.argmax(stops - starts))
    if stops[best] - starts[best] < 10 * timeline.rate:
        return None
    return int(starts[best]), int(stops[best])


def start_under_tension(timeline: Timeline, start: int, stop: int, *,
                        hold: float = 5.0) -> int:
    """First step of ``[start, stop)`` from which the 1-s mean tension stays at or above the
    span's median for ``hold`` seconds (the kite is powered, the line nearly straight).

    Returns ``start`` when the log has no tension, the span is shorter than a minute, or no
    such moment falls within the first 40 % of the span or its first three minutes,
    whichever is longer.
    """
    if not timeline.available("tether_force") or (stop - start) < 60.0 * timeline.rate:
        return start
    force = fill_gaps(timeline.values["tether_force"][start:stop])
    w = max(int(round(timeline.rate)), 1)
    c = np.concatenate([[0.0], np.cumsum(force)])
    mean = (c[w:] - c[:-w]) / w  # mean over [i, i + w)
    high = (mean >= np.median(force)).astype(float)
    h = max(int(round(hold * timeline.rate)), 1)
    if high.size <= h:
        return start
    ch = np.concatenate([[0.0], np.cumsum(high)])
    held = (ch[h:] - ch[:-h]) >= h  # high over [i, i + h)
    first = np.flatnonzero(held)
    limit = max(0.4 * (stop - start), 180.0 * timeline.rate)
    if first.size == 0 or first[0] > limit:
        return start
    return start + int(first[0])
