"""The one reader and writer of the estimate's results table and the simulator's truth table.

Layout (``docs/results-format.md``): one row per filter step, Parquet (``.parquet``/``.pq``)
or CSV, and a JSON summary beside it (``<name>.json``). Every file states its units:

- Parquet: each field carries ``{"unit": ...}`` metadata, and the schema
  ``{"kitewind.results": {"version": 1, "kind": "results"|"truth"}}``;
- CSV: a first line ``# kitewind-results: {"version": 1, "kind": ..., "units": {...}}``.

Directions are DEGREES in every file (FROM, clockwise from true north): the results table
keeps them in degrees in memory too; the truth table holds radians in memory (SI inside, as
the simulator makes it) and :func:`write_truth` / :func:`read_truth` convert at the file
boundary. Truth files written before the unit metadata existed stored radians under the same
name; :func:`read_truth` reads them as radians (values beyond 2 pi: degrees, a foreign table).

The writer writes whatever columns it is given; units come from the caller's ``units``
mapping, then from :data:`RESULT_UNITS` / :data:`TRUTH_UNITS`, then from the canonical
nomenclature (non-angle variables), and ``<name>_std`` takes the unit of ``<name>``. A column
without a unit is an error: new columns must declare theirs. Before anything is written the
table is checked for impossible numbers (:data:`PHYSICAL_LIMITS`): a wind speed above 80 m/s
is an :class:`~kitewind.exceptions.EstimationError` and no file is written.
"""

from __future__ import annotations

import io
import json
import math
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..exceptions import EstimationError, FormatError, UnitWarning
from ..nomenclature import STREAMS
from ._files import atomic_path

#: Version of the results/truth file layout.
RESULTS_VERSION: int = 1
#: Schema-metadata key (Parquet) and first-line tag (CSV).
SCHEMA_KEY: str = "kitewind.results"
CSV_TAG: str = "# kitewind-results:"
#: Suffixes read as Parquet and as CSV.
PARQUET_SUFFIXES: tuple[str, ...] = (".parquet", ".pq")
CSV_SUFFIXES: tuple[str, ...] = (".csv", ".txt")
PARQUET_MAGIC: bytes = b"PAR1"
#: Columns every results table has.
REQUIRED_COLUMNS: tuple[str, ...] = ("time", "wind_speed", "wind_direction")

#: Units of the results table's known columns (directions in degrees).
RESULT_UNITS: dict[str, str] = {
    "time": "UTC",
    "position_x": "m", "position_y": "m", "position_z": "m",
    "velocity_x": "m/s", "velocity_y": "m/s", "velocity_z": "m/s",
    "acceleration_x": "m/s^2", "acceleration_y": "m/s^2", "acceleration_z": "m/s^2",
    "wind_x": "m/s", "wind_y": "m/s", "wind_z": "m/s",
    "c_L": "-", "c_D": "-", "c_u": "rad",
    "height": "m",
    "wind_speed": "m/s", "wind_direction": "deg",
    "nis": "-", "dof": "-", "converged": "-",
    # wind profile (issue 10)
    "wind_speed_ref": "m/s", "wind_direction_ref": "deg", "shear_exponent": "-",
    "veer": "deg/100 m", "wind_speed_ref_shear_exponent_cov": "m/s",
    # optional estimator states (kitewind.model.spec), so a table read back writes again
    "airspeed_scale": "-", "c_L_depower": "-", "c_D_depower": "-", "steering_offset": "-",
    "gravity_roll": "-", "radial_speed_offset": "m/s",
    "elevation_turn": "rad", "azimuth_turn": "rad",
}

#: Truth columns stored in radians in memory and in degrees in files.
TRUTH_ANGLES: tuple[str, ...] = ("wind_direction", "wind_direction_mean")

#: Units of the truth table's columns in files (directions in degrees).
TRUTH_UNITS: dict[str, str] = {
    "time": "UTC",
    **{v.name: ("deg" if v.name in TRUTH_ANGLES else v.unit) for v in STREAMS["truth"]},
    "acceleration_x": "m/s^2", "acceleration_y": "m/s^2", "acceleration_z": "m/s^2",
    "height": "m", "wind_z": "m/s", "tether_length": "m", "tether_reelout_speed": "m/s",
    "airspeed": "m/s", "c_L": "-", "c_D": "-", "c_u": "rad",
    "kcu_position_x": "m", "kcu_position_y": "m", "kcu_position_z": "m",
}

