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

The packets in flight live in a ring buffer of packed arrays (:class:`ChannelArrays`),
one slot per send tick, so that the kernels :func:`channel_send_if_due` and
:func:`channel_receive` can run inside the compiled 1 kHz loop. A packet sent at tick
``s`` arrives by ``s + delay + jitter``; the ring holds more ticks than that plus a
step's, so the receiver reads each packet before its slot is reused as long as it reads
at least once per step (the env reads the command and feedback channels every step). A
send that would overwrite a packet the receiver has not taken raises.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from controllers.compiled import kernel

PASSIVITY_MODES = ("none", "tdpa", "tdpa_er")  # see telecoop_envs.teleop.time_domain_passivity
MAX_DELAY = 5.0  # s: well past the 1 s the paper tests; a guard against unit mistakes (ms for s)
SAMPLE_TOLERANCE = 1e-9  # ticks: a fractional sample time this close to a tick is due at it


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


# Entries of a channel's integer state (N_INTS,).
(
    I_DELAY,  # ticks from send to arrival without jitter
    I_HELD_SENT,  # send tick of the packet the receiver holds
    I_DRAW,  # index of the step's next loss and jitter draw
    I_N_DRAWS,  # draws made this step
    I_SENT,  # packets sent since the reset
    I_LOST,  # of which lost
    N_INTS,
) = range(7)
# Entries of its float state (N_FLOATS,).
F_PERIOD, F_JITTER, F_LOSS, F_NEXT_SAMPLE, N_FLOATS = range(5)  # ticks, ticks, probability, tick
# Rows of the step's draws (N_DRAW_ROWS, draws): uniform in [0, 1).
DRAW_LOSS, DRAW_JITTER, N_DRAW_ROWS = range(3)
# Columns of a ring slot (capacity, N_SLOT_COLUMNS): its packet's send and arrival ticks.
SLOT_SENT, SLOT_ARRIVAL, N_SLOT_COLUMNS = range(3)
EMPTY = -(2**62)  # SLOT_SENT of a slot that holds no packet
LOST = -1  # the travel time (ticks) of a packet that is lost


@kernel
def sample_due(floats: np.ndarray, tick: int) -> bool:
    """Whether the sender samples at ``tick`` (sample-and-hold at the bandwidth)."""
    return tick >= floats[F_NEXT_SAMPLE] - SAMPLE_TOLERANCE


@kernel
def _next_sample_after(floats: np.ndarray, tick: int) -> None:
    """Advance the next sample time past ``tick`` (samples skipped since it was due are
    missed, not made up)."""
    period = floats[F_PERIOD]
    missed = max(0.0, np.floor((tick - floats[F_NEXT_SAMPLE]) / period))
    floats[F_NEXT_SAMPLE] += period * (missed + 1.0)


@kernel
def packet_travel(ints: np.ndarray, floats: np.ndarray, draws: np.ndarray, draw: int) -> int:
    """Ticks from send to arrival of the packet of the step's ``draw``-th send (the last
    draw is reused past the step's), or -1 when it is lost."""
    i = min(draw, ints[I_N_DRAWS] - 1)
    if floats[F_LOSS] > 0.0 and draws[DRAW_LOSS, i] < floats[F_LOSS]:
        return LOST
    jitter = int(np.rint(draws[DRAW_JITTER, i] * floats[F_JITTER])) if floats[F_JITTER] > 0.0 else 0
    return ints[I_DELAY] + jitter


@kernel
def packet_travels(ints: np.ndarray, floats: np.ndarray, draws: np.ndarray, travel: np.ndarray) -> None:
    """:func:`packet_travel` of the step's next ``travel.shape[0]`` sends, into ``travel``."""
    for j in range(travel.shape[0]):
        travel[j] = packet_travel(ints, floats, draws, ints[I_DRAW] + j)


@kernel
def channel_send(
    ints: np.ndarray, floats: np.ndarray, draws: np.ndarray, slots: np.ndarray, payloads: np.ndarray, tick: int, value: np.ndarray
) -> None:
    """Send a packet of ``value`` sampled at ``tick`` (a sample tick, see :func:`sample_due`)."""
    _next_sample_after(floats, tick)
    travel = packet_travel(ints, floats, draws, ints[I_DRAW])
    ints[I_DRAW] += 1
    ints[I_SENT] += 1
    if travel < 0:
        ints[I_LOST] += 1
        return
    slot = tick % slots.shape[0]
    if slots[slot, SLOT_SENT] > ints[I_HELD_SENT]:
        raise RuntimeError("channel ring overrun: a packet was overwritten before the receiver read it")
    slots[slot, SLOT_SENT] = tick
    slots[slot, SLOT_ARRIVAL] = tick + travel
    payloads[slot, :] = value


