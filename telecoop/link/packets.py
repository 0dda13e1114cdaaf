"""The wire format of the operator link: one channel sample per packet, checked on arrival.

A packet is a fixed header and a payload of float64s, little-endian::

    magic b"TCLK" | version u8 | kind u8 | reserved u16 | sequence u64 | sent_at f64 | n u32 | n x f64

``kind`` is the direction (``COMMAND``: master to replica, the master's state; ``FEEDBACK``:
replica to master, the measured wrench), ``sequence`` counts the sender's packets from 1,
``sent_at`` is the sender's clock (``time.time()``, s) at sending, for the measured delay.
A receiver keeps only what it can trust: a packet of the wrong length, magic, version or
kind, of another payload size, with a non-finite number, or not newer than the newest
accepted (late, duplicated or replayed) is dropped and counted by reason, never applied.
"""

from __future__ import annotations

import struct
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

MAGIC = b"TCLK"
VERSION = 1
COMMAND, FEEDBACK = 1, 2
HEADER = struct.Struct("<4sBBHQdI")
DROP_REASONS = ("length", "magic", "version", "kind", "size", "not_finite", "out_of_order")


def encode(kind: int, sequence: int, sent_at: float, payload: np.ndarray) -> bytes:
    """The packet of one sample (``payload``: 1-D, converted to float64)."""
    values = np.ascontiguousarray(payload, dtype="<f8").ravel()
    return HEADER.pack(MAGIC, VERSION, kind, 0, sequence, sent_at, values.size) + values.tobytes()


@dataclass
class Packet:
    """An accepted packet."""

    sequence: int
    sent_at: float
    payload: np.ndarray


@dataclass
class PacketReader:
    """Accepts the packets of one direction (``kind``, payloads of ``size`` values) in
    order, and counts what it drops (:data:`DROP_REASONS`)."""

    kind: int
    size: int
    newest: int = 0  # the sequence of the newest accepted packet
    dropped: Counter[str] = field(default_factory=Counter)

    def accept(self, data: bytes) -> Packet | None:
        """The packet in ``data`` if it is well formed, of this direction and newer than
        every one accepted so far; else None (counted)."""
        reason = self._check(data)
        if reason is not None:
            self.dropped[reason] += 1
            return None
        _, _, _, _, sequence, sent_at, n = HEADER.unpack_from(data)
        payload = np.frombuffer(data, dtype="<f8", count=n, offset=HEADER.size).astype(np.float64)
        if not np.all(np.isfinite(payload)) or not np.isfinite(sent_at):
            self.dropped["not_finite"] += 1
            return None
        if sequence <= self.newest:
            self.dropped["out_of_order"] += 1
            return None
        self.newest = sequence
        return Packet(sequence, sent_at, payload)

    def _check(self, data: bytes) -> str | None:
        if len(data) != HEADER.size + 8 * self.size:
            return "length"
        magic, version, kind, _, _, _, n = HEADER.unpack_from(data)
        if magic != MAGIC:
            return "magic"
        if version != VERSION:
            return "version"
        if kind != self.kind:
            return "kind"
        if n != self.size:
            return "size"
        return None
