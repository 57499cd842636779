//! The core's calls on the `thesis` model in air, each timed as its best of many rounds over 1000
//! seeded random states (q in ±π, q̇ in ±2, q̈ in ±5, as Pinocchio's `bench_pin`): robust to a shared
//! machine's slow spells, which only ever add time. `bench/core_vs_pinocchio.sh` runs it alternately
//! with Pinocchio's C++ benchmark and keeps each side's best.
//!
//! Run: `taskset -c 1 cargo run --release --example core_timings [rounds]` (ns per call).

use std::hint::black_box;
use std::time::Instant;

use bravo7::dynamics::{aba, gravity_torque, mass_matrix, nonlinear_effects, parameter_count, regressor, rnea};
use bravo7::jacobian::{tool_jacobian, JacobianFrame};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::presets;
use bravo7::random::Rng;
use bravo7::Data;
use nalgebra::DMatrix;

const POOL: usize = 1000;

fn main() {
    let rounds: usize = std::env::args().nth(1).map_or(200, |r| r.parse().expect("rounds"));
    let model = presets::thesis().unwrap();
    let n = model.dof();
    let mut rng = Rng::new(2024);
    let mut pool = |lo: f64, hi: f64| {
        let mut x = vec![0.0; POOL * n];
        rng.fill_uniform(&mut x, lo, hi);
        x
    };
    let (q, v, a) = (pool(-std::f64::consts::PI, std::f64::consts::PI), pool(-2.0, 2.0), pool(-5.0, 5.0));
    let mut data = Data::new(&model);
    let mut tau = vec![0.0; POOL * n];
    for k in 0..POOL {
        let r = k * n..(k + 1) * n;
        tau[r.clone()].copy_from_slice(rnea(&model, &mut data, &q[r.clone()], &v[r.clone()], &a[r]).unwrap().as_slice());
    }
    let mut y = DMatrix::zeros(n, parameter_count(&model));
    let names =
        ["forward_kinematics", "tool_jacobian (world)", "rnea", "nonlinear_effects", "mass_matrix", "aba", "gravity_torque", "regressor"];
    let mut best = [f64::INFINITY; 8];
    for _ in 0..rounds {
        for (call, best) in best.iter_mut().enumerate() {
            let start = Instant::now();
            for k in 0..POOL {
                let r = k * n..(k + 1) * n;
                let (q, v, a, t) = (&q[r.clone()], &v[r.clone()], &a[r.clone()], &tau[r]);
                match call {
                    0 => drop(black_box(forward_kinematics(&model, &mut data, q).unwrap())),
                    1 => drop(black_box(tool_jacobian(&model, &mut data, q, JacobianFrame::World).unwrap())),
                    2 => drop(black_box(rnea(&model, &mut data, q, v, a).unwrap())),
                    3 => drop(black_box(nonlinear_effects(&model, &mut data, q, v).unwrap())),
                    4 => drop(black_box(mass_matrix(&model, &mut data, q).unwrap())),
                    5 => drop(black_box(aba(&model, &mut data, q, v, t).unwrap())),
                    6 => drop(black_box(gravity_torque(&model, &mut data, q).unwrap())),
                    _ => regressor(&model, &mut data, q, v, a, black_box(&mut y)).unwrap(),
                }
            }
            *best = best.min(start.elapsed().as_nanos() as f64 / POOL as f64);
        }
    }
    println!("bravo7 core, thesis model, air: best of {rounds} rounds of {POOL} calls, ns per call");
    for (name, t) in names.iter().zip(best) {
        println!("  {name:<24} {t:8.1}");
    }
}
