"""Benchmark of the compiled square-root UKF and unscented RTS smoother.

Measures µs/step of :func:`~kitewind.estimation.srukf.run_filter` and
:func:`~kitewind.estimation.smoother.run_smoother` with ``n = 14`` states and ``m = 15``
measurements, on a 14-state kite-like toy model (and on the real kite model when
``kitewind.model`` exposes it), against filterpy's ``UnscentedKalmanFilter`` on the same
compiled model in the same run; and, with ``--rss``, the peak resident memory of smoothing a
10-hour 100 Hz log (3.6 M steps) in a fresh process.

Times are CPU seconds of the process (``time.process_time``), medians over ``--repeat`` runs,
so that other jobs on the shared cores do not inflate them; the ``--rss`` run reports wall
time.

Usage::

    python benchmarks/bench_filter.py [--steps 20000] [--repeat 5] [--filterpy-steps 1000]
    python benchmarks/bench_filter.py --rss [--rss-steps 3600000] [--keep-smoothed]
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import time

import numba as nb
import numpy as np

DT = 0.01
RHO = 1.225
AREA = 12.8
MASS = 6.0
G = 9.81
N_STATE = 14
N_MEAS = 15


@nb.njit(cache=True)
def toy_fx(x, u, p, dt):
    """14-state kite-like toy: point mass on a sphere of radius ``u[1]`` (tether length),
    lift/drag from the wind state, roll ``c_u u[0]``; acceleration state relaxes to the
    aerodynamic acceleration. Not the kitewind model: a stand-in of similar arithmetic cost.
    """
    out = np.empty(14)
    px, py, pz = x[0], x[1], x[2]
    vx, vy, vz = x[3], x[4], x[5]
    wx, wy = x[9], x[10]
    cl, cd, cu = x[11], x[12], x[13]
    r = np.sqrt(px * px + py * py + pz * pz)
    ex, ey, ez = px / r, py / r, pz / r
    ax_, ay_, az_ = wx - vx, wy - vy, -vz
    va = np.sqrt(ax_ * ax_ + ay_ * ay_ + az_ * az_) + 1e-9
    # lift direction: perpendicular to va in the plane of va and e, rolled by cu*u0
    d = (ex * ax_ + ey * ay_ + ez * az_) / (va * va)
    lx, ly, lz = ex - d * ax_, ey - d * ay_, ez - d * az_
    ln = np.sqrt(lx * lx + ly * ly + lz * lz) + 1e-12
    lx, ly, lz = lx / ln, ly / ln, lz / ln
    kx, ky, kz = ay_ * lz - az_ * ly, az_ * lx - ax_ * lz, ax_ * ly - ay_ * lx
    ang = cu * u[0]
    ca, sa = np.cos(ang), np.sin(ang)
    lx, ly, lz = ca * lx + sa * kx / va, ca * ly + sa * ky / va, ca * lz + sa * kz / va
    q = 0.5 * RHO * AREA * va / p[0]
    fx_ = q * (cl * va * lx + cd * ax_)
    fy_ = q * (cl * va * ly + cd * ay_)
    fz_ = q * (cl * va * lz + cd * az_) - G
    # tether: remove the radial part, add the centripetal term
    fr = fx_ * ex + fy_ * ey + fz_ * ez
    vr = vx * ex + vy * ey + vz * ez
    vt2 = vx * vx + vy * vy + vz * vz - vr * vr
    cen = vt2 / r
    tx, ty, tz = fx_ - (fr + cen) * ex, fy_ - (fr + cen) * ey, fz_ - (fr + cen) * ez
    a_relax = np.exp(-dt / 0.05)
    out[6] = a_relax * x[6] + (1 - a_relax) * tx
    out[7] = a_relax * x[7] + (1 - a_relax) * ty
    out[8] = a_relax * x[8] + (1 - a_relax) * tz
    nvx, nvy, nvz = vx + dt * out[6], vy + dt * out[7], vz + dt * out[8]
    npx, npy, npz = px + dt * nvx, py + dt * nvy, pz + dt * nvz
    nr = np.sqrt(npx * npx + npy * npy + npz * npz)
    s = u[1] / nr
    npx, npy, npz = npx * s, npy * s, npz * s
    ex, ey, ez = npx / u[1], npy / u[1], npz / u[1]
    vr = nvx * ex + nvy * ey + nvz * ez
    out[0], out[1], out[2] = npx, npy, npz
    out[3], out[4], out[5] = nvx - vr * ex, nvy - vr * ey, nvz - vr * ez
    for i in range(9, 14):
        out[i] = x[i]
    return out


@nb.njit(cache=True)
def toy_hx(x, u, p):
    """15 measurements: length, elevation, azimuth, force, acceleration (3), airspeed²,
    GPS position (3), GPS velocity (3), radial speed."""
    z = np.empty(15)
    r = np.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2])
    z[0] = r
    z[1] = np.arcsin(x[2] / r)
    z[2] = np.arctan2(x[1], x[0])
    ax_, ay_, az_ = x[9] - x[3], x[10] - x[4], -x[5]
    va2 = ax_ * ax_ + ay_ * ay_ + az_ * az_
    z[3] = 0.5 * RHO * AREA * va2 * np.sqrt(x[11] * x[11] + x[12] * x[12]) * 0.9
    z[4], z[5], z[6] = x[6], x[7], x[8]
    z[7] = va2
    z[8], z[9], z[10] = x[0], x[1], x[2]
    z[11], z[12], z[13] = x[3], x[4], x[5]
    z[14] = (x[0] * x[3] + x[1] * x[4] + x[2] * x[5]) / r
    return z


ANGLE_MASK = np.array([False, True, True] + [False] * 12)
RS = np.array([0.5, np.radians(0.5), np.radians(0.5), 100.0, 1.0, 1.0, 1.0, 50.0,
               3.0, 3.0, 3.0, 1.0, 1.0, 1.0, 0.2])
QS_DIAG = np.array([1e-3] * 3 + [0.1] * 3 + [50 * 0.01] * 3 + [2e-4] * 2 + [5e-4, 1e-5, 5e-5])


@nb.njit(cache=True)
def _simulate(x0, u, p, dt, Rs, seed):
    np.random.seed(seed)  # noqa: NPY002 - numba's supported RNG in nopython mode
    N = u.shape[0]
    z = np.empty((N, 15), dtype=np.float32)
    x = x0.copy()
    for k in range(N):
        zk = toy_hx(x, u[k], p)
        for j in range(15):
            z[k, j] = zk[j] + Rs[j] * np.random.standard_normal()  # noqa: NPY002
        x = toy_fx(x, u[k], p, dt)
    return z


def make_problem(N: int, seed: int = 0) -> dict:
    t = np.arange(N) * DT
    u = np.empty((N, 2))
    u[:, 0] = 0.4 * np.sin(2 * np.pi * t / 20.0)  # figure-eight-like steering
    u[:, 1] = 200.0
    p = np.array([MASS])
    el, az = np.radians(30.0), 0.0
    x0 = np.zeros(14)
    x0[:3] = 200 * np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    x0[4] = 20.0
    x0[9], x0[10] = 8.0, 1.0
    x0[11], x0[12], x0[13] = 0.8, 0.15, 0.5
    z = _simulate(x0, u, p, DT, RS, seed)
    z[:, 1:3] = np.arctan2(np.sin(z[:, 1:3]), np.cos(z[:, 1:3]))
    xg = x0.copy()
    xg[9], xg[10] = 6.0, 3.0
    xg[11] = 0.6
    S0 = np.diag([5.0, 5, 5, 3, 3, 3, 10, 10, 10, 3, 3, 0.3, 0.05, 0.3])
    return dict(x0=xg, S0=S0, u=u, z=z, Qs=np.diag(QS_DIAG), Rs=RS, p=p, dt=DT,
                angle_mask=ANGLE_MASK)


def time_call(fn, repeat: int) -> list[float]:
    """CPU seconds of this process per call (robust to other jobs on the shared cores)."""
    out = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        out.append(time.process_time() - t0)
    return out


def bench_estimator(fx, hx, prob: dict, repeat: int, **extra) -> dict:
    from kitewind.estimation.smoother import run_smoother
    from kitewind.estimation.srukf import run_filter

    N = prob["z"].shape[0]
    prob = {**prob, **extra}
    short = {**prob, "u": prob["u"][:200], "z": prob["z"][:200]}
    run_filter(fx, hx, **short)  # compile / load cache
    run_smoother(fx, hx, **short)
    tf = time_call(lambda: run_filter(fx, hx, **prob), repeat)
    ts = time_call(lambda: run_smoother(fx, hx, **prob), repeat)
    res = run_smoother(fx, hx, **prob)
    return dict(steps=N, filter_us=statistics.median(tf) / N * 1e6,
                smoother_us=statistics.median(ts) / N * 1e6,
                finite=bool(np.isfinite(res.x).all()), rejected=int(res.rejected.sum()),
                mean_nis_per_dof=float(res.nis.sum() / max(res.dof.sum(), 1)))


def bench_filterpy(fx, hx, prob: dict, steps: int) -> dict:
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    n, m = N_STATE, prob["z"].shape[1]
    u, p, z = prob["u"], prob["p"], prob["z"].astype(np.float64)
    k_box = [0]
    shift = 0 if prob.get("fx_next_input", False) else 1

    def f(x, dt):  # predict to step k: input u[k] ("next" convention) or u[k - 1]
        return fx(np.ascontiguousarray(x), u[max(k_box[0] - shift, 0)], p, dt)

    def h(x):
        return hx(np.ascontiguousarray(x), u[k_box[0]], p)

    ang = np.asarray(prob["angle_mask"])

    def residual_z(a, b):
        d = a - b
        d[ang] = np.arctan2(np.sin(d[ang]), np.cos(d[ang]))
        return d

    pts = MerweScaledSigmaPoints(n, alpha=0.01, beta=2.0, kappa=0.0)
    ukf = UnscentedKalmanFilter(dim_x=n, dim_z=m, dt=DT, fx=f, hx=h, points=pts,
                                residual_z=residual_z)
    ukf.x = prob["x0"].copy()
    ukf.P = prob["S0"] @ prob["S0"].T
    ukf.Q = prob["Qs"] @ prob["Qs"].T
    ukf.R = np.diag(prob["Rs"] ** 2)
    done, error = 0, None
    t0 = time.process_time()
    try:
        for k in range(steps):
            k_box[0] = k
            ukf.predict()  # filterpy's order: predict, then update (same work per step)
            ukf.update(z[k])
            done += 1
    except Exception as exc:  # noqa: BLE001 - filterpy fails with LinAlgError on this model
        error = f"{type(exc).__name__} at step {done}: {str(exc)[:80]}"
    dt_total = time.process_time() - t0
    return dict(steps=done, filter_us=dt_total / max(done, 1) * 1e6, error=error)


def rss_child(N: int, keep_smoothed: bool) -> None:
    import psutil

    from kitewind.estimation.smoother import run_smoother

    prob = make_problem(N)
    after_data = psutil.Process().memory_info().rss / 2**20
    checksum = [0.0]

    def sink(a, b, x, s):
        checksum[0] += float(x[:, 9].sum())

    t0 = time.perf_counter()
    # keep_smoothed: the smoothed x, std (float32) stay in memory, the filtered ones are
    # dropped; otherwise everything is streamed to a sink (here: a checksum)
    res = run_smoother(toy_fx, toy_hx, **prob, dtype=np.float32,
                       sink=None if keep_smoothed else sink, chunk=100000,
                       return_filter=False)
    wall = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux -> MiB
    ok = bool(np.isfinite(res.x).all() if keep_smoothed else np.isfinite(checksum[0]))
    print(json.dumps(dict(steps=N, keep_smoothed=keep_smoothed, peak_rss_mb=peak,
                          rss_after_inputs_mb=after_data, wall_s=wall,
                          us_per_step=wall / N * 1e6, finite=ok)))


def kite_problem(N: int, seed: int = 0):
    """(fx, hx, problem) for the real kite model :mod:`kitewind.model` (EK30 preset), or None.

    A log simulated with the model itself: 200 m of tether in reel-speed mode, sinusoidal
    steering, wind 8 m/s along +x, sensor noise of the paper's table, all 15 measurements.
    """
    try:
        import kitewind.model as km
        from kitewind.data_formats.systems import load_system
        from kitewind.estimation.tuning import default_tuning
    except ImportError:
        return None
    if not all(hasattr(km, a) for a in ("fx", "hx", "pack_parameters", "state_vector")):
        return None
    system = load_system("ek30")
    p = km.pack_parameters(system)
    t = np.arange(N) * DT
    u = np.zeros((N, km.NU))
    u[:, km.U_STEERING] = 0.3 * np.sin(2 * np.pi * t / 16.0)
    u[:, km.U_LENGTH] = 200.0
    u[:, km.U_REELOUT_SPEED] = 0.0
    u[:, km.U_REELOUT_ACCELERATION] = 0.0
    u[:, km.U_TORQUE] = np.nan
    u[:, km.U_MODE] = km.MODE_REEL_SPEED
    el = np.radians(30.0)
    q = km.state_vector(200 * np.array([np.cos(el), 0.0, np.sin(el)]),
                        np.array([0.0, 20.0, 0.0]), np.array([8.0, 0.0]),
                        c_L=0.8, c_D=0.15, c_u=0.3)
    q[km.IA] = km.model_acceleration(q, u[0], p)[0]
    tuning = default_tuning(system)
    Rs = tuning.measurement_std()
    rng = np.random.default_rng(seed)
    z = np.empty((N, km.NZ))
    for k in range(N):
        z[k] = km.hx(q, u[k], p)
        q = km.fx(q, u[min(k + 1, N - 1)], p, DT)
    if not np.isfinite(z).all():
        raise RuntimeError("kite-model simulation for the benchmark left the finite range")
    z += Rs * rng.standard_normal(z.shape)
    z[:, 1:3] = np.arctan2(np.sin(z[:, 1:3]), np.cos(z[:, 1:3]))
    pn = tuning.process_noise
    qd = np.array([pn["position"]] * 3 + [pn["velocity"]] * 3 + [pn["acceleration"]] * 3
                  + [pn["wind"]] * 2 + [pn["c_L"], pn["c_D"], pn["c_u"]])
    x0 = z[0, 8:11].astype(float)
    xg = km.state_vector(x0, z[0, 11:14], np.array([6.0, 2.0]), c_L=0.6, c_D=0.12, c_u=0.25)
    S0 = np.diag([5.0, 5, 5, 3, 3, 3, 10, 10, 10, 3, 3, 0.3, 0.05, 0.3])
    prob = dict(x0=xg, S0=S0, u=u, z=z, Qs=np.diag(qd), Rs=Rs, p=p, dt=DT,
                angle_mask=km.ANGLE_MASK, fx_next_input=True)
    return km.fx, km.hx, prob


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--filterpy-steps", type=int, default=1000)
    ap.add_argument("--rss", action="store_true")
    ap.add_argument("--rss-steps", type=int, default=3_600_000)
    ap.add_argument("--keep-smoothed", action="store_true")
    ap.add_argument("--rss-child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.rss_child:
        rss_child(args.rss_steps, args.keep_smoothed)
        return
    if args.rss:
        out = subprocess.run([sys.executable, __file__, "--rss-child", "--rss-steps",
                              str(args.rss_steps)] + (["--keep-smoothed"]
                                                      if args.keep_smoothed else []),
                             capture_output=True, text=True, check=True)
        print(out.stdout.strip())
        return
    prob = make_problem(args.steps)
    ours = bench_estimator(toy_fx, toy_hx, prob, args.repeat)
    fp = bench_filterpy(toy_fx, toy_hx, prob, args.filterpy_steps)
    report = dict(model="toy-14", ours=ours, filterpy=fp,
                  speedup_filter=fp["filter_us"] / ours["filter_us"])
    print(json.dumps(report, indent=1))
    kite = kite_problem(args.steps)
    if kite is not None:
        import kitewind.model as km

        fx, hx, kprob = kite
        kours = bench_estimator(fx, hx, kprob, args.repeat)
        kinto = bench_estimator(fx, hx, kprob, args.repeat, fx_into=km.fx_into,
                                hx_into=km.hx_into)
        kfp = bench_filterpy(fx, hx, kprob, args.filterpy_steps)
        print(json.dumps(dict(model="kitewind.model", ours=kours, ours_into=kinto, filterpy=kfp,
                              speedup_filter=kfp["filter_us"] / kours["filter_us"],
                              speedup_filter_into=kfp["filter_us"] / kinto["filter_us"]),
                         indent=1))


if __name__ == "__main__":
    main()
