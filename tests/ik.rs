//! Inverse kinematics: the thesis's Appendix G, round trips FK → IK → FK, limits, masks, unreachable
//! targets.

mod support;

use std::f64::consts::FRAC_PI_2;

use bravo7::ik::{solve, IkOptions};
use bravo7::kinematics::forward_kinematics;
use bravo7::random::Rng;
use bravo7::Data;
use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use support::random_q;

fn pose_errors(a: &IsometryMatrix3<f64>, b: &IsometryMatrix3<f64>) -> (f64, f64) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = UnitQuaternion::from_rotation_matrix(&(a.rotation * b.rotation.inverse())).angle();
    (dp, dr)
}

#[test]
fn appendix_g_target_is_reached_from_zero() {
    let model = bravo7::model::presets::thesis().unwrap();
    let mut data = Data::new(&model);
    let mut ws = bravo7::ik::IkWorkspace::new(&model);
    let target = IsometryMatrix3::from_parts(
        Translation3::new(0.2468, 0.0, 0.7061),
        Rotation3::from_matrix_unchecked(Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -1.0, 0.0)),
    );
    let mut q = [0.0; 6];
    let report = solve(&model, &mut ws, &target, &[0.0; 6], &mut q, &IkOptions::default()).unwrap();
    assert!(report.converged, "{report:?}");
    let reached = *forward_kinematics(&model, &mut data, &q).unwrap();
    let (dp, dr) = pose_errors(&reached, &target);
    assert!(dp <= 1e-6 && dr <= 1e-6, "{dp} {dr}");
    // q_d = [0, π/2, 0, 0, π/2, 0] reaches it; the solver's answer is q_d or an equivalent pose.
    let q_d = [0.0, FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, 0.0];
    let at_q_d = *forward_kinematics(&model, &mut data, &q_d).unwrap();
    assert!(pose_errors(&at_q_d, &target).0 < 1e-12);
}

/// Every target made as FK of a configuration within the limits is reachable, so the solver must
/// find each one: 500 seeded targets per preset (a seed the benchmark, `examples/ik_stats.rs`, does
/// not use), from mid-range, with no failure and no false success (FK of every answer within
/// tolerance, every answer within the limits). The four-joint arms' 6-D targets are reachable too,
/// being FK targets (their 6 × 4 Jacobian is handled by the same damped step).
#[test]
fn reachable_targets_are_all_found_within_limits_and_tolerance() {
    let mut rng = Rng::new(41);
    for model in support::presets() {
        let n = model.dof();
        let mut data = Data::new(&model);
        let mut ws = bravo7::ik::IkWorkspace::new(&model);
        let mid = model.mid_range();
        let mut q = vec![0.0; n];
        let mut failed = Vec::new();
        for _ in 0..500 {
            let q_true = random_q(&model, &mut rng);
            let target = *forward_kinematics(&model, &mut data, &q_true).unwrap();
            let report = solve(&model, &mut ws, &target, &mid, &mut q, &IkOptions::default()).unwrap();
            for (qi, j) in q.iter().zip(model.joints()) {
                assert!(*qi >= j.limits.lower && *qi <= j.limits.upper, "{}: limit broken", model.name());
            }
            let reached = *forward_kinematics(&model, &mut data, &q).unwrap();
            let (dp, dr) = pose_errors(&reached, &target);
            if report.converged {
                assert!(dp <= 1.01e-6 && dr <= 1.01e-6, "{}: false success {dp} {dr}", model.name());
                assert!((report.position_error - dp).abs() < 1e-9, "{}: reported error {report:?} vs {dp}", model.name());
            } else {
                failed.push((q_true, report));
            }
        }
        assert!(failed.is_empty(), "{}: {} of 500 reachable targets not found: {failed:?}", model.name(), failed.len());
    }
}

