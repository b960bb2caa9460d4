"""Benchmark: read a kitewind MCAP log into the timeline (time and peak memory).

Target (issue 2): a 10-hour, 100 Hz log with 10 streams (36 M per-sample messages' worth of
data) read into the timeline in <= 20 s with <= 2 GB peak memory. The default run is a
scaled-down 1-hour log; the reading step runs in a fresh subprocess so that its peak RSS is
its own, and the result is extrapolated linearly to 10 h.

    python benchmarks/bench_read_log.py            # 1 h
    python benchmarks/bench_read_log.py --hours 2  # check the scaling
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

RATE = 100.0  # [Hz]
T0 = 1_700_000_000_000_000_000  # [ns]


def make_log(hours: float, seed: int = 0, dropouts: float = 0.0):
    """10 streams at 100 Hz, 29 fields, smooth signals plus noise at full float precision.

    ``dropouts`` removes that share of samples at random from every stream but ``tether``:
    such streams are no longer exactly on the clock, and the timeline copies them (the
    worst case for memory).
    """
    from kitewind.data_formats import FlightLog, load_system
    from kitewind.data_formats._streams import make_frame

    rng = np.random.default_rng(seed)
    n = int(hours * 3600 * RATE)
    t = T0 + np.arange(n, dtype=np.int64) * int(1e9 / RATE)
    s = np.arange(n) / RATE

    def sig(scale: float, period: float) -> np.ndarray:
        return scale * np.sin(2 * math.pi * s / period) + rng.normal(0, 0.01 * scale, n)

    layout = {
        "tether": ["tether_length", "tether_reelout_speed", "tether_force", "tether_elevation",
                   "tether_azimuth"],
        "winch": ["winch_torque"],
        "steering": ["steering_input", "depower_input"],
        "kite_acceleration": ["acceleration_x", "acceleration_y", "acceleration_z"],
        "airspeed": ["airspeed"],
        "gps": [f"gps_{k}_{a}" for k in ("position", "velocity") for a in "xyz"],
        "anemometer": ["ground_wind_speed", "ground_wind_direction"],
        "reference": ["reference_wind_direction"],
        "truth": [f"{k}_{a}" for k in ("position", "velocity") for a in "xyz"],
    }
    streams = {}
    for k, (stream, cols) in enumerate(layout.items()):
        keep = (rng.random(n) >= dropouts) if (dropouts and stream != "tether") else slice(None)
        streams[stream] = make_frame((t + k * 1000)[keep], {c: sig(1.0 + j, 20.0 + j + k)[keep]
                                                            for j, c in enumerate(cols)})
    streams["flight_phase"] = make_frame(t, {
        "phase": (s // 30 % 4).astype(np.int64), "cycle": (s // 120).astype(np.int64)})
    return FlightLog(streams=streams, system=load_system("ek30"))


def _rss() -> int:
    """Current resident memory of this process. [bytes]"""
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def read_step(path: str) -> dict:
    """Read the log and build the timeline; return timings and peak RSS."""
    import warnings

    t_import = time.perf_counter()
    from kitewind.data_formats import build_timeline, read_log

    warnings.simplefilter("ignore")
    baseline = _rss()
    c0 = time.process_time()
    t0 = time.perf_counter()
    log = read_log(path)
    t1 = time.perf_counter()
    timeline = build_timeline(log)
    t2 = time.perf_counter()
    c2 = time.process_time()
    samples = sum(len(f) for f in log.streams.values())
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
    held = _rss()
    return {"baseline_rss_bytes": baseline, "held_rss_bytes": held, "cpu_s": c2 - c0,
            "import_s": t0 - t_import, "read_s": t1 - t0, "timeline_s": t2 - t1,
            "samples": samples, "ticks": len(timeline), "variables": len(timeline.values),
            "peak_rss_bytes": peak}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0)
    parser.add_argument("--dropouts", type=float, default=0.0,
                        help="share of samples dropped from every stream but tether")
    parser.add_argument("--keep", type=Path, default=None, help="write the log here")
    parser.add_argument("--read-only", type=str, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.read_only:
        print(json.dumps(read_step(args.read_only)))
        return

    from kitewind.data_formats import write_mcap

    with tempfile.TemporaryDirectory() as tmp:
        path = args.keep or Path(tmp) / "bench.mcap"
        t0 = time.perf_counter()
        log = make_log(args.hours, dropouts=args.dropouts)
        t1 = time.perf_counter()
        write_mcap(log, path)
        t2 = time.perf_counter()
        del log
        size = path.stat().st_size
        out = subprocess.run([sys.executable, __file__, "--read-only", str(path)],
                             check=True, capture_output=True, text=True)
        result = json.loads(out.stdout.strip().splitlines()[-1])
    scale = 10.0 / args.hours
    base, peak = result["baseline_rss_bytes"], result["peak_rss_bytes"]
    total = result["read_s"] + result["timeline_s"]
    print(f"log: {args.hours:g} h at {RATE:g} Hz, 10 streams, dropouts {args.dropouts:g}, "
          f"{result['samples']:,} samples "
          f"(= per-sample messages), {result['variables']} variables; file {size / 1e6:.1f} MB")
    print(f"generate {t1 - t0:.1f} s, write_mcap {t2 - t1:.1f} s")
    print(f"read_log {result['read_s']:.2f} s, build_timeline {result['timeline_s']:.2f} s, "
          f"total {total:.2f} s (CPU {result['cpu_s']:.2f} s); "
          f"peak RSS {result['peak_rss_bytes'] / 1e9:.2f} GB "
          f"(import {result['import_s']:.2f} s not counted)")
    print(f"per sample: {1e9 * total / result['samples']:.0f} ns")
    print(f"load average now: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"extrapolated to 10 h (x{scale:g}, linear): {total * scale:.1f} s wall, "
          f"{result['cpu_s'] * scale:.1f} s CPU; "
          f"peak memory: baseline {base / 1e9:.2f} GB after imports + "
          f"{(peak - base) / 1e9:.2f} GB x {scale:g} = "
          f"{(base + (peak - base) * scale) / 1e9:.2f} GB")
    print(f"memory held at the end (log + timeline): {(result['held_rss_bytes'] - base) / 1e9:.2f}"
          f" GB above baseline")


if __name__ == "__main__":
    main()
