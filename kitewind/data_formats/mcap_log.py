"""kitewind MCAP format, version 1: reader and writer.

One topic per stream, ``/kitewind/<stream>``, JSON messages described by JSON schemas
(``jsonschema`` encoding, so Foxglove decodes and plots them). To keep reading fast, a
message carries a *block* of samples (by default all samples of one stream within one
second) as parallel arrays: ``{"time": [ns, ...], "tether_length": [m, ...], ...}``. The
message's ``log_time`` and ``publish_time`` are the first sample's time. Missing values
(NaN) are JSON ``null``; infinities are the JSON number ``1e999``. A writer option
``block_seconds=None`` writes one message per sample with scalar fields instead; the reader
takes both.

Metadata records: ``kitewind.format`` (``version``, the stream layout, the log's free-form
metadata), ``kitewind.site`` and ``kitewind.system`` (one key per field, values JSON-encoded).
They are written before the first chunk, so a truncated file keeps them.

See ``docs/log-format.md`` for the full description.
"""

from __future__ import annotations

import io
import json
import math
import os
import struct
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
import pandas as pd

from ..exceptions import FormatError, KitewindError, KitewindWarning
from ..nomenclature import STREAMS
from ._streams import check_streams, coerce, dtype_name, make_frame, time_ns
from .flightlog import FlightLog, Site
from .systems import System

#: First bytes of every MCAP file.
MAGIC: bytes = b"\x89MCAP0\r\n"
#: Version of the kitewind MCAP layout written by :func:`write_mcap`.
FORMAT_VERSION: str = "1"
#: Topic prefix of kitewind streams.
TOPIC_PREFIX: str = "/kitewind/"
#: Default length of the block of samples carried by one message. [s]
BLOCK_SECONDS: float = 5.0
#: Uncompressed chunk size of the writer. [bytes]
CHUNK_SIZE: int = 1024 * 1024

try:  # exact and about 4x faster than the standard library at parsing floats
    import orjson as _orjson
except ImportError:  # pragma: no cover - optional speed-up
    _orjson = None

_fast_loads = _orjson.loads if _orjson is not None else json.loads

_UNITS = {v.name: (v.unit, v.description) for vs in STREAMS.values() for v in vs}
_JSON_TYPES = {"float64": ["number", "null"], "int64": "integer", "str": ["string", "null"]}


# --------------------------------------------------------------------------- writer


def _schema(stream: str, columns: dict[str, str], *, blocked: bool) -> bytes:
    def wrap(item: dict[str, Any]) -> dict[str, Any]:
        return {"type": "array", "items": item} if blocked else item

    props: dict[str, Any] = {
        "time": wrap({"type": "integer"})
        | {"description": "Sample time, nanoseconds since 1970-01-01 UTC [ns]"}
    }
    for name, dtype in columns.items():
        unit, text = _UNITS.get(name, ("", name))
        props[name] = wrap({"type": _JSON_TYPES[dtype]}) | {
            "description": f"{text} [{unit}]" if unit else text,
            "x-kitewind-dtype": dtype,
            "x-kitewind-unit": unit,
        }
    schema = {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": f"kitewind.{stream}",
        "description": f"kitewind stream {stream!r}, format version {FORMAT_VERSION}"
        + (" (blocks of samples as arrays)" if blocked else " (one sample per message)"),
        "type": "object",
        "properties": props,
        "required": ["time", *columns],
    }
    return json.dumps(schema).encode()


def _json_array(values: np.ndarray, dtype: str) -> str:
    if dtype == "float64":
        values = np.ascontiguousarray(values, dtype=np.float64)
        infinite = np.isinf(values).any()
        if _orjson is not None and not infinite:  # NaN -> null, shortest round-trip digits
            return _orjson.dumps(values, option=_orjson.OPT_SERIALIZE_NUMPY).decode()
        items = [None if x != x else x for x in values.tolist()]
        text = json.dumps(items, separators=(",", ":"))
        return text.replace("Infinity", "1e999")  # valid JSON number, reads back as inf
    if dtype == "int64":
        if _orjson is not None:
            return _orjson.dumps(np.ascontiguousarray(values, dtype=np.int64),
                                 option=_orjson.OPT_SERIALIZE_NUMPY).decode()
        return json.dumps(values.tolist(), separators=(",", ":"))
    return json.dumps([None if (isinstance(x, float) and x != x) or x is None else str(x)
                       for x in values.tolist()], separators=(",", ":"))