#: Largest magnitude a column may hold (a wind above 80 m/s is not a wind at a kite). [SI]
PHYSICAL_LIMITS: dict[str, float] = {
    "wind_speed": 80.0, "wind_speed_ref": 80.0, "wind_speed_mean": 80.0,
}

#: Conversions a reader applies when a file states another unit than expected.
_CONVERSIONS: dict[tuple[str, str], float] = {("rad", "deg"): 180.0 / math.pi,
                                              ("deg", "rad"): math.pi / 180.0}

_CANONICAL_UNITS = {v.name: v.unit for vs in STREAMS.values() for v in vs if v.unit != "rad"}


# ------------------------------------------------------------------------------ helpers


def jsonable(obj: Any) -> Any:
    """Plain JSON data: numpy scalars and arrays to Python, NaN/inf to ``None``, stamps ISO."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.floating):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, pd.Timestamp):
        return obj.isoformat()
    if isinstance(obj, pd.Timedelta):
        return obj.total_seconds()
    return obj


def units_for(columns: list[str], units: Mapping[str, str] | None = None, *,
              default: Mapping[str, str] = RESULT_UNITS) -> dict[str, str]:
    """The unit of every column: ``units``, then ``default``, then the nomenclature.

    ``<name>_std`` takes the unit of ``<name>``.

    Raises
    ------
    FormatError
        If a column has no unit (new columns must declare theirs).
    """
    given = dict(units or {})
    out: dict[str, str] = {}
    missing = []
    for column in columns:

        def lookup(name: str) -> str | None:
            return given.get(name) or default.get(name) or _CANONICAL_UNITS.get(name)

        unit = lookup(column)
        if unit is None and column.endswith("_std"):
            unit = lookup(column.removesuffix("_std"))
        if unit is None:
            missing.append(column)
        else:
            out[column] = unit
    if missing:
        raise FormatError(
            f"results column(s) {missing} have no unit: pass units={{name: unit}} to the "
            "writer (every column a kitewind file holds states its unit)"
        )
    return out


def check_physical(frame: pd.DataFrame, *, source: str = "results") -> None:
    """Refuse a table with impossible numbers (:data:`PHYSICAL_LIMITS`).

    Raises
    ------
    EstimationError
        If a wind speed column exceeds 80 m/s anywhere (nothing should then be written).
    """
    for column, limit in PHYSICAL_LIMITS.items():
        if column not in frame.columns:
            continue
        values = pd.to_numeric(frame[column], errors="coerce").to_numpy(float)
        with np.errstate(invalid="ignore"):
            bad = np.isfinite(values) & (np.abs(values) > limit) | np.isinf(values)
        if bad.any():
            peak = float(np.nanmax(np.abs(values[np.isfinite(values)]))) if np.isfinite(
                values).any() else math.inf
            raise EstimationError(
                f"{source}: {column} reaches {peak:.4g} m/s at {int(bad.sum())} of "
                f"{len(values)} steps, above the {limit:g} m/s a wind at a kite can have; "
                "nothing written. Check the log's units (angles in degrees where radians are "
                "expected?) and its tether length and force"
            )


def _summary_path(path: Path) -> Path:
    return path.with_suffix(".json")


def _kind_of(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in PARQUET_SUFFIXES:
        return "parquet"
    if suffix in CSV_SUFFIXES:
        return "csv"
    raise FormatError(f"{path}: results are written as .parquet or .csv, not {suffix or 'no'!r}"
                      " suffix")


# No dictionary pages: a table of floats has few repeated values, and each row group's
# dictionary then only adds to the file (a 1-hour results file: 75 MB with, 58 MB without).
_USE_DICTIONARY = False


def _arrow_table(frame: pd.DataFrame, *, units: dict[str, str], what: str) -> Any:
    """The frame as an Arrow table with the columns' units and the layout header."""
    import pyarrow as pa

    table = pa.Table.from_pandas(frame, preserve_index=False)
    fields = [f.with_metadata({"unit": units[f.name]}) for f in table.schema]
    meta = dict(table.schema.metadata or {})
    meta[SCHEMA_KEY.encode()] = json.dumps({"version": RESULTS_VERSION, "kind": what}).encode()
    return table.cast(pa.schema(fields, metadata=meta))


