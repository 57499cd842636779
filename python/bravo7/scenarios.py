"""The scenarios: the thesis's open-loop simulations and the studies its future work asked for.

Each scenario is a function ``name(out_dir, settings) -> Report`` that writes, into its own folder,
a CSV time series, PNG plots, a GIF of the arm (drawn from the FK of every frame), and returns the
key numbers for ``summary.md``. ``run_all`` runs the five and writes the summary; the ``bravo7``
command exposes each as a subcommand and all of them as ``bravo7 scenarios --out DIR``.

1. ``thesis_open_loop``: the thesis's simulations 1-3 (section 7.3: constant torque tau_d = G(q_d),
   initial states q_d, q_d + 0.5 on joints 2 and 5, and "laying down sideways"), with the thesis's
   own model and conventions (Appendix D's potential has the opposite sign of the physical one,
   which is the physical model with gravity reversed), with the thesis's model and the physical
   sign, and with the physical model (default ``bravo7``) in air and in the chosen medium.
2. ``closed_loop``: the same initial states under PD + gravity/buoyancy compensation and under
   computed torque: settling time, overshoot, steady-state error, peak torque against the limits.
3. ``energy``: free motion (zero torque, no friction or drag) for 10 s from a non-trivial state:
   energy drift per integrator and step; then with drag on, energy may only decrease.
4. ``smolt_tank``: in fresh water, the jaw tip on a straight line from a stowed pose down to a
   point near the tank floor, a grasp (0.5 kg dead smolt), and back, under computed torque.
5. ``workspace``: a million random configurations within the limits through batch FK and
   Jacobians: the jaw tip's reachable region in side and top views, coloured by manipulability.

Needs matplotlib (``pip install "bravo7[plots]"``). All units SI; joint angles in the plots of
scenario 1 are in the thesis's variables so that the four variants share axes.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib
import sys
import time
from typing import Any, Callable, Optional, Sequence

import numpy as np

from . import ComputedTorque, ConstantTorque, DivergenceError, PDGravity, Robot, Simulation, TrajectoryError

Q_D = np.array([0.0, math.pi / 2, 0.0, 0.0, math.pi / 2, 0.0])
"""The thesis's zero configuration (eq. 7.11), in its variables."""

THESIS_INITIAL_STATES = {
    "sim1": Q_D.copy(),  # eq. 7.15
    "sim2": Q_D + np.array([0.0, 0.5, 0.0, 0.0, 0.5, 0.0]),  # eq. 7.17
    "sim3": np.array([0.0, math.pi / 2, 0.0, math.pi / 2, math.pi / 2, math.pi / 2]),  # eq. 7.19
}
THESIS_HORIZON = 10.0
"""s. The thesis does not state it; Simulink's default stop time is 10 s."""

PD_KP = np.array([200.0, 200.0, 100.0, 20.0, 20.0, 2.0])
"""N·m/rad. Stiff enough to settle in seconds, soft enough for RK4 at 1 kHz on the light wrist."""
PD_KD = np.array([30.0, 30.0, 15.0, 2.0, 2.0, 0.1])
"""N·m·s/rad."""
CT_KP, CT_KD = 100.0, 20.0
"""Computed torque: 1/s², 1/s — every joint's error obeys e'' + 20 e' + 100 e = 0 (critically
damped at 10 rad/s)."""

STOWED_Q = np.array([-2.682, 2.404, 2.294, 2.862, 1.642, 2.972])
"""``bravo7`` variables: folded, jaws pointing down (16° from vertical), the jaw tip 0.47 m from the
base axis at the base's height. Chosen from seeded random configurations for a vertical line down
that keeps every joint within its limits and under its speed limit."""
TANK_DEPTH = 0.40
"""m. The pick-up point lies this far below the stowed jaw tip (near the floor of the tank)."""
SMOLT_MASS = 0.5
"""kg, the dead fish after the grasp."""
SMOLT_DENSITY = 1070.0
"""kg/m³. Fish tissue is denser than water (~1050-1100 kg/m³); a dead smolt that has lost its swim
bladder's air sinks, which is why it lies on the floor."""


