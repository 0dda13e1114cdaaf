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
(:meth:`~telecoop_envs.env.TeleCoopEnv.after_tool_command`).

All are worked out at the step's start from the channel's state and the step's loss and
jitter draws (:class:`telecoop_envs.teleop.channel.DelayChannel`), so the packets, draws
and what the operator sees are those of the Python loop, bit for bit.
"""

from __future__ import annotations

import numpy as np

from controllers.compiled import kernel


@kernel
def value_change_ticks(arrival: np.ndarray, sent: np.ndarray, values: np.ndarray, held_since: int, value: float) -> np.ndarray:
    """The ticks (int64, ascending) at which a value the receiver holds, reading the
    channel every tick, changes from ``value`` (the via-point command's step number: a new
    action; the haptic command's tool). The packets are given in arrival order by their
    ``arrival`` and ``sent`` ticks (int64) and the ``values`` (float) they carry;
    ``held_since`` is the send tick of what the receiver holds."""
    ticks = np.empty(arrival.shape[0], dtype=np.int64)
    n = 0
    for k in range(arrival.shape[0]):
        if sent[k] > held_since:  # a late, older packet never overwrites a newer one
            held_since = sent[k]
            if values[k] != value:
                value = values[k]
                if n == 0 or ticks[n - 1] != arrival[k]:
                    ticks[n] = arrival[k]
                    n += 1
    return ticks[:n]


@kernel
def feedback_samples_seen(sends: np.ndarray, travel: np.ndarray, step_end: int, step_ticks: int) -> np.ndarray:
    """For each sample of a step (send ticks ``sends``, ascending; ``travel`` its ticks to
    arrival, ``LOST`` (-1) if lost; both int64), whether the operator, who reads the channel
    at the step ends ``step_end + k * step_ticks`` (k = 0, 1, ...), can see it before a
    newer sample of the step overtakes it."""
    seen = np.zeros(sends.shape[0], dtype=np.bool_)
    overtaken_at = np.iinfo(np.int64).max  # the first arrival of any newer sample
    for j in range(sends.shape[0] - 1, -1, -1):
        if travel[j] < 0:
            continue
        arrival = sends[j] + travel[j]
        read = step_end + step_ticks * max(0, -(-(arrival - step_end) // step_ticks))  # the first step end >= arrival
        seen[j] = read < overtaken_at
        overtaken_at = min(overtaken_at, arrival)
    return seen
