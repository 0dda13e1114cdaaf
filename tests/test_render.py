"""Offscreen rendering (rgb_array) with OSMesa, in subprocesses: MUJOCO_GL must be set
before MuJoCo is imported. Skipped where the OSMesa library is not installed
(``apt-get install -y libosmesa6``; .ci/run installs it). The video test needs the video
extra (moviepy, which Gymnasium's RecordVideo uses)."""

from __future__ import annotations

import ctypes.util
import importlib.util
import os
import pathlib
import subprocess
import sys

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
env = RecordVideo(gym.make("TeleCoop/ViaPointReach-v0", render_mode="rgb_array", render_width=160, render_height=128,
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
env = gym.make("TeleCoop/ViaPointReach-v0", render_mode="rgb_array", render_width=64, render_height=48)
env.reset(seed=0)
env.render()
print("rendered, not closed")
"""

needs_osmesa = pytest.mark.skipif(ctypes.util.find_library("OSMesa") is None, reason="libOSMesa not installed")
OSMESA = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}


def _run(script: str, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", script, *args], env=OSMESA, capture_output=True, text=True, timeout=300)


@needs_osmesa
def test_rgb_array_render_of_every_env_shows_its_scene_moving() -> None:
    result = _run(SCRIPT)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "rendered" in result.stdout


@needs_osmesa
@pytest.mark.skipif(importlib.util.find_spec("moviepy") is None, reason="the video extra is not installed")
def test_record_video_writes_one_frame_per_step(tmp_path: pathlib.Path) -> None:
    result = _run(VIDEO_SCRIPT, str(tmp_path))
    assert result.returncode == 0, result.stderr[-2000:]
    assert "recorded" in result.stdout


@needs_osmesa
def test_an_env_left_open_exits_without_a_traceback() -> None:
    result = _run(UNCLOSED_SCRIPT)
    assert result.returncode == 0 and "rendered" in result.stdout
    assert result.stderr == "", result.stderr[-2000:]
