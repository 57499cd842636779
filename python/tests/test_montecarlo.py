"""bravo7.montecarlo: the sampler stays within its stated tolerances and is centred on the nominal
arm; the same seeds give bit-identical results in one process, a pool, any chunking and a Dask
LocalCluster; bad input is refused by name."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import bravo7
from bravo7 import montecarlo as mc


def _water(name: str) -> bravo7.Robot:
    robot = bravo7.Robot.preset(name)
    robot.set_medium("fresh_water")
    return robot


Q_HOLD = np.array([0.3, 1.2, 0.8, -0.4, 1.0, 0.2])


def holding(arm: bravo7.Robot, nominal: bravo7.Robot) -> dict:
    """A cheap task (module level, so that it pickles by reference): the arm's holding torque."""
    return {"g": arm.gravity_torque(Q_HOLD), "mass": arm.total_mass, "heavier": arm.total_mass > nominal.total_mass}


def failing(arm: bravo7.Robot, nominal: bravo7.Robot) -> dict:
    if arm.total_mass > nominal.total_mass:
        raise ArithmeticError("too heavy")
    return {"mass": arm.total_mass}


def not_a_mapping(arm: bravo7.Robot, nominal: bravo7.Robot) -> list:
    return [arm.total_mass]


def _kind(robot: bravo7.Robot, kind: str) -> np.ndarray:
    return np.array([k for k, i in enumerate(robot.parameter_info) if i["kind"] == kind])


def _about_com(pi10: np.ndarray) -> np.ndarray:
    """The rotational inertia about the COM, by the parallel-axis theorem written here."""
    m, c = pi10[0], pi10[1:4] / pi10[0]
    xx, xy, yy, xz, yz, zz = pi10[4:10]
    origin = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    return origin - m * (c @ c * np.eye(3) - np.outer(c, c))


@pytest.fixture(scope="module")
def mk2_samples():
    """bravo7_mk2 (it has V2.0 Table 6's friction) in fresh water, 150 arms."""
    robot = _water("bravo7_mk2")
    return robot, [mc.sample(robot, seed) for seed in range(150)]


def test_samples_spread_over_the_stated_tolerances_around_the_nominal(mk2_samples):
    robot, arms = mk2_samples
    tol = mc.Tolerances()
    nominal = robot.parameters
    pis = np.array([a.parameters for a in arms])

    def check(kind: str, low: float, high: float) -> None:
        cols = _kind(robot, kind)
        ratio = pis[:, cols] / nominal[cols]
        assert ratio.min() >= low and ratio.max() <= high, kind
        # Spread over the interval, the nominal value inside it (samples on both sides).
        assert ratio.min() < low + 0.1 * (high - low) and ratio.max() > high - 0.1 * (high - low), kind
        assert (ratio < 1).mean() > 0.3 and (ratio > 1).mean() > 0.3, kind

    check("mass", 1 - tol.mass, 1 + tol.mass)
    check("coulomb", 0.9, 1.1)  # V2.0 Table 6: ±10 %
    check("viscous", 0.9, 1.1)
    check("buoyancy_mass", 1 - tol.buoyancy, 1 + tol.buoyancy)
    check("added_mass", 1 - tol.added_mass, 1 + tol.added_mass)
    for kind in ("drag_normal", "drag_axial"):
        check(kind, 0.5, 2.0)
        # Log-uniform: log2 of the factor is uniform on [-1, 1] (mean 0, variance 1/3).
        logs = np.log2(pis[:, _kind(robot, kind)] / nominal[_kind(robot, kind)])
        assert abs(logs.mean()) < 0.05 and abs(logs.var() - 1 / 3) < 0.03, kind
    # drag_linear is zero in the documents' model and stays zero.
    assert np.all(pis[:, _kind(robot, "drag_linear")] == 0)
    # Per joint: COM and centre of buoyancy kept; the inertia about the COM scaled as one tensor.
    masses, moments, inertia = _kind(robot, "mass"), _kind(robot, "first_moment").reshape(-1, 3), _kind(robot, "inertia").reshape(-1, 6)
    volume, volume_moment = _kind(robot, "buoyancy_mass"), _kind(robot, "buoyancy_moment").reshape(-1, 3)
    scales = []
    for pi in pis:
        for j in range(robot.dof):
            assert np.allclose(pi[moments[j]] / pi[masses[j]], nominal[moments[j]] / nominal[masses[j]], rtol=1e-12, atol=1e-15)
            assert np.allclose(pi[volume_moment[j]] / pi[volume[j]], nominal[volume_moment[j]] / nominal[volume[j]], rtol=1e-12, atol=1e-15)
            cols = np.concatenate([[masses[j]], moments[j], inertia[j]])
            ratio = _about_com(pi[cols]) / _about_com(nominal[cols])
            finite = np.abs(_about_com(nominal[cols])) > 1e-9
            assert np.allclose(ratio[finite], ratio[finite][0], rtol=1e-9)
            scales.append(ratio[finite][0])
    assert 0.9 <= min(scales) < 0.92 and 1.08 < max(scales) <= 1.1
    # The arm the binding builds (not just the vector): total mass within ±10 %, kinematics unchanged.
    total = np.array([a.total_mass for a in arms]) / robot.total_mass
    assert total.min() >= 0.9 and total.max() <= 1.1 and total.std() > 0.01
    assert np.array_equal(arms[0].fk(Q_HOLD), robot.fk(Q_HOLD))


