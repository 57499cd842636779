"""robot.simulate and the controllers: against RK4 loops written here on Pinocchio's ABA (the same
model through the URDF export), callables against built-ins, the thesis's simulation 1, paths on
their lines, and the errors."""

import numpy as np
import pytest

import bravo7
from conftest import Q_D, random_q

pin = pytest.importorskip("pinocchio")

PD_GAINS = ([200.0, 200.0, 100.0, 20.0, 20.0, 2.0], [30.0, 30.0, 15.0, 2.0, 2.0, 0.1])


def thesis_to_bravo7(robot, q):
    """The thesis's q in the 2020 model's variables: the same DH rows without the offsets."""
    return np.asarray(q, float) - robot.dh_table["theta"][: robot.dof]


def pin_q(model, q):
    out = []
    for joint, qi in zip(model.joints[1:], q):
        out.extend([np.cos(qi), np.sin(qi)] if joint.nq == 2 else [qi])
    return np.array(out)


def rk4_on_pinocchio(model, q0, v0, steps, dt, torque):
    """Fixed-step RK4 with the torque held over each step, on pin.aba: an independent loop."""
    data = model.createData()

    def accel(q, v, tau):
        return pin.aba(model, data, pin_q(model, q), v, tau).copy()

    q, v = np.array(q0, float), np.array(v0, float)
    qs, vs = [q.copy()], [v.copy()]
    for k in range(steps):
        tau = torque(k * dt, q, v)
        k1q, k1v = v, accel(q, v, tau)
        k2q, k2v = v + 0.5 * dt * k1v, accel(q + 0.5 * dt * k1q, v + 0.5 * dt * k1v, tau)
        k3q, k3v = v + 0.5 * dt * k2v, accel(q + 0.5 * dt * k2q, v + 0.5 * dt * k2v, tau)
        k4q, k4v = v + dt * k3v, accel(q + dt * k3q, v + dt * k3v, tau)
        q = q + dt / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        qs.append(q.copy())
        vs.append(v.copy())
    return np.array(qs), np.array(vs)


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_free_motion_matches_rk4_on_pinocchio(name):
    robot = bravo7.Robot.preset(name)
    robot.set_friction_enabled(False)
    model = pin.buildModelFromXML(robot.to_urdf())
    rng = np.random.default_rng(61)
    for q0 in random_q(robot, rng, 3):
        v0 = rng.uniform(-1, 1, robot.dof)
        res = robot.simulate(q0, v0, 0.3, joint_limits="ignore", saturate=False)
        qs, vs = rk4_on_pinocchio(model, q0, v0, 300, 1e-3, lambda t, q, v: np.zeros(robot.dof))
        assert res.q.shape == (301, robot.dof) and res.t.shape == (301,)
        assert np.abs(res.q - qs).max() < 1e-9 and np.abs(res.qd - vs).max() < 1e-8


def test_pd_gravity_matches_the_same_law_on_pinocchio():
    robot = bravo7.Robot.bravo7()
    model = pin.buildModelFromXML(robot.to_urdf())
    data = model.createData()
    q_d = thesis_to_bravo7(robot, Q_D)
    q0 = q_d + np.array([0.3, -0.4, 0.3, 0.5, -0.4, 0.6])
    kp, kd = map(np.array, PD_GAINS)

    def pd(t, q, v):
        g = pin.computeGeneralizedGravity(model, data, pin_q(model, q)).copy()
        return g + kp * (q_d - q) - kd * v

    res = robot.simulate(q0, np.zeros(6), 0.5, controller=bravo7.PDGravity(kp, kd, q_d), saturate=False)
    qs, _ = rk4_on_pinocchio(model, q0, np.zeros(6), 500, 1e-3, pd)
    assert np.abs(res.q - qs).max() < 1e-9


def test_a_python_callable_equals_the_built_in_law():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    q_d = thesis_to_bravo7(robot, Q_D)
    kp, kd = map(np.array, PD_GAINS)
    q0 = q_d + np.array([0.3, -0.4, 0.3, 0.5, -0.4, 0.6])
    built_in = robot.simulate(q0, np.zeros(6), 1.0, controller=bravo7.PDGravity(kp, kd, q_d))
    called = robot.simulate(q0, np.zeros(6), 1.0, controller=lambda t, q, v: robot.gravity_torque(q) + kp * (q_d - q) - kd * v)
    assert np.abs(built_in.q - called.q).max() < 1e-12
    t, q, qd, tau = built_in  # unpacks
    assert t[-1] == pytest.approx(1.0) and q.shape == qd.shape == tau.shape == (1001, 6)
    # PD + gravity (and buoyancy) compensation settles on q_d.
    settled = robot.simulate(q0, np.zeros(6), 8.0, controller=bravo7.PDGravity(kp, kd, q_d))
    assert np.abs(settled.q[-1] - q_d).max() < 1e-3


