"""Scenario 6: the smolt-tank pick-up of scenario 4 driven through the Reach protocol: our client
streams position demands over loopback UDP to an in-process virtual Bravo 7, as control code would
drive the real arm, and records what the arm reports. The line is the upper half of scenario 4's, at
its speeds (``DEPTH`` in ``TRAVEL`` s): the scenario runs on the wall clock, and its point (the
protocol's round trips, the client loop's jitter, the arm's lag behind a moving demand) needs no
more."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from .. import Robot, TrajectoryError
from ..reach import Arm, VirtualArm
from .common import Report, Settings
from .plotting import _begin, _legend, _save, write_replay
from .smolt_tank import TANK_DEPTH, line_ends
from .smolt_tank import TRAVEL as SCENARIO_4_TRAVEL

STREAM_HZ = 100.0
"""Rate of the client's loop: one read (position, velocity, current of all seven axes) and one
position demand per cycle."""
DEPTH = TANK_DEPTH / 2
"""m, the line down: half of scenario 4's."""
TRAVEL = SCENARIO_4_TRAVEL / 2
"""s, each way: half of scenario 4's, so that the demand moves at its speeds (a quintic's peak
speed is 1.875 × depth / travel). The whole motion, with a second at the floor and one at the end,
is 8 s of real time instead of 14 s (issue 21: the main command within 2 minutes)."""
JAW_OPEN = 0.030
"""m, the jaws' opening on the way down; they close on the smolt at the floor."""


