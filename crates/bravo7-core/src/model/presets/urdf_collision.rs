//! The collision geometry of the presets: the manufacturer's URDF `<collision>` primitives, each
//! placed in the preset's own frame. One table per URDF source, each naming its file (under the
//! reference folder's `urdf/`); the tables are the output of `scripts/derive_collision_geometry.py
//! --rust` (1,000 seeded readings, seed 22), which computes every primitive's placement as
//! `inv(B · T_preset_frame(q)) · T_urdf_primitive(reading)` with `q` the preset's encoder map of the
//! reading and `B` the URDF base ← DH frame {0} offset of `tests/presets.rs`, and checks it constant:
//! the placement is the mean over the readings, within the spread the script prints (the DH tables
//! and the URDFs disagree by up to 6.6 mm on the MK1, 13.7 mm on the MK2, 4.6 mm on the Bravo 5,
//! 3.9 mm on the FT arm, 1 µm on the Alpha). `python/tests/test_collision_geometry.py` checks these
//! tables against the script to 1e-6 m.
//!
//! Each primitive is carried as the URDF gives it (cylinder or box, its sizes, its placement): no
//! departure. Frames: `frame` 0 is [`Frame::Base`], `k` is [`Frame::Link`]`(k − 1)`; the jaws ride on
//! the last link (held closed as the URDF draws them, finger joints at 0). Names are the URDF link
//! and the `<collision>`'s index in it. The allowed pairs are the rule of
//! [`CollisionGeometry::allow_same_and_adjacent_frames`] plus each table's measured contacts.

// The tables' rotations are derived numbers: some are within 1e-9 of π/2, none is π/2.
#![allow(clippy::approx_constant)]

use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};

use crate::collision::Shape;
use crate::error::Result;
use crate::model::{CollisionGeometry, CollisionObject, Frame};

/// A URDF `<collision>` primitive in a preset frame.
struct Primitive {
    /// `URDF link/index`.
    name: &'static str,
    /// 0: the base; `k`: link `k − 1`.
    frame: usize,
    /// frame ← shape translation, m.
    xyz: [f64; 3],
    /// frame ← shape rotation as a rotation vector (axis × angle), rad.
    rotation: [f64; 3],
    shape: Solid,
}

/// The URDF's solids (full sizes, m, as URDF writes them).
enum Solid {
    Cuboid([f64; 3]),
    Cylinder { radius: f64, length: f64 },
}

/// The geometry of a model of `dof` joints from a table, with the rule's allowed pairs and the
/// pairs named in `contacts`.
fn geometry(dof: usize, primitives: &[Primitive], contacts: &[(&str, &str)]) -> Result<CollisionGeometry> {
    let mut g = CollisionGeometry::new(dof);
    for p in primitives {
        let shape = match p.shape {
            Solid::Cuboid(size) => Shape::cuboid(size)?,
            Solid::Cylinder { radius, length } => Shape::cylinder(radius, length)?,
        };
        let frame = if p.frame == 0 { Frame::Base } else { Frame::Link(p.frame - 1) };
        let placement = IsometryMatrix3::from_parts(Translation3::from(Vector3::from(p.xyz)), Rotation3::new(Vector3::from(p.rotation)));
        g.add(CollisionObject { name: p.name.to_string(), frame, placement, shape })?;
    }
    g.allow_same_and_adjacent_frames();
    for (a, b) in contacts {
        let (i, j) = (g.index_of(a), g.index_of(b));
        // The names are this file's own: a missing one is a mistake here, reported as such.
        let (Some(i), Some(j)) = (i, j) else {
            return Err(crate::error::invalid("preset collision contacts", format!("no object '{a}' or '{b}'")));
        };
        g.allow(i, j)?;
    }
    Ok(g)
}

/// The MK1 URDF's primitives in `bravo7`'s frames (the `thesis` models the same arm and carries them too).
pub(super) fn bravo7_geometry() -> Result<CollisionGeometry> {
    geometry(6, &BRAVO7, &[])
}

/// The MK2 URDF's primitives in `bravo7_mk2`'s frames.
pub(super) fn bravo7_mk2_geometry() -> Result<CollisionGeometry> {
    geometry(6, &BRAVO7_MK2, &[])
}

