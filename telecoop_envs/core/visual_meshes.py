"""The Panda's visual meshes, converted once from example-robot-data's COLLADA files.

example-robot-data ships the Panda's visual meshes as ``.dae`` (COLLADA), which MuJoCo
cannot read. On first use, :func:`panda_visual_parts` converts each link's file with
``trimesh`` (COLLADA through ``pycollada``, both in the ``render`` extra): the file's
meshes are placed by their scene graph, merged per colour (Franka's white, the dark grey
joints, the light-grey caps), and written as binary STL files into a cache folder,
``$TELECOOP_MESH_CACHE`` or ``~/.cache/telecoop/meshes``, under the example-robot-data
version. The colours come from the files' materials, so nothing is painted by hand.

:func:`add_panda_visuals` adds those parts to a Panda's spec as geoms that never collide
(``contype = conaffinity = 0``, geom group 2) and carry no mass (the links' inertias are
the URDF's explicit ones), and moves the collision meshes to group 3, which MuJoCo's
renderer hides by default. The physics is the same with and without them.

Without trimesh and pycollada the arms are drawn with their collision meshes, tinted in
Franka's white, and a warning says how to get the visual meshes.
"""

from __future__ import annotations

import functools
import importlib.metadata
import json
import os
import pathlib
import tempfile
import warnings
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.robot_description import panda_description_dir

MESH_CACHE_ENVIRONMENT_VARIABLE = "TELECOOP_MESH_CACHE"
DEFAULT_MESH_CACHE = pathlib.Path.home() / ".cache" / "telecoop" / "meshes"
VISUAL_GROUP = 2  # geom group of the visual meshes (shown by default)
COLLISION_GROUP = 3  # geom group the collision meshes move to (hidden by default)
FRANKA_WHITE = (0.95, 0.95, 0.95, 1.0)  # tint of the collision meshes without visual meshes


@dataclass(frozen=True)
class VisualPart:
    """One single-colour visual mesh of a link, in the link frame.

    Attributes:
        link: URDF link name.
        mesh_file: binary STL in the cache, m.
        rgba: colour, 0-1.
        position: (3,) mesh origin in the link frame, m.
        quaternion: (4,) mesh orientation in the link frame, (w, x, y, z).
    """

    link: str
    mesh_file: pathlib.Path
    rgba: tuple[float, float, float, float]
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]


def mesh_cache_directory() -> pathlib.Path:
    """Where converted meshes live, per example-robot-data version."""
    root = pathlib.Path(os.environ.get(MESH_CACHE_ENVIRONMENT_VARIABLE, DEFAULT_MESH_CACHE))
    return root / f"example-robot-data-{importlib.metadata.version('example-robot-data')}" / "panda"


def _urdf_visuals() -> list[tuple[str, str, np.ndarray, np.ndarray]]:
    """(link, dae file name, origin xyz, origin quaternion) of each URDF visual."""
    robot = ET.fromstring((panda_description_dir() / "urdf" / "panda.urdf").read_text())
    visuals = []
    for link in robot.findall("link"):
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            origin = visual.find("origin")
            xyz = np.fromstring(origin.get("xyz", "0 0 0"), sep=" ") if origin is not None else np.zeros(3)
            rpy = np.fromstring(origin.get("rpy", "0 0 0"), sep=" ") if origin is not None else np.zeros(3)
            quaternion = np.empty(4)
            mujoco.mju_euler2Quat(quaternion, rpy, "XYZ")  # URDF rpy: fixed-axis roll, pitch, yaw
            visuals.append((str(link.get("name")), pathlib.Path(str(mesh.get("filename"))).name, xyz, quaternion))
    return visuals


def _convert(dae: pathlib.Path, out_dir: pathlib.Path) -> list[tuple[str, tuple[float, ...]]]:
    """Split ``dae`` into one STL per colour in ``out_dir``; (file name, rgba) of each."""
    import trimesh

    scene = trimesh.load_scene(str(dae))
    by_colour: dict[tuple[int, ...], list[trimesh.Trimesh]] = {}
    for mesh in scene.dump():
        if not isinstance(mesh, trimesh.Trimesh):  # points or paths: nothing to draw
            continue
        material = getattr(mesh.visual, "material", None)
        colour = tuple(int(c) for c in (material.main_color if material is not None else (255, 255, 255, 255)))
        by_colour.setdefault(colour, []).append(mesh)
    parts = []
    for i, (colour, meshes) in enumerate(sorted(by_colour.items())):
        name = f"{dae.stem}_{i}.stl"
        trimesh.util.concatenate(meshes).export(str(out_dir / name), file_type="stl")
        parts.append((name, tuple(c / 255.0 for c in colour)))
    return parts


@functools.cache
def panda_visual_parts() -> tuple[VisualPart, ...] | None:
    """The Panda's visual meshes per link (converted and cached on first use), or None
    when trimesh or pycollada is missing."""
    try:
        import collada  # noqa: F401  (trimesh reads COLLADA through pycollada)
        import trimesh  # noqa: F401
    except ImportError:
        warnings.warn(
            "the Panda's visual meshes need trimesh and pycollada (pip install 'telecoop[render]'); drawing the collision meshes instead",
            stacklevel=2,
        )
        return None
    cache = mesh_cache_directory()
    manifest_path = cache / "manifest.json"
    visuals = _urdf_visuals()
    if not manifest_path.is_file():
        cache.parent.mkdir(parents=True, exist_ok=True)
        # Convert into a fresh folder and rename it into place: processes that start
        # together (vectorised envs) never see a half-written cache.
        staging = pathlib.Path(tempfile.mkdtemp(dir=cache.parent))
        source = panda_description_dir() / "meshes" / "visual"
        files = {dae: _convert(source / dae, staging) for dae in sorted({v[1] for v in visuals})}
        (staging / "manifest.json").write_text(json.dumps(files, indent=1))
        try:
            staging.rename(cache)
        except OSError:  # another process got there first
            for path in staging.iterdir():
                path.unlink()
            staging.rmdir()
    files = json.loads(manifest_path.read_text())
    return tuple(
        VisualPart(link, cache / name, tuple(rgba), tuple(xyz), tuple(quaternion))
        for link, dae, xyz, quaternion in visuals
        for name, rgba in files[dae]
    )


def add_panda_visuals(arm: mujoco.MjSpec) -> None:
    """Give a Panda's spec (from the prepared URDF, before attachment) its visual meshes
    on the links it has, and hide its collision meshes; or tint the collision meshes
    where the visual meshes cannot be made."""
    parts = panda_visual_parts()
    link_names = {body.name for body in arm.bodies}
    if parts is None:
        for geom in arm.geoms:
            geom.rgba = FRANKA_WHITE
        return
    for geom in arm.geoms:
        if geom.type == mujoco.mjtGeom.mjGEOM_MESH:
            geom.group = COLLISION_GROUP
    for i, part in enumerate(p for p in parts if p.link in link_names):
        mesh_name = f"visual_{part.link}_{i}"
        arm.add_mesh(name=mesh_name, file=str(part.mesh_file))
        arm.body(part.link).add_geom(
            name=mesh_name,
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=mesh_name,
            pos=list(part.position),
            quat=list(part.quaternion),
            rgba=list(part.rgba),
            contype=0,
            conaffinity=0,
            group=VISUAL_GROUP,
            mass=0.0,
            density=0.0,
        )
