#!/usr/bin/env python3
"""The picture of the imports of the core and of the binding, checked: every `crate::X` edge
between the top-level modules of crates/bravo7-core and of crates/bravo7-py, against the floors
below. An arrow may only point down (or stay on its floor, without a circle); an arrow up fails.
Prints the picture.

Floors, bottom to top:
  core:    error, math, random  <  model  <  spatial  <  data, batch  <  kinematics  <  jacobian
           <  dynamics  <  ik  <  sim
  reach:   codec, ids, kinematic (one floor: the protocol crate depends on no other of ours)
  binding: errors  <  convert  <  robot  <  batch_calls, describe, pickle, build, kinematics, dynamics,
           regressor, environment, ik, references, reach, virtual_arm  <  controllers  <  sim
Test-only imports (after the first `#[cfg(test)]` of a file) are left out.
"""
import pathlib
import re
import sys

CRATES = pathlib.Path(__file__).resolve().parents[1] / "crates"
PICTURES = {
    "bravo7-core": [["error", "math", "random"], ["model"], ["spatial"], ["data", "batch"], ["kinematics"], ["jacobian"], ["dynamics"], ["ik"], ["sim"]],
    "bravo7-reach": [["codec", "ids", "kinematic"]],
    "bravo7-virtual-arm": [["axis"], ["firmware"], ["server"]],
    "bravo7-py": [["errors"], ["convert"], ["robot"], ["batch_calls", "describe", "pickle", "build", "kinematics", "dynamics", "regressor", "environment", "ik", "references", "reach", "virtual_arm"], ["controllers"], ["sim"]],
}
ROOT = CRATES / "bravo7-core" / "src"
FLOORS = PICTURES["bravo7-core"]
FLOOR = {m: k for k, ms in enumerate(FLOORS) for m in ms}


def module_of(path, root):
    rel = path.relative_to(root)
    return rel.parts[0].removesuffix(".rs")


def edges(root=None):
    root = root or ROOT
    found = {}
    for path in root.rglob("*.rs"):
        if path.name == "lib.rs":
            continue
        src = path.read_text()
        cut = src.find("#[cfg(test)]")
        if cut >= 0:
            src = src[:cut]
        here = module_of(path, root)
        grouped = [name.strip().split("::")[0] for group in re.findall(r"\bcrate::\{([^}]*)\}", src) for name in group.split(",")]
        for target in re.findall(r"\bcrate::([a-z_]+)", src) + [g for g in grouped if g]:
            if target != here:
                found.setdefault((here, target), path.relative_to(root))
    return found


def violations(found, floors=None):
    """The edges that point up a floor or leave the floors."""
    FLOOR = {m: k for k, ms in enumerate(floors or FLOORS) for m in ms}
    bad = []
    for (a, b), where in sorted(found.items()):
        if a not in FLOOR or b not in FLOOR:
            bad.append(f"{a} -> {b} ({where}): module not on any floor; add it to FLOORS")
        elif FLOOR[b] > FLOOR[a]:
            bad.append(f"{a} -> {b} ({where}): an arrow up")
        elif FLOOR[b] == FLOOR[a] and (b, a) in found:
            bad.append(f"{a} -> {b} ({where}): a circle")
    return bad


def main():
    failed = False
    for crate, floors in PICTURES.items():
        found = edges(CRATES / crate / "src")
        bad = violations(found, floors)
        print(f"imports of {crate}, by floor (bottom first):")
        for k, ms in enumerate(floors):
            for m in ms:
                targets = sorted(b for (a, b) in found if a == m)
                print(f"  {k} {m:<11} -> {', '.join(targets) if targets else '(nothing)'}")
        if bad:
            print("layering violations:\n  " + "\n  ".join(bad))
            failed = True
    if failed:
        return 1
    print("no circle, no arrow up")
    return 0


if __name__ == "__main__":
    sys.exit(main())
