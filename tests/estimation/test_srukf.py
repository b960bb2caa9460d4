"""Square-root UKF against independent references: a plain covariance UKF and the Kalman filter."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest
from scipy.stats import chi2

from kitewind.estimation.sigma_points import merwe_weights
from kitewind.estimation.srukf import run_filter
from kitewind.exceptions import ConfigurationError

DT = 0.05


# --- toy models (contract: njit, fx(x, u, p, dt) -> new x, hx(x, u, p) -> full z) ---------

@nb.njit(cache=True)
def pend_fx(x, u, p, dt):
    out = np.empty(3)
    out[0] = x[0] + dt * x[1]
    out[1] = x[1] + dt * (-x[2] * np.sin(x[0]) - p[0] * x[1] + u[0])
    out[2] = x[2]
    return out


@nb.njit(cache=True)
def pend_hx(x, u, p):
    out = np.empty(3)
    out[0] = np.sin(x[0]) + 0.5 * x[1]
    out[1] = 0.3 * x[1] * x[1] + x[0]
    out[2] = np.exp(0.1 * x[2]) * np.cos(x[0])
    return out


@nb.njit(cache=True)
def lin_fx(x, u, p, dt):
    # constant velocity in 2-D, u = acceleration
    out = np.empty(4)
    out[0] = x[0] + dt * x[2] + 0.5 * dt * dt * u[0]
    out[1] = x[1] + dt * x[3] + 0.5 * dt * dt * u[1]
    out[2] = x[2] + dt * u[0]
    out[3] = x[3] + dt * u[1]
    return out


@nb.njit(cache=True)
def lin_hx(x, u, p):
    out = np.empty(3)
    out[0] = x[0]
    out[1] = x[1]
    out[2] = x[0] + 0.5 * x[3]
    return out


@nb.njit(cache=True)
def bearing_hx(x, u, p):
    out = np.empty(2)
    out[0] = np.arctan2(x[1], x[0])
    out[1] = np.sqrt(x[0] * x[0] + x[1] * x[1])
    return out


def lin_matrices(dt=DT):
    F = np.array([[1, 0, dt, 0], [0, 1, 0, dt], [0, 0, 1, 0], [0, 0, 0, 1.0]])
    B = np.array([[0.5 * dt * dt, 0], [0, 0.5 * dt * dt], [dt, 0], [0, dt]])
    H = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, 0, 0, 0.5]])
    return F, B, H


def wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


# --- independent references ---------------------------------------------------------------

def plain_ukf(f, h, *, x0, P0, u, z, Q, R, p, dt, alpha=0.01, beta=2.0, kappa=0.0,
              angle=None, gate=np.inf):
    """Textbook covariance-form UKF (weights Wm, Wc incl. the negative centre weight)."""
    n = len(x0)
    m = z.shape[1]
    angle = np.zeros(m, bool) if angle is None else np.asarray(angle)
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
    xs, Ps, nis, dof = [], [], [], []
    for k in range(z.shape[0]):
        use = np.isfinite(z[k])
        nk, dk = 0.0, 0
        if use.any():
            X = sigmas(x, P)
            Z = np.array([h(Xi, u[k], p) for Xi in X])
            dZ0 = Z - Z[0]
            dZ0[:, angle] = wrap(dZ0[:, angle])
            zhat = Z[0] + Wm @ dZ0
            dZ = dZ0 - (zhat - Z[0])
            Pzz = (Wc[:, None] * dZ).T @ dZ + np.diag(R**2)
            Pxz = (Wc[:, None] * (X - x)).T @ dZ
            nu = z[k] - zhat
            nu[angle] = wrap(nu[angle])
            with np.errstate(invalid="ignore"):
                keep = use & (nu**2 <= gate * np.diag(Pzz))
            if keep.any():
                Pzz_u = Pzz[np.ix_(keep, keep)]
                K = Pxz[:, keep] @ np.linalg.inv(Pzz_u)
                x = x + K @ nu[keep]
                P = P - K @ Pzz_u @ K.T
                nk = float(nu[keep] @ np.linalg.solve(Pzz_u, nu[keep]))
                dk = int(keep.sum())
        xs.append(x.copy())
        Ps.append(P.copy())
        nis.append(nk)
        dof.append(dk)
        if k + 1 < z.shape[0]:
            X = sigmas(x, P)
            Xp = np.array([f(Xi, u[k], p, dt) for Xi in X])
            x = Wm @ Xp
            D = Xp - x
            P = (Wc[:, None] * D).T @ D + Q
    return np.array(xs), np.array(Ps), np.array(nis), np.array(dof)


def kalman_filter(F, B, H, *, x0, P0, u, z, Q, R):
    xs, Ps = [], []
    x, P = np.array(x0, float), np.array(P0, float)
    for k in range(z.shape[0]):
        use = np.isfinite(z[k])
        if use.any():
            Hk = H[use]
            Sk = Hk @ P @ Hk.T + np.diag(R[use] ** 2)
            K = P @ Hk.T @ np.linalg.inv(Sk)
            x = x + K @ (z[k, use] - Hk @ x)
            P = (np.eye(len(x)) - K @ Hk) @ P
        xs.append(x)
        Ps.append(P)
        x = F @ x + B @ u[k]
        P = F @ P @ F.T + Q
    return np.array(xs), np.array(Ps)


# --- problems ------------------------------------------------------------------------------

def pend_problem(N=400, seed=1):
    rng = np.random.default_rng(seed)
    p = np.array([0.2])
    u = np.column_stack([0.5 * np.sin(0.3 * np.arange(N) * DT)])
    x = np.array([0.8, 0.0, 2.0])
    Rs = np.array([0.05, 0.1, 0.05])
    z = np.empty((N, 3))
    for k in range(N):
        z[k] = pend_hx(x, u[k], p) + Rs * rng.standard_normal(3)
        x = pend_fx(x, u[k], p, DT)
    z[rng.random((N, 3)) < 0.2] = np.nan       # per-step missing entries
    z[100:120] = np.nan                         # a short blackout
    Q = np.diag([1e-5, 1e-3, 1e-4]) ** 2
    P0 = np.diag([0.3, 0.5, 0.5]) ** 2
    return dict(x0=np.array([0.5, 0.2, 1.5]), P0=P0, u=u, z=z, Q=Q, R=Rs, p=p, dt=DT)


def lin_problem(N=300, seed=2):
    rng = np.random.default_rng(seed)
    F, B, H = lin_matrices()
    u = rng.standard_normal((N, 2))
    x = np.array([1.0, -2.0, 0.5, 0.3])
    Rs = np.array([0.3, 0.2, 0.5])
    z = np.empty((N, 3))
    for k in range(N):
        z[k] = H @ x + Rs * rng.standard_normal(3)
        x = F @ x + B @ u[k] + 0.05 * rng.standard_normal(4)
    z[rng.random((N, 3)) < 0.3] = np.nan
    Q = np.diag([0.01, 0.01, 0.05, 0.05]) ** 2
    return dict(x0=np.zeros(4), P0=np.diag([4.0, 4.0, 1.0, 1.0]), u=u, z=z, Q=Q, R=Rs,
                p=np.zeros(1), dt=DT)


def srukf_kwargs(pr):
    return dict(x0=pr["x0"], S0=np.linalg.cholesky(pr["P0"]), u=pr["u"], z=pr["z"],
                Qs=np.linalg.cholesky(pr["Q"]), Rs=pr["R"], p=pr["p"], dt=pr["dt"])


# --- tests ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("alpha", "beta", "kappa"), [(0.01, 2.0, 0.0), (0.5, 2.0, 1.0)])
def test_equals_plain_ukf_on_nonlinear_problem(alpha, beta, kappa):
    pr = pend_problem()
    ref_x, ref_P, ref_nis, ref_dof = plain_ukf(pend_fx, pend_hx, **pr, alpha=alpha, beta=beta,
                                                kappa=kappa)
    res = run_filter(pend_fx, pend_hx, **srukf_kwargs(pr), alpha=alpha, beta=beta,
                     kappa=kappa, gate_probability=None)
    ref_std = np.sqrt(np.einsum("kii->ki", ref_P))
    np.testing.assert_allclose(res.x, ref_x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.std, ref_std, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.nis, ref_nis, rtol=1e-7, atol=1e-8)
    np.testing.assert_array_equal(res.dof, ref_dof)
    np.testing.assert_allclose(res.S_final @ res.S_final.T, ref_P[-1], rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.x_final, ref_x[-1], rtol=0, atol=1e-8)
    assert np.allclose(np.triu(res.S_final, 1), 0.0)
    # The problem is genuinely nonlinear: the filter moved far from its prior.
    assert np.abs(res.x[-1] - pr["x0"]).max() > 0.2


def test_equals_kalman_filter_on_linear_gaussian_system():
    pr = lin_problem()
    F, B, H = lin_matrices()
    kx, kP = kalman_filter(F, B, H, x0=pr["x0"], P0=pr["P0"], u=pr["u"], z=pr["z"],
                           Q=pr["Q"], R=pr["R"])
    res = run_filter(lin_fx, lin_hx, **srukf_kwargs(pr), gate_probability=None)
    np.testing.assert_allclose(res.x, kx, rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.std, np.sqrt(np.einsum("kii->ki", kP)), rtol=0, atol=1e-9)
    np.testing.assert_allclose(res.S_final @ res.S_final.T, kP[-1], rtol=0, atol=1e-9)


def test_dof_counts_finite_entries_without_gate():
    pr = lin_problem()
    res = run_filter(lin_fx, lin_hx, **srukf_kwargs(pr), gate_probability=None)
    np.testing.assert_array_equal(res.dof, np.isfinite(pr["z"]).sum(axis=1))
    np.testing.assert_array_equal(res.accepted, np.isfinite(pr["z"]).sum(axis=0))
    assert res.rejected.sum() == 0
    assert np.all(res.nis[res.dof == 0] == 0.0)


def test_nis_is_chi2_consistent_on_linear_system():
    pr = lin_problem(N=3000, seed=5)
    # simulate with exactly the filter's Q so that NIS ~ chi2(dof)
    rng = np.random.default_rng(9)
    F, B, H = lin_matrices()
    Qs = np.linalg.cholesky(pr["Q"])
    x = rng.multivariate_normal(pr["x0"], pr["P0"])
    z = np.empty_like(pr["z"])
    for k in range(z.shape[0]):
        z[k] = H @ x + pr["R"] * rng.standard_normal(3)
        x = F @ x + B @ pr["u"][k] + Qs @ rng.standard_normal(4)
    z[np.isnan(pr["z"])] = np.nan
    pr["z"] = z
    res = run_filter(lin_fx, lin_hx, **srukf_kwargs(pr), gate_probability=None)
    tot, dof = res.nis.sum(), res.dof.sum()
    lo, hi = chi2.ppf([0.001, 0.999], dof)
    assert lo < tot < hi


def _circle_problem(N=600, seed=3):
    # a target passing behind the origin: its bearing atan2(y, x) crosses ±π
    rng = np.random.default_rng(seed)
    x = np.array([-20.0, 15.0, 0.0, -1.0])
    Rs = np.array([0.01, 0.1])
    F, _, _ = lin_matrices()
    z = np.empty((N, 2))
    for k in range(N):
        z[k] = bearing_hx(x, np.zeros(2), np.zeros(1)) + Rs * rng.standard_normal(2)
        z[k, 0] = wrap(z[k, 0])
        x = F @ x
    Q = np.diag([1e-3, 1e-3, 1e-3, 1e-3]) ** 2
    return dict(x0=np.array([-19.0, 14.0, 0.1, -0.8]), P0=np.diag([2.0, 2.0, 0.5, 0.5]) ** 2,
                u=np.zeros((N, 2)), z=z, Q=Q, R=Rs, p=np.zeros(1), dt=DT)


def test_angle_wrap_across_pi():
    pr = _circle_problem()
    assert np.any(np.abs(np.diff(pr["z"][:, 0])) > 5.0)  # the data do wrap
    kw = srukf_kwargs(pr)
    res = run_filter(lin_fx, bearing_hx, **kw, angle_mask=[True, False],
                     gate_probability=None)
    ref_x, _, ref_nis, _ = plain_ukf(lin_fx, bearing_hx, **pr, angle=np.array([True, False]))
    np.testing.assert_allclose(res.x, ref_x, rtol=0, atol=1e-8)
    np.testing.assert_allclose(res.nis, ref_nis, rtol=1e-7, atol=1e-8)
    # consistent through the crossing (2 dof per step)
    assert res.nis[50:].max() < 30.0
    assert abs(res.x[-1, 1] - (15.0 - 1.0 * DT * 599)) < 0.5
    # without the wrap the crossing produces a ~2π innovation: the test can fail
    bad = run_filter(lin_fx, bearing_hx, **kw, gate_probability=None)
    assert bad.nis.max() > 1e4


def test_gate_rejects_10_sigma_spike_and_counts_it():
    pr = lin_problem(seed=4)
    pr["z"][150, 1] = 0.0  # make sure the spike step has this component
    clean = run_filter(lin_fx, lin_hx, **srukf_kwargs(pr))
    pr["z"][150, 1] = clean.x[150, 1]  # a perfectly plausible value ...
    clean = run_filter(lin_fx, lin_hx, **srukf_kwargs(pr))
    spiky = dict(pr, z=pr["z"].copy())
    spiky["z"][150, 1] += 10 * pr["R"][1]  # ... turned into a 10-sigma spike
    res = run_filter(lin_fx, lin_hx, **srukf_kwargs(spiky))
    assert res.rejected[1] == clean.rejected[1] + 1
    np.testing.assert_array_equal(res.rejected[[0, 2]], clean.rejected[[0, 2]])
    assert res.accepted[1] == clean.accepted[1] - 1
    assert res.dof[150] == clean.dof[150] - 1
    np.testing.assert_array_equal(res.x[:150], clean.x[:150])
    ungated = run_filter(lin_fx, lin_hx, **srukf_kwargs(spiky), gate_probability=None)
    assert np.abs(ungated.x[150] - res.x[150]).max() > 5 * np.abs(clean.x[150] - res.x[150]).max()
    assert ungated.nis[150] > 50.0


def test_gate_threshold_is_chi2_1_quantile():
    # a single scalar measurement placed just inside / outside the gate
    pr = lin_problem(N=1)
    pr["z"] = np.array([[np.nan, np.nan, np.nan]])
    P0, R = pr["P0"], pr["R"]
    s = np.sqrt(P0[0, 0] + R[0] ** 2)
    thr = np.sqrt(chi2.ppf(0.99, 1))
    for factor, rejected in ((0.999, 0), (1.001, 1)):
        pr["z"][0, 0] = factor * thr * s
        res = run_filter(lin_fx, lin_hx, **srukf_kwargs(pr), gate_probability=0.99)
        assert res.rejected[0] == rejected


def test_weights_and_centred_form():
    w = merwe_weights(14)
    assert w.wm0 == pytest.approx(-9999.0, rel=1e-3)
    assert w.wc0 == pytest.approx(-9996.0, rel=1e-3)
    assert w.c == pytest.approx(2.0 - 1e-4)
    assert w.wm0 + 28 * w.wm == pytest.approx(1.0)
    with pytest.raises(ConfigurationError):
        merwe_weights(3, alpha=1.0, beta=0.5)


def test_clamp_box():
    pr = pend_problem()
    x_min = np.array([np.nan, np.nan, 1.9])
    res = run_filter(pend_fx, pend_hx, **srukf_kwargs(pr), x_min=x_min)
    assert res.x[:, 2].min() >= 1.9
    free = run_filter(pend_fx, pend_hx, **srukf_kwargs(pr))
    assert free.x[:, 2].min() < 1.9


def test_progress_sink_and_float32():
    pr = pend_problem(N=250)
    calls = []
    full = run_filter(pend_fx, pend_hx, **srukf_kwargs(pr), chunk=100,
                      progress=lambda d, t: calls.append((d, t)))
    assert calls == [(100, 250), (200, 250), (250, 250)]
    blocks = {}
    streamed = run_filter(pend_fx, pend_hx, **srukf_kwargs(pr), chunk=60,
                          sink=lambda a, b, x, s: blocks.setdefault(a, (b, x.copy(), s.copy())))
    assert streamed.x is None
    x = np.vstack([blocks[a][1] for a in sorted(blocks)])
    np.testing.assert_array_equal(x, full.x)
    f32 = run_filter(pend_fx, pend_hx, **srukf_kwargs(pr), dtype=np.float32)
    assert f32.x.dtype == np.float32
    np.testing.assert_allclose(f32.x, full.x, rtol=1e-6, atol=1e-6)


def test_invalid_inputs():
    pr = pend_problem(N=10)
    kw = srukf_kwargs(pr)
    with pytest.raises(TypeError):
        run_filter(pend_fx.py_func, pend_hx, **kw)
    with pytest.raises(ConfigurationError):
        run_filter(pend_fx, pend_hx, **{**kw, "Rs": [1.0, 1.0]})
    with pytest.raises(ConfigurationError):
        run_filter(pend_fx, pend_hx, **{**kw, "u": kw["u"][:5]})
    with pytest.raises(ConfigurationError):
        run_filter(pend_fx, bearing_hx, **kw)  # hx predicts 2 entries, z has 3 columns
    with pytest.raises(ConfigurationError):
        run_filter(pend_fx, pend_hx, **kw, gate_probability=1.5)


def test_fx_next_input_uses_the_following_row():
    pr = lin_problem(N=120)
    kw = srukf_kwargs(pr)
    nxt = run_filter(lin_fx, lin_hx, **kw, fx_next_input=True)
    shifted = np.vstack([kw["u"][1:], kw["u"][-1:]])
    ref = run_filter(lin_fx, lin_hx, **{**kw, "u": shifted})  # lin_hx ignores u
    np.testing.assert_array_equal(nxt.x, ref.x)
    assert np.abs(nxt.x - run_filter(lin_fx, lin_hx, **kw).x).max() > 1e-6


@nb.njit(cache=True)
def pend_fx_into(x, u, p, dt, out):
    out[0] = x[0] + dt * x[1]
    out[1] = x[1] + dt * (-x[2] * np.sin(x[0]) - p[0] * x[1] + u[0])
    out[2] = x[2]
    return out


@nb.njit(cache=True)
def pend_hx_into(x, u, p, out):
    out[0] = np.sin(x[0]) + 0.5 * x[1]
    out[1] = 0.3 * x[1] * x[1] + x[0]
    out[2] = np.exp(0.1 * x[2]) * np.cos(x[0])
    return out


def test_allocation_free_model_variant_gives_identical_results():
    pr = pend_problem()
    kw = srukf_kwargs(pr)
    ref = run_filter(pend_fx, pend_hx, **kw)
    res = run_filter(pend_fx, pend_hx, **kw, fx_into=pend_fx_into, hx_into=pend_hx_into)
    np.testing.assert_array_equal(res.x, ref.x)
    np.testing.assert_array_equal(res.std, ref.std)
    with pytest.raises(ConfigurationError):
        run_filter(pend_fx, pend_hx, **kw, fx_into=pend_fx_into)
    with pytest.raises(ConfigurationError):  # inconsistent pair
        run_filter(lin_fx, lin_hx, **srukf_kwargs(lin_problem(N=5)), fx_into=pend_fx_into,
                   hx_into=pend_hx_into)


@nb.njit(cache=True)
def lin_hx_noise_factor(x, u, p):
    out = np.empty(4)
    out[:3] = lin_hx(x, u, p)
    out[3] = p[0]  # auxiliary: a factor on channel 1's noise
    return out


@pytest.mark.parametrize("factor", [2.5, 0.4])
def test_noise_scale_from_multiplies_the_sensor_noise(factor):
    """An auxiliary output named by ``noise_scale_from`` scales that channel's noise: the
    same filter as one given the scaled noise directly; a NaN or non-positive factor is
    ignored."""
    pr = lin_problem()
    kw = srukf_kwargs(pr)
    kw["z"] = np.column_stack([pr["z"], np.full(len(pr["z"]), np.nan)])
    rs = np.append(pr["R"], 0.0)
    scaled = run_filter(lin_fx, lin_hx_noise_factor, **{**kw, "Rs": rs, "p": np.array([factor])},
                        noise_scale_from=[-1, 3, -1, -1], gate_probability=None)
    direct = run_filter(lin_fx, lin_hx_noise_factor,
                        **{**kw, "Rs": rs * np.array([1.0, factor, 1.0, 1.0]),
                           "p": np.array([factor])}, gate_probability=None)
    np.testing.assert_array_equal(scaled.x, direct.x)
    np.testing.assert_array_equal(scaled.std, direct.std)
    np.testing.assert_array_equal(scaled.nis, direct.nis)
    plain = run_filter(lin_fx, lin_hx_noise_factor, **{**kw, "Rs": rs, "p": np.array([factor])},
                       gate_probability=None)
    assert not np.array_equal(scaled.std, plain.std)
    for bad in (np.nan, 0.0, -1.0):
        ignored = run_filter(lin_fx, lin_hx_noise_factor,
                             **{**kw, "Rs": rs, "p": np.array([bad])},
                             noise_scale_from=[-1, 3, -1, -1], gate_probability=None)
        np.testing.assert_array_equal(ignored.x, plain.x)


def test_z_of_the_measured_channels_only_gives_the_same_bits():
    # a log that measures 2 of the model's 3 channels may store only those 2 (z_columns):
    # the filter and smoother must give what they give on the full z with the third NaN
    from kitewind.estimation.smoother import run_smoother

    pr = pend_problem(N=300)
    kw = srukf_kwargs(pr)
    full = kw["z"].copy()
    full[:, 1] = np.nan  # channel 1 never measured
    compact = np.ascontiguousarray(full[:, [2, 0]])  # any order of the measured ones
    a = run_filter(pend_fx, pend_hx, **{**kw, "z": full})
    b = run_filter(pend_fx, pend_hx, **{**kw, "z": compact}, z_columns=[2, 0])
    for name in ("x", "std", "nis", "dof", "rejected", "accepted"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert b.rejected.shape == (3,)
    sa = run_smoother(pend_fx, pend_hx, **{**kw, "z": full}, checkpoint_every=50, chunk=64)
    sb = run_smoother(pend_fx, pend_hx, **{**kw, "z": compact}, z_columns=[2, 0],
                      checkpoint_every=50, chunk=64)
    np.testing.assert_array_equal(sa.x, sb.x)
    np.testing.assert_array_equal(sa.std, sb.std)
    for bad in ([0], [0, 0], [0, 3], [-1, 2]):
        with pytest.raises(ConfigurationError, match="z_columns"):
            run_filter(pend_fx, pend_hx, **{**kw, "z": compact}, z_columns=bad)
