"""The quick variants of the paper's studies and the demo, end to end."""

from __future__ import annotations

import json
import math
import warnings

import pytest
from typer.testing import CliRunner

from kitewind.cli.main import app
from kitewind.studies.common import cycle_bounds


def test_cycle_bounds_finds_the_reel_out_starts():
    import numpy as np

    t = np.arange(0, 600, 0.1)
    length = 300 + 100 * np.sin(2 * np.pi * t / 120.0)  # minima at 90, 210, 330, 450, 570 s
    cycles = cycle_bounds(t, length)
    starts = [c[0] for c in cycles]
    assert len(cycles) == 4
    assert all(abs(s - e) < 3.0 for s, e in zip(starts, [90, 210, 330, 450], strict=True))


@pytest.fixture(scope="module")
def step_results(tmp_path_factory):
    from kitewind.studies.step import run_step_study

    out = tmp_path_factory.mktemp("step")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run_step_study(out, quick=True, workers=1, seed=0)
    return out, res


def test_step_study_quick_writes_results(step_results):
    out, res = step_results
    assert (out / "results.json").exists()
    assert (out / "step_errors.png").stat().st_size > 10_000
    data = json.loads((out / "results.json").read_text())
    assert set(data["setups"]) == {"ground", "airborne", "gps"}
    for setup, entry in data["setups"].items():
        for label in ("filter", "smoother"):
            rmse = entry[label]["wind_speed_rmse"]
            assert rmse is not None and math.isfinite(rmse), (setup, label)
    assert "speed < 0.5 m/s after step" in res["table_markdown"]


def test_limits_study_quick_cli(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = CliRunner().invoke(app, ["study", "limits", "-o", str(tmp_path), "--quick"])
    assert result.exit_code == 0, result.output
    data = json.loads((tmp_path / "results.json").read_text())
    assert [c["wind_speed"] for c in data["cases"]] == [6.0, 10.0]
    for case in data["cases"]:
        for setup in ("ground", "airborne", "gps"):
            e = case["setups"][setup]["smoother"]
            assert e["e_vel"] is not None and e["e_vel"] < 10.0
            assert e["e_w"] is not None and e["e_w"] < 5.0
    assert (tmp_path / "limit_accuracies.png").exists()


def test_demo_end_to_end(tmp_path):
    from kitewind.studies.demo import run_demo

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = run_demo(tmp_path, duration=1200.0, fidelity="point", seed=1)
    for key in ("log", "truth", "lidar", "estimate", "html", "pdf", "json", "csv"):
        assert res.files[key].exists(), key
    html = res.files["html"].read_text(encoding="utf-8")
    assert "kitewind demo" in html and "<img" in html
    h = res.headline
    assert h["lidar_windows"] >= 1
    assert math.isfinite(h["speed_bias_vs_lidar"]) and math.isfinite(h["direction_bias_vs_lidar"])
    assert res.files["pdf"].read_bytes()[:4] == b"%PDF"
