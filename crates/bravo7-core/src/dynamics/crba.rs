//! Joint-space mass matrix (composite rigid bodies) and Coriolis matrix, world coordinates.

use nalgebra::{DMatrix, Matrix6, Vector6};

use super::world::{added_inertia, check, setup, total_inertia};
use crate::data::Data;
use crate::error::Result;
use crate::model::Model;
use crate::spatial::{cross_force_matrix, cross_motion, RigidInertia};

/// The full, symmetric joint-space mass matrix `M(q)` (dof × dof), including added mass in a fluid
/// and armature. No allocation.
pub fn mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    setup(model, data, q)?;
    let n = model.dof();
    let water = model.dynamics().water;
    // Composite inertia of bodies j..n−1; in world coordinates composites are plain sums.
    let mut composite = RigidInertia::ZERO;
    let mut composite_added = Matrix6::zeros();
    for j in (0..n).rev() {
        composite = composite.add(&data.dyn_.rigid[j]);
        let s_j = data.dyn_.s[j];
        let mut f = composite.mul(&s_j);
        if water {
            composite_added += added_inertia(model, data, j);
            f += composite_added * s_j;
        }
        let dd = &mut data.dyn_;
        for k in 0..=j {
            let m = dd.s[k].dot(&f);
            dd.mass[(k, j)] = m;
            dd.mass[(j, k)] = m;
        }
        dd.mass[(j, j)] += model.dynamics().joints[j].armature;
    }
    Ok(&data.dyn_.mass)
}

/// The Coriolis matrix `C(q, v)` (dof × dof) of the conservative dynamics (inertia including added
/// mass; no current, drag or friction), such that `C v` is the velocity-product torque and
/// `Ṁ − 2C` is skew-symmetric. Built as `C = Σᵢ Jᵢᵀ (Iᵢ J̇ᵢ + (vᵢ ×* Iᵢ) Jᵢ)`. No allocation.
pub fn coriolis_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64], v: &[f64]) -> Result<&'d DMatrix<f64>> {
    check(model, "v", v)?;
    setup(model, data, q)?;
    let n = model.dof();
    // Body velocities and Ṡ_j = v_j × S_j (kept in `c`).
    let mut vel = Vector6::zeros();
    for j in 0..n {
        vel += data.dyn_.s[j] * v[j];
        data.dyn_.v[j] = vel;
        data.dyn_.c[j] = cross_motion(&vel, &data.dyn_.s[j]);
    }
    let mut ic = Matrix6::zeros();
    let mut bc = Matrix6::zeros();
    for m in (0..n).rev() {
        let it = total_inertia(model, data, m);
        ic += it;
        bc += cross_force_matrix(&data.dyn_.v[m]) * it;
        let dd = &mut data.dyn_;
        // Column m, rows k <= m: S_k · (Ic_m Ṡ_m + Bc_m S_m).
        let f = ic * dd.c[m] + bc * dd.s[m];
        for k in 0..=m {
            dd.coriolis[(k, m)] = dd.s[k].dot(&f);
        }
        // Row m, columns j < m: S_m · (Ic_m Ṡ_j + Bc_m S_j) = (Ic_m S_m) · Ṡ_j + (Bc_mᵀ S_m) · S_j.
        let g = ic * dd.s[m];
        let h = bc.transpose() * dd.s[m];
        for j in 0..m {
            dd.coriolis[(m, j)] = g.dot(&dd.c[j]) + h.dot(&dd.s[j]);
        }
    }
    Ok(&data.dyn_.coriolis)
}
