"""Bad input: clear errors that name the argument and say what was expected and received."""

import pickle

import numpy as np
import pytest

import bravo7
from conftest import random_q


@pytest.mark.parametrize("method", ["fk", "fk_all", "jacobian"])
@pytest.mark.parametrize(
    "q, error, message",
    [
        (np.zeros(5), bravo7.ShapeError, r"q: expected shape \(6,\) or \(N, 6\), got \(5,\)"),
        (np.zeros((3, 7)), bravo7.ShapeError, r"got \(3, 7\)"),
        (np.zeros((2, 2, 6)), bravo7.ShapeError, r"got \(2, 2, 6\)"),
        (np.zeros(()), bravo7.ShapeError, r"got \(\)"),
        ([0, 0, np.nan, 0, 0, 0], bravo7.NonFiniteError, r"q: element \[2\] is NaN"),
        (np.array([[0.0] * 6, [0, 0, 0, 0, np.inf, 0]]), bravo7.NonFiniteError, r"q: element \[1, 4\] is inf"),
        ("abcdef", bravo7.InputTypeError, r"q: expected an array-like of real numbers, got str"),
        ([1j] * 6, bravo7.InputTypeError, r"q: expected real numbers, got complex"),
        (np.zeros(6, dtype=complex), bravo7.InputTypeError, r"q: expected real numbers, got complex"),
        ([[0.0] * 6, [0.0] * 5], bravo7.InputTypeError, r"q: expected an array-like"),
        (None, bravo7.InputTypeError, r"q: expected an array-like of real numbers, got NoneType"),
    ],
)
def test_bad_q(method, q, error, message):
    robot = bravo7.Robot.thesis()
    with pytest.raises(error, match=message):
        getattr(robot, method)(q)


def test_every_error_is_a_value_error_subclass():
    for cls in (bravo7.ShapeError, bravo7.NonFiniteError, bravo7.InputTypeError, bravo7.ArgumentError, bravo7.ModelError, bravo7.UrdfError):
        assert issubclass(cls, bravo7.Bravo7Error) and issubclass(cls, ValueError)


def test_bad_arguments_elsewhere():
    robot = bravo7.Robot.bravo7()
    with pytest.raises(bravo7.ArgumentError, match='frame: expected "world" or "tool", got "base"'):
        robot.jacobian(np.zeros(6), frame="base")
    with pytest.raises(bravo7.ArgumentError, match="name: expected one of"):
        bravo7.Robot.preset("bravo9")
    with pytest.raises(bravo7.ArgumentError, match=r"i: expected a frame index 0..=7 or a frame's name, got 9"):
        robot.frame_pose(np.zeros(6), 9)
    with pytest.raises(bravo7.ShapeError, match=r"a: expected shape \(2,\), got \(3,\)"):
        bravo7.Robot.from_dh([0, 0], [1, 1, 1], [0, 0])
    with pytest.raises(bravo7.ArgumentError, match='convention: expected "standard" or "modified"'):
        bravo7.Robot.from_dh([0], [1], [0], convention="craig")
    with pytest.raises(bravo7.ModelError, match="lower <= upper"):
        bravo7.Robot.from_dh([0], [1], [0], lower=[1.0], upper=[-1.0])
    with pytest.raises(bravo7.Bravo7Error, match="base: expected a rigid transform"):
        bravo7.Robot.from_dh([0], [1], [0], base=np.diag([2.0, 1, 1, 1]))
    with pytest.raises(bravo7.UrdfError, match="malformed"):
        bravo7.Robot.from_urdf("<robot name='x'><link name='a'>")
    with pytest.raises(bravo7.UrdfError, match="cannot read"):
        bravo7.Robot.from_urdf("/nonexistent/arm.urdf")


