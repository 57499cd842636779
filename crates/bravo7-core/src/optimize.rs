//! Trajectory optimisation: the joint torques that move the arm from a state at rest to a goal at
//! rest in a given time with the least actuator effort, under its dynamics (in water: buoyancy, drag,
//! added mass, friction), its torque limits and its joint limits.
//!
//! **Method.** Box-constrained iLQR (Tassa, Mansard & Todorov, "Control-limited differential dynamic
//! programming", ICRA 2014): the discrete dynamics are the simulator's own step
//! ([`crate::sim::step_derivatives`]: the same integrator, the same `dt`, so a re-simulation of the
//! optimised torques with [`crate::sim::simulate`] follows the optimiser's states), linearised by the
//! analytic derivatives of the dynamics; each backward-pass step solves a small box-constrained QP in
//! the torques (projected Newton), so the torque limits hold exactly; the forward pass is a line
//! search on the true cost. The goal is a hard constraint handled by an augmented Lagrangian on the
//! final state (outer iterations update its multipliers until the final error is below the
//! tolerance); the joint limits are a quadratic penalty beyond a margin inside them, and so are the
//! velocity limits (without them a continuous wrist spins freely: a plan of the smolt-tank motion
//! turned joint 6 through 130 rad).
//!
//! The problem is not convex: the result is a local optimum near the warm start. Start from torques
//! whose open-loop run already ends near the goal — the ones a tracking controller applied in
//! [`crate::sim::simulate`] at the same `dt` (replayed, they give the same states) — not from the
//! inverse dynamics of a path, which drift open loop.
//!
//! **Cost.** `Σ_t dt Σ_j w_j τ_j²`, with `w_j = 1 / k_j²` where the model has actuators (`k_j` the
//! joint torque per motor current): the integral of the squared motor currents, A²·s — the copper
//! losses up to the winding resistance, which the manufacturer's documents do not give — else
//! `w_j = 1` (N²·m²·s).

use nalgebra::{DMatrix, DVector};

use crate::data::Data;
use crate::error::{bad_argument, check_vector, Result};
use crate::model::Model;
use crate::sim::{step_derivatives, Controller, Integrator, LimitMode, SimOptions, Simulator};

/// The most periods times `(2 dof)²` a problem may have: the optimiser keeps `A`, `B` and a gain per
/// period (~2 KB for six joints), so this is 100,000 periods of a six-joint arm (~200 MB).
pub const MAX_STEPS_TIMES_STATE_SQUARED: usize = 100_000 * 144;

/// iLQR iterations per augmented-Lagrangian round at most.
const INNER_ITERATIONS: usize = 40;

/// A point-to-point motion to optimise.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionProblem {
    /// Start positions (rad), at rest.
    pub start: Vec<f64>,
    /// Goal positions (rad), to be reached at rest at `duration`.
    pub goal: Vec<f64>,
    /// Time allowed, s.
    pub duration: f64,
    /// Control period (the torque is held over it) and integration step, s.
    pub dt: f64,
    /// The simulator's integrator (the step the optimiser differentiates).
    pub integrator: Integrator,
    /// The effort weights `w_j` of the cost (`None`: `1 / k_j²` from the model's actuators, else 1).
    pub weights: Option<Vec<f64>>,
}

/// Settings of [`optimize_motion`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimizeOptions {
    /// Largest final error accepted, `max(|q_N − goal|∞ (rad), |q̇_N|∞ (rad/s))` (default 1e-6).
    pub goal_tolerance: f64,
    /// Relative cost decrease below which an inner iLQR solve has converged (default 1e-6).
    pub cost_tolerance: f64,
    /// iLQR iterations, all outer iterations together (default 400).
    pub max_iterations: usize,
    /// Augmented-Lagrangian rounds, each up to 40 iLQR iterations, then an update of the goal's
    /// multipliers (default 12).
    pub max_outer: usize,
    /// Joint-limit margin inside which the penalty is zero, rad (default 0.02).
    pub limit_margin: f64,
}

impl Default for OptimizeOptions {
    fn default() -> Self {
        OptimizeOptions { goal_tolerance: 1e-6, cost_tolerance: 1e-6, max_iterations: 400, max_outer: 12, limit_margin: 0.02 }
    }
}

