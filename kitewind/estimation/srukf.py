"""Square-root unscented Kalman filter (downdate-free form), compiled with numba.

The filter estimates the state of a discrete-time model ``x[k+1] = fx(x[k], u[k], p, dt) + q``
with additive process noise ``q ~ N(0, Qs Qsᵀ)`` from measurements
``z[k] = hx(x[k], u[k], p) + r``, ``r ~ N(0, diag(Rs²))``, some entries of which may be missing
(NaN) at any step. The model functions are numba ``@njit`` functions that follow this contract:

``fx(x, u, p, dt) -> x_new``
    ``x`` float64 (n,), ``u`` float64 (nu,) the input at step ``k``, ``p`` float64 (np,)
    constant parameters, ``dt`` [s]; returns a NEW C-contiguous float64 array (n,), the state
    at step ``k + 1``.
``hx(x, u, p) -> z``
    Returns the FULL measurement vector (m,) the model can predict; the filter uses only the
    entries that are finite in the data at that step.

Per step ``k`` the filter does the measurement update with ``z[k]`` (and ``u[k]``), records
the filtered estimate, then predicts to ``k + 1`` with ``u[k]``.

Notes
-----
**Why no downdate is ever needed.** With the scaled sigma points of Van der Merwe
(``α = 0.01``, ``n = 14``) the centre weights are ``Wm₀ ≈ -9999`` and ``Wc₀ ≈ -9996``; the
textbook square-root UKF (Van der Merwe & Wan 2001) therefore needs a Cholesky *downdate* by
the centre point on every time update and a rank-``m`` downdate ``S⁺ = cholupdate(S⁻, K S_zz,
-1)`` on every measurement update, and a downdate fails as soon as rounding makes the result
indefinite. This implementation never subtracts:

1. *Moments.* Because ``Σ Wm_i = 1`` the weighted covariance is centred on the first sigma point
   (see :mod:`kitewind.estimation.sigma_points`)::

       Σ Wc_i (Y_i - ȳ)(Y_i - ȳ)ᵀ = Σ_{i≥1} Wm_i d_i d_iᵀ + (β - α²) d̄ d̄ᵀ,  d_i = Y_i - Y_0,

   with all weights ``≥ 0`` (``β ≥ α²`` is enforced). The predicted factor is the triangular
   factor of one QR of the stacked pre-array ``[√Wm d_1 … √Wm d_2n, √(β-α²) d̄, Qs]``: a sum of
   squares, positive semidefinite by construction.
2. *Measurement update.* The joint covariance of ``(z, x)`` under the prior is the Gram matrix
   of the pre-array ``M = [[√Wm dz_i, √(β-α²) dz̄, diag Rs], [√Wm dx_i, 0, 0]]`` (``dx_i =
   ±γ S⁻[:, i]`` so ``Σ Wm dx_i dx_iᵀ = P⁻`` and ``dx̄ = 0``). One LQ ``M = L Q`` gives
   ``L = [[L11, 0], [L21, L22]]`` with ``P_zz = L11 L11ᵀ``, ``P_xz = L21 L11ᵀ`` and
   ``P⁻ = L21 L21ᵀ + L22 L22ᵀ``; hence ``K = L21 L11⁻¹`` and
   ``P⁺ = P⁻ - P_xz P_zz⁻¹ P_zx = L22 L22ᵀ``: the posterior factor is read off the same
   triangle, ``x⁺ = x⁻ + L21 (L11⁻¹ ν)``, ``NIS = |L11⁻¹ ν|²``. No subtraction of
   covariances, no downdate.
3. *Smoother.* The same construction on ``(x[k+1], x[k])`` gives the smoother gain and
   ``P[k] - G P⁻[k+1] Gᵀ = L22 L22ᵀ``; the smoothed factor is one more QR of
   ``[L22, G S_s[k+1]]`` (see :mod:`kitewind.estimation.smoother`).

Implementation note: the code applies these QRs in stages that exploit known zeros (the
columns of each ``±`` point pair are first combined orthogonally so that the state rows read
``[0 | S⁻]``, and the noise columns are triangularised first; see
:mod:`kitewind.estimation._kernels`). Only orthogonal transformations act on the columns, so
``M Mᵀ`` is unchanged and the triangle is the same (unique, non-negative diagonal) as that of
one QR of the full pre-array.

Every factor is therefore computed from orthogonal transformations of real pre-arrays, and
stays a valid (lower-triangular, non-negative diagonal) square root even when rounding makes
the covariance numerically singular.

**Safety.** A component whose normalised innovation ``ν_j² / P_zz,jj`` exceeds the ``χ²(1)``
quantile at ``gate_probability`` is rejected (counted in ``rejected``). If a measurement
update produces a non-finite factor it is skipped; if the model returns a non-finite state
the prediction falls back to the identity map plus process noise. Both are counted, and no
NaN ever reaches the state.

References
----------
R. van der Merwe and E. A. Wan, "The square-root unscented Kalman filter for state and
parameter-estimation", ICASSP 2001, doi:10.1109/ICASSP.2001.940586.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.stats import chi2

from ..exceptions import ConfigurationError
from . import _kernels
from ._compile import call_filter_chunk, check_model_function
from .sigma_points import SigmaWeights, merwe_weights

__all__ = ["FilterResult", "run_filter"]

ProgressCallback = Callable[[int, int], Any]
BlockSink = Callable[[int, int, np.ndarray, np.ndarray], Any]


@dataclass(frozen=True)
class FilterResult:
    """Output of :func:`run_filter`.

    Attributes
    ----------
    x : ndarray, shape (N, n), or None
        Filtered means (after the measurement update at each step); ``None`` when streamed
        to a ``sink``.
    std : ndarray, shape (N, n), or None
        Filtered standard deviations ``√diag P``.
    nis : ndarray, shape (N,)
        Normalised innovation squared over the components used at each step (0 if none).
    dof : ndarray, shape (N,), int32
        Number of measurement components used at each step (the NIS degrees of freedom).
    rejected : ndarray, shape (m,), int64
        Per measurement, the number of samples rejected by the innovation gate.
    accepted : ndarray, shape (m,), int64
        Per measurement, the number of samples used.
    x_final : ndarray, shape (n,)
        Filtered mean at the last step.
    S_final : ndarray, shape (n, n)
        Lower-triangular square root of the filtered covariance at the last step.
    skipped_updates : int
        Measurement updates dropped because they produced a non-finite factor.
    skipped_predictions : int
        Time updates in which the model returned a non-finite state (identity map used).
    nonfinite_predictions : int
        Measurement components dropped because ``hx`` returned a non-finite prediction.
    """

    x: np.ndarray | None
    std: np.ndarray | None
    nis: np.ndarray
    dof: np.ndarray
    rejected: np.ndarray
    accepted: np.ndarray
    x_final: np.ndarray
    S_final: np.ndarray
    skipped_updates: int = 0
    skipped_predictions: int = 0
    nonfinite_predictions: int = 0


@dataclass(frozen=True)
class _Problem:
    """Validated, contiguous inputs shared by the filter and the smoother."""

    fx: Any
    hx: Any
    fx_into: Any
    hx_into: Any
    x0: np.ndarray
    S0: np.ndarray
    u: np.ndarray
    z: np.ndarray
    zcols: np.ndarray
    Qs: np.ndarray
    Rs: np.ndarray
    p: np.ndarray
    dt: float
    angle: np.ndarray
    noise_from: np.ndarray
    offset_from: np.ndarray
    noise_scale_from: np.ndarray
    weights: SigmaWeights
    gate: float
    xmin: np.ndarray
    xmax: np.ndarray
    fx_off: int

    @property
    def n_steps(self) -> int:
        return self.z.shape[0]

    @property
    def n(self) -> int:
        return self.x0.shape[0]

    def models(self) -> tuple[Any, Any, Any, Any]:
        return (self.fx, self.hx, self.fx_into, self.hx_into)

    def kernel_head(self) -> tuple[Any, ...]:
        w = self.weights
        return (self.u, self.z, self.zcols, self.Qs, self.Rs, self.p, self.dt, self.angle,
                self.noise_from, self.offset_from, self.noise_scale_from, w.gamma, w.wm, w.c,
                self.gate, self.xmin, self.xmax, self.fx_off)


def _f64(a: Any, name: str, ndim: int, *, allow_f32: bool = False) -> np.ndarray:
    arr = np.asarray(a)
    keep = arr.dtype == np.float32 and allow_f32
    arr = np.asarray(arr, dtype=np.float32 if keep else np.float64)
    if arr.ndim != ndim:
        raise ConfigurationError(f"{name} must be {ndim}-dimensional, got shape {arr.shape}")
    if not arr.flags.c_contiguous or not arr.flags.writeable:
        arr = np.array(arr, order="C")
    return arr


def _prepare(fx: Any, hx: Any, *, x0: Any, S0: Any, u: Any, z: Any, Qs: Any, Rs: Any, p: Any,
             dt: float, angle_mask: Any, alpha: float, beta: float, kappa: float,
             gate_probability: float | None, x_min: Any, x_max: Any,
             fx_next_input: bool = False, fx_into: Any = None,
             hx_into: Any = None, gate_mode: str = "reject",
             noise_from: Any = None, offset_from: Any = None,
             noise_scale_from: Any = None, z_columns: Any = None) -> _Problem:
    check_model_function(fx, "fx")
    check_model_function(hx, "hx")
    if (fx_into is None) != (hx_into is None):
        raise ConfigurationError("give both fx_into and hx_into, or neither")
    if fx_into is not None:
        check_model_function(fx_into, "fx_into")
        check_model_function(hx_into, "hx_into")
    x0a = np.array(x0, dtype=np.float64, order="C").reshape(-1)
    n = x0a.shape[0]
    S0a = np.array(S0, dtype=np.float64, order="C")
    if S0a.shape != (n, n):
        raise ConfigurationError(f"S0 must have shape ({n}, {n}), got {S0a.shape}")
    S0a = np.tril(S0a)
    Qsa = np.tril(np.array(Qs, dtype=np.float64, order="C"))
    if Qsa.shape != (n, n):
        raise ConfigurationError(f"Qs must have shape ({n}, {n}), got {Qsa.shape}")
    za = _f64(z, "z", 2, allow_f32=True)  # float32 z is used as is (memory)
    ua = _f64(u, "u", 2, allow_f32=True)  # float32 u too (the kernel widens each row)
    if ua.shape[0] != za.shape[0]:
        raise ConfigurationError(
            f"u and z must have the same number of steps, got {ua.shape[0]} and {za.shape[0]}")
    if za.shape[0] < 1:
        raise ConfigurationError("z has no steps")
    Rsa = np.array(Rs, dtype=np.float64, order="C").reshape(-1)
    if z_columns is None:
        m = za.shape[1]
        zcols = np.arange(m, dtype=np.int64)
        if Rsa.shape != (m,):
            raise ConfigurationError(f"Rs must have shape ({m},), got {Rsa.shape}")
    else:
        m = Rsa.shape[0]
        zcols = np.array(z_columns, dtype=np.int64).reshape(-1)
        if (zcols.shape != (za.shape[1],) or np.any(zcols < 0) or np.any(zcols >= m)
                or np.unique(zcols).size != zcols.size):
            raise ConfigurationError(
                f"z_columns must name one distinct channel in 0 .. {m - 1} (the entries of "
                f"Rs) for each of the {za.shape[1]} columns of z")
    if not (np.all(np.isfinite(Rsa)) and np.all(Rsa >= 0.0)):
        raise ConfigurationError("Rs must be finite and non-negative")
    for name, arr in (("x0", x0a), ("S0", S0a), ("Qs", Qsa)):
        if not np.all(np.isfinite(arr)):
            raise ConfigurationError(f"{name} must be finite")
    pa = np.array(p, dtype=np.float64, order="C").reshape(-1)
    if pa.shape[0] == 0:
        pa = np.zeros(1)
    if angle_mask is None:
        angle = np.zeros(m, dtype=np.bool_)
    else:
        angle = np.array(angle_mask, dtype=np.bool_).reshape(-1)
        if angle.shape != (m,):
            raise ConfigurationError(f"angle_mask must have shape ({m},), got {angle.shape}")
    def aux_index(a: Any, name: str) -> np.ndarray:
        if a is None:
            return np.full(m, -1, dtype=np.int64)
        out = np.array(a, dtype=np.int64).reshape(-1)
        if out.shape != (m,) or np.any(out >= m) or np.any(out < -1):
            raise ConfigurationError(
                f"{name} must have shape ({m},) with entries in -1 .. {m - 1}")
        return out

    nf = aux_index(noise_from, "noise_from")
    of = aux_index(offset_from, "offset_from")
    nsf = aux_index(noise_scale_from, "noise_scale_from")
    weights = merwe_weights(n, alpha=alpha, beta=beta, kappa=kappa)
    if gate_probability is None:
        gate = np.inf
    else:
        if not 0.0 < gate_probability < 1.0:
            raise ConfigurationError(
                f"gate_probability must be in (0, 1) or None, got {gate_probability}")
        gate = float(chi2.ppf(gate_probability, 1))
        if gate_mode == "soft":
            gate = -gate
    if gate_mode not in ("reject", "soft"):
        raise ConfigurationError(f"gate_mode must be 'reject' or 'soft', got {gate_mode!r}")

    def bound(b: Any, fill: float, name: str) -> np.ndarray:
        if b is None:
            return np.full(n, fill)
        arr = np.array(b, dtype=np.float64).reshape(-1)
        if arr.shape != (n,):
            raise ConfigurationError(f"{name} must have shape ({n},), got {arr.shape}")
        return np.where(np.isnan(arr), fill, arr)

    xmin = bound(x_min, -np.inf, "x_min")
    xmax = bound(x_max, np.inf, "x_max")
    if np.any(xmin > xmax):
        raise ConfigurationError("x_min must not exceed x_max")
    # Check the model contract once, from Python, before the compiled loop trusts it (in
    # float64, as the loop calls it).
    u0 = np.array(ua[0], dtype=np.float64)
    x_try = fx(x0a, u0, pa, float(dt))
    if np.shape(x_try) != (n,):
        raise ConfigurationError(f"fx returned shape {np.shape(x_try)}, expected ({n},)")
    z_try = hx(x0a, u0, pa)
    if np.shape(z_try) != (m,):
        raise ConfigurationError(
            f"hx returned shape {np.shape(z_try)}, expected ({m},) (one per entry of Rs)")
    if fx_into is not None:
        out_x = fx_into(x0a, u0, pa, float(dt), np.empty(n))
        out_z = hx_into(x0a, u0, pa, np.empty(m))
        if not (np.array_equal(out_x, x_try, equal_nan=True)
                and np.array_equal(out_z, z_try, equal_nan=True)):
            raise ConfigurationError("fx_into/hx_into disagree with fx/hx at x0")
    return _Problem(fx=fx, hx=hx, fx_into=fx_into, hx_into=hx_into,
                    x0=np.clip(x0a, xmin, xmax), S0=S0a, u=ua, z=za, zcols=zcols, Qs=Qsa,
                    Rs=Rsa, p=pa,
                    dt=float(dt), angle=angle, noise_from=nf, offset_from=of,
                    noise_scale_from=nsf,
                    weights=weights, gate=gate, xmin=xmin,
                    xmax=xmax, fx_off=1 if fx_next_input else 0)


def _empty_seg(n: int) -> tuple[np.ndarray, ...]:
    return (np.empty((0, n)), np.empty((0, n, n)), np.empty((0, 2 * n + 1, n)),
            np.empty((0, n)))


def run_filter(fx: Any, hx: Any, *, x0: Any, S0: Any, u: Any, z: Any, Qs: Any, Rs: Any,
               p: Any, dt: float, angle_mask: Any = None, alpha: float = 0.01,
               beta: float = 2.0, kappa: float = 0.0,
               gate_probability: float | None = 0.9999, x_min: Any = None,
               x_max: Any = None, progress: ProgressCallback | None = None,
               chunk: int = 10000, dtype: Any = np.float64,
               sink: BlockSink | None = None, fx_next_input: bool = False,
               fx_into: Any = None, hx_into: Any = None,
               gate_mode: str = "reject", noise_from: Any = None,
               offset_from: Any = None, noise_scale_from: Any = None,
               z_columns: Any = None) -> FilterResult:
    """Run the square-root unscented Kalman filter over a whole log.

    Parameters
    ----------
    fx, hx : numba ``@njit`` functions
        Process and measurement model (contract in the module docstring).
    x0 : array_like, shape (n,)
        Prior mean at step 0 (before the first measurement).
    S0 : array_like, shape (n, n)
        Lower-triangular square root of the prior covariance, ``P0 = S0 S0ᵀ``.
    u : array_like, shape (N, nu)
        Model input at each step. A float32 array is used without a float64 copy too (each
        row is widened to float64 before the model sees it).
    z : array_like, shape (N, m) or (N, mz)
        Measurements; NaN where a measurement is not available at a step (``mz`` columns
        with ``z_columns``). A float32 array is
        used without a float64 copy (half the memory of a long log); the arithmetic is float64.
    Qs : array_like, shape (n, n)
        Lower-triangular square root of the additive process noise per step.
    Rs : array_like, shape (m,)
        Measurement standard deviations, in the units of ``z``.
    p : array_like, shape (np,)
        Constant model parameters, passed to ``fx`` and ``hx``.
    dt : float
        Step length. [s]
    angle_mask : array_like of bool, shape (m,), optional
        Measurements that are angles: their sigma-point spread is taken relative to the first
        sigma point and their residuals are wrapped to ``(-π, π]``. [rad]
    alpha, beta, kappa : float, optional
        Scaled sigma-point parameters (``β ≥ α²`` required). [-]
    gate_probability : float or None, optional
        Per component, reject an innovation whose normalised square exceeds the ``χ²(1)``
        quantile at this probability (0.9999: about 3.9 σ). ``None`` disables the gate. [-]
    x_min, x_max : array_like, shape (n,), optional
        Box for the mean after each update (NaN entries: unbounded).
    progress : callable, optional
        ``progress(done_steps, total_steps)``, called once per chunk.
    chunk : int, optional
        Steps per compiled call (progress granularity).
    dtype : numpy dtype, optional
        ``float64`` or ``float32`` for the stored ``x`` and ``std`` (float32 halves their
        ``16 N n`` bytes). The filter itself always computes in float64.
    sink : callable, optional
        ``sink(start, stop, x_block, std_block)`` receives each chunk's filtered rows
        ``start ≤ k < stop`` in order (blocks are reused: copy them to keep them); then the
        result's ``x`` and ``std`` are ``None``.
    fx_next_input : bool, optional
        If True, the prediction from step ``k`` to ``k + 1`` calls ``fx`` with ``u[k + 1]``
        instead of ``u[k]`` (for a model whose ``fx`` takes the inputs at the time of the
        state it returns, as :func:`kitewind.model.fx` does). ``hx`` always gets ``u[k]``.
    gate_mode : {"reject", "soft"}, optional
        ``reject`` drops a component over the gate; ``soft`` keeps it with its variance
        inflated until its normalised innovation equals the threshold (bounded influence:
        a spike moves the state by at most the gate's worth, and a persistent mismatch is
        still corrected instead of leaving the filter open loop). Both count the component
        in ``rejected``; ``accepted`` counts the components within the gate.
    fx_into, hx_into : numba ``@njit`` functions, optional
        Allocation-free variants ``fx_into(x, u, p, dt, out) -> out`` and
        ``hx_into(x, u, p, out) -> out`` of the same model (both or neither). When given, the
        compiled loop calls them instead of ``fx``/``hx`` (about 35 % less model time for
        the kite model); ``fx``/``hx`` are still required and checked against them at ``x0``.
    noise_from : array_like of int, shape (m,), optional
        State-dependent measurement noise: ``noise_from[j] = i >= 0`` adds the model output
        ``hx(x̄)[i]`` (a standard deviation, at the mean sigma point) in quadrature to
        ``Rs[j]``; ``-1`` (default) for none. Channel ``i`` itself must be NaN in ``z``.
    offset_from : array_like of int, shape (m,), optional
        Frozen corrections: ``offset_from[j] = i >= 0`` adds ``hx(x̄)[i]`` (evaluated at the
        mean sigma point) to channel ``j`` of every sigma point; ``-1`` for none.
    noise_scale_from : array_like of int, shape (m,), optional
        Sensor noise that follows a state: ``noise_scale_from[j] = i >= 0`` multiplies
        ``Rs[j]`` by ``hx(x̄)[i]`` (at the mean sigma point; ignored unless positive);
        ``-1`` for none.
    z_columns : array_like of int, shape (mz,), optional
        ``z`` holds only some channels: its column ``i`` is channel ``z_columns[i]`` of the
        ``m = len(Rs)`` channels (``hx``'s outputs), the others are missing at every step.
        A log that measures few of many channels then stores only those (a long log's
        memory). Default: ``z`` has all ``m`` columns.

    Returns
    -------
    FilterResult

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
    N, n, m = prob.n_steps, prob.n, prob.Rs.shape[0]
    chunk = max(int(chunk), 1)
    x = prob.x0.copy()
    S = prob.S0.copy()
    nis = np.zeros(N)
    dof = np.zeros(N, dtype=np.int32)
    rej = np.zeros(m, dtype=np.int64)
    acc = np.zeros(m, dtype=np.int64)
    stats = np.zeros(_kernels.N_STATS, dtype=np.int64)
    if sink is None:
        out_x = np.empty((N, n), dtype=dtype)
        out_std = np.empty((N, n), dtype=dtype)
    else:
        out_x = np.empty((min(chunk, N), n), dtype=dtype)
        out_std = np.empty((min(chunk, N), n), dtype=dtype)
    ck = (np.empty((0, n)), np.empty((0, n, n)))
    seg = _empty_seg(n)
    head = prob.kernel_head()
    for k0 in range(0, N, chunk):
        k1 = min(k0 + chunk, N)
        off = 0 if sink is None else k0
        call_filter_chunk(*prob.models(), x, S, *head, k0, k1, N, off, out_x, out_std, nis,
                          dof, rej, acc, stats, 0, *ck, *seg)
        if sink is not None:
            sink(k0, k1, out_x[: k1 - k0], out_std[: k1 - k0])
        if progress is not None:
            progress(k1, N)
    return FilterResult(
        x=out_x if sink is None else None, std=out_std if sink is None else None,
        nis=nis, dof=dof, rejected=rej, accepted=acc, x_final=x, S_final=S,
        skipped_updates=int(stats[_kernels.SKIPPED_UPDATES]),
        skipped_predictions=int(stats[_kernels.SKIPPED_PREDICTIONS]),
        nonfinite_predictions=int(stats[_kernels.NONFINITE_PREDICTIONS]))


def _check_dtype(dtype: Any) -> np.dtype:
    dt = np.dtype(dtype)
    if dt not in (np.dtype(np.float64), np.dtype(np.float32)):
        raise ConfigurationError(f"dtype must be float64 or float32, got {dt}")
    return dt
