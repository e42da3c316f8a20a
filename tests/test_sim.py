"""Tests of the simulated iiwa drawing testbed (sim/): kinematics, IK, drawing, teaching, CLI."""

from __future__ import annotations



import json
import re
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim import DrawingRobot, IKError, PathError, SimError, TorqueLimitError, UnstableSimulationError
from sim.kinematics import ArmKinematics
from sim.paths import circle, figure_eight
from sim.scene import ROBOT_XML
from sim.teaching import HandModel, teach

SIM_DIR = Path(__file__).resolve().parent.parent / "sim"


@pytest.fixture(scope="module")
def robot() -> DrawingRobot:
    """The default robot: the main job's (the realistic plant, joint impedance)."""
    return DrawingRobot()


@pytest.fixture(scope="module")
def ideal() -> DrawingRobot:
    """The ideal plant, whose MuJoCo model is the controller's Pinocchio model exactly."""
    return DrawingRobot(plant="ideal")


@pytest.fixture(scope="module")
def ct_robot() -> DrawingRobot:
    return DrawingRobot(control="computed_torque")


@pytest.fixture(scope="module")
def eight_result(robot: DrawingRobot):
    return robot.draw(figure_eight(0.20, 0.10, 10.0, 50.0), rate_hz=50.0)


@pytest.fixture(scope="module")
def circle_result(robot: DrawingRobot):
    return robot.draw(circle(0.10, 8.0, 50.0), rate_hz=50.0)


def _world_T(pos: np.ndarray, mat: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.asarray(mat).reshape(3, 3)
    T[:3, 3] = pos
    return T


# -- one source of truth for the kinematics ------------------------------------------------------
def test_mujoco_and_pinocchio_agree_on_pen_tip_pose(ideal: DrawingRobot) -> None:
    robot = ideal
    rng = np.random.default_rng(0)
    m, d = robot.model, mujoco.MjData(robot.model)
    base_T_world = np.linalg.inv(robot.world_T_base)
    for q in rng.uniform(robot.kin.lower, robot.kin.upper, size=(50, 7)):
        d.qpos[:7] = q
        mujoco.mj_kinematics(m, d)
        s = robot.tip_nominal_site
        base_T_tip_mj = base_T_world @ _world_T(d.site_xpos[s], d.site_xmat[s])
        base_T_tip_pin = robot.kin.base_T_tip(q)
        assert np.linalg.norm(base_T_tip_mj[:3, 3] - base_T_tip_pin[:3, 3]) < 1e-9
        rot_err = np.linalg.norm(pin.log3(base_T_tip_mj[:3, :3].T @ base_T_tip_pin[:3, :3]))
        assert rot_err < 1e-9


def test_pinocchio_reads_published_limits_from_the_robot_mjcf(robot: DrawingRobot) -> None:
    np.testing.assert_allclose(robot.kin.effort_limit, [320, 320, 176, 176, 110, 40, 40])
    np.testing.assert_allclose(robot.kin.velocity_limit, [1.4835, 1.4835, 1.7453, 1.3090, 2.2689, 2.3562, 2.3562])
    np.testing.assert_allclose(robot.kin.upper, [2.96706, 2.09440, 2.96706, 2.09440, 2.96706, 2.09440, 3.05433])
    # the flange is 1.306 m above the base at q = 0 (0.36 + 0.42 + 0.40 + 0.126)
    assert robot.kin.base_T_frame(np.zeros(7), "flange")[2, 3] == pytest.approx(1.306, abs=1e-12)


def test_pinocchio_mass_matrix_matches_mujoco_for_the_bare_arm() -> None:
    kin = ArmKinematics(ROBOT_XML, np.eye(4))
    m = mujoco.MjModel.from_xml_path(str(ROBOT_XML))
    d = mujoco.MjData(m)
    for q in np.random.default_rng(1).uniform(-1.5, 1.5, size=(10, 7)):
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        M_mj = np.zeros((7, 7))
        mujoco.mj_fullM(m, d, M_mj)
        M_pin = pin.crba(kin.model, kin.data, q)
        M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
        np.testing.assert_allclose(M_pin, M_mj, atol=1e-10)
        np.testing.assert_allclose(kin.gravity(q), d.qfrc_gravcomp, atol=1e-9)


# -- inverse kinematics ------------------------------------------------------------------------------
def test_ik_follows_a_figure_eight_to_a_micrometre_with_the_pen_perpendicular(robot: DrawingRobot) -> None:
    xy = figure_eight(0.20, 0.10, 10.0, 50.0)
    xyz = np.column_stack([xy, np.full(len(xy), -0.004)])
    q = robot.solve_ik(xyz)
    targets = robot.base_T_tip_target(xyz)
    for qi, T in zip(q, targets):
        base_T_tip = robot.kin.base_T_tip(qi)
        assert np.linalg.norm(base_T_tip[:3, 3] - T[:3, 3]) < 1e-6
        assert np.linalg.norm(pin.log3(base_T_tip[:3, :3].T @ T[:3, :3])) < 1e-6
    assert np.all(q > robot.kin.lower) and np.all(q < robot.kin.upper)
    # warm-started: the joint path is continuous (no branch flips between 50 Hz samples)
    assert np.abs(np.diff(q, axis=0)).max() < 0.05


def test_ik_refuses_an_unreachable_target_naming_the_sample_and_residual(robot: DrawingRobot) -> None:
    xyz = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.9, 0.0, 0.0]])  # third sample 1.5 m from the base
    with pytest.raises(IKError, match=r"sample 2 .*residual [0-9.e+-]+ m") as info:
        robot.solve_ik(xyz)
    assert "out of reach" in str(info.value)


