"""The one adapter between campaigns and the rest of kitewind.

Everything a campaign needs from the readers, the estimator, the results writer and the
report machinery is called here (and, for the report files, in :mod:`.pooled` through the
public :mod:`kitewind.reports` API), so a change of those APIs touches few places:

- :func:`run_flight`, the task one Dask worker runs per flight: read the log, estimate,
  write the results partition, assess the flight against its paired lidar files
  (:func:`kitewind.reports.assess`, the same code as ``kitewind report``), store the
  assessment's tables, write the record;
- :func:`lidar_info`, :func:`read_profile`: lidar files for pairing and for the pooled
  report;
- :func:`read_assessment`: a flight's stored assessment, for
  :func:`kitewind.reports.pool_assessments`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import socket
import tempfile
import time
import traceback
import uuid
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from .. import __version__
from ..exceptions import KitewindError, KitewindWarning
from . import store
from .pairing import LidarFile, TimeSpan, explicit_lidar, pair_lidar
from .spec import FlightSpec, ReportSettings
from .storage import Location, local_copy

__all__ = ["FlightTask", "lidar_info", "run_flight"]

#: Exceptions that a bad input causes: the same input fails the same way, so a re-run with
#: unchanged inputs does not retry them (every other failure is retried on re-run).
DETERMINISTIC: tuple[type[BaseException], ...] = (KitewindError, FileNotFoundError,
                                                  IsADirectoryError, NotADirectoryError)


@dataclass(frozen=True)
class FlightTask:
    """Everything a worker needs to process one flight (small and picklable).

    Attributes
    ----------
    spec : FlightSpec
    out : str
        URL of the campaign's output folder.
    run_id : str
        Identifier of the campaign run (attempt markers).
    log_sha256 : str
    log_size : int
        [bytes]
    estimate_key : str
    lidar : tuple of LidarFile
        Candidates: all of the campaign's lidar files, or the flight's explicit ones.
    report : ReportSettings
    """

    spec: FlightSpec
    out: str
    run_id: str
    log_sha256: str
    log_size: int
    estimate_key: str
    lidar: tuple[LidarFile, ...]
    report: ReportSettings


def one_line(exc: BaseException) -> str:
    """``Type: message`` on one line (the first line of the message)."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, FileNotFoundError | PermissionError) and exc.filename:
        text = f"{exc.strerror or text}: {exc.filename}"
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


# ----------------------------------------------------------------------------------------
# memory of the worker process (Linux /proc; elsewhere the peak since the process started)


def _reset_peak_rss() -> None:
    with contextlib.suppress(OSError):
        with open("/proc/self/clear_refs", "w") as handle:  # "5": reset the peak RSS
            handle.write("5")


def _peak_rss_mb() -> float | None:
    try:
        with open("/proc/self/status") as handle:
            for line in handle:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    try:
        import resource

        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    except (ImportError, OSError):  # pragma: no cover - not POSIX
        return None


def _worker_address() -> str | None:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return None


# ----------------------------------------------------------------------------------------
# readers, estimator, results writer


def _read_log(spec: FlightSpec):  # noqa: ANN202 - FlightLog
    from ..data_formats import read_log

    with local_copy(spec.log) as path:
        log = read_log(path, format=spec.log_format)
    if spec.site:
        log.site = dataclasses.replace(log.site, **spec.site)
    return log


def _load_system(system: str | None):  # noqa: ANN202 - System or None
    if system is None:
        return None
    from ..data_formats import list_presets, load_system

    if system in list_presets():
        return load_system(system)
    with local_copy(system) as path:
        return load_system(path)


def system_digest(system: str | None) -> str:
    """Content digest of a flight's system (``"log"``: the log's own, hashed with it)."""
    if system is None:
        return "log"
    return store.digest(_load_system(system).to_dict())


def _estimate(logs: list, spec: FlightSpec):  # noqa: ANN202 - -> EstimateResult
    """Estimate the one log in ``logs``, which it takes out: neither this frame nor the
    caller's holds it during the run, so that estimate() can let go of it (a worker's
    memory, docs/performance.md)."""
    from ..estimation import estimate

    return estimate(logs.pop(), system=_load_system(spec.system), setup=spec.setup,
                    smooth=spec.smooth, rate=spec.rate, winch_mode=spec.winch_mode,
                    keep_filter=False)  # the campaign stores the smoothed table only


def _write_results(frame: pd.DataFrame, summary: dict[str, Any], path: Path) -> None:
    """The results table as Parquet and its JSON summary beside it.

    Same files as ``EstimateResult.write`` (the one results writer,
    :func:`kitewind.data_formats.results.write_results`, with the estimator's units); float
    columns are stored as float64 in every partition so the campaign dataset has one schema
    (the estimator stores logs over 1 M steps in float32).
    """
    from ..data_formats.results import write_results
    from ..estimation.results import RESULT_STATE_UNITS

    floats = {c: "float64" for c in frame.columns if str(frame[c].dtype) == "float32"}
    if floats:
        frame = frame.astype(floats)
    write_results(frame, summary, path, units=RESULT_STATE_UNITS)


