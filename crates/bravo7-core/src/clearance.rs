//! The arm's clearance at a configuration: the signed distance of every checked pair of its
//! collision objects ([`crate::model::CollisionGeometry::checked_pairs`], in that order), the
//! closest pair, whether any pair is closer than a margin, the first sample of a path that is, and
//! a pair's distance Jacobian. No allocation.
//!
//! The closest pair, the margin test and the path check skip a pair unseen when a lower bound on its
//! distance (the gap between bounding balls, [`crate::collision::Shape::bounding_radius`], then
//! between bounding capsules, [`crate::collision::Shape::bounding_capsule`]) already rules it out;
//! what they return is what computing every pair would give.
//!
//! Conventions are [`crate::collision`]'s: distances in m, negative when two objects overlap; the
//! witness points and the normal (from the pair's first object towards its second) in world axes.
//! An object's world pose is its frame's pose after forward kinematics times its placement.

use nalgebra::{IsometryMatrix3, Point3, Vector3};

use crate::collision::{signed_distance, PairDistance, Shape};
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
    model.collision_geometry().checked_pair_count()
}

/// World pose of object `k` (`world ← shape`) from the frames of the last forward kinematics.
fn object_pose(model: &Model, data: &Data, k: usize) -> IsometryMatrix3<f64> {
    let object = &model.collision_geometry().objects()[k];
    data.frame_pose(model, object.frame) * object.placement
}

/// The most objects whose poses [`with_object_poses`] keeps on the stack (6 KB); a model with more
/// gets a heap buffer per call.
pub(crate) const STACK_POSES: usize = 64;

/// Fills `poses` (at least one per object) with every object's world pose from the frames of the
/// last forward kinematics: each pose is computed once per configuration, not once per pair.
pub(crate) fn fill_object_poses(model: &Model, data: &Data, poses: &mut [IsometryMatrix3<f64>]) {
    for (k, pose) in poses.iter_mut().enumerate().take(model.collision_geometry().len()) {
        *pose = object_pose(model, data, k);
    }
}

/// Runs `f` with the objects' world poses of the last forward kinematics, held on the stack (no
/// allocation) for up to [`STACK_POSES`] objects.
fn with_object_poses<T>(model: &Model, data: &Data, f: impl FnOnce(&[IsometryMatrix3<f64>]) -> T) -> T {
    let n = model.collision_geometry().len();
    if n <= STACK_POSES {
        let mut poses = [IsometryMatrix3::identity(); STACK_POSES];
        fill_object_poses(model, data, &mut poses[..n]);
        f(&poses[..n])
    } else {
        let mut poses = vec![IsometryMatrix3::identity(); n];
        fill_object_poses(model, data, &mut poses);
        f(&poses)
    }
}

