"""Computed torque on the simulated arm, its law run inside ``mujoco.rollout`` as MuJoCo's control callback.

The ideal plant closes the loop through the true state, any other plant through the encoders
(noise, quantisation, the filtered difference of the angles); :mod:`sim.tracking` dispatches here.
The law runs compiled (:mod:`sim.compiled_law`, numba: no Python per step) where numba imports
and the Pinocchio model is a chain of revolute joints, else as the Python law written here with
Pinocchio's RNEA, which is also the reference the compiled one is tested against.
"""

from __future__ import annotations

import ctypes
import itertools
import threading
import time

import mujoco
import numpy as np
import pinocchio as pin

from .control import interp_rows, friction_torques, pen_contact_torques, pen_force
from .errors import SimError, UnstableSimulationError
from .kinematics import N_JOINTS
from .rig import Rig
from .steplog import StepLog, check_log, log_from_sensors, rollout_chunked

__all__ = ["VELOCITY_FILTER_S", "LAWS", "DEFAULT_LAW", "resolve_law", "rollout_with_law", "simulate_ct_ideal",
           "simulate_ct_measured"]

#: time constant (s) of the first-order filter on the differentiated encoder angles (computed torque)
VELOCITY_FILTER_S = 0.001
#: the computed-torque laws: compiled (sim.compiled_law), the Python law; "auto": compiled where it can run
LAWS = ("auto", "compiled", "python")
#: the law a computed-torque rollout runs unless it is given one
DEFAULT_LAW = "auto"


#: one closed-loop rollout at a time per process: MuJoCo's control callback is global
_LAW_LOCK = threading.Lock()
#: MuJoCo's mjfGeneric(const mjModel*, mjData*): a C callback costs ~2 us a step less than a
#: Python callable, which the bindings wrap with the model and data objects at every call
_LAW_CALLBACK = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)


def _compiled_rnea_params():
    """``sim.compiled_law.rnea_params`` (on first use numba imported, the law compiled or loaded from its cache), or None without numba."""
    try:
        import numba  # noqa: F401  (missing, or not importable here: a numpy it does not support, say)
    except ImportError:
        return None
    from .compiled_law import rnea_params

    return rnea_params


def resolve_law(robot: "Rig", law: str | None = None) -> str:
    """The law a computed-torque rollout of ``robot`` runs: ``"compiled"`` or ``"python"``.

    ``law`` (default :data:`DEFAULT_LAW`): ``"auto"`` is the compiled law where numba imports and
    ``robot``'s Pinocchio model is a 7-joint chain of revolute joints, else the Python law;
    ``"compiled"`` raises ``SimError`` where it cannot run.
    """
    law = DEFAULT_LAW if law is None else law
    if law not in LAWS:
        raise SimError(f"law must be one of {LAWS}; got {law!r}")
    if law == "python":
        return law
    rnea_params = _compiled_rnea_params()
    if rnea_params is None:
        if law == "compiled":
            raise SimError("the compiled computed-torque law needs numba (pip install numba); law='python' runs without")
        return "python"
    try:
        rnea_params(robot.kin.model)
    except SimError:
        if law == "compiled":
            raise
        return "python"
    return "compiled"


def _step_error(k: int, K: int) -> Exception:
    return SimError(f"the computed-torque law was called for step {k} of a {K}-step rollout; expected one call per step")


def _torque_error(robot: "Rig", t0: float, k: int) -> Exception:
    return UnstableSimulationError(
        f"simulation went unstable at step {k} (t = {t0 + k * robot.dt:.3f} s on the path clock): the computed "
        "torque is not finite; expected finite joint torques")


class _PythonLaw:
    """A law written in Python, as MuJoCo's control callback through a ctypes trampoline.

    The law appends each step's torque (7,) to ``torques`` and its exception to ``failure``;
    after each chunk the new torques are checked at once (a NaN or an infinity is raised as the
    compiled law's is, at its step), then the exception is raised.
    """

    def __init__(self, law, failure: list, torques: list, robot: "Rig", t0: float) -> None:
        self.callback, self.failure, self.torques, self.robot, self.t0 = _LAW_CALLBACK(law), failure, torques, robot, t0
        self.checked = 0

    def arm(self) -> None:
        pass

    def disarm(self) -> None:
        pass

    def raise_failure(self) -> None:
        new = self.torques[self.checked:]
        if new:
            bad = ~np.isfinite(np.array(new)).all(axis=1)
            if bad.any():
                raise _torque_error(self.robot, self.t0, self.checked + int(np.argmax(bad)))
            self.checked = len(self.torques)
        if self.failure:
            raise self.failure[0]

    def steps_run(self) -> int:
        return len(self.torques)