def _write_table(frame: pd.DataFrame, path: Path, *, kind: str, units: dict[str, str],
                 what: str) -> None:
    if kind == "parquet":
        import pyarrow.parquet as pq

        pq.write_table(_arrow_table(frame, units=units, what=what), path,
                       use_dictionary=_USE_DICTIONARY)
        return
    header = {"version": RESULTS_VERSION, "kind": what, "units": units}
    with open(path, "w", encoding="utf-8", newline="") as handle:
        handle.write(f"{CSV_TAG} {json.dumps(header)}\n")
        _csv_frame(frame).to_csv(handle, index=False, float_format="%.9g",
                                 lineterminator="\n")


def _csv_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """A copy with the times as ISO 8601 UTC text."""
    out = frame.copy()
    if "time" in out.columns:
        stamps = pd.DatetimeIndex(out["time"])
        stamps = stamps.tz_localize("UTC") if stamps.tz is None else stamps.tz_convert("UTC")
        out["time"] = stamps.strftime("%Y-%m-%dT%H:%M:%S.%fZ")
    return out


def write_results_chunked(frames: Iterable[pd.DataFrame], summary: Mapping[str, Any],
                          path: str | Path, *,
                          units: Mapping[str, str] | None = None) -> list[Path]:
    """:func:`write_results` for a table given as consecutive row blocks.

    A Parquet file gets one row group per block, so the whole table is never in memory
    (a 10-hour log's results are about 1 GB as one frame); a CSV is written block by
    block. Every block is checked (:func:`check_physical`) before it is written, and
    nothing is left on disk if any block fails. Reading the file back gives the same table
    as :func:`write_results` of the blocks concatenated.

    Raises
    ------
    EstimationError, FormatError, FileNotFoundError
        As :func:`write_results`; ``FormatError`` also for no blocks at all.
    """
    path = Path(path)
    kind = _kind_of(path)
    text = json.dumps(jsonable(dict(summary)), indent=2, allow_nan=False) + "\n"
    summary_path = _summary_path(path)
    with atomic_path(path) as tmp_table, atomic_path(summary_path) as tmp_summary:
        writer = None  # the Parquet writer, opened with the first block's schema
        column_units: dict[str, str] = {}
        blocks = 0
        try:
            for frame in frames:
                check_physical(frame, source=str(path))
                if blocks == 0:
                    column_units = units_for(list(frame.columns), units)
                if kind == "parquet":
                    import pyarrow.parquet as pq

                    table = _arrow_table(frame, units=column_units, what="results")
                    if writer is None:
                        writer = pq.ParquetWriter(tmp_table, table.schema,
                                                  use_dictionary=_USE_DICTIONARY)
                    writer.write_table(table.cast(writer.schema))
                elif blocks == 0:
                    _write_table(frame, tmp_table, kind=kind, units=column_units,
                                 what="results")
                else:
                    _append_csv(frame, tmp_table)
                blocks += 1
        finally:
            if writer is not None:
                writer.close()
        if blocks == 0:
            raise FormatError(f"{path}: no rows to write")
        tmp_summary.write_text(text, encoding="utf-8")
    return [path, summary_path]


def _append_csv(frame: pd.DataFrame, path: Path) -> None:
    with open(path, "a", encoding="utf-8", newline="") as handle:
        _csv_frame(frame).to_csv(handle, index=False, header=False, float_format="%.9g",
                                 lineterminator="\n")


