"""Logs in MCAP (bravo7.mcap, docs/logs.md), read back by someone else's reader: rosbags' MCAP
reader and its own ROS 2 type store decode every message; the values they give are compared with
the log written. Files from the MCAP project's ROS 2 writer (mcap-ros2-support) are read by ours."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import bravo7
from bravo7 import cli
from bravo7 import mcap as bm
from bravo7._rotations import quaternions
from bravo7.identify import Log
from bravo7.reach import ArmLog
from bravo7.scenarios.reporting import write_csv

pytest.importorskip("mcap", reason="the mcap extra: pip install bravo7[mcap]")
highlevel = pytest.importorskip("rosbags.highlevel", reason="rosbags is in the test extra")
typesys = pytest.importorskip("rosbags.typesys")

JOINT_STATE = "sensor_msgs/msg/JointState"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"


# -- the independent reader ------------------------------------------------------------------------
def read_with_rosbags(path) -> tuple[dict, dict]:
    """{topic: type} and {topic: [(log_time ns, message)]}, by rosbags (its MCAP reader, its typestore)."""
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    messages: dict = {}
    with highlevel.AnyReader([pathlib.Path(path)], default_typestore=store) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        for connection, log_time, raw in reader.messages():
            messages.setdefault(connection.topic, []).append((log_time, reader.deserialize(raw, connection.msgtype)))
    return topics, messages


def stamp_ns(header) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def rotation(x, y, z, w) -> np.ndarray:
    """The rotation matrix of a unit quaternion (written out here, not taken from bravo7)."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def mismatches(path, t, q, robot, *, qd=None, effort=None, current=None, jaw=None, start_time=0, names=None, tf=True) -> list[str]:
    """What in the MCAP file at ``path`` differs from the log given (empty: nothing), read by rosbags."""
    topics, messages = read_with_rosbags(path)
    names = list(robot.joint_names) if names is None else names
    expected_topics = {"/joint_states": JOINT_STATE}
    if tf:
        expected_topics["/tf"] = TF_MESSAGE
    if current is not None:
        expected_topics["/joint_currents"] = JOINT_STATE
    if jaw is not None:
        expected_topics["/jaw_state"] = JOINT_STATE
    bad = []
    if topics != expected_topics:
        return [f"topics {topics} != {expected_topics}"]
    stamps = [start_time + int(round(float(x) * 1e9)) for x in t]
    for topic in topics:
        got = messages.get(topic, [])
        if len(got) != len(stamps):
            bad.append(f"{topic}: {len(got)} messages, expected {len(stamps)}")
            continue
        if [lt for lt, _ in got] != stamps:
            bad.append(f"{topic}: log times differ")
        headers = [m.header for _, m in got] if topic != "/tf" else [tr.header for _, m in got for tr in m.transforms]
        per = 1 if topic != "/tf" else len(robot.fk_all(q[0]))
        if [stamp_ns(h) for h in headers] != [s for s in stamps for _ in range(per)]:
            bad.append(f"{topic}: header stamps differ")
    if bad:
        return bad
    js = [m for _, m in messages["/joint_states"]]
    if any(list(m.name) != names for m in js):
        bad.append("/joint_states: names differ")
    for field, want in (("position", q), ("velocity", qd), ("effort", effort)):
        got = np.array([getattr(m, field) for m in js]).reshape(len(js), -1)
        want = np.zeros((len(js), 0)) if want is None else np.asarray(want)
        if got.shape != want.shape or not np.array_equal(got, want):
            bad.append(f"/joint_states: {field} differs")
    if current is not None:
        cm = [m for _, m in messages["/joint_currents"]]
        if any(list(m.name) != names or len(m.position) or len(m.velocity) for m in cm):
            bad.append("/joint_currents: names or empty fields differ")
        if not np.array_equal(np.array([m.effort for m in cm]), current):
            bad.append("/joint_currents: effort differs")
    if jaw is not None:
        jm = [m for _, m in messages["/jaw_state"]]
        if any(list(m.name) != ["jaws"] for m in jm) or not np.array_equal(np.array([m.position[0] for m in jm]), jaw):
            bad.append("/jaw_state differs")
    if tf:
        poses = robot.fk_all(q)
        frames = [f"frame{i}" for i in range(robot.dof + 1)] + ["tool"]
        for k, (_, m) in enumerate(messages["/tf"]):
            if [tr.header.frame_id for tr in m.transforms] != ["world"] * len(frames) or [tr.child_frame_id for tr in m.transforms] != frames:
                bad.append(f"/tf message {k}: frame names differ")
                break
            for i, tr in enumerate(m.transforms):
                p, r = tr.transform.translation, tr.transform.rotation
                if not np.array_equal([p.x, p.y, p.z], poses[k, i, :3, 3]):
                    bad.append(f"/tf message {k} frame {i}: translation differs")
                if abs(np.sqrt(r.x**2 + r.y**2 + r.z**2 + r.w**2) - 1) > 1e-14 or r.w < 0:
                    bad.append(f"/tf message {k} frame {i}: not a unit quaternion with w >= 0")
                if np.abs(rotation(r.x, r.y, r.z, r.w) - poses[k, i, :3, :3]).max() > 1e-13:
                    bad.append(f"/tf message {k} frame {i}: rotation differs")
            if len(bad) > 5:
                break
    return bad


