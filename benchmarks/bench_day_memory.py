"""Benchmark: peak memory and wall time of ``kitewind estimate`` on a long log.

Issue 11's goal for a 10-hour, 100 Hz day: peak RSS <= 1 GB (10^9 bytes), <= 3 min. This
simulates a steady point-mass day (``kitewind simulate --fidelity point --duration``; about
40 MB per hour of log) unless ``--log`` names one, then runs ``kitewind estimate`` on it
once per setup, each in a fresh child process. It reports each child's own peak RSS
(``ru_maxrss`` from ``wait4``; POSIX) and wall time as JSON. docs/performance.md has the
figures and the stage-by-stage probe.

    python benchmarks/bench_day_memory.py                      # 10 h, ground (~10 min)
    python benchmarks/bench_day_memory.py --setups ground gps
    python benchmarks/bench_day_memory.py --log day10.mcap --setups gps
    python benchmarks/bench_day_memory.py --hours 0.2          # a quick check that it runs

Logs over ``low_memory_steps`` (1 M filter steps, 2.8 h at 100 Hz) take the long-log path
(float32 storage, the result's states in a scratch file); shorter ones are held in float64.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GOAL_BYTES = 1e9


def _run_child(args: list[str]) -> dict:
    """Run ``args`` in a child process: its wall time and its own peak RSS (``wait4``)."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(args, stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        stdout, stderr = out.read(), err.read()
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed:\n{stderr[-2000:]}")
    peak_kib = int(usage.ru_maxrss)  # KiB on Linux
    return {"wall_s": round(wall, 1), "peak_rss_kib": peak_kib,
            "peak_rss_gb": round(peak_kib * 1024 / 1e9, 3), "stdout": stdout}


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-c", "from kitewind.cli.main import app; app()", *args]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=10.0)
    parser.add_argument("--setups", nargs="+", default=["ground"],
                        choices=["ground", "airborne", "gps"])
    parser.add_argument("--log", type=Path, help="an existing log instead of simulating one")
    parser.add_argument("--keep", action="store_true", help="keep the log and the results")
    args = parser.parse_args()

    folder = Path(tempfile.mkdtemp(prefix="kitewind-day-"))
    log = args.log
    report: dict = {"hours": args.hours if log is None else None, "goal_gb": GOAL_BYTES / 1e9}
    try:
        if log is None:
            log = folder / "day.mcap"
            sim = _run_child(_cli("simulate", str(log), "--fidelity", "point",
                                  "--duration", str(args.hours * 3600.0)))
            report["simulate_wall_s"] = sim["wall_s"]
        report["log"] = str(log)
        report["log_mb"] = round(os.path.getsize(log) / 1e6, 1)
        for setup in args.setups:
            out = folder / f"estimate_{setup}.parquet"
            run = _run_child(_cli("estimate", str(log), "-o", str(out), "--setup", setup))
            summary = json.loads(run.pop("stdout"))
            run.update(steps=summary["steps"], runtime_s=summary["runtime_s"],
                       converged_share=summary["converged_share"],
                       peak_under_1_gb=run["peak_rss_gb"] <= GOAL_BYTES / 1e9)
            report[setup] = run
            print(json.dumps({setup: run}), flush=True)
    finally:
        if args.keep:
            report["kept"] = str(folder)
        else:
            for path in folder.iterdir():
                if args.log is None or path != log:
                    path.unlink()
            folder.rmdir()
    print(json.dumps(report, indent=2))


if __name__ == "__main__":
    main()
