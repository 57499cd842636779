#!/usr/bin/env python3
"""Where the manufacturer's URDF ``<collision>`` primitives sit in each preset's frames.

The presets are DH models; the URDFs are chains of fixed and moving joints with their own link frames.
For every ``<collision>`` primitive of a preset's URDF this script computes its placement in each
frame of the preset (base, link k) as

    inv(B · T_preset_frame(q)) · T_urdf_primitive(reading),   q = model.encoder_to_q(reading),

with B the URDF base link ← DH frame {0} offset that ``tests/presets.rs`` uses, over seeded random
readings within the URDF's limits, and picks the frame on which the placement is constant (the DH
and URDF chains differ by a few mm, so "constant" means the smallest spread). The placement reported
is the mean over the readings (the rotation: the mean matrix projected back onto SO(3)).

The URDF forward kinematics is written out here (a walk from ``base_link`` along the joints), so that
the result does not rest on bravo7's own URDF importer; it is checked against that importer for the
jaw base link. The arm joints take the reading; every other moving joint (the jaw's push rod and
fingers) stays at 0: the jaws as the URDF draws them.

Usage: ``scripts/derive_collision_geometry.py [--readings N] [--seed S] [--json FILE]``. It prints the
table; ``--json`` also writes the result (read by ``python/tests/test_collision_geometry.py``). Needs
the bravo7 package (its extension built), numpy, and ``xacro`` for ``bravo7_mk2_ft``; the reference
folder is ``$BRAVO7_REFERENCE`` (default ``../shared/reference`` beside the checkout).
"""

import argparse
import json
import math
import os
import pathlib
import sys
import tempfile
import xml.etree.ElementTree as ET

import numpy as np

import bravo7

REPO = pathlib.Path(__file__).resolve().parents[1]
MK1 = "urdf/reach_bravo_description/urdf"
MK2 = "urdf/reach_bravo_description_mk2/urdf"
ALPHA = "urdf/reach_alpha_description/urdf"

# URDF base link ← DH frame {0}, as in tests/presets.rs (the MK2 offset serves the FT arm and the
# Bravo 5, whose bases are the MK2's).
MK1_BASE = (0.0665, 0.0, 0.0368)
MK2_BASE = (-0.0010, 0.0, -0.00643)
ALPHA_BASE = (0.0, 0.0, 0.0008)

# preset: (URDF source relative to the reference folder, arm joints in reading order, base offset).
# `thesis` models the same arm as `bravo7` and reuses its geometry (no URDF of its own).
SOURCES = {
    "bravo7": (f"{MK1}/bravo_7_example.urdf", [f"bravo_axis_{c}" for c in "gfedcb"], MK1_BASE),
    "bravo7_mk2": (f"{MK2}/bravo_7_example.urdf", [f"bravo_axis_{c}" for c in "gfedcb"], MK2_BASE),
    "bravo7_mk2_ft": (f"{MK2}/bravo_7_ft.urdf.xacro", [f"bravo_axis_{c}" for c in "gfedcb"], MK2_BASE),
    "bravo5_mk2": (f"{MK2}/bravo_5_example.urdf", [f"bravo_axis_{c}" for c in "edcb"], MK2_BASE),
    "alpha5": (f"{ALPHA}/alpha_5_example.urdf", [f"alpha_axis_{c}" for c in "edcb"], ALPHA_BASE),
}
JAW_LINK = {"alpha5": "alpha_jaws_base_link"}


def reference_dir():
    return pathlib.Path(os.environ.get("BRAVO7_REFERENCE", REPO.parent / "shared" / "reference"))


def floats(text, default="0 0 0"):
    return [float(v) for v in (text if text is not None else default).split()]