def test_simulation_1_with_the_thesis_conventions_holds_q_d():
    robot = bravo7.Robot.thesis()
    robot.set_medium("air", gravity=[0, 0, 9.81])  # Appendix D's potential sign = gravity reversed
    tau_d = robot.gravity_torque(Q_D)
    assert np.abs(tau_d - np.array([0, -6132.9, -6026.4, -45.8, 1271.9, 0]) * 1e-3).max() < 6e-5  # eq. 7.14
    res = robot.simulate(Q_D, np.zeros(6), 10.0, controller=bravo7.ConstantTorque(tau_d), joint_limits="ignore")
    assert np.abs(res.q - Q_D).max() < 1e-6


def test_energy_is_recorded_and_conserved_by_rk4_and_lost_to_drag():
    robot = bravo7.Robot.bravo7()
    q0 = thesis_to_bravo7(robot, [0.3, 1.2, 0.5, 0.4, 1.0, 0.2])
    v0 = np.array([0.5, -0.3, 0.4, 0.8, -0.6, 1.0])
    free = robot.simulate(q0, v0, 2.0, joint_limits="ignore", saturate=False, energy=True)
    assert free.energy.shape == (2001,)
    assert np.abs(free.energy - free.energy[0]).max() < 1e-5 * max(1.0, abs(free.energy[0]))
    # In water with drag and no current, energy only ever decreases (to integration accuracy).
    robot.set_medium("fresh_water")
    wet = robot.simulate(q0, v0, 2.0, joint_limits="ignore", saturate=False, energy=True)
    rises = np.diff(wet.energy)
    assert wet.energy[-1] < wet.energy[0] and rises.max() < 1e-9, rises.max()
    assert free.evaluations == 4 * 2000


def test_computed_torque_follows_a_cartesian_line():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    q_start = np.array([-2.8, 1.9, 1.4, 0.3, 1.4, 0.2])
    start = robot.fk(q_start)
    goal = start.copy()
    goal[:3, 3] += [0.0, 0.0, -0.15]  # straight down, as a pick-up
    path = robot.cartesian_line(q_start, goal, 4.0)
    assert len(path) == 4001 and path.q.shape == (4001, 6)
    poses = robot.fk(path.q)
    u = path.t / 4.0
    s = u**3 * (10 - 15 * u + 6 * u**2)
    on_line = start[:3, 3] + s[:, None] * (goal[:3, 3] - start[:3, 3])
    assert np.abs(np.linalg.norm(poses[:, :3, 3] - on_line, axis=1)).max() <= 1e-6
    assert np.abs(poses[:, :3, :3] - start[:3, :3]).max() < 1e-5  # orientation held
    res = robot.simulate(q_start, np.zeros(6), 4.5, controller=bravo7.ComputedTorque(400.0, 40.0, path))
    reached = robot.fk(res.q)
    expected = np.array([path.sample(t)[0] for t in res.t])
    assert np.abs(res.q - expected).max() < 1e-3
    assert np.linalg.norm(reached[-1, :3, 3] - goal[:3, 3]) < 1e-5


def test_quintic_time_scaling_respects_the_velocity_limits():
    robot = bravo7.Robot.bravo7()
    start = thesis_to_bravo7(robot, Q_D)
    goal = start - np.array([0.3, 0.6, 0.2, 0.1, 0.4, 0.0])
    path = bravo7.Quintic.time_scaled(robot, start, goal, speed_fraction=0.5)
    ts = np.linspace(0, path.duration, 2001)
    qd = np.array([path.sample(t)[1] for t in ts])
    q = np.array([path.sample(t)[0] for t in ts])
    assert np.abs(qd).max() <= 0.5 * robot.velocity_limit.max() * (1 + 1e-9)
    assert np.abs(qd).max() == pytest.approx(0.5 * robot.velocity_limit[1], rel=1e-5)
    assert np.abs(np.gradient(q, ts, axis=0) - qd).max() < 1e-4
    assert np.allclose(q[0], start) and np.allclose(q[-1], goal)


