"""The operator link over a real socket: samples round-trip and only the newest is held,
bad packets are dropped and counted (a fuzzing sender), CURVE refuses a master whose key
the replica does not know, a public bind without keys is refused, and the watchdog trips
when the master process dies."""

from __future__ import annotations

import importlib.util
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

pytestmark = pytest.mark.skipif(importlib.util.find_spec("zmq") is None, reason="the teleop extra (pyzmq) is not installed")

COMMAND_SIZE, FEEDBACK_SIZE = 14, 6


def free_port() -> int:
    """An even free port whose successor is free too (the link uses port and port + 1)."""
    for _ in range(50):
        with socket.socket() as a, socket.socket() as b:
            a.bind(("127.0.0.1", 0))
            port = a.getsockname()[1]
            try:
                b.bind(("127.0.0.1", port + 1))
            except OSError:
                continue
            return int(port)
    raise RuntimeError("no free pair of ports")


def wait_for(condition: Callable[[], Any], timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return False


def endpoints(port: int, **kwargs: dict[str, Any]) -> tuple[Any, Any]:
    """A replica and a master on ``port``, each with its ``kwargs`` entry."""
    from telecoop.link import LinkEndpoint

    replica = LinkEndpoint("replica", port=port, command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE, **kwargs.get("replica", {}))
    master = LinkEndpoint("master", port=port, command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE, **kwargs.get("master", {}))
    return replica, master


def test_samples_cross_both_ways_and_the_newest_is_held() -> None:
    replica, master = endpoints(free_port())
    try:
        command = np.arange(COMMAND_SIZE, dtype=float)
        assert wait_for(lambda: (master.send(command), replica.poll())[1])
        np.testing.assert_array_equal(replica.held, command)
        assert 0.0 <= replica.age_s < 1.0 and not replica.stale
        for k in range(1, 51):  # a burst: CONFLATE keeps the newest only
            master.send(command + k)
        assert wait_for(lambda: (replica.poll(), replica.held[0] == 50.0)[1])
        np.testing.assert_array_equal(replica.held, command + 50)
        feedback = np.full(FEEDBACK_SIZE, -2.5)
        assert wait_for(lambda: (replica.send(feedback), master.poll())[1])
        np.testing.assert_array_equal(master.held, feedback)
        with pytest.raises(ValueError, match="a master sends 14 values"):
            master.send(np.zeros(3))
    finally:
        replica.close()
        master.close()


def test_a_fuzzing_sender_never_moves_the_replica() -> None:
    """Random bytes, truncated and oversized packets, the wrong kind or size, NaN, and a
    replayed old packet: each is dropped and counted; the held command stays the last
    valid one; a message over the size limit drops its sender."""
    import zmq

    from telecoop.link.packets import COMMAND, FEEDBACK, HEADER, encode

    port = free_port()
    replica, master = endpoints(port)
    fuzzer: Any = zmq.Context.instance().socket(zmq.PUSH)
    fuzzer.setsockopt(zmq.LINGER, 0)
    fuzzer.connect(f"tcp://127.0.0.1:{port}")
    rng = np.random.default_rng(0)
    try:
        valid = np.linspace(-1.0, 1.0, COMMAND_SIZE)
        assert wait_for(lambda: (master.send(valid), replica.poll())[1])
        good = encode(COMMAND, 10**6, time.time(), valid + 1.0)
        bad = [
            rng.bytes(int(rng.integers(0, 400))) for _ in range(30)
        ] + [
            good[:-1], good + b"\0", b"XXXX" + good[4:], encode(FEEDBACK, 10**6, time.time(), valid + 1.0),
            encode(COMMAND, 10**6, time.time(), np.zeros(COMMAND_SIZE + 1))[: HEADER.size + 8 * COMMAND_SIZE],
            encode(COMMAND, 10**6, time.time(), np.full(COMMAND_SIZE, np.nan)),
            encode(COMMAND, 1, time.time(), valid + 1.0),  # a replay of an old sequence number
        ]  # fmt: skip
        before = dict(replica.reader.dropped)
        for message in bad:
            fuzzer.send(message)
            time.sleep(0.002)  # CONFLATE would merge a burst; each must be judged
            replica.poll()
        np.testing.assert_array_equal(replica.held, valid)
        dropped = sum(replica.reader.dropped.values()) - sum(before.values())
        assert dropped == len(bad), replica.reader.dropped
        assert {"length", "magic", "kind", "size", "not_finite", "out_of_order"} <= set(replica.reader.dropped)
        fuzzer.send(b"\0" * (1 << 20))  # over MAX_MESSAGE_BYTES: ZeroMQ drops the peer
        time.sleep(0.05)
        replica.poll()
        np.testing.assert_array_equal(replica.held, valid)
        assert wait_for(lambda: (master.send(valid + 2.0), replica.poll())[1])  # the real master is unaffected
        np.testing.assert_array_equal(replica.held, valid + 2.0)
    finally:
        fuzzer.close(0)
        replica.close()
        master.close()


def test_curve_refuses_a_master_whose_key_the_replica_does_not_know() -> None:
    from telecoop.link import CurveKeys, make_keys

    replica_public, replica_secret = make_keys()
    known_public, known_secret = make_keys()
    stranger_public, stranger_secret = make_keys()
    port = free_port()
    replica, master = endpoints(
        port,
        replica={"keys": CurveKeys(replica_public, replica_secret, (known_public,))},
        master={"keys": CurveKeys(known_public, known_secret, (replica_public,))},
    )
    from telecoop.link import LinkEndpoint

    stranger = LinkEndpoint(
        "master", port=port, command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE,
        keys=CurveKeys(stranger_public, stranger_secret, (replica_public,)),
    )  # fmt: skip
    try:
        command = np.ones(COMMAND_SIZE)
        assert wait_for(lambda: (master.send(command), replica.poll())[1])  # the known master gets through
        time.sleep(0.05)
        replica.poll()  # what the known master sent in flight
        received = replica.received
        for _ in range(100):
            stranger.send(-command)
            time.sleep(0.005)
            replica.poll()
        np.testing.assert_array_equal(replica.held, command)
        assert replica.received == received  # nothing of the stranger's arrived
    finally:
        stranger.close()
        replica.close()
        master.close()


def test_a_link_beyond_this_machine_needs_keys() -> None:
    from telecoop.link import CurveKeys, LinkEndpoint

    with pytest.raises(ValueError, match="must be authenticated and encrypted"):
        LinkEndpoint("replica", host="0.0.0.0", command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE)
    with pytest.raises(ValueError, match="tcp://host:port"):
        LinkEndpoint.for_address("replica", "udp://127.0.0.1:1", command_size=1, feedback_size=1)
    with pytest.raises(ValueError, match="40 bytes"):
        CurveKeys(b"short", b"x" * 40, (b"y" * 40,))


MASTER_SCRIPT = """
import sys, time
import numpy as np
from telecoop.link import LinkEndpoint
master = LinkEndpoint("master", port=int(sys.argv[1]), command_size=14, feedback_size=6)
print("ready", flush=True)
while True:
    master.send(np.full(14, 3.0))
    time.sleep(0.01)
"""


def test_the_watchdog_trips_when_the_master_process_is_killed() -> None:
    from telecoop.link import LinkEndpoint

    port = free_port()
    replica = LinkEndpoint("replica", port=port, command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE, watchdog_s=0.1)
    master = subprocess.Popen([sys.executable, "-c", MASTER_SCRIPT, str(port)], stdout=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        assert master.stdout is not None and master.stdout.readline().strip() == "ready"
        assert wait_for(lambda: (replica.poll(), not replica.stale)[1], timeout=20.0)
        master.send_signal(signal.SIGKILL)
        master.wait(timeout=10)
        killed = time.monotonic()
        assert wait_for(lambda: (replica.poll(), replica.stale)[1], timeout=5.0)
        assert time.monotonic() - killed < 1.0  # tripped within the watchdog's 0.1 s plus scheduling
        np.testing.assert_array_equal(replica.held, np.full(COMMAND_SIZE, 3.0))  # the last command is held
    finally:
        master.kill()
        replica.close()
