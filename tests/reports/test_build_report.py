"""End-to-end report building: HTML (self-contained, escaped), PDF, JSON, CSV, load_estimate."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pandas as pd
import pytest
from lidar_synthetic import synthetic_estimate, synthetic_profile

from kitewind.data_formats.lidar import write_lidar_csv
from kitewind.exceptions import FormatError
from kitewind.reports import build_report, load_estimate
from kitewind.reports.figures import REPORT_FIGURES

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
    assert html.count("data:image/png;base64,") == len(REPORT_FIGURES)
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
    assert len(re.findall(rb"/Type\s*/Page\b", pdf)) >= 5
    doc = json.loads((out / "k.json").read_text())
    assert doc["windows"]["valid"] == 18
    rows = {(r["match"], r["height"]): r for r in doc["kpis"]}
    assert rows[("at_kite_height", "all")]["speed_slope"] == pytest.approx(1.0)
    windows = pd.read_csv(out / "w.csv")
    assert len(windows) == 18 and {"coverage", "wind_speed", "lidar_wind_speed"} <= set(
        windows.columns
    )
    assert (out / "w_per_height.csv").exists()


def test_report_from_frame_without_summary_and_no_overlap(tmp_path: Path) -> None:
    profile = synthetic_profile()
    late = synthetic_profile(start="2024-06-01 00:00")
    est = synthetic_estimate(late)
    with pytest.warns(UserWarning, match="do not overlap"):
        result = build_report(est, profile, html=tmp_path / "r.html")
    assert result.grade == "n/a"
    assert "not enough valid" in (tmp_path / "r.html").read_text()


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
