"""Plain numerical helpers for judging a drawing. Arrays of samples are ``(P, D)``."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .errors import SimError

__all__ = ["distance_to_polyline", "rms"]


def rms(x: np.ndarray) -> float:
    """Root mean square of ``x`` (nan for an empty array)."""
    x = np.asarray(x, dtype=float)
    return float(np.sqrt(np.mean(x * x))) if x.size else float("nan")


def distance_to_polyline(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance (M,) from each of ``points`` (M, D) to the nearest point of the polyline (N, D).

    Exact point-to-segment distances on the segments next to the nearest vertex
    (found with a k-d tree over the vertices); fine enough when the polyline is
    densely sampled relative to the distances measured.
    """
    points = np.asarray(points, dtype=float)
    polyline = np.asarray(polyline, dtype=float)
    if points.ndim != 2 or polyline.ndim != 2 or len(polyline) == 0 or (
        points.size and points.shape[1] != polyline.shape[1]
    ):
        raise SimError(
            f"points (M, D) and polyline (N >= 1, D) must be 2-D with the same D; got {points.shape}, {polyline.shape}"
        )
    if points.size == 0:
        return np.zeros(0)
    if len(polyline) == 1:
        return np.linalg.norm(points - polyline[0], axis=1)
    _, idx = cKDTree(polyline).query(points, k=min(4, len(polyline)))
    idx = np.atleast_2d(idx.T).T if idx.ndim == 1 else idx
    best = np.full(len(points), np.inf)
    n = len(polyline)
    for col in range(idx.shape[1]):
        for off in (-1, 0):
            i0 = np.clip(idx[:, col] + off, 0, n - 2)
            a, b = polyline[i0], polyline[i0 + 1]
            ab = b - a
            denom = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
            s = np.clip(np.einsum("ij,ij->i", points - a, ab) / denom, 0.0, 1.0)
            d = np.linalg.norm(points - (a + s[:, None] * ab), axis=1)
            best = np.minimum(best, d)
    return best
