//! The workspace restrictions enforced (protocol v1.12.5 §5.4, §5.5; docs/virtual-arm.md): in
//! position, velocity and the kinematic modes the arm stops at the margin from a box or cylinder it
//! has been given and from itself, and flags COLLISION FLAG / COORDINATES; in current mode it moves
//! through. Each case has its negative: without the obstacle (or short of the fold) the arm does get
//! there. The clearances are measured here with the core's clearance queries on the model's own
//! geometry plus the obstacle as a `Frame::World` object, not with the firmware's code.

mod common;

use bravo7_core::clearance::pair_distances;
use bravo7_core::collision::{PairDistance, Shape};
use bravo7_core::kinematics::forward_kinematics;
use bravo7_core::model::{presets, CollisionObject, Frame, Medium, Model};
use bravo7_core::Data;
use bravo7_reach::kinematic::pose_to_end_pos;
use bravo7_reach::{device, mode, packet_id as id, Packet};
use bravo7_virtual_arm::firmware::keepout::{CLEAR_AFTER, MARGIN, TOLERANCE};
use bravo7_virtual_arm::firmware::{Firmware, FirmwareOptions};
use common::{read_float, request, run, send};
use nalgebra::{IsometryMatrix3, Rotation3, Translation3, Vector3};

/// A well-conditioned posture of `bravo7`, arm forward, 54 mm clear of itself.
const READY: [f64; 6] = [-3.1, 1.6, 1.6, 0.0, 1.6, 0.0];

fn water_model() -> Model {
    presets::bravo7().unwrap().with_medium(Medium::fresh_water()).unwrap()
}

fn at_ready() -> FirmwareOptions {
    FirmwareOptions { noise: false, start: Some(READY.to_vec()), ..FirmwareOptions::default() }
}

/// An obstacle as the test sees it: the shape and pose the document's packet describes (written
/// here from the packet's meaning, not taken from the firmware).
#[derive(Clone, Copy)]
enum Obstacle {
    /// Two opposite corners, m.
    Box([f64; 3], [f64; 3]),
    /// Two end centres and a radius, m.
    Cylinder([f64; 3], [f64; 3], f64),
}

impl Obstacle {
    fn packet(&self, packet_id: u8) -> Packet {
        let mm = |v: &[f64]| v.iter().map(|x| (x * 1e3) as f32).collect::<Vec<f32>>();
        match self {
            Obstacle::Box(a, b) => Packet::from_floats(device::COMPUTER, packet_id, &mm(&[a[0], a[1], a[2], b[0], b[1], b[2]])).unwrap(),
            Obstacle::Cylinder(a, b, r) => {
                Packet::from_floats(device::COMPUTER, packet_id, &mm(&[a[0], a[1], a[2], b[0], b[1], b[2], *r])).unwrap()
            }
        }
    }

    fn object(&self) -> CollisionObject {
        let (shape, placement) = match *self {
            Obstacle::Box(a, b) => {
                let (a, b) = (Vector3::from(a), Vector3::from(b));
                let size = (b - a).abs();
                (
                    Shape::cuboid([size.x, size.y, size.z]).unwrap(),
                    IsometryMatrix3::from_parts(Translation3::from((a + b) / 2.0), Rotation3::identity()),
                )
            }
            Obstacle::Cylinder(a, b, r) => {
                let (a, b) = (Vector3::from(a), Vector3::from(b));
                let axis = (b - a).normalize();
                let rotation = Rotation3::rotation_between(&Vector3::z(), &axis).unwrap();
                (Shape::cylinder(r, (b - a).norm()).unwrap(), IsometryMatrix3::from_parts(Translation3::from((a + b) / 2.0), rotation))
            }
        };
        CollisionObject { name: "obstacle".into(), frame: Frame::World, placement, shape }
    }

    /// The distance from a point (m) to the solid, 0 inside.
    fn point_distance(&self, p: &Vector3<f64>) -> f64 {
        match *self {
            Obstacle::Box(a, b) => {
                let (lo, hi) = (Vector3::from(a).inf(&Vector3::from(b)), Vector3::from(a).sup(&Vector3::from(b)));
                (p - p.sup(&lo).inf(&hi)).norm()
            }
            Obstacle::Cylinder(a, b, r) => {
                let (a, b) = (Vector3::from(a), Vector3::from(b));
                let axis = (b - a).normalize();
                let t = (p - a).dot(&axis);
                let radial = ((p - a) - axis * t).norm();
                let along = (-t).max(t - (b - a).norm()).max(0.0);
                (radial - r).max(0.0).hypot(along)
            }
        }
    }
}

