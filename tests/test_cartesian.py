"""CartesianDMPPlus: position DMP+ plus an orientation DMP, the error rotation (default) or the quaternion DMP of Ude et al."""

import numpy as np
import pytest

from dmpplus import DMPError, quaternion as quat
from dmpplus.cartesian import DEFAULT_FORMULATION, CartesianDMPPlus, select_n_kernels_cartesian
from dmpplus.cartesian_state import FORMULATIONS
from dmpplus.trajectories import minimum_jerk_profile
from _shapes import pose_demo


demo = pose_demo


#: the behaviour every orientation DMP shares, run for each
each_formulation = pytest.mark.parametrize("formulation", FORMULATIONS)


def rot_rms(q_ref, q):
    return float(np.sqrt(np.mean(quat.angle_between(q_ref, q) ** 2)))


def test_quaternion_log_exp_round_trip():
    r = np.random.default_rng(0).normal(size=(50, 3))
    r *= (np.linspace(1e-9, 3.1, 50) / np.linalg.norm(r, axis=1))[:, None]
    assert np.max(np.abs(quat.log(quat.exp(r)) - r)) < 1e-12
    assert np.allclose(quat.log(-quat.exp(r)), r, atol=1e-12)  # q and -q are the same rotation


@each_formulation
def test_reproduces_poses_with_unit_quaternions(formulation):
    t, poses = demo()
    model = CartesianDMPPlus(30, formulation=formulation).fit(t, poses)
    y = model.rollout()
    assert y.shape == poses.shape
    assert np.max(np.abs(np.linalg.norm(y[:, 3:], axis=1) - 1.0)) < 1e-12
    assert rot_rms(poses[:, 3:], y[:, 3:]) < 1e-4
    assert np.sqrt(np.mean((y[:, :3] - poses[:, :3]) ** 2)) < 1e-5


@each_formulation
def test_error_falls_with_kernels_and_global_fit_is_tighter(formulation):
    t, poses = demo()
    errs = [rot_rms(poses[:, 3:], CartesianDMPPlus(n, formulation=formulation).fit(t, poses).rollout()[:, 3:])
            for n in (10, 20, 30)]
    assert errs[0] > errs[1] > errs[2]
    glob = rot_rms(poses[:, 3:], CartesianDMPPlus(10, fit="global", formulation=formulation).fit(t, poses).rollout()[:, 3:])
    assert glob < errs[0]


@each_formulation
def test_sign_flips_in_the_demonstration_do_not_matter(formulation):
    t, poses = demo()
    flipped = poses.copy()
    flipped[::7, 3:] *= -1.0
    a = CartesianDMPPlus(20, formulation=formulation).fit(t, poses).rollout()
    b = CartesianDMPPlus(20, formulation=formulation).fit(t, flipped).rollout()
    assert np.max(quat.angle_between(a[:, 3:], b[:, 3:])) < 1e-12


@each_formulation
def test_new_goal_orientation_is_reached(formulation):
    t, poses = demo()
    model = CartesianDMPPlus(20, formulation=formulation).fit(t, poses)
    goal = poses[-1].copy()
    goal[:3] += [0.05, -0.02, 0.01]
    goal[3:] = quat.exp(np.array([0.5, 0.2, 1.0]))
    y = model.rollout(goal=goal)
    assert quat.angle_between(y[-1, 3:], goal[3:]) < 1e-3
    assert np.linalg.norm(y[-1, :3] - goal[:3]) < 1e-3
    longer = model.rollout(np.linspace(0.0, 1.5, 751), duration=1.0, goal=goal)
    assert quat.angle_between(longer[-1, 3:], goal[3:]) < 5e-5


@each_formulation
def test_temporal_scaling_keeps_the_path(formulation):
    t, poses = demo()
    model = CartesianDMPPlus(30, formulation=formulation).fit(t, poses)
    slow = model.rollout(np.linspace(0.0, 2.0, 1001), duration=2.0)
    assert rot_rms(poses[:, 3:], slow[::2, 3:]) < 2e-3
    np.testing.assert_allclose(model.rollout(duration=2.0), slow[::2], atol=1e-12)  # the whole movement, over 2 s


