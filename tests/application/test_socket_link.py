"""The operator link over a real socket: samples round-trip and only the newest is held,
bad packets are dropped and counted (a fuzzing sender), CURVE refuses a master whose key
the replica does not know, a public bind without keys is refused, and the watchdog trips
when the master process dies."""

from __future__ import annotations

import importlib.util
import os
import pathlib
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from loopback import free_port

pytestmark = [
    pytest.mark.network,
    pytest.mark.skipif(importlib.util.find_spec("zmq") is None, reason="the teleop extra (pyzmq) is not installed"),
]

COMMAND_SIZE, FEEDBACK_SIZE = 14, 6


def wait_for(condition: Callable[[], Any], timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.005)
    return False


def delivered(sender: Any, receiver: Any, payload: np.ndarray) -> bool:
    """Send ``payload`` once and take in what ``receiver`` has: whether it got something new."""
    sender.send(payload)
    return bool(receiver.poll())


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
        assert wait_for(lambda: delivered(master, replica, command))
        np.testing.assert_array_equal(replica.held, command)
        assert 0.0 <= replica.age_s < 1.0 and not replica.stale
        for k in range(1, 51):  # a burst: CONFLATE keeps the newest only
            master.send(command + k)
        assert wait_for(lambda: (replica.poll(), replica.held[0] == 50.0)[1])
        np.testing.assert_array_equal(replica.held, command + 50)
        feedback = np.full(FEEDBACK_SIZE, -2.5)
        assert wait_for(lambda: delivered(replica, master, feedback))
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
    replica, master = endpoints(port, replica={"watchdog_s": 30.0})  # the master's session stays the live one throughout
    fuzzer: Any = zmq.Context.instance().socket(zmq.PUSH)
    fuzzer.setsockopt(zmq.LINGER, 0)
    fuzzer.connect(f"tcp://127.0.0.1:{port}")
    rng = np.random.default_rng(0)
    try:
        valid = np.linspace(-1.0, 1.0, COMMAND_SIZE)
        assert wait_for(lambda: delivered(master, replica, valid))
        session = master.session_id  # the live master's: the fuzzer knows it, the worst case for the order check
        good = encode(COMMAND, session, 10**6, time.time(), valid + 1.0)
        bad = [
            rng.bytes(int(rng.integers(0, 400))) for _ in range(30)
        ] + [
            good[:-1], good + b"\0", b"XXXX" + good[4:], encode(FEEDBACK, session, 10**6, time.time(), valid + 1.0),
            encode(COMMAND, session, 10**6, time.time(), np.zeros(COMMAND_SIZE + 1))[: HEADER.size + 8 * COMMAND_SIZE],
            encode(COMMAND, session, 10**6, time.time(), np.full(COMMAND_SIZE, np.nan)),
            encode(COMMAND, session, 1, time.time(), valid + 1.0),  # a replay of an old sequence number
            encode(COMMAND, session ^ 1, 2**64 - 1, time.time(), valid + 1.0),  # another session, the highest number
        ]  # fmt: skip
        before = dict(replica.reader.dropped)
        for message in bad:  # one at a time, each judged before the next (CONFLATE would merge a burst)
            judged = sum(replica.reader.dropped.values())
            fuzzer.send(message)
            assert wait_for(lambda: (replica.poll(), sum(replica.reader.dropped.values()) > judged)[1])  # noqa: B023 (called at once)
        np.testing.assert_array_equal(replica.held, valid)
        dropped = sum(replica.reader.dropped.values()) - sum(before.values())
        assert dropped == len(bad), replica.reader.dropped
        assert {"length", "magic", "kind", "size", "not_finite", "out_of_order", "other_session"} <= set(replica.reader.dropped)
        fuzzer.send(b"\0" * (1 << 20))  # over MAX_MESSAGE_BYTES: ZeroMQ drops the peer
        time.sleep(0.05)
        replica.poll()
        np.testing.assert_array_equal(replica.held, valid)
        assert wait_for(lambda: delivered(master, replica, valid + 2.0))  # the real master is unaffected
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
        assert wait_for(lambda: delivered(master, replica, command))  # the known master gets through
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


