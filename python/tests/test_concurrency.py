"""One Robot shared by many threads while another keeps changing its environment: no crash, no
deadlock, and every batch computed under a single environment (never a mix inside a batch)."""

import threading

import numpy as np
import pytest

import bravo7
from conftest import random_q

WORKERS = 8
ITERATIONS = 10  # batches per worker
STATES = 10_000  # more than two of the binding's 4096-row sequential chunks (and 39 threaded ones): a batch spans chunks
SWITCHES = 1_000_000  # upper bound on the environment changes (a few seconds)
JOIN_TIMEOUT = 120.0
PAYLOAD = dict(mass=0.8, com=[0.0, 0.0, 0.05], volume=3e-4)


def set_environment(robot, medium, payload):
    robot.set_medium(medium)
    if payload:
        robot.set_payload(**PAYLOAD)
    else:
        robot.clear_payload()


def test_batches_under_concurrent_environment_switches_each_see_one_environment():
    robot = bravo7.Robot.bravo7()
    rng = np.random.default_rng(11)
    q = random_q(robot, rng, STATES)
    qd = rng.uniform(-1, 1, q.shape)
    qdd = rng.uniform(-2, 2, q.shape)

    # The results under each environment the switching thread can leave the robot in.
    environments = [(m, p) for m in ("air", "fresh_water") for p in (False, True)]
    expected = {"rnea": [], "mass_matrix": []}
    for medium, payload in environments:
        set_environment(robot, medium, payload)
        expected["rnea"].append(robot.rnea(q, qd, qdd))
        expected["mass_matrix"].append(robot.mass_matrix(q))
    set_environment(robot, "air", False)
    fk = robot.fk(q)
    for kind, results in expected.items():
        for i in range(len(results)):
            for j in range(i):
                assert not np.array_equal(results[i], results[j]), f"{kind}: environments {i} and {j} agree; the test cannot tell them apart"

    calls = {
        "rnea": lambda: robot.rnea(q, qd, qdd),
        "mass_matrix": lambda: robot.mass_matrix(q),
        "fk": lambda: robot.fk(q),
    }
    failures = []
    seen = set()  # the environments the batches were computed under
    done = threading.Event()
    counts = {"switches": 0}

    def worker(index):
        try:
            for k in range(ITERATIONS):
                kind = ("rnea", "mass_matrix", "fk")[(index + k) % 3]
                result = calls[kind]()
                if kind == "fk":
                    if not np.array_equal(result, fk):
                        failures.append(f"worker {index}: fk changed with the environment")
                    continue
                matches = [i for i, r in enumerate(expected[kind]) if np.array_equal(result, r)]
                seen.update(matches)
                if len(matches) != 1:
                    closest = min(np.abs(result - r).max() for r in expected[kind])
                    failures.append(f"worker {index}, batch {k} ({kind}): matches {len(matches)} environments (closest differs by {closest:.3e})")
        except BaseException as e:  # noqa: BLE001 - PanicException included
            failures.append(f"worker {index}: {type(e).__module__}.{type(e).__qualname__}: {e}")

    def switcher():
        try:
            k = 0
            while not done.is_set() and k < SWITCHES:
                medium, payload = environments[k % len(environments)]
                if k % 2:
                    robot.set_medium(medium)
                else:
                    robot.set_payload(**PAYLOAD) if payload else robot.clear_payload()
                k += 1
            counts["switches"] = k
        except BaseException as e:  # noqa: BLE001
            failures.append(f"switcher: {type(e).__module__}.{type(e).__qualname__}: {e}")

    threads = [threading.Thread(target=worker, args=(i,), daemon=True) for i in range(WORKERS)]
    changer = threading.Thread(target=switcher, daemon=True)
    changer.start()
    for t in threads:
        t.start()
    for t in threads:
        t.join(JOIN_TIMEOUT)
    done.set()
    changer.join(JOIN_TIMEOUT)
    stuck = [t.name for t in threads + [changer] if t.is_alive()]
    assert not stuck, f"deadlock: {stuck} still running after {JOIN_TIMEOUT} s"
    assert not failures, f"{len(failures)} failures, e.g. {failures[:5]}"
    assert counts["switches"] > 0 and len(seen) >= 2, f"the environment did not change while the batches ran ({counts}, {seen})"


