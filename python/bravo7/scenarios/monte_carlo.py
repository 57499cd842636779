"""Scenario 8: the smolt-tank task (scenario 4) on arms sampled within the documents' tolerances
(``bravo7.montecarlo``; ``SAMPLES`` by default, ``--arms N`` for more), the controller computing
with the nominal model: the spread of the tracking error and of the peak torques, histograms, the
worst arm with its seed, and what that many arms can and cannot conclude (confidence bounds)."""

from __future__ import annotations

import os
import pathlib
import time

import numpy as np

from .. import Robot, TrajectoryError
from .. import montecarlo as mc
from .common import CT_KD, CT_KP, Report, Settings
from .plotting import _begin, _save

SAMPLES = 100
"""Sampled arms by default: what keeps ``bravo7 scenarios`` within its time (docs/montecarlo.md):
an arm costs ~0.24 s of CPU, and 200 were a third of the run. 100 still bound an unseen failure
below 3 % and place the 95th percentile (between the 90th and the largest value, at 95 %); the
summary says what they cannot conclude. The full study of the issue is ``--arms 1000``."""
QUICK_SAMPLES = 8
"""Sampled arms of a ``--quick`` run."""
SEED = 0
"""Sample ``i`` is ``bravo7.montecarlo.sample(robot, SEED + i)``."""
CONFIDENCE = 0.95
"""Of the bounds the summary states (``bravo7.montecarlo.rate_upper_bound``, ``quantile_interval``)."""


def _percent(share: float) -> str:
    return f"{100 * share:.2g} %"


def _csv(path: pathlib.Path, results: np.ndarray, header: list[str]) -> None:
    """One row per sampled arm; units in the column names (the indices ``sample`` and ``seed`` have none)."""
    columns, parts = ["sample", "seed"], [results["sample"], results["seed"]]
    for name, unit in mc.SMOLT_TANK_UNITS.items():
        values = results[name]
        label = name
        for suffix in ("_m", "_rad", "_Nm"):  # the unit moves into the brackets
            if label.endswith(suffix):
                label = label[: -len(suffix)]
        if values.ndim == 2:
            columns += [f"{label}_{j + 1} [{unit}]" for j in range(values.shape[1])]
        else:
            columns.append(f"{label} [{unit}]")
        parts.append(values.astype(float))
    with open(path, "w") as f:
        for line in header:
            f.write(f"# {line}\n")
        f.write(",".join(columns) + "\n")
        np.savetxt(f, np.column_stack(parts), delimiter=",", fmt="%.9g")


def _row(label: str, nominal: float, values: np.ndarray, worst: int, scale: float = 1.0, digits: str = ".4g") -> str:
    q05, q50, q95 = np.quantile(values, [0.05, 0.5, 0.95]) * scale
    low, high = mc.quantile_interval(len(values), 0.95)
    ordered = np.sort(values) * scale
    span = f"{'−∞' if low is None else format(ordered[low], digits)} – {'∞' if high is None else format(ordered[high], digits)}"
    return (
        f"| {label} | {nominal * scale:{digits}} | {q50:{digits}} | {q05:{digits}} – {q95:{digits}} | {span} | "
        f"{values.max() * scale:{digits}} | {values[worst] * scale:{digits}} |"
    )