class _CompiledLaw:
    """The compiled law of one rollout (``sim.compiled_law.CompiledLaw``), its failures raised as the Python law's."""

    def __init__(self, law, robot: "Rig", t0: float) -> None:
        from .compiled_law import FAILED_STEP_OUT_OF_RANGE, FAILED_TORQUE_NOT_FINITE, callback

        self.law, self.robot, self.t0 = law, robot, t0
        self.callback, self.codes = callback(), (FAILED_STEP_OUT_OF_RANGE, FAILED_TORQUE_NOT_FINITE)

    def arm(self) -> None:
        self.law.arm()

    def disarm(self) -> None:
        self.law.disarm()

    def raise_failure(self) -> None:
        code, k = self.law.failure()
        if code == self.codes[0]:
            raise _step_error(k, self.law.steps)
        if code == self.codes[1]:
            raise _torque_error(self.robot, self.t0, k)

    def steps_run(self) -> int:
        return self.law.steps_run()


def rollout_with_law(robot: "Rig", law, ctrl: np.ndarray, t0: float) -> tuple[np.ndarray, float]:
    """Step ``robot`` from path time ``t0`` through ``len(ctrl)`` steps in ``mujoco.rollout``, closed by ``law``.

    ``ctrl`` (K, nu) is written into the controls before each step; then MuJoCo calls
    ``law.callback(model_address, data_address)`` (a C function pointer) inside the step as its
    control callback (``mjcb_control``: after the position and velocity stages, before the
    actuation, so the law reads the state at t_k and writes ``robot.data.ctrl``), with no Python
    loop around the physics. ``law.arm()`` and ``law.disarm()`` run around the rollout under the
    lock that keeps one closed-loop rollout per process. A C callback cannot raise: the law
    returns at once for another simulation's data and once it has failed, and keeps its failure
    (an exception of a Python law, a Ctrl-C included), which ``law.raise_failure()`` raises at the
    end of the chunk (``robot.rollout_chunk_steps``). The rollout records the sensors (K,
    nsensordata); the recorded steps are checked for NaN, runaway speeds and resets
    (``UnstableSimulationError``), and the law must have run every step (``SimError``). The live
    state ends at the last step's. Returns the sensors and the rollout's wall time.
    """
    m, d = robot.model, robot.data
    if len(ctrl) == 0:
        return np.empty((0, m.nsensordata)), 0.0
    spec = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
    state0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, state0, spec)

    def after_chunk(_: int) -> None:
        law.raise_failure()

    with _LAW_LOCK:
        previous = mujoco.get_mjcb_control()
        law.arm()
        mujoco.set_mjcb_control(law.callback)
        try:
            wall0 = time.perf_counter()
            state, sens = rollout_chunked(m, d, state0, ctrl, robot.rollout_chunk_steps, after_chunk)
            wall = time.perf_counter() - wall0
        finally:
            mujoco.set_mjcb_control(previous)
            law.disarm()
    mujoco.mj_setState(m, d, state[-1], spec)
    mujoco.mj_forward(m, d)
    a = robot.sensor_adr
    check_log(robot, t0 + robot.dt * np.arange(len(ctrl)), sens[:, a["q"]], sens[:, a["qd"]])
    if law.steps_run() != len(ctrl):  # a law that skipped steps would leave a log without its torques
        raise SimError(f"the computed-torque law ran {law.steps_run()} of the rollout's {len(ctrl)} steps; "
                       "expected one call per step on the robot's own MjData")
    return sens, wall


