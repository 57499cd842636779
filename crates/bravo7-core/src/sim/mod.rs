//! Simulation: the state `(q, q̇)` integrated through forward dynamics ([`crate::dynamics::aba`]),
//! with a controller sampled once per control period.
//!
//! # Time stepping
//! The controller is evaluated at the start of each period of `dt` seconds and its torque held
//! over the period (a zero-order hold, as a digital controller at `1/dt` Hz). The integrator then
//! advances the state across the period: one step of fixed-step RK4, one step of semi-implicit
//! Euler (`v += dt q̈(q, v); q += dt v`), or as many adaptive Dormand–Prince 5(4) steps as its
//! tolerances need (the step size carries over from period to period). Output is recorded at every
//! period boundary, so all integrators give samples at `t = 0, dt, 2 dt, …`.
//!
//! Semi-implicit Euler is symplectic for a constant mass matrix and conservative forces only. In
//! `(q, q̇)` with a configuration-dependent `M(q)` and velocity-dependent forces it is explicit Euler
//! on those forces: its energy error is bounded for small motions about a stable posture (tested),
//! but fast motion of the light wrist can make it diverge where RK4 does not.
//!
//! # Actuators and limits
//! With `saturate`, commanded torques are clipped to the joints' effort limits before they are
//! applied (the actuators' model; the result counts the clipped periods). With
//! [`LimitMode::HardStop`], a joint that ends a period beyond a position limit is put back on it and
//! its velocity into the stop is removed (a perfectly inelastic end stop); with
//! [`LimitMode::Ignore`] the limits play no part.
//!
//! # Divergence
//! After every period the state is checked: a non-finite value, or a joint faster than
//! `max_speed`, stops the run with [`Error::Diverged`] naming the time and the joint. So does a
//! non-finite torque from the controller, and an adaptive step that collapses (below 1e-12 s, or more
//! than [`MAX_SUBSTEPS`] steps in one period).

pub mod control;
pub mod trajectory;

use crate::data::Data;
use crate::dynamics::{aba, energy};
use crate::error::{bad_argument, Error, Result};
use crate::model::Model;

pub use control::{ControlLaw, Controller, JointController, WithModel};
pub use trajectory::{cartesian_line, LineOptions, Quintic, Reference, SampledPath};

/// How the state is advanced over a control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Classic fourth-order Runge–Kutta, one step per period.
    Rk4,
    /// Semi-implicit Euler, one step per period: first order, cheap (one evaluation); see the
    /// module docs for when its energy error stays bounded.
    SemiImplicitEuler,
    /// Euler, linearly implicit in the joint friction (as MuJoCo's `implicitfast` treats joint
    /// damping): `(M + dt D) Δq̇ = dt M q̈(q, q̇)` with `D = ∂τ_friction/∂q̇`, then `q += dt q̇`. One ABA
    /// and one CRBA per period; stable for the stiff actuator friction of `bravo7_mk2` at 1 kHz,
    /// where the explicit integrators diverge. First order.
    ImplicitEuler,
    /// Adaptive Dormand–Prince 5(4): a step is kept when the RMS over the state of
    /// `error / (atol + rtol · max(|y|, |y_new|))` is at most 1 (Hairer's norm).
    DormandPrince {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (rad, rad/s).
        atol: f64,
    },
}

/// What the joints' position limits do.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LimitMode {
    /// The limits play no part.
    Ignore,
    /// Perfectly inelastic end stops (see the module docs).
    HardStop,
}

/// Simulation settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimOptions {
    /// Control period and output spacing, s (default 1e-3).
    pub dt: f64,
    /// The integrator (default RK4).
    pub integrator: Integrator,
    /// Position limits (default hard stops).
    pub limits: LimitMode,
    /// Clip torques to the effort limits (default true).
    pub saturate: bool,
    /// Joint speed taken as divergence, rad/s or m/s (default 1000).
    pub max_speed: f64,
    /// Record the total energy at every sample (default false).
    pub record_energy: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            dt: 1e-3,
            integrator: Integrator::Rk4,
            limits: LimitMode::HardStop,
            saturate: true,
            max_speed: 1e3,
            record_energy: false,
        }
    }
}

