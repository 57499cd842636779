//! The solver's clearance ([`IkOptions::clearance`](super::IkOptions::clearance)): a solution
//! counts only if every checked pair of the model's collision objects (self and world obstacles)
//! keeps at least `min_distance`, and each step is corrected so that it keeps clear.
//!
//! # Method (Faverjon & Tournassoud's velocity damper, on the step)
//! At the current configuration the [`MAX_ROWS`] closest checked pairs within [`INFLUENCE`] of the
//! minimum constrain the step: a pair at distance `d_k` with distance Jacobian `a_k` may come closer
//! by at most a fraction `ξ` of its gap to the minimum `d`, `a_k · Δq ≥ −ξ (d_k − d)` (a pair already
//! too close must move out by `ξ` of its shortfall). The damped least-squares step `Δq₀` of the task
//! is corrected by the smallest `δ` in the metric of its own normal equations,
//! `H = Jᵀ J + λ I`: minimise `½ δᵀ H δ` subject to `a_k · (Δq₀ + δ) ≥ b_k`, so the correction
//! moves the arm where the task cares least (the elbow about the wrist, when the tool's pose is
//! what counts). The constraints are few (≤ [`MAX_ROWS`]) and the dual of that quadratic programme
//! is solved by projected Gauss–Seidel and one exact solve on its active rows, in the workspace's
//! fixed buffers (no allocation).
//!
//! The step's merit is the task cost plus `½ PENALTY · Σ max(0, d − d_k)²` over every checked pair,
//! so a trial that ends too close is worth less than one that keeps clear; `ξ` halves on each
//! rejected trial (the correction then asks for less, as the damping makes the task step shorter).

use crate::clearance::{distance_jacobian_on_frames, distance_on_poses, fill_object_poses, lower_bound_on_poses};
use crate::collision::PairDistance;
use crate::data::Data;
use crate::error::Result;
use crate::math::{cholesky_in_place, cholesky_substitute as cholesky_solve};
use crate::model::Model;
use nalgebra::IsometryMatrix3;

/// The most pairs that constrain one step: the closest ones.
pub(super) const MAX_ROWS: usize = 8;

/// How far beyond the minimum a pair starts to constrain the step, m.
pub(super) const INFLUENCE: f64 = 0.05;

/// The fraction `ξ` of its gap to the minimum a pair may close in one step (before rejections).
pub(super) const APPROACH: f64 = 0.5;

/// The largest correction of one joint in one step, rad or m.
const MAX_CORRECTION: f64 = 0.3;

/// Sweeps of the dual's projected Gauss–Seidel at most.
const DUAL_SWEEPS: usize = 200;

/// Weight of the squared shortfall in the merit (1/m²: a 1 mm shortfall costs as much as a 4.5 mm
/// task error).
const PENALTY: f64 = 10.0;

/// The constraints of the current configuration and the buffers of the correction.
#[derive(Debug, Clone)]
pub(super) struct ClearanceRows {
    dof: usize,
    /// How many rows hold a constraint.
    count: usize,
    /// Their distances, m, closest first.
    distance: [f64; MAX_ROWS],
    /// Their distance Jacobians, `MAX_ROWS × dof`, row-major.
    rows: Vec<f64>,
    /// `H` and then its Cholesky factor (`dof × dof`, lower triangle).
    h: Vec<f64>,
    /// `H⁻¹ a_kᵀ` for each row (`MAX_ROWS × dof`).
    solved: Vec<f64>,
    /// The objects' world poses at the configuration [`shortfall`] last saw (sized for the model's
    /// objects; grown, once, if its geometry grew).
    poses: Vec<IsometryMatrix3<f64>>,
}

impl ClearanceRows {
    pub(super) fn new(dof: usize) -> Self {
        ClearanceRows {
            dof,
            count: 0,
            distance: [0.0; MAX_ROWS],
            rows: vec![0.0; MAX_ROWS * dof],
            h: vec![0.0; dof * dof],
            solved: vec![0.0; MAX_ROWS * dof],
            poses: Vec::new(),
        }
    }

    /// A workspace for `model`'s objects too.
    pub(super) fn for_model(model: &Model) -> Self {
        let mut rows = ClearanceRows::new(model.dof());
        rows.poses = vec![IsometryMatrix3::identity(); model.collision_geometry().len()];
        rows
    }

    /// Takes the objects' world poses from the frames of the last forward kinematics.
    fn take_poses(&mut self, model: &Model, data: &Data) {
        let n = model.collision_geometry().len();
        if self.poses.len() < n {
            self.poses.resize(n, IsometryMatrix3::identity());
        }
        fill_object_poses(model, data, &mut self.poses[..n]);
    }