@dataclasses.dataclass
class Settings:
    """What the command line may override (``--model``, ``--medium``, ``--integrator``, ``--dt``)."""

    model: str = "bravo7"
    medium: str = "fresh_water"
    integrator: str = "rk4"
    dt: float = 1e-3
    quick: bool = False
    """A shortened run (short horizons, few frames, 20,000 workspace samples) for tests."""

    def horizon(self, seconds: float) -> float:
        return min(seconds, 1.0) if self.quick else seconds

    def sim_options(self) -> dict[str, Any]:
        return dict(dt=self.dt, integrator=self.integrator)


@dataclasses.dataclass
class Report:
    """What a scenario returns: a title, markdown lines for the summary, and the files it wrote."""

    name: str
    title: str
    lines: list[str]
    files: list[pathlib.Path]


# ---------------------------------------------------------------------------------------------
# Shared helpers


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:  # pragma: no cover - exercised only without matplotlib
        raise SystemExit('the scenarios draw with matplotlib: pip install "bravo7[plots]"') from e
    return plt


def _bravo7_offsets(physical: Robot) -> np.ndarray:
    """The 2020 table's joint offsets θ (the rows the thesis's Table 6.2 has without them)."""
    table = physical.dh_table
    assert table is not None, "the bravo7 preset is built from a DH table"
    return np.asarray(table["theta"][: physical.dof], float)


