//! The firmware's period with the workspace restrictions checked: `Firmware::step` timed over
//! 20,000 periods (20 s of arm time) in each case, the mean per period and the margin it leaves
//! (1 ms / mean). `cargo bench -p bravo7-virtual-arm --bench keepout` (pin it with `taskset -c 1`).
//! Cases, on `bravo7` in fresh water: standing without collision objects (the period's cost
//! without the checks); standing at a ready posture with no obstacle; the same with
//! eight obstacles about it; joint 1 sweeping at 0.3 rad/s past eight obstacles (one in its way:
//! held there, then sent back) while joint 3 swings; pushing into box 1 every period (a step refused
//! in nearly every period); the boot posture (overlapping itself) moving.

use std::time::Instant;

use bravo7_core::kinematics::forward_kinematics;
use bravo7_core::model::{presets, Medium, Model};
use bravo7_core::Data;
use bravo7_reach::{device, packet_id as id, Packet};
use bravo7_virtual_arm::firmware::{Firmware, FirmwareOptions};

const READY: [f64; 6] = [-3.1, 1.6, 1.6, 0.0, 1.6, 0.0];
const PERIODS: usize = 20_000;

/// Eight obstacles: box 1 in joint 1's sweep 0.3 rad on, the others about the arm.
fn obstacles(model: &Model) -> Vec<Packet> {
    let mut q = READY;
    q[0] += 0.3;
    let c = forward_kinematics(model, &mut Data::new(model), &q).unwrap().translation.vector * 1e3;
    let (x, y, z) = (c.x as f32, c.y as f32, c.z as f32);
    let mut packets =
        vec![Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_1, &[x - 40.0, y - 40.0, z - 40.0, x + 40.0, y + 40.0, z + 40.0])
            .unwrap()];
    // A floor, a wall behind, a box above, and four cylinders (posts and a bar) around.
    packets.push(Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_2, &[-1000.0, -1000.0, -700.0, 1000.0, 1000.0, -650.0]).unwrap());
    packets.push(Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_3, &[-600.0, -1000.0, -700.0, -550.0, 1000.0, 700.0]).unwrap());
    packets.push(Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_4, &[-300.0, -300.0, 650.0, 300.0, 300.0, 700.0]).unwrap());
    for (k, (px, py)) in [(700.0, -400.0), (700.0, 400.0), (-300.0, 600.0)].iter().enumerate() {
        packets.push(Packet::from_floats(device::COMPUTER, id::CYLINDER_OBSTACLES[k], &[*px, *py, -650.0, *px, *py, 600.0, 40.0]).unwrap());
    }
    packets.push(
        Packet::from_floats(device::COMPUTER, id::CYLINDER_OBSTACLE_4, &[-500.0, -600.0, 300.0, 500.0, -600.0, 300.0, 25.0]).unwrap(),
    );
    packets
}

fn time(name: &str, arm: &mut Firmware, mut each: impl FnMut(&mut Firmware, usize)) {
    let mut busy = 0.0;
    for k in 0..PERIODS {
        each(arm, k);
        let t0 = Instant::now();
        arm.step().unwrap();
        busy += t0.elapsed().as_secs_f64();
    }
    let mean = busy / PERIODS as f64;
    let (selfs, obstacle_pairs) = arm.checked_pairs();
    println!(
        "{name:<62} {:7.2} µs per period, margin {:6.0}×  ({selfs} self + {obstacle_pairs} obstacle pairs; {} steps refused)",
        mean * 1e6,
        1e-3 / mean,
        arm.refused_steps()
    );
}

fn main() {
    let model = presets::bravo7().unwrap().with_medium(Medium::fresh_water()).unwrap();
    let ready = FirmwareOptions { noise: false, start: Some(READY.to_vec()), ..FirmwareOptions::default() };
    let sign = model.encoder().unwrap().sign.clone();
    let velocity = |d: u8, j: usize, qd: f64| Packet::from_floats(d, id::VELOCITY, &[(sign[j] * qd) as f32]).unwrap();
    let packets = obstacles(&model);
    println!("bravo7 in fresh water, {PERIODS} periods each ({} obstacles set where noted)", packets.len());

    // The same arm with no collision objects: the period without the checks' distances.
    let bare = model.clone().with_collision_geometry(bravo7_core::model::CollisionGeometry::new(6)).unwrap();
    let mut arm = Firmware::new(&bare, &ready).unwrap();
    time("standing, no collision objects (the period without checks)", &mut arm, |_, _| {});

    let mut arm = Firmware::new(&model, &ready).unwrap();
    time("standing, no obstacle", &mut arm, |_, _| {});

    let mut arm = Firmware::new(&model, &ready).unwrap();
    for p in &packets {
        arm.handle(p, &mut |_| {});
    }
    time("standing, eight obstacles", &mut arm, |_, _| {});

    let mut arm = Firmware::new(&model, &ready).unwrap();
    for p in &packets {
        arm.handle(p, &mut |_| {});
    }
    let (into, back) = (velocity(0x07, 0, 0.3), velocity(0x07, 0, -0.3));
    let (swing, unswing) = (velocity(0x05, 2, 0.2), velocity(0x05, 2, -0.2));
    time("joint 1 at 0.3 rad/s into box 1 (held), back; joint 3 swinging", &mut arm, |a, k| {
        match k % 8000 {
            0 => a.handle(&into, &mut |_| {}),
            4000 => a.handle(&back, &mut |_| {}),
            _ => {}
        }
        match k % 2000 {
            0 => a.handle(&swing, &mut |_| {}),
            1000 => a.handle(&unswing, &mut |_| {}),
            _ => {}
        }
    });

    let mut arm = Firmware::new(&model, &ready).unwrap();
    for p in &packets {
        arm.handle(p, &mut |_| {});
    }
    time("pushing into box 1, the demand sent again every period", &mut arm, |a, _| a.handle(&into, &mut |_| {}));

    let boot = FirmwareOptions { noise: false, ..FirmwareOptions::default() };
    let mut arm = Firmware::new(&model, &boot).unwrap();
    for p in &packets[1..] {
        arm.handle(p, &mut |_| {});
    }
    let turn = velocity(0x07, 0, -0.2);
    let (up, down) = (velocity(0x05, 2, 0.2), velocity(0x05, 2, -0.2));
    time("boot posture (9 pairs overlapping), joints 1 and 3 moving", &mut arm, |a, k| {
        if k == 0 {
            a.handle(&turn, &mut |_| {});
        }
        match k % 4000 {
            0 => a.handle(&up, &mut |_| {}),
            2000 => a.handle(&down, &mut |_| {}),
            _ => {}
        }
    });
}