    /// The squared shortfall below `min_distance` summed over every checked pair, m², at the
    /// configuration of the last forward kinematics in `data` (whose object poses it keeps for
    /// [`ClearanceRows::collect`]).
    pub(super) fn shortfall(&mut self, model: &Model, data: &Data, min_distance: f64) -> Result<f64> {
        self.take_poses(model, data);
        let poses = &self.poses;
        let mut sum = 0.0;
        for (i, j) in model.collision_geometry().checked_pairs() {
            if lower_bound_on_poses(model, poses, i, j, min_distance) < min_distance {
                let gap = min_distance - distance_on_poses(model, poses, i, j)?.distance;
                if gap > 0.0 {
                    sum += gap * gap;
                }
            }
        }
        Ok(sum)
    }

    /// Collects the constraints of the configuration of the last forward kinematics in `data` (the
    /// one [`ClearanceRows::shortfall`] last saw, whose object poses it uses): the [`MAX_ROWS`]
    /// closest checked pairs below `min_distance + INFLUENCE`, with their Jacobians.
    pub(super) fn collect(&mut self, model: &Model, data: &Data, min_distance: f64) -> Result<()> {
        let mut kept: [Option<(usize, usize, PairDistance)>; MAX_ROWS] = [None; MAX_ROWS];
        let reach = min_distance + INFLUENCE;
        self.count = 0;
        for (i, j) in model.collision_geometry().checked_pairs() {
            let farthest_kept = if self.count == MAX_ROWS { self.distance[MAX_ROWS - 1] } else { reach };
            if lower_bound_on_poses(model, &self.poses, i, j, farthest_kept) >= farthest_kept {
                continue;
            }
            let d = distance_on_poses(model, &self.poses, i, j)?;
            if d.distance >= farthest_kept {
                continue;
            }
            // Insert in distance order, dropping the farthest when full.
            let mut at = self.count.min(MAX_ROWS - 1);
            while at > 0 && self.distance[at - 1] > d.distance {
                if at < MAX_ROWS {
                    self.distance[at] = self.distance[at - 1];
                    kept[at] = kept[at - 1];
                }
                at -= 1;
            }
            self.distance[at] = d.distance;
            kept[at] = Some((i, j, d));
            self.count = (self.count + 1).min(MAX_ROWS);
        }
        for (k, entry) in kept.iter().take(self.count).enumerate() {
            if let Some((i, j, d)) = entry {
                distance_jacobian_on_frames(model, data, *i, *j, d, &mut self.rows[k * self.dof..][..self.dof]);
            }
        }
        Ok(())
    }