def _json_scalar(value: Any, dtype: str) -> str:
    if dtype == "float64":
        v = float(value)
        if v != v:
            return "null"
        if math.isinf(v):
            return "1e999" if v > 0 else "-1e999"
        return repr(v)
    if dtype == "int64":
        return str(int(value))
    if value is None or (isinstance(value, float) and value != value):
        return "null"
    return json.dumps(str(value))


def write_mcap(
    log: FlightLog,
    path: str | Path | BinaryIO,
    *,
    block_seconds: float | None = BLOCK_SECONDS,
    compression: str = "zstd",
) -> Path | None:
    """Write a flight log as a kitewind MCAP (format version 1).

    Parameters
    ----------
    log : FlightLog
        The log to write.
    path : str, Path or binary file object
        Output file (overwritten) or an open binary stream.
    block_seconds : float or None, optional
        Length of the block of samples per message. [s] ``None`` writes one message per
        sample with scalar fields (bigger and slower to read, simplest to plot).
    compression : {"zstd", "lz4", "none"}, optional
        Chunk compression.

    Returns
    -------
    Path or None
        The written file (``None`` when writing to a stream).

    Raises
    ------
    ConfigurationError
        On an invalid ``block_seconds`` or ``compression``.
    """
    from mcap.writer import CompressionType

    from ..exceptions import ConfigurationError

    if block_seconds is not None and not (block_seconds > 0 and math.isfinite(block_seconds)):
        raise ConfigurationError(f"block_seconds must be positive or None, got {block_seconds!r}")
    try:
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                "none": CompressionType.NONE}[compression]
    except KeyError:
        raise ConfigurationError(
            f"compression must be zstd, lz4 or none, got {compression!r}"
        ) from None
    layout = {s: {c: dtype_name(f[c]) for c in f.columns} for s, f in log.streams.items()}
    blocked = block_seconds is not None

    # Blocks of every stream, ordered by their first sample's time (Foxglove likes order).
    starts = [f.index[0] for f in log.streams.values() if len(f)]
    t_origin = int(min(starts).value) if starts else 0
    if t_origin < 0:
        raise FormatError("MCAP log times are unsigned: samples before 1970 cannot be written")
    jobs: list[tuple[int, int, str, int, int]] = []  # (log_time, order, stream, i0, i1)
    times: dict[str, np.ndarray] = {}
    for order, (stream, frame) in enumerate(log.streams.items()):
        t = time_ns(frame.index)
        times[stream] = t
        if not len(t):
            continue
        if blocked:
            block = np.floor((t - t_origin) / (block_seconds * 1e9)).astype(np.int64)
            edges = np.r_[0, np.flatnonzero(np.diff(block)) + 1, len(t)]
        else:
            edges = np.arange(len(t) + 1)
        jobs.extend((int(t[a]), order, stream, int(a), int(b))
                    for a, b in zip(edges[:-1], edges[1:], strict=True))
    jobs.sort()

    if hasattr(path, "write"):
        _write(path, log, layout, jobs, times, channels_comp=comp, blocked=blocked,
               block_seconds=block_seconds)
        return None
    path = Path(path)
    with open(path, "wb") as fh:
        _write(fh, log, layout, jobs, times, channels_comp=comp, blocked=blocked,
               block_seconds=block_seconds)
    return path


