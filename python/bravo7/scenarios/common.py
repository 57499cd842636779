"""What the scenarios share: settings, reports, the thesis's states, the re-mapping between models'
variables, simulation runs and the closed-loop metrics. The re-mapping, the runs, the joint error and
the computed-torque gains live in ``bravo7._smolt_tank`` (the smolt-tank task needs them, and the
Monte Carlo needs the task without the scenarios); they are re-exported here."""

from __future__ import annotations

import dataclasses
import math
import pathlib
from typing import Any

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
    """What the command line may override (``--model``, ``--medium``, ``--integrator``, ``--dt``).
    ``model`` is one of ``SCENARIO_MODELS``."""

    model: str = "bravo7"
    medium: str = "fresh_water"
    integrator: str = "auto"
    """``auto``: what the model needs (``robot.default_integrator``: implicit Euler for stiff joint
    friction such as ``bravo7_mk2``'s, RK4 otherwise)."""
    dt: float = 1e-3
    quick: bool = False
    """A shortened run (short horizons, few frames, 20,000 workspace samples) for tests."""

    def __post_init__(self) -> None:
        if self.model not in SCENARIO_MODELS:
            raise ValueError(
                f"model: expected one of {list(SCENARIO_MODELS)} (the scenarios use the thesis's Bravo 7 poses), got {self.model!r}"
            )

    def horizon(self, seconds: float) -> float:
        return min(seconds, 1.0) if self.quick else seconds

    def sim_options(self) -> dict[str, Any]:
        return dict(dt=self.dt, integrator=self.integrator)

    def integrator_for(self, robot: Robot) -> str:
        """The integrator the runs of ``robot`` use, as the reports name it."""
        return f"{robot.default_integrator} (auto)" if self.integrator == "auto" else self.integrator


@dataclasses.dataclass
class Report:
    """What a scenario returns: a title, markdown lines for the summary, and the files it wrote."""

    name: str
    title: str
    lines: list[str]
    files: list[pathlib.Path]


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
