"""``bravo7.reach.Arm``: a client of the Reach protocol for the real arm (a Bravo 7, Bravo 5 or
Alpha 5, or any Reach arm of 1 to 6 joints) and the virtual one.

Units at this interface are the model's: joint positions are the model's ``q`` (rad), converted
to and from the arm's own readings through the model's encoder map; the jaws in m; currents in A;
torques in N·m in the model's joint sign. The wire's mm and mA are converted here, once.
"""

from __future__ import annotations

import math
import numbers
import socket
import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Optional, Sequence
from urllib.parse import parse_qs, urlparse

import numpy as np

from bravo7._bravo7 import PRESETS, ArgumentError, FrameReader, InputTypeError, NonFiniteError, ProtocolError, Robot, ShapeError, _reach_pose_to_end_pos
from bravo7._codec import MAX_JOINTS, Mode, Packet, PacketId, decode, encode, joint_devices

_JAWS = 0x01
# The base computer: kinematics and the workspace restrictions (v1.12.5 Table 3).
_COMPUTER = 0x0E
#: The obstacle slots of each kind (v1.12.5 §5.4: up to four boxes and four cylinders).
OBSTACLE_SLOTS = 4
_BOX_IDS = (PacketId.BOX_OBSTACLE_1, PacketId.BOX_OBSTACLE_2, PacketId.BOX_OBSTACLE_3, PacketId.BOX_OBSTACLE_4)
_CYLINDER_IDS = (PacketId.CYLINDER_OBSTACLE_1, PacketId.CYLINDER_OBSTACLE_2, PacketId.CYLINDER_OBSTACLE_3, PacketId.CYLINDER_OBSTACLE_4)
# The farthest an obstacle may reach, m (the virtual arm's bound: 10 km, the core's bound on a shape).
_MAX_COORDINATE = 1e4
#: The COLLISION FLAG's types (v1.12.5 Table 38), by their byte.
COLLISION_TYPES = {0: "none", 1: "sibling", 2: "self", 3: "obstacle"}
# 20 frames of at most 66 bytes stay well inside one Ethernet MTU.
_FRAMES_PER_DATAGRAM = 20
#: The Bravo 7's joint torque per motor current, N·m/A, joints 1..6 (its actuators, V2.0 Table 6:
#: torque constant × gear ratio 120, an ideal gearbox). Any arm's: ``torque_per_amp(robot)``.
TORQUE_PER_AMP = np.asarray(Robot.bravo7().torque_per_amp)


def torque_per_amp(robot: Any) -> np.ndarray:
    """The joint torque per motor current (N·m/A, one per joint, base to wrist) of ``robot`` (a
    ``Robot`` or a preset name): its actuators', ``robot.torque_per_amp`` — the presets carry their
    documents' (the Bravo 7 presets V2.0 Table 6, Kt × 120; ``bravo5_mk2`` V2.0 Table 12, Kt × 120;
    ``alpha5`` Alpha V7 Table 4, Kt × Gr: 0.0134 × 1754.4, 0.0271 × 340.4; each gearbox taken as
    ideal), a renamed one keeps them. A robot without actuators (e.g. from a URDF) is an
    ``ArgumentError``."""
    if isinstance(robot, str):
        if robot not in PRESETS:
            raise ArgumentError(f"robot: expected a Robot or a preset name ({', '.join(PRESETS)}), got {robot!r}: pass torque_per_amp (N·m/A, one per joint)")
        robot = Robot.preset(robot)
    if not isinstance(robot, Robot):
        raise InputTypeError(f"robot: expected a Robot or a preset name, got {type(robot).__name__}")
    k = robot.torque_per_amp
    if k is None:
        raise ArgumentError(f"robot: {robot.name!r} carries no actuators (a preset does): pass torque_per_amp (N·m/A, one per joint)")
    return np.asarray(k)


_preset_torque_per_amp = torque_per_amp  # for Arm, whose argument of that name hides the function


def _checked_per_amp(values: Any, dof: int) -> np.ndarray:
    k = np.asarray(values, dtype=float)
    if k.shape != (dof,) or not np.all(np.isfinite(k) & (k > 0)):
        raise ArgumentError(f"torque_per_amp: expected ({dof},) positive finite values, N·m/A, got {k.tolist()}")
    return k


def _real(value: Any) -> Optional[float]:
    # bool is an int to Python, but ``timeout=True`` is a mistake, not one second.
    return None if isinstance(value, bool) or not isinstance(value, numbers.Real) else float(value)


def _seconds(value: Any, what: str) -> float:
    seconds = _real(value)
    if seconds is None or not (math.isfinite(seconds) and seconds > 0):
        raise ArgumentError(f"{what}: expected a finite number of seconds > 0, got {value!r}")
    return seconds


