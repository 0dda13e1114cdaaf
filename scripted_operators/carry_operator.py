"""The paper's via-point sequence for the two-arm carrying tasks (Exp. 5.1 and 6).

Both arms move synchronously, pads facing each other (the tasks' nominal tool
orientation), through the via-points of the paper's Exp. 6 (its Fig.: 1 home, 3 the
grasp, 6 the co-worker). Each pad's set-point moves toward the next via-point at
``move_speed`` (a careful operator: the saturated FIC accelerates a held box hard enough
to twist it out of two pads if its set-point jumps) and is held ``dwell_time`` there:

1. *pregrasp*: each pad ``clearance`` outside its face of the object, at the object's
   centre height;
2. *grasp* (via-point 3): each set-point ``squeeze_depth`` inside its face (the
   controller pushes: the FIC saturates once it is more than ``x_b`` in), until both
   pads press with at least ``grasp_force``;
3. *lift* to the co-worker's height; 4. *present*: the grasp centre to the co-worker's
   point (via-point 6), held until the task's co-worker-done field turns 1;
5. *back* over the start at the same height, 6. *lower* onto it (via-point 3),
7. *release* (pads out), 8. *home*: up and away.

The loaded object is never moved down before it is over its start: an FIC axis that
carries a load in its divergence phase loses its force when its error shrinks (the
convergence field pulls toward ``e_max/2``), so a downward move with the load would drop
it by up to half the sag.

The command is the same for every controller: no per-controller tuning, so an IC that
sags or squeezes less than the FIC shows it in the task's metrics.
"""

from __future__ import annotations

from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from controllers.so3 import rotvec_to_matrix
from controllers.validation import require_positive
from scripted_operators.view import operator_view
from telecoop_envs.core.observations import Observation
from telecoop_envs.tasks.bimanual_carry import CarryFacts

PHASES = ("pregrasp", "grasp", "lift", "present", "back", "lower", "release", "home")


@dataclass(frozen=True)
class CarryCommand:
    """The carrying command, SI units.

    Attributes:
        clearance: pad distance outside the object's face before the grasp, m.
        squeeze_depth: set-point depth inside each face while holding, m (8 cm: 3 cm past
            the FIC's x_b, so the FIC squeezes at its saturation force).
        grasp_force: normal force of each pad that completes the grasp, N.
        move_speed: speed of the pads' set-points between via-points while they hold the
            object, m/s.
        free_speed: their speed while they do not (to the pregrasp, release, home), m/s.
        dwell_time: time a set-point is held at its via-point, s.
        home_height: pad height above the object's start at the end, m.
    """

    clearance: float = 0.04
    squeeze_depth: float = 0.08
    grasp_force: float = 5.0
    move_speed: float = 0.05
    free_speed: float = 0.15
    dwell_time: float = 1.0
    home_height: float = 0.2

    def __post_init__(self) -> None:
        require_positive(self, ("clearance", "squeeze_depth", "grasp_force", "move_speed", "free_speed", "dwell_time", "home_height"))


