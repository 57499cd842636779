"""The virtual Bravo 7 on loopback: a third-party client (pybravo), our client, and the model.

Every socket is 127.0.0.1, every wait bounded. The servo law the arm runs is written again here,
from docs/virtual-arm.md, and run through ``robot.simulate``: the arm's trace must follow it.
"""

from __future__ import annotations

import re
import struct
import threading
import time

import numpy as np
import pytest

import bravo7
from bravo7.reach import JOINT_DEVICES, Arm, ArmTimeout, Mode, PacketId, VirtualArm
from bravo7._bravo7 import _virtual_arm_constants
from conftest import wait_until

FW = _virtual_arm_constants()
READY = np.array([-3.1, 1.6, 1.6, 0.0, 1.6, 0.0])


def water_robot() -> bravo7.Robot:
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    return robot




# -- pybravo, written by someone else ----------------------------------------------------------
def pybravo_driver(pybravo, sim, positions: dict[int, float]):
    """pybravo's driver connected to ``sim`` over UDP, recording each POSITION it receives into
    ``positions`` (device id → value)."""
    driver = pybravo.BravoDriver()

    def on_position(packet) -> None:
        positions[int(packet.device_id.value)] = struct.unpack("<f", packet.data)[0]

    # pybravo's receive thread dies on a packet id without a callback: give every id one.
    for pid in pybravo.PacketID:
        driver.attach_callback(pid, lambda packet: None)
    driver.attach_callback(pybravo.PacketID.POSITION, on_position)
    host, port = sim.udp_address
    driver.connect(ip=host, port=port)
    return driver


def request_every_position(pybravo, driver) -> None:
    """A POSITION request to every device pybravo knows of the Bravo 7's (0x01..0x07)."""
    for d in pybravo.DeviceID:
        if 0x01 <= d.value <= 0x07:
            driver.send(pybravo.Packet(d, pybravo.PacketID.REQUEST, bytes([pybravo.PacketID.POSITION.value])))


@pytest.mark.filterwarnings("ignore:setDaemon:DeprecationWarning")
def test_pybravo_reads_every_device_and_moves_a_joint():
    pybravo = pytest.importorskip("pybravo", reason="pybravo is installed by the test extra")
    robot = water_robot()
    with VirtualArm(robot, noise=False, trace=20000) as sim:
        positions: dict[int, float] = {}
        driver = pybravo_driver(pybravo, sim, positions)
        try:
            request_every_position(pybravo, driver)
            assert wait_until(lambda: len(positions) == 7, 2.0), f"pybravo received positions of {sorted(positions)} only"
            # The values are the arm's readings: the encoder map's inverse of the true q.
            sign, offset = robot.encoder_map
            q_true = sim.trace()["q"][-1]
            for joint, device in enumerate(JOINT_DEVICES):
                assert positions[device] == pytest.approx(sign[joint] * (q_true[joint] - offset[joint]), abs=1e-5)
            assert positions[0x01] == pytest.approx(0.0, abs=1e-6)  # jaws closed, mm

            # Command the elbow (device 0x05) 0.3 rad on; the documented loop (200 ms position time
            # constant, 45°/s limit) gets it within 1e-3 rad in 0.3/0.785 + 1.5 s.
            target = positions[0x05] + 0.3
            driver.send(pybravo.Packet(pybravo.DeviceID.BEND_ELBOW, pybravo.PacketID.POSITION, struct.pack("<f", target)))
            time.sleep(0.3 / 0.785 + 1.5)
            positions.clear()
            driver.send(pybravo.Packet(pybravo.DeviceID.BEND_ELBOW, pybravo.PacketID.REQUEST, bytes([pybravo.PacketID.POSITION.value])))
            assert wait_until(lambda: 0x05 in positions, 2.0)
            assert positions[0x05] == pytest.approx(target, abs=1e-3)
        finally:
            driver.disconnect()
            driver.sock.close()
        assert sim.status()["counters"]["dropped"] == 0