/// A revolute joint whose range spans (nearly) 2π, at one end of it, with the target's angle just
/// past that end, i.e. just inside the other end: the same pose modulo 2π. The solver used to
/// stop at the near limit (and give up unless a restart happened to land near the other end);
/// it now continues from the equivalent angle. One attempt, no restarts, must reach the target.
#[test]
fn a_joint_continues_past_a_full_turn_limit_to_its_equivalent_angle() {
    // (preset, true q, joint, guess for that joint): bravo7's base is [−6.3, 0], the thesis's ±π.
    for (name, q_true, joint, guess) in [
        ("bravo7", [-0.05, 2.0, 1.5, -1.0, 1.2, 0.3], 0, -6.25),
        ("thesis", [-3.10, 0.6, 1.2, 0.4, 1.3, -0.5], 0, 3.10),
        ("thesis", [0.3, 0.6, 1.2, 0.4, 1.3, 3.12], 5, -3.12),
    ] {
        let model = bravo7::model::presets::by_name(name).unwrap().unwrap();
        let mut data = Data::new(&model);
        let mut ws = bravo7::ik::IkWorkspace::new(&model);
        let target = *forward_kinematics(&model, &mut data, &q_true).unwrap();
        let mut q0 = q_true;
        q0[joint] = guess;
        let mut q = [0.0; 6];
        let options = IkOptions { max_restarts: 0, ..IkOptions::default() };
        let report = solve(&model, &mut ws, &target, &q0, &mut q, &options).unwrap();
        assert!(report.converged && report.restarts == 0, "{name}: {report:?} {q:?}");
        let (dp, dr) = pose_errors(forward_kinematics(&model, &mut data, &q).unwrap(), &target);
        assert!(dp <= 1.01e-6 && dr <= 1.01e-6, "{name}: {dp} {dr}");
        let j = &model.joints()[joint].limits;
        assert!(q[joint] >= j.lower && q[joint] <= j.upper && (q[joint] - q_true[joint]).abs() < 1e-4, "{name}: {q:?}");
    }
}

#[test]
fn unreachable_targets_never_report_success_and_position_only_masks_work() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let mut data = Data::new(&model);
    let mut ws = bravo7::ik::IkWorkspace::new(&model);
    let mut q = [0.0; 6];
    let far = IsometryMatrix3::from_parts(Translation3::new(1.5, 0.3, 0.2), Rotation3::identity());
    let options = IkOptions { max_restarts: 5, ..IkOptions::default() };
    let report = solve(&model, &mut ws, &far, &[0.0; 6], &mut q, &options).unwrap();
    assert!(!report.converged && report.position_error > 0.3, "{report:?}");
    // An orientation that cannot be met: near full reach (≥ 0.85 m from the base) the tool's approach
    // axis x points outwards (x · p̂ ≥ 0.66 over 400 000 sampled configurations of this model), so the
    // same point with the approach axis reversed (x · p̂ ≤ −0.66) is out of reach.
    let mut far_rng = Rng::new(17);
    let stretched = loop {
        let q_try = random_q(&model, &mut far_rng);
        let pose = *forward_kinematics(&model, &mut data, &q_try).unwrap();
        if pose.translation.vector.norm() >= 0.85 {
            break pose;
        }
    };
    let mut flipped = stretched;
    flipped.rotation = stretched.rotation * Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::PI);
    let report = solve(&model, &mut ws, &flipped, &model.mid_range(), &mut q, &IkOptions::default()).unwrap();
    assert!(!report.converged && report.position_error.max(report.orientation_error) > 0.05, "{report:?}");
    // Position only: any orientation.
    let mut rng = Rng::new(3);
    let q_true = random_q(&model, &mut rng);
    let mut target = *forward_kinematics(&model, &mut data, &q_true).unwrap();
    target.rotation = Rotation3::from_euler_angles(0.3, 0.2, 0.1);
    let position_only = IkOptions { mask: [true, true, true, false, false, false], ..IkOptions::default() };
    let report = solve(&model, &mut ws, &target, &[0.0; 6], &mut q, &position_only).unwrap();
    assert!(report.converged, "{report:?}");
    let reached = forward_kinematics(&model, &mut data, &q).unwrap();
    assert!((reached.translation.vector - target.translation.vector).norm() <= 1e-6);
    // Not a rigid transform: an error naming the target.
    let mut bad = target;
    bad.rotation = Rotation3::from_matrix_unchecked(Matrix3::identity() * 2.0);
    assert!(solve(&model, &mut ws, &bad, &[0.0; 6], &mut q, &IkOptions::default()).unwrap_err().to_string().contains("target"));
}