def _write(fh: BinaryIO, log: FlightLog, layout: dict[str, dict[str, str]], jobs: list,
           times: dict[str, np.ndarray], *, channels_comp: Any, blocked: bool,
           block_seconds: float | None) -> None:
    from mcap.writer import Writer

    writer = Writer(fh, chunk_size=CHUNK_SIZE, compression=channels_comp)
    writer.start(profile="", library=f"kitewind mcap v{FORMAT_VERSION}")
    writer.add_metadata(
        "kitewind.format",
        {
            "version": FORMAT_VERSION,
            "streams": json.dumps(layout),
            "block_seconds": json.dumps(block_seconds),
            "metadata": json.dumps(log.metadata, default=str),
        },
    )
    writer.add_metadata(
        "kitewind.site", {k: json.dumps(v) for k, v in log.site.to_dict().items()}
    )
    writer.add_metadata(
        "kitewind.system", {k: json.dumps(v) for k, v in log.system.to_dict().items()}
    )
    channels = {}
    for stream, columns in layout.items():
        schema_id = writer.register_schema(
            name=f"kitewind.{stream}", encoding="jsonschema",
            data=_schema(stream, columns, blocked=blocked),
        )
        channels[stream] = writer.register_channel(
            topic=TOPIC_PREFIX + stream, message_encoding="json", schema_id=schema_id,
            metadata={"kitewind.format_version": FORMAT_VERSION},
        )
    arrays = {s: {c: f[c].to_numpy() for c in f.columns} for s, f in log.streams.items()}
    for seq, (log_time, _, stream, a, b) in enumerate(jobs):
        cols = layout[stream]
        if blocked:
            parts = [f'"time":{_json_array(times[stream][a:b], "int64")}']
            parts += [f"{json.dumps(c)}:{_json_array(arrays[stream][c][a:b], d)}"
                      for c, d in cols.items()]
        else:
            parts = [f'"time":{int(times[stream][a])}']
            parts += [f"{json.dumps(c)}:{_json_scalar(arrays[stream][c][a], d)}"
                      for c, d in cols.items()]
        data = ("{" + ",".join(parts) + "}").encode()
        writer.add_message(channels[stream], log_time=log_time, data=data,
                           publish_time=log_time, sequence=seq & 0xFFFFFFFF)
    writer.finish()


# --------------------------------------------------------------------------- reader


class _Column:
    """A growing column stored in large fixed-size blocks.

    Appending thousands of small per-message arrays and concatenating them at the end
    fragments the heap (the freed small arrays stay resident); large blocks are allocated
    with ``mmap`` by the C library and returned to the system when freed.
    """

    BLOCK: int = 1 << 20  # elements per block

    def __init__(self, dtype: Any) -> None:
        self.dtype = np.dtype(dtype)
        self.blocks: list[np.ndarray] = []
        self.objects: list[np.ndarray] = []  # text columns: plain list of arrays
        self.fill = 0  # elements used in the last block
        self.size = 0

    def append(self, values: np.ndarray) -> None:
        if self.dtype == object:
            self.objects.append(values)
            self.size += len(values)
            return
        pos = 0
        while pos < len(values):
            if not self.blocks or self.fill == self.BLOCK:
                self.blocks.append(np.empty(self.BLOCK, dtype=self.dtype))
                self.fill = 0
            take = min(self.BLOCK - self.fill, len(values) - pos)
            self.blocks[-1][self.fill:self.fill + take] = values[pos:pos + take]
            self.fill += take
            pos += take
        self.size += len(values)

    def finish(self) -> np.ndarray:
        if self.dtype == object:
            out = np.concatenate(self.objects) if self.objects else np.empty(0, dtype=object)
            self.objects = []
            return out
        out = np.empty(self.size, dtype=self.dtype)
        pos = 0
        while self.blocks:
            block = self.blocks.pop(0)
            take = min(len(block), self.size - pos)
            out[pos:pos + take] = block[:take]
            pos += take
        return out


_NUMPY_DTYPES = {"float64": np.float64, "int64": np.int64, "str": object}


