"""MuJoCo cross-checks of the dynamics and of `Robot.to_mjcf()` (docs/mujoco.md).

MuJoCo is an independent implementation (its own RNE, CRB and integrators) fed only with the
exported XML, so every agreement below checks the export and bravo7's dynamics together; each
comparison also has a negative check (a perturbed model is caught by the same comparison).

Joint friction is switched off in the comparisons (MuJoCo's frictionloss is a constraint-based hard
dry friction, bravo7's Coulomb term a smooth tanh), except where the viscous term alone is compared
(`damping` is the same law, −B q̇, so mj_inverse's qfrc_passive accounts for it exactly).
"""

import numpy as np
import pytest

import mujoco

import bravo7
from conftest import random_q

N = 1000
TOL = 1e-9


def air_robot(name):
    robot = bravo7.Robot.preset(name)
    robot.set_medium("air")
    robot.set_friction_enabled(False)
    return robot


def load(robot):
    """The exported model with MuJoCo's contacts off: the collision geoms' contact pairs (one per
    checked pair) would push where the arm folds onto itself, and bravo7's dynamics have no contact
    (test_mujoco_collision.py checks the geoms and pairs)."""
    model = mujoco.MjModel.from_xml_string(robot.to_mjcf())
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return model, mujoco.MjData(model)


def states(robot, seed, count=N):
    rng = np.random.default_rng(seed)
    q = random_q(robot, rng, count)
    v = rng.uniform(-2.0, 2.0, size=q.shape)
    a = rng.uniform(-5.0, 5.0, size=q.shape)
    return q, v, a


def mj_inverse(model, data, q, v, a):
    out = np.empty_like(q)
    for k in range(len(q)):
        data.qpos[:], data.qvel[:], data.qacc[:] = q[k], v[k], a[k]
        mujoco.mj_inverse(model, data)
        out[k] = data.qfrc_inverse
    return out


def full_mass(model, data, out):
    """mj_fullM across MuJoCo versions (3.x takes qM, 4.x the data)."""
    if hasattr(data, "qM"):
        mujoco.mj_fullM(model, out, data.qM)
    else:
        mujoco.mj_fullM(model, data, out)


def mj_mass(model, data, q):
    out = np.empty((len(q), model.nv, model.nv))
    for k in range(len(q)):
        data.qpos[:] = q[k]
        mujoco.mj_fwdPosition(model, data)
        full_mass(model, data, out[k])
    return out


def worst_relative(ours, theirs):
    """max over states of ‖ours − theirs‖ / ‖ours‖ (per state, all entries)."""
    axes = tuple(range(1, ours.ndim))
    return float(np.max(np.linalg.norm(ours - theirs, axis=axes) / np.linalg.norm(ours, axis=axes)))


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_every_preset_loads_with_its_joints_limits_and_motors(name):
    robot = bravo7.Robot.preset(name)
    model, _ = load(robot)
    assert (model.nq, model.nv, model.nu) == (robot.dof, robot.dof, robot.dof)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)]
    assert names == robot.joint_names
    limited = np.isfinite(robot.lower) & np.isfinite(robot.upper)
    np.testing.assert_array_equal(model.jnt_limited.astype(bool), limited)
    np.testing.assert_array_equal(model.jnt_range[limited, 0], robot.lower[limited])
    np.testing.assert_array_equal(model.jnt_range[limited, 1], robot.upper[limited])
    finite = np.isfinite(robot.effort_limit)
    np.testing.assert_array_equal(model.actuator_ctrllimited.astype(bool), finite)
    np.testing.assert_array_equal(model.actuator_ctrlrange[finite, 1], robot.effort_limit[finite])
    friction = robot.friction
    np.testing.assert_array_equal(model.dof_damping, friction["viscous"])
    np.testing.assert_array_equal(model.dof_frictionloss, friction["coulomb"])
    np.testing.assert_array_equal(model.opt.gravity, robot.medium["gravity"])
    # The joint bodies carry every moving body's mass (the fixed base sits on the static base_link).
    moving = sum(b["mass"] for b in robot.bodies if b["joint"] is not None)
    assert abs(model.body_mass[2:].sum() - moving) < 1e-12 * moving


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_inverse_dynamics_and_mass_matrix_match_mujoco(name):
    robot = air_robot(name)
    model, data = load(robot)
    q, v, a = states(robot, seed=12)
    tau_err = worst_relative(robot.rnea(q, v, a), mj_inverse(model, data, q, v, a))
    mass_err = worst_relative(robot.mass_matrix(q), mj_mass(model, data, q))
    # Measured: ≤ 4.7e-15 (rnea) and ≤ 3.2e-15 (mass matrix) on every preset.
    assert tau_err < TOL and mass_err < TOL, (tau_err, mass_err)

    # Negative check: a body 1e-6 heavier is seen by both comparisons.
    model.body_mass[3] *= 1 + 1e-6
    assert worst_relative(robot.rnea(q[:50], v[:50], a[:50]), mj_inverse(model, data, q[:50], v[:50], a[:50])) > 10 * TOL
    assert worst_relative(robot.mass_matrix(q[:50]), mj_mass(model, data, q[:50])) > 10 * TOL


