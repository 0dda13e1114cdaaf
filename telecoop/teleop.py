"""A person's teleoperation session: a person at a device drives one arm of an env in
haptic mode, in real time.

    telecoop teleop TeleCoop/DrillWood-v0 --device keyboard|mouse|spacemouse|forcedimension|haply|scripted
        [--arm left] [--delay S --bandwidth HZ --loss P] [--controller fic] [--seconds 60] [--no-viewer]

The device (:mod:`telecoop.devices`) takes the simulated hand's and master's place
(``HapticConfig(person=device)``); the other arm follows its scripted haptic operator
where the task has one (the drilling tasks' pad arm) and otherwise holds its set-point.
The viewer shows the replica with the F/T (red) and commanded-force (blue) arrows, and a
status line in the terminal gives, once per simulated second, the master state's measured
age at the replica and the wrench's at the master (the channel's delay as it is, not as
configured) and the lowest TDPA margins on each side.

Real time: each env step is paced to the wall clock; a step that ends late is counted,
and the run's report says how many did and by how much (the simulation falls behind when
a step takes longer to compute than it simulates).

A session ends, with its report and its recording kept (the last step marked truncated
when cut short), on each of these (:data:`EXIT_CODES`, the command's exit code):
its time up or its episode over (0), Q in the viewer (:data:`QUIT_KEY`: "quit", 0), the
viewer's window closed (0), the simulation diverged (2), no packet from the master
process for ``link_timeout`` s ("link lost", 3), Ctrl-C or SIGTERM ("interrupted", 130).
"""

from __future__ import annotations

import contextlib
import signal
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from controllers.so3 import rotvec_to_matrix
from scripted_operators.haptic_drilling_operator import HapticDrillingOperator
from scripted_operators.view import operator_view
from telecoop.devices import key_help, key_rows, make_device
from telecoop_envs.core.scene import ARM_NAMES
from telecoop_envs.tasks.drilling import DrillingFacts
from telecoop_envs.teleop.haptic_coupling import FEEDBACK_SIZE, HAPTIC_ARM_ACTION_SIZE, HapticConfig
from telecoop_envs.teleop.via_point_actions import WorkspaceBounds

TICK_S = 0.001  # the simulation's tick: the rate a device is read at
STATUS_PERIOD_S = 1.0  # s of simulated time between status lines
# ticks per env step in a session: 10 ms, so the replica takes the master's samples at
# 100 Hz in real time (a longer step computes its ticks in one burst and sees the master
# as it was at the burst) and the viewer is redrawn at 100 Hz
SESSION_FRAME_SKIP = 10
# How a session ended -> the command's exit code (other endings, time up or the episode over: 0;
# an error before the session runs: 1, from the command line).
EXIT_CODES = {"diverged": 2, "link lost": 3, "interrupted": 130}
# GLFW's code of Q, typed into the viewer: ends the session. MuJoCo's viewer also toggles its
# camera frames on Q, which does no harm as the window closes.
QUIT_KEY = 81
LINK_TIMEOUT_S = 5.0  # s without a packet from the master process that ends a session


class SessionKeys:
    """The viewer's key presses during a session: :data:`QUIT_KEY` asks the session to end
    (:attr:`quit_requested`); every other key goes to the person's device (``on_key``, the
    keyboard's and the mouse's), if it has one."""

    def __init__(self, person: Any) -> None:
        self._forward = getattr(person, "on_key", None)
        self.quit_requested = False

    def on_key(self, keycode: int) -> None:
        if keycode == QUIT_KEY:
            self.quit_requested = True
        elif self._forward is not None:
            self._forward(keycode)


class HoldOtherArm:
    """The via-point block of the haptic action that holds the other arm at its set-point,
    or at the nearest one a via-point action can ask for: an arm that starts outside its
    workspace box (BoxLoading's right arm) moves into it first, along the
    via-point path at its speed limits."""

    def __init__(self, env: gym.Env, master_arm: str) -> None:
        view = operator_view(env)
        self._layout, self._map = view.observation_layout, view.action_map
        self._others = [(arm, view.nominal_rotations[i]) for i, arm in enumerate(ARM_NAMES) if arm != master_arm]

    def act(self, observation: np.ndarray) -> np.ndarray:
        get = self._layout.get
        position = np.stack([get(observation, f"{arm}/setpoint_pos") for arm, _ in self._others])
        rotation = np.stack([rotvec_to_matrix(get(observation, f"{arm}/setpoint_rot")) @ nominal for arm, nominal in self._others])
        via = self._map.encode(position, rotation, np.full(len(self._others), -1.0))
        return np.concatenate([np.zeros(HAPTIC_ARM_ACTION_SIZE), via]).astype(np.float32)


