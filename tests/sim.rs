//! Simulation: the thesis's simulation 1, integrator orders from energy, controllers against their
//! closed-loop laws, Cartesian lines against an independent interpolation, hard stops, divergence.

use std::f64::consts::{FRAC_PI_2, PI};

use bravo7::dynamics::{gravity_torque, mass_matrix};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::Medium;
use bravo7::model::Model;
use bravo7::sim::*;
use bravo7::{Data, Error};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// The thesis's zero configuration, eq. 7.11.
const Q_D: [f64; 6] = [0.0, FRAC_PI_2, 0.0, 0.0, FRAC_PI_2, 0.0];

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// The thesis's q_d in the `bravo7` model's variables: the same DH rows without the 2020 offsets,
/// so `q_bravo7 = q_thesis − θ_offset` puts every frame in the same place.
fn thesis_to_bravo7(q: &[f64]) -> Vec<f64> {
    let offset = [PI, -FRAC_PI_2 + (5.2f64 / 293.55).atan(), -FRAC_PI_2 - (5.2f64 / 293.55).atan(), 0.0, 0.0, 0.0];
    q.iter().zip(offset).map(|(x, o)| x - o).collect()
}

/// The thesis's equation of motion: Appendix D's potential has the opposite sign of the physical
/// one, which is the physical model with gravity reversed.
fn thesis_conventions() -> Model {
    let mut model = bravo7::model::presets::thesis().unwrap();
    model = model.with_medium(Medium { gravity: Vector3::new(0.0, 0.0, 9.81), ..Medium::air() }).unwrap();
    model
}

#[test]
fn simulation_1_with_the_thesis_model_holds_q_d_over_its_horizon() {
    let model = thesis_conventions();
    let mut data = Data::new(&model);
    let tau_d = gravity_torque(&model, &mut data, &Q_D).unwrap().as_slice().to_vec();
    // Eq. 7.14, N·mm → N·m (to its printed digits).
    let printed = [0.0, -6132.9e-3, -6026.4e-3, -45.8e-3, 1271.9e-3, 0.0];
    assert!(max_abs_diff(&tau_d, &printed) < 0.06e-3, "{tau_d:?}");
    let mut hold = JointController::constant(&model, tau_d.clone()).unwrap();
    let options = SimOptions { limits: LimitMode::Ignore, ..SimOptions::default() };
    let run = simulate(&model, &Q_D, &[0.0; 6], 10.0, &mut hold, &options).unwrap();
    assert_eq!(run.t.len(), 10_001);
    assert!((run.t[10_000] - 10.0).abs() < 1e-9);
    // Integration accuracy here is rounding: the equilibrium is exact (q̈ ≈ 1e-14 rad/s²), but the
    // thesis's model has a weakly unstable mode at q_d (joints 1, 4 and 6, growing as e^{1.8 t}), so
    // 1e-16 rad of rounding grows to ~2.4e-8 rad by the horizon (10 s, Simulink's default stop time).
    let drift = run.q.chunks(6).map(|q| max_abs_diff(q, &Q_D)).fold(0.0, f64::max);
    assert!(drift < 1e-6, "q_d drifted by {drift} rad");
    let early = run.q[..2001 * 6].chunks(6).map(|q| max_abs_diff(q, &Q_D)).fold(0.0, f64::max);
    assert!(early < 1e-13, "first 2 s: {early} rad");
    // With the physical sign the same pose is upright, an unstable equilibrium: rounding grows
    // into a fall within the horizon, which is what the sign correction changes.
    let physical = bravo7::model::presets::thesis().unwrap();
    let tau = gravity_torque(&physical, &mut data, &Q_D).unwrap().as_slice().to_vec();
    assert!(max_abs_diff(&tau, &printed.map(|x| -x)) < 0.06e-3);
    let mut hold = JointController::constant(&physical, tau).unwrap();
    let run = simulate(&physical, &Q_D, &[0.0; 6], 10.0, &mut hold, &options).unwrap();
    let last = &run.q[run.q.len() - 6..];
    assert!(max_abs_diff(last, &Q_D) > 0.1);
}

