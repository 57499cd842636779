//! Proof of "no heap allocation in hot calls": a counting global allocator around every hot call,
//! after setup (Model and Data built, inputs and outputs allocated).

mod support;

use bravo7::jacobian::{tool_jacobian, tool_jacobians_batch};
use bravo7::kinematics::{all_frame_poses, all_frame_poses_batch, forward_kinematics, frame_count, tool_poses_batch};
use bravo7::random::Rng;
use bravo7::{Data, Frame, JacobianFrame};
use nalgebra::IsometryMatrix3;

#[path = "support/counting_allocator.rs"]
mod counting_allocator;
use counting_allocator::allocations_during;

#[test]
fn the_counter_sees_allocations() {
    assert!(allocations_during(|| drop(std::hint::black_box(vec![1u8; 10]))) >= 1);
}

#[test]
fn dynamics_and_regressor_calls_never_allocate_in_air_water_with_payload_and_friction() {
    use bravo7::dynamics::*;
    use bravo7::jacobian::tool_acceleration_bias;
    use bravo7::model::{Medium, Payload};
    use bravo7::sim::step_derivatives;
    use bravo7::sim::Integrator::{ImplicitEuler, Rk4, SemiImplicitEuler};
    use nalgebra::{Vector3, Vector6};
    for base in support::presets().into_iter().chain(support::unusual_models()) {
        let mut wet = base.clone();
        wet = wet.with_medium(Medium { current: Vector3::new(0.2, 0.1, 0.0), ..Medium::sea_water() }).unwrap();
        wet = wet.with_payload(Some(Payload::point_mass(0.5, Vector3::new(0.0, 0.0, 0.05)))).unwrap();
        for model in [base.clone(), wet] {
            let n = model.dof();
            let mut data = Data::new(&model);
            let mut rng = Rng::new(2);
            let states: Vec<[Vec<f64>; 3]> = (0..32)
                .map(|_| [support::random_q(&model, &mut rng), support::random_q(&model, &mut rng), support::random_q(&model, &mut rng)])
                .collect();
            let fext = vec![Vector6::new(1.0, 2.0, 3.0, 0.1, 0.2, 0.3); n + 1];
            let p = parameter_count(&model);
            let mut y = nalgebra::DMatrix::zeros(n, p);
            let mut y_rows = vec![0.0; n * p];
            let used = allocations_during(|| {
                for [q, v, a] in &states {
                    std::hint::black_box(rnea(&model, &mut data, q, v, a).unwrap());
                    std::hint::black_box(rnea_with_wrenches(&model, &mut data, q, v, a, &fext).unwrap());
                    std::hint::black_box(nonlinear_effects(&model, &mut data, q, v).unwrap());
                    std::hint::black_box(mass_matrix(&model, &mut data, q).unwrap());
                    std::hint::black_box(coriolis_matrix(&model, &mut data, q, v).unwrap());
                    std::hint::black_box(gravity_torque(&model, &mut data, q).unwrap());
                    std::hint::black_box(aba(&model, &mut data, q, v, a).unwrap());
                    std::hint::black_box(aba_with_wrenches(&model, &mut data, q, v, a, &fext).unwrap());
                    std::hint::black_box(energy(&model, &mut data, q, v).unwrap());
                    std::hint::black_box(tool_acceleration_bias(&model, &mut data, q, v).unwrap());
                    std::hint::black_box(bravo7::jacobian::tool_velocity_derivative(&model, &mut data, q, v).unwrap());
                    std::hint::black_box(rnea_derivatives(&model, &mut data, q, v, a).unwrap());
                    std::hint::black_box(aba_derivatives(&model, &mut data, q, v, a).unwrap());
                    std::hint::black_box(rnea_derivatives_with_wrenches(&model, &mut data, q, v, a, &fext).unwrap());
                    std::hint::black_box(aba_derivatives_with_wrenches(&model, &mut data, q, v, a, &fext).unwrap());
                    std::hint::black_box(minverse(&model, &mut data, q).unwrap());
                    std::hint::black_box(gravity_derivatives(&model, &mut data, q).unwrap());
                    for integrator in [Rk4, SemiImplicitEuler, ImplicitEuler] {
                        std::hint::black_box(step_derivatives(&model, &mut data, q, v, a, 1e-3, integrator).unwrap());
                    }
                    regressor(&model, &mut data, q, v, a, &mut y).unwrap();
                    regressor_row_major(&model, &mut data, q, v, a, &mut y_rows).unwrap();
                    std::hint::black_box((&y, &y_rows));
                }
            });
            assert_eq!(used, 0, "{} ({:?}): {used} heap allocations in dynamics calls", model.name(), model.environment().medium.density);
        }
    }
}

