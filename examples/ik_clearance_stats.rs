//! Success rate and time per solve of IK that keeps clear (`IkOptions::clearance`), on reachable
//! targets away from obstacles: FK of seeded random configurations within the limits whose closest
//! checked pair (self and obstacles) keeps the clearance with 5 mm to spare. The arm stands in a
//! corner of a tank (a floor 0.25 m below its base, a wall 0.55 m in front, a crate beside it, as
//! `tests/ik_clearance.rs`). Guesses: the middle of the limits, and random configurations.
//!
//!     cargo run --release --example ik_clearance_stats -- [COUNT=10000] [PRESETS=bravo7,bravo7_mk2_ft]
//!
//! Prints one JSON line per preset and guess; every converged answer is checked for its pose and
//! its clearance here (a false success is counted, not trusted).

use std::time::Instant;

use bravo7::clearance::closest_pair;
use bravo7::collision::Shape;
use bravo7::ik::{solve, IkOptions, IkWorkspace};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::{presets, CollisionObject};
use bravo7::random::Rng;
use bravo7::{Data, Frame, Model};
use nalgebra::{IsometryMatrix3, Vector3};

const CLEARANCE: f64 = 0.01;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let count: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let names: Vec<String> =
        args.get(1).map_or(vec!["bravo7".into(), "bravo7_mk2_ft".into()], |s| s.split(',').map(str::to_owned).collect());
    for name in &names {
        let model = arm_in_a_corner(name);
        for guess in ["mid_range", "random"] {
            run(&model, name, count, guess);
        }
    }
}

fn arm_in_a_corner(name: &str) -> Model {
    let model = presets::by_name(name).expect("a preset name").unwrap();
    let mut geometry = model.collision_geometry().clone();
    let wall = IsometryMatrix3::new(Vector3::new(0.55, 0.0, 0.0), Vector3::new(0.0, -std::f64::consts::FRAC_PI_2, 0.0));
    let obstacles = [
        ("floor", IsometryMatrix3::translation(0.0, 0.0, -0.25), Shape::half_space()),
        ("wall", wall, Shape::half_space()),
        ("crate", IsometryMatrix3::translation(0.1, 0.45, 0.0), Shape::cuboid([0.3, 0.2, 0.5])),
    ];
    for (name, placement, shape) in obstacles {
        let k = geometry.add(CollisionObject { name: name.into(), frame: Frame::World, placement, shape: shape.unwrap() }).unwrap();
        geometry.allow_same_and_adjacent_frames_of(k);
    }
    model.with_collision_geometry(geometry).unwrap()
}

fn clearance(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    closest_pair(model, data, q).unwrap().map_or(f64::INFINITY, |c| c.distance.distance)
}

fn run(model: &Model, name: &str, count: usize, guess: &str) {
    let n = model.dof();
    let mut data = Data::new(model);
    let mut ws = IkWorkspace::new(model);
    let mut rng = Rng::new(2027);
    let options = IkOptions { clearance: Some(CLEARANCE), ..IkOptions::default() };
    let (mut q_true, mut seed, mut q) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut tried, mut converged, mut false_successes) = (0usize, 0usize, 0usize);
    let mut times = Vec::with_capacity(count);
    while tried < count {
        model.random_configuration(&mut rng, &mut q_true);
        if clearance(model, &mut data, &q_true) < CLEARANCE + 0.005 {
            continue;
        }
        match guess {
            "random" => model.random_configuration(&mut rng, &mut seed),
            _ => seed.copy_from_slice(&model.mid_range()),
        }
        tried += 1;
        let target = *forward_kinematics(model, &mut data, &q_true).unwrap();
        let start = Instant::now();
        let report = solve(model, &mut ws, &target, &seed, &mut q, &options).unwrap();
        times.push(start.elapsed().as_secs_f64());
        if report.converged {
            converged += 1;
            let reached = *forward_kinematics(model, &mut data, &q).unwrap();
            let off = (reached.translation.vector - target.translation.vector).norm();
            if off > 1.01e-6 || clearance(model, &mut data, &q) < CLEARANCE {
                false_successes += 1;
            }
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "{{\"preset\": \"{name}\", \"guess\": \"{guess}\", \"targets\": {tried}, \"converged\": {converged}, \"success\": {:.6}, \"false_successes\": {false_successes}, \"median_us\": {:.1}, \"p99_us\": {:.1}, \"checked_pairs\": {}}}",
        converged as f64 / tried as f64,
        times[times.len() / 2] * 1e6,
        times[times.len() * 99 / 100] * 1e6,
        bravo7::clearance::checked_pair_count(model)
    );
}
