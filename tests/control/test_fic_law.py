"""The per-axis FIC law against its equations (docs/fic.md)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from controllers import fic
from controllers.fic import CONVERGENCE, DIVERGENCE, FICAxisParams, fic_axis_update
from controllers.params import TaskSpaceGains

TRANSLATION = FICAxisParams(k_zeta=100.0, x_b=0.05, f_max=17.5)
ROTATION = FICAxisParams(k_zeta=5.0, x_b=0.785, f_max=20.0)


@pytest.mark.parametrize("p", [TRANSLATION, ROTATION])
def test_divergence_force_matches_formula(p: FICAxisParams) -> None:
    beta = math.log(p.f_max / p.x_b - p.k_zeta) / p.x_b**2
    assert p.beta == pytest.approx(beta)
    e = np.linspace(-3 * p.x_b, 3 * p.x_b, 2001)
    inside = np.abs(e) <= p.x_b
    expected = np.empty_like(e)
    expected[inside] = (p.k_zeta + np.exp(beta * e[inside] ** 2)) * e[inside]
    expected[~inside] = (p.k_zeta + p.f_max / np.abs(e[~inside]) - p.k_zeta) * e[~inside]
    np.testing.assert_allclose(fic.divergence_force(e, p), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(fic.divergence_stiffness(e[e != 0], p) * e[e != 0], expected[e != 0], rtol=1e-12)


@pytest.mark.parametrize("p", [TRANSLATION, ROTATION])
def test_saturation_and_continuity_at_x_b(p: FICAxisParams) -> None:
    beyond = np.array([1.0001, 1.5, 4.0, 100.0]) * p.x_b
    np.testing.assert_allclose(fic.divergence_force(beyond, p), p.f_max)
    np.testing.assert_allclose(fic.divergence_force(-beyond, p), -p.f_max)
    below = fic.divergence_force(p.x_b * (1 - 1e-9), p)
    above = fic.divergence_force(p.x_b * (1 + 1e-9), p)
    assert below == pytest.approx(p.f_max, rel=1e-6)
    assert above == pytest.approx(below, rel=1e-6)
    # The force is monotone: the field never weakens as the error grows.
    e = np.linspace(0, 2 * p.x_b, 5001)
    assert np.all(np.diff(fic.divergence_force(e, p)) >= -1e-12)


def test_design_numbers_3cm_and_near_x_b() -> None:
    """The authors' design point: a 3 cm error gives ~3 N for IC and FIC; FIC reaches 15-17.5 N near x_b."""
    assert fic.divergence_force(0.03, TRANSLATION) == pytest.approx(3.22, abs=0.05)
    assert fic.divergence_force(0.049, TRANSLATION) >= 14.5
    assert fic.divergence_force(TRANSLATION.x_b, TRANSLATION) == pytest.approx(17.5)


@pytest.mark.parametrize("p", [TRANSLATION, ROTATION])
@pytest.mark.parametrize("scale", [0.2, 0.7, 1.0, 1.8, 5.0])
def test_convergence_stiffness_matches_numerical_integral(p: FICAxisParams, scale: float) -> None:
    e_max = scale * p.x_b
    s = np.linspace(0.0, e_max, 200_001)
    integrand = fic.divergence_stiffness(np.maximum(s, 1e-15), p) * s
    integral = float(np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(s)))
    assert fic.stored_energy(e_max, p) == pytest.approx(integral, rel=1e-7)
    assert fic.convergence_stiffness(e_max, p) == pytest.approx(4.0 / e_max**2 * integral, rel=1e-7)
    assert fic.convergence_stiffness(-e_max, p) == pytest.approx(fic.convergence_stiffness(e_max, p))


def test_convergence_force_variants() -> None:
    p, e_max = TRANSLATION, 0.04
    k_conv = fic.convergence_stiffness(e_max, p)
    assert fic.convergence_force(0.01, e_max, p) == pytest.approx(k_conv * (0.01 - e_max / 2))
    f_switch = fic.divergence_force(e_max, p)
    assert fic.convergence_force(e_max, e_max, p, "continuous") == pytest.approx(f_switch)
    assert fic.convergence_force(0.01, e_max, p, "continuous") == pytest.approx(f_switch / e_max * (0.02 - e_max))
    with pytest.raises(ValueError, match="unknown FIC convergence variant"):
        fic.convergence_force(0.01, e_max, p, "bogus")