class _Collector:
    """Decodes messages per stream into column arrays."""

    def __init__(self) -> None:
        self.layout: dict[str, dict[str, str]] = {}
        self.parts: dict[str, dict[str, _Column]] = {}
        self.messages = 0
        self.last_time: int | None = None

    def add(self, stream: str, payload: bytes, *, log_time: int, where: str) -> None:
        if stream not in self.layout:
            raise FormatError(f"{where}: stream {stream!r} is not in the file's stream layout")
        if stream not in self.parts:
            cols = {"time": "int64", **self.layout[stream]}
            self.parts[stream] = {c: _Column(_NUMPY_DTYPES.get(d, object))
                                  for c, d in cols.items()}
        self._add(stream, payload, where=where)
        self.messages += 1
        self.last_time = log_time if self.last_time is None else max(self.last_time, log_time)

    def _add(self, stream: str, payload: bytes, *, where: str) -> None:
        try:
            msg = _fast_loads(payload)
        except ValueError:  # orjson is strict (1e999 infinities): the standard parser decides
            try:
                msg = json.loads(payload)
            except (ValueError, RecursionError) as exc:
                raise FormatError(f"{where}: message is not JSON: {exc}") from None
        if not isinstance(msg, dict) or "time" not in msg:
            raise FormatError(f"{where}: message must be a JSON object with a 'time' field")
        layout = self.layout[stream]
        parts = self.parts[stream]
        t = msg["time"]
        scalar = not isinstance(t, list)
        t_list = [t] if scalar else t
        try:
            t_arr = np.asarray(t_list) if t_list else np.empty(0, np.int64)
        except (ValueError, TypeError, OverflowError):
            t_arr = np.empty((0, 0))
        if t_arr.ndim != 1 or t_arr.dtype.kind not in "iu":
            raise FormatError(f"{where}: 'time' must be an array of integer nanoseconds")
        try:
            t_arr = t_arr.astype(np.int64, casting="safe")
        except TypeError:
            raise FormatError(f"{where}: 'time' does not fit int64 nanoseconds") from None
        n = len(t_arr)
        new = {"time": t_arr}
        for column, dtype in layout.items():
            if column not in msg:
                raise FormatError(f"{where}: field {column!r} is missing")
            raw = msg[column]
            values = [raw] if scalar else raw
            if not isinstance(values, list) or len(values) != n:
                raise FormatError(f"{where}: field {column!r} must have {n} value(s) like 'time'")
            if dtype == "float64":
                try:
                    arr = np.array(values, dtype=np.float64)
                except (TypeError, ValueError):
                    arr = coerce([math.nan if v is None else v for v in values], dtype,
                                 where=f"{where}: field {column!r}")
                if arr.ndim != 1:
                    raise FormatError(f"{where}: field {column!r} must be a flat array")
            else:
                if dtype == "str" and any(not (v is None or isinstance(v, str)) for v in values):
                    raise FormatError(f"{where}: field {column!r} must hold strings or null")
                arr = coerce(values, dtype, where=f"{where}: field {column!r}")
            new[column] = arr
        for column, arr in new.items():
            parts[column].append(arr)

    def frames(self, layout: dict[str, dict[str, str]]) -> dict[str, pd.DataFrame]:
        out = {}
        for stream in {**layout, **self.layout}:
            cols = layout.get(stream, self.layout.get(stream, {}))
            parts = self.parts.get(stream)
            if parts is None:
                empty = {c: coerce([], d, where=stream) for c, d in cols.items()}
                out[stream] = make_frame(np.empty(0, np.int64), empty)
                continue
            t = parts.pop("time").finish()
            columns = {}
            for c in cols:
                column = parts.pop(c, None)
                columns[c] = column.finish() if column is not None else coerce([], cols[c],
                                                                               where=c)
                if len(columns[c]) != len(t):
                    raise FormatError(f"{stream}: column {c!r} and 'time' differ in length")
            out[stream] = make_frame(t, columns)
        return out


def _records(fh: BinaryIO, *, size: int) -> Iterator[tuple[int, int, Any]]:
    """Yield ``(offset, end, record)`` of the top-level records; raise on corruption."""
    from mcap.stream_reader import StreamReader

    fh.seek(0)
    reader = StreamReader(fh, emit_chunks=True, validate_crcs=False,  # chunk CRCs: ours
                          record_size_limit=size)
    offset = fh.tell()
    for record in reader.records:
        yield offset, fh.tell(), record
        offset = fh.tell()


_MESSAGE_HEADER = struct.Struct("<HIQQ")  # channel id, sequence, log time, publish time
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE = 0x03, 0x04, 0x05


class _RawMessage:
    """A message record from a chunk, without copying more than its payload."""

    __slots__ = ("channel_id", "log_time", "data")

    def __init__(self, channel_id: int, log_time: int, data: bytes) -> None:
        self.channel_id, self.log_time, self.data = channel_id, log_time, data


