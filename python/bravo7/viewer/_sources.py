"""What a replay plays: a ``Motion`` (times, joint states, torques where known), read from a
``Simulation``, an ``OptimalMotion``, an ``ArmLog`` (the Reach client's recording), a CSV that
bravo7 wrote (an ``ArmLog``'s, a scenario's) or an MCAP file of ``sensor_msgs/JointState``."""

from __future__ import annotations

import dataclasses
import os
import pathlib
import re
from typing import Any, Optional

import numpy as np

from .. import ArgumentError, InputTypeError, NonFiniteError, Robot, ShapeError


@dataclasses.dataclass(frozen=True)
class Motion:
    """A replay: ``t`` (N,) s, non-decreasing, from 0 or later; ``q`` (N, dof) rad in the robot's
    variables; ``tau`` (N, dof) N·m or None; ``source`` says where it came from."""

    t: np.ndarray
    q: np.ndarray
    tau: Optional[np.ndarray]
    source: str

    @property
    def duration(self) -> float:
        """Time from the first sample to the last, s."""
        return float(self.t[-1] - self.t[0])

    def index_at(self, time: float) -> int:
        """The sample shown at ``time`` (s from the first sample): the last one at or before it."""
        k = int(np.searchsorted(self.t, self.t[0] + time, side="right")) - 1
        return min(max(k, 0), len(self.t) - 1)


def checked(t: Any, q: Any, tau: Any, dof: int, source: str) -> Motion:
    """A ``Motion`` from arrays, checked against a robot of ``dof`` joints."""
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or len(t) == 0:
        raise ShapeError(f"{source}: expected times of shape (N,) with N >= 1, got {t.shape}")
    if q.ndim != 2 or q.shape != (len(t), dof):
        raise ShapeError(f"{source}: expected joint states of shape ({len(t)}, {dof}) for the robot's {dof} joints, got {q.shape}")
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        row = int(np.nonzero(~(np.isfinite(t) & np.isfinite(q).all(axis=1)))[0][0])
        raise NonFiniteError(f"{source}: expected finite times and joint states, got NaN or inf in row {row}")
    if np.any(np.diff(t) < 0):
        row = int(np.nonzero(np.diff(t) < 0)[0][0]) + 1
        raise ArgumentError(f"{source}: expected non-decreasing times, got t[{row}] = {t[row]:g} s after {t[row - 1]:g} s")
    if tau is not None:
        tau = np.asarray(tau, dtype=float)
        if tau.shape != q.shape:
            raise ShapeError(f"{source}: expected torques of the joint states' shape {q.shape}, got {tau.shape}")
    return Motion(t, q, tau, source)


def _csv_motion(path: pathlib.Path, robot: Robot, run: Optional[int] = None) -> Motion:
    """A CSV of bravo7's: a header row naming ``t [s]`` and ``q1 [rad]`` … (``ArmLog.to_csv``,
    scenario 10's), after any ``#`` comment lines, with a ``run`` column when it holds several runs
    (the scenarios' ``write_csv``: ``run`` picks one, default the first; the source names it and
    the count). Torques are read from ``tau1`` … or ``torque1`` … when present."""
    with open(path, encoding="utf-8") as f:
        lines = (line.strip() for line in f)
        header = next((line for line in lines if line and not line.startswith("#")), "")
    if not header:
        raise ArgumentError(f"source: {str(path)!r} has no header row, expected a CSV bravo7 wrote")
    names = [re.sub(r"\s*\[.*\]$", "", c.strip()) for c in header.split(",")]
    joints = [f"q{i + 1}" for i in range(robot.dof)]
    missing = [c for c in ["t"] + joints if c not in names]
    if missing:
        raise ArgumentError(
            f"source: {str(path)!r} has no column {missing[0]!r}: expected t and q1..q{robot.dof} for {robot.name}'s {robot.dof} joints (its header: {header[:120]!r})"
        )
    try:
        rows = np.loadtxt(path, delimiter=",", comments="#", skiprows=1 + _comment_lines(path), ndmin=2)
    except ValueError as e:
        raise ArgumentError(f"source: {str(path)!r} has a row that is not numbers: {e}") from None
    if rows.size == 0:
        raise ArgumentError(f"source: {str(path)!r} has a header but no data rows")
    if rows.shape[1] != len(names):
        raise ShapeError(f"source: {str(path)!r} has {rows.shape[1]} values per row, expected {len(names)}, one per header column")
    source = f"source {path.name}"
    if "run" in names:
        runs = rows[:, names.index("run")]
        present = list(dict.fromkeys(int(r) for r in runs))
        chosen = present[0] if run is None else run
        if chosen not in present:
            raise ArgumentError(f"run: expected one of the runs {present} of {path.name}, got {run!r}")
        rows = rows[runs == chosen]
        source += f" (run {chosen} of runs {present})"
    elif run is not None:
        raise ArgumentError(f"run: {path.name} holds one run (no 'run' column), got run={run!r}")
    column = {n: rows[:, k] for k, n in enumerate(names)}
    for prefix in ("tau", "torque"):
        torques = [f"{prefix}{i + 1}" for i in range(robot.dof)]
        if all(c in column for c in torques):
            tau = np.column_stack([column[c] for c in torques])
            break
    else:
        tau = None
    return checked(column["t"], np.column_stack([column[j] for j in joints]), tau, robot.dof, source)


