"""Which ticks of a step need Python when the env's ticks run compiled over a delayed channel.

In the via-point modes a delayed channel does Python work at few ticks of a step, and the
compiled loop (``tick_loop="compiled"``) stops only there:

- **a command arrives that carries a new action**: the replica decodes it into via-points
  (:func:`value_change_ticks` of the step number). The step's command packets all carry the step's action,
  so they are sent at the step's start, each tagged with its own sample tick: the channel
  then holds what sending them tick by tick would hold whenever it is read.
- **a feedback sample the operator will see**: the operator reads the feedback channel
  only at step ends, and sees the newest packet (by send tick) that has arrived by then.
  A sample that a newer packet of the same step overtakes before the next step end it
  could reach is never seen (:func:`feedback_samples_seen`); it is sent as a placeholder
  (NaN: a placeholder that ever reached the operator would be a bug, and is caught). The
  samples that can be seen are built from the replica's state at their tick, as in the
  Python loop. Packets of later steps are not known yet: they can only overtake more, so
  the seen set is a superset of what the operator ends up seeing.

With the simulated haptic master (haptic and shared modes) the master, both haptic
channel directions and the replica's set-point run compiled every tick
(:mod:`telecoop_envs.teleop.haptic_tick`); the loop stops where the tool command the
replica holds changes (:func:`value_change_ticks` of the tool entry: the step's packets
all carry the step's tool button), because what the tool does to the task is Python's
(:meth:`~telecoop_envs.core.env.TeleCoopEnv.after_tool_command`).

All are worked out at the step's start from the channel's state and the step's loss and
jitter draws (:class:`telecoop_envs.teleop.channel.DelayChannel`), so the packets, draws
and what the operator sees are those of the Python loop, bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def value_change_ticks(packets: Sequence[tuple[int, int, np.ndarray]], held_since: int, value: float, entry: int) -> list[int]:
    """The ticks at which entry ``entry`` of what the receiver holds, reading the channel
    every tick, changes from ``value`` (the via-point command's step number: a new action;
    the haptic command's tool): ``packets`` are ``(arrival tick, send tick, payload)`` in
    arrival order and ``held_since`` the send tick of what the receiver holds."""
    ticks: list[int] = []
    for arrival, sent, payload in packets:
        if sent > held_since:  # a late, older packet never overwrites a newer one
            held_since = sent
            if payload[entry] != value:
                value = float(payload[entry])
                if not ticks or ticks[-1] != arrival:
                    ticks.append(arrival)
    return ticks


def feedback_samples_seen(sends: Sequence[int], travel: Sequence[int | None], step_end: int, step_ticks: int) -> list[bool]:
    """For each sample of a step (send ticks ``sends``, ascending; ``travel`` its ticks to
    arrival, None: lost), whether the operator, who reads the channel at the step ends
    ``step_end + k * step_ticks`` (k = 0, 1, ...), can see it before a newer sample of the
    step overtakes it."""
    arrivals = [None if t is None else s + t for s, t in zip(sends, travel, strict=True)]
    seen = [False] * len(sends)
    overtaken_at = np.inf  # the first arrival of any newer sample
    for j in range(len(sends) - 1, -1, -1):
        arrival = arrivals[j]
        if arrival is None:
            continue
        read = step_end + step_ticks * max(0, -(-(arrival - step_end) // step_ticks))  # the first step end >= arrival
        seen[j] = read < overtaken_at
        overtaken_at = min(overtaken_at, arrival)
    return seen