#[test]
fn ik_solves_never_allocate() {
    use bravo7::ik::{solve, IkOptions};
    for model in support::presets().into_iter().chain(support::unusual_models()) {
        let mut data = Data::new(&model);
        let mut ws = bravo7::ik::IkWorkspace::new(&model);
        let mut rng = Rng::new(3);
        let targets: Vec<_> = (0..20)
            .map(|_| *bravo7::kinematics::forward_kinematics(&model, &mut data, &support::random_q(&model, &mut rng)).unwrap())
            .collect();
        let far = nalgebra::IsometryMatrix3::translation(2.0, 0.0, 0.0);
        let q0 = vec![0.0; model.dof()];
        let mut q = vec![0.0; model.dof()];
        let options = IkOptions { max_restarts: 3, ..IkOptions::default() };
        // With the clearance kept (the presets carry their collision objects: self-collision).
        let clear = IkOptions { clearance: Some(0.01), ..options };
        let used = allocations_during(|| {
            for t in targets.iter().chain([&far]) {
                std::hint::black_box(solve(&model, &mut ws, t, &q0, &mut q, &options).unwrap());
                std::hint::black_box(solve(&model, &mut ws, t, &q0, &mut q, &clear).unwrap());
            }
        });
        assert_eq!(used, 0, "{}: {used} heap allocations in IK", model.name());
    }
}

/// The restarts that issue 21 added for the folded elbow with the wrist pitch near its upper limit
/// (the counter-rotating sweep of two nearly coincident roll axes, `ik/restarts.rs`) run inside
/// `solve` too: the class's targets (as in `tests/ik.rs`) solved with the default options, which
/// reach the sweep on the targets that need it, allocate nothing.
#[test]
fn ik_restarts_of_the_folded_elbow_corner_never_allocate() {
    use bravo7::ik::{solve, IkOptions};
    let model = bravo7::model::presets::bravo7().unwrap();
    let mut data = Data::new(&model);
    let mut ws = bravo7::ik::IkWorkspace::new(&model);
    let mut rng = Rng::new(21);
    let upper = model.joints()[4].limits.upper;
    let targets: Vec<_> = (0..400)
        .map(|_| {
            let mut q = support::random_q(&model, &mut rng);
            q[4] = rng.uniform(upper - 0.25, upper);
            q[1] = rng.uniform(2.2, 2.7);
            q[2] = rng.uniform(2.6, 3.0);
            *bravo7::kinematics::forward_kinematics(&model, &mut data, &q).unwrap()
        })
        .collect();
    let q0 = model.mid_range();
    let mut q = vec![0.0; model.dof()];
    let options = IkOptions::default();
    let mut restarted = 0;
    let used = allocations_during(|| {
        for t in &targets {
            let report = solve(&model, &mut ws, t, &q0, &mut q, &options).unwrap();
            restarted += usize::from(report.restarts > 0);
        }
    });
    assert_eq!(used, 0, "{used} heap allocations in the corner's IK");
    // The restart machinery did run (a corner class solved without any restart would prove nothing).
    assert!(restarted >= 10, "only {restarted} of 400 corner targets needed a restart");
}