@each_formulation
def test_update_changes_only_touched_kernels(formulation):
    t, poses = demo()
    model = CartesianDMPPlus(20, formulation=formulation).fit(t, poses)
    k = slice(200, 301)
    seg = poses[k].copy()
    bump = np.sin(np.linspace(0, np.pi, seg.shape[0])) ** 2
    seg[:, 3:] = quat.multiply(quat.exp(np.column_stack([0.15 * bump, 0 * bump, 0 * bump])), seg[:, 3:])
    seg[:, 0] += 0.01 * bump
    new = model.update(t[k], seg)
    touched = new.updated_kernels
    assert 0 < touched.size < model.n_kernels
    others = np.setdiff1d(np.arange(model.n_kernels), touched)
    for a, b in ((model.orientation_weights, new.orientation_weights), (model.orientation_biases, new.orientation_biases),
                 (model.position.weights, new.position.weights), (model.position.biases, new.position.biases)):
        assert np.array_equal(a[others], b[others])
        assert not np.array_equal(a[touched], b[touched])
    y = new.rollout()
    before = rot_rms(model.rollout()[k, 3:], seg[:, 3:])
    after = rot_rms(y[k, 3:], seg[:, 3:])
    assert after < 0.2 * before
    # before the first touched kernel's window opens, the movement is undisturbed
    i = touched[0]
    x_open = model.position.centers[i] + model.position.theta[i]
    k_open = int(np.searchsorted(-model.position.phase(t - t[0]), -x_open))
    assert k_open > 50
    assert rot_rms(y[:k_open, 3:], model.rollout()[:k_open, 3:]) < 1e-12


@each_formulation
def test_update_at_the_end_moves_the_goal_orientation(formulation):
    t, poses = demo()
    model = CartesianDMPPlus(20, formulation=formulation).fit(t, poses)
    seg = poses[400:].copy()
    ramp = minimum_jerk_profile(np.linspace(0, 1, seg.shape[0]))
    seg[:, 3:] = quat.multiply(quat.exp(np.column_stack([0.2 * ramp, 0 * ramp, 0 * ramp])), seg[:, 3:])
    new = model.update(t[400:], seg)
    y = new.rollout()
    assert quat.angle_between(new.goal[3:], seg[-1, 3:]) < 1e-12
    assert quat.angle_between(y[-1, 3:], seg[-1, 3:]) < 5e-3
    assert rot_rms(y[:300, 3:], model.rollout()[:300, 3:]) < 1e-9


@each_formulation
def test_save_load_round_trip_is_bit_identical(tmp_path, formulation):
    t, poses = demo()
    model = CartesianDMPPlus(12, fit="global", formulation=formulation).fit(t, poses)
    path = tmp_path / "pose.json"
    model.save(path)
    back = CartesianDMPPlus.load(path)
    assert np.array_equal(model.rollout(), back.rollout())
    path.write_text(path.read_text().replace('"q_goal": [', '"q_goal": [9, '))
    with pytest.raises(DMPError, match="corrupted"):
        CartesianDMPPlus.load(path)


def test_select_n_kernels_cartesian():
    t, poses = demo()
    sel = select_n_kernels_cartesian(t, poses, phi=1e-8, phi_rad2=1e-6, n_max=40)
    assert sel.position_mse < 1e-8 and sel.orientation_mse_rad2 < 1e-6
    smaller = sel.tried[sel.n_kernels - 1]
    assert smaller[0] >= 1e-8 or smaller[1] >= 1e-6


@pytest.mark.parametrize(
    "poses, match",
    [(np.zeros((5, 7)), "non-zero quaternions"), (np.ones((5, 6)), r"shape \(P, 7\)"), (np.ones((4, 7)), "one pose per time")],
)
def test_bad_input_is_refused(poses, match):
    with pytest.raises(DMPError, match=match):
        CartesianDMPPlus(5).fit(np.linspace(0, 1, 5), poses)


def test_bad_goal_and_unfitted_use_are_refused():
    with pytest.raises(DMPError, match="fitted"):
        CartesianDMPPlus(5).rollout()
    t, poses = demo(101)
    model = CartesianDMPPlus(5).fit(t, poses)
    with pytest.raises(DMPError, match="7 numbers"):
        model.rollout(goal=[1.0, 0.0, 0.0, 1.0])
    with pytest.raises(DMPError, match="unexpected keyword argument 'phi'"):  # both parts share one kernel layout
        model.update(t[10:30], poses[10:30], phi=1e-3)