@kernel
def channel_send_if_due(
    ints: np.ndarray, floats: np.ndarray, draws: np.ndarray, slots: np.ndarray, payloads: np.ndarray, tick: int, value: np.ndarray
) -> None:
    """Sample ``value`` and send it if ``tick`` is a sample tick."""
    if sample_due(floats, tick):
        channel_send(ints, floats, draws, slots, payloads, tick, value)


@kernel
def channel_send_at(
    ints: np.ndarray, floats: np.ndarray, draws: np.ndarray, slots: np.ndarray, payloads: np.ndarray, ticks: np.ndarray, value: np.ndarray
) -> None:
    """Send ``value`` at each of ``ticks`` (sample ticks, ascending), as sending at each would."""
    for tick in ticks:
        channel_send(ints, floats, draws, slots, payloads, tick, value)


@kernel
def channel_receive(ints: np.ndarray, slots: np.ndarray, payloads: np.ndarray, held: np.ndarray, tick: int) -> None:
    """What the receiver holds at ``tick`` into ``held``: the newest packet (by send tick)
    that has arrived by then; a late, older packet never overwrites a newer one. No packet
    sent after ``tick - delay`` can have arrived, so the search runs back from there to
    the held packet's send tick."""
    capacity = slots.shape[0]
    oldest = max(ints[I_HELD_SENT] + 1, tick - capacity + 1)
    for sent in range(tick - ints[I_DELAY], oldest - 1, -1):
        slot = sent % capacity
        if slots[slot, SLOT_SENT] == sent and slots[slot, SLOT_ARRIVAL] <= tick:
            held[:] = payloads[slot]
            ints[I_HELD_SENT] = sent
            return


@kernel
def planned_sample_ticks(floats: np.ndarray, first: int, end: int) -> np.ndarray:
    """The ticks in ``[first, end)`` at which the sender samples when it is asked every
    tick, from its state in ``floats`` (not changed)."""
    state = floats.copy()
    ticks = np.empty(end - first, dtype=np.int64)
    n = 0
    for tick in range(first, end):
        if sample_due(state, tick):
            ticks[n] = tick
            n += 1
            _next_sample_after(state, tick)
    return ticks[:n]


