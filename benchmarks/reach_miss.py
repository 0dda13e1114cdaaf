"""Why an operator misses ViaPointReach's targets: its set-points, or the arm behind them.

    python -m benchmarks.reach_miss [--operators scripted random RUN_FOLDER ...] [--episodes 10]
                                    [--env TeleCoop/ViaPointReach-v1] [--controllers fic ic] [--env-kwargs JSON]

Per operator (``scripted``, ``random``, a name of ``scripted_operators.registry.OPERATORS_BY_NAME``
such as ``pointing_reach``, a shipped policy or a training run folder) and controller, on the
report seeds: the distance from the set-point each arm's controller holds or heads to
(behind the channel, ``info["setpoint_error_pos"]``) to the target, and the TCP's
(``info["target_error_pos"]``), in mm, averaged over the steps and the arms and at the last
step before each target switch; and the fraction of the operator's position and rotation
action entries at the action bounds (|a| = 1, where an absolute via-point sits on a face of
the workspace box or at the largest tilt). A TCP short of a set-point on the target is the
arm's miss (the controller's); a set-point off the target is the operator's. Writes
``results/reach_miss.json`` with the command.
"""

from __future__ import annotations

import argparse
import itertools
import json
import pathlib
from dataclasses import asdict, dataclass
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs
from benchmarks.report.cells import markdown_table
from benchmarks.report.other_benchmarks import reach_miss_table
from learned_operators.episodes import play
from learned_operators.evaluate import TASK_METRICS
from learned_operators.operators import make_operator
from learned_operators.seeds import REPORT_SEED
from run_tools.results_file import write_json
from scripted_operators.view import operator_view
from telecoop_envs.teleop.via_point_actions import ARM_ACTION_SIZE

POSITION_ENTRIES = slice(0, 3)  # of one arm's via-point action: [px, py, pz, rx, ry, rz, tool]
ROTATION_ENTRIES = slice(3, 6)
AT_BOUND = 1.0 - 1e-6  # |a| at or above this counts as on the bound


@dataclass(frozen=True)
class ReachMiss:
    """One operator's misses over its episodes: distances in mm, fractions in [0, 1]."""

    operator: str
    controller: str
    episodes: int
    mean_return: float
    successes: int
    setpoint_error_mm: float  # set-point to target, mean over steps and arms
    tcp_error_mm: float  # TCP to target, the same
    setpoint_error_before_switch_mm: float  # at the last step before each switch
    tcp_error_before_switch_mm: float
    position_actions_at_bound: float
    rotation_actions_at_bound: float


class _RecordingOperator:
    """An operator that keeps each action it gives (reshaped per arm) in ``actions``."""

    def __init__(self, operator: Any, actions: list[np.ndarray]) -> None:
        self.operator, self.actions = operator, actions

    def reset(self) -> None:
        if hasattr(self.operator, "reset"):
            self.operator.reset()

    def act(self, observation: np.ndarray) -> np.ndarray:
        action = np.asarray(self.operator.act(observation), dtype=np.float64)
        self.actions.append(action.reshape(-1, ARM_ACTION_SIZE))
        return action


def measure(env_id: str, controller: str, operator: str, episodes: int, env_kwargs: dict[str, Any] | None = None) -> ReachMiss:
    """Play ``operator`` on ``episodes`` report seeds of ``env_id`` (a ViaPointReach version
    in the via-point action mode; made with ``env_kwargs``, e.g. the ``target_mode`` its
    actions mean) under ``controller`` and measure its misses."""
    if telecoop_envs.env_family(env_id) != "TeleCoop/ViaPointReach":
        raise ValueError(f"{env_id} is not a ViaPointReach version: only that task has targets to miss")
    infos: list[dict[str, Any]] = []  # every step's, over the episodes
    ends: list[dict[str, Any]] = []  # the last step's before each switch
    actions: list[np.ndarray] = []  # (arms, 7) per step
    returns, successes = [], 0
    for e in range(episodes):
        seed = REPORT_SEED + e
        env = gym.make(env_id, **{**(env_kwargs or {}), "controller": controller})
        mode = operator_view(env).action_mode
        if mode != "via_point":
            raise ValueError(f"{env_id} is in the {mode!r} action mode; this reads via-point actions")
        recorder = _RecordingOperator(make_operator(operator, env_id, env, seed), actions)
        total, episode = play(env, recorder, seed)
        env.close()
        ends += [before for before, after in itertools.pairwise(episode) if after["targets_ended"] > before["targets_ended"]]
        infos += episode
        returns.append(total)
        successes += bool(episode[-1]["is_success"])
    metrics = TASK_METRICS["TeleCoop/ViaPointReach"]  # the evaluation's own: mm, averaged over arms and steps
    stacked = np.stack(actions)  # (steps, arms, 7)
    return ReachMiss(
        operator=operator,
        controller=controller,
        episodes=episodes,
        mean_return=float(np.mean(returns)),
        successes=successes,
        setpoint_error_mm=metrics["setpoint_error_mm"](infos),
        tcp_error_mm=metrics["target_error_mm"](infos),
        setpoint_error_before_switch_mm=metrics["setpoint_error_mm"](ends),
        tcp_error_before_switch_mm=metrics["target_error_mm"](ends),
        position_actions_at_bound=float(np.mean(np.abs(stacked[..., POSITION_ENTRIES]) >= AT_BOUND)),
        rotation_actions_at_bound=float(np.mean(np.abs(stacked[..., ROTATION_ENTRIES]) >= AT_BOUND)),
    )


def main(argv: list[str] | None = None) -> pathlib.Path:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="TeleCoop/ViaPointReach-v1")
    parser.add_argument("--controllers", nargs="+", default=["fic"], help="every operator plays under each")
    parser.add_argument("--operators", nargs="+", default=["scripted", "random"], help="scripted, random, a policy or run folder")
    parser.add_argument("--episodes", type=int, default=10, help="report seeds per operator")
    parser.add_argument(
        "--env-kwargs", type=json.loads, default={}, help='more gym.make arguments as JSON, e.g. \'{"target_mode": "delta"}\''
    )
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"))
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    rows = [measure(args.env, c, name, args.episodes, args.env_kwargs) for c in args.controllers for name in args.operators]
    payload: dict[str, Any] = {"env_id": args.env, "env_kwargs": args.env_kwargs, "operators": [asdict(r) for r in rows]}
    print(markdown_table(reach_miss_table(payload)))
    command = (
        f"python -m benchmarks.reach_miss --env {args.env} --controllers {' '.join(args.controllers)} "
        f"--operators {' '.join(args.operators)} --episodes {args.episodes}"
        + (f" --env-kwargs '{json.dumps(args.env_kwargs)}'" if args.env_kwargs else "")
    )
    return write_json(args.out, "reach_miss", payload, command)


if __name__ == "__main__":
    main()
