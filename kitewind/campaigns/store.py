"""The campaign's output folder: a resumable, content-addressed store.

Layout of ``OUT``::

    campaign.json                      what was run: inputs + SHA-256, status, timings
    results/flight=<name>/part-0.parquet   results table of each ok flight (one dataset)
    flights/<name>/record.json         the flight's record, written LAST (commit marker)
    flights/<name>/summary.json        the estimator's summary
    flights/<name>/windows.parquet     ten-minute windows against the paired lidar files
    flights/<name>/per_height.parquet  the per-height matches
    flights/<name>/attempts/           one marker per attempt of the current run
    report.html, report.pdf, kpis.json, windows.csv, windows_per_height.csv

A flight is *done* when ``record.json`` exists and its ``key`` equals the key of the
flight's current inputs and settings:

- ``estimate_key`` = SHA-256 of (the log's SHA-256, the flight's settings, the system's
  content, the kitewind version, the source of the code that makes an estimate:
  :data:`ESTIMATE_CODE`);
- ``key`` = SHA-256 of (``estimate_key``, the SHA-256 of each paired lidar file, the
  comparison settings, the source of the code that compares: :data:`COMPARE_CODE`);
  the report's key holds the source of the code that builds it (:data:`REPORT_CODE`).

So a resumed campaign recomputes its flights after any change of the code that made
them (an installed upgrade or an edited checkout alike), not only after a new version
number: a stored estimate or ten-minute window is never one of older code.

File times are never looked at. Every file is written atomically and the record last, so
a run killed at any moment loses only the flights that had not finished.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from .. import __version__
from .pairing import LidarFile
from .storage import Location

__all__ = ["code_digest", "digest", "estimate_key", "flight_key", "read_record"]

#: The package's parts (folders and modules of ``kitewind``) whose code makes a flight's
#: estimate: the readers and system files, the model and the estimator, and the modules
#: they import.
ESTIMATE_CODE = ("data_formats", "estimation", "model", "circular.py", "exceptions.py",
                 "nomenclature.py", "wind_profile.py")
#: The code that turns an estimate and its lidar files into the stored windows
#: (``reports.assess``; the modules it imports are in :data:`ESTIMATE_CODE`, which the flight
#: key holds through the estimate's key).
COMPARE_CODE = ("reports/comparison.py",)
#: The code that pools the stored windows into the campaign's report (its key,
#: :func:`kitewind.campaigns.pooled.report_key`): the reports and the campaign's own
#: pooling and figures.
REPORT_CODE = ("reports", "campaigns/pooled.py", "campaigns/figures.py")

CAMPAIGN_FILE = "campaign.json"
RESULTS_DIR = "results"
FLIGHTS_DIR = "flights"
RESULTS_PART = "part-0.parquet"
REPORT_FILES: dict[str, str] = {
    "html": "report.html",
    "pdf": "report.pdf",
    "json": "kpis.json",
    "csv": "windows.csv",
    "csv_per_height": "windows_per_height.csv",
}


def jsonable(obj: Any) -> Any:
    """Plain JSON data (NaN/inf as ``null``, numpy scalars as Python numbers)."""
    import numpy as np
    import pandas as pd

    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.bool_ | bool):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, pd.Timestamp):
        return obj.isoformat()
    return obj


def dumps(obj: Any) -> str:
    """Indented JSON text of ``obj`` (see :func:`jsonable`)."""
    return json.dumps(jsonable(obj), indent=2, ensure_ascii=False) + "\n"


def digest(obj: Any) -> str:
    """SHA-256 (hex) of the canonical JSON of ``obj`` (sorted keys, no spaces)."""
    text = json.dumps(jsonable(obj), sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


@functools.cache
def code_digest(parts: tuple[str, ...]) -> str:
    """SHA-256 (hex) of the source files of the package's ``parts``.

    ``parts`` are folders or modules of ``kitewind`` (:data:`ESTIMATE_CODE`); a folder
    counts with every ``.py``, ``.yaml`` and ``.json`` file below it, by path and content.
    Computed once per process.
    """
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for part in parts:
        path = root / part
        files = ([path] if path.is_file() else
                 sorted(f for f in path.rglob("*") if f.is_file()
                        and f.suffix in (".py", ".yaml", ".json")
                        and "__pycache__" not in f.parts))
        if not files:
            raise FileNotFoundError(f"no source of kitewind's {part!r} at {path}")
        for f in files:
            h.update(f.relative_to(root).as_posix().encode("utf-8") + b"\0")
            h.update(f.read_bytes())
    return h.hexdigest()


def estimate_key(*, log_sha256: str, settings: dict[str, Any], system_digest: str) -> str:
    """Content key of a flight's estimate.

    Parameters
    ----------
    log_sha256 : str
        SHA-256 of the log (file or folder).
    settings : dict
        :meth:`FlightSpec.settings`.
    system_digest : str
        SHA-256 of the system's content (``"log"`` when the log's own system is used).
    """
    return digest({"log": log_sha256, "settings": settings, "system": system_digest,
                   "kitewind": __version__, "code": code_digest(ESTIMATE_CODE)})


def flight_key(estimate: str, lidar: Iterable[LidarFile], compare_settings: dict[str, Any]
               ) -> str:
    """Content key of a flight's whole result (estimate plus its lidar windows)."""
    return digest({"estimate": estimate, "lidar": [f.sha256 for f in lidar],
                   "compare": compare_settings, "code": code_digest(COMPARE_CODE)})


def flight_dir(name: str) -> str:
    return f"{FLIGHTS_DIR}/{name}"


def results_part(name: str) -> str:
    return f"{RESULTS_DIR}/flight={name}/{RESULTS_PART}"


def read_record(out: Location, name: str) -> dict[str, Any] | None:
    """The stored record of flight ``name``, or ``None`` (absent or unreadable)."""
    rel = f"{flight_dir(name)}/record.json"
    try:
        if not out.exists(rel):
            return None
        data = json.loads(out.read_text(rel))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def read_campaign(out: Location) -> dict[str, Any] | None:
    """The previous ``campaign.json``, or ``None``."""
    try:
        if not out.exists(CAMPAIGN_FILE):
            return None
        data = json.loads(out.read_text(CAMPAIGN_FILE))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None
