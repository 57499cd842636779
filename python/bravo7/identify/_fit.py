"""Least-squares fits of the base parameters (ordinary and weighted, with standard deviations) and a
physically consistent fit of the full parameters that gives a Robot."""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from .. import ArgumentError, Robot
from ._base import INERTIAL, BaseParameters, base_parameters, joint_columns
from ._log import Log, States, estimate_states

MAX_CONDITION = 1e6
"""A log whose column-scaled base regressor has a larger condition number does not excite the
arm enough to identify it: an error by default. For ``bravo7`` in fresh water (86 base parameters;
the water's are nearly collinear with the rigid ones) an optimised excitation reaches ~2e4, a random
Fourier start 1e5–3e5, the same motions at a third of their amplitude ~2e7, and a log in which a
joint never moves is rank-deficient."""
REVERSAL_FACTOR = 5.0
"""Rows within this many smoothing velocities of a velocity reversal are weighted down:
``w = 1 − exp(−(q̇ / (5 v_s))²)``, where the smooth Coulomb term changes fastest and a velocity
estimated from quantised encoders moves it most."""
REGULARISATION = 1e-2
"""Weight of the pull of every parameter towards the nominal model's in the physically consistent
fit, per parameter scale (against data rows in units of the torque noise): what fixes the
parameters the torques cannot see, negligible for the ones they can."""


@dataclasses.dataclass(frozen=True)
class BaseFit:
    """A least-squares estimate of the base parameters: ``beta`` (r,), its standard deviations
    ``sigma`` (r,), the per-joint noise ``noise`` (dof,) N·m estimated from the residuals, and the
    condition number of the (weighted, column-scaled) regressor it solved."""

    method: str
    beta: np.ndarray
    sigma: np.ndarray
    noise: np.ndarray
    condition_number: float


@dataclasses.dataclass(frozen=True)
class Fit:
    """Torque prediction quality on one log, per joint (dof,): ``rms`` (N·m), ``nrmse`` (RMS error
    over the measured torque's range), ``r2`` (1 − residual / total sum of squares), ``range``
    (N·m); ``predicted`` (M, dof) and ``measured`` (M, dof) on ``t`` (M,)."""

    rms: np.ndarray
    nrmse: np.ndarray
    r2: np.ndarray
    range: np.ndarray
    t: np.ndarray
    measured: np.ndarray
    predicted: np.ndarray


def _quality(predicted: np.ndarray, states: States) -> Fit:
    error = predicted - states.tau
    rms = np.sqrt((error**2).mean(axis=0))
    span = states.tau.max(axis=0) - states.tau.min(axis=0)
    total = ((states.tau - states.tau.mean(axis=0)) ** 2).sum(axis=0)
    r2 = 1.0 - (error**2).sum(axis=0) / np.where(total > 0, total, np.nan)
    return Fit(rms, rms / np.where(span > 0, span, np.nan), r2, span, states.t, states.tau, predicted)


def prediction_quality(robot: Robot, states: States) -> Fit:
    """How well ``robot`` predicts the torques of ``states`` (inverse dynamics of its q, q̇, q̈)."""
    return _quality(robot.rnea(states.q, states.qd, states.qdd), states)


def base_prediction_quality(robot: Robot, base: BaseParameters, beta: np.ndarray, states: States) -> Fit:
    """The same for base parameters ``beta`` (a WLS estimate is not a robot): ``Y_base β``."""
    predicted = (robot.regressor(states.q, states.qd, states.qdd)[:, base.independent] @ beta).reshape(-1, robot.dof)
    return _quality(predicted, states)


