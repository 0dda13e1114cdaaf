"""A person at a real device in the master's place: the device's pose drives the replica
through the master's mapping, the device receives ``F_M = FIC_SHE + K_A F_FB`` with eq. 5's
sign and scaling, and bad devices are refused by name. The real devices cannot run here;
the scripted device stands behind the same protocol."""

from __future__ import annotations

import importlib.util
import pathlib
import shutil
import subprocess
import sys
import time

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from scripted_operators.view import operator_view
from telecoop.devices import KeyboardDevice, ScriptedDevice, make_device
from telecoop.devices import keyboard as keys
from telecoop_envs.teleop.haptic_coupling import HapticConfig
from telecoop_envs.teleop.haptic_master import HapticDeviceParams, MasterControlParams
from telecoop_envs.teleop.person_at_device import MasterReading, PersonAtDevice

DT = 0.001


def at(pose: np.ndarray, grasp: bool = False, tool: bool = False) -> ScriptedDevice:
    device = ScriptedDevice(lambda tick: (pose, grasp, tool), dt=DT)
    device.connect()
    return device


def test_the_device_receives_the_fed_back_wrench_scaled_by_k_a() -> None:
    """At the device's centre and at rest FIC_SHE is zero, so ``F_M = K_A F_FB``: the
    replica's measured wrench, scaled by the authors' 0.5 (force) and 0.015 (torque)."""
    device = at(np.zeros(6))
    master = PersonAtDevice(device, HapticDeviceParams(), MasterControlParams(), DT)
    replica_wrench = np.array([2.0, 0.0, -4.0, 0.1, 0.0, -0.2])
    master.tick(np.zeros(6), np.zeros(6), False, replica_wrench)
    np.testing.assert_allclose(device.feedback[-1], np.array([0.5, 0.5, 0.5, 0.015, 0.015, 0.015]) * replica_wrench)
    np.testing.assert_allclose(master.feedback_wrench, device.feedback[-1])


def test_fic_she_pulls_the_handle_back_to_its_centre() -> None:
    """Displaced by 2 cm along +x with nothing fed back, the device is pushed along -x
    only (the safety and haptic-enhancement FIC of eq. 5), within the motor limits."""
    device = at(np.array([0.02, 0.0, 0.0, 0.0, 0.0, 0.0]))
    limits = HapticDeviceParams()
    master = PersonAtDevice(device, limits, MasterControlParams(), DT)
    master.tick(np.zeros(6), np.zeros(6), False, np.zeros(6))
    sent = device.feedback[-1]
    assert sent[0] < 0.0 and np.allclose(sent[1:], 0.0)
    assert abs(sent[0]) <= limits.force_limit


def test_a_person_at_a_device_drives_the_replica_and_feels_its_wrench() -> None:
    """DrillWood in haptic mode with a scripted device in the master's place: the clutch
    closes, the handle moves 2 cm along +x over 1 s, and the replica's set-point follows
    by the mapping's scale (x3: 6 cm); every step, the device was sent the master's
    ``F_M`` (its last value is the info's), and the env's action is ignored."""

    def trajectory(tick: int) -> tuple[np.ndarray, bool, bool]:
        s = min(max((tick - 200) / 1000.0, 0.0), 1.0)  # at rest for 0.2 s, then 1 s to 2 cm
        return np.array([0.02 * s, 0.0, 0.0, 0.0, 0.0, 0.0]), tick >= 100, False

    device = ScriptedDevice(trajectory, dt=DT)
    device.connect()
    env = gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", haptic_config=HapticConfig(person=device))
    layout = operator_view(env).observation_layout
    observation, _ = env.reset(seed=0)
    start = layout.get(observation, "left/setpoint_pos").copy()
    rng = np.random.default_rng(0)
    ticks_per_step = round(float(env.unwrapped.dt) / DT)  # type: ignore[attr-defined]
    steps = round(3.0 / float(env.unwrapped.dt))  # type: ignore[attr-defined]
    for _ in range(steps):  # 3 s; random actions, which the person overrides
        observation, _, terminated, truncated, info = env.step(rng.uniform(-1.0, 1.0, env.action_space.shape).astype(np.float32))
        assert not (terminated or truncated)
        np.testing.assert_allclose(device.feedback[-1], info["master"]["motor_wrench"])
    moved = layout.get(observation, "left/setpoint_pos") - start
    env.close()
    assert moved[0] == pytest.approx(0.06, abs=2e-3)
    assert np.abs(moved[1:]).max() < 2e-3
    assert len(device.feedback) == steps * ticks_per_step  # one F_M per 1 ms tick


