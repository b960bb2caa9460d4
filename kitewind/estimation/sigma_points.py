"""Scaled (Van der Merwe) sigma points and the positive-weight centred form of their moments.

The square-root filter and smoother never use the (large, negative) centre weights
directly. With ``Σ Wm_i = 1`` the weighted covariance of a set of sigma points ``Y_i`` can be
centred on the first point ``Y_0`` instead of on the mean ``ȳ``::

    Σ_i Wc_i (Y_i - ȳ)(Y_i - ȳ)ᵀ
        = Σ_{i≥1} Wm_i (Y_i - Y_0)(Y_i - Y_0)ᵀ + (β - α²) (ȳ - Y_0)(ȳ - Y_0)ᵀ,     (1)

and the same for a cross-covariance ``Σ Wc_i (X_i - x̄)(Y_i - ȳ)ᵀ``. Every weight on the right
is non-negative when ``β ≥ α²`` (``Wm_i = 1 / (2 (n + λ)) > 0`` for ``i ≥ 1``), so each
covariance is ``A Aᵀ`` of a stacked pre-array ``A`` with columns ``√Wm_i (Y_i - Y_0)`` and
``√(β - α²) (ȳ - Y_0)``, and its square root is the triangular factor of one QR of ``Aᵀ``.

Derivation of (1): write ``d_i = Y_i - Y_0`` (``d_0 = 0``) and ``d̄ = ȳ - Y_0 = Σ Wm_i d_i``.
Then ``Σ Wm_i (d_i - d̄)(d_i - d̄)ᵀ = Σ Wm_i d_i d_iᵀ - d̄ d̄ᵀ`` because ``Σ Wm_i = 1``, and
``Wc_0 = Wm_0 + 1 - α² + β`` adds ``(1 - α² + β) d̄ d̄ᵀ``; the sum is (1).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from ..exceptions import ConfigurationError
from ._kernels import merwe_sigma_points

__all__ = ["SigmaWeights", "merwe_weights", "merwe_sigma_points"]


class SigmaWeights(NamedTuple):
    """Weights of the scaled unscented transform for an ``n``-dimensional state.

    Attributes
    ----------
    n : int
        State dimension.
    lam : float
        ``λ = α² (n + κ) - n``.
    gamma : float
        Spread ``γ = √(n + λ)``; the points are ``x ± γ S[:, i]``.
    wm0, wc0 : float
        Centre mean and covariance weights (large and negative for small ``α``; informative
        only, the filter uses the centred form).
    wm : float
        Weight ``1 / (2 (n + λ))`` of every non-centre point (mean and covariance alike).
    c : float
        Weight ``β - α²`` of the mean-offset column in the centred form (1). ``≥ 0``.
    """

    n: int
    lam: float
    gamma: float
    wm0: float
    wc0: float
    wm: float
    c: float


def merwe_weights(n: int, *, alpha: float = 0.01, beta: float = 2.0,
                  kappa: float = 0.0) -> SigmaWeights:
    """Weights of the scaled sigma points of Van der Merwe (2004).

    Parameters
    ----------
    n : int
        State dimension.
    alpha : float, optional
        Spread parameter, ``0 < α ≤ 1``. [-]
    beta : float, optional
        Prior-distribution parameter (2 for a Gaussian). Must satisfy ``β ≥ α²`` so that
        every weight of the centred form is non-negative. [-]
    kappa : float, optional
        Secondary scaling, with ``n + κ > 0``. [-]

    Returns
    -------
    SigmaWeights

    Raises
    ------
    ConfigurationError
        If the parameters give a non-positive spread or a negative centred weight.
    """
    if n < 1:
        raise ConfigurationError(f"state dimension must be >= 1, got {n}")
    if not (alpha > 0.0):
        raise ConfigurationError(f"alpha must be > 0, got {alpha}")
    lam = alpha * alpha * (n + kappa) - n
    if not (n + lam > 0.0):
        raise ConfigurationError(f"n + lambda must be > 0 (alpha={alpha}, kappa={kappa})")
    c = beta - alpha * alpha
    if c < 0.0:
        raise ConfigurationError(
            f"beta ({beta}) must be >= alpha**2 ({alpha * alpha}) for the downdate-free "
            "square-root form")
    wm = 1.0 / (2.0 * (n + lam))
    wm0 = lam / (n + lam)
    return SigmaWeights(n=n, lam=lam, gamma=math.sqrt(n + lam), wm0=wm0,
                        wc0=wm0 + 1.0 - alpha * alpha + beta, wm=wm, c=c)
