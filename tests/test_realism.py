"""The realism ablation: one effect at a time, the dominant effect named, failures recorded."""

import json

import pytest

from experiments import realism


@pytest.mark.parametrize("effect", [e for e in realism.EFFECTS if e not in ("ideal", "realistic")])
def test_each_row_changes_only_its_effect(effect):
    from sim.plant import Plant

    ideal, real, plant = Plant(), Plant.preset("realistic"), realism.effect_plant(effect)
    fields = realism.EFFECTS[effect][1]
    for f in ("control_period_s", "armature_kg_m2", "frictionloss_n_m", "sim_gravcomp", "mass_error", "table_dz_m",
              "pen_friction", "loop_delay_steps", "encoder_noise_rad", "joint_offset_rad"):
        assert getattr(plant, f) == getattr(real if f in fields else ideal, f), f


def test_ablation_names_the_dominant_effect(tmp_path):
    argv = ["--out", str(tmp_path), "--effects", "ideal,kinematic_calibration,encoders", "--controllers", "impedance",
            "--no-pipeline", "--quiet"]
    assert realism.main(argv) == 0
    res = json.loads((tmp_path / "realism.json").read_text())
    t = {e: r["tracking"]["impedance"] for e, r in res["effects"].items()}
    assert all(v["status"] == "ok" and v["contact_fraction"] >= 0.99 for v in t.values())
    # measured: 0.06 mm without effects, 0.49 mm with the preset's calibration errors
    assert t["kinematic_calibration"]["drawn_rms_mm"] > 2 * t["ideal"]["drawn_rms_mm"]
    assert res["dominant"]["impedance"] == "kinematic_calibration"
    assert "kinematic_calibration" in (tmp_path / "realism.md").read_text()
    assert (tmp_path / "realism.png").stat().st_size > 10_000


def test_unknown_effect_is_refused(tmp_path, capsys):
    assert realism.main(["--out", str(tmp_path), "--effects", "gremlins"]) == 2
    assert "gremlins" in capsys.readouterr().err
