"""What identification found (``Identification``) and its report: the Markdown tables, the plot,
the files."""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from .. import Robot
from ._base import BaseParameters
from ._determined import UNDETERMINED_SIGMA, without_rounding
from ._least_squares import BaseFit
from ._quality import Fit


@dataclasses.dataclass
class Identification:
    """What :func:`identify` found: the fitted ``robot`` (physically consistent), the ``base``
    parameters, the ``ols`` and ``wls`` base fits, ``nominal`` and ``fitted`` prediction quality on the
    evaluation log (``evaluation``: "held-out" or "identification" — say which when you quote it),
    the ``condition_number`` of the log, ``samples`` used and ``notes`` (what was done, warnings);
    ``undetermined`` (r,): per base parameter why the log does not determine it, None where it does
    (``_determined.undetermined``)."""

    robot: Robot
    nominal_robot: Robot
    base: BaseParameters
    ols: BaseFit
    wls: BaseFit
    consistent_beta: np.ndarray
    fitted: Fit
    nominal: Fit
    wls_fit: Fit
    evaluation: str
    condition_number: float
    samples: int
    cutoff: float
    notes: list[str]
    undetermined: list[Optional[str]] = dataclasses.field(default_factory=list)

    def determined(self) -> np.ndarray:
        """(r,) bool: which base parameters the log determines."""
        return np.array([self.undetermined[k] is None if self.undetermined else True for k in range(self.base.count)])

    def report(self) -> str:
        """The report as Markdown: prediction quality per joint, nominal vs fitted, and the base
        parameters with their relative standard deviations, those the log does not determine
        marked."""
        dof = self.robot.dof
        lines = [
            f"Identification of `{self.nominal_robot.name}` in {_medium_name(self.nominal_robot)} from {self.samples} samples "
            f"({self.base.count} base parameters of {len(self.base.parameter_names)}; condition number {self.condition_number:.3g}, "
            f"column-scaled weighted base regressor). Torques predicted on the {self.evaluation} log.",
            "",
            "| joint | torque range [N·m] | nominal RMS [N·m] | fitted RMS [N·m] | fitted NRMSE | fitted R² | WLS RMS [N·m] |",
            "|---|---|---|---|---|---|---|",
        ]
        for j in range(dof):
            lines.append(
                f"| {j + 1} | {self.fitted.range[j]:.3g} | {self.nominal.rms[j]:.4g} | {self.fitted.rms[j]:.4g} | "
                f"{self.fitted.nrmse[j]:.4f} | {self.fitted.r2[j]:.4f} | {self.wls_fit.rms[j]:.4g} |"
            )
        lines += ["", "Noise per joint estimated from the WLS residuals, N·m: " + ", ".join(f"{x:.3g}" for x in self.wls.noise), ""]
        determined = self.determined()
        if not determined.all():
            lines += [
                f"**{int((~determined).sum())} of the {self.base.count} base parameters are not determined by this log** (marked "
                f"\"no\" below: σ above {UNDETERMINED_SIGMA:g} × their size, or a WLS value no physical arm has): their WLS values "
                "are noise; the consistent fit holds them near the nominal (its prior: docs/identification.md).",
                "",
            ]
        lines += [
            "| base parameter | unit | nominal | WLS | σ | σ / |WLS| | determined by the log | consistent fit |",
            "|---|---|---|---|---|---|---|---|",
        ]
        nominal_beta = without_rounding(self.nominal_robot, self.base, self.nominal_robot.parameters)
        for k, name in enumerate(self.base.names):
            unit = self.base.parameter_units[self.base.independent[k]]
            rel = self.wls.sigma[k] / abs(self.wls.beta[k]) if self.wls.beta[k] != 0 else float("inf")
            verdict = "yes" if determined[k] else f"**no**: {self.undetermined[k]}"
            lines.append(
                f"| {name} | {unit} | {nominal_beta[k]:.5g} | {self.wls.beta[k]:.5g} | {self.wls.sigma[k]:.2g} | {rel:.1%} | {verdict} | {self.consistent_beta[k]:.5g} |"
            )
        if self.notes:
            lines += ["", "Notes:"] + [f"- {n}" for n in self.notes]
        return "\n".join(lines) + "\n"

    def plot(self, path) -> None:
        """Measured vs predicted torque per joint (nominal and fitted) on the evaluation log, as a
        PNG at ``path`` (needs matplotlib)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        dof = self.robot.dof
        fig, axes = plt.subplots(dof, 1, figsize=(9, 2.0 * dof), sharex=True)
        for j, ax in enumerate(np.atleast_1d(axes)):
            ax.plot(self.fitted.t, self.fitted.measured[:, j], color="0.6", lw=0.8, label="measured")
            ax.plot(self.nominal.t, self.nominal.predicted[:, j], "--", color="tab:red", lw=1.0, label=f"nominal (RMS error {self.nominal.rms[j]:.3g} N·m)")
            ax.plot(self.fitted.t, self.fitted.predicted[:, j], color="tab:blue", lw=1.0, label=f"identified (RMS error {self.fitted.rms[j]:.3g} N·m)")
            ax.set_ylabel(f"τ{j + 1} [N·m]")
            ax.legend(loc="upper right", fontsize=7)
        np.atleast_1d(axes)[-1].set_xlabel("t [s]")
        fig.suptitle(
            f"Joint torques on the {self.evaluation} log: measured, nominal model, identified model\n"
            "(RMS errors against the measured torques, their noise included)",
            fontsize=10,
        )
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)


    def write(self, out_dir) -> list:
        """Writes into ``out_dir`` (created): ``report.md``, ``parameters.csv`` (every parameter:
        name, unit, nominal, identified, and ``from_the_log``: "determined", "undetermined by the
        log (why)" or why no torque determines it), ``base_parameters.csv`` (name, formula, nominal,
        OLS and WLS with σ, consistent fit, ``determined`` yes/no and ``why_not``), ``identified.urdf`` (its kinematics and inertias; buoyancy, drag
        and friction have no URDF element) and, with matplotlib, ``torques.png``. Returns the paths."""
        import csv
        import pathlib

        out = pathlib.Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        files = [out / "report.md", out / "parameters.csv", out / "base_parameters.csv", out / "identified.urdf"]
        files[0].write_text(self.report())
        determined = self.determined()
        # Per parameter: what the log says of it — the verdict of the base parameter it names, or why
        # no torque determines it.
        verdicts = dict(self.base.unidentifiable)
        for k, named in enumerate(self.base.independent):
            verdicts[self.base.parameter_names[named]] = "determined" if determined[k] else f"undetermined by the log ({self.undetermined[k]}): held near the nominal"
        with open(files[1], "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["name", "unit", "nominal", "identified", "from_the_log"])
            for row in zip(self.base.parameter_names, self.base.parameter_units, self.nominal_robot.parameters, self.robot.parameters):
                w.writerow([row[0], row[1], f"{row[2]:.9g}", f"{row[3]:.9g}", verdicts.get(row[0], "")])
        nominal_beta = without_rounding(self.nominal_robot, self.base, self.nominal_robot.parameters)
        with open(files[2], "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["name", "unit", "formula", "nominal", "ols", "ols_sigma", "wls", "wls_sigma", "consistent", "determined", "why_not"])
            for k, name in enumerate(self.base.names):
                w.writerow([name, self.base.parameter_units[self.base.independent[k]], self.base.describe(k)]
                           + [f"{x:.9g}" for x in (nominal_beta[k], self.ols.beta[k], self.ols.sigma[k], self.wls.beta[k], self.wls.sigma[k], self.consistent_beta[k])]
                           + ["yes" if determined[k] else "no", self.undetermined[k] or ""])
        files[3].write_text(self.robot.to_urdf())
        try:
            import matplotlib  # noqa: F401
        except ImportError:
            return files
        files.append(out / "torques.png")
        self.plot(files[-1])
        return files


def _medium_name(robot: Robot) -> str:
    density = robot.medium["density"]
    return "air" if density == 0 else f"a fluid of {density:g} kg/m³"