def on_the_wire(out_dir: pathlib.Path, settings: Settings) -> Report:
    """The pick-up through the protocol: position mode, 100 Hz, loopback UDP, a virtual arm."""
    plt, out = _begin(out_dir)
    robot = Robot.preset(settings.model)
    robot.set_medium("fresh_water")
    depth = TANK_DEPTH / 4 if settings.quick else DEPTH
    travel = 3.0 if settings.quick else TRAVEL
    stowed_q, stowed, floor = line_ends(robot, depth)
    lines = [
        f"`{settings.model}` in fresh water, as a virtual arm (`bravo7.reach.VirtualArm`, 1 kHz on the wall clock, readings "
        f"with noise). Our client (`bravo7.reach.Arm`, loopback UDP) runs a {STREAM_HZ:g} Hz loop: read every axis "
        f"(one REQUEST of position, velocity and current per device), then send the next position demand of the "
        f"{depth} m line down ({travel:g} s{'' if settings.quick else ': the upper half of scenario 4’s line, at its speeds'}) and back, "
        f"jaws open {1000 * JAW_OPEN:g} mm on the way down and closed at the floor. "
        "The arm runs its own position loops (docs/virtual-arm.md); the client does no feedback of its own.",
        "",
    ]
    try:
        down = robot.cartesian_line(stowed_q, floor, travel, dt=1.0 / STREAM_HZ)
        up = robot.cartesian_line(down.q[-1], stowed, travel, dt=1.0 / STREAM_HZ)
    except TrajectoryError as e:
        lines.append(f"The path cannot be followed: {e}")
        return Report("6_on_the_wire", "6. On the wire", lines, [])
    hold = int(STREAM_HZ)  # one second at the floor, one at the end
    plan_q = np.vstack([down.q, np.repeat(down.q[-1:], hold, axis=0), up.q, np.repeat(up.q[-1:], hold, axis=0)])
    plan_jaw = np.concatenate([np.full(len(down.q), JAW_OPEN), np.full(hold // 2, JAW_OPEN), np.zeros(len(plan_q) - len(down.q) - hold // 2)])
    latencies = []
    with VirtualArm(robot, start=stowed_q, seed=6) as sim, Arm(sim.url, robot) as arm:
        step = {"k": 0}

        def command(state) -> None:
            k = min(step["k"], len(plan_q) - 1)
            arm.command_position(plan_q[k], jaw=plan_jaw[k])
            step["k"] += 1

        log = arm.record(len(plan_q) / STREAM_HZ, hz=STREAM_HZ, on_sample=command)
        # Request → reply round trips of one packet, for the latency figures.
        for _ in range(200 if settings.quick else 2000):
            t0 = time.perf_counter()
            arm.request([3], devices=[0x05])
            latencies.append(time.perf_counter() - t0)
        status = sim.status()
    latency = np.array(latencies) * 1e6
    intervals = np.diff(log.t) * 1e3
    # A sample's command was sent after its reading: compare each reading with the previous command.
    measured, commanded = log.q[1:], log.q_command[:-1]
    joint_error = np.abs(measured - commanded)
    tip = robot.fk(measured)[:, :3, 3]
    tip_cmd = robot.fk(commanded)[:, :3, 3]
    tip_error = np.linalg.norm(tip - tip_cmd, axis=1)
    final_tip = np.linalg.norm(robot.fk(log.q[-1])[:3, 3] - stowed[:3, 3])
    counters = status["counters"]
    lines += [
        "| quantity | value |",
        "|---|---|",
        f"| client loop | {len(log.t)} cycles; interval mean {intervals.mean():.2f} ms, std (jitter) {intervals.std():.3f} ms, max {intervals.max():.2f} ms |",
        f"| request → reply (one packet, Python client, loopback) | p50 {np.percentile(latency, 50):.0f} µs, p99 {np.percentile(latency, 99):.0f} µs, max {latency.max():.0f} µs |",
        f"| largest joint lag behind the demand | {joint_error.max():.4f} rad |",
        f"| largest jaw-tip distance from the demanded point | {1000 * tip_error.max():.1f} mm (the arm's position loops lag a moving demand) |",
        f"| final jaw-tip distance from the stowed pose | {1000 * final_tip:.2f} mm |",
        f"| virtual arm | real-time factor {status['real_time_factor']:.4f}, {status['late_periods']} late periods of {status['periods']}, "
        f"margin {status['margin']:.0f}× (period / busy time) |",
        f"| traffic | {counters['packets']} packets in, {counters['sent']} out, {counters['dropped']} dropped |",
    ]
    t = log.t[1:]
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for i in range(6):
        (line,) = axes[0, 0].plot(t, measured[:, i], label=f"q{i + 1}")
        axes[0, 0].plot(t, commanded[:, i], "--", color=line.get_color(), linewidth=0.8)
    axes[0, 0].set_title("joints: measured (solid) and commanded (dashed), rad", fontsize=9)
    axes[0, 1].plot(t, 1000 * tip_error)
    axes[0, 1].set_title("jaw tip: distance from the demanded point (mm)", fontsize=9)
    axes[1, 0].plot(tip[:, 0], tip[:, 2], label="measured")
    axes[1, 0].plot(tip_cmd[:, 0], tip_cmd[:, 2], "--", label="commanded")
    axes[1, 0].set_title("jaw tip, side view (x-z, m)", fontsize=9)
    axes[1, 0].set_aspect("equal", adjustable="datalim")
    axes[1, 1].hist(latency, bins=50)
    axes[1, 1].set_title("request → reply latency (µs)", fontsize=9)
    for ax in (axes[0, 0], axes[0, 1]):
        ax.set_xlabel("t (s, wall clock)")
    axes[0, 0].set_ylabel("rad")
    axes[0, 1].set_ylabel("mm")
    axes[1, 0].set_xlabel("x (m)")
    axes[1, 0].set_ylabel("z (m)")
    axes[1, 1].set_xlabel("µs, one packet, Python client, loopback")
    axes[1, 1].set_ylabel("requests")
    fig.suptitle(f"On the wire: the pick-up through the Reach protocol ({STREAM_HZ:g} Hz position demands, a virtual arm on loopback UDP)")
    for ax in axes.ravel():
        _legend(ax, fontsize=7)
    files = [_save(fig, out / "on_the_wire.png")]
    csv = out / "on_the_wire.csv"
    log.to_csv(str(csv))
    files.append(csv)
    files.append(write_replay(robot, log.t, log.q, out / "on_the_wire_3d.html", "on the wire: the arm as its client recorded it", tau=log.torque))
    return Report("6_on_the_wire", "6. On the wire", lines, files)
