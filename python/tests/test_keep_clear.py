"""Obstacles in the world and the queries that keep the arm clear of them: Robot.add_obstacle,
add_collision_object, remove / attach / allow / disallow, in_collision, check_path and ik(clearance=).

The distances to the obstacles are checked against coal (Pinocchio's collision library) on poses
composed here; the margin test and the path check against collision_distances; the IK's answers by
their own clearance and pose."""

import pickle

import numpy as np
import pytest

import bravo7
from bravo7 import Shape
from conftest import coal_shape, tight_coal_request

coal = pytest.importorskip("coal", reason="coal (pip install coal, pulled in by pin) is the reference here")


def pose(xyz=(0.0, 0.0, 0.0), rotvec=(0.0, 0.0, 0.0)):
    """A 4 × 4 rigid transform from a translation and a rotation vector (Rodrigues, written here)."""
    t = np.eye(4)
    w = np.asarray(rotvec, float)
    angle = np.linalg.norm(w)
    if angle > 0:
        k = w / angle
        kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        t[:3, :3] = np.eye(3) + np.sin(angle) * kx + (1 - np.cos(angle)) * kx @ kx
    t[:3, 3] = xyz
    return t


def arm_in_a_corner():
    """The Bravo 7 with a floor 0.25 m below its base, a wall at x = 0.55 m (a half-space facing −x), a
    crate, a buoy and a pipe in the world, and a camera on link frame 4."""
    robot = bravo7.Robot.bravo7()
    robot.add_obstacle("floor", Shape.half_space(), pose((0, 0, -0.25)))
    robot.add_obstacle("wall", Shape.half_space(), pose((0.55, 0, 0), (0, -np.pi / 2, 0)))
    robot.add_obstacle("crate", Shape.box([0.3, 0.2, 0.5]), pose((0.1, 0.45, 0.0), (0.0, 0.0, 0.3)))
    robot.add_obstacle("buoy", Shape.sphere(0.08), pose((-0.2, -0.3, 0.5)))
    robot.add_obstacle("pipe", Shape.capsule(0.03, 0.6), pose((-0.35, 0.0, 0.2), (np.pi / 2, 0, 0)))
    robot.add_collision_object("camera", Shape.cylinder(0.03, 0.08), 4, pose((0.0, 0.06, 0.0)))
    return robot


def world_poses(robot, q):
    frames = robot.fk_all(q)
    return [(np.eye(4) if o["frame"] == "world" else frames[o["frame"]]) @ o["placement"] for o in robot.collision_objects]


def random_states(robot, n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi), (n, robot.dof))


def test_obstacles_are_world_objects_checked_against_the_links_only():
    robot = bravo7.Robot.bravo7()
    before = robot.checked_collision_pairs
    n = len(robot.collision_objects)
    k = robot.add_obstacle("floor", Shape.half_space(), pose((0, 0, -0.25)))
    assert k == n and robot.collision_objects[k]["frame"] == "world" and robot.collision_objects[k]["name"] == "floor"
    np.testing.assert_array_equal(robot.collision_objects[k]["placement"], pose((0, 0, -0.25)))
    new = [p for p in robot.checked_collision_pairs if k in p]
    frames = [robot.collision_objects[i if j == k else j]["frame"] for i, j in new]
    # Every object of link frame 1 onward (the links and the tool), none of the base.
    expected = [o["frame"] for o in robot.collision_objects[:n] if o["frame"] != 0]
    assert sorted(frames) == sorted(expected) and 0 not in frames
    assert set(before) <= set(robot.checked_collision_pairs)
    # A second obstacle is not checked against the first (neither moves).
    m = robot.add_obstacle("wall", Shape.half_space(), pose((0.55, 0, 0), (0, -np.pi / 2, 0)))
    assert (k, m) in robot.allowed_collision_pairs
    # Removing one renumbers the later ones; its pairs go.
    robot.remove_collision_object("floor")
    assert [o["name"] for o in robot.collision_objects][-1] == "wall" and len(robot.collision_objects) == n + 1
    assert all(max(p) <= n for p in robot.checked_collision_pairs)


