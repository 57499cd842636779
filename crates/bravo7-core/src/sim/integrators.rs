//! The integrators of [`Simulator::step`]: RK4, semi-implicit Euler, friction-implicit Euler and
//! adaptive Dormand–Prince 5(4), each over one control period with the torque held.

use super::{Simulator, MAX_SUBSTEPS};
use crate::data::Data;
use crate::dynamics::aba;
use crate::error::{Error, Result};
use crate::model::Model;

// Dormand–Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Nørsett & Wanner, Solving ODEs I, Table 5.2).
// The nodes c = (0, 1/5, 3/10, 4/5, 8/9, 1, 1) are not needed: the torque is held over the period,
// so the derivative does not depend on time.
const DP_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// Fifth-order weights (= the last row of `DP_A`: first same as last).
const DP_B: [f64; 7] = [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0, 0.0];
/// Fifth- minus fourth-order weights: the error estimate.
const DP_E: [f64; 7] = [
    35.0 / 384.0 - 5179.0 / 57600.0,
    0.0,
    500.0 / 1113.0 - 7571.0 / 16695.0,
    125.0 / 192.0 - 393.0 / 640.0,
    -2187.0 / 6784.0 + 92097.0 / 339200.0,
    11.0 / 84.0 - 187.0 / 2100.0,
    -1.0 / 40.0,
];

impl<'m> Simulator<'m> {
    /// `out = [v; q̈(q, v, τ)]` for the state `y`.
    pub(super) fn derivative(
        model: &Model,
        data: &mut Data,
        y: &[f64],
        tau: &[f64],
        out: &mut [f64],
        evaluations: &mut usize,
    ) -> Result<()> {
        let n = model.dof();
        let (q, v) = y.split_at(n);
        let a = aba(model, data, q, v, tau)?;
        out[..n].copy_from_slice(v);
        out[n..].copy_from_slice(a.as_slice());
        *evaluations += 1;
        Ok(())
    }

