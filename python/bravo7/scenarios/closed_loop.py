"""Scenario 2: the thesis's initial states under PD + gravity/buoyancy compensation and under
computed torque: settling time, overshoot, steady-state error, peak torque against the limits."""

from __future__ import annotations

import pathlib

import numpy as np

from .. import ComputedTorque, PDGravity
from .common import (
    CT_KD,
    CT_KP,
    Q_D,
    THESIS_INITIAL_STATES,
    Report,
    Settings,
    _joint_error,
    _metrics,
    _physical,
    _run,
    thesis_to_model,
)
from .plotting import _begin, _legend, _save, animate
from .reporting import _list, write_csv

STARTS = {"sim1": "start at q_d", "sim2": "q_d + 0.5 rad on joints 2 and 5", "sim3": "laid down sideways"}
"""The thesis's three initial states (section 7.3), as the legends name them."""
PD_KP = np.array([200.0, 200.0, 100.0, 20.0, 20.0, 2.0])
"""N·m/rad. Stiff enough to settle in seconds, soft enough for RK4 at 1 kHz on the light wrist."""
PD_KD = np.array([30.0, 30.0, 15.0, 2.0, 2.0, 0.1])
"""N·m·s/rad."""


def closed_loop(out_dir: pathlib.Path, settings: Settings) -> Report:
    """Simulations 1-3's initial states under PD + gravity compensation and computed torque."""
    plt, out = _begin(out_dir)
    robot = _physical(settings, settings.medium)
    q_goal = thesis_to_model(robot, Q_D)
    horizon = settings.horizon(5.0)
    laws = [
        ("PD + gravity/buoyancy compensation", lambda: PDGravity(PD_KP, PD_KD, q_goal)),
        ("computed torque", lambda: ComputedTorque(CT_KP, CT_KD, q_goal)),
    ]
    lines = [
        f"`{settings.model}` in {settings.medium}, goal q_d (the thesis's zero configuration), {horizon:g} s, "
        f"{settings.integrator_for(robot)} at {1 / settings.dt:g} Hz, torques saturated at the effort limits "
        f"{_list(robot.effort_limit)} N·m; joint limits ignored (simulation 2 starts beyond joint 2's range). "
        f"PD gains kp = {_list(PD_KP)} N·m/rad, kd = {_list(PD_KD)} N·m·s/rad; computed torque kp = {CT_KP:g} /s², "
        f"kd = {CT_KD:g} /s. Settling: the last time the largest joint error leaves max(2 % of the initial, 1 mrad). "
        "Torques are the applied ones, after saturation: a ratio of 1.00 means the command was clipped "
        "(the saturated periods say how often).",
        "",
        "| law | start | settling time (s) | overshoot (%) | steady-state error (rad) | peak applied torque / limit (joint) | saturated periods |",
        "|---|---|---|---|---|---|---|",
    ]
    runs = []
    gif_sim = None
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    for row, (law_name, make) in enumerate(laws):
        for sim_name, q_thesis in THESIS_INITIAL_STATES.items():
            q0 = thesis_to_model(robot, q_thesis)
            sim, diverged = _run(robot, q0, np.zeros(6), horizon, controller=make(), joint_limits="ignore", **settings.sim_options())
            if sim is None:
                lines.append(f"| {law_name} | {sim_name} | diverged: {diverged} | | | | |")
                continue
            runs.append((f"{law_name}, {sim_name}", sim))
            m = _metrics(robot, sim, q_goal, tail=min(0.5, horizon / 4))
            settled = "not settled" if m["settling"] is None else f"{m['settling']:.2f}"
            lines.append(
                f"| {law_name} | {sim_name} | {settled} | {m['overshoot']:.1f} | {m['steady']:.2e} | "
                f"{m['peak']:.2f} ({m['peak_joint']}) | {m['saturated']} |"
            )
            err = np.abs(_joint_error(robot, sim.q, q_goal)).max(axis=1)
            label = f"{sim_name}: {STARTS[sim_name]}"
            axes[row, 0].semilogy(sim.t, np.maximum(err, 1e-16), label=label)
            axes[row, 1].plot(sim.t, (np.abs(sim.tau) / robot.effort_limit).max(axis=1), label=label)
            if law_name == "computed torque" and sim_name == "sim3":
                gif_sim = sim
        axes[row, 0].set_title(f"{law_name}: largest joint error (rad)", fontsize=9)
        axes[row, 1].set_title(f"{law_name}: largest |τ| / effort limit", fontsize=9)
        axes[row, 0].set_ylabel("max over joints |q − q_d| (rad)")
        axes[row, 1].set_ylabel("max over joints |τ| / limit")
        axes[row, 1].axhline(1.0, color="k", lw=0.8, ls="--", label="effort limit (saturation)")
        for ax in axes[row]:
            ax.grid(alpha=0.3)
            _legend(ax, fontsize=7)
            ax.set_xlabel("t (s)")
    fig.suptitle(
        f"Closed loop to q_d from the thesis's three starts ({settings.model} in {settings.medium.replace('_', ' ')}; "
        "errors below 1e-16 rad drawn at 1e-16)",
        fontsize=10,
    )
    figure = _save(fig, out / "errors_and_torques.png")
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    files = [csv, figure]
    if gif_sim is not None:
        gif = out / "computed_torque_sim3.gif"
        animate(robot, gif_sim.q, gif, f"computed torque from simulation 3's start to q_d ({settings.model} in {settings.medium.replace('_', ' ')})", 12 if settings.quick else 40, t=gif_sim.t)
        files.append(gif)
    return Report("2_closed_loop", "2. Closed loop from the same initial states", lines, files)
