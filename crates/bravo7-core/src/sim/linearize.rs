//! The linearisation of one simulator step, for MPC, iLQR and estimation: `A = ∂x⁺/∂x` and
//! `B = ∂x⁺/∂τ` of the state `x = [q; q̇]` across one period with the torque held, by the chain rule
//! through the integrator's stages on the analytic derivatives of forward dynamics
//! ([`crate::dynamics::aba_derivatives`]).
//!
//! It is the derivative of what [`super::Simulator::step`] integrates, not of what it does after:
//! torque saturation and the hard end stops are not smooth and are not part of it (a caller that
//! keeps inside the limits, as an optimiser with bounds does, sees neither).

use nalgebra::{DMatrix, DVector};

use super::Integrator;
use crate::data::Data;
use crate::dynamics::derivatives::{mass_times_derivative, nonlinear_effects_derivatives};
use crate::dynamics::{aba, aba_derivatives, mass_matrix};
use crate::error::{bad_argument, check_result, Result};
use crate::math::mul_add;
use crate::model::Model;

/// One step's state and its linearisation, borrowed from the workspace.
#[derive(Debug)]
pub struct StepDerivatives<'d> {
    /// The state after the step, `[q⁺; q̇⁺]` (`2 dof`).
    pub next: &'d DVector<f64>,
    /// `A = ∂x⁺/∂x`, `2 dof × 2 dof`: rows and columns `[q; q̇]`.
    pub a: &'d DMatrix<f64>,
    /// `B = ∂x⁺/∂τ`, `2 dof × dof`.
    pub b: &'d DMatrix<f64>,
}

/// The state after one step of `dt` seconds from positions `q` and velocities `v` with the torque
/// `tau` held, by `integrator` exactly as [`super::Simulator::step`] advances it (before saturation
/// and end stops), and its derivatives `A`, `B`. RK4 costs four [`aba_derivatives`]; semi-implicit
/// Euler one; implicit Euler (friction-implicit, `(M + dt D) Δq̇ = dt M q̈`) one RNEA derivative and
/// one of `M(q) Δq̇`. The adaptive Dormand–Prince has no fixed chain of stages to differentiate and
/// is refused. No allocation.
pub fn step_derivatives<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    dt: f64,
    integrator: Integrator,
) -> Result<StepDerivatives<'d>> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(bad_argument("dt", format!("must be a positive, finite step in seconds, got {dt}")));
    }
    data.check_model(model)?;
    model.check_q("q", q)?;
    model.check_q("qd", v)?;
    model.check_q("tau", tau)?;
    match integrator {
        Integrator::Rk4 => rk4(model, data, q, v, tau, dt)?,
        Integrator::SemiImplicitEuler => semi_implicit_euler(model, data, q, v, tau, dt)?,
        Integrator::ImplicitEuler => implicit_euler(model, data, q, v, tau, dt)?,
        Integrator::DormandPrince { .. } => {
            return Err(bad_argument(
                "integrator",
                "dormand_prince adapts its steps to the state, so one period is no fixed chain of stages to differentiate: use rk4, semi_implicit_euler or implicit_euler",
            ))
        }
    }
    let dv = &data.deriv;
    check_result("step_derivatives", "q, qd, tau, dt", dv.step_a.as_slice())?;
    check_result("step_derivatives", "q, qd, tau, dt", dv.step_b.as_slice())?;
    check_result("step_derivatives", "q, qd, tau, dt", dv.next.as_slice())?;
    Ok(StepDerivatives { next: &dv.next, a: &dv.step_a, b: &dv.step_b })
}

/// Writes `[I | 0]` (the state's derivative by `(x, τ)`, `2n × 3n`) into `m`.
fn state_identity(m: &mut DMatrix<f64>) {
    m.fill(0.0);
    m.fill_diagonal(1.0);
}

