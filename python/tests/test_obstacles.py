"""The workspace restrictions over the wire (protocol v1.12.5 §5.4, §5.5): our client and pybravo
against the virtual arm on loopback, the state file across a restart, and the arms without them.
The obstacles are stored, answered and enforced: the arm stops at the 5 mm margin and flags COLLISION
FLAG (docs/virtual-arm.md)."""

from __future__ import annotations

import io
import json
import socket
import struct
import time
import types
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest

import bravo7
from bravo7 import cli
from bravo7.reach import Arm, BoxObstacle, CylinderObstacle, Packet, PacketId, VirtualArm
from conftest import wait_until


# Values chosen to be exact in f32 mm, so the wire's read-back is exact in mm.
BOXES = [
    ([0.25, -0.125, -0.5], [0.5, 0.125, -0.25]),
    ([-0.75, 0.5, 0.0], [-0.5, 0.25, 0.125]),  # corners in either order
    ([0.0625, 0.0625, 0.0625], [1.0, 1.0, 1.0]),
    ([-2.0, -2.0, -0.875], [2.0, 2.0, -0.75]),
]
CYLINDERS = [
    ([0.0, 0.0, -0.5], [0.0, 0.0, -0.25], 0.0625),
    ([0.25, -0.25, 0.0], [0.5, 0.25, 0.375], 0.03125),
    ([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.5),
    ([0.125, 0.125, 0.125], [0.125, 0.125, 0.625], 0.25),
]


def set_every_slot(arm: Arm) -> None:
    for k, (a, b) in enumerate(BOXES):
        arm.set_box_obstacle(k + 1, a, b)
    for k, (a, b, r) in enumerate(CYLINDERS):
        arm.set_cylinder_obstacle(k + 1, a, b, r)


def assert_every_slot(obstacles) -> None:
    assert len(obstacles.boxes) == 4 and len(obstacles.cylinders) == 4
    for k, (a, b) in enumerate(BOXES):
        got = obstacles.boxes[k]
        assert isinstance(got, BoxObstacle), f"box {k + 1}"
        np.testing.assert_array_equal(got.corner1, a)
        np.testing.assert_array_equal(got.corner2, b)
    for k, (a, b, r) in enumerate(CYLINDERS):
        got = obstacles.cylinders[k]
        assert isinstance(got, CylinderObstacle), f"cylinder {k + 1}"
        np.testing.assert_array_equal(got.end1, a)
        np.testing.assert_array_equal(got.end2, b)
        assert got.radius == r


def test_the_client_sets_reads_back_and_clears_every_obstacle():
    with VirtualArm(noise=False) as sim, Arm(sim.url) as arm:
        empty = arm.obstacles()
        assert empty.boxes == (None,) * 4 and empty.cylinders == (None,) * 4
        set_every_slot(arm)
        assert_every_slot(arm.obstacles())
        # Replacing a slot replaces it; the others stay.
        arm.set_box_obstacle(2, [0.1, 0.2, 0.3], [0.4, 0.5, 0.6])
        got = arm.obstacles()
        np.testing.assert_allclose(got.boxes[1].corner1, [0.1, 0.2, 0.3], rtol=1e-7)  # f32 mm on the wire
        np.testing.assert_allclose(got.boxes[1].corner2, [0.4, 0.5, 0.6], rtol=1e-7)
        np.testing.assert_array_equal(got.boxes[0].corner1, BOXES[0][0])
        arm.clear_obstacle("box", 2)
        arm.clear_obstacle("cylinder", 4)
        got = arm.obstacles()
        assert got.boxes[1] is None and got.cylinders[3] is None
        assert got.boxes[0] is not None and got.cylinders[2] is not None
        # The arm stands: nothing refused, "no collision".
        collision = arm.collision()
        assert (collision.kind, collision.actuators, collision.obstacle_id) == ("none", 0, 0)
        np.testing.assert_array_equal(collision.point, [0.0, 0.0, 0.0])
        # The sets and clears are not answered: the arm's counters catch up on its own thread.
        assert wait_until(lambda: sim.status()["counters"]["commands"] == 11, 2.0), sim.status()["counters"]
        assert sim.status()["counters"]["dropped"] == 0


def test_a_malformed_obstacle_sent_raw_is_refused_and_counted():
    with VirtualArm(noise=False) as sim, Arm(sim.url) as arm:
        set_every_slot(arm)
        arm.send(
            Packet.from_floats(0x0E, PacketId.BOX_OBSTACLE_1, [1.0, 2.0, 3.0, 4.0, 5.0]),  # 5 floats
            Packet.from_floats(0x0E, PacketId.BOX_OBSTACLE_2, [1.0, 2.0, 3.0, 1.0, 5.0, 6.0]),  # flat in x
            Packet.from_floats(0x0E, PacketId.CYLINDER_OBSTACLE_1, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, float("nan")]),
            Packet.from_floats(0x0E, PacketId.CYLINDER_OBSTACLE_2, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, -2.0]),  # R < 0
            Packet.from_floats(0x0E, PacketId.CYLINDER_OBSTACLE_3, [1.0, 2.0, 3.0, 1.0, 2.0, 3.0, 2.0]),  # one point
        )
        assert wait_until(lambda: sim.status()["counters"]["dropped"] == 5, 2.0), sim.status()["counters"]
        counters = sim.status()["counters"]
        assert (counters["bad_payload"], counters["non_finite"]) == (4, 1), counters
        assert_every_slot(arm.obstacles())  # nothing half-applied


