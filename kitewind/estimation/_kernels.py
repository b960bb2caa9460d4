"""Compiled per-step kernels of the square-root UKF and the unscented RTS smoother.

Private: the public entry points are :func:`kitewind.estimation.srukf.run_filter` and
:func:`kitewind.estimation.smoother.run_smoother`. Every kernel takes the model functions as
numba first-class functions (``FunctionType``) so that the compiled loops can be cached on disk
(``cache=True``) independently of which model is plugged in.

All dense kernels live in this one file on purpose: numba's on-disk cache only notices edits
to the source file of the function it compiled, so a helper in another file could change
without invalidating the cached filter loop.

Pre-arrays (``n`` states, ``mu`` used measurements, ``sw = √Wm``, ``sc = √(β - α²)``,
``d_i = Y_i - Y_0`` the sigma-point deviations from the first point, ``d̄ = Wm Σ d_i``). The
columns of each ``+``/``-`` point pair are combined orthogonally,
``[p, q] → [(p + q)/√2, (p - q)/√2]``, giving ``E = sw (d⁺ + d⁻)/√2`` and
``F = sw (d⁺ - d⁻)/√2``; the deviations ``±γ S[:, i]`` of the points drawn from a factor ``S``
then become ``[0 | √2 sw γ S] = [0 | S]``, which leaves known zeros that
:func:`tria_split` skips::

    time update:  tria([Qs | sw d_1 … sw d_2n | sc d̄])                    → S⁻
    measurement:  T = tria([diag Rs | E_z | sc dz̄])
                  tria([[T, F_z], [0, S⁻]])        → [[L11, 0], [L21, L22]]
    smoother:     T = tria([Qs | E | sc d̄])
                  tria([[T, F], [0, S_f]])         → [[L11, 0], [L21, L22]]
                  S_s = tria([L22 | L21 L11⁻¹ S_s'])
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Reassociation lets LLVM vectorise the dot products; ``nnan``/``ninf`` are deliberately NOT
# enabled so that the finiteness checks that keep NaN out of the filter are not optimised away.
FASTMATH = {"nsz", "arcp", "contract", "reassoc"}

# ---------------------------------------------------------------- dense kernels

@njit(cache=True, fastmath=FASTMATH)
def tria_split(A: np.ndarray, r: int, c: int, r1: int,
               v: np.ndarray) -> None:  # pragma: no cover
    """Triangularise the leading ``r × c`` block of ``A`` in place (an LQ decomposition).

    On exit ``A[:r, :r]`` holds the lower-triangular ``L`` with non-negative diagonal and
    ``L Lᵀ = A₀ A₀ᵀ`` (``A₀`` the input block); ``A[:r, r:c]`` is zero. This is the triangular
    factor of a QR of ``A₀ᵀ`` (``Q`` is never formed). Only orthogonal transformations of the
    pre-array are applied, so the result is a square root of a positive semidefinite matrix
    by construction: there is no downdate.

    Structure: the first ``r1`` columns of the first ``r1`` rows must already be lower
    triangular (``A[k, k+1:r1] == 0`` for ``k < r1``, for example a diagonal ``Rs`` block or a
    triangular ``Qs``). Row ``k < r1`` is then reflected over column ``k`` and columns
    ``r1..c-1`` only, which saves the work on the known zeros. ``r1 = 0`` is a plain LQ.

    Parameters
    ----------
    A : ndarray, shape (≥ r, ≥ c), C-ordered
        Pre-array, overwritten.
    r, c : int
        Rows and columns of the block, ``c ≥ r``.
    r1 : int
        Number of leading rows/columns with the triangular structure above, ``0 ≤ r1 ≤ r``.
    v : ndarray, shape (≥ c,)
        Work vector.
    """
    for k in range(r):
        ak = A[k]
        j0 = r1 if k < r1 else k + 1
        a0 = ak[k]
        tail = 0.0
        for j in range(j0, c):
            tail += ak[j] * ak[j]
        if not (tail > 0.0):
            if tail != tail:  # NaN: poison the block so the caller's finiteness check fires
                ak[k] = np.nan
            continue
        s = tail + a0 * a0
        nrm = math.sqrt(s)
        alpha = -nrm if a0 >= 0.0 else nrm
        v0 = a0 - alpha
        beta = 2.0 / (tail + v0 * v0)
        # apply the reflection to the rows below, four at a time (instruction-level
        # parallelism on these short rows), then the remainder
        i = k + 1
        while i + 3 < r:
            a1 = A[i]
            a2 = A[i + 1]
            a3 = A[i + 2]
            a4 = A[i + 3]
            d1 = a1[k] * v0
            d2 = a2[k] * v0
            d3 = a3[k] * v0
            d4 = a4[k] * v0
            for j in range(j0, c):
                w = ak[j]
                d1 += a1[j] * w
                d2 += a2[j] * w
                d3 += a3[j] * w
                d4 += a4[j] * w
            d1 *= beta
            d2 *= beta
            d3 *= beta
            d4 *= beta
            a1[k] -= d1 * v0
            a2[k] -= d2 * v0
            a3[k] -= d3 * v0
            a4[k] -= d4 * v0
            for j in range(j0, c):
                w = ak[j]
                a1[j] -= d1 * w
                a2[j] -= d2 * w
                a3[j] -= d3 * w
                a4[j] -= d4 * w
            i += 4
        while i < r:
            ai = A[i]
            d = ai[k] * v0
            for j in range(j0, c):
                d += ai[j] * ak[j]
            d *= beta
            ai[k] -= d * v0
            for j in range(j0, c):
                ai[j] -= d * ak[j]
            i += 1
        ak[k] = alpha
        for j in range(j0, c):
            ak[j] = 0.0
    for k in range(r):
        if A[k, k] < 0.0:
            for i in range(k, r):
                A[i, k] = -A[i, k]


@njit(cache=True, fastmath=FASTMATH)
def tria(A: np.ndarray, r: int, c: int, v: np.ndarray) -> None:  # pragma: no cover
    """Plain LQ triangularisation of ``A[:r, :c]`` (:func:`tria_split` with ``r1 = 0``)."""
    tria_split(A, r, c, 0, v)


@njit(cache=True, fastmath=FASTMATH)
def solve_lower_vec(L: np.ndarray, r0: int, c0: int, n: int,
                    b: np.ndarray) -> None:  # pragma: no cover
    """Solve ``L y = b`` in place for the lower-triangular block ``L[r0:r0+n, c0:c0+n]``.

    A zero (or non-positive) pivot marks a direction without information (for example a
    parameter frozen with zero variance); its component is set to zero, which is the
    minimum-norm choice when the matching off-diagonal entries vanish too.
    """
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= L[r0 + i, c0 + j] * b[j]
        d = L[r0 + i, c0 + i]
        b[i] = s / d if d > 0.0 else 0.0


@njit(cache=True, fastmath=FASTMATH)
def solve_lower_mat(L: np.ndarray, r0: int, c0: int, n: int, B: np.ndarray,
                    ncols: int) -> None:  # pragma: no cover
    """Solve ``L Y = B`` in place for ``ncols`` columns of ``B`` (see :func:`solve_lower_vec`)."""
    for i in range(n):
        d = L[r0 + i, c0 + i]
        for j in range(i):
            lij = L[r0 + i, c0 + j]
            if lij != 0.0:
                for q in range(ncols):
                    B[i, q] -= lij * B[j, q]
        if d > 0.0:
            inv = 1.0 / d
            for q in range(ncols):
                B[i, q] *= inv
        else:
            for q in range(ncols):
                B[i, q] = 0.0


@njit(cache=True, fastmath=FASTMATH)
def row_norms(S: np.ndarray, n: int, out: np.ndarray) -> None:  # pragma: no cover
    """Standard deviations ``out[a] = √(Σ_b S[a, b]²)`` (``P = S Sᵀ``)."""
    for a in range(n):
        s = 0.0
        for b in range(n):
            s += S[a, b] * S[a, b]
        out[a] = math.sqrt(s)


@njit(cache=True)
def all_finite(A: np.ndarray, r: int, c: int) -> bool:  # pragma: no cover
    """True if the leading ``r × c`` block of ``A`` holds only finite numbers."""
    for i in range(r):
        for j in range(c):
            if not np.isfinite(A[i, j]):
                return False
    return True


@njit(cache=True)
def merwe_sigma_points(x: np.ndarray, S: np.ndarray, gamma: float,
                       out: np.ndarray) -> None:  # pragma: no cover - compiled
    """Write the ``2n + 1`` sigma points ``x, x + γ S[:, i], x - γ S[:, i]`` into ``out``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Mean.
    S : ndarray, shape (n, n)
        Any square root of the covariance, ``P = S Sᵀ`` (the filter uses lower-triangular).
    gamma : float
        Spread ``γ``.
    out : ndarray, shape (2n + 1, n)
        Output; row ``0`` is ``x``, rows ``1..n`` the plus points, ``n+1..2n`` the minus points.
    """
    n = x.shape[0]
    for a in range(n):
        out[0, a] = x[a]
    for i in range(n):
        for a in range(n):
            g = gamma * S[a, i]
            out[1 + i, a] = x[a] + g
            out[1 + n + i, a] = x[a] - g


# ---------------------------------------------------------------- filter kernels

# stats[] slots
SKIPPED_UPDATES = 0      # measurement updates dropped for a non-finite result
SKIPPED_PREDICTIONS = 1  # time updates replaced by the identity map (non-finite fx)
NONFINITE_PREDICTIONS = 2  # measurement components dropped because hx was non-finite
SMOOTHER_FALLBACKS = 3   # smoother steps that fell back to the filtered estimate
N_STATS = 4

TWO_PI = 2.0 * math.pi
SQRT2 = math.sqrt(2.0)
INV_SQRT2 = 1.0 / SQRT2


@njit(cache=True, fastmath=FASTMATH)
def wrap_angle(a: float) -> float:  # pragma: no cover
    """Wrap an angle to ``(-π, π]``. [rad]"""
    if -math.pi < a <= math.pi:
        return a
    return a - TWO_PI * math.ceil((a - math.pi) / TWO_PI)


@njit(cache=True, fastmath=FASTMATH)
def measurement_update(hx, hxi, use_into, x, S, uk, zk, p, Rs, angle, noise_from,
                       offset_from, noise_scale_from, gamma, wm, c, gate, X, Z, A1, A2, v, idx,
                       nu, dzb, rej, acc, stats):  # pragma: no cover
    """One downdate-free square-root measurement update, in place on ``x`` and ``S``.

    ``noise_from[j] >= 0`` names an auxiliary output of ``hx`` whose value at the mean
    sigma point is a model standard deviation of channel ``j`` (added in quadrature to
    ``Rs[j]``): a measurement model can say where it is less sure of itself.
    ``noise_scale_from[j] >= 0`` names an auxiliary output whose value at the mean sigma
    point multiplies ``Rs[j]`` (a sensor whose noise follows its own gain, in the units of
    its reading: a pitot whose scale is a state).
    ``offset_from[j] >= 0`` names an auxiliary output whose value at the mean sigma point
    is added to channel ``j`` of every sigma point: a correction evaluated once, at the
    prior mean, which the update therefore does not learn from.

    Returns ``(nis, dof)``; ``dof = 0`` when nothing was used (then ``nis = 0``).
    """
    n = x.shape[0]
    m = zk.shape[0]
    ns = 2 * n
    any_meas = False
    for j in range(m):
        if np.isfinite(zk[j]):
            any_meas = True
            break
    if not any_meas:
        return 0.0, 0
    rsoft = np.empty(m)
    merwe_sigma_points(x, S, gamma, X)
    if use_into:
        for i in range(ns + 1):
            hxi(X[i], uk, p, Z[i])
    else:
        for i in range(ns + 1):
            zi = hx(X[i], uk, p)
            for j in range(m):
                Z[i, j] = zi[j]
    # typed int64 from the start: a literal 0 here made numba compile tria_split and
    # solve_lower_vec a second and third time for its transient Literal[int](0) type
    mu = np.int64(0)
    for j in range(m):
        if not np.isfinite(zk[j]):
            continue
        jo = offset_from[j]
        if jo >= 0:
            off = Z[0, jo]
            if off == off:  # not NaN
                for i in range(ns + 1):
                    Z[i, j] += off
        z0 = Z[0, j]
        sq = 0.0
        sm = 0.0
        if angle[j]:
            for i in range(1, ns + 1):
                d = wrap_angle(Z[i, j] - z0)
                Z[i, j] = d
                sm += d
                sq += d * d
        else:
            for i in range(1, ns + 1):
                d = Z[i, j] - z0
                Z[i, j] = d
                sm += d
                sq += d * d
        dbar = wm * sm
        r_j = Rs[j]
        js = noise_scale_from[j]
        if js >= 0:
            f = Z[0, js]
            if f > 0.0:  # False for NaN too
                r_j *= f
        jn = noise_from[j]
        if jn >= 0:
            extra = Z[0, jn]
            if extra == extra:  # not NaN
                r_j = math.sqrt(r_j * r_j + extra * extra)
        s_jj = wm * sq + c * dbar * dbar + r_j * r_j
        innov = zk[j] - (z0 + dbar)
        if angle[j]:
            innov = wrap_angle(innov)
        if not (np.isfinite(s_jj) and np.isfinite(innov) and s_jj > 0.0):
            stats[NONFINITE_PREDICTIONS] += 1
            continue
        if innov * innov > abs(gate) * s_jj:
            rej[j] += 1
            if gate > 0.0:
                continue
            # soft gate (gate < 0): keep the measurement but inflate its variance until its
            # normalised innovation equals the threshold (a Huber-type bounded influence), so
            # a persistent mismatch still pulls the state back instead of leaving it open loop
            r_j = math.sqrt(innov * innov / abs(gate) - (s_jj - r_j * r_j))
        else:
            acc[j] += 1
        idx[mu] = j
        nu[mu] = innov
        dzb[mu] = dbar
        rsoft[mu] = r_j
        mu += 1
    if mu == 0:
        return 0.0, 0
    # Pair-rotated pre-array: the columns of the +/- points are combined orthogonally,
    # [p, q] -> [(p + q)/√2, (p - q)/√2], so that the state rows become [0 | S] exactly.
    sw = math.sqrt(wm)
    sc = math.sqrt(c)
    h = sw * INV_SQRT2
    # Stage 1: T Tᵀ = E Eᵀ + c dz̄ dz̄ᵀ + diag(Rs²)        (A1 = [diag Rs | E | sc dz̄])
    for t in range(mu):
        j = idx[t]
        a1 = A1[t]
        for q in range(mu):
            a1[q] = 0.0
        a1[t] = rsoft[t]
        for i in range(n):
            a1[mu + i] = h * (Z[1 + i, j] + Z[1 + n + i, j])
        a1[mu + n] = sc * dzb[t]
    tria_split(A1, mu, mu + n + 1, mu, v)
    # Stage 2: [[T, F], [0, √2 sw γ S]] -> [[L11, 0], [L21, L22]]
    g2 = sw * gamma * SQRT2
    r = mu + n
    for t in range(mu):
        j = idx[t]
        a2 = A2[t]
        a1 = A1[t]
        for q in range(mu):
            a2[q] = a1[q]
        for i in range(n):
            a2[mu + i] = h * (Z[1 + i, j] - Z[1 + n + i, j])
    for a in range(n):
        a2 = A2[mu + a]
        for q in range(mu):
            a2[q] = 0.0
        for i in range(n):
            a2[mu + i] = g2 * S[a, i]
    tria_split(A2, r, r, mu, v)
    for t in range(mu):
        v[t] = nu[t]
    solve_lower_vec(A2, 0, 0, mu, v)
    nis = 0.0
    for t in range(mu):
        nis += v[t] * v[t]
    ok = np.isfinite(nis) and all_finite(A2, r, r)
    if ok:
        for t in range(mu):
            if not (A2[t, t] > 0.0):
                ok = False
    if not ok:
        stats[SKIPPED_UPDATES] += 1
        return 0.0, 0
    for a in range(n):
        a2 = A2[mu + a]
        dx = 0.0
        for t in range(mu):
            dx += a2[t] * v[t]
        x[a] += dx
        for b in range(n):
            S[a, b] = a2[mu + b] if b <= a else 0.0
    return nis, mu


@njit(cache=True, fastmath=FASTMATH)
def time_update(fx, fxi, use_into, x, S, uk, p, dt, Qs, gamma, wm, c, X, Xp, TU, v, xn,
                stats):  # pragma: no cover
    """One downdate-free square-root time update, in place on ``x`` and ``S``.

    ``Xp`` receives the propagated sigma points (the smoother reuses them). If the model
    returns a non-finite value the step falls back to the identity map plus process noise.
    Pre-array ``[Qs | √Wm d_1 … √Wm d_2n | √(β-α²) d̄]`` (``Qs`` lower-triangular first).
    """
    n = x.shape[0]
    ns = 2 * n
    merwe_sigma_points(x, S, gamma, X)
    if use_into:
        for i in range(ns + 1):
            fxi(X[i], uk, p, dt, Xp[i])
    else:
        for i in range(ns + 1):
            xi = fx(X[i], uk, p, dt)
            for a in range(n):
                Xp[i, a] = xi[a]
    ok = all_finite(Xp, ns + 1, n)
    sw = math.sqrt(wm)
    sc = math.sqrt(c)
    for _attempt in range(2):
        if not ok:
            stats[SKIPPED_PREDICTIONS] += 1
            for i in range(ns + 1):
                for a in range(n):
                    Xp[i, a] = X[i, a]
        for a in range(n):
            ta = TU[a]
            x0 = Xp[0, a]
            sm = 0.0
            for i in range(1, ns + 1):
                d = Xp[i, a] - x0
                sm += d
                ta[n + i - 1] = sw * d
            dbar = wm * sm
            ta[n + ns] = sc * dbar
            for b in range(n):
                ta[b] = Qs[a, b]
            xn[a] = x0 + dbar
        tria_split(TU, n, 3 * n + 1, n, v)
        if all_finite(TU, n, n):
            break
        if not ok:  # already the identity fallback: keep the old estimate
            return
        ok = False
    for a in range(n):
        x[a] = xn[a]
        for b in range(n):
            S[a, b] = TU[a, b] if b <= a else 0.0


@njit(cache=True, fastmath=FASTMATH)
def clamp(x, xmin, xmax):  # pragma: no cover
    """Clamp the mean into the box ``[xmin, xmax]`` (``±inf`` = unbounded)."""
    for a in range(x.shape[0]):
        if x[a] < xmin[a]:
            x[a] = xmin[a]
        elif x[a] > xmax[a]:
            x[a] = xmax[a]


def filter_chunk(fx, hx, fxi, hxi, use_into, x, S, u, z, zcols, Qs, Rs, p, dt, angle,
                 noise_from, offset_from, noise_scale_from, gamma, wm, c,
                 gate, xmin, xmax, fx_off, k0, k1, n_total, out_off, out_x, out_std, out_nis,
                 out_dof, rej, acc, stats, ck_every, ck_x, ck_S, seg_xf, seg_Sf, seg_Xp,
                 seg_xpr):  # pragma: no cover
    """Run the filter over steps ``k0 ≤ k < k1`` (state ``x, S`` = prior at ``k0``, in place).

    ``z`` holds the measured channels only: its column ``i`` is channel ``zcols[i]`` of the
    ``len(Rs)`` channels (the others are NaN at every step).
    At each step: measurement update with ``z[k]`` and ``u[k]``, store, then (unless ``k`` is
    the last step of the log) time update to ``k + 1`` with ``u[k + fx_off]`` (``fx_off`` 0
    or 1). Storage is optional:
    ``out_*`` (rows ``k - out_off``) when ``out_x.shape[0] > 0``; checkpoints of the prior
    ``(x, S)`` at every multiple of ``ck_every`` when ``ck_every > 0``; smoother segment data
    (filtered factor, propagated sigma points, predicted mean; rows ``k - k0``) when
    ``seg_Sf.shape[0] > 0``. On exit ``x, S`` is the prior at ``k1`` (or the filtered
    estimate at the last step when ``k1 == n_total``).
    """
    n = x.shape[0]
    m = Rs.shape[0]
    mz = zcols.shape[0]
    ns = 2 * n
    X = np.empty((ns + 1, n))
    Xp_work = np.empty((ns + 1, n))
    Z = np.empty((ns + 1, m))
    A1 = np.empty((m, m + n + 1))
    A2 = np.empty((m + n, m + n))
    TU = np.empty((n, 3 * n + 1))
    xn = np.empty(n)
    v = np.empty(ns + 1 + m + 3 * n + 1)
    idx = np.empty(m, dtype=np.int64)
    nu = np.empty(m)
    dzb = np.empty(m)
    std = np.empty(n)
    # the inputs' rows in float64 (a long log stores them in float32; the model takes float64)
    nu_in = u.shape[1]
    uk = np.empty(nu_in)
    un = np.empty(nu_in)
    # the step's measurements in all m channels, in the dtype z is stored in
    zk = np.full(m, np.nan, dtype=z.dtype)
    store_out = out_x.shape[0] > 0
    store_seg = seg_Sf.shape[0] > 0
    for k in range(k0, k1):
        if ck_every > 0 and k % ck_every == 0:
            q = k // ck_every
            for a in range(n):
                ck_x[q, a] = x[a]
                for b in range(n):
                    ck_S[q, a, b] = S[a, b]
        for a in range(nu_in):
            uk[a] = u[k, a]
        for i in range(mz):
            zk[zcols[i]] = z[k, i]
        nis, dof = measurement_update(hx, hxi, use_into, x, S, uk, zk, p, Rs, angle,
                                      noise_from, offset_from, noise_scale_from, gamma,
                                      wm, c, gate,
                                      X, Z, A1, A2, v, idx, nu, dzb, rej, acc, stats)
        clamp(x, xmin, xmax)
        out_nis[k] = nis
        out_dof[k] = dof
        if store_out:
            row_norms(S, n, std)
            o = k - out_off
            for a in range(n):
                out_x[o, a] = x[a]
                out_std[o, a] = std[a]
        if store_seg:
            l = k - k0
            for a in range(n):
                seg_xf[l, a] = x[a]
                for b in range(n):
                    seg_Sf[l, a, b] = S[a, b]
        if k + 1 < n_total:
            if store_seg:
                Xp = seg_Xp[k - k0]
            else:
                Xp = Xp_work
            for a in range(nu_in):
                un[a] = u[k + fx_off, a]
            time_update(fx, fxi, use_into, x, S, un, p, dt, Qs, gamma, wm, c, X, Xp, TU,
                        v, xn, stats)
            clamp(x, xmin, xmax)
            if store_seg:
                for a in range(n):
                    seg_xpr[k - k0, a] = x[a]


def smooth_segment(a0, b0, n_total, Qs, gamma, wm, c, seg_xf, seg_Sf, seg_Xp, seg_xpr,
                   xs, Ss, out_x, out_std, stats):  # pragma: no cover
    """Backward unscented RTS pass over ``a0 ≤ k < b0`` (rows ``k - a0`` of the segment data).

    ``xs, Ss`` hold the smoothed estimate at ``b0`` on entry (ignored if ``b0 == n_total``)
    and at ``a0`` on exit. Smoothed means and standard deviations go to ``out_*`` rows
    ``k - a0``. The joint pre-array of ``(x[k+1], x[k])`` is pair-rotated like the
    measurement update: stage 1 ``T = tria([Qs | E | sc d̄])``, stage 2
    ``tria([[T, F], [0, √2 sw γ S_f]]) = [[L11, 0], [L21, L22]]``.
    """
    n = xs.shape[0]
    ns = 2 * n
    J1 = np.empty((n, 2 * n + 1))
    J2 = np.empty((2 * n, 2 * n))
    K2 = np.empty((n, 2 * n))
    B = np.empty((n, n))
    e = np.empty(n)
    xn = np.empty(n)
    v = np.empty(3 * n + 1)
    std = np.empty(n)
    sw = math.sqrt(wm)
    sc = math.sqrt(c)
    h = sw * INV_SQRT2
    g2 = sw * gamma * SQRT2
    for k in range(b0 - 1, a0 - 1, -1):
        l = k - a0
        Sf = seg_Sf[l]
        ok = False
        if k < n_total - 1:
            Xp = seg_Xp[l]
            for a in range(n):
                j1 = J1[a]
                j2 = J2[a]
                x0 = Xp[0, a]
                sm = 0.0
                for i in range(n):
                    dp = Xp[1 + i, a] - x0
                    dm = Xp[1 + n + i, a] - x0
                    sm += dp + dm
                    j1[n + i] = h * (dp + dm)
                    j2[n + i] = h * (dp - dm)
                j1[ns] = sc * wm * sm
                for b in range(n):
                    j1[b] = Qs[a, b]
                jb = J2[n + a]
                for b in range(n):
                    jb[b] = 0.0
                    jb[n + b] = g2 * Sf[a, b]
            tria_split(J1, n, 2 * n + 1, n, v)
            for a in range(n):
                for b in range(n):
                    J2[a, b] = J1[a, b]
            tria_split(J2, 2 * n, 2 * n, n, v)
            # G = L21 L11⁻¹;  x_s = x_f + G (x_s' - x⁻);  S_s = tria([L22, G S_s'])
            for a in range(n):
                e[a] = xs[a] - seg_xpr[l, a]
                for b in range(n):
                    B[a, b] = Ss[a, b]
            solve_lower_vec(J2, 0, 0, n, e)
            solve_lower_mat(J2, 0, 0, n, B, n)
            for a in range(n):
                r = J2[n + a]
                dx = 0.0
                for t in range(n):
                    dx += r[t] * e[t]
                xn[a] = seg_xf[l, a] + dx
                k2 = K2[a]
                for b in range(n):
                    k2[b] = r[n + b]
                for b in range(n):
                    s = 0.0
                    for t in range(b, n):  # B is lower triangular
                        s += r[t] * B[t, b]
                    k2[n + b] = s
            tria_split(K2, n, 2 * n, n, v)
            ok = all_finite(K2, n, n)
            for a in range(n):
                if not np.isfinite(xn[a]):
                    ok = False
            if ok:
                for a in range(n):
                    xs[a] = xn[a]
                    for b in range(n):
                        Ss[a, b] = K2[a, b] if b <= a else 0.0
            else:
                stats[SMOOTHER_FALLBACKS] += 1
        if not ok:
            for a in range(n):
                xs[a] = seg_xf[l, a]
                for b in range(n):
                    Ss[a, b] = Sf[a, b]
        row_norms(Ss, n, std)
        for a in range(n):
            out_x[l, a] = xs[a]
            out_std[l, a] = std[a]