def test_ik_refuses_a_singular_configuration_naming_the_sample() -> None:
    from sim.ik import IKOptions

    strict = DrawingRobot(ik_options=IKOptions(min_singular_value=10.0))  # every pose counts as singular
    with pytest.raises(IKError, match=r"sample 0 .*singular configuration: smallest singular value of the tip Jacobian [0-9.e+-]+"):
        strict.solve_ik(np.zeros((2, 3)))


def test_ik_null_space_posture_does_not_move_the_pen(robot: DrawingRobot) -> None:
    from sim.ik import IKOptions, solve_pose

    T = robot.base_T_tip_target(np.array([[0.05, 0.05, 0.0]]))[0]
    a = solve_pose(robot.kin, T, robot.q_centre, robot.q_centre, IKOptions(posture_gain=0.0))
    b = solve_pose(robot.kin, T, robot.q_centre, robot.kin.home_pose, IKOptions(posture_gain=1.0, max_iter=300))
    assert a.converged and b.converged
    assert np.linalg.norm(b.q - a.q) > 1e-3  # the posture moved the elbow ...
    np.testing.assert_allclose(robot.kin.base_T_tip(b.q), T, atol=1e-8)  # ... and not the pen


# -- drawing ---------------------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["circle", "eight"])
def test_servo_drawing_meets_the_ink_targets(which: str, circle_result, eight_result) -> None:
    res = circle_result if which == "circle" else eight_result
    assert res.contact_fraction >= 0.99
    assert res.shape_rms_mm <= 0.5
    assert res.drawn_rms_mm <= 1.0
    assert res.max_torque_ratio <= 1.0 and not res.torque_limit_exceeded
    assert 2.0 < res.mean_force_n < 8.0  # the spring-loaded tip presses a few newtons


@pytest.mark.parametrize("which", ["circle", "eight"])
def test_computed_torque_drawing_meets_the_ink_targets(which: str, ct_robot: DrawingRobot) -> None:
    path = circle(0.10, 8.0, 50.0) if which == "circle" else figure_eight(0.20, 0.10, 10.0, 50.0)
    res = ct_robot.draw(path, rate_hz=50.0)
    assert res.control == "computed_torque"
    assert res.contact_fraction >= 0.99
    assert res.shape_rms_mm <= 0.5
    assert res.drawn_rms_mm <= 1.0
    assert res.max_torque_ratio <= 1.0


def test_inverse_dynamics_feedforward_draws_at_least_as_well() -> None:
    r = DrawingRobot(plant="ideal", servo_feedforward="inverse_dynamics")
    res = r.draw(figure_eight(0.20, 0.10, 10.0, 50.0))
    assert res.contact_fraction >= 0.99 and res.shape_rms_mm <= 0.5 and res.drawn_rms_mm <= 1.0


