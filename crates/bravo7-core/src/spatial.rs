//! Spatial (6-D) vector algebra in world coordinates, rows `[linear; angular]`.
//!
//! The dynamics run in Featherstone's "ground coordinates" (Pinocchio's WORLD convention): every
//! spatial motion and force vector is expressed in world axes *about the world origin*. A motion
//! `v = [v_O; ω]` holds the velocity of the body point passing through the origin and the angular
//! velocity; a force `f = [F; n_O]` the force and the moment about the origin. Inertias are summed
//! and forces accumulated without any change of frame.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// `v × m` for motion vectors (the derivative of `m` moving with velocity `v`).
#[inline(always)]
pub fn cross_motion(v: &Vector6<f64>, m: &Vector6<f64>) -> Vector6<f64> {
    let (vl, w) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
    let (ml, mw) = (m.fixed_rows::<3>(0), m.fixed_rows::<3>(3));
    let lin = w.cross(&ml) + vl.cross(&mw);
    let ang = w.cross(&mw);
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// `v ×* f` for a motion `v` and a force `f`.
#[inline(always)]
pub fn cross_force(v: &Vector6<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let (vl, w) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
    let (fl, n) = (f.fixed_rows::<3>(0), f.fixed_rows::<3>(3));
    let lin = w.cross(&fl);
    let ang = vl.cross(&fl) + w.cross(&n);
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// The 6 × 6 matrix of `f ↦ v ×* f`.
pub fn cross_force_matrix(v: &Vector6<f64>) -> Matrix6<f64> {
    let vl = skew(&v.fixed_rows::<3>(0).into_owned());
    let w = skew(&v.fixed_rows::<3>(3).into_owned());
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&w);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(&vl);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&w);
    m
}

/// `[x]×`, the matrix of `y ↦ x × y`.
#[inline(always)]
pub fn skew(x: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -x.z, x.y, x.z, 0.0, -x.x, -x.y, x.x, 0.0)
}

/// The spatial force `[F; x × F]` of a force `F` applied at the point `x`.
#[inline(always)]
pub fn force_at(x: &Vector3<f64>, f: &Vector3<f64>) -> Vector6<f64> {
    let n = x.cross(f);
    Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z)
}

/// Linear velocity of the body point at `x` for the spatial motion `v`: `v_O + ω × x`.
#[inline(always)]
pub fn point_velocity(v: &Vector6<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    v.fixed_rows::<3>(0) + v.fixed_rows::<3>(3).cross(x)
}

/// Rigid-body inertia about a frame's origin, in that frame's axes: mass `m`, first moment `h = m c`
/// (c the COM), and the rotational inertia `i_o` about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidInertia {
    /// Mass, kg.
    pub mass: f64,
    /// First moment of mass `m · c`, kg·m.
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin, kg·m².
    pub i_o: Matrix3<f64>,
}

impl RigidInertia {
    /// No mass at all.
    pub const ZERO: RigidInertia =
        RigidInertia { mass: 0.0, h: Vector3::new(0.0, 0.0, 0.0), i_o: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0) };

    /// From mass, COM and the tensor about the COM (all in the same frame).
    pub fn from_com(mass: f64, com: &Vector3<f64>, inertia_com: &Matrix3<f64>) -> Self {
        RigidInertia { mass, h: com * mass, i_o: inertia_com + crate::model::inertia::parallel_axis(mass, com) }
    }

    /// `I v` for a spatial motion `v`: `[m v_O − h × ω; I_O ω + h × v_O]`.
    #[inline(always)]
    pub fn mul(&self, v: &Vector6<f64>) -> Vector6<f64> {
        let (vl, w) = (v.fixed_rows::<3>(0).into_owned(), v.fixed_rows::<3>(3).into_owned());
        let lin = vl * self.mass - self.h.cross(&w);
        let ang = self.i_o * w + self.h.cross(&vl);
        Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
    }

    /// The inertia of the same body in a parent frame where this frame has rotation `r` and origin `p`.
    ///
    /// `I_O' = R I Rᵀ + m(|p|²E − ppᵀ) + 2(p·h')E − p h'ᵀ − h' pᵀ` with `h' = R h`, computed on the six
    /// distinct entries of the symmetric result.
    #[inline(always)]
    pub fn transformed(&self, r: &Matrix3<f64>, p: &Vector3<f64>) -> Self {
        let h_rot = r * self.h;
        let m = self.mass;
        let t = r * self.i_o;
        let diag = m * p.norm_squared() + 2.0 * p.dot(&h_rot);
        let entry = |a: usize, b: usize| -> f64 {
            let rir = t[(a, 0)] * r[(b, 0)] + t[(a, 1)] * r[(b, 1)] + t[(a, 2)] * r[(b, 2)];
            rir - m * p[a] * p[b] - p[a] * h_rot[b] - h_rot[a] * p[b]
        };
        let (xx, yy, zz) = (entry(0, 0) + diag, entry(1, 1) + diag, entry(2, 2) + diag);
        let (xy, xz, yz) = (entry(0, 1), entry(0, 2), entry(1, 2));
        RigidInertia { mass: m, h: h_rot + p * m, i_o: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz) }
    }

    /// The 6 × 6 matrix of [`RigidInertia::mul`].
    pub fn matrix(&self) -> Matrix6<f64> {
        let hx = skew(&self.h);
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(Matrix3::identity() * self.mass));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-hx));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        m.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.i_o);
        m
    }

    /// Sum of two inertias in the same frame.
    #[inline(always)]
    pub fn add(&self, o: &RigidInertia) -> RigidInertia {
        RigidInertia { mass: self.mass + o.mass, h: self.h + o.h, i_o: self.i_o + o.i_o }
    }
}