/// Free motion of `bravo7` in air without friction: zero torque, no limits, no saturation.
fn free_motion(integrator: Integrator, dt: f64, q0: &[f64], v0: &[f64], t_end: f64) -> Vec<f64> {
    let mut model = bravo7::model::presets::bravo7().unwrap();
    model = model.with_friction_enabled(false).unwrap();
    let mut zero = JointController::constant(&model, vec![0.0; 6]).unwrap();
    let options = SimOptions { dt, integrator, limits: LimitMode::Ignore, saturate: false, record_energy: true, ..SimOptions::default() };
    simulate(&model, q0, v0, t_end, &mut zero, &options).unwrap().energy
}

fn max_energy_error(e: &[f64]) -> f64 {
    e.iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max)
}

#[test]
fn rk4_energy_error_shrinks_at_fourth_order() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let q0 = model.mid_range();
    let v0 = [0.5, -0.3, 0.4, 0.8, -0.6, 1.0];
    let errors: Vec<f64> =
        [8e-3, 4e-3, 2e-3].iter().map(|dt| max_energy_error(&free_motion(Integrator::Rk4, *dt, &q0, &v0, 4.0))).collect();
    for w in errors.windows(2) {
        let ratio = w[0] / w[1];
        // 2⁴ = 16 for a fourth-order method (measured 14.9 and 17.3).
        assert!((11.0..23.0).contains(&ratio), "errors {errors:?}");
    }
    assert!(errors[2] < 1e-4 && errors[2] > 1e-12, "{errors:?}");
    // The adaptive integrator meets a tight tolerance with a smaller error still.
    let dp = free_motion(Integrator::DormandPrince { rtol: 1e-10, atol: 1e-10 }, 8e-3, &q0, &v0, 4.0);
    assert!(max_energy_error(&dp) < errors[2], "{}", max_energy_error(&dp));
}

/// Small oscillations about the hanging equilibrium: semi-implicit Euler is symplectic for the
/// linearised (constant-inertia) motion, so its energy error oscillates without drifting and is
/// first order in dt.
#[test]
fn semi_implicit_euler_energy_error_stays_bounded() {
    let mut model = bravo7::model::presets::bravo7().unwrap();
    model = model.with_friction_enabled(false).unwrap();
    let mut data = Data::new(&model);
    // The equilibrium by descent on the potential (g = ∂V/∂q), from a pose near hanging.
    let mut q0 = vec![-PI, -0.0177, 1.588, 0.0, -1.57, 0.0];
    let m_inv = mass_matrix(&model, &mut data, &q0).unwrap().clone().try_inverse().unwrap();
    for _ in 0..20_000 {
        let step = &m_inv * gravity_torque(&model, &mut data, &q0).unwrap() * 2e-3;
        q0.iter_mut().zip(step.iter()).for_each(|(q, s)| *q -= s);
    }
    assert!(gravity_torque(&model, &mut data, &q0).unwrap().amax() < 1e-9);
    let v0 = [0.06, -0.04, 0.04, 0.06, -0.06, 0.1];
    let mut previous: Option<f64> = None;
    for dt in [2e-3, 1e-3, 5e-4] {
        let e = free_motion(Integrator::SemiImplicitEuler, dt, &q0, &v0, 20.0);
        let half = e.len() / 2;
        let (early, late) = (max_energy_error(&e[..half]), e[half..].iter().map(|x| (x - e[0]).abs()).fold(0.0, f64::max));
        assert!(late <= 1.2 * early, "dt {dt}: error grew from {early:e} to {late:e}");
        let v = nalgebra::DVector::from_row_slice(&v0);
        let kinetic = 0.5 * v.dot(&(mass_matrix(&model, &mut data, &q0).unwrap() * &v));
        assert!(early < 0.01 * kinetic, "dt {dt}: {early:e} vs kinetic {kinetic:e}");
        if let Some(p) = previous {
            assert!((1.7..2.3).contains(&(p / early)), "first order: {p:e} → {early:e}");
        }
        previous = Some(early);
    }
}

