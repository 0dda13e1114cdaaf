"""What a learner faces on ViaPointReach: three probes around the scripted operator.

Every probe perturbs the scripted operator (FIC) in a known way and measures the effect,
on seeds 1000... (the evaluation seeds):

1. Held offset: +``OFFSET`` (normalised action units, the left arm's x) added to the
   scripted action for k steps from step ``HOLD_START`` (the arm at rest on its target):
   the TCP's largest displacement against the unperturbed run, mm. The via-point path is
   jerk-limited, so a one-step change of the action barely moves the arm: this is how
   much of a per-step exploration noise reaches the return.
2. Offset cost: a constant offset ``eps * u`` for the whole episode, ``u`` a random unit
   direction over the pose entries (seeded, ``DIRECTIONS`` of them): the mean change of
   return. The fitted exponent of the cost in ``eps`` tells how sharp the scripted
   optimum is: 2 for a smooth optimum, 1 for a kink (the reward is minus a distance).
3. Anticipation: :class:`~scripted_operators.AnticipatingReachOperator`, which heads a
   share ``blend`` of the way toward the target box's centre in the last ``lead_time`` s
   before each switch: the return as ``blend`` grows, at 0 and 1 s delay. What a learned
   operator can gain, and how steeply.

    python -m benchmarks.reach_learning_probes [--seeds 5] [--backend process --workers 2] [--out results]

Writes ``results/reach_learning_probes.json``. About 180 episodes, 2 minutes with 2
workers here.
"""

from __future__ import annotations

import itertools
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from benchmarks.cli_args import benchmark_parser, parse_benchmark_args
from learned_operators.episodes import play
from learned_operators.seeds import SELECTION_SEED
from run_tools.parallel import add_parallel_arguments, map_cells, parallelism
from run_tools.results_file import write_json
from scripted_operators import AnticipatingReachOperator, ViaPointReachOperator
from telecoop_envs import TeleCoopEnv, unwrap

ENV_ID = "TeleCoop/ViaPointReach-v0"
CONTROLLER = "fic"
OFFSET = 0.1  # normalised action units (0.1 is 17.5 mm of set-point in x)
HOLD_START = 30  # step (3 s: the arm has reached its first target)
HOLD_STEPS = (1, 2, 5, 10)
HOLD_SEED = SELECTION_SEED
EPSILONS = (0.0025, 0.005, 0.01, 0.02, 0.04)  # normalised action units
DIRECTIONS = 4
POSE_ENTRIES = (0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 11, 12)  # both arms' position and rotation (not the tools)
ANTICIPATION = {0.0: 0.6, 1.0: 1.5}  # delay (s, one way) -> lead time (s): the best of 0.3-1.5 s
BLENDS = (0.0, 0.05, 0.1, 0.25, 0.5, 1.0)


class OffsetOperator(ViaPointReachOperator):
    """The scripted operator plus ``offset`` on steps ``start`` to ``stop`` (exclusive)."""

    def __init__(self, env: gym.Env, offset: np.ndarray, start: int = 0, stop: int | None = None) -> None:
        super().__init__(env)
        self.offset, self.start, self.stop, self.step = offset.astype(np.float32), start, stop, 0

    def act(self, observation: Any) -> np.ndarray:
        action = super().act(observation)
        if self.start <= self.step and (self.stop is None or self.step < self.stop):
            action = np.clip(action + self.offset, -1.0, 1.0)
        self.step += 1
        return action


def held_offset_trace(steps: int) -> list[list[float]]:
    """The left TCP's positions (world, m) over ``HOLD_START + 18`` steps with the offset
    held ``steps`` steps (0: unperturbed)."""
    env = gym.make(ENV_ID, controller=CONTROLLER)
    offset = np.zeros(env.action_space.shape or ())
    offset[0] = OFFSET
    operator = OffsetOperator(env, offset, HOLD_START, HOLD_START + steps)
    observation, _ = env.reset(seed=HOLD_SEED)
    u = unwrap(env, TeleCoopEnv)
    trace = []
    for _ in range(HOLD_START + 18):
        observation, *_ = env.step(operator.act(observation))
        trace.append(u.tool_pose(0)[0].tolist())
    env.close()
    return trace