/// The signed distance of objects `first` and `second` at their world poses `poses`.
pub(crate) fn distance_on_poses(model: &Model, poses: &[IsometryMatrix3<f64>], first: usize, second: usize) -> Result<PairDistance> {
    let objects = model.collision_geometry().objects();
    signed_distance(&objects[first].shape, &poses[first], &objects[second].shape, &poses[second])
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

/// Every checked pair's signed distance (m) into `distances` (length [`checked_pair_count`]) and its
/// distance Jacobian into `jacobians` (`checked_pair_count × dof`, row-major: row `p` is pair `p`'s
/// `∂d/∂q`, m/rad), at `q`, in the order of `checked_pairs`: what a clearance constraint on every pair
/// (an MPC, a trajectory optimiser) needs per configuration.
pub fn pair_distance_jacobians(model: &Model, data: &mut Data, q: &[f64], distances: &mut [f64], jacobians: &mut [f64]) -> Result<()> {
    let count = checked_pair_count(model);
    let n = model.dof();
    if jacobians.len() != count * n {
        return Err(Error::SizeMismatch { what: "jacobians (checked pairs × dof)", expected: count * n, got: jacobians.len() });
    }
    if distances.len() != count {
        return Err(Error::SizeMismatch { what: "distances (one per checked pair)", expected: count, got: distances.len() });
    }
    forward_kinematics(model, data, q)?;
    with_object_poses(model, data, |poses| {
        for ((slot, row), (i, j)) in
            distances.iter_mut().zip(jacobians.chunks_exact_mut(n.max(1))).zip(model.collision_geometry().checked_pairs())
        {
            let d = distance_on_poses(model, poses, i, j)?;
            *slot = d.distance;
            distance_jacobian_on_frames(model, data, i, j, &d, row);
        }
        Ok(())
    })
}

/// Forward kinematics at `q`, then `store` of every checked pair's distance into its slot of `out`
/// (checked to be one per pair).
fn for_each_checked_pair<T>(model: &Model, data: &mut Data, q: &[f64], out: &mut [T], store: impl Fn(&mut T, PairDistance)) -> Result<()> {
    let count = checked_pair_count(model);
    if out.len() != count {
        return Err(Error::SizeMismatch { what: "out (one per checked pair)", expected: count, got: out.len() });
    }
    forward_kinematics(model, data, q)?;
    with_object_poses(model, data, |poses| {
        for (slot, (i, j)) in out.iter_mut().zip(model.collision_geometry().checked_pairs()) {
            store(slot, distance_on_poses(model, poses, i, j)?);
        }
        Ok(())
    })
}

/// The checked pair with the smallest signed distance at `q` (the first of equals), or `None` when
/// the model has no checked pair.
pub fn closest_pair(model: &Model, data: &mut Data, q: &[f64]) -> Result<Option<ClosestPair>> {
    forward_kinematics(model, data, q)?;
    closest_on_frames(model, data, f64::INFINITY)
}

/// The closest checked pair on the frames of the last forward kinematics among those closer than
/// `below` (m); a pair whose lower bound is not below the best so far cannot be strictly closer, so
/// it is skipped.
fn closest_on_frames(model: &Model, data: &Data, below: f64) -> Result<Option<ClosestPair>> {
    with_object_poses(model, data, |poses| {
        let mut closest: Option<ClosestPair> = None;
        for (i, j) in model.collision_geometry().checked_pairs() {
            let best = closest.map_or(below, |c| c.distance.distance);
            if lower_bound_on_poses(model, poses, i, j, best) >= best {
                continue;
            }
            let distance = distance_on_poses(model, poses, i, j)?;
            if distance.distance < best {
                closest = Some(ClosestPair { first: i, second: j, distance });
            }
        }
        Ok(closest)
    })
}

/// True when some checked pair's signed distance at `q` is below `margin` (m; 0 for "overlapping",
/// a positive margin for "closer than"). Stops at the first such pair.
pub fn in_collision(model: &Model, data: &mut Data, q: &[f64], margin: f64) -> Result<bool> {
    check_margin(margin)?;
    forward_kinematics(model, data, q)?;
    with_object_poses(model, data, |poses| {
        for (i, j) in model.collision_geometry().checked_pairs() {
            if lower_bound_on_poses(model, poses, i, j, margin) < margin && distance_on_poses(model, poses, i, j)?.distance < margin {
                return Ok(true);
            }
        }
        Ok(false)
    })
}

/// Where a path first comes closer than its margin: the sample's index and its closest pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathContact {
    /// Index of the first sample (row of the path) with a checked pair closer than the margin.
    pub sample: usize,
    /// The closest checked pair at that sample.
    pub pair: ClosestPair,
}

/// The first sample of `path` (`N × dof` values, row-major: one configuration per row) at which a
/// checked pair is closer than `margin` (m), with the closest pair there; `None` when every sample
/// keeps the margin. Only the samples are checked, not the motion between them: sample finely
/// enough that no object moves more than the margin between two samples.
pub fn check_path(model: &Model, data: &mut Data, path: &[f64], margin: f64) -> Result<Option<PathContact>> {
    check_margin(margin)?;
    let dof = model.dof();
    if dof == 0 || !path.len().is_multiple_of(dof) {
        return Err(bad_argument("path", format!("expected N × {dof} values (one configuration per row), got {}", path.len())));
    }
    // The flat index of a NaN names its sample: row = index / dof.
    crate::error::check_vector("path", path, path.len())?;
    for (sample, q) in path.chunks_exact(dof).enumerate() {
        forward_kinematics(model, data, q)?;
        if let Some(pair) = closest_on_frames(model, data, margin)? {
            return Ok(Some(PathContact { sample, pair }));
        }
    }
    Ok(None)
}

