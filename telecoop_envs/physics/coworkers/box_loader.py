"""A person loading a box that the robots hold out to them.

Once the task reports the box presented (:meth:`BoxLoader.start`), the person puts
``n_items`` items of ``total_mass / n_items`` each into it, one after another, after a
reaction time and at intervals drawn from ``np_random``. Each item:

- is let go ``drop_height`` above the box floor (0-2 cm: placed by hand into a box the
  person sees is held, and let go just above the floor; a uniform draw) at a random spot
  of the floor, and lands with the speed ``sqrt(2 g h)``: its momentum is delivered to
  the box as a downward force over ``impact_time`` (0.1 s: a bag of parts settling on a
  board floor that flexes, an estimate), at the landing spot;
- from then on rests in the box: a geom-less body fixed in the box (its *load* body)
  takes the mass, centre of mass and inertia of the items placed so far (each a cube of
  ``item_size``, parallel-axis theorem), so the box and its load move as one;
- comes with a bump of the person's hand on the box, a horizontal force of random
  direction and magnitude in ``bump_force`` (0.5-2 N) for ``bump_time``.

Why mass added to the box body rather than item bodies dropped in: an item that has
come to rest in the box moves with it, so adding its mass is exact from then on, and the
landing is kept as its impulse; free item bodies would add contacts with no effect on
what is measured (the arms' tracking and grip) and cost every tick. MuJoCo reads the
bodies' mass properties afresh every step; the subtree masses it derives at compile time
are updated with them. The load sits in its own body because moving the box body's
own centre of mass and inertia frame at run time made its contacts vanish (the box fell
through the pads), evidently because MuJoCo keeps a body's collision bounding volumes,
computed at compile time, in that frame.
The constraint solver's per-body scaling (``body_invweight0``, set at compile time) is
not updated; it only scales contact softness.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from telecoop_envs.physics.rigid_body import add_force_at_point, add_scaled_force_at_point, rotate_into

MAX_ITEMS = 16
# Per item (rows of the plan, IT_*): arrival time after the start (s), landing point in
# the box frame (3, m), impact force (N, downward), bump force (3, world, N).
IT_ARRIVAL, IT_POINT, IT_IMPACT, IT_BUMP, N_ITEM_COLUMNS = 0, 1, 4, 5, 8
# Parameters (P_*): impact and bump durations (s), tick (s), number of items.
P_IMPACT_TIME, P_BUMP_TIME, P_DT, P_ITEMS, N_PARAMS = range(5)
# State (S_*): loading started (0/1), time since the start (s), items placed.
S_STARTED, S_TIME, S_PLACED, N_STATE = range(4)
# Mass property stages (rows: 0 the empty box, k after k items): mass (kg), centre of
# mass (3, body frame, m), principal inertia (3, kg m^2), inertia frame (quaternion, 4).
MS_MASS, MS_IPOS, MS_INERTIA, MS_IQUAT, N_MASS_COLUMNS = 0, 1, 4, 7, 11
DOWN = np.array([0.0, 0.0, -1.0])  # world: the direction of an item's landing impact


@dataclass(frozen=True)
class LoaderParams:
    """The person loading the box, SI units; ``(low, high)`` pairs are uniform draws.

    Attributes:
        total_mass: everything loaded, kg (the paper: 2 kg).
        n_items: number of items it comes in.
        item_size: edge of an item (a cube for its inertia), m.
        reaction_time: from the box being presented to the first item, s.
        interval: time between items, s.
        drop_height: height above the floor the item is let go, m.
        impact_time: duration of an item's landing, s.
        bump_force: the hand's bump on the box per item, N.
        bump_time: duration of a bump, s.
        footprint: share of the floor's extent (per axis) items land in (0.3: a person
            puts items into a held box near its middle).
    """

    total_mass: float = 2.0
    n_items: int = 4
    item_size: float = 0.06
    reaction_time: float = 0.5
    interval: tuple[float, float] = (0.8, 1.5)
    drop_height: tuple[float, float] = (0.0, 0.02)
    impact_time: float = 0.1
    bump_force: tuple[float, float] = (0.5, 2.0)
    bump_time: float = 0.15
    footprint: float = 0.3

    def __post_init__(self) -> None:
        if not (np.isfinite(self.total_mass) and self.total_mass >= 0.0):
            raise ValueError(f"LoaderParams.total_mass must be >= 0 kg, got {self.total_mass}")
        if not (isinstance(self.n_items, int | np.integer) and 1 <= self.n_items <= MAX_ITEMS):
            raise ValueError(f"LoaderParams.n_items must be an integer in [1, {MAX_ITEMS}], got {self.n_items}")
        for name in ("interval", "drop_height", "bump_force"):
            low, high = getattr(self, name)
            if not (np.isfinite(low) and np.isfinite(high) and 0.0 <= low <= high):
                raise ValueError(f"LoaderParams.{name} must be a range 0 <= low <= high, got {(low, high)}")
        for name in ("item_size", "reaction_time", "impact_time", "bump_time"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"LoaderParams.{name} must be > 0, got {value}")
        if not (0.0 < self.footprint <= 1.0):
            raise ValueError(f"LoaderParams.footprint must be in (0, 1], got {self.footprint}")


@kernel
def _write_load(
    row: np.ndarray,
    box: int,
    load: int,
    body_mass: np.ndarray,
    subtree_mass: np.ndarray,
    body_ipos: np.ndarray,
    body_inertia: np.ndarray,
    body_iquat: np.ndarray,
) -> None:
    """Give the load body the mass properties of one stage row; keep the subtree masses
    of the load, the box and the world consistent."""
    delta = row[MS_MASS] - body_mass[load]
    subtree_mass[load] += delta
    subtree_mass[box] += delta
    subtree_mass[0] += delta
    body_mass[load] = row[MS_MASS]
    body_ipos[load] = row[MS_IPOS : MS_IPOS + 3]
    body_inertia[load] = row[MS_INERTIA : MS_INERTIA + 3]
    body_iquat[load] = row[MS_IQUAT : MS_IQUAT + 4]


@kernel
def loader_tick(
    params: np.ndarray,
    state: np.ndarray,
    items: np.ndarray,
    stages: np.ndarray,
    point: np.ndarray,
    body: int,
    load: int,
    xpos: np.ndarray,
    xmat: np.ndarray,
    xipos: np.ndarray,
    body_mass: np.ndarray,
    subtree_mass: np.ndarray,
    body_ipos: np.ndarray,
    body_inertia: np.ndarray,
    body_iquat: np.ndarray,
    xfrc: np.ndarray,
) -> None:
    """One tick: place the items that arrive now (the load body's mass properties), and
    apply the landing impulses and the bumps under way (on the box ``body``; ``point``:
    a scratch 3-vector for each item's landing point, world, m). Allocates nothing."""
    if state[S_STARTED] == 0.0:
        return
    state[S_TIME] += params[P_DT]
    t = state[S_TIME]
    R = xmat[body].reshape(3, 3)
    for i in range(int(params[P_ITEMS])):
        arrival = items[i, IT_ARRIVAL]
        if t < arrival:
            break
        if i >= state[S_PLACED]:
            state[S_PLACED] = i + 1
            _write_load(stages[i + 1], body, load, body_mass, subtree_mass, body_ipos, body_inertia, body_iquat)
        rotate_into(R, items[i, IT_POINT : IT_POINT + 3], point)
        for k in range(3):
            point[k] += xpos[body, k]
        if t < arrival + params[P_IMPACT_TIME]:
            add_scaled_force_at_point(xfrc, xipos, body, DOWN, point, items[i, IT_IMPACT])
        if t < arrival + params[P_BUMP_TIME]:
            add_force_at_point(xfrc, xipos, body, items[i, IT_BUMP : IT_BUMP + 3], point)


class BoxLoader:
    """The loading person as a tick model (see the module docstring).

    Args:
        model, data: the compiled scene and its data.
        params: the person's parameters.
        box_body: the box's (free) body id.
        load_body: a body fixed in the box, without geoms, that carries the load.
        floor_height: the box floor's top, box frame z, m.
        floor_half_extent: half the inner floor's (x, y) extent, m.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        *,
        params: LoaderParams,
        box_body: int,
        load_body: int,
        floor_height: float,
        floor_half_extent: tuple[float, float],
    ) -> None:
        self.model, self.data, self.params = model, data, params
        self.body, self.load_body = int(box_body), int(load_body)
        if model.body_parentid[self.load_body] != self.body or np.any(model.geom_bodyid == self.load_body):
            raise ValueError("the load body must be a child of the box without geoms")
        self._floor_height = float(floor_height)
        self._half = np.asarray(floor_half_extent, dtype=np.float64)
        self._params = np.array([params.impact_time, params.bump_time, model.opt.timestep, params.n_items])
        self._state = np.zeros(N_STATE)
        self._items = np.zeros((MAX_ITEMS, N_ITEM_COLUMNS))
        self._items[:, IT_ARRIVAL] = np.inf
        self._empty = np.zeros(N_MASS_COLUMNS)
        self._empty[MS_IQUAT] = 1.0
        self._stages = np.tile(self._empty, (MAX_ITEMS + 1, 1))
        self._point = np.zeros(3)

    def reset(self, np_random: np.random.Generator) -> None:
        """A new episode: the box empty, the loading plan drawn."""
        p = self.params
        n = p.n_items
        intervals = np_random.uniform(*p.interval, size=n)
        arrivals = p.reaction_time + np.concatenate([[0.0], np.cumsum(intervals[1:])])
        spots = np_random.uniform(-1.0, 1.0, size=(n, 2)) * p.footprint * self._half
        heights = np_random.uniform(*p.drop_height, size=n)
        bump_magnitude = np_random.uniform(*p.bump_force, size=n)
        bump_direction = np_random.uniform(0.0, 2.0 * np.pi, size=n)
        item_mass = p.total_mass / n
        g = float(np.linalg.norm(self.model.opt.gravity))
        self._items[:] = 0.0
        self._items[:, IT_ARRIVAL] = np.inf
        self._items[:n, IT_ARRIVAL] = arrivals
        self._items[:n, IT_POINT : IT_POINT + 2] = spots
        self._items[:n, IT_POINT + 2] = self._floor_height
        self._items[:n, IT_IMPACT] = item_mass * np.sqrt(2.0 * g * heights) / p.impact_time
        self._items[:n, IT_BUMP] = bump_magnitude * np.cos(bump_direction)
        self._items[:n, IT_BUMP + 1] = bump_magnitude * np.sin(bump_direction)
        centres = np.column_stack([spots, np.full(n, self._floor_height + 0.5 * p.item_size)])
        self._stages[:] = self._empty
        for k in range(1, n + 1):
            self._stages[k] = _items_mass_properties(centres[:k], item_mass, p.item_size)
        self._state[:] = 0.0
        self._write_stage(0)

    def start(self) -> None:
        """The box is presented: the person starts loading (once per episode)."""
        self._state[S_STARTED] = 1.0

    @property
    def started(self) -> bool:
        return bool(self._state[S_STARTED])

    @property
    def placed(self) -> int:
        """Items in the box so far."""
        return int(self._state[S_PLACED])

    def placed_items(self) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """The items in the box so far, for the viewer: centre (world, m), the box's
        rotation (world) and edge (m); drawn only, their physics is the load body's mass."""
        R = self.data.xmat[self.body].reshape(3, 3).copy()
        edge = float(self.params.item_size)
        lift = np.array([0.0, 0.0, 0.5 * edge])
        points = self._items[: self.placed, IT_POINT : IT_POINT + 3] + lift
        return [(self.data.xpos[self.body] + R @ p, R, edge) for p in points]

    @property
    def loaded_mass(self) -> float:
        """Mass the model's box carries now, kg: read from the load body's mass, which the
        tick writes as each item lands (not counted from the items placed)."""
        return float(self.model.body_mass[self.load_body])

    @property
    def done(self) -> bool:
        return self.placed >= self.params.n_items

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None:
        """Nothing to draw per step: the plan is drawn at reset."""

    def tick_call(self) -> KernelCall | None:
        if not self._state[S_STARTED]:  # set between steps only: nothing to do this whole step
            return None
        m, d = self.model, self.data
        arguments = (self._params, self._state, self._items, self._stages, self._point, self.body, self.load_body, d.xpos, d.xmat, d.xipos,
                     m.body_mass, m.body_subtreemass, m.body_ipos, m.body_inertia, m.body_iquat, d.xfrc_applied)  # fmt: skip
        return KernelCall(loader_tick, arguments)

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._state.copy(), self._items.copy(), self._stages.copy()

    def restore(self, snapshot: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        self._state[:], self._items[:], self._stages[:] = snapshot
        self._write_stage(int(self._state[S_PLACED]))

    def _write_stage(self, k: int) -> None:
        m = self.model
        _write_load(self._stages[k], self.body, self.load_body, m.body_mass, m.body_subtreemass, m.body_ipos, m.body_inertia, m.body_iquat)


def _items_mass_properties(centres: np.ndarray, item_mass: float, item_size: float) -> np.ndarray:
    """Mass properties (a stage row) of cubes of ``item_mass`` and edge ``item_size`` at
    ``centres`` (box frame, m): mass, centre, principal inertia and its frame."""
    mass = item_mass * len(centres)
    com = centres.mean(axis=0)
    inertia = np.zeros((3, 3))
    for c in centres:
        r = c - com
        inertia += item_mass * (item_size**2 / 6.0 * np.eye(3) + float(r @ r) * np.eye(3) - np.outer(r, r))
    principal, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0.0:
        axes[:, 0] = -axes[:, 0]
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, axes.ravel())
    return np.concatenate([[mass], com, principal, quat])
