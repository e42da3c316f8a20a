"""The update study (experiments/update_study.py), run quick: Algorithm 1's claims, case by case."""

import json

import pytest

from experiments import update_study

METHODS = ("update", "update_lsq", "update_paper", "batch_dmpplus", "batch_dmp")


@pytest.fixture(scope="module")
def study(update_study_run):
    """The shared ``python -m experiments.update_study --out DIR --quick --no-progress`` run (tests/conftest.py)."""
    out = update_study_run.out
    return out, json.loads((out / "update.json").read_text())


def test_study_writes_json_markdown_and_figure(study):
    out, res = study
    assert {"rows", "benchmark", "checks", "settings"} <= set(res)
    assert len(res["rows"]) == 3 * 3 * 3  # (min jerk N=10, N=20, eight N=30) x 3 places x 3 fractions
    for row in res["rows"]:
        assert set(row["methods"]) == set(METHODS)
        for entry in row["methods"].values():
            assert entry["mse"] >= 0 and entry["time_s"] > 0 and entry["kernels_relearned"] >= 1
    assert {(r["movement"], r["n_kernels"]) for r in res["rows"]} == {
        ("min_jerk", 10), ("min_jerk", 20), ("figure_eight", 30)
    }
    bench = res["benchmark"]["single_thread"]
    assert bench["update_warm_s"] > 0 and bench["full_refit_s"] > 0 and bench["changed_outside"] == 0
    assert (out / "update.png").stat().st_size > 20_000
    assert "Cost benchmark" in (out / "update.md").read_text()


def test_untouched_kernels_keep_their_parameters_in_every_case(study):
    _, res = study
    for row in res["rows"]:
        for name in ("update", "update_lsq", "update_paper"):
            entry = row["methods"][name]
            assert entry["changed_outside"]["total"] == 0, (row["movement"], row["location"], row["fraction"], name)
            assert entry["changed_outside"]["array_equal"]
            assert 0 < entry["kernels_relearned"] < row["n_kernels"]
    assert res["checks"]["changed_outside_total"] == 0


def test_update_is_as_accurate_as_batch_dmpplus_and_beats_dmp_everywhere(study):
    """Inside, at the start and at the end: the default update is within 10 % of batch DMP+ (or below)."""
    _, res = study
    for row in res["rows"]:
        m = row["methods"]
        key = (row["movement"], row["n_kernels"], row["location"], row["fraction"])
        assert m["update"]["mse"] <= 1.1 * m["batch_dmpplus"]["mse"], key
        assert m["update"]["mse"] < m["batch_dmp"]["mse"], key


def test_modifications_start_and_end_at_rest():
    import numpy as np

    for mv in update_study.movements():
        t, y = mv["t"], mv["y"]
        for loc in update_study.LOCATIONS:
            y_mod, mask, _ = update_study.modified_trajectory(t, y, 0.25, loc)
            vel = np.diff(y_mod, axis=0) / (t[1] - t[0])
            scale = np.abs(vel).max()
            assert np.abs(vel[0]).max() < 1e-3 * scale and np.abs(vel[-1]).max() < 1e-3 * scale, loc
            assert np.any(y_mod != y) and np.array_equal(y_mod[~mask], y[~mask])
