"""The arm's clearance (Robot.collision_distances, closest_collision_pair, collision_distance_jacobian) against
coal (Pinocchio's collision library): on 1000 seeded configurations within the limits of every preset, each
checked pair's distance from coal on the objects' world poses composed here (robot.fk_all times each object's
placement), and the distance Jacobian against central differences of coal's distances.
"""

import numpy as np
import pytest

import bravo7
from conftest import coal_shape, tight_coal_request

coal = pytest.importorskip("coal", reason="coal (pip install coal, pulled in by pin) is the reference here")

PRESETS = ["bravo7", "bravo7_mk2", "bravo7_mk2_ft", "bravo5_mk2", "alpha5"]
STATES = 1000


def coal_distances(robot, shapes, q):
    """coal's distance of every checked pair at q, on poses composed from fk_all and the placements."""
    frames = robot.fk_all(q)
    objects = robot.collision_objects
    poses = [frames[o["frame"]] @ o["placement"] for o in objects]
    req = tight_coal_request(coal)
    out = []
    for i, j in robot.checked_collision_pairs:
        res = coal.DistanceResult()
        a, b = poses[i], poses[j]
        out.append(coal.distance(shapes[i], coal.Transform3s(a[:3, :3], a[:3, 3]), shapes[j], coal.Transform3s(b[:3, :3], b[:3, 3]), req, res))
    return np.array(out)


def random_states(robot, n, seed):
    rng = np.random.default_rng(seed)
    lo = np.maximum(robot.lower, -np.pi)
    hi = np.minimum(robot.upper, np.pi)
    return rng.uniform(lo, hi, (n, robot.dof))


@pytest.mark.parametrize("name", PRESETS)
def test_every_checked_pair_agrees_with_coal(name):
    robot = bravo7.Robot.preset(name)
    shapes = [coal_shape(coal, o) for o in robot.collision_objects]
    qs = random_states(robot, STATES, seed=PRESETS.index(name))
    ours = robot.collision_distances(qs)
    assert ours.shape == (STATES, len(robot.checked_collision_pairs))
    curved = np.array([("cylinder" in (robot.collision_objects[i]["shape"], robot.collision_objects[j]["shape"])) for i, j in robot.checked_collision_pairs])
    worst = 0.0
    overlapping = 0
    loose = 0
    for q, d in zip(qs, ours):
        theirs = coal_distances(robot, shapes, q)
        apart = (d > 1e-6) & (theirs > 1e-6)
        # Separated: exact pairs to 1e-9 m. Cylinder pairs: bravo7's witness points are points of the two
        # surfaces, so its distance is an upper bound, and its GJK on two curved cores can stop before its
        # bound gap closes (docs/collision.md, "Known limits"): up to 2e-6 m above coal's (measured: 1.46e-6 m
        # on one cylinder pair of bravo7_mk2_ft at 0.44 m, the rest below 3e-7 m), 1e-7 m below.
        # Overlapping pairs (EPA on both sides, coal's deeper on some cylinder placements, or -DBL_MAX for
        # some cylinder pairs) are counted only.
        above = np.where(curved, 2e-6, 1e-9)[apart]
        below = np.where(curved, 1e-7, 1e-9)[apart]
        diff = (d - theirs)[apart]
        assert np.all((diff <= above) & (-diff <= below)), (name, q, diff.max(initial=0), diff.min(initial=0))
        worst = max(worst, float(np.max(np.maximum(diff / above, -diff / below), initial=0.0)))
        overlapping += int(np.sum(~apart))
        loose += int(np.sum(diff > 3e-7))
    # Single calls give the batch's values.
    np.testing.assert_array_equal(robot.collision_distances(qs[0]), ours[0])
    assert loose <= 2, f"{name}: {loose} separated pair-states more than 3e-7 m above coal"
    print(f"{name}: worst separated error / tolerance {worst:.3f}, {loose} above 3e-7 m, {overlapping} overlapping or touching pair-states")


@pytest.mark.parametrize("name", ["bravo7", "alpha5"])
def test_closest_pair_and_distance_jacobian_against_coal(name):
    robot = bravo7.Robot.preset(name)
    shapes = [coal_shape(coal, o) for o in robot.collision_objects]
    pairs = robot.checked_collision_pairs
    checked = 0
    for q in random_states(robot, 40, seed=7):
        theirs = coal_distances(robot, shapes, q)
        i, j, closest = robot.closest_collision_pair(q)
        ours = robot.collision_distances(q)
        assert (i, j) == pairs[int(np.argmin(ours))] and closest.distance == ours.min()
        if theirs.min() > 1e-6:  # separated (coal gives -DBL_MAX for some overlapping cylinder pairs)
            assert abs(closest.distance - theirs.min()) < 1e-6
        for k, (i, j) in enumerate(pairs):
            if theirs[k] < 0.01:
                continue
            d, jac = robot.collision_distance_jacobian(q, i, j)
            assert jac.shape == (robot.dof,) and abs(d.distance - theirs[k]) < 1e-7
            # Central differences of coal's distance of this pair, at the best of three steps (where the
            # nearest features are nearly parallel the distance bends within a few mrad).
            for joint in range(robot.dof):
                errors = []
                for h in (1e-3, 1e-4, 1e-5):
                    e = np.zeros(robot.dof)
                    e[joint] = h
                    fd = (coal_distances(robot, shapes, q + e)[k] - coal_distances(robot, shapes, q - e)[k]) / (2 * h)
                    errors.append(abs(fd - jac[joint]))
                assert min(errors) < 2e-5, (name, i, j, joint, jac[joint], errors)
            checked += 1
            if checked % 10 == 0:
                break
    assert checked >= 100


def test_bad_arguments_are_named():
    robot = bravo7.Robot.bravo7()
    q = np.zeros(6)
    n = len(robot.collision_objects)
    with pytest.raises(bravo7.ArgumentError, match="first, second"):
        robot.collision_distance_jacobian(q, 0, 0)
    with pytest.raises(bravo7.ArgumentError, match="first, second"):
        robot.collision_distance_jacobian(q, 0, n)
    with pytest.raises(bravo7.ShapeError, match="q"):
        robot.collision_distances(np.zeros(5))
    with pytest.raises(bravo7.Bravo7Error, match="q"):
        robot.closest_collision_pair([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(bravo7.ShapeError, match="out"):
        robot.collision_distances(q, out=np.zeros(3))