/// A general symmetric 6 × 6 inertia (e.g. added mass) moved to a parent frame where this frame has
/// rotation `r` and origin `p`: `X* M X⁻¹` with `X` the motion transform from this frame to the parent.
pub fn transform_inertia6(m: &Matrix6<f64>, r: &Matrix3<f64>, p: &Vector3<f64>) -> Matrix6<f64> {
    // Motion transform parent ← child: v_parent = [R v + p × (R ω); R ω] = X v with
    // X = [[R, [p]× R], [0, R]]; forces transform with X* = X⁻ᵀ = [[R, 0], [[p]× R, R]].
    let px_r = skew(p) * r;
    let mut x_force = Matrix6::zeros();
    x_force.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
    x_force.fixed_view_mut::<3, 3>(3, 0).copy_from(&px_r);
    x_force.fixed_view_mut::<3, 3>(3, 3).copy_from(r);
    // M' = X* M X⁻¹ = X* M (X*)ᵀ.
    x_force * m * x_force.transpose()
}

/// The world motion subspace of a joint whose joint frame is `frame` (world ← joint frame; the joint
/// moves about or along the frame's `z`): revolute `[p × z; z]`, prismatic `[z; 0]`, a spatial motion
/// about the world origin.
#[inline(always)]
pub fn motion_subspace(kind: crate::model::JointKind, frame: &nalgebra::IsometryMatrix3<f64>) -> Vector6<f64> {
    let z: Vector3<f64> = frame.rotation.matrix().column(2).into_owned();
    match kind {
        crate::model::JointKind::Revolute => {
            let l = frame.translation.vector.cross(&z);
            Vector6::new(l.x, l.y, l.z, z.x, z.y, z.z)
        }
        crate::model::JointKind::Prismatic => Vector6::new(z.x, z.y, z.z, 0.0, 0.0, 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    fn rand6(rng: &mut Rng) -> Vector6<f64> {
        Vector6::from_fn(|_, _| rng.uniform(-1.0, 1.0))
    }

    #[test]
    fn cross_products_are_dual_and_rigid_inertia_matches_its_matrix() {
        let mut rng = Rng::new(1);
        for _ in 0..100 {
            let (v, m, f) = (rand6(&mut rng), rand6(&mut rng), rand6(&mut rng));
            // (v × m) · f = −m · (v ×* f)
            assert!((cross_motion(&v, &m).dot(&f) + m.dot(&cross_force(&v, &f))).abs() < 1e-14);
            assert!((cross_force_matrix(&v) * f - cross_force(&v, &f)).amax() < 1e-15);
            let c = Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
            let ri = RigidInertia::from_com(2.0, &c, &Matrix3::from_diagonal(&Vector3::new(0.1, 0.2, 0.25)));
            assert!((ri.matrix() * v - ri.mul(&v)).amax() < 1e-14);
            // Kinetic energy of a point mass at c moving with v: ½ m |v_O + ω × c|².
            let point = RigidInertia::from_com(2.0, &c, &Matrix3::zeros());
            let vc = point_velocity(&v, &c);
            assert!((0.5 * v.dot(&point.mul(&v)) - vc.norm_squared()).abs() < 1e-14);
        }
    }

    #[test]
    fn transforming_structured_and_general_inertias_agree() {
        let mut rng = Rng::new(2);
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -0.4, 1.2).into_inner();
        let p = Vector3::new(0.2, -0.5, 0.7);
        let c = Vector3::new(0.05, 0.1, -0.2);
        let ri = RigidInertia::from_com(1.5, &c, &Matrix3::new(0.03, 0.001, 0.0, 0.001, 0.02, 0.002, 0.0, 0.002, 0.04));
        let moved = ri.transformed(&r, &p);
        assert!((moved.matrix() - transform_inertia6(&ri.matrix(), &r, &p)).amax() < 1e-14);
        // The COM moves as a point.
        assert!((moved.h / moved.mass - (r * c + p)).amax() < 1e-15);
        let _ = rand6(&mut rng);
    }
}
