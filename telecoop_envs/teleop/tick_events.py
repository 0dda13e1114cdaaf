"""Which ticks of a step need Python when the env's ticks run compiled over a delayed channel.

In the via-point modes a delayed channel does Python work at few ticks of a step, and the
compiled loop (``tick_loop="compiled"``) stops only there:

- **a command arrives that carries a new action**: the replica decodes it into via-points
  (:func:`command_apply_ticks`). The step's command packets all carry the step's action,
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

Both are worked out at the step's start from the channel's state and the step's loss and
jitter draws (:class:`telecoop_envs.teleop.channel.DelayChannel`), so the packets, draws
and what the operator sees are those of the Python loop, bit for bit.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def command_apply_ticks(packets: Sequence[tuple[int, int, np.ndarray]], held_since: int, applied_step: float) -> list[int]:
    """The ticks at which the replica, reading the command channel every tick, gets a new
    action: ``packets`` are ``(arrival tick, send tick, payload)`` in arrival order (the
    payload's entry 0 is the action's step number), ``held_since`` the send tick of what the
    receiver holds and ``applied_step`` the step number of the action applied now."""
    ticks: list[int] = []
    for arrival, sent, payload in packets:
        if sent > held_since:  # a late, older packet never overwrites a newer one
            held_since = sent
            if payload[0] != applied_step:
                applied_step = float(payload[0])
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
