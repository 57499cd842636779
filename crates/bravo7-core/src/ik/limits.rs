//! Joint-space geometry of the solver: joint limits taken modulo 2π, where a step must stop, the
//! weights that slow a joint nearing a limit, and distances with continuous joints modulo 2π.

use crate::model::Model;
use crate::model::{Joint, JointKind};

/// `v` moved into joint `j`'s range: continuous joints wrap to [−π, π); a revolute joint outside its
/// limits takes `v ± 2π` (the same pose) when that is within them; what is still outside is clamped.
/// Limits that span 2π or more thus cut no pose off: a joint stopped at one end of its range can
/// reach the poses just past it from the other end.
pub(super) fn into_limits(j: &Joint, v: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if j.continuous {
        return (v + PI).rem_euclid(TAU) - PI;
    }
    let (lo, hi) = (j.limits.lower, j.limits.upper);
    if (lo..=hi).contains(&v) {
        return v;
    }
    if j.kind != JointKind::Revolute {
        return v.clamp(lo, hi);
    }
    // The copy of `v` nearest the range (so that a step stopped at a limit's copy lands on the limit
    // whatever the rounding of the shift), clamped.
    let outside = |x: f64| (lo - x).max(x - hi).max(0.0);
    let mut best = v;
    for k in [1.0, -1.0, 2.0, -2.0] {
        let x = v + k * TAU;
        if outside(x) < outside(best) {
            best = x;
        }
    }
    best.clamp(lo, hi)
}

/// `v`, or for a revolute joint `v` plus a multiple of 2π, when that is within `j`'s limits.
fn shifted(j: &Joint, v: f64) -> Option<f64> {
    use std::f64::consts::TAU;
    let within = |x: f64| (j.limits.lower..=j.limits.upper).contains(&x);
    if within(v) {
        return Some(v);
    }
    if j.kind != JointKind::Revolute {
        return None;
    }
    [TAU, -TAU, 2.0 * TAU, -2.0 * TAU].into_iter().map(|s| v + s).find(|x| within(*x))
}

/// Where a step that takes joint `j` to `v` must stop, in `v`'s own branch (so that `stop − q` is
/// the motion the joint makes), or `None` when `v` is admissible as is or modulo 2π. A revolute joint
/// stops at whichever limit is nearer `v` around the circle: past the upper limit, a joint whose
/// range misses only a short arc of the circle is nearer its lower limit.
pub(super) fn limit_stop(j: &Joint, v: f64) -> Option<f64> {
    use std::f64::consts::TAU;
    let (lo, hi) = (j.limits.lower, j.limits.upper);
    if j.continuous || shifted(j, v).is_some() {
        return None;
    }
    if j.kind != JointKind::Revolute {
        return Some(v.clamp(lo, hi));
    }
    // Each limit's copy nearest `v`, and the nearer of the two.
    let lifted = |limit: f64| limit + TAU * ((v - limit) / TAU).round();
    let (a, b) = (lifted(lo), lifted(hi));
    Some(if (a - v).abs() < (b - v).abs() { a } else { b })
}

/// `1 / w` of the weighted least-norm step for joint `j` at `q`, whose last step was `last`:
/// `w = 1 + |∂H/∂q|` with `H = r² / (4 (hi − q)(q − lo))` (r the range) when the last step went
/// towards the nearer limit, else 1. Limits that a revolute joint's range takes modulo 2π
/// (a range of nearly 2π or more) cut nothing and weigh nothing.
pub(super) fn limit_inverse_weight(j: &Joint, q: f64, last: f64) -> f64 {
    let (lo, hi) = (j.limits.lower, j.limits.upper);
    let r = hi - lo;
    if !r.is_finite() || (j.kind == JointKind::Revolute && r >= std::f64::consts::TAU - 0.2) {
        return 1.0;
    }
    let toward = 2.0 * q - hi - lo;
    if toward * last <= 0.0 {
        return 1.0;
    }
    let (a, b) = ((hi - q).max(1e-9), (q - lo).max(1e-9));
    1.0 / (1.0 + (r * r * toward / (4.0 * a * a * b * b)).abs())
}

/// Difference of joint values `a` and `b` of joint `joint`, rad or m; continuous joints modulo 2π.
pub(super) fn joint_difference(joint: &crate::model::Joint, a: f64, b: f64) -> f64 {
    use std::f64::consts::TAU;
    let d = (a - b).abs();
    if joint.continuous {
        let d = d.rem_euclid(TAU);
        d.min(TAU - d)
    } else {
        d
    }
}

/// Euclidean distance between configurations, continuous joints compared modulo 2π.
pub(super) fn joint_distance(model: &Model, a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).zip(model.joints()).map(|((x, y), j)| joint_difference(j, *x, *y).powi(2)).sum::<f64>().sqrt()
}
