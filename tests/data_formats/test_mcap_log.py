"""kitewind MCAP v1: lossless round trip, Foxglove-friendly layout, truncation, fuzzing."""

from __future__ import annotations

import io
import json
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from kw_logs import T0, assert_logs_equal, small_log
from mcap.reader import make_reader

from kitewind.data_formats import FlightLog, read_mcap, write_mcap
from kitewind.data_formats._streams import make_frame
from kitewind.data_formats.mcap_log import _parse_mcap
from kitewind.exceptions import FormatError, KitewindError, KitewindWarning


def _quiet_read(path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KitewindWarning)
        return read_mcap(path)


@pytest.mark.parametrize("block_seconds", [1.0, 0.25, None])
def test_round_trip_is_bit_exact(tmp_path, block_seconds):
    log = small_log()
    path = write_mcap(log, tmp_path / "a.mcap", block_seconds=block_seconds)
    back = _quiet_read(path)
    assert_logs_equal(log, back)
    assert back.metadata == log.metadata
    assert back.format == "kitewind-mcap" and back.source == str(path)
    assert back["winch"].empty and list(back["winch"].columns) == ["winch_torque"]


def test_layout_topics_schemas_and_times(tmp_path):
    log = small_log()
    path = write_mcap(log, tmp_path / "a.mcap")
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        topics = {c.topic: c for c in summary.channels.values()}
        assert set(topics) == {"/kitewind/tether", "/kitewind/gps", "/kitewind/truth",
                               "/kitewind/flight_phase", "/kitewind/winch"}
        for channel in topics.values():
            assert channel.message_encoding == "json"
            schema = summary.schemas[channel.schema_id]
            assert schema.encoding == "jsonschema"
            body = json.loads(schema.data)
            assert body["type"] == "object" and "time" in body["properties"]
        tether_schema = json.loads(summary.schemas[topics["/kitewind/tether"].schema_id].data)
        assert "[N]" in tether_schema["properties"]["tether_force"]["description"]
        names = {m.name for m in reader.iter_metadata()}
        assert {"kitewind.site", "kitewind.system", "kitewind.format"} <= names
        fmt = next(m for m in reader.iter_metadata() if m.name == "kitewind.format")
        assert fmt.metadata["version"] == "1"
        first = None
        for _, _channel, message in reader.iter_messages(topics=["/kitewind/tether"]):
            body = json.loads(message.data)  # standard JSON: no NaN/Infinity tokens
            assert message.log_time == message.publish_time == body["time"][0]
            assert all(x is None or isinstance(x, float) for x in body["tether_force"])
            first = first or body
        assert first["time"][0] == T0
        assert first["tether_force"][4] is None  # NaN is null
    assert b"Infinity" not in path.read_bytes()


def test_truncated_mid_chunk_reads_intact_part_and_says_what_was_lost(tmp_path):
    t = T0 + np.arange(60_000) * 10_000_000  # 10 min at 100 Hz: several chunks
    rng = np.random.default_rng(0)
    log = FlightLog(streams={"tether": make_frame(t, {"tether_force": rng.normal(size=len(t)),
                                                      "tether_length": rng.normal(size=len(t))})})
    path = write_mcap(log, tmp_path / "full.mcap")
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    with pytest.warns(KitewindWarning, match=r"truncated .* lost \d+ of \d+ bytes") as record:
        back = read_mcap(cut)
    message = str(record[0].message)
    assert "%" in message and "damaged chunk held samples from" in message
    got = back["tether"]
    assert 0 < len(got) < len(t)
    # what was read is exactly the beginning of the original
    assert (got.index.asi8 == log["tether"].index.asi8[: len(got)]).all()
    assert np.array_equal(got["tether_force"].to_numpy(),
                          log["tether"]["tether_force"].to_numpy()[: len(got)])
    assert back.metadata["truncated"]["bytes_lost"] > 0


def test_empty_file_is_a_format_error(tmp_path):
    path = tmp_path / "empty.mcap"
    path.write_bytes(b"")
    with pytest.raises(FormatError, match="empty"):
        read_mcap(path)


