"""See the arm: a 3-D view in the browser (``View``; ``robot.view()``; ``bravo7 view``), live or
replayed, and self-contained HTML recordings of it.

Built on viser (``pip install "bravo7[view]"``), whose page and client come from its own wheel: the
view works with no internet. It is served on 127.0.0.1 (this machine only) unless ``host`` says
otherwise. The arm is drawn from primitives (no manufacturer meshes): its collision shapes, a
skeleton between the frames' origins, a drum on each joint axis, a magenta sphere at the tool.
Frames are ``Robot.fk_all``'s, lengths m, angles rad, world +z up.

Modules: ``_scene`` (what is drawn, as data, no viser), ``_sources`` (what a replay reads),
``_meshes`` (a user's own URDF meshes, placed through their links' collisions), ``_view`` (the
server, the page's controls, replay, live, recordings).
"""

from ._scene import Primitive, arm_primitives
from ._sources import Motion, motion_of
from ._view import FPS, GROUPS, View, free_port, wxyz_of

__all__ = ["FPS", "GROUPS", "Motion", "Primitive", "View", "arm_primitives", "free_port", "motion_of", "wxyz_of"]
