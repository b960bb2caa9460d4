"""The paper's limit-accuracy study: steady wind from 5 to 12 m/s, mean errors over one
periodic pumping cycle after convergence, per sensor setup, with quadratic fits.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..estimation.evaluation import times_of
from .common import (
    SETUPS,
    ProgressCallback,
    cycle_bounds,
    error_series,
    markdown_table,
    run_cases,
    write_json,
)


def _limits_case(*, wind_speed: float, setups: tuple[str, ...], fidelity: str, duration: float,
                 seed: int, rate: float | None) -> dict:
    from ..estimation import estimate
    from ..simulation.api import simulate

    sim = simulate("steady", fidelity=fidelity, duration=duration, seed=seed,
                   wind_speed=wind_speed)
    truth = sim.truth
    times = times_of(truth)
    secs = (times - times[0]).total_seconds().to_numpy()
    length_col = "tether_length" if "tether_length" in truth else None
    cycles = (cycle_bounds(secs, truth[length_col].to_numpy(float)) if length_col else [])
    out: dict[str, Any] = {"wind_speed": wind_speed, "cycles": cycles, "setups": {}}
    # the last full cycle that starts after half the flight (the estimate has converged)
    late = [c for c in cycles if c[0] >= duration / 2]
    if late:
        window = late[-1]
        out["period_s"] = window[1] - window[0]
    else:
        window = (duration / 2, duration)
        out["period_s"] = None
    out["window_s"] = window
    for setup in setups:
        result = estimate(sim.log, setup=setup, smooth=True, rate=rate)
        entry = {}
        for which, label in (("filter", "filter"), ("best", "smoother")):
            err = error_series(result.to_frame(which=which), truth)
            sel = (err["seconds"] >= window[0]) & (err["seconds"] < window[1])
            e = err[sel]
            entry[label] = {
                "e_vel": float(e["velocity_error"].mean()) if "velocity_error" in e else None,
                "e_pos": float(e["position_error"].mean()) if "position_error" in e else None,
                "e_w": float(e["wind_vector_error"].mean()) if "wind_vector_error" in e else None,
                "speed_bias": float(e["speed_error"].mean()),
                "direction_bias": float(e["direction_error"].mean()),
            }
        out["setups"][setup] = entry
    return out


def run_limits_study(out_dir: str | Path, *, quick: bool = False, workers: int = 1,
                     seed: int = 0, fidelity: str | None = None,
                     wind_speeds: list[float] | None = None, duration: float | None = None,
                     setups: tuple[str, ...] = SETUPS,
                     progress: ProgressCallback | None = None) -> dict:
    """Run the limit-accuracy study; write figures, a table and ``results.json``.

    Parameters
    ----------
    out_dir : path
        Output folder (created).
    quick : bool
        Reduced grid for tests: 6 and 10 m/s, point-mass fidelity, 8 minutes, 20 Hz filter.
    workers : int
        Parallel processes (one per wind speed).
    seed : int
        Simulation seed.
    fidelity : {"rigid", "point"}, optional
        Default rigid (point when ``quick``).
    wind_speeds : list of float, optional
        Default 5 to 12 m/s in 0.5 m/s steps. [m/s]
    duration : float, optional
        Simulated time per case; default 20 min (8 min when ``quick``). [s]
    setups : tuple of str
        Sensor setups.
    progress : callable, optional
        ``progress(done, total)`` per wind speed.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fidelity = fidelity or ("point" if quick else "rigid")
    if wind_speeds is None:
        wind_speeds = [6.0, 10.0] if quick else [float(v) for v in np.arange(5.0, 12.01, 0.5)]
    duration = duration or (480.0 if quick else 1200.0)
    rate = 20.0 if quick else None
    cases = [dict(wind_speed=u, setups=setups, fidelity=fidelity, duration=duration,
                  seed=seed + i, rate=rate) for i, u in enumerate(wind_speeds)]
    outs = run_cases(_limits_case, cases, workers=workers, progress=progress)

    results: dict[str, Any] = {"study": "limits", "fidelity": fidelity, "duration_s": duration,
                               "seed": seed, "quick": quick, "cases": outs, "fits": {}}
    rows = []
    for setup in setups:
        for label in ("filter", "smoother"):
            fits = {}
            for key in ("e_vel", "e_pos", "e_w"):
                u = np.array([o["wind_speed"] for o in outs])
                e = np.array([np.nan if o["setups"][setup][label][key] is None
                              else o["setups"][setup][label][key] for o in outs])
                ok = np.isfinite(e)
                deg = min(2, int(ok.sum()) - 1)
                fits[key] = np.polyfit(u[ok], e[ok], deg).tolist() if deg >= 0 else None
            results["fits"][f"{setup}/{label}"] = fits
    for o in outs:
        for setup in setups:
            for label in ("filter", "smoother"):
                e = o["setups"][setup][label]
                rows.append([f"{o['wind_speed']:.1f}", setup, label,
                             *(float("nan") if e[k] is None else e[k]
                               for k in ("e_vel", "e_pos", "e_w"))])
    table = markdown_table(["wind [m/s]", "setup", "estimate", "e_vel∞ [m/s]", "e_pos∞ [m]",
                            "e_w∞ [m/s]"], rows)
    (out_dir / "table.md").write_text(table + "\n")
    results["table_markdown"] = table
    fig = limits_figure(outs, results["fits"], setups)
    fig.savefig(out_dir / "limit_accuracies.png", dpi=120)
    import matplotlib.pyplot as plt

    plt.close(fig)
    results["figures"] = ["limit_accuracies.png"]
    write_json(out_dir / "results.json", results)
    return results


def limits_figure(outs: list[dict], fits: dict, setups: tuple[str, ...]):
    """Limit accuracies e_vel, e_pos, e_w against wind speed with quadratic fits."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    colors = {"ground": "tab:blue", "airborne": "tab:orange", "gps": "tab:green"}
    with plt.style.context("default"):
        fig, axes = plt.subplots(1, 3, figsize=(13, 4), layout="constrained")
        u = np.array([o["wind_speed"] for o in outs])
        uu = np.linspace(u.min(), u.max(), 100)
        for ax, key, ylabel in zip(axes, ("e_vel", "e_pos", "e_w"),
                                   ("e_vel∞ [m/s]", "e_pos∞ [m]", "e_w∞ [m/s]"), strict=True):
            for setup in setups:
                for label, marker, ls in (("filter", "o", "-"), ("smoother", "s", "--")):
                    e = [o["setups"][setup][label][key] for o in outs]
                    e = np.array([np.nan if v is None else v for v in e])
                    c = colors.get(setup, "k")
                    ax.plot(u, e, marker, color=c, ms=4, mfc="none" if label == "smoother" else c)
                    coef = fits[f"{setup}/{label}"][key]
                    if coef is not None:
                        ax.plot(uu, np.polyval(coef, uu), ls, color=c, lw=1,
                                label=f"{setup} {label}")
            ax.set_xlabel("mean wind speed [m/s]")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7)
        fig.suptitle("Limit accuracies over one pumping cycle after convergence")
    return fig
