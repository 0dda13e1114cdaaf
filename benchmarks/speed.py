"""Speed: env time per 1 ms tick vs raw ``mj_step`` of the same compiled model, and the
controller's time per arm per tick, measured side by side in one run.

    python -m benchmarks.speed [--steps 200] [--out results]

- env tick: ``env.step`` wall time / ``frame_skip`` (paths, both controllers, physics,
  tick models, plus the per-step observation and info), with random via-point actions on
  ``TeleCoop/ViaPointReach-v0`` and the scripted drilling operator's actions (approach,
  drill, retract) on ``TeleCoop/DrillWood-v0``;
- raw ``mj_step``: the same compiled model over the same states (each env step's start
  state restored, the controllers' torques of that moment held for the step's ticks);
- controller per arm: ``MujocoRobotState.refresh`` (two ``mj_jacSite``) plus the compiled
  torque kernel for both arms, divided by two; and the kernel alone;
- drilling model: one ``DrillingModel.apply`` with the bit in its hole (DrillWood only).

Writes ``results/speed.json``. Best of ``--repeats`` runs, to keep scheduler noise out.
"""

from __future__ import annotations

import argparse
import pathlib
import time

import gymnasium as gym
import mujoco
import numpy as np

import telecoop_envs  # noqa: F401
from benchmarks.results_io import write_json
from scripted_operators.drilling_operator import DrillingOperator
from scripted_operators.haptic_drilling_operator import HapticDrillingOperator

# (label, env id, kwargs): random via-points; the scripted drilling operator; haptic
# teleoperation through a 0.1 s / 100 Hz channel driven by the scripted human (100 Hz steps)
CONFIGS = (
    ("ViaPointReach", "TeleCoop/ViaPointReach-v0", {}),
    ("DrillWood", "TeleCoop/DrillWood-v0", {}),
    ("DrillWood haptic", "TeleCoop/DrillWood-v0", {"action_mode": "haptic", "delay": 0.1, "bandwidth": 100.0, "frame_skip": 10}),
)


def _best(fn, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def _actions(env: gym.Env, steps: int) -> list[np.ndarray]:
    """Random via-points for the reach task; the scripted drilling (or haptic human)
    operator's commands for a drilling task (recorded once, replayed: the env is
    deterministic)."""
    obs, _ = env.reset(seed=0)
    task = env.unwrapped
    if not hasattr(task, "drilling"):
        env.action_space.seed(0)
        return [env.action_space.sample() for _ in range(steps)]
    operator = HapticDrillingOperator(env) if task.link.haptic is not None else DrillingOperator(env)
    actions = []
    for _ in range(steps):
        actions.append(operator.act(obs))
        obs, *_ = env.step(actions[-1])
    return actions


def measure(env_id: str, kwargs: dict, controller: str, steps: int, repeats: int) -> dict[str, float]:
    env = gym.make(env_id, controller=controller, max_episode_steps=None, **kwargs)
    u = env.unwrapped
    actions = _actions(env, steps)
    for a in actions[:5]:  # warm-up: numba kernels are compiled or loaded from cache
        env.step(a)

    def run_env() -> None:
        env.reset(seed=0)
        for a in actions:
            env.step(a)

    ticks = len(actions) * u.frame_skip
    env_tick = _best(run_env, repeats) / ticks

    # Raw physics over the same states: at the start of each env step, restore the state
    # the env had there and hold the torques its controllers were sending.
    env.reset(seed=0)
    snapshots = []
    for a in actions:
        snapshots.append((u.data.qpos.copy(), u.data.qvel.copy(), u.data.ctrl.copy()))
        env.step(a)
    model = u.model
    data = mujoco.MjData(model)

    def run_raw() -> None:
        for qpos, qvel, ctrl in snapshots:
            data.qpos[:] = qpos
            data.qvel[:] = qvel
            data.ctrl[:] = ctrl
            for _ in range(u.frame_skip):
                mujoco.mj_step(model, data)

    raw_tick = _best(run_raw, repeats) / ticks

    robot, ctrl, ref = u.robot, u.controller, u.trajectory.evaluate(u.data.time)
    n_calls = 20_000

    def run_controller() -> None:
        for _ in range(n_calls):
            ctrl.compute(robot.refresh(), ref)

    def run_kernel() -> None:
        state = robot.state
        for _ in range(n_calls):
            ctrl.compute(state, ref)

    controller_per_arm = _best(run_controller, repeats) / n_calls / u.n_arms
    kernel_per_arm = _best(run_kernel, repeats) / n_calls / u.n_arms
    extra = {}
    if hasattr(u, "drilling") and u.link.haptic is None:
        env.reset(seed=0)
        for a in actions:  # stop where the bit is in its hole
            env.step(a)
            if u.drilling.engaged_hole >= 0 and u.drilling.holes[0].depth > 0.005:
                break
        u.drilling.begin_step(n_calls, u.np_random)

        def run_drilling() -> None:
            u.drilling._tick = 0
            for _ in range(n_calls):
                u.drilling.apply()

        extra["drilling_model_tick_us"] = 1e6 * _best(run_drilling, repeats) / n_calls
    env.close()
    return {
        **extra,
        "env_tick_us": 1e6 * env_tick,
        "raw_mj_step_us": 1e6 * raw_tick,
        "env_over_raw": env_tick / raw_tick,
        "real_time_factor": model.opt.timestep / env_tick,
        "controller_per_arm_tick_us": 1e6 * controller_per_arm,
        "controller_per_arm_over_raw": controller_per_arm / raw_tick,
        "kernel_per_arm_tick_us": 1e6 * kernel_per_arm,
    }


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=200, help="env steps per timing run (100 ticks each)")
    parser.add_argument("--repeats", type=int, default=3, help="timing runs; the best is kept")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"))
    args = parser.parse_args(argv)
    results = {label: {c: measure(env_id, kwargs, c, args.steps, args.repeats) for c in ("fic", "ic")} for label, env_id, kwargs in CONFIGS}
    command = f"python -m benchmarks.speed --steps {args.steps} --repeats {args.repeats}"
    path = write_json(args.out, "speed", {"results": results}, command)
    for label, per_controller in results.items():
        for controller, r in per_controller.items():
            drilling = f"; drilling model {r['drilling_model_tick_us']:.1f} us/tick" if "drilling_model_tick_us" in r else ""
            print(
                f"{label} {controller.upper()}: env {r['env_tick_us']:.1f} us/tick = {r['env_over_raw']:.2f}x raw "
                f"mj_step ({r['raw_mj_step_us']:.1f} us), {r['real_time_factor']:.0f}x real time; controller "
                f"{r['controller_per_arm_tick_us']:.1f} us/arm/tick (kernel alone {r['kernel_per_arm_tick_us']:.1f}){drilling}"
            )
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