def _encoder(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    mapping = robot.encoder_map
    if mapping is None:
        raise ValueError(f"model {robot.name!r} has no encoder map to relate it to the thesis's variables")
    return mapping


def _remap(q: np.ndarray, source: Robot, target: Robot) -> np.ndarray:
    """``source``'s variables (rows of ``q``) as ``target``'s, through the arm's joint readings:
    each model has ``q = sign · reading + offset``."""
    (sign_s, offset_s), (sign_t, offset_t) = _encoder(source), _encoder(target)
    return sign_t * ((np.asarray(q, float) - offset_s) / sign_s) + offset_t


def thesis_to_model(robot: Robot, q_thesis: np.ndarray) -> np.ndarray:
    """The thesis's joint variables as ``robot``'s: the same physical pose.

    The thesis's Table 6.2 is the 2020 table without its joint offsets, so for ``bravo7``
    ``q = q_thesis - theta_offset``; other models go through the arm's joint readings
    (``bravo7``'s encoder map, then ``robot``'s).
    """
    physical = Robot.bravo7()
    q_bravo7 = np.asarray(q_thesis, float) - _bravo7_offsets(physical)
    if robot.name == "bravo7":
        return q_bravo7
    if robot.name == "thesis":
        return np.asarray(q_thesis, float)
    return _remap(q_bravo7, physical, robot)


def model_to_thesis(robot: Robot, q: np.ndarray) -> np.ndarray:
    """Inverse of :func:`thesis_to_model` (rows of ``q``)."""
    physical = Robot.bravo7()
    q = np.asarray(q, float)
    if robot.name == "thesis":
        return q
    if robot.name != "bravo7":
        q = _remap(q, robot, physical)
    return q + _bravo7_offsets(physical)


def write_csv(path: pathlib.Path, runs: Sequence[tuple[str, Simulation]], dof: int = 6, every: float = 0.01) -> None:
    """One CSV for a scenario: a ``run`` column (labels in the header), t, q, qd, tau, energy; about
    one row per ``every`` seconds (every k-th sample, k stated per run in the header)."""
    header = []
    columns = ["run", "t"] + [f"q{i + 1}" for i in range(dof)] + [f"qd{i + 1}" for i in range(dof)]
    columns += [f"tau{i + 1}" for i in range(dof)] + ["energy"]
    blocks = []
    for k, (_, sim) in enumerate(runs):
        energy = sim.energy if len(sim.energy) == len(sim.t) else np.full(len(sim.t), np.nan)
        step = sim.t[1] - sim.t[0] if len(sim.t) > 1 else every
        stride = max(1, int(np.floor(every / step + 1e-9)))
        header.append(f"run {k}: {runs[k][0]} (every {stride}th sample: one row per {stride * step:g} s)")
        block = np.column_stack([np.full(len(sim.t), k), sim.t, sim.q, sim.qd, sim.tau, energy])
        blocks.append(block[::stride])
    data = np.vstack(blocks) if blocks else np.zeros((0, len(columns)))
    with open(path, "w") as f:
        for line in header:
            f.write(f"# {line}\n")
        f.write(",".join(columns) + "\n")
        np.savetxt(f, data, delimiter=",", fmt="%.9g")


def animate(robot: Robot, q: np.ndarray, path: pathlib.Path, title: str, frames: int, line: Optional[np.ndarray] = None) -> None:
    """A GIF of the arm: side (x-z) and top (x-y) views of the frame origins, from ``fk_all``."""
    plt = _pyplot()
    from matplotlib.animation import FuncAnimation, PillowWriter

    picks = np.linspace(0, len(q) - 1, frames).round().astype(int)
    origins = robot.fk_all(q[picks])[:, :, :3, 3]  # (frames, bodies + tool, 3)
    lo, hi = origins.min(axis=(0, 1)) - 0.1, origins.max(axis=(0, 1)) + 0.1
    fig, (side, top) = plt.subplots(1, 2, figsize=(8, 4))
    for ax, (a, b), name in ((side, (0, 2), "side (x-z)"), (top, (0, 1), "top (x-y)")):
        ax.set_xlim(lo[a], hi[a])
        ax.set_ylim(lo[b], hi[b])
        ax.set_aspect("equal")
        ax.set_title(name)
        ax.grid(alpha=0.3)
        if line is not None:
            ax.plot(line[:, a], line[:, b], "--", color="tab:green", lw=1)
    arms = [side.plot([], [], "o-", color="tab:blue", lw=3)[0], top.plot([], [], "o-", color="tab:blue", lw=3)[0]]
    tips = [side.plot([], [], "-", color="tab:orange", lw=1)[0], top.plot([], [], "-", color="tab:orange", lw=1)[0]]
    label = fig.suptitle(title)

    def draw(k: int):
        for artist, trace, (a, b) in zip(arms, tips, ((0, 2), (0, 1))):
            artist.set_data(origins[k, :, a], origins[k, :, b])
            trace.set_data(origins[: k + 1, -1, a], origins[: k + 1, -1, b])
        label.set_text(f"{title}  (frame {k + 1}/{frames})")
        return arms + tips

    FuncAnimation(fig, draw, frames=frames, blit=False).save(path, writer=PillowWriter(fps=12))
    plt.close(fig)


def _begin(out_dir) -> tuple[Any, pathlib.Path]:
    """A scenario's start: pyplot, and its output folder (created)."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return _pyplot(), out


def _save(fig, path: pathlib.Path) -> pathlib.Path:
    """Lays out, writes (PNG, 90 dpi) and closes ``fig``; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    _pyplot().close(fig)
    return path


def _legend(ax, **kwargs) -> None:
    """A legend, when the axes have labelled lines (a run that diverged draws none)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kwargs)


def plot_joints(axes, t: np.ndarray, q: np.ndarray, title: str) -> None:
    for i in range(q.shape[1]):
        axes.plot(t, q[:, i], label=f"q{i + 1}")
    axes.set_title(title, fontsize=9)
    axes.set_xlabel("t (s)")
    axes.set_ylabel("rad")
    axes.grid(alpha=0.3)


def _list(values) -> str:
    return "[" + ", ".join(f"{float(v):g}" for v in values) + "]"


def _run(robot: Robot, q0, qd0, t_end, **kwargs) -> tuple[Optional[Simulation], Optional[str]]:
    """A simulation, or the divergence message (an honest result, reported, not hidden)."""
    try:
        return robot.simulate(q0, qd0, t_end, **kwargs), None
    except DivergenceError as e:
        return None, str(e)


def _physical(settings: Settings, medium: str) -> Robot:
    robot = Robot.preset(settings.model)
    robot.set_medium(medium)
    return robot


# ---------------------------------------------------------------------------------------------
# 1. The thesis's simulations


def _wrap(x: np.ndarray) -> np.ndarray:
    return (x + np.pi) % (2 * np.pi) - np.pi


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
        (f"{settings.model} in {settings.medium}", _physical(settings, settings.medium), "hard_stop"),
    ]
    runs: list[tuple[str, Simulation]] = []
    tau_thesis = conventions.gravity_torque(Q_D)
    lines = [
        f"Constant torque τ_d = G(q_d) of each variant's own model (in its medium), held for {horizon:g} s "
        "(the thesis gives no horizon; Simulink's default stop time is 10 s), no saturation. "
        "`thesis conventions` is the thesis's own equation of motion: Appendix D's potential is minus the "
        "physical one, which is the physical model with gravity reversed. The thesis's model runs without "
        "joint limits, as in the thesis; the physical model has its end stops (hard stops), except where a "
        "start lies outside them. Angles are plotted in the thesis's variables, so all four share axes.",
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
            sim, diverged = _run(
                robot, q0, np.zeros(6), horizon, controller=ConstantTorque(tau), joint_limits=limits, saturate=False, **settings.sim_options()
            )
            if sim is None:
                lines.append(f"| {sim_name} | {label} | — | — | — | {diverged} |")
                ax.set_title(f"{label}: {diverged}", fontsize=7)
                continue
            runs.append((f"{sim_name}, {label}", sim))
            q_plot = model_to_thesis(robot, sim.q)
            deviation = np.abs(_wrap(q_plot - Q_D)).max(axis=1)
            from_start = np.abs(_wrap(q_plot - q_plot[0])).max(axis=1)
            away = np.nonzero(from_start > 0.1)[0]
            leaves = f"{sim.t[away[0]]:.3f} s" if len(away) else f"never (max {from_start.max():.2e} rad)"
            lines.append(f"| {sim_name} | {label} | {leaves} | {deviation.max():.3f} | {sim.limit_stops} | {note} |")
            plot_joints(ax, sim.t, q_plot, label + (" (limits ignored)" if note else ""))
            if sim_name == "sim3" and label.endswith(settings.medium):
                gif_source = (robot, sim)
        _legend(axes[0, 0], fontsize=7, ncol=3)
        fig.suptitle(f"Simulation {sim_name[-1]} (thesis section 7.3): joint angles under constant torque")
        figure = _save(fig, out / f"{sim_name}_joint_angles.png")
        figures.append(figure)
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    files = [csv, *figures]
    if gif_source is not None:
        gif = out / "sim3_animation.gif"
        animate(gif_source[0], gif_source[1].q, gif, f"simulation 3, {settings.model} in {settings.medium}", 12 if settings.quick else 40)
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


# ---------------------------------------------------------------------------------------------
# 2. Closed loop


def _joint_error(robot: Robot, q: np.ndarray, q_goal: np.ndarray) -> np.ndarray:
    """``q − q_goal``, wrapped to [−π, π) on continuous joints (as the controllers wrap theirs)."""
    e = np.asarray(q, float) - q_goal
    continuous = np.array(robot.continuous, bool)
    e[..., continuous] = _wrap(e[..., continuous])
    return e


def _metrics(robot: Robot, sim: Simulation, q_goal: np.ndarray, tail: float) -> dict[str, Any]:
    e = _joint_error(robot, sim.q, q_goal)
    e0 = np.abs(e[0])
    band = max(0.02 * e0.max(), 1e-3)
    outside = np.nonzero(np.abs(e).max(axis=1) > band)[0]
    if len(outside) == 0:
        settling: Any = 0.0
    elif outside[-1] == len(sim.t) - 1:
        settling = None  # still outside the band at the end
    else:
        settling = float(sim.t[outside[-1] + 1])
    overshoot = 0.0
    for i in np.nonzero(e0 > 1e-6)[0]:
        overshoot = max(overshoot, float((-e[:, i] * np.sign(e[0, i])).max() / e0[i] * 100))
    last = sim.t >= sim.t[-1] - tail
    ratio = np.abs(sim.tau) / robot.effort_limit
    return dict(
        settling=settling,
        overshoot=max(overshoot, 0.0),
        steady=float(np.abs(e[last]).max()),
        peak=float(ratio.max()),
        peak_joint=int(np.unravel_index(ratio.argmax(), ratio.shape)[1]) + 1,
        saturated=sim.saturated_periods,
    )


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
        f"{settings.integrator} at {1 / settings.dt:g} Hz, torques saturated at the effort limits "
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
            axes[row, 0].semilogy(sim.t, np.maximum(err, 1e-16), label=sim_name)
            axes[row, 1].plot(sim.t, (np.abs(sim.tau) / robot.effort_limit).max(axis=1), label=sim_name)
            if law_name == "computed torque" and sim_name == "sim3":
                gif_sim = sim
        axes[row, 0].set_title(f"{law_name}: largest joint error (rad)", fontsize=9)
        axes[row, 1].set_title(f"{law_name}: largest |τ| / effort limit", fontsize=9)
        for ax in axes[row]:
            ax.grid(alpha=0.3)
            _legend(ax, fontsize=7)
            ax.set_xlabel("t (s)")
        axes[row, 1].axhline(1.0, color="k", lw=0.8, ls="--")
    figure = _save(fig, out / "errors_and_torques.png")
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    files = [csv, figure]
    if gif_sim is not None:
        gif = out / "computed_torque_sim3.gif"
        animate(robot, gif_sim.q, gif, "computed torque from simulation 3's start", 12 if settings.quick else 40)
        files.append(gif)
    return Report("2_closed_loop", "2. Closed loop from the same initial states", lines, files)


# ---------------------------------------------------------------------------------------------
# 3. Energy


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
    ax_free.set_title("free motion: |E(t) − E(0)| (J)", fontsize=9)
    ax_drag.set_title("with drag: E(t) − E(0) (J)", fontsize=9)
    for ax in (ax_free, ax_drag):
        ax.grid(alpha=0.3)
        ax.set_xlabel("t (s)")
    _legend(ax_free, fontsize=6)
    figure = _save(fig, out / "energy.png")
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    files = [csv, figure]
    free = [sim for label, sim in runs if label == "rk4, dt = 0.001 s"]
    if free:
        gif = out / "free_motion.gif"
        animate(robot, free[0].q, gif, "free motion, RK4 at 1 kHz", 12 if settings.quick else 40)
        files.append(gif)
    return Report("3_energy", "3. Energy-based validation", lines, files)


# ---------------------------------------------------------------------------------------------
# 4. The smolt tank


def smolt_tank(out_dir: pathlib.Path, settings: Settings) -> Report:
    """Down a straight line to the tank floor, grasp a dead smolt, and back, under computed torque."""
    plt, out = _begin(out_dir)
    robot = Robot.preset(settings.model)
    robot.set_medium("fresh_water")
    stowed_q = thesis_to_model(robot, model_to_thesis(Robot.bravo7(), STOWED_Q))
    stowed = robot.fk(stowed_q)
    floor = stowed.copy()
    floor[2, 3] -= TANK_DEPTH
    travel = 6.0  # s; at 3 s joint 5 would exceed its 45 °/s
    hold = 1.0
    lines = [
        f"`{settings.model}` in fresh water. Stowed: q = {np.round(stowed_q, 3).tolist()} rad, jaw tip at "
        f"{np.round(stowed[:3, 3], 3).tolist()} m, jaws pointing down. A straight vertical line of "
        f"{TANK_DEPTH} m down in {travel:g} s (quintic time scaling, orientation held), {hold:g} s of grasp, "
        f"then the line back with the smolt ({SMOLT_MASS} kg, {SMOLT_DENSITY:g} kg/m³: "
        f"{1000 * SMOLT_MASS / SMOLT_DENSITY:.3f} L, apparent {SMOLT_MASS * (1 - 1000 / SMOLT_DENSITY):.3f} kg) "
        f"and {hold:g} s to settle. Computed torque kp = {CT_KP:g} /s², kd = {CT_KD:g} /s with the plant's model "
        f"(payload included after the grasp), {settings.integrator} at {1 / settings.dt:g} Hz, hard stops, saturation on.",
        "",
    ]
    try:
        down = robot.cartesian_line(stowed_q, floor, travel, dt=settings.dt)
    except TrajectoryError as e:
        lines.append(f"The path down cannot be followed: {e}")
        return Report("4_smolt_tank", "4. The smolt tank", lines, [])
    first, diverged = _run(robot, stowed_q, np.zeros(6), travel + hold, controller=ComputedTorque(CT_KP, CT_KD, down), **settings.sim_options())
    if first is None:
        lines.append(f"Diverged on the way down: {diverged}")
        return Report("4_smolt_tank", "4. The smolt tank", lines, [])
    carrying = robot.copy()
    carrying.set_payload(SMOLT_MASS, com=[0.0, 0.0, 0.0], volume=SMOLT_MASS / SMOLT_DENSITY)
    up = carrying.cartesian_line(down.q[-1], stowed, travel, dt=settings.dt)
    second, diverged = _run(carrying, first.q[-1], first.qd[-1], travel + hold, controller=ComputedTorque(CT_KP, CT_KD, up), **settings.sim_options())
    if second is None:
        lines.append(f"Diverged on the way up: {diverged}")
        return Report("4_smolt_tank", "4. The smolt tank", lines, [])
    t = np.concatenate([first.t, first.t[-1] + second.t[1:]])
    q = np.vstack([first.q, second.q[1:]])
    qd = np.vstack([first.qd, second.qd[1:]])
    # tau row k acts from sample k to k+1: the first run's last row (its final command) never acted.
    tau = np.vstack([first.tau[:-1], second.tau])
    q_ref = np.vstack([np.array([down.sample(s)[0] for s in first.t]), np.array([up.sample(s)[0] for s in second.t[1:]])])
    tip = robot.fk(q)[:, :3, 3]
    tip_ref = robot.fk(q_ref)[:, :3, 3]
    tip_error = np.linalg.norm(tip - tip_ref, axis=1)  # against where the reference is at that instant
    axis = (floor[:3, 3] - stowed[:3, 3]) / TANK_DEPTH
    offset = tip - stowed[:3, 3]
    off_line = np.linalg.norm(offset - np.outer(offset @ axis, axis), axis=1)  # distance to the line itself
    joint_error = np.abs(_joint_error(robot, q, q_ref)).max(axis=1)
    torque_ratio = np.abs(tau) / robot.effort_limit
    speed_ratio = np.abs(qd) / robot.velocity_limit
    lines += [
        "| quantity | value |",
        "|---|---|",
        f"| largest jaw-tip distance from the line | {1000 * off_line.max():.4f} mm |",
        f"| largest jaw-tip tracking error (to the reference point at the same instant) | {1000 * tip_error.max():.4f} mm |",
        f"| largest joint tracking error | {joint_error.max():.2e} rad |",
        f"| final jaw-tip error at the stowed pose | {1000 * np.linalg.norm(tip[-1] - stowed[:3, 3]):.4f} mm |",
        f"| peak torque / effort limit (joint) | {torque_ratio.max():.2f} ({np.unravel_index(torque_ratio.argmax(), torque_ratio.shape)[1] + 1}) |",
        f"| peak speed / velocity limit (joint) | {speed_ratio.max():.2f} ({np.unravel_index(speed_ratio.argmax(), speed_ratio.shape)[1] + 1}) |",
        f"| saturated periods | {first.saturated_periods + second.saturated_periods} |",
        f"| hard-stop events | {first.limit_stops + second.limit_stops} |",
        "",
        "Holding torques at the pick-up point, N·m: before the grasp "
        + str(np.round(robot.gravity_torque(down.q[-1]), 3).tolist())
        + ", with the smolt "
        + str(np.round(carrying.gravity_torque(down.q[-1]), 3).tolist())
        + ".",
    ]
    # The same way up with a controller that does not know about the smolt (its model has no payload).
    unaware, diverged = _run(
        carrying, first.q[-1], first.qd[-1], travel + hold, controller=ComputedTorque(CT_KP, CT_KD, up, model=robot), **settings.sim_options()
    )
    runs = [("down and grasp", first), ("up with the smolt", second)]
    if unaware is None:
        lines.append(f"With a controller unaware of the smolt the way up diverged: {diverged}")
    else:
        runs.append(("up with the smolt, controller unaware of it", unaware))
        up_ref = np.array([up.sample(s)[0] for s in unaware.t])
        tip_unaware = robot.fk(unaware.q)[:, :3, 3]
        err_unaware = np.linalg.norm(tip_unaware - robot.fk(up_ref)[:, :3, 3], axis=1)
        err_aware = tip_error[len(first.t) - 1 :]
        lines.append(
            f"With a controller whose model lacks the smolt (model mismatch, `ComputedTorque(..., model=robot_without_payload)`), "
            f"the way up tracks to {1000 * err_unaware.max():.3f} mm (against {1000 * err_aware.max():.4f} mm when it knows), "
            f"and ends {1000 * err_unaware[-1]:.3f} mm from the stowed pose: the {SMOLT_MASS * (1 - 1000 / SMOLT_DENSITY):.3f} kg "
            "it does not compensate is held only by the feedback gains."
        )
    fig, axes = plt.subplots(2, 2, figsize=(11, 7))
    axes[0, 0].plot(t, 1000 * tip_error, label="to the reference point")
    axes[0, 0].plot(t, 1000 * off_line, label="to the line")
    axes[0, 0].set_title("jaw-tip error (mm)", fontsize=9)
    for i in range(6):
        axes[0, 1].plot(t, torque_ratio[:, i], label=f"joint {i + 1}")
        axes[1, 0].plot(t, speed_ratio[:, i], label=f"joint {i + 1}")
    axes[0, 1].set_title("|τ| / effort limit", fontsize=9)
    axes[1, 0].set_title("|q̇| / velocity limit", fontsize=9)
    axes[1, 1].plot(tip[:, 0], tip[:, 2], label="jaw tip")
    axes[1, 1].plot(tip_ref[:, 0], tip_ref[:, 2], "--", label="line")
    axes[1, 1].set_title("side view (x-z, m)", fontsize=9)
    axes[1, 1].set_aspect("equal", adjustable="datalim")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        _legend(ax, fontsize=7)
    for ax in axes.ravel()[:3]:
        ax.set_xlabel("t (s)")
        ax.axvline(first.t[-1], color="k", lw=0.6, ls=":")
    fig.suptitle("Smolt tank: down, grasp, up (computed torque, fresh water)")
    figure = _save(fig, out / "tracking.png")
    csv = out / "timeseries.csv"
    write_csv(csv, runs)
    gif = out / "pick_up.gif"
    animate(robot, q, gif, "smolt tank pick-up", 16 if settings.quick else 50, line=np.vstack([stowed[:3, 3], floor[:3, 3]]))
    return Report("4_smolt_tank", "4. The smolt tank", lines, [csv, figure, gif])


# ---------------------------------------------------------------------------------------------
# 5. The workspace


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
    ]
    fig, (side, top) = plt.subplots(1, 2, figsize=(11, 5))
    for ax, (a, b), name in ((side, (0, 2), "side view (x-z, m)"), (top, (0, 1), "top view (x-y, m)")):
        hb = ax.hexbin(tip[:, a], tip[:, b], C=w, reduce_C_function=np.mean, gridsize=70, cmap="viridis")
        ax.set_aspect("equal")
        ax.set_title(name, fontsize=9)
        fig.colorbar(hb, ax=ax, label="mean |det J|")
    fig.suptitle(f"Reachable jaw-tip positions of {settings.model}, coloured by manipulability")
    figure = _save(fig, out / "workspace.png")
    csv = out / "samples.csv"
    keep = rng.choice(count, size=min(count, 10_000), replace=False)
    with open(csv, "w") as f:
        f.write(f"# 10,000 of the {count:,} samples: joint angles (rad), jaw tip (m), |det J}}\n")
        f.write(",".join([f"q{i + 1}" for i in range(robot.dof)] + ["x", "y", "z", "manipulability"]) + "\n")
        np.savetxt(f, np.column_stack([q[keep], tip[keep], w[keep]]), delimiter=",", fmt="%.9g")
    # The animation: the arm sweeping through four of the samples, joint-space straight lines.
    sweep = np.vstack([np.linspace(q[k], q[k + 1], 30) for k in range(4)])
    gif = out / "sweep.gif"
    animate(robot, sweep, gif, "a sweep through the workspace", 12 if settings.quick else 40)
    return Report("5_workspace", "5. The workspace", lines, [csv, figure, gif])


# ---------------------------------------------------------------------------------------------
# All of them


SCENARIOS: dict[str, Callable[[pathlib.Path, Settings], Report]] = {
    "thesis-open-loop": thesis_open_loop,
    "closed-loop": closed_loop,
    "energy": energy,
    "smolt-tank": smolt_tank,
    "workspace": workspace,
}
"""Subcommand name → scenario function."""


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
        f"Model `{settings.model}`, medium `{settings.medium}`, integrator `{settings.integrator}`, "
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


def run_all(out_dir, settings: Optional[Settings] = None, only: Optional[Sequence[str]] = None, progress: bool = True) -> list[Report]:
    """Runs the scenarios (all, or those named in ``only``) into ``out_dir`` and writes summary.md."""
    settings = settings or Settings()
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    names = list(only) if only else list(SCENARIOS)
    reports = []
    start = time.perf_counter()
    for k, name in enumerate(names):
        if progress:
            _progress(k, len(names), name, time.perf_counter() - start)
        index = list(SCENARIOS).index(name) + 1
        reports.append(SCENARIOS[name](out / f"{index}_{name.replace('-', '_')}", settings))
    if progress:
        _progress(len(names), len(names), "done", time.perf_counter() - start)
    write_summary(out, settings, reports, time.perf_counter() - start)
    return reports
