"""The operator link over a real socket (ZeroMQ): the channel's two directions between a
master process and a replica process, on one machine or two.

Each side has a sending and a receiving socket (PUSH and PULL), both with ZeroMQ's
``CONFLATE``: a queue holds only the newest message, which is the simulated channel's
hold (the receiver applies the newest sample that has arrived, never a backlog). The
replica binds; the master connects.

Safety, because a socket that moves a robot must let no one in by accident:

- **Localhost unless told otherwise.** The replica binds ``127.0.0.1``; binding any other
  address needs CURVE keys (ValueError without them).
- **Authenticated and encrypted when keys are given** (ZeroMQ's CURVE, RFC 26): the
  replica is the CURVE server with its secret key and accepts only the master public keys
  it is given (a ZAP handler refuses any other); the master needs the replica's public
  key. Make keys with :func:`make_keys`, or as certificate files with
  :func:`write_key_pair` (``telecoop keys``: the secret key readable by its owner alone,
  mode 0600), and load a side's with :func:`keys_from_folder`, which refuses a secret key
  that others can read.
- **Packets are checked** (:mod:`telecoop.link.packets`): malformed, oversized,
  non-finite, or out-of-order packets are dropped and counted, and the held sample does
  not change. **Sessions**: each endpoint sends under a random session id; a receiver
  follows one session and lets another take over only once the followed one has been
  quiet for ``watchdog_s`` (a restarted process reconnects at once, a forged sequence
  number locks no one out), and the replica follows a new master only after its clutch
  has been released and pressed again. ZeroMQ itself drops a peer that sends a message over ``MAX_MESSAGE_BYTES``.
- **A watchdog**: :attr:`LinkEndpoint.stale` turns True when no valid packet has arrived
  for ``watchdog_s``; the replica then holds its set-point and says so.

The delay is measured, not drawn: each packet carries its send time, and
:attr:`LinkEndpoint.age_s` is the held sample's age (exact on one machine; across two it
needs synchronised clocks, e.g. NTP or PTP).
"""

from __future__ import annotations

import contextlib
import ipaddress
import os
import pathlib
import time
from dataclasses import dataclass
from typing import Any
from urllib.parse import urlsplit

import numpy as np

from telecoop.link.packets import COMMAND, FEEDBACK, PacketReader, encode, new_session_id

LOCALHOST = "127.0.0.1"
DEFAULT_PORT = 5757  # commands; feedback on the next port
MAX_MESSAGE_BYTES = 65536  # far above a packet (a few hundred bytes); a larger message drops its peer
WATCHDOG_S = 0.1  # s: ten missed packets at 100 Hz
ROLES = ("master", "replica")
SECRET_KEY_MODE = 0o600  # a secret key file: its owner reads and writes it, no one else


def _zmq() -> Any:
    try:
        import zmq
    except ImportError as exc:
        raise ImportError('the socket link needs pyzmq: pip install -e ".[teleop]"') from exc
    return zmq


@dataclass(frozen=True)
class CurveKeys:
    """CURVE keys (Z85 text, 40 characters each) for one side of a link.

    Attributes:
        public, secret: this side's key pair.
        peers: the replica: the master public keys it accepts; the master: the replica's
            public key (one).
    """

    public: bytes
    secret: bytes
    peers: tuple[bytes, ...]

    def __post_init__(self) -> None:
        for name, key in (("public", self.public), ("secret", self.secret), *(("peer", p) for p in self.peers)):
            if not (isinstance(key, bytes) and len(key) == 40):
                raise ValueError(f"a CURVE {name} key is 40 bytes of Z85 text, got {key!r}")
        if not self.peers:
            raise ValueError("CURVE keys need at least one peer public key")


def make_keys() -> tuple[bytes, bytes]:
    """A new CURVE key pair (public, secret), Z85 text."""
    public, secret = _zmq().curve_keypair()
    return bytes(public), bytes(secret)


