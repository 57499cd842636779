//! Inverse kinematics of the tool frame: damped least squares (Levenberg–Marquardt) with adaptive
//! damping, task masks and weights, joint limits enforced inside each step, and seeded restarts.
//!
//! # Method
//! The task error is `e = [p* − p; log(R* Rᵀ)]` (m, rad), world axes at the tool origin, matching the
//! `World` Jacobian. Masked-out rows are dropped, the rest scaled by `√w`. Each step solves
//! `(J Jᵀ + λ I) y = e` by Cholesky (6 × 6, in place) and takes `Δq = Jᵀ y`. Joint limits: joints the
//! step would push past a limit are stopped at it and removed from the step, and the remaining joints
//! are solved again for the rest of the error (an active set; plain clamping is known to stall
//! because the clamped joints' share of the motion is lost). A step is kept only if it lowers the
//! weighted error; then `λ` halves, otherwise it quadruples and the step is retried. A revolute
//! joint's limits are taken modulo 2π (a value past a limit whose ±2π copy is within the limits is
//! admissible), and continuous joints wrap to [−π, π). When `λ` grows without progress, the error
//! has not halved in [`STALL_WINDOW`] iterations, or an attempt runs out of iterations, the solver
//! restarts from the next point of a low-discrepancy sequence shifted by a hash of the target and
//! `seed`, so a target's answer depends on it, its guess and the options only (never on its place in
//! a batch). Restarts take weighted least-norm steps that slow joints nearing a limit. docs/ik.md
//! says why each of these is there.
//!
//! An unreachable target is not an error: the report says `converged = false` and the best
//! configuration found is returned.

use nalgebra::{IsometryMatrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

use crate::data::Data;
use crate::error::{bad_argument, Error, Result};
use crate::jacobian::{jacobian_at_frames, JacobianFrame};
use crate::kinematics::forward_kinematics;
use crate::model::Model;
use crate::model::{Joint, JointKind, MAX_DOF};

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Position tolerance, m (default 1e-6).
    pub position_tolerance: f64,
    /// Orientation tolerance, rad (default 1e-6).
    pub orientation_tolerance: f64,
    /// Iterations per attempt (default 100).
    pub max_iterations: usize,
    /// Restarts after the first attempt (default 50).
    pub max_restarts: usize,
    /// When the attempt from the initial guess fails, restarts go on until this many converged
    /// solutions are found (or the restarts run out), and the one nearest the initial guess is
    /// returned (default 2; 1 returns the first found and is faster on hard targets: see
    /// docs/ik.md). The attempt from the guess itself, when it converges, is returned at once: it is
    /// the solution the guess leads to.
    pub candidates: usize,
    /// Which task axes count, `[x, y, z, rx, ry, rz]` in world axes (default all).
    pub mask: [bool; 6],
    /// Weights of the task axes (default 1).
    pub weights: [f64; 6],
    /// Mixed with the target's bits into the shift of the restarts' low-discrepancy sequence: the
    /// restarts of a target depend on the target and this seed only, never on where the target sits
    /// in a batch (default 0).
    pub seed: u64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            position_tolerance: 1e-6,
            orientation_tolerance: 1e-6,
            max_iterations: 100,
            max_restarts: 50,
            candidates: 2,
            mask: [true; 6],
            weights: [1.0; 6],
            seed: 0,
        }
    }
}

/// What a solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkReport {
    /// True when the masked position and orientation errors are within tolerance.
    pub converged: bool,
    /// Iterations over all attempts.
    pub iterations: usize,
    /// Restarts used.
    pub restarts: usize,
    /// Norm of the masked position error, m.
    pub position_error: f64,
    /// Norm of the masked orientation error, rad.
    pub orientation_error: f64,
}

