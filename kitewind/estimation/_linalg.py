"""Small compiled dense kernels for the square-root filter (Householder LQ, triangular solves).

For the state sizes of kitewind (``n ≈ 14``) a hand-written Householder triangularisation that
works on rows of a C-ordered array is faster inside numba than calling LAPACK per step.
"""

from __future__ import annotations

# The compiled kernels live in one source file, :mod:`kitewind.estimation._kernels`, because
# numba's on-disk cache (``cache=True``) only notices edits to the file of the function it
# compiled: a helper in another file could change without invalidating the cached filter.
from ._kernels import (
    FASTMATH,
    all_finite,
    row_norms,
    solve_lower_mat,
    solve_lower_vec,
    tria,
    tria_split,
)

__all__ = ["FASTMATH", "all_finite", "row_norms", "solve_lower_mat", "solve_lower_vec", "tria",
           "tria_split"]
