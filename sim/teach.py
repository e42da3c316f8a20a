"""Command line: simulated kinesthetic teaching of a figure eight, with a figure.

    python -m sim.teach --out DIR [--seed 0] [--duration 10] [--path HAND.npy --rate 50]

Writes ``DIR/teaching.npz`` (``t``, ``y`` 50 Hz recording; ``intended_t``,
``intended``; ``hand``), ``DIR/teaching.json`` and ``DIR/teaching.png``
(matplotlib, imported here only).
"""

from __future__ import annotations

import os


import argparse
import sys
from pathlib import Path

import numpy as np

from ._io import atomic_write, write_json_atomic, write_npz_atomic
from .errors import SimError

__all__ = ["main", "plot_teaching"]


def plot_teaching(rec, png_path: str | os.PathLike[str]) -> Path:
    """Figure: paths in the plane, x/y over time (lag), and the recording's deviation from the intent (noise)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.interpolate import CubicSpline

    intended = CubicSpline(rec.intended_t, rec.intended, axis=0)
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    ax = axes[0]
    ax.plot(rec.intended[:, 0] * 1e3, rec.intended[:, 1] * 1e3, "k-", lw=1.0, label="intended (hand's plan)")
    ax.plot(rec.hand[:, 0] * 1e3, rec.hand[:, 1] * 1e3, color="tab:orange", lw=0.8, alpha=0.8, label="hand (lag, tremor)")
    ax.plot(rec.y[:, 0] * 1e3, rec.y[:, 1] * 1e3, ".", color="tab:blue", ms=2.5, label="recorded, 50 Hz encoders")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("Simulated kinesthetic teaching")
    ax.legend(loc="upper right", fontsize=8)
    ax = axes[1]
    sel = rec.t <= min(rec.t[-1], 2.5)
    for j, name, c in ((0, "x", "tab:blue"), (1, "y", "tab:green")):
        ax.plot(rec.t[sel], intended(rec.t[sel])[:, j] * 1e3, "-", color=c, lw=1.0, alpha=0.5, label=f"{name} intended")
        ax.plot(rec.t[sel], rec.y[sel, j] * 1e3, ".", color=c, ms=3, label=f"{name} recorded")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("position (mm)")
    ax.set_title(f"Lag behind the intent: {rec.lag_s * 1e3:.0f} ms")
    ax.legend(fontsize=8)
    ax = axes[2]
    dev = (rec.y - intended(np.clip(rec.t - rec.lag_s, 0, rec.t[-1]))) * 1e3
    ax.plot(rec.t, dev[:, 0], lw=0.8, label="x")
    ax.plot(rec.t, dev[:, 1], lw=0.8, label="y")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("recorded - lagged intent (mm)")
    ax.set_title(f"Tremor and wander (noise {rec.noise_rms_mm:.2f} mm RMS)")
    ax.legend(fontsize=8)
    png_path = Path(png_path)

    def _write(f) -> None:
        fig.savefig(f, format="png", dpi=110)

    try:
        return atomic_write(png_path, _write)
    finally:
        plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the process exit code (0 ok, 2 refused input)."""
    ap = argparse.ArgumentParser(prog="python -m sim.teach", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--duration", type=float, default=10.0, help="duration of the default figure eight (s)")
    ap.add_argument("--path", default=None, help="optional (P, 2) .npy hand path in metres instead of the eight")
    ap.add_argument("--rate", type=float, default=50.0, help="sample rate of --path (Hz)")
    args = ap.parse_args(argv)
    try:
        from .paths import figure_eight
        from .robot import DrawingRobot
        from .teaching import teach

        if args.path:
            from .draw import _load_path

            hand_xy, rate = _load_path(args.path), args.rate
        else:
            hand_xy, rate = figure_eight(duration_s=args.duration, rate_hz=50.0), 50.0
        robot = DrawingRobot()
        rec = teach(robot, hand_xy, rate, seed=args.seed)
        out = Path(args.out)
        write_npz_atomic(out / "teaching.npz", t=rec.t, y=rec.y, q=rec.q, intended_t=rec.intended_t,
                         intended=rec.intended, hand=rec.hand)
        write_json_atomic(out / "teaching.json", rec.metrics())
        png = plot_teaching(rec, out / "teaching.png")
        print((out / "teaching.json").read_text().rstrip())
        print(f"wrote {out / 'teaching.npz'}, {out / 'teaching.json'} and {png}")
    except SimError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