/// The solver's own workspace: a [`Data`] for its FK and Jacobian calls (whose Jacobian it masks
/// and weights in place, so it is kept apart from the caller's) and its per-joint buffers. Create
/// it once per model (this allocates); [`solve`] and [`solve_all`] then allocate nothing.
#[derive(Debug, Clone)]
pub struct IkWorkspace {
    data: Data,
    q: Vec<f64>,
    q_try: Vec<f64>,
    best: Vec<f64>,
    nearest: Vec<f64>,
    inv_weight: Vec<f64>,
    dq: Vec<f64>,
    free: Vec<bool>,
}

impl IkWorkspace {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        IkWorkspace {
            data: Data::new(model),
            q: vec![0.0; n],
            q_try: vec![0.0; n],
            best: vec![0.0; n],
            nearest: vec![0.0; n],
            inv_weight: vec![1.0; n],
            dq: vec![0.0; n],
            free: vec![true; n],
        }
    }
}

/// The most work one call may ask for, in iterations × dof² (an iteration's cost grows with the
/// square of the joints): `(max_restarts + 1) × (max_iterations + 1) × dof²` for [`solve`],
/// `attempts × (max_iterations + 1) × dof²` for [`solve_all`]. For a six-joint arm that is a
/// million iterations, about a second; a single solve cannot be interrupted, so it is bounded.
pub const MAX_IK_WORK: usize = 36_000_000;

/// The most distinct solutions [`solve_all`] keeps (a 6R arm has at most 16; the bound keeps the
/// comparison of each new solution with the kept ones cheap).
pub const MAX_SOLUTIONS: usize = 256;

/// Weighted, masked task error at the current FK pose.
fn task_error(tool: &IsometryMatrix3<f64>, target: &IsometryMatrix3<f64>, o: &IkOptions) -> (Vector6<f64>, f64, f64) {
    let dp: Vector3<f64> = target.translation.vector - tool.translation.vector;
    let dr = UnitQuaternion::from_rotation_matrix(&(target.rotation * tool.rotation.inverse())).scaled_axis();
    let mut e = Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z);
    let (mut pos, mut rot) = (0.0, 0.0);
    for k in 0..6 {
        if !o.mask[k] {
            e[k] = 0.0;
        } else if k < 3 {
            pos += e[k] * e[k];
        } else {
            rot += e[k] * e[k];
        }
        e[k] *= o.weights[k].sqrt();
    }
    (e, pos.sqrt(), rot.sqrt())
}

pub(crate) fn validate(target: &IsometryMatrix3<f64>, o: &IkOptions) -> Result<()> {
    validate_options(o)?;
    crate::model::transform::check_tool_target(target).map_err(|message| bad_argument("target", message))?;
    Ok(())
}

fn validate_options(o: &IkOptions) -> Result<()> {
    for (what, tolerance) in [("position_tolerance", o.position_tolerance), ("orientation_tolerance", o.orientation_tolerance)] {
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(bad_argument(what, format!("expected a finite number > 0, got {tolerance}")));
        }
    }
    if o.candidates == 0 {
        return Err(bad_argument("candidates", "expected at least 1, got 0"));
    }
    // Bounded so that the weighted error of any target within the model's reach stays finite.
    if let Some(w) = o.weights.iter().find(|w| !(**w > 0.0 && **w <= crate::model::MAX_MAGNITUDE)) {
        return Err(bad_argument("weights", format!("expected numbers in (0, {:e}], got {w}", crate::model::MAX_MAGNITUDE)));
    }
    if !o.mask.iter().any(|&m| m) {
        return Err(bad_argument("mask", "expected at least one task axis, got none"));
    }
    Ok(())
}

