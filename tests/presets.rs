//! The presets against what the manufacturer's documents themselves allow, and against the URDFs.

mod support;

use std::f64::consts::{FRAC_PI_2, PI};

use bravo7::kinematics::forward_kinematics;
use bravo7::model::dh::{rot_x, rot_z, translation};
use bravo7::model::inertia::{parallel_axis, tensor_from_solidworks, Inertia};
use bravo7::model::presets::{
    self, ALPHA5_BODIES, ALPHA5_ILINK_KG_MM2, KD_2020_BODIES, KD_2022_BODIES, KD_2022_FT_BODY, KD_2022_FT_ILINK_KG_MM2,
    KD_2022_ILINK_KG_MM2,
};
use bravo7::model::urdf;
use bravo7::random::Rng;
use bravo7::{Data, Frame};
use nalgebra::{IsometryMatrix3, Matrix3, Vector3};
use support::{random_q, reference_file, ALPHA5_URDF, BRAVO5_MK2_URDF, MK1_URDF, MK2_URDF};

fn m(rows: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(rows) * 1e-6
}

#[test]
fn the_2020_tensors_are_physical_only_as_solidworks_tensors_about_the_frame_origin() {
    let mut standard_failures = 0;
    for (k, b) in KD_2020_BODIES.iter().enumerate() {
        let com = Vector3::from(b.com_mm) * 1e-3;
        let chosen = Inertia::from_origin_tensor(b.mass, com, tensor_from_solidworks(&m(&b.inertia_kg_mm2)));
        chosen.validate(&format!("2020 body {k}")).unwrap();
        let standard_signs = Inertia::from_origin_tensor(b.mass, com, m(&b.inertia_kg_mm2));
        standard_failures += standard_signs.validate("alt").is_err() as usize;
    }
    // Read with standard product signs, bodies 1..5 are not positive definite about the COM.
    assert_eq!(standard_failures, 5);
}

/// `max |ICOM + m(|c|²E − ccᵀ) − ILink| / max |ILink|` of a printed row, both tensors read through
/// `convert` (the SolidWorks product sign, or none).
fn ilink_mismatch(b: &presets::DocumentBody, ilink: &[f64; 9], convert: fn(&Matrix3<f64>) -> Matrix3<f64>) -> f64 {
    let c = Vector3::from(b.com_mm);
    let predicted = convert(&Matrix3::from_row_slice(&b.inertia_kg_mm2)) + parallel_axis(b.mass, &c);
    let given = convert(&Matrix3::from_row_slice(ilink));
    (predicted - given).amax() / given.amax()
}

#[test]
fn v2_icom_and_ilink_columns_agree_to_one_and_a_half_percent_with_solidworks_signs() {
    // ILink = ICOM + m(|c|²E − ccᵀ) in tensor convention. The printed tables agree to within 1 % of
    // each tensor's largest entry (worst: body 0, 0.99 %; COMs are printed to 1 mm only); read with
    // the opposite product sign they disagree by several percent for most bodies.
    let mut opposite_fails = 0;
    for (k, (b, ilink)) in KD_2022_BODIES.iter().zip(KD_2022_ILINK_KG_MM2.iter()).enumerate() {
        let rel = ilink_mismatch(b, ilink, tensor_from_solidworks);
        assert!(rel < 0.015, "body {k}: ICOM and ILink disagree by {:.2} %", 100.0 * rel);
        opposite_fails += (ilink_mismatch(b, ilink, |m| *m) >= 0.015) as usize;
    }
    assert!(opposite_fails >= 5, "{opposite_fails}");
    // The force-torque assembly: 0.44 % (its COM is printed to 1 mm: 153.5 mm would close the gap).
    let ft = ilink_mismatch(&KD_2022_FT_BODY, &KD_2022_FT_ILINK_KG_MM2, tensor_from_solidworks);
    assert!(ft < 0.005, "FT assembly: {:.2} %", 100.0 * ft);
}

