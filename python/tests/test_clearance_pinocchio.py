"""The whole arm against Pinocchio + coal: Pinocchio's model and GeometryModel are built from bravo7's own
`to_urdf()` text (`buildModelFromXML`, `buildGeomFromUrdfString`: the collision objects as the URDF writes
them), exactly bravo7's checked pairs are added (object -> geometry object by the URDF link and the
`<collision>`'s index in it, Pinocchio's `{link}_{index}` names), and on 1,000 seeded states within the
limits of every six-joint preset `computeDistances` is compared with `robot.collision_distances(q)` and
`robot.closest_collision_pair(q)`: the same closest pair and distance.

The URDF is bravo7's export, so Pinocchio's joint values are bravo7's q (the continuous wrist roll as
Pinocchio's (cos q, sin q)); the tool's FK and every geometry's world placement are checked first.
Tolerances are those of test_clearance_coal.py (coal's tolerances set tight, as there). On every preset,
Pinocchio reading `to_srdf()` checks exactly bravo7's pairs.
"""

import numpy as np
import pytest

import bravo7
from conftest import random_q, tight_coal_request

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip install pin) is the reference here")
coal = pytest.importorskip("coal", reason="coal (pulled in by pin) is Pinocchio's collision library")

SIX_JOINT = [name for name in bravo7.PRESETS if bravo7.Robot.preset(name).dof == 6]
STATES = 1000


def urdf_link(robot, frame):
    """The link to_urdf() writes an object on `frame` (robot.collision_objects' index) into."""
    if frame == 0:
        return "frame0"
    return "tool" if frame == robot.dof + 1 else f"frame{frame}"


def pinocchio_models(robot, xml):
    """Pinocchio's model, data, geometry model (bravo7's checked pairs only) and geometry data from
    `xml`, and the geometry object of each of bravo7's objects."""
    model = pin.buildModelFromXML(xml)
    geom = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.COLLISION)
    names = [g.name for g in geom.geometryObjects]
    seen = {}
    index = []
    for o in robot.collision_objects:
        assert o["shape"] in ("sphere", "cylinder", "box"), o  # written as one <collision> each
        link = urdf_link(robot, o["frame"])
        index.append(names.index(f"{link}_{seen.get(link, 0)}"))
        seen[link] = seen.get(link, 0) + 1
    assert len(names) == len(index)
    for i, j in robot.checked_collision_pairs:
        geom.addCollisionPair(pin.CollisionPair(index[i], index[j]))
    gdata = pin.GeometryData(geom)
    tight = tight_coal_request(coal)
    for req in gdata.distanceRequests:
        for field in ("enable_signed_distance", "gjk_tolerance", "epa_tolerance", "gjk_convergence_criterion", "gjk_convergence_criterion_type", "gjk_max_iterations", "epa_max_iterations"):
            setattr(req, field, getattr(tight, field))
    return model, model.createData(), geom, gdata, index


def pinocchio_q(model, q):
    """bravo7's q as Pinocchio's configuration (a continuous joint is (cos, sin))."""
    out = np.zeros(model.nq)
    for j, joint in enumerate(model.joints[1:]):
        if joint.nq == 1:
            out[joint.idx_q] = q[j]
        else:
            out[joint.idx_q : joint.idx_q + 2] = np.cos(q[j]), np.sin(q[j])
    return out


def check_shapes(robot, geom, index):
    for o, g in zip(robot.collision_objects, index):
        shape = geom.geometryObjects[g].geometry
        if o["shape"] == "sphere":
            assert isinstance(shape, coal.Sphere) and shape.radius == o["radius"]
        elif o["shape"] == "cylinder":
            assert isinstance(shape, coal.Cylinder) and shape.radius == o["radius"] and shape.halfLength == o["length"] / 2
        else:
            assert isinstance(shape, coal.Box)
            np.testing.assert_array_equal(shape.halfSide, np.asarray(o["size"]) / 2)