/// Errors unless `runs` solver runs of `max_iterations` fit [`MAX_IK_WORK`] on a model of `dof`
/// joints. `what` names the arguments that set `runs` and `max_iterations`.
pub(crate) fn check_work(what: &str, runs: usize, max_iterations: usize, dof: usize) -> Result<()> {
    let work = runs.saturating_mul(max_iterations.saturating_add(1)).saturating_mul(dof * dof);
    if work > MAX_IK_WORK {
        return Err(bad_argument(
            what,
            format!(
                "expected runs × (max_iterations + 1) × dof² <= {MAX_IK_WORK} (MAX_IK_WORK), got {runs} × {} × {dof}²",
                max_iterations.saturating_add(1)
            ),
        ));
    }
    Ok(())
}

/// Solves for `q` (written to `q_out`, `dof` values) such that the tool pose reaches `target`
/// (world ← tool) on the masked axes, starting from `q0`. No allocation.
pub fn solve(
    model: &Model,
    ws: &mut IkWorkspace,
    target: &IsometryMatrix3<f64>,
    q0: &[f64],
    q_out: &mut [f64],
    options: &IkOptions,
) -> Result<IkReport> {
    let n = model.dof();
    if ws.q.len() != n {
        return Err(Error::SizeMismatch { what: "ik workspace (made for another model)", expected: n, got: ws.q.len() });
    }
    model.check_q("q0", q0)?;
    if q_out.len() != n {
        return Err(Error::SizeMismatch { what: "q_out", expected: n, got: q_out.len() });
    }
    validate(target, options)?;
    check_work("max_restarts, max_iterations", options.max_restarts.saturating_add(1), options.max_iterations, n)?;
    let report = solve_with(model, ws, target, q0, options)?;
    q_out.copy_from_slice(if report.converged { &ws.nearest } else { &ws.best });
    Ok(report)
}