def test_armature_and_viscous_friction_follow_mujocos_conventions():
    robot = air_robot("bravo7_mk2")
    robot.set_armature(np.linspace(0.01, 0.06, robot.dof))
    robot.set_friction(np.zeros(robot.dof), np.linspace(1.0, 6.0, robot.dof))
    robot.set_friction_enabled(True)
    model, data = load(robot)
    np.testing.assert_array_equal(model.dof_armature, robot.armature)
    q, v, a = states(robot, seed=5, count=200)
    # bravo7 adds the armature to the mass-matrix diagonal, as MuJoCo does; the viscous friction is
    # MuJoCo's passive damping −B q̇, which mj_inverse subtracts.
    assert worst_relative(robot.mass_matrix(q), mj_mass(model, data, q)) < TOL
    assert worst_relative(robot.rnea(q, v, a), mj_inverse(model, data, q, v, a)) < TOL
    # Negative: without the armature in MuJoCo the mass matrices differ.
    model.dof_armature[:] = 0.0
    assert worst_relative(robot.mass_matrix(q[:20]), mj_mass(model, data, q[:20])) > 1e-3


def test_a_payload_is_folded_into_the_last_body_and_its_buoyancy():
    robot = air_robot("bravo7")
    robot.set_payload(0.8, com=[0.01, 0.0, 0.05], inertia=np.diag([2e-3, 3e-3, 1e-3]), volume=3e-4, center_of_buoyancy=[0.0, 0.02, 0.04])
    model, data = load(robot)
    q, v, a = states(robot, seed=8, count=200)
    assert worst_relative(robot.rnea(q, v, a), mj_inverse(model, data, q, v, a)) < TOL
    assert worst_relative(robot.mass_matrix(q), mj_mass(model, data, q)) < TOL
    robot.set_medium("fresh_water")
    model, data = load(robot)
    zero = np.zeros_like(q)
    assert worst_relative(robot.rnea(q, zero, zero), mj_inverse(model, data, q, zero, zero)) < TOL
    # Negative: the payload's buoyancy left out (its volume 0 in the export) is seen.
    robot.set_payload(0.8, com=[0.01, 0.0, 0.05], inertia=np.diag([2e-3, 3e-3, 1e-3]), volume=0.0)
    model, data = load(robot)
    robot.set_payload(0.8, com=[0.01, 0.0, 0.05], inertia=np.diag([2e-3, 3e-3, 1e-3]), volume=3e-4, center_of_buoyancy=[0.0, 0.02, 0.04])
    assert worst_relative(robot.rnea(q, zero, zero), mj_inverse(model, data, q, zero, zero)) > 1e-3


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_tool_and_frame_sites_are_bravo7s_frames(name):
    robot = air_robot(name)
    model, data = load(robot)
    q = random_q(robot, np.random.default_rng(3), N)
    sites = ["frame0"] + [f"frame{i}" for i in range(1, robot.dof + 1)] + ["tool"]
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in sites]
    frames = robot.fk_all(q)
    worst = 0.0
    for k in range(N):
        data.qpos[:] = q[k]
        mujoco.mj_kinematics(model, data)
        for f, site in enumerate(ids):
            worst = max(
                worst,
                np.abs(data.site_xpos[site] - frames[k, f, :3, 3]).max(),
                np.abs(data.site_xmat[site].reshape(3, 3) - frames[k, f, :3, :3]).max(),
            )
    assert worst < 1e-12, worst  # measured ≤ 2.2e-15
    np.testing.assert_allclose(robot.fk(q[:5]), frames[:5, -1])
    # Negative: a tool site moved by 1 µm is seen.
    model.site_pos[ids[-1], 0] += 1e-6
    data.qpos[:] = q[0]
    mujoco.mj_kinematics(model, data)
    assert np.abs(data.site_xpos[ids[-1]] - frames[0, -1, :3, 3]).max() > 5e-7


