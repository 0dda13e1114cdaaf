"""Offscreen rendering (rgb_array) with OSMesa, in a subprocess: MUJOCO_GL must be set
before MuJoCo is imported. Skipped where the OSMesa library is not installed
(``apt-get install -y libosmesa6``; .ci/run installs it)."""

from __future__ import annotations

import ctypes.util
import os
import subprocess
import sys

import pytest

SCRIPT = """
import gymnasium as gym, numpy as np, telecoop_envs
env = gym.make("TeleCoop/ViaPointReach-v0", render_mode="rgb_array", render_width=320, render_height=240)
env.reset(seed=0)
first = env.render()
env.step(np.ones(14, dtype=np.float32))
second = env.render()
env.close()
assert first.shape == (240, 320, 3) and first.dtype == np.uint8, first.shape
assert first.std() > 5.0, "blank image"
assert np.abs(first.astype(int) - second.astype(int)).sum() > 0, "the arms did not move in the image"
print("rendered")
"""


@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is None, reason="libOSMesa not installed")
def test_rgb_array_render_shows_the_scene() -> None:
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}
    result = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "rendered" in result.stdout
