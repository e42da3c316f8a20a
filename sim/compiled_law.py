"""The computed-torque law compiled (numba): MuJoCo's control callback as one C function, no Python per step.

:mod:`sim.torque_loop` runs computed torque inside ``mujoco.rollout`` with its law as MuJoCo's
control callback; here that law is compiled, so a step costs the physics and a few hundred
floating-point operations: the encoder reading (noise, quantisation), the velocity filter, the
commanded acceleration and the recursive Newton-Euler algorithm (RNEA) of the iiwa's serial
chain, evaluated from the parameters of the Pinocchio model (Pinocchio stays the source of the
model; only its evaluation is compiled, and :func:`rnea` agrees with ``pin.rnea``).

A C callback receives only MuJoCo's model and data pointers. What one rollout's law reads and
writes (the data it belongs to, the qpos/qvel/ctrl addresses, its rows of references or noise,
its gains and filter state, the step counter, the failure flag) sits in one context table per
process, a module-level array the caller fills before the rollout (:meth:`CompiledLaw.arm`,
under the torque loop's lock) and clears after. The callback cannot raise: it returns at once
for another simulation's data or after a failure (a step beyond the rollout, a non-finite
torque), which it records for the caller to raise (:meth:`CompiledLaw.failure`).

The compiled code reaches the table through a linker symbol, not a baked-in address: the
symbol is bound to this process's table when this module is imported, before the code is
compiled or loaded, so numba's on-disk cache (``cache=True``: ``sim/__pycache__``, or numba's
user cache where that is read-only) is safe to share between processes. Importing this module imports numba and compiles the law (or loads it
from the cache): :mod:`sim.torque_loop` does so on the first computed-torque rollout, never
``import sim``; :data:`LOAD_SECONDS` says how long it took.
"""

from __future__ import annotations

import time

_WALL0 = time.perf_counter()

import numba  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from llvmlite import binding as _llvm, ir as _ir  # noqa: E402
from numba import types  # noqa: E402
from numba.extending import intrinsic  # noqa: E402

from .errors import SimError  # noqa: E402
from .kinematics import N_JOINTS  # noqa: E402

__all__ = ["CompiledLaw", "rnea", "rnea_params", "callback", "IDEAL", "MEASURED", "FAILED_STEP_OUT_OF_RANGE",
           "FAILED_TORQUE_NOT_FINITE", "LOAD_SECONDS", "LOADED_FROM_CACHE"]

#: the iiwa's joints, a literal here: the cached code freezes it (numba's cache follows this file only)
_N = 7
if N_JOINTS != _N:
    raise SimError(f"sim.compiled_law is written for {_N} joints; sim.kinematics has N_JOINTS = {N_JOINTS}")

IDEAL = 1
"""The law through the true state (the ideal plant)."""
MEASURED = 2
"""The law through the encoders (any other plant)."""
FAILED_STEP_OUT_OF_RANGE = 1
"""Failure code: the callback was called for a step beyond the rollout."""
FAILED_TORQUE_NOT_FINITE = 2
"""Failure code: a computed torque was not finite."""

# the model parameters per joint (rnea_params): the joint placement in its parent's frame (rotation,
# row-major, and translation), the unit axis, the body's mass, centre of mass and rotational inertia
# about it (in the joint's frame), the armature, the products R0 [u]x and (R0 u) u^T of Rodrigues'
# formula; then the gravity vector
_R0, _P0, _AX, _MASS, _COM, _IC, _ARM, _RX, _RU, _PJ = 0, 9, 12, 15, 16, 19, 28, 29, 38, 47
_NPARAM = _N * _PJ + 3
# the RNEA's work per body (the base, then each joint's): the placement's rotation at q, the velocity,
# acceleration, force (linear, angular), the momentum I v, a temporary (9)
_WR, _WV, _WA, _WF, _WH, _WT, _WJ = 0, 9, 15, 21, 27, 33, 42
# the context table, integers first: the law, the MjData it belongs to, the step counter and rollout
# length, the failure and its step; the addresses of qpos, qvel, ctrl, the parameters, three row tables
# (K, 7) (ideal: q_d, qd_d, qdd_d; measured: noise, a_ref0, unused), the torque log (ideal) and the
# filter state [c_prev, v_f] (measured)
(_MODE, _DATA, _STEP, _K, _FAIL, _FAIL_STEP, _QPOS, _QVEL, _CTRL, _PARAMS, _ROW1, _ROW2, _ROW3, _TAU,
 _STATE, _NCI) = range(16)
