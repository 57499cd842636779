"""Excitation trajectories: periodic Fourier series per joint (Swevers et al., IEEE T-RA 1997) that
stay inside the position, velocity and acceleration limits and out of the base, optimised for the
condition number of the stacked base regressor."""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from .. import ArgumentError, Robot
from ._base import BaseParameters, base_parameters, condition_number


@dataclasses.dataclass(frozen=True)
class Excitation:
    """``q_j(t) = q0_j + Σ_l a_jl / (ω l) sin(ω l t) − b_jl / (ω l) cos(ω l t)``, ``ω = 2π f``
    (``base_frequency`` f Hz, harmonics l = 1..H): periodic with period ``1 / f``, at rest (zero
    velocity and acceleration) at ``t = 0`` and every period. ``q0`` (dof,) rad; ``a``, ``b`` (dof, H)
    rad/s. ``condition_number``: of the column-scaled base regressor stacked over one period
    (``samples`` instants), the figure the optimisation lowered (``initial_condition_number``: the best
    random start's)."""

    base_frequency: float
    q0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    condition_number: float = float("nan")
    initial_condition_number: float = float("nan")
    samples: int = 0

    @property
    def period(self) -> float:
        """One period, s."""
        return 1.0 / self.base_frequency

    @property
    def harmonics(self) -> int:
        """Number of harmonics H."""
        return int(self.a.shape[1])

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd)`` at times ``t`` (N,) s, each (N, dof) (rad, rad/s, rad/s²)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        w = 2 * np.pi * self.base_frequency
        l = np.arange(1, self.harmonics + 1)
        phase = np.outer(t, w * l)  # (N, H)
        s, c = np.sin(phase), np.cos(phase)
        q = self.q0 + s @ (self.a / (w * l)).T - c @ (self.b / (w * l)).T
        qd = c @ self.a.T + s @ self.b.T
        qdd = -s @ (self.a * w * l).T + c @ (self.b * w * l).T
        return q, qd, qdd


