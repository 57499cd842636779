"""The collision geometry in `Robot.to_mjcf()` (docs/collision.md, "In files: URDF and MJCF"): every
object is a geom where bravo7 puts it (mj_kinematics' geom_xpos / geom_xmat against fk_all times the
placements, on seeded random states of every preset), with its shape and sizes in MuJoCo's
conventions, and MuJoCo's explicit contact pairs are exactly bravo7's checked pairs; where bravo7 says
a checked pair overlaps by more than 1 mm MuJoCo finds a contact, where every checked pair is more
than 1 mm apart it finds none.
"""

import numpy as np
import pytest

import bravo7
from conftest import random_q

mujoco = pytest.importorskip("mujoco", reason="mujoco (pip install mujoco) is the reference here")

STATES = 500


def geom_id(model, k):
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"collision{k}")


def expected_size(o):
    """MuJoCo's size of a bravo7 shape: radius; radius and half-length; half sides."""
    if o["shape"] == "sphere":
        return [o["radius"]]
    if o["shape"] in ("capsule", "cylinder"):
        return [o["radius"], o["length"] / 2]
    assert o["shape"] == "box", o["shape"]
    return list(np.asarray(o["size"]) / 2)


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_every_object_is_a_geom_where_bravo7_puts_it(name):
    robot = bravo7.Robot.preset(name)
    model = mujoco.MjModel.from_xml_string(robot.to_mjcf())
    data = mujoco.MjData(model)
    objects = robot.collision_objects
    ids = [geom_id(model, k) for k in range(len(objects))]
    assert min(ids) >= 0
    types = {"sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER, "box": mujoco.mjtGeom.mjGEOM_BOX}
    for o, g in zip(objects, ids):
        assert model.geom_type[g] == types[o["shape"]], o["name"]
        size = expected_size(o)
        np.testing.assert_array_equal(model.geom_size[g][: len(size)], size)
        # Not drawn by default, no contact from MuJoCo's body filter: only the explicit pairs.
        assert model.geom_group[g] == 3 and model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0
    q = random_q(robot, np.random.default_rng(11), STATES)
    frames = robot.fk_all(q)
    worst = 0.0
    for k in range(STATES):
        data.qpos[:] = q[k]
        mujoco.mj_kinematics(model, data)
        for o, g in zip(objects, ids):
            pose = frames[k, o["frame"]] @ o["placement"]
            worst = max(worst, np.abs(data.geom_xpos[g] - pose[:3, 3]).max(), np.abs(data.geom_xmat[g].reshape(3, 3) - pose[:3, :3]).max())
    assert worst < 1e-12, worst
    # Negative check: a geom moved by 1 µm is seen.
    model.geom_pos[ids[-1], 1] += 1e-6
    mujoco.mj_kinematics(model, data)
    pose = frames[-1, objects[-1]["frame"]] @ objects[-1]["placement"]
    assert np.abs(data.geom_xpos[ids[-1]] - pose[:3, 3]).max() > 5e-7


@pytest.mark.parametrize("name", bravo7.PRESETS)
def test_the_contact_pairs_are_the_checked_pairs_and_find_bravo7s_overlaps(name):
    robot = bravo7.Robot.preset(name)
    model = mujoco.MjModel.from_xml_string(robot.to_mjcf())
    data = mujoco.MjData(model)
    pairs = {frozenset((int(a), int(b))) for a, b in zip(model.pair_geom1, model.pair_geom2)}
    ids = [geom_id(model, k) for k in range(len(robot.collision_objects))]
    assert model.npair == len(robot.checked_collision_pairs)
    assert pairs == {frozenset((ids[i], ids[j])) for i, j in robot.checked_collision_pairs}
    q = random_q(robot, np.random.default_rng(12), STATES)
    d = robot.collision_distances(q)
    overlapping = apart = 0
    for k in range(STATES):
        data.qpos[:] = q[k]
        mujoco.mj_forward(model, data)
        touching = {(int(c.geom1), int(c.geom2)) for c in data.contact[: data.ncon]} | {(int(c.geom2), int(c.geom1)) for c in data.contact[: data.ncon]}
        for p, (i, j) in enumerate(robot.checked_collision_pairs):
            if d[k, p] < -1e-3:
                overlapping += 1
                assert (ids[i], ids[j]) in touching, (name, k, i, j, d[k, p])
            elif d[k, p] > 1e-3:
                apart += 1
                assert (ids[i], ids[j]) not in touching, (name, k, i, j, d[k, p])
    assert overlapping > 0 and apart > 0, (overlapping, apart)
    print(f"{name}: {overlapping} overlapping and {apart} separated pair-states agree with MuJoCo's contacts")
