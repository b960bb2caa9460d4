"""End-to-end cost of :func:`kitewind.estimation.estimate` per filter step.

Simulates one pumping flight (100 Hz, steady 8 m/s, seed 0; point-mass fidelity, or with
``--fidelity rigid`` the rigid EK30, whose ground angle sensor makes ``angle_model="auto"``
pick the ``state`` model) and times the whole
estimate on it (start-up search, filter, smoother, converged flags, results) in CPU seconds
of the process (``time.process_time``), after one warm-up run that compiles the kernels.
Prints the median of ``--repeat`` runs as µs per filter step, per setup.

In the same runs it times the compiled kernels inside the estimate (every call of the filter
kernel, for the start-up search, the burn-in, the forward pass and the smoother's
recomputed segments, and of the smoother's backward kernel): ``kernels_share`` is their
part of the estimate's CPU time and ``outside_over_kernels`` what the rest of the pipeline
costs relative to them (issue 11: at most 0.10). With ``--filterpy-steps N`` it also runs
filterpy's ``UnscentedKalmanFilter`` (Merwe points, same alpha, beta, kappa) for ``N``
steps of the estimate's own main-pass problem: the same compiled model functions, state,
inputs, process noise and the channels measured at every one of those steps, with their
sensor noise. That is the same work per step (one prediction, one update), not the same
filter (no square-root form, gating, bounds or model-noise channels).

Run it with two code versions in the same session to compare them (the ratio is what
survives a shared machine)::

    python benchmarks/bench_estimate.py [--duration 600] [--setups ground gps] [--repeat 3]
        [--fidelity point|rigid] [--filterpy-steps 300]
    PYTHONPATH=/path/to/other/checkout python benchmarks/bench_estimate.py ...
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
import warnings

import numpy as np


class KernelClock:
    """CPU time and steps of the compiled kernels' calls inside :func:`estimate`."""

    def __init__(self) -> None:
        import kitewind.estimation.smoother as smoother
        import kitewind.estimation.srukf as srukf

        self.filter_s = self.smoother_s = 0.0
        self.filter_steps = 0
        self.main: tuple | None = None  # arguments of the longest filter call
        self._patched = []
        for module in (smoother, srukf):
            self._wrap(module, "call_filter_chunk", self._filter)
        self._wrap(smoother, "call_smooth_segment", self._smooth)

    def _wrap(self, module, name, clock) -> None:
        original = getattr(module, name)
        self._patched.append((module, name, original))

        def timed(*args):
            t0 = time.process_time()
            original(*args)
            clock(args, time.process_time() - t0)

        setattr(module, name, timed)

    def _filter(self, args, seconds) -> None:
        k0, k1 = int(args[24]), int(args[25])  # fx, hx, fxi, hxi, x, S, u, z, zcols, ... k0, k1
        self.filter_s += seconds
        self.filter_steps += k1 - k0
        if self.main is None or k1 - k0 > self.main[1] - self.main[0]:
            self.main = (k0, k1, tuple(a.copy() if isinstance(a, np.ndarray) else a
                                       for a in args[:19]))

    def _smooth(self, args, seconds) -> None:
        self.smoother_s += seconds

    def reset(self) -> None:
        self.filter_s = self.smoother_s = 0.0
        self.filter_steps = 0
        self.main = None

    def restore(self) -> None:
        for module, name, original in self._patched:
            setattr(module, name, original)


