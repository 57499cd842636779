//! Many solves at once: a batch of targets (over threads, or warm-started along a path) and all the
//! distinct solutions of one target.

use nalgebra::IsometryMatrix3;

use super::limits::joint_difference;
use super::options::{check_work, validate, IkOptions};
use super::solve::{solve, IkReport, IkWorkspace};
use crate::error::{bad_argument, Error, Result};
use crate::model::Model;
use crate::random::Rng;

/// The most distinct solutions [`solve_all`] keeps (a 6R arm has at most 16; the bound keeps the
/// comparison of each new solution with the kept ones cheap).
pub const MAX_SOLUTIONS: usize = 256;

/// Solves many targets. `targets` holds `N` poses; `q0` one guess (`dof`) for all or one per target
/// (`N × dof`); `q_out` receives `N × dof`, `reports` `N` entries. Every target is solved with
/// `options` as given, so entry `k` equals [`solve`] of `targets[k]` from its guess, bit for bit. With `warm_start`, each target starts from the previous target's solution
/// (following a trajectory), so targets are solved in order on one thread; otherwise the targets
/// are shared among `threads` threads (0: all cores), each with its own workspace. The results do
/// not depend on the number of threads.
#[allow(clippy::too_many_arguments)]
pub fn solve_batch(
    model: &Model,
    targets: &[IsometryMatrix3<f64>],
    q0: &[f64],
    warm_start: bool,
    options: &IkOptions,
    threads: usize,
    q_out: &mut [f64],
    reports: &mut [IkReport],
) -> Result<()> {
    let n = model.dof();
    let count = targets.len();
    if q0.len() != n && q0.len() != count * n {
        return Err(Error::SizeMismatch { what: "q0 (dof or N × dof)", expected: count * n, got: q0.len() });
    }
    crate::error::check_finite("q0", q0)?;
    if q_out.len() != count * n {
        return Err(Error::SizeMismatch { what: "q_out (N × dof)", expected: count * n, got: q_out.len() });
    }
    if reports.len() != count {
        return Err(Error::SizeMismatch { what: "reports (N)", expected: count, got: reports.len() });
    }
    for (k, t) in targets.iter().enumerate() {
        validate(t, options).map_err(|e| name_target(e, k))?;
    }
    let guess = |k: usize| if q0.len() == n { q0 } else { &q0[k * n..(k + 1) * n] };
    let solve_range = |start: usize, qs: &mut [f64], rs: &mut [IkReport]| -> Result<()> {
        let mut ws = IkWorkspace::new(model);
        for (i, (q, r)) in qs.chunks_exact_mut(n).zip(rs.iter_mut()).enumerate() {
            let k = start + i;
            *r = solve(model, &mut ws, &targets[k], guess(k), q, options).map_err(|e| name_target(e, k))?;
        }
        Ok(())
    };
    if warm_start {
        // Each target's guess is the previous solution: write the first guess into q_out[0] and chain.
        let mut ws = IkWorkspace::new(model);
        for k in 0..count {
            let (done, rest) = q_out.split_at_mut(k * n);
            let start: &[f64] = if k == 0 { guess(0) } else { &done[(k - 1) * n..] };
            reports[k] = solve(model, &mut ws, &targets[k], start, &mut rest[..n], options).map_err(|e| name_target(e, k))?;
        }
        return Ok(());
    }
    let threads = if threads == 0 { std::thread::available_parallelism().map_or(1, |p| p.get()) } else { threads }.clamp(1, count.max(1));
    let per = count.div_ceil(threads.max(1)).max(1);
    std::thread::scope(|scope| {
        let handles: Vec<_> = q_out
            .chunks_mut(per * n)
            .zip(reports.chunks_mut(per))
            .enumerate()
            .map(|(c, (qs, rs))| scope.spawn(move || solve_range(c * per, qs, rs)))
            .collect();
        handles.into_iter().try_for_each(|h| h.join().unwrap_or_else(|_| Err(bad_argument("ik batch", "a worker thread panicked"))))
    })
}

/// An error about "target" in a batch names the target: `targets[k]`.
fn name_target(e: Error, k: usize) -> Error {
    match e {
        Error::InvalidArgument { what, reason } if what == "target" => Error::InvalidArgument { what: format!("targets[{k}]"), reason },
        other => other,
    }
}

/// Distinct solutions for one target (at most [`MAX_SOLUTIONS`]): `attempts` solves from seeded random configurations within the
/// limits (no restarts each), kept when converged and more than `min_distance` rad (or m) away from
/// every solution kept so far (continuous joints compared modulo 2π). Sorted by distance from `q0`.
pub fn solve_all(
    model: &Model,
    ws: &mut IkWorkspace,
    target: &IsometryMatrix3<f64>,
    q0: &[f64],
    attempts: usize,
    min_distance: f64,
    options: &IkOptions,
) -> Result<Vec<Vec<f64>>> {
    let n = model.dof();
    model.check_q("q0", q0)?;
    let single = IkOptions { max_restarts: 0, ..*options };
    validate(target, &single)?;
    if attempts == 0 {
        return Err(bad_argument("attempts", "expected at least 1, got 0"));
    }
    check_work("attempts, max_iterations", attempts, options.max_iterations, n)?;
    if !(min_distance.is_finite() && min_distance >= 0.0) {
        return Err(bad_argument("min_distance", format!("expected a finite number >= 0 (rad or m), got {min_distance}")));
    }
    let joints = model.joints();
    let distance =
        |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).zip(joints).map(|((x, y), j)| joint_difference(j, *x, *y)).fold(0.0, f64::max) };
    let mut rng = Rng::new(options.seed);
    let mut found: Vec<Vec<f64>> = Vec::new();
    let mut guess = vec![0.0; n];
    let mut q = vec![0.0; n];
    for k in 0..attempts {
        if k == 0 {
            guess.copy_from_slice(q0);
        } else {
            model.random_configuration(&mut rng, &mut guess);
        }
        if solve(model, ws, target, &guess, &mut q, &single)?.converged && found.iter().all(|s| distance(s, &q) > min_distance) {
            found.push(q.clone());
            if found.len() == MAX_SOLUTIONS {
                break;
            }
        }
    }
    found.sort_by(|a, b| distance(a, q0).total_cmp(&distance(b, q0)));
    Ok(found)
}
