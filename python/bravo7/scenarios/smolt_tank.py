"""Scenario 4: in fresh water, the jaw tip on a straight line from a stowed pose down to a point
near the tank floor, a grasp (0.5 kg dead smolt), and back, under computed torque."""

from __future__ import annotations

import pathlib

import numpy as np

from .. import ComputedTorque, Robot, TrajectoryError
from .._smolt_tank import (  # noqa: F401  (the task lives below the scenarios and the Monte Carlo; its names stay here too)
    HOLD,
    SMOLT_DENSITY,
    SMOLT_MASS,
    STOWED_Q,
    TANK_DEPTH,
    TRAVEL,
    PickUp,
    TankTask,
    _interpolate,
    line_ends,
    pick_up,
    tank_task,
    with_smolt,
)
from .common import CT_KD, CT_KP, Report, Settings, _run
from .plotting import _begin, _legend, _save, animate
from .reporting import write_csv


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
        task = tank_task(robot, settings.dt)
    except TrajectoryError as e:
        lines.append(f"The path cannot be followed: {e}")
        return Report("4_smolt_tank", "4. The smolt tank", lines, [])
    run = pick_up(robot, task, settings.integrator)
    if run.diverged is not None:
        lines.append(run.diverged)
        return Report("4_smolt_tank", "4. The smolt tank", lines, [])
    assert run.first is not None and run.second is not None and run.q is not None and run.qd is not None and run.tau is not None
    assert run.tip is not None and run.tip_error is not None and run.off_line is not None and run.joint_error is not None
    first, second, down, up = run.first, run.second, task.down, task.up
    t, q, qd, tau, tip, tip_ref = run.t, run.q, run.qd, run.tau, run.tip, task.tip_ref
    tip_error, off_line, joint_error = run.tip_error, run.off_line, run.joint_error
    carrying = with_smolt(robot)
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
        up_ref = _interpolate(up, unaware.t)  # up.sample at every instant, vectorised (one call each: 1 s)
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
    axes[1, 1].set_title("jaw tip, side view (x-z, m)", fontsize=9)
    axes[1, 1].set_xlabel("x (m)")
    axes[1, 1].set_ylabel("z (m)")
    axes[1, 1].set_aspect("equal", adjustable="datalim")
    axes[0, 0].set_ylabel("mm")
    axes[0, 1].set_ylabel("|τ| / effort limit")
    axes[1, 0].set_ylabel("|q̇| / velocity limit")
    for ax in axes.ravel()[:3]:
        ax.set_xlabel("t (s)")
        ax.axvline(first.t[-1], color="k", lw=0.6, ls=":", label=f"grasp: smolt taken (t = {first.t[-1]:g} s)")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        _legend(ax, fontsize=7)
    fig.suptitle("Smolt tank: down, grasp, up (computed torque, fresh water)")
    figure = _save(fig, out / "tracking.png")
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    gif = out / "pick_up.gif"
    animate(robot, q, gif, f"smolt tank pick-up: down the line, grasp, back up ({settings.model} in {settings.medium.replace('_', ' ')})", 16 if settings.quick else 50, line=np.vstack([stowed[:3, 3], floor[:3, 3]]), t=t)
    return Report("4_smolt_tank", "4. The smolt tank", lines, [csv, figure, gif])