STATION_SCRIPT = """
import sys
import numpy as np
from telecoop.devices import ScriptedDevice
from telecoop.station import run_station

def trajectory(tick):  # at rest 0.2 s, then 2 cm along +x in 1 s, the clutch closed from 0.1 s
    s = min(max((tick - 200) / 1000.0, 0.0), 1.0)
    return np.array([0.02 * s, 0.0, 0.0, 0.0, 0.0, 0.0]), tick >= 100, False

report = run_station(ScriptedDevice(trajectory), address=sys.argv[1], seconds=float(sys.argv[2]))
print("late ticks", int(report["late_ticks"]), flush=True)
"""


def station_trajectory(tick: int) -> tuple[np.ndarray, bool, bool]:
    s = min(max((tick - 200) / 1000.0, 0.0), 1.0)
    return np.array([0.02 * s, 0.0, 0.0, 0.0, 0.0, 0.0]), tick >= 100, False


def setpoints(env: Any, steps: int, paced: bool) -> np.ndarray:
    """The driven arm's set-point after each of ``steps`` steps (zero actions: the master
    drives), paced to the wall clock if ``paced``."""
    from scripted_operators.view import operator_view

    layout = operator_view(env).observation_layout
    dt = float(env.unwrapped.dt)
    out = []
    start = time.perf_counter()
    for k in range(steps):
        observation, *_ = env.step(np.zeros(env.action_space.shape or (), dtype=np.float32))
        out.append(layout.get(observation, "left/setpoint_pos").copy())
        if paced:
            time.sleep(max(0.0, start + (k + 1) * dt - time.perf_counter()))
    return np.array(out)


@pytest.mark.slow
def test_a_master_process_over_the_loopback_link_drives_the_replica_as_the_simulated_channel_does() -> None:
    """A scripted master in its own process, over the socket on this machine, with the
    simulated channel's 0.1 s / 100 Hz added at the replica, moves the replica's set-point
    as the same master does through the simulated channel alone: the final displacement
    within 1 mm (both 6 cm: the x3 mapping of 2 cm) and the path within 5 mm at every
    10 ms step. The socket adds its own latency (well under 1 ms here) and both sides run
    on the wall clock, so the replica sees the master's samples a few ms off the
    simulated channel's: that, and not the physics, is what the tolerance covers
    (measured: 0.12 mm at most along the path). When the master process ends, the
    watchdog trips and the replica holds its set-point, saying so in info."""
    import gymnasium as gym

    import telecoop_envs  # noqa: F401
    from telecoop.devices import ScriptedDevice
    from telecoop.link import LinkEndpoint
    from telecoop_envs.teleop.haptic_coupling import COMMAND_SIZE as COMMAND
    from telecoop_envs.teleop.haptic_coupling import FEEDBACK_SIZE as FEEDBACK
    from telecoop_envs.teleop.haptic_coupling import HapticConfig

    channel: dict[str, Any] = {"delay": 0.1, "bandwidth": 100.0, "frame_skip": 10}
    steps = 300  # 3 s
    device = ScriptedDevice(station_trajectory)
    device.connect()
    simulated_env = gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", haptic_config=HapticConfig(person=device), **channel)
    simulated_env.reset(seed=0)
    simulated = setpoints(simulated_env, steps, paced=False)
    simulated_env.close()

    port = free_port()
    link = LinkEndpoint("replica", port=port, command_size=COMMAND, feedback_size=FEEDBACK, watchdog_s=0.5)
    remote_env = gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", haptic_config=HapticConfig(remote=link), **channel)
    station = subprocess.Popen([sys.executable, "-c", STATION_SCRIPT, f"tcp://127.0.0.1:{port}", "4.0"], stdout=subprocess.PIPE, text=True)
    try:
        remote_env.reset(seed=0)
        # the handshake: feedback out until the master answers, then both clocks start
        assert wait_for(lambda: delivered(link, link, np.zeros(FEEDBACK)), timeout=60.0), "the master process never answered"
        remote = setpoints(remote_env, steps, paced=True)
        info_stale = remote_env.unwrapped.link.haptic.link_stale  # type: ignore[attr-defined]
        stdout, _ = station.communicate(timeout=60)
        # the master process has ended: past the watchdog the replica holds and says so
        after = setpoints(remote_env, 80, paced=True)
        _, _, _, _, info = remote_env.step(np.zeros(remote_env.action_space.shape or (), dtype=np.float32))
    finally:
        station.kill()
        remote_env.close()
        link.close()
    assert "late ticks" in stdout and not info_stale
    assert info["master"]["link_stale"]
    np.testing.assert_allclose(after[-20:] - after[-1], 0.0, atol=1e-9)  # held
    moved_simulated, moved_remote = simulated[-1] - simulated[0], remote[-1] - remote[0]
    assert moved_simulated[0] == pytest.approx(0.06, abs=2e-3)
    np.testing.assert_allclose(moved_remote, moved_simulated, atol=1e-3)
    assert np.abs(remote - simulated).max() < 5e-3