def _coefficients(x: np.ndarray, dof: int, harmonics: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Free variables → (centre in [-1, 1] per joint, a, b) with the first harmonic chosen so that
    the trajectory is at rest at t = 0: Σ_l a_l = 0 and Σ_l l b_l = 0."""
    centre = np.tanh(x[:dof])
    free = x[dof:].reshape(dof, 2, harmonics - 1)
    a = np.concatenate([-free[:, 0].sum(axis=1, keepdims=True), free[:, 0]], axis=1)
    l = np.arange(2, harmonics + 1)
    b = np.concatenate([-(free[:, 1] * l).sum(axis=1, keepdims=True), free[:, 1]], axis=1)
    return centre, a, b


@dataclasses.dataclass
class _Bounds:
    lower: np.ndarray
    upper: np.ndarray
    speed: np.ndarray
    acceleration: float


def _feasible(centre: np.ndarray, a: np.ndarray, b: np.ndarray, f: float, bounds: _Bounds, t: np.ndarray) -> Excitation:
    """The trajectory scaled per joint so that its extremes on ``t`` respect the bounds, centred
    where the position range allows it."""
    shape = Excitation(f, np.zeros(a.shape[0]), a, b)
    dq, qd, qdd = shape.sample(t)
    span = bounds.upper - bounds.lower
    # Room for the oscillation: at most 45 % of the range on either side of the centre.
    peak = np.maximum(np.abs(dq).max(axis=0), 1e-12)
    # 0.1 % under the bounds: between the grid's instants (1000 a period) the extremes are higher
    # by at most ~1e-4 relative for 5 harmonics.
    safety = 0.999
    scale = safety * np.minimum.reduce(
        [
            np.ones_like(peak),
            0.45 * span / peak,
            bounds.speed / np.maximum(np.abs(qd).max(axis=0), 1e-12),
            bounds.acceleration / np.maximum(np.abs(qdd).max(axis=0), 1e-12),
        ]
    )
    a, b = a * scale[:, None], b * scale[:, None]
    lo, hi = dq.min(axis=0) * scale, dq.max(axis=0) * scale
    # Centre: anywhere that keeps [q0 + lo, q0 + hi] inside the limits, chosen by `centre` ∈ [-1, 1].
    first, last = bounds.lower - lo, bounds.upper - hi
    q0 = first + (centre + 1) / 2 * (last - first)
    return Excitation(f, q0, a, b)


def _base_violation(robot: Robot, q: np.ndarray, radius: float) -> float:
    """How far the arm enters the base: frames {2}.. and the tool inside the vertical cylinder of
    ``radius`` around the joint-1 axis below link frame {1}, summed squared depth (m²)."""
    frames = robot.fk_all(q)
    top = frames[:, 1, 2, 3]
    points = frames[:, 2:, :3, 3]
    inside = np.maximum(0.0, radius - np.linalg.norm(points[..., :2], axis=-1)) * (points[..., 2] < top[:, None])
    return float((inside**2).sum())


def excitation(
    robot: Robot,
    harmonics: int = 5,
    base_frequency: float = 0.1,
    *,
    speed_fraction: float = 0.8,
    max_acceleration: float = 2.0,
    limit_margin: float = 0.1,
    base_radius: float = 0.1,
    samples: int = 100,
    candidates: int = 16,
    iterations: int = 40,
    seed: int = 0,
    base: Optional[BaseParameters] = None,
) -> Excitation:
    """An excitation trajectory for ``robot`` in its medium: each joint a Fourier series of
    ``harmonics`` harmonics of ``base_frequency`` Hz (period ``1 / base_frequency`` s; repeat it for a
    longer log), within ``[lower + limit_margin, upper − limit_margin]`` (continuous or unlimited
    joints: ±π about their centre), under ``speed_fraction`` × the speed limits and
    ``max_acceleration`` rad/s², at rest at the start and end of every period, and with link frames
    {2}.. and the tool out of the base (a vertical cylinder of ``base_radius`` m about the joint-1
    axis, below link frame {1}). Optimised for the condition number of the column-scaled base
    regressor stacked over ``samples`` instants of a period: the best of ``candidates`` seeded random
    starts, then ``iterations`` of L-BFGS-B (numerical gradients) on ``log10(cond) + 100 × base
    intrusion (m²)``. Every returned trajectory is checked against the limits on a 10× finer grid."""
    from scipy import optimize

    dof = robot.dof
    if harmonics < 2:
        raise ArgumentError(f"harmonics: expected at least 2 (one is used to start at rest), got {harmonics}")
    if not (np.isfinite(base_frequency) and base_frequency > 0):
        raise ArgumentError(f"base_frequency: expected a positive frequency in Hz, got {base_frequency}")
    base = base or base_parameters(robot)
    lo_f, hi_f = np.isfinite(robot.lower), np.isfinite(robot.upper)
    lo_m, hi_m = robot.lower + limit_margin, robot.upper - limit_margin
    # A joint limited on one side only gets 2π from that side; an unlimited one ±π about 0.
    lower = np.where(lo_f, lo_m, np.where(hi_f, hi_m - 2 * np.pi, -np.pi))
    upper = np.where(hi_f, hi_m, np.where(lo_f, lo_m + 2 * np.pi, np.pi))
    if not (upper > lower).all():
        raise ArgumentError(f"limit_margin: {limit_margin} rad leaves no range on joints {np.flatnonzero(~(upper > lower)) + 1}")
    speed = speed_fraction * np.where(np.isfinite(robot.velocity_limit), robot.velocity_limit, 2.0)
    bounds = _Bounds(lower, upper, speed, max_acceleration)
    t = np.arange(samples) / (samples * base_frequency)
    fine = np.arange(10 * samples) / (10 * samples * base_frequency)
    ind = base.independent

    def build(x: np.ndarray) -> Excitation:
        return _feasible(*_coefficients(x, dof, harmonics), base_frequency, bounds, fine)

    def cost(x: np.ndarray) -> float:
        e = build(x)
        q, qd, qdd = e.sample(t)
        c = condition_number(robot.regressor(q, qd, qdd)[:, ind])
        return float(np.log10(min(c, 1e16)) + 100.0 * _base_violation(robot, q, base_radius))

    rng = np.random.default_rng(seed)
    starts = [np.concatenate([rng.uniform(-1, 1, dof), rng.normal(0, 0.3, dof * 2 * (harmonics - 1))]) for _ in range(candidates)]
    costs = [cost(x) for x in starts]
    x0 = starts[int(np.argmin(costs))]
    result = optimize.minimize(cost, x0, method="L-BFGS-B", options=dict(maxiter=iterations, maxfun=iterations * (x0.size + 1)))
    x = result.x if result.fun <= min(costs) else x0
    best = build(x)
    q, qd, qdd = best.sample(fine)
    tol = 1e-9
    if (q < lower - tol).any() or (q > upper + tol).any() or (np.abs(qd) > speed + tol).any() or (np.abs(qdd) > max_acceleration + tol).any():
        raise RuntimeError("excitation: the optimised trajectory leaves its bounds on the fine grid")
    q_t, qd_t, qdd_t = best.sample(t)
    cond = condition_number(robot.regressor(q_t, qd_t, qdd_t)[:, ind])
    return dataclasses.replace(best, condition_number=cond, initial_condition_number=10 ** min(costs), samples=samples)
