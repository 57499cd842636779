//! Joint-space mass matrix (composite rigid bodies) and Coriolis matrix, world coordinates.

use nalgebra::{DMatrix, Matrix6, Vector6};

use crate::model::JointKind;

use super::placements::{force_to_parent, joint_component};
use super::world::{check, setup, total_inertia, BodyInertia};
use crate::data::Data;
use crate::error::Result;
use crate::model::Model;
use crate::spatial::{cross_force_matrix, cross_motion};

/// The full, symmetric joint-space mass matrix `M(q)` (dof × dof), including added mass in a fluid
/// and armature. No allocation.
///
/// It runs in the joint frames (composite inertias carried from frame to frame by the DH-reduced
/// placements, forces carried back up the chain). In a fluid each cylinder's added mass is a rod's
/// rigid inertia, folded into the joints' constant inertias, minus a rank-1 term `m_a ℓ ℓᵀ` on its
/// line `ℓ`, carried down the chain like a force.
pub fn mass_matrix<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    mass_matrix_local(model, data, q)?;
    crate::error::check_result("mass_matrix", "q", data.dyn_.mass.as_slice())?;
    Ok(&data.dyn_.mass)
}

/// Composite-rigid-body algorithm in the joint frames.
fn mass_matrix_local<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    data.check_model(model)?;
    model.check_q("q", q)?;
    super::placements::joint_placements(model, q, &mut data.dyn_.xr, &mut data.dyn_.xp);
    mass_matrix_on_placements(model, &mut data.dyn_);
    Ok(&data.dyn_.mass)
}

/// The joint-frame composite-rigid-body algorithm on the placements already in `dd.xr`, `dd.xp`
/// (RNEA's derivatives computed them in their nominal pass: no second sine and cosine).
#[inline(always)]
pub(crate) fn mass_matrix_on_placements(model: &Model, dd: &mut crate::data::DynamicsData) {
    let n = model.dof();
    let joints = model.joints();
    let dyn_ = &model.dynamics().joints;
    let mut composite = super::inertial_inertia(&dyn_[n - 1]);
    for j in (0..n).rev() {
        // F = Ic S in frame j; S is +z angular (revolute) or +z linear (prismatic).
        let h = composite.h;
        let mut f = match joints[j].kind {
            JointKind::Revolute => {
                let i = composite.i_o.column(2);
                Vector6::new(-h.y, h.x, 0.0, i[0], i[1], i[2])
            }
            JointKind::Prismatic => Vector6::new(0.0, 0.0, composite.mass, h.y, -h.x, 0.0),
        };
        dd.mass[(j, j)] = joint_component(joints[j].kind, &f) + dyn_[j].armature;
        for k in (0..j).rev() {
            // Carry the force from frame k+1 to frame k.
            f = force_to_parent(&dd.xr[k + 1], &dd.xp[k + 1], &f);
            let m = joint_component(joints[k].kind, &f);
            dd.mass[(k, j)] = m;
            dd.mass[(j, k)] = m;
        }
        if j > 0 {
            composite = super::inertial_inertia(&dyn_[j - 1]).add(&composite.transformed(&dd.xr[j], &dd.xp[j]));
        }
    }
    line_terms(model, dd);
}

/// Subtracts the added mass's rank-1 terms from the mass matrix (see [`mass_matrix`]), on the
/// placements `dd.xr`, `dd.xp` of the call. Kept out of line: measured faster than inlined.
#[inline(never)]
fn line_terms(model: &Model, dd: &mut crate::data::DynamicsData) {
    let n = model.dof();
    let joints = model.joints();
    // The added mass's rank-1 parts: M_kl −= m_a w_k w_l for k, l up to the cylinder's joint b, with
    // w_k = ℓ · S_k the line's moment about joint k's axis (revolute) or its component along it
    // (prismatic). The line is carried down the chain as its point and direction (cheaper than as a
    // 6-vector), `dd.u` holding w; only the upper triangle is corrected, column by column
    // (contiguous), then mirrored.
    let cylinders = &model.dynamics().cylinders;
    let Some(last) = cylinders.last().map(|c| c.joint) else {
        return;
    };
    for cyl in cylinders {
        let b = cyl.joint;
        let (mut c, mut u) = (cyl.center, cyl.axis);
        for k in (0..=b).rev() {
            dd.u[k] = match joints[k].kind {
                JointKind::Revolute => c.x * u.y - c.y * u.x,
                JointKind::Prismatic => u.z,
            };
            if k > 0 {
                let (r, p) = (&dd.xr[k], &dd.xp[k]);
                c = r * c + p;
                u = r * u;
            }
        }
        let m = dd.mass.as_mut_slice();
        for l in 0..=b {
            let wl = cyl.added_mass * dd.u[l];
            for (m_kl, w_k) in m[l * n..l * n + l + 1].iter_mut().zip(&dd.u[..=l]) {
                *m_kl -= wl * w_k;
            }
        }
    }
    for l in 1..=last {
        for k in 0..l {
            dd.mass[(l, k)] = dd.mass[(k, l)];
        }
    }
}

