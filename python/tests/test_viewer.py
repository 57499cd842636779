"""The 3-D view without a browser: what it draws checked against FK, its quaternions against
SciPy's, what a replay reads, its errors, its server and ``bravo7 view``. (The page itself is
tested in a real browser in test_viewer_browser.py.)"""

from __future__ import annotations

import subprocess
import sys
import urllib.request

import numpy as np
import pytest

import bravo7

from conftest import random_q

viser = pytest.importorskip("viser", reason='the viewer needs viser: pip install "bravo7[view]"')

from bravo7.viewer import View, arm_primitives, free_port, motion_of, wxyz_of  # noqa: E402


def test_quaternions_agree_with_scipy_including_half_turns():
    rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    rng = np.random.default_rng(3)
    mats = rotation.random(1000, random_state=4).as_matrix()
    axes = rng.normal(size=(200, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    half_turns = rotation.from_rotvec(axes * (np.pi - 1e-9 * rng.random((200, 1)))).as_matrix()
    for batch in (mats, half_turns, np.eye(3)[None]):
        ours = wxyz_of(batch)
        xyzw = rotation.from_matrix(batch).as_quat()
        theirs = np.column_stack([xyzw[:, 3], xyzw[:, :3]])
        # q and -q are one rotation: compare up to sign.
        err = np.minimum(np.abs(ours - theirs).max(axis=1), np.abs(ours + theirs).max(axis=1))
        assert err.max() < 1e-12
    # Negative: a quaternion of another rotation is far.
    assert np.abs(wxyz_of(mats[:1]) - wxyz_of(mats[1:2])).max() > 1e-3


def _world(poses, prim):
    return poses[prim.frame] @ prim.placement


def test_the_skeleton_joins_the_frame_origins_in_every_pose(robot):
    """Each skeleton segment is rigid on one frame (the one it was found fixed in on 8 probe
    states): on 50 other seeded states its ends are still the two frame origins, to 1e-9 m."""
    prims = [p for p in arm_primitives(robot) if p.group == "skeleton"]
    assert len(prims) >= robot.dof  # one per pair of successive frames, less those that coincide
    for q in random_q(robot, np.random.default_rng(11), 50):
        poses = robot.fk_all(q)
        origins = poses[:, :3, 3]
        for prim in prims:
            k = int(prim.name.split("/")[1])
            pose = _world(poses, prim)
            ends = [pose[:3, 3] - pose[:3, 2] * prim.length / 2, pose[:3, 3] + pose[:3, 2] * prim.length / 2]
            assert np.abs(ends[0] - origins[k]).max() < 1e-9 and np.abs(ends[1] - origins[k + 1]).max() < 1e-9


def _rotate_about(points, centre, axis, angle):
    """Rodrigues' formula: ``points`` turned by ``angle`` about the line through ``centre`` along
    the unit ``axis``."""
    v = points - centre
    return centre + v * np.cos(angle) + np.cross(axis, v) * np.sin(angle) + np.outer(v @ axis, axis) * (1 - np.cos(angle))


def test_each_joint_drum_lies_on_the_axis_its_joint_turns_about(robot):
    """Turning joint k by δ turns every point of the links after it about joint k's axis: the
    tool's position after the turn equals the tool turned about the drum's axis line by δ (sign
    by the joint's convention, either way round accepted once, then held)."""
    drums = {p.name.split("/")[1]: p for p in arm_primitives(robot) if p.group == "joint"}
    rng = np.random.default_rng(5)
    for q in random_q(robot, rng, 30):
        poses = robot.fk_all(q)
        for k, name in enumerate(robot.joint_names):
            drum = _world(poses, drums[name])
            centre, axis = drum[:3, 3], drum[:3, 2]
            delta = 0.3
            moved = q.copy()
            moved[k] += delta
            after = robot.fk_all(moved)[-1, :3, 3]
            tool = poses[-1, :3, 3]
            turned = [_rotate_about(tool[None], centre, s * axis, delta)[0] for s in (1, -1)]
            assert min(np.abs(after - x).max() for x in turned) < 1e-9, f"joint {name}: the tool does not turn about the drum's axis"
            # Negative: about a line 5 cm off the drum's, the turned tool misses.
            off = centre + 0.05 * np.cross(axis, [0.0, 0.0, 1.0] if abs(axis[2]) < 0.9 else [1.0, 0.0, 0.0])
            assert min(np.abs(after - _rotate_about(tool[None], off, s * axis, delta)[0]).max() for s in (1, -1)) > 1e-3


def _surface_gap(prim, pose, point):
    """How far ``point`` (world) is from the surface of a drawn box or cylinder at ``pose``: the
    test's own geometry, not the collision library's."""
    local = np.linalg.solve(pose, np.append(point, 1.0))[:3]
    if prim.kind == "box":
        half = np.asarray(prim.size) / 2
        outside = np.maximum(np.abs(local) - half, 0.0)
        inside = np.min(half - np.abs(local))
        return float(np.linalg.norm(outside)) if outside.any() else float(inside)
    assert prim.kind == "cylinder"
    radial, axial = np.hypot(local[0], local[1]) - prim.radius, abs(local[2]) - prim.length / 2
    if radial > 0 or axial > 0:
        return float(np.hypot(max(radial, 0.0), max(axial, 0.0)))
    return float(min(-radial, -axial))


def test_the_collision_shapes_are_drawn_where_the_collision_model_finds_its_nearest_points():
    """On 40 seeded states, the two nearest points the collision model reports for its closest pair
    lie on the surfaces of the two shapes as drawn (1e-9 m); on the shape of another frame they
    do not."""
    robot = bravo7.Robot.bravo7_mk2()
    drawn = {p.name.split("/", 1)[1]: p for p in arm_primitives(robot) if p.group in ("arm", "jaws")}
    objects = robot.collision_objects
    assert set(drawn) == {o["name"] for o in objects if o["frame"] != "world"}
    checked = 0
    for q in random_q(robot, np.random.default_rng(2), 40):
        poses = robot.fk_all(q)
        i, j, d = robot.closest_collision_pair(q)
        for k, point in ((i, d.point_a), (j, d.point_b)):
            prim = drawn[objects[k]["name"]]
            assert _surface_gap(prim, _world(poses, prim), np.asarray(point)) < 1e-9
            # Negative: the same shape drawn on the next frame does not carry the point.
            other = (prim.frame + 1) % len(poses)
            assert _surface_gap(prim, poses[other] @ prim.placement, np.asarray(point)) > 1e-4
            checked += 1
    assert checked == 80


def test_the_centres_of_buoyancy_are_drawn_where_buoyancy_acts():
    """The buoyancy torque (the gravity torque in water less that in air) is the torque of an upward
    force ρ V g at each drawn centre of buoyancy, the points' Jacobians taken by central differences
    of FK here (1e-6 N·m); at the bodies' centres of mass it is not."""
    from bravo7.viewer._scene import buoyancy_primitives

    air, water = bravo7.Robot.bravo7(), bravo7.Robot.bravo7()
    water.set_medium("fresh_water")
    rho, g = water.medium["density"], np.linalg.norm(water.medium["gravity"])
    prims = buoyancy_primitives(water)
    bodies = {f"buoyancy/{i}": b for i, b in enumerate(water.bodies)}
    up = -np.asarray(water.medium["gravity"]) / g

    def torque_of(q, placement_of):
        tau = np.zeros(water.dof)
        for prim in prims:
            body = bodies[prim.name]
            for k in range(water.dof):
                h = 1e-6
                dq = np.zeros(water.dof)
                dq[k] = h
                p_plus = (water.fk_all(q + dq)[prim.frame] @ placement_of(prim, body))[:3, 3]
                p_minus = (water.fk_all(q - dq)[prim.frame] @ placement_of(prim, body))[:3, 3]
                tau[k] += ((p_plus - p_minus) / (2 * h)) @ (rho * body["volume"] * g * up)
        return tau

    def at_com(prim, body):
        pose = np.eye(4)
        pose[:3, 3] = body["com"]
        return pose

    for q in random_q(water, np.random.default_rng(4), 10):
        buoyancy = water.gravity_torque(q) - air.gravity_torque(q)
        drawn = torque_of(q, lambda prim, body: prim.placement)
        sign = 1.0 if np.abs(buoyancy - drawn).max() < np.abs(buoyancy + drawn).max() else -1.0
        assert np.abs(buoyancy - sign * drawn).max() < 1e-6
        assert np.abs(buoyancy - sign * torque_of(q, at_com)).max() > 1e-4


def _simulation(robot, seconds=0.5):
    return robot.simulate(robot.home, np.zeros(robot.dof), seconds, dt=0.01)


def test_a_replay_reads_what_bravo7_writes(tmp_path):
    from bravo7.scenarios import write_csv

    robot = bravo7.Robot.bravo7()
    sim = _simulation(robot)
    m = motion_of(sim, robot)
    assert np.array_equal(m.q, sim.q) and np.array_equal(m.t, sim.t)
    csv = tmp_path / "timeseries.csv"
    write_csv(csv, [("first", sim), ("second", _simulation(robot, 0.3))], every=0.01)
    read = motion_of(csv, robot)
    assert read.q.shape == sim.q.shape  # only the first run
    assert np.abs(read.q - sim.q).max() < 1e-8 and np.abs(read.tau - sim.tau).max() < 1e-6
    # Negative: the second run's rows are not mixed in.
    assert len(read.t) == len(sim.t)


def test_a_replay_reads_an_mcap_log_in_the_robots_joint_order(tmp_path):
    pytest.importorskip("mcap", reason='MCAP logs need the mcap package: pip install "bravo7[mcap]"')
    from bravo7 import mcap

    robot = bravo7.Robot.bravo7()
    sim = _simulation(robot)
    path = tmp_path / "sim.mcap"
    # The joints written in reverse order: the replay must put them back in the robot's.
    names = robot.joint_names[::-1]
    mcap.write_joint_log(path, sim.t, sim.q[:, ::-1], effort=sim.tau[:, ::-1], joint_names=names)
    m = motion_of(path, robot)
    assert np.abs(m.q - sim.q).max() < 1e-12 and np.abs(m.tau - sim.tau).max() < 1e-12
    assert np.abs(m.t - (sim.t - sim.t[0])).max() < 1e-9  # ns stamps
    with pytest.raises(bravo7.ArgumentError, match="expected alpha5's joints"):
        motion_of(path, bravo7.Robot.alpha5())


def test_a_replay_refuses_what_it_cannot_show(tmp_path):
    robot = bravo7.Robot.bravo7()
    t = np.linspace(0, 1, 11)
    with pytest.raises(bravo7.ShapeError, match=r"\(11, 6\)"):
        motion_of((t, np.zeros((11, 5))), robot)
    bad = np.zeros((11, 6))
    bad[4, 2] = np.nan
    with pytest.raises(bravo7.NonFiniteError, match="row 4"):
        motion_of((t, bad), robot)
    with pytest.raises(bravo7.ArgumentError, match="non-decreasing"):
        motion_of((t[::-1], np.zeros((11, 6))), robot)
    with pytest.raises(bravo7.InputTypeError, match="got int"):
        motion_of(3, robot)
    with pytest.raises(bravo7.ArgumentError, match="not a file"):
        motion_of(tmp_path / "missing.csv", robot)
    no_joint = tmp_path / "no_joint.csv"
    no_joint.write_text("t [s],q1 [rad]\n0,0\n")
    with pytest.raises(bravo7.ArgumentError, match="'q2'"):
        motion_of(no_joint, robot)
    words = tmp_path / "words.csv"
    words.write_text("t [s]," + ",".join(f"q{i + 1} [rad]" for i in range(6)) + "\n0,1,2,x,4,5,6\n")
    with pytest.raises(bravo7.ArgumentError, match="not numbers"):
        motion_of(words, robot)


@pytest.fixture
def view():
    with View(bravo7.Robot.bravo7_mk2()) as v:
        yield v


def test_the_view_serves_its_page_on_loopback(view):
    assert view.host == "127.0.0.1" and view.url.startswith("http://127.0.0.1:")
    with urllib.request.urlopen(view.url, timeout=5) as reply:
        assert reply.status == 200 and b"<html" in reply.read(4096).lower()


def test_a_replay_seeks_to_the_sample_at_a_time(view):
    robot = view.robot
    t = np.linspace(0.0, 2.0, 21)
    q = robot.home + np.outer(t, np.linspace(0.1, 0.6, robot.dof))
    view.replay((t, q), play=False)
    for time_s, k in ((0.0, 0), (0.95, 9), (1.0, 10), (2.0, 20), (5.0, 20)):
        view.seek(time_s)
        assert np.array_equal(view.q, q[k]), f"t = {time_s}: expected sample {k}"
    # Negative: between samples the earlier one is shown, not the later.
    view.seek(1.09)
    assert not np.array_equal(view.q, q[11])


def test_the_view_names_bad_arguments(view):
    with pytest.raises(bravo7.ArgumentError, match=r"q: expected 6 joint angles, rad, shape \(6,\), got shape \(5,\)"):
        view.set_q(np.zeros(5))
    with pytest.raises(bravo7.ArgumentError, match=r"q: expected finite joint angles, rad, got \[nan"):
        view.set_q(np.full(6, np.nan))
    with pytest.raises(bravo7.ArgumentError, match="show: expected a list of group names"):
        View(bravo7.Robot.bravo7(), show="buoyancy")
    view.replay((np.arange(3.0), np.zeros((3, 6))), play=False)
    with pytest.raises(bravo7.ArgumentError, match="time_s: expected a finite time"):
        view.seek("x")
    with pytest.raises(bravo7.ArgumentError, match="group"):
        view.show("mesh")
    with pytest.raises(bravo7.ArgumentError, match="speed"):
        view.replay((np.arange(3.0), np.zeros((3, 6))), speed=0)
    with pytest.raises(bravo7.ArgumentError, match="pose"):
        view.add_target("t", np.zeros(2))
    with pytest.raises(bravo7.InputTypeError, match="robot"):
        View("bravo7")
    with pytest.raises(bravo7.ArgumentError, match="port"):
        View(bravo7.Robot.bravo7(), port=70000)


def test_robot_view_is_the_view():
    robot = bravo7.Robot.alpha5()
    with robot.view(show=["buoyancy"]) as v:
        assert isinstance(v, View) and v.robot is robot


def test_a_recording_is_written_whole_or_not_at_all(view, tmp_path):
    path = view.save_html(tmp_path / "pose.html")
    text = path.read_text()
    assert "__VISER_EMBED_DATA__" in text and "<html" in text.lower()
    assert not list(tmp_path.glob(".*partial"))
    with pytest.raises(OSError):
        view.save_html(tmp_path / "no such folder" / "x.html")
    assert not (tmp_path / "no such folder").exists()


def test_bravo7_view_saves_a_replay_and_serves_until_its_duration(tmp_path):
    robot = bravo7.Robot.bravo7()
    sim = _simulation(robot)
    from bravo7.scenarios import write_csv

    csv = tmp_path / "log.csv"
    write_csv(csv, [("free", sim)])
    out = tmp_path / "replay.html"
    done = subprocess.run([sys.executable, "-m", "bravo7", "view", str(csv), "--save", str(out)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 100_000 and "wrote" in done.stdout
    bad = subprocess.run([sys.executable, "-m", "bravo7", "view", str(tmp_path / "none.csv")], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "not a file" in bad.stderr and "Traceback" not in bad.stderr
    unwritable = subprocess.run([sys.executable, "-m", "bravo7", "view", "--save", str(tmp_path / "no folder" / "x.html")], capture_output=True, text=True, timeout=120)
    assert unwritable.returncode == 2 and "No such file" in unwritable.stderr and "Traceback" not in unwritable.stderr
    with subprocess.Popen([sys.executable, "-m", "bravo7", "view", "--duration", "8"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as served:
        try:
            line = served.stdout.readline()
            assert line.startswith("bravo7 view: http://127.0.0.1:"), line
            url = line.split()[2]
            with urllib.request.urlopen(url, timeout=5) as reply:
                assert reply.status == 200
            _, err = served.communicate(timeout=60)
            assert served.returncode == 0, err
        finally:
            served.kill()


def _box_stl(path, size):
    trimesh = pytest.importorskip("trimesh")
    trimesh.creation.box(extents=size).export(path)


def test_a_users_urdf_meshes_sit_where_their_links_collision_shapes_are(tmp_path):
    """A URDF of our own (bravo7 ships no meshes), a box mesh per link of the collision box's size.
    Links whose visual shares its collision's origin: the mesh's corners must be the collision
    box's corners as the robot's collision model places it (to 1e-7 m: STL stores float32). A link
    whose visual has another origin: the mesh at frame ← collision · C⁻¹ · V, the origins' rotations
    built by SciPy from the rpy. A link the robot does not know, and one whose collision is not the
    robot's (another size), are named in the notes."""
    rotation = pytest.importorskip("scipy.spatial.transform").Rotation
    trimesh = pytest.importorskip("trimesh")
    robot = bravo7.Robot.bravo7_mk2()
    boxes = {o["name"].split("/")[0]: o for o in robot.collision_objects if o["shape"] == "box" and o["name"].endswith("/0")}
    assert len(boxes) >= 3
    package = tmp_path / "my_arm" / "meshes"
    package.mkdir(parents=True)

    def origin(xyz, rpy):
        pose = np.eye(4)
        pose[:3, :3] = rotation.from_euler("xyz", rpy).as_matrix()  # URDF rpy: fixed axes x, y, z
        pose[:3, 3] = xyz
        return pose, f'<origin xyz="{" ".join(map(str, xyz))}" rpy="{" ".join(map(str, rpy))}"/>'

    links, visual_of = [], {}
    names = sorted(boxes)
    for k, link in enumerate(names):
        o = boxes[link]
        trimesh.creation.box(extents=o["size"]).export(package / f"{k}.stl")
        c_pose, c_xml = origin([0.01, 0.02 * k, -0.03], [0.1, 0.2 + k, 0.3])
        v_pose, v_xml = (c_pose, c_xml) if k > 0 else origin([0.05, -0.01, 0.02], [-0.4, 0.25, 1.1])
        visual_of[link] = (c_pose, v_pose)
        size = " ".join(map(str, o["size"]))
        links.append(
            f'<link name="{link}"><visual>{v_xml}<geometry><mesh filename="package://my_arm/meshes/{k}.stl"/></geometry></visual>'
            f'<collision>{c_xml}<geometry><box size="{size}"/></geometry></collision></link>'
        )
    links.append('<link name="not_a_link_of_ours"><visual><geometry><mesh filename="x.stl"/></geometry></visual><collision><geometry><box size="1 1 1"/></geometry></collision></link>')
    wrong = sorted(o["name"].split("/")[0] for o in robot.collision_objects if o["shape"] == "cylinder" and o["name"].endswith("/0"))[0]
    links.append(f'<link name="{wrong}"><visual><geometry><mesh filename="x.stl"/></geometry></visual><collision><geometry><cylinder radius="0.5" length="2"/></geometry></collision></link>')
    urdf = tmp_path / "my_arm" / "urdf" / "arm.urdf"
    urdf.parent.mkdir()
    urdf.write_text("<robot name='mine'>" + "".join(links) + "</robot>")
    from bravo7.viewer._meshes import urdf_meshes

    placed, notes = urdf_meshes(robot, urdf)
    assert len(placed) == len(boxes)
    assert any("not_a_link_of_ours" in n for n in notes) and any(wrong in n and "is not the robot's" in n for n in notes)
    q = random_q(robot, np.random.default_rng(8), 1)[0]
    poses = robot.fk_all(q)
    for m in placed:
        link = m.name.split("/")[0]
        o = boxes[link]
        vertices = np.asarray(trimesh.load(m.path, force="mesh").vertices)
        drawn = (poses[m.frame] @ m.placement @ np.c_[vertices, np.ones(len(vertices))].T).T[:, :3]
        c_pose, v_pose = visual_of[link]
        # The collision box's pose in the world, as the robot's collision model has it, then the
        # link (collision · C⁻¹) and the visual on it (· V).
        box_world = robot.frame_pose(q, o["frame"]) @ o["placement"]
        expected_pose = box_world @ np.linalg.inv(c_pose) @ v_pose
        expected = (expected_pose @ np.c_[vertices, np.ones(len(vertices))].T).T[:, :3]
        assert np.abs(drawn - expected).max() < 1e-7, f"{m.name}: {np.abs(drawn - expected).max():.2e} m off"
        if v_pose is c_pose:  # the same origin: the mesh's corners are the collision box's corners
            corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * np.asarray(o["size"]) / 2
            box_corners = (box_world @ np.c_[corners, np.ones(8)].T).T[:, :3]
            gap = np.abs(drawn[:, None, :] - box_corners[None, :, :]).max(axis=2).min(axis=1)
            assert gap.max() < 1e-7
        else:  # negative: the visual's origin matters
            assert np.abs(drawn - (box_world @ np.c_[vertices, np.ones(len(vertices))].T).T[:, :3]).max() > 1e-2
    # The view draws them in place of the collision shapes.
    with View(robot, meshes=urdf) as view:
        assert len(view._nodes["meshes"]) == len(boxes) and not view._visible["arm"]
        assert any("not_a_link_of_ours" in n for n in view.notes)
    with pytest.raises(bravo7.ArgumentError, match="not a file"):
        urdf_meshes(robot, tmp_path / "none.urdf")


def test_a_bad_view_leaves_no_server_running():
    import threading

    before = {t.ident for t in threading.enumerate()}
    with pytest.raises(bravo7.ArgumentError, match="q: expected 6"):
        View(bravo7.Robot.bravo7(), q=np.zeros(5))
    with pytest.raises(bravo7.ArgumentError, match="water_surface"):
        View(bravo7.Robot.bravo7(), water_surface=float("nan"))
    assert not ({t.ident for t in threading.enumerate()} - before)
    # Negative: a good view does start threads (so the check above can see them).
    with View(bravo7.Robot.bravo7()):
        assert {t.ident for t in threading.enumerate()} - before


def test_a_busy_port_is_refused_not_swapped(view):
    with pytest.raises(bravo7.ArgumentError, match=f"port: expected a free TCP port, got {view.port}, which is in use"):
        View(bravo7.Robot.bravo7(), port=view.port)
    with View(bravo7.Robot.bravo7(), port=free_port()) as other:  # a free port is taken as given
        assert other.port != view.port


def test_refresh_keeps_the_targets_the_caption_and_the_lights(view):
    view.add_target("pick-up", [0.5, 0.0, -0.2])
    view.caption("before")
    view.refresh()
    view.caption("after")  # the label was re-made: assigning to it works
    assert view._nodes["target"] and view._caption.text == "after"


def test_a_replay_sets_the_speed_the_page_shows(view):
    view.replay((np.arange(3.0), np.zeros((3, 6))), play=False, speed=2)
    assert view._speed_box.value == "2"
    view.replay((np.arange(3.0), np.zeros((3, 6))), play=False, speed=3)
    assert view._speed_box.value == "3" and "3" in view._speed_box.options


def test_a_recording_leaves_the_view_as_it_was(view, tmp_path):
    q = view.robot.home + 0.1
    view.set_q(q)
    t = np.linspace(0, 1, 11)
    view.save_html(tmp_path / "r.html", (t, view.robot.home + np.outer(t, np.ones(6))))
    assert np.array_equal(view.q, q)


def test_a_replay_picks_a_run_of_a_scenario_csv(tmp_path):
    from bravo7.scenarios import write_csv

    robot = bravo7.Robot.bravo7()
    first, second = _simulation(robot), _simulation(robot, 0.3)
    csv = tmp_path / "runs.csv"
    write_csv(csv, [("first", first), ("second", second)], every=0.01)
    m = motion_of(csv, robot, run=1)
    assert len(m.t) == len(second.t) and np.abs(m.q - second.q).max() < 1e-8 and "run 1 of runs [0, 1]" in m.source
    with pytest.raises(bravo7.ArgumentError, match=r"run: expected one of the runs \[0, 1\]"):
        motion_of(csv, robot, run=2)
    with pytest.raises(bravo7.ArgumentError, match="run: picks a run"):
        motion_of(first, robot, run=0)
