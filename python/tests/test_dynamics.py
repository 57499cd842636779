"""Dynamics from Python: against Pinocchio on 1000 seeded random states per preset (through the URDF
export, and for the thesis through a Pinocchio model of Appendix D built in thesis_model.py), the thesis's eq. 7.14, batches,
environment settings and errors."""

import pickle

import numpy as np
import pytest

import bravo7
from conftest import Q_D, random_q

pin = pytest.importorskip("pinocchio")


def states(robot, count, seed):
    rng = np.random.default_rng(seed)
    q = random_q(robot, rng, count)
    return q, rng.uniform(-2, 2, (count, robot.dof)), rng.uniform(-5, 5, (count, robot.dof))


def relative(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1.0)


def pin_configuration(model, q):
    """Pinocchio's configuration vector: continuous joints are stored as (cos q, sin q)."""
    out = []
    for joint, qi in zip(model.joints[1:], q):
        out.extend([np.cos(qi), np.sin(qi)] if joint.nq == 2 else [qi])
    return np.array(out)


def compare_with_pinocchio(robot, model, count=1000, seed=21):
    data = model.createData()
    q, v, a = states(robot, count, seed)
    tau_b, m_b, g_b = robot.rnea(q, v, a), robot.mass_matrix(q), robot.gravity_torque(q)
    qdd_b = robot.aba(q, v, tau_b)
    worst = dict(tau=0.0, M=0.0, g=0.0, qdd=0.0)
    for k in range(count):
        qp = pin_configuration(model, q[k])
        tau = pin.rnea(model, data, qp, v[k], a[k]).copy()
        m = pin.crba(model, data, qp).copy()
        m = np.triu(m) + np.triu(m, 1).T
        g = pin.computeGeneralizedGravity(model, data, qp).copy()
        qdd = pin.aba(model, data, qp, v[k], tau_b[k]).copy()
        worst["tau"] = max(worst["tau"], relative(tau_b[k], tau))
        worst["M"] = max(worst["M"], relative(m_b[k], m))
        worst["g"] = max(worst["g"], relative(g_b[k], g))
        worst["qdd"] = max(worst["qdd"], relative(qdd_b[k], qdd))
    return worst


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_air_dynamics_match_pinocchio_loading_the_urdf_export(name):
    robot = bravo7.Robot.preset(name)
    robot.set_friction_enabled(False)  # Pinocchio's rnea/aba have no joint friction
    model = pin.buildModelFromXML(robot.to_urdf())
    assert model.nv == robot.dof
    worst = compare_with_pinocchio(robot, model)
    assert all(w < 1e-10 for w in worst.values()), worst


def test_thesis_dynamics_match_a_pinocchio_model_of_appendix_d():
    import thesis_model

    worst = compare_with_pinocchio(bravo7.Robot.thesis(), thesis_model.build(pin), seed=22)
    assert all(w < 1e-10 for w in worst.values()), worst


def test_the_comparison_detects_a_wrong_inertia():
    robot = bravo7.Robot.thesis()
    xml = robot.to_urdf().replace('<mass value="1.98"/>', '<mass value="2.0"/>', 1)
    assert xml != robot.to_urdf()
    worst = compare_with_pinocchio(robot, pin.buildModelFromXML(xml), count=20)
    assert worst["tau"] > 1e-4


def test_thesis_eq_7_14():
    tau_d = np.array([0, -6132.9, -6026.4, -45.8, 1271.9, 0])
    assert np.abs(-1000 * bravo7.Robot.thesis().gravity_torque(Q_D) - tau_d).max() < 0.05


