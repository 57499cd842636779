"""Logs in MCAP: the arm's recordings and the simulations as ROS 2 messages, for Foxglove,
Lichtblick and ``ros2 bag`` (docs/logs.md).

What is written (every stamp on one clock, SI units):

- ``/joint_states``, ``sensor_msgs/msg/JointState``: ``name`` = the robot's ``joint_names``,
  ``position`` rad, ``velocity`` rad/s (empty when the log has none), ``effort`` N·m, the joint
  torque (empty when the log has none); ``header.frame_id`` is empty.
- ``/tf``, ``tf2_msgs/msg/TFMessage`` (when a robot is given): one ``TransformStamped`` per frame of
  ``robot.fk_all(q)``, parent ``world`` and children ``frame0`` (the base, frame {0}), ``frame1`` ..
  ``frame{dof}`` (the link frames) and ``tool`` — the names ``Robot.frame_pose`` accepts — each the
  ``world <- frame`` pose (translation m, rotation a unit quaternion with w >= 0). ``frame_prefix``
  is put before every name, ``world`` included.
- ``/joint_currents``, ``sensor_msgs/msg/JointState`` (when the log has currents): the same names,
  ``effort`` = the motor currents in A, ``position`` and ``velocity`` empty.
- ``/jaw_state``, ``sensor_msgs/msg/JointState`` (when the log has the jaws): ``name`` =
  ``["jaws"]``, ``position`` = the opening in m.

Each sample ``k`` is one message per topic, with ``header.stamp`` and the MCAP ``log_time`` and
``publish_time`` all ``start_time + round(t[k] * 1e9)`` ns: ``start_time`` (ns, default 0) is the
epoch, so by default ``t = 0`` is 0 ns. It is also stored in the file's metadata record ``bravo7``
(``start_time_ns``, with the robot's name and the frames), from which :func:`read_joint_states`
takes it back.

Written and read with the MCAP project's library (``mcap``): its record classes write and read
every record of the file but the messages inside the chunks. What the library's
``Writer`` would do one message at a time in Python (~8 µs a message: 2.7 s for a minute of the
four topics at 1 kHz) is done here with NumPy for all samples at once: the CDR payloads (fixed
layouts: the names are known), the message records in the chunks and the message indexes. A
minute at 1 kHz takes 0.6–1.4 s to write and 0.2–0.4 s to read on an AMD EPYC core
(bench/mcap_benchmark.py, docs/logs.md; ``mcap-ros2-support``'s dictionary encoder 10–22 s). Needs
``pip install bravo7[mcap]``.
"""

from __future__ import annotations

import dataclasses
import io
import numbers
import os
import pathlib
import struct
import tempfile
import zlib
from typing import Any, Optional, Sequence, Union

import numpy as np

from . import ArgumentError, InputTypeError, NonFiniteError, Robot, ShapeError
from ._rotations import quaternions

JOINT_STATES = "/joint_states"
"""The topic of the joint positions, velocities and torques (``sensor_msgs/msg/JointState``)."""
TF = "/tf"
"""The topic of the frames' poses (``tf2_msgs/msg/TFMessage``)."""
JOINT_CURRENTS = "/joint_currents"
"""The topic of the motor currents (``sensor_msgs/msg/JointState``, ``effort`` in A)."""
JAW_STATE = "/jaw_state"
"""The topic of the jaws' opening (``sensor_msgs/msg/JointState``, one joint ``jaws``, m)."""
WORLD = "world"
"""The parent frame of every transform on ``/tf`` (after ``frame_prefix``)."""
JAWS = "jaws"
"""The joint name of the jaws on ``/jaw_state``."""
COMPRESSIONS = ("zstd", "lz4", "none")
"""The chunk compressions :func:`write_joint_log` accepts."""
METADATA = "bravo7"
"""The name of the metadata record bravo7 writes (``start_time_ns``, ``robot``, ``frames``)."""

_Path = Union[str, "os.PathLike[str]"]

# The ROS 2 message definitions (ros2msg, as `ros2 bag record` stores them: the message, then each
# type it uses after a line of 80 '=' and `MSG: package/Type`).
_SEPARATOR = "=" * 80 + "\n"
_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
_HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
JOINT_STATE_DEFINITION = (
    "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n" + _SEPARATOR + _HEADER + _SEPARATOR + _TIME
)
"""The ``ros2msg`` schema of ``sensor_msgs/msg/JointState`` (with ``std_msgs/Header`` and
``builtin_interfaces/Time``), as ``ros2 bag record`` stores it."""
TF_MESSAGE_DEFINITION = (
    "geometry_msgs/TransformStamped[] transforms\n"
    + _SEPARATOR
    + "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform\n"
    + _SEPARATOR
    + _HEADER
    + _SEPARATOR
    + _TIME
    + _SEPARATOR
    + "MSG: geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n"
    + _SEPARATOR
    + "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
    + _SEPARATOR
    + "MSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n"
)
"""The ``ros2msg`` schema of ``tf2_msgs/msg/TFMessage`` and the types it uses."""
JOINT_STATE = "sensor_msgs/msg/JointState"
"""The schema name of the JointState topics."""
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
"""The schema name of ``/tf``."""
# CDR, little endian (the encapsulation header of every payload).
_CDR_LE = b"\x00\x01\x00\x00"
_MAX_STAMP = (2**31 - 1) * 10**9  # builtin_interfaces/Time's sec is an int32


def _mcap() -> Any:
    """The MCAP library, imported when first needed, or an ImportError that says how to install it."""
    try:
        import mcap.reader  # noqa: F401
        import mcap.stream_reader  # noqa: F401
        import mcap.writer  # noqa: F401
    except ImportError as e:
        raise ImportError(f"bravo7.mcap needs the MCAP library ({e}): pip install bravo7[mcap]") from e
    import mcap

    return mcap