def write_key_pair(folder: str | os.PathLike[str], name: str) -> tuple[pathlib.Path, pathlib.Path]:
    """Write a new CURVE key pair as ZeroMQ certificates, ``<name>.key`` (public, to hand
    to the other side) and ``<name>.key_secret`` (keep it); returns their paths."""
    from zmq import auth

    pathlib.Path(folder).mkdir(parents=True, exist_ok=True)
    previous = os.umask(0o077)  # the secret is never readable by others, not even for an instant
    try:
        public, secret = auth.create_certificates(str(folder), name)
    finally:
        os.umask(previous)
    os.chmod(secret, SECRET_KEY_MODE)
    os.chmod(public, 0o644)  # the public key is for handing out
    return pathlib.Path(public), pathlib.Path(secret)


def keys_from_folder(folder: str | os.PathLike[str], role: str) -> CurveKeys:
    """A side's keys from a folder of certificates: its own pair ``<role>.key_secret``,
    and the peers' public keys, for the replica every ``*.key`` but its own (the masters
    it accepts), for the master ``replica.key``. ValueError naming a missing file."""
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r}; choose one of {ROLES}")
    from zmq import auth

    root = pathlib.Path(folder)
    own = root / f"{role}.key_secret"
    if not own.is_file():
        raise ValueError(f"no {own} (make it with: telecoop keys {root} --name {role})")
    mode = own.stat().st_mode & 0o777
    if os.name == "posix" and mode & 0o077:
        raise ValueError(f"{own} is readable by others (mode {mode:o}): chmod 600 {own}, or make new keys")
    public, secret = auth.load_certificate(str(own))
    if role == "master":
        peer = root / "replica.key"
        if not peer.is_file():
            raise ValueError(f"no {peer}: copy the replica's public key there")
        peers: tuple[bytes, ...] = (bytes(auth.load_certificate(str(peer))[0]),)
    else:
        peers = tuple(bytes(auth.load_certificate(str(p))[0]) for p in sorted(root.glob("*.key")) if p.name != "replica.key")
        if not peers:
            raise ValueError(f"no master public keys (*.key) in {root}: copy each master's there")
    assert secret is not None
    return CurveKeys(bytes(public), bytes(secret), peers)


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class LinkEndpoint:
    """One side of the link: sends this side's samples, holds the newest valid sample of
    the other side.

    Args:
        role: "replica" (binds; receives commands, sends feedback) or "master" (connects;
            the other way round).
        command_size, feedback_size: the payload sizes, float64s.
        host: the replica's address (default localhost); the port ``port`` carries the
            commands and ``port + 1`` the feedback.
        keys: CURVE keys; needed to bind or connect beyond the loopback interface.
        watchdog_s: after this long without a valid packet the link is :attr:`stale`.
    """

    def __init__(
        self,
        role: str,
        *,
        command_size: int,
        feedback_size: int,
        host: str = LOCALHOST,
        port: int = DEFAULT_PORT,
        keys: CurveKeys | None = None,
        watchdog_s: float = WATCHDOG_S,
    ) -> None:
        if role not in ROLES:
            raise ValueError(f"unknown role {role!r}; choose one of {ROLES}")
        if keys is None and not _is_loopback(host):
            raise ValueError(f"a link beyond this machine ({host}) must be authenticated and encrypted: give CURVE keys")
        if not (isinstance(port, int) and 0 < port < 65535):
            raise ValueError(f"port must be in 1..65534 (it and the next one are used), got {port!r}")
        if not watchdog_s > 0.0:
            raise ValueError(f"watchdog_s must be > 0, got {watchdog_s}")
        zmq = _zmq()
        self.role, self.watchdog_s = role, float(watchdog_s)
        replica = role == "replica"
        self._sizes = {"send": feedback_size if replica else command_size, "receive": command_size if replica else feedback_size}
        self._send_kind = FEEDBACK if replica else COMMAND
        self.reader = PacketReader(COMMAND if replica else FEEDBACK, self._sizes["receive"], takeover_s=self.watchdog_s)
        self.session_id = new_session_id()  # this endpoint's: every packet it sends carries it
        self._context = zmq.Context()
        self._authenticator: Any = None
        if replica and keys is not None:
            from zmq.auth.thread import ThreadAuthenticator

            self._authenticator = ThreadAuthenticator(self._context)
            self._authenticator.start()
            allowed = set(keys.peers)
            self._authenticator.configure_curve_callback("*", credentials_provider=_AllowList(allowed))
        self._receiver = self._context.socket(zmq.PULL)
        self._sender = self._context.socket(zmq.PUSH)
        for socket in (self._receiver, self._sender):
            socket.setsockopt(zmq.CONFLATE, 1)
            socket.setsockopt(zmq.LINGER, 0)
            socket.setsockopt(zmq.MAXMSGSIZE, MAX_MESSAGE_BYTES)
            if keys is not None:
                socket.curve_publickey, socket.curve_secretkey = keys.public, keys.secret
                if replica:
                    socket.curve_server = True
                else:
                    socket.curve_serverkey = keys.peers[0]
            if ":" in host:  # an IPv6 address
                socket.setsockopt(zmq.IPV6, 1)
        incoming, outgoing = (port, port + 1) if replica else (port + 1, port)
        where = f"[{host}]" if ":" in host else host
        try:
            for socket, socket_port in ((self._receiver, incoming), (self._sender, outgoing)):
                address = f"tcp://{where}:{socket_port}"
                (socket.bind if replica else socket.connect)(address)
        except zmq.ZMQError as exc:
            self.close()
            raise ValueError(f"cannot {'bind' if replica else 'connect to'} {address}: {exc.strerror}") from exc
        self._sequence = 0
        self.held = np.zeros(self._sizes["receive"])
        self.held_sent_at = float("nan")
        self._last_valid = time.monotonic()
        self.received = 0

    @classmethod
    def for_address(cls, role: str, address: str, **kwargs: Any) -> LinkEndpoint:
        """An endpoint for ``tcp://host:port``."""
        parts = urlsplit(address)
        if parts.scheme != "tcp" or parts.hostname is None or parts.port is None:
            raise ValueError(f"a link address is tcp://host:port, got {address!r}")
        return cls(role, host=parts.hostname, port=parts.port, **kwargs)

    def send(self, payload: np.ndarray) -> None:
        """Send this side's newest sample (the oldest unsent one is replaced: CONFLATE)."""
        values = np.asarray(payload, dtype=np.float64)
        if values.shape != (self._sizes["send"],):
            raise ValueError(f"a {self.role} sends {self._sizes['send']} values, got shape {values.shape}")
        self._sequence += 1
        zmq = _zmq()
        with contextlib.suppress(zmq.Again):  # no peer yet: the sample is lost, as on a link that is down
            self._sender.send(encode(self._send_kind, self.session_id, self._sequence, time.time(), values), zmq.NOBLOCK)

    def poll(self) -> bool:
        """Take in what has arrived; True if a new valid sample is now held."""
        zmq = _zmq()
        updated = False
        while True:
            try:
                data = self._receiver.recv(zmq.NOBLOCK)
            except zmq.Again:
                break
            packet = self.reader.accept(data)
            if packet is not None:
                self.held[:] = packet.payload
                self.held_sent_at = packet.sent_at
                self._last_valid = time.monotonic()
                self.received += 1
                updated = True
        return updated

    @property
    def session(self) -> int:
        """The other side's session whose samples are held (0 before the first): it changes
        when a restarted process takes over from a quiet one."""
        return self.reader.session or 0

    @property
    def stale(self) -> bool:
        """No valid packet for longer than ``watchdog_s`` (or none yet)."""
        return self.received == 0 or time.monotonic() - self._last_valid > self.watchdog_s

    @property
    def quiet_s(self) -> float:
        """How long since the last valid packet arrived (s, this machine's clock; since the
        endpoint was made, before the first)."""
        return time.monotonic() - self._last_valid

    @property
    def age_s(self) -> float:
        """How old the held sample is (s; NaN before the first)."""
        return time.time() - self.held_sent_at

    def close(self) -> None:
        self._receiver.close(0)
        self._sender.close(0)
        if self._authenticator is not None:
            self._authenticator.stop()
        self._context.term()


class _AllowList:
    """ZAP's CURVE callback: the master public keys the replica accepts."""

    def __init__(self, allowed: set[bytes]) -> None:
        self._allowed = allowed

    def callback(self, domain: str, key: bytes) -> bool:
        from zmq.utils import z85

        return z85.encode(key) in self._allowed or key in self._allowed
