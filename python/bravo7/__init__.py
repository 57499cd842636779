"""bravo7: kinematics (and, issue by issue, dynamics) of the Reach Bravo 7 underwater manipulator.

A pure-Rust core driven from Python. Conventions: SI units (m, rad, kg, s); poses are 4 x 4
homogeneous ``world <- frame`` matrices; Jacobian rows are [linear; angular]; a batch of N
configurations is an (N, dof) array and gives (N, ...) results.

>>> import bravo7, numpy as np
>>> robot = bravo7.Robot.thesis()
>>> robot.fk([0, np.pi / 2, 0, 0, np.pi / 2, 0])[:3, 3].round(4)
array([0.2468, 0.    , 0.7061])
"""

from ._bravo7 import (
    PRESETS,
    Bravo7Error,
    IkResult,
    InputTypeError,
    ModelError,
    NonFiniteError,
    Robot,
    ShapeError,
    UrdfError,
    __version__,
)

__all__ = [
    "PRESETS",
    "Bravo7Error",
    "IkResult",
    "InputTypeError",
    "ModelError",
    "NonFiniteError",
    "Robot",
    "ShapeError",
    "UrdfError",
    "__version__",
]