def test_zero_tolerances_give_the_nominal_arm_and_seeds_are_reproducible():
    robot = _water("bravo7_mk2")
    still = mc.Tolerances(mass=0, inertia=0, buoyancy=0, coulomb=0, viscous=0, drag=1, added_mass=0)
    assert np.allclose(mc.sample(robot, 5, still).parameters, robot.parameters, rtol=1e-12, atol=1e-15)
    assert np.array_equal(mc.sample(robot, 5).parameters, mc.sample(robot, 5).parameters)
    assert not np.array_equal(mc.sample(robot, 5).parameters, mc.sample(robot, 6).parameters)
    # bravo7 (the 2020 document) has no friction: zero stays zero.
    plain = _water("bravo7")
    arm = mc.sample(plain, 1)
    assert np.all(arm.parameters[_kind(plain, "coulomb")] == 0) and arm.default_integrator == "rk4"


def test_the_same_seeds_give_bit_identical_results_in_one_process_a_pool_and_any_chunking():
    robot = _water("bravo7")
    task = mc.SmoltTank()
    one = mc.run(task, 6, robot=robot, seed=40, workers=1)
    assert list(one["sample"]) == list(range(6)) and list(one["seed"]) == list(range(40, 46))
    # Default chunks (1 sample each here: about four tasks per worker), 2, 4, and 5 then 1.
    for kwargs in (dict(workers=2), dict(workers=2, chunk_size=2), dict(workers=2, chunk_size=4), dict(chunk_size=5)):
        assert one.tobytes() == mc.run(task, 6, robot=robot, seed=40, **kwargs).tobytes(), kwargs
    # Sample i is the arm of seed seed + i, whatever ran it.
    alone = task(mc.sample(robot, 43), robot)
    assert one["tip_error_max_m"][3] == alone["tip_error_max_m"] and np.array_equal(one["peak_torque_Nm"][3], alone["peak_torque_Nm"])
    # The task on the sampled arms: the nominal model's controller tracks a different arm less well
    # than scenario 4's 0.1 mm, and none of these ordinary arms diverges or saturates.
    assert not one["diverged"].any() and (one["saturated_periods"] == 0).all()
    assert (one["tip_error_max_m"] > 1e-4).all() and (one["tip_error_max_m"] < 0.05).all()
    assert (one["tip_error_rms_m"] <= one["tip_error_max_m"]).all()


def test_an_arm_that_is_the_nominal_one_tracks_as_in_scenario_4():
    robot = _water("bravo7")
    still = mc.Tolerances(mass=0, inertia=0, buoyancy=0, coulomb=0, viscous=0, drag=1, added_mass=0)
    result = mc.run(mc.SmoltTank(), 2, robot=robot, tolerances=still, workers=1)
    # test_scenarios' bound on scenario 4 (the controller knows the plant): 0.1 mm.
    assert (result["off_line_max_m"] < 1e-4).all() and (result["tip_error_max_m"] < 1e-4).all()
    assert (result["peak_torque_ratio"] < 1).all()


