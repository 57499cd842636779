"""FK and Jacobians from Python: the published pose, finite differences, batches vs loops, shapes."""

import numpy as np
import pytest

import bravo7
from conftest import Q_D, random_q


def test_thesis_fk_at_q_d_is_appendix_g_target():
    pose = bravo7.Robot.thesis().fk(Q_D)
    target = np.array([[1, 0, 0, 0.2468], [0, 0, 1, 0], [0, -1, 0, 0.7061], [0, 0, 0, 1.0]])
    assert pose.shape == (4, 4) and pose.dtype == np.float64
    assert np.abs(pose - target).max() < 1e-12


def test_batches_equal_loops_of_single_calls(robot):
    qs = random_q(robot, np.random.default_rng(1), 64)
    poses, frames = robot.fk(qs), robot.fk_all(qs)
    jw, jt = robot.jacobian(qs), robot.jacobian(qs, frame="tool")
    assert poses.shape == (64, 4, 4)
    assert frames.shape == (64, robot.dof + 2, 4, 4)
    assert jw.shape == jt.shape == (64, 6, robot.dof)
    for k, q in enumerate(qs):
        assert np.array_equal(poses[k], robot.fk(q))
        assert np.array_equal(frames[k], robot.fk_all(q))
        assert np.array_equal(jw[k], robot.jacobian(q))
        assert np.array_equal(jt[k], robot.jacobian(q, frame="tool"))


def test_fk_all_order_is_base_links_tool(robot):
    q = random_q(robot, np.random.default_rng(2), 1)[0]
    frames = robot.fk_all(q)
    assert np.array_equal(frames[-1], robot.fk(q))
    for i in range(robot.dof + 2):
        assert np.array_equal(frames[i], robot.frame_pose(q, i))


def _rotation_rate(r_plus, r_minus, two_h):
    d = r_plus @ r_minus.T
    return np.array([d[2, 1] - d[1, 2], d[0, 2] - d[2, 0], d[1, 0] - d[0, 1]]) / (2 * two_h)


def test_jacobians_match_finite_differences(robot):
    h = 1e-6
    for q in random_q(robot, np.random.default_rng(3), 100):
        jw, jt = robot.jacobian(q), robot.jacobian(q, frame="tool")
        r = robot.fk(q)[:3, :3]
        for i in range(robot.dof):
            dq = np.zeros(robot.dof)
            dq[i] = h
            tp, tm = robot.fk(q + dq), robot.fk(q - dq)
            v = (tp[:3, 3] - tm[:3, 3]) / (2 * h)
            w = _rotation_rate(tp[:3, :3], tm[:3, :3], 2 * h)
            assert np.abs(jw[:, i] - np.r_[v, w]).max() < 1e-8
            assert np.abs(jt[:, i] - np.r_[r.T @ v, r.T @ w]).max() < 1e-8


@pytest.mark.parametrize(
    "convert",
    [list, tuple, lambda q: q.astype(np.float32), lambda q: np.asfortranarray(np.tile(q, (3, 1)))[1]],
    ids=["list", "tuple", "float32", "strided-view"],
)
def test_any_real_array_like_is_accepted(convert):
    robot = bravo7.Robot.bravo7()
    q = np.array([-1.0, 0.5, 1.0, 0.25, 1.5, -0.375])  # exact in float32 too
    assert np.array_equal(robot.fk(convert(q)), robot.fk(q))
    assert np.array_equal(robot.fk(np.array([1, 0, 0, 0, 1, 0])), robot.fk(np.array([1.0, 0, 0, 0, 1, 0])))


def test_results_are_new_arrays():
    robot = bravo7.Robot.thesis()
    q = np.zeros(6)
    a, b = robot.fk(q), robot.fk(q)
    a[0, 0] = 42.0
    assert b[0, 0] == 1.0 and not np.shares_memory(a, q)
    assert robot.lower is not robot.lower


def test_limits_names_and_repr(robot):
    assert robot.lower.shape == robot.upper.shape == (robot.dof,)
    assert np.all(robot.lower <= robot.upper)
    assert len(robot.joint_names) == robot.dof
    assert robot.name in repr(robot) and f"dof={robot.dof}" in repr(robot)


def test_encoder_map_round_trips_and_matches_documented_signs():
    robot = bravo7.Robot.bravo7()
    sign, offset = robot.encoder_map
    assert list(sign) == [-1, 1, 1, 1, 1, 1] and offset[3] == pytest.approx(-np.pi)
    reading = np.array([1.0, 2.0, 0.5, 3.0, 1.5, -2.0])
    assert np.allclose(robot.q_to_encoder(robot.encoder_to_q(reading)), reading, atol=1e-15)
    assert bravo7.Robot.thesis().encoder_map is None
    with pytest.raises(bravo7.ModelError, match="no encoder map"):
        bravo7.Robot.thesis().encoder_to_q(reading)


