"""Which base parameters a log determines: a WLS estimate whose standard deviation is comparable to
the parameter's size, or a value no physical arm has, is noise — marked as such in the report and
the CSVs — and the nominal base parameters with their rounding left out (a nominal friction of 0
is 0, not 4e-16)."""

from __future__ import annotations

from typing import Optional

import numpy as np

from .. import Robot
from ._base import BaseParameters
from ._consistent import _parameter_scales
from ._least_squares import BaseFit

UNDETERMINED_SIGMA = 0.5
"""A base parameter whose WLS standard deviation exceeds this fraction of its size — the larger of
its WLS value and its scale (the nominal parameters' sizes, or a floor by kind where the nominal is
0: 0.1 N·m friction, 1e-3 kg·m² inertia, ..., summed over its combination) — is not determined by
the log: even its sign is uncertain at 2σ."""
CYLINDER_COEFFICIENT_MAX = 3.0
"""The largest drag (normal or axial) or added-mass coefficient a cylinder has, with room: a bluff
body's drag coefficient stays below ~2 (a flat plate across the flow 1.98, a circular cylinder 1.2
below the drag crisis; Hoerner, *Fluid-Dynamic Drag*, 1965) and a circular cylinder's added-mass
coefficient is 1 in potential flow. A WLS value beyond [0, 3] by more than 2σ is no cylinder's."""
ROUNDING = 1e-9
"""A base parameter smaller than this fraction of its scale (the sizes of its terms, as for
``UNDETERMINED_SIGMA``) is rounding — of the QR's dependency coefficients, ~1e-15 where they are
0 — and is shown as 0: a nominal friction of 0 is 0, not 4e-16."""

_CYLINDER = ("drag_normal", "drag_axial", "added_mass")
_NON_NEGATIVE = ("coulomb", "viscous", "armature", "drag_linear")


def without_rounding(robot: Robot, base: BaseParameters, pi: np.ndarray) -> np.ndarray:
    """``base.beta(pi)`` with the values below ``ROUNDING`` × their scale (``robot``'s parameter
    scales through the combination) set to 0."""
    beta = base.beta(np.asarray(pi, dtype=float))
    scale = np.abs(base.E) @ _parameter_scales(robot, robot.parameters)
    return np.where(np.abs(beta) <= ROUNDING * scale, 0.0, beta)


def undetermined(robot: Robot, base: BaseParameters, fit: BaseFit) -> list[Optional[str]]:
    """Per base parameter, why the log does not determine it (None where it does): its σ above
    ``UNDETERMINED_SIGMA`` × its size, or a value outside its kind's physical range by more than 2σ
    (a cylinder's coefficients in [0, ``CYLINDER_COEFFICIENT_MAX``], friction, armature and linear
    drag ≥ 0; the range of the named parameter, shifted by the rest of its combination at the
    nominal values)."""
    nominal = robot.parameters
    info = robot.parameter_info
    scale = np.abs(base.E) @ _parameter_scales(robot, nominal)
    nominal_beta = base.beta(nominal)
    reasons: list[Optional[str]] = []
    for k in range(base.count):
        value, sigma = float(fit.beta[k]), float(fit.sigma[k])
        size = max(abs(value), float(scale[k]))
        named = int(base.independent[k])
        kind = info[named]["kind"]
        rest = float(nominal_beta[k] - nominal[named])  # the other terms of the combination, at nominal
        if sigma > UNDETERMINED_SIGMA * size:
            reasons.append(f"σ {sigma:.2g} is more than half its size {size:.2g}")
        elif kind in _CYLINDER and not (rest - 2 * sigma <= value <= rest + CYLINDER_COEFFICIENT_MAX + 2 * sigma):
            reasons.append(f"{value:.3g} is beyond 2σ of [0, {CYLINDER_COEFFICIENT_MAX:g}], where a cylinder's coefficient lies")
        elif kind in _NON_NEGATIVE and value < rest - 2 * sigma:
            reasons.append(f"{value:.3g} is negative beyond 2σ, which a {kind.replace('_', ' ')} cannot be")
        else:
            reasons.append(None)
    return reasons