# ----------------------------------------------------------------------------------------
# lidar and assessment


def lidar_info(url: str, sha256: str, size: int, *, report: ReportSettings) -> LidarFile:
    """Read a lidar file for pairing: its span, format, serial and heights.

    An unreadable file gives a :class:`LidarFile` with ``span=None`` and the reason.
    """
    try:
        profile = _read_one_profile(url, report)
    except (KitewindError, OSError, ValueError) as exc:
        return LidarFile(url=url, sha256=sha256, size=size, span=None, error=one_line(exc))
    if not len(profile):
        return LidarFile(url=url, sha256=sha256, size=size, span=None, format=profile.format,
                         error="no intervals in file")
    return LidarFile(url=url, sha256=sha256, size=size,
                     span=TimeSpan(profile.interval_start[0], profile.interval_end[-1]),
                     format=profile.format, serial=profile.serial,
                     heights=tuple(profile.heights))


def _read_one_profile(url: str, report: ReportSettings):  # noqa: ANN202 - LidarProfile
    from ..data_formats.lidar import read_lidar

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KitewindWarning)
        with local_copy(url) as path:
            return read_lidar(path, format=report.lidar_format,
                              height_offset=report.height_offset)


def read_profile(files: Sequence[LidarFile], report: ReportSettings):  # noqa: ANN201
    """One LidarProfile from several files (each aggregated to the comparison period)."""
    from ..data_formats.lidar import concat_profiles, resample_profile

    period = pd.Timedelta(report.comparison_settings().period)
    profiles = []
    for f in files:
        p = _read_one_profile(f.url, report)
        if p.averaging_period < period:
            p = resample_profile(p, period)
        profiles.append(p)
    return concat_profiles(profiles)


def _assess(frame: pd.DataFrame, summary: dict[str, Any], profile,  # noqa: ANN001
            report: ReportSettings):  # noqa: ANN202 - Assessment
    from ..reports import assess

    return assess(frame, profile, settings=report.comparison_settings(),
                  wind_profile=summary.get("wind_profile"))


#: Tables of a flight's assessment that its worker stores (``flights/NAME/assessment/``);
#: KPIs, shear and power density are recomputed over the pooled flights. The ones with a
#: meaningful index (minute, direction sector) keep it.
ASSESSMENT_TABLES: dict[str, bool] = {
    "windows": False, "per_height": False, "availability": False, "series": True,
    "wind_rose": True, "height_distribution": False,
}


def assessment_dir(name: str) -> str:
    return f"{store.flight_dir(name)}/assessment"


def _store_assessment(out: Location, name: str, assessment) -> None:  # noqa: ANN001
    """Write the tables of ``assessment`` and its small fields (``meta.json``)."""
    rel = assessment_dir(name)
    out.remove(rel)
    with tempfile.TemporaryDirectory(prefix="kitewind-flight-") as tmp:
        for table, keep_index in ASSESSMENT_TABLES.items():
            local = Path(tmp) / f"{table}.parquet"
            getattr(assessment, table).to_parquet(local, index=keep_index)
            out.put_file(local, f"{rel}/{table}.parquet")
    meta = {"has_lidar": assessment.has_lidar, "flight": assessment.flight,
            "wind_profile": assessment.wind_profile, "heights": list(assessment.heights),
            "air_density_source": assessment.air_density_source}
    out.write_text(f"{rel}/meta.json", store.dumps(meta))


def read_assessment(out: Location, name: str, report: ReportSettings,
                    lidar=None):  # noqa: ANN001, ANN201 - LidarProfile -> Assessment | None
    """A flight's stored assessment (``None`` when it has none).

    Parameters
    ----------
    lidar : LidarProfile, optional
        The campaign's lidar profile, set as the profile of a flight assessed against one
        (the pooled report reads the lidar files once).
    """
    import json

    from ..reports import Assessment

    rel = assessment_dir(name)
    if not out.exists(f"{rel}/meta.json"):
        return None
    meta = json.loads(out.read_text(f"{rel}/meta.json"))
    tables = {}
    for table in ASSESSMENT_TABLES:
        with out.fs.open(out._p(f"{rel}/{table}.parquet"), "rb") as handle:
            tables[table] = pd.read_parquet(handle)
    flight = dict(meta["flight"])
    for key in ("start", "end"):
        if flight.get(key) is not None:
            flight[key] = pd.Timestamp(flight[key])
    return Assessment(**tables, kpis=pd.DataFrame(), shear=pd.DataFrame(),
                      power_density=pd.DataFrame(),
                      profile=lidar if meta["has_lidar"] else None,
                      settings=report.comparison_settings(),
                      air_density_source=meta["air_density_source"],
                      wind_profile=meta["wind_profile"],
                      heights=tuple(float(h) for h in meta["heights"]), flight=flight)


# ----------------------------------------------------------------------------------------
# the flight task


