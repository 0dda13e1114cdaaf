"""Images of an env: offscreen RGB and depth, MuJoCo's passive viewer, and overlays.

:class:`SceneRenderer` owns the GL resources of one env. ``rgb_array`` and ``depth_array``
render offscreen with ``mujoco.Renderer`` (depth in metres from the camera); ``human``
opens MuJoCo's passive viewer on the first frame (it needs a display). The camera is one
of the scene's named cameras (:func:`camera_names`): ``overview``, ``left/tool`` and
``right/tool`` (on each tool, looking at its tip), ``left/follow`` and ``right/follow``
(in front of each arm and to its outer side, keeping its tool in the middle of the
image: a person's session shows the driven arm's) everywhere, plus the task's own
(``workpiece`` in the drilling envs, ``object`` in the carrying envs); each task names
the one that frames its work.

The people next to the robots are drawn in every rendered frame (not in the physics):
each co-worker's hand (a skin-coloured sphere) with an arrow for the force it applies
(orange, 1 cm per N), and the items a person has loaded into a box, which appear as
each lands (their physics is the added mass of the box's load body).

Overlays (optional) are drawn into the frame, not into the physics: per arm, the
reference pose of the path (a small sphere), the via-point goal (a translucent sphere),
and arrows from the tool centre point for the wrench the environment applies to the tool
(the F/T reading, red) and the force the controller commands (blue), 1 cm per N.
"""

from __future__ import annotations

import atexit
import threading
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

RENDER_MODES = ("rgb_array", "depth_array", "human")
FORCE_ARROW_SCALE = 0.01  # m of arrow per N
_ARROW_WIDTH = 0.006  # m
_MEASURED_RGBA = np.array([0.85, 0.1, 0.1, 1.0], dtype=np.float32)
_COMMANDED_RGBA = np.array([0.1, 0.3, 0.9, 1.0], dtype=np.float32)
_REFERENCE_RGBA = np.array([0.1, 0.7, 0.2, 1.0], dtype=np.float32)
_GOAL_RGBA = np.array([0.1, 0.7, 0.2, 0.35], dtype=np.float32)
_HAND_RGBA = np.array([0.87, 0.67, 0.53, 1.0], dtype=np.float32)
_HAND_FORCE_RGBA = np.array([0.95, 0.55, 0.1, 1.0], dtype=np.float32)
_ITEM_RGBA = np.array([0.85, 0.85, 0.9, 1.0], dtype=np.float32)  # light grey: apart from the brown box
HAND_RADIUS = 0.045  # m: about a palm's half-width (an adult hand is ~8-9 cm across)


@dataclass(frozen=True)
class ArmOverlay:
    """What is drawn for one arm, world frame, SI units."""

    tcp: np.ndarray  # (3,) m
    reference: np.ndarray  # (3,) m, the path's reference position
    goal: np.ndarray  # (3,) m, the via-point the path goes to
    measured_force: np.ndarray  # (3,) N, on the tool from the environment
    commanded_force: np.ndarray  # (3,) N, by the controller


@dataclass(frozen=True)
class CoworkerVisual:
    """What a rendered frame shows of one person next to the robots (world frame).

    Attributes:
        hand: where the person's hand is, m (None: not in the scene's work now).
        force: the force the hand applies there, N (an arrow from the hand).
        items: the items the person has put in place: centre (m), rotation (3x3), edge (m).
    """

    hand: np.ndarray | None = None
    force: np.ndarray | None = None
    items: tuple[tuple[np.ndarray, np.ndarray, float], ...] = ()


def camera_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """The named cameras of a compiled scene."""
    return tuple(model.camera(i).name for i in range(model.ncam))


def look_at_xyaxes(position: Sequence[float], target: Sequence[float], up: Sequence[float] = (0.0, 0.0, 1.0)) -> list[float]:
    """MuJoCo ``xyaxes`` of a camera at ``position`` looking at ``target`` with ``up``
    upward in the image (all in the camera's parent frame)."""
    forward = np.asarray(target, dtype=float) - np.asarray(position, dtype=float)
    forward /= np.linalg.norm(forward)
    x = np.cross(forward, np.asarray(up, dtype=float))
    x /= np.linalg.norm(x)
    y = np.cross(x, forward)
    return [*x, *y]


def _add_geom(scene: mujoco.MjvScene) -> mujoco.MjvGeom | None:
    if scene.ngeom >= scene.maxgeom:
        return None
    geom = scene.geoms[scene.ngeom]
    scene.ngeom += 1
    return geom


def _draw_arrow(scene: mujoco.MjvScene, start: np.ndarray, force: np.ndarray, rgba: np.ndarray) -> None:
    if np.linalg.norm(force) * FORCE_ARROW_SCALE < 1e-3:
        return
    geom = _add_geom(scene)
    if geom is not None:
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, _ARROW_WIDTH, start, start + FORCE_ARROW_SCALE * force)


def draw_coworkers(scene: mujoco.MjvScene, coworkers: Sequence[CoworkerVisual]) -> None:
    """Append the people of ``coworkers`` to ``scene``: hands, their forces, loaded items."""
    for person in coworkers:
        if person.hand is not None:
            geom = _add_geom(scene)
            if geom is not None:
                mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, HAND_RADIUS), person.hand, np.eye(3).ravel(), _HAND_RGBA)
            if person.force is not None:
                _draw_arrow(scene, person.hand, person.force, _HAND_FORCE_RGBA)
        for centre, rotation, edge in person.items:
            geom = _add_geom(scene)
            if geom is not None:
                mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_BOX, np.full(3, edge / 2.0), centre, rotation.ravel(), _ITEM_RGBA)