def simulate_ct_ideal(
    robot: "Rig", t0: float, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray, *, law: str | None = None
) -> StepLog:
    """Computed torque on the ideal plant: the loop closes through the true state.

    ``tau = RNEA(q, qdot, qddot_d + Kp (q_d - q) + Kd (qdot_d - qdot))`` each step, as MuJoCo's
    control callback inside ``mujoco.rollout``; contacts are read from the ink sensor. ``law``:
    which law runs (:func:`resolve_law`).
    """
    m, d = robot.model, robot.data
    K = len(q_d)
    model_p, data_p = robot.kin.model, robot.kin.data
    if resolve_law(robot, law) == "compiled":
        from .compiled_law import IDEAL, CompiledLaw, rnea_params

        taus = np.empty((K, N_JOINTS))
        c_law = CompiledLaw(IDEAL, d, rnea_params(model_p), (robot.ct_omega**2, 2.0 * robot.ct_omega),
                            (q_d, qd_d, qdd_d), tau=taus)
        sens, wall = rollout_with_law(robot, _CompiledLaw(c_law, robot, t0), np.zeros((K, m.nu)), t0)
        return log_from_sensors(robot, t0, sens, taus, wall)
    kp, kd = np.full(N_JOINTS, robot.ct_omega**2), np.full(N_JOINTS, 2.0 * robot.ct_omega)
    q, v, ctrl_j = d.qpos[:N_JOINTS], d.qvel[:N_JOINTS], d.ctrl[:N_JOINTS]
    e, a_ref = np.empty(N_JOINTS), np.empty(N_JOINTS)
    rnea, add, sub, mul, copyto = pin.rnea, np.add, np.subtract, np.multiply, np.copyto
    taus: list[np.ndarray] = []
    rows = zip(q_d, qd_d, qdd_d)
    address, failure = d._address, []

    def py_law(m_ptr: int, d_ptr: int) -> None:  # MuJoCo's control callback (see rollout_with_law)
        if d_ptr != address or failure:
            return
        try:
            q_d_k, qd_d_k, qdd_d_k = next(rows)
            add(qdd_d_k, mul(kp, sub(q_d_k, q, e), e), a_ref)  # qddot_d + Kp (q_d - q)
            add(a_ref, mul(kd, sub(qd_d_k, v, e), e), a_ref)  # ... + Kd (qdot_d - qdot)
            tau = rnea(model_p, data_p, q, v, a_ref)  # a new array each call: kept as the log
            copyto(ctrl_j, tau)
            taus.append(tau)
        except StopIteration:
            failure.append(_step_error(len(taus), K))
        except BaseException as exc:
            failure.append(exc)

    sens, wall = rollout_with_law(robot, _PythonLaw(py_law, failure, taus, robot, t0), np.zeros((K, m.nu)), t0)
    return log_from_sensors(robot, t0, sens, np.array(taus).reshape(K, N_JOINTS), wall)


