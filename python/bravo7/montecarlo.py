"""Monte Carlo over the documents' tolerances: a task run on many sampled arms, locally over all
cores or on a Dask cluster.

>>> import bravo7
>>> from bravo7 import montecarlo
>>> robot = bravo7.Robot.bravo7(); robot.set_medium("fresh_water")
>>> arm = montecarlo.sample(robot, seed=3)           # one arm within the tolerances, seeded
>>> 0.9 <= arm.total_mass / robot.total_mass <= 1.1
True
>>> results = montecarlo.run(montecarlo.SmoltTank(), 1000, robot=robot)  # doctest: +SKIP
>>> results["tip_error_max_m"].max(), results["seed"][results["tip_error_max_m"].argmax()]  # doctest: +SKIP

What is sampled (:class:`Tolerances`, each default with its source): each joint's mass and its
rotational inertia about its centre of mass, its displaced volume, its Coulomb and viscous friction,
and each cylinder's drag and added-mass coefficients — through ``Robot.parameters`` /
``Robot.with_parameters`` (the dynamics are the Rust core's, not re-implemented here). Kinematics
are not sampled: the documents print lengths to 0.01 mm.

Reproducibility: sample ``i`` of ``run(..., n, seed=s)`` is the arm ``sample(robot, s + i)`` (its
random numbers are ``numpy.random.default_rng(s + i)``'s), whatever runs it — one process, a pool
of any size, any chunking, a Dask cluster of any shape: the same seeds give bit-identical results
(tested). The results say each sample's seed, so one arm — the worst, say — can be rebuilt alone.

What ``n`` arms can conclude: :func:`rate_upper_bound` (a property seen in ``k`` of ``n`` arms —
none diverged, say — is rarer than this at a given confidence) and :func:`quantile_interval` (where
a quantile of the results lies, between two of the sorted values), both distribution-free.

Engines: locally a ``concurrent.futures.ProcessPoolExecutor`` over all cores (the standard
library's; ``workers=1`` runs in this process); with ``client=`` a ``dask.distributed.Client``
(``pip install "bravo7[cluster]"``, imported only then). Samples travel in chunks (several per task)
so that the per-task overhead stays small against the work. See docs/montecarlo.md.
"""

from __future__ import annotations

import concurrent.futures
import dataclasses
import math
import multiprocessing
import numbers
import os
import pickle
import uuid
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

from . import Robot
from ._smolt_tank import pick_up, tank_task

__all__ = ["Tolerances", "SmoltTank", "SMOLT_TANK_UNITS", "sample", "run", "default_workers", "rate_upper_bound", "quantile_interval"]


@dataclasses.dataclass(frozen=True)
class Tolerances:
    """How far a sampled arm may be from the nominal one. Relative half-widths of uniform
    distributions (``0.1``: the nominal value × U(0.9, 1.1)), except ``drag``: a factor (``2``: the
    nominal coefficient × a log-uniform factor in [1/2, 2]). Every parameter draws independently;
    ``0`` keeps the nominal value. A parameter that is zero in the nominal model stays zero (the
    2020 document's arm has no friction: ``bravo7`` samples none)."""

    mass: float = 0.10
    """Each joint's mass, its centre of mass kept. Chosen: the documents' masses are CAD mass
    properties; the 2020 model's 9.60 kg is 7 % above the integration manual's 9 kg (V2.0's 10.95
    kg is 22 % above it — a model error, not a tolerance, docs/models.md)."""
    inertia: float = 0.10
    """Each joint's rotational inertia about its centre of mass (the whole tensor scaled, so it
    stays a real body's), independent of the mass. Chosen as the mass: CAD inertias of housings
    whose oil, cables and electronics are approximated."""
    buoyancy: float = 0.05
    """Each joint's displaced volume (ρV and ρV·b scaled together: the centre of buoyancy kept).
    Chosen: the 2020 model's apparent weight in fresh water, 4.29 kg, is 0.21 kg off the manual's
    4.5 kg, 4 % of its 5.31 L."""
    coulomb: float = 0.10
    """Each joint's Coulomb friction: V2.0 Table 6, friction 79 N·mm ± 10 % at the motor."""
    viscous: float = 0.10
    """Each joint's viscous friction: V2.0 Table 6, damping 1.43 ± 10 % at the motor."""
    drag: float = 2.0
    """Factor on each cylinder's drag coefficients (normal ``C_D``, axial ``C_ax``, linear
    ``c_lin``), log-uniform in [1/drag, drag]: the issue's "no drag coefficient is known to better
    than a factor of two" — textbook values for ideal cylinders stand in for housings with end caps,
    at Reynolds numbers the arm sweeps through (docs/dynamics.md)."""
    added_mass: float = 0.30
    """Each cylinder's added-mass coefficient ``C_a`` (1, a 2-D section in potential flow). Chosen:
    the arm's bodies are short (length/diameter 0.3–4.3), where 3-D end effects change the
    strip-theory value by tens of percent."""

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
                raise TypeError(f"Tolerances.{field.name}: expected a finite number, got {value!r}")
            value = float(value)
            if field.name == "drag":
                if value < 1:
                    raise ValueError(f"Tolerances.drag: expected a factor >= 1 (1 keeps the nominal coefficients), got {value!r}")
            elif not 0 <= value < 1:
                raise ValueError(f"Tolerances.{field.name}: expected a relative half-width in [0, 1), got {value!r}")