fn wrist_safe_gains() -> (Vec<f64>, Vec<f64>) {
    // Stiff enough to settle in seconds, soft enough for RK4 at 1 kHz on the 1.2e-3 kg·m² wrist.
    (vec![200.0, 200.0, 100.0, 20.0, 20.0, 2.0], vec![30.0, 30.0, 15.0, 2.0, 2.0, 0.1])
}

#[test]
fn pd_with_gravity_compensation_brings_simulation_2_to_q_d() {
    let q_d = thesis_to_bravo7(&Q_D);
    let mut q_start = Q_D;
    q_start[1] += 0.5;
    q_start[4] += 0.5;
    let q_start = thesis_to_bravo7(&q_start);
    for medium in [Medium::air(), Medium::fresh_water()] {
        let mut model = bravo7::model::presets::bravo7().unwrap();
        model = model.with_medium(medium).unwrap();
        let (kp, kd) = wrist_safe_gains();
        let mut pd = JointController::new(&model, ControlLaw::PdGravity { kp, kd }, Reference::Hold(q_d.clone())).unwrap();
        // Simulation 2 starts 0.42 rad beyond joint 2's range of the real arm: limits ignored.
        let options = SimOptions { limits: LimitMode::Ignore, ..SimOptions::default() };
        let run = simulate(&model, &q_start, &[0.0; 6], 8.0, &mut pd, &options).unwrap();
        let last = &run.q[run.q.len() - 6..];
        assert!(max_abs_diff(last, &q_d) < 1e-3, "{:?}: {:?}", medium.density, last);
        // Torques stayed within the effort limits (saturation is on).
        for row in run.tau.chunks(6) {
            for (t, j) in row.iter().zip(model.joints()) {
                assert!(t.abs() <= j.limits.effort);
            }
        }
    }
    // With hard stops the out-of-range start is refused by name.
    let model = bravo7::model::presets::bravo7().unwrap();
    let mut pd = JointController::new(&model, ControlLaw::PdGravity { kp: vec![1.0; 6], kd: vec![1.0; 6] }, Reference::Hold(q_d)).unwrap();
    let err = simulate(&model, &q_start, &[0.0; 6], 1.0, &mut pd, &SimOptions::default()).unwrap_err();
    assert!(err.to_string().contains("q0: element [1]"), "{err}");
}

