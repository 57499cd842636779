"""Scenario 7: identification of a perturbed arm from its excitation — the known-truth case of
``bravo7.identify`` — with the table of true vs identified base parameters and the held-out
smolt-tank task's torques before and after."""

from __future__ import annotations

import pathlib

import numpy as np

from .. import Robot
from .. import identify as ident
from .common import Report, Settings
from .plotting import _begin, _save, animate
from .smolt_tank import task_path

NOISE = 0.1
"""N·m, white noise on the synthetic torques (the issue's σ)."""
SEED = 7
DURATION = 30.0
"""s of the excitation logged at 1 kHz: three of its 10 s periods. 60 s before; half the log
doubles the fit's noise variance (σ × √2), and the held-out RMS errors (0.001–0.005 N·m at 60 s)
stay far below the half-noise bound, while the fit's time halves (issue 21: the main command
within 2 minutes)."""
CANDIDATES, ITERATIONS = 8, 20
"""The excitation's optimisation: the best of 8 seeded random starts, then 20 L-BFGS-B iterations.
Half the cost of 16 and 40 (the optimisation was most of the scenario's time; condition number
5.2e4 against 4.85e4 for ``bravo7``); ``bravo7``'s held-out RMS errors stay below 0.005 N·m, a
tenth of the half-noise bound the scenario checks."""


