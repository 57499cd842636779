//! Blueprint Lab, *Reach Bravo MKII Kinematic and Dynamic Properties* V2.0 (Nov 2022): the Bravo 7
//! MK2 (§1), its force-torque-sensor variant, the Bravo 5 MK2 (§2), and their actuator tables.

use super::integration_manual::limits;
use super::*;

/// V2.0 document, Table 2 (mass, COM, ICOM) and Table 4 (buoyancy).
pub const KD_2022_BODIES: [DocumentBody; 8] = [
    DocumentBody {
        mass: 1.85,
        com_mm: [-15.0, 1.0, -2.0],
        inertia_kg_mm2: [2528.0, -20.0, 23.0, -20.0, 2593.0, 7.0, 23.0, 7.0, 3312.0],
        volume_l: 0.81,
        cob_mm: [-16.0, 1.0, -1.0],
    },
    DocumentBody {
        mass: 1.62,
        com_mm: [31.0, 10.0, -98.0],
        inertia_kg_mm2: [3179.0, 233.0, -1024.0, 233.0, 4209.0, -344.0, -1024.0, -344.0, 2387.0],
        volume_l: 0.74,
        cob_mm: [27.0, 9.0, -101.0],
    },
    DocumentBody {
        mass: 2.12,
        com_mm: [176.0, 22.0, 4.0],
        inertia_kg_mm2: [3420.0, -1868.0, 3150.0, -1868.0, 35166.0, -79.0, 3150.0, -79.0, 35981.0],
        volume_l: 1.96,
        cob_mm: [157.0, 39.0, 0.0],
    },
    DocumentBody {
        mass: 1.33,
        com_mm: [34.0, -46.0, -3.0],
        inertia_kg_mm2: [1809.0, -398.0, 156.0, -398.0, 1557.0, -197.0, 156.0, -197.0, 2024.0],
        volume_l: 0.44,
        cob_mm: [38.0, -48.0, -6.0],
    },
    DocumentBody {
        mass: 1.33,
        com_mm: [28.0, 12.0, -145.0],
        inertia_kg_mm2: [1983.0, 180.0, -641.0, 180.0, 2676.0, -264.0, -641.0, -264.0, 1526.0],
        volume_l: 0.59,
        cob_mm: [23.0, 9.0, -146.0],
    },
    DocumentBody {
        mass: 0.97,
        com_mm: [31.0, -39.0, -6.0],
        inertia_kg_mm2: [1272.0, -346.0, 116.0, -346.0, 1205.0, -189.0, 116.0, -189.0, 1511.0],
        volume_l: 0.39,
        cob_mm: [36.0, -42.0, -9.0],
    },
    DocumentBody {
        mass: 1.09,
        com_mm: [0.0, 0.0, -127.0],
        inertia_kg_mm2: [1977.0, 0.0, -15.0, 0.0, 1986.0, 1.0, -15.0, 1.0, 1035.0],
        volume_l: 0.53,
        cob_mm: [0.0, 0.0, -145.0],
    },
    DocumentBody {
        mass: 0.64,
        com_mm: [1.0, 1.0, 0.0],
        inertia_kg_mm2: [2237.0, -18.0, 0.0, -18.0, 309.0, 1.0, 0.0, 1.0, 2258.0],
        volume_l: 0.16,
        cob_mm: [1.0, -27.0, 0.0],
    },
];

/// V2.0 document, Table 2, ILink column (tensor about the frame origin, SolidWorks signs), kg·mm².
/// Not used to build the model: a consistency check of the ICOM column.
pub const KD_2022_ILINK_KG_MM2: [[f64; 9]; 8] = [
    [2535.0, -53.0, 65.0, -53.0, 2980.0, 4.0, 65.0, 4.0, 3697.0],
    [18856.0, 771.0, -5936.0, 771.0, 21257.0, -2039.0, -5936.0, -2039.0, 4130.0],
    [4439.0, 6169.0, 4586.0, 6169.0, 100570.0, 98.0, 4586.0, 98.0, 102343.0],
    [4660.0, -2512.0, 21.0, -2512.0, 3143.0, -15.0, 21.0, -15.0, 6438.0],
    [29892.0, 624.0, -6084.0, 624.0, 31470.0, -2526.0, -6084.0, -2526.0, 2780.0],
    [2761.0, -1534.0, -53.0, -1534.0, 2204.0, 20.0, -53.0, 20.0, 3938.0],
    [19498.0, -1.0, -35.0, -1.0, 19506.0, 14.0, -35.0, 14.0, 1035.0],
    [2238.0, -18.0, 0.0, -18.0, 309.0, 1.0, 0.0, 1.0, 2259.0],
];

