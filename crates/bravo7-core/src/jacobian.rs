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

/// `∂(J(q) q̇)/∂q`, 6 × dof: the derivative of the tool's spatial velocity `v = J q̇` (rows
/// `[linear; angular]`, world axes at the tool origin: the `World` Jacobian's) by the positions, at
/// velocities `qd` — with `∂v/∂q̇ = J`, the pair Pinocchio's `getFrameVelocityDerivatives` gives in
/// `LOCAL_WORLD_ALIGNED`. Column `k`: moving joint `k` turns (revolute) or slides (prismatic) what is
/// beyond it, so with `v≤k`, `ω≤k` the velocity of joints `0..=k` alone and `p_t`, `p_k`, `z_k` the
/// tool's and joint `k`'s origins and axis, a revolute `k` gives `[ω≤k × (z_k × (p_t − p_k)) + z_k ×
/// (v − v≤k)_lin; z_k × (ω − ω≤k)]` and a prismatic one `[ω≤k × z_k; 0]`. Runs forward kinematics;
/// the Jacobian is left in `data` as [`tool_jacobian`] leaves it. No allocation.
pub fn tool_velocity_derivative<'d>(model: &Model, data: &'d mut Data, q: &[f64], qd: &[f64]) -> Result<&'d Matrix6xX<f64>> {
    model.check_q("qd", qd)?;
    forward_kinematics(model, data, q)?;
    jacobian_at_frames(model, data, JacobianFrame::World);
    let p_t = data.tool.translation.vector;
    let total: Vector6<f64> = (0..model.dof()).map(|k| data.jacobian.fixed_view::<6, 1>(0, k) * qd[k]).sum();
    let (v_all, w_all) = (total.fixed_rows::<3>(0).into_owned(), total.fixed_rows::<3>(3).into_owned());
    let (mut v_to, mut w_to) = (Vector3::zeros(), Vector3::zeros());
    for (k, joint) in model.joints().iter().enumerate() {
        let column = data.jacobian.column(k);
        v_to += column.fixed_rows::<3>(0) * qd[k];
        w_to += column.fixed_rows::<3>(3) * qd[k];
        let f = &data.joint_frames[k];
        let z: Vector3<f64> = f.rotation.matrix().column(2).into_owned();
        let (lin, ang) = match joint.kind {
            JointKind::Revolute => {
                (w_to.cross(&z.cross(&(p_t - f.translation.vector))) + z.cross(&(v_all - v_to)), z.cross(&(w_all - w_to)))
            }
            JointKind::Prismatic => (w_to.cross(&z), Vector3::zeros()),
        };
        let mut out = data.velocity_derivative.column_mut(k);
        out.fixed_rows_mut::<3>(0).copy_from(&lin);
        out.fixed_rows_mut::<3>(3).copy_from(&ang);
    }
    crate::error::check_result("tool_velocity_derivative", "q, qd", data.velocity_derivative.as_slice())?;
    Ok(&data.velocity_derivative)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::test_chains::presets_and_random_chains;
    use crate::model::presets;
    use crate::random::Rng;

    /// `∂(J q̇)/∂q` against five-point differences of `J(q) q̇` (h = 1e-4; smooth trigonometry:
    /// agreement to 1e-8 of the largest entry) on 500 states of every preset and of random 1–8-joint
    /// chains with prismatic joints; negative check: a revolute column with its sign flipped (the
    /// turn the wrong way) fails it.
    #[test]
    fn tool_velocity_derivative_matches_differences_of_the_jacobian_times_velocity() {
        let mut rng = Rng::new(97);
        let mut checked = 0;
        for model in presets_and_random_chains(&mut Rng::new(97)) {
            let n = model.dof();
            let (mut data, mut reference) = (Data::new(&model), Data::new(&model));
            for _ in 0..500 {
                let mut x = vec![0.0; 2 * n];
                rng.fill_uniform(&mut x, -3.0, 3.0);
                let (q, qd) = x.split_at(n);
                let analytic = tool_velocity_derivative(&model, &mut data, q, qd).unwrap().clone();
                let mut velocity = |q: &[f64]| {
                    let j = tool_jacobian(&model, &mut reference, q, JacobianFrame::World).unwrap();
                    (0..n).map(|k| j.fixed_view::<6, 1>(0, k) * qd[k]).sum::<Vector6<f64>>()
                };
                let fd = crate::math::five_point_jacobian(q, 0..n, 1e-4, |y| nalgebra::DVector::from_column_slice(velocity(y).as_slice()));
                let worst = (&fd - &analytic).amax();
                let last = n - 1;
                if model.joints()[last].kind == JointKind::Revolute && checked % 97 == 0 && analytic.column(last).amax() > 1e-3 {
                    // The sign of the turn flipped must fail.
                    assert!((fd.column(last) + analytic.column(last)).amax() > 1e-6 * analytic.amax());
                }
                assert!(worst <= 1e-8 * analytic.amax().max(1.0), "{}: {worst:e}\n{analytic}", model.name());
                // ∂v/∂q̇ is the Jacobian, left in data.
                assert_eq!(data.jacobian(), tool_jacobian(&model, &mut reference, q, JacobianFrame::World).unwrap());
                checked += 1;
            }
        }
        assert_eq!(checked, 500 * (presets::PRESET_NAMES.len() + 8));
    }
}