/// The model with `obstacle` added as a world object, checked by the presets' rule.
fn with_obstacle(model: &Model, obstacle: &Obstacle) -> Model {
    let mut geometry = model.collision_geometry().clone();
    let k = geometry.add(obstacle.object()).unwrap();
    geometry.allow_same_and_adjacent_frames_of(k);
    model.clone().with_collision_geometry(geometry).unwrap()
}

/// The closest checked pair at `q` among those with (`obstacle`) or without (self) the last
/// object: its distance and the frames of its two objects.
fn closest(model: &Model, q: &[f64], obstacle: bool) -> (PairDistance, Frame, Frame) {
    let geometry = model.collision_geometry();
    let pairs: Vec<(usize, usize)> = geometry.checked_pairs().collect();
    let mut out =
        vec![PairDistance { distance: 0.0, point_a: Vector3::zeros(), point_b: Vector3::zeros(), normal: Vector3::x() }; pairs.len()];
    pair_distances(model, &mut Data::new(model), q, &mut out).unwrap();
    let last = geometry.len() - 1;
    let (k, _) = pairs
        .iter()
        .enumerate()
        .filter(|(_, &(_, j))| (j == last) == obstacle)
        .min_by(|a, b| out[a.0].distance.total_cmp(&out[b.0].distance))
        .expect("a pair");
    let (i, j) = pairs[k];
    (out[k], geometry.objects()[i].frame, geometry.objects()[j].frame)
}

/// Joints that move a frame, from the base (the document's "number of previous actuators").
fn actuators(frame: Frame, dof: usize) -> u8 {
    match frame {
        Frame::Link(i) => i as u8 + 1,
        Frame::Tool => dof as u8,
        Frame::Base | Frame::World => 0,
    }
}

fn flag(arm: &mut Firmware) -> [u8; 3] {
    let replies = request(arm, device::COMPUTER, &[id::COLLISION_FLAG]);
    replies[0].data().try_into().unwrap()
}

fn coordinates(arm: &mut Firmware) -> Vector3<f64> {
    let replies = request(arm, device::COMPUTER, &[id::COLLISION_COORDINATES]);
    let mut v = [0f32; 3];
    assert_eq!(replies[0].floats(&mut v), 3);
    Vector3::new(v[0] as f64, v[1] as f64, v[2] as f64) * 1e-3
}

fn tool_at(model: &Model, q: &[f64]) -> Vector3<f64> {
    forward_kinematics(model, &mut Data::new(model), q).unwrap().translation.vector
}

/// Runs up to `seconds`, tracking the smallest arm–obstacle distance of the checked model `checked`.
fn run_tracking(arm: &mut Firmware, checked: &Model, seconds: f64, obstacle: bool) -> f64 {
    let mut smallest = f64::INFINITY;
    for k in 0..(seconds * 1000.0) as usize {
        arm.step().unwrap();
        if k % 5 == 0 {
            smallest = smallest.min(closest(checked, arm.q(), obstacle).0.distance);
        }
    }
    smallest.min(closest(checked, arm.q(), obstacle).0.distance)
}

/// The arm stopped at the margin of `obstacle` (set as `packet_id`) and flags it.
fn assert_held_at(arm: &mut Firmware, checked: &Model, obstacle: &Obstacle, packet_id: u8, smallest: f64, what: &str) {
    // The obstacle is the last object, so the pair's first is the arm's.
    let (d, frame, _) = closest(checked, arm.q(), true);
    let d = d.distance;
    println!("{what}: held {:.4} mm from the obstacle, smallest on the way {:.4} mm", d * 1e3, smallest * 1e3);
    assert!(smallest >= MARGIN - 2.0 * TOLERANCE, "{what}: came within {smallest} m of the obstacle, margin {MARGIN} m");
    assert!(d < MARGIN + 1e-3, "{what}: expected to be held at the margin ({MARGIN} m), got {d} m (stopped early?)");
    assert!(arm.v().iter().all(|v| v.abs() < 1e-9), "{what}: held at rest, got v = {:?}", arm.v());
    let f = flag(arm);
    assert_eq!(f, [3, actuators(frame, 6), packet_id], "{what}: flag [type, actuators, obstacle id]");
    let point = coordinates(arm);
    let off = obstacle.point_distance(&point);
    assert!(
        off > 0.0 && off <= MARGIN,
        "{what}: the collision coordinates {point:?} are {off} m from the obstacle, expected within {MARGIN} m outside it"
    );
    assert!(arm.refused_steps() > 0, "{what}: refused steps counted");
}