def bench_filterpy(main: tuple, steps: int, alpha: float = 0.01, beta: float = 2.0,
                   kappa: float = 0.0) -> dict:
    """filterpy's UKF over ``steps`` steps of the captured main-pass problem.

    Each step predicts and then updates with the channels measured at that step (the
    estimate's channels with a sensor noise; GPS only where its samples are).
    """
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    k0, k1, args = main
    fx, hx, fxi, hxi, x, S, u, z, zcols, Qs, Rs, p, dt, angle = args[:14]
    n = x.shape[0]
    rows = range(k0, min(k1, k0 + steps))
    zz = np.full((len(rows), Rs.shape[0]), np.nan)  # the measured columns in all channels
    zz[:, zcols] = z[k0:rows.stop]
    used = np.isfinite(zz).any(axis=0) & (Rs > 0)
    k_box = [k0]
    out_x, out_z = np.empty(n), np.empty(Rs.shape[0])

    def f(xs, dt_):  # the model's "next input" convention: predict to k with u[k]
        if fxi is not None:
            return fxi(np.ascontiguousarray(xs), u[k_box[0]], p, dt_, out_x).copy()
        return fx(np.ascontiguousarray(xs), u[k_box[0]], p, dt_)

    def h_all(xs):
        if hxi is not None:
            return hxi(np.ascontiguousarray(xs), u[k_box[0]], p, out_z).copy()
        return hx(np.ascontiguousarray(xs), u[k_box[0]], p)

    pts = MerweScaledSigmaPoints(n, alpha=alpha, beta=beta, kappa=kappa)
    ukf = UnscentedKalmanFilter(dim_x=n, dim_z=int(used.sum()), dt=dt, fx=f, hx=h_all,
                                points=pts)
    ukf.x = x.copy()
    ukf.P = S @ S.T
    ukf.Q = Qs @ Qs.T
    done, error = 0, None
    t0 = time.process_time()
    try:
        for k in rows:
            k_box[0] = k
            if done:
                ukf.predict()
            zk = zz[k - k0]
            now = np.flatnonzero(used & np.isfinite(zk))
            if len(now):
                ang = np.asarray(angle, dtype=bool)[now]

                def residual_z(a, b, ang=ang):
                    d = a - b
                    d[ang] = np.arctan2(np.sin(d[ang]), np.cos(d[ang]))
                    return d

                ukf.residual_z = residual_z
                ukf.update(zk[now], R=np.diag(Rs[now] ** 2),
                           hx=lambda xs, now=now: h_all(xs)[now])
            done += 1
    except Exception as exc:  # noqa: BLE001 - filterpy may fail (LinAlgError) on this model
        error = f"{type(exc).__name__} at step {done}: {str(exc)[:80]}"
    seconds = time.process_time() - t0
    return dict(steps=done, channels=int(used.sum()),
                us_per_step=round(seconds / max(done, 1) * 1e6, 1), error=error)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=600.0)
    parser.add_argument("--setups", nargs="+", default=["ground", "gps"])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--fidelity", choices=("point", "rigid"), default="point")
    parser.add_argument("--filterpy-steps", type=int, default=0,
                        help="also run filterpy's UKF for this many steps (0: not)")
    args = parser.parse_args()
    warnings.simplefilter("ignore")

    import kitewind
    from kitewind.estimation import estimate
    from kitewind.simulation.api import simulate

    sim = simulate("steady", fidelity=args.fidelity, duration=args.duration, seed=0,
                   wind_speed=8.0)
    out = {"kitewind": getattr(kitewind, "__version__", "?"), "source": kitewind.__file__,
           "fidelity": args.fidelity, "duration_s": args.duration}
    clock = KernelClock()
    try:
        for setup in args.setups:
            res = estimate(sim.log, setup=setup)  # warm-up: compile
            steps = int(res.summary["steps"])
            times, kernels, rows = [], [], None
            for _ in range(args.repeat):
                clock.reset()
                t0 = time.process_time()
                estimate(sim.log, setup=setup)
                times.append(time.process_time() - t0)
                kernels.append(clock.filter_s + clock.smoother_s)
                rows = (clock.filter_steps, clock.filter_s, clock.smoother_s)
            med = statistics.median(times)
            kmed = statistics.median(kernels)
            entry = {"steps": steps, "cpu_s": [round(t, 2) for t in times],
                     "us_per_step": round(1e6 * med / steps, 1),
                     "kernels_cpu_s": [round(t, 2) for t in kernels],
                     "kernels_share": round(kmed / med, 3),
                     "outside_over_kernels": round((med - kmed) / kmed, 3),
                     "filter_kernel_steps": rows[0],
                     "filter_kernel_us_per_step": round(1e6 * rows[1] / rows[0], 1),
                     "smoother_kernel_us_per_step": round(1e6 * rows[2] / steps, 1)}
            if args.filterpy_steps > 0 and clock.main is not None:
                fp = bench_filterpy(clock.main, args.filterpy_steps)
                entry["filterpy"] = fp
                if fp["steps"]:
                    entry["filterpy_over_filter_kernel"] = round(
                        fp["us_per_step"] / entry["filter_kernel_us_per_step"], 1)
            out[setup] = entry
            print(json.dumps({setup: entry}), flush=True)
    finally:
        clock.restore()
    print(json.dumps(out))


if __name__ == "__main__":
    main()
