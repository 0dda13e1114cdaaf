"""Offscreen rendering (rgb_array) with OSMesa, in subprocesses: MUJOCO_GL must be set
before MuJoCo is imported. Skipped where the OSMesa library is not installed
(``apt-get install -y libosmesa6``; .ci/run installs it). The video test needs the video
extra (moviepy, which Gymnasium's RecordVideo uses)."""

from __future__ import annotations

import ctypes.util
import importlib.util
import os
import pathlib
import shutil
import subprocess
import sys
import time

import pytest

SCRIPT = """
import gymnasium as gym, numpy as np, telecoop_envs
for env_id in telecoop_envs.ENVIRONMENTS:
    env = gym.make(env_id, render_mode="rgb_array", render_width=320, render_height=240)
    env.reset(seed=0)
    first = env.render()
    for _ in range(3):
        env.step(np.ones(env.action_space.shape, dtype=np.float32))
    second = env.render()
    env.close()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8, (env_id, first.shape)
    assert first.std() > 5.0, (env_id, "blank image")
    assert np.abs(first.astype(int) - second.astype(int)).sum() > 0, (env_id, "the arms did not move in the image")
print("rendered")
"""


VIDEO_SCRIPT = """
import sys, gymnasium as gym, imageio.v2 as imageio, numpy as np, telecoop_envs
from gymnasium.wrappers import RecordVideo
folder = sys.argv[1]
env = RecordVideo(gym.make("TeleCoop/ViaPointReach-v1", render_mode="rgb_array", render_width=160, render_height=128,
                           max_episode_steps=12), folder, episode_trigger=lambda episode: True, disable_logger=True)
env.reset(seed=0)
done = False
while not done:
    _, _, terminated, truncated, _ = env.step(np.zeros(14, dtype=np.float32))
    done = terminated or truncated
env.close()
import pathlib
videos = sorted(pathlib.Path(folder).glob("*.mp4"))
assert len(videos) == 1, videos
frames = imageio.get_reader(str(videos[0])).count_frames()
assert frames == 13, frames  # the reset frame and one per step
print("recorded")
"""

UNCLOSED_SCRIPT = """
import gymnasium as gym, telecoop_envs
env = gym.make("TeleCoop/ViaPointReach-v1", render_mode="rgb_array", render_width=64, render_height=48)
env.reset(seed=0)
env.render()
print("rendered, not closed")
"""

COWORKER_SCRIPT = """
import gymnasium as gym, numpy as np, telecoop_envs
from scripted_operators.registry import scripted_operator

def rollout(env_id, steps, render):
    env = gym.make(env_id, render_mode="rgb_array" if render else None, render_width=96, render_height=72)
    operator = scripted_operator(env_id, env)
    observation, _ = env.reset(seed=0)
    observations, frame = [observation], None
    for k in range(steps):
        observation, *_ = env.step(operator.act(observation))
        observations.append(observation)
        if render and (k % 8 == 0 or k == steps - 1):  # OSMesa is slow: every 8th step and the last
            frame = env.render()
    visuals = env.unwrapped.coworker_visuals()
    without = None
    if render:
        env.unwrapped.coworker_visuals = lambda: []
        without = env.render()
    env.close()
    return np.array(observations), frame, without, visuals

# the drilling person's hand, the guiding person's push, two items in the box
for env_id, steps in (("TeleCoop/HumanHeldDrill-v0", 5), ("TeleCoop/GuidedDrill-v0", 70), ("TeleCoop/BoxLoading-v0", 176)):
    drawn, frame, without, visuals = rollout(env_id, steps, True)
    plain, _, _, _ = rollout(env_id, steps, False)
    assert np.array_equal(drawn, plain), (env_id, "rendering changed the rollout")
    person = visuals[0]
    assert person.hand is not None or len(person.items) >= 2, (env_id, visuals)
    if person.hand is not None:
        assert np.linalg.norm(person.force) > 2.0, (env_id, person.force)
    assert np.abs(frame.astype(int) - without.astype(int)).sum() > 0, (env_id, "the co-worker is not in the frame")
print("co-workers drawn")
"""

needs_osmesa = pytest.mark.skipif(ctypes.util.find_library("OSMesa") is None, reason="libOSMesa not installed")
OSMESA = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}


