"""The end of the movement: how eq. (9)'s lines move the Euler reproduction's end state, and the corrections.

The Euler recursion of eq. (1) is a second-order filter of the forcing targets
(:func:`dmpplus.dynamics.integrate`); :func:`end_state_rows` are its end rows. Along the two
directions that move the end state at the least cost to eq. (9) itself,
:func:`lwr_with_bias_end` pins the end state (``exact``) or corrects by least squares (``lsq``),
and :func:`lwr_with_bias_to_goal` (the default's ``"goal"``) moves it toward the demonstrated end
state as far as the training error falls, from the grid's :func:`goal_geometry`.
"""

from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from .dynamics import lfilter
from .regression import SINGULAR_RTOL, Basis, sample_chunks, solve_lwr_with_bias

def _euler_filter(step: float, alpha_z: float, beta_z: float) -> tuple[float, float]:
    """Coefficients ``(c1, c2)`` of the Euler recursion of eq. (1) as a filter (:func:`dmpplus.dynamics.integrate`)."""
    return 2.0 - step * alpha_z, 1.0 - step * alpha_z + step * step * alpha_z * beta_z


#: Impulse responses of the Euler filter (at most this many samples, and this many of them) that are
#: kept: every fit on a demonstration of the same length, duration and gains reuses its end rows.
END_ROWS_SAMPLES = 1 << 16
END_ROWS_CACHE_SIZE = 16
_end_rows_cache: "OrderedDict[tuple, np.ndarray]" = OrderedDict()


def _end_rows(n_targets: int, step: float, alpha_z: float, beta_z: float) -> np.ndarray:
    """:func:`end_state_rows`, read-only, from the cache for a small grid of a length, step and gains seen before."""
    key = (n_targets, step, alpha_z, beta_z)
    hit = _end_rows_cache.get(key)
    if hit is not None:
        _end_rows_cache.move_to_end(key)
        return hit
    c1, c2 = _euler_filter(step, alpha_z, beta_z)
    impulse = np.zeros(n_targets)
    impulse[0] = 1.0
    r = lfilter([1.0], [1.0, -c1, c2], impulse)
    rows = np.empty((2, n_targets))
    rows[0] = r[::-1]
    rows[1] = rows[0]
    rows[1, :-1] -= r[-2::-1]
    if n_targets <= END_ROWS_SAMPLES:
        rows.setflags(write=False)
        _end_rows_cache[key] = rows
        while len(_end_rows_cache) > END_ROWS_CACHE_SIZE:
            _end_rows_cache.popitem(last=False)
    return rows


def end_state_rows(n_targets: int, step: float, alpha_z: float, beta_z: float) -> np.ndarray:
    """How the Euler reproduction's end state depends on the forcing targets: ``(2, n_targets)``.

    With ``e = y - g`` the Euler recursion of eq. (1) is the filter
    ``e[n] = c1 e[n-1] - c2 e[n-2] + a^2 f[n-2]`` (:func:`dmpplus.dynamics.integrate`), whose impulse
    response is ``r[m]`` (``r[0] = 1``). With ``n = P - 2`` targets, the last position moves by
    ``a^2 r[n-1-j]`` per unit of ``f[j]`` and the last step ``y[P-1] - y[P-2]`` (the final
    velocity times ``dt``) by ``a^2 (r[n-1-j] - r[n-2-j])``. Rows are returned without the common
    factor ``a^2`` (a constraint ``A r = 0`` does not depend on it).
    """
    return _end_rows(n_targets, step, alpha_z, beta_z).copy()


def _euler_response(drive: np.ndarray, step: float, alpha_z: float, beta_z: float) -> np.ndarray:
    """The Euler filter of eq. (1) with gain ``step^2`` along the last axis of ``drive``: :func:`scipy.signal.lfilter`'s values."""
    c1, c2 = _euler_filter(step, alpha_z, beta_z)
    num, den = np.array([step * step]), np.array([1.0, -c1, c2])
    return lfilter(num, den, drive, axis=-1)


def _position_response(f: np.ndarray, step: float, alpha_z: float, beta_z: float) -> np.ndarray:
    """Positions ``(n + 2, M)`` the Euler recursion of eq. (1) reaches from rest at 0 under the drive ``f`` ``(n, M)``."""
    c1, c2 = _euler_filter(step, alpha_z, beta_z)
    out = np.zeros((f.shape[0] + 2, f.shape[1]))
    out[2:] = lfilter([1.0], [1.0, -c1, c2], (step * step) * f, axis=0)
    return out


