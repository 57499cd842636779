"""The 3-D view: a viser server (its page and client are served from the viser wheel itself, so it
works with no internet) bound to 127.0.0.1 by default, showing the arm from primitives, with
joint sliders, the tool pose and the closest collision pair live, replays with a time slider,
the live arm through ``bravo7.reach.Arm``, and self-contained HTML recordings."""

from __future__ import annotations

import contextlib
import io
import math
import pathlib
import socket
import threading
import time
from typing import Any, Optional, Sequence, Union

import numpy as np

from .. import ArgumentError, InputTypeError, Robot
from .._rotations import quaternions
from . import _meshes, _scene
from ._scene import WORLD, Primitive
from ._sources import Motion, motion_of

FPS = 30.0
"""Frames per second of replays, recordings and the live view."""
MAX_RECORDED_FRAMES = 1800
"""A recording holds at most this many frames (a minute at 30 frames/s); a longer motion is
recorded at a lower frame rate (its duration ÷ 1799 between frames)."""
GROUPS = ("arm", "jaws", "meshes", "skeleton", "joint", "tool", "hydrodynamics", "buoyancy", "obstacle", "target", "water", "frames", "current")
"""What can be shown, each switched by ``View.show(group, visible)`` and a checkbox of the page."""
DEFAULT_HIDDEN = ("hydrodynamics", "buoyancy", "frames")
SPEEDS = ("0.25", "0.5", "1", "2", "4")
"""The replay speeds the page offers (× real time); ``replay(speed=...)`` adds another."""
GUI_HZ = 10.0
"""How often a replay or the live view updates the page's sliders, text and torque bars (the
scene itself is drawn at every frame)."""


def _viser() -> Any:
    try:
        import viser
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError('the 3-D view runs on viser: pip install "bravo7[view]"') from e
    return viser


def free_port(host: str = "127.0.0.1") -> int:
    """A TCP port free on ``host`` now (the system's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


def wxyz_of(rotations: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z), shape (..., 4), as viser orders them, of rotation matrices
    (..., 3, 3): ``bravo7._rotations.quaternions`` (Shepperd's method, w >= 0) reordered."""
    return np.roll(quaternions(np.asarray(rotations, dtype=float)), 1, axis=-1)


