"""The forcing term: where basis, weights and local biases meet (eqs. (3)-(6)), with its design rows and fits.

Discrete phase values ``x`` are ``(P,)``; periodic phases ``phi`` ``(P,)`` rad; bases ``(P, N)``;
targets ``f`` ``(P, D)``; weights and biases ``(N, D)``. Four configurations:

- classic DMP, eq. (3): ``f(x) = x sum(psi_i w_i) / (sum(psi_i) + eps)``, Gaussian ``psi`` (eq. (4));
- DMP+, eq. (5): ``f(x) = sum(psi_i (w_i x + b_i)) / (sum(psi_i) + eps)``, truncated ``psi`` (eqs. (6), (12));
- rhythmic DMP (Ijspeert et al. 2013, eq. 2.10): ``sum(psi_i w_i) / (sum(psi_i) + eps)``, von Mises ``psi``;
- rhythmic DMP+: ``sum(psi_i (w_i u_i + b_i)) / (sum(psi_i) + eps)``, ``u_i = wrap(phi - c_i)``, truncated von Mises.

Each fits by per-kernel LWR (eq. (9), or eq. (3)'s weighted mean without bias) or jointly by least
squares (``fit="global"``).
"""

from __future__ import annotations

import math

from collections import OrderedDict

import numpy as np

from .kernels import (
    CHUNK_ROWS, gaussian_basis, kernel_major_basis, truncated_basis, truncation_radius,
)
from .end_correction import goal_geometry, lwr_with_bias_end, lwr_with_bias_to_goal
from .phase import wrap_angle
from .regression import (
    global_least_squares, kernel_major_moments, lwr_moments, lwr_without_bias, lwr_without_bias_kernel_major,
    solve_lwr_with_bias, solve_lwr_without_bias,
)

__all__ = [
    "dmp_forcing", "dmp_fit", "dmpplus_basis", "dmpplus_forcing", "dmpplus_fit",
    "periodic_forcing", "periodic_fit", "periodic_plus_forcing", "periodic_plus_fit", "periodic_moments",
]


# ---------------------------------------------------------------------------- discrete
#: Largest basis (samples x kernels) an LWR fit evaluates whole, kernel by kernel on its run of
#: samples (8 MiB); larger fits gather their moments chunk by chunk.
WHOLE_BASIS_ENTRIES = 1 << 20


#: From this many entries (samples x kernels) on, :func:`dmpplus_basis` evaluates each kernel on its
#: run of samples only (for a decreasing phase); below it, a matrix operation over all entries costs less.
RUN_BASIS_ENTRIES = 1 << 15


def _whole_basis(x: np.ndarray, n_kernels: int) -> bool:
    """Whether an LWR fit on phases ``x`` evaluates its basis whole (at most ``WHOLE_BASIS_ENTRIES`` entries)."""
    return x.shape[0] * n_kernels <= WHOLE_BASIS_ENTRIES


def dmp_forcing(x: np.ndarray, centers, widths, weights, norm_eps: float) -> np.ndarray:
    """Eq. (3) at phases ``x``: ``(P, D)``."""
    psi = gaussian_basis(x, centers, widths)
    return (psi @ weights) * (x / (psi.sum(axis=1) + norm_eps))[:, None]


def dmp_fit(x, f, centers, widths, mode: str, ridge: float, norm_eps: float):
    """Weights of eq. (3), ``(weights, None)``: per-kernel LWR or the global least squares."""
    basis = lambda xs: gaussian_basis(xs, centers, widths)  # noqa: E731
    if mode == "lwr":
        if _whole_basis(x, centers.shape[0]):
            return lwr_without_bias_kernel_major(kernel_major_basis(x, centers, widths), x, f), None
        return lwr_without_bias(x, f, basis), None

    def design(xs):
        psi = basis(xs)
        return psi * (xs / (psi.sum(axis=1) + norm_eps))[:, None]

    return global_least_squares(x.shape[0], f, lambda a, b: design(x[a:b]), ridge), None


