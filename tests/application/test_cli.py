"""The ``telecoop`` command: every subcommand in a CI-sized form, and clear errors."""

from __future__ import annotations

import ctypes.util
import importlib.util
import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np
import pytest
from click.testing import CliRunner

import telecoop_envs
from telecoop.cli import main
from telecoop_envs.env_docs import env_kwargs


def test_list_shows_every_env_with_its_kwargs() -> None:
    result = CliRunner().invoke(main, ["list"])
    assert result.exit_code == 0, result.output
    for env_id in telecoop_envs.ENVIRONMENTS:
        assert env_id in result.output
    assert "    material = 'wood'" in result.output and "    controller = 'fic'" in result.output
    assert env_kwargs("TeleCoop/DrillPLA-v0")["material"] == "pla"  # the registered default wins


@pytest.mark.slow
def test_demo_runs_an_episode_and_refuses_bad_arguments() -> None:
    runner = CliRunner()
    result = runner.invoke(main, ["demo", "TeleCoop/ViaPointReach-v0", "--seed", "3"])
    assert result.exit_code == 0, result.output
    assert "return -" in result.output
    unknown = runner.invoke(main, ["demo", "TeleCoop/Nope-v0"])
    assert unknown.exit_code == 2 and "TeleCoop/Nope-v0" in unknown.output
    no_policy = runner.invoke(main, ["demo", "TeleCoop/ViaPointReach-v0", "--operator", "no-such-policy"])
    assert no_policy.exit_code == 2 and "no-such-policy" in no_policy.output
    no_camera = runner.invoke(main, ["demo", "TeleCoop/DrillWood-v0", "--video", "x.mp4", "--camera", "ceiling"])
    assert no_camera.exit_code == 2 and "workpiece" in no_camera.output  # names the scene's cameras
    assert runner.invoke(main, ["demo", "TeleCoop/DrillWood-v0", "--overlays"]).exit_code == 2  # nothing to draw on


@pytest.mark.slow
def test_evaluate_and_bench_delegate_to_their_modules(tmp_path: pathlib.Path) -> None:
    runner = CliRunner()
    args = ["--env", "TeleCoop/ViaPointReach-v0", "--operators", "scripted", "--controllers", "fic", "--delays", "0",
            "--episodes", "1", "--out", str(tmp_path), "--name", "cli"]  # fmt: skip
    result = runner.invoke(main, ["evaluate", *args])
    assert result.exit_code == 0, result.output
    assert "scripted/fic/0" in json.loads((tmp_path / "cli.json").read_text())["cells"]
    for command in (["bench", "speed", "--help"], ["train", "--help"], ["sweep", "--help"], ["compare", "--help"]):
        result = runner.invoke(main, command)
        assert result.exit_code == 0 and "usage:" in result.output, (command, result.output)
    assert runner.invoke(main, ["bench", "no_such_benchmark"]).exit_code == 2


def test_bench_lists_the_benchmarks_one_line_each() -> None:
    runner = CliRunner()
    for command in (["bench"], ["bench", "--help"]):
        result = runner.invoke(main, command)
        assert result.exit_code == 0, result.output
        lines = {line.split()[0]: line for line in result.output.splitlines()[1:] if line.strip()}
        assert {"fic_vs_ic", "fair_baselines", "speed", "stability_boundary"} <= set(lines)
        assert "main_job_cell" not in lines  # helpers are not benchmarks
        assert "Main job" in lines["fic_vs_ic"]


@pytest.mark.slow
@pytest.mark.skipif(ctypes.util.find_library("OSMesa") is None, reason="libOSMesa not installed")
@pytest.mark.skipif(importlib.util.find_spec("imageio_ffmpeg") is None, reason="the video extra is not installed")
def test_demo_writes_a_video(tmp_path: pathlib.Path) -> None:
    video = tmp_path / "demo.mp4"
    env = {**os.environ, "MUJOCO_GL": "osmesa", "PYOPENGL_PLATFORM": "osmesa"}
    command = [sys.executable, "-m", "telecoop", "demo", "TeleCoop/ViaPointReach-v0", "--video", str(video), "--max-steps", "40"]
    result = subprocess.run(command, env=env, capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    import imageio_ffmpeg

    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(video))
    assert frames == 40  # one frame per step of the 40-step episode


def test_demo_opens_the_viewer_on_a_display(display_env: dict[str, str]) -> None:
    """Under Xvfb, ``telecoop demo TeleCoop/DrillWood-v0 --viewer --overlays`` opens MuJoCo's
    viewer window and shows the scene."""
    from PIL import ImageGrab

    display = display_env["DISPLAY"]
    command = [sys.executable, "-m", "telecoop", "demo", "TeleCoop/DrillWood-v0", "--viewer", "--overlays", "--max-steps", "100"]
    demo = subprocess.Popen(command, env=display_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    # The episode runs 10 s at real-time pace once the viewer is open (opening it can
    # take a while on a loaded machine): look at the screen until the window shows.
    shown = 0.0
    deadline = time.monotonic() + 120.0
    while demo.poll() is None and time.monotonic() < deadline and shown <= 5.0:
        time.sleep(0.5)
        shown = float(np.asarray(ImageGrab.grab(xdisplay=display).convert("RGB")).std())
    _, stderr = demo.communicate(timeout=120)
    assert demo.returncode == 0, stderr[-2000:]
    assert "X Error" not in stderr, stderr[-2000:]
    assert shown > 5.0, "the screen stayed blank: no viewer window"


def test_the_env_tables_match_the_code() -> None:
    """The README's env table and the envs' doc's kwarg tables are generated (``telecoop
    docs --write``): any drift between them and the registry, signatures or docstrings
    fails here."""
    root = pathlib.Path(__file__).parents[2]
    result = CliRunner().invoke(main, ["docs", "--root", str(root)])
    assert result.exit_code == 0, result.output
