"""Identification: from a log of the arm to a fitted model, with a report of how good the fit is.

>>> import bravo7
>>> from bravo7 import identify
>>> robot = bravo7.Robot.bravo7(); robot.set_medium("fresh_water")
>>> base = identify.base_parameters(robot)           # what the torques determine
>>> trajectory = identify.excitation(robot, base=base)  # doctest: +SKIP
>>> result = identify.identify(robot, identify.Log.from_csv("log.csv"))  # doctest: +SKIP
>>> result.robot.rnea(q, qd, qdd); print(result.report())  # doctest: +SKIP

The pieces, one module each: ``_log`` (the log, checked; states by zero-phase filtering), ``_base``
(base parameters by QR with column pivoting), ``_excitation`` (optimised Fourier trajectories),
``_least_squares`` (OLS and WLS with standard deviations), ``_consistent`` (the physically
consistent fit, by the barrier method), ``_determined`` (which base parameters a log leaves
undetermined), ``_quality`` (torque prediction quality), ``_report`` (what
was found: the report, the plot, the files), ``_fit`` (``identify``: the steps in order),
``_synthetic`` (known truth: a perturbed arm and the log it records), ``_wire`` (recording an
excitation through the Reach protocol). The model is linear in
its parameters through ``Robot.regressor`` (Rust); see docs/identification.md. Needs scipy
(``pip install "bravo7[identify]"``).
"""

from ._base import RANK_TOLERANCE, BaseParameters, base_parameters, condition_number
from ._excitation import Excitation, excitation
from ._consistent import REGULARISATION
from ._determined import CYLINDER_COEFFICIENT_MAX, UNDETERMINED_SIGMA, undetermined, without_rounding
from ._fit import MAX_CONDITION, REVERSAL_FACTOR, identify
from ._least_squares import BaseFit
from ._quality import Fit, base_prediction_quality, prediction_quality
from ._report import Identification
from ._log import Log, States, estimate_states
from ._synthetic import ENCODER_STEP, STAND_IN_FRICTION, excitation_log, perturbed, synthetic_log
from ._wire import record_excitation

__all__ = [
    "CYLINDER_COEFFICIENT_MAX",
    "ENCODER_STEP",
    "MAX_CONDITION",
    "RANK_TOLERANCE",
    "REGULARISATION",
    "REVERSAL_FACTOR",
    "STAND_IN_FRICTION",
    "UNDETERMINED_SIGMA",
    "BaseFit",
    "BaseParameters",
    "Excitation",
    "Fit",
    "Identification",
    "Log",
    "States",
    "base_parameters",
    "base_prediction_quality",
    "condition_number",
    "estimate_states",
    "excitation",
    "excitation_log",
    "identify",
    "perturbed",
    "prediction_quality",
    "record_excitation",
    "synthetic_log",
    "undetermined",
    "without_rounding",
]