def test_batches_equal_loops_and_identities_hold_in_water(robot):
    robot.set_medium("fresh_water", current=[0.2, 0.0, -0.1])
    robot.set_payload(0.5, com=[0, 0, 0.02], volume=3e-4)
    q, v, a = states(robot, 50, 23)
    tau = robot.rnea(q, v, a)
    assert tau.shape == (50, robot.dof)
    assert np.abs(robot.aba(q, v, tau) - a).max() < 1e-8
    assert np.array_equal(robot.forward_dynamics(q, v, tau), robot.aba(q, v, tau))
    kinetic, potential = robot.energy(q, v)
    m = robot.mass_matrix(q)
    for k in range(0, 50, 7):
        assert np.array_equal(tau[k], robot.rnea(q[k], v[k], a[k]))
        assert np.array_equal(m[k], robot.mass_matrix(q[k]))
        assert np.array_equal(robot.coriolis_matrix(q, v)[k], robot.coriolis_matrix(q[k], v[k]))
        assert np.array_equal(robot.nonlinear_effects(q, v)[k], robot.nonlinear_effects(q[k], v[k]))
        assert np.array_equal(robot.gravity_torque(q)[k], robot.gravity_torque(q[k]))
        assert np.array_equal(robot.tool_acceleration_bias(q, v)[k], robot.tool_acceleration_bias(q[k], v[k]))
        t, p = robot.energy(q[k], v[k])
        assert isinstance(t, float) and t == kinetic[k] and p == potential[k]
        assert np.allclose(m[k], m[k].T) and np.all(np.linalg.eigvalsh(m[k]) > 0)


def test_medium_payload_and_friction_settings():
    robot = bravo7.Robot.bravo7()
    dry = robot.gravity_torque(Q_D)
    robot.set_medium("fresh_water")
    assert robot.medium["density"] == 1000.0
    wet = robot.gravity_torque(Q_D)
    assert np.abs(wet).max() < np.abs(dry).max()  # buoyancy carries part of the weight
    robot.set_medium(density=1025.0, gravity=[0, 0, -9.81])
    assert robot.medium["density"] == 1025.0
    robot.set_medium("air")
    assert np.array_equal(robot.gravity_torque(Q_D), dry)
    robot.set_payload(2.0, com=[0, 0, 0.05])
    assert robot.payload["mass"] == 2.0
    assert not np.array_equal(robot.gravity_torque(Q_D), dry)
    robot.clear_payload()
    assert robot.payload is None and np.array_equal(robot.gravity_torque(Q_D), dry)
    mk2 = bravo7.Robot.bravo7_mk2()
    assert mk2.friction["enabled"] and mk2.friction["coulomb"][0] == pytest.approx(9.48)
    assert mk2.friction["viscous"][0] == pytest.approx(20.592)
    with_friction = mk2.rnea(np.zeros(6), np.ones(6), np.zeros(6))
    mk2.set_friction_enabled(False)
    without = mk2.rnea(np.zeros(6), np.ones(6), np.zeros(6))
    assert np.allclose(with_friction - without, 9.48 * np.tanh(100.0) + 20.592)
    mk2.set_armature(np.full(6, 0.1))
    assert np.allclose(np.diag(mk2.mass_matrix(np.zeros(6))) - np.diag(bravo7.Robot.bravo7_mk2().mass_matrix(np.zeros(6))), 0.1)
    copy = robot.copy()
    copy.set_medium("sea_water")
    assert robot.medium["density"] == 0.0


def test_pickles_keep_the_environment():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("sea_water", current=[0.1, 0, 0])
    robot.set_payload(0.5, com=[0, 0, 0.03])
    clone = pickle.loads(pickle.dumps(robot))
    assert clone == robot and clone.medium["density"] == 1025.0
    q, v, a = states(robot, 10, 24)
    assert np.array_equal(clone.rnea(q, v, a), robot.rnea(q, v, a))


