//! criterion benchmark of IK on the `bravo7` model: 1000 seeded random reachable targets (FK of
//! random configurations within the limits), initial guess at mid-range. Prints the success rate of
//! the pool once. Run: `taskset -c 1 cargo bench --bench ik`.

use std::hint::black_box;

use bravo7::ik::{solve, IkOptions};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::presets;
use bravo7::random::Rng;
use bravo7::Data;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn ik(c: &mut Criterion) {
    let model = presets::bravo7().unwrap();
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut ws = bravo7::ik::IkWorkspace::new(&model);
    let mut rng = Rng::new(2024);
    let mid = model.mid_range();
    let targets: Vec<_> = (0..1000)
        .map(|_| {
            let mut q = vec![0.0; n];
            model.random_configuration(&mut rng, &mut q);
            *forward_kinematics(&model, &mut data, &q).unwrap()
        })
        .collect();
    let options = IkOptions::default();
    let mut q = vec![0.0; n];
    let converged = targets.iter().filter(|t| solve(&model, &mut ws, t, &mid, &mut q, &options).unwrap().converged).count();
    println!("ik/bravo7: {converged}/{} targets converged (tolerance 1e-6 m, 1e-6 rad)", targets.len());
    let mut group = c.benchmark_group("ik/bravo7");
    group.throughput(Throughput::Elements(targets.len() as u64));
    group.sample_size(10);
    group.bench_function("solve (1000 targets)", |b| {
        b.iter(|| {
            for t in &targets {
                black_box(solve(&model, &mut ws, t, &mid, &mut q, &options).unwrap());
            }
        })
    });
    group.finish();
}

criterion_group!(benches, ik);
criterion_main!(benches);