def test_pickle_round_trip_gives_an_equal_model(robot):
    clone = pickle.loads(pickle.dumps(robot))
    assert clone == robot and clone is not robot
    assert clone != bravo7.Robot.from_dh([0], [1], [0])
    qs = random_q(robot, np.random.default_rng(7), 20)
    assert np.array_equal(clone.fk(qs), robot.fk(qs))
    assert np.array_equal(clone.jacobian(qs), robot.jacobian(qs))


def test_corrupt_pickles_are_rejected():
    with pytest.raises(bravo7.ModelError, match="not a pickled bravo7 Robot"):
        bravo7._bravo7._robot_from_bytes(b"\x00\x01", [])
    good = pickle.dumps(bravo7.Robot.thesis())
    rebuild, (payload, notes) = pickle.loads(good).__reduce__()
    with pytest.raises(bravo7.ModelError, match="malformed pickled model"):
        rebuild(payload[:-7], notes)
    with pytest.raises(bravo7.ModelError, match="bytes after its end"):
        rebuild(payload + b"\x00", notes)
    assert rebuild(bytearray(payload), notes) == bravo7.Robot.thesis()
    assert rebuild(memoryview(payload), notes) == bravo7.Robot.thesis()


def test_robots_ship_to_worker_processes():
    import concurrent.futures
    import multiprocessing

    robot = bravo7.Robot.bravo7()
    q = np.array([-1.0, 0.5, 1.0, 0.2, 1.5, -0.3])
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(1, mp_context=ctx) as pool:
        remote = pool.submit(_fk_in_worker, robot, q).result(timeout=120)
    assert np.array_equal(remote, robot.fk(q))


def _fk_in_worker(robot, q):
    return robot.fk(q)


def _without_collisions(text):
    """An exported URDF or MJCF without its collision elements (what a pickle without collision
    geometry writes): `<collision>`s, `collision{k}` geoms and the contact pairs."""
    import re

    text = re.sub(r'<link name="([^"]+)">(\s*<collision .*?</collision>)+\s*</link>', r'<link name="\1"/>', text)
    text = re.sub(r"\n *<geom name=\"collision\d+\"[^\n]*", "", text)
    return re.sub(r"\n  <contact>.*?</contact>", "", text, flags=re.S)


def _same_but_actuators(old, today):
    """Everything a format-1 pickle stored equals today's model: its chain, bodies, limits, encoder
    map, DH table and environment (the dynamics on random states, bit for bit)."""
    assert old.torque_per_amp is None and today.torque_per_amp is not None
    assert old.to_urdf() == _without_collisions(today.to_urdf()) and old.to_mjcf() == _without_collisions(today.to_mjcf())
    assert repr(old.bodies) == repr(today.bodies) and repr(old.dh_table) == repr(today.dh_table)
    assert (old.encoder_map is None) == (today.encoder_map is None)
    if today.encoder_map is not None:
        assert all(np.array_equal(a, b) for a, b in zip(old.encoder_map, today.encoder_map))
    q = random_q(today, np.random.default_rng(5), 10)
    assert np.array_equal(old.fk(q), today.fk(q)) and np.array_equal(old.rnea(q, q, q), today.rnea(q, q, q))


def test_pickles_written_by_format_1_still_load():
    """Pickles stored with format bravo7-model/1 (python/tests/fixtures, written when the format was
    introduced) load into the models built today, less what format 1 did not store (the actuators,
    which came with format 2): a change of the stored form is caught here, and needs a new format
    version (and these fixtures kept for the old one)."""
    import pathlib

    fixtures = pathlib.Path(__file__).with_name("fixtures")
    thesis = pickle.loads((fixtures / "thesis-v1.pickle").read_bytes())
    _same_but_actuators(thesis, bravo7.Robot.thesis())
    mk2 = pickle.loads((fixtures / "bravo7_mk2-v1.pickle").read_bytes())
    expected = bravo7.Robot.bravo7_mk2()
    expected.set_medium("sea_water", current=[0.1, 0.0, 0.0])
    expected.set_payload(0.5, com=[0, 0, 0.03], volume=4e-4)
    _same_but_actuators(mk2, expected)
    plain = bravo7.Robot.bravo7_mk2()
    assert not np.array_equal(mk2.gravity_torque(np.zeros(6)), plain.gravity_torque(np.zeros(6)))