/// A recorded run: samples at `t = k dt` for `k = 0 ..= round(t_end / dt)`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimResult {
    /// Times, s (samples).
    pub t: Vec<f64>,
    /// Positions, samples × dof, row-major.
    pub q: Vec<f64>,
    /// Velocities, samples × dof.
    pub v: Vec<f64>,
    /// Torques applied from each sample to the next (after saturation), samples × dof; the last row
    /// is the controller's command at the final state.
    pub tau: Vec<f64>,
    /// Total energy (kinetic + gravity and buoyancy potential) per sample, J; empty unless recorded.
    pub energy: Vec<f64>,
    /// Control periods in which at least one torque was clipped.
    pub saturated_periods: usize,
    /// Hard-stop events (a joint put back on a limit).
    pub limit_stops: usize,
    /// Forward-dynamics evaluations.
    pub evaluations: usize,
}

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

/// Dormand–Prince steps allowed in one control period before the run is declared diverged (a
/// stiff or violent system would otherwise grind on with ever smaller steps).
pub const MAX_SUBSTEPS: usize = 10_000;

/// A simulation in progress: the model, its workspace and the state. [`Simulator::step`] advances one
/// control period without allocating.
pub struct Simulator<'m> {
    model: &'m Model,
    data: Data,
    options: SimOptions,
    t: f64,
    periods: u64,
    /// State `[q; v]`.
    y: Vec<f64>,
    tau: Vec<f64>,
    /// Stage derivatives `k_i = [v; q̈]`, 7 × 2n (the implicit step keeps its matrix here too).
    k: Vec<f64>,
    stage: Vec<f64>,
    y_new: Vec<f64>,
    /// Dormand–Prince step size carried between periods, s.
    h: f64,
    saturated_periods: usize,
    limit_stops: usize,
    evaluations: usize,
}

