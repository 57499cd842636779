"""Simulation speed from Python: bravo7's loop in Rust (built-in controller), the same loop driving a
Python callable controller, and what a Pinocchio user writes — an RK4 loop in Python on ``pin.aba``
with the same PD + gravity law — on the same model (``bravo7`` through its URDF export), in one run.
Prints microseconds per 1 ms control period, real-time factors and ratios.

    taskset -c 1 python bench/sim_benchmark.py [SECONDS=2]      (needs: pip install pin)
"""

from __future__ import annotations

import sys
import time

import numpy as np

import bravo7

SECONDS = float(sys.argv[1]) if len(sys.argv) > 1 else 2.0
DT = 1e-3
KP = np.array([200.0, 200.0, 100.0, 20.0, 20.0, 2.0])
KD = np.array([30.0, 30.0, 15.0, 2.0, 2.0, 0.1])


def best_of(f, repeats=3):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = f()
        times.append(time.perf_counter() - start)
    return min(times), result


def main():
    robot = bravo7.Robot.bravo7()
    q_goal = np.array([0, np.pi / 2, 0, 0, np.pi / 2, 0]) - robot.dh_table["theta"][:6]
    q0 = q_goal + np.array([0.2, -0.3, 0.2, 0.4, -0.3, 0.5])
    steps = int(round(SECONDS / DT))
    print(f"bravo7 model, PD + gravity, RK4 at 1 kHz, {SECONDS:g} s simulated; µs per control period (best of 3)")
    rows = {}
    for medium in ("air", "fresh_water"):
        robot.set_medium(medium)
        controller = bravo7.PDGravity(KP, KD, q_goal)
        t, res = best_of(lambda: robot.simulate(q0, np.zeros(6), SECONDS, controller=controller, saturate=False))
        rows[f"bravo7 built-in controller, {medium}"] = t
        t, res_c = best_of(lambda: robot.simulate(q0, np.zeros(6), SECONDS, saturate=False,
                                                  controller=lambda t, q, v: robot.gravity_torque(q) + KP * (q_goal - q) - KD * v))
        rows[f"bravo7 Python callable, {medium}"] = t
        assert np.abs(res.q - res_c.q).max() < 1e-12
    robot.set_medium("air")
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
        print("  (pin not installed: skipping the Pinocchio loop)")
    if pin is not None:
        model = pin.buildModelFromXML(robot.to_urdf())
        data = model.createData()

        continuous = [j.nq == 2 for j in model.joints[1:]]

        def cfg(q):
            """Pinocchio's configuration: continuous joints as (cos q, sin q)."""
            out = []
            for c, x in zip(continuous, q):
                out.extend((np.cos(x), np.sin(x)) if c else (x,))
            return np.array(out)

        def pin_loop():
            q, v = q0.copy(), np.zeros(6)
            for _ in range(steps):
                tau = pin.computeGeneralizedGravity(model, data, cfg(q)) + KP * (q_goal - q) - KD * v
                k1q, k1v = v, pin.aba(model, data, cfg(q), v, tau)
                k2q, k2v = v + 0.5 * DT * k1v, pin.aba(model, data, cfg(q + 0.5 * DT * k1q), v + 0.5 * DT * k1v, tau)
                k3q, k3v = v + 0.5 * DT * k2v, pin.aba(model, data, cfg(q + 0.5 * DT * k2q), v + 0.5 * DT * k2v, tau)
                k4q, k4v = v + DT * k3v, pin.aba(model, data, cfg(q + DT * k3q), v + DT * k3v, tau)
                q = q + DT / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
                v = v + DT / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            return q

        t, q_end = best_of(pin_loop)
        rows["Pinocchio aba in a Python RK4 loop, air"] = t
        robot_air = robot.simulate(q0, np.zeros(6), SECONDS, controller=bravo7.PDGravity(KP, KD, q_goal), saturate=False)
        assert np.abs(robot_air.q[-1] - q_end).max() < 1e-9, "the two loops disagree"
    reference = rows["bravo7 built-in controller, air"]
    for name, t in rows.items():
        per = 1e6 * t / steps
        print(f"  {name:<44} {per:8.2f} µs  real time x{SECONDS / t:8.0f}  ({t / reference:5.1f}x the built-in in air)")


if __name__ == "__main__":
    main()
