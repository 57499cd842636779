"""Identification: the regressor against RNEA and Pinocchio's computeJointTorqueRegressor, base
parameters, excitation limits, the synthetic known-truth identification the issue asks for, bad
logs, and the command."""

import numpy as np
import pytest

import bravo7
from bravo7 import identify
from conftest import random_q

pytest.importorskip("scipy")
pin = pytest.importorskip("pinocchio")

NOISE = 0.1  # N·m, the synthetic torque noise


def states(robot, count, seed):
    rng = np.random.default_rng(seed)
    return random_q(robot, rng, count), rng.uniform(-1.5, 1.5, (count, robot.dof)), rng.uniform(-5, 5, (count, robot.dof))


def with_friction(robot):
    robot = robot.copy()
    n = robot.dof  # the first n of each list: the four-joint arms take the first four
    robot.set_friction([0.5, 0.6, 0.7, 0.3, 0.2, 0.1][:n], [1.0, 1.5, 0.8, 0.4, 0.3, 0.2][:n], [0.01, 0.02, 0.01, 0.03, 0.01, 0.02][:n])
    robot.set_armature([0.01, 0.02, 0.005, 0.003, 0.002, 0.001][:n])
    return robot


@pytest.mark.parametrize("name", bravo7.PRESETS)
@pytest.mark.parametrize("medium", ["air", "fresh_water"])
def test_regressor_times_parameters_is_rnea_and_the_batch_stacks_the_states(name, medium):
    robot = with_friction(bravo7.Robot.preset(name))
    robot.set_medium(medium)
    q, qd, qdd = states(robot, 300, 5)
    y = robot.regressor(q, qd, qdd)
    assert y.shape == (300 * robot.dof, len(robot.parameter_names))
    tau = robot.rnea(q, qd, qdd)
    assert np.abs(y @ robot.parameters - tau.reshape(-1)).max() < 1e-10 * max(np.abs(tau).max(), 1.0)
    np.testing.assert_array_equal(y[robot.dof : 2 * robot.dof], robot.regressor(q[1], qd[1], qdd[1]))
    assert len(robot.parameter_units) == len(robot.parameter_names) == y.shape[1]


def pin_configuration(model, q):
    out = []
    for joint, qi in zip(model.joints[1:], q):
        out.extend([np.cos(qi), np.sin(qi)] if joint.nq == 2 else [qi])
    return np.array(out)


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_rigid_columns_equal_pinocchios_joint_torque_regressor(name):
    """Columns 0..9 of every joint's block (m, mc, I about the joint origin in the joint frame) are
    Pinocchio's, in Pinocchio's own order, for the model loaded from the URDF export."""
    robot = bravo7.Robot.preset(name)
    model = pin.buildModelFromXML(robot.to_urdf())
    data = model.createData()
    q, qd, qdd = states(robot, 300, 6)
    rigid = np.concatenate([np.arange(17 * j, 17 * j + 10) for j in range(robot.dof)])
    worst = 0.0
    for k in range(len(q)):
        ours = robot.regressor(q[k], qd[k], qdd[k])[:, rigid]
        theirs = pin.computeJointTorqueRegressor(model, data, pin_configuration(model, q[k]), qd[k], qdd[k])
        worst = max(worst, np.abs(ours - theirs).max() / max(np.abs(theirs).max(), 1.0))
    assert worst < 1e-10, worst


def test_a_parameter_vector_makes_a_robot_whose_dynamics_are_the_regressors():
    robot = with_friction(bravo7.Robot.bravo7())
    robot.set_medium("fresh_water")
    truth = identify.perturbed(robot, seed=4)
    q, qd, qdd = states(robot, 100, 7)
    assert np.abs(robot.regressor(q, qd, qdd) @ truth.parameters - truth.rnea(q, qd, qdd).reshape(-1)).max() < 1e-10 * 100
    # Mass properties that are no body are refused, naming the joint.
    pi = robot.parameters
    pi[17 * 2] = -1.0
    with pytest.raises(bravo7.ModelError, match="m3 must be > 0"):
        robot.with_parameters(pi)
    with pytest.raises(bravo7.ShapeError, match="parameters"):
        robot.with_parameters(pi[:-1])