class ChannelArrays:
    """One channel's packed state, what its kernels take: ``ints`` (N_INTS,), ``floats``
    (N_FLOATS,), the step's ``draws`` (N_DRAW_ROWS, n), the ring's ``slots`` (capacity,
    N_SLOT_COLUMNS) and ``payloads`` (capacity, size), and what the receiver ``held``
    (size,). The ring and the draws grow (new arrays) when a step needs more."""

    def __init__(self, config: ChannelConfig, size: int, dt: float) -> None:
        self.ints = np.zeros(N_INTS, dtype=np.int64)
        self.floats = np.zeros(N_FLOATS)
        self.ints[I_DELAY] = int(round(config.delay / dt))
        self.floats[F_PERIOD] = 1.0 / (config.bandwidth * dt)
        self.floats[F_JITTER] = config.jitter / dt
        self.floats[F_LOSS] = config.loss
        self.draws = np.zeros((N_DRAW_ROWS, 1))
        self.slots = np.full((1, N_SLOT_COLUMNS), EMPTY, dtype=np.int64)
        self.payloads = np.zeros((1, size))
        self.held = np.zeros(size)

    @property
    def send_arguments(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arguments of the send kernels before ``tick``: ints, floats, draws, slots, payloads."""
        return self.ints, self.floats, self.draws, self.slots, self.payloads

    def fit_step(self, n_ticks: int) -> None:
        """Grow the ring so that a packet outlives its arrival by a step of ``n_ticks``, and
        the draws to a step's sends (at most one per tick, plus one)."""
        longest = int(self.ints[I_DELAY]) + int(math.ceil(self.floats[F_JITTER])) + 1
        capacity = longest + n_ticks + 1
        if capacity > len(self.slots):
            slots = np.full((capacity, N_SLOT_COLUMNS), EMPTY, dtype=np.int64)
            payloads = np.zeros((capacity, self.payloads.shape[1]))
            kept = self.slots[:, SLOT_SENT] != EMPTY
            where = self.slots[kept, SLOT_SENT] % capacity
            slots[where], payloads[where] = self.slots[kept], self.payloads[kept]
            self.slots, self.payloads = slots, payloads
        draws = self.draws_per_step(n_ticks)
        if draws > self.draws.shape[1]:
            self.draws = np.zeros((N_DRAW_ROWS, draws))

    def draws_per_step(self, n_ticks: int) -> int:
        """The loss and jitter draws a step of ``n_ticks`` makes: one per send it can have."""
        return int(math.ceil(n_ticks / self.floats[F_PERIOD])) + 1


class DelayChannel:
    """One direction of the channel for vectors of ``size`` floats, ticks of ``dt`` seconds."""

    def __init__(self, config: ChannelConfig, size: int, dt: float) -> None:
        if size < 1:
            raise ValueError(f"channel payload size must be >= 1, got {size}")
        self.config = config
        self.size = int(size)
        self.dt = float(dt)
        self.arrays = ChannelArrays(config, self.size, self.dt)

    def reset(self, initial: np.ndarray, tick: int = 0) -> None:
        """Empty the channel; the receiver holds ``initial``; the first sample is at ``tick``."""
        a = self.arrays
        a.held[:] = self._checked(initial)
        a.slots[:] = EMPTY
        a.ints[I_HELD_SENT] = tick - 1
        a.ints[I_SENT] = a.ints[I_LOST] = 0
        a.floats[F_NEXT_SAMPLE] = float(tick)

    def begin_step(self, n_ticks: int, np_random: np.random.Generator) -> None:
        """Draw the loss and jitter of every packet this step can send (at most one per tick)."""
        a = self.arrays
        a.fit_step(n_ticks)
        n = a.draws_per_step(n_ticks)
        if self.config.loss > 0.0:
            a.draws[DRAW_LOSS, :n] = np_random.random(n)
        if a.floats[F_JITTER] > 0.0:
            a.draws[DRAW_JITTER, :n] = np_random.random(n)
        a.ints[I_N_DRAWS] = n
        a.ints[I_DRAW] = 0

    @property
    def held_since(self) -> int:
        """Send tick of the value the receiver holds (it changes when a newer packet arrives)."""
        return int(self.arrays.ints[I_HELD_SENT])

    @property
    def sent(self) -> int:
        """Packets sent since the reset."""
        return int(self.arrays.ints[I_SENT])

    @property
    def lost(self) -> int:
        """Of which lost."""
        return int(self.arrays.ints[I_LOST])

    def due(self, tick: int) -> bool:
        """Whether the sender samples at ``tick`` (sample-and-hold at the bandwidth)."""
        return bool(sample_due(self.arrays.floats, tick))

    def send_if_due(self, tick: int, value: np.ndarray) -> None:
        """Sample ``value`` and send it if ``tick`` is a sample tick."""
        channel_send_if_due(*self.arrays.send_arguments, tick, self._checked(value))

    def send(self, tick: int, value: np.ndarray) -> None:
        """Send a packet sampled at ``tick`` (call at sample ticks, see :meth:`due`)."""
        channel_send(*self.arrays.send_arguments, tick, self._checked(value))

    def planned_sends(self, first: int, end: int) -> np.ndarray:
        """The ticks (int64, ascending) in ``[first, end)`` at which the sender samples when
        it is asked every tick (:meth:`send_if_due`), from its state now; changes nothing."""
        return planned_sample_ticks(self.arrays.floats, first, end)

    def send_planned(self, ticks: Sequence[int] | np.ndarray, value: np.ndarray) -> None:
        """Send ``value`` at each of ``ticks`` (sample ticks, ascending, from
        :meth:`planned_sends`), as :meth:`send` at each would."""
        if len(ticks):
            channel_send_at(*self.arrays.send_arguments, np.asarray(ticks, dtype=np.int64), self._checked(value))

    def planned_arrivals(self, count: int) -> np.ndarray:
        """The arrival tick offsets (delay plus jitter, ticks; int64) of the next ``count``
        packets sent this step, ``LOST`` for a lost one, from the step's draws; changes
        nothing."""
        a = self.arrays
        travel = np.empty(count, dtype=np.int64)
        packet_travels(a.ints, a.floats, a.draws, travel)
        return travel

    def in_flight_before(self, end: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The packets newer than the held one that arrive before tick ``end``, in the order
        the receiver takes them (older ones can never be taken), as their arrival and send
        ticks (int64) and payloads (a copy, one row each); changes nothing."""
        a = self.arrays
        sent, arrival = a.slots[:, SLOT_SENT], a.slots[:, SLOT_ARRIVAL]
        rows = np.flatnonzero((sent > a.ints[I_HELD_SENT]) & (arrival < end))
        rows = rows[np.lexsort((sent[rows], arrival[rows]))]
        return arrival[rows], sent[rows], a.payloads[rows]

    def all_in_flight_carry(self, entry: int, value: float) -> bool:
        """Whether entry ``entry`` of every packet newer than the held one equals ``value``."""
        a = self.arrays
        return bool(np.all(a.payloads[a.slots[:, SLOT_SENT] > a.ints[I_HELD_SENT], entry] == value))

    def receive(self, tick: int) -> np.ndarray:
        """What the receiver holds at ``tick``: the newest packet that has arrived by then.

        The returned array is the channel's own buffer: read it, do not keep or modify it.
        """
        a = self.arrays
        channel_receive(a.ints, a.slots, a.payloads, a.held, tick)
        return a.held

    def _checked(self, value: np.ndarray) -> np.ndarray:
        v = np.asarray(value, dtype=np.float64)
        if v.shape != (self.size,):
            raise ValueError(f"channel payload must have shape ({self.size},), got {v.shape}")
        return v
