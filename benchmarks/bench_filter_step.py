"""The estimator's own filter step on a real problem: its model calls and its kernel.

Run: ``python benchmarks/bench_filter_step.py LOG [--setup ground] [--repeat 200]``

Estimates ``LOG`` once with the defaults (smoothed) and keeps the arguments the estimate
hands to the smoother for its main pass (the model functions, inputs, measurements,
parameters, noise, bounds). Then, on that problem:

- ``fx_into`` and ``hx_into`` at 2000 consecutive smoothed states of the flying part, each
  with its own inputs, in a compiled loop: the best of ``--repeat`` loops, per call. This is
  the model as the filter calls it (anemometer, line model, profile and pitot as the log and
  setup have them), which ``bench_model.py``'s fixed state and default parameters are not;
- ``run_filter`` over 3000 steps of the main pass, from the filter's state after the 20 000
  steps before them: CPU time per step, minimum and median of ``--kernel-repeat`` runs.

Short loops, minima and medians, because this machine is shared: compare checkouts by
alternating them (``PYTHONPATH=`` a worktree), in one session. Prints JSON.
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from typing import Any

import numba
import numpy as np

import kitewind.estimation.estimator as _estimator
from kitewind.data_formats import read_log
from kitewind.estimation.srukf import run_filter
from kitewind.model import pointmass as pm

_FILTER_KEYS = ("x0", "S0", "Qs", "Rs", "p", "dt", "angle_mask", "alpha", "beta", "kappa",
                "gate_probability", "x_min", "x_max", "fx_next_input", "gate_mode",
                "noise_from", "offset_from", "noise_scale_from", "z_columns")


@numba.njit  # not cached: a cache would not see a change of the model it calls
def _loop_fx(Q, U, p, dt, out):
    acc = 0.0
    for k in range(Q.shape[0]):
        pm.fx_into(Q[k], U[k], p, dt, out)
        acc += out[0]
    return acc


@numba.njit  # not cached: a cache would not see a change of the model it calls
def _loop_hx(Q, U, p, out):
    acc = 0.0
    for k in range(Q.shape[0]):
        pm.hx_into(Q[k], U[k], p, out)
        acc += out[0]
    return acc


def capture(log_path: str, setup: str) -> tuple[dict[str, Any], np.ndarray]:
    """The main pass's smoother arguments and the smoothed states of one estimate."""
    captured: dict[str, Any] = {}
    original = _estimator.run_smoother

    def spy(fx: Any, hx: Any, **kw: Any) -> Any:
        if not captured:
            captured.update(kw)
        return original(fx, hx, **kw)

    _estimator.run_smoother = spy
    try:
        result = _estimator.estimate(read_log(log_path), setup=setup, smooth=True)
    finally:
        _estimator.run_smoother = original
    if not captured:
        raise SystemExit("the estimate did not reach its smoothed main pass")
    return captured, np.asarray(result.mean)


def _best_per_call(loop: Any, *args: Any, n: int, repeat: int) -> float:
    loop(*args)
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        loop(*args)
        best = min(best, time.perf_counter() - t)
    return best / n * 1e9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("log")
    parser.add_argument("--setup", default="ground")
    parser.add_argument("--repeat", type=int, default=200, help="model loops (best of)")
    parser.add_argument("--kernel-repeat", type=int, default=10, help="filter runs")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    kw, mean = capture(args.log, args.setup)
    u, z = kw["u"], kw["z"]
    off = mean.shape[0] - u.shape[0]  # the main pass starts after the burn-in
    a, b = 1000, 3000
    Q = np.ascontiguousarray(mean[off + a:off + b], dtype=np.float64)
    U = np.ascontiguousarray(u[a:b], dtype=np.float64)
    p, dt = np.asarray(kw["p"], dtype=np.float64), float(kw["dt"])
    out = {"log": args.log, "setup": args.setup, "states": int(Q.shape[1]),
           "fx_into_ns": round(_best_per_call(_loop_fx, Q, U, p, dt, np.empty(Q.shape[1]),
                                              n=len(Q), repeat=args.repeat), 1),
           "hx_into_ns": round(_best_per_call(_loop_hx, Q, U, p, np.empty(pm.NZ),
                                              n=len(Q), repeat=args.repeat), 1)}
    fk = {k: kw[k] for k in _FILTER_KEYS if k in kw}
    fk["fx_into"], fk["hx_into"] = pm.fx_into, pm.hx_into
    n0, n1 = 20000, 23000
    if u.shape[0] < n1 + 1:
        raise SystemExit(f"the main pass has {u.shape[0]} steps; the kernel needs {n1 + 1}")
    before = run_filter(pm.fx, pm.hx, **{**fk, "u": u[:n0 + 1], "z": z[:n0 + 1]})
    fk["x0"] = np.asarray(before.x[-1])
    uu, zz = np.ascontiguousarray(u[n0:n1]), np.ascontiguousarray(z[n0:n1])
    run_filter(pm.fx, pm.hx, u=uu, z=zz, **fk)
    times = []
    for _ in range(args.kernel_repeat):
        t = time.process_time()
        run_filter(pm.fx, pm.hx, u=uu, z=zz, **fk)
        times.append((time.process_time() - t) / (n1 - n0) * 1e6)
    out["filter_us_per_step_min"] = round(float(np.min(times)), 1)
    out["filter_us_per_step_median"] = round(float(np.median(times)), 1)
    out["sigma_points"] = 2 * int(Q.shape[1]) + 1
    print(json.dumps(out))


if __name__ == "__main__":
    main()