def frame_names(robot: Robot, frame_prefix: str = "") -> list[str]:
    """The child frame names on ``/tf`` for ``robot``, in the order of ``robot.fk_all``:
    ``frame0`` (the base, frame {0}), ``frame1`` .. ``frame{dof}`` (the link frames), ``tool``,
    each after ``frame_prefix``."""
    if not isinstance(robot, Robot):
        raise InputTypeError(f"robot: expected a bravo7.Robot, got {type(robot).__name__}")
    return [f"{frame_prefix}frame{i}" for i in range(robot.dof + 1)] + [f"{frame_prefix}tool"]


# --- encoding --------------------------------------------------------------------------------------


class _Layout:
    """A CDR payload whose layout is fixed (strings and sequence lengths known): the constant bytes,
    and where each variable field goes. Offsets are from the start of the payload; CDR alignment
    counts from the end of the 4-byte encapsulation header."""

    def __init__(self) -> None:
        self.data = bytearray(_CDR_LE)
        self.fields: dict[str, tuple[int, int]] = {}  # name -> (offset, count of 8-byte values)

    def align(self, n: int) -> None:
        self.data += b"\x00" * (-(len(self.data) - 4) % n)

    def u32(self, value: int) -> None:
        self.align(4)
        self.data += struct.pack("<I", value)

    def string(self, text: str) -> None:
        raw = text.encode("utf-8")
        self.u32(len(raw) + 1)
        self.data += raw + b"\x00"

    def stamp(self, name: str) -> None:
        self.align(4)
        self.fields[name] = (len(self.data), 0)
        self.data += b"\x00" * 8

    def doubles(self, name: str, count: int) -> None:
        self.align(8)
        self.fields[name] = (len(self.data), count)
        self.data += b"\x00" * (8 * count)

    def sequence(self, name: str, count: int) -> None:
        self.u32(count)
        if count:
            self.doubles(name, count)


def _joint_state_layout(names: Sequence[str], position: int, velocity: int, effort: int) -> _Layout:
    layout = _Layout()
    layout.stamp("stamp")
    layout.string("")  # header.frame_id
    layout.u32(len(names))
    for name in names:
        layout.string(name)
    layout.sequence("position", position)
    layout.sequence("velocity", velocity)
    layout.sequence("effort", effort)
    return layout


def _tf_layout(parent: str, children: Sequence[str]) -> _Layout:
    layout = _Layout()
    layout.u32(len(children))
    for i, child in enumerate(children):
        layout.stamp(f"stamp{i}")
        layout.string(parent)
        layout.string(child)
        layout.doubles(f"pose{i}", 7)  # translation x y z, rotation x y z w
    return layout


def _fill(layout: _Layout, samples: int, stamps: np.ndarray, values: dict) -> tuple[bytes, int]:
    """All ``samples`` payloads of ``layout``, one after another, and the length of one: the stamps
    (sec, nanosec) in every stamp field, ``values[name]`` (samples, count) in the others."""
    size = len(layout.data)
    table = np.empty((samples, size), dtype=np.uint8)
    table[:] = np.frombuffer(bytes(layout.data), dtype=np.uint8)
    sec_nsec = np.empty((samples, 2), dtype="<u4")
    sec_nsec[:, 0] = stamps // 10**9
    sec_nsec[:, 1] = stamps % 10**9
    stamp_bytes = sec_nsec.view(np.uint8)
    for name, (offset, count) in layout.fields.items():
        if count == 0:
            table[:, offset : offset + 8] = stamp_bytes
        else:
            block = np.ascontiguousarray(values[name], dtype="<f8").reshape(samples, count)
            table[:, offset : offset + 8 * count] = block.view(np.uint8)
    return table.tobytes(), size


# --- checking the input ----------------------------------------------------------------------------


def _path(path: Any, what: str = "path") -> pathlib.Path:
    if not isinstance(path, (str, os.PathLike)):
        raise InputTypeError(f"{what}: expected a file path (str or os.PathLike), got {type(path).__name__}")
    return pathlib.Path(os.fspath(path))


def _start_time(start_time: Any) -> int:
    if isinstance(start_time, bool) or not isinstance(start_time, numbers.Integral):
        raise InputTypeError(f"start_time: expected a whole number of ns (the stamp of t = 0), got {type(start_time).__name__} {start_time!r}")
    value = int(start_time)
    if not 0 <= value <= _MAX_STAMP:
        raise ArgumentError(f"start_time: expected 0 <= start_time <= {_MAX_STAMP} ns (an MCAP log_time is unsigned, a ROS stamp's sec an int32), got {value}")
    return value


def _names(joint_names: Any, dof: int, whose: str) -> list[str]:
    if joint_names is None:
        raise ArgumentError(f"{whose}: expected the joint names (a robot, or a log's joint_names), got none")
    if isinstance(joint_names, str) or not all(isinstance(n, str) for n in joint_names):
        raise InputTypeError(f"{whose}: expected a list of {dof} joint names (str), got {joint_names!r}")
    names = list(joint_names)
    if len(names) != dof:
        raise ShapeError(f"{whose}: expected {dof} joint names, one per column of q, got {len(names)}: {names}")
    return names


