"""Unscented RTS smoother against independent references (RTS, filterpy's URTS)."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest

from kitewind.estimation.smoother import run_smoother
from kitewind.estimation.srukf import run_filter

DT = 0.05


@nb.njit(cache=True)
def sm_pend_fx(x, u, p, dt):
    out = np.empty(3)
    out[0] = x[0] + dt * x[1]
    out[1] = x[1] + dt * (-x[2] * np.sin(x[0]) - p[0] * x[1] + u[0])
    out[2] = x[2]
    return out


@nb.njit(cache=True)
def sm_pend_hx(x, u, p):
    out = np.empty(2)
    out[0] = np.sin(x[0]) + 0.5 * x[1]
    out[1] = np.exp(0.1 * x[2]) * np.cos(x[0])
    return out


@nb.njit(cache=True)
def sm_lin_fx(x, u, p, dt):
    out = np.empty(4)
    out[0] = x[0] + dt * x[2]
    out[1] = x[1] + dt * x[3]
    out[2] = x[2] + dt * u[0]
    out[3] = x[3] + dt * u[1]
    return out


@nb.njit(cache=True)
def sm_lin_hx(x, u, p):
    out = np.empty(2)
    out[0] = x[0]
    out[1] = x[1] - 0.3 * x[2]
    return out


F_LIN = np.array([[1, 0, DT, 0], [0, 1, 0, DT], [0, 0, 1, 0], [0, 0, 0, 1.0]])
B_LIN = np.array([[0, 0], [0, 0], [DT, 0], [0, DT]])
H_LIN = np.array([[1, 0, 0, 0], [0, 1, -0.3, 0.0]])


def plain_ukf(f, h, *, x0, P0, u, z, Q, R, p, dt, alpha=0.01, beta=2.0, kappa=0.0):
    """Textbook covariance-form UKF (redrawn sigma points for the update), no gate."""
    n = len(x0)
    lam = alpha**2 * (n + kappa) - n
    Wm = np.full(2 * n + 1, 1 / (2 * (n + lam)))
    Wm[0] = lam / (n + lam)
    Wc = Wm.copy()
    Wc[0] += 1 - alpha**2 + beta
    g = np.sqrt(n + lam)

    def sigmas(x, P):
        L = np.linalg.cholesky(P)
        return np.vstack([x, x + g * L.T, x - g * L.T])

    x, P = np.array(x0, float), np.array(P0, float)
    xs, Ps = [], []
    for k in range(z.shape[0]):
        use = np.isfinite(z[k])
        if use.any():
            X = sigmas(x, P)
            Z = np.array([h(Xi, u[k], p) for Xi in X])[:, use]
            zhat = Wm @ Z
            dZ = Z - zhat
            Pzz = (Wc[:, None] * dZ).T @ dZ + np.diag(R[use] ** 2)
            Pxz = (Wc[:, None] * (X - x)).T @ dZ
            K = Pxz @ np.linalg.inv(Pzz)
            x = x + K @ (z[k, use] - zhat)
            P = P - K @ Pzz @ K.T
        xs.append(x.copy())
        Ps.append(P.copy())
        if k + 1 < z.shape[0]:
            X = sigmas(x, P)
            Xp = np.array([f(Xi, u[k], p, dt) for Xi in X])
            x = Wm @ Xp
            D = Xp - x
            P = (Wc[:, None] * D).T @ D + Q
    return np.array(xs), np.array(Ps)


def rts(F, B, H, *, x0, P0, u, z, Q, R):
    """Kalman filter plus textbook Rauch-Tung-Striebel smoother."""
    xs, Ps, xp, Pp = [], [], [], []
    x, P = np.array(x0, float), np.array(P0, float)
    N = z.shape[0]
    for k in range(N):
        use = np.isfinite(z[k])
        if use.any():
            Hk = H[use]
            S = Hk @ P @ Hk.T + np.diag(R[use] ** 2)
            K = P @ Hk.T @ np.linalg.inv(S)
            x = x + K @ (z[k, use] - Hk @ x)
            P = (np.eye(len(x)) - K @ Hk) @ P
        xs.append(x)
        Ps.append(P)
        x = F @ x + B @ u[k]
        P = F @ P @ F.T + Q
        xp.append(x)
        Pp.append(P)
    sx, sP = [xs[-1]], [Ps[-1]]
    for k in range(N - 2, -1, -1):
        G = Ps[k] @ F.T @ np.linalg.inv(Pp[k])
        sx.insert(0, xs[k] + G @ (sx[0] - xp[k]))
        sP.insert(0, Ps[k] + G @ (sP[0] - Pp[k]) @ G.T)
    return np.array(xs), np.array(Ps), np.array(sx), np.array(sP)


def lin_problem(N=300, seed=2):
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((N, 2))
    x = np.array([1.0, -2.0, 0.5, 0.3])
    Rs = np.array([0.3, 0.2])
    z = np.empty((N, 2))
    for k in range(N):
        z[k] = H_LIN @ x + Rs * rng.standard_normal(2)
        x = F_LIN @ x + B_LIN @ u[k] + 0.05 * rng.standard_normal(4)
    z[rng.random((N, 2)) < 0.3] = np.nan
    z[200:240] = np.nan
    Q = np.diag([0.01, 0.01, 0.05, 0.05]) ** 2
    return dict(x0=np.zeros(4), P0=np.diag([4.0, 4.0, 1.0, 1.0]), u=u, z=z, Q=Q, R=Rs,
                p=np.zeros(1), dt=DT)


def pend_problem(N=300, seed=1):
    rng = np.random.default_rng(seed)
    p = np.array([0.2])
    u = np.zeros((N, 1))  # constant input: filterpy's smoother calls fx(x, dt) only
    x = np.array([0.8, 0.0, 2.0])
    Rs = np.array([0.05, 0.05])
    z = np.empty((N, 2))
    for k in range(N):
        z[k] = sm_pend_hx(x, u[k], p) + Rs * rng.standard_normal(2)
        x = sm_pend_fx(x, u[k], p, DT)
    z[rng.random((N, 2)) < 0.2] = np.nan
    Q = np.diag([1e-3, 1e-2, 1e-2]) ** 2
    return dict(x0=np.array([0.5, 0.2, 1.5]), P0=np.diag([0.3, 0.5, 0.5]) ** 2, u=u, z=z,
                Q=Q, R=Rs, p=p, dt=DT)


def kwargs(pr):
    return dict(x0=pr["x0"], S0=np.linalg.cholesky(pr["P0"]), u=pr["u"], z=pr["z"],
                Qs=np.linalg.cholesky(pr["Q"]), Rs=pr["R"], p=pr["p"], dt=pr["dt"],
                gate_probability=None)


def diag_std(P):
    return np.sqrt(np.einsum("kii->ki", P))


def test_equals_rts_on_linear_gaussian_system():
    pr = lin_problem()
    fx, fP, sx, sP = rts(F_LIN, B_LIN, H_LIN, x0=pr["x0"], P0=pr["P0"], u=pr["u"], z=pr["z"],
                         Q=pr["Q"], R=pr["R"])
    res = run_smoother(sm_lin_fx, sm_lin_hx, **kwargs(pr), checkpoint_every=64)
    np.testing.assert_allclose(res.x_filter, fx, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.x, sx, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.std, diag_std(sP), rtol=0, atol=1e-9)
    # smoothing helps most inside the blackout
    assert np.all(res.std[200:240] < res.std_filter[200:240] - 1e-3)


def test_equals_filterpy_urts_on_nonlinear_problem():
    filterpy = pytest.importorskip("filterpy.kalman")
    pr = pend_problem()
    Xs, Ps = plain_ukf(sm_pend_fx, sm_pend_hx, **pr)
    pts = filterpy.MerweScaledSigmaPoints(3, alpha=0.01, beta=2.0, kappa=0.0)
    u0, p = pr["u"][0], pr["p"]
    ukf = filterpy.UnscentedKalmanFilter(
        dim_x=3, dim_z=2, dt=DT, points=pts,
        fx=lambda x, dt: sm_pend_fx(np.ascontiguousarray(x), u0, p, dt),
        hx=lambda x: sm_pend_hx(np.ascontiguousarray(x), u0, p))
    ukf.Q = pr["Q"]
    ref_x, ref_P, _ = ukf.rts_smoother(Xs, Ps)
    res = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=50)
    np.testing.assert_allclose(res.x_filter, Xs, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.std_filter, diag_std(Ps), rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.x, ref_x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.std, diag_std(ref_P), rtol=0, atol=1e-8)
    assert np.abs(res.x - res.x_filter).max() > 0.05  # the smoother did something


@pytest.mark.parametrize("K", [1, 7, 100])
def test_checkpointed_equals_all_in_memory_exactly(K):
    pr = pend_problem(N=250)
    full = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=250)
    seg = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=K)
    for name in ("x", "std", "x_filter", "std_filter", "nis", "dof", "rejected", "accepted"):
        np.testing.assert_array_equal(getattr(seg, name), getattr(full, name), err_msg=name)


@pytest.mark.parametrize("steps_cached", [0, 1, 90, 131, 250, 10_000])
@pytest.mark.parametrize("K", [1, 40])
def test_cached_factors_give_the_same_bits(steps_cached, K, monkeypatch):
    # the forward pass keeps the factors of the last steps that fit in cache_bytes; the
    # backward pass then skips their recomputation: nothing may change
    from kitewind.estimation import smoother

    pr = pend_problem(N=250)
    ref = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=K)
    n = 3
    per_step = 8 * (n * n + (2 * n + 1) * n + 2 * n) + 2 * 8 * n
    filtered = []
    real = smoother.call_filter_chunk

    def counting(*args):
        filtered.append(args[25] - args[24])  # k1 - k0 (after 4 models, x, S, 18 head items)
        return real(*args)

    monkeypatch.setattr(smoother, "call_filter_chunk", counting)
    got_f, calls = {}, []
    res = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=K, chunk=64,
                       cache_bytes=steps_cached * per_step,
                       progress=lambda d, t: calls.append(d))
    # steps filtered: the forward pass, plus the segments before the cached part again
    cached = 250 - min(-(-max(250 - steps_cached, 0) // K) * K, 250)
    assert sum(filtered) == 250 + (250 - cached)
    for name in ("x", "std", "x_filter", "std_filter", "nis", "dof", "rejected", "accepted"):
        np.testing.assert_array_equal(getattr(res, name), getattr(ref, name), err_msg=name)
    assert res.smoother_fallbacks == ref.smoother_fallbacks == 0
    assert calls[-1] == 500 and calls == sorted(calls)
    streamed = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=K,
                            cache_bytes=steps_cached * per_step, sink=lambda *a: None,
                            filter_sink=lambda a, b, x, s: got_f.__setitem__(a, x.copy()))
    assert streamed.x is None
    np.testing.assert_array_equal(np.vstack([got_f[a] for a in sorted(got_f)]), ref.x_filter)


def test_filter_part_equals_run_filter_exactly():
    pr = pend_problem(N=200)
    kw = kwargs(pr)
    kw["gate_probability"] = 0.999
    filt = run_filter(sm_pend_fx, sm_pend_hx, **kw)
    sm = run_smoother(sm_pend_fx, sm_pend_hx, **kw, checkpoint_every=33)
    np.testing.assert_array_equal(sm.x_filter, filt.x)
    np.testing.assert_array_equal(sm.std_filter, filt.std)
    np.testing.assert_array_equal(sm.nis, filt.nis)
    np.testing.assert_array_equal(sm.rejected, filt.rejected)
    np.testing.assert_array_equal(sm.x[-1], filt.x_final)


def test_sinks_progress_and_float32():
    pr = pend_problem(N=230)
    ref = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=40)
    got_s, got_f, calls = {}, {}, []
    res = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=40, chunk=100,
                       sink=lambda a, b, x, s: got_s.__setitem__(a, (b, x.copy(), s.copy())),
                       filter_sink=lambda a, b, x, s: got_f.__setitem__(a, (b, x.copy())),
                       progress=lambda d, t: calls.append((d, t)))
    assert res.x is None and res.x_filter is None
    starts = sorted(got_s)
    assert starts == list(range(0, 230, 40))
    np.testing.assert_array_equal(np.vstack([got_s[a][1] for a in starts]), ref.x)
    np.testing.assert_array_equal(np.vstack([got_s[a][2] for a in starts]), ref.std)
    np.testing.assert_array_equal(np.vstack([got_f[a][1] for a in starts]), ref.x_filter)
    assert calls[-1] == (460, 460)
    assert all(t == 460 for _, t in calls)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    assert len(calls) <= 2 + 460 // 100 + 2
    f32 = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), dtype=np.float32)
    assert f32.x.dtype == np.float32 and f32.std_filter.dtype == np.float32
    np.testing.assert_allclose(f32.x, ref.x, rtol=1e-5, atol=1e-6)


def test_return_filter_false_keeps_only_smoothed():
    pr = pend_problem(N=120)
    ref = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=50)
    res = run_smoother(sm_pend_fx, sm_pend_hx, **kwargs(pr), checkpoint_every=50,
                       return_filter=False)
    assert res.x_filter is None and res.std_filter is None
    np.testing.assert_array_equal(res.x, ref.x)
