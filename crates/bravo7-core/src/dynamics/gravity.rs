//! Gravity and buoyancy torque: the torques that hold the arm still.

use nalgebra::{DVector, Vector3};

use crate::data::Data;
use crate::error::Result;
use crate::kinematics::forward_kinematics;
use crate::model::{JointKind, Model};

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
