"""bravo7's trajectory optimiser against Crocoddyl (issue 23): the same rigid problem in air.

Scenario 10's motion (the stowed pose to scenario 4's smolt pick-up pose, at rest to at rest in the
same 6 s, 50 Hz, the torque held over each period, one RK4 step per period) with the least effort
``Σ dt Σⱼ τⱼ² / kⱼ²`` (kⱼ the joint torque per motor current), solved by

* bravo7's ``Robot.optimize_motion`` (box-constrained iLQR, single shooting, the goal as a hard
  constraint by an augmented Lagrangian, position/velocity limits as quadratic penalties), and
* Crocoddyl's ``SolverBoxFDDP`` (torque limits as boxes) and ``SolverFDDP`` (no torque limits) on a
  Pinocchio model built from bravo7's own ``to_urdf()``, ``IntegratedActionModelRK`` (RK4) with the
  same ``dt``, the same running cost (a weighted control regulariser and the same limit penalties as
  a weighted quadratic barrier), the goal as a terminal state cost with a large weight.

In AIR (no buoyancy, drag or added mass: Crocoddyl's free forward dynamics are Pinocchio's ABA) and
with joint friction switched off in bravo7 (the ``bravo7`` preset's coefficients are zero anyway).
Both start from the same warm start: the torques computed torque applied tracking scenario 4's line
in air at 50 Hz (clamped to the torque limits, as bravo7's first rollout clamps them), Crocoddyl
with the states of their rollout (a feasible start).

Before timing, the script checks that the two models are the same robot (FK of every frame to
1e-12, ABA to 1e-9 on random states) and fails loudly if not. Every run in one process; the
medians of ``--runs`` runs. Each solution's torques are scored by the same NumPy formula and replayed
in bravo7's simulator (RK4, same dt, no saturation): its goal error there is what the table shows.

    OMP_NUM_THREADS=1 taskset -c 1 python bench/optimize_crocoddyl.py [--runs 5] [--model bravo7]

Crocoddyl must have been built for the installed Pinocchio: crocoddyl 3.2.1 from PyPI with pin 4.1.0
(what pip resolves next to pin 4.1.0) computes wrong accelerations, which the checks catch; pin 3.9.0
with crocoddyl 3.2.0 (``pip install "pin==3.9.0" "crocoddyl==3.2.0" "cmeel-urdfdom<5" "cmeel-tinyxml2<11"``
in a venv of its own) computes bravo7's dynamics to 1e-13.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import time

import numpy as np

import bravo7
from bravo7 import ComputedTorque, Robot
from bravo7._smolt_tank import CT_KD, CT_KP, TRAVEL, line_ends
from bravo7.scenarios.optimal_pick_up import PLAN_DT, _playback

try:
    import crocoddyl
    import pinocchio as pin
except ImportError as missing:  # optional: the benchmark runner skips it
    print(f"optimize_crocoddyl: skipped ({missing.name} is not installed: pip install crocoddyl)")
    sys.exit(0)

LIMIT_MARGIN = 0.02
"""rad, optimize_motion's default: the position penalty starts this far inside the limits."""


def cpu_name() -> str:
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        return next(line.split(":", 1)[1].strip() for line in out.splitlines() if line.startswith("Model name"))
    except (OSError, subprocess.CalledProcessError, StopIteration):
        return "unknown (no lscpu)"


def pinocchio_model(robot: Robot):
    """Pinocchio's model of ``robot`` from its URDF export, its continuous joints made revolute with
    unbounded limits (the same dynamics; a revolute joint's configuration is its angle, so Crocoddyl's
    state is bravo7's ``[q, q̇]`` and no (cos, sin) pair needs unwrapping)."""

    def revolute(match: re.Match) -> str:
        element = match.group(0).replace('type="continuous"', 'type="revolute"')
        return element.replace("<limit ", '<limit lower="-1e10" upper="1e10" ', 1)

    urdf = re.sub(r'<joint [^>]*type="continuous".*?</joint>', revolute, robot.to_urdf(), flags=re.S)
    model = pin.buildModelFromXML(urdf)
    if model.nq != robot.dof or model.nv != robot.dof:
        raise SystemExit(f"FAIL: Pinocchio's model has nq = {model.nq}, nv = {model.nv}, expected {robot.dof}")
    return model


