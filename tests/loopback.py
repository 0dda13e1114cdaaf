"""Loopback helpers for the tests that open the socket link."""

from __future__ import annotations

import socket


def free_port() -> int:
    """An even free port whose successor is free too (the link uses port and port + 1)."""
    for _ in range(50):
        with socket.socket() as a, socket.socket() as b:
            a.bind(("127.0.0.1", 0))
            port = a.getsockname()[1]
            try:
                b.bind(("127.0.0.1", port + 1))
            except OSError:
                continue
            return int(port)
    raise RuntimeError("no free pair of ports")
