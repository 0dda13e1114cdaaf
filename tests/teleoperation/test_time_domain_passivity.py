"""Time-domain passivity at the haptic channel's ports: observers and controllers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import telecoop_envs  # noqa: F401  (registers the environments)
from scripted_operators.haptic_drilling_operator import HapticDrillingOperator
from telecoop_envs.teleop.time_domain_passivity import (
    ENERGY_PAYLOAD,
    N_PORTS,
    SIDE_DISSIPATED,
    SIDE_IN,
    SIDE_OUT,
    SIDE_REFLECTED,
    PortObserver,
    master_port_account,
    master_port_step,
    replica_port_step,
)

DT = 0.001  # s


def _per_port(effort: np.ndarray, flow: np.ndarray) -> np.ndarray:
    """(N_PORTS,) ``effort . flow`` over each port's three components."""
    return np.array([effort[3 * p : 3 * p + 3] @ flow[3 * p : 3 * p + 3] for p in range(N_PORTS)])


def _deficit(asked: np.ndarray, po: PortObserver) -> np.ndarray:
    """What a port's controller must dissipate: the energy asked beyond the margin (J)."""
    return np.maximum(asked - po.margin, 0.0) * (asked > 0.0)


def _received_energies(rng: np.random.Generator, scale: float, ticks: int):
    """The other side's transmitted energies as they arrive: a cumulative E_in,
    non-decreasing, in bursts, and nothing reflected."""
    received = np.zeros(ENERGY_PAYLOAD)
    for _ in range(ticks):
        received[:N_PORTS] += rng.exponential(scale, N_PORTS) * (rng.random(N_PORTS) < 0.3)
        yield received


@pytest.mark.slow
def test_the_master_controller_dissipates_exactly_the_deficit() -> None:
    """Random received wrenches, twists and (non-decreasing) received energies: with the
    controller on, each port's margin never goes below zero, and what it dissipates in a
    tick is exactly the deficit the unmodified wrench would have made."""
    rng = np.random.default_rng(1)
    gain = np.array([0.5, 0.5, 0.5, 0.015, 0.015, 0.015])
    mapping = np.array([3.0, 3.0, 3.0, 1.0, 1.0, 1.0])
    po = PortObserver(control=True)
    acted = 0
    for received in _received_energies(rng, 1e-4, 5000):
        po.receive(received)
        feedback = rng.normal(0.0, [20.0, 20.0, 20.0, 1.0, 1.0, 1.0])
        velocity = rng.normal(0.0, [0.2, 0.2, 0.2, 0.5, 0.5, 0.5])
        deficit = _deficit(DT * _per_port(feedback, mapping * velocity), po)
        before = po.side[SIDE_DISSIPATED].copy()
        master_port_step(po.side, feedback, mapping, velocity, DT, True)
        np.testing.assert_allclose(po.side[SIDE_DISSIPATED] - before, deficit, rtol=1e-9, atol=1e-15)
        acted += int(np.any(deficit > 0.0))
        master_port_account(po.side, gain * feedback, gain, mapping, velocity, DT)  # rendered unsaturated
        assert np.all(po.margin >= -1e-12)
    assert acted > 500


@pytest.mark.slow
def test_the_replica_controller_yields_by_exactly_the_deficit() -> None:
    rng = np.random.default_rng(2)
    po = PortObserver(control=True)
    acted = 0
    for received in _received_energies(rng, 2e-3, 5000):
        po.receive(received)
        wrench = rng.normal(0.0, [10.0, 10.0, 10.0, 0.5, 0.5, 0.5])
        step = rng.normal(0.0, [1e-3, 1e-3, 1e-3, 2e-3, 2e-3, 2e-3])
        deficit = _deficit(-_per_port(wrench, step), po)
        before, given = po.side[SIDE_DISSIPATED].copy(), step.copy()
        yielded = replica_port_step(po.side, wrench, step, True)
        np.testing.assert_allclose(po.side[SIDE_DISSIPATED] - before, deficit, rtol=1e-9, atol=1e-15)
        assert yielded == bool(np.any(deficit > 0.0))
        moved = step - given  # along the wrench only
        for p in range(N_PORTS):
            w, m = wrench[3 * p : 3 * p + 3], moved[3 * p : 3 * p + 3]
            np.testing.assert_allclose(np.cross(w, m), 0.0, atol=1e-15)
        acted += int(yielded)
        assert np.all(po.margin >= -1e-12)
    assert acted > 500
    assert np.all(po.side[SIDE_IN] >= 0.0)


