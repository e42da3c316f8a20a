"""python -m experiments.coupling: the drawn ink keeps its clearance from the no-ink zone on the simulated iiwa."""

import json

import pytest

from experiments import coupling


@pytest.fixture(scope="module")
def run_dir(coupling_run):
    """The folder of the shared ``python -m experiments.coupling --out DIR --quiet`` run (tests/conftest.py)."""
    return coupling_run.out


@pytest.fixture(scope="module")
def metrics(run_dir):
    data = json.loads((run_dir / "metrics.json").read_text())
    assert (run_dir / "coupling.png").stat().st_size > 10_000 and (run_dir / "paths.npz").exists()
    return data


def test_the_pen_force_legend_sits_before_the_curves(run_dir):
    """Rerun draws the legend in a corner of the plot: at the default corner it covered the force's first second."""
    pytest.importorskip("rerun")
    from rerun.chunk import RrdReader

    from experiments.recording.layout import LEGEND_BASE_PX, LEGEND_CHAR_PX

    reader = RrdReader(run_dir / "coupling.rrd")
    first = min(rb.column("time").cast("int64").to_numpy().min() * 1e-9 for rb in
                (c.to_record_batch() for c in reader.stream() if not c.is_static) if "time" in rb.schema.names)
    (bp,) = reader.blueprints()
    props: dict[str, dict] = {}
    for chunk in reader.stream(store=bp):
        parts = str(chunk.entity_path).strip("/").split("/")
        if len(parts) >= 2 and parts[0] == "view":
            rb = chunk.to_record_batch()
            for name in (n for n in rb.schema.names if ":" in n):
                values = rb.column(name).to_pylist()
                if values and values[-1] is not None:
                    props.setdefault(parts[1], {})[name] = values[-1][0]
    (force,) = [v for v in props.values() if v.get("ViewBlueprint:class_identifier") == "TimeSeries"]
    assert force["PlotLegend:corner"] == 1 and force["PlotLegend:visible"] is True  # top left
    start, end = (force["TimeAxis:view_range"][k] * 1e-9 for k in ("start", "end"))
    legend_px = LEGEND_BASE_PX + LEGEND_CHAR_PX * max(len(m) for m in coupling.METHODS)
    assert (first - start) / (end - start) >= legend_px / 520.0  # the view's plot width the layout assumes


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