/// Joint-side friction of each MK2 joint from V2.0 Table 6 (see `model::environment` for the
/// conversion): Coulomb 120 × 79 N·mm, viscous 120² × 1.43 N·mm·s/rad, smooth sign over 0.01 rad/s.
pub const BRAVO_MK2_FRICTION: JointFriction =
    JointFriction { coulomb: 120.0 * 79.0 * 1e-3, viscous: 120.0 * 120.0 * 1.43 * 1e-3, smoothing_velocity: 0.01 };

/// `atan(5.2 / 290.77)`, the 2022 table's elbow angle θs.
pub fn theta_s_2022() -> f64 {
    (5.2f64 / 290.77).atan()
}

/// The 2022 (V2.0) DH table: fixed base row 0, joint rows 1..6, fixed tool row 7, SI.
pub fn kd_2022_table() -> DhTable {
    let ts = theta_s_2022();
    let a2 = (5.2f64 * 5.2 + 290.77 * 290.77).sqrt() * MM;
    let rows = vec![
        DhRow::fixed(41.45 * MM, 0.0, 67.5 * MM, PI),
        DhRow::revolute(-117.48 * MM, PI, 46.0 * MM, -FRAC_PI_2),
        DhRow::revolute(0.0, -FRAC_PI_2 + ts, a2, 0.0),
        DhRow::revolute(0.0, -FRAC_PI_2 - ts, 40.8 * MM, -FRAC_PI_2),
        DhRow::revolute(-160.26 * MM, PI, 40.8 * MM, -FRAC_PI_2),
        DhRow::revolute(0.0, 0.0, 40.8 * MM, -FRAC_PI_2),
        DhRow::revolute(-224.16 * MM, 0.0, 0.0, FRAC_PI_2),
        DhRow::fixed(0.0, -FRAC_PI_2, 120.0 * MM, 0.0),
    ];
    let mut t = DhTable::new("bravo7_mk2", DhConvention::Standard, rows);
    t.joint_names = Some(owned(&BRAVO_JOINT_NAMES));
    // Position limits: the MK2 URDF's f, e, c ∈ [0, 3.2] and b continuous. The MK2 URDF comments out
    // the limits of g and d, but the integration manual (§1.3, §3.2) says axes G and D have software
    // limits (base 359°, not continuous): the MK1 URDF's [0, 6.3] and [0, 6.2] are kept for them.
    t.limits = Some(vec![
        limits(0.0, 6.3, BRAVO_EFFORT_LIMITS[0]),
        limits(0.0, 3.2, BRAVO_EFFORT_LIMITS[1]),
        limits(0.0, 3.2, BRAVO_EFFORT_LIMITS[2]),
        limits(0.0, 6.2, BRAVO_EFFORT_LIMITS[3]),
        limits(0.0, 3.2, BRAVO_EFFORT_LIMITS[4]),
        limits(f64::NEG_INFINITY, f64::INFINITY, BRAVO_EFFORT_LIMITS[5]),
    ]);
    t
}

/// `world ← body 0` of the V2.0 arms: DH frame {1}, after the fixed base row and before joint 1.
fn v2_base_from_body0(table: &DhTable) -> IsometryMatrix3<f64> {
    let r = table.rows[0];
    standard_transform(r.d, r.theta, r.a, r.alpha)
}

/// The V2.0 jaws (last row of its inertial tables) at the last link frame, unrotated; they run along
/// the tool row's x = Rz(−π/2) x = −y of that frame.
fn v2_jaws(doc: &DocumentBody) -> Jaws<'_> {
    Jaws { doc, link_from_jaws: IsometryMatrix3::identity(), axis: -Vector3::y() }
}

