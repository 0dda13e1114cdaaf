"""What each baseline's stiffness and damping are at the posture: settled pushes and a step.

Frictionless joints, no contact, the left arm (the hand) of ``TeleCoop/ViaPointReach-v0``
settled at its home posture. Per controller:

- a push of 1 N and of 10 N at the TCP along x and along z (reapplied at the TCP every
  0.1 s, as a weight hung on it would be), read once every joint has stayed below
  1e-4 rad/s per N for 0.5 s (within 90 s): the displacement from the set-point along the
  push (its stiffness), the largest displacement across it and the tilt (its coupling).
  Settled values, not a snapshot of a tool still ringing (before 0.21.0 the docs quoted
  the IC's 9.52 mm, a snapshot; its static value is 10.000 mm);
- a 1 cm step of the set-point along x: the largest overshoot, and the time after which
  the position error stays within 2 % of the step.

    python -m benchmarks.compliance [--controllers ic ic_critical osc osc_robosuite fic] [--out results]

Writes ``results/compliance.json``.
"""

from __future__ import annotations

import argparse
import pathlib
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import telecoop_envs  # noqa: F401  (registers the environments)
from run_tools.results_file import write_json
from telecoop_envs import TeleCoopEnv, unwrap

CONTROLLERS = ("ic", "ic_critical", "osc", "osc_robosuite", "fic")
FORCES = (1.0, 10.0)  # N
AXES = {"x": 0, "z": 2}
STEP = 0.01  # m
SETTLED_WITHIN = 0.02  # of the step
STEP_TIME = 6.0  # s simulated after the step


def settled_env(controller: str) -> TeleCoopEnv:
    """ViaPointReach with ``controller``, frictionless, reset without noise and held 4 s."""
    env = unwrap(gym.make("TeleCoop/ViaPointReach-v0", controller=controller, joint_friction=False, reset_noise_scale=0.0), TeleCoopEnv)
    env.reset(seed=0)
    env._simulate(4000)
    return env


def settled_push(env: TeleCoopEnv, axis: int, force_n: float) -> tuple[np.ndarray, float] | None:
    """The left TCP's settled displacement from its set-point (m) and tilt (rad) under
    ``force_n`` (N) along world ``axis`` at the TCP; None when the tool did not come to
    rest within 90 s. The push is then released and the arm left 8 s to recover."""
    body = env.model.site_bodyid[env.robot.state.site_index[0]]
    force = np.zeros(3)
    force[axis] = force_n
    still_since = 0.0
    for _ in range(900):
        env.data.qfrc_applied[:] = 0.0
        mujoco.mj_applyFT(env.model, env.data, force, np.zeros(3), env.tool_pose(0)[0], body, env.data.qfrc_applied)
        env._simulate(100)
        speed = float(np.abs(env.data.qvel[env.arms[0].dof_index]).max())
        still_since = still_since + 0.1 if speed < 1e-4 * force_n else 0.0
        if still_since >= 0.5:
            break
    displacement = -env.controller.error[0, :3].copy()  # x - x_d
    tilt = float(np.linalg.norm(env.controller.error[0, 3:]))
    env.data.qfrc_applied[:] = 0.0
    env._simulate(8000)
    return (displacement, tilt) if still_since >= 0.5 else None


def step_response(env: TeleCoopEnv) -> dict[str, float]:
    """A ``STEP`` along x of the left set-point: overshoot (m, beyond the target) and the
    time (s) after which the position error stays within ``SETTLED_WITHIN`` of the step."""
    position, rotation = env.trajectory.goal_position.copy(), env.trajectory.goal_rotation.copy()
    position[0, 0] += STEP
    env.trajectory.reset(env.data.time, position, rotation)  # a step: the reference holds the new pose
    along, norm = [], []
    for _ in range(round(STEP_TIME / 0.01)):
        env._simulate(10)
        along.append(float(env.controller.error[0, 0]))
        norm.append(float(np.linalg.norm(env.controller.error[0, :3])))
    outside = np.nonzero(np.array(norm) > SETTLED_WITHIN * STEP)[0]
    settled = 0.01 * (outside[-1] + 1) if outside.size else 0.0
    return {
        "overshoot_m": max(0.0, -min(along)),
        "settling_time_s": settled,
        "settled": bool(outside.size == 0 or outside[-1] + 1 < len(norm)),
    }


def measure(controller: str) -> dict[str, Any]:
    env = settled_env(controller)
    pushes: dict[str, dict[str, float | bool]] = {}
    for name, axis in AXES.items():
        for force_n in FORCES:
            result = settled_push(env, axis, force_n)
            if result is None:
                pushes[f"{name}_{force_n:g}N"] = {"settled": False}
                continue
            displacement, tilt = result
            pushes[f"{name}_{force_n:g}N"] = {
                "settled": True,
                "along_mm": 1e3 * float(displacement[axis]),
                "stiffness_N_m": force_n / float(displacement[axis]),
                "across_mm": 1e3 * float(np.abs(np.delete(displacement, axis)).max()),
                "tilt_deg": float(np.degrees(tilt)),
            }
    step = step_response(settled_env(controller))
    env.close()
    return {"pushes": pushes, "step": step}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--controllers", nargs="+", default=list(CONTROLLERS), choices=CONTROLLERS)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"))
    args = parser.parse_args(argv)
    results = {c: measure(c) for c in args.controllers}
    for c, r in results.items():
        cells = [
            f"{k} {v['along_mm']:.3f} mm ({v['across_mm']:.3f} across, {v['tilt_deg']:.2f} deg)" if v["settled"] else f"{k} unsettled"
            for k, v in r["pushes"].items()
        ]
        print(f"{c:14s} " + "; ".join(cells) + f"; step: overshoot {1e3 * r['step']['overshoot_m']:.2f} mm, "
              f"within 2 % after {r['step']['settling_time_s']:.2f} s")  # fmt: skip
    command = "python -m benchmarks.compliance --controllers " + " ".join(args.controllers)
    path = write_json(args.out, "compliance", {"controllers": list(args.controllers), "results": results}, command)
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
