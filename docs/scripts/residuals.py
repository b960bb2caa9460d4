"""Per channel, how the smoothed estimate's residuals compare with the noise the filter assumed.

Runs the estimator on a log and evaluates the measurement model at the smoothed state of
every ``--every``-th converged step. For each measurement channel of the setup it prints the
residual (measured minus modelled) over the noise the filter gave that channel (the sensor
noise, times the pitot's noise factor, plus the model-std channels), as RMS and mean, the
raw RMS in the channel's units, and the residual's lag-one autocorrelation.

On a simulated log the normalised RMS sits somewhat below 1 (a smoothed residual is smaller
than an innovation) and the lag-one correlation near 0. A real log that departs from that in
one channel points at what the model or the noise table gets wrong there: a mean far from 0
is a bias (the GPS velocity's offset from its track, docs/validation.md item 11, showed as a
mean of +0.17 on the 2019 flight's east velocity), an RMS far below the simulator's a sensor
better than its noise, a lag-one correlation near 1 a filtered sensor output.

Usage::

    python docs/scripts/residuals.py LOG [--setup gps] [--system PRESET] [--every 5]
        [--options JSON] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import json
import warnings

import numpy as np

import kitewind.estimation.estimator as est
from kitewind import model as kite_model
from kitewind.data_formats import read_log
from kitewind.data_formats.systems import load_system
from kitewind.model import spec


def channel_residuals(problem, mean: np.ndarray, converged: np.ndarray,
                      every: int = 5) -> dict:
    """Normalised residual statistics per used channel (see the module docstring)."""
    z = np.asarray(problem.full_z(), dtype=np.float64)  # the spec's channel order
    model = np.full_like(z, np.nan)
    for k in range(0, len(mean), every):
        if converged[k] and np.all(np.isfinite(mean[k])):
            model[k] = kite_model.hx(np.ascontiguousarray(mean[k], dtype=np.float64),
                                     np.asarray(problem.u[k], dtype=np.float64),  # float32 if long
                                     problem.p)
    out = {}
    for j, name in enumerate(spec.CHANNEL_NAMES):
        if name not in problem.used:
            continue
        r = z[:, j] - model[:, j]
        if problem.angle_mask[j]:
            r = (r + np.pi) % (2 * np.pi) - np.pi
        var = np.full(len(r), problem.Rs[j] ** 2)
        if problem.noise_scale_from[j] >= 0:
            var = var * model[:, problem.noise_scale_from[j]]
        if problem.noise_from[j] >= 0:
            var = var + model[:, problem.noise_from[j]] ** 2
        ok = np.isfinite(r) & np.isfinite(var) & (var > 0)
        if ok.sum() < 10:
            continue
        rn = r[ok] / np.sqrt(var[ok])
        out[name] = {"samples": int(ok.sum()),
                     "rms_normalised": float(np.sqrt(np.mean(rn**2))),
                     "mean_normalised": float(np.mean(rn)),
                     "rms": float(np.sqrt(np.mean(r[ok] ** 2))),
                     "noise": float(problem.Rs[j]),
                     "lag1": float(np.corrcoef(rn[:-1], rn[1:])[0, 1])}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log")
    parser.add_argument("--setup", default="gps")
    parser.add_argument("--system", default=None)
    parser.add_argument("--every", type=int, default=5, help="every N-th step")
    parser.add_argument("--options", default="{}", help="estimator options as JSON")
    parser.add_argument("--json", default=None, help="also write the table as JSON")
    args = parser.parse_args()

    captured = {}
    build = est.build_problem

    def keep_last(*a, **kw):  # the last pass's problem is the one the result belongs to
        captured["problem"], captured["seg"] = build(*a, **kw), a[1]
        return captured["problem"]

    est.build_problem = keep_last
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        log = read_log(args.log)
        kw = json.loads(args.options)
        if args.system:
            kw["system"] = load_system(args.system)
        res = est.estimate(log, setup=args.setup, **kw)
    problem, seg = captured["problem"], captured["seg"]
    table = channel_residuals(problem, np.asarray(res.mean[seg]), res.converged[seg],
                              every=args.every)
    print(f"{args.log}, {args.setup} setup: NIS per degree of freedom "
          f"{res.summary['mean_nis_per_dof']:.3f}")
    print(f"{'channel':24s} {'rms/noise':>9s} {'mean/noise':>10s} {'rms':>10s} "
          f"{'noise':>8s} {'lag-1':>6s}")
    for name, row in table.items():
        print(f"{name:24s} {row['rms_normalised']:9.3f} {row['mean_normalised']:10.3f} "
              f"{row['rms']:10.4g} {row['noise']:8.4g} {row['lag1']:6.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"log": args.log, "setup": args.setup,
                       "nis_per_dof": res.summary["mean_nis_per_dof"], "channels": table},
                      fh, indent=1)


if __name__ == "__main__":
    main()