def check_same_robot(robot: Robot, model, rng) -> tuple[float, float]:
    """FK of every frame and ABA on random states, bravo7 against Pinocchio; exits on a mismatch."""
    data = model.createData()
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    q = rng.uniform(lo, hi, (50, robot.dof))
    v = rng.uniform(-2, 2, (50, robot.dof))
    tau = rng.uniform(-robot.effort_limit, robot.effort_limit, (50, robot.dof))
    frames = ["frame0"] + [f"frame{i}" for i in range(1, robot.dof + 1)] + ["tool"]
    ours_all = robot.fk_all(q)
    ours_acc = robot.aba(q, v, tau)
    fk_err = aba_err = 0.0
    for k in range(len(q)):
        pin.framesForwardKinematics(model, data, q[k])
        for i, name in enumerate(frames):
            theirs = data.oMf[model.getFrameId(name)].homogeneous
            fk_err = max(fk_err, np.abs(ours_all[k, i] - theirs).max())
        theirs = pin.aba(model, data, q[k], v[k], tau[k])
        aba_err = max(aba_err, np.abs(ours_acc[k] - theirs).max() / max(np.abs(theirs).max(), 1.0))
    if not fk_err < 1e-12:
        raise SystemExit(f"FAIL: FK differs by {fk_err:.2e} (> 1e-12): the Pinocchio model is not bravo7's robot")
    if not aba_err < 1e-9:
        raise SystemExit(f"FAIL: ABA differs by {aba_err:.2e} relative (> 1e-9): the dynamics are not the same")
    return fk_err, aba_err


def crocoddyl_problem(model, robot, start, goal, steps, dt, weights, limit_weight, goal_weight, bounded):
    """The shooting problem: RK4 steps of ``dt`` on Pinocchio's free forward dynamics, running cost
    dt·(Σ wⱼ τⱼ² + ρ_l · limit excess²), terminal cost ½ W |x_N − x_goal|²."""
    n = robot.dof
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    # Crocoddyl's activations are ½ Σ aᵢ rᵢ²: aᵢ = 2 wᵢ gives Σ wᵢ τᵢ² (the integrator multiplies by dt).
    effort = crocoddyl.CostModelResidual(
        state, crocoddyl.ActivationModelWeightedQuad(2.0 * weights), crocoddyl.ResidualModelControl(state, np.zeros(n))
    )
    lower = np.concatenate([robot.lower + LIMIT_MARGIN, -robot.velocity_limit])
    upper = np.concatenate([robot.upper - LIMIT_MARGIN, robot.velocity_limit])
    lower[~np.isfinite(lower)], upper[~np.isfinite(upper)] = -1e10, 1e10
    limits = crocoddyl.CostModelResidual(
        state,
        crocoddyl.ActivationModelWeightedQuadraticBarrier(crocoddyl.ActivationBounds(lower, upper), np.full(2 * n, 2.0 * limit_weight)),
        crocoddyl.ResidualModelState(state, np.zeros(2 * n), n),
    )
    running_costs = crocoddyl.CostModelSum(state, n)
    running_costs.addCost("effort", effort, 1.0)
    running_costs.addCost("limits", limits, 1.0)
    x_goal = np.concatenate([goal, np.zeros(n)])
    terminal_costs = crocoddyl.CostModelSum(state, n)
    terminal_costs.addCost("goal", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelState(state, x_goal, n)), goal_weight)
    running_dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, running_costs)
    terminal_dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, actuation, terminal_costs)
    for dam in (running_dam, terminal_dam):
        dam.u_lb, dam.u_ub = -robot.effort_limit, robot.effort_limit
    running = crocoddyl.IntegratedActionModelRK(running_dam, crocoddyl.RKType.four, dt)
    terminal = crocoddyl.IntegratedActionModelRK(terminal_dam, crocoddyl.RKType.four, 0.0)
    if bounded and not np.allclose(running.u_ub, robot.effort_limit):
        raise SystemExit("FAIL: Crocoddyl's action model does not carry the torque limits")
    problem = crocoddyl.ShootingProblem(np.concatenate([start, np.zeros(n)]), [running] * steps, terminal)
    return problem