def test_pickles_written_by_format_2_still_load_without_collision_geometry():
    """Pickles stored with format bravo7-model/2 (python/tests/fixtures, written by the build before
    models carried collision geometry) load into today's models less their collision objects: the
    actuators are kept, and the rest equals today's model as format 1's fixtures do."""
    import pathlib

    fixtures = pathlib.Path(__file__).with_name("fixtures")
    for file, today in [
        ("thesis-v2.pickle", bravo7.Robot.thesis()),
        ("alpha5-v2.pickle", bravo7.Robot.alpha5()),
        ("bravo7_mk2-v2.pickle", bravo7.Robot.bravo7_mk2()),
    ]:
        old = pickle.loads((fixtures / file).read_bytes())
        if file.startswith("bravo7_mk2"):
            today.set_medium("sea_water", current=[0.1, 0.0, 0.0])
            today.set_payload(0.5, com=[0, 0, 0.03], volume=4e-4)
        assert old.collision_objects == [] and old.allowed_collision_pairs == [], file
        assert len(today.collision_objects) > 0 and old != today, file
        assert np.array_equal(old.torque_per_amp, today.torque_per_amp), file
        assert old.to_urdf() == _without_collisions(today.to_urdf()) and old.to_mjcf() == _without_collisions(today.to_mjcf()), file
        assert old.to_urdf() != today.to_urdf(), file
        assert repr(old.bodies) == repr(today.bodies) and repr(old.dh_table) == repr(today.dh_table), file
        q = random_q(today, np.random.default_rng(6), 10)
        assert np.array_equal(old.fk(q), today.fk(q)) and np.array_equal(old.rnea(q, q, q), today.rnea(q, q, q)), file


def test_a_pickle_of_format_3_carries_the_collision_geometry():
    """Today's pickles keep the collision objects and allowed pairs, placements bit for bit."""
    for name in bravo7.PRESETS:
        robot = bravo7.Robot.preset(name)
        back = pickle.loads(pickle.dumps(robot))
        assert back == robot
        assert back.allowed_collision_pairs == robot.allowed_collision_pairs
        before, after = robot.collision_objects, back.collision_objects
        assert [o["name"] for o in after] == [o["name"] for o in before] and len(before) > 0
        assert all(np.array_equal(a["placement"], b["placement"]) for a, b in zip(after, before))
        assert robot.__reduce__()[1][0].startswith(b"bravo7-model/3\n")


def test_a_pickle_of_format_2_carries_the_actuators():
    """Today's pickles keep the actuators: the Alpha 5's torque per amp after a round trip is its
    document's K_t x G (Alpha V7 Table 4), not the Bravo's."""
    alpha = pickle.loads(pickle.dumps(bravo7.Robot.alpha5()))
    assert alpha == bravo7.Robot.alpha5()
    assert np.allclose(alpha.torque_per_amp, [0.0134 * 1754.4, 0.0134 * 1754.4, 0.0134 * 1754.4, 0.0271 * 340.4], rtol=1e-12)


# -- the Reach client (bravo7.reach.Arm) -----------------------------------------------------------
@pytest.fixture
def quiet_arm():
    """A client of a UDP socket that never answers, and the socket (to see what reached it)."""
    import socket

    from bravo7.reach import Arm

    quiet = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    quiet.bind(("127.0.0.1", 0))
    quiet.settimeout(0.2)
    arm = Arm(f"udp://127.0.0.1:{quiet.getsockname()[1]}", timeout=0.2)
    yield arm, quiet
    arm.close()
    quiet.close()


