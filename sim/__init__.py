"""Simulated KUKA LBR iiwa 14 drawing with a compliant pen on a table (MuJoCo + Pinocchio).

``sim`` knows robots and physics; it never imports ``dmpplus`` or ``experiments``.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from .drawing import DrawingResult  # noqa: E402
from .errors import IKError, PathError, SimError, TorqueLimitError, UnstableSimulationError  # noqa: E402
from .robot import DrawingRobot, GeomShape  # noqa: E402

__all__ = [
    "DrawingRobot",
    "DrawingResult",
    "GeomShape",
    "SimError",
    "PathError",
    "IKError",
    "UnstableSimulationError",
    "TorqueLimitError",
]