/// One iLQR iteration's record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iteration {
    /// Outer (augmented-Lagrangian) iteration it belongs to, from 0.
    pub outer: usize,
    /// The effort cost after it (the objective, A²·s or N²·m²·s).
    pub effort: f64,
    /// The final error after it (see [`OptimizeOptions::goal_tolerance`]).
    pub goal_error: f64,
    /// The largest excursion beyond a joint's bounds: into a position limit's margin (rad) or
    /// beyond a velocity limit (rad/s); 0 when clear.
    pub limit_violation: f64,
    /// The line search's step (0 when no step decreased the cost).
    pub step: f64,
    /// The regularisation of the backward pass.
    pub regularization: f64,
}

/// An optimised motion.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimalMotion {
    /// Torques, `steps × dof` row-major, held over each period (N·m).
    pub tau: Vec<f64>,
    /// Positions at every period boundary, `(steps + 1) × dof` (rad).
    pub q: Vec<f64>,
    /// Velocities likewise (rad/s).
    pub v: Vec<f64>,
    /// The effort cost (the objective).
    pub effort: f64,
    /// The final error (see [`OptimizeOptions::goal_tolerance`]).
    pub goal_error: f64,
    /// The largest excursion beyond a joint's bounds (see [`Iteration::limit_violation`]).
    pub limit_violation: f64,
    /// Whether the final error met the tolerance and the last inner solve converged.
    pub converged: bool,
    /// Every iteration.
    pub history: Vec<Iteration>,
    /// The effort weights used.
    pub weights: Vec<f64>,
}

/// The weights of the effort cost: given, or `1 / k²` of the actuators, or 1.
fn effort_weights(model: &Model, given: Option<&[f64]>) -> Result<Vec<f64>> {
    let n = model.dof();
    if let Some(w) = given {
        check_vector("weights", w, n)?;
        if let Some(j) = w.iter().position(|x| *x <= 0.0) {
            return Err(bad_argument("weights", format!("expected positive weights, got {} for joint {}", w[j], j + 1)));
        }
        return Ok(w.to_vec());
    }
    Ok(match model.actuators() {
        Some(actuators) => actuators.iter().map(|a| 1.0 / (a.torque_per_amp() * a.torque_per_amp())).collect(),
        None => vec![1.0; n],
    })
}

/// The optimiser's cost pieces at one trajectory.
struct Problem<'m> {
    model: &'m Model,
    n: usize,
    steps: usize,
    dt: f64,
    integrator: Integrator,
    goal: Vec<f64>,
    weights: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    effort_limit: Vec<f64>,
    /// Penalty weight of the joint limits (positions within a margin, velocities), per rad² (or
    /// (rad/s)²) and second.
    limit_weight: f64,
    /// The augmented Lagrangian of the goal: multipliers and penalty.
    multipliers: Vec<f64>,
    penalty: f64,
}

