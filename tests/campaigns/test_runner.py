"""Campaign runs on a LocalCluster: the goal campaign, resumption, the results dataset.

Flights are small (20 Hz sensors, 3 or 22 minutes) and clusters have 1–2 workers, so the
module runs in about a minute on two shared cores. Times are never asserted here (the
benchmark measures them); what is asserted is what was computed and what was reused.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest

from kitewind.campaigns import load_campaign, run_campaign


@pytest.fixture(scope="module")
def goal_run(goal_folder, tmp_path_factory):
    """The issue's goal campaign: 4 simulated flights and 1 broken log, 2 workers."""
    out = tmp_path_factory.mktemp("goal-out") / "out"
    seen = []
    result = run_campaign(load_campaign(goal_folder), str(out), workers=2,
                          progress=lambda done, total: seen.append((done, total)))
    return result, out, seen


def test_goal_four_ok_one_failed_named(goal_run):
    result, out, seen = goal_run
    status = {f["name"]: f["status"] for f in result.flights}
    assert status == {"broken": "failed", "flight-01": "ok", "flight-02": "ok",
                      "flight-03": "ok", "flight-04": "ok"}
    assert result.exit_code == 1
    (bad,) = result.failed
    assert bad["name"] == "broken" and bad["reason"].startswith("FormatError:")
    assert "broken.mcap" in bad["reason"] and "\n" not in bad["reason"]
    assert seen[-1] == (5, 5)  # one progress step per flight


def test_goal_pooled_kpis_over_all_windows(goal_run):
    result, out, _ = goal_run
    doc = json.loads((out / "kpis.json").read_text())
    per_flight_valid = sum(f["windows"]["valid"] for f in result.flights
                           if f["status"] == "ok")
    assert per_flight_valid >= 4
    assert doc["windows"]["valid"] == per_flight_valid == result.report["windows"]["valid"]
    at_kite = next(k for k in doc["kpis"] if k["match"] == "at_kite_height"
                   and k["height"] == "all")
    windows = pd.read_csv(out / "windows.csv")
    used = windows[windows["valid"] & windows["lidar_in_range"]]
    assert at_kite["speed_n"] == len(used) >= 4
    assert set(used["flight"]) == {"flight-01", "flight-02", "flight-03", "flight-04"}
    assert abs(at_kite["speed_bias"]) < 1.0  # the estimate follows the simulated lidar
    per_height = pd.read_csv(out / "windows_per_height.csv")
    assert {"flight", "height", "valid"} <= set(per_height.columns)
    assert doc["kpis_by_speed_bin"] and doc["availability"]
    assert {f["name"] for f in doc["flights"]} == set(windows["flight"]) | {"broken"}
    for name in ("report.html", "report.pdf"):
        assert (out / name).stat().st_size > 10_000
    html = (out / "report.html").read_text()
    for heading in ("Flights", "KPIs per lidar wind-speed bin",
                    "Data availability per flight and height", "Flights not in the"):
        assert heading in html
    # report v2's honest grading over the windows of all flights: 4 short flights are few
    assert doc["windows"]["min_windows_for_grade"] == 18
    assert doc["grade"] == "insufficient data" and "18 needed" in doc["grade_reason"]
    assert result.report["grade"] == doc["grade"]
    # provenance: every pooled log and every lidar file with its SHA-256
    roles = {i["role"]: i["sha256"] for i in doc["inputs"]}
    for f in result.flights:
        if f["status"] == "ok":
            assert roles[f"flight log ({f['name']})"] == f["log"]["sha256"]
            assert f["log"]["sha256"] in html
    assert sum(r == "lidar" for r in (i["role"] for i in doc["inputs"])) == 4
    assert doc["provenance"]["command line"].startswith("Python API")
    assert {r["flight"] for r in doc["availability_by_flight"]} == set(windows["flight"])


def test_goal_campaign_json(goal_run, goal_folder):
    from kitewind.campaigns.storage import sha256

    result, out, _ = goal_run
    doc = json.loads((out / "campaign.json").read_text())
    assert doc["run"]["cluster"] == "local" and doc["run"]["workers"] == 2
    assert doc["run"]["scheduler"].startswith("tcp://") and doc["run"]["complete"]
    assert doc["summary"] == {"flights": 5, "ok": 4, "failed": 1, "skipped": 0,
                              "computed": 5, "reused": 0}
    for f in doc["flights"]:
        assert f["log"]["sha256"] == sha256(f["log"]["path"])[0]
        assert f["timings"]["total_s"] > 0
    ok = [f for f in doc["flights"] if f["status"] == "ok"]
    for f in ok:
        assert len(f["lidar"]) == 1 and f["lidar"][0]["path"].endswith(f["name"] + ".sta")
        assert f["worker"].startswith("tcp://") and f["attempts"] == 1
        assert f["peak_rss_mb"] > 0
    assert {e["path"] for e in doc["lidar"]} == {str(p) for p in
                                                  (goal_folder / "lidar").glob("*.sta")}
    assert all(len(e["flights"]) == 1 for e in doc["lidar"])