def test_the_clients_bad_commands_are_bravo7_errors_that_name_the_argument_and_send_nothing(quiet_arm):
    import socket

    from bravo7.reach import Mode, PacketId

    arm, quiet = quiet_arm
    cases = [
        (lambda: arm.command_position(np.zeros(5)), bravo7.ShapeError, r"^q: expected shape \(6,\), got \(5,\)$"),
        (lambda: arm.command_position([0, 0, np.nan, 0, 0, 0]), bravo7.NonFiniteError, r"^q: expected finite values, got \[0\.0, 0\.0, nan, 0\.0, 0\.0, 0\.0\]$"),
        (lambda: arm.command_velocity("abcdef"), bravo7.InputTypeError, r"^qd: expected an array-like of real numbers, got str"),
        (lambda: arm.command_current([1j] * 6), bravo7.InputTypeError, r"^current: expected an array-like of real numbers, got list of dtype complex128$"),
        (lambda: arm.command_current([True] * 6), bravo7.InputTypeError, r"^current: expected an array-like of real numbers, got list of dtype bool$"),
        (lambda: arm.command_position(np.zeros(6), jaw=float("nan")), bravo7.ArgumentError, r"^jaw: expected a finite value in m, got nan$"),
        (lambda: arm.command_velocity(np.zeros(6), jaw="0.1"), bravo7.ArgumentError, r"^jaw: expected a finite value in m/s, got '0\.1'$"),
        (lambda: arm.command_current(np.zeros(6), jaw=np.inf), bravo7.ArgumentError, r"^jaw: expected a finite value in A, got inf$"),
        (lambda: arm.command_pose(np.eye(3)), bravo7.ShapeError, r"^pose: expected shape \(4, 4\), a transform, got \(3, 3\)$"),
        (lambda: arm.command_pose(np.full((4, 4), np.inf)), bravo7.NonFiniteError, r"^pose: expected finite values, got \[\[inf"),
        (lambda: arm.set_mode(300), bravo7.ArgumentError, r"^mode: expected an integer in 0\.\.=255, got 300$"),
        (lambda: arm.set_mode(Mode.POSITION, devices=[0x02, 3.0]), bravo7.ArgumentError, r"^devices: expected an integer in 0\.\.=255, got 3\.0$"),
        (lambda: arm.set_limits(0x02, position=[1.0, -1.0]), bravo7.ArgumentError, r"^position: expected finite \[min, max\] with min <= max, got \[1\.0, -1\.0\]$"),
        (lambda: arm.set_limits(0x02, velocity=[0.1, 0.2, 0.3]), bravo7.ShapeError, r"^velocity: expected \[min, max\], shape \(2,\), got \(3,\)$"),
        (lambda: arm.set_limits(0x02, current=[-1.0, np.inf]), bravo7.ArgumentError, r"^current: expected finite \[min, max\] with min <= max, got \[-1\.0, inf\]$"),
        (lambda: arm.set_limits(256, position=[0.0, 1.0]), bravo7.ArgumentError, r"^device: expected an integer in 0\.\.=255, got 256$"),
        (lambda: arm.heartbeat([PacketId.POSITION], 2.5), bravo7.ArgumentError, r"^hz: expected an integer in 0\.\.=255, got 2\.5$"),
        (lambda: arm.heartbeat([PacketId.POSITION], 256), bravo7.ArgumentError, r"^hz: expected an integer in 0\.\.=255, got 256$"),
        (lambda: arm.heartbeat(list(range(1, 12)), 10), bravo7.ArgumentError, r"^packet_ids: expected up to 10 ids, got 11$"),
        (lambda: arm.heartbeat([0x103], 10), bravo7.ArgumentError, r"^packet_ids: expected an integer in 0\.\.=255, got 259$"),
        (lambda: arm.request([]), bravo7.ArgumentError, r"^packet_ids: expected 1 to 10 ids, got 0$"),
        (lambda: arm.request([PacketId.POSITION], devices=[-1]), bravo7.ArgumentError, r"^devices: expected an integer in 0\.\.=255, got -1$"),
        (lambda: arm.request([PacketId.POSITION], timeout=-1), bravo7.ArgumentError, r"^timeout: expected a finite number of seconds > 0, got -1$"),
        (lambda: arm.record(0.0), bravo7.ArgumentError, r"^duration: expected a finite number of seconds > 0, got 0\.0$"),
        (lambda: arm.record(1.0, hz=float("inf")), bravo7.ArgumentError, r"^hz: expected a finite sampling rate > 0, Hz, got inf$"),
        (lambda: arm.record(0.001, hz=100), bravo7.ArgumentError, r"^duration: expected duration × hz to round to at least one sample, got 0\.001 s at 100 Hz$"),
    ]
    for call, error, message in cases:
        with pytest.raises(error, match=message):
            call()
    # Each was refused before a byte was sent (a half-sent command to some joints is worse than none).
    with pytest.raises(socket.timeout):
        quiet.recv(4096)
    arm.set_mode(Mode.STANDBY, devices=[0x02])  # and the socket does hear a good one
    assert quiet.recv(4096)


