"""Small compiled dense kernels for the square-root filter (Householder LQ, triangular solves).

For the state sizes of kitewind (``n ≈ 14``) a hand-written Householder triangularisation that
works on rows of a C-ordered array is faster inside numba than calling LAPACK per step.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# Reassociation lets LLVM vectorise the dot products; ``nnan``/``ninf`` are deliberately NOT
# enabled so that the finiteness checks that keep NaN out of the filter are not optimised away.
FASTMATH = {"nsz", "arcp", "contract", "reassoc"}

__all__ = ["FASTMATH", "tria", "solve_lower_vec", "solve_lower_mat", "row_norms", "all_finite"]


@njit(cache=True, fastmath=FASTMATH)
def tria(A: np.ndarray, r: int, c: int, v: np.ndarray) -> None:  # pragma: no cover
    """Triangularise the leading ``r × c`` block of ``A`` in place (an LQ decomposition).

    On exit ``A[:r, :r]`` holds the lower-triangular ``L`` with non-negative diagonal and
    ``L Lᵀ = A₀ A₀ᵀ`` (``A₀`` the input block); ``A[:r, r:c]`` is zero. This is the triangular
    factor of a QR of ``A₀ᵀ`` (``Q`` is never formed). Only sums of squares of the pre-array
    enter, so the result is the square root of a positive semidefinite matrix by
    construction: there is no downdate.

    Parameters
    ----------
    A : ndarray, shape (≥ r, ≥ c), C-ordered
        Pre-array, overwritten.
    r, c : int
        Rows and columns of the block, ``c ≥ r``.
    v : ndarray, shape (≥ c,)
        Work vector.
    """
    for k in range(r):
        s = 0.0
        for j in range(k, c):
            s += A[k, j] * A[k, j]
        a0 = A[k, k]
        tail = s - a0 * a0
        if tail <= 0.0 and not (s != s):
            # Row already triangular beyond k (or zero): nothing to reflect.
            continue
        nrm = math.sqrt(s)
        alpha = -nrm if a0 >= 0.0 else nrm
        v0 = a0 - alpha
        vtv = tail + v0 * v0
        if not (vtv > 0.0):
            if vtv != vtv:  # NaN: poison the block so the caller's finiteness check fires
                A[k, k] = np.nan
            continue
        beta = 2.0 / vtv
        v[k] = v0
        for j in range(k + 1, c):
            v[j] = A[k, j]
        for i in range(k + 1, r):
            d = 0.0
            for j in range(k, c):
                d += A[i, j] * v[j]
            d *= beta
            for j in range(k, c):
                A[i, j] -= d * v[j]
        A[k, k] = alpha
        for j in range(k + 1, c):
            A[k, j] = 0.0
    for k in range(r):
        if A[k, k] < 0.0:
            for i in range(k, r):
                A[i, k] = -A[i, k]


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
