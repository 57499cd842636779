"""The derivatives of the dynamics from Python: against Pinocchio's computeRNEADerivatives /
computeABADerivatives / computeMinverse / computeGeneralizedGravityDerivatives on the same rigid
models in air (every preset through its URDF export, the thesis through Pinocchio's model of
Appendix D); in water against differences of bravo7's own dynamics, where Pinocchio's rigid
derivatives miss the fluid's part; the step's linearisation against simulate; batches, out=,
threads and errors."""

import numpy as np
import pytest

import bravo7
from conftest import random_q



@pytest.fixture(scope="module")
def pin():
    """Pinocchio, for the tests that compare with it (the others run without it)."""
    return pytest.importorskip("pinocchio")


def relative(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1.0)


def pin_configuration(model, q):
    """Pinocchio's configuration vector: continuous joints are stored as (cos q, sin q)."""
    out = []
    for joint, qi in zip(model.joints[1:], q):
        out.extend([np.cos(qi), np.sin(qi)] if joint.nq == 2 else [qi])
    return np.array(out)


def symmetric(upper):
    """Pinocchio fills the upper triangle of M and M⁻¹."""
    return np.triu(upper) + np.triu(upper, 1).T


def states(robot, count, seed):
    rng = np.random.default_rng(seed)
    q = random_q(robot, rng, count)
    return q, rng.uniform(-2, 2, (count, robot.dof)), rng.uniform(-5, 5, (count, robot.dof))


def compare_derivatives_with_pinocchio(pin, robot, model, count=300, seed=41):
    """The worst relative difference of each derivative against Pinocchio's, over `count` states."""
    data = model.createData()
    q, v, a = states(robot, count, seed)
    dq, dv, m = robot.rnea_derivatives(q, v, a)
    tau = robot.rnea(q, v, a)
    aq, av, minv = robot.aba_derivatives(q, v, tau)
    dg = robot.gravity_derivatives(q)
    worst = dict.fromkeys(["dtau_dq", "dtau_dv", "M", "dqdd_dq", "dqdd_dv", "Minv", "dg_dq"], 0.0)
    for k in range(count):
        qp = pin_configuration(model, q[k])
        p_dq, p_dv, p_m = (x.copy() for x in pin.computeRNEADerivatives(model, data, qp, v[k], a[k]))
        p_aq, p_av, p_minv = (x.copy() for x in pin.computeABADerivatives(model, data, qp, v[k], tau[k]))
        p_dg = pin.computeGeneralizedGravityDerivatives(model, data, qp).copy()
        pairs = dict(
            dtau_dq=(dq[k], p_dq),
            dtau_dv=(dv[k], p_dv),
            M=(m[k], symmetric(p_m)),
            dqdd_dq=(aq[k], p_aq),
            dqdd_dv=(av[k], p_av),
            Minv=(minv[k], symmetric(p_minv)),
            dg_dq=(dg[k], p_dg),
        )
        for name, (ours, theirs) in pairs.items():
            worst[name] = max(worst[name], relative(ours, theirs))
    return worst


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_derivatives_match_pinocchio_loading_the_urdf_export(pin, name):
    robot = bravo7.Robot.preset(name)
    robot.set_friction_enabled(False)  # Pinocchio's dynamics have no joint friction
    model = pin.buildModelFromXML(robot.to_urdf())
    assert model.nv == robot.dof
    worst = compare_derivatives_with_pinocchio(pin, robot, model)
    assert all(w < 1e-9 for w in worst.values()), worst


def test_thesis_derivatives_match_pinocchios_model_of_appendix_d(pin):
    import thesis_model

    worst = compare_derivatives_with_pinocchio(pin, bravo7.Robot.thesis(), thesis_model.build(pin), count=1000, seed=42)
    assert all(w < 1e-9 for w in worst.values()), worst


def test_the_comparison_detects_a_wrong_inertia(pin):
    robot = bravo7.Robot.thesis()
    xml = robot.to_urdf().replace('<mass value="1.98"/>', '<mass value="2.0"/>', 1)
    assert xml != robot.to_urdf()
    worst = compare_derivatives_with_pinocchio(pin, robot, pin.buildModelFromXML(xml), count=20)
    assert worst["dtau_dq"] > 1e-4 and worst["dqdd_dv"] > 1e-4, worst