def test_pen_contact_feedforward_removes_the_press_deflection() -> None:
    """On the ideal plant, where nothing else bends the arm: the default feed-forward vs velocity only."""
    r = DrawingRobot(plant="ideal")
    assert r.servo_feedforward == "contact" and 3.0 < r.pen_force_n < 7.0
    res = r.draw(figure_eight(0.20, 0.10, 10.0, 50.0))
    bare = DrawingRobot(plant="ideal", servo_feedforward="velocity", servo_damping_ratio=None)
    ref = bare.draw(figure_eight(0.20, 0.10, 10.0, 50.0))
    assert res.contact_fraction >= 0.99 and res.max_torque_ratio <= 1.0
    assert res.drawn_rms_mm < 0.25 * ref.drawn_rms_mm
    assert res.shape_rms_mm < 0.25 * ref.shape_rms_mm


def test_the_default_robot_is_the_main_jobs_with_the_ideal_plant_one_argument_away() -> None:
    from sim import Plant

    a, b = DrawingRobot(), DrawingRobot(plant="ideal")
    assert a.plant == Plant.preset("realistic") and b.plant == Plant.preset("ideal")
    for r in (a, b):  # the same controller on both plants
        assert (r.control, r.servo_feedforward, r.servo_damping_ratio) == ("servo", "contact", 1.0)


def test_drawing_result_is_on_the_path_clock_with_consistent_shapes(eight_result) -> None:
    res = eight_result
    P, M, K = len(res.commanded), len(res.drawn), len(res.sim_t)
    np.testing.assert_allclose(res.commanded_t, np.arange(P) / 50.0)
    assert res.commanded.shape == (P, 2) and res.q.shape == (P, 7)
    assert res.drawn.shape == (M, 2) and res.drawn_t.shape == (M,) and res.force_n.shape == (M,)
    assert res.sim_q.shape == (K, 7) and res.sim_force_n.shape == (K,)
    assert np.all(np.diff(res.drawn_t) >= 0) and np.all(np.diff(res.sim_t) > 0)
    # ink starts at touch-down just before t = 0 and ends at lift-off just after the end
    assert -0.9 < res.drawn_t[0] < 0.0 and 10.0 < res.drawn_t[-1] < 10.6
    # the ink at t = 0 is at the first commanded sample
    i0 = np.searchsorted(res.drawn_t, 0.0)
    assert np.linalg.norm(res.drawn[i0] - res.commanded[0]) < 1e-3


def test_drawing_is_repeatable_on_a_reused_robot(robot: DrawingRobot, circle_result) -> None:
    again = robot.draw(circle(0.10, 8.0, 50.0), rate_hz=50.0)
    np.testing.assert_array_equal(again.drawn, circle_result.drawn)
    np.testing.assert_array_equal(again.sim_q, circle_result.sim_q)


def test_rollout_and_python_stepping_draw_the_same_ink(robot: DrawingRobot, circle_result) -> None:
    r = DrawingRobot()
    r.use_rollout = False
    stepped = r.draw(circle(0.10, 8.0, 50.0), rate_hz=50.0)
    np.testing.assert_allclose(stepped.drawn, circle_result.drawn, atol=1e-12)
    np.testing.assert_allclose(stepped.force_n, circle_result.force_n, atol=1e-9)
    np.testing.assert_allclose(stepped.sim_tau, circle_result.sim_tau, atol=1e-8)
    np.testing.assert_array_equal(stepped.drawn_t, circle_result.drawn_t)
    np.testing.assert_allclose(stepped.sim_slide_m, circle_result.sim_slide_m, atol=1e-12)


def test_the_refill_is_pushed_in_while_drawing_and_out_in_the_air(circle_result) -> None:
    res = circle_result
    down = (res.sim_t >= 0.0) & (res.sim_t <= res.commanded_t[-1])
    assert np.all(res.sim_slide_m[down] < -0.001)  # pressed in by the table
    assert np.all(res.sim_slide_m >= -0.0101)  # within its 10 mm travel
    assert abs(res.sim_slide_m[0]) < 1e-3  # hovering: resting on its stop


def test_commanded_samples_of_the_joint_path_reproduce_the_path(robot: DrawingRobot, eight_result) -> None:
    np.testing.assert_allclose(robot.table_xy_of_q(eight_result.q), eight_result.commanded, atol=1e-6)


