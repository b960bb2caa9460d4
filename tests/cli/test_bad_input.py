"""Bad input through the CLI: one clear line, exit 1, nothing left behind (issue 14)."""

from __future__ import annotations

import warnings
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from kitewind.cli.main import app
from kitewind.data_formats import example_log_path, read_log
from kitewind.data_formats.lidar import read_lidar
from kitewind.exceptions import KitewindWarning

REPO = Path(__file__).resolve().parents[2]
LOGS = REPO / "tests" / "data" / "logs"
EDGE = REPO / "tests" / "data" / "lidar"

runner = CliRunner()


def _one_error(result, *fragments: str) -> None:
    assert result.exit_code == 1, result.output
    errors = [ln for ln in result.stderr.splitlines() if ln.startswith("kitewind: error:")]
    assert len(errors) == 1, result.stderr
    for fragment in fragments:
        assert fragment in errors[0], (fragment, errors[0])
    assert "Traceback" not in result.output


def _empty_logs(tmp_path: Path) -> list[Path]:
    data = example_log_path().read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    flipped = bytearray(data)
    flipped[len(MAGIC_SKIP) + 400] ^= 0xFF  # inside the only chunk
    flip = tmp_path / "flip.mcap"
    flip.write_bytes(bytes(flipped))
    header = tmp_path / "header.csv"
    header.write_text("time,tether_length,tether_force\n")
    return [cut, flip, header]


MAGIC_SKIP = b"\x89MCAP0\r\n"


def test_convert_of_a_log_without_samples_leaves_nothing(tmp_path):
    for source in _empty_logs(tmp_path):
        for suffix in (".mcap", ".csv"):
            target = tmp_path / f"out-{source.stem}{suffix}"
            result = runner.invoke(app, ["convert", str(source), str(target)])
            _one_error(result, str(source))
            assert not target.exists(), target
    assert not list(tmp_path.glob(".*.part"))  # no temporary file either


def test_convert_to_a_missing_folder_names_the_folder(tmp_path):
    target = tmp_path / "missing-dir" / "x.mcap"
    result = runner.invoke(app, ["convert", str(example_log_path()), str(target)])
    _one_error(result, "output folder does not exist", str(target.parent))
    result = runner.invoke(app, ["convert", str(tmp_path / "nope.mcap"), str(tmp_path / "x.csv")])
    _one_error(result, "No such file", "nope.mcap")


def test_inspect_unknown_file_lists_flight_log_and_lidar_formats(tmp_path):
    for path in (LOGS / "not_a_log.txt",):
        result = runner.invoke(app, ["inspect", str(path)])
        _one_error(result, "neither a flight log nor a lidar file", "kitepower-csv",
                   "windcube_sta", "zephir_csv", "tidy_csv", "--lidar-format")
    result = runner.invoke(app, ["estimate", str(LOGS / "not_a_log.txt"), "-o",
                                 str(tmp_path / "r.parquet")])
    _one_error(result, "neither a flight log nor a lidar file")


def test_convert_lidar_to_tidy_csv_from_every_format(tmp_path, windcube_dir, vendor_files):
    sources = [EDGE / "windcube_v2_1min_with_problems.sta", EDGE / "zephir_start_labelled.csv",
               EDGE / "lidar_in_log.csv", EDGE / "tidy_end_labelled.csv",
               vendor_files.windcube_v1_sta(tmp_path / "v1.sta"),
               vendor_files.zephir_one_line(tmp_path / "z.csv"),
               *sorted(windcube_dir.iterdir())]
    for source in sources:
        target = tmp_path / f"tidy-{source.name}.csv"
        result = runner.invoke(app, ["convert", str(source), str(target)])
        assert result.exit_code == 0, (source, result.output)
        assert "tidy lidar CSV" in result.stdout
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", KitewindWarning)
            original, back = read_lidar(source), read_lidar(target)
        assert back.format == "tidy_csv"
        assert (back.interval_start == original.interval_start).all()
        assert (back.interval_end == original.interval_end).all()
        assert back.heights == original.heights
        for variable in ("wind_speed", "wind_direction"):
            a = original.variable(variable).to_numpy()
            b = back.variable(variable).to_numpy()
            assert ((abs(a - b) <= 1e-5 * abs(a) + 1e-6) | (pd.isna(a) & pd.isna(b))).all()
        head = target.read_text().splitlines()[0].split(",")
        assert head[:3] == ["interval_start", "interval_end", "height"]
    result = runner.invoke(app, ["convert", str(EDGE / "tidy_end_labelled.csv"),
                                 str(tmp_path / "x.mcap")])
    _one_error(result, "tidy lidar CSV")


