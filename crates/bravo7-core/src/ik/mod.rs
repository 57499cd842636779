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
//! has not halved in [`STALL_WINDOW`] iterations (near the target: not fallen by a tenth), or an
//! attempt runs out of iterations, the solver restarts from the next point of a low-discrepancy
//! sequence shifted by a hash of the target and `seed`, so a target's answer depends on it, its guess
//! and the options only (never on its place in a batch). Restarts take weighted least-norm steps that
//! slow joints nearing a limit. When an attempt stops near the target at the same singular point as
//! the previous attempt that stopped near it, and two joints' axes nearly coincide there, the next
//! restarts sweep that pair's counter-rotation (a near self-motion) around a turn. docs/ik.md says
//! why each of these is there.
//!
//! With [`IkOptions::clearance`] a solution must also keep every checked pair of the model's
//! collision objects that far apart, and each step is corrected by the pairs near it
//! (Faverjon–Tournassoud velocity dampers as inequality constraints on the step: `clearance.rs`).
//!
//! An unreachable target is not an error: the report says `converged = false` and the best
//! configuration found is returned.

mod clearance;
mod limits;
mod many;
mod options;
mod restarts;
mod solve;

pub use many::{solve_all, solve_batch, MAX_SOLUTIONS};
pub use options::{IkOptions, MAX_IK_WORK};
pub use solve::{solve, IkReport, IkWorkspace, STALL_WINDOW};
