"""The core against Pinocchio's C++ on a shared machine: the two benchmark programs run alternately,
each keeping its best, and the table of the bests and their ratios.

    python bench/core_vs_pinocchio.py --pin target/bench-results/bench_pin --core target/release/examples/core_timings [--runs 5]

`--pin` is Pinocchio's C++ benchmark (`../shared/peers/build.sh`, header-only, `-O3 -march=native`),
run as `bench_pin 200000 5 1000` (its min of 5 repeats of 200,000 calls over 1000 distinct random
inputs); `--core` is `cargo build --release --example core_timings` (its best of 100 rounds of 1000
calls over 1000 seeded states of the same distribution). Both pinned to core 1. A machine shared
with other jobs only ever adds time, so each side's best over the runs is the figure; the runs
alternate so that a slow spell hits both.
"""

from __future__ import annotations

import argparse
import re
import subprocess

# bravo7's call, Pinocchio's line (as bench_pin prints it).
PAIRS = [
    ("forward_kinematics", "forwardKinematics(q)"),
    ("tool_jacobian (world)", "computeJointJacobians(q) + getFrameJacobian(ee,LWA)"),
    ("rnea", "rnea(q,v,a)"),
    ("nonlinear_effects", "nonLinearEffects(q,v)"),
    ("mass_matrix", "crba(q)  [Convention::LOCAL, default; upper triangle]"),
    ("aba", "aba(q,v,tau)  [Convention::LOCAL, default]"),
    ("gravity_torque", "computeGeneralizedGravity(q)"),
]


def run(command: list[str]) -> str:
    return subprocess.run(["taskset", "-c", "1", *command], check=True, capture_output=True, text=True).stdout


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pin", required=True)
    ap.add_argument("--core", required=True)
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    pin: dict[str, float] = {}
    core: dict[str, float] = {}
    for _ in range(args.runs):
        for line in run([args.pin, "200000", "5", "1000"]).splitlines():
            m = re.match(r"\s+(.+?)\s+median\s+[\d.]+ ns\s+min\s+([\d.]+)", line)
            if m:
                pin[m.group(1)] = min(pin.get(m.group(1), float("inf")), float(m.group(2)))
        for line in run([args.core, "100"]).splitlines():
            m = re.match(r"\s+(.+?)\s+([\d.]+)$", line)
            if m:
                core[m.group(1)] = min(core.get(m.group(1), float("inf")), float(m.group(2)))
    print(f"best of {args.runs} alternating runs, ns per call, thesis model, air")
    print(f"{'bravo7 call':<24} {'bravo7':>8} {'Pinocchio C++':>14} {'ratio':>6}   Pinocchio's call")
    for ours, theirs in PAIRS:
        print(f"{ours:<24} {core[ours]:8.1f} {pin[theirs]:14.1f} {core[ours] / pin[theirs]:6.2f}   {theirs}")


if __name__ == "__main__":
    main()
