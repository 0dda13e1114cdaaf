"""The operator link over a real network socket: the wire format (:mod:`.packets`) and the
ZeroMQ endpoints with CURVE authentication and a watchdog (:mod:`.socket_link`)."""

from telecoop.link.packets import COMMAND, FEEDBACK, PacketReader, encode
from telecoop.link.socket_link import CurveKeys, LinkEndpoint, keys_from_folder, make_keys, write_key_pair

__all__ = ["COMMAND", "FEEDBACK", "CurveKeys", "LinkEndpoint", "PacketReader", "encode", "keys_from_folder", "make_keys", "write_key_pair"]
