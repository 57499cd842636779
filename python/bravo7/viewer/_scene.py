"""What the viewer draws, as data: the arm's primitives, each rigid on one of ``fk_all``'s frames (or
on the world), with its placement in that frame. Pure NumPy, no viser: the view turns these into
scene nodes, the tests read them directly.

Frames are ``fk_all``'s: index 0 the base, ``k`` the link frame moved by joint ``k`` (1-based),
``dof + 1`` the tool. A primitive's world pose is ``fk_all(q)[frame] @ placement``. Lengths in m.
Cylinders and capsules have their axis along their own z, centred on their origin (the collision
shapes' convention, docs/collision.md).
"""

from __future__ import annotations

import dataclasses
from typing import Optional, Union

import numpy as np

from .. import Robot

WORLD = "world"
"""The ``frame`` of a primitive fixed in the world (an obstacle, a target, the water surface)."""

# Colours (RGB 0-255). The tool marker's magenta is used by nothing else: a screenshot test finds
# the tool by it.
ARM_COLOUR = (64, 110, 170)
JAW_COLOUR = (60, 60, 60)
SKELETON_COLOUR = (235, 130, 20)
JOINT_COLOUR = (30, 45, 90)
TOOL_COLOUR = (255, 0, 255)
HYDRO_COLOUR = (0, 190, 210)
BUOYANCY_COLOUR = (230, 190, 0)
CURRENT_COLOUR = (0, 150, 140)
OBSTACLE_COLOUR = (200, 60, 40)
TARGET_COLOUR = (40, 170, 60)
WATER_COLOUR = (70, 140, 230)

TOOL_MARKER_RADIUS = 0.012
"""Radius of the sphere drawn at the tool frame's origin (the jaw tip), m."""
JOINT_RADIUS = 0.018
JOINT_LENGTH = 0.05
SKELETON_RADIUS = 0.008
BOUNDLESS_EXTENT = 1.5
"""Half-spaces and tank walls have no edge: they are drawn this far (m) from their frame's origin."""


@dataclasses.dataclass(frozen=True)
class Primitive:
    """One drawable solid: ``kind`` one of sphere, capsule, cylinder, box, plane (the boundary
    ``z = 0`` of a half-space, drawn as a square of side ``2 × BOUNDLESS_EXTENT``), tube (the open
    cylinder ``x² + y² = radius²`` of a tank wall, ``z ∈ ±BOUNDLESS_EXTENT``); ``frame`` an
    ``fk_all`` index or ``WORLD``; ``placement`` (4, 4) frame ← primitive; ``radius``, ``length``
    (full, along z) and ``size`` (box edges, x y z) in m where the kind has them; ``group`` what
    it shows (arm, jaws, skeleton, joint, tool, collision, hydrodynamics, buoyancy, obstacle,
    target, water), which the view's options switch on and off; ``name`` for the scene tree and
    the labels; ``opacity`` 1 = opaque."""

    name: str
    kind: str
    frame: Union[int, str]
    placement: np.ndarray
    group: str
    colour: tuple
    radius: float = 0.0
    length: float = 0.0
    size: tuple = (0.0, 0.0, 0.0)
    opacity: float = 1.0
    label: Optional[str] = None


def _translation(p) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = p
    return t


def _z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation taking +z onto the unit vector ``axis``."""
    z = np.array([0.0, 0.0, 1.0])
    a = axis / np.linalg.norm(axis)
    v = np.cross(z, a)
    c = float(z @ a)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def segment(name: str, frame: Union[int, str], a: np.ndarray, b: np.ndarray, radius: float, group: str, colour: tuple, opacity: float = 1.0) -> Optional[Primitive]:
    """A cylinder from point ``a`` to point ``b`` (both in ``frame``), or None when they coincide."""
    d = np.asarray(b, float) - np.asarray(a, float)
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return None
    placement = _translation((np.asarray(a) + np.asarray(b)) / 2)
    placement[:3, :3] = _z_to(d)
    return Primitive(name, "cylinder", frame, placement, group, colour, radius=radius, length=length, opacity=opacity)


def _probe_states(robot: Robot, count: int = 8) -> np.ndarray:
    """A few joint states inside the limits (a continuous joint over ±π), seeded: to find which
    frame a link's segment is rigid on."""
    rng = np.random.default_rng(7)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    return lo + (hi - lo) * rng.random((count, robot.dof))