#[test]
fn batches_equal_loops_of_single_solves_on_any_number_of_threads() {
    use bravo7::ik::{solve_batch, IkReport};
    let model = bravo7::model::presets::bravo7_mk2().unwrap();
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut ws = bravo7::ik::IkWorkspace::new(&model);
    let mut rng = Rng::new(44);
    let targets: Vec<_> = (0..40).map(|_| *forward_kinematics(&model, &mut data, &random_q(&model, &mut rng)).unwrap()).collect();
    let q0 = vec![1.0; n];
    let options = IkOptions { seed: 7, ..IkOptions::default() };
    let empty = IkReport { converged: false, iterations: 0, restarts: 0, position_error: 0.0, orientation_error: 0.0 };
    // Each target alone, with the batch's own options: a target's answer is the same wherever it is
    // solved (its restarts depend on it and the seed, not on its index).
    let mut single = vec![0.0; 40 * n];
    let mut single_reports = vec![empty; 40];
    for (k, t) in targets.iter().enumerate() {
        single_reports[k] = solve(&model, &mut ws, t, &q0, &mut single[k * n..(k + 1) * n], &options).unwrap();
    }
    assert!(single_reports.iter().all(|r| r.converged), "{single_reports:?}");
    // Some targets need restarts, so the restarts' seeding is what this compares.
    assert!(single_reports.iter().filter(|r| r.restarts > 0).count() >= 5, "{single_reports:?}");
    for threads in [1, 2, 3, 0] {
        let (mut q, mut r) = (vec![0.0; 40 * n], vec![empty; 40]);
        solve_batch(&model, &targets, &q0, false, &options, threads, &mut q, &mut r).unwrap();
        assert_eq!(q, single, "threads = {threads}");
        assert_eq!(r, single_reports, "threads = {threads}");
    }
    // The same targets in reverse order: each answer moves with its target.
    let reversed: Vec<_> = targets.iter().rev().copied().collect();
    let (mut q, mut r) = (vec![0.0; 40 * n], vec![empty; 40]);
    solve_batch(&model, &reversed, &q0, false, &options, 2, &mut q, &mut r).unwrap();
    for k in 0..40 {
        assert_eq!(q[(39 - k) * n..(40 - k) * n], single[k * n..(k + 1) * n], "target {k} reversed");
    }
    // Warm start: each target from the previous solution; along a smooth path every step converges.
    let path: Vec<_> = (0..30)
        .map(|k| {
            let mut q = vec![0.0; n];
            for (i, x) in q.iter_mut().enumerate() {
                *x = 1.0 + 0.01 * k as f64 * (i as f64 + 1.0) / n as f64;
            }
            *forward_kinematics(&model, &mut data, &q).unwrap()
        })
        .collect();
    let (mut q, mut r) = (vec![0.0; 30 * n], vec![empty; 30]);
    solve_batch(&model, &path, &q0, true, &options, 0, &mut q, &mut r).unwrap();
    assert!(r.iter().all(|x| x.converged && x.restarts == 0), "{r:?}");
}

#[test]
fn all_solutions_are_distinct_and_valid() {
    use bravo7::ik::solve_all;
    let model = bravo7::model::presets::thesis().unwrap();
    let mut data = Data::new(&model);
    let mut ws = bravo7::ik::IkWorkspace::new(&model);
    let target = *forward_kinematics(&model, &mut data, &[0.3, 1.2, -0.4, 0.5, 1.0, -0.2]).unwrap();
    let sols = solve_all(&model, &mut ws, &target, &[0.0; 6], 200, 1e-3, &IkOptions::default()).unwrap();
    assert!(sols.len() >= 2, "found {} solutions", sols.len());
    for (i, s) in sols.iter().enumerate() {
        let (dp, dr) = pose_errors(forward_kinematics(&model, &mut data, s).unwrap(), &target);
        assert!(dp <= 1e-6 && dr <= 1e-6);
        for other in &sols[..i] {
            assert!(s.iter().zip(other).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) > 1e-3);
        }
    }
}

