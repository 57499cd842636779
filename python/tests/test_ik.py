"""robot.ik: the thesis's Appendix G, round trips, masks, unreachable and bad targets."""

import numpy as np
import pytest

import bravo7
from conftest import Q_D, random_q

TARGET_D = np.array([[1, 0, 0, 0.2468], [0, 0, 1, 0], [0, -1, 0, 0.7061], [0, 0, 0, 1.0]])


def test_appendix_g_from_zero():
    robot = bravo7.Robot.thesis()
    result = robot.ik(TARGET_D, q0=np.zeros(6))
    assert result.converged and result.pos_err <= 1e-6 and result.rot_err <= 1e-6
    assert np.abs(robot.fk(result.q) - TARGET_D).max() < 1e-5
    assert np.abs(robot.fk(Q_D) - TARGET_D).max() < 1e-12
    assert "IkResult(converged=True" in repr(result)


def test_round_trips(robot):
    qs = random_q(robot, np.random.default_rng(51), 100)
    converged = 0
    for k, q in enumerate(qs):
        target = robot.fk(q)
        result = robot.ik(target, seed=k)
        assert np.all(result.q >= robot.lower) and np.all(result.q <= robot.upper)
        if result.converged:
            converged += 1
            assert np.abs(robot.fk(result.q)[:3, 3] - target[:3, 3]).max() <= 1.01e-6
    assert converged >= 98


def test_masks_unreachable_and_bad_targets():
    robot = bravo7.Robot.bravo7()
    far = np.eye(4)
    far[:3, 3] = [1.5, 0.2, 0.1]
    result = robot.ik(far, max_restarts=3)
    assert not result.converged and result.pos_err > 0.3
    target = robot.fk(random_q(robot, np.random.default_rng(52), 1)[0])
    target[:3, :3] = np.eye(3)
    position_only = robot.ik(target, mask=[True, True, True, False, False, False])
    assert position_only.converged
    bad = target.copy()
    bad[:3, :3] *= 2
    with pytest.raises(bravo7.Bravo7Error, match="target: expected a rigid transform"):
        robot.ik(bad)
    with pytest.raises(bravo7.NonFiniteError, match="target"):
        robot.ik(np.full((4, 4), np.nan))
    with pytest.raises(bravo7.ShapeError, match=r"target: expected shape \(4, 4\)"):
        robot.ik(np.eye(3))
    with pytest.raises(bravo7.ShapeError, match="mask: expected 6 values"):
        robot.ik(target, mask=[True])