#[test]
fn alpha_icom_and_ilink_columns_agree_to_one_percent_with_solidworks_signs() {
    // Measured worst 0.63 % (body 0; the others ≤ 0.22 %). Read with the opposite product sign all
    // five disagree by 1.4 % to 40 %.
    let mut opposite_fails = 0;
    for (k, (b, ilink)) in ALPHA5_BODIES.iter().zip(ALPHA5_ILINK_KG_MM2.iter()).enumerate() {
        let rel = ilink_mismatch(b, ilink, tensor_from_solidworks);
        assert!(rel < 0.01, "Alpha body {k}: ICOM and ILink disagree by {:.3} %", 100.0 * rel);
        opposite_fails += (ilink_mismatch(b, ilink, |m| *m) >= 0.01) as usize;
    }
    assert_eq!(opposite_fails, 5);
}

#[test]
fn every_preset_validates_and_masses_match_the_documents_and_the_manual() {
    let thesis = presets::thesis().unwrap();
    assert_eq!(thesis.bodies().len(), 6);
    assert!((thesis.total_mass() - 8.09).abs() < 1e-12);
    let b7 = presets::bravo7().unwrap();
    let mk2 = presets::bravo7_mk2().unwrap();
    assert_eq!(b7.bodies().len(), 8);
    assert_eq!(mk2.bodies().len(), 8);
    // Integration manual: 9 kg in air, 4.5 kg in (fresh) water. The 2020 tables give 9.60 kg and
    // 5.31 L (4.29 kg apparent in water); V2.0 gives 10.95 kg and 5.62 L (5.33 kg).
    let volume = |m: &bravo7::Model| m.bodies().iter().map(|b| b.volume).sum::<f64>();
    assert!((b7.total_mass() - 9.60).abs() < 1e-12);
    assert!((volume(&b7) - 5.31e-3).abs() < 1e-12);
    assert!((b7.total_mass() - 9.0).abs() / 9.0 < 0.10);
    assert!((b7.total_mass() - 1000.0 * volume(&b7) - 4.5).abs() / 4.5 < 0.10);
    assert!((mk2.total_mass() - 10.95).abs() < 1e-12);
    assert!((volume(&mk2) - 5.62e-3).abs() < 1e-12);
    // With the force-torque sensor: link 6 (1.09 kg, 0.53 L) becomes the assembly (1.35 kg, 0.74 L).
    let ft = presets::bravo7_mk2_ft().unwrap();
    assert_eq!(ft.bodies().len(), 8);
    assert!((ft.total_mass() - 11.21).abs() < 1e-12);
    assert!((volume(&ft) - 5.83e-3).abs() < 1e-12);
    // Bravo 5 (V2.0 Tables 8, 10): 8.29 kg, 4.59 L; the manual says 7.5 kg in air and 4 kg in water
    // (the tables' 8.29 − 4.59 = 3.70 kg): 10.5 % and 7.5 % from the manual, as for the Bravo 7.
    let b5 = presets::bravo5_mk2().unwrap();
    assert_eq!((b5.dof(), b5.bodies().len()), (4, 6));
    assert!((b5.total_mass() - 8.29).abs() < 1e-12);
    assert!((volume(&b5) - 4.59e-3).abs() < 1e-12);
    assert!((b5.total_mass() - 7.5).abs() / 7.5 < 0.11);
    assert!((b5.total_mass() - 1000.0 * volume(&b5) - 4.0).abs() / 4.0 < 0.10);
    // Alpha 5 (Alpha V7 Tables 2, 3): 1.272 kg and 0.573 L.
    let a5 = presets::alpha5().unwrap();
    assert_eq!((a5.dof(), a5.bodies().len()), (4, 5));
    assert!((a5.total_mass() - 1.272).abs() < 1e-12);
    assert!((volume(&a5) - 0.573e-3).abs() < 1e-12);
}

