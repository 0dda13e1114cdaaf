"""Run under a display by ``test_person_at_device``: a person's mouse drag on the master
handle in MuJoCo's real viewer, played with xdotool, then one JSON line of what moved.

The env is DrillWood in haptic mode with the mouse device on the left arm, shown by the
overview camera. The script projects the handle's home (the left arm's tool-centre point)
into the window, double-clicks it until the viewer has selected it (the window may take a
moment to take events), presses Enter (clutch on), then Ctrl + right drags 30 px to the
left (again, until the handle has moved), and runs 1 s of simulation for the set-point to catch up.
"""

from __future__ import annotations

import json
import subprocess
import time

import gymnasium as gym
import numpy as np

import telecoop_envs  # noqa: F401 (registers the envs)
from telecoop.devices import MouseDevice
from telecoop.teleop import other_arm_operator
from telecoop_envs.teleop.haptic_coupling import HapticConfig
from telecoop_envs.teleop.master_handle import HANDLE_BODY

CAMERA = "overview"  # fixed, so the drag's pixels map to one plane for the whole drag (a session's follow camera turns)

DRAG_PX = 30


def xdotool(*args: str) -> str:
    return subprocess.run(["xdotool", *args], check=True, capture_output=True, text=True).stdout


def main() -> None:
    device = MouseDevice()
    device.connect()
    env = gym.make(
        "TeleCoop/DrillWood-v0", action_mode="haptic", haptic_config=HapticConfig(person=device), frame_skip=10,
        render_mode="human", render_camera=CAMERA,
    )  # fmt: skip
    u = env.unwrapped
    u.viewer_key_callback = device.on_key  # type: ignore[attr-defined]
    observation, _ = env.reset(seed=0)
    other = other_arm_operator(env, "left")
    layout = u.observation_layout  # type: ignore[attr-defined]

    def run(steps: int) -> None:
        nonlocal observation
        for _ in range(steps):
            observation, *_ = env.step(other.act(observation))  # render_mode="human": step redraws the viewer

    run(1)
    viewer = u._renderer._viewer  # type: ignore[attr-defined]
    window = xdotool("search", "--name", "MuJoCo").split()[0]
    width, height = (int(v) for v in xdotool("getwindowgeometry", window).split("Geometry: ")[1].split()[0].split("x"))
    camera = u.model.camera(CAMERA).id  # type: ignore[attr-defined]
    home = u.data.mocap_pos[0].copy()  # type: ignore[attr-defined]
    in_camera = u.data.cam_xmat[camera].reshape(3, 3).T @ (home - u.data.cam_xpos[camera])  # type: ignore[attr-defined]
    half_height = np.tan(np.radians(u.model.cam_fovy[camera]) / 2)  # type: ignore[attr-defined]
    x = in_camera[0] / -in_camera[2] / half_height / (width / height)
    y = in_camera[1] / -in_camera[2] / half_height
    px, py = int((x + 1) / 2 * width), int((1 - y) / 2 * height)
    handle = u.model.body(HANDLE_BODY).id  # type: ignore[attr-defined]
    for _ in range(10):
        xdotool("mousemove", "--window", window, str(px), str(py))
        run(5)
        xdotool("click", "--repeat", "2", "--delay", "80", "1")
        run(10)
        if viewer.perturb.select == handle:
            break
    selected = int(viewer.perturb.select) == handle
    xdotool("key", "--window", window, "Return")
    run(5)
    start_setpoint = layout.get(observation, "left/setpoint_pos").copy()
    for _ in range(5):  # the viewer's thread takes the events in its own time: drag again until it has
        xdotool("mousemove", "--window", window, str(px), str(py))
        xdotool("keydown", "ctrl")
        xdotool("mousedown", "3")
        run(3)
        time.sleep(0.2)
        for k in range(1, 11):
            xdotool("mousemove", "--window", window, str(px - DRAG_PX * k // 10), str(py))
            run(3)
            time.sleep(0.05)
        xdotool("mouseup", "3")
        xdotool("keyup", "ctrl")
        run(3)
        if np.any(u.data.mocap_pos[0] != home):  # type: ignore[attr-defined]
            break
    run(100)
    moved = {
        "selected": selected,
        "handle_moved_m": (u.data.mocap_pos[0] - home).tolist(),  # type: ignore[attr-defined]
        "setpoint_moved_m": (layout.get(observation, "left/setpoint_pos") - start_setpoint).tolist(),
        "grasp": bool(device.buttons.grasp),
    }
    env.close()
    print(json.dumps(moved))


if __name__ == "__main__":
    main()