@dataclasses.dataclass(frozen=True)
class _Normal:
    """The normal equations of a weighted problem ``A β ≈ z`` in column-scaled form: ``R`` (r, r)
    upper triangular with ``RᵀR = (A D⁻¹)ᵀ(A D⁻¹)``, ``Rᵀ c = (A D⁻¹)ᵀ z``, the column norms ``D``,
    ``‖z‖²`` and the number of rows. ``‖A β − z‖² = ‖R D β − c‖² + ‖z‖² − ‖c‖²``. Forming ``AᵀA``
    (one BLAS pass over the N·dof rows) is 4–8× cheaper than a QR of ``A``; with the columns scaled
    the Gram matrix's condition number is the square of ``A``'s (~1e9 at most here), which leaves
    seven significant digits, far more than any parameter's standard deviation allows."""

    r: np.ndarray
    c: np.ndarray
    norms: np.ndarray
    zz: float
    rows: int

    @staticmethod
    def of(a: np.ndarray, z: np.ndarray) -> "_Normal":
        from scipy import linalg

        norms = np.linalg.norm(a, axis=0)
        if not (norms > 0).all():
            raise ArgumentError(f"log: base parameter columns {np.flatnonzero(~(norms > 0)).tolist()} are zero on this log: it does not excite them")
        gram = (a.T @ a) / np.outer(norms, norms)
        try:
            r = linalg.cholesky(gram, lower=False)
        except linalg.LinAlgError as e:
            raise ArgumentError("log: the base regressor is rank-deficient on this log: it does not excite the arm") from e
        c = linalg.solve_triangular(r, (a.T @ z) / norms, trans="T")
        return _Normal(r, c, norms, float(z @ z), int(np.count_nonzero(np.any(a != 0, axis=1))))

    @property
    def condition_number(self) -> float:
        s = np.linalg.svd(self.r, compute_uv=False)
        return float(s[0] / s[-1])


def correlation_time(e: np.ndarray) -> float:
    """The integrated autocorrelation time ``1 + 2 Σ_k ρ_k`` of a residual series (in samples), the
    sum over Geyer's initial positive sequence (stopping at the first lag pair whose sum is
    negative): 1 for white noise; larger when the residuals are coloured (an arm's servo answers
    its own encoder noise with torque that the low-passed states cannot follow), which makes
    ``N`` samples worth ``N / τ``."""
    e = e - e.mean()
    n = e.size
    spectrum = np.fft.rfft(e, 2 * n)
    acf = np.fft.irfft(spectrum * np.conj(spectrum))[:n]
    if not acf[0] > 0:
        return 1.0
    rho = acf / acf[0]
    total = 0.0
    for k in range(1, n - 1, 2):
        pair = rho[k] + rho[k + 1]
        if pair < 0:
            break
        total += pair
    return max(1.0, 1.0 + 2.0 * total)


def _least_squares(y: np.ndarray, tau: np.ndarray, row_weight: np.ndarray, dof: int, method: str) -> tuple[BaseFit, _Normal]:
    """Weighted least squares of ``y β ≈ tau`` (rows weighted by ``row_weight``). Covariance by the
    sandwich ``G⁻¹ (Σ_j τ_j Σ_t e_t² a_t a_tᵀ) G⁻¹`` (``G = AᵀA``; per joint ``j`` its weighted rows
    ``a_t``, their residuals ``e_t`` — White's heteroscedasticity-consistent estimator — and the
    correlation time ``τ_j`` of its residual series): the textbook ``s² G⁻¹`` when the noise is white
    and alike on every row, honest when the weights make it unalike (they do, near velocity
    reversals) or the noise is coloured."""
    from scipy import linalg

    a = y * row_weight[:, None]
    z = tau * row_weight
    normal = _Normal.of(a, z)
    beta_s = linalg.solve_triangular(normal.r, normal.c)
    beta = beta_s / normal.norms
    residual = (tau - y @ beta).reshape(-1, dof)
    weights = row_weight.reshape(-1, dof)
    used = (weights > 0).sum(axis=0)
    share = y.shape[1] / dof  # the parameters' share of each joint's degrees of freedom
    noise = np.sqrt(((residual * (weights > 0)) ** 2).sum(axis=0) / np.maximum(used - share, 1))
    weighted = (z - a @ beta).reshape(-1, dof)
    r_inv = linalg.solve_triangular(normal.r, np.eye(normal.r.shape[0]))
    g_inv = r_inv @ r_inv.T
    meat = np.zeros_like(g_inv)
    for j in range(dof):
        rows = a[j::dof] / normal.norms * weighted[:, j : j + 1]
        correction = used[j] / max(used[j] - share, 1)
        meat += correction * correlation_time(weighted[:, j]) * (rows.T @ rows)
    cov_s = g_inv @ meat @ g_inv
    sigma = np.sqrt(np.diag(cov_s)) / normal.norms
    return BaseFit(method, beta, sigma, noise, normal.condition_number), normal