#[test]
fn the_new_presets_take_their_bodies_from_the_documents_rows() {
    // The FT variant differs from the MK2 only in link 6 and its wrist row's d (−224.16 → −284.16 mm).
    let (mk2, ft) = (presets::bravo7_mk2().unwrap(), presets::bravo7_mk2_ft().unwrap());
    for k in [0, 1, 2, 3, 4, 5, 7] {
        assert_eq!(mk2.bodies()[k].inertia, ft.bodies()[k].inertia, "body {k}");
    }
    assert!((ft.bodies()[6].inertia.mass - 1.35).abs() < 1e-15);
    let d = |m: &bravo7::Model| m.dh_table().unwrap().rows[6].d;
    assert!((d(&mk2) - d(&ft) - 0.060).abs() < 1e-12);
    // The Bravo 5's wrist and jaws are the Bravo 7's last two bodies in the same frames; its base,
    // shoulder and upper arm the Bravo 7's first three (the 41.0 mm base row vs 41.45 mm moves none
    // of them: bodies are in their own frames).
    let b5 = presets::bravo5_mk2().unwrap();
    for (k5, k7) in [(0, 0), (1, 1), (2, 2), (3, 5), (5, 7)] {
        let (a, b) = (&b5.bodies()[k5].inertia, &mk2.bodies()[k7].inertia);
        assert!((a.mass - b.mass).abs() < 1e-15 && (a.inertia_com - b.inertia_com).amax() < 1e-15, "Bravo 5 body {k5}");
    }
    // Body 4 (the wrist roll link) sits in a link frame turned by the Bravo 5's α = −π/2 where the
    // Bravo 7's last row has +π/2, and 0.04 mm further (d −224.2 vs −224.16 mm): same mass, the same
    // principal moments.
    let (a, b) = (&b5.bodies()[4].inertia, &mk2.bodies()[6].inertia);
    let moments = |i: &Inertia| {
        let mut e: Vec<f64> = i.inertia_com.symmetric_eigenvalues().iter().copied().collect();
        e.sort_by(f64::total_cmp);
        e
    };
    assert!((a.mass - b.mass).abs() < 1e-15);
    assert!(moments(a).iter().zip(moments(b)).all(|(x, y)| (x - y).abs() < 1e-12));
}

#[test]
fn every_com_and_cob_lies_within_the_arm_and_the_jaws_are_long_along_the_jaw_axis() {
    let with_jaw_bodies = [presets::bravo7(), presets::bravo7_mk2(), presets::bravo7_mk2_ft(), presets::bravo5_mk2()];
    for model in with_jaw_bodies.map(|m| m.unwrap()) {
        let last = model.dof() - 1;
        let mut data = Data::new(&model);
        let mut rng = Rng::new(9);
        let q = random_q(&model, &mut rng);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let jaw_base = data.frame_pose(&model, Frame::Link(last));
        let tip = *data.tool_pose();
        let jaw_axis = (tip.translation.vector - jaw_base.translation.vector).normalize();
        let jaws = model.bodies().last().unwrap();
        // Axis of least inertia of the closed jaws, in the world.
        let e = jaws.inertia.inertia_com.symmetric_eigen();
        let k = e.eigenvalues.imin();
        let least = jaw_base.rotation * e.eigenvectors.column(k).into_owned();
        assert!(least.dot(&jaw_axis).abs() > 0.99, "{}: jaws' least-inertia axis {least} vs jaw axis {jaw_axis}", model.name());
        // The jaws' COM sits between the jaw base and the tip (within the 120 mm jaws, ±5 mm).
        let com_world = jaw_base * nalgebra::Point3::from(jaws.inertia.com);
        let along = (com_world.coords - jaw_base.translation.vector).dot(&jaw_axis);
        assert!((-0.005..0.125).contains(&along), "{}: jaws COM {along} m along the jaws", model.name());
        // Every body's COM within 0.35 m of its link frame's origin (the longest link is ~0.29 m).
        for b in model.bodies() {
            assert!(b.inertia.com.norm() < 0.35 && b.center_of_buoyancy.norm() < 0.35, "{}", b.name);
        }
    }
    // The Alpha 5's last body carries its jaws: its axis of least inertia runs along the forearm (the
    // last joint's axis, z of the link frame before the last joint), its COM and centre of buoyancy
    // ~0.1 m along it towards the jaws; every COM within 0.16 m (its longest link, a1 = 150.7 mm).
    let alpha = presets::alpha5().unwrap();
    let wrist = &alpha.bodies()[4];
    let e = wrist.inertia.inertia_com.symmetric_eigen();
    let in_wrist_frame = e.eigenvectors.column(e.eigenvalues.imin()).into_owned();
    let mut data = Data::new(&alpha);
    let q = random_q(&alpha, &mut Rng::new(10));
    forward_kinematics(&alpha, &mut data, &q).unwrap();
    let (before, after) = (data.frame_pose(&alpha, Frame::Link(2)), data.frame_pose(&alpha, Frame::Link(3)));
    let forearm = (after.translation.vector - before.translation.vector).normalize();
    assert!((after.rotation * in_wrist_frame).dot(&forearm).abs() > 0.99);
    let com_world = after * nalgebra::Point3::from(wrist.inertia.com);
    let along = (com_world.coords - before.translation.vector).dot(&forearm);
    assert!((0.05..0.18).contains(&along), "Alpha wrist COM {along} m along the forearm");
    for b in alpha.bodies() {
        assert!(b.inertia.com.norm() < 0.16 && b.center_of_buoyancy.norm() < 0.16, "{}", b.name);
    }
    // The upper arm (body 2) has its COM along the arm, between the shoulder and the elbow: in its
    // link frame {2} (at the elbow, x along the arm) the COM has negative x within the 0.29 m link.
    for model in [presets::bravo7().unwrap(), presets::bravo7_mk2().unwrap()] {
        let upper = &model.bodies()[2];
        assert!(upper.inertia.com.x < -0.05 && upper.inertia.com.x > -0.29, "{}: {}", model.name(), upper.inertia.com);
    }
}