def test_errors_name_what_went_wrong():
    robot = bravo7.Robot.bravo7()
    q = thesis_to_bravo7(robot, Q_D)
    with pytest.raises(bravo7.DivergenceError, match=r"diverged at t = 0\.\d+ s: joint 6"):
        robot.simulate(q, np.zeros(6), 1.0, controller=bravo7.ConstantTorque([0, 0, 0, 0, 0, 50.0]), saturate=False, max_speed=100)
    with pytest.raises(ZeroDivisionError):
        robot.simulate(q, np.zeros(6), 1.0, controller=lambda t, q, v: 1 / 0)
    with pytest.raises(bravo7.DivergenceError, match="at t = 0.5 s: the controller's torque for joint 1 is NaN"):
        robot.simulate(q, np.zeros(6), 1.0, controller=lambda t, q, v: np.full(6, np.nan if t >= 0.5 else 0.0))
    with pytest.raises(bravo7.Bravo7Error, match="t_end: t_end / dt = 1e[+]?13 samples"):
        robot.simulate(q, np.zeros(6), 1e7, dt=1e-6)
    with pytest.raises(bravo7.ShapeError, match="controller's return value: expected shape \\(6,\\)"):
        robot.simulate(q, np.zeros(6), 1.0, controller=lambda t, q, v: np.zeros(3))
    with pytest.raises(bravo7.ShapeError, match="kp: expected 6 values, got 2"):
        robot.simulate(q, np.zeros(6), 1.0, controller=bravo7.PDGravity([1, 2], 1.0, q))
    with pytest.raises(bravo7.ArgumentError, match="integrator: expected"):
        robot.simulate(q, np.zeros(6), 1.0, integrator="euler2")
    with pytest.raises(bravo7.Bravo7Error, match="controller: expected a built-in controller"):
        robot.simulate(q, np.zeros(6), 1.0, controller=3)
    with pytest.raises(bravo7.Bravo7Error, match=r"q0: element \[1\] = 3.6\d* is outside joint 2") as refused:
        robot.simulate(q + 0.5, np.zeros(6), 1.0)
    # The message names the argument that lifts the limits, and that argument does.
    assert 'joint_limits="ignore"' in str(refused.value)
    assert robot.simulate(q + 0.5, np.zeros(6), 0.01, joint_limits="ignore").q.shape[0] > 1
    with pytest.raises(bravo7.Bravo7Error, match="dt: expected a finite step > 0 s, got -0.001"):
        robot.simulate(q, np.zeros(6), 1.0, dt=-1e-3)
    with pytest.raises(bravo7.NonFiniteError, match="qd0"):
        robot.simulate(q, [np.nan] * 6, 1.0)
    far = robot.fk(q)
    far[:3, 3] = [1.5, 0.0, 0.2]
    with pytest.raises(bravo7.TrajectoryError, match="along the line"):
        robot.cartesian_line(np.array([-2.8, 1.9, 1.4, 0.3, 1.4, 0.2]), far, 10.0)
    with pytest.raises(bravo7.Bravo7Error, match="reference: expected a Quintic"):
        bravo7.PDGravity(1.0, 1.0, "up")


def test_computed_torque_and_impedance_equal_their_laws_written_as_callables():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    start = thesis_to_bravo7(robot, Q_D)
    path = bravo7.Quintic.time_scaled(robot, start, start - 0.3, speed_fraction=0.6)
    kp, kd = 100.0, 20.0
    k, d = np.array([300.0, 300.0, 200.0, 50.0, 50.0, 5.0]), np.array([40.0, 40.0, 20.0, 2.0, 2.0, 0.2])

    def computed(t, q, v):
        q_r, v_r, a_r = path.sample(t)
        return robot.rnea(q, v, a_r + kp * (q_r - q) + kd * (v_r - v))

    def impedance(t, q, v):
        q_r, v_r, a_r = path.sample(t)
        return robot.rnea(q, v, a_r) + k * (q_r - q) + d * (v_r - v)

    horizon = path.duration + 0.3
    for built_in, law in ((bravo7.ComputedTorque(kp, kd, path), computed), (bravo7.JointImpedance(k, d, path), impedance)):
        a = robot.simulate(start, np.zeros(6), horizon, controller=built_in)
        b = robot.simulate(start, np.zeros(6), horizon, controller=law)
        assert np.abs(a.q - b.q).max() < 1e-10 and np.abs(a.tau - b.tau).max() < 1e-8
        assert np.abs(a.q[-1] - (start - 0.3)).max() < 1e-3


@pytest.mark.parametrize("kind", ["builtin", "callable"])
def test_a_diverged_run_comes_with_its_record_up_to_the_divergence(kind):
    # 50 N·m on the wrist roll and nothing else: it passes 1000 rad/s (max_speed) after ~20 ms.
    robot = bravo7.Robot.bravo7()
    q0 = thesis_to_bravo7(robot, Q_D)
    v0 = np.zeros(6)
    wrist = np.array([0, 0, 0, 0, 0, 50.0])
    controller = bravo7.ConstantTorque(wrist) if kind == "builtin" else (lambda t, q, v: wrist)
    options = dict(controller=controller, saturate=False, max_speed=1000)
    with pytest.raises(bravo7.DivergenceError) as caught:
        robot.simulate(q0, v0, 1.0, **options)
    record = caught.value.simulation
    n = len(record.t)
    assert 10 < n < 1001 and record.q.shape == record.qd.shape == record.tau.shape == (n, 6)
    assert np.all(np.isfinite(record.q)) and np.all(np.isnan(record.tau[-1])) and np.all(np.isfinite(record.tau[:-1]))
    np.testing.assert_array_equal(record.q[0], q0)
    # The message's time is the step after the last good sample.
    stated = float(str(caught.value).split("t = ")[1].split(" s")[0])
    assert record.t[-1] < stated <= record.t[-1] + 1e-3 + 1e-12
    # The record is the run itself: the same run stopped at the last good sample gives the same rows.
    prefix = robot.simulate(q0, v0, record.t[-1], **options)
    np.testing.assert_array_equal(prefix.q, record.q)
    np.testing.assert_array_equal(prefix.tau[:-1], record.tau[:-1])
    assert record.integrator == "rk4"


