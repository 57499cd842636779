//! The presets against what the manufacturer's documents themselves allow, and against the URDFs.

mod support;

use std::f64::consts::{FRAC_PI_2, PI};

use bravo7::kinematics::forward_kinematics;
use bravo7::model::dh::{rot_x, rot_z, translation};
use bravo7::model::inertia::{parallel_axis, tensor_from_solidworks, Inertia};
use bravo7::model::presets::{self, KD_2020_BODIES, KD_2022_BODIES, KD_2022_ILINK_KG_MM2};
use bravo7::model::urdf;
use bravo7::random::Rng;
use bravo7::{Data, Frame};
use nalgebra::{IsometryMatrix3, Matrix3, Vector3};
use support::{random_q, reference_file, MK1_URDF, MK2_URDF};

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

#[test]
fn v2_icom_and_ilink_columns_agree_to_one_and_a_half_percent_with_solidworks_signs() {
    // ILink = ICOM + m(|c|²E − ccᵀ) in tensor convention. The printed tables agree to within 1 % of
    // each tensor's largest entry (worst: body 0, 0.99 %; COMs are printed to 1 mm only); read with
    // the opposite product sign they disagree by several percent for most bodies.
    let mismatch = |b: &presets::DocumentBody, ilink: &[f64; 9], convert: fn(&Matrix3<f64>) -> Matrix3<f64>| {
        let c = Vector3::from(b.com_mm);
        let predicted = convert(&Matrix3::from_row_slice(&b.inertia_kg_mm2)) + parallel_axis(b.mass, &c);
        let given = convert(&Matrix3::from_row_slice(ilink));
        (predicted - given).amax() / given.amax()
    };
    let mut opposite_fails = 0;
    for (k, (b, ilink)) in KD_2022_BODIES.iter().zip(KD_2022_ILINK_KG_MM2.iter()).enumerate() {
        let rel = mismatch(b, ilink, tensor_from_solidworks);
        assert!(rel < 0.015, "body {k}: ICOM and ILink disagree by {:.2} %", 100.0 * rel);
        opposite_fails += (mismatch(b, ilink, |m| *m) >= 0.015) as usize;
    }
    assert!(opposite_fails >= 5, "{opposite_fails}");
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
}

#[test]
fn every_com_and_cob_lies_within_the_arm_and_the_jaws_are_long_along_the_jaw_axis() {
    for model in [presets::bravo7().unwrap(), presets::bravo7_mk2().unwrap()] {
        let mut data = Data::new(&model);
        let mut rng = Rng::new(9);
        let q = random_q(&model, &mut rng);
        forward_kinematics(&model, &mut data, &q).unwrap();
        let jaw_base = data.frame_pose(&model, Frame::Link(5));
        let tip = *data.tool_pose();
        let jaw_axis = (tip.translation.vector - jaw_base.translation.vector).normalize();
        let jaws = &model.bodies()[7];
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
    // The upper arm (body 2) has its COM along the arm, between the shoulder and the elbow: in its
    // link frame {2} (at the elbow, x along the arm) the COM has negative x within the 0.29 m link.
    for model in [presets::bravo7().unwrap(), presets::bravo7_mk2().unwrap()] {
        let upper = &model.bodies()[2];
        assert!(upper.inertia.com.x < -0.05 && upper.inertia.com.x > -0.29, "{}: {}", model.name(), upper.inertia.com);
    }
}

/// The manufacturer's URDF link for the jaw base, compared with DH link frame 6.
fn compare_with_urdf(
    model: &bravo7::Model,
    urdf_path: &std::path::Path,
    base_from_dh0: IsometryMatrix3<f64>,
    jaw_from_dh6: IsometryMatrix3<f64>,
    use_encoder_map: bool,
    seed: u64,
) -> (f64, f64) {
    let arm = urdf::from_urdf_file(urdf_path, Some("base_link"), Some("bravo_jaws_base_link")).unwrap();
    assert_eq!(arm.dof(), 6);
    let names: Vec<&str> = arm.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["bravo_axis_g", "bravo_axis_f", "bravo_axis_e", "bravo_axis_d", "bravo_axis_c", "bravo_axis_b"]);
    let (mut da, mut dm) = (Data::new(&arm), Data::new(model));
    let mut rng = Rng::new(seed);
    let (mut worst_pos, mut worst_rot): (f64, f64) = (0.0, 0.0);
    let mut q = [0.0; 6];
    for _ in 0..2000 {
        let reading = random_q(&arm, &mut rng);
        if use_encoder_map {
            model.encoder().unwrap().to_model(&reading, &mut q).unwrap();
        } else {
            q.copy_from_slice(&reading);
        }
        let t_urdf = *forward_kinematics(&arm, &mut da, &reading).unwrap() * jaw_from_dh6;
        forward_kinematics(model, &mut dm, &q).unwrap();
        let t_dh = base_from_dh0 * dm.frame_pose(model, Frame::Link(5));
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
