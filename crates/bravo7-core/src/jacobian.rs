//! Geometric Jacobian of the tool frame.
//!
//! Rows are `[linear; angular]`: `[v; ω] = J(q) q̇`, with `v` the velocity of the tool origin and `ω`
//! the angular velocity of the tool frame. Two expressions:
//! - [`JacobianFrame::World`]: both in world axes, `v` of the tool origin (Robotics Toolbox `jacob0`,
//!   Pinocchio `LOCAL_WORLD_ALIGNED`);
//! - [`JacobianFrame::Tool`]: both in tool axes (`jacobe`, Pinocchio `LOCAL`).

use nalgebra::{Matrix6xX, Vector3, Vector6};

use crate::batch::for_each_item;
use crate::data::Data;
use crate::error::{Error, Result};
use crate::kinematics::{batch_count, forward_kinematics};
use crate::model::{JointKind, Model};
use crate::spatial::{cross_motion, motion_subspace, point_velocity};

/// The axes a Jacobian is expressed in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianFrame {
    /// World axes at the tool origin (`jacob0`, `LOCAL_WORLD_ALIGNED`).
    World,
    /// Tool axes (`jacobe`, `LOCAL`).
    Tool,
}

/// Runs forward kinematics for `q` and returns the 6 × dof tool Jacobian in `frame`'s axes.
/// No allocation. Errors as [`forward_kinematics`].
pub fn tool_jacobian<'d>(model: &Model, data: &'d mut Data, q: &[f64], frame: JacobianFrame) -> Result<&'d Matrix6xX<f64>> {
    forward_kinematics(model, data, q)?;
    Ok(jacobian_at_frames(model, data, frame))
}

/// [`tool_jacobian`] at the configuration of the last forward-kinematics call on `data` (its joint
/// frames and tool pose), without running it again: for a caller that has just run it (the IK
/// solver, after the FK of the step it accepts).
pub(crate) fn jacobian_at_frames<'d>(model: &Model, data: &'d mut Data, frame: JacobianFrame) -> &'d Matrix6xX<f64> {
    let tool_origin = data.tool.translation.vector;
    let tool_rot_t = data.tool.rotation.matrix().transpose();
    for (i, joint) in model.joints().iter().enumerate() {
        let f = &data.joint_frames[i];
        let z: Vector3<f64> = f.rotation.matrix().column(2).into_owned();
        let (mut lin, mut ang) = match joint.kind {
            JointKind::Revolute => (z.cross(&(tool_origin - f.translation.vector)), z),
            JointKind::Prismatic => (z, Vector3::zeros()),
        };
        if frame == JacobianFrame::Tool {
            lin = tool_rot_t * lin;
            ang = tool_rot_t * ang;
        }
        let mut col = data.jacobian.column_mut(i);
        col.fixed_rows_mut::<3>(0).copy_from(&lin);
        col.fixed_rows_mut::<3>(3).copy_from(&ang);
    }
    &data.jacobian
}

/// Batch Jacobians: `qs` is `N × dof` row-major, `out` receives `N` row-major 6 × dof matrices.
/// No allocation.
pub fn tool_jacobians_batch(model: &Model, data: &mut Data, qs: &[f64], frame: JacobianFrame, out: &mut [f64]) -> Result<()> {
    let n = model.dof();
    let count = batch_count("qs", qs.len(), n)?;
    crate::error::check_finite("qs", qs)?;
    if out.len() != count * 6 * n {
        return Err(Error::SizeMismatch { what: "out (N × 6 × dof)", expected: count * 6 * n, got: out.len() });
    }
    for_each_item(model, data, 0, count, 6 * n, out, 1, |m, d, k, o| {
        let j = tool_jacobian(m, d, &qs[k * n..(k + 1) * n], frame)?;
        for r in 0..6 {
            for c in 0..n {
                o[r * n + c] = j[(r, c)];
            }
        }
        Ok(())
    })
    .map_err(|(_, e)| e)
}

/// `J̇(q, v) v`: the tool's acceleration at `q̈ = 0`, rows `[linear; angular]` in world axes at the tool
/// origin (the derivative of [`crate::jacobian::tool_jacobian`]'s `World` Jacobian times `v`). No gravity.
pub fn tool_acceleration_bias(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<Vector6<f64>> {
    model.check_q("qd", v)?;
    forward_kinematics(model, data, q)?;
    let mut vel = Vector6::zeros();
    let mut acc = Vector6::zeros();
    for (i, joint) in model.joints().iter().enumerate() {
        let sq = motion_subspace(joint.kind, &data.joint_frames[i]) * v[i];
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
