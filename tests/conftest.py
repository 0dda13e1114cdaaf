"""Shared fixtures. Tests run on the CPU.

Markers (setup.cfg): ``slow``, ``viewer`` (given here to every test that uses
:func:`display_env`), ``training``, ``network`` and ``ray``; ``make test-fast`` leaves
out all but ``ray``.

``make test`` runs the tests on one pytest-xdist worker per core (``--dist loadgroup``),
the ones that start a local Ray (``ray``) in one group, so that no two local clusters
start side by side; then the tests that pace themselves by the wall clock (``viewer``,
``network``) on their own, in one process: beside a busy worker their real-time loops
fell behind (a loopback path 15 mm off, a station silent past a 1 s link timeout).

Under CI (the ``CI`` environment variable set, as ``.ci/run`` does) a skipped test is a
failure: CI installs every optional dependency (the train extra, the OSMesa renderer), so
a skip there means an install step broke, not that a feature is absent.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Generator, Iterator

import gymnasium as gym
import pytest

import telecoop_envs


@pytest.fixture(params=sorted(telecoop_envs.ENVIRONMENTS))
def env_id(request: pytest.FixtureRequest) -> str:
    return str(request.param)


@pytest.fixture
def reach_env() -> Iterator[gym.Env]:
    env = gym.make("TeleCoop/ViaPointReach-v0")
    yield env
    env.close()


@pytest.fixture
def display_env() -> Iterator[dict[str, str]]:
    """A virtual X display (Xvfb) for the viewer tests: the environment to run a viewer
    under it (``DISPLAY``, ``MUJOCO_GL=glfw``); skipped where Xvfb is not installed."""
    if shutil.which("Xvfb") is None:
        pytest.skip("Xvfb not installed")
    # -displayfd: the server picks a free display and writes its number once it is ready
    server = subprocess.Popen(["Xvfb", "-displayfd", "1", "-screen", "0", "800x600x24"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    try:
        assert server.stdout is not None
        display = f":{server.stdout.readline().decode().strip()}"
        yield {**os.environ, "DISPLAY": display, "MUJOCO_GL": "glfw"}
    finally:
        server.terminate()
        server.wait(timeout=10)


WORKER_GROUPS = {"ray": "ray"}  # marker -> pytest-xdist group


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """A test that uses the virtual display (:func:`display_env`) is a viewer test; a test
    with a marker of :data:`WORKER_GROUPS` runs in that marker's pytest-xdist group."""
    for item in items:
        if "display_env" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.viewer)
        groups = {group for marker, group in WORKER_GROUPS.items() if item.get_closest_marker(marker) is not None}
        if groups:
            (group,) = groups  # a test in two groups could run beside either
            item.add_marker(pytest.mark.xdist_group(group))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Generator[None, None, None]:
    outcome = yield
    report = outcome.get_result()  # type: ignore[attr-defined]
    if report.skipped and os.environ.get("CI") and not hasattr(report, "wasxfail"):
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        report.outcome = "failed"
        report.longrepr = f"skipped under CI, where every dependency is installed: {reason}"
