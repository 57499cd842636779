//! Forward kinematics and Jacobians against independent references: closed-form DH products,
//! central finite differences, the thesis's published pose.

mod support;

use std::f64::consts::FRAC_PI_2;

use bravo7::jacobian::{tool_jacobian, tool_jacobians_batch};
use bravo7::kinematics::{all_frame_poses, forward_kinematics, frame_count, tool_poses_batch};
use bravo7::model::dh::{DhConvention, DhRow, DhTable};
use bravo7::random::Rng;
use bravo7::{Data, Error, Frame, JacobianFrame};
use nalgebra::{IsometryMatrix3, Matrix3, Vector3};
use support::*;

const Q_D: [f64; 6] = [0.0, FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, 0.0];

#[test]
fn thesis_fk_at_q_d_is_the_appendix_g_target() {
    let model = bravo7::model::presets::thesis().unwrap();
    let mut data = Data::new(&model);
    let t = forward_kinematics(&model, &mut data, &Q_D).unwrap();
    // Appendix G: D = [[1,0,0,0.2468],[0,0,1,0],[0,-1,0,0.7061]].
    let target_r = Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0);
    assert!((t.translation.vector - Vector3::new(0.2468, 0.0, 0.7061)).amax() < 1e-12, "{}", t.translation.vector);
    assert!((t.rotation.matrix() - target_r).amax() < 1e-12, "{}", t.rotation.matrix());
}

#[test]
fn fk_of_every_frame_equals_closed_form_dh_products() {
    let mut rng = Rng::new(2);
    for (name, table) in preset_tables() {
        let model = bravo7::model::presets::by_name(name).unwrap().unwrap();
        let mut data = Data::new(&model);
        let mut frames = vec![IsometryMatrix3::identity(); frame_count(&model)];
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            let q = random_q(&model, &mut rng);
            all_frame_poses(&model, &mut data, &q, &mut frames).unwrap();
            let (links, tool) = dh_reference_fk(&table, &q);
            worst = worst.max(max_abs_diff(&from_iso(&frames[0]), &from_iso(&table.base)));
            for (i, l) in links.iter().enumerate() {
                worst = worst.max(max_abs_diff(&from_iso(&frames[i + 1]), l));
                worst = worst.max(max_abs_diff(&from_iso(&data.frame_pose(&model, Frame::Link(i))), l));
            }
            worst = worst.max(max_abs_diff(&from_iso(frames.last().unwrap()), &tool));
            worst = worst.max(max_abs_diff(&from_iso(data.tool_pose()), &tool));
        }
        assert!(worst < 1e-12, "{name}: max |FK - DH product| = {worst:e}");
    }
}

#[test]
fn modified_and_prismatic_rows_match_their_closed_forms() {
    let rows = vec![
        DhRow::revolute(0.1, 0.3, 0.0, 0.0),
        DhRow::prismatic(0.05, -0.4, 0.2, FRAC_PI_2),
        DhRow::fixed(0.02, 0.1, 0.03, -0.2),
        DhRow::revolute(-0.07, 1.1, 0.15, -FRAC_PI_2),
        DhRow::prismatic(0.0, 0.2, 0.05, 0.7),
    ];
    let mut rng = Rng::new(3);
    for convention in [DhConvention::Standard, DhConvention::Modified] {
        let mut table = DhTable::new("mixed", convention, rows.clone());
        table.base = IsometryMatrix3::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.2, 0.1, -0.4));
        table.tool = IsometryMatrix3::new(Vector3::new(0.0, 0.0, 0.12), Vector3::new(0.0, -0.3, 0.5));
        let model = table.build().unwrap();
        let mut data = Data::new(&model);
        for _ in 0..200 {
            let mut q = [0.0; 4];
            rng.fill_uniform(&mut q, -2.0, 2.0);
            let t = forward_kinematics(&model, &mut data, &q).unwrap();
            let (links, tool) = dh_reference_fk(&table, &q);
            assert!(max_abs_diff(&from_iso(t), &tool) < 1e-12, "{convention:?}");
            for (i, l) in links.iter().enumerate() {
                assert!(max_abs_diff(&from_iso(&data.frame_pose(&model, Frame::Link(i))), l) < 1e-12);
            }
        }
    }
}