_TENSOR = {"Ixx": (0, 0), "Ixy": (0, 1), "Ixz": (0, 2), "Iyy": (1, 1), "Iyz": (1, 2), "Izz": (2, 2)}
"""An inertia parameter's name prefix → its entry of the 3 × 3 tensor."""


def _columns(info: list[dict[str, Any]], kind: str) -> list[int]:
    return [k for k, i in enumerate(info) if i["kind"] == kind]


def sample(robot: Robot, seed: int, tolerances: Optional[Tolerances] = None) -> Robot:
    """The arm of seed ``seed``: ``robot`` with its parameters drawn within ``tolerances`` (default
    :class:`Tolerances()`), in its medium. One uniform number in [−1, 1) per entry of
    ``robot.parameters`` from ``numpy.random.default_rng(seed)``, in their order; each quantity
    reads the number of its first entry (a joint's mass, inertia, volume, friction; a cylinder's
    coefficients). The robot must have no payload (``with_parameters`` folds one into the last
    link); set it on the sampled arm."""
    if not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a bravo7.Robot, got {type(robot).__name__}")
    seed = _seed(seed, 1)
    tolerances = _tolerances(tolerances)
    if robot.payload is not None:
        raise ValueError("robot: expected a robot without a payload (it would be folded into the sampled arm's last link), got one with a payload")
    info = robot.parameter_info
    pi = robot.parameters.copy()
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, len(pi))
    by_joint: dict[tuple[int, str], list[int]] = {}
    for k, i in enumerate(info):
        if i["body"] is None:
            by_joint.setdefault((i["joint"], i["kind"]), []).append(k)
    for j in range(robot.dof):
        m_col, h_cols, i_cols = by_joint[(j, "mass")][0], by_joint[(j, "first_moment")], by_joint[(j, "inertia")]
        m, h = pi[m_col], pi[h_cols]
        if m > 0:
            # Rotational inertia about the COM scaled, the mass scaled, the COM kept (parallel axes).
            # The entries' order read from their names (Ixx1, Ixy1, ...), not assumed.
            where = [_TENSOR[info[k]["name"][:3]] for k in i_cols]
            origin = np.zeros((3, 3))
            for k, (a, b) in zip(i_cols, where):
                origin[a, b] = origin[b, a] = pi[k]
            c = h / m
            shift = np.dot(c, c) * np.eye(3) - np.outer(c, c)
            mass = m * (1 + tolerances.mass * u[m_col])
            about_com = (1 + tolerances.inertia * u[i_cols[0]]) * (origin - m * shift)
            moved = about_com + mass * shift
            pi[m_col], pi[h_cols] = mass, mass * c
            pi[i_cols] = [moved[a, b] for a, b in where]
        volume = by_joint[(j, "buoyancy_mass")] + by_joint[(j, "buoyancy_moment")]
        pi[volume] *= 1 + tolerances.buoyancy * u[volume[0]]
        for kind, width in (("coulomb", tolerances.coulomb), ("viscous", tolerances.viscous)):
            col = by_joint[(j, kind)][0]
            pi[col] *= 1 + width * u[col]
    for kind in ("drag_normal", "drag_axial", "drag_linear"):
        cols = _columns(info, kind)
        pi[cols] *= tolerances.drag ** u[cols]  # log-uniform in [1/drag, drag]
    cols = _columns(info, "added_mass")
    pi[cols] *= 1 + tolerances.added_mass * u[cols]
    return robot.with_parameters(pi)