def random_log(seed: int, samples: int, robot) -> ArmLog:
    """A log of ``samples`` on a jittery host clock, every field random."""
    rng = np.random.default_rng(seed)
    dof = robot.dof
    t = rng.uniform(0, 2) + np.cumsum(rng.uniform(0.5e-3, 1.5e-3, samples))
    q = rng.uniform(-np.pi, np.pi, (samples, dof))
    q[::7, 0] = np.pi  # half-turns about the base
    return ArmLog(
        t=t,
        q=q,
        qd=rng.normal(0, 1, (samples, dof)),
        current=rng.normal(0, 2, (samples, dof)),
        torque=rng.normal(0, 10, (samples, dof)),
        jaw=rng.uniform(0, 0.1, samples),
        q_command=np.full((samples, dof), np.nan),
        joint_names=list(robot.joint_names),
    )


def arm_log_mismatches(path, log, robot, **kw):
    return mismatches(path, log.t, log.q, robot, qd=log.qd, effort=log.torque, current=log.current, jaw=log.jaw, **kw)


# -- what rosbags reads is what was written ---------------------------------------------------------
@pytest.mark.parametrize("model, samples, seed", [("bravo7", 1, 1), ("bravo7", 2, 2), ("bravo7", 37, 3), ("bravo7_mk2", 1500, 4), ("bravo5_mk2", 400, 5), ("alpha5", 53, 6)])
def test_rosbags_reads_back_the_arm_log_written(tmp_path, model, samples, seed):
    robot = bravo7.Robot.preset(model)
    log = random_log(seed, samples, robot)
    path = tmp_path / "log.mcap"
    log.to_mcap(path, robot)
    assert arm_log_mismatches(path, log, robot) == []
    # Negative checks: a log that differs in one value, one stamp or one name fails the comparison.
    other = random_log(seed, samples, robot)
    other.torque[samples // 2, robot.dof - 1] += 1e-9
    assert arm_log_mismatches(path, other, robot) == ["/joint_states: effort differs"]
    shifted = random_log(seed, samples, robot)
    shifted.t[-1] += 2e-9
    assert any("log times differ" in m for m in arm_log_mismatches(path, shifted, robot))
    renamed = list(robot.joint_names)
    renamed[0] = "other"
    assert arm_log_mismatches(path, log, robot, names=renamed) == ["/joint_states: names differ", "/joint_currents: names or empty fields differ"]


def test_a_start_time_moves_every_stamp_and_the_reader_takes_it_back(tmp_path):
    robot = bravo7.Robot.bravo7()
    log = random_log(10, 200, robot)
    start = 1_766_620_800_123_456_789  # 2025-12-25 00:00:00.123456789 UTC, ns
    path = tmp_path / "log.mcap"
    log.to_mcap(path, robot, start_time=start)
    assert arm_log_mismatches(path, log, robot, start_time=start) == []
    assert arm_log_mismatches(path, log, robot) != []  # the stamps are not at the default epoch
    t, q, names = bm.read_joint_states(path)
    assert np.abs(t - log.t).max() <= 1e-9 and np.array_equal(q, log.q) and names == list(robot.joint_names)
    t0, _, _ = bm.read_joint_states(path, start_time=0)
    assert t0[0] == pytest.approx(start / 1e9 + log.t[0], abs=1e-6)


def test_a_simulation_written_as_mcap_reads_back_in_rosbags(tmp_path):
    robot = bravo7.Robot.bravo7()
    sim = robot.simulate(robot.home, np.zeros(6), 0.25, dt=1e-3, controller=bravo7.PDGravity(50.0, 5.0, robot.home))
    path = tmp_path / "sim.mcap"
    sim.to_mcap(path, robot)
    assert mismatches(path, sim.t, sim.q, robot, qd=sim.qd, effort=sim.tau) == []
    assert mismatches(path, sim.t, sim.q, robot, qd=sim.qd, effort=sim.tau + 1e-6) == ["/joint_states: effort differs"]
    # The module-level writer is the same file, message for message.
    again = tmp_path / "again.mcap"
    bm.write_simulation(sim, robot, again)
    assert read_with_rosbags(again)[0] == read_with_rosbags(path)[0]
    assert mismatches(again, sim.t, sim.q, robot, qd=sim.qd, effort=sim.tau) == []
    with pytest.raises(bravo7.InputTypeError, match=r"^robot: expected the bravo7.Robot that ran the simulation .*got str$"):
        sim.to_mcap(tmp_path / "x.mcap", "bravo7")
    assert not (tmp_path / "x.mcap").exists()


def test_a_log_without_a_robot_has_no_tf_and_its_own_joint_names(tmp_path):
    robot = bravo7.Robot.bravo7()
    log = random_log(11, 50, robot)
    path = tmp_path / "log.mcap"
    log.to_mcap(path)
    assert arm_log_mismatches(path, log, robot, tf=False) == []
    assert arm_log_mismatches(path, log, robot) != []  # no /tf in it


def test_the_schemas_stored_are_rosbags_own_ros2_definitions():
    store = typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)
    for text, name, count in ((bm.JOINT_STATE_DEFINITION, JOINT_STATE, 3), (bm.TF_MESSAGE_DEFINITION, TF_MESSAGE, 7)):
        types = typesys.get_types_from_msg(text, name)
        assert len(types) == count and all(store.fielddefs[k] == v for k, v in types.items()), name
    wrong = typesys.get_types_from_msg(bm.JOINT_STATE_DEFINITION.replace("float64[] effort", "float32[] effort"), JOINT_STATE)
    assert wrong[JOINT_STATE] != store.fielddefs[JOINT_STATE]