@pytest.fixture(scope="module")
def cluster_client():
    """A LocalCluster of 2 worker processes on loopback, closed whatever the tests do."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, host="127.0.0.1", memory_limit=None
    )
    client = distributed.Client(cluster, timeout=60)
    try:
        yield client
    finally:
        # Shutting the workers down, Dask may warn about streams or heartbeats it closes in flight
        # (nothing the tests check); the suite's filterwarnings=error must not turn that into a failure.
        client.close()
        cluster.close()


def test_a_dask_cluster_gives_the_same_results_as_the_local_run(cluster_client):
    robot = _water("bravo7")
    task = mc.SmoltTank()
    local = mc.run(task, 8, robot=robot, seed=11, workers=1)
    assert sum(cluster_client.nthreads().values()) == 2
    for chunk in (None, 3, 8):  # default (1 sample per task here), 3, all in one task
        remote = mc.run(task, 8, robot=robot, seed=11, client=cluster_client, chunk_size=chunk, timeout=120)
        assert remote.tobytes() == local.tobytes(), chunk
    # Dask ships closures too (cloudpickle), and each sample's seed is still seed + i.
    tilt = 0.5
    remote = mc.run(lambda arm, nominal: {"g": arm.gravity_torque(Q_HOLD * tilt)}, 4, robot=robot, seed=3, client=cluster_client, timeout=60)
    assert np.array_equal(remote["g"][2], mc.sample(robot, 5).gravity_torque(Q_HOLD * tilt))
    with pytest.raises(RuntimeError, match=r"task failed on sample \d \(seed \d+\): ArithmeticError: too heavy"):
        mc.run(failing, 8, robot=robot, client=cluster_client, timeout=60)
    with pytest.raises(ValueError, match="workers: expected None with a client"):
        mc.run(holding, 2, robot=robot, client=cluster_client, workers=2)


def test_fields_of_any_task_come_back_in_sample_order():
    robot = _water("bravo7")
    out = mc.run(holding, 5, robot=robot, seed=2, workers=2, chunk_size=2)
    assert out.dtype.names == ("sample", "seed", "g", "mass", "heavier") and out["g"].shape == (5, 6)
    for i in range(5):
        arm = mc.sample(robot, 2 + i)
        assert np.array_equal(out["g"][i], arm.gravity_torque(Q_HOLD)) and out["mass"][i] == arm.total_mass
    assert out["heavier"].dtype == bool and list(out["heavier"]) == list(out["mass"] > robot.total_mass)


def test_bad_input_is_refused_by_name():
    robot = _water("bravo7")
    cases = [
        (dict(task=3), TypeError, "task: expected a callable task(arm, nominal) -> mapping, got int"),
        (dict(n=0), ValueError, "n: expected an integer >= 1 (the number of sampled arms), got 0"),
        (dict(n=2.5), TypeError, "n: expected an integer >= 1 (the number of sampled arms), got 2.5 (float)"),
        (dict(n=True), TypeError, "n: expected an integer >= 1"),
        (dict(seed=-1), ValueError, "seed: expected an integer >= 0 (sample i uses seed + i), got -1"),
        (dict(seed="7"), TypeError, "seed: expected an integer >= 0 (sample i uses seed + i), got '7' (str)"),
        (dict(seed=2**63 - 1), ValueError, "seed: expected seed + n <= 2**63"),
        (dict(robot="bravo7"), TypeError, "robot: expected a bravo7.Robot or None (bravo7 in fresh water), got str"),
        (dict(tolerances={"mass": 0.1}), TypeError, "tolerances: expected a bravo7.montecarlo.Tolerances or None, got dict"),
        (dict(client=object()), TypeError, "client: expected a dask.distributed.Client"),
        (dict(workers=0), ValueError, "workers: expected an integer >= 1 or None (all cores), got 0"),
        (dict(chunk_size=0), ValueError, "chunk_size: expected an integer >= 1 or None (about four tasks per worker), got 0"),
        (dict(timeout=5.0), ValueError, "timeout: expected None without a client"),
        (dict(task=lambda arm, nominal: {}, workers=2), TypeError, "task: expected a picklable callable to ship to worker processes"),
        (dict(task=not_a_mapping, workers=1), TypeError, "task: expected a non-empty mapping of field names (str) to numbers or arrays, got list on sample 0"),
    ]
    for kwargs, error, message in cases:
        args = dict(task=holding, n=3, robot=robot)
        args.update(kwargs)
        with pytest.raises(error) as e:
            mc.run(args.pop("task"), args.pop("n"), **args)
        assert message in str(e.value), (kwargs, str(e.value))
    with pytest.raises(RuntimeError, match=r"task failed on sample \d \(seed \d+\): ArithmeticError: too heavy"):
        mc.run(failing, 6, robot=robot, workers=1)
    loaded = robot.copy()
    loaded.set_payload(0.5)
    with pytest.raises(ValueError, match="robot: expected a robot without a payload"):
        mc.run(holding, 2, robot=loaded)
    with pytest.raises(ValueError, match=r"Tolerances.mass: expected a relative half-width in \[0, 1\), got 1.5"):
        mc.Tolerances(mass=1.5)
    with pytest.raises(ValueError, match="Tolerances.drag: expected a factor >= 1"):
        mc.Tolerances(drag=0.5)
    with pytest.raises(TypeError, match="Tolerances.coulomb: expected a finite number, got 'x'"):
        mc.Tolerances(coulomb="x")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="SmoltTank.dt: expected a finite step > 0 s, got -0.001"):
        mc.SmoltTank(dt=-1e-3)
    with pytest.raises(ValueError, match="SmoltTank.integrator: expected one of"):
        mc.SmoltTank(integrator="euler")
    with pytest.raises(RuntimeError, match="expected the nominal arm in fresh water"):
        mc.run(mc.SmoltTank(), 1, robot=bravo7.Robot.bravo7(), workers=1)
    with pytest.raises(TypeError, match="robot: expected a bravo7.Robot, got str"):
        mc.sample("bravo7", 1)  # type: ignore[arg-type]
    # A partial of a module-level function ships to processes.
    out = mc.run(functools.partial(holding), 2, robot=robot, workers=2)
    assert out["g"].shape == (2, 6)


def test_the_module_docstring_example_runs():
    import doctest

    failures, tried = doctest.testmod(mc, verbose=False)
    assert tried > 0 and failures == 0


def test_the_rate_bound_is_clopper_pearsons_and_the_rule_of_three():
    """rate_upper_bound against scipy's beta quantile (the Clopper–Pearson bound's closed form),
    and the rule of three that the scenario's summary quotes."""
    beta = pytest.importorskip("scipy.stats").beta
    for seen, n in [(0, 1), (0, 8), (0, 200), (0, 1000), (1, 200), (3, 200), (7, 50), (199, 200), (2, 100_000)]:
        for confidence in (0.95, 0.99):
            expected = beta.ppf(confidence, seen + 1, n - seen)
            assert abs(mc.rate_upper_bound(seen, n, confidence) - expected) < 1e-9 * max(1.0, expected * 1e3), (seen, n, confidence)
    assert mc.rate_upper_bound(200, 200) == 1.0
    # No failure in 200 arms: below 1.5 % (3/200) at 95 %; in 1,000: 0.3 %.
    assert 0.0148 < mc.rate_upper_bound(0, 200) < 0.015 and abs(1000 * mc.rate_upper_bound(0, 1000) - 3) < 0.01


