"""Error measures. Samples are ``(P,)`` or ``(P, D)``."""

from __future__ import annotations

import numpy as np

from . import _validation as v
from .errors import DMPError


@v.keyword_checked
def mse(y_true, y_pred) -> float:
    """Eq. (10): mean squared position error over samples (and averaged over dimensions)."""
    a = v.finite_array(y_true, "y_true")
    b = v.finite_array(y_pred, "y_pred")
    if a.shape != b.shape:
        raise DMPError(f"y_true and y_pred must have the same shape; got {a.shape} and {b.shape}")
    if a.size == 0:
        raise DMPError("mse needs at least one sample")
    return float(np.mean((a - b) ** 2))


@v.keyword_checked
def resample_uniform(t, y, n_samples: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Linearly resample a demonstration on a non-uniform grid onto a uniform grid of the same span."""
    t = v.time_vector(t, min_samples=2)
    y2, was_1d = v.samples(y, t.shape[0])
    n = t.shape[0] if n_samples is None else v.kernel_count(n_samples, "n_samples", minimum=2)
    tu = np.linspace(t[0], t[-1], n)
    yu = np.column_stack([np.interp(tu, t, y2[:, d]) for d in range(y2.shape[1])])
    return tu, (yu[:, 0] if was_1d else yu)
