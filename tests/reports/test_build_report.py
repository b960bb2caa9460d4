"""End-to-end report building: HTML (self-contained, escaped), PDF, JSON, CSV, load_estimate."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import Path

import pandas as pd
import pytest
from lidar_synthetic import synthetic_estimate, synthetic_profile, with_profile_states

import kitewind
from kitewind.data_formats.lidar import write_lidar_csv
from kitewind.exceptions import ConfigurationError, FormatError
from kitewind.reports import build_report, load_estimate
from kitewind.reports.build import NoOverlapError
from kitewind.reports.content import InputFile

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def lidar_file(tmp_path: Path, profile) -> Path:  # noqa: ANN001
    path = tmp_path / "lidar.csv"
    write_lidar_csv(profile, path)
    return path


def test_load_estimate_parquet_and_csv(
    tmp_path: Path, estimate_file: Path, estimate: pd.DataFrame
) -> None:
    frame, summary = load_estimate(estimate_file)
    assert str(frame["time"].dt.tz) == "UTC"
    assert summary["site"]["name"] == "Test <site>"
    csv = tmp_path / "other.csv"
    out = estimate.copy()
    out["time"] = out["time"].map(lambda t: t.isoformat().replace("+00:00", "Z"))
    out.to_csv(csv, index=False)
    frame2, summary2 = load_estimate(csv)
    assert summary2 == {}
    assert (frame2["time"] == estimate["time"]).all()
    bad = tmp_path / "x.bin"
    bad.write_bytes(b"\x00\x01")
    with pytest.raises(FormatError):
        load_estimate(bad)


def test_report_end_to_end(tmp_path: Path, estimate_file: Path, lidar_file: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    result = build_report(
        estimate_file,
        [lidar_file],
        html=out / "r.html",
        pdf=out / "r.pdf",
        json=out / "k.json",
        csv=out / "w.csv",
        title="Campaign <script>alert('x')</script> & co",
    )
    assert result.grade == "best"
    html = (out / "r.html").read_text(encoding="utf-8")
    # self-contained: every figure embedded, nothing fetched from elsewhere
    assert html.count("data:image/png;base64,") == len(
        [f for f in result.content.figures if f.get("png")]
    )
    assert len(result.content.figures) == 8  # every figure drawn, none left out
    assert not re.search(r"""(src|href)=["']?(https?:|//|file:)""", html)
    # strings from files and the user are escaped
    assert "<script>" not in html
    assert "&lt;script&gt;alert(&#39;x&#39;)&lt;/script&gt; &amp; co" in html
    assert "Test &lt;site&gt;" in html
    # hashes of the inputs are in the report
    for f in result.content.inputs:
        assert f.sha256 in html
    pdf = (out / "r.pdf").read_bytes()
    assert pdf.startswith(b"%PDF")
    assert len(re.findall(rb"/Type\s*/Page\b", pdf)) >= 4
    doc = json.loads((out / "k.json").read_text())
    assert doc["windows"]["valid"] == 18
    rows = {(r["match"], r["height"]): r for r in doc["kpis"]}
    assert rows[("at_kite_height", "all")]["speed_slope"] == pytest.approx(1.0)
    windows = pd.read_csv(out / "w.csv")
    assert len(windows) == 18 and {"coverage", "wind_speed", "lidar_wind_speed"} <= set(
        windows.columns
    )
    assert (out / "w_per_height.csv").exists()


def test_non_overlapping_lidar_is_an_error_naming_both_ranges(tmp_path: Path) -> None:
    profile = synthetic_profile()
    late = synthetic_profile(start="2024-06-01 00:00")
    est = synthetic_estimate(late)
    with pytest.raises(NoOverlapError) as info:
        build_report(est, profile, html=tmp_path / "r.html", pdf=tmp_path / "r.pdf")
    message = str(info.value)
    assert "2024-06-01 00:00:00 UTC" in message and "2024-05-01 12:00:00 UTC" in message
    assert not (tmp_path / "r.html").exists() and not (tmp_path / "r.pdf").exists()


