"""Errors raised by the simulation package.

Every public entry point of ``sim`` validates its input and raises one of these
with a message that says what was wrong and what was expected.
"""

from __future__ import annotations

__all__ = [
    "SimError",
    "PathError",
    "IKError",
    "UnstableSimulationError",
    "TorqueLimitError",
    "RenderingUnavailableError",
]


class SimError(ValueError):
    """Base class of every error raised by ``sim``."""


class PathError(SimError):
    """A commanded or demonstrated path is malformed or leaves the drawing area."""


class IKError(SimError):
    """Inverse kinematics could not reach a target (unreachable, singular or at a joint limit)."""


class UnstableSimulationError(SimError):
    """The physics went unstable (NaN, runaway velocities, MuJoCo reset the state)."""


class TorqueLimitError(SimError):
    """A joint torque exceeded the iiwa's published limit (raised only when asked to be strict)."""


class RenderingUnavailableError(SimError):
    """No OpenGL context (EGL/OSMesa/GLFW) could be created for off-screen rendering."""
