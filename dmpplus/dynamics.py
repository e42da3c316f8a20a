"""The dynamical systems of eqs. (1), (2) and (7), discretised by explicit Euler.

The transformation system (1) is written as two first-order equations with ``z = tau * dy/dt``::

    tau * dz/dt = alpha_z * (beta_z * (g - y) - z) + f
    tau * dy/dt = z

and advanced by explicit Euler: ``y[k+1] = y[k] + (dt/tau) z[k]``,
``z[k+1] = z[k] + (dt/tau) (alpha_z (beta_z (g - y[k]) - z[k]) + f[k])``.

The phase of eq. (2) is used in closed form, ``x(t) = exp(-alpha_x t / tau)``, both when learning and
when reproducing. The forcing-term targets of eq. (7) use the forward differences that invert this
Euler scheme exactly, so a forcing term equal to its targets reproduces the demonstration sample for
sample. Arrays of samples are ``(P, D)``.
"""

from __future__ import annotations

import numpy as np

from .phase import phase  # noqa: F401 (re-exported: the phase of eq. (2) used with these equations)
from .stability import STEP_SAFETY, euler_step_limit, max_step  # noqa: F401 (re-exported)

__all__ = ["STEP_SAFETY", "euler_step", "euler_step_limit", "forcing_targets", "integrate", "lfilter", "max_step",
           "phase"]


def lfilter(b, a, x, axis: int = -1, zi=None):
    """:func:`scipy.signal.lfilter`, imported on first use.

    Importing :mod:`scipy.signal` takes about 1.3 s (it loads ``scipy.stats``); importing it here
    only when a filter runs keeps ``import dmpplus`` (and every process that imports it, a Dask
    worker or a command line) about ten times faster.
    """
    from scipy.signal import lfilter as scipy_lfilter

    return scipy_lfilter(b, a, x, axis=axis, zi=zi)


def forcing_targets(
    y: np.ndarray, dt: float, duration: float, goal: np.ndarray, alpha_z: float, beta_z: float
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (7), ``f = tau^2 y'' - alpha_z (beta_z (g - y) - tau y')``, with forward differences.

    Returns ``(f, z0)``: targets ``(P-2, D)`` for samples ``0..P-3`` (the last two samples are
    reached without further forcing), and the initial scaled velocity ``z0 = tau y'(0)`` ``(D,)``.
    """
    tau = duration
    vel = (y[1:] - y[:-1]) / dt  # (P-1, D): forward difference at samples 0..P-2 (np.diff's operation)
    f = vel[1:] - vel[:-1]  # (P-2, D): the acceleration at samples 0..P-3
    f /= dt
    f *= tau * tau
    # then minus alpha_z (beta_z (g - y) - tau y'), evaluated in place in that order
    spring = beta_z * (goal - y[:-2])
    spring -= tau * vel[:-1]
    spring *= alpha_z
    f -= spring
    return f, tau * vel[0]


def integrate(
    f: np.ndarray,
    start: np.ndarray,
    z0: np.ndarray,
    goal: np.ndarray,
    step: float,
    alpha_z: float,
    beta_z: float,
    n_samples: int,
) -> np.ndarray:
    """Explicit Euler rollout on a uniform grid, without a per-sample Python loop.

    ``step = dt / tau``. With ``e = y - g`` the Euler recursion is the linear second-order filter
    ``e[n] = (2 - a az) e[n-1] - (1 - a az + a^2 az bz) e[n-2] + a^2 f[n-2]``, run by
    :func:`scipy.signal.lfilter` along the samples with ``e[0] = start - g`` and
    ``e[1] = e[0] + a z0``. Uses ``f[0..n_samples-3]``; returns ``(n_samples, D)``.
    """
    a = step
    c1 = 2.0 - a * alpha_z
    c2 = 1.0 - a * alpha_z + a * a * alpha_z * beta_z
    e0 = start - goal
    e1 = e0 + a * z0
    out = np.empty((n_samples, start.shape[0]))
    out[0] = e0
    if n_samples > 1:
        out[1] = e1
    if n_samples > 2:
        zi = np.stack([c1 * e1 - c2 * e0, -c2 * e1])  # direct form II transposed state, (2, D)
        out[2:], _ = lfilter([1.0], [1.0, -c1, c2], (a * a) * f[: n_samples - 2], axis=0, zi=zi)
    out += goal
    return out


def euler_step(
    y: np.ndarray,
    z: np.ndarray,
    f: np.ndarray,
    goal: np.ndarray,
    step: float,
    alpha_z: float,
    beta_z: float,
    coupling: np.ndarray | float = 0.0,
) -> tuple[np.ndarray, np.ndarray]:
    """One explicit Euler step of eq. (1), ``step = dt / tau``; ``coupling`` adds to ``tau dz/dt``."""
    z_next = z + step * (alpha_z * (beta_z * (goal - y) - z) + f + coupling)
    y_next = y + step * z
    return y_next, z_next