def _byte(value: Any, what: str) -> int:
    # One byte on the wire: a float or a bool would be truncated or read as 0/1 without a word.
    number = None if isinstance(value, bool) or not isinstance(value, numbers.Integral) else int(value)
    if number is None or not 0 <= number <= 255:
        raise ArgumentError(f"{what}: expected an integer in 0..=255, got {value!r}")
    return number


def _real_array(values: Any, what: str) -> np.ndarray:
    try:
        raw = np.asarray(values)
    except ValueError as e:  # ragged nesting
        raise InputTypeError(f"{what}: expected an array-like of real numbers, got {type(values).__name__}") from e
    # Integers and floats only: astype(float) would drop a complex part and read bools as 0/1.
    if raw.dtype.kind not in "iuf":
        raise InputTypeError(f"{what}: expected an array-like of real numbers, got {type(values).__name__} of dtype {raw.dtype}")
    return raw.astype(float)


def _finite(value: Any, what: str, unit: str) -> float:
    number = _real(value)
    if number is None or not math.isfinite(number):
        raise ArgumentError(f"{what}: expected a finite value in {unit}, got {value!r}")
    return number


@dataclass(frozen=True)
class BoxObstacle:
    """A box the arm must keep out of (workspace restrictions, v1.12.5 §5.4): two diagonally
    opposed corners ``corner1``, ``corner2`` (3,), m, in the arm's base (global) frame."""

    corner1: np.ndarray
    corner2: np.ndarray


@dataclass(frozen=True)
class CylinderObstacle:
    """A cylinder the arm must keep out of: the centres of its end faces ``end1``, ``end2`` (3,), m,
    base frame, and its ``radius``, m."""

    end1: np.ndarray
    end2: np.ndarray
    radius: float


@dataclass(frozen=True)
class Obstacles:
    """The arm's workspace restrictions: ``boxes`` and ``cylinders``, four slots each (index 1..4,
    stored at ``[index - 1]``), None where a slot is clear."""

    boxes: tuple[Optional[BoxObstacle], ...]
    cylinders: tuple[Optional[CylinderObstacle], ...]


@dataclass(frozen=True)
class Collision:
    """The arm's collision status (COLLISION FLAG and COLLISION COORDINATES, v1.12.5 §5.5).
    ``kind``: ``"none"``, ``"sibling"``, ``"self"`` or ``"obstacle"``; ``actuators``: the document's
    "number of previous actuators in collision"; ``obstacle_id``: the packet id of the obstacle in
    collision (0 if none); ``point`` (3,): where, m, base frame."""

    kind: str
    actuators: int
    obstacle_id: int
    point: np.ndarray