def _attempt(out: Location, task: FlightTask) -> int:
    """Leave an attempt marker and return this attempt's number within the run."""
    rel = f"{store.flight_dir(task.spec.name)}/attempts"
    prefix = f"{task.run_id}-"
    with contextlib.suppress(OSError):
        out.write_text(f"{rel}/{prefix}{uuid.uuid4().hex[:8]}", f"{os.getpid()}\n")
    try:
        return sum(1 for n in out.listdir(rel) if n.startswith(prefix))
    except OSError:
        return 1


def run_flight(task: FlightTask) -> dict[str, Any]:
    """Process one flight and return its record (also written to ``record.json``).

    Never raises for a bad input: the record says ``failed`` with the one-line reason.
    Memory: one flight's log, estimate and results table at a time.
    """
    spec, out = task.spec, Location(task.out)
    t0, cpu0 = time.perf_counter(), time.process_time()
    attempt = _attempt(out, task)
    _reset_peak_rss()
    timings: dict[str, float] = {}
    record: dict[str, Any] = {
        "name": spec.name, "status": "failed", "reason": None, "retryable": False,
        "log": {"path": spec.log, "sha256": task.log_sha256, "size": task.log_size},
        "settings": spec.settings(), "estimate_key": task.estimate_key, "key": None,
        "run_id": task.run_id, "attempt": attempt, "kitewind_version": __version__,
        "worker": _worker_address(), "host": socket.gethostname(), "pid": os.getpid(),
    }
    messages: list[str] = []
    fdir = store.flight_dir(spec.name)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", KitewindWarning)
            tic = time.perf_counter()
            log = _read_log(spec)
            span = TimeSpan(log.start, log.end)
            record["log"]["format"] = log.format
            record["span"] = span.to_dict()
            record["site"] = log.site.to_dict()
            record["system"] = log.system.name if spec.system is None else spec.system
            timings["read_s"] = time.perf_counter() - tic
            tic = time.perf_counter()
            logs = [log]
            del log
            result = _estimate(logs, spec)
            timings["estimate_s"] = time.perf_counter() - tic
            tic = time.perf_counter()
            frame, summary = result.to_frame(), dict(result.summary)
            del result
            record["steps"] = int(summary.get("steps", len(frame)))
            record["converged_share"] = summary.get("converged_share")
            record["setup"] = summary.get("setup", spec.setup)
            with tempfile.TemporaryDirectory(prefix="kitewind-flight-") as tmp:
                local = Path(tmp) / store.RESULTS_PART
                _write_results(frame, summary, local)
                out.put_file(local, store.results_part(spec.name))
                out.put_file(local.with_suffix(".json"), f"{fdir}/summary.json")
            timings["write_s"] = time.perf_counter() - tic
            tic = time.perf_counter()
            if spec.lidar is not None:
                paired = explicit_lidar(spec.lidar, task.lidar)
            else:
                paired = pair_lidar(span, task.lidar)
            record["lidar"] = [{"path": f.url, "sha256": f.sha256} for f in paired]
            profile = read_profile(paired, task.report) if paired else None
            assessment = _assess(frame, summary, profile, task.report)
            _store_assessment(out, spec.name, assessment)
            w = assessment.windows
            record["windows"] = {"total": int(len(w)), "valid": assessment.n_valid,
                                 "against_lidar": bool(paired)}
            del assessment, profile
            valid = frame["converged"].to_numpy(bool) if "converged" in frame else None
            heights = frame["height"].to_numpy(float)
            record["kite_height_mean"] = float(heights[valid].mean()) if (
                valid is not None and valid.any()) else None
            del frame
            timings["compare_s"] = time.perf_counter() - tic
            record["key"] = store.flight_key(task.estimate_key, paired,
                                             task.report.key_settings())
            record["status"] = "ok"
        messages = [str(w.message) for w in caught if issubclass(w.category, Warning)]
    except Exception as exc:  # noqa: BLE001 - a broken flight must never stop the others
        record["status"] = "failed"
        record["reason"] = one_line(exc)
        record["retryable"] = not isinstance(exc, DETERMINISTIC)
        if record["retryable"]:
            record["traceback"] = traceback.format_exc(limit=8)
        for rel in (store.results_part(spec.name), f"{fdir}/summary.json",
                    assessment_dir(spec.name)):
            with contextlib.suppress(OSError):
                out.remove(rel)
    record["warnings"] = sorted(set(messages))
    timings["total_s"] = time.perf_counter() - t0
    timings["cpu_s"] = time.process_time() - cpu0  # < total_s when the core was shared
    record["timings"] = timings
    record["peak_rss_mb"] = _peak_rss_mb()
    record["finished"] = pd.Timestamp.now(tz="UTC").isoformat()
    out.write_text(f"{fdir}/record.json", store.dumps(record))
    return record


# ----------------------------------------------------------------------------------------
# report inputs


def input_file(role: str, url: str, sha256: str, size: int, note: str = ""):  # noqa: ANN201
    """An :class:`~kitewind.reports.content.InputFile` of a hashed campaign input."""
    from ..reports.content import InputFile

    return InputFile(role=role, name=os.path.basename(url.rstrip("/")), path=url, size=size,
                     sha256=sha256, note=note)
