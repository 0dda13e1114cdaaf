"""The one robot description both the simulator and the controller model load.

The Panda comes from the URDF shipped by the PyPI package ``example-robot-data`` (its
version 6 has no Python module; the data lives under ``cmeel.prefix`` in site-packages and
is found through ``importlib.metadata``). :func:`panda_urdf` prepares the URDF text once:
visual ``.dae`` meshes (MuJoCo cannot read them) are dropped, a ``<mujoco>`` compiler block
points MuJoCo at the collision STL meshes, and for a tool other than the Panda hand the
hand subtree is removed. MuJoCo (``MjSpec.from_string``) and pinocchio
(``buildModelFromXML``) then read the *same* text, so their models agree exactly.

Tools other than the hand are MJCF assets (``assets/tools/<name>.xml``); their inertia is
read from the compiled MJCF and appended to pinocchio's last joint, so both models carry
the same tool.
"""

from __future__ import annotations

import functools
import importlib.metadata
import pathlib
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

import assets

_PANDA_SUBDIR = "cmeel.prefix/share/example-robot-data/robots/panda_description"
_HAND_LINKS = ("panda_hand", "panda_hand_tcp", "panda_leftfinger", "panda_rightfinger")
ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FLANGE_LINK = "panda_link8"  # the Panda's flange frame, 0.107 m past joint 7
HAND_TCP_LINK = "panda_hand_tcp"
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")


@dataclass(frozen=True)
class ToolSpec:
    """A tool on the flange.

    Attributes:
        name: registry name ("hand", "dremel", "pad").
        mjcf: MJCF asset file of a rigid tool (body ``body`` with site ``tcp``); None for
            the Panda hand, which is part of the URDF.
        command: what the tool command drives: "gripper" (finger opening), "spindle"
            (motor on/off) or "none".
    """

    name: str
    mjcf: pathlib.Path | None
    command: str


TOOLS: dict[str, ToolSpec] = {
    "hand": ToolSpec("hand", None, "gripper"),
    "dremel": ToolSpec("dremel", assets.path("tools/dremel.xml"), "spindle"),
    "pad": ToolSpec("pad", assets.path("tools/pad.xml"), "none"),
}


def tool_spec(name: str) -> ToolSpec:
    """Look up a tool by name, with a clear error for an unknown one."""
    if name not in TOOLS:
        raise ValueError(f"unknown tool {name!r}; choose one of {sorted(TOOLS)}")
    return TOOLS[name]


@functools.cache
def panda_description_dir() -> pathlib.Path:
    """Folder of the Panda description inside the installed example-robot-data."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError as exc:
        raise RuntimeError("the Panda model needs the PyPI package 'example-robot-data' (pip install example-robot-data)") from exc
    path = pathlib.Path(str(dist.locate_file(_PANDA_SUBDIR)))
    if not (path / "urdf" / "panda.urdf").is_file():
        raise RuntimeError(f"example-robot-data is installed but has no Panda URDF under {path}")
    return path


@functools.cache
def panda_urdf(with_hand: bool) -> str:
    """The prepared Panda URDF text read by both MuJoCo and pinocchio."""
    root = panda_description_dir()
    robot = ET.fromstring((root / "urdf" / "panda.urdf").read_text())
    for link in robot.findall("link"):
        for visual in link.findall("visual"):
            link.remove(visual)
    if not with_hand:
        for element in list(robot):
            is_hand_link = element.tag == "link" and element.get("name") in _HAND_LINKS
            child = element.find("child")
            is_hand_joint = element.tag == "joint" and child is not None and child.get("link") in _HAND_LINKS
            if is_hand_link or is_hand_joint:
                robot.remove(element)
    extension = ET.SubElement(robot, "mujoco")
    # fusestatic off keeps the flange and TCP links as bodies; balanceinertia off keeps the
    # URDF inertias exactly as pinocchio reads them.
    ET.SubElement(
        extension,
        "compiler",
        meshdir=str(root / "meshes" / "collision"),
        strippath="true",
        fusestatic="false",
        balanceinertia="false",
        discardvisual="false",
    )
    return ET.tostring(robot, encoding="unicode")


@functools.cache
def disabled_collision_pairs() -> tuple[tuple[str, str], ...]:
    """Self-collision pairs the Panda SRDF disables (adjacent links and never-colliding)."""
    srdf = ET.parse(panda_description_dir() / "srdf" / "panda.srdf").getroot()
    return tuple((e.attrib["link1"], e.attrib["link2"]) for e in srdf.findall("disable_collisions"))


@dataclass(frozen=True)
class RigidToolInertia:
    """Mass properties and TCP of a rigid MJCF tool, in the flange frame (SI units)."""

    mass: float  # kg
    com: np.ndarray  # (3,) m
    inertia: np.ndarray  # (3, 3) kg m^2 about the CoM, flange axes
    tcp_position: np.ndarray  # (3,) m
    tcp_rotation: np.ndarray  # (3, 3)


@functools.cache
def rigid_tool_inertia(name: str) -> RigidToolInertia:
    """Compile a rigid tool's MJCF alone and read its mass properties and TCP."""
    tool = tool_spec(name)
    if tool.mjcf is None:
        raise ValueError(f"tool {name!r} is part of the URDF, not a rigid MJCF tool")
    model = mujoco.MjSpec.from_file(str(tool.mjcf)).compile()
    body = model.body("body")
    principal_axes = np.empty(9)
    mujoco.mju_quat2Mat(principal_axes, body.iquat)
    R_inertia = principal_axes.reshape(3, 3)
    site = model.site("tcp")
    tcp_axes = np.empty(9)
    mujoco.mju_quat2Mat(tcp_axes, site.quat)
    return RigidToolInertia(
        mass=float(body.mass[0]),
        com=body.ipos.copy(),
        inertia=R_inertia @ np.diag(body.inertia) @ R_inertia.T,
        tcp_position=site.pos.copy(),
        tcp_rotation=tcp_axes.reshape(3, 3),
    )
