"""CI regression of the main job: the figure eight drawn by the simulated iiwa (learning -> adaptation -> production)."""

import json
from pathlib import Path

import numpy as np
import pytest

import runio
from experiments import figure_eight

BASELINE = json.loads((Path(__file__).parent / "baselines" / "figure_eight.json").read_text())
#: the same job on the ideal plant (python -m experiments.figure_eight --plant ideal ... --save-baseline)
BASELINE_IDEAL = json.loads((Path(__file__).parent / "baselines" / "figure_eight_ideal.json").read_text())
#: A change that worsens any drawn-path MSE by more than this factor fails CI.
WORSE_FACTOR = 1.2


@pytest.fixture(scope="module")
def run(figure_eight_run):
    """The shared main job (``figure_eight_run``: seed 0, realistic plant, with its recording): its folder and metrics."""
    return figure_eight_run.out, figure_eight_run.metrics


def test_the_progress_bar_counts_every_step_once(figure_eight_run):
    (bar,) = figure_eight_run.bars
    assert len(bar.steps) == bar.total == figure_eight.RUN_STEPS + 1, bar.steps
    assert bar.done == bar.total  # closed: the last step ended too


def test_the_error_sources_add_up_to_the_ink_error(run):
    """ink - demonstration = robot (ink - command) + learning (command - demonstration), per method."""
    out, m = run
    paths = np.load(out / "paths.npz")
    for name in figure_eight.METHODS:
        src = m["error_sources"][name]
        ink = figure_eight.ink_on_clock(paths["demo_t"], paths[f"{name}_drawn_t"], paths[f"{name}_drawn"])
        robot = ink - paths[f"{name}_rollout"]
        learning = paths[f"{name}_rollout"] - paths["adapted"]
        assert src["robot"]["rms_mm"] == pytest.approx(figure_eight.rms_mm(robot, 0 * robot))
        assert src["learning"]["rms_mm"] == pytest.approx(figure_eight.rms_mm(learning, 0 * learning))
        assert m["methods"][name]["drawn_rms_mm"] == pytest.approx(figure_eight.rms_mm(robot + learning, 0 * robot))
        assert src["robot"]["rms_without_offset_mm"] <= src["robot"]["rms_mm"]


def test_runs_with_the_baseline_settings(run):
    _, m = run
    assert m["config"] | {"record": False} == BASELINE["config"] | {"record": False}
    assert m["n_kernels"] == BASELINE["n_kernels"]


@pytest.mark.parametrize("method", figure_eight.METHODS)
def test_drawn_path_mse_does_not_regress(run, method):
    _, m = run
    got, base = m["methods"][method]["drawn_mse_m2"], BASELINE["drawn_mse_m2"][method]
    assert got <= WORSE_FACTOR * base, f"{method}: drawn MSE {got:.3g} m^2 vs baseline {base:.3g}"


def test_update_is_as_good_as_batch_dmpplus_and_both_beat_dmp_on_the_ink(run):
    _, m = run
    upd, plus, dmp = (m["methods"][k]["drawn_mse_m2"] for k in figure_eight.METHODS)
    assert upd <= 1.15 * plus
    assert upd <= 0.5 * dmp and plus <= 0.5 * dmp


def test_runs_on_the_realistic_plant_and_records_it(run):
    _, m = run
    plant = m["plant"]
    assert m["config"]["plant"] == "realistic" and plant["name"].startswith("realistic")
    assert plant["sim_gravcomp"] is False and plant["control_period_s"] == 0.001 and plant["loop_delay_steps"] >= 1
    assert min(plant["frictionloss_n_m"]) > 0 and min(plant["armature_kg_m2"]) > 0 and min(plant["damping_n_m_s"]) > 0


def test_ink_follows_the_adapted_demonstration(run):
    _, m = run
    assert m["methods"]["dmpplus_update"]["drawn_rms_mm"] <= 1.0
    for k in figure_eight.METHODS:
        assert m["methods"][k]["contact_fraction"] >= 0.99


def test_update_relearns_fewer_than_60_percent_of_kernels(run):
    _, m = run
    assert 0 < len(m["updated_kernels"]) < 0.6 * m["n_kernels"]
    assert 0.25 <= m["segment_fraction"] <= 0.5


