"""The arm's clearance against Pinocchio + coal in one run, on the same shapes and states.

    python bench/clearance_benchmark.py [--states 2000] [--rounds 7] [--model bravo7]

The Bravo 7 with its manufacturer-URDF collision objects, four box and four cylinder obstacles (the
firmware's slots) and a vehicle box under the base, all checked against the arm's links: bravo7's
`collision_distances(q)` (every checked pair, one call per state) against Pinocchio's
`updateGeometryPlacements` + `computeDistances` on a `GeometryModel` built here from the same
objects (each on the Pinocchio frame of bravo7's frame, read from bravo7's own `to_urdf()`), with
exactly bravo7's checked pairs, coal's default request (bravo7's tolerances are its own, tighter).
Also `collision_distance_jacobians(q)` (every pair's distance Jacobian) and, for scale, `fk` +
`jacobian`. Each figure is the best over `--rounds` alternating rounds of one loop over the states, in
µs per state; single thread, pinned to CPU 1 (`taskset`, when available). The two agree on the
distances before anything is timed.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

import bravo7
from bravo7 import Shape


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def translation(x, y, z):
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def arm_with_obstacles(name: str) -> bravo7.Robot:
    """The firmware's eight obstacle slots filled, and a vehicle box under the base."""
    robot = bravo7.Robot.preset(name)
    for k, (x, y) in enumerate([(0.6, 0.3), (0.6, -0.3), (-0.5, 0.4), (-0.5, -0.4)]):
        robot.add_obstacle(f"box{k + 1}", Shape.box([0.2, 0.2, 0.3]), translation(x, y, -0.1))
    for k, (x, y) in enumerate([(0.0, 0.7), (0.0, -0.7), (0.75, 0.0), (-0.7, 0.0)]):
        robot.add_obstacle(f"cylinder{k + 1}", Shape.cylinder(0.05, 0.6), translation(x, y, 0.0))
    robot.add_obstacle("vehicle", Shape.box([0.6, 0.6, 0.3]), translation(0.0, 0.0, -0.3))
    return robot


def pinocchio_geometry(robot, pin, coal):
    """Pinocchio's model and data, and a GeometryModel of bravo7's objects with its checked pairs."""
    model = pin.buildModelFromXML(robot.to_urdf())
    geom = pin.GeometryModel()
    for o in robot.collision_objects:
        kind = o["shape"]
        shape = {
            "sphere": lambda: coal.Sphere(o["radius"]),
            "capsule": lambda: coal.Capsule(o["radius"], o["length"]),
            "cylinder": lambda: coal.Cylinder(o["radius"], o["length"]),
            "box": lambda: coal.Box(*o["size"]),
        }[kind]()
        if o["frame"] == "world":
            joint, placement = 0, pin.SE3(o["placement"])
        else:
            link = "frame0" if o["frame"] == 0 else ("tool" if o["frame"] == robot.dof + 1 else f"frame{o['frame']}")
            frame = model.frames[model.getFrameId(link)]
            joint, placement = frame.parentJoint, frame.placement * pin.SE3(o["placement"])
        geom.addGeometryObject(pin.GeometryObject(o["name"], joint, placement, shape))
    for i, j in robot.checked_collision_pairs:
        geom.addCollisionPair(pin.CollisionPair(i, j))
    return model, model.createData(), geom, pin.GeometryData(geom)


def pinocchio_q(model, q):
    out = np.zeros(model.nq)
    for j, joint in enumerate(model.joints[1:]):
        if joint.nq == 1:
            out[joint.idx_q] = q[j]
        else:
            out[joint.idx_q : joint.idx_q + 2] = np.cos(q[j]), np.sin(q[j])
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--states", type=int, default=2000)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--model", default="bravo7")
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity") and os.cpu_count() and os.cpu_count() > 1:
        os.sched_setaffinity(0, {1})
    import coal
    import pinocchio as pin

    robot = arm_with_obstacles(args.model)
    rng = np.random.default_rng(2026)
    qs = rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi), (args.states, robot.dof))
    model, data, geom, gdata = pinocchio_geometry(robot, pin, coal)
    pqs = [pinocchio_q(model, q) for q in qs]
    pairs = len(robot.checked_collision_pairs)
    # The same numbers first: separated pairs within 1e-6 m (coal's default GJK tolerance).
    worst = 0.0
    for q, pq in zip(qs[:200], pqs[:200]):
        pin.computeDistances(model, data, geom, gdata, pq)
        theirs = np.array([r.min_distance for r in gdata.distanceResults])
        ours = robot.collision_distances(q)
        apart = (ours > 1e-4) & (theirs > 1e-4)
        worst = max(worst, float(np.abs(ours - theirs)[apart].max()))
    assert worst < 1e-5, f"bravo7 and Pinocchio + coal disagree by {worst} m"

    def bravo7_distances():
        for q in qs:
            robot.collision_distances(q)

    def bravo7_jacobians():
        for q in qs:
            robot.collision_distance_jacobians(q)

    def bravo7_fk_jacobian():
        for q in qs:
            robot.fk(q)
            robot.jacobian(q)

    def pinocchio_distances():
        for pq in pqs:
            pin.updateGeometryPlacements(model, data, geom, gdata, pq)
            pin.computeDistances(geom, gdata)

    # The same with coal's tolerances at bravo7's (GJK's bound gap 1e-12 m absolute, EPA 1e-12): the
    # two at one accuracy.
    tight_data, tight_gdata = model.createData(), pin.GeometryData(geom)
    for req in tight_gdata.distanceRequests:
        req.gjk_tolerance = 1e-12
        req.epa_tolerance = 1e-12
        req.gjk_convergence_criterion = coal.GJKConvergenceCriterion.DualityGap
        req.gjk_convergence_criterion_type = coal.GJKConvergenceCriterionType.Absolute
        req.gjk_max_iterations = 1000
        req.epa_max_iterations = 1000

    def pinocchio_tight():
        for pq in pqs:
            pin.updateGeometryPlacements(model, tight_data, geom, tight_gdata, pq)
            pin.computeDistances(geom, tight_gdata)

    def bravo7_batch():
        robot.collision_distances(qs, threads=1)

    cases = [
        ("Pinocchio + coal: updateGeometryPlacements + computeDistances", pinocchio_distances),
        ("Pinocchio + coal, coal's tolerances at bravo7's (1e-12 m, absolute duality gap)", pinocchio_tight),
        ("bravo7 collision_distances(q), one call per state", bravo7_distances),
        ("bravo7 collision_distances(qs), one batch, 1 thread", bravo7_batch),
        ("bravo7 collision_distance_jacobians(q)", bravo7_jacobians),
        ("bravo7 fk(q) + jacobian(q)", bravo7_fk_jacobian),
    ]
    best = {name: float("inf") for name, _ in cases}
    for _ in range(args.rounds):
        for name, f in cases:
            t0 = time.perf_counter()
            f()
            best[name] = min(best[name], (time.perf_counter() - t0) / args.states * 1e6)
    pin_time = best[cases[0][0]]
    print(f"{cpu_name()}; {args.model} with {len(robot.collision_objects)} objects, {pairs} checked pairs; "
          f"{args.states} states, best of {args.rounds} alternating rounds; agreement on separated pairs {worst:.1e} m")
    print("| call | µs per state | / Pinocchio + coal |")
    print("|---|---|---|")
    for name, _ in cases:
        print(f"| {name} | {best[name]:.1f} | {best[name] / pin_time:.2f} |")


if __name__ == "__main__":
    main()