/// RK4 as `Simulator::rk4`: `k_s = f(x_s)`, `x₂ = x + h/2 k₁`, `x₃ = x + h/2 k₂`, `x₄ = x + h k₃`,
/// `x⁺ = x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`, and along it `∂k_s = J_s ∂x_s + [0 | G_s]` with
/// `J_s = [0 I; ∂q̈/∂q ∂q̈/∂q̇]`, `G_s = [0; M⁻¹]` at stage `s`.
fn rk4(model: &Model, data: &mut Data, q: &[f64], v: &[f64], tau: &[f64], h: f64) -> Result<()> {
    let n = model.dof();
    {
        let dv = &mut data.deriv;
        dv.stage[..n].copy_from_slice(q);
        dv.stage[n..].copy_from_slice(v);
        dv.next.fill(0.0);
        state_identity(&mut dv.chain[0]);
        dv.chain[2].fill(0.0);
    }
    for (s, (weight, advance)) in [(1.0, 0.5), (2.0, 0.5), (2.0, 1.0), (1.0, 0.0)].into_iter().enumerate() {
        // The stage's state is in `stage`, its derivative by (x, τ) in chain[0].
        let stage = std::mem::take(&mut data.deriv.stage);
        let result = aba_derivatives(model, data, &stage[..n], &stage[n..], tau).map(|_| ());
        data.deriv.stage = stage;
        result?;
        let qdd = &data.dyn_.qdd;
        let dv = &mut data.deriv;
        let [din, dk, acc] = &mut dv.chain;
        // ∂k = J ∂x_s + [0 | M⁻¹]: velocity rows, then acceleration rows.
        dk.rows_mut(0, n).copy_from(&din.rows(n, n));
        mul_add(&mut dk.rows_mut(n, n), 1.0, &dv.dqdd_dq, &din.rows(0, n), 0.0);
        mul_add(&mut dk.rows_mut(n, n), 1.0, &dv.dqdd_dv, &din.rows(n, n), 1.0);
        let mut torque_block = dk.view_mut((n, 2 * n), (n, n));
        torque_block += &dv.minv;
        acc.zip_apply(dk, |a, k| *a += weight * k);
        // k_s = [q̇_s; q̈_s]: the sum and the next stage.
        for i in 0..2 * n {
            let k = if i < n { dv.stage[n + i] } else { qdd[i - n] };
            dv.slope[i] = k;
        }
        // The weighted sum k₁ + 2k₂ + 2k₃ + k₄, added in Simulator::rk4's order.
        for i in 0..2 * n {
            dv.next[i] += weight * dv.slope[i];
        }
        if s < 3 {
            for i in 0..n {
                dv.stage[i] = q[i] + advance * h * dv.slope[i];
                dv.stage[n + i] = v[i] + advance * h * dv.slope[n + i];
            }
            state_identity(din);
            din.zip_apply(dk, |x, k| *x += advance * h * k);
        }
    }
    // The state as Simulator::rk4 ends it, bit for bit.
    let dv = &mut data.deriv;
    for i in 0..2 * n {
        let y = if i < n { q[i] } else { v[i - n] };
        dv.next[i] = y + h / 6.0 * dv.next[i];
    }
    let [_, _, acc] = &mut dv.chain;
    *acc *= h / 6.0;
    for i in 0..2 * n {
        acc[(i, i)] += 1.0;
    }
    dv.step_a.copy_from(&acc.columns(0, 2 * n));
    dv.step_b.copy_from(&acc.columns(2 * n, n));
    Ok(())
}

/// Semi-implicit Euler as `Simulator::semi_implicit_euler`: `q̇⁺ = q̇ + h q̈`, `q⁺ = q + h q̇⁺`.
fn semi_implicit_euler(model: &Model, data: &mut Data, q: &[f64], v: &[f64], tau: &[f64], h: f64) -> Result<()> {
    let n = model.dof();
    aba_derivatives(model, data, q, v, tau)?;
    let qdd = &data.dyn_.qdd;
    let dv = &mut data.deriv;
    for i in 0..n {
        dv.next[n + i] = v[i] + h * qdd[i];
        dv.next[i] = q[i] + h * dv.next[n + i];
    }
    // Velocity rows: [h ∂q̈/∂q, I + h ∂q̈/∂q̇ | h M⁻¹]; position rows: [I | 0] + h × those.
    let (a, b) = (&mut dv.step_a, &mut dv.step_b);
    for (column, source) in [(0, &dv.dqdd_dq), (n, &dv.dqdd_dv)] {
        let mut block = a.view_mut((n, column), (n, n));
        block.copy_from(source);
        block *= h;
    }
    let mut torque_block = b.view_mut((n, 0), (n, n));
    torque_block.copy_from(&dv.minv);
    torque_block *= h;
    for i in 0..n {
        a[(n + i, n + i)] += 1.0;
    }
    position_rows(a, b, n, h);
    Ok(())
}

/// The position rows of a step ending `q⁺ = q + h q̇⁺`: `[I | 0] + h ×` the velocity rows.
fn position_rows(a: &mut DMatrix<f64>, b: &mut DMatrix<f64>, n: usize, h: f64) {
    for c in 0..2 * n {
        for r in 0..n {
            a[(r, c)] = h * a[(n + r, c)] + f64::from(u8::from(r == c));
        }
    }
    for c in 0..n {
        for r in 0..n {
            b[(r, c)] = h * b[(n + r, c)];
        }
    }
}