def _array(name: str, x: Any, samples: int, columns: Optional[int]) -> np.ndarray:
    """``x`` as floats of shape (samples, columns) (or (samples,) when columns is None), every value
    finite, or an error naming ``name``, the first bad row and what it holds."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputTypeError(f"{name}: expected an array of numbers, got {type(x).__name__} ({e})") from None
    shape: tuple = (samples,) if columns is None else (samples, columns)
    if a.shape != shape:
        raise ShapeError(f"{name}: expected shape {shape}, got {a.shape}")
    bad = ~np.isfinite(a if a.ndim == 2 else a[:, None]).all(axis=1)
    if bad.any():
        row = int(np.argmax(bad))
        raise NonFiniteError(f"{name}: expected finite values in every row, got NaN or inf in row {row} ({a[row].tolist()}) and {int(bad.sum()) - 1} more rows")
    return a


def _stamps(t: Any, start_time: int) -> tuple[np.ndarray, np.ndarray]:
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputTypeError(f"t: expected an array of times in s, got {type(t).__name__} ({e})") from None
    if t.ndim != 1 or t.size == 0:
        raise ShapeError(f"t: expected shape (N,) with N >= 1 samples, s, got {t.shape}")
    t = _array("t", t, t.size, None)
    steps = np.diff(t)
    if not (steps > 0).all():
        row = int(np.argmax(~(steps > 0))) + 1
        raise ArgumentError(f"t: expected strictly increasing times, got t[{row}] = {t[row]!r} s after t[{row - 1}] = {t[row - 1]!r} s")
    ns = np.rint(t * 1e9)
    first, last = start_time + ns[0], start_time + ns[-1]
    if first < 0 or last > _MAX_STAMP:
        raise ArgumentError(
            f"t: expected start_time + t * 1e9 within [0, {_MAX_STAMP}] ns (MCAP log_time is unsigned), got [{first:.0f}, {last:.0f}] ns "
            f"(t from {t[0]!r} s to {t[-1]!r} s, start_time {start_time} ns)"
        )
    stamps = start_time + ns.astype(np.int64)
    if not (np.diff(stamps) > 0).all():
        row = int(np.argmax(~(np.diff(stamps) > 0))) + 1
        raise ArgumentError(f"t: expected samples at least 1 ns apart (the stamps' resolution), got t[{row - 1}] = {t[row - 1]!r} s and t[{row}] = {t[row]!r} s")
    return t, stamps


# --- writing ---------------------------------------------------------------------------------------


def write_joint_log(
    path: _Path,
    t: Any,
    q: Any,
    qd: Any = None,
    effort: Any = None,
    *,
    robot: Optional[Robot] = None,
    joint_names: Optional[Sequence[str]] = None,
    current: Any = None,
    jaw: Any = None,
    start_time: int = 0,
    frame_prefix: str = "",
    compression: str = "zstd",
) -> None:
    """Writes a log as MCAP (the topics of the module docs): ``t`` (N,) s, strictly increasing;
    ``q`` (N, dof) rad; optional ``qd`` (N, dof) rad/s, ``effort`` (N, dof) N·m (joint torques),
    ``current`` (N, dof) A, ``jaw`` (N,) m. The joint names are ``robot.joint_names`` or
    ``joint_names``; with a ``robot``, ``/tf`` holds its frames at every sample (``robot.fk_all``,
    named as :func:`frame_names` says; ``frame_prefix`` before each), without one there is no
    ``/tf``. Stamps are ``start_time + round(t * 1e9)`` ns. ``compression`` of the chunks:
    ``"zstd"`` (default), ``"lz4"`` or ``"none"``.

    Every input is checked before anything is written (shapes, finite values — a NaN row is a
    ``NonFiniteError`` naming it —, names); the file is written beside ``path`` under a temporary
    name and renamed to ``path`` only when complete, so a failed write leaves no file (and an
    existing ``path`` untouched)."""
    target = _path(path)
    start_time = _start_time(start_time)
    if robot is not None and not isinstance(robot, Robot):
        raise InputTypeError(f"robot: expected a bravo7.Robot (its joint names and frames) or None, got {type(robot).__name__}")
    if not isinstance(frame_prefix, str):
        raise InputTypeError(f"frame_prefix: expected a str, got {type(frame_prefix).__name__}")
    if compression not in COMPRESSIONS:
        raise ArgumentError(f"compression: expected one of {', '.join(COMPRESSIONS)}, got {compression!r}")
    t, stamps = _stamps(t, start_time)
    samples = t.size
    try:
        q_shape = np.shape(q)
    except (TypeError, ValueError):
        q_shape = ()
    if len(q_shape) != 2:
        raise ShapeError(f"q: expected shape ({samples}, dof), rad, got {q_shape}")
    dof = int(q_shape[1])
    if robot is not None:
        if robot.dof != dof:
            raise ShapeError(f"q: expected {robot.dof} columns, one per joint of robot {robot.name!r}, got shape {q_shape}")
        names = list(robot.joint_names)
        if joint_names is not None and list(joint_names) != names:
            raise ArgumentError(f"joint_names: expected robot {robot.name!r}'s {names} (or None), got {list(joint_names)!r}")
    else:
        names = _names(joint_names, dof, "joint_names")
    q = _array("q", q, samples, dof)
    columns = {"position": q}
    for name, x in (("qd", qd), ("effort", effort)):
        if x is not None:
            columns[{"qd": "velocity", "effort": "effort"}[name]] = _array(name, x, samples, dof)
    current = None if current is None else _array("current", current, samples, dof)
    jaw = None if jaw is None else _array("jaw", jaw, samples, None)
    if target.is_dir():
        raise ArgumentError(f"path: expected a file to write, got the folder {target}")
    folder = target.parent if str(target.parent) else pathlib.Path(".")
    if not folder.is_dir():
        raise ArgumentError(f"path: expected a file in an existing folder, got {target} (the folder {folder} does not exist)")
    _mcap()  # the ImportError, if any, before the work

    # Every payload, encoded before the file is opened.
    topics = []
    layout = _joint_state_layout(names, dof, dof if "velocity" in columns else 0, dof if "effort" in columns else 0)
    topics.append((JOINT_STATES, JOINT_STATE, _fill(layout, samples, stamps, columns)))
    frames: list[str] = []
    if robot is not None:
        frames = frame_names(robot, frame_prefix)
        poses = np.asarray(robot.fk_all(q))  # (N, frames, 4, 4), world <- frame
        pose = np.empty((samples, len(frames), 7))
        pose[..., :3] = poses[..., :3, 3]
        pose[..., 3:] = quaternions(poses[..., :3, :3])
        layout = _tf_layout(frame_prefix + WORLD, frames)
        topics.append((TF, TF_MESSAGE, _fill(layout, samples, stamps, {f"pose{i}": pose[:, i] for i in range(len(frames))})))
    if current is not None:
        layout = _joint_state_layout(names, 0, 0, dof)
        topics.append((JOINT_CURRENTS, JOINT_STATE, _fill(layout, samples, stamps, {"effort": current})))
    if jaw is not None:
        layout = _joint_state_layout([JAWS], 1, 0, 0)
        topics.append((JAW_STATE, JOINT_STATE, _fill(layout, samples, stamps, {"position": jaw[:, None]})))

    metadata = {
        "start_time_ns": str(start_time),
        "robot": robot.name if robot is not None else "",
        "joint_names": ",".join(names),
        "frames": ",".join(frames),
        "parent_frame": frame_prefix + WORLD if frames else "",
    }
    handle, temporary = tempfile.mkstemp(dir=folder, prefix=f".{target.name}.", suffix=".part")
    try:
        with os.fdopen(handle, "wb") as stream:
            _write_file(stream, topics, stamps, metadata, compression)
        # mkstemp makes the file 0600: give it the mode any file of this user gets (umask applied).
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(temporary, 0o666 & ~umask)
        os.replace(temporary, target)
    except BaseException:
        try:
            os.unlink(temporary)
        except OSError:
            pass
        raise


CHUNK_SIZE = 1024 * 1024
"""The uncompressed size a chunk of messages reaches before the next begins, bytes (the MCAP
library's Writer's default)."""


def _write_file(stream: Any, topics: list, stamps: np.ndarray, metadata: dict, compression: str) -> None:
    """The MCAP file, as the MCAP library's ``Writer`` lays it out: the magic, the header, the
    schemas and channels, the metadata, the chunks, the data end, the summary (schemas, channels,
    statistics, chunk and metadata indexes, summary offsets), the footer, the magic. Every record
    but the messages is written by the library's record classes; the message records inside the
    chunks (opcode, length, channel, sequence, log_time, publish_time, payload: one per topic per
    sample, in time order) are laid out by NumPy, all at once — the Writer's ``add_message`` costs
    ~8 µs a message in Python, 2 s for a minute of four topics at 1 kHz —, and so are the message
    indexes after each chunk (each channel's log times and offsets in the chunk)."""
    mcap = _mcap()
    from mcap.data_stream import RecordBuilder
    from mcap.opcode import Opcode
    from mcap.records import Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Metadata, MetadataIndex, Schema, Statistics, SummaryOffset

    magic = mcap.writer.MCAP0_MAGIC
    samples = stamps.size
    records = RecordBuilder()
    schemas: dict[str, Schema] = {}
    for _, kind, _ in topics:
        if kind not in schemas:
            definition = {JOINT_STATE: JOINT_STATE_DEFINITION, TF_MESSAGE: TF_MESSAGE_DEFINITION}[kind]
            schemas[kind] = Schema(id=len(schemas) + 1, name=kind, encoding="ros2msg", data=definition.encode())
    channels = [Channel(id=i + 1, topic=topic, message_encoding="cdr", schema_id=schemas[kind].id, metadata={}) for i, (topic, kind, _) in enumerate(topics)]

    # One row per sample: its message records, one per topic, side by side.
    head = 1 + 8 + 2 + 4 + 8 + 8
    widths = [head + size for _, _, (_, size) in topics]
    row = sum(widths)
    table = np.empty((samples, row), dtype=np.uint8)
    at = 0
    sequence = np.arange(samples, dtype="<u4").reshape(samples, 1).view(np.uint8)
    times = stamps.astype("<u8").reshape(samples, 1).view(np.uint8)
    for channel, width, (_, _, (blob, size)) in zip(channels, widths, topics):
        table[:, at] = int(Opcode.MESSAGE)
        table[:, at + 1 : at + 9] = np.frombuffer(struct.pack("<Q", width - 9), dtype=np.uint8)
        table[:, at + 9 : at + 11] = np.frombuffer(struct.pack("<H", channel.id), dtype=np.uint8)
        table[:, at + 11 : at + 15] = sequence
        table[:, at + 15 : at + 23] = times
        table[:, at + 23 : at + 31] = times
        table[:, at + head : at + width] = np.frombuffer(blob, dtype=np.uint8).reshape(samples, size)
        at += width

    stream.write(magic)
    Header(profile="ros2", library="bravo7").write(records)
    for schema in schemas.values():
        schema.write(records)
    for channel in channels:
        channel.write(records)
    stream.write(records.end())
    offset = stream.tell()
    Metadata(name=METADATA, metadata=metadata).write(records)
    metadata_index = MetadataIndex(offset=offset, length=records.count, name=METADATA)
    stream.write(records.end())
    if compression == "zstd":
        import zstandard

        compress = zstandard.ZstdCompressor().compress
    elif compression == "lz4":
        import lz4.frame

        compress = lz4.frame.compress
    else:
        compress = None
    per_chunk = max(1, CHUNK_SIZE // row)
    chunk_indexes = []
    for first in range(0, samples, per_chunk):
        last = min(samples, first + per_chunk)
        data = table[first:last].tobytes()
        packed = compress(data) if compress is not None else data
        chunk = Chunk(
            compression=compression if compress is not None else "",
            data=packed,
            message_start_time=int(stamps[first]),
            message_end_time=int(stamps[last - 1]),
            uncompressed_crc=zlib.crc32(data),
            uncompressed_size=len(data),
        )
        start = stream.tell()
        chunk.write(records)
        length = records.count
        stream.write(records.end())
        # Each channel's message index: (log_time, offset in the chunk's records) per message.
        index_start = stream.tell()
        index_offsets = {}
        count = last - first
        rows = np.arange(count, dtype=np.uint64) * np.uint64(row)
        at = 0
        for channel, width in zip(channels, widths):
            index_offsets[channel.id] = stream.tell()
            pairs = np.empty((count, 2), dtype="<u8")
            pairs[:, 0] = stamps[first:last]
            pairs[:, 1] = rows + np.uint64(at)
            stream.write(struct.pack("<BQHI", int(Opcode.MESSAGE_INDEX), 2 + 4 + 16 * count, channel.id, 16 * count))
            stream.write(pairs.tobytes())
            at += width
        chunk_indexes.append(
            ChunkIndex(
                message_start_time=chunk.message_start_time,
                message_end_time=chunk.message_end_time,
                chunk_start_offset=start,
                chunk_length=length,
                message_index_offsets=index_offsets,
                message_index_length=stream.tell() - index_start,
                compression=chunk.compression,
                compressed_size=len(packed),
                uncompressed_size=len(data),
            )
        )
    DataEnd(data_section_crc=0).write(records)
    stream.write(records.end())

    summary_start = stream.tell()
    summary = RecordBuilder()
    offsets = []

    def group(opcode: int, items: list) -> None:
        begin = summary.count
        for item in items:
            item.write(summary)
        offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + begin, group_length=summary.count - begin))

    group(Opcode.SCHEMA, list(schemas.values()))
    group(Opcode.CHANNEL, channels)
    statistics = Statistics(
        attachment_count=0,
        channel_count=len(channels),
        channel_message_counts={c.id: samples for c in channels},
        chunk_count=len(chunk_indexes),
        message_count=samples * len(channels),
        message_end_time=int(stamps[-1]),
        message_start_time=int(stamps[0]),
        metadata_count=1,
        schema_count=len(schemas),
    )
    group(Opcode.STATISTICS, [statistics])
    group(Opcode.CHUNK_INDEX, chunk_indexes)
    group(Opcode.METADATA_INDEX, [metadata_index])
    summary_offset_start = summary_start + summary.count
    for item in offsets:
        item.write(summary)
    data = summary.end()
    crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start), zlib.crc32(data))
    stream.write(data)
    Footer(summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc).write(records)
    stream.write(records.end())
    stream.write(magic)


