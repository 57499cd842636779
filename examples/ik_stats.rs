//! Success rate, median and p99 time per IK solve on seeded random reachable targets of the `bravo7`
//! model (FK of random configurations within the limits), initial guess at mid-range.
//!
//!     cargo run --release --example ik_stats -- [COUNT=10000] [SEED=2024]
//!
//! Prints one JSON line, read by `bench/ik_benchmark.py`.

use std::time::Instant;

use bravo7::ik::{solve, IkOptions};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::presets;
use bravo7::random::Rng;
use bravo7::Data;
use nalgebra::UnitQuaternion;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let count: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2024);
    let model = presets::bravo7().unwrap();
    let mut data = Data::new(&model);
    let mut ws = bravo7::ik::IkWorkspace::new(&model);
    let mut rng = Rng::new(seed);
    let mid = model.mid_range();
    let mut q_true = vec![0.0; model.dof()];
    let options = IkOptions::default();
    let mut q = vec![0.0; model.dof()];
    let (mut ok, mut false_success) = (0usize, 0usize);
    let mut times = Vec::with_capacity(count);
    for k in 0..count {
        model.random_configuration(&mut rng, &mut q_true);
        let target = *forward_kinematics(&model, &mut data, &q_true).unwrap();
        let opts = IkOptions { seed: k as u64, ..options };
        let start = Instant::now();
        let report = solve(&model, &mut ws, &target, &mid, &mut q, &opts).unwrap();
        times.push(start.elapsed().as_secs_f64() * 1e6);
        let reached = *forward_kinematics(&model, &mut data, &q).unwrap();
        let dp = (reached.translation.vector - target.translation.vector).norm();
        let dr = UnitQuaternion::from_rotation_matrix(&(reached.rotation * target.rotation.inverse())).angle();
        if report.converged {
            ok += 1;
            if dp > 1e-6 * 1.01 || dr > 1e-6 * 1.01 {
                false_success += 1;
            }
        }
    }
    times.sort_by(f64::total_cmp);
    let pct = |p: f64| times[((times.len() as f64 - 1.0) * p).round() as usize];
    println!(
        "{{\"count\": {count}, \"converged\": {ok}, \"false_successes\": {false_success}, \"median_us\": {:.2}, \"p99_us\": {:.2}, \"mean_us\": {:.2}}}",
        pct(0.5),
        pct(0.99),
        times.iter().sum::<f64>() / times.len() as f64
    );
}
