"""A remote master's command is checked on arrival as a local device's reading is bounded:
out of range (pose beyond the device's workspace, a hand speed no person reaches, a grasp
or tool value that is neither, a channel energy that is negative or absurd) it is dropped
and counted whatever the clutch says, and the replica keeps following the last command in
range (issue 41: a 0.2 m pose had driven the tool at 1.06 m/s, a 1.0 m pose diverged)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401
import telecoop_envs.teleop.haptic_tick as ht
from telecoop_envs import unwrap
from telecoop_envs.env import TeleCoopEnv
from telecoop_envs.teleop.command_bounds import CommandBounds
from telecoop_envs.teleop.haptic_coupling import HapticConfig
from telecoop_envs.teleop.haptic_master import HapticDeviceParams


def command(pose: tuple[float, ...] = (0.0,) * 6, pressed: bool = False, energy: float = 0.0, speed: float = 0.0) -> np.ndarray:
    payload = np.zeros(ht.COMMAND_SIZE)
    payload[ht.CMD_POSE : ht.CMD_POSE + 6] = pose
    payload[ht.CMD_VELOCITY] = speed
    payload[ht.CMD_PRESSED] = 1.0 if pressed else 0.0
    payload[ht.CMD_TOOL] = -1.0
    payload[ht.CMD_ENERGY :] = energy
    return payload


class QueuedRemote:
    """A remote master in this process: each poll takes the next queued command (the
    link's own checks, well-formed and finite, are :mod:`telecoop.link.packets`')."""

    def __init__(self) -> None:
        self.held = np.zeros(ht.COMMAND_SIZE)
        self.queue: list[np.ndarray] = []
        self.session_id = 1  # a new value: another master process took over

    @property
    def session(self) -> int:
        return self.session_id

    @property
    def stale(self) -> bool:
        return False

    def poll(self) -> bool:
        if not self.queue:
            return False
        self.held[:] = self.queue.pop(0)
        return True

    def send(self, payload: np.ndarray) -> None:
        pass


@pytest.mark.parametrize(
    ("payload", "reason"),
    [
        (command(pose=(0.2, 0, 0, 0, 0, 0)), "pose"),
        (command(pose=(0, 0, 0, 0, 0, np.nan)), "pose"),
        (command(speed=6.0), "velocity"),
        (command(energy=1e300), "energy"),
        (command(energy=-1.0), "energy"),
    ],
)
def test_each_out_of_range_value_is_named(payload: np.ndarray, reason: str) -> None:
    bounds = CommandBounds.for_device(HapticDeviceParams())
    assert bounds.violation(payload) == reason
    assert bounds.violation(command(pose=(0.09, -0.09, 0.06, 2.0, 1.2, -1.7), pressed=True, energy=10.0, speed=2.0)) is None
    grasp = command()
    grasp[ht.CMD_PRESSED] = 0.5
    assert bounds.violation(grasp) == "grasp"


class RemoteSession:
    """A haptic DrillWood driven by a :class:`QueuedRemote`: each :meth:`run` plays its
    commands (one per tick), then 0.3 s more so the set-point settles on what was accepted."""

    def __init__(self) -> None:
        self.remote = QueuedRemote()
        self.env = gym.make("TeleCoop/DrillWood-v1", action_mode="haptic", frame_skip=10, haptic_config=HapticConfig(remote=self.remote))
        self.task = unwrap(self.env, TeleCoopEnv)
        self.env.reset(seed=0)
        self.action = np.zeros(self.env.action_space.shape or ())
        self.info: dict[str, Any] = {}

    def run(self, payloads: list[np.ndarray]) -> np.ndarray:
        """The driven arm's set-point (m, world) after ``payloads``."""
        self.remote.queue.extend(payloads)
        while self.remote.queue:
            self.env.step(self.action)
        for _ in range(30):
            _, _, _, _, self.info = self.env.step(self.action)
        return self.task.link.setpoint(0)[0].copy()


def test_the_replica_never_follows_an_out_of_range_pose_with_the_clutch_on_and_counts_it() -> None:
    session = RemoteSession()
    start = session.run([command()] * 5 + [command(pressed=True)] * 10)  # released, then clutched at the centre
    held = session.run([command(pose=(1.0, 0, 0, 0, 0, 0), pressed=True)] * 200 + [command(pose=(0.2, 0, 0, 0, 0, 0), pressed=True)] * 200)
    np.testing.assert_allclose(held, start, atol=1e-9)  # 400 commands dropped: the replica held
    assert session.info["master"]["link_out_of_range"] == 400 and not session.info["diverged"]
    moved = session.run([command(pose=(0.02 * k / 100, 0, 0, 0, 0, 0), pressed=True) for k in range(101)])  # in range: followed
    assert np.linalg.norm(moved - start) > 0.03  # m: the 2 cm master move, scaled (x3)
    session.env.close()


def test_a_new_master_moves_the_replica_only_after_a_fresh_clutch_press() -> None:
    """A restarted master process (a new session) that arrives with its clutch held and
    its handle 2 cm off does not pull the replica toward its pose; released and pressed
    again, it drives the replica."""
    session = RemoteSession()
    start = session.run([command()] * 5 + [command(pressed=True)] * 10)
    session.remote.session_id = 2  # the master process restarts, its person holding the clutch, the handle moved
    held = session.run([command(pose=(0.02 * k / 100, 0, 0, 0, 0, 0), pressed=True) for k in range(101)])
    np.testing.assert_allclose(held, start, atol=1e-9)
    released = [command(pose=(0.02 - 0.02 * k / 20, 0, 0, 0, 0, 0)) for k in range(21)]  # the handle taken back, clutch off
    moved = session.run(released + [command(pose=(0.02 * k / 100, 0, 0, 0, 0, 0), pressed=True) for k in range(101)])
    assert np.linalg.norm(moved - start) > 0.03  # m: the fresh press, then the 2 cm move (x3)
    session.env.close()
