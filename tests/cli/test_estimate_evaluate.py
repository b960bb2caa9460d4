"""CLI: kitewind estimate and kitewind evaluate on a simulated log."""

from __future__ import annotations

import json
import warnings

import pandas as pd
from typer.testing import CliRunner

from kitewind.cli.main import app
from kitewind.data_formats import write_mcap


def test_estimate_then_evaluate(tmp_path, pointmass_flight):
    log_path = tmp_path / "flight.mcap"
    truth_path = tmp_path / "truth.parquet"
    write_mcap(pointmass_flight.log.between(pointmass_flight.log.start,
                                            pointmass_flight.log.start + pd.Timedelta("5min")),
               log_path)
    pointmass_flight.truth.reset_index().to_parquet(truth_path)
    runner = CliRunner()
    out = tmp_path / "est.parquet"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = runner.invoke(app, ["estimate", str(log_path), "-o", str(out), "--setup", "gps",
                                  "--rate", "20"])
    assert res.exit_code == 0, res.output
    printed = json.loads(res.stdout)
    assert printed["setup"] == "gps"
    assert out.exists() and out.with_suffix(".json").exists()
    res = runner.invoke(app, ["evaluate", str(out), "--truth", str(truth_path), "--json"])
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["wind_speed_mean"]["rmse"] is not None
    res = runner.invoke(app, ["evaluate", str(out), "--truth", str(truth_path)])
    assert res.exit_code == 0 and "wind speed" in res.stdout


def test_estimate_bad_input_is_one_line(tmp_path):
    bad = tmp_path / "nothing.csv"
    bad.write_text("just,some\n1,2\n")
    res = CliRunner().invoke(app, ["estimate", str(bad), "-o", str(tmp_path / "o.parquet")])
    assert res.exit_code == 1
    assert res.stderr.count("\n") == 1 and "error" in res.stderr
    res = CliRunner().invoke(app, ["evaluate", str(tmp_path / "missing.parquet"), "--truth",
                                   str(bad)])
    assert res.exit_code == 1


def test_estimate_checks_the_output_folder_first(tmp_path):
    res = CliRunner().invoke(app, ["estimate", str(tmp_path / "whatever.mcap"), "-o",
                                   str(tmp_path / "no" / "such" / "dir" / "x.parquet")])
    assert res.exit_code == 1
    assert "output folder does not exist" in res.stderr
