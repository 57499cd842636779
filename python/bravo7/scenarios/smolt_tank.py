"""Scenario 4: in fresh water, the jaw tip on a straight line from a stowed pose down to a point
near the tank floor, a grasp (0.5 kg dead smolt), and back, under computed torque."""

from __future__ import annotations

import pathlib

import numpy as np

from .. import ComputedTorque, Robot, TrajectoryError
from .common import CT_KD, CT_KP, Report, Settings, _joint_error, _run, model_to_thesis, thesis_to_model
from .plotting import _begin, _legend, _save, animate
from .reporting import write_csv

STOWED_Q = np.array([-2.682, 2.404, 2.294, 2.862, 1.642, 2.972])
"""``bravo7`` variables: folded, jaws pointing down (16° from vertical), the jaw tip 0.47 m from the
base axis at the base's height. Chosen from seeded random configurations for a vertical line down
that keeps every joint within its limits and under its speed limit."""
TANK_DEPTH = 0.40
"""m. The pick-up point lies this far below the stowed jaw tip (near the floor of the tank)."""
SMOLT_MASS = 0.5
"""kg, the dead fish after the grasp."""
SMOLT_DENSITY = 1070.0
"""kg/m³. Fish tissue is denser than water (~1050-1100 kg/m³); a dead smolt that has lost its swim
bladder's air sinks, which is why it lies on the floor."""


TRAVEL = 6.0
"""s, each way along the line; at 3 s joint 5 would exceed its 45 °/s."""
HOLD = 1.0
"""s at rest at the floor (the grasp) and at the end."""


def line_ends(robot: Robot, depth: float = TANK_DEPTH) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The task's line for ``robot`` (a Bravo 7 model): the stowed configuration ``STOWED_Q`` in its
    variables, the stowed jaw-tip pose, and the pose ``depth`` m straight below it (4 × 4 each)."""
    stowed_q = thesis_to_model(robot, model_to_thesis(Robot.bravo7(), STOWED_Q))
    stowed = robot.fk(stowed_q)
    floor = stowed.copy()
    floor[2, 3] -= depth
    return stowed_q, stowed, floor


def task_path(robot: Robot, dt: float = 1e-3, travel: float = TRAVEL, hold: float = HOLD) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The smolt-tank task's motion for ``robot`` (a Bravo 7 model) without the fish: the straight
    line from the stowed pose down ``TANK_DEPTH`` in ``travel`` s, ``hold`` s at rest, the line back.
    Returns ``t`` (N,), ``q``, ``qd``, ``qdd`` (N, dof) at steps of ``dt`` s (the held-out
    trajectory of identification)."""
    stowed_q, stowed, floor = line_ends(robot)
    down = robot.cartesian_line(stowed_q, floor, travel, dt=dt)
    up = robot.cartesian_line(down.q[-1], stowed, travel, dt=dt)
    rest = int(round(hold / dt))
    q = np.vstack([down.q, np.repeat(down.q[-1:], rest, axis=0), up.q[1:]])
    qd = np.vstack([down.qd, np.zeros((rest, robot.dof)), up.qd[1:]])
    qdd = np.vstack([down.qdd, np.zeros((rest, robot.dof)), up.qdd[1:]])
    return dt * np.arange(q.shape[0]), q, qd, qdd