#[test]
fn kinematics_calls_never_allocate() {
    for model in support::presets().into_iter().chain(support::unusual_models()) {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut rng = Rng::new(1);
        let count = 64;
        let mut qs = Vec::new();
        for _ in 0..count {
            qs.extend(support::random_q(&model, &mut rng));
        }
        let mut frames = vec![IsometryMatrix3::identity(); frame_count(&model)];
        let mut poses = vec![0.0; count * 16];
        let mut all = vec![0.0; count * frame_count(&model) * 16];
        let mut jacs = vec![0.0; count * 6 * n];
        let bad = vec![f64::NAN; n];
        let used = allocations_during(|| {
            for q in qs.chunks_exact(n) {
                std::hint::black_box(forward_kinematics(&model, &mut data, q).unwrap());
                std::hint::black_box(data.frame_pose(&model, Frame::Link(n - 1)));
                all_frame_poses(&model, &mut data, q, &mut frames).unwrap();
                std::hint::black_box(tool_jacobian(&model, &mut data, q, JacobianFrame::World).unwrap());
                std::hint::black_box(tool_jacobian(&model, &mut data, q, JacobianFrame::Tool).unwrap());
            }
            tool_poses_batch(&model, &mut data, &qs, &mut poses).unwrap();
            all_frame_poses_batch(&model, &mut data, &qs, &mut all).unwrap();
            tool_jacobians_batch(&model, &mut data, &qs, JacobianFrame::World, &mut jacs).unwrap();
            // Errors are allocation-free too.
            std::hint::black_box(forward_kinematics(&model, &mut data, &bad).unwrap_err());
            std::hint::black_box(forward_kinematics(&model, &mut data, &qs[..n - 1]).unwrap_err());
        });
        assert_eq!(used, 0, "{}: {used} heap allocations in hot calls", model.name());
    }
}

#[test]
fn simulation_steps_never_allocate_with_any_integrator_or_law() {
    use bravo7::model::Medium;
    use bravo7::sim::*;
    for base in support::presets().into_iter().chain(support::unusual_models()) {
        let mut wet = base.clone();
        wet = wet.with_medium(Medium::fresh_water()).unwrap();
        for model in [base.clone(), wet] {
            let n = model.dof();
            let q0 = model.mid_range();
            let goal: Vec<f64> = q0.iter().map(|q| q + 0.02).collect();
            let quintic = Reference::Quintic(Quintic::new(q0.clone(), goal.clone(), 0.5).unwrap());
            let positions: Vec<f64> = (0..50).flat_map(|k| q0.iter().zip(&goal).map(move |(a, b)| a + (b - a) * k as f64 / 49.0)).collect();
            let sampled = Reference::Sampled(SampledPath::from_positions(n, 1e-3, positions).unwrap());
            let gains = (vec![50.0; n], vec![5.0; n]);
            let laws = [
                ControlLaw::Constant { torque: vec![0.1; n] },
                ControlLaw::PdGravity { kp: gains.0.clone(), kd: gains.1.clone() },
                ControlLaw::ComputedTorque { kp: gains.0.clone(), kd: gains.1.clone() },
                ControlLaw::Impedance { stiffness: gains.0.clone(), damping: gains.1.clone() },
            ];
            for integrator in [
                Integrator::Rk4,
                Integrator::SemiImplicitEuler,
                Integrator::ImplicitEuler,
                Integrator::DormandPrince { rtol: 1e-6, atol: 1e-8 },
            ] {
                for (law, reference) in laws.iter().flat_map(|l| [(l, &quintic), (l, &sampled)]) {
                    let mut controller = JointController::new(&model, law.clone(), reference.clone()).unwrap();
                    // 0.1 ms: the mk2 joints' viscous friction (20.6 N·m·s/rad on light links, no armature) is stiff.
                    let options = SimOptions { integrator, dt: 1e-4, ..SimOptions::default() };
                    let mut sim = Simulator::new(&model, &q0, &vec![0.0; n], options).unwrap();
                    // From the first step on: nothing is allocated lazily.
                    let used = allocations_during(|| {
                        for _ in 0..50 {
                            sim.step(&mut controller).unwrap();
                        }
                    });
                    assert_eq!(used, 0, "{} {integrator:?} {law:?}: {used} allocations", model.name());
                }
            }
        }
    }
}

#[test]
fn a_whole_simulation_allocates_its_output_only() {
    use bravo7::sim::*;
    // `simulate` allocates its result (time, states, torques) once, sized up front: the count does
    // not grow with the number of steps.
    for model in support::presets().into_iter().chain(support::unusual_models()) {
        let n = model.dof();
        let q0 = model.mid_range();
        let count = |t_end: f64| {
            let mut controller =
                JointController::new(&model, ControlLaw::PdGravity { kp: vec![20.0; n], kd: vec![2.0; n] }, Reference::Hold(q0.clone()))
                    .unwrap();
            let options = SimOptions { integrator: Integrator::ImplicitEuler, dt: 1e-3, ..SimOptions::default() };
            allocations_during(|| {
                drop(std::hint::black_box(simulate(&model, &q0, &vec![0.0; n], t_end, &mut controller, &options).unwrap()))
            })
        };
        let (short, long) = (count(0.01), count(0.5));
        assert_eq!(short, long, "{}: {short} allocations for 10 steps, {long} for 500", model.name());
    }
}