def free_fall(robot, model, q0, v0, seconds=2.0, dt=1e-3):
    """Joint angles every dt for `seconds` from (q0, v0), zero torque, in bravo7 (RK4) and in
    MuJoCo (RK4, same step, joint limits off in both)."""
    sim = robot.simulate(q0, v0, seconds, dt=dt, integrator="rk4", joint_limits="ignore")
    model.opt.timestep = dt
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = q0, v0
    ours = np.asarray(sim.q)
    theirs = np.empty_like(ours)
    theirs[0] = data.qpos
    for k in range(1, len(ours)):
        mujoco.mj_step(model, data)
        theirs[k] = data.qpos
    return ours, theirs


def fall_start(name):
    """The free-fall tests' start: the preset in air, its MuJoCo model, a seeded state."""
    robot = air_robot(name)
    rng = np.random.default_rng(21)
    q0 = random_q(robot, rng, 1)[0]
    v0 = rng.uniform(-0.5, 0.5, robot.dof)
    model, _ = load(robot)
    return robot, model, q0, v0


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_free_fall_matches_mujoco(name):
    robot, model, q0, v0 = fall_start(name)
    ours, theirs = free_fall(robot, model, q0, v0)
    diff = np.abs(ours - theirs).max()
    # The same scheme (classic RK4, 1 ms) on the same equations: only rounding differs, and a 2 s
    # fall (a chaotic one for the thesis's arm) amplifies it. Measured: 4.4e-8 rad (thesis), 2.1e-11
    # (bravo7), 2.6e-12 (bravo7_mk2).
    assert diff < 1e-6, diff
    # Negative: MuJoCo with the last body 1e-3 heavier drifts far beyond that tolerance.
    model, _ = load(robot)
    model.body_mass[robot.dof + 1] *= 1 + 1e-3
    ours, theirs = free_fall(robot, model, q0, v0)
    assert np.abs(ours - theirs).max() > 1e-4


def test_a_kinematic_dh_model_with_base_tool_and_a_slide_loads_with_its_frames():
    # No bodies at all: the export's placeholder inertials let MuJoCo load it; frames as bravo7's.
    base = np.array([[0.0, -1, 0, 0.1], [1, 0, 0, 0.2], [0, 0, 1, 0.3], [0, 0, 0, 1]])
    tool = np.array([[1.0, 0, 0, 0.05], [0, 0, -1, 0], [0, 1, 0, 0.02], [0, 0, 0, 1]])
    robot = bravo7.Robot.from_dh(
        [0.1, 0.05, 0.0], [0.2, 0.0, 0.1], [np.pi / 2, 0.3, 0.0], offset=[0.4, 0.1, -0.2], joint_types="RPR",
        convention="modified", base=base, tool=tool, lower=[-2, 0, -3], upper=[2, 0.3, 3],
    )
    model, data = load(robot)
    assert list(model.jnt_type) == [mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE, mujoco.mjtJoint.mjJNT_HINGE]
    q = random_q(robot, np.random.default_rng(4), 200)
    frames = robot.fk_all(q)
    sites = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, s) for s in ["frame0", "frame1", "frame2", "frame3", "tool"]]
    worst = 0.0
    for k in range(len(q)):
        data.qpos[:] = q[k]
        mujoco.mj_kinematics(model, data)
        for f, site in enumerate(sites):
            worst = max(worst, np.abs(data.site_xpos[site] - frames[k, f, :3, 3]).max(), np.abs(data.site_xmat[site].reshape(3, 3) - frames[k, f, :3, :3]).max())
    assert worst < 1e-12, worst