def smolt_tank(out_dir: pathlib.Path, settings: Settings) -> Report:
    """Down a straight line to the tank floor, grasp a dead smolt, and back, under computed torque."""
    plt, out = _begin(out_dir)
    robot = Robot.preset(settings.model)
    robot.set_medium("fresh_water")
    stowed_q, stowed, floor = line_ends(robot)
    travel, hold = TRAVEL, HOLD
    lines = [
        f"`{settings.model}` in fresh water. Stowed: q = {np.round(stowed_q, 3).tolist()} rad, jaw tip at "
        f"{np.round(stowed[:3, 3], 3).tolist()} m, jaws pointing down. A straight vertical line of "
        f"{TANK_DEPTH} m down in {travel:g} s (quintic time scaling, orientation held), {hold:g} s of grasp, "
        f"then the line back with the smolt ({SMOLT_MASS} kg, {SMOLT_DENSITY:g} kg/m³: "
        f"{1000 * SMOLT_MASS / SMOLT_DENSITY:.3f} L, apparent {SMOLT_MASS * (1 - 1000 / SMOLT_DENSITY):.3f} kg) "
        f"and {hold:g} s to settle. Computed torque kp = {CT_KP:g} /s², kd = {CT_KD:g} /s with the plant's model "
        f"(payload included after the grasp), {settings.integrator_for(robot)} at {1 / settings.dt:g} Hz, hard stops, saturation on.",
        "",
    ]
    try:
        down = robot.cartesian_line(stowed_q, floor, travel, dt=settings.dt)
    except TrajectoryError as e:
        lines.append(f"The path down cannot be followed: {e}")
        return Report("4_smolt_tank", "4. The smolt tank", lines, [])
    first, diverged = _run(robot, stowed_q, np.zeros(6), travel + hold, controller=ComputedTorque(CT_KP, CT_KD, down), **settings.sim_options())
    if first is None:
        lines.append(f"Diverged on the way down: {diverged}")
        return Report("4_smolt_tank", "4. The smolt tank", lines, [])
    carrying = robot.copy()
    carrying.set_payload(SMOLT_MASS, com=[0.0, 0.0, 0.0], volume=SMOLT_MASS / SMOLT_DENSITY)
    up = carrying.cartesian_line(down.q[-1], stowed, travel, dt=settings.dt)
    second, diverged = _run(carrying, first.q[-1], first.qd[-1], travel + hold, controller=ComputedTorque(CT_KP, CT_KD, up), **settings.sim_options())
    if second is None:
        lines.append(f"Diverged on the way up: {diverged}")
        return Report("4_smolt_tank", "4. The smolt tank", lines, [])
    t = np.concatenate([first.t, first.t[-1] + second.t[1:]])
    q = np.vstack([first.q, second.q[1:]])
    qd = np.vstack([first.qd, second.qd[1:]])
    # tau row k acts from sample k to k+1: the first run's last row (its final command) never acted.
    tau = np.vstack([first.tau[:-1], second.tau])
    q_ref = np.vstack([np.array([down.sample(s)[0] for s in first.t]), np.array([up.sample(s)[0] for s in second.t[1:]])])
    tip = robot.fk(q)[:, :3, 3]
    tip_ref = robot.fk(q_ref)[:, :3, 3]
    tip_error = np.linalg.norm(tip - tip_ref, axis=1)  # against where the reference is at that instant
    axis = (floor[:3, 3] - stowed[:3, 3]) / TANK_DEPTH
    offset = tip - stowed[:3, 3]
    off_line = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)  # distance to the line itself
    joint_error = np.abs(_joint_error(robot, q, q_ref)).max(axis=1)
    torque_ratio = np.abs(tau) / robot.effort_limit
    speed_ratio = np.abs(qd) / robot.velocity_limit
    lines += [
        "| quantity | value |",
        "|---|---|",
        f"| largest jaw-tip distance from the line | {1000 * off_line.max():.4f} mm |",
        f"| largest jaw-tip tracking error (to the reference point at the same instant) | {1000 * tip_error.max():.4f} mm |",
        f"| largest joint tracking error | {joint_error.max():.2e} rad |",
        f"| final jaw-tip error at the stowed pose | {1000 * np.linalg.norm(tip[-1] - stowed[:3, 3]):.4f} mm |",
        f"| peak torque / effort limit (joint) | {torque_ratio.max():.2f} ({np.unravel_index(torque_ratio.argmax(), torque_ratio.shape)[1] + 1}) |",
        f"| peak speed / velocity limit (joint) | {speed_ratio.max():.2f} ({np.unravel_index(speed_ratio.argmax(), speed_ratio.shape)[1] + 1}) |",
        f"| saturated periods | {first.saturated_periods + second.saturated_periods} |",
        f"| hard-stop events | {first.limit_stops + second.limit_stops} |",
        "",
        "Holding torques at the pick-up point, N·m: before the grasp "
        + str(np.round(robot.gravity_torque(down.q[-1]), 3).tolist())
        + ", with the smolt "
        + str(np.round(carrying.gravity_torque(down.q[-1]), 3).tolist())
        + ".",
    ]
    # The same way up with a controller that does not know about the smolt (its model has no payload).
    unaware, diverged = _run(
        carrying, first.q[-1], first.qd[-1], travel + hold, controller=ComputedTorque(CT_KP, CT_KD, up, model=robot), **settings.sim_options()
    )
    runs = [("down and grasp", first), ("up with the smolt", second)]
    if unaware is None:
        lines.append(f"With a controller unaware of the smolt the way up diverged: {diverged}")
    else:
        runs.append(("up with the smolt, controller unaware of it", unaware))
        up_ref = np.array([up.sample(s)[0] for s in unaware.t])
        tip_unaware = robot.fk(unaware.q)[:, :3, 3]
        err_unaware = np.linalg.norm(tip_unaware - robot.fk(up_ref)[:, :3, 3], axis=1)
        err_aware = tip_error[len(first.t) - 1 :]
        lines.append(
            f"With a controller whose model lacks the smolt (model mismatch, `ComputedTorque(..., model=robot_without_payload)`), "
            f"the way up tracks to {1000 * err_unaware.max():.3f} mm (against {1000 * err_aware.max():.4f} mm when it knows), "
            f"and ends {1000 * err_unaware[-1]:.3f} mm from the stowed pose: the {SMOLT_MASS * (1 - 1000 / SMOLT_DENSITY):.3f} kg "
            "it does not compensate is held only by the feedback gains."
        )
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    axes[0, 0].plot(t, 1000 * tip_error, label="to the reference point")
    axes[0, 0].plot(t, 1000 * off_line, label="to the line")
    axes[0, 0].set_title("jaw-tip error (mm)", fontsize=9)
    for i in range(6):
        axes[0, 1].plot(t, torque_ratio[:, i], label=f"joint {i + 1}")
        axes[1, 0].plot(t, speed_ratio[:, i], label=f"joint {i + 1}")
    axes[0, 1].set_title("|τ| / effort limit", fontsize=9)
    axes[1, 0].set_title("|q̇| / velocity limit", fontsize=9)
    axes[1, 1].plot(tip[:, 0], tip[:, 2], label="jaw tip")
    axes[1, 1].plot(tip_ref[:, 0], tip_ref[:, 2], "--", label="line")
    axes[1, 1].set_title("side view (x-z, m)", fontsize=9)
    axes[1, 1].set_aspect("equal", adjustable="datalim")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        _legend(ax, fontsize=7)
    for ax in axes.ravel()[:3]:
        ax.set_xlabel("t (s)")
        ax.axvline(first.t[-1], color="k", lw=0.6, ls=":")
    fig.suptitle("Smolt tank: down, grasp, up (computed torque, fresh water)")
    figure = _save(fig, out / "tracking.png")
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    gif = out / "pick_up.gif"
    animate(robot, q, gif, "smolt tank pick-up", 16 if settings.quick else 50, line=np.vstack([stowed[:3, 3], floor[:3, 3]]))
    return Report("4_smolt_tank", "4. The smolt tank", lines, [csv, figure, gif])
