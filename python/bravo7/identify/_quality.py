"""Torque prediction quality: how well a model (or base parameters) predicts a log's torques, per
joint: RMS error, NRMSE, R²."""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import Robot
from ._base import BaseParameters
from ._log import States


@dataclasses.dataclass(frozen=True)
class Fit:
    """Torque prediction quality on one log, per joint (dof,): ``rms`` (N·m), ``nrmse`` (RMS error
    over the measured torque's range), ``r2`` (1 − residual / total sum of squares), ``range``
    (N·m); ``predicted`` (M, dof) and ``measured`` (M, dof) on ``t`` (M,)."""

    rms: np.ndarray
    nrmse: np.ndarray
    r2: np.ndarray
    range: np.ndarray
    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray


def _quality(predicted: np.ndarray, states: States) -> Fit:
    error = predicted - states.tau
    rms = np.sqrt((error**2).mean(axis=0))
    span = states.tau.max(axis=0) - states.tau.min(axis=0)
    total = ((states.tau - states.tau.mean(axis=0)) ** 2).sum(axis=0)
    r2 = 1.0 - (error**2).sum(axis=0) / np.where(total > 0, total, np.nan)
    return Fit(rms, rms / np.where(span > 0, span, np.nan), r2, span, states.t, states.tau, predicted)


def prediction_quality(robot: Robot, states: States) -> Fit:
    """How well ``robot`` predicts the torques of ``states`` (inverse dynamics of its q, q̇, q̈)."""
    return _quality(robot.rnea(states.q, states.qd, states.qdd), states)


def base_prediction_quality(robot: Robot, base: BaseParameters, beta: np.ndarray, states: States) -> Fit:
    """The same for base parameters ``beta`` (a WLS estimate is not a robot): ``Y_base β``."""
    predicted = (robot.regressor(states.q, states.qd, states.qdd)[:, base.independent] @ beta).reshape(-1, robot.dof)
    return _quality(predicted, states)
