//! The solver's settings and their checks: [`IkOptions`] with its defaults, and the bound on the
//! work one call may ask for.

use nalgebra::IsometryMatrix3;

use crate::error::{bad_argument, Result};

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
    /// When set (m), a solution counts as converged only if every checked pair of the model's
    /// collision objects (self and world obstacles, [`crate::model::CollisionGeometry`]) keeps at
    /// least this signed distance, and each step is corrected to keep clear (see
    /// `ik/clearance.rs`, docs/ik.md); without it the geometry is not looked at (default None). (Not called
    /// `min_distance`: [`solve_all`](super::solve_all)'s `min_distance` is the joint-space separation
    /// of distinct solutions.)
    pub clearance: Option<f64>,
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
            clearance: None,
        }
    }
}

/// The most work one call may ask for, in iterations × dof² (an iteration's cost grows with the
/// square of the joints): `(max_restarts + 1) × (max_iterations + 1) × dof²` for [`solve`](fn@super::solve),
/// `attempts × (max_iterations + 1) × dof²` for [`solve_all`](super::solve_all). For a six-joint arm that is a
/// million iterations, about a second; a single solve cannot be interrupted, so it is bounded.
pub const MAX_IK_WORK: usize = 36_000_000;

pub(super) fn validate(target: &IsometryMatrix3<f64>, o: &IkOptions) -> Result<()> {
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
    if let Some(d) = o.clearance {
        if !d.is_finite() || d.abs() > 1.0 {
            return Err(bad_argument("clearance", format!("expected a finite distance in m within ±1, got {d}")));
        }
    }
    if !o.mask.iter().any(|&m| m) {
        return Err(bad_argument("mask", "expected at least one task axis, got none"));
    }
    Ok(())
}

/// Errors unless `runs` solver runs of `max_iterations` fit [`MAX_IK_WORK`] on a model of `dof`
/// joints. `what` names the arguments that set `runs` and `max_iterations`.
pub(super) fn check_work(what: &str, runs: usize, max_iterations: usize, dof: usize) -> Result<()> {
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
