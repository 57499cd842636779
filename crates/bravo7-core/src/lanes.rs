//! Two derivative directions side by side, one lane each: RNEA's derivative sweeps by `q_k` and by
//! `q̇_k` start at the same body and see the same nominal motion, and everything they compute is
//! linear in the direction with nominal (`f64`) coefficients. So every operation is the same on
//! both lanes: written lane by lane over `[f64; 2]`, the compiler emits one packed (SSE2)
//! instruction where the one-direction code had two scalar ones.

use nalgebra::{Matrix3, Vector3, Vector6};

/// A value in each of the two lanes.
pub(crate) type Lanes = [f64; 2];

/// A 3-vector in each lane, `[coordinate][lane]`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Pair3(pub [Lanes; 3]);

#[inline(always)]
fn each(f: impl Fn(usize, usize) -> f64) -> Pair3 {
    Pair3([[f(0, 0), f(0, 1)], [f(1, 0), f(1, 1)], [f(2, 0), f(2, 1)]])
}

impl Pair3 {
    /// Lane `l`'s vector.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Vector3<f64> {
        Vector3::new(self.0[0][l], self.0[1][l], self.0[2][l])
    }

    /// Sets lane `l` to `v`.
    #[inline(always)]
    pub fn set_lane(&mut self, l: usize, v: &Vector3<f64>) {
        for e in 0..3 {
            self.0[e][l] = v[e];
        }
    }

    #[inline(always)]
    pub fn add(&self, o: &Pair3) -> Pair3 {
        each(|e, l| self.0[e][l] + o.0[e][l])
    }

    #[inline(always)]
    pub fn sub(&self, o: &Pair3) -> Pair3 {
        each(|e, l| self.0[e][l] - o.0[e][l])
    }

    #[inline(always)]
    pub fn scale(&self, s: f64) -> Pair3 {
        each(|e, l| self.0[e][l] * s)
    }

    /// The nominal `v` times each lane's scalar.
    #[inline(always)]
    pub fn times(v: &Vector3<f64>, s: &Lanes) -> Pair3 {
        each(|e, l| v[e] * s[l])
    }

    /// `self × v` in each lane.
    #[inline(always)]
    pub fn cross(&self, v: &Vector3<f64>) -> Pair3 {
        let x = &self.0;
        Pair3([
            [x[1][0] * v.z - x[2][0] * v.y, x[1][1] * v.z - x[2][1] * v.y],
            [x[2][0] * v.x - x[0][0] * v.z, x[2][1] * v.x - x[0][1] * v.z],
            [x[0][0] * v.y - x[1][0] * v.x, x[0][1] * v.y - x[1][1] * v.x],
        ])
    }

    /// `v × self` in each lane.
    #[inline(always)]
    pub fn crossed_by(&self, v: &Vector3<f64>) -> Pair3 {
        let x = &self.0;
        Pair3([
            [v.y * x[2][0] - v.z * x[1][0], v.y * x[2][1] - v.z * x[1][1]],
            [v.z * x[0][0] - v.x * x[2][0], v.z * x[0][1] - v.x * x[2][1]],
            [v.x * x[1][0] - v.y * x[0][0], v.x * x[1][1] - v.y * x[0][1]],
        ])
    }

    /// `v · self` in each lane.
    #[inline(always)]
    pub fn dot(&self, v: &Vector3<f64>) -> Lanes {
        let x = &self.0;
        [x[0][0] * v.x + x[1][0] * v.y + x[2][0] * v.z, x[0][1] * v.x + x[1][1] * v.y + x[2][1] * v.z]
    }

    /// `r self` in each lane.
    #[inline(always)]
    pub fn rotated(&self, r: &Matrix3<f64>) -> Pair3 {
        each(|e, l| r[(e, 0)] * self.0[0][l] + r[(e, 1)] * self.0[1][l] + r[(e, 2)] * self.0[2][l])
    }

    /// `rᵀ self` in each lane.
    #[inline(always)]
    pub fn rotated_back(&self, r: &Matrix3<f64>) -> Pair3 {
        each(|e, l| r[(0, e)] * self.0[0][l] + r[(1, e)] * self.0[1][l] + r[(2, e)] * self.0[2][l])
    }

    /// `z × self` in each lane.
    #[inline(always)]
    pub fn z_cross(&self) -> Pair3 {
        let x = &self.0;
        Pair3([[-x[1][0], -x[1][1]], [x[0][0], x[0][1]], [0.0, 0.0]])
    }
}

/// A spatial force `[F; n]` in each lane.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct PairForce {
    pub force: Pair3,
    pub moment: Pair3,
}

impl PairForce {
    #[inline(always)]
    pub fn add(&self, o: &PairForce) -> PairForce {
        PairForce { force: self.force.add(&o.force), moment: self.moment.add(&o.moment) }
    }

    /// Lane `l`'s force.
    #[inline(always)]
    pub fn lane(&self, l: usize) -> Vector6<f64> {
        let (f, n) = (self.force.lane(l), self.moment.lane(l));
        Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
    }

    /// Sets lane `l` to `f`.
    #[inline(always)]
    pub fn set_lane(&mut self, l: usize, f: &Vector6<f64>) {
        self.force.set_lane(l, &f.fixed_rows::<3>(0).into_owned());
        self.moment.set_lane(l, &f.fixed_rows::<3>(3).into_owned());
    }

    /// [`super::placements::force_to_parent`] in each lane: `F' = R F`, `n' = R n + p × F'`.
    #[inline(always)]
    pub fn carried_to_parent(&self, r: &Matrix3<f64>, p: &Vector3<f64>) -> PairForce {
        let force = self.force.rotated(r);
        PairForce { force, moment: self.moment.rotated(r).add(&force.crossed_by(p)) }
    }

    /// `m · self` for a motion `m = [v; ω]` in each lane: `v · F + ω · n`.
    #[inline(always)]
    pub fn dot(&self, m: &Vector6<f64>) -> Lanes {
        let (a, b) = (self.force.dot(&m.fixed_rows::<3>(0).into_owned()), self.moment.dot(&m.fixed_rows::<3>(3).into_owned()));
        [a[0] + b[0], a[1] + b[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    fn random3(rng: &mut Rng) -> Vector3<f64> {
        Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0))
    }

    /// Every lane operation against the same `Vector3` operation on each lane.
    #[test]
    fn lanes_match_vectors() {
        let mut rng = Rng::new(3);
        for _ in 0..100 {
            let (a, b, v) = (random3(&mut rng), random3(&mut rng), random3(&mut rng));
            let r =
                nalgebra::Rotation3::from_euler_angles(rng.uniform(-3.0, 3.0), rng.uniform(-1.0, 1.0), rng.uniform(-3.0, 3.0)).into_inner();
            let mut x = Pair3::default();
            x.set_lane(0, &a);
            x.set_lane(1, &b);
            let s = [rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0)];
            for (l, y) in [a, b].iter().enumerate() {
                let close = |p: Vector3<f64>, q: Vector3<f64>| assert!((p - q).amax() < 1e-15, "{p} {q}");
                close(x.cross(&v).lane(l), y.cross(&v));
                close(x.crossed_by(&v).lane(l), v.cross(y));
                close(x.rotated(&r).lane(l), r * y);
                close(x.rotated_back(&r).lane(l), r.tr_mul(y));
                close(x.z_cross().lane(l), Vector3::z().cross(y));
                close(Pair3::times(&v, &s).lane(l), v * s[l]);
                assert!((x.dot(&v)[l] - y.dot(&v)).abs() < 1e-15);
            }
        }
    }
}