# --- the physically consistent fit: a convex problem solved by a barrier method -------------------

_NON_NEGATIVE = {"coulomb", "viscous", "armature", "drag_normal", "drag_axial", "drag_linear", "added_mass"}


def _pseudo_inertia(pi10: np.ndarray) -> np.ndarray:
    """``J = [[Σ, h], [hᵀ, m]]`` with ``Σ = ½ tr(I) E − I`` (I about the origin): positive definite
    exactly when the mass, COM and inertia are those of a body of positive density — positive
    mass, positive-definite inertia about the COM with strict triangle inequalities (Wensing, Kim &
    Slotine, IEEE RA-L 2018). Linear in π10."""
    m, h = pi10[0], pi10[1:4]
    xx, xy, yy, xz, yz, zz = pi10[4:10]
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    j = np.zeros((4, 4))
    j[:3, :3] = 0.5 * np.trace(inertia) * np.eye(3) - inertia
    j[:3, 3] = j[3, :3] = h
    j[3, 3] = m
    return j


def _from_pseudo_inertia(j: np.ndarray) -> np.ndarray:
    """The inverse of :func:`_pseudo_inertia`: π10 = (m, h, Ixx, Ixy, Iyy, Ixz, Iyz, Izz)."""
    sigma = j[:3, :3]
    inertia = np.trace(sigma) * np.eye(3) - sigma
    return np.array([j[3, 3], *j[:3, 3], inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2], inertia[1, 2], inertia[2, 2]])


_J_BASIS = np.array([_pseudo_inertia(e) for e in np.eye(10)])
"""∂J/∂π10_k (10, 4, 4): J is linear in the ten inertial parameters."""


def _parameter_scales(robot: Robot, pi: np.ndarray) -> np.ndarray:
    """A scale per parameter (its nominal size, or a floor by kind): the units of the fit's variables
    and of the pull towards the nominal model."""
    floors = dict(
        mass=0.1,
        first_moment=0.01,
        inertia=1e-3,
        buoyancy_mass=0.1,
        buoyancy_moment=0.01,
        coulomb=0.1,
        viscous=0.1,
        armature=1e-3,
        drag_normal=0.1,
        drag_axial=0.1,
        drag_linear=0.1,
        added_mass=0.1,
    )
    return np.array([max(abs(x), floors[i["kind"]]) for x, i in zip(pi, robot.parameter_info)])


