"""Scenario 9: the smolt-tank pick-up of scenario 4 where the arm must not go. A round tank's wall, its
floor and the frame the arm is bolted to are obstacles (``Robot.add_obstacle``): an IK target behind
the wall is refused, the pick-up line is planned with a clearance and its closest pair is followed
over time. Then over the wire: a client sets a box obstacle on a virtual arm and commands the arm
into it; the arm stops at its margin and flags the collision (COLLISION FLAG 0xAF), as the
firmware's workspace restrictions do."""

from __future__ import annotations

import pathlib

import numpy as np

from .. import Robot, Shape, TrajectoryError
from .._smolt_tank import TANK_DEPTH, TRAVEL, line_ends
from ..reach import Arm, VirtualArm
from .common import Report, Settings
from .plotting import _begin, _legend, _save, write_replay

CLEARANCE = 0.02
"""m, what every checked pair must keep: the IK's ``clearance=`` and the line's."""
TANK_CENTRE = np.array([0.40, 0.30])
"""m, world x, y of the round tank's axis (the base stands inside the tank, near its wall)."""
TANK_RADIUS = 0.60
"""m, the tank wall's inner radius."""
FLOOR_BELOW_PICK_UP = 0.06
"""m, the tank floor's depth below the pick-up point (the jaw tip at the end of the line)."""
FRAME_BOX = (np.array([-0.02, 0.0, -0.26]), np.array([0.14, 0.30, 0.30]))
"""m, centre and full sides of the box of the frame under the base that the arm is bolted to."""
BEHIND_WALL = 0.05
"""m, how far beyond the wall the refused target lies."""
WIRE_START = np.array([-3.1, 1.6, 1.6, 0.0, 1.6, 0.0])
"""rad, where the virtual arm starts for the wire part (``VirtualArm``'s READY posture for the Bravo 7)."""
WIRE_SWING = 0.6
"""rad, how far the client commands joint 1 on: through the box, which sits 0.3 rad on."""
WIRE_SECONDS = 2.5
"""s of wall-clock time the client records the arm for."""
FIRMWARE_MARGIN = 5e-3
"""m, the margin at which the virtual arm stops (docs/virtual-arm.md, "Workspace restrictions")."""


def keep_out_robot(settings_model: str) -> tuple[Robot, dict]:
    """The preset with the tank's wall, floor and the frame box as obstacles, and the obstacles'
    numbers for drawing."""
    robot = Robot.preset(settings_model)
    _, _, floor = line_ends(robot)
    floor_z = floor[2, 3] - FLOOR_BELOW_PICK_UP
    wall = np.eye(4)
    wall[:2, 3] = TANK_CENTRE
    robot.add_obstacle("tank wall", Shape.tank_wall(TANK_RADIUS), wall)
    below = np.eye(4)
    below[2, 3] = floor_z
    robot.add_obstacle("tank floor", Shape.half_space(), below)
    box = np.eye(4)
    box[:3, 3] = FRAME_BOX[0]
    robot.add_obstacle("frame", Shape.box(FRAME_BOX[1]), box)
    return robot, {"floor_z": floor_z}


