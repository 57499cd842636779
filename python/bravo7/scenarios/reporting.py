"""The scenarios' written output: the CSV time series, summary.md, and the progress bar."""

from __future__ import annotations

import pathlib
import sys
from typing import Sequence

import numpy as np

from .. import Robot, Simulation
from .common import Report, Settings


def write_csv(path: pathlib.Path, runs: Sequence[tuple[str, Simulation]], dof: int = 6, every: float = 0.01) -> None:
    """One CSV for a scenario: a ``run`` column (labels in the header), t, q, qd, tau and — when any
    run recorded it — energy, units in the column names; about one row per ``every`` seconds (every
    k-th sample, k stated per run in the header)."""
    header = []
    columns = ["run", "t [s]"] + [f"q{i + 1} [rad]" for i in range(dof)] + [f"qd{i + 1} [rad/s]" for i in range(dof)]
    columns += [f"tau{i + 1} [N*m]" for i in range(dof)]
    with_energy = any(len(sim.energy) == len(sim.t) for _, sim in runs)
    if with_energy:
        columns.append("energy [J]")
    blocks = []
    for k, (_, sim) in enumerate(runs):
        step = sim.t[1] - sim.t[0] if len(sim.t) > 1 else every
        stride = max(1, int(np.floor(every / step + 1e-9)))
        header.append(f"run {k}: {runs[k][0]} (every {stride}th sample: one row per {stride * step:g} s)")
        parts = [np.full(len(sim.t), k), sim.t, sim.q, sim.qd, sim.tau]
        if with_energy:
            # A run that did not record energy among runs that did: NaN, said in the header.
            energy = sim.energy if len(sim.energy) == len(sim.t) else np.full(len(sim.t), np.nan)
            if len(sim.energy) != len(sim.t):
                header[-1] += "; no energy recorded (NaN)"
            parts.append(energy)
        blocks.append(np.column_stack(parts)[::stride])
    data = np.vstack(blocks) if blocks else np.zeros((0, len(columns)))
    with open(path, "w") as f:
        for line in header:
            f.write(f"# {line}\n")
        f.write(",".join(columns) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.9g")


def _list(values) -> str:
    return "[" + ", ".join(f"{float(v):g}" for v in values) + "]"


def _progress(done: int, total: int, label: str, elapsed: float, stream=sys.stderr) -> None:
    width = 30
    filled = int(width * done / total)
    stream.write(f"\r[{'#' * filled}{'-' * (width - filled)}] {done}/{total} {label:<24} {elapsed:6.1f} s")
    if done == total:
        stream.write("\n")
    stream.flush()


def write_summary(out_dir: pathlib.Path, settings: Settings, reports: Sequence[Report], seconds: float) -> pathlib.Path:
    """``summary.md``: the settings, each scenario's numbers, and its figures linked."""
    out = pathlib.Path(out_dir)
    text = [
        "# bravo7 scenarios",
        "",
        f"Model `{settings.model}`, medium `{settings.medium}`, integrator `{settings.integrator_for(Robot.preset(settings.model))}`, "
        f"dt = {settings.dt:g} s{' (quick run)' if settings.quick else ''}; {seconds:.1f} s in all.",
        "",
    ]
    if any("diverged" in line for r in reports for line in r.lines) and settings.integrator != "implicit_euler":
        friction = Robot.preset(settings.model).friction
        if friction["enabled"] and (np.any(friction["coulomb"] > 0) or np.any(friction["viscous"] > 0)):
            text += [
                f"Note: `{settings.model}` has actuator friction (smooth Coulomb and viscous) that is stiff for "
                f"explicit integrators at this step; runs that diverge below are that. Rerun with "
                f"`--integrator implicit_euler` (implicit in the friction).",
                "",
            ]
    for r in reports:
        text += [f"## {r.title}", "", *r.lines, ""]
        for f in r.files:
            rel = f.relative_to(out).as_posix()
            if f.suffix in (".png", ".gif"):
                text.append(f"![{f.stem}]({rel})")
            else:
                text.append(f"- data: [{rel}]({rel})")
        text.append("")
    path = out / "summary.md"
    path.write_text("\n".join(text))
    return path