def _release_from(e0: float, p: FICAxisParams, continuous: bool, mass: float = 2.0, dt: float = 1e-4):
    """Pull an undamped mass quasi-statically out to e0 (divergence), release it at rest.

    Returns the error history after release, the stored energy and the max mechanical
    energy (kinetic + the work the field has done on the mass since release).
    """
    e_max, phase = 0.0, DIVERGENCE
    pulled = np.linspace(0.0, e0, 400)
    for prev, e in itertools.pairwise(pulled):
        _, e_max, phase = fic_axis_update(e, (e - prev) / dt, e_max, phase, p.k_zeta, p.x_b, p.f_max, p.beta, 1e-4, 1e-3, continuous, True)
    stored = float(fic.stored_energy(e0, p))
    e, v = e0, 0.0  # e = x_d - x; the mass moves with x, so de/dt = -v
    history, kinetic_max = [e], 0.0
    for _ in range(200_000):
        f, e_max, phase = fic_axis_update(e, -v, e_max, phase, p.k_zeta, p.x_b, p.f_max, p.beta, 1e-4, 1e-3, continuous, True)
        v += f / mass * dt  # semi-implicit Euler, force along +x
        e -= v * dt
        history.append(e)
        kinetic_max = max(kinetic_max, 0.5 * mass * v * v)
        if v <= 0.0 and abs(e) < e0 * 0.02:
            break
    return np.array(history), stored, kinetic_max


@pytest.mark.parametrize("continuous", [False, True])
@pytest.mark.parametrize("e0", [0.03, 0.08])
def test_undamped_mass_released_at_e_max_stops_at_target(continuous: bool, e0: float) -> None:
    history, stored, kinetic_max = _release_from(e0, TRANSLATION, continuous)
    # It reaches the target (within 2% of e0) and never overshoots it.
    assert abs(history[-1]) < 0.02 * e0
    assert history.min() > -0.01 * e0
    # Passivity: the kinetic energy never exceeds what divergence stored.
    assert kinetic_max <= stored * (1.0 + 1e-3)


def test_fic_axis_phase_rules() -> None:
    p = TRANSLATION
    args = (p.k_zeta, p.x_b, p.f_max, p.beta, 1e-3, 1e-3, False, True)
    f, e_max, phase = fic_axis_update(0.02, 0.1, 0.0, DIVERGENCE, *args)
    assert phase == DIVERGENCE and e_max == 0.02 and f == pytest.approx(fic.divergence_force(0.02, p))
    f, e_max, phase = fic_axis_update(0.015, -0.1, 0.02, DIVERGENCE, *args)
    assert phase == CONVERGENCE and e_max == 0.02
    assert f == pytest.approx(fic.convergence_stiffness(0.02, p) * (0.015 - 0.01))
    # Inside the rate dead-band the phase is held.
    _, _, phase = fic_axis_update(0.014, -1e-4, 0.02, CONVERGENCE, *args)
    assert phase == CONVERGENCE
    # A divergence inside the error dead-band is not switched to convergence.
    _, _, phase = fic_axis_update(5e-4, -0.1, 5e-4, DIVERGENCE, *args)
    assert phase == DIVERGENCE
    # A convergence continues into the dead-band until e crosses zero.
    _, e_max, phase = fic_axis_update(5e-4, -0.1, 0.02, CONVERGENCE, *args)
    assert phase == CONVERGENCE and e_max == 0.02
    # A sign change of e starts a new divergence from zero.
    _, e_max, phase = fic_axis_update(-0.005, -0.1, 0.02, CONVERGENCE, *args)
    assert phase == DIVERGENCE and e_max == -0.005


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"k_zeta": 100.0, "x_b": 0.05, "f_max": 5.0}, r"F_max/x_b - K_zeta > 1"),
        ({"k_zeta": 100.0, "x_b": 0.05, "f_max": 5.05}, r"F_max/x_b - K_zeta > 1"),
        ({"k_zeta": -1.0, "x_b": 0.05, "f_max": 17.5}, "k_zeta must be >= 0"),
        ({"k_zeta": 100.0, "x_b": 0.0, "f_max": 17.5}, "x_b must be > 0"),
        ({"k_zeta": 100.0, "x_b": 0.05, "f_max": float("nan")}, "must be finite"),
    ],
)
def test_impossible_parameters_raise(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        FICAxisParams(**kwargs)


def test_gains_validation() -> None:
    with pytest.raises(ValueError, match="six FICAxisParams"):
        TaskSpaceGains(axes=(TRANSLATION,) * 5)
    with pytest.raises(ValueError, match="damping"):
        TaskSpaceGains(damping=(1.0, -1.0, 1.0, 1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="unknown FIC convergence variant"):
        TaskSpaceGains(convergence="fast")