def _rigid_in(poses: np.ndarray, holder: int, point_frame: int) -> Optional[np.ndarray]:
    """The origin of ``point_frame`` in ``holder``'s coordinates when it is the same in every
    sampled state (to 1e-9 m), else None."""
    local = np.einsum("nij,nj->ni", np.linalg.inv(poses[:, holder]), poses[:, point_frame, :, 3])[:, :3]
    return local[0] if np.ptp(local, axis=0).max() < 1e-9 else None


def arm_primitives(robot: Robot) -> list[Primitive]:
    """The arm from primitives: a skeleton (a thin cylinder between successive frame origins, rigid
    on whichever of the two frames it is fixed in — the child for standard DH, the parent for URDF
    and modified DH), a joint drum on every joint's axis, the tool marker, and the robot's
    collision shapes (its links and jaws) where it has them."""
    states = _probe_states(robot)
    poses = robot.fk_all(states)
    frames = poses.shape[1]
    out: list[Primitive] = []
    for k in range(frames - 1):
        child = _rigid_in(poses, k + 1, k)
        parent = _rigid_in(poses, k, k + 1)
        if child is not None:
            seg = segment(f"skeleton/{k}", k + 1, child, np.zeros(3), SKELETON_RADIUS, "skeleton", SKELETON_COLOUR)
        elif parent is not None:
            seg = segment(f"skeleton/{k}", k, np.zeros(3), parent, SKELETON_RADIUS, "skeleton", SKELETON_COLOUR)
        else:  # pragma: no cover - a joint that moves its own frame's origin along two frames at once
            seg = None
        if seg is not None:
            out.append(seg)
    out += _joint_drums(robot, states[0], poses[0])
    out.append(Primitive("tool", "sphere", frames - 1, np.eye(4), "tool", TOOL_COLOUR, radius=TOOL_MARKER_RADIUS, label="tool (jaw tip)"))
    for obj in robot.collision_objects:
        if obj["frame"] == WORLD:
            continue
        group = "jaws" if "jaw" in obj["name"] else "arm"
        out.append(shape_primitive(obj, group, JAW_COLOUR if group == "jaws" else ARM_COLOUR))
    return out


def _joint_drums(robot: Robot, q: np.ndarray, poses: np.ndarray) -> list[Primitive]:
    """A short cylinder on each revolute joint's axis (a box along a prismatic one), rigid on the
    frame the joint moves. The axis comes from the world Jacobian: column ``k`` is
    ``[a × (p_tool − p); a]`` for a revolute joint of unit axis ``a`` through ``p``, so
    ``p_tool + a × v`` is a point of the axis; the drum is centred at the point of the axis
    nearest the moved frame's origin."""
    jac = robot.jacobian(q)
    tool = poses[-1, :3, 3]
    out = []
    for k in range(robot.dof):
        v, a = jac[:3, k], jac[3:, k]
        frame = poses[k + 1]
        inverse = np.linalg.inv(frame)
        if np.linalg.norm(a) > 1e-9:
            a = a / np.linalg.norm(a)
            point = tool + np.cross(a, v)
            origin = frame[:3, 3]
            centre = point + a * float(a @ (origin - point))
            ends = [centre - a * JOINT_LENGTH / 2, centre + a * JOINT_LENGTH / 2]
            local = [(inverse @ np.append(e, 1.0))[:3] for e in ends]
            drum = segment(f"joint/{robot.joint_names[k]}", k + 1, local[0], local[1], JOINT_RADIUS, "joint", JOINT_COLOUR)
            if drum is not None:
                out.append(drum)
        else:  # prismatic: a box along its direction at the moved frame's origin
            direction = inverse[:3, :3] @ (v / np.linalg.norm(v))
            placement = np.eye(4)
            placement[:3, :3] = _z_to(direction)
            out.append(Primitive(f"joint/{robot.joint_names[k]}", "box", k + 1, placement, "joint", JOINT_COLOUR, size=(0.03, 0.03, JOINT_LENGTH)))
    return out