def other_arm_operator(env: gym.Env, master_arm: str) -> Any:
    """The drilling tasks' scripted haptic operator (its pad arm), else :class:`HoldOtherArm`."""
    if isinstance(operator_view(env).task, DrillingFacts) and master_arm == "left":
        return HapticDrillingOperator(env)
    return HoldOtherArm(env, master_arm)


@dataclass
class TeleopReport:
    """What a session measured: its length, how far the simulation fell behind the wall
    clock, and the channel as measured (times in s, the TDPA margins in J)."""

    steps: int
    simulated_s: float
    wall_s: float
    late_steps: int
    largest_lag_s: float
    command_age_s: float
    feedback_age_s: float
    lowest_master_margin: float
    lowest_replica_margin: float
    setpoint_moved_m: np.ndarray  # (3,) the driven arm's set-point, end minus start, world frame
    outcome: str

    @property
    def exit_code(self) -> int:
        """The session's exit code (:data:`EXIT_CODES`): 0 when it ran its time, its
        episode ended or the person closed the viewer, 2 on a divergence, 130 when it was
        interrupted (Ctrl-C, SIGTERM)."""
        return EXIT_CODES.get(self.outcome.split(":")[0], 0)

    def summary(self) -> str:
        return (
            f"{self.simulated_s:.1f} s simulated in {self.wall_s:.1f} s; {self.late_steps} of {self.steps} steps late "
            f"(largest lag {1e3 * self.largest_lag_s:.0f} ms); measured delay: command {1e3 * self.command_age_s:.0f} ms, "
            f"feedback {1e3 * self.feedback_age_s:.0f} ms; lowest TDPA margin master {self.lowest_master_margin:.3g} J, "
            f"replica {self.lowest_replica_margin:.3g} J; set-point moved "
            f"[{', '.join(f'{1e3 * v:.0f}' for v in self.setpoint_moved_m)}] mm; {self.outcome}"
        )


@contextlib.contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """Inside: SIGTERM interrupts the session as Ctrl-C does (in the main thread; elsewhere
    nothing changes)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


LIMIT_TOLERANCE = 1e-3  # m: a set-point this close to its box's face cannot move further out


def directions_at_limit(setpoint: np.ndarray, workspace: WorkspaceBounds) -> list[str]:
    """The world directions (``+x``...) in which ``setpoint`` sits at its box's face, so a
    command that way moves nothing until it has moved away."""
    low, high = np.asarray(workspace.low), np.asarray(workspace.high)
    return [
        f"{sign}{axis}"
        for i, axis in enumerate("xyz")
        for sign, at in (("-", setpoint[i] - low[i]), ("+", high[i] - setpoint[i]))
        if at < LIMIT_TOLERANCE
    ]


def _viewer_keys(device: str | None) -> tuple[str, str]:
    """The keys a session's viewer shows in its corner, as its two columns (the keys, what
    they do): the device's table (:func:`telecoop.devices.key_rows`) and Q."""
    rows = [] if device is None else key_rows(device)
    if not any(keys == "Q" for keys, _ in rows):
        rows.append(("Q", "end the session"))
    return "\n".join(keys for keys, _ in rows), "\n".join(action for _, action in rows)


def _ended_by_person_or_link(env: gym.Env, keys: SessionKeys, endpoint: Any, link_timeout: float) -> str | None:
    """How the person or the link ends the session after this step ("quit", "viewer
    closed", "link lost: ..."), or None while it goes on."""
    if keys.quit_requested:
        return "quit"
    if env.unwrapped.viewer_closed:  # type: ignore[attr-defined]
        return "viewer closed"
    if endpoint is not None and endpoint.quiet_s > link_timeout:
        return f"link lost: no packet from the master for {endpoint.quiet_s:.1f} s"
    return None


def _margins(info: dict[str, Any]) -> tuple[float, float]:
    """The channel's passivity margins now (J), the lowest of each side's ports."""
    ports = info["master"]["channel_ports"]
    return float(min(ports["master"]["margin_J"])), float(min(ports["replica"]["margin_J"]))


def _session_master(
    device: str | None, link: str | None, device_kwargs: dict[str, Any] | None, keys: str | None = None
) -> tuple[HapticConfig, Any, Any]:
    """The haptic config of a session, its device (or None) and its link (or None): a
    person at ``device`` here, or a master process at the other end of ``link``."""
    if (device is None) == (link is None):
        raise ValueError("a session has a device here or a master across a link: give exactly one")
    if link is not None:
        from telecoop.link import LinkEndpoint, keys_from_folder
        from telecoop_envs.teleop.haptic_coupling import COMMAND_SIZE

        curve = None if keys is None else keys_from_folder(keys, "replica")
        endpoint = LinkEndpoint.for_address("replica", link, command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE, keys=curve)
        return HapticConfig(remote=endpoint), None, endpoint
    assert device is not None
    kwargs = dict(device_kwargs or {})
    if device in ("keyboard", "mouse", "spacemouse", "scripted"):
        kwargs.setdefault("dt", TICK_S)
    person = make_device(device, **kwargs)
    return HapticConfig(person=person), person, None