const BRAVO7_URDF_JOINTS: [&str; 6] = ["bravo_axis_g", "bravo_axis_f", "bravo_axis_e", "bravo_axis_d", "bravo_axis_c", "bravo_axis_b"];

/// The manufacturer's URDF link for the jaw base, compared with the model's last link frame.
fn compare_with_urdf(
    model: &bravo7::Model,
    urdf_path: &std::path::Path,
    base_from_dh0: IsometryMatrix3<f64>,
    jaw_from_dh6: IsometryMatrix3<f64>,
    use_encoder_map: bool,
    seed: u64,
) -> (f64, f64) {
    compare_with_urdf_chain(
        model,
        urdf_path,
        "bravo_jaws_base_link",
        &BRAVO7_URDF_JOINTS,
        base_from_dh0,
        jaw_from_dh6,
        use_encoder_map,
        None,
        seed,
    )
}

/// [`compare_with_urdf`] for any chain: the URDF from `base_link` to `jaw_link`, whose joints must
/// be `joints`; worst jaw-base position (m) and rotation (rad) difference over 2000 random readings.
/// `flip` (one sign per joint) multiplies each reading before it is mapped: a deliberately wrong map.
#[allow(clippy::too_many_arguments)]
fn compare_with_urdf_chain(
    model: &bravo7::Model,
    urdf_path: &std::path::Path,
    jaw_link: &str,
    joints: &[&str],
    base_from_dh0: IsometryMatrix3<f64>,
    jaw_from_last: IsometryMatrix3<f64>,
    use_encoder_map: bool,
    flip: Option<&[f64]>,
    seed: u64,
) -> (f64, f64) {
    let arm = urdf::from_urdf_file(urdf_path, Some("base_link"), Some(jaw_link)).unwrap();
    assert_eq!(arm.dof(), model.dof());
    let names: Vec<&str> = arm.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, joints);
    let (mut da, mut dm) = (Data::new(&arm), Data::new(model));
    let mut rng = Rng::new(seed);
    let (mut worst_pos, mut worst_rot): (f64, f64) = (0.0, 0.0);
    let mut q = vec![0.0; model.dof()];
    for _ in 0..2000 {
        let reading = random_q(&arm, &mut rng);
        let mut mapped = reading.clone();
        if let Some(f) = flip {
            mapped.iter_mut().zip(f).for_each(|(r, s)| *r *= s);
        }
        if use_encoder_map {
            model.encoder().unwrap().to_model(&mapped, &mut q).unwrap();
        } else {
            q.copy_from_slice(&reading);
        }
        let t_urdf = *forward_kinematics(&arm, &mut da, &reading).unwrap() * jaw_from_last;
        forward_kinematics(model, &mut dm, &q).unwrap();
        let t_dh = base_from_dh0 * dm.frame_pose(model, Frame::Link(model.dof() - 1));
        worst_pos = worst_pos.max((t_urdf.translation.vector - t_dh.translation.vector).norm());
        worst_rot = worst_rot.max((t_urdf.rotation.inverse() * t_dh.rotation).angle());
    }
    (worst_pos, worst_rot)
}

