"""The closed-loop stepper (dmpplus.stepper): feedback couplings, measured states, reset, stability.

The first three tests reproduce the setups of movement_primitives' test_coupling_1d_to_1d_pos,
test_coupling_3d_to_3d_pos (test/test_coupling.py) and test_set_current_time (test/test_dmp.py).
"""

import numpy as np
import pytest

from dmpplus import DMP, DMPError, DMPPlus, RhythmicDMPPlus, minimum_jerk

#: A PD spring holding a distance between two dimensions: natural frequency 1000 rad/s, critically damped.
OMEGA = 1000.0


class DistanceSpring:
    """Acceleration-level coupling: the follower dimensions keep ``distance`` from the leader ones."""

    level = "acceleration"

    def __init__(self, leader, follower, distance, omega=OMEGA):
        self.leader, self.follower = np.asarray(leader), np.asarray(follower)
        self.distance, self.omega = np.asarray(distance, dtype=float), omega

    def __call__(self, y, yd):
        e = y[self.follower] - y[self.leader] - self.distance
        ed = yd[self.follower] - yd[self.leader]
        out = np.zeros_like(y)
        out[self.follower] = -(self.omega**2) * e - 2.0 * self.omega * ed
        return out


#: A step well inside the spring's explicit-Euler stability limit (2 / OMEGA = 2 ms): no substeps. The
#: distances held do not depend on it below that (measured: the 1-D mean within 3e-7 and 1.1e-6 of 0.5,
#: relative, the 3-D medians within 1.6e-4, alike at 0.1 and 0.25 ms).
SMALL_DT = 2.5e-4


def _run(stepper, dt, duration, coupling):
    n = int(round(duration / dt))
    return np.array([stepper.step(dt, coupling) for _ in range(n)])


@pytest.mark.parametrize("kind", [DMP, DMPPlus])
def test_coupling_1d_to_1d_pos(kind):
    t = np.linspace(0.0, 2.0, 101)  # trained at 0.02 s
    y = np.column_stack([np.cos(2.5 * np.pi * t), 0.5 + np.cos(1.5 * np.pi * t)])
    m = kind(30).fit(t, y)
    spring = DistanceSpring([1], [0], [-0.5])  # y[1] - y[0] = 0.5: dimension 0 follows
    path = _run(m.stepper(), SMALL_DT, 2.0, spring)
    assert np.all(np.isfinite(path))
    assert np.mean(path[:, 1] - path[:, 0]) == pytest.approx(0.5, rel=1e-3)


def test_coupling_3d_to_3d_pos():
    t = np.linspace(0.0, 1.0, 101)
    y = np.column_stack([np.cos(np.pi * t), np.sin(np.pi * t), np.sin(2 * np.pi * t),
                         np.cos(np.pi * t), np.sin(np.pi * t), 0.5 + np.sin(2 * np.pi * t)])
    m = DMPPlus(10).fit(t, y)
    wanted = np.array([0.1, 0.5, 1.0])
    spring = DistanceSpring([0, 1, 2], [3, 4, 5], wanted)
    path = _run(m.stepper(), SMALL_DT, 1.0, spring)
    got = np.median(path[:, 3:] - path[:, :3], axis=0)
    np.testing.assert_allclose(got, wanted, rtol=0.1)


def test_set_current_time():
    t = np.linspace(0.0, 1.0, 21)  # dt = 0.05
    m = DMP(6).fit(t, minimum_jerk(t))
    rng = np.random.RandomState(0)
    m = m.with_parameters(200.0 * rng.randn(m.parameters.size))
    st = m.stepper()
    st.reset(t=0.5, y=[0.0], yd=[0.0])  # the middle of the movement, from rest elsewhere
    assert st.t == 0.5
    for _ in range(13):
        y = st.step(0.05)
    assert abs(1.0 - y[0]) < 1e-2


def test_a_fed_back_measured_state_is_followed(grid):
    m = DMPPlus(10).fit(grid, minimum_jerk(grid))
    st = m.stepper()
    st.step(0.3)
    measured = st.y + 0.1
    v = st.velocity
    y = st.step(1e-3, y=measured, yd=v)
    np.testing.assert_allclose(y, measured + 1e-3 * v, atol=1e-5)
    # the next steps continue from there and still reach the goal
    for _ in range(200):
        y = st.step(0.01)
    np.testing.assert_allclose(y, m.goal, atol=1e-3)


def test_a_step_beyond_the_coupled_stability_limit_is_subdivided():
    t = np.linspace(0.0, 2.0, 101)
    y = np.column_stack([np.cos(2.5 * np.pi * t), 0.5 + np.cos(1.5 * np.pi * t)])
    m = DMPPlus(30).fit(t, y)
    # at the model's own step (20 ms) explicit Euler of a 1000 rad/s spring diverges unless subdivided
    path = _run(m.stepper(), 0.02, 2.0, DistanceSpring([1], [0], [-0.5]))
    assert np.all(np.isfinite(path))
    np.testing.assert_allclose(path[:, 1] - path[:, 0], 0.5, atol=1e-3)


def test_a_step_that_cannot_be_made_stable_is_refused_with_numbers(grid):
    m = DMPPlus(10).fit(grid, np.column_stack([minimum_jerk(grid), minimum_jerk(grid)]))
    st = m.stepper()
    st.step(0.1)
    before = st.y
    with pytest.raises(DMPError, match=r"unstable .* below .* s .* substeps"):
        st.step(0.5, DistanceSpring([1], [0], [0.0], omega=1e9))
    np.testing.assert_array_equal(st.y, before)  # the refused call changed nothing
    assert st.t == pytest.approx(0.1)


def test_state_is_read_only(grid):
    st = DMPPlus(10).fit(grid, minimum_jerk(grid)).stepper()
    for name in ("y", "velocity", "acceleration", "t"):
        with pytest.raises(AttributeError):
            setattr(st, name, 0.0)


def test_acceleration_is_that_of_eq_1(grid):
    m = DMPPlus(10).fit(grid, minimum_jerk(grid))
    st = m.stepper()
    st.step(0.4)
    h = 1e-4
    ys = m.rollout(np.array([0.4 - h, 0.4, 0.4 + h]))
    np.testing.assert_allclose(st.acceleration, (ys[0] - 2 * ys[1] + ys[2]) / h**2, rtol=2e-2)


def test_reset_starts_anywhere_on_the_movement(grid):
    m = DMPPlus(10).fit(grid, minimum_jerk(grid))
    st = m.stepper()
    for _ in range(30):
        st.step(0.01)
    y_open = st.y
    st.reset(t=0.3)
    np.testing.assert_allclose(st.y, y_open, atol=1e-12)
    st.reset()
    np.testing.assert_allclose(st.y, m.start)
    assert st.t == 0.0


def test_rhythmic_stepper_takes_the_measured_state():
    t = np.linspace(0.0, 2.0, 401)
    y = np.column_stack([np.sin(np.pi * t), np.sin(2 * np.pi * t)])
    m = RhythmicDMPPlus(20).fit(t, y, period=2.0)
    st = m.stepper()
    st.step(0.5)
    y1 = st.step(1e-3, y=[0.5, 0.5], yd=[0.0, 0.0])
    np.testing.assert_allclose(y1, [0.5, 0.5], atol=1e-6)  # from rest, one millisecond later
    st.reset(t=0.5)
    np.testing.assert_allclose(st.y, m.rollout(np.array([0.0, 0.5]))[-1], atol=1e-9)
