"""The physically consistent fit of the full parameters: the weighted least-squares objective and a
pull to the nominal model (a prior of one parameter scale), subject to every body's pseudo-inertia being positive definite and
the coefficients that cannot be negative being positive; a convex problem, solved by the barrier
method."""

from __future__ import annotations

import numpy as np

from .. import Robot
from ._base import INERTIAL, BaseParameters, joint_columns

REGULARISATION = 1.0
"""Weight of the pull of every parameter towards the nominal model's in the physically consistent
fit, per parameter scale ``s`` (its nominal size, or a floor by kind), against data rows in units of
the torque noise: a Gaussian prior of standard deviation ``s / λ`` about the nominal. With λ = 1
every parameter is a priori within its own size of the document's value (a drag coefficient of
1.2 within ±1.2): a parameter the log determines (σ ≪ s) is set by the data, moved from its WLS
value by about (σ/s)² of its distance from the nominal; one the log leaves undetermined (σ ≫ s)
stays within about ``s`` of the nominal instead of going where the noise takes it. The 0.01 used
before (a prior of 100 s) let ``bravo7``'s CD of link 1 reach 40–94 (nominal 1.2, no cylinder's);
with 1 it is 1.22 (true 1.23) and the held-out RMS errors of scenario 7 stay 0.001–0.005 N·m
(docs/identification.md)."""

_NON_NEGATIVE = {"coulomb", "viscous", "armature", "drag_normal", "drag_axial", "drag_linear", "added_mass"}


