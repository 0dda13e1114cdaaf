"""The operators of ``TeleCoop/GuidedDrill-v0`` (Exp. 5.2): the drilling operator with the
set-point at the face.

The co-worker drills by pushing the Dremel; the robot only holds the tool over the mark
and keeps its inclination. So the command is the drilling operator's (approach over the
target, spindle on, descend along the face normal) with the set-point stopping
``command_depth`` = 2 mm past the face, held for up to ``hold_time`` while the person
pushes the bit in, then retracted.

:class:`GuidedDrillOperator` descends at the drilling command's 2 cm/s and corrects its
aim at 2/s (:data:`GUIDED_DRILL_COMMAND`); it is the env's scripted operator and the one
``benchmarks.guided_drill`` compares the controllers under.
:class:`SlowDescentGuidedDrillOperator` descends at 5 mm/s and does not correct its aim
(:data:`SLOW_DESCENT_GUIDED_DRILL_COMMAND`), which holds the mark at any delay under FIC.
Measured on seed 3000 under FIC at 0 s (the tip's offset from the mark across the axis,
with no aim correction): a 2 cm/s descent along the plate's 15 deg normal leaves the tip
2.1 mm off the mark 5 mm above the face, where the person starts pushing, against 0.65
mm under IC; at 5 mm/s the FIC's tip is 0.9 mm off 10 mm above the face. (The likely
cause is the FIC's per-axis law, whose convergence field pulls each world axis toward
half its largest error: a fast ramp along a slanted axis leaves a lateral error that the
IC's linear spring, and a slow ramp, do not.) An aim
correction behind the channel is an integral loop around a round trip ``T``, stable only
for ``aim_gain * T < pi/2``: at 2/s it swings to its cap behind 0.25 and 1 s delays and
every hole misses. The person's 5-15 N feeds PLA at 0.2-1 mm/s, so the slower descent
(6.4 s instead of 1.6 s) costs little of the episode.
"""

from __future__ import annotations

import gymnasium as gym

from scripted_operators.drilling_operator import DrillingCommand, DrillingOperator

GUIDED_DRILL_COMMAND = DrillingCommand(command_depth=0.002, hold_time=30.0, aim_gain=2.0)
SLOW_DESCENT_GUIDED_DRILL_COMMAND = DrillingCommand(command_depth=0.002, hold_time=30.0, descent_speed=0.005, aim_gain=0.0)


class GuidedDrillOperator(DrillingOperator):
    """:class:`DrillingOperator` with :data:`GUIDED_DRILL_COMMAND` by default."""

    default_command = GUIDED_DRILL_COMMAND

    def __init__(self, env: gym.Env, command: DrillingCommand | None = None) -> None:
        super().__init__(env, self.default_command if command is None else command)


class SlowDescentGuidedDrillOperator(GuidedDrillOperator):
    """:class:`GuidedDrillOperator` with :data:`SLOW_DESCENT_GUIDED_DRILL_COMMAND` by default:
    a 5 mm/s descent and no aim correction (module docstring)."""

    default_command = SLOW_DESCENT_GUIDED_DRILL_COMMAND
