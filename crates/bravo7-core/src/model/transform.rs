//! Rigid transforms as they enter the library (from a user, a file or a pickle): one check for all.

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3};

/// Largest `|RᵀR − I|` accepted for a rotation: documents and files round their numbers, so exact
/// orthonormality cannot be asked for; 1e-9 still keeps every result to ~1e-9 relative.
pub const ORTHONORMAL_TOLERANCE: f64 = 1e-9;

/// The largest translation of a segment of a model (joint placements, link and tool offsets), m: no
/// arm is a kilometre long, and absurd lengths (a tampered file) would overflow the dynamics.
pub const MAX_TRANSLATION: f64 = 1e3;

/// The largest translation of a model's base in the world, m: room for a site or UTM world frame.
pub const MAX_BASE_TRANSLATION: f64 = 1e7;

/// What is wrong with `t`'s translation against `limit` (m, per coordinate), or `None`; the text
/// reads after "expected a rigid transform, got one whose ...", as [`rigid_transform_problem`]'s.
pub fn translation_problem(t: &IsometryMatrix3<f64>, limit: f64, name: &str) -> Option<String> {
    t.translation.vector.iter().find(|x| !(x.abs() <= limit)).map(|x| format!("translation {x} m is beyond {limit:e} m ({name})"))
}

/// What is wrong with `t` as a rigid transform (non-finite entries, a rotation that is not
/// orthonormal and right-handed), or `None` when it is one. The text reads after "expected a rigid
/// transform, got one whose ...".
pub fn rigid_transform_problem(t: &IsometryMatrix3<f64>) -> Option<String> {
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
/// (read as for [`rigid_transform_problem`]).
pub fn from_row_major(m: &[f64]) -> Result<IsometryMatrix3<f64>, String> {
    if m.len() != 16 {
        return Err(format!("size is {} values, not 16 (4 × 4)", m.len()));
    }
    if let Some(i) = m.iter().position(|v| !v.is_finite()) {
        return Err(format!("element [{}, {}] is {}, not a finite number", i / 4, i % 4, m[i]));
    }
    if m[12..16] != [0.0, 0.0, 0.0, 1.0] {
        return Err(format!("last row is {:?}, not [0, 0, 0, 1]", &m[12..16]));
    }
    let rot = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let t = IsometryMatrix3::from_parts(Translation3::new(m[3], m[7], m[11]), Rotation3::from_matrix_unchecked(rot));
    match rigid_transform_problem(&t) {
        None => Ok(t),
        Some(problem) => Err(problem),
    }
}