def test_bad_devices_and_readings_are_refused_by_name() -> None:
    with pytest.raises(TypeError, match="read\\(\\) and send_feedback"):
        PersonAtDevice(object(), HapticDeviceParams(), MasterControlParams(), DT)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="pose must be 6 finite numbers"):
        MasterReading(pose=np.array([np.nan, 0, 0, 0, 0, 0]), velocity=np.zeros(6), grasp=False, tool=False)
    with pytest.raises(ValueError, match="unknown device 'joystick'"):
        make_device("joystick")


@pytest.mark.skipif(importlib.util.find_spec("forcedimension_core") is not None, reason="the Force Dimension bindings are installed")
def test_a_force_dimension_device_without_its_bindings_names_the_package() -> None:
    with pytest.raises(ImportError, match="pip install forcedimension-core"):
        make_device("forcedimension")


def test_key_presses_move_the_keyboard_handle_as_mapped() -> None:
    """Presses only (the viewer reports no releases): two Up presses set +x at two speed
    steps until End; Left then Right cancel; Page Down moves -z; Enter and Insert toggle."""
    device = KeyboardDevice(dt=0.01)
    device.connect()
    for key in (keys.KEY_UP, keys.KEY_UP, keys.KEY_LEFT, keys.KEY_RIGHT, keys.KEY_PAGE_DOWN, keys.KEY_ENTER):
        device.on_key(key)
    for _ in range(100):  # 1 s
        reading = device.read()
    np.testing.assert_allclose(reading.pose[:3], [2 * keys.SPEED_STEP, 0.0, -keys.SPEED_STEP], atol=1e-12)
    assert reading.grasp and not reading.tool
    device.on_key(keys.KEY_END)
    device.on_key(keys.KEY_INSERT)
    still = device.read()
    np.testing.assert_allclose(still.pose, reading.pose)
    np.testing.assert_allclose(still.velocity, 0.0)
    assert still.tool
    for _ in range(20):  # pressing on past the travel: the handle stops at the Sigma.7's reach
        device.on_key(keys.KEY_UP)
    for _ in range(1000):
        end = device.read()
    assert end.pose[0] == pytest.approx(keys.REACH) and end.velocity[0] == 0.0
    device.on_key(keys.KEY_HOME)
    np.testing.assert_allclose(device.read().pose, 0.0)


def test_keys_pressed_in_the_viewer_move_the_replica_set_point_as_mapped() -> None:
    """The env hands the viewer's key presses to the keyboard device: clutch on, two Up
    presses (+x at 2 cm/s), 2 s later End; the replica's set-point has moved 3 x 4 cm
    (the mapping's scale) along +x, within the time the channel's samples add."""
    device = KeyboardDevice(dt=DT)
    device.connect()
    env = gym.make("TeleCoop/DrillWood-v0", action_mode="haptic", haptic_config=HapticConfig(person=device))
    env.unwrapped.viewer_key_callback = device.on_key  # type: ignore[attr-defined]
    press = env.unwrapped._on_viewer_key  # type: ignore[attr-defined]  # what the viewer calls
    layout = operator_view(env).observation_layout
    observation, _ = env.reset(seed=0)
    start = layout.get(observation, "left/setpoint_pos").copy()
    action = np.zeros(env.action_space.shape or (), dtype=np.float32)  # ignored: the person drives the arm
    steps_per_s = round(1.0 / float(env.unwrapped.dt))  # type: ignore[attr-defined]
    for key in (keys.KEY_ENTER, keys.KEY_UP, keys.KEY_UP):
        press(key)
    for _ in range(2 * steps_per_s):
        env.step(action)
    press(keys.KEY_END)
    for _ in range(steps_per_s):
        observation, *_ = env.step(action)
    moved = layout.get(observation, "left/setpoint_pos") - start
    env.close()
    assert moved[0] == pytest.approx(3 * 2 * 2 * keys.SPEED_STEP, abs=3e-3)
    assert np.abs(moved[1:]).max() < 3e-3