def _read_table(path: Path) -> tuple[pd.DataFrame, dict[str, str], dict[str, Any]]:
    """Frame, units stated by the file (may be empty: older files) and its layout header."""
    if not path.exists():
        raise FileNotFoundError(2, "No such file or directory", str(path))
    with open(path, "rb") as handle:
        magic = handle.read(4)
    try:
        if magic == PARQUET_MAGIC or path.suffix.lower() in PARQUET_SUFFIXES:
            import pyarrow.parquet as pq

            table = pq.read_table(path)
            units = {f.name: f.metadata[b"unit"].decode() for f in table.schema
                     if f.metadata and b"unit" in f.metadata}
            raw = (table.schema.metadata or {}).get(SCHEMA_KEY.encode())
            header = json.loads(raw) if raw else {}
            return table.to_pandas(), units, header
        if path.suffix.lower() not in CSV_SUFFIXES:
            raise FormatError(f"{path}: not a Parquet or CSV table")
        text = path.read_text(encoding="utf-8")
        header: dict[str, Any] = {}
        if text.startswith(CSV_TAG):
            first, _, text = text.partition("\n")
            header = json.loads(first[len(CSV_TAG):])
            if not isinstance(header, dict) or not isinstance(header.get("units", {}), dict):
                raise FormatError(f"{path}: line 1: malformed {CSV_TAG!r} header")
        frame = pd.read_csv(io.StringIO(text))
        return frame, dict(header.get("units", {})), header
    except FormatError:
        raise
    except (OSError, ValueError, KeyError, UnicodeDecodeError) as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise FormatError(f"{path}: cannot read the table ({reason})") from None


def _times(frame: pd.DataFrame, path: Path) -> pd.DataFrame:
    if "time" not in frame.columns and isinstance(frame.index, pd.DatetimeIndex):
        frame = frame.rename_axis("time").reset_index()
    if "time" in frame.columns:
        try:
            if pd.api.types.is_datetime64_any_dtype(frame["time"]):
                frame["time"] = pd.to_datetime(frame["time"], utc=True)
            else:
                frame["time"] = pd.to_datetime(frame["time"], utc=True, format="ISO8601")
        except (ValueError, TypeError):
            raise FormatError(f"{path}: column 'time' is not ISO 8601 UTC") from None
    return frame


def _check_units(frame: pd.DataFrame, stated: dict[str, str], expected: Mapping[str, str],
                 path: Path) -> pd.DataFrame:
    for column, unit in stated.items():
        want = expected.get(column)
        if want is None and column.endswith("_std"):
            want = expected.get(column.removesuffix("_std"))
        if want is None or want == unit or column not in frame.columns:
            continue
        factor = _CONVERSIONS.get((unit, want))
        if factor is None:
            raise FormatError(f"{path}: column {column!r} is in {unit!r}, expected {want!r}")
        warnings.warn(f"{path}: column {column!r} stored in {unit}; converted to {want}",
                      UnitWarning, stacklevel=3)
        frame[column] = frame[column] * factor
    return frame


def _read_summary(path: Path) -> dict[str, Any]:
    summary_path = _summary_path(path)
    if not summary_path.exists():
        return {}
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        reason = str(exc).splitlines()[0]
        raise FormatError(f"{summary_path}: the results summary is not valid JSON ({reason})"
                          ) from None
    if not isinstance(summary, dict):
        raise FormatError(f"{summary_path}: the results summary must be a JSON object")
    return summary


# ------------------------------------------------------------------------------ results


def write_results(frame: pd.DataFrame, summary: Mapping[str, Any], path: str | Path, *,
                  units: Mapping[str, str] | None = None) -> list[Path]:
    """Write a results table and its JSON summary (``<path without suffix>.json``).

    Parameters
    ----------
    frame : DataFrame
        The table: a UTC ``time`` column and any other columns (directions in degrees).
    summary : mapping
        Facts of the run (JSON-serialisable after :func:`jsonable`).
    path : str or Path
        ``.parquet``/``.pq`` or ``.csv``.
    units : mapping, optional
        Units of columns :data:`RESULT_UNITS` does not know (or overrides).

    Returns
    -------
    list of Path
        The table and the summary.

    Raises
    ------
    EstimationError
        If the table holds impossible numbers (:func:`check_physical`); nothing is written.
    FormatError
        If the suffix is not .parquet/.csv or a column has no unit.
    FileNotFoundError
        If the output folder does not exist.
    """
    path = Path(path)
    kind = _kind_of(path)
    check_physical(frame, source=str(path))
    column_units = units_for(list(frame.columns), units)
    text = json.dumps(jsonable(dict(summary)), indent=2, allow_nan=False) + "\n"
    summary_path = _summary_path(path)
    with atomic_path(path) as tmp_table, atomic_path(summary_path) as tmp_summary:
        _write_table(frame, tmp_table, kind=kind, units=column_units, what="results")
        tmp_summary.write_text(text, encoding="utf-8")
    return [path, summary_path]


