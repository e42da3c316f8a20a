"""The new API (issue 12/13 modules) as a new user meets it: bad and edge input gives DMPError, results are right.

Each case here was a raw exception, a non-finite or a silently wrong result before the fix that
came with it (see the final report of the libqa branch).
"""

import json

import numpy as np
import pytest

from dmpplus import DMPError, DMPPlus, figure_eight, quaternion as quat
from dmpplus.cartesian import CartesianDMPPlus, select_n_kernels_cartesian
from dmpplus.trajectories import minimum_jerk_profile


def poses(n=201, turn=np.pi / 2):
    t = np.linspace(0.0, 1.0, n)
    s = minimum_jerk_profile(t)
    pos = np.column_stack([0.3 * s, 0.1 * np.sin(np.pi * t) ** 2, 0.2 + 0.05 * s])
    bump = np.sin(np.pi * t) ** 2
    rv = np.column_stack([0.3 * bump, 0.2 * bump * np.sin(2 * np.pi * t), turn * s])
    return t, np.hstack([pos, quat.exp(rv)])


@pytest.fixture(scope="module")
def cart():
    t, p = poses()
    return t, p, CartesianDMPPlus(15).fit(t, p)


# ---------------------------------------------------------------------------- Cartesian
def test_cartesian_rollout_is_one_movement_on_any_grid(cart):
    t, _, m = cart
    ref = m.rollout()
    for grid, step in ((np.linspace(0, 1, 11), 20), (np.linspace(0, 1, 1001)[::1], None)):
        y = m.rollout(grid)
        if step is None:
            y, r = y[::5], ref
        else:
            r = ref[::step]
        assert np.max(quat.angle_between(r[:, 3:], y[:, 3:])) < 1e-12  # was 0.19 rad on the 11-sample grid
        assert np.max(np.abs(r[:, :3] - y[:, :3])) < 1e-12
    odd = np.sort(np.r_[0.0, 1.0, np.random.default_rng(0).uniform(0, 1, 40)])
    y = m.rollout(odd)
    dense = m.rollout(np.linspace(0, 1, 20001))
    k = np.rint(odd * 20000).astype(int)
    assert np.max(quat.angle_between(dense[k, 3:], y[:, 3:])) < 1e-3  # the same function between nodes
    assert np.max(np.abs(np.linalg.norm(y[:, 3:], axis=1) - 1.0)) < 1e-12


def test_cartesian_new_goal_is_reached_on_a_coarse_grid(cart):
    _, _, m = cart
    g = np.r_[0.1, 0.2, 0.3, quat.exp(np.array([0.0, 1.0, 0.5]))]
    fine = m.rollout(np.linspace(0, 2, 401), goal=g, duration=1.0)
    coarse = m.rollout(np.linspace(0, 2, 5), goal=g, duration=1.0)
    for y in (fine, coarse):
        assert np.max(np.abs(y[-1, :3] - g[:3])) < 1e-6
        assert quat.angle_between(y[-1, 3:], g[3:]) < 1e-6
    g_flip = g.copy()
    g_flip[3:] *= -1  # the same orientation
    assert np.max(quat.angle_between(m.rollout(goal=g)[:, 3:], m.rollout(goal=g_flip)[:, 3:])) < 1e-12


@pytest.mark.parametrize("turn_deg", [200.0, 270.0])
def test_cartesian_turn_beyond_half_a_turn_is_refused(turn_deg):
    t, p = poses(turn=np.radians(turn_deg))  # was learned and reproduced 3.1 rad off at N = 20
    with pytest.raises(DMPError, match="more than pi"):
        CartesianDMPPlus(20).fit(t, p)
    t, p = poses(turn=np.radians(170.0))
    y = CartesianDMPPlus(20).fit(t, p).rollout()
    assert np.max(quat.angle_between(p[:, 3:], y[:, 3:])) < 1e-3