def test_single_calls_under_concurrent_environment_switches_each_see_one_environment():
    """The same with one state per call (the workspace lock path rather than the batch one)."""
    robot = bravo7.Robot.bravo7()
    q = np.array([-1.0, 0.5, 1.0, -0.5, 1.5, 0.0])
    qd, qdd = np.full(6, 0.3), np.full(6, -0.2)
    environments = [(m, p) for m in ("air", "fresh_water") for p in (False, True)]
    expected = []
    for medium, payload in environments:
        set_environment(robot, medium, payload)
        expected.append(robot.rnea(q, qd, qdd))
    set_environment(robot, "air", False)
    failures = []
    done = threading.Event()

    def worker(index):
        try:
            for k in range(400):
                tau = robot.rnea(q, qd, qdd)
                if sum(np.array_equal(tau, e) for e in expected) != 1:
                    failures.append(f"worker {index}, call {k}: {tau}")
        except BaseException as e:  # noqa: BLE001
            failures.append(f"worker {index}: {type(e).__qualname__}: {e}")

    def switcher():
        k = 0
        while not done.is_set() and k < SWITCHES:
            set_environment(robot, *environments[k % len(environments)])
            k += 1

    threads = [threading.Thread(target=worker, args=(i,), daemon=True) for i in range(WORKERS)]
    changer = threading.Thread(target=switcher, daemon=True)
    changer.start()
    for t in threads:
        t.start()
    for t in threads:
        t.join(JOIN_TIMEOUT)
    done.set()
    changer.join(JOIN_TIMEOUT)
    assert not [t for t in threads + [changer] if t.is_alive()], "deadlock"
    assert not failures, f"{len(failures)} failures, e.g. {failures[:5]}"


BATCH_CALLS = {
    "fk": lambda r, q, v, a, **k: r.fk(q, **k),
    "fk_all": lambda r, q, v, a, **k: r.fk_all(q, **k),
    "jacobian": lambda r, q, v, a, **k: r.jacobian(q, **k),
    "jacobian_tool": lambda r, q, v, a, **k: r.jacobian(q, "tool", **k),
    "rnea": lambda r, q, v, a, **k: r.rnea(q, v, a, **k),
    "rnea_f_ext": lambda r, q, v, a, **k: r.rnea(q, v, a, np.ones(np.shape(q)[:-1] + (r.dof + 1, 6)), **k),
    "aba": lambda r, q, v, a, **k: r.aba(q, v, a, **k),
    "mass_matrix": lambda r, q, v, a, **k: r.mass_matrix(q, **k),
    "coriolis_matrix": lambda r, q, v, a, **k: r.coriolis_matrix(q, v, **k),
    "gravity_torque": lambda r, q, v, a, **k: r.gravity_torque(q, **k),
    "nonlinear_effects": lambda r, q, v, a, **k: r.nonlinear_effects(q, v, **k),
    "energy": lambda r, q, v, a, **k: np.stack(r.energy(q, v, **k)),
    "tool_acceleration_bias": lambda r, q, v, a, **k: r.tool_acceleration_bias(q, v, **k),
    "regressor": lambda r, q, v, a, **k: r.regressor(q, v, a, **k),
}


@pytest.mark.parametrize("call", BATCH_CALLS)
def test_threaded_batches_equal_the_sequential_ones_bit_for_bit(call):
    # 2 × 4096 + 123 states: more than one sequential chunk of 4096, not a whole number of the
    # threaded chunks of 256.
    robot = bravo7.Robot.bravo7_mk2()
    robot.set_medium("fresh_water", current=[0.2, 0.0, 0.1])
    rng = np.random.default_rng(17)
    n = 2 * 4096 + 123 if call != "regressor" else 600
    q = random_q(robot, rng, n)
    v, a = rng.uniform(-1, 1, (2, n, robot.dof))
    f = BATCH_CALLS[call]
    sequential = f(robot, q, v, a, threads=1)
    for threads in (2, 3, 0, None):
        np.testing.assert_array_equal(f(robot, q, v, a, threads=threads), sequential, err_msg=f"threads={threads}")
    # A single configuration takes threads too (and ignores it).
    np.testing.assert_array_equal(f(robot, q[:1], v[:1], a[:1], threads=3)[0] if call != "energy" else f(robot, q[:1], v[:1], a[:1], threads=3)[:, 0], sequential[0] if call != "energy" else sequential[:, 0])


