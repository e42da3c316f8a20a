"""Test paths in the table's drawing frame: (P, 2) pen-tip x, y in metres, sampled at ``rate_hz``."""

from __future__ import annotations

import numpy as np

from .errors import PathError

__all__ = ["figure_eight", "circle"]


def _times(duration_s: float, rate_hz: float) -> np.ndarray:
    if not (np.isfinite(duration_s) and duration_s > 0 and np.isfinite(rate_hz) and rate_hz > 0):
        raise PathError(f"duration_s and rate_hz must be positive; got {duration_s}, {rate_hz}")
    return np.arange(int(round(duration_s * rate_hz)) + 1) / rate_hz


def figure_eight(
    width_m: float = 0.20, height_m: float = 0.10, duration_s: float = 10.0, rate_hz: float = 50.0
) -> np.ndarray:
    """A lemniscate-like eight ``(w/2 sin(2 pi t / T), h/2 sin(4 pi t / T))`` centred at the origin."""
    t = _times(duration_s, rate_hz)
    ph = 2.0 * np.pi * t / duration_s
    return np.column_stack([0.5 * width_m * np.sin(ph), 0.5 * height_m * np.sin(2.0 * ph)])


def circle(
    diameter_m: float = 0.10, duration_s: float = 8.0, rate_hz: float = 50.0, centre_xy: tuple[float, float] = (0.0, 0.0)
) -> np.ndarray:
    """One counter-clockwise turn of a circle at constant speed, starting at angle 0."""
    t = _times(duration_s, rate_hz)
    ph = 2.0 * np.pi * t / duration_s
    r = 0.5 * diameter_m
    return np.column_stack([centre_xy[0] + r * np.cos(ph), centre_xy[1] + r * np.sin(ph)])