def identification(out_dir: pathlib.Path, settings: Settings) -> Report:
    """Excite the perturbed arm, identify it, compare with the truth on a held-out task."""
    plt, out = _begin(out_dir)
    robot = Robot.preset(settings.model)
    robot.set_medium(settings.medium)
    truth = ident.perturbed(robot, seed=SEED)
    base = ident.base_parameters(robot)
    duration, rate = (20.0, 250.0) if settings.quick else (DURATION, 1000.0)
    candidates, iterations = (4, 2) if settings.quick else (CANDIDATES, ITERATIONS)
    trajectory = ident.excitation(robot, base=base, candidates=candidates, iterations=iterations, seed=SEED)
    log, _ = ident.excitation_log(truth, trajectory, duration, rate, noise=NOISE, seed=SEED + 1)
    t, q, qd, qdd = task_path(robot)
    held_out, clean = ident.synthetic_log(truth, t, q, qd, qdd, noise=NOISE, seed=SEED + 2)
    result = ident.identify(robot, log, held_out=held_out, base=base)
    predicted = result.robot.rnea(q, qd, qdd)
    nominal = robot.rnea(q, qd, qdd)
    rms = np.sqrt(((predicted - clean) ** 2).mean(axis=0))
    rms_nominal = np.sqrt(((nominal - clean) ** 2).mean(axis=0))
    span = clean.max(axis=0) - clean.min(axis=0)
    true_beta = base.beta(truth.parameters)
    z = (result.wls.beta - true_beta) / result.wls.sigma
    lines = [
        f"`{settings.model}` in {settings.medium.replace('_', ' ')}. The \"true\" arm: every joint's mass scaled by 1 ± 0.2 and its "
        "mass distribution moved by a random affine map, buoyancy, friction (the 2020 document has none: a stand-in of "
        "0.3–1 N·m Coulomb, 0.5–2 N·m·s/rad viscous) and the cylinders' drag and added-mass coefficients each scaled by "
        f"1 ± 0.2 (`bravo7.identify.perturbed`, seed {SEED}). Its log: {duration:g} s of an optimised excitation "
        f"({trajectory.harmonics} harmonics of {trajectory.base_frequency:g} Hz, condition number {trajectory.condition_number:.3g} "
        f"over a period after {iterations} L-BFGS-B iterations, from {trajectory.initial_condition_number:.3g} at the best of "
        f"{candidates} random starts) at {rate:g} Hz, torques with "
        f"{NOISE} N·m white noise, positions quantised to a 14-bit encoder. Identified from the log alone, starting from the "
        f"nominal `{settings.model}`: {base.count} base parameters of {len(robot.parameter_names)}, WLS with standard "
        "deviations, then the physically consistent model.",
        "",
        "Held out: the smolt-tank task (scenario 4's line down, 1 s of rest, the line back, no fish), torques against the "
        "true arm's noiseless ones:",
        "",
        "| joint | torque range [N·m] | nominal model RMS error [N·m] | identified RMS error [N·m] | identified NRMSE |",
        "|---|---|---|---|---|",
    ]
    for j in range(robot.dof):
        lines.append(f"| {j + 1} | {span[j]:.3g} | {rms_nominal[j]:.3g} | {rms[j]:.4f} | {rms[j] / span[j]:.4f} |")
    lines += [
        "",
        f"Every identified RMS error is {'within' if (rms <= 0.5 * NOISE).all() else 'NOT within'} half the noise "
        f"({0.5 * NOISE:g} N·m). Base parameters: the largest deviation from the truth is {np.abs(z).max():.2f} σ "
        f"({base.names[int(np.argmax(np.abs(z)))]}) — with honest σ the largest of {base.count} deviations exceeds 3σ in about one "
        f"realisation of five — and their spread {np.std(z):.2f} σ (1 for honest σ); the noise "
        f"estimated from the residuals is {result.wls.noise.min():.3f}–{result.wls.noise.max():.3f} N·m. "
        f"Identification took {result.samples} samples.",
        "",
    ]
    determined = result.determined()
    consistent_undetermined = result.consistent_beta[~determined]
    lines += [
        f"{int((~determined).sum())} of the {base.count} base parameters are not determined by this log (\"no\" in the table: σ "
        "above half their size, or a WLS value no physical arm has; `bravo7.identify` marks them in its report and CSVs): "
        "their WLS values are noise. The identified model (the consistent fit) holds them near the nominal, by its prior of "
        "one parameter scale"
        + (
            f": the largest distance of one from its true value is {np.abs(consistent_undetermined - true_beta[~determined]).max():.3g} "
            f"({base.names[int(np.flatnonzero(~determined)[np.argmax(np.abs(consistent_undetermined - true_beta[~determined]))])]})."
            if (~determined).any()
            else "."
        ),
        "",
        "| base parameter | unit | nominal | true | identified (WLS) | σ | (identified − true) / σ | determined by the log | consistent fit |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    nominal_beta = ident.without_rounding(robot, base, robot.parameters)
    true_beta_shown = ident.without_rounding(robot, base, truth.parameters)
    for k, name in enumerate(base.names):
        unit = base.parameter_units[base.independent[k]]
        lines.append(
            f"| {name} | {unit} | {nominal_beta[k]:.5g} | {true_beta_shown[k]:.5g} | {result.wls.beta[k]:.5g} | {result.wls.sigma[k]:.2g} | {z[k]:+.2f} | "
            f"{'yes' if determined[k] else '**no**'} | {result.consistent_beta[k]:.5g} |"
        )
    lines += ["", "Each base parameter is the named one plus the combination `base_parameters.csv` writes out."]
    files = result.write(out)
    fig, axes = plt.subplots(robot.dof, 1, figsize=(9, 2.0 * robot.dof), sharex=True)
    for j, ax in enumerate(axes):
        ax.plot(t, clean[:, j], color="0.4", lw=1.2, label="true arm")
        ax.plot(t, nominal[:, j], "--", color="tab:red", lw=1.0, label=f"nominal model (RMS error {rms_nominal[j]:.2f} N·m)")
        ax.plot(t, predicted[:, j], color="tab:blue", lw=1.0, label=f"identified (RMS error {rms[j]:.3f} N·m)")
        ax.set_ylabel(f"τ{j + 1} [N·m]")
        ax.legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(
        f"Held-out smolt-tank task ({settings.model} in {settings.medium.replace('_', ' ')}): joint torques of the true arm, the nominal model and the identified one\n"
        "(RMS errors against the true arm's noiseless torques)",
        fontsize=9,
    )
    files.append(_save(fig, out / "held_out_torques.png"))
    csv = out / "true_vs_identified.csv"
    with open(csv, "w") as f:
        f.write("# base parameters: nominal, true, identified (WLS), sigma, determined by the log (1 yes, 0 no), consistent fit\n")
        f.write("name,nominal,true,identified,sigma,determined,consistent\n")
        for k, name in enumerate(base.names):
            f.write(
                f"\"{name}\",{nominal_beta[k]:.9g},{true_beta_shown[k]:.9g},{result.wls.beta[k]:.9g},{result.wls.sigma[k]:.9g},"
                f"{int(determined[k])},{result.consistent_beta[k]:.9g}\n"
            )
    files.append(csv)
    q_exc = trajectory.sample(np.linspace(0, trajectory.period, 60))[0]
    gif = out / "excitation.gif"
    animate(robot, q_exc, gif, f"one {trajectory.period:g} s period of the excitation ({settings.model})", frames=len(q_exc), t=np.linspace(0, trajectory.period, 60))
    files.append(gif)
    return Report("7_identification", "7. Identification", lines, files)