# Measured max |Δq| (rad) between bravo7's Dormand–Prince (rtol 1e-10, atol 1e-12) and MuJoCo's RK4
# at 0.1 ms over the same 2 s fall: thesis 2.6e-4 (its fall is chaotic), bravo7 5.1e-7, bravo7_mk2
# 1.7e-8, bravo7_mk2_ft 2.3e-4 (its fall from this state swings the wrist through fast, sensitive
# motion), bravo5_mk2 1.3e-10, alpha5 1.7e-8; bravo7's own RK4 at 1 ms is 0.73, 8.8e-5, 1.1e-4, 0.22,
# 1.4e-7 and 6.0e-5 off.
CONVERGED_TOL = {"thesis": 3e-3, "bravo7": 5e-6, "bravo7_mk2": 5e-7, "bravo7_mk2_ft": 3e-3, "bravo5_mk2": 1e-9, "alpha5": 5e-7}


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_free_fall_converges_to_mujocos_fine_step_trajectory(name):
    # Different integrators on each side: both converge to the same trajectory.
    robot, model, q0, v0 = fall_start(name)
    model.opt.timestep = 1e-4
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = q0, v0
    theirs = [data.qpos.copy()]
    for k in range(20000):
        mujoco.mj_step(model, data)
        if (k + 1) % 10 == 0:
            theirs.append(data.qpos.copy())
    theirs = np.array(theirs)
    fine = robot.simulate(q0, v0, 2.0, dt=1e-3, integrator="dormand_prince", rtol=1e-10, atol=1e-12, joint_limits="ignore")
    diff = np.abs(np.asarray(fine.q) - theirs).max()
    assert diff < CONVERGED_TOL[name], diff
    # Negative: the comparison resolves bravo7's own 1 ms RK4 truncation error.
    coarse = robot.simulate(q0, v0, 2.0, dt=1e-3, integrator="rk4", joint_limits="ignore")
    assert np.abs(np.asarray(coarse.q) - theirs).max() > 10 * CONVERGED_TOL[name]


URDF = """<?xml version="1.0"?>
<robot name="a&amp;b&lt;&quot;&apos;">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0 0.1 0.05"/><mass value="0.5"/><inertia ixx="0.004" ixy="0.0001" ixz="0" iyy="0.003" iyz="0" izz="0.005"/></inertial></link>
  <joint name="j&amp;1&lt;&quot;&apos;&gt;" type="continuous"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1" rpy="0.3 0 0"/><axis xyz="0 1 0"/></joint>
  <joint name="slide 'two'" type="prismatic"><parent link="l1"/><child link="l2"/><origin xyz="0.2 0 0"/><axis xyz="1 0 1"/><limit lower="-0.1" upper="0.2" effort="0" velocity="0"/></joint>
</robot>
"""


def test_names_with_xml_characters_and_unlimited_joints_survive():
    robot = bravo7.Robot.from_urdf(URDF)
    assert robot.joint_names == ["j&1<\"'>", "slide 'two'"]
    model, data = load(robot)
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, 0) == "j&1<\"'>"
    assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, 1) == "slide 'two'"
    assert model.names.split(b"\x00")[0].decode() == "a&b<\"'"
    # Continuous joint and infinite efforts: no range, no control limits.
    assert list(model.jnt_limited) == [0, 1] and list(model.actuator_ctrllimited) == [0, 0]
    assert list(model.jnt_type) == [mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE]
    robot.set_friction_enabled(False)
    q, v, a = states(robot, seed=2, count=100)
    assert worst_relative(robot.rnea(q, v, a), mj_inverse(model, data, q, v, a)) < TOL


# --- water -----------------------------------------------------------------------------------------