def test_from_dh_matches_the_preset_it_copies_and_supports_modified_and_prismatic():
    t = bravo7.Robot.thesis().dh_table
    copy = bravo7.Robot.from_dh(t["d"], t["a"], t["alpha"], offset=t["theta"])
    qs = random_q(bravo7.Robot.thesis(), np.random.default_rng(4), 50)
    assert np.array_equal(copy.fk(qs), bravo7.Robot.thesis().fk(qs))
    # Modified DH with a prismatic row: Craig's closed form Rx(a) Tx(a) Rz(t) Tz(d).
    robot = bravo7.Robot.from_dh([0.1, 0.2], [0.0, 0.3], [0.0, np.pi / 2], joint_types="RP", convention="modified")

    def craig(theta, d, a, alpha):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        return np.array([[ct, -st, 0, a], [st * ca, ct * ca, -sa, -sa * d], [st * sa, ct * sa, ca, ca * d], [0, 0, 0, 1]])

    for q in np.random.default_rng(5).uniform(-1, 1, (20, 2)):
        expected = craig(q[0], 0.1, 0.0, 0.0) @ craig(0.0, 0.2 + q[1], 0.3, np.pi / 2)
        assert np.abs(robot.fk(q) - expected).max() < 1e-12


def test_gil_is_released_during_batch_work():
    import threading

    robot = bravo7.Robot.thesis()
    qs = np.random.default_rng(6).uniform(-3, 3, (2_000_000, 6))
    counter, stop = [0], threading.Event()

    def spin():
        while not stop.is_set():
            counter[0] += 1

    t = threading.Thread(target=spin)
    t.start()
    try:
        before = counter[0]
        robot.fk(qs)
        during = counter[0] - before
    finally:
        stop.set()
        t.join()
    # Holding the GIL for the whole call would leave the other thread at most a handful of turns.
    assert during > 1000, during


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_every_presets_home_is_inside_its_limits_clear_of_itself_and_not_singular(name):
    robot = bravo7.Robot.preset(name)
    home = robot.home
    assert home.shape == (robot.dof,)
    assert np.all((robot.lower < home) & (home < robot.upper)), (home, robot.lower, robot.upper)
    finite = np.isfinite(robot.lower) & np.isfinite(robot.upper)
    if name != "thesis":  # the documented rule; the thesis's is bravo7's pose (below)
        np.testing.assert_allclose(home[finite], 0.5 * (robot.lower[finite] + robot.upper[finite]))
    assert robot.collision_distances(home).min() > 0.005
    s = np.linalg.svd(robot.jacobian(home), compute_uv=False)
    assert s[-1] > 1e-3 * s[0]


def test_the_bravo7_presets_home_is_one_physical_pose():
    mk1, mk2, ft, thesis = bravo7.Robot.bravo7(), bravo7.Robot.bravo7_mk2(), bravo7.Robot.bravo7_mk2_ft(), bravo7.Robot.thesis()
    np.testing.assert_allclose(mk1.q_to_encoder(mk1.home), mk2.q_to_encoder(mk2.home), atol=1e-12)
    np.testing.assert_allclose(ft.home, mk2.home)
    # The thesis's Table 6.2 is the 2020 table without offsets: the same DH frames at its home.
    assert np.abs(thesis.fk_all(thesis.home)[:7] - mk1.fk_all(mk1.home)[:7]).max() < 1e-12


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_frames_are_named_by_joint_body_and_frame_names(name):
    robot = bravo7.Robot.preset(name)
    q = robot.home
    n = robot.dof
    named = {"base": 0, "tool": n + 1, **{f"frame{k}": k for k in range(n + 1)}}
    named.update({joint: k + 1 for k, joint in enumerate(robot.joint_names)})  # the link frame the joint moves
    named.update({b["name"]: 0 if b["joint"] is None else b["joint"] + 1 for b in robot.bodies})  # the frame that holds it
    for frame_name, index in named.items():
        assert np.array_equal(robot.frame_pose(q, frame_name), robot.frame_pose(q, index)), frame_name


def test_a_frame_name_works_wherever_a_frame_index_does_and_a_wrong_one_lists_the_names():
    robot = bravo7.Robot.bravo7()
    q = robot.home
    np.testing.assert_array_equal(robot.frame_pose(q, "axis_f"), robot.fk_all(q)[2])
    k = robot.add_collision_object("camera", bravo7.Shape.sphere(0.02), "axis_e")
    assert robot.collision_objects[k]["frame"] == 3
    robot.attach_collision_object("camera", "link 7 (jaws, closed)")
    assert robot.collision_objects[k]["frame"] == 6
    with pytest.raises(bravo7.ArgumentError, match=r'i: expected a frame index 0..=7 or a frame\'s name \("base", "axis_g", .*"tool"\), got "axis_z", which is none'):
        robot.frame_pose(q, "axis_z")
    with pytest.raises(bravo7.ArgumentError, match=r'"world"\), got "nowhere"'):
        robot.add_collision_object("x", bravo7.Shape.sphere(0.01), "nowhere")
    with pytest.raises(bravo7.ArgumentError, match='got "world"'):
        robot.frame_pose(q, "world")  # the world is a frame for obstacles, not one of the arm's
    with pytest.raises(bravo7.ArgumentError, match=r"i: expected a frame index 0..=7 or a frame's name \(str\), got float"):
        robot.frame_pose(q, 1.5)
    with pytest.raises(bravo7.ArgumentError, match=r"got -1$"):
        robot.frame_pose(q, -1)
    with pytest.raises(bravo7.ArgumentError, match=r"got 10{40}$"):
        robot.frame_pose(q, 10**40)
    np.testing.assert_array_equal(robot.frame_pose(q, np.int64(7)), robot.fk(q))  # NumPy integers are indices