def test_a_teleop_session_reports_the_measured_delay_and_its_pace() -> None:
    from click.testing import CliRunner

    from telecoop.cli import main

    command = ["teleop", "TeleCoop/DrillWood-v0", "--device", "scripted", "--seconds", "1", "--no-viewer", "--delay", "0.25",
               "--bandwidth", "100"]  # fmt: skip
    result = CliRunner().invoke(main, command)
    assert result.exit_code == 0, result.output
    summary = result.output.strip().splitlines()[-1]
    assert "1.0 s simulated" in summary and "steps late" in summary
    measured = int(summary.split("measured delay: command ")[1].split(" ms")[0])
    assert 250 <= measured <= 261  # 0.25 s plus at most one 10 ms sample of the 100 Hz channel


@pytest.mark.skipif(shutil.which("xdotool") is None, reason="xdotool not installed")
def test_keys_typed_into_the_real_viewer_drive_the_replica(display_env: dict[str, str]) -> None:
    """Under Xvfb, ``telecoop teleop --device keyboard`` opens MuJoCo's viewer; xdotool
    types Enter (clutch on) and Up twice into its window, and the replica's set-point moves
    along +x only; then Q ends the session (given 30 s) with its report."""
    env = display_env
    command = [sys.executable, "-m", "telecoop", "teleop", "TeleCoop/DrillWood-v0", "--device", "keyboard", "--seconds", "30"]
    session = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    window = ""
    deadline = time.monotonic() + 120.0
    while not window and session.poll() is None and time.monotonic() < deadline:
        time.sleep(0.5)
        found = subprocess.run(["xdotool", "search", "--name", "MuJoCo"], env=env, capture_output=True, text=True)
        window = found.stdout.split()[0] if found.stdout.split() else ""
    assert window, "no viewer window appeared"
    for key in ("Return", "Up", "Up"):
        subprocess.run(["xdotool", "key", "--window", window, key], env=env, check=True)
        time.sleep(0.1)
    time.sleep(6.0)  # wall s: the handle moves at 2 cm/s
    subprocess.run(["xdotool", "key", "--window", window, "q"], env=env, check=True)
    stdout, stderr = session.communicate(timeout=180)
    assert session.returncode == 0, stderr[-2000:]
    summary = stdout.strip().splitlines()[-1]
    assert summary.endswith("quit") and float(summary.split(" s simulated")[0]) < 25.0, summary
    moved = [float(v) for v in summary.split("set-point moved [")[1].split("]")[0].split(",")]
    assert moved[0] > 20.0 and abs(moved[1]) < 5.0 and abs(moved[2]) < 5.0, summary  # mm


def test_the_spacemouse_cap_is_read_as_the_handles_velocity() -> None:
    """Full +x deflection for 1 s moves the handle MAX_SPEED along x; a deflection inside
    the dead-zone does nothing; each button press (not hold) toggles clutch and tool."""
    from telecoop.devices import SpaceMouseDevice
    from telecoop.devices import spacemouse as sm

    states = iter([((1.0, 0.02, 0.0, 0.0, 0.0, 0.0), (1, 0))] * 100 + [((0.0,) * 6, (1, 1))] * 5 + [((0.0,) * 6, (0, 0))] * 5)
    device = SpaceMouseDevice(dt=0.01, reader=lambda: next(states))
    device.connect()
    readings = [device.read() for _ in range(110)]
    np.testing.assert_allclose(readings[99].pose[:3], [sm.MAX_SPEED, 0.0, 0.0], atol=1e-12)
    assert readings[0].grasp and readings[104].grasp  # toggled once by the first press, held since
    assert not readings[99].tool and readings[100].tool and readings[109].tool
    np.testing.assert_allclose(readings[109].velocity, 0.0)


@pytest.mark.skipif(importlib.util.find_spec("pyspacemouse") is not None, reason="pyspacemouse is installed")
def test_a_spacemouse_without_its_library_names_the_package() -> None:
    with pytest.raises(ImportError, match="pip install pyspacemouse"):
        make_device("spacemouse")


