//! The internal form of a chain that the kinematic loops run on: every joint placement reduced to
//! four DH-like numbers, whatever the model was described with (DH of either convention, URDF).
//!
//! Between two consecutive joint axes there is always a common normal. Choosing each joint frame
//! with `z` on its axis and `x` along the common normal to the next axis (a screw of the frame about
//! its own axis, which commutes with the joint's motion and so changes no result), the placement of
//! joint frame `i` in joint frame `i−1` becomes `Tz(d) · Tx(a) · Rx(α)` after a constant rotation
//! `Rz(φ)` that simply adds to joint `i−1`'s angle. Per joint the loop then costs two column
//! rotations and one translation (48 flops) instead of a full 3 × 3 product.

use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::Result;

/// Placement of joint frame `i` in joint frame `i−1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) enum Placement {
    /// `Tz(d) · Tx(a) · Rx(α)`.
    Dh { a: f64, d: f64, cos_alpha: f64, sin_alpha: f64 },
    /// Any rigid transform, stored in [`Chain::general`] at this index (kept out of line so that the
    /// steps stay small): for axes so nearly parallel that their common normal is ill-conditioned
    /// (e.g. URDF rotations written as 3.14159).
    General(usize),
}

/// One joint of the reduced chain: its placement, and the constant angle added to the joint's own
/// rotation (`Rz(q_i + theta_offset)`: the next placement's `φ`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Step {
    pub placement: Placement,
    pub theta_offset: f64,
}

fn dh_isometry(a: f64, d: f64, c: f64, s: f64) -> IsometryMatrix3<f64> {
    let rx = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
    IsometryMatrix3::from_parts(Translation3::new(a, 0.0, d), Rotation3::from_matrix_unchecked(rx))
}

impl Chain {
    /// Placement of step `i` as an isometry.
    pub fn placement(&self, i: usize) -> IsometryMatrix3<f64> {
        match self.steps[i].placement {
            Placement::Dh { a, d, cos_alpha, sin_alpha } => dh_isometry(a, d, cos_alpha, sin_alpha),
            Placement::General(k) => self.general[k],
        }
    }
}

/// The reduced chain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct Chain {
    /// World pose of joint frame 0 at q = 0, before its `Rz(theta_offset)`.
    pub first: IsometryMatrix3<f64>,
    /// One per joint; the placement of step 0 is unused (identity).
    pub steps: Vec<Step>,
    /// The general placements, referred to by [`Placement::General`].
    pub general: Vec<IsometryMatrix3<f64>>,
}

fn rot_z(angle: f64) -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(Translation3::identity(), Rotation3::from_axis_angle(&Vector3::z_axis(), angle))
}

/// Writes `q` (placement of a frame whose `z` is a joint axis, in a frame whose `z` is the previous
/// axis) as `Rz(φ) Tz(d) Tx(a) Rx(α) · C`, with `C` a screw about the new frame's `z`; `None` when the
/// axes are nearly but not exactly parallel (the common normal is then ill-conditioned).
fn decompose(q: &IsometryMatrix3<f64>) -> Option<(f64, Placement, IsometryMatrix3<f64>)> {
    let z1 = Vector3::z();
    let z2 = q.rotation * Vector3::z();
    let o2 = q.translation.vector;
    let n = z1.cross(&z2);
    if n.norm() > 1e-12 && n.norm() < 1e-2 {
        return None;
    }
    let (d, foot) = if n.norm() > 1e-9 {
        // Closest points s·z1 and o2 + t·z2 of the two axes; x runs from the first to the second.
        let b = z1.dot(&z2);
        let (dd, e) = (-z1.dot(&o2), -z2.dot(&o2));
        let denom = 1.0 - b * b;
        let s = (b * e - dd) / denom;
        let t = (e - b * dd) / denom;
        (s, (o2 + z2 * t) - z1 * s)
    } else {
        // Parallel axes: any common normal will do; take the one through the child origin.
        (o2.dot(&z1), o2 - z1 * o2.dot(&z1))
    };
    let a = foot.norm();
    let x = if a > 1e-12 {
        foot / a
    } else if n.norm() > 1e-9 {
        n.normalize() // intersecting axes
    } else {
        Vector3::x() // coincident axes
    };
    let a = if a > 1e-12 { a } else { 0.0 };
    let phi = x.y.atan2(x.x);
    let (sin_alpha, cos_alpha) = (z1.cross(&z2).dot(&x), z1.dot(&z2));
    let h = sin_alpha.hypot(cos_alpha);
    let placement = Placement::Dh { a, d, cos_alpha: cos_alpha / h, sin_alpha: sin_alpha / h };
    let dh = rot_z(phi) * dh_isometry(a, d, cos_alpha / h, sin_alpha / h);
    let c = dh.inverse() * q;
    let off_axis = (c.rotation * Vector3::z() - Vector3::z()).norm() + c.translation.vector.xy().norm();
    (off_axis < 1e-13).then_some((phi, placement, c))
}

/// Reduces canonical placements (joint `i` moves about its frame's `z`) to a [`Chain`], and returns
/// the link offsets and tool offset re-expressed in the new joint frames.
pub(crate) fn reduce(
    placements: &[IsometryMatrix3<f64>],
    link_offsets: &[IsometryMatrix3<f64>],
    tool_offset: &IsometryMatrix3<f64>,
) -> Result<(Chain, Vec<IsometryMatrix3<f64>>, IsometryMatrix3<f64>)> {
    let n = placements.len();
    let mut general = vec![IsometryMatrix3::identity()];
    let mut steps = vec![Step { placement: Placement::General(0), theta_offset: 0.0 }; n];
    // new frame i = old frame i · k[i] (k a screw about z, before the Rz(φ) of the next joint).
    let mut k = vec![IsometryMatrix3::identity(); n];
    for i in 1..n {
        let q = k[i - 1].inverse() * placements[i];
        match decompose(&q) {
            Some((phi, placement, c)) => {
                steps[i].placement = placement;
                steps[i - 1].theta_offset = phi;
                k[i] = c.inverse();
            }
            None => {
                steps[i].placement = Placement::General(general.len());
                general.push(q);
            }
        }
    }
    let mut offsets = Vec::with_capacity(n);
    for i in 0..n {
        offsets.push(rot_z(-steps[i].theta_offset) * k[i].inverse() * link_offsets[i]);
    }
    let tool = rot_z(-steps[n - 1].theta_offset) * k[n - 1].inverse() * tool_offset;
    Ok((Chain { first: placements[0], steps, general }, offsets, tool))
}