@pytest.mark.parametrize("call", [
    lambda m, t, p: m.rollout(max_step=0.001),
    lambda m, t, p: m.rollout(t, p[-1]),
    lambda m, t, p: m.fit(t, p, period=1.0),
    lambda m, t, p: m.fit(t),
    lambda m, t, p: m.update(t[50:80], p[50:80], foo=1),
    lambda m, t, p: CartesianDMPPlus.load(None),
    lambda m, t, p: select_n_kernels_cartesian(t, p, 1e-3, 1e-3, foo=1),
])
def test_cartesian_misuse_is_a_dmp_error(cart, call):
    t, p, m = cart
    with pytest.raises(DMPError):
        call(m.copy(), t, p)


def _corrupt(tmp_path, model, mutate):
    path = tmp_path / "c.json"
    model.save(path)
    data = json.loads(path.read_text())
    mutate(data)
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize("mutate", [
    lambda d: d["quaternions"].__setitem__("q_goal", "abcd"),
    lambda d: d["quaternions"].__setitem__("q_goal", [True, False, False, False]),
    lambda d: d["quaternions"].__setitem__("q_goal", [1, 0, 0]),
    lambda d: d.__setitem__("quaternions", None),
    lambda d: d.__setitem__("version", True),
    lambda d: d.__setitem__("version", 1.0),
    lambda d: d.__setitem__("extra", 1),
    lambda d: d.__setitem__("orientation", d["position"]),
    lambda d: d["orientation"]["params"].__setitem__("alpha_z", 10.0),
    lambda d: d["orientation"]["state"].__setitem__("t0", 3.0),
    lambda d: d.pop("orientation"),
])
def test_cartesian_corrupted_files_are_refused(tmp_path, cart, mutate):
    path = _corrupt(tmp_path, cart[2], mutate)
    with pytest.raises(DMPError, match="CartesianDMPPlus|orientation|position"):
        CartesianDMPPlus.load(path)


