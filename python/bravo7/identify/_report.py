"""What identification found (``Identification``) and its report: the Markdown tables, the plot,
the files."""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import Robot
from ._base import BaseParameters
from ._least_squares import BaseFit
from ._quality import Fit


@dataclasses.dataclass
class Identification:
    """What :func:`identify` found: the fitted ``robot`` (physically consistent), the ``base``
    parameters, the ``ols`` and ``wls`` base fits, ``nominal`` and ``fitted`` prediction quality on the
    evaluation log (``evaluation``: "held-out" or "identification" — say which when you quote it),
    the ``condition_number`` of the log, ``samples`` used and ``notes`` (what was done, warnings)."""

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

    def report(self) -> str:
        """The report as Markdown: prediction quality per joint, nominal vs fitted, and the base
        parameters with their relative standard deviations."""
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
        lines += ["| base parameter | unit | nominal | WLS | σ | σ / |WLS| | consistent fit |", "|---|---|---|---|---|---|---|"]
        nominal_beta = self.base.beta(self.nominal_robot.parameters)
        for k, name in enumerate(self.base.names):
            unit = self.base.parameter_units[self.base.independent[k]]
            rel = self.wls.sigma[k] / abs(self.wls.beta[k]) if self.wls.beta[k] != 0 else float("inf")
            lines.append(
                f"| {name} | {unit} | {nominal_beta[k]:.5g} | {self.wls.beta[k]:.5g} | {self.wls.sigma[k]:.2g} | {rel:.1%} | {self.consistent_beta[k]:.5g} |"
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
            ax.plot(self.nominal.t, self.nominal.predicted[:, j], "--", color="tab:red", lw=1.0, label=f"nominal (RMS {self.nominal.rms[j]:.3g})")
            ax.plot(self.fitted.t, self.fitted.predicted[:, j], color="tab:blue", lw=1.0, label=f"identified (RMS {self.fitted.rms[j]:.3g})")
            ax.set_ylabel(f"τ{j + 1} [N·m]")
            ax.legend(loc="upper right", fontsize=7)
        np.atleast_1d(axes)[-1].set_xlabel("t [s]")
        fig.suptitle(f"Joint torques on the {self.evaluation} log: measured, nominal model, identified model")
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)


    def write(self, out_dir) -> list:
        """Writes into ``out_dir`` (created): ``report.md``, ``parameters.csv`` (every parameter:
        name, unit, nominal, identified), ``base_parameters.csv`` (name, formula, nominal, OLS and
        WLS with σ, consistent fit), ``identified.urdf`` (its kinematics and inertias; buoyancy, drag
        and friction have no URDF element) and, with matplotlib, ``torques.png``. Returns the paths."""
        import csv
        import pathlib

        out = pathlib.Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        files = [out / "report.md", out / "parameters.csv", out / "base_parameters.csv", out / "identified.urdf"]
        files[0].write_text(self.report())
        with open(files[1], "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["name", "unit", "nominal", "identified"])
            for row in zip(self.base.parameter_names, self.base.parameter_units, self.nominal_robot.parameters, self.robot.parameters):
                w.writerow([row[0], row[1], f"{row[2]:.9g}", f"{row[3]:.9g}"])
        nominal_beta = self.base.beta(self.nominal_robot.parameters)
        with open(files[2], "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["name", "unit", "formula", "nominal", "ols", "ols_sigma", "wls", "wls_sigma", "consistent"])
            for k, name in enumerate(self.base.names):
                w.writerow([name, self.base.parameter_units[self.base.independent[k]], self.base.describe(k)]
                           + [f"{x:.9g}" for x in (nominal_beta[k], self.ols.beta[k], self.ols.sigma[k], self.wls.beta[k], self.wls.sigma[k], self.consistent_beta[k])])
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