def write_simulation(sim: Any, robot: Robot, path: _Path, *, start_time: int = 0, frame_prefix: str = "", compression: str = "zstd") -> None:
    """Writes a ``Simulation`` (``robot.simulate(...)``) as MCAP: ``/joint_states`` with ``q``,
    ``qd`` and ``effort`` = ``tau`` (the applied torques, N·m), ``/tf`` with ``robot``'s frames
    (the robot that ran: its joint names and FK). Stamps ``start_time + round(t * 1e9)`` ns; see
    :func:`write_joint_log` for the options and the checks. Also ``Simulation.to_mcap(path,
    robot)``."""
    from . import Simulation

    if not isinstance(sim, Simulation):
        raise InputTypeError(f"sim: expected a bravo7.Simulation (robot.simulate(...)), got {type(sim).__name__}")
    if not isinstance(robot, Robot):
        raise InputTypeError(f"robot: expected the bravo7.Robot that ran the simulation (its joint names and frames), got {type(robot).__name__}")
    write_joint_log(path, sim.t, sim.q, sim.qd, sim.tau, robot=robot, start_time=start_time, frame_prefix=frame_prefix, compression=compression)


# --- reading ---------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class JointLog:
    """The joint states read from an MCAP file: ``t`` (N,) s since ``start_time``; ``q`` (N, dof)
    rad, ``qd`` (N, dof) rad/s and ``effort`` (N, dof) N·m (A on ``/joint_currents``), each None
    when the messages carry none;
    ``joint_names`` (dof,); ``start_time`` the epoch in ns (the stamp of t = 0); ``path`` and
    ``topic`` where they came from; ``clock`` which time ``t`` is: ``"header.stamp"``, or
    ``"log_time"`` for a recording whose headers carry no time (every stamp the same)."""

    t: np.ndarray
    q: Optional[np.ndarray]
    qd: Optional[np.ndarray]
    effort: Optional[np.ndarray]
    joint_names: list[str]
    start_time: int
    path: str
    topic: str
    clock: str = "header.stamp"