def simulate_ct_measured(
    robot: "Rig", t0: float, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray, *, law: str | None = None
) -> StepLog:
    """Computed torque on a non-ideal plant: the loop closes through the encoders.

    Each step: encoder angles q_m (true + noise, quantised), velocity v_f = first-order filter
    (time constant VELOCITY_FILTER_S) of their difference (FRI reports positions only), and

        tau = RNEA(q_m, v_f, qddot_r + Kp (q_d - q_m) + Kd (qdot_d(t - lag) - v_f)) + tau_ff(r)

    with feedback against the reference at the measurement's time (lag: the filter's), and the
    feed-forward (qddot, believed joint friction and armature, pen contact) read ahead by the
    delay the controller believes in (r = k + lead), so it lands on time through the plant's
    actuator delay. Contacts are read from the ink sensor, as in the rollout. ``law``: which law
    runs (:func:`resolve_law`).
    """
    m, d = robot.model, robot.data
    K = len(q_d)
    dt = robot.dt
    plant, cm = robot.plant, robot.controller_model
    kp, kd = robot.ct_omega**2, 2.0 * robot.ct_omega
    model_p, data_p = robot.kin.model, robot.kin.data
    lead = int(round(cm.loop_delay_s / dt))
    ref = np.minimum(np.arange(K) + lead, K - 1)
    qd_r, qdd_r = qd_d[ref], qdd_d[ref]
    tau_ff = friction_torques(cm, qd_r, qdd_r)
    if robot.servo_feedforward == "contact":
        stride = max(1, int(round(0.01 / dt)))
        idx = np.unique(np.r_[np.arange(0, K, stride), K - 1])
        tau_ff += interp_rows(idx, pen_contact_torques(robot, q_d[ref][idx], qd_r[idx], pen_force(robot)), K)
    alpha = dt / (VELOCITY_FILTER_S + dt)
    v_lag = int(round((VELOCITY_FILTER_S + 0.5 * dt) / dt))
    # the reference part of the commanded acceleration, precomputed: qddot_r + Kp q_d + Kd qdot_d(t - lag)
    a_ref0 = qdd_r + kp * q_d + kd * qd_d[np.maximum(np.arange(K) - v_lag, 0)]
    noise = (robot.encoder_rng.normal(0.0, plant.encoder_noise_rad, (K, N_JOINTS))
             if plant.encoder_noise_rad > 0 else np.zeros((K, N_JOINTS)))
    quantum = plant.encoder_resolution_rad
    quantise = quantum > 0
    # The encoders in counts c = rint((q + noise) / quantum) (sim.plant.encoder_reading; without
    # quantisation c = q + noise, one count = 1 rad). Everything linear after them is one matrix:
    # z = [v_f, c_prev, c] (21,) -> A z = [q_m, acc_fb, v_f', c] (28,) with
    #     q_m = s c,  v_f' = (1 - alpha) v_f + (alpha s / dt) (c - c_prev),  acc_fb = -Kp q_m - Kd v_f'
    # (s: the quantum), so a step costs a few calls instead of a dozen (the same law to float
    # rounding; q_m is exactly s c). Two buffers alternate: A z is written where the next step's z
    # starts, [q_m | acc | v_f' | c_prev | c], so v_f' and c_prev land in place.
    s = quantum if quantise else 1.0
    g = alpha * s / dt
    eye = np.eye(N_JOINTS)
    A = np.zeros((4 * N_JOINTS, 3 * N_JOINTS))
    A[0:7, 14:21] = s * eye
    A[14:21, 0:7] = (1.0 - alpha) * eye
    A[14:21, 7:14] = -g * eye
    A[14:21, 14:21] = g * eye
    A[7:14] = -kp * A[0:7] - kd * A[14:21]
    A[21:28, 14:21] = eye
    c0 = d.qpos[:N_JOINTS] / quantum if quantise else d.qpos[:N_JOINTS].copy()
    c0 = np.rint(c0) if quantise else c0
    ctrl = np.zeros((K, m.nu))
    ctrl[:, robot.actuator_ids] = tau_ff
    if resolve_law(robot, law) == "compiled":  # the same law, the filter's rows of A written out
        from .compiled_law import MEASURED, CompiledLaw, rnea_params

        c_law = CompiledLaw(MEASURED, d, rnea_params(model_p), (kp, kd), (noise, a_ref0, noise),
                            state=np.r_[c0, np.zeros(N_JOINTS)], encoder=(quantum if quantise else 0.0, 1.0 - alpha, g, s))
        sens, wall = rollout_with_law(robot, _CompiledLaw(c_law, robot, t0), ctrl, t0)
        return log_from_sensors(robot, t0, sens, sens[:, robot.sensor_adr["jtau"]].copy(), wall)
    buf = np.zeros((2, 5 * N_JOINTS))
    buf[0, 21:28] = c0
    # per step parity: (c, z, A z, acc, q_m, v_f')
    views = [(buf[p, 28:35], buf[p, 14:35], buf[1 - p, 0:28], buf[1 - p, 7:14], buf[1 - p, 0:7],
              buf[1 - p, 14:21]) for p in (0, 1)]
    q_j, ctrl_j = d.qpos[:N_JOINTS], d.ctrl[:N_JOINTS]
    rnea, dot = pin.rnea, A.dot
    add, div, rint = np.add, np.divide, np.rint
    quanta = np.full(N_JOINTS, quantum)  # an array: numpy divides by it faster than by a Python float
    rows = zip(noise, a_ref0, itertools.cycle(views))
    taus: list[np.ndarray] = []

    # The law runs as MuJoCo's control callback inside each step of mujoco.rollout (after the
    # position and velocity stages, before the actuation: the state it reads is the one at t_k),
    # which also records the sensors; the rollout's controls put the feed-forward tau_ff(k) in
    # ctrl first, the law adds the RNEA to it.
    address, failure = d._address, []

    def py_law(m_ptr: int, d_ptr: int) -> None:  # MuJoCo's control callback (see rollout_with_law)
        if d_ptr != address or failure:
            return
        try:
            noise_k, a_ref0_k, (c, z, out, acc, q_m, v_f) = next(rows)
            add(q_j, noise_k, c)  # the encoders: noisy, quantised
            if quantise:
                rint(div(c, quanta, c), c)
            dot(z, out)
            add(acc, a_ref0_k, acc)
            tau = rnea(model_p, data_p, q_m, v_f, acc)  # a new array each call: kept for the checks
            add(ctrl_j, tau, ctrl_j)
            taus.append(tau)
        except StopIteration:
            failure.append(_step_error(K, K))
        except BaseException as exc:
            failure.append(exc)

    sens, wall = rollout_with_law(robot, _PythonLaw(py_law, failure, taus, robot, t0), ctrl, t0)
    # the torque the joints received (delayed, clamped at the limits)
    return log_from_sensors(robot, t0, sens, sens[:, robot.sensor_adr["jtau"]].copy(), wall)