def dmpplus_basis(x: np.ndarray, centers, widths, truncation: float, phase_end: float) -> np.ndarray:
    """Eq. (6) within the windows of eq. (12), and 0 after the movement (``x < phase_end``): ``(P, N)``.

    With eq. (11) and few kernels the last window reaches ``x = 0``, so its bias would act forever
    and the system would settle off the goal. No demonstration sample lies beyond the end of the
    movement, so switching the kernels off there changes no fit and restores ``f -> 0``.
    """
    n = x.shape[0]
    if n * centers.shape[0] >= RUN_BASIS_ENTRIES and x[0] >= x[-1] and np.all(x[1:] <= x[:-1]):
        # a demonstration's phase decreases: each kernel's window is one run of rows, found by
        # bisection; the values inside are computed exactly as for the whole matrix, the rest is 0
        theta = truncation_radius(widths, truncation) * (1.0 + 1e-9)
        neg = -x
        lo = np.searchsorted(neg, -(centers + theta), side="left")
        hi = np.searchsorted(neg, -(centers - theta), side="right")
        psi = np.zeros((n, centers.shape[0]))
        for i in np.flatnonzero(hi > lo):
            a, b = int(lo[i]), int(hi[i])
            psi[a:b, i] = truncated_basis(x[a:b], centers[i : i + 1], widths[i : i + 1], truncation)[:, 0]
    elif n >= 256 and centers.shape[0] >= 8:
        # only kernels whose window meets this chunk's phase range can be non-zero: evaluate those
        # and leave the rest exactly 0, as eq. (12) makes them (same values bit for bit; the margin
        # keeps every kernel with a sample inside)
        theta = truncation_radius(widths, truncation) * (1.0 + 1e-9)
        lo, hi = x.min(), x.max()
        active = np.flatnonzero((centers - theta <= hi) & (centers + theta >= lo))
        if active.size == centers.shape[0]:
            psi = truncated_basis(x, centers, widths, truncation)
        else:
            psi = np.zeros((x.shape[0], centers.shape[0]))
            if active.size:
                psi[:, active] = truncated_basis(x, centers[active], widths[active], truncation)
    else:
        psi = truncated_basis(x, centers, widths, truncation)
    psi[x < phase_end * (1.0 - 1e-9)] = 0.0
    return psi


def dmpplus_forcing(x: np.ndarray, centers, widths, weights, biases, truncation: float, epsilon: float,
                    phase_end: float) -> np.ndarray:
    """Eq. (5) at phases ``x``: ``(P, D)``."""
    psi = dmpplus_basis(x, centers, widths, truncation, phase_end)
    d = weights.shape[1]
    wb = psi @ np.hstack([weights, biases])
    return (wb[:, :d] * x[:, None] + wb[:, d:]) / (psi.sum(axis=1) + epsilon)[:, None]


#: Grids (at most this many samples) whose :func:`dmpplus.end_correction.goal_geometry` is kept, and how
#: many are kept: a refit with the same kernels, gains and number of samples reuses it.
GOAL_CACHE_SAMPLES = 1 << 16
GOAL_CACHE_SIZE = 16
_goal_cache: "OrderedDict[tuple, object]" = OrderedDict()