#[test]
fn position_mode_stops_at_the_margin_of_a_box_flags_it_and_goes_on_once_it_is_cleared() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &at_ready()).unwrap();
    // A box where joint 1's sweep takes the tool 0.3 rad on; the command is 0.6 rad on.
    let mut q = READY;
    q[0] += 0.3;
    let c = tool_at(&model, &q);
    let obstacle = Obstacle::Box([c.x - 0.04, c.y - 0.04, c.z - 0.04], [c.x + 0.04, c.y + 0.04, c.z + 0.04]);
    let checked = with_obstacle(&model, &obstacle);
    assert!(closest(&checked, &READY, true).0.distance > 0.05, "the box starts clear of the arm");
    assert!(send(&mut arm, obstacle.packet(id::BOX_OBSTACLE_1)).is_empty());
    let sign = model.encoder().unwrap().sign[0];
    let target = read_float(&mut arm, 0x07, id::POSITION) + sign * 0.6;
    send(&mut arm, Packet::from_floats(0x07, id::POSITION, &[target as f32]).unwrap());
    let smallest = run_tracking(&mut arm, &checked, 4.0, true);
    assert!(arm.q()[0] < READY[0] + 0.3, "stopped before the box: q1 = {}", arm.q()[0]);
    assert_held_at(&mut arm, &checked, &obstacle, id::BOX_OBSTACLE_1, smallest, "position");
    assert_eq!(arm.axis(0x07).unwrap().mode, mode::POSITION);
    // The demand is dropped (held where it stopped), the status stays while it stands.
    let held = arm.q()[0];
    run(&mut arm, 1.0);
    assert!((arm.q()[0] - held).abs() < 1e-4 && flag(&mut arm)[0] == 3, "held at q1 = {held}, now {}", arm.q()[0]);
    // Cleared and sent again, the arm goes there, and the flag clears.
    send(&mut arm, Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_1, &[0.0; 6]).unwrap());
    send(&mut arm, Packet::from_floats(0x07, id::POSITION, &[target as f32]).unwrap());
    run(&mut arm, 4.0);
    let reached = read_float(&mut arm, 0x07, id::POSITION);
    assert!((reached - target).abs() < 1e-3, "without the box: reached {reached}, target {target}");
    assert_eq!(flag(&mut arm), [0, 0, 0]);
    assert_eq!(coordinates(&mut arm), Vector3::zeros());
}

