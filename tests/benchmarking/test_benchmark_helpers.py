"""The benchmarks' own helpers: the dead-band grid, the drilling timing read-out, the
parallel cell runner, the seed summaries and the stability sweep's gains."""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np
import pytest

from benchmarks import tdpa_energy
from benchmarks.deadband_sweep import gains
from benchmarks.drilling_pattern import run_episode
from benchmarks.drilling_runs import DrillingRecord
from benchmarks.exp1_consistency import stalled_prediction
from benchmarks.haptic_delay import summarise_seeds
from benchmarks.hold_time import TARGET_DEPTH, timing
from benchmarks.stability_boundary import stiffer
from controllers import TaskSpaceGains
from run_tools.parallel import Parallelism, map_cells
from telecoop_envs.teleop import HumanHandParams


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


CELLS = [("carton", "fic", point, 0, "via_point", {"max_episode_steps": 40}) for point in (0, 3, 5)]


def _outcomes(where: Parallelism) -> list[tuple]:
    return [dataclasses.astuple(o) for o in map_cells(run_episode, CELLS, where)]


@pytest.mark.slow
@pytest.mark.parametrize(
    "where", [Parallelism("process", 2), pytest.param(Parallelism("ray", 2), marks=pytest.mark.ray)], ids=["process", "ray"]
)
def test_parallel_backends_give_the_serial_results(where: Parallelism) -> None:
    """Three short drilling episodes (carton, three pattern points): the same outcomes
    serially, on two local processes and as Ray tasks on a local Ray of 2 CPUs (shut down
    after), in the order of the cells."""
    np.testing.assert_equal(_outcomes(where), _outcomes(Parallelism()))  # NaN == NaN here


def test_bad_parallel_settings_raise() -> None:
    with pytest.raises(ValueError, match="workers"):
        Parallelism("process", 0)
    with pytest.raises(ValueError, match="backend"):
        Parallelism("dask")
    with pytest.raises(ValueError, match="Ray address"):
        Parallelism("process", 2, "auto")


@pytest.mark.slow
def test_seed_summaries_count_divergences_and_average_the_rest() -> None:
    def run(diverged: bool, finished: bool, t: float) -> dict:
        ports = {
            f"{p}_minimum_J": -0.1 * t
            for p in ("controller_left", "reference_left", "environment_left", "hand", "master_she", "channel_master")
        }
        return {"diverged": diverged, "failure": "joint speed" if diverged else None, "finished": finished, "time_to_finish_s": t,
                "hole_error_mm": t, "hole_depth_mm": 10.0, "mean_thrust_N": 5.0, "peak_joint_speed_rad_s": 1.0,
                "late_tip_speed_mm_s": t, **ports,
                "channel_master_lowest_margin_J": -0.01 * t, "channel_replica_lowest_margin_J": 0.0,
                "channel_master_dissipated_J": 0.0, "channel_replica_dissipated_J": t,
                "channel_master_reflected_J": 0.0, "channel_replica_reflected_J": 0.5 * t}  # fmt: skip

    summary = summarise_seeds([run(False, True, 40.0), run(False, True, 50.0), run(True, False, 99.0)])
    assert (summary["runs"], summary["diverged"], summary["finished"]) == (3, 1, 2)
    assert summary["time_to_finish_s"] == pytest.approx(45.0)
    assert summary["time_to_finish_s_std"] == pytest.approx(50**0.5)  # ddof 1 over the two finished runs
    interval = summary["time_to_finish_s_interval"]
    assert interval["n"] == 2 and interval["low"] < 45.0 < interval["high"]
    assert summary["finished_rate"]["count"] == 2 and summary["finished_rate"]["n"] == 3
    assert 0.0 < summary["diverged_rate"]["low"] < 1 / 3 < summary["diverged_rate"]["high"] < 1.0
    assert summary["hand_minimum_J"] == pytest.approx(-5.0)  # the lowest of the stable runs
    assert summary["channel_master_lowest_margin_J"] == pytest.approx(-0.5)
    assert summary["channel_replica_dissipated_J"] == pytest.approx(45.0)  # the mean of the stable runs
    assert summary["channel_replica_reflected_J"] == pytest.approx(22.5)
    assert summary["failures"] == ["joint speed"]


def test_the_stalled_fic_ends_beyond_half_its_largest_error() -> None:
    """The convergence field's attractor is e_max/2: a stalled bit cannot end nearer."""
    prediction = stalled_prediction(x_b=0.05, depth=0.06, threshold=3.0)
    assert prediction["fic_final_error_mm"] > 30.0
    assert prediction["ic_final_error_mm"] == pytest.approx(30.0)  # F_th / K_zeta


def test_a_stiffer_replica_keeps_the_fic_profile_shape() -> None:
    stiff, default = stiffer(3.0).gains.axes[0], TaskSpaceGains().axes[0]
    assert stiff.k_zeta == pytest.approx(3.0 * default.k_zeta) and stiff.f_max == pytest.approx(3.0 * default.f_max)
    assert stiff.x_b == default.x_b
    stiffer(30.0)  # valid FIC axes at every step of the sweep


def test_a_hand_without_damping_is_allowed_but_not_a_negative_one() -> None:
    assert HumanHandParams(damping=0.0).damping == 0.0
    with pytest.raises(ValueError, match="damping"):
        HumanHandParams(damping=-1.0)


def test_the_tdpa_energy_trace_has_a_row_per_stored_step() -> None:
    """Two seconds of IC + TDPA-ER over 0.25 s: one row of TRACE_COLUMNS per stored step,
    the time rising, the energies finite and the refused and reflected totals never falling."""
    run = tdpa_energy.run_trace("ic+tdpa_er", 0.25, 100.0, 2.0)
    trace = np.array(run["trace"])
    assert trace.shape[1] == len(tdpa_energy.TRACE_COLUMNS) and len(trace) >= 20
    assert np.all(np.diff(trace[:, 0]) >= 0.0) and np.all(np.isfinite(trace))
    for column in ("replica_dissipated_J", "master_reflected_J"):
        assert np.all(np.diff(trace[:, tdpa_energy.TRACE_COLUMNS.index(column)]) >= 0.0)


def test_a_smoke_run_never_writes_into_the_committed_results() -> None:
    from benchmarks.fic_vs_ic import DEFAULT_RESULTS, QUICK_RESULTS, results_folder

    assert results_folder(DEFAULT_RESULTS, quick=True) == QUICK_RESULTS != DEFAULT_RESULTS
    assert results_folder(DEFAULT_RESULTS, quick=False) == DEFAULT_RESULTS
    assert results_folder(pathlib.Path("elsewhere"), quick=True) == pathlib.Path("elsewhere")
