"""The presets' collision geometry (``Robot.collision_objects``, the tables of
crates/bravo7-core/src/model/presets/urdf_collision.rs) against ``scripts/derive_collision_geometry.py``
run on the manufacturer's URDFs: the same primitives, on the same frames, placed the same to 1e-6 m."""

import importlib.util
import math

import numpy as np
import pytest

import bravo7
from conftest import REPO, reference_file


def _load_script():
    spec = importlib.util.spec_from_file_location("derive_collision_geometry", REPO / "scripts" / "derive_collision_geometry.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


DERIVE = _load_script()


def mismatches(objects, derived, tolerance=1e-6):
    """What differs between shipped objects and derived primitives (an empty list when they agree):
    names, frames, shapes and sizes exactly, placements to `tolerance` (m for the translation; the
    rotation matrix's entries, i.e. m per m of lever)."""
    if len(objects) != len(derived):
        return [f"{len(objects)} objects shipped, {len(derived)} derived"]
    problems = []
    for o, d in zip(objects, derived):
        name = f"{d['urdf_link']}/{d['urdf_index']}"
        if o["name"] != name or o["frame"] != d["frame_index"] or o["shape"] != d["kind"]:
            problems.append(f"{o['name']} on {o['frame']} ({o['shape']}) vs {name} on {d['frame_index']} ({d['kind']})")
            continue
        if d["kind"] == "box":
            sizes_agree = np.array_equal(o["size"], d["size"]["size"])
        else:
            sizes_agree = (o["radius"], o["length"]) == (d["size"]["radius"][0], d["size"]["length"][0])
        if not sizes_agree:
            problems.append(f"{name}: sizes {o} vs {d['size']}")
        moved = np.abs(o["placement"][:3, 3] - d["translation"]).max()
        turned = np.abs(o["placement"][:3, :3] - np.array(d["rotation"])).max()
        if moved > tolerance or turned > tolerance:
            problems.append(f"{name}: placement off by {moved:.3g} m, rotation entries by {turned:.3g}")
    return problems


@pytest.mark.parametrize("name", list(DERIVE.SOURCES))
def test_the_shipped_geometry_is_the_scripts_derivation_from_the_urdf(name):
    relative = DERIVE.SOURCES[name][0]
    reference_file(relative)
    if relative.endswith(".xacro"):
        pytest.importorskip("xacro")
    derived = DERIVE.derive(name)["objects"]
    objects = bravo7.Robot.preset(name).collision_objects
    assert mismatches(objects, derived) == []
    # Each primitive is constant on its frame but for the DH tables' differences from the URDFs
    # (measured: at most 6.6 mm on the MK1, 13.7 mm on the MK2, 3.9 mm FT, 4.6 mm Bravo 5, 1 µm
    # Alpha; rotations at most 0.0007°).
    for d in derived:
        assert d["position_spread"] < 0.015 and d["rotation_spread"] < math.radians(0.001), d
    # The comparison can fail: a placement 2 µm off, a frame off by one, a wrong size.
    for change in ("placement", "frame", "size"):
        changed = [dict(o) for o in objects]
        if change == "placement":
            changed[-1]["placement"] = changed[-1]["placement"] + np.pad(np.full((3, 1), 2e-6), ((0, 1), (3, 0)))
        elif change == "frame":
            changed[-1]["frame"] += 1
        elif changed[-1]["shape"] == "box":
            changed[-1]["size"] = changed[-1]["size"] * 1.001
        else:
            changed[-1]["radius"] *= 1.001
        assert len(mismatches(changed, derived)) == 1, change


def test_the_thesis_carries_bravo7s_geometry_on_the_same_link_frames():
    """The thesis's table is the 2020 table without its θ offsets: its link frames at q + offset are
    bravo7's at q, so bravo7's placements hold in the thesis's frames."""
    thesis, mk1 = bravo7.Robot.thesis(), bravo7.Robot.bravo7()
    a, b = thesis.collision_objects, mk1.collision_objects
    assert [o["name"] for o in a] == [o["name"] for o in b] and len(a) == 24
    assert all(o["frame"] == p["frame"] and np.array_equal(o["placement"], p["placement"]) for o, p in zip(a, b))
    assert thesis.allowed_collision_pairs == mk1.allowed_collision_pairs
    offsets = mk1.dh_table["theta"][:6]
    rng = np.random.default_rng(4)
    for q in rng.uniform(-math.pi, math.pi, size=(50, 6)):
        for i in range(7):
            np.testing.assert_allclose(thesis.frame_pose(q + offsets, i), mk1.frame_pose(q, i), atol=1e-12)
    # Without the offsets the frames differ: the relation is what makes the reuse right.
    assert np.abs(thesis.frame_pose(q, 3) - mk1.frame_pose(q, 3)).max() > 0.1


def test_a_model_from_a_urdf_has_its_collision_objects_and_one_without_has_none():
    robot = bravo7.Robot.bravo7()
    urdf = bravo7.Robot.from_urdf(robot.to_urdf(), "base_link", "tool")
    assert sorted(o["name"] for o in urdf.collision_objects) == sorted(o["name"] for o in robot.collision_objects)
    assert len(urdf.allowed_collision_pairs) == len(robot.allowed_collision_pairs)
    bare = bravo7.Robot.from_urdf(REPO / "tests" / "fixtures" / "planar_2r.urdf")
    assert bare.collision_objects == [] and bare.allowed_collision_pairs == []
    objects = bravo7.Robot.alpha5().collision_objects
    assert [o["frame"] for o in objects] == [0, 1, 2, 2, 2, 3, 4, 4, 4]
    assert objects[0]["shape"] == "cylinder" and objects[0]["radius"] == 0.02 and objects[0]["length"] == 0.15
