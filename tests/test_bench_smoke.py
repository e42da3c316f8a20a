"""Smoke test of ``python -m experiments.bench --quick`` (well under 20 s)."""
from __future__ import annotations

import json

import numpy as np
import pytest

import runio
from _heap import frozen_heap

from experiments import bench, peers


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "out"
    with frozen_heap():  # the bench's gc.collect() calls walk its own objects, as in its own process
        report = bench.run(out, repeats=2, quick=True, progress=False)
    return out, report


def test_files_and_json_structure(quick_report):
    out, report = quick_report
    assert (out / "bench.md").read_text().startswith("# DMP benchmark")
    data = json.loads((out / "bench.json").read_text())
    assert data == report
    assert data["schema"] == bench.SCHEMA
    for key in ("config", "environment", "methods", "skipped", "results", "alignment_summary", "speed_ratios", "scale"):
        assert key in data
    assert data["config"]["quick"] is True
    assert data["config"]["repeats"] == 2
    kernels = data["config"]["kernels"]
    for name in ("dmpplus_lwr", "dmpplus_global", "dmp"):
        assert data["methods"][name]["available"]
        for n in kernels:
            row = bench.row_of(data["results"], name, n, 1)
            assert row is not None and "error" not in row, row
            assert row["fit_median_s"] > 0 and row["rollout_median_s"] > 0
            assert row["finite"]
            assert row["default_rollout_maxdiff"] < 1e-9  # rollout() == rollout(t) on the training grid
            a = row["alignment"]
            assert set(a["mse_by_shift"]) == {str(s) for s in range(-3, 4)}
            assert a["mse_by_shift"]["0"] == pytest.approx(row["mse"])
        d2 = bench.row_of(data["results"], name, data["config"]["d2_kernels"], 2)
        assert d2 is not None and "error" not in d2
    for name, info in data["skipped"].items():
        assert "pip install -e .[bench]" in info["reason"]
        assert not data["methods"][name]["available"]
    assert [s["method"] for s in data["scale"]] == bench.SCALE_METHODS
    for s in data["scale"]:
        assert "error" not in s, s
        assert s["peak_rss_mb"] > 0 and s["total_s"] > 0
        assert s["n_samples"] == data["config"]["scale"]["n_samples"]


def test_dmpplus_beats_dmp(quick_report):
    _, report = quick_report
    for n in report["config"]["kernels"]:
        plus = bench.row_of(report["results"], "dmpplus_lwr", n, 1)["mse"]
        classic = bench.row_of(report["results"], "dmp", n, 1)["mse"]
        assert plus < classic, (n, plus, classic)


def test_our_rollouts_are_time_aligned(quick_report):
    _, report = quick_report
    for name in ("dmpplus_lwr", "dmpplus_global", "dmp"):
        for n in report["config"]["kernels"]:
            assert not bench.row_of(report["results"], name, n, 1)["alignment"]["shifted"], (name, n)
        assert report["alignment_summary"][name]["verdict"] == "aligned"


def test_movement_primitives_rows(quick_report):
    pytest.importorskip("movement_primitives")
    _, report = quick_report
    assert report["methods"]["movement_primitives"]["available"]
    for n in report["config"]["kernels"]:
        row = bench.row_of(report["results"], "movement_primitives", n, 1)
        assert row is not None and "error" not in row, row
    assert any(r["peer"] == "movement_primitives" and r["n_dims"] == 2 for r in report["speed_ratios"])
    # movement_primitives 0.9.1 leads the demonstration by one sample (visible once N >= 10)
    summ = report["alignment_summary"]["movement_primitives"]
    assert summ["shifts"] == [-1] * len(summ["flagged_kernels"]) and 10 in summ["flagged_kernels"]


def test_pydmps_rows(quick_report):
    pytest.importorskip("pydmps")
    _, report = quick_report
    for name in ("pydmps", "pydmps@dt=0.01"):
        for n in report["config"]["kernels"]:
            row = bench.row_of(report["results"], name, n, 1)
            assert row is not None and "error" not in row, row


def test_alignment_detects_a_lead():
    t = np.linspace(0.0, 1.0, 200)
    y = np.sin(3 * t)
    lead = np.append(y[1:], y[-1])  # output one sample early
    a = bench.alignment(y, lead)
    assert a["best_shift"] == -1 and a["shifted"]
    a0 = bench.alignment(y, y)
    assert a0["best_shift"] == 0 and not a0["shifted"]


def test_refuses_non_empty_out(tmp_path):
    (tmp_path / "keep.txt").write_text("x")
    with pytest.raises(runio.RunError, match="not empty"):
        bench.run(tmp_path, quick=True, progress=False)
    assert (tmp_path / "keep.txt").read_text() == "x"


def test_missing_peers_are_skipped(tmp_path, monkeypatch):
    for mod in ("movement_primitives", "movement_primitives.dmp", "pydmps", "pydmps.dmp_discrete"):
        monkeypatch.setitem(__import__("sys").modules, mod, None)  # makes the import fail
    adapters = peers.peer_adapters()
    assert adapters and not any(a.available for a in adapters)
    assert all(peers.PIP_HINT in a.skip_reason for a in adapters)
    monkeypatch.setattr(bench.study, "QUICK", {**bench.QUICK, "kernels": [10]})
    with frozen_heap():
        report = bench.run(tmp_path / "out", repeats=1, quick=True, scale=False, progress=False)  # which rows, not times
    assert set(report["skipped"]) == {a.name for a in adapters}
    assert {r["method"] for r in report["results"]} == {"dmpplus_lwr", "dmpplus_global", "dmp"}
    assert report["speed_ratios"] == [] and report["scale"] == []
    assert "Skipped peers" in (tmp_path / "out" / "bench.md").read_text()
