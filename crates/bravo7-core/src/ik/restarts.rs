//! Where the restarts start: a low-discrepancy sequence over the joints' ranges, shifted by a hash
//! of the target.

use nalgebra::IsometryMatrix3;

use crate::model::{Model, MAX_DOF};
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
