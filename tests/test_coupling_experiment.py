"""python -m experiments.coupling: the drawn ink keeps its clearance from the no-ink zone on the simulated iiwa."""

import json

import pytest

from experiments import coupling


@pytest.fixture(scope="module")
def metrics(tmp_path_factory):
    out = tmp_path_factory.mktemp("coupling") / "out"
    assert coupling.main(["--out", str(out), "--no-recording", "--quiet"]) == 0
    data = json.loads((out / "metrics.json").read_text())
    assert (out / "coupling.png").stat().st_size > 10_000 and (out / "paths.npz").exists()
    return data


def test_ink_keeps_its_clearance_on_the_robot(metrics):
    margin = metrics["config"]["margin_m"]
    assert metrics["ink_clearance_m"]["nominal"] < 0  # the learned eight goes through the zone
    assert metrics["commanded_clearance_m"]["avoiding (modulation, velocity level)"] >= margin
    assert metrics["ink_clearance_m"]["avoiding"] >= margin - 0.0005  # tracking error of computed torque
    assert metrics["ink_contact_fraction"]["avoiding"] == 1.0
    assert metrics["end_error_m"] < 0.005


def test_sphere_in_3d_is_kept_at_the_stated_distance(metrics):
    s3 = metrics["sphere_3d"]
    assert s3["clearance_m"]["nominal"] < 0
    assert s3["clearance_m"]["modulation"] >= s3["stated_distance_m"]
    assert s3["clearance_m"]["potential_field"] > 0 and s3["clearance_m"]["steering"] > 0


def test_bad_margin_is_refused(tmp_path, capsys):
    assert coupling.main(["--out", str(tmp_path / "o"), "--margin-mm", "-1", "--quiet"]) == 2
    assert "--margin-mm" in capsys.readouterr().err
