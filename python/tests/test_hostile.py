"""Hostile input: what bravo7 must do with every kind of bad argument.

The rules these tests encode:

- every input is validated where it enters; a bad one raises a bravo7 exception (a subclass of
  ``bravo7.Bravo7Error``) whose message names the Python argument (``qd``, not ``v``) — never a
  PanicException, a SystemError, a MemoryError, a crash, or a TypeError that does not name the
  argument;
- bad options, names and ranges (unknown frame / integrator / medium names, negative or zero counts,
  tolerances that are inf, NaN or <= 0, out-of-range indices, durations that would give too many
  samples) raise ``bravo7.ArgumentError``;
- every result is finite, or the call raises; an unreachable or ill-posed request is reported as
  such, never answered with a stale or false result;
- sizes are bounded by documented limits, checked before anything is allocated, and long calls
  answer Ctrl-C.

Calls that can crash or hang the interpreter run in a subprocess (with a timeout and a capped
address space) so that a segfault or a hang fails the test instead of killing pytest.
"""

import json
import math
import os
import pathlib
import pickle
import re
import resource
import select
import signal
import subprocess
import sys
import textwrap
import time
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bravo7
import bravo7.reach

# ---- helpers --------------------------------------------------------------------------------------

BASE = bravo7.Bravo7Error
#: Marker for "bravo7.ArgumentError" (resolved when checked: the class does not exist in every build).
ARG = "ArgumentError"

ROBOT = bravo7.Robot.bravo7()
DOF = ROBOT.dof
Q = np.array([-1.0, 0.5, 1.0, -0.5, 1.5, 0.0])
QD = np.full(DOF, 0.1)
QDD = np.zeros(DOF)
TAU = ROBOT.gravity_torque(Q)
READING = ROBOT.q_to_encoder(Q)
TARGET = ROBOT.fk(Q)
FAR = np.eye(4)
FAR[:3, 3] = [1.5, 0.2, 0.1]  # 1.5 m out: beyond the arm's reach

# Derandomized: the same examples on every run (a failure reproduces, a pass stays a pass).
SWEEP = settings(max_examples=150, deadline=None, database=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
SMALL_SWEEP = settings(max_examples=100, deadline=None, database=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])


def named(message, name):
    """Whether ``message`` names argument ``name`` as a word (``q`` is not found in ``q0`` or ``qd``)."""
    return re.search(rf"(?<![\w]){re.escape(name)}(?![\w])", message) is not None


def error_text(e):
    """The message with its notes: PyO3 names a badly typed argument in a note ("while processing
    'x'") on Python >= 3.11, which every traceback prints under the message (before 3.11 it puts the
    name in the message itself)."""
    return "\n".join([str(e), *getattr(e, "__notes__", [])])


def describe(e):
    return f"{type(e).__module__}.{type(e).__qualname__}: {str(e)[:400]}"


def short(value):
    return repr(value)[:300]


def call(fn):
    """``("ok", result)`` or ``("error", exception)``; any exception, PanicException included, is caught."""
    try:
        return "ok", fn()
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as e:  # noqa: BLE001 - PanicException derives from BaseException
        return "error", e


def resolve(kinds):
    """Exception classes from a tuple that may hold the ``ARG`` marker."""
    out = []
    for k in kinds:
        if k == ARG:
            cls = getattr(bravo7, "ArgumentError", None)
            if cls is None:
                return None
            out.append(cls)
        else:
            out.append(k)
    return tuple(out)


def kind_names(kinds):
    return " or ".join(k if isinstance(k, str) else k.__name__ for k in kinds)


def check_error(e, name=None, kinds=(BASE,), typeerror_ok=False):
    """``e`` is a bravo7 error of one of ``kinds`` whose message names ``name``. With
    ``typeerror_ok``, a TypeError that names the argument is accepted too (wrong Python type of a
    scalar option)."""
    message = str(e)
    if typeerror_ok and type(e) is TypeError:
        assert name is None or named(error_text(e), name), f"the TypeError's message does not name {name!r}: {describe(e)}"
        return
    classes = resolve(kinds)
    if classes is None:
        pytest.fail(f"bravo7.ArgumentError does not exist (expected one naming {name!r}); the call raised {describe(e)}")
    assert isinstance(e, BASE), f"expected a bravo7 error ({kind_names(kinds)}) naming {name!r}, got {describe(e)}"
    assert isinstance(e, classes), f"expected {kind_names(kinds)} naming {name!r}, got {describe(e)}"
    if name is not None:
        assert named(message, name), f"the message does not name {name!r}: {describe(e)}"


def expect_error(fn, name=None, kinds=(BASE,), typeerror_ok=False, match=None):
    status, value = call(fn)
    if status == "ok":
        pytest.fail(f"expected {kind_names(kinds)} naming {name!r}, got a result: {short(value)}")
    check_error(value, name, kinds, typeerror_ok)
    if match is not None:
        assert re.search(match, str(value)), f"message does not match {match!r}: {describe(value)}"
    return value


def all_finite(value):
    if isinstance(value, tuple):
        return all(all_finite(v) for v in value)
    return bool(np.all(np.isfinite(np.asarray(value, dtype=float))))


def fmt_shape(shape):
    return f"({shape[0]},)" if len(shape) == 1 else "(" + ", ".join(map(str, shape)) + ")"


# ---- subprocesses ---------------------------------------------------------------------------------

PACKAGE_ROOT = str(pathlib.Path(bravo7.__file__).resolve().parents[1])
MEMORY_CAP = 4 << 30

PRELUDE = r'''
import json, sys, time
import numpy as np
import bravo7

def report(fn):
    start = time.monotonic()
    try:
        value = fn()
        out = {"outcome": "ok", "value": repr(value)[:300]}
        if isinstance(value, (list, dict, str, int, float)):
            out["data"] = value
    except BaseException as e:
        out = {"outcome": "error", "type": type(e).__module__ + "." + type(e).__qualname__,
               "classes": [c.__name__ for c in type(e).__mro__], "message": str(e)[:2000]}
    out["elapsed"] = time.monotonic() - start
    print("\nRESULT " + json.dumps(out), flush=True)
'''


def _limit_memory():
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_CAP, MEMORY_CAP))


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = PACKAGE_ROOT + os.pathsep + env.get("PYTHONPATH", "")
    env["RUST_BACKTRACE"] = "0"
    return env


def run_isolated(code, timeout, stdin=None):
    """Runs ``PRELUDE + code`` in a fresh interpreter (address space capped at 4 GiB); the code
    calls ``report(fn)`` once. Returns the reported dict; a timeout, a crash or a missing report
    fails the test with what was seen."""
    try:
        p = subprocess.run(
            [sys.executable, "-c", PRELUDE + textwrap.dedent(code)],
            input=stdin, capture_output=True, text=True, timeout=timeout, env=_env(), preexec_fn=_limit_memory,
        )
    except subprocess.TimeoutExpired as e:
        p, err = None, (e.stderr or b"")[-600:]
    if p is None:
        pytest.fail(f"no answer within {timeout} s (hang); stderr tail: {err!r}")
    if p.returncode < 0:
        pytest.fail(f"the interpreter crashed ({signal.Signals(-p.returncode).name}); stderr tail: {p.stderr[-800:]!r}")
    lines = [l for l in p.stdout.splitlines() if l.startswith("RESULT ")]
    if not lines:
        pytest.fail(f"no result (exit status {p.returncode}); stderr tail: {p.stderr[-800:]!r}")
    return json.loads(lines[-1][len("RESULT "):])


def check_isolated_error(out, name=None, kinds=("Bravo7Error",), match=None, within=None):
    """A subprocess report is an error of one of the class names ``kinds`` naming ``name``."""
    if out["outcome"] == "ok":
        pytest.fail(f"expected {' or '.join(kinds)} naming {name!r}, got a result: {out['value']}")
    seen = f"{out['type']}: {out['message'][:400]}"
    assert "Bravo7Error" in out["classes"], f"expected a bravo7 error, got {seen}"
    assert any(k in out["classes"] for k in kinds), f"expected {' or '.join(kinds)}, got {seen}"
    if name is not None:
        assert named(out["message"], name), f"the message does not name {name!r}: {seen}"
    if match is not None:
        assert re.search(match, out["message"]), f"message does not match {match!r}: {seen}"
    if within is not None:
        assert out["elapsed"] < within, f"took {out['elapsed']:.1f} s to refuse (expected < {within} s): {seen}"


# ==== crashes ======================================================================================


def test_deeply_nested_urdf_is_a_urdf_error_not_a_crash():
    out = run_isolated(
        """
        n = 20000
        xml = "<robot name='deep'>" + "<a>" * n + "</a>" * n + "</robot>"
        report(lambda: bravo7.Robot.from_urdf(xml))
        """,
        timeout=30,
    )
    check_isolated_error(out, kinds=("UrdfError",), within=5)


def test_deeply_nested_link_element_is_a_urdf_error_not_a_crash():
    out = run_isolated(
        """
        n = 20000
        xml = "<robot name='deep'><link name='a'>" + "<visual>" * n + "</visual>" * n + "</link></robot>"
        report(lambda: bravo7.Robot.from_urdf(xml))
        """,
        timeout=30,
    )
    check_isolated_error(out, kinds=("UrdfError",), within=5)


def _joint(name, parent, child, kind="revolute"):
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
    )


def _links(*names):
    return "".join(f'<link name="{n}"/>' for n in names)