fn check_margin(margin: f64) -> Result<()> {
    if !margin.is_finite() {
        return Err(bad_argument("margin", format!("expected a finite distance in m, got {margin}")));
    }
    Ok(())
}

/// A lower bound on the signed distance of objects `first` and `second` at their world poses `poses`
/// (see [`distance_lower_bound`]); `threshold` is what the caller compares it with.
pub(crate) fn lower_bound_on_poses(model: &Model, poses: &[IsometryMatrix3<f64>], first: usize, second: usize, threshold: f64) -> f64 {
    let objects = model.collision_geometry().objects();
    distance_lower_bound(&objects[first].shape, &poses[first], &objects[second].shape, &poses[second], threshold)
}

/// A lower bound on the signed distance of `a` at `pose_a` and `b` at `pose_b`. First the gap between
/// the bounding balls ([`Shape::bounding_radius`]); when that is below `threshold`, the tighter gap
/// between the bounding capsules ([`Shape::bounding_capsule`]: for two bounded shapes, the distance
/// of the capsules' segments less both radii; against a half-space or a tank wall, the segment's
/// ends, the farthest point from a line over a segment being one of its ends). A shape inside a ball
/// or a capsule is no closer to, nor deeper in, anything than it (two capsules whose segments cross
/// are separated by a translation of their two radii normal to the segments' plane), so the bound
/// holds for overlapping shapes too. `−∞` for two unbounded shapes (a pair the distance refuses).
pub(crate) fn distance_lower_bound(
    a: &Shape,
    pose_a: &IsometryMatrix3<f64>,
    b: &Shape,
    pose_b: &IsometryMatrix3<f64>,
    threshold: f64,
) -> f64 {
    let ball = match (a.bounding_radius(), b.bounding_radius()) {
        (Some(ra), Some(rb)) => (pose_a.translation.vector - pose_b.translation.vector).norm() - ra - rb,
        (Some(r), None) => gap_to_unbounded(&pose_a.translation.vector, &Vector3::zeros(), r, b, pose_b),
        (None, Some(r)) => gap_to_unbounded(&pose_b.translation.vector, &Vector3::zeros(), r, a, pose_a),
        (None, None) => return f64::NEG_INFINITY,
    };
    if ball >= threshold {
        return ball;
    }
    // The segments' ends in world coordinates: centre ∓ the rotated half-axis.
    let segment = |shape: &Shape, pose: &IsometryMatrix3<f64>| {
        shape.bounding_capsule().map(|(h, r)| {
            let h = pose.rotation * h;
            (pose.translation.vector - h, 2.0 * h, r)
        })
    };
    let capsule = match (segment(a, pose_a), segment(b, pose_b)) {
        (Some((p1, d1, r1)), Some((p2, d2, r2))) => crate::collision::segment_distance(p1, d1, p2, d2) - r1 - r2,
        (Some((p, d, r)), None) => gap_to_unbounded(&p, &d, r, b, pose_b),
        (None, Some((p, d, r))) => gap_to_unbounded(&p, &d, r, a, pose_a),
        (None, None) => f64::NEG_INFINITY,
    };
    ball.max(capsule)
}

