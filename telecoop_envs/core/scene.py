"""Scene composition with ``mujoco.MjSpec``: floor, table, two Pandas side by side, tools.

Both arms load the prepared example-robot-data URDF (:mod:`controllers.robot_description`)
and are attached twice with the prefixes ``left/`` and ``right/``. They stand on the back
edge of the table, bases not rotated, facing +x (the paper's Fig. 1b); ``left`` is at +y.
Physics runs at 1 ms with the implicit-fast integrator and elliptic friction cones. Each arm gets torque actuators
with the Panda's torque limits as ``ctrlrange``, a TCP site, a force/torque sensor at the
flange, and a tool (Panda hand by default; Dremel or pad). Self-collisions the Panda SRDF
disables are excluded, or every step would carry spurious adjacent-link contacts.

Tasks add their props through ``SceneConfig.props``: callables that edit the spec before
it is compiled.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import mujoco
import numpy as np

import assets
from controllers.params import PANDA_TORQUE_LIMITS
from controllers.robot_description import (
    ARM_JOINTS,
    FINGER_JOINTS,
    FLANGE_LINK,
    HAND_TCP_LINK,
    disabled_collision_pairs,
    panda_urdf,
    rigid_tool_inertia,
    tool_spec,
)
from telecoop_envs.core.rendering import look_at_xyaxes
from telecoop_envs.core.visual_meshes import add_panda_visuals

ARM_NAMES = ("left", "right")
TIMESTEP = 0.001  # s: the 1 kHz control and physics rate of the real Panda
TABLE_TOP_HEIGHT = 0.75  # m, top surface of assets/table.xml
BASE_POSITIONS = {"left": (0.0, 0.4, TABLE_TOP_HEIGHT), "right": (0.0, -0.4, TABLE_TOP_HEIGHT)}  # m
FOLLOW_CAMERA_POSITIONS = {"left": (1.4, 1.2, 1.5), "right": (1.4, -1.2, 1.5)}  # m, world: each arm's <arm>/follow camera

# Franka Hand (data sheet): 0-40 mm travel per finger, 70 N continuous grasp force.
FINGER_TRAVEL = 0.04  # m per finger
HAND_TCP_OFFSET = 0.1034  # m: the hand TCP along the hand's z (franka_description)
GRIPPER_FORCE_LIMIT = 70.0  # N
GRIPPER_STIFFNESS = 2000.0  # N/m: position servo, critically damped (dampratio 1)

FRICTION_IMPRATIO = 10.0  # frictional-to-normal constraint impedance ratio (MuJoCo option)

PropBuilder = Callable[[mujoco.MjSpec], None]


def add_tracking_camera(spec: mujoco.MjSpec, name: str, position: Sequence[float], body: str) -> None:
    """A camera fixed at ``position`` (world, m) that keeps ``body`` in the middle of the image."""
    spec.worldbody.add_camera(name=name, pos=list(position), mode=mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODY, targetbody=body, fovy=40.0)


@dataclass(frozen=True)
class SceneConfig:
    """What to build. ``tools`` maps arm name to tool name; ``props`` edit the spec;
    ``visual_meshes`` draws the arms with the Panda's visual meshes
    (:mod:`telecoop_envs.core.visual_meshes`; no effect on the physics)."""

    tools: dict[str, str] = field(default_factory=lambda: {"left": "hand", "right": "hand"})
    props: Sequence[PropBuilder] = ()
    visual_meshes: bool = False

    def __post_init__(self) -> None:
        if set(self.tools) != set(ARM_NAMES):
            raise ValueError(f"tools must name a tool for each arm {ARM_NAMES}, got {sorted(self.tools)}")
        for name in self.tools.values():
            tool_spec(name)


@dataclass(frozen=True)
class ArmHandles:
    """Indices of one arm in the compiled model."""

    name: str
    tool: str
    base_position: np.ndarray  # (3,) m, world frame
    qpos_index: np.ndarray  # (7,)
    dof_index: np.ndarray  # (7,)
    actuator_index: np.ndarray  # (7,) torque motors
    tcp_site: int
    ft_site: int
    force_sensor_adr: int  # 3 values in the F/T site frame, N
    torque_sensor_adr: int  # 3 values in the F/T site frame, N m
    tool_body: int  # root body of the tool subtree (hand or rigid tool)
    gripper_actuator: int  # -1 without a gripper
    velocity_limit: np.ndarray  # (7,) rad/s (Panda data sheet)


@dataclass(frozen=True)
class Scene:
    model: mujoco.MjModel
    arms: tuple[ArmHandles, ...]


PANDA_VELOCITY_LIMITS = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)  # rad/s


def _arm_spec(tool: str, visual_meshes: bool) -> mujoco.MjSpec:
    """One Panda with its tool, TCP site and F/T site, before attachment."""
    spec_tool = tool_spec(tool)
    arm = mujoco.MjSpec.from_string(panda_urdf(with_hand=spec_tool.mjcf is None))
    if visual_meshes:
        add_panda_visuals(arm)
    if spec_tool.mjcf is None:
        arm.body(HAND_TCP_LINK).add_site(name="tcp", size=[0.004])
        arm.body("panda_hand").add_site(name="ft", size=[0.004])
    else:
        tool_model = mujoco.MjSpec.from_file(str(spec_tool.mjcf))
        mount = arm.body(FLANGE_LINK).add_frame()
        tool_body = mount.attach_body(tool_model.body("body"), "tool/", "")
        tool_body.add_site(name="ft", size=[0.004])
    return arm


def _tool_body_name(tool: str) -> str:
    return "panda_hand" if tool_spec(tool).mjcf is None else "tool/body"


def _tcp_site_name(tool: str) -> str:
    return "tcp" if tool_spec(tool).mjcf is None else "tool/tcp"


def _add_arm(spec: mujoco.MjSpec, name: str, tool: str, visual_meshes: bool) -> None:
    prefix = f"{name}/"
    frame = spec.worldbody.add_frame(pos=list(BASE_POSITIONS[name]))
    frame.attach_body(_arm_spec(tool, visual_meshes).body("panda_link0"), prefix, "")
    for joint, limit in zip(ARM_JOINTS, PANDA_TORQUE_LIMITS, strict=True):
        act = spec.add_actuator(name=f"{prefix}{joint}_motor", target=f"{prefix}{joint}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.ctrlrange = [-limit, limit]
    for kind, suffix in ((mujoco.mjtSensor.mjSENS_FORCE, "force"), (mujoco.mjtSensor.mjSENS_TORQUE, "torque")):
        spec.add_sensor(name=f"{prefix}ft_{suffix}", type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{prefix}ft")
    tool_body = _tool_body_name(tool)
    has_hand = tool_spec(tool).mjcf is None
    for link1, link2 in disabled_collision_pairs():
        names = []
        for link in (link1, link2):
            if link == "panda_hand":
                link = tool_body
            elif "finger" in link and not has_hand:
                break
            names.append(prefix + link)
        if len(names) == 2:
            spec.add_exclude(bodyname1=names[0], bodyname2=names[1])
    spec.add_exclude(bodyname1="table/body", bodyname2=f"{prefix}panda_link0")
    # A camera beside the tool, looking at its tip (tool frame: z along the tool).
    tip = (0.0, 0.0, HAND_TCP_OFFSET) if has_hand else tuple(rigid_tool_inertia(tool).tcp_position)
    eye = (0.22, 0.0, 0.3 * tip[2])
    xyaxes = look_at_xyaxes(eye, tip, up=(0.0, 0.0, -1.0))
    spec.body(prefix + tool_body).add_camera(name=f"{prefix}tool", pos=list(eye), xyaxes=xyaxes, fovy=50.0)
    # A camera in front of the arm and to its outer side that keeps the tool in the middle
    # of the image: the driven tool in a person's session, never behind its own arm.
    add_tracking_camera(spec, f"{prefix}follow", FOLLOW_CAMERA_POSITIONS[name], prefix + tool_body)
    if has_hand:
        # The URDF's mimic tag already couples the two fingers (MuJoCo imports it as a
        # joint equality); one position servo drives finger 1.
        grip = spec.add_actuator(name=f"{prefix}gripper", target=f"{prefix}{FINGER_JOINTS[0]}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        grip.set_to_position(kp=GRIPPER_STIFFNESS, dampratio=1.0)
        grip.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        grip.ctrlrange = [0.0, FINGER_TRAVEL]
        grip.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        grip.forcerange = [-GRIPPER_FORCE_LIMIT, GRIPPER_FORCE_LIMIT]


def build_spec(config: SceneConfig) -> mujoco.MjSpec:
    """The uncompiled scene, for tasks that want to edit it further."""
    spec = mujoco.MjSpec()
    spec.modelname = "telecoop_dual_panda"
    spec.option.timestep = TIMESTEP
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # Elliptic friction cones with impratio 10 (MuJoCo's advice against slip): with the
    # default pyramidal cones a pad-secured workpiece crept 0.1 mm/s under 0.3 N of
    # lateral load (soft-contact slip); with these settings, 0.01 mm/s.
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = FRICTION_IMPRATIO
    spec.visual.global_.offwidth = 640
    spec.visual.global_.offheight = 480
    world = spec.worldbody
    world.add_light(pos=[0.4, 0.0, 3.0], dir=[0.0, 0.0, -1.0], diffuse=[0.8, 0.8, 0.8])
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[3.0, 3.0, 0.1], rgba=[0.85, 0.85, 0.85, 1.0])
    world.add_camera(name="overview", pos=[1.9, 0.0, 1.75], xyaxes=[0.0, 1.0, 0.0, -0.45, 0.0, 0.9])
    table = mujoco.MjSpec.from_file(str(assets.path("table.xml")))
    world.add_frame().attach_body(table.body("body"), "table/", "")
    for name in ARM_NAMES:
        _add_arm(spec, name, config.tools[name], config.visual_meshes)
    for prop in config.props:
        prop(spec)
    return spec


def _arm_handles(model: mujoco.MjModel, name: str, tool: str) -> ArmHandles:
    prefix = f"{name}/"
    joints = [model.joint(prefix + j) for j in ARM_JOINTS]
    has_hand = tool_spec(tool).mjcf is None
    return ArmHandles(
        name=name,
        tool=tool,
        base_position=np.array(BASE_POSITIONS[name], dtype=np.float64),
        qpos_index=np.array([int(j.qposadr[0]) for j in joints]),
        dof_index=np.array([int(j.dofadr[0]) for j in joints]),
        actuator_index=np.array([model.actuator(f"{prefix}{j}_motor").id for j in ARM_JOINTS]),
        tcp_site=model.site(prefix + _tcp_site_name(tool)).id,
        ft_site=model.site(f"{prefix}ft").id,
        force_sensor_adr=int(model.sensor(f"{prefix}ft_force").adr[0]),
        torque_sensor_adr=int(model.sensor(f"{prefix}ft_torque").adr[0]),
        tool_body=model.body(prefix + _tool_body_name(tool)).id,
        gripper_actuator=model.actuator(f"{prefix}gripper").id if has_hand else -1,
        velocity_limit=np.array(PANDA_VELOCITY_LIMITS),
    )


def build_scene(config: SceneConfig | None = None) -> Scene:
    """Compile the dual-arm scene and collect each arm's indices."""
    config = SceneConfig() if config is None else config
    model = build_spec(config).compile()
    return Scene(model=model, arms=tuple(_arm_handles(model, name, config.tools[name]) for name in ARM_NAMES))
