//! criterion benchmarks of the dynamics on the `thesis` model, in air and in fresh water (drag and
//! added mass on the `bravo7` bodies), over a pool of 1000 seeded random states.
//!
//! Run: `taskset -c 1 cargo bench --bench dynamics`.

use std::hint::black_box;

use bravo7::dynamics::{aba, coriolis_matrix, gravity_torque, mass_matrix, nonlinear_effects, parameter_count, regressor, rnea};
use bravo7::model::presets;
use bravo7::model::Medium;
use bravo7::random::Rng;
use bravo7::{Data, Model};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

const POOL: usize = 1000;

fn bench_model(c: &mut Criterion, label: &str, model: &Model) {
    let n = model.dof();
    let mut rng = Rng::new(2024);
    let mut pool = |lo: f64, hi: f64| {
        let mut x = vec![0.0; POOL * n];
        rng.fill_uniform(&mut x, lo, hi);
        x
    };
    let (qs, vs, as_) = (pool(-std::f64::consts::PI, std::f64::consts::PI), pool(-2.0, 2.0), pool(-5.0, 5.0));
    let mut data = Data::new(model);
    let mut taus = vec![0.0; POOL * n];
    for k in 0..POOL {
        let r = k * n..(k + 1) * n;
        taus[r.clone()].copy_from_slice(rnea(model, &mut data, &qs[r.clone()], &vs[r.clone()], &as_[r]).unwrap().as_slice());
    }
    let states = |k: usize| k * n..(k + 1) * n;
    let mut group = c.benchmark_group(format!("dynamics/{label}"));
    group.throughput(Throughput::Elements(POOL as u64));
    group.bench_function("rnea (1000 calls)", |b| {
        b.iter(|| {
            for k in 0..POOL {
                black_box(rnea(model, &mut data, &qs[states(k)], &vs[states(k)], &as_[states(k)]).unwrap());
            }
        })
    });
    group.bench_function("mass_matrix (1000 calls)", |b| {
        b.iter(|| {
            for k in 0..POOL {
                black_box(mass_matrix(model, &mut data, &qs[states(k)]).unwrap());
            }
        })
    });
    group.bench_function("aba (1000 calls)", |b| {
        b.iter(|| {
            for k in 0..POOL {
                black_box(aba(model, &mut data, &qs[states(k)], &vs[states(k)], &taus[states(k)]).unwrap());
            }
        })
    });
    group.bench_function("gravity_torque (1000 calls)", |b| {
        b.iter(|| {
            for k in 0..POOL {
                black_box(gravity_torque(model, &mut data, &qs[states(k)]).unwrap());
            }
        })
    });
    group.bench_function("nonlinear_effects (1000 calls)", |b| {
        b.iter(|| {
            for k in 0..POOL {
                black_box(nonlinear_effects(model, &mut data, &qs[states(k)], &vs[states(k)]).unwrap());
            }
        })
    });
    let mut y = nalgebra::DMatrix::zeros(n, parameter_count(model));
    group.bench_function("regressor (1000 calls)", |b| {
        b.iter(|| {
            for k in 0..POOL {
                regressor(model, &mut data, &qs[states(k)], &vs[states(k)], &as_[states(k)], &mut y).unwrap();
                black_box(&y);
            }
        })
    });
    group.bench_function("coriolis_matrix (1000 calls)", |b| {
        b.iter(|| {
            for k in 0..POOL {
                black_box(coriolis_matrix(model, &mut data, &qs[states(k)], &vs[states(k)]).unwrap());
            }
        })
    });
    group.finish();
}

fn dynamics(c: &mut Criterion) {
    let thesis = presets::thesis().unwrap();
    bench_model(c, "thesis_air", &thesis);
    let bravo7 = presets::bravo7().unwrap();
    bench_model(c, "bravo7_air", &bravo7);
    let mut wet = bravo7.clone();
    wet = wet.with_medium(Medium::fresh_water()).unwrap();
    bench_model(c, "bravo7_fresh_water", &wet);
}

criterion_group!(benches, dynamics);
criterion_main!(benches);
