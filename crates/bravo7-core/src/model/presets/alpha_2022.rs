//! Blueprint Lab, *Reach Alpha MKII Kinematic and Dynamic Properties* V7 (Aug 2022): the Alpha 5's
//! DH table, bodies, buoyancy and actuator table.

use super::*;

/// Alpha V7 Table 2 (mass, COM, ICOM) and Table 3 (buoyancy); body 4 includes the closed jaws.
pub const ALPHA5_BODIES: [DocumentBody; 5] = [
    DocumentBody {
        mass: 0.234,
        com_mm: [-52.425, -7.120, -0.037],
        inertia_kg_mm2: [45.012, 2.832, -4.115, 2.832, 393.932, -0.010, -4.115, -0.010, 397.995],
        volume_l: 0.157,
        cob_mm: [-53.0, -3.0, -1.0],
    },
    DocumentBody {
        mass: 0.161,
        com_mm: [7.746, 0.112, 25.038],
        inertia_kg_mm2: [109.469, 0.808, 29.828, 0.808, 122.362, 0.544, 29.828, 0.544, 43.987],
        volume_l: 0.032,
        cob_mm: [2.0, -4.0, 31.0],
    },
    DocumentBody {
        mass: 0.38,
        com_mm: [73.563, -0.091, -0.734],
        inertia_kg_mm2: [82.697, -74.836, -1.866, -74.836, 847.148, 0.317, -1.866, 0.317, 868.483],
        volume_l: 0.218,
        cob_mm: [76.0, 0.0, -1.0],
    },
    DocumentBody {
        mass: 0.142,
        com_mm: [11.188, -16.660, 0.148],
        inertia_kg_mm2: [63.596, -21.363, -0.802, -21.363, 40.651, 0.337, -0.802, 0.337, 75.158],
        volume_l: 0.032,
        cob_mm: [2.0, -4.0, 29.0],
    },
    DocumentBody {
        mass: 0.355,
        com_mm: [-0.030, -1.482, -100.881],
        inertia_kg_mm2: [615.921, 0.067, -7.916, 0.067, 625.307, -0.428, -7.916, -0.428, 62.574],
        volume_l: 0.134,
        cob_mm: [0.0, 0.0, -97.0],
    },
];

/// Alpha V7 Table 2, ILink column (about the frame origin, SolidWorks signs), kg·mm²: a consistency
/// check of [`ALPHA5_BODIES`].
pub const ALPHA5_ILINK_KG_MM2: [[f64; 9]; 5] = [
    [56.495, 91.063, -3.655, 91.063, 1043.265, 0.059, -3.655, 0.059, 1059.604],
    [209.962, 0.976, 60.874, 0.976, 232.445, 1.089, 60.874, 1.089, 53.581],
    [82.905, -77.380, -22.366, -77.380, 2903.184, 0.342, -22.366, 0.342, 2924.317],
    [102.986, -47.813, -0.566, -47.813, 58.418, -0.014, -0.566, -0.014, 132.308],
    [4233.813, 0.083, -6.827, 0.083, 4242.419, 52.693, -6.827, 52.693, 63.355],
];

/// Joint names of the Alpha 5 (the Reach protocol's device letters), base to wrist: the Bravo 5's,
/// as both arms have four joints on devices E..B.
pub const ALPHA5_JOINT_NAMES: [&str; 4] = BRAVO5_JOINT_NAMES;

/// Input-side Coulomb friction of the Alpha 5's actuators 0..3, N·mm (Alpha V7 Table 4).
pub const ALPHA5_INPUT_FRICTION_NMM: [f64; 4] = [3.752, 3.752, 3.752, 0.469];

/// `atan(40 / 145.3)`, the Alpha table's elbow angle θc.
pub fn theta_c_alpha() -> f64 {
    (40.0f64 / 145.3).atan()
}

/// The Alpha 5 DH table (Alpha V7 Table 1): joint rows 0..3 and the fixed row 4 (θ = −π/2, the tool
/// frame at the jaw base; the document gives no jaw length), SI.
pub fn alpha5_table() -> DhTable {
    let tc = theta_c_alpha();
    let a1 = (40.0f64 * 40.0 + 145.3 * 145.3).sqrt() * MM;
    let rows = vec![
        DhRow::revolute(46.2 * MM, PI, 20.0 * MM, FRAC_PI_2),
        DhRow::revolute(0.0, tc - FRAC_PI_2, a1, PI),
        DhRow::revolute(0.0, tc - FRAC_PI_2, 20.0 * MM, -FRAC_PI_2),
        DhRow::revolute(-180.0 * MM, FRAC_PI_2, 0.0, FRAC_PI_2),
        DhRow::fixed(0.0, -FRAC_PI_2, 0.0, 0.0),
    ];
    let mut t = DhTable::new("alpha5", DhConvention::Standard, rows);
    t.joint_names = Some(owned(&ALPHA5_JOINT_NAMES));
    // Position, speed and effort limits: the manufacturer's Alpha 5 URDF (e ∈ [0, 6.3], d ∈ [0, 3.8],
    // c ∈ [0, 3.5], b ∈ [0, 6.2]; 0.5 rad/s; 9 N·m on every joint). The document gives none.
    let lim = |lower, upper| JointLimits { lower, upper, velocity: 0.5, effort: 9.0 };
    t.limits = Some(vec![lim(0.0, 6.3), lim(0.0, 3.8), lim(0.0, 3.5), lim(0.0, 6.2)]);
    t
}

/// The Reach Alpha 5 from Blueprint Lab's Alpha V7 document: its DH table; five bodies (base fixed in
/// DH frame {0} turned by `Rz(π)`, bodies 1..4 on joints 1..4, the jaws part of body 4); ICOM
/// tensors; buoyancy table. Encoder map: the identity (the Alpha URDF's joint positions are this
/// table's `q`, to 1 µm). Joint friction: Coulomb only, the actuator table's input friction times the
/// gear ratio (as for the Bravo; the table gives no damping), e.g. 1754.4 × 3.752 N·mm = 6.58 N·m on
/// joints 1–3 — most of the 9 N·m effort limit: the Alpha's high-ratio gearboxes barely backdrive.
pub fn alpha5() -> Result<Model> {
    let friction = (0..4)
        .map(|j| JointFriction {
            coulomb: ALPHA5_ACTUATORS[j].gear_ratio * ALPHA5_INPUT_FRICTION_NMM[j] * 1e-3,
            viscous: 0.0,
            smoothing_velocity: 0.01,
        })
        .collect();
    manufacturer_model(alpha5_table(), &ALPHA5_BODIES, false, rot_z(PI), None, identity_encoder(4), Some(friction), &ALPHA5_ACTUATORS)?
        .with_collision_geometry(urdf_collision::alpha5_geometry()?)
}

/// The Alpha 5's actuators, joints 1..4 (Alpha V7 Table 4, actuators 0..3): torque constants 0.0134,
/// 0.0134, 0.0134, 0.0271 N·m/A, gear ratios 1754.4, 1754.4, 1754.4, 340.4. Torque per amp `K_t × G`
/// takes the gearbox as ideal, as for the Bravo: the table's peak efficiencies ηmax 86 % and 77 % are
/// not applied (they are maxima, not the efficiency at a load).
pub const ALPHA5_ACTUATORS: [Actuator; 4] = [
    Actuator { torque_constant: 0.0134, gear_ratio: 1754.4 },
    Actuator { torque_constant: 0.0134, gear_ratio: 1754.4 },
    Actuator { torque_constant: 0.0134, gear_ratio: 1754.4 },
    Actuator { torque_constant: 0.0271, gear_ratio: 340.4 },
];