def _comment_lines(path: pathlib.Path) -> int:
    """How many ``#`` lines come before the header row."""
    count = 0
    with open(path, encoding="utf-8") as f:
        for line in f:
            if not line.startswith("#"):
                break
            count += 1
    return count


def motion_of(source: Any, robot: Robot, run: Optional[int] = None) -> Motion:
    """The ``Motion`` of ``source`` for ``robot`` (see the module's docstring for what it reads);
    ``run`` picks one run of a scenario's CSV."""
    if run is not None and not (isinstance(source, (str, os.PathLike)) and pathlib.Path(source).suffix.lower() == ".csv"):
        raise ArgumentError(f"run: picks a run of a scenario's CSV, got run={run!r} with a {type(source).__name__}")
    from .._bravo7 import OptimalMotion, Simulation

    if isinstance(source, Motion):
        return checked(source.t, source.q, source.tau, robot.dof, source.source)
    if isinstance(source, Simulation):
        return checked(source.t, source.q, source.tau, robot.dof, "a Simulation")
    if isinstance(source, OptimalMotion):
        return checked(source.t, source.q, np.vstack([source.tau, source.tau[-1:]]) if len(source.tau) == len(source.t) - 1 else None, robot.dof, "an OptimalMotion")
    if hasattr(source, "q_command") and hasattr(source, "torque"):  # bravo7.reach.ArmLog
        return checked(source.t, source.q, source.torque, robot.dof, "an ArmLog")
    if isinstance(source, (str, os.PathLike)):
        path = pathlib.Path(source)
        if not path.is_file():
            raise ArgumentError(f"source: expected a CSV or MCAP file, got {str(path)!r}, which is not a file")
        if path.suffix.lower() == ".mcap":
            from ..mcap import read_joint_log

            log = read_joint_log(path)
            names = list(log.joint_names)
            if sorted(names) != sorted(robot.joint_names) or log.q is None:
                raise ArgumentError(
                    f"source: {path.name}'s /joint_states name {names}{'' if log.q is not None else ' with no positions'}, "
                    f"expected {robot.name}'s joints {robot.joint_names} (pass the robot the log was recorded with)"
                )
            order = [names.index(n) for n in robot.joint_names]  # the messages' columns in the robot's order
            tau = None if log.effort is None else log.effort[:, order]
            return checked(log.t - log.t[0], log.q[:, order], tau, robot.dof, f"source {path.name}")
        return _csv_motion(path, robot, run)
    if isinstance(source, tuple) and len(source) in (2, 3):
        return checked(source[0], source[1], source[2] if len(source) == 3 else None, robot.dof, "source (t, q[, tau])")
    raise InputTypeError(
        f"source: expected a Simulation, OptimalMotion, ArmLog, a CSV or MCAP path, or a tuple (t, q[, tau]), got {type(source).__name__}"
    )
