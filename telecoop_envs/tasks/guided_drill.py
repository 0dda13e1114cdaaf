"""GuidedDrill (the paper's Exp. 5.2): a person drills with the robot-held Dremel while the
FIC funnels its inclination.

The env's spec (Description ... Version history) is its class docstring.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers import ControllerParams, FICAxisParams, TaskSpaceGains
from controllers.validation import checked_positive
from telecoop_envs.core.observations import ObservationField
from telecoop_envs.core.rendering import CoworkerVisual
from telecoop_envs.physics.coworkers import LinkPusher, PushParams
from telecoop_envs.tasks.drilling import DRILL_ARM, DrillingEnv, DrillingTaskState

PUSH_START_DISTANCE = 0.005  # m: the bit this close to the face (spindle on) starts the person's push
PUSH_START_OFFSET = 0.01  # m: ... if its tip is this close to the mark across the axis
PUSH_START_TILT = np.radians(15.0)  # ... and the bit this close to the face normal
PUSH_RELEASE_OFFSET = 0.02  # m: the person lets go if the tip leaves the mark by this much
SLOPE = np.radians(15.0)
FUNNEL_ANGLE = np.radians(5.0)
FUNNEL_TORQUE = 2.0  # N m
TARGET_DEPTH = 0.005  # m: a pilot hole; the person's 5-15 N feeds PLA at ~0.2-1 mm/s


@dataclass(frozen=True)
class GuidedDrillTaskState(DrillingTaskState):
    """The drilling state plus the pushing person's and the inclination record."""

    pusher: tuple[np.ndarray, np.ndarray, np.ndarray] = ()  # type: ignore[assignment]
    inclinations: tuple[float, ...] = ()


def funnel_gains(angle: float, torque: float) -> ControllerParams:
    """The default gains with the tilt axes (world rx, ry) saturating at ``torque`` beyond
    ``angle``."""
    default = TaskSpaceGains()
    tilt = tuple(FICAxisParams(k_zeta=a.k_zeta, x_b=angle, f_max=torque) for a in default.axes[3:5])
    return ControllerParams(gains=dataclasses.replace(default, axes=default.axes[:3] + tilt + default.axes[5:]))