def test_path_leaving_the_drawing_area_is_refused(robot: DrawingRobot) -> None:
    path = figure_eight(0.20, 0.10, 10.0, 50.0) + [0.10, 0.0]
    with pytest.raises(PathError, match=r"leaves the reachable drawing area: sample \d+ at x = 0\.1[0-9]+"):
        robot.draw(path)
    with pytest.raises(PathError, match="millimetres"):
        robot.draw(figure_eight() * 1000.0)


@pytest.mark.parametrize(
    "path, rate, message",
    [
        (np.zeros((10, 3)), 50.0, r"\(P, 2\) array"),
        (np.zeros((1, 2)), 50.0, "at least 2 samples"),
        (np.array([[0.0, 0.0], [np.nan, 0.0]]), 50.0, "sample 1"),
        (np.zeros((10, 2)), 0.0, "rate_hz"),
    ],
)
def test_malformed_paths_are_refused(robot: DrawingRobot, path: np.ndarray, rate: float, message: str) -> None:
    with pytest.raises(PathError, match=message):
        robot.draw(path, rate_hz=rate)


def test_a_path_too_fast_for_the_joints_is_refused(robot: DrawingRobot) -> None:
    with pytest.raises(PathError, match=r"too fast .* joint\d would need [0-9.]+ rad/s"):
        robot.draw(figure_eight(0.20, 0.10, 0.4, 50.0))


def test_an_unstable_simulation_is_reported_not_returned() -> None:
    # the ideal plant's stiff servo (kv = 200), without the pen calibration the broken servo would fail
    r = DrawingRobot(plant="ideal", servo_feedforward="velocity", servo_damping_ratio=None)
    r._servo_gain[r.actuator_ids, 0] = 1e9
    r._servo_bias[r.actuator_ids, 1] = -1e9
    r.kp[:] = 1e9
    r.set_control("servo")
    with pytest.raises(UnstableSimulationError, match=r"at step \d+ \(t = -?[0-9.]+ s"):
        r.draw(circle(0.10, 8.0, 50.0))


def test_an_unstable_computed_torque_loop_is_reported() -> None:
    r = DrawingRobot(control="computed_torque")
    r.ct_omega = 5000.0  # omega * dt = 10: the explicit feedback loop diverges
    with pytest.raises(UnstableSimulationError, match=r"unstable at step \d+|ran away at step \d+"):
        r.draw(circle(0.10, 8.0, 50.0))


def test_torques_beyond_the_limits_are_reported_and_can_be_fatal() -> None:
    r = DrawingRobot()
    r.kin.effort_limit = r.kin.effort_limit * 0.01  # pretend a much weaker arm
    with pytest.warns(RuntimeWarning, match="exceeds the iiwa's limit"):
        res = r.draw(circle(0.10, 8.0, 50.0))
    assert res.torque_limit_exceeded and res.max_torque_ratio > 1.0 and res.notes
    r.strict_torque = True
    with pytest.raises(TorqueLimitError, match=r"joint\d torque"):
        r.draw(circle(0.10, 8.0, 50.0))


def test_save_writes_npz_and_json(eight_result, tmp_path: Path) -> None:
    npz, js = eight_result.save(tmp_path / "run")
    z = np.load(npz)
    for key in ("commanded_t", "commanded", "drawn_t", "drawn", "force_n", "q"):
        assert key in z.files
    assert z["drawn"].shape[1] == 2 and len(z["drawn_t"]) == len(z["force_n"]) == len(z["drawn"])
    meta = json.loads(js.read_text())
    for key in ("contact_fraction", "drawn_rms_mm", "shape_rms_mm", "max_torque_ratio", "realtime_factor"):
        assert isinstance(meta[key], float)
    assert not list((tmp_path / "run").glob(".*tmp"))  # atomic writes leave no temp files