def _run(script: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", script, *args], env=OSMESA, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
@needs_osmesa
def test_the_people_next_to_the_robots_are_drawn_and_rendering_changes_no_rollout() -> None:
    """The drilling person's hand and its force, the guiding person's hand while it
    pushes, and the loaded items as they land, are in the frame (it changes when they are
    left out), and a rollout rendered (every 8th step) is the rollout not rendered."""
    result = _run(COWORKER_SCRIPT)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "co-workers drawn" in result.stdout


@pytest.mark.slow
@needs_osmesa
def test_rgb_array_render_of_every_env_shows_its_scene_moving() -> None:
    result = _run(SCRIPT)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "rendered" in result.stdout


@pytest.mark.slow
@needs_osmesa
@pytest.mark.skipif(importlib.util.find_spec("moviepy") is None, reason="the video extra is not installed")
def test_record_video_writes_one_frame_per_step(tmp_path: pathlib.Path) -> None:
    result = _run(VIDEO_SCRIPT, str(tmp_path))
    assert result.returncode == 0, result.stderr[-2000:]
    assert "recorded" in result.stdout


@pytest.mark.slow
@needs_osmesa
def test_an_env_left_open_exits_without_a_traceback() -> None:
    result = _run(UNCLOSED_SCRIPT)
    assert result.returncode == 0 and "rendered" in result.stdout
    assert result.stderr == "", result.stderr[-2000:]


CAMERAS_SCRIPT = """
import gymnasium as gym, numpy as np, telecoop_envs
from telecoop_envs.core.rendering import camera_names
env = gym.make("TeleCoop/DrillWood-v0", render_mode="rgb_array", render_width=160, render_height=120)
names = camera_names(env.unwrapped.model)
assert {"overview", "left/tool", "right/tool", "left/follow", "right/follow", "workpiece"} <= set(names), names
env.close()
images = {}
for name in names:
    env = gym.make("TeleCoop/DrillWood-v0", render_mode="rgb_array", render_width=160, render_height=120, render_camera=name)
    env.reset(seed=0)
    images[name] = env.render()
    env.close()
    assert images[name].std() > 5.0, (name, "blank image")
assert np.abs(images["overview"].astype(int) - images["workpiece"].astype(int)).mean() > 5.0
env = gym.make("TeleCoop/DrillWood-v0", render_mode="depth_array", render_width=160, render_height=120)
env.reset(seed=0)
depth = env.render()
env.close()
assert depth.shape == (120, 160) and depth.dtype == np.float32, (depth.shape, depth.dtype)
assert np.all(np.isfinite(depth)) and depth.min() > 0.1, depth.min()
assert 0.3 < float(np.median(depth)) < 5.0, np.median(depth)  # the table and arms, m from the camera
frames = []
for overlays in (False, True):
    env = gym.make("TeleCoop/DrillWood-v0", render_mode="rgb_array", render_width=160, render_height=120, render_overlays=overlays)
    env.reset(seed=0)
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    frames.append(env.render())
    env.close()
assert np.abs(frames[0].astype(int) - frames[1].astype(int)).sum() > 0, "the overlays drew nothing"
print("cameras")
"""


@pytest.mark.slow
@needs_osmesa
def test_named_cameras_depth_and_overlays() -> None:
    result = _run(CAMERAS_SCRIPT)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "cameras" in result.stdout


def test_visual_meshes_leave_the_physics_unchanged() -> None:
    """An env built for rendering (visual meshes on the arms) steps exactly like one that
    is not; building it needs no GL context."""
    import gymnasium as gym
    import numpy as np

    import telecoop_envs  # noqa: F401

    rollouts = []
    for render_mode in (None, "rgb_array"):
        env = gym.make("TeleCoop/ViaPointReach-v0", render_mode=render_mode)
        env.reset(seed=3)
        for _ in range(5):
            observation, *_ = env.step(np.full(env.action_space.shape, 0.3, dtype=np.float32))
        rollouts.append(observation)
        env.close()
    np.testing.assert_array_equal(rollouts[0], rollouts[1])


def test_an_unknown_camera_is_refused_with_the_names() -> None:
    import gymnasium as gym

    import telecoop_envs  # noqa: F401

    with pytest.raises(ValueError, match="overview"):
        gym.make("TeleCoop/ViaPointReach-v0", render_mode="rgb_array", render_camera="ceiling")


HUMAN_UNCLOSED_SCRIPT = """
import gymnasium as gym, telecoop_envs
env = gym.make("TeleCoop/ViaPointReach-v1", render_mode="human", render_overlays=True)
env.reset(seed=0)
for _ in range(3):
    env.step(env.action_space.sample())  # render_mode="human": each step is shown
print("shown, not closed")
"""


@pytest.mark.viewer
@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="Xvfb not installed")
def test_a_viewer_left_open_exits_cleanly() -> None:
    """MuJoCo's viewer of an env that is never closed is closed at exit before GLFW is
    terminated (before 0.6.0 this crashed with a segmentation fault)."""
    display = f":{80 + os.getpid() % 9}"
    server = subprocess.Popen(["Xvfb", display, "-screen", "0", "640x480x24"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        time.sleep(1.0)
        env = {**os.environ, "DISPLAY": display, "MUJOCO_GL": "glfw"}
        result = subprocess.run([sys.executable, "-c", HUMAN_UNCLOSED_SCRIPT], env=env, capture_output=True, text=True, timeout=300)
    finally:
        server.terminate()
        server.wait(timeout=10)
    assert result.returncode == 0, (result.returncode, result.stderr[-2000:])
    assert "shown, not closed" in result.stdout


def test_the_viewer_shows_the_text_it_is_given_and_sends_it_only_when_it_changes() -> None:
    """``viewer_text`` (a session's keys) goes to MuJoCo's viewer as its two text columns,
    once per change; None clears it. A stand-in for the viewer's handle records the calls."""
    import gymnasium as gym

    from telecoop_envs.core.rendering import SceneRenderer

    env = gym.make("TeleCoop/ViaPointReach-v1")
    model, data = env.unwrapped.model, env.unwrapped.data  # type: ignore[attr-defined]
    shown: list[object] = []
    text: list[tuple[str, str] | None] = [("Q", "end the session")]

    class Viewer:
        user_scn = None

        def set_texts(self, texts: tuple[object, ...]) -> None:
            shown.append(texts[2:])

        def clear_texts(self) -> None:
            shown.append(None)

        def sync(self) -> None:
            pass

    renderer = SceneRenderer(model, data, mode="human", camera="overview", width=64, height=48, text=lambda: text[0])
    renderer._viewer = Viewer()
    renderer.render()
    renderer.render()
    text[0] = None
    renderer.render()
    assert shown == [("Q", "end the session"), None]
    renderer._viewer = None
    env.close()
