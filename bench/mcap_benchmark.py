"""MCAP conversion speed: a 60 s log at 1 kHz (60,000 samples, 6 joints, /tf of 8 frames) written
as MCAP, best of a few runs, then read back; the MCAP project's ROS 2 writer (mcap-ros2-support's
dictionary encoder) on a slice of the same log, for comparison. Prints the times and the CPU.

    python bench/mcap_benchmark.py [--seconds 60] [--repeat 3]

Timed: the client's log (``ArmLog.to_mcap``: /joint_states, /tf, /joint_currents, /jaw_state:
240,000 messages), a simulation's (``write_simulation``: /joint_states, /tf: 120,000 messages),
each with the default zstd chunks, and ``read_joint_states`` of the first file; the MCAP library's
``Writer`` given the same payloads one ``add_message`` at a time. The target is
<= 2 s for the client's log. Run pinned to one core: ``taskset -c 1 python bench/mcap_benchmark.py``.
"""

from __future__ import annotations

import argparse
import pathlib
import subprocess
import tempfile
import time

import numpy as np

import bravo7
from bravo7 import mcap as bm
from bravo7._rotations import quaternions
from bravo7.reach import ArmLog


def cpu_name() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "unknown CPU"
    return next((line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("Model name")), "unknown CPU")


def best(repeat: int, f) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="log length, s (default: 60)")
    parser.add_argument("--repeat", type=int, default=3, help="runs, the best is printed (default: 3)")
    parser.add_argument("--ros2-samples", type=int, default=3000, help="samples written with mcap-ros2-support's writer (default: 3000)")
    args = parser.parse_args()
    robot = bravo7.Robot.bravo7()
    n = int(round(args.seconds * 1000))
    rng = np.random.default_rng(0)
    t = np.arange(n) * 1e-3
    q = robot.home + 0.5 * np.sin(np.outer(t, np.arange(1, 7) * 0.3))
    log = ArmLog(
        t=t,
        q=q,
        qd=rng.normal(size=(n, 6)),
        current=rng.normal(size=(n, 6)),
        torque=rng.normal(size=(n, 6)),
        jaw=rng.uniform(0, 0.1, n),
        q_command=np.full((n, 6), np.nan),
        joint_names=list(robot.joint_names),
    )
    sim = robot.simulate(robot.home, np.zeros(6), args.seconds, dt=1e-3)
    frames = len(robot.fk_all(robot.home))
    print(f"CPU: {cpu_name()}")
    print(f"log: {n} samples ({args.seconds:g} s at 1 kHz), {robot.dof} joints, /tf of {frames} frames")
    with tempfile.TemporaryDirectory() as folder:
        arm_path = pathlib.Path(folder) / "arm.mcap"
        sim_path = pathlib.Path(folder) / "sim.mcap"
        log.to_mcap(arm_path, robot)  # the first call imports the MCAP library
        arm = best(args.repeat, lambda: log.to_mcap(arm_path, robot))
        print(f"ArmLog.to_mcap (4 topics, {4 * n} messages): {arm:.3f} s ({arm_path.stat().st_size / 1e6:.1f} MB); target <= 2 s: {'met' if arm <= 2 else 'NOT met'}")
        for compression in ("lz4", "none"):
            other = best(args.repeat, lambda: log.to_mcap(arm_path, robot, compression=compression))
            print(f"  the same with compression={compression!r}: {other:.3f} s")
        log.to_mcap(arm_path, robot)
        simulation = best(args.repeat, lambda: bm.write_simulation(sim, robot, sim_path))
        print(f"write_simulation (2 topics, {2 * len(sim.t)} messages): {simulation:.3f} s ({sim_path.stat().st_size / 1e6:.1f} MB)")
        read = best(args.repeat, lambda: bm.read_joint_states(arm_path))
        print(f"read_joint_states of the client's log ({n} messages): {read:.3f} s")

        # The MCAP library's Writer given the same payloads: one add_message per message.
        from mcap.reader import NonSeekingReader
        from mcap.writer import Writer as McapWriter

        with open(arm_path, "rb") as f:
            records = [(c.topic, s.name, s.data, m.log_time, m.data, m.sequence) for s, c, m in NonSeekingReader(f).iter_messages(log_time_order=False)]

        def library_writer() -> None:
            with open(pathlib.Path(folder) / "library.mcap", "wb") as out:
                writer = McapWriter(out)
                writer.start(profile="ros2", library="bench")
                ids: dict = {}
                schema_ids: dict = {}
                for topic, name, data, log_time, payload, sequence in records:
                    if topic not in ids:
                        if name not in schema_ids:
                            schema_ids[name] = writer.register_schema(name, "ros2msg", data)
                        ids[topic] = writer.register_channel(topic, "cdr", schema_ids[name])
                    writer.add_message(ids[topic], log_time, payload, log_time, sequence)
                writer.finish()

        library = best(1, library_writer)
        print(f"the MCAP library's Writer, add_message for each of the same {len(records)} payloads (encoding not counted): {library:.3f} s")

        # The MCAP project's ROS 2 writer: a Python dictionary per message, encoded from the schema.
        from mcap_ros2.writer import Writer

        m = min(args.ros2_samples, n)
        poses = robot.fk_all(q[:m])
        quats = quaternions(poses[..., :3, :3])
        names = bm.frame_names(robot)
        start = time.perf_counter()
        with open(pathlib.Path(folder) / "ros2.mcap", "wb") as f:
            writer = Writer(f)
            js = writer.register_msgdef(bm.JOINT_STATE, bm.JOINT_STATE_DEFINITION)
            tf = writer.register_msgdef(bm.TF_MESSAGE, bm.TF_MESSAGE_DEFINITION)
            for k in range(m):
                ns = int(round(t[k] * 1e9))
                header = {"stamp": {"sec": ns // 10**9, "nanosec": ns % 10**9}, "frame_id": ""}
                joint = {"header": header, "name": robot.joint_names, "position": q[k].tolist(), "velocity": log.qd[k].tolist(), "effort": log.torque[k].tolist()}
                writer.write_message("/joint_states", js, joint, log_time=ns, publish_time=ns)
                transforms = [
                    {
                        "header": {"stamp": header["stamp"], "frame_id": "world"},
                        "child_frame_id": names[i],
                        "transform": {
                            "translation": dict(zip("xyz", poses[k, i, :3, 3].tolist())),
                            "rotation": dict(zip("xyzw", quats[k, i].tolist())),
                        },
                    }
                    for i in range(frames)
                ]
                writer.write_message("/tf", tf, {"transforms": transforms}, log_time=ns, publish_time=ns)
                writer.write_message("/joint_currents", js, {"header": header, "name": robot.joint_names, "position": [], "velocity": [], "effort": log.current[k].tolist()}, log_time=ns, publish_time=ns)
                writer.write_message("/jaw_state", js, {"header": header, "name": ["jaws"], "position": [float(log.jaw[k])], "velocity": [], "effort": []}, log_time=ns, publish_time=ns)
            writer.finish()
        ros2 = time.perf_counter() - start
        print(f"mcap-ros2-support's Writer, the same 4 topics: {ros2:.3f} s for {m} samples, {ros2 * n / m:.1f} s for {n} scaled")


if __name__ == "__main__":
    main()