def test_bench_section_beats_movement_primitives_at_equal_n():
    """experiments.bench's Cartesian section: same data, same N; orientation error below mp's CartesianDMP."""
    from _heap import frozen_heap
    from experiments import bench

    with frozen_heap():
        sec = bench.run_cartesian(bench.CARTESIAN_QUICK, 1)
    rows = {r["method"]: r for r in sec["rows"]}
    assert {"dmpplus_cartesian_lwr", "dmpplus_cartesian_global", "dmpplus_cartesian_ude_lwr",
            "dmpplus_cartesian_ude_global"} <= set(rows)
    for r in rows.values():
        assert r["max_unit_norm_error"] < 1e-12
    if "movement_primitives_cartesian" in rows:  # at N = 20 each of our fits beats the peer on orientation
        peer = rows["movement_primitives_cartesian"]["orientation_rms_rad"]
        for name in ("lwr", "global", "ude_lwr", "ude_global"):
            assert rows[f"dmpplus_cartesian_{name}"]["orientation_rms_rad"] < peer
    assert "## Cartesian poses" in "\n".join(bench.render_cartesian(sec))


def test_generic_select_n_kernels_takes_the_cartesian_kind():
    from dmpplus import CartesianDMPPlus as Exported, select_n_kernels

    t, poses = demo()
    sel = select_n_kernels(t, poses, 1e-8, kind=Exported, phi_rad2=1e-6, n_max=40)
    assert isinstance(sel.model, CartesianDMPPlus)
    assert sel.position_mse < 1e-8 and sel.orientation_mse_rad2 < 1e-6


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=3, max_size=3),
       st.lists(st.floats(-3.0, 3.0, allow_nan=False), min_size=3, max_size=3))
def test_quaternion_products_and_logs_agree(a, b):
    p, q = quat.exp(np.array(a)), quat.exp(np.array(b))
    pq = quat.multiply(p, q)
    assert abs(np.linalg.norm(pq) - 1.0) < 1e-12
    # the angle between p and p*q is the angle of q
    assert quat.angle_between(p, quat.multiply(q, p)) == pytest.approx(quat.angle_between(np.array([1.0, 0, 0, 0]), q), abs=1e-9)
    assert np.allclose(quat.multiply(pq, quat.conjugate(q)), p, atol=1e-12)


def test_dmpplus_load_reads_a_cartesian_file_and_dmpplus_load_names_the_right_class(tmp_path):
    import dmpplus
    from dmpplus import DMPPlus

    t = np.linspace(0.0, 1.0, 201)
    ang = 0.5 * np.pi * (10 * t**3 - 15 * t**4 + 6 * t**5)
    poses = np.column_stack([0.1 * t, 0.05 * t, np.zeros_like(t), np.cos(ang / 2), np.zeros_like(t), np.zeros_like(t), np.sin(ang / 2)])
    m = dmpplus.CartesianDMPPlus(15).fit(t, poses)
    m.save(tmp_path / "c.json")
    back = dmpplus.load(tmp_path / "c.json")
    assert isinstance(back, dmpplus.CartesianDMPPlus)
    assert np.array_equal(back.rollout(), m.rollout())
    with pytest.raises(dmpplus.DMPError, match="CartesianDMPPlus.load"):
        DMPPlus.load(tmp_path / "c.json")


# ------------------------------------------------------------------ the closed-loop stepper
@each_formulation
def test_cartesian_stepper_follows_the_rollout_and_couples_orientation(formulation):
    t, poses = demo()
    model = CartesianDMPPlus(20, formulation=formulation).fit(t, poses)
    ref = model.rollout()
    st = model.stepper()
    h = t[1] - t[0]
    path = np.array([st.step(h) for _ in range(t.size - 1)])
    np.testing.assert_allclose(path[:, :3], ref[1:, :3], atol=1e-9)
    assert rot_rms(ref[1:, 3:], path[:, 3:]) < 1e-9
    # an angular acceleration about z turns the orientation, and not the position
    pushed = model.stepper()
    for _ in range(100):
        y = pushed.step(h, [0.0, 0.0, 0.0, 0.0, 0.0, 5.0])
    np.testing.assert_allclose(y[:3], path[99, :3], atol=1e-12)
    assert rot_rms(path[99:100, 3:], y[None, 3:]) > 1e-3


