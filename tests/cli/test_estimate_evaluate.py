"""CLI: kitewind estimate and kitewind evaluate on a simulated log."""

from __future__ import annotations

import json
import warnings

import pandas as pd
from typer.testing import CliRunner

from kitewind.cli.main import app
from kitewind.data_formats import write_mcap


def _write_head(flight, minutes: int, path) -> None:
    """The first ``minutes`` of a simulated flight's log, as an MCAP file at ``path``."""
    log = flight.log
    write_mcap(log.between(log.start, log.start + pd.Timedelta(minutes=minutes)), path)


def _estimate(log_path, out, *options: str):
    """``kitewind estimate LOG -o OUT --rate 20 [options]``, its warnings silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return CliRunner().invoke(app, ["estimate", str(log_path), "-o", str(out),
                                        "--rate", "20", *options])


def test_estimate_then_evaluate(tmp_path, pointmass_flight):
    log_path = tmp_path / "flight.mcap"
    truth_path = tmp_path / "truth.parquet"
    _write_head(pointmass_flight, 5, log_path)
    pointmass_flight.truth.reset_index().to_parquet(truth_path)
    runner = CliRunner()
    out = tmp_path / "est.parquet"
    res = _estimate(log_path, out)
    assert res.exit_code == 0, res.output
    printed = json.loads(res.stdout)
    # the default setup is the richest the log has sensors for: this one has a GPS
    assert (printed["setup"], printed["setup_requested"]) == ("gps", "auto")
    assert out.exists() and out.with_suffix(".json").exists()
    # each channel's residual over its noise, printed; the file has the whole fit
    fit = json.loads(out.with_suffix(".json").read_text())["sensor_fit"]
    assert printed["sensor_fit_rms_over_noise"] == {
        k: round(v["rms_over_noise"], 2) for k, v in fit.items()}
    assert set(fit) == set(printed["measurements_used"])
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


def test_estimate_lets_go_of_the_log_before_the_filter(tmp_path, pointmass_flight,
                                                       monkeypatch):
    # the command reads the log and hands it over; once the filter clock's streams are
    # built nothing holds it, so a 10-hour log's memory is free for the filter
    # (docs/performance.md). It used to be held by the call's packed arguments.
    import weakref

    import kitewind.data_formats
    import kitewind.estimation.estimator as estimator

    log_path = tmp_path / "flight.mcap"
    _write_head(pointmass_flight, 3, log_path)
    refs, alive_at_filter = [], []
    read_log, run = kitewind.data_formats.read_log, estimator._run

    def reading(*args, **kwargs):
        log = read_log(*args, **kwargs)
        refs.append(weakref.ref(log))
        return log

    def running(*args, **kwargs):
        alive_at_filter.append(refs[0]() is not None)
        return run(*args, **kwargs)

    monkeypatch.setattr(kitewind.data_formats, "read_log", reading)
    monkeypatch.setattr(estimator, "_run", running)
    res = _estimate(log_path, tmp_path / "est.parquet")
    assert res.exit_code == 0, res.output
    assert alive_at_filter == [False]


def test_estimate_line_shear_option(tmp_path, pointmass_flight):
    res = CliRunner().invoke(app, ["estimate", str(tmp_path / "whatever.mcap"), "-o",
                                   str(tmp_path / "x.parquet"), "--line-shear", "steep"])
    assert res.exit_code == 1
    assert res.stderr.count("\n") == 1 and "--line-shear" in res.stderr
    log_path = tmp_path / "flight.mcap"
    _write_head(pointmass_flight, 3, log_path)
    res = _estimate(log_path, tmp_path / "est.parquet", "--no-smooth", "--line-shear", "0.2")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["line_shear"] == {"exponent": 0.2, "from": "given"}


def test_estimate_says_where_the_filter_lost_the_kite(tmp_path, pointmass_flight,
                                                      monkeypatch):
    from kitewind.estimation import estimator

    log_path = tmp_path / "flight.mcap"
    _write_head(pointmass_flight, 5, log_path)
    real = estimator._run
    calls = []

    def lose_once(*args, **kwargs):  # the first run loses the kite 200 s in (20 Hz)
        out = real(*args, **kwargs)
        calls.append(1)
        if len(calls) == 1:
            out["lost"] = 4000
        return out

    monkeypatch.setattr(estimator, "_run", lose_once)
    res = _estimate(log_path, tmp_path / "est.parquet")
    assert res.exit_code == 0, res.output
    (r,) = json.loads(res.stdout)["restarts"]
    assert r["restarted"] is not None
    assert res.stderr.count("warning: the filter lost the kite at") == 1
    assert r["dropped_from"] in res.stderr and r["restarted"] in res.stderr
