"""The Reach protocol's codec, the bottom of ``bravo7.reach``: packet ids, modes, device ids, the
joints' devices, ``Packet`` and its frame (``encode``, ``decode``; the COBS and CRC are bravo7's Rust
core, ``bravo7_core::reach``). The client (``_client``) and the virtual arm (``_virtual_arm``) sit
above it, ``bravo7.reach`` (the public names, with the doctest) above them. See docs/protocol.md.
"""

from __future__ import annotations

import enum
import struct
from dataclasses import dataclass
from typing import Sequence

from bravo7._bravo7 import ArgumentError, _reach_constants, _reach_decode, _reach_encode

__all__ = [
    "Packet",
    "encode",
    "decode",
    "PacketId",
    "Mode",
    "Device",
    "JOINT_DEVICES",
    "MAX_JOINTS",
    "joint_devices",
    "POSITION",
    "VELOCITY",
    "CURRENT",
    "REQUEST",
    "MODE",
]

# The core's constants (``_reach_constants()``), written out for readers and type checkers; a test
# checks they are the core's.
class PacketId(enum.IntEnum):
    """Packet ids (``bravo7_core::reach::packet_id``; docs/protocol.md lists them with their payloads)."""

    MODE = 0x01
    VELOCITY = 0x02
    POSITION = 0x03
    CURRENT = 0x05
    TORQUE = 0x0b
    INDEXED_POSITION = 0x0d
    RELATIVE_POSITION = 0x0e
    POSITION_LIMITS = 0x10
    VELOCITY_LIMITS = 0x11
    CURRENT_LIMITS = 0x12
    SAVE = 0x50
    REQUEST = 0x60
    SERIAL_NUMBER = 0x61
    MODEL_NUMBER = 0x62
    HUMIDITY = 0x65
    TEMPERATURE = 0x66
    HARDWARE_STATUS = 0x68
    SOFTWARE_VERSION = 0x6c
    PRESSURE = 0x6e
    VOLTAGE = 0x90
    HEARTBEAT_PACKETS = 0x91
    HEARTBEAT_FREQUENCY = 0x92
    KM_END_POS = 0xa1
    KM_END_VEL = 0xa2
    BOX_OBSTACLE_1 = 0xa5
    BOX_OBSTACLE_2 = 0xa6
    BOX_OBSTACLE_3 = 0xa7
    BOX_OBSTACLE_4 = 0xa8
    CYLINDER_OBSTACLE_1 = 0xab
    CYLINDER_OBSTACLE_2 = 0xac
    CYLINDER_OBSTACLE_3 = 0xad
    CYLINDER_OBSTACLE_4 = 0xae
    COLLISION_FLAG = 0xaf
    COLLISION_COORDINATES = 0xb1
    KM_END_VEL_LOCAL = 0xcb
    FORCE_TORQUE = 0xd8


class Mode(enum.IntEnum):
    """Operating modes, the MODE packet's byte."""

    STANDBY = 0x00
    DISABLE = 0x01
    POSITION = 0x02
    VELOCITY = 0x03
    CURRENT = 0x04
    INDEXED_RELATIVE_POSITION = 0x13
    KINEMATIC_POSITION = 0x17
    KINEMATIC_VELOCITY = 0x18
    KINEMATIC_VELOCITY_END_EFFECTOR = 0x1a
    POSITION_HOLD = 0x1d
    PASSIVE = 0x26


class Device(enum.IntEnum):
    """Device ids of the Bravo 7 (0x01 jaws … 0x07 base, 0x0D router, 0x0E base computer, 0xFF all)."""

    JAWS = 0x01
    WRIST_ROTATE = 0x02
    BASE_ROTATE = 0x07
    ROUTER = 0x0d
    COMPUTER = 0x0e
    ALL = 0xff


_CONSTANTS = _reach_constants()
#: The device of each Bravo 7 joint, base to wrist: joint i (0-based) is device 0x07 − i (any arm:
#: ``joint_devices(dof)``).
JOINT_DEVICES: tuple[int, ...] = tuple(_CONSTANTS["joint_devices"])
#: The most joints a Reach arm's devices number: 0x02..0x07.
MAX_JOINTS = 6


def joint_devices(dof: int) -> tuple[int, ...]:
    """The device of each joint of an arm of ``dof`` joints (1 to 6), base to wrist: joint ``i``
    (0-based) is device ``dof + 1 − i``; the jaws are 0x01. ``joint_devices(6) == JOINT_DEVICES``
    (the Bravo 7: 0x07..0x02); ``joint_devices(4)`` is the Bravo 5's and the Alpha 5's 0x05..0x02."""
    if isinstance(dof, bool) or not isinstance(dof, int) or not 1 <= dof <= MAX_JOINTS:
        raise ArgumentError(f"dof: expected a joint count from 1 to {MAX_JOINTS} (devices 0x02..0x07), got {dof!r}")
    return tuple(dof + 1 - i for i in range(dof))


# Packet ids used most, as plain names.
MODE = int(PacketId.MODE)
VELOCITY = int(PacketId.VELOCITY)
POSITION = int(PacketId.POSITION)
CURRENT = int(PacketId.CURRENT)
REQUEST = int(PacketId.REQUEST)


@dataclass(frozen=True)
class Packet:
    """One packet: ``device_id`` (0x01 jaws … the base: 0x07 on a Bravo 7, 0x05 on a Bravo 5 or an
    Alpha 5; 0xFF all), ``packet_id`` and ``data``."""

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

