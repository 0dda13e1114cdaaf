"""A person pushing the robot-held Dremel by its back end, to drill with it (Exp. 5.2).

The hand is on the Dremel's grip (the motor body, behind the bit). Once the task says
the drill is in place (:meth:`LinkPusher.start`) the person pushes toward the workpiece
and guides the tip to the mark, while the robot's controller keeps the inclination:

- the push's magnitude rises to a peak drawn from ``peak_force`` over ``rise_time``
  (raised cosine) and is held until the task reports the hole done
  (:meth:`LinkPusher.finish`), then falls over ``fall_time``;
- its direction wanders about the drilling axis (two Ornstein-Uhlenbeck angles of
  standard deviation ``direction_spread`` and correlation time ``direction_time``, their
  noise drawn per step from ``np_random``): a person does not push exactly straight;
- the hand guides the grip onto the aim line (the line through the mark along the
  axis): a lateral spring of ``hand_stiffness`` toward it, so the person, not the robot,
  sets where the hole goes, and with the tip on the mark the tool is aligned with the
  axis. (Steering the grip by the tip's offset instead, as if the person watched only the
  tip, was tried: with the robot holding the tip, a sideways force at the grip 0.155 m
  behind it tilts the tool, and the FIC then left the 5 deg funnel on 5 of 6 seeds at a
  1.5 N m wrist torque.);
- a *tilting bias*, a torque of ``bias_torque`` (magnitude drawn per episode, about a
  random direction perpendicular to the axis): the wrist twists a tool it pushes from
  behind (2-4 N off the axis at the grip's 0.15 m lever is 0.3-0.6 N m); the robot must
  resist it, and the FIC's saturation on the tilt axes bounds how far it goes;
- the hand's damping (``hand_damping``, Tsuji et al. 1995) resists the grip's velocity;
  bias and guidance scale with the push (the person acts through the push).

Reported: the push along the axis (mean, peak, N) and the work the hand did on the tool (J).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.compiled import kernel
from controllers.kernel_call import KernelCall
from telecoop_envs.core.step_noise import StepNoise, next_noise_row
from telecoop_envs.physics.coworkers.hand import push_profile
from telecoop_envs.physics.rigid_body import add_force_at_point, cross, dot, point_velocity_into

# Parameters (P_*): peak push (N), rise and fall (s), direction spread (rad) and
# correlation time (s), hand damping (N s/m), tick (s), hand stiffness (N/m), grip to tip
# (m), largest guiding force (N).
P_PEAK, P_RISE, P_FALL, P_SPREAD, P_CORRELATION, P_DAMPING, P_DT, P_STIFFNESS, P_GRIP_TO_TIP, P_MAX_GUIDE, N_PARAMS = range(11)
# State (S_*): pushing (0/1), time since the start (s), time of the finish (s, -1: not
# yet), the push's magnitude now and at the finish (N), the two wandering angles (rad),
# the axis (3), the bias torque (3, world, N m), the aim point (3, world, m), the hand's
# force in the last tick (3, world, N), and two unit vectors across the axis (3 each).
(S_PUSHING, S_TIME, S_FINISH, S_LEVEL, S_FINISH_LEVEL, S_ANGLE, S_AXIS, S_BIAS, S_AIM, S_FORCE, S_ACROSS_1, S_ACROSS_2,
 N_STATE) = (0, 1, 2, 3, 4, 5, 7, 10, 13, 16, 19, 22, 25)  # fmt: skip
# Scratch rows of the tick (W_*, three entries each): the push direction, the grip's
# velocity (m/s), its offset from the aim line (m) and the guiding force (N).
W_DIRECTION, W_VELOCITY, W_OFF_LINE, W_GUIDE, N_WORK_ROWS = range(5)
# Statistics (ST_*): axial push sum (N), ticks pushing, peak axial push (N), hand work (J).
ST_PUSH_SUM, ST_TICKS, ST_PUSH_PEAK, ST_WORK, N_STATS = range(5)


@dataclass(frozen=True)
class PushParams:
    """The pushing person, SI units; ``(low, high)`` pairs are uniform draws per episode.

    Attributes:
        peak_force: the push's peak along the axis, N (5-15 N).
        rise_time: its rise, s.
        fall_time: its fall after the finish, s.
        direction_spread: standard deviation of the push direction about the axis, rad.
        direction_time: correlation time of the direction's wandering, s.
        bias_torque: the tilting torque of the wrist, N m.
        hand_stiffness: the hand's lateral stiffness toward the aim line, N/m (Tsuji et al.
            1995: a few hundred N/m).
        max_guide_force: the largest lateral force the hand steers with, N.
        hand_damping: the hand's damping on the grip, N s/m.
    """

    peak_force: tuple[float, float] = (5.0, 15.0)
    rise_time: float = 1.5
    fall_time: float = 1.0
    direction_spread: float = 0.09  # 5 deg
    direction_time: float = 0.5
    bias_torque: tuple[float, float] = (0.3, 0.6)
    hand_stiffness: float = 400.0
    max_guide_force: float = 10.0
    hand_damping: float = 10.0

    def __post_init__(self) -> None:
        for name in ("peak_force", "bias_torque"):
            low, high = getattr(self, name)
            if not (np.isfinite(low) and np.isfinite(high) and 0.0 <= low <= high):
                raise ValueError(f"PushParams.{name} must be a range 0 <= low <= high, got {(low, high)}")
        for name in ("rise_time", "fall_time", "direction_time"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"PushParams.{name} must be > 0, got {value}")
        for name in ("direction_spread", "hand_stiffness", "hand_damping", "max_guide_force"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"PushParams.{name} must be >= 0, got {value}")


@kernel
def across_axis(axis: np.ndarray, first: np.ndarray, second: np.ndarray) -> None:
    """Two unit vectors across the unit ``axis``, into ``first`` and ``second``: the push's
    frame for its wandering direction."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = cross(axis, helper)
    e1 /= np.sqrt(dot(e1, e1))
    first[:] = e1
    second[:] = cross(axis, e1)


