"""Which OpenGL backend mujoco gets: chosen before mujoco is imported, checked only when rendering.

mujoco (and dm_control) read ``MUJOCO_GL`` once, at import, and refuse to import at all with a
value they do not know. Nothing in ``sim`` needs OpenGL except the optional PNG snapshot (:mod:`sim.render`), so an
unusable value must not break ``import sim``: it is set aside for the import (mujoco gets
``disable``) and reported by :func:`check_rendering` when a snapshot is asked for. Unset, EGL is
chosen where libEGL exists (headless Mesa llvmpipe works on a CPU).
"""

from __future__ import annotations

import ctypes.util
import os
import platform
import sys

__all__ = ["choose_before_import", "check_rendering", "VALID_MUJOCO_GL"]

#: The values mujoco 3.x accepts (mujoco/rendering/classic/gl_context.py), by platform.
VALID_MUJOCO_GL = ("disable", "disabled", "off", "false", "0", "enable", "enabled", "on", "true", "1", "glfw", "") + {
    "Linux": ("glx", "egl", "osmesa"), "Windows": ("wgl",), "Darwin": ("cgl",)}.get(platform.system(), ())

_problem: str | None = None


def choose_before_import() -> None:
    """Set ``MUJOCO_GL`` for the coming ``import mujoco`` (no-op once mujoco is imported)."""
    global _problem
    if "mujoco" in sys.modules:
        return
    value = os.environ.get("MUJOCO_GL")
    if value is None:
        if ctypes.util.find_library("EGL"):
            os.environ["MUJOCO_GL"] = "egl"
        return
    if value.lower().strip() in VALID_MUJOCO_GL:
        return
    _problem = (f"MUJOCO_GL={value!r} is not a backend mujoco knows "
                f"({', '.join(v for v in ('egl', 'osmesa', 'glx', 'glfw', 'wgl', 'cgl') if v in VALID_MUJOCO_GL)})")
    os.environ["MUJOCO_GL"] = "disable"
    try:  # rendering disabled, so these imports cannot fail on the value
        import mujoco  # noqa: F401
        import dm_control.mjcf  # noqa: F401
    finally:
        os.environ["MUJOCO_GL"] = value  # child processes see what the user set


def check_rendering() -> None:
    """Raise ``RenderingUnavailableError`` if the user's ``MUJOCO_GL`` made rendering impossible."""
    if _problem is not None:
        from .errors import RenderingUnavailableError

        raise RenderingUnavailableError(f"{_problem}; set MUJOCO_GL=egl (headless) or osmesa, or leave it unset")