def test_the_client_names_a_bad_argument_and_sends_nothing():
    with VirtualArm(noise=False) as sim, Arm(sim.url) as arm:
        good = ([0.1, 0.1, 0.1], [0.2, 0.2, 0.2])
        cases = [
            (lambda: arm.set_box_obstacle(0, *good), bravo7.ArgumentError, r"index: expected an obstacle slot 1..=4, got 0"),
            (lambda: arm.set_box_obstacle(5, *good), bravo7.ArgumentError, r"index: .* got 5"),
            (lambda: arm.set_box_obstacle(True, *good), bravo7.ArgumentError, r"index: .* got True"),
            (lambda: arm.set_box_obstacle(1.0, *good), bravo7.ArgumentError, r"index: .* got 1.0"),
            (lambda: arm.set_box_obstacle(1, [0.1, 0.1], good[1]), bravo7.ShapeError, r"corner1: expected a point \[x, y, z\], shape \(3,\)"),
            (lambda: arm.set_box_obstacle(1, good[0], [0.2, np.nan, 0.2]), bravo7.NonFiniteError, r"corner2: expected finite coordinates"),
            (lambda: arm.set_box_obstacle(1, good[0], [0.2, 0.1, 0.2]), bravo7.ArgumentError, r"corner1, corner2: expected opposite corners"),
            (lambda: arm.set_box_obstacle(1, [2e4, 0.1, 0.1], good[1]), bravo7.ArgumentError, r"corner1: expected coordinates within ±10000 m"),
            (lambda: arm.set_box_obstacle(1, "abc", good[1]), bravo7.InputTypeError, r"corner1"),
            (lambda: arm.set_cylinder_obstacle(1, good[0], good[0], 0.1), bravo7.ArgumentError, r"end1, end2: expected two distinct end centres"),
            (lambda: arm.set_cylinder_obstacle(1, *good, 0.0), bravo7.ArgumentError, r"radius: expected a finite radius in \(0, 10000\] m, got 0.0"),
            (lambda: arm.set_cylinder_obstacle(1, *good, -0.1), bravo7.ArgumentError, r"radius: .* got -0.1"),
            (lambda: arm.set_cylinder_obstacle(1, *good, float("inf")), bravo7.ArgumentError, r"radius: .* got inf"),
            (lambda: arm.set_cylinder_obstacle(1, *good, True), bravo7.ArgumentError, r"radius: .* got True"),
            (lambda: arm.set_cylinder_obstacle(1, [0.0, 0.0], *good), bravo7.ShapeError, r"end1"),
            (lambda: arm.clear_obstacle("sphere", 1), bravo7.ArgumentError, r"kind: expected 'box' or 'cylinder', got 'sphere'"),
            (lambda: arm.clear_obstacle("box", 9), bravo7.ArgumentError, r"index: .* got 9"),
        ]
        for call, error, message in cases:
            with pytest.raises(error, match=message):
                call()
        time.sleep(0.05)
        assert sim.status()["counters"]["packets"] == 0, "nothing reached the arm"