def monte_carlo(out_dir: pathlib.Path, settings: Settings) -> Report:
    """The smolt-tank task over sampled arms: CSV per arm, histograms, quantiles and the worst arm."""
    plt, out = _begin(out_dir)
    robot = Robot.preset(settings.model)
    robot.set_medium("fresh_water")
    n = settings.arms if settings.arms is not None else QUICK_SAMPLES if settings.quick else SAMPLES
    tolerances = mc.Tolerances()
    task = mc.SmoltTank(dt=settings.dt, integrator=settings.integrator)
    title = "8. Monte Carlo over the tolerances"
    try:
        nominal = task(robot, robot)
    except TrajectoryError as e:
        return Report("8_monte_carlo", title, [f"The path cannot be followed: {e}"], [])
    workers = mc.default_workers()
    # CPU time as well as wall time: the workers' is what the arms cost, whatever else the cores ran.
    before = os.times()
    start = time.perf_counter()
    results = mc.run(task, n, robot=robot, seed=SEED, tolerances=tolerances)
    seconds = time.perf_counter() - start
    after = os.times()
    cpu = sum(getattr(after, f) - getattr(before, f) for f in ("user", "system", "children_user", "children_system"))
    diverged = int(results["diverged"].sum())
    lines = [
        f"Scenario 4's task (`{settings.model}` in fresh water, the line down, the grasp, the line back with the smolt; "
        f"computed torque kp = {CT_KP:g} /s², kd = {CT_KD:g} /s, {settings.integrator_for(robot)} at {1 / settings.dt:g} Hz) "
        f"on {n} arms sampled within the documents' tolerances (`bravo7.montecarlo.sample`, seeds {SEED}–{SEED + n - 1}). "
        "The controller computes with the nominal model — the documents' arm, which is what a user has (with the sampled "
        "arm's own model computed torque would track every sample exactly). Sampled, each independently per joint or cylinder: "
        f"mass ±{100 * tolerances.mass:g} % (centre of mass kept), rotational inertia about it ±{100 * tolerances.inertia:g} %, "
        f"displaced volume ±{100 * tolerances.buoyancy:g} %, Coulomb and viscous friction ±{100 * tolerances.coulomb:g} % and "
        f"±{100 * tolerances.viscous:g} % (V2.0 Table 6; zero stays zero: "
        f"{'this model has none' if not np.any(robot.friction['coulomb']) else 'this model has them'}), drag coefficients "
        f"×[1/{tolerances.drag:g}, {tolerances.drag:g}] log-uniform, added mass ±{100 * tolerances.added_mass:g} % "
        "(sources in docs/montecarlo.md).",
        "",
        f"{n} runs in {seconds:.1f} s on {workers} local process{'es' if workers > 1 else ''} "
        f"({n / seconds:.1f} arms/s), {cpu:.1f} s of CPU time in this process and its workers "
        f"({n / cpu if cpu > 0 else float('inf'):.1f} arms per CPU-second; other jobs on the cores lower this too, less than "
        "the arms/s: a quiet Intel Xeon at 2.0 GHz does 11.6, docs/montecarlo.md); "
        + (
            f"{diverged} diverged (their rows in the CSV say so; the numbers below leave them out; the share of such arms "
            f"that diverge is below {_percent(mc.rate_upper_bound(diverged, n))} at {100 * CONFIDENCE:g} % confidence)."
            if diverged
            else f"every run finished (so fewer than {_percent(mc.rate_upper_bound(0, n))} of such arms diverge, at "
            f"{100 * CONFIDENCE:g} % confidence)."
        )
        + (" The nominal arm diverged too." if nominal["diverged"] else ""),
        "",
    ]
    ok = results[~results["diverged"]]
    files: list[pathlib.Path] = []
    csv = out / "samples.csv"
    _csv(
        csv,
        results,
        [
            f"scenario 8: the smolt-tank task on {n} sampled {settings.model} arms, fresh water, dt = {settings.dt:g} s",
            f"sample i is bravo7.montecarlo.sample(robot, seed={SEED} + i, {tolerances})",
            "tip_error: the jaw tip to the reference point at the same instant; off_line: to the line; peak_torque: max |tau| per joint",
            "diverged = 1: the run stopped (errors and torques NaN)",
        ],
    )
    files.append(csv)
    if len(ok) == 0:
        lines.append("No sampled arm finished the task.")
        return Report("8_monte_carlo", title, lines, files)
    worst = int(np.argmax(ok["tip_error_max_m"]))
    worst_seed = int(ok["seed"][worst])
    saturated = int((ok["saturated_periods"] > 0).sum())
    lines += [
        f"| quantity | nominal arm | median | 5 % – 95 % | 95th percentile, {100 * CONFIDENCE:g} % interval | largest | worst arm |",
        "|---|---|---|---|---|---|---|",
        _row("largest jaw-tip tracking error [mm]", nominal["tip_error_max_m"], ok["tip_error_max_m"], worst, 1000.0),
        _row("RMS jaw-tip tracking error [mm]", nominal["tip_error_rms_m"], ok["tip_error_rms_m"], worst, 1000.0),
        _row("largest jaw-tip distance from the line [mm]", nominal["off_line_max_m"], ok["off_line_max_m"], worst, 1000.0),
        _row("largest joint tracking error [mrad]", nominal["joint_error_max_rad"], ok["joint_error_max_rad"], worst, 1000.0),
    ]
    for j in range(robot.dof):
        lines.append(_row(f"peak torque, joint {j + 1} [N·m]", nominal["peak_torque_Nm"][j], ok["peak_torque_Nm"][:, j], worst))
    lines += [
        _row("peak torque / effort limit", nominal["peak_torque_ratio"], ok["peak_torque_ratio"], worst),
        "",
        f"The worst arm (largest jaw-tip tracking error) is sample {int(ok['sample'][worst])}, seed {worst_seed}: "
        f"{1000 * ok['tip_error_max_m'][worst]:.3f} mm against {1000 * nominal['tip_error_max_m']:.4f} mm for the nominal arm "
        f"(rebuild it with `bravo7.montecarlo.sample(robot, {worst_seed})`, `robot` the `{settings.model}` preset in fresh water). "
        f"{saturated} of {len(ok)} arms saturated an actuator (the share of such arms that would is below "
        f"{_percent(mc.rate_upper_bound(saturated, len(ok)))} at {100 * CONFIDENCE:g} % confidence); the largest peak torque is "
        f"{ok['peak_torque_ratio'].max():.2f} of its effort limit. A peak torque shared by many arms (the spike at the left "
        "of a torque histogram) is the first period's: the controller's nominal model at the common start, the same for every arm.",
        "",
        f"What {len(ok)} arms can and cannot conclude: a failure (divergence, saturation) seen in none of them is rarer than "
        f"{_percent(mc.rate_upper_bound(0, len(ok)))} of such arms at {100 * CONFIDENCE:g} % confidence (about 3/{len(ok)}, the rule "
        "of three) — rarer failures may exist unseen. The median and the 5 % and 95 % quantiles are estimates: the table's "
        f"interval column is where the true 95th percentile lies at {100 * CONFIDENCE:g} % confidence (between two of the "
        "sorted values, whatever the distribution; ∞ where too few arms lie above it). The largest value is only the largest "
        f"of these {len(ok)}, not a bound: a further arm exceeds it with probability 1/{len(ok) + 1}."
        + (
            f" More arms narrow all of it: `--arms 1000` (the issue's study) puts the bound for an unseen failure at "
            f"{_percent(mc.rate_upper_bound(0, 1000))}."
            if len(ok) < 1000
            else ""
        ),
    ]
    fig, axes = plt.subplots(2, 4, figsize=(13, 6))
    panels = [("largest jaw-tip error (mm)", ok["tip_error_max_m"] * 1000, nominal["tip_error_max_m"] * 1000),
              ("RMS jaw-tip error (mm)", ok["tip_error_rms_m"] * 1000, nominal["tip_error_rms_m"] * 1000)]
    panels += [(f"peak |τ{j + 1}| (N·m)", ok["peak_torque_Nm"][:, j], nominal["peak_torque_Nm"][j]) for j in range(robot.dof)]
    for ax, (label, values, centre) in zip(axes.ravel(), panels):
        ax.hist(values, bins=30 if len(values) >= 100 else 8, color="tab:blue", alpha=0.8)
        ax.axvline(centre, color="k", lw=1.2, ls="--", label="nominal arm")
        for k, q in enumerate(np.quantile(values, [0.05, 0.95])):
            ax.axvline(q, color="tab:red", lw=0.8, ls=":", label="5th and 95th percentiles" if k == 0 else None)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel(label, fontsize=8)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    axes[0, 0].set_ylabel("arms")
    axes[1, 0].set_ylabel("arms")
    fig.suptitle(
        f"Smolt tank over {len(ok)} arms sampled within the documents' tolerances ({settings.model} in fresh water): "
        "arms per bin",
        fontsize=10,
    )
    files.append(_save(fig, out / "histograms.png"))
    return Report("8_monte_carlo", title, lines, files)