#[test]
fn mk1_urdf_matches_bravo7_through_the_encoder_map_within_the_documents_length_differences() {
    let Some(mk1) = reference_file(MK1_URDF) else { return };
    let model = presets::bravo7().unwrap();
    // DH frame 0 sits on axis g, 36.8 mm below the URDF's shoulder height minus d0, with the URDF's axes;
    // DH frame 6 is the URDF jaw base link turned by Rz(π/2).
    let base = translation(0.0665, 0.0, 0.0368);
    let jaw = rot_z(FRAC_PI_2);
    let (pos, rot) = compare_with_urdf(&model, &mk1, base, jaw, true, 11);
    // Measured: 9.5 mm at most (the URDF's link lengths differ from the table by 1–3.5 mm); the
    // rotation differs only by the URDF's rounded π (3.14159): < 0.01°.
    assert!(pos < 0.012, "max jaw-base position difference {pos} m");
    assert!(rot < 0.01_f64.to_radians(), "max rotation difference {} deg", rot.to_degrees());
    // Without the encoder map (q = readings) the poses are far apart: the map is what makes them agree.
    let (pos_wrong, _) = compare_with_urdf(&model, &mk1, base, jaw, false, 11);
    assert!(pos_wrong > 0.1, "{pos_wrong}");
}

#[test]
fn mk2_urdf_matches_bravo7_mk2_with_the_identity_encoder_map() {
    let Some(mk2) = reference_file(MK2_URDF) else { return };
    let model = presets::bravo7_mk2().unwrap();
    let base = translation(-0.0010, 0.0, -0.00643);
    let jaw = rot_x(FRAC_PI_2) * rot_z(FRAC_PI_2);
    let (pos, rot) = compare_with_urdf(&model, &mk2, base, jaw, true, 12);
    // Measured: 18.7 mm at most (the MK2 URDF's forearm is 8.8 mm shorter than the V2.0 table's).
    assert!(pos < 0.020, "max jaw-base position difference {pos} m");
    assert!(rot < 0.01_f64.to_radians(), "max rotation difference {} deg", rot.to_degrees());
    let enc = model.encoder().unwrap();
    assert_eq!(enc.sign, vec![1.0; 6]);
    assert_eq!(enc.offset, vec![0.0; 6]);
}

#[test]
fn bravo5_urdf_matches_bravo5_mk2_with_the_identity_encoder_map() {
    let Some(path) = reference_file(BRAVO5_MK2_URDF) else { return };
    let model = presets::bravo5_mk2().unwrap();
    // The same base offset as the Bravo 7 MK2's; the jaw base link is the last link frame turned by
    // Rx(−π/2)·Rz(−π/2) (the Bravo 5's last row has α = −π/2 where the Bravo 7's has +π/2).
    let base = translation(-0.0010, 0.0, -0.00643);
    let jaw = rot_x(-FRAC_PI_2) * rot_z(-FRAC_PI_2);
    let joints = ["bravo_axis_e", "bravo_axis_d", "bravo_axis_c", "bravo_axis_b"];
    let (pos, rot) = compare_with_urdf_chain(&model, &path, "bravo_jaws_base_link", &joints, base, jaw, true, None, 13);
    // Measured: 10.4 mm at most (the URDF's links are a few mm off the table's, as for the Bravo 7);
    // the rotations agree but for the URDF's rounded π/2 (1.5707).
    assert!(pos < 0.012, "max jaw-base position difference {pos} m");
    assert!(rot < 0.01_f64.to_radians(), "max rotation difference {} deg", rot.to_degrees());
    assert_eq!(model.encoder().unwrap().sign, vec![1.0; 4]);
    // A wrong map (the shoulder's sign flipped) is far off: the comparison can fail.
    let flip = [1.0, -1.0, 1.0, 1.0];
    let (pos_wrong, _) = compare_with_urdf_chain(&model, &path, "bravo_jaws_base_link", &joints, base, jaw, true, Some(&flip), 13);
    assert!(pos_wrong > 0.1, "{pos_wrong}");
}