def test_draw_cli_writes_outputs_and_refuses_bad_paths(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from sim.draw import main

    path = tmp_path / "circle.npy"
    np.save(path, circle(0.10, 4.0, 50.0))
    assert main([str(path), "--out", str(tmp_path / "out"), "--rate", "50"]) == 0
    meta = json.loads((tmp_path / "out" / "drawing.json").read_text())
    assert meta["contact_fraction"] >= 0.99
    far = tmp_path / "far.npy"
    np.save(far, circle(0.10, 4.0, 50.0, centre_xy=(0.3, 0.0)))
    assert main([str(far), "--out", str(tmp_path / "far")]) == 2
    assert "leaves the reachable drawing area" in capsys.readouterr().err
    assert not (tmp_path / "far" / "drawing.npz").exists()


def test_teach_cli_writes_a_recording_and_a_figure(tmp_path: Path) -> None:
    from sim.teach import main

    assert main(["--out", str(tmp_path), "--duration", "4"]) == 0
    z = np.load(tmp_path / "teaching.npz")
    np.testing.assert_allclose(np.diff(z["t"]), 0.02)
    assert z["y"].shape == (len(z["t"]), 2)
    assert (tmp_path / "teaching.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "teaching.json").read_text())["max_distance_mm"] < 5.0


# -- viewer support ---------------------------------------------------------------------------------
def test_forward_kinematics_poses_every_shape_of_link_geometry(ideal: DrawingRobot) -> None:
    robot = ideal
    q = robot.q_centre
    poses = robot.forward_kinematics(q)
    shapes = robot.link_geometry()
    assert {s.body for s in shapes} <= set(poses)
    assert {f"iiwa/link{i}" for i in range(1, 8)} <= {s.body for s in shapes}
    assert all(s.type in ("sphere", "capsule", "cylinder", "box", "ellipsoid") for s in shapes)
    # the pen-tip site in the pen body, posed by forward_kinematics, is where Pinocchio puts the tip
    pen_T_tip = np.eye(4)
    pen_T_tip[:3, 3] = robot.model.site_pos[robot.tip_nominal_site]
    world_T_tip = poses["iiwa/pen/pen"] @ pen_T_tip
    np.testing.assert_allclose(world_T_tip[:3, 3], (robot.world_T_base @ robot.kin.base_T_tip(q))[:3, 3], atol=1e-9)


def test_poses_over_time_match_forward_kinematics(robot: DrawingRobot, circle_result) -> None:
    idx = np.arange(0, len(circle_result.sim_t), 500)
    poses = robot.poses_over_time(circle_result.sim_q[idx], circle_result.sim_slide_m[idx])
    assert "iiwa/link7" in poses and "iiwa/pen/refill" in poses
    for j, k in enumerate(idx):
        single = robot.forward_kinematics(circle_result.sim_q[k], tip_slide_m=float(circle_result.sim_slide_m[k]))
        for name, T in poses.items():
            np.testing.assert_allclose(T[j], single[name], atol=1e-12)


def test_render_snapshot_writes_a_png_or_skips_clearly(robot: DrawingRobot, tmp_path: Path) -> None:
    from sim.errors import RenderingUnavailableError
    from sim.render import render_snapshot

    try:
        png = render_snapshot(robot, tmp_path / "scene.png", width=160, height=120)
    except RenderingUnavailableError as exc:
        pytest.skip(f"no OpenGL here: {exc}")
    data = png.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 1000


# -- simulated kinesthetic teaching ----------------------------------------------------------------
@pytest.fixture(scope="module")
def eight_teaching(robot: DrawingRobot):
    return teach(robot, figure_eight(0.20, 0.10, 10.0, 50.0), 50.0, seed=0)


def test_teaching_records_at_50_hz_on_the_hand_paths_clock(eight_teaching) -> None:
    rec = eight_teaching
    assert rec.t[0] == 0.0 and rec.y.shape == (len(rec.t), 2)
    np.testing.assert_allclose(np.diff(rec.t), 0.02)
    assert rec.t[-1] == pytest.approx(10.0)
    assert rec.contact_fraction >= 0.99  # the person keeps the pen on the paper


def test_teaching_stays_within_millimetres_of_the_hand_path_with_human_lag_and_noise(eight_teaching) -> None:
    rec = eight_teaching
    assert rec.max_distance_mm < 5.0
    assert 0.03 < rec.lag_s < 0.3  # visibly behind the intent, as a hand is
    assert 0.03 < rec.noise_rms_mm < 1.0  # tremor visible in the recording, not swamping it


def test_teaching_is_seeded(robot: DrawingRobot) -> None:
    path = circle(0.10, 3.0, 50.0)
    _, y = robot.teach(path, rate_hz=50.0, seed=0)
    _, y_again = robot.teach(path, rate_hz=50.0, seed=0)
    np.testing.assert_array_equal(y_again, y)
    _, y1 = robot.teach(path, rate_hz=50.0, seed=1)
    assert np.abs(y1 - y).max() > 1e-4


def test_noiseless_teaching_follows_the_hand_closely(ideal: DrawingRobot) -> None:
    robot = ideal
    hand = HandModel(lag_s=0.0, tremor_rms_m=0.0, drift_rms_m=0.0)
    rec = teach(robot, circle(0.10, 6.0, 50.0), 50.0, seed=0, hand=hand)
    assert rec.max_distance_mm < 1.5 and rec.noise_rms_mm < 0.1


def test_teaching_refuses_a_hand_faster_than_a_person(robot: DrawingRobot) -> None:
    with pytest.raises(PathError, match=r"hand_xy moves at [0-9.]+ m/s between samples \d+ and \d+"):
        robot.teach(figure_eight(0.20, 0.10, 0.5, 50.0), rate_hz=50.0)
    with pytest.raises(PathError, match="leaves the reachable drawing area"):
        robot.teach(circle(0.10, 6.0, 50.0, centre_xy=(0.0, 0.3)), rate_hz=50.0)


def test_partial_demonstration_must_start_and_end_on_the_drawn_path(robot: DrawingRobot) -> None:
    drawn = figure_eight(0.20, 0.10, 10.0, 50.0)
    seg = drawn[100:200].copy()
    bump = np.sin(np.linspace(0.0, np.pi, len(seg)))[:, None] * [0.0, 0.01]
    t, y = robot.teach_partial(seg + bump, drawn, rate_hz=50.0, seed=3)
    assert t[0] == 0.0 and len(t) == len(seg) and y.shape == (len(seg), 2)
    assert np.linalg.norm(y[0] - seg[0]) < 3e-3
    with pytest.raises(PathError, match="must start and end on the drawn path"):
        robot.teach_partial(seg + [0.0, 0.02], drawn, rate_hz=50.0)


def test_hand_guiding_compensates_the_joint_friction_the_controller_believes_in(ideal: DrawingRobot) -> None:
    """Joint friction the gravity-compensated arm does not cancel drags the pen off the hand's path."""
    from sim import ControllerModel, Plant
    from sim.plant import NOMINAL_DAMPING, NOMINAL_FRICTIONLOSS

    path = figure_eight(0.20, 0.10, 10.0, 50.0)
    rubbing = Plant(name="joint friction", frictionloss_n_m=NOMINAL_FRICTIONLOSS, damping_n_m_s=NOMINAL_DAMPING)
    held = DrawingRobot(plant=rubbing)
    unheld = DrawingRobot(plant=rubbing, controller_model=ControllerModel())  # believes in no friction
    assert held.compliant_torque_mode and not unheld.compliant_torque_mode and not ideal.compliant_torque_mode
    rec, raw, ref = (teach(r, path, 50.0, seed=0) for r in (held, unheld, ideal))
    assert raw.rms_distance_mm > 1.2 * ref.rms_distance_mm  # the friction shows, uncompensated
    assert rec.rms_distance_mm < 1.1 * ref.rms_distance_mm  # and is gone, compensated


# -- structure ----------------------------------------------------------------------------------------
def test_sim_never_imports_dmpplus_or_experiments() -> None:
    pattern = re.compile(r"^\s*(from|import)\s+(dmpplus|experiments)\b", re.MULTILINE)
    offenders = [p.name for p in SIM_DIR.glob("*.py") if pattern.search(p.read_text())]
    assert offenders == []


def test_bad_arguments_are_refused_with_what_was_expected(robot: DrawingRobot) -> None:
    with pytest.raises(SimError, match="control must be one of"):
        DrawingRobot(control="impedance")
    with pytest.raises(SimError, match="q must be 7 finite joint angles"):
        robot.forward_kinematics(np.zeros(6))
    with pytest.raises(SimError, match=r"table_xyz must be a finite \(P, 3\) array"):
        robot.solve_ik(np.zeros((4, 2)))


# -- speed measures that must not change a result -------------------------------------------------
def test_a_solved_path_is_reused_by_every_rig_and_each_caller_gets_its_own_copy(
    robot: DrawingRobot, ct_robot: DrawingRobot, monkeypatch
) -> None:
    import sim.rig
    from sim.ik import solve_path

    xy = circle(0.05, 2.0, 25.0)
    xyz = np.column_stack([xy, np.full(len(xy), -0.002)])
    direct = solve_path(robot.kin, robot.base_T_tip_target(xyz), robot.q_centre, robot.q_centre, robot.ik_options)
    first = robot.solve_ik(xyz)
    assert np.array_equal(first, direct)
    first[:] = 0.0  # the caller's copy: the kept solution is untouched

    def no_solve(*args, **kwargs):
        raise AssertionError("solved again")

    monkeypatch.setattr(sim.rig, "solve_path", no_solve)
    again, other_rig = robot.solve_ik(xyz), ct_robot.solve_ik(xyz)  # another rig with the same planner
    assert np.array_equal(again, direct) and np.array_equal(other_rig, direct)
    assert again.flags.writeable and not np.shares_memory(again, other_rig)
    with pytest.raises(AssertionError, match="solved again"):  # another path is solved, not looked up
        robot.solve_ik(xyz + [0.001, 0.0, 0.0])


@pytest.mark.parametrize("law", ["compiled", "python"])
def test_the_computed_torque_loop_sends_the_plain_control_law(law: str, ct_robot: DrawingRobot, monkeypatch) -> None:
    """Each step's torques against the law written plainly (new arrays each step, np.round), computed from
    the joint angles the loop saw and the same encoder noise, 400 steps: equal to float rounding, for the
    compiled law and the Python one. The law is also called with another simulation's data before each
    step: it leaves that data alone and does not count the call as a step."""
    from sim import torque_loop
    from sim.control import interp_rows, friction_torques, pen_contact_torques, pen_force
    from sim.plant import encoder_reading
    from sim.tracking import VELOCITY_FILTER_S, simulate_joint_trajectory

    monkeypatch.setattr(torque_loop, "DEFAULT_LAW", law)
    r = ct_robot
    other = mujoco.MjData(r.model)
    K, dt = 400, r.dt
    t = np.arange(K) * dt
    q_d = r.q_centre + 0.05 * np.sin(2.0 * np.pi * np.outer(t, np.linspace(0.5, 1.1, 7)))
    qd_d = np.gradient(q_d, dt, axis=0)
    qdd_d = np.gradient(qd_d, dt, axis=0)
    pen_force(r)  # calibrated before the state is set up, as a drawing does
    rng_state = r.encoder_rng.bit_generator.state
    r.reset(q_d[0])
    seen_q, sent = [], []
    real_set = mujoco.set_mjcb_control

    def set_law(law):  # the law installed as MuJoCo's control callback (a C function), watched at each step
        def watched(m, d):
            seen_q.append(d.qpos[:7].copy())
            law(m._address, other._address)  # another simulation's data: ignored
            law(m._address, d._address)
            sent.append(d.ctrl[:7].copy())  # what the law hands the physics

        real_set(watched if law is not None else None)

    monkeypatch.setattr(mujoco, "set_mjcb_control", set_law)
    log = simulate_joint_trajectory(r, 0.0, q_d, qd_d, qdd_d)
    monkeypatch.undo()
    assert len(sent) == K and not other.ctrl.any()
    assert torque_loop.resolve_law(r, law) == law
    assert np.array_equal(log.sim_q, np.array(seen_q))  # the log's joint angles are the ones the encoders read

    r.encoder_rng.bit_generator.state = rng_state
    plant, cm = r.plant, r.controller_model
    kp, kd = r.ct_omega**2, 2.0 * r.ct_omega
    ref = np.minimum(np.arange(K) + int(round(cm.loop_delay_s / dt)), K - 1)
    tau_ff = friction_torques(cm, qd_d[ref], qdd_d[ref])
    idx = np.unique(np.r_[np.arange(0, K, max(1, int(round(0.01 / dt)))), K - 1])
    tau_ff += interp_rows(idx, pen_contact_torques(r, q_d[ref][idx], qd_d[ref][idx], pen_force(r)), K)
    alpha = dt / (VELOCITY_FILTER_S + dt)
    lag = int(round((VELOCITY_FILTER_S + 0.5 * dt) / dt))
    a_ref0 = qdd_d[ref] + kp * q_d + kd * qd_d[np.maximum(np.arange(K) - lag, 0)]
    noise = r.encoder_rng.normal(0.0, plant.encoder_noise_rad, (K, 7))
    q_prev, v_f = encoder_reading(seen_q[0], plant, None), np.zeros(7)
    for k in range(K):
        q_m = np.round((seen_q[k] + noise[k]) / plant.encoder_resolution_rad) * plant.encoder_resolution_rad
        v_f = v_f + alpha * ((q_m - q_prev) / dt - v_f)
        q_prev = q_m
        tau = pin.rnea(r.kin.model, r.kin.data, q_m, v_f, a_ref0[k] - kp * q_m - kd * v_f) + tau_ff[k]
        np.testing.assert_allclose(sent[k], tau, rtol=1e-9, atol=1e-9, err_msg=f"step {k}")
    assert plant.encoder_resolution_rad > 0 and plant.encoder_noise_rad > 0  # the realistic plant's encoders
    assert np.ptp(np.array(sent), axis=0).min() > 0.01  # the torques moved: the comparison means something


@pytest.mark.parametrize("law", ["compiled", "python"])
def test_the_ideal_computed_torque_law_in_the_rollout_equals_the_plain_loop_stepped_from_python(law: str, monkeypatch) -> None:
    """The law as MuJoCo's control callback inside the rollout against the same law stepped from Python
    with the same RNEA (Pinocchio's for the Python law, the compiled one for the compiled law): the same
    joint angles, torques, pen force and contacts, to the bit."""
    from sim import torque_loop
    from sim.tracking import simulate_joint_trajectory

    monkeypatch.setattr(torque_loop, "DEFAULT_LAW", law)
    r = DrawingRobot(control="computed_torque", plant="ideal")
    if law == "compiled":
        from sim import compiled_law

        params = compiled_law.rnea_params(r.kin.model)
        rnea = lambda model, data, q, v, a: compiled_law.rnea(params, q, v, a)  # noqa: E731
    else:
        rnea = pin.rnea
    K, dt = 300, r.dt
    t = np.arange(K) * dt
    q_d = r.q_centre + 0.05 * np.sin(2.0 * np.pi * np.outer(t, np.linspace(0.5, 1.1, 7)))
    qd_d = np.gradient(q_d, dt, axis=0)
    qdd_d = np.gradient(qd_d, dt, axis=0)
    r.reset(q_d[0])
    log = simulate_joint_trajectory(r, 0.0, q_d, qd_d, qdd_d)
    assert mujoco.get_mjcb_control() is None  # the law is uninstalled after the drawing
    r.reset(q_d[0])
    m, d = r.model, r.data
    kp, kd = r.ct_omega**2, 2.0 * r.ct_omega
    q_ref, tau_ref, force_ref = np.empty((K, 7)), np.empty((K, 7)), np.zeros(K)
    for k in range(K):
        q, v = d.qpos[:7], d.qvel[:7]
        q_ref[k] = q
        d.ctrl[:7] = tau_ref[k] = rnea(r.kin.model, r.kin.data, q, v, qdd_d[k] + kp * (q_d[k] - q) + kd * (qd_d[k] - v))
        mujoco.mj_step(m, d)
        for i in range(d.ncon):
            if {d.contact.geom1[i], d.contact.geom2[i]} == {r.tip_geom, r.table_geom}:
                f6 = np.zeros(6)
                mujoco.mj_contactForce(m, d, i, f6)
                force_ref[k] += max(f6[0], 0.0)
    np.testing.assert_array_equal(log.sim_q, q_ref)
    np.testing.assert_array_equal(log.sim_tau, tau_ref)
    np.testing.assert_array_equal(log.sim_force_n, force_ref)


def test_an_exception_in_the_computed_torque_law_stops_the_drawing_and_is_raised(ct_robot: DrawingRobot, monkeypatch) -> None:
    """A C callback cannot raise: the Python law's exception (here a Ctrl-C) is kept, the law stops, and the
    drawing raises it at the end of the chunk; MuJoCo's callback is uninstalled. (The compiled law's own
    failures: tests/test_compiled_law.py.)"""
    from sim import torque_loop

    monkeypatch.setattr(torque_loop, "DEFAULT_LAW", "python")
    calls = []
    real_rnea = pin.rnea

    def rnea(*args):
        calls.append(1)
        if len(calls) == 50:
            raise KeyboardInterrupt
        return real_rnea(*args)

    monkeypatch.setattr(pin, "rnea", rnea)
    with pytest.raises(KeyboardInterrupt):
        ct_robot.draw(circle(0.05, 2.0, 25.0))
    assert len(calls) == 50  # the law ran no further once it had failed
    assert mujoco.get_mjcb_control() is None
