"""The benchmarks' own helpers: the dead-band grid and the drilling timing read-out."""

from __future__ import annotations

import numpy as np
import pytest

from benchmarks.deadband_sweep import gains
from benchmarks.drilling_runs import DrillingRecord
from benchmarks.hold_time import TARGET_DEPTH, timing
from controllers import TaskSpaceGains


def test_the_sweep_changes_only_the_translational_dead_bands() -> None:
    swept, defaults = gains(0.01, 0.25).gains, TaskSpaceGains()
    assert swept.error_deadband == (0.01,) * 3 + defaults.error_deadband[3:]
    assert swept.rate_deadband == (0.25,) * 3 + defaults.rate_deadband[3:]
    assert swept.axes == defaults.axes and swept.damping == defaults.damping and swept.law == defaults.law


def test_time_to_depth_counts_from_the_start_of_the_descent() -> None:
    record = DrillingRecord(success=True)
    for k, (phase, depth) in enumerate([("approach", 0.0), ("approach", 0.0), ("descend", 0.0), ("hold", 0.004), ("hold", TARGET_DEPTH)]):
        record.time.append(0.1 * (k + 1))
        record.phase.append(phase)
        record.hole_depth.append(depth)
    result = timing(record)
    assert result["descent_start_s"] == pytest.approx(0.3)
    assert result["time_to_depth_s"] == pytest.approx(0.2)
    assert result["finished"] == 1.0
    record.hole_depth[-1] = 0.005
    assert np.isnan(timing(record)["time_to_depth_s"])
