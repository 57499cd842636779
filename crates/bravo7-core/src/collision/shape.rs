//! The shapes, their validation and their support functions.

use nalgebra::{IsometryMatrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{bad_argument, Result};

/// The farthest a shape's frame may be from the world origin, m. Farther poses are refused: they
/// are a unit mistake (mm for m), and the distance arithmetic would lose its sub-micrometre digits.
pub const MAX_POSE_DISTANCE: f64 = 10_000.0;

/// A solid, given in its own frame (see the module docs for the conventions of each). Serde reads
/// the sizes as stored: validate a read shape (models do, on load).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Shape {
    /// A ball of `radius` m centred at the origin.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// The points within `radius` of the segment from `(0, 0, -length/2)` to `(0, 0, length/2)`:
    /// `length` excludes the hemispherical caps (coal's convention).
    Capsule {
        /// Radius, m.
        radius: f64,
        /// Length of the core segment along z (without the caps), m.
        length: f64,
    },
    /// A solid cylinder of `radius` about z, from `z = -length/2` to `z = length/2` (full length,
    /// as URDF and coal).
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Full length along z, m.
        length: f64,
    },
    /// A solid box of full side lengths `size` (URDF's `<box size>`), centred at the origin.
    Cuboid {
        /// Full side lengths along x, y, z, m.
        size: Vector3<f64>,
    },
    /// The solid `z <= 0` of its frame (a floor or a flat wall): free space is `+z`.
    HalfSpace,
    /// The solid outside the infinite cylinder of `radius` about z (a round tank's wall): free
    /// space is the inside, `x² + y² < radius²`.
    TankWall {
        /// Radius of the free space, m.
        radius: f64,
    },
}

/// Checks one size of a shape: positive and finite.
fn positive(what: &str, name: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(bad_argument(format!("{what} {name}"), format!("expected a positive finite length in m, got {value}")))
    }
}

impl Shape {
    /// A ball of `radius` m.
    pub fn sphere(radius: f64) -> Result<Shape> {
        let s = Shape::Sphere { radius };
        s.validate("Shape::sphere")?;
        Ok(s)
    }

    /// A capsule of `radius` m around a core segment of `length` m along z (caps excluded).
    pub fn capsule(radius: f64, length: f64) -> Result<Shape> {
        let s = Shape::Capsule { radius, length };
        s.validate("Shape::capsule")?;
        Ok(s)
    }

    /// A solid cylinder of `radius` m and full `length` m along z.
    pub fn cylinder(radius: f64, length: f64) -> Result<Shape> {
        let s = Shape::Cylinder { radius, length };
        s.validate("Shape::cylinder")?;
        Ok(s)
    }

    /// A box of full side lengths `size` m.
    pub fn cuboid(size: [f64; 3]) -> Result<Shape> {
        let s = Shape::Cuboid { size: Vector3::from(size) };
        s.validate("Shape::cuboid")?;
        Ok(s)
    }

    /// The half-space `z <= 0` of its frame.
    pub fn half_space() -> Result<Shape> {
        Ok(Shape::HalfSpace)
    }

    /// The wall of a round tank: the solid outside the cylinder of `radius` m about z.
    pub fn tank_wall(radius: f64) -> Result<Shape> {
        let s = Shape::TankWall { radius };
        s.validate("Shape::tank_wall")?;
        Ok(s)
    }

    /// Checks the sizes (the fields are public, so a shape built by hand is checked again by every
    /// query); `what` names the shape in the error.
    pub fn validate(&self, what: &str) -> Result<()> {
        match *self {
            Shape::Sphere { radius } | Shape::TankWall { radius } => positive(what, "radius", radius).map(drop),
            Shape::Capsule { radius, length } | Shape::Cylinder { radius, length } => {
                positive(what, "radius", radius)?;
                positive(what, "length", length).map(drop)
            }
            Shape::Cuboid { size } => {
                for (k, axis) in ["size[0] (x)", "size[1] (y)", "size[2] (z)"].iter().enumerate() {
                    positive(what, axis, size[k])?;
                }
                Ok(())
            }
            Shape::HalfSpace => Ok(()),
        }
    }

    /// True for the shapes that extend to infinity (half-space, tank wall).
    pub fn is_unbounded(&self) -> bool {
        matches!(self, Shape::HalfSpace | Shape::TankWall { .. })
    }

    /// The radius of a ball about the shape frame's origin that holds the shape (m): `None` for the
    /// unbounded ones. What a broad phase bounds a distance with.
    pub fn bounding_radius(&self) -> Option<f64> {
        match *self {
            Shape::Sphere { radius } => Some(radius),
            Shape::Capsule { radius, length } => Some(radius + 0.5 * length),
            Shape::Cylinder { radius, length } => Some((radius * radius + 0.25 * length * length).sqrt()),
            Shape::Cuboid { size } => Some(0.5 * size.norm()),
            Shape::HalfSpace | Shape::TankWall { .. } => None,
        }
    }

