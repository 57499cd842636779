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


# External wrenches. bravo7's f_ext (as rnea's): dof + 1 rows [force; torque] in WORLD axes at the
# origins of link frames 1..dof and the tool, differentiated as held constant in world axes while
# their points move with the arm. Pinocchio's fext: one wrench per joint in the joint's LOCAL frame at
# its origin, held constant in that frame — it turns with its body. The two derivatives differ.


def random_wrenches(rng, robot, count):
    """Forces in ±20 N, torques in ±3 N·m, on every link frame and the tool."""
    w = np.empty((count, robot.dof + 1, 6))
    w[..., :3] = rng.uniform(-20, 20, (count, robot.dof + 1, 3))
    w[..., 3:] = rng.uniform(-3, 3, (count, robot.dof + 1, 3))
    return w


def as_pinocchio_fext(pin, model, data, robot, q, f_ext):
    """bravo7's world wrenches at ``q`` as Pinocchio's fext: each moved to its joint's origin and
    expressed in that joint's frame (the tool's on the last joint); joint frames from Pinocchio's
    forward kinematics, the points from bravo7's ``fk_all`` (link frames 1..dof, tool)."""
    pin.forwardKinematics(model, data, pin_configuration(model, q))
    points = robot.fk_all(q)[1:, :3, 3]
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for k, (p, w) in enumerate(zip(points, f_ext)):
        j = min(k, robot.dof - 1) + 1
        placement = data.oMi[j]
        r_t = placement.rotation.T
        moment = w[3:] + np.cross(p - placement.translation, w[:3])
        fext[j] = fext[j] + pin.Force(r_t @ w[:3], r_t @ moment)
    return fext


def local_frame_term(pin, model, data, robot, q, f_ext):
    """Pinocchio's ∂τ/∂q minus bravo7's for the same wrenches: a wrench held in its body's frame turns
    with the joints l up to its body (∂w/∂q_l = ω_l × w, ω_l joint l's world axis, zero for a
    prismatic one), which adds −J_pᵀ (ω_l × w) to column l, J_p the world-axes Jacobian of the
    wrench's point (Pinocchio's joint Jacobian in LOCAL_WORLD_ALIGNED, moved to the point). A
    world-fixed wrench does not turn: bravo7's derivative has no such term."""
    qp = pin_configuration(model, q)
    pin.computeJointJacobians(model, data, qp)
    points = robot.fk_all(q)[1:, :3, 3]
    n = robot.dof
    term = np.zeros((n, n))
    for k, (p, w) in enumerate(zip(points, f_ext)):
        j = min(k, n - 1) + 1
        jac = pin.getJointJacobian(model, data, j, pin.LOCAL_WORLD_ALIGNED)
        at_point = jac.copy()
        at_point[:3] += np.cross(jac[3:].T, p - data.oMi[j].translation).T  # v_p = v_o + ω × (p − o)
        for l in range(j):
            omega = jac[3:, l]
            turned = np.concatenate([np.cross(omega, w[:3]), np.cross(omega, w[3:])])
            term[:, l] -= at_point.T @ turned
    return term