def test_the_quantile_interval_covers_the_quantile_whatever_the_distribution():
    binom = pytest.importorskip("scipy.stats").binom
    for n, q in [(200, 0.95), (200, 0.5), (1000, 0.05), (1000, 0.95), (8, 0.95), (71, 0.95), (72, 0.95)]:
        low, high = mc.quantile_interval(n, q)
        # The definition, by scipy's binomial CDF F (of the count of values below the quantile):
        # low is the last index with F(low) <= 2.5 %, high the first with F(high) >= 97.5 %.
        cdf = binom.cdf(np.arange(n), n, q)
        expected_low = np.nonzero(cdf <= 0.025)[0]
        expected_high = np.nonzero(cdf >= 0.975)[0]
        assert low == (expected_low[-1] if len(expected_low) else None), (n, q)
        assert high == (expected_high[0] if len(expected_high) else None), (n, q)
    # Above the 95th percentile 71 arms say nothing at 95 %, 72 do (0.95^72 < 2.5 %).
    assert mc.quantile_interval(71, 0.95)[1] is None and mc.quantile_interval(72, 0.95)[1] == 71
    # Coverage, drawn: 4,000 studies of 200 exponential values; the interval holds -ln(0.05) in
    # as many of them as its exact coverage F(high) - F(low) says (>= 95 %), to 4 standard deviations.
    low, high = mc.quantile_interval(200, 0.95)
    coverage = binom.cdf(high, 200, 0.95) - binom.cdf(low, 200, 0.95)
    values = np.sort(np.random.default_rng(5).exponential(size=(4000, 200)), axis=1)
    truth = -np.log(0.05)
    hit = ((values[:, low] <= truth) & (truth <= values[:, high])).mean()
    assert coverage >= 0.95 and abs(hit - coverage) < 4 * np.sqrt(coverage * (1 - coverage) / 4000), (hit, coverage)