def test_outputs_are_checked_before_any_work(tmp_path: Path) -> None:
    missing_estimate = tmp_path / "nope.parquet"  # would fail later, if it were read
    with pytest.raises(ConfigurationError, match="output folder does not exist"):
        build_report(missing_estimate, html=tmp_path / "no" / "r.html")
    with pytest.raises(ConfigurationError, match="PDF"):
        build_report(missing_estimate, html=tmp_path / "r.html", pdf=tmp_path / "r.html")
    with pytest.raises(ConfigurationError, match="folder"):
        build_report(missing_estimate, csv=tmp_path)


def test_report_without_lidar(tmp_path: Path, estimate_file: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    result = build_report(estimate_file, html=out / "r.html", pdf=out / "r.pdf",
                          json=out / "k.json", csv=out / "w.csv")
    assert result.grade == "n/a"
    html = (out / "r.html").read_text(encoding="utf-8")
    assert "not validated: no lidar" in html
    assert "Comparison with the lidar" not in html
    for section in ("Wind at altitude", "Data availability", "Wind over time", "Limitations",
                    "Provenance"):
        assert section in html
    keys = [f["key"] for f in result.content.figures if f.get("png")]
    assert keys == ["profile", "height_means", "wind_speed_time", "direction_time",
                    "altitude", "wind_rose"]
    assert html.count("data:image/png;base64,") == len(keys)
    assert "±1σ" in html
    doc = json.loads((out / "k.json").read_text())
    assert doc["lidar"] is None and doc["grade"] == "n/a" and doc["kpis"] == []
    assert doc["heights"] and doc["windows"]["valid"] == 18
    assert doc["limitations"] and doc["availability"]
    per_height = pd.read_csv(out / "w_per_height.csv")
    assert {"profile_wind_speed", "wind_speed_std", "in_swept_range"} <= set(per_height.columns)
    assert (out / "r.pdf").read_bytes().startswith(b"%PDF")


def test_report_with_profile_states(tmp_path: Path, estimate_file: Path) -> None:
    profile = synthetic_profile(shear=0.2)
    est, wind_profile = with_profile_states(
        synthetic_estimate(profile, height_range=(60.0, 260.0)), profile, alpha=0.2)
    result = build_report(est, profile, summary={"wind_profile": wind_profile},
                          html=tmp_path / "r.html", csv=tmp_path / "windows.csv")
    assert result.content.has_profile
    html = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert "profile states" in html
    per_height = pd.read_csv(tmp_path / "windows_per_height.csv")
    valid = per_height[per_height["profile_valid"]]
    assert valid["profile_wind_speed"].notna().all()
    assert valid["profile_wind_direction_std"].notna().all()
    matches = set(result.comparison.kpis["match"])
    assert matches == {"at_kite_height", "per_height", "per_height_profile"}


def test_provenance_block(tmp_path: Path, estimate_file: Path, lidar_file: Path) -> None:
    log = tmp_path / "flight.mcap"
    log.write_bytes(b"\x89MCAP0\r\nnot really")
    folder = tmp_path / "kitepower"
    (folder / "sub").mkdir(parents=True)
    (folder / "a.csv").write_text("a\n1\n")
    (folder / "sub" / "b.csv").write_text("b\n2\n")
    result = build_report(estimate_file, [lidar_file], html=tmp_path / "r.html",
                          json=tmp_path / "k.json", log=log, command_line="kitewind report x")
    roles = [f.role for f in result.content.inputs]
    assert roles == ["flight log", "estimate", "estimate summary", "lidar"]
    by_role = {f.role: f for f in result.content.inputs}
    assert by_role["flight log"].sha256 == hashlib.sha256(log.read_bytes()).hexdigest()
    assert by_role["lidar"].sha256 == hashlib.sha256(lidar_file.read_bytes()).hexdigest()
    html = (tmp_path / "r.html").read_text(encoding="utf-8")
    for f in result.content.inputs:
        assert f.sha256 in html
    assert "kitewind report x" in html
    assert "kitewind " + kitewind.__version__ in html
    assert "sensor setup" in html and "gps" in html
    doc = json.loads((tmp_path / "k.json").read_text())
    assert doc["provenance"]["command line"] == "kitewind report x"
    assert [i["role"] for i in doc["inputs"]] == roles
    # a folder log (Kitepower) hashes as the sha256sum list of its files
    entry = InputFile.from_path("flight log", folder)
    lines = "".join(
        f"{hashlib.sha256(p.read_bytes()).hexdigest()}  ./{p.relative_to(folder).as_posix()}\n"
        for p in sorted(q for q in folder.rglob("*") if q.is_file())
    )
    assert entry.sha256 == hashlib.sha256(lines.encode()).hexdigest() and entry.files == 2
    # the log recorded in the summary is used when no log is given; gone -> said so
    gone = build_report(estimate_file, html=tmp_path / "g.html")
    log_entry = gone.content.inputs[0]
    assert log_entry.role == "flight log" and log_entry.sha256 == ""
    assert "not found" in log_entry.note


def test_empty_figure_is_a_note_not_empty_axes(tmp_path: Path, profile) -> None:  # noqa: ANN001
    est = synthetic_estimate(profile)
    est["converged"] = False
    with pytest.warns(UserWarning, match="coverage"):
        result = build_report(est, profile, html=tmp_path / "r.html", pdf=tmp_path / "r.pdf")
    notes = [f for f in result.content.figures if not f.get("png")]
    assert notes and all(f["note"] for f in notes)
    html = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert "Figure left out" in html
    assert result.grade == "n/a"


def test_report_on_real_windcube_file(tmp_path: Path) -> None:
    path = (
        REPO / ".." / "shared" / "data" / "windcube" / "WLS7-164_2016_11_24__00_00_00.sta"
    ).resolve()
    if not path.exists():
        pytest.skip("shared WINDCUBE data not available")
    from kitewind.data_formats.lidar import read_lidar

    profile = read_lidar(path)
    # constant height: the window mean of U(z(t)) equals U(mean z) only for a fixed height
    est = synthetic_estimate(profile, speed_bias=0.3, height_range=(150.0, 150.0))
    result = build_report(est, [path], json=tmp_path / "k.json")
    k = result.comparison.kpis
    at = k[(k["match"] == "at_kite_height")].iloc[0]
    assert at["speed_bias"] == pytest.approx(0.3, abs=0.01)
    assert result.comparison.windows["valid"].sum() == 144
    assert result.kpis["lidar"]["serial"] == "WLS7-164"


def test_the_gps_velocity_offset_is_reported(tmp_path: Path, estimate_file: Path,
                                              lidar_file: Path) -> None:
    summary_path = estimate_file.with_suffix(".json")
    summary = json.loads(summary_path.read_text())
    summary["gps_velocity_bias"] = {
        "bias_m_s": [0.2941, 0.0177, -0.0231], "standard_error_m_s": [0.0052, 0.0065, 0.0054],
        "applied_m_s": [0.2941, 0.0, -0.0231], "windows": 189, "window_s": 60.0,
        "subtracted": True}

    def reported(name: str) -> str:
        summary_path.write_text(json.dumps(summary))
        build_report(estimate_file, [lidar_file], html=tmp_path / f"{name}.html",
                     json=tmp_path / f"{name}.json")
        assert "offset from its track" in (tmp_path / f"{name}.html").read_text(
            encoding="utf-8")
        return json.loads((tmp_path / f"{name}.json").read_text())["provenance"][
            "GPS velocity's offset from its track"]

    row = reported("subtracted")
    assert row.startswith("estimated (+0.294 ± 0.005; +0.018 ± 0.006; -0.023 ± 0.005) m/s")
    assert row.endswith("over 189 windows; subtracted (+0.294, 0, -0.023) m/s")
    # kept (--no-gps-velocity-bias): said so
    summary["gps_velocity_bias"]["subtracted"] = False
    assert reported("kept").endswith("nothing subtracted")


def test_provenance_states_the_line_shear_of_a_one_wind_estimate(tmp_path: Path,
                                                                 estimate_file: Path,
                                                                 lidar_file: Path) -> None:
    summary_path = estimate_file.with_suffix(".json")
    summary = json.loads(summary_path.read_text())
    summary["line_shear"] = {"exponent": 0.0856, "from": "ground anemometer: the power law"}
    summary_path.write_text(json.dumps(summary))
    frame = pd.read_parquet(estimate_file)
    frame.drop(columns=[c for c in frame.columns if c.startswith(("shear_exponent", "veer",
                                                                  "wind_speed_ref",
                                                                  "wind_direction_ref"))]
               ).to_parquet(estimate_file)
    build_report(estimate_file, [lidar_file], json=tmp_path / "k.json")
    doc = json.loads((tmp_path / "k.json").read_text())
    assert doc["provenance"]["line shear (one wind)"] == (
        "α = 0.086, ground anemometer: the power law")
    assert doc["estimator"]["line_shear"]["exponent"] == 0.0856


def test_provenance_states_where_the_filter_was_restarted(tmp_path: Path, estimate_file: Path,
                                                           lidar_file: Path) -> None:
    summary_path = estimate_file.with_suffix(".json")
    summary = json.loads(summary_path.read_text())
    summary["restarts"] = [
        {"lost": "2024-06-01T12:06:38.9+00:00", "dropped_from": "2024-06-01T12:06:28.9+00:00",
         "restarted": "2024-06-01T12:06:48.9+00:00"},
        {"lost": "2024-06-01T12:29:50+00:00", "dropped_from": "2024-06-01T12:29:40+00:00",
         "restarted": None}]
    summary_path.write_text(json.dumps(summary))
    build_report(estimate_file, [lidar_file], json=tmp_path / "k.json")
    doc = json.loads((tmp_path / "k.json").read_text())
    assert doc["provenance"]["filter restarts"] == (
        "2: lost the kite, no estimate 12:06:28 – 12:06:48, 12:29:40 – the end UTC")


def test_provenance_has_no_restart_row_for_a_run_that_kept_the_kite(
        tmp_path: Path, estimate_file: Path, lidar_file: Path) -> None:
    build_report(estimate_file, [lidar_file], json=tmp_path / "k.json")
    doc = json.loads((tmp_path / "k.json").read_text())
    assert "filter restarts" not in doc["provenance"]


def test_provenance_states_how_the_estimate_fits_each_sensor(tmp_path: Path,
                                                            estimate_file: Path,
                                                            lidar_file: Path) -> None:
    summary_path = estimate_file.with_suffix(".json")
    summary = json.loads(summary_path.read_text())
    summary["sensor_fit"] = {
        "tether_force": {"samples": 900, "residual_mean": 2.2, "residual_rms": 176.2,
                         "noise": 554.0, "rms_over_noise": 0.318, "robust_over_noise": 0.26,
                         "autocorrelation_1s": 0.2},
        "gps_position_x": {"samples": 900, "residual_mean": 0.0, "residual_rms": 0.44,
                           "noise": 3.0, "rms_over_noise": 0.148, "robust_over_noise": 0.11,
                           "autocorrelation_1s": None}}
    summary_path.write_text(json.dumps(summary))
    build_report(estimate_file, [lidar_file], json=tmp_path / "k.json",
                 html=tmp_path / "k.html")
    doc = json.loads((tmp_path / "k.json").read_text())
    assert doc["provenance"]["sensor fit"] == (
        "residual RMS / the noise the filter assumed (1-s autocorrelation): "
        "tether_force 0.32 (+0.20), gps_position_x 0.15")
    assert doc["estimator"]["sensor_fit"]["tether_force"]["noise"] == 554.0
    assert "tether_force 0.32 (+0.20)" in (tmp_path / "k.html").read_text(encoding="utf-8")


def test_provenance_states_where_the_tether_angles_came_from(tmp_path: Path,
                                                            estimate_file: Path,
                                                            lidar_file: Path) -> None:
    summary_path = estimate_file.with_suffix(".json")
    summary = json.loads(summary_path.read_text())
    summary["angle_model"] = "chord"
    summary["angle_source"] = {"from": "log metadata", "source": "kite-gps"}
    summary_path.write_text(json.dumps(summary))
    build_report(estimate_file, [lidar_file], json=tmp_path / "k.json")
    doc = json.loads((tmp_path / "k.json").read_text())
    assert doc["provenance"]["tether angles"] == (
        "chord model; source kite-gps (from log metadata)")