def test_base_parameters_reproduce_the_torques_and_name_what_is_unidentifiable():
    for medium, count in [("air", 52), ("fresh_water", 86)]:
        robot = bravo7.Robot.bravo7()
        robot.set_medium(medium)
        base = identify.base_parameters(robot)
        # Structure of the Bravo 7 in this medium (found by the QR; the rank gap is 1e-3 vs 1e-15).
        assert base.count == count
        q, qd, qdd = states(robot, 200, 8)
        y = robot.regressor(q, qd, qdd)
        pi = identify.perturbed(robot, seed=1).parameters if medium != "air" else robot.parameters * 1.3
        assert np.abs(y[:, base.independent] @ base.beta(pi) - y @ pi).max() < 1e-9 * np.abs(y @ pi).max()
        assert set(base.unidentifiable) | set(base.names) == set(robot.parameter_names)
        assert "column is zero" in base.unidentifiable["m1"]  # the first link's mass: no torque sees it
        if medium == "air":
            assert "no fluid" in base.unidentifiable["rhoV3"] and "no fluid" in base.unidentifiable["CD[link 4]"]
        assert any("in combination" in why for why in base.unidentifiable.values())


def test_an_excitation_stays_in_its_limits_starts_at_rest_and_is_conditioned():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    trajectory = identify.excitation(robot, candidates=4, iterations=5, seed=3)
    t = np.linspace(0, trajectory.period, 5001)
    q, qd, qdd = trajectory.sample(t)
    assert (q >= robot.lower + 0.1 - 1e-9).all() and (q[:, :5] <= robot.upper[:5] - 0.1 + 1e-9).all()
    assert (np.abs(qd) <= 0.8 * robot.velocity_limit + 1e-6).all() and (np.abs(qdd) <= 2.0 + 1e-6).all()
    np.testing.assert_allclose(qd[[0, -1]], 0, atol=1e-12)
    np.testing.assert_allclose(qdd[[0, -1]], 0, atol=1e-12)
    # Periodic, and the derivatives are those of q (central differences).
    np.testing.assert_allclose(q[0], q[-1], atol=1e-12)
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.gradient(q, dt, axis=0)[1:-1], qd[1:-1], atol=1e-4)
    # Out of the base: every frame from {2} on, below frame {1}, at least 0.1 m from the joint-1 axis.
    frames = robot.fk_all(q[::10])
    below = frames[:, 2:, 2, 3] < frames[:, 1:2, 2, 3]
    assert (np.linalg.norm(frames[:, 2:, :2, 3], axis=-1)[below] >= 0.1 - 1e-3).all()
    assert trajectory.condition_number <= trajectory.initial_condition_number * 1.0001
    assert trajectory.condition_number < identify.MAX_CONDITION


@pytest.fixture(scope="module")
def synthetic():
    """The issue's known-truth case: bravo7 in fresh water, every inertial, buoyancy and friction
    parameter perturbed (seeded, ±20 %), 60 s of an optimised excitation at 1 kHz with torque noise
    σ = 0.1 N·m and a 14-bit encoder; held out: the smolt-tank task."""
    from bravo7.scenarios.smolt_tank import task_path

    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    truth = identify.perturbed(robot, seed=11)
    base = identify.base_parameters(robot)
    trajectory = identify.excitation(robot, base=base, candidates=8, iterations=15, seed=11)
    log, _ = identify.excitation_log(truth, trajectory, 60.0, noise=NOISE, seed=12)
    t, q, qd, qdd = task_path(robot)
    held_out, clean = identify.synthetic_log(truth, t, q, qd, qdd, noise=NOISE, seed=13)
    result = identify.identify(robot, log, held_out=held_out, base=base)
    return dict(robot=robot, truth=truth, base=base, result=result, task=(q, qd, qdd), clean=clean, trajectory=trajectory)


