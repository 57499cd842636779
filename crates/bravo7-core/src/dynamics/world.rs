//! What every dynamics algorithm starts from: joint motion subspaces and body inertias in world
//! coordinates, gravity, external wrenches (the fluid's forces are in [`super::fluid`]).

use nalgebra::{Vector3, Vector6};

use crate::data::Data;
use crate::error::{Error, Result};
use crate::kinematics::forward_kinematics;
use crate::model::Model;
use crate::spatial::{cross_force, motion_subspace};

/// Which inertia [`setup`] puts in `data.dyn_.inertia`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum BodyInertia {
    /// The rigid bodies alone; in a fluid, also the buoyancy moment.
    Rigid,
    /// The rigid bodies with their cylinders' rods (`JointDynamics::inertial_mass`); in a fluid, also
    /// the lift moment and, in a current, the rods' moment. What RNEA and ABA run on, so that the
    /// rods' added mass costs nothing and [`super::fluid::add_fluid_forces`] adds only their corrections,
    /// the rank-1 lines and the drag. The same as `Rigid` in air.
    WithRods,
}

/// Forward kinematics, then per joint: the world motion subspace `S_i` (revolute `[p × z; z]`,
/// prismatic `[z; 0]`), the body inertia `inertia` asks for and, in a fluid, its static moments
/// (and with the rods its cylinders' world geometry), in world coordinates.
pub(crate) fn setup(model: &Model, data: &mut Data, q: &[f64], inertia: BodyInertia) -> Result<()> {
    forward_kinematics(model, data, q)?;
    let dyn_ = model.dynamics();
    let place = dyn_.water && inertia == BodyInertia::WithRods;
    if place {
        data.check_cylinders(model)?;
    }
    let dd = &mut data.dyn_;
    for (i, (joint, jd)) in model.joints().iter().zip(&dyn_.joints).enumerate() {
        let frame = &data.joint_frames[i];
        let r = frame.rotation.matrix();
        let p = &frame.translation.vector;
        dd.s[i] = motion_subspace(joint.kind, frame);
        match inertia {
            BodyInertia::Rigid => {
                dd.inertia[i] = super::rigid_inertia(jd).transformed(r, p);
                if dyn_.water {
                    dd.buoyancy_moment[i] = r * jd.buoyancy_moment + p * jd.buoyancy_mass;
                }
            }
            BodyInertia::WithRods => {
                dd.inertia[i] = super::inertial_inertia(jd).transformed(r, p);
                if dyn_.water {
                    dd.lift_moment[i] = r * jd.lift_moment + p * jd.lift_mass;
                }
                if dyn_.flowing {
                    dd.rod_moment[i] = r * jd.rod_h + p * jd.rod_mass;
                }
            }
        }
    }
    if place {
        super::fluid::place_cylinders(model, data);
    }
    Ok(())
}

/// Spatial base acceleration `[−g; 0]` that stands in for gravity.
pub(crate) fn gravity_acceleration(model: &Model) -> Vector6<f64> {
    let g = model.dynamics().gravity;
    Vector6::new(-g.x, -g.y, -g.z, 0.0, 0.0, 0.0)
}

/// Velocity-product force `v ×* (I v)` of body `i` (`I` its inertia from [`setup`]).
#[inline(always)]
pub(crate) fn body_bias(data: &Data, i: usize, v: &Vector6<f64>) -> Vector6<f64> {
    cross_force(v, &data.dyn_.inertia[i].mul(v))
}

pub(crate) use super::fluid::total_inertia;

/// Subtracts external wrenches from the forces the bodies need (`data.dyn_.f`). `fext`: world axes,
/// `dof` rows at the link-frame origins, then one at the tool origin, `[force; torque]`.
pub(crate) fn subtract_external_forces(model: &Model, data: &mut Data, fext: &[Vector6<f64>]) -> Result<()> {
    check_wrenches(model, fext)?;
    for (k, w) in fext.iter().enumerate() {
        let (joint, origin) = wrench_point(model, data, k);
        let force = Vector3::new(w[0], w[1], w[2]);
        let moment = origin.cross(&force) + Vector3::new(w[3], w[4], w[5]);
        data.dyn_.f[joint] -= Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z);
    }
    Ok(())
}

/// Checks external wrenches: `dof + 1` of them, every entry finite.
pub(crate) fn check_wrenches(model: &Model, fext: &[Vector6<f64>]) -> Result<()> {
    let n = model.dof();
    if fext.len() != n + 1 {
        return Err(Error::SizeMismatch { what: "f_ext (dof + 1 wrenches)", expected: n + 1, got: fext.len() });
    }
    for (k, w) in fext.iter().enumerate() {
        if let Some(index) = w.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite { what: "f_ext", index: 6 * k + index, value: w[index] });
        }
    }
    Ok(())
}

/// Where external wrench `k` acts, after forward kinematics: the body (joint index) it pushes and
/// the world position of its point, link frame `k + 1`'s origin for `k < dof`, else the tool's.
#[inline(always)]
pub(crate) fn wrench_point(model: &Model, data: &Data, k: usize) -> (usize, Vector3<f64>) {
    let n = model.dof();
    if k < n {
        // The link frame's origin alone: its offset's translation carried by the joint frame.
        (k, data.joint_frames[k].transform_point(&model.link_offset(k).translation.vector.into()).coords)
    } else {
        (n - 1, data.tool.translation.vector)
    }
}

/// Checks a joint-space vector argument.
#[inline]
pub(crate) fn check(model: &Model, what: &'static str, x: &[f64]) -> Result<()> {
    model.check_q(what, x)
}
