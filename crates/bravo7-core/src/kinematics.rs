//! Forward kinematics: world poses of every frame of the chain.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3};

use crate::batch::for_each_item;
use crate::data::Data;
use crate::error::{Error, Result};
use crate::math::{sin_cos_block, BLOCK};
use crate::model::chain::Placement;
use crate::model::{Frame, JointKind, Model};

/// Sines and cosines of the first `len` (≤ [`BLOCK`]) angles, in the narrowest block that holds them
/// (a 6-joint arm computes 6 lanes, not 8).
#[inline(always)]
fn sin_cos_first(len: usize, angles: &[f64; BLOCK], sin: &mut [f64; BLOCK], cos: &mut [f64; BLOCK]) {
    fn lanes<const N: usize>(angles: &[f64; BLOCK], sin: &mut [f64; BLOCK], cos: &mut [f64; BLOCK]) {
        let (mut s, mut c) = ([0.0; N], [0.0; N]);
        sin_cos_block::<N>(angles[..N].try_into().unwrap_or(&[0.0; N]), &mut s, &mut c);
        sin[..N].copy_from_slice(&s);
        cos[..N].copy_from_slice(&c);
    }
    match len {
        0..=2 => lanes::<2>(angles, sin, cos),
        3..=4 => lanes::<4>(angles, sin, cos),
        5..=6 => lanes::<6>(angles, sin, cos),
        _ => lanes::<8>(angles, sin, cos),
    }
}

/// Sines and cosines of the joint angles of joints `start..end` (at most [`BLOCK`] of them):
/// `θ_i = q_i + offset_i` for revolute joints, the constant `offset_i` for prismatic ones (the angle
/// offsets of the reduced chain). What forward kinematics and the joint-frame CRBA both start from.
#[inline(always)]
pub(crate) fn joint_sin_cos(model: &Model, q: &[f64], start: usize, end: usize) -> ([f64; BLOCK], [f64; BLOCK]) {
    let (joints, steps) = (model.joints(), &model.chain().steps);
    let mut angles = [0.0; BLOCK];
    for i in start..end {
        let motion = if joints[i].kind == JointKind::Revolute { q[i] } else { 0.0 };
        angles[i - start] = motion + steps[i].theta_offset;
    }
    let (mut sin, mut cos) = ([0.0; BLOCK], [0.0; BLOCK]);
    sin_cos_first(end - start, &angles, &mut sin, &mut cos);
    (sin, cos)
}

/// `R ← R · Rx(angle)`, in place: only the last two columns change.
#[inline(always)]
fn post_rotate_x(r: &mut Matrix3<f64>, sin: f64, cos: f64) {
    for row in 0..3 {
        let y = r[(row, 1)];
        let z = r[(row, 2)];
        r[(row, 1)] = cos * y + sin * z;
        r[(row, 2)] = cos * z - sin * y;
    }
}

/// `R ← R · Rz(angle)`, in place: only the first two columns change.
#[inline(always)]
fn post_rotate_z(r: &mut Matrix3<f64>, sin: f64, cos: f64) {
    for row in 0..3 {
        let x = r[(row, 0)];
        let y = r[(row, 1)];
        r[(row, 0)] = cos * x + sin * y;
        r[(row, 1)] = cos * y - sin * x;
    }
}

/// Forward kinematics of the whole chain for `q` (`dof` values, rad or m). Stores every joint frame
/// in `data` and returns the tool pose (world ← tool). No allocation.
///
/// Errors: [`Error::SizeMismatch`] for a wrong length of `q` or a `data` made for another model,
/// [`Error::NonFinite`] for NaN or ±inf in `q`.
pub fn forward_kinematics<'d>(model: &Model, data: &'d mut Data, q: &[f64]) -> Result<&'d IsometryMatrix3<f64>> {
    data.check_model(model)?;
    model.check_q("q", q)?;
    let chain = model.chain();
    let joints = model.joints();
    let mut rotation = *chain.first.rotation.matrix();
    let mut origin = chain.first.translation.vector;
    // Sines and cosines a block of joints at a time (vectorised), then the chain product.
    for start in (0..q.len()).step_by(BLOCK) {
        let end = (start + BLOCK).min(q.len());
        let (sin, cos) = joint_sin_cos(model, q, start, end);
        let frames = &mut data.joint_frames[start..end];
        let steps = &chain.steps[start..end];
        let kinds = &joints[start..end];
        for (k, (frame, (step, (joint, &qi)))) in frames.iter_mut().zip(steps.iter().zip(kinds.iter().zip(&q[start..end]))).enumerate() {
            if start + k > 0 {
                // Placement of joint frame i in joint frame i−1.
                match step.placement {
                    Placement::Dh { a, d, cos_alpha, sin_alpha } => {
                        origin += rotation.column(0) * a + rotation.column(2) * d;
                        post_rotate_x(&mut rotation, sin_alpha, cos_alpha);
                    }
                    Placement::General(g) => {
                        let x = &chain.general[g];
                        origin += rotation * x.translation.vector;
                        rotation *= x.rotation.matrix();
                    }
                }
            }
            if joint.kind == JointKind::Prismatic {
                origin += rotation.column(2) * qi;
            }
            post_rotate_z(&mut rotation, sin[k], cos[k]);
            // The product of exact rotations about coordinate axes stays orthonormal to rounding.
            *frame = IsometryMatrix3::from_parts(origin.into(), Rotation3::from_matrix_unchecked(rotation));
        }
    }
    let parent = data.joint_frames[q.len() - 1];
    data.tool = parent * model.tool_offset();
    // Huge prismatic positions can overflow; what depends on any frame depends on the tool's chain.
    crate::error::check_result("forward_kinematics", "q", data.tool.translation.vector.as_slice())?;
    Ok(&data.tool)
}