class FakeDHD:
    """The calls the Force Dimension driver makes, as forcedimension-core 1.0 documents
    them (out-parameter reads, ``ID`` last), on a device at a fixed pose."""

    def __init__(self, opens: bool = True) -> None:
        self.opens, self.closed = opens, False
        self.forces: list[tuple[list[float], list[float], float]] = []
        self.modes: list[str] = []  # "brake" at stop(), "force" at enableForce(True)

    def open(self) -> int:
        return 0 if self.opens else -1

    def errorGetLastStr(self) -> str:  # noqa: N802 (the SDK's name)
        return "no device found"

    def getPositionAndOrientationRad(self, p_out: list, o_out: list, ID: int = -1) -> int:  # noqa: N802
        p_out[:] = [0.01, -0.02, 0.03]
        o_out[:] = [0.1, 0.0, -0.1]
        return 0

    def getLinearVelocity(self, out: list, ID: int = -1) -> int:  # noqa: N802
        out[:] = [0.0, 0.1, 0.0]
        return 0

    def getAngularVelocityRad(self, out: list, ID: int = -1) -> int:  # noqa: N802
        out[:] = [0.0, 0.0, 0.5]
        return 0

    def getButton(self, index: int, ID: int = -1) -> int:  # noqa: N802
        return 1 if index == 0 else 0

    def setForceAndTorqueAndGripperForce(self, f: list, t: list, fg: float, ID: int = -1) -> int:  # noqa: N802
        self.forces.append((list(f), list(t), fg))
        return 0

    def stop(self, ID: int = -1) -> int:
        self.modes.append("brake")
        return 0

    def enableForce(self, enable: bool, ID: int = -1) -> int:  # noqa: N802
        self.modes.append("force" if enable else "no force")
        return 0

    def close(self, ID: int = -1) -> int:
        self.closed = True
        return 0


def _with_fake_sdk(monkeypatch: pytest.MonkeyPatch, dhd: FakeDHD) -> None:
    import types

    package = types.ModuleType("forcedimension_core")
    package.dhd = dhd  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "forcedimension_core", package)


def test_the_force_dimension_driver_reads_and_renders_through_the_sdk(monkeypatch: pytest.MonkeyPatch) -> None:
    dhd = FakeDHD()
    _with_fake_sdk(monkeypatch, dhd)
    device = make_device("forcedimension")
    reading = device.read()
    np.testing.assert_allclose(reading.pose, [0.01, -0.02, 0.03, 0.1, 0.0, -0.1])
    np.testing.assert_allclose(reading.velocity, [0.0, 0.1, 0.0, 0.0, 0.0, 0.5])
    assert reading.grasp and not reading.tool  # button 0 is the clutch, button 1 the tool
    device.send_feedback(np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3]))
    assert dhd.forces[-1] == ([1.0, 2.0, 3.0], [0.1, 0.2, 0.3], 0.0)
    device.close()
    assert dhd.closed and dhd.forces[-1] == ([0.0] * 3, [0.0] * 3, 0.0)  # the motors are released first


def test_the_force_dimension_safe_state_is_the_sdks_brake_mode(monkeypatch: pytest.MonkeyPatch) -> None:
    dhd = FakeDHD()
    _with_fake_sdk(monkeypatch, dhd)
    device = make_device("forcedimension")
    device.safe_stop()
    device.resume()
    assert dhd.modes == ["brake", "force"]


def test_the_haply_safe_state_holds_its_force_at_zero_until_resumed(monkeypatch: pytest.MonkeyPatch) -> None:
    made = _with_fake_haply_sdk(monkeypatch)
    device = make_device("haply")
    device.send_feedback(np.array([1.0, -2.0, 3.0, 0.0, 0.0, 0.0]))
    device.safe_stop()
    device.send_feedback(np.array([4.0, 4.0, 4.0, 0.0, 0.0, 0.0]))
    device.read()
    assert made[0].sent[-1] == [0.0, 0.0, 0.0]
    device.resume()
    device.send_feedback(np.array([4.0, 4.0, 4.0, 0.0, 0.0, 0.0]))
    device.read()
    assert made[0].sent[-1] == [4.0, 4.0, 4.0]