# -- the servo law, written again ----------------------------------------------------------------
class FirmwareLaw:
    """docs/virtual-arm.md's joint loop, per joint in the arm's readings: position modes
    v_ref = clamp(kp (x_d − x), ±v_max); PI velocity loop; efforts clamped to the current and
    effort limits. ``x_d`` and ``v_d`` are the demands as the wire carried them (f32)."""

    def __init__(self, robot: bravo7.Robot, q_start: np.ndarray, mode: str, demand: np.ndarray, integral: np.ndarray) -> None:
        self.sign, self.offset = (np.asarray(a, dtype=float) for a in robot.encoder_map)
        inertia = np.diag(robot.mass_matrix(q_start))
        self.kv = inertia / FW["velocity_time_constant"]
        self.ki = self.kv / FW["integral_time_constant"]
        self.kp = 1.0 / FW["position_time_constant"]
        self.vmax = robot.velocity_limit
        self.effort = robot.effort_limit
        self.per_amp = np.array([0.222, 0.222, 0.215, 0.215, 0.215, 0.209]) * 120.0  # V2.0 Table 6, Kt × 120
        self.mode, self.demand, self.integral = mode, demand.astype(np.float32).astype(float), integral.copy()

    def __call__(self, t, q, qd):
        x = self.sign * (q - self.offset)
        v = self.sign * qd
        if self.mode == "current":
            amps = np.clip(self.demand, -self.effort / self.per_amp, self.effort / self.per_amp)
            return self.sign * amps * self.per_amp
        v_ref = np.clip(self.kp * (self.demand - x), -self.vmax, self.vmax) if self.mode == "position" else np.clip(self.demand, -self.vmax, self.vmax)
        error = v_ref - v
        bound = self.effort / self.ki
        self.integral = np.clip(self.integral + error * FW["period"], -bound, bound)
        effort = np.clip(self.kv * error + self.ki * self.integral, -self.effort, self.effort)
        return self.sign * effort


def command_and_trace(robot, mode: str, demand: np.ndarray, seconds: float):
    """Commands every joint in ``mode`` through our client and returns the arm's trace."""
    with VirtualArm(robot, noise=False, trace=int((seconds + 1.0) * 1000)) as sim, Arm(sim.url, robot) as arm:
        time.sleep(0.2)
        if mode == "position":
            arm.command_position(robot.encoder_to_q(demand))
        elif mode == "velocity":
            arm.command_velocity(robot.encoder_map[0] * demand)
        else:
            arm.command_current(robot.encoder_map[0] * demand)
        time.sleep(seconds)
        trace = sim.trace()
        assert sim.status()["counters"]["dropped"] == 0
    return trace


@pytest.mark.parametrize(
    "mode, offsets, seconds",
    [("position", np.array([0.3, -0.25, 0.3, 0.4, -0.3, 0.5]), 3.0), ("velocity", np.array([0.2, -0.1, 0.15, 0.3, -0.2, 0.4]), 1.0), ("current", np.array([0.0, 0.9, 0.25, 0.0, -0.05, 0.02]), 0.3)],
)
def test_our_client_moves_the_arm_as_the_model_predicts(mode, offsets, seconds):
    robot = water_robot()
    sign, offset = (np.asarray(a) for a in robot.encoder_map)
    reading_start = sign * (READY - offset)
    demand = reading_start + offsets if mode == "position" else offsets
    trace = command_and_trace(robot, mode, demand, seconds)
    q = trace["q"]
    # The period the command took effect: the last one still at rest (the arm holds its boot posture
    # to rounding before it).
    moved = np.nonzero(np.max(np.abs(q - READY), axis=1) > 1e-9)[0]
    assert moved.size, "the arm did not move"
    k0 = max(moved[0] - 1, 0)
    assert np.max(np.abs(q[k0] - READY)) < 1e-9
    # It booted holding its posture: each integral at the gravity-and-buoyancy torque there.
    holding = sign * robot.gravity_torque(READY)
    law = FirmwareLaw(robot, READY, mode, demand, holding / (np.diag(robot.mass_matrix(READY)) / FW["velocity_time_constant"] / FW["integral_time_constant"]))
    horizon = (len(q) - 1 - k0) * 1e-3
    sim = robot.simulate(q[k0], trace["qd"][k0], horizon, dt=1e-3, controller=law, integrator="rk4")
    n = min(len(sim.q), len(q) - k0)
    error = np.max(np.abs(sim.q[:n] - q[k0 : k0 + n]))
    assert error < 1e-6, f"{mode}: the arm left the model's prediction by {error:.2e} rad"
    if mode == "position":
        assert np.max(np.abs(sign * (q[-1] - offset) - demand.astype(np.float32))) < 1e-3


