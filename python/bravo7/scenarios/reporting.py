"""The scenarios' written output: the CSV time series, summary.md, and the progress bar."""

from __future__ import annotations

import os
import pathlib
import sys
from typing import Optional, Sequence

import numpy as np

from .. import Robot, Simulation
from .common import Report, Settings, Timing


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


def run_times(reports: Sequence[Report], total: Optional[Timing] = None) -> list[str]:
    """summary.md's last section: each scenario's wall and CPU time (those ``run_all`` measured), the
    whole run's (``total``), and the load the machine was under (none when no report is timed)."""
    timed = [r for r in reports if r.timing is not None]
    if not timed:
        return []
    lines = [
        "## Run times",
        "",
        "| scenario | ran | wall [s] | CPU, its process [s] | CPU, worker processes [s] |",
        "|---|---|---|---|---|",
    ]
    for r in timed:
        assert r.timing is not None
        ran = "two at a time" if r.timing.beside else "alone"
        lines.append(f"| {r.title} | {ran} | {r.timing.wall:.1f} | {r.timing.cpu:.1f} | {r.timing.workers_cpu:.1f} |")
    if total is not None:
        lines.append(f"| all (the run itself) | | {total.wall:.1f} | {total.cpu:.1f} | {total.workers_cpu:.1f} |")
    try:
        load = f"the load average was {os.getloadavg()[0]:.1f} at the end, on {os.cpu_count()} cores"
    except (AttributeError, OSError):  # not on Unix
        load = "the load average is unknown here"
    lines += [
        "",
        "Scenarios that ran two at a time overlap: their wall times add up to more than the run's. A scenario "
        "run in a worker process has its CPU time in the 'its process' column; the run's own worker column "
        "holds all its worker processes' CPU time (those scenarios' with the processes' start-up, and the "
        f"Monte Carlo's arms). Other jobs on the cores lengthen wall time most, CPU time less ({load}).",
        "",
    ]
    return lines


def write_summary(out_dir: pathlib.Path, settings: Settings, reports: Sequence[Report], seconds: float, total: Optional[Timing] = None) -> pathlib.Path:
    """``summary.md``: the settings, each scenario's numbers, and its figures linked; then the run
    times (:func:`run_times`; ``total``: the whole run's)."""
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
    text += run_times(reports, total)
    path = out / "summary.md"
    path.write_text("\n".join(text))
    return path
