//! criterion benchmark of the simulation loop: one simulated second at 1 kHz (1000 control periods)
//! of the `bravo7` model under PD + gravity compensation and under computed torque, with RK4 and
//! semi-implicit Euler, in air and in fresh water; and `bravo7_mk2` with its stiff friction under
//! the friction-implicit Euler. Time per simulated second = 1 / (real-time factor).
//! Run: `taskset -c 1 cargo bench --bench sim`.

use std::hint::black_box;

use bravo7::model::Medium;
use bravo7::model::{presets, Model};
use bravo7::sim::{ControlLaw, Integrator, JointController, Quintic, Reference, SimOptions, Simulator};
use criterion::{criterion_group, criterion_main, Criterion};

/// 1000 control periods from rest at `q0` under `law` following `reference`.
fn one_simulated_second(model: &Model, law: &ControlLaw, reference: &Reference, q0: &[f64], options: SimOptions) -> f64 {
    let mut controller = JointController::new(model, law.clone(), reference.clone()).unwrap();
    let mut sim = Simulator::new(model, q0, &vec![0.0; model.dof()], options).unwrap();
    for _ in 0..1000 {
        sim.step(&mut controller).unwrap();
    }
    black_box(sim.q()[0])
}

fn sim(c: &mut Criterion) {
    for (medium_name, medium) in [("air", Medium::air()), ("fresh water", Medium::fresh_water())] {
        let mut model = presets::bravo7().unwrap();
        model = model.with_medium(medium).unwrap();
        let q0 = model.mid_range();
        let goal: Vec<f64> = q0.iter().map(|q| q + 0.3).collect();
        let reference = Reference::Quintic(Quintic::time_scaled(&model, q0.clone(), goal, 0.8).unwrap());
        let mut group = c.benchmark_group(format!("sim/bravo7 {medium_name}"));
        group.sample_size(20);
        let laws = [
            (
                "PD+gravity",
                ControlLaw::PdGravity { kp: vec![200.0, 200.0, 100.0, 20.0, 20.0, 2.0], kd: vec![30.0, 30.0, 15.0, 2.0, 2.0, 0.1] },
            ),
            ("computed torque", ControlLaw::ComputedTorque { kp: vec![400.0; 6], kd: vec![40.0; 6] }),
        ];
        for (law_name, law) in laws {
            for (integrator_name, integrator) in [("RK4", Integrator::Rk4), ("semi-implicit Euler", Integrator::SemiImplicitEuler)] {
                let options = SimOptions { integrator, dt: 1e-3, ..SimOptions::default() };
                group.bench_function(format!("{law_name}, {integrator_name}, 1 s at 1 kHz"), |b| {
                    b.iter(|| one_simulated_second(&model, &law, &reference, &q0, options))
                });
            }
        }
        group.finish();
    }
}

/// `bravo7_mk2` in fresh water with its stiff actuator friction: the friction-implicit Euler at 1 kHz
/// (the explicit integrators diverge there).
fn sim_stiff(c: &mut Criterion) {
    let mut model = presets::bravo7_mk2().unwrap();
    model = model.with_medium(Medium::fresh_water()).unwrap();
    let q0 = model.mid_range();
    let goal: Vec<f64> = q0.iter().map(|q| q + 0.3).collect();
    let reference = Reference::Quintic(Quintic::time_scaled(&model, q0.clone(), goal, 0.8).unwrap());
    let law = ControlLaw::ComputedTorque { kp: vec![100.0; 6], kd: vec![20.0; 6] };
    let options = SimOptions { integrator: Integrator::ImplicitEuler, dt: 1e-3, ..SimOptions::default() };
    let mut group = c.benchmark_group("sim/bravo7_mk2 fresh water, friction");
    group.sample_size(20);
    group.bench_function("computed torque, implicit Euler, 1 s at 1 kHz", |b| {
        b.iter(|| one_simulated_second(&model, &law, &reference, &q0, options))
    });
    group.finish();
}

criterion_group!(benches, sim, sim_stiff);
criterion_main!(benches);