def test_bad_threads_are_named():
    robot = bravo7.Robot.bravo7()
    q = np.zeros((3, 6))
    with pytest.raises(bravo7.InputTypeError, match="threads: expected a non-negative integer, got bool"):
        robot.fk(q, threads=True)
    with pytest.raises(bravo7.ArgumentError, match="threads: expected a non-negative integer below 2"):
        robot.rnea(q, q, q, threads=-1)
    with pytest.raises(bravo7.ArgumentError, match=r"threads: expected None \(automatic\), 0 \(all cores\) or at most 1024 threads, got 5000"):
        robot.mass_matrix(q, threads=5000)
    with pytest.raises(bravo7.InputTypeError, match="threads: expected a non-negative integer, got float"):
        robot.jacobian(q, threads=2.0)


OUT_CALLS = {k: v for k, v in BATCH_CALLS.items() if k not in ("energy", "regressor")}


@pytest.mark.parametrize("call", OUT_CALLS)
def test_out_receives_the_result_and_is_returned(call):
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    rng = np.random.default_rng(23)
    q = random_q(robot, rng, 5000)
    v, a = rng.uniform(-1, 1, (2, 5000, robot.dof))
    f = OUT_CALLS[call]
    for rows in (slice(None), 0):  # a batch, and one configuration
        expected = f(robot, q[rows], v[rows], a[rows])
        out = np.full(expected.shape, np.nan)
        got = f(robot, q[rows], v[rows], a[rows], out=out)
        assert got is out
        np.testing.assert_array_equal(out, expected)


def test_a_bad_out_is_named():
    robot = bravo7.Robot.bravo7()
    q = np.zeros((3, 6))
    with pytest.raises(bravo7.ShapeError, match=r"out: expected shape \(3, 4, 4\), got \(3, 4\)"):
        robot.fk(q, out=np.zeros((3, 4)))
    with pytest.raises(bravo7.InputTypeError, match="out: expected a float64 array, got an array of dtype float32"):
        robot.fk(q, out=np.zeros((3, 4, 4), dtype=np.float32))
    with pytest.raises(bravo7.InputTypeError, match="out: expected a NumPy float64 array, got list"):
        robot.gravity_torque(q, out=[[0.0] * 6] * 3)
    with pytest.raises(bravo7.ArgumentError, match="out: expected a C-contiguous array"):
        robot.gravity_torque(q, out=np.zeros((6, 3)).T)
    frozen = np.zeros((3, 6))
    frozen.setflags(write=False)
    with pytest.raises(bravo7.ArgumentError, match="out: expected a writeable array, got a read-only one"):
        robot.gravity_torque(q, out=frozen)
    # The result may not overwrite an input while it is read.
    with pytest.raises(bravo7.ArgumentError, match="out: must not share memory with one of the call's inputs"):
        robot.rnea(q, q, q, out=q)
    # Nothing was written where the call was refused.
    np.testing.assert_array_equal(q, 0.0)


def test_reading_an_array_that_a_running_call_writes_into_is_a_named_error():
    # One thread writes a long batch's result into Y; meanwhile Y is given to other calls as an
    # input. They must refuse it with a named error (not panic, not read half-written values).
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    n = 1_000_000  # ~1 s of aba on one thread
    q = np.full((n, 6), 0.2)
    y = np.zeros((n, 6))
    writer = threading.Thread(target=lambda: robot.aba(q, q, q, threads=1, out=y))
    refused, other = 0, []
    writer.start()
    try:
        while writer.is_alive() and refused < 50:
            for call in (lambda: robot.fk(y[:5]), lambda: robot.gravity_torque(y[0]), lambda: robot.rnea(q[:5], y[:5], q[:5])):
                try:
                    call()
                except bravo7.ArgumentError as e:
                    assert "expected an array no other call is writing" in str(e), e
                    refused += 1
                except BaseException as e:  # noqa: BLE001 - anything else is the failure reported below
                    other.append(repr(e))
    finally:
        writer.join(JOIN_TIMEOUT)
    assert not other, other[:3]
    assert refused > 0, "no call overlapped the running batch"
    # Once the batch is done, the array is an ordinary input again.
    robot.fk(y[:5])
