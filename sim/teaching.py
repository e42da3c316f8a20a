"""Simulated kinesthetic teaching: a virtual hand guides the gravity-compensated, compliant arm.

The way a person demonstrates on the real iiwa: the arm floats (gravity and the
believed joint friction compensated, no position servo, a little joint damping); the person holds the
pen and drags it along the intended path on the table. The hand is modelled as

    p_hand(t) = lag(p_intended)(t) + tremor(t) + drift(t)

with a first-order lag (time constant ``lag_s``), physiological tremor (band-
limited noise, 8-12 Hz) and a slow wander (< 1 Hz), and its grip as a
spring-damper wrench on the pen (translation towards the hand, rotation towards
the pen held perpendicular to the table, a light push down onto the table).
The demonstration is recorded as the robot would: the pen-tip position from the
joint encoders (forward kinematics of the measured joint angles) at 50 Hz.
Arrays of samples are ``(P, D)``; times are on the hand path's clock (0 at its first sample).
"""

from __future__ import annotations



import time
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline

from .control import JOINT_FRICTION_SPEED_RAD_S
from .steplog import check_step_state
from .errors import PathError, SimError
from .kinematics import N_JOINTS
from .metrics import distance_to_polyline
from .plant import encoder_reading
from .rig import Rig
from .trajectory import check_in_area, validate_path


__all__ = ["HandModel", "TeachingRecord", "hand_trajectory", "teach", "estimate_lag_s"]

RECORD_RATE_HZ = 50.0
#: time constant (s) of the first-order filter on the differentiated encoder angles while hand guiding
#: (the Coulomb compensation's tanh switches within 0.01 rad/s: 5 ms keeps quantisation from chattering it)
TEACH_VELOCITY_FILTER_S = 0.005
#: the encoder-noise stream's key next to the seed (the rig's own stream uses the same key with its seed)
ENCODER_STREAM = 0x0E1C
#: fastest pen speed a person is assumed to guide the arm with (m/s)
MAX_HAND_SPEED_M_S = 0.5


@dataclass(frozen=True)
class HandModel:
    """Meta-parameters of the virtual hand: its lag and noise, and the impedance of its grip on the pen."""

    lag_s: float = 0.10
    tremor_rms_m: float = 0.0003
    tremor_band_hz: tuple[float, float] = (8.0, 12.0)
    drift_rms_m: float = 0.0006
    drift_cutoff_hz: float = 0.8
    grip_stiffness_n_m: float = 1500.0
    grip_damping_n_s_m: float = 40.0
    press_force_n: float = 3.0
    rot_stiffness_n_m_rad: float = 40.0
    rot_damping_n_m_s_rad: float = 1.0
    settle_s: float = 0.5

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            vals = v if isinstance(v, tuple) else (v,)
            if not all(np.isfinite(x) and x >= 0 for x in vals):
                raise SimError(f"HandModel.{name} must be finite and non-negative; got {v}")
        lo, hi = self.tremor_band_hz
        if not 0 < lo < hi < 50:
            raise SimError(f"HandModel.tremor_band_hz must satisfy 0 < low < high < 50 Hz; got {self.tremor_band_hz}")
        if self.grip_stiffness_n_m <= 0:
            raise SimError("HandModel.grip_stiffness_n_m must be positive")


@dataclass
class TeachingRecord:
    """A simulated demonstration: the 50 Hz encoder recording and what the hand did."""

    t: np.ndarray  # (Q,) s, 50 Hz, t[0] = 0
    y: np.ndarray  # (Q, 2) m, pen tip x, y in the table frame from the joint encoders
    q: np.ndarray  # (Q, 7) rad, the encoder readings
    intended_t: np.ndarray  # (P,) s
    intended: np.ndarray  # (P, 2) m, the person's intended path (the input)
    hand: np.ndarray  # (Q, 2) m, where the hand actually was (lagging, trembling) at the recording instants
    contact_fraction: float
    max_distance_mm: float  # recorded path to the intended curve
    rms_distance_mm: float
    lag_s: float  # estimated time lag of the recording behind the intended path
    noise_rms_mm: float  # recording minus a smoothed recording
    wall_time_s: float

    def metrics(self) -> dict[str, float]:
        """Scalar summary."""
        return {
            "contact_fraction": self.contact_fraction,
            "max_distance_mm": self.max_distance_mm,
            "rms_distance_mm": self.rms_distance_mm,
            "lag_s": self.lag_s,
            "noise_rms_mm": self.noise_rms_mm,
            "wall_time_s": self.wall_time_s,
            "n_recorded": int(len(self.t)),
        }


