"""A log of the arm — time, joint positions, joint torques — checked, and the states the regressor
needs estimated from it (zero-phase filtered positions, their first and second derivatives)."""

from __future__ import annotations

import dataclasses
import pathlib
from typing import Any, Optional, Union

import numpy as np

from .. import ArgumentError, NonFiniteError, ShapeError

MIN_SAMPLES = 200
"""Fewer samples than this is not a log to identify from (the filter alone needs ~30)."""
MAX_GAP = 5.0
"""A gap between samples longer than this many median steps splits the log: the states across it
cannot be estimated, so each side is filtered on its own."""
JITTER = 0.01
"""Time steps that vary by more than this fraction of the median step are resampled (linearly) onto
a uniform grid at the median step before filtering (a host's clock, as the client records it)."""


@dataclasses.dataclass(frozen=True)
class Log:
    """What identification reads: ``t`` (N,) s, strictly increasing; ``q`` (N, dof) rad (the
    model's variables); ``tau`` (N, dof) N·m, joint-side torques (for an arm that reports
    currents: ``tau = K_t · G_r · i``, see :meth:`from_arrays`); ``source`` says where it came from."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    source: str = "arrays"

    @staticmethod
    def from_arrays(
        t: Any,
        q: Any,
        tau: Any = None,
        *,
        current: Any = None,
        torque_per_amp: Any = None,
        robot: Any = None,
        source: str = "arrays",
        drop_nonfinite: bool = False,
    ) -> "Log":
        """A checked log from arrays: ``t`` (N,), ``q`` (N, dof) and either ``tau`` (N, dof) N·m or
        ``current`` (N, dof) A with ``torque_per_amp`` (dof,) N·m/A (default: the actuator table of
        ``robot``, a ``Robot`` or preset name, ``bravo7.reach.torque_per_amp(robot)``; without a
        robot the Bravo 7's, V2.0 Table 6's ``K_t × 120``, ``bravo7.reach.TORQUE_PER_AMP``). Rows with NaN or inf are an error
        naming the first one, unless ``drop_nonfinite`` (then they are left out and counted in
        ``Log.source``). Time must increase strictly."""
        t = np.asarray(t, dtype=float)
        q = np.asarray(q, dtype=float)
        if (tau is None) == (current is None):
            raise ArgumentError("log: give exactly one of tau (N·m) and current (A)")
        if tau is None:
            current = np.asarray(current, dtype=float)
            whose = "given"
            if torque_per_amp is None:
                from .._client import TORQUE_PER_AMP
                from .._client import torque_per_amp as table_of

                torque_per_amp = TORQUE_PER_AMP if robot is None else table_of(robot)
                whose = "the Bravo 7's (pass robot= or torque_per_amp=)" if robot is None else f"{robot if isinstance(robot, str) else robot.name}'s"
            k = np.asarray(torque_per_amp, dtype=float)
            if current.ndim != 2 or k.shape != (current.shape[1],):
                raise ShapeError(f"torque_per_amp ({whose}): expected shape ({current.shape[-1]},), one per current column, got {k.shape}")
            tau = current * k
        tau = np.asarray(tau, dtype=float)
        if t.ndim != 1:
            raise ShapeError(f"log t: expected shape (N,), got {t.shape}")
        for name, x in (("q", q), ("tau", tau)):
            if x.ndim != 2 or x.shape[0] != t.shape[0]:
                raise ShapeError(f"log {name}: expected shape ({t.shape[0]}, dof), got {x.shape}")
        if q.shape != tau.shape:
            raise ShapeError(f"log tau: expected the shape of q {q.shape}, got {tau.shape}")
        bad = ~(np.isfinite(t) & np.isfinite(q).all(axis=1) & np.isfinite(tau).all(axis=1))
        if bad.any():
            if not drop_nonfinite:
                row = int(np.argmax(bad))
                raise NonFiniteError(
                    f"log: row {row} (and {int(bad.sum()) - 1} more) holds NaN or inf (t = {t[row]}, q = {q[row].tolist()}, "
                    f"tau = {tau[row].tolist()}); repair the log or pass drop_nonfinite=True"
                )
            t, q, tau = t[~bad], q[~bad], tau[~bad]
            source = f"{source} ({int(bad.sum())} non-finite rows dropped)"
        if t.shape[0] < MIN_SAMPLES:
            raise ArgumentError(f"log: expected at least {MIN_SAMPLES} samples, got {t.shape[0]}")
        steps = np.diff(t)
        if not (steps > 0).all():
            row = int(np.argmax(~(steps > 0))) + 1
            raise ArgumentError(f"log t: must increase strictly, but t[{row}] = {t[row]} s follows t[{row - 1}] = {t[row - 1]} s")
        return Log(t=t, q=q, tau=tau, source=source)

    @staticmethod
    def from_csv(path: Union[str, pathlib.Path], *, torque_per_amp: Any = None, robot: Any = None, drop_nonfinite: bool = False) -> "Log":
        """Reads the client's CSV (``ArmLog.to_csv``: columns ``t [s]``, ``q1 [rad]``..,
        ``torque1 [N*m]``.. or ``current1 [A]``..). The torque columns are used when present, else
        the currents times ``torque_per_amp`` (default ``robot``'s table, see :meth:`from_arrays`)."""
        path = pathlib.Path(path)
        names, table, lines = _read_csv(path)
        header = [h.split(" ")[0] for h in names]

        def columns(prefix: str) -> Optional[np.ndarray]:
            names = [h for h in header if h.startswith(prefix) and h[len(prefix) :].isdigit()]
            if not names:
                return None
            names.sort(key=lambda h: int(h[len(prefix) :]))
            return table[:, [header.index(h) for h in names]]

        if "t" not in header:
            raise ArgumentError(f"log {path}: no column 't [s]' (columns: {header})")
        q = columns("q")
        if q is None:
            raise ArgumentError(f"log {path}: no joint position columns q1, q2, ... (columns: {header})")
        tau, current = columns("torque"), columns("current")
        if tau is None and current is None:
            raise ArgumentError(f"log {path}: neither torque1.. nor current1.. columns (columns: {header})")
        # The columns read, for the file line and column name of a NaN or inf among them.
        prefix = "torque" if tau is not None else "current"
        used = [header.index("t")] + [c for c, h in enumerate(header) if (h[:1] == "q" and h[1:].isdigit()) or (h.startswith(prefix) and h[len(prefix) :].isdigit())]
        bad = ~np.isfinite(table[:, used])
        if bad.any() and not drop_nonfinite:
            row, col = (int(x) for x in np.argwhere(bad)[0])
            raise NonFiniteError(
                f"log {path}: line {lines[row]}, column {_cell_name(names, used[col])} holds {table[row, used[col]]} "
                f"(and {int(bad.any(axis=1).sum()) - 1} more rows hold NaN or inf); repair the log or pass drop_nonfinite=True"
            )
        return Log.from_arrays(
            table[:, header.index("t")],
            q,
            tau,
            current=None if tau is not None else current,
            torque_per_amp=torque_per_amp,
            robot=robot,
            source=str(path),
            drop_nonfinite=drop_nonfinite,
        )

    @staticmethod
    def from_mcap(
        path: Union[str, pathlib.Path],
        *,
        robot: Any = None,
        topic: str = "/joint_states",
        torque_per_amp: Any = None,
        drop_nonfinite: bool = False,
    ) -> "Log":
        """Reads an MCAP file's ``sensor_msgs/msg/JointState`` messages on ``topic``
        (``bravo7.mcap.read_joint_log``: ``ArmLog.to_mcap``'s, ``Simulation.to_mcap``'s, or any
        ROS 2 recording's): ``t`` s since the file's epoch, ``q`` = ``position`` rad, ``tau`` =
        ``effort`` N·m. Without efforts, the motor currents on ``/joint_currents`` (``effort`` in
        A, stamped as the joint states) times ``torque_per_amp`` (default ``robot``'s table, see
        :meth:`from_arrays`). With ``robot`` (a ``Robot`` or a preset name), the columns are put in the order of
        ``robot.joint_names``, and a file naming other joints is an ``ArgumentError``. Needs
        ``pip install bravo7[mcap]``."""
        from ..mcap import JOINT_CURRENTS, read_joint_log

        log = read_joint_log(path, topic)
        q, tau = log.q, log.effort
        if q is None:
            raise ArgumentError(f"log {path}: expected joint positions on {topic!r}, got messages without (names {log.joint_names})")
        current = None
        if tau is None:
            try:
                currents = read_joint_log(path, JOINT_CURRENTS, start_time=log.start_time)
            except ArgumentError as e:
                raise ArgumentError(f"log {path}: expected joint torques (effort on {topic!r}) or motor currents on {JOINT_CURRENTS!r}, got neither ({e})") from None
            if currents.effort is None or currents.joint_names != log.joint_names or currents.t.shape != log.t.shape or not np.array_equal(currents.t, log.t):
                raise ArgumentError(
                    f"log {path}: expected the currents on {JOINT_CURRENTS!r} to name {log.joint_names} at the stamps of {topic!r} and carry effort (A), "
                    f"got {currents.joint_names} at {currents.t.size} stamps"
                )
            current = currents.effort
        if robot is not None:
            from .. import PRESETS, Robot

            if isinstance(robot, str) and robot in PRESETS:
                robot = Robot.preset(robot)
            if not isinstance(robot, Robot):
                raise ArgumentError(f"robot: expected a bravo7.Robot or a preset name ({', '.join(PRESETS)}), for the order of the joints, got {robot!r}")
            wanted = list(robot.joint_names)
            if sorted(wanted) != sorted(log.joint_names):
                raise ArgumentError(f"log {path}: expected the joints of {robot.name!r} {wanted}, got {log.joint_names}")
            order = [log.joint_names.index(n) for n in wanted]
            q = q[:, order]
            tau = None if tau is None else tau[:, order]
            current = None if current is None else current[:, order]
        return Log.from_arrays(
            log.t, q, tau, current=current, torque_per_amp=torque_per_amp, robot=robot, source=f"{path} ({topic})", drop_nonfinite=drop_nonfinite
        )


def _column_letter(index: int) -> str:
    """A spreadsheet's name of 0-based column ``index``: A, B, .., Z, AA, .."""
    letters = ""
    index += 1
    while index:
        index, rest = divmod(index - 1, 26)
        letters = chr(ord("A") + rest) + letters
    return letters


def _cell_name(names: list, index: int) -> str:
    """Column ``index`` as a spreadsheet shows it: its header name and its letter."""
    return f"{names[index]!r} ({_column_letter(index)})"


def _read_csv(path: pathlib.Path) -> tuple:
    """The header names, the table (rows, columns) of floats and each row's line in the file
    (1-based, the header is line 1: the numbers a spreadsheet or an editor shows), or an
    ``ArgumentError`` that says what is wrong where."""
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise ArgumentError(f"log {path}: cannot be read as the client's CSV: {e}") from e
    all_lines = text.splitlines()
    if not all_lines or not all_lines[0].strip():
        raise ArgumentError(f"log {path}: the log has no data rows: the file is empty (expected a header line 't [s],q1 [rad],..' and one row per sample)")
    names = [h.strip() for h in all_lines[0].split(",")]
    rows = [(number, line) for number, line in enumerate(all_lines[1:], start=2) if line.strip()]
    if not rows:
        raise ArgumentError(f"log {path}: the log has no data rows: only a header line of {len(names)} columns ({', '.join(names[:3])}, ..)")
    cells = [line.split(",") for _, line in rows]
    for (number, _), row in zip(rows, cells):
        if len(row) != len(names):
            raise ArgumentError(f"log {path}: cannot be read as the client's CSV: line {number} has {len(row)} values, expected {len(names)} (one per header column)")
    try:
        table = np.array(cells, dtype=float)
    except ValueError:
        for (number, _), row in zip(rows, cells):
            for c, cell in enumerate(row):
                try:
                    float(cell)
                except ValueError:
                    raise ArgumentError(
                        f"log {path}: cannot be read as the client's CSV: line {number}, column {_cell_name(names, c)} holds {cell.strip()!r}, not a number"
                    ) from None
        raise
    return names, table, [number for number, _ in rows]


@dataclasses.dataclass(frozen=True)
class States:
    """The states estimated from a log, on a uniform grid: ``t`` (M,), ``q``, ``qd``, ``qdd``,
    ``tau`` (M, dof); ``notes`` says what was done (resampling, trimming)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    notes: list[str]


def estimate_states(log: Log, cutoff: float = 2.0, order: int = 4) -> States:
    """Joint velocities and accelerations from positions: a Butterworth low-pass of ``order`` at
    ``cutoff`` Hz run forward and backward (zero phase, ``scipy.signal.sosfiltfilt``) on ``q``, then
    central differences (``numpy.gradient``, second order). The default 2 Hz is 4× the highest
    harmonic of the default excitation (0.5 Hz, attenuated by 2e-5 there): at 5 Hz the quantisation
    of a 14-bit encoder, differentiated twice, biased the fit by up to 3 standard deviations on the
    synthetic test arm; at 2 Hz the largest deviation among 86 base parameters is ~2σ, what noise
    alone gives. Torques are not filtered (their noise stays white, so the fit's standard deviations
    stay honest).

    A log is split at every gap longer than ``MAX_GAP`` median steps (a host that paused); each
    segment whose steps jitter by more than ``JITTER`` is resampled (linearly) onto a uniform grid at
    the median step; each is filtered on its own and loses ``3 / cutoff`` s at both ends, where the
    filter starts up (a segment shorter than that is dropped, and the notes say so)."""
    from scipy import signal

    if not (np.isfinite(cutoff) and cutoff > 0):
        raise ArgumentError(f"cutoff: expected a positive frequency in Hz, got {cutoff}")
    steps = np.diff(log.t)
    dt = float(np.median(steps))
    rate = 1.0 / dt
    if not cutoff < 0.5 * rate:
        raise ArgumentError(f"cutoff: expected below the Nyquist frequency {0.5 * rate:.4g} Hz of the log, got {cutoff} Hz")
    sos = signal.butter(order, cutoff, fs=rate, output="sos")
    trim = int(np.ceil(3.0 / cutoff * rate))
    cuts = np.flatnonzero(steps > MAX_GAP * dt) + 1
    notes = []
    if cuts.size:
        notes.append(f"{cuts.size} gaps longer than {MAX_GAP:g} median steps (the longest {steps.max():.3g} s): the log is split there")
    parts = []
    dropped = 0
    resampled = 0
    for first, last in zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [log.t.size]])):
        t, q, tau = log.t[first:last], log.q[first:last], log.tau[first:last]
        if t.size < 2 * trim + 2:
            dropped += t.size
            continue
        local = np.diff(t)
        if np.abs(local - dt).max() > JITTER * dt:
            grid = t[0] + dt * np.arange(int(np.floor((t[-1] - t[0]) / dt)) + 1)
            q = np.column_stack([np.interp(grid, t, q[:, j]) for j in range(q.shape[1])])
            tau = np.column_stack([np.interp(grid, t, tau[:, j]) for j in range(tau.shape[1])])
            t = grid
            resampled += 1
        q_f = signal.sosfiltfilt(sos, q, axis=0)
        qd = np.gradient(q_f, dt, axis=0)
        qdd = np.gradient(qd, dt, axis=0)
        keep = slice(trim, t.size - trim)
        parts.append((t[keep], q_f[keep], qd[keep], qdd[keep], tau[keep]))
    if resampled:
        notes.append(f"{resampled} segment(s) with time steps jittering by more than {JITTER:.0%} of the median {dt * 1e3:.3g} ms resampled onto a uniform grid")
    if dropped:
        notes.append(f"{dropped} samples in segments shorter than the filter's start-up left out")
    kept = sum(p[0].size for p in parts)
    if kept < MIN_SAMPLES:
        raise ArgumentError(
            f"log: {log.t.size} samples leave {kept}, fewer than {MIN_SAMPLES}, once {3.0 / cutoff:.3g} s of filter start-up is trimmed "
            "at the ends of every segment between gaps"
        )
    notes.append(f"positions low-passed at {cutoff:g} Hz (order-{order} Butterworth, zero phase); {trim} samples trimmed at the ends of every segment")
    t, q, qd, qdd, tau = (np.concatenate([p[k] for p in parts]) for k in range(5))
    return States(t=t, q=q, qd=qd, qdd=qdd, tau=tau, notes=notes)
