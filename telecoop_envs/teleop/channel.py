"""The teleoperation channel between the operator side and the replica side.

One :class:`DelayChannel` carries one direction (commands forward, measured wrench and
state back) of fixed-size float vectors, in 1 ms ticks like the rest of the loop:

- **bandwidth** (Hz): the sender samples its signal at this rate and sends one packet per
  sample (sample-and-hold: nothing is sent in between);
- **delay** (s): every packet arrives this long after it was sent;
- **jitter** (s): each packet is late by a further uniform draw in ``[0, jitter]``, so
  packets may arrive out of order; the receiver keeps only the newest (by send time);
- **loss**: each packet is lost with this probability; the receiver holds the last
  value it got.

Times are rounded to whole ticks, so a 0.25 s delay is exactly 250 ticks. Every random
draw (jitter, loss) comes from the generator handed to :meth:`DelayChannel.begin_step`,
the env's ``np_random``. Before the first packet arrives the receiver holds the value
given to :meth:`DelayChannel.reset` (the channel was carrying it before the episode).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

PASSIVITY_MODES = ("none", "tdpa", "tdpa_er")  # see telecoop_envs.teleop.time_domain_passivity
MAX_DELAY = 5.0  # s: well past the 1 s the paper tests; a guard against unit mistakes (ms for s)


@dataclass(frozen=True)
class ChannelConfig:
    """Channel quality, the same in both directions.

    Attributes:
        delay: one-way delay, s.
        jitter: largest extra one-way delay per packet (uniform), s.
        bandwidth: packets per second, Hz (at most the 1 kHz tick rate).
        loss: probability that a packet is lost, in [0, 1).
        passivity: "none"; "tdpa" for the time-domain passivity controllers at the
            haptic channel's ports; "tdpa_er" for them with energy reflection
            (:mod:`telecoop_envs.teleop.time_domain_passivity`; haptic and shared action
            modes). Their observers run in every case.
    """

    delay: float = 0.0
    jitter: float = 0.0
    bandwidth: float = 1000.0
    loss: float = 0.0
    passivity: str = "none"

    def __post_init__(self) -> None:
        for name in ("delay", "jitter"):
            value = getattr(self, name)
            if not (math.isfinite(value) and 0.0 <= value <= MAX_DELAY):
                raise ValueError(f"channel {name} must be in [0, {MAX_DELAY}] s, got {value}")
        if not (math.isfinite(self.bandwidth) and 0.0 < self.bandwidth <= 1000.0):
            raise ValueError(f"channel bandwidth must be in (0, 1000] Hz (the tick rate), got {self.bandwidth}")
        if not (math.isfinite(self.loss) and 0.0 <= self.loss < 1.0):
            raise ValueError(f"channel loss must be a probability in [0, 1), got {self.loss}")
        if self.passivity not in PASSIVITY_MODES:
            raise ValueError(f"unknown channel passivity {self.passivity!r}; choose one of {PASSIVITY_MODES}")

    @property
    def ideal(self) -> bool:
        """True when the channel changes nothing: no delay, no jitter, full rate, no loss."""
        return self.delay == 0.0 and self.jitter == 0.0 and self.bandwidth >= 1000.0 and self.loss == 0.0


def _due(tick: int, next_sample: float) -> bool:
    """Whether ``tick`` is a sample tick when the next sample is due at ``next_sample`` (ticks)."""
    return tick >= next_sample - 1e-9


class DelayChannel:
    """One direction of the channel for vectors of ``size`` floats, ticks of ``dt`` seconds."""

    def __init__(self, config: ChannelConfig, size: int, dt: float) -> None:
        if size < 1:
            raise ValueError(f"channel payload size must be >= 1, got {size}")
        self.config = config
        self.size = int(size)
        self.dt = float(dt)
        self._delay_ticks = int(round(config.delay / dt))
        self._jitter_ticks = config.jitter / dt
        self._period = 1.0 / (config.bandwidth * dt)  # ticks between samples (may be fractional)
        self._held = np.zeros(self.size)
        self._held_sent = -1
        self._in_flight: list[tuple[int, int, np.ndarray]] = []  # (arrival tick, send tick, value)
        self._next_sample = 0.0
        self._loss_draws = np.zeros(0)
        self._jitter_draws = np.zeros(0)
        self._draw = 0
        self.sent = 0
        self.lost = 0

    def reset(self, initial: np.ndarray, tick: int = 0) -> None:
        """Empty the channel; the receiver holds ``initial``; the first sample is at ``tick``."""
        self._held[:] = self._checked(initial)
        self._held_sent = tick - 1
        self._in_flight.clear()
        self._next_sample = float(tick)
        self.sent = 0
        self.lost = 0

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None:
        """Draw the loss and jitter of every packet this step can send (at most one per tick)."""
        n = int(math.ceil(n_ticks / self._period)) + 1
        self._loss_draws = np_random.random(n) if self.config.loss > 0.0 else np.ones(n)
        self._jitter_draws = np_random.random(n) if self._jitter_ticks > 0.0 else np.zeros(n)
        self._draw = 0

    @property
    def held_since(self) -> int:
        """Send tick of the value the receiver holds (it changes when a newer packet arrives)."""
        return self._held_sent

    def due(self, tick: int) -> bool:
        """Whether the sender samples at ``tick`` (sample-and-hold at the bandwidth)."""
        return _due(tick, self._next_sample)

    def send_if_due(self, tick: int, value: np.ndarray) -> None:
        """Sample ``value`` and send it if ``tick`` is a sample tick."""
        if self.due(tick):
            self.send(tick, value)

    def send(self, tick: int, value: np.ndarray) -> None:
        """Send a packet sampled at ``tick`` (call at sample ticks, see :meth:`due`)."""
        self._next_sample = self._sample_after(self._next_sample, tick)
        self._send(tick, value)

    def planned_sends(self, first: int, end: int) -> list[int]:
        """The ticks in ``[first, end)`` at which the sender samples when it is asked every
        tick (:meth:`send_if_due`), from its state now; changes nothing."""
        ticks, next_sample = [], self._next_sample
        for tick in range(first, end):
            if _due(tick, next_sample):
                ticks.append(tick)
                next_sample = self._sample_after(next_sample, tick)
        return ticks

    def send_planned(self, ticks: Sequence[int], value: np.ndarray) -> None:
        """Send ``value`` at each of ``ticks`` (sample ticks, ascending, from
        :meth:`planned_sends`), as :meth:`send` at each would; the packets share one copy
        of ``value`` (the receiver copies what it takes)."""
        payload = np.array(value, dtype=np.float64)
        for tick in ticks:
            self._next_sample = self._sample_after(self._next_sample, tick)
            self._push(tick, payload)

    def planned_arrivals(self, count: int) -> list[int | None]:
        """The arrival tick offsets (delay plus jitter, ticks) of the next ``count`` packets
        sent this step, None for a lost one, from the step's draws; changes nothing."""
        return [self._fate(self._draw + j) for j in range(count)]

    def in_flight_before(self, end: int) -> list[tuple[int, int, np.ndarray]]:
        """The packets in flight that arrive before tick ``end``, as ``(arrival tick, send
        tick, payload)`` in the order :meth:`receive` takes them; changes nothing."""
        return sorted((packet for packet in self._in_flight if packet[0] < end), key=lambda packet: packet[:2])

    def _sample_after(self, next_sample: float, tick: int) -> float:
        """The next sample time (ticks) after sampling at ``tick`` (ticks skipped since
        ``next_sample`` are missed, not made up)."""
        missed = max(0.0, math.floor((tick - next_sample) / self._period))
        return next_sample + self._period * (missed + 1.0)

    def receive(self, tick: int) -> np.ndarray:
        """What the receiver holds at ``tick``: the newest packet that has arrived by then.

        The returned array is the channel's own buffer: read it, do not keep or modify it.
        """
        while self._in_flight and self._in_flight[0][0] <= tick:
            _, sent_at, payload = heapq.heappop(self._in_flight)
            if sent_at > self._held_sent:  # a late, older packet never overwrites a newer one
                self._held[:] = payload
                self._held_sent = sent_at
        return self._held

    def _send(self, tick: int, value: np.ndarray) -> None:
        self._push(tick, np.array(value, dtype=np.float64))

    def _push(self, tick: int, payload: np.ndarray) -> None:
        """One packet of ``payload`` (kept, not copied) into the channel, or lost."""
        travel = self._fate(self._draw)
        self._draw += 1
        self.sent += 1
        if travel is None:
            self.lost += 1
            return
        heapq.heappush(self._in_flight, (tick + travel, tick, payload))

    def _fate(self, draw: int) -> int | None:
        """Ticks from send to arrival of the packet of the step's ``draw``-th send, or None
        when it is lost."""
        i = min(draw, len(self._loss_draws) - 1)
        if len(self._loss_draws) and self._loss_draws[i] < self.config.loss:
            return None
        jitter = int(round(self._jitter_draws[i] * self._jitter_ticks)) if len(self._jitter_draws) else 0
        return self._delay_ticks + jitter

    def _checked(self, value: np.ndarray) -> np.ndarray:
        v = np.asarray(value, dtype=np.float64)
        if v.shape != (self.size,):
            raise ValueError(f"channel payload must have shape ({self.size},), got {v.shape}")
        return v