def test_cartesian_stepper_takes_a_measured_pose():
    t, poses = demo()
    model = CartesianDMPPlus(20).fit(t, poses)
    st = model.stepper()
    st.step(0.3)
    measured = poses[250]
    y = st.step(1e-3, y=measured, yd=np.zeros(6))
    np.testing.assert_allclose(y[:3], measured[:3], atol=1e-5)
    assert rot_rms(measured[None, 3:], y[None, 3:]) < 1e-5
    with pytest.raises(AttributeError):
        st.y = measured


# ------------------------------------------------------------------ formulations, files, via-points
BASELINES = __import__("pathlib").Path(__file__).parent / "baselines"


@pytest.mark.parametrize("name", ["fitted", "updated"])
def test_a_version_1_file_loads_as_the_quaternion_dmp_it_holds(name):
    """Files of format version 1 (no formulation field) hold Ude's DMP and play as the code that wrote them."""
    import json

    path = BASELINES / ("cartesian_v1.json" if name == "fitted" else "cartesian_v1_updated.json")
    assert json.loads(path.read_text())["version"] == 1
    model = CartesianDMPPlus.load(path)
    assert model.formulation == "ude"
    ref = json.loads((BASELINES / "cartesian_v1_rollouts.json").read_text())  # the rollouts of the code that wrote them
    grid = np.array(ref["t"])
    np.testing.assert_allclose(model.rollout(grid), np.array(ref[name]), rtol=0, atol=1e-12)
    if name == "fitted":
        goal = np.r_[0.1, 0.2, 0.0, quat.exp(np.array([0.2, 0.1, 0.9]))]
        np.testing.assert_allclose(model.rollout(grid, goal=goal), np.array(ref["new_goal"]), rtol=0, atol=1e-12)


def test_a_model_made_without_a_formulation_runs_the_default_and_its_file_names_it(tmp_path):
    import json

    t, poses = demo(101)
    model = CartesianDMPPlus(8).fit(t, poses)
    assert model.formulation == DEFAULT_FORMULATION == "error"
    model.save(tmp_path / "pose.json")
    assert json.loads((tmp_path / "pose.json").read_text())["formulation"] == DEFAULT_FORMULATION
    explicit = CartesianDMPPlus(8, formulation=DEFAULT_FORMULATION).fit(t, poses)
    assert np.array_equal(model.rollout(), explicit.rollout())


@pytest.mark.parametrize("formulation", ["error", "ude"])
def test_a_file_names_its_formulation_and_round_trips_bit_identically(tmp_path, formulation):
    import json

    t, poses = demo()
    model = CartesianDMPPlus(12, formulation=formulation).fit(t, poses)
    new = model.update(t[300:], poses[300:] + np.r_[0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0])
    for m in (model, new):
        m.save(tmp_path / "pose.json")
        data = json.loads((tmp_path / "pose.json").read_text())
        assert data["version"] == 2 and data["formulation"] == formulation
        back = CartesianDMPPlus.load(tmp_path / "pose.json")
        assert back.get_params() == m.get_params()
        grid = np.linspace(0.0, 1.4, 23)
        assert np.array_equal(back.rollout(grid), m.rollout(grid)) and np.array_equal(back.rollout(), m.rollout())
    data["formulation"] = "quaternion"
    (tmp_path / "bad.json").write_text(json.dumps(data))
    with pytest.raises(DMPError, match="formulation"):
        CartesianDMPPlus.load(tmp_path / "bad.json")


def _random_vector(rng, lo, hi):
    """A vector of length uniform in [lo, hi) along a random direction."""
    length, d = rng.uniform(lo, hi), rng.normal(size=3)
    return length * d / np.linalg.norm(d)