def test_the_distances_to_obstacles_and_an_attached_camera_agree_with_coal():
    robot = arm_in_a_corner()
    objects = robot.collision_objects
    shapes = [coal_shape(coal, o) for o in objects]
    added = {i for i, o in enumerate(objects) if o["frame"] == "world" or o["name"] == "camera"}
    pairs = [(p, (i, j)) for p, (i, j) in enumerate(robot.checked_collision_pairs) if i in added or j in added]
    assert len(pairs) > 100
    qs = random_states(robot, 300, seed=5)
    ours = robot.collision_distances(qs)
    req = tight_coal_request(coal)
    compared = overlapping = 0
    for q, d in zip(qs, ours):
        poses = world_poses(robot, q)
        for p, (i, j) in pairs:
            a, b = poses[i], poses[j]
            res = coal.DistanceResult()
            theirs = coal.distance(shapes[i], coal.Transform3s(a[:3, :3], a[:3, 3]), shapes[j], coal.Transform3s(b[:3, :3], b[:3, 3]), req, res)
            if d[p] <= 1e-6 or theirs <= 1e-6:
                overlapping += 1
                continue
            curved = "cylinder" in (objects[i]["shape"], objects[j]["shape"])
            tolerance = 2e-6 if curved else 1e-9
            assert abs(d[p] - theirs) <= tolerance, (objects[i]["name"], objects[j]["name"], d[p], theirs)
            compared += 1
    assert compared > 20_000 and overlapping > 100, (compared, overlapping)
    # A negative check: the crate moved by 1 cm is no longer what coal sees.
    moved = arm_in_a_corner()
    moved.remove_collision_object("crate")
    moved.add_obstacle("crate", Shape.box([0.3, 0.2, 0.5]), pose((0.11, 0.45, 0.0), (0.0, 0.0, 0.3)))
    crate = [p for p, (i, j) in enumerate(moved.checked_collision_pairs) if "crate" in (moved.collision_objects[i]["name"], moved.collision_objects[j]["name"])]
    original = [p for p, (i, j) in enumerate(robot.checked_collision_pairs) if "crate" in (objects[i]["name"], objects[j]["name"])]
    a, b = moved.collision_distances(qs[:50])[:, crate], ours[:50][:, original]
    assert np.max(np.abs(a - b)) > 5e-3


def test_attach_allow_and_disallow_change_what_is_checked():
    robot = arm_in_a_corner()
    cam = [o["name"] for o in robot.collision_objects].index("camera")
    q = np.array([0.3, 1.2, 0.9, -0.4, 1.1, 0.2])
    d0 = dict(zip(robot.checked_collision_pairs, robot.collision_distances(q)))
    robot.attach_collision_object("camera", 6, pose((0.0, 0.0, 0.05)))
    assert robot.collision_objects[cam]["frame"] == 6
    d1 = dict(zip(robot.checked_collision_pairs, robot.collision_distances(q)))
    floor = [o["name"] for o in robot.collision_objects].index("floor")
    pair = (min(cam, floor), max(cam, floor))
    assert pair in d0 and pair in d1 and abs(d0[pair] - d1[pair]) > 1e-3
    robot.allow_collision_pair("camera", "floor")
    assert pair not in robot.checked_collision_pairs and pair in robot.allowed_collision_pairs
    robot.disallow_collision_pair(floor, cam)
    assert pair in robot.checked_collision_pairs