def test_paths_are_on_the_movement_clock(run):
    out, _ = run
    p = np.load(out / "paths.npz")
    assert p["demo_t"][0] == 0.0 and np.allclose(np.diff(p["demo_t"]), 0.02)
    for k in figure_eight.METHODS:
        assert p[f"{k}_rollout"].shape == p["adapted"].shape
        inside = (p[f"{k}_drawn_t"] >= 0) & (p[f"{k}_drawn_t"] <= p["adapted_t"][-1])
        ink = np.column_stack([np.interp(p["adapted_t"], p[f"{k}_drawn_t"][inside], p[f"{k}_drawn"][inside, d]) for d in range(2)])
        # sample by sample, the ink is near the adapted demonstration (no time offset)
        assert np.sqrt(np.mean(np.sum((ink - p["adapted"]) ** 2, axis=1))) < 0.01


def test_outputs_exist(run):
    out, _ = run
    for name in ("metrics.json", "paths.npz", "fig4_demonstrations.png", "fig5_reproductions.png", "figure_eight.rrd"):
        assert (out / name).stat().st_size > 1000, name


def test_recording_holds_the_phases_and_entities(run):
    from experiments.recording import recording_entities

    out, _ = run
    entities = recording_entities(out / "figure_eight.rrd")
    paths = " ".join(entities)
    for needle in ("learning", "adaptation", "production/dmpplus_update", "production/dmp_batch", "demos", "forcing"):
        assert needle in paths, f"no entity under {needle!r} in {sorted(entities)[:20]}..."


def test_refuses_non_empty_out_and_leaves_no_metrics(tmp_path, capsys):
    (tmp_path / "other.txt").write_text("keep me")
    assert figure_eight.main(["--out", str(tmp_path), "--quiet", "--no-recording"]) == 2
    assert "not empty" in capsys.readouterr().err
    assert not (tmp_path / "metrics.json").exists()


def test_failed_phase_is_named(tmp_path, monkeypatch, capsys):
    import dmpplus

    def broken(*a, **k):
        raise RuntimeError("no kernels today")

    monkeypatch.setattr(figure_eight.study, "select_n_kernels", broken)
    assert figure_eight.main(["--out", str(tmp_path / "x"), "--quiet", "--no-recording"]) == 2
    err = capsys.readouterr().err
    assert "phase 'learning' failed" in err and "no kernels today" in err
    assert not (tmp_path / "x" / "metrics.json").exists()
    assert dmpplus.select_n_kernels is not broken


def test_a_failed_overwrite_keeps_the_older_set_whole(tmp_path, monkeypatch, figure_eight_replay):
    with runio.RunFolder(tmp_path) as older:
        for name in figure_eight.OUTPUTS:
            runio.write_text(older.path(name), "from an older run")
    manifest = (tmp_path / "run.json").read_text()

    def boom(*a, **k):
        raise OSError(28, "No space left on device", "paths.npz")

    monkeypatch.setattr(figure_eight.report, "write_npz", boom)
    assert figure_eight.main(["--out", str(tmp_path), "--overwrite", "--quiet", "--no-recording"]) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([*figure_eight.OUTPUTS, "run.json"])  # no debris
    assert all((tmp_path / n).read_text() == "from an older run" for n in figure_eight.OUTPUTS)
    assert (tmp_path / "run.json").read_text() == manifest


def test_failure_while_writing_is_one_line_naming_where_and_why(tmp_path, monkeypatch, capsys, figure_eight_replay):
    monkeypatch.setattr(figure_eight.report, "write_npz", lambda *a, **k: (_ for _ in ()).throw(OSError(28, "No space left on device", "x/paths.npz")))
    assert figure_eight.main(["--out", str(tmp_path / "y"), "--quiet", "--no-recording"]) == 1
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == "error: cannot write x/paths.npz: No space left on device (errno ENOSPC); nothing written"
    assert not (tmp_path / "y").exists()  # the run made the folder and leaves nothing


def test_ideal_plant_is_still_as_good_as_before():
    # what `--plant ideal --no-recording` measures and writes in metrics.json, without drawing its figures
    m = figure_eight.metrics_dict(figure_eight.run(figure_eight.Config(plant="ideal", record=False)), 0.0)
    assert m["plant"]["name"] == "ideal" and m["plant"]["sim_gravcomp"] is True
    for method, base in BASELINE_IDEAL["drawn_mse_m2"].items():
        got = m["methods"][method]["drawn_mse_m2"]
        assert got <= WORSE_FACTOR * base, f"ideal plant, {method}: drawn MSE {got:.3g} m^2 vs baseline {base:.3g}"
    upd, plus, dmp = (m["methods"][k]["drawn_mse_m2"] for k in figure_eight.METHODS)
    assert upd <= 1.15 * plus and plus <= 0.5 * dmp