/// The Reach Bravo 7 MK2 from the V2.0 (2022) document: its DH table with the fixed base row and the
/// tool row; ICOM tensors; buoyancy table. Body 0 sits at DH frame {1} (after the fixed base row,
/// before joint 1); the jaws at the last link frame, unrotated. Encoder map: the identity (the MK2
/// URDF's joint positions are this table's `q`). Joint friction from the actuator table
/// ([`BRAVO_MK2_FRICTION`]; switch off with `Model::set_friction_enabled(false)`).
pub fn bravo7_mk2() -> Result<Model> {
    let table = kd_2022_table();
    let base = v2_base_from_body0(&table);
    manufacturer_model(
        table,
        &KD_2022_BODIES[..7],
        false,
        base,
        Some(v2_jaws(&KD_2022_BODIES[7])),
        identity_encoder(6),
        Some(vec![BRAVO_MK2_FRICTION; 6]),
        &BRAVO7_ACTUATORS,
    )?
    .with_collision_geometry(urdf_collision::bravo7_mk2_geometry()?)
}

/// The force-torque sensor assembly that replaces the MK2's link 6 (V2.0 Table 3, mass, COM and ICOM;
/// Table 5, buoyancy), in the same frame as the link it replaces.
pub const KD_2022_FT_BODY: DocumentBody = DocumentBody {
    mass: 1.35,
    com_mm: [0.0, 0.0, -153.0],
    inertia_kg_mm2: [3542.0, -1.0, -21.0, -1.0, 3549.0, 4.0, -21.0, 4.0, 1281.0],
    volume_l: 0.74,
    cob_mm: [0.0, 0.0, -165.0],
};

/// The FT assembly's ILink tensor as V2.0 prints it in Table 9 (the Bravo 5's copy of the same
/// assembly), kg·mm², SolidWorks signs: a consistency check of [`KD_2022_FT_BODY`]. Table 3 prints
/// the xz product as −30, Table 9 as −21; with the COM on the z axis the product cannot change
/// between ICOM and ILink, so −21 is the one the ICOM column supports.
pub const KD_2022_FT_ILINK_KG_MM2: [f64; 9] = [35298.0, -1.0, -21.0, -1.0, 35305.0, 13.0, -21.0, 13.0, 1281.0];

/// The MK2 table's wrist row `d` with the force-torque sensor: −224.16 − 60 mm (V2.0 §1.1 note).
pub const FT_WRIST_D_MM: f64 = -284.16;

/// The Reach Bravo 7 MK2 with the force-torque sensor at the wrist: [`bravo7_mk2`] with the V2.0
/// document's FT changes — the last joint row's `d` 60 mm longer ([`FT_WRIST_D_MM`]), link 6 replaced
/// by the FT assembly ([`KD_2022_FT_BODY`]), the jaws moved out with the last link frame. The
/// manufacturer's `bravo_7_ft` URDF puts the sensor's flange 46 mm (not 60 mm) past the wrist; the
/// document is followed here and the difference is measured in `python/tests/test_family.py`.
pub fn bravo7_mk2_ft() -> Result<Model> {
    let mut table = kd_2022_table();
    table.name = "bravo7_mk2_ft".into();
    table.rows[6].d = FT_WRIST_D_MM * MM;
    let base = v2_base_from_body0(&table);
    let mut links = KD_2022_BODIES;
    links[6] = KD_2022_FT_BODY;
    manufacturer_model(
        table,
        &links[..7],
        false,
        base,
        Some(v2_jaws(&KD_2022_BODIES[7])),
        identity_encoder(6),
        Some(vec![BRAVO_MK2_FRICTION; 6]),
        &BRAVO7_ACTUATORS,
    )?
    .with_collision_geometry(urdf_collision::bravo7_mk2_ft_geometry()?)
}

/// V2.0 Table 8 and Table 10, the Bravo 5's bodies 0..5 (base, four links, jaws): the document prints
/// them as the MK2 Bravo 7's bodies 0, 1, 2, 5, 6, 7 (same masses, COMs, tensors, volumes and centres
/// of buoyancy — the Bravo 5 is the Bravo 7 without its two middle modules).
pub const KD_2022_BRAVO5_BODIES: [DocumentBody; 6] =
    [KD_2022_BODIES[0], KD_2022_BODIES[1], KD_2022_BODIES[2], KD_2022_BODIES[5], KD_2022_BODIES[6], KD_2022_BODIES[7]];

/// Joint names of the Bravo 5 (the Reach protocol's device letters), base to wrist.
pub const BRAVO5_JOINT_NAMES: [&str; 4] = ["axis_e", "axis_d", "axis_c", "axis_b"];

