"""What the scenarios share: settings, reports, the thesis's states, the re-mapping between models'
variables, simulation runs and the closed-loop metrics. The re-mapping, the runs, the joint error and
the computed-torque gains live in ``bravo7._smolt_tank`` (the smolt-tank task needs them, and the
Monte Carlo needs the task without the scenarios); they are re-exported here."""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import math
import numbers
import os
import pathlib
import time
from typing import Any, Iterator, Optional

import numpy as np

from .. import Robot, Simulation
from .._scenario_models import SCENARIO_MODELS
from .._smolt_tank import (  # noqa: F401  (re-exported: the scenarios import them from here)
    CT_KD,
    CT_KP,
    _joint_error,
    _run,
    _run_to_divergence,
    _wrap,
    model_to_thesis,
    thesis_to_model,
)

Q_D = np.array([0.0, math.pi / 2, 0.0, 0.0, math.pi / 2, 0.0])
"""The thesis's zero configuration (eq. 7.11), in its variables."""

THESIS_INITIAL_STATES = {
    "sim1": Q_D.copy(),  # eq. 7.15
    "sim2": Q_D + np.array([0.0, 0.5, 0.0, 0.0, 0.5, 0.0]),  # eq. 7.17
    "sim3": np.array([0.0, math.pi / 2, 0.0, math.pi / 2, math.pi / 2, math.pi / 2]),  # eq. 7.19
}


@dataclasses.dataclass
class Settings:
    """What the command line may override (``--model``, ``--medium``, ``--integrator``, ``--dt``,
    ``--arms``).
    ``model`` is one of ``SCENARIO_MODELS``."""

    model: str = "bravo7"
    medium: str = "fresh_water"
    integrator: str = "auto"
    """``auto``: what the model needs (``robot.default_integrator``: implicit Euler for stiff joint
    friction such as ``bravo7_mk2``'s, RK4 otherwise)."""
    dt: float = 1e-3
    quick: bool = False
    """A shortened run (short horizons, few frames, 20,000 workspace samples) for tests."""
    arms: Optional[int] = None
    """Sampled arms of scenario 8 (``--arms``); ``None``: its default (``monte_carlo.SAMPLES``, or
    ``monte_carlo.QUICK_SAMPLES`` on a quick run)."""

    def __post_init__(self) -> None:
        if self.model not in SCENARIO_MODELS:
            raise ValueError(
                f"model: expected one of {list(SCENARIO_MODELS)} (the scenarios use the thesis's Bravo 7 poses), got {self.model!r}"
            )
        if self.arms is not None:
            expected = "an integer >= 1 (the sampled arms of scenario 8) or None (its default)"
            if isinstance(self.arms, bool) or not isinstance(self.arms, numbers.Integral):
                raise TypeError(f"arms: expected {expected}, got {self.arms!r} ({type(self.arms).__name__})")
            if self.arms < 1:
                raise ValueError(f"arms: expected {expected}, got {self.arms!r}")

    def horizon(self, seconds: float) -> float:
        return min(seconds, 1.0) if self.quick else seconds

    def sim_options(self) -> dict[str, Any]:
        return dict(dt=self.dt, integrator=self.integrator)

    def integrator_for(self, robot: Robot) -> str:
        """The integrator the runs of ``robot`` use, as the reports name it."""
        return f"{robot.default_integrator} (auto)" if self.integrator == "auto" else self.integrator


@dataclasses.dataclass
class Timing:
    """What one scenario cost, s: its wall time, and the CPU time (user + system) of the process that
    ran it and of the worker processes it started and waited for (the Monte Carlo's pool). Other jobs
    on the cores lengthen the wall time most, but CPU time too (shared caches and memory)."""

    wall: float
    cpu: float
    workers_cpu: float
    beside: bool = False
    """Whether it ran in a worker process beside another scenario (``run_all`` runs the scenarios
    that time nothing two at a time on two or more cores)."""


_OPENBLAS_THREADS = [
    ("scipy_openblas_set_num_threads64_", "scipy_openblas_get_num_threads64_"),  # NumPy's wheels
    ("scipy_openblas_set_num_threads", "scipy_openblas_get_num_threads"),  # SciPy's wheels
    ("openblas_set_num_threads64_", "openblas_get_num_threads64_"),
    ("openblas_set_num_threads", "openblas_get_num_threads"),  # a system OpenBLAS
]


