//! Collision geometry: shapes and the signed distance between any two of them, with no heap
//! allocation.
//!
//! ## Conventions
//! - Every [`Shape`] is given in its own frame; a pose is `world ← shape frame`
//!   ([`IsometryMatrix3`], as every pose of the crate), SI units (m). A pose farther than
//!   [`MAX_POSE_DISTANCE`] (10 km) from the origin is an error.
//! - [`Shape::Capsule`]'s `length` excludes the caps (coal's convention); [`Shape::Cylinder`]'s
//!   is the full length (URDF's and coal's); [`Shape::Cuboid`] takes full side lengths (URDF's
//!   `<box size>`). All are centred on their frame's origin with their axis along z.
//! - [`Shape::HalfSpace`] is the solid `z ≤ 0` of its frame (free space `+z`); [`Shape::TankWall`]
//!   is the solid outside the infinite cylinder of `radius` about z (free space inside).
//! - [`PairDistance`]: `distance` is signed, negative when the solids overlap (minus the
//!   penetration depth); `point_a` is on a's surface, `point_b` on b's, both in the world frame;
//!   `normal` is unit, from a towards b, with `point_b − point_a = distance · normal` (also when
//!   negative), and `d(distance)/dt = normalᵀ (v_b − v_a)` for the velocities of the solids at the
//!   witness points: the distance Jacobian is `normalᵀ (J_b − J_a)` at those points.
//! - For the tank wall, `distance = radius − max ρ` with ρ the distance from its axis over the
//!   other shape: when the shape pokes through the wall, minus the depth of its deepest point
//!   beyond the wall surface.
//!
//! ## Method
//! Spheres and capsules are a point and a segment inflated by their radius, so their pairs are a
//! closed form of point/segment against point/segment; a sphere against a box or a cylinder is the
//! closed form of a point against the solid. Any bounded shape against the half-space is its
//! support point along the half-space's inward normal; against the tank wall it is the point
//! farthest from the axis, at an extreme point of the shape (ρ is convex): an end of the segment,
//! a corner of the box, or the farthest point of one of the cylinder's two rims (a degree-2
//! trigonometric polynomial, maximised by Newton steps to rounding). The other pairs (capsule,
//! cylinder or box against cylinder or box) run GJK on the cores (the capsule's segment), exact in
//! finite steps for polytopes and stopped at a bound gap of [`GJK_TOLERANCE`] for cylinders, and,
//! when the cores overlap, EPA in fixed-capacity arrays, exact for polytopes and stopped at
//! [`EPA_TOLERANCE`] (or [`MAX_VERTICES`] vertices) for cylinders. At contact (|d| < 1e-6 m) their
//! normal is checked against that of EPA on the pair with b inflated by a ball (the same normal,
//! well conditioned) and of GJK on the pair moved apart along it. Each pair is computed in the
//! frame of one shape, so poses far from the origin lose no digits between the two.
//!
//! ## Why not parry
//! parry3d-f64 (0.22.1, the last release on nalgebra) is the Rust field's library. Measured on the
//! project's Intel Xeon @ 2.00 GHz (loaded machine; scratch crate outside the repository, 100,000
//! random placements, the same poses for both): its `distance` is 0 for every overlapping pair (no
//! depth, no normal: useless for a distance Jacobian that must push the arm out), and its signed
//! `contact` allocates ~10.7 times per overlapping query and takes 17–25 µs for capsule–box and
//! cylinder–box at 81 % overlap, where this module takes 4.4–8.8 µs (capsule) and 12–27 µs
//! (cylinder) with no allocation; 1.1–1.5 µs against parry's 4–5 µs when apart (capsule–box).
//! The numbers and the method are in docs/collision.md. The shapes here are few, and their
//! closed forms are exact and shorter than parry's generic dispatch.
//!
mod closed;
mod epa;
mod gjk;
mod shape;

use nalgebra::{IsometryMatrix3, Vector3};

use crate::error::{bad_argument, Result};
use closed::CoreResult;
use shape::Core;

pub use epa::{EPA_TOLERANCE, MAX_VERTICES};
pub use gjk::GJK_TOLERANCE;
pub use shape::{Shape, MAX_POSE_DISTANCE};

/// The signed distance between two solids, with witness points and normal (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairDistance {
    /// Signed distance, m: negative when the solids overlap (minus the penetration depth).
    pub distance: f64,
    /// The witness point on a's surface, world frame, m.
    pub point_a: Vector3<f64>,
    /// The witness point on b's surface, world frame, m.
    pub point_b: Vector3<f64>,
    /// Unit normal from a towards b, world frame: `point_b − point_a = distance · normal`.
    pub normal: Vector3<f64>,
}

