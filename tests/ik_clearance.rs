//! IK that keeps clear (`IkOptions::clearance`): reachable targets whose configurations keep the
//! clearance are found with it kept, a target inside an obstacle is never reported converged, and
//! the clearance changes what the solver returns where the free solution would collide.

use bravo7::clearance::closest_pair;
use bravo7::collision::Shape;
use bravo7::ik::{solve, IkOptions, IkWorkspace};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::{presets, CollisionObject};
use bravo7::random::Rng;
use bravo7::{Data, Frame, Model};
use nalgebra::{IsometryMatrix3, Vector3};

const MIN_DISTANCE: f64 = 0.01;

/// The Bravo 7 in a corner of a tank: a floor 0.25 m below its base, a wall 0.55 m in front of it
/// (a half-space facing −x), and a box beside it.
fn arm_in_a_corner(name: &str) -> Model {
    let model = presets::by_name(name).unwrap().unwrap();
    let mut geometry = model.collision_geometry().clone();
    // The half-space's solid is its frame's z ≤ 0: turned so that its +z is world −x, at x = 0.55.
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

fn random_q(model: &Model, rng: &mut Rng) -> Vec<f64> {
    model.lower().iter().zip(model.upper()).map(|(&lo, hi)| rng.uniform(lo.max(-3.1), hi.min(3.1))).collect()
}

/// The closest checked pair's distance at `q`.
fn clearance(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    closest_pair(model, data, q).unwrap().map_or(f64::INFINITY, |c| c.distance.distance)
}

/// Full poses from random guesses, and positions alone (three joints to spare) from guesses that
/// are themselves in collision: every target found, with the clearance kept. From such a guess the
/// free solver (no `min_distance`) mostly stays in collision, so the clearance is what the answers owe
/// their clearance to.
#[test]
fn reachable_clear_targets_are_found_with_the_clearance_kept() {
    let mut rng = Rng::new(71);
    for name in ["bravo7", "bravo7_mk2_ft"] {
        let model = arm_in_a_corner(name);
        let mut data = Data::new(&model);
        let mut ws = IkWorkspace::new(&model);
        let mut q = vec![0.0; model.dof()];
        for position_only in [false, true] {
            let mask = if position_only { [true, true, true, false, false, false] } else { [true; 6] };
            let free = IkOptions { mask, ..IkOptions::default() };
            let with = IkOptions { clearance: Some(MIN_DISTANCE), ..free };
            let (mut tried, mut free_would_collide) = (0, 0);
            let mut failed = Vec::new();
            while tried < 200 {
                // A target whose own configuration keeps the clearance with 5 mm to spare.
                let q_true = random_q(&model, &mut rng);
                if clearance(&model, &mut data, &q_true) < MIN_DISTANCE + 0.005 {
                    continue;
                }
                let seed = random_q(&model, &mut rng);
                if position_only && clearance(&model, &mut data, &seed) >= 0.0 {
                    continue;
                }
                tried += 1;
                let target = *forward_kinematics(&model, &mut data, &q_true).unwrap();
                let report = solve(&model, &mut ws, &target, &seed, &mut q, &with).unwrap();
                if report.converged {
                    let kept = clearance(&model, &mut data, &q);
                    assert!(kept >= MIN_DISTANCE, "{name}: converged at a clearance of {kept} m");
                    let reached = *forward_kinematics(&model, &mut data, &q).unwrap();
                    assert!((reached.translation.vector - target.translation.vector).norm() <= 1.01e-6);
                } else {
                    failed.push((q_true.clone(), seed.clone(), report));
                }
                if solve(&model, &mut ws, &target, &seed, &mut q, &free).unwrap().converged
                    && clearance(&model, &mut data, &q) < MIN_DISTANCE
                {
                    free_would_collide += 1;
                }
            }
            eprintln!("{name} (position only: {position_only}): {} of {tried} clear targets not found; the free solver's answer collides on {free_would_collide}", failed.len());
            assert!(failed.is_empty(), "{name}: {} of {tried} not found: {failed:?}", failed.len());
            if position_only {
                assert!(free_would_collide > tried / 5, "{name}: only {free_would_collide} free answers collide: the test proves nothing");
            }
        }
    }
}

#[test]
fn a_target_inside_an_obstacle_is_never_converged() {
    let model = arm_in_a_corner("bravo7");
    let mut data = Data::new(&model);
    let mut ws = IkWorkspace::new(&model);
    let with = IkOptions { clearance: Some(MIN_DISTANCE), max_restarts: 20, ..IkOptions::default() };
    let mut rng = Rng::new(73);
    let mut q = vec![0.0; 6];
    let mut free_reached = 0;
    let mut tried = 0;
    while tried < 40 {
        // A configuration whose tool is 2–8 cm beyond the wall (x > 0.57) or below the floor.
        let q_true = random_q(&model, &mut rng);
        let tool = *forward_kinematics(&model, &mut data, &q_true).unwrap();
        let p = tool.translation.vector;
        if !(p.x > 0.57 && p.x < 0.63 || p.z < -0.27 && p.z > -0.33) {
            continue;
        }
        tried += 1;
        let report = solve(&model, &mut ws, &tool, &model.mid_range(), &mut q, &with).unwrap();
        assert!(!report.converged, "a target {p:?} inside the wall or the floor converged");
        assert!(clearance(&model, &mut data, &q) < MIN_DISTANCE || report.position_error > 1e-6);
        free_reached += usize::from(solve(&model, &mut ws, &tool, &model.mid_range(), &mut q, &IkOptions::default()).unwrap().converged);
    }
    // The same targets are reachable when the obstacles are ignored.
    assert!(free_reached >= 30, "only {free_reached} of {tried} reachable without the clearance");
}

#[test]
fn clearance_is_validated_by_name() {
    let model = arm_in_a_corner("bravo7");
    let mut ws = IkWorkspace::new(&model);
    let mut q = vec![0.0; 6];
    let target = IsometryMatrix3::translation(0.3, 0.0, 0.2);
    for bad in [f64::NAN, f64::INFINITY, 2.0] {
        let o = IkOptions { clearance: Some(bad), ..IkOptions::default() };
        let e = solve(&model, &mut ws, &target, &model.mid_range(), &mut q, &o).unwrap_err().to_string();
        assert!(e.contains("clearance") && e.contains("expected"), "{e}");
    }
}

/// A straight line of the tool towards the wall: free, the line is followed into it (its path checked
/// here comes closer than the clearance); with the clearance the line stops short with an error
/// naming the first sample that comes closer (the free path's first, within two samples) and the
/// wall.
#[test]
fn a_cartesian_line_into_the_wall_stops_short_naming_the_sample_and_the_pair() {
    use bravo7::clearance::check_path;
    use bravo7::sim::{cartesian_line, LineOptions};
    let model = arm_in_a_corner("bravo7");
    let mut data = Data::new(&model);
    let mut rng = Rng::new(79);
    let with = LineOptions { dt: 5e-3, ik: IkOptions { clearance: Some(MIN_DISTANCE), ..IkOptions::default() }, ..LineOptions::default() };
    let free_options = LineOptions { dt: 5e-3, ..LineOptions::default() };
    let mut lines = 0;
    for _ in 0..20_000 {
        if lines == 3 {
            break;
        }
        // A clear start with the tool 10–20 cm in front of the wall, pushed 25 cm towards it.
        let q_start = random_q(&model, &mut rng);
        let start = *forward_kinematics(&model, &mut data, &q_start).unwrap();
        let p = start.translation.vector;
        if !(0.35..0.45).contains(&p.x) || p.z < 0.0 || clearance(&model, &mut data, &q_start) < 0.03 {
            continue;
        }
        let goal = IsometryMatrix3::from_parts((p + Vector3::new(0.25, 0.0, 0.0)).into(), start.rotation);
        let Ok(free) = cartesian_line(&model, &mut data, &q_start, &goal, 5.0, &free_options) else { continue };
        let first = check_path(&model, &mut data, &free.q, MIN_DISTANCE).unwrap().expect("a line 5 cm into the wall comes too close");
        let error = cartesian_line(&model, &mut data, &q_start, &goal, 5.0, &with).unwrap_err().to_string();
        assert!(error.contains("closer than the clearance 0.01 m") && error.contains("'wall'"), "{error}");
        let sample: usize = error.split_whitespace().nth(2).and_then(|s| s.parse().ok()).expect("the sample's index");
        assert!(sample.abs_diff(first.sample) <= 2, "stopped at sample {sample}, the free path comes too close at {}", first.sample);
        lines += 1;
    }
    assert_eq!(lines, 3, "found only {lines} lines to try");
}