/// Tool pose (world ← tool) for `q`; shorthand for [`forward_kinematics`].
pub fn tool_pose(model: &Model, data: &mut Data, q: &[f64]) -> Result<IsometryMatrix3<f64>> {
    forward_kinematics(model, data, q).copied()
}

/// Number of frames [`all_frame_poses`] writes: frame {0}, the `dof` link frames, the tool.
pub fn frame_count(model: &Model) -> usize {
    model.dof() + 2
}

/// World poses of every frame for `q`, in the order frame {0} (base), link frames {1}..{dof}, tool.
/// `out` must hold [`frame_count`] poses. No allocation.
pub fn all_frame_poses(model: &Model, data: &mut Data, q: &[f64], out: &mut [IsometryMatrix3<f64>]) -> Result<()> {
    let count = frame_count(model);
    if out.len() != count {
        return Err(Error::SizeMismatch { what: "out (frame poses)", expected: count, got: out.len() });
    }
    forward_kinematics(model, data, q)?;
    out[0] = data.frame_pose(model, Frame::Base);
    for i in 0..model.dof() {
        out[i + 1] = data.frame_pose(model, Frame::Link(i));
    }
    out[count - 1] = data.tool;
    Ok(())
}

/// Writes `pose` as a row-major 4 × 4 homogeneous matrix into `out[..16]`.
#[inline]
pub fn write_homogeneous(pose: &IsometryMatrix3<f64>, out: &mut [f64]) {
    let r = pose.rotation.matrix();
    let t = &pose.translation.vector;
    for row in 0..3 {
        out[4 * row] = r[(row, 0)];
        out[4 * row + 1] = r[(row, 1)];
        out[4 * row + 2] = r[(row, 2)];
        out[4 * row + 3] = t[row];
    }
    out[12..16].copy_from_slice(&[0.0, 0.0, 0.0, 1.0]);
}

/// Batch tool FK: `qs` holds `N` configurations back to back (`N × dof`, row-major); `out` receives
/// `N` row-major 4 × 4 matrices (`N × 16`). No allocation.
pub fn tool_poses_batch(model: &Model, data: &mut Data, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let n = model.dof();
    let count = batch_count("qs", qs.len(), n)?;
    crate::error::check_finite("qs", qs)?;
    if out.len() != count * 16 {
        return Err(Error::SizeMismatch { what: "out (N × 4 × 4)", expected: count * 16, got: out.len() });
    }
    for_each_item(model, data, 0, count, 16, out, 1, |m, d, k, o| {
        write_homogeneous(forward_kinematics(m, d, &qs[k * n..(k + 1) * n])?, o);
        Ok(())
    })
    .map_err(|(_, e)| e)
}

/// FK of every frame for one configuration, written flat: `out` receives `frame_count × 16` values
/// (row-major 4 × 4 per frame, frames ordered as in [`all_frame_poses`]). No allocation.
pub fn all_frame_poses_flat(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) -> Result<()> {
    let n = model.dof();
    let frames = frame_count(model);
    if out.len() != frames * 16 {
        return Err(Error::SizeMismatch { what: "out (frames × 4 × 4)", expected: frames * 16, got: out.len() });
    }
    forward_kinematics(model, data, q)?;
    write_homogeneous(model.base(), &mut out[..16]);
    for i in 0..n {
        write_homogeneous(&data.frame_pose(model, Frame::Link(i)), &mut out[16 * (i + 1)..16 * (i + 2)]);
    }
    write_homogeneous(&data.tool, &mut out[16 * (frames - 1)..]);
    Ok(())
}

/// Batch FK of every frame: `out` receives `N × frame_count × 16` values, one
/// [`all_frame_poses_flat`] per configuration. No allocation.
pub fn all_frame_poses_batch(model: &Model, data: &mut Data, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let n = model.dof();
    let frames = frame_count(model);
    let count = batch_count("qs", qs.len(), n)?;
    crate::error::check_finite("qs", qs)?;
    if out.len() != count * frames * 16 {
        return Err(Error::SizeMismatch { what: "out (N × frames × 4 × 4)", expected: count * frames * 16, got: out.len() });
    }
    for_each_item(model, data, 0, count, frames * 16, out, 1, |m, d, k, o| all_frame_poses_flat(m, d, &qs[k * n..(k + 1) * n], o))
        .map_err(|(_, e)| e)
}

/// Number of configurations in a flat batch of length `len`, or an error if it is not a multiple of `dof`.
pub(crate) fn batch_count(what: &'static str, len: usize, dof: usize) -> Result<usize> {
    if !len.is_multiple_of(dof) {
        return Err(Error::SizeMismatch { what, expected: (len / dof + 1) * dof, got: len });
    }
    Ok(len / dof)
}
