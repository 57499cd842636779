//! Where the restarts start: a low-discrepancy sequence over the joints' ranges, shifted by a hash
//! of the target, and a sweep along a near self-motion when the restarts keep ending at the same
//! singular point.

use nalgebra::{IsometryMatrix3, Matrix6, Matrix6xX};

use super::limits::{into_limits, joint_difference};
use super::options::IkOptions;
use crate::model::{Joint, JointKind, Model, MAX_DOF};
use crate::random::splitmix64 as splitmix;

/// The restarts' starting configurations: a Kronecker (Roberts R_d) low-discrepancy sequence over
/// the joints' sampling ranges, shifted by a hash of the target's bits and the seed. Successive
/// starts fill the space evenly (random draws repeat each other's basins), and a target gets the
/// same starts wherever it is solved.
pub(super) struct Restarts {
    point: [f64; MAX_DOF],
    step: [f64; MAX_DOF],
}

impl Restarts {
    pub(super) fn new(target: &IsometryMatrix3<f64>, seed: u64, dof: usize) -> Self {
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
    pub(super) fn next(&mut self, model: &Model, q: &mut [f64]) {
        for (i, (qi, j)) in q.iter_mut().zip(model.joints()).enumerate() {
            self.point[i] = (self.point[i] + self.step[i]).fract();
            let (lo, hi) = j.limits.sampling_range();
            *qi = lo + (hi - lo) * self.point[i];
        }
    }
}

/// A singular point counts as a fold when its Jacobian's smallest singular value (of the generic
/// rank) is at most this fraction of the largest: the folds found were at 1e-5 to 1e-11.
const FOLD_SINGULAR: f64 = 1e-3;

/// Two stalls are at the same point when no joint differs by more than this, rad or m.
const FOLD_REVISIT: f64 = 1e-2;

/// Two joints' axes nearly coincide when their twists at the tool (Jacobian columns, m and rad per
/// rad) differ by at most this, up to sign: about 0.2 rad (11°) between intersecting axes.
const COINCIDENT: f64 = 0.2;

/// Starts of a sweep: the pair counter-rotated by ±π/4, ±π/2, ±3π/4, ±π, a turn in steps of π/4
/// (from the fold, the starts that led to the solution spanned 1.4–1.6 rad of the turn in the two
/// cases scanned).
const SWEEP_STARTS: usize = 8;

/// The sweep's step, rad.
const SWEEP_STEP: f64 = std::f64::consts::FRAC_PI_4;

/// Restarts along a near self-motion. Near a singular arm two revolute joints can have nearly
/// coincident axes (a roll–pitch–roll wrist with its pitch near where the rolls align): turning
/// one forward and the other back hardly moves the tool, so the error has a long, flat valley
/// around that turn, with the solution somewhere along it and, elsewhere, singular points short of
/// the target where the error's gradient vanishes (folds, local minima). Restarts drawn over the
/// whole space keep sliding into the fold; once an attempt ends near the target at the same fold
/// as the previous attempt that ended near it, the next [`SWEEP_STARTS`] restarts start from it
/// with the pair counter-rotated around the turn (once per solve).
#[derive(Debug, Default)]
pub(super) struct Sweep {
    /// The last near-target stop is in the fold buffer.
    seen: bool,
    /// The fold was confirmed (its sweep chosen, or none possible): no further checks.
    decided: bool,
    /// The joints to counter-rotate, and the sign that makes their motions cancel.
    pair: Option<(usize, usize, f64)>,
    /// Sweep starts used.
    done: usize,
}

impl Sweep {
    /// Records that an attempt ended unconverged near the target at `q` (kept in `fold`), and
    /// returns whether the previous such attempt ended at the same point (then [`Sweep::decide`]
    /// is due), while the sweep is undecided.
    pub(super) fn revisits(&mut self, joints: &[Joint], q: &[f64], fold: &mut [f64]) -> bool {
        if self.decided {
            return false;
        }
        let again = self.seen && q.iter().zip(fold.iter()).zip(joints).all(|((a, b), j)| joint_difference(j, *a, *b) < FOLD_REVISIT);
        fold.copy_from_slice(q);
        self.seen = true;
        again
    }

