"""Scenario 1: the thesis's simulations 1-3 (section 7.3: constant torque tau_d = G(q_d), initial
states q_d, q_d + 0.5 on joints 2 and 5, and "laying down sideways"), with the thesis's own model and
conventions (Appendix D's potential has the opposite sign of the physical one, which is the physical
model with gravity reversed), with the thesis's model and the physical sign, and with the physical
model (default ``bravo7``) in air and in the chosen medium."""

from __future__ import annotations

import pathlib
from typing import Optional

import numpy as np

from .. import ConstantTorque, Robot, Simulation
from .common import Q_D, THESIS_INITIAL_STATES, Report, Settings, _physical, _run_to_divergence, _wrap, model_to_thesis, thesis_to_model
from .plotting import _begin, _legend, _save, animate, plot_joints
from .reporting import write_csv

THESIS_HORIZON = 10.0
"""s. The thesis does not state it; Simulink's default stop time is 10 s."""


def _outside_limits(robot: Robot, q: np.ndarray) -> Optional[str]:
    for i, (x, lo, hi) in enumerate(zip(q, robot.lower, robot.upper)):
        if x < lo or x > hi:
            return f"joint {i + 1} starts at {x:.3f} rad, outside its range [{lo:.3f}, {hi:.3f}]"
    return None


def thesis_open_loop(out_dir: pathlib.Path, settings: Settings) -> Report:
    """The thesis's simulations 1-3 under constant torque: four variants of the model."""
    plt, out = _begin(out_dir)
    horizon = settings.horizon(THESIS_HORIZON)
    conventions = Robot.thesis()
    conventions.set_medium("air", gravity=[0.0, 0.0, 9.81])
    # (label, robot, joint limits): the thesis had no limits; the real arm has end stops.
    variants = [
        ("thesis model, thesis conventions", conventions, "ignore"),
        ("thesis model, physical sign", Robot.thesis(), "ignore"),
        (f"{settings.model} in air", _physical(settings, "air"), "hard_stop"),
        (f"{settings.model} in {settings.medium.replace('_', ' ')}", _physical(settings, settings.medium), "hard_stop"),
    ]
    runs: list[tuple[str, Simulation]] = []
    tau_thesis = conventions.gravity_torque(Q_D)
    lines = [
        f"Constant torque τ_d = G(q_d) of each variant's own model (in its medium), held for {horizon:g} s "
        "(the thesis gives no horizon; Simulink's default stop time is 10 s), no saturation. "
        "`thesis conventions` is the thesis's own equation of motion: Appendix D's potential is minus the "
        "physical one, which is the physical model with gravity reversed. The thesis's model runs without "
        "joint limits, as in the thesis; the physical model has its end stops (hard stops), except where a "
        "start lies outside them. Angles are plotted in the thesis's variables, so all four share axes, and unwrapped in every "
        "panel: a joint that spins climbs by its total turn instead of jumping between ±π.",
        "",
        "τ_d of the thesis's model in its conventions, N·mm: ["
        + ", ".join(f"{1000 * x:.1f}" for x in tau_thesis)
        + "] (eq. 7.14: [0, −6132.9, −6026.4, −45.8, 1271.9, 0]).",
        "",
        "| simulation | variant | leaves its start by 0.1 rad at | largest deviation from q_d (rad, wrapped) | periods × joints on an end stop | note |",
        "|---|---|---|---|---|---|",
    ]
    figures = []
    gif_source = None
    for sim_name, q_thesis in THESIS_INITIAL_STATES.items():
        fig, axes = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
        for ax, (label, robot, limits) in zip(axes.ravel(), variants):
            q0 = thesis_to_model(robot, q_thesis)
            tau = robot.gravity_torque(thesis_to_model(robot, Q_D))
            note = ""
            outside = _outside_limits(robot, q0) if limits == "hard_stop" else None
            if outside:
                limits, note = "ignore", f"limits ignored: {outside}"
            sim, diverged = _run_to_divergence(
                robot, q0, np.zeros(6), horizon, controller=ConstantTorque(tau), joint_limits=limits, saturate=False, **settings.sim_options()
            )
            if diverged is not None or sim is None:
                lines.append(f"| {sim_name} | {label} | — | — | — | {diverged} |")
                if sim is None:
                    ax.set_title(f"{label}: {diverged}", fontsize=7)
                else:
                    # Drawn up to the divergence, and marked there (the record stops at the last good sample).
                    title = f"{label} (diverged after t = {sim.t[-1]:.3f} s)"
                    plot_joints(ax, sim.t, model_to_thesis(robot, sim.q), title)
                    ax.axvline(sim.t[-1], color="k", linestyle=":", linewidth=1)
                continue
            runs.append((f"{sim_name}, {label}", sim))
            q_plot = model_to_thesis(robot, sim.q)
            deviation = np.abs(_wrap(q_plot - Q_D)).max(axis=1)
            from_start = np.abs(_wrap(q_plot - q_plot[0])).max(axis=1)
            away = np.nonzero(from_start > 0.1)[0]
            leaves = f"{sim.t[away[0]]:.3f} s" if len(away) else f"never (max {from_start.max():.2e} rad)"
            lines.append(f"| {sim_name} | {label} | {leaves} | {deviation.max():.3f} | {sim.limit_stops} | {note} |")
            plot_joints(ax, sim.t, q_plot, label + (" (limits ignored)" if note else ""))
            if sim_name == "sim3" and label == variants[-1][0]:
                gif_source = (robot, sim)
        _legend(axes[0, 0], fontsize=7, ncol=3)
        # One rule for every panel: unwrapped angles, so a joint that spins climbs (its total turn)
        # instead of jumping between ±π; an end stop shows as a flat line.
        fig.suptitle(
            f"Simulation {sim_name[-1]} (thesis section 7.3): joint angles under constant torque\n"
            "in the thesis's variables, every panel unwrapped (a spinning joint climbs: its total turn in rad, not reduced to ±π)",
            fontsize=10,
        )
        figure = _save(fig, out / f"{sim_name}_joint_angles.png")
        figures.append(figure)
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    files = [csv, *figures]
    if gif_source is not None:
        gif = out / "sim3_animation.gif"
        animate(gif_source[0], gif_source[1].q, gif, f"simulation 3 under constant torque, {settings.model} in {settings.medium.replace('_', ' ')}", 12 if settings.quick else 40, t=gif_source[1].t)
        files.append(gif)
    lines += [
        "",
        "Reading the table: in the thesis's own conventions q_d is a hanging pose, so simulation 1 holds "
        "and the others swing about it without settling (nothing dissipates). With the physical sign q_d "
        "is the arm upright, an unstable equilibrium: simulation 1 holds only until rounding has grown, "
        "and simulations 2 and 3 fall. Without end stops a constant torque on a joint that turns freely "
        "does work without bound, so joints spin up (a divergence is reported, not hidden); with the end "
        "stops the physical arm falls onto them, and in water buoyancy and drag slow the fall.",
    ]
    return Report("1_thesis_open_loop", "1. The thesis's simulations 1–3 (open loop)", lines, files)