def _whole_demonstration_grid(x: np.ndarray, step: float, phase_end: float):
    """``(x, step)`` of a whole demonstration with ``x.shape[0]`` targets, if ``x`` and ``step`` are those; else ``None``.

    A whole demonstration of ``P`` uniform samples has the targets' phases
    ``x_k = exp(-alpha_x k / (P - 1))``, ``k < P - 2``, and ``step = 1 / (P - 1)`` whatever its
    duration, so the geometry of its end correction depends only on ``P`` (and the model): it is
    computed on these canonical phases, the same for every such grid (to rounding of ``x``).
    """
    n = x.shape[0]
    step_c = 1.0 / (n + 1)
    if not n or abs(step - step_c) > 1e-12 * step_c:
        return None
    rate = math.log(phase_end) * step_c
    probe = (0, n // 3, n // 2, n - 1)  # a phase is an exponential: a few samples tell it (the whole on a miss)
    if any(abs(float(x[k]) - math.exp(rate * k)) > 1e-12 for k in probe):
        return None
    return rate, step_c


def _goal_geometry(x, centers, widths, truncation, epsilon, phase_end, dynamics, psi_t, moments):
    """:func:`dmpplus.end_correction.goal_geometry` of this grid; for a whole demonstration's small grid, cached by its size."""
    step, alpha_z, beta_z = dynamics

    def uncached():  # this grid's own geometry
        basis = psi_t if psi_t is not None else _kernel_windows(x, centers, widths, truncation, phase_end)
        return goal_geometry(basis, x, centers, moments, epsilon, step, alpha_z, beta_z)

    canonical = _whole_demonstration_grid(x, step, phase_end) if psi_t is not None and x.shape[0] <= GOAL_CACHE_SAMPLES \
        else None
    if canonical is None:
        return uncached()
    key = (x.shape[0], centers.tobytes(), widths.tobytes(), truncation, epsilon, phase_end, alpha_z, beta_z)
    hit = _goal_cache.get(key, False)
    if hit is not False:
        _goal_cache.move_to_end(key)
        return hit
    rate, step_c = canonical
    x_c = np.exp(rate * np.arange(x.shape[0]))
    if np.max(np.abs(x - x_c)) > 1e-12:  # not a whole demonstration's phase after all
        return uncached()
    psi_c = kernel_major_basis(x_c, centers, widths, truncation, x_min=phase_end * (1.0 - 1e-9))
    moments_c = kernel_major_moments(psi_c, x_c, np.zeros((x_c.shape[0], 0)))
    geometry = goal_geometry(psi_c, x_c, centers, moments_c, epsilon, step_c, alpha_z, beta_z)
    if geometry is not None:
        for part in geometry:
            if isinstance(part, np.ndarray):
                part.setflags(write=False)
    _goal_cache[key] = geometry
    while len(_goal_cache) > GOAL_CACHE_SIZE:
        _goal_cache.popitem(last=False)
    return geometry


def _kernel_windows(x, centers, widths, truncation: float, phase_end: float) -> list:
    """Eq. (6)'s basis kernel by kernel: ``[(a, b, psi_i[a:b])]``, each kernel's run of samples (0 outside).

    For a decreasing phase (a demonstration's) each window of eq. (12) is one run of samples,
    found by bisection as in :func:`dmpplus_basis`, and evaluated there; any other phase gets
    whole columns.
    """
    n = x.shape[0]
    if not (n and x[0] >= x[-1] and np.all(x[1:] <= x[:-1])):
        psi = dmpplus_basis(x, centers, widths, truncation, phase_end)
        return [(0, n, psi[:, i].copy()) for i in range(centers.shape[0])]
    theta = truncation_radius(widths, truncation) * (1.0 + 1e-9)
    lo = np.searchsorted(-x, -(centers + theta), side="left")
    hi = np.searchsorted(-x, -(centers - theta), side="right")
    hi = np.minimum(hi, np.searchsorted(-x, -phase_end * (1.0 - 1e-9), side="right"))  # none after the movement
    out = []
    for i in range(centers.shape[0]):
        a, b = int(lo[i]), max(int(lo[i]), int(hi[i]))
        out.append((a, b, truncated_basis(x[a:b], centers[i : i + 1], widths[i : i + 1], truncation)[:, 0]))
    return out


def dmpplus_fit(x, f, centers, widths, mode: str, ridge: float, truncation: float, epsilon: float, phase_end: float,
                end: str | None = None, dynamics: tuple[float, float, float] | None = None):
    """Weights and biases of eq. (5), ``(weights, biases)``: eq. (9) per kernel, or the global least squares.

    With LWR, ``end`` corrects eq. (9)'s lines along the two directions that move the Euler
    reproduction's end state (:func:`dmpplus.end_correction.lwr_with_bias_end`): ``"exact"`` onto the
    demonstrated last position and last step, ``"lsq"`` by least squares on the reproduction's
    positions, ``"goal"`` toward the demonstrated end state as far as the reproduction's error
    falls (:func:`dmpplus.end_correction.lwr_with_bias_to_goal`); ``dynamics`` is then
    ``(dt / T, alpha_z, beta_z)``. ``None`` is eq. (9) alone.
    """
    basis = lambda xs: dmpplus_basis(xs, centers, widths, truncation, phase_end)  # noqa: E731
    if mode == "lwr":
        if end in (None, "goal") or dynamics is None:
            psi_t = None
            if _whole_basis(x, centers.shape[0]):  # as dmpplus_basis: no kernel acts after the movement
                psi_t = kernel_major_basis(x, centers, widths, truncation, x_min=phase_end * (1.0 - 1e-9))
                moments = kernel_major_moments(psi_t, x, f)
            else:
                moments = lwr_moments(x, f, basis, n_cols=len(centers))
            plain = solve_lwr_with_bias(moments, centers)
            if end is None or dynamics is None:
                return plain
            geometry = _goal_geometry(x, centers, widths, truncation, epsilon, phase_end, dynamics, psi_t, moments)
            return lwr_with_bias_to_goal(geometry, f, centers, plain)
        step, alpha_z, beta_z = dynamics
        return lwr_with_bias_end(x, f, basis, centers, epsilon, step, alpha_z, beta_z, exact_end=end == "exact")

    def design(xs):
        psi = basis(xs)
        psi /= (psi.sum(axis=1) + epsilon)[:, None]
        return np.hstack([psi * xs[:, None], psi])

    theta = global_least_squares(x.shape[0], f, lambda a, b: design(x[a:b]), ridge)
    n = centers.shape[0]
    return theta[:n], theta[n:]


# ---------------------------------------------------------------------------- periodic
def _wrapped(phi: np.ndarray, centers: np.ndarray) -> np.ndarray:
    """``u = wrap(phi - c_i)``, ``(P, N)``."""
    return wrap_angle(phi[:, None] - centers)


def periodic_forcing(phi, centers, basis, weights, norm_eps: float) -> np.ndarray:
    """The rhythmic DMP's forcing term at phases ``phi``; ``basis(u)`` the kernels of wrapped angles."""
    psi = basis(_wrapped(phi, centers))
    return (psi @ weights) / (psi.sum(axis=1) + norm_eps)[:, None]


def periodic_fit(phi, f, centers, basis, mode: str, ridge: float, norm_eps: float):
    """The rhythmic DMP's weights, ``(weights, None)``: the weighted mean per kernel, or jointly."""
    n, d = centers.shape[0], f.shape[1]
    if mode == "lwr":
        m = np.zeros((n, 3 + 2 * d))
        for a in range(0, phi.shape[0], CHUNK_ROWS):
            b = min(phi.shape[0], a + CHUNK_ROWS)
            psi = basis(_wrapped(phi[a:b], centers))
            m[:, 2] += psi.sum(axis=0)  # eq. (3) with the front term x = 1: sum psi x^2 = sum psi
            m[:, 3 + d :] += psi.T @ f[a:b]
        return solve_lwr_without_bias(m), None

    def design(a, b):
        psi = basis(_wrapped(phi[a:b], centers))
        return psi / (psi.sum(axis=1) + norm_eps)[:, None]

    return global_least_squares(phi.shape[0], f, design, ridge), None


def periodic_plus_forcing(phi, centers, basis, weights, biases, epsilon: float) -> np.ndarray:
    """The rhythmic DMP+'s forcing term (local lines in each kernel's wrapped angle) at phases ``phi``."""
    u = _wrapped(phi, centers)
    psi = basis(u)
    num = (psi * u) @ weights + psi @ biases
    return num / (psi.sum(axis=1) + epsilon)[:, None]


def periodic_moments(phi, f, centers, basis) -> np.ndarray:
    """Per-kernel moments ``sum psi [1, u, u^2, f, u f]`` in each kernel's own wrapped angle, ``(N, 3 + 2D)``."""
    n, d = centers.shape[0], f.shape[1]
    m = np.zeros((n, 3 + 2 * d))
    for a in range(0, phi.shape[0], CHUNK_ROWS):
        b = min(phi.shape[0], a + CHUNK_ROWS)
        u = _wrapped(phi[a:b], centers)
        psi = basis(u)
        pu = psi * u
        m[:, 0] += psi.sum(axis=0)
        m[:, 1] += pu.sum(axis=0)
        m[:, 2] += (pu * u).sum(axis=0)
        m[:, 3 : 3 + d] += psi.T @ f[a:b]
        m[:, 3 + d :] += pu.T @ f[a:b]
    return m


def periodic_plus_fit(phi, f, centers, basis, mode: str, ridge: float, epsilon: float, kernels=None, fixed_state=None):
    """Eq. (9) per kernel (``u`` is already centred, so centres are 0), or the global least squares.

    With ``kernels`` (indices) and ``fixed_state`` (weights and biases of the others), only those
    kernels are solved; for the global fit the others stay fixed at their values.
    """
    n = centers.shape[0]
    if mode == "lwr":
        m = periodic_moments(phi, f, centers, basis)
        if kernels is not None:
            m = m[kernels]
        return solve_lwr_with_bias(m, np.zeros(m.shape[0]))
    idx = np.arange(n) if kernels is None else np.asarray(kernels)
    fixed = None if kernels is None else np.setdiff1d(np.arange(n), idx)

    def rows(a, b):
        u = _wrapped(phi[a:b], centers)
        psi = basis(u)
        psi /= (psi.sum(axis=1) + epsilon)[:, None]
        return psi, u

    if fixed is not None:
        s = fixed_state
        target = f.copy()
        for a in range(0, phi.shape[0], CHUNK_ROWS):
            b = min(phi.shape[0], a + CHUNK_ROWS)
            psi, u = rows(a, b)
            target[a:b] -= (psi[:, fixed] * u[:, fixed]) @ s.weights[fixed] + psi[:, fixed] @ s.biases[fixed]
    else:
        target = f

    def design(a, b):
        psi, u = rows(a, b)
        return np.hstack([psi[:, idx] * u[:, idx], psi[:, idx]])

    theta = global_least_squares(phi.shape[0], target, design, ridge)
    k = idx.shape[0]
    return theta[:k], theta[k:]