def test_dynamics_errors():
    robot = bravo7.Robot.bravo7()
    q = np.zeros(6)
    with pytest.raises(bravo7.ShapeError, match=r"qd: expected shape \(6,\) or \(N, 6\), got \(5,\)"):
        robot.rnea(q, np.zeros(5), q)
    with pytest.raises(bravo7.ShapeError, match="qdd: expected the same shape as q"):
        robot.rnea(np.zeros((3, 6)), np.zeros((3, 6)), np.zeros((4, 6)))
    with pytest.raises(bravo7.NonFiniteError, match=r"tau: element \[1, 2\] is NaN"):
        tau = np.zeros((2, 6))
        tau[1, 2] = np.nan
        robot.aba(np.zeros((2, 6)), np.zeros((2, 6)), tau)
    with pytest.raises(bravo7.ShapeError, match=r"f_ext: expected shape \(7, 6\)"):
        robot.rnea(q, q, q, f_ext=np.zeros((6, 6)))
    with pytest.raises(bravo7.ModelError, match="density"):
        robot.set_medium(density=-5.0)
    with pytest.raises(bravo7.ArgumentError, match='medium: expected "air"'):
        robot.set_medium("oil")
    with pytest.raises(bravo7.ModelError, match="payload"):
        robot.set_payload(-1.0)
    with pytest.raises(bravo7.ShapeError, match=r"inertia: expected shape \(3, 3\)"):
        robot.set_payload(1.0, inertia=np.eye(2))
    assert robot.medium["density"] == 0.0 and robot.payload is None  # failed settings change nothing


def test_external_tool_wrench_enters_through_the_jacobian_transpose():
    robot = bravo7.Robot.bravo7()
    q, v, a = states(robot, 5, 25)
    for k in range(5):
        w = np.array([1.0, -2.0, 3.0, 0.1, 0.2, -0.3])
        f_ext = np.zeros((7, 6))
        f_ext[6] = w
        expected = robot.rnea(q[k], v[k], a[k]) - robot.jacobian(q[k]).T @ w
        assert np.abs(robot.rnea(q[k], v[k], a[k], f_ext=f_ext) - expected).max() < 1e-10


def test_hydrodynamic_coefficients_can_be_overridden_per_body():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    upper_arm = robot.bodies[2]["hydrodynamics"]
    assert upper_arm["drag_normal"] == 1.2 and upper_arm["added_mass"] == 1.0
    assert upper_arm["length"] == pytest.approx(0.2936) and upper_arm["radius"] == pytest.approx(0.0459, abs=1e-4)
    q, v, a = states(robot, 5, 26)
    before = robot.rnea(q, v, a)
    robot.set_hydrodynamics(2, drag_normal=2.4)
    assert robot.bodies[2]["hydrodynamics"]["drag_normal"] == 2.4
    assert not np.array_equal(robot.rnea(q, v, a), before)
    robot.set_hydrodynamics(2, drag_normal=1.2)
    assert np.allclose(robot.rnea(q, v, a), before, rtol=0, atol=1e-12)
    robot.set_hydrodynamics(2, remove=True)
    assert robot.bodies[2]["hydrodynamics"] is None
    with pytest.raises(bravo7.ArgumentError, match="give center, axis, length and radius"):
        robot.set_hydrodynamics(2, drag_normal=1.0)
    with pytest.raises(bravo7.ModelError, match="hydrodynamic parameters must be finite and >= 0"):
        robot.set_hydrodynamics(3, drag_normal=-1.0)
    with pytest.raises(bravo7.ArgumentError, match="index: expected a body index"):
        robot.set_hydrodynamics(99, drag_normal=1.0)


def test_the_medium_is_in_the_robots_repr():
    """A Robot is in air until set_medium; its repr says which medium it is in (issue 26)."""
    robot = bravo7.Robot.bravo7()
    assert "medium='air'" in repr(robot)
    robot.set_medium("fresh_water")
    assert "medium='fresh_water'" in repr(robot)
    robot.set_medium("sea_water", current=[0.1, 0.0, 0.0])
    assert "medium='sea_water', current=[0.1, 0.0, 0.0] m/s" in repr(robot)
    robot.set_medium(density=1010.0)
    assert "medium=1010 kg/m³" in repr(robot)