def test_frames_at_half_turns_are_exact(tmp_path):
    # Rotations by pi about axes where the trace is -1: the quaternion's w is 0, its sign taken from
    # the largest component; checked against the matrix through this file's own formula.
    axes = np.array([[1, 1, 0], [1, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 0], [0, 1, 0], [0, 0, 1], [1, -1, 1e-9]], dtype=float)
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    angles = np.array([np.pi, np.pi, np.pi, np.pi, np.pi, np.pi, np.pi, np.pi - 1e-12])
    mats = np.array([np.cos(a) * np.eye(3) + np.sin(a) * np.cross(np.eye(3), u) + (1 - np.cos(a)) * np.outer(u, u) for u, a in zip(axes, angles)])
    quats = quaternions(mats)
    for qq, m in zip(quats, mats):
        assert qq[3] >= 0 and np.abs(rotation(*qq) - m).max() < 1e-15
    assert np.abs(rotation(*quats[0]) - mats[1]).max() > 0.1  # the check can fail


# -- our reader, on files of the MCAP project's own ROS 2 writer -----------------------------------
def write_with_mcap_ros2(path, messages, topic="/joint_states"):
    from mcap_ros2.writer import Writer

    with open(path, "wb") as f:
        writer = Writer(f)
        schema = writer.register_msgdef(JOINT_STATE, bm.JOINT_STATE_DEFINITION)
        for stamp, msg in messages:
            writer.write_message(topic, schema, msg, log_time=stamp, publish_time=stamp)
        writer.finish()


