"""Physics MuJoCo does not do itself: the drilling interaction, the materials it depends
on, and the workpiece props (co-worker models join here)."""

from telecoop_envs.physics.drilling_model import DrillBit, DrillingModel, DrillingState, Hole
from telecoop_envs.physics.joint_friction import JointFriction, JointFrictionParams
from telecoop_envs.physics.materials import CARTON, PLA, WOOD, DrillingMaterial, WorkpieceGeometry, material
from telecoop_envs.physics.workpiece import FIXTURES, WorkpiecePlacement, add_workpiece

__all__ = [
    "CARTON",
    "FIXTURES",
    "PLA",
    "WOOD",
    "DrillBit",
    "DrillingMaterial",
    "DrillingModel",
    "DrillingState",
    "Hole",
    "JointFriction",
    "JointFrictionParams",
    "WorkpieceGeometry",
    "WorkpiecePlacement",
    "add_workpiece",
    "material",
]
