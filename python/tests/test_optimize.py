"""Robot.optimize_motion from Python: a short underwater motion reaches its goal within the torque
limits, replays in simulate, and spends less effort than its warm start; the report; bad input."""

import numpy as np
import pytest

import bravo7


def test_a_short_underwater_motion_is_optimised_and_replays():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    start = robot.home
    goal = start + np.array([0.4, -0.3, 0.3, 0.2, -0.4, 0.5])
    duration, dt = 1.2, 0.02
    path = bravo7.Quintic(start, goal, duration)
    tracking = robot.simulate(start, np.zeros(6), duration, dt=dt, controller=bravo7.ComputedTorque(100.0, 20.0, path), joint_limits="ignore", saturate=False)
    steps = int(round(duration / dt))
    warm = tracking.tau[:steps]
    motion = robot.optimize_motion(start, goal, duration, dt=dt, initial_tau=warm)
    assert motion.converged and motion.goal_error < 1e-6, motion.report()
    assert motion.q.shape == (steps + 1, 6) and motion.tau.shape == (steps, 6) and motion.t[-1] == pytest.approx(duration)
    assert np.all(np.abs(motion.tau) <= robot.effort_limit)
    effort = lambda tau: dt * (motion.weights * tau**2).sum()  # noqa: E731
    assert motion.effort == pytest.approx(effort(motion.tau), rel=1e-12)
    assert motion.effort < effort(warm)
    assert np.allclose(motion.weights, 1 / robot.torque_per_amp**2)
    replay = robot.simulate(start, np.zeros(6), duration, dt=dt, controller=lambda t, q, qd: motion.tau[min(int(round(t / dt)), steps - 1)], integrator=motion.integrator, joint_limits="ignore", saturate=False)
    assert np.abs(replay.q - motion.q).max() < 1e-9
    rows = motion.iterations
    assert rows and set(rows[0]) == {"outer", "effort", "goal_error", "limit_violation", "step", "regularization"}
    assert "converged" in motion.report() and "iterations" in repr(motion)


def test_bad_input_names_the_argument():
    robot = bravo7.Robot.bravo7()
    home = robot.home
    with pytest.raises(bravo7.NonFiniteError, match="start"):
        robot.optimize_motion(np.full(6, np.nan), home, 1.0)
    with pytest.raises(bravo7.ShapeError, match="goal"):
        robot.optimize_motion(home, home[:5], 1.0)
    with pytest.raises(bravo7.Bravo7Error, match="dt"):
        robot.optimize_motion(home, home, 1.0, dt=-0.01)
    with pytest.raises(bravo7.Bravo7Error, match="duration"):
        robot.optimize_motion(home, home, 0.001, dt=0.01)
    with pytest.raises(bravo7.ShapeError, match="initial_tau"):
        robot.optimize_motion(home, home, 1.0, dt=0.1, initial_tau=np.zeros((9, 6)))
    with pytest.raises(bravo7.Bravo7Error, match="goal"):
        robot.optimize_motion(home, robot.upper + 1.0, 1.0)
    with pytest.raises(bravo7.Bravo7Error, match="weights"):
        robot.optimize_motion(home, home, 1.0, weights=-np.ones(6))
    with pytest.raises(bravo7.Bravo7Error, match="integrator"):
        robot.optimize_motion(home, home, 1.0, integrator="dormand_prince")
    with pytest.raises(bravo7.Bravo7Error, match="limit_margin"):
        robot.optimize_motion(home, home, 1.0, limit_margin=5.0)
    with pytest.raises(bravo7.ArgumentError, match="dt"):
        robot.optimize_motion(home, home, 1.0, dt=float("nan"), initial_tau=np.zeros((5, 6)))
    # Too many periods is refused before anything is allocated.
    with pytest.raises(bravo7.Bravo7Error, match="periods"):
        robot.optimize_motion(home, home, 1e9, dt=1e-3)