def compare(robot, xml, qs):
    """Counts and worst differences of Pinocchio's distances against bravo7's on the states `qs`; raises
    AssertionError at the first disagreement."""
    model, data, geom, gdata, index = pinocchio_models(robot, xml)
    check_shapes(robot, geom, index)
    tool = model.getFrameId("tool")
    objects = robot.collision_objects
    pairs = robot.checked_collision_pairs
    curved = np.array([("cylinder" in (objects[i]["shape"], objects[j]["shape"])) for i, j in pairs])
    ours = robot.collision_distances(qs)
    frames = robot.fk_all(qs)
    stats = dict(worst_fk=0.0, worst_pose=0.0, worst_ratio=0.0, same_closest=0, tied_closest=0, overlapping_states=0)
    for k, q in enumerate(qs):
        pq = pinocchio_q(model, q)
        pin.framesForwardKinematics(model, data, pq)
        stats["worst_fk"] = max(stats["worst_fk"], np.abs(data.oMf[tool].homogeneous - frames[k, -1]).max())
        pin.updateGeometryPlacements(model, data, geom, gdata)
        for o, g in zip(objects, index):
            pose = frames[k, o["frame"]] @ o["placement"]
            stats["worst_pose"] = max(stats["worst_pose"], np.abs(gdata.oMg[g].homogeneous - pose).max())
        pin.computeDistances(model, data, geom, gdata, pq)
        theirs = np.array([r.min_distance for r in gdata.distanceResults])
        d = ours[k]
        apart = (d > 1e-6) & (theirs > 1e-6)
        above = np.where(curved, 2e-6, 1e-9)[apart]
        below = np.where(curved, 1e-7, 1e-9)[apart]
        diff = (d - theirs)[apart]
        assert np.all((diff <= above) & (-diff <= below)), (k, diff.max(initial=0), diff.min(initial=0))
        # Overlapping box-box pairs: EPA on polytopes is exact on both sides (coal's stops ~3e-11 m short).
        boxes = ~curved & (d < -1e-6)
        assert np.all(np.abs(d - theirs)[boxes] <= 1e-9), (k, np.abs(d - theirs)[boxes].max())
        stats["overlapping_box_pairs"] = stats.get("overlapping_box_pairs", 0) + int(boxes.sum())
        stats["worst_ratio"] = max(stats["worst_ratio"], float(np.max(np.maximum(diff / above, -diff / below), initial=0.0)))
        i, j, closest = robot.closest_collision_pair(q)
        p = pairs.index((i, j))
        assert closest.distance == d[p] == d.min()
        if closest.distance <= 1e-6:
            # Overlapping (EPA on both sides; coal's is deeper or -DBL_MAX on some cylinder pairs): both
            # must see an overlap; the pairs are counted only.
            assert theirs.min() <= 1e-6, (k, closest.distance, theirs.min())
            stats["overlapping_states"] += 1
            continue
        tol = 2e-6 if curved[p] else 1e-9
        assert abs(theirs.min() - closest.distance) <= tol, (k, closest.distance, theirs.min())
        q_best = int(np.argmin(theirs))
        if q_best == p:
            stats["same_closest"] += 1
        else:
            # Another pair within the tolerance of the closest: a tie that the tolerances cannot split.
            assert abs(theirs[q_best] - theirs[p]) <= tol, (k, pairs[q_best], (i, j), theirs[q_best], theirs[p])
            stats["tied_closest"] += 1
    return stats


@pytest.mark.parametrize("name", SIX_JOINT)
def test_pinocchio_and_coal_on_bravo7s_urdf_give_the_same_closest_pair_and_distances(name):
    assert SIX_JOINT == ["thesis", "bravo7", "bravo7_mk2", "bravo7_mk2_ft"]
    robot = bravo7.Robot.preset(name)
    qs = random_q(robot, np.random.default_rng(SIX_JOINT.index(name) + 40), STATES)
    stats = compare(robot, robot.to_urdf(), qs)
    print(name, stats)
    assert stats["worst_fk"] < 1e-12 and stats["worst_pose"] < 1e-12, stats
    # Every state is one of the three; the thesis's wider limits fold the arm onto itself in ~70 % of them.
    assert stats["same_closest"] + stats["tied_closest"] + stats["overlapping_states"] == STATES, stats
    assert stats["same_closest"] >= 250 and stats["tied_closest"] <= 0.05 * STATES, stats


def test_a_moved_shape_fails_the_comparison():
    robot = bravo7.Robot.preset("bravo7")
    xml = robot.to_urdf()
    # The upper arm's first cylinder 1 mm further along its link frame's x in the URDF only.
    start = xml.index('<collision name="bravo_1030_base_link/0">')
    at = xml.index('xyz="', start) + len('xyz="')
    x = xml[at : xml.index(" ", at)]
    moved = xml[:at] + repr(float(x) + 1e-3) + xml[at + len(x) :]
    qs = random_q(robot, np.random.default_rng(40), 50)
    with pytest.raises(AssertionError):
        compare(robot, moved, qs)


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_pinocchio_reading_to_srdf_checks_exactly_bravo7s_pairs(name):
    """addAllCollisionPairs (Pinocchio leaves out pairs on one joint) and removeCollisionPairsFromXML with
    `to_srdf()` leave exactly bravo7's checked pairs."""
    robot = bravo7.Robot.preset(name)
    xml = robot.to_urdf()
    model, _, _, _, index = pinocchio_models(robot, xml)
    geom = pin.buildGeomFromUrdfString(model, xml, pin.GeometryType.COLLISION)
    geom.addAllCollisionPairs()
    everything = len(geom.collisionPairs)
    pin.removeCollisionPairsFromXML(model, geom, robot.to_srdf())
    read = {frozenset((p.first, p.second)) for p in geom.collisionPairs}
    assert read == {frozenset((index[i], index[j])) for i, j in robot.checked_collision_pairs}
    # Negative check: without the SRDF, Pinocchio checks more (the neighbours' pairs).
    assert everything > len(read)
