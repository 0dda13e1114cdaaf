"""A carrying operator that puts the object back where it stood: the return closed on the
object's observed position.

:class:`~scripted_operators.carry_operator.CarryOperator` (the paper's via-point
sequence) returns the pads to the via-points about the object's start, open loop. Under the
FIC two things move the object off them, measured on HumanHeldDrill (seeds 3000-3009,
0-1 s delay):

- Both pads squeeze at saturation (``squeeze_depth`` 8 cm is 3 cm past the FIC's
  ``x_b``), so the pair's position along the squeeze axis is neutral: each pad pushes
  ``F_max`` whatever its error. Carrying, the co-worker's push and the arms' friction walk
  the object 3-16 mm along that axis, and nothing brings it back.
- The object sits 7 mm off the pads' centre along the table's x (the grasp's offset and
  the arms' sag).

Together they leave the brick 8-14 mm from its start, against a 10 mm success tolerance:
3 of the 10 report seeds fail at every delay. BoxLoading's box, the same way, misses on
5 of 10.

This operator changes the return only (phases back, lower, release):

1. The pads hold ``place_depth`` inside the faces, the FIC's ``x_b`` by default: both
   sit at the steep end of their stiffness law, so the pair has a defined position and a
   shift of both set-points moves the object. The grip stays near ``F_max`` per pad,
   which holds the brick's own weight (the co-worker's thrust, which needs the full
   squeeze, is over by then).
2. The return's via-points are shifted by the object's observed offset from the pads'
   set-points: ``shift = c_setpoint - p_object`` in the table's plane, where
   ``c_setpoint`` is the centre of the set-points the replica reports applying and
   ``p_object`` the object's position in the same observation. Both arrive through the
   same feedback delay, so their difference is the offset the pads impose now (not an
   error to integrate): the loop needs no gain and does not wind up under delay.
3. The carry over the start and the lowering each end only once the observed object is
   within ``place_tolerance`` of its start in the table's plane (or ``place_timeout``
   after the phase began), which waits out the round trip whatever the delay.

The command is otherwise :class:`CarryOperator`'s, and the same for every controller.
Measured under FIC on the report seeds 3000-3009 at 0, 0.25 and 1 s
(``python -m learned_operators.evaluate --env <id> --operators scripted placing_carry
--controllers fic --delays 0 0.25 1 --episodes 10``): 10/10 on both tasks at every
delay, the return error 0.9, 3.5 and 5.8 mm on HumanHeldDrill (the paper's sequence: 9.2-9.5
mm). The return is 3-4 points lower there (the wait costs steps), and the loaded
tracking error up to 1.1 mm larger on BoxLoading (the lighter squeeze on the way back).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from controllers.params import TaskSpaceGains
from controllers.validation import checked_positive
from scripted_operators.carry_operator import CarryCommand, CarryOperator
from telecoop_envs.core.observations import Observation

RETURN_PHASES = ("back", "lower")  # the phases whose via-points are shifted and checked
PLACE_DEPTH = TaskSpaceGains().axes[1].x_b  # m: the FIC's x_b along the squeeze axis (5 cm)
PLACE_TOLERANCE = 0.002  # m: a fifth of HumanHeldDrill's 1 cm return tolerance
PLACE_TIMEOUT = 10.0  # s: ten round trips of the suite's longest (1 s) delay
STILL_SPEED = 0.005  # m/s: the object slower than this reads its offset from the pads
SHIFT_TIME_CONSTANT = 1.0  # s: the shift's low-pass toward the offset read


class PlacingCarryOperator(CarryOperator):
    """:class:`CarryOperator` with the return closed on the object's observed position.

    Args:
        env: a two-arm carrying env.
        command: the carrying command (None: :class:`CarryCommand`'s defaults).
        place_depth: set-point depth inside each face during the return, m.
        place_tolerance: the object's distance from its start in the table's plane that
            ends the carry over it and the lowering, m.
        place_timeout: the longest either waits for it, s.
    """

    def __init__(
        self,
        env: gym.Env,
        command: CarryCommand | None = None,
        place_depth: float = PLACE_DEPTH,
        place_tolerance: float = PLACE_TOLERANCE,
        place_timeout: float = PLACE_TIMEOUT,
    ) -> None:
        self.place_depth = checked_positive("place_depth", place_depth)
        self.place_tolerance = checked_positive("place_tolerance", place_tolerance)
        self.place_timeout = checked_positive("place_timeout", place_timeout)
        self.still_speed = STILL_SPEED
        self.shift_time_constant = SHIFT_TIME_CONSTANT
        super().__init__(env, command)

    def reset(self) -> None:
        super().reset()
        self._shift = np.zeros(3)
        self._return_time = 0.0  # s in the current return phase, moving included

    def _advance(self) -> None:
        super()._advance()
        self._return_time = 0.0

    def holding_depth(self) -> float:
        return self.place_depth if self.phase in RETURN_PHASES else self.command.squeeze_depth

    def placement_offset(self, observation: Observation) -> np.ndarray:
        if self.phase in RETURN_PHASES:
            get = self._layout.get
            self._return_time += self._dt
            if np.linalg.norm(get(observation, "object_vel")) < self.still_speed:
                centre = 0.5 * (get(observation, "left/setpoint_pos") + get(observation, "right/setpoint_pos"))
                offset = (centre - get(observation, "object_pos"))[:2]
                self._shift[:2] += min(1.0, self._dt / self.shift_time_constant) * (offset - self._shift[:2])
        return self._shift.copy()

    def placed(self, observation: Observation) -> bool:
        error = np.asarray(self.facts.start_position)[:2] - self._layout.get(observation, "object_pos")[:2]
        return bool(np.hypot(*error) < self.place_tolerance or self._return_time >= self.place_timeout)
