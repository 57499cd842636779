"""The Reach serial protocol (Reach System communication protocol v1.12.5): packets, their frames
on the wire, and a stream reader. The codec is bravo7's Rust core (``bravo7_core::reach``).

A packet is ``[data][packet id][device id][length][crc8]``, COBS-encoded and ended by ``0x00``;
floats are little-endian ``f32``; a packet holds at most 60 data bytes. See docs/protocol.md.

>>> from bravo7 import reach
>>> frame = reach.encode(reach.Packet.from_floats(0x01, reach.POSITION, [4.123]))
>>> frame.hex(" ")
'09 9e ef 83 40 03 01 08 b8 00'
>>> reach.decode(frame).floats()
(4.123000144958496,)
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Sequence

from bravo7._bravo7 import FrameReader, ProtocolError, _reach_decode, _reach_encode

__all__ = ["Packet", "encode", "decode", "FrameReader", "ProtocolError", "POSITION", "VELOCITY", "CURRENT", "REQUEST", "MODE"]

# Packet ids used most (the document's section 5 lists them all).
MODE = 0x01
VELOCITY = 0x02
POSITION = 0x03
CURRENT = 0x05
REQUEST = 0x60


@dataclass(frozen=True)
class Packet:
    """One packet: ``device_id`` (0x01 jaws … 0x07 base, 0xFF all), ``packet_id`` and ``data``."""

    device_id: int
    packet_id: int
    data: bytes = b""

    @classmethod
    def from_floats(cls, device_id: int, packet_id: int, values: Sequence[float]) -> "Packet":
        """A packet whose data are ``values`` as little-endian ``f32``."""
        return cls(device_id, packet_id, struct.pack(f"<{len(values)}f", *values))

    def floats(self) -> tuple[float, ...]:
        """The data read as little-endian ``f32`` (a trailing partial value is ignored)."""
        count = len(self.data) // 4
        return struct.unpack(f"<{count}f", self.data[: 4 * count])


def encode(packet: Packet) -> bytes:
    """The frame of ``packet`` (COBS, then ``0x00``)."""
    return _reach_encode(packet.device_id, packet.packet_id, bytes(packet.data))


def decode(frame: bytes) -> Packet:
    """The packet of one frame (with or without its ``0x00``); a bad frame is a ``ProtocolError``."""
    device_id, packet_id, data = _reach_decode(bytes(frame))
    return Packet(device_id, packet_id, data)