def _random_turns(count, n_samples=500, seed=0):
    """Turns of 0.8-1.6 rad about random axes with two wobbles, about a random offset: ``(t, poses)`` each."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n_samples)
    s, bump = minimum_jerk_profile(t), np.sin(np.pi * t) ** 2
    for _ in range(count):
        c0 = 0.5 * rng.normal(size=3)
        turn, w1, w2 = (_random_vector(rng, lo, hi) for lo, hi in ((0.8, 1.6), (0.1, 0.4), (0.0, 0.3)))
        rv = c0 + np.outer(s, turn) + np.outer(bump, w1) + np.outer(bump * np.sin(2 * np.pi * t), w2)
        yield t, np.hstack([np.zeros((n_samples, 3)), quat.exp(rv)])


@pytest.mark.parametrize("fit", ["lwr", "global"])
def test_the_two_orientation_dmps_reproduce_random_turns_within_a_few_per_cent_of_each_other(fit):
    """The global fits within a few per cent; with LWR the default's end correction makes "error" the tighter."""
    ratios = []
    for t, poses in _random_turns(8):
        err = {f: rot_rms(poses[:, 3:], CartesianDMPPlus(20, fit=fit, formulation=f).fit(t, poses).rollout()[:, 3:])
               for f in FORMULATIONS}
        ratios.append(err["error"] / err["ude"])
    assert (0.75 if fit == "lwr" else 0.9) < min(ratios) and max(ratios) < 1.06
    if fit == "lwr":  # the default's LWR is the tighter on most turns
        assert np.median(ratios) < 1.0


def test_an_error_file_whose_start_is_not_its_quaternion_is_refused(tmp_path):
    import json

    t, poses = demo(101)
    CartesianDMPPlus(10, formulation="error").fit(t, poses).save(tmp_path / "e.json")
    data = json.loads((tmp_path / "e.json").read_text())
    data["orientation"]["state"]["start"][0] += 0.1
    (tmp_path / "e.json").write_text(json.dumps(data))
    with pytest.raises(DMPError, match="error rotation of q_start"):
        CartesianDMPPlus.load(tmp_path / "e.json")


def test_the_error_formulation_reproduces_and_updates_like_the_quaternion_dmp():
    t, poses = demo()
    model = CartesianDMPPlus(20, formulation="error").fit(t, poses)
    assert rot_rms(poses[:, 3:], model.rollout()[:, 3:]) < 2e-4
    seg = poses[400:].copy()
    ramp = minimum_jerk_profile(np.linspace(0, 1, seg.shape[0]))
    seg[:, 3:] = quat.multiply(quat.exp(np.column_stack([0.2 * ramp, 0 * ramp, 0 * ramp])), seg[:, 3:])
    new = model.update(t[400:], seg)
    others = np.setdiff1d(np.arange(20), new.updated_kernels)
    assert np.array_equal(new.orientation_weights[others], model.orientation_weights[others])
    assert quat.angle_between(new.goal[3:], seg[-1, 3:]) < 1e-12
    y = new.rollout()
    assert quat.angle_between(y[-1, 3:], seg[-1, 3:]) < 5e-3
    assert rot_rms(y[:300, 3:], model.rollout()[:300, 3:]) < 1e-9


def test_a_via_point_pose_is_passed_through_and_changes_only_local_kernels():
    t, poses = demo()
    model = CartesianDMPPlus(20, formulation="error").fit(t, poses)
    target = poses[250].copy()
    target[:3] += [0.01, -0.005, 0.0]
    target[3:] = quat.multiply(quat.exp(np.array([0.0, 0.05, 0.0])), target[3:])
    new = model.via_point(0.5, target)
    y = new.rollout(np.array([0.0, 0.5]))[1]
    assert np.max(np.abs(y[:3] - target[:3])) < 1e-9 and quat.angle_between(y[3:], target[3:]) < 1e-9
    touched = new.updated_kernels
    assert 0 < touched.size < 20
    others = np.setdiff1d(np.arange(20), touched)
    assert np.array_equal(new.orientation_weights[others], model.orientation_weights[others])
    assert np.array_equal(new.position.weights[others], model.position.weights[others])
    two = model.via_point([0.3, 0.7], np.vstack([poses[150], target]))
    np.testing.assert_allclose(two.rollout(np.array([0.0, 0.3, 0.7]))[2, :3], target[:3], atol=1e-9)
    with pytest.raises(DMPError, match="formulation='error'"):
        CartesianDMPPlus(20, formulation="ude").fit(t, poses).via_point(0.5, target)
    with pytest.raises(DMPError, match="one pose per via-point time"):
        model.via_point([0.3, 0.7], target)
