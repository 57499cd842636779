#!/usr/bin/env python3
"""The picture of the imports, checked: every `crate::X` edge between the top-level modules of
crates/bravo7-core, crates/bravo7-reach, crates/bravo7-virtual-arm and crates/bravo7-py, and every import between the
modules of the Python package python/bravo7, against the floors below. An arrow may only point down
(or stay on its floor, without a circle); an arrow up fails, and so does a module on no floor.
Prints the picture.

Rust floors, bottom to top:
  core:        error, math, random  <  collision  <  model  <  spatial  <  data, batch  <  kinematics  <  jacobian
               <  dynamics, clearance  <  ik  <  sim
  reach:       codec, ids, kinematic (one floor: the protocol crate depends on no other of ours)
  virtual arm: axis  <  firmware  <  state  <  server
  binding:     errors  <  convert  <  robot  <  batch_calls, collision, describe, pickle, build, kinematics,
               dynamics, regressor, environment, ik, references, reach, virtual_arm, view  <  controllers
               <  sim
Test-only imports (after the first `#[cfg(test)]` of a file) are left out.

Python floors (python/bravo7), bottom to top:
  _bravo7 (the compiled extension)  <  __init__, _scenario_models, _rotations  <  _codec (the Reach codec),
  mcap (logs in MCAP)  <  _client, _virtual_arm  <  reach (re-exports only)  <  _smolt_tank, identify  <  montecarlo, viewer
  <  scenarios  <  cli  <  __main__
A floor's unit is a top-level module or a whole subpackage (identify, scenarios, viewer): the modules inside
a subpackage are on its floor. `__init__` is the package's own __init__.py (`from .. import Robot`
is an arrow to it). `_smolt_tank` (the smolt-tank task, moving out of scenarios) sits below
montecarlo and scenarios, which both run it, and above reach, so that it may use the protocol.
Every import counts, wherever it is written: `import bravo7.x`, `from bravo7.x import y`,
`from . import x`, `from .x import y`, `from .. import y` — at the top of a module, inside a
function (a deferred import still makes the module depend on the other: it only moves the failure
to the first call) and under `if TYPE_CHECKING:`. `from P import y` is an arrow to the module P.y
when there is one, else to P. Imports built at run time (importlib) are not seen. Among the modules
of one floor (two units, or the modules of one subpackage) any circle fails, of any length.
"""
import ast
import pathlib
import re
import sys

CRATES = pathlib.Path(__file__).resolve().parents[1] / "crates"
PICTURES = {
    "bravo7-core": [["error", "math", "random", "lanes"], ["collision"], ["model"], ["spatial"], ["data", "batch"], ["kinematics"], ["jacobian"], ["dynamics", "clearance"], ["ik"], ["sim"], ["optimize"]],
    "bravo7-reach": [["codec", "ids", "kinematic"]],
    "bravo7-virtual-arm": [["axis"], ["firmware"], ["state"], ["server"]],
    "bravo7-py": [["errors"], ["convert"], ["robot"], ["batch_calls", "collision", "describe", "pickle", "build", "kinematics", "dynamics", "regressor", "environment", "ik", "references", "reach", "virtual_arm", "view"], ["controllers"], ["sim"], ["derivatives", "optimize"]],
}
PACKAGE = pathlib.Path(__file__).resolve().parents[1] / "python" / "bravo7"
PYTHON_FLOORS = [
    ["_bravo7"],
    ["__init__", "_scenario_models", "_rotations"],
    ["_codec", "mcap"],
    ["_client", "_virtual_arm"],
    ["reach"],
    ["_smolt_tank", "identify"],
    ["montecarlo", "viewer"],
    ["scenarios"],
    ["cli"],
    ["__main__"],
]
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


# --- the Python package ----------------------------------------------------------------------------


def python_modules(root):
    """The package's modules, ``{name: path}``: ``__init__`` for its own __init__.py, ``x`` for x.py or
    the subpackage x/ (its __init__.py), ``x.y`` for x/y.py; a compiled module (``_bravo7``: its
    .so, .pyd or .pyi) by its name."""
    root = pathlib.Path(root)
    found = {}
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root)
        if "__pycache__" in rel.parts or not path.is_file():
            continue
        if path.suffix == ".py":
            parts = list(rel.with_suffix("").parts)
            if parts[-1] == "__init__" and len(parts) > 1:
                parts.pop()
            found.setdefault(".".join(parts), rel)
        elif len(rel.parts) == 1 and path.suffix in (".so", ".pyd", ".pyi"):
            found.setdefault(path.name.split(".")[0], rel)
    return found