def test_identification_predicts_the_held_out_task_within_half_the_noise(synthetic):
    result, truth = synthetic["result"], synthetic["truth"]
    q, qd, qdd = synthetic["task"]
    clean = synthetic["clean"]
    predicted = result.robot.rnea(q, qd, qdd)
    rms = np.sqrt(((predicted - clean) ** 2).mean(axis=0))
    assert (rms <= 0.5 * NOISE).all(), rms
    span = clean.max(axis=0) - clean.min(axis=0)
    big = span > 10 * NOISE
    # On this task every joint but the wrist roll (6) moves its torque by more than 1 N·m.
    assert big[:5].all(), span
    nrmse = rms / span
    assert (nrmse[big] <= 0.05).all(), nrmse
    # The nominal model is far off: what identification is for.
    nominal = np.sqrt(((synthetic["robot"].rnea(q, qd, qdd) - clean) ** 2).mean(axis=0))
    assert (nominal > 5 * rms).all(), (nominal, rms)
    # The report's figures are those of the held-out log (measured torques carry the noise).
    assert result.evaluation == "held-out"
    assert (np.abs(result.fitted.rms - NOISE) < 0.02).all(), result.fitted.rms


def test_every_base_parameter_is_within_three_sigma_of_the_truth(synthetic):
    """One seeded realisation. With honest σ the largest of 86 deviations exceeds 3σ in roughly one
    realisation of five (the next test checks the σ themselves over many realisations)."""
    base, result = synthetic["base"], synthetic["result"]
    true_beta = base.beta(synthetic["truth"].parameters)
    z = (result.wls.beta - true_beta) / result.wls.sigma
    assert np.abs(z).max() <= 3.0, [(base.names[k], round(float(z[k]), 2)) for k in np.argsort(-np.abs(z))[:5]]
    # The estimated noise is the true one, and the σ are not inflated to pass: the spread of z is ~1.
    assert np.allclose(result.wls.noise, NOISE, rtol=0.05), result.wls.noise
    assert 0.6 < np.std(z) < 1.5, np.std(z)


def test_the_standard_deviations_are_the_spread_of_the_estimates_over_noise_realisations():
    """Monte Carlo: 24 noise realisations on the same 10 s excitation (exact positions), the WLS
    estimates' spread per base parameter against the σ identify reports for each."""
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    truth = identify.perturbed(robot, seed=31)
    base = identify.base_parameters(robot)
    trajectory = identify.excitation(robot, base=base, candidates=4, iterations=0, seed=31)
    runs = [identify.identify(robot, identify.excitation_log(truth, trajectory, 10.0, encoder_step=0.0, seed=100 + k)[0], base=base) for k in range(24)]
    estimates = np.array([r.wls.beta for r in runs])
    sigma = np.median([r.wls.sigma for r in runs], axis=0)
    ratio = estimates.std(axis=0, ddof=1) / sigma
    # 24 draws: a sample standard deviation is within ±30 % of the true one with 95 % probability.
    assert 0.85 < np.median(ratio) < 1.15, np.median(ratio)
    assert (ratio > 0.5).all() and (ratio < 1.6).all(), (ratio.min(), ratio.max())
    bias = np.abs(estimates.mean(axis=0) - base.beta(truth.parameters)) / (sigma / np.sqrt(len(runs)))
    assert np.median(bias) < 1.5, np.median(bias)


def test_the_identified_robot_is_physical_and_every_algorithm_takes_it(synthetic):
    fitted = synthetic["result"].robot
    q, qd, qdd = states(fitted, 50, 9)
    assert (np.linalg.eigvalsh(fitted.mass_matrix(q)) > 0).all()
    tau = fitted.rnea(q, qd, qdd)
    np.testing.assert_allclose(fitted.aba(q, qd, tau), qdd, atol=1e-8)
    friction = fitted.friction
    assert friction["enabled"] and (friction["coulomb"] >= 0).all() and (friction["viscous"] >= 0).all()
    # Its URDF loads in bravo7 and Pinocchio with the same rigid-body dynamics in air.
    dry = fitted.copy()
    dry.set_medium("air")
    dry.set_friction_enabled(False)
    dry.set_armature(np.zeros(6))
    again = bravo7.Robot.from_urdf(dry.to_urdf(), tip_link="tool")
    np.testing.assert_allclose(again.rnea(q, qd, qdd), dry.rnea(q, qd, qdd), atol=1e-9)
    model = pin.buildModelFromXML(dry.to_urdf())
    data = model.createData()
    np.testing.assert_allclose(pin.rnea(model, data, pin_configuration(model, q[0]), qd[0], qdd[0]), dry.rnea(q[0], qd[0], qdd[0]), atol=1e-9)