def _limits(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The sliders' ranges: the joint limits; a continuous joint (no limit) over ±π."""
    lo = np.where(np.isfinite(robot.lower), robot.lower, -math.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, math.pi)
    return lo, hi


class View:
    """A 3-D view of ``robot`` in the browser (``View(robot).url``; ``robot.view()`` is the same).

    ``host`` (default 127.0.0.1: only this machine can open it; ``"0.0.0.0"`` shares it on the
    network) and ``port`` (default: a free one). What is drawn at first: the arm (its collision
    shapes, a skeleton between the frame origins, a drum on each joint's axis, a magenta sphere at
    the tool), the obstacles and targets; ``meshes`` a URDF whose ``<visual>`` meshes (the user's own:
    bravo7 ships none) are drawn instead of the collision shapes (``package_dirs`` the folders of its
    ``package://`` packages; what cannot be placed is in ``notes``); on request (``show=`` a list of names of ``GROUPS``, or
    later ``view.show(name)``) the hydrodynamic cylinders, the centres of buoyancy and the frames
    (``frames="tool"`` or ``"all"``). ``water_surface`` (m, world z) draws the surface of the
    water, which the model does not know. The current (``robot.medium["current"]``) is an arrow.

    The page has a slider per joint (the robot's limits; a continuous joint over ±π) that moves
    the arm, shows the tool's pose and the closest pair of collision shapes (a red line between
    their nearest points when they overlap, green otherwise), bars of the joint torques (of a
    replay or the live arm, as a fraction of the effort limit), and, for a replay, a time slider,
    play/pause and the speed. ``q`` is the pose shown first (default ``robot.home``).

    Close with ``close()`` or use as a context manager. Changes to ``robot`` after the view is made
    (an obstacle added) are drawn after ``refresh()``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        host: str = "127.0.0.1",
        port: Optional[int] = None,
        q: Any = None,
        show: Sequence[str] = (),
        frames: Optional[str] = None,
        water_surface: Optional[float] = None,
        label: Optional[str] = None,
        meshes: Union[str, pathlib.Path, None] = None,
        package_dirs: Sequence[Union[str, pathlib.Path]] = (),
    ) -> None:
        if not isinstance(robot, Robot):
            raise InputTypeError(f"robot: expected a bravo7.Robot, got {type(robot).__name__}")
        if isinstance(show, str):
            raise ArgumentError(f"show: expected a list of group names, e.g. [{show!r}], got the string {show!r}")
        unknown = [g for g in show if g not in GROUPS]
        if unknown:
            raise ArgumentError(f"show: expected names among {list(GROUPS)}, got {unknown[0]!r}")
        if frames not in (None, "tool", "all"):
            raise ArgumentError(f"frames: expected None, 'tool' or 'all', got {frames!r}")
        if water_surface is not None and not (isinstance(water_surface, (int, float)) and math.isfinite(water_surface)):
            raise ArgumentError(f"water_surface: expected a finite height in m (world z), got {water_surface!r}")
        if port is not None and not (isinstance(port, int) and 0 < port < 65536):
            raise ArgumentError(f"port: expected a TCP port in 1..65535 or None (a free one), got {port!r}")
        first_q = self._checked_q(robot, robot.home if q is None else q)
        viser = _viser()
        self.robot = robot
        #: What could not be drawn of ``meshes`` (a link the robot has no collision of, a file not found).
        self.notes: list[str] = []
        self._user_meshes = _meshes.urdf_meshes(robot, meshes, package_dirs) if meshes is not None else None
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._player: Optional[threading.Thread] = None
        self._follower: Optional[threading.Thread] = None
        # viser prints a banner on start and a line on stop, whatever its verbose flag: the view
        # says where it is itself (``url``), so they are kept off the caller's stdout.
        with contextlib.redirect_stdout(io.StringIO()):
            self._server = viser.ViserServer(host=host, port=port if port is not None else free_port(host), label=label or f"bravo7: {robot.name}", verbose=False)
        if port is not None and self.port != port:  # viser moves on to the next free port: not what was asked
            taken = self.port
            self.close()
            raise ArgumentError(f"port: expected a free TCP port, got {port}, which is in use (viser would have served on {taken} instead)")
        try:
            self._setup(show, frames, water_surface, first_q)
        except BaseException:
            self.close()
            raise

    def _setup(self, show: Sequence[str], frames: Optional[str], water_surface: Optional[float], q: np.ndarray) -> None:
        self._server.gui.configure_theme(control_width="medium", show_logo=False, show_share_button=False)
        self._visible = {g: g not in DEFAULT_HIDDEN for g in GROUPS}
        if self._user_meshes is not None:  # the user's meshes in place of the collision shapes (a box toggles them back)
            self._visible["arm"] = self._visible["jaws"] = False
        for g in show:
            self._visible[g] = True
        self._frames_option = frames
        if frames is not None:
            self._visible["frames"] = True
        self._water_surface = water_surface
        self._nodes: dict[str, list[Any]] = {g: [] for g in GROUPS}
        self._frame_handles: list[Any] = []
        self._motion: Optional[Motion] = None
        self._playing = False
        self._speed = 1.0
        self._time = 0.0
        self._caption: Any = None
        self._caption_text: Optional[str] = None
        self._targets: list[tuple[str, np.ndarray, float]] = []
        self._last_gui = 0.0
        self._live_frames = 0
        self._live_errors = 0
        self._last_live = 0.0
        self._build_scene()
        self._build_gui()
        self.set_camera((1.1, -1.1, 0.8), (0.25, 0.0, 0.15))
        self._draw(q, None)

    # -- the server -------------------------------------------------------------------------------
    @property
    def host(self) -> str:
        """The address the page is served on."""
        return str(self._server.get_host())

    @property
    def port(self) -> int:
        """The TCP port the page is served on."""
        return int(self._server.get_port())

    @property
    def url(self) -> str:
        """The page's address, e.g. ``http://127.0.0.1:8080``."""
        host = "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host
        return f"http://{host}:{self.port}"

    def close(self) -> None:
        """Stops the replay, the live view and the server (idempotent)."""
        self._stop.set()
        for thread in (self._player, self._follower):
            if thread is not None and thread is not threading.current_thread():
                thread.join(timeout=2.0)
        with contextlib.redirect_stdout(io.StringIO()):
            self._server.stop()

    def __enter__(self) -> "View":
        return self

    def __exit__(self, *_: Any) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"View({self.robot.name}, {self.url})"

    # -- the scene --------------------------------------------------------------------------------
    def _primitives(self) -> list[Primitive]:
        robot = self.robot
        prims = _scene.arm_primitives(robot) + _scene.obstacle_primitives(robot)
        prims += _scene.hydrodynamic_primitives(robot) + _scene.buoyancy_primitives(robot)
        return prims

    def _build_scene(self) -> None:
        scene = self._server.scene
        scene.set_up_direction("+z")
        # Two lights of our own instead of viser's image-based lighting, which renders every colour
        # near white in Chromium's software WebGL (the headless tests' renderer) once a mesh is hidden.
        scene.configure_environment_map(None)
        scene.add_light_ambient("/lights/ambient", intensity=1.2)
        scene.add_light_directional("/lights/key", intensity=2.0, position=(1.0, -1.0, 2.0), cast_shadow=False)
        frames = self.robot.fk_all(self.robot.home).shape[0]
        self._frame_count = frames
        # One scene node per fk_all frame: a primitive rides on its frame's node, so a new pose is
        # one transform per frame (8 for a six-joint arm), whatever the number of shapes.
        self._frame_handles = [scene.add_frame(f"/arm/frame{k}", show_axes=False) for k in range(frames)]
        for prim in self._primitives():
            handle = self._add_primitive(prim)
            self._nodes[prim.group].append(handle)
            if prim.label:
                parent = "/world" if prim.frame == WORLD else f"/arm/frame{prim.frame}"
                where = prim.placement[:3, 3]
                label = scene.add_label(f"{parent}/labels/{prim.name}", prim.label, position=tuple(where), font_screen_scale=0.8, anchor="bottom-left")
                self._nodes[prim.group].append(label)
        self._add_meshes()
        self._add_frame_axes(frames)
        self._add_current()
        self._add_water()
        self._closest_line = scene.add_line_segments("/clearance/closest", np.zeros((1, 2, 3)), (0, 170, 0), thickness=0.004)
        self._closest_label = scene.add_label("/clearance/label", "", font_screen_scale=0.8, anchor="bottom-left")
        for name, pose, size in self._targets:
            self._draw_target(name, pose, size)
        if self._caption_text is not None:
            self._draw_caption()
        for group in GROUPS:
            self.show(group, self._visible[group])

    def _add_primitive(self, prim: Primitive) -> Any:
        scene = self._server.scene
        parent = "/world" if prim.frame == WORLD else f"/arm/frame{prim.frame}"
        name = f"{parent}/{prim.name}"
        wxyz = tuple(wxyz_of(prim.placement[:3, :3]))
        position = tuple(prim.placement[:3, 3])
        # No shadows: a cylinder casting one washes the whole scene out in Chromium's software
        # WebGL (SwiftShader, the headless tests' renderer), and they show nothing the arm needs.
        flat: dict[str, Any] = dict(cast_shadow=False, receive_shadow=False)
        common: dict[str, Any] = dict(wxyz=wxyz, position=position, **flat)
        opacity = None if prim.opacity >= 1 else prim.opacity
        if prim.kind == "sphere":
            return scene.add_icosphere(name, radius=prim.radius, color=prim.colour, opacity=opacity, subdivisions=2, **common)
        if prim.kind == "cylinder":
            return scene.add_cylinder(name, radius=prim.radius, height=prim.length, color=prim.colour, opacity=opacity, **common)
        if prim.kind == "capsule":
            node = scene.add_frame(name, show_axes=False, wxyz=wxyz, position=position)
            scene.add_cylinder(f"{name}/body", radius=prim.radius, height=prim.length, color=prim.colour, opacity=opacity, **flat)
            for end, z in (("a", -prim.length / 2), ("b", prim.length / 2)):
                scene.add_icosphere(f"{name}/{end}", radius=prim.radius, color=prim.colour, opacity=opacity, position=(0.0, 0.0, z), **flat)
            return node
        if prim.kind == "box":
            return scene.add_box(name, dimensions=prim.size, color=prim.colour, opacity=opacity, **common)
        if prim.kind == "plane":
            side = 2 * _scene.BOUNDLESS_EXTENT
            return scene.add_box(name, dimensions=(side, side, 0.002), color=prim.colour, opacity=opacity, **common)
        if prim.kind == "tube":
            return scene.add_cylinder(name, radius=prim.radius, height=prim.length, color=prim.colour, opacity=opacity, side="double", radial_segments=64, **common)
        raise ArgumentError(f"primitive {prim.name!r}: unknown kind {prim.kind!r}")  # pragma: no cover

    def _add_meshes(self) -> None:
        if self._user_meshes is None:
            return
        import trimesh  # viser's own dependency

        placements, self.notes = self._user_meshes[0], list(self._user_meshes[1])
        for m in placements:
            try:
                mesh: Any = trimesh.load(m.path, force="mesh")
            except Exception as e:  # trimesh raises many kinds for a file it cannot read
                self.notes.append(f"{m.name}: {m.path.name} could not be read as a mesh: {e}")
                continue
            vertices = np.asarray(mesh.vertices, dtype=float) * np.asarray(m.scale, dtype=float)
            handle = self._server.scene.add_mesh_simple(
                f"/arm/frame{m.frame}/meshes/{m.name}", vertices, np.asarray(mesh.faces), color=m.colour,
                wxyz=tuple(wxyz_of(m.placement[:3, :3])), position=tuple(m.placement[:3, 3]), cast_shadow=False, receive_shadow=False,
            )
            self._nodes["meshes"].append(handle)

    def _add_frame_axes(self, frames: int) -> None:
        scene = self._server.scene
        wanted = range(frames) if self._frames_option == "all" else [frames - 1]
        for k in wanted:
            self._nodes["frames"].append(scene.add_frame(f"/arm/frame{k}/axes", axes_length=0.08, axes_radius=0.004))
            name = "tool frame" if k == frames - 1 else ("base frame" if k == 0 else f"frame {k} ({self.robot.joint_names[k - 1]})")
            name += " (x red, y green, z blue)" if k in (0, frames - 1) else ""
            self._nodes["frames"].append(scene.add_label(f"/arm/frame{k}/axes_label", name, position=(0.0, 0.0, 0.09), font_screen_scale=0.7, anchor="bottom-left"))

    def _add_current(self) -> None:
        current = np.asarray(self.robot.medium["current"], dtype=float)
        speed = float(np.linalg.norm(current))
        if speed == 0.0 or self.robot.medium["density"] == 0.0:
            return
        start = np.array([-0.3, -0.3, 0.3])
        length = min(max(speed, 0.1), 0.5)  # drawn 0.1-0.5 m long; the label gives the speed
        tip = start + current / speed * length
        scene = self._server.scene
        self._nodes["current"].append(scene.add_arrows("/world/current", np.array([[start, tip]]), _scene.CURRENT_COLOUR, shaft_radius=0.006, head_radius=0.015, head_length=0.04))
        self._nodes["current"].append(scene.add_label("/world/current_label", f"water current {speed:.2f} m/s", position=tuple(start), font_screen_scale=0.8))

    def _add_water(self) -> None:
        if self._water_surface is None:
            return
        scene = self._server.scene
        z = float(self._water_surface)
        side = 2 * _scene.BOUNDLESS_EXTENT
        self._nodes["water"].append(scene.add_box("/world/water_surface", dimensions=(side, side, 0.001), color=_scene.WATER_COLOUR, opacity=0.2, position=(0.0, 0.0, z), cast_shadow=False, receive_shadow=False))
        self._nodes["water"].append(scene.add_label("/world/water_surface_label", f"water surface (z = {z:g} m)", position=(0.6, 0.6, z), font_screen_scale=0.8))

    def show(self, group: str, visible: bool = True) -> None:
        """Shows or hides one of ``GROUPS`` (e.g. ``"hydrodynamics"``)."""
        if group not in GROUPS:
            raise ArgumentError(f"group: expected one of {list(GROUPS)}, got {group!r}")
        self._visible[group] = bool(visible)
        for handle in self._nodes[group]:
            handle.visible = bool(visible)
        box = getattr(self, "_show_boxes", {}).get(group)
        if box is not None and box.value != bool(visible):
            box.value = bool(visible)

    def refresh(self) -> None:
        """Redraws the scene from the robot (after obstacles or collision shapes changed)."""
        with self._lock:
            for group in self._nodes.values():
                group.clear()
            self._caption = None
            self._server.scene.reset()
            self._build_scene()
            self._draw(self._q, self._tau)

    def add_target(self, name: str, pose: Any, size: float = 0.03) -> None:
        """Draws a target: ``pose`` a position (3,) m or a pose (4, 4), world frame; a green sphere
        of radius ``size`` m (with axes for a pose) labelled ``name``."""
        p = np.asarray(pose, dtype=float)
        if p.shape not in ((3,), (4, 4)) or not np.isfinite(p).all():
            raise ArgumentError(f"pose: expected a finite position (3,) or pose (4, 4), m, got shape {p.shape}")
        if not (isinstance(size, (int, float)) and math.isfinite(size) and size > 0):
            raise ArgumentError(f"size: expected a finite diameter > 0, m, got {size!r}")
        self._targets.append((name, p, float(size)))
        self._draw_target(name, p, float(size))

    def _draw_target(self, name: str, p: np.ndarray, size: float) -> None:
        position = p if p.shape == (3,) else p[:3, 3]
        scene = self._server.scene
        base = f"/world/targets/{name}"
        self._nodes["target"].append(scene.add_icosphere(base, radius=size / 2, color=_scene.TARGET_COLOUR, opacity=0.6, position=tuple(position), cast_shadow=False, receive_shadow=False))
        if p.shape == (4, 4):
            self._nodes["target"].append(scene.add_frame(f"{base}_axes", axes_length=0.06, axes_radius=0.003, wxyz=tuple(wxyz_of(p[:3, :3])), position=tuple(position)))
        self._nodes["target"].append(scene.add_label(f"{base}_label", f"target: {name}", position=tuple(position), font_screen_scale=0.8))

    def caption(self, text: str) -> None:
        """Writes ``text`` above the arm, in the scene (so that a recording carries it too)."""
        if not isinstance(text, str):
            raise InputTypeError(f"text: expected a string, got {type(text).__name__}")
        self._caption_text = text
        if self._caption is not None:
            self._caption.text = text
        else:
            self._draw_caption()

    def _draw_caption(self) -> None:
        self._caption = self._server.scene.add_label("/world/caption", self._caption_text, position=(0.0, 0.0, 0.75), font_screen_scale=1.1, anchor="bottom-center")

    def set_camera(self, position: Any, look_at: Any, fov: Optional[float] = None) -> None:
        """Points the camera of every open page, and of pages opened later: from ``position`` at
        ``look_at`` (m, world), +z up; ``fov`` the vertical field of view, rad."""
        position, look_at = np.asarray(position, float), np.asarray(look_at, float)
        cam = self._server.initial_camera
        cam.position, cam.look_at, cam.up = tuple(position), tuple(look_at), (0.0, 0.0, 1.0)
        if fov is not None:
            cam.fov = float(fov)
        for client in self._server.get_clients().values():
            with client.atomic():
                client.camera.up_direction = (0.0, 0.0, 1.0)
                client.camera.position = tuple(position)
                client.camera.look_at = tuple(look_at)
                if fov is not None:
                    client.camera.fov = float(fov)

    # -- the GUI ----------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self._server.gui
        robot = self.robot
        lo, hi = _limits(robot)
        with gui.add_folder("Joints (rad)"):
            self._sliders = []
            for k, name in enumerate(robot.joint_names):
                label = f"{k + 1} {name}" + (" (continuous, ±π)" if robot.continuous[k] else "")
                slider = gui.add_slider(label, min=float(lo[k]), max=float(hi[k]), step=0.001, initial_value=float(np.clip(robot.home[k], lo[k], hi[k])))
                slider.on_update(self._on_slider)
                self._sliders.append(slider)
        with gui.add_folder("Tool and clearance"):
            self._readout = gui.add_markdown("")
        with gui.add_folder("Joint torques (|τ| / effort limit)") as folder:
            self._torque_folder = folder
            self._torque_bars = [gui.add_progress_bar(0.0, color="blue") for _ in robot.joint_names]
            self._torque_text = gui.add_markdown("no torques: move a replay or the live arm")
        with gui.add_folder("Legend", expand_by_default=False):
            gui.add_markdown(
                "**blue**: the arm's collision shapes (jaws dark grey) · **orange**: skeleton between the frames' origins · "
                "**dark drums**: joint axes · **magenta**: the tool (jaw tip) · **red, translucent**: obstacles · "
                "**green**: targets · **line between two shapes**: their closest points (green apart, red overlapping) · "
                "**cyan, translucent**: the cylinders drag and added mass act on · **yellow dots**: centres of buoyancy · "
                "**teal arrow**: the water current (its speed labelled) · **pale blue sheet**: the water surface, when given · "
                "world frame: +z up, m"
            )
        with gui.add_folder("Show", expand_by_default=False):
            self._show_boxes = {}
            for group in GROUPS:
                box = gui.add_checkbox(group, initial_value=self._visible[group])
                box.on_update(lambda event, g=group: self.show(g, event.target.value))
                self._show_boxes[group] = box
        self._replay_folder = gui.add_folder("Replay", visible=False)
        with self._replay_folder:
            self._time_slider = gui.add_slider("t (s)", min=0.0, max=1.0, step=0.001, initial_value=0.0)
            self._time_slider.on_update(self._on_time)
            self._play = gui.add_checkbox("play", initial_value=False)
            self._play.on_update(self._on_play)
            self._speed_box = gui.add_dropdown("speed", SPEEDS, initial_value="1")
            self._speed_box.on_update(self._on_speed)
            self._source_text = gui.add_markdown("")

    # viser calls a control's callbacks for the server's own assignments too, with no client:
    # those are the view following itself, not a user's move.
    def _on_slider(self, event: Any) -> None:
        if event.client is None:
            return
        self.play(False)
        self.set_q(np.array([s.value for s in self._sliders]))

    def _on_time(self, event: Any) -> None:
        if event.client is None:
            return
        self.seek(self._time_slider.value)

    def _on_play(self, event: Any) -> None:
        if event.client is not None:
            self.play(event.target.value)

    def _on_speed(self, event: Any) -> None:
        self._speed = float(event.target.value)

    # -- poses ------------------------------------------------------------------------------------
    @property
    def q(self) -> np.ndarray:
        """The joint state drawn now, rad (dof,)."""
        with self._lock:
            return self._q.copy()

    @property
    def time(self) -> float:
        """The replay's time drawn now, s from its start (0 without a replay)."""
        return self._time

    @staticmethod
    def _checked_q(robot: Robot, q: Any) -> np.ndarray:
        x = np.asarray(q, dtype=float)
        if x.shape != (robot.dof,):
            raise ArgumentError(f"q: expected {robot.dof} joint angles, rad, shape ({robot.dof},), got shape {x.shape}")
        if not np.isfinite(x).all():
            raise ArgumentError(f"q: expected finite joint angles, rad, got {x.tolist()}")
        return x

    def set_q(self, q: Any, tau: Any = None) -> None:
        """Shows the arm at ``q`` (dof,) rad, with the joint torques ``tau`` (dof,) N·m if given."""
        x = self._checked_q(self.robot, q)
        t = None
        if tau is not None:
            t = np.asarray(tau, dtype=float)
            if t.shape != x.shape:
                raise ArgumentError(f"tau: expected {self.robot.dof} joint torques, N·m, shape ({self.robot.dof},), got shape {t.shape}")
        self._draw(x, t)

    def _draw(self, q: np.ndarray, tau: Optional[np.ndarray], readout: bool = True) -> bool:
        """Draws the arm at ``q``; whether the page's controls and text were updated too."""
        with self._lock:
            self._q, self._tau = q, tau
            poses = self.robot.fk_all(q)
            wxyz = wxyz_of(poses[:, :3, :3])
            # The page's controls and text follow a moving arm at most GUI_HZ times a second (the
            # scene at every frame): they are most of the messages a frame sends.
            now = time.monotonic()
            moving = self._playing or self._follower is not None
            gui = readout and (not moving or now - self._last_gui >= 1.0 / GUI_HZ)
            with self._server.atomic():
                for handle, pose, w in zip(self._frame_handles, poses, wxyz):
                    handle.position = pose[:3, 3]
                    handle.wxyz = w
                if gui:
                    self._last_gui = now
                    self._sync_sliders(q)
                    self._update_readout(q, poses[-1])
                    if tau is not None:
                        self._update_torques(tau)
                else:
                    self._update_clearance(q)
            return gui

    def _sync_sliders(self, q: np.ndarray) -> None:
        # A slider cannot show a value outside its range (a continuous joint past ±π, a log past a
        # limit): it stops at its end, while the arm is drawn at the true q (the readout says it).
        lo, hi = _limits(self.robot)
        for slider, value, a, b in zip(self._sliders, q, lo, hi):
            v = float(np.clip(value, a, b))
            if abs(slider.value - v) > 5e-4:
                slider.value = v

    def _update_readout(self, q: np.ndarray, tool: np.ndarray) -> None:
        """The page's text (tool position, closest pair) and the scene's line between the closest
        pair's nearest points, red when they overlap."""
        p = tool[:3, 3]
        lines = [f"**tool** (world, m): x {p[0]:+.3f}, y {p[1]:+.3f}, z {p[2]:+.3f}"]
        closest = self._update_clearance(q)
        if closest is None:
            lines.append("no collision pairs to check")
        else:
            objects = self.robot.collision_objects
            i, j, d = closest
            overlap = " (**overlap**)" if d.distance < 0 else ""
            lines.append(f"**closest pair**: {objects[i]['name']} – {objects[j]['name']}: {1000 * d.distance:+.1f} mm{overlap}")
        self._readout.content = "\n\n".join(lines)

    def _update_clearance(self, q: np.ndarray) -> Any:
        closest = self.robot.closest_collision_pair(q) if self.robot.checked_collision_pairs else None
        if closest is None:
            self._closest_line.visible = False
            self._closest_label.visible = False
            return None
        _, _, d = closest
        overlap = d.distance < 0
        self._closest_line.points = np.array([[d.point_a, d.point_b]])
        self._closest_line.colors = np.array([[(220, 0, 0)] * 2 if overlap else [(0, 170, 0)] * 2], dtype=np.uint8)
        self._closest_line.visible = True
        self._closest_label.position = tuple(d.point_b)
        self._closest_label.text = f"closest pair: {1000 * d.distance:.0f} mm {'overlap' if overlap else 'apart'}"
        self._closest_label.visible = True
        return closest

    def _update_torques(self, tau: np.ndarray) -> None:
        limit = np.asarray(self.robot.effort_limit, dtype=float)
        share = np.where(np.isfinite(limit) & (limit > 0), np.abs(tau) / np.where(limit > 0, limit, 1.0), 0.0)
        for bar, s in zip(self._torque_bars, share):
            value = float(min(100.0, 100.0 * s))
            if abs(bar.value - value) > 0.5:
                bar.value = value
                bar.color = "red" if s > 1.0 else "blue"
        # The bars from the top are joints 1, 2, ...: the text names them in that order.
        self._torque_text.content = "  \n".join(f"{k + 1} {n}: {t:+.2f} N·m ({100 * x:.0f} %)" for k, (n, t, x) in enumerate(zip(self.robot.joint_names, tau, share)))

    # -- replay -----------------------------------------------------------------------------------
    def replay(self, source: Any, *, play: bool = True, speed: float = 1.0, loop: bool = True, run: Optional[int] = None) -> Motion:
        """Loads a motion to replay — a ``Simulation``, ``OptimalMotion``, ``ArmLog``, a CSV bravo7
        wrote (``run`` picks one run of a scenario's CSV that holds several: default the first, and
        the page says which of how many), an MCAP file of ``sensor_msgs/JointState``, or
        ``(t, q[, tau])`` — shows its first pose, and plays it at ``speed`` × real time (from the
        start again when ``loop``) if ``play``. Returns what was read."""
        if not (isinstance(speed, (int, float)) and math.isfinite(speed) and speed > 0):
            raise ArgumentError(f"speed: expected a finite factor > 0 on real time, got {speed!r}")
        motion = motion_of(source, self.robot, run=run)
        with self._lock:
            self.play(False)
            self._motion, self._speed, self._loop = motion, float(speed), bool(loop)
            self._replay_folder.visible = True
            label = f"{float(speed):g}"
            if label not in self._speed_box.options:
                self._speed_box.options = tuple(sorted(set(self._speed_box.options) | {label}, key=float))
            self._speed_box.value = label
            self._time_slider.max = max(motion.duration, 1e-3)
            self._time_slider.step = max(motion.duration / 1000, 1e-3)
            self._source_text.content = f"{motion.source}: {len(motion.t)} samples over {motion.duration:.3f} s"
            self.seek(0.0)
        self.play(play)
        return motion

    def seek(self, time_s: float) -> None:
        """Shows the replay's pose at ``time_s`` (s from its start; clamped to the motion's
        duration, as the time slider is)."""
        motion = self._motion
        if motion is None:
            raise ArgumentError("seek: no replay loaded (call replay(source) first)")
        if isinstance(time_s, bool) or not isinstance(time_s, (int, float, np.floating, np.integer)) or not math.isfinite(time_s):
            raise ArgumentError(f"time_s: expected a finite time in s, got {time_s!r}")
        self._time = min(max(float(time_s), 0.0), motion.duration)
        k = motion.index_at(self._time)
        # The time slider follows with the other controls (at GUI_HZ while playing), and always at the ends.
        if self._draw(motion.q[k], None if motion.tau is None else motion.tau[k]) or self._time in (0.0, motion.duration):
            self._time_slider.value = self._time

    def play(self, playing: bool = True) -> None:
        """Starts or pauses the replay (a background thread draws 30 frames/s); the page's "play"
        box follows."""
        if self._motion is None:
            if playing:
                raise ArgumentError("play: no replay loaded (call replay(source) first)")
            return
        self._playing = bool(playing)
        if self._play.value != self._playing:
            self._play.value = self._playing
        if self._playing and (self._player is None or not self._player.is_alive()):
            self._player = threading.Thread(target=self._play_loop, name="bravo7-view-replay", daemon=True)
            self._player.start()

    def _play_loop(self) -> None:
        last = time.monotonic()
        while self._playing and not self._stop.is_set():
            time.sleep(1.0 / FPS)
            now = time.monotonic()
            motion = self._motion
            if motion is None:
                return
            t = self._time + (now - last) * self._speed
            last = now
            if t > motion.duration:
                if not self._loop:
                    self.seek(motion.duration)
                    self.play(False)
                    return
                t = 0.0
            self.seek(t)

    # -- live -------------------------------------------------------------------------------------
    def follow(self, arm: Any, hz: float = FPS) -> None:
        """Shows a (virtual or real) arm as it moves: a background thread reads ``arm`` (a
        ``bravo7.reach.Arm``; its ``read()``: positions, velocities, currents) ``hz`` times a
        second and draws it, until ``unfollow()`` or ``close()``. The arm's client is thread-safe:
        the program that commands it keeps its own loop."""
        if not (hasattr(arm, "read") and hasattr(arm, "joint_devices")):
            raise InputTypeError(f"arm: expected a bravo7.reach.Arm, got {type(arm).__name__}")
        if arm.dof != self.robot.dof:
            raise ArgumentError(f"arm: has {arm.dof} joints, expected the view's robot's {self.robot.dof}")
        if not (isinstance(hz, (int, float)) and math.isfinite(hz) and 0 < hz <= 120):
            raise ArgumentError(f"hz: expected a rate in (0, 120] Hz, got {hz!r}")
        self.unfollow()
        self._following = threading.Event()
        self._live_frames = 0
        self._live_errors = 0
        self._follower = threading.Thread(target=self._follow_loop, args=(arm, float(hz), self._following), name="bravo7-view-live", daemon=True)
        self._follower.start()

    def unfollow(self) -> None:
        """Stops following the arm (nothing when not following)."""
        if self._follower is not None:
            self._following.set()
            self._follower.join(timeout=2.0)
            self._follower = None

    @property
    def live_frames(self) -> int:
        """How many frames the live view has drawn since ``follow``."""
        return self._live_frames

    @property
    def live_errors(self) -> int:
        """How many of the live view's reads of the arm failed (no answer in the client's timeout)
        since ``follow``; the page says so while the arm is silent."""
        return self._live_errors

    def _follow_loop(self, arm: Any, hz: float, stop: threading.Event) -> None:
        period = 1.0 / hz
        wake = started = time.monotonic()
        while not (stop.is_set() or self._stop.is_set()):
            try:
                state = arm.read()
            except Exception as e:  # the arm did not answer in time: said on the page, tried again at the next frame
                self._live_errors += 1
                silent = time.monotonic() - (self._last_live or started)
                self._readout.content = f"**the arm is not answering** ({silent:.0f} s, {self._live_errors} failed reads: {e}); the pose shown is its last"
            else:
                self._last_live = time.monotonic()
                self._draw(np.asarray(state.q, float), np.asarray(state.torque, float))
                self._live_frames += 1
            wake += period
            pause = wake - time.monotonic()
            if pause > 0:
                stop.wait(pause)
            else:
                wake = time.monotonic()

    # -- recordings -------------------------------------------------------------------------------
    def save_html(self, path: Union[str, pathlib.Path], source: Any = None, *, fps: float = FPS) -> pathlib.Path:
        """Writes a self-contained HTML file of the scene (viser's own player inlined: it opens in a
        browser with neither bravo7, Python nor a network): the current pose, or the whole motion of
        ``source`` (default the loaded replay) at ``fps`` frames per second of its time (fewer when it
        would pass ``MAX_RECORDED_FRAMES``), played by the page's own timeline. Written to a
        temporary file beside ``path`` and renamed, so a failure leaves nothing half-written."""
        path = pathlib.Path(path)
        if not (isinstance(fps, (int, float)) and math.isfinite(fps) and fps > 0):
            raise ArgumentError(f"fps: expected frames per second > 0, got {fps!r}")
        motion = motion_of(source, self.robot) if source is not None else self._motion
        with self._lock:
            self.play(False)
            shown, tau = self._q, self._tau
            serializer = self._server.get_scene_serializer()
            try:
                if motion is not None:
                    # Recording draws every frame into the scene (an open page sees it run through).
                    count = max(2, min(MAX_RECORDED_FRAMES, int(math.floor(motion.duration * fps)) + 1))
                    times = np.linspace(0.0, motion.duration, count)
                    step = motion.duration / (count - 1) if motion.duration > 0 else 1.0 / fps
                    for k in (motion.index_at(t) for t in times):
                        self._draw(motion.q[k], None, readout=False)
                        serializer.insert_sleep(step)
                html = serializer.as_html()
            finally:
                self._draw(shown, tau)  # back to what was shown before
        tmp = path.with_name(f".{path.name}.partial")
        try:
            tmp.write_text(html, encoding="utf-8")
            tmp.replace(path)
        finally:
            tmp.unlink(missing_ok=True)
        return path