def default_workers() -> int:
    """The local pool's size by default: the cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _integer(value: Any, name: str, lowest: int, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name}: expected {what}, got {value!r} ({type(value).__name__})")
    if value < lowest:
        raise ValueError(f"{name}: expected {what}, got {value!r}")
    return int(value)


def _seed(seed: Any, n: int) -> int:
    seed = _integer(seed, "seed", 0, "an integer >= 0 (sample i uses seed + i)")
    if seed + n > 2**63:
        raise ValueError(f"seed: expected seed + n <= 2**63 (the seeds are stored as int64), got seed {seed} with n {n}")
    return seed


def _tolerances(tolerances: Any) -> Tolerances:
    if tolerances is None:
        return Tolerances()
    if not isinstance(tolerances, Tolerances):
        raise TypeError(f"tolerances: expected a bravo7.montecarlo.Tolerances or None, got {type(tolerances).__name__}")
    return tolerances


def _run_chunk(task: Callable[[Robot, Robot], Mapping[str, Any]], robot: Robot, tolerances: Tolerances, seed: int, first: int, count: int) -> list[dict[str, np.ndarray]]:
    """Samples ``first`` .. ``first + count − 1`` (in a worker): each arm's task result."""
    rows = []
    for i in range(first, first + count):
        arm = sample(robot, seed + i, tolerances)
        try:
            result = task(arm, robot)
        except Exception as e:  # said with the sample that failed; the original stays chained locally
            raise RuntimeError(f"task failed on sample {i} (seed {seed + i}): {type(e).__name__}: {e}") from e
        if not isinstance(result, Mapping) or not result or not all(isinstance(k, str) for k in result):
            raise TypeError(f"task: expected a non-empty mapping of field names (str) to numbers or arrays, got {type(result).__name__} on sample {i}")
        rows.append({k: np.asarray(v) for k, v in result.items()})
    return rows


def _assemble(rows: Sequence[Mapping[str, np.ndarray]], seed: int) -> np.ndarray:
    first = rows[0]
    fields: list[Any] = [("sample", np.int64), ("seed", np.int64)]
    for name, value in first.items():
        if name in ("sample", "seed"):
            raise ValueError(f"task: expected result fields other than 'sample' and 'seed' (run adds those), got {name!r}")
        if value.dtype.kind not in "biuf":
            raise TypeError(f"task: expected numbers, booleans or arrays of them, got {value.dtype} in field {name!r}")
        fields.append((name, value.dtype, value.shape))
    out = np.zeros(len(rows), dtype=fields)
    out["sample"] = np.arange(len(rows))
    out["seed"] = seed + out["sample"]
    for i, row in enumerate(rows):
        if row.keys() != first.keys() or any(row[k].shape != first[k].shape for k in first):
            shapes = {k: v.shape for k, v in row.items()}
            raise ValueError(f"task: expected the same fields and shapes for every sample ({ {k: v.shape for k, v in first.items()} }), got {shapes} on sample {i}")
        for name in first:
            out[name][i] = row[name]
    return out


def _dask_client(client: Any) -> Any:
    try:
        from distributed import Client
    except ImportError as e:
        raise TypeError(
            f"client: expected a dask.distributed.Client, got {type(client).__name__} (and dask.distributed is not installed: "
            'pip install "bravo7[cluster]")'
        ) from e
    if not isinstance(client, Client):
        raise TypeError(f"client: expected a dask.distributed.Client or None (local processes), got {type(client).__name__}")
    return client


