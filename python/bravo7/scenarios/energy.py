"""Scenario 3: free motion (zero torque, no friction or drag) for 10 s from a non-trivial state:
energy drift per integrator and step; then with drag on, energy may only decrease."""

from __future__ import annotations

import math
import pathlib
from typing import Optional, Sequence

import numpy as np

from .. import Robot, Simulation
from .common import Report, Settings, _run, thesis_to_model
from .plotting import _begin, _legend, _save, animate
from .reporting import write_csv


def semi_implicit_outcome(runs: Sequence[tuple[str, Simulation]]) -> str:
    kept = [label for label, _ in runs if label.startswith("semi_implicit_euler")]
    if not kept:
        return "it diverged at every step size tried"
    return "it ran at " + ", ".join(label.split(", ")[1] for label in kept) + " (see its drift above)"


def energy(out_dir: pathlib.Path, settings: Settings) -> Report:
    """Energy drift of free motion per integrator and step; with drag, energy only decreases."""
    plt, out = _begin(out_dir)
    robot = Robot.preset(settings.model)
    robot.set_medium("air")
    robot.set_friction_enabled(False)
    q0 = thesis_to_model(robot, np.array([0.3, 1.2, 0.5, 0.4, 1.0, 0.2]))
    v0 = np.array([0.5, -0.3, 0.4, 0.8, -0.6, 1.0])
    horizon = settings.horizon(10.0)
    cases: list[tuple[str, float, Optional[float]]] = [("rk4", dt, None) for dt in (4e-3, 2e-3, 1e-3)]
    cases += [("semi_implicit_euler", dt, None) for dt in (1e-3, 5e-4, 2.5e-4)]
    cases += [("dormand_prince", 1e-3, tol) for tol in (1e-6, 1e-9)]
    lines = [
        f"`{settings.model}` in air without friction, zero torque, joint limits ignored, {horizon:g} s from "
        f"q = {np.round(q0, 3).tolist()} rad, q̇ = {v0.tolist()} rad/s. Relative drift = max |E(t) − E(0)| "
        "divided by the largest kinetic energy of the run; order = log2 of the drift ratio when dt halves.",
        "",
        "| integrator | dt or tolerance | relative drift | order | dynamics evaluations |",
        "|---|---|---|---|---|",
    ]
    runs = []
    fig, (ax_free, ax_drag) = plt.subplots(1, 2, figsize=(11, 4))
    previous: dict[str, float] = {}
    orders: dict[str, list[float]] = {}
    for integrator, dt, tol in cases:
        kwargs = dict(dt=dt, integrator=integrator, joint_limits="ignore", saturate=False, energy=True)
        if tol is not None:
            kwargs.update(rtol=tol, atol=tol)
        sim, diverged = _run(robot, q0, v0, horizon, **kwargs)
        label = f"{integrator}, " + (f"rtol = atol = {tol:g}" if tol is not None else f"dt = {dt:g} s")
        step = f"{tol:g}" if tol is not None else f"{dt:g} s"
        if sim is None:
            lines.append(f"| {integrator} | {step} | diverged: {diverged} | | |")
            previous.pop(integrator, None)
            continue
        runs.append((label, sim))
        kinetic, _ = robot.energy(sim.q, sim.qd)
        drift = float(np.abs(sim.energy - sim.energy[0]).max() / kinetic.max())
        order = ""
        if tol is None and integrator in previous and drift > 0:
            orders.setdefault(integrator, []).append(math.log2(previous[integrator] / drift))
            order = f"{orders[integrator][-1]:.2f}"
        previous[integrator] = drift
        lines.append(f"| {integrator} | {step} | {drift:.3e} | {order} | {sim.evaluations} |")
        ax_free.semilogy(sim.t, np.maximum(np.abs(sim.energy - sim.energy[0]), 1e-16), label=label, lw=1)
    # Drag on: fresh water (or the chosen medium), still water, RK4 at 1 kHz.
    wet = Robot.preset(settings.model)
    wet.set_medium(settings.medium if settings.medium != "air" else "fresh_water")
    wet.set_friction_enabled(False)
    sim, diverged = _run(wet, q0, v0, horizon, dt=1e-3, integrator="rk4", joint_limits="ignore", saturate=False, energy=True)
    lines.append("")
    if sim is None:
        lines.append(f"With drag: diverged ({diverged}).")
    else:
        runs.append(("rk4 1 ms, with drag", sim))
        rises = np.diff(sim.energy)
        monotone = rises.max() <= 1e-9 * max(1.0, np.abs(sim.energy).max())
        verdict = "energy only decreases" if monotone else "energy ROSE: the drag model or the integration is wrong"
        lines.append(
            f"With drag ({wet.medium['density']:g} kg/m³, still water, RK4 at 1 kHz): energy fell from "
            f"{sim.energy[0]:.4f} J to {sim.energy[-1]:.4f} J; the largest change between samples is "
            f"{rises.max():+.2e} J: {verdict}."
        )
        ax_drag.plot(sim.t, sim.energy - sim.energy[0])
    rk4_orders = orders.get("rk4", [])
    lines += [
        "",
        "RK4: the drift falls by 2^"
        + ", 2^".join(f"{o:.2f}" for o in rk4_orders)
        + " per halving of dt here (order 4 is the limit as dt → 0; this is 10 s of chaotic motion, and "
        "the test suite measures 3.9–4.1 on 4 s). The adaptive Dormand–Prince steps are capped by the 1 ms "
        "control period, so they cost at least 7 evaluations per period. Semi-implicit Euler in (q, q̇) is "
        "symplectic only where the mass matrix is constant: near a stable posture (small oscillations, "
        "the test suite) its energy error stays bounded and first order, but in this fast motion through "
        "configuration-dependent inertia and the light wrist's gyroscopic coupling it is explicit Euler on "
        f"the velocity-dependent forces, and {semi_implicit_outcome(runs)}.",
    ]
    ax_free.set_title("free motion in air: energy error |E(t) − E(0)| per integrator", fontsize=9)
    ax_drag.set_title(f"with drag ({wet.medium['density']:g} kg/m³, still water, RK4 1 kHz): E(t) − E(0)", fontsize=9)
    ax_free.set_ylabel("|E(t) − E(0)| (J)")
    ax_drag.set_ylabel("E(t) − E(0) (J): the work drag took")
    for ax in (ax_free, ax_drag):
        ax.grid(alpha=0.3)
        ax.set_xlabel("t (s)")
    _legend(ax_free, fontsize=6)
    fig.suptitle(f"Energy of {settings.model} under zero torque, no friction (kinetic + potential, J)", fontsize=10)
    figure = _save(fig, out / "energy.png")
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    files = [csv, figure]
    free = [sim for label, sim in runs if label == "rk4, dt = 0.001 s"]
    if free:
        gif = out / "free_motion.gif"
        animate(robot, free[0].q, gif, f"free motion of {settings.model} in air: zero torque, RK4 at 1 kHz", 12 if settings.quick else 40, t=free[0].t)
        files.append(gif)
    return Report("3_energy", "3. Energy-based validation", lines, files)
