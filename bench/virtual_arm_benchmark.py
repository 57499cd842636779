"""Request → reply latency of the virtual Bravo 7 from Python, and its real-time margin while it
serves 4 clients streaming a 100 Hz heartbeat each. Loopback UDP only.

    python bench/virtual_arm_benchmark.py [requests]

Prints p50/p99/max of one REQUEST (one packet) and of a full ``Arm.read()`` (position, velocity
and current of all seven axes: 7 requests, 21 replies), then the arm's status after 10 s with 4
heartbeat clients (real-time factor, late periods, margin = period / mean busy time per period).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import bravo7
from bravo7.reach import Arm, PacketId, VirtualArm


def percentiles(seconds: list[float]) -> str:
    us = np.array(seconds) * 1e6
    return f"p50 {np.percentile(us, 50):7.0f} µs   p99 {np.percentile(us, 99):7.0f} µs   max {us.max():7.0f} µs"


def main() -> None:
    count = int(sys.argv[1]) if len(sys.argv) > 1 else 5000
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    with VirtualArm(robot) as sim, Arm(sim.url, robot) as arm:
        time.sleep(0.5)
        one, full = [], []
        for _ in range(count):
            t0 = time.perf_counter()
            arm.request([PacketId.POSITION], devices=[0x05])
            one.append(time.perf_counter() - t0)
        for _ in range(count // 5):
            t0 = time.perf_counter()
            arm.read()
            full.append(time.perf_counter() - t0)
        print(f"one request → one reply ({count}):     {percentiles(one)}")
        print(f"Arm.read(), 7 requests → 21 replies ({count // 5}): {percentiles(full)}")
    with VirtualArm(robot) as sim:
        clients = [Arm(sim.url, robot) for _ in range(4)]
        for c in clients:
            c.heartbeat([PacketId.POSITION, PacketId.VELOCITY, PacketId.CURRENT], 100)
        time.sleep(10.0)
        status = sim.status()
        for c in clients:
            c.close()
    print(
        f"4 clients × 100 Hz heartbeat (7 devices × 3 packets to each): {status['periods']} periods, real-time factor "
        f"{status['real_time_factor']:.4f}, late periods {status['late_periods']}, busy {1e6 * status['busy_per_period']:.1f} µs "
        f"per 1 ms period → margin {status['margin']:.0f}×, {status['counters']['sent']} packets sent"
    )


if __name__ == "__main__":
    main()
