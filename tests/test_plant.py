"""The plant (sim.plant): presets, variations, serialisation, and what the MjModel simulates."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from sim import DrawingRobot, Plant, SimError
from sim.control import ControllerModel


@pytest.fixture(scope="module")
def realistic() -> DrawingRobot:
    return DrawingRobot(control="servo", servo_feedforward="contact", plant="realistic")


def _eight(duration_s: float = 10.0, rate_hz: float = 50.0) -> np.ndarray:
    t = np.arange(int(duration_s * rate_hz) + 1) / rate_hz
    s = 2 * np.pi * t / duration_s
    return np.column_stack([0.10 * np.sin(s), 0.05 * np.sin(2 * s)])  # the 20 x 10 cm eight


def test_realistic_model_simulates_friction_armature_damping_without_gravcomp(realistic):
    m = realistic.model
    dofs = realistic.dof_adr
    assert np.all(m.dof_frictionloss[dofs] > 0.2)
    assert np.all(m.dof_armature[dofs] >= 0.07)
    assert np.all(m.dof_damping[dofs] > 0.0)
    assert np.all(m.body_gravcomp == 0.0)
    assert m.opt.timestep == pytest.approx(0.001)  # FRI's 1 kHz
    assert np.allclose(m.actuator_delay[realistic.actuator_ids], 0.002)
    assert realistic.controller_model.compensates_gravity


def test_controller_model_differs_from_plant(realistic):
    """Pinocchio (the controller) keeps the file's masses and kinematics; the plant's differ."""
    m, kin = realistic.model, realistic.kin
    for i in range(1, 8):
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"iiwa/link{i}")
        j = kin.model.getJointId(f"joint{i}")
        assert abs(m.body_mass[b] - kin.model.inertias[j].mass) > 0.01 * kin.model.inertias[j].mass
    # the plant's tip, at the planner's joint angles, is not where the controller's model puts it
    q = realistic.q_centre
    d = mujoco.MjData(m)
    d.qpos[:7] = q
    mujoco.mj_kinematics(m, d)
    tip_plant = d.site_xpos[realistic.tip_nominal_site]
    tip_model = (realistic.world_T_base @ np.r_[realistic.kin.tip_positions(q[None])[0], 1.0])[:3]
    assert 1e-5 < np.linalg.norm(tip_plant - tip_model) < 3e-3


def test_ideal_plant_is_todays_world():
    a, b = DrawingRobot(), DrawingRobot(plant="ideal")
    for f in ("dof_armature", "dof_damping", "dof_frictionloss", "body_gravcomp", "body_mass", "body_pos", "geom_friction"):
        assert np.array_equal(getattr(a.model, f), getattr(b.model, f))
    assert b.model.opt.timestep == 0.002 and b.model.nhistory == 0
    assert b.controller_model == ControllerModel()
    assert np.any(b.model.body_gravcomp > 0)  # MuJoCo compensates gravity for free


def test_to_dict_round_trip_through_json():
    for plant in (Plant.preset("ideal"), Plant.preset("realistic"), Plant.sample(np.random.default_rng(3))):
        back = Plant.from_dict(json.loads(json.dumps(plant.to_dict())))
        assert back == plant
    with pytest.raises(SimError, match="unknown keys"):
        Plant.from_dict({"armature": [0] * 7})


def test_sample_is_seeded_and_plausible():
    a = Plant.sample(np.random.default_rng(7))
    b = Plant.sample(np.random.default_rng(7))
    c = Plant.sample(np.random.default_rng(8))
    assert a == b and a != c
    many = [Plant.sample(np.random.default_rng(s)) for s in range(50)]
    mus = np.array([p.pen_friction for p in many])
    assert 0.15 <= mus.min() and mus.max() <= 0.40
    assert {p.loop_delay_steps for p in many} <= {1, 2, 3, 4}
    assert all(not p.sim_gravcomp and min(p.frictionloss_n_m) > 0 for p in many)


@pytest.mark.parametrize(
    "change, match",
    [
        ({"armature_kg_m2": (0.1,) * 6}, "7 finite"),
        ({"damping_n_m_s": (-1.0,) * 7}, "non-negative"),
        ({"control_period_s": 0.01}, "control_period_s"),
        ({"loop_delay_steps": 1.5}, "integer"),
        ({"table_dz_m": 0.02}, "table_dz_m"),
        ({"pen_friction": 0.0}, "pen_friction"),
        ({"mass_error": (0.9,) * 7}, "mass_error"),
    ],
)
def test_bad_plant_values_raise(change, match):
    with pytest.raises(SimError, match=match):
        Plant.preset("realistic").replace(**change)


def test_bad_plant_argument_raises():
    with pytest.raises(SimError, match="unknown plant preset"):
        DrawingRobot(plant="perfect")
    with pytest.raises(SimError, match="plant must be"):
        DrawingRobot(plant=3)


def test_table_is_where_the_plant_says_not_where_the_planner_thinks():
    plant = Plant().replace(name="table", table_dz_m=0.003, table_tilt_rad=(0.0, 0.0))
    r = DrawingRobot(plant=plant)
    d = mujoco.MjData(r.model)
    mujoco.mj_forward(r.model, d)
    site = mujoco.mj_name2id(r.model, mujoco.mjtObj.mjOBJ_SITE, r.names.drawing_site)
    assert d.site_xpos[site][2] - r.world_T_table[2, 3] == pytest.approx(0.003, abs=1e-12)


def test_realistic_eight_is_drawn_within_a_millimetre(realistic):
    res = realistic.draw(_eight(), rate_hz=50.0)
    assert res.contact_fraction >= 0.99
    assert res.drawn_rms_mm <= 1.0
    assert np.all(np.isfinite(res.sim_q))
