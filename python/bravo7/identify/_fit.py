"""The fit: ``identify``, from a log and a nominal model to an ``Identification`` — the states, the
base parameters by OLS and then WLS, the physically consistent fit that gives a Robot, and the
prediction quality."""

from __future__ import annotations

from typing import Optional

import numpy as np

from .. import ArgumentError, Robot
from ._base import BaseParameters, base_parameters
from ._consistent import REGULARISATION, _consistent_fit
from ._determined import undetermined
from ._least_squares import _least_squares
from ._log import Log, estimate_states
from ._quality import _quality, base_prediction_quality, prediction_quality
from ._report import Identification

MAX_CONDITION = 1e6
"""A log whose column-scaled base regressor has a larger condition number does not excite the
arm enough to identify it: an error by default. For ``bravo7`` in fresh water (86 base parameters;
the water's are nearly collinear with the rigid ones) an optimised excitation reaches ~2e4, a random
Fourier start 1e5–3e5, the same motions at a third of their amplitude ~2e7, and a log in which a
joint never moves is rank-deficient."""
REVERSAL_FACTOR = 5.0
"""Rows within this many smoothing velocities of a velocity reversal are weighted down:
``w = 1 − exp(−(q̇ / (5 v_s))²)``, where the smooth Coulomb term changes fastest and a velocity
estimated from quantised encoders moves it most."""


def identify(
    robot: Robot,
    log: Log,
    *,
    held_out: Optional[Log] = None,
    cutoff: float = 2.0,
    base: Optional[BaseParameters] = None,
    max_condition: float = MAX_CONDITION,
    reversal_factor: float = REVERSAL_FACTOR,
    regularisation: float = REGULARISATION,
) -> Identification:
    """Identifies ``robot`` (the nominal model, in the medium of the log) from ``log``: states by
    :func:`estimate_states` (``cutoff`` Hz), the base parameters of ``robot`` (or ``base``), then

    - OLS: every row weight 1; WLS: rows weighted by ``1 / σ_j`` (σ_j the joint's noise from the
      OLS residuals) times the reversal weight (``reversal_factor``); both with standard deviations;
    - the physically consistent fit of the full parameters on the WLS objective with a pull
      (``regularisation``, default ``REGULARISATION``: a prior of one parameter scale) to the
      nominal parameters, which is what gives ``Identification.robot``:
      every body's pseudo-inertia positive definite and ρV, friction, armature, drag and added-mass
      coefficients positive, enforced by the barrier method (Newton steps on the objective plus
      ``−Σ log det J_j − Σ log x_k``, the barrier's weight cut tenfold until the duality gap bound
      is below 1e-8; see ``_consistent``).

    The base parameters the log does not determine (``Identification.undetermined``: σ above half
    their size, or a value beyond their physical range) are marked in the report and the CSVs.
    The prediction quality is measured on ``held_out`` if given (else on ``log`` itself, and the
    report says so). Raises ``ArgumentError`` when the log does not excite the arm (condition
    number above ``max_condition``, default ``MAX_CONDITION``; a larger ``max_condition`` fits anyway
    and the report carries a warning)."""
    if log.q.shape[1] != robot.dof:
        raise ArgumentError(f"log: expected {robot.dof} joints for {robot.name!r}, got {log.q.shape[1]}")
    states = estimate_states(log, cutoff)
    notes = list(states.notes)
    base = base or base_parameters(robot)
    dof = robot.dof
    y = robot.regressor(states.q, states.qd, states.qdd)[:, base.independent]
    tau = states.tau.reshape(-1)
    ols, _ = _least_squares(y, tau, np.ones_like(tau), dof, "ols")
    cond = ols.condition_number
    if not cond <= min(max_condition, MAX_CONDITION):
        message = (
            f"the trajectory does not excite the arm enough to identify its {base.count} base parameters: condition number "
            f"{cond:.3g} of the column-scaled base regressor, above {min(max_condition, MAX_CONDITION):.3g} "
            "(use bravo7.identify.excitation for a trajectory that does)"
        )
        if not cond <= max_condition:
            raise ArgumentError(f"log: {message} (max_condition)")
        notes.append(f"WARNING: {message}: the standard deviations say which parameters it left poorly determined")
    smoothing = robot.friction["smoothing_velocity"]
    reversal = 1.0 - np.exp(-((states.qd / (reversal_factor * smoothing)) ** 2))
    row_weight = (reversal / np.maximum(ols.noise, 1e-12)).reshape(-1)
    wls, normal = _least_squares(y, tau, row_weight, dof, "wls")
    notes.append(
        f"{(reversal < 0.5).mean():.1%} of the rows lie within {reversal_factor:g} smoothing velocities of a velocity reversal and were weighted down"
    )
    pi = _consistent_fit(robot, base, normal.r * normal.norms, normal.c, regularisation)
    fitted_robot = robot.with_parameters(pi)
    evaluation_states = estimate_states(held_out, cutoff) if held_out is not None else states
    return Identification(
        robot=fitted_robot,
        nominal_robot=robot,
        base=base,
        ols=ols,
        wls=wls,
        consistent_beta=base.beta(pi),
        fitted=prediction_quality(fitted_robot, evaluation_states),
        nominal=prediction_quality(robot, evaluation_states),
        # On the identification log itself its base regressor is at hand.
        wls_fit=base_prediction_quality(robot, base, wls.beta, evaluation_states) if held_out is not None else _quality((y @ wls.beta).reshape(-1, dof), states),
        evaluation="held-out" if held_out is not None else "identification",
        condition_number=cond,
        samples=int(states.t.shape[0]),
        cutoff=cutoff,
        notes=notes,
        undetermined=undetermined(robot, base, wls),
    )