def test_the_report_and_its_files(synthetic, tmp_path):
    pytest.importorskip("matplotlib")
    result = synthetic["result"]
    text = result.report()
    assert "held-out" in text and "NRMSE" in text and f"{result.base.count} base parameters" in text
    files = result.write(tmp_path)
    assert {f.name for f in files} == {"report.md", "parameters.csv", "base_parameters.csv", "identified.urdf", "torques.png"}
    import csv

    with open(tmp_path / "base_parameters.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["name"] for r in rows] == result.base.names
    np.testing.assert_allclose([float(r["wls"]) for r in rows], result.wls.beta, rtol=1e-8)



def test_undetermined_base_parameters_are_marked_and_rounding_is_zero(synthetic, tmp_path):
    """The issue's smolt-tank arm: a CD of link 1 of 699 (σ 320; nominal 1.2) and a Cax of link 2 of
    −77.7 (σ 480) are not determined by the log; a well-determined friction is; a nominal friction
    of 0 is printed as 0."""
    base, robot, result = synthetic["base"], synthetic["robot"], synthetic["result"]
    nominal = base.beta(robot.parameters)
    beta, sigma = nominal.copy(), np.full(base.count, 1e-9)
    cd1, cax2, fv1 = (base.names.index(n) for n in ("CD[link 1]", "Cax[link 2]", "Fv1"))
    beta[cd1], sigma[cd1] = 699.0, 320.0  # σ under half the value, but no cylinder has a CD of 699
    beta[cax2], sigma[cax2] = -77.7, 480.0
    beta[fv1], sigma[fv1] = 1.8, 0.05  # 0 in the 2020 document; the log finds 1.8 ± 0.05
    reasons = identify.undetermined(robot, base, identify.BaseFit("wls", beta, sigma, np.ones(6), 1.0))
    assert reasons[cd1] is not None and "where a cylinder's coefficient lies" in reasons[cd1]
    assert reasons[cax2] is not None and "more than half its size" in reasons[cax2]
    assert reasons[fv1] is None
    assert sum(r is not None for r in reasons) == 2
    # The fit of the synthetic log: what it leaves undetermined is marked in the report and the CSVs.
    determined = result.determined()
    assert 0 < (~determined).sum() < base.count
    text = result.report()
    assert f"{int((~determined).sum())} of the {base.count} base parameters are not determined by this log" in text
    assert "| Fv1 | N·m·s/rad | 0 |" in text  # the nominal friction of 0, not -1.7e-15
    result.write(tmp_path)
    import csv

    with open(tmp_path / "base_parameters.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["determined"] == "yes" for r in rows] == determined.tolist()
    assert all(bool(r["why_not"]) == (r["determined"] == "no") for r in rows)
    assert float(next(r for r in rows if r["name"] == "Fv1")["nominal"]) == 0.0
    with open(tmp_path / "parameters.csv", newline="") as f:
        verdicts = {r["name"]: r["from_the_log"] for r in csv.DictReader(f)}
    assert verdicts["m1"].startswith("no torque depends on it")
    for k, named in enumerate(base.independent):
        assert verdicts[base.parameter_names[named]].startswith("determined" if determined[k] else "undetermined by the log")


def test_the_consistent_fit_keeps_undetermined_parameters_near_the_nominal_at_no_cost_held_out(synthetic):
    """REGULARISATION = 1 (a prior of one parameter scale) against the weak 0.01 it replaced: the
    undetermined cylinder coefficients stay in a cylinder's range near the nominal, and the held-out
    task's torque RMS errors do not grow."""
    from bravo7.identify._consistent import _parameter_scales

    robot, base, result, truth = synthetic["robot"], synthetic["base"], synthetic["result"], synthetic["truth"]
    q, qd, qdd = synthetic["task"]
    clean = synthetic["clean"]
    assert identify.REGULARISATION == 1.0
    info = robot.parameter_info
    scale = _parameter_scales(robot, robot.parameters)
    cylinder = [i for i, p in enumerate(info) if p["kind"] in ("drag_normal", "drag_axial", "added_mass")]
    fitted = result.robot.parameters
    for i in cylinder:
        assert abs(fitted[i] - robot.parameters[i]) <= 2 * scale[i], (robot.parameter_names[i], fitted[i], robot.parameters[i])
    rms = np.sqrt(((result.robot.rnea(q, qd, qdd) - clean) ** 2).mean(axis=0))
    log, _ = identify.excitation_log(truth, synthetic["trajectory"], 60.0, noise=NOISE, seed=12)
    weak = identify.identify(robot, log, base=base, regularisation=0.01)
    rms_weak = np.sqrt(((weak.robot.rnea(q, qd, qdd) - clean) ** 2).mean(axis=0))
    assert rms.max() <= 1.2 * rms_weak.max() + 1e-3, (rms, rms_weak)
    # The weak pull let some cylinder coefficient go where no cylinder's is (the 94).
    weak_cylinder = weak.robot.parameters[cylinder]
    assert (np.abs(weak_cylinder - robot.parameters[cylinder]) > 2 * scale[cylinder]).any() or (weak_cylinder < 1e-6).any()

def exciting_log(robot, seconds=20.0, rate=200.0, seed=0):
    trajectory = identify.excitation(robot, candidates=2, iterations=0, seed=seed)
    t = np.arange(int(seconds * rate)) / rate
    q, qd, qdd = trajectory.sample(t)
    return t, q, robot.rnea(q, qd, qdd)


def test_bad_logs_are_clear_errors():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    t, q, tau = exciting_log(robot)
    bad = q.copy()
    bad[17, 2] = np.nan
    with pytest.raises(bravo7.NonFiniteError, match="row 17"):
        identify.Log.from_arrays(t, bad, tau)
    dropped = identify.Log.from_arrays(t, bad, tau, drop_nonfinite=True)
    assert len(dropped.t) == len(t) - 1 and "1 non-finite rows dropped" in dropped.source
    back = t.copy()
    back[40] = back[38]
    with pytest.raises(bravo7.ArgumentError, match=r"must increase strictly, but t\[40\]"):
        identify.Log.from_arrays(back, q, tau)
    with pytest.raises(bravo7.ArgumentError, match="at least 200 samples, got 50"):
        identify.Log.from_arrays(t[:50], q[:50], tau[:50])
    with pytest.raises(bravo7.ShapeError, match="tau"):
        identify.Log.from_arrays(t, q, tau[:, :5])
    with pytest.raises(bravo7.ArgumentError, match="exactly one of tau"):
        identify.Log.from_arrays(t, q)
    # A pause splits the log: both sides are used, the edges of each trimmed; the report says so.
    gap = t.copy()
    gap[2000:] += 1.0
    split = identify.estimate_states(identify.Log.from_arrays(gap, q, tau))
    whole = identify.estimate_states(identify.Log.from_arrays(t, q, tau))
    trim = (len(t) - len(whole.t)) // 2  # 3 / cutoff s at each end
    assert len(split.t) == len(whole.t) - 2 * trim and "1 gaps" in split.notes[0]
    short = t.copy()
    short[250:] += 1.0
    with pytest.raises(bravo7.ArgumentError, match="fewer than 200"):
        identify.estimate_states(identify.Log.from_arrays(short[:700], q[:700], tau[:700]))
    with pytest.raises(bravo7.ArgumentError, match="cutoff"):
        identify.identify(robot, identify.Log.from_arrays(t, q, tau), cutoff=150.0)
    with pytest.raises(bravo7.ArgumentError, match="expected 6 joints"):
        identify.identify(bravo7.Robot.bravo7(), identify.Log.from_arrays(t, q[:, :5], tau[:, :5]))


def test_a_log_that_does_not_excite_is_refused_or_fitted_with_a_warning():
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    t, q, tau = exciting_log(robot)
    # Only the wrist roll moves: most base parameters are invisible.
    still = np.repeat(q[:1], len(t), axis=0)
    still[:, 5] = q[:, 5]
    qd = np.gradient(still, t, axis=0)
    log = identify.Log.from_arrays(t, still, robot.rnea(still, qd, np.gradient(qd, t, axis=0)))
    with pytest.raises(bravo7.ArgumentError, match="does not excite"):
        identify.identify(robot, log)
    # A weakly exciting one: all joints move, at a third of the amplitude (condition number ~2e7).
    # Refused at the default threshold, fitted with a warning in the report when it is lifted.
    small = q[:1] + 0.3 * (q - q[:1])
    qd = np.gradient(small, t, axis=0)
    weak = identify.Log.from_arrays(t, small, robot.rnea(small, qd, np.gradient(qd, t, axis=0)) + np.random.default_rng(0).normal(0, 0.1, q.shape))
    with pytest.raises(bravo7.ArgumentError, match="condition number"):
        identify.identify(robot, weak)
    result = identify.identify(robot, weak, max_condition=np.inf)
    assert "WARNING" in result.report() and "does not excite" in result.report()


def test_the_clients_csv_reads_back_and_currents_become_torques(tmp_path):
    from bravo7.reach import TORQUE_PER_AMP, ArmLog

    robot = bravo7.Robot.bravo7()
    t, q, tau = exciting_log(robot, seconds=5.0)
    n = len(t)
    current = tau / TORQUE_PER_AMP
    log = ArmLog(t=t, q=q, qd=np.zeros_like(q), current=current, torque=tau, jaw=np.zeros(n), q_command=np.full_like(q, np.nan))
    log.to_csv(str(tmp_path / "log.csv"))
    read = identify.Log.from_csv(tmp_path / "log.csv")
    np.testing.assert_allclose(read.q, q, rtol=1e-8)
    np.testing.assert_allclose(read.tau, tau, rtol=1e-7, atol=1e-9)
    from_current = identify.Log.from_arrays(t, q, current=current)
    np.testing.assert_allclose(from_current.tau, tau, rtol=1e-12)
    (tmp_path / "bad.csv").write_text("t [s],x1 [m]\n0,1\n")
    with pytest.raises(bravo7.ArgumentError, match="no joint position columns"):
        identify.Log.from_csv(tmp_path / "bad.csv")
    (tmp_path / "ragged.csv").write_text("t [s],q1 [rad]\n0,1\n1\n")
    with pytest.raises(bravo7.ArgumentError, match="cannot be read"):
        identify.Log.from_csv(tmp_path / "ragged.csv")



def test_a_csv_without_data_rows_says_so_and_a_bad_cell_is_named_as_a_spreadsheet_shows_it(tmp_path, capsys):
    import warnings

    from bravo7.cli import main

    header = "t [s],q1 [rad],q2 [rad],torque1 [N*m],torque2 [N*m]\n"
    (tmp_path / "empty.csv").write_text("")
    (tmp_path / "header.csv").write_text(header)
    for name in ("empty.csv", "header.csv"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no NumPy warning leaks out
            with pytest.raises(bravo7.ArgumentError, match="the log has no data rows"):
                identify.Log.from_csv(tmp_path / name)
        assert main(["identify", str(tmp_path / name), "--out", str(tmp_path / "x")]) == 2
        err = capsys.readouterr().err
        assert "the log has no data rows" in err and "Warning" not in err
    # The second data row is line 3 of the file; its bad value is in column B, q1.
    (tmp_path / "bad_cell.csv").write_text(header + "0,0.1,0.2,1,2\n0.01,abc,0.2,1,2\n")
    with pytest.raises(bravo7.ArgumentError, match=r"line 3, column 'q1 \[rad\]' \(B\) holds 'abc', not a number"):
        identify.Log.from_csv(tmp_path / "bad_cell.csv")
    (tmp_path / "nan.csv").write_text(header + "0,0.1,0.2,1,2\n0.01,0.1,0.2,1,2\n0.02,0.1,0.2,1,nan\n")
    with pytest.raises(bravo7.NonFiniteError, match=r"line 4, column 'torque2 \[N\*m\]' \(E\) holds nan"):
        identify.Log.from_csv(tmp_path / "nan.csv")
    (tmp_path / "short_row.csv").write_text(header + "0,0.1,0.2,1,2\n\n0.01,0.1,0.2\n")
    with pytest.raises(bravo7.ArgumentError, match="line 4 has 3 values, expected 5"):
        identify.Log.from_csv(tmp_path / "short_row.csv")

def test_the_identify_command(tmp_path, capsys):
    from bravo7.cli import main

    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    truth = identify.perturbed(robot, seed=2)
    trajectory = identify.excitation(robot, candidates=2, iterations=0, seed=1)
    log, _ = identify.excitation_log(truth, trajectory, 20.0, rate=250.0, seed=3)
    from bravo7.reach import TORQUE_PER_AMP, ArmLog

    n = len(log.t)
    ArmLog(t=log.t, q=log.q, qd=np.zeros_like(log.q), current=log.tau / TORQUE_PER_AMP, torque=log.tau, jaw=np.zeros(n), q_command=log.q).to_csv(
        str(tmp_path / "log.csv")
    )
    assert main(["identify", str(tmp_path / "log.csv"), "--model", "bravo7", "--medium", "fresh_water", "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "report.md").read_text().startswith("Identification of `bravo7`")
    assert bravo7.Robot.from_urdf((tmp_path / "out" / "identified.urdf").read_text(), tip_link="tool").dof == 6
    (tmp_path / "short.csv").write_text("t [s],q1 [rad],torque1 [N*m]\n0,0,0\n")
    assert main(["identify", str(tmp_path / "short.csv"), "--out", str(tmp_path / "x")]) == 2
    assert "at least 200 samples" in capsys.readouterr().err


def test_over_the_wire_a_virtual_arm_with_a_hidden_model_is_identified():
    """The virtual arm runs a perturbed bravo7 (hidden from the fit) with its reading noise (0.01 A
    of current, ~0.2 N·m); our client records 45 s of an excitation at 500 Hz over UDP; the
    identified model predicts the held-out smolt task as well as in the synthetic case."""
    from bravo7.reach import Arm, VirtualArm
    from bravo7.scenarios.smolt_tank import task_path

    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    truth = identify.perturbed(robot, seed=21)
    base = identify.base_parameters(robot)
    trajectory = identify.excitation(robot, base=base, candidates=8, iterations=10, seed=21)
    with VirtualArm(truth, seed=5) as arm, Arm(arm.url, robot=robot) as client:
        log = identify.record_excitation(client, trajectory, 45.0, hz=500.0)
        status = arm.status()
    assert status["counters"]["dropped"] == 0
    result = identify.identify(robot, log, base=base)
    noise = result.wls.noise
    assert (noise > 0.15).all() and (noise < 0.3).all(), noise  # the arm's current noise, 0.01 A × 26.6 N·m/A
    t, q, qd, qdd = task_path(robot)
    clean = truth.rnea(q, qd, qdd)
    rms = np.sqrt(((result.robot.rnea(q, qd, qdd) - clean) ** 2).mean(axis=0))
    assert (rms <= 0.5 * noise).all(), (rms, noise)
    span = clean.max(axis=0) - clean.min(axis=0)
    big = span > 10 * noise
    assert big.any() and (rms[big] / span[big] <= 0.05).all(), (rms / span, span)
    nominal = np.sqrt(((robot.rnea(q, qd, qdd) - clean) ** 2).mean(axis=0))
    assert (nominal > 5 * rms).all(), (nominal, rms)
    # The base parameters are near the truth, but not as near as their σ say: measured over 60 s at
    # 500 Hz, the largest deviation is 4.8σ (Coulomb friction of joint 5) and the deviations spread
    # 1.8× wider than σ (the host's samples are not aligned with the arm's 1 kHz loop, and the arm
    # integrates its friction by implicit Euler). Checked at that measured level, not at 3σ.
    z = (result.wls.beta - base.beta(truth.parameters)) / result.wls.sigma
    assert np.abs(z).max() < 7.0 and np.std(z) < 2.5, (np.abs(z).max(), np.std(z))