def read_results(path: str | Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """Read a results table (Parquet or CSV) and its JSON summary if present.

    Units stated by the file are checked against :data:`RESULT_UNITS`; a direction stored in
    radians is converted to degrees with a :class:`~kitewind.exceptions.UnitWarning`. Files
    without unit metadata (written before it existed) are read as documented (degrees).

    Returns
    -------
    (DataFrame, dict)
        The table with ``time`` as tz-aware UTC, and the summary (``{}`` without one).

    Raises
    ------
    FormatError
        If the file is not a results table (no ``time``/``wind_speed``/``wind_direction``),
        cannot be read, states an impossible unit, or its summary is not a JSON object.
    FileNotFoundError
        If the table does not exist.
    """
    path = Path(path)
    frame, stated, header = _read_table(path)
    if header.get("kind") not in (None, "results"):
        raise FormatError(f"{path}: a {header['kind']} table, not an estimate's results")
    frame = _times(frame, path)
    for column in REQUIRED_COLUMNS:
        if column not in frame.columns:
            raise FormatError(f"{path}: not a kitewind results table (no {column!r} column)")
    frame = _check_units(frame, stated, RESULT_UNITS, path)
    return frame, _read_summary(path)


def read_units(path: str | Path) -> dict[str, str]:
    """The units a results or truth file states for its columns (``{}`` for older files)."""
    return _read_table(Path(path))[1]


# ------------------------------------------------------------------------------ truth


def write_truth(truth: pd.DataFrame, path: str | Path, *,
                units: Mapping[str, str] | None = None) -> Path:
    """Write the simulator's truth table with directions in degrees and unit metadata.

    Parameters
    ----------
    truth : DataFrame
        Indexed by UTC time (or with a ``time`` column); :data:`TRUTH_ANGLES` in radians, as
        the simulator makes it; text columns (``phase``) are written as text.
    path : str or Path
        ``.parquet`` or ``.csv``.

    Returns
    -------
    Path

    Raises
    ------
    FormatError
        If the suffix is not .parquet/.csv or a column has no unit.
    """
    path = Path(path)
    kind = _kind_of(path)
    frame = truth.reset_index() if "time" not in truth.columns else truth.copy()
    if "time" not in frame.columns:
        raise FormatError("truth table has no time index or 'time' column")
    for column in TRUTH_ANGLES:
        if column in frame.columns:
            frame[column] = np.mod(np.degrees(frame[column].to_numpy(float)), 360.0)
    for column in frame.columns:
        if frame[column].dtype == object or str(frame[column].dtype).startswith(("str", "string")):
            frame[column] = frame[column].astype(str)
    defaults = {**TRUTH_UNITS, **{c: "-" for c in frame.columns if c == "phase"}}
    column_units = units_for(list(frame.columns), units, default=defaults)
    with atomic_path(path) as tmp:
        _write_table(frame, tmp, kind=kind, units=column_units, what="truth")
    return path


def read_truth(path: str | Path) -> pd.DataFrame:
    """Read a truth table: ``time`` UTC, directions in RADIANS (as the simulator holds them).

    A file with unit metadata is converted by it; a file without (written before the metadata
    existed) stored radians, unless a direction exceeds 2 pi (a foreign table in degrees).

    Raises
    ------
    FormatError
        If the file cannot be read or has no ``time`` column.
    FileNotFoundError
        If it does not exist.
    """
    path = Path(path)
    frame, stated, header = _read_table(path)
    if header.get("kind") not in (None, "truth"):
        raise FormatError(f"{path}: a {header['kind']} table, not a truth table")
    frame = _times(frame, path)
    if "time" not in frame.columns:
        raise FormatError(f"{path}: not a truth table (no 'time' column)")
    for column in TRUTH_ANGLES:
        if column not in frame.columns:
            continue
        values = pd.to_numeric(frame[column], errors="coerce").to_numpy(float)
        unit = stated.get(column)
        if unit is None:  # legacy: radians, unless clearly degrees
            finite = values[np.isfinite(values)]
            unit = "deg" if len(finite) and np.max(np.abs(finite)) > 2 * math.pi + 1e-9 else "rad"
        if unit == "deg":
            values = np.radians(values)
        elif unit != "rad":
            raise FormatError(f"{path}: column {column!r} is in {unit!r}, expected deg or rad")
        frame[column] = values
    return frame