def central(f, x, h=1e-4):
    """Five-point central differences of f (a vector function) by every coordinate of x."""
    columns = []
    for k in range(x.size):
        e = np.zeros_like(x)
        e[k] = h
        columns.append((8 * (f(x + e) - f(x - e)) - (f(x + 2 * e) - f(x - 2 * e))) / (12 * h))
    return np.stack(columns, axis=-1)


def test_in_water_the_fluid_is_differentiated_where_a_rigid_derivative_misses_it(pin):
    """Sea water with a current and a buoyant payload: bravo7's derivatives against five-point
    differences of its own RNEA (to 1e-6), and Pinocchio's rigid-body derivatives of the same arm
    (its derivatives hold any external force constant, so a fluid's pose- and velocity-dependent
    forces cannot enter them) miss the difference by far more."""
    robot = bravo7.Robot.preset("bravo7_mk2")
    robot.set_friction_enabled(False)
    model = pin.buildModelFromXML(robot.to_urdf())
    data = model.createData()
    robot.set_medium("sea_water", current=[0.4, -0.2, 0.0])
    robot.set_payload(1.0, [0.0, 0.0, 0.05], volume=5e-4)
    q, v, a = states(robot, 50, 43)
    misses = []
    for k in range(len(q)):
        dq, dv, _ = robot.rnea_derivatives(q[k], v[k], a[k])
        fd_q = central(lambda x: robot.rnea(x, v[k], a[k]), q[k])
        fd_v = central(lambda x: robot.rnea(q[k], x, a[k]), v[k])
        assert relative(dq, fd_q) < 1e-6 and relative(dv, fd_v) < 1e-6
        p_dq, p_dv, _ = pin.computeRNEADerivatives(model, data, pin_configuration(model, q[k]), v[k], a[k])
        misses.append(max(relative(p_dq, fd_q), relative(p_dv, fd_v)))
    assert min(misses) > 1e-2, min(misses)


def test_step_derivatives_are_the_simulators_step_and_its_derivative():
    """x_next is simulate's first sample (torque held, no saturation, no end stops), for each
    integrator; A and B against five-point differences of that step. (RK4 is unstable for the
    mk2's stiff friction at this dt — one step is still a smooth map, differentiated here.)"""
    robot = bravo7.Robot.preset("bravo7_mk2")
    robot.set_medium("fresh_water")
    n, dt = robot.dof, 2e-3
    rng = np.random.default_rng(44)
    q = random_q(robot, rng, 1)[0]
    v, tau = rng.uniform(-1, 1, n), rng.uniform(-5, 5, n)

    def stepped(x, t, integrator):
        run = robot.simulate(x[:n], x[n:], dt, dt=dt, controller=bravo7.ConstantTorque(t), integrator=integrator, joint_limits="ignore", saturate=False, max_speed=1e12)
        return np.concatenate([run.q[-1], run.qd[-1]])

    x0 = np.concatenate([q, v])
    for integrator in ["rk4", "semi_implicit_euler", "implicit_euler"]:
        x_next, a, b = robot.step_derivatives(q, v, tau, dt, integrator=integrator)
        assert np.array_equal(x_next, stepped(x0, tau, integrator)), integrator
        assert relative(a, central(lambda x: stepped(x, tau, integrator), x0, 1e-3)) < 1e-5, integrator
        assert relative(b, central(lambda t: stepped(x0, t, integrator), tau, 1e-3)) < 1e-5, integrator
    # Negative check: RK4's A is not implicit Euler's.
    _, a_rk4, _ = robot.step_derivatives(q, v, tau, dt, integrator="rk4")
    _, a_ie, _ = robot.step_derivatives(q, v, tau, dt, integrator="implicit_euler")
    assert relative(a_rk4, a_ie) > 1e-5
    # "auto" is simulate's choice: implicit Euler for the mk2's friction.
    assert np.array_equal(robot.step_derivatives(q, v, tau, dt)[1], a_ie)