impl Problem<'_> {
    /// The final-state constraint `[q_N − goal; q̇_N]`.
    fn goal_residual(&self, x: &DVector<f64>) -> DVector<f64> {
        let n = self.n;
        DVector::from_fn(2 * n, |i, _| if i < n { x[i] - self.goal[i] } else { x[i] })
    }

    fn goal_error(&self, x: &DVector<f64>) -> f64 {
        self.goal_residual(x).amax()
    }

    /// How far state coordinate `i` (a position, then a velocity) is beyond its bound at `x`,
    /// signed: `x − upper` above it, `x − lower` (negative) below it, 0 between.
    fn limit_excess(&self, x: &DVector<f64>, i: usize) -> f64 {
        let y = x[i];
        if y > self.upper[i] {
            y - self.upper[i]
        } else if y < self.lower[i] {
            y - self.lower[i]
        } else {
            0.0
        }
    }

    fn limit_violation(&self, xs: &[DVector<f64>]) -> f64 {
        xs.iter().flat_map(|x| (0..2 * self.n).map(move |i| self.limit_excess(x, i).abs())).fold(0.0, f64::max)
    }

    fn effort(&self, us: &[DVector<f64>]) -> f64 {
        us.iter().map(|u| self.dt * u.iter().zip(&self.weights).map(|(t, w)| w * t * t).sum::<f64>()).sum()
    }

    /// The whole merit: effort, joint-limit penalty, and the goal's augmented Lagrangian.
    fn merit(&self, xs: &[DVector<f64>], us: &[DVector<f64>]) -> f64 {
        let limits: f64 = xs[..self.steps]
            .iter()
            .map(|x| (0..2 * self.n).map(|i| self.dt * self.limit_weight * self.limit_excess(x, i).powi(2)).sum::<f64>())
            .sum();
        let e = self.goal_residual(&xs[self.steps]);
        self.effort(us)
            + limits
            + self.multipliers.iter().zip(e.iter()).map(|(l, e)| l * e).sum::<f64>()
            + 0.5 * self.penalty * e.norm_squared()
    }

    /// Rolls out from `x0` with torques `u + alpha k + K (x − x_ref)` clamped to the limits (or `u`
    /// alone without gains), into `xs`, `us`: by the simulator itself, so that the states are
    /// `simulate`'s (saturation off, limits ignored, divergence only at non-finite states).
    fn rollout(
        &self,
        x0: &DVector<f64>,
        reference: Option<Feedback<'_>>,
        nominal: &[DVector<f64>],
        xs: &mut [DVector<f64>],
        us: &mut [DVector<f64>],
    ) -> Result<()> {
        let n = self.n;
        let options = SimOptions {
            dt: self.dt,
            integrator: self.integrator,
            limits: LimitMode::Ignore,
            saturate: false,
            max_speed: f64::MAX,
            record_energy: false,
        };
        let mut sim = Simulator::new(self.model, &x0.as_slice()[..n], &x0.as_slice()[n..], options)?;
        xs[0].copy_from(x0);
        let mut law = FeedbackLaw { nominal, reference, limit: &self.effort_limit, states: xs, record: us, step: 0 };
        for _ in 0..self.steps {
            sim.step(&mut law)?;
            let t = law.step;
            law.states[t].rows_mut(0, n).copy_from_slice(sim.q());
            law.states[t].rows_mut(n, n).copy_from_slice(sim.v());
        }
        Ok(())
    }
}

/// A forward pass's feedback: the previous states `x_ref`, the steps `k`, the gains `K` and the
/// line search's `alpha`.
type Feedback<'a> = (&'a [DVector<f64>], &'a [DVector<f64>], &'a [DMatrix<f64>], f64);

/// The forward pass's torques as a controller of the simulator: period `step`'s torque from the
/// state the simulator is in (`states[step]`, the last one recorded), clamped, recorded.
struct FeedbackLaw<'a> {
    nominal: &'a [DVector<f64>],
    reference: Option<Feedback<'a>>,
    limit: &'a [f64],
    states: &'a mut [DVector<f64>],
    record: &'a mut [DVector<f64>],
    step: usize,
}

impl Controller for FeedbackLaw<'_> {
    fn torque(&mut self, _: &Model, _: &mut Data, _: f64, _: &[f64], _: &[f64], tau: &mut [f64]) -> Result<()> {
        let t = self.step;
        let mut u = self.nominal[t].clone();
        if let Some((x_ref, ks, gains, alpha)) = self.reference {
            u += &ks[t] * alpha + &gains[t] * (&self.states[t] - &x_ref[t]);
        }
        for (j, x) in u.iter_mut().enumerate() {
            *x = x.clamp(-self.limit[j], self.limit[j]);
        }
        tau.copy_from_slice(u.as_slice());
        self.record[t] = u;
        self.step += 1;
        Ok(())
    }
}