def test_a_kinematic_position_command_reaches_the_pose_within_a_millimetre():
    robot = water_robot()
    goal_q = READY + np.array([0.25, -0.2, 0.2, 0.3, -0.25, 0.3])
    goal = robot.fk(goal_q)
    with VirtualArm(robot, noise=False, trace=10000) as sim, Arm(sim.url, robot) as arm:
        arm.command_pose(goal)
        time.sleep(4.0)
        reply = arm.request([PacketId.KM_END_POS], devices=[0x0E])
        q_end = sim.trace()["q"][-1]
        assert sim.status()["counters"]["commands"] == 1
    assert np.linalg.norm(robot.fk(q_end)[:3, 3] - goal[:3, 3]) < 1e-3
    x, y, z = reply[(0x0E, PacketId.KM_END_POS)].floats()[:3]
    assert np.allclose(np.array([x, y, z]) * 1e-3, robot.fk(q_end)[:3, 3], atol=1e-4)


def test_limits_set_over_the_wire_are_obeyed():
    robot = water_robot()
    with VirtualArm(robot, noise=False) as sim, Arm(sim.url, robot) as arm:
        x0 = arm.read().q
        d = JOINT_DEVICES[3]  # joint 4, device 0x04; the bravo7 encoder map has its reading = q + π
        reading = x0[3] + np.pi
        arm.set_limits(d, position=[reading - 1.0, reading + 0.2], velocity=[-0.3, 0.3])
        arm.set_mode(Mode.VELOCITY, devices=[d])
        qd = np.zeros(6)
        qd[3] = 1.0  # beyond the 0.3 rad/s just set: clamped
        arm.command_velocity(qd)
        time.sleep(0.5)
        mid = arm.read()
        assert mid.qd[3] == pytest.approx(0.3, abs=0.02)
        time.sleep(1.0)
        end = arm.read()
        assert x0[3] + 0.15 < end.q[3] < x0[3] + 0.2 + 0.01, "stopped at the position limit"
        limits = arm.request([PacketId.POSITION_LIMITS], devices=[d])[(d, PacketId.POSITION_LIMITS)].floats()
        assert limits == pytest.approx((reading + 0.2, reading - 1.0), abs=1e-5)  # the wire's [max, min]
        q = end.q.copy()
        q[3] += 1.0  # beyond the limit: ignored, as the protocol says
        arm.command_position(q)
        time.sleep(0.1)
        counters = sim.status()["counters"]
        assert counters["out_of_limits"] == 1


def test_record_writes_a_log_with_units(tmp_path):
    robot = water_robot()
    with VirtualArm(robot) as sim, Arm(sim.url, robot) as arm:
        q = READY.copy()
        q[1] += 0.2

        def command(state) -> None:
            arm.command_position(q)

        log = arm.record(0.5, hz=50, on_sample=command)
    assert log.q.shape == (25, 6) and log.t.shape == (25,)
    assert np.all(np.diff(log.t) > 0)
    assert np.allclose(log.q_command[-1], q)
    path = tmp_path / "log.csv"
    log.to_csv(str(path))
    header = path.read_text().splitlines()[0]
    assert header.startswith("t [s],q1 [rad]") and "current1 [A]" in header and "torque6 [N*m]" in header
    table = np.loadtxt(path, delimiter=",", skiprows=1)
    assert table.shape == (25, 1 + 5 * 6 + 1)


def test_the_client_reads_the_virtual_arm_over_a_pseudo_terminal():
    pytest.importorskip("serial", reason="pyserial is installed by the test extra")
    robot = water_robot()
    with VirtualArm(robot, udp=None, serial="pty", noise=False) as sim:
        assert sim.url.startswith("serial:///dev/")
        with Arm(sim.url, robot, timeout=2.0) as arm:
            state = arm.read()
            assert np.allclose(state.q, READY, atol=1e-5)
            q = READY.copy()
            q[4] += 0.2
            arm.command_position(q)
            time.sleep(2.0)
            assert arm.read().q[4] == pytest.approx(READY[4] + 0.2, abs=2e-3)


