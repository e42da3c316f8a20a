"""Re-learning a range of kernels with the others fixed (Algorithm 1, lines 4-6, and the remark after it).

Three fits of the touched kernels' weights and biases, every other kernel held bit for bit: by
eq. (9) alone (``"paper"``), by least squares on the spliced forcing targets of eq. (7)
(``"lsq"``), or by least squares on the positions of the Euler reproduction of eq. (10)
(``"position"``, :func:`position_fit`). :func:`place_in_range` places more kernels over a range
when the touched ones do not suffice. Samples are ``(P, D)``; kernels are ordered by decreasing
centre. Used by :func:`dmpplus.update.update`.
"""

from __future__ import annotations

import functools

import numpy as np

from .dynamics import lfilter
from .forcing import dmpplus_basis
from .kernels import truncation_radius
from .regression import global_least_squares, lwr_moments, solve_lwr_with_bias
from .state import replace

__all__ = ["place_in_range", "position_fit", "relearn_kernels"]


def place_in_range(c_first: float, c_last: float, n: int, alpha_x: float, width: float, tau: float,
                     window: tuple[float, float], phase_end: float):
    """``n`` kernels evenly spaced in time between two centres, widths by eq. (11) on that spacing.

    When the range is a single kernel (``c_first == c_last``) the new kernels share its window
    ``window = (x_low, x_high)`` instead, clipped to the movement's phase range.
    """
    if c_first <= c_last:
        hi, lo = min(1.0, window[1]), max(phase_end, window[0])
        c_first, c_last = hi, lo
    t_first, t_last = -np.log(c_first) * tau / alpha_x, -np.log(c_last) * tau / alpha_x
    c = np.exp(-alpha_x * np.linspace(t_first, t_last, n) / tau)
    c[0], c[-1] = c_first, c_last
    gaps = np.diff(c)
    h = np.empty(n)
    h[:-1] = width / gaps**2
    h[-1] = h[-2]
    return c, h


def relearn_kernels(model, s, centers, widths, weights, biases, lo, hi, x, f, method, ridge, position=None):
    """Re-learn kernels ``lo..hi`` (inclusive) on phase samples ``x`` with targets ``f`` (step 4)."""
    idx = np.arange(lo, hi + 1)
    if method == "paper":
        basis = lambda xs: dmpplus_basis(xs, centers[idx], widths[idx], model.truncation, model.phase_end)  # noqa: E731
        w, b = solve_lwr_with_bias(lwr_moments(x, f, basis), centers[idx])
    else:
        theta = truncation_radius(widths, model.truncation)
        near = np.union1d(np.flatnonzero((centers - theta <= x[0]) & (centers + theta >= x[-1])), idx)
        fixed = near[(near < lo) | (near > hi)]
        psi_all = dmpplus_basis(x, centers[near], widths[near], model.truncation, model.phase_end)
        den = psi_all.sum(axis=1) + model.epsilon
        pos = np.searchsorted(near, idx)
        sel = psi_all[:, pos]
        same_kernels = centers.shape == s.centers.shape
        f_fixed = None  # the other kernels' forcing: needed unless a position fit keeps the kernels
        if not (method == "position" and position is not None and same_kernels):
            psi_fixed = psi_all[:, np.searchsorted(near, fixed)]
            f_fixed = (psi_fixed @ weights[fixed] * x[:, None] + psi_fixed @ biases[fixed]) / den[:, None]

        # (samples, 2 n): the touched kernels' normalised columns [psi x, psi], laid out as numpy
        # lays out the selected columns
        n_t = idx.size
        design = np.empty((x.shape[0], 2 * n_t), order="F" if sel.flags.f_contiguous and not sel.flags.c_contiguous else "C")
        psi_t = np.divide(sel, den[:, None], out=design[:, n_t:])
        np.multiply(psi_t, x[:, None], out=design[:, :n_t])
        if method == "position" and position is not None:
            # the forcing the new model keeps from the other kernels, minus what the old model had
            if same_kernels:  # same kernels: the old forcing is f_fixed + design @ theta_old
                delta_f = design @ -np.vstack([weights[idx], biases[idx]])  # negation is exact: -(A @ b)
            else:
                old_c, old_h = s.centers, s.widths
                old_th = truncation_radius(old_h, model.truncation)
                near_old = np.flatnonzero((old_c - old_th <= x[0]) & (old_c + old_th >= x[-1]))
                sub = replace(s, centers=old_c[near_old], widths=old_h[near_old],
                              weights=s.weights[near_old], biases=s.biases[near_old])
                delta_f = f_fixed - model.with_state(sub).forcing_term(x).reshape(x.shape[0], -1)
            theta_hat = position_fit(design, delta_f, position, ridge)
        else:
            theta_hat = global_least_squares(x.shape[0], f - f_fixed, lambda a, b: design[a:b], ridge)
        w, b = theta_hat[: idx.size], theta_hat[idx.size :]
    weights[idx], biases[idx] = w, b


#: Rows from which :func:`_filter_from_first_nonzero` filters column by column (below, the calls'
#: overhead exceeds the rows they skip).
PER_COLUMN_ROWS = 8192


