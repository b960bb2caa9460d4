"""Accuracy of an estimate against a simulation's truth table.

The figures the product is judged on: wind speed and direction error (instantaneous and as
ten-minute means), position and velocity error, and how long the estimate takes to come
within a threshold after the start and after each wind change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..circular import vector_mean_direction, wrap_degrees
from ..exceptions import FormatError

__all__ = ["Thresholds", "align_truth", "detect_changes", "evaluate", "times_of",
           "time_to_threshold", "vector_mean_direction", "wrap_degrees"]

_TRUTH_REQUIRED = ("wind_speed", "wind_direction")


@dataclass(frozen=True)
class Thresholds:
    """Error thresholds for convergence times.

    Parameters
    ----------
    wind_speed : float
        Speed error below which the estimate counts as converged. [m/s]
    wind_direction : float
        Direction error below which the estimate counts as converged. [deg]
    hold : float
        How long the error must stay below the threshold. [s]
    smoothing : float
        Length of the centred moving average applied to the error first. The estimate is one
        wind for the whole tether sphere: within a pumping cycle the kite climbs and sinks
        through the shear, and the wind at the kite swings by a few tenths of a m/s around
        what the estimate follows; one minute (most of a cycle) averages that out, so the
        time measures convergence, not the shear swing. [s]
    """

    wind_speed: float = 0.5
    wind_direction: float = 5.0
    hold: float = 60.0
    smoothing: float = 60.0


def _truth_directions_deg(truth: pd.DataFrame, column: str) -> np.ndarray:
    values = truth[column].to_numpy(dtype=float)
    # truth tables store radians (SI inside); accept degrees from foreign tables
    if np.nanmax(np.abs(values)) <= 2 * np.pi + 1e-9:
        return np.degrees(values) % 360.0
    return values % 360.0


def align_truth(result: pd.DataFrame, truth: pd.DataFrame) -> pd.DataFrame:
    """Truth interpolated (linearly; angles via their vectors) onto the result's times.

    Parameters
    ----------
    result : DataFrame
        Estimate with a UTC ``time`` column or index.
    truth : DataFrame
        Truth table with a UTC ``time`` column or index.

    Raises
    ------
    FormatError
        If the truth lacks the wind columns or the two do not overlap in time.
    """
    missing = [c for c in _TRUTH_REQUIRED if c not in truth.columns]
    if missing:
        raise FormatError(f"truth table lacks column(s) {missing}")
    t_res = times_of(result)
    t_tru = times_of(truth)
    x_res = (t_res - t_tru[0]).total_seconds().to_numpy()
    x_tru = (t_tru - t_tru[0]).total_seconds().to_numpy()
    if x_res[-1] < x_tru[0] or x_res[0] > x_tru[-1]:
        raise FormatError("estimate and truth do not overlap in time")
    out = {}
    for col in truth.columns:
        if col == "time" or not pd.api.types.is_numeric_dtype(truth[col].dtype):
            continue
        vals = truth[col].to_numpy(dtype=float)
        if col.startswith("wind_direction"):
            d = np.radians(_truth_directions_deg(truth, col))
            s = np.interp(x_res, x_tru, np.sin(d), left=np.nan, right=np.nan)
            c = np.interp(x_res, x_tru, np.cos(d), left=np.nan, right=np.nan)
            out[col] = np.degrees(np.arctan2(s, c)) % 360.0
        else:
            out[col] = np.interp(x_res, x_tru, vals, left=np.nan, right=np.nan)
    return pd.DataFrame(out, index=t_res)


def times_of(frame: pd.DataFrame) -> pd.DatetimeIndex:
    """UTC times of a table: its ``time`` column, else its index."""
    if "time" in frame.columns:
        t = pd.DatetimeIndex(frame["time"])
    else:
        t = pd.DatetimeIndex(frame.index)
    if t.tz is None:
        t = t.tz_localize("UTC")
    return t


def _moving_average(values: np.ndarray, window: int) -> np.ndarray:
    if window <= 1:
        return values
    ok = np.isfinite(values)
    v = np.where(ok, values, 0.0)
    kernel = np.ones(min(window, values.size))  # "same" returns max(N, window) samples
    num = np.convolve(v, kernel, mode="same")
    den = np.convolve(ok.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / den, np.nan)


def time_to_threshold(seconds: np.ndarray, error: np.ndarray, *, start: float,
                      end: float, threshold: float, hold: float) -> float:
    """Time after ``start`` until ``|error|`` drops below ``threshold`` and stays there.

    "Stays" means for at least ``hold`` seconds; a run that the end of the segment cuts
    shorter does not count. Returns NaN when that never happens. [s]
    """
    sel = (seconds >= start) & (seconds < end)
    t = seconds[sel]
    bad = ~(np.abs(error[sel]) < threshold)
    if t.size == 0:
        return float("nan")
    # the first run of good samples that lasts at least ``hold``
    run_start = None
    for ti, b in zip(t, bad, strict=True):
        if b:
            run_start = None
            continue
        if run_start is None:
            run_start = ti
        if ti - run_start >= hold:
            return float(run_start - start)
    return float("nan")


def detect_changes(truth: pd.DataFrame, *, speed_jump: float = 1.5,
                   direction_jump: float = 10.0, window: float = 60.0) -> list[pd.Timestamp]:
    """Times where the turbulence-free wind at the kite steps.

    Compares the ``window``-long means of ``wind_speed_mean`` and ``wind_direction_mean``
    on either side of each window; a jump larger than ``speed_jump`` [m/s] or
    ``direction_jump`` [deg] marks a change where the wind first passes half-way. The
    windows are long enough that the kite's climb and descent through a sheared profile
    within a pumping cycle (a few tenths of a m/s) does not count as a change. [UTC]
    """
    if "wind_speed_mean" not in truth.columns:
        return []
    t = times_of(truth)
    secs = (t - t[0]).total_seconds().to_numpy()
    speed = truth["wind_speed_mean"].to_numpy(dtype=float)
    if "wind_direction_mean" in truth.columns:
        direction = np.radians(_truth_directions_deg(truth, "wind_direction_mean"))
    else:
        direction = np.zeros_like(speed)
    bins = np.floor(secs / window).astype(int)
    n_bins = int(bins.max()) + 1 if bins.size else 0
    count = np.bincount(bins, minlength=n_bins).astype(float)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean_speed = np.bincount(bins, speed, minlength=n_bins) / count
        mean_dir = np.degrees(np.arctan2(np.bincount(bins, np.sin(direction), minlength=n_bins),
                                         np.bincount(bins, np.cos(direction), minlength=n_bins)))
    changes: list[pd.Timestamp] = []
    # compare the windows either side of window b, so that a step inside b (which mixes
    # the old and the new wind) shows its full size
    for b in range(1, n_bins - 1):
        lo, hi = b - 1, b + 1
        if count[hi] < 0.5 * count[lo]:
            continue  # a short last window
        d_speed = mean_speed[hi] - mean_speed[lo]
        turn = float(wrap_degrees(mean_dir[hi] - mean_dir[lo]))
        if abs(d_speed) <= speed_jump and abs(turn) <= direction_jump:
            continue
        # the first sample past half-way (of the speed, or of the direction when only the
        # direction jumps)
        sel = np.flatnonzero((bins >= lo) & (bins <= hi))
        if abs(d_speed) > speed_jump:
            half = 0.5 * (mean_speed[hi] + mean_speed[lo])
            crossed = sel[(speed[sel] > half) == (d_speed > 0)]
        else:
            rel = wrap_degrees(np.degrees(direction[sel]) - mean_dir[lo])
            crossed = sel[np.sign(turn) * rel > 0.5 * abs(turn)]
        when = t[crossed[0]] if crossed.size else t[sel[0]]
        if not changes or (when - changes[-1]).total_seconds() > 2 * window:
            changes.append(when)
    return changes


def evaluate(result: pd.DataFrame, truth: pd.DataFrame, *,
             thresholds: Thresholds | None = None,
             changes: list[pd.Timestamp] | None = None) -> dict:
    """Accuracy of an estimate against truth.

    Parameters
    ----------
    result : DataFrame
        Estimate in the results format (``docs/results-format.md``).
    truth : DataFrame
        Truth table of a simulation (``wind_speed`` [m/s], ``wind_direction`` [rad] and
        optionally positions, velocities and the turbulence-free ``*_mean`` columns).
    thresholds : Thresholds, optional
        For the convergence times.
    changes : list of Timestamp, optional
        Wind-change times; detected from the truth's mean wind when omitted.

    Returns
    -------
    dict
        ``wind_speed``/``wind_direction``/``position``/``velocity`` error statistics
        (RMSE, bias, mean absolute), ten-minute mean errors, and convergence times. Errors
        are estimate minus truth; the reference for the wind is the turbulence-free wind at
        the kite where the truth has it (the filter is not meant to resolve turbulence), and
        the instantaneous wind is reported beside it.
    """
    thresholds = thresholds or Thresholds()
    aligned = align_truth(result, truth)
    t = aligned.index
    secs = (t - t[0]).total_seconds().to_numpy()
    dt = float(np.median(np.diff(secs))) if len(secs) > 1 else 1.0
    converged = (result["converged"].to_numpy(dtype=bool) if "converged" in result.columns
                 else np.ones(len(result), dtype=bool))
    est_speed = result["wind_speed"].to_numpy(dtype=float)
    est_dir = result["wind_direction"].to_numpy(dtype=float)
    flying = np.isfinite(est_speed)
    out: dict = {"samples": int(flying.sum()),
                 "converged_share": float(converged[flying].mean()) if flying.any() else 0.0}

    def stats(err: np.ndarray, mask: np.ndarray) -> dict:
        e = err[mask & np.isfinite(err)]
        if e.size == 0:
            return {"n": 0, "rmse": None, "bias": None, "mae": None}
        return {"n": int(e.size), "rmse": float(np.sqrt(np.mean(e**2))),
                "bias": float(np.mean(e)), "mae": float(np.mean(np.abs(e)))}

    refs = {"instantaneous": ("wind_speed", "wind_direction")}
    if "wind_speed_mean" in aligned.columns:
        refs["mean"] = ("wind_speed_mean", "wind_direction_mean")
    for label, (sc, dc) in refs.items():
        e_s = est_speed - aligned[sc].to_numpy()
        e_d = wrap_degrees(est_dir - aligned[dc].to_numpy())
        out[f"wind_speed_{label}"] = stats(e_s, converged)
        out[f"wind_direction_{label}"] = stats(e_d, converged)
    for kind in ("position", "velocity"):
        cols = [f"{kind}_{a}" for a in "xyz"]
        if all(c in aligned.columns for c in cols) and all(c in result.columns for c in cols):
            diff = result[cols].to_numpy(dtype=float) - aligned[cols].to_numpy()
            norm = np.linalg.norm(diff, axis=1)
            e = norm[converged & np.isfinite(norm)]
            out[kind] = {"n": int(e.size), "mean_norm": float(e.mean()) if e.size else None,
                         "rmse_norm": float(np.sqrt(np.mean(e**2))) if e.size else None}

    # ten-minute means (scalar mean speed, vector-mean direction) over converged samples
    ref_s, ref_d = refs.get("mean", refs["instantaneous"])
    frame = pd.DataFrame({"est_speed": est_speed, "est_dir": est_dir,
                          "ref_speed": aligned[ref_s].to_numpy(),
                          "ref_dir": aligned[ref_d].to_numpy(), "ok": converged}, index=t)
    windows = []
    for start, grp in frame.groupby(frame.index.floor("10min")):
        g = grp[grp["ok"]].dropna()  # estimate and reference over the same samples
        if len(g) < 0.8 * 600.0 / dt:  # as the report's coverage threshold
            continue
        windows.append({
            "start": start.isoformat(),
            "speed_error": float(g["est_speed"].mean() - g["ref_speed"].mean()),
            "direction_error": float(wrap_degrees(
                vector_mean_direction(g["est_dir"].to_numpy())
                - vector_mean_direction(g["ref_dir"].to_numpy()))),
        })
    out["ten_minute"] = {
        "windows": windows,
        "max_abs_speed_error": max((abs(w["speed_error"]) for w in windows), default=None),
        "max_abs_direction_error": max((abs(w["direction_error"]) for w in windows), default=None),
    }

    # convergence times from the start and after each change, on a smoothed error
    n_smooth = max(int(round(thresholds.smoothing / dt)), 1)
    e_speed = _moving_average(est_speed - aligned[ref_s].to_numpy(), n_smooth)
    e_dir = _moving_average(wrap_degrees(est_dir - aligned[ref_d].to_numpy()), n_smooth)
    if changes is None:
        changes = detect_changes(truth)
    marks = [0.0]
    for c in sorted(changes):
        sec = (c - t[0]).total_seconds()
        if t[0] <= c <= t[-1] and sec - marks[-1] > thresholds.hold:
            marks.append(sec)
    ends = marks[1:] + [secs[-1] + dt]
    conv = []
    for start, end in zip(marks, ends, strict=True):
        conv.append({
            "after": "start" if start == 0.0 else (t[0] + pd.Timedelta(seconds=start)).isoformat(),
            "wind_speed_seconds": time_to_threshold(secs, e_speed, start=start, end=end,
                                                    threshold=thresholds.wind_speed,
                                                    hold=thresholds.hold),
            "wind_direction_seconds": time_to_threshold(secs, e_dir, start=start, end=end,
                                                        threshold=thresholds.wind_direction,
                                                        hold=thresholds.hold),
        })
    out["convergence"] = conv
    out["thresholds"] = {"wind_speed": thresholds.wind_speed,
                         "wind_direction": thresholds.wind_direction,
                         "hold": thresholds.hold, "smoothing": thresholds.smoothing}
    return out