#[test]
fn computed_torque_tracks_a_quintic_in_water_with_payload() {
    let mut model = bravo7::model::presets::bravo7().unwrap();
    model = model.with_medium(Medium::fresh_water()).unwrap();
    model = model.with_payload(Some(bravo7::model::Payload::point_mass(0.5, Vector3::new(0.0, 0.0, 0.0)))).unwrap();
    let start = thesis_to_bravo7(&Q_D);
    let goal: Vec<f64> = start.iter().zip([0.6, -0.5, 0.4, 0.7, -0.6, 0.9]).map(|(a, b)| a + b).collect();
    let path = Quintic::time_scaled(&model, start.clone(), goal.clone(), 0.8).unwrap();
    // Independent check of the scaling: the fastest joint peaks at 0.8 of its limit (15/8 Δ/T).
    assert!((path.duration - 15.0 / 8.0 * 0.9 / (0.8 * model.joints()[5].limits.velocity)).abs() < 1e-12);
    let reference = Reference::Quintic(path.clone());
    let (mut q, mut v, mut a) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let (mut q2, mut v2, mut a2) = (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
    let h = 1e-5;
    for k in 1..50 {
        let t = path.duration * k as f64 / 50.0;
        reference.sample(t, &mut q, &mut v, &mut a);
        reference.sample(t + h, &mut q2, &mut v2, &mut a2);
        for i in 0..6 {
            assert!(((q2[i] - q[i]) / h - v[i]).abs() < 1e-4 && ((v2[i] - v[i]) / h - a[i]).abs() < 1e-3);
            assert!(v[i].abs() <= 0.8 * model.joints()[i].limits.velocity * (1.0 + 1e-9));
        }
    }
    let mut ct =
        JointController::new(&model, ControlLaw::ComputedTorque { kp: vec![400.0; 6], kd: vec![40.0; 6] }, reference.clone()).unwrap();
    let run = simulate(&model, &start, &[0.0; 6], path.duration + 1.0, &mut ct, &SimOptions::default()).unwrap();
    assert_eq!(run.saturated_periods, 0);
    let mut worst: f64 = 0.0;
    for (k, t) in run.t.iter().enumerate() {
        reference.sample(*t, &mut q, &mut v, &mut a);
        worst = worst.max(max_abs_diff(&run.q[k * 6..(k + 1) * 6], &q));
    }
    // The bound, 0.1 mrad: with an exact model the only error source is the torque held for 1 ms
    // while the reference moves on (measured 3.1e-5 rad).
    assert!(worst < 1e-4, "tracking error {worst}");
    assert!(max_abs_diff(&run.q[run.q.len() - 6..], &goal) < 1e-6);
}

#[test]
fn impedance_obeys_its_stiffness_against_a_constant_disturbance() {
    // A held reference with stiffness K: a payload the controller's model does not know (WithModel
    // on the nominal model) shifts the equilibrium by K⁻¹ Δg.
    let plant = {
        let mut m = bravo7::model::presets::bravo7().unwrap();
        m = m.with_payload(Some(bravo7::model::Payload::point_mass(0.5, Vector3::zeros()))).unwrap();
        m
    };
    let nominal = bravo7::model::presets::bravo7().unwrap();
    let q_r = thesis_to_bravo7(&[0.2, 1.0, 0.6, 0.3, 1.2, 0.1]);
    let stiffness = vec![300.0, 300.0, 200.0, 50.0, 50.0, 5.0];
    let law = ControlLaw::Impedance { stiffness: stiffness.clone(), damping: vec![40.0, 40.0, 20.0, 2.0, 2.0, 0.2] };
    let mut c = WithModel::new(nominal.clone(), JointController::new(&nominal, law, Reference::Hold(q_r.clone())).unwrap());
    let run = simulate(&plant, &q_r, &[0.0; 6], 10.0, &mut c, &SimOptions::default()).unwrap();
    let q_end = &run.q[run.q.len() - 6..];
    // At rest: K (q_r − q) = g_plant(q) − g_nominal(q).
    let mut data_p = Data::new(&plant);
    let mut data_n = Data::new(&nominal);
    let dg = gravity_torque(&plant, &mut data_p, q_end).unwrap() - gravity_torque(&nominal, &mut data_n, q_end).unwrap();
    for i in 0..6 {
        let expected = dg[i] / stiffness[i];
        assert!(((q_r[i] - q_end[i]) - expected).abs() < 1e-5, "joint {i}: {} vs {expected}", q_r[i] - q_end[i]);
    }
    assert!(dg.amax() > 0.1, "the disturbance must matter: {dg}");
}

#[test]
fn cartesian_line_stays_on_its_line_at_every_sample() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let mut data = Data::new(&model);
    let q_start = [-2.8, 1.9, 1.4, 0.3, 1.4, 0.2];
    let start = *forward_kinematics(&model, &mut data, &q_start).unwrap();
    let goal = IsometryMatrix3::from_parts(
        Translation3::from(start.translation.vector + Vector3::new(0.08, -0.1, -0.15)),
        start.rotation * Rotation3::from_euler_angles(0.3, -0.2, 0.4),
    );
    let duration = 4.0;
    let path = cartesian_line(&model, &mut data, &q_start, &goal, duration, &LineOptions::default()).unwrap();
    assert_eq!(path.samples(), 4001);
    let (q0, q1) = (UnitQuaternion::from_rotation_matrix(&start.rotation), UnitQuaternion::from_rotation_matrix(&goal.rotation));
    for k in 0..path.samples() {
        let t = k as f64 * path.dt;
        let u = t / duration;
        let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let pose = *forward_kinematics(&model, &mut data, &path.q[k * 6..(k + 1) * 6]).unwrap();
        let on_line = start.translation.vector.lerp(&goal.translation.vector, s);
        let expected_rotation = q0.slerp(&q1, s);
        assert!((pose.translation.vector - on_line).norm() <= 1e-6, "sample {k}");
        assert!(UnitQuaternion::from_rotation_matrix(&pose.rotation).angle_to(&expected_rotation) <= 1e-6, "sample {k}");
    }
    // The joint velocities and accelerations (from the line's exact derivatives through J) agree
    // with differences of the positions taken over 50 ms (long enough to average out IK's 1e-6
    // jitter; short enough for the truncation error to stay below 1e-3).
    let (h, n) = (50, 6);
    let (mut worst_v, mut worst_a, mut peak_a): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in (h..path.samples() - h).step_by(97) {
        for i in 0..n {
            let q = |j: usize| path.q[j * n + i];
            let fd_v = (q(k + h) - q(k - h)) / (2.0 * h as f64 * path.dt);
            let fd_a = (q(k + h) - 2.0 * q(k) + q(k - h)) / (h as f64 * path.dt).powi(2);
            worst_v = worst_v.max((fd_v - path.v[k * n + i]).abs());
            worst_a = worst_a.max((fd_a - path.a[k * n + i]).abs());
            peak_a = peak_a.max(path.a[k * n + i].abs());
        }
    }
    assert!(worst_v < 2e-3 && worst_a < 0.05 && peak_a > 0.05, "v {worst_v}, a {worst_a} (peak {peak_a})");
    // A goal out of reach: an error naming the sample, before the end of the line (the arm
    // stretches towards the edge of the workspace, a singularity, so joint speeds or IK give out).
    let far = IsometryMatrix3::from_parts(Translation3::new(1.2, 0.0, 0.3), start.rotation);
    let err = cartesian_line(&model, &mut data, &q_start, &far, 10.0, &LineOptions::default()).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, Error::Trajectory(_)) && text.contains("% along the line"), "{err}");
    assert!(text.contains("leaves the workspace") || text.contains("singularity"), "{err}");
    // The same line in 0.2 s is too fast for 45 °/s joints.
    let err = cartesian_line(&model, &mut data, &q_start, &goal, 0.2, &LineOptions::default()).unwrap_err();
    assert!(err.to_string().contains("velocity limit"), "{err}");
}