/// Angular velocity ω such that R(q + h) ≈ exp(ω h) R(q), from two rotations by central difference.
fn rotation_rate(r_plus: &Matrix3<f64>, r_minus: &Matrix3<f64>, two_h: f64) -> Vector3<f64> {
    // D = exp(2h ω̂) = I + sin(2h|ω|) K + ...: its skew part is ω̂ · 2h to O(h³). (An axis-angle via
    // acos would lose half the digits at this tiny angle.)
    let d = r_plus * r_minus.transpose();
    Vector3::new(d[(2, 1)] - d[(1, 2)], d[(0, 2)] - d[(2, 0)], d[(1, 0)] - d[(0, 1)]) / (2.0 * two_h)
}

#[test]
fn jacobians_match_central_finite_differences_of_fk() {
    let h = 1e-6;
    let mut rng = Rng::new(4);
    for model in presets() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut fd_data = Data::new(&model);
        let mut worst: f64 = 0.0;
        for _ in 0..1000 {
            let q = random_q(&model, &mut rng);
            let j0 = tool_jacobian(&model, &mut data, &q, JacobianFrame::World).unwrap().clone();
            let tool = *data.tool_pose();
            let je = tool_jacobian(&model, &mut data, &q, JacobianFrame::Tool).unwrap().clone();
            for i in 0..n {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let tp = *forward_kinematics(&model, &mut fd_data, &qp).unwrap();
                let tm = *forward_kinematics(&model, &mut fd_data, &qm).unwrap();
                let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
                let w = rotation_rate(tp.rotation.matrix(), tm.rotation.matrix(), 2.0 * h);
                let rt = tool.rotation.matrix().transpose();
                for k in 0..3 {
                    worst = worst.max((j0[(k, i)] - v[k]).abs()).max((j0[(k + 3, i)] - w[k]).abs());
                    worst = worst.max((je[(k, i)] - (rt * v)[k]).abs()).max((je[(k + 3, i)] - (rt * w)[k]).abs());
                }
            }
        }
        assert!(worst < 1e-8, "{}: max |J - FD| = {worst:e}", model.name());
    }
}

#[test]
fn batches_equal_loops_of_single_calls_and_repeated_calls_are_identical() {
    let mut rng = Rng::new(5);
    for model in presets() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let count = 50;
        let mut qs = Vec::new();
        for _ in 0..count {
            qs.extend(random_q(&model, &mut rng));
        }
        let mut poses = vec![0.0; count * 16];
        let mut jacs = vec![0.0; count * 6 * n];
        tool_poses_batch(&model, &mut data, &qs, &mut poses).unwrap();
        tool_jacobians_batch(&model, &mut data, &qs, JacobianFrame::Tool, &mut jacs).unwrap();
        for k in 0..count {
            let q = &qs[k * n..(k + 1) * n];
            let h = forward_kinematics(&model, &mut data, q).unwrap().to_homogeneous();
            for r in 0..4 {
                for c in 0..4 {
                    assert_eq!(poses[k * 16 + 4 * r + c], h[(r, c)]);
                }
            }
            let j = tool_jacobian(&model, &mut data, q, JacobianFrame::Tool).unwrap().clone();
            let again = tool_jacobian(&model, &mut data, q, JacobianFrame::Tool).unwrap();
            assert_eq!(&j, again);
            for r in 0..6 {
                for c in 0..n {
                    assert_eq!(jacs[k * 6 * n + r * n + c], j[(r, c)]);
                }
            }
        }
    }
}

#[test]
fn bad_inputs_are_named_errors() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let mut data = Data::new(&model);
    assert_eq!(forward_kinematics(&model, &mut data, &[0.0; 5]).unwrap_err(), Error::SizeMismatch { what: "q", expected: 6, got: 5 });
    let e = forward_kinematics(&model, &mut data, &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).unwrap_err();
    assert!(matches!(e, Error::NonFinite { what: "q", index: 2, .. }), "{e:?}");
    assert!(e.to_string().contains("element 2 is NaN"), "{e}");
    let other = bravo7::model::dh::DhTable::new("1R", DhConvention::Standard, vec![DhRow::revolute(0.0, 0.0, 1.0, 0.0)]).build().unwrap();
    let mut small = Data::new(&other);
    assert!(matches!(forward_kinematics(&model, &mut small, &[0.0; 6]), Err(Error::SizeMismatch { expected: 6, got: 1, .. })));
    let mut out = vec![0.0; 16 * 2];
    assert!(matches!(tool_poses_batch(&model, &mut data, &[0.0; 11], &mut out), Err(Error::SizeMismatch { what: "qs", .. })));
    let mut qs = vec![0.0; 12];
    qs[7] = f64::INFINITY;
    assert!(matches!(tool_poses_batch(&model, &mut data, &qs, &mut out), Err(Error::NonFinite { what: "qs", index: 7, .. })));
}

