"""The figure checks several test files share (imported by name: pytest puts this folder on sys.path).

What a person sees in a figure: no legend hides data, no curve leaves its axes, no empty band
between panels (see ``tests/test_figures.py``, which also shows that each check catches what it
should). Run on a drawn figure (``fig.canvas.draw()`` first).
"""

import numpy as np


def _display_points(ax):
    """Display coordinates (K, 2) of what ``ax`` plots: line vertices (with the segments between them sampled),
    scatter points and bars (a grid over each)."""
    pts = []
    for line in ax.get_lines():
        if line.get_label() == "_nolegend_" and not len(line.get_xdata()):
            continue
        xy = np.column_stack([np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)])
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if len(xy) < 1:
            continue
        d = line.get_transform().transform(xy)
        if len(d) > 1:  # 4 points per segment: a segment crossing a legend between two vertices counts
            f = np.linspace(0.0, 1.0, 4, endpoint=False)
            d = np.vstack([(d[:-1, None, :] + f[None, :, None] * (d[1:] - d[:-1])[:, None, :]).reshape(-1, 2), d[-1:]])
        pts.append(d)
    for coll in ax.collections:
        offs = np.asarray(coll.get_offsets(), float)
        if offs.ndim == 2 and len(offs) and offs.shape[1] == 2:
            pts.append(coll.get_offset_transform().transform(offs))
    from matplotlib.container import BarContainer

    renderer = ax.figure.canvas.get_renderer()
    g = np.linspace(0.0, 1.0, 5)
    for bars in ax.containers:  # bars as a 5 x 5 grid over each (shaded bands are no data)
        if isinstance(bars, BarContainer):
            for rect in bars.patches:
                b = rect.get_window_extent(renderer)
                if np.all(np.isfinite([b.x0, b.x1, b.y0, b.y1])):
                    gx, gy = np.meshgrid(b.x0 + g * (b.x1 - b.x0), b.y0 + g * (b.y1 - b.y0))
                    pts.append(np.column_stack([gx.ravel(), gy.ravel()]))
    return np.vstack(pts) if pts else np.empty((0, 2))


def legend_overlaps(fig):
    """[(axes title, number of plotted points under its legend)] for legends inside their axes that hide data."""
    bad = []
    renderer = fig.canvas.get_renderer()
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is None or ax.name == "3d":
            continue
        box = leg.get_window_extent(renderer)
        axbox = ax.get_window_extent(renderer)
        if box.x1 <= axbox.x0 or box.x0 >= axbox.x1 or box.y1 <= axbox.y0 or box.y0 >= axbox.y1:
            continue  # outside the axes
        p = _display_points(ax)
        p = p[(p[:, 0] >= axbox.x0) & (p[:, 0] <= axbox.x1) & (p[:, 1] >= axbox.y0) & (p[:, 1] <= axbox.y1)]
        inside = (p[:, 0] > box.x0) & (p[:, 0] < box.x1) & (p[:, 1] > box.y0) & (p[:, 1] < box.y1)
        if inside.any():
            bad.append((ax.get_title(), int(inside.sum())))
    return bad


def curves_outside(fig, tol_px: float = 1.5):
    """[(axes title, line label, number of vertices)] for lines with vertices outside their axes.

    Display coordinates, so log scales and lines in axes coordinates (``axhline``) are judged
    alike; an axes titled "zoom..." is left out, as are 3-D axes.
    """
    bad = []
    for ax in fig.axes:
        if ax.name == "3d" or ax.get_title().lower().startswith("zoom"):
            continue
        box = ax.get_window_extent(fig.canvas.get_renderer())
        for line in ax.get_lines():
            xy = np.column_stack([np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)])
            xy = xy[np.all(np.isfinite(xy), axis=1)]
            if not len(xy):
                continue
            d = line.get_transform().transform(xy)
            d = d[np.all(np.isfinite(d), axis=1)]
            out = ((d[:, 0] < box.x0 - tol_px) | (d[:, 0] > box.x1 + tol_px)
                   | (d[:, 1] < box.y0 - tol_px) | (d[:, 1] > box.y1 + tol_px))
            if out.any():
                bad.append((ax.get_title(), line.get_label(), int(out.sum())))
    return bad


#: the widest white band (inches) allowed between a panel and the one above it; Fig. 5's top row of
#: equal-aspect drawings, in a row as tall as the others, leaves 1.0 in under them
MAX_GAP_IN = 0.5


def vertical_gaps(fig):
    """[(upper title, lower title, gap in inches)] between each 2-D axes and the nearest axes above it that
    shares some of its width, each measured on its tight box (title, tick labels, axis labels, legends)."""
    renderer = fig.canvas.get_renderer()
    boxes = [(ax, ax.get_tightbbox(renderer)) for ax in fig.axes if ax.name != "3d" and ax.get_visible()]
    gaps = []
    for low, lb in boxes:
        above = [(ub.y0 - lb.y1, up) for up, ub in boxes if up is not low and ub.y0 >= lb.y1
                 and min(ub.x1, lb.x1) - max(ub.x0, lb.x0) > 0.2 * min(ub.width, lb.width)]
        if above:
            gap, up = min(above, key=lambda g: g[0])
            gaps.append((up.get_title(), low.get_title(), gap / fig.dpi))
    return gaps


def empty_bands(fig, max_gap_in: float = MAX_GAP_IN):
    """[(upper title, lower title, gap in inches)] for the gaps of :func:`vertical_gaps` wider than ``max_gap_in``."""
    return [g for g in vertical_gaps(fig) if g[2] > max_gap_in]


def problems(fig) -> list:
    """Everything the three checks find in a drawn figure: legends over data, curves outside, empty bands."""
    return legend_overlaps(fig) + curves_outside(fig) + empty_bands(fig)