@kernel
def push_tick(
    params: np.ndarray,
    state: np.ndarray,
    stats: np.ndarray,
    work: np.ndarray,
    noise_table: np.ndarray,
    noise_tick: np.ndarray,
    body: int,
    root: int,
    grip_site: int,
    site_xpos: np.ndarray,
    xipos: np.ndarray,
    cvel: np.ndarray,
    subtree_com: np.ndarray,
    xfrc: np.ndarray,
) -> None:
    """One tick of the push on ``body`` at its grip site (``noise_*``: the step's
    :class:`StepNoise`, two draws per tick for the push direction; ``work``: scratch rows
    ``W_*``). Allocates nothing."""
    if state[S_PUSHING] == 0.0:
        return
    noise = next_noise_row(noise_table, noise_tick)
    dt = params[P_DT]
    state[S_TIME] += dt
    # direction: two OU angles about the axis
    decay = np.exp(-dt / params[P_CORRELATION])
    kick = params[P_SPREAD] * np.sqrt(1.0 - decay * decay)
    state[S_ANGLE] = decay * state[S_ANGLE] + kick * noise[0]
    state[S_ANGLE + 1] = decay * state[S_ANGLE + 1] + kick * noise[1]
    axis = state[S_AXIS : S_AXIS + 3]
    direction, velocity, off_line, guide = work[W_DIRECTION], work[W_VELOCITY], work[W_OFF_LINE], work[W_GUIDE]
    for k in range(3):
        direction[k] = axis[k] + state[S_ANGLE] * state[S_ACROSS_1 + k] + state[S_ANGLE + 1] * state[S_ACROSS_2 + k]
    norm = np.sqrt(dot(direction, direction))
    for k in range(3):
        direction[k] /= norm
    if state[S_FINISH] < 0.0:  # rise, then hold until the finish
        magnitude = push_profile(params[P_PEAK], params[P_RISE], 1.0e9, params[P_FALL], state[S_TIME])
    else:  # fall from the level it had at the finish
        magnitude = push_profile(state[S_FINISH_LEVEL], 0.0, 0.0, params[P_FALL], state[S_TIME] - state[S_FINISH])
    state[S_LEVEL] = magnitude
    grip = site_xpos[grip_site]
    point_velocity_into(cvel, subtree_com, body, root, grip, velocity)
    scale = magnitude / max(params[P_PEAK], 1e-9)
    for k in range(3):
        off_line[k] = state[S_AIM + k] - params[P_GRIP_TO_TIP] * axis[k] - grip[k]
    along_line = dot(off_line, axis)
    for k in range(3):
        guide[k] = params[P_STIFFNESS] * (off_line[k] - along_line * axis[k])
    guide_norm = np.sqrt(dot(guide, guide))
    if guide_norm > params[P_MAX_GUIDE]:  # a hand steers with a bounded force
        cap = params[P_MAX_GUIDE] / guide_norm
        for k in range(3):
            guide[k] *= cap
    force = state[S_FORCE : S_FORCE + 3]  # kept for the viewer, not the physics
    for k in range(3):
        force[k] = magnitude * direction[k] + scale * guide[k] - params[P_DAMPING] * velocity[k]
    add_force_at_point(xfrc, xipos, body, force, grip)
    for k in range(3):
        xfrc[body, 3 + k] += scale * state[S_BIAS + k]
    along = dot(force, axis)
    stats[ST_PUSH_SUM] += along
    stats[ST_TICKS] += 1.0
    stats[ST_PUSH_PEAK] = max(stats[ST_PUSH_PEAK], along)
    stats[ST_WORK] += dt * dot(force, velocity)