def test_results_dataset_reads_with_pandas_pyarrow_and_dask(goal_run):
    import dask.dataframe as dd
    import pyarrow.dataset as ds

    _, out, _ = goal_run
    root = out / "results"
    assert sorted(p.name for p in root.iterdir()) == [f"flight=flight-0{i}" for i in
                                                      range(1, 5)]
    frame = pd.read_parquet(root)
    assert set(frame["flight"].astype(str)) == {f"flight-0{i}" for i in range(1, 5)}
    assert {"time", "wind_speed", "wind_direction", "height", "converged"} <= set(
        frame.columns)
    one = pd.read_parquet(root, filters=[("flight", "==", "flight-02")])
    assert len(one) == (frame["flight"] == "flight-02").sum()
    table = ds.dataset(root, format="parquet", partitioning="hive").to_table()
    assert table.num_rows == len(frame)
    lazy = dd.read_parquet(str(root))
    assert len(lazy) == len(frame)
    assert math.isclose(float(lazy["wind_speed"].mean().compute()),
                        float(frame["wind_speed"].mean()))


def test_rerun_recomputes_nothing(goal_run, goal_folder):
    result, out, _ = goal_run
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()
              and p.name != "campaign.json"}
    again = run_campaign(load_campaign(goal_folder), str(out), workers=2)
    doc = again.document
    assert doc["run"]["cluster"] is None  # no cluster was even started
    assert doc["summary"]["computed"] == 0 and doc["summary"]["reused"] == 5
    assert {f["name"]: f["status"] for f in again.flights} == {
        "broken": "failed", **{f"flight-0{i}": "skipped" for i in range(1, 5)}}
    assert again.exit_code == 1  # the broken log is still broken
    assert again.report["reused"] and again.report["windows"] == result.report["windows"]
    after = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()
             and p.name != "campaign.json"}
    assert after == before  # nothing rewritten