def hand_trajectory(
    intended: CubicSpline, t: np.ndarray, dt: float, hand: HandModel, rng: np.random.Generator
) -> np.ndarray:
    """Hand positions (K, 2) at times ``t`` (K,), evenly spaced by ``dt``: lagged intended path + tremor + drift."""
    from scipy.signal import butter, lfilter, sosfiltfilt  # here: its import costs ~1.3 s, paid only when teaching

    x = intended(np.clip(t, 0.0, intended.x[-1]))
    if hand.lag_s > 0:
        a = np.exp(-dt / hand.lag_s)  # exact discretisation of y' = (x - y) / lag
        zi = (a * x[0])[None, :]
        x, _ = lfilter([1.0 - a], [1.0, -a], x, axis=0, zi=zi)
    fs = 1.0 / dt
    n = len(t)
    if hand.tremor_rms_m > 0:
        sos = butter(2, hand.tremor_band_hz, btype="bandpass", fs=fs, output="sos")
        tr = sosfiltfilt(sos, rng.standard_normal((n, 2)), axis=0, padlen=min(n - 1, 30))
        x = x + tr * (hand.tremor_rms_m / max(np.sqrt(np.mean(tr**2)), 1e-300))
    if hand.drift_rms_m > 0:
        sos = butter(2, hand.drift_cutoff_hz, btype="lowpass", fs=fs, output="sos")
        dr = sosfiltfilt(sos, rng.standard_normal((n, 2)), axis=0, padlen=min(n - 1, 30))
        dr -= dr[0]  # the hand starts where the pen is
        x = x + dr * (hand.drift_rms_m / max(np.sqrt(np.mean(dr**2)), 1e-300))
    return x


def estimate_lag_s(t: np.ndarray, y: np.ndarray, intended: CubicSpline, max_lag_s: float = 0.5) -> float:
    """Time shift (s) that best aligns ``y`` (Q, 2) with the intended path: argmin_tau |y(t) - x(t - tau)|."""
    taus = np.linspace(0.0, max_lag_s, 501)
    tt = np.clip(t[None, :] - taus[:, None], 0.0, intended.x[-1])
    err = np.mean(np.sum((intended(tt) - y[None]) ** 2, axis=-1), axis=1)
    return float(taus[int(np.argmin(err))])