CYCLIC_URDFS = {
    # Two links that are each other's child, below an isolated root.
    "two-link cycle, tip in it": (_links("a", "b", "c") + _joint("j1", "b", "c") + _joint("j2", "c", "b"), {"tip_link": "c"}),
    "two-link cycle, base in it": (_links("a", "b", "c") + _joint("j1", "b", "c") + _joint("j2", "c", "b"), {"base_link": "b"}),
    "two-link cycle, base and tip in it": (
        _links("a", "b", "c") + _joint("j1", "b", "c") + _joint("j2", "c", "b"),
        {"base_link": "b", "tip_link": "c"},
    ),
    "three-link cycle beside the chain": (
        _links("a", "b", "c", "d", "e") + _joint("j0", "a", "b") + _joint("j1", "c", "d") + _joint("j2", "d", "e") + _joint("j3", "e", "c"),
        {"tip_link": "d"},
    ),
    "cycle through the root": (_links("a", "b") + _joint("j1", "a", "b") + _joint("j2", "b", "a"), {}),
    "self-loop beside the chain": (_links("a", "b", "c") + _joint("j0", "a", "b") + _joint("j1", "c", "c"), {}),
    "self-loop beside the chain, tip on it": (_links("a", "b", "c") + _joint("j0", "a", "b") + _joint("j1", "c", "c"), {"tip_link": "c"}),
    "self-loop at the base": (_links("a", "b") + _joint("j0", "a", "b") + _joint("j1", "b", "b"), {"base_link": "b"}),
    "only a self-loop": (_links("a") + _joint("j1", "a", "a"), {}),
}


@pytest.mark.parametrize("case", list(CYCLIC_URDFS))
def test_urdf_with_a_cycle_or_self_loop_is_refused(case):
    body, kwargs = CYCLIC_URDFS[case]
    out = run_isolated(
        f"""
        xml = sys.stdin.read()
        report(lambda: bravo7.Robot.from_urdf(xml, **{kwargs!r}))
        """,
        timeout=10,
        stdin=f'<robot name="cyclic">{body}</robot>',
    )
    check_isolated_error(out, kinds=("UrdfError",), within=2)


def _chain_urdf(n, kind):
    links = "".join(f"<link name='l{i}'/>" for i in range(n + 1))
    joints = "".join(_joint(f"j{i}", f"l{i}", f"l{i + 1}", kind if i else "revolute") for i in range(n))
    return f"<robot name='long'>{links}{joints}</robot>"


def test_urdf_with_20000_joints_is_refused_quickly():
    out = run_isolated(
        """
        xml = sys.stdin.read()
        report(lambda: bravo7.Robot.from_urdf(xml))
        """,
        timeout=30,
        stdin=_chain_urdf(20000, "revolute"),
    )
    check_isolated_error(out, kinds=("UrdfError",), match="64|MAX_JOINTS", within=3)


def test_urdf_with_20000_fixed_joints_is_answered_quickly():
    out = run_isolated(
        """
        xml = sys.stdin.read()
        report(lambda: bravo7.Robot.from_urdf(xml))
        """,
        timeout=30,
        stdin=_chain_urdf(20000, "fixed"),
    )
    if out["outcome"] == "error":
        check_isolated_error(out, kinds=("UrdfError",))
    assert out["elapsed"] < 3, f"took {out['elapsed']:.1f} s"


def test_from_dh_with_20000_rows_is_a_clear_error():
    out = run_isolated(
        """
        n = 20000
        report(lambda: bravo7.Robot.from_dh(np.zeros(n), np.full(n, 0.1), np.zeros(n)))
        """,
        timeout=30,
    )
    check_isolated_error(out, match=r"\b(64|1024)\b", within=2)


@pytest.mark.parametrize("duration, dt", [(100.0, 1e-6), (1e300, 1e-300)])
def test_cartesian_line_with_too_many_samples_is_refused_up_front(duration, dt):
    out = run_isolated(
        f"""
        robot = bravo7.Robot.bravo7()
        q = np.array([-1.0, 0.5, 1.0, -0.5, 1.5, 0.0])
        goal = robot.fk(q)
        goal[:3, 3] += [0.01, 0.0, 0.0]
        report(lambda: robot.cartesian_line(q, goal, duration={duration!r}, dt={dt!r}))
        """,
        timeout=20,
    )
    check_isolated_error(out, kinds=(ARG,), match="sample", within=2)
    assert named(out["message"], "dt") or named(out["message"], "duration"), out["message"]


@pytest.mark.parametrize("t_end, dt", [(100.0, 1e-6), (1e300, 1e-300)])
def test_simulate_with_too_many_samples_is_refused_up_front(t_end, dt):
    out = run_isolated(
        f"""
        robot = bravo7.Robot.bravo7()
        q = np.array([-1.0, 0.5, 1.0, -0.5, 1.5, 0.0])
        report(lambda: robot.simulate(q, np.zeros(6), {t_end!r}, dt={dt!r}))
        """,
        timeout=20,
    )
    check_isolated_error(out, kinds=(ARG,), match="sample", within=2)
    assert named(out["message"], "dt") or named(out["message"], "t_end"), out["message"]


def test_too_large_a_batch_is_not_reported_as_an_input_type_error():
    """A batch too big to hold is refused with its size (before allocating), not as 'not an
    array-like' and not as a MemoryError."""
    out = run_isolated(
        """
        robot = bravo7.Robot.bravo7()
        q = np.broadcast_to(np.zeros(6), (10**12, 6))
        report(lambda: robot.fk(q))
        """,
        timeout=20,
    )
    check_isolated_error(out, name="q", within=2)
    assert "InputTypeError" not in out["classes"], out["message"]


def test_too_large_an_output_is_refused_before_allocating():
    out = run_isolated(
        """
        robot = bravo7.Robot.bravo7()
        q = np.broadcast_to(np.zeros(6), (2**55, 6))  # fk_all would need 2**65 bytes
        report(lambda: robot.fk_all(q))
        """,
        timeout=20,
    )
    check_isolated_error(out, name="q", within=2)
    assert "InputTypeError" not in out["classes"], out["message"]


# ==== panics: pickles ==============================================================================


class _Reduced:
    """Pickles as ``rebuild(*args)``: a way to make the pickle of a Robot with a tampered payload."""

    def __init__(self, rebuild, args):
        self.rebuild, self.args = rebuild, args

    def __reduce__(self):
        return self.rebuild, self.args


def tampered_loads(robot, payload=None, notes=None):
    """``pickle.loads`` of ``pickle.dumps(robot)`` with its bytes payload (and notes) replaced."""
    rebuild, (data, robot_notes) = robot.__reduce__()
    blob = pickle.dumps(_Reduced(rebuild, (data if payload is None else payload, robot_notes if notes is None else notes)))
    return pickle.loads(blob)


ONE_JOINT_URDF = '<robot name="one"><link name="a"/><link name="b"/>' + _joint("j", "a", "b") + "</robot>"


HEADER = b"bravo7-model/3\n"


def _varint(data, pos):
    """A postcard (LEB128) unsigned integer at ``pos``: (value, next position)."""
    value, shift = 0, 0
    while True:
        byte = data[pos]
        value |= (byte & 0x7F) << shift
        pos += 1
        if byte < 0x80:
            return value, pos
        shift += 7


def test_pickle_with_its_joint_list_emptied_is_refused():
    """The model's joints removed from the pickle (postcard: the name, then the joint count and the
    joints, each a name, a kind, a flag and four limits): a model of no joints is refused."""
    robot = bravo7.Robot.bravo7()
    data = robot.__reduce__()[1][0]
    assert data.startswith(HEADER), "pickle header changed"
    name_length, pos = _varint(data, len(HEADER))
    pos += name_length
    joints, start = _varint(data, pos)
    assert joints == robot.dof, "pickle layout changed"
    pos = start
    for _ in range(joints):
        length, pos = _varint(data, pos)
        pos += length
        _, pos = _varint(data, pos)  # kind
        pos += 1 + 32  # continuous, limits
    emptied = data[: start - 1] + b"\x00" + data[pos:]
    expect_error(lambda: tampered_loads(robot, emptied), kinds=(bravo7.ModelError,))


def test_pickle_truncated_anywhere_is_refused():
    robot = bravo7.Robot.from_urdf(ONE_JOINT_URDF)
    data = robot.__reduce__()[1][0]
    for n in range(len(data)):
        expect_error(lambda: tampered_loads(robot, data[:n]), kinds=(bravo7.ModelError,))


def test_tampered_pickles_never_panic_nor_give_non_finite_results():
    """Seeded corruption of a Robot pickle (every prefix, every byte inverted, random multi-byte
    changes): each either is refused with a bravo7 error or loads a model whose calls at a nominal
    state return finite values or raise bravo7 errors. Runs in a subprocess (a crash fails it)."""
    out = run_isolated(
        r"""
        import random
        robot = bravo7.Robot.bravo7()
        rebuild, (data, notes) = robot.__reduce__()
        q, qd = np.array([-1.0, 0.5, 1.0, -0.5, 1.5, 0.0]), np.full(6, 0.1)
        problems = []

        def exercise(label, payload):
            try:
                model = rebuild(payload, notes)
            except bravo7.Bravo7Error:
                return
            except BaseException as e:
                problems.append(f"{label}: loading raised {type(e).__name__}: {str(e)[:120]}")
                return
            n = model.dof
            x, v = np.resize(q, n), np.resize(qd, n)
            calls = {
                "fk": lambda: model.fk(x), "jacobian": lambda: model.jacobian(x),
                "mass_matrix": lambda: model.mass_matrix(x), "rnea": lambda: model.rnea(x, v, 0 * x),
                "aba": lambda: model.aba(x, v, 0 * x), "gravity_torque": lambda: model.gravity_torque(x),
                "to_urdf": lambda: model.to_urdf(),
            }
            for name, fn in calls.items():
                try:
                    value = fn()
                except bravo7.Bravo7Error:
                    continue
                except BaseException as e:
                    problems.append(f"{label}: {name} raised {type(e).__name__}: {str(e)[:120]}")
                    continue
                if not isinstance(value, str) and not np.all(np.isfinite(value)):
                    problems.append(f"{label}: {name} returned non-finite values")

        for n in range(0, len(data), 7):
            exercise(f"prefix {n}", data[:n])
        for i in range(len(data)):
            b = bytearray(data); b[i] ^= 0xFF
            exercise(f"byte {i} inverted", bytes(b))
        rng = random.Random(1)
        for trial in range(2400):
            b = bytearray(data)
            for _ in range(rng.randint(1, 4)):
                b[rng.randrange(len(b))] = rng.randrange(256)
            if rng.random() < 0.3:
                b = b[:rng.randrange(len(b))]
            exercise(f"random change {trial}", bytes(b))
        report(lambda: problems)
        """,
        timeout=120,
    )
    assert out["outcome"] == "ok", out
    problems = out["data"]
    assert not problems, f"{len(problems)} problems, e.g. {problems[:6]}"