def test_an_arm_of_four_joints_has_no_workspace_restrictions():
    robot = bravo7.Robot.preset("bravo5_mk2")
    with VirtualArm(robot, noise=False) as sim, Arm(sim.url, robot) as arm:
        for call in (
            lambda: arm.set_box_obstacle(1, [0.1, 0.1, 0.1], [0.2, 0.2, 0.2]),
            lambda: arm.set_cylinder_obstacle(1, [0.1, 0.1, 0.1], [0.2, 0.2, 0.2], 0.1),
            lambda: arm.clear_obstacle("box", 1),
            arm.obstacles,
            arm.collision,
        ):
            with pytest.raises(bravo7.ArgumentError, match=r"'bravo5_mk2' \(4 joints\) has no workspace restrictions"):
                call()
        # Sent raw, the arm counts them as unsupported and answers nothing.
        arm.send(Packet.from_floats(0x0E, PacketId.BOX_OBSTACLE_1, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]))
        with pytest.raises(bravo7.reach.ArmTimeout, match="device 0x0e"):
            arm.request([PacketId.BOX_OBSTACLE_1], (0x0E,), timeout=0.2)
        assert wait_until(lambda: sim.status()["counters"]["unsupported"] == 2, 2.0), sim.status()["counters"]


def test_obstacles_are_kept_across_a_restart_in_the_state_file(tmp_path):
    path = tmp_path / "arm.json"
    with VirtualArm(noise=False, state=path) as sim, Arm(sim.url) as arm:
        assert not path.exists()
        set_every_slot(arm)
        arm.clear_obstacle("cylinder", 2)
        arm.obstacles()  # answered after the packets before it: the file is written by then
        assert sim.status()["state_errors"] == 0
    kept = json.loads(path.read_text())
    # Written in metres, as the docs say (the packets' mm / 1000).
    assert kept["units"] == "m" and kept["box_obstacles"][0] == {"corner1": BOXES[0][0], "corner2": BOXES[0][1]}
    assert kept["cylinder_obstacles"][1] is None
    with VirtualArm(noise=False, state=str(path)) as sim, Arm(sim.url) as arm:
        got = arm.obstacles()
        assert got.cylinders[1] is None
        np.testing.assert_array_equal(got.cylinders[3].end2, CYLINDERS[3][1])
        for k in range(4):
            np.testing.assert_array_equal(got.boxes[k].corner1, BOXES[k][0])