    /// At a point two attempts ended at, where the unmasked world Jacobian is `jm`: when it is
    /// singular (a fold), the sweep is decided, along its pair of nearly coincident axes if any.
    pub(super) fn decide(&mut self, joints: &[Joint], jm: &Matrix6xX<f64>, o: &IkOptions) {
        if singular(jm, o) {
            self.decided = true;
            self.pair = coincident_pair(joints, jm);
        }
    }

    /// Writes the sweep's next start into `q` and returns true, or false once the sweep is done
    /// (or there is none).
    #[inline(never)]
    pub(super) fn next(&mut self, joints: &[Joint], fold: &[f64], q: &mut [f64]) -> bool {
        let Some((i, k, sign)) = self.pair else { return false };
        if self.done == SWEEP_STARTS {
            return false;
        }
        let t = SWEEP_STEP * (self.done / 2 + 1) as f64 * if self.done.is_multiple_of(2) { 1.0 } else { -1.0 };
        self.done += 1;
        q.copy_from_slice(fold);
        q[i] = into_limits(&joints[i], fold[i] + t);
        q[k] = into_limits(&joints[k], fold[k] - sign * t);
        true
    }
}

/// Whether the masked, weighted Jacobian (`jm` unmasked, rows scaled here) is singular: its r-th
/// singular value (r the generic rank, min(dof, masked axes)) at most [`FOLD_SINGULAR`] times the
/// largest. From the eigenvalues of the 6 × 6 `J Jᵀ` (no allocation).
fn singular(jm: &Matrix6xX<f64>, o: &IkOptions) -> bool {
    let rank = jm.ncols().min(o.mask.iter().filter(|m| **m).count());
    if rank == 0 {
        return false;
    }
    let mut a = Matrix6::zeros();
    for col in jm.column_iter() {
        a.ger(1.0, &col, &col, 1.0); // a += col colᵀ
    }
    let s: [f64; 6] = std::array::from_fn(|k| if o.mask[k] { o.weights[k].sqrt() } else { 0.0 });
    for r in 0..6 {
        for c in 0..6 {
            a[(r, c)] *= s[r] * s[c];
        }
    }
    let mut eigenvalues: [f64; 6] = a.symmetric_eigenvalues().into();
    eigenvalues.sort_by(|x, y| y.total_cmp(x));
    eigenvalues[0] > 0.0 && eigenvalues[rank - 1] <= FOLD_SINGULAR * FOLD_SINGULAR * eigenvalues[0]
}

/// The pair of revolute joints whose twists (columns of the unmasked world Jacobian `jm`) differ
/// least up to sign, with that sign, when they differ by at most [`COINCIDENT`].
fn coincident_pair(joints: &[Joint], jm: &Matrix6xX<f64>) -> Option<(usize, usize, f64)> {
    let revolute = |c: usize| joints[c].kind == JointKind::Revolute;
    let mut best: Option<(usize, usize, f64, f64)> = None;
    for i in (0..jm.ncols()).filter(|&c| revolute(c)) {
        for k in (i + 1..jm.ncols()).filter(|&c| revolute(c)) {
            let (a, b) = (jm.column(i), jm.column(k));
            let sign = if a.fixed_rows::<3>(3).dot(&b.fixed_rows::<3>(3)) < 0.0 { -1.0 } else { 1.0 };
            let deviation = (a - b * sign).norm();
            if deviation <= COINCIDENT && best.is_none_or(|(_, _, _, d)| deviation < d) {
                best = Some((i, k, sign, deviation));
            }
        }
    }
    best.map(|(i, k, sign, _)| (i, k, sign))
}
