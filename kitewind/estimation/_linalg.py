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

__all__ = ["FASTMATH", "all_finite", "row_norms", "solve_lower_mat", "solve_lower_vec", "tria",
           "tria_split"]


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
        for i in range(k + 1, r):
            ai = A[i]
            d = ai[k] * v0
            for j in range(j0, c):
                d += ai[j] * ak[j]
            d *= beta
            ai[k] -= d * v0
            for j in range(j0, c):
                ai[j] -= d * ak[j]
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
