import os
import pathlib
import time

import numpy as np
import pytest

import bravo7

Q_D = np.array([0.0, np.pi / 2, 0.0, 0.0, np.pi / 2, 0.0])

REPO = pathlib.Path(__file__).resolve().parents[2]


def reference_dir():
    """The manufacturer's reference material (not part of the repository): ``$BRAVO7_REFERENCE``,
    by default ``../shared/reference`` beside the checkout."""
    return pathlib.Path(os.environ.get("BRAVO7_REFERENCE", REPO.parent / "shared" / "reference"))


def reference_file(relative):
    """The path of a reference file, or a skip saying why it is absent. With
    ``BRAVO7_REQUIRE_REFERENCE=1`` (CI sets it) an absent file fails the test instead."""
    path = reference_dir() / relative
    if path.is_file():
        return path
    why = f"{relative} not found under {reference_dir()} (set BRAVO7_REFERENCE to the reference folder)"
    if os.environ.get("BRAVO7_REQUIRE_REFERENCE") == "1":
        pytest.fail(f"BRAVO7_REQUIRE_REFERENCE=1 but {why}")
    pytest.skip(why)


MK1_URDF = "urdf/reach_bravo_description/urdf/bravo_7_example.urdf"
MK2_URDF = "urdf/reach_bravo_description_mk2/urdf/bravo_7_example.urdf"


@pytest.fixture(params=bravo7.PRESETS)
def robot(request):
    return bravo7.Robot.preset(request.param)


def random_q(robot, rng, count):
    """Seeded random configurations within the limits (within ±pi where a limit is infinite)."""
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return rng.uniform(lo, hi, size=(count, robot.dof))


def wait_until(predicate, seconds: float) -> bool:
    """Polls ``predicate`` every 10 ms until it is true (True) or ``seconds`` have passed (False):
    a bounded wait for the loopback servers of the virtual-arm tests."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return False


def tight_coal_request(coal):
    """coal's distance request with its iterations' tolerances set tight (its defaults are 1e-6 and 1e-6) and
    the duality gap in absolute terms (coal's default criterion is relative, which leaves near-touching
    curved pairs off by ~1e-7 m): what the coal tests compare with."""
    req = coal.DistanceRequest()
    req.enable_signed_distance = True
    req.gjk_tolerance = 1e-12
    req.epa_tolerance = 1e-12
    req.gjk_convergence_criterion = coal.GJKConvergenceCriterion.DualityGap
    req.gjk_convergence_criterion_type = coal.GJKConvergenceCriterionType.Absolute
    req.gjk_max_iterations = 1000
    req.epa_max_iterations = 1000
    return req



def coal_shape(coal, o):
    """coal's shape for a bravo7 collision object (a dict of ``Robot.collision_objects``): sphere, capsule,
    cylinder, box, and a half-space as coal's ``Halfspace`` (z <= 0 of its frame, as bravo7's)."""
    kind = o["shape"]
    if kind == "sphere":
        return coal.Sphere(o["radius"])
    if kind == "capsule":
        return coal.Capsule(o["radius"], o["length"])
    if kind == "cylinder":
        return coal.Cylinder(o["radius"], o["length"])
    if kind == "half_space":
        return coal.Halfspace(np.array([0.0, 0.0, 1.0]), 0.0)
    assert kind == "box", kind
    return coal.Box(*o["size"])
