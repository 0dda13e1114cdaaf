"""The drilling workpiece as a scene prop, and its visible hole markers.

The workpiece is a box on the table (solid block, or a hollow box of thin walls for
carton) with its frame at the box centre and the drilled face on top (+z). It is either a
free body (held by the second arm's pad) or clamped: welded to the world, as in the
paper's Exp. 1. Its mass and inertia follow from the material density.

Sites ``workpiece/target<i>`` mark the hole pattern on the top face; sites
``workpiece/hole<i>`` show the drilled holes (dark cylinders, hidden until drilled),
updated by :class:`HoleMarkers`.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from telecoop_envs.physics.drilling_model import H_AXIS, H_DEPTH, H_ENTRY, N_HOLE_COLUMNS
from telecoop_envs.physics.materials import DrillingMaterial

FIXTURES = ("pad", "clamp")
WORKPIECE_BODY = "workpiece/body"
_COLOURS = {"wood": (0.78, 0.6, 0.4, 1.0), "pla": (0.2, 0.45, 0.8, 1.0), "carton": (0.68, 0.52, 0.36, 1.0)}
_HOLE_RGBA = (0.08, 0.05, 0.03, 1.0)
_TARGET_RGBA = (0.1, 0.8, 0.2, 0.6)
_MARKER_LIFT = 2.0e-4  # m: target discs sit just above the face so they render
MAX_SLOPE = 0.35  # rad (20 deg)
WEDGE_HEIGHT = 0.03  # m: the wedge support's height under the workpiece's centre
_WEDGE_RGBA = (0.45, 0.45, 0.5, 1.0)


@dataclass(frozen=True)
class WorkpiecePlacement:
    """Where and how the workpiece stands on the table.

    Attributes:
        centre_xy: world (x, y) of the box centre, m; it rests on the table top.
        fixture: "pad" (free body, secured by the second arm) or "clamp" (welded).
        pattern: hole locations on the top face, workpiece frame (x, y), m.
        max_holes: number of hole markers (and of holes the drilling model tracks).
        slope: tilt of the workpiece about the world y axis, rad: it lies on a wedge
            support fixed to the table (a slanted surface to drill); 0: flat on the table.
    """

    centre_xy: tuple[float, float]
    fixture: str
    pattern: tuple[tuple[float, float], ...]
    max_holes: int
    slope: float = 0.0

    def __post_init__(self) -> None:
        if self.fixture not in FIXTURES:
            raise ValueError(f"unknown fixture {self.fixture!r}; choose one of {FIXTURES}")
        if not self.pattern:
            raise ValueError("the hole pattern needs at least one point")
        if not (np.isfinite(self.slope) and abs(self.slope) <= MAX_SLOPE):
            raise ValueError(f"slope must be within +-{MAX_SLOPE} rad (the pad must still secure the piece), got {self.slope}")


def add_workpiece(spec: mujoco.MjSpec, material: DrillingMaterial, placement: WorkpiecePlacement, table_height: float) -> None:
    """Add the workpiece body, its geoms and marker sites to ``spec``."""
    geometry = material.geometry
    hx, hy, hz = (0.5 * s for s in geometry.size)
    for x, y in placement.pattern:
        if abs(x) > hx or abs(y) > hy:
            raise ValueError(f"pattern point ({x}, {y}) m lies outside the {geometry.size[:2]} m top face")
    x, y = placement.centre_xy
    if placement.slope == 0.0:
        body = spec.worldbody.add_body(name=WORKPIECE_BODY, pos=[x, y, table_height + hz])
    else:
        body = _on_wedge(spec, placement, (hx, hy, hz), table_height)
    if placement.fixture == "pad":
        body.add_freejoint(name="workpiece/free")
    rgba = list(_COLOURS.get(material.name, (0.6, 0.6, 0.6, 1.0)))
    common = {"type": mujoco.mjtGeom.mjGEOM_BOX, "density": geometry.density, "rgba": rgba}
    common["friction"] = [geometry.friction, 0.005, 0.0001]
    if geometry.wall_thickness is None:
        body.add_geom(name="workpiece/solid", size=[hx, hy, hz], **common)
    else:
        t = 0.5 * geometry.wall_thickness
        walls = {
            "top": ([0, 0, hz - t], [hx, hy, t]),
            "bottom": ([0, 0, -hz + t], [hx, hy, t]),
            "front": ([hx - t, 0, 0], [t, hy, hz - 2 * t]),
            "back": ([-hx + t, 0, 0], [t, hy, hz - 2 * t]),
            "side_left": ([0, hy - t, 0], [hx - 2 * t, t, hz - 2 * t]),
            "side_right": ([0, -hy + t, 0], [hx - 2 * t, t, hz - 2 * t]),
        }
        for name, (pos, size) in walls.items():
            body.add_geom(name=f"workpiece/{name}", pos=pos, size=size, **common)
    for i, (px, py) in enumerate(placement.pattern):
        body.add_site(
            name=f"workpiece/target{i}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=[px, py, hz + _MARKER_LIFT],
            size=[0.004, _MARKER_LIFT, 0.0],
            rgba=list(_TARGET_RGBA),
        )
    for i in range(placement.max_holes):
        body.add_site(
            name=f"workpiece/hole{i}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            pos=[0.0, 0.0, hz],
            size=[0.001, 0.001, 0.0],
            rgba=[0.0, 0.0, 0.0, 0.0],
        )


def _on_wedge(spec: mujoco.MjSpec, placement: WorkpiecePlacement, half: tuple[float, float, float], table_height: float) -> mujoco.MjsBody:
    """A wedge support fixed to the table, its top face tilted by ``slope`` about the world
    y axis and ``WEDGE_HEIGHT`` above the table under the centre; the workpiece body lying
    on it."""
    hx, hy, hz = half
    x, y = placement.centre_xy
    c, s = np.cos(placement.slope), np.sin(placement.slope)
    R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    quat = [np.cos(0.5 * placement.slope), 0.0, np.sin(0.5 * placement.slope), 0.0]
    bottom = np.array([x, y, table_height + WEDGE_HEIGHT])  # centre of the workpiece's bottom face
    depth = WEDGE_HEIGHT + hx * abs(s) + 0.01  # reaches below the table top everywhere under the piece
    spec.worldbody.add_geom(
        name="workpiece/wedge", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx + 0.01, hy + 0.01, 0.5 * depth],
        pos=list(bottom - R[:, 2] * 0.5 * depth), quat=quat, rgba=list(_WEDGE_RGBA), friction=[0.6, 0.005, 0.0001],
    )  # fmt: skip
    return spec.worldbody.add_body(name=WORKPIECE_BODY, pos=list(bottom + R[:, 2] * hz), quat=quat)


class HoleMarkers:
    """The drilled holes shown in the scene: sites ``workpiece/hole<i>`` of the model, one
    per row of the drilling model's hole table.

    A hole of depth d shows as a dark cylinder of the bit's radius (m) from just above the
    face (over the target disc, so the opening shows) to max(d, 0.5 mm) below it along the
    hole's axis, so a fresh hole is already visible; markers without a hole are hidden.
    The markers are visual sites (no collision). :meth:`show` writes only the markers whose
    hole changed since it last wrote them (a marker is several writes into the model).
    """

    def __init__(self, model: mujoco.MjModel, max_holes: int, bit_radius: float) -> None:
        self.model = model
        self.sites = np.array([model.site(f"workpiece/hole{i}").id for i in range(max_holes)], dtype=np.int64)
        self.bit_radius = float(bit_radius)
        self._shown = np.full((max_holes, N_HOLE_COLUMNS), np.nan)  # the rows last written; NaN: hidden
        self._hidden = np.zeros(max_holes, dtype=bool)  # not known hidden until written so

    def show(self, rows: np.ndarray) -> None:
        """Show the holes ``rows`` (the hole table's drilled rows, columns ``H_*``,
        workpiece frame) and hide the other markers."""
        if rows.shape[0] > self.sites.shape[0]:
            raise ValueError(f"{rows.shape[0]} holes, but the scene has {self.sites.shape[0]} markers")
        model = self.model
        for i, site in enumerate(self.sites):
            if i >= rows.shape[0]:
                if not self._hidden[i]:
                    model.site_rgba[site] = 0.0
                    self._shown[i] = np.nan
                    self._hidden[i] = True
                continue
            row = rows[i]
            if np.array_equal(row, self._shown[i]):
                continue
            entry, axis = row[H_ENTRY : H_ENTRY + 3], row[H_AXIS : H_AXIS + 3]
            half_length = 0.5 * (max(float(row[H_DEPTH]), 5.0e-4) + 2.0 * _MARKER_LIFT)
            model.site_pos[site] = entry + axis * (half_length - 2.0 * _MARKER_LIFT)
            model.site_size[site] = (self.bit_radius, half_length, 0.0)
            if not np.array_equal(axis, self._shown[i, H_AXIS : H_AXIS + 3]):  # a growing hole keeps its axis
                mujoco.mju_mat2Quat(model.site_quat[site], _frame_with_z(axis).ravel())
                model.site_rgba[site] = _HOLE_RGBA
            self._shown[i] = row
            self._hidden[i] = False


def _frame_with_z(z_axis: np.ndarray) -> np.ndarray:
    """A rotation matrix whose third column is ``z_axis`` (the cross products written out:
    ``np.cross`` costs about 10 us a call)."""
    z = z_axis / np.linalg.norm(z_axis)
    helper = (1.0, 0.0, 0.0) if abs(z[0]) < 0.9 else (0.0, 1.0, 0.0)
    x = np.array([helper[1] * z[2] - helper[2] * z[1], helper[2] * z[0] - helper[0] * z[2], helper[0] * z[1] - helper[1] * z[0]])
    x /= np.linalg.norm(x)
    y = np.array([z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]])
    return np.column_stack([x, y, z])
