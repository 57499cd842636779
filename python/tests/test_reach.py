"""The Reach protocol codec from Python, against the protocol document's example frame and against
a client written by someone else (pybravo, installed by the test setup): the same bytes for the
same packets, and each reads the other's frames."""

import numpy as np
import pytest

import bravo7
from bravo7 import reach

pybravo_packet = pytest.importorskip("pybravo.protocol.packet")
from pybravo.protocol.device_id import DeviceID  # noqa: E402
from pybravo.protocol.packet_id import PacketID  # noqa: E402

DOCUMENT_EXAMPLE = bytes([0x09, 0x9E, 0xEF, 0x83, 0x40, 0x03, 0x01, 0x08, 0xB8, 0x00])


def test_the_documents_example_frame():
    packet = reach.decode(DOCUMENT_EXAMPLE)
    assert (packet.device_id, packet.packet_id) == (0x01, reach.POSITION)
    assert packet.floats()[0] == pytest.approx(4.123, abs=1e-6)
    assert reach.encode(reach.Packet.from_floats(0x01, reach.POSITION, [4.123])) == DOCUMENT_EXAMPLE


def random_packets(count, seed):
    rng = np.random.default_rng(seed)
    devices, packets = list(DeviceID), list(PacketID)
    for _ in range(count):
        device = devices[rng.integers(len(devices))]
        packet = packets[rng.integers(len(packets))]
        data = bytes(rng.integers(0, 256, rng.integers(0, 61), dtype=np.uint8))
        yield device, packet, data


def test_pybravo_encodes_10000_random_packets_to_the_same_bytes_and_each_reads_the_other():
    for device, packet, data in random_packets(10_000, 3):
        theirs = pybravo_packet.Packet(device, packet, data).encode()
        ours = reach.encode(reach.Packet(device.value, packet.value, data))
        assert ours == theirs, (device, packet, data.hex())
        assert reach.decode(theirs) == reach.Packet(device.value, packet.value, data)
        back = pybravo_packet.Packet.decode(ours)
        assert (back.device_id, back.packet_id, back.data) == (device, packet, data)


def test_bad_frames_are_protocol_errors_saying_why():
    frame = bytearray(DOCUMENT_EXAMPLE)
    frame[3] ^= 0x01
    with pytest.raises(bravo7.ProtocolError, match="CRC"):
        reach.decode(bytes(frame))
    with pytest.raises(bravo7.ProtocolError, match="frame of 2 bytes"):
        reach.decode(b"\x01\x00")
    with pytest.raises(bravo7.ProtocolError, match="COBS"):
        reach.decode(b"\x09\x00\xef\x83\x40\x03\x01\x08\xb8\x00")
    with pytest.raises(bravo7.ArgumentError, match="data: 61 data bytes"):
        reach.encode(reach.Packet(1, 2, bytes(61)))
    with pytest.raises(bravo7.ArgumentError, match="device_id: expected an integer in 0..=255, got 256"):
        reach.encode(reach.Packet(256, 2, b""))
    assert issubclass(bravo7.ProtocolError, ValueError)


def test_a_stream_of_several_frames_is_split_across_reads():
    frames = [reach.encode(reach.Packet.from_floats(d, reach.POSITION, [0.25 * d])) for d in (1, 2, 3)]
    stream = b"".join(frames)
    reader = reach.FrameReader()
    got = reader.feed(stream[:13]) + reader.feed(stream[13:])
    assert [reach.decode(f).device_id for f in got] == [1, 2, 3]
    assert reader.feed(b"\x55" * 200 + b"\x00") == [] and reader.oversized == 1


def test_the_python_enums_are_the_cores_constants():
    from bravo7._bravo7 import _reach_constants

    constants = _reach_constants()
    for enum_type, key in ((reach.PacketId, "packet_ids"), (reach.Mode, "modes"), (reach.Device, "devices")):
        assert {m.name: int(m) for m in enum_type} == constants[key]
    assert reach.JOINT_DEVICES == (0x07, 0x06, 0x05, 0x04, 0x03, 0x02)


def test_the_devices_of_an_arm_of_n_joints_are_the_jaws_then_wrist_to_base():
    assert reach.joint_devices(6) == reach.JOINT_DEVICES
    assert reach.joint_devices(4) == (0x05, 0x04, 0x03, 0x02)  # the Bravo 5's and the Alpha 5's
    assert reach.joint_devices(1) == (0x02,)
    for bad in (0, 7, True, 4.0, "4"):
        with pytest.raises(bravo7.ArgumentError, match=rf"dof: expected a joint count from 1 to 6 .*got {bad!r}"):
            reach.joint_devices(bad)


def test_each_preset_has_its_documents_torque_per_amp():
    # Written out from the documents: V2.0 Table 6 (Bravo 7) and Table 12 (Bravo 5), Kt × 120; Alpha
    # V7 Table 4, Kt × Gr.
    bravo7_table = [26.64, 26.64, 25.8, 25.8, 25.8, 25.08]
    for name in ("thesis", "bravo7", "bravo7_mk2", "bravo7_mk2_ft"):
        assert reach.torque_per_amp(name) == pytest.approx(bravo7_table, rel=1e-12)
    assert reach.TORQUE_PER_AMP == pytest.approx(bravo7_table, rel=1e-12)
    assert reach.torque_per_amp("bravo5_mk2") == pytest.approx([26.64, 26.64, 25.8, 25.08], rel=1e-12)
    assert reach.torque_per_amp(bravo7.Robot.alpha5()) == pytest.approx([23.50896, 23.50896, 23.50896, 9.22484], rel=1e-12)
    for name in bravo7.PRESETS:
        assert reach.torque_per_amp(name).shape == (bravo7.Robot.preset(name).dof,)
    with pytest.raises(bravo7.ArgumentError, match=r"robot: expected a Robot or a preset name \(thesis, .*\), got 'my_arm'"):
        reach.torque_per_amp("my_arm")
    # The table is the model's: a renamed preset keeps it, a URDF model has none.
    renamed = bravo7.Robot.from_urdf(bravo7.Robot.alpha5().to_urdf(), tip_link="tool")
    with pytest.raises(bravo7.ArgumentError, match=r"robot: '.*' carries no actuators"):
        reach.torque_per_amp(renamed)
    assert bravo7.Robot.alpha5().torque_constant == pytest.approx([0.0134, 0.0134, 0.0134, 0.0271], rel=1e-12)
    assert bravo7.Robot.alpha5().gear_ratio == pytest.approx([1754.4, 1754.4, 1754.4, 340.4], rel=1e-12)


def test_the_kinematic_position_packet_is_extrinsic_roll_pitch_yaw():
    """``Arm.command_pose``'s six floats, against a rotation built here from the angles (x, then y,
    then z, about fixed axes), on random poses; a pose that is no rigid transform is named."""
    from bravo7._bravo7 import _reach_pose_to_end_pos

    rng = np.random.default_rng(3)
    for _ in range(200):
        roll, pitch, yaw = rng.uniform(-3.1, 3.1), rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1)
        cx, sx, cy, sy, cz, sz = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
        rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
        rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = rz @ ry @ rx, rng.uniform(-1, 1, 3)
        got = _reach_pose_to_end_pos(pose)
        assert got == pytest.approx([*(pose[:3, 3] * 1e3), yaw, pitch, roll], abs=1e-9)
    with pytest.raises(bravo7.ArgumentError, match="pose"):
        _reach_pose_to_end_pos(np.diag([2.0, 1.0, 1.0, 1.0]))
