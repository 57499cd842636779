//! The derivatives of the dynamics timed on the `thesis` model in air (the model Pinocchio's side
//! reads) and on the `bravo7` preset in air and in fresh water (its hydrodynamic cylinders: the
//! thesis model has none), each as
//! its best of many rounds over 1000 seeded random states (q in ±π, q̇ in ±2, q̈ in ±5, as
//! `bench/derivatives_pin.cpp`), beside RNEA and ABA themselves and the central differences of them
//! the derivatives replace (`4 dof` calls for `∂/∂q` and `∂/∂q̇`). `bench/derivatives_benchmark.py`
//! runs it alternately with Pinocchio's C++ and keeps each side's best.
//!
//! Run: `taskset -c 1 cargo run --release --example derivative_timings [rounds]` (ns per call).

use std::hint::black_box;
use std::time::Instant;

use bravo7::dynamics::{
    aba, aba_derivatives, aba_derivatives_with_wrenches, minverse, rnea, rnea_derivatives, rnea_derivatives_with_wrenches,
};
use bravo7::model::{presets, Medium, Model};
use bravo7::random::Rng;
use bravo7::sim::{step_derivatives, Integrator};
use bravo7::Data;

const POOL: usize = 1000;

/// Central differences of `f` by each of `q` and `v` (the cost of the derivatives without them).
fn central_differences(n: usize, q: &[f64], v: &[f64], out: &mut [f64], mut f: impl FnMut(&[f64], &[f64]) -> f64) {
    let (mut qh, mut vh) = (q.to_vec(), v.to_vec());
    let h = 1e-6;
    for k in 0..n {
        qh[k] = q[k] + h;
        let plus = f(&qh, v);
        qh[k] = q[k] - h;
        out[k] = (plus - f(&qh, v)) / (2.0 * h);
        qh[k] = q[k];
        vh[k] = v[k] + h;
        let plus = f(q, &vh);
        vh[k] = v[k] - h;
        out[n + k] = (plus - f(q, &vh)) / (2.0 * h);
        vh[k] = v[k];
    }
}

fn time(model: &Model, rounds: usize, label: &str) {
    let n = model.dof();
    let mut rng = Rng::new(2024);
    let mut pool = |lo: f64, hi: f64| {
        let mut x = vec![0.0; POOL * n];
        rng.fill_uniform(&mut x, lo, hi);
        x
    };
    let (q, v, a) = (pool(-std::f64::consts::PI, std::f64::consts::PI), pool(-2.0, 2.0), pool(-5.0, 5.0));
    let mut data = Data::new(model);
    let mut tau = vec![0.0; POOL * n];
    for k in 0..POOL {
        let r = k * n..(k + 1) * n;
        tau[r.clone()].copy_from_slice(rnea(model, &mut data, &q[r.clone()], &v[r.clone()], &a[r]).unwrap().as_slice());
    }
    let names = [
        "rnea",
        "aba",
        "rnea_derivatives",
        "aba_derivatives",
        "minverse",
        "step_derivatives (rk4)",
        "central differences of rnea",
        "central differences of aba",
        "rnea_derivatives with f_ext",
        "aba_derivatives with f_ext",
    ];
    let mut best = [f64::INFINITY; 10];
    // A wrench on every link frame and the tool (the f_ext path costs the same for any values).
    let fext: Vec<nalgebra::Vector6<f64>> =
        (0..=n).map(|k| nalgebra::Vector6::new(3.0, -2.0, 5.0, 0.1, 0.2, -0.3) * (1.0 + k as f64)).collect();
    let mut scratch = vec![0.0; 2 * n];
    for _ in 0..rounds {
        for (call, best) in best.iter_mut().enumerate() {
            let start = Instant::now();
            for k in 0..POOL {
                let r = k * n..(k + 1) * n;
                let (q, v, a, t) = (&q[r.clone()], &v[r.clone()], &a[r.clone()], &tau[r]);
                match call {
                    0 => drop(black_box(rnea(model, &mut data, q, v, a).unwrap())),
                    1 => drop(black_box(aba(model, &mut data, q, v, t).unwrap())),
                    2 => drop(black_box(rnea_derivatives(model, &mut data, q, v, a).unwrap())),
                    3 => drop(black_box(aba_derivatives(model, &mut data, q, v, t).unwrap())),
                    4 => drop(black_box(minverse(model, &mut data, q).unwrap())),
                    5 => drop(black_box(step_derivatives(model, &mut data, q, v, t, 1e-3, Integrator::Rk4).unwrap())),
                    // Every torque is computed by each call; one is kept per column (the cost is the calls).
                    6 => central_differences(n, q, v, &mut scratch, |q, v| rnea(model, &mut data, q, v, a).unwrap()[0]),
                    7 => central_differences(n, q, v, &mut scratch, |q, v| aba(model, &mut data, q, v, t).unwrap()[0]),
                    8 => drop(black_box(rnea_derivatives_with_wrenches(model, &mut data, q, v, a, &fext).unwrap())),
                    _ => drop(black_box(aba_derivatives_with_wrenches(model, &mut data, q, v, t, &fext).unwrap())),
                }
                black_box(&scratch);
            }
            *best = best.min(start.elapsed().as_nanos() as f64 / POOL as f64);
        }
    }
    println!("bravo7 core, {label}: best of {rounds} rounds of {POOL} calls, ns per call");
    for (name, t) in names.iter().zip(best) {
        println!("  {name:<30} {t:9.1}");
    }
}

fn main() {
    let rounds: usize = std::env::args().nth(1).map_or(100, |r| r.parse().expect("rounds"));
    let thesis = presets::thesis().unwrap();
    let bravo7 = presets::bravo7().unwrap();
    let water = bravo7.clone().with_medium(Medium::fresh_water()).unwrap();
    time(&thesis, rounds, "thesis model, air");
    time(&bravo7, rounds, "bravo7 preset, air");
    time(&water, rounds, "bravo7 preset, fresh water");
}