def mid_range(robot):
    """The middle of each joint's limits (0 where a limit is infinite)."""
    finite = np.isfinite(robot.lower) & np.isfinite(robot.upper)
    return np.where(finite, 0.5 * (np.where(finite, robot.lower, 0.0) + np.where(finite, robot.upper, 0.0)), 0.0)


def water_robot(name="bravo7"):
    robot = bravo7.Robot.preset(name)
    robot.set_medium("fresh_water")
    robot.set_friction_enabled(False)
    return robot


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_buoyancy_in_water_is_exact_in_mujoco(name):
    robot = water_robot(name)
    displaces = any(b["volume"] > 0 for b in robot.bodies if b["joint"] is not None)
    model, data = load(robot)
    # One gravcomp body per joint that displaces water; none for the thesis's model (no volumes).
    assert (model.body_gravcomp > 0).sum() == len({b["joint"] for b in robot.bodies if b["joint"] is not None and b["volume"] > 0})
    assert model.opt.density == 1000.0
    q = random_q(robot, np.random.default_rng(9), N)
    zero = np.zeros_like(q)
    # At rest drag is zero in both and added mass does not act: gravity + buoyancy only.
    static = robot.rnea(q, zero, zero)
    err = worst_relative(static, mj_inverse(model, data, q, zero, zero))
    assert err < TOL, err  # measured ≤ 4.3e-15
    # Negative: the same robot in air differs by the buoyancy (≈ half the weight of the arm).
    air = air_robot(name)
    if displaces:
        assert worst_relative(air.rnea(q[:50], zero[:50], zero[:50]), mj_inverse(model, data, q[:50], zero[:50], zero[:50])) > 0.1


def test_buoyancy_only_fall_in_water_matches_mujoco():
    # Without the drag cylinders bravo7's water model is weight + buoyancy (no drag, no added
    # mass); MuJoCo's fluid forces switched off (density and viscosity 0) leave its weight + gravcomp
    # buoyancy.
    robot = water_robot()
    for index, body in enumerate(robot.bodies):
        if body["hydrodynamics"] is not None:
            robot.set_hydrodynamics(index, remove=True)
    model, _ = load(robot)
    model.opt.density = model.opt.viscosity = 0.0
    q0 = mid_range(robot) + 0.3
    ours, theirs = free_fall(robot, model, q0, np.zeros(robot.dof))
    diff = np.abs(ours - theirs).max()
    assert diff < 1e-9, diff  # measured 3.3e-13 rad
    # Negative: without the gravcomp bodies (MuJoCo in air, in effect) the falls part at once.
    model.body_gravcomp[:] = 0.0
    ours, theirs = free_fall(robot, model, q0, np.zeros(robot.dof))
    assert np.abs(ours - theirs).max() > 1e-2


# Measured with bravo7 0.1.0 and MuJoCo 4.0.1 (docs/mujoco.md): the default arm falling from
# mid-range + 0.3 rad at rest in fresh water, bravo7's strip-theory drag and added mass against
# MuJoCo's ellipsoid model on the same cylinders (no added mass in its mass matrix): max |Δq| over
# all joints in the first 0.25 s and over the whole 2 s (rad). Two models, not one: the numbers
# are what the export cannot carry over, kept here so that a change to either side is noticed.
WATER_FALL_DIFF = {0.25: 0.1232, 2.0: 5.762}


def test_water_fall_difference_is_the_documented_one():
    robot = water_robot()
    model, data = load(robot)
    q0 = mid_range(robot) + 0.3
    # MuJoCo's fluid model puts no added mass into the mass matrix: in water it is the air one.
    air = bravo7.Robot.preset("bravo7")
    assert np.abs(mj_mass(model, data, q0[None])[0] - air.mass_matrix(q0)).max() < 1e-12
    ours, theirs = free_fall(robot, model, q0, np.zeros(robot.dof))
    for seconds, measured in WATER_FALL_DIFF.items():
        diff = np.abs(ours[: int(round(seconds / 1e-3)) + 1] - theirs[: int(round(seconds / 1e-3)) + 1]).max()
        assert abs(diff - measured) < 0.1 * measured, (seconds, diff)