/// The V2.0 Bravo 5 DH table (Table 7): fixed base row 0, joint rows 1..4, fixed tool row 5, SI.
pub fn kd_2022_bravo5_table() -> DhTable {
    let ts = theta_s_2022();
    let a2 = (5.2f64 * 5.2 + 290.77 * 290.77).sqrt() * MM;
    let rows = vec![
        DhRow::fixed(41.0 * MM, 0.0, 67.5 * MM, PI),
        DhRow::revolute(-117.5 * MM, PI, 46.0 * MM, -FRAC_PI_2),
        DhRow::revolute(0.0, -FRAC_PI_2 + ts, a2, 0.0),
        DhRow::revolute(0.0, -FRAC_PI_2 - ts, 40.8 * MM, -FRAC_PI_2),
        DhRow::revolute(-224.2 * MM, 0.0, 0.0, -FRAC_PI_2),
        DhRow::fixed(0.0, -FRAC_PI_2, 120.0 * MM, 0.0),
    ];
    let mut t = DhTable::new("bravo5_mk2", DhConvention::Standard, rows);
    t.joint_names = Some(owned(&BRAVO5_JOINT_NAMES));
    // Position limits: the MK2 Bravo 5 URDF's d, c ∈ [0, 3.2], b continuous; its base joint e has its
    // [0, 6.3] commented out, but the manual (§3.2.2) says the base is software limited to 359°: kept.
    // Efforts: the manual's 110 N·m base torque for the two large actuators (V2.0 Table 12's type of
    // actuators 1–2), its 20 N·m wrist torque for the others, as for the Bravo 7.
    t.limits = Some(vec![
        limits(0.0, 6.3, BRAVO_EFFORT_LIMITS[0]),
        limits(0.0, 3.2, BRAVO_EFFORT_LIMITS[1]),
        limits(0.0, 3.2, BRAVO_EFFORT_LIMITS[2]),
        limits(f64::NEG_INFINITY, f64::INFINITY, BRAVO_EFFORT_LIMITS[5]),
    ]);
    t
}

/// The Reach Bravo 5 MK2 from V2.0 §2: four joints (base yaw, shoulder, elbow, wrist roll), the fixed
/// base row and the 120 mm tool row; bodies as [`KD_2022_BRAVO5_BODIES`] (ICOM), the jaws at the
/// last link frame; identity encoder map; the actuator table's friction (Table 12 = Table 6's values).
pub fn bravo5_mk2() -> Result<Model> {
    let table = kd_2022_bravo5_table();
    let base = v2_base_from_body0(&table);
    let b = &KD_2022_BRAVO5_BODIES;
    manufacturer_model(
        table,
        &b[..5],
        false,
        base,
        Some(v2_jaws(&b[5])),
        identity_encoder(4),
        Some(vec![BRAVO_MK2_FRICTION; 4]),
        &BRAVO5_ACTUATORS,
    )?
    .with_collision_geometry(urdf_collision::bravo5_mk2_geometry()?)
}

/// The Bravo 7's actuators, joints 1..6 (V2.0 Table 6, actuators 1–6): torque constants 0.222,
/// 0.222, 0.215, 0.215, 0.215, 0.209 N·m/A, gear ratio 120 on every joint. Every Bravo 7 preset
/// carries them (one arm, one set of actuators; the 2020 document and the thesis give no actuator
/// table). Torque per amp `K_t × 120` takes the gearbox as ideal: the document gives no efficiency.
pub const BRAVO7_ACTUATORS: [Actuator; 6] = [
    Actuator { torque_constant: 0.222, gear_ratio: 120.0 },
    Actuator { torque_constant: 0.222, gear_ratio: 120.0 },
    Actuator { torque_constant: 0.215, gear_ratio: 120.0 },
    Actuator { torque_constant: 0.215, gear_ratio: 120.0 },
    Actuator { torque_constant: 0.215, gear_ratio: 120.0 },
    Actuator { torque_constant: 0.209, gear_ratio: 120.0 },
];

/// The Bravo 5's actuators, joints 1..4 (V2.0 Table 12, actuators 1–4): torque constants 0.222,
/// 0.222, 0.215, 0.209 N·m/A, gear ratio 120 (ideal gearbox, as for the Bravo 7).
pub const BRAVO5_ACTUATORS: [Actuator; 4] = [
    Actuator { torque_constant: 0.222, gear_ratio: 120.0 },
    Actuator { torque_constant: 0.222, gear_ratio: 120.0 },
    Actuator { torque_constant: 0.215, gear_ratio: 120.0 },
    Actuator { torque_constant: 0.209, gear_ratio: 120.0 },
];