def _point(value: Any, what: str) -> np.ndarray:
    p = _real_array(value, what)
    if p.shape != (3,):
        raise ShapeError(f"{what}: expected a point [x, y, z], shape (3,), m, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise NonFiniteError(f"{what}: expected finite coordinates, m, got {p.tolist()}")
    if not np.all(np.abs(p) <= _MAX_COORDINATE):
        raise ArgumentError(f"{what}: expected coordinates within ±{_MAX_COORDINATE:g} m, got {p.tolist()}")
    return p


def _slot(index: Any) -> int:
    number = None if isinstance(index, bool) or not isinstance(index, numbers.Integral) else int(index)
    if number is None or not 1 <= number <= OBSTACLE_SLOTS:
        raise ArgumentError(f"index: expected an obstacle slot 1..={OBSTACLE_SLOTS}, got {index!r}")
    return number


class ArmTimeout(TimeoutError):
    """No reply in time: the message names the devices and packets that did not answer and, when an
    axis device is silent, the arm the client assumed and the devices the arm has (``Arm.devices``)."""


@dataclass(frozen=True)
class ArmState:
    """One reading of the arm. ``t``: host monotonic time, s; ``q``, ``qd`` (dof,): model joints,
    rad and rad/s; ``current`` (dof,): motor currents, A; ``torque`` (dof,): the joint torque the
    currents give (× the arm's torque per amp, model sign), N·m; ``jaw``: opening, m;
    ``jaw_velocity``: m/s."""

    t: float
    q: np.ndarray
    qd: np.ndarray
    current: np.ndarray
    torque: np.ndarray
    jaw: float
    jaw_velocity: float


@dataclass
class ArmLog:
    """A recording: host time ``t`` (N,) s; readings ``q``, ``qd`` (N, dof) rad, rad/s; ``current``
    (N, dof) A; ``torque`` (N, dof) N·m (the currents × the arm's torque per amp); ``jaw`` (N,) m;
    the last commanded ``q_command`` (N, dof) rad (NaN before the first command); ``joint_names``
    (dof,), the recording robot's (``Arm.record`` fills them; None for a log made without them)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    current: np.ndarray
    torque: np.ndarray
    jaw: np.ndarray
    q_command: np.ndarray
    joint_names: Optional[list] = None

    def to_csv(self, path: str) -> None:
        """Writes the log as CSV, one row per sample, units in the header."""
        header = ["t [s]"]
        dof = self.q.shape[1]
        for name, unit in (("q", "rad"), ("qd", "rad/s"), ("current", "A"), ("torque", "N*m"), ("q_command", "rad")):
            header += [f"{name}{i + 1} [{unit}]" for i in range(dof)]
        header.append("jaw [m]")
        table = np.column_stack([self.t, self.q, self.qd, self.current, self.torque, self.q_command, self.jaw])
        np.savetxt(path, table, delimiter=",", header=",".join(header), comments="", fmt="%.9g")

    def to_mcap(self, path: Any, robot: Optional[Robot] = None, *, start_time: int = 0, frame_prefix: str = "", compression: str = "zstd") -> None:
        """Writes the log as MCAP (``bravo7.mcap``, docs/logs.md): ``/joint_states`` (``q`` rad,
        ``qd`` rad/s, ``effort`` = ``torque`` N·m), ``/joint_currents`` (``effort`` = ``current``
        A), ``/jaw_state`` (``jaw`` m) and, with ``robot``, ``/tf`` (its frames by
        ``robot.fk_all(q)``, parent ``world``). The joint names are ``robot``'s, else the log's
        ``joint_names``; a robot whose names differ from the log's is an ``ArgumentError``. Stamps
        are ``start_time + round(t * 1e9)`` ns. ``q_command`` is not written. Needs
        ``pip install bravo7[mcap]``."""
        from .mcap import write_joint_log

        if robot is not None and not isinstance(robot, Robot):
            raise InputTypeError(f"robot: expected a bravo7.Robot (the joint names and the /tf frames) or None, got {type(robot).__name__}")
        if robot is None and self.joint_names is None:
            raise ArgumentError(
                "robot: expected a bravo7.Robot, or a log with joint_names (Arm.record fills them), for the joint names; got no robot and a log without joint_names"
            )
        if robot is not None and self.joint_names is not None and list(self.joint_names) != list(robot.joint_names):
            raise ArgumentError(f"robot: expected the recording arm's joints {list(self.joint_names)}, got {robot.name!r} with {list(robot.joint_names)}")
        write_joint_log(
            path,
            self.t,
            self.q,
            self.qd,
            self.torque,
            robot=robot,
            joint_names=self.joint_names,
            current=self.current,
            jaw=self.jaw,
            start_time=start_time,
            frame_prefix=frame_prefix,
            compression=compression,
        )


class _Udp:
    def __init__(self, host: str, port: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.connect((host, port))
        self.sock.settimeout(0.05)

    def write(self, frame: bytes) -> None:
        self.sock.send(frame)

    def read(self) -> bytes:
        try:
            return self.sock.recv(4096)
        except (socket.timeout, ConnectionRefusedError):
            return b""

    def close(self) -> None:
        self.sock.close()


class _Serial:
    def __init__(self, path: str, baud: int) -> None:
        try:
            import serial  # pyserial
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("bravo7.reach.Arm over serial needs pyserial: pip install pyserial") from e
        self.port = serial.Serial(path, baudrate=baud, timeout=0.05)

    def write(self, frame: bytes) -> None:
        self.port.write(frame)

    def read(self) -> bytes:
        waiting = self.port.in_waiting
        return bytes(self.port.read(max(1, waiting)))

    def close(self) -> None:
        self.port.close()


class Arm:
    """A Reach protocol client: ``Arm("udp://192.168.2.3:6789")`` or ``Arm("serial:///dev/ttyUSB0")``
    (``?baud=115200``). ``robot`` gives the arm: its joint count ``dof`` (the devices are the jaws
    0x01 and ``joint_devices(dof)``), the encoder map between readings and ``q`` (default
    ``Robot.bravo7()``); ``torque_per_amp`` (dof,) N·m/A turns currents into torques (default
    ``torque_per_amp(robot)``, the preset's actuator table: required for another robot).
    ``timeout`` (s) bounds every wait for a reply. Thread-safe: any thread may command and read;
    one background thread receives. Use as a context manager, or ``close()``.
    """

    def __init__(self, url: str, robot: Optional[Robot] = None, timeout: float = 0.5, torque_per_amp: Any = None) -> None:
        self.timeout = _seconds(timeout, "timeout")
        if not isinstance(url, str):
            raise InputTypeError(f"url: expected a string, udp://host:port or serial:///dev/..., got {type(url).__name__}")
        self.url = url
        if robot is not None and not isinstance(robot, Robot):
            raise InputTypeError(f"robot: expected a bravo7.Robot (e.g. Robot.preset(name)), got {type(robot).__name__}")
        self.robot = robot if robot is not None else Robot.bravo7()
        if self.robot.encoder_map is None:
            raise ArgumentError(f"robot: {self.robot.name!r} has no encoder map, so the arm's readings cannot be related to its q")
        sign, offset = self.robot.encoder_map
        self._sign, self._offset = np.asarray(sign, dtype=float), np.asarray(offset, dtype=float)
        #: Joints of the arm, and their devices, base to wrist.
        self.dof = int(self.robot.dof)
        self.joint_devices = joint_devices(self.dof)
        self._axes = (_JAWS,) + self.joint_devices
        #: Joint torque per motor current, N·m/A (dof,).
        self.torque_per_amp = _checked_per_amp(torque_per_amp, self.dof) if torque_per_amp is not None else _preset_torque_per_amp(self.robot)
        parsed = urlparse(url)
        if parsed.scheme == "udp":
            try:
                port = parsed.port
            except ValueError:  # urllib's "Port out of range" or a port that is no number
                port = None
            if parsed.hostname is None or port is None or parsed.query:
                raise ArgumentError(f"url: expected udp://host:port (a port in 0..=65535, no query), got {url!r}")
            self._link: Any = _Udp(parsed.hostname, port)
        elif parsed.scheme == "serial":
            baud = 115200
            query = parse_qs(parsed.query, keep_blank_values=True)
            # Only ?baud=N is read: another option would be ignored without a word.
            if set(query) - {"baud"} or len(query.get("baud", [""])) != 1 or not parsed.path:
                raise ArgumentError(f"url: expected serial:///dev/... with at most ?baud=N, got {url!r}")
            if "baud" in query:
                text = query["baud"][0]
                if not (text.isdigit() and int(text) > 0):
                    raise ArgumentError(f"url: expected ?baud= a positive whole number of bit/s, got {text!r} in {url!r}")
                baud = int(text)
            self._link = _Serial(parsed.path, baud)
        else:
            raise ArgumentError(f"url: expected udp://host:port or serial:///dev/..., got {url!r}")
        self._lock = threading.Lock()
        self._arrived = threading.Condition(self._lock)
        # (device, packet id) -> (host time, packet)
        self._latest: dict[tuple[int, int], tuple[float, Packet]] = {}
        self._listeners: list[Callable[[float, Packet], None]] = []
        self._q_command = np.full(self.dof, np.nan)
        self.dropped = 0
        self._running = True
        self._thread = threading.Thread(target=self._receive, name="bravo7-arm-client", daemon=True)
        self._thread.start()

    # -- the wire -------------------------------------------------------------------------------
    def _receive(self) -> None:
        reader = FrameReader()
        while self._running:
            try:
                data = self._link.read()
            except OSError:
                if not self._running:
                    return
                raise
            if not data:
                continue
            now = time.monotonic()
            if isinstance(self._link, _Udp):
                # A datagram holds whole frames: never glue a partial one to the next datagram.
                reader = FrameReader()
            for frame in reader.feed(data):
                try:
                    packet = decode(frame)
                except ValueError:
                    self.dropped += 1
                    continue
                with self._arrived:
                    self._latest[(packet.device_id, packet.packet_id)] = (now, packet)
                    listeners = list(self._listeners)
                    self._arrived.notify_all()
                for listener in listeners:
                    listener(now, packet)

    def send(self, *packets: Packet) -> None:
        """Sends packets. Over UDP the packets of one call share datagrams (the protocol allows
        several per datagram), so a command to all joints reaches the arm at once."""
        frames = [encode(p) for p in packets]
        with self._lock:
            if isinstance(self._link, _Udp):
                for k in range(0, len(frames), _FRAMES_PER_DATAGRAM):
                    self._link.write(b"".join(frames[k : k + _FRAMES_PER_DATAGRAM]))
            else:
                for frame in frames:
                    self._link.write(frame)

    def request(self, packet_ids: Iterable[int], devices: Optional[Sequence[int]] = None, timeout: Optional[float] = None) -> dict[tuple[int, int], Packet]:
        """Requests ``packet_ids`` (1 to 10) from each of ``devices`` (default every axis: the jaws
        and the joints) and waits for every reply; returns ``{(device, packet id): packet}``. Raises
        ``ArmTimeout`` naming what did not answer."""
        devices = self._devices(devices)
        ids = [_byte(i, "packet_ids") for i in packet_ids]
        if not 1 <= len(ids) <= 10:
            raise ArgumentError(f"packet_ids: expected 1 to 10 ids, got {len(ids)}")
        wait = self.timeout if timeout is None else _seconds(timeout, "timeout")
        wanted = {(d, i) for d in devices for i in ids}
        sent_at = time.monotonic()
        self.send(*(Packet(d, PacketId.REQUEST, bytes(ids)) for d in devices))
        deadline = sent_at + wait
        with self._arrived:
            while True:
                missing = {k for k in wanted if k not in self._latest or self._latest[k][0] < sent_at}
                if not missing:
                    return {k: self._latest[k][1] for k in wanted}
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                self._arrived.wait(left)
        devices_missing = sorted({d for d, _ in missing})
        names = ", ".join(f"device {d:#04x} (packets {', '.join(f'{p:#04x}' for _, p in sorted(k for k in missing if k[0] == d))})" for d in devices_missing)
        message = f"no reply from {self.url} within {deadline - sent_at:.3g} s: {names}"
        if set(devices_missing) & set(self._axes):
            # Perhaps another arm than the one assumed: ask it which devices it has.
            message += ". " + self._which_arm(self.devices())
        raise ArmTimeout(message)

    def devices(self, timeout: Optional[float] = None) -> tuple[int, ...]:
        """The axis devices of 0x01..0x07 (v1.12.5 Table 2: the jaws, axis A, to axis G) that answer
        a request for their position within ``timeout`` s (default the client's), sorted: what the
        arm is, as far as the protocol says (Table 3: 0x01..0x07 a Bravo 7, 0x01..0x05 a Bravo 5 or an
        Alpha 5). Waits the full ``timeout`` when a device is absent."""
        wait = self.timeout if timeout is None else _seconds(timeout, "timeout")
        candidates = range(_JAWS, _JAWS + MAX_JOINTS + 1)
        sent_at = time.monotonic()
        # One request per device, never to 0xFF (the document warns of replies colliding on RS-485).
        self.send(*(Packet(d, PacketId.REQUEST, bytes([PacketId.POSITION])) for d in candidates))
        deadline = sent_at + wait
        with self._arrived:
            while True:
                answered = tuple(d for d in candidates if self._latest.get((d, PacketId.POSITION), (-math.inf,))[0] >= sent_at)
                left = deadline - time.monotonic()
                if len(answered) == len(candidates) or left <= 0:
                    return answered
                self._arrived.wait(left)

    def _which_arm(self, answered: tuple[int, ...]) -> str:
        """What the devices that answered say of the arm, beside the one this client assumed."""
        assumed = (
            f"This client assumed {self.robot.name!r} ({self.dof} joints: devices {', '.join(f'{d:#04x}' for d in self.joint_devices)} "
            "and the jaws 0x01; Arm(url, robot=...) takes another, default Robot.bravo7())"
        )
        if not answered:
            return f"{assumed}; no device 0x01..0x07 answered a position request either: check the url, the link and that the arm is on"
        shown = ", ".join(f"{d:#04x}" for d in answered)
        functions = len(answered)
        if answered != tuple(range(_JAWS, _JAWS + functions)):
            return f"{assumed}; the devices that answer a position request are {shown}, which is no Reach arm's set (v1.12.5 Table 3)"
        if functions - 1 == self.dof:
            return f"{assumed}; its devices {shown} all answer a position request, so the arm is of that size but did not send the packets named"
        products = {7: "a Bravo 7", 5: "a Bravo 5 or an Alpha 5"}.get(functions, f"a {functions}-function arm")
        fitting = [name for name in PRESETS if name != "thesis" and Robot.preset(name).dof == functions - 1]
        advice = (
            f"pass its model, e.g. Arm(url, robot=bravo7.Robot.preset({fitting[-1]!r})) (the presets of {functions - 1} joints: {', '.join(fitting)})"
            if fitting
            else f"pass a Robot of {functions - 1} joints with an encoder map"
        )
        return f"{assumed}; the arm's devices are {shown}: {functions} functions, {functions - 1} joints and the jaws, as {products} has (v1.12.5 Table 3); {advice}"

    def latest(self, device: int, packet_id: int) -> Optional[tuple[float, Packet]]:
        """The last packet received from ``device`` with ``packet_id`` and its host time, or None."""
        with self._lock:
            return self._latest.get((int(device), int(packet_id)))

    # -- readings -------------------------------------------------------------------------------
    def _state(self, replies: dict[tuple[int, int], Packet], t: float) -> ArmState:
        def value(d: int, p: int) -> float:
            return replies[(d, p)].floats()[0]

        reading = np.array([value(d, PacketId.POSITION) for d in self.joint_devices])
        rate = np.array([value(d, PacketId.VELOCITY) for d in self.joint_devices])
        current = np.array([value(d, PacketId.CURRENT) for d in self.joint_devices]) * 1e-3
        q = self._sign * reading + self._offset
        return ArmState(
            t=t,
            q=q,
            qd=self._sign * rate,
            current=current,
            torque=self._sign * current * self.torque_per_amp,
            jaw=value(_JAWS, PacketId.POSITION) * 1e-3,
            jaw_velocity=value(_JAWS, PacketId.VELOCITY) * 1e-3,
        )

    def read(self, timeout: Optional[float] = None) -> ArmState:
        """Requests position, velocity and current of every axis and returns them in the model's terms."""
        t = time.monotonic()
        replies = self.request([PacketId.POSITION, PacketId.VELOCITY, PacketId.CURRENT], self._axes, timeout)
        return self._state(replies, t)

    # -- commands -------------------------------------------------------------------------------
    def _joints(self, values: Any, what: str) -> np.ndarray:
        array = _real_array(values, what)
        if array.shape != (self.dof,):
            raise ShapeError(f"{what}: expected shape ({self.dof},), got {array.shape}")
        if not np.all(np.isfinite(array)):
            raise NonFiniteError(f"{what}: expected finite values, got {array.tolist()}")
        return array

    def _devices(self, devices: Optional[Sequence[int]]) -> tuple[int, ...]:
        # Checked before anything is sent, so a bad id leaves no half-sent command behind.
        return self._axes if devices is None else tuple(_byte(d, "devices") for d in devices)

    def set_mode(self, mode: int, devices: Optional[Sequence[int]] = None) -> None:
        """Sets the operating mode (``bravo7.reach.Mode``) of ``devices`` (default every axis)."""
        byte = _byte(mode, "mode")
        self.send(*(Packet(d, PacketId.MODE, bytes([byte])) for d in self._devices(devices)))

    def command_position(self, q: Any, jaw: Optional[float] = None) -> None:
        """Position demands: model ``q`` (dof,) rad, and the jaws' opening in m. Demands beyond a
        joint's position limits are ignored by the arm (the protocol's rule)."""
        q = self._joints(q, "q")
        reading = self._sign * (q - self._offset)
        packets = [Packet.from_floats(d, PacketId.POSITION, [r]) for d, r in zip(self.joint_devices, reading)]
        if jaw is not None:
            packets.append(Packet.from_floats(_JAWS, PacketId.POSITION, [_finite(jaw, "jaw", "m") * 1e3]))
        with self._lock:
            self._q_command = q.copy()
        self.send(*packets)

    def command_velocity(self, qd: Any, jaw: Optional[float] = None) -> None:
        """Velocity demands: model ``qd`` (dof,) rad/s, jaws m/s (clamped by the arm to its limits)."""
        qd = self._joints(qd, "qd")
        packets = [Packet.from_floats(d, PacketId.VELOCITY, [r]) for d, r in zip(self.joint_devices, self._sign * qd)]
        if jaw is not None:
            packets.append(Packet.from_floats(_JAWS, PacketId.VELOCITY, [_finite(jaw, "jaw", "m/s") * 1e3]))
        self.send(*packets)

    def command_current(self, current: Any, jaw: Optional[float] = None) -> None:
        """Current demands: (dof,) A per joint (the torque is × ``torque_per_amp`` in the model's
        joint sign), jaws A. The arm clamps them to its current limits."""
        amps = self._joints(current, "current")
        packets = [Packet.from_floats(d, PacketId.CURRENT, [r * 1e3]) for d, r in zip(self.joint_devices, self._sign * amps)]
        if jaw is not None:
            packets.append(Packet.from_floats(_JAWS, PacketId.CURRENT, [_finite(jaw, "jaw", "A") * 1e3]))
        self.send(*packets)

    def command_pose(self, pose: Any) -> None:
        """A kinematic position demand to the base computer: ``pose`` (4, 4), base ← tool, m."""
        pose = _real_array(pose, "pose")
        if pose.shape != (4, 4):
            raise ShapeError(f"pose: expected shape (4, 4), a transform, got {pose.shape}")
        if not np.all(np.isfinite(pose)):
            raise NonFiniteError(f"pose: expected finite values, got {pose.tolist()}")
        # [x, y, z, yaw, pitch, roll], mm and rad: the protocol's convention, kept once in Rust
        # (bravo7_reach::kinematic), where the virtual arm reads it back.
        self.send(Packet.from_floats(0x0E, PacketId.KM_END_POS, _reach_pose_to_end_pos(pose)))

    # -- workspace restrictions (v1.12.5 §5.4, §5.5) -----------------------------------------
    def _workspace(self, what: str) -> None:
        # The document: "not available for manipulators with less than 5 functions" (the Bravo 5
        # and the Alpha 5, issue 22): refuse here rather than wait for a reply that never comes.
        if self.dof < 5:
            raise ArgumentError(f"{what}: {self.robot.name!r} ({self.dof} joints) has no workspace restrictions (obstacles need an arm of 5 or more joints, e.g. a Bravo 7)")

    def set_box_obstacle(self, index: int, corner1: Any, corner2: Any) -> None:
        """Sets box obstacle ``index`` (1..4, packet 0xA5..0xA8) to the box of two diagonally
        opposed corners ``corner1``, ``corner2`` (3,), m, in the arm's base frame (sent in mm). The
        corners must differ along x, y and z. The arm saves it; it replaces what the slot held."""
        self._workspace("set_box_obstacle")
        slot = _slot(index)
        a, b = _point(corner1, "corner1"), _point(corner2, "corner2")
        if np.any(a == b):
            raise ArgumentError(f"corner1, corner2: expected opposite corners of a box (different x, y and z), got {a.tolist()} and {b.tolist()}")
        self.send(Packet.from_floats(_COMPUTER, _BOX_IDS[slot - 1], [float(v) * 1e3 for v in (*a, *b)]))

    def set_cylinder_obstacle(self, index: int, end1: Any, end2: Any, radius: float) -> None:
        """Sets cylinder obstacle ``index`` (1..4, packet 0xAB..0xAE) to the cylinder whose end
        faces are centred at ``end1`` and ``end2`` (3,), m, base frame, of ``radius`` m (sent in mm)."""
        self._workspace("set_cylinder_obstacle")
        slot = _slot(index)
        a, b = _point(end1, "end1"), _point(end2, "end2")
        if np.array_equal(a, b):
            raise ArgumentError(f"end1, end2: expected two distinct end centres, got {a.tolist()} twice")
        r = _real(radius)
        if r is None or not (math.isfinite(r) and 0 < r <= _MAX_COORDINATE):
            raise ArgumentError(f"radius: expected a finite radius in (0, {_MAX_COORDINATE:g}] m, got {radius!r}")
        self.send(Packet.from_floats(_COMPUTER, _CYLINDER_IDS[slot - 1], [float(v) * 1e3 for v in (*a, *b, r)]))

    def clear_obstacle(self, kind: str, index: int) -> None:
        """Clears obstacle ``index`` (1..4) of ``kind`` (``"box"`` or ``"cylinder"``): sends the
        slot all zeros, which the virtual arm reads as "no obstacle" (the document does not say how
        to clear one; see docs/protocol.md)."""
        self._workspace("clear_obstacle")
        if kind not in ("box", "cylinder"):
            raise ArgumentError(f"kind: expected 'box' or 'cylinder', got {kind!r}")
        slot = _slot(index)
        if kind == "box":
            self.send(Packet.from_floats(_COMPUTER, _BOX_IDS[slot - 1], [0.0] * 6))
        else:
            self.send(Packet.from_floats(_COMPUTER, _CYLINDER_IDS[slot - 1], [0.0] * 7))

    def obstacles(self, timeout: Optional[float] = None) -> Obstacles:
        """Reads the eight obstacle slots back from the arm (one REQUEST), in m; an all-zero slot
        is clear (None)."""
        self._workspace("obstacles")
        replies = self.request(_BOX_IDS + _CYLINDER_IDS, (_COMPUTER,), timeout)

        def values(pid: int, n: int) -> Optional[np.ndarray]:
            v = np.array(replies[(_COMPUTER, pid)].floats(), dtype=float)
            if v.shape != (n,):
                raise ProtocolError(f"packet {pid:#04x}: expected {n} floats, got {v.size}")
            return None if not np.any(v) else v * 1e-3

        boxes: list[Optional[BoxObstacle]] = []
        for pid in _BOX_IDS:
            v = values(pid, 6)
            boxes.append(None if v is None else BoxObstacle(v[:3], v[3:]))
        cylinders: list[Optional[CylinderObstacle]] = []
        for pid in _CYLINDER_IDS:
            v = values(pid, 7)
            cylinders.append(None if v is None else CylinderObstacle(v[:3], v[3:6], float(v[6])))
        return Obstacles(tuple(boxes), tuple(cylinders))

    def collision(self, timeout: Optional[float] = None) -> Collision:
        """Reads the collision status (COLLISION FLAG 0xAF and COLLISION COORDINATES 0xB1): what the
        arm last stopped for (the virtual arm: docs/virtual-arm.md, "Workspace restrictions")."""
        self._workspace("collision")
        replies = self.request([PacketId.COLLISION_FLAG, PacketId.COLLISION_COORDINATES], (_COMPUTER,), timeout)
        flag = replies[(_COMPUTER, PacketId.COLLISION_FLAG)].data
        point = np.array(replies[(_COMPUTER, PacketId.COLLISION_COORDINATES)].floats(), dtype=float)
        if len(flag) != 3 or point.shape != (3,):
            raise ProtocolError(f"collision: expected 3 bytes and 3 floats, got {len(flag)} bytes and {point.size} floats")
        if flag[0] not in COLLISION_TYPES:
            raise ProtocolError(f"collision: unknown collision type {flag[0]:#04x} (expected 0..3)")
        return Collision(kind=COLLISION_TYPES[flag[0]], actuators=flag[1], obstacle_id=flag[2], point=point * 1e-3)

    def set_limits(self, device: int, *, position: Optional[Sequence[float]] = None, velocity: Optional[Sequence[float]] = None, current: Optional[Sequence[float]] = None) -> None:
        """Sets ``[min, max]`` limits of one device in its own readings: position rad (m for the
        jaws), velocity rad/s (m/s), current A. The arm keeps them within its factory limits."""
        device = _byte(device, "device")
        scale = 1e3 if device == _JAWS else 1.0
        packets = []
        for name, pid, pair, unit in (
            ("position", PacketId.POSITION_LIMITS, position, scale),
            ("velocity", PacketId.VELOCITY_LIMITS, velocity, scale),
            ("current", PacketId.CURRENT_LIMITS, current, 1e3),
        ):
            if pair is not None:
                limits = _real_array(pair, name)
                if limits.shape != (2,):
                    raise ShapeError(f"{name}: expected [min, max], shape (2,), got {limits.shape}")
                lo, hi = (float(v) for v in limits)
                if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
                    raise ArgumentError(f"{name}: expected finite [min, max] with min <= max, got {[lo, hi]}")
                packets.append(Packet.from_floats(device, pid, [hi * unit, lo * unit]))  # the wire's order: [max, min]
        self.send(*packets)

    def heartbeat(self, packet_ids: Sequence[int], hz: int, devices: Optional[Sequence[int]] = None) -> None:
        """Makes ``devices`` (default every axis) stream ``packet_ids`` (up to 10) at ``hz``
        (whole Hz, 1..255; 0 stops it)."""
        devices = self._devices(devices)
        ids = [_byte(i, "packet_ids") for i in packet_ids]
        if len(ids) > 10:
            raise ArgumentError(f"packet_ids: expected up to 10 ids, got {len(ids)}")
        rate = _byte(hz, "hz")  # whole Hz on the wire: 2.5 would become 2
        slots = bytes(ids + [0] * (10 - len(ids)))
        for d in devices:
            self.send(Packet(d, PacketId.HEARTBEAT_FREQUENCY, bytes([rate])), Packet(d, PacketId.HEARTBEAT_PACKETS, slots))

    def record(self, duration: float, hz: float = 100.0, on_sample: Optional[Callable[[ArmState], None]] = None) -> ArmLog:
        """Reads the arm at ``hz`` for ``duration`` s (``on_sample(state)`` may command it) and
        returns the log."""
        duration = _seconds(duration, "duration")
        rate = _real(hz)
        if rate is None or not (math.isfinite(rate) and rate > 0):
            raise ArgumentError(f"hz: expected a finite sampling rate > 0, Hz, got {hz!r}")
        hz = rate
        samples = int(round(duration * hz))
        if samples < 1:
            raise ArgumentError(f"duration: expected duration × hz to round to at least one sample, got {duration:g} s at {hz:g} Hz")
        rows: list[tuple[ArmState, np.ndarray]] = []
        start = time.monotonic()
        for k in range(samples):
            wake = start + k / hz
            pause = wake - time.monotonic()
            if pause > 0:
                time.sleep(pause)
            state = self.read()
            if on_sample is not None:
                on_sample(state)
            with self._lock:
                rows.append((state, self._q_command.copy()))
        return ArmLog(
            t=np.array([s.t - start for s, _ in rows]),
            q=np.array([s.q for s, _ in rows]),
            qd=np.array([s.qd for s, _ in rows]),
            current=np.array([s.current for s, _ in rows]),
            torque=np.array([s.torque for s, _ in rows]),
            jaw=np.array([s.jaw for s, _ in rows]),
            q_command=np.array([c for _, c in rows]),
            joint_names=list(self.robot.joint_names),
        )

    def listen(self, listener: Callable[[float, Packet], None]) -> None:
        """Calls ``listener(host_time, packet)`` for every packet received (on the receiving thread)."""
        with self._lock:
            self._listeners.append(listener)

    def close(self) -> None:
        """Stops the receiver and closes the link (idempotent)."""
        if self._running:
            self._running = False
            self._thread.join(timeout=1.0)
            self._link.close()

    def __enter__(self) -> "Arm":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


__all__ = [
    "Arm",
    "ArmState",
    "ArmLog",
    "ArmTimeout",
    "TORQUE_PER_AMP",
    "Mode",
    "torque_per_amp",
    "BoxObstacle",
    "CylinderObstacle",
    "Obstacles",
    "Collision",
    "COLLISION_TYPES",
    "OBSTACLE_SLOTS",
]