@pytest.mark.parametrize("wrap", [bytearray, memoryview], ids=["bytearray", "memoryview"])
def test_pickle_payload_as_bytearray_or_memoryview_works_or_is_a_named_error(wrap):
    """``pickle.loads`` of a stream whose payload is a bytearray, and the rebuilding function
    called with a bytearray or a memoryview (which cannot itself be pickled)."""
    robot = bravo7.Robot.bravo7()
    rebuild, (data, notes) = robot.__reduce__()
    if wrap is bytearray:
        status, value = call(lambda: tampered_loads(robot, bytearray(data)))
        if status == "ok":
            assert value == robot
        else:
            check_error(value, "data")
    status, value = call(lambda: rebuild(wrap(data), notes))
    if status == "ok":
        assert value == robot
    else:
        check_error(value, "data")


@pytest.mark.parametrize("notes, ok", [(["a note"], True), ("not a list", False), ([1, 2], False), (None, False)])
def test_pickle_notes_of_the_wrong_type_are_a_named_error(notes, ok):
    robot = bravo7.Robot.bravo7()
    rebuild, (data, _) = robot.__reduce__()
    status, value = call(lambda: rebuild(data, notes))
    if status == "ok":
        assert ok, f"notes={notes!r} accepted: {value!r}"
        assert value.import_notes == notes
    else:
        assert not ok, describe(value)
        check_error(value, "notes", kinds=(bravo7.InputTypeError, ARG), typeerror_ok=True)


# ==== hangs ========================================================================================


def test_ik_with_a_billion_restarts_is_refused_or_bounded():
    out = run_isolated(
        """
        robot = bravo7.Robot.bravo7()
        far = np.eye(4); far[:3, 3] = [1.5, 0.2, 0.1]
        report(lambda: robot.ik(far, max_restarts=10**9))
        """,
        timeout=20,
    )
    if out["outcome"] == "error":
        check_isolated_error(out, name="max_restarts", kinds=(ARG,))


def test_ik_all_with_a_hundred_million_attempts_is_refused_or_bounded():
    out = run_isolated(
        """
        robot = bravo7.Robot.bravo7()
        far = np.eye(4); far[:3, 3] = [1.5, 0.2, 0.1]
        report(lambda: robot.ik_all(far, attempts=10**8))
        """,
        timeout=20,
    )
    if out["outcome"] == "error":
        check_isolated_error(out, name="attempts", kinds=(ARG,))


def test_ik_with_huge_candidates_and_restarts_is_refused_or_bounded():
    out = run_isolated(
        """
        robot = bravo7.Robot.bravo7()
        target = robot.fk(np.array([-1.0, 0.5, 1.0, -0.5, 1.5, 0.0]))
        report(lambda: robot.ik(target, q0=np.zeros(6), candidates=10**9, max_restarts=10**9))
        """,
        timeout=20,
    )
    if out["outcome"] == "error":
        assert "ArgumentError" in out["classes"], out
        assert named(out["message"], "candidates") or named(out["message"], "max_restarts"), out["message"]


LONG_CALLS = {
    "ik_batch": """
        far = np.eye(4); far[:3, 3] = [1.5, 0.2, 0.1]
        robot.ik_batch(np.repeat(far[None], 50000, axis=0), threads=1)
    """,
    "simulate": """
        robot.simulate(np.zeros(6), np.zeros(6), 2000.0, controller=bravo7.PDGravity(kp=20.0, kd=2.0, reference=np.zeros(6)), joint_limits="ignore")
    """,
    "cartesian_line": """
        start = robot.mid_range if hasattr(robot, "mid_range") else (np.maximum(robot.lower, -np.pi) + np.minimum(robot.upper, np.pi)) / 2
        goal = robot.fk(start); goal[:3, 3] += [0.0, 0.0, 0.01]
        robot.cartesian_line(start, goal, 150.0, dt=2e-4)
    """,
    "fk batch": """
        robot.fk(np.zeros((2_000_000, 6)) + 0.1, threads=1)
        robot.fk(np.zeros((2_000_000, 6)) + 0.2, threads=1)
        robot.fk(np.zeros((2_000_000, 6)) + 0.3, threads=1)
        robot.fk(np.zeros((2_000_000, 6)) + 0.4, threads=1)
    """,
    # The trajectory optimiser, asked between iterations (each ~1 s here: 20,000 periods).
    "optimize_motion": """
        robot.set_medium("fresh_water")
        robot.optimize_motion(robot.home, robot.home + 0.3, 40.0, dt=2e-3)
    """,
    # One call of several seconds on every core (the workers run while the calling thread watches).
    "aba batch on every core": """
        robot.set_medium("fresh_water")
        q = np.zeros((4_000_000, 6)) + 0.1
        robot.aba(q, q, q, threads=0)
    """,
}


@pytest.mark.parametrize("call_name", sorted(LONG_CALLS))
def test_a_long_call_answers_ctrl_c(call_name):
    """SIGINT during a long (legal) call ends the process with KeyboardInterrupt within 5 s."""
    code = PRELUDE + textwrap.dedent(
        """
        robot = bravo7.Robot.bravo7()
        print("started", flush=True)
        """
    ) + textwrap.dedent(LONG_CALLS[call_name]) + 'print("finished", flush=True)\n'
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env(), preexec_fn=_limit_memory)
    try:
        ready, _, _ = select.select([p.stdout], [], [], 30)
        assert ready and p.stdout.readline().strip() == "started", "the child did not start"
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        try:
            out, err = p.communicate(timeout=5)
        except subprocess.TimeoutExpired:
            pytest.fail(f"still running 5 s after SIGINT: {call_name} does not answer Ctrl-C")
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert "finished" not in out, f"{call_name} ran to completion instead of being interrupted"
    assert p.returncode != 0 and "KeyboardInterrupt" in err, f"exit status {p.returncode}, stderr tail {err[-500:]!r}"


# ==== lies =========================================================================================


def rotation_angle(r):
    return float(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))