@pytest.mark.slow
def test_a_teleop_session_across_the_link_reports_the_socket_and_the_move() -> None:
    """``telecoop teleop ID --link tcp://...`` with the master in ``telecoop.station``:
    the session waits for the master, and the set-point moves the master's 2 cm x3."""
    from click.testing import CliRunner

    from telecoop.cli import main

    port = free_port()
    station = subprocess.Popen([sys.executable, "-c", STATION_SCRIPT, f"tcp://127.0.0.1:{port}", "4.0"], stdout=subprocess.PIPE, text=True)
    try:
        command = ["teleop", "TeleCoop/DrillWood-v0", "--link", f"tcp://127.0.0.1:{port}", "--seconds", "3", "--no-viewer",
                   "--delay", "0.1", "--bandwidth", "100"]  # fmt: skip
        result = CliRunner().invoke(main, command)
        station.communicate(timeout=60)
    finally:
        station.kill()
    assert result.exit_code == 0, result.output
    assert "waiting for the master" in result.output and " link " in result.output
    summary = result.output.strip().splitlines()[-1]
    moved = [float(v) for v in summary.split("set-point moved [")[1].split("]")[0].split(",")]
    assert moved[0] == pytest.approx(60.0, abs=2.0) and "3.0 s simulated" in summary


def test_a_session_whose_master_goes_silent_ends_as_link_lost_with_its_report() -> None:
    """The master process runs 2 s and exits; with ``--link-timeout 1`` the session (given
    60 s) ends about 1 s later: its report, "link lost", exit code 3."""
    from click.testing import CliRunner

    from telecoop.cli import main

    port = free_port()
    station = subprocess.Popen([sys.executable, "-c", STATION_SCRIPT, f"tcp://127.0.0.1:{port}", "2.0"], stdout=subprocess.PIPE, text=True)
    try:
        command = ["teleop", "TeleCoop/DrillWood-v1", "--link", f"tcp://127.0.0.1:{port}", "--seconds", "60", "--no-viewer",
                   "--link-timeout", "1"]  # fmt: skip
        result = CliRunner().invoke(main, command)
        station.communicate(timeout=60)
    finally:
        station.kill()
    assert result.exit_code == 3, result.output
    summary = result.output.strip().splitlines()[-1]
    assert "link lost: no packet from the master for 1." in summary
    simulated = float(summary.split(" s simulated")[0])
    assert 2.0 < simulated < 10.0  # s: it ran while the master did, and not to its 60 s


def test_key_folders_made_by_telecoop_keys_authenticate_the_link(tmp_path: pathlib.Path) -> None:
    """``telecoop keys`` writes each side's pair; with the public keys exchanged, the
    folders' keys open an encrypted link; a missing key is named."""
    import shutil as files

    from click.testing import CliRunner

    from telecoop.cli import main
    from telecoop.link import keys_from_folder

    replica_dir, master_dir = tmp_path / "replica", tmp_path / "master"
    for folder, name in ((replica_dir, "replica"), (master_dir, "master")):
        result = CliRunner().invoke(main, ["keys", str(folder), "--name", name])
        assert result.exit_code == 0, result.output
    with pytest.raises(ValueError, match="no master public keys"):
        keys_from_folder(replica_dir, "replica")
    with pytest.raises(ValueError, match=r"replica\.key: copy the replica.s public key"):
        keys_from_folder(master_dir, "master")
    files.copy(master_dir / "master.key", replica_dir)
    files.copy(replica_dir / "replica.key", master_dir)
    replica, master = endpoints(
        free_port(), replica={"keys": keys_from_folder(replica_dir, "replica")}, master={"keys": keys_from_folder(master_dir, "master")}
    )
    try:
        assert wait_for(lambda: delivered(master, replica, np.full(COMMAND_SIZE, 7.0)))
        np.testing.assert_array_equal(replica.held, 7.0)
    finally:
        replica.close()
        master.close()