    pub(super) fn rk4(&mut self, h: f64) -> Result<()> {
        let m = self.y.len();
        let (model, data, tau, ev) = (self.model, &mut self.data, &self.tau, &mut self.evaluations);
        let (k1, rest) = self.k.split_at_mut(m);
        let (k2, rest) = rest.split_at_mut(m);
        let (k3, rest) = rest.split_at_mut(m);
        let k4 = &mut rest[..m];
        Self::derivative(model, data, &self.y, tau, k1, ev)?;
        for i in 0..m {
            self.stage[i] = self.y[i] + 0.5 * h * k1[i];
        }
        Self::derivative(model, data, &self.stage, tau, k2, ev)?;
        for i in 0..m {
            self.stage[i] = self.y[i] + 0.5 * h * k2[i];
        }
        Self::derivative(model, data, &self.stage, tau, k3, ev)?;
        for i in 0..m {
            self.stage[i] = self.y[i] + h * k3[i];
        }
        Self::derivative(model, data, &self.stage, tau, k4, ev)?;
        for i in 0..m {
            self.y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        Ok(())
    }

    pub(super) fn semi_implicit_euler(&mut self, h: f64) -> Result<()> {
        let n = self.model.dof();
        let m = 2 * n;
        let k1 = &mut self.k[..m];
        Self::derivative(self.model, &mut self.data, &self.y, &self.tau, k1, &mut self.evaluations)?;
        for i in 0..n {
            self.y[n + i] += h * k1[n + i];
            self.y[i] += h * self.y[n + i];
        }
        Ok(())
    }

    pub(super) fn implicit_euler(&mut self, h: f64) -> Result<()> {
        let n = self.model.dof();
        let (k1, rest) = self.k.split_at_mut(2 * n);
        Self::derivative(self.model, &mut self.data, &self.y, &self.tau, k1, &mut self.evaluations)?;
        let (q, v) = self.y.split_at(n);
        let m = crate::dynamics::mass_matrix(self.model, &mut self.data, q)?;
        // rest[..n²] ← M + h D (row-major), rest[n²..n² + n] ← h M q̈.
        let (a, tail) = rest.split_at_mut(n * n);
        let rhs = &mut tail[..n];
        let joints = &self.model.dynamics().joints;
        for r in 0..n {
            let mut acc = 0.0;
            for c in 0..n {
                a[r * n + c] = m[(r, c)];
                acc += m[(r, c)] * k1[n + c];
            }
            a[r * n + r] += h * joints[r].friction.damping(v[r]);
            rhs[r] = h * acc;
        }
        cholesky_solve(a, rhs, n).ok_or_else(|| Error::Diverged { time: self.t, reason: "M + dt·D is not positive definite".into() })?;
        for i in 0..n {
            self.y[n + i] += rhs[i];
            self.y[i] += h * self.y[n + i];
        }
        Ok(())
    }

    pub(super) fn dormand_prince(&mut self, period: f64, rtol: f64, atol: f64) -> Result<()> {
        let m = self.y.len();
        let start = self.t;
        let mut done = 0.0;
        let mut fresh = true; // k_1 must be evaluated (first step of the period; FSAL after that)
        let mut substeps = 0;
        while period - done > 1e-12 * period {
            let remaining = period - done;
            substeps += 1;
            if substeps > MAX_SUBSTEPS {
                return Err(Error::Diverged {
                    time: start + done,
                    reason: format!("the adaptive integrator needed more than {MAX_SUBSTEPS} steps in one period (step {:.3e} s): the dynamics are too stiff or too violent for rtol = {rtol:e}, atol = {atol:e}", self.h),
                });
            }
            // A step that would leave a sliver of the period is stretched to finish it (by < 1 %).
            let h = if self.h >= 0.99 * remaining { remaining } else { self.h };
            if self.h < 1e-12 {
                return Err(Error::Diverged {
                    time: start + done,
                    reason: format!("the adaptive step fell to {:.3e} s (the dynamics are too stiff or too violent for rtol = {rtol:e}, atol = {atol:e})", self.h),
                });
            }
            if fresh {
                let (k1, _) = self.k.split_at_mut(m);
                Self::derivative(self.model, &mut self.data, &self.y, &self.tau, k1, &mut self.evaluations)?;
                fresh = false;
            }
            for s in 1..7 {
                for i in 0..m {
                    let mut acc = 0.0;
                    for (j, a) in DP_A[s][..s].iter().enumerate() {
                        acc += a * self.k[j * m + i];
                    }
                    self.stage[i] = self.y[i] + h * acc;
                }
                let (_, ks) = self.k.split_at_mut(s * m);
                Self::derivative(self.model, &mut self.data, &self.stage, &self.tau, &mut ks[..m], &mut self.evaluations)?;
            }
            // The seventh stage is evaluated at the fifth-order solution, which is self.stage.
            let mut err = 0.0;
            for i in 0..m {
                let mut e = 0.0;
                let mut b = 0.0;
                for j in 0..7 {
                    e += DP_E[j] * self.k[j * m + i];
                    b += DP_B[j] * self.k[j * m + i];
                }
                self.y_new[i] = self.y[i] + h * b;
                let scale = atol + rtol * self.y[i].abs().max(self.y_new[i].abs());
                err += (h * e / scale).powi(2);
            }
            let err = (err / m as f64).sqrt();
            if !err.is_finite() {
                self.h = 0.25 * h;
                fresh = true;
                continue;
            }
            let factor = if err == 0.0 { 5.0 } else { (0.9 * err.powf(-0.2)).clamp(0.2, 5.0) };
            if err <= 1.0 {
                self.y.copy_from_slice(&self.y_new);
                done += h;
                // First same as last: k_7 is k_1 of the next step.
                self.k.copy_within(6 * m..7 * m, 0);
                // Only grow the step from a full step (a step cut short by the period end says little).
                if h >= self.h * (1.0 - 1e-12) {
                    self.h = h * factor;
                }
            } else {
                self.h = h * factor.min(1.0);
            }
        }
        Ok(())
    }
}

/// Solves `A x = b` in place for a symmetric positive definite `A` (`n × n`, row-major; overwritten
/// by its Cholesky factor), `b` becoming `x`. `None` if `A` is not positive definite. No allocation.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> Option<()> {
    if !crate::math::cholesky_in_place(a, n) {
        return None;
    }
    crate::math::cholesky_substitute(a, n, b);
    Some(())
}
