"""``kitewind inspect``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from kitewind.cli.main import app
from kitewind.data_formats import example_log_path

REPO = Path(__file__).resolve().parents[2]
LOGS = REPO / "tests" / "data" / "logs"
KITEPOWER = REPO / ".." / "shared" / "data" / "kitepower-2019-10-08"

runner = CliRunner()


def test_inspect_example_text():
    result = runner.invoke(app, ["inspect", str(example_log_path())])
    assert result.exit_code == 0, result.output
    out = result.stdout
    assert "format:    kitewind-mcap" in out
    assert "duration:  3.00 min" in out
    assert "2024-06-01T12:00:00+00:00 (UTC)" in out
    assert "tether" in out and "10 Hz" in out and "5 Hz" in out
    assert "system:    ek30" in out


def test_inspect_json_is_one_object():
    result = runner.invoke(app, ["inspect", str(example_log_path()), "--json"])
    assert result.exit_code == 0
    summary = json.loads(result.stdout)
    assert summary["format"] == "kitewind-mcap"
    assert summary["duration_s"] == pytest.approx(179.9)
    gps = summary["streams"]["gps"]
    assert gps["rate_hz"] == 5.0 and gps["samples"] == 900
    assert gps["gaps"] == {"count": 0, "longest_s": 0.0}
    assert set(gps["nan_share"]) == {f"gps_{k}_{a}" for k in ("position", "velocity")
                                     for a in "xyz"}
    assert summary["site"]["x_axis_azimuth"] == pytest.approx(1.5707963)
    assert summary["system"]["name"] == "ek30"
    # the example log does not say where its angles come from; its data do (the chord)
    angles = summary["tether_angles"]
    assert angles["source"] == "chord" and angles["from"].startswith("the data")
    assert angles["samples"] == 900 and abs(angles["elevation_minus_chord_deg"]) < 0.1


def test_inspect_reports_gaps_and_nan_share(tmp_path):
    path = tmp_path / "g.csv"
    rows = [f"2019-10-08T10:00:{s:06.3f}Z,{'' if s in (1.0, 1.1) else 100.0}"
            for s in [0.0, 0.1, 0.2, 0.3, 1.0, 1.1, 1.2, 3.2, 3.3]]
    path.write_text("time,tether_force,tether_length\n"
                    + "\n".join(r + ",5" for r in rows) + "\n")
    result = runner.invoke(app, ["inspect", str(path), "--json"])
    assert result.exit_code == 0, result.output
    tether = json.loads(result.stdout)["streams"]["tether"]
    assert tether["gaps"]["count"] == 2
    assert tether["gaps"]["longest_s"] == pytest.approx(2.0)
    assert tether["nan_share"]["tether_force"] == pytest.approx(2 / 9, abs=1e-6)
    assert "NaN runs" in result.stderr


@pytest.mark.parametrize("name, text", [("not_a_log.txt", "neither a flight log nor a lidar file"),
                                        ("empty.csv", "empty"),
                                        ("kitewind_missing_time.csv", "'time'"),
                                        ("nope.mcap", "No such file")])
def test_inspect_bad_input_is_one_line_and_exit_1(name, text):
    result = runner.invoke(app, ["inspect", str(LOGS / name)])
    assert result.exit_code == 1
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kitewind: error:") and text in lines[0]
    assert "Traceback" not in result.output


def test_inspect_forced_format_and_unknown_format():
    result = runner.invoke(app, ["inspect", str(example_log_path()), "--format", "kitewind-csv"])
    assert result.exit_code == 1 and "kitewind: error:" in result.stderr
    result = runner.invoke(app, ["inspect", str(example_log_path()), "--format", "xls"])
    assert result.exit_code == 1 and "choose one of" in result.stderr


def test_help_mentions_units():
    result = runner.invoke(app, ["inspect", "--help"])
    assert result.exit_code == 0 and "[Hz]" in result.stdout and "--json" in result.stdout


def test_inspect_real_kitepower_flight():
    if not KITEPOWER.is_dir():
        pytest.skip("shared Kitepower data not available")
    result = runner.invoke(app, ["inspect", str(KITEPOWER.resolve())])
    assert result.exit_code == 0, result.output
    out = result.stdout
    assert "duration:  3.2 h" in out
    assert "cycles:    87" in out
    assert "kitepower-csv" in out
    tether_line = next(ln for ln in out.splitlines() if ln.strip().startswith("tether "))
    assert "10 Hz" in tether_line
    result = runner.invoke(app, ["inspect", str(KITEPOWER.resolve()), "--json"])
    summary = json.loads(result.stdout)
    assert summary["cycles"] == 87
    assert summary["duration_s"] / 3600 == pytest.approx(3.17, abs=0.02)
    assert all(s["rate_hz"] == 10.0 for s in summary["streams"].values())


def test_inspect_truncated_mcap_warns_and_reports_loss(tmp_path):
    import numpy as np

    from kitewind.data_formats import FlightLog, write_mcap
    from kitewind.data_formats._streams import make_frame

    t = 1_717_243_200 * 10**9 + np.arange(60_000) * 10_000_000  # 10 min, 100 Hz: chunks
    values = np.random.default_rng(0).normal(size=len(t))
    log = FlightLog(streams={"tether": make_frame(t, {"tether_force": values})})
    data = write_mcap(log, tmp_path / "full.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * 0.6)])
    result = runner.invoke(app, ["inspect", str(cut)])
    assert result.exit_code == 0, result.output
    assert "kitewind: warning:" in result.stderr and "truncated" in result.stderr
    assert "truncated: lost" in result.stdout


def test_inspect_log_without_samples_is_an_error_not_zero_duration(tmp_path):
    data = example_log_path().read_bytes()  # one chunk: half of it holds no message
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    header_only = tmp_path / "header.csv"
    header_only.write_text("time,tether_length,tether_force\n")
    for path in (cut, header_only):
        result = runner.invoke(app, ["inspect", str(path)])
        assert result.exit_code == 1, result.output
        errors = [ln for ln in result.stderr.splitlines() if ln.startswith("kitewind: error:")]
        assert len(errors) == 1 and "no sample" in errors[0], result.stderr
        assert "duration" not in result.stdout and "Traceback" not in result.output


def test_inspect_reads_lidar_files(windcube_dir):
    sta = windcube_dir / "WLS7-164_2016_11_24__00_00_00.sta"
    res = CliRunner().invoke(app, ["inspect", str(sta)])
    assert res.exit_code == 0, res.output
    assert "windcube_sta" in res.stdout and "600" in res.stdout
    res = CliRunner().invoke(app, ["inspect", "--json", str(sta)])
    data = json.loads(res.stdout)
    assert data["labelling"] == "end" and data["averaging_period_s"] == 600.0
    assert len(data["heights"]) == 10
