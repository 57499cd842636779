"""Single calls returning a new array against the same calls writing into a given one (`out=`).

    taskset -c 1 python bench/out_benchmark.py [--calls 20000] [--repeats 15]

The `bravo7` model in air, one seeded configuration; each variant timed as the best of `repeats`
rounds of `calls` calls, the variants alternating round by round so that a slow spell of the machine
hits every one. Results are checked equal bit for bit first. Prints ns per call and the ratio of
`out=` to a new array (the aim: no dearer).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import bravo7


def best_alternating(fs, calls, repeats):
    """The best time per call of each of `fs`, each called `calls` times per round, in turn."""
    best = [float("inf")] * len(fs)
    for _ in range(repeats):
        for i, f in enumerate(fs):
            t0 = time.perf_counter()
            for _ in range(calls):
                f()
            best[i] = min(best[i], (time.perf_counter() - t0) / calls)
    return best


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--calls", type=int, default=20_000)
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    robot = bravo7.Robot.bravo7()
    rng = np.random.default_rng(3)
    q = rng.uniform(np.maximum(robot.lower, -np.pi), np.minimum(robot.upper, np.pi))
    v, a = rng.uniform(-1, 1, (2, robot.dof))
    n = robot.dof
    cases = {
        "fk(q)": (lambda **o: robot.fk(q, **o), np.empty((4, 4))),
        "jacobian(q)": (lambda **o: robot.jacobian(q, **o), np.empty((6, n))),
        "rnea(q, qd, qdd)": (lambda **o: robot.rnea(q, v, a, **o), np.empty(n)),
        "mass_matrix(q)": (lambda **o: robot.mass_matrix(q, **o), np.empty((n, n))),
    }
    print(f"bravo7 {bravo7.__version__}, air, best of {args.repeats} alternating rounds of {args.calls} calls; ns per call")
    print(f"{'call':<20} {'new array':>10} {'out=':>10} {'ratio':>7}")
    for name, (f, out) in cases.items():
        expected = f()
        f(out=out)
        assert np.array_equal(expected, out), name
        fresh, given = best_alternating([f, lambda: f(out=out)], args.calls, args.repeats)
        print(f"{name:<20} {fresh * 1e9:10.1f} {given * 1e9:10.1f} {given / fresh:7.2f}")


if __name__ == "__main__":
    main()