impl<'m> Simulator<'m> {
    /// A simulator at `t = 0` in state `(q0, v0)`.
    pub fn new(model: &'m Model, q0: &[f64], v0: &[f64], options: SimOptions) -> Result<Self> {
        let n = model.dof();
        model.check_q("q0", q0)?;
        crate::error::check_vector("qd0", v0, n)?;
        validate(&options)?;
        if options.limits == LimitMode::HardStop {
            for (i, (x, j)) in q0.iter().zip(model.joints()).enumerate() {
                if *x < j.limits.lower || *x > j.limits.upper {
                    return Err(bad_argument(
                        "q0",
                        format!("element [{i}] = {x} is outside joint {} ({})'s limits [{}, {}]; with hard stops the start must be within them (or ignore the limits)", i + 1, j.name, j.limits.lower, j.limits.upper),
                    ));
                }
            }
        }
        let mut y = Vec::with_capacity(2 * n);
        y.extend_from_slice(q0);
        y.extend_from_slice(v0);
        Ok(Simulator {
            model,
            data: Data::new(model),
            options,
            t: 0.0,
            periods: 0,
            y,
            tau: vec![0.0; n],
            k: vec![0.0; (14 * n).max(2 * n + n * n + n)],
            stage: vec![0.0; 2 * n],
            y_new: vec![0.0; 2 * n],
            h: options.dt,
            saturated_periods: 0,
            limit_stops: 0,
            evaluations: 0,
        })
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Joint positions, dof.
    pub fn q(&self) -> &[f64] {
        &self.y[..self.model.dof()]
    }

    /// Joint velocities, dof.
    pub fn v(&self) -> &[f64] {
        &self.y[self.model.dof()..]
    }

    /// The torque applied over the last period (after saturation), dof.
    pub fn torque(&self) -> &[f64] {
        &self.tau
    }

    /// The workspace, for extra dynamics calls between steps (energy, FK, ...).
    pub fn data_mut(&mut self) -> &mut Data {
        &mut self.data
    }

    /// Evaluates `controller` at the current state and saturates its torque (as `step` does) without
    /// advancing; the torque is then in [`Simulator::torque`].
    pub fn command(&mut self, controller: &mut dyn Controller) -> Result<()> {
        self.apply_command(controller, false)
    }

    /// The controller's torque, saturated; `count` says whether clipping counts as a saturated period.
    fn apply_command(&mut self, controller: &mut dyn Controller, count: bool) -> Result<()> {
        let n = self.model.dof();
        let (q, v) = self.y.split_at(n);
        controller.torque(self.model, &mut self.data, self.t, q, v, &mut self.tau)?;
        if let Some(i) = self.tau.iter().position(|x| !x.is_finite()) {
            return Err(Error::Diverged {
                time: self.t,
                reason: format!("the controller's torque for joint {} is {}", i + 1, self.tau[i]),
            });
        }
        if self.options.saturate {
            let mut clipped = false;
            for (x, j) in self.tau.iter_mut().zip(self.model.joints()) {
                let e = j.limits.effort;
                if x.abs() > e {
                    *x = x.clamp(-e, e);
                    clipped = true;
                }
            }
            self.saturated_periods += (clipped && count) as usize;
        }
        Ok(())
    }

    /// Advances one control period: the controller's torque, held, integrated; then the end stops
    /// and the divergence check. No allocation (unless an error is returned).
    pub fn step(&mut self, controller: &mut dyn Controller) -> Result<()> {
        self.apply_command(controller, true)?;
        let dt = self.options.dt;
        match self.options.integrator {
            Integrator::Rk4 => self.rk4(dt)?,
            Integrator::SemiImplicitEuler => self.semi_implicit_euler(dt)?,
            Integrator::ImplicitEuler => self.implicit_euler(dt)?,
            Integrator::DormandPrince { rtol, atol } => self.dormand_prince(dt, rtol, atol)?,
        }
        self.periods += 1;
        self.t = self.periods as f64 * dt; // not a running sum: no drift of the sample times
        if self.options.limits == LimitMode::HardStop {
            self.hard_stops();
        }
        self.check_divergence()
    }

    /// `out = [v; q̈(q, v, τ)]` for the state `y`.
    fn derivative(model: &Model, data: &mut Data, y: &[f64], tau: &[f64], out: &mut [f64], evaluations: &mut usize) -> Result<()> {
        let n = model.dof();
        let (q, v) = y.split_at(n);
        let a = aba(model, data, q, v, tau)?;
        out[..n].copy_from_slice(v);
        out[n..].copy_from_slice(a.as_slice());
        *evaluations += 1;
        Ok(())
    }

    fn rk4(&mut self, h: f64) -> Result<()> {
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

    fn semi_implicit_euler(&mut self, h: f64) -> Result<()> {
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

    fn implicit_euler(&mut self, h: f64) -> Result<()> {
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

    fn dormand_prince(&mut self, period: f64, rtol: f64, atol: f64) -> Result<()> {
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

    fn hard_stops(&mut self) {
        let n = self.model.dof();
        for (i, j) in self.model.joints().iter().enumerate() {
            let (q, v) = (self.y[i], self.y[n + i]);
            if q < j.limits.lower {
                self.y[i] = j.limits.lower;
                self.y[n + i] = v.max(0.0);
                self.limit_stops += 1;
            } else if q > j.limits.upper {
                self.y[i] = j.limits.upper;
                self.y[n + i] = v.min(0.0);
                self.limit_stops += 1;
            }
        }
    }

    fn check_divergence(&self) -> Result<()> {
        let n = self.model.dof();
        for (i, x) in self.y.iter().enumerate() {
            let (what, joint) = if i < n { ("position", i) } else { ("velocity", i - n) };
            if !x.is_finite() {
                return Err(Error::Diverged { time: self.t, reason: format!("the {what} of joint {} is {x}", joint + 1) });
            }
            if i >= n && x.abs() > self.options.max_speed {
                return Err(Error::Diverged {
                    time: self.t,
                    reason: format!("joint {} moves at {x:.4e} rad/s, beyond max_speed = {:e}", joint + 1, self.options.max_speed),
                });
            }
        }
        Ok(())
    }

    /// Counters so far: (saturated periods, hard-stop events, forward-dynamics evaluations).
    pub fn counters(&self) -> (usize, usize, usize) {
        (self.saturated_periods, self.limit_stops, self.evaluations)
    }
}

/// Solves `A x = b` in place for a symmetric positive definite `A` (`n × n`, row-major; overwritten
/// by its Cholesky factor), `b` becoming `x`. `None` if `A` is not positive definite. No allocation.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> Option<()> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    Some(())
}

fn validate(o: &SimOptions) -> Result<()> {
    if !(o.dt > 0.0 && o.dt.is_finite()) {
        return Err(bad_argument("dt", format!("expected a finite step > 0 s, got {}", o.dt)));
    }
    if !(o.max_speed > 0.0) {
        return Err(bad_argument("max_speed", format!("expected > 0, got {}", o.max_speed)));
    }
    if let Integrator::DormandPrince { rtol, atol } = o.integrator {
        if !(rtol > 0.0 && rtol.is_finite() && atol > 0.0 && atol.is_finite()) {
            return Err(bad_argument("rtol/atol", format!("expected finite tolerances > 0, got rtol = {rtol}, atol = {atol}")));
        }
    }
    Ok(())
}

/// Simulates from `(q0, v0)` for `t_end` seconds under `controller`, recording every control
/// period. The output is allocated once; the loop does not allocate.
pub fn simulate(
    model: &Model,
    q0: &[f64],
    v0: &[f64],
    t_end: f64,
    controller: &mut dyn Controller,
    options: &SimOptions,
) -> Result<SimResult> {
    if !(t_end >= 0.0 && t_end.is_finite()) {
        return Err(bad_argument("t_end", format!("expected a finite duration ≥ 0 s, got {t_end}")));
    }
    let mut sim = Simulator::new(model, q0, v0, *options)?;
    let n = model.dof();
    let steps_f = (t_end / options.dt).round();
    // The output is 3 × dof + 2 doubles per sample: refuse what cannot be held rather than abort.
    let too_long = || {
        bad_argument(
            "t_end",
            format!(
                "t_end / dt = {steps_f:e} samples of {n} joints is more output than can be held; simulate in pieces with Simulator::step"
            ),
        )
    };
    if steps_f > 1e10 {
        return Err(too_long());
    }
    let steps = steps_f as usize;
    let samples = steps + 1;
    let mut out = SimResult::default();
    let energy_samples = if options.record_energy { samples } else { 0 };
    out.t.try_reserve_exact(samples).map_err(|_| too_long())?;
    for series in [&mut out.q, &mut out.v, &mut out.tau] {
        series.try_reserve_exact(samples * n).map_err(|_| too_long())?;
    }
    out.energy.try_reserve_exact(energy_samples).map_err(|_| too_long())?;
    for k in 0..samples {
        if k < steps {
            sim.step(controller)?;
        } else {
            sim.command(controller)?; // the command at the final state, for the last row
        }
        // The torque just applied belongs to the sample before this step: record the state first.
        if k == 0 {
            out.t.push(0.0);
            out.q.extend_from_slice(q0);
            out.v.extend_from_slice(v0);
            if options.record_energy {
                out.energy.push(energy(model, &mut sim.data, q0, v0)?.total());
            }
        }
        if k < steps {
            out.tau.extend_from_slice(&sim.tau);
            out.t.push((k + 1) as f64 * options.dt);
            out.q.extend_from_slice(sim.q());
            out.v.extend_from_slice(sim.v());
            if options.record_energy {
                let (q, v) = sim.y.split_at(n);
                out.energy.push(energy(model, &mut sim.data, q, v)?.total());
            }
        } else {
            out.tau.extend_from_slice(&sim.tau);
        }
    }
    (out.saturated_periods, out.limit_stops, out.evaluations) = sim.counters();
    Ok(out)
}
