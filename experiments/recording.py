"""One Rerun recording of the figure-eight experiment: teaching, adaptation and the three productions.

The file holds, on one timeline ``time`` (seconds on each movement's own clock):

- ``world/...``: the static scene (table, pedestal) in the world frame (z up, metres).
- ``learning/...``, ``adaptation/...``: the arm posed from the teaching record's 50 Hz
  encoder readings, the intended and hand paths, and the recorded pen path growing.
- ``production/<method>/...``: the arm posed from the simulation at ``frame_rate_hz``,
  the commanded path on the table, the ink appearing as it is drawn, joint angles
  ``joints/q1..q7`` and the pen force ``pen_force_n``.
- ``demos/...``: the demonstrations, rollouts and inks in the table's drawing frame (2-D).
- ``forcing/x|y/<name>``: forcing terms as time series, one view per axis, coloured by method.
- ``updated_window``: 1 inside the updated window, 0 outside, over the recording's whole time
  span; the first timed data in the file, so the viewer keeps the blueprint's time selection.

Each body's primitives are logged once, static, under ``<phase>/robot/<body>/<geom>``; the
body's pose ``world_T_body`` is a ``Transform3D`` on ``<phase>/robot/<body>``, sent as
columns for the whole phase. Ink is sent as new points per frame only, and the views show
them accumulated (visible time range from the start to the cursor).
Arrays of samples are ``(P, D)``: P samples, D dimensions.
"""

from __future__ import annotations

import os
import uuid
from collections import defaultdict
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.encodings import AbsoluteTimeRange
from scipy.spatial.transform import Rotation

import runio

if TYPE_CHECKING:
    from sim import DrawingResult, DrawingRobot, GeomShape
    from sim.teaching import TeachingRecord

__all__ = ["write_recording", "write_rrd", "recording_entities", "RecordingError", "METHOD_COLORS"]

TIMELINE = "time"
#: 1 inside the updated window, 0 outside, from the recording's first to its last time (see ``_Writer.window_first``)
WINDOW_ENTITY = "updated_window"
_WINDOW_RATE_HZ = 10.0
#: method key -> RGB; other keys get colours from ``_PALETTE``
METHOD_COLORS = {
    "dmpplus_update": (230, 120, 20),
    "dmpplus_batch": (40, 110, 220),
    "dmp_batch": (120, 120, 120),
}
#: apart from the method colours and from the demonstrations' (``DEMO_COLORS``), so an ink never wears a demo's colour
_PALETTE = [(0, 150, 190), (190, 70, 20), (110, 80, 40), (20, 40, 130)]
#: the 2-D view's demonstrations and the teaching phases
DEMO_COLORS = {"original": (40, 160, 60), "adapted": (150, 60, 200), "partial": (200, 40, 120)}
#: ink drawn this far above the table surface so it is not hidden by the sheet (m)
INK_LIFT_M = 0.0004
INK_RADIUS_M = 0.0008
LINE_RADIUS_M = 0.0006
#: 2-D entities live in the table frame (y up); Rerun's 2-D view draws y down, so they are mirrored by a transform
_FLIP_Y = rr.Transform3D(scale=[1.0, -1.0, 1.0])


class RecordingError(ValueError):
    """The inputs of a recording are inconsistent; the message says which and what was expected."""


# -- writing a file ------------------------------------------------------------------------
def write_rrd(path: str | os.PathLike[str], app_id: str, log: Callable[[rr.RecordingStream], None],
              blueprint: rrb.Blueprint | None = None, *, make_active: bool = False) -> Path:
    """Build a recording in memory with ``log(rec)``, then write its bytes to ``path`` with :func:`runio.write_bytes`.

    Rerun's file sink (``RecordingStream.save``) writes from a thread of its own: a full disk or a
    file-size limit surfaced as "RuntimeError: File-writer thread shut down prematurely" plus
    rerun's own log lines on stderr, and the file name was lost. Kept in memory (a few MB for
    these experiments), the data go to disk in one ``write``: a failure is the ``OSError``
    naming ``path`` (``runio.cli_main`` prints "cannot write ...; nothing written"), and the
    file appears whole or not at all (temporary file, fsync, ``os.replace``).

    ``blueprint`` is stored as the default blueprint, as ``save(path, default_blueprint=...)``
    did; ``make_active`` also makes it the active one (a viewer's edited layout is replaced).
    """
    rec = rr.RecordingStream(app_id, recording_id=uuid.uuid4())
    try:
        memory = rec.memory_recording()
        if blueprint is not None:
            rec.send_blueprint(blueprint, make_active=make_active, make_default=True)
        log(rec)
        rec.flush()
        data = memory.drain_as_bytes()
    finally:
        rec.disconnect()
    return runio.write_bytes(path, data)