def teach(
    robot: "Rig",
    hand_xy: np.ndarray,
    rate_hz: float = 50.0,
    seed: int | None = None,
    *,
    hand: HandModel | None = None,
    record_rate_hz: float = RECORD_RATE_HZ,
) -> TeachingRecord:
    """Simulate a person demonstrating ``hand_xy`` (P, 2) m, sampled at ``rate_hz``, by guiding the pen.

    The arm starts with the pen touching the table at the first point and the
    hand holding still for ``hand.settle_s``; then the hand follows the path.
    Returns the encoder recording at ``record_rate_hz`` (t[0] = 0 at the path's first sample).
    """
    wall0 = time.perf_counter()
    path = validate_path(hand_xy, rate_hz, name="hand_xy")
    check_in_area(path, robot.drawing_area_half_m, name="hand_xy")
    speed = np.linalg.norm(np.diff(path, axis=0), axis=1) * float(rate_hz)
    if speed.max() > MAX_HAND_SPEED_M_S:
        i = int(np.argmax(speed))
        raise PathError(
            f"hand_xy moves at {speed[i]:.2f} m/s between samples {i} and {i + 1}; expected <= "
            f"{MAX_HAND_SPEED_M_S} m/s, as fast as a person guides a robot arm while drawing"
        )
    hand = hand or HandModel()
    if not (np.isfinite(record_rate_hz) and 1.0 <= record_rate_hz <= 1.0 / robot.dt):
        raise SimError(f"record_rate_hz must be in [1, {1.0 / robot.dt:g}] Hz; got {record_rate_hz}")
    steps_per_record = 1.0 / (record_rate_hz * robot.dt)
    if abs(steps_per_record - round(steps_per_record)) > 1e-9:
        raise SimError(
            f"record_rate_hz = {record_rate_hz} Hz must divide the simulation rate {1.0 / robot.dt:g} Hz"
        )
    steps_per_record = int(round(steps_per_record))
    rng = robot.rng if seed is None else np.random.default_rng(seed)

    rate_hz = float(rate_hz)
    t_path = np.arange(len(path)) / rate_hz
    intended = CubicSpline(t_path, path, axis=0)
    T = t_path[-1]
    dt = robot.dt
    n_settle = int(np.ceil(hand.settle_s / dt))
    n_steps = n_settle + int(np.floor(T / dt + 1e-9))
    t_sim = (np.arange(n_steps) - n_settle + 1) * dt  # time after step k, path clock
    hand_xy_sim = hand_trajectory(intended, t_sim, dt, hand, rng)

    # start: the pen's nominal tip on the first point, pressed as when drawing
    q0 = robot.solve_ik(np.array([[*path[0], -robot.pen_plan.press_depth_m]]), label="hand path start")[0]
    previous_mode = robot._mode
    robot.set_control("compliant")
    try:
        robot.reset(q0)
        m, d = robot.model, robot.data
        world_T_table = robot.world_T_table
        R_tw = world_T_table[:3, :3]
        hand_world = hand_xy_sim @ R_tw[:, :2].T + world_T_table[:3, 3]  # (K, 3), on the surface
        # the grip sits this far above the tip along the pen; the hand holds it there, pushing down
        grip_height = float((np.linalg.inv(robot.link7_T_grip) @ robot.link7_T_tip)[2, 3])
        up = R_tw[:, 2]
        hand_world += up * grip_height
        world_R_pen_down = R_tw @ np.diag([-1.0, 1.0, -1.0])
        k_lin, d_lin = hand.grip_stiffness_n_m, hand.grip_damping_n_s_m
        k_rot, d_rot = hand.rot_stiffness_n_m_rad, hand.rot_damping_n_m_s_rad
        press = -hand.press_force_n * up
        pen, grip = robot.pen_body, robot.grip_site
        vel6 = np.zeros(6)
        xfrc = d.xfrc_applied
        n_rec = int(np.floor(T * record_rate_hz + 1e-9)) + 1
        q_rec = np.empty((n_rec, N_JOINTS))
        in_contact = np.zeros(n_steps, dtype=bool)
        tip, top = robot.tip_geom, robot.table_geom
        first_rec = n_settle - 1  # step after which t = 0
        if first_rec < 0:
            q_rec[0] = d.qpos[:N_JOINTS]
        ctrl, qpos = d.ctrl, d.qpos
        kin = robot.kin
        # hand guiding: the controller holds the arm against gravity from its model and feeds forward the
        # joint friction it believes in (viscous + Coulomb, sim.control.friction_torques) at the velocity
        # of its encoders, differenced and filtered, as its drawing controllers do
        hold = robot.compliant_torque_mode
        cm = robot.controller_model
        alpha = dt / (TEACH_VELOCITY_FILTER_S + dt)
        q_prev = encoder_reading(qpos[:N_JOINTS].copy(), robot.plant, None)  # a copy: not a view of the state
        v_f = np.zeros(N_JOINTS)
        # the loop's arithmetic, with its constants converted once: friction_torques(cm, v_f, 0) and
        # encoder_reading inlined (the same operations in the same order), and the grip's 3-vectors
        # (forces, np.cross) in Python floats, each component's products and sums in numpy's order
        armature_0 = np.asarray(cm.armature_kg_m2) * np.zeros(N_JOINTS)
        damping, coulomb = np.asarray(cm.damping_n_m_s), np.asarray(cm.frictionloss_n_m)
        quantum = robot.plant.encoder_resolution_rad
        gravity = pin.computeGeneralizedGravity if cm.compensates_gravity else None
        mdl, dat = kin.model, kin.data
        (d00, d01, d02), (d10, d11, d12), (d20, d21, d22) = world_R_pen_down.tolist()
        (h0, h1, h2), hand_rows = press.tolist(), hand_world.tolist()
        site_xpos, xmat, xipos, tanh, rint = d.site_xpos, d.xmat, d.xipos, np.tanh, np.rint
        object_velocity, site_obj, step = mujoco.mj_objectVelocity, mujoco.mjtObj.mjOBJ_SITE, mujoco.mj_step
        wrench = np.empty(6)
        for k in range(n_steps):
            if hold:
                # np.round without decimals is np.rint
                q_m = rint(qpos[:N_JOINTS] / quantum) * quantum if quantum > 0 else qpos[:N_JOINTS].copy()
                v_f += alpha * ((q_m - q_prev) / dt - v_f)
                q_prev = q_m
                tau = armature_0 + damping * v_f + coulomb * tanh(v_f / JOINT_FRICTION_SPEED_RAD_S)
                if gravity is not None:
                    tau += gravity(mdl, dat, q_m)
                ctrl[:N_JOINTS] = tau
            p0, p1, p2 = site_xpos[grip].tolist()
            object_velocity(m, d, site_obj, grip, vel6, 0)
            w0, w1, w2, v0, v1, v2 = vel6.tolist()
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = xmat[pen].tolist()
            x0, x1, x2 = hand_rows[k]
            # F = k_lin (hand - p) - d_lin v + press
            F0 = k_lin * (x0 - p0) - d_lin * v0 + h0
            F1 = k_lin * (x1 - p1) - d_lin * v1 + h1
            F2 = k_lin * (x2 - p2) - d_lin * v2 + h2
            # rot_err = 0.5 (R[:, 0] x D[:, 0] + R[:, 1] x D[:, 1] + R[:, 2] x D[:, 2]), D = world_R_pen_down
            e0 = 0.5 * ((r10 * d20 - r20 * d10) + (r11 * d21 - r21 * d11) + (r12 * d22 - r22 * d12))
            e1 = 0.5 * ((r20 * d00 - r00 * d20) + (r21 * d01 - r01 * d21) + (r22 * d02 - r02 * d22))
            e2 = 0.5 * ((r00 * d10 - r10 * d00) + (r01 * d11 - r11 * d01) + (r02 * d12 - r12 * d02))
            # torque = k_rot rot_err - d_rot w + (p - xipos) x F
            c0, c1, c2 = xipos[pen].tolist()
            a0, a1, a2 = p0 - c0, p1 - c1, p2 - c2
            wrench[:] = (F0, F1, F2,
                         (k_rot * e0 - d_rot * w0) + (a1 * F2 - a2 * F1),
                         (k_rot * e1 - d_rot * w1) + (a2 * F0 - a0 * F2),
                         (k_rot * e2 - d_rot * w2) + (a0 * F1 - a1 * F0))
            xfrc[pen] = wrench
            step(m, d)
            for i in range(d.ncon):
                c = d.contact
                if (c.geom1[i] == tip and c.geom2[i] == top) or (c.geom1[i] == top and c.geom2[i] == tip):
                    in_contact[k] = True
            j = k - first_rec
            if j >= 0 and j % steps_per_record == 0 and j // steps_per_record < n_rec:
                q_rec[j // steps_per_record] = d.qpos[:N_JOINTS]
            if k % 25 == 0 or k == n_steps - 1:
                check_step_state(robot, k, float(t_sim[k]))
        xfrc[pen] = 0.0
    finally:
        robot.set_control(previous_mode)

    t_rec = np.arange(n_rec) / record_rate_hz
    # what the encoders recorded; their noise is seeded with the hand when a seed is given
    enc_rng = robot.encoder_rng if seed is None else np.random.default_rng([seed, ENCODER_STREAM])
    q_rec = encoder_reading(q_rec, robot.plant, enc_rng)
    y = robot.table_xy_of_q(q_rec)
    dense = intended(np.linspace(0.0, T, max(2000, 20 * len(path))))
    dist = distance_to_polyline(y, dense)
    rec_steps = first_rec + np.arange(n_rec) * steps_per_record
    hand_rec = hand_xy_sim[np.clip(rec_steps, 0, n_steps - 1)]
    smooth = _moving_average(y, 5)
    down = t_sim >= 0.0
    return TeachingRecord(
        t=t_rec,
        y=y,
        q=q_rec,
        intended_t=t_path,
        intended=path.copy(),
        hand=hand_rec,
        contact_fraction=float(np.mean(in_contact[down])) if down.any() else float("nan"),
        max_distance_mm=float(dist.max() * 1e3),
        rms_distance_mm=float(np.sqrt(np.mean(dist**2)) * 1e3),
        lag_s=estimate_lag_s(t_rec, y, intended),
        noise_rms_mm=float(np.sqrt(np.mean(np.sum((y - smooth)[2:-2] ** 2, axis=1))) * 1e3) if n_rec > 4 else float("nan"),
        wall_time_s=time.perf_counter() - wall0,
    )


def _moving_average(y: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average of (Q, D) samples over ``n`` samples (edges padded by reflection)."""
    pad = n // 2
    yp = np.pad(y, ((pad, pad), (0, 0)), mode="reflect")
    c = np.cumsum(np.vstack([np.zeros((1, y.shape[1])), yp]), axis=0)
    return (c[n:] - c[:-n]) / n


def teach_partial(
    robot: "Rig",
    hand_xy: np.ndarray,
    on_path_xy: np.ndarray,
    rate_hz: float = 50.0,
    seed: int | None = None,
    *,
    tol_m: float = 0.003,
    **kwargs: Any,
) -> TeachingRecord:
    """Teach a partial demonstration ``hand_xy`` (P, 2) that starts and ends on ``on_path_xy`` (N, 2).

    Raises ``PathError`` when the demonstration's first or last sample is more
    than ``tol_m`` from the path it is meant to modify.
    """
    path = validate_path(hand_xy, rate_hz, name="hand_xy")
    base = np.asarray(on_path_xy, dtype=float)
    if base.ndim != 2 or base.shape[1] != 2 or len(base) < 2 or not np.all(np.isfinite(base)):
        raise PathError(f"on_path_xy must be a finite (N, 2) array with N >= 2; got shape {base.shape}")
    ends = distance_to_polyline(path[[0, -1]], base)
    for which, dist in zip(("starts", "ends"), ends):
        if dist > tol_m:
            raise PathError(
                f"a partial demonstration must start and end on the drawn path: it {which} {dist * 1e3:.1f} mm "
                f"away; expected <= {tol_m * 1e3:.1f} mm"
            )
    return teach(robot, path, rate_hz, seed, **kwargs)