def test_batches_threads_and_out():
    robot = bravo7.Robot.preset("bravo7")
    robot.set_medium("fresh_water")
    q, v, a = states(robot, 64, 45)
    n = robot.dof
    batch = robot.rnea_derivatives(q, v, a, threads=1)
    for k in (0, 17, 63):
        single = robot.rnea_derivatives(q[k], v[k], a[k])
        for s, b in zip(single, batch):
            assert np.array_equal(s, b[k])
    threaded = robot.rnea_derivatives(q, v, a, threads=2)
    assert all(np.array_equal(x, y) for x, y in zip(batch, threaded))
    out = np.empty((64, 3, n, n))
    viewed = robot.rnea_derivatives(q, v, a, out=out)
    assert all(np.shares_memory(x, out) for x in viewed)
    assert np.array_equal(out[:, 2], robot.mass_matrix(q))
    tau = robot.rnea(q, v, a)
    aq, av, minv = robot.aba_derivatives(q, v, tau)
    assert np.allclose(minv, robot.minverse(q), rtol=0, atol=1e-12 * np.abs(minv).max())
    assert np.allclose(np.einsum("kij,kjl->kil", robot.mass_matrix(q), minv), np.eye(n), atol=1e-9)
    out_step = np.empty((64, 2 * n, 1 + 3 * n))
    x_next, sa, sb = robot.step_derivatives(q, v, tau, 1e-3, integrator="rk4", out=out_step)
    assert x_next.shape == (64, 2 * n) and sa.shape == (64, 2 * n, 2 * n) and sb.shape == (64, 2 * n, n)
    single = robot.step_derivatives(q[5], v[5], tau[5], 1e-3, integrator="rk4")
    assert all(np.array_equal(s, b[5]) for s, b in zip(single, (x_next, sa, sb)))


def test_errors_name_the_argument():
    robot = bravo7.Robot.thesis()
    z = np.zeros(6)
    with pytest.raises(bravo7.ShapeError, match="qdd"):
        robot.rnea_derivatives(z, z, np.zeros(5))
    with pytest.raises(bravo7.NonFiniteError, match="qd"):
        robot.aba_derivatives(z, np.full(6, np.nan), z)
    with pytest.raises(bravo7.Bravo7Error, match="dt"):
        robot.step_derivatives(z, z, z, 0.0)
    with pytest.raises(bravo7.Bravo7Error, match="integrator"):
        robot.step_derivatives(z, z, z, 1e-3, integrator="dormand_prince")
    with pytest.raises(bravo7.ArgumentError, match="integrator"):
        robot.step_derivatives(z, z, z, 1e-3, integrator="euler")
    with pytest.raises(bravo7.ShapeError, match="out"):
        robot.rnea_derivatives(z, z, z, out=np.empty((6, 6)))


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_tool_velocity_derivative_matches_pinocchios_frame_velocity_derivatives(pin, name):
    """∂v/∂q is the plain partial derivative of v = J(q) qd (five-point differences of bravo7's own
    Jacobian times qd); Pinocchio's getFrameVelocityDerivatives of the URDF export's tool frame in
    LOCAL_WORLD_ALIGNED takes the linear rows along the frame's motion, which is ∂v/∂q − ω × J_lin
    (ω the tool's angular velocity, J_lin the Jacobian's linear rows): both, on 200 states; ∂v/∂qd
    against the Jacobian."""
    robot = bravo7.Robot.preset(name)
    model = pin.buildModelFromXML(robot.to_urdf())
    data = model.createData()
    tool = model.getFrameId("tool")
    q, v, a = states(robot, 200, 46)
    ours = robot.tool_velocity_derivative(q, v)
    jac = robot.jacobian(q)
    worst = dict(fd=0.0, pinocchio=0.0, jacobian=0.0)
    for k in range(len(q)):
        fd = central(lambda x: robot.jacobian(x) @ v[k], q[k])
        worst["fd"] = max(worst["fd"], relative(ours[k], fd))
        qp = pin_configuration(model, q[k])
        pin.computeForwardKinematicsDerivatives(model, data, qp, v[k], a[k])
        dv_dq, dv_dv = pin.getFrameVelocityDerivatives(model, data, tool, pin.LOCAL_WORLD_ALIGNED)
        omega = jac[k][3:] @ v[k]
        along = ours[k].copy()
        along[:3] -= np.cross(omega, jac[k][:3].T).T
        worst["pinocchio"] = max(worst["pinocchio"], relative(along, dv_dq))
        worst["jacobian"] = max(worst["jacobian"], relative(jac[k], dv_dv))
    assert worst["fd"] < 1e-8 and worst["pinocchio"] < 1e-9 and worst["jacobian"] < 1e-12, worst
    # Negative check: without the frame's motion term Pinocchio's derivative is not ours.
    assert relative(ours[-1], dv_dq) > 1e-3 or np.abs(omega).max() < 1e-6
