//! The placements between consecutive joint frames at a configuration: what the joint-frame
//! algorithms (the mass matrix, RNEA in air) carry motions, forces and inertias along, instead of
//! running forward kinematics and moving every inertia to world coordinates.

use nalgebra::{Matrix3, Vector3, Vector6};

use crate::kinematics::joint_sin_cos;
use crate::math::BLOCK;
use crate::model::chain::Placement;
use crate::model::{JointKind, Model};

/// Writes, for every joint `i ≥ 1`, the placement of joint frame `i` in joint frame `i − 1`: rotation
/// `xr[i]` (frame i − 1 ← frame i) and origin `xp[i]` (m, in frame i − 1), and for joint 0 its world
/// pose. `X_i = P_i · Tz(q_i if prismatic) · Rz(θ_i)`, `θ_i = q_i` (revolute) plus the chain's offset;
/// `P_i` is the DH-reduced `Tx(a) Tz(d) Rx(α)` or a general placement. `q` must already be checked.
#[inline(always)]
pub(crate) fn joint_placements(model: &Model, q: &[f64], xr: &mut [Matrix3<f64>], xp: &mut [Vector3<f64>]) {
    let n = model.dof();
    let chain = model.chain();
    let joints = model.joints();
    for start in (0..n).step_by(BLOCK) {
        let end = (start + BLOCK).min(n);
        let (sin, cos) = joint_sin_cos(model, q, start, end);
        for i in start..end {
            let (s, c) = (sin[i - start], cos[i - start]);
            let (r, mut p) = if i == 0 {
                (chain.first.rotation.matrix() * Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0), chain.first.translation.vector)
            } else {
                match chain.steps[i].placement {
                    Placement::Dh { a, d, cos_alpha: ca, sin_alpha: sa } => {
                        // Rx(α) · Rz(θ)
                        (Matrix3::new(c, -s, 0.0, ca * s, ca * c, -sa, sa * s, sa * c, ca), Vector3::new(a, 0.0, d))
                    }
                    Placement::General(g) => {
                        let x = &chain.general[g];
                        (x.rotation.matrix() * Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0), x.translation.vector)
                    }
                }
            };
            if joints[i].kind == JointKind::Prismatic {
                p += r.column(2) * q[i];
            }
            xr[i] = r;
            xp[i] = p;
        }
    }
}

/// A spatial force `f` of joint frame `i` carried into frame `i − 1` by its placement (`r`, `p` as
/// [`joint_placements`] writes them): `F' = R F`, `n' = R n + p × F'`.
#[inline(always)]
pub(crate) fn force_to_parent(r: &Matrix3<f64>, p: &Vector3<f64>, f: &Vector6<f64>) -> Vector6<f64> {
    let force = r * f.fixed_rows::<3>(0);
    let moment = r * f.fixed_rows::<3>(3) + p.cross(&force);
    Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
}

/// `S · f` for a joint moving about (revolute) or along (prismatic) its frame's z, `f` in that frame.
#[inline(always)]
pub(crate) fn joint_component(kind: JointKind, f: &Vector6<f64>) -> f64 {
    match kind {
        JointKind::Revolute => f[5],
        JointKind::Prismatic => f[2],
    }
}