def turning_with_the_bodies(robot, q0, f_ext):
    """The wrenches ``f_ext`` (world axes at ``q0``) held in their link frames' (the tool's) axes
    instead: a function of q giving bravo7's f_ext at q — Pinocchio's convention, for differences."""
    frames = robot.fk_all(q0)[1:, :3, :3]
    local = [(r.T @ w[:3], r.T @ w[3:]) for r, w in zip(frames, f_ext)]

    def at(q):
        return np.array([np.concatenate([r @ f, r @ m]) for r, (f, m) in zip(robot.fk_all(q)[1:, :3, :3], local)])

    return at


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_wrench_derivatives_against_pinocchios_fext_and_why_they_differ(pin, name):
    """Rigid models in air (the URDF export), 100 states with wrenches on every link and the tool,
    given to Pinocchio in its convention (local frames): the torques, ∂τ/∂q̇ and M agree to 1e-9;
    ∂τ/∂q agrees to 1e-9 once the local-frame term (the wrench turning with its body,
    ``local_frame_term``) is added to bravo7's — without it they differ on every state. ABA's
    derivatives likewise (∂q̈/∂q differs by −M⁻¹ times the term). On 10 of the states, each
    against five-point differences of its own convention: bravo7's of rnea with the world-fixed
    wrenches, Pinocchio's of rnea with wrenches that turn with the bodies."""
    robot = bravo7.Robot.preset(name)
    robot.set_friction_enabled(False)
    model = pin.buildModelFromXML(robot.to_urdf())
    data = model.createData()
    q, v, a = states(robot, 100, 47)
    f_ext = random_wrenches(np.random.default_rng(47), robot, len(q))
    dq, dv, m = robot.rnea_derivatives(q, v, a, f_ext)
    tau = robot.rnea(q, v, a, f_ext)
    aq, av, minv = robot.aba_derivatives(q, v, tau, f_ext)
    worst = dict.fromkeys(["tau", "dtau_dv", "M", "dtau_dq + term", "dqdd_dq - Minv term", "dqdd_dv", "Minv", "qdd"], 0.0)
    unlike = []
    for k in range(len(q)):
        qp = pin_configuration(model, q[k])
        fext = as_pinocchio_fext(pin, model, data, robot, q[k], f_ext[k])
        p_tau = pin.rnea(model, data, qp, v[k], a[k], fext).copy()
        p_dq, p_dv, p_m = (x.copy() for x in pin.computeRNEADerivatives(model, data, qp, v[k], a[k], fext))
        p_aq, p_av, p_minv = (x.copy() for x in pin.computeABADerivatives(model, data, qp, v[k], tau[k], fext))
        term = local_frame_term(pin, model, data, robot, q[k], f_ext[k])
        pairs = {
            "tau": (tau[k], p_tau),
            "dtau_dv": (dv[k], p_dv),
            "M": (m[k], symmetric(p_m)),
            "dtau_dq + term": (dq[k] + term, p_dq),
            "dqdd_dq - Minv term": (aq[k] - minv[k] @ term, p_aq),
            "dqdd_dv": (av[k], p_av),
            "Minv": (minv[k], symmetric(p_minv)),
            "qdd": (robot.aba(q[k], v[k], tau[k], f_ext[k]), a[k]),
        }
        for key, (ours, theirs) in pairs.items():
            worst[key] = max(worst[key], relative(ours, theirs))
        unlike.append(relative(dq[k], p_dq))
        if k < 10:
            fd = central(lambda x: robot.rnea(x, v[k], a[k], f_ext[k]), q[k])
            assert relative(dq[k], fd) < 1e-6, relative(dq[k], fd)
            turning = turning_with_the_bodies(robot, q[k], f_ext[k])
            fd_turning = central(lambda x: robot.rnea(x, v[k], a[k], turning(x)), q[k])
            assert relative(p_dq, fd_turning) < 1e-6, relative(p_dq, fd_turning)
            # Each convention's differences are not the other's derivative.
            assert relative(dq[k], fd_turning) > 1e-3 and relative(p_dq, fd) > 1e-3
    assert all(w < 1e-9 for w in worst.values()), worst
    # The term is what separates them: without it, ∂τ/∂q differs on every state.
    assert min(unlike) > 1e-3, min(unlike)