/// Solves `min ½ xᵀ H x + gᵀ x` subject to `lo ≤ x ≤ hi` by projected Newton (Bertsekas 1982, as
/// Tassa et al. use it), from `x`. Returns the solution and which coordinates are free (not held at
/// a bound by the gradient). `None` if the free block of `H` is not positive definite.
fn box_qp(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
    start: &DVector<f64>,
) -> Option<(DVector<f64>, Vec<bool>)> {
    let n = g.len();
    let mut x = DVector::from_fn(n, |i, _| start[i].clamp(lo[i], hi[i]));
    let value = |x: &DVector<f64>| 0.5 * x.dot(&(h * x)) + g.dot(x);
    let mut free = vec![true; n];
    for _ in 0..50 {
        let grad = g + h * &x;
        for i in 0..n {
            free[i] = !((x[i] <= lo[i] && grad[i] > 0.0) || (x[i] >= hi[i] && grad[i] < 0.0));
        }
        let idx: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
        if idx.is_empty() {
            break;
        }
        let hff = DMatrix::from_fn(idx.len(), idx.len(), |a, b| h[(idx[a], idx[b])]);
        let chol = hff.cholesky()?;
        let step_f = chol.solve(&DVector::from_fn(idx.len(), |a, _| -grad[idx[a]]));
        let mut dx = DVector::zeros(n);
        for (a, &i) in idx.iter().enumerate() {
            dx[i] = step_f[a];
        }
        if dx.amax() < 1e-13 * (1.0 + x.amax()) {
            break;
        }
        // Armijo line search along the projected arc.
        let (f0, mut beta, mut moved) = (value(&x), 1.0, false);
        while beta > 1e-10 {
            let trial = DVector::from_fn(n, |i, _| (x[i] + beta * dx[i]).clamp(lo[i], hi[i]));
            if value(&trial) <= f0 + 1e-8 * grad.dot(&(&trial - &x)) {
                moved = (&trial - &x).amax() > 0.0;
                x = trial;
                break;
            }
            beta *= 0.5;
        }
        if !moved {
            break;
        }
    }
    // The free set at the solution, for the feedback gains.
    let grad = g + h * &x;
    for i in 0..n {
        free[i] = !((x[i] <= lo[i] && grad[i] > 0.0) || (x[i] >= hi[i] && grad[i] < 0.0));
    }
    Some((x, free))
}

/// The torques moving `model` from `problem.start` at rest to `problem.goal` at rest in
/// `problem.duration` with the least effort (see the module docs), warm-started from
/// `initial_tau` (`steps × dof`, e.g. the inverse dynamics of a quintic; default: the holding
/// torque at the start). `steps = round(duration / dt)`.
pub fn optimize_motion(
    model: &Model,
    problem: &MotionProblem,
    options: &OptimizeOptions,
    initial_tau: Option<&[f64]>,
) -> Result<OptimalMotion> {
    optimize_motion_interruptible(model, problem, options, initial_tau, &mut || false)
}