def test_a_force_dimension_device_that_cannot_be_opened_says_so(monkeypatch: pytest.MonkeyPatch) -> None:
    _with_fake_sdk(monkeypatch, FakeDHD(opens=False))
    with pytest.raises(RuntimeError, match="no Force Dimension device could be opened: no device found"):
        make_device("forcedimension")


class FakeInverse3:
    """The calls the Haply driver makes, as Haply's samples use them; the handle 1 cm
    off its connect position along the device's x."""

    def __init__(self, stream: object) -> None:
        self.sent: list[list[float]] = []
        self.calls = 0

    def device_wakeup_dict(self) -> dict[str, int]:
        return {"device_id": 1}

    def end_effector_force(self, forces: list[float]) -> tuple[list[float], list[float]]:
        self.sent.append(list(forces))
        self.calls += 1
        x = 0.1 if self.calls == 1 else 0.11  # the connect read, then 1 cm further
        return [x, -0.15, 0.2], [0.05, 0.0, 0.0]


def _with_fake_haply_sdk(monkeypatch: pytest.MonkeyPatch) -> list[FakeInverse3]:
    """Haply's API as a stand-in module; returns the list the devices it opens go into."""
    import types

    api = types.ModuleType("HaplyHardwareAPI")
    made: list[FakeInverse3] = []
    api.detect_inverse3s = lambda: ["/dev/ttyACM0"]  # type: ignore[attr-defined]
    api.SerialStream = lambda port: port  # type: ignore[attr-defined]

    def inverse3(stream: object) -> FakeInverse3:
        made.append(FakeInverse3(stream))
        return made[-1]

    api.Inverse3 = inverse3  # type: ignore[attr-defined]
    monkeypatch.setitem(sys.modules, "HaplyHardwareAPI", api)
    return made


def test_the_haply_driver_reads_relative_to_connect_and_sends_the_force(monkeypatch: pytest.MonkeyPatch) -> None:
    made = _with_fake_haply_sdk(monkeypatch)
    device = make_device("haply")
    device.send_feedback(np.array([1.0, -2.0, 3.0, 0.5, 0.5, 0.5]))
    reading = device.read()
    np.testing.assert_allclose(reading.pose, [0.01, 0.0, 0.0, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(reading.velocity[:3], [0.05, 0.0, 0.0])
    assert reading.grasp and not reading.tool  # no buttons: the clutch held closed
    assert made[0].sent[-1] == [1.0, -2.0, 3.0]  # the force only: the Inverse3 renders no torque
    with pytest.raises(ValueError, match="signed 3x3 permutation"):
        make_device("haply", axes=np.full((3, 3), 0.5))


@pytest.mark.slow
@pytest.mark.parametrize("env_id", ["TeleCoop/ViaPointReach-v0", "TeleCoop/BoxLoading-v0", "TeleCoop/HumanHeldDrill-v0"])
def test_the_other_arm_holds_its_set_point_in_any_task(env_id: str) -> None:
    """In a session on a task with no scripted haptic operator for the other arm, that arm
    holds its set-point, or the nearest one a via-point action can ask for where it starts
    outside its workspace box (BoxLoading's right arm: 12 cm out)."""
    from telecoop.teleop import other_arm_operator

    env = gym.make(env_id, action_mode="haptic", haptic_config=HapticConfig(person=at(np.zeros(6))), frame_skip=10)
    observation, _ = env.reset(seed=0)
    layout = operator_view(env).observation_layout
    start = layout.get(observation, "right/setpoint_pos").copy()
    other = other_arm_operator(env, "left")
    for _ in range(100):
        observation, *_ = env.step(other.act(observation))
    env.close()
    held = env.unwrapped.workspaces[1].clip(start)  # type: ignore[attr-defined]
    np.testing.assert_allclose(layout.get(observation, "right/setpoint_pos"), held, atol=1e-6)


def test_a_haply_with_turned_axes_renders_the_force_through_the_inverse_of_its_permutation(monkeypatch: pytest.MonkeyPatch) -> None:
    """With a cyclic signed permutation (its own inverse it is not) the handle's motion
    along the device's x reads as the master's y, and a master-frame force goes out in
    the device's frame: the power the device renders is the power the master asked for."""
    made = _with_fake_haply_sdk(monkeypatch)
    axes = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])  # device x -> master y, y -> -z, z -> x
    device = make_device("haply", axes=axes)
    force = np.array([1.0, -2.0, 3.0])  # N, the master's frame
    device.send_feedback(np.concatenate([force, np.zeros(3)]))
    reading = device.read()
    np.testing.assert_allclose(reading.pose[:3], [0.0, 0.01, 0.0], atol=1e-12)  # 1 cm along the device's x
    sent = np.array(made[0].sent[-1])
    np.testing.assert_allclose(sent, [-2.0, -3.0, 1.0])  # axes.T @ force, not axes @ force ([3, 1, 2])
    device_velocity = np.array([0.05, 0.0, 0.0])
    assert float(sent @ device_velocity) == pytest.approx(float(force @ reading.velocity[:3]))