class _Cdr:
    """A little reader of one CDR payload (alignment from the end of the encapsulation header)."""

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[1] not in (0, 1):
            raise ValueError("not a CDR payload (no plain CDR encapsulation header)")
        self.data = data
        self.end = "<" if data[1] == 1 else ">"
        self.at = 4

    def align(self, n: int) -> None:
        self.at += -(self.at - 4) % n

    def u32(self) -> int:
        self.align(4)
        (value,) = struct.unpack_from(self.end + "I", self.data, self.at)
        self.at += 4
        return int(value)

    def string(self) -> str:
        n = self.u32()
        raw = self.data[self.at : self.at + n]
        if n == 0 or len(raw) != n:
            raise ValueError("a string runs past the payload")
        self.at += n
        return raw[:-1].decode("utf-8")

    def doubles(self) -> np.ndarray:
        n = self.u32()
        if n:
            self.align(8)
        values = np.frombuffer(self.data, dtype=self.end + "f8", count=n, offset=self.at)
        self.at += 8 * n
        return values


def _decode_joint_state(data: bytes) -> tuple[int, list[str], list[np.ndarray], list[int], bool]:
    """A JointState payload: its stamp (ns), names, (position, velocity, effort), where each of
    the three starts in the payload, and whether it is little endian."""
    r = _Cdr(data)
    sec, nanosec = struct.unpack_from(r.end + "iI", data, r.at)
    r.at += 8
    r.string()  # frame_id
    names = [r.string() for _ in range(r.u32())]
    arrays, offsets = [], []
    for _ in range(3):
        arrays.append(r.doubles())
        offsets.append(r.at - 8 * len(arrays[-1]))
    return sec * 10**9 + nanosec, names, arrays, offsets, r.end == "<"


def _chunk_data(chunk: Any) -> bytes:
    """The records of an MCAP chunk, decompressed with the libraries the MCAP library itself uses
    (zstandard, lz4), their size and CRC checked (a CRC of 0 is none, as the format says)."""
    if chunk.compression not in ("zstd", "lz4", ""):
        raise ValueError(f"a chunk compressed with {chunk.compression!r}, which is none of zstd, lz4 or none")
    try:
        if chunk.compression == "zstd":
            import zstandard

            data = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=chunk.uncompressed_size)
        elif chunk.compression == "lz4":
            import lz4.frame

            data = lz4.frame.decompress(chunk.data)
        else:
            data = chunk.data
    except ImportError:
        raise
    except Exception as e:  # zstandard.ZstdError, lz4's RuntimeError: damaged data
        raise ValueError(f"a {chunk.compression} chunk that does not decompress ({e})") from None
    if len(data) != chunk.uncompressed_size:
        raise ValueError(f"a chunk holds {len(data)} bytes, its record says {chunk.uncompressed_size}")
    if chunk.uncompressed_crc and zlib.crc32(data) != chunk.uncompressed_crc:
        raise ValueError(f"a chunk's CRC {zlib.crc32(data):#010x} is not the {chunk.uncompressed_crc:#010x} its record says")
    return bytes(data)


