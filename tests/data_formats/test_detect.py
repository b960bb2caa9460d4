"""Format detection and read_log dispatch."""

from __future__ import annotations

import warnings

import pytest
from kw_logs import TEST_DATA, small_log

from kitewind.data_formats import (
    FORMATS,
    System,
    detect_format,
    example_log_path,
    read_log,
    write_csv,
    write_mcap,
)
from kitewind.exceptions import (
    ConfigurationError,
    FormatError,
    KitewindWarning,
    UnknownFormatError,
)

LOGS = TEST_DATA / "logs"


def test_detects_each_format(tmp_path):
    assert detect_format(write_mcap(small_log(), tmp_path / "a.bin")) == "kitewind-mcap"
    assert detect_format(write_csv(small_log(), tmp_path / "a.txt")) == "kitewind-csv"
    assert detect_format(LOGS / "kitewind_with_problems.csv") == "kitewind-csv"
    assert detect_format(LOGS / "kitepower_repeated_stamps.csv") == "kitepower-csv"
    assert detect_format(example_log_path()) == "kitewind-mcap"


def test_unknown_file_lists_formats_tried_and_how_to_force():
    with pytest.raises(UnknownFormatError) as info:
        read_log(LOGS / "not_a_log.txt")
    message = str(info.value)
    for name in FORMATS:
        assert name in message
    assert "--format" in message


def test_binary_garbage_and_empty_file(tmp_path):
    path = tmp_path / "g.bin"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(UnknownFormatError):
        read_log(path)
    with pytest.raises(FormatError, match="empty"):
        read_log(LOGS / "empty.csv")


def test_forcing_a_format(tmp_path):
    with pytest.raises(FormatError, match="magic"):
        read_log(LOGS / "kitewind_with_problems.csv", format="kitewind-mcap")
    with pytest.raises(UnknownFormatError, match="choose one of"):
        read_log(LOGS / "kitewind_with_problems.csv", format="excel")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KitewindWarning)
        log = read_log(LOGS / "kitepower_repeated_stamps.csv", format="kitepower-csv")
    assert log.format == "kitepower-csv"


def test_system_override(tmp_path):
    path = example_log_path()
    assert read_log(path).system.name == "ek30"
    assert read_log(path, system="kitepower-v3").system.name == "kitepower-v3"
    own = System(name="mine", kite_mass=3.0)
    assert read_log(path, system=own).system is own
    custom = tmp_path / "s.yaml"
    custom.write_text("name: file\nkite_mass: 2.5\n")
    assert read_log(path, system=custom).system.kite_mass == 2.5
    with pytest.raises(ConfigurationError):
        read_log(path, system="no-such-preset")


def test_missing_path():
    with pytest.raises(FileNotFoundError):
        read_log(LOGS / "does-not-exist.mcap")


def test_folder_without_logs(tmp_path):
    with pytest.raises(UnknownFormatError):
        read_log(tmp_path)