def unit_of(module):
    """The floor's unit of a module: its top-level name (``identify._fit`` is on identify's floor)."""
    return module.split(".")[0]


def python_edges(root, package=None):
    """Every import between the package's modules, ``{(importer, imported): "path:line"}`` (the first
    place it is written), from anywhere in the importer's source (see the module docs)."""
    root = pathlib.Path(root)
    package = package or root.name
    modules = python_modules(root)

    def module_named(parts):
        return ".".join(parts) or "__init__"

    found = {}
    for here, rel in modules.items():
        if rel.suffix != ".py":
            continue
        # The package a relative import starts from: a subpackage's __init__ is in itself.
        home = [] if here == "__init__" else here.split(".")
        if rel.name != "__init__.py":
            home = home[:-1]
        tree = ast.parse((root / rel).read_text(), filename=str(rel))
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                for alias in node.names:
                    parts = alias.name.split(".")
                    if parts[0] == package:
                        # The deepest module named: `import bravo7.identify._fit` is identify._fit.
                        targets.append(module_named(parts[1:]))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    if node.level - 1 > len(home):
                        continue  # above the package: not its business
                    base = home[: len(home) - (node.level - 1)] + (node.module.split(".") if node.module else [])
                else:
                    parts = (node.module or "").split(".")
                    if parts[0] != package:
                        continue
                    base = parts[1:]
                for alias in node.names:
                    inner = module_named(base + [alias.name])
                    targets.append(inner if alias.name != "*" and inner in modules else module_named(base))
            for target in targets:
                if target != here:
                    found.setdefault((here, target), f"{rel}:{node.lineno}")
    return found


def _circles(edges):
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    graph = {}
    for a, b in edges:
        graph.setdefault(a, []).append(b)
        graph.setdefault(b, [])
    index, low, stack, on_stack, components = {}, {}, [], set(), []
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph[start])))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on_stack.add(start)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = set()
                    while True:
                        m = stack.pop()
                        on_stack.discard(m)
                        component.add(m)
                        if m == node:
                            break
                    if len(component) > 1:
                        components.append(component)
            elif child not in index:
                index[child] = low[child] = len(index)
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph[child]))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return components


def python_violations(modules, found, floors=None):
    """What breaks the picture: a module on no floor (a module of the package, or a name imported
    from it that is none), an arrow up a floor, a circle among the modules of one floor."""
    floor = {m: k for k, ms in enumerate(floors or PYTHON_FLOORS) for m in ms}
    bad = []
    imported_by = {}
    for (a, b), where in sorted(found.items()):
        imported_by.setdefault(b, f"imported by {a} at {where}")
    for m in sorted(set(modules) | set(imported_by)):
        if unit_of(m) not in floor:
            where = modules[m] if m in modules else imported_by[m]
            bad.append(f"{m} ({where}): module not on any floor; add {unit_of(m)} to PYTHON_FLOORS")
    level = {(a, b): (floor.get(unit_of(a)), floor.get(unit_of(b))) for a, b in found}
    for (a, b), where in sorted(found.items()):
        fa, fb = level[(a, b)]
        if fa is not None and fb is not None and fb > fa:
            bad.append(f"{a} -> {b} ({where}): an arrow up (floor {fa} to floor {fb})")
    flat = [(a, b) for (a, b), (fa, fb) in level.items() if fa is not None and fa == fb]
    for component in _circles(flat):
        for (a, b) in sorted(e for e in flat if e[0] in component and e[1] in component):
            bad.append(f"{a} -> {b} ({found[(a, b)]}): a circle ({', '.join(sorted(component))})")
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
    modules = python_modules(PACKAGE)
    found = python_edges(PACKAGE)
    bad = python_violations(modules, found)
    print("imports of python/bravo7, by floor (bottom first; a subpackage as one unit):")
    for k, ms in enumerate(PYTHON_FLOORS):
        for m in ms:
            targets = sorted({unit_of(b) for (a, b) in found if unit_of(a) == m and unit_of(b) != m})
            shown = ", ".join(targets) if targets else "(nothing)" if m in modules else "(no such module yet)"
            print(f"  {k} {m:<16} -> {shown}")
    if bad:
        print("layering violations:\n  " + "\n  ".join(bad))
        failed = True
    if failed:
        return 1
    print("no circle, no arrow up")
    return 0


if __name__ == "__main__":
    sys.exit(main())
