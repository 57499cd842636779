//! The solver loop: one target from one guess, damped least-squares attempts with the joint limits
//! as an active set, restarted when they stall.

use nalgebra::{IsometryMatrix3, Matrix6, UnitQuaternion, Vector3, Vector6};

use super::clearance::{penalty, ClearanceRows, APPROACH};
use super::limits::{into_limits, joint_distance, limit_inverse_weight, limit_stop};
use super::options::{check_work, validate, IkOptions};
use super::restarts::{Restarts, Sweep};
use crate::data::Data;
use crate::error::{bad_argument, Error, Result};
use crate::jacobian::{jacobian_at_frames, JacobianFrame};
use crate::kinematics::forward_kinematics;
use crate::model::Model;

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
/// it once per model (this allocates); [`solve`] and [`solve_all`](super::solve_all) then allocate nothing.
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
    fold: Vec<f64>,
    clearance: ClearanceRows,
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
            fold: vec![0.0; n],
            clearance: ClearanceRows::for_model(model),
        }
    }
}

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

/// The merit of the configuration of the last forward kinematics: the task's cost plus, with
/// [`IkOptions::clearance`], the clearance penalty; and whether the clearance is kept.
fn merit(model: &Model, data: &Data, rows: &mut ClearanceRows, e: &Vector6<f64>, o: &IkOptions) -> Result<(f64, bool)> {
    let cost = 0.5 * e.norm_squared();
    match o.clearance {
        None => Ok((cost, true)),
        Some(d) => {
            let short = rows.shortfall(model, data, d)?;
            Ok((cost + penalty(short), short == 0.0))
        }
    }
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
    let mut sweep = Sweep::default();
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
            if !sweep.next(joints, &ik.fold, &mut ik.q) {
                starts.next(model, &mut ik.q);
            }
        }
        ik.dq.iter_mut().for_each(|d| *d = 0.0);
        let tool = *forward_kinematics(model, &mut ik.data, &ik.q)?;
        let (mut e, mut pos, mut rot) = task_error(&tool, target, o);
        let (mut cost, mut clear) = merit(model, &ik.data, &mut ik.clearance, &e, o)?;
        let mut approach = APPROACH;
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
        let mut attempt_converged = false;
        // One pass more than the iterations, so that the last step taken is recorded too.
        for iteration in 0..=o.max_iterations {
            if cost < best_cost {
                best_cost = cost;
                ik.best.copy_from_slice(&ik.q);
                report.position_error = pos;
                report.orientation_error = rot;
            }
            if pos <= o.position_tolerance && rot <= o.orientation_tolerance && clear {
                report.converged = true;
                if attempt == 0 {
                    ik.nearest.copy_from_slice(&ik.q);
                    report.position_error = pos;
                    report.orientation_error = rot;
                    return Ok(report);
                }
                found += 1;
                attempt_converged = true;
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
            // STALL_WINDOW iterations is creeping along a local minimum's floor: restart. Near the
            // target the cost need only fall by a tenth: there a nearly singular arm's steps along
            // a long curved valley are short, yet lead to the solution (docs/ik.md).
            if iteration > 0 && iteration % STALL_WINDOW == 0 {
                let needed = if near_target(pos, rot, o) { NEAR_PROGRESS } else { 0.5 };
                if cost > needed * checkpoint && !polish(&mut polished, &mut lambda, pos, rot, o) {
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
                if let Some(d) = o.clearance {
                    // The same frames: the pairs near this configuration constrain its steps.
                    ik.clearance.collect(model, &ik.data, d)?;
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
            if let Some(d) = o.clearance {
                ik.clearance.correct(ik.data.jacobian.as_slice(), lambda, d, approach, &mut ik.dq);
            }
            for c in 0..n {
                ik.q_try[c] = into_limits(&joints[c], ik.q[c] + ik.dq[c]);
            }
            let tool_try = *forward_kinematics(model, &mut ik.data, &ik.q_try)?;
            let (e_try, pos_try, rot_try) = task_error(&tool_try, target, o);
            let (cost_try, clear_try) = merit(model, &ik.data, &mut ik.clearance, &e_try, o)?;
            if cost_try < cost {
                std::mem::swap(&mut ik.q, &mut ik.q_try);
                (e, pos, rot, cost, clear) = (e_try, pos_try, rot_try, cost_try, clear_try);
                lambda = (lambda * 0.5).max(1e-12);
                approach = APPROACH;
                stale = true;
            } else {
                lambda *= 4.0;
                approach *= 0.5;
                if lambda > 1e6 && !polish(&mut polished, &mut lambda, pos, rot, o) {
                    break; // stalled: restart
                }
            }
        }
        if !attempt_converged && near_target(pos, rot, o) {
            note_stall(model, ik, &mut sweep, o)?;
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

/// Tells `sweep` where an attempt stopped near the target; at a point the previous such attempt
/// stopped at too, the FK and Jacobian there (taken afresh: `ik.data` may hold a rejected trial's)
/// decide whether the next restarts sweep a near self-motion. Out of line: rare, and kept out of
/// the solver loop's code.
#[cold]
#[inline(never)]
fn note_stall(model: &Model, ik: &mut IkWorkspace, sweep: &mut Sweep, o: &IkOptions) -> Result<()> {
    if sweep.revisits(model.joints(), &ik.q, &mut ik.fold) {
        forward_kinematics(model, &mut ik.data, &ik.q)?;
        jacobian_at_frames(model, &mut ik.data, JacobianFrame::World);
        sweep.decide(model.joints(), &ik.data.jacobian, o);
    }
    Ok(())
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

/// Within this many times the tolerances an attempt is near the target: its cost need only come
/// down to [`NEAR_PROGRESS`] of itself per [`STALL_WINDOW`], and where it stops is checked for a
/// fold (1e4 × 1e-6: 1 cm and 0.01 rad by default; the valley floors measured lay at 0.2–5 mm).
const NEAR_RANGE: f64 = 1e4;

/// The fraction of its cost (half the squared weighted error) an attempt near the target must come
/// down to per [`STALL_WINDOW`] (far from it: a half).
const NEAR_PROGRESS: f64 = 0.9;

/// Whether errors `pos` and `rot` are within [`NEAR_RANGE`] times the tolerances.
fn near_target(pos: f64, rot: f64, o: &IkOptions) -> bool {
    pos <= NEAR_RANGE * o.position_tolerance && rot <= NEAR_RANGE * o.orientation_tolerance
}

/// Iterations over which an attempt must halve its cost to go on, or near the target lower it by a
/// tenth (else it restarts).
pub const STALL_WINDOW: usize = 10;
