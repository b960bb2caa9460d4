"""Square-root unscented RTS smoother with bounded memory (checkpoint and recompute).

Notes
-----
The unscented RTS smoother (Särkkä 2008) needs, at each step ``k`` going backwards, the
filtered ``(x[k], P[k])``, the prediction ``(x⁻[k+1], P⁻[k+1])`` from it and their
cross-covariance ``C[k]``. Square-root and downdate-free: the joint covariance of
``(x[k+1], x[k])`` is the Gram matrix of the pre-array::

    [ √Wm dx̂_i | √(β-α²) dx̂̄ | Qs ]        dx̂_i = X̂_i - X̂_0 (propagated sigma points)
    [ √Wm dx_i  |      0      | 0  ]        dx_i = ±γ S[k][:, i]

whose LQ factor ``[[L11, 0], [L21, L22]]`` gives ``P⁻ = L11 L11ᵀ``, ``C = L21 L11ᵀ``, the gain
``G = C P⁻⁻¹ = L21 L11⁻¹`` and ``P[k] - G P⁻ Gᵀ = L22 L22ᵀ``. Hence::

    x_s[k] = x[k] + L21 L11⁻¹ (x_s[k+1] - x⁻[k+1]),
    S_s[k] = tria([L22, L21 (L11⁻¹ S_s[k+1])]),

sums of squares only, no downdate.

Memory: storing every step's factors for a 10-hour 100 Hz day (3.6 M steps, ``n = 14``) costs
about 13 GB. Instead the forward pass keeps only the prior ``(x, S)`` every
``checkpoint_every`` steps; the backward pass re-runs the (bit-identical) filter from each
checkpoint over its segment, keeping that segment's filtered factors and propagated sigma
points, and smooths the segment backwards. Work is one extra forward pass; memory is
``O(N / K + K)`` factors plus the outputs, which can be streamed to a ``sink``.

With ``cache_bytes`` the forward pass also keeps the factors of the last steps of the log, as
many as fit (``8 (n² + (2n + 1) n + 2n)`` bytes per step plus the filtered rows), and the
backward pass uses them instead of recomputing those segments: a log that fits whole costs
one filter pass less. The numbers are the same bits either way.

References
----------
S. Särkkä, "Unscented Rauch-Tung-Striebel smoother", IEEE Trans. Automatic Control 53(3),
2008, doi:10.1109/TAC.2008.919531.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import ConfigurationError
from . import _kernels
from ._compile import call_filter_chunk, call_smooth_segment
from .srukf import BlockSink, ProgressCallback, _check_dtype, _empty_seg, _prepare

__all__ = ["SmootherResult", "run_smoother"]


@dataclass(frozen=True)
class SmootherResult:
    """Output of :func:`run_smoother`.

    Attributes
    ----------
    x, std : ndarray, shape (N, n), or None
        Smoothed means and standard deviations (``None`` when streamed to ``sink``).
    x_filter, std_filter : ndarray, shape (N, n), or None
        Filtered means and standard deviations, identical to :func:`run_filter`'s (``None``
        when streamed to ``filter_sink`` or when ``sink`` is given without one).
    nis : ndarray, shape (N,)
        Normalised innovation squared of the forward filter per step (0 if nothing used).
    dof : ndarray, shape (N,), int32
        Number of measurement components used per step.
    rejected, accepted : ndarray, shape (m,), int64
        Per-measurement counts of gated-out and used samples.
    skipped_updates, skipped_predictions, nonfinite_predictions : int
        Forward-filter safety counters (see :class:`~kitewind.estimation.srukf.FilterResult`).
    smoother_fallbacks : int
        Backward steps that produced a non-finite result and kept the filtered estimate.
    """

    x: np.ndarray | None
    std: np.ndarray | None
    x_filter: np.ndarray | None
    std_filter: np.ndarray | None
    nis: np.ndarray
    dof: np.ndarray
    rejected: np.ndarray
    accepted: np.ndarray
    skipped_updates: int = 0
    skipped_predictions: int = 0
    nonfinite_predictions: int = 0
    smoother_fallbacks: int = 0


def run_smoother(fx: Any, hx: Any, *, x0: Any, S0: Any, u: Any, z: Any, Qs: Any, Rs: Any,
                 p: Any, dt: float, angle_mask: Any = None, alpha: float = 0.01,
                 beta: float = 2.0, kappa: float = 0.0,
                 gate_probability: float | None = 0.9999, x_min: Any = None,
                 x_max: Any = None, progress: ProgressCallback | None = None,
                 chunk: int = 10000, checkpoint_every: int = 1000, dtype: Any = np.float64,
                 sink: BlockSink | None = None,
                 filter_sink: BlockSink | None = None,
                 fx_next_input: bool = False, fx_into: Any = None,
                 hx_into: Any = None, return_filter: bool = True,
                 gate_mode: str = "reject", noise_from: Any = None,
                 offset_from: Any = None, noise_scale_from: Any = None,
                 z_columns: Any = None, cache_bytes: int = 0) -> SmootherResult:
    """Run the square-root UKF forward and the unscented RTS smoother backward.

    Parameters
    ----------
    fx, hx, x0, S0, u, z, Qs, Rs, p, dt, angle_mask, alpha, beta, kappa, gate_probability, \
