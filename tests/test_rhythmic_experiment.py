"""End to end: python -m experiments.rhythmic on the simulated iiwa (the rhythmic production claims)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dmpplus import RhythmicDMPPlus, load


@pytest.fixture(scope="module")
def run_dir(rhythmic_run):
    """The folder of the shared ``python -m experiments.rhythmic --periods 4 2 --no-recording`` run (tests/conftest.py)."""
    pytest.importorskip("mujoco")
    return rhythmic_run.out


def test_repeated_drawing_is_constant_and_in_contact(run_dir):
    m = json.loads((run_dir / "metrics.json").read_text())
    assert m["period_estimated_s"] == pytest.approx(m["period_true_s"], rel=2e-3)
    assert m["contact_fraction"] >= 0.99
    assert m["drawn_spread_before"] <= 0.10 and m["drawn_spread_after"] <= 0.10
    per = m["drawn_per_period"]
    assert len(per) == 6 and all(p["rms_mm"] < 0.5 for p in per[1:])


def test_correction_changes_only_touched_kernels_and_matches_a_refit(run_dir):
    m = json.loads((run_dir / "metrics.json").read_text())
    u = m["update"]
    assert u["untouched_bit_identical"]
    assert 0 < len(u["updated_kernels"]) < m["n_kernels"]
    assert u["update_over_refit"] <= 1.15
    assert u["cycle_mse_m2"] < 0.2 * u["uncorrected_cycle_mse_m2"]  # the correction did correct
    before, after = load(run_dir / "model.json"), RhythmicDMPPlus.load(run_dir / "model_updated.json")
    other = np.setdiff1d(np.arange(m["n_kernels"]), after.updated_kernels)
    assert np.array_equal(before.weights[other], after.weights[other])
    assert np.array_equal(before.biases[other], after.biases[other])


def test_outputs_are_written(run_dir):
    assert {"metrics.json", "paths.npz", "model.json", "model_updated.json", "fig_rhythmic.png"} <= {
        p.name for p in run_dir.iterdir()}
    paths = np.load(run_dir / "paths.npz")
    assert paths["commanded"].shape[1] == 2 and np.all(np.isfinite(paths["drawn"]))


def test_bad_arguments_are_refused(tmp_path):
    from experiments.rhythmic import main

    assert main(["--out", str(tmp_path / "x"), "--periods", "1", "1", "--quiet"]) == 2
    assert main(["--out", str(tmp_path / "y"), "--seed", "-1", "--quiet"]) == 2
