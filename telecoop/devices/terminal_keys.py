"""Keys typed into a terminal as the keyboard device's presses, for the master's station,
which has no viewer: the same keys as in MuJoCo's viewer (:mod:`telecoop.devices.keyboard`),
read from the terminal the station runs in, plus ``q`` to quit.

The terminal is put in cbreak mode (each key is read as it is typed, without echo) while
the reader runs, and restored after. The arrow keys, Page Up / Page Down, Home, End and
Insert arrive as the escape sequences xterm and the Linux console send (ECMA-48 CSI
sequences: ``ESC [ A`` for Up, ``ESC [ 5 ~`` for Page Up...); :class:`KeyDecoder` turns
them, and Enter, into the GLFW key codes the keyboard device takes.
"""

from __future__ import annotations

import os
import select
import sys
import threading
from collections.abc import Callable
from typing import Any, TextIO

from telecoop.devices.keyboard import (
    KEY_DOWN,
    KEY_END,
    KEY_ENTER,
    KEY_HOME,
    KEY_INSERT,
    KEY_LEFT,
    KEY_PAGE_DOWN,
    KEY_PAGE_UP,
    KEY_RIGHT,
    KEY_UP,
)

QUIT = -1  # what the decoder gives for q: not a key of the device, the station's own
SEQUENCES = {
    b"\x1b[A": KEY_UP, b"\x1b[B": KEY_DOWN, b"\x1b[C": KEY_RIGHT, b"\x1b[D": KEY_LEFT,
    b"\x1b[5~": KEY_PAGE_UP, b"\x1b[6~": KEY_PAGE_DOWN,
    b"\x1b[H": KEY_HOME, b"\x1bOH": KEY_HOME, b"\x1b[1~": KEY_HOME,
    b"\x1b[F": KEY_END, b"\x1bOF": KEY_END, b"\x1b[4~": KEY_END,
    b"\x1b[2~": KEY_INSERT, b"\r": KEY_ENTER, b"\n": KEY_ENTER, b"q": QUIT, b"Q": QUIT,
}  # fmt: skip
LONGEST = max(len(sequence) for sequence in SEQUENCES)
POLL_S = 0.05  # s: how often the reader looks for its stop between keys


class KeyDecoder:
    """Bytes typed at a terminal -> key codes (:data:`SEQUENCES`), keeping a sequence split
    across two reads for the next; bytes of no known sequence are dropped."""

    def __init__(self) -> None:
        self._pending = b""

    def feed(self, data: bytes) -> list[int]:
        self._pending += data
        keys = []
        while self._pending:
            match = next((s for s in SEQUENCES if self._pending.startswith(s)), None)
            if match is not None:
                keys.append(SEQUENCES[match])
                self._pending = self._pending[len(match) :]
            elif any(s.startswith(self._pending) for s in SEQUENCES) and len(self._pending) < LONGEST:
                break  # the start of a sequence: wait for the rest
            else:
                self._pending = self._pending[1:]
        return keys


class TerminalKeys:
    """Reads ``terminal`` (stdin by default) on a thread while started: each key goes to
    ``on_key`` (a GLFW code), ``q`` sets :attr:`quit_requested`. RuntimeError at
    :meth:`start` where ``terminal`` is not a terminal."""

    def __init__(self, on_key: Callable[[int], None], terminal: TextIO | None = None) -> None:
        self.on_key = on_key
        self.terminal = sys.stdin if terminal is None else terminal
        self.quit_requested = False
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._saved: Any = None

    def start(self) -> None:
        import termios
        import tty

        if not self.terminal.isatty():
            raise RuntimeError("the keyboard at the station reads the terminal it runs in, and stdin is not a terminal")
        descriptor = self.terminal.fileno()
        self._saved = termios.tcgetattr(descriptor)
        tty.setcbreak(descriptor)
        self._thread = threading.Thread(target=self._read, args=(descriptor,), daemon=True)
        self._thread.start()

    def _read(self, descriptor: int) -> None:
        decoder = KeyDecoder()
        while not self._stop.is_set():
            ready, _, _ = select.select([descriptor], [], [], POLL_S)
            if not ready:
                continue
            for key in decoder.feed(os.read(descriptor, 64)):
                if key == QUIT:
                    self.quit_requested = True
                else:
                    self.on_key(key)

    def stop(self) -> None:
        import termios

        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=1.0)
        if self._saved is not None:
            termios.tcsetattr(self.terminal.fileno(), termios.TCSADRAIN, self._saved)
            self._saved = None
