//! The base computer's kinematic position packet (KM_END_POS, 0xA1) as a pose: six floats
//! `[x, y, z, yaw, pitch, roll]`, mm and rad, in the arm's base frame, with
//! `R = Rz(yaw) · Ry(pitch) · Rx(roll)` (extrinsic roll, pitch, yaw: how the manufacturer's SDK
//! reads the document's "extrinsic `[Y, P, R]`"). One place for the convention, used by the
//! virtual arm's firmware and by the Python client.

use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};

/// `pose` (base ← tool, m) as KM_END_POS's `[x, y, z, yaw, pitch, roll]`, mm and rad; pitch in
/// `[−π/2, π/2]`, yaw and roll in `(−π, π]`.
pub fn pose_to_end_pos(pose: &IsometryMatrix3<f64>) -> [f64; 6] {
    let t = pose.translation.vector * 1e3;
    let r = pose.rotation.matrix();
    let pitch = (-r[(2, 0)]).clamp(-1.0, 1.0).asin();
    let yaw = r[(1, 0)].atan2(r[(0, 0)]);
    let roll = r[(2, 1)].atan2(r[(2, 2)]);
    [t.x, t.y, t.z, yaw, pitch, roll]
}

/// KM_END_POS's `[x, y, z, yaw, pitch, roll]` (mm, rad) as the pose base ← tool, m.
pub fn end_pos_to_pose(values: &[f64; 6]) -> IsometryMatrix3<f64> {
    let [x, y, z, yaw, pitch, roll] = *values;
    let rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
    IsometryMatrix3::from_parts(Translation3::new(x * 1e-3, y * 1e-3, z * 1e-3), rotation)
}