#[test]
fn hard_stops_keep_every_sample_within_the_limits() {
    let model = bravo7::model::presets::bravo7().unwrap();
    // Open loop with zero torque from near the top: the arm falls onto its stops.
    let q0 = thesis_to_bravo7(&[0.0, 1.4, 0.2, 0.0, 1.4, 0.0]);
    let mut zero = JointController::constant(&model, vec![0.0; 6]).unwrap();
    let run = simulate(&model, &q0, &[0.0; 6], 3.0, &mut zero, &SimOptions::default()).unwrap();
    assert!(run.limit_stops > 0);
    for q in run.q.chunks(6) {
        for (x, j) in q.iter().zip(model.joints()) {
            assert!(*x >= j.limits.lower && *x <= j.limits.upper);
        }
    }
}

#[test]
fn divergence_is_detected_and_reported_with_its_time() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let q0 = model.mid_range();
    // Unsaturated large torque on the light wrist: speeds blow past max_speed.
    let mut push = JointController::constant(&model, vec![0.0, 0.0, 0.0, 0.0, 0.0, 50.0]).unwrap();
    let options = SimOptions { saturate: false, limits: LimitMode::Ignore, max_speed: 500.0, ..SimOptions::default() };
    match simulate(&model, &q0, &[0.0; 6], 5.0, &mut push, &options) {
        Err(Error::Diverged { time, reason }) => {
            assert!(time > 0.0 && time < 5.0 && reason.contains("joint 6"), "{time} {reason}");
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    // A controller that returns NaN is stopped at once.
    struct Broken;
    impl Controller for Broken {
        fn torque(&mut self, _: &Model, _: &mut Data, t: f64, _: &[f64], _: &[f64], tau: &mut [f64]) -> bravo7::Result<()> {
            tau.fill(if t > 0.5 { f64::NAN } else { 0.0 });
            Ok(())
        }
    }
    let err = simulate(&model, &q0, &[0.0; 6], 2.0, &mut Broken, &options).unwrap_err();
    assert!(matches!(err, Error::Diverged { time, .. } if (time - 0.501).abs() < 1e-9), "{err}");
    // The adaptive integrator reports a collapsing step rather than grinding on.
    let mut push = JointController::constant(&model, vec![0.0, 0.0, 0.0, 0.0, 0.0, 1e9]).unwrap();
    let dp = SimOptions { integrator: Integrator::DormandPrince { rtol: 1e-12, atol: 1e-14 }, max_speed: 1e12, ..options };
    assert!(matches!(simulate(&model, &q0, &[0.0; 6], 1.0, &mut push, &dp), Err(Error::Diverged { .. })));
    // A blow-up inside the dynamics (a torque of 1e300, unsaturated, overflows ABA's acceleration
    // within the step) is a divergence like the others, with its time, not the dynamics' error.
    let mut huge = JointController::constant(&model, vec![0.0, 0.0, 0.0, 0.0, 0.0, 1e300]).unwrap();
    match simulate(&model, &q0, &[0.0; 6], 1.0, &mut huge, &options) {
        Err(Error::Diverged { time, reason }) => assert!(time < 0.01 && reason.contains("blew up"), "{time} {reason}"),
        other => panic!("expected a divergence, got {other:?}"),
    }
    // So is a start so fast that a Runge-Kutta stage overflows.
    let fast = [0.0, 0.0, 0.0, 0.0, 0.0, 1e200];
    let unbounded = SimOptions { max_speed: f64::INFINITY, ..options };
    let mut zero = JointController::constant(&model, vec![0.0; 6]).unwrap();
    let err = simulate(&model, &q0, &fast, 1.0, &mut zero, &unbounded).unwrap_err();
    assert!(matches!(err, Error::Diverged { .. }), "{err}");
    // Bad settings are refused by name.
    let bad = SimOptions { dt: 0.0, ..SimOptions::default() };
    assert!(simulate(&model, &q0, &[0.0; 6], 1.0, &mut Broken, &bad).unwrap_err().to_string().starts_with("dt:"));
}

/// `bravo7_mk2`'s actuator friction (smooth Coulomb 9.48 N·m over 0.01 rad/s, 20.6 N·m·s/rad) is
/// stiff: explicit RK4 at 1 kHz diverges; the friction-implicit Euler is stable at 1 kHz and
/// converges to an adaptive reference as dt shrinks (measured errors 3.9e-2, 4.1e-3, 7.4e-5 rad at
/// 2, 1 and 0.5 ms: faster than first order here, the coarse steps smearing the stick-slip).
#[test]
fn implicit_euler_is_stable_under_stiff_friction_and_converges() {
    let mut model = bravo7::model::presets::bravo7_mk2().unwrap();
    model = model.with_medium(Medium::fresh_water()).unwrap();
    let q0 = model.mid_range();
    let v0 = [0.3, -0.2, 0.2, 0.4, -0.3, 0.5];
    let t_end = 0.5;
    let mut zero = JointController::constant(&model, vec![0.0; 6]).unwrap();
    let base = SimOptions { limits: LimitMode::Ignore, saturate: false, ..SimOptions::default() };
    let rk4 = simulate(&model, &q0, &v0, t_end, &mut zero, &base);
    assert!(matches!(rk4, Err(Error::Diverged { .. })), "RK4 at 1 kHz was expected to diverge here");
    let reference = simulate(
        &model,
        &q0,
        &v0,
        t_end,
        &mut zero,
        &SimOptions { integrator: Integrator::DormandPrince { rtol: 1e-10, atol: 1e-12 }, ..base },
    )
    .unwrap();
    let end = |r: &SimResult| r.q[r.q.len() - 6..].to_vec();
    let errors: Vec<f64> = [2e-3, 1e-3, 5e-4]
        .iter()
        .map(|dt| {
            let r = simulate(&model, &q0, &v0, t_end, &mut zero, &SimOptions { dt: *dt, integrator: Integrator::ImplicitEuler, ..base })
                .unwrap();
            max_abs_diff(&end(&r), &end(&reference))
        })
        .collect();
    for w in errors.windows(2) {
        assert!(w[0] / w[1] > 1.6, "converging: {errors:?}");
    }
    assert!(errors[1] < 1e-2 && errors[2] < 1e-3, "{errors:?}");
}

#[test]
fn an_interrupted_run_stops_at_the_next_check_with_an_error() {
    use bravo7::sim::{simulate_recorded, ControlLaw, JointController, Reference, SimOptions, INTERRUPT_PERIODS};
    let model = bravo7::model::presets::bravo7().unwrap();
    let q0 = model.mid_range();
    let mut controller = JointController::new(&model, ControlLaw::Constant { torque: vec![0.0; 6] }, Reference::Hold(q0.clone())).unwrap();
    let options = SimOptions { limits: bravo7::sim::LimitMode::Ignore, ..SimOptions::default() };
    let mut asked = 0;
    let mut stop_on_third = || {
        asked += 1;
        asked == 3
    };
    // 100 s at 1 kHz: far longer than three checks.
    let result = simulate_recorded(&model, &q0, &[0.0; 6], 100.0, &mut controller, &options, &mut stop_on_third);
    assert!(matches!(result, Err((bravo7::Error::Interrupted, _))), "{:?}", result.map(|_| ()).map_err(|(e, _)| e));
    assert_eq!(asked, 3);
    // Never interrupted, it runs to the end and asks once per INTERRUPT_PERIODS periods.
    let mut asked = 0;
    let run = simulate_recorded(&model, &q0, &[0.0; 6], 5.0, &mut controller, &options, &mut || {
        asked += 1;
        false
    })
    .unwrap();
    assert_eq!(run.t.len(), 5001);
    assert_eq!(asked, 5001 / INTERRUPT_PERIODS);
}

#[test]
fn set_state_puts_the_state_back_and_refuses_bad_input_unchanged() {
    let model = bravo7::model::presets::bravo7().unwrap();
    let q0 = vec![-3.1, 1.6, 1.6, 0.0, 1.6, 0.0];
    let mut sim = bravo7::sim::Simulator::new(&model, &q0, &[0.0; 6], bravo7::sim::SimOptions::default()).unwrap();
    let mut zero = bravo7::sim::JointController::constant(&model, vec![0.0; 6]).unwrap();
    for _ in 0..50 {
        sim.step(&mut zero).unwrap();
    }
    assert!(sim.q() != q0.as_slice(), "the arm fell");
    let t = sim.time();
    sim.set_state(&q0, &[0.5; 6]).unwrap();
    assert_eq!((sim.q(), sim.v(), sim.time()), (q0.as_slice(), [0.5; 6].as_slice(), t));
    let e = sim.set_state(&q0[..5], &[0.0; 6]).unwrap_err().to_string();
    assert!(e.contains('q') && e.contains('6') && e.contains('5'), "{e}");
    let e = sim.set_state(&q0, &[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0]).unwrap_err().to_string();
    assert!(e.contains('v') && e.contains("NaN"), "{e}");
    assert_eq!((sim.q(), sim.v()), (q0.as_slice(), [0.5; 6].as_slice()), "unchanged by the refusals");
}