/// The distance between the segments `p1 + s d1` and `p2 + t d2`, `s, t ∈ [0, 1]`, m (0 when they
/// cross): what a broad phase of bounding capsules needs.
pub(crate) fn segment_distance(p1: Vector3<f64>, d1: Vector3<f64>, p2: Vector3<f64>, d2: Vector3<f64>) -> f64 {
    closed::segment_segment(p1, d1, p2, d2).d
}

/// The signed distance between shape `a` at `pose_a` and shape `b` at `pose_b` (poses
/// `world ← shape frame`). Errors: a shape with a bad size, a non-finite pose or one farther than
/// 10 km, and a pair of two unbounded shapes (half-spaces and tank walls), whose distance is
/// not a single number.
pub fn signed_distance(a: &Shape, pose_a: &IsometryMatrix3<f64>, b: &Shape, pose_b: &IsometryMatrix3<f64>) -> Result<PairDistance> {
    a.validate("a")?;
    b.validate("b")?;
    shape::check_pose("pose_a", pose_a)?;
    shape::check_pose("pose_b", pose_b)?;
    if a.is_unbounded() && b.is_unbounded() {
        return Err(bad_argument(
            "a, b",
            format!(
                "expected at least one bounded shape (sphere, capsule, cylinder, box), got {} and {}: the distance between two unbounded shapes is not defined here",
                a.kind(),
                b.kind()
            ),
        ));
    }
    // One order per pair (lower rank first, then a total order of the sizes and poses), so that
    // d(a, b) and d(b, a) agree to the bit.
    let result = if first(a, pose_a, b, pose_b) { pair(a, pose_a, b, pose_b) } else { pair(b, pose_b, a, pose_a).swapped() };
    Ok(PairDistance { distance: result.d, point_a: result.pa, point_b: result.pb, normal: result.n })
}

/// True when `(a, pose_a)` goes first in the pair's computation.
fn first(a: &Shape, pose_a: &IsometryMatrix3<f64>, b: &Shape, pose_b: &IsometryMatrix3<f64>) -> bool {
    if a.rank() != b.rank() {
        return a.rank() < b.rank();
    }
    let sizes = |s: &Shape| match *s {
        Shape::Sphere { radius } | Shape::TankWall { radius } => [radius, 0.0, 0.0],
        Shape::Capsule { radius, length } | Shape::Cylinder { radius, length } => [radius, length, 0.0],
        Shape::Cuboid { size } => [size.x, size.y, size.z],
        Shape::HalfSpace => [0.0; 3],
    };
    let key = |s: &Shape, p: &IsometryMatrix3<f64>| {
        let (r, t) = (p.rotation.matrix(), &p.translation.vector);
        let mut k = [0.0; 15];
        k[..3].copy_from_slice(&sizes(s));
        k[3..6].copy_from_slice(t.as_slice());
        k[6..].copy_from_slice(r.as_slice());
        k
    };
    let (ka, kb) = (key(a, pose_a), key(b, pose_b));
    for (x, y) in ka.iter().zip(&kb) {
        match x.total_cmp(y) {
            std::cmp::Ordering::Less => return true,
            std::cmp::Ordering::Greater => return false,
            std::cmp::Ordering::Equal => {}
        }
    }
    true
}

/// The pair with `a` first (lower rank), in the world frame.
fn pair(a: &Shape, pose_a: &IsometryMatrix3<f64>, b: &Shape, pose_b: &IsometryMatrix3<f64>) -> CoreResult {
    // b's pose in a's frame, for the closed forms against the unbounded b and the convex pairs.
    let in_frame = |frame: &IsometryMatrix3<f64>, other: &IsometryMatrix3<f64>| frame.inv_mul(other);
    let to_world = |pose: &IsometryMatrix3<f64>, r: CoreResult| {
        CoreResult {
            d: r.d,
            pa: (pose * nalgebra::Point3::from(r.pa)).coords,
            pb: (pose * nalgebra::Point3::from(r.pb)).coords,
            n: pose.rotation * r.n,
        }
        .into_world()
    };
    let (core_a, ra) = a.core();
    if b.is_unbounded() {
        // Computed in b's frame, with the bounded a second, then swapped back.
        let rel = in_frame(pose_b, pose_a);
        let (rot, t) = (rel.rotation.matrix(), &rel.translation.vector);
        let r = match *b {
            Shape::HalfSpace => closed::half_space_shape(&core_a, ra, rot, t),
            Shape::TankWall { radius } => closed::tank_wall_shape(radius, &core_a, ra, rot, t),
            _ => unreachable!("b is unbounded"),
        };
        return to_world(pose_b, r).swapped();
    }
    let (core_b, rb) = b.core();
    let rel = in_frame(pose_a, pose_b);
    let (rot, t) = (*rel.rotation.matrix(), rel.translation.vector);
    let r = match (core_a, core_b) {
        (Core::Point | Core::Segment { .. }, Core::Point | Core::Segment { .. }) => {
            let (pa, da) = segment_of(&core_a, &Vector3::zeros(), &Vector3::z());
            let (pb, db) = segment_of(&core_b, &t, &rot.column(2).into_owned());
            closed::segment_segment(pa, da, pb, db)
        }
        (Core::Point, Core::Cuboid { half }) => {
            // In the box's frame: the sphere's centre there.
            let c = rot.tr_mul(&-t);
            let r = closed::box_point(&half, &c).swapped();
            return to_world(pose_b, r).inflated(ra, rb);
        }
        (Core::Point, Core::Cylinder { radius, half }) => {
            let c = rot.tr_mul(&-t);
            let r = closed::cylinder_point(radius, half, &c).swapped();
            return to_world(pose_b, r).inflated(ra, rb);
        }
        _ => {
            let diff = gjk::Difference { a: &core_a, b: &core_b, rot, t, inflate: 0.0 };
            let r = match gjk::gjk(&diff) {
                gjk::Gjk::Separated(r) => r,
                gjk::Gjk::Overlap(simplex) => epa::epa(&diff, &simplex),
            };
            if r.d.abs() < TOUCHING {
                touching_normal(&diff, r)
            } else {
                r
            }
        }
    };
    to_world(pose_a, r).inflated(ra, rb)
}