/// Implicit Euler as `Simulator::implicit_euler`: `K Δq̇ = h M q̈` with `K = M + h D(q̇)`,
/// `q̇⁺ = q̇ + Δq̇`, `q⁺ = q + h q̇⁺`. With `M q̈ = τ − nle(q, q̇)` (friction included in `nle`):
/// `∂Δq̇/∂q = K⁻¹ (−h ∂nle/∂q − ∂(M w)/∂q)`, `∂Δq̇/∂q̇ = K⁻¹ (−h ∂nle/∂q̇ − h diag(D′(q̇) Δq̇))`,
/// `∂Δq̇/∂τ = h K⁻¹`, at `w = Δq̇`.
fn implicit_euler(model: &Model, data: &mut Data, q: &[f64], v: &[f64], tau: &[f64], h: f64) -> Result<()> {
    let n = model.dof();
    let joints = &model.dynamics().joints;
    // The step itself, as the integrator computes it: Δq̇ into next[n..].
    aba(model, data, q, v, tau)?;
    let qdd = std::mem::take(&mut data.dyn_.qdd);
    if let Err(e) = mass_matrix(model, data, q) {
        data.dyn_.qdd = qdd;
        return Err(e);
    }
    let (m, dv) = (&data.dyn_.mass, &mut data.deriv);
    for r in 0..n {
        let mut acc = 0.0;
        for c in 0..n {
            dv.factor[r * n + c] = m[(r, c)];
            acc += m[(r, c)] * qdd[c];
        }
        dv.factor[r * n + r] += h * joints[r].friction.damping(v[r]);
        dv.next[n + r] = h * acc;
    }
    data.dyn_.qdd = qdd;
    if !crate::math::cholesky_in_place(&mut dv.factor, n) {
        return Err(crate::error::invalid("mass matrix", "plus dt times the friction's damping is not positive definite at this state"));
    }
    crate::math::cholesky_substitute(&dv.factor, n, &mut dv.next.as_mut_slice()[n..]);
    for i in 0..n {
        dv.stage[i] = dv.next[n + i]; // Δq̇, kept for ∂(M w)/∂q
        dv.next[n + i] += v[i];
        dv.next[i] = q[i] + h * dv.next[n + i];
    }
    // ∂nle/∂q, ∂nle/∂q̇ (RNEA's derivatives at q̈ = 0), kept in the ABA matrices' room: from here
    // on `dqdd_dq` and `dqdd_dv` hold ∂nle/∂q and ∂nle/∂q̇, and `dtau_dq` then ∂(M w)/∂q.
    nonlinear_effects_derivatives(model, data, q, v)?;
    let dv = &mut data.deriv;
    std::mem::swap(&mut dv.dtau_dq, &mut dv.dqdd_dq);
    std::mem::swap(&mut dv.dtau_dv, &mut dv.dqdd_dv);
    let w = std::mem::take(&mut dv.stage);
    let result = mass_times_derivative(model, data, q, &w[..n]);
    data.deriv.stage = w;
    result?;
    let dv = &mut data.deriv;
    // Velocity rows, column by column: solve K x = rhs.
    for c in 0..3 * n {
        for r in 0..n {
            dv.column[r] = if c < n {
                -h * dv.dqdd_dq[(r, c)] - dv.dtau_dq[(r, c)]
            } else if c < 2 * n {
                let k = c - n;
                let own = if r == k { h * joints[k].friction.damping_slope(v[k]) * dv.stage[k] } else { 0.0 };
                -h * dv.dqdd_dv[(r, k)] - own
            } else {
                h * f64::from(u8::from(r == c - 2 * n))
            };
        }
        crate::math::cholesky_substitute(&dv.factor, n, &mut dv.column);
        for r in 0..n {
            let x = dv.column[r];
            if c < 2 * n {
                dv.step_a[(n + r, c)] = x + f64::from(u8::from(c == n + r));
            } else {
                dv.step_b[(n + r, c - 2 * n)] = x;
            }
        }
    }
    position_rows(&mut dv.step_a, &mut dv.step_b, n, h);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_chains::{presets_and_random_chains, wet_payload, with_friction};
    use crate::model::{presets, Medium};
    use crate::random::Rng;
    use crate::sim::{JointController, LimitMode, SimOptions, Simulator};
    use nalgebra::Vector3;

    /// The state after one `Simulator::step` of `dt` with `tau` held (no saturation, no end stops).
    fn simulated(model: &Model, x: &[f64], tau: &[f64], dt: f64, integrator: Integrator) -> DVector<f64> {
        let n = model.dof();
        let options = SimOptions { dt, integrator, limits: LimitMode::Ignore, saturate: false, max_speed: 1e12, record_energy: false };
        let mut sim = Simulator::new(model, &x[..n], &x[n..], options).unwrap();
        let mut controller = JointController::constant(model, tau.to_vec()).unwrap();
        sim.step(&mut controller).unwrap();
        DVector::from_iterator(2 * n, sim.q().iter().chain(sim.v()).copied())
    }

    /// Five-point central differences of `f` by every coordinate of `z`, step `h`.
    fn central(z: &[f64], h: f64, f: impl FnMut(&[f64]) -> DVector<f64>) -> DMatrix<f64> {
        crate::math::five_point_jacobian(z, 0..z.len(), h, f)
    }

    /// The worst entry of `|analytic − fd| / (|analytic| + 1e-3 max |analytic|)`.
    fn worst(analytic: &DMatrix<f64>, fd: &DMatrix<f64>) -> f64 {
        let floor = 1e-3 * analytic.amax();
        analytic.iter().zip(fd.iter()).map(|(a, f)| (a - f).abs() / (a.abs() + floor)).fold(0.0, f64::max)
    }

    /// The step runs ABA four times, whose rounding limits the differences as in
    /// `dynamics::derivatives` (measured on a `bravo7` state: 1e-2 → 8e-5 truncation, 3e-3 → 8e-7,
    /// 1e-3 → 1.2e-6, 1e-4 → 1.2e-5 rounding).
    const TOLERANCE: f64 = 1e-5;

    /// `[A | B]` of every fixed-step integrator against five-point differences of `Simulator::step`
    /// itself by `(q, q̇, τ)` (h = 1e-3; where that misses, the better of 3e-3 and 1e-4, counted:
    /// the drag's kink, see `dynamics::derivatives`), and the state against the step's, bit for bit:
    /// 40 states per preset, environment and integrator, 10 per random chain, at dt = 5 ms. Negative
    /// check: RK4's linearisation is not implicit Euler's step's.
    #[test]
    fn step_derivatives_match_differences_of_the_simulator_step() {
        let mut rng = Rng::new(89);
        let dt = 5e-3;
        let (mut states, mut other_step, mut told_apart, mut apart_checks) = (0, 0, 0, 0);
        for base in presets_and_random_chains(&mut Rng::new(89)) {
            let n = base.dof();
            let air = with_friction(&base, 1.3, 0.7, 0.05);
            let fresh = base.clone().with_medium(Medium::fresh_water()).unwrap().with_payload(Some(wet_payload())).unwrap();
            let sea = with_friction(&base, 1.3, 0.7, 0.05)
                .with_medium(Medium { current: Vector3::new(0.3, -0.2, 0.05), ..Medium::sea_water() })
                .unwrap();
            for model in [air, fresh, sea] {
                let mut data = Data::new(&model);
                let count = if model.name() == "random" { 10 } else { 40 };
                for _ in 0..count {
                    let mut z = vec![0.0; 3 * n];
                    rng.fill_uniform(&mut z, -2.0, 2.0);
                    for t in &mut z[2 * n..] {
                        *t *= 3.0;
                    }
                    // Velocities outside the smooth Coulomb term's knee (|q̇| ≥ 0.3 rad/s, v_s = 0.05),
                    // whose high derivatives spoil the differences there.
                    for v in &mut z[n..2 * n] {
                        *v = v.signum() * (0.3 + 0.85 * v.abs());
                    }
                    let (x, tau) = z.split_at(2 * n);
                    for integrator in [Integrator::Rk4, Integrator::SemiImplicitEuler, Integrator::ImplicitEuler] {
                        let d = step_derivatives(&model, &mut data, &x[..n], &x[n..], tau, dt, integrator).unwrap();
                        assert_eq!(d.next, &simulated(&model, x, tau, dt, integrator), "{} {}", model.name(), integrator.name());
                        let mut ab = DMatrix::zeros(2 * n, 3 * n);
                        ab.columns_mut(0, 2 * n).copy_from(d.a);
                        ab.columns_mut(2 * n, n).copy_from(d.b);
                        let step = |z: &[f64]| simulated(&model, &z[..2 * n], &z[2 * n..], dt, integrator);
                        let mut e = worst(&ab, &central(&z, 1e-3, step));
                        if e >= TOLERANCE {
                            other_step += 1;
                            e = worst(&ab, &central(&z, 3e-3, step)).min(worst(&ab, &central(&z, 1e-4, step)));
                        }
                        assert!(e < TOLERANCE, "{} {}: {e:e}", model.name(), integrator.name());
                        if integrator == Integrator::Rk4 && states % 50 == 0 {
                            let implicit = |z: &[f64]| simulated(&model, &z[..2 * n], &z[2 * n..], dt, Integrator::ImplicitEuler);
                            told_apart += usize::from(worst(&ab, &central(&z, 1e-3, implicit)) > TOLERANCE);
                            apart_checks += 1;
                        }
                        states += 1;
                    }
                }
            }
        }
        assert_eq!(states, 3 * 3 * (presets::PRESET_NAMES.len() * 40 + 8 * 10));
        assert!(other_step * 100 < states, "{other_step} of {states}");
        assert!(
            apart_checks > 10 && told_apart == apart_checks,
            "RK4's linearisation matched implicit Euler's step: {told_apart} of {apart_checks} told apart"
        );
        eprintln!("step derivatives: {states} states, {other_step} at another step, {told_apart} told apart");
    }

    /// Inside the smooth Coulomb term's knee, where the friction-implicit step's `D′(q̇)` term matters
    /// (a wide knee, `v_s = 0.5` rad/s, and `|q̇| < 0.4`: `D′` is then ~`F_c / v_s²`): the implicit
    /// Euler linearisation against differences of the simulator's step, 200 states of every preset.
    /// Negative check: the same model with a ten times narrower knee is not it. (RK4 does not use
    /// `D′`; its friction slope is `rnea_derivatives`' ∂τ/∂q̇, checked in the knee by
    /// `dynamics::derivatives`.)
    #[test]
    fn the_friction_knee_is_linearised() {
        let mut rng = Rng::new(101);
        let dt = 5e-3;
        for name in presets::PRESET_NAMES {
            let base = presets::by_name(name).unwrap().unwrap();
            let n = base.dof();
            let knee = |v_s: f64| with_friction(&base, 2.0, 0.3, v_s);
            let (model, narrow) = (knee(0.5), knee(0.05));
            let mut data = Data::new(&model);
            let mut told_apart = 0;
            for _ in 0..200 {
                let mut z = vec![0.0; 3 * n];
                rng.fill_uniform(&mut z, -2.0, 2.0);
                for v in &mut z[n..2 * n] {
                    *v *= 0.2;
                }
                let (x, tau) = z.split_at(2 * n);
                let integrator = Integrator::ImplicitEuler;
                let d = step_derivatives(&model, &mut data, &x[..n], &x[n..], tau, dt, integrator).unwrap();
                let mut ab = DMatrix::zeros(2 * n, 3 * n);
                ab.columns_mut(0, 2 * n).copy_from(d.a);
                ab.columns_mut(2 * n, n).copy_from(d.b);
                let step = |z: &[f64]| simulated(&model, &z[..2 * n], &z[2 * n..], dt, integrator);
                let e = worst(&ab, &central(&z, 1e-4, step));
                assert!(e < TOLERANCE, "{name} {}: {e:e}", integrator.name());
                let other = |z: &[f64]| simulated(&narrow, &z[..2 * n], &z[2 * n..], dt, integrator);
                told_apart += usize::from(worst(&ab, &central(&z, 1e-4, other)) > TOLERANCE);
            }
            assert_eq!(told_apart, 200, "{name}");
        }
    }

    /// A non-positive or non-finite step, and the adaptive integrator, are refused by name.
    #[test]
    fn step_derivatives_refuse_what_they_cannot_differentiate() {
        let model = presets::bravo7().unwrap();
        let mut data = Data::new(&model);
        let zeros = vec![0.0; model.dof()];
        for dt in [0.0, -1e-3, f64::NAN] {
            let e = step_derivatives(&model, &mut data, &zeros, &zeros, &zeros, dt, Integrator::Rk4).unwrap_err().to_string();
            assert!(e.contains("dt"), "{e}");
        }
        let adaptive = Integrator::DormandPrince { rtol: 1e-6, atol: 1e-8 };
        let e = step_derivatives(&model, &mut data, &zeros, &zeros, &zeros, 1e-3, adaptive).unwrap_err().to_string();
        assert!(e.contains("integrator") && e.contains("rk4"), "{e}");
        let e = step_derivatives(&model, &mut data, &zeros, &zeros, &zeros[1..], 1e-3, Integrator::Rk4).unwrap_err().to_string();
        assert!(e.contains("tau"), "{e}");
    }
}