def test_bad_geometry_edits_name_the_argument_and_change_nothing():
    robot = arm_in_a_corner()
    before = robot.collision_objects
    cases = [
        (lambda: robot.add_obstacle("floor", Shape.sphere(0.1)), "taken"),
        (lambda: robot.add_collision_object("x", Shape.sphere(0.1), 9), "frame"),
        (lambda: robot.add_collision_object("x", Shape.sphere(0.1), "moon"), "frame"),
        (lambda: robot.add_collision_object("x", Shape.sphere(0.1), 1.5), "frame"),
        (lambda: robot.add_obstacle("x", Shape.sphere(0.1), pose((2e4, 0, 0))), "10000"),
        (lambda: robot.add_obstacle("x", Shape.sphere(0.1), np.eye(3)), "pose"),
        (lambda: robot.remove_collision_object("nothing"), "nothing"),
        (lambda: robot.attach_collision_object("camera", -1), "frame"),
        (lambda: robot.allow_collision_pair("camera", 999), "b"),
        (lambda: robot.allow_collision_pair("camera", "camera"), "different"),
    ]
    for call, said in cases:
        with pytest.raises((bravo7.ArgumentError, bravo7.ShapeError)) as e:
            call()
        assert said in str(e.value), str(e.value)
    with pytest.raises(bravo7.NonFiniteError, match="pose"):
        robot.add_obstacle("x", Shape.sphere(0.1), pose((np.nan, 0, 0)))
    after = robot.collision_objects
    assert [o["name"] for o in after] == [o["name"] for o in before]


def test_a_robot_with_obstacles_pickles_to_an_equal_robot():
    robot = arm_in_a_corner()
    back = pickle.loads(pickle.dumps(robot))
    assert back == robot and [o["name"] for o in back.collision_objects] == [o["name"] for o in robot.collision_objects]
    assert back.checked_collision_pairs == robot.checked_collision_pairs
    q = random_states(robot, 5, seed=1)
    np.testing.assert_array_equal(back.collision_distances(q), robot.collision_distances(q))


def test_in_collision_and_check_path_agree_with_the_distances():
    robot = arm_in_a_corner()
    qs = random_states(robot, 400, seed=9)
    closest = robot.collision_distances(qs).min(axis=1)
    for margin in [0.0, 0.01, 0.05]:
        flags = robot.in_collision(qs, margin)
        assert flags.dtype == bool and flags.shape == (400,)
        np.testing.assert_array_equal(flags, closest < margin)
        assert robot.in_collision(qs[3], margin) is bool(closest[3] < margin)
        np.testing.assert_array_equal(robot.in_collision(qs, margin, threads=2), flags)
        found = robot.check_path(qs, margin)
        first = int(np.argmax(closest < margin)) if np.any(closest < margin) else None
        if first is None:
            assert found is None
        else:
            sample, i, j, d = found
            assert sample == first and d.distance == closest[first]
            assert (i, j) == robot.closest_collision_pair(qs[first])[:2]
    clear = qs[closest > 0.02]
    assert robot.check_path(clear, 0.02) is None
    with pytest.raises(bravo7.ShapeError, match="qs"):
        robot.check_path(qs[0])
    with pytest.raises(bravo7.NonFiniteError, match=r"qs: element \[1, 2\]"):
        bad = qs[:3].copy()
        bad[1, 2] = np.nan
        robot.check_path(bad)
    with pytest.raises(bravo7.ArgumentError, match="margin"):
        robot.in_collision(qs[0], float("nan"))


