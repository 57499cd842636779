//! The arm's clearance at a configuration: the signed distance of every checked pair of its
//! collision objects ([`crate::model::CollisionGeometry::checked_pairs`], in that order), the
//! closest pair, and a pair's distance Jacobian. No allocation.
//!
//! Conventions are [`crate::collision`]'s: distances in m, negative when two objects overlap; the
//! witness points and the normal (from the pair's first object towards its second) in world axes.
//! An object's world pose is its frame's pose after forward kinematics times its placement.

use nalgebra::{IsometryMatrix3, Vector3};

use crate::collision::{signed_distance, PairDistance};
use crate::data::Data;
use crate::error::{bad_argument, Error, Result};
use crate::kinematics::forward_kinematics;
use crate::model::{Frame, JointKind, Model};

/// The closest checked pair of a configuration: object indices `first < second` and their distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestPair {
    /// Index of the pair's first object in [`crate::model::CollisionGeometry::objects`].
    pub first: usize,
    /// Index of its second object.
    pub second: usize,
    /// Their signed distance, witness points and normal (first → second), world frame.
    pub distance: PairDistance,
}

/// How many pairs [`pair_distances`] computes: the model's checked pairs.
pub fn checked_pair_count(model: &Model) -> usize {
    model.collision_geometry().checked_pairs().count()
}

/// World pose of object `k` (`world ← shape`) from the frames of the last forward kinematics.
fn object_pose(model: &Model, data: &Data, k: usize) -> IsometryMatrix3<f64> {
    let object = &model.collision_geometry().objects()[k];
    data.frame_pose(model, object.frame) * object.placement
}

/// The signed distance of objects `first` and `second` on the frames of the last forward kinematics.
fn distance_on_frames(model: &Model, data: &Data, first: usize, second: usize) -> Result<PairDistance> {
    let objects = model.collision_geometry().objects();
    signed_distance(&objects[first].shape, &object_pose(model, data, first), &objects[second].shape, &object_pose(model, data, second))
}

/// Writes into `out` (length [`checked_pair_count`]) the signed distance of every checked pair at
/// configuration `q` (`dof` values, rad or m), in the order of `checked_pairs`.
pub fn pair_distances(model: &Model, data: &mut Data, q: &[f64], out: &mut [PairDistance]) -> Result<()> {
    for_each_checked_pair(model, data, q, out, |slot, d| *slot = d)
}

/// [`pair_distances`]' signed distances alone (m), into `out` (length [`checked_pair_count`]): what a
/// batch over many configurations stores.
pub fn pair_distance_values(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) -> Result<()> {
    for_each_checked_pair(model, data, q, out, |slot, d| *slot = d.distance)
}

/// Forward kinematics at `q`, then `store` of every checked pair's distance into its slot of `out`
/// (checked to be one per pair).
fn for_each_checked_pair<T>(model: &Model, data: &mut Data, q: &[f64], out: &mut [T], store: impl Fn(&mut T, PairDistance)) -> Result<()> {
    let count = checked_pair_count(model);
    if out.len() != count {
        return Err(Error::SizeMismatch { what: "out (one per checked pair)", expected: count, got: out.len() });
    }
    forward_kinematics(model, data, q)?;
    for (slot, (i, j)) in out.iter_mut().zip(model.collision_geometry().checked_pairs()) {
        store(slot, distance_on_frames(model, data, i, j)?);
    }
    Ok(())
}

/// The checked pair with the smallest signed distance at `q` (the first of equals), or `None` when
/// the model has no checked pair.
pub fn closest_pair(model: &Model, data: &mut Data, q: &[f64]) -> Result<Option<ClosestPair>> {
    forward_kinematics(model, data, q)?;
    let mut closest: Option<ClosestPair> = None;
    for (i, j) in model.collision_geometry().checked_pairs() {
        let distance = distance_on_frames(model, data, i, j)?;
        if closest.is_none_or(|c| distance.distance < c.distance.distance) {
            closest = Some(ClosestPair { first: i, second: j, distance });
        }
    }
    Ok(closest)
}

/// The signed distance of objects `first` and `second` (any two different objects) at `q`, and its
/// Jacobian into `jacobian` (`dof` values, m/rad or m/m): `∂d/∂q = nᵀ (J_second(p_b) − J_first(p_a))`,
/// with `n` the normal, `p_a`, `p_b` the witness points and `J_x(p)` the world linear-velocity
/// Jacobian of the point `p` fixed to object `x`'s frame. Where the witness points are unique (a
/// strictly convex contact, or separated faces not parallel) this is the derivative of the distance;
/// where they are not (parallel faces) it is one of its one-sided derivatives.
pub fn pair_distance_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    first: usize,
    second: usize,
    jacobian: &mut [f64],
) -> Result<PairDistance> {
    let objects = model.collision_geometry().objects();
    if first >= objects.len() || second >= objects.len() || first == second {
        return Err(bad_argument(
            "first, second",
            format!("expected two different object indices below {}, got ({first}, {second})", objects.len()),
        ));
    }
    if jacobian.len() != model.dof() {
        return Err(Error::SizeMismatch { what: "jacobian (dof)", expected: model.dof(), got: jacobian.len() });
    }
    forward_kinematics(model, data, q)?;
    let distance = distance_on_frames(model, data, first, second)?;
    jacobian.fill(0.0);
    add_point_jacobian(model, data, objects[second].frame, &distance.point_b, &distance.normal, 1.0, jacobian);
    add_point_jacobian(model, data, objects[first].frame, &distance.point_a, &distance.normal, -1.0, jacobian);
    Ok(distance)
}

/// Adds `sign · nᵀ J(p)` to `row`, for the point `p` (world) fixed to `frame`: joint `j` moves it
/// when the frame is link `i ≥ j` or the tool, by `z_j × (p − o_j)` (revolute) or `z_j` (prismatic).
fn add_point_jacobian(model: &Model, data: &Data, frame: Frame, p: &Vector3<f64>, n: &Vector3<f64>, sign: f64, row: &mut [f64]) {
    let moved_by = match frame {
        Frame::Base | Frame::World => 0,
        Frame::Link(i) => i + 1,
        Frame::Tool => model.dof(),
    };
    for (j, (joint, entry)) in model.joints().iter().zip(row.iter_mut()).enumerate().take(moved_by) {
        let x = data.joint_frame(j);
        let z: Vector3<f64> = x.rotation.matrix().column(2).into_owned();
        let velocity = match joint.kind {
            JointKind::Revolute => z.cross(&(p - x.translation.vector)),
            JointKind::Prismatic => z,
        };
        *entry += sign * n.dot(&velocity);
    }
}