# -- small pure helpers --------------------------------------------------------------------
def _rgb(rgba: tuple[float, ...]) -> tuple[int, int, int, int]:
    return tuple(int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgba)  # type: ignore[return-value]


def _method_color(name: str, i: int) -> tuple[int, int, int]:
    return METHOD_COLORS.get(name, _PALETTE[i % len(_PALETTE)])


def _entity_name(body: str) -> str:
    """``iiwa/link3`` -> ``link3``, ``iiwa/pen/refill`` -> ``refill``, ``table/table`` -> ``table``."""
    return body.rstrip("/").split("/")[-1]


def _frame_indices(t: np.ndarray, rate_hz: float) -> tuple[np.ndarray, np.ndarray]:
    """Frame times from ``t[0]`` to ``t[-1]`` at ``rate_hz`` and, for each, the index of the sample at or before it."""
    t = np.asarray(t, dtype=float)
    n = int(np.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1
    t_frames = t[0] + np.arange(n) / rate_hz
    idx = np.clip(np.searchsorted(t, t_frames + 1e-9, side="right") - 1, 0, len(t) - 1)
    return t_frames, idx


def _bin_by_frame(t_frames: np.ndarray, t_points: np.ndarray) -> np.ndarray:
    """Index of the frame at which each point (drawn at ``t_points``) first shows: the first frame at or after it."""
    return np.clip(np.searchsorted(t_frames, np.asarray(t_points) - 1e-9, side="left"), 0, len(t_frames) - 1)


def _check_series(name: str, t: np.ndarray, x: np.ndarray, dims: int | None = None) -> None:
    t, x = np.asarray(t), np.asarray(x)
    if t.ndim != 1 or len(t) < 1 or len(x) != len(t):
        raise RecordingError(f"{name}: expected t (P,) and samples of the same length; got {t.shape} and {x.shape}")
    if dims is not None and (x.ndim != 2 or x.shape[1] != dims):
        raise RecordingError(f"{name}: expected samples (P, {dims}); got shape {x.shape}")
    if len(t) > 1 and np.any(np.diff(t) < 0):
        k = int(np.flatnonzero(np.diff(t) < 0)[0]) + 1
        raise RecordingError(f"{name}: t must be non-decreasing; t[{k}] = {t[k]:.4f} < t[{k - 1}] = {t[k - 1]:.4f}")


# -- logging ----------------------------------------------------------------------------
class _Writer:
    """Logs into one ``RecordingStream``: geometry, poses, paths and series."""

    def __init__(self, rec: rr.RecordingStream, robot: "DrawingRobot") -> None:
        self.rec = rec
        self.robot = robot
        self.world_T_table = robot.world_T_table
        self.table_T_world = robot.table_T_world
        shapes: dict[str, list[GeomShape]] = defaultdict(list)
        for g in robot.link_geometry(include_static=True):
            shapes[g.body].append(g)
        self.shapes = dict(shapes)
        self.moving = [b for b in self.shapes if b.startswith(robot.names.robot_prefix)]
        self.static = [b for b in self.shapes if not b.startswith(robot.names.robot_prefix)]
        names = [_entity_name(b) for b in self.shapes]
        if len(set(names)) != len(names):
            raise RecordingError(f"body names do not map to distinct entity names: {sorted(self.shapes)}")
        self._surface = self._table_surface()

    def _table_surface(self) -> tuple[np.ndarray, np.ndarray]:
        """The simulated table's top as a plane (point, unit normal) in the planner's table frame.

        Paths are in the planner's table frame (``robot.world_T_table``, a belief); the scene
        shows the plant's table, which the realistic plant moves by up to +-3 mm and tilts
        (``sim.plant``). Ink put at the belief's height sank under the drawn sheet (worst
        robustness episode: table 2.1 mm higher, the ink hidden). Without a ``top`` box the
        belief itself is the surface.
        """
        fk = self.robot.forward_kinematics(self.robot.q_centre)
        for b in self.static:
            for g in self.shapes[b]:
                if g.type == "box" and _entity_name(g.name) == "top":
                    T = self.table_T_world @ fk[b] @ g.body_T_geom
                    return T[:3, :3] @ [0.0, 0.0, g.size[2]] + T[:3, 3], T[:3, 2] / np.linalg.norm(T[:3, 2])
        return np.zeros(3), np.array([0.0, 0.0, 1.0])

    def surface_height(self, xy: np.ndarray) -> np.ndarray:
        """Height (m) of the simulated table's top above the planner's table at table-frame points ``xy`` (P, 2)."""
        p, n = self._surface
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        return p[2] - ((xy[:, 0] - p[0]) * n[0] + (xy[:, 1] - p[1]) * n[1]) / n[2]

    def on_table(self, xy: np.ndarray, z_m: float = 0.0) -> np.ndarray:
        """World points (P, 3) ``z_m`` above the simulated table's top at table-frame points ``xy`` (P, 2)."""
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        p = np.column_stack([xy, self.surface_height(xy) + z_m])
        return p @ self.world_T_table[:3, :3].T + self.world_T_table[:3, 3]

    # geometry
    def shapes_static(self, body_path: str, shapes: list["GeomShape"]) -> None:
        """Log a body's primitives once, each under ``body_path/<geom>`` in the body frame."""
        for g in shapes:
            T = g.body_T_geom
            quat = Rotation.from_matrix(T[:3, :3]).as_quat()  # x, y, z, w as Rerun wants
            color = _rgb(g.rgba)
            path = f"{body_path}/{_entity_name(g.name)}"
            if g.type == "capsule":
                r, h = g.size
                # MuJoCo's capsule is centred on its origin; Rerun's runs from z = 0 to z = length
                start = T[:3, 3] - h * T[:3, 2]
                arch = rr.Capsules3D(lengths=[2 * h], radii=[r], translations=[start], quaternions=[quat],
                                     colors=[color], fill_mode="solid")
            elif g.type == "cylinder":
                r, h = g.size
                arch = rr.Cylinders3D(lengths=[2 * h], radii=[r], centers=[T[:3, 3]], quaternions=[quat],
                                      colors=[color], fill_mode="solid")
            elif g.type == "box":
                arch = rr.Boxes3D(half_sizes=[g.size], centers=[T[:3, 3]], quaternions=[quat], colors=[color],
                                  fill_mode="solid")
            elif g.type in ("sphere", "ellipsoid"):
                half = [g.size[0]] * 3 if g.type == "sphere" else list(g.size)
                arch = rr.Ellipsoids3D(half_sizes=[half], centers=[T[:3, 3]], quaternions=[quat], colors=[color],
                                       fill_mode="solid")
            else:  # pragma: no cover - link_geometry filters the types
                continue
            self.rec.log(path, arch, static=True)

    def scene(self) -> None:
        """The static scene: table and pedestal posed once.

        No ``ViewCoordinates`` at the root: it would mark the whole tree as a 3-D space, where a
        2-D view does not show ``demos/``; the 3-D views get "z up" from their eye controls.
        """
        fk = self.robot.forward_kinematics(self.robot.q_centre)
        for b in self.static:
            path = f"world/{_entity_name(b)}"
            T = fk[b]
            quat = Rotation.from_matrix(T[:3, :3]).as_quat()
            self.rec.log(path, rr.Transform3D(translation=T[:3, 3], quaternion=quat), static=True)
            self.shapes_static(path, self.shapes[b])

    def arm(self, root: str, t: np.ndarray, q: np.ndarray) -> None:
        """The arm under ``root/robot``: static primitives, and ``world_T_body`` at each ``t`` (F,) for ``q`` (F, 7)."""
        robot = self.robot
        n_frames = len(t)
        fks = [robot.forward_kinematics(qi) for qi in q]  # MuJoCo kinematics, one call per frame
        # the refill slides in while the pen presses on the table: put the tip on the surface then
        link7, pen, refill = robot.names.link7_body, robot.names.pen_body, robot.names.refill_body
        world_T_link7 = np.stack([f[link7] for f in fks])
        world_T_tip = world_T_link7 @ robot.link7_T_tip
        tip_table = world_T_tip[:, :3, 3] @ self.table_T_world[:3, :3].T + self.table_T_world[:3, 3]
        slide = np.clip(tip_table[:, 2] - self.surface_height(tip_table[:, :2]), -0.010, 0.0)
        time_col = rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))
        for b in self.moving:
            path = f"{root}/robot/{_entity_name(b)}"
            self.shapes_static(path, self.shapes[b])
            T = np.stack([f[b] for f in fks])
            pos = T[:, :3, 3].copy()
            if b == refill:
                pos += slide[:, None] * np.stack([f[pen] for f in fks])[:, :3, 2]
            quat = Rotation.from_matrix(T[:, :3, :3]).as_quat()
            if n_frames:
                self.rec.send_columns(path, indexes=[time_col],
                                      columns=rr.Transform3D.columns(translation=pos, quaternion=quat))

    def growing_points(self, path: str, t_frames: np.ndarray, t_points: np.ndarray, points: np.ndarray,
                       color: tuple[int, ...], radius: float, dims: int) -> None:
        """Points appearing over time: each frame carries only the points new since the previous frame."""
        if len(points) == 0:
            return
        frame = _bin_by_frame(t_frames, t_points)
        counts = np.bincount(frame, minlength=len(t_frames))
        keep = counts > 0
        order = np.argsort(frame, kind="stable")
        arch = rr.Points3D if dims == 3 else rr.Points2D
        cols = arch.columns(positions=points[order]).partition(lengths=counts[keep])
        self.rec.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=t_frames[keep])], columns=cols)
        self.rec.log(path, arch.from_fields(radii=[radius], colors=[color]), static=True)

    def line3d(self, path: str, xy: np.ndarray, color: tuple[int, ...], z_m: float = INK_LIFT_M / 2) -> None:
        """A static line strip on the table surface for table-frame points ``xy`` (P, 2)."""
        self.rec.log(path, rr.LineStrips3D([self.on_table(xy, z_m)], radii=[LINE_RADIUS_M],
                                           colors=[color]), static=True)

    def line2d(self, path: str, xy: np.ndarray, color: tuple[int, ...], label: str | None = None) -> None:
        """A static 2-D line strip for table-frame points ``xy`` (P, 2)."""
        self.rec.log(path, rr.LineStrips2D([np.asarray(xy, dtype=float)], radii=[LINE_RADIUS_M], colors=[color],
                                           labels=[label] if label else None), static=True)

    def window_first(self, t_span: tuple[float, float], window_s: tuple[float, float]) -> None:
        """The updated window as a 0/1 series over the whole recording, logged before any other timed data.

        Rerun's viewer moves a blueprint's time selection that lies beyond the data loaded so far
        back inside it while the file is still loading, keeping its length: the rhythmic window
        52-58 s, with the 0-32 s teaching logged first, showed at 26-32 s. A series from the
        recording's first to its last time, sent before everything else, makes the loaded range
        cover the window from the first chunk on (and shows the window on the timeline).
        """
        t0, t1 = t_span
        w0, w1 = window_s
        grid = np.linspace(t0, t1, int(np.ceil((t1 - t0) * _WINDOW_RATE_HZ)) + 1)
        t = np.unique(np.concatenate([grid, [w0, w1]]))
        inside = ((t >= w0) & (t <= w1)).astype(float)
        self.rec.log(WINDOW_ENTITY, rr.SeriesLines(names=["updated window"], colors=[(250, 210, 60)], widths=[2.0]),
                     static=True)
        self.rec.send_columns(WINDOW_ENTITY, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                              columns=rr.Scalars.columns(scalars=inside))

    def scalars(self, path: str, t: np.ndarray, x: np.ndarray, name: str, color: tuple[int, ...],
                width: float = 1.5) -> None:
        """A time series on ``time``: samples ``x`` (P,) at ``t`` (P,)."""
        self.rec.log(path, rr.SeriesLines(names=[name], colors=[color], widths=[width]), static=True)
        self.rec.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(t, dtype=float))],
                              columns=rr.Scalars.columns(scalars=np.asarray(x, dtype=float)))


