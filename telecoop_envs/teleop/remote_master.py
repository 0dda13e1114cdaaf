"""The master in another process: the replica's side of a real link.

With ``HapticConfig(remote=link)`` the replica runs no master of its own: the master's
state (pose, velocity, clutch, tool, its channel energies: the command payload) comes
from ``link``, the newest sample that has arrived, and the replica's feedback (the
measured wrench and its channel energies) goes back through it. The simulated channel's
delay, jitter and loss still apply on top, at the replica, in both directions. While the
link is :attr:`~RemoteMaster.stale` (no valid packet for the link's watchdog time) the
replica holds its set-point, with no feed-forward force, and says so in
``info["master"]["link_stale"]``. When another master process takes over
(:attr:`~RemoteMaster.session` changes), the replica takes its grasp as released until it
has seen it released: it follows a new master only after a fresh clutch press, never
toward the new master's pose on its own.

The link is the application's (``telecoop.link.LinkEndpoint`` over ZeroMQ); the library
only names what it needs of one.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class RemoteMaster(Protocol):
    """What the replica needs of a link to a master process."""

    held: np.ndarray  # the newest valid command payload received

    @property
    def session(self) -> int:
        """The master process's session the held payload is from: a new value means a new
        master (a restarted process) has taken over."""
        ...

    @property
    def stale(self) -> bool:
        """No valid packet for longer than the link's watchdog time (or none yet)."""
        ...

    def poll(self) -> bool:
        """Take in what has arrived; True if a newer sample is held."""
        ...

    def send(self, payload: np.ndarray) -> None:
        """Send the replica's newest feedback sample."""
        ...