def test_nothing_answering_is_a_clear_timeout_and_bad_arguments_name_themselves():
    import socket

    quiet = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    quiet.bind(("127.0.0.1", 0))
    port = quiet.getsockname()[1]
    try:
        with Arm(f"udp://127.0.0.1:{port}", timeout=0.2) as arm:
            with pytest.raises(ArmTimeout, match=r"no reply from udp://127.0.0.1:\d+ within 0.2 s: device 0x01 \(packets 0x02, 0x03, 0x05\), device 0x02"):
                arm.read()
            with pytest.raises(ArmTimeout, match=r"assumed 'bravo7' .*; no device 0x01..0x07 answered a position request either: check the url"):
                arm.read()
            with pytest.raises(bravo7.ShapeError, match=r"q: expected shape \(6,\), got \(5,\)"):
                arm.command_position(np.zeros(5))
            with pytest.raises(bravo7.NonFiniteError, match="q: expected finite values"):
                arm.command_position([0, 0, np.nan, 0, 0, 0])
    finally:
        quiet.close()
    with pytest.raises(bravo7.ArgumentError, match="url: expected udp://host:port or serial"):
        Arm("tcp://127.0.0.1:1")
    with pytest.raises(bravo7.ArgumentError, match="udp: expected"):
        VirtualArm(udp="localhost")


def test_the_virtual_arm_reports_real_time_while_serving_four_clients_at_100_hz():
    robot = water_robot()
    with VirtualArm(robot) as sim:
        arms = [Arm(sim.url, robot) for _ in range(4)]
        try:
            for arm in arms:
                arm.heartbeat([PacketId.POSITION, PacketId.VELOCITY, PacketId.CURRENT], 100)
            time.sleep(2.0)
            status = sim.status()
            beats = [arm.latest(0x03, PacketId.CURRENT) for arm in arms]
        finally:
            for arm in arms:
                arm.close()
    assert all(b is not None for b in beats), "every client receives the heartbeat"
    assert status["real_time_factor"] == pytest.approx(1.0, abs=0.01)
    assert status["margin"] > 1, status  # busy less than its period (how much less: the benchmark)