def _chunk_records(chunk: Any) -> list:
    """Decompress a chunk, check its CRC and split it into records (fast path for messages)."""
    import zlib

    from mcap.data_stream import ReadDataStream
    from mcap.records import Channel, Schema

    if chunk.compression == "zstd":
        import zstandard

        buf = zstandard.ZstdDecompressor().decompress(chunk.data,
                                                       max_output_size=chunk.uncompressed_size)
    elif chunk.compression == "lz4":
        import lz4.frame

        buf = lz4.frame.decompress(chunk.data)
    elif chunk.compression == "":
        buf = bytes(chunk.data)
    else:
        raise FormatError(f"unsupported chunk compression {chunk.compression!r}")
    if len(buf) != chunk.uncompressed_size:
        raise FormatError("chunk size does not match its header")
    if chunk.uncompressed_crc != 0 and zlib.crc32(buf) != chunk.uncompressed_crc:
        raise FormatError("chunk CRC mismatch")
    records: list = []
    pos, n = 0, len(buf)
    unpack_len = struct.Struct("<BQ").unpack_from
    unpack_msg = _MESSAGE_HEADER.unpack_from
    while pos < n:
        opcode, length = unpack_len(buf, pos)
        body, end = pos + 9, pos + 9 + length
        if end > n:
            raise FormatError("record runs past the end of its chunk")
        if opcode == _OP_MESSAGE:
            if length < _MESSAGE_HEADER.size:
                raise FormatError("message record too short")
            channel_id, _, log_time, _ = unpack_msg(buf, body)
            records.append(_RawMessage(channel_id, log_time, buf[body + _MESSAGE_HEADER.size:end]))
        elif opcode in (_OP_SCHEMA, _OP_CHANNEL):
            stream = ReadDataStream(io.BytesIO(buf[body:end]))
            records.append((Schema if opcode == _OP_SCHEMA else Channel).read(stream))
        pos = end
    return records


def _lost_chunk_span(fh: BinaryIO, offset: int) -> tuple[int, int] | None:
    """Message time span in the header of a cut-off chunk record at ``offset``, if readable."""
    try:
        fh.seek(offset)
        head = fh.read(25)
        if len(head) < 25 or head[0] != 0x06:  # Chunk
            return None
        start, end = struct.unpack_from("<QQ", head, 9)
        return start, end
    except (OSError, ValueError, struct.error):
        return None


def _layout(fmt: dict[str, str], *, source: str) -> dict[str, dict[str, str]]:
    """Stream layout ``{stream: {column: dtype}}`` from the ``kitewind.format`` record."""
    version = fmt.get("version")
    if version != FORMAT_VERSION:
        raise FormatError(
            f"{source}: kitewind MCAP version {version!r} not supported (reads {FORMAT_VERSION})"
        )
    try:
        layout = json.loads(fmt.get("streams", "{}"))
    except (ValueError, RecursionError):
        layout = None
    if not isinstance(layout, dict) or not all(
        isinstance(v, dict) and all(isinstance(d, str) and d in _JSON_TYPES for d in v.values())
        for v in layout.values()
    ):
        raise FormatError(f"{source}: kitewind.format 'streams' is malformed")
    return layout


def read_mcap(path: str | Path | BinaryIO) -> FlightLog:
    """Read a kitewind MCAP file (format version 1).

    A file cut off in the middle (for example a logger that lost power) is read up to the
    last intact chunk; a :class:`~kitewind.exceptions.KitewindWarning` says how many bytes
    and which time span were lost, and ``log.metadata["truncated"]`` records it.

    Parameters
    ----------
    path : str, Path or binary file object
        The ``.mcap`` file.

    Returns
    -------
    FlightLog
        Streams with their own samples, site, system and the writer's metadata.

    Raises
    ------
    FormatError
        If the file is empty, not MCAP, not a kitewind MCAP, or corrupt before any stream
        data could be read.
    """
    if hasattr(path, "read"):
        return _parse_mcap(io.BytesIO(path.read()), source=getattr(path, "name", "<stream>"))
    path = Path(path)
    with open(path, "rb") as fh:  # read sequentially: never the whole file in memory
        return _parse_mcap(fh, source=str(path))