def _joint_colors() -> list[tuple[int, int, int]]:
    import matplotlib  # only for its colour map; no figures

    cmap = matplotlib.colormaps["tab10"]
    return [tuple(int(255 * c) for c in cmap(j)[:3]) for j in range(7)]


def _blueprint(methods: list[str], window_s: tuple[float, float], world_T_table: np.ndarray,
               t_span: tuple[float, float]) -> rrb.Blueprint:
    """Default layout: per-phase 3-D tabs on the left; 2-D demos, joints, force and forcing on the right.

    The 3-D and 2-D views show data from the start up to the time cursor, so ink logged as
    new points per frame accumulates; the time panel opens on ``time`` with the updated
    window selected. The time series open on the whole span ``t_span`` (s): left to itself the
    viewer showed the last ~30 s of the 82-s rhythmic run next to 30 s of empty axis.
    """
    whole = rrb.TimeAxis(view_range=rrb.TimeRange(start=rrb.TimeRangeBoundary.absolute(seconds=t_span[0]),
                                                  end=rrb.TimeRangeBoundary.absolute(seconds=t_span[1])))
    accumulate = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                      end=rrb.TimeRangeBoundary.cursor_relative())
    table = world_T_table[:3, 3]
    eye = rrb.EyeControls3D(position=table + np.array([1.1, -1.2, 0.8]), look_target=table * [0.6, 0.6, 1.0],
                            eye_up=[0.0, 0.0, 1.0])
    phases = [f"production/{m}" for m in methods] + ["learning", "adaptation"]
    views3d = [
        rrb.Spatial3DView(name=f"3-D {p.split('/')[-1]}", origin="/", contents=["+ /world/**", f"+ /{p}/**"],
                          time_ranges=accumulate, eye_controls=eye)
        for p in phases
    ]
    joints = [rrb.TimeSeriesView(name=f"joints {m} (rad)", origin=f"production/{m}/joints", axis_x=whole)
              for m in methods]
    window = AbsoluteTimeRange(min=int(round(window_s[0] * 1e9)), max=int(round(window_s[1] * 1e9)))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Tabs(*views3d),
            rrb.Vertical(
                rrb.Spatial2DView(name="demonstrations and inks (table frame, m)", origin="demos",
                                  time_ranges=accumulate),
                rrb.Tabs(*joints),
                rrb.TimeSeriesView(name="pen force (N)", origin="production",
                                   contents=[f"+ /production/{m}/pen_force_n" for m in methods], axis_x=whole),
                rrb.Tabs(
                    rrb.TimeSeriesView(name="forcing term x", origin="forcing/x", axis_x=whole),
                    rrb.TimeSeriesView(name="forcing term y", origin="forcing/y", axis_x=whole),
                ),
                row_shares=[3, 2, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        rrb.TimePanel(timeline=TIMELINE, state="expanded", time_selection=window),
        collapse_panels=False,
    )


def write_recording(
    path: str | os.PathLike[str],
    *,
    robot: "DrawingRobot",
    learning: "TeachingRecord",
    adaptation: "TeachingRecord",
    demo_t: np.ndarray,
    demo: np.ndarray,
    adapted_t: np.ndarray,
    adapted: np.ndarray,
    productions: dict[str, "DrawingResult"],
    rollouts: dict[str, np.ndarray],
    forcing: dict[str, tuple[np.ndarray, np.ndarray]],
    updated_window_s: tuple[float, float],
    frame_rate_hz: float = 25.0,
    app_id: str = "dmpplus_figure_eight",
) -> Path:
    """Write the experiment as one Rerun recording ``path`` (``.rrd``) with a default blueprint; return its path.

    ``demo`` (P, 2) and ``adapted`` (P', 2) are table-frame paths (m) at ``demo_t``, ``adapted_t``;
    ``rollouts[m]`` (P, 2) is method ``m``'s commanded path on ``demo_t``; ``forcing[name]`` is
    ``(t (P',), f (P', 2))``. The recording is built in memory and written by :func:`write_rrd`:
    a reader never sees half a recording, and a full disk is an ``OSError`` naming ``path``.
    """
    out = Path(path)
    if not out.parent.is_dir():
        raise RecordingError(f"folder {out.parent} of the recording does not exist")
    if not (np.isfinite(frame_rate_hz) and 1.0 <= frame_rate_hz <= 200.0):
        raise RecordingError(f"frame_rate_hz must be in [1, 200] Hz; got {frame_rate_hz}")
    if not productions:
        raise RecordingError("productions is empty; expected at least one method's DrawingResult")
    _check_series("demo", demo_t, demo, 2)
    _check_series("adapted", adapted_t, adapted, 2)
    for m, xy in rollouts.items():
        _check_series(f"rollouts[{m!r}]", demo_t, xy, 2)
    for name, (ft, f) in forcing.items():
        _check_series(f"forcing[{name!r}]", ft, f, 2)
    w0, w1 = map(float, updated_window_s)
    if not w0 <= w1:
        raise RecordingError(f"updated_window_s must be (start, end) with start <= end; got {updated_window_s}")
    methods = list(productions)
    colors = {m: _method_color(m, i) for i, m in enumerate(methods)}

    t_span = _time_span(learning, adaptation, productions, forcing, (w0, w1))

    def log(rec: rr.RecordingStream) -> None:
        w = _Writer(rec, robot)
        w.window_first(t_span, (w0, w1))
        w.scene()
        _log_teaching(w, "learning", learning, (40, 160, 60))
        _log_teaching(w, "adaptation", adaptation, (200, 40, 120))
        jcolors = _joint_colors()
        for m in methods:
            _log_production(w, m, productions[m], colors[m], frame_rate_hz, jcolors)
        _log_demos(w, demo, adapted, adapted_t, adaptation, rollouts, productions, colors, (w0, w1), frame_rate_hz)
        for i, (name, (ft, f)) in enumerate(forcing.items()):
            # targets (eq. 7 from encoder data: tremor differentiated twice) thin and light, so the learned terms show
            target = "target" in name
            shade = colors.get(name, (165, 165, 165) if target else _PALETTE[i % len(_PALETTE)])
            for k, axis in enumerate("xy"):
                w.scalars(f"forcing/{axis}/{name}", ft, np.asarray(f)[:, k], f"{name} {axis}", shade,
                          width=0.75 if target else 1.5)

    return write_rrd(out, app_id, log, _blueprint(methods, (w0, w1), robot.world_T_table, t_span))


def _time_span(learning: "TeachingRecord", adaptation: "TeachingRecord", productions: dict[str, "DrawingResult"],
               forcing: dict[str, tuple[np.ndarray, np.ndarray]], window_s: tuple[float, float]) -> tuple[float, float]:
    """First and last time (s) of anything the recording puts on ``time``, the window included."""
    ts = [np.asarray(learning.t, dtype=float), np.asarray(adaptation.t, dtype=float), np.asarray(window_s, dtype=float)]
    for res in productions.values():
        ts += [np.asarray(res.sim_t, dtype=float), np.asarray(res.drawn_t, dtype=float)]
    ts += [np.asarray(ft, dtype=float) for ft, _ in forcing.values()]
    ts = [t for t in ts if t.size]
    return float(min(t.min() for t in ts)), float(max(t.max() for t in ts))


def _log_teaching(w: _Writer, root: str, record: "TeachingRecord", color: tuple[int, int, int]) -> None:
    """A demonstration: the arm at the 50 Hz encoder samples, intended and hand paths, the recording growing."""
    _check_series(f"{root} record", record.t, record.q, 7)
    w.arm(root, record.t, record.q)
    w.line3d(f"{root}/intended", record.intended, (150, 150, 150))
    w.line3d(f"{root}/hand", record.hand, (230, 170, 120))
    pts = w.on_table(record.y, INK_LIFT_M)
    w.growing_points(f"{root}/recorded", record.t, record.t, pts, color, INK_RADIUS_M, 3)


def _log_production(w: _Writer, m: str, res: "DrawingResult", color: tuple[int, int, int], frame_rate_hz: float,
                    jcolors: list[tuple[int, int, int]]) -> None:
    """One production: the arm at ``frame_rate_hz``, commanded path, ink as drawn, joints and pen force."""
    root = f"production/{m}"
    _check_series(f"productions[{m!r}] sim", res.sim_t, res.sim_q, 7)
    t_frames, idx = _frame_indices(res.sim_t, frame_rate_hz)
    w.arm(root, t_frames, res.sim_q[idx])
    w.line3d(f"{root}/commanded", res.commanded, (60, 60, 60))
    ink = w.on_table(res.drawn, INK_LIFT_M)
    w.growing_points(f"{root}/ink", t_frames, res.drawn_t, ink, color, INK_RADIUS_M, 3)
    for j in range(res.sim_q.shape[1]):
        w.scalars(f"{root}/joints/q{j + 1}", res.sim_t, res.sim_q[:, j], f"{m} q{j + 1}", jcolors[j])
    w.scalars(f"{root}/pen_force_n", res.sim_t, res.sim_force_n, f"{m} pen force (N)", color)


def _log_demos(w: _Writer, demo: np.ndarray, adapted: np.ndarray, adapted_t: np.ndarray,
               adaptation: "TeachingRecord", rollouts: dict[str, np.ndarray],
               productions: dict[str, "DrawingResult"], colors: dict[str, tuple[int, int, int]],
               window_s: tuple[float, float], frame_rate_hz: float) -> None:
    """The 2-D table-frame view: demonstrations, the updated window, rollouts and inks (inks grow with time)."""
    rec = w.rec
    for top in ("original", "adapted", "partial", "labels", "updated_window", "rollout", "ink"):
        rec.log(f"demos/{top}", _FLIP_Y, static=True)
    curves = {"original": np.asarray(demo, dtype=float), "adapted": np.asarray(adapted, dtype=float),
              "partial": np.asarray(adaptation.y, dtype=float)}
    for name, xy in curves.items():
        w.line2d(f"demos/{name}", xy, DEMO_COLORS[name])
    # a strip's label sits at its centre, and the three curves share one (the eight's crossing):
    # each name goes on a point of its own curve instead, apart from the others (see label_anchors)
    for name, p in label_anchors(curves).items():
        rec.log(f"demos/labels/{name}", rr.Points2D([p], radii=[2 * LINE_RADIUS_M], colors=[DEMO_COLORS[name]],
                                                     labels=[name], show_labels=True), static=True)
    inside = (adapted_t >= window_s[0]) & (adapted_t <= window_s[1])
    if inside.sum() >= 2:
        rec.log("demos/updated_window", rr.LineStrips2D([adapted[inside]], radii=[3 * LINE_RADIUS_M],
                                                        colors=[(250, 210, 60, 140)]), static=True)
    for m, xy in rollouts.items():
        w.line2d(f"demos/rollout/{m}", xy, colors.get(m, (90, 90, 90)))
    for m, res in productions.items():
        if len(res.drawn):
            k0, k1 = np.floor(res.drawn_t[0] * frame_rate_hz), np.ceil(res.drawn_t[-1] * frame_rate_hz)
            t_frames = np.arange(k0, k1 + 1) / frame_rate_hz
            w.growing_points(f"demos/ink/{m}", t_frames, res.drawn_t, res.drawn, colors[m], INK_RADIUS_M, 2)


def _min_distance(a: np.ndarray, b: np.ndarray, max_points: int = 1000) -> np.ndarray:
    """Distance from each point of ``a`` (P, 2) to the nearest of ``b`` (Q, 2), ``b`` thinned to ``max_points``."""
    b = b[:: max(1, len(b) // max_points)]
    out = np.empty(len(a))
    for k in range(0, len(a), 1000):  # (1000, <=2000) distances at a time
        out[k:k + 1000] = np.min(np.linalg.norm(a[k:k + 1000, None, :] - b[None, :, :], axis=2), axis=1)
    return out


def label_anchors(curves: dict[str, np.ndarray], contrast: dict[str, str] | None = None,
                  min_gap_fraction: float = 0.1) -> dict[str, np.ndarray]:
    """One point on each curve (P_i, 2) where its label goes, so that no two labels coincide.

    A curve with a ``contrast`` curve is labelled where it is farthest from it (by default
    ``original`` where the adapted curve left it, and ``adapted`` on the redrawn part); any other
    curve (the partial demonstration) at its first point, where the person started. A label
    closer than ``min_gap_fraction`` of the drawing's extent to one placed before moves to the
    point of its curve farthest from those. Empty curves get no label.
    """
    contrast = {"original": "adapted", "adapted": "original"} if contrast is None else contrast
    names = [n for n, xy in curves.items() if len(xy)]
    if not names:
        return {}
    every = np.vstack([curves[n] for n in names])
    gap = min_gap_fraction * float(np.max(np.ptp(every, axis=0)))
    placed: dict[str, np.ndarray] = {}
    for n in names:
        xy = curves[n]
        other = contrast.get(n)
        k = int(np.argmax(_min_distance(xy, curves[other]))) if other in names else 0
        if placed:
            to_placed = _min_distance(xy, np.array(list(placed.values())))
            if to_placed[k] < gap:
                k = int(np.argmax(to_placed))
        placed[n] = xy[k]
    return placed


def recording_entities(path: str | os.PathLike[str]) -> dict[str, int]:
    """Entity path -> number of rows in a recording file (static and temporal chunks together)."""
    from rerun.chunk import RrdReader

    counts: dict[str, int] = defaultdict(int)
    for chunk in RrdReader(Path(path)).stream():
        counts[str(chunk.entity_path)] += int(chunk.num_rows)
    return dict(counts)