#[test]
fn alpha_urdf_matches_alpha5_with_the_identity_encoder_map() {
    let Some(path) = reference_file(ALPHA5_URDF) else { return };
    let model = presets::alpha5().unwrap();
    // DH frame {0} is 0.8 mm above the URDF's base link; the last link frame (where the document puts
    // the end effector, 180 mm past the elbow) is 47.25 mm beyond the URDF's jaw base link along the
    // jaws and turned about them by 150° (the URDF's wrist has a 120° rpy, the table a π/2 offset).
    let base = translation(0.0, 0.0, 0.0008);
    let jaw = translation(0.0, 0.0, 0.04725) * rot_z(5.0 * PI / 6.0) * rot_x(-FRAC_PI_2);
    let joints = ["alpha_axis_e", "alpha_axis_d", "alpha_axis_c", "alpha_axis_b"];
    let (pos, rot) = compare_with_urdf_chain(&model, &path, "alpha_jaws_base_link", &joints, base, jaw, true, None, 14);
    let (pos_wrong, _) =
        compare_with_urdf_chain(&model, &path, "alpha_jaws_base_link", &joints, base, jaw, true, Some(&[1.0, 1.0, -1.0, 1.0]), 14);
    assert!(pos_wrong > 0.05, "{pos_wrong}");
    // Measured: the Alpha URDF and table agree to the URDF's rounding (its π as 3.14159, 2π/3 as
    // 2.09439, π/2 as 1.5707): 1.3 µm and 0.0004°.
    assert!(pos < 1e-5, "max jaw-base position difference {pos} m");
    assert!(rot < 0.001_f64.to_radians(), "max rotation difference {} deg", rot.to_degrees());
    // The limits are the URDF's.
    let arm = urdf::from_urdf_file(&path, Some("base_link"), Some("alpha_jaws_base_link")).unwrap();
    for (a, m) in arm.joints().iter().zip(model.joints()) {
        assert_eq!(
            (a.limits.lower, a.limits.upper, a.limits.velocity, a.limits.effort),
            (m.limits.lower, m.limits.upper, m.limits.velocity, m.limits.effort)
        );
    }
}

#[test]
fn encoder_maps_round_trip() {
    let model = presets::bravo7().unwrap();
    let enc = model.encoder().unwrap();
    let reading = [1.0, 2.0, 0.5, 3.0, 1.5, -2.0];
    let mut q = [0.0; 6];
    let mut back = [0.0; 6];
    enc.to_model(&reading, &mut q).unwrap();
    assert_eq!(q, [-1.0, 2.0, 0.5, 3.0 - PI, 1.5, -2.0]);
    enc.to_reading(&q, &mut back).unwrap();
    for i in 0..6 {
        assert!((back[i] - reading[i]).abs() < 1e-15);
    }
    // The bravo7 limits are the MK1 URDF's mapped through the encoder map.
    let Some(mk1) = reference_file(MK1_URDF) else { return };
    let arm = urdf::from_urdf_file(mk1, Some("base_link"), Some("bravo_jaws_base_link")).unwrap();
    for i in 0..5 {
        let (lo, hi) = (arm.joints()[i].limits.lower, arm.joints()[i].limits.upper);
        let (a, b) = (enc.sign[i] * lo + enc.offset[i], enc.sign[i] * hi + enc.offset[i]);
        let l = &model.joints()[i].limits;
        assert!((l.lower - a.min(b)).abs() < 1e-15 && (l.upper - a.max(b)).abs() < 1e-15, "joint {i}");
    }
    assert!(model.joints()[5].limits.lower.is_infinite() && arm.joints()[5].continuous);
}

