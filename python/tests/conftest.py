import numpy as np
import pytest

import bravo7

Q_D = np.array([0.0, np.pi / 2, 0.0, 0.0, np.pi / 2, 0.0])


@pytest.fixture(params=bravo7.PRESETS)
def robot(request):
    return bravo7.Robot.preset(request.param)


def random_q(robot, rng, count):
    """Seeded random configurations within the limits (within ±pi where a limit is infinite)."""
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return rng.uniform(lo, hi, size=(count, robot.dof))