def rpy_matrix(r, p, y):
    """URDF's rpy: R = Rz(y) · Ry(p) · Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def origin(element):
    """The 4×4 transform of an ``<origin>`` child (identity when absent)."""
    t = np.eye(4)
    o = element.find("origin")
    if o is not None:
        t[:3, :3] = rpy_matrix(*floats(o.get("rpy")))
        t[:3, 3] = floats(o.get("xyz"))
    return t


def axis_rotation(axis, angle):
    """Rotation by `angle` about the unit `axis` (Rodrigues)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def expand_ft_xacro(source):
    """The FT xacro as URDF text, its ``bravo_7`` macro on a ``base_link`` with ``name="bravo"`` (as in
    python/tests/test_family.py)."""
    import xacro

    package = source.parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        local = pathlib.Path(tmp) / source.name
        local.write_text(source.read_text().replace("$(find reach_bravo_description_mk2)", str(package)))
        wrapper = pathlib.Path(tmp) / "wrapper.urdf.xacro"
        wrapper.write_text(
            '<?xml version="1.0"?>\n<robot name="bravo_7" xmlns:xacro="http://ros.org/wiki/xacro">\n'
            f'  <xacro:include filename="{local}"/>\n  <link name="base_link"/>\n'
            '  <xacro:bravo_7 parent="base_link" name="bravo"><origin xyz="0 0 0" rpy="0 0 0"/></xacro:bravo_7>\n</robot>\n'
        )
        return xacro.process_file(str(wrapper)).toprettyxml()


class Urdf:
    """A URDF's links, joints and collision primitives, with forward kinematics from ``base_link``."""

    def __init__(self, text, arm_joints):
        root = ET.fromstring(text)
        self.text = text
        self.arm_joints = arm_joints
        self.parent_joint = {j.find("child").get("link"): j for j in root.findall("joint")}
        self.limits = []
        for name in arm_joints:
            joint = next(j for j in root.findall("joint") if j.get("name") == name)
            limit = joint.find("limit")
            if joint.get("type") == "continuous" or limit is None:
                self.limits.append((-math.pi, math.pi))
            else:
                self.limits.append((float(limit.get("lower")), float(limit.get("upper"))))
        self.primitives = []
        for link in root.findall("link"):
            for k, collision in enumerate(link.findall("collision")):
                geometry = collision.find("geometry")[0]
                self.primitives.append(
                    {
                        "link": link.get("name"),
                        "index": k,
                        "kind": geometry.tag,
                        "size": {key: floats(value) for key, value in geometry.attrib.items()},
                        "origin": origin(collision),
                    }
                )

    def link_poses(self, link, readings, memo):
        """base_link ← `link` for each row of `readings` (the arm joints; every other moving joint at
        0): ``(N, 4, 4)``, memoised per link in `memo`."""
        if link in memo:
            return memo[link]
        if link == "base_link":
            poses = np.broadcast_to(np.eye(4), (len(readings), 4, 4))
        else:
            joint = self.parent_joint[link]
            step = np.broadcast_to(origin(joint), (len(readings), 4, 4))
            name = joint.get("name")
            if name in self.arm_joints:
                assert joint.get("type") in ("revolute", "continuous"), name
                axis = floats(joint.find("axis").get("xyz"), "1 0 0")
                motion = np.zeros((len(readings), 4, 4))
                motion[:, 3, 3] = 1.0
                motion[:, :3, :3] = [axis_rotation(axis, a) for a in readings[:, self.arm_joints.index(name)]]
                step = step @ motion
            poses = self.link_poses(joint.find("parent").get("link"), readings, memo) @ step
        memo[link] = poses
        return poses

    def moving_joints_to(self, link):
        """How many arm joints lie between ``base_link`` and `link`: the preset frame it rides on is
        the base for 0, link frame k − 1 for k."""
        count = 0
        while link in self.parent_joint:
            joint = self.parent_joint[link]
            count += joint.get("name") in self.arm_joints
            link = joint.find("parent").get("link")
        assert link == "base_link", f"the chain ends at {link}, not base_link"
        return count

    def random_readings(self, rng, count):
        lo, hi = np.array(self.limits).T
        return rng.uniform(lo, hi, size=(count, len(self.arm_joints)))


def project_rotation(m):
    """The rotation nearest to `m` (Frobenius), by SVD."""
    u, _, vt = np.linalg.svd(m)
    d = np.sign(np.linalg.det(u @ vt))
    return u @ np.diag([1.0, 1.0, d]) @ vt


def rotation_angle(r):
    return math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))