def _consistent_fit(robot: Robot, base: BaseParameters, m: np.ndarray, c: np.ndarray, regularisation: float) -> np.ndarray:
    """The physically consistent parameters: minimises ``½‖M E π − c‖² + ½ λ² ‖(π − π₀) / s‖²`` (the
    weighted least-squares objective in its r-row triangular form, and a weak pull to the nominal
    ``π₀`` that fixes what the torques cannot see) subject to every joint's pseudo-inertia ``J_j(π) ≻ 0``
    and ρV, friction, armature and cylinder coefficients ≥ 0 (in air the buoyancy stays 0). The
    problem is convex (a quadratic over linear matrix inequalities); it is solved by the barrier
    method (Boyd & Vandenberghe, *Convex Optimization*, §11.3): Newton steps on
    ``t f − Σ log det J_j − Σ log x_k`` with a feasibility-keeping backtracking line search, ``t`` ×10
    until the duality gap bound ``(number of barrier terms) / t`` is below 1e-8."""
    nominal = robot.parameters
    info = robot.parameter_info
    water = robot.medium["density"] > 0
    scale = _parameter_scales(robot, nominal)
    free = np.array([water or i["kind"] not in ("buoyancy_mass", "buoyancy_moment") for i in info])
    nonneg = np.array([i["kind"] in _NON_NEGATIVE or (water and i["kind"] == "buoyancy_mass") for i in info])[free]
    s = scale[free]
    # Variables x = π_free / s.
    me = m @ base.E
    a = me[:, free] * s
    fixed = me[:, ~free] @ nominal[~free]
    target = c - fixed
    x0_pull = nominal[free] / s
    lam2 = regularisation**2
    h_f = a.T @ a + lam2 * np.eye(a.shape[1])
    g_f0 = -(a.T @ target) - lam2 * x0_pull
    index = np.cumsum(free) - 1
    blocks = index[joint_columns(info, robot.dof, INERTIAL)]  # (dof, 10), among the free variables
    basis = _J_BASIS[None] * s[blocks][:, :, None, None]  # (dof, 10, 4, 4): ∂J_j/∂x
    positive = np.flatnonzero(nonneg)

    def pseudo_inertias(x):
        return np.einsum("ja,jakl->jkl", x[blocks], basis)

    def barrier(x):
        eig = np.linalg.eigvalsh(pseudo_inertias(x))
        xs = x[positive]
        if eig.min() <= 0 or (xs <= 0).any():
            return np.inf
        return -np.log(eig).sum() - np.log(xs).sum()

    def barrier_derivatives(x):
        g = np.zeros_like(x)
        h = np.zeros((x.size, x.size))
        k = np.einsum("jik,jakl->jail", np.linalg.inv(pseudo_inertias(x)), basis)  # J⁻¹ ∂J/∂x_a
        gj = -np.einsum("jaii->ja", k)
        hj = np.einsum("jaik,jbki->jab", k, k)
        for j in range(len(blocks)):
            g[blocks[j]] += gj[j]
            h[np.ix_(blocks[j], blocks[j])] += hj[j]
        xs = x[positive]
        g[positive] -= 1.0 / xs
        h[positive, positive] += 1.0 / xs**2
        return g, h

    # A strictly feasible start: the nominal parameters, nudged inside where they sit on a bound.
    x = x0_pull.copy()
    x[positive] = np.maximum(x[positive], 1e-3)
    for j in range(len(blocks)):
        jm = np.tensordot(x[blocks[j]], basis[j], axes=1)
        low = np.linalg.eigvalsh(jm)[0]
        if low <= 1e-6 * jm[3, 3]:
            x[blocks[j]] = np.linalg.lstsq(basis[j].reshape(10, 16).T, (jm + (1e-6 * jm[3, 3] - low) * np.eye(4)).reshape(16), rcond=None)[0]
    terms = 4 * robot.dof + int(nonneg.sum())
    t = 1.0
    for _ in range(40):
        for _ in range(100):
            gb, hb = barrier_derivatives(x)
            grad = t * (h_f @ x + g_f0) + gb
            hess = t * h_f + hb
            # Jacobi-scaled: the data and the barrier terms differ by many orders of magnitude.
            d = 1.0 / np.sqrt(np.diag(hess))
            step = -d * np.linalg.solve(hess * np.outer(d, d), d * grad)
            decrement = float(-grad @ step)
            if decrement / 2 <= 1e-10:
                break
            # The quadratic's change is exact (t f itself is too large to difference at the end).
            slope = float((h_f @ x + g_f0) @ step)
            curve = float(step @ h_f @ step)
            b0 = barrier(x)
            alpha = 1.0
            while alpha > 1e-12:
                v = barrier(x + alpha * step)
                if np.isfinite(v) and t * (alpha * slope + 0.5 * alpha**2 * curve) + (v - b0) <= -0.25 * alpha * decrement:
                    break
                alpha *= 0.5
            x = x + alpha * step
        if terms / t < 1e-8:
            break
        t *= 10.0
    pi = nominal.copy()
    pi[free] = x * s
    return pi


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