/// The gap between the capsule of radius `r` about the segment `p + s d`, `s ∈ [0, 1]` (world), and
/// the unbounded `shape` at `pose`: the nearer end to a half-space's plane, the farther end from a
/// tank wall's axis.
fn gap_to_unbounded(p: &Vector3<f64>, d: &Vector3<f64>, r: f64, shape: &Shape, pose: &IsometryMatrix3<f64>) -> f64 {
    let ends = [pose.inverse_transform_point(&Point3::from(*p)), pose.inverse_transform_point(&Point3::from(p + d))];
    match *shape {
        Shape::HalfSpace => ends[0].z.min(ends[1].z) - r,
        Shape::TankWall { radius } => radius - ends[0].x.hypot(ends[0].y).max(ends[1].x.hypot(ends[1].y)) - r,
        _ => f64::NEG_INFINITY,
    }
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
    let objects = model.collision_geometry().objects();
    let (pa, pb) = (object_pose(model, data, first), object_pose(model, data, second));
    let distance = signed_distance(&objects[first].shape, &pa, &objects[second].shape, &pb)?;
    distance_jacobian_on_frames(model, data, first, second, &distance, jacobian);
    Ok(distance)
}

/// Writes into `row` (`dof` values) the Jacobian of `distance`, the pair `first`, `second`'s on the
/// frames of the last forward kinematics: `nᵀ (J_second(p_b) − J_first(p_a))`.
pub(crate) fn distance_jacobian_on_frames(
    model: &Model,
    data: &Data,
    first: usize,
    second: usize,
    distance: &PairDistance,
    row: &mut [f64],
) {
    let objects = model.collision_geometry().objects();
    row.fill(0.0);
    add_point_jacobian(model, data, objects[second].frame, &distance.point_b, &distance.normal, 1.0, row);
    add_point_jacobian(model, data, objects[first].frame, &distance.point_a, &distance.normal, -1.0, row);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;
    use nalgebra::Vector3;

    fn random_pose(rng: &mut Rng, spread: f64) -> IsometryMatrix3<f64> {
        let t = Vector3::new(rng.uniform(-spread, spread), rng.uniform(-spread, spread), rng.uniform(-spread, spread));
        let r = Vector3::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
        IsometryMatrix3::new(t, r)
    }

    /// The broad phase's bound never exceeds the distance (it would skip a pair that matters), is
    /// tight for two spheres and a sphere on the half-space, and the capsules' bound is tighter than
    /// the balls' by a millimetre or more on a third of the placements or more.
    #[test]
    fn the_lower_bound_is_below_the_distance_for_every_pair_of_shapes() {
        let shapes = [
            Shape::sphere(0.05).unwrap(),
            Shape::capsule(0.04, 0.2).unwrap(),
            Shape::cylinder(0.045, 0.15).unwrap(),
            Shape::cuboid([0.1, 0.2, 0.05]).unwrap(),
            Shape::half_space().unwrap(),
            Shape::tank_wall(0.6).unwrap(),
        ];
        let mut rng = Rng::new(53);
        let (mut pairs, mut tight, mut tighter) = (0, 0, 0);
        for a in &shapes {
            for b in &shapes {
                if a.is_unbounded() && b.is_unbounded() {
                    continue;
                }
                for _ in 0..2000 {
                    let (pa, pb) = (random_pose(&mut rng, 0.3), random_pose(&mut rng, 0.3));
                    // The ball alone (a threshold below it) and the ball and the capsule (above).
                    let ball = distance_lower_bound(a, &pa, b, &pb, f64::NEG_INFINITY);
                    let bound = distance_lower_bound(a, &pa, b, &pb, f64::INFINITY);
                    let d = signed_distance(a, &pa, b, &pb).unwrap().distance;
                    assert!(ball <= bound, "the capsule's bound is the larger of the two");
                    assert!(bound <= d + 1e-12, "{} vs {}: bound {bound} above the distance {d}", a.kind(), b.kind());
                    tighter += usize::from(bound > ball + 1e-3);
                    assert!(
                        bound + 1e-3 > d
                            || !matches!((a, b), (Shape::Sphere { .. }, Shape::Sphere { .. }) | (Shape::Sphere { .. }, Shape::HalfSpace))
                    );
                    tight += usize::from((d - bound).abs() < 1e-12);
                    pairs += 1;
                }
            }
        }
        assert!(pairs > 60_000 && tight >= 4000 && tighter > 20_000, "{pairs} placements, {tight} tight, the capsule tighter on {tighter}");
    }
}
