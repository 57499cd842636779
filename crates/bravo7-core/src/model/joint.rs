//! Joints: how each moves, its limits, and the description a builder takes.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The most joints a model may have. Workspaces grow with the square of the dof (mass matrices) and
/// every serial arm of this field has fewer than a dozen joints: a larger chain is a malformed input,
/// refused before anything is sized for it.
pub const MAX_DOF: usize = 64;

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rotation about the joint axis; `q` in rad.
    Revolute,
    /// Translation along the joint axis; `q` in m.
    Prismatic,
}

/// Limits of one joint, SI: position rad or m, velocity rad/s or m/s, effort N·m or N.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lowest position (`-inf` for none).
    pub lower: f64,
    /// Highest position (`+inf` for none).
    pub upper: f64,
    /// Largest speed magnitude (`+inf` for none).
    pub velocity: f64,
    /// Largest torque or force magnitude (`+inf` for none).
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub const NONE: JointLimits =
        JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: f64::INFINITY, effort: f64::INFINITY };

    /// The interval random configurations are drawn from: the position limits, with −π / +π where a
    /// limit is infinite.
    pub fn sampling_range(&self) -> (f64, f64) {
        let lo = if self.lower.is_finite() { self.lower } else { -std::f64::consts::PI };
        let hi = if self.upper.is_finite() { self.upper } else { std::f64::consts::PI };
        (lo, hi)
    }

    /// The middle of the position limits, or 0 where a limit is infinite.
    pub fn mid(&self) -> f64 {
        if self.lower.is_finite() && self.upper.is_finite() {
            0.5 * (self.lower + self.upper)
        } else {
            0.0
        }
    }
}

/// A joint of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Unique name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// True when the joint turns without end stops (URDF `continuous`): positions wrap. Every
    /// revolute joint without position limits (both infinite) is continuous, whatever built it
    /// ([`Joint::turns_without_end`]; the builder and `Model::validated` set it).
    pub continuous: bool,
    /// Position, velocity and effort limits.
    pub limits: JointLimits,
}

impl Joint {
    /// Whether a joint of this kind and these limits turns without end stops: revolute, with both
    /// position limits infinite.
    pub fn turns_without_end(kind: JointKind, limits: &JointLimits) -> bool {
        kind == JointKind::Revolute && limits.lower == f64::NEG_INFINITY && limits.upper == f64::INFINITY
    }
}

/// Description of a moving joint given to the [`ModelBuilder`](super::ModelBuilder).
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// Unique name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Axis of motion in the frame where the joint sits (need not be unit; must be non-zero).
    pub axis: Vector3<f64>,
    /// Continuous (wrapping) joint.
    pub continuous: bool,
    /// Limits.
    pub limits: JointLimits,
}
