"""Speed: env time per 1 ms tick vs raw ``mj_step`` of the same compiled model, and the
controller's time per arm per tick, measured side by side in one run.

    python -m benchmarks.speed [--seconds 45] [--repeats 3] [--controllers fic ic osc] [--out results]

Every case runs the same simulated time (``--seconds``, 45 s by default), from the same
seed, so the workloads are alike: ViaPointReach with random via-points, over an ideal channel
and over the paper's 0.25 s delay (at the default 1 kHz packet rate); DrillWood with
the scripted drilling operator (approach, drill one hole, retract); DrillWood in haptic
mode with the scripted human at the master through a 0.1 s / 100 Hz channel at 100 Hz
steps (approach, clutching, drilling the same hole: 55 s at least, whatever ``--seconds``); the co-worker tasks with their
scripted operators (HumanHeldDrill and BoxLoading: grasp, lift, present, the co-worker's
drilling or loading; GuidedDrill: the pushed drilling). Each case reports what it
covered: its step rate and the share of ticks a bit touched a part. (BoxLoading's raw
replay runs the model as the episode left it, with the load in.)

- env tick: ``env.step`` wall time / ticks (paths, both controllers, physics, tick models,
  channel and master, plus the per-step observation and info), with the compiled loop
  (``tick_loop="compiled"``, where the step has no Python work per tick) and, side by side,
  with the reference loop that returns to Python every tick (``tick_loop="python"``);
- raw ``mj_step``: the same compiled model over the same states (each env step's start
  state restored, the controllers' torques of that moment held for the step's ticks, one
  ``mj_step(model, data, nstep=frame_skip)`` per step);
- the compiled ticks alone (via-point modes): the env's compiled call of a step's ticks
  over the same states (physics and every tick kernel, no per-step Python), so the env
  tick splits into the ticks and the step's Python (observation, reward, info, action
  decode, the channel's plan), given per tick;
- controller per arm: ``MujocoRobotState.refresh`` (the tool Jacobians and the arms' mass
  matrices) plus the compiled torque kernel for both arms, divided by two; and the kernel
  alone; for every controller in ``--controllers`` (FIC, IC and OSC by default); each a
  call from Python, so with its argument unboxing (inside the compiled loop a call costs
  less);
- drilling model: one tick of the drilling model alone with the bit in its hole (via-point
  DrillWood), also a call from Python, and the same inside a compiled loop;
- the tick's kernels, each alone in a compiled loop (``controllers.kernel_call.repeated``:
  what it costs inside the fused tick) on the state the case's last step left: the paths,
  the tool Jacobians (and mass matrices), both arms' controller, the tick models, the F/T
  sensors and the passivity observer. Repeating one tick's call on the same state flatters
  the kernels that warm-start from the last tick (the OSCs' inverses converge at once).

Writes ``results/speed.json``. Best of ``--repeats`` runs, to keep scheduler noise out; the
env and raw runs of a case alternate, so both see the machine in the same state.
"""

from __future__ import annotations

import argparse
import functools
import pathlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

from controllers.kernel_call import repeated
from controllers.registry import CONTROLLERS
from run_tools.results_file import write_json
from scripted_operators import CarryOperator, DrillingOperator, GuidedDrillOperator, HapticDrillingOperator
from telecoop_envs import DrillingEnv, TeleCoopEnv, unwrap


@dataclass(frozen=True)
class SpeedCase:
    """One workload: an env, its kwargs, who drives it (None: random via-points), and the
    simulated time (s) it needs at least to cover its work (``--seconds`` below that is
    raised to it)."""

    label: str
    env_id: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    operator: Callable[[gym.Env], Any] | None = None
    min_seconds: float = 0.0


CASES = (
    SpeedCase("ViaPointReach", "TeleCoop/ViaPointReach-v0"),
    SpeedCase("ViaPointReach 0.25 s", "TeleCoop/ViaPointReach-v0", {"delay": 0.25}),
    SpeedCase("DrillWood", "TeleCoop/DrillWood-v0", operator=DrillingOperator),
    SpeedCase(
        "DrillWood haptic",
        "TeleCoop/DrillWood-v0",
        {"action_mode": "haptic", "delay": 0.1, "bandwidth": 100.0, "frame_skip": 10},
        HapticDrillingOperator,
        min_seconds=55.0,  # the scripted human touches the part at 39 s and finishes the hole at 52 s (seed 0)
    ),
    SpeedCase("HumanHeldDrill", "TeleCoop/HumanHeldDrill-v0", operator=CarryOperator),
    SpeedCase("GuidedDrill", "TeleCoop/GuidedDrill-v0", operator=GuidedDrillOperator),
    SpeedCase("BoxLoading", "TeleCoop/BoxLoading-v0", operator=CarryOperator),
)