def shape_primitive(obj: dict, group: str, colour: tuple, opacity: float = 1.0) -> Primitive:
    """A collision object (a dict of ``Robot.collision_objects``) as a primitive."""
    kind = obj["shape"]
    name = f"{group}/{obj['name']}"
    frame, placement = obj["frame"], np.asarray(obj["placement"], float)
    if kind == "sphere":
        return Primitive(name, "sphere", frame, placement, group, colour, radius=obj["radius"], opacity=opacity)
    if kind in ("capsule", "cylinder"):
        return Primitive(name, kind, frame, placement, group, colour, radius=obj["radius"], length=obj["length"], opacity=opacity)
    if kind == "box":
        return Primitive(name, "box", frame, placement, group, colour, size=tuple(float(s) for s in obj["size"]), opacity=opacity)
    if kind == "half_space":
        return Primitive(name, "plane", frame, placement, group, colour, opacity=min(opacity, 0.35), label=obj["name"])
    if kind == "tank_wall":
        return Primitive(name, "tube", frame, placement, group, colour, radius=obj["radius"], length=2 * BOUNDLESS_EXTENT, opacity=min(opacity, 0.25), label=obj["name"])
    raise ValueError(f"collision object {obj['name']!r}: unknown shape {kind!r}")


def obstacle_primitives(robot: Robot) -> list[Primitive]:
    """The robot's obstacles (collision objects fixed in the world): translucent red, each labelled
    with its name."""
    out = []
    for obj in robot.collision_objects:
        if obj["frame"] == WORLD:
            prim = shape_primitive(obj, "obstacle", OBSTACLE_COLOUR, opacity=0.45)
            out.append(dataclasses.replace(prim, label=f"obstacle: {obj['name']}"))
    return out


def _body_frame(body: dict) -> int:
    return 0 if body["joint"] is None else int(body["joint"]) + 1


def hydrodynamic_primitives(robot: Robot) -> list[Primitive]:
    """The cylinders the drag and added mass are computed on (``bodies[i]["hydrodynamics"]``),
    translucent cyan, on their bodies' frames."""
    out = []
    for i, body in enumerate(robot.bodies):
        h = body.get("hydrodynamics")
        if not h:
            continue
        centre, axis = np.asarray(h["center"], float), np.asarray(h["axis"], float)
        half = axis / np.linalg.norm(axis) * h["length"] / 2
        seg = segment(f"hydrodynamics/{i}", _body_frame(body), centre - half, centre + half, float(h["radius"]), "hydrodynamics", HYDRO_COLOUR, opacity=0.35)
        if seg is not None:
            out.append(seg)
    return out


def buoyancy_primitives(robot: Robot) -> list[Primitive]:
    """A small yellow sphere at each body's centre of buoyancy (the bodies that displace water);
    one labelled, as the key to the others: the first moving body's (the base's would sit among the
    base's own labels and obstacles)."""
    floating = [(i, b) for i, b in enumerate(robot.bodies) if b["volume"] > 0]
    keyed = next((i for i, b in floating if b["joint"] is not None), floating[0][0] if floating else None)
    return [
        Primitive(
            f"buoyancy/{i}", "sphere", _body_frame(body), _translation(body["center_of_buoyancy"]), "buoyancy", BUOYANCY_COLOUR, radius=0.01,
            label="centre of buoyancy (each yellow dot)" if i == keyed else None,
        )
        for i, body in floating
    ]
