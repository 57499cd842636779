//! What the Reach Bravo's integration manual gives: the joints' speed and effort limits, shared by
//! every Bravo 7 preset (the documents of inertia give none).

use super::*;

/// Joint speed limit of every Bravo 7 joint: the integration manual's 45 deg/s, the low end of its
/// "45 – 80 deg/s (24 – 48 V)", which holds at every supply voltage.
pub const BRAVO_VELOCITY_LIMIT: f64 = 45.0 * PI / 180.0;

/// Effort limits, N·m: the manual's "base joint torque 110 N·m" for the two large actuators
/// (joints 1–2, actuator type 1 of V2.0 Table 6) and "wrist torque 20 N·m" for joints 3–6. The
/// manual gives no other figure; the elbow's real limit may be higher.
pub const BRAVO_EFFORT_LIMITS: [f64; 6] = [110.0, 110.0, 20.0, 20.0, 20.0, 20.0];

pub(super) fn limits(lower: f64, upper: f64, effort: f64) -> JointLimits {
    JointLimits { lower, upper, velocity: BRAVO_VELOCITY_LIMIT, effort }
}
