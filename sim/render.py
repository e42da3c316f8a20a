"""Off-screen PNG snapshot of the scene with ``mujoco.Renderer`` (EGL by default).

Raises ``RenderingUnavailableError`` with a clear message where no OpenGL
context can be created; callers skip the snapshot then.
"""

from __future__ import annotations

import os


import struct
import zlib
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from ._gl import check_rendering
from ._io import atomic_write
from .errors import RenderingUnavailableError, SimError

if TYPE_CHECKING:
    from .robot import DrawingRobot

__all__ = ["render_snapshot", "encode_png"]

#: most ink dots drawn into a snapshot (the path is subsampled beyond that)
MAX_INK_DOTS = 3000


def encode_png(rgb: np.ndarray) -> bytes:
    """Encode an (H, W, 3) uint8 image as PNG bytes (no imaging library needed)."""
    rgb = np.ascontiguousarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise SimError(f"expected an (H, W, 3) uint8 image; got shape {rgb.shape}, dtype {rgb.dtype}")
    h, w, _ = rgb.shape
    raw = np.hstack([np.zeros((h, 1), np.uint8), rgb.reshape(h, w * 3)]).tobytes()

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)

    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(raw, 6))
        + chunk(b"IEND", b"")
    )


def render_snapshot(
    robot: "DrawingRobot",
    png_path: str | os.PathLike[str],
    q: np.ndarray | None = None,
    ink_xy: np.ndarray | None = None,
    *,
    width: int = 640,
    height: int = 480,
    camera: str = "overview",
) -> Path:
    """Render the scene with the arm at ``q`` (default: the drawing-centre posture) and ``ink_xy`` (M, 2) as dots."""
    check_rendering()  # the GL backend is checked here, when rendering is asked for, not at import
    if not (16 <= width <= 4096 and 16 <= height <= 4096):
        raise SimError(f"width and height must be 16-4096 pixels; got {width} x {height}")
    m = robot.model
    if m.vis.global_.offwidth < width or m.vis.global_.offheight < height:
        m.vis.global_.offwidth, m.vis.global_.offheight = max(width, 640), max(height, 480)
    q = robot.q_centre if q is None else np.asarray(q, dtype=float)
    if q.shape != (7,) or not np.all(np.isfinite(q)):
        raise SimError(f"q must be 7 finite joint angles (rad); got shape {q.shape}")
    cam = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    if cam < 0:
        raise SimError(f"no camera named {camera!r} in the scene")
    try:
        renderer = mujoco.Renderer(m, height=height, width=width)
    except Exception as exc:  # EGL/OSMesa/GLFW raise different types
        raise RenderingUnavailableError(
            f"no OpenGL context for off-screen rendering with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} ({exc}); "
            "install EGL (libegl1) or OSMesa (libosmesa6) or run where a GPU/display is available"
        ) from exc
    try:
        d = mujoco.MjData(m)
        d.qpos[:7] = q
        mujoco.mj_forward(m, d)
        renderer.update_scene(d, camera=cam)
        if ink_xy is not None and len(ink_xy):
            ink = np.asarray(ink_xy, dtype=float)
            if ink.ndim != 2 or ink.shape[1] != 2:
                raise SimError(f"ink_xy must be an (M, 2) array; got shape {ink.shape}")
            ink = ink[:: max(1, int(np.ceil(len(ink) / MAX_INK_DOTS)))]
            T = robot.world_T_table
            world = np.column_stack([ink, np.full(len(ink), 0.0006)]) @ T[:3, :3].T + T[:3, 3]
            scn = renderer.scene
            for p in world:
                if scn.ngeom >= scn.maxgeom:
                    break
                mujoco.mjv_initGeom(scn.geoms[scn.ngeom], int(mujoco.mjtGeom.mjGEOM_SPHERE),
                                    np.array([0.0012, 0, 0]), p, np.eye(3).ravel(),
                                    np.array([0.05, 0.05, 0.6, 1.0], dtype=np.float32))
                scn.ngeom += 1
        rgb = renderer.render()
    finally:
        renderer.close()
    data = encode_png(rgb)
    return atomic_write(png_path, lambda f: f.write(data))