def _parse_mcap(data: bytes | BinaryIO, *, source: str) -> FlightLog:
    from mcap.records import Channel, Chunk, DataEnd, Message, Metadata, Schema

    fh = io.BytesIO(data) if isinstance(data, bytes | bytearray) else data
    fh.seek(0, os.SEEK_END)
    size = fh.tell()
    fh.seek(0)
    if not size:
        raise FormatError(f"{source}: file is empty (0 bytes)")
    if fh.read(len(MAGIC)) != MAGIC:
        raise FormatError(f"{source}: not an MCAP file (missing magic bytes {MAGIC!r})")
    meta: dict[str, dict[str, str]] = {}
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    collector = _Collector()
    good_end = len(MAGIC)
    failure: str | None = None
    saw_data_end = False

    def handle(record: Any, where: str) -> None:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel):
            channels[record.id] = record
        elif isinstance(record, _RawMessage | Message):
            channel = channels.get(record.channel_id)
            if channel is None:
                raise FormatError(f"{where}: message on unknown channel {record.channel_id}")
            if not channel.topic.startswith(TOPIC_PREFIX):
                return
            stream = channel.topic[len(TOPIC_PREFIX):]
            collector.add(stream, record.data, log_time=record.log_time,
                          where=f"{where}, topic {channel.topic}")

    try:
        for offset, end, record in _records(fh, size=size):
            where = f"{source}: record at byte {offset}"
            if isinstance(record, Chunk):
                for inner in _chunk_records(record):
                    handle(inner, where)
            elif isinstance(record, Metadata):
                meta[record.name] = dict(record.metadata)
                if record.name == "kitewind.format":
                    collector.layout = _layout(meta[record.name], source=source)
            elif isinstance(record, DataEnd):
                saw_data_end = True
            else:
                handle(record, where)
            good_end = end
            if saw_data_end:
                break  # the summary section repeats what we have
    except KitewindError as exc:
        failure = str(exc)
    except Exception as exc:  # noqa: BLE001 - any corruption of the byte stream
        failure = f"{type(exc).__name__}: {exc}"

    fmt = meta.get("kitewind.format")
    if fmt is None:
        if failure and not collector.messages:
            raise FormatError(f"{source}: corrupt or truncated MCAP before any data ({failure})")
        raise FormatError(
            f"{source}: an MCAP file but not a kitewind log (no 'kitewind.format' metadata)"
        )
    try:
        layout = _layout(fmt, source=source)
        log_meta = json.loads(fmt.get("metadata", "{}"))
        if not isinstance(log_meta, dict):
            raise FormatError(f"{source}: kitewind.format 'metadata' must be an object")
        site = Site.from_dict({k: json.loads(v) for k, v in meta.get("kitewind.site", {}).items()})
        system_raw = {k: json.loads(v) for k, v in meta.get("kitewind.system", {}).items()}
        system = (System.from_dict(system_raw, source=source, embedded=True)
                  if system_raw else System())
        streams = collector.frames(layout)
    except KitewindError:
        raise
    except (ValueError, TypeError, KeyError, AttributeError, RecursionError) as exc:
        raise FormatError(f"{source}: malformed kitewind metadata: {exc}") from None

    metadata = dict(log_meta)
    if failure is not None:
        lost = size - good_end
        span = _lost_chunk_span(fh, good_end)
        last = (pd.Timestamp(collector.last_time, unit="ns", tz="UTC").isoformat()
                if collector.last_time is not None else "the start")
        detail = ""
        # a damaged chunk header may hold any 64-bit times: only quote ones pandas can show
        if (span is not None and span[1] >= span[0] > 0
                and span[1] <= pd.Timestamp.max.value):
            detail = (f"; the damaged chunk held samples from "
                      f"{pd.Timestamp(span[0], unit='ns', tz='UTC').isoformat()} to "
                      f"{pd.Timestamp(span[1], unit='ns', tz='UTC').isoformat()} "
                      f"({(span[1] - span[0]) / 1e9:.3g} s)")
        warnings.warn(
            f"{source}: truncated or corrupt MCAP: read {collector.messages} message(s) up to "
            f"{last}; lost {lost} of {size} bytes ({100 * lost / size:.1f} %) "
            f"after byte {good_end}{detail} ({failure})",
            KitewindWarning,
            stacklevel=2,
        )
        metadata["truncated"] = {"bytes_lost": lost, "bytes_total": size,
                                 "last_sample": last, "reason": failure}
    streams = check_streams(streams, source=source)
    return FlightLog(streams=streams, site=site, system=system, format="kitewind-mcap",
                     source=source, metadata=metadata)
