"""``DrawingRobot``: the rig (``sim.rig``) composed with drawing and teaching.

Imports run one way: model files (``sim.scene``, ``sim.kinematics``) -> ``sim.plant`` ->
``sim.controller_model`` -> ``sim.rig`` -> ``sim.control`` -> ``sim.drawing`` / ``sim.teaching``
-> ``sim.robot``. Nothing below imports this module.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .control import pen_force
from .drawing import DrawingResult, draw
from .rig import CONTROL_MODES, CT_OMEGA_IDEAL, CT_OMEGA_REALISTIC, DRAWING_AREA_HALF_M, TABLE_R_PEN_DOWN, GeomShape, Rig
from .teaching import teach, teach_partial

__all__ = ["DrawingRobot", "CONTROL_MODES", "GeomShape", "CT_OMEGA_IDEAL", "CT_OMEGA_REALISTIC",
           "DRAWING_AREA_HALF_M", "TABLE_R_PEN_DOWN"]


class DrawingRobot(Rig):
    """The simulated iiwa 14 with a compliant pen: a ``Rig`` (see its parameters) that draws and is taught."""

    @property
    def pen_force_n(self) -> float:
        """Steady pen force at the plan's press depth, calibrated on first use (for the contact feed-forward)."""
        return pen_force(self)

    def draw(self, path_xy: np.ndarray, rate_hz: float = 50.0) -> DrawingResult:
        """Draw ``path_xy`` (P, 2) m in the table's drawing frame, sampled at ``rate_hz``; see ``sim.drawing.draw``."""
        return draw(self, path_xy, rate_hz)

    def teach(
        self, hand_xy: np.ndarray, rate_hz: float = 50.0, seed: int | None = None, **kwargs: Any
    ) -> tuple[np.ndarray, np.ndarray]:
        """Simulated kinesthetic teaching of ``hand_xy`` (P, 2); returns the 50 Hz recording ``t`` (Q,), ``y`` (Q, 2).

        See ``sim.teaching.teach``.
        """
        rec = teach(self, hand_xy, rate_hz, seed=seed, **kwargs)
        return rec.t, rec.y

    def teach_partial(
        self, hand_xy: np.ndarray, on_path_xy: np.ndarray, rate_hz: float = 50.0, seed: int | None = None,
        **kwargs: Any,
    ) -> tuple[np.ndarray, np.ndarray]:
        """Teaching of a partial demonstration ``hand_xy`` that starts and ends on ``on_path_xy``; returns ``t``, ``y``."""
        rec = teach_partial(self, hand_xy, on_path_xy, rate_hz, seed, **kwargs)
        return rec.t, rec.y
