"""``kitewind report`` command."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from kitewind.cli.main import app

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reports"))
from lidar_synthetic import synthetic_estimate, synthetic_profile  # noqa: E402

from kitewind.data_formats.lidar import write_lidar_csv  # noqa: E402


@pytest.fixture
def files(tmp_path: Path) -> tuple[Path, Path]:
    profile = synthetic_profile()
    est = synthetic_estimate(profile, speed_bias=0.1)
    result = tmp_path / "run.parquet"
    est.to_parquet(result)
    (tmp_path / "run.json").write_text(
        json.dumps({"site": {"name": "Dune <i>"}, "setup": "ground"})
    )
    lidar = tmp_path / "lidar.csv"
    write_lidar_csv(profile, lidar)
    return result, lidar


def test_report_command_writes_all_outputs(tmp_path: Path, files: tuple[Path, Path]) -> None:
    result, lidar = files
    args = [
        "report",
        str(result),
        "--lidar",
        str(lidar),
        "-o",
        str(tmp_path / "r.html"),
        "--pdf",
        str(tmp_path / "r.pdf"),
        "--json",
        str(tmp_path / "k.json"),
        "--csv",
        str(tmp_path / "w.csv"),
        "--title",
        "T <1>",
        "--height-offset",
        "2",
    ]
    out = CliRunner().invoke(app, args)
    assert out.exit_code == 0, out.output
    assert "18 of 18 ten-minute windows valid" in out.output
    for name in ("r.html", "r.pdf", "k.json", "w.csv"):
        assert (tmp_path / name).stat().st_size > 0
    doc = json.loads((tmp_path / "k.json").read_text())
    assert doc["lidar"]["heights"][0] == 42.0  # --height-offset applied
    assert "T &lt;1&gt;" in (tmp_path / "r.html").read_text()


def test_report_command_bad_lidar_is_one_line(tmp_path: Path, files: tuple[Path, Path]) -> None:
    result, _ = files
    junk = tmp_path / "junk.txt"
    junk.write_text("hello\n")
    out = CliRunner().invoke(
        app, ["report", str(result), "--lidar", str(junk), "-o", str(tmp_path / "r.html")]
    )
    assert out.exit_code == 1
    assert "not a recognised lidar file" in out.output
    assert "Traceback" not in out.output
    missing = CliRunner().invoke(
        app,
        [
            "report",
            str(tmp_path / "nope.parquet"),
            "--lidar",
            str(junk),
            "-o",
            str(tmp_path / "r.html"),
        ],
    )
    assert missing.exit_code == 1