#[test]
fn velocity_mode_stops_at_the_margin_and_may_move_away() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &at_ready()).unwrap();
    let mut q = READY;
    q[0] += 0.3;
    let c = tool_at(&model, &q);
    let obstacle = Obstacle::Box([c.x - 0.05, c.y - 0.05, c.z - 0.03], [c.x + 0.05, c.y + 0.05, c.z + 0.03]);
    let checked = with_obstacle(&model, &obstacle);
    assert!(closest(&checked, &READY, true).0.distance > 0.05);
    send(&mut arm, obstacle.packet(id::BOX_OBSTACLE_3));
    let sign = model.encoder().unwrap().sign[0];
    send(&mut arm, Packet::from_floats(0x07, id::VELOCITY, &[(sign * 0.3) as f32]).unwrap());
    let smallest = run_tracking(&mut arm, &checked, 3.0, true);
    assert_held_at(&mut arm, &checked, &obstacle, id::BOX_OBSTACLE_3, smallest, "velocity");
    // Held by its demand, the flag stays; away from the box the arm moves, and the flag clears
    // after CLEAR_AFTER quiet periods.
    let held = arm.q()[0];
    run(&mut arm, 0.5);
    assert_eq!(flag(&mut arm)[0], 3);
    let before = arm.q()[0];
    assert!((before - held).abs() < 1e-4, "stays held: q1 {held} → {before}");
    send(&mut arm, Packet::from_floats(0x07, id::VELOCITY, &[(-sign * 0.3) as f32]).unwrap());
    run(&mut arm, 0.5);
    assert!(arm.q()[0] < before - 0.1, "moved away: q1 {before} → {}", arm.q()[0]);
    assert!(500 > CLEAR_AFTER as usize);
    assert_eq!(flag(&mut arm), [0, 0, 0]);
    // Without the box the same demand sweeps through where it was.
    let mut free = Firmware::new(&model, &at_ready()).unwrap();
    send(&mut free, Packet::from_floats(0x07, id::VELOCITY, &[(sign * 0.3) as f32]).unwrap());
    run(&mut free, 2.0);
    assert!(free.q()[0] > READY[0] + 0.4, "without the box: q1 = {}", free.q()[0]);
    assert_eq!(free.refused_steps(), 0);
}

#[test]
fn kinematic_velocity_stops_at_a_box_below_the_tool() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &at_ready()).unwrap();
    let c = tool_at(&model, &READY);
    let obstacle = Obstacle::Box([c.x - 0.1, c.y - 0.1, c.z - 0.2], [c.x + 0.1, c.y + 0.1, c.z - 0.12]);
    let checked = with_obstacle(&model, &obstacle);
    let start = closest(&checked, &READY, true).0.distance;
    assert!(start > 0.01 && start < 0.1, "the box starts {start} m below the arm");
    send(&mut arm, obstacle.packet(id::BOX_OBSTACLE_2));
    send(&mut arm, Packet::from_floats(device::COMPUTER, id::KM_END_VEL, &[0.0, 0.0, -40.0, 0.0, 0.0, 0.0]).unwrap());
    let smallest = run_tracking(&mut arm, &checked, 4.0, true);
    assert_held_at(&mut arm, &checked, &obstacle, id::BOX_OBSTACLE_2, smallest, "kinematic velocity");
    let mut free = Firmware::new(&model, &at_ready()).unwrap();
    send(&mut free, Packet::from_floats(device::COMPUTER, id::KM_END_VEL, &[0.0, 0.0, -40.0, 0.0, 0.0, 0.0]).unwrap());
    run(&mut free, 4.0);
    let moved = c.z - tool_at(&model, free.q()).z;
    assert!(moved > start + 0.05, "without the box the tool went {moved} m down");
}

#[test]
fn kinematic_position_stops_at_a_cylinder_in_the_way() {
    let model = water_model();
    let c = tool_at(&model, &READY);
    // The goal: a pose the arm reaches (the tool's pose at READY with the shoulder 0.25 rad on);
    // a cylinder across the straight way there, at its middle.
    let mut goal_q = READY;
    goal_q[1] += 0.25;
    let goal = *forward_kinematics(&model, &mut Data::new(&model), &goal_q).unwrap();
    let g = goal.translation.vector;
    assert!((g - c).norm() > 0.08, "the tool travels {} m", (g - c).norm());
    let end_pos: Vec<f32> = pose_to_end_pos(&goal).iter().map(|&v| v as f32).collect();
    let m = (c + g) / 2.0;
    let across = (g - c).cross(&Vector3::z()).normalize() * 0.15;
    let obstacle =
        Obstacle::Cylinder([m.x - across.x, m.y - across.y, m.z - across.z], [m.x + across.x, m.y + across.y, m.z + across.z], 0.02);
    let checked = with_obstacle(&model, &obstacle);
    let start = closest(&checked, &READY, true).0.distance;
    assert!(start > 0.01, "the cylinder starts {start} m from the arm");
    let mut arm = Firmware::new(&model, &at_ready()).unwrap();
    send(&mut arm, obstacle.packet(id::CYLINDER_OBSTACLE_1));
    send(&mut arm, Packet::from_floats(device::COMPUTER, id::KM_END_POS, &end_pos).unwrap());
    assert_eq!(arm.computer_mode(), mode::KINEMATIC_POSITION, "{:?}", arm.counters());
    let smallest = run_tracking(&mut arm, &checked, 5.0, true);
    assert_held_at(&mut arm, &checked, &obstacle, id::CYLINDER_OBSTACLE_1, smallest, "kinematic position");
    let mut free = Firmware::new(&model, &at_ready()).unwrap();
    send(&mut free, Packet::from_floats(device::COMPUTER, id::KM_END_POS, &end_pos).unwrap());
    run(&mut free, 5.0);
    let error = (tool_at(&model, free.q()) - goal.translation.vector).norm();
    assert!(error < 1e-3, "without the cylinder the pose is reached: {error} m off");
}

