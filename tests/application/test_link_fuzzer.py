"""A bounded, seeded fuzzer on the loopback link (a few seconds), and the behaviours an
audit of plausible one-line bugs found unpinned: a replayed packet with the same sequence
number, one NaN among finite values, a link that never received a packet, each dropped or
reported as it must be."""

from __future__ import annotations

import importlib.util
import time
from typing import Any

import numpy as np
import pytest
from loopback import free_port

pytestmark = [
    pytest.mark.network,
    pytest.mark.skipif(importlib.util.find_spec("zmq") is None, reason="the teleop extra (pyzmq) is not installed"),
]


def test_a_replay_with_the_same_sequence_and_one_nan_among_finite_values_are_dropped() -> None:
    from telecoop.link.packets import COMMAND, PacketReader, encode

    reader = PacketReader(COMMAND, 3)
    first = encode(COMMAND, 7, 5, 1.0, np.array([1.0, 2.0, 3.0]))
    assert reader.accept(first, now=0.0) is not None
    assert reader.accept(first, now=0.001) is None and reader.dropped["out_of_order"] == 1  # the same sequence again
    assert reader.accept(encode(COMMAND, 7, 6, 1.0, np.array([1.0, np.nan, 3.0])), now=0.002) is None
    assert reader.dropped["not_finite"] == 1
    assert reader.accept(encode(COMMAND, 8, 10**9, 1.0, np.zeros(3)), now=0.05) is None  # another session, live one: dropped
    taken = reader.accept(encode(COMMAND, 8, 1, 1.0, np.zeros(3)), now=0.2)  # the live one quiet past takeover_s: taken over
    assert taken is not None and reader.session == 8 and reader.sessions == 2


def test_a_link_that_never_received_a_packet_is_stale_from_the_start() -> None:
    from telecoop.link import LinkEndpoint

    replica = LinkEndpoint("replica", port=free_port(), command_size=3, feedback_size=2)
    try:
        assert replica.stale and replica.received == 0 and replica.session == 0
    finally:
        replica.close()


def test_a_seeded_fuzzer_never_moves_the_replica_beyond_what_the_real_master_commands() -> None:
    """Through a real socket into a haptic env: the real master holds its handle still
    with the clutch on; a fuzzer (seed 0) sends 600 bad packets among its samples: random
    bytes, the wrong kind or size, non-finite values, replays, other sessions with huge
    sequence numbers, and in-session commands out of range with the clutch on and off.
    The set-point never moves and every bad packet is dropped or counted."""
    import gymnasium as gym
    import zmq

    import telecoop_envs  # noqa: F401
    import telecoop_envs.teleop.haptic_tick as ht
    from telecoop.link import LinkEndpoint
    from telecoop.link.packets import COMMAND, FEEDBACK, encode
    from telecoop_envs import unwrap
    from telecoop_envs.env import TeleCoopEnv
    from telecoop_envs.teleop.haptic_coupling import HapticConfig

    rng = np.random.default_rng(0)
    port = free_port()
    link = LinkEndpoint("replica", port=port, command_size=ht.COMMAND_SIZE, feedback_size=ht.FEEDBACK_SIZE, watchdog_s=60.0)
    env = gym.make("TeleCoop/DrillWood-v1", action_mode="haptic", frame_skip=10, haptic_config=HapticConfig(remote=link))
    task = unwrap(env, TeleCoopEnv)
    fuzzer: Any = zmq.Context.instance().socket(zmq.PUSH)
    fuzzer.setsockopt(zmq.LINGER, 0)
    fuzzer.connect(f"tcp://127.0.0.1:{port}")
    session, sequence = int(rng.integers(1, 2**63)), 0
    held = np.zeros(ht.COMMAND_SIZE)
    held[ht.CMD_TOOL] = -1.0

    def real(pressed: bool) -> bytes:
        nonlocal sequence
        sequence += 1
        held[ht.CMD_PRESSED] = 1.0 if pressed else 0.0
        return encode(COMMAND, session, sequence, time.time(), held)

    def bad() -> bytes:
        nonlocal sequence
        out_of_range = held.copy()
        out_of_range[ht.CMD_PRESSED] = float(rng.integers(0, 2))  # the clutch on or off
        kind = int(rng.integers(0, 8))
        if kind == 0:
            return rng.bytes(int(rng.integers(0, 300)))
        if kind == 1:
            return encode(FEEDBACK, session, sequence + 1, time.time(), held)  # the wrong direction
        if kind == 2:
            noisy = out_of_range.copy()
            noisy[int(rng.integers(0, ht.COMMAND_SIZE))] = float(rng.choice([np.nan, np.inf, -np.inf]))
            return encode(COMMAND, session, sequence + 1, time.time(), noisy)
        if kind == 3:
            return encode(COMMAND, session, max(1, sequence - int(rng.integers(0, 5))), time.time(), held)  # a replay
        if kind == 4:
            return encode(COMMAND, session ^ int(rng.integers(1, 2**32)), 2**64 - 1, time.time(), out_of_range)
        sequence += 1
        if kind == 5:
            out_of_range[ht.CMD_POSE + int(rng.integers(0, 3))] = float(rng.choice([-1, 1])) * rng.uniform(0.1, 10.0)
        elif kind == 6:
            out_of_range[ht.CMD_VELOCITY + int(rng.integers(0, 3))] = rng.uniform(5.1, 1e6)
        else:
            out_of_range[ht.CMD_ENERGY + int(rng.integers(0, ht.COMMAND_SIZE - ht.CMD_ENERGY))] = float(rng.choice([-1.0, 1e300]))
        return encode(COMMAND, session, sequence, time.time(), out_of_range)

    try:
        env.reset(seed=0)
        action = np.zeros(env.action_space.shape or ())
        for pressed in [False] * 20 + [True] * 20:  # released, then the clutch on at the centre
            fuzzer.send(real(pressed))
            time.sleep(0.002)
            env.step(action)
        start = task.link.setpoint(0)[0].copy()
        for _ in range(600):
            fuzzer.send(bad())
            time.sleep(0.0005)
            env.step(action)
            fuzzer.send(real(True))
            time.sleep(0.0005)
        for _ in range(30):
            fuzzer.send(real(True))
            _, _, _, _, info = env.step(action)
        moved = task.link.setpoint(0)[0] - start
    finally:
        fuzzer.close(0)
        env.close()
        link.close()
    assert not info["diverged"]
    np.testing.assert_allclose(moved, 0.0, atol=1e-9)
    counted = sum(link.reader.dropped.values()) + info["master"]["link_out_of_range"]
    assert counted > 300, (link.reader.dropped, info["master"]["link_out_of_range"])
    assert {"length", "kind", "not_finite", "out_of_order", "other_session"} <= set(link.reader.dropped)
    assert info["master"]["link_out_of_range"] > 50