@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        (dict(url="tcp://127.0.0.1:1"), bravo7.ArgumentError, r"^url: expected udp://host:port or serial:///dev/\.\.\., got 'tcp://127\.0\.0\.1:1'$"),
        (dict(url="udp://127.0.0.1"), bravo7.ArgumentError, r"^url: expected udp://host:port \(a port in 0\.\.=65535, no query\), got 'udp://127\.0\.0\.1'$"),
        (dict(url="udp://127.0.0.1:99999"), bravo7.ArgumentError, r"^url: expected udp://host:port .*got 'udp://127\.0\.0\.1:99999'$"),
        (dict(url="udp://127.0.0.1:6789?baud=9600"), bravo7.ArgumentError, r"^url: expected udp://host:port \(a port in 0\.\.=65535, no query\)"),
        (dict(url="serial:///dev/ttyUSB0?baud=fast"), bravo7.ArgumentError, r"^url: expected \?baud= a positive whole number of bit/s, got 'fast' in 'serial:///dev/ttyUSB0\?baud=fast'$"),
        (dict(url="serial:///dev/ttyUSB0?baud=0"), bravo7.ArgumentError, r"^url: expected \?baud= a positive whole number of bit/s, got '0'"),
        (dict(url="serial:///dev/ttyUSB0?speed=9600"), bravo7.ArgumentError, r"^url: expected serial:///dev/\.\.\. with at most \?baud=N, got 'serial:///dev/ttyUSB0\?speed=9600'$"),
        (dict(url=6789), bravo7.InputTypeError, r"^url: expected a string, udp://host:port or serial:///dev/\.\.\., got int$"),
        (dict(url="udp://127.0.0.1:9", timeout=0), bravo7.ArgumentError, r"^timeout: expected a finite number of seconds > 0, got 0$"),
        (dict(url="udp://127.0.0.1:9", timeout=float("nan")), bravo7.ArgumentError, r"^timeout: expected a finite number of seconds > 0, got nan$"),
        (dict(url="udp://127.0.0.1:9", timeout=True), bravo7.ArgumentError, r"^timeout: expected a finite number of seconds > 0, got True$"),
        (dict(url="udp://127.0.0.1:9", robot="bravo7"), bravo7.InputTypeError, r"^robot: expected a bravo7\.Robot \(e\.g\. Robot\.preset\(name\)\), got str$"),
        (dict(url="udp://127.0.0.1:9", robot=bravo7.Robot.thesis()), bravo7.ArgumentError, r"^robot: 'thesis' has no encoder map"),
    ],
)
def test_the_client_refuses_a_bad_url_timeout_or_robot_naming_it(kwargs, error, message):
    from bravo7.reach import Arm

    assert issubclass(error, bravo7.Bravo7Error) and issubclass(error, ValueError)
    with pytest.raises(error, match=message):
        Arm(**kwargs)
