"""Markdown tables from the JSON that docs/scripts/accuracy.py writes."""

from __future__ import annotations

import json
import sys


def fmt(v, d=2):
    return "n/a" if v is None else f"{v:.{d}f}"


def main(path: str) -> None:
    rows = json.load(open(path))
    print("| fidelity | system | scenario | wind [m/s] | setup | 10-min speed error, smoothed "
          "[m/s] | 10-min direction error, smoothed [deg] | speed RMSE filter / smoother "
          "[m/s] | direction RMSE filter / smoother [deg] | filter: speed < 0.5 m/s after [s] "
          "| filter: direction < 5° after [s] | estimated states (2nd half) |")
    print("|" + "---|" * 12)
    for r in rows:
        s, f = r["smoother"], r["filter"]
        conv = f["convergence"][-1] if r["scenario"] == "step" else f["convergence"][0]
        label = "after step" if r["scenario"] == "step" else "from start"
        states = "; ".join(f"{k} {m:.3f} ± {sd:.3f}" for k, (m, sd) in
                           r.get("states", {}).items() if k != "steering_offset")
        pitot = r.get("pitot_scale", 1.0)
        system = r.get("system", "ek30") + (f", pitot ×{pitot:g}" if pitot != 1.0 else "")
        print(f"| {r['fidelity']} | {system} | {r['scenario']} | {r['wind_speed'] or '7→10'} | "
              f"{r['setup']} | "
              f"{', '.join(f'{v:+.2f}' for v in s['ten_min_speed'])} | "
              f"{', '.join(f'{v:+.1f}' for v in s['ten_min_direction'])} | "
              f"{fmt(f['speed_rmse'])} / {fmt(s['speed_rmse'])} | "
              f"{fmt(f['direction_rmse'], 1)} / {fmt(s['direction_rmse'], 1)} | "
              f"{fmt(conv['wind_speed_seconds'], 0)} ({label}) | "
              f"{fmt(conv['wind_direction_seconds'], 0)} | {states or '—'} |")


if __name__ == "__main__":
    main(sys.argv[1])