/// [`optimize_motion`], asking `interrupted` before every iteration whether to stop (then
/// [`crate::Error::Interrupted`]: how the Python binding lets Ctrl-C stop a long solve).
pub fn optimize_motion_interruptible(
    model: &Model,
    problem: &MotionProblem,
    options: &OptimizeOptions,
    initial_tau: Option<&[f64]>,
    interrupted: &mut dyn FnMut() -> bool,
) -> Result<OptimalMotion> {
    let n = model.dof();
    model.check_q("start", &problem.start)?;
    model.check_q("goal", &problem.goal)?;
    if !(problem.dt.is_finite() && problem.dt > 0.0) {
        return Err(bad_argument("dt", format!("expected a positive, finite period in seconds, got {}", problem.dt)));
    }
    if !(problem.duration.is_finite() && problem.duration >= problem.dt) {
        return Err(bad_argument(
            "duration",
            format!("expected a finite time of at least one period dt = {}, got {}", problem.dt, problem.duration),
        ));
    }
    if let Integrator::DormandPrince { .. } = problem.integrator {
        return Err(bad_argument(
            "integrator",
            "the optimiser differentiates one fixed step: use rk4, semi_implicit_euler or implicit_euler",
        ));
    }
    let periods = (problem.duration / problem.dt).round();
    let most = MAX_STEPS_TIMES_STATE_SQUARED / (4 * n * n);
    if periods > most as f64 {
        return Err(bad_argument(
            "duration",
            format!(
                "{} s at dt = {} s is {periods:e} periods, more than the {most} the optimiser takes for {n} joints: a longer dt or a shorter motion",
                problem.duration, problem.dt
            ),
        ));
    }
    if let Some(j) = model.joints().iter().position(|j| j.limits.upper - j.limits.lower <= 2.0 * options.limit_margin) {
        let l = &model.joints()[j].limits;
        return Err(bad_argument(
            "limit_margin",
            format!(
                "{} rad leaves no room inside joint {}'s limits [{}, {}]: expected less than half its range",
                options.limit_margin,
                j + 1,
                l.lower,
                l.upper
            ),
        ));
    }
    let steps = periods as usize;
    let joints = model.joints();
    for (j, joint) in joints.iter().enumerate() {
        for (what, q) in [("start", problem.start[j]), ("goal", problem.goal[j])] {
            if q < joint.limits.lower || q > joint.limits.upper {
                return Err(bad_argument(
                    what,
                    format!("joint {} at {q} rad is outside its limits [{}, {}]", j + 1, joint.limits.lower, joint.limits.upper),
                ));
            }
        }
    }
    let mut data = Data::new(model);
    let mut p = Problem {
        model,
        n,
        steps,
        dt: problem.dt,
        integrator: problem.integrator,
        goal: problem.goal.clone(),
        weights: effort_weights(model, problem.weights.as_deref())?,
        // Positions within the margin inside their limits, velocities within their limits.
        lower: joints.iter().map(|j| j.limits.lower + options.limit_margin).chain(joints.iter().map(|j| -j.limits.velocity)).collect(),
        upper: joints.iter().map(|j| j.limits.upper - options.limit_margin).chain(joints.iter().map(|j| j.limits.velocity)).collect(),
        effort_limit: joints.iter().map(|j| j.limits.effort).collect(),
        limit_weight: 0.0,
        multipliers: vec![0.0; 2 * n],
        penalty: 0.0,
    };
    // Scale the goal's penalty and the limits' to the effort of holding the arm still for the
    // whole duration, so that the terms start comparable whatever the units of the weights. A
    // soft start (10 per rad²) leaves the goal to the multipliers: a stiff penalty made the
    // Gauss–Newton model of the merit poor and the line search's steps tiny (measured on the
    // smolt-tank motion: 400 iterations unconverged with 1e4, 235 converged with 10).
    let hold = crate::dynamics::gravity_torque(model, &mut data, &problem.start)?.clone();
    let hold_effort = (problem.duration * hold.iter().zip(&p.weights).map(|(t, w)| w * t * t).sum::<f64>()).max(1e-6);
    p.penalty = 1e1 * hold_effort;
    // The limits' penalty soft too: 100 times stiffer, the plan crept along the velocity limits and
    // reached 85 % of the line's effort in 200 iterations, against 29 % in 250 with this one.
    p.limit_weight = 1e2 * hold_effort / problem.duration;

    let mut us: Vec<DVector<f64>> = match initial_tau {
        Some(tau) => {
            check_vector("initial_tau", tau, steps * n)?;
            (0..steps).map(|t| DVector::from_column_slice(&tau[t * n..(t + 1) * n])).collect()
        }
        None => vec![hold.clone(); steps],
    };
    let x0 = DVector::from_iterator(2 * n, problem.start.iter().copied().chain(std::iter::repeat_n(0.0, n)));
    let mut xs = vec![DVector::zeros(2 * n); steps + 1];
    let nominal = us.clone();
    p.rollout(&x0, None, &nominal, &mut xs, &mut us).map_err(|e| match e {
        crate::Error::Diverged { time, reason } => bad_argument(
            "initial_tau",
            format!("the warm start's open-loop run diverged at t = {time} s ({reason}): start from torques that keep the arm near a path to the goal, e.g. those a tracking controller applied in simulate at this dt"),
        ),
        other => other,
    })?;
    let mut cost = p.merit(&xs, &us);
    let (mut a_mats, mut b_mats) = (vec![DMatrix::zeros(2 * n, 2 * n); steps], vec![DMatrix::zeros(2 * n, n); steps]);
    let mut ks = vec![DVector::zeros(n); steps];
    let mut gains = vec![DMatrix::zeros(n, 2 * n); steps];
    let (mut new_xs, mut new_us) = (xs.clone(), us.clone());
    let mut history = Vec::new();
    let mut mu = 1e-6 * hold_effort;
    let mut iterations = 0;
    let mut inner_converged = false;
    let mut last_inner_tolerance = f64::INFINITY;
    let lo_u = DVector::from_fn(n, |j, _| -p.effort_limit[j]);
    let hi_u = DVector::from_fn(n, |j, _| p.effort_limit[j]);
    for outer in 0..options.max_outer {
        inner_converged = false;
        // Inexact inner solves while the multipliers are still far off (the augmented Lagrangian's
        // usual schedule), down to the requested tolerance.
        let inner_tolerance = (1e-3 * 0.1f64.powi(outer as i32)).max(options.cost_tolerance);
        last_inner_tolerance = inner_tolerance;
        // A cap per round, so that the multipliers move while the effort is still being improved.
        let round_end = (iterations + INNER_ITERATIONS).min(options.max_iterations);
        while iterations < round_end {
            if interrupted() {
                return Err(crate::Error::Interrupted);
            }
            iterations += 1;
            // Linearise along the trajectory.
            for t in 0..steps {
                let (q, v) = xs[t].as_slice().split_at(n);
                let d = step_derivatives(model, &mut data, q, v, us[t].as_slice(), p.dt, p.integrator)?;
                a_mats[t].copy_from(d.a);
                b_mats[t].copy_from(d.b);
            }
            // Backward pass, with the regularisation raised until every step's QP is convex.
            let expected = loop {
                match backward(&p, &xs, &us, &a_mats, &b_mats, mu, &lo_u, &hi_u, &mut ks, &mut gains) {
                    Some(expected) => break Some(expected),
                    None if mu < 1e12 * hold_effort => mu = (mu * 10.0).max(1e-6 * hold_effort),
                    None => break None,
                }
            };
            let Some(expected) = expected else {
                break;
            };
            // Forward pass: a line search on the merit.
            let mut accepted = 0.0;
            for alpha in [1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125, 0.015625, 0.0078125] {
                // A trial that blows up is a rejected step, not a failure.
                if p.rollout(&x0, Some((&xs, &ks, &gains, alpha)), &us, &mut new_xs, &mut new_us).is_err() {
                    continue;
                }
                let trial = p.merit(&new_xs, &new_us);
                if trial < cost - 1e-4 * alpha * expected.max(0.0) || (trial < cost && alpha < 0.01) {
                    accepted = alpha;
                    let decrease = cost - trial;
                    std::mem::swap(&mut xs, &mut new_xs);
                    std::mem::swap(&mut us, &mut new_us);
                    cost = trial;
                    // Converged when a long step gains little (a short one may only be the trust region).
                    inner_converged = alpha >= 0.5 && decrease <= inner_tolerance * cost.abs().max(1e-12);
                    break;
                }
            }
            // Relax the regularisation after a step, stiffen it after none. (Stiffening it after
            // short steps too, as a trust region, stalled the smolt-tank plan at the line's effort.)
            mu = if accepted > 0.0 { (mu / 4.0).max(1e-9 * hold_effort) } else { (mu * 10.0).max(1e-6 * hold_effort) };
            history.push(Iteration {
                outer,
                effort: p.effort(&us),
                goal_error: p.goal_error(&xs[steps]),
                limit_violation: p.limit_violation(&xs),
                step: accepted,
                regularization: mu,
            });
            if inner_converged || (accepted == 0.0 && expected < 1e-12 * cost.abs().max(1e-12)) {
                inner_converged = true;
                break;
            }
        }
        let e = p.goal_residual(&xs[steps]);
        if (e.amax() <= options.goal_tolerance && inner_tolerance <= options.cost_tolerance) || iterations >= options.max_iterations {
            break;
        }
        if e.amax() <= options.goal_tolerance {
            // The goal is met: tighten the inner solve without touching the multipliers.
            continue;
        }
        // The method of multipliers: λ ← λ + ρ e, and a stiffer penalty while the error falls slowly.
        for (l, e) in p.multipliers.iter_mut().zip(e.iter()) {
            *l += p.penalty * e;
        }
        p.penalty *= 10.0;
        cost = p.merit(&xs, &us);
    }
    let goal_error = p.goal_error(&xs[steps]);
    Ok(OptimalMotion {
        tau: us.iter().flat_map(|u| u.iter().copied()).collect(),
        q: xs.iter().flat_map(|x| x.rows(0, n).iter().copied().collect::<Vec<_>>()).collect(),
        v: xs.iter().flat_map(|x| x.rows(n, n).iter().copied().collect::<Vec<_>>()).collect(),
        effort: p.effort(&us),
        goal_error,
        limit_violation: p.limit_violation(&xs),
        // Converged: the goal met and the last inner solve converged to the requested tolerance (not
        // only to an early round's looser one).
        converged: inner_converged && last_inner_tolerance <= options.cost_tolerance && goal_error <= options.goal_tolerance,
        history,
        weights: p.weights.clone(),
    })
}