def test_one_client_shared_by_threads_gives_each_its_own_answers():
    robot = water_robot()
    errors: list[BaseException] = []
    with VirtualArm(robot, noise=False) as sim, Arm(sim.url, robot) as arm:

        def reader() -> None:
            try:
                for _ in range(50):
                    state = arm.read()
                    assert np.allclose(state.q, READY, atol=1e-5)
            except BaseException as e:  # reported below, in the test's thread
                errors.append(e)

        threads = [threading.Thread(target=reader) for _ in range(4)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(timeout=30)
        assert not any(t.is_alive() for t in threads)
        assert sim.status()["counters"]["dropped"] == 0
    assert not errors, errors[0]


# -- the four-joint arms -------------------------------------------------------------------------
def alpha_robot(friction: bool = False) -> bravo7.Robot:
    """The Alpha 5 in water; joint friction off unless asked for: with the document's 6.6 N·m of
    Coulomb friction the servo hunts about a position target by tens of mrad for seconds (the
    servo's tuning, not the device map these tests check)."""
    robot = bravo7.Robot.alpha5()
    robot.set_medium("fresh_water")
    robot.set_friction_enabled(friction)
    return robot


# Alpha V7 Table 4, written out: Kt × Gr for actuators 0..3.
ALPHA_PER_AMP = np.array([0.0134 * 1754.4, 0.0134 * 1754.4, 0.0134 * 1754.4, 0.0271 * 340.4])


@pytest.mark.filterwarnings("ignore:setDaemon:DeprecationWarning")
def test_pybravo_reads_a_virtual_alpha_on_devices_1_to_5_and_moves_its_base_through_0x05():
    # pybravo names the devices after the Bravo 7's joints, but addresses them by number: on an
    # Alpha, its "BEND_ELBOW" (0x05) is the base joint.
    pybravo = pytest.importorskip("pybravo", reason="pybravo is installed by the test extra")
    robot = alpha_robot()
    with VirtualArm(robot, noise=False, trace=20000) as sim:
        positions: dict[int, float] = {}
        driver = pybravo_driver(pybravo, sim, positions)
        try:
            request_every_position(pybravo, driver)
            assert wait_until(lambda: len(positions) == 5, 2.0), f"pybravo received positions of {sorted(positions)}"
            time.sleep(0.2)  # 0x06 and 0x07 stay silent
            assert sorted(positions) == [1, 2, 3, 4, 5]
            q_true = sim.trace()["q"][-1]
            for joint, device in enumerate((0x05, 0x04, 0x03, 0x02)):
                assert positions[device] == pytest.approx(q_true[joint], abs=1e-5)  # the identity encoder map
            target = positions[0x05] + 0.2
            driver.send(pybravo.Packet(pybravo.DeviceID.BEND_ELBOW, pybravo.PacketID.POSITION, struct.pack("<f", target)))
            time.sleep(0.2 / 0.5 + 1.5)  # the Alpha's 0.5 rad/s, then the 200 ms position loop
            q_end = sim.trace()["q"][-1]
        finally:
            driver.disconnect()
            driver.sock.close()
        counters = sim.status()["counters"]
    assert q_end[0] == pytest.approx(target, abs=2e-3)
    assert np.max(np.abs(q_end[1:] - q_true[1:])) < 5e-3, "only the base moved"
    assert counters["unknown_device"] == 2 and counters["dropped"] == 2, counters


def test_our_client_reads_and_commands_the_four_joints_of_a_virtual_alpha_over_udp(tmp_path):
    from bravo7 import identify

    robot = alpha_robot()
    with VirtualArm(robot, noise=False, trace=20000) as sim, Arm(sim.url, robot) as arm:
        assert sim.url.startswith("udp://127.0.0.1:") and sim.dof == 4
        assert (arm.dof, arm.joint_devices) == (4, (0x05, 0x04, 0x03, 0x02))
        assert np.array_equal(arm.torque_per_amp, ALPHA_PER_AMP)
        state = arm.read()
        assert state.q.shape == (4,) and state.current.shape == (4,)
        assert np.allclose(state.q, sim.trace()["q"][-1], atol=1e-4)
        goal = state.q + np.array([0.15, 0.1, -0.05, 0.3])
        arm.command_position(goal)
        time.sleep(0.3 / 0.5 + 1.5)
        assert np.allclose(arm.read().q, goal, atol=2e-3)
        # A current on the wrist (device 0x02, joint 4): the torque is Kt × Gr of its actuator.
        arm.command_current([0.0, 0.0, 0.0, 0.05])
        time.sleep(0.05)
        state = arm.read()
        assert state.current[3] == pytest.approx(0.05, abs=1e-6)
        assert state.torque[3] == pytest.approx(0.05 * 0.0271 * 340.4, rel=1e-5)
        with pytest.raises(bravo7.ShapeError, match=r"q: expected shape \(4,\), got \(6,\)"):
            arm.command_position(np.zeros(6))
        log = arm.record(0.2, hz=50)
        counters = sim.status()["counters"]
    assert counters["dropped"] == 0 and counters["unknown_device"] == 0, counters
    assert log.q.shape == (10, 4) and log.torque.shape == (10, 4)
    path = tmp_path / "alpha.csv"
    log.to_csv(str(path))
    header = path.read_text().splitlines()[0].split(",")
    assert "q4 [rad]" in header and "q5 [rad]" not in header and len(header) == 1 + 5 * 4 + 1
    # Identification's log takes the Alpha's table from its robot.
    t = np.arange(300) * 0.01
    current = np.tile([0.1, 0.2, 0.3, 0.4], (300, 1))
    read = identify.Log.from_arrays(t, np.zeros((300, 4)), current=current, robot=robot)
    assert np.allclose(read.tau[0], [0.1, 0.2, 0.3, 0.4] * ALPHA_PER_AMP)
    with pytest.raises(bravo7.ShapeError, match=r"torque_per_amp \(the Bravo 7's .*expected shape \(4,\).*got \(6,\)"):
        identify.Log.from_arrays(t, np.zeros((300, 4)), current=current)



def test_a_client_that_assumes_a_bravo7_is_told_it_reaches_an_alpha5_and_how_to_say_so():
    """`bravo7 virtual-arm --model alpha5` with Arm(url) (a Bravo 7 by default): the timeout names
    the model assumed, the devices the arm has (v1.12.5 Table 3: 0x01..0x05, an Alpha 5 or a Bravo 5)
    and the argument that fixes it; with it, the same arm reads."""
    with VirtualArm(bravo7.Robot.alpha5(), noise=False) as sim:
        with Arm(sim.url, timeout=0.3) as arm:
            assert arm.devices() == (0x01, 0x02, 0x03, 0x04, 0x05)
            with pytest.raises(ArmTimeout) as error:
                arm.read()
        message = str(error.value)
        assert "device 0x06 (packets 0x02, 0x03, 0x05), device 0x07" in message
        assert "This client assumed 'bravo7' (6 joints" in message
        assert "the arm's devices are 0x01, 0x02, 0x03, 0x04, 0x05: 5 functions, 4 joints and the jaws, as a Bravo 5 or an Alpha 5 has" in message
        assert "robot=bravo7.Robot.preset('alpha5')" in message and "bravo5_mk2, alpha5" in message
        with Arm(sim.url, robot=bravo7.Robot.alpha5(), timeout=0.3) as arm:
            assert arm.read().q.shape == (4,)
    with VirtualArm(bravo7.Robot.bravo7(), noise=False) as sim, Arm(sim.url, timeout=0.3) as arm:
        assert arm.devices() == tuple(range(0x01, 0x08))


def test_the_virtual_arm_command_says_how_to_connect_to_the_model_it_serves():
    import io
    from contextlib import redirect_stdout

    from bravo7 import cli

    out = io.StringIO()
    with redirect_stdout(out):
        assert cli.main(["virtual-arm", "--model", "alpha5", "--udp", "127.0.0.1:0", "--duration", "0.1", "--report-every", "10"]) == 0
    assert re.search(r"connect: bravo7\.reach\.Arm\('udp://127\.0\.0\.1:\d+', robot=bravo7\.Robot\.preset\('alpha5'\)\)", out.getvalue()), out.getvalue()

def test_a_virtual_bravo5_is_served_on_devices_1_to_5():
    robot = bravo7.Robot.bravo5_mk2()
    robot.set_friction_enabled(False)
    with VirtualArm(robot, noise=False, trace=5000) as sim, Arm(sim.url, robot) as arm:
        assert arm.joint_devices == (0x05, 0x04, 0x03, 0x02)
        assert np.allclose(arm.torque_per_amp, [0.222 * 120, 0.222 * 120, 0.215 * 120, 0.209 * 120])
        replies = arm.request([PacketId.POSITION], devices=[0x01, 0x02, 0x03, 0x04, 0x05])
        q = sim.trace()["q"][-1]
        assert [replies[(d, PacketId.POSITION)].floats()[0] for d in (0x05, 0x04, 0x03, 0x02)] == pytest.approx(q, abs=1e-5)
        with pytest.raises(ArmTimeout, match=r"device 0x06 \(packets 0x03\)"):
            arm.request([PacketId.POSITION], devices=[0x06], timeout=0.2)
    assert sim.stop() is None  # stopped by the context manager already


def test_the_virtual_arm_takes_a_torque_per_amp_and_names_a_wrong_one():
    robot = alpha_robot()
    with VirtualArm(robot, noise=False, torque_per_amp=[1.0, 2.0, 3.0, 4.0]) as sim, Arm(sim.url, robot, torque_per_amp=[1.0, 2.0, 3.0, 4.0]) as arm:
        arm.command_current([0.0, 0.0, 0.0, 0.1])
        time.sleep(0.05)
        assert arm.read().torque[3] == pytest.approx(0.4, rel=1e-5)
    with pytest.raises(bravo7.ShapeError, match="torque_per_amp"):
        VirtualArm(robot, torque_per_amp=[1.0, 2.0])
    with pytest.raises(bravo7.ArgumentError, match=r"torque_per_amp: expected 4 positive finite values .*got \[1\.0, -2\.0, 3\.0, 4\.0\]"):
        VirtualArm(robot, torque_per_amp=[1.0, -2.0, 3.0, 4.0])
    with pytest.raises(bravo7.ArgumentError, match=r"torque_per_amp: expected \(4,\) positive finite values"):
        Arm("udp://127.0.0.1:9", robot, torque_per_amp=[1.0, 2.0, 3.0])