def draw_overlays(scene: mujoco.MjvScene, arms: Sequence[ArmOverlay]) -> None:
    """Append the overlays of ``arms`` to ``scene`` (after ``mjv_updateScene``)."""
    identity = np.eye(3).ravel()
    for arm in arms:
        for position, radius, rgba in ((arm.reference, 0.008, _REFERENCE_RGBA), (arm.goal, 0.014, _GOAL_RGBA)):
            geom = _add_geom(scene)
            if geom is not None:
                mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.full(3, radius), position, identity, rgba)
        for force, rgba in ((arm.measured_force, _MEASURED_RGBA), (arm.commanded_force, _COMMANDED_RGBA)):
            _draw_arrow(scene, arm.tcp, force, rgba)


def _close_viewer(viewer: Any, threads: list[threading.Thread]) -> None:
    """Close MuJoCo's passive viewer and wait (up to 5 s) for its render thread to end."""
    viewer.close()
    for thread in threads:
        thread.join(timeout=5.0)


class SceneRenderer:
    """The renderer of one env: ``render()`` gives an image (or shows the viewer)."""

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        *,
        mode: str,
        camera: str,
        width: int,
        height: int,
        overlays: Callable[[], Sequence[ArmOverlay]] | None = None,
        coworkers: Callable[[], Sequence[CoworkerVisual]] | None = None,
        key_callback: Callable[[int], None] | None = None,
        text: Callable[[], tuple[str, str] | None] | None = None,
    ) -> None:
        if mode not in RENDER_MODES:
            raise ValueError(f"unknown render_mode {mode!r}; choose one of {RENDER_MODES}")
        if camera not in camera_names(model):
            raise ValueError(f"unknown camera {camera!r}; this scene has {camera_names(model)}")
        if not (isinstance(width, int) and isinstance(height, int) and width > 0 and height > 0):
            raise ValueError(f"render_width and render_height must be positive integers, got {width} x {height}")
        self.model, self.data = model, data
        self.mode, self.camera = mode, camera
        self._size = (height, width)
        self._overlays = overlays
        self._coworkers = coworkers
        self._key_callback = key_callback  # the viewer's key presses (GLFW codes), human mode
        self._text = text  # the viewer's top-left text, its two columns, human mode (None: none)
        self._renderer: mujoco.Renderer | None = None
        self._viewer: Any = None  # mujoco.viewer.Handle in render_mode="human"
        self._shown_text: tuple[str, str] | None = None

    def render(self) -> np.ndarray | None:
        """An (height, width, 3) uint8 image, an (height, width) float32 depth map (m), or
        None after showing the frame in the viewer."""
        if self.mode == "human":
            self._show_in_viewer()
            return None
        if self._renderer is None:
            height, width = self._size
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
            if self.mode == "depth_array":
                self._renderer.enable_depth_rendering()
            # an env that is never closed still frees its GL context at interpreter exit,
            # while the GL library is loaded (later, its teardown prints a traceback)
            self._renderer_finalizer = weakref.finalize(self, self._renderer.close)
        self._renderer.update_scene(self.data, camera=self.camera)
        self._draw_extras(self._renderer.scene)
        return self._renderer.render()

    def _draw_extras(self, scene: mujoco.MjvScene) -> None:
        if self._coworkers is not None:
            draw_coworkers(scene, self._coworkers())
        if self._overlays is not None:
            draw_overlays(scene, self._overlays())

    def _show_in_viewer(self) -> None:
        if self._viewer is None:
            from mujoco import viewer as passive_viewer  # (import mujoco.viewer would shadow mujoco here)

            before = set(threading.enumerate())
            try:
                viewer = passive_viewer.launch_passive(
                    self.model, self.data, show_left_ui=False, show_right_ui=False, key_callback=self._key_callback
                )
            except Exception as exc:  # no display, no GL: say so instead of failing inside GLFW
                raise RuntimeError(f'render_mode="human" could not open MuJoCo\'s viewer (is there a display?): {exc}') from exc
            viewer.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            viewer.cam.fixedcamid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, self.camera)
            # the viewer renders on a daemon thread, which the interpreter would kill mid-frame
            # at exit (an X error or a crash): closing asks it to stop and waits for it
            threads = [t for t in threading.enumerate() if t not in before]
            self._viewer = viewer
            self._viewer_finalizer = weakref.finalize(self, _close_viewer, viewer, threads)
            # An env still open at exit: close the viewer before GLFW's own exit handler
            # terminates the library under it (a crash). Exit handlers run last-registered
            # first, and GLFW registered its handler when the viewer imported it.
            atexit.register(self._viewer_finalizer)
        if self._overlays is not None or self._coworkers is not None:
            with self._viewer.lock():
                self._viewer.user_scn.ngeom = 0
                self._draw_extras(self._viewer.user_scn)
        text = None if self._text is None else self._text()
        if text != self._shown_text:
            if text is not None:
                self._viewer.set_texts((mujoco.mjtFontScale.mjFONTSCALE_100, mujoco.mjtGridPos.mjGRID_TOPLEFT, *text))
            else:
                self._viewer.clear_texts()
            self._shown_text = text
        self._viewer.sync()

    @property
    def viewer_closed(self) -> bool:
        """Whether MuJoCo's viewer was opened (``human`` mode) and its window has since been
        closed by the person."""
        return self._viewer is not None and not self._viewer.is_running()

    def close(self) -> None:
        """Free the GL context or close the viewer (safe to call twice)."""
        if self._renderer is not None:
            self._renderer_finalizer()  # closes the renderer, once
            self._renderer = None
        if self._viewer is not None:
            self._viewer_finalizer()  # closes the viewer and waits for its thread, once
            atexit.unregister(self._viewer_finalizer)
            self._viewer = None