#[test]
fn a_joint_is_continuous_exactly_when_it_has_no_end_stops_and_the_urdf_export_says_so() {
    for model in support::presets() {
        let exported = urdf::from_urdf_str(&model.to_urdf(), Some("base_link"), Some("tool")).unwrap();
        for (j, back) in model.joints().iter().zip(exported.joints()) {
            let unlimited = j.limits.lower == f64::NEG_INFINITY && j.limits.upper == f64::INFINITY;
            assert_eq!(j.continuous, unlimited, "{} {}", model.name(), j.name);
            assert_eq!(back.continuous, j.continuous, "{} {}: the URDF export disagrees", model.name(), j.name);
        }
    }
    // The wrist roll of the Bravos is the only continuous joint of the manufacturer's presets.
    let wrist_only: Vec<bool> = presets::bravo7().unwrap().joints().iter().map(|j| j.continuous).collect();
    assert_eq!(wrist_only, [false, false, false, false, false, true]);
    assert!(presets::alpha5().unwrap().joints().iter().all(|j| !j.continuous));
}

/// Every preset carries its document's actuators, written here as the documents print them (V2.0
/// Tables 6 and 12: K_t per actuator, gear ratio 120; Alpha V7 Table 4: K_t and G_r), and a model
/// keeps them whatever its name or environment; a URDF model has none, and a wrong table is refused.
#[test]
fn each_preset_carries_its_documents_actuators() {
    let bravo7_kt = [0.222, 0.222, 0.215, 0.215, 0.215, 0.209];
    let cases: Vec<(&str, Vec<(f64, f64)>)> = vec![
        ("thesis", bravo7_kt.iter().map(|k| (*k, 120.0)).collect()),
        ("bravo7", bravo7_kt.iter().map(|k| (*k, 120.0)).collect()),
        ("bravo7_mk2", bravo7_kt.iter().map(|k| (*k, 120.0)).collect()),
        ("bravo7_mk2_ft", bravo7_kt.iter().map(|k| (*k, 120.0)).collect()),
        ("bravo5_mk2", vec![(0.222, 120.0), (0.222, 120.0), (0.215, 120.0), (0.209, 120.0)]),
        ("alpha5", vec![(0.0134, 1754.4), (0.0134, 1754.4), (0.0134, 1754.4), (0.0271, 340.4)]),
    ];
    for (name, table) in cases {
        let model = presets::by_name(name).unwrap().unwrap();
        let actuators = model.actuators().unwrap_or_else(|| panic!("{name} has no actuators"));
        assert_eq!(actuators.len(), table.len(), "{name}");
        for (a, (kt, g)) in actuators.iter().zip(&table) {
            assert_eq!((a.torque_constant, a.gear_ratio), (*kt, *g), "{name}");
        }
        let renamed = model.clone().with_name("my arm").with_medium(bravo7::model::Medium::sea_water()).unwrap();
        let per_amp = renamed.torque_per_amp().unwrap();
        for (k, (kt, g)) in per_amp.iter().zip(&table) {
            assert!((k - kt * g).abs() < 1e-12, "{name}: {k} N·m/A against {kt} × {g}");
        }
    }
    let urdf_model = urdf::from_urdf_str(&presets::bravo7().unwrap().to_urdf(), None, Some("tool")).unwrap();
    assert!(urdf_model.actuators().is_none() && urdf_model.torque_per_amp().is_none());
    let model = presets::bravo7().unwrap();
    let short = vec![bravo7::model::Actuator { torque_constant: 0.2, gear_ratio: 120.0 }; 5];
    let error = model.clone().with_actuators(Some(short)).unwrap_err().to_string();
    assert!(error.contains("actuators") && error.contains("expected 6") && error.contains("got 5"), "{error}");
    let mut bad = vec![bravo7::model::Actuator { torque_constant: 0.2, gear_ratio: 120.0 }; 6];
    bad[2].gear_ratio = f64::NAN;
    let error = model.with_actuators(Some(bad)).unwrap_err().to_string();
    assert!(error.contains("joint 2's gear ratio") && error.contains("NaN"), "{error}");
}