def _session_recorder(dataset: str, env_id: str, simulated: dict[str, Any], max_steps: int) -> Any:
    """The session's dataset recorder; its env is the session's with the simulated master."""
    from learned_operators.datasets import DatasetRecorder

    return DatasetRecorder(dataset, env_id, simulated, max_steps)


def _with_master_action(action: np.ndarray, info: dict[str, Any]) -> np.ndarray:
    """The step's ``action`` with the driven arm's block (ignored by the env: the person
    drives it) replaced by the master's equivalent action at the step's end: the simulated
    hand's target that would hold the master where the person held it, against its motors
    (``info["master"]["equivalent_action"]``). Replayed in the env with the simulated hand,
    the recording follows the person's path through the hand's dynamics."""
    recorded = np.array(action, dtype=np.float32)
    if not info["diverged"]:  # a diverged step's is NaN (the dataset flags the step; its action is moot)
        recorded[:HAPTIC_ARM_ACTION_SIZE] = info["master"]["equivalent_action"]
    return recorded


def _session_description(env_id: str, device: str | None, simulated: dict[str, Any]) -> str:
    source = f"a person at the {device} device" if device is not None else "a master process across a socket link"
    return (
        f"{env_id} in haptic mode driven by {source} ({simulated}); the driven arm's actions are the master's equivalent "
        "actions: the simulated hand's target that holds the master where the person held it"
    )


def _await_master(link: Any, status: Callable[[str], None], timeout: float = 120.0) -> None:
    """Send feedback until the master process answers (both clocks then start together)."""
    status("waiting for the master (python -m telecoop.station ...)")
    deadline = time.monotonic() + timeout
    while True:
        link.send(np.zeros(FEEDBACK_SIZE))
        if link.poll():
            return
        if time.monotonic() > deadline:
            raise TimeoutError(f"no master connected within {timeout:g} s")
        time.sleep(TICK_S)


