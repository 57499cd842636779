"""A user's own URDF meshes on the arm. bravo7 ships none (the manufacturer's licence forbids
redistributing theirs); a user who has the URDF package points the view at it.

Where a mesh goes: the robot's collision objects are named ``<URDF link>/<k>`` (the k-th
``<collision>`` of that link) and placed on the robot's frames (docs/collision.md). A link's pose in
the frame its ``k``-th collision rides on is therefore ``placement · C_k⁻¹`` (``C_k`` that
collision's ``<origin>`` in the link), and each ``<visual>`` mesh of the link sits at that pose times
its own ``<origin>``. A link with no collision the robot knows cannot be placed: it is named in the
notes, not guessed.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import xml.etree.ElementTree as ElementTree
from typing import Optional, Sequence, Union

import numpy as np

from .. import ArgumentError, Robot

MESH_COLOUR = (90, 90, 100)


@dataclasses.dataclass(frozen=True)
class MeshPlacement:
    """A mesh file on one of the robot's frames: ``frame`` an ``fk_all`` index, ``placement`` (4, 4)
    frame ← mesh, ``scale`` (3,) the URDF's ``scale`` attribute, ``colour`` RGB 0–255 (the URDF's
    material where it gives one); ``name`` link/visual index."""

    name: str
    path: pathlib.Path
    frame: int
    placement: np.ndarray
    scale: tuple
    colour: tuple


def _origin(element: Optional[ElementTree.Element]) -> np.ndarray:
    """A URDF ``<origin xyz rpy>`` as a 4 × 4 pose (rpy: fixed-axis roll, pitch, yaw: R = Rz Ry Rx)."""
    pose = np.eye(4)
    if element is None:
        return pose
    xyz = [float(v) for v in element.get("xyz", "0 0 0").split()]
    r, p, y = (float(v) for v in element.get("rpy", "0 0 0").split())
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    pose[:3, :3] = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    pose[:3, 3] = xyz
    return pose


def _resolve(filename: str, urdf: pathlib.Path, package_dirs: Sequence[pathlib.Path]) -> Optional[pathlib.Path]:
    """The file a URDF names: ``package://pkg/rest`` under each of ``package_dirs`` (as
    ``dir/pkg/rest``, then ``dir/rest``) and beside the URDF's package (the folder above its
    ``urdf/``); ``file://`` and plain paths relative to the URDF. None when it is nowhere."""
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        roots = list(package_dirs) + [urdf.parent.parent.parent]
        candidates = [root / package / rest for root in roots] + [root / rest for root in package_dirs]
    else:
        plain = filename[len("file://") :] if filename.startswith("file://") else filename
        candidates = [urdf.parent / plain]
    return next((c for c in candidates if c.is_file()), None)


def urdf_meshes(robot: Robot, urdf: Union[str, pathlib.Path], package_dirs: Sequence[Union[str, pathlib.Path]] = ()) -> tuple[list[MeshPlacement], list[str]]:
    """The ``<visual>`` meshes of ``urdf`` placed on ``robot``'s frames, and notes on those that
    could not be (no collision of their link known to the robot, a file not found, a visual that
    is not a mesh). ``package_dirs``: folders holding the URDF's ``package://`` packages."""
    path = pathlib.Path(urdf)
    if not path.is_file():
        raise ArgumentError(f"meshes: expected the path of a URDF file, got {str(path)!r}, which is not a file")
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as e:
        raise ArgumentError(f"meshes: {path.name} is not well-formed XML: {e}") from None
    if root.tag != "robot":
        raise ArgumentError(f"meshes: expected a URDF (a <robot> root), got <{root.tag}> in {path.name}")
    dirs = [pathlib.Path(d) for d in package_dirs]
    materials = {m.get("name"): m for m in root.findall("material")}
    objects = {o["name"]: o for o in robot.collision_objects if o["frame"] != "world"}
    placed: list[MeshPlacement] = []
    notes: list[str] = []
    for link in root.findall("link"):
        name = link.get("name", "")
        visuals = link.findall("visual")
        if not visuals:
            continue
        anchor = None
        for k, collision in enumerate(link.findall("collision")):
            obj = objects.get(f"{name}/{k}")
            if obj is None:
                continue
            if not _same_geometry(collision, obj):
                # The robot's k-th collision of this link is another shape: its URDF differs from
                # this one (another order, another size), and placing by it would be a guess.
                notes.append(f"{name}: collision {k} is not the robot's {obj['name']} ({obj['shape']}), so it does not place this link")
                continue
            # frame ← link = (frame ← collision) · (link ← collision)⁻¹
            anchor = (int(obj["frame"]), np.asarray(obj["placement"], float) @ np.linalg.inv(_origin(collision.find("origin"))))
            break
        for v, visual in enumerate(visuals):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                notes.append(f"{name}: visual {v} is not a mesh (only meshes are read; the primitives are the collision shapes')")
                continue
            if anchor is None:
                notes.append(f"{name}: no collision of this link is known to {robot.name}, so its meshes cannot be placed")
                break
            file = _resolve(mesh.get("filename", ""), path, dirs)
            if file is None:
                notes.append(f"{name}: {mesh.get('filename')!r} not found (pass package_dirs=, the folders holding its package)")
                continue
            scale = tuple(float(s) for s in mesh.get("scale", "1 1 1").split())
            placed.append(MeshPlacement(f"{name}/{v}", file, anchor[0], anchor[1] @ _origin(visual.find("origin")), scale, _colour(visual, materials)))
    return placed, notes


def _same_geometry(collision: ElementTree.Element, obj: dict, tolerance: float = 1e-6) -> bool:
    """Whether a URDF ``<collision>``'s primitive is the robot's collision object ``obj`` (its
    kind and sizes to ``tolerance`` m); a mesh collision is never."""
    geometry = collision.find("geometry")
    if geometry is None:
        return False
    for kind, element in ((child.tag, child) for child in geometry):
        if kind == "box" and obj["shape"] == "box":
            size = [float(v) for v in element.get("size", "").split()]
            return len(size) == 3 and bool(np.allclose(size, obj["size"], atol=tolerance, rtol=0))
        if kind == "cylinder" and obj["shape"] == "cylinder":
            return abs(float(element.get("radius", "nan")) - obj["radius"]) <= tolerance and abs(float(element.get("length", "nan")) - obj["length"]) <= tolerance
        if kind == "sphere" and obj["shape"] == "sphere":
            return abs(float(element.get("radius", "nan")) - obj["radius"]) <= tolerance
    return False


def _colour(visual: ElementTree.Element, materials: dict) -> tuple:
    material = visual.find("material")
    if material is not None:
        color = material.find("color")
        if color is None and material.get("name") in materials:
            color = materials[material.get("name")].find("color")
        if color is not None:
            rgba = [float(c) for c in color.get("rgba", "0.35 0.35 0.4 1").split()]
            return tuple(int(round(255 * min(max(c, 0.0), 1.0))) for c in rgba[:3])
    return MESH_COLOUR
