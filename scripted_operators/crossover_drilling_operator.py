"""A continuously correcting human at the haptic master: McRuer's crossover model.

:class:`scripted_operators.haptic_drilling_operator.HapticDrillingOperator` moves, then
waits a reaction time plus the loop's round trip until the delayed view looks still, then
corrects. Waiting stabilises any loop, so it cannot show where a delay destabilises one.
This operator never waits: every step it turns the error it sees into a hand velocity.

The model (McRuer and Krendel, *Mathematical Models of Human Pilot Behavior*, AGARDograph
188, 1974; McRuer and Jex, IEEE Trans. Human Factors in Electronics 8(3), 1967): in
compensatory tracking a person adapts so that, near the crossover frequency ``w_c``, their
dynamics ``Y_p`` and the controlled element's ``Y_c`` together look like ``Y_p Y_c = w_c
exp(-tau s) / s``. The hand's position maps to the replica's set-point through the master
(``Y_c`` a gain: the position scale), so the operator acts as an integrator,

    Y_p(s) = (w_c / scale) exp(-tau s) (T_L s + 1) / (T_I s + 1) / s,

a hand velocity proportional to the seen error, filtered by an optional lead-lag, on the
view the channel delivers seen ``tau`` later. Parameters (:class:`CrossoverParams`):
``tau`` = 0.25 s, within the effective delays McRuer and Krendel report for compensatory
tracking (0.15-0.35 s); ``w_c`` = 1.5 rad/s, at the low end of their crossover
frequencies; no lead-lag. (At the 3 rad/s typical of a pure-gain element, the loop through
the replica's impedance, a lightly damped mode at 5-7 rad/s, oscillated with no delay.)
With no channel delay the pure-delay loop has ``90 deg - w_c tau`` = 69 deg of phase
margin; a round trip of ``2 d`` takes ``w_c 2 d`` more, so in that picture the margin is
gone near ``d`` = 0.4 s one way (with the replica's dynamics in the loop it oscillates from
about 0.3 s, docs/teleoperation.md). People lower ``w_c`` as the delay grows (crossover
regression, :class:`RegressingCrossoverDrillingOperator`); a fixed ``w_c`` is the worst
case, which is the point of the comparison.

The rest is the waiting operator's: the same phases and goals per target (approach,
descend, hold with pushes while the hole does not deepen, retract), the hand no faster
than the descent speed (mapped by the position scale) while it drills, the grasp and the
clutch at the workspace's edge, tremor, and the pad arm's via-points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

from controllers.validation import require_positive
from scripted_operators.drilling_operator import DrillingCommand
from scripted_operators.haptic_drilling_operator import CLUTCH_FRACTION, HapticDrillingOperator


@dataclass(frozen=True)
class CrossoverParams:
    """The crossover-model operator, SI units (module docstring for the sources).

    Attributes:
        crossover_frequency: ``w_c``, where the open loop's gain is 1, rad/s (with
            ``phase_margin``, the most it regresses from).
        reaction_time: ``tau``, the effective time delay of perception and the
            neuromuscular system, s.
        lead_time: ``T_L`` of the lead-lag equalisation, s (0: none).
        lag_time: ``T_I`` of the lead-lag equalisation, s (0: none).
        phase_margin: with a value > 0 (rad), crossover regression: the operator lowers
            ``w_c`` to keep this phase margin around the whole loop's delay (``tau`` plus
            the channel's round trip), ``w_c = min(crossover_frequency, (pi/2 -
            phase_margin) / (tau + round trip))``; 0: a fixed ``w_c`` at any delay.
    """

    crossover_frequency: float = 1.5
    reaction_time: float = 0.25
    lead_time: float = 0.0
    lag_time: float = 0.0
    phase_margin: float = 0.0

    def __post_init__(self) -> None:
        require_positive(self, ("crossover_frequency", "reaction_time"))
        require_positive(self, ("lead_time", "lag_time", "phase_margin"), allow_zero=True)
        if self.phase_margin >= 0.5 * math.pi:
            raise ValueError(f"CrossoverParams.phase_margin must be below pi/2 rad, got {self.phase_margin}")

    def effective_crossover(self, loop_delay: float) -> float:
        """``w_c`` (rad/s) around a loop whose delay past ``tau`` is ``loop_delay`` (s)."""
        if self.phase_margin == 0.0:
            return self.crossover_frequency
        return min(self.crossover_frequency, (0.5 * math.pi - self.phase_margin) / (self.reaction_time + loop_delay))


# The command: the drilling operator's, with a 20 s hold (the waiting operator's patience
# grows by ten round trips of the loop; this one's does not wait, so it gets the time at once).
CROSSOVER_COMMAND = DrillingCommand(hold_time=20.0)


class CrossoverDrillingOperator(HapticDrillingOperator):
    """Scripted human at the master who corrects continuously (see the module docstring):
    ``act(observation) -> action``; ``reset()`` per episode.

    Args:
        env: a drilling env made with ``action_mode="haptic"`` (``haptic_arm="left"``).
        command: depths and times (default :data:`CROSSOVER_COMMAND`).
        seed: seeds the operator's own randomness (tremor frequency and phase).
        params: the crossover model's parameters (default :attr:`default_params`).
    """

    default_params = CrossoverParams()

    def __init__(self, env: gym.Env, command: DrillingCommand | None = None, seed: int = 0, params: CrossoverParams | None = None) -> None:
        self.params = self.default_params if params is None else params
        if not isinstance(self.params, CrossoverParams):
            raise TypeError(f"params must be a CrossoverParams, got {type(self.params).__name__}")
        self.reaction_time = self.params.reaction_time
        self.waits = False
        super().__init__(env, CROSSOVER_COMMAND if command is None else command, seed)
        self.crossover_frequency = self.params.effective_crossover(self._latency)  # rad/s

    def reset(self) -> None:
        super().reset()
        self._filtered = np.zeros(3)  # lead-lag output (m of seen error)
        self._previous_error = np.zeros(3)

    def _may_push(self) -> bool:
        """A further push only once the last one could have been seen to act: a reaction
        time plus the loop's round trip after it."""
        return self._time - self._pushed_at > self.reaction_time + self._latency

    def _lead_lag(self, error: np.ndarray) -> np.ndarray:
        """``(T_L s + 1) / (T_I s + 1)`` on the seen error, backward Euler at the step."""
        p, dt = self.params, self._dt
        derivative = (error - self._previous_error) / dt
        self._previous_error = error.copy()
        raw = error + p.lead_time * derivative
        self._filtered = self._filtered + dt / (p.lag_time + dt) * (raw - self._filtered)
        return self._filtered

    def _plan(self, error: np.ndarray) -> None:
        """Move the hand at ``w_c / scale`` times the (equalised) seen error, every step;
        clutch only at the workspace's edge and never while the bit cuts."""
        t = self._time
        if not self._hand_free(t):
            return
        drilling = self.phase in ("descend", "hold")
        limit = self._reach if drilling else CLUTCH_FRACTION * self._workspace
        velocity = self.crossover_frequency * self._lead_lag(error) / self._scale
        speed = float(np.linalg.norm(velocity))
        slowest = self.command.descent_speed / self._scale  # toward the part, the hand slows to the descent speed
        if drilling and speed > slowest:
            velocity *= slowest / speed
        wanted = self._hand + self._dt * velocity
        goal = np.clip(wanted, -limit, limit)
        if not drilling and np.any(np.abs(wanted - goal) > 1e-9):
            self._clutch(t)  # the hand reached the device's edge: re-centre
            return
        self._hand = goal


REGRESSING_CROSSOVER = CrossoverParams(phase_margin=math.radians(30.0))


class RegressingCrossoverDrillingOperator(CrossoverDrillingOperator):
    """The crossover-model human who lowers ``w_c`` as the loop's delay grows (crossover
    regression, McRuer and Jex 1967), keeping a 30 deg phase margin
    (:data:`REGRESSING_CROSSOVER`): ``w_c`` = 1.5 rad/s up to about 0.45 s of round trip, 0.46
    rad/s at a 1 s one-way delay. Arguments as :class:`CrossoverDrillingOperator`."""

    default_params = REGRESSING_CROSSOVER
