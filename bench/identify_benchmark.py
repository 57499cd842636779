"""Identification speed, in one run: the regressor against Pinocchio's computeJointTorqueRegressor on
the same model, and a fit of 60 s of 1 kHz data end to end. Prints ratios.

    python bench/identify_benchmark.py [--cpp target/bench-results/regressor_pin] [--criterion target/criterion]

- Rust vs C++: criterion's estimate of `dynamics/thesis_air/regressor (1000 calls)` (run
  `cargo bench --bench dynamics` first) against bench/regressor_pin.cpp, built header-only with
  -O3 -march=native like ../shared/peers/bench_pin.cpp (bench/run_benchmarks.sh builds it), fed the
  model Pinocchio itself parses from bravo7's URDF export of `thesis`.
- Python: `robot.regressor` (one state; a batch of 1000, per state) against a loop of
  `pin.computeJointTorqueRegressor`.
- The fit: a synthetic 60 s log at 1 kHz (the perturbed `bravo7` in fresh water of
  test_identify.py) written as the client's CSV, then read, identified (base parameters, OLS, WLS,
  the consistent fit) and written out (report, CSVs, URDF, plot), timed step by step.
Run pinned to one core: `taskset -c 1 python bench/identify_benchmark.py`.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import tempfile
import time
import timeit

import numpy as np

import bravo7
from bravo7 import identify

ROOT = pathlib.Path(__file__).resolve().parents[1]


def export_model(model, path: pathlib.Path) -> None:
    """The text model of regressor_pin.cpp, from a pinocchio.Model."""
    lines = [str(model.njoints - 1)]
    for j in range(1, model.njoints):
        placement, inertia = model.jointPlacements[j], model.inertias[j]
        lever, rotation = placement.translation, placement.rotation
        i = inertia.inertia
        lines.append(
            " ".join(
                f"{x:.17g}"
                for x in [model.parents[j], *lever, *rotation.reshape(-1), inertia.mass, *inertia.lever, i[0, 0], i[0, 1], i[1, 1], i[0, 2], i[1, 2], i[2, 2]]
            )
        )
    path.write_text("\n".join(lines) + "\n")


def criterion_ns(root: pathlib.Path, group: str, name: str, per: int):
    path = root / group / name / "new" / "estimates.json"
    if not path.is_file():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"] / per


def regressor_side(cpp: pathlib.Path, criterion: pathlib.Path) -> None:
    import pinocchio as pin

    robot = bravo7.Robot.thesis()
    model = pin.buildModelFromXML(robot.to_urdf())
    data = model.createData()
    rng = np.random.default_rng(2024)
    count = 1000
    q = rng.uniform(-np.pi, np.pi, (count, 6))
    v = rng.uniform(-2, 2, (count, 6))
    a = rng.uniform(-5, 5, (count, 6))
    # Same model: the rigid columns agree (test_identify.py checks it on every preset).
    rigid = np.concatenate([np.arange(17 * j, 17 * j + 10) for j in range(6)])
    assert model.nq == 6, "the thesis's joints are revolute with limits (nq = 1 each)"
    worst = max(np.abs(robot.regressor(q[k], v[k], a[k])[:, rigid] - pin.computeJointTorqueRegressor(model, data, q[k], v[k], a[k])).max() for k in range(50))
    print(f"same model: max |bravo7 rigid columns − Pinocchio| = {worst:.1e}")
    f = pin.computeJointTorqueRegressor
    pin_py = min(timeit.repeat(lambda: [f(model, data, q[k], v[k], a[k]) for k in range(count)], number=1, repeat=15)) / count * 1e9
    one = min(timeit.repeat(lambda: [robot.regressor(q[k], v[k], a[k]) for k in range(count)], number=1, repeat=15)) / count * 1e9
    batch = min(timeit.repeat(lambda: robot.regressor(q, v, a), number=1, repeat=15)) / count * 1e9
    print("\nPython (thesis model, ns per state):")
    print(f"  pin.computeJointTorqueRegressor loop      {pin_py:8.0f}")
    print(f"  robot.regressor(q, qd, qdd), one state    {one:8.0f}   ratio {one / pin_py:.2f}")
    print(f"  robot.regressor(Q, V, A), 1000 states     {batch:8.0f}   ratio {batch / pin_py:.2f}")
    rust = criterion_ns(criterion, "dynamics_thesis_air", "regressor (1000 calls)", 1000)
    rust_wet = criterion_ns(criterion, "dynamics_bravo7_fresh_water", "regressor (1000 calls)", 1000)
    cpp_ns = None
    if cpp.is_file():
        with tempfile.TemporaryDirectory() as tmp:
            text = pathlib.Path(tmp) / "thesis.txt"
            export_model(model, text)
            out = subprocess.run([str(cpp), str(text), "1000", "15"], capture_output=True, text=True, check=True).stdout
        print("\n" + out.strip())
        cpp_ns = float(out.split("ns/call:")[1].split()[0])
    print("\nRust vs C++ (thesis model, ns per call):")
    print(f"  Pinocchio computeJointTorqueRegressor (C++)  {cpp_ns if cpp_ns is not None else float('nan'):8.1f}")
    print(f"  bravo7 regressor (Rust, criterion)           {rust if rust is not None else float('nan'):8.1f}", end="")
    if rust is not None and cpp_ns is not None:
        print(f"   ratio {rust / cpp_ns:.2f} (target ≤ 0.5)")
    else:
        print("   (run cargo bench --bench dynamics and build regressor_pin for the ratio)")
    if rust_wet is not None:
        print(f"  bravo7 regressor, bravo7 in fresh water (130 columns, drag and added mass)  {rust_wet:8.1f}")


def fit_side() -> None:
    robot = bravo7.Robot.bravo7()
    robot.set_medium("fresh_water")
    truth = identify.perturbed(robot, seed=11)
    trajectory = identify.excitation(robot, candidates=4, iterations=0, seed=11)
    log, _ = identify.excitation_log(truth, trajectory, 60.0, 1000.0, seed=12)
    from bravo7.reach import TORQUE_PER_AMP, ArmLog

    with tempfile.TemporaryDirectory() as tmp:
        csv = pathlib.Path(tmp) / "log.csv"
        n = len(log.t)
        ArmLog(t=log.t, q=log.q, qd=np.zeros_like(log.q), current=log.tau / TORQUE_PER_AMP, torque=log.tau, jaw=np.zeros(n), q_command=log.q).to_csv(str(csv))
        steps = {}
        start = time.perf_counter()
        read = identify.Log.from_csv(csv)
        steps["read the CSV"] = time.perf_counter()
        base = identify.base_parameters(robot)
        steps["base parameters"] = time.perf_counter()
        result = identify.identify(robot, read, base=base)
        steps["states, regressor, OLS, WLS, consistent fit"] = time.perf_counter()
        result.write(pathlib.Path(tmp) / "out")
        steps["report, CSVs, URDF, plot"] = time.perf_counter()
    print(f"\nA fit of 60 s at 1 kHz ({n} samples, {result.samples} after trimming), end to end:")
    last = start
    for name, at in steps.items():
        print(f"  {name:<48} {at - last:6.2f} s")
        last = at
    print(f"  {'total':<48} {last - start:6.2f} s   (target < 10 s)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cpp", type=pathlib.Path, default=ROOT / "target" / "bench-results" / "regressor_pin")
    ap.add_argument("--criterion", type=pathlib.Path, default=ROOT / "target" / "criterion")
    args = ap.parse_args()
    regressor_side(args.cpp, args.criterion)
    fit_side()


if __name__ == "__main__":
    main()
