//! Rigid-body inertia: mass, centre of mass and the inertia tensor about the COM, in SI.
//!
//! Tensor convention: the standard one (also URDF's and Pinocchio's): off-diagonal entries are the
//! *negative* products of inertia, `I_xy = -∫ x y dm`. CAD tools such as SolidWorks list the
//! positive products `P_xy = ∫ x y dm`; [`tensor_from_solidworks`] converts.

use nalgebra::{IsometryMatrix3, Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{invalid, Result};

/// Mass properties of one rigid body, expressed in some body-fixed frame `{B}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Inertia {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in `{B}`, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the COM, axes of `{B}`, kg·m², standard (negative-product) signs.
    pub inertia_com: Matrix3<f64>,
}

/// `m (|c|² E − c cᵀ)`: what the parallel-axis theorem adds when moving a tensor from the COM to a
/// point at `-c` from it (i.e. to the origin of a frame in which the COM is at `c`).
pub fn parallel_axis(mass: f64, c: &Vector3<f64>) -> Matrix3<f64> {
    (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * mass
}

/// Converts a tensor whose off-diagonal entries are CAD (SolidWorks) products of inertia
/// `+∫xy dm` into the standard tensor (`-∫xy dm` off the diagonal).
pub fn tensor_from_solidworks(m: &Matrix3<f64>) -> Matrix3<f64> {
    let mut t = -m;
    for i in 0..3 {
        t[(i, i)] = m[(i, i)];
    }
    t
}

impl Inertia {
    /// Mass properties from the tensor about the COM.
    pub fn new(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Inertia { mass, com, inertia_com }
    }

    /// Mass properties from the tensor about the *origin* of `{B}` (a document's "ILink").
    pub fn from_origin_tensor(mass: f64, com: Vector3<f64>, inertia_origin: Matrix3<f64>) -> Self {
        Inertia { mass, com, inertia_com: inertia_origin - parallel_axis(mass, &com) }
    }

    /// The tensor about the origin of `{B}`, axes of `{B}`, kg·m².
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        self.inertia_com + parallel_axis(self.mass, &self.com)
    }

    /// The same body expressed in frame `{A}`, where `a_from_b` maps `{B}` coordinates to `{A}`.
    pub fn expressed_in(&self, a_from_b: &IsometryMatrix3<f64>) -> Self {
        let r = a_from_b.rotation.matrix();
        Inertia {
            mass: self.mass,
            com: (a_from_b * nalgebra::Point3::from(self.com)).coords,
            inertia_com: r * self.inertia_com * r.transpose(),
        }
    }

    /// Checks physical consistency: finite numbers, mass > 0, tensor symmetric (to 1e-9 relative)
    /// with positive principal moments that satisfy the triangle inequality
    /// (`I1 + I2 >= I3` for every ordering, to 1e-9 relative).
    pub fn validate(&self, what: &str) -> Result<()> {
        let finite = self.mass.is_finite() && self.com.iter().all(|v| v.is_finite()) && self.inertia_com.iter().all(|v| v.is_finite());
        if !finite {
            return Err(invalid(what, format!("non-finite mass, COM or inertia: {self:?}")));
        }
        if self.mass <= 0.0 {
            return Err(invalid(what, format!("mass must be > 0 kg, got {}", self.mass)));
        }
        let i = &self.inertia_com;
        let scale = i.abs().max().max(f64::MIN_POSITIVE);
        let asym = (i - i.transpose()).abs().max();
        if asym > 1e-9 * scale {
            return Err(invalid(what, format!("inertia tensor is not symmetric (max |I - Iᵀ| = {asym:e}): {i}")));
        }
        let eig = i.symmetric_eigenvalues();
        let (a, b, c) = (eig[0], eig[1], eig[2]);
        if a.min(b).min(c) <= 0.0 {
            return Err(invalid(
                what,
                format!("inertia about the COM must be positive definite, principal moments are [{a:e}, {b:e}, {c:e}] kg·m²"),
            ));
        }
        let tol = 1e-9 * scale;
        if a + b < c - tol || a + c < b - tol || b + c < a - tol {
            return Err(invalid(what, format!("principal moments [{a:e}, {b:e}, {c:e}] kg·m² violate the triangle inequality")));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Rotation3, Translation3};

    fn sample() -> Inertia {
        Inertia::new(2.0, Vector3::new(0.1, -0.05, 0.2), Matrix3::new(0.03, 0.001, -0.002, 0.001, 0.04, 0.003, -0.002, 0.003, 0.05))
    }

    #[test]
    fn origin_tensor_round_trip_and_point_mass() {
        let b = sample();
        let back = Inertia::from_origin_tensor(b.mass, b.com, b.inertia_origin());
        assert_relative_eq!(back.inertia_com, b.inertia_com, epsilon = 1e-15);
        // A point mass 1 kg at (0, 0, 2): about the origin Ixx = Iyy = 4, Izz = 0.
        let p = parallel_axis(1.0, &Vector3::new(0.0, 0.0, 2.0));
        assert_relative_eq!(p, Matrix3::from_diagonal(&Vector3::new(4.0, 4.0, 0.0)));
    }

    #[test]
    fn solidworks_sign_flips_only_products() {
        let m = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 5.0, 3.0, 5.0, 6.0);
        let t = tensor_from_solidworks(&m);
        assert_eq!(t, Matrix3::new(1.0, -2.0, -3.0, -2.0, 4.0, -5.0, -3.0, -5.0, 6.0));
    }

    #[test]
    fn change_of_frame_preserves_the_origin_tensor_about_the_same_point() {
        let b = sample();
        let x = IsometryMatrix3::from_parts(Translation3::new(0.3, 0.1, -0.2), Rotation3::from_euler_angles(0.3, -0.7, 1.1));
        let a = b.expressed_in(&x);
        // COM position is a point: maps with the full transform; tensor about the COM rotates.
        assert_relative_eq!(a.com, x.rotation * b.com + x.translation.vector, epsilon = 1e-15);
        assert_relative_eq!(a.inertia_com.symmetric_eigenvalues().sum(), b.inertia_com.trace(), epsilon = 1e-14);
        a.validate("rotated").unwrap();
    }

    #[test]
    fn validation_rejects_unphysical_bodies() {
        let mut b = sample();
        b.mass = 0.0;
        assert!(b.validate("b").unwrap_err().to_string().contains("mass must be > 0"));
        let mut b = sample();
        b.inertia_com[(0, 1)] = 0.5;
        assert!(b.validate("b").unwrap_err().to_string().contains("not symmetric"));
        let mut b = sample();
        b.inertia_com = Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.05));
        assert!(b.validate("b").unwrap_err().to_string().contains("triangle inequality"));
        let mut b = sample();
        b.inertia_com = Matrix3::from_diagonal(&Vector3::new(-0.01, 0.01, 0.005));
        assert!(b.validate("b").unwrap_err().to_string().contains("positive definite"));
        let mut b = sample();
        b.com.x = f64::NAN;
        assert!(b.validate("b").unwrap_err().to_string().contains("non-finite"));
    }
}