/// The FT xacro's primitives in `bravo7_mk2_ft`'s frames.
pub(super) fn bravo7_mk2_ft_geometry() -> Result<CollisionGeometry> {
    geometry(6, &BRAVO7_MK2_FT, &[])
}

/// The Bravo 5 MK2 URDF's primitives in `bravo5_mk2`'s frames.
pub(super) fn bravo5_mk2_geometry() -> Result<CollisionGeometry> {
    geometry(4, &BRAVO5_MK2, &[])
}

/// The Alpha 5 URDF's primitives in `alpha5`'s frames.
pub(super) fn alpha5_geometry() -> Result<CollisionGeometry> {
    geometry(4, &ALPHA5, &[])
}

/// Generated from urdf/reach_bravo_description/urdf/bravo_7_example.urdf, for `bravo7`.
#[rustfmt::skip]
const BRAVO7: [Primitive; 24] = [
    Primitive { name: "bravo_base_link/0", frame: 0, xyz: [-0.030250000, 0.000000000, 0.004700000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cuboid([0.0725, 0.1112, 0.083]) },
    Primitive { name: "bravo_base_link/1", frame: 0, xyz: [-0.041500000, -0.045560000, -0.006800000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cuboid([0.05, 0.08, 0.06]) },
    Primitive { name: "bravo_base_link/2", frame: 0, xyz: [0.000000000, 0.000000000, 0.004700000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cylinder { radius: 0.046, length: 0.083 } },
    Primitive { name: "bravo_1013_base_link/0", frame: 1, xyz: [-0.046000000, -0.049200000, -0.000000000], rotation: [-1.570796327, -0.000002084, -0.000002084], shape: Solid::Cylinder { radius: 0.046, length: 0.03 } },
    Primitive { name: "bravo_1013_base_link/1", frame: 1, xyz: [0.002000000, 0.000000000, 0.000000127], rotation: [-0.000096327, -0.000002654, -0.000000000], shape: Solid::Cylinder { radius: 0.046, length: 0.1 } },
    Primitive { name: "bravo_1013_joint_link/0", frame: 2, xyz: [-0.257240852, 0.045363144, 0.000000176], rotation: [-1.217523061, -1.196146501, 1.196144638], shape: Solid::Cylinder { radius: 0.046, length: 0.03 } },
    Primitive { name: "bravo_1026_0_base_link/0", frame: 2, xyz: [-0.045274106, 0.041608325, 0.000000008], rotation: [-1.200771668, 1.222233850, -1.222229603], shape: Solid::Cylinder { radius: 0.0408, length: 0.03 } },
    Primitive { name: "bravo_1026_0_base_link/1", frame: 2, xyz: [-0.003203445, 0.000056677, -0.000000137], rotation: [-0.000073912, 0.000079268, -1.588508661], shape: Solid::Cylinder { radius: 0.0408, length: 0.0816 } },
    Primitive { name: "bravo_1026_0_joint_link/0", frame: 3, xyz: [-0.001926725, 0.000000252, -0.054749829], rotation: [0.000001527, -0.000000000, 0.000000716], shape: Solid::Cylinder { radius: 0.0408, length: 0.08 } },
    Primitive { name: "bravo_1026_1_joint_link/0", frame: 4, xyz: [-0.040833797, -0.061950171, 0.000018165], rotation: [-1.570796370, -0.000002643, -0.000002650], shape: Solid::Cylinder { radius: 0.0408, length: 0.0056 } },
    Primitive { name: "bravo_1023_0_base_link/0", frame: 4, xyz: [-0.040833797, -0.044150171, 0.000018164], rotation: [-1.570796370, -0.000002643, -0.000002650], shape: Solid::Cylinder { radius: 0.0408, length: 0.03 } },
    Primitive { name: "bravo_1023_0_base_link/1", frame: 4, xyz: [-0.000033797, -0.001350171, 0.000018299], rotation: [-0.000096370, -0.000003369, -0.000000004], shape: Solid::Cylinder { radius: 0.0408, length: 0.0816 } },
    Primitive { name: "bravo_1023_0_joint_link/0", frame: 5, xyz: [-0.000837870, -0.000018412, -0.054544993], rotation: [-0.000002073, 0.000000004, 0.000000071], shape: Solid::Cylinder { radius: 0.0408, length: 0.08 } },
    Primitive { name: "bravo_1023_1_joint_link/0", frame: 6, xyz: [0.000154996, 0.125655007, 0.000066144], rotation: [1.570796162, -0.000000046, -0.000000157], shape: Solid::Cylinder { radius: 0.0408, length: 0.0056 } },
    Primitive { name: "bravo_1028_base_link/0", frame: 6, xyz: [0.000154988, 0.062855007, 0.000066154], rotation: [1.570796162, -0.000000046, -0.000000157], shape: Solid::Cylinder { radius: 0.0408, length: 0.12 } },
    Primitive { name: "bravo_1030_base_link/0", frame: 2, xyz: [-0.227078923, 0.044828850, 0.000000187], rotation: [-1.200771668, 1.222233850, -1.222229603], shape: Solid::Cylinder { radius: 0.046, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/1", frame: 2, xyz: [-0.196750341, 0.044291604, 0.000000157], rotation: [-1.200771668, 1.222233850, -1.222229603], shape: Solid::Cylinder { radius: 0.045, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/2", frame: 2, xyz: [-0.166421767, 0.043754357, 0.000000127], rotation: [-1.200771668, 1.222233850, -1.222229603], shape: Solid::Cylinder { radius: 0.044, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/3", frame: 2, xyz: [-0.136093191, 0.043217111, 0.000000097], rotation: [-1.200771668, 1.222233850, -1.222229603], shape: Solid::Cylinder { radius: 0.043, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/4", frame: 2, xyz: [-0.105764616, 0.042679865, 0.000000068], rotation: [-1.200771668, 1.222233850, -1.222229603], shape: Solid::Cylinder { radius: 0.042, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/5", frame: 2, xyz: [-0.075436074, 0.042142620, 0.000000038], rotation: [-1.200771668, 1.222233850, -1.222229603], shape: Solid::Cylinder { radius: 0.041, length: 0.03033333 } },
    Primitive { name: "bravo_finger_jaws_base_link/0", frame: 6, xyz: [0.000155942, -0.007144993, 0.000066166], rotation: [1.209103199, 1.209103117, -1.209103472], shape: Solid::Cylinder { radius: 0.05, length: 0.02 } },
    Primitive { name: "bravo_finger_jaws_rs2_300_link/0", frame: 6, xyz: [-0.007837352, -0.076845762, 0.000065407], rotation: [0.000058615, -0.000084090, -1.220700128], shape: Solid::Cuboid([0.14, 0.04, 0.045]) },
    Primitive { name: "bravo_finger_jaws_rs2_301_link/0", frame: 6, xyz: [0.008162647, -0.076844223, 0.000066947], rotation: [0.000092335, -0.000064818, -1.920700128], shape: Solid::Cuboid([0.14, 0.04, 0.045]) },
];

/// Generated from urdf/reach_bravo_description_mk2/urdf/bravo_7_example.urdf, for `bravo7_mk2`.
#[rustfmt::skip]
const BRAVO7_MK2: [Primitive; 27] = [
    Primitive { name: "bravo_base_link/0", frame: 0, xyz: [0.037250000, 0.000000000, 0.050430000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cuboid([0.0625, 0.1112, 0.088]) },
    Primitive { name: "bravo_base_link/1", frame: 0, xyz: [0.026000000, -0.045560000, 0.036430000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cuboid([0.05, 0.08, 0.06]) },
    Primitive { name: "bravo_base_link/2", frame: 0, xyz: [0.068500000, 0.000000000, 0.048980000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cylinder { radius: 0.046, length: 0.0851 } },
    Primitive { name: "bravo_1013_base_link/0", frame: 1, xyz: [-0.046000000, -0.033350000, 0.000000000], rotation: [-1.570796327, -0.000002084, -0.000002084], shape: Solid::Cylinder { radius: 0.046, length: 0.0667 } },
    Primitive { name: "bravo_1013_base_link/1", frame: 1, xyz: [0.000000040, -0.000000000, -0.014899878], rotation: [-0.000096327, -0.000002654, -0.000000000], shape: Solid::Cylinder { radius: 0.046, length: 0.0738 } },
    Primitive { name: "bravo_1013_joint_link/0", frame: 2, xyz: [-0.290816549, 0.000000005, 0.033400122], rotation: [-0.000077555, -0.000076003, 1.552914681], shape: Solid::Cylinder { radius: 0.046, length: 0.0228 } },
    Primitive { name: "bravo_1013_joint_link/1", frame: 2, xyz: [-0.264528054, 0.045537225, 0.000000159], rotation: [-1.217602107, -1.196021614, 1.196019751], shape: Solid::Cylinder { radius: 0.046, length: 0.05094 } },
    Primitive { name: "bravo_1026_0_base_link/0", frame: 2, xyz: [-0.025196322, 0.041257124, -0.000000001], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.0408, length: 0.059 } },
    Primitive { name: "bravo_1026_0_base_link/1", frame: 2, xyz: [0.003569443, -0.000063871, 0.014349866], rotation: [-0.000073907, 0.000079276, -1.588677970], shape: Solid::Cylinder { radius: 0.0408, length: 0.0599 } },
    Primitive { name: "bravo_1026_0_joint_link/0", frame: 3, xyz: [-0.038587959, 0.027275134, 0.000174128], rotation: [1.570701527, 0.000000562, 0.000000562], shape: Solid::Cylinder { radius: 0.0408, length: 0.02335 } },
    Primitive { name: "bravo_1026_0_joint_link/1", frame: 3, xyz: [0.002212060, 0.000000235, -0.047125914], rotation: [0.000001527, -0.000000000, 0.000000716], shape: Solid::Cylinder { radius: 0.0408, length: 0.0851 } },
    Primitive { name: "bravo_1026_1_joint_link/0", frame: 4, xyz: [-0.040851178, -0.073384086, 0.000033793], rotation: [-1.570796298, -0.000002646, -0.000002647], shape: Solid::Cylinder { radius: 0.0408, length: 0.003 } },
    Primitive { name: "bravo_1023_0_base_link/0", frame: 4, xyz: [-0.040851178, -0.038484086, 0.000033794], rotation: [-1.570796298, -0.000002646, -0.000002647], shape: Solid::Cylinder { radius: 0.0408, length: 0.059 } },
    Primitive { name: "bravo_1023_0_base_link/1", frame: 4, xyz: [-0.000051226, -0.008984086, 0.014383932], rotation: [-0.000096298, -0.000003369, -0.000000001], shape: Solid::Cylinder { radius: 0.0408, length: 0.0599 } },
    Primitive { name: "bravo_1023_0_joint_link/0", frame: 5, xyz: [-0.046396063, 0.027241068, 0.000239901], rotation: [1.570697874, 0.000000014, 0.000000013], shape: Solid::Cylinder { radius: 0.0408, length: 0.02335 } },
    Primitive { name: "bravo_1023_0_joint_link/1", frame: 5, xyz: [-0.005596063, -0.000034032, -0.047060041], rotation: [-0.000002126, 0.000000000, 0.000000018], shape: Solid::Cylinder { radius: 0.0408, length: 0.0851 } },
    Primitive { name: "bravo_1023_1_joint_link/0", frame: 6, xyz: [-0.000059169, 0.137349959, -0.000100274], rotation: [0.000002927, -2.221440076, 2.221440155], shape: Solid::Cylinder { radius: 0.0408, length: 0.003 } },
    Primitive { name: "bravo_1038_base_link/0", frame: 6, xyz: [-0.000059172, 0.071949959, -0.000100271], rotation: [0.000002927, -2.221440076, 2.221440155], shape: Solid::Cylinder { radius: 0.0408, length: 0.12535 } },
    Primitive { name: "bravo_1030_base_link/0", frame: 2, xyz: [-0.221498274, 0.044767699, 0.000000191], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.046, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/1", frame: 2, xyz: [-0.191169783, 0.044225318, 0.000000162], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.045, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/2", frame: 2, xyz: [-0.160841300, 0.043682937, 0.000000132], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.044, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/3", frame: 2, xyz: [-0.130512816, 0.043140556, 0.000000102], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.043, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/4", frame: 2, xyz: [-0.100184332, 0.042598175, 0.000000072], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.042, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/5", frame: 2, xyz: [-0.069855881, 0.042055795, 0.000000043], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.041, length: 0.03033333 } },
    Primitive { name: "bravo_finger_jaws_base_link/0", frame: 6, xyz: [-0.000060359, -0.005700041, -0.000100269], rotation: [0.000002927, -2.221440076, 2.221440155], shape: Solid::Cylinder { radius: 0.0355, length: 0.037 } },
    Primitive { name: "bravo_finger_jaws_rs2_300_link/0", frame: 6, xyz: [-0.000067230, -0.077000041, -0.000200266], rotation: [0.943104157, 1.356809601, 0.942970888], shape: Solid::Cuboid([0.124, 0.035, 0.042]) },
    Primitive { name: "bravo_finger_jaws_rs2_301_link/0", frame: 6, xyz: [-0.000067230, -0.077000041, -0.000000266], rotation: [1.466486362, 1.019129827, 1.466384233], shape: Solid::Cuboid([0.124, 0.035, 0.042]) },
];

/// Generated from urdf/reach_bravo_description_mk2/urdf/bravo_7_ft.urdf.xacro, for `bravo7_mk2_ft`.
#[rustfmt::skip]
const BRAVO7_MK2_FT: [Primitive; 28] = [
    Primitive { name: "bravo_base_link/0", frame: 0, xyz: [0.037250000, 0.000000000, 0.050430000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cuboid([0.0625, 0.1112, 0.088]) },
    Primitive { name: "bravo_base_link/1", frame: 0, xyz: [0.026000000, -0.045560000, 0.036430000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cuboid([0.05, 0.08, 0.06]) },
    Primitive { name: "bravo_base_link/2", frame: 0, xyz: [0.068500000, 0.000000000, 0.048980000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cylinder { radius: 0.046, length: 0.0851 } },
    Primitive { name: "bravo_1013_base_link/0", frame: 1, xyz: [-0.046000000, -0.033350000, 0.000000000], rotation: [-1.570796327, -0.000002084, -0.000002084], shape: Solid::Cylinder { radius: 0.046, length: 0.0667 } },
    Primitive { name: "bravo_1013_base_link/1", frame: 1, xyz: [0.000000040, -0.000000000, -0.014899878], rotation: [-0.000096327, -0.000002654, -0.000000000], shape: Solid::Cylinder { radius: 0.046, length: 0.0738 } },
    Primitive { name: "bravo_1013_joint_link/0", frame: 2, xyz: [-0.290816549, 0.000000005, 0.033400122], rotation: [-0.000077555, -0.000076003, 1.552914681], shape: Solid::Cylinder { radius: 0.046, length: 0.0228 } },
    Primitive { name: "bravo_1013_joint_link/1", frame: 2, xyz: [-0.264528054, 0.045537225, 0.000000159], rotation: [-1.217602107, -1.196021614, 1.196019751], shape: Solid::Cylinder { radius: 0.046, length: 0.05094 } },
    Primitive { name: "bravo_1026_0_base_link/0", frame: 2, xyz: [-0.025196322, 0.041257124, -0.000000001], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.0408, length: 0.059 } },
    Primitive { name: "bravo_1026_0_base_link/1", frame: 2, xyz: [0.003569443, -0.000063871, 0.014349866], rotation: [-0.000073907, 0.000079276, -1.588677970], shape: Solid::Cylinder { radius: 0.0408, length: 0.0599 } },
    Primitive { name: "bravo_1026_0_joint_link/0", frame: 3, xyz: [-0.038587959, 0.027275134, 0.000174128], rotation: [1.570701527, 0.000000562, 0.000000562], shape: Solid::Cylinder { radius: 0.0408, length: 0.02335 } },
    Primitive { name: "bravo_1026_0_joint_link/1", frame: 3, xyz: [0.002212060, 0.000000235, -0.047125914], rotation: [0.000001527, -0.000000000, 0.000000716], shape: Solid::Cylinder { radius: 0.0408, length: 0.0946 } },
    Primitive { name: "bravo_1026_1_joint_link/0", frame: 4, xyz: [-0.040851178, -0.064834086, 0.000033792], rotation: [-1.570796298, -0.000002646, -0.000002647], shape: Solid::Cylinder { radius: 0.0408, length: 0.003 } },
    Primitive { name: "bravo_1023_0_base_link/0", frame: 4, xyz: [-0.040851178, -0.029934086, 0.000033793], rotation: [-1.570796298, -0.000002646, -0.000002647], shape: Solid::Cylinder { radius: 0.0408, length: 0.059 } },
    Primitive { name: "bravo_1023_0_base_link/1", frame: 4, xyz: [-0.000051227, -0.000434086, 0.014383932], rotation: [-0.000096298, -0.000003369, -0.000000001], shape: Solid::Cylinder { radius: 0.0408, length: 0.0599 } },
    Primitive { name: "bravo_1023_0_joint_link/0", frame: 5, xyz: [-0.041059008, 0.027241068, 0.000070173], rotation: [1.570697874, 0.000000014, 0.000000013], shape: Solid::Cylinder { radius: 0.0408, length: 0.02335 } },
    Primitive { name: "bravo_1023_0_joint_link/1", frame: 5, xyz: [-0.000259007, -0.000034031, -0.047229769], rotation: [-0.000002126, 0.000000000, 0.000000018], shape: Solid::Cylinder { radius: 0.0408, length: 0.0946 } },
    Primitive { name: "bravo_1023_1_joint_link/0", frame: 6, xyz: [0.000017556, 0.188630231, -0.000014236], rotation: [0.000002927, -2.221440076, 2.221440155], shape: Solid::Cylinder { radius: 0.0408, length: 0.003 } },
    Primitive { name: "bravo_1038_base_link/0", frame: 6, xyz: [0.000017552, 0.077230231, -0.000014232], rotation: [0.000002927, -2.221440076, 2.221440155], shape: Solid::Cylinder { radius: 0.0408, length: 0.12535 } },
    Primitive { name: "bravo_1070_base_link/0", frame: 6, xyz: [0.000017555, 0.160230231, -0.000014235], rotation: [0.000002927, -2.221440076, 2.221440155], shape: Solid::Cylinder { radius: 0.0408, length: 0.046 } },
    Primitive { name: "bravo_1030_base_link/0", frame: 2, xyz: [-0.221498274, 0.044767699, 0.000000191], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.046, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/1", frame: 2, xyz: [-0.191169783, 0.044225318, 0.000000162], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.045, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/2", frame: 2, xyz: [-0.160841300, 0.043682937, 0.000000132], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.044, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/3", frame: 2, xyz: [-0.130512816, 0.043140556, 0.000000102], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.043, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/4", frame: 2, xyz: [-0.100184332, 0.042598175, 0.000000072], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.042, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/5", frame: 2, xyz: [-0.069855881, 0.042055795, 0.000000043], rotation: [-1.200690613, 1.222358317, -1.222354070], shape: Solid::Cylinder { radius: 0.041, length: 0.03033333 } },
    Primitive { name: "bravo_finger_jaws_base_link/0", frame: 6, xyz: [0.000016364, -0.000419769, -0.000014229], rotation: [0.000002927, -2.221440076, 2.221440155], shape: Solid::Cylinder { radius: 0.0355, length: 0.037 } },
    Primitive { name: "bravo_finger_jaws_rs2_300_link/0", frame: 6, xyz: [0.000009494, -0.071719769, -0.000114227], rotation: [0.943104157, 1.356809601, 0.942970888], shape: Solid::Cuboid([0.124, 0.035, 0.042]) },
    Primitive { name: "bravo_finger_jaws_rs2_301_link/0", frame: 6, xyz: [0.000009494, -0.071719769, 0.000085773], rotation: [1.466486362, 1.019129827, 1.466384233], shape: Solid::Cuboid([0.124, 0.035, 0.042]) },
];

/// Generated from urdf/reach_bravo_description_mk2/urdf/bravo_5_example.urdf, for `bravo5_mk2`.
#[rustfmt::skip]
const BRAVO5_MK2: [Primitive; 22] = [
    Primitive { name: "bravo_base_link/0", frame: 0, xyz: [0.037250000, 0.000000000, 0.050430000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cuboid([0.0625, 0.1112, 0.088]) },
    Primitive { name: "bravo_base_link/1", frame: 0, xyz: [0.026000000, -0.045560000, 0.036430000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cuboid([0.05, 0.08, 0.06]) },
    Primitive { name: "bravo_base_link/2", frame: 0, xyz: [0.068500000, 0.000000000, 0.048980000], rotation: [0.000000000, 0.000000000, 0.000000000], shape: Solid::Cylinder { radius: 0.046, length: 0.0851 } },
    Primitive { name: "bravo_1013_base_link/0", frame: 1, xyz: [-0.046000000, -0.032920000, 0.000000000], rotation: [-1.570796327, -0.000002084, -0.000002084], shape: Solid::Cylinder { radius: 0.046, length: 0.0667 } },
    Primitive { name: "bravo_1013_base_link/1", frame: 1, xyz: [0.000000040, 0.000430000, -0.014899878], rotation: [-0.000096327, -0.000002654, -0.000000000], shape: Solid::Cylinder { radius: 0.046, length: 0.0738 } },
    Primitive { name: "bravo_1013_joint_link/0", frame: 2, xyz: [-0.290804917, 0.000271835, 0.033400122], rotation: [-0.000077502, -0.000076064, 1.552914681], shape: Solid::Cylinder { radius: 0.046, length: 0.0228 } },
    Primitive { name: "bravo_1013_joint_link/1", frame: 2, xyz: [-0.264516421, 0.045809057, 0.000000163], rotation: [-1.217602058, -1.196021652, 1.196019696], shape: Solid::Cylinder { radius: 0.046, length: 0.05094 } },
    Primitive { name: "bravo_1023_0_base_link/0", frame: 2, xyz: [-0.025184689, 0.041528956, 0.000000003], rotation: [-1.200690556, 1.222358347, -1.222354019], shape: Solid::Cylinder { radius: 0.0408, length: 0.059 } },
    Primitive { name: "bravo_1023_0_base_link/1", frame: 2, xyz: [0.003581075, 0.000207961, 0.014349868], rotation: [-0.000073846, 0.000079329, -1.588677970], shape: Solid::Cylinder { radius: 0.0408, length: 0.0599 } },
    Primitive { name: "bravo_1023_0_joint_link/0", frame: 3, xyz: [-0.038610048, 0.027275132, -0.000000177], rotation: [1.570701555, 0.000000372, 0.000000372], shape: Solid::Cylinder { radius: 0.0408, length: 0.02335 } },
    Primitive { name: "bravo_1023_0_joint_link/1", frame: 3, xyz: [0.002189965, 0.000000225, -0.047300220], rotation: [0.000001555, -0.000000000, 0.000000473], shape: Solid::Cylinder { radius: 0.0408, length: 0.0851 } },
    Primitive { name: "bravo_1023_1_joint_link/0", frame: 4, xyz: [0.000043424, -0.137149780, -0.000093534], rotation: [-0.000003520, 2.221439946, 2.221439908], shape: Solid::Cylinder { radius: 0.0408, length: 0.003 } },
    Primitive { name: "bravo_1038_base_link/0", frame: 4, xyz: [0.000043422, -0.071749780, -0.000093535], rotation: [-0.000003520, 2.221439946, 2.221439908], shape: Solid::Cylinder { radius: 0.0408, length: 0.12535 } },
    Primitive { name: "bravo_1030_base_link/0", frame: 2, xyz: [-0.221486641, 0.045039532, 0.000000195], rotation: [-1.200690556, 1.222358347, -1.222354019], shape: Solid::Cylinder { radius: 0.046, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/1", frame: 2, xyz: [-0.191158151, 0.044497151, 0.000000165], rotation: [-1.200690556, 1.222358347, -1.222354019], shape: Solid::Cylinder { radius: 0.045, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/2", frame: 2, xyz: [-0.160829667, 0.043954770, 0.000000136], rotation: [-1.200690556, 1.222358347, -1.222354019], shape: Solid::Cylinder { radius: 0.044, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/3", frame: 2, xyz: [-0.130501183, 0.043412389, 0.000000106], rotation: [-1.200690556, 1.222358347, -1.222354019], shape: Solid::Cylinder { radius: 0.043, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/4", frame: 2, xyz: [-0.100172699, 0.042870008, 0.000000077], rotation: [-1.200690556, 1.222358347, -1.222354019], shape: Solid::Cylinder { radius: 0.042, length: 0.03033333 } },
    Primitive { name: "bravo_1030_base_link/5", frame: 2, xyz: [-0.069844249, 0.042327628, 0.000000047], rotation: [-1.200690556, 1.222358347, -1.222354019], shape: Solid::Cylinder { radius: 0.041, length: 0.03033333 } },
    Primitive { name: "bravo_finger_jaws_base_link/0", frame: 4, xyz: [0.000042234, 0.005900220, -0.000093536], rotation: [-0.000003520, 2.221439946, 2.221439908], shape: Solid::Cylinder { radius: 0.0355, length: 0.037 } },
    Primitive { name: "bravo_finger_jaws_rs2_300_link/0", frame: 4, xyz: [0.000035362, 0.077200220, 0.000006463], rotation: [-1.466481354, 1.019126282, -1.466387721], shape: Solid::Cuboid([0.124, 0.035, 0.042]) },
    Primitive { name: "bravo_finger_jaws_rs2_301_link/0", frame: 4, xyz: [0.000035363, 0.077200220, -0.000193537], rotation: [-0.943100808, 1.356804696, -0.942972998], shape: Solid::Cuboid([0.124, 0.035, 0.042]) },
];

/// Generated from urdf/reach_alpha_description/urdf/alpha_5_example.urdf, for `alpha5`.
#[rustfmt::skip]
const ALPHA5: [Primitive; 9] = [
    Primitive { name: "alpha_m3_inline_link/0", frame: 0, xyz: [-0.075000000, 0.000000000, -0.000800000], rotation: [0.000000000, 1.570750000, 0.000000000], shape: Solid::Cylinder { radius: 0.02, length: 0.15 } },
    Primitive { name: "alpha_m2_1_1_link/0", frame: 1, xyz: [-0.020000000, -0.033000000, -0.000000000], rotation: [-0.000000000, -2.221441469, -2.221441469], shape: Solid::Cylinder { radius: 0.02, length: 0.066 } },
    Primitive { name: "alpha_m2_joint_link/0", frame: 2, xyz: [-0.075497274, -0.000039813, 0.000000000], rotation: [-1.069940007, -1.404289326, 1.404289326], shape: Solid::Cylinder { radius: 0.02, length: 0.145 } },
    Primitive { name: "alpha_m2_joint_link/1", frame: 2, xyz: [-0.150705308, 0.000000000, 0.000000000], rotation: [-0.000067500, -0.000088593, 1.839434449], shape: Solid::Cylinder { radius: 0.02, length: 0.04 } },
    Primitive { name: "alpha_m2_joint_link/2", frame: 2, xyz: [-0.000000000, 0.000000000, 0.000000000], rotation: [-0.000067500, -0.000088593, 1.839434449], shape: Solid::Cylinder { radius: 0.02, length: 0.04 } },
    Primitive { name: "alpha_m2_1_2_link/0", frame: 3, xyz: [-0.000000000, 0.000000016, -0.016500000], rotation: [-3.141591254, 0.000000526, 0.000000000], shape: Solid::Cylinder { radius: 0.02, length: 0.033 } },
    Primitive { name: "alpha_m1_link/0", frame: 4, xyz: [-0.000000006, 0.092125000, -0.000000005], rotation: [0.516300418, 1.926877516, -1.926877433], shape: Solid::Cylinder { radius: 0.02, length: 0.10975 } },
    Primitive { name: "alpha_standard_jaws_rs1_130_link/0", frame: 4, xyz: [0.003749956, -0.004650000, -0.006495219], rotation: [0.516300418, 1.926877516, -1.926877433], shape: Solid::Cuboid([0.012, 0.03, 0.09]) },
    Primitive { name: "alpha_standard_jaws_rs1_139_link/0", frame: 4, xyz: [-0.003749982, -0.004650000, 0.006495197], rotation: [0.516300418, 1.926877516, -1.926877433], shape: Solid::Cuboid([0.012, 0.03, 0.09]) },
];
