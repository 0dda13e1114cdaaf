"""HumanHeldDrill (the paper's Exp. 5.1): the robots hold a workpiece for a person who drills it.

The env's spec (Description ... Version history) is its class docstring.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import mujoco
import numpy as np

import assets
from controllers.validation import checked_positive
from telecoop_envs.core.observations import ObservationField
from telecoop_envs.core.rendering import CoworkerVisual
from telecoop_envs.core.scene import TABLE_TOP_HEIGHT
from telecoop_envs.physics.coworkers import HandDrillParams, HandHeldDrill
from telecoop_envs.physics.coworkers.hand_drill import PHASES as COWORKER_PHASES
from telecoop_envs.physics.drilling_model import H_ENTRY, DrillBit, DrillingModel
from telecoop_envs.physics.materials import WOOD, WorkpieceGeometry
from telecoop_envs.tasks.bimanual_carry import BimanualCarryEnv, CarriedObject

BRICK_SIZE = (0.15, 0.10, 0.08)  # m
BRICK_DENSITY = 500.0  # kg/m^3, pine (as the wood preset)
BRICK = CarriedObject(
    name="wood", size=BRICK_SIZE, mass=BRICK_DENSITY * float(np.prod(BRICK_SIZE)), friction=0.4, rgba=(0.78, 0.6, 0.4, 1.0)
)
MATERIAL = dataclasses.replace(WOOD, geometry=WorkpieceGeometry(size=BRICK_SIZE, density=BRICK_DENSITY, friction=0.4))
PRESENT_POSITION = (0.62, 0.0, TABLE_TOP_HEIGHT + 0.25)  # m, world
PRESENT_TOLERANCE = 0.08  # m: the person reaches for the brick wherever it is held near the point
PRESENT_SPEED = 0.02  # m/s
PRESENT_DWELL = 0.5  # s
REST_OFFSET = (0.20, 0.0, 0.15)  # m from the present point: the co-worker's hand at rest, in front and above
RETURN_TOLERANCE = 0.01  # m
DREMEL_BODY = "coworker/body"
SPINDLE_SPEED_RPM = 10_000.0
_DOWN = np.diag([1.0, -1.0, -1.0])  # a tool frame with its z axis pointing down


class HumanHeldDrillEnv(BimanualCarryEnv):
    """Hold a brick for a person who drills it.

    Description
        A pine brick (150 x 100 x 80 mm, 0.6 kg) stands on the table between the arms. The
        operator squeezes it between the pads, lifts it, presents it to the co-worker at the
        front of the table (``present_pos``), and holds it while the co-worker drills a hole
        into the middle of its top face with a hand-held Dremel
        (:class:`telecoop_envs.physics.coworkers.HandHeldDrill`: a thrust of 5-15 N that
        rises and falls over seconds, tremor, and once per episode a sudden slip that takes
        the thrust off at once); the bit cuts by the drilling model of the wood preset. When
        the hole is ``target_depth`` deep the co-worker withdraws and ``drilling_done``
        turns 1; the operator carries the brick back where it stood, releases it and goes
        home. The co-worker starts once the brick has been within 8 cm of ``present_pos``
        and slower than 2 cm/s for 0.5 s. The person watches the mark and follows it as
        the brick moves, with a visuomotor delay of 0.12-0.20 s. Measured: where the hole
        is on the brick against the mark (``info["hole_position_error"]``, the paper's
        "sub-millimetre drilling accuracy"), how far the brick moves at the hole under the
        thrust, its peak speed and rise after the slip (overshoot), the return accuracy, and
        drops.

    Action space
        The base env's: via-points for both arms (orientation offsets from the sideways pad,
        :mod:`telecoop_envs.tasks.bimanual_carry`), or ``action_mode="haptic"`` for one arm.

    Observation space
        The robot fields, the object's (``object_pos``, ``object_rot``, ``object_vel``,
        ``squeeze_force``, ``present_pos``, ``start_pos``), ``hole_depth`` (m),
        ``coworker_phase`` (0 rest, 1 approach, 2 push, 3 withdraw, 4 return) and
        ``drilling_done``.

    Rewards (terms in ``info``, weights are kwargs)
        v1 (``reward_type="dense"``), staged (:class:`BimanualCarryEnv`'s potentials):
        ``reward_reach`` (about +2 for pads brought 0.1 m to the faces), ``reward_squeeze``
        (+1 for a full squeeze), ``reward_carry`` (+10 per m the brick comes toward the
        co-worker's point, then back to its start), ``reward_steady = -steady_cost_weight
        * |v_brick|`` (m/s) per step while the co-worker drills, ``reward_drop =
        -drop_cost`` on the step the brick drops, ``reward_success = success_bonus`` on the
        step the task succeeds; ``reward_type="sparse"``: ``reward_success`` alone. v0
        (``reward_type="v0"``): ``reward_position = -position_cost_weight * |brick - goal|``
        (m) per step, the goal ``present_pos`` until the hole is done, then ``start_pos``,
        with the steady and drop terms.

    Starting state
        Both arms at home with ``reset_noise_scale`` joint noise; the brick at rest; the
        co-worker at rest holding the Dremel over the front of the table; the co-worker's
        thrust profile, slip time and tremor drawn from ``np_random``.

    Episode end
        Terminated on success (hole done, brick back within 1 cm of its start, released) or
        on a drop (``info["failure"]``); truncated by the time limit (80 s) or a divergence.

    Arguments
        ``coworker`` (:class:`HandDrillParams`), ``target_depth`` (0.01 m),
        ``position_cost_weight`` (1 per m), ``steady_cost_weight`` (1 per m/s), ``drop_cost``
        (100), and the base env's kwargs.

    Version history
        v1: the staged reward and ``reward_type="sparse"``; its scripted operator is the
        placing carry (:class:`scripted_operators.PlacingCarryOperator`), which brings the
        brick back within the 1 cm the success asks.
        v0: first version. 0.21.0: the person follows the mark with a visuomotor delay
        (before, at once); ``info["hole_position_error"]``.

    Args:
        coworker: the drilling person (None: ``HandDrillParams()``, a 400 N/m, 10 N s/m and
            5 N m/rad hand, 5-15 N peak thrust rising over 1-2 s, held 2-4 s and falling over
            1-2 s, a slip at 20-70 % of the first push, 0.15 mm tremor at 8-12 Hz).
        target_depth: hole depth the person drills to, m.
        steady_cost_weight: reward per m/s of brick speed while drilled, per step.
        **kwargs: :class:`BimanualCarryEnv` arguments (``position_cost_weight``,
            ``drop_cost``) and :class:`TeleCoopEnv` arguments.
    """

    carried = BRICK
    present_position = PRESENT_POSITION
    coworker_done_field = "drilling_done"

    def __init__(
        self, coworker: HandDrillParams | None = None, target_depth: float = 0.010, steady_cost_weight: float = 1.0, **kwargs: Any
    ) -> None:
        self.coworker_params = HandDrillParams() if coworker is None else coworker
        if not isinstance(self.coworker_params, HandDrillParams):
            raise ValueError(f"coworker must be a HandDrillParams, got {type(self.coworker_params).__name__}")
        self.target_depth = checked_positive("target_depth", target_depth)
        if self.target_depth >= BRICK_SIZE[2]:
            raise ValueError(f"target_depth {target_depth} m goes through the {BRICK_SIZE[2]} m brick")
        self.steady_cost_weight = checked_positive("steady_cost_weight", steady_cost_weight, allow_zero=True)
        super().__init__(**kwargs)
        m = self.model
        bit = m.geom("coworker/bit")
        self.bit = DrillBit(radius=float(bit.size[0]), length=2.0 * float(bit.size[1]), spindle_speed_rpm=SPINDLE_SPEED_RPM)
        dremel = m.body(DREMEL_BODY).id
        self.coworker = HandHeldDrill(
            m, self.data, params=self.coworker_params, tool_body=dremel, grip_site=m.site("coworker/grip").id,
            tip_site=m.site("coworker/tcp").id, workpiece_body=self.object_body, rest=self._rest_tip(),
        )  # fmt: skip
        self.drilling = DrillingModel(
            m, self.data, material=MATERIAL, bit=self.bit, tool_body=dremel, workpiece_body=self.object_body,
            tip_site=m.site("coworker/tcp").id, max_holes=2,
        )  # fmt: skip
        self.add_tick_model(self.coworker)
        self.add_tick_model(self.drilling)
        self._dremel_qpos = int(m.jnt_qposadr[m.body_jntadr[dremel]])
        self._dremel_dof = int(m.jnt_dofadr[m.body_jntadr[dremel]])
        self._present_time = 0.0
        self._engaged = False
        self._finished = False

    # ------------------------------------------------------------------ scene
    def _rest_tip(self) -> np.ndarray:
        return np.asarray(PRESENT_POSITION) + np.array(REST_OFFSET) + np.array([0.0, 0.0, 0.5 * BRICK_SIZE[2]])

    def object_props(self) -> list:
        rest = self._rest_tip()

        def coworker_dremel(spec: mujoco.MjSpec) -> None:
            """The co-worker's Dremel, a free body, its bit tip at the rest point, pointing down."""
            tool = mujoco.MjSpec.from_file(str(assets.path("tools/dremel.xml")))
            tip_in_tool = np.array([0.0, 0.0, 0.265])  # assets/tools/dremel.xml, site "tcp"
            frame = spec.worldbody.add_frame(pos=list(rest + _DOWN @ -tip_in_tool), quat=[0.0, 1.0, 0.0, 0.0])
            body = frame.attach_body(tool.body("body"), "coworker/", "")
            body.add_freejoint(name="coworker/free")

        return [*super().object_props(), coworker_dremel]

    # ------------------------------------------------------------------ episode
    def initialize_episode(self) -> None:
        super().initialize_episode()
        self.drilling.reset()
        self.coworker.reset(self.np_random, _DOWN)
        self._present_time = 0.0
        self._engaged = False
        self._finished = False

    def get_task_state(self) -> dict[str, Any]:
        return {
            **super().get_task_state(), "drilling": self.drilling.snapshot(), "coworker": self.coworker.snapshot(),
            "present_time": self._present_time, "engaged": self._engaged, "finished": self._finished,
        }  # fmt: skip

    def set_task_state(self, state: dict[str, Any]) -> None:
        super().set_task_state(state)
        self.drilling.restore(state["drilling"])
        self.coworker.restore(state["coworker"])
        self._present_time, self._engaged, self._finished = state["present_time"], state["engaged"], state["finished"]

    def _aim(self) -> tuple[np.ndarray, np.ndarray]:
        """The hole's aim point (the top face's centre) and the drilling axis, world."""
        position, R = self.object_pose()
        return position + R @ np.array([0.0, 0.0, 0.5 * BRICK_SIZE[2]]), -R[:, 2]

    def after_step(self) -> None:
        super().after_step()
        self._present_time = self.present_dwell(self._present_time, PRESENT_TOLERANCE, PRESENT_SPEED)
        aim, axis = self._aim()
        if not self._engaged and self._present_time >= PRESENT_DWELL:
            self._engaged = True
            self.coworker.engage(aim, axis, _DOWN)
        elif self._engaged and not self._finished:
            self.coworker.aim(aim)
            if self.hole_depth() >= self.target_depth:
                self._finished = True
                self.coworker.finish()
        self.drilling.spindle_on = self.coworker.spindle_on

    # ------------------------------------------------------------------ readouts
    def hole_depth(self) -> float:
        """Depth of the deepest hole in the brick, m."""
        return max((h.depth for h in self.drilling.holes), default=0.0)

    def hole_position_error(self) -> float:
        """Where the hole is on the brick against the mark the person aims at (the top
        face's centre): the distance of the deepest hole's entry from the mark in the face's
        plane, brick frame (m); -1 before the bit has made a hole (a number, so that info
        compares equal between equal rollouts). Exp. 5.1's "drilling accuracy"."""
        k = self.drilling.deepest_hole((0.0, 0.0), math.inf)
        if k < 0:
            return -1.0
        entry = self.drilling.hole_rows[k, H_ENTRY : H_ENTRY + 2]
        return float(math.hypot(entry[0], entry[1]))

    def drilling_done(self) -> bool:
        """The hole is done and the co-worker's bit is out and back at rest."""
        return self._finished and self.coworker.phase == "rest"

    def coworker_visuals(self) -> list[CoworkerVisual]:
        """The drilling person's hand on the Dremel's grip, with the force it applies."""
        hand, force = self.coworker.hand()
        return [CoworkerVisual(hand=hand, force=force)]

    def task_observation_fields(self) -> list[ObservationField]:
        return [
            *self.carry_observation_fields(),
            ObservationField("hole_depth", 1, "depth of the co-worker's hole, m"),
            ObservationField("coworker_phase", 1, "0 rest, 1 approach, 2 push, 3 withdraw, 4 return"),
            ObservationField("drilling_done", 1, "1 once the hole is done and the co-worker is back at rest"),
        ]

    def task_observation(self) -> dict[str, np.ndarray]:
        return {
            **self.carry_observation(),
            "hole_depth": np.array([self.hole_depth()]),
            "coworker_phase": np.array([float(COWORKER_PHASES.index(self.coworker.phase))]),
            "drilling_done": np.array([float(self.drilling_done())]),
        }

    def stage_potentials(self) -> dict[str, float]:
        return {} if self.reward_type == "v0" else self.carry_stage_potentials(self._finished)

    def get_reward(self) -> tuple[float, dict[str, float]]:
        drilled = self.coworker.phase in ("push", "withdraw")
        steady = -self.steady_cost_weight * float(np.linalg.norm(self.object_velocity())) if drilled else 0.0
        if self.reward_type != "v0":
            return self.staged_reward(
                {**self.carry_stage_rewards(), "reward_steady": steady}, self.success_bonus * float(self._is_success())
            )
        terms = {
            "reward_position": self.position_reward(self._finished),
            "reward_steady": steady,
            "reward_drop": -self.drop_cost if self.dropped else 0.0,
        }
        return sum(terms.values()), terms

    def _is_success(self) -> bool:
        return self.drilling_done() and self.return_error() < RETURN_TOLERANCE and self.released() and not self.dropped

    def should_terminate(self) -> bool:
        return self.dropped or self._is_success()

    def task_info(self) -> dict[str, Any]:
        return {
            **self.grip_info(),
            "coworker": self.coworker.info(),
            "drilling": self.drilling.step_statistics,
            "hole_depth": self.hole_depth(),
            "hole_position_error": self.hole_position_error(),
            "drilling_done": self.drilling_done(),
            "return_error": self.return_error(),
            "is_success": self._is_success(),
        }