def centred_systems(moments: np.ndarray, centers: np.ndarray):
    """Each kernel's 2x2 system of eq. (9) in its centred parameters, from the ``[1, x, x^2]`` sums of ``moments``.

    Returns ``(s_w, s_u, s_uu, det, ok)`` ``(N,)`` each: ``sum psi``, ``sum psi (x - c)``,
    ``sum psi (x - c)^2``, the determinant and whether it is regular (``SINGULAR_RTOL``).
    """
    s_w, s_x, s_xx = moments[:, 0], moments[:, 1], moments[:, 2]
    s_u = s_x - centers * s_w
    s_uu = s_xx - 2.0 * centers * s_x + centers * centers * s_w
    det = s_uu * s_w - s_u * s_u
    return s_w, s_u, s_uu, det, det > SINGULAR_RTOL * np.abs(s_uu * s_w)


def lwr_with_bias_end(
    x, f, basis: Basis, centers, epsilon: float, step: float, alpha_z: float, beta_z: float, *, exact_end: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (9) for every kernel, then a correction along the two directions that move the end state.

    ``x`` are the phases of the forcing targets ``f`` (samples ``0..P-3`` of a demonstration on
    a uniform grid, ``step = dt / T``). The per-kernel lines ``theta*`` of eq. (9) leave a residual
    ``r = f_hat - f`` which the Euler reproduction integrates into its position error
    ``e = L r`` (``L`` the filter of :func:`dmpplus.dynamics.integrate`, run from rest); the end
    state (last position, last step) moves by ``A r`` (:func:`end_state_rows`). With the
    parameters centred on their kernels, ``theta_i = (w_i, b_i + w_i c_i)``, the blended forcing of
    eq. (5) is ``f_hat = Phi theta``, ``Phi_i = psi_i [x - c_i, 1] / (sum psi + eps)``, so ``A r``
    is linear in ``theta`` through ``G = A Phi`` (``2 x 2N``). The directions that move the end
    state at the least cost to eq. (9) itself (the metric of the kernels' moment matrices
    ``M_i``, block diagonal ``H``) are the columns of ``H^-1 G^T``, and the parameters are

        theta = theta* - H^-1 G^T mu,   mu (2 x D)

    - ``exact_end=False``: ``mu`` minimises the reproduction's squared position error over the
      demonstration, ``|| e - L Phi H^-1 G^T mu ||^2`` (two unknowns per dimension, so the
      training error is never above that of eq. (9) alone, ``mu = 0``);
    - ``exact_end=True``: ``mu = (G H^-1 G^T)^-1 A r*``, so the reproduction ends exactly at the
      demonstrated last position with the demonstrated last step (final velocity).

    ``H^-1 G^T`` is carried mostly by the last kernels (``A`` decays as the critically damped
    response, ``exp(-alpha_z / 2 (1 - t/T))``). Kernels whose 2x2 system is degenerate keep their
    fallback values. One pass over the data gathers the moments and ``G``; ``exact_end=False``
    needs a second one for the residual.
    """
    n = centers.shape[0]
    rows = _end_rows(f.shape[0], step, alpha_z, beta_z)
    cols = np.column_stack([np.ones_like(x), x, x * x, f, x[:, None] * f])
    mom = None
    g_w = np.zeros((2, n))  # sum_k A[:, k] psi_ik x_k / S_k
    g_b = np.zeros((2, n))  # sum_k A[:, k] psi_ik / S_k
    for s, e in sample_chunks(x.shape[0], n):
        psi = basis(x[s:e])
        m = psi.T @ cols[s:e]
        mom = m if mom is None else mom + m
        a_s = rows[:, s:e] / (psi.sum(axis=1) + epsilon)
        g_b += a_s @ psi
        g_w += (a_s * x[s:e]) @ psi
    w, b = solve_lwr_with_bias(mom, centers)
    s_w, s_u, s_uu, det, ok = centred_systems(mom, centers)
    if not np.any(ok):
        return w, b
    g_u = g_w - centers * g_b  # G in the centred parameters (w_i, b_i + w_i c_i)
    safe = np.where(ok, det, 1.0)
    # H^-1 G^T, kernel by kernel: [[s_w, -s_u], [-s_u, s_uu]] / det applied to (g_u, g_b)
    dir_u = np.where(ok, (s_w * g_u - s_u * g_b) / safe, 0.0)  # (2, N): the w component
    dir_b = np.where(ok, (s_uu * g_b - s_u * g_u) / safe, 0.0)  # (2, N): the centred-b component
    if exact_end:
        end_error = g_w @ w + g_b @ b - rows @ f  # (2, D): A r for the per-kernel lines
        k = g_u @ dir_u.T + g_b @ dir_b.T  # G H^-1 G^T, (2, 2)
        with np.errstate(all="ignore"):
            mu = np.linalg.lstsq(k, end_error, rcond=None)[0]
    else:
        d = f.shape[1]
        resid = np.empty_like(f)  # r = f_hat - f
        drive = np.empty((f.shape[0], 2))  # Phi H^-1 G^T: the forcing each direction adds
        wb = np.hstack([w, b])
        for s, e in sample_chunks(x.shape[0], n):
            psi = basis(x[s:e])
            psi /= (psi.sum(axis=1) + epsilon)[:, None]
            fw = psi @ wb
            resid[s:e] = fw[:, :d] * x[s:e, None] + fw[:, d:] - f[s:e]
            u = x[s:e, None] - centers
            drive[s:e] = (psi * u) @ dir_u.T + psi @ dir_b.T
        err = _position_response(resid, step, alpha_z, beta_z)
        resp = _position_response(drive, step, alpha_z, beta_z)
        with np.errstate(all="ignore"):
            mu = np.linalg.lstsq(resp, err, rcond=None)[0]
    if not np.all(np.isfinite(mu)):
        return w, b
    dw = -dir_u.T @ mu  # (N, D)
    dbc = -dir_b.T @ mu
    return w + dw, b + dbc - centers[:, None] * dw


#: Kernels up to which :func:`goal_geometry` solves its per-kernel 2x2 systems on Python floats (the
#: same IEEE operations as its array path): for a handful of kernels the array operations cost more in
#: calls than in arithmetic.
SMALL_DIRECTIONS = 32


def goal_geometry(basis, x, centers, moments, epsilon: float, step: float, alpha_z: float, beta_z: float):
    """What :func:`lwr_with_bias_to_goal` needs of a demonstration's grid, whatever its targets; ``None`` if nothing can move.

    ``basis`` is the whole basis kernel-major ``(N, P)``, or kernel by kernel ``[(a, b, psi)]``
    (kernel ``i``'s values on targets ``a..b-1``, 0 elsewhere); ``moments`` are the kernels'
    :func:`lwr_moments` (only their ``[1, x, x^2]`` sums are used). With the directions
    ``H^-1 G^T`` of :func:`lwr_with_bias_end` (``dir_u``, ``dir_b``, ``(2, N)``), ``R`` their
    effect on the reproduction's positions (``P x 2``) and ``C`` their effect on its end state
    (last position, last step; ``2 x 2``, the end rows ``l`` of the filter ``L`` of
    :func:`dmpplus.dynamics.integrate` applied to the directions' forcing), ``V = C^-1`` turns an
    end-state error into the ``mu`` that removes it, changing the positions by ``R V``. The
    targets enter only through eq. (9)'s residual ``r = Phi theta* - f``: the end-state error is
    ``l . r`` (:func:`end_state_rows`) and ``e . R V = k . r`` with ``k = L^T R V``, dot products
    with ``f`` plus per-kernel sums.
    Returns ``(V, gram, [rows_w, rows_b, -rows], dirs)``: ``V`` row by row and the upper triangle
    of ``gram = (R V)^T R V`` as floats; ``rows = [l; k]`` ``(4, P)``,
    ``rows_w[:, i] = sum rows psi_i x / S`` and ``rows_b[:, i] = sum rows psi_i / S``
    (``S = sum psi + eps``), so ``rows . (Phi theta* - f)`` is ``[rows_w, rows_b, -rows] @ [w; b; f]``
    ``(4, 2N + P)``; ``dirs = [dir_u; dir_b - dir_u c]^T`` ``(2N, 2)``: how ``mu`` moves the
    weights and the biases.
    """
    n_t, n = x.shape[0], centers.shape[0]
    small = n <= SMALL_DIRECTIONS
    if small:  # eq. (9)'s centred 2x2 system per kernel on Python floats (None: degenerate)
        systems = []
        for (s_w, s_x, s_xx), c in zip(moments[:, :3].tolist(), centers.tolist()):
            s_u = s_x - c * s_w
            s_uu = s_xx - 2.0 * c * s_x + c * c * s_w
            det = s_uu * s_w - s_u * s_u
            systems.append((s_w, s_u, s_uu, det, c) if det > SINGULAR_RTOL * abs(s_uu * s_w) else None)
        if all(system is None for system in systems):
            return None
    else:
        s_w, s_u, s_uu, det, ok = centred_systems(moments, centers)
        if not np.any(ok):
            return None
    rows = _end_rows(n_t, step, alpha_z, beta_z)
    dense = isinstance(basis, np.ndarray)
    if dense:  # the same sums as matrix products, with the division by S done on the few rows
        total = basis.sum(axis=0)
        total += epsilon
        lr = np.empty((4, n_t))
        np.divide(rows, total, out=lr[2:])
        np.multiply(lr[2:], x, out=lr[:2])
        g = lr @ basis.T  # [g_w; g_b]
    else:
        total = np.full(n_t, epsilon)
        for a, b, psi in basis:
            total[a:b] += psi
        normed = [psi / total[a:b] for a, b, psi in basis]
        g = np.empty((4, n))
        g[2:] = np.array([rows[:, a:b] @ q for (a, b, _), q in zip(basis, normed)]).T.reshape(2, n)
        g[:2] = np.array([rows[:, a:b] @ (q * x[a:b]) for (a, b, _), q in zip(basis, normed)]).T.reshape(2, n)
    # [dir_u; dir_b - dir_u c] (4, N): H^-1 G^T, its w and its b component, with G in the centred
    # parameters (w_i, b_i + w_i c_i): g_u = g_w - c g_b, and H^-1 = [[s_w, -s_u], [-s_u, s_uu]] / det
    if small:
        coef = [[], [], [], []]
        for system, col in zip(systems, zip(*g.tolist())):
            if system is None:  # a degenerate kernel keeps its fallback values
                for out in coef:
                    out.append(0.0)
                continue
            s_w, s_u, s_uu, det, c = system
            for j in range(2):
                g_w, g_b = col[j], col[2 + j]
                g_u = g_w - c * g_b
                dir_u = (s_w * g_u - s_u * g_b) / det
                dir_b = (s_uu * g_b - s_u * g_u) / det
                coef[j].append(dir_u)
                coef[2 + j].append(dir_b - dir_u * c)
        coef = np.array(coef)
    else:
        g_w, g_b = g[:2], g[2:]
        g_u = g_w - centers * g_b
        safe = np.where(ok, det, 1.0)
        coef = np.empty((4, n))
        np.divide(s_w * g_u - s_u * g_b, safe, out=coef[:2])
        np.divide(s_uu * g_b - s_u * g_u, safe, out=coef[2:])
        if not ok.all():
            coef[:, ~ok] = 0.0
        coef[2:] -= coef[:2] * centers
    a2 = step * step
    # C: how mu moves the end state (last position; last step y[P-1] - y[P-2]) of the reproduction,
    # l . (Phi H^-1 G^T) per direction: the directions' sums of G itself
    (p0, s0), (p1, s1) = (a2 * (coef[:2] @ g[:2].T + coef[2:] @ g[2:].T)).tolist()
    det_c = p0 * s1 - p1 * s0
    scale = max(abs(p0), abs(p1)) * max(abs(s0), abs(s1))
    if not (math.isfinite(det_c) and abs(det_c) > SINGULAR_RTOL * scale):
        return None
    v = (s1 / det_c, -p1 / det_c, -s0 / det_c, p0 / det_c)  # C^-1 row by row: mu per unit of end error
    v_t = np.array([[v[0], v[2]], [v[1], v[3]]])
    coef_v = np.empty((4, n))  # the directions that remove a unit end position / end step error
    np.matmul(v_t, coef[:2], out=coef_v[:2])
    np.matmul(v_t, coef[2:], out=coef_v[2:])
    if dense:
        t = coef_v @ basis  # (4, P)
        drive = t[:2] * x  # (2, P): Phi H^-1 G^T C^-1, transposed
        drive += t[2:]
        drive /= total
    else:
        drive = np.zeros((2, n_t))
        for i, ((a, b, _), q) in enumerate(zip(basis, normed)):
            drive[:, a:b] += np.outer(coef_v[:2, i], q * x[a:b]) + np.outer(coef_v[2:, i], q)
    # (R V)^T: the reproduction's change (positions 2..P+1; 0 at samples 0, 1) per unit of end
    # position / end step error removed
    rv = _euler_response(drive, step, alpha_z, beta_z)
    k = _euler_response(rv[:, ::-1], step, alpha_z, beta_z)[:, ::-1]  # L^T R C^-1
    rows_all = np.empty((4, 2 * n + n_t))  # [rows_w, rows_b, -rows], rows = [l; k]
    np.multiply(g[:2], a2, out=rows_all[:2, :n])  # l's sums: the end position's and the end step's rows of L
    np.multiply(g[2:], a2, out=rows_all[:2, n : 2 * n])
    if dense:
        kr = np.empty((4, n_t))
        np.divide(k, total, out=kr[2:])
        np.multiply(kr[2:], x, out=kr[:2])
        kk = kr @ basis.T
        rows_all[2:, :n] = kk[:2]
        rows_all[2:, n : 2 * n] = kk[2:]
    else:
        rows_all[2:, :n] = np.array([k[:, a:b] @ (q * x[a:b]) for (a, b, _), q in zip(basis, normed)]).T.reshape(2, n)
        rows_all[2:, n : 2 * n] = np.array([k[:, a:b] @ q for (a, b, _), q in zip(basis, normed)]).T.reshape(2, n)
    np.multiply(rows, -a2, out=rows_all[:2, 2 * n :])
    np.negative(k, out=rows_all[2:, 2 * n :])
    gram = rv @ rv.T
    return (v, (float(gram[0, 0]), float(gram[0, 1]), float(gram[1, 1])),
            rows_all, coef.reshape(2, 2, n).transpose(0, 2, 1).reshape(2 * n, 2))

def lwr_with_bias_to_goal(geometry, f, centers, base: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (9)'s lines ``base`` moved so the reproduction's end state nears the demonstrated one, never raising its error.

    ``geometry`` is :func:`goal_geometry` of the demonstration's grid (``None``: nothing moves),
    ``f`` the targets ``(P, D)``, ``base = (weights, biases)`` eq. (9)'s solution. In the terms of
    :func:`lwr_with_bias_end` (``theta = theta* - H^-1 G^T mu``, ``R`` how the reproduction's
    positions move per unit of ``mu``, ``e`` the position error of eq. (9)'s lines), per
    dimension:

    - ``p = V [e_end, e_step]`` is the ``mu`` that puts the reproduction's last position and last
      step (its final velocity times ``dt``) exactly on the demonstration's;
    - ``mu = s p`` with ``s = e . R p / ||R p||^2`` clipped to ``[0, 1]``: the least-squares step
      along ``p``. The training error never rises (it falls whenever ``s > 0``), and the end
      position error and the end velocity error are both multiplied by ``1 - s``: neither rises.

    A dimension with ``s = 0`` (moving its end state toward the demonstrated one would raise the
    error) keeps ``base`` bit for bit.
    """
    w0, b0 = base
    if geometry is None:
        return w0, b0
    v, gram, rows_all, dirs = geometry
    n = w0.shape[0]
    # per dimension, the end position and end step errors of eq. (9)'s lines and e . R C^-1, each
    # l . (Phi theta* - f) (f is stored dimension-major, so its transpose is the cheap one to copy)
    errors = (np.concatenate([w0.T, b0.T, f.T], axis=1) @ rows_all.T).tolist()  # (D, 4)
    g00, g01, g11 = gram
    v00, v01, v10, v11 = v
    mu0, mu1, any_moved = [], [], False  # mu = V [e_pos s, e_step s] per dimension, s the step clipped to [0, 1]
    for ep, es, nump, nums in errors:
        num = nump * ep + nums * es
        den = g00 * ep * ep + 2.0 * g01 * ep * es + g11 * es * es
        step = num / den if den > 0.0 and math.isfinite(den) else 0.0
        s = min(step, 1.0) if math.isfinite(step) and step > 0.0 else 0.0  # 0 where moving the end state raises the error
        any_moved = any_moved or s != 0.0
        ep, es = ep * s, es * s
        mu0.append(v00 * ep + v01 * es)
        mu1.append(v10 * ep + v11 * es)
    if not any_moved:
        return w0, b0
    delta = dirs @ np.array([mu0, mu1])  # (2N, D); s = 0 moves by +-0.0: base bit for bit
    return w0 - delta[:n], b0 - delta[n:]
