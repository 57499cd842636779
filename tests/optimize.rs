//! The trajectory optimiser: the minimum-effort rest-to-rest motion of a single rotor against its
//! closed form, and an underwater Bravo 7 motion that reaches its goal within the torque limits,
//! re-simulated by `simulate` from the optimised torques, with less effort than a quintic's
//! inverse dynamics.

use bravo7::dynamics::rnea;
use bravo7::model::{presets, Body, Inertia, JointKind, JointLimits, JointSpec, Medium, Model, ModelBuilder};
use bravo7::optimize::{optimize_motion, MotionProblem, OptimizeOptions};
use bravo7::sim::{simulate, Controller, Integrator, LimitMode, Quintic, Reference, SimOptions};
use bravo7::Data;
use nalgebra::{IsometryMatrix3, Matrix3, Vector3};

/// Plays back torques held over periods of `dt` (the optimiser's zero-order hold).
struct Playback<'a> {
    tau: &'a [f64],
    dt: f64,
}

impl Controller for Playback<'_> {
    fn torque(&mut self, model: &Model, _: &mut Data, t: f64, _: &[f64], _: &[f64], out: &mut [f64]) -> bravo7::Result<()> {
        let n = model.dof();
        let k = ((t / self.dt).round() as usize).min(self.tau.len() / n - 1);
        out.copy_from_slice(&self.tau[k * n..(k + 1) * n]);
        Ok(())
    }
}

/// A rotor about the vertical (gravity along its axis: no gravity torque), inertia `j` kg·m².
fn rotor(j: f64) -> Model {
    let spec = JointSpec {
        name: "rotor".into(),
        kind: JointKind::Revolute,
        axis: Vector3::z(),
        continuous: false,
        limits: JointLimits { lower: -10.0, upper: 10.0, velocity: 100.0, effort: 100.0 },
    };
    ModelBuilder::new("rotor")
        .joint(spec, IsometryMatrix3::identity(), IsometryMatrix3::identity())
        .body(Body {
            name: "disc".into(),
            joint: Some(0),
            inertia: Inertia::new(1.0, Vector3::zeros(), Matrix3::from_diagonal(&Vector3::new(j, j, j))),
            volume: 0.0,
            center_of_buoyancy: Vector3::zeros(),
            hydrodynamics: None,
        })
        .build()
        .unwrap()
}

/// `min ∫ u² dt` moving a double integrator `J θ̈ = u` by `D` in `T`, rest to rest: `u(t) = J (6D/T²)(1 − 2t/T)`,
/// whose cost is `12 J² D² / T³` (the classic minimum-energy control; here with weights 1).
#[test]
fn a_rotors_minimum_effort_motion_is_the_closed_form() {
    let (j, d, duration, dt) = (0.05, 1.2, 2.0, 0.01);
    let model = rotor(j);
    let problem = MotionProblem { start: vec![0.0], goal: vec![d], duration, dt, integrator: Integrator::Rk4, weights: Some(vec![1.0]) };
    let motion = optimize_motion(&model, &problem, &OptimizeOptions::default(), None).unwrap();
    assert!(motion.converged && motion.goal_error < 1e-6, "{:?}", motion.history.last());
    let closed = 12.0 * j * j * d * d / duration.powi(3);
    assert!((motion.effort - closed).abs() < 1e-3 * closed, "effort {} against the closed form {closed}", motion.effort);
    // The torque profile, sample by sample (at mid-period, the hold's average).
    let steps = motion.tau.len();
    for (k, u) in motion.tau.iter().enumerate() {
        let t = (k as f64 + 0.5) * dt;
        let exact = j * 6.0 * d / (duration * duration) * (1.0 - 2.0 * t / duration);
        assert!((u - exact).abs() < 2e-3 * j * 6.0 * d / (duration * duration), "step {k} of {steps}: {u} against {exact}");
    }
    // Negative check: the same motion in half the time costs eight times as much.
    let fast = optimize_motion(&model, &MotionProblem { duration: duration / 2.0, ..problem }, &OptimizeOptions::default(), None).unwrap();
    assert!((fast.effort / motion.effort - 8.0).abs() < 0.05, "{}", fast.effort / motion.effort);
}

/// The Bravo 7 under water, 1.2 s between two poses at 50 Hz: the goal reached at rest to 1e-6, the torque
/// limits held, `simulate` from the optimised torques following the optimiser's states, and less
/// effort than the inverse dynamics of the quintic between the same poses (the optimiser's warm
/// start).
#[test]
fn an_underwater_motion_reaches_its_goal_within_the_limits_with_less_effort_than_a_quintic() {
    let model = presets::bravo7().unwrap().with_medium(Medium::fresh_water()).unwrap();
    let n = model.dof();
    let (start, goal) = (vec![-3.0, 1.2, 0.4, 0.5, 0.8, 2.9], vec![-2.2, 1.9, 0.9, 1.1, 1.6, 3.3]);
    let (duration, dt): (f64, f64) = (1.2, 0.02);
    let steps = (duration / dt).round() as usize;
    // The quintic's inverse-dynamics torques at each period's start, held.
    let quintic = Reference::Quintic(Quintic::new(start.clone(), goal.clone(), duration).unwrap());
    let mut data = Data::new(&model);
    let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut warm = Vec::with_capacity(steps * n);
    for k in 0..steps {
        quintic.sample(k as f64 * dt, &mut q, &mut v, &mut a);
        warm.extend_from_slice(rnea(&model, &mut data, &q, &v, &a).unwrap().as_slice());
    }
    let problem = MotionProblem { start: start.clone(), goal: goal.clone(), duration, dt, integrator: Integrator::Rk4, weights: None };
    let motion = optimize_motion(&model, &problem, &OptimizeOptions::default(), Some(&warm)).unwrap();
    assert!(motion.converged && motion.goal_error < 1e-6, "{:?}", motion.history.last());
    for (k, u) in motion.tau.iter().enumerate() {
        assert!(u.abs() <= model.joints()[k % n].limits.effort, "step {}: {u}", k / n);
    }
    let weighted =
        |tau: &[f64]| tau.chunks(n).map(|u| dt * u.iter().zip(&motion.weights).map(|(t, w)| w * t * t).sum::<f64>()).sum::<f64>();
    assert!((weighted(&motion.tau) - motion.effort).abs() < 1e-12 * motion.effort);
    assert!(motion.effort < 0.9 * weighted(&warm), "optimised {} against the quintic's {}", motion.effort, weighted(&warm));
    let options = SimOptions { dt, integrator: Integrator::Rk4, limits: LimitMode::Ignore, saturate: false, ..SimOptions::default() };
    let run = simulate(&model, &start, &vec![0.0; n], duration, &mut Playback { tau: &motion.tau, dt }, &options).unwrap();
    let worst = run.q.iter().zip(&motion.q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9, "simulate departs from the optimiser's states by {worst:e} rad");
}