# then the floats: the gains, the encoder's quantum (0: none) and the filter's constants
_KP, _KD, _QUANTUM, _KEEP, _GAIN, _SCALE, _NCF = range(7)
# then the callback's scratch: q, v, a, tau (7 each) and the RNEA's work
_NWORK = 4 * _N + (_N + 1) * _WJ

#: the context table, allocated once per process and bound to the symbol the compiled code reads
_TABLE = np.zeros(_NCI + _NCF + _NWORK, dtype=np.int64)
_CI, _CF = _TABLE[:_NCI], _TABLE[_NCI:_NCI + _NCF].view(np.float64)
_SYMBOL = "dmpplus_sim_compiled_law_context"
_llvm.add_symbol(_SYMBOL, _TABLE.ctypes.data)

_AXES = {"JointModelRX": (1.0, 0.0, 0.0), "JointModelRY": (0.0, 1.0, 0.0), "JointModelRZ": (0.0, 0.0, 1.0)}


@intrinsic
def _context_address(typingctx):
    """The context table's address: the external symbol, bound in each process at import."""
    def codegen(context, builder, signature, args):
        try:
            table = builder.module.get_global(_SYMBOL)
        except KeyError:
            table = _ir.GlobalVariable(builder.module, _ir.IntType(64), name=_SYMBOL)  # a declaration
        return builder.ptrtoint(table, _ir.IntType(64))
    return types.int64(), codegen


@intrinsic
def _f8_pointer(typingctx, address):
    sig = types.CPointer(types.float64)(types.int64)
    return sig, lambda context, builder, s, args: builder.inttoptr(args[0], context.get_value_type(s.return_type))


@intrinsic
def _i8_pointer(typingctx, address):
    sig = types.CPointer(types.int64)(types.int64)
    return sig, lambda context, builder, s, args: builder.inttoptr(args[0], context.get_value_type(s.return_type))


@intrinsic
def _address_of(typingctx, pointer):
    return types.int64(types.voidptr), lambda context, builder, s, args: builder.ptrtoint(args[0], _ir.IntType(64))


_jit = numba.njit(error_model="numpy", cache=True)


def rnea_params(model: pin.Model) -> np.ndarray:
    """The parameters the compiled RNEA reads, from a Pinocchio model of a 7-joint serial chain of revolute joints.

    Raises ``SimError`` for any other model (another joint type, a branch, joints out of order).
    """
    if model.njoints != _N + 1 or model.nq != _N or model.nv != _N:
        raise SimError(f"the compiled RNEA needs a {_N}-joint chain; got a model with {model.njoints - 1} "
                       f"joints, nq = {model.nq}, nv = {model.nv}")
    p = np.zeros(_NPARAM)
    for j in range(_N):
        i = j + 1
        joint = model.joints[i]
        kind = joint.shortname()
        if kind in _AXES:
            axis = np.array(_AXES[kind])
        elif kind == "JointModelRevoluteUnaligned":
            axis = np.asarray(joint.extract().axis, dtype=float)
        else:
            raise SimError(f"the compiled RNEA handles revolute joints; joint {i} is a {kind}")
        if model.parents[i] != i - 1 or joint.idx_q != j or joint.idx_v != j:
            raise SimError(f"the compiled RNEA needs a serial chain in order; joint {i} has parent "
                           f"{model.parents[i]}, idx_q {joint.idx_q}, idx_v {joint.idx_v}")
        o = j * _PJ
        placement, inertia = model.jointPlacements[i], model.inertias[i]
        p[o + _R0:o + _R0 + 9] = placement.rotation.ravel()
        p[o + _P0:o + _P0 + 3] = placement.translation
        p[o + _AX:o + _AX + 3] = axis
        p[o + _MASS] = inertia.mass
        p[o + _COM:o + _COM + 3] = inertia.lever
        p[o + _IC:o + _IC + 9] = inertia.inertia.ravel()
        p[o + _ARM] = model.armature[j]
        skew = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
        p[o + _RX:o + _RX + 9] = (placement.rotation @ skew).ravel()
        p[o + _RU:o + _RU + 9] = np.outer(placement.rotation @ axis, axis).ravel()
    p[_N * _PJ:] = model.gravity.linear
    return p


