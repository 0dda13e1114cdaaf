"""One scripted drilling episode, recorded step by step (shared by the drilling benchmarks)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from benchmarks.tank_trace import TankTrace
from scripted_operators.drilling_operator import DrillingCommand, DrillingOperator
from telecoop_envs import DrillingEnv, unwrap


@dataclass
class DrillingRecord:
    """Per-step traces of one episode (SI units) and its outcome."""

    time: list[float] = field(default_factory=list)
    phase: list[str] = field(default_factory=list)  # the operator's phase that produced the step's action
    thrust: list[float] = field(default_factory=list)  # F/T force along the bit, N
    tip_depth: list[float] = field(default_factory=list)  # bit tip below the face along the axis, m
    setpoint_depth: list[float] = field(default_factory=list)  # drill set-point below the face, m
    hole_depth: list[float] = field(default_factory=list)  # m
    contact_thrust: list[float] = field(default_factory=list)  # drilling model's mean thrust in contact, N
    contact_fraction: list[float] = field(default_factory=list)
    holes: list[tuple[float, float, float]] = field(default_factory=list)  # finished targets: depth, error x, y (m)
    unfinished_hole: tuple[float, float, float] | None = None  # the last target's hole if not deep enough
    tank: TankTrace = field(default_factory=TankTrace)  # the VIC's energy tanks, per step
    failure: str | None = None
    success: bool = False

    def arrays(self) -> dict[str, np.ndarray]:
        names = ("time", "phase", "thrust", "tip_depth", "setpoint_depth", "hole_depth", "contact_thrust", "contact_fraction")
        return {n: np.asarray(getattr(self, n)) for n in names}


def run_drilling_episode(
    env_id: str, controller: str, seed: int, env_kwargs: dict[str, Any], command: DrillingCommand | None = None
) -> DrillingRecord:
    """Drive ``env_id`` with the scripted drilling operator until the episode ends."""
    env = gym.make(env_id, controller=controller, **env_kwargs)
    operator = DrillingOperator(env, command)
    task = unwrap(env, DrillingEnv)
    layout = task.observation_layout
    obs, _ = env.reset(seed=seed)
    record = DrillingRecord()
    while True:
        face_point = layout.get(obs, "target_pos").copy()
        axis = layout.get(obs, "target_axis").copy()
        action = operator.act(obs)
        obs, _, terminated, truncated, info = env.step(action)
        if info["failure"] is not None:
            record.failure = f"seed {seed}: {info['failure']}"
            break
        record.tank.sample(info)
        record.time.append(info["time"])
        record.phase.append(operator.phase)
        record.thrust.append(info["thrust"])
        record.tip_depth.append(float((layout.get(obs, "left/tcp_pos") - face_point) @ axis))
        record.setpoint_depth.append(float((layout.get(obs, "left/setpoint_pos") - face_point) @ axis))
        record.hole_depth.append(info["hole_depth"])
        record.contact_thrust.append(info["drilling"]["mean_thrust"])
        record.contact_fraction.append(info["drilling"]["contact_fraction"])
        if terminated or truncated:
            record.success = bool(info["is_success"])
            break
    record.holes = list(task.finished_holes)
    hole = task.target_hole()
    if task.target_index < len(task.targets) and hole is not None:
        error_x, error_y = (float(e) for e in task.hole_position_error())
        record.unfinished_hole = (hole.depth, error_x, error_y)
    env.close()
    return record


def mean_contact_thrust(record: DrillingRecord, steps: np.ndarray | None = None) -> float:
    """Time-average of the bit-workpiece thrust over the time the bit touched the part, N
    (over the selected ``steps``, a boolean mask, or the whole episode)."""
    a = record.arrays()
    weight = a["contact_fraction"] if steps is None else a["contact_fraction"] * steps
    return float(np.sum(a["contact_thrust"] * weight) / max(np.sum(weight), 1e-12))
