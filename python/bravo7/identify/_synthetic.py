"""Known truth for checking identification: a perturbed arm, and the log it would record."""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from .. import Robot
from ._excitation import Excitation
from ._base import INERTIAL, joint_columns
from ._consistent import _from_pseudo_inertia, _pseudo_inertia
from ._log import Log

ENCODER_STEP = 2 * np.pi / 2**14
"""rad: a 14-bit joint-side absolute encoder, the quantisation of the synthetic logs."""
STAND_IN_FRICTION = dict(coulomb=[1.0, 1.0, 0.5, 0.5, 0.5, 0.3], viscous=[2.0, 2.0, 1.0, 1.0, 1.0, 0.5])
"""N·m and N·m·s/rad per joint, the friction of a perturbed arm whose nominal model has none (the
2020 document gives none): of the order of a current–velocity fit of a harmonic-drive joint, well
inside the 20–110 N·m effort limits."""


def _rotation(angles: np.ndarray) -> np.ndarray:
    (a, b, c), (ca, cb, cc), (sa, sb, sc) = angles, np.cos(angles), np.sin(angles)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rz @ ry @ rx


def perturbed(robot: Robot, spread: float = 0.2, seed: int = 0, friction: Optional[dict[str, Any]] = None) -> Robot:
    """A "true" arm near ``robot`` (seeded): per joint the mass scaled by ``1 ± spread`` and the mass
    distribution moved by a random affine map (axes scaled by ``1 ± spread/2``, turned by up to
    ``spread/2`` rad, so that second moments change by about ``± spread``; the pseudo-inertia
    ``J ↦ T J Tᵀ`` of a real body stays that of a real body); buoyancy ``ρV`` and ``ρVb``, friction
    and the cylinders' drag and added-mass coefficients each scaled by ``1 ± spread``. Friction:
    ``friction`` (dict of ``coulomb``, ``viscous`` lists), else the robot's own, else
    ``STAND_IN_FRICTION``. The armature stays the robot's."""
    rng = np.random.default_rng(seed)
    if friction is None:
        own = robot.friction
        friction = own if (np.any(own["coulomb"] > 0) or np.any(own["viscous"] > 0)) else STAND_IN_FRICTION
    pi = robot.parameters.copy()
    info = robot.parameter_info
    inertial = joint_columns(info, robot.dof, INERTIAL)
    buoyancy = joint_columns(info, robot.dof, ("buoyancy_mass", "buoyancy_moment"))
    coulomb = joint_columns(info, robot.dof, ("coulomb",))[:, 0]
    viscous = joint_columns(info, robot.dof, ("viscous",))[:, 0]
    for j in range(robot.dof):
        t = np.eye(4)
        t[:3, :3] = _rotation(rng.uniform(-spread / 2, spread / 2, 3)) @ np.diag(1 + rng.uniform(-spread / 2, spread / 2, 3))
        pi[inertial[j]] = (1 + rng.uniform(-spread, spread)) * _from_pseudo_inertia(t @ _pseudo_inertia(pi[inertial[j]]) @ t.T)
        pi[buoyancy[j]] *= 1 + rng.uniform(-spread, spread, 4)
        pi[coulomb[j]] = friction["coulomb"][j] * (1 + rng.uniform(-spread, spread))
        pi[viscous[j]] = friction["viscous"][j] * (1 + rng.uniform(-spread, spread))
    for k, i in enumerate(info):
        if i["kind"] in ("drag_normal", "drag_axial", "drag_linear", "added_mass"):
            pi[k] *= 1 + rng.uniform(-spread, spread)
    return robot.with_parameters(pi)


def synthetic_log(
    truth: Robot,
    t: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
    *,
    noise: float = 0.1,
    encoder_step: float = ENCODER_STEP,
    seed: int = 0,
) -> tuple[Log, np.ndarray]:
    """The log ``truth`` records moving along ``q, qd, qdd`` (N, dof) at times ``t`` (N,): positions
    quantised to ``encoder_step`` rad, torques ``rnea`` of the true states plus white noise of
    ``noise`` N·m (seeded). Returns the log and the noiseless torques (N, dof)."""
    rng = np.random.default_rng(seed)
    tau = truth.rnea(q, qd, qdd)
    measured_q = np.round(q / encoder_step) * encoder_step if encoder_step > 0 else q
    return Log.from_arrays(t, measured_q, tau + rng.normal(0.0, noise, tau.shape), source="synthetic"), tau


def excitation_log(truth: Robot, trajectory: Excitation, duration: float, rate: float = 1000.0, **kwargs: Any) -> tuple[Log, np.ndarray]:
    """:func:`synthetic_log` of ``trajectory`` for ``duration`` s at ``rate`` Hz."""
    t = np.arange(int(round(duration * rate))) / rate
    return synthetic_log(truth, t, *trajectory.sample(t), **kwargs)