def rnea(params: np.ndarray, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """The compiled RNEA, ``tau = M(q) a + C(q, v) v + g(q)`` (N m), for the parameters of :func:`rnea_params`."""
    arrays = [np.ascontiguousarray(x, dtype=float) for x in (params, q, v, a)]
    if arrays[0].shape != (_NPARAM,) or any(x.shape != (_N,) for x in arrays[1:]):
        raise SimError(f"rnea needs params ({_NPARAM},) and q, v, a ({_N},); got "
                       f"{[x.shape for x in arrays]}")
    tau = np.empty(_N)
    _rnea_into(*arrays, tau, np.empty((_N + 1) * _WJ))
    return tau


def callback():
    """The compiled control callback: a ctypes function pointer ``void(const mjModel*, mjData*)``."""
    return _law.ctypes


class CompiledLaw:
    """One rollout's compiled law: the arrays it reads and writes, put in the context table by :meth:`arm`.

    ``rows`` are three (K, 7) arrays (ideal: q_d, qd_d, qdd_d; measured: encoder noise, the
    reference part of the commanded acceleration, unused); ``tau`` (K, 7) receives the ideal
    law's torques; ``state`` (14,) holds the measured law's previous encoder counts and
    filtered velocity. The object keeps every array alive while the law is armed.
    """

    def __init__(self, mode: int, data, params: np.ndarray, gains: tuple[float, float], rows: tuple,
                 *, tau: np.ndarray | None = None, state: np.ndarray | None = None,
                 encoder: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)) -> None:
        if mode not in (IDEAL, MEASURED):
            raise SimError(f"mode must be IDEAL ({IDEAL}) or MEASURED ({MEASURED}); got {mode!r}")
        self.rows = [np.ascontiguousarray(r, dtype=float) for r in rows]
        K = len(self.rows[0])
        if len(self.rows) != 3 or any(r.shape != (K, _N) for r in self.rows):
            raise SimError(f"rows must be three (K, 7) arrays; got {[r.shape for r in self.rows]}")
        self.params = np.ascontiguousarray(params, dtype=float)
        self.tau = tau if tau is not None else np.zeros((1, _N))
        self.state = state if state is not None else np.zeros(2 * _N)
        if self.params.shape != (_NPARAM,) or self.state.shape != (2 * _N,) or not (
                self.tau.flags.c_contiguous and self.tau.dtype == float and self.state.flags.c_contiguous):
            raise SimError("params, tau and state must be contiguous float arrays of the compiled law's shapes")
        if mode == IDEAL and self.tau.shape != (K, _N):
            raise SimError(f"the ideal law logs its torques in a ({K}, 7) array; got {self.tau.shape}")
        self.mode, self.data, self.steps = mode, data, K
        self.floats = np.array([*gains, *encoder], dtype=float)

    def arm(self) -> None:
        """Fill the context table: from now the callback runs this law on this rollout's data."""
        d = self.data
        ints = [0, d._address, 0, self.steps, 0, -1, d.qpos.ctypes.data, d.qvel.ctypes.data, d.ctrl.ctypes.data,
                self.params.ctypes.data, *(r.ctypes.data for r in self.rows), self.tau.ctypes.data,
                self.state.ctypes.data]
        _CF[:] = self.floats
        _CI[:] = ints
        _CI[_MODE] = self.mode  # last: the law is armed once the rest is in place

    @staticmethod
    def disarm() -> None:
        """Clear the law from the context table: the callback does nothing from now."""
        _CI[_MODE] = 0

    @staticmethod
    def failure() -> tuple[int, int]:
        """The recorded failure (0, or a ``FAILED_*`` code) and the step it happened at."""
        return int(_CI[_FAIL]), int(_CI[_FAIL_STEP])

    @staticmethod
    def steps_run() -> int:
        """How many steps the law has run (its step counter)."""
        return int(_CI[_STEP])