def test_stiff_friction_needs_the_implicit_integrator():
    robot = bravo7.Robot.bravo7_mk2()
    q0 = np.array([0.5, 1.0, 1.5, 0.3, 1.2, 0.0])
    v0 = np.array([0.3, -0.2, 0.2, 0.4, -0.3, 0.5])
    with pytest.raises(bravo7.DivergenceError, match="use integrator='implicit_euler'"):
        robot.simulate(q0, v0, 0.5, integrator="rk4", joint_limits="ignore", saturate=False)
    implicit = robot.simulate(q0, v0, 0.5, integrator="implicit_euler", dt=5e-4, joint_limits="ignore", saturate=False)
    reference = robot.simulate(q0, v0, 0.5, integrator="dormand_prince", rtol=1e-10, atol=1e-12, joint_limits="ignore", saturate=False)
    assert np.abs(implicit.q[::2] - reference.q).max() < 1e-3
    # Friction takes energy: the speeds die out.
    assert np.abs(implicit.qd[-1]).max() < np.abs(v0).max()


def test_a_controller_on_its_own_model_meets_the_plant_it_does_not_know():
    plant = bravo7.Robot.bravo7()
    plant.set_payload(0.5)
    nominal = bravo7.Robot.bravo7()  # the controller does not know the payload
    q_r = thesis_to_bravo7(plant, [0.2, 1.0, 0.6, 0.3, 1.2, 0.1])
    k = np.array([300.0, 300.0, 200.0, 50.0, 50.0, 5.0])
    d = np.array([40.0, 40.0, 20.0, 2.0, 2.0, 0.2])
    res = plant.simulate(q_r, np.zeros(6), 10.0, controller=bravo7.JointImpedance(k, d, q_r, model=nominal))
    q_end = res.q[-1]
    # At rest the stiffness carries what the controller's model misses: K (q_r − q) = Δg(q).
    assert np.abs(k * (q_r - q_end) - (plant.gravity_torque(q_end) - nominal.gravity_torque(q_end))).max() < 1e-4
    exact = plant.simulate(q_r, np.zeros(6), 10.0, controller=bravo7.JointImpedance(k, d, q_r))
    assert np.abs(exact.q[-1] - q_r).max() < 1e-9 < np.abs(q_end - q_r).max()
    with pytest.raises(bravo7.Bravo7Error, match="controller's model: expected 6 joints"):
        plant.simulate(q_r, np.zeros(6), 0.1, controller=bravo7.PDGravity(1.0, 1.0, [0.0, 0.0], model=bravo7.Robot.from_dh(d=[0, 0], a=[0.5, 0.4], alpha=[0, 0])))


def test_the_default_integrator_is_what_the_model_needs():
    """bravo7_mk2's actuator friction is stiff: RK4 diverges within milliseconds, the default picks
    implicit Euler and says so; a divergence under an explicit integrator names the fix."""
    mk2 = bravo7.Robot.bravo7_mk2()
    q0 = (np.where(np.isfinite(mk2.lower), mk2.lower, 0) + np.where(np.isfinite(mk2.upper), mk2.upper, 0)) / 2
    assert mk2.default_integrator == "implicit_euler" and bravo7.Robot.thesis().default_integrator == "rk4"
    sim = mk2.simulate(q0, np.zeros(6), 0.5)
    assert sim.integrator == "implicit_euler" and np.isfinite(sim.q).all()
    with pytest.raises(bravo7.DivergenceError, match="integrator='implicit_euler'"):
        mk2.simulate(q0, np.zeros(6), 0.5, integrator="rk4")
    mk2.set_friction_enabled(False)
    assert mk2.default_integrator == "rk4" and mk2.simulate(q0, np.zeros(6), 0.1).integrator == "rk4"
    assert bravo7.Robot.thesis().simulate(np.zeros(6), np.zeros(6), 0.01, integrator="dormand_prince").integrator == "dormand_prince"
