//! Blueprint Lab, *Reach Bravo Kinematics and Dynamics* (Aug 2020): its DH table, its eight bodies
//! and buoyancy table, and the MK1 Bravo 7 built from them.

use super::integration_manual::limits;
use super::*;

/// 2020 document, Table 2 (mass, COM, tensor about the frame origin) and Table 3 (buoyancy).
pub const KD_2020_BODIES: [DocumentBody; 8] = [
    DocumentBody {
        mass: 1.25,
        com_mm: [-18.0, -4.0, -1.0],
        inertia_kg_mm2: [2108.0, 182.0, -15.0, 182.0, 2573.0, -21.0, -15.0, -21.0, 3483.0],
        volume_l: 0.72,
        cob_mm: [-18.0, -3.0, -3.0],
    },
    DocumentBody {
        mass: 1.55,
        com_mm: [17.0, -7.0, 57.0],
        inertia_kg_mm2: [11442.0, -484.0, 3405.0, -484.0, 12980.0, -1265.0, 3405.0, -1265.0, 3202.0],
        volume_l: 0.60,
        cob_mm: [27.0, -11.0, 92.0],
    },
    DocumentBody {
        mass: 1.98,
        com_mm: [117.0, 15.0, 6.0],
        inertia_kg_mm2: [3960.0, 4200.0, 3204.0, 4200.0, 69099.0, -24.0, 3204.0, -24.0, 70450.0],
        volume_l: 1.94,
        cob_mm: [145.0, 35.0, -1.0],
    },
    DocumentBody {
        mass: 1.14,
        com_mm: [22.0, -29.0, 1.0],
        inertia_kg_mm2: [3213.0, -1548.0, -31.0, -1548.0, 2327.0, 6.0, -31.0, 6.0, 4340.0],
        volume_l: 0.47,
        cob_mm: [33.0, -43.0, -7.0],
    },
    DocumentBody {
        mass: 1.14,
        com_mm: [18.0, 6.0, -117.0],
        inertia_kg_mm2: [21232.0, 330.0, -3738.0, 330.0, 22252.0, -1278.0, -3738.0, -1278.0, 2054.0],
        volume_l: 0.51,
        cob_mm: [20.0, 12.0, -140.0],
    },
    DocumentBody {
        mass: 1.03,
        com_mm: [20.0, -24.0, 1.0],
        inertia_kg_mm2: [2430.0, -1144.0, -40.0, -1144.0, 2026.0, 11.0, -40.0, 11.0, 3330.0],
        volume_l: 0.43,
        cob_mm: [33.0, -38.0, -8.0],
    },
    DocumentBody {
        mass: 1.04,
        com_mm: [0.0, 0.0, -128.0],
        inertia_kg_mm2: [22359.0, 1.0, -19.0, 1.0, 22363.0, 15.0, -19.0, 15.0, 936.0],
        volume_l: 0.48,
        cob_mm: [0.0, 0.0, -152.0],
    },
    DocumentBody {
        mass: 0.47,
        com_mm: [28.0, -1.0, 0.0],
        inertia_kg_mm2: [244.0, -12.0, 0.0, -12.0, 1130.0, 1.0, 0.0, 1.0, 1178.0],
        volume_l: 0.16,
        cob_mm: [28.0, 1.0, 0.0],
    },
];

/// `atan(5.2 / 293.55)`, the 2020 table's elbow angle θa.
pub fn theta_a_2020() -> f64 {
    (5.2f64 / 293.55).atan()
}

/// The 2020 DH table (rows 0..5 moving, row 6 the fixed 120 mm tool row to the jaw tip), SI.
pub fn kd_2020_table() -> DhTable {
    let ta = theta_a_2020();
    let rows = vec![
        DhRow::revolute(107.4 * MM, PI, 46.0 * MM, FRAC_PI_2),
        DhRow::revolute(0.0, -FRAC_PI_2 + ta, 293.6 * MM, 0.0),
        DhRow::revolute(0.0, -FRAC_PI_2 - ta, 40.8 * MM, -FRAC_PI_2),
        DhRow::revolute(-160.0 * MM, 0.0, 40.8 * MM, -FRAC_PI_2),
        DhRow::revolute(0.0, 0.0, 40.8 * MM, -FRAC_PI_2),
        DhRow::revolute(-223.5 * MM, 0.0, 0.0, FRAC_PI_2),
        DhRow::fixed(0.0, -FRAC_PI_2, 120.0 * MM, 0.0),
    ];
    let mut t = DhTable::new("bravo7", DhConvention::Standard, rows);
    t.joint_names = Some(owned(&BRAVO_JOINT_NAMES));
    // Position limits: the MK1 URDF's (g ∈ [0, 6.3], f, e, c ∈ [0, 3.2], d ∈ [0, 6.2], b continuous)
    // mapped through the encoder map below (q1 = −g, q4 = d − π).
    t.limits = Some(vec![
        limits(-6.3, 0.0, BRAVO_EFFORT_LIMITS[0]),
        limits(0.0, 3.2, BRAVO_EFFORT_LIMITS[1]),
        limits(0.0, 3.2, BRAVO_EFFORT_LIMITS[2]),
        limits(-PI, 6.2 - PI, BRAVO_EFFORT_LIMITS[3]),
        limits(0.0, 3.2, BRAVO_EFFORT_LIMITS[4]),
        limits(f64::NEG_INFINITY, f64::INFINITY, BRAVO_EFFORT_LIMITS[5]),
    ]);
    t
}

/// The Reach Bravo 7 (MK1) from the manufacturer's 2020 document: its DH table with offsets and the
/// 120 mm tool row to the jaw tip; its eight bodies (base fixed, bodies 1..6 on joints 1..6, the
/// closed jaws rigid on joint 6) placed as the module docs explain; its buoyancy table. Limits: see
/// [`kd_2020_table`]. Encoder map (checked against the MK1 URDF): `q = (−g, f, e, d − π, c, b)`.
pub fn bravo7() -> Result<Model> {
    let encoder = EncoderMap { sign: vec![-1.0, 1.0, 1.0, 1.0, 1.0, 1.0], offset: vec![0.0, 0.0, 0.0, -PI, 0.0, 0.0] };
    // Body 0 is in frame {0}; the jaws in the axes of the tool row (after its θ = −π/2), along their x.
    let jaws = Jaws { doc: &KD_2020_BODIES[7], link_from_jaws: rot_z(-FRAC_PI_2), axis: Vector3::x() };
    manufacturer_model(
        kd_2020_table(),
        &KD_2020_BODIES[..7],
        true,
        IsometryMatrix3::identity(),
        Some(jaws),
        encoder,
        None,
        &BRAVO7_ACTUATORS,
    )?
    .with_collision_geometry(urdf_collision::bravo7_geometry()?)
}