@_jit
def _rnea_into(P, q, v, a, tau, W):
    """Featherstone's RNEA in each joint's frame, Pinocchio's conventions: motions and forces [linear,
    angular]; the base (block 0 of W) at rest, accelerating at -gravity; the armature times qddot added.
    One function (cross products written out, (i + 1) % 3 and (i + 2) % 3): numba compiles it at once."""
    for i in range(_WJ):
        W[i] = 0.0
    for i in range(3):
        W[_WA + i] = -P[_N * _PJ + i]
    for j in range(_N):
        o, w, b = j * _PJ, (j + 1) * _WJ, j * _WJ
        c, s = np.cos(q[j]), np.sin(q[j])
        # the placement at q: R = R0 Rj, Rj the rotation about the unit axis u by q (Rodrigues):
        # R = c R0 + s R0 [u]x + (1 - c) (R0 u) u^T, the three matrices from rnea_params
        for i in range(9):
            W[w + _WR + i] = c * P[o + _R0 + i] + s * P[o + _RX + i] + (1.0 - c) * P[o + _RU + i]
        # the parent's velocity and acceleration in this frame (SE3 actInv: R^T (x_lin - p x x_ang), R^T x_ang)
        for x in (_WV, _WA):
            for i in range(3):
                i1, i2 = (i + 1) % 3, (i + 2) % 3
                W[w + _WT + i] = W[b + x + i] - (P[o + _P0 + i1] * W[b + x + 3 + i2] - P[o + _P0 + i2] * W[b + x + 3 + i1])
            for i in range(3):
                W[w + x + i] = 0.0
                W[w + x + 3 + i] = 0.0
                for k in range(3):
                    W[w + x + i] += W[w + _WR + 3 * k + i] * W[w + _WT + k]
                    W[w + x + 3 + i] += W[w + _WR + 3 * k + i] * W[b + x + 3 + k]
        for i in range(3):  # + S qdot, S qddot (S = [0, u]), then + v x (S qdot), the joint's bias acceleration
            W[w + _WV + 3 + i] += P[o + _AX + i] * v[j]
            W[w + _WA + 3 + i] += P[o + _AX + i] * a[j]
        for i in range(3):
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            u1, u2 = P[o + _AX + i1] * v[j], P[o + _AX + i2] * v[j]
            W[w + _WA + i] += W[w + _WV + i1] * u2 - W[w + _WV + i2] * u1
            W[w + _WA + 3 + i] += W[w + _WV + 3 + i1] * u2 - W[w + _WV + 3 + i2] * u1
        # h = I v, then f = I a (the spatial inertia: mass m, centre of mass c, rotational inertia Ic about
        # it: [m (x_lin - c x x_ang), Ic x_ang + c x f_lin])
        for x, z in ((_WV, _WH), (_WA, _WF)):
            for i in range(3):
                i1, i2 = (i + 1) % 3, (i + 2) % 3
                W[w + z + i] = P[o + _MASS] * (W[w + x + i] - (P[o + _COM + i1] * W[w + x + 3 + i2]
                                                               - P[o + _COM + i2] * W[w + x + 3 + i1]))
            for i in range(3):
                i1, i2 = (i + 1) % 3, (i + 2) % 3
                W[w + z + 3 + i] = (P[o + _COM + i1] * W[w + z + i2] - P[o + _COM + i2] * W[w + z + i1])
                for k in range(3):
                    W[w + z + 3 + i] += P[o + _IC + 3 * i + k] * W[w + x + 3 + k]
        # f += v x* h: [w x h_lin, w x h_ang + v_lin x h_lin]
        for i in range(3):
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            W[w + _WF + i] += W[w + _WV + 3 + i1] * W[w + _WH + i2] - W[w + _WV + 3 + i2] * W[w + _WH + i1]
            W[w + _WF + 3 + i] += (W[w + _WV + 3 + i1] * W[w + _WH + 3 + i2] - W[w + _WV + 3 + i2] * W[w + _WH + 3 + i1]
                                   + W[w + _WV + i1] * W[w + _WH + i2] - W[w + _WV + i2] * W[w + _WH + i1])
    for j in range(_N - 1, -1, -1):
        o, w, b = j * _PJ, (j + 1) * _WJ, j * _WJ
        tau[j] = P[o + _ARM] * a[j]
        for i in range(3):
            tau[j] += P[o + _AX + i] * W[w + _WF + 3 + i]
        # the parent takes the force through the placement (SE3 act: R f_lin, R f_ang + p x R f_lin)
        for i in range(3):
            W[w + _WT + i] = 0.0
            for k in range(3):
                W[w + _WT + i] += W[w + _WR + 3 * i + k] * W[w + _WF + k]
                W[b + _WF + 3 + i] += W[w + _WR + 3 * i + k] * W[w + _WF + 3 + k]
        for i in range(3):
            i1, i2 = (i + 1) % 3, (i + 2) % 3
            W[b + _WF + i] += W[w + _WT + i]
            W[b + _WF + 3 + i] += P[o + _P0 + i1] * W[w + _WT + i2] - P[o + _P0 + i2] * W[w + _WT + i1]