def joint_state(stamp, names, position, velocity=(), effort=()):
    return {
        "header": {"stamp": {"sec": stamp // 10**9, "nanosec": stamp % 10**9}, "frame_id": "base"},
        "name": names,
        "position": list(position),
        "velocity": list(velocity),
        "effort": list(effort),
    }


def test_our_reader_reads_a_recording_of_the_mcap_projects_writer(tmp_path):
    rng = np.random.default_rng(12)
    names = ["a", "bb", "ccc"]
    q = rng.normal(size=(20, 3))
    start = 1_700_000_000 * 10**9
    stamps = [start + 1_000_000 * k + int(rng.integers(0, 1000)) for k in range(20)]
    path = tmp_path / "ros.mcap"
    write_with_mcap_ros2(path, [(s, joint_state(s, names, p)) for s, p in zip(stamps, q)])
    log = bm.read_joint_log(path)
    assert log.joint_names == names and log.qd is None and log.effort is None
    assert np.array_equal(log.q, q) and log.start_time == stamps[0]  # no bravo7 metadata: t starts at 0
    assert np.array_equal(log.t, (np.array(stamps) - stamps[0]) / 1e9)
    assert not np.array_equal(bm.read_joint_states(path)[1], q + 1e-12)
    # Messages that change their joints mid-file are refused, naming the message.
    mixed = tmp_path / "mixed.mcap"
    write_with_mcap_ros2(mixed, [(s, joint_state(s, names if k < 5 else names[::-1], p)) for k, (s, p) in enumerate(zip(stamps, q))])
    with pytest.raises(bravo7.ArgumentError, match=r"^path: expected every message on '/joint_states' to name the joints \['a', 'bb', 'ccc'\], got message 5 of .* naming \['ccc', 'bb', 'a'\]$"):
        bm.read_joint_log(mixed)


def test_a_recording_whose_headers_carry_no_time_is_read_on_its_log_time(tmp_path):
    """Many ROS nodes publish JointState with an unset header (stamp 0): the file's log time is then
    the clock, and the log says so; a file whose stamps do vary keeps its stamps."""
    names = ["a", "b"]
    q = np.arange(10.0).reshape(5, 2)
    log_times = [5_000_000_000 + 2_000_000 * k for k in range(5)]
    path = tmp_path / "unstamped.mcap"
    write_with_mcap_ros2(path, [(s, joint_state(0, names, p)) for s, p in zip(log_times, q)])
    log = bm.read_joint_log(path)
    assert log.clock == "log_time" and np.allclose(log.t, np.arange(5) * 2e-3) and np.array_equal(log.q, q)
    stamped = tmp_path / "stamped.mcap"
    write_with_mcap_ros2(stamped, [(s, joint_state(s + 7, names, p)) for s, p in zip(log_times, q)])
    assert bm.read_joint_log(stamped).clock == "header.stamp"


def test_a_written_log_has_the_mode_of_any_new_file(tmp_path):
    plain = tmp_path / "plain"
    plain.write_bytes(b"")
    path = tmp_path / "log.mcap"
    bm.write_joint_log(path, np.arange(3.0), np.zeros((3, 2)), joint_names=["a", "b"])
    assert (path.stat().st_mode & 0o777) == (plain.stat().st_mode & 0o777)


def test_identification_reads_the_log_back_from_mcap(tmp_path):
    robot = bravo7.Robot.bravo7()
    log = random_log(13, 300, robot)
    path = tmp_path / "log.mcap"
    log.to_mcap(path, robot)
    read = Log.from_mcap(path)
    assert np.abs(read.t - log.t).max() <= 1e-9 and np.array_equal(read.q, log.q) and np.array_equal(read.tau, log.torque)
    # With a robot, the columns come in its joint order: a file whose joints are reversed is put back.
    names = list(robot.joint_names)
    reversed_path = tmp_path / "reversed.mcap"
    bm.write_joint_log(reversed_path, log.t, log.q[:, ::-1], effort=log.torque[:, ::-1], joint_names=names[::-1])
    back = Log.from_mcap(reversed_path, robot=robot)
    assert np.array_equal(back.q, log.q) and np.array_equal(back.tau, log.torque)
    assert not np.array_equal(Log.from_mcap(reversed_path).q, log.q)
    # Currents only: torques are the currents times the actuators' N·m/A (V2.0 Table 6, Kt × 120).
    currents = tmp_path / "currents.mcap"
    bm.write_joint_log(currents, log.t, log.q, robot=robot, current=log.current)
    kt = np.array([0.222, 0.222, 0.215, 0.215, 0.215, 0.209]) * 120
    assert np.allclose(Log.from_mcap(currents, robot=robot).tau, log.current * kt, rtol=1e-12, atol=0)
    with pytest.raises(bravo7.ArgumentError, match=r"expected the joints of 'bravo5_mk2'"):
        Log.from_mcap(path, robot="bravo5_mk2")
    positions_only = tmp_path / "positions.mcap"
    bm.write_joint_log(positions_only, log.t, log.q, robot=robot)
    with pytest.raises(bravo7.ArgumentError, match=r"expected joint torques \(effort on '/joint_states'\) or motor currents on '/joint_currents', got neither"):
        Log.from_mcap(positions_only)


def test_a_recording_of_the_virtual_arm_carries_its_joint_names_into_mcap(tmp_path):
    from bravo7.reach import Arm, VirtualArm

    robot = bravo7.Robot.bravo5_mk2()
    with VirtualArm(robot) as sim, Arm(sim.url, robot) as arm:
        log = arm.record(0.2, hz=50)
    assert log.joint_names == list(robot.joint_names)
    path = tmp_path / "arm.mcap"
    log.to_mcap(path)
    assert arm_log_mismatches(path, log, robot, tf=False) == []
    with pytest.raises(bravo7.ArgumentError, match=r"^robot: expected the recording arm's joints \['axis_e'.*got 'bravo7' with \['axis_g'"):
        log.to_mcap(tmp_path / "wrong.mcap", bravo7.Robot.bravo7())


# -- the command -----------------------------------------------------------------------------------
def test_convert_writes_the_clients_csv_as_mcap(tmp_path, capsys):
    robot = bravo7.Robot.bravo7()
    log = random_log(14, 120, robot)
    csv = tmp_path / "log.csv"
    log.to_csv(str(csv))
    out = tmp_path / "log.mcap"
    assert cli.main(["convert", str(csv), str(out)]) == 0
    assert "120 samples" in capsys.readouterr().out
    # The CSV holds 9 significant digits: compare with what it holds, parsed here.
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    d = robot.dof
    t, q, qd, current, torque, jaw = table[:, 0], table[:, 1 : 1 + d], table[:, 1 + d : 1 + 2 * d], table[:, 1 + 2 * d : 1 + 3 * d], table[:, 1 + 3 * d : 1 + 4 * d], table[:, -1]
    assert mismatches(out, t, q, robot, qd=qd, effort=torque, current=current, jaw=jaw) == []
    assert mismatches(out, t, q, robot, qd=qd, effort=current, current=torque, jaw=jaw) != []
    # An existing output is kept unless --force.
    assert cli.main(["convert", str(csv), str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert cli.main(["convert", str(csv), str(out), "--force", "--model", "bravo7_mk2"]) == 0
    assert mismatches(out, t, q, bravo7.Robot.bravo7_mk2(), qd=qd, effort=torque, current=current, jaw=jaw) == []
    # A model of other joints is refused, naming the mismatch.
    assert cli.main(["convert", str(csv), str(tmp_path / "b5.mcap"), "--model", "bravo5_mk2"]) == 2
    assert "robot: expected a robot of 6 joints, one per q column" in capsys.readouterr().err
    assert not (tmp_path / "b5.mcap").exists()


def test_convert_writes_one_run_of_a_scenarios_csv(tmp_path, capsys):
    robot = bravo7.Robot.bravo7()
    runs = [
        ("free", robot.simulate(robot.home, np.zeros(6), 0.1, dt=1e-3)),
        ("held", robot.simulate(robot.home, np.zeros(6), 0.05, dt=1e-3, controller=bravo7.PDGravity(50.0, 5.0, robot.home))),
    ]
    csv = tmp_path / "scenario.csv"
    write_csv(csv, runs, every=0.005)
    out = tmp_path / "run1.mcap"
    assert cli.main(["convert", str(csv), str(out)]) == 2
    err = capsys.readouterr().err
    assert "run: expected one of the runs [0, 1]" in err and "run 1: held" in err and not out.exists()
    assert cli.main(["convert", str(csv), str(out), "--run", "1"]) == 0
    assert "scenario run 1: held" in capsys.readouterr().out
    lines = [line for line in csv.read_text().splitlines() if not line.startswith("#")]
    table = np.loadtxt(lines[1:], delimiter=",")
    mine = table[table[:, 0] == 1]
    assert mine.shape[0] == 11  # 0.05 s at one row per 5 ms
    t, q, qd, tau = mine[:, 1], mine[:, 2:8], mine[:, 8:14], mine[:, 14:20]
    assert mismatches(out, t, q, robot, qd=qd, effort=tau) == []
    other = table[table[:, 0] == 0]
    assert mismatches(out, other[:, 1], other[:, 2:8], robot, qd=other[:, 8:14], effort=other[:, 14:20]) != []
    assert cli.main(["convert", str(csv), str(tmp_path / "x.mcap"), "--run", "7"]) == 2
    assert "run: expected one of the runs [0, 1] of" in capsys.readouterr().err


def test_identify_reads_an_mcap_log(tmp_path, capsys):
    # The route only (an identification needs an exciting log): a .mcap log goes to Log.from_mcap,
    # whose errors name the file; a CSV of the same name would be refused as a CSV.
    fake = tmp_path / "log.mcap"
    fake.write_text("t [s],q1 [rad]\n0,0\n")
    assert cli.main(["identify", str(fake), "--out", str(tmp_path / "out")]) == 2
    assert "path: expected an MCAP file, got" in capsys.readouterr().err
    robot = bravo7.Robot.bravo7()
    short = tmp_path / "short.mcap"
    random_log(22, 50, robot).to_mcap(short, robot)
    assert cli.main(["identify", str(short), "--out", str(tmp_path / "out")]) == 2
    assert "log: expected at least 200 samples, got 50" in capsys.readouterr().err


def test_the_console_command_converts(tmp_path):
    robot = bravo7.Robot.bravo7()
    csv = tmp_path / "log.csv"
    random_log(15, 10, robot).to_csv(str(csv))
    done = subprocess.run([sys.executable, "-m", "bravo7", "convert", str(csv), str(tmp_path / "log.mcap")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "log.mcap").read_bytes()[:8] == b"\x89MCAP0\r\n"


# -- bad input -------------------------------------------------------------------------------------
def test_files_that_are_not_whole_mcap_are_named_with_what_was_expected(tmp_path):
    robot = bravo7.Robot.bravo7()
    log = random_log(16, 2000, robot)
    good = tmp_path / "good.mcap"
    log.to_mcap(good, robot)
    text = tmp_path / "log.csv"
    log.to_csv(str(text))
    with pytest.raises(bravo7.ArgumentError, match=r"^path: expected an MCAP file, got .*log\.csv, which does not start or end with the MCAP magic bytes"):
        bm.read_joint_states(text)
    half = tmp_path / "half.mcap"
    half.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(bravo7.ArgumentError, match=r"^path: expected a complete MCAP file, got .*half\.mcap, which is cut short or damaged"):
        bm.read_joint_states(half)
    damaged = bytearray(good.read_bytes())
    damaged[len(damaged) // 3] ^= 0xFF
    broken = tmp_path / "damaged.mcap"
    broken.write_bytes(bytes(damaged))
    with pytest.raises(bravo7.ArgumentError, match=r"^path: expected a complete MCAP file, got .*damaged\.mcap, which is cut short or damaged"):
        Log.from_mcap(broken)
    with pytest.raises(bravo7.ArgumentError, match=r"^path: expected a readable MCAP file, got .*missing\.mcap: No such file"):
        bm.read_joint_states(tmp_path / "missing.mcap")
    # A whole MCAP without joint states on the topic asked: the topics it holds are named.
    other = tmp_path / "other.mcap"
    write_with_mcap_ros2(other, [(1, joint_state(1, ["a"], [0.0]))], topic="/gripper")
    with pytest.raises(bravo7.ArgumentError, match=r"^path: expected sensor_msgs/msg/JointState messages on topic '/joint_states', got none in .*other\.mcap \(it holds /gripper \(sensor_msgs/msg/JointState\)\)$"):
        bm.read_joint_states(other)
    with pytest.raises(bravo7.ArgumentError, match=r"^path: expected '/tf' to carry sensor_msgs/msg/JointState in CDR, got tf2_msgs/msg/TFMessage in 'cdr'"):
        bm.read_joint_states(good, "/tf")
    assert bm.read_joint_states(good)[0].shape == (2000,)  # the whole file reads


def test_bad_logs_are_refused_before_anything_is_written(tmp_path):
    robot = bravo7.Robot.bravo7()
    log = random_log(17, 30, robot)
    path = tmp_path / "log.mcap"
    path.write_bytes(b"kept")
    nameless = ArmLog(log.t, log.q, log.qd, log.current, log.torque, log.jaw, log.q_command)
    with pytest.raises(bravo7.ArgumentError, match=r"^robot: expected a bravo7.Robot, or a log with joint_names \(Arm.record fills them\), for the joint names; got no robot and a log without joint_names$"):
        nameless.to_mcap(path)
    log.q[12, 3] = np.nan
    with pytest.raises(bravo7.NonFiniteError, match=r"^q: expected finite values in every row, got NaN or inf in row 12 \(.*nan.*\) and 0 more rows$"):
        log.to_mcap(path, robot)
    log = random_log(17, 30, robot)
    log.t[5] = log.t[4]
    with pytest.raises(bravo7.ArgumentError, match=r"^t: expected strictly increasing times, got t\[5\] = .* s after t\[4\] = .* s$"):
        log.to_mcap(path, robot)
    log = random_log(17, 30, robot)
    cases = [
        (lambda: bm.write_joint_log(path, log.t, log.q[:, :5], robot=robot), bravo7.ShapeError, r"^q: expected 6 columns, one per joint of robot 'bravo7', got shape \(30, 5\)$"),
        (lambda: bm.write_joint_log(path, log.t, log.q, effort=log.torque[:-1], robot=robot), bravo7.ShapeError, r"^effort: expected shape \(30, 6\), got \(29, 6\)$"),
        (lambda: bm.write_joint_log(path, log.t, log.q), bravo7.ArgumentError, r"^joint_names: expected the joint names \(a robot, or a log's joint_names\), got none$"),
        (lambda: bm.write_joint_log(path, log.t, log.q, joint_names=["a"]), bravo7.ShapeError, r"^joint_names: expected 6 joint names, one per column of q, got 1: \['a'\]$"),
        (lambda: bm.write_joint_log(path, log.t, log.q, robot=robot, start_time=-1), bravo7.ArgumentError, r"^start_time: expected 0 <= start_time"),
        (lambda: bm.write_joint_log(path, log.t, log.q, robot=robot, start_time=1.5), bravo7.InputTypeError, r"^start_time: expected a whole number of ns"),
        (lambda: bm.write_joint_log(path, log.t - 5, log.q, robot=robot), bravo7.ArgumentError, r"^t: expected start_time \+ t \* 1e9 within \[0, "),
        (lambda: bm.write_joint_log(path, log.t, log.q, robot=robot, compression="gzip"), bravo7.ArgumentError, r"^compression: expected one of zstd, lz4, none, got 'gzip'$"),
        (lambda: bm.write_joint_log(path, log.t, log.q, robot=robot, jaw=np.full(30, np.inf)), bravo7.NonFiniteError, r"^jaw: expected finite values in every row, got NaN or inf in row 0"),
        (lambda: bm.write_joint_log(tmp_path / "no" / "x.mcap", log.t, log.q, robot=robot), bravo7.ArgumentError, r"^path: expected a file in an existing folder, got .*x\.mcap \(the folder .*no does not exist\)$"),
        (lambda: bm.write_joint_log(3, log.t, log.q, robot=robot), bravo7.InputTypeError, r"^path: expected a file path \(str or os.PathLike\), got int$"),
        (lambda: log.to_mcap(path, "bravo7"), bravo7.InputTypeError, r"^robot: expected a bravo7.Robot .* got str$"),
    ]
    for call, kind, message in cases:
        with pytest.raises(kind, match=message):
            call()
    assert path.read_bytes() == b"kept" and sorted(os.listdir(tmp_path)) == ["log.mcap"]


def test_a_write_that_fails_midway_leaves_no_file(tmp_path, monkeypatch):
    import mcap.records

    robot = bravo7.Robot.bravo7()
    log = random_log(18, 3000, robot)
    path = tmp_path / "log.mcap"
    path.write_bytes(b"kept")
    calls = []
    original = mcap.records.Chunk.write

    def failing(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        return original(self, *args, **kwargs)

    monkeypatch.setattr(bm, "CHUNK_SIZE", 64 * 1024)
    monkeypatch.setattr(mcap.records.Chunk, "write", failing)
    with pytest.raises(OSError, match="No space left"):
        log.to_mcap(path, robot)
    assert len(calls) == 3
    assert path.read_bytes() == b"kept" and sorted(os.listdir(tmp_path)) == ["log.mcap"]
    monkeypatch.setattr(mcap.records.Chunk, "write", original)
    log.to_mcap(path, robot)
    assert arm_log_mismatches(path, log, robot) == []


def test_the_file_reads_through_its_indexes_as_the_mcap_writers_own_would(tmp_path, monkeypatch):
    # The same messages written by the MCAP library's Writer, one add_message each: read through the
    # summary, the chunk indexes and the message indexes (the library's seeking reader), both files
    # give the same messages, in the same order, and the same statistics.
    from mcap.reader import NonSeekingReader, make_reader
    from mcap.writer import Writer

    robot = bravo7.Robot.bravo7()
    log = random_log(21, 5000, robot)
    ours = tmp_path / "ours.mcap"
    monkeypatch.setattr(bm, "CHUNK_SIZE", 100 * 1024)  # several chunks
    log.to_mcap(ours, robot)
    theirs = tmp_path / "theirs.mcap"
    with open(ours, "rb") as f, open(theirs, "wb") as out:
        writer = Writer(out, chunk_size=100 * 1024)
        writer.start(profile="ros2", library="test")
        schemas, channels = {}, {}
        for schema, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(channel.topic, channel.message_encoding, schemas[schema.id])
            writer.add_message(channels[channel.id], message.log_time, message.data, message.publish_time, message.sequence)
        writer.finish()

    def read(path, **kw):
        with open(path, "rb") as f:
            reader = make_reader(f, validate_crcs=True)
            summary = reader.get_summary()
            messages = [(c.topic, s.name, m.log_time, m.publish_time, m.sequence, m.data) for s, c, m in reader.iter_messages(**kw)]
        stats = summary.statistics
        return messages, (stats.message_count, stats.channel_count, stats.schema_count, stats.message_start_time, stats.message_end_time, sorted(stats.channel_message_counts.values()))

    assert len(read(ours)[0]) == 4 * 5000
    assert read(ours) == read(theirs)
    window = dict(topics=["/tf", "/jaw_state"], starting_at=round(log.t[1000] * 1e9), ending_before=round(log.t[3000] * 1e9))
    assert read(ours, **window) == read(theirs, **window) and len(read(ours, **window)[0]) == 2 * 2000
    assert read(ours, reverse=True)[0] == read(theirs, reverse=True)[0] != read(ours)[0]
    # Without a summary or any index (the Writer told to write none), our reader reads the file from
    # the start, and finds the same.
    from mcap.writer import IndexType

    bare = tmp_path / "bare.mcap"
    with open(ours, "rb") as f, open(bare, "wb") as out:
        writer = Writer(out, chunk_size=100 * 1024, index_types=IndexType.NONE, repeat_channels=False, repeat_schemas=False, use_statistics=False, use_summary_offsets=False)
        writer.start(profile="ros2", library="test")
        ids = {}
        for schema, channel, message in NonSeekingReader(f).iter_messages(log_time_order=False):
            if channel.topic not in ids:
                ids[channel.topic] = writer.register_channel(channel.topic, channel.message_encoding, writer.register_schema(schema.name, schema.encoding, schema.data))
            writer.add_message(ids[channel.topic], message.log_time, message.data, message.publish_time, message.sequence)
        writer.finish()
    with open(bare, "rb") as f:
        assert make_reader(f).get_summary() is None
    full, stripped = bm.read_joint_log(ours), bm.read_joint_log(bare)
    assert stripped.start_time == int(round(log.t[0] * 1e9))  # no bravo7 metadata copied: the first stamp
    assert np.array_equal(stripped.q, full.q) and np.array_equal(stripped.effort, log.torque) and stripped.joint_names == full.joint_names
    assert np.array_equal(bm.read_joint_log(bare, "/joint_currents").effort, log.current)


def test_a_csv_with_a_nan_row_is_refused_naming_its_line(tmp_path, capsys):
    robot = bravo7.Robot.bravo7()
    log = random_log(19, 10, robot)
    log.qd[4, 2] = np.nan
    csv = tmp_path / "log.csv"
    log.to_csv(str(csv))
    assert cli.main(["convert", str(csv), str(tmp_path / "log.mcap")]) == 2
    assert "csv: expected finite values, got nan in column 'qd3 [rad/s]' on line 6 of" in capsys.readouterr().err
    assert not (tmp_path / "log.mcap").exists()
    csv.write_text("t [s],q1 [rad]\n0.0,zero\n")
    with pytest.raises(bravo7.ArgumentError, match=r"^csv: expected numbers, got 'zero' on line 2 of"):
        bm.convert_csv(csv, tmp_path / "x.mcap", robot)


def test_without_the_mcap_library_the_error_says_what_to_install(tmp_path, monkeypatch):
    robot = bravo7.Robot.bravo7()
    log = random_log(20, 5, robot)
    for name in ("mcap", "mcap.writer", "mcap.reader", "mcap.stream_reader"):
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(ImportError, match=r"pip install bravo7\[mcap\]"):
        log.to_mcap(tmp_path / "log.mcap", robot)
    with pytest.raises(ImportError, match=r"pip install bravo7\[mcap\]"):
        bm.read_joint_states(tmp_path / "log.mcap")
    assert os.listdir(tmp_path) == []