class LinkPusher:
    """The pushing person as a tick model (see the module docstring).

    Args:
        model, data: the compiled scene and its data.
        params: the person's parameters.
        body: the pushed body (the robot's Dremel).
        grip_site: where the hand is on it.
        tip_site: the bit's tip.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, *, params: PushParams, body: int, grip_site: int, tip_site: int) -> None:
        self.model, self.data, self.params = model, data, params
        self._body, self._root, self._grip = int(body), int(model.body_rootid[body]), int(grip_site)
        self._params = np.zeros(N_PARAMS)
        self._params[[P_RISE, P_FALL, P_SPREAD, P_CORRELATION, P_DAMPING, P_DT, P_STIFFNESS]] = (
            params.rise_time, params.fall_time, params.direction_spread, params.direction_time, params.hand_damping, model.opt.timestep,
            params.hand_stiffness,
        )  # fmt: skip
        self._params[P_MAX_GUIDE] = params.max_guide_force
        mujoco.mj_kinematics(model, data)
        self._params[P_GRIP_TO_TIP] = float(np.linalg.norm(data.site_xpos[tip_site] - data.site_xpos[grip_site]))
        self._state = np.zeros(N_STATE)
        self._stats = np.zeros(N_STATS)
        self._work = np.zeros((N_WORK_ROWS, 3))
        self._noise = StepNoise(2)
        self._bias_draw = np.zeros(2)

    def reset(self, np_random: np.random.Generator) -> None:
        """A new episode: no push; the episode's peak force and bias are drawn."""
        self._params[P_PEAK] = np_random.uniform(*self.params.peak_force)
        self._bias_draw[:] = (np_random.uniform(*self.params.bias_torque), np_random.uniform(0.0, 2.0 * np.pi))
        self._state[:] = 0.0
        self._state[S_FINISH] = -1.0
        self._stats[:] = 0.0

    def start(self, aim: np.ndarray, axis: np.ndarray) -> None:
        """Start pushing along unit ``axis`` (toward the workpiece), guiding the tip to world
        point ``aim``. Once per episode."""
        if self._state[S_PUSHING]:
            return
        state = self._state
        state[S_AXIS : S_AXIS + 3] = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
        e1, e2 = state[S_ACROSS_1 : S_ACROSS_1 + 3], state[S_ACROSS_2 : S_ACROSS_2 + 3]
        across_axis(state[S_AXIS : S_AXIS + 3], e1, e2)
        magnitude, angle = self._bias_draw
        state[S_AIM : S_AIM + 3] = aim
        state[S_BIAS : S_BIAS + 3] = magnitude * (np.cos(angle) * e1 + np.sin(angle) * e2)
        state[S_PUSHING] = 1.0

    def finish(self) -> None:
        """The hole is done: the push falls off."""
        if self._state[S_PUSHING] and self._state[S_FINISH] < 0.0:
            self._state[S_FINISH] = self._state[S_TIME]
            self._state[S_FINISH_LEVEL] = self._state[S_LEVEL]

    def hand(self) -> tuple[np.ndarray, np.ndarray] | None:
        """While pushing: where the person's hand is (the grip on the link, world, m) and the
        force it applied there in the last tick (world, N), for the viewer; else None."""
        if not self._state[S_PUSHING]:
            return None
        return self.data.site_xpos[self._grip].copy(), self._state[S_FORCE : S_FORCE + 3].copy()

    @property
    def pushing(self) -> bool:
        return bool(self._state[S_PUSHING])

    @property
    def current_push(self) -> float:
        """The push's magnitude now, N."""
        return float(self._state[S_LEVEL])

    @property
    def bias(self) -> np.ndarray:
        """The tilting torque at full push, world frame, N m."""
        return self._state[S_BIAS : S_BIAS + 3].copy()

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None:
        """Draw this step's noise of the push direction."""
        self._noise.draw(n_ticks, np_random)

    def tick_call(self) -> KernelCall | None:
        if not self._state[S_PUSHING]:  # set between steps only: nothing to do this whole step
            return None
        d, noise = self.data, self._noise
        arguments = (self._params, self._state, self._stats, self._work, noise.table, noise.tick, self._body, self._root, self._grip,
                     d.site_xpos, d.xipos, d.cvel, d.subtree_com, d.xfrc_applied)  # fmt: skip
        return KernelCall(push_tick, arguments)

    def snapshot(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._params.copy(), self._state.copy(), self._stats.copy()

    def restore(self, snapshot: tuple[np.ndarray, np.ndarray, np.ndarray]) -> None:
        self._params[:], self._state[:], self._stats[:] = snapshot

    def info(self) -> dict[str, float]:
        s = self._stats
        return {
            "mean_push": float(s[ST_PUSH_SUM] / max(s[ST_TICKS], 1.0)),
            "peak_push": float(s[ST_PUSH_PEAK]),
            "hand_work": float(s[ST_WORK]),
            "bias_torque": float(np.linalg.norm(self._state[S_BIAS : S_BIAS + 3])),
        }