def offset_return(direction: tuple[float, ...], eps: float, seed: int) -> float:
    """The episode return with the constant offset ``eps * direction``."""
    env = gym.make(ENV_ID, controller=CONTROLLER)
    total, _ = play(env, OffsetOperator(env, eps * np.asarray(direction)), seed)
    env.close()
    return total


def anticipation_return(delay: float, lead_time: float, blend: float, seed: int) -> float:
    env = gym.make(ENV_ID, controller=CONTROLLER, delay=delay)
    total, _ = play(env, AnticipatingReachOperator(env, lead_time, blend), seed)
    env.close()
    return total


def random_directions(count: int, size: int) -> list[tuple[float, ...]]:
    """``count`` unit directions over :data:`POSE_ENTRIES` of a ``size`` action (seed 0)."""
    rng = np.random.default_rng(0)
    directions = np.zeros((count, size))
    directions[:, POSE_ENTRIES] = rng.standard_normal((count, len(POSE_ENTRIES)))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return [tuple(d) for d in directions]


def cost_exponent(epsilons: tuple[float, ...], costs: list[float]) -> float:
    """The least-squares slope of log(cost) against log(eps)."""
    return float(np.polyfit(np.log(epsilons), np.log(costs), 1)[0])


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = benchmark_parser(__doc__, 5, "evaluation seeds per probe cell (from 1000)")
    add_parallel_arguments(parser)
    args = parse_benchmark_args(parser, argv)
    where = parallelism(args, parser)
    seeds = range(SELECTION_SEED, SELECTION_SEED + args.seeds)

    traces = map_cells(held_offset_trace, [(k,) for k in (0, *HOLD_STEPS)], where)
    base = np.asarray(traces[0])
    held = {f"{k}": 1000.0 * float(np.abs(np.asarray(t) - base).max()) for k, t in zip(HOLD_STEPS, traces[1:], strict=True)}

    directions = random_directions(DIRECTIONS, 14)
    grid = [(d, e, s) for d, e, s in itertools.product(range(DIRECTIONS), (0.0, *EPSILONS), seeds)]
    returns = np.reshape(map_cells(offset_return, [(directions[d], e, s) for d, e, s in grid], where), (DIRECTIONS, len(EPSILONS) + 1, -1))
    means = returns.mean(axis=2)
    changes = means[:, 1:] - means[:, :1]  # per direction and eps
    offset_cost = {f"{e:g}": {"per_direction": changes[:, i].tolist(), "mean": float(changes[:, i].mean())} for i, e in enumerate(EPSILONS)}
    exponent = cost_exponent(EPSILONS, [-c["mean"] for c in offset_cost.values()])

    cells = [(d, lead, b, s) for (d, lead), b, s in itertools.product(ANTICIPATION.items(), BLENDS, seeds)]
    anticipation_returns = np.reshape(map_cells(anticipation_return, cells, where), (len(ANTICIPATION), len(BLENDS), -1)).mean(axis=2)
    anticipation: dict[str, dict[str, Any]] = {
        f"{d:g}": {
            "lead_time_s": lead,
            "return_by_blend": {f"{b:g}": float(r) for b, r in zip(BLENDS, row, strict=True)},
            "gain_per_blend_at_0": float((row[1] - row[0]) / BLENDS[1]),
        }
        for (d, lead), row in zip(ANTICIPATION.items(), anticipation_returns, strict=True)
    }
    payload = {
        "env": ENV_ID, "controller": CONTROLLER, "seeds": list(seeds),
        "held_offset": {"offset": OFFSET, "start_step": HOLD_START, "tcp_peak_displacement_mm": held},
        "offset_cost": {"directions": DIRECTIONS, "by_eps": offset_cost, "exponent": exponent},
        "anticipation": anticipation,
    }  # fmt: skip
    path = write_json(args.out, "reach_learning_probes", payload, f"python -m benchmarks.reach_learning_probes --seeds {args.seeds}")
    print("held offset, TCP peak displacement (mm) by steps held:", {k: round(v, 1) for k, v in held.items()})
    print("offset cost by eps:", {k: round(v["mean"], 3) for k, v in offset_cost.items()}, f"exponent {exponent:.2f}")
    for delay, cell in anticipation.items():
        print(f"anticipation at {delay} s (lead {cell['lead_time_s']} s):", {k: round(v, 2) for k, v in cell["return_by_blend"].items()})
    print(f"wrote {path}")
    return payload


if __name__ == "__main__":
    main()