def _scan(source: pathlib.Path, topic: str) -> tuple:
    """An MCAP file's schemas and channels, bravo7's metadata, the topics it holds, the channels of
    ``topic`` and the payloads of their messages as (log_time, payload), in file order. A file with
    a summary is read through it (its chunk indexes: only the chunks that hold ``topic``, and no
    message index is read); one without, from start to end. The MCAP library reads the records; the
    records inside each chunk are walked here (:func:`_chunk_data`), only the messages of ``topic``
    kept (the library's readers make an object of every message, ~10 µs each)."""
    mcap = _mcap()
    from mcap.data_stream import ReadDataStream
    from mcap.opcode import Opcode
    from mcap.records import Channel, Chunk, Message, Metadata, Schema

    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    metadata: dict[str, str] = {}
    wanted: set[int] = set()
    picked: list[tuple[int, bytes]] = []

    def add_channel(channel: Channel) -> None:
        channels[channel.id] = channel
        if channel.topic == topic:
            wanted.add(channel.id)

    unpack = struct.unpack_from

    def walk(chunk: Chunk) -> None:
        data = _chunk_data(chunk)
        size = len(data)
        at = 0
        while at < size:
            opcode, length = unpack("<BQ", data, at)
            body, end = at + 9, at + 9 + length
            if end > size:
                raise ValueError(f"a record of {length} bytes runs past the end of its chunk ({size} bytes)")
            if opcode == Opcode.MESSAGE:
                (channel_id,) = unpack("<H", data, body)
                if channel_id in wanted:
                    picked.append((unpack("<Q", data, body + 6)[0], data[body + 22 : end]))
            elif opcode == Opcode.SCHEMA:
                schema = Schema.read(ReadDataStream(io.BytesIO(data[body:end])))
                schemas[schema.id] = schema
            elif opcode == Opcode.CHANNEL:
                add_channel(Channel.read(ReadDataStream(io.BytesIO(data[body:end]))))
            at = end

    with open(source, "rb") as stream:
        if stream.read(len(mcap.writer.MCAP0_MAGIC)) != mcap.writer.MCAP0_MAGIC:
            raise mcap.exceptions.InvalidMagic(b"")
        stream.seek(0)
        try:
            reader = mcap.reader.make_reader(stream, validate_crcs=True)
            summary = reader.get_summary()
            metadata = next((dict(m.metadata) for m in reader.iter_metadata() if m.name == METADATA), {}) if summary is not None else {}
        except (mcap.exceptions.McapError, struct.error, ValueError, EOFError, KeyError, MemoryError, OverflowError):
            # No summary, or a damaged one (an old MCAP library, given a garbage record length,
            # tries to read it all: a MemoryError): read the file from the start.
            summary = None
        if summary is not None and summary.chunk_indexes:
            schemas.update(summary.schemas)
            for channel in summary.channels.values():
                add_channel(channel)
            for index in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset):
                if index.message_index_offsets and not wanted & set(index.message_index_offsets):
                    continue  # the chunk's message indexes say it holds nothing of topic
                stream.seek(index.chunk_start_offset + 1 + 8)
                walk(Chunk.read(ReadDataStream(stream)))
        else:
            stream.seek(0)
            for record in mcap.stream_reader.StreamReader(stream, validate_crcs=True, emit_chunks=True).records:
                if isinstance(record, Chunk):
                    walk(record)
                elif isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    add_channel(record)
                elif isinstance(record, Message):
                    if record.channel_id in wanted:
                        picked.append((record.log_time, record.data))
                elif isinstance(record, Metadata) and record.name == METADATA:
                    metadata = dict(record.metadata)
    topics = {}
    for channel in channels.values():
        schema = schemas.get(channel.schema_id)
        topics[channel.topic] = schema.name if schema is not None else "(no schema)"
    return schemas, channels, metadata, topics, [channels[i] for i in sorted(wanted)], picked


def _decode_all(payloads: list, topic: str, source: pathlib.Path) -> tuple:
    """The stamps (ns), the joint names and the position, velocity and effort columns (each
    (M, dof), or None when empty) of JointState payloads. When every payload has the layout of the
    first (the same length and the same bytes but for the stamp and the numbers, as a log of one
    arm has), all are read at once from one table; otherwise one by one, and names or lengths that
    change are an error naming the message."""
    try:
        stamp, names, arrays, offsets, little = _decode_joint_state(payloads[0])
    except (ValueError, struct.error, UnicodeDecodeError) as e:
        raise ArgumentError(f"path: expected {JOINT_STATE} messages on {topic!r}, got message 0 of {source} that cannot be decoded ({e})") from None
    dof = len(names)
    widths = [len(a) for a in arrays]
    if any(w not in (0, dof) for w in widths):
        raise ArgumentError(
            f"path: expected a position, a velocity and an effort per joint, or none, on {topic!r}, got message 0 of {source} "
            f"with {dof} names, {widths[0]} positions, {widths[1]} velocities and {widths[2]} efforts"
        )
    m = len(payloads)
    size = len(payloads[0])
    if all(len(p) == size for p in payloads):
        table = np.frombuffer(b"".join(payloads), dtype=np.uint8).reshape(m, size)
        fixed = np.ones(size, dtype=bool)
        fixed[4:12] = False
        for offset, width in zip(offsets, widths):
            fixed[offset : offset + 8 * width] = False
        if (table[:, fixed] == table[0, fixed]).all():
            end = "<" if little else ">"
            sec = np.ascontiguousarray(table[:, 4:8]).view(end + "i4")[:, 0].astype(np.int64)
            nanosec = np.ascontiguousarray(table[:, 8:12]).view(end + "u4")[:, 0].astype(np.int64)
            columns = [
                np.ascontiguousarray(table[:, offset : offset + 8 * width]).view(end + "f8").astype(float) if width else None for offset, width in zip(offsets, widths)
            ]
            return sec * 10**9 + nanosec, names, columns
    stamps = np.empty(m, dtype=np.int64)
    values: list[list[np.ndarray]] = [[], [], []]
    for k, payload in enumerate(payloads):
        try:
            stamp, these, arrays, _, _ = _decode_joint_state(payload)
        except (ValueError, struct.error, UnicodeDecodeError) as e:
            raise ArgumentError(f"path: expected {JOINT_STATE} messages on {topic!r}, got message {k} of {source} that cannot be decoded ({e})") from None
        if these != names:
            raise ArgumentError(f"path: expected every message on {topic!r} to name the joints {names}, got message {k} of {source} naming {these}")
        for column, array, width in zip(values, arrays, widths):
            if len(array) != width:
                raise ArgumentError(f"path: expected {width} values per field on {topic!r} as in message 0, got message {k} of {source} with {len(array)}")
            column.append(array)
        stamps[k] = stamp
    return stamps, names, [np.array(c, dtype=float).reshape(m, dof) if w else None for c, w in zip(values, widths)]