/// The backward pass of box-constrained iLQR (Gauss–Newton costs), writing the feedforward steps
/// `ks` and gains `gains`; returns the expected decrease of the merit, or `None` if some step's QP
/// in the torques is not convex at regularisation `mu`.
#[allow(clippy::too_many_arguments)]
fn backward(
    p: &Problem,
    xs: &[DVector<f64>],
    us: &[DVector<f64>],
    a_mats: &[DMatrix<f64>],
    b_mats: &[DMatrix<f64>],
    mu: f64,
    lo_u: &DVector<f64>,
    hi_u: &DVector<f64>,
    ks: &mut [DVector<f64>],
    gains: &mut [DMatrix<f64>],
) -> Option<f64> {
    let (n, steps) = (p.n, p.steps);
    // The final cost λᵀe + ½ρ|e|²: gradient λ + ρ e, Hessian ρ I.
    let e = p.goal_residual(&xs[steps]);
    let mut vx = DVector::from_fn(2 * n, |i, _| p.multipliers[i] + p.penalty * e[i]);
    let mut vxx = DMatrix::from_diagonal_element(2 * n, 2 * n, p.penalty);
    let mut expected = 0.0;
    for t in (0..steps).rev() {
        let (a, b, x, u) = (&a_mats[t], &b_mats[t], &xs[t], &us[t]);
        // Running cost: dt Σ w u², and the limit penalty dt ρ_l excess² on the positions and velocities.
        let lu = DVector::from_fn(n, |j, _| 2.0 * p.dt * p.weights[j] * u[j]);
        let mut lx = DVector::zeros(2 * n);
        let mut lxx = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..2 * n {
            let excess = p.limit_excess(x, i);
            if excess != 0.0 {
                lx[i] = 2.0 * p.dt * p.limit_weight * excess;
                lxx[(i, i)] = 2.0 * p.dt * p.limit_weight;
            }
        }
        let qx = &lx + a.tr_mul(&vx);
        let qu = &lu + b.tr_mul(&vx);
        let vxx_a = &vxx * a;
        let vxx_b = &vxx * b;
        let qxx = &lxx + a.tr_mul(&vxx_a);
        let mut quu = b.tr_mul(&vxx_b);
        for j in 0..n {
            quu[(j, j)] += 2.0 * p.dt * p.weights[j] + mu;
        }
        let qux = b.tr_mul(&vxx_a);
        // The torque step within the limits: lo − u ≤ δu ≤ hi − u.
        let (k, free) = box_qp(&quu, &qu, &(lo_u - u), &(hi_u - u), &ks[t])?;
        let idx: Vec<usize> = (0..n).filter(|&i| free[i]).collect();
        let mut gain = DMatrix::zeros(n, 2 * n);
        if !idx.is_empty() {
            let hff = DMatrix::from_fn(idx.len(), idx.len(), |r, c| quu[(idx[r], idx[c])]);
            let chol = hff.cholesky()?;
            let rhs = DMatrix::from_fn(idx.len(), 2 * n, |r, c| -qux[(idx[r], c)]);
            let kf = chol.solve(&rhs);
            for (r, &i) in idx.iter().enumerate() {
                gain.row_mut(i).copy_from(&kf.row(r));
            }
        }
        expected -= k.dot(&qu) + 0.5 * k.dot(&(&quu * &k));
        vx = &qx + gain.tr_mul(&(&quu * &k)) + gain.tr_mul(&qu) + qux.tr_mul(&k);
        vxx = &qxx + gain.tr_mul(&(&quu * &gain)) + gain.tr_mul(&qux) + qux.tr_mul(&gain);
        vxx = (&vxx + vxx.transpose()) * 0.5;
        ks[t] = k;
        gains[t] = gain;
    }
    Some(expected)
}