def test_convert_per_sample_mcap_with_rate_reads_back(tmp_path):
    out = tmp_path / "per-sample.mcap"
    result = runner.invoke(app, ["convert", str(example_log_path()), str(out), "--per-sample",
                                 "--rate", "5"])
    assert result.exit_code == 0, result.output
    assert "one message per sample" in result.stdout
    from mcap.reader import make_reader

    original, back = read_log(example_log_path()), read_log(out)
    assert back.metadata["decimated_hz"] == 5.0
    for name, frame in back.streams.items():
        step = pd.Series(frame.index).diff().dropna().dt.total_seconds()
        assert (step >= 0.2 - 1e-6).all(), name
        kept = original[name].loc[frame.index]
        pd.testing.assert_frame_equal(kept, frame, check_freq=False)
    with open(out, "rb") as fh:
        messages = list(make_reader(fh).iter_messages(topics=["/kitewind/tether"]))
    assert len(messages) == len(back["tether"])  # one message per sample
    assert all(m.log_time == m.publish_time for _, _, m in messages)
    assert [m.log_time for _, _, m in messages] == list(back["tether"].index.asi8)
    result = runner.invoke(app, ["convert", str(example_log_path()), str(tmp_path / "a.csv"),
                                 "--per-sample"])
    _one_error(result, "--per-sample")


def test_kitepower_2025_file_is_a_flight_log_for_estimate_and_convert(tmp_path,
                                                                      kitepower_2025_file):
    out = tmp_path / "k.mcap"
    result = runner.invoke(app, ["convert", str(kitepower_2025_file), str(out)])
    assert result.exit_code == 0, result.output
    tidy = tmp_path / "lidar.csv"
    result = runner.invoke(app, ["convert", str(kitepower_2025_file), str(tidy), "--lidar"])
    assert result.exit_code == 0, result.output
    assert read_lidar(tidy).averaging_period == pd.Timedelta("1min")
    result = runner.invoke(app, ["inspect", str(kitepower_2025_file)])
    assert result.exit_code == 0, result.output
    assert "kitepower-csv" in result.stdout and "lidar_in_log" in result.stdout
    assert "UTC+2 h" in result.stdout


def test_report_help_names_every_registered_lidar_format():
    from kitewind.data_formats.lidar import LIDAR_FORMATS

    result = runner.invoke(app, ["report", "--help"])
    assert result.exit_code == 0
    text = " ".join(result.stdout.split())
    for name in LIDAR_FORMATS:
        assert name in text, name


def test_heights_parse_or_fail_with_one_line_naming_the_option():
    """``--heights`` of ``report`` and ``profile``: one parser, a ConfigurationError (one
    line, exit 1 through handle_errors) naming the option; ``;`` also separates."""
    from kitewind.cli._common import parse_heights
    from kitewind.exceptions import ConfigurationError

    assert parse_heights(None) is None
    assert parse_heights("60, 100;150") == (60.0, 100.0, 150.0)
    for bad in ("100,abc", "", "0,100", "-5"):
        with pytest.raises(ConfigurationError, match="--heights"):
            parse_heights(bad)
