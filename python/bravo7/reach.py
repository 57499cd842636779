"""The Reach serial protocol (Reach System communication protocol v1.12.5): packets, their frames
on the wire, a stream reader, a virtual arm that speaks it (``VirtualArm``: a Bravo 7, Bravo 5 or
Alpha 5) and a client for the real arm or the virtual one (``Arm``). The codec is bravo7's Rust core (``bravo7_core::reach``),
the virtual arm the ``bravo7-virtual-arm`` crate.

A packet is ``[data][packet id][device id][length][crc8]``, COBS-encoded and ended by ``0x00``;
floats are little-endian ``f32``; a packet holds at most 60 data bytes. Devices of an arm of ``n``
joints: 0x01 the jaws, then joint ``i`` (0-based, base to wrist) is device ``n + 1 − i``
(``joint_devices(n)``: 0x07..0x02 on the Bravo 7, 0x05..0x02 on the Bravo 5 and the Alpha 5). See
docs/protocol.md.

>>> from bravo7 import reach
>>> frame = reach.encode(reach.Packet.from_floats(0x01, reach.POSITION, [4.123]))
>>> frame.hex(" ")
'09 9e ef 83 40 03 01 08 b8 00'
>>> reach.decode(frame).floats()
(4.123000144958496,)
"""


from __future__ import annotations

# Floors, bottom up (scripts/check_layers.py checks them): the codec, then the client and the
# virtual arm; this module only gathers their public names.
from bravo7._bravo7 import FrameReader, ProtocolError
from bravo7._codec import CURRENT, JOINT_DEVICES, MAX_JOINTS, MODE, POSITION, REQUEST, VELOCITY, Device, Mode, Packet, PacketId, decode, encode, joint_devices
from bravo7._client import (
    COLLISION_TYPES,
    OBSTACLE_SLOTS,
    TORQUE_PER_AMP,
    Arm,
    ArmLog,
    ArmState,
    ArmTimeout,
    BoxObstacle,
    Collision,
    CylinderObstacle,
    Obstacles,
    torque_per_amp,
)
from bravo7._virtual_arm import VirtualArm

__all__ = [
    "Packet",
    "encode",
    "decode",
    "FrameReader",
    "ProtocolError",
    "PacketId",
    "Mode",
    "Device",
    "JOINT_DEVICES",
    "MAX_JOINTS",
    "joint_devices",
    "torque_per_amp",
    "VirtualArm",
    "Arm",
    "ArmState",
    "ArmLog",
    "ArmTimeout",
    "BoxObstacle",
    "CylinderObstacle",
    "Obstacles",
    "Collision",
    "COLLISION_TYPES",
    "OBSTACLE_SLOTS",
    "TORQUE_PER_AMP",
    "POSITION",
    "VELOCITY",
    "CURRENT",
    "REQUEST",
    "MODE",
]