def read_joint_log(path: _Path, topic: str = JOINT_STATES, *, start_time: Optional[int] = None) -> JointLog:
    """Reads the ``sensor_msgs/msg/JointState`` messages on ``topic`` of an MCAP file (bravo7's, or
    any ROS 2 recording's) in log-time order. ``t`` is ``(header.stamp - start_time) / 1e9`` s, with
    ``start_time`` (ns) by default the one bravo7 stored in the file's metadata, else the first
    message's stamp (so that t starts at 0). Every message must name the same joints in the same
    order and carry a ``position``, a ``velocity`` and an ``effort`` for each joint, or none (a
    field left empty is None in the result).

    A file that is not MCAP, one cut short or damaged, one without JointState messages on
    ``topic``, or one whose messages disagree is an ``ArgumentError`` that says which."""
    source = _path(path)
    if not isinstance(topic, str):
        raise InputTypeError(f"topic: expected a topic name (str), got {type(topic).__name__}")
    if start_time is not None:
        start_time = _start_time(start_time)
    mcap = _mcap()
    try:
        schemas, channels, metadata, topics, mine, picked = _scan(source, topic)
    except OSError as e:
        raise ArgumentError(f"path: expected a readable MCAP file, got {source}: {e.strerror or e}") from None
    except mcap.exceptions.InvalidMagic:
        raise ArgumentError(f"path: expected an MCAP file, got {source}, which does not start or end with the MCAP magic bytes (not MCAP, or cut short)") from None
    except (mcap.exceptions.McapError, struct.error, ValueError, EOFError, KeyError, MemoryError, OverflowError) as e:
        raise ArgumentError(f"path: expected a complete MCAP file, got {source}, which is cut short or damaged ({type(e).__name__}: {e})") from None
    if not picked:
        found = ", ".join(f"{name} ({kind})" for name, kind in sorted(topics.items())) or "no topics"
        raise ArgumentError(f"path: expected {JOINT_STATE} messages on topic {topic!r}, got none in {source} (it holds {found})")
    for channel in mine:
        schema = schemas.get(channel.schema_id)
        if schema is None or schema.name != JOINT_STATE or channel.message_encoding != "cdr":
            what = f"{schema.name if schema else 'no schema'} in {channel.message_encoding!r}"
            raise ArgumentError(f"path: expected {topic!r} to carry {JOINT_STATE} in CDR, got {what} in {source}")
    order = sorted(range(len(picked)), key=lambda k: picked[k][0])  # stable: file order among equal times
    stamps, names, (q, qd, effort) = _decode_all([picked[k][1] for k in order], topic, source)
    clock = "header.stamp"
    log_times = np.array([picked[k][0] for k in order], dtype=np.int64)
    if len(stamps) > 1 and np.all(stamps == stamps[0]) and np.any(log_times != log_times[0]):
        # Many ROS nodes publish JointState with an unset header (stamp 0): the recorder's log
        # time is then the only clock the file has, and it is used, said in ``clock``.
        stamps, clock = log_times, "log_time"
        if start_time is None:
            start_time = int(stamps[0])
    if start_time is None:
        stored = metadata.get("start_time_ns")
        start_time = int(stored) if stored is not None and stored.isdigit() else int(stamps[0])
    t = (stamps - start_time) / 1e9
    return JointLog(t=t, q=q, qd=qd, effort=effort, joint_names=names, start_time=start_time, path=str(source), topic=topic, clock=clock)


def read_joint_states(path: _Path, topic: str = JOINT_STATES, *, start_time: Optional[int] = None) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """``(t, q, joint_names)`` of the JointState messages on ``topic`` of an MCAP file: ``t`` (N,)
    s since ``start_time`` (see :func:`read_joint_log`, which this is, less the velocities and
    efforts), ``q`` (N, dof) rad, ``joint_names`` (dof,) as the messages name them. For a replay:
    ``robot.fk_all(q)`` gives the frames (order the columns by ``robot.joint_names`` first)."""
    log = read_joint_log(path, topic, start_time=start_time)
    if log.q is None:
        raise ArgumentError(f"path: expected a position per joint on {topic!r}, got messages of {log.path} with none (names {log.joint_names})")
    return log.t, log.q, log.joint_names


# --- the CSV logs ----------------------------------------------------------------------------------


