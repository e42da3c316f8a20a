"""Simulated KUKA LBR iiwa 14 drawing with a compliant pen on a table (MuJoCo + Pinocchio).

``sim`` knows robots and physics; it never imports ``dmpplus`` or ``experiments``.
"""

import ctypes.util
import os

# Off-screen rendering needs a GL backend chosen before mujoco is imported. EGL works headless
# (Mesa llvmpipe on a CPU); where libEGL is missing, the variable is left alone so that importing
# mujoco cannot fail, and the optional PNG snapshot is skipped with a message (sim.render).
if "MUJOCO_GL" not in os.environ and ctypes.util.find_library("EGL"):
    os.environ["MUJOCO_GL"] = "egl"

from .drawing import DrawingResult  # noqa: E402
from .errors import IKError, PathError, SimError, TorqueLimitError, UnstableSimulationError  # noqa: E402
from .controller_model import ControllerModel  # noqa: E402
from .plant import PLANT_PRESETS, Plant  # noqa: E402
from .robot import DrawingRobot, GeomShape  # noqa: E402

__all__ = [
    "DrawingRobot",
    "Plant",
    "PLANT_PRESETS",
    "ControllerModel",
    "DrawingResult",
    "GeomShape",
    "SimError",
    "PathError",
    "IKError",
    "UnstableSimulationError",
    "TorqueLimitError",
]
