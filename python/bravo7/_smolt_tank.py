"""The smolt-tank task, shared by scenario 4 (``bravo7.scenarios.smolt_tank``) and the Monte Carlo
(``bravo7.montecarlo.SmoltTank``): the stowed pose and the line down to the tank floor, the task's
reference computed once, the pick-up under computed torque, and what they use (the computed-torque
gains, the re-mapping of the thesis's variables to a model's, a run that reports its divergence, the
wrapped joint error). It sits below both: it imports neither ``scenarios`` nor ``montecarlo``, and
``scenarios.common`` and ``scenarios.smolt_tank`` re-export its names where they were before."""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from . import ComputedTorque, DivergenceError, Robot, SampledPath, Simulation

CT_KP, CT_KD = 100.0, 20.0
"""Computed torque: 1/s², 1/s — every joint's error obeys e'' + 20 e' + 100 e = 0 (critically
damped at 10 rad/s)."""


def _bravo7_offsets(physical: Robot) -> np.ndarray:
    """The 2020 table's joint offsets θ (the rows the thesis's Table 6.2 has without them)."""
    table = physical.dh_table
    assert table is not None, "the bravo7 preset is built from a DH table"
    return np.asarray(table["theta"][: physical.dof], float)


def _encoder(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    mapping = robot.encoder_map
    if mapping is None:
        raise ValueError(f"model {robot.name!r} has no encoder map to relate it to the thesis's variables")
    return mapping


def _remap(q: np.ndarray, source: Robot, target: Robot) -> np.ndarray:
    """``source``'s variables (rows of ``q``) as ``target``'s, through the arm's joint readings:
    each model has ``q = sign · reading + offset``."""
    (sign_s, offset_s), (sign_t, offset_t) = _encoder(source), _encoder(target)
    return sign_t * ((np.asarray(q, float) - offset_s) / sign_s) + offset_t


def thesis_to_model(robot: Robot, q_thesis: np.ndarray) -> np.ndarray:
    """The thesis's joint variables as ``robot``'s: the same physical pose.

    The thesis's Table 6.2 is the 2020 table without its joint offsets, so for ``bravo7``
    ``q = q_thesis - theta_offset``; other models go through the arm's joint readings
    (``bravo7``'s encoder map, then ``robot``'s).
    """
    physical = Robot.bravo7()
    q_bravo7 = np.asarray(q_thesis, float) - _bravo7_offsets(physical)
    if robot.name == "bravo7":
        return q_bravo7
    if robot.name == "thesis":
        return np.asarray(q_thesis, float)
    return _remap(q_bravo7, physical, robot)


def model_to_thesis(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Inverse of :func:`thesis_to_model` (rows of ``q``)."""
    physical = Robot.bravo7()
    q = np.asarray(q, float)
    if robot.name == "thesis":
        return q
    if robot.name != "bravo7":
        q = _remap(q, robot, physical)
    return q + _bravo7_offsets(physical)


def _run(robot: Robot, q0, qd0, t_end, **kwargs) -> tuple[Optional[Simulation], Optional[str]]:
    """A simulation, or the divergence message (an honest result, reported, not hidden)."""
    sim, diverged = _run_to_divergence(robot, q0, qd0, t_end, **kwargs)
    return (None, diverged) if diverged else (sim, None)


def _run_to_divergence(robot: Robot, q0, qd0, t_end, **kwargs) -> tuple[Optional[Simulation], Optional[str]]:
    """A simulation and, when it diverged, the message; the simulation is then the run up to its
    divergence (``DivergenceError.simulation``), to be drawn as far as it went."""
    try:
        return robot.simulate(q0, qd0, t_end, **kwargs), None
    except DivergenceError as e:
        return getattr(e, "simulation", None), str(e)


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2 * np.pi) - np.pi


def _joint_error(robot: Robot, q: np.ndarray, q_goal: np.ndarray) -> np.ndarray:
    """``q − q_goal``, wrapped to [−π, π) on continuous joints (as the controllers wrap theirs)."""
    e = np.asarray(q, float) - q_goal
    continuous = np.array(robot.continuous, bool)
    e[..., continuous] = _wrap(e[..., continuous])
    return e


STOWED_Q = np.array([-2.682, 2.404, 2.294, 2.862, 1.642, 2.972])
"""``bravo7`` variables: folded, jaws pointing down (16° from vertical), the jaw tip 0.47 m from the
base axis at the base's height. Chosen from seeded random configurations for a vertical line down
that keeps every joint within its limits and under its speed limit."""
TANK_DEPTH = 0.40
"""m. The pick-up point lies this far below the stowed jaw tip (near the floor of the tank)."""
SMOLT_MASS = 0.5
"""kg, the dead fish after the grasp."""
SMOLT_DENSITY = 1070.0
"""kg/m³. Fish tissue is denser than water (~1050-1100 kg/m³); a dead smolt that has lost its swim
bladder's air sinks, which is why it lies on the floor."""


TRAVEL = 6.0
"""s, each way along the line; at 3 s joint 5 would exceed its 45 °/s."""
HOLD = 1.0
"""s at rest at the floor (the grasp) and at the end."""


def line_ends(robot: Robot, depth: float = TANK_DEPTH) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The task's line for ``robot`` (a Bravo 7 model): the stowed configuration ``STOWED_Q`` in its
    variables, the stowed jaw-tip pose, and the pose ``depth`` m straight below it (4 × 4 each)."""
    stowed_q = thesis_to_model(robot, model_to_thesis(Robot.bravo7(), STOWED_Q))
    stowed = robot.fk(stowed_q)
    floor = stowed.copy()
    floor[2, 3] -= depth
    return stowed_q, stowed, floor


@dataclasses.dataclass
class TankTask:
    """The smolt-tank task's motion for one model and control period, computed once and shared by
    every run of it (scenario 4's, and each sampled arm of scenario 8): the line's ends, the two
    Cartesian lines, and the reference at every output sample of a run."""

    stowed_q: np.ndarray
    """rad, the start (``STOWED_Q`` in the model's variables)."""
    stowed: np.ndarray
    """4 × 4, the stowed jaw-tip pose."""
    floor: np.ndarray
    """4 × 4, the pick-up pose ``TANK_DEPTH`` m below it."""
    down: SampledPath
    up: SampledPath
    dt: float
    """s, the control period and output step."""
    q_ref: np.ndarray
    """(N, dof) rad: the reference where the run's samples are (down and grasp, then up without the
    repeated sample at the grasp's end)."""
    tip_ref: np.ndarray
    """(N, 3) m: the jaw tip at ``q_ref``."""

    @property
    def leg(self) -> float:
        """s, each of the two simulated legs: the line and the hold after it."""
        return TRAVEL + HOLD


def _interpolate(path: SampledPath, t: np.ndarray) -> np.ndarray:
    """The path's positions at times ``t`` (held at its ends), linearly between its samples."""
    return np.column_stack([np.interp(t, path.t, path.q[:, j]) for j in range(path.q.shape[1])])


def tank_task(robot: Robot, dt: float = 1e-3) -> TankTask:
    """The task for ``robot`` (a Bravo 7 model; only its kinematics matter) at steps of ``dt`` s.
    Raises ``TrajectoryError`` when a line cannot be followed."""
    stowed_q, stowed, floor = line_ends(robot)
    down = robot.cartesian_line(stowed_q, floor, TRAVEL, dt=dt)
    # The way up starts where the line down ends (the payload changes no kinematics).
    up = robot.cartesian_line(down.q[-1], stowed, TRAVEL, dt=dt)
    # The times simulate() reports for each leg: k·dt up to round(t_end/dt)·dt.
    t = dt * np.arange(int(round((TRAVEL + HOLD) / dt)) + 1)
    # The lines' own linear interpolation (SampledPath.sample, to 1e-15 rad), vectorised: one
    # sample() call per instant would cost 2 s here.
    q_ref = np.vstack([_interpolate(down, t), _interpolate(up, t[1:])])
    return TankTask(stowed_q, stowed, floor, down, up, dt, q_ref, robot.fk(q_ref)[:, :3, 3])


def with_smolt(robot: Robot) -> Robot:
    """A copy of ``robot`` carrying the smolt (``SMOLT_MASS`` at the tool origin, its volume)."""
    carrying = robot.copy()
    carrying.set_payload(SMOLT_MASS, com=[0.0, 0.0, 0.0], volume=SMOLT_MASS / SMOLT_DENSITY)
    return carrying


@dataclasses.dataclass
class PickUp:
    """One run of the task: down and grasp, then up with the smolt, and its tracking.

    When a leg diverged, ``diverged`` says which and why, and only the legs before it are set."""

    diverged: Optional[str]
    first: Optional[Simulation] = None
    second: Optional[Simulation] = None
    t: Optional[np.ndarray] = None
    q: Optional[np.ndarray] = None
    qd: Optional[np.ndarray] = None
    tau: Optional[np.ndarray] = None
    """(N, dof) N·m; row k acts from sample k to k + 1."""
    tip: Optional[np.ndarray] = None
    tip_error: Optional[np.ndarray] = None
    """(N,) m, the jaw tip's distance to the reference point at the same instant."""
    off_line: Optional[np.ndarray] = None
    """(N,) m, the jaw tip's distance to the line itself."""
    joint_error: Optional[np.ndarray] = None
    """(N,) rad, the largest joint's |q − q_ref| (wrapped on continuous joints)."""


def pick_up(robot: Robot, task: TankTask, integrator: str = "auto", controller_model: Optional[Robot] = None) -> PickUp:
    """The task run on ``robot`` (in fresh water) under computed torque (``CT_KP``, ``CT_KD``), the
    smolt picked up at the floor, hard stops and saturation on. The controller computes with
    ``controller_model`` (its smolt added after the grasp) when given, else with the plant's own
    model exactly (scenario 4). Kinematics are ``task``'s: ``robot`` must share them."""
    options = dict(dt=task.dt, integrator=integrator)
    law = ComputedTorque(CT_KP, CT_KD, task.down, model=controller_model)
    first, diverged = _run(robot, task.stowed_q, np.zeros(robot.dof), task.leg, controller=law, **options)
    if first is None:
        return PickUp(f"Diverged on the way down: {diverged}")
    carrying = with_smolt(robot)
    law = ComputedTorque(CT_KP, CT_KD, task.up, model=None if controller_model is None else with_smolt(controller_model))
    second, diverged = _run(carrying, first.q[-1], first.qd[-1], task.leg, controller=law, **options)
    if second is None:
        return PickUp(f"Diverged on the way up: {diverged}", first)
    t = np.concatenate([first.t, first.t[-1] + second.t[1:]])
    q = np.vstack([first.q, second.q[1:]])
    qd = np.vstack([first.qd, second.qd[1:]])
    # tau row k acts from sample k to k+1: the first run's last row (its final command) never acted.
    tau = np.vstack([first.tau[:-1], second.tau])
    tip = robot.fk(q)[:, :3, 3]
    tip_error = np.linalg.norm(tip - task.tip_ref, axis=1)  # against where the reference is at that instant
    axis = (task.floor[:3, 3] - task.stowed[:3, 3]) / TANK_DEPTH
    offset = tip - task.stowed[:3, 3]
    off_line = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)  # distance to the line itself
    joint_error = np.abs(_joint_error(robot, q, task.q_ref)).max(axis=1)
    return PickUp(None, first, second, t, q, qd, tau, tip, tip_error, off_line, joint_error)
