//! The six shipped models of the Reach family (four of the Bravo 7, the Bravo 5, the Alpha 5), each
//! built from its document's tables with every conversion made here, once: mm → m, kg·mm² → kg·m²,
//! litres → m³, SolidWorks products of inertia → standard tensor signs, tensors about a link frame's
//! origin → about the COM. One file per source: `thesis_2021` (the thesis), `kd_2020` (the 2020
//! document), `kd_2022` (V2.0, 2022: the MK2 arms), `alpha_2022` (Alpha V7), `integration_manual`
//! (the speed and effort limits), `urdf_collision` (the manufacturer's URDFs' collision primitives,
//! one table per URDF); this file holds the rules they share and [`by_name`].
//!
//! | preset | source | purpose |
//! |---|---|---|
//! | [`thesis`] | thesis Table 6.2 and Appendix D | reproduce the thesis's numbers exactly |
//! | [`bravo7`] | Blueprint Lab, *Reach Bravo Kinematics and Dynamics*, Aug 2020 | physically faithful MK1 |
//! | [`bravo7_mk2`] | Blueprint Lab, *Reach Bravo MKII Kinematic and Dynamic Properties* V2.0, Nov 2022 | physically faithful MK2 |
//! | [`bravo7_mk2_ft`] | the same document, its force-torque-sensor tables (Tables 3 and 5, the 60 mm offset) | the MK2 with the wrist force-torque sensor |
//! | [`bravo5_mk2`] | the same document, §2 (Tables 7–12) | the four-joint Bravo 5 MK2 |
//! | [`alpha5`] | Blueprint Lab, *Reach Alpha MKII Kinematic and Dynamic Properties* V7, Aug 2022 | the four-joint Alpha 5 |
//!
//! # Inertial frames (the manufacturer's documents, V2.0 §1.2 and §2.2, Alpha V7 §2)
//! Body 0 is the fixed base. Body `k` (k = 1..6) is moved by the `k`-th joint and its data are given
//! in the frame at the origin of the DH frame where that joint turns, *after* the joint's rotation
//! (`θ` including its offset) and before the row's `d`, `a`, `α`. That is, in link-frame terms,
//! `link_k ← body_k = (Tz(d) Tx(a) Rx(α))⁻¹` of row `k`. This reading puts every COM and centre of
//! buoyancy inside its link (the upper arm's COM 117 mm / 176 mm along the arm, the base column's
//! COM along `d`), which the other readings do not. Body 7 (the closed jaws) is rigid on the last
//! joint, at the origin of the last link frame; the 2020 table gives it in the axes of the tool row
//! (after its `θ = −π/2`), the 2022 table in the link frame itself — the choice each table's own tensor
//! supports (its axis of least inertia lies along the jaws; `tests/presets.rs` checks it). The Bravo 5
//! follows the same rule with four joints (V2.0 §2.2: bodies 1..4 on joints 1..4, body 5 the jaws at
//! the last link frame). The Alpha 5 has no base row and no separate jaw body: its body 0 is in DH
//! frame {0} turned by `Rz(π)` (the frame body 1 has at `θ0 = 0`), bodies 1..4 follow the rule, and
//! body 4 includes the closed jaws (Alpha V7 §2).
//!
//! # Inertia tensors
//! The 2020 table lists one tensor per body; its magnitudes are those of V2.0's *ILink* (about the
//! frame origin, not the COM) and its products use the SolidWorks sign, as V2.0 states for its own
//! tables. Read that way all eight 2020 tensors become physical COM tensors; read with standard
//! signs, five of them are not positive definite (tested). For V2.0 the ICOM column is used, and the
//! ILink column serves as a consistency check.

use std::f64::consts::{FRAC_PI_2, PI};

use nalgebra::{IsometryMatrix3, Matrix3, Vector3};

use super::dh::{rot_z, standard_transform, DhConvention, DhRow, DhTable};
use super::inertia::{tensor_from_solidworks, Inertia};
use super::{Actuator, Hydrodynamics, JointFriction};
use super::{Body, EncoderMap, JointLimits, Model};
use crate::error::Result;

mod alpha_2022;
mod integration_manual;
mod kd_2020;
mod kd_2022;
mod thesis_2021;
mod urdf_collision;

pub use alpha_2022::*;
pub use integration_manual::*;
pub use kd_2020::*;
pub use kd_2022::*;
pub use thesis_2021::*;

const MM: f64 = 1e-3;
const KG_MM2: f64 = 1e-6;
const LITRE: f64 = 1e-3;

/// One row of a document's inertial table, in the document's units (kg, mm, kg·mm², L, mm).
#[derive(Debug, Clone, Copy)]
pub struct DocumentBody {
    /// Mass, kg.
    pub mass: f64,
    /// COM, mm, in the body's document frame.
    pub com_mm: [f64; 3],
    /// Inertia tensor, kg·mm², row-major, as printed (SolidWorks product signs for the manufacturer).
    pub inertia_kg_mm2: [f64; 9],
    /// Displaced volume, litres.
    pub volume_l: f64,
    /// Centre of buoyancy, mm, same frame.
    pub cob_mm: [f64; 3],
}

fn mat(m: &[f64; 9], scale: f64) -> Matrix3<f64> {
    Matrix3::from_row_slice(m) * scale
}
fn vec_mm(v: &[f64; 3]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2]) * MM
}