    /// Corrects `step` (the task's damped step, `dof` values) in place so that every collected pair
    /// keeps `a_k · step ≥ −approach (d_k − min_distance)`, by the `H`-smallest change, with `H =
    /// jmᵀ jm + λ I` from the masked, weighted `6 × dof` Jacobian `jm` (column-major slice).
    pub(super) fn correct(&mut self, jm: &[f64], lambda: f64, min_distance: f64, approach: f64, step: &mut [f64]) {
        let n = self.dof;
        if self.count == 0 {
            return;
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        // The increase each row still needs: c_k = b_k − a_k · step.
        let mut needed = [0.0; MAX_ROWS];
        for (k, c) in needed.iter_mut().enumerate().take(self.count) {
            *c = -approach * (self.distance[k] - min_distance) - dot(&self.rows[k * n..][..n], step);
        }
        if needed[..self.count].iter().all(|&c| c <= 0.0) {
            return;
        }
        // H = jmᵀ jm + λ I (a floor on λ keeps it definite where the masked task leaves joints free).
        for r in 0..n {
            for c in 0..=r {
                let v = dot(&jm[r * 6..][..6], &jm[c * 6..][..6]);
                self.h[r * n + c] = v + if r == c { lambda.max(1e-9) } else { 0.0 };
            }
        }
        if !cholesky_in_place(&mut self.h, n) {
            return;
        }
        for k in 0..self.count {
            let y = &mut self.solved[k * n..][..n];
            y.copy_from_slice(&self.rows[k * n..][..n]);
            cholesky_solve(&self.h, n, y);
        }
        // S = A H⁻¹ Aᵀ over the rows.
        let mut s = [0.0; MAX_ROWS * MAX_ROWS];
        for a in 0..self.count {
            for b in 0..self.count {
                s[a * MAX_ROWS + b] = dot(&self.rows[a * n..][..n], &self.solved[b * n..][..n]);
            }
        }
        // The dual: maximise cᵀμ − ½ μᵀ S μ over μ ≥ 0, then δ = H⁻¹ Aᵀ μ. Projected Gauss–Seidel
        // finds which rows are active (it cannot cycle, as an active set can on nearly dependent
        // rows); one solve on those rows then makes them exact.
        let mut mu = [0.0; MAX_ROWS];
        for _ in 0..DUAL_SWEEPS {
            let mut moved = 0.0f64;
            for k in 0..self.count {
                let row_sum: f64 = (0..self.count).map(|l| s[k * MAX_ROWS + l] * mu[l]).sum();
                let next = (mu[k] + (needed[k] - row_sum) / s[k * MAX_ROWS + k].max(1e-300)).max(0.0);
                moved = moved.max((next - mu[k]).abs() * s[k * MAX_ROWS + k].sqrt());
                mu[k] = next;
            }
            if moved < 1e-15 {
                break;
            }
        }
        let mut active = [false; MAX_ROWS];
        for k in 0..self.count {
            active[k] = mu[k] > 0.0;
        }
        let mut exact = [0.0; MAX_ROWS];
        solve_active(&s, &needed, &active, self.count, &mut exact);
        let keeps_all = (0..self.count)
            .all(|k| exact[k] >= 0.0 && (0..self.count).map(|l| s[k * MAX_ROWS + l] * exact[l]).sum::<f64>() >= needed[k] - 1e-12);
        if keeps_all {
            mu = exact;
        }
        // δ = Σ μ_k H⁻¹ a_k, at most MAX_CORRECTION per joint: rows that cannot all be kept (an arm
        // squeezed between two obstacles) drive μ up without bound.
        let largest = (0..n).map(|c| (0..self.count).map(|k| mu[k] * self.solved[k * n + c]).sum::<f64>().abs()).fold(0.0, f64::max);
        let scale = if largest > MAX_CORRECTION { MAX_CORRECTION / largest } else { 1.0 };
        for k in 0..self.count {
            if mu[k] != 0.0 {
                for (x, y) in step.iter_mut().zip(&self.solved[k * n..][..n]) {
                    *x += scale * mu[k] * y;
                }
            }
        }
    }
}

/// μ on the active rows from `S_W μ_W = c_W` (a small ridge keeps nearly parallel rows solvable);
/// zero elsewhere.
fn solve_active(
    s: &[f64; MAX_ROWS * MAX_ROWS],
    needed: &[f64; MAX_ROWS],
    active: &[bool; MAX_ROWS],
    count: usize,
    mu: &mut [f64; MAX_ROWS],
) {
    let mut index = [0usize; MAX_ROWS];
    let mut m = 0;
    for k in 0..count {
        if active[k] {
            index[m] = k;
            m += 1;
        }
    }
    *mu = [0.0; MAX_ROWS];
    let mut w = [0.0; MAX_ROWS * MAX_ROWS];
    let mut rhs = [0.0; MAX_ROWS];
    for a in 0..m {
        for b in 0..m {
            w[a * m + b] = s[index[a] * MAX_ROWS + index[b]];
        }
        w[a * m + a] += 1e-12 * (1.0 + w[a * m + a]);
        rhs[a] = needed[index[a]];
    }
    if cholesky_in_place(&mut w[..m * m], m) {
        cholesky_solve(&w[..m * m], m, &mut rhs[..m]);
        for a in 0..m {
            mu[index[a]] = rhs[a];
        }
    }
}

/// The merit's term for a squared shortfall `sum` (m²).
pub(super) fn penalty(sum: f64) -> f64 {
    0.5 * PENALTY * sum
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    /// The correction against the quadratic programme's optimality conditions, on random problems:
    /// every constraint holds, the multipliers are ≥ 0 and vanish on slack rows, and `H δ = Aᵀ μ`.
    #[test]
    fn the_correction_solves_its_quadratic_programme() {
        let mut rng = Rng::new(61);
        let n = 6;
        let mut solved_with_active = 0;
        for _ in 0..500 {
            let mut rows = ClearanceRows::new(n);
            // Up to five random rows in six joints: independent, so the constraints can all be kept.
            rows.count = 1 + (rng.next_u64() % 5) as usize;
            for k in 0..rows.count {
                rows.distance[k] = rng.uniform(-0.01, 0.05);
                for c in 0..n {
                    rows.rows[k * n + c] = rng.uniform(-0.5, 0.5);
                }
            }
            let jm: Vec<f64> = (0..6 * n).map(|_| rng.uniform(-0.6, 0.6)).collect();
            let lambda = rng.uniform(1e-4, 1.0);
            let mut step: Vec<f64> = (0..n).map(|_| rng.uniform(-0.02, 0.02)).collect();
            let before = step.clone();
            rows.correct(&jm, lambda, 0.01, APPROACH, &mut step);
            let delta: Vec<f64> = step.iter().zip(&before).map(|(a, b)| a - b).collect();
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            for k in 0..rows.count {
                let bound = -APPROACH * (rows.distance[k] - 0.01);
                let got = dot(&rows.rows[k * n..][..n], &step);
                assert!(got >= bound - 1e-9, "row {k}: {got} < {bound}");
            }
            // H δ must be a non-negative combination of the rows that are tight.
            let mut h = vec![0.0; n * n];
            for r in 0..n {
                for c in 0..n {
                    h[r * n + c] = dot(&jm[r * 6..][..6], &jm[c * 6..][..6]) + if r == c { lambda } else { 0.0 };
                }
            }
            let h_delta: Vec<f64> = (0..n).map(|r| dot(&h[r * n..][..n], &delta)).collect();
            if delta.iter().all(|d| *d == 0.0) {
                // No correction: the task step must already have kept every row.
                assert!((0..rows.count).all(|k| dot(&rows.rows[k * n..][..n], &before) >= -APPROACH * (rows.distance[k] - 0.01)));
                continue;
            }
            // Stationarity: H δ = Σ μ_k a_k over the tight rows, with every μ_k ≥ 0 (least squares
            // for μ on the tight rows, when they are independent).
            let tight: Vec<usize> = (0..rows.count)
                .filter(|&k| dot(&rows.rows[k * n..][..n], &step) - (-APPROACH * (rows.distance[k] - 0.01)) < 1e-9)
                .collect();
            assert!(!tight.is_empty(), "a correction with no tight row");
            let m = tight.len();
            if m > n - 1 {
                continue;
            }
            let mut gram = vec![0.0; m * m];
            let mut rhs = vec![0.0; m];
            for (a, &ka) in tight.iter().enumerate() {
                for (b, &kb) in tight.iter().enumerate() {
                    gram[a * m + b] = dot(&rows.rows[ka * n..][..n], &rows.rows[kb * n..][..n]);
                }
                rhs[a] = dot(&rows.rows[ka * n..][..n], &h_delta);
            }
            if !cholesky_in_place(&mut gram, m) {
                continue;
            }
            cholesky_solve(&gram, m, &mut rhs);
            let scale = h_delta.iter().map(|v| v.abs()).fold(0.0, f64::max);
            for (c, &hd) in h_delta.iter().enumerate() {
                let combined: f64 = tight.iter().zip(&rhs).map(|(&k, mu)| mu * rows.rows[k * n + c]).sum();
                assert!((hd - combined).abs() <= 1e-6 * scale.max(1e-9), "H δ is not a combination of the tight rows");
            }
            assert!(rhs.iter().all(|&mu| mu >= -1e-6 * scale.max(1e-9)), "a negative multiplier: {rhs:?}");
            solved_with_active += 1;
        }
        assert!(solved_with_active > 100, "{solved_with_active} problems needed a correction");
        // Rows that cannot all be kept (a and −a both asking to move out): a finite, bounded step.
        let mut rows = ClearanceRows::new(n);
        rows.count = 2;
        rows.distance[..2].copy_from_slice(&[-0.02, -0.02]);
        for c in 0..n {
            rows.rows[c] = 0.3;
            rows.rows[n + c] = -0.3;
        }
        let jm: Vec<f64> = (0..6 * n).map(|k| if k % 7 == 0 { 0.5 } else { 0.0 }).collect();
        let mut step = vec![0.0; n];
        rows.correct(&jm, 1e-3, 0.01, APPROACH, &mut step);
        assert!(step.iter().all(|x| x.is_finite() && x.abs() <= MAX_CORRECTION + 1e-12), "{step:?}");
    }

    #[test]
    fn cholesky_solves_a_definite_system_and_refuses_an_indefinite_one() {
        let mut a = [4.0, 0.0, 0.0, 2.0, 5.0, 0.0, 0.4, 1.0, 3.0];
        let full = [[4.0, 2.0, 0.4], [2.0, 5.0, 1.0], [0.4, 1.0, 3.0]];
        assert!(cholesky_in_place(&mut a, 3));
        let mut x = [1.0, -2.0, 0.5];
        cholesky_solve(&a, 3, &mut x);
        for (r, row) in full.iter().enumerate() {
            let b: f64 = row.iter().zip(&x).map(|(m, v)| m * v).sum();
            assert!((b - [1.0, -2.0, 0.5][r]).abs() < 1e-12);
        }
        let mut bad = [1.0, 0.0, 2.0, 1.0];
        assert!(!cholesky_in_place(&mut bad, 2));
    }
}
