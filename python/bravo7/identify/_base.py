"""Base parameters: the combinations of the model's parameters that the joint torques determine."""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from .. import Robot

ZERO_COLUMN = 1e-10
"""A column whose norm is below this fraction of the largest column's is zero: no torque depends
on the parameter."""
RANK_TOLERANCE = 1e-8
"""After scaling every column to unit norm, a QR pivot below this fraction of the first ends the
rank: the remaining columns are combinations of the ones before (structural dependencies give
~1e-13 here; the weakest physical column of the shipped models, a drag coefficient, ~1e-3)."""


@dataclasses.dataclass(frozen=True)
class BaseParameters:
    """The base parameters of a robot: ``beta = E @ pi`` with ``E`` (r, p); ``Y @ pi == Y[:, independent] @ beta``
    for every state. ``names`` (r,) are the independent columns' names (each base parameter is that
    parameter plus the combination of the dependent ones listed by :meth:`describe`);
    ``unidentifiable`` maps every other parameter to the reason."""

    names: list[str]
    independent: np.ndarray
    E: np.ndarray
    unidentifiable: dict[str, str]
    parameter_names: list[str]
    parameter_units: list[str]
    tolerance: float
    samples: int

    @property
    def count(self) -> int:
        """Number of base parameters ``r``."""
        return len(self.names)

    def beta(self, pi: np.ndarray) -> np.ndarray:
        """The base parameters of a full parameter vector ``pi`` (p,)."""
        return self.E @ np.asarray(pi, dtype=float)

    def describe(self, k: int, terms: int = 4) -> str:
        """Base parameter ``k`` as a formula: ``mx2 + 0.312 m3 + ...`` (the largest ``terms``)."""
        row = self.E[k]
        order = [int(i) for i in np.argsort(-np.abs(row)) if abs(row[i]) > 1e-12 and i != self.independent[k]]
        text = self.names[k]
        for i in order[:terms]:
            sign = "+" if row[i] > 0 else "−"
            text += f" {sign} {abs(row[i]):.4g} {self.parameter_names[i]}"
        if len(order) > terms:
            text += f" + ({len(order) - terms} more)"
        return text


INERTIAL = ("mass", "first_moment", "inertia")
"""The ten inertial parameters' kinds (``parameter_info``), in their column order."""


def joint_columns(info: list, dof: int, kinds: tuple) -> np.ndarray:
    """The columns of each joint's parameters of ``kinds`` (as ``Robot.parameter_info`` names them),
    shape ``(dof, k)``, in column order: the layout read from the robot, not assumed."""
    return np.array([[c for c, i in enumerate(info) if i["joint"] == j and i["body"] is None and i["kind"] in kinds] for j in range(dof)])


def _random_states(robot: Robot, count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    q = rng.uniform(lo, hi, (count, robot.dof))
    vmax = np.where(np.isfinite(robot.velocity_limit), robot.velocity_limit, 2.0)
    qd = rng.uniform(-vmax, vmax, (count, robot.dof))
    qdd = rng.uniform(-5.0, 5.0, (count, robot.dof))
    return q, qd, qdd


def base_parameters(robot: Robot, samples: int = 2000, seed: int = 0, tolerance: float = RANK_TOLERANCE, states: Optional[tuple] = None) -> BaseParameters:
    """The base parameters of ``robot`` (in its medium): the regressor stacked over ``samples``
    seeded random states (positions uniform in the limits, speeds up to the speed limits,
    accelerations up to 5 rad/s²), zero columns removed, the rest scaled to unit norm and
    decomposed by QR with column pivoting (``scipy.linalg.qr``); the rank is where a pivot falls
    below ``tolerance`` × the first. ``states``: (q, qd, qdd) arrays to use instead."""
    from scipy import linalg

    q, qd, qdd = states if states is not None else _random_states(robot, samples, np.random.default_rng(seed))
    y = robot.regressor(q, qd, qdd)
    names, units = robot.parameter_names, robot.parameter_units
    info = robot.parameter_info
    p = y.shape[1]
    norms = np.linalg.norm(y, axis=0)
    nonzero = np.flatnonzero(norms > ZERO_COLUMN * norms.max())
    ys = y[:, nonzero] / norms[nonzero]
    _, r, perm = linalg.qr(ys, mode="economic", pivoting=True)
    diag = np.abs(np.diag(r))
    rank = int((diag > tolerance * diag[0]).sum())
    ind_s, dep_s = perm[:rank], perm[rank:]
    # Scaled: Ys[:, dep] = Ys[:, ind] Ks; unscaled K = D_ind^-1 Ks D_dep.
    ks = linalg.solve_triangular(r[:rank, :rank], r[:rank, rank:]) if dep_s.size else np.zeros((rank, 0))
    ind, dep = nonzero[ind_s], nonzero[dep_s]
    k = ks / norms[ind][:, None] * norms[dep][None, :]
    order = np.argsort(ind)
    ind, k = ind[order], k[order]
    e = np.zeros((rank, p))
    e[np.arange(rank), ind] = 1.0
    e[:, dep] = k
    if dep.size:
        worst = np.abs(y[:, dep] - y[:, ind] @ k).max() / max(np.abs(y).max(), 1.0)
        if worst > 1e-6:
            raise RuntimeError(f"base parameters: the dependent columns are not combinations of the base ones (residual {worst:.2e})")
    fluid = {"buoyancy_mass", "buoyancy_moment", "drag_normal", "drag_axial", "drag_linear", "added_mass"}
    unidentifiable = {}
    for i in range(p):
        if norms[i] <= ZERO_COLUMN * norms.max():
            if info[i]["kind"] in fluid and robot.medium["density"] == 0:
                unidentifiable[names[i]] = "no torque depends on it in this medium (no fluid: density 0)"
            else:
                unidentifiable[names[i]] = "no torque depends on it at any state (its column is zero)"
    for c, i in enumerate(dep):
        into = [names[ind[j]] for j in np.argsort(-np.abs(k[:, c]))[:3] if abs(k[j, c]) > 1e-12]
        unidentifiable[names[i]] = "enters the torques only in combination: identified inside " + ", ".join(into)
    return BaseParameters(
        names=[names[i] for i in ind],
        independent=ind,
        E=e,
        unidentifiable=unidentifiable,
        parameter_names=list(names),
        parameter_units=list(units),
        tolerance=tolerance,
        samples=int(q.shape[0]),
    )


def condition_number(y_base: np.ndarray) -> float:
    """The condition number of a (stacked) base regressor with its columns scaled to unit norm
    (invariant to the parameters' units, and within √r of the best any column scaling reaches)."""
    norms = np.linalg.norm(y_base, axis=0)
    if not (norms > 0).all():
        return float("inf")
    s = np.linalg.svd(y_base / norms, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