def _best(fn: Callable[[], None], repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return float(best)


def _record_actions(env: gym.Env, case: SpeedCase, steps: int) -> tuple[list[np.ndarray], float]:
    """The case's actions (recorded once, replayed: the env is deterministic) and the share
    of ticks the bit touched the part (0 without a drill)."""
    obs, _ = env.reset(seed=0)
    if case.operator is None:
        env.action_space.seed(0)
        return [env.action_space.sample() for _ in range(steps)], 0.0
    operator = case.operator(env)
    actions, contact = [], 0.0
    for _ in range(steps):
        actions.append(operator.act(obs))
        obs, _, _, _, info = env.step(actions[-1])
        contact += info["drilling"]["contact_fraction"] if "drilling" in info else 0.0
    return actions, contact / steps


def measure(case: SpeedCase, controller: str, seconds: float, repeats: int) -> dict[str, Any]:
    # max_episode_steps=-1: no time limit (None would keep the registered one)
    env = gym.make(case.env_id, controller=controller, max_episode_steps=-1, **case.kwargs)
    reference = gym.make(case.env_id, controller=controller, max_episode_steps=-1, tick_loop="python", **case.kwargs)
    u = unwrap(env, TeleCoopEnv)
    steps = int(round(max(seconds, case.min_seconds) / u.dt))
    actions, contact = _record_actions(env, case, steps)
    for e in (env, reference):  # warm-up: numba kernels are compiled or loaded from cache
        e.reset(seed=0)
        for a in actions[:5]:
            e.step(a)

    def run(e: gym.Env) -> Callable[[], None]:
        def run_env() -> None:
            e.reset(seed=0)
            for a in actions:
                e.step(a)

        return run_env

    ticks = len(actions) * u.frame_skip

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
            mujoco.mj_step(model, data, nstep=u.frame_skip)

    # the env's runs (both loops) and the raw runs alternate, so a busy spell of the
    # machine reaches all alike; the best of each is kept
    run_ticks = _compiled_ticks_alone(u, snapshots) if _ticks_run_alone(u) else None
    env_best, python_best, raw_best, ticks_best = np.inf, np.inf, np.inf, np.inf
    for _ in range(repeats):
        env_best = min(env_best, _best(run(env), 1))
        python_best = min(python_best, _best(run(reference), 1))
        raw_best = min(raw_best, _best(run_raw, 1))
        if run_ticks is not None:
            ticks_best = min(ticks_best, _best(run_ticks, 1))
    env_tick, python_tick, raw_tick = env_best / ticks, python_best / ticks, raw_best / ticks
    reference.close()
    ticks_alone = None if run_ticks is None else ticks_best / ticks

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
    extra: dict[str, Any] = {"tick_kernels_us": _tick_kernels(u, n_calls, repeats) if _ticks_run_alone(u) else None}
    if isinstance(u, DrillingEnv) and u.action_mode == "via_point":
        from_python, in_loop = _drilling_model_tick(env, u, actions, n_calls, repeats)
        extra["drilling_model_tick_us"], extra["drilling_model_in_loop_us"] = 1e6 * from_python, 1e6 * in_loop
    env.close()
    return {
        **extra,
        "simulated_s": ticks * model.opt.timestep,
        "step_rate_hz": 1.0 / u.dt,
        "bit_contact_share": contact,
        "env_tick_us": 1e6 * env_tick,
        "raw_mj_step_us": 1e6 * raw_tick,
        "compiled_ticks_us": None if ticks_alone is None else 1e6 * ticks_alone,
        "compiled_ticks_over_raw": None if ticks_alone is None else ticks_alone / raw_tick,
        "step_python_us_per_tick": None if ticks_alone is None else 1e6 * (env_tick - ticks_alone),
        "env_over_raw": env_tick / raw_tick,
        "compiled_loop": u._compiled_ticks,
        "python_loop_tick_us": 1e6 * python_tick,
        "python_loop_over_raw": python_tick / raw_tick,
        "real_time_factor": model.opt.timestep / env_tick,
        "controller_per_arm_tick_us": 1e6 * controller_per_arm,
        "controller_per_arm_over_raw": controller_per_arm / raw_tick,
        "kernel_per_arm_tick_us": 1e6 * kernel_per_arm,
    }


def _ticks_run_alone(task: TeleCoopEnv) -> bool:
    """Whether the env's tick work can run without its steps: in the via-point modes (a
    haptic master's coupling sends packets that must be read every step)."""
    return task.action_mode.startswith("via_point")


def _compiled_ticks_alone(task: TeleCoopEnv, snapshots: list[tuple[np.ndarray, np.ndarray, np.ndarray]]) -> Callable[[], None]:
    """A run of the env's compiled ticks alone (physics, paths, Jacobians, both
    controllers, tick models, F/T sensors, passivity observer; no per-step Python) over the
    raw run's states: from each step's start state, one compiled call of ``frame_skip``
    ticks, as the raw run makes one ``mj_step``. The paths and the tick models run on as
    the step before left them, so the work is alike, not the same."""
    d, dt = task.data, task.model.opt.timestep

    def run_ticks() -> None:
        ticks = task._tick_work(task.frame_skip).ticks()
        for qpos, qvel, ctrl in snapshots:
            d.qpos[:] = qpos
            d.qvel[:] = qvel
            d.ctrl[:] = ctrl
            ticks.run(task._model_address, task._data_address, task.frame_skip, False, d.time, dt, task._clock)

    return run_ticks


def _tick_kernels(task: TeleCoopEnv, n_calls: int, repeats: int) -> dict[str, float]:
    """Microseconds per call of each of the tick's kernels, alone in a compiled loop."""
    costs = {}
    for call in task._tick_work(task.frame_skip).calls:
        run = repeated(call)
        run(1)  # compiled, or loaded from the cache, before it is timed
        name = getattr(call.kernel, "py_func", call.kernel).__name__
        costs[name] = 1e6 * _best(functools.partial(run, n_calls), repeats) / n_calls
    return costs


def _drilling_model_tick(env: gym.Env, task: DrillingEnv, actions: list[np.ndarray], n_calls: int, repeats: int) -> tuple[float, float]:
    """Seconds per tick of the drilling model alone (its ``tick_call()``) with the bit in its
    hole: called from Python, and inside a compiled loop."""
    env.reset(seed=0)
    for a in actions:  # stop where the bit is in its hole
        env.step(a)
        if task.drilling.engaged_hole >= 0 and task.drilling.holes[0].depth > 0.005:
            break
    task.drilling.begin_step(n_calls, task.np_random)

    def run_drilling() -> None:
        task.drilling.begin_step(n_calls, task.np_random)
        tick = task.drilling.tick_call()
        for _ in range(n_calls):
            tick()

    def run_in_loop() -> None:
        task.drilling.begin_step(n_calls, task.np_random)
        repeated(task.drilling.tick_call())(n_calls)

    repeated(task.drilling.tick_call())(1)  # compiled before it is timed
    return _best(run_drilling, repeats) / n_calls, _best(run_in_loop, repeats) / n_calls


def main(argv: list[str] | None = None) -> dict[str, dict[str, dict[str, Any]]]:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=45.0, help="simulated time per timing run, s (raised to what a case needs)")
    parser.add_argument("--repeats", type=int, default=3, help="timing runs; the best is kept")
    parser.add_argument("--cases", nargs="+", choices=[case.label for case in CASES], metavar="LABEL",
                        help="measure only these cases (default: all): " + ", ".join(repr(case.label) for case in CASES))  # fmt: skip
    parser.add_argument("--controllers", nargs="+", default=["fic", "ic", "osc"], choices=sorted(CONTROLLERS))
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"))
    args = parser.parse_args(argv)
    if not (args.seconds > 0.0 and args.repeats >= 1):
        parser.error("--seconds must be > 0 and --repeats >= 1")
    cases = [case for case in CASES if args.cases is None or case.label in args.cases]
    results = {case.label: {c: measure(case, c, args.seconds, args.repeats) for c in args.controllers} for case in cases}
    command = f"python -m benchmarks.speed --seconds {args.seconds:g} --repeats {args.repeats} --controllers {' '.join(args.controllers)}"
    if args.cases is not None:
        command += " --cases " + " ".join(f"'{label}'" for label in args.cases)
    path = write_json(args.out, "speed", {"results": results}, command)
    for label, per_controller in results.items():
        for controller, r in per_controller.items():
            drilling = ""
            if "drilling_model_tick_us" in r:
                drilling = f"; drilling model {r['drilling_model_tick_us']:.1f} us/tick ({r['drilling_model_in_loop_us']:.2f} in the loop)"
            split = ""
            if r["compiled_ticks_us"] is not None:
                alone, per_step = r["compiled_ticks_over_raw"], r["step_python_us_per_tick"]
                split = f"the compiled ticks alone {alone:.2f}x, the step's Python {per_step:.1f} us/tick; "
            print(
                f"{label} {controller.upper()} ({r['simulated_s']:.0f} s at {r['step_rate_hz']:.0f} Hz steps, bit in contact "
                f"{100 * r['bit_contact_share']:.0f} % of ticks): env {r['env_tick_us']:.1f} us/tick = {r['env_over_raw']:.2f}x raw "
                f"mj_step ({r['raw_mj_step_us']:.1f} us; the Python loop {r['python_loop_over_raw']:.2f}x), "
                f"{r['real_time_factor']:.0f}x real time; {split}controller "
                f"{r['controller_per_arm_tick_us']:.1f} us/arm/tick (kernel alone {r['kernel_per_arm_tick_us']:.1f}){drilling}"
            )
            kernels = r["tick_kernels_us"]
            if isinstance(kernels, dict):
                print("    in the loop, us per tick: " + ", ".join(f"{name} {us:.2f}" for name, us in kernels.items()))
    print(f"wrote {path}")
    return results


if __name__ == "__main__":
    main()