def test_secret_keys_are_written_for_their_owner_alone_and_refused_when_others_can_read_them(tmp_path: pathlib.Path) -> None:
    from telecoop.link import keys_from_folder, write_key_pair

    public, secret = write_key_pair(tmp_path, "replica")
    write_key_pair(tmp_path, "master")
    assert secret.stat().st_mode & 0o777 == 0o600 and public.stat().st_mode & 0o077 == 0o044
    keys_from_folder(tmp_path, "replica")  # its own, private: accepted
    secret.chmod(0o644)
    with pytest.raises(ValueError, match=r"readable by others \(mode 644\): chmod 600"):
        keys_from_folder(tmp_path, "replica")


def test_the_ipv6_loopback_links_and_a_port_in_use_is_one_clear_error() -> None:
    from telecoop.link import LinkEndpoint

    port = free_port()
    replica = LinkEndpoint.for_address("replica", f"tcp://[::1]:{port}", command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE)
    master = LinkEndpoint.for_address("master", f"tcp://[::1]:{port}", command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE)
    try:
        assert wait_for(lambda: delivered(master, replica, np.full(COMMAND_SIZE, 2.0)))
        np.testing.assert_array_equal(replica.held, 2.0)
        with pytest.raises(ValueError, match=rf"cannot bind tcp://\[::1\]:{port}: .*in use"):
            LinkEndpoint.for_address("replica", f"tcp://[::1]:{port}", command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE)
    finally:
        replica.close()
        master.close()


