"""What the controller believes about the plant beyond the model files' rigid bodies.

Sits between ``sim.plant`` (what the arm is) and ``sim.control`` (what the controller does):
the controller's rigid-body model is always the model files' (Pinocchio, ``sim.kinematics``);
this holds the rest of its beliefs, catalogue values rather than the truth.
"""

from __future__ import annotations

from dataclasses import dataclass

from .plant import (
    FILE_PEN_FRICTION,
    NOMINAL_ARMATURE,
    NOMINAL_DAMPING,
    NOMINAL_FRICTIONLOSS,
    NOMINAL_PEN_FRICTION,
    Plant,
)

__all__ = ["ControllerModel", "SERVO_FEEDFORWARDS", "NOMINAL_LOOP_DELAY_S"]

#: set-point feed-forward modes of the controllers (sim.control)
SERVO_FEEDFORWARDS = ("velocity", "inverse_dynamics", "contact")
#: the nominal loop delay the controller assumes (s), the realistic preset's (sim.plant)
NOMINAL_LOOP_DELAY_S = 0.002


@dataclass(frozen=True)
class ControllerModel:
    """What the controller believes about the plant besides the model files' rigid bodies.

    ``compensates_gravity``: the controller adds gravity torques from its (Pinocchio) model,
    because the plant has no free gravity compensation. ``armature_kg_m2``, ``damping_n_m_s``,
    ``frictionloss_n_m``: the joint terms it feeds forward (7,). ``loop_delay_s``: the delay it
    sends its set points ahead by. ``pen_friction``: the mu of its contact feed-forward.
    """

    compensates_gravity: bool = False
    armature_kg_m2: tuple[float, ...] = (0.0,) * 7
    damping_n_m_s: tuple[float, ...] = (0.0,) * 7
    frictionloss_n_m: tuple[float, ...] = (0.0,) * 7
    loop_delay_s: float = 0.0
    pen_friction: float = FILE_PEN_FRICTION

    @classmethod
    def for_plant(cls, plant: Plant) -> "ControllerModel":
        """The controller an engineer would set up for ``plant``: catalogue values, not the truth.

        For each effect the plant has, the controller knows its nominal value (``sim.plant``'s
        NOMINAL_* constants, the realistic preset), never the plant's sampled one; effects the
        plant lacks it does not compensate. The ideal plant gets the ideal (today's) controller.
        """
        has = lambda v: any(x != 0.0 for x in v)  # noqa: E731
        return cls(
            compensates_gravity=not plant.sim_gravcomp,
            armature_kg_m2=NOMINAL_ARMATURE if has(plant.armature_kg_m2) else (0.0,) * 7,
            damping_n_m_s=NOMINAL_DAMPING if has(plant.damping_n_m_s) else (0.0,) * 7,
            frictionloss_n_m=NOMINAL_FRICTIONLOSS if has(plant.frictionloss_n_m) else (0.0,) * 7,
            loop_delay_s=NOMINAL_LOOP_DELAY_S if plant.loop_delay_steps > 0 else 0.0,
            pen_friction=NOMINAL_PEN_FRICTION if plant.pen_friction != FILE_PEN_FRICTION else FILE_PEN_FRICTION,
        )

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}
