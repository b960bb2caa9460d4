"""``kitewind convert``."""

from __future__ import annotations

import warnings
from pathlib import Path

from typer.testing import CliRunner

from kitewind.cli.main import app
from kitewind.data_formats import example_log_path, read_log
from kitewind.exceptions import KitewindWarning

REPO = Path(__file__).resolve().parents[2]
LOGS = REPO / "tests" / "data" / "logs"

runner = CliRunner()


def test_convert_mcap_to_csv_and_back(tmp_path):
    csv_path, mcap_path = tmp_path / "e.csv", tmp_path / "e.mcap"
    result = runner.invoke(app, ["convert", str(example_log_path()), str(csv_path)])
    assert result.exit_code == 0, result.output
    assert "wrote" in result.stdout and "kitewind-csv" in result.stdout
    result = runner.invoke(app, ["convert", str(csv_path), str(mcap_path)])
    assert result.exit_code == 0, result.output
    original, back = read_log(example_log_path()), read_log(mcap_path)
    for name, frame in original.streams.items():
        assert frame.equals(back[name]), name
    assert back.site == original.site and back.system == original.system


def test_convert_kitepower_to_mcap(tmp_path):
    out = tmp_path / "kp.mcap"
    result = runner.invoke(app, ["convert", str(LOGS / "kitepower_repeated_stamps.csv"),
                                 str(out)])
    assert result.exit_code == 0, result.output
    assert "kitewind: warning:" in result.stderr  # the repeated stamps
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", KitewindWarning)
        log = read_log(out)
    assert log.format == "kitewind-mcap" and log.system.name == "kitepower-v3"
    assert log.metadata["derived"]["tether_length"].startswith("kite_distance")


def test_convert_failures_are_one_line(tmp_path):
    cases = [
        [str(example_log_path()), str(tmp_path / "x.xlsx")],
        [str(LOGS / "not_a_log.txt"), str(tmp_path / "x.mcap")],
        [str(example_log_path()), str(example_log_path())],
        [str(example_log_path()), str(tmp_path / "missing-dir" / "x.csv")],
    ]
    for args in cases:
        result = runner.invoke(app, ["convert", *args])
        assert result.exit_code == 1, (args, result.output)
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("kitewind: error:"), (args, lines)
    assert not (tmp_path / "x.mcap").exists()
