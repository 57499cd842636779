"""bravo7 against Pinocchio fed the same model, on 1000 seeded random configurations per preset.

Two independent constructions:
- each preset's own DH table (``robot.dh_table``) built into a ``pinocchio.Model`` here, joint by joint;
- for the thesis model, the Pinocchio model of ``thesis_model.py``, built from the thesis's Appendix D listing.
"""

import numpy as np
import pytest

import bravo7
from conftest import random_q

pin = pytest.importorskip("pinocchio")


def dh_matrix(d, theta, a, alpha):
    """Standard DH row Rz(theta) Tz(d) Tx(a) Rx(alpha), written out."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1.0]])


def pinocchio_from_dh(table):
    """A pinocchio.Model of a standard-DH table of revolute and fixed rows, with a frame 'tool'."""
    assert table["convention"] == "standard"
    model = pin.Model()
    parent, pending = 0, np.eye(4)
    for k, kind in enumerate(table["joint_types"]):
        row = dh_matrix(table["d"][k], table["theta"][k], table["a"][k], table["alpha"][k])
        if kind == "F":
            pending = pending @ row
            continue
        assert kind == "R"
        # theta = q + offset: Rz(q) first, then the row's constant part.
        parent = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(pending), f"j{parent + 1}")
        pending = row
    model.addFrame(pin.Frame("tool", parent, pin.SE3(pending), pin.FrameType.OP_FRAME))
    return model


def compare(robot, model, frame_name, q_to_pin=lambda q: q, count=1000, seed=11):
    data = model.createData()
    fid = model.getFrameId(frame_name)
    worst_pose = worst_jac = 0.0
    for q in random_q(robot, np.random.default_rng(seed), count):
        qp = q_to_pin(q)
        pin.framesForwardKinematics(model, data, qp)
        pose = data.oMf[fid].homogeneous
        pin.computeJointJacobians(model, data, qp)
        j_world = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        j_tool = pin.getFrameJacobian(model, data, fid, pin.LOCAL)
        worst_pose = max(worst_pose, np.abs(robot.fk(q) - pose).max())
        worst_jac = max(worst_jac, np.abs(robot.jacobian(q) - j_world).max(), np.abs(robot.jacobian(q, frame="tool") - j_tool).max())
    return worst_pose, worst_jac


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_fk_and_jacobians_match_pinocchio_built_from_the_same_dh_table(name):
    robot = bravo7.Robot.preset(name)
    worst_pose, worst_jac = compare(robot, pinocchio_from_dh(robot.dh_table), "tool")
    assert worst_pose < 1e-12 and worst_jac < 1e-12, (worst_pose, worst_jac)


def test_thesis_matches_a_pinocchio_model_of_appendix_d():
    import thesis_model

    worst_pose, worst_jac = compare(bravo7.Robot.thesis(), thesis_model.build(pin), "tip", seed=12)
    assert worst_pose < 1e-12 and worst_jac < 1e-12, (worst_pose, worst_jac)


def test_a_wrong_model_is_detected():
    """The comparison can fail: a 1 mm change in one DH length shows up."""
    robot = bravo7.Robot.thesis()
    table = dict(robot.dh_table)
    table["a"] = table["a"].copy()
    table["a"][1] += 1e-3
    worst_pose, _ = compare(robot, pinocchio_from_dh(table), "tool", count=20)
    assert worst_pose > 1e-4
