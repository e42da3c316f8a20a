"""Command line: draw a path with the simulated iiwa.

    python -m sim.draw PATH.npy --out DIR [--rate 50] [--control servo|computed_torque] [--png]

``PATH.npy`` is a (P, 2) array of pen-tip x, y in metres in the table's drawing
frame (origin at the centre of the drawing area), sampled at ``--rate`` Hz.
Writes ``DIR/drawing.npz`` and ``DIR/drawing.json`` (and ``DIR/scene.png`` with ``--png``).
"""

from __future__ import annotations



import argparse
import sys
from pathlib import Path

import numpy as np

from .errors import SimError

__all__ = ["main"]


def _load_path(p: str) -> np.ndarray:
    path = Path(p)
    if not path.is_file():
        raise SimError(f"path file {path} does not exist; expected a .npy file with a (P, 2) array in metres")
    try:
        arr = np.load(path, allow_pickle=False)
    except Exception as exc:  # numpy raises several types for a bad file
        raise SimError(f"cannot read {path} as a .npy array ({exc}); expected a (P, 2) float array in metres") from exc
    if not isinstance(arr, np.ndarray) or arr.dtype.kind not in "fiu":
        raise SimError(f"{path} must hold a numeric (P, 2) array; got {type(arr).__name__} of dtype {getattr(arr, 'dtype', None)}")
    return arr


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code (0 ok, 2 refused input)."""
    ap = argparse.ArgumentParser(prog="python -m sim.draw", description=__doc__.split("\n\n")[0])
    ap.add_argument("path", help="(P, 2) .npy array of pen-tip x, y in metres, table drawing frame")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--rate", type=float, default=50.0, help="sample rate of PATH in Hz (default 50)")
    ap.add_argument("--control", choices=("servo", "computed_torque"), default="servo")
    ap.add_argument("--plant", choices=("ideal", "realistic"), default="ideal",
                    help="simulated arm: today's ideal world or the realistic plant of sim.plant (default ideal)")
    ap.add_argument("--png", action="store_true", help="also render DIR/scene.png (needs EGL/OSMesa)")
    args = ap.parse_args(argv)
    try:
        path_xy = _load_path(args.path)
        from .robot import DrawingRobot

        robot = DrawingRobot(control=args.control, plant=args.plant)
        res = robot.draw(path_xy, rate_hz=args.rate)
        npz, js = res.save(args.out)
        print(js.read_text().rstrip())
        print(f"wrote {npz} and {js}")
        if args.png:
            from .render import render_snapshot
            from .errors import RenderingUnavailableError

            try:
                png = render_snapshot(robot, Path(args.out) / "scene.png", q=res.q[len(res.q) // 2], ink_xy=res.drawn)
                print(f"wrote {png}")
            except RenderingUnavailableError as exc:
                print(f"skipped the PNG snapshot: {exc}", file=sys.stderr)
    except SimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