/// Joint names of the manufacturer's arm (the Reach protocol's device letters), base to wrist.
pub const BRAVO_JOINT_NAMES: [&str; 6] = ["axis_g", "axis_f", "axis_e", "axis_d", "axis_c", "axis_b"];

fn owned(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

/// `link_k ← body_k` for the manufacturer's bodies 1..6: undo the row's `Tz(d) Tx(a) Rx(α)`.
fn body_in_link_frame(row: &DhRow) -> IsometryMatrix3<f64> {
    standard_transform(row.d, 0.0, row.a, row.alpha).inverse()
}

/// A manufacturer's body in its link frame. `segment` (body frame, m): the link's extent from the body
/// frame's origin, along which its hydrodynamic cylinder lies (see `model::body`).
fn manufacturer_body(
    name: String,
    joint: Option<usize>,
    doc: &DocumentBody,
    inertia_about_origin: bool,
    link_from_body: &IsometryMatrix3<f64>,
    segment: Option<Vector3<f64>>,
) -> Body {
    let tensor = tensor_from_solidworks(&mat(&doc.inertia_kg_mm2, KG_MM2));
    let com = vec_mm(&doc.com_mm);
    let in_body =
        if inertia_about_origin { Inertia::from_origin_tensor(doc.mass, com, tensor) } else { Inertia::new(doc.mass, com, tensor) };
    let volume = doc.volume_l * LITRE;
    let cob = vec_mm(&doc.cob_mm);
    // A cylinder along the link's segment, centred at the centre of buoyancy, with the radius its
    // displaced volume implies.
    let hydrodynamics = segment.map(|seg| {
        let length = seg.norm();
        let radius = (volume / (std::f64::consts::PI * length)).sqrt();
        Hydrodynamics::cylinder(cob, seg / length, length, radius).expressed_in(link_from_body)
    });
    Body {
        name,
        joint,
        inertia: in_body.expressed_in(link_from_body),
        volume,
        center_of_buoyancy: (link_from_body * nalgebra::Point3::from(cob)).coords,
        hydrodynamics,
    }
}

/// Length of the closed jaws (the tool row's `a`), m.
const JAW_LENGTH: f64 = 120.0 * MM;

/// The closed jaws of a Bravo, rigid on the last joint: their table row, `last link ← jaw data
/// frame`, and the direction the jaws run in the jaw data frame.
struct Jaws<'a> {
    doc: &'a DocumentBody,
    link_from_jaws: IsometryMatrix3<f64>,
    axis: Vector3<f64>,
}

/// A manufacturer's arm: `links[0]` the fixed base (in `base_from_body0`), `links[k]` (k = 1..n) the
/// body of the `k`-th moving row (the module docs' rule), then the jaws if they are a body of their own.
#[allow(clippy::too_many_arguments)]
fn manufacturer_model(
    table: DhTable,
    links: &[DocumentBody],
    about_origin: bool,
    base_from_body0: IsometryMatrix3<f64>,
    jaws: Option<Jaws<'_>>,
    encoder: EncoderMap,
    friction: Option<Vec<JointFriction>>,
    actuators: &[Actuator],
) -> Result<Model> {
    let moving: Vec<DhRow> = table.rows.iter().copied().filter(|r| r.kind != super::dh::RowKind::Fixed).collect();
    debug_assert_eq!(links.len(), moving.len() + 1, "one document body per moving row, plus the base");
    let mut b = table.builder()?.encoder(encoder);
    if let Some(f) = friction {
        b = b.friction(f);
    }
    // The fixed base never moves: it needs no drag or added mass.
    b = b.body(manufacturer_body("link 0 (base)".into(), None, &links[0], about_origin, &base_from_body0, None));
    for (k, row) in moving.iter().enumerate() {
        let segment = Vector3::new(row.a, 0.0, row.d); // Tz(d) Tx(a) in the body frame (after Rz(θ))
        b = b.body(manufacturer_body(
            format!("link {}", k + 1),
            Some(k),
            &links[k + 1],
            about_origin,
            &body_in_link_frame(row),
            Some(segment),
        ));
    }
    if let Some(j) = jaws {
        b = b.body(manufacturer_body(
            format!("link {} (jaws, closed)", moving.len() + 1),
            Some(moving.len() - 1),
            j.doc,
            about_origin,
            &j.link_from_jaws,
            Some(j.axis * JAW_LENGTH),
        ));
    }
    b.build()?.with_actuators(Some(actuators.to_vec()))
}

/// The identity encoder map of `n` joints: the arm's readings are the table's `q` (the MK2 and Alpha
/// URDFs, checked in `tests/presets.rs`).
fn identity_encoder(n: usize) -> EncoderMap {
    EncoderMap { sign: vec![1.0; n], offset: vec![0.0; n] }
}

/// A preset by name, one of [`PRESET_NAMES`].
pub fn by_name(name: &str) -> Option<Result<Model>> {
    match name {
        "thesis" => Some(thesis()),
        "bravo7" => Some(bravo7()),
        "bravo7_mk2" => Some(bravo7_mk2()),
        "bravo7_mk2_ft" => Some(bravo7_mk2_ft()),
        "bravo5_mk2" => Some(bravo5_mk2()),
        "alpha5" => Some(alpha5()),
        _ => None,
    }
}

/// The names [`by_name`] accepts.
pub const PRESET_NAMES: [&str; 6] = ["thesis", "bravo7", "bravo7_mk2", "bravo7_mk2_ft", "bravo5_mk2", "alpha5"];