def check_crocoddyl_dynamics(robot, problem, xs0, tau0, dt, weights, rng):
    """Crocoddyl's own dynamics and cost, not only Pinocchio's: its differential model's
    acceleration against bravo7's ABA on random states, its RK4 step against bravo7's simulator on the
    warm start's periods, its running cost (built without the limit penalty) against Σ dt Σ w τ².
    (A Crocoddyl wheel run against a Pinocchio it was not built for computes wrong accelerations:
    crocoddyl 3.2.1 with pin 4.1.0 did, by O(10) rad/s², at 2026-12-25.)"""
    running = problem.runningModels[0]
    data = running.createData()
    dam, dam_data = running.differential, running.differential.createData()
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    worst_acc = 0.0
    for _ in range(20):
        q, v = rng.uniform(lo, hi), rng.uniform(-2, 2, robot.dof)
        tau = rng.uniform(-robot.effort_limit, robot.effort_limit)
        dam.calc(dam_data, np.concatenate([q, v]), tau)
        ours = robot.aba(q, v, tau)
        worst_acc = max(worst_acc, np.abs(dam_data.xout - ours).max() / max(np.abs(ours).max(), 1.0))
    worst_step = worst_cost = 0.0
    for k in range(len(tau0)):
        running.calc(data, xs0[k], tau0[k])
        worst_step = max(worst_step, np.abs(data.xnext - xs0[k + 1]).max())
        effort = dt * float((weights * tau0[k] ** 2).sum())
        worst_cost = max(worst_cost, abs(data.cost - effort) / effort)
    if not worst_acc < 1e-9:
        raise SystemExit(f"FAIL: Crocoddyl's forward dynamics differ from bravo7's ABA by {worst_acc:.2e} relative (> 1e-9): a Crocoddyl built for another Pinocchio?")
    if not worst_cost < 1e-12:
        raise SystemExit(f"FAIL: Crocoddyl's running cost differs from Σ dt Σ w τ² by {worst_cost:.2e} relative")
    if not worst_step < 1e-9:
        raise SystemExit(f"FAIL: Crocoddyl's RK4 step differs from bravo7's simulator by {worst_step:.2e} (> 1e-9)")
    return worst_acc, worst_step, worst_cost


def timed(f) -> float:
    began = time.perf_counter()
    f()
    return time.perf_counter() - began