def _openblas_libraries() -> list[str]:
    """The OpenBLAS libraries loaded in this process (NumPy's, SciPy's once imported), from
    ``/proc/self/maps``: on Linux only, elsewhere none."""
    try:
        with open("/proc/self/maps") as maps:
            fields = [line.split(maxsplit=5) for line in maps]
    except OSError:
        return []
    paths = {f[5].strip() for f in fields if len(f) == 6}
    return sorted(p for p in paths if "openblas" in os.path.basename(p).lower() and ".so" in os.path.basename(p))


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[None]:
    """OpenBLAS on one thread while the scenarios compute, as it was afterwards. Their linear algebra
    is on small matrices (the identification's Newton systems of ~130 unknowns, SVDs of 600 × 86
    regressors), where a second BLAS thread gains little, and when other jobs share the cores each
    call waits for a BLAS thread that is not running: with other builds on this 2-core machine a
    130 × 130 solve took 16 ms of CPU instead of 0.33 ms, and the identification's excitation and fit
    206 s instead of 27 s (the same results, to the printed digits).
    Best effort: another BLAS (MKL, Accelerate) or a platform without ``/proc`` is left as it is."""
    try:  # SciPy's own OpenBLAS (the identification's QR and triangular solves) is loaded with it
        import scipy.linalg  # noqa: F401
    except ImportError:
        pass
    restore = []
    for path in _openblas_libraries():
        try:
            library = ctypes.CDLL(path)
        except OSError:
            continue
        for set_name, get_name in _OPENBLAS_THREADS:
            if hasattr(library, set_name) and hasattr(library, get_name):
                set_threads, get_threads = getattr(library, set_name), getattr(library, get_name)
                set_threads.argtypes, set_threads.restype, get_threads.restype = [ctypes.c_int], None, ctypes.c_int
                restore.append((set_threads, get_threads()))
                set_threads(1)
                break
    try:
        yield
    finally:
        for set_threads, threads in restore:
            set_threads(threads)


def _clock() -> tuple[float, float, float]:
    """Now: wall clock, this process's CPU time and its waited-for children's (``os.times``), s."""
    times = os.times()
    return time.perf_counter(), times.user + times.system, times.children_user + times.children_system


def _since(start: tuple[float, float, float]) -> Timing:
    """The :class:`Timing` from ``start`` (a :func:`_clock` reading) to now."""
    end = _clock()
    return Timing(end[0] - start[0], end[1] - start[1], end[2] - start[2])


@dataclasses.dataclass
class Report:
    """What a scenario returns: a title, markdown lines for the summary, and the files it wrote;
    ``run_all`` adds what it cost."""

    name: str
    title: str
    lines: list[str]
    files: list[pathlib.Path]
    timing: Optional[Timing] = None


def _physical(settings: Settings, medium: str) -> Robot:
    robot = Robot.preset(settings.model)
    robot.set_medium(medium)
    return robot


def _metrics(robot: Robot, sim: Simulation, q_goal: np.ndarray, tail: float) -> dict[str, Any]:
    e = _joint_error(robot, sim.q, q_goal)
    e0 = np.abs(e[0])
    band = max(0.02 * e0.max(), 1e-3)
    outside = np.nonzero(np.abs(e).max(axis=1) > band)[0]
    if len(outside) == 0:
        settling: Any = 0.0
    elif outside[-1] == len(sim.t) - 1:
        settling = None  # still outside the band at the end
    else:
        settling = float(sim.t[outside[-1] + 1])
    overshoot = 0.0
    for i in np.nonzero(e0 > 1e-6)[0]:
        overshoot = max(overshoot, float((-e[:, i] * np.sign(e[0, i])).max() / e0[i] * 100))
    last = sim.t >= sim.t[-1] - tail
    ratio = np.abs(sim.tau) / robot.effort_limit
    return dict(
        settling=settling,
        overshoot=max(overshoot, 0.0),
        steady=float(np.abs(e[last]).max()),
        peak=float(ratio.max()),
        peak_joint=int(np.unravel_index(ratio.argmax(), ratio.shape)[1]) + 1,
        saturated=sim.saturated_periods,
    )
