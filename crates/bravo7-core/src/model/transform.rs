//! Rigid transforms as they enter the library (from a user, a file or a pickle): one check for all.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3};

use super::MAX_MAGNITUDE;

/// Largest `|RᵀR − I|` accepted for a rotation: documents and files round their numbers, so exact
/// orthonormality cannot be asked for; 1e-9 still keeps every result to ~1e-9 relative.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-9;

/// The largest translation of a segment of a model (joint placements, link and tool offsets), m: no
/// arm is a kilometre long, and absurd lengths (a tampered file) would overflow the dynamics.
pub const MAX_TRANSLATION: f64 = 1e3;

/// The largest translation of a model's base in the world, m: room for a site or UTM world frame.
pub const MAX_BASE_TRANSLATION: f64 = 1e7;

/// Checks that `t` is a rigid transform whose translation stays within `limit` (m per coordinate;
/// `limit_name` names the bound in the message), or says what is wrong: "expected a rigid
/// transform, got one whose ...".
pub fn check(t: &IsometryMatrix3<f64>, limit: f64, limit_name: &str) -> Result<(), String> {
    let far = || {
        t.translation.vector.iter().find(|x| !(x.abs() <= limit)).map(|x| format!("translation {x} m is beyond {limit:e} m ({limit_name})"))
    };
    match rigid_transform_problem(t).or_else(far) {
        None => Ok(()),
        Some(problem) => Err(format!("expected a rigid transform, got one whose {problem}")),
    }
}

/// [`check`] for a pose the tool is sent to (IK targets, line goals): a far one is unreachable
/// (reported as not converged), not invalid; only one so far that its error cannot be computed in
/// floating point ([`MAX_MAGNITUDE`] m) is refused.
pub fn check_tool_target(t: &IsometryMatrix3<f64>) -> Result<(), String> {
    check(t, MAX_MAGNITUDE, "MAX_MAGNITUDE")
}

/// What is wrong with `t` as a rigid transform (non-finite entries, a rotation that is not
/// orthonormal and right-handed), or `None` when it is one.
fn rigid_transform_problem(t: &IsometryMatrix3<f64>) -> Option<String> {
    let r = t.rotation.matrix();
    if !(r.iter().all(|v| v.is_finite()) && t.translation.vector.iter().all(|v| v.is_finite())) {
        return Some(format!("entries are not all finite: {}", t.to_homogeneous()));
    }
    let err = (r.transpose() * r - Matrix3::identity()).amax();
    if err > ORTHONORMAL_TOLERANCE || r.determinant() < 0.0 {
        return Some(format!(
            "rotation is not orthonormal and right-handed: |RᵀR − I| = {err:.1e} (at most {ORTHONORMAL_TOLERANCE:e}), det R = {:.3}",
            r.determinant()
        ));
    }
    None
}

/// A rigid transform from a row-major 4 × 4 homogeneous matrix (16 values), or what is wrong with it
/// ("expected a rigid transform, got one whose ..."). Its translation is not bounded here: the model
/// or the call it enters bounds it.
pub fn from_row_major(m: &[f64]) -> Result<IsometryMatrix3<f64>, String> {
    let problem = |p: String| format!("expected a rigid transform, got one whose {p}");
    if m.len() != 16 {
        return Err(problem(format!("size is {} values, not 16 (4 × 4)", m.len())));
    }
    if let Some(i) = m.iter().position(|v| !v.is_finite()) {
        return Err(problem(format!("element [{}, {}] is {}, not a finite number", i / 4, i % 4, m[i])));
    }
    if m[12..16] != [0.0, 0.0, 0.0, 1.0] {
        return Err(problem(format!("last row is {:?}, not [0, 0, 0, 1]", &m[12..16])));
    }
    let rot = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let t = IsometryMatrix3::from_parts(Translation3::new(m[3], m[7], m[11]), Rotation3::from_matrix_unchecked(rot));
    check(&t, f64::INFINITY, "none").map(|()| t)
}