@pytest.fixture(scope="module")
def cluster():
    """One warm single-worker cluster, used through ``scheduler=`` (the external path)."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                      dashboard_address=None) as local:
        yield {"scheduler": local.scheduler_address}


def test_resumes_only_what_changed(tiny_folder, tmp_path, tiny_base, cluster):
    """A changed log, a changed setting and a new lidar file each recompute one flight."""
    from campaign_flights import write_flight

    out = str(tmp_path / "out")
    first = run_campaign(load_campaign(tiny_folder), out, report=False, **cluster)
    assert first.document["run"]["cluster"] == "external"
    assert first.document["run"]["workers"] == 1
    assert [f["status"] for f in first.flights] == ["ok"] * 3 and first.exit_code == 0
    # a changed log (same name, other content)
    write_flight(tiny_base, tiny_folder, "flight-02", offset=pd.Timedelta(days=1, minutes=5),
                 lidar=False)
    # a changed setting of one flight, through the campaign file
    (tiny_folder / "campaign.yaml").write_text(
        "flights:\n  - flight-01.mcap\n  - flight-02.mcap\n"
        "  - {log: flight-03.mcap, setup: airborne}\n")
    second = run_campaign(load_campaign(tiny_folder / "campaign.yaml"), out,
                          report=False, **cluster)
    computed = sorted(f["name"] for f in second.flights if not f["reused"])
    assert computed == ["flight-02", "flight-03"]
    assert {f["status"] for f in second.flights} == {"ok", "skipped"}  # nothing failed
    assert second.document["summary"]["computed"] == 2
    assert {f["name"]: f["settings"]["setup"] for f in second.flights}["flight-03"] == \
        "airborne"
    # a new lidar file overlapping flight-01 only
    lidar = tiny_folder / "lidar"
    new = lidar / "extra.sta"
    new.write_bytes((lidar / "flight-01.sta").read_bytes().replace(b"WLS7-SIM", b"WLS7-NEW"))
    third = run_campaign(load_campaign(tiny_folder / "campaign.yaml"), out,
                          report=False, **cluster)
    assert sorted(f["name"] for f in third.flights if not f["reused"]) == ["flight-01"]
    f1 = next(f for f in third.flights if f["name"] == "flight-01")
    assert sorted(Path(x["path"]).name for x in f1["lidar"]) == ["extra.sta",
                                                                 "flight-01.sta"]
    # a flight removed from the campaign leaves the dataset
    (tiny_folder / "campaign.yaml").write_text(
        "flights: [flight-01.mcap, {log: flight-03.mcap, setup: airborne}]\n")
    fourth = run_campaign(load_campaign(tiny_folder / "campaign.yaml"), out,
                          report=False, **cluster)
    assert fourth.document["summary"]["computed"] == 0
    assert sorted(p.name for p in (Path(out) / "results").iterdir()) == [
        "flight=flight-01", "flight=flight-03"]


def test_a_change_of_the_estimators_code_recomputes_every_flight(tiny_folder, tmp_path,
                                                                 cluster, monkeypatch):
    """The keys hold the source of the code that made the results, not only the version."""
    from kitewind.campaigns import store

    out = str(tmp_path / "out")
    first = run_campaign(load_campaign(tiny_folder), out, report=False, **cluster)
    assert first.document["summary"]["computed"] == 3
    same = run_campaign(load_campaign(tiny_folder), out, report=False, **cluster)
    assert same.document["summary"]["computed"] == 0
    # the estimator's code as an edited checkout or an upgrade would have it
    real = store.code_digest
    monkeypatch.setattr(store, "code_digest",
                        lambda parts: "edited" if parts == store.ESTIMATE_CODE else real(parts))
    changed = run_campaign(load_campaign(tiny_folder), out, report=False, **cluster)
    assert changed.document["summary"]["computed"] == 3
    assert {f["status"] for f in changed.flights} == {"ok"}
    again = run_campaign(load_campaign(tiny_folder), out, report=False, **cluster)
    assert again.document["summary"]["computed"] == 0


def test_the_code_digest_covers_the_estimators_sources():
    from kitewind.campaigns import store

    a = store.code_digest(store.ESTIMATE_CODE)
    assert len(a) == 64 and a == store.code_digest(store.ESTIMATE_CODE)
    assert a != store.code_digest(store.ESTIMATE_CODE[:-1])  # each part counts
    assert store.code_digest(store.COMPARE_CODE) != a
    with pytest.raises(FileNotFoundError, match="no-such-part"):
        store.code_digest(("no-such-part",))


def test_fsspec_urls(tiny_folder, tmp_path, cluster):
    """FOLDER and OUT as file:// URLs; the dataset reads back through the URL too."""
    out = f"file://{tmp_path}/url-out"
    result = run_campaign(load_campaign(f"file://{tiny_folder}"), out, **cluster)
    assert result.exit_code == 0 and result.count("ok") == 3
    frame = pd.read_parquet(f"{out}/results")
    assert set(frame["flight"].astype(str)) == {"flight-01", "flight-02", "flight-03"}
    assert (tmp_path / "url-out" / "report.html").exists()
    doc = json.loads((tmp_path / "url-out" / "campaign.json").read_text())
    assert doc["campaign"]["source"] == str(tiny_folder)


def test_campaign_without_lidar_pools_the_wind_at_altitude(tmp_path, tiny_base, cluster):
    """No lidar file anywhere: the flights are pooled into report v2's no-lidar report."""
    from campaign_flights import write_flight

    folder = tmp_path / "no-lidar"
    for k in range(2):
        write_flight(tiny_base, folder, f"flight-{k + 1:02d}", offset=pd.Timedelta(days=k),
                     lidar=False)
    out = tmp_path / "out"
    result = run_campaign(load_campaign(folder, min_windows=3), str(out), **cluster)
    assert result.exit_code == 0 and result.report["grade"] == "n/a"
    doc = json.loads((out / "kpis.json").read_text())
    assert doc["lidar"] is None and doc["campaign"]["pooled"] == ["flight-01", "flight-02"]
    assert doc["settings"]["min_windows"] == 3
    html = (out / "report.html").read_text()
    assert "no lidar to compare with" in html and "Flights" in html
    assert "KPIs per lidar wind-speed bin" not in html


def test_a_flight_task_lets_go_of_its_log_before_the_filter(tiny_base, monkeypatch):
    # a worker reads each log and hands it to the estimator, which lets go of it once the
    # filter clock's streams are built (a worker's memory; docs/performance.md)
    import dataclasses
    import warnings
    import weakref

    import kitewind.estimation.estimator as estimator
    from kitewind.campaigns import _tasks
    from kitewind.campaigns.spec import FlightSpec

    log = dataclasses.replace(tiny_base.sim.log)
    alive = weakref.ref(log)
    seen, run = [], estimator._run

    def running(*args, **kwargs):
        seen.append(alive() is not None)
        return run(*args, **kwargs)

    monkeypatch.setattr(estimator, "_run", running)
    logs = [log]
    del log
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = _tasks._estimate(logs, FlightSpec(name="f", log="unused.mcap", rate=20.0))
    assert seen == [False] and logs == []
    assert result.filter_mean is None  # the campaign keeps the smoothed table only