@numba.cfunc(types.void(types.voidptr, types.voidptr), error_model="numpy", cache=True)
def _law(m_ptr, d_ptr):  # MuJoCo's control callback, once per step after the velocity stage
    base = _context_address()
    ci = numba.carray(_i8_pointer(base), (_NCI,))
    if ci[_MODE] == 0 or ci[_FAIL] != 0 or _address_of(d_ptr) != ci[_DATA]:
        return  # not armed, failed before, or another simulation's data
    k = ci[_STEP]
    if k < 0 or k >= ci[_K]:
        ci[_FAIL_STEP], ci[_FAIL] = k, FAILED_STEP_OUT_OF_RANGE
        return
    cf = numba.carray(_f8_pointer(base + 8 * _NCI), (_NCF,))
    work = numba.carray(_f8_pointer(base + 8 * (_NCI + _NCF)), (_NWORK,))
    P = numba.carray(_f8_pointer(ci[_PARAMS]), (_NPARAM,))
    qpos = numba.carray(_f8_pointer(ci[_QPOS]), (_N,))
    qvel = numba.carray(_f8_pointer(ci[_QVEL]), (_N,))
    ctrl = numba.carray(_f8_pointer(ci[_CTRL]), (_N,))
    row1 = numba.carray(_f8_pointer(ci[_ROW1] + 8 * _N * k), (_N,))
    row2 = numba.carray(_f8_pointer(ci[_ROW2] + 8 * _N * k), (_N,))
    q, vel, acc, tau, W = work[0:_N], work[_N:2 * _N], work[2 * _N:3 * _N], work[3 * _N:4 * _N], work[4 * _N:]
    kp, kd = cf[_KP], cf[_KD]
    if ci[_MODE] == IDEAL:  # qddot_d + Kp (q_d - q) + Kd (qdot_d - qdot), through the true state
        row3 = numba.carray(_f8_pointer(ci[_ROW3] + 8 * _N * k), (_N,))
        for j in range(_N):
            q[j], vel[j] = qpos[j], qvel[j]
            acc[j] = row3[j] + kp * (row1[j] - q[j])
            acc[j] = acc[j] + kd * (row2[j] - vel[j])
        _rnea_into(P, q, vel, acc, tau, W)
        log = numba.carray(_f8_pointer(ci[_TAU] + 8 * _N * k), (_N,))
        for j in range(_N):
            if not np.isfinite(tau[j]):
                ci[_FAIL_STEP], ci[_FAIL] = k, FAILED_TORQUE_NOT_FINITE
                return
        for j in range(_N):
            ctrl[j] = tau[j]
            log[j] = tau[j]
    else:  # through the encoders: counts c, q_m = s c, the filtered velocity, the reference part a_ref0
        state = numba.carray(_f8_pointer(ci[_STATE]), (2 * _N,))
        quantum, keep, gain, scale = cf[_QUANTUM], cf[_KEEP], cf[_GAIN], cf[_SCALE]
        for j in range(_N):
            count = qpos[j] + row1[j]
            if quantum > 0.0:
                count = np.rint(count / quantum)
            # the filter's rows of sim.torque_loop's matrix: v_f' = (1 - alpha) v_f - g c_prev + g c
            v_new = keep * state[_N + j] + (-gain) * state[j] + gain * count
            q[j] = scale * count
            acc[j] = ((-kd * keep) * state[_N + j] + (kd * gain) * state[j] + (-kp * scale - kd * gain) * count
                      + row2[j])
            vel[j] = v_new
            state[j] = count
        _rnea_into(P, q, vel, acc, tau, W)
        for j in range(_N):
            state[_N + j] = vel[j]
            if not np.isfinite(ctrl[j] + tau[j]):
                ci[_FAIL_STEP], ci[_FAIL] = k, FAILED_TORQUE_NOT_FINITE
                return
        for j in range(_N):
            ctrl[j] += tau[j]
    ci[_STEP] = k + 1


LOAD_SECONDS = time.perf_counter() - _WALL0
"""The wall time (s) this module's import took in this process: numba's import and the law compiled or loaded."""
LOADED_FROM_CACHE = bool(_law.cache_hits)
"""Whether the law came from numba's on-disk cache (else it was compiled in this process)."""