def test_cartesian_deeply_nested_file_is_refused(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text("[" * 100000 + "]" * 100000)  # was a RecursionError
    with pytest.raises(DMPError, match="nested"):
        CartesianDMPPlus.load(path)


def test_cartesian_round_trip_of_an_updated_model_is_bit_identical(tmp_path, cart):
    t, p, m = cart
    new = m.update(t[150:], p[150:] + np.r_[0.01, 0, 0, 0, 0, 0, 0])
    new.save(tmp_path / "u.json")
    back = CartesianDMPPlus.load(tmp_path / "u.json")
    grid = np.linspace(0, 1.5, 17)
    assert np.array_equal(back.rollout(), new.rollout())
    assert np.array_equal(back.rollout(grid, duration=1.0), new.rollout(grid, duration=1.0))
    assert np.array_equal(back.updated_kernels, new.updated_kernels)


# ---------------------------------------------------------------------------- coupling, via-points, parameters
from dmpplus.coupling import ModulationObstacle, PotentialFieldObstacle, SteeringObstacle, clearance  # noqa: E402
from dmpplus.parameters import kernels_active_between, parameter_indices  # noqa: E402


@pytest.fixture(scope="module")
def eight():
    t = np.linspace(0.0, 10.0, 501)
    y = figure_eight(t)
    return t, y, DMPPlus(20).fit(t, y)


@pytest.mark.parametrize("call", [
    lambda m, y: m.rollout(coupling=5),  # was TypeError: 'int' object is not iterable
    lambda m, y: m.rollout(coupling=lambda p, v: "ab"),  # was ValueError
    lambda m, y: m.rollout(coupling=lambda p, v: np.array([1e-3j, 0.0])),  # was accepted, imaginary part dropped
    lambda m, y: m.rollout(coupling=lambda p, v: np.zeros(3)),
    lambda m, y: SteeringObstacle([0.0, 0.0], foo=1),  # was TypeError
    lambda m, y: ModulationObstacle([0.0, 0.0]),  # was TypeError (radius missing)
    lambda m, y: SteeringObstacle([0.0, 0.0])([np.nan, 1.0], [1.0, 0.0]),  # was a NaN result
    lambda m, y: SteeringObstacle([0.0, 0.0])("ab", [1.0, 0.0]),  # was ValueError
    lambda m, y: ModulationObstacle([0.0, 0.0], 0.1).distance([0.0, 0.0, 0.0]),  # was a broadcast ValueError
    lambda m, y: ModulationObstacle([0.0, 0.0], 0.1).distance([np.nan, 0.0]),  # was NaN
    lambda m, y: clearance(np.zeros((0, 2)), ModulationObstacle([0.0, 0.0], 0.1)),  # was ValueError
    lambda m, y: clearance(y, None),  # was AttributeError
    lambda m, y: m.via_point(3.0, [0.0, 0.0], foo=1),  # was TypeError
])
def test_coupling_and_via_point_misuse_is_a_dmp_error(eight, call):
    _, y, m = eight
    with pytest.raises(DMPError):
        call(m, y)


def test_modulation_keeps_the_margin_on_any_grid(eight):
    t, y, m = eight
    ob = ModulationObstacle(y[150], 0.015, margin=0.003)  # an obstacle on the learned path
    fine = m.rollout(coupling=ob)
    assert clearance(fine, ob) >= 0.003
    coarse = m.rollout(np.linspace(0.0, 10.0, 51), coupling=ob)
    assert np.max(np.abs(coarse - fine[::10])) < 1e-12
    field = PotentialFieldObstacle(y[150], 0.015, lam=0.001)
    assert clearance(m.rollout(coupling=field), field) > 0.0


def test_via_points_within_one_step_are_refused(eight):
    _, _, m = eight
    # was met exactly by changing the movement elsewhere by 16 m
    with pytest.raises(DMPError, match="at least one model step"):
        m.via_point([3.0, 3.0001], [[0.0, 0.0], [0.01, 0.0]])
    new = m.via_point([3.0, 3.02], [[0.0, 0.0], [0.01, 0.0]])
    at = new.rollout(np.array([0.0, 3.0, 3.02]), duration=10.0)[1:]
    assert np.max(np.abs(at - [[0.0, 0.0], [0.01, 0.0]])) < 1e-12


@pytest.mark.parametrize("when", [0.0, -1.0, 10.5])
def test_via_point_at_the_start_or_outside_is_refused(eight, when):
    with pytest.raises(DMPError, match="via-point times"):
        eight[2].via_point(when, [0.0, 0.0])


def test_via_point_at_the_end_passes_through(eight):
    _, _, m = eight
    new = m.via_point(10.0, [0.01, 0.0])
    assert np.max(np.abs(new.rollout()[-1] - [0.01, 0.0])) < 1e-12


def test_kernels_active_in_a_window_leave_the_movement_before_their_windows_unchanged(eight):
    t, _, m = eight
    ks = kernels_active_between(m, 5.0, 6.0)
    vec = m.parameters
    vec[parameter_indices(m, ks)] += 0.1
    changed = np.abs(m.with_parameters(vec).rollout() - m.rollout()).max(axis=1) > 0
    x_first = min(float(np.max(m.centers[ks] + m.theta[ks])), 1.0)
    t_first = -np.log(x_first) / m.alpha_x * m.duration  # where the earliest of their windows opens
    assert not np.any(changed[t < t_first - 0.02])
    assert np.any(changed)


@pytest.mark.parametrize("vec", [np.zeros(79), np.zeros((1, 80)), np.full(80, np.nan), np.zeros(80, complex), np.ones(80, bool), "a"])
def test_parameter_vectors_of_the_wrong_kind_are_refused(eight, vec):
    with pytest.raises(DMPError, match="vec"):
        eight[2].with_parameters(vec)