def run(
    task: Callable[[Robot, Robot], Mapping[str, Any]],
    n: int,
    *,
    robot: Optional[Robot] = None,
    seed: int = 0,
    tolerances: Optional[Tolerances] = None,
    client: Any = None,
    workers: Optional[int] = None,
    chunk_size: Optional[int] = None,
    timeout: Optional[float] = None,
) -> np.ndarray:
    """``task(arm, nominal)`` on ``n`` arms sampled from ``robot`` (default ``bravo7`` in fresh
    water) within ``tolerances``; sample ``i`` is ``sample(robot, seed + i, tolerances)``.

    ``task`` returns a mapping of field names to numbers, booleans or fixed-shape arrays (the same
    for every sample); it must pickle (a module-level function, a ``functools.partial`` of one, or
    an instance of a module-level class such as :class:`SmoltTank`) — Dask also ships lambdas.
    Returns a NumPy structured array, one row per sample in sample order: ``sample``, ``seed``, then
    the task's fields.

    Where it runs: with ``client`` (a ``dask.distributed.Client``) on its cluster; otherwise on
    ``workers`` local processes (default :func:`default_workers`; ``1``: in this process, no pool).
    ``chunk_size`` samples travel per task (default: ``min(n, 4 × workers)`` tasks of sizes that
    differ by at most one, for balance; ``workers``: the cluster's threads with a client).
    ``timeout`` (s, with a client only): how long to wait for the cluster's results before
    cancelling them and raising ``TimeoutError`` (default: no limit).
    Local pools start their processes by ``spawn`` (safe beside threads), so a script that calls
    ``run`` must guard its top level with ``if __name__ == "__main__":``.
    """
    if not callable(task):
        raise TypeError(f"task: expected a callable task(arm, nominal) -> mapping, got {type(task).__name__}")
    n = _integer(n, "n", 1, "an integer >= 1 (the number of sampled arms)")
    seed = _seed(seed, n)
    tolerances = _tolerances(tolerances)
    if robot is None:
        robot = Robot.bravo7()
        robot.set_medium("fresh_water")
    elif not isinstance(robot, Robot):
        raise TypeError(f"robot: expected a bravo7.Robot or None (bravo7 in fresh water), got {type(robot).__name__}")
    if robot.payload is not None:
        raise ValueError("robot: expected a robot without a payload (set it on the sampled arm inside the task), got one with a payload")
    if workers is not None:
        workers = _integer(workers, "workers", 1, "an integer >= 1 or None (all cores)")
        if client is not None:
            raise ValueError(f"workers: expected None with a client (the cluster has its own workers), got {workers}")
    if chunk_size is not None:
        chunk_size = _integer(chunk_size, "chunk_size", 1, "an integer >= 1 or None (about four tasks per worker)")
    if timeout is not None:
        if client is None:
            raise ValueError(f"timeout: expected None without a client (local processes cannot stall on a network), got {timeout!r}")
        if isinstance(timeout, bool) or not isinstance(timeout, numbers.Real) or not (timeout > 0 and math.isfinite(timeout)):
            raise ValueError(f"timeout: expected a finite time > 0 s or None, got {timeout!r}")
    if client is not None:
        client = _dask_client(client)
        slots = max(1, sum(client.nthreads().values()))
    else:
        workers = workers or default_workers()
        slots = workers
    local = workers or 1
    if chunk_size is not None:
        chunks = [(first, min(chunk_size, n - first)) for first in range(0, n, chunk_size)]
    else:
        # About four tasks per worker, their sizes differing by at most one sample: a worker that
        # draws a slow task can be balanced by the others, and no worker waits on a longer last chunk.
        tasks = min(n, 4 * slots)
        size, extra = divmod(n, tasks)
        counts = [size + (k < extra) for k in range(tasks)]
        chunks = [(sum(counts[:k]), counts[k]) for k in range(tasks)]
    if client is not None:
        # Unique keys and pure=False: Dask must not merge or cache runs by hashing a Robot.
        tag = uuid.uuid4().hex
        futures = [
            client.submit(_run_chunk, task, robot, tolerances, seed, first, count, key=f"bravo7-montecarlo-{tag}-{first}", pure=False)
            for first, count in chunks
        ]
        if timeout is not None:
            from distributed import TimeoutError as ClusterTimeout
            from distributed import wait

            try:
                wait(futures, timeout=timeout)
            except (TimeoutError, ClusterTimeout):  # the same class from Python 3.11 on
                client.cancel(futures)
                raise TimeoutError(f"timeout: the cluster had not returned all {len(futures)} tasks after {timeout} s (cancelled)") from None
        parts = client.gather(futures)
    elif local == 1 or len(chunks) == 1:
        parts = [_run_chunk(task, robot, tolerances, seed, first, count) for first, count in chunks]
    else:
        try:
            pickle.dumps(task)
        except Exception as e:
            raise TypeError(
                f"task: expected a picklable callable to ship to worker processes (a module-level function or class instance), "
                f"got {task!r} ({type(e).__name__}: {e}); use workers=1 to run it in this process"
            ) from e
        # spawn, not fork: forking a process whose Rust or Python threads hold locks can deadlock.
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(max_workers=min(local, len(chunks)), mp_context=context) as pool:
            parts = list(pool.map(_run_chunk, *zip(*[(task, robot, tolerances, seed, first, count) for first, count in chunks])))
    return _assemble([row for part in parts for row in part], seed)


