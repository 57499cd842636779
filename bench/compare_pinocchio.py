"""bravo7 next to Pinocchio on the `thesis` model, in one run, on the same inputs; prints ratios.

    python bench/compare_pinocchio.py [--cpp PINOCCHIO_CPP_OUTPUT] [--criterion target/criterion] [--repeats 15]

Python side: bravo7's single calls and batch calls (per configuration) against Pinocchio's Python
bindings, timed here with the method of ../shared/peers/bench_util.py (timeit over a pool of 1000
distinct random inputs, median of repeats). Rust side (optional): reads criterion's estimates for the
`kinematics` bench and the text output of ../shared/peers/bench_pin.cpp, and prints the ratios.
Run pinned to one core: `taskset -c 1 python bench/compare_pinocchio.py ...`.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import sys

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
PEERS = ROOT.parent / "shared" / "peers"
sys.path.insert(0, str(PEERS))

import bravo_model  # noqa: E402  (../shared/peers)
import pinocchio as pin  # noqa: E402
from bench_util import bench  # noqa: E402

import bravo7  # noqa: E402

K = 1000


def python_side(repeats: int) -> dict[str, float]:
    rng = np.random.default_rng(2024)
    Q = [rng.uniform(-np.pi, np.pi, 6) for _ in range(K)]
    # The same model as bravo7's `thesis` preset: Appendix D's COM z = −57 mm for the second body (the
    # peers' file keeps the table's +57).
    bravo_model.COM[1, 2] = -0.057
    model, ee = bravo_model.build_pin()
    data = model.createData()
    robot = bravo7.Robot.thesis()
    # Same model: check before timing.
    for q in Q[:50]:
        pin.framesForwardKinematics(model, data, q)
        assert np.abs(robot.fk(q) - data.oMf[ee].homogeneous).max() < 1e-12
    g = dict(pin=pin, model=model, data=data, ee=ee, Q=Q, robot=robot, LWA=pin.LOCAL_WORLD_ALIGNED)
    cases = {
        "pin forwardKinematics": ("for q in Q: f(model,data,q)", "f=pin.forwardKinematics"),
        "pin forwardKinematics + updateFramePlacement": (
            "for q in Q:\n  f(model,data,q); u(model,data,ee)", "f=pin.forwardKinematics; u=pin.updateFramePlacement"),
        "bravo7 fk (returns the 4x4 pose)": ("for q in Q: f(q)", "f=robot.fk"),
        "pin computeJointJacobians + getFrameJacobian(LWA)": (
            "for q in Q:\n  f(model,data,q); J=gj(model,data,ee,LWA)", "f=pin.computeJointJacobians; gj=pin.getFrameJacobian"),
        "bravo7 jacobian (world)": ("for q in Q: f(q)", "f=robot.jacobian"),
    }
    out = {}
    for name, (stmt, setup) in cases.items():
        out[name] = bench(name, stmt, setup, g, K, repeats=repeats)["median_ns"]
    V = [rng.uniform(-2, 2, 6) for _ in range(K)]
    A = [rng.uniform(-5, 5, 6) for _ in range(K)]
    T = [pin.rnea(model, data, q, v, a).copy() for q, v, a in zip(Q, V, A)]
    for q, v, a, t in list(zip(Q, V, A, T))[:50]:
        assert np.abs(robot.rnea(q, v, a) - t).max() < 1e-9 * max(1.0, np.abs(t).max())
    g.update(QVA=list(zip(Q, V, A)), QVT=list(zip(Q, V, T)), QV=list(zip(Q, V)))
    dyn_cases = {
        "pin rnea": ("for q,v,a in QVA: f(model,data,q,v,a)", "f=pin.rnea"),
        "bravo7 rnea": ("for q,v,a in QVA: f(q,v,a)", "f=robot.rnea"),
        "pin crba": ("for q in Q: f(model,data,q)", "f=pin.crba"),
        "bravo7 mass_matrix": ("for q in Q: f(q)", "f=robot.mass_matrix"),
        "pin aba": ("for q,v,t in QVT: f(model,data,q,v,t)", "f=pin.aba"),
        "bravo7 aba": ("for q,v,t in QVT: f(q,v,t)", "f=robot.aba"),
        "pin computeGeneralizedGravity": ("for q in Q: f(model,data,q)", "f=pin.computeGeneralizedGravity"),
        "bravo7 gravity_torque": ("for q in Q: f(q)", "f=robot.gravity_torque"),
        "pin nonLinearEffects": ("for q,v in QV: f(model,data,q,v)", "f=pin.nonLinearEffects"),
        "bravo7 nonlinear_effects": ("for q,v in QV: f(q,v)", "f=robot.nonlinear_effects"),
    }
    for name, (stmt, setup) in dyn_cases.items():
        out[name] = bench(name, stmt, setup, g, K, repeats=repeats)["median_ns"]
    big = np.random.default_rng(7).uniform(-np.pi, np.pi, (100_000, 6))
    bigv = np.random.default_rng(8).uniform(-2, 2, (100_000, 6))
    biga = np.random.default_rng(9).uniform(-5, 5, (100_000, 6))
    g.update(big=big, bigv=bigv, biga=biga)
    for label, stmt, setup in [
        ("bravo7 rnea batch N=100000 (per state)", "f(big,bigv,biga)", "f=robot.rnea"),
        ("bravo7 mass_matrix batch N=100000 (per state)", "f(big)", "f=robot.mass_matrix"),
        ("bravo7 aba batch N=100000 (per state)", "f(big,bigv,biga)", "f=robot.aba"),
        ("bravo7 gravity_torque batch N=100000 (per state)", "f(big)", "f=robot.gravity_torque"),
    ]:
        out[label] = bench(label, stmt, setup, g, len(big), repeats=repeats)["median_ns"]
    out["bravo7 fk batch N=100000 (per configuration)"] = bench(
        "bravo7 fk batch N=100000 (per configuration)", "f(big)", "f=robot.fk", g, len(big), repeats=repeats)["median_ns"]
    out["bravo7 jacobian batch N=100000 (per configuration)"] = bench(
        "bravo7 jacobian batch N=100000 (per configuration)", "f(big)", "f=robot.jacobian", g, len(big), repeats=repeats)["median_ns"]
    return out


def criterion_ns(root: pathlib.Path, group: str, name: str, per: int) -> float | None:
    path = root / group / name / "new" / "estimates.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"] / per


def cpp_ns(text: str, label: str) -> float | None:
    m = re.search(re.escape(label) + r"\s+median\s+([0-9.]+) ns", text)
    return float(m.group(1)) if m else None


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--cpp", type=pathlib.Path, help="saved output of ../shared/peers bench_pin (C++)")
    ap.add_argument("--criterion", type=pathlib.Path, default=ROOT / "target" / "criterion")
    ap.add_argument("--repeats", type=int, default=15)
    args = ap.parse_args()
    print(f"bravo7 {bravo7.__version__} | pinocchio {pin.__version__} | numpy {np.__version__}")
    py = python_side(args.repeats)
    print("\nPython, ns per call (median):")
    pairs = [
        ("bravo7 fk (returns the 4x4 pose)", "pin forwardKinematics"),
        ("bravo7 fk (returns the 4x4 pose)", "pin forwardKinematics + updateFramePlacement"),
        ("bravo7 jacobian (world)", "pin computeJointJacobians + getFrameJacobian(LWA)"),
    ]
    pairs += [
        ("bravo7 rnea", "pin rnea"),
        ("bravo7 mass_matrix", "pin crba"),
        ("bravo7 aba", "pin aba"),
        ("bravo7 gravity_torque", "pin computeGeneralizedGravity"),
        ("bravo7 nonlinear_effects", "pin nonLinearEffects"),
    ]
    for ours, theirs in pairs:
        print(f"  {ours:<38} {py[ours]:8.0f}  vs {theirs:<50} {py[theirs]:8.0f}  ratio {py[ours] / py[theirs]:.2f}")

    rust = {
        "fk": criterion_ns(args.criterion, "kinematics_thesis", "forward_kinematics (1000 calls)", 1000),
        "jac": criterion_ns(args.criterion, "kinematics_thesis", "tool_jacobian world (1000 calls)", 1000),
        "fk batch": criterion_ns(args.criterion, "kinematics_batch_thesis", "tool_poses_batch N=100000", 100_000),
        "jac batch": criterion_ns(args.criterion, "kinematics_batch_thesis", "tool_jacobians_batch world N=100000", 100_000),
    }
    if rust["fk batch"] and rust["jac batch"]:
        print("\nPython batch per configuration vs the Rust batch (criterion):")
        print(f"  fk:       {py['bravo7 fk batch N=100000 (per configuration)']:.1f} ns vs {rust['fk batch']:.1f} ns  ratio "
              f"{py['bravo7 fk batch N=100000 (per configuration)'] / rust['fk batch']:.2f}")
        print(f"  jacobian: {py['bravo7 jacobian batch N=100000 (per configuration)']:.1f} ns vs {rust['jac batch']:.1f} ns  ratio "
              f"{py['bravo7 jacobian batch N=100000 (per configuration)'] / rust['jac batch']:.2f}")
    dyn_rust = {
        name: criterion_ns(args.criterion, "dynamics_thesis_air", f"{name} (1000 calls)", 1000)
        for name in ["rnea", "mass_matrix", "aba", "gravity_torque", "nonlinear_effects", "coriolis_matrix"]
    }
    if all(dyn_rust.values()):
        print("\nPython batch per state vs the Rust single call (criterion, thesis model):")
        for name in ["rnea", "mass_matrix", "aba", "gravity_torque"]:
            ours = py[f"bravo7 {name} batch N=100000 (per state)"]
            print(f"  {name:<16} {ours:8.1f} ns vs {dyn_rust[name]:8.1f} ns  ratio {ours / dyn_rust[name]:.2f}")
        air = {n: criterion_ns(args.criterion, "dynamics_bravo7_air", f"{n} (1000 calls)", 1000) for n in dyn_rust}
        wet = {n: criterion_ns(args.criterion, "dynamics_bravo7_fresh_water", f"{n} (1000 calls)", 1000) for n in dyn_rust}
        if all(air.values()) and all(wet.values()):
            print("\nRust, bravo7 model: fresh water (drag, added mass, buoyancy) vs air:")
            for n in dyn_rust:
                print(f"  {n:<18} {wet[n]:8.1f} ns vs {air[n]:8.1f} ns  ratio {wet[n] / air[n]:.2f}")
    if args.cpp and all(dyn_rust.values()):
        text = args.cpp.read_text()
        print("\nRust core vs Pinocchio C++, dynamics (ns per call, median, thesis model):")
        for ours, label in [
            ("rnea", "rnea(q,v,a)"),
            ("mass_matrix", "crba(q)  [Convention::LOCAL, default; upper triangle]"),
            ("aba", "aba(q,v,tau)  [Convention::LOCAL, default]"),
            ("aba", "aba(q,v,tau)  [Convention::WORLD]"),
            ("gravity_torque", "computeGeneralizedGravity(q)"),
            ("nonlinear_effects", "nonLinearEffects(q,v)"),
        ]:
            theirs = cpp_ns(text, label)
            print(f"  {ours:<18} {dyn_rust[ours]:7.1f}  vs {label:<56} {theirs:7.1f}  ratio {dyn_rust[ours] / theirs:.2f}")
    if args.cpp and rust["fk"] and rust["jac"]:
        text = args.cpp.read_text()
        c_fk = cpp_ns(text, "forwardKinematics(q)")
        c_jac = cpp_ns(text, "computeJointJacobians(q) + getFrameJacobian(ee,LWA)")
        print("\nRust core vs Pinocchio C++ (ns per call, median):")
        print(f"  forward_kinematics      {rust['fk']:7.1f}  vs forwardKinematics                       {c_fk:7.1f}  ratio {rust['fk'] / c_fk:.2f}")
        print(f"  tool_jacobian (world)   {rust['jac']:7.1f}  vs computeJointJacobians+getFrameJacobian  {c_jac:7.1f}  ratio {rust['jac'] / c_jac:.2f}")


if __name__ == "__main__":
    main()