def _read_table(path: pathlib.Path) -> tuple[list[str], list[str], np.ndarray, list[int]]:
    """The comment lines (``#``, without it), the column names, the rows of floats and each row's
    line number in the file (1-based) of a CSV log, or an ``ArgumentError`` that says where."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise ArgumentError(f"csv: expected a readable CSV log, got {path}: {e}") from None
    comments, header, rows, lines = [], None, [], []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        if line.startswith("#"):
            comments.append(line[1:].strip())
        elif header is None:
            header = [h.strip() for h in line.split(",")]
        else:
            cells = line.split(",")
            if len(cells) != len(header):
                raise ArgumentError(f"csv: expected {len(header)} values per line (one per header column), got {len(cells)} on line {number} of {path}")
            try:
                rows.append([float(c) for c in cells])
            except ValueError:
                bad = next(c for c in cells if not _is_float(c))
                raise ArgumentError(f"csv: expected numbers, got {bad.strip()!r} on line {number} of {path}") from None
            lines.append(number)
    if header is None or not rows:
        raise ArgumentError(f"csv: expected a header line and at least one row, got {'no header' if header is None else 'no rows'} in {path}")
    return comments, header, np.array(rows, dtype=float), lines


def _is_float(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def convert_csv(csv: _Path, path: _Path, robot: Robot, *, run: Optional[int] = None, start_time: int = 0, frame_prefix: str = "", compression: str = "zstd") -> str:
    """Converts a CSV log to MCAP (what ``bravo7 convert`` does) and says what was written. Reads
    the client's CSV (``ArmLog.to_csv``: ``t [s]``, ``q1 [rad]``.., ``qd1``.., ``current1 [A]``..,
    ``torque1 [N*m]``.., ``jaw [m]``: torque as ``effort``, currents on ``/joint_currents``, the jaws
    on ``/jaw_state``) or a scenario's (``bravo7 scenarios``: ``run``, ``t [s]``, ``q``.., ``qd``..,
    ``tau``..: one ``run``, chosen by number when the file holds more than one). ``robot`` gives the
    joint names and the frames (its dof must match the q columns). A row holding NaN is refused,
    naming its line."""
    source = _path(csv, "csv")
    if not isinstance(robot, Robot):
        raise InputTypeError(f"robot: expected a bravo7.Robot (the joint names and frames), got {type(robot).__name__}")
    comments, header, table, lines = _read_table(source)
    short = [h.split(" ")[0] for h in header]

    def columns(prefix: str) -> Optional[np.ndarray]:
        found = sorted((int(h[len(prefix) :]), c) for c, h in enumerate(short) if h.startswith(prefix) and h[len(prefix) :].isdigit())
        if not found:
            return None
        if [i for i, _ in found] != list(range(1, len(found) + 1)):
            raise ArgumentError(f"csv: expected columns {prefix}1..{prefix}{len(found)} in {source}, got {[short[c] for _, c in found]}")
        return table[:, [c for _, c in found]]

    if "t" not in short:
        raise ArgumentError(f"csv: expected a column 't [s]' in {source}, got the columns {header}")
    q = columns("q")
    if q is None:
        raise ArgumentError(f"csv: expected joint position columns q1 [rad], q2 [rad], .. in {source}, got the columns {header}")
    what = "the client's log"
    if "run" in short:
        labels = [c for c in comments if c.startswith("run ")]
        runs = sorted({int(r) for r in table[:, short.index("run")]})
        if run is None and len(runs) > 1:
            raise ArgumentError(f"run: expected one of the runs {runs} of {source} (it holds {len(runs)}: " + "; ".join(labels) + "), got none")
        chosen = runs[0] if run is None else run
        if chosen not in runs:
            raise ArgumentError(f"run: expected one of the runs {runs} of {source}, got {run!r}")
        keep = table[:, short.index("run")] == chosen
        table, lines = table[keep], [n for n, k in zip(lines, keep) if k]
        q = columns("q")
        label = next((c for c in labels if c.startswith(f"run {chosen}:")), f"run {chosen}")
        what = f"scenario {label}"
    elif run is not None:
        raise ArgumentError(f"run: expected none for {source}, which has no 'run' column (a client's log), got {run!r}")
    assert q is not None
    if q.shape[1] != robot.dof:
        raise ShapeError(f"robot: expected a robot of {q.shape[1]} joints, one per q column of {source}, got {robot.name!r} with {robot.dof}")
    qd, torque, tau, current = columns("qd"), columns("torque"), columns("tau"), columns("current")
    jaw = table[:, short.index("jaw")] if "jaw" in short else None
    used = [short.index("t")] + [c for c, h in enumerate(short) if h[:1] == "q" and h[1:].isdigit()]
    for prefix in ("qd", "torque", "tau", "current", "jaw"):
        used += [c for c, h in enumerate(short) if h == prefix or (h.startswith(prefix) and h[len(prefix) :].isdigit())]
    bad = ~np.isfinite(table[:, used])
    if bad.any():
        row, col = (int(x) for x in np.argwhere(bad)[0])
        raise NonFiniteError(f"csv: expected finite values, got {table[row, used[col]]} in column {header[used[col]]!r} on line {lines[row]} of {source}")
    write_joint_log(
        path,
        table[:, short.index("t")],
        q,
        qd,
        torque if torque is not None else tau,
        robot=robot,
        current=current,
        jaw=jaw,
        start_time=start_time,
        frame_prefix=frame_prefix,
        compression=compression,
    )
    topics = [JOINT_STATES, TF] + ([JOINT_CURRENTS] if current is not None else []) + ([JAW_STATE] if jaw is not None else [])
    return f"{what}: {table.shape[0]} samples, {robot.dof} joints of {robot.name} -> {', '.join(topics)}"


__all__ = [
    "CHUNK_SIZE",
    "COMPRESSIONS",
    "JAWS",
    "JAW_STATE",
    "JOINT_CURRENTS",
    "JOINT_STATE",
    "JOINT_STATES",
    "JOINT_STATE_DEFINITION",
    "METADATA",
    "TF",
    "TF_MESSAGE",
    "TF_MESSAGE_DEFINITION",
    "WORLD",
    "JointLog",
    "convert_csv",
    "frame_names",
    "read_joint_log",
    "read_joint_states",
    "write_joint_log",
    "write_simulation",
]
