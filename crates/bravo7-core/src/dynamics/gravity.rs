//! Gravity and buoyancy torque, energy, and the tool's acceleration bias.

use nalgebra::{DVector, Vector3, Vector6};

use super::world::{added_times, check, setup};
use crate::data::Data;
use crate::error::Result;
use crate::kinematics::forward_kinematics;
use crate::model::{JointKind, Model};
use crate::spatial::{cross_motion, point_velocity};

/// `g(q)`: the joint torques that hold the arm still against gravity and, in a fluid, buoyancy —
/// `rnea(q, 0, 0)` in still water — `∂V/∂q` of the potential energy. No allocation.
pub fn gravity_torque<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d DVector<f64>> {
    forward_kinematics(model, data, q)?;
    let dyn_ = model.dynamics();
    let g = dyn_.gravity;
    // Net static force on bodies i..n−1 and its moment about the world origin, tip to base.
    let mut force = Vector3::zeros();
    let mut moment = Vector3::zeros();
    for i in (0..model.dof()).rev() {
        let frame = &data.joint_frames[i];
        let (r, p) = (frame.rotation.matrix(), &frame.translation.vector);
        let jd = &dyn_.joints[i];
        // Weight minus buoyancy: (m − ρV) g at the mass-weighted point (h − ρV b) / (m − ρV).
        let net_mass = jd.rigid_mass - jd.buoyancy_mass;
        let net_moment = (r * jd.rigid_h + p * jd.rigid_mass) - (r * jd.buoyancy_moment + p * jd.buoyancy_mass);
        force += g * net_mass;
        moment += net_moment.cross(&g);
        let z: Vector3<f64> = r.column(2).into_owned();
        // Holding torque = −(generalised static force) = −S · [F; N].
        data.dyn_.gravity[i] = match model.joints()[i].kind {
            JointKind::Revolute => -(p.cross(&z).dot(&force) + z.dot(&moment)),
            JointKind::Prismatic => -z.dot(&force),
        };
    }
    crate::error::check_result("gravity_torque", "q", data.dyn_.gravity.as_slice())?;
    Ok(&data.dyn_.gravity)
}

/// Kinetic and potential energy, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// `½ q̇ᵀ M(q) q̇`: the bodies, their added mass (on the velocity relative to the current) and the
    /// armature.
    pub kinetic: f64,
    /// Gravity and buoyancy: `Σ (−mᵢ g·cᵢ + ρVᵢ g·bᵢ)` with world COMs `cᵢ` and centres of buoyancy `bᵢ`.
    pub potential: f64,
}

impl Energy {
    /// Kinetic plus potential, J.
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// The energy of state `(q, v)`. No allocation.
pub fn energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<Energy> {
    check(model, "v", v)?;
    setup(model, data, q)?;
    let dyn_ = model.dynamics();
    let (g, c) = (dyn_.gravity, dyn_.current);
    let current = Vector6::new(c.x, c.y, c.z, 0.0, 0.0, 0.0);
    let (mut kinetic, mut potential) = (0.0, 0.0);
    let mut vel = Vector6::zeros();
    for i in 0..model.dof() {
        vel += data.dyn_.s[i] * v[i];
        let dd = &data.dyn_;
        let jd = &dyn_.joints[i];
        kinetic += 0.5 * (vel.dot(&dd.rigid[i].mul(&vel)) + jd.armature * v[i] * v[i]);
        potential -= g.dot(&dd.rigid[i].h);
        if dyn_.water {
            let vr = vel - current;
            kinetic += 0.5 * vr.dot(&added_times(model, data, i, &vr));
            potential += g.dot(&dd.buoyancy_moment[i]);
        }
    }
    crate::error::check_result("energy", "q, qd", &[kinetic, potential])?;
    Ok(Energy { kinetic, potential })
}

/// `J̇(q, v) v`: the tool's acceleration at `q̈ = 0`, rows `[linear; angular]` in world axes at the tool
/// origin (the derivative of [`crate::jacobian::tool_jacobian`]'s `World` Jacobian times `v`). No gravity.
pub fn tool_acceleration_bias(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<Vector6<f64>> {
    check(model, "v", v)?;
    setup(model, data, q)?;
    let mut vel = Vector6::zeros();
    let mut acc = Vector6::zeros();
    for i in 0..model.dof() {
        let sq = data.dyn_.s[i] * v[i];
        vel += sq;
        acc += cross_motion(&vel, &sq);
    }
    let x = data.tool.translation.vector;
    let w: Vector3<f64> = vel.fixed_rows::<3>(3).into_owned();
    let alpha: Vector3<f64> = acc.fixed_rows::<3>(3).into_owned();
    let lin = acc.fixed_rows::<3>(0) + alpha.cross(&x) + w.cross(&point_velocity(&vel, &x));
    let bias = Vector6::new(lin.x, lin.y, lin.z, alpha.x, alpha.y, alpha.z);
    crate::error::check_result("tool_acceleration_bias", "q, qd", bias.as_slice())?;
    Ok(bias)
}
