"""Passivity of the per-axis FIC law along arbitrary error paths, and its force bound.

The error is driven along sampled paths, and the law is integrated as the 1 kHz loop runs
it (zero-order hold): at each sample the compiled law (``fic_axis_update``) reads the
error and its rate over the last interval, and the port's force, the law's plus the
task-space damping's, is held until the next sample. Every sample's kernel force is also
checked against the fields written out in closed form in ``fic_reference``, independently
of the kernels.

Work on the robot: with ``e = x_d - x`` and the target still, the robot moves by ``-de``,
so a held force ``F`` does ``-F (e_next - e)``; the damping's force on the robot is ``-D
xdot = D de/dt``. Passive from rest means the running work never rises above zero, at any
sample, not only at the path's end. A held spring alone is not passive: it does ``K de^2/2``
more work per interval than the continuous one (Colgate and Schenkel 1997); the damping
dissipates ``D de^2/dt`` per interval, so the port is passive while ``D > K dt/2`` on the
law's steepest slope (3.1 kN/m at ``x_b`` on translation: 1.6 N s/m against the authors'
2.5; 0.14 N m s/rad against 1.25 on rotation).
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from fic_reference import convergence_force, divergence_force
from kernels_for_tests import held_port_work

from controllers.fic import CONVERGENCE, DIVERGENCE, FICAxisParams, fic_axis_update
from controllers.params import TaskSpaceGains

# Small rate dead-bands (1 mm/s, 0.01 rad/s), so that every leg of every path switches
# phases; the defaults' 0.25 m/s holds the phase through most translational legs.
GAINS = TaskSpaceGains(rate_deadband=(1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2))
DT = 0.001  # s, the loop's tick


# ----------------------------------------------------------------------- the experiment
def _run(path: np.ndarray, p: FICAxisParams, axis: int, continuous: bool, passive: bool) -> tuple[float, float, float]:
    """Drive the law along ``path`` (1 kHz samples from rest at 0) with the force held over
    each tick; returns (the law's net work on the robot (J), the port's highest running
    work with the authors' damping (J), the law's largest |force| (N or N m))."""
    e_db, r_db, damping = GAINS.error_deadband[axis], GAINS.rate_deadband[axis], GAINS.damping[axis]
    e_max, phase = 0.0, DIVERGENCE
    field_work, port_work, highest, peak = 0.0, 0.0, 0.0, 0.0
    previous = 0.0
    for e, following in itertools.pairwise(path):
        rate = (e - previous) / DT
        force, e_max, phase = fic_axis_update(e, rate, e_max, phase, p.k_zeta, p.x_b, p.f_max, p.beta, e_db, r_db, continuous, passive)
        expected = divergence_force(e, p) if phase == DIVERGENCE else convergence_force(e, e_max, p, continuous, passive)
        assert math.isclose(force, expected, rel_tol=1e-9, abs_tol=1e-12), (e, force, expected)
        field_work -= force * (following - e)
        port_work -= (force + damping * rate) * (following - e)
        highest, peak, previous = max(highest, port_work), max(peak, abs(force)), e
    return field_work, highest, peak


def _sampled(waypoints: list[float], speeds: list[float]) -> np.ndarray:
    """1 kHz samples of a piecewise-linear path through ``waypoints`` at ``speeds``."""
    samples = [np.array([waypoints[0]])]
    for start, end, speed in zip(waypoints[:-1], waypoints[1:], speeds, strict=True):
        n = max(1, round(abs(end - start) / (speed * DT)))
        samples.append(np.linspace(start, end, n + 1)[1:])
    return np.concatenate(samples)


def _cycles(hi: float, lo: float, n: int, speed: float) -> np.ndarray:
    """1 kHz samples of 0 -> hi, then n times hi -> lo -> hi, then back to 0."""
    waypoints = [0.0, hi] + [lo, hi] * n + [0.0]
    return _sampled(waypoints, [speed] * (len(waypoints) - 1))


# ----------------------------------------------------------------------- tests
@pytest.mark.parametrize(
    ("hi", "lo", "continuous", "per_cycle"),
    [(0.20, 0.15, False, 0.18), (0.14, 0.10, False, 0.016), (0.05, 0.03, True, 0.07)],
)
def test_the_printed_law_returns_more_than_it_stored_over_partial_cycles(hi: float, lo: float, continuous: bool, per_cycle: float) -> None:
    """The finding the passive law fixes: re-entering divergence inside e_max hands back
    energy on every partial cycle (authors' translation gains, 5 cm/s)."""
    p = GAINS.axes[0]
    one, _, _ = _run(_cycles(hi, lo, 1, 0.05), p, 0, continuous, passive=False)
    five, _, _ = _run(_cycles(hi, lo, 5, 0.05), p, 0, continuous, passive=False)
    assert (five - one) / 4.0 == pytest.approx(per_cycle, rel=0.25)


@pytest.mark.parametrize(("hi", "lo", "continuous"), [(0.20, 0.15, False), (0.14, 0.10, False), (0.05, 0.03, True), (0.05, 0.03, False)])
def test_the_passive_law_returns_nothing_over_the_same_cycles(hi: float, lo: float, continuous: bool) -> None:
    _, highest, peak = _run(_cycles(hi, lo, 5, 0.05), GAINS.axes[0], 0, continuous, passive=True)
    assert highest <= 1e-9
    assert peak <= GAINS.axes[0].f_max * (1.0 + 1e-12)


def _random_closed_paths(rng: np.random.Generator, p: FICAxisParams, count: int) -> list[np.ndarray]:
    """Random amplitudes up to 5 x_b of either sign, random reversal points (half of the
    paths with partial cycles that shrink and grow back without crossing zero), random
    speeds of 0.2-3 x_b per second; each from rest at 0 and back to 0, at 1 kHz."""
    paths = []
    for _ in range(count):
        n = int(rng.integers(2, 7))
        amplitudes = rng.uniform(-5.0, 5.0, size=n) * p.x_b
        if rng.random() < 0.5:
            amplitudes = np.abs(amplitudes) * np.sign(amplitudes[0])
        waypoints = [0.0, *amplitudes.tolist(), 0.0]
        paths.append(_sampled(waypoints, (rng.uniform(0.2, 3.0, size=len(waypoints) - 1) * p.x_b).tolist()))
    return paths


@pytest.mark.parametrize("deadbands", ["small", "defaults"])
@pytest.mark.parametrize("continuous", [False, True])
@pytest.mark.parametrize("axis", range(6))
def test_random_closed_paths_never_do_positive_work_and_respect_f_max(axis: int, continuous: bool, deadbands: str) -> None:
    """120 random closed paths per axis, variant and dead-bands (2880 in all), the force
    held over each 1 ms tick, with the authors' damping: the running work on the robot
    never rises above 1e-9 J, and the law's force stays within F_max. (The continuous
    variant as published, its stiffness not capped by the account, reached +1.37 J about x
    and +0.03 J on translation, with the defaults' dead-bands.)"""
    gains = GAINS if deadbands == "small" else TaskSpaceGains()
    p = gains.axes[axis]
    rng = np.random.default_rng(100 * axis + int(continuous))
    worst, worst_force = -np.inf, 0.0
    for path in _random_closed_paths(rng, p, 120):
        _, highest, peak = held_port_work(
            path, DT, p.k_zeta, p.x_b, p.f_max, p.beta, gains.error_deadband[axis], gains.rate_deadband[axis],
            gains.damping[axis], continuous, True,
        )  # fmt: skip
        worst, worst_force = max(worst, highest), max(worst_force, peak)
    assert worst <= 1e-9
    assert worst_force <= p.f_max * (1.0 + 1e-12)


def test_the_published_continuous_variant_hands_back_more_than_it_stored_before_it_brakes() -> None:
    """Why the passive law caps the continuous form's stiffness: as published, its field at
    the switch holds ``F_d(e_max) e_max / 4``, more than the divergence stored there when
    ``e_max`` is near ``x_b`` (0.219 J against 0.181 J at 5 cm), so the running work rises
    above zero on the way back before the braking takes it back; capped, it does not."""
    p = GAINS.axes[0]
    path = _cycles(0.05, 0.0, 0, 0.02)  # out to x_b and straight back, 2 cm/s
    _, uncapped, _ = _run(path, p, 0, continuous=True, passive=False)
    _, capped, _ = _run(path, p, 0, continuous=True, passive=True)
    assert uncapped > 0.02
    assert capped <= 1e-9


def test_release_from_rest_at_e_max_is_unchanged_where_the_account_covers_the_field() -> None:
    """Where the printed law is passive (a release from rest; the energy form below the
    saturation of the switch, ~8 cm; the continuous form where ``F_d(e_max) e_max <= 4
    E(e_max)``) the passive law computes the same forces; at 5 cm the continuous form is
    capped, softer than published."""
    p = GAINS.axes[0]
    for e_max in (0.01, 0.03, 0.05, 0.07):
        for e in np.linspace(0.0, e_max, 7):
            args = (e, -0.1, e_max, CONVERGENCE, p.k_zeta, p.x_b, p.f_max, p.beta, 1e-3, 1e-3)
            assert fic_axis_update(*args, False, True) == fic_axis_update(*args, False, False)
            passive, published = fic_axis_update(*args, True, True)[0], fic_axis_update(*args, True, False)[0]
            if e_max == 0.05:  # capped: softer about e_max/2
                assert abs(passive) < abs(published) or passive == published == 0.0
            else:
                assert passive == pytest.approx(published, rel=1e-12, abs=1e-15)


def test_the_law_is_an_option_and_unknown_names_raise() -> None:
    assert TaskSpaceGains().passive and not TaskSpaceGains(law="paper").passive
    with pytest.raises(ValueError, match="unknown FIC law 'tank'"):
        TaskSpaceGains(law="tank")
    with pytest.raises(ValueError, match="unknown damping_on 'spring'"):
        TaskSpaceGains(damping_on="spring")