def run_teleop(
    env_id: str,
    *,
    device: str | None = None,
    link: str | None = None,
    keys: str | None = None,
    arm: str = "left",
    controller: str = "fic",
    delay: float = 0.0,
    bandwidth: float = 1000.0,
    loss: float = 0.0,
    passivity: str = "none",
    seconds: float = 60.0,
    viewer: bool = True,
    seed: int = 0,
    camera: str | None = None,
    dataset: str | None = None,
    device_kwargs: dict[str, Any] | None = None,
    link_timeout: float = LINK_TIMEOUT_S,
    status: Callable[[str], None] = print,
) -> TeleopReport:
    """One real-time session driving ``arm`` of ``env_id`` for at most ``seconds`` of
    simulated time (or until the episode ends): a person at ``device`` here, or a master
    process (``telecoop.station``) across the socket ``link`` (``tcp://host:port``, this
    side binds; CURVE keys from the folder ``keys``), with ``delay``, ``bandwidth`` and
    ``loss`` simulated on top. The viewer shows ``camera`` (default: ``<arm>/follow``,
    which keeps the driven tool, and the mouse's handle that starts on it, in the middle). With ``dataset``
    (a Minari dataset id) the session is recorded as one episode of it: see
    :func:`_with_master_action` for the actions it records. The ways it ends are in the
    module's docstring; ``link_timeout`` (s) is how long the master process may be silent."""
    if not seconds > 0.0:
        raise ValueError(f"seconds must be > 0, got {seconds}")
    if not link_timeout > 0.0:
        raise ValueError(f"link_timeout must be > 0 s, got {link_timeout}")
    # the env as a simulation would make it (the dataset's), and the session's additions
    simulated: dict[str, Any] = {"action_mode": "haptic", "haptic_arm": arm, "controller": controller, "frame_skip": SESSION_FRAME_SKIP,
                 "delay": delay, "bandwidth": bandwidth, "loss": loss, "passivity": passivity}  # fmt: skip
    max_steps = int(round(seconds / (SESSION_FRAME_SKIP * TICK_S)))
    recorder = None if dataset is None else _session_recorder(dataset, env_id, simulated, max_steps)
    config, person, endpoint = _session_master(device, link, device_kwargs, keys)
    env = gym.make(
        env_id, **simulated, haptic_config=config, max_episode_steps=max_steps,
        render_mode="human" if viewer else None, render_overlays=viewer,
        render_camera=camera or f"{arm}/follow",
    )  # fmt: skip
    session_keys = SessionKeys(person)
    try:
        env.unwrapped.viewer_key_callback = session_keys.on_key  # type: ignore[attr-defined]
        other = other_arm_operator(env, arm)
        observation, info = env.reset(seed=seed)
        if recorder is not None:
            recorder.reset(seed, observation, info)
        view = operator_view(env)
        layout = view.observation_layout
        start_setpoint = layout.get(observation, f"{arm}/setpoint_pos").copy()
        assert view.haptic is not None
        at_limit = directions_at_limit(start_setpoint, view.haptic.setpoint_workspace)
        if at_limit:
            status(
                f"the {arm} set-point starts at its box's limit toward {', '.join(at_limit)}: those moves do nothing until it moves away"
            )
        if device is not None and key_help(device):
            status(f"{device} keys:\n{key_help(device)}")
        status("Q in the viewer or Ctrl-C here ends the session")
        env.unwrapped.viewer_text = _viewer_keys(device)  # type: ignore[attr-defined]
        if hasattr(other, "reset"):
            other.reset()
        if endpoint is not None:
            _await_master(endpoint, status)
        dt = float(env.unwrapped.dt)  # type: ignore[attr-defined]
        steps = int(round(seconds / dt))
        late, largest_lag, outcome, done_steps = 0, 0.0, "time up", 0
        lowest = (float("inf"), float("inf"))
        start = time.perf_counter()
        with _sigterm_interrupts():
            try:
                for k in range(steps):
                    action = other.act(observation)
                    observation, reward, terminated, truncated, info = env.step(action)
                    if recorder is not None:  # the person's arm as the simulated hand would drive it
                        recorder.step(_with_master_action(action, info), observation, float(reward), terminated, truncated, info)
                    done_steps = k + 1
                    if k == 0:  # the wall clock starts after the first step: its start-up is not lag
                        start = time.perf_counter() - dt
                    margins = _margins(info)
                    lowest = (min(lowest[0], margins[0]), min(lowest[1], margins[1]))
                    lag = 0.0 if k == 0 else time.perf_counter() - (start + done_steps * dt)
                    if lag > 0.0:
                        late, largest_lag = late + 1, max(largest_lag, lag)
                    else:
                        time.sleep(-lag)
                    if k == 0 or done_steps % max(1, round(STATUS_PERIOD_S / dt)) == 0:  # from the first step on
                        master = info["master"]
                        status(
                            f"t {done_steps * dt:6.1f} s  delay: command {1e3 * master['command_age_s']:4.0f} ms, "
                            f"feedback {1e3 * master['feedback_age_s']:4.0f} ms, round trip "
                            f"{1e3 * (master['command_age_s'] + master['feedback_age_s']):4.0f} ms  "
                            f"TDPA margin: master {margins[0]:.3g} J, "
                            f"replica {margins[1]:.3g} J  clutch {'on' if master['grasp_pressed'] else 'off'}"
                            + (f"  link {1e3 * endpoint.age_s:.1f} ms{' STALE' if endpoint.stale else ''}" if endpoint is not None else "")
                            + (f"  behind by {1e3 * lag:.0f} ms" if lag > 0.0 else "")
                        )
                    ended = _ended_by_person_or_link(env, session_keys, endpoint, link_timeout)
                    if ended is not None:
                        outcome = ended
                        if recorder is not None:
                            recorder.truncate()
                        break
                    if terminated or truncated:
                        outcome = (
                            f"diverged: {info['failure']}"
                            if info["diverged"]
                            else info["failure"] or ("success" if info["is_success"] else "episode over")
                        )
                        break
            except KeyboardInterrupt:  # Ctrl-C or SIGTERM: the steps done so far stand
                outcome = "interrupted"
                if recorder is not None:
                    recorder.truncate()
        wall = time.perf_counter() - start
        if recorder is not None:
            recorder.save(f"person-{device}" if device is not None else "remote-master", _session_description(env_id, device, simulated))
            status(f"recorded the session as the dataset {dataset}")
        master = info["master"]
        return TeleopReport(
            steps=done_steps, simulated_s=done_steps * dt, wall_s=wall, late_steps=late, largest_lag_s=largest_lag,
            command_age_s=float(master["command_age_s"]), feedback_age_s=float(master["feedback_age_s"]),
            lowest_master_margin=lowest[0], lowest_replica_margin=lowest[1],
            setpoint_moved_m=layout.get(observation, f"{arm}/setpoint_pos") - start_setpoint, outcome=str(outcome),
        )  # fmt: skip
    finally:
        env.close()
        if recorder is not None:
            recorder.close()
        for end in (person, endpoint):
            if end is not None:
                end.close()