class GuidedDrillEnv(DrillingEnv):
    """Drill a slanted plate with a person pushing the robot-held Dremel.

    Description
        A PLA plate lies on a wedge support fixed to the table, its top face slanted by
        ``slope`` (15 deg) about the world y axis; the right arm's pad presses it onto the
        wedge (as in the drilling envs). The left arm holds the Dremel over a pattern point,
        the bit along the face normal. Once the bit is within 5 mm of the face with the
        spindle on, its tip within 1 cm of the mark and its axis within 15 deg of the face
        normal, the co-worker pushes the Dremel's back end
        (:class:`telecoop_envs.physics.coworkers.LinkPusher`): 5-15 N toward the plate,
        guiding the tip to the mark, with a wandering direction and a wrist torque of
        0.3-0.6 N m that tilts the tool. The robot keeps the inclination; the drilling axis
        stays compliant (the arm's set-point sits at the face: the person's push is what
        drills). When the hole is ``target_depth`` deep the push falls off and the operator
        retracts.

        The funnel is part of the task's definition (the paper uses the FIC's adjustable
        saturation for exactly this): unless ``controller_params`` is given, the tilt axes
        (world rx, ry) get ``x_b = funnel_angle`` (5 deg) and ``F_max = funnel_torque``
        (2 N m), so the FIC's stiffness rises steeply toward the funnel's edge; ``K_zeta`` is
        unchanged (5 N m/rad), which is also what the IC uses under the same command.

    Action space, Observation space
        Those of the drilling envs (:class:`telecoop_envs.tasks.drilling.DrillingEnv`), plus
        ``coworker_push`` (the push along the axis now, N).

    Rewards
        The drilling envs' terms with their weights: v1's staged reach, depth, thrust, tilt
        and success terms (``reward_type="sparse"``: the success alone), v0's depth,
        lateral error, thrust and tilt.

    Starting state
        As the drilling envs; the co-worker's peak push, wrist torque and direction noise
        are drawn from ``np_random``.

    Episode end
        Terminated when the hole is done and the bit is out; truncated by the time limit
        (40 s) or a divergence.

    Arguments
        ``slope`` (0.26 rad), ``funnel_angle`` (0.087 rad), ``funnel_torque`` (2 N m),
        ``coworker`` (:class:`PushParams`), and the drilling envs' kwargs (``material``
        defaults to "pla", ``target_depth`` to 5 mm).

    Version history
        v1: the drilling envs' staged reward and ``reward_type="sparse"``; its scripted
        operator is the slow descent
        (:class:`scripted_operators.SlowDescentGuidedDrillOperator`, 5 mm/s, no aim).
        v0: first version.

    Args:
        slope: the plate's tilt about the world y axis, rad.
        funnel_angle: the tilt axes' ``x_b``, rad (with the FIC, the funnel's half-width).
        funnel_torque: the tilt axes' ``F_max``, N m.
        coworker: the pushing person (None: ``PushParams()``, a 5-15 N push, 5 deg direction
            spread, a 0.3-0.6 N m wrist torque, a 400 N/m and 10 N s/m hand).
        **kwargs: :class:`DrillingEnv` arguments.
    """

    def __init__(
        self,
        slope: float = SLOPE,
        funnel_angle: float = FUNNEL_ANGLE,
        funnel_torque: float = FUNNEL_TORQUE,
        coworker: PushParams | None = None,
        **kwargs: Any,
    ) -> None:
        self.coworker_params = PushParams() if coworker is None else coworker
        if not isinstance(self.coworker_params, PushParams):
            raise ValueError(f"coworker must be a PushParams, got {type(self.coworker_params).__name__}")
        angle = checked_positive("funnel_angle", funnel_angle)
        torque = checked_positive("funnel_torque", funnel_torque)
        if kwargs.get("controller_params") is None:
            kwargs["controller_params"] = funnel_gains(angle, torque)  # validated by FICAxisParams
        kwargs.setdefault("material", "pla")
        kwargs.setdefault("target_depth", TARGET_DEPTH)
        super().__init__(slope=slope, **kwargs)
        drill = self.arms[DRILL_ARM]
        self.pusher = LinkPusher(
            self.model, self.data, params=self.coworker_params, body=drill.tool_body,
            grip_site=self.model.site(f"{drill.name}/tool/grip").id, tip_site=drill.tcp_site,
        )  # fmt: skip
        self.add_tick_model(self.pusher)
        self.inclinations: list[float] = []

    def initialize_episode(self) -> None:
        super().initialize_episode()
        self.pusher.reset(self.np_random)
        self.inclinations = []

    def get_task_state(self) -> GuidedDrillTaskState:
        drilling = super().get_task_state()
        fields = {f.name: getattr(drilling, f.name) for f in dataclasses.fields(drilling)}
        return GuidedDrillTaskState(**fields, pusher=self.pusher.snapshot(), inclinations=tuple(self.inclinations))

    def set_task_state(self, state: DrillingTaskState) -> None:
        super().set_task_state(state)
        if isinstance(state, GuidedDrillTaskState):
            self.pusher.restore(state.pusher)
            self.inclinations = list(state.inclinations)

    def after_step(self) -> None:
        super().after_step()
        target = self.task_observation()
        face_point, axis = target["target_pos"], target["target_axis"]
        tip, _ = self.tool_pose(DRILL_ARM)
        offset = tip - face_point
        above_face = float(-offset @ axis)
        off_mark = float(np.linalg.norm(offset - (offset @ axis) * axis))
        placed = off_mark < PUSH_START_OFFSET and self.tool_inclination() < PUSH_START_TILT
        if not self.pusher.pushing and self.drilling.spindle_on and above_face < PUSH_START_DISTANCE and placed:
            self.pusher.start(face_point, axis)
        if self.pusher.pushing:
            self.inclinations.append(self.tool_inclination())
            done = self.target_index >= len(self.targets) or self._target_hole_depth() >= self.target_depth
            if done or off_mark > PUSH_RELEASE_OFFSET:
                self.pusher.finish()

    def coworker_visuals(self) -> list[CoworkerVisual]:
        """The guiding person's hand on the drilling arm's link while it pushes."""
        hand = self.pusher.hand()
        return [] if hand is None else [CoworkerVisual(hand=hand[0], force=hand[1])]

    def task_observation_fields(self) -> list[ObservationField]:
        return [*super().task_observation_fields(), ObservationField("coworker_push", 1, "the person's push along the drilling axis, N")]

    def task_observation(self) -> dict[str, np.ndarray]:
        values = super().task_observation()
        values["coworker_push"] = np.array([self.pusher.current_push])
        return values

    def task_info(self) -> dict[str, Any]:
        inclination = np.asarray(self.inclinations)
        return {
            **super().task_info(),
            "coworker": self.pusher.info(),
            "max_inclination": float(inclination.max()) if len(inclination) else 0.0,  # rad, while pushed
            "mean_inclination": float(inclination.mean()) if len(inclination) else 0.0,
        }
