"""How an estimate fits each sensor: its residuals against the noise the filter assumed.

:func:`sensor_fit` evaluates the measurement model at the estimate's states (smoothed,
or filtered when not smoothed) and compares each measured channel with it, in the units
of the channel, over blocks of the flying part spread evenly through it:

- ``rms_over_noise``: the residual's RMS over the channel's noise as the filter used it
  (the tuning's standard deviation, with the model-error terms the model adds to it;
  :func:`kitewind.estimation.srukf.run_filter`'s ``noise_from`` and ``noise_scale_from``).
  About 1 for a white sensor whose noise the tuning states; the estimate itself takes up
  some of the noise, so somewhat below 1 on a log that meets the filter's assumptions.
- ``robust_over_noise``: the same from the median of the residual's size over the noise
  (×1.4826: the RMS of a normal distribution centred on zero), so a bias counts as in the
  RMS but a few spikes do not. It is what :func:`kitewind.estimation.estimate` warns on
  (above :data:`MISFIT_RATIO`).
- ``autocorrelation_1s``: the residual's autocorrelation at a lag of one second. About 0
  for white sensor noise, as the filter assumes.

The noise is evaluated at the estimate's states, where the filter evaluates it at each
step's prior mean, and without the soft gate's inflation of an outlier's variance: the
figures are the filter's assumption to that approximation. The fit is empty when no step
lies outside the burn-ins and restarts (a filter that never settled: the converged share
and the restarts say so).

Far above 1 means the model cannot follow the channel: a unit or a sign, a wrong system
file, a sensor that reads something else. Well below 1 with a high autocorrelation is what
a logged product that is already filtered gives (a fused GPS and IMU position, a
low-passed force): its residuals are small but not white, and the tuning's larger noise
stands for their time correlation (docs/validation.md, item 25). Neither moves the
estimate: this is a report on it.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np

from ..circular import wrap_radians
from ..model import pointmass as kite_model
from ..model import spec
from .problem import FilterProblem

__all__ = ["MISFIT_RATIO", "SENSOR_FIT_BLOCK_SECONDS", "SENSOR_FIT_SAMPLES", "sensor_fit"]

#: Steps evaluated at most (the model once per step: about 0.15 s for the default).
SENSOR_FIT_SAMPLES = 20_000

#: Length of each block of consecutive steps. [s]
SENSOR_FIT_BLOCK_SECONDS = 20.0

#: ``robust_over_noise`` above which :func:`kitewind.estimation.estimate` warns that the
#: model does not follow a channel. [-]
MISFIT_RATIO = 3.0


def _blocks(valid: np.ndarray, block: int, count: int) -> list[np.ndarray]:
    """Up to ``count`` runs of ``block`` valid steps, spread evenly over the valid ones."""
    idx = np.flatnonzero(valid)
    if idx.size == 0 or block <= 0 or count <= 0:
        return []
    if idx.size <= block * count:
        starts = np.arange(0, idx.size, block)
    else:
        starts = np.linspace(0, idx.size - block, count).astype(np.int64)
    return [idx[a:a + block] for a in starts]


def sensor_fit(problem: FilterProblem, rows: np.ndarray, *,
               exclude: Iterable[tuple[int, int]] = (),
               max_samples: int = SENSOR_FIT_SAMPLES,
               block_seconds: float = SENSOR_FIT_BLOCK_SECONDS) -> dict[str, dict[str, Any]]:
    """Per measured channel, the estimate's residuals against the filter's noise.

    Parameters
    ----------
    problem : FilterProblem
        The run's problem (inputs, measurements, parameters, noise), on the filter clock.
    rows : ndarray, shape (N, n)
        The estimate's states at the problem's steps (float32 or float64).
    exclude : iterable of (int, int)
        Step ranges ``[a, b)`` left out (the burn-ins, a lost filter's restart).
    max_samples : int
        Steps evaluated at most, in blocks of ``block_seconds``.
    block_seconds : float
        Length of each block of consecutive steps (the autocorrelation's lag is taken
        within a block). [s]

    Returns
    -------
    dict
        Channel name -> ``samples``, ``residual_mean`` and ``residual_rms`` (the channel's
        units), ``noise`` (the median standard deviation the filter used),
        ``rms_over_noise``, ``robust_over_noise`` and ``autocorrelation_1s`` (``None`` when
        no two samples of a block are a second apart: a channel logged less often than once
        a second). Channels the log does not measure, and inputs, are absent.
    """
    n_steps = min(int(rows.shape[0]), int(problem.u.shape[0]))
    valid = np.ones(n_steps, dtype=bool)
    for a, b in exclude:
        valid[max(a, 0):min(b, n_steps)] = False
    block = min(max(int(round(block_seconds / problem.dt)), 1), max(max_samples, 1))
    blocks = _blocks(valid, block, max(max_samples // block, 1))
    if not blocks:
        return {}
    steps = np.concatenate(blocks)
    cols = np.asarray(problem.z_columns, dtype=np.int64)
    z = np.asarray(problem.z[steps], dtype=np.float64)
    h = np.full((steps.size, kite_model.NZ), np.nan)
    out = np.empty(kite_model.NZ)
    p = np.asarray(problem.p, dtype=np.float64)
    for i, k in enumerate(steps):
        x = np.asarray(rows[k], dtype=np.float64)
        if np.all(np.isfinite(x)):
            h[i] = kite_model.hx_into(x, np.asarray(problem.u[k], dtype=np.float64), p, out)
    # block boundaries: the lag is taken within a block only
    block_id = np.concatenate([np.full(b.size, i) for i, b in enumerate(blocks)])
    lag = max(int(round(1.0 / problem.dt)), 1)
    same = (block_id[lag:] == block_id[:-lag]) & (steps[lag:] - steps[:-lag] == lag)
    fit: dict[str, dict[str, Any]] = {}
    for c, j in enumerate(cols):
        # as the filter's measurement update: a NaN offset, scale or model std is no term
        model = h[:, j].copy()
        if problem.offset_from[j] >= 0:
            off = h[:, problem.offset_from[j]]
            model += np.where(np.isfinite(off), off, 0.0)
        noise = np.full(steps.size, float(problem.Rs[j]))
        if problem.noise_scale_from[j] >= 0:
            scale = h[:, problem.noise_scale_from[j]]
            noise = np.where(scale > 0, noise * scale, noise)  # False for NaN too
        if problem.noise_from[j] >= 0:
            extra = h[:, problem.noise_from[j]]
            noise = np.where(np.isfinite(extra), np.hypot(noise, extra), noise)
        r = z[:, c] - model
        if problem.angle_mask[j]:
            r = wrap_radians(r)
        ok = np.isfinite(r) & np.isfinite(noise) & (noise > 0)
        if not ok.any():
            continue
        e = np.where(ok, r / np.where(ok, noise, 1.0), np.nan)
        mean_e = np.nanmean(e)
        d = e - mean_e
        pair = same & ok[lag:] & ok[:-lag]
        var = np.nanmean(d * d)
        ac = (float(np.mean(d[lag:][pair] * d[:-lag][pair]) / var)
              if pair.any() and var > 0 else None)
        fit[spec.CHANNEL_NAMES[j]] = {
            "samples": int(ok.sum()),
            "residual_mean": float(np.mean(r[ok])),
            "residual_rms": float(np.sqrt(np.mean(r[ok] ** 2))),
            "noise": float(np.median(noise[ok])),
            "rms_over_noise": float(np.sqrt(np.nanmean(e * e))),
            # the same scale from the median of |e| (a bias counts, as in the RMS): what a
            # few spikes (which the filter's soft gate down-weights) do not move
            "robust_over_noise": float(1.4826 * np.nanmedian(np.abs(e))),
            "autocorrelation_1s": ac,
        }
    return fit