/// When the attempt from the guess fails, the solver compares `candidates` converged restarts and
/// returns the nearest to the guess: with the same seed, more candidates never give a farther answer,
/// and on some targets a nearer one.
#[test]
fn more_candidates_never_return_a_farther_solution() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let mut data = Data::new(&model);
    let mut ws = bravo7::ik::IkWorkspace::new(&model);
    let mut rng = Rng::new(5);
    let guess = model.mid_range();
    let distance = |q: &[f64]| -> f64 {
        q.iter()
            .zip(&guess)
            .zip(model.joints())
            .map(|((a, b), j)| {
                let d = (a - b).abs();
                let d = if j.continuous {
                    d.rem_euclid(std::f64::consts::TAU).min(std::f64::consts::TAU - d.rem_euclid(std::f64::consts::TAU))
                } else {
                    d
                };
                d * d
            })
            .sum::<f64>()
            .sqrt()
    };
    let (mut q1, mut q6) = ([0.0; 6], [0.0; 6]);
    let (mut restarted, mut nearer) = (0, 0);
    for k in 0..300 {
        let target = *forward_kinematics(&model, &mut data, &random_q(&model, &mut rng)).unwrap();
        // Few iterations per attempt, so that many solves need restarts.
        let base = IkOptions { max_iterations: 12, seed: k, ..IkOptions::default() };
        let first = solve(&model, &mut ws, &target, &guess, &mut q1, &IkOptions { candidates: 1, ..base }).unwrap();
        let compared = solve(&model, &mut ws, &target, &guess, &mut q6, &IkOptions { candidates: 6, ..base }).unwrap();
        assert_eq!(first.converged, compared.converged);
        if !first.converged {
            continue;
        }
        let reached = *forward_kinematics(&model, &mut data, &q6).unwrap();
        let (dp, dr) = pose_errors(&reached, &target);
        assert!(dp <= 1.01e-6 && dr <= 1.01e-6 && compared.position_error <= 1e-6 && compared.orientation_error <= 1e-6);
        if first.restarts > 0 {
            restarted += 1;
            assert!(compared.restarts >= first.restarts);
            assert!(distance(&q6) <= distance(&q1) + 1e-12, "{k}: {} > {}", distance(&q6), distance(&q1));
            if distance(&q6) < distance(&q1) - 1e-6 {
                nearer += 1;
            }
        } else {
            assert_eq!(q1, q6, "the attempt from the guess is returned as is");
        }
    }
    assert!(restarted >= 30 && nearer >= 5, "restarted {restarted}, nearer {nearer}");
}

/// The IK's last corner (issue 21): the wrist pitch within 0.25 rad of its upper limit (the Bravo 7's
/// q5, 0-based index 4, [0, 3.2]) with the elbow folded (index 1 in [2.2, 2.7], index 2 in [2.6, 3.0]),
/// the other joints uniform within their limits; solved as a new user would, in a batch from
/// mid-range with the default options. About 0.7 % of these stayed unconverged (`examples/ik_corner`:
/// 144 of 20,000) in a flat valley around the nearly coincident roll axes before and after the wrist
/// pitch (docs/ik.md); 400 seeded targets must now all converge, each answer within the limits and
/// reaching its target by its own FK.
#[test]
fn a_folded_elbow_with_the_wrist_pitch_near_its_limit_is_solved() {
    use bravo7::ik::{solve_batch, IkReport};
    let model = bravo7::model::presets::bravo7().unwrap();
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut rng = Rng::new(21);
    let upper = model.joints()[4].limits.upper;
    let targets: Vec<_> = (0..400)
        .map(|_| {
            let mut q = random_q(&model, &mut rng);
            q[4] = rng.uniform(upper - 0.25, upper);
            q[1] = rng.uniform(2.2, 2.7);
            q[2] = rng.uniform(2.6, 3.0);
            *forward_kinematics(&model, &mut data, &q).unwrap()
        })
        .collect();
    let empty = IkReport { converged: false, iterations: 0, restarts: 0, position_error: 0.0, orientation_error: 0.0 };
    let (mut q, mut reports) = (vec![0.0; targets.len() * n], vec![empty; targets.len()]);
    solve_batch(&model, &targets, &model.mid_range(), false, &IkOptions::default(), 0, &mut q, &mut reports).unwrap();
    let failed: Vec<_> = reports.iter().enumerate().filter(|(_, r)| !r.converged).collect();
    assert!(failed.is_empty(), "{} of {} not converged: {failed:?}", failed.len(), targets.len());
    for (k, target) in targets.iter().enumerate() {
        let answer = &q[k * n..(k + 1) * n];
        for (x, j) in answer.iter().zip(model.joints()) {
            assert!(*x >= j.limits.lower && *x <= j.limits.upper, "target {k}: {answer:?} outside the limits");
        }
        let (dp, dr) = pose_errors(forward_kinematics(&model, &mut data, answer).unwrap(), target);
        assert!(dp <= 1.01e-6 && dr <= 1.01e-6, "target {k}: FK of the answer misses by {dp} m, {dr} rad");
    }
}