class CarryOperator:
    """Scripted carrying operator: ``act(observation) -> action``; ``reset()`` per episode.

    Its action is the via-point action of both arms (in ``action_mode="shared"`` it is the
    via-point part of the action; the caller adds the master's part and the selector).
    """

    def __init__(self, env: gym.Env, command: CarryCommand | None = None) -> None:
        view = operator_view(env)
        if not isinstance(view.task, CarryFacts):
            raise TypeError(f"CarryOperator drives a two-arm carrying env, got {type(env.unwrapped).__name__}")
        if view.action_map.n_arms != 2:
            raise TypeError("CarryOperator sends via-points to both arms; in haptic mode the master has one of them")
        self.facts: CarryFacts = view.task
        self.command = CarryCommand() if command is None else command
        self._layout = view.observation_layout
        self._action_map = view.action_map
        self._nominal = view.nominal_rotations
        self._dt = view.step_time
        half_width = 0.5 * self.facts.object_size[1]
        self._face = np.array([[0.0, half_width, 0.0], [0.0, -half_width, 0.0]])  # left pad at +y
        self.reset()

    def reset(self) -> None:
        self.phase = PHASES[0]
        self._phase_time = 0.0
        self._setpoints: np.ndarray | None = None  # the pads' set-points as commanded, world, m

    def _advance(self) -> None:
        self.phase = PHASES[min(PHASES.index(self.phase) + 1, len(PHASES) - 1)]
        self._phase_time = 0.0

    def _dwelled(self) -> bool:
        """The set-points have reached the current via-point and been held there."""
        return self._phase_time >= self.command.dwell_time

    def holding_depth(self) -> float:
        """How far inside each face the pads' set-points sit while they hold the object in
        the current phase, m (here ``squeeze_depth`` throughout)."""
        return self.command.squeeze_depth

    def placement_offset(self, observation: Observation) -> np.ndarray:
        """(3,) shift of the via-points of the return (back, lower, release), world, m:
        none here (the via-points are where the object started). Called once per
        :meth:`act` in those phases only, so an operator may update a filter here."""
        return np.zeros(3)

    def placed(self, observation: Observation) -> bool:
        """Whether the object is where the return phase wants it (back, lower end on it
        and their dwell): always here."""
        return True

    def _pads(self, centre: np.ndarray, inward: float) -> np.ndarray:
        """Both pads' set-points about an object centre, ``inward`` m inside each face
        (negative: outside)."""
        return centre + self._face * (1.0 - 2.0 * inward / self.facts.object_size[1])

    def act(self, observation: Observation) -> np.ndarray:
        get = self._layout.get
        c = self.command
        self._phase_time += self._dt
        start = np.asarray(self.facts.start_position)
        present = np.asarray(self.facts.present_position)
        lifted = np.array([start[0], start[1], present[2]])  # over the start, at the co-worker's height
        home = start + np.array([0.0, 0.0, c.home_height])
        held = self.holding_depth()
        shift = self.placement_offset(observation) if self.phase in ("back", "lower", "release") else np.zeros(3)
        # per phase: the object centre the pads go about, how far inside its faces, and
        # what (besides the dwell) ends the phase
        plan = {
            "pregrasp": (start, -c.clearance, True),
            "grasp": (start, held, bool(np.all(get(observation, "squeeze_force") >= c.grasp_force))),
            "lift": (lifted, held, True),
            "present": (present, held, bool(get(observation, self.facts.coworker_done_field)[0] > 0.5)),
            "back": (lifted + shift, held, self.placed(observation)),
            "lower": (start + shift, held, self.placed(observation)),
            "release": (start + shift, -c.clearance, True),
            "home": (home, -c.clearance, False),
        }
        if plan[self.phase][2] and self._dwelled():
            self._advance()
        centre, inward, _ = plan[self.phase]
        targets = self._pads(centre, inward)
        goal_pos = np.stack([get(observation, f"{arm}/setpoint_pos") for arm in ("left", "right")])
        if self._setpoints is None:
            self._setpoints = goal_pos.copy()
        step = targets - self._setpoints
        distance = float(np.max(np.linalg.norm(step, axis=1)))
        speed = c.free_speed if self.phase in ("pregrasp", "release", "home") else c.move_speed
        largest = speed * self._dt
        self._setpoints = self._setpoints + (step if distance <= largest else step * largest / distance)
        if distance > largest:  # still moving: the dwell starts on arrival
            self._phase_time = 0.0
        goal_rot = np.stack(
            [rotvec_to_matrix(get(observation, f"{arm}/setpoint_rot")) @ self._nominal[i] for i, arm in enumerate(("left", "right"))]
        )
        return self._action_map.encode(self._setpoints, self._nominal.copy(), np.zeros(2), goal_pos, goal_rot)