def test_ik_with_clearance_keeps_it_and_refuses_a_target_inside_the_wall():
    robot = arm_in_a_corner()
    qs = random_states(robot, 3000, seed=22)
    clear = qs[robot.collision_distances(qs).min(axis=1) > 0.015][:150]
    targets = robot.fk(clear)
    seeds = random_states(robot, len(clear), seed=23)
    q, converged, pos_err, _ = robot.ik_batch(targets, seeds, clearance=0.01, threads=2)
    assert converged.all(), np.flatnonzero(~converged)
    assert robot.collision_distances(q).min() >= 0.01
    np.testing.assert_allclose(robot.fk(q)[:, :3, 3], targets[:, :3, 3], atol=1.01e-6)
    # The same, one by one: bit for bit.
    single = robot.ik(targets[0], seeds[0], clearance=0.01)
    np.testing.assert_array_equal(single.q, q[0])
    # Solutions of ik_all keep it too.
    for s in robot.ik_all(targets[1], attempts=20, clearance=0.01):
        assert robot.collision_distances(s).min() >= 0.01
    # A tool 3 cm behind the wall: reachable if the wall is ignored, never converged with it.
    inside = [t for t in robot.fk(qs) if 0.57 < t[0, 3] < 0.62][:10]
    assert len(inside) >= 5
    for t in inside:
        assert not robot.ik(t, clearance=0.01, max_restarts=10).converged
    assert sum(robot.ik(t).converged for t in inside) >= len(inside) - 1
    with pytest.raises(bravo7.ArgumentError, match="clearance"):
        robot.ik(targets[0], clearance=float("nan"))


def test_every_pairs_jacobian_at_once_is_each_pairs_own():
    robot = arm_in_a_corner()
    qs = random_states(robot, 20, seed=31)
    jacobians = robot.collision_distance_jacobians(qs, threads=2)
    pairs = robot.checked_collision_pairs
    assert jacobians.shape == (20, len(pairs), robot.dof)
    for q, rows in zip(qs[:4], jacobians[:4]):
        np.testing.assert_array_equal(robot.collision_distance_jacobians(q), rows)
        for p in range(0, len(pairs), 17):
            np.testing.assert_array_equal(robot.collision_distance_jacobian(q, *pairs[p])[1], rows[p])
    with pytest.raises(bravo7.ShapeError, match="q"):
        robot.collision_distance_jacobians(qs[:, :5])


def test_obstacles_and_an_attached_capsule_are_in_the_mjcf_where_bravo7_puts_them():
    """The arm in the corner, with a capsule on link frame 5, written with to_mjcf and loaded in
    MuJoCo: every world box, sphere, capsule and plane and the capsule on the arm are geoms at the
    poses bravo7 gives them (geom_xpos / geom_xmat after mj_kinematics, random states); the tank
    wall has no MuJoCo primitive and is named in a comment, not dropped."""
    mujoco = pytest.importorskip("mujoco", reason="mujoco (pip install mujoco) is the reference here")
    robot = arm_in_a_corner()
    robot.add_obstacle("tank", Shape.tank_wall(1.2))
    robot.add_collision_object("probe", Shape.capsule(0.02, 0.1), 5, pose((0.0, 0.0, 0.03), (0.4, 0.0, 0.0)))
    xml = robot.to_mjcf()
    objects = robot.collision_objects
    tank = [o["name"] for o in objects].index("tank")
    assert f"collision object {tank}" in xml and "tank_wall" in xml
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    wanted = [k for k, o in enumerate(objects) if o["frame"] == "world" and o["shape"] != "tank_wall" or o["name"] in ("probe", "camera")]
    assert len(wanted) == 7
    for q in random_states(robot, 20, seed=41):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        poses = world_poses(robot, q)
        for k in wanted:
            g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"collision{k}")
            assert g >= 0, objects[k]["name"]
            np.testing.assert_allclose(data.geom_xpos[g], poses[k][:3, 3], atol=1e-12)
            np.testing.assert_allclose(data.geom_xmat[g].reshape(3, 3), poses[k][:3, :3], atol=1e-12)
    # The negative check: MuJoCo's arm 0.01 rad further at the first joint is not where bravo7 says.
    data.qpos[:] = q + np.array([0.01, 0, 0, 0, 0, 0])
    mujoco.mj_kinematics(model, data)
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"collision{[o['name'] for o in objects].index('probe')}")
    assert np.abs(data.geom_xpos[g] - world_poses(robot, q)[[o["name"] for o in objects].index("probe")][:3, 3]).max() > 1e-4
