"""The wire format of the operator link: one channel sample per packet, checked on arrival.

A packet is a fixed header and a payload of float64s, little-endian::

    magic b"TCLK" | version u8 | kind u8 | reserved u16 | session u64 | sequence u64 | sent_at f64 | n u32 | n x f64

``kind`` is the direction (``COMMAND``: master to replica, the master's state; ``FEEDBACK``:
replica to master, the measured wrench), ``session`` is the sending process's random id
(drawn once per endpoint from the operating system's randomness), ``sequence`` counts the
sender's packets of that session from 1, ``sent_at`` is the sender's clock
(``time.time()``, s) at sending, for the measured delay.

A receiver keeps only what it can trust: a packet of the wrong length, magic, version or
kind, of another payload size, with a non-finite number, or not newer than the newest
accepted of its session (late, duplicated or replayed) is dropped and counted by reason,
never applied. It follows one session at a time: a packet of another session is dropped
(``other_session``) while the followed one is live, and takes over once the followed one
has been quiet for ``takeover_s`` (a restarted process reconnects at once; a forged
packet, whatever its sequence number, cannot lock the live session out: to pass the order
check it would need the live session's id, 64 random bits, which CURVE encrypts beyond
loopback).
"""

from __future__ import annotations

import math
import secrets
import struct
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

MAGIC = b"TCLK"
VERSION = 2  # 2: the session id
COMMAND, FEEDBACK = 1, 2
HEADER = struct.Struct("<4sBBHQQdI")
DROP_REASONS = ("length", "magic", "version", "kind", "size", "not_finite", "out_of_order", "other_session")
TAKEOVER_S = 0.1  # s a followed session must be quiet before another takes over (the link's watchdog)


def new_session_id() -> int:
    """A random session id (64 bits from the operating system's randomness; never 0)."""
    return secrets.randbits(64) or 1


def encode(kind: int, session: int, sequence: int, sent_at: float, payload: np.ndarray) -> bytes:
    """The packet of one sample of ``session`` (``payload``: 1-D, converted to float64)."""
    values = np.ascontiguousarray(payload, dtype="<f8").ravel()
    return HEADER.pack(MAGIC, VERSION, kind, 0, session, sequence, sent_at, values.size) + values.tobytes()


@dataclass
class Packet:
    """An accepted packet."""

    session: int
    sequence: int
    sent_at: float
    payload: np.ndarray


@dataclass
class PacketReader:
    """Accepts the packets of one direction (``kind``, payloads of ``size`` values) in
    order within the session it follows, and counts what it drops (:data:`DROP_REASONS`)."""

    kind: int
    size: int
    takeover_s: float = TAKEOVER_S
    session: int | None = None  # the followed session (None before the first packet)
    newest: int = 0  # the sequence of the newest accepted packet of the followed session
    sessions: int = 0  # how many sessions it has followed
    dropped: Counter[str] = field(default_factory=Counter)
    _last_accepted: float = -math.inf

    def accept(self, data: bytes, now: float | None = None) -> Packet | None:
        """The packet in ``data`` if it is well formed, of this direction and newer than
        every one accepted of its session, the followed session or one taking over from a
        session quiet since ``takeover_s`` before ``now`` (monotonic s; default: now);
        else None (counted)."""
        now = time.monotonic() if now is None else now
        reason = self._check(data)
        if reason is not None:
            self.dropped[reason] += 1
            return None
        _, _, _, _, session, sequence, sent_at, n = HEADER.unpack_from(data)
        payload = np.frombuffer(data, dtype="<f8", count=n, offset=HEADER.size).astype(np.float64)
        if not np.all(np.isfinite(payload)) or not np.isfinite(sent_at):
            self.dropped["not_finite"] += 1
            return None
        if session != self.session:
            if now - self._last_accepted <= self.takeover_s:
                self.dropped["other_session"] += 1
                return None
            self.session, self.newest, self.sessions = session, 0, self.sessions + 1
        if sequence <= self.newest:
            self.dropped["out_of_order"] += 1
            return None
        self.newest, self._last_accepted = sequence, now
        return Packet(session, sequence, sent_at, payload)

    def _check(self, data: bytes) -> str | None:
        if len(data) != HEADER.size + 8 * self.size:
            return "length"
        magic, version, kind, _, _, _, _, n = HEADER.unpack_from(data)
        if magic != MAGIC:
            return "magic"
        if version != VERSION:
            return "version"
        if kind != self.kind:
            return "kind"
        if n != self.size:
            return "size"
        return None
