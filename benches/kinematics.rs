//! criterion benchmarks of forward kinematics and tool Jacobians, single calls and batches, on every
//! preset. Inputs: a pool of 1000 distinct seeded random configurations cycled through, as the
//! Pinocchio comparison in `../shared/peers` does.
//!
//! Run: `cargo bench --bench kinematics` (pin to one core with `taskset -c 1` for stable figures).

use std::hint::black_box;

use bravo7::jacobian::{tool_jacobian, tool_jacobians_batch};
use bravo7::kinematics::{forward_kinematics, tool_poses_batch};
use bravo7::model::presets;
use bravo7::random::Rng;
use bravo7::{Data, JacobianFrame, Model};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};

const POOL: usize = 1000;

fn pool(model: &Model, seed: u64) -> Vec<f64> {
    let mut rng = Rng::new(seed);
    let mut qs = vec![0.0; POOL * model.dof()];
    rng.fill_uniform(&mut qs, -std::f64::consts::PI, std::f64::consts::PI);
    qs
}

fn single_calls(c: &mut Criterion) {
    for name in presets::PRESET_NAMES {
        let model = presets::by_name(name).unwrap().unwrap();
        let n = model.dof();
        let qs = pool(&model, 1);
        let mut data = Data::new(&model);
        let mut group = c.benchmark_group(format!("kinematics/{name}"));
        group.throughput(Throughput::Elements(POOL as u64));
        group.bench_function("forward_kinematics (1000 calls)", |b| {
            b.iter(|| {
                for q in qs.chunks_exact(n) {
                    black_box(forward_kinematics(&model, &mut data, black_box(q)).unwrap());
                }
            })
        });
        group.bench_function("tool_jacobian world (1000 calls)", |b| {
            b.iter(|| {
                for q in qs.chunks_exact(n) {
                    black_box(tool_jacobian(&model, &mut data, black_box(q), JacobianFrame::World).unwrap());
                }
            })
        });
        group.bench_function("tool_jacobian tool (1000 calls)", |b| {
            b.iter(|| {
                for q in qs.chunks_exact(n) {
                    black_box(tool_jacobian(&model, &mut data, black_box(q), JacobianFrame::Tool).unwrap());
                }
            })
        });
        group.finish();
    }
}

fn batches(c: &mut Criterion) {
    let model = presets::thesis().unwrap();
    let n = model.dof();
    let mut data = Data::new(&model);
    let mut group = c.benchmark_group("kinematics_batch/thesis");
    for count in [1_000usize, 100_000] {
        let mut rng = Rng::new(2);
        let mut qs = vec![0.0; count * n];
        rng.fill_uniform(&mut qs, -3.0, 3.0);
        group.throughput(Throughput::Elements(count as u64));
        let mut poses = vec![0.0; count * 16];
        group.bench_function(format!("tool_poses_batch N={count}"), |b| {
            b.iter(|| tool_poses_batch(&model, &mut data, black_box(&qs), &mut poses).unwrap())
        });
        let mut jacs = vec![0.0; count * 6 * n];
        group.bench_function(format!("tool_jacobians_batch world N={count}"), |b| {
            b.iter_batched_ref(
                || (),
                |_| tool_jacobians_batch(&model, &mut data, black_box(&qs), JacobianFrame::World, &mut jacs).unwrap(),
                BatchSize::SmallInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, single_calls, batches);
criterion_main!(benches);