def score(robot, start, goal, tau, dt, weights, limit_weight, travel):
    """One solution's torques, judged the same way for both: effort Σ dt Σ w τ², replayed by bravo7's
    simulator (RK4, same dt, no saturation), goal error max(|q_N − goal|∞, |q̇_N|∞), the joint-limit
    penalty as bravo7 counts it, the largest excursion beyond the limits and beyond the torque limits."""
    replay = robot.simulate(start, np.zeros(robot.dof), travel, dt=dt, controller=_playback(tau, dt), integrator="rk4", joint_limits="ignore", saturate=False)
    q, v = replay.q, replay.qd
    steps = len(tau)
    lower = np.concatenate([robot.lower + LIMIT_MARGIN, -robot.velocity_limit])
    upper = np.concatenate([robot.upper - LIMIT_MARGIN, robot.velocity_limit])
    x = np.hstack([q, v])[:steps]
    excess = np.where(x > upper, x - upper, np.where(x < lower, x - lower, 0.0))
    return dict(
        effort=float(dt * (weights * tau**2).sum()),
        goal_error=float(max(np.abs(q[-1] - goal).max(), np.abs(v[-1]).max())),
        limit_penalty=float(dt * limit_weight * (excess**2).sum()),
        limit_excursion=float(np.abs(np.hstack([q, v]) - np.clip(np.hstack([q, v]), lower, upper)).max()),
        torque_violation=float(np.maximum(np.abs(tau) - robot.effort_limit, 0.0).max()),
        replay=replay,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs of each solver (medians)")
    parser.add_argument("--model", default="bravo7", choices=[m for m in bravo7.PRESETS if m.startswith("bravo7")], help="a Bravo 7 model (the smolt-tank task's)")
    parser.add_argument("--max-iterations", type=int, default=250, help="both solvers' iteration cap (scenario 10's: 250)")
    parser.add_argument("--goal-weight", type=float, default=1e5, help="Crocoddyl's terminal weight, in units of the holding effort")
    args = parser.parse_args()
    print(f"CPU: {cpu_name()} ({len(__import__('os').sched_getaffinity(0))} usable core(s) for this process)")
    print(f"bravo7 {bravo7.__version__ if hasattr(bravo7, '__version__') else ''}, Pinocchio {pin.__version__}, Crocoddyl {crocoddyl.__version__}, NumPy {np.__version__}")

    robot = Robot.preset(args.model)
    robot.set_medium("air")
    robot.set_friction_enabled(False)
    model = pinocchio_model(robot)
    fk_err, aba_err = check_same_robot(robot, model, np.random.default_rng(23))
    print(f"same robot: FK of {robot.dof + 2} frames to {fk_err:.1e} (50 states), ABA to {aba_err:.1e} relative (50 states, air, no friction)")

    start, _, floor = line_ends(robot)
    dt, travel = PLAN_DT, TRAVEL
    steps = int(round(travel / dt))
    line = robot.cartesian_line(start, floor, travel, dt=dt)
    goal = line.q[-1]
    tracking = robot.simulate(start, np.zeros(robot.dof), travel, dt=dt, controller=ComputedTorque(CT_KP, CT_KD, line), integrator="rk4", joint_limits="ignore", saturate=False)
    tau0 = np.clip(tracking.tau[:steps], -robot.effort_limit, robot.effort_limit)
    warm = robot.simulate(start, np.zeros(robot.dof), travel, dt=dt, controller=_playback(tau0, dt), integrator="rk4", joint_limits="ignore", saturate=False)
    xs0 = [np.concatenate([q, v]) for q, v in zip(warm.q, warm.qd)]
    if len(xs0) != steps + 1:
        raise SystemExit(f"FAIL: the warm start has {len(xs0)} states, expected {steps + 1}")

    # bravo7's scaling of its penalties (crates/bravo7-core/src/optimize.rs): the effort of holding
    # the start for the whole motion; limit penalty ρ_l = 100 · hold / duration per rad² and second.
    weights = 1.0 / robot.torque_per_amp**2 if robot.torque_per_amp is not None else np.ones(robot.dof)
    hold_effort = max(travel * float((weights * robot.gravity_torque(start) ** 2).sum()), 1e-6)
    limit_weight = 1e2 * hold_effort / travel
    goal_weight = args.goal_weight * hold_effort
    print(
        f"problem: {args.model} in air, {travel:g} s at dt = {dt:g} s ({steps} periods, RK4), start {np.round(start, 3).tolist()}, "
        f"goal {np.round(goal, 3).tolist()} at rest; weights 1/k² = {np.round(weights, 5).tolist()}; holding effort {hold_effort:.4g} A²·s; "
        f"limit penalty {limit_weight:.4g} per rad²·s; Crocoddyl's terminal weight W = {args.goal_weight:g} × holding effort = {goal_weight:.4g}"
    )
    probe = crocoddyl_problem(model, robot, start, goal, steps, dt, weights, 0.0, goal_weight, True)
    acc_err, step_err, cost_err = check_crocoddyl_dynamics(robot, probe, xs0, tau0, dt, weights, np.random.default_rng(24))
    print(
        f"same dynamics in Crocoddyl: its forward dynamics against bravo7's ABA to {acc_err:.1e} relative (20 states), its RK4 step "
        f"against bravo7's simulator to {step_err:.1e} over the warm start's {steps} periods, its running cost against Σ dt Σ w τ² to {cost_err:.1e}"
    )
    warm_score = score(robot, start, goal, tau0, dt, weights, limit_weight, travel)
    print(f"warm start: effort {warm_score['effort']:.4f} A²·s, goal error {warm_score['goal_error']:.1e}")

    def run_bravo7(iterations):
        began = time.perf_counter()
        motion = robot.optimize_motion(start, goal, travel, dt=dt, integrator="rk4", initial_tau=tau0, max_iterations=iterations, limit_margin=LIMIT_MARGIN)
        elapsed = time.perf_counter() - began
        return elapsed, len(motion.iterations), motion.converged, np.asarray(motion.tau), motion

    def crocoddyl_runner(bounded):
        def run(iterations):
            problem = crocoddyl_problem(model, robot, start, goal, steps, dt, weights, limit_weight, goal_weight, bounded)
            solver = crocoddyl.SolverBoxFDDP(problem) if bounded else crocoddyl.SolverFDDP(problem)
            began = time.perf_counter()  # the solve alone: building the problem is not counted
            converged = solver.solve(xs0, list(tau0), iterations, False)
            elapsed = time.perf_counter() - began
            return elapsed, solver.iter, converged, np.array(solver.us), solver

        return run

    ours, box, free = "bravo7 optimize_motion (box iLQR + AL)", "Crocoddyl SolverBoxFDDP (torque boxes)", "Crocoddyl SolverFDDP (no torque boxes)"
    runners = {ours: run_bravo7, box: crocoddyl_runner(True), free: crocoddyl_runner(False)}
    for runner in runners.values():
        runner(3)  # a short warm-up run (first allocations, caches), not counted
    # Alternate the solvers run by run, so a neighbour's load falls on all of them alike.
    times = {name: [] for name in runners}
    solvers = {}
    for _ in range(args.runs):
        for name, runner in runners.items():
            elapsed, iterations, converged, tau, obj = runner(args.max_iterations)
            times[name].append(elapsed)
            solvers[name] = (iterations, converged, tau, obj)

    # What one linearisation of the horizon costs each: Crocoddyl's solver.calcDiff() (calc and calcDiff
    # of every node: RK4 stages, their derivatives, the costs'; in C++, no conversion of the
    # trajectory) and bravo7's step_derivatives of every period (one call from Python).
    probe = crocoddyl.SolverBoxFDDP(crocoddyl_problem(model, robot, start, goal, steps, dt, weights, limit_weight, goal_weight, True))
    probe.solve(xs0, list(tau0), 1, False)
    croc_diff = statistics.median(timed(probe.calcDiff) for _ in range(21))
    qs, vs = warm.q[:steps], warm.qd[:steps]
    ours_diff = statistics.median(timed(lambda: robot.step_derivatives(qs, vs, tau0, dt, integrator="rk4", threads=1)) for _ in range(21))
    ours_roll = statistics.median(
        timed(lambda: robot.simulate(start, np.zeros(robot.dof), travel, dt=dt, controller=_playback(tau0, dt), integrator="rk4", joint_limits="ignore", saturate=False))
        for _ in range(21)
    )

    print()
    print(f"| solver | iterations (cap {args.max_iterations}) | converged | wall time, median of {args.runs} (min–max) | per iteration | effort Σ dt Σ τ²/k² (A²·s) | goal error in bravo7's replay (rad, rad/s) | limit excursion (rad, rad/s) | torque-limit violation (N·m) |")
    print("|---|---|---|---|---|---|---|---|---|")
    medians, scores = {}, {}
    for name, (iterations, converged, tau, obj) in solvers.items():
        s = score(robot, start, goal, tau, dt, weights, limit_weight, travel)
        scores[name] = s
        medians[name] = statistics.median(times[name])
        print(
            f"| {name} | {iterations} | {'yes' if converged else 'no'} | {medians[name]:.2f} s ({min(times[name]):.2f}–{max(times[name]):.2f}) | "
            f"{1e3 * medians[name] / max(iterations, 1):.1f} ms | {s['effort']:.4f} | {s['goal_error']:.1e} | {s['limit_excursion']:.1e} | {s['torque_violation']:.1e} |"
        )
    print(
        f"| warm start (computed torque's, clamped) | – | – | – | – | {warm_score['effort']:.4f} | {warm_score['goal_error']:.1e} | "
        f"{warm_score['limit_excursion']:.1e} | {warm_score['torque_violation']:.1e} |"
    )
    print()
    for name in (box, free):
        print(
            f"ratio bravo7 / {name}: wall time {medians[ours] / medians[name]:.2f}, per iteration "
            f"{(medians[ours] / max(solvers[ours][0], 1)) / (medians[name] / max(solvers[name][0], 1)):.2f}, effort {scores[ours]['effort'] / scores[name]['effort']:.3f}"
        )
    print(
        f"one linearisation of the {steps} periods (medians of 21): Crocoddyl's solver.calcDiff() {1e3 * croc_diff:.1f} ms; "
        f"bravo7's step_derivatives {1e3 * ours_diff:.1f} ms (from Python, one thread); one rollout by bravo7's simulate with a Python controller {1e3 * ours_roll:.1f} ms"
    )
    motion = solvers[ours][3]
    # The same cost for both: bravo7's own weights and effort are the formula's.
    if not np.allclose(motion.weights, weights, rtol=1e-14, atol=0.0):
        raise SystemExit(f"FAIL: optimize_motion's weights {motion.weights} are not 1/k² = {weights}")
    if not abs(motion.effort - scores[ours]["effort"]) <= 1e-12 * motion.effort:
        raise SystemExit(f"FAIL: optimize_motion's effort {motion.effort} is not Σ dt Σ w τ² = {scores[ours]['effort']} of its torques")
    history = motion.iterations
    for name in (box,):
        target = scores[name]["effort"]
        k = next((i for i, it in enumerate(history) if it["effort"] <= target), None)
        if k is not None:
            print(
                f"bravo7 first has an effort at or below {name}'s final {target:.4f} after iteration {k + 1} "
                f"(goal error then {history[k]['goal_error']:.1e}): about {medians[ours] * (k + 1) / len(history):.2f} s prorated by iterations "
                f"(an estimate), {medians[name] / (medians[ours] * (k + 1) / len(history)):.1f}x less than {name}'s {medians[name]:.2f} s"
            )
        else:
            print(f"bravo7 never has an effort at or below {name}'s final {target:.4f} within its {len(history)} iterations")
    print(f"bravo7: {motion.report()}")
    print(f"bravo7's states against its replay in simulate: {np.abs(np.array(motion.q) - scores[ours]['replay'].q).max():.1e} rad")
    for name in (box, free):
        solver = solvers[name][3]
        xs = np.array(solver.xs)
        e = xs[-1] - np.concatenate([goal, np.zeros(robot.dof)])
        print(
            f"{name}: its own final state {np.abs(e).max():.1e} from the goal; its states against bravo7's replay of its torques "
            f"{np.abs(xs[:, : robot.dof] - scores[name]['replay'].q).max():.1e} rad; its cost {solver.cost:.6g} (½W|e|² = {0.5 * goal_weight * e @ e:.2e}); "
            f"stopping criterion {solver.stop:.1e} (th_stop {solver.th_stop:g}); largest gap {max(np.abs(f).max() for f in solver.fs):.1e}"
        )
    for name, s in scores.items():
        print(f"{name}: bravo7's joint-limit penalty of its states {s['limit_penalty']:.2e} A²·s (effort + penalty {s['effort'] + s['limit_penalty']:.4f})")


if __name__ == "__main__":
    main()