def _exchange(passivity: str, ticks: int, delay_ticks: int, seed: int) -> tuple[PortObserver, PortObserver, float]:
    """Both sides' controllers over a delayed exchange of their transmitted energies: the
    master renders random wrenches on random twists, the replica takes random set-point
    steps against random wrenches. Returns the two observers and the worst network-level
    balance ``min_k (E_in(both) - E_out(both))`` (J; >= 0: the channel never generated energy)."""
    rng = np.random.default_rng(seed)
    gain = np.array([0.5, 0.5, 0.5, 0.015, 0.015, 0.015])
    mapping = np.array([3.0, 3.0, 3.0, 1.0, 1.0, 1.0])
    master, replica = PortObserver.for_mode(passivity), PortObserver.for_mode(passivity)
    to_replica = [np.zeros(ENERGY_PAYLOAD)] * delay_ticks
    to_master = [np.zeros(ENERGY_PAYLOAD)] * delay_ticks
    worst = 0.0
    for _ in range(ticks):
        master.receive(to_master.pop(0))
        replica.receive(to_replica.pop(0))
        feedback = rng.normal(0.0, [20.0, 20.0, 20.0, 1.0, 1.0, 1.0])
        velocity = rng.normal(0.0, [0.05, 0.05, 0.05, 0.1, 0.1, 0.1])
        master_port_step(master.side, feedback, mapping, velocity, DT, True)
        master_port_account(master.side, gain * feedback, gain, mapping, velocity, DT)
        wrench = rng.normal(0.0, [10.0, 10.0, 10.0, 0.5, 0.5, 0.5])
        replica_port_step(replica.side, wrench, rng.normal(0.0, 1e-3, 6), True)
        sent = np.zeros((2, ENERGY_PAYLOAD))
        for side, row in ((master, 0), (replica, 1)):
            side.transmit(sent[row])
        to_replica.append(sent[0])
        to_master.append(sent[1])
        balance = master.side[SIDE_IN] + replica.side[SIDE_IN] - master.side[SIDE_OUT] - replica.side[SIDE_OUT]
        worst = min(worst, float(balance.min()))
        assert np.all(master.margin >= -1e-12) and np.all(replica.margin >= -1e-12)
    return master, replica, worst


@pytest.mark.slow
def test_energy_reflection_keeps_the_network_passive_and_gives_back_unused_margin() -> None:
    """Over a 50-tick delayed exchange of random efforts and flows: with reflection each
    side has sent energy back, but never more than entered on the other side (no energy
    bounces for ever), the whole channel never puts out more than came in, and more
    energy got through than without reflection (the plain network leaves each side's
    surplus stranded)."""
    master, replica, worst = _exchange("tdpa_er", 20000, 50, seed=3)
    assert worst >= -1e-9
    for side, other in ((master, replica), (replica, master)):
        assert side.side[SIDE_REFLECTED].sum() > 1.0
        assert np.all(side.side[SIDE_REFLECTED] <= other.side[SIDE_IN] + 1e-12)
    plain_master, plain_replica, plain_worst = _exchange("tdpa", 20000, 50, seed=3)
    assert plain_worst >= -1e-9
    assert np.all(plain_master.side[SIDE_REFLECTED] == 0.0)
    delivered = master.side[SIDE_OUT] + replica.side[SIDE_OUT]
    assert np.all(delivered > plain_master.side[SIDE_OUT] + plain_replica.side[SIDE_OUT])
    assert replica.side[SIDE_DISSIPATED].sum() < 0.5 * plain_replica.side[SIDE_DISSIPATED].sum()


def test_reflection_needs_the_controllers() -> None:
    with pytest.raises(ValueError, match="energy reflection needs"):
        PortObserver(control=False, reflect=True)


def _haptic_margins(passivity: str, delay: float, steps: int) -> tuple[float, float, dict]:
    env = gym.make(
        "TeleCoop/DrillWood-v0", controller="ic", action_mode="haptic", delay=delay, bandwidth=100.0, passivity=passivity,
        frame_skip=10, max_episode_steps=steps,
    )  # fmt: skip
    operator = HapticDrillingOperator(env, seed=0)
    obs, _ = env.reset(seed=0)
    lowest = {"master": 0.0, "replica": 0.0}
    ports: dict = {}
    for _ in range(steps):
        obs, _, terminated, truncated, info = env.step(operator.act(obs))
        assert info["failure"] is None
        ports = info["master"]["channel_ports"]
        for side in lowest:
            lowest[side] = min(lowest[side], *ports[side]["margin_J"])
        if terminated or truncated:
            break
    env.close()
    return lowest["master"], lowest["replica"], ports


@pytest.mark.slow
def test_tdpa_keeps_a_delayed_channel_passive_that_is_not_without_it() -> None:
    """IC drilling wood through a 0.25 s, 100 Hz channel for 45 s: without TDPA the
    channel's observers see it generate energy (a margin below -10 mJ); with TDPA, with or
    without reflection, the margins stay >= 0 on both sides and the controllers
    dissipated something."""
    master, replica, _ = _haptic_margins("none", 0.25, 4500)
    assert min(master, replica) < -0.01
    for passivity in ("tdpa", "tdpa_er"):
        master, replica, ports = _haptic_margins(passivity, 0.25, 4500)
        assert master >= -1e-9 and replica >= -1e-9
        assert sum(ports["master"]["dissipated_J"]) + sum(ports["replica"]["dissipated_J"]) > 0.01


def test_tdpa_needs_a_master() -> None:
    for passivity in ("tdpa", "tdpa_er"):
        with pytest.raises(ValueError, match="haptic channel's ports"):
            gym.make("TeleCoop/ViaPointReach-v0", passivity=passivity, delay=0.25)
    with pytest.raises(ValueError, match="unknown channel passivity"):
        gym.make("TeleCoop/ViaPointReach-v0", passivity="wave")


@pytest.mark.slow
def test_without_delay_tdpa_is_the_undelayed_form() -> None:
    """The documented fallback: over an undelayed channel TDPA runs (its received energies
    are current), and keeps both margins >= 0."""
    master, replica, _ = _haptic_margins("tdpa", 0.0, 600)
    assert master >= -1e-9 and replica >= -1e-9
