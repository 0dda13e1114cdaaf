"""The energy-tank VIC: the tank's bounds, what it pays for, and what is left when it is empty."""

from __future__ import annotations

import itertools

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from controllers import ControllerParams, EnergyTankParams, TorqueLimits, VariableImpedanceTankController, make_controller
from controllers.energy_tank import (
    N_TANK_PARAMS,
    N_TANK_ROWS,
    TANK_BOUND,
    TANK_DT,
    TANK_ENERGY,
    TANK_FLOOR,
    TANK_SCALE,
    scheduled_variable_force,
    tank_step,
)
from controllers.fic import DIVERGENCE, fic_axis_update
from controllers.params import TaskSpaceGains
from controllers.robot_model import PandaModel
from controllers.so3 import rotvec_to_matrix
from controllers.state import TaskReference
from telecoop_envs import TeleCoopEnv, unwrap

Q = np.array([0.2, -0.6, 0.1, -2.2, 0.15, 1.7, 0.6])
DQ = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2, 0.1])
DT = 0.001  # s


def _first_tick_wrench(name: str, params: ControllerParams) -> np.ndarray:
    """The commanded wrench of a fresh controller at a pose 4 cm and 0.3 rad from its
    reference, the arm moving (``DQ``)."""
    pm = PandaModel("dremel")
    position, rotation = pm.tool_pose(Q)
    ref = TaskReference.zeros(1)
    ref.position[0] = position + np.array([0.04, -0.03, 0.02])
    ref.rotation[0] = rotvec_to_matrix(np.array([0.3, -0.2, 0.1])) @ rotation
    controller = make_controller(name, params)
    controller.reset(np.zeros((1, 7)))
    controller.compute(pm.robot_state(Q, DQ), ref)
    return controller.wrench[0].copy()