fn solve_with(model: &Model, ik: &mut IkWorkspace, target: &IsometryMatrix3<f64>, q0: &[f64], o: &IkOptions) -> Result<IkReport> {
    let n = model.dof();
    let joints = model.joints();
    let mut starts = Restarts::new(target, o.seed, n);
    ik.q.copy_from_slice(q0);
    // Start inside the limits (a revolute joint out of them first tries its equivalent ±2π).
    for (qi, j) in ik.q.iter_mut().zip(joints) {
        *qi = into_limits(j, *qi);
    }
    // What a failed solve returns is always this call's own best point, never a previous call's.
    ik.best.copy_from_slice(&ik.q);
    let mut best_cost = f64::INFINITY;
    // Converged restarts so far, and the nearest to q0 among them with its residuals.
    let (mut found, mut nearest_distance, mut nearest_errors) = (0, f64::INFINITY, (0.0, 0.0));
    let mut report =
        IkReport { converged: false, iterations: 0, restarts: 0, position_error: f64::INFINITY, orientation_error: f64::INFINITY };
    for attempt in 0..=o.max_restarts {
        if attempt > 0 {
            report.restarts = attempt;
            starts.next(model, &mut ik.q);
        }
        ik.dq.iter_mut().for_each(|d| *d = 0.0);
        let tool = *forward_kinematics(model, &mut ik.data, &ik.q)?;
        let (mut e, mut pos, mut rot) = task_error(&tool, target, o);
        let mut cost = 0.5 * e.norm_squared();
        if !cost.is_finite() {
            return Err(bad_argument("target", format!("too far from the arm for its error to be computed (position error {pos} m)")));
        }
        // Initial damping ~ a tenth of the largest J Jᵀ entries of a 0.9 m arm (~1 m²): the fastest of
        // the values tried on the IK benchmark, with the same success (docs/ik.md).
        let mut lambda = 0.1;
        // The Jacobian is recomputed only after an accepted step: a rejected step retries the same q.
        let mut stale = true;
        let mut checkpoint = cost;
        let mut polished = false;
        // One pass more than the iterations, so that the last step taken is recorded too.
        for iteration in 0..=o.max_iterations {
            if cost < best_cost {
                best_cost = cost;
                ik.best.copy_from_slice(&ik.q);
                report.position_error = pos;
                report.orientation_error = rot;
            }
            if pos <= o.position_tolerance && rot <= o.orientation_tolerance {
                report.converged = true;
                if attempt == 0 {
                    ik.nearest.copy_from_slice(&ik.q);
                    report.position_error = pos;
                    report.orientation_error = rot;
                    return Ok(report);
                }
                found += 1;
                let distance = joint_distance(model, &ik.q, q0);
                if distance < nearest_distance {
                    nearest_distance = distance;
                    nearest_errors = (pos, rot);
                    ik.nearest.copy_from_slice(&ik.q);
                }
                break;
            }
            if iteration == o.max_iterations {
                break;
            }
            // Near a solution LM converges superlinearly; an attempt whose error has not halved in
            // STALL_WINDOW iterations is creeping along a local minimum's floor: restart.
            if iteration > 0 && iteration % STALL_WINDOW == 0 {
                if cost > 0.5 * checkpoint && !polish(&mut polished, &mut lambda, pos, rot, o) {
                    break;
                }
                checkpoint = cost;
            }
            report.iterations += 1;
            if stale {
                // `ik.data` holds the FK of `ik.q`: from the attempt's start, or from the trial just
                // accepted (a rejected trial leaves the Jacobian fresh, so it is not recomputed).
                jacobian_at_frames(model, &mut ik.data, JacobianFrame::World);
                let jm = &mut ik.data.jacobian; // masked and weighted in place
                for k in 0..6 {
                    let s = if o.mask[k] { o.weights[k].sqrt() } else { 0.0 };
                    for c in 0..n {
                        jm[(k, c)] *= s;
                    }
                }
                stale = false;
            }
            let jm = &ik.data.jacobian;
            // A damped step with the joint limits as an active set.
            ik.free.iter_mut().for_each(|f| *f = true);
            let mut residual = e;
            // Weighted least norm (Chan & Dubey): a joint whose last step went towards a limit that
            // cuts the space moves less the nearer it is, so the damped steps share the motion
            // with the other joints instead of driving it onto the limit.
            for c in 0..n {
                ik.inv_weight[c] = if attempt > 0 { limit_inverse_weight(&joints[c], ik.q[c], ik.dq[c]) } else { 1.0 };
            }
            ik.dq.iter_mut().for_each(|d| *d = 0.0);
            for _ in 0..=n {
                let mut a = Matrix6::identity() * lambda;
                for c in 0..n {
                    if ik.free[c] {
                        let col = jm.column(c);
                        a.ger(ik.inv_weight[c], &col, &col, 1.0); // a += w⁻¹ col colᵀ, in place
                    }
                }
                let Some(chol) = a.cholesky() else { break };
                let y = chol.solve(&residual);
                let mut violated = false;
                for c in 0..n {
                    if !ik.free[c] {
                        continue;
                    }
                    let step = jm.column(c).dot(&y) * ik.inv_weight[c];
                    let next = ik.q[c] + ik.dq[c] + step;
                    if let Some(stop_at) = limit_stop(&joints[c], next) {
                        let stop = stop_at - ik.q[c];
                        residual -= jm.column(c) * (stop - ik.dq[c]);
                        ik.dq[c] = stop;
                        ik.free[c] = false;
                        violated = true;
                    }
                }
                if !violated {
                    for c in 0..n {
                        if ik.free[c] {
                            ik.dq[c] += jm.column(c).dot(&y) * ik.inv_weight[c];
                        }
                    }
                    break;
                }
            }
            for c in 0..n {
                ik.q_try[c] = into_limits(&joints[c], ik.q[c] + ik.dq[c]);
            }
            let tool_try = *forward_kinematics(model, &mut ik.data, &ik.q_try)?;
            let (e_try, pos_try, rot_try) = task_error(&tool_try, target, o);
            let cost_try = 0.5 * e_try.norm_squared();
            if cost_try < cost {
                std::mem::swap(&mut ik.q, &mut ik.q_try);
                (e, pos, rot, cost) = (e_try, pos_try, rot_try, cost_try);
                lambda = (lambda * 0.5).max(1e-12);
                stale = true;
            } else {
                lambda *= 4.0;
                if lambda > 1e6 && !polish(&mut polished, &mut lambda, pos, rot, o) {
                    break; // stalled: restart
                }
            }
        }
        if found >= o.candidates {
            break;
        }
    }
    if found > 0 {
        (report.position_error, report.orientation_error) = nearest_errors;
    }
    Ok(report)
}