def _pseudo_inertia(pi10: np.ndarray) -> np.ndarray:
    """``J = [[Σ, h], [hᵀ, m]]`` with ``Σ = ½ tr(I) E − I`` (I about the origin): positive definite
    exactly when the mass, COM and inertia are those of a body of positive density — positive
    mass, positive-definite inertia about the COM with strict triangle inequalities (Wensing, Kim &
    Slotine, IEEE RA-L 2018). Linear in π10."""
    m, h = pi10[0], pi10[1:4]
    xx, xy, yy, xz, yz, zz = pi10[4:10]
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    j = np.zeros((4, 4))
    j[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    j[:3, 3] = j[3, :3] = h
    j[3, 3] = m
    return j


def _from_pseudo_inertia(j: np.ndarray) -> np.ndarray:
    """The inverse of :func:`_pseudo_inertia`: π10 = (m, h, Ixx, Ixy, Iyy, Ixz, Iyz, Izz)."""
    sigma = j[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return np.array([j[3, 3], *j[:3, 3], inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2], inertia[1, 2], inertia[2, 2]])


_J_BASIS = np.array([_pseudo_inertia(e) for e in np.eye(10)])
"""∂J/∂π10_k (10, 4, 4): J is linear in the ten inertial parameters."""


def _parameter_scales(robot: Robot, pi: np.ndarray) -> np.ndarray:
    """A scale per parameter (its nominal size, or a floor by kind): the units of the fit's variables
    and of the pull towards the nominal model."""
    floors = dict(
        mass=0.1,
        first_moment=0.01,
        inertia=1e-3,
        buoyancy_mass=0.1,
        buoyancy_moment=0.01,
        coulomb=0.1,
        viscous=0.1,
        armature=1e-3,
        drag_normal=0.1,
        drag_axial=0.1,
        drag_linear=0.1,
        added_mass=0.1,
    )
    return np.array([max(abs(x), floors[i["kind"]]) for x, i in zip(pi, robot.parameter_info)])


def _consistent_fit(robot: Robot, base: BaseParameters, m: np.ndarray, c: np.ndarray, regularisation: float) -> np.ndarray:
    """The physically consistent parameters: minimises ``½‖M E π − c‖² + ½ λ² ‖(π − π₀) / s‖²`` (the
    weighted least-squares objective in its r-row triangular form, and the pull to the nominal
    ``π₀``, a prior of standard deviation ``s / λ``, that keeps what the torques do not determine
    near the document's values) subject to every joint's pseudo-inertia ``J_j(π) ≻ 0``
    and ρV, friction, armature and cylinder coefficients ≥ 0 (in air the buoyancy stays 0). The
    problem is convex (a quadratic over linear matrix inequalities); it is solved by the barrier
    method (Boyd & Vandenberghe, *Convex Optimization*, §11.3): Newton steps on
    ``t f − Σ log det J_j − Σ log x_k`` with a feasibility-keeping backtracking line search, ``t`` ×10
    until the duality gap bound ``(number of barrier terms) / t`` is below 1e-8."""
    nominal = robot.parameters
    info = robot.parameter_info
    water = robot.medium["density"] > 0
    scale = _parameter_scales(robot, nominal)
    free = np.array([water or i["kind"] not in ("buoyancy_mass", "buoyancy_moment") for i in info])
    nonneg = np.array([i["kind"] in _NON_NEGATIVE or (water and i["kind"] == "buoyancy_mass") for i in info])[free]
    s = scale[free]
    # Variables x = π_free / s.
    me = m @ base.E
    a = me[:, free] * s
    fixed = me[:, ~free] @ nominal[~free]
    target = c - fixed
    x0_pull = nominal[free] / s
    lam2 = regularisation**2
    h_f = a.T @ a + lam2 * np.eye(a.shape[1])
    g_f0 = -(a.T @ target) - lam2 * x0_pull
    index = np.cumsum(free) - 1
    blocks = index[joint_columns(info, robot.dof, INERTIAL)]  # (dof, 10), among the free variables
    basis = _J_BASIS[None] * s[blocks][:, :, None, None]  # (dof, 10, 4, 4): ∂J_j/∂x
    positive = np.flatnonzero(nonneg)

    def pseudo_inertias(x):
        return np.einsum("ja,jakl->jkl", x[blocks], basis)

    def barrier(x):
        eig = np.linalg.eigvalsh(pseudo_inertias(x))
        xs = x[positive]
        if eig.min() <= 0 or (xs <= 0).any():
            return np.inf
        return -np.log(eig).sum() - np.log(xs).sum()

    def barrier_derivatives(x):
        g = np.zeros_like(x)
        h = np.zeros((x.size, x.size))
        k = np.einsum("jik,jakl->jail", np.linalg.inv(pseudo_inertias(x)), basis)  # J⁻¹ ∂J/∂x_a
        gj = -np.einsum("jaii->ja", k)
        hj = np.einsum("jaik,jbki->jab", k, k)
        for j in range(len(blocks)):
            g[blocks[j]] += gj[j]
            h[np.ix_(blocks[j], blocks[j])] += hj[j]
        xs = x[positive]
        g[positive] -= 1.0 / xs
        h[positive, positive] += 1.0 / xs**2
        return g, h

    # A strictly feasible start: the nominal parameters, nudged inside where they sit on a bound.
    x = x0_pull.copy()
    x[positive] = np.maximum(x[positive], 1e-3)
    for j in range(len(blocks)):
        jm = np.tensordot(x[blocks[j]], basis[j], axes=1)
        low = np.linalg.eigvalsh(jm)[0]
        if low <= 1e-6 * jm[3, 3]:
            x[blocks[j]] = np.linalg.lstsq(basis[j].reshape(10, 16).T, (jm + (1e-6 * jm[3, 3] - low) * np.eye(4)).reshape(16), rcond=None)[0]
    terms = 4 * robot.dof + int(nonneg.sum())
    t = 1.0
    for _ in range(40):
        for _ in range(100):
            gb, hb = barrier_derivatives(x)
            grad = t * (h_f @ x + g_f0) + gb
            hess = t * h_f + hb
            # Jacobi-scaled: the data and the barrier terms differ by many orders of magnitude.
            d = 1.0 / np.sqrt(np.diag(hess))
            step = -d * np.linalg.solve(hess * np.outer(d, d), d * grad)
            decrement = float(-grad @ step)
            if decrement / 2 <= 1e-10:
                break
            # The quadratic's change is exact (t f itself is too large to difference at the end).
            slope = float((h_f @ x + g_f0) @ step)
            curve = float(step @ h_f @ step)
            b0 = barrier(x)
            alpha = 1.0
            while alpha > 1e-12:
                v = barrier(x + alpha * step)
                if np.isfinite(v) and t * (alpha * slope + 0.5 * alpha**2 * curve) + (v - b0) <= -0.25 * alpha * decrement:
                    break
                alpha *= 0.5
            x = x + alpha * step
        if terms / t < 1e-8:
            break
        t *= 10.0
    pi = nominal.copy()
    pi[free] = x * s
    return pi
