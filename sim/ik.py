"""Inverse kinematics of the pen tip with Pinocchio: damped least squares + exact null-space posture.

Each iteration (Newton step on SE(3), error expressed in the current tip frame):

    e   = log6(base_T_tip(q)^-1 base_T_target)                  (6,)
    dq  = J^T (J J^T + lambda^2 I)^-1 e                         damped least squares
        + n n^T / (n . n) k_post (q_post - q)                   exact null-space projector I - J^+ J,
                                                                n = generalised cross product of J's rows
    q  <- clip(q + dq, lower + margin, upper - margin)

The posture term is projected with the exact projector ``I - J^+ J`` (not the
damped pseudo-inverse, which leaks into the task and stalls convergence). A path
is solved sample by sample, each warm-started by extrapolating the previous two solutions, so
the joint path is continuous. Arrays of samples are ``(P, D)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
import pinocchio as pin

from .errors import IKError, SimError
from .kinematics import N_JOINTS, ArmKinematics

__all__ = ["IKOptions", "IKSolution", "solve_pose", "solve_path"]


_EYE6 = np.eye(6)
_EYE3 = np.eye(3)
_ORTHO_TOL = 1e-9 + 1e-5 * _EYE3  # np.allclose's atol + rtol |b| against the identity
# columns of J kept for each of the 7 cofactors of the generalised cross product
_COFACTOR_COLS = np.array([[c for c in range(N_JOINTS) if c != i] for i in range(N_JOINTS)])
_COFACTOR_SIGNS = (-1.0) ** np.arange(N_JOINTS)


def _null_direction(J: np.ndarray) -> np.ndarray:
    """A vector spanning the null space of a 6x7 Jacobian (zero when J loses rank).

    The generalised cross product of J's six rows: n_i = (-1)^i det(J without column i),
    so J n = 0 exactly and ``n n^T / (n . n)`` is the exact null-space projector ``I - J^+ J``.
    """
    return _COFACTOR_SIGNS * np.linalg.det(J[:, _COFACTOR_COLS].transpose(1, 0, 2))


@dataclass(frozen=True)
class IKOptions:
    """Meta-parameters of the IK solver."""

    tol_m: float = 1e-9
    tol_rad: float = 1e-9
    max_iter: int = 100
    damping: float = 1e-5
    posture_gain: float = 0.1
    max_step_rad: float = 0.25
    min_singular_value: float = 0.02
    limit_margin_rad: float = 1e-3

    def __post_init__(self) -> None:
        for name in ("tol_m", "tol_rad", "damping", "max_step_rad", "min_singular_value"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise SimError(f"IKOptions.{name} must be a positive number; got {v}")
        if not 0.0 <= self.posture_gain <= 1.0:
            raise SimError(f"IKOptions.posture_gain must be in [0, 1]; got {self.posture_gain}")
        if self.max_iter < 1:
            raise SimError(f"IKOptions.max_iter must be >= 1; got {self.max_iter}")
        if self.limit_margin_rad < 0:
            raise SimError(f"IKOptions.limit_margin_rad must be >= 0; got {self.limit_margin_rad}")


@dataclass
class IKSolution:
    """Result of one pose solve: joint angles and the remaining residual."""

    q: np.ndarray
    residual_m: float
    residual_rad: float
    iterations: int
    min_singular_value: float
    converged: bool


def solve_pose(
    kin: ArmKinematics,
    base_T_target: np.ndarray | pin.SE3,
    q_init: np.ndarray,
    q_posture: np.ndarray | None = None,
    options: IKOptions | None = None,
) -> IKSolution:
    """Solve for joint angles that put the pen tip at ``base_T_target`` (6-D task).

    Does not raise on non-convergence: the returned ``IKSolution`` says whether it converged.
    """
    opts = options or IKOptions()
    if isinstance(base_T_target, pin.SE3):
        target = base_T_target
    else:
        T = np.asarray(base_T_target, dtype=float)
        # orthonormal rotation: the tolerance of np.allclose(R R^T, I, atol=1e-9), computed without its overhead
        if T.shape != (4, 4) or not np.all(np.isfinite(T)) or np.any(np.abs(T[:3, :3] @ T[:3, :3].T - _EYE3) > _ORTHO_TOL):
            raise SimError(f"base_T_target must be a finite 4x4 rigid transform (orthonormal rotation); got shape {T.shape}")
        target = pin.SE3(T[:3, :3].copy(), T[:3, 3].copy())
    q = np.array(q_init, dtype=float)
    if q.shape != (N_JOINTS,) or not np.all(np.isfinite(q)):
        raise SimError(f"q_init must be 7 finite joint angles (rad); got shape {q.shape}")
    q_post = kin.home_pose if q_posture is None else np.asarray(q_posture, dtype=float)
    if q_post.shape != (N_JOINTS,) or not np.all(np.isfinite(q_post)):
        raise SimError(f"q_posture must be 7 finite joint angles (rad); got shape {q_post.shape}")
    lo = kin.lower + opts.limit_margin_rad
    hi = kin.upper - opts.limit_margin_rad
    np.clip(q, lo, hi, out=q)
    lam2 = opts.damping**2
    s_min = np.nan
    err_m = err_rad = np.inf
    for it in range(opts.max_iter + 1):
        base_T_tip, J = kin.tip_pose_and_jacobian(q)
        e = pin.log6(base_T_tip.actInv(target)).vector
        err_m = math.sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2])
        err_rad = math.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5])
        JJt = J @ J.T
        if (err_m <= opts.tol_m and err_rad <= opts.tol_rad) or it == opts.max_iter:
            break
        dq = J.T @ np.linalg.solve(JJt + lam2 * _EYE6, e)  # = V diag(s / (s^2 + lambda^2)) U^T e
        null = _null_direction(J)
        nn = null @ null
        if nn > 0.0:
            dq += null * ((null @ (opts.posture_gain * (q_post - q))) / nn)
        n = math.sqrt(dq @ dq)
        if n > opts.max_step_rad:
            dq *= opts.max_step_rad / n
        q += dq
        np.clip(q, lo, hi, out=q)
    s_min = math.sqrt(max(np.linalg.eigvalsh(JJt)[0], 0.0))
    converged = err_m <= opts.tol_m and err_rad <= opts.tol_rad
    return IKSolution(q, err_m, err_rad, it, s_min, converged)


def _describe_limits(kin: ArmKinematics, q: np.ndarray, margin: float) -> str:
    at = np.flatnonzero((q <= kin.lower + 2 * margin) | (q >= kin.upper - 2 * margin))
    return "joints at a limit: " + ", ".join(f"joint{j + 1}" for j in at) if at.size else "no joint at a limit"


def solve_path(
    kin: ArmKinematics,
    base_T_targets: np.ndarray,
    q_init: np.ndarray,
    q_posture: np.ndarray | None = None,
    options: IKOptions | None = None,
    *,
    residual_tol_m: float = 1e-7,
    residual_tol_rad: float = 1e-6,
    label: str = "path sample",
) -> np.ndarray:
    """Joint path (P, 7) for tip poses ``base_T_targets`` (P, 4, 4), warm-started sample to sample.

    Raises ``IKError`` naming the first sample that is unreachable (residual
    above ``residual_tol_m`` / ``residual_tol_rad``) or singular (smallest
    singular value of the tip Jacobian below ``options.min_singular_value``).
    """
    opts = options or IKOptions()
    T = np.asarray(base_T_targets, dtype=float)
    if T.ndim != 3 or T.shape[1:] != (4, 4) or len(T) == 0 or not np.all(np.isfinite(T)):
        raise SimError(f"base_T_targets must be a finite (P, 4, 4) array with P >= 1; got shape {T.shape}")
    q_path = np.empty((len(T), N_JOINTS))
    q = np.asarray(q_init, dtype=float)
    for i, target in enumerate(T):
        # the first sample may start far away: allow more iterations there
        o = opts if i else replace(opts, max_iter=max(opts.max_iter, 500))
        # warm start: linear extrapolation of the last two solutions (a second-order guess)
        guess = 2.0 * q_path[i - 1] - q_path[i - 2] if i >= 2 else q
        sol = solve_pose(kin, target, guess, q_posture, o)
        if sol.residual_m > residual_tol_m or sol.residual_rad > residual_tol_rad:
            where = f"{label} {i} (tip target {np.array2string(target[:3, 3], precision=4)} m in the base frame)"
            raise IKError(
                f"IK cannot reach {where}: residual {sol.residual_m:.3e} m, {sol.residual_rad:.3e} rad after "
                f"{sol.iterations} iterations; expected <= {residual_tol_m:.0e} m and {residual_tol_rad:.0e} rad "
                f"({_describe_limits(kin, sol.q, o.limit_margin_rad)}). The target is out of reach."
            )
        if sol.min_singular_value < opts.min_singular_value:
            where = f"{label} {i} (tip target {np.array2string(target[:3, 3], precision=4)} m in the base frame)"
            raise IKError(
                f"IK reached {where} at a singular configuration: smallest singular value of the tip Jacobian "
                f"{sol.min_singular_value:.3e}, expected >= {opts.min_singular_value:.3e} "
                f"(residual {sol.residual_m:.3e} m)."
            )
        q_path[i] = q = sol.q
    return q_path
