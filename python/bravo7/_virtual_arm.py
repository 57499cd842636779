"""``bravo7.reach.VirtualArm``: a virtual Reach arm (Bravo 7, Bravo 5, Alpha 5) in this process (its
loop runs on a Rust thread)."""

from __future__ import annotations

import os
from typing import Any, Optional, Union

import numpy as np

from bravo7._bravo7 import ArgumentError, Robot, _VirtualArm

#: The jaws' stroke, m: the MK1 and MK2 URDFs' push-rod ranges.
JAW_STROKE_MK1 = 0.035
JAW_STROKE_MK2 = 0.010
#: The presets with MK2 jaws (the 10 mm stroke by default).
_MK2_JAWS = ("bravo7_mk2", "bravo7_mk2_ft", "bravo5_mk2")
#: A well-conditioned posture of the ``bravo7`` model (arm forward, elbow bent), model ``q``, rad.
READY_BRAVO7 = (-3.1, 1.6, 1.6, 0.0, 1.6, 0.0)


class VirtualArm:
    """A virtual Reach arm: ``robot``'s dynamics behind the Reach protocol, at 1 kHz on the wall
    clock. ``robot`` (default ``Robot.bravo7()``) is any model of 1 to 6 joints with an encoder map:
    the Bravo 7 presets, ``bravo5_mk2``, ``alpha5``; its ``dof`` joints are devices
    ``joint_devices(dof)`` (0x07..0x02 on a Bravo 7, 0x05..0x02 on a Bravo 5 or an Alpha 5), the jaws
    0x01; any other device id is counted as an unknown device.

    ``udp``: ``"host:port"`` to listen on (default a free port on 127.0.0.1; None for none);
    ``serial``: a device path, ``"pty"`` (a new pseudo-terminal, see ``serial_path``) or None.
    ``noise``: noise and quantisation on readings (seeded by ``seed``). ``start``: the posture it
    boots in, model ``q`` (dof,), rad (default ``READY_BRAVO7`` for ``bravo7``, else each joint 0.1 rad
    inside its limits). ``integrator``: None (the model's, ``robot.default_integrator``: implicit
    Euler when the model has joint friction, whose stiffness RK4 cannot take at 1 kHz), ``"rk4"``
    or ``"implicit_euler"``. ``trace``: periods to record
    for ``trace()``. ``jaw_stroke``: the jaws' opening range, m (default 10 mm for the MK2 presets
    ``bravo7_mk2``, ``bravo7_mk2_ft``, ``bravo5_mk2``, 35 mm otherwise: the MK2 and MK1 URDFs; no
    document gives the Alpha's jaws, which get the default). ``torque_per_amp``: (dof,) N·m/A
    (default the model's actuators, ``robot.torque_per_amp``; required for a model without them).
    ``state``: a file that keeps the arm's workspace restrictions (its box and cylinder
    obstacles) across a restart, as the real arm's flash does: loaded at start (none if it does
    not exist yet), rewritten atomically whenever an obstacle is set; a malformed file is an
    ``ArgumentError`` naming it (docs/virtual-arm.md gives the format). The obstacles are enforced:
    in position, velocity and the kinematic modes the arm stops 5 mm from them and from itself and
    flags COLLISION FLAG (``Arm.collision()``). Use as a context manager,
    or call ``stop()``.

    >>> import bravo7
    >>> from bravo7.reach import VirtualArm, Arm
    >>> with VirtualArm(bravo7.Robot.bravo7(), noise=False) as sim, Arm(sim.url) as arm:
    ...     state = arm.read()
    >>> bool(abs(state.q[1] - 1.6) < 1e-3)
    True
    """

    def __init__(
        self,
        robot: Optional[Robot] = None,
        *,
        udp: Optional[str] = "127.0.0.1:0",
        serial: Optional[str] = None,
        baud: int = 115200,
        noise: bool = True,
        seed: int = 0,
        start: Any = None,
        integrator: Optional[str] = None,
        trace: int = 0,
        jaw_stroke: Optional[float] = None,
        torque_per_amp: Any = None,
        state: Union[str, "os.PathLike[str]", None] = None,
    ) -> None:
        if state is not None and not isinstance(state, (str, os.PathLike)):
            raise ArgumentError(f"state: expected a file path (str or os.PathLike) or None, got {type(state).__name__}")
        self.robot = robot if robot is not None else Robot.bravo7()
        if start is None and self.robot.name == "bravo7":
            start = np.array(READY_BRAVO7)
        if jaw_stroke is None:
            jaw_stroke = JAW_STROKE_MK2 if self.robot.name in _MK2_JAWS else JAW_STROKE_MK1
        self._arm = _VirtualArm(
            self.robot, udp=udp, serial=serial, baud=baud, noise=noise, seed=seed, integrator=integrator, start=start, trace=trace, jaw_stroke=jaw_stroke,
            torque_per_amp=torque_per_amp, state=None if state is None else os.fspath(state),
        )

    @property
    def dof(self) -> int:
        """Joints of the arm: its devices are 0x01 (the jaws) to ``dof + 1`` (the base)."""
        return int(self.robot.dof)

    @property
    def udp_address(self) -> Optional[tuple[str, int]]:
        """``(host, port)`` of the UDP socket, or None."""
        return self._arm.udp_address

    @property
    def serial_path(self) -> Optional[str]:
        """The serial device a client opens (the pseudo-terminal's name with ``serial="pty"``)."""
        return self._arm.serial_path

    @property
    def url(self) -> str:
        """What ``bravo7.reach.Arm`` connects to: ``udp://host:port`` (else ``serial://path``)."""
        if self.udp_address is not None:
            host, port = self.udp_address
            return f"udp://{host}:{port}"
        return f"serial://{self.serial_path}"

    @property
    def running(self) -> bool:
        """True while the loop runs."""
        return bool(self._arm.running)

    def status(self) -> dict[str, Any]:
        """Timekeeping (``time``, ``periods``, ``late_periods``, ``max_lateness`` s,
        ``real_time_factor``, ``busy_per_period`` s, ``margin`` = period / busy time) and traffic
        (``counters``: packets, sent, commands and every kind of drop)."""
        return dict(self._arm.status())

    def trace(self) -> dict[str, np.ndarray]:
        """The recorded periods: ``t`` (N,), ``q``, ``qd``, ``tau`` (N, dof) in the model's ``q``, ``jaw`` (N,) m."""
        return dict(self._arm.trace())

    def stop(self) -> Optional[dict[str, Any]]:
        """Stops the loop (idempotent); returns the final status."""
        return self._arm.stop()

    def __enter__(self) -> "VirtualArm":
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