/// Composite-rigid-body algorithm in world coordinates (any inertia, including the added mass as a
/// full 6 × 6): the reference the joint-frame algorithm is tested against.
#[cfg(test)]
fn mass_matrix_world<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DMatrix<f64>> {
    use super::fluid::added_inertia;
    setup(model, data, q, BodyInertia::Rigid)?;
    let n = model.dof();
    let water = model.dynamics().water;
    // Composite inertia of bodies j..n−1; in world coordinates composites are plain sums.
    let mut composite = crate::spatial::RigidInertia::ZERO;
    let mut composite_added = Matrix6::zeros();
    for j in (0..n).rev() {
        composite = composite.add(&data.dyn_.inertia[j]);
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
    check(model, "qd", v)?;
    setup(model, data, q, BodyInertia::WithRods)?;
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
        let dd = &mut data.dyn_;
        total_inertia(model, dd, m);
        ic += dd.ia[m];
        bc += cross_force_matrix(&dd.v[m]) * dd.ia[m];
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
    crate::error::check_result("coriolis_matrix", "q, qd", data.dyn_.coriolis.as_slice())?;
    Ok(&data.dyn_.coriolis)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_chains::{presets_and_random_chains, wet_payload};
    use crate::model::{presets, Medium};
    use crate::random::Rng;
    use nalgebra::Vector3;

    #[test]
    fn local_and_world_crba_agree() {
        let mut rng = Rng::new(5);
        let models = presets_and_random_chains(&mut rng);
        for model in models {
            let mut data = Data::new(&model);
            for _ in 0..200 {
                let q: Vec<f64> = (0..model.dof()).map(|_| rng.uniform(-2.0, 2.0)).collect();
                let local = mass_matrix_local(&model, &mut data, &q).unwrap().clone();
                let world = mass_matrix_world(&model, &mut data, &q).unwrap();
                assert!(world.amax() > 1e-3);
                assert!((&local - world).amax() <= 1e-12 * world.amax(), "{}: {}", model.name(), (&local - world).amax());
            }
        }
    }

    /// In a fluid the joint-frame algorithm (rods folded into the joints' inertias, rank-1 line terms)
    /// against the world-coordinate one (full 6 × 6 added mass), with a payload and with a current.
    #[test]
    fn local_and_world_crba_agree_in_water() {
        let mut rng = Rng::new(13);
        let models = presets_and_random_chains(&mut rng);
        let payload = wet_payload();
        let mut with_cylinders = 0;
        for model in models {
            let wet = model.clone().with_medium(Medium::fresh_water()).unwrap().with_payload(Some(payload)).unwrap();
            let current = wet.clone().with_medium(Medium { current: Vector3::new(0.3, -0.2, 0.05), ..Medium::sea_water() }).unwrap();
            for model in [wet, current] {
                with_cylinders += usize::from(!model.dynamics().cylinders.is_empty());
                let mut data = Data::new(&model);
                let mut dry = Data::new(&model);
                for _ in 0..1000 {
                    let q: Vec<f64> = (0..model.dof()).map(|_| rng.uniform(-3.0, 3.0)).collect();
                    let local = mass_matrix_local(&model, &mut data, &q).unwrap();
                    let world = mass_matrix_world(&model, &mut dry, &q).unwrap();
                    let scale = world.amax();
                    assert!(scale > 1e-3);
                    assert!((local - world).amax() <= 1e-12 * scale, "{}: {}", model.name(), (local - world).amax() / scale);
                }
            }
        }
        // Every manufacturer's preset (the thesis model has no cylinders) and every random chain.
        assert!(with_cylinders >= 2 * (presets::PRESET_NAMES.len() - 1 + 8), "{with_cylinders}");
    }
}
