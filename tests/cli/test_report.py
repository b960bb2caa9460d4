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


def test_report_without_lidar(tmp_path: Path, files: tuple[Path, Path]) -> None:
    result, _ = files
    out = CliRunner().invoke(
        app, ["report", str(result), "-o", str(tmp_path / "r.html"), "--pdf",
              str(tmp_path / "r.pdf"), "--heights", "100,150,200"]
    )
    assert out.exit_code == 0, out.output
    assert "not graded: no lidar" in out.output
    html = (tmp_path / "r.html").read_text()
    assert "not validated" in html
    assert "kitewind report" in html and "--heights 100,150,200" in html  # the command line
    assert (tmp_path / "r.pdf").stat().st_size > 0


def test_report_min_windows_option(tmp_path: Path, files: tuple[Path, Path]) -> None:
    result, lidar = files
    base = ["report", str(result), "--lidar", str(lidar), "-o", str(tmp_path / "r.html")]
    out = CliRunner().invoke(app, [*base, "--min-windows", "30"])
    assert out.exit_code == 0, out.output
    assert "insufficient data for an RP18 grade: 18 ten-minute windows" in out.output
    assert "30 needed" in out.output
    graded = CliRunner().invoke(app, [*base, "--min-windows", "18", "--json",
                                      str(tmp_path / "k.json")])
    assert graded.exit_code == 0, graded.output
    assert "insufficient data" not in graded.output
    assert json.loads((tmp_path / "k.json").read_text())["settings"]["min_windows"] == 18


def test_report_non_overlapping_lidar_exits_1_with_both_ranges(tmp_path: Path) -> None:
    profile = synthetic_profile()
    late = synthetic_profile(start="2024-06-01 00:00")
    result = tmp_path / "run.parquet"
    synthetic_estimate(late).to_parquet(result)
    lidar = tmp_path / "lidar.csv"
    write_lidar_csv(profile, lidar)
    out = CliRunner().invoke(
        app, ["report", str(result), "--lidar", str(lidar), "-o", str(tmp_path / "r.html")]
    )
    assert out.exit_code == 1
    assert "do not overlap" in out.output
    assert "estimate 2024-06-01" in out.output and "lidar 2024-05-01" in out.output
    assert "Traceback" not in out.output
    assert not (tmp_path / "r.html").exists()


def test_report_checks_output_paths_first(tmp_path: Path) -> None:
    # the results file does not exist either: the output folder is reported, before reading
    out = CliRunner().invoke(
        app, ["report", str(tmp_path / "missing.parquet"), "-o", str(tmp_path / "no" / "r.html")]
    )
    assert out.exit_code == 1
    assert "output folder does not exist" in out.output
    bad = CliRunner().invoke(
        app, ["report", str(tmp_path / "missing.parquet"), "-o", str(tmp_path / "r.pdf")]
    )
    assert bad.exit_code == 1 and ".html" in bad.output


def test_help_reads_like_the_readme() -> None:
    runner = CliRunner()
    report = runner.invoke(app, ["report", "--help"]).output
    assert "[OPTIONS] RESULT" in report and "{result}" not in report
    assert "--lidar FILE" in report and "list[Path]" not in report
    assert "--pdf PDF" in report and "--min-windows N" in report
    assert ("--lidar-format windcube_sta|windcube_rtd|windcube_v1_sta|zephir_csv|lidar_in_log|"
            "tidy_csv") in report

    estimate = runner.invoke(app, ["estimate", "--help"]).output
    assert "[OPTIONS] LOG" in estimate and "-o, --output OUT" in estimate
    assert "--setup auto|ground|airborne|gps" in estimate
    assert "--winch-mode auto|torque|reel-speed" in estimate
    assert "--format FORMAT" in estimate and "kitepower-csv" in estimate
    simulate = runner.invoke(app, ["simulate", "--help"]).output
    assert "[OPTIONS] OUT.mcap" in simulate and "steady|step|shear|day|FILE.yaml" in simulate
    assert "--fidelity rigid|point" in simulate
    # a wrong choice is an expected failure: one line, exit 1, before any work
    bad = runner.invoke(app, ["estimate", "x.mcap", "-o", "y.parquet", "--setup", "lidar"])
    assert bad.exit_code == 1
    assert "--setup must be one of auto, ground, airborne, gps, not 'lidar'" in bad.output
    bad = runner.invoke(app, ["demo", "--scenario", "storm"])
    assert bad.exit_code == 1 and "--scenario must be one of" in bad.output
    bad = runner.invoke(app, ["demo", "--wind-profile", "linear"])
    assert bad.exit_code == 1 and "--wind-profile must be one of" in bad.output


def test_demo_prints_one_line_per_stage_and_an_honest_grade(monkeypatch, tmp_path: Path) -> None:  # noqa: ANN001
    import kitewind.studies.demo as demo

    seen = {}

    def fake_run_demo(out, *, stage, **kwargs):  # noqa: ANN001, ANN202, ANN003
        seen.update(kwargs)
        for line in ("simulate: 30 min", "estimate: ground", "report: x", "evaluate: y"):
            stage(line)
        files = {k: Path(out) / f"{k}.x" for k in ("html", "pdf")}
        headline = {
            "lidar_windows": 3, "speed_bias_vs_lidar": -0.2, "speed_rmse_vs_lidar": 0.3,
            "direction_bias_vs_lidar": 1.0, "direction_rmse_vs_lidar": 2.0,
            "grade": "insufficient data", "grade_reason": "insufficient data for ...",
            "valid_windows": 3, "min_windows": 18,
        }
        return demo.DemoResult(files=files, headline=headline)

    monkeypatch.setattr(demo, "run_demo", fake_run_demo)
    out = CliRunner().invoke(app, ["demo", "-o", str(tmp_path / "d")])
    assert out.exit_code == 0, out.output
    lines = out.output.splitlines()
    assert [ln.strip().split(":")[0] for ln in lines[1:5]] == [
        "simulate", "estimate", "report", "evaluate"]
    assert "insufficient data for an RP18 grade (3 ten-minute windows, 18 needed)" in out.output
    assert "campaign" in out.output
    assert "speed bias -0.20 m/s" in out.output
    assert seen["wind_profile"] == "power" and seen["setup"] == "ground"  # the defaults

def test_lidar_format_choices_match_the_readers_registry():
    from kitewind.cli.report import LIDAR_FORMATS
    from kitewind.data_formats.lidar import REGISTRY

    assert set(LIDAR_FORMATS) == {r.name for r in REGISTRY}
