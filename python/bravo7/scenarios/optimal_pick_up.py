"""Scenario 10: the smolt-tank pick-up's way down (scenario 4: stowed pose to the pick-up pose in
the same time, in fresh water) planned by trajectory optimisation for the least actuator effort,
against scenario 4's straight line with quintic time scaling."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from .. import ComputedTorque, Robot, SampledPath
from .._smolt_tank import CT_KD, CT_KP, TRAVEL, line_ends
from .common import Report, Settings
from .plotting import _begin, _legend, _save, animate

PLAN_DT = 0.02
"""s: the optimiser's control period and step (the torque held over it), 50 Hz."""


def _playback(tau: np.ndarray, dt: float):
    """A controller for ``simulate`` that replays torques held over periods of ``dt``."""

    def controller(t, q, qd):
        return tau[min(int(round(t / dt)), len(tau) - 1)]

    return controller


def _cumulative(tau: np.ndarray, weights: np.ndarray, dt: float) -> np.ndarray:
    """The effort ``Σ dt Σ_j w_j τ_j²`` up to each period boundary, ``(steps + 1,)``."""
    return np.concatenate([[0.0], np.cumsum(dt * (weights * tau**2).sum(axis=1))])


def optimal_pick_up(out_dir: pathlib.Path, settings: Settings) -> Report:
    """The way down to the pick-up with the least effort, against scenario 4's line."""
    plt, out = _begin(out_dir)
    robot = Robot.preset(settings.model)
    robot.set_medium("fresh_water")
    stowed_q, _, floor = line_ends(robot)
    dt, travel = PLAN_DT, TRAVEL
    steps = int(round(travel / dt))
    line = robot.cartesian_line(stowed_q, floor, travel, dt=dt)
    goal = line.q[-1]
    line_tip = robot.fk(line.q)[:, :3, 3]
    integrator = settings.integrator  # 'auto' unless the command line asks for one
    # Scenario 4's motion: the line's inverse dynamics (the torques of exact tracking), held.
    tau_line = robot.rnea(line.q[:steps], line.qd[:steps], line.qdd[:steps])
    # The warm start: the torques computed torque applied tracking the line at this period (replayed
    # open loop they give the same states; the line's inverse dynamics alone drift away open loop).
    tracking = robot.simulate(stowed_q, np.zeros(robot.dof), travel, dt=dt, controller=ComputedTorque(CT_KP, CT_KD, line), integrator=integrator, joint_limits="ignore", saturate=False)
    began = time.perf_counter()
    # The quick run (the tests) stops the optimiser early; the report says how far it got.
    motion = robot.optimize_motion(stowed_q, goal, travel, dt=dt, integrator=integrator, initial_tau=tracking.tau[:steps], max_iterations=150 if settings.quick else 250)
    solve = time.perf_counter() - began
    weights = motion.weights
    replay = robot.simulate(stowed_q, np.zeros(robot.dof), travel, dt=dt, controller=_playback(motion.tau, dt), integrator=motion.integrator, joint_limits="ignore", saturate=False)
    agreement = np.abs(replay.q - motion.q).max()
    # Both motions tracked at 1 kHz by computed torque (the plan's states as a sampled path): the
    # effort a controller spends following each, integrated finer than the plan was (replayed open
    # loop at 1 kHz, the 50 Hz plan's torques drift away, as any open-loop torques do).
    fine_dt = 1e-3
    tracked = {}
    for name, reference in (("plan", SampledPath(motion.q, dt)), ("line", robot.cartesian_line(stowed_q, floor, travel, dt=fine_dt))):
        run = robot.simulate(stowed_q, np.zeros(robot.dof), travel, dt=fine_dt, controller=ComputedTorque(CT_KP, CT_KD, reference), integrator=integrator, joint_limits="ignore", saturate=False)
        tracked[name] = (fine_dt * (weights * run.tau[:-1] ** 2).sum(), np.abs(run.q[-1] - goal).max())
    effort_line, effort_opt = _cumulative(tau_line, weights, dt), _cumulative(motion.tau, weights, dt)
    limits = robot.effort_limit
    has_actuators = robot.torque_per_amp is not None
    units = "A²·s" if has_actuators else "N²·m²·s"
    cost = (
        f"the actuators' effort Σ dt Σⱼ τⱼ² / kⱼ² ({units}; kⱼ the joint torque per motor current, so it is the integral of the "
        "squared motor currents, the copper losses up to the winding resistance, which the documents do not give)"
        if has_actuators
        else f"the effort Σ dt Σⱼ τⱼ² ({units}; the model has no actuator data)"
    )
    q_line = line.q
    line_within = bool(np.all((q_line >= robot.lower) & (q_line <= robot.upper)) and np.all(np.abs(line.qd) <= robot.velocity_limit))
    saving_holds = tracked["plan"][0] < tracked["line"][0]
    lines = [
        f"`{settings.model}` in fresh water, from the stowed pose q = {np.round(stowed_q, 3).tolist()} rad to scenario 4's "
        f"pick-up pose q = {np.round(goal, 3).tolist()} rad, at rest to at rest in the same {travel:g} s. The cost is {cost}. "
        f"Planned by box-constrained iLQR (`Robot.optimize_motion`) on the simulator's own {settings.integrator_for(robot)} step at "
        f"{1 / dt:g} Hz, torque limits exact, joint position limits (0.02 rad inside them) and velocity limits as penalties, the goal by an augmented "
        "Lagrangian; warm-started from the torques computed torque applied tracking scenario 4's line.",
        "",
        "| | scenario 4's line (quintic timing), inverse dynamics | optimised |",
        "|---|---|---|",
        f"| effort ({units}) | {effort_line[-1]:.4f} | **{effort_opt[-1]:.4f}** ({effort_opt[-1] / effort_line[-1]:.1%} of the line's) |",
        f"| peak torque (N·m), joint | {np.abs(tau_line).max():.2f}, {int(np.abs(tau_line).max(axis=0).argmax()) + 1} | "
        f"{np.abs(motion.tau).max():.2f}, {int(np.abs(motion.tau).max(axis=0).argmax()) + 1} (limits {np.round(limits, 1).tolist()}) |",
        f"| final error at the goal (rad, rad/s) | 0 (by construction) | {motion.goal_error:.1e} |",
        f"| joint limits (positions, velocities) | {'within' if line_within else '**beyond**'} | largest excursion beyond the bounds {motion.limit_violation:.1e} (rad or rad/s) |",
        "",
        f"The optimiser: {motion.report()}; {solve:.1f} s of wall time. It finds a local optimum near its warm start "
        "(the problem is not convex).",
        f"Re-simulated with `simulate` from the optimised torques ({motion.integrator} at {1 / dt:g} Hz, no saturation): "
        f"the states agree with the optimiser's to {agreement:.1e} rad.",
        f"Tracked at 1 kHz by computed torque (kp = {CT_KP:g} /s², kd = {CT_KD:g} /s), integrated finer than the plan: the plan "
        f"costs {tracked['plan'][0]:.4f} {units} (ends {tracked['plan'][1]:.1e} rad from the goal), the line {tracked['line'][0]:.4f} "
        f"(ends {tracked['line'][1]:.1e} rad): "
        + ("the saving holds outside the optimiser's own 50 Hz step." if saving_holds else "**the saving does not hold** outside the optimiser's own 50 Hz step."),
    ]
    t = motion.t
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for j in range(robot.dof):
        axes[0].plot(t, motion.q[:, j], color=colours[j % len(colours)], label=f"joint {j + 1}")
        axes[0].plot(t, line.q[:, j], color=colours[j % len(colours)], ls=":", lw=1)
        axes[1].step(t[:-1], motion.tau[:, j], where="post", color=colours[j % len(colours)], label=f"joint {j + 1}")
        axes[1].step(t[:-1], tau_line[:, j], where="post", color=colours[j % len(colours)], ls=":", lw=1)
    axes[0].set_title("joint angles (rad): optimised solid, scenario 4's line dotted", fontsize=9)
    axes[1].set_title("joint torques (N·m): optimised solid, the line's dotted", fontsize=9)
    axes[2].plot(t, effort_opt, label="optimised")
    axes[2].plot(t, effort_line, ls=":", label="scenario 4's line")
    axes[2].set_title(f"cumulative effort Σ dt Σ τ²/k² ({units})", fontsize=9)
    for ax in axes:
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        _legend(ax, fontsize=7)
    fig.suptitle(f"Optimal pick-up: the least-effort way down in {travel:g} s (fresh water), against the straight line")
    figure = _save(fig, out / "optimal_pick_up.png")
    csv = out / "optimal_pick_up.csv"
    header = ["t [s]"] + [f"q{j + 1} [rad]" for j in range(robot.dof)] + [f"tau{j + 1} [N*m]" for j in range(robot.dof)] + [f"effort [{units}]"]
    # The torque row k is held over [t_k, t_k+1); the last row (the goal, no torque after it) repeats the last.
    table = np.column_stack([t, motion.q, np.vstack([motion.tau, motion.tau[-1:]]), effort_opt])
    np.savetxt(csv, table, delimiter=",", header=",".join(header), comments="", fmt="%.9g")
    gif = out / "optimal_pick_up.gif"
    animate(robot, motion.q, gif, "optimal pick-up (least effort)", 16 if settings.quick else 50, line=np.vstack([line_tip[0], line_tip[-1]]), t=motion.t, line_label="scenario 4's line")
    return Report("10_optimal_pick_up", "10. Optimal pick-up", lines, [figure, csv, gif])