/// `v` moved into joint `j`'s range: continuous joints wrap to [−π, π); a revolute joint outside its
/// limits takes `v ± 2π` (the same pose) when that is within them; what is still outside is clamped.
/// Limits that span 2π or more thus cut no pose off: a joint stopped at one end of its range can
/// reach the poses just past it from the other end.
fn into_limits(j: &Joint, v: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if j.continuous {
        return (v + PI).rem_euclid(TAU) - PI;
    }
    let (lo, hi) = (j.limits.lower, j.limits.upper);
    if (lo..=hi).contains(&v) {
        return v;
    }
    if j.kind != JointKind::Revolute {
        return v.clamp(lo, hi);
    }
    // The copy of `v` nearest the range (so that a step stopped at a limit's copy lands on the limit
    // whatever the rounding of the shift), clamped.
    let outside = |x: f64| (lo - x).max(x - hi).max(0.0);
    let mut best = v;
    for k in [1.0, -1.0, 2.0, -2.0] {
        let x = v + k * TAU;
        if outside(x) < outside(best) {
            best = x;
        }
    }
    best.clamp(lo, hi)
}

/// `v`, or for a revolute joint `v` plus a multiple of 2π, when that is within `j`'s limits.
fn shifted(j: &Joint, v: f64) -> Option<f64> {
    use std::f64::consts::TAU;
    let within = |x: f64| (j.limits.lower..=j.limits.upper).contains(&x);
    if within(v) {
        return Some(v);
    }
    if j.kind != JointKind::Revolute {
        return None;
    }
    [TAU, -TAU, 2.0 * TAU, -2.0 * TAU].into_iter().map(|s| v + s).find(|x| within(*x))
}

/// Where a step that takes joint `j` to `v` must stop, in `v`'s own branch (so that `stop − q` is
/// the motion the joint makes), or `None` when `v` is admissible as is or modulo 2π. A revolute joint
/// stops at whichever limit is nearer `v` around the circle: past the upper limit, a joint whose
/// range misses only a short arc of the circle is nearer its lower limit.
fn limit_stop(j: &Joint, v: f64) -> Option<f64> {
    use std::f64::consts::TAU;
    let (lo, hi) = (j.limits.lower, j.limits.upper);
    if j.continuous || shifted(j, v).is_some() {
        return None;
    }
    if j.kind != JointKind::Revolute {
        return Some(v.clamp(lo, hi));
    }
    // Each limit's copy nearest `v`, and the nearer of the two.
    let lifted = |limit: f64| limit + TAU * ((v - limit) / TAU).round();
    let (a, b) = (lifted(lo), lifted(hi));
    Some(if (a - v).abs() < (b - v).abs() { a } else { b })
}

/// Once per attempt, an attempt that stalls close to the target (within [`POLISH_RANGE`] times the
/// tolerances) goes on undamped (Gauss–Newton) instead of restarting: near a singular wrist the
/// last micrometres lie along a direction whose singular value (~1e-5) the damping swamps, and
/// the damping, halving per accepted step, does not come down in time. Returns whether it did.
fn polish(polished: &mut bool, lambda: &mut f64, pos: f64, rot: f64, o: &IkOptions) -> bool {
    if *polished || pos > POLISH_RANGE * o.position_tolerance || rot > POLISH_RANGE * o.orientation_tolerance {
        return false;
    }
    *polished = true;
    *lambda = 1e-12;
    true
}

