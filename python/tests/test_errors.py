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
    with pytest.raises(bravo7.ArgumentError, match=r"i: expected a frame index in 0..=7, got 9"):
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


def _same_but_actuators(old, today):
    """Everything a format-1 pickle stored equals today's model: its chain, bodies, limits, encoder
    map, DH table and environment (the dynamics on random states, bit for bit)."""
    assert old.torque_per_amp is None and today.torque_per_amp is not None
    assert old.to_urdf() == today.to_urdf() and old.to_mjcf() == today.to_mjcf()
    assert repr(old.bodies) == repr(today.bodies) and repr(old.dh_table) == repr(today.dh_table)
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


def test_a_pickle_of_format_2_carries_the_actuators():
    """Today's pickles keep the actuators: the Alpha 5's torque per amp after a round trip is its
    document's K_t x G (Alpha V7 Table 4), not the Bravo's."""
    alpha = pickle.loads(pickle.dumps(bravo7.Robot.alpha5()))
    assert alpha == bravo7.Robot.alpha5()
    assert np.allclose(alpha.torque_per_amp, [0.0134 * 1754.4, 0.0134 * 1754.4, 0.0134 * 1754.4, 0.0271 * 340.4], rtol=1e-12)
