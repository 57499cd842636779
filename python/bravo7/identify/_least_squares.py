"""Least squares of the base parameters, ordinary and weighted, with standard deviations (a
sandwich estimator that allows for unequal weights and coloured residuals)."""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import ArgumentError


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
