"""Simulated KUKA LBR iiwa 14 drawing with a compliant pen on a table (MuJoCo + Pinocchio).

``sim`` knows robots and physics; it never imports ``dmpplus`` or ``experiments``.
"""

import runio as _runio

from ._gl import choose_before_import

_runio.quiet_interrupt_during_startup()  # Ctrl-C while `python -m sim.X` imports: one line, exit 130

# Off-screen rendering needs a GL backend chosen before mujoco is imported (EGL where libEGL
# exists); a value mujoco does not know is set aside so that ``import sim`` cannot fail on it, and
# is reported only when a PNG snapshot is asked for (sim._gl, sim.render).
choose_before_import()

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
