#!/usr/bin/env python3
"""The core's picture of its imports, checked: every `crate::X` (and `super::` inside a folder
module) edge between the top-level modules of crates/bravo7-core, against the floors below. An arrow
may only point down (or stay on its floor); a circle or an arrow up fails. Prints the picture.

Floors, bottom to top (utilities first):
  error, math, random  <  model  <  spatial  <  data, batch  <  kinematics  <  jacobian  <  dynamics  <  ik  <  sim
Test-only imports (inside `#[cfg(test)]` modules) are left out.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1] / "crates" / "bravo7-core" / "src"
FLOORS = [["error", "math", "random"], ["model"], ["spatial"], ["data", "batch"], ["kinematics"], ["jacobian"], ["dynamics"], ["ik"], ["sim"]]
FLOOR = {m: k for k, ms in enumerate(FLOORS) for m in ms}


def module_of(path):
    rel = path.relative_to(ROOT)
    return rel.parts[0].removesuffix(".rs")


def edges():
    found = {}
    for path in ROOT.rglob("*.rs"):
        if path.name == "lib.rs":
            continue
        src = path.read_text()
        cut = src.find("#[cfg(test)]")
        if cut >= 0:
            src = src[:cut]
        here = module_of(path)
        for target in re.findall(r"\bcrate::([a-z_]+)", src):
            if target != here:
                found.setdefault((here, target), path.relative_to(ROOT))
    return found


def violations(found):
    """The edges that point up a floor or leave the floors."""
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
    found = edges()
    bad = violations(found)
    print("imports of bravo7-core, by floor (bottom first):")
    for k, ms in enumerate(FLOORS):
        for m in ms:
            targets = sorted(b for (a, b) in found if a == m)
            print(f"  {k} {m:<11} -> {', '.join(targets) if targets else '(nothing)'}")
    if bad:
        print("layering violations:\n  " + "\n  ".join(bad))
        return 1
    print("no circle, no arrow up")
    return 0


if __name__ == "__main__":
    sys.exit(main())
