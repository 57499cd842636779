"""Scenario 5: a million random configurations within the limits through batch FK and Jacobians:
the jaw tip's reachable region in side and top views, coloured by manipulability."""

from __future__ import annotations

import pathlib
import time

import numpy as np

from .. import Robot
from .common import Report, Settings
from .plotting import _begin, _save, animate

PLOTTED = 200_000
"""Samples the figure's hexagons are binned from (a seeded random subset; the table uses all)."""


def workspace(out_dir: pathlib.Path, settings: Settings) -> Report:
    """A million configurations through batch FK and Jacobians: reach and manipulability."""
    plt, out = _begin(out_dir)
    robot = Robot.preset(settings.model)
    count = 20_000 if settings.quick else 1_000_000
    rng = np.random.default_rng(2026)
    lo = np.where(np.isfinite(robot.lower), robot.lower, -np.pi)
    hi = np.where(np.isfinite(robot.upper), robot.upper, np.pi)
    q = rng.uniform(lo, hi, (count, robot.dof))
    # Timed twice: the first call also pays the page faults of its fresh output (128 MB for 1M poses).
    fk_times, jac_times = [], []
    for _ in range(2):
        start = time.perf_counter()
        poses = robot.fk(q)
        fk_times.append(time.perf_counter() - start)
        start = time.perf_counter()
        jac = robot.jacobian(q)
        jac_times.append(time.perf_counter() - start)
        tip = poses[:, :3, 3].copy()
        del poses
    fk_time, jac_time = fk_times[1], jac_times[1]
    # Yoshikawa's manipulability sqrt(det(J Jᵀ)) = |det J| for the square 6 × 6 Jacobian (m, rad).
    w = np.abs(np.linalg.det(jac))
    reach = np.linalg.norm(tip, axis=1)
    lines = [
        f"`{settings.model}`: {count:,} seeded random configurations within the joint limits "
        f"(continuous joints over (−π, π]).",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| batch FK, one call (`robot.fk`) | {count / fk_time / 1e6:.2f} M configurations/s ({1e9 * fk_time / count:.0f} ns each; "
        f"first call {1e9 * fk_times[0] / count:.0f} ns with its output's page faults) |",
        f"| batch Jacobians (`robot.jacobian`) | {count / jac_time / 1e6:.2f} M configurations/s ({1e9 * jac_time / count:.0f} ns each; "
        f"first call {1e9 * jac_times[0] / count:.0f} ns; {288 * count / 1e6:.0f} MB of output: memory-bound at this size) |",
        f"| farthest jaw tip from the base origin | {reach.max():.3f} m |",
        f"| jaw-tip height range | {tip[:, 2].min():.3f} to {tip[:, 2].max():.3f} m |",
        f"| manipulability |det J|: median, 99th percentile | {np.median(w):.2e}, {np.percentile(w, 99):.2e} |",
        f"| near-singular (|det J| < 1e-4) | {100 * np.mean(w < 1e-4):.2f} % |",
        "",
        f"The figure bins {min(count, PLOTTED):,} of the samples (seeded, at random); the table is of all {count:,}.",
    ]
    # The figure bins a seeded random subset: matplotlib's hexbin with C loops over the points in
    # Python (2 × 1M appends, a third of the scenario's time); with 200,000 the median drawn
    # hexagon's mean is still of ~30 samples. The table above is of all of them. Its own generator:
    # `rng` goes on to pick the CSV's rows and the sweep, which stay as they were.
    shown = np.random.default_rng([2026, 5]).choice(count, size=min(count, PLOTTED), replace=False)
    fig, (side, top) = plt.subplots(1, 2, figsize=(11, 5))
    for ax, (a, b), name in ((side, (0, 2), "side view (x-z, m)"), (top, (0, 1), "top view (x-y, m)")):
        hb = ax.hexbin(tip[shown, a], tip[shown, b], C=w[shown], reduce_C_function=np.mean, gridsize=70, cmap="viridis")
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("z (m)" if b == 2 else "y (m)")
        fig.colorbar(hb, ax=ax, label="manipulability: mean |det J| per cell (m³)")
    fig.suptitle(f"Reachable jaw-tip positions of {settings.model}, coloured by manipulability ({len(shown):,} of the samples)")
    figure = _save(fig, out / "workspace.png")
    csv = out / "samples.csv"
    keep = rng.choice(count, size=min(count, 10_000), replace=False)
    with open(csv, "w") as f:
        f.write(f"# 10,000 of the {count:,} samples: joint angles (rad), jaw tip (m), |det J}}\n")
        # |det J| of the [linear; angular] Jacobian: three rows in m, three dimensionless.
        f.write(",".join([f"q{i + 1} [rad]" for i in range(robot.dof)] + ["x [m]", "y [m]", "z [m]", "manipulability [m^3]"]) + "\n")
        np.savetxt(f, np.column_stack([q[keep], tip[keep], w[keep]]), delimiter=",", fmt="%.9g")
    # The animation: the arm sweeping through five of the samples (four legs), joint-space straight lines.
    sweep = np.vstack([np.linspace(q[k], q[k + 1], 30) for k in range(4)])
    gif = out / "sweep.gif"
    animate(robot, sweep, gif, f"{settings.model} sweeping through five of the sampled poses (straight lines in joint space)", 12 if settings.quick else 40)
    return Report("5_workspace", "5. The workspace", lines, [csv, figure, gif])