def _filter_from_first_nonzero(gain: float, filt_a, x: np.ndarray, extra_rows: int = 0) -> np.ndarray:
    """``lfilter([gain], filt_a, x, axis=0)``, each column run from its first non-zero row, then ``extra_rows`` rows of 0.

    A design column is 0 before its kernel's window, and the filter run from rest keeps an exactly
    zero output there; starting each column at its window gives the same values bit for bit and
    skips those rows (a third of the range on average). The result is laid out as lfilter's (C
    order), so the least squares after it sees the same array; the extra rows (for the caller to fill)
    spare it a copy of the whole.
    """
    m = x.shape[0]
    if m < PER_COLUMN_ROWS:  # short columns: one call costs less than one per column
        out = lfilter([gain], filt_a, x, axis=0)
        return np.vstack([out, np.zeros((extra_rows, x.shape[1]))]) if extra_rows else out
    out = np.zeros((m + extra_rows, x.shape[1]))  # C order, as lfilter returns it (the least squares sees the same layout)
    x_t = x.T  # (columns, samples): contiguous rows for the usual column-major design
    first = np.argmax(x_t != 0.0, axis=1)
    first[x_t[np.arange(x_t.shape[0]), first] == 0.0] = m  # an all-zero column stays 0
    for k in np.unique(first[first < m]).tolist():  # columns starting together (a kernel's psi x and psi): one call
        cols = np.flatnonzero(first == k)
        out[k:m, cols] = lfilter([gain], filt_a, x_t[cols, k:], axis=-1).T
    return out


@functools.lru_cache(maxsize=2)
def _free_responses(n: int, c1: float, c2: float) -> tuple[np.ndarray, np.ndarray]:
    """The Euler filter's free responses ``(n,)`` to the unit states ``(e[-1], e[-2]) = (1, 0)`` and ``(0, 1)``.

    Read-only, and computed once per grid length and gains: a tail of ``L`` samples is their
    first ``L`` values (the recursion's output at a sample depends on the samples before it only),
    so successive updates of one model filter the rest of the movement once.
    """
    filt_a = [1.0, -c1, c2]
    z = np.zeros(n)
    g1 = lfilter([1.0], filt_a, z, zi=[c1, -c2])[0]
    g2 = lfilter([1.0], filt_a, z, zi=[-c2, 0.0])[0]
    g1.setflags(write=False)
    g2.setflags(write=False)
    return g1, g2


def position_fit(design, delta_f, position, ridge):
    """Least squares on positions (eq. (10)) instead of forcing targets, other kernels fixed.

    The Euler reproduction is linear in the touched kernels' parameters: changing them by
    ``theta`` changes the positions from sample ``lo + 2`` on by ``J theta`` (plus the response to
    ``delta_f``, the change of the other kernels' forcing when kernels were added), where each
    column of ``J`` is the linear filter of :func:`dmpplus.dynamics.integrate` driven by one
    design column.
    The fit minimises the position error against the spliced signal from the start of the range
    to the end of the movement, so the state leaving the range also meets the old path. Past the
    range no kernel it changes is active, so the filter runs free there: the positions are
    ``G s`` for the 2-sample state ``s`` at the range's end and the free responses ``G`` of unit
    states. That tail enters the fit as two rows ``chol(G^T G) s``, so the cost grows with the
    range, not with the rest of the movement (the free responses are computed once for the longest
    tail, ``position["tail_max"]`` samples when given, and shared).
    """
    target, step, alpha_z, beta_z = position["target"], position["step"], position["alpha_z"], position["beta_z"]
    tail_len = position["tail_len"]
    c1 = 2.0 - step * alpha_z
    c2 = 1.0 - step * alpha_z + step * step * alpha_z * beta_z
    filt_a = [1.0, -c1, c2]
    m = design.shape[0]
    with_tail = tail_len > 0 and m >= 2
    rows = _filter_from_first_nonzero(step * step, filt_a, design, 2 if with_tail else 0)
    jac = rows[:m]  # rows: samples lo + 2 .. hi + 2; then two rows for the tail
    base = lfilter([step * step], filt_a, delta_f, axis=0)  # the other kernels' change, same rows
    rhs = target - base
    if with_tail:
        # free responses of the filter to the unit states (e[-1], e[-2]) = (1, 0) and (0, 1)
        g1, g2 = _free_responses(max(tail_len, int(position.get("tail_max", tail_len))), c1, c2)
        g1, g2 = g1[:tail_len], g2[:tail_len]
        gram = np.array([[g1 @ g1, g1 @ g2], [g1 @ g2, g2 @ g2]])
        evals, evecs = np.linalg.eigh(gram)  # a square root that tolerates a rank-1 tail (one sample)
        chol = np.sqrt(np.clip(evals, 0.0, None))[:, None] * evecs.T  # chol.T @ chol = gram
        state = np.vstack([jac[-1], jac[-2]])  # (2, 2n)
        drift_state = position["tail_drift_state"]  # (2, D): the moved start's response at the range end
        rows[m:] = chol @ state
        base_state = np.vstack([base[-1], base[-2]])
        rhs = np.vstack([rhs, -chol @ (base_state + drift_state)])
    return global_least_squares(rows.shape[0], rhs, lambda a, b: rows[a:b], ridge)

