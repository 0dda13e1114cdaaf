"""BoxLoading (the paper's Exp. 6): carry a box to a co-worker who loads it, and back.

The env's spec (Description ... Version history) is its class docstring.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from controllers.validation import checked_positive
from telecoop_envs.core.observations import ObservationField
from telecoop_envs.core.rendering import CoworkerVisual
from telecoop_envs.core.scene import ARM_NAMES, TABLE_TOP_HEIGHT
from telecoop_envs.physics.coworkers import BoxLoader, LoaderParams
from telecoop_envs.tasks.bimanual_carry import OBJECT_BODY, PAD_FRICTION, BimanualCarryEnv, CarriedObject

# 3 mm corrugated board at ~150 kg/m^3 (as the carton workpiece): five walls, 0.12 kg.
BOX_WALL = 0.003  # m
BOX = CarriedObject(name="box", size=(0.30, 0.20, 0.15), mass=0.12, friction=0.5, wall_thickness=BOX_WALL, rgba=(0.68, 0.52, 0.36, 1.0))
PRESENT_POSITION = (0.62, 0.0, TABLE_TOP_HEIGHT + 0.25)  # m, world: in front, at a person's waist height
PRESENT_TOLERANCE = 0.04  # m
PRESENT_SPEED = 0.02  # m/s
PRESENT_DWELL = 0.5  # s
RETURN_TOLERANCE = 0.01  # m
LOAD_BODY = "object/load"


class StepRows:
    """Rows of ``width`` floats, one appended per step, kept in one growing array (so
    reading them all back each step costs no conversion of a list)."""

    def __init__(self, width: int) -> None:
        self._rows = np.empty((64, width))
        self._count = 0

    def append(self, row: np.ndarray) -> None:
        if self._count == self._rows.shape[0]:
            self._rows = np.concatenate([self._rows, np.empty_like(self._rows)])
        self._rows[self._count] = row
        self._count += 1

    @property
    def table(self) -> np.ndarray:
        """(steps, width): the rows so far, oldest first (a view)."""
        return self._rows[: self._count]


class BoxLoadingEnv(BimanualCarryEnv):
    """Carry a box to the co-worker, who loads 2 kg into it, and back.

    Description
        An open corrugated-board box (300 x 200 x 150 mm, 0.12 kg) stands on the table between
        the arms. The operator squeezes it between the two pads, lifts it, presents it to the
        co-worker at the front of the table (``present_pos``, the paper's via-point 6), holds
        it while the co-worker puts ``load.total_mass`` (2 kg) into it in several items
        (:class:`telecoop_envs.physics.coworkers.BoxLoader`: landing impulses and hand bumps),
        carries it back, sets it down where it stood (the paper's via-point 3), releases it
        and goes home. The co-worker starts loading once the box has been within 4 cm of
        ``present_pos`` and slower than 2 cm/s for 0.5 s. The task measures what the paper
        claims: tracking accuracy while the carried mass changes.

    Action space
        The base env's (:class:`~telecoop_envs.env.TeleCoopEnv`): via-points for both
        arms (orientation offsets from the sideways pad, see
        :mod:`telecoop_envs.tasks.bimanual_carry`), or ``action_mode="haptic"`` for one arm.

    Observation space
        The robot fields, the object's (``object_pos``, ``object_rot``, ``object_vel``,
        ``squeeze_force``, ``present_pos``, ``start_pos``) and ``loaded_mass`` (kg so far),
        ``loading_done`` (1 once every item is in).

    Rewards (terms in ``info``, weights are kwargs)
        v1 (``reward_type="dense"``), staged (:class:`BimanualCarryEnv`'s potentials):
        ``reward_reach`` (about +2 for pads brought 0.1 m to the faces), ``reward_squeeze``
        (+1 for a full squeeze), ``reward_carry`` (+10 per m the box comes toward the
        co-worker's point, then back to its start), ``reward_tilt = -tilt_cost_weight *
        tilt`` of the box (rad) per step while lifted, ``reward_drop = -drop_cost`` on the
        step the box drops, ``reward_success = success_bonus`` on the step the task
        succeeds; ``reward_type="sparse"``: ``reward_success`` alone. v0
        (``reward_type="v0"``): ``reward_position = -position_cost_weight * |box - goal|``
        (m) per step with the goal ``present_pos`` until the loading is done, then
        ``start_pos``, with the tilt and drop terms.

    Starting state
        Both arms at home with ``reset_noise_scale`` joint noise; the box at rest on the table;
        the loading plan (times, spots, drop heights, bumps) drawn from ``np_random``.

    Episode end
        Terminated on success (loaded, back within 1 cm of its start, released) or on a drop
        (``info["failure"]``); truncated by the time limit (60 s) or a divergence.

    Arguments
        ``load`` (:class:`LoaderParams`), ``position_cost_weight`` (1 per m), ``tilt_cost_weight``
        (1 per rad), ``drop_cost`` (100), and the base env's kwargs. A load whose weight with
        the box exceeds what the pads' friction or the arms' vertical ``F_max`` can hold is
        refused (ValueError).

    Version history
        v1: the staged reward and ``reward_type="sparse"``; its scripted operator is the
        placing carry (:class:`scripted_operators.PlacingCarryOperator`), which brings the
        box back within the 1 cm the success asks.
        v0: first version.

    Args:
        load: the co-worker's loading (None: ``LoaderParams()``, 2 kg in 4 items from 0.5 s
            after the box is presented, 0.8-1.5 s apart, let go 0-2 cm above the floor,
            0.5-2 N hand bumps).
        tilt_cost_weight: reward per rad of the box's tilt while lifted, per step.
        **kwargs: :class:`BimanualCarryEnv` arguments (``position_cost_weight``,
            ``drop_cost``) and :class:`TeleCoopEnv` arguments.
    """

    carried = BOX
    present_position = PRESENT_POSITION
    coworker_done_field = "loading_done"

    def __init__(self, load: LoaderParams | None = None, tilt_cost_weight: float = 1.0, **kwargs: Any) -> None:
        self.load = LoaderParams() if load is None else load
        if not isinstance(self.load, LoaderParams):
            raise ValueError(f"load must be a LoaderParams, got {type(self.load).__name__}")
        self.tilt_cost_weight = checked_positive("tilt_cost_weight", tilt_cost_weight, allow_zero=True)
        super().__init__(**kwargs)
        self._check_load()
        inner = (0.5 * BOX.size[0] - BOX_WALL, 0.5 * BOX.size[1] - BOX_WALL)
        self.loader = BoxLoader(
            self.model, self.data, params=self.load, box_body=self.object_body, load_body=self.model.body(LOAD_BODY).id,
            floor_height=BOX.floor_height, floor_half_extent=inner,
        )  # fmt: skip
        self.add_tick_model(self.loader)
        self._present_time = 0.0
        self._loaded_tracking = StepRows(self.n_arms)  # per carrying step, each arm's error (m)
        self._empty_tracking = StepRows(self.n_arms)

    def _check_load(self) -> None:
        """Refuse a load the grip cannot hold (friction of both pads at the saturation
        force, or the arms' vertical saturation)."""
        weight = (BOX.mass + self.load.total_mass) * float(np.linalg.norm(self.model.opt.gravity))
        axes = self.controller.params.gains.axes
        squeeze, lift = axes[1].f_max, axes[2].f_max  # world y: the squeeze; z: the lift
        grip = 2.0 * PAD_FRICTION * squeeze
        if weight > grip or weight > 2.0 * lift:
            raise ValueError(
                f"load of {self.load.total_mass} kg: box and load weigh {weight:.1f} N, more than the pads' friction "
                f"({grip:.1f} N at F_max {squeeze} N) or the arms' vertical F_max ({2.0 * lift:.1f} N) can hold"
            )

    # ------------------------------------------------------------------ scene
    def object_props(self) -> list:
        def load_body(spec: mujoco.MjSpec) -> None:
            spec.body(OBJECT_BODY).add_body(name=LOAD_BODY)  # massless until items are in (BoxLoader)

        return [*super().object_props(), load_body]

    # ------------------------------------------------------------------ episode
    def initialize_episode(self) -> None:
        super().initialize_episode()
        self.loader.reset(self.np_random)
        self._present_time = 0.0
        self._loaded_tracking, self._empty_tracking = StepRows(self.n_arms), StepRows(self.n_arms)

    def get_task_state(self) -> dict[str, Any]:
        return {**super().get_task_state(), "loader": self.loader.snapshot(), "present_time": self._present_time}

    def set_task_state(self, state: dict[str, Any]) -> None:
        super().set_task_state(state)
        self.loader.restore(state["loader"])
        self._present_time = state["present_time"]

    def after_step(self) -> None:
        super().after_step()
        self._present_time = self.present_dwell(self._present_time, PRESENT_TOLERANCE, PRESENT_SPEED)
        if not self.loader.started and self._present_time >= PRESENT_DWELL:
            self.loader.start()
        if self.lifted and not self.released():
            errors = self.carry_tracking_errors()
            (self._loaded_tracking if self.loader.placed else self._empty_tracking).append(errors)

    # ------------------------------------------------------------------ readouts
    def coworker_visuals(self) -> list[CoworkerVisual]:
        """The items the loading person has put in the box so far."""
        return [CoworkerVisual(items=tuple(self.loader.placed_items()))]

    def task_observation_fields(self) -> list[ObservationField]:
        return [
            *self.carry_observation_fields(),
            ObservationField("loaded_mass", 1, "mass the co-worker has put in the box so far, kg"),
            ObservationField("loading_done", 1, "1 once every item is in the box"),
        ]

    def task_observation(self) -> dict[str, np.ndarray]:
        return {
            **self.carry_observation(),
            "loaded_mass": np.array([self.loader.loaded_mass]),
            "loading_done": np.array([float(self.loader.done)]),
        }

    def stage_potentials(self) -> dict[str, float]:
        return {} if self.reward_type == "v0" else self.carry_stage_potentials(self.loader.done)

    def get_reward(self) -> tuple[float, dict[str, float]]:
        tilt = -self.tilt_cost_weight * self.object_tilt() if self.lifted else 0.0
        if self.reward_type != "v0":
            return self.staged_reward({**self.carry_stage_rewards(), "reward_tilt": tilt}, self.success_bonus * float(self._is_success()))
        terms = {
            "reward_position": self.position_reward(self.loader.done),
            "reward_tilt": -self.tilt_cost_weight * self.object_tilt() if self.lifted else 0.0,
            "reward_drop": -self.drop_cost if self.dropped else 0.0,
        }
        return sum(terms.values()), terms

    def _is_success(self) -> bool:
        return self.loader.done and self.return_error() < RETURN_TOLERANCE and self.released() and not self.dropped

    def should_terminate(self) -> bool:
        return self.dropped or self._is_success()

    def task_info(self) -> dict[str, Any]:
        def stats(errors: StepRows) -> dict[str, Any]:
            """Per arm and for the worse arm of each step: mean and max (m) over the steps
            so far (0 before any), and their number."""
            table = errors.table
            columns = {name: table[:, i] for i, name in enumerate(ARM_NAMES)} | {"worse": table.max(axis=1, initial=0.0)}
            empty = not len(table)
            return {"steps": len(table)} | {
                name: {"mean": 0.0 if empty else float(c.mean()), "max": 0.0 if empty else float(c.max())} for name, c in columns.items()
            }

        return {
            **self.grip_info(),
            "loaded_mass": self.loader.loaded_mass,
            "loading_started": self.loader.started,
            # m, per arm and the worse arm, across the squeeze axis, while carrying
            "tracking_error_empty": stats(self._empty_tracking),
            "tracking_error_loaded": stats(self._loaded_tracking),
            "return_error": self.return_error(),
            "is_success": self._is_success(),
        }