def test_a_session_says_where_its_set_point_is_at_a_limit_and_shows_the_keys_from_the_start() -> None:
    """DrillWood's left set-point starts on its box's -x, +y and +z faces (measured: 3 of 6
    keyboard directions did nothing, with no word why): the session says so, lists the
    keyboard's keys, and reports status from its first step, its start-up not counted as lag."""
    from telecoop.teleop import directions_at_limit, run_teleop
    from telecoop_envs.teleop.via_point_actions import WorkspaceBounds

    lines: list[str] = []
    report = run_teleop("TeleCoop/DrillWood-v1", device="keyboard", viewer=False, seconds=0.05, status=lines.append)
    assert "toward -x, +y, +z" in lines[0] and "Page Up / Page Down" in lines[1] and "Q in the viewer" in lines[2]
    assert lines[3].startswith("t    0.0 s")
    assert "behind" not in lines[3] and report.exit_code == 0
    box = WorkspaceBounds(low=(0.0, 0.0, 0.0), high=(1.0, 1.0, 1.0))
    assert directions_at_limit(np.array([0.5, 0.0005, 1.0]), box) == ["-y", "+z"]


@pytest.mark.slow
def test_a_divergence_in_a_recorded_session_ends_it_with_its_report_and_keeps_every_step(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A session whose simulation diverges (here the detector reports one on its 20th
    call, the 19th step) ends with its report, exit code 2 and the recording of every step, the diverged
    one flagged; before 0.22.0 it ended in ``KeyError: 'master'`` and lost the recording."""
    pytest.importorskip("minari")
    import minari

    from telecoop.teleop import run_teleop
    from telecoop_envs.core.divergence import DivergenceDetector

    calls = {"n": 0}

    def diverges_at_the_20th_step(self: DivergenceDetector) -> str | None:
        calls["n"] += 1
        return "forced: a joint too fast at t = 0.200 s" if calls["n"] == 20 else None

    monkeypatch.setattr(DivergenceDetector, "reason", diverges_at_the_20th_step)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    report = run_teleop(
        "TeleCoop/DrillWood-v1",
        device="scripted",
        viewer=False,
        seconds=1.0,
        dataset="telecoop/drillwood/diverged-v0",
        status=lambda _: None,
    )
    assert report.exit_code == 2 and report.outcome.startswith("diverged: forced") and report.steps == 19
    episode = next(iter(minari.load_dataset("telecoop/drillwood/diverged-v0").iterate_episodes()))
    assert len(episode.actions) == 19 and episode.truncations[-1] and episode.infos["diverged"][-1].all()
    assert not episode.infos["diverged"][:-1].any()


def test_closing_the_viewer_ends_the_session_with_its_report(monkeypatch: pytest.MonkeyPatch) -> None:
    """The person closes the viewer's window (here the env reports it at the 10th step):
    the session ends there, with its report and exit code 0."""
    from telecoop.teleop import run_teleop
    from telecoop_envs.env import TeleCoopEnv

    steps = {"n": 0}

    def closed_at_the_10th_step(self: TeleCoopEnv) -> bool:
        steps["n"] += 1
        return steps["n"] >= 10

    monkeypatch.setattr(TeleCoopEnv, "viewer_closed", property(closed_at_the_10th_step))
    report = run_teleop("TeleCoop/DrillWood-v1", device="scripted", viewer=False, seconds=1.0, status=lambda _: None)
    assert (report.outcome, report.steps, report.exit_code) == ("viewer closed", 10, 0)