def test_wrench_derivatives_in_water_match_differences():
    """Fresh water with a buoyant payload and sea water with a current (bravo7_mk2, friction on):
    ∂τ/∂q and ∂τ/∂q̇ with wrenches against five-point differences of rnea with the same wrenches,
    ∂q̈/∂q and ∂q̈/∂q̇ against those of aba (to 1e-6 and 1e-5); negative check: the derivatives
    without f_ext miss them."""
    robot = bravo7.Robot.preset("bravo7_mk2")
    rng = np.random.default_rng(48)
    for medium, current in [("fresh_water", [0.0, 0.0, 0.0]), ("sea_water", [0.3, -0.2, 0.05])]:
        robot.set_medium(medium, current=current)
        robot.set_payload(1.0, [0.0, 0.0, 0.05], volume=5e-4)
        q, v, a = states(robot, 20, 48)
        v = np.sign(v) * (0.3 + np.abs(v))  # outside the smooth Coulomb knee
        f_ext = random_wrenches(rng, robot, len(q))
        for k in range(len(q)):
            dq, dv, _ = robot.rnea_derivatives(q[k], v[k], a[k], f_ext[k])
            fd_q = central(lambda x: robot.rnea(x, v[k], a[k], f_ext[k]), q[k])
            fd_v = central(lambda x: robot.rnea(q[k], x, a[k], f_ext[k]), v[k])
            assert relative(dq, fd_q) < 1e-6 and relative(dv, fd_v) < 1e-6, medium
            assert relative(robot.rnea_derivatives(q[k], v[k], a[k])[0], fd_q) > 1e-3
            tau = 5 * a[k]
            aq, av, _ = robot.aba_derivatives(q[k], v[k], tau, f_ext[k])
            fd_aq = central(lambda x: robot.aba(x, v[k], tau, f_ext[k]), q[k], 1e-3)
            fd_av = central(lambda x: robot.aba(q[k], x, tau, f_ext[k]), v[k], 1e-3)
            assert relative(aq, fd_aq) < 1e-5 and relative(av, fd_av) < 1e-5, medium


def test_wrench_derivatives_batches_out_and_errors():
    """(N, dof + 1, 6) wrenches with (N, dof) states equal the single calls; out= is filled; f_ext of
    zeros is the call without it; a wrong f_ext shape or a NaN names f_ext, as rnea does."""
    robot = bravo7.Robot.preset("bravo7")
    robot.set_medium("fresh_water")
    n = robot.dof
    q, v, a = states(robot, 16, 49)
    f_ext = random_wrenches(np.random.default_rng(49), robot, 16)
    batch = robot.rnea_derivatives(q, v, a, f_ext, threads=2)
    tau = robot.rnea(q, v, a, f_ext)
    aba_batch = robot.aba_derivatives(q, v, tau, f_ext, threads=1)
    for k in (0, 7, 15):
        for single, many in zip(robot.rnea_derivatives(q[k], v[k], a[k], f_ext[k]), batch):
            assert single.shape == (n, n) and np.array_equal(single, many[k])
        for single, many in zip(robot.aba_derivatives(q[k], v[k], tau[k], f_ext=f_ext[k]), aba_batch):
            assert np.array_equal(single, many[k])
    out = np.empty((16, 3, n, n))
    viewed = robot.rnea_derivatives(q, v, a, f_ext, out=out)
    assert all(np.shares_memory(x, out) for x in viewed) and np.array_equal(out[:, 0], batch[0])
    zero = robot.rnea_derivatives(q[3], v[3], a[3], np.zeros((n + 1, 6)))
    plain = robot.rnea_derivatives(q[3], v[3], a[3])
    assert all(np.allclose(x, y, rtol=1e-12, atol=1e-12 * np.abs(y).max()) for x, y in zip(zero, plain))
    with pytest.raises(bravo7.ShapeError, match="f_ext"):
        robot.rnea_derivatives(q[0], v[0], a[0], np.zeros((n, 6)))
    with pytest.raises(bravo7.ShapeError, match="f_ext"):
        robot.aba_derivatives(q, v, tau, np.zeros((15, n + 1, 6)))
    bad = np.zeros((n + 1, 6))
    bad[2, 4] = np.nan
    with pytest.raises(bravo7.NonFiniteError, match="f_ext"):
        robot.aba_derivatives(q[0], v[0], tau[0], bad)
    with pytest.raises(bravo7.NonFiniteError, match="f_ext"):
        robot.rnea(q[0], v[0], a[0], bad)