def test_foreign_mcap_is_a_format_error(tmp_path):
    from mcap.writer import Writer

    buf = io.BytesIO()
    writer = Writer(buf)
    writer.start()
    schema = writer.register_schema("x", "jsonschema", b"{}")
    channel = writer.register_channel("/other", "json", schema)
    writer.add_message(channel, log_time=1, publish_time=1, data=b"{}")
    writer.finish()
    path = tmp_path / "other.mcap"
    path.write_bytes(buf.getvalue())
    with pytest.raises(FormatError, match="not a kitewind log"):
        read_mcap(path)


def test_not_mcap_is_a_format_error(tmp_path):
    path = tmp_path / "x.mcap"
    path.write_text("time,tether_force\n")
    with pytest.raises(FormatError, match="magic"):
        read_mcap(path)


_VALID: list[bytes] = []


def _valid_bytes() -> bytes:
    if not _VALID:
        buf = io.BytesIO()
        write_mcap(small_log(), buf, block_seconds=0.5, compression="none")
        _VALID.append(buf.getvalue())
    return _VALID[0]


def _read_or_kitewind_error(data: bytes) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KitewindWarning)
        try:
            log = _parse_mcap(data, source="fuzz")
        except KitewindError:
            return
    assert isinstance(log, FlightLog)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.binary(max_size=400))
def test_fuzz_random_bytes(data):
    _read_or_kitewind_error(b"\x89MCAP0\r\n" + data)
    _read_or_kitewind_error(data)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_fuzz_corrupted_valid_file(data):
    raw = bytearray(_valid_bytes())
    edits = data.draw(st.lists(st.tuples(st.integers(0, len(raw) - 1), st.integers(0, 255)),
                               min_size=1, max_size=6))
    for pos, value in edits:
        raw[pos] = value
    cut = data.draw(st.integers(0, len(raw)))
    _read_or_kitewind_error(bytes(raw[:cut]))
    _read_or_kitewind_error(bytes(raw))


_json = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False)
    | st.text(max_size=5),
    lambda children: st.lists(children, max_size=4)
    | st.dictionaries(st.sampled_from(["time", "tether_force", "x"]), children, max_size=3),
    max_leaves=12,
)


@settings(max_examples=200, deadline=None)
@given(layout=st.dictionaries(st.sampled_from(["tether_force", "flight_phase", "cycle"]),
                              st.sampled_from(["float64", "int64", "str", "bogus"]), max_size=3),
       payloads=st.lists(_json, max_size=4))
def test_fuzz_message_contents(layout, payloads):
    from mcap.writer import Writer

    buf = io.BytesIO()
    writer = Writer(buf)
    writer.start()
    writer.add_metadata("kitewind.format", {"version": "1",
                                            "streams": json.dumps({"tether": layout})})
    schema = writer.register_schema("kitewind.tether", "jsonschema", b"{}")
    channel = writer.register_channel("/kitewind/tether", "json", schema)
    for i, payload in enumerate(payloads):
        writer.add_message(channel, log_time=i, publish_time=i, data=json.dumps(payload).encode())
    writer.finish()
    _read_or_kitewind_error(buf.getvalue())


@pytest.mark.parametrize("block_seconds", [5.0, None])
def test_messages_validate_against_their_json_schemas(tmp_path, block_seconds):
    jsonschema = pytest.importorskip("jsonschema")
    path = write_mcap(small_log(), tmp_path / "a.mcap", block_seconds=block_seconds)
    count = 0
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        validators = {}
        for cid, channel in summary.channels.items():
            schema = json.loads(summary.schemas[channel.schema_id].data)
            jsonschema.Draft202012Validator.check_schema(schema)
            validators[cid] = jsonschema.Draft202012Validator(schema)
        for _, channel, message in reader.iter_messages():
            validators[channel.id].validate(json.loads(message.data))
            count += 1
    assert count > 0
