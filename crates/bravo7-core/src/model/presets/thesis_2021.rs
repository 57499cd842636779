//! The thesis's model of the Bravo 7 (its Table 6.2 and Appendix D), reproduced as the thesis uses it.

use super::integration_manual::limits;
use super::*;

/// The thesis's model: Table 6.2 (standard DH, no offsets, no tool row; the tool frame is DH frame 6)
/// and the six bodies of Appendix D.
///
/// Reproduced as the thesis uses them, including its departures from the manufacturer's document
/// (see `docs/models.md`): bodies 0..5 of the 2020 table on joints 1..6 (the fixed base moving with
/// joint 1, bodies 6 and 7 left out); each tensor taken as about the COM with standard product signs;
/// Appendix D's COM z = −57 mm for its second body (the table says +57); each body in DH frame `i`.
/// Converted to SI (the thesis works in mm). No buoyancy data (volumes 0). Joint limits are not in the
/// thesis: ±π on every joint, so that all of its poses are admissible; speed and effort limits are the
/// manual's, as for [`bravo7`].
pub fn thesis() -> Result<Model> {
    let rows = vec![
        DhRow::revolute(0.1074, 0.0, 0.046, FRAC_PI_2),
        DhRow::revolute(0.0, 0.0, 0.2936, 0.0),
        DhRow::revolute(0.0, 0.0, 0.0408, -FRAC_PI_2),
        DhRow::revolute(-0.160, 0.0, 0.0408, -FRAC_PI_2),
        DhRow::revolute(0.0, 0.0, 0.0408, -FRAC_PI_2),
        DhRow::revolute(-0.2235, 0.0, 0.0, FRAC_PI_2),
    ];
    let mut table = DhTable::new("thesis", DhConvention::Standard, rows);
    table.joint_names = Some((1..=6).map(|i| format!("q{i}")).collect());
    table.limits = Some((0..6).map(|i| limits(-PI, PI, BRAVO_EFFORT_LIMITS[i])).collect());
    let mut b = table.builder()?;
    for (i, doc) in KD_2020_BODIES[..6].iter().enumerate() {
        let mut com = doc.com_mm;
        if i == 1 {
            com[2] = -57.0; // Appendix D line 74: rci{2} = [17; -7; -57]
        }
        b = b.body(Body {
            name: format!("thesis link {}", i + 1),
            joint: Some(i),
            inertia: Inertia::new(doc.mass, vec_mm(&com), mat(&doc.inertia_kg_mm2, KG_MM2)),
            volume: 0.0,
            center_of_buoyancy: Vector3::zeros(),
            hydrodynamics: None,
        });
    }
    // The thesis models the same arm: its actuators are the Bravo 7's.
    b.build()?.with_actuators(Some(BRAVO7_ACTUATORS.to_vec()))?.with_collision_geometry(urdf_collision::bravo7_geometry()?)
}
