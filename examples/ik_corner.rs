//! The IK's last corner (issue 21): reachable targets with the Bravo 7's wrist pitch near its upper
//! limit and the elbow folded, solved as a new user would (guess at mid-range, default options).
//! Counts the unconverged and prints each one (its true configuration in full precision).
//!
//!     cargo run --release --example ik_corner -- [COUNT=20000] [SEED=1]
//!
//! Class: q5 (0-based index 4) within 0.25 rad of its upper limit, q2 (index 1) in [2.2, 2.7], q3
//! (index 2) in [2.6, 3.0], the other joints uniform within their limits (target = FK of that q).

use std::time::Instant;

use bravo7::ik::{solve, IkOptions, IkWorkspace};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::presets;
use bravo7::random::Rng;
use bravo7::Data;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let seed: u64 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1);
    let model = presets::bravo7().unwrap();
    let n = model.dof();
    let upper = model.joints()[4].limits.upper;
    let mut data = Data::new(&model);
    let mut ws = IkWorkspace::new(&model);
    let mut rng = Rng::new(seed);
    let mid = model.mid_range();
    let (mut q_true, mut q) = (vec![0.0; n], vec![0.0; n]);
    let (mut failed, mut restarted, mut restarts) = (0usize, 0usize, 0usize);
    let mut times = Vec::with_capacity(count);
    for _ in 0..count {
        model.random_configuration(&mut rng, &mut q_true);
        q_true[4] = rng.uniform(upper - 0.25, upper);
        q_true[1] = rng.uniform(2.2, 2.7);
        q_true[2] = rng.uniform(2.6, 3.0);
        let target = *forward_kinematics(&model, &mut data, &q_true).unwrap();
        let start = Instant::now();
        let report = solve(&model, &mut ws, &target, &mid, &mut q, &IkOptions::default()).unwrap();
        times.push(start.elapsed().as_secs_f64() * 1e6);
        restarted += usize::from(report.restarts > 0);
        restarts += report.restarts;
        if !report.converged {
            failed += 1;
            println!("  unconverged q_true={q_true:?} q={q:.4?} {report:?}");
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{{\"count\": {count}, \"seed\": {seed}, \"unconverged\": {failed}, \"restarted\": {restarted}, \"restarts\": {restarts}, \"median_us\": {:.2}, \"p99_us\": {:.2}}}",
        times[count / 2],
        times[(count - 1) * 99 / 100]
    );
}