    /// A capsule about the shape frame's origin that holds the shape: `(h, r)`, the segment from `−h`
    /// to `h` (shape frame, m) inflated by `r`. A cylinder is within the capsule of its own axis and
    /// radius, a box within the one along its longest side with the half-diagonal of the other two
    /// as radius. `None` for the unbounded shapes. A tighter broad phase than the ball for the long
    /// shapes of an arm's links.
    pub fn bounding_capsule(&self) -> Option<(Vector3<f64>, f64)> {
        match *self {
            Shape::Sphere { radius } => Some((Vector3::zeros(), radius)),
            Shape::Capsule { radius, length } | Shape::Cylinder { radius, length } => Some((Vector3::new(0.0, 0.0, 0.5 * length), radius)),
            Shape::Cuboid { size } => {
                let k = size.imax();
                let mut h = Vector3::zeros();
                h[k] = 0.5 * size[k];
                let (a, b) = (size[(k + 1) % 3], size[(k + 2) % 3]);
                Some((h, 0.5 * (a * a + b * b).sqrt()))
            }
            Shape::HalfSpace | Shape::TankWall { .. } => None,
        }
    }

    /// The shape's name, as in its constructor.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Sphere { .. } => "sphere",
            Shape::Capsule { .. } => "capsule",
            Shape::Cylinder { .. } => "cylinder",
            Shape::Cuboid { .. } => "box",
            Shape::HalfSpace => "half_space",
            Shape::TankWall { .. } => "tank_wall",
        }
    }

    /// Order of the pair dispatch: a pair is computed with the lower rank first.
    pub(crate) fn rank(&self) -> u8 {
        match self {
            Shape::Sphere { .. } => 0,
            Shape::Capsule { .. } => 1,
            Shape::Cylinder { .. } => 2,
            Shape::Cuboid { .. } => 3,
            Shape::HalfSpace => 4,
            Shape::TankWall { .. } => 5,
        }
    }

    /// A bounded shape as a convex core swept by a ball: `(core, radius)`. Spheres and capsules are
    /// a point and a segment inflated; boxes and cylinders are their own core with radius 0.
    pub(crate) fn core(&self) -> (Core, f64) {
        match *self {
            Shape::Sphere { radius } => (Core::Point, radius),
            Shape::Capsule { radius, length } => (Core::Segment { half: 0.5 * length }, radius),
            Shape::Cylinder { radius, length } => (Core::Cylinder { radius, half: 0.5 * length }, 0.0),
            Shape::Cuboid { size } => (Core::Cuboid { half: 0.5 * size }, 0.0),
            // Unbounded shapes have no core; the dispatcher never asks.
            Shape::HalfSpace | Shape::TankWall { .. } => (Core::Point, 0.0),
        }
    }
}

/// The convex core of a bounded shape, in the shape's frame.
#[derive(Debug, Clone, Copy)]
pub(crate) enum Core {
    /// The origin.
    Point,
    /// The segment from `-half` to `half` along z.
    Segment { half: f64 },
    /// A solid cylinder about z.
    Cylinder { radius: f64, half: f64 },
    /// A box of half side lengths `half`.
    Cuboid { half: Vector3<f64> },
}

impl Core {
    /// A point of the core farthest along `d` (the support function's maximiser), in the core's
    /// frame. Ties go to the `+` side, so that the answer is a vertex of a polytope.
    #[inline]
    pub(crate) fn support(&self, d: &Vector3<f64>) -> Vector3<f64> {
        let side = |x: f64, h: f64| if x >= 0.0 { h } else { -h };
        match *self {
            Core::Point => Vector3::zeros(),
            Core::Segment { half } => Vector3::new(0.0, 0.0, side(d.z, half)),
            Core::Cuboid { half } => Vector3::new(side(d.x, half.x), side(d.y, half.y), side(d.z, half.z)),
            Core::Cylinder { radius, half } => {
                // Not `hypot`: libm's is a fifth of the time of a whole distance query here, and
                // GJK's directions (differences of points within 10 km) cannot overflow the squares.
                let r = (d.x * d.x + d.y * d.y).sqrt();
                let z = side(d.z, half);
                if r > 0.0 {
                    Vector3::new(radius * d.x / r, radius * d.y / r, z)
                } else {
                    Vector3::new(0.0, 0.0, z)
                }
            }
        }
    }
}

/// Checks a pose: finite, and within [`MAX_POSE_DISTANCE`] of the origin.
pub(crate) fn check_pose(what: &'static str, pose: &IsometryMatrix3<f64>) -> Result<()> {
    let m = pose.rotation.matrix();
    let t = &pose.translation.vector;
    if let Some(i) = m.iter().chain(t.iter()).position(|v| !v.is_finite()) {
        let value = m.iter().chain(t.iter()).nth(i).copied().unwrap_or(f64::NAN);
        return Err(bad_argument(
            what,
            format!("expected a finite pose, got the value {value} (element {i} of rotation then translation)"),
        ));
    }
    let r = t.norm();
    if !(r <= MAX_POSE_DISTANCE) {
        return Err(bad_argument(
            what,
            format!("expected a pose within {MAX_POSE_DISTANCE} m of the origin, got one {r} m away (a length in mm?)"),
        ));
    }
    Ok(())
}