def keep_out(out_dir: pathlib.Path, settings: Settings) -> Report:
    """Obstacles of a round tank: a target behind the wall refused, the pick-up planned clear."""
    plt, out = _begin(out_dir)
    robot, scene = keep_out_robot(settings.model)
    stowed_q, stowed, floor = line_ends(robot)
    travel = TRAVEL  # scenario 4's: faster, the wrist passes its velocity limit (and the line is cheap at 50 Hz)
    dt = 0.02
    lines = [
        f"`{settings.model}` in a round tank: its wall a `Shape.tank_wall` of radius {TANK_RADIUS} m about "
        f"(x, y) = {TANK_CENTRE.tolist()} m, its floor a half-space at z = {scene['floor_z']:.3f} m "
        f"({FLOOR_BELOW_PICK_UP} m below the pick-up point), and the frame under the base a box of "
        f"{FRAME_BOX[1].tolist()} m at {FRAME_BOX[0].tolist()} m, all added with `Robot.add_obstacle`. "
        f"Each is checked against every link of the arm (not the base); with the arm's own pairs, "
        f"{len(robot.checked_collision_pairs)} pairs. Clearance asked: {CLEARANCE} m.",
        "",
    ]
    # An IK target behind the wall, within the arm's reach: beyond the wall on the line from the
    # tank's axis through the base (the wall's nearest stretch), 0.25 m below the base.
    pick = floor[:3, 3]
    outwards = np.append(-TANK_CENTRE / np.linalg.norm(TANK_CENTRE), 0.0)
    behind = floor.copy()
    behind[:3, 3] = np.append(TANK_CENTRE, -0.25) + (TANK_RADIUS + BEHIND_WALL) * outwards
    free = robot.ik(behind, stowed_q)
    kept = robot.ik(behind, stowed_q, clearance=CLEARANCE)
    where = robot.closest_collision_pair(free.q)
    assert where is not None  # the obstacles are checked pairs
    names = [o["name"] for o in robot.collision_objects]
    lines += [
        f"An IK target {BEHIND_WALL} m behind the wall, at {np.round(behind[:3, 3], 3).tolist()} m: without a clearance "
        f"the solver {'reaches it' if free.converged else 'does not reach it'} (position error {free.pos_err:.1e} m), "
        f"its answer's closest pair '{names[where[0]]}' – '{names[where[1]]}' at {where[2].distance:.3f} m; with "
        f"`clearance={CLEARANCE}` it is {'**converged** (wrong)' if kept.converged else 'refused: converged = False'} "
        f"(best position error {kept.pos_err:.3f} m).",
        "",
    ]
    try:
        down = robot.cartesian_line(stowed_q, floor, travel, dt=dt, clearance=CLEARANCE)
        up = robot.cartesian_line(down.q[-1], stowed, travel, dt=dt, clearance=CLEARANCE)
    except TrajectoryError as e:
        lines.append(f"The pick-up line cannot be followed: {e}")
        return Report("9_keep_out", "9. Keep-out", lines, [])
    q = np.vstack([down.q, up.q[1:]])
    t = dt * np.arange(len(q))
    distances = robot.collision_distances(q)
    pairs = robot.checked_collision_pairs
    objects = robot.collision_objects
    is_obstacle = np.array([objects[i]["frame"] == "world" or objects[j]["frame"] == "world" for i, j in pairs])
    self_closest = distances[:, ~is_obstacle].min(axis=1)
    obstacle_closest = distances[:, is_obstacle].min(axis=1)
    k = int(np.argmin(obstacle_closest))
    nearest = pairs[int(np.flatnonzero(is_obstacle)[np.argmin(distances[k, is_obstacle])])]
    found = robot.check_path(q, CLEARANCE)
    # The same line a floor 4 cm higher: the line ends inside the clearance, and says where.
    higher, _ = keep_out_robot(settings.model)
    higher.remove_collision_object("tank floor")
    raised = np.eye(4)
    raised[2, 3] = scene["floor_z"] + FLOOR_BELOW_PICK_UP - 0.01
    higher.add_obstacle("tank floor", Shape.half_space(), raised)
    try:
        higher.cartesian_line(stowed_q, floor, travel, dt=dt, clearance=CLEARANCE)
        stopped = "was followed (wrong: the floor is 1 cm below the pick-up point)"
    except TrajectoryError as e:
        stopped = f"stops short: {e}"
    lines += [
        "| quantity | value |",
        "|---|---|",
        f"| pick-up line ({TANK_DEPTH} m down and back, {travel:g} s each way, planned with `clearance={CLEARANCE}`) | {len(q)} samples |",
        f"| closest obstacle pair over the motion | '{names[nearest[0]]}' – '{names[nearest[1]]}', {obstacle_closest.min():.4f} m at t = {t[k]:.2f} s |",
        f"| closest self pair over the motion | {self_closest.min():.4f} m |",
        f"| `check_path(q, {CLEARANCE})` | {'no sample closer' if found is None else f'sample {found[0]} closer'} |",
        "",
        f"The same line with the floor raised to 1 cm below the pick-up point {stopped}",
    ]
    wire_lines, wire = over_the_wire(settings)
    lines += ["", *wire_lines]
    fig, axes = plt.subplots(1, 4 if wire else 3, figsize=(18 if wire else 14, 4.5))
    axes[0].plot(t, 1000 * obstacle_closest, label="closest obstacle pair")
    axes[0].plot(t, 1000 * self_closest, label="closest self pair")
    axes[0].axhline(1000 * CLEARANCE, color="k", ls="--", lw=0.8, label=f"clearance {1000 * CLEARANCE:g} mm")
    axes[0].set_xlabel("t (s)")
    axes[0].set_title("clearance of the closest pair (mm)", fontsize=9)
    frames = robot.fk_all(q[:: max(1, len(q) // 8)])[:, :, :3, 3]
    for ax, (a, b), view in ((axes[1], (0, 2), "side (x-z, m)"), (axes[2], (0, 1), "top (x-y, m)")):
        for origins in frames:
            ax.plot(origins[:, a], origins[:, b], "o-", color="tab:blue", lw=1.5, ms=2, alpha=0.5)
        tip = robot.fk(q)[:, :3, 3]
        ax.plot(tip[:, a], tip[:, b], color="tab:orange", lw=1, label="jaw tip")
        ax.plot(behind[a, 3], behind[b, 3], "x", color="tab:red", ms=9, label="refused target")
        centre, size = FRAME_BOX
        ax.add_patch(plt.Rectangle((centre[a] - size[a] / 2, centre[b] - size[b] / 2), size[a], size[b], color="0.6", alpha=0.5, label="frame box"))
        ax.set_title(view, fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
    angle = np.linspace(0, 2 * np.pi, 200)
    axes[2].plot(TANK_CENTRE[0] + TANK_RADIUS * np.cos(angle), TANK_CENTRE[1] + TANK_RADIUS * np.sin(angle), color="tab:brown", label="tank wall")
    # Side view: the floor, and the wall where the plane y = the pick-up's y cuts it.
    axes[1].axhline(scene["floor_z"], color="tab:brown", lw=2, label="tank floor")
    half = np.sqrt(max(TANK_RADIUS**2 - (pick[1] - TANK_CENTRE[1]) ** 2, 0.0))
    for k, x in enumerate((TANK_CENTRE[0] - half, TANK_CENTRE[0] + half)):
        axes[1].axvline(x, color="tab:brown", lw=1, label="tank wall (cut at the pick-up's y)" if k == 0 else None)
    for ax, (a, b) in ((axes[1], (0, 2)), (axes[2], (0, 1))):
        ax.set_xlabel("xyz"[a] + " (m)")
        ax.set_ylabel("xyz"[b] + " (m)")
    axes[0].set_ylabel("distance (mm)")
    if wire:
        t_wire, to_box, q1, q1_command = wire
        axes[3].plot(t_wire, 1000 * to_box, label="arm to the box (mm)")
        axes[3].axhline(1000 * FIRMWARE_MARGIN, color="k", ls="--", lw=0.8, label=f"firmware margin {1000 * FIRMWARE_MARGIN:g} mm")
        twin = axes[3].twinx()
        twin.plot(t_wire, q1, color="tab:green", lw=1, label="q1 (rad)")
        twin.plot(t_wire, q1_command, color="tab:green", ls=":", lw=1, label="q1 commanded (rad)")
        twin.legend(fontsize=7, loc="center right")
        twin.set_ylabel("q1 (rad)")
        axes[3].set_ylabel("distance (mm)")
        axes[3].set_xlabel("t (s, wall clock)")
        axes[3].set_title("over the wire: commanded into a box it has set", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
        _legend(ax, fontsize=7)
    fig.suptitle("Keep-out: a round tank's wall and floor, and the frame under the base, as obstacles")
    figure = _save(fig, out / "keep_out.png")
    csv = out / "clearance.csv"
    with open(csv, "w") as f:
        f.write(f"# scenario 9: clearance of the closest pairs along the pick-up line, clearance asked {CLEARANCE} m\n")
        f.write("t [s],closest obstacle pair [m],closest self pair [m]\n")
        np.savetxt(f, np.column_stack([t, obstacle_closest, self_closest]), delimiter=",", fmt="%.6g")
    replay = write_replay(robot, t, q, out / "keep_out_3d.html", "keep-out: the pick-up line past the tank's wall, floor and frame (red)")
    return Report("9_keep_out", "9. Keep-out", lines, [csv, figure, replay])


def over_the_wire(settings: Settings) -> tuple[list[str], tuple | None]:
    """A client on loopback sets box obstacle 1 where joint 1's sweep takes the jaws 0.3 rad on from
    ``WIRE_START``, commands joint 1 ``WIRE_SWING`` rad on (position mode), records the arm, and
    reads its collision status. Returns the summary lines and, for the plot, the times, the arm's
    distance to the box (computed here from the recorded joints and the robot's objects), and joint
    1 measured and commanded; no plot data for a model without workspace restrictions."""
    robot = Robot.preset(settings.model)
    if robot.dof < 5:
        return [f"`{settings.model}` has fewer than five joints: no workspace restrictions to set (docs/protocol.md)."], None
    robot.set_medium("fresh_water")
    swung = WIRE_START.copy()
    swung[0] += WIRE_SWING / 2
    centre = np.round(robot.fk(swung)[:3, 3] * 1e3) * 1e-3  # whole mm: the packet's floats hold it exactly
    lo, hi = centre - 0.04, centre + 0.04
    target = WIRE_START.copy()
    target[0] += WIRE_SWING
    with VirtualArm(robot, start=WIRE_START, noise=False, seed=9) as sim, Arm(sim.url, robot) as arm:
        arm.set_box_obstacle(1, lo, hi)
        arm.command_position(target)
        log = arm.record(1.0 if settings.quick else WIRE_SECONDS, hz=50.0)
        collision = arm.collision()
    # The arm's distance to the box, from what it reported: the box as a world obstacle of a copy.
    with_box = Robot.preset(settings.model)
    box = np.eye(4)
    box[:3, 3] = (lo + hi) / 2
    k = with_box.add_obstacle("box 1", Shape.box(hi - lo), box)
    columns = [p for p, pair in enumerate(with_box.checked_collision_pairs) if k in pair]
    to_box = with_box.collision_distances(log.q)[:, columns].min(axis=1)
    held = to_box[-1]
    lines = [
        f"Over the wire: our client (`bravo7.reach.Arm`, loopback UDP) sets BOX OBSTACLE 1 (0xA5), an 80 mm cube centred at "
        f"{np.round(centre, 3).tolist()} m where joint 1's sweep takes the jaws {WIRE_SWING / 2:g} rad on, then commands joint 1 "
        f"{WIRE_SWING:g} rad on (position mode) and records the arm for {log.t[-1]:.1f} s at 50 Hz.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| joint 1 at the end | {log.q[-1, 0] - WIRE_START[0]:.3f} rad on of the {WIRE_SWING:g} commanded |",
        f"| arm to the box at the end (computed from the reported joints) | {1000 * held:.2f} mm (margin {1000 * FIRMWARE_MARGIN:g} mm) |",
        f"| closest over the record | {1000 * to_box.min():.2f} mm |",
        f"| COLLISION FLAG (0xAF) | type {collision.kind}, obstacle id {collision.obstacle_id:#04x}, actuators {collision.actuators} |",
        f"| COLLISION COORDINATES (0xB1) | {np.round(1000 * collision.point, 1).tolist()} mm |",
    ]
    return lines, (log.t - log.t[0], to_box, log.q[:, 0], log.q_command[:, 0])