def identify(
    robot: Robot,
    log: Log,
    *,
    held_out: Optional[Log] = None,
    cutoff: float = 2.0,
    base: Optional[BaseParameters] = None,
    max_condition: float = MAX_CONDITION,
    reversal_factor: float = REVERSAL_FACTOR,
    regularisation: float = REGULARISATION,
) -> Identification:
    """Identifies ``robot`` (the nominal model, in the medium of the log) from ``log``: states by
    :func:`estimate_states` (``cutoff`` Hz), the base parameters of ``robot`` (or ``base``), then

    - OLS: every row weight 1; WLS: rows weighted by ``1 / σ_j`` (σ_j the joint's noise from the
      OLS residuals) times the reversal weight (``reversal_factor``); both with standard deviations;
    - the physically consistent fit of the full parameters (log-Cholesky pseudo-inertias, ρV,
      friction, armature and drag coefficients ≥ 0) on the WLS objective with a weak pull
      (``regularisation``) to the nominal parameters, which is what gives ``Identification.robot``.

    The prediction quality is measured on ``held_out`` if given (else on ``log`` itself, and the
    report says so). Raises ``ArgumentError`` when the log does not excite the arm (condition
    number above ``max_condition``, default ``MAX_CONDITION``; a larger ``max_condition`` fits anyway
    and the report carries a warning)."""
    if log.q.shape[1] != robot.dof:
        raise ArgumentError(f"log: expected {robot.dof} joints for {robot.name!r}, got {log.q.shape[1]}")
    states = estimate_states(log, cutoff)
    notes = list(states.notes)
    base = base or base_parameters(robot)
    dof = robot.dof
    y = robot.regressor(states.q, states.qd, states.qdd)[:, base.independent]
    tau = states.tau.reshape(-1)
    ols, _ = _least_squares(y, tau, np.ones_like(tau), dof, "ols")
    cond = ols.condition_number
    if not cond <= min(max_condition, MAX_CONDITION):
        message = (
            f"the trajectory does not excite the arm enough to identify its {base.count} base parameters: condition number "
            f"{cond:.3g} of the column-scaled base regressor, above {min(max_condition, MAX_CONDITION):.3g} "
            "(use bravo7.identify.excitation for a trajectory that does)"
        )
        if not cond <= max_condition:
            raise ArgumentError(f"log: {message} (max_condition)")
        notes.append(f"WARNING: {message}: the standard deviations say which parameters it left poorly determined")
    smoothing = robot.friction["smoothing_velocity"]
    reversal = 1.0 - np.exp(-((states.qd / (reversal_factor * smoothing)) ** 2))
    row_weight = (reversal / np.maximum(ols.noise, 1e-12)).reshape(-1)
    wls, normal = _least_squares(y, tau, row_weight, dof, "wls")
    notes.append(
        f"{(reversal < 0.5).mean():.1%} of the rows lie within {reversal_factor:g} smoothing velocities of a velocity reversal and were weighted down"
    )
    pi = _consistent_fit(robot, base, normal.r * normal.norms, normal.c, regularisation)
    fitted_robot = robot.with_parameters(pi)
    evaluation_states = estimate_states(held_out, cutoff) if held_out is not None else states
    return Identification(
        robot=fitted_robot,
        nominal_robot=robot,
        base=base,
        ols=ols,
        wls=wls,
        consistent_beta=base.beta(pi),
        fitted=prediction_quality(fitted_robot, evaluation_states),
        nominal=prediction_quality(robot, evaluation_states),
        # On the identification log itself its base regressor is at hand.
        wls_fit=base_prediction_quality(robot, base, wls.beta, evaluation_states) if held_out is not None else _quality((y @ wls.beta).reshape(-1, dof), states),
        evaluation="held-out" if held_out is not None else "identification",
        condition_number=cond,
        samples=int(states.t.shape[0]),
        cutoff=cutoff,
        notes=notes,
    )