def rpy_of(r):
    """URDF rpy of a rotation (the inverse of `rpy_matrix`, away from pitch = ±π/2)."""
    return [math.atan2(r[2, 1], r[2, 2]), math.atan2(-r[2, 0], math.hypot(r[2, 1], r[2, 2])), math.atan2(r[1, 0], r[0, 0])]


def scaled_axis(r):
    """The rotation vector (axis × angle, rad, angle ≤ π) of a rotation matrix, for nalgebra's
    ``Rotation3::new``: through the unit quaternion (Shepperd's choice of the largest component),
    accurate at every angle, π included."""
    t = np.trace(r)
    k = int(np.argmax([t, r[0, 0], r[1, 1], r[2, 2]]))
    if k == 0:
        w = math.sqrt(1.0 + t) / 2
        v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / (4 * w)
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        v = np.zeros(3)
        v[i] = math.sqrt(1.0 + r[i, i] - r[j, j] - r[m, m]) / 2
        w = (r[m, j] - r[j, m]) / (4 * v[i])
        v[j] = (r[j, i] + r[i, j]) / (4 * v[i])
        v[m] = (r[m, i] + r[i, m]) / (4 * v[i])
    if w < 0:  # q and −q are the same rotation: take the one of angle ≤ π
        w, v = -w, -v
    s = np.linalg.norm(v)
    if s == 0.0:
        return [0.0, 0.0, 0.0]
    angle = 2 * math.atan2(s, w)
    return [float(c * angle / s) for c in v]


def frame_name(i):
    return "base" if i == 0 else f"link {i - 1}"


def derive(preset, readings=1000, seed=22):
    """The preset's primitives, each with the frame it rides on, its placement there and the spreads."""
    relative, arm_joints, base_offset = SOURCES[preset]
    source = reference_dir() / relative
    if not source.is_file():
        raise FileNotFoundError(f"{relative} not found under {reference_dir()} (set BRAVO7_REFERENCE)")
    text = expand_ft_xacro(source) if source.name.endswith(".xacro") else source.read_text()
    urdf = Urdf(text, arm_joints)
    model = bravo7.Robot.preset(preset)
    base = np.eye(4)
    base[:3, 3] = base_offset
    rng = np.random.default_rng(seed)
    samples = urdf.random_readings(rng, readings)
    memo = {}
    # Checked against bravo7's importer: the two URDF kinematics must agree on the jaw base link.
    jaw_link = JAW_LINK.get(preset, "bravo_jaws_base_link")
    imported = bravo7.Robot.from_urdf(text, "base_link", jaw_link)
    fk_gap = np.abs(imported.fk(samples[:50]) - urdf.link_poses(jaw_link, samples, memo)[:50]).max()
    assert fk_gap < 1e-12, f"{preset}: this script's URDF kinematics and bravo7's differ by {fk_gap}"

    frames = model.dof + 1  # fk_all's frames 0 (base) .. dof (last link); the tool rides on the last
    q = np.array([model.encoder_to_q(r) for r in samples])
    preset_frames = base @ model.fk_all(q)[:, :frames]  # (N, frames, 4, 4), in the URDF's base_link
    inverse = np.linalg.inv(preset_frames)
    objects = []
    for primitive in urdf.primitives:
        world = urdf.link_poses(primitive["link"], samples, memo) @ primitive["origin"]
        spreads = []
        for i in range(frames):
            t = inverse[:, i] @ world
            mean_t = t[:, :3, 3].mean(axis=0)
            mean_r = project_rotation(t[:, :3, :3].mean(axis=0))
            pos = float(np.linalg.norm(t[:, :3, 3] - mean_t, axis=1).max())
            rot = max(rotation_angle(mean_r.T @ r) for r in t[:, :3, :3])
            spreads.append((pos, rot, mean_t, mean_r))
        # The frame is the one the URDF's chain puts the primitive on; its spread shows it constant.
        # The next best frame is reported to show the choice is clear: its position spread can be 0
        # (a primitive centred on a joint's axis) but its rotation spread is then large.
        chosen = urdf.moving_joints_to(primitive["link"])
        pos, rot, mean_t, mean_r = spreads[chosen]
        others = [i for i in range(frames) if i != chosen]
        runner_up = min(others, key=lambda i: spreads[i][0] + 0.1 * spreads[i][1])
        objects.append(
            {
                "urdf_link": primitive["link"],
                "urdf_index": primitive["index"],
                "kind": primitive["kind"],
                "size": primitive["size"],
                "frame": frame_name(chosen),
                "frame_index": chosen,
                "translation": [float(v) for v in mean_t],
                "rotation": [[float(v) for v in row] for row in mean_r],
                "rpy": rpy_of(mean_r),
                "scaled_axis": scaled_axis(mean_r),
                "position_spread": pos,
                "rotation_spread": rot,
                "runner_up": frame_name(runner_up),
                "runner_up_position_spread": spreads[runner_up][0],
                "runner_up_rotation_spread": spreads[runner_up][1],
            }
        )
    return {"preset": preset, "source": relative, "readings": readings, "seed": seed, "objects": objects}


