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
mod integrators;
mod linearize;
pub mod trajectory;

use crate::data::Data;
use crate::dynamics::energy;
use crate::error::{bad_argument, Error, Result};
use crate::model::Model;

pub use control::{ControlLaw, Controller, JointController, WithModel};
pub use linearize::{step_derivatives, StepDerivatives};
pub use trajectory::{cartesian_line, cartesian_line_interruptible, LineOptions, Quintic, Reference, SampledPath};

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

impl Integrator {
    /// The integrator a model needs at a millisecond's step (what "auto" stands for, in the binding's
    /// `simulate` and the virtual arm's default): implicit Euler when the model's joint friction is
    /// on and not zero (its smooth Coulomb term, `F_c / v_s` steep at rest, is stiff for an explicit
    /// method at a millisecond: `bravo7_mk2` diverges under RK4 in 3 ms), RK4 otherwise.
    pub fn for_model(model: &Model) -> Integrator {
        let env = model.environment();
        let stiff = env.friction_enabled && env.friction.iter().any(|f| f.coulomb > 0.0 || f.viscous > 0.0);
        if stiff {
            Integrator::ImplicitEuler
        } else {
            Integrator::Rk4
        }
    }

    /// The integrator's name as the binding and the command line spell it: `"rk4"`,
    /// `"semi_implicit_euler"`, `"implicit_euler"`, `"dormand_prince"`.
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Rk4 => "rk4",
            Integrator::SemiImplicitEuler => "semi_implicit_euler",
            Integrator::ImplicitEuler => "implicit_euler",
            Integrator::DormandPrince { .. } => "dormand_prince",
        }
    }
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
                        format!("element [{i}] = {x} is outside joint {} ({})'s limits [{}, {}]; with hard stops the start must be within them (or simulate without the limits: `SimOptions::limits = LimitMode::Ignore`, in Python `joint_limits=\"ignore\"`)", i + 1, j.name, j.limits.lower, j.limits.upper),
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

    /// Puts the state back to `(q, v)` (dof values each) without moving the time: what a caller that
    /// refuses a step it has taken does (the virtual arm's workspace restrictions). Errors, with
    /// nothing changed: a wrong length or a non-finite value. No allocation.
    pub fn set_state(&mut self, q: &[f64], v: &[f64]) -> Result<()> {
        let n = self.model.dof();
        crate::error::check_vector("q", q, n)?;
        crate::error::check_vector("v", v, n)?;
        self.y[..n].copy_from_slice(q);
        self.y[n..].copy_from_slice(v);
        Ok(())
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
        let integrated = match self.options.integrator {
            Integrator::Rk4 => self.rk4(dt),
            Integrator::SemiImplicitEuler => self.semi_implicit_euler(dt),
            Integrator::ImplicitEuler => self.implicit_euler(dt),
            Integrator::DormandPrince { rtol, atol } => self.dormand_prince(dt, rtol, atol),
        };
        // A state that blows up inside a step (an intermediate stage's velocity overflowing, a torque
        // of 1e300 unsaturated) reaches the dynamics as a non-finite input or overflows them: that is
        // the run diverging, and is reported as every other divergence is.
        integrated.map_err(|e| match e {
            Error::NonFinite { .. } | Error::NonFiniteResult { .. } => {
                Error::Diverged { time: self.t, reason: format!("the state blew up within the step: {e}") }
            }
            other => other,
        })?;
        self.periods += 1;
        self.t = self.periods as f64 * dt; // not a running sum: no drift of the sample times
        if self.options.limits == LimitMode::HardStop {
            self.hard_stops();
        }
        self.check_divergence()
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
/// period. The output is allocated once; the loop does not allocate. (The same run as
/// [`simulate_recorded`], uninterrupted and without the record of a failed run.)
pub fn simulate(
    model: &Model,
    q0: &[f64],
    v0: &[f64],
    t_end: f64,
    controller: &mut dyn Controller,
    options: &SimOptions,
) -> Result<SimResult> {
    simulate_recorded(model, q0, v0, t_end, controller, options, &mut || false).map_err(|(e, _)| e)
}

/// Control periods between two calls of the `interrupted` callback of [`simulate_recorded`] and
/// [`cartesian_line_interruptible`] (a few milliseconds of simulation).
pub const INTERRUPT_PERIODS: usize = 1024;

/// [`simulate`], asking `interrupted` every [`INTERRUPT_PERIODS`] periods whether to stop (when it
/// answers true the run ends with [`Error::Interrupted`]: how the Python binding lets Ctrl-C stop a
/// long run), and keeping what was recorded when a run fails after it started: the
/// error comes with the samples up to the last good one (`t`, `q`, `v`, `energy` as for a complete
/// run; `tau` has one row per sample, its last row NaN: the command that failed was never applied),
/// so that a diverged run can still be shown up to its divergence. Errors found before the first
/// sample (bad arguments) come with an empty record.
pub fn simulate_recorded(
    model: &Model,
    q0: &[f64],
    v0: &[f64],
    t_end: f64,
    controller: &mut dyn Controller,
    options: &SimOptions,
    interrupted: &mut dyn FnMut() -> bool,
) -> std::result::Result<SimResult, (Error, Box<SimResult>)> {
    let mut out = SimResult::default();
    match record(model, q0, v0, t_end, controller, options, interrupted, &mut out) {
        Ok(()) => Ok(out),
        Err(e) => {
            let n = model.dof();
            let samples = out.t.len();
            out.tau.resize(samples * n, f64::NAN);
            Err((e, Box::new(out)))
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn record(
    model: &Model,
    q0: &[f64],
    v0: &[f64],
    t_end: f64,
    controller: &mut dyn Controller,
    options: &SimOptions,
    interrupted: &mut dyn FnMut() -> bool,
    out: &mut SimResult,
) -> Result<()> {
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
    let energy_samples = if options.record_energy { samples } else { 0 };
    out.t.try_reserve_exact(samples).map_err(|_| too_long())?;
    for series in [&mut out.q, &mut out.v, &mut out.tau] {
        series.try_reserve_exact(samples * n).map_err(|_| too_long())?;
    }
    out.energy.try_reserve_exact(energy_samples).map_err(|_| too_long())?;
    for k in 0..samples {
        if k % INTERRUPT_PERIODS == INTERRUPT_PERIODS - 1 && interrupted() {
            return Err(Error::Interrupted);
        }
        let stepped = if k < steps {
            sim.step(controller)
        } else {
            sim.command(controller) // the command at the final state, for the last row
        };
        if let Err(e) = stepped {
            (out.saturated_periods, out.limit_stops, out.evaluations) = sim.counters();
            if k == 0 {
                // The initial state is a sample of the record even when the first step fails.
                out.t.push(0.0);
                out.q.extend_from_slice(q0);
                out.v.extend_from_slice(v0);
                if options.record_energy {
                    out.energy.push(f64::NAN);
                }
            }
            return Err(e);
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
    Ok(())
}