x_min, x_max, fx_next_input, fx_into, hx_into, gate_mode, noise_from, offset_from, \
noise_scale_from
        As for :func:`kitewind.estimation.srukf.run_filter`.
    progress : callable, optional
        ``progress(done, total)`` with ``total = 2 N`` (forward pass, then the backward pass
        including its recomputation), called about once per ``chunk`` steps.
    chunk : int, optional
        Forward-pass steps per compiled call (progress granularity).
    checkpoint_every : int, optional
        Segment length ``K`` of the checkpoint-and-recompute scheme. Memory is about
        ``(N / K) (n² + n) 8 + K (3 n² + 2 n) 8`` bytes besides the outputs; results do not
        depend on ``K`` (bit-identical).
    dtype : numpy dtype, optional
        ``float64`` or ``float32`` for the output arrays (four ``(N, n)`` arrays: at
        3.6 M steps and ``n = 14`` they take 1.6 GB in float64, 0.8 GB in float32; stream them
        with ``sink``/``filter_sink`` for long logs).
    sink : callable, optional
        ``sink(start, stop, x_block, std_block)`` receives the smoothed rows
        ``start ≤ k < stop`` of each segment, segments in DESCENDING order (the backward pass);
        blocks are reused, copy them to keep them. Then ``x`` and ``std`` are ``None``.
    filter_sink : callable, optional
        The same for the filtered rows (same segments, same order). When ``sink`` is given and
        ``filter_sink`` is not, the filtered arrays are not kept.
    return_filter : bool, optional
        With ``False`` the filtered arrays are neither kept nor streamed (``x_filter`` and
        ``std_filter`` are ``None``): half the output memory when only the smoothed arrays
        are wanted in memory.
    cache_bytes : int, optional
        Memory for keeping the forward pass's per-step factors of the log's last steps, so
        that the backward pass does not recompute them (module notes). 0 (default):
        recompute every segment. Results do not depend on it (bit-identical).

    Returns
    -------
    SmootherResult

    Raises
    ------
    ConfigurationError
        For inconsistent shapes or invalid options.
    TypeError
        If ``fx`` or ``hx`` is not a numba ``@njit`` function.
    """
    prob = _prepare(fx, hx, x0=x0, S0=S0, u=u, z=z, Qs=Qs, Rs=Rs, p=p, dt=dt,
                    angle_mask=angle_mask, alpha=alpha, beta=beta, kappa=kappa,
                    gate_probability=gate_probability, x_min=x_min, x_max=x_max,
                    fx_next_input=fx_next_input, fx_into=fx_into, hx_into=hx_into,
                    gate_mode=gate_mode, noise_from=noise_from, offset_from=offset_from,
                    noise_scale_from=noise_scale_from, z_columns=z_columns)
    dtype = _check_dtype(dtype)
    if int(checkpoint_every) < 1:
        raise ConfigurationError(f"checkpoint_every must be >= 1, got {checkpoint_every}")
    N, n, m = prob.n_steps, prob.n, prob.Rs.shape[0]
    K = min(int(checkpoint_every), N)
    chunk = max(int(chunk), 1)
    n_seg = -(-N // K)
    head = prob.kernel_head()
    models = prob.models()
    w = prob.weights

    # The last steps whose factors fit in cache_bytes are kept by the forward pass; the
    # cached part starts on a segment boundary c0.
    per_step = 8 * (n * n + (2 * n + 1) * n + 2 * n) + 2 * np.dtype(dtype).itemsize * n
    fit = max(int(cache_bytes), 0) // per_step
    c0 = min(-(-max(N - fit, 0) // K) * K, N)
    n_cache = N - c0
    cache = _empty_seg(n) if n_cache == 0 else (
        np.empty((n_cache, n)), np.empty((n_cache, n, n)), np.empty((n_cache, 2 * n + 1, n)),
        np.empty((n_cache, n)))
    cache_f = (np.empty((n_cache, n), dtype=dtype), np.empty((n_cache, n), dtype=dtype))

    # Forward pass: NIS, counts and checkpoints (and the factors of the cached part).
    x = prob.x0.copy()
    S = prob.S0.copy()
    nis = np.zeros(N)
    dof = np.zeros(N, dtype=np.int32)
    rej = np.zeros(m, dtype=np.int64)
    acc = np.zeros(m, dtype=np.int64)
    stats = np.zeros(_kernels.N_STATS, dtype=np.int64)
    ck_x = np.empty((n_seg, n))
    ck_S = np.empty((n_seg, n, n))
    none_out = np.empty((0, n), dtype=dtype)
    no_seg = _empty_seg(n)
    total = 2 * N
    for k0 in range(0, N, chunk):
        k1 = min(k0 + chunk, N)
        for a, b in ((k0, min(k1, c0)), (max(k0, c0), k1)):
            if a >= b:
                continue
            if a < c0:
                call_filter_chunk(*models, x, S, *head, a, b, N, 0, none_out, none_out, nis,
                                  dof, rej, acc, stats, K, ck_x, ck_S, *no_seg)
            else:
                rows = slice(a - c0, b - c0)
                call_filter_chunk(*models, x, S, *head, a, b, N, a, cache_f[0][rows],
                                  cache_f[1][rows], nis, dof, rej, acc, stats, K, ck_x, ck_S,
                                  *(c[rows] for c in cache))
        if progress is not None:
            progress(k1, total)

    # Backward pass, segment by segment from the end.
    keep_filter = return_filter and (sink is None or filter_sink is not None)
    if sink is None:
        xs_all = np.empty((N, n), dtype=dtype)
        ss_all = np.empty((N, n), dtype=dtype)
    if keep_filter and filter_sink is None:
        xf_all = np.empty((N, n), dtype=dtype)
        sf_all = np.empty((N, n), dtype=dtype)
    seg_xf = np.empty((K, n))
    seg_Sf = np.empty((K, n, n))
    seg_Xp = np.empty((K, 2 * n + 1, n))
    seg_xpr = np.empty((K, n))
    blk_xf = np.empty((K, n), dtype=dtype)
    blk_sf = np.empty((K, n), dtype=dtype)
    blk_xs = np.empty((K, n), dtype=dtype)
    blk_ss = np.empty((K, n), dtype=dtype)
    xs = np.zeros(n)
    Ss = np.zeros((n, n))
    nis_scratch = nis  # the recomputation rewrites identical values
    dummy_rej = np.zeros(m, dtype=np.int64)
    dummy_acc = np.zeros(m, dtype=np.int64)
    dummy_stats = np.zeros(_kernels.N_STATS, dtype=np.int64)
    no_ck = (np.empty((0, n)), np.empty((0, n, n)))
    last_report = N
    for s in range(n_seg - 1, -1, -1):
        a = s * K
        b = min(a + K, N)
        L = b - a
        if a >= c0:  # kept by the forward pass
            rows = slice(a - c0, b - c0)
            seg = tuple(c[rows] for c in cache)
            fx_rows, fs_rows = cache_f[0][rows], cache_f[1][rows]
        else:
            x = ck_x[s].copy()
            S = ck_S[s].copy()
            call_filter_chunk(*models, x, S, *head, a, b, N, a, blk_xf, blk_sf, nis_scratch,
                              dof, dummy_rej, dummy_acc, dummy_stats, 0, *no_ck, seg_xf, seg_Sf,
                              seg_Xp, seg_xpr)
            seg = (seg_xf, seg_Sf, seg_Xp, seg_xpr)
            fx_rows, fs_rows = blk_xf[:L], blk_sf[:L]
        call_smooth_segment(a, b, N, prob.Qs, w.gamma, w.wm, w.c, *seg, xs, Ss, blk_xs,
                            blk_ss, stats)
        if sink is None:
            xs_all[a:b] = blk_xs[:L]
            ss_all[a:b] = blk_ss[:L]
        else:
            sink(a, b, blk_xs[:L], blk_ss[:L])
        if filter_sink is not None and return_filter:
            filter_sink(a, b, fx_rows, fs_rows)
        elif keep_filter:
            xf_all[a:b] = fx_rows
            sf_all[a:b] = fs_rows
        done = N + (N - a)
        if progress is not None and (done - last_report >= chunk or a == 0):
            progress(done, total)
            last_report = done

    return SmootherResult(
        x=xs_all if sink is None else None, std=ss_all if sink is None else None,
        x_filter=xf_all if keep_filter and filter_sink is None else None,
        std_filter=sf_all if keep_filter and filter_sink is None else None,
        nis=nis, dof=dof, rejected=rej, accepted=acc,
        skipped_updates=int(stats[_kernels.SKIPPED_UPDATES]),
        skipped_predictions=int(stats[_kernels.SKIPPED_PREDICTIONS]),
        nonfinite_predictions=int(stats[_kernels.NONFINITE_PREDICTIONS]),
        smoother_fallbacks=int(stats[_kernels.SMOOTHER_FALLBACKS]))
