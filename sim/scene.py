"""The drawing scene composed with dm_control's PyMJCF: arena, pedestal, iiwa, pen, table.

Model files (``assets/iiwa``) are composed by attachment, never by pasting XML:
the pen is attached at the robot's flange site, the robot on a pedestal, the
table in front of it. Attached names get prefixes: ``iiwa/link7``,
``iiwa/pen/tip``, ``table/top``.
"""

from __future__ import annotations



from dataclasses import dataclass
from pathlib import Path

import numpy as np
from dm_control import mjcf

from .errors import SimError

__all__ = [
    "ASSETS_DIR",
    "ROBOT_XML",
    "PEN_XML",
    "TABLE_XML",
    "SceneLayout",
    "Names",
    "build_scene",
]

ASSETS_DIR = Path(__file__).resolve().parent.parent / "assets" / "iiwa"
ROBOT_XML = ASSETS_DIR / "iiwa14.xml"
PEN_XML = ASSETS_DIR / "pen.xml"
TABLE_XML = ASSETS_DIR / "table.xml"

#: height of the table's drawing surface above the floor, as written in table.xml (m)
TABLE_SURFACE_Z_M = 0.90


@dataclass(frozen=True)
class SceneLayout:
    """Where things stand in the world (m). The world frame is on the floor, below the robot base.

    ``drawing_centre_in_base`` is the centre of the drawing area in the robot base
    frame; the table is placed so its drawing frame lands there.
    """

    drawing_centre_in_base: tuple[float, float, float] = (0.60, 0.0, 0.20)
    timestep_s: float = 0.002

    def __post_init__(self) -> None:
        c = np.asarray(self.drawing_centre_in_base, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise SimError(f"drawing_centre_in_base must be 3 finite numbers (m); got {self.drawing_centre_in_base!r}")
        if not 0.3 <= np.hypot(c[0], c[1]) <= 0.8:
            raise SimError(
                f"drawing centre must be 0.3-0.8 m from the base axis to be drawable; got {np.hypot(c[0], c[1]):.3f} m"
            )
        if not 0.0 <= c[2] <= 0.5:
            raise SimError(f"table surface must be 0-0.5 m above the robot base; got {c[2]:.3f} m")
        if not 0.0005 <= self.timestep_s <= 0.005:
            raise SimError(f"timestep_s must be in [0.0005, 0.005] s; got {self.timestep_s}")

    @property
    def base_height_m(self) -> float:
        """Height of the robot base (top of the pedestal) above the floor."""
        return TABLE_SURFACE_Z_M - self.drawing_centre_in_base[2]


@dataclass(frozen=True)
class Names:
    """Full names of the scene's elements after attachment."""

    robot_prefix: str = "iiwa/"
    base_body: str = "iiwa/base"
    link7_body: str = "iiwa/link7"
    flange_site: str = "iiwa/flange"
    pen_body: str = "iiwa/pen/pen"
    refill_body: str = "iiwa/pen/refill"
    tip_slide_joint: str = "iiwa/pen/tip_slide"
    tip_geom: str = "iiwa/pen/tip"
    tip_site: str = "iiwa/pen/tip"
    tip_nominal_site: str = "iiwa/pen/tip_nominal"
    grip_site: str = "iiwa/pen/grip"
    table_top_geom: str = "table/top"
    drawing_site: str = "table/drawing_frame"
    camera: str = "overview"
    joints: tuple[str, ...] = tuple(f"iiwa/joint{i}" for i in range(1, 8))
    actuators: tuple[str, ...] = tuple(f"iiwa/act{i}" for i in range(1, 8))


def build_scene(layout: SceneLayout | None = None, actuator_delay_s: float = 0.0) -> mjcf.RootElement:
    """Compose the scene: floor, light, pedestal, robot with pen at the flange, table.

    ``actuator_delay_s`` > 0 delays every arm actuator's control by that time (MuJoCo's
    actuator ``delay``, a control history in the state): the loop delay of ``sim.plant``.
    Returns the PyMJCF root; compile it with ``mjcf.Physics.from_mjcf_model``.
    """
    if not (np.isfinite(actuator_delay_s) and 0.0 <= actuator_delay_s <= 0.05):
        raise SimError(f"actuator_delay_s must be in [0, 0.05] s; got {actuator_delay_s}")
    layout = layout or SceneLayout()
    for p in (ROBOT_XML, PEN_XML, TABLE_XML):
        if not p.is_file():
            raise SimError(f"model file {p} is missing; expected the project's assets/iiwa directory")

    arena = mjcf.RootElement(model="drawing_scene")
    arena.compiler.angle = "radian"
    arena.option.timestep = layout.timestep_s
    arena.option.integrator = "implicitfast"
    # elliptic friction cones: with pyramidal ones the sliding pen tip's normal force
    # chattered (periodic contact loss every ~0.1 s); elliptic cones hold 100 % contact
    arena.option.cone = "elliptic"
    arena.visual.headlight.ambient = (0.4, 0.4, 0.4)
    arena.visual.headlight.diffuse = (0.6, 0.6, 0.6)
    arena.visual.quality.shadowsize = 2048
    arena.asset.add("texture", name="grid", type="2d", builtin="checker", width=512, height=512,
                    rgb1=(0.82, 0.84, 0.86), rgb2=(0.74, 0.76, 0.78))
    arena.asset.add("material", name="grid", texture="grid", texrepeat=(8, 8), reflectance=0.05)
    arena.worldbody.add("geom", name="floor", type="plane", size=(3, 3, 0.1), material="grid",
                        contype=0, conaffinity=0)
    arena.worldbody.add("light", name="key", pos=(0.4, -1.0, 2.8), dir=(0.0, 0.4, -1.0), diffuse=(0.7, 0.7, 0.7))

    h = layout.base_height_m
    pedestal = arena.worldbody.add("body", name="pedestal")
    pedestal.add("geom", name="pedestal", type="cylinder", fromto=(0, 0, 0, 0, 0, h), size=(0.14,),
                 rgba=(0.25, 0.25, 0.28, 1), contype=0, conaffinity=0)

    robot = mjcf.from_path(str(ROBOT_XML))
    robot.model = "iiwa"
    pen = mjcf.from_path(str(PEN_XML))
    robot.find("site", "flange").attach(pen)
    if actuator_delay_s > 0.0:
        nsample = int(np.ceil(actuator_delay_s / layout.timestep_s + 1e-9)) + 2
        for act in robot.find_all("actuator"):
            act.delay = actuator_delay_s
            act.nsample = nsample
    mount = arena.worldbody.add("site", name="robot_mount", pos=(0, 0, h), size=(0.01,), group=5)
    mount.attach(robot)

    table = mjcf.from_path(str(TABLE_XML))
    cx, cy, _ = layout.drawing_centre_in_base
    table_site = arena.worldbody.add("site", name="table_mount", pos=(cx, cy, 0.0), size=(0.01,), group=5)
    table_site.attach(table)

    # sensors read back after mujoco.rollout: joint encoders, servo forces, the ink contact
    for i in range(1, 8):
        joint = robot.find("joint", f"joint{i}")
        arena.sensor.add("jointpos", name=f"q{i}", joint=joint)
        arena.sensor.add("jointvel", name=f"qd{i}", joint=joint)
        arena.sensor.add("actuatorfrc", name=f"tau{i}", actuator=robot.find("actuator", f"act{i}"))
        arena.sensor.add("jointactuatorfrc", name=f"jtau{i}", joint=joint)
    arena.sensor.add("jointpos", name="tip_slide", joint=pen.find("joint", "tip_slide"))
    arena.sensor.add("contact", name="ink", geom1=pen.find("geom", "tip"), geom2=table.find("geom", "top"),
                     num=1, data="found force pos", reduce="mindist")

    # an overview camera looking at the drawing area from the front left
    target = np.array([cx, cy, TABLE_SURFACE_Z_M])
    eye = target + np.array([0.9, -1.1, 0.75])
    fwd = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    arena.worldbody.add("camera", name="overview", pos=eye, xyaxes=np.concatenate([right, up]), fovy=45)
    return arena
