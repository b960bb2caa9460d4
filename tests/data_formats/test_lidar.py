"""LidarProfile, detection and dispatch, tidy CSV, joining, describe_lidar."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from kitewind.data_formats import (
    LIDAR_FORMATS,
    concat_profiles,
    describe_lidar,
    detect_lidar_format,
    read_lidar,
    read_lidar_csv,
    write_lidar_csv,
)
from kitewind.data_formats.lidar import build_profile, parse_utc_offset
from kitewind.exceptions import FormatError, MissingColumnError, UnknownFormatError

REPO = Path(__file__).resolve().parents[2]
EDGE = REPO / "tests" / "data" / "lidar"


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("windcube_v2_1min_with_problems.sta", "windcube_sta"),
        ("zephir_start_labelled.csv", "zephir_csv"),
        ("lidar_in_log.csv", "lidar_in_log"),
        ("tidy_end_labelled.csv", "tidy_csv"),
    ],
)
def test_detection_of_edge_files(name: str, expected: str) -> None:
    assert detect_lidar_format(EDGE / name) == expected
    assert read_lidar(EDGE / name).format == expected


def test_detection_of_real_files(windcube_dir: Path) -> None:
    for path in sorted(windcube_dir.iterdir()):
        expected = "windcube_rtd" if path.suffix == ".rtd" else "windcube_sta"
        assert detect_lidar_format(path) == expected
        profile = read_lidar(path)
        info = describe_lidar(profile)
        json.dumps(info)  # serialisable for `kitewind inspect --json`
        assert info["heights"] == list(profile.heights)


def test_unknown_file_lists_formats(tmp_path: Path) -> None:
    path = tmp_path / "x.txt"
    path.write_text("just,some\n1,2\n")
    with pytest.raises(UnknownFormatError) as err:
        read_lidar(path)
    for name in LIDAR_FORMATS:
        assert name in str(err.value)
    with pytest.raises(UnknownFormatError, match="choose one of"):
        read_lidar(path, format="nope")
    with pytest.raises(FileNotFoundError):
        read_lidar(tmp_path / "missing.sta")


def test_tidy_end_labelled_time_column() -> None:
    p = read_lidar_csv(EDGE / "tidy_end_labelled.csv")
    assert p.averaging_period == pd.Timedelta("10min")
    assert p.interval_end[0] == pd.Timestamp("2024-03-01 10:10", tz="UTC")
    assert p.interval_start[0] == pd.Timestamp("2024-03-01 10:00", tz="UTC")
    assert p.variable("wind_speed")[180.0].isna().all()  # height without data
    start = read_lidar_csv(EDGE / "tidy_end_labelled.csv", labelling="start")
    assert start.interval_start[0] == pd.Timestamp("2024-03-01 10:10", tz="UTC")


def test_tidy_round_trip(tmp_path: Path) -> None:
    p = read_lidar(EDGE / "windcube_v2_1min_with_problems.sta")
    out = tmp_path / "tidy.csv"
    write_lidar_csv(p, out)
    q = read_lidar(out)
    assert q.format == "tidy_csv"
    assert q.averaging_period == p.averaging_period
    assert (q.interval_start == p.interval_start).all()
    assert (q.interval_end == p.interval_end).all()
    for variable in ("wind_speed", "wind_direction", "availability"):
        np.testing.assert_allclose(
            q.variable(variable).to_numpy(),
            p.variable(variable).to_numpy(),
            rtol=1e-5,
            equal_nan=True,
        )


def test_tidy_missing_columns(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_text("time,wind_speed\n2024-01-01T00:10:00Z,5\n")
    with pytest.raises(MissingColumnError, match="height"):
        read_lidar_csv(path)


def test_concat_profiles_sorted_union_and_period_check() -> None:
    ends = pd.date_range("2024-01-01 00:10", periods=3, freq="10min", tz="UTC")
    a = build_profile(
        {("wind_speed", 100.0): [1.0, 2, 3]}, stamps=ends, labelling="end", format="t", source="a"
    )
    b = build_profile(
        {("wind_speed", 100.0): [4.0, 5], ("wind_speed", 150.0): [6.0, 7]},
        stamps=ends[-1:].append(ends[-1:] + pd.Timedelta("10min")),
        labelling="end",
        format="t",
        source="b",
    )
    joined = concat_profiles([b, a])
    assert len(joined) == 4  # the shared interval is kept once
    assert joined.interval_start.is_monotonic_increasing
    assert joined.heights == (100.0, 150.0)
    one_min = build_profile(
        {("wind_speed", 100.0): [1.0, 2]},
        stamps=pd.date_range("2024-01-02", periods=2, freq="1min", tz="UTC"),
        labelling="end",
        format="t",
        source="c",
    )
    with pytest.raises(FormatError, match="averaging periods"):
        concat_profiles([a, one_min])


def test_profile_checks() -> None:
    ends = pd.date_range("2024-01-01 00:10", periods=2, freq="10min", tz="UTC")
    p = build_profile(
        {("wind_speed", 100.0): [1.0, 2]}, stamps=ends, labelling="end", format="t", source="s"
    )
    with pytest.raises(MissingColumnError, match="wind_direction"):
        p.variable("wind_direction")
    with pytest.raises(ValueError, match="tz-aware"):
        build_profile(
            {("wind_speed", 1.0): [1.0]},
            stamps=pd.DatetimeIndex(["2024-01-01"]),
            labelling="end",
            format="t",
            source="s",
            averaging_period=pd.Timedelta("10min"),
        )


@pytest.mark.parametrize(
    ("text", "hours"),
    [
        ("UTC+0", 0.0),
        ("UTC+1", 1.0),
        ("UTC-05:30", -5.5),
        ("+01:00", 1.0),
        ("GMT+2", 2.0),
        ("", 0.0),
    ],
)
def test_parse_utc_offset(text: str, hours: float) -> None:
    assert parse_utc_offset(text) == hours


def test_parse_utc_offset_rejects_garbage() -> None:
    with pytest.raises(FormatError):
        parse_utc_offset("Paris")


def test_detection_of_directories_and_binary(tmp_path: Path) -> None:
    assert detect_lidar_format(tmp_path) is None
    binary = tmp_path / "log.mcap"
    binary.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)))
    assert detect_lidar_format(binary) is None