def test_the_station_runs_with_a_scripted_device_and_says_in_one_line_what_is_missing() -> None:
    """``python -m telecoop.station --device scripted`` needs no hardware: with no replica
    answering it ends with one line naming the address, as a missing device's SDK does."""
    port = free_port()
    no_replica = subprocess.run(
        [sys.executable, "-m", "telecoop.station", "--device", "scripted", "--address", f"tcp://127.0.0.1:{port}",
         "--first-packet-timeout", "0.5"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert no_replica.returncode == 1 and "Traceback" not in no_replica.stderr
    assert no_replica.stderr.strip().count("\n") == 0 and f"tcp://127.0.0.1:{port}" in no_replica.stderr
    no_sdk = subprocess.run(
        [sys.executable, "-m", "telecoop.station", "--device", "forcedimension"], capture_output=True, text=True, timeout=120
    )
    assert no_sdk.returncode == 1 and "Traceback" not in no_sdk.stderr and no_sdk.stderr.strip().count("\n") == 0


def test_the_station_zeroes_the_device_and_puts_it_in_its_safe_state_when_the_replica_goes_silent() -> None:
    """The replica feeds back 2.5 N for 1 s, is quiet for 0.6 s, speaks for 0.5 s and goes
    quiet again: within the master's watchdog (0.1 s) of each silence the device is sent one
    zero wrench and put in its safe state, and nothing more until the replica is back,
    when it resumes and gets the fed-back force again."""
    import threading

    from telecoop.devices import ScriptedDevice
    from telecoop.link import LinkEndpoint
    from telecoop.station import run_station
    from telecoop_envs.teleop.haptic_coupling import COMMAND_SIZE as COMMAND
    from telecoop_envs.teleop.haptic_coupling import FEEDBACK_SIZE as FEEDBACK

    port = free_port()
    replica = LinkEndpoint("replica", port=port, command_size=COMMAND, feedback_size=FEEDBACK)
    device = ScriptedDevice()
    wrench = np.zeros(FEEDBACK)
    wrench[0] = 2.5  # N along x, as the replica's F/T sensor measured it
    station = threading.Thread(target=run_station, args=(device,), kwargs={"address": f"tcp://127.0.0.1:{port}", "seconds": 3.0})
    station.start()

    def speak(seconds: float) -> None:
        until = time.monotonic() + seconds
        while time.monotonic() < until:
            replica.send(wrench)
            replica.poll()
            time.sleep(0.002)

    try:
        speak(1.0)
        time.sleep(0.6)
        speak(0.5)
        station.join(timeout=60)
    finally:
        replica.close()
    assert [safe for _, safe in device.safe_changes] == [True, False, True]
    first_stop, back, second_stop = (tick for tick, _ in device.safe_changes)
    assert 900 < first_stop < 1400 and back - first_stop > 400 and second_stop - back > 300  # ticks of 1 ms
    forces = [float(np.linalg.norm(f[:3])) for f in device.feedback]
    assert min(forces[200:700]) > 0.1  # N: the fed-back share while the replica spoke
    assert forces[first_stop] == 0.0 and len(forces) == second_stop + 1 - (back - first_stop - 1)  # none while safe
    assert forces[-1] == 0.0 and min(forces[first_stop + 1 + 100 : first_stop + 1 + 300]) > 0.1  # back, with force


def test_sigterm_ends_a_session_with_its_report_its_exit_code_and_its_recording(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """SIGTERM (as Ctrl-C) ends ``telecoop teleop`` as its time would: the report, exit code
    130, and the recorded dataset with every finished step, its last marked truncated."""
    pytest.importorskip("minari")
    env = {**os.environ, "MINARI_DATASETS_PATH": str(tmp_path)}
    command = [sys.executable, "-m", "telecoop", "teleop", "TeleCoop/DrillWood-v1", "--device", "scripted", "--no-viewer",
               "--seconds", "120", "--dataset", "telecoop/drillwood/interrupted-v0"]  # fmt: skip
    session = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert session.stdout is not None
    try:
        for line in session.stdout:
            if line.startswith("t ") and "2.0 s" in line:  # two simulated seconds in
                break
        session.send_signal(signal.SIGTERM)
        stdout, stderr = session.communicate(timeout=120)
    finally:
        session.kill()
    assert session.returncode == 130, stderr[-2000:]
    assert "interrupted" in stdout and "recorded the session" in stdout
    import minari

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    episode = next(iter(minari.load_dataset("telecoop/drillwood/interrupted-v0").iterate_episodes()))
    assert len(episode.actions) >= 200 and episode.truncations[-1] and not episode.truncations[:-1].any()


def test_a_restarted_master_takes_over_at_once_and_a_forged_number_locks_no_one_out() -> None:
    """Sessions, not bare sequence numbers: a packet of another session with the highest
    sequence number is dropped while the master's session is live, and the master goes on;
    a new master process (a new session, its numbers from 1) takes over as soon as the old
    one has been quiet for the watchdog time (0.1 s), not after as long as the old one ran."""
    import zmq

    from telecoop.link import LinkEndpoint
    from telecoop.link.packets import COMMAND, encode

    port = free_port()
    replica, master = endpoints(port)
    forger: Any = zmq.Context.instance().socket(zmq.PUSH)
    forger.setsockopt(zmq.LINGER, 0)
    forger.connect(f"tcp://127.0.0.1:{port}")
    try:
        for _ in range(300):  # the first master runs for a while: 300 packets
            master.send(np.full(COMMAND_SIZE, 1.0))
            replica.poll()
            time.sleep(0.001)
        first = replica.session
        forger.send(encode(COMMAND, first ^ 1, 2**64 - 1, time.time(), np.full(COMMAND_SIZE, 9.0)))
        assert wait_for(lambda: (replica.poll(), replica.reader.dropped["other_session"] == 1)[1])
        assert wait_for(lambda: delivered(master, replica, np.full(COMMAND_SIZE, 2.0)))  # not locked out
        np.testing.assert_array_equal(replica.held, 2.0)
        master.close()  # the master process ends; another starts
        restarted = LinkEndpoint("master", port=port, command_size=COMMAND_SIZE, feedback_size=FEEDBACK_SIZE)
        started = time.monotonic()
        assert wait_for(lambda: delivered(restarted, replica, np.full(COMMAND_SIZE, 3.0)), timeout=5.0)
        assert time.monotonic() - started < 1.0 and replica.session not in (0, first)
        np.testing.assert_array_equal(replica.held, 3.0)
        restarted.close()
    finally:
        forger.close(0)
        replica.close()