#[test]
fn current_mode_ignores_the_restrictions_and_position_mode_then_lets_the_arm_out() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &at_ready()).unwrap();
    let mut q = READY;
    q[0] += 0.3;
    let c = tool_at(&model, &q);
    let obstacle = Obstacle::Box([c.x - 0.04, c.y - 0.04, c.z - 0.04], [c.x + 0.04, c.y + 0.04, c.z + 0.04]);
    let checked = with_obstacle(&model, &obstacle);
    send(&mut arm, obstacle.packet(id::BOX_OBSTACLE_4));
    let sign = model.encoder().unwrap().sign[0];
    let start = read_float(&mut arm, 0x07, id::POSITION);
    send(&mut arm, Packet::from_floats(0x07, id::CURRENT, &[(sign * 300.0) as f32]).unwrap());
    let mut deepest = f64::INFINITY;
    for _ in 0..3000 {
        arm.step().unwrap();
        deepest = deepest.min(closest(&checked, arm.q(), true).0.distance);
        if arm.q()[0] > READY[0] + 0.45 {
            break;
        }
    }
    assert!(arm.q()[0] > READY[0] + 0.45, "current mode swept through the box: q1 = {}", arm.q()[0]);
    assert!(deepest < -0.01, "the arm went into the box: {deepest} m");
    assert_eq!((flag(&mut arm), arm.refused_steps()), ([0, 0, 0], 0));
    // Back in position mode on the far side, the arm may return through nothing: it is held at the
    // box's far margin.
    send(&mut arm, Packet::from_floats(0x07, id::POSITION, &[start as f32]).unwrap());
    let smallest = run_tracking(&mut arm, &checked, 4.0, true);
    assert!(arm.q()[0] > READY[0] + 0.3, "held on the far side: q1 = {}", arm.q()[0]);
    assert_eq!(flag(&mut arm)[0], 3);
    let held = closest(&checked, arm.q(), true).0.distance;
    assert!(smallest >= MARGIN - 2.0 * TOLERANCE && held < MARGIN + 2e-3, "held {held} m from the box, smallest {smallest} m");
}

#[test]
fn a_fold_stops_short_of_self_collision_and_flags_it() {
    let model = water_model();
    let plain = presets::bravo7().unwrap();
    // Joint 3 (device 0x05) down from 1.6 rad: the forearm folds onto the upper arm near 0.
    let mut folded = READY;
    folded[2] = 0.005;
    assert!(closest(&plain, &folded, false).0.distance < 0.0, "the fold overlaps");
    let mut arm = Firmware::new(&model, &at_ready()).unwrap();
    let map = model.encoder().unwrap();
    let reading = |q: f64| map.sign[2] * (q - map.offset[2]);
    send(&mut arm, Packet::from_floats(0x05, id::POSITION, &[reading(folded[2]) as f32]).unwrap());
    let mut smallest = f64::INFINITY;
    for k in 0..5000 {
        arm.step().unwrap();
        if k % 5 == 0 {
            smallest = smallest.min(closest(&plain, arm.q(), false).0.distance);
        }
    }
    let (d, a, b) = closest(&plain, arm.q(), false);
    println!("fold: held {:.4} mm from itself at q3 = {:.4}, smallest {:.4} mm", d.distance * 1e3, arm.q()[2], smallest * 1e3);
    assert!(smallest >= MARGIN - 2.0 * TOLERANCE, "came within {smallest} m of itself");
    assert!(d.distance < MARGIN + 1e-3, "held at the margin, got {} m", d.distance);
    assert!(arm.q()[2] > folded[2] + 0.005, "stopped before the fold: q3 = {}", arm.q()[2]);
    assert_eq!(flag(&mut arm), [2, actuators(a, 6).max(actuators(b, 6)), 0]);
    let point = coordinates(&mut arm);
    let middle = (d.point_a + d.point_b) / 2.0;
    assert!((point - middle).norm() < 2e-3, "the coordinates {point:?} are the pair's witness midpoint {middle:?}");
    // Short of the fold the same joint gets where it is sent.
    let mut free = Firmware::new(&model, &at_ready()).unwrap();
    send(&mut free, Packet::from_floats(0x05, id::POSITION, &[reading(0.6) as f32]).unwrap());
    run(&mut free, 6.0);
    assert!((free.q()[2] - 0.6).abs() < 1e-3, "q3 = {}", free.q()[2]);
    assert_eq!((flag(&mut free), free.refused_steps()), ([0, 0, 0], 0));
}