def size_text(o):
    s = o["size"]
    if o["kind"] == "box":
        return "box " + " ".join(f"{1e3 * v:.2f}" for v in s["size"])
    return f"{o['kind']} r {1e3 * s['radius'][0]:.2f} l {1e3 * s['length'][0]:.2f}"


def rust_table(result):
    """The preset's primitives as the Rust table of model/presets/urdf_collision.rs (m, rad)."""
    objects = result["objects"]
    lines = [f"/// {result['source']}, for `{result['preset']}`.", "#[rustfmt::skip]", f"const {result['preset'].upper()}: [Primitive; {len(objects)}] = ["]
    for o in objects:
        if o["kind"] == "box":
            shape = "Solid::Cuboid([{:.6}, {:.6}, {:.6}])".format(*o["size"]["size"])
        else:
            shape = f"Solid::Cylinder {{ radius: {o['size']['radius'][0]:.6}, length: {o['size']['length'][0]:.8} }}"
        xyz = ", ".join(f"{v:.9f}" for v in o["translation"])
        rotation = ", ".join(f"{v:.9f}" for v in o["scaled_axis"])
        name = f"{o['urdf_link']}/{o['urdf_index']}"
        lines.append(f'    Primitive {{ name: "{name}", frame: {o["frame_index"]}, xyz: [{xyz}], rotation: [{rotation}], shape: {shape} }},')
    lines.append("];")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--readings", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=22)
    parser.add_argument("--json", type=pathlib.Path, help="also write the result here")
    parser.add_argument("--rust", action="store_true", help="print the tables of model/presets/urdf_collision.rs instead")
    args = parser.parse_args(argv)
    results = {}
    for preset in SOURCES:
        result = derive(preset, args.readings, args.seed)
        results[preset] = result
        if args.rust:
            print(rust_table(result))
            continue
        print(f"\n{preset}  ({result['source']}, {args.readings} readings, seed {args.seed})")
        print(f"  {'URDF link #':34} {'shape (mm)':26} {'frame':7} {'xyz (mm)':>26} {'rpy (rad)':>24}  spread mm / deg  next best: mm / deg")
        for o in result["objects"]:
            xyz = " ".join(f"{1e3 * v:8.3f}" for v in o["translation"])
            rpy = " ".join(f"{v:7.4f}" for v in o["rpy"])
            print(
                f"  {o['urdf_link'] + ' #' + str(o['urdf_index']):34} {size_text(o):26} {o['frame']:7} {xyz:>26} {rpy:>24}"
                f"  {1e3 * o['position_spread']:6.3f} / {math.degrees(o['rotation_spread']):6.4f}"
                f"  {o['runner_up']} {1e3 * o['runner_up_position_spread']:.1f} / {math.degrees(o['runner_up_rotation_spread']):.0f}"
            )
    results["thesis"] = dict(results["bravo7"], preset="thesis", reused_from="bravo7")
    if not args.rust:
        print("\nthesis: the same arm as bravo7, its geometry reused")
    if args.json:
        args.json.write_text(json.dumps(results, indent=1) + "\n")
        print(f"written to {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
