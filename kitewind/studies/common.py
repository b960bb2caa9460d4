"""Pieces shared by the studies: running cases in parallel, error series, cycle detection."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..estimation.evaluation import align_truth, times_of, wrap_degrees

ProgressCallback = Callable[[int, int], None]

SETUPS: tuple[str, ...] = ("ground", "airborne", "gps")


def run_cases(func: Callable[..., Any], cases: list[dict], *, workers: int = 1,
              progress: ProgressCallback | None = None) -> list[Any]:
    """Run ``func(**case)`` for every case, in parallel processes when ``workers > 1``.

    Results come back in the order of ``cases``; ``progress(done, total)`` after each case.
    """
    total = len(cases)
    results: list[Any] = [None] * total
    if workers <= 1:
        for i, case in enumerate(cases):
            results[i] = func(**case)
            if progress:
                progress(i + 1, total)
        return results
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futures = {pool.submit(func, **case): i for i, case in enumerate(cases)}
        for done, fut in enumerate(as_completed(futures), start=1):
            results[futures[fut]] = fut.result()
            if progress:
                progress(done, total)
    return results


def error_series(frame: pd.DataFrame, truth: pd.DataFrame) -> pd.DataFrame:
    """Per-step errors of an estimate against truth (estimate minus truth).

    Columns: ``speed_error`` and ``direction_error`` against the turbulence-free wind
    [m/s], [deg]; ``speed_error_inst``, ``direction_error_inst`` against the instantaneous
    wind; ``wind_vector_error`` = |w_hat - w_xy| (paper's e_w) [m/s]; ``position_error``,
    ``velocity_error`` norms [m], [m/s]; ``seconds`` since the truth's start.
    """
    aligned = align_truth(frame, truth)
    t0 = times_of(truth)[0]
    out = pd.DataFrame(index=aligned.index)
    out["seconds"] = (aligned.index - t0).total_seconds()
    est_s = frame["wind_speed"].to_numpy(float)
    est_d = frame["wind_direction"].to_numpy(float)
    ref_s = "wind_speed_mean" if "wind_speed_mean" in aligned else "wind_speed"
    ref_d = "wind_direction_mean" if "wind_direction_mean" in aligned else "wind_direction"
    out["speed_error"] = est_s - aligned[ref_s].to_numpy()
    out["direction_error"] = wrap_degrees(est_d - aligned[ref_d].to_numpy())
    out["speed_error_inst"] = est_s - aligned["wind_speed"].to_numpy()
    out["direction_error_inst"] = wrap_degrees(est_d - aligned["wind_direction"].to_numpy())
    if {"wind_x", "wind_y"} <= set(aligned.columns):
        ex = frame["wind_x"].to_numpy() - aligned["wind_x"].to_numpy()
        ey = frame["wind_y"].to_numpy() - aligned["wind_y"].to_numpy()
        out["wind_vector_error"] = np.hypot(ex, ey)
    for kind in ("position", "velocity"):
        cols = [f"{kind}_{a}" for a in "xyz"]
        if all(c in aligned.columns for c in cols):
            out[f"{kind}_error"] = np.linalg.norm(frame[cols].to_numpy(float)
                                                  - aligned[cols].to_numpy(), axis=1)
    out["converged"] = frame["converged"].to_numpy(bool) if "converged" in frame else True
    return out


def cycle_bounds(seconds: np.ndarray, tether_length: np.ndarray, *,
                 min_period: float = 30.0) -> list[tuple[float, float]]:
    """Pumping cycles as (start, end) times, from the minima of the tether length.

    A cycle starts where reel-out begins: the tether length reaches a local minimum
    (smoothed over 5 s); minima closer than ``min_period`` are merged. [s]
    """
    ok = np.isfinite(tether_length)
    t, length = seconds[ok], tether_length[ok]
    if t.size < 10:
        return []
    dt = float(np.median(np.diff(t)))
    w = max(int(5.0 / dt), 1)
    smooth = np.convolve(np.pad(length, (w // 2, w - 1 - w // 2), mode="edge"),
                         np.ones(w) / w, mode="valid")
    span = max(int(min_period / (2 * dt)), 1)
    minima = []
    for i in range(span, smooth.size - span):
        window = smooth[i - span:i + span + 1]
        if smooth[i] == window.min() and window.max() - smooth[i] > 5.0:
            if not minima or t[i] - minima[-1] >= min_period:
                minima.append(float(t[i]))
    return list(zip(minima[:-1], minima[1:], strict=True))


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON, NaN as null."""

    def clean(obj: Any) -> Any:
        if isinstance(obj, dict):
            return {str(k): clean(v) for k, v in obj.items()}
        if isinstance(obj, list | tuple):
            return [clean(v) for v in obj]
        if isinstance(obj, np.generic):
            obj = obj.item()
        if isinstance(obj, float) and not math.isfinite(obj):
            return None
        return obj

    path.write_text(json.dumps(clean(data), indent=2) + "\n")


def markdown_table(header: Iterable[str], rows: Iterable[Iterable[Any]]) -> str:
    """A GitHub-flavoured markdown table."""
    header = list(header)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        cells = []
        for v in row:
            if isinstance(v, float):
                cells.append("n/a" if not math.isfinite(v) else f"{v:.2f}")
            else:
                cells.append(str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
