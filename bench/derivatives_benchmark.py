"""The derivatives of the dynamics against Pinocchio, in one run: the core (examples/derivative_timings.rs)
and Pinocchio's C++ (bench/derivatives_pin.cpp, header-only, -O3 -march=native) alternately, each
keeping its best; then single calls from Python against Pinocchio's Python. Prints ratios.

    python bench/derivatives_benchmark.py --pin target/bench-results/derivatives_pin \\
        --core target/release/examples/derivative_timings [--runs 3]

Both sides time the thesis model in air: Pinocchio reads the model it parsed itself from bravo7's
URDF export (written to a text file in regressor_pin.cpp's format). The core's example also times
models in water and the central differences the derivatives replace; every section it prints is
reported. Pinned to core 1. The CPU is printed first: name it beside every figure.
"""

from __future__ import annotations

import argparse
import pathlib
import re
import subprocess
import sys
import tempfile
import timeit

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from identify_benchmark import export_model  # noqa: E402  (the same model file format)

PAIRS = [
    ("rnea", "rnea"),
    ("aba", "aba"),
    ("rnea_derivatives", "computeRNEADerivatives"),
    ("aba_derivatives", "computeABADerivatives"),
    ("minverse", "computeMinverse"),
]


def run(command: list[str]) -> str:
    return subprocess.run(["taskset", "-c", "1", *command], check=True, capture_output=True, text=True).stdout


def core_sections(text: str) -> dict[str, dict[str, float]]:
    """The example's sections: its header's model and medium → call → ns."""
    sections: dict[str, dict[str, float]] = {}
    current = None
    for line in text.splitlines():
        header = re.match(r"bravo7 core, (.+?): best of", line)
        if header:
            current = sections.setdefault(header.group(1), {})
            continue
        m = re.match(r"\s+(.+?)\s+([\d.]+)$", line)
        if m and current is not None:
            current[m.group(1)] = float(m.group(2))
    return sections


def cpu() -> str:
    out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
    name = re.search(r"Model name:\s+(.+)", out)
    flags = re.search(r"Flags:\s+(.+)", out)
    wide = [f for f in ("avx2", "fma", "avx512f") if flags and f in flags.group(1).split()]
    return f"{name.group(1) if name else '?'} ({', '.join(wide) or 'no AVX2'})"


def python_side(robot, model, count: int = 1000) -> None:
    import pinocchio as pin

    data = model.createData()
    rng = np.random.default_rng(2024)
    q = rng.uniform(-np.pi, np.pi, (count, robot.dof))
    v = rng.uniform(-2, 2, (count, robot.dof))
    a = rng.uniform(-5, 5, (count, robot.dof))
    tau = robot.rnea(q, v, a)

    def best(f) -> float:
        return min(timeit.repeat(f, number=1, repeat=15)) / count * 1e9

    rows = [
        ("rnea_derivatives", lambda: [robot.rnea_derivatives(q[k], v[k], a[k]) for k in range(count)], lambda: [pin.computeRNEADerivatives(model, data, q[k], v[k], a[k]) for k in range(count)]),
        ("aba_derivatives", lambda: [robot.aba_derivatives(q[k], v[k], tau[k]) for k in range(count)], lambda: [pin.computeABADerivatives(model, data, q[k], v[k], tau[k]) for k in range(count)]),
        ("minverse", lambda: [robot.minverse(q[k]) for k in range(count)], lambda: [pin.computeMinverse(model, data, q[k]) for k in range(count)]),
    ]
    print("\nPython single calls, thesis model, air (ns per call, best of 15 loops of 1000):")
    print(f"  {'call':<20} {'bravo7':>9} {'Pinocchio':>10} {'ratio':>6}")
    for name, ours, theirs in rows:
        t_ours, t_theirs = best(ours), best(theirs)
        print(f"  {name:<20} {t_ours:9.0f} {t_theirs:10.0f} {t_ours / t_theirs:6.2f}")
    batch = best(lambda: robot.rnea_derivatives(q, v, a, threads=1))
    print(f"  rnea_derivatives, one batch of {count} (per state) {batch:9.0f}")


def main() -> None:
    import bravo7
    import pinocchio as pin

    ap = argparse.ArgumentParser()
    ap.add_argument("--pin", required=True)
    ap.add_argument("--core", required=True)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    print(f"CPU: {cpu()}")
    robot = bravo7.Robot.thesis()
    model = pin.buildModelFromXML(robot.to_urdf())
    with tempfile.TemporaryDirectory() as tmp:
        model_file = pathlib.Path(tmp) / "thesis.txt"
        export_model(model, model_file)
        pin_best: dict[str, float] = {}
        core_best: dict[str, dict[str, float]] = {}
        for _ in range(args.runs):
            for line in run([args.pin, str(model_file), "1000", "15"]).splitlines():
                m = re.match(r"(\w+) ([\d.]+)$", line)
                if m:
                    pin_best[m.group(1)] = min(pin_best.get(m.group(1), float("inf")), float(m.group(2)))
            for section, calls in core_sections(run([args.core, "30"])).items():
                kept = core_best.setdefault(section, {})
                for call, ns in calls.items():
                    kept[call] = min(kept.get(call, float("inf")), ns)
    air = core_best["thesis model, air"]
    print(f"\nbest of {args.runs} alternating runs, ns per call, thesis model, air")
    print(f"  {'bravo7 call':<20} {'bravo7':>9} {'Pinocchio C++':>14} {'ratio':>6}   Pinocchio's call")
    for ours, theirs in PAIRS:
        print(f"  {ours:<20} {air[ours]:9.1f} {pin_best[theirs]:14.1f} {air[ours] / pin_best[theirs]:6.2f}   {theirs}")
    for section, calls in core_best.items():
        print(f"\n{section}:")
        for call, ns in calls.items():
            print(f"  {call:<32} {ns:9.1f}")
        if "central differences of rnea" in calls:
            print(f"  analytic vs central differences: RNEA {calls['central differences of rnea'] / calls['rnea_derivatives']:.1f}× faster, "
                  f"ABA {calls['central differences of aba'] / calls['aba_derivatives']:.1f}× faster")
    for model_name in {s.split(", ")[0] for s in core_best}:
        wet = [s for s in core_best if s.startswith(model_name) and "water" in s]
        dry = [s for s in core_best if s.startswith(model_name) and s.endswith("air")]
        if wet and dry:
            w, d = core_best[wet[0]], core_best[dry[0]]
            print(f"\nwater / air, {model_name}: " + ", ".join(f"{c} {w[c] / d[c]:.2f}" for c in ("rnea_derivatives", "aba_derivatives") if c in w and c in d))
    python_side(robot, model)


if __name__ == "__main__":
    main()