#[test]
fn signed_distances_never_allocate_for_any_pair_overlapping_or_not() {
    use bravo7::collision::{signed_distance, Shape};
    use nalgebra::{Rotation3, Translation3, Vector3};
    let shapes = [
        Shape::sphere(0.1).unwrap(),
        Shape::capsule(0.05, 0.3).unwrap(),
        Shape::cylinder(0.08, 0.25).unwrap(),
        Shape::cuboid([0.2, 0.1, 0.3]).unwrap(),
        Shape::half_space().unwrap(),
        Shape::tank_wall(0.5).unwrap(),
    ];
    let mut rng = Rng::new(5);
    // Close placements (most overlap, so EPA runs) and far ones, for every ordered pair.
    let poses: Vec<IsometryMatrix3<f64>> = (0..64)
        .map(|k| {
            let s = if k % 2 == 0 { 0.05 } else { 0.6 };
            let t = Vector3::new(rng.uniform(-s, s), rng.uniform(-s, s), rng.uniform(-s, s));
            let w = Vector3::new(rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0));
            IsometryMatrix3::from_parts(Translation3::from(t), Rotation3::new(w))
        })
        .collect();
    let mut overlapping = 0;
    let mut queries = 0;
    let used = allocations_during(|| {
        for a in &shapes {
            for b in &shapes {
                if a.is_unbounded() && b.is_unbounded() {
                    continue;
                }
                for pair in poses.chunks_exact(2) {
                    let r = signed_distance(a, &pair[0], b, &pair[1]).unwrap();
                    overlapping += usize::from(r.distance < 0.0);
                    queries += 1;
                    std::hint::black_box(r);
                }
            }
        }
    });
    assert_eq!(used, 0, "{used} heap allocations in {queries} signed distances");
    assert!(overlapping > queries / 4, "only {overlapping} of {queries} overlap: EPA barely tried");
}

#[test]
fn the_arms_clearance_never_allocates() {
    use bravo7::clearance::{
        check_path, checked_pair_count, closest_pair, in_collision, pair_distance_jacobian, pair_distance_jacobians, pair_distances,
    };
    use bravo7::collision::PairDistance;
    use bravo7::model::presets;
    for name in ["bravo7", "bravo7_mk2_ft", "alpha5"] {
        let model = presets::by_name(name).unwrap().unwrap();
        let mut data = Data::new(&model);
        let blank = PairDistance { distance: 0.0, point_a: Default::default(), point_b: Default::default(), normal: Default::default() };
        let mut out = vec![blank; checked_pair_count(&model)];
        let mut row = vec![0.0; model.dof()];
        let mut rng = Rng::new(8);
        let qs: Vec<Vec<f64>> = (0..50).map(|_| (0..model.dof()).map(|_| rng.uniform(-3.0, 3.0)).collect()).collect();
        let pairs: Vec<(usize, usize)> = model.collision_geometry().checked_pairs().take(20).collect();
        let path: Vec<f64> = qs.concat();
        let (mut values, mut rows) = (vec![0.0; out.len()], vec![0.0; out.len() * model.dof()]);
        let used = allocations_during(|| {
            pair_distance_jacobians(&model, &mut data, &qs[0], &mut values, &mut rows).unwrap();
            std::hint::black_box(check_path(&model, &mut data, &path, 0.01).unwrap());
            for q in &qs {
                pair_distances(&model, &mut data, q, &mut out).unwrap();
                std::hint::black_box(closest_pair(&model, &mut data, q).unwrap());
                std::hint::black_box(in_collision(&model, &mut data, q, 0.01).unwrap());
                for &(i, j) in &pairs {
                    std::hint::black_box(pair_distance_jacobian(&model, &mut data, q, i, j, &mut row).unwrap());
                }
            }
        });
        assert_eq!(used, 0, "{name}: {used} heap allocations");
    }
}