@pytest.mark.parametrize("distance", [1.5, 1e3, 1e100, 1e160, 1e200, 1e300])
def test_unreachable_ik_reports_its_own_answer_not_the_previous_one(distance):
    robot = bravo7.Robot.bravo7()
    good = robot.ik(TARGET)
    assert good.converged
    far = np.eye(4)
    far[:3, 3] = [distance, 0.0, 0.0]
    status, res = call(lambda: robot.ik(far, max_restarts=5))
    if status == "error":
        check_error(res, "target")
        return
    assert not res.converged
    assert not np.array_equal(res.q, good.q), "returned the previous call's solution"
    assert np.all(np.isfinite(res.q)) and np.all(res.q >= robot.lower) and np.all(res.q <= robot.upper)
    assert math.isfinite(res.pos_err) and math.isfinite(res.rot_err), res
    reached = robot.fk(res.q)
    assert res.pos_err == pytest.approx(np.linalg.norm(reached[:3, 3] - far[:3, 3]), rel=1e-9)
    assert res.rot_err == pytest.approx(rotation_angle(reached[:3, :3]), rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("distance", [1.5, 1e200])
def test_unreachable_ik_batch_reports_the_errors_of_the_returned_q(distance):
    robot = bravo7.Robot.bravo7()
    far = np.eye(4)
    far[:3, 3] = [distance, 0.0, 0.0]
    status, value = call(lambda: robot.ik_batch(far[None], max_restarts=5))
    if status == "error":
        check_error(value, "targets")
        return
    q, ok, pos, rot = value
    assert not ok[0]
    assert np.all(np.isfinite(pos)) and np.all(np.isfinite(rot)), (pos, rot)
    reached = robot.fk(q[0])
    assert pos[0] == pytest.approx(np.linalg.norm(reached[:3, 3] - far[:3, 3]), rel=1e-9)
    assert rot[0] == pytest.approx(rotation_angle(reached[:3, :3]), rel=1e-6, abs=1e-9)


def test_ik_mask_of_no_axes_is_refused_not_converged():
    expect_error(lambda: ROBOT.ik(TARGET, mask=[False] * 6), "mask", kinds=(ARG,))


# Options that are not allowed: (call, the argument named, allowed classes).
BAD_OPTIONS = {
    "ik position_tolerance=inf": (lambda: ROBOT.ik(FAR, position_tolerance=math.inf), "position_tolerance", (ARG,)),
    "ik position_tolerance=nan": (lambda: ROBOT.ik(TARGET, position_tolerance=math.nan), "position_tolerance", (ARG,)),
    "ik position_tolerance=0": (lambda: ROBOT.ik(TARGET, position_tolerance=0.0), "position_tolerance", (ARG,)),
    "ik position_tolerance=-1": (lambda: ROBOT.ik(TARGET, position_tolerance=-1.0), "position_tolerance", (ARG,)),
    "ik orientation_tolerance=inf": (lambda: ROBOT.ik(TARGET, orientation_tolerance=math.inf), "orientation_tolerance", (ARG,)),
    "ik orientation_tolerance=nan": (lambda: ROBOT.ik(TARGET, orientation_tolerance=math.nan), "orientation_tolerance", (ARG,)),
    "ik orientation_tolerance=-0.0": (lambda: ROBOT.ik(TARGET, orientation_tolerance=-0.0), "orientation_tolerance", (ARG,)),
    "ik max_restarts=-1": (lambda: ROBOT.ik(TARGET, max_restarts=-1), "max_restarts", (ARG,)),
    "ik max_restarts=2**70": (lambda: ROBOT.ik(TARGET, max_restarts=2**70), "max_restarts", (ARG,)),
    "ik max_iterations=-1": (lambda: ROBOT.ik(TARGET, max_iterations=-1), "max_iterations", (ARG,)),
    "ik candidates=0": (lambda: ROBOT.ik(TARGET, candidates=0), "candidates", (ARG,)),
    "ik candidates=-1": (lambda: ROBOT.ik(TARGET, candidates=-1), "candidates", (ARG,)),
    "ik_batch threads=-1": (lambda: ROBOT.ik_batch(TARGET[None], threads=-1), "threads", (ARG,)),
    "ik_batch position_tolerance=nan": (lambda: ROBOT.ik_batch(TARGET[None], position_tolerance=math.nan), "position_tolerance", (ARG,)),
    "ik_all min_distance=-1": (lambda: ROBOT.ik_all(TARGET, attempts=3, min_distance=-1.0), "min_distance", (ARG,)),
    "ik_all min_distance=nan": (lambda: ROBOT.ik_all(TARGET, attempts=3, min_distance=math.nan), "min_distance", (ARG,)),
    "ik_all attempts=0": (lambda: ROBOT.ik_all(TARGET, attempts=0), "attempts", (ARG,)),
    "ik_all attempts=-1": (lambda: ROBOT.ik_all(TARGET, attempts=-1), "attempts", (ARG,)),
    "ik weights=-1": (lambda: ROBOT.ik(TARGET, weights=[-1.0] * 6), "weights", (ARG, bravo7.ModelError)),
    "jacobian frame='base'": (lambda: ROBOT.jacobian(Q, frame="base"), "frame", (ARG,)),
    "frame_pose i=9": (lambda: ROBOT.frame_pose(Q, 9), "i", (ARG,)),
    "frame_pose i=-1": (lambda: ROBOT.frame_pose(Q, -1), "i", (ARG,)),
    "set_hydrodynamics index=99": (lambda: ROBOT.copy().set_hydrodynamics(99, length=0.1), "index", (ARG,)),
    "set_hydrodynamics index=-1": (lambda: ROBOT.copy().set_hydrodynamics(-1, length=0.1), "index", (ARG,)),
    "set_medium 'oil'": (lambda: ROBOT.copy().set_medium("oil"), "medium", (ARG,)),
    "set_medium name and density": (lambda: ROBOT.copy().set_medium("air", density=1.0), "density", (ARG,)),
    "set_medium density=-1": (lambda: ROBOT.copy().set_medium(density=-1.0), "density", (ARG, bravo7.ModelError)),
    "set_payload mass=-1": (lambda: ROBOT.copy().set_payload(-1.0), "mass", (ARG, bravo7.ModelError)),
    "preset 'bravo9'": (lambda: bravo7.Robot.preset("bravo9"), "name", (ARG,)),
    "from_dh convention='craig'": (lambda: bravo7.Robot.from_dh([0], [1], [0], convention="craig"), "convention", (ARG,)),
    "from_dh joint_types='X'": (lambda: bravo7.Robot.from_dh([0], [1], [0], joint_types="X"), "joint_types", (ARG,)),
    "simulate integrator='x'": (lambda: ROBOT.simulate(Q, QDD, 0.01, integrator="x"), "integrator", (ARG,)),
    "simulate joint_limits='x'": (lambda: ROBOT.simulate(Q, QDD, 0.01, joint_limits="x"), "joint_limits", (ARG,)),
    "simulate dt=0": (lambda: ROBOT.simulate(Q, QDD, 0.01, dt=0.0), "dt", (ARG,)),
    "simulate dt=nan": (lambda: ROBOT.simulate(Q, QDD, 0.01, dt=math.nan), "dt", (ARG,)),
    "simulate t_end=-1": (lambda: ROBOT.simulate(Q, QDD, -1.0), "t_end", (ARG,)),
    "simulate t_end=inf": (lambda: ROBOT.simulate(Q, QDD, math.inf), "t_end", (ARG,)),
    "simulate rtol=-1": (lambda: ROBOT.simulate(Q, QDD, 0.01, integrator="dormand_prince", rtol=-1.0), "rtol", (ARG,)),
    "simulate atol=nan": (lambda: ROBOT.simulate(Q, QDD, 0.01, integrator="dormand_prince", atol=math.nan), "atol", (ARG,)),
    "simulate max_speed=nan": (lambda: ROBOT.simulate(Q, QDD, 0.01, max_speed=math.nan), "max_speed", (ARG,)),
    "cartesian_line duration=nan": (lambda: ROBOT.cartesian_line(Q, TARGET, math.nan), "duration", (ARG,)),
    "cartesian_line dt=0": (lambda: ROBOT.cartesian_line(Q, TARGET, 1.0, dt=0.0), "dt", (ARG,)),
    "cartesian_line min_singular_value=nan": (lambda: ROBOT.cartesian_line(Q, TARGET, 1.0, min_singular_value=math.nan), "min_singular_value", (ARG,)),
    "cartesian_line min_singular_value=-1": (lambda: ROBOT.cartesian_line(Q, TARGET, 1.0, min_singular_value=-1.0), "min_singular_value", (ARG,)),
    "cartesian_line position_tolerance=inf": (lambda: ROBOT.cartesian_line(Q, TARGET, 1.0, position_tolerance=math.inf), "position_tolerance", (ARG,)),
    "cartesian_line orientation_tolerance=0": (lambda: ROBOT.cartesian_line(Q, TARGET, 1.0, orientation_tolerance=0.0), "orientation_tolerance", (ARG,)),
    "Quintic duration=nan": (lambda: bravo7.Quintic(QDD, Q, math.nan), "duration", (ARG,)),
    "Quintic duration=-1": (lambda: bravo7.Quintic(QDD, Q, -1.0), "duration", (ARG,)),
    "Quintic.time_scaled speed_fraction=0": (lambda: bravo7.Quintic.time_scaled(ROBOT, QDD, Q, 0.0), "speed_fraction", (ARG,)),
    "Quintic.time_scaled speed_fraction=nan": (lambda: bravo7.Quintic.time_scaled(ROBOT, QDD, Q, math.nan), "speed_fraction", (ARG,)),
    "SampledPath dt=0": (lambda: bravo7.SampledPath(np.zeros((3, DOF)), 0.0), "dt", (ARG,)),
    "Quintic.sample(nan)": (lambda: bravo7.Quintic(QDD, Q, 1.0).sample(math.nan), "t", (ARG, bravo7.NonFiniteError)),
    "SampledPath.sample(nan)": (lambda: bravo7.SampledPath(np.zeros((3, DOF)), 0.1).sample(math.nan), "t", (ARG, bravo7.NonFiniteError)),
}


@pytest.mark.parametrize("case", list(BAD_OPTIONS))
def test_bad_option_is_refused_naming_it(case):
    fn, name, kinds = BAD_OPTIONS[case]
    expect_error(fn, name, kinds)


# Options of the wrong Python type: a bravo7 error or a TypeError, either naming the argument.
WRONG_TYPES = {
    "frame_pose i=1.5": (lambda: ROBOT.frame_pose(Q, 1.5), "i"),
    "frame_pose i='1'": (lambda: ROBOT.frame_pose(Q, "1"), "i"),
    "jacobian frame=None": (lambda: ROBOT.jacobian(Q, frame=None), "frame"),
    "ik position_tolerance='a'": (lambda: ROBOT.ik(TARGET, position_tolerance="a"), "position_tolerance"),
    "ik max_restarts=1.5": (lambda: ROBOT.ik(TARGET, max_restarts=1.5), "max_restarts"),
    "ik mask='abcdef'": (lambda: ROBOT.ik(TARGET, mask="abcdef"), "mask"),
    "ik seed=None": (lambda: ROBOT.ik(TARGET, seed=None), "seed"),
    "preset None": (lambda: bravo7.Robot.preset(None), "name"),
    "from_urdf 5": (lambda: bravo7.Robot.from_urdf(5), "source"),
    "set_payload mass='heavy'": (lambda: ROBOT.copy().set_payload("heavy"), "mass"),
    "set_medium medium=5": (lambda: ROBOT.copy().set_medium(5), "medium"),
    "simulate t_end='1'": (lambda: ROBOT.simulate(Q, QDD, "1"), "t_end"),
}


@pytest.mark.parametrize("case", list(WRONG_TYPES))
def test_option_of_the_wrong_type_is_refused_naming_it(case):
    fn, name = WRONG_TYPES[case]
    expect_error(fn, name, kinds=(bravo7.InputTypeError, ARG), typeerror_ok=True)


# Every real-number keyword of the API, given a string: an InputTypeError whose own message (not
# only a note PyO3 attaches) names the argument.
REAL_ARGUMENTS = {
    "set_medium density": lambda x: ROBOT.copy().set_medium(density=x),
    "set_payload mass": lambda x: ROBOT.copy().set_payload(x),
    "set_payload volume": lambda x: ROBOT.copy().set_payload(1.0, volume=x),
    "set_hydrodynamics length": lambda x: ROBOT.copy().set_hydrodynamics(1, length=x, radius=0.05),
    "set_hydrodynamics radius": lambda x: ROBOT.copy().set_hydrodynamics(1, length=0.1, radius=x),
    "set_hydrodynamics drag_normal": lambda x: ROBOT.copy().set_hydrodynamics(1, length=0.1, radius=0.05, drag_normal=x),
    "set_hydrodynamics drag_axial": lambda x: ROBOT.copy().set_hydrodynamics(1, length=0.1, radius=0.05, drag_axial=x),
    "set_hydrodynamics drag_linear": lambda x: ROBOT.copy().set_hydrodynamics(1, length=0.1, radius=0.05, drag_linear=x),
    "set_hydrodynamics added_mass": lambda x: ROBOT.copy().set_hydrodynamics(1, length=0.1, radius=0.05, added_mass=x),
    "ik position_tolerance": lambda x: ROBOT.ik(TARGET, position_tolerance=x),
    "ik orientation_tolerance": lambda x: ROBOT.ik(TARGET, orientation_tolerance=x),
    "ik_batch position_tolerance": lambda x: ROBOT.ik_batch(TARGET[None], position_tolerance=x),
    "ik_batch orientation_tolerance": lambda x: ROBOT.ik_batch(TARGET[None], orientation_tolerance=x),
    "ik_all min_distance": lambda x: ROBOT.ik_all(TARGET, min_distance=x),
    "ik_all position_tolerance": lambda x: ROBOT.ik_all(TARGET, position_tolerance=x),
    "ik_all orientation_tolerance": lambda x: ROBOT.ik_all(TARGET, orientation_tolerance=x),
    "simulate t_end": lambda x: ROBOT.simulate(Q, QDD, x),
    "simulate dt": lambda x: ROBOT.simulate(Q, QDD, 0.01, dt=x),
    "simulate rtol": lambda x: ROBOT.simulate(Q, QDD, 0.01, rtol=x),
    "simulate atol": lambda x: ROBOT.simulate(Q, QDD, 0.01, atol=x),
    "simulate max_speed": lambda x: ROBOT.simulate(Q, QDD, 0.01, max_speed=x),
    "cartesian_line duration": lambda x: ROBOT.cartesian_line(Q, TARGET, x),
    "cartesian_line dt": lambda x: ROBOT.cartesian_line(Q, TARGET, 1.0, dt=x),
    "cartesian_line min_singular_value": lambda x: ROBOT.cartesian_line(Q, TARGET, 1.0, min_singular_value=x),
    "cartesian_line position_tolerance": lambda x: ROBOT.cartesian_line(Q, TARGET, 1.0, position_tolerance=x),
    "cartesian_line orientation_tolerance": lambda x: ROBOT.cartesian_line(Q, TARGET, 1.0, orientation_tolerance=x),
    "Quintic.sample t": lambda x: bravo7.Quintic(QDD, Q, 1.0).sample(x),
    "SampledPath.sample t": lambda x: bravo7.SampledPath(np.zeros((3, DOF)), 0.1).sample(x),
    "VirtualArm jaw_stroke": lambda x: bravo7.reach.VirtualArm(ROBOT, udp=None, jaw_stroke=x),
}


@pytest.mark.parametrize("case", list(REAL_ARGUMENTS))
@pytest.mark.parametrize("value", ["fast", [1.0]])
def test_real_argument_of_the_wrong_type_is_an_input_type_error_naming_it(case, value):
    name = case.split(" ")[1]
    error = expect_error(lambda: REAL_ARGUMENTS[case](value), name, kinds=(bravo7.InputTypeError,))
    assert "real number" in str(error), describe(error)


# Finite but overflowing inputs: a finite result, or NonFiniteError / ArgumentError naming the argument.
OVERFLOWS = {
    "rnea qd=1e300": (lambda r: r.rnea(Q, np.full(DOF, 1e300), QDD), "qd"),
    "rnea qd=1e200": (lambda r: r.rnea(Q, np.full(DOF, 1e200), QDD), "qd"),
    "rnea qdd=1e308": (lambda r: r.rnea(Q, QD, np.full(DOF, 1e308)), "qdd"),
    "rnea batch qd=1e300": (lambda r: r.rnea(np.tile(Q, (2, 1)), np.full((2, DOF), 1e300), np.zeros((2, DOF))), "qd"),
    "rnea f_ext=1e308": (lambda r: r.rnea(Q, QD, QDD, f_ext=np.full((DOF + 1, 6), 1e308)), "f_ext"),
    "aba qd=1e300": (lambda r: r.aba(Q, np.full(DOF, 1e300), TAU), "qd"),
    "aba tau=1e308": (lambda r: r.aba(Q, QD, np.full(DOF, 1e308)), "tau"),
    "nonlinear_effects qd=1e300": (lambda r: r.nonlinear_effects(Q, np.full(DOF, 1e300)), "qd"),
    "coriolis_matrix qd=1e300": (lambda r: r.coriolis_matrix(Q, np.full(DOF, 1e300)), "qd"),
    "energy qd=1e300": (lambda r: r.energy(Q, np.full(DOF, 1e300)), "qd"),
    "tool_acceleration_bias qd=1e300": (lambda r: r.tool_acceleration_bias(Q, np.full(DOF, 1e300)), "qd"),
    "q_to_encoder q=1.7e308": (lambda r: r.q_to_encoder(np.full(DOF, 1.7976931348623157e308)), "q"),
    "encoder_to_q reading=-1.7e308": (lambda r: r.encoder_to_q(np.full(DOF, -1.7976931348623157e308)), "reading"),
}


@pytest.mark.parametrize("case", list(OVERFLOWS))
def test_overflowing_input_raises_naming_it_instead_of_returning_nan(case):
    fn, name = OVERFLOWS[case]
    status, value = call(lambda: fn(bravo7.Robot.bravo7()))
    if status == "ok":
        assert all_finite(value), f"returned non-finite values: {short(value)}"
    else:
        check_error(value, name, kinds=(bravo7.NonFiniteError, ARG))


def _nominal_dynamics(robot):
    return {
        "rnea": robot.rnea(Q, QD, QDD),
        "aba": robot.aba(Q, QD, TAU),
        "mass_matrix": robot.mass_matrix(Q),
        "gravity_torque": robot.gravity_torque(Q),
        "energy": robot.energy(Q, QD),
    }


ENVIRONMENT_OVERFLOWS = {
    "payload mass=1e308": (lambda r: r.set_payload(1e308), "mass"),
    "payload com=1e200": (lambda r: r.set_payload(1.0, com=[1e200, 0.0, 0.0]), "com"),
    "current=1e200 m/s": (lambda r: r.set_medium("fresh_water", current=[1e200, 0.0, 0.0]), "current"),
    "gravity=1e308": (lambda r: r.set_medium(gravity=[1e308, 1e308, 0.0]), "gravity"),
    "friction=1e308": (lambda r: r.set_friction(np.full(DOF, 1e308), np.full(DOF, 1e308)), ("coulomb", "viscous")),
}


@pytest.mark.parametrize("case", list(ENVIRONMENT_OVERFLOWS))
def test_overflowing_environment_raises_naming_it_instead_of_giving_nan_torques(case):
    setter, names = ENVIRONMENT_OVERFLOWS[case]
    names = names if isinstance(names, tuple) else (names,)
    robot = bravo7.Robot.bravo7()
    status, value = call(lambda: setter(robot))
    if status == "error":
        check_error(value, kinds=(bravo7.NonFiniteError, ARG, bravo7.ModelError))
        assert any(named(str(value), n) for n in names), f"the message does not name {names}: {describe(value)}"
        return
    status, value = call(lambda: _nominal_dynamics(robot))
    if status == "error":
        check_error(value, kinds=(bravo7.NonFiniteError, ARG, bravo7.ModelError))
        assert any(named(str(value), n) for n in names), f"the message does not name {names}: {describe(value)}"
    else:
        bad = [k for k, v in value.items() if not all_finite(v)]
        assert not bad, f"accepted, then gave non-finite {bad}: {short(value)}"


def _massless():
    return bravo7.Robot.from_dh([0.0, 0.0], [0.5, 0.4], [0.0, 0.0])


def _check_model_blamed(e):
    """An error about the model (no mass), not about the caller's state arrays."""
    check_error(e)
    assert not isinstance(e, (bravo7.NonFiniteError, bravo7.ShapeError, bravo7.InputTypeError)), describe(e)
    assert not named(str(e), "v") and not named(str(e), "qd0") and not named(str(e), "q0"), describe(e)


@pytest.mark.parametrize("method", ["aba", "forward_dynamics"])
def test_forward_dynamics_of_a_massless_model_is_a_clear_error_not_nan(method):
    status, value = call(lambda: getattr(_massless(), method)([0.0, 0.0], [0.0, 0.0], [1.0, 1.0]))
    if status == "ok":
        pytest.fail(f"returned {short(value)} for a model without mass")
    _check_model_blamed(value)


def test_simulating_a_massless_model_does_not_blame_v():
    status, value = call(lambda: _massless().simulate([0.0, 0.0], [0.0, 0.0], 0.01))
    if status == "ok":
        pytest.fail(f"simulated a model without mass: q[-1] = {value.q[-1]}")
    _check_model_blamed(value)


NAMED_STATE_ERRORS = [
    ("rnea", lambda bad: ROBOT.rnea(Q, bad, QDD), "qd"),
    ("rnea", lambda bad: ROBOT.rnea(Q, QD, bad), "qdd"),
    ("aba", lambda bad: ROBOT.aba(Q, bad, TAU), "qd"),
    ("coriolis_matrix", lambda bad: ROBOT.coriolis_matrix(Q, bad), "qd"),
    ("nonlinear_effects", lambda bad: ROBOT.nonlinear_effects(Q, bad), "qd"),
    ("energy", lambda bad: ROBOT.energy(Q, bad), "qd"),
    ("tool_acceleration_bias", lambda bad: ROBOT.tool_acceleration_bias(Q, bad), "qd"),
]


@pytest.mark.parametrize("method, fn, name", NAMED_STATE_ERRORS, ids=[f"{m}-{n}" for m, _, n in NAMED_STATE_ERRORS])
def test_non_finite_state_names_the_python_argument(method, fn, name):
    bad = QD.copy()
    bad[2] = np.nan
    expect_error(lambda: fn(bad), name, kinds=(bravo7.NonFiniteError,), match=rf"{name}: element \[2\]")


def test_non_finite_batch_state_names_the_argument_and_the_element():
    qd = np.tile(QD, (3, 1))
    qd[1, 4] = np.inf
    expect_error(lambda: ROBOT.rnea(np.tile(Q, (3, 1)), qd, np.zeros((3, DOF))), "qd", kinds=(bravo7.NonFiniteError,), match=r"qd: element \[1, 4\]")


def test_mismatched_batches_name_the_arguments():
    err = expect_error(lambda: ROBOT.rnea(np.zeros((2, DOF)), np.zeros((3, DOF)), np.zeros((2, DOF))), "qd", kinds=(bravo7.ShapeError,))
    assert "(3, 6)" in str(err)


BAD_DTYPES = {
    "structured": lambda: np.zeros(DOF, dtype=[("a", "f8"), ("b", "f8")]),
    "datetime64": lambda: np.zeros(DOF, dtype="datetime64[s]"),
    "timedelta64": lambda: np.zeros(DOF, dtype="timedelta64[s]"),
    "complex": lambda: np.zeros(DOF, dtype=complex),
    "object": lambda: np.zeros(DOF).astype(object),
    "str": lambda: np.zeros(DOF).astype("U8"),
    "bytes": lambda: np.zeros(DOF).astype("S8"),
    "list of str": lambda: ["0"] * DOF,
    "list of bytes": lambda: [b"0"] * DOF,
}

DTYPE_CALLS = {
    "fk q": (lambda x: ROBOT.fk(x), "q"),
    "mass_matrix q": (lambda x: ROBOT.mass_matrix(x), "q"),
    "rnea q": (lambda x: ROBOT.rnea(x, QD, QDD), "q"),
    "rnea qd": (lambda x: ROBOT.rnea(Q, x, QDD), "qd"),
    "ik q0": (lambda x: ROBOT.ik(TARGET, q0=x), "q0"),
    "simulate q0": (lambda x: ROBOT.simulate(x, QDD, 0.01), "q0"),
    "set_armature armature": (lambda x: ROBOT.copy().set_armature(x), "armature"),
}


@pytest.mark.parametrize("call_name", list(DTYPE_CALLS))
@pytest.mark.parametrize("dtype", list(BAD_DTYPES))
def test_non_numeric_array_is_an_input_type_error_naming_the_argument(dtype, call_name):
    fn, name = DTYPE_CALLS[call_name]
    expect_error(lambda: fn(BAD_DTYPES[dtype]()), name, kinds=(bravo7.InputTypeError,))


@pytest.mark.parametrize("method", ["fk", "fk_all", "jacobian", "mass_matrix", "gravity_torque"])
@pytest.mark.parametrize(
    "scalar", [0.5, np.float64(0.5), np.array(0.5, dtype=np.float32), np.int64(1), 3], ids=["float", "np.float64", "0-d float32", "np.int64", "int"]
)
def test_scalar_q_reports_its_shape_as_a_scalar(method, scalar):
    expect_error(lambda: getattr(ROBOT, method)(scalar), "q", kinds=(bravo7.ShapeError,), match=r"got \(\)")


def test_to_urdf_escapes_names_so_that_the_export_imports_again():
    names = ['a"b', "<j>", "x&y", "c--d", "it's", "]]>", "e-"]
    robot = bravo7.Robot.from_dh(
        [0.0, 0.1, 0.0, 0.05, 0.0, 0.1, 0.0], [0.1] * 7, [0.0, 1.0, 0.0, -1.0, 0.0, 0.5, 0.0], joint_names=names, name='r"<&-->x-'
    )
    text = robot.to_urdf()
    back = expect_ok(lambda: bravo7.Robot.from_urdf(text, tip_link="tool"))
    assert back.joint_names == names
    assert back.name == 'r"<&-->x-'
    q = np.linspace(-1, 1, 7)
    assert np.allclose(back.fk(q), robot.fk(q), atol=1e-12)


def expect_ok(fn):
    status, value = call(fn)
    if status == "error":
        pytest.fail(f"expected a result, got {describe(value)}")
    return value


DUPLICATES = {
    "link names": _links("a", "b", "b") + _joint("j", "a", "b"),
    "link names with different inertials": (
        '<link name="a"/><link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<link name="b"><inertial><mass value="5"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>' + _joint("j", "a", "b")
    ),
    "joint names": _links("a", "b", "c") + _joint("j", "a", "b") + _joint("j", "b", "c"),
}


@pytest.mark.parametrize("case", list(DUPLICATES))
def test_urdf_with_duplicate_names_is_refused(case):
    expect_error(lambda: bravo7.Robot.from_urdf(f'<robot name="dup">{DUPLICATES[case]}</robot>'), kinds=(bravo7.UrdfError,))


# ==== generic sweeps ===============================================================================

SPECIALS = [
    0.0, -0.0, 5e-324, 1e-310, 2.2250738585072014e-308, 1.0, -1.0, 0.5, 3.0, 1e3,
    1e308, -1e308, 1.7976931348623157e308, math.nan, math.inf, -math.inf,
]
VALUES = st.one_of(st.floats(-3.0, 3.0), st.sampled_from(SPECIALS))
DTYPES = [
    "float64", "float64", "float64", "float32", "float16", "int64", "int32", "uint8", "bool",
    "complex128", "object", "U8", "S8", "datetime64[s]", "timedelta64[s]", "structured",
]
# Booleans are refused too: a mask passed as a configuration is a mistake, not a number.
REJECTED_KINDS = set("bcOUSMmV")


@st.composite
def hostile_arrays(draw, item):
    """(object to pass, description) for an argument whose valid shapes are ``item`` or ``(N, *item)``."""
    n = len(item)
    shape = draw(
        st.one_of(
            st.just(item),  # the valid shapes thrice: dtypes and values matter there
            st.just(item),
            st.tuples(st.integers(0, 3)).map(lambda t: t + item),
            st.just(()),
            st.tuples(st.integers(0, 3)).map(lambda t: t + item),
            st.sampled_from([(0,), (1,), (item[0] - 1,), (item[0] + 1,), (2 * item[0],)]) if n == 1 else st.just(item[:-1]),
            st.just((2, 2) + item),
            st.just(item + (1,)),
            st.tuples(st.integers(1, 3), st.sampled_from([1, item[-1] - 1, item[-1] + 1])).map(lambda t: t[:1] + item[:-1] + t[1:]),
        )
    )
    size = int(np.prod(shape)) if shape else 1
    values = draw(st.lists(VALUES, min_size=size, max_size=size))
    dtype = draw(st.sampled_from(DTYPES))
    layout = draw(st.sampled_from(["C", "C", "F", "strided", "list"]))
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        base = np.array(values, dtype=np.float64).reshape(shape)
        if dtype == "structured":
            arr = np.zeros(shape, dtype=[("x", "f8"), ("y", "f8")])
            arr["x"] = base
        elif dtype in ("datetime64[s]", "timedelta64[s]"):
            arr = np.clip(np.nan_to_num(base), -1e9, 1e9).astype("int64").astype(dtype)
        elif dtype in ("int64", "int32"):
            arr = np.clip(np.nan_to_num(base), -1e9, 1e9).astype(dtype)
        elif dtype == "uint8":
            arr = np.clip(np.nan_to_num(base), 0, 255).astype(dtype)
        elif dtype == "bool":
            arr = base != 0
        else:
            arr = base.astype(dtype)
    kind = arr.dtype.kind
    obj = arr
    if layout == "F" and arr.ndim >= 2:
        obj = np.asfortranarray(arr)
    elif layout == "strided" and arr.ndim >= 1 and kind not in "V":
        obj = np.repeat(arr, 2, axis=-1)[..., ::2]
    elif layout == "list" and kind in "fiub" and arr.size:
        obj = arr.tolist()  # a Python scalar for shape ()
    as_float = None if kind in REJECTED_KINDS else arr.astype(np.float64)
    return obj, {"shape": shape, "kind": kind, "float": as_float, "layout": layout, "dtype": dtype}


def expected_shape(shape, item, batch):
    if shape == item:
        return ()
    if batch and len(shape) == len(item) + 1 and shape[1:] == item:
        return shape[:1]
    return None


def check_sweep(fn, name, arg, info, item, out_item, batch=True, moderate=1e6):
    """The rules for one call with one hostile argument: a finite result of the right shape, or a
    bravo7 error naming the argument, of the class the input calls for."""
    status, value = call(fn)
    lead = expected_shape(info["shape"], item, batch)
    kind = info["kind"]
    values = info["float"]
    label = f"{name}: dtype {info['dtype']} shape {info['shape']} layout {info['layout']}"
    if status == "error":
        e = value
        check_error(e, name)
        if kind in REJECTED_KINDS:
            assert isinstance(e, (bravo7.InputTypeError, bravo7.ShapeError)), f"{label}: {describe(e)}"
            if lead is not None:
                assert isinstance(e, bravo7.InputTypeError), f"{label}: {describe(e)}"
        elif lead is None:
            assert isinstance(e, bravo7.ShapeError), f"{label}: {describe(e)}"
            assert f"got {fmt_shape(info['shape'])}" in str(e), f"{label}: the message does not give the shape: {describe(e)}"
        elif not np.all(np.isfinite(values)):
            assert isinstance(e, bravo7.NonFiniteError), f"{label}: {describe(e)}"
        elif kind in "fiu" and np.all(np.abs(values) <= moderate):
            pytest.fail(f"{label}: valid input refused: {describe(e)}")
        return
    assert kind not in REJECTED_KINDS, f"{label}: accepted, returned {short(value)}"
    assert lead is not None, f"{label}: a wrong shape was accepted, returned {short(value)}"
    assert np.all(np.isfinite(values)), f"{label}: non-finite input accepted"
    if out_item == "energy":
        assert isinstance(value, tuple) and len(value) == 2
        for part in value:
            assert np.shape(part) == lead, f"{label}: energy part of shape {np.shape(part)}"
    else:
        assert np.shape(value) == lead + out_item, f"{label}: result of shape {np.shape(value)}, expected {lead + out_item}"
    assert all_finite(value), f"{label}: non-finite result {short(value)}"


NOMINAL = {"q": Q, "qd": QD, "qdd": QDD, "tau": TAU}

# method: (argument names, result item shape)
STATE_METHODS = {
    "fk": (["q"], (4, 4)),
    "fk_all": (["q"], (DOF + 2, 4, 4)),
    "jacobian": (["q"], (6, DOF)),
    "mass_matrix": (["q"], (DOF, DOF)),
    "gravity_torque": (["q"], (DOF,)),
    "rnea": (["q", "qd", "qdd"], (DOF,)),
    "aba": (["q", "qd", "tau"], (DOF,)),
    "coriolis_matrix": (["q", "qd"], (DOF, DOF)),
    "nonlinear_effects": (["q", "qd"], (DOF,)),
    "energy": (["q", "qd"], "energy"),
    "tool_acceleration_bias": (["q", "qd"], (6,)),
}
STATE_CASES = [(m, a) for m, (args, _) in STATE_METHODS.items() for a in args]


@pytest.mark.parametrize("method, arg", STATE_CASES, ids=[f"{m}-{a}" for m, a in STATE_CASES])
@SWEEP
@given(data=st.data())
def test_state_sweep(method, arg, data):
    args, out_item = STATE_METHODS[method]
    obj, info = data.draw(hostile_arrays((DOF,)))
    lead = expected_shape(info["shape"], (DOF,), True)
    kwargs = {}
    for a in args:
        if a == arg:
            kwargs[a] = obj
        elif lead:  # a batch: the other arguments are batches of the same length
            kwargs[a] = np.tile(NOMINAL[a], (lead[0], 1))
        else:
            kwargs[a] = NOMINAL[a]
    check_sweep(lambda: getattr(ROBOT, method)(*[kwargs[a] for a in args]), arg, obj, info, (DOF,), out_item)


@pytest.mark.parametrize("method", ["frame_pose", "q_to_encoder", "encoder_to_q"])
@SWEEP
@given(data=st.data())
def test_single_configuration_sweep(method, data):
    obj, info = data.draw(hostile_arrays((DOF,)))
    if method == "frame_pose":
        fn, name, out_item = (lambda: ROBOT.frame_pose(obj, 3)), "q", (4, 4)
    elif method == "q_to_encoder":
        fn, name, out_item = (lambda: ROBOT.q_to_encoder(obj)), "q", (DOF,)
    else:
        fn, name, out_item = (lambda: ROBOT.encoder_to_q(obj)), "reading", (DOF,)
    lead = expected_shape(info["shape"], (DOF,), True)
    if lead:  # a batch: either supported, or a ShapeError naming the argument
        status, value = call(fn)
        if status == "error":
            check_error(value, name)
        else:
            assert np.shape(value) == lead + out_item and all_finite(value), short(value)
        return
    check_sweep(fn, name, obj, info, (DOF,), out_item, batch=False)


@SWEEP
@given(data=st.data())
def test_f_ext_sweep(data):
    obj, info = data.draw(hostile_arrays((DOF + 1, 6)))
    lead = expected_shape(info["shape"], (DOF + 1, 6), True)
    if lead:
        args = [np.tile(Q, (lead[0], 1)), np.tile(QD, (lead[0], 1)), np.zeros((lead[0], DOF))]
    else:
        args = [Q, QD, QDD]
    check_sweep(lambda: ROBOT.rnea(*args, f_ext=obj), "f_ext", obj, info, (DOF + 1, 6), (DOF,), moderate=1e3)


@SWEEP
@given(frame=st.one_of(st.sampled_from(["world", "tool", "World", "base", "", "tool ", "\x00"]), st.text(max_size=6)))
def test_jacobian_frame_sweep(frame):
    status, value = call(lambda: ROBOT.jacobian(Q, frame=frame))
    if frame in ("world", "tool"):
        assert status == "ok" and np.shape(value) == (6, DOF) and all_finite(value)
    elif status == "error":
        check_error(value, "frame", kinds=(ARG,))
    else:
        pytest.fail(f"frame={frame!r} accepted")


@SWEEP
@given(i=st.one_of(st.integers(-3, DOF + 4), st.sampled_from([-(2**70), 2**63, 2**64, 2**70])))
def test_frame_pose_index_sweep(i):
    status, value = call(lambda: ROBOT.frame_pose(Q, i))
    if 0 <= i <= DOF + 1:
        assert status == "ok" and np.shape(value) == (4, 4) and all_finite(value), short(value)
    elif status == "error":
        check_error(value, "i", kinds=(ARG,))
    else:
        pytest.fail(f"i={i} accepted")


# ---- environment setters --------------------------------------------------------------------------

SCALARS = st.one_of(st.floats(-10.0, 10.0), st.sampled_from(SPECIALS + [-1e-300, -5.0]))


def check_setter(robot, fn, name, must_fail, arg_info=None, must_pass=False):
    """A setter either refuses (a bravo7 error naming the argument; the robot unchanged) or
    accepts, and then the robot's dynamics at a nominal state are finite. ``must_fail``: the value
    is invalid; ``must_pass``: it is an ordinary valid value."""
    before = robot.copy()
    status, value = call(fn)
    if status == "error":
        assert not must_pass, f"{name}: a valid value was refused: {describe(value)}"
        check_error(value, name, typeerror_ok=True)
        assert robot == before, "a refused setting changed the robot"
        if arg_info is not None and arg_info["kind"] in REJECTED_KINDS:
            assert isinstance(value, (bravo7.InputTypeError, bravo7.ShapeError)), describe(value)
        return
    assert not must_fail, f"{name}: accepted a bad value ({arg_info})"
    status, dyn = call(lambda: _nominal_dynamics(robot))
    if status == "error":
        pytest.fail(f"{name}: accepted, then the nominal dynamics raised {describe(dyn)}")
    bad = [k for k, v in dyn.items() if not all_finite(v)]
    assert not bad, f"{name}: accepted, then gave non-finite {bad}"


def array_must_fail(info, item):
    return (
        info["kind"] in REJECTED_KINDS
        or info["shape"] != item
        or not np.all(np.isfinite(info["float"]))
    )


def array_must_pass(info, item, lo, hi):
    """A real array of the right shape with every value in [lo, hi]."""
    return info["kind"] in "fiu" and info["shape"] == item and bool(np.all((info["float"] >= lo) & (info["float"] <= hi)))


@pytest.mark.parametrize("arg", ["gravity", "current"])
@SMALL_SWEEP
@given(data=st.data())
def test_set_medium_vector_sweep(arg, data):
    obj, info = data.draw(hostile_arrays((3,)))
    robot = bravo7.Robot.bravo7()
    limit = 50.0 if arg == "gravity" else 5.0  # m/s², m/s
    check_setter(robot, lambda: robot.set_medium("fresh_water", **{arg: obj}), arg, array_must_fail(info, (3,)), info, array_must_pass(info, (3,), -limit, limit))


@SMALL_SWEEP
@given(density=SCALARS)
def test_set_medium_density_sweep(density):
    robot = bravo7.Robot.bravo7()
    check_setter(robot, lambda: robot.set_medium(density=density), "density", not (math.isfinite(density) and density >= 0), must_pass=0 <= density <= 2000)


@SMALL_SWEEP
@given(medium=st.one_of(st.sampled_from(["air", "fresh_water", "sea_water", "oil", "", "AIR", "air\x00", "fresh water"]), st.text(max_size=8)))
def test_set_medium_name_sweep(medium):
    robot = bravo7.Robot.bravo7()
    status, value = call(lambda: robot.set_medium(medium))
    if medium in ("air", "fresh_water", "sea_water"):
        assert status == "ok", describe(value)
    elif status == "error":
        check_error(value, "medium", kinds=(ARG,))
    else:
        pytest.fail(f"medium={medium!r} accepted")


@SMALL_SWEEP
@given(mass=SCALARS, volume=st.one_of(st.just(0.0), SCALARS))
def test_set_payload_scalar_sweep(mass, volume):
    robot = bravo7.Robot.bravo7()
    # The core refuses environment values beyond 1e12 in magnitude (MAX_MAGNITUDE, docs/conventions.md).
    bad = [n for n, x in (("mass", mass), ("volume", volume)) if not (math.isfinite(x) and 0 <= x <= 1e12)]
    ordinary = 0 <= mass <= 100 and 0 <= volume <= 0.1
    before = robot.copy()
    status, value = call(lambda: robot.set_payload(mass, com=[0.0, 0.0, 0.05], volume=volume))
    if status == "error":
        assert not ordinary, f"mass={mass}, volume={volume} refused: {describe(value)}"
        check_error(value)
        assert any(named(str(value), n) for n in bad or ["mass", "volume"]), describe(value)
        assert robot == before, "a refused setting changed the robot"
        return
    assert not bad, f"accepted a bad {bad}: mass={mass}, volume={volume}"
    check_setter(robot, lambda: None, "mass", False)


@pytest.mark.parametrize("arg", ["com", "inertia", "center_of_buoyancy"])
@SMALL_SWEEP
@given(data=st.data())
def test_set_payload_array_sweep(arg, data):
    item = (3, 3) if arg == "inertia" else (3,)
    obj, info = data.draw(hostile_arrays(item))
    robot = bravo7.Robot.bravo7()
    ordinary = arg != "inertia" and array_must_pass(info, item, -1, 1)
    check_setter(robot, lambda: robot.set_payload(1.0, volume=1e-4, **{arg: obj}), arg, array_must_fail(info, item), info, ordinary)


@pytest.mark.parametrize("arg", ["coulomb", "viscous", "smoothing_velocity", "armature"])
@SMALL_SWEEP
@given(data=st.data())
def test_friction_and_armature_sweep(arg, data):
    obj, info = data.draw(hostile_arrays((DOF,)))
    robot = bravo7.Robot.bravo7()
    if arg == "armature":
        fn = lambda: robot.set_armature(obj)  # noqa: E731
    else:
        values = {"coulomb": np.full(DOF, 0.5), "viscous": np.full(DOF, 0.1), "smoothing_velocity": np.full(DOF, 0.01)}
        values[arg] = obj
        fn = lambda: robot.set_friction(**values)  # noqa: E731
    lo = 1e-6 if arg == "smoothing_velocity" else 0.0
    check_setter(robot, fn, arg, array_must_fail(info, (DOF,)), info, array_must_pass(info, (DOF,), lo, 100))


# ---- ik options -----------------------------------------------------------------------------------

TOLERANCES = st.sampled_from([1e-6, 1e-3, 1e-9, 1e-300, 5e-324, 0.0, -0.0, -1e-6, 1e300, math.inf, -math.inf, math.nan])
COUNTS = st.sampled_from([0, 1, 2, 5, -1, -(2**63), -(2**70), 1.5, "3", None])


def tolerance_ok(x):
    return isinstance(x, float) and math.isfinite(x) and x > 0


def check_ik_result(res, options):
    """A returned IK answer is finite, within the limits and honest about its errors."""
    q = np.asarray(res.q)
    assert q.shape == (DOF,) and np.all(np.isfinite(q)), res
    assert np.all(q >= ROBOT.lower) and np.all(q <= ROBOT.upper), res
    assert math.isfinite(res.pos_err) and math.isfinite(res.rot_err), res
    if res.converged:
        ptol = options.get("position_tolerance", 1e-6)
        otol = options.get("orientation_tolerance", 1e-6)
        assert res.pos_err <= ptol and res.rot_err <= otol, res
        reached = ROBOT.fk(q)
        assert np.linalg.norm(reached[:3, 3] - TARGET[:3, 3]) <= ptol * 1.01 + 1e-12, res


@st.composite
def ik_options(draw):
    """One hostile option among valid ones: (options, name of the hostile one, must it fail?)."""
    name = draw(st.sampled_from(["position_tolerance", "orientation_tolerance", "max_iterations", "max_restarts", "candidates", "seed", "weights", "mask"]))
    if name in ("position_tolerance", "orientation_tolerance"):
        value = draw(TOLERANCES)
        must_fail, may_fail = not tolerance_ok(value), tolerance_ok(value) and (value < 1e-12 or value > 1e10)
    elif name in ("max_iterations", "max_restarts", "candidates"):
        value = draw(COUNTS)
        legal = isinstance(value, int) and value >= (1 if name == "candidates" else 0)
        must_fail, may_fail = not legal, False
    elif name == "seed":
        value = draw(st.sampled_from([0, 1, 2**32, 2**63, 2**64 - 1, -1, 2**64, 2**70, 1.5, None]))
        must_fail = not isinstance(value, int)
        may_fail = isinstance(value, int) and not 0 <= value < 2**64
    elif name == "weights":
        value = draw(st.sampled_from([[1.0] * 6, [2.0, 1, 1, 0.5, 0.5, 0.5], [0.0] * 6, [-1.0] * 6, [math.nan] * 6, [math.inf] * 6, [1e308] * 6, [1.0] * 5, "abcdef", [5e-324] * 6]))
        must_fail = not (isinstance(value, list) and len(value) == 6 and all(math.isfinite(w) and w > 0 for w in value))
        may_fail = isinstance(value, list) and len(value) == 6 and any(w > 1e100 or 0 < w < 1e-100 for w in value)
        if value == [0.0] * 6 or value == [-1.0] * 6:
            must_fail = True
    else:
        value = draw(st.sampled_from([[True] * 6, [True, True, True, False, False, False], [False] * 6, [True] * 5, [1, 1, 1, 0, 0, 0], "abcdef", np.ones(6, bool)]))
        must_fail = value is not None and (isinstance(value, str) or len(value) != 6 or not any(value))
        may_fail = isinstance(value, list) and any(type(v) is int for v in value)
    options = {"max_restarts": 3, name: value}
    return options, name, must_fail, may_fail and not must_fail


@SWEEP
@given(case=ik_options())
def test_ik_options_sweep(case):
    options, name, must_fail, may_fail = case
    status, value = call(lambda: ROBOT.ik(TARGET, q0=Q + 0.1, **options))
    if status == "error":
        assert must_fail or may_fail, f"{name}={options[name]!r}: valid options refused: {describe(value)}"
        kinds = (ARG,) if name in ("position_tolerance", "orientation_tolerance", "max_iterations", "max_restarts", "candidates") else (BASE,)
        # A value of the wrong Python type (1.5 for a count) is an InputTypeError.
        kinds = kinds if isinstance(options[name], (int, np.integer)) else kinds + (bravo7.InputTypeError,)
        check_error(value, name, kinds=kinds, typeerror_ok=True)
        return
    assert not must_fail, f"{name}={options[name]!r} accepted: {value!r}"
    check_ik_result(value, options)


@SMALL_SWEEP
@given(threads=st.sampled_from([0, 1, 2, 3, 64, 1000, -1, -(2**63), 2**64, 2**70, 1.5, None]))
def test_ik_batch_threads_sweep(threads):
    targets = np.stack([TARGET, TARGET])
    status, value = call(lambda: ROBOT.ik_batch(targets, q0=Q + 0.1, threads=threads, max_restarts=2))
    legal = isinstance(threads, int) and 0 <= threads <= 1000
    if status == "error":
        assert not legal, f"threads={threads}: refused: {describe(value)}"
        check_error(value, "threads", kinds=(ARG, bravo7.InputTypeError), typeerror_ok=True)
        return
    assert isinstance(threads, int) and threads >= 0, f"threads={threads!r} accepted"
    q, ok, pos, rot = value
    assert q.shape == (2, DOF) and np.all(np.isfinite(q)) and np.all(np.isfinite(pos)) and np.all(np.isfinite(rot))


@SMALL_SWEEP
@given(
    attempts=st.sampled_from([1, 2, 10, 0, -1, 1.5, None]),
    min_distance=st.sampled_from([1e-3, 0.1, 0.0, 5e-324, -1.0, -0.0, math.nan, math.inf, -math.inf]),
)
def test_ik_all_options_sweep(attempts, min_distance):
    status, value = call(lambda: ROBOT.ik_all(TARGET, attempts=attempts, min_distance=min_distance))
    attempts_ok = isinstance(attempts, int) and attempts >= 1
    distance_ok = math.isfinite(min_distance) and min_distance >= 0
    lenient = min_distance == math.inf  # "keep one solution": may be accepted
    if status == "error":
        assert not (attempts_ok and distance_ok), f"refused attempts={attempts}, min_distance={min_distance}: {describe(value)}"
        names = ([] if attempts_ok else ["attempts"]) + ([] if distance_ok else ["min_distance"])
        kinds = (ARG,) if isinstance(attempts, int) or attempts_ok else (ARG, bravo7.InputTypeError)
        check_error(value, kinds=kinds, typeerror_ok=not isinstance(attempts, int))
        assert any(named(error_text(value), n) for n in names), describe(value)
        return
    assert attempts_ok and (distance_ok or lenient), f"accepted attempts={attempts!r}, min_distance={min_distance!r}"
    assert value.ndim == 2 and value.shape[1] == DOF and np.all(np.isfinite(value))
    for s in value:
        assert np.abs(ROBOT.fk(s) - TARGET).max() < 1e-5


@SMALL_SWEEP
@given(data=st.data())
def test_ik_target_sweep(data):
    obj, info = data.draw(hostile_arrays((4, 4)))
    status, value = call(lambda: ROBOT.ik(obj, max_restarts=2))
    if status == "error":
        check_error(value, "target")
        if info["kind"] in REJECTED_KINDS:
            assert isinstance(value, (bravo7.InputTypeError, bravo7.ShapeError)), describe(value)
        return
    assert info["kind"] not in REJECTED_KINDS and info["shape"] == (4, 4), f"accepted {info}"
    check_ik_result(value, {})


@SMALL_SWEEP
@given(data=st.data())
def test_ik_q0_sweep(data):
    obj, info = data.draw(hostile_arrays((DOF,)))
    status, value = call(lambda: ROBOT.ik(TARGET, q0=obj, max_restarts=2))
    if status == "error":
        check_error(value, "q0")
        if info["kind"] in REJECTED_KINDS:
            assert isinstance(value, (bravo7.InputTypeError, bravo7.ShapeError)), describe(value)
        return
    assert info["kind"] not in REJECTED_KINDS and info["shape"] == (DOF,), f"accepted {info}"
    assert np.all(np.isfinite(info["float"])), f"accepted non-finite q0 {info['float']}"
    check_ik_result(value, {})


def test_layouts_give_the_same_results():
    """Fortran-ordered, strided, big-endian and integer inputs mean the same as C float64 ones."""
    rng = np.random.default_rng(4)
    qs = rng.uniform(-1, 1, (5, DOF))
    reference = ROBOT.rnea(qs, qs, qs)
    for variant in (np.asfortranarray(qs), np.repeat(qs, 2, axis=1)[:, ::2], qs.astype(">f8"), qs.tolist()):
        assert np.array_equal(ROBOT.rnea(variant, variant, variant), reference)
    ints = np.arange(DOF * 2).reshape(2, DOF)
    assert np.array_equal(ROBOT.fk(ints), ROBOT.fk(ints.astype(float)))


# ---- classes found by hand (issue 21): each kept here so that it cannot come back ------------------


@pytest.mark.parametrize("moments", [(0.1, 0.1, 0.3), (1.0, 2.0, 3.5), (0.0, 0.0, 1e-3)])
def test_a_payload_inertia_that_no_body_has_is_refused(moments):
    """Principal moments that break the triangle inequality (I1 + I2 >= I3) belong to no body: the
    payload is refused, naming its inertia, and the robot is left as it was; turning the same tensor
    does not sneak it through."""
    robot = bravo7.Robot.bravo7()
    before = robot.copy()
    turn = np.array([[0.0, -1.0, 0.0], [0.6, 0.0, -0.8], [0.8, 0.0, 0.6]])
    for tensor in (np.diag(moments), turn @ np.diag(moments) @ turn.T):
        status, value = call(lambda: robot.set_payload(1.0, com=[0, 0, 0.05], inertia=tensor))
        assert status == "error", f"accepted principal moments {moments}"
        check_error(value, "payload")
        assert "triangle inequality" in str(value) and "inertia" in str(value), describe(value)
        assert robot == before
    robot.set_payload(1.0, inertia=np.diag([0.0, 0.2, 0.2]))  # a thin rod: a body, at the edge


def test_a_simulation_that_blows_up_inside_the_dynamics_is_a_divergence_with_its_record():
    """A controller returning 1e300 (unsaturated), and a start at 1e200 rad/s, overflow the dynamics
    within a step: that is a DivergenceError with the time and the run so far, as for every other
    divergence, not a NonFiniteError from aba."""
    robot = bravo7.Robot.bravo7()
    q0 = np.clip(np.zeros(DOF), robot.lower, robot.upper)
    huge = lambda t, q, qd: np.full(DOF, 1e300)  # noqa: E731
    with pytest.raises(bravo7.DivergenceError) as raised:
        robot.simulate(q0, np.zeros(DOF), 1.0, controller=huge, saturate=False, joint_limits="ignore")
    assert "t = " in str(raised.value) and raised.value.simulation is not None, describe(raised.value)
    with pytest.raises(bravo7.DivergenceError) as raised:
        robot.simulate(q0, np.full(DOF, 1e200), 1.0, max_speed=1e300, joint_limits="ignore")
    assert "t = " in str(raised.value), describe(raised.value)


@pytest.mark.parametrize("joint_types", [3, 2.5, [1, 2], object(), b"RR"])
def test_from_dh_joint_types_of_the_wrong_type_is_named(joint_types):
    status, value = call(lambda: bravo7.Robot.from_dh(d=[0, 0], a=[0.5, 0.4], alpha=[0, 0], joint_types=joint_types))
    assert status == "error", f"joint_types={joint_types!r} accepted"
    check_error(value, "joint_types", kinds=(bravo7.InputTypeError, ARG))