def test_a_malformed_state_file_is_an_error_naming_it(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text('{"format": "bravo7-virtual-arm-state", "version": 1, "units": "mm", "box_obstacles": [null, null, null, null], "cylinder_obstacles": [null, null, null, null]}')
    with pytest.raises(bravo7.ArgumentError, match=r"state file .*broken.json: units: expected \"m\" \(SI\), got \"mm\""):
        VirtualArm(state=path)
    path.write_text("{ not json")
    with pytest.raises(bravo7.ArgumentError, match=r"state file .*broken.json: not a state file"):
        VirtualArm(state=path)
    with pytest.raises(bravo7.ArgumentError, match=r"state: expected a file path \(str or os.PathLike\) or None, got int"):
        VirtualArm(state=3)  # type: ignore[arg-type]
    # The command: one line on stderr, exit 2.
    err, out = io.StringIO(), io.StringIO()
    with redirect_stderr(err), redirect_stdout(out):
        code = cli.main(["virtual-arm", "--udp", "127.0.0.1:0", "--duration", "0.1", "--state", str(path)])
    assert code == 2 and err.getvalue().startswith("bravo7 virtual-arm: state file ") and "broken.json" in err.getvalue(), err.getvalue()


def test_the_command_keeps_obstacles_in_its_state_file(tmp_path):
    path = tmp_path / "arm.json"
    path.write_text(
        json.dumps(
            {
                "format": "bravo7-virtual-arm-state",
                "version": 1,
                "units": "m",
                "box_obstacles": [{"corner1": [0.25, 0.25, 0.25], "corner2": [0.5, 0.5, 0.5]}, None, None, None],
                "cylinder_obstacles": [None] * 4,
            }
        )
    )
    out = io.StringIO()
    with redirect_stdout(out):
        assert cli.main(["virtual-arm", "--udp", "127.0.0.1:0", "--duration", "0.2", "--report-every", "10", "--state", str(path)]) == 0
    assert f"obstacles kept in {path}" in out.getvalue() and "enforced" in out.getvalue()
    assert json.loads(path.read_text())["box_obstacles"][0]["corner2"] == [0.5, 0.5, 0.5]  # loaded, not rewritten away


# -- the enforcement --------------------------------------------------------------------------
READY = np.array([-3.1, 1.6, 1.6, 0.0, 1.6, 0.0])  # bravo7's default start in VirtualArm
MARGIN = 5e-3  # docs/virtual-arm.md


def box_in_joint1_sweep(robot: bravo7.Robot) -> tuple[np.ndarray, np.ndarray]:
    """An 80 mm box where joint 1's sweep takes the tool 0.3 rad on from READY, in f32-exact mm."""
    q = READY.copy()
    q[0] += 0.3
    c = np.round(robot.fk(q)[:3, 3] * 1e3) * 1e-3
    return c - 0.04, c + 0.04


def arm_to_box(robot: bravo7.Robot, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """The smallest signed distance from the arm's objects on its links and tool to the box, m:
    computed here from the robot's collision objects, bravo7.signed_distance and frame_pose."""
    box_pose = np.eye(4)
    box_pose[:3, 3] = (lo + hi) / 2
    box = bravo7.Shape.box(hi - lo)

    def shape(o: dict) -> bravo7.Shape:
        kind = o["shape"]
        if kind == "box":
            return bravo7.Shape.box(o["size"])
        if kind == "sphere":
            return bravo7.Shape.sphere(o["radius"])
        return getattr(bravo7.Shape, kind)(o["radius"], o["length"])

    return min(
        bravo7.signed_distance(shape(o), robot.frame_pose(q, o["frame"]) @ np.asarray(o["placement"]), box, box_pose).distance
        for o in robot.collision_objects
        if o["frame"] > 0
    )


def outside_by(point: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    return float(np.linalg.norm(point - np.clip(point, lo, hi)))


def wait_for(predicate, seconds: float) -> bool:
    """Polls ``predicate`` every 20 ms for at most ``seconds``."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.02)
    return predicate()


def test_the_arm_stops_at_the_margin_of_a_box_flags_it_and_goes_there_once_it_is_cleared():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    lo, hi = box_in_joint1_sweep(robot)
    assert arm_to_box(robot, READY, lo, hi) > 0.05, "the box starts clear of the arm"
    with VirtualArm(robot, noise=False) as sim, Arm(sim.url, robot) as arm:
        arm.set_box_obstacle(1, lo, hi)
        target = READY.copy()
        target[0] += 0.6
        arm.command_position(target)
        assert wait_for(lambda: arm.collision().kind == "obstacle", 5.0), arm.collision()
        time.sleep(0.3)  # held: nothing moves
        q = arm.read().q
        collision = arm.collision()
        assert q[0] < READY[0] + 0.3, f"stopped before the box: q1 = {q[0]}"
        d = arm_to_box(robot, q, lo, hi)
        assert MARGIN - 2e-6 <= d < MARGIN + 2e-3, f"held {d} m from the box"
        assert collision.obstacle_id == PacketId.BOX_OBSTACLE_1 and 1 <= collision.actuators <= 6, collision
        assert 0.0 < outside_by(collision.point, lo, hi) <= MARGIN, f"the collision point {collision.point} is near the box"
        # Cleared and sent again, the arm goes there; the status clears once it moves freely.
        arm.clear_obstacle("box", 1)
        arm.command_position(target)
        assert wait_for(lambda: abs(arm.read().q[0] - target[0]) < 2e-3, 6.0), arm.read().q
        assert arm.collision().kind == "none"
        assert sim.status()["counters"]["dropped"] == 0


def test_current_mode_moves_through_the_box():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    lo, hi = box_in_joint1_sweep(robot)
    with VirtualArm(robot, noise=False) as sim, Arm(sim.url, robot) as arm:
        arm.set_box_obstacle(2, lo, hi)
        sign = np.asarray(robot.encoder_map[0])
        # 0.3 A on joint 1 only (device 0x07, in its reading's sign); the others stay in standby.
        arm.send(Packet.from_floats(0x07, PacketId.CURRENT, [300.0 * sign[0]]))
        deepest = np.inf

        def through() -> bool:
            nonlocal deepest
            q = arm.read().q
            deepest = min(deepest, arm_to_box(robot, q, lo, hi))
            return q[0] > READY[0] + 0.45

        assert wait_for(through, 5.0), arm.read().q
        assert deepest < -0.005, f"went into the box: {deepest} m"
        assert arm.collision().kind == "none"


# -- pybravo, written by someone else ----------------------------------------------------------
@pytest.mark.filterwarnings("ignore:setDaemon:DeprecationWarning")
def test_pybravo_sets_a_box_commands_into_it_and_the_arm_stops_and_flags_it():
    pybravo = pytest.importorskip("pybravo", reason="pybravo is installed by the test extra")
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    lo, hi = box_in_joint1_sweep(robot)
    sign, offset = (np.asarray(a) for a in robot.encoder_map)
    with VirtualArm(robot, noise=False) as sim, Arm(sim.url, robot) as arm:
        driver = pybravo.BravoDriver()
        positions: dict[int, float] = {}
        for pid in pybravo.PacketID:
            driver.attach_callback(pid, lambda packet: None)
        driver.attach_callback(pybravo.PacketID.POSITION, lambda p: positions.__setitem__(int(p.device_id.value), struct.unpack("<f", p.data)[0]))
        host, port = sim.udp_address
        driver.connect(ip=host, port=port)
        try:
            # pybravo's raw packets: the box through 0xFF with its id for the document's box 1, then
            # joint 1 (its ROTATE_BASE, 0x07) 0.6 rad on in the arm's reading.
            mm = [v * 1e3 for v in (*lo, *hi)]
            driver.send(pybravo.Packet(pybravo.DeviceID.ALL_JOINTS, pybravo.PacketID.KM_BOX_OBSTACLE_02, struct.pack("<6f", *mm)))
            assert wait_until(lambda: sim.status()["counters"]["commands"] == 1, 2.0), sim.status()["counters"]
            target = sign[0] * (READY[0] + 0.6 - offset[0])
            driver.send(pybravo.Packet(pybravo.DeviceID.ROTATE_BASE, pybravo.PacketID.POSITION, struct.pack("<f", target)))
            assert wait_for(lambda: arm.collision().kind == "obstacle", 5.0), arm.collision()
            time.sleep(0.3)
            positions.clear()
            driver.send(pybravo.Packet(pybravo.DeviceID.ROTATE_BASE, pybravo.PacketID.REQUEST, bytes([pybravo.PacketID.POSITION.value])))
            assert wait_until(lambda: 0x07 in positions, 2.0)
            q1 = sign[0] * positions[0x07] + offset[0]
            assert q1 < READY[0] + 0.3, f"pybravo reads joint 1 stopped before the box: {q1}"
            collision = arm.collision()
            assert (collision.kind, collision.obstacle_id) == ("obstacle", 0xA5), collision
            # pybravo's REQUEST of the flag and the coordinates (it has no name for 0xAF, 0xB1 or the
            # computer 0x0E, and its receiver cannot decode the answer): its frame, sent from a plain
            # socket, answered as the document lays them out.
            computer = types.SimpleNamespace(value=0x0E)
            frame = pybravo.Packet(computer, pybravo.PacketID.REQUEST, bytes([0xAF, 0xB1])).encode()
            raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            raw.settimeout(1.0)
            try:
                raw.sendto(frame, (host, port))
                replies = {p.packet_id: p for p in (bravo7.reach.decode(raw.recv(256)) for _ in range(2))}
            finally:
                raw.close()
            assert replies[0xAF].data == bytes([3, collision.actuators, 0xA5])
            np.testing.assert_allclose(np.array(replies[0xB1].floats()) * 1e-3, collision.point, atol=1e-6)
        finally:
            driver.disconnect()
            driver.sock.close()


# -- pybravo, written by someone else ----------------------------------------------------------
@pytest.mark.filterwarnings("ignore:setDaemon:DeprecationWarning")
def test_pybravo_sets_obstacles_with_its_own_packet_ids_and_our_client_reads_them():
    pybravo = pytest.importorskip("pybravo", reason="pybravo is installed by the test extra")
    # pybravo 0.1.1 names the document's obstacles 1..4 "02".."05" (the SDK numbers six slots from
    # 0xA3) and has no device 0x0E: it reaches the base computer through 0xFF (every device).
    ids = pybravo.PacketID
    boxes = (ids.KM_BOX_OBSTACLE_02, ids.KM_BOX_OBSTACLE_03, ids.KM_BOX_OBSTACLE_04, ids.KM_BOX_OBSTACLE_05)
    cylinders = (ids.KM_CYLINDER_OBSTACLE_02, ids.KM_CYLINDER_OBSTACLE_03, ids.KM_CYLINDER_OBSTACLE_04, ids.KM_CYLINDER_OBSTACLE_05)
    assert [p.value for p in boxes] == [0xA5, 0xA6, 0xA7, 0xA8] and [p.value for p in cylinders] == [0xAB, 0xAC, 0xAD, 0xAE]
    with VirtualArm(noise=False) as sim, Arm(sim.url) as arm:
        driver = pybravo.BravoDriver()
        for pid in ids:
            driver.attach_callback(pid, lambda packet: None)
        host, port = sim.udp_address
        driver.connect(ip=host, port=port)
        try:
            for k, (a, b) in enumerate(BOXES):
                mm = [v * 1e3 for v in (*a, *b)]
                driver.send(pybravo.Packet(pybravo.DeviceID.ALL_JOINTS, boxes[k], struct.pack("<6f", *mm)))
            for k, (a, b, r) in enumerate(CYLINDERS):
                mm = [v * 1e3 for v in (*a, *b, r)]
                driver.send(pybravo.Packet(pybravo.DeviceID.ALL_JOINTS, cylinders[k], struct.pack("<7f", *mm)))
            assert wait_until(lambda: sim.status()["counters"]["commands"] == 8, 2.0), sim.status()["counters"]
            assert_every_slot(arm.obstacles())
            # pybravo's packet API to the computer itself (a device id it has no name for): a box
            # of zero height is refused whole, counted, and the slot keeps what it held.
            computer = types.SimpleNamespace(value=0x0E)
            driver.send(pybravo.Packet(computer, boxes[0], struct.pack("<6f", 0.0, 0.0, 0.0, 100.0, 100.0, 0.0)))
            assert wait_until(lambda: sim.status()["counters"]["bad_payload"] == 1, 2.0), sim.status()["counters"]
            assert_every_slot(arm.obstacles())
            # Its frames are ours byte for byte (the codec test's claim, here for these packets).
            frame = pybravo.Packet(computer, cylinders[2], struct.pack("<7f", 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0)).encode()
            assert frame == bravo7.reach.encode(Packet.from_floats(0x0E, PacketId.CYLINDER_OBSTACLE_3, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]))
        finally:
            driver.disconnect()
            driver.sock.close()
        # The axes do not count 0xFF obstacle packets as unknown: the computer took them.
        counters = sim.status()["counters"]
        assert counters["dropped"] == 1 and counters["unknown_packet"] == 0, counters
