"""Pen-path planning on the path's own clock: approach, pen down, draw, pen up, retreat.

Times are on the path's clock: 0 at the first commanded sample. Arrays of samples are ``(P, D)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from .errors import PathError, SimError

__all__ = ["PenPlan", "validate_path", "minimum_jerk", "plan_pen_path", "PenPathPlan"]


@dataclass(frozen=True)
class PenPlan:
    """Meta-parameters of the pen-down approach and pen-up retreat around a drawn path.

    ``press_depth_m`` is how far below the table surface the pen's nominal tip is
    commanded while drawing; the spring-loaded refill takes it up.
    """

    hover_m: float = 0.03
    press_depth_m: float = 0.004
    settle_s: float = 0.2
    approach_s: float = 0.6
    dwell_down_s: float = 0.3
    dwell_up_s: float = 0.1
    retreat_s: float = 0.5
    hold_s: float = 0.1
    ik_rate_hz: float = 25.0  # joint splines through IK samples this dense stay within 0.1 um of the Cartesian spline

    def __post_init__(self) -> None:
        for name, v in self.__dict__.items():
            if not (np.isfinite(v) and v >= 0):
                raise SimError(f"PenPlan.{name} must be a finite non-negative number; got {v}")
        if self.approach_s <= 0 or self.retreat_s <= 0 or self.ik_rate_hz <= 0:
            raise SimError("PenPlan.approach_s, retreat_s and ik_rate_hz must be positive")
        if not 0 < self.press_depth_m <= 0.009:
            raise SimError(f"PenPlan.press_depth_m must be in (0, 0.009] m (the refill travels 10 mm); got {self.press_depth_m}")


def validate_path(path_xy: np.ndarray, rate_hz: float, name: str = "path_xy") -> np.ndarray:
    """Check a (P, 2) path of finite x, y in metres sampled at ``rate_hz``; return it as float array."""
    if not (isinstance(rate_hz, (int, float, np.floating, np.integer)) and np.isfinite(rate_hz) and 0 < rate_hz <= 10_000):
        raise PathError(f"rate_hz must be a number in (0, 10000] Hz; got {rate_hz!r}")
    p = np.asarray(path_xy, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise PathError(f"{name} must be a (P, 2) array of pen-tip x, y in metres; got shape {p.shape}")
    if len(p) < 2:
        raise PathError(f"{name} needs at least 2 samples; got {len(p)}")
    bad = np.flatnonzero(~np.all(np.isfinite(p), axis=1))
    if bad.size:
        raise PathError(f"{name} must be finite; sample {bad[0]} is {p[bad[0]].tolist()}")
    return p


def check_in_area(path_xy: np.ndarray, half_extent_m: tuple[float, float], name: str = "path_xy") -> None:
    """Refuse a path that leaves the rectangular reachable drawing area centred at the origin."""
    hx, hy = half_extent_m
    out = np.flatnonzero((np.abs(path_xy[:, 0]) > hx) | (np.abs(path_xy[:, 1]) > hy))
    if out.size:
        i = out[0]
        hint = " Did you pass millimetres instead of metres?" if np.abs(path_xy).max() > 5 else ""
        raise PathError(
            f"{name} leaves the reachable drawing area: sample {i} at x = {path_xy[i, 0]:.4f}, "
            f"y = {path_xy[i, 1]:.4f} m ({out.size} samples outside); expected |x| <= {hx} m and |y| <= {hy} m "
            f"in the table's drawing frame (origin at the centre of the drawing area).{hint}"
        )


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk blend 10 s^3 - 15 s^4 + 6 s^5 of a phase ``s`` clipped to [0, 1]."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s)


@dataclass
class PenPathPlan:
    """Dense Cartesian pen-tip plan in the table frame, on the path's own clock."""

    t: np.ndarray  # (N,) s
    xyz: np.ndarray  # (N, 3) m, table frame, z = height of the nominal tip above the surface
    draw_index: np.ndarray  # (P,) indices of t that are the commanded samples
    t_end_s: float  # time of the last commanded sample
    path_spline: CubicSpline  # commanded x, y between samples


def plan_pen_path(path_xy: np.ndarray, rate_hz: float, plan: PenPlan) -> PenPathPlan:
    """Approach above the first point, press down, draw, lift, retreat; all on one time grid.

    The grid step is ``1 / (rate_hz * k)`` with the smallest integer k giving at
    least ``plan.ik_rate_hz``, so every commanded sample is a grid point.
    """
    P = len(path_xy)
    k = max(1, int(np.ceil(plan.ik_rate_hz / rate_hz - 1e-9)))
    h = 1.0 / (rate_hz * k)
    t_end = (P - 1) / rate_hz
    spline = CubicSpline(np.arange(P) / rate_hz, path_xy, axis=0)
    n_pre = int(np.ceil((plan.settle_s + plan.approach_s + plan.dwell_down_s) / h))
    n_post = int(np.ceil((plan.dwell_up_s + plan.retreat_s + plan.hold_s) / h))
    n_draw = (P - 1) * k + 1
    i = np.arange(-n_pre, n_draw + n_post)
    t = i * h
    xy = np.empty((len(t), 2))
    pre, post = t < 0, t > t_end + 1e-12
    draw = ~(pre | post)
    xy[pre] = path_xy[0]
    xy[post] = path_xy[-1]
    xy[draw] = spline(t[draw])
    xy[n_pre :: k][:P] = path_xy  # exact commanded samples
    t_down0 = -(plan.approach_s + plan.dwell_down_s)  # start of the descent
    t_up0 = t_end + plan.dwell_up_s  # start of the lift
    descent = minimum_jerk((t - t_down0) / plan.approach_s)
    lift = minimum_jerk((t - t_up0) / plan.retreat_s)
    depth = -plan.press_depth_m
    z = plan.hover_m + (depth - plan.hover_m) * descent + (plan.hover_m - depth) * lift
    return PenPathPlan(
        t=t,
        xyz=np.column_stack([xy, z]),
        draw_index=n_pre + np.arange(P) * k,
        t_end_s=t_end,
        path_spline=spline,
    )
