"""The teleoperation channel: exact delay and hold, loss, jitter, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from telecoop_envs.teleop.channel import ChannelConfig, DelayChannel

DT = 0.001


def _run(config: ChannelConfig, ticks: int, seed: int = 0, step: int = 100) -> np.ndarray:
    """Send the tick index every tick; return what the receiver held at each tick."""
    channel = DelayChannel(config, 1, DT)
    channel.reset(np.array([-1.0]))
    rng = np.random.default_rng(seed)
    held = np.empty(ticks)
    for k in range(ticks):
        if k % step == 0:
            channel.begin_step(step, rng)
        channel.send_if_due(k, np.array([float(k)]))
        held[k] = channel.receive(k)[0]
    return held


@pytest.mark.parametrize("delay", [0.0, 0.001, 0.1, 0.25, 1.0])
def test_delay_is_exact_in_ticks(delay: float) -> None:
    held = _run(ChannelConfig(delay=delay), 2000)
    d = int(round(delay / DT))
    np.testing.assert_array_equal(held[d:], np.arange(2000 - d))
    assert np.all(held[:d] == -1.0)  # before the first packet: the value given at reset


@pytest.mark.parametrize(("bandwidth", "period"), [(1000.0, 1), (100.0, 10), (20.0, 50), (10.0, 100)])
def test_bandwidth_is_sample_and_hold(bandwidth: float, period: int) -> None:
    held = _run(ChannelConfig(delay=0.05, bandwidth=bandwidth), 1000)
    k = np.arange(50, 1000)
    np.testing.assert_array_equal(held[50:], ((k - 50) // period) * period)


def test_loss_holds_the_last_value_and_matches_its_rate() -> None:
    config = ChannelConfig(delay=0.01, bandwidth=100.0, loss=0.3)
    held = _run(config, 20_000)
    samples = held[10::10]
    jumps = np.diff(samples)
    assert np.all(jumps >= 0.0) and np.all(jumps % 10 == 0)  # only newer sampled values, held in between
    lost_fraction = 1.0 - np.count_nonzero(jumps) / len(jumps)
    assert lost_fraction == pytest.approx(0.3, abs=0.03)


def test_jitter_never_delivers_an_older_packet() -> None:
    held = _run(ChannelConfig(delay=0.02, jitter=0.05, bandwidth=200.0), 5000)
    assert np.all(np.diff(held) >= 0.0)
    # each held value is at least 20 ms and at most 75 ms (+ one sample period) old
    age = np.arange(5000) - held
    assert age[200:].min() >= 20 and age[200:].max() <= 20 + 50 + 5 + 5


def test_same_seed_same_channel_and_different_seeds_differ() -> None:
    config = ChannelConfig(delay=0.05, jitter=0.02, bandwidth=50.0, loss=0.2)
    a, b, c = _run(config, 3000, seed=4), _run(config, 3000, seed=4), _run(config, 3000, seed=5)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"delay": -0.1}, "delay must be in"),
        ({"delay": 10.0}, "delay must be in"),
        ({"jitter": float("nan")}, "jitter must be in"),
        ({"bandwidth": 0.0}, "bandwidth must be in"),
        ({"bandwidth": 2000.0}, "bandwidth must be in"),
        ({"loss": 1.0}, "loss must be a probability"),
    ],
)
def test_bad_channel_parameters_raise(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ChannelConfig(**kwargs)
