//! What every dynamics algorithm starts from: joint motion subspaces and body inertias in world
//! coordinates, and the velocity-dependent and environmental forces on each body.

use nalgebra::{Matrix6, Vector3, Vector6};

use crate::data::Data;
use crate::error::{Error, Result};
use crate::kinematics::forward_kinematics;
use crate::model::{Frame, JointKind, Model};
use crate::spatial::{cross_force, force_at, point_velocity, transform_inertia6};

/// Forward kinematics, then per joint: the world motion subspace `S_i` (revolute `[p × z; z]`,
/// prismatic `[z; 0]`), the rigid inertia and, in a fluid, the added mass, in world coordinates.
pub(crate) fn setup(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    forward_kinematics(model, data, q)?;
    let dyn_ = model.dynamics();
    let dd = &mut data.dyn_;
    for (i, (joint, jd)) in model.joints().iter().zip(&dyn_.joints).enumerate() {
        let frame = &data.joint_frames[i];
        let r = frame.rotation.matrix();
        let p = &frame.translation.vector;
        let z: Vector3<f64> = r.column(2).into_owned();
        dd.s[i] = match joint.kind {
            JointKind::Revolute => {
                let l = p.cross(&z);
                Vector6::new(l.x, l.y, l.z, z.x, z.y, z.z)
            }
            JointKind::Prismatic => Vector6::new(z.x, z.y, z.z, 0.0, 0.0, 0.0),
        };
        dd.rigid[i] = jd.rigid().transformed(r, p);
        if dyn_.water {
            dd.added[i] = transform_inertia6(&jd.added, r, p);
            dd.buoyancy_moment[i] = r * jd.buoyancy_moment + p * jd.buoyancy_mass;
        }
    }
    Ok(())
}

/// Spatial base acceleration `[−g; 0]` that stands in for gravity.
pub(crate) fn gravity_acceleration(model: &Model) -> Vector6<f64> {
    let g = model.dynamics().gravity;
    Vector6::new(-g.x, -g.y, -g.z, 0.0, 0.0, 0.0)
}

/// Force that body `i` needs besides `I_T a` (with `a` including the gravity acceleration `a_g`):
/// `v ×* I v`, and in a fluid `v_r ×* M_A v_r − M_A a_g` (added mass feels no gravity), minus
/// buoyancy and drag on the velocity `v_r` relative to the current.
#[inline]
pub(crate) fn bias_force(model: &Model, data: &Data, i: usize, v: &Vector6<f64>, a_g: &Vector6<f64>) -> Vector6<f64> {
    let dd = &data.dyn_;
    let mut b = cross_force(v, &dd.rigid[i].mul(v));
    let dyn_ = model.dynamics();
    if !dyn_.water {
        return b;
    }
    let c = dyn_.current;
    let vr = v - Vector6::new(c.x, c.y, c.z, 0.0, 0.0, 0.0);
    let added = &dd.added[i];
    b += cross_force(&vr, &(added * vr)) - added * a_g;
    // Buoyancy −ρV g at the centre of buoyancy: the body needs that much less.
    let g = &dyn_.gravity;
    let jd = &dyn_.joints[i];
    let fb = force_at(&Vector3::zeros(), &(-g * jd.buoyancy_mass)) + moment_only(&(-dd.buoyancy_moment[i].cross(g)));
    b -= fb;
    // Drag on each quadrature point's relative velocity.
    let frame = &data.joint_frames[i];
    let (start, end) = dyn_.drag_ranges[i];
    for d in &dyn_.drag[start..end] {
        let x = frame * nalgebra::Point3::from(d.point);
        let u = frame.rotation * d.axis;
        let vp = point_velocity(v, &x.coords) - c;
        let va = u * vp.dot(&u);
        let vn = vp - va;
        let f = -(vn * (d.linear + d.quadratic_normal * vn.norm()) + va * (d.quadratic_axial * va.norm()));
        b -= force_at(&x.coords, &f);
    }
    b
}

#[inline(always)]
fn moment_only(n: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(0.0, 0.0, 0.0, n.x, n.y, n.z)
}

/// The total (rigid + added) inertia of body `i` in world coordinates, 6 × 6.
#[inline]
pub(crate) fn total_inertia(model: &Model, data: &Data, i: usize) -> Matrix6<f64> {
    let m = data.dyn_.rigid[i].matrix();
    if model.dynamics().water {
        m + data.dyn_.added[i]
    } else {
        m
    }
}

/// `I_T a` for body `i`.
#[inline(always)]
pub(crate) fn inertia_times(model: &Model, data: &Data, i: usize, a: &Vector6<f64>) -> Vector6<f64> {
    let f = data.dyn_.rigid[i].mul(a);
    if model.dynamics().water {
        f + data.dyn_.added[i] * a
    } else {
        f
    }
}

/// Subtracts external wrenches from the forces the bodies need (`data.dyn_.f`). `fext`: world axes,
/// `dof` rows at the link-frame origins, then one at the tool origin, `[force; torque]`.
pub(crate) fn subtract_external_forces(model: &Model, data: &mut Data, fext: &[Vector6<f64>]) -> Result<()> {
    let n = model.dof();
    if fext.len() != n + 1 {
        return Err(Error::SizeMismatch { what: "f_ext (dof + 1 wrenches)", expected: n + 1, got: fext.len() });
    }
    for (k, w) in fext.iter().enumerate() {
        if let Some(index) = w.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite { what: "f_ext", index: 6 * k + index, value: w[index] });
        }
        let (joint, origin) = if k < n {
            (k, data.frame_pose(model, Frame::Link(k)).translation.vector)
        } else {
            (n - 1, data.tool.translation.vector)
        };
        let force = Vector3::new(w[0], w[1], w[2]);
        data.dyn_.f[joint] -= force_at(&origin, &force) + moment_only(&Vector3::new(w[3], w[4], w[5]));
    }
    Ok(())
}

/// Checks a joint-space vector argument.
#[inline]
pub(crate) fn check(model: &Model, what: &'static str, x: &[f64]) -> Result<()> {
    model.check_q(what, x)
}
