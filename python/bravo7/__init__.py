"""bravo7: kinematics, dynamics, inverse kinematics and simulation of the Reach Bravo 7 underwater
manipulator.

A pure-Rust core driven from Python. Conventions: SI units (m, rad, kg, s, N·m); poses are 4 x 4
homogeneous ``world <- frame`` matrices; Jacobian rows are [linear; angular]; a batch of N
configurations is an (N, dof) array and gives (N, ...) results.

>>> import bravo7, numpy as np
>>> robot = bravo7.Robot.thesis()
>>> robot.fk([0, np.pi / 2, 0, 0, np.pi / 2, 0])[:3, 3].round(4)
array([0.2468, 0.    , 0.7061])

The scenarios (the thesis's simulations and the studies after them) are in ``bravo7.scenarios``
and behind the ``bravo7 scenarios --out DIR`` command.
"""

from ._bravo7 import (
    PRESETS,
    ArgumentError,
    Bravo7Error,
    BuiltinController,
    ComputedTorque,
    ConstantTorque,
    DivergenceError,
    IkResult,
    InputTypeError,
    JointImpedance,
    ModelError,
    ProtocolError,
    NonFiniteError,
    OptimalMotion,
    PairDistance,
    PDGravity,
    Quintic,
    Robot,
    SampledPath,
    Shape,
    ShapeError,
    Simulation,
    TrajectoryError,
    UrdfError,
    __version__,
    signed_distance,
)

__all__ = [
    "PRESETS",
    "ArgumentError",
    "Bravo7Error",
    "BuiltinController",
    "ComputedTorque",
    "ConstantTorque",
    "DivergenceError",
    "IkResult",
    "InputTypeError",
    "JointImpedance",
    "ModelError",
    "ProtocolError",
    "NonFiniteError",
    "OptimalMotion",
    "PairDistance",
    "PDGravity",
    "Quintic",
    "Robot",
    "SampledPath",
    "Shape",
    "ShapeError",
    "Simulation",
    "TrajectoryError",
    "UrdfError",
    "__version__",
    "signed_distance",
]