/// How near the tolerances a stalled attempt must be for [`polish`].
const POLISH_RANGE: f64 = 1e3;

/// `1 / w` of the weighted least-norm step for joint `j` at `q`, whose last step was `last`:
/// `w = 1 + |∂H/∂q|` with `H = r² / (4 (hi − q)(q − lo))` (r the range) when the last step went
/// towards the nearer limit, else 1. Limits that a revolute joint's range takes modulo 2π
/// (a range of nearly 2π or more) cut nothing and weigh nothing.
fn limit_inverse_weight(j: &Joint, q: f64, last: f64) -> f64 {
    let (lo, hi) = (j.limits.lower, j.limits.upper);
    let r = hi - lo;
    if !r.is_finite() || (j.kind == JointKind::Revolute && r >= std::f64::consts::TAU - 0.2) {
        return 1.0;
    }
    let toward = 2.0 * q - hi - lo;
    if toward * last <= 0.0 {
        return 1.0;
    }
    let (a, b) = ((hi - q).max(1e-9), (q - lo).max(1e-9));
    1.0 / (1.0 + (r * r * toward / (4.0 * a * a * b * b)).abs())
}

/// The restarts' starting configurations: a Kronecker (Roberts R_d) low-discrepancy sequence over
/// the joints' sampling ranges, shifted by a hash of the target's bits and the seed. Successive
/// starts fill the space evenly (random draws repeat each other's basins), and a target gets the
/// same starts wherever it is solved.
struct Restarts {
    point: [f64; MAX_DOF],
    step: [f64; MAX_DOF],
}

impl Restarts {
    fn new(target: &IsometryMatrix3<f64>, seed: u64, dof: usize) -> Self {
        let mut h = seed ^ 0x9E37_79B9_7F4A_7C15;
        let words = target.rotation.matrix().iter().chain(target.translation.vector.iter());
        for x in words {
            h = splitmix(h ^ x.to_bits());
        }
        // φ_d: the positive root of x^(d+1) = x + 1; steps 1/φ_d^k are the R_d sequence's.
        let d = dof.max(1) as f64;
        let mut phi = 2.0f64;
        for _ in 0..30 {
            phi = (1.0 + phi).powf(1.0 / (d + 1.0));
        }
        let (mut point, mut step) = ([0.0; MAX_DOF], [0.0; MAX_DOF]);
        for k in 0..MAX_DOF {
            step[k] = phi.powi(-(k as i32 + 1));
            h = splitmix(h);
            point[k] = (h >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        }
        Restarts { point, step }
    }

    /// The next start, within every joint's sampling range.
    fn next(&mut self, model: &Model, q: &mut [f64]) {
        for (i, (qi, j)) in q.iter_mut().zip(model.joints()).enumerate() {
            self.point[i] = (self.point[i] + self.step[i]).fract();
            let (lo, hi) = j.limits.sampling_range();
            *qi = lo + (hi - lo) * self.point[i];
        }
    }
}

/// Iterations over which an attempt must halve its error to go on (else it restarts).
pub const STALL_WINDOW: usize = 10;

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Difference of joint values `a` and `b` of joint `joint`, rad or m; continuous joints modulo 2π.
pub(crate) fn joint_difference(joint: &crate::model::Joint, a: f64, b: f64) -> f64 {
    use std::f64::consts::TAU;
    let d = (a - b).abs();
    if joint.continuous {
        let d = d.rem_euclid(TAU);
        d.min(TAU - d)
    } else {
        d
    }
}

/// Euclidean distance between configurations, continuous joints compared modulo 2π.
fn joint_distance(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).zip(model.joints()).map(|((x, y), j)| joint_difference(j, *x, *y).powi(2)).sum::<f64>().sqrt()
}

mod many;
pub use many::{solve_all, solve_batch};