/// Random chains with every kind of consecutive-axis geometry (generic, parallel, intersecting,
/// coincident, nearly parallel) against the naive product of `origin · Rot(axis, q)` transforms.
#[test]
fn arbitrary_chains_match_the_naive_product_of_joint_transforms() {
    use bravo7::model::{JointKind, JointLimits, JointSpec, ModelBuilder};
    use nalgebra::{Rotation3, Translation3, Unit};
    let mut rng = Rng::new(77);
    let random_unit =
        |rng: &mut Rng| Unit::new_normalize(Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)));
    for case in 0..300 {
        let n = 1 + case % 7;
        let mut origins = Vec::new();
        let mut axes = Vec::new();
        let mut kinds = Vec::new();
        for i in 0..n {
            let geometry = (case + i) % 5;
            let rotation = match geometry {
                1 => Rotation3::from_axis_angle(&Vector3::z_axis(), rng.uniform(-3.0, 3.0)), // parallel z
                3 => Rotation3::from_axis_angle(&Vector3::x_axis(), 1e-6),                   // nearly parallel
                _ => Rotation3::from_axis_angle(&random_unit(&mut rng), rng.uniform(-3.0, 3.0)),
            };
            let translation = match geometry {
                2 => Vector3::zeros(),                               // intersecting (or coincident when also parallel)
                4 => Vector3::new(0.0, 0.0, rng.uniform(-0.3, 0.3)), // along the previous axis
                _ => Vector3::new(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)),
            };
            origins.push(IsometryMatrix3::from_parts(Translation3::from(translation), rotation));
            axes.push(if geometry == 0 { random_unit(&mut rng).into_inner() } else { Vector3::z() });
            kinds.push(if (case + i) % 4 == 3 { JointKind::Prismatic } else { JointKind::Revolute });
        }
        let tool = IsometryMatrix3::new(Vector3::new(0.01, 0.02, 0.1), Vector3::new(0.3, 0.2, 0.1));
        let mut b = ModelBuilder::new("random");
        for i in 0..n {
            let spec = JointSpec { name: format!("j{i}"), kind: kinds[i], axis: axes[i], continuous: false, limits: JointLimits::NONE };
            b = b.joint(spec, origins[i], IsometryMatrix3::identity());
        }
        let model = b.tool(tool).build().unwrap();
        let mut data = Data::new(&model);
        for _ in 0..20 {
            let q: Vec<f64> = (0..n).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let mut expected = IsometryMatrix3::identity();
            for i in 0..n {
                let axis = Unit::new_normalize(axes[i]);
                let motion = match kinds[i] {
                    JointKind::Revolute => IsometryMatrix3::from_parts(Translation3::identity(), Rotation3::from_axis_angle(&axis, q[i])),
                    JointKind::Prismatic => {
                        IsometryMatrix3::from_parts(Translation3::from(axis.into_inner() * q[i]), Rotation3::identity())
                    }
                };
                expected = expected * origins[i] * motion;
                let link = data_link_after(&model, &mut data, &q, i);
                assert!(max_abs_diff(&from_iso(&link), &from_iso(&expected)) < 1e-12, "case {case} joint {i}");
            }
            let got = forward_kinematics(&model, &mut data, &q).unwrap();
            assert!(max_abs_diff(&from_iso(got), &from_iso(&(expected * tool))) < 1e-12, "case {case}");
        }
    }
}

fn data_link_after(model: &bravo7::Model, data: &mut Data, q: &[f64], i: usize) -> IsometryMatrix3<f64> {
    forward_kinematics(model, data, q).unwrap();
    data.frame_pose(model, Frame::Link(i))
}