def test_the_bounds_refuse_bad_input_by_name():
    cases = [
        (lambda: mc.rate_upper_bound(3, 2), ValueError, "seen: expected an integer from 0 to n = 2, got 3"),
        (lambda: mc.rate_upper_bound(-1, 2), ValueError, "seen: expected an integer from 0 to n = 2, got -1"),
        (lambda: mc.rate_upper_bound(0.5, 10), TypeError, "seen: expected an integer from 0 to n = 10, got 0.5 (float)"),
        (lambda: mc.rate_upper_bound(0, 0), ValueError, "n: expected an integer >= 1 (the number of sampled arms), got 0"),
        (lambda: mc.rate_upper_bound(0, 10, 1.0), ValueError, "confidence: expected a probability strictly between 0 and 1, got 1.0"),
        (lambda: mc.quantile_interval(10, 1.5), ValueError, "q: expected a quantile's level strictly between 0 and 1, got 1.5"),
        (lambda: mc.quantile_interval(True, 0.5), TypeError, "n: expected an integer >= 1 (the number of sampled arms), got True (bool)"),
        (lambda: mc.quantile_interval(10, 0.5, "0.9"), ValueError, "confidence: expected a probability strictly between 0 and 1, got '0.9'"),
    ]
    for call, error, message in cases:
        with pytest.raises(error) as e:
            call()
        assert message in str(e.value), str(e.value)


def test_the_monte_carlo_runs_the_smolt_tank_without_the_scenarios():
    """The task lives in bravo7._smolt_tank, below both: neither it nor montecarlo imports the
    scenarios (a floor above them), and a SmoltTank run loads none of them."""
    import ast
    import pathlib
    import subprocess
    import sys

    from bravo7 import _smolt_tank

    for module in (mc.__file__, _smolt_tank.__file__):
        tree = ast.parse(pathlib.Path(module).read_text())
        imported = [node.module or "" for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)]
        imported += [alias.name for node in ast.walk(tree) if isinstance(node, ast.Import) for alias in node.names]
        assert not [m for m in imported if "scenarios" in m], (module, imported)
    assert not [m for m in imported if "montecarlo" in m], imported  # _smolt_tank's
    code = (
        "import sys, bravo7; from bravo7 import montecarlo as mc; r = bravo7.Robot.bravo7(); r.set_medium('fresh_water'); "
        "out = mc.SmoltTank()(mc.sample(r, 1), r); "
        "print(sorted(m for m in sys.modules if m.startswith('bravo7.scenarios')), out['diverged'])"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[] False"