def _binomial_cdf(n: int, p: float) -> np.ndarray:
    """``P(B <= k)`` for ``k = 0 .. n``, ``B ~ Binomial(n, p)``, ``0 < p < 1`` (the terms in logs:
    no overflow of the binomial coefficients at large ``n``)."""
    k = np.arange(1, n + 1)
    log_choose = np.concatenate([[0.0], np.cumsum(np.log((n - k + 1) / k))])
    k = np.arange(n + 1)
    return np.minimum(np.cumsum(np.exp(log_choose + k * np.log(p) + (n - k) * np.log1p(-p))), 1.0)


def _share(value: Any, name: str, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not (0 < float(value) < 1):
        raise ValueError(f"{name}: expected {what} strictly between 0 and 1, got {value!r}")
    return float(value)


def rate_upper_bound(seen: int, n: int, confidence: float = 0.95) -> float:
    """How common a property of the arms can be, seen in ``seen`` of ``n`` sampled arms: the
    one-sided upper confidence bound (Clopper–Pearson) on its share, i.e. the share at which
    ``seen`` or fewer of ``n`` would show with probability ``1 − confidence``. For ``seen = 0``
    it is ``1 − (1 − confidence)^(1/n)``, about ``3/n`` at 95 % (the rule of three: no divergence
    in 200 arms bounds the divergent share below 1.5 %)."""
    n = _integer(n, "n", 1, "an integer >= 1 (the number of sampled arms)")
    seen = _integer(seen, "seen", 0, f"an integer from 0 to n = {n}")
    if seen > n:
        raise ValueError(f"seen: expected an integer from 0 to n = {n}, got {seen}")
    confidence = _share(confidence, "confidence", "a probability")
    if seen == n:
        return 1.0
    if seen == 0:
        return 1.0 - (1.0 - confidence) ** (1.0 / n)
    low, high = seen / n, 1.0
    for _ in range(60):  # bisection: P(B <= seen) falls as the share grows
        middle = 0.5 * (low + high)
        if _binomial_cdf(n, middle)[seen] > 1.0 - confidence:
            low = middle
        else:
            high = middle
    return high


def quantile_interval(n: int, q: float, confidence: float = 0.95) -> tuple[Optional[int], Optional[int]]:
    """Where the ``q``-quantile of a result lies, from ``n`` sampled arms: indices ``(low, high)``
    into the ``n`` values sorted, such that ``[sorted[low], sorted[high]]`` covers the true quantile
    with probability at least ``confidence`` whatever the distribution (the count of values below
    it is Binomial(n, q); each side gets at most half of ``1 − confidence``). ``None`` on a side
    that ``n`` values cannot bound: above the 95th percentile at 95 % takes at least 72 arms."""
    n = _integer(n, "n", 1, "an integer >= 1 (the number of sampled arms)")
    q = _share(q, "q", "a quantile's level")
    confidence = _share(confidence, "confidence", "a probability")
    cdf = _binomial_cdf(n, q)[:n]
    tail = 0.5 * (1.0 - confidence)
    below = np.nonzero(cdf <= tail)[0]
    above = np.nonzero(cdf >= 1.0 - tail)[0]
    return (int(below[-1]) if len(below) else None, int(above[0]) if len(above) else None)


SMOLT_TANK_UNITS = {
    "tip_error_rms_m": "m",
    "tip_error_max_m": "m",
    "off_line_max_m": "m",
    "joint_error_max_rad": "rad",
    "peak_torque_Nm": "N*m",
    "peak_torque_ratio": "1",
    "saturated_periods": "1",
    "diverged": "1",
}
"""The fields of :class:`SmoltTank`'s results and their units."""

_TANK_TASKS: dict[tuple[bytes, float], Any] = {}
"""The task's lines and reference per (nominal robot, dt), computed once per process: they are the
same for every sampled arm (the kinematics are not sampled)."""


@dataclasses.dataclass(frozen=True)
class SmoltTank:
    """Scenario 4's task as a Monte Carlo task: the sampled arm in fresh water down the line to the
    tank floor, the smolt picked up, back up — computed torque with scenario 4's gains at ``dt``
    with ``integrator`` — but the controller computes with the nominal arm (the documents' model
    the user has; with the plant's own model, computed torque would track any sample exactly).

    Returns, per arm: ``tip_error_rms_m``, ``tip_error_max_m`` (m, the jaw tip to the reference
    point at the same instant, as scenario 4 reports), ``off_line_max_m`` (m, to the line itself),
    ``joint_error_max_rad``, ``peak_torque_Nm`` (6,: the largest |τ| per joint, N·m),
    ``peak_torque_ratio`` (the largest |τ| / effort limit), ``saturated_periods`` and ``diverged``
    (then the errors and torques are NaN)."""

    dt: float = 1e-3
    """s, the control period and output step (scenario 4's default)."""
    integrator: str = "auto"

    def __post_init__(self) -> None:
        if isinstance(self.dt, bool) or not isinstance(self.dt, numbers.Real) or not (math.isfinite(self.dt) and self.dt > 0):
            raise ValueError(f"SmoltTank.dt: expected a finite step > 0 s, got {self.dt!r}")
        choices = ("auto", "rk4", "semi_implicit_euler", "implicit_euler", "dormand_prince")
        if self.integrator not in choices:
            raise ValueError(f"SmoltTank.integrator: expected one of {choices}, got {self.integrator!r}")

    def __call__(self, arm: Robot, nominal: Robot) -> dict[str, Any]:
        water = nominal.copy()
        water.set_medium("fresh_water")
        if nominal.medium["density"] != water.medium["density"] or arm.medium["density"] != water.medium["density"]:
            raise ValueError(
                f"robot: expected the nominal arm in fresh water (the smolt tank), got density {nominal.medium['density']} kg/m³; "
                "call robot.set_medium('fresh_water') before run()"
            )
        key = (pickle.dumps(nominal), float(self.dt))
        if key not in _TANK_TASKS:
            if len(_TANK_TASKS) >= 8:
                _TANK_TASKS.clear()
            _TANK_TASKS[key] = tank_task(nominal, self.dt)
        task = _TANK_TASKS[key]
        done = pick_up(arm, task, self.integrator, controller_model=nominal)
        if done.diverged is not None or done.tau is None or done.tip_error is None or done.off_line is None or done.joint_error is None:
            nan = float("nan")
            return dict(
                tip_error_rms_m=nan, tip_error_max_m=nan, off_line_max_m=nan, joint_error_max_rad=nan,
                peak_torque_Nm=np.full(arm.dof, nan), peak_torque_ratio=nan, saturated_periods=0, diverged=True,
            )
        assert done.first is not None and done.second is not None
        peak = np.abs(done.tau).max(axis=0)
        return dict(
            tip_error_rms_m=float(np.sqrt(np.mean(done.tip_error**2))),
            tip_error_max_m=float(done.tip_error.max()),
            off_line_max_m=float(done.off_line.max()),
            joint_error_max_rad=float(done.joint_error.max()),
            peak_torque_Nm=peak,
            peak_torque_ratio=float((peak / arm.effort_limit).max()),
            saturated_periods=done.first.saturated_periods + done.second.saturated_periods,
            diverged=False,
        )