#[test]
fn the_boot_posture_overlaps_are_tolerated_and_the_arm_moves_out_of_them() {
    let model = water_model();
    let quiet = FirmwareOptions { noise: false, ..FirmwareOptions::default() };
    let mut arm = Firmware::new(&model, &quiet).unwrap();
    let boot = arm.q().to_vec();
    assert!(closest(&presets::bravo7().unwrap(), &boot, false).0.distance < -0.03, "the boot posture overlaps itself");
    run(&mut arm, 1.0);
    assert_eq!((flag(&mut arm), arm.refused_steps()), ([0, 0, 0], 0), "standby at boot");
    // Joint 1 (the base) turned: with the shapes' boxes around the base, some boot overlaps get
    // deeper on the way (measured here), and the arm is not held by them.
    let plain = presets::bravo7().unwrap();
    let geometry = plain.collision_geometry();
    let count = geometry.checked_pairs().count();
    let depths = |q: &[f64]| {
        let mut d = vec![0.0; count];
        bravo7_core::clearance::pair_distance_values(&plain, &mut Data::new(&plain), q, &mut d).unwrap();
        d
    };
    let at_boot = depths(&boot);
    let map = model.encoder().unwrap();
    let target = boot[0] - 0.5;
    send(&mut arm, Packet::from_floats(0x07, id::POSITION, &[(map.sign[0] * (target - map.offset[0])) as f32]).unwrap());
    let mut deeper = 0.0f64;
    for _ in 0..40 {
        run(&mut arm, 0.1);
        let now = depths(arm.q());
        for k in 0..count {
            if at_boot[k] < 0.0 {
                deeper = deeper.max(at_boot[k] - now[k]);
            }
        }
    }
    assert!((arm.q()[0] - target).abs() < 2e-3, "turned: q1 = {}, target {target}", arm.q()[0]);
    assert!(deeper > 1e-4, "a boot overlap got deeper on the way, by {deeper} m");
    assert_eq!((flag(&mut arm), arm.refused_steps()), ([0, 0, 0], 0));
}

#[test]
fn arms_of_four_joints_check_nothing() {
    for model in [presets::bravo5_mk2().unwrap(), presets::alpha5().unwrap()] {
        let arm = Firmware::new(&model, &FirmwareOptions { noise: false, ..FirmwareOptions::default() }).unwrap();
        assert_eq!(arm.checked_pairs(), (0, 0), "{}", model.name());
    }
    let model = presets::bravo7().unwrap();
    let mut arm = Firmware::new(&model, &at_ready()).unwrap();
    let checked_self = model.collision_geometry().checked_pairs().count();
    assert_eq!(arm.checked_pairs(), (checked_self, 0));
    send(&mut arm, Obstacle::Box([0.3, 0.3, 0.3], [0.4, 0.4, 0.4]).packet(id::BOX_OBSTACLE_2));
    send(&mut arm, Obstacle::Cylinder([0.3, 0.3, 0.3], [0.4, 0.4, 0.4], 0.01).packet(id::CYLINDER_OBSTACLE_4));
    let on_links = model.collision_geometry().objects().iter().filter(|o| matches!(o.frame, Frame::Link(_) | Frame::Tool)).count();
    assert_eq!(arm.checked_pairs(), (checked_self, 2 * on_links));
}
