"""Passivity of the per-axis FIC law along arbitrary error paths, and its force bound.

The error is driven along piecewise-linear paths; the compiled law (``fic_axis_update``)
sees the samples and their rate (the partial cycles at 1 kHz, the random paths with 20-120
samples per leg, the tick set by the leg's speed). The work the law's field does on
the robot is integrated exactly along the path: between two samples the field is the one
the law holds after the later sample (the phase it chose for that interval), split where
the law switches inside the interval (a zero crossing; an error passing the held
``e_max``). The fields' energies are written out in closed form in ``fic_reference``, independently
of the kernels, and every sample's kernel force is checked against them.

Work on the robot along ``e: a -> b`` under a field with energy ``U`` is ``U(a) - U(b)``:
with ``e = x_d - x`` and the target still, the robot moves by ``-de``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from fic_reference import convergence_force, divergence_force, energy, stored

from controllers.fic import CONVERGENCE, DIVERGENCE, FICAxisParams, fic_axis_update
from controllers.params import TaskSpaceGains

# Small rate dead-bands (1 mm/s, 0.01 rad/s), so that every leg of every path switches
# phases: the law's passivity does not depend on them, and the defaults' 0.25 m/s would hold
# the phase through most legs.
GAINS = TaskSpaceGains(rate_deadband=(1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2))
DT = 0.001  # s


# ----------------------------------------------------------------------- the experiment
def _run(path: np.ndarray, ticks: np.ndarray, p: FICAxisParams, axis: int, continuous: bool, passive: bool) -> tuple[float, float]:
    """Drive the law along the sampled ``path`` (from 0), ``ticks[i]`` seconds from sample i
    to i + 1; returns (net work on the robot (J), largest |force| (N or N m))."""
    e_db, r_db = GAINS.error_deadband[axis], GAINS.rate_deadband[axis]
    e_max, phase = 0.0, DIVERGENCE
    work, peak = 0.0, 0.0
    for a, b, dt in zip(path[:-1], path[1:], ticks, strict=True):
        force, new_max, new_phase = fic_axis_update(
            b, (b - a) / dt, e_max, phase, p.k_zeta, p.x_b, p.f_max, p.beta, e_db, r_db, continuous, passive
        )
        if a * b < 0.0:  # crossed zero: the old field up to 0, a new divergence after
            work += energy(a, e_max, phase, p, continuous, passive) - energy(0.0, e_max, phase, p, continuous, passive)
            work += stored(0.0, p) - stored(b, p)
        elif phase == CONVERGENCE and new_phase == DIVERGENCE and abs(b) > abs(e_max) >= abs(a):  # passed e_max
            work += energy(a, e_max, phase, p, continuous, passive) - energy(e_max, e_max, phase, p, continuous, passive)
            work += stored(e_max, p) - stored(b, p)
        else:  # the field the law chose for this interval
            work += energy(a, new_max, new_phase, p, continuous, passive) - energy(b, new_max, new_phase, p, continuous, passive)
        expected = divergence_force(b, p) if new_phase == DIVERGENCE else convergence_force(b, new_max, p, continuous, passive)
        assert math.isclose(force, expected, rel_tol=1e-9, abs_tol=1e-12), (a, b, force, expected)
        e_max, phase, peak = new_max, new_phase, max(peak, abs(force))
    return work, peak


def _sampled(waypoints: list[float], speeds: list[float], samples_per_leg: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """A piecewise-linear path through ``waypoints`` at the given speeds: the samples and
    the time (s) from each to the next."""
    samples, ticks = [waypoints[0]], []
    for start, end, speed, n in zip(waypoints[:-1], waypoints[1:], speeds, samples_per_leg, strict=True):
        samples.extend(np.linspace(start, end, n + 1)[1:])
        ticks.extend([abs(end - start) / speed / n] * n)
    return np.array(samples), np.array(ticks)


def _cycles(hi: float, lo: float, n: int, speed: float) -> tuple[np.ndarray, np.ndarray]:
    """1 kHz samples of 0 -> hi, then n times hi -> lo -> hi, then back to 0."""
    waypoints = [0.0, hi] + [lo, hi] * n + [0.0]
    legs = list(itertools.pairwise(waypoints))
    return _sampled(waypoints, [speed] * len(legs), [max(1, round(abs(b - a) / (speed * DT))) for a, b in legs])


# ----------------------------------------------------------------------- tests
@pytest.mark.parametrize(
    ("hi", "lo", "continuous", "per_cycle"),
    [(0.20, 0.15, False, 0.18), (0.14, 0.10, False, 0.016), (0.05, 0.03, True, 0.07)],
)
def test_the_printed_law_returns_more_than_it_stored_over_partial_cycles(hi: float, lo: float, continuous: bool, per_cycle: float) -> None:
    """The finding the passive law fixes: re-entering divergence inside e_max hands back
    energy on every partial cycle (authors' translation gains, 5 cm/s)."""
    p = GAINS.axes[0]
    one, _ = _run(*_cycles(hi, lo, 1, 0.05), p, 0, continuous, passive=False)
    five, _ = _run(*_cycles(hi, lo, 5, 0.05), p, 0, continuous, passive=False)
    assert (five - one) / 4.0 == pytest.approx(per_cycle, rel=0.25)


@pytest.mark.parametrize(("hi", "lo", "continuous"), [(0.20, 0.15, False), (0.14, 0.10, False), (0.05, 0.03, True), (0.05, 0.03, False)])
def test_the_passive_law_returns_nothing_over_the_same_cycles(hi: float, lo: float, continuous: bool) -> None:
    work, peak = _run(*_cycles(hi, lo, 5, 0.05), GAINS.axes[0], 0, continuous, passive=True)
    assert work <= 1e-9
    assert peak <= GAINS.axes[0].f_max * (1.0 + 1e-12)


@pytest.mark.parametrize("continuous", [False, True])
@pytest.mark.parametrize("axis", range(6))
def test_random_closed_paths_do_no_net_work_and_respect_f_max(axis: int, continuous: bool) -> None:
    """250 random closed paths per axis and variant (3000 in all): random amplitudes up to
    5 x_b of either sign, random reversal points (including partial cycles that do not
    cross zero), random speeds; each ends at zero."""
    p = GAINS.axes[axis]
    rng = np.random.default_rng(100 * axis + int(continuous))
    worst_work, worst_force = -np.inf, 0.0
    for _ in range(250):
        n = int(rng.integers(2, 7))
        amplitudes = rng.uniform(-5.0, 5.0, size=n) * p.x_b
        if rng.random() < 0.5:  # partial cycles: shrink and grow back without crossing zero
            amplitudes = np.abs(amplitudes) * np.sign(amplitudes[0])
        waypoints = [0.0, *amplitudes.tolist(), 0.0]
        legs = len(waypoints) - 1
        speeds = (rng.uniform(0.05, 3.0, size=legs) * p.x_b).tolist()  # 2.5 mm/s - 15 cm/s for translation
        samples = rng.integers(20, 120, size=legs).tolist()
        work, peak = _run(*_sampled(waypoints, speeds, samples), p, axis, continuous, passive=True)
        worst_work, worst_force = max(worst_work, work), max(worst_force, peak)
    assert worst_work <= 1e-9
    assert worst_force <= p.f_max * (1.0 + 1e-12)


def test_release_from_rest_at_e_max_is_unchanged_below_the_saturation_of_the_switch() -> None:
    """Where the printed law is passive (a release from rest, e_max below ~8 cm) the
    passive law computes the same forces."""
    p = GAINS.axes[0]
    for e_max in (0.01, 0.03, 0.05, 0.07):
        for e in np.linspace(0.0, e_max, 7):
            args = (e, -0.1, e_max, CONVERGENCE, p.k_zeta, p.x_b, p.f_max, p.beta, 1e-3, 1e-3)
            assert fic_axis_update(*args, False, True) == fic_axis_update(*args, False, False)
            assert fic_axis_update(*args, True, True) == fic_axis_update(*args, True, False)


def test_the_law_is_an_option_and_unknown_names_raise() -> None:
    assert TaskSpaceGains().passive and not TaskSpaceGains(law="paper").passive
    with pytest.raises(ValueError, match="unknown FIC law 'tank'"):
        TaskSpaceGains(law="tank")