def test_a_full_tank_gives_the_fics_divergence_and_an_empty_one_the_ic() -> None:
    """On a fresh excursion every axis diverges: with its tank full the VIC commands the
    FIC's wrench, with its tank at the floor the IC's (its constant part), to round-off."""
    no_rate_limit = TorqueLimits(rate=1e12)
    full = _first_tick_wrench("vic_tank", ControllerParams(limits=no_rate_limit))
    empty_tank = EnergyTankParams(bound=1.0, floor=0.01, initial=0.01)
    empty = _first_tick_wrench("vic_tank", ControllerParams(limits=no_rate_limit, tank=empty_tank))
    fic = _first_tick_wrench("fic", ControllerParams(limits=no_rate_limit))
    ic = _first_tick_wrench("ic", ControllerParams(limits=no_rate_limit))
    np.testing.assert_allclose(full, fic, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(empty, ic, rtol=1e-12, atol=1e-12)
    assert np.abs(fic - ic).max() > 1.0  # the pose is far enough out for the laws to differ (N m)


@pytest.mark.slow
def test_the_tank_stays_between_floor_and_bound_and_pays_what_it_is_asked_for() -> None:
    """Random demands, both signs, some far beyond what the tank holds: the energy never
    leaves [floor, bound]; the change is exactly the fill minus what was paid, except where
    the bound drops energy; a demand the tank cannot pay lands it on the floor."""
    rng = np.random.default_rng(0)
    params = np.zeros(N_TANK_PARAMS)
    params[TANK_BOUND], params[TANK_FLOOR], params[TANK_DT] = 0.5, 0.02, DT
    tank = np.zeros((1, N_TANK_ROWS))
    tank[0, TANK_ENERGY] = 0.3
    landed_on_floor = capped = 0
    for _ in range(20000):
        variable = rng.normal(0.0, 40.0, 6)
        v = rng.normal(0.0, 0.5, 6)
        twist_d = rng.normal(0.0, 0.2, 6)
        damping = np.abs(rng.normal(0.0, 2.0, 6))
        before = tank[0, TANK_ENERGY]
        demand = float(variable @ (v - twist_d))
        fill = DT * float(damping @ (v * v)) if before < params[TANK_BOUND] else 0.0
        asked = variable.copy()
        tank_step(0, variable, v - twist_d, v, np.diag(damping), tank, params)
        after, scale = tank[0, TANK_ENERGY], tank[0, TANK_SCALE]
        assert params[TANK_FLOOR] <= after <= params[TANK_BOUND]
        assert 0.0 <= scale <= 1.0
        np.testing.assert_allclose(variable, scale * asked, rtol=1e-15, atol=0.0)
        unclipped = before - DT * scale * demand + fill
        if unclipped > params[TANK_BOUND]:
            capped += 1
            assert after == params[TANK_BOUND]
        else:
            assert after == pytest.approx(unclipped, abs=1e-15)
        if before > params[TANK_FLOOR] and 0.0 < scale < 1.0:
            landed_on_floor += 1
            assert after - fill == pytest.approx(params[TANK_FLOOR], abs=1e-15)
        if before <= params[TANK_FLOOR]:
            assert scale == 0.0
    assert landed_on_floor > 100 and capped > 100  # both guards were exercised


def _variable_work_on_partial_cycles(tank_params: EnergyTankParams, cycles: int) -> tuple[float, float, np.ndarray]:
    """One translational axis, set-point still, error driven 0 -> 5 cm, then ``cycles``
    times 5 -> 3 -> 5 cm at 0.1 m/s, 1 kHz: the variable force's work on the robot (the
    tank's own rectangle rule), the FIC law's (as printed, continuous variant) along the
    same samples, and the tank energy per tick."""
    gains = TaskSpaceGains(convergence="continuous", rate_deadband=(1e-3, 1e-3, 1e-3, 1e-2, 1e-2, 1e-2))
    axis = gains.packed_axes()
    p = gains.axes[0]
    legs = [(0.0, 0.05)] + [(0.05, 0.03), (0.03, 0.05)] * cycles
    path = np.concatenate([[0.0]] + [np.linspace(a, b, round(abs(b - a) / (0.1 * DT)) + 1)[1:] for a, b in legs])
    params = np.zeros(N_TANK_PARAMS)
    params[TANK_BOUND], params[TANK_FLOOR], params[TANK_DT] = tank_params.bound, tank_params.floor, DT
    tank = np.zeros((1, N_TANK_ROWS))
    tank[0, TANK_ENERGY] = tank_params.initial
    no_damping = np.zeros((6, 6))  # nothing refills the tank: all it pays comes from its start
    e_max = fic_e_max = 0.0
    phase = fic_phase = DIVERGENCE
    vic_work = fic_work = 0.0
    energy = []
    for a, b in itertools.pairwise(path):
        rate = (b - a) / DT
        variable = np.zeros(6)
        variable[0], e_max, phase = scheduled_variable_force(b, rate, e_max, phase, axis, 0, True, p.k_zeta)
        v = np.zeros(6)
        v[0] = -rate  # e = x_d - x with x_d still: the robot moves by -de
        tank_step(0, variable, v, v, no_damping, tank, params)
        vic_work += variable[0] * v[0] * DT
        fic_force, fic_e_max, fic_phase = fic_axis_update(
            b, rate, fic_e_max, fic_phase, p.k_zeta, p.x_b, p.f_max, p.beta, 1e-3, 1e-3, True, False
        )
        fic_work += (fic_force - p.k_zeta * b) * v[0] * DT  # beyond the constant spring, as the VIC's variable part
        energy.append(tank[0, TANK_ENERGY])
    return vic_work, fic_work, np.array(energy)


def test_the_tank_caps_what_the_fic_schedule_hands_back_on_partial_cycles() -> None:
    """The printed FIC law (continuous variant) returns about 0.07 J more than it took on
    each 5 <-> 3 cm cycle. As a VIC schedule with a tank too large to run dry, the variable
    part does exactly the FIC's work beyond the constant spring. Under a 0.2 J tank with no
    damping to refill it, its net work on the robot never exceeds what the tank held above
    its floor; once the tank is dry, further cycles hand nothing back."""
    unbounded = EnergyTankParams(bound=100.0, floor=0.01, initial=100.0)
    vic_work, fic_work, _ = _variable_work_on_partial_cycles(unbounded, cycles=10)
    assert fic_work > 0.6  # the schedule alone generates energy
    assert vic_work == pytest.approx(fic_work, rel=1e-12)
    small = EnergyTankParams(bound=0.2, floor=0.01, initial=0.2)
    work = {}
    for cycles in (3, 10):
        work[cycles], fic_work, energy = _variable_work_on_partial_cycles(small, cycles)
        assert 0.0 < work[cycles] <= small.initial - small.floor + 1e-12
        assert energy.min() >= small.floor and energy.max() <= small.bound
        assert energy[-1] == pytest.approx(small.floor)
    assert work[10] == pytest.approx(work[3], abs=1e-12)  # dry after 3 cycles: the next 7 give nothing


def test_vic_in_a_contact_rollout_reports_its_tank() -> None:
    """DrillWood, random haptic actions (the master's set-point moves fast; random via-points
    are slowed by the path limits and never drain a tank), a small tank: the env reports
    its energy, within [floor, bound] at every step, and the tank binds (the variable
    force is cut) at least once."""
    tank = EnergyTankParams(bound=0.02, floor=0.005, initial=0.02)
    params = ControllerParams(tank=tank)
    env = gym.make("TeleCoop/DrillWood-v0", controller="vic_tank", action_mode="haptic", controller_params=params)
    u = unwrap(env, TeleCoopEnv)
    env.reset(seed=3)
    env.action_space.seed(3)
    assert isinstance(u.controller, VariableImpedanceTankController)
    lowest, scales = np.inf, []
    for _ in range(100):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        for arm in ("left", "right"):
            assert tank.floor <= info[arm]["tank_energy"] <= tank.bound
            scales.append(info[arm]["tank_scale"])
        lowest = min(lowest, *(info[arm]["tank_energy"] for arm in ("left", "right")))
        assert info["failure"] is None
        if terminated or truncated:
            break
    env.close()
    assert min(scales) < 1.0 and lowest < 0.5 * tank.bound


@pytest.mark.parametrize(
    ("tank", "message"),
    [
        ({"bound": 0.01, "floor": 0.01, "initial": 0.01}, "empty tank"),
        ({"bound": 1.0, "floor": 0.0, "initial": 0.5}, "floor must be > 0"),
        ({"bound": 1.0, "floor": 0.01, "initial": 2.0}, "initial must lie in"),
        ({"bound": float("nan"), "floor": 0.01, "initial": 0.5}, "finite"),
    ],
)
def test_impossible_tanks_are_refused(tank: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        EnergyTankParams(**tank)