/// Below this |distance|, m, the GJK/EPA normal is checked against the one of the inflated pair
/// (see [`touching_normal`]).
const TOUCHING: f64 = 1e-6;
/// The radius, m, by which b's core is inflated for the normal at contact.
const TOUCH_INFLATION: f64 = 1e-2;
/// How far, m, b is moved out along the rough normal at contact for GJK's exact direction.
const TOUCH_SHIFT: f64 = 1e-3;

/// The normal of (nearly) touching cores. At contact, the direction `(p_b − p_a) / |p_b − p_a|`
/// of GJK and the face normal of EPA's (then flat) first polytope are ill-conditioned: the error of
/// a witness point over a distance near 0. B inflated by a ball of radius ρ has the same normal
/// (the nearest boundary point of `D ⊕ ρ·ball` from the origin is the one of `D` moved by ρ
/// along the same normal, inside or outside `D`), at the depth `ρ − d`, where EPA is well
/// conditioned; GJK on the pair moved apart along that normal then gives it exactly for polytopes.
/// Of GJK/EPA's normal and these two, the one that the support function says separates best is
/// kept: `min_{w ∈ D} nᵀw` (`≤ d` for every unit `n`, `= d` for a contact normal). Three GJK/EPA
/// runs more, only for |d| < [`TOUCHING`].
fn touching_normal(diff: &gjk::Difference<'_>, r: CoreResult) -> CoreResult {
    let inflated = gjk::Difference { inflate: TOUCH_INFLATION, ..*diff };
    let rough = match gjk::gjk(&inflated) {
        gjk::Gjk::Overlap(simplex) => epa::epa(&inflated, &simplex).n,
        gjk::Gjk::Separated(_) => return r,
    };
    // EPA on the rounded pair stops at a gap of EPA_TOLERANCE: its normal is off by ~1e-4 rad.
    // b moved out by TOUCH_SHIFT along it is apart, and GJK's direction there is exact for
    // polytopes (a face's normal, or an edge pair's, does not change with the shift).
    let shifted = gjk::Difference { t: diff.t + TOUCH_SHIFT * rough, ..*diff };
    let polished = match gjk::gjk(&shifted) {
        gjk::Gjk::Separated(s) => s.n,
        gjk::Gjk::Overlap(_) => rough,
    };
    let separation = |n: &Vector3<f64>| diff.support(&-n).w.dot(n);
    let (mut n, mut best) = (r.n, separation(&r.n));
    for candidate in [rough, polished] {
        let s = separation(&candidate);
        if s > best {
            (n, best) = (candidate, s);
        }
    }
    if n == r.n {
        return r;
    }
    // The witness points keep their middle and take p_b − p_a = d n (they move by at most |d|).
    let middle = 0.5 * (r.pa + r.pb);
    CoreResult { d: r.d, pa: middle - 0.5 * r.d * n, pb: middle + 0.5 * r.d * n, n }
}

/// A point or segment core as `p + s d`, `s ∈ [0, 1]`, for a core at `centre` with axis `axis`.
fn segment_of(core: &Core, centre: &Vector3<f64>, axis: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    match *core {
        Core::Segment { half } => (centre - half * axis, 2.0 * half * axis),
        _ => (*centre, Vector3::zeros()),
    }
}

impl CoreResult {
    /// Renormalises the normal after a rotation (which keeps it unit to rounding only).
    fn into_world(self) -> CoreResult {
        CoreResult { n: self.n / self.n.norm(), ..self }
    }
}
