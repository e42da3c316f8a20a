"""The compiled computed-torque law (sim.compiled_law): its RNEA against Pinocchio's, its drawings against the Python law's."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim import DrawingRobot, SimError, UnstableSimulationError
from sim import compiled_law, torque_loop
from sim.paths import circle

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def ideal() -> DrawingRobot:
    return DrawingRobot(control="computed_torque", plant="ideal")


@pytest.fixture(scope="module")
def realistic() -> DrawingRobot:
    return DrawingRobot(control="computed_torque")


def _random_states(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(-np.pi, np.pi, 7), rng.normal(0.0, 2.0, 7), rng.normal(0.0, 20.0, 7)


def _rel_err(got: np.ndarray, ref: np.ndarray) -> float:
    return float(np.max(np.abs(got - ref)) / max(np.max(np.abs(ref)), 1.0))


def test_the_compiled_rnea_equals_pinocchios_on_the_arm_with_its_pen(ideal: DrawingRobot) -> None:
    model = ideal.kin.model  # the iiwa's Pinocchio model with the pen's inertia on link 7
    params = compiled_law.rnea_params(model)
    data = model.createData()
    errs = [_rel_err(compiled_law.rnea(params, q, v, a), pin.rnea(model, data, q, v, a))
            for q, v, a in _random_states(300, seed=0)]
    assert max(errs) < 1e-12, max(errs)


def test_the_compiled_rnea_follows_other_axes_armature_and_gravity() -> None:
    """A 7-joint chain of random placements, inertias, armatures and gravity, with joints about x, y, z and
    unaligned axes: the RNEA reads every parameter from the model, none is the iiwa's by assumption."""
    rng = np.random.default_rng(1)
    model = pin.Model()
    parent = 0
    joints = [pin.JointModelRX(), pin.JointModelRY(), pin.JointModelRZ(),
              pin.JointModelRevoluteUnaligned(*(rng.normal(size=3) / np.linalg.norm(rng.normal(size=3)))),
              pin.JointModelRZ(), pin.JointModelRevoluteUnaligned(0.6, 0.0, 0.8), pin.JointModelRX()]
    for i, joint in enumerate(joints):
        parent = model.addJoint(parent, joint, pin.SE3.Random(), f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    model.armature = rng.uniform(0.0, 0.5, 7)
    model.gravity.linear = rng.normal(0.0, 10.0, 3)
    data = model.createData()
    params = compiled_law.rnea_params(model)
    errs = [_rel_err(compiled_law.rnea(params, q, v, a), pin.rnea(model, data, q, v, a))
            for q, v, a in _random_states(300, seed=2)]
    assert max(errs) < 1e-12, max(errs)


def test_a_model_the_compiled_rnea_cannot_evaluate_is_refused_and_the_python_law_runs(ideal: DrawingRobot, monkeypatch) -> None:
    model = pin.Model()
    parent = 0
    for i in range(7):
        joint = pin.JointModelPZ() if i == 3 else pin.JointModelRZ()
        parent = model.addJoint(parent, joint, pin.SE3.Random(), f"j{i}")
        model.appendBodyToJoint(parent, pin.Inertia.Random(), pin.SE3.Identity())
    with pytest.raises(SimError, match="handles revolute joints; joint 4 is a JointModelPZ"):
        compiled_law.rnea_params(model)
    monkeypatch.setattr(ideal.kin, "model", model)
    assert torque_loop.resolve_law(ideal) == "python"
    with pytest.raises(SimError, match="JointModelPZ"):
        torque_loop.resolve_law(ideal, "compiled")
    with pytest.raises(SimError, match=r"law must be one of \('auto', 'compiled', 'python'\); got 'fast'"):
        torque_loop.resolve_law(ideal, "fast")


def _test_trajectory(robot: DrawingRobot, K: int):
    t = np.arange(K) * robot.dt
    q_d = robot.q_centre + 0.05 * np.sin(2.0 * np.pi * np.outer(t, np.linspace(0.5, 1.1, 7)))
    qd_d = np.gradient(q_d, robot.dt, axis=0)
    return q_d, qd_d, np.gradient(qd_d, robot.dt, axis=0)


def test_the_compiled_and_python_laws_draw_the_same_on_the_ideal_plant(ideal: DrawingRobot, monkeypatch) -> None:
    """A whole drawing (approach, circle, lift): the joint angles, torques and ink to float rounding."""
    logs = {}
    for law in ("python", "compiled"):
        monkeypatch.setattr(torque_loop, "DEFAULT_LAW", law)
        logs[law] = ideal.draw(circle(0.05, 2.0, 25.0), 25.0)
    a, b = logs["python"], logs["compiled"]
    assert len(a.sim_q) == len(b.sim_q) > 1500
    np.testing.assert_allclose(b.sim_q, a.sim_q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.sim_tau, a.sim_tau, rtol=0, atol=1e-9 * np.abs(a.sim_tau).max())
    assert b.metrics()["contact_fraction"] == a.metrics()["contact_fraction"] > 0.9
    assert b.metrics()["drawn_rms_mm"] == pytest.approx(a.metrics()["drawn_rms_mm"], rel=1e-9)


def test_the_compiled_and_python_laws_track_the_same_through_the_encoders(realistic: DrawingRobot) -> None:
    """The realistic plant (encoder noise and quantisation, velocity filter, feed-forward, delay), 1500 steps
    with the same noise: the joint angles and torques to float rounding. (Over a longer drawing a rounding
    difference meets a quantisation boundary sooner or later and flips one encoder count; from then the two
    differ as two runs of the Python law with the filter's matrix product rounded in another order do.)"""
    r = realistic
    q_d, qd_d, qdd_d = _test_trajectory(r, 1500)
    rng_state = r.encoder_rng.bit_generator.state
    logs = {}
    for law in ("python", "compiled"):
        r.encoder_rng.bit_generator.state = rng_state
        r.reset(q_d[0])
        logs[law] = torque_loop.simulate_ct_measured(r, 0.0, q_d, qd_d, qdd_d, law=law)
    a, b = logs["python"], logs["compiled"]
    np.testing.assert_allclose(b.sim_q, a.sim_q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.sim_tau, a.sim_tau, rtol=0, atol=1e-9 * np.abs(a.sim_tau).max())
    assert np.ptp(a.sim_tau, axis=0).min() > 0.01  # the torques moved: the comparison means something


@pytest.mark.parametrize("law", ["compiled", "python"])
def test_a_non_finite_torque_stops_the_law_and_is_raised(law: str, ideal: DrawingRobot) -> None:
    """A C callback cannot raise: the compiled law records the step whose torque is not finite and stops;
    the rollout raises at the end of the chunk, as for the Python law, and uninstalls the callback."""
    r = ideal
    q_d, qd_d, qdd_d = _test_trajectory(r, 300)
    qdd_d[50, 3] = np.nan
    r.reset(q_d[0])
    with pytest.raises(UnstableSimulationError, match=rf"unstable at step 50 \(t = {50 * r.dt:.3f} s .*torque is not finite"):
        torque_loop.simulate_ct_ideal(r, 0.0, q_d, qd_d, qdd_d, law=law)
    assert mujoco.get_mjcb_control() is None
    if law == "compiled":
        assert compiled_law.CompiledLaw.steps_run() == 50  # it ran no further
        assert compiled_law.CompiledLaw.failure() == (compiled_law.FAILED_TORQUE_NOT_FINITE, 50)


@pytest.mark.parametrize("law", ["compiled", "python"])
def test_a_law_called_more_often_than_the_rollout_steps_is_an_error(law: str, realistic: DrawingRobot, monkeypatch) -> None:
    """Called twice a step, the law runs out of steps half-way: an error, never a torque from past the rollout's end."""
    real_set = mujoco.set_mjcb_control

    def set_twice(callback):
        def twice(m, d):
            callback(m._address, d._address)
            callback(m._address, d._address)

        real_set(twice if callback is not None else None)

    monkeypatch.setattr(mujoco, "set_mjcb_control", set_twice)
    q_d, qd_d, qdd_d = _test_trajectory(realistic, 200)
    realistic.reset(q_d[0])
    with pytest.raises(SimError, match="called for step 200 of a 200-step rollout; expected one call per step"):
        torque_loop.simulate_ct_measured(realistic, 0.0, q_d, qd_d, qdd_d, law=law)


@pytest.mark.parametrize("law", ["compiled", "python"])
def test_a_law_that_never_saw_the_robots_data_is_an_error_not_a_log_without_torques(
        law: str, realistic: DrawingRobot, monkeypatch) -> None:
    real_set = mujoco.set_mjcb_control
    other = mujoco.MjData(realistic.model)

    def set_elsewhere(callback):  # the law only ever called with another simulation's data
        real_set((lambda m, d: callback(m._address, other._address)) if callback is not None else None)

    monkeypatch.setattr(mujoco, "set_mjcb_control", set_elsewhere)
    q_d, qd_d, qdd_d = _test_trajectory(realistic, 200)
    realistic.reset(q_d[0])
    with pytest.raises(SimError, match="law ran 0 of the rollout's 200 steps"):
        torque_loop.simulate_ct_measured(realistic, 0.0, q_d, qd_d, qdd_d, law=law)
    assert not other.ctrl.any()


def test_the_law_compiles_apart_from_import_sim_and_a_cached_law_finds_this_process_table(ideal: DrawingRobot) -> None:
    """``import sim`` and a servo drawing import no numba; a new process whose law comes from numba's cache
    (the code reaches its context table through a symbol bound per process, no address baked in) draws
    the ideal computed-torque trajectory to the bit as this process does; without numba the Python law runs."""
    q_d, qd_d, qdd_d = _test_trajectory(ideal, 300)
    ideal.reset(q_d[0])
    here = torque_loop.simulate_ct_ideal(ideal, 0.0, q_d, qd_d, qdd_d, law="compiled")
    code = """
import json, sys
import numpy as np
BLOCK_NUMBA
import sim
from sim import DrawingRobot, torque_loop
from sim.paths import circle
r = DrawingRobot(plant="ideal")
r.draw(circle(0.05, 2.0, 25.0), 25.0)
out = {"numba_after_servo": sys.modules.get("numba") is not None,
       "scipy_signal_after_servo": "scipy.signal" in sys.modules}  # its import (~1.3 s) waits for teaching
r = DrawingRobot(control="computed_torque", plant="ideal")
t = np.arange(300) * r.dt
q_d = r.q_centre + 0.05 * np.sin(2.0 * np.pi * np.outer(t, np.linspace(0.5, 1.1, 7)))
qd_d = np.gradient(q_d, r.dt, axis=0)
r.reset(q_d[0])
log = torque_loop.simulate_ct_ideal(r, 0.0, q_d, qd_d, np.gradient(qd_d, r.dt, axis=0))
out["law"] = torque_loop.resolve_law(r)
out["tau"] = log.sim_tau.tolist()
if out["law"] == "compiled":
    from sim import compiled_law
    out["from_cache"] = compiled_law.LOADED_FROM_CACHE
print(json.dumps(out))
"""
    for block in ("", "sys.modules['numba'] = None  # numba not importable"):
        proc = subprocess.run([sys.executable, "-c", code.replace("BLOCK_NUMBA", block)], cwd=ROOT,
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        out = json.loads(proc.stdout.strip().splitlines()[-1])
        assert not out["numba_after_servo"] and not out["scipy_signal_after_servo"]
        assert out["law"] == ("python" if block else "compiled")
        tau = np.array(out["tau"])
        if block:
            np.testing.assert_allclose(tau, here.sim_tau, rtol=0, atol=1e-9 * np.abs(tau).max())
        else:
            np.testing.assert_array_equal(tau, here.sim_tau)
            assert out["from_cache"]  # the law this process compiled or loaded is in the cache
