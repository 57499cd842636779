"""Batch calls on one thread and on every core, same inputs, one run; prints the speed-ups.

    python bench/threads_benchmark.py [N] [--repeats 7]

N (default 100,000) seeded random states of the `bravo7` model in fresh water; each call timed as the
best of `repeats` rounds (other jobs on the machine only ever add time), one thread and all cores
alternating round by round so that a slow spell of the machine hits both. Each call is timed twice:
returning a new array, and writing into a given one (`out=`, so that the page faults of a fresh
result are not in the figure). Results are checked equal bit for bit before timing. Not pinned: the
point is to use every core. `cargo run --release --example batch_threads` is the same in Rust alone.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import bravo7


def best_alternating(fs, repeats):
    """The best time of each of `fs`, called in turn `repeats` times."""
    best = [float("inf")] * len(fs)
    for _ in range(repeats):
        for i, f in enumerate(fs):
            t0 = time.perf_counter()
            f()
            best[i] = min(best[i], time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("n", nargs="?", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    rng = np.random.default_rng(5)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    q = rng.uniform(lo, hi, (args.n, robot.dof))
    v, a = rng.uniform(-1, 1, (2, args.n, robot.dof))
    calls = {
        "fk": lambda t, **o: robot.fk(q, threads=t, **o),
        "jacobian": lambda t, **o: robot.jacobian(q, threads=t, **o),
        "rnea": lambda t, **o: robot.rnea(q, v, a, threads=t, **o),
        "aba": lambda t, **o: robot.aba(q, v, a, threads=t, **o),
        "mass_matrix (CRBA)": lambda t, **o: robot.mass_matrix(q, threads=t, **o),
    }
    cores = os.cpu_count()
    print(f"bravo7 {bravo7.__version__}, N = {args.n}, fresh water, {cores} cores, best of {args.repeats} alternating rounds; ns per item")
    print(f"{'':<20} {'new array':^31} {'out=':^31}")
    print(f"{'call':<20}" + f" {'1 thread':>10} {'all cores':>10} {'speed-up':>9}" * 2)
    for name, f in calls.items():
        result = f(1)
        assert np.array_equal(result, f(0)), name
        out = [np.empty_like(result), np.empty_like(result)]
        one, every, one_out, every_out = best_alternating(
            [lambda: f(1), lambda: f(0), lambda: f(1, out=out[0]), lambda: f(0, out=out[1])], args.repeats
        )
        assert np.array_equal(out[0], result) and np.array_equal(out[1], result), name
        ns = lambda t: f"{1e9 * t / args.n:10.1f}"  # noqa: E731
        print(f"{name:<20} {ns(one)} {ns(every)} {one / every:9.2f} {ns(one_out)} {ns(every_out)} {one_out / every_out:9.2f}")


if __name__ == "__main__":
    main()
