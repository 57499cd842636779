//! The firmware's per-period calls (`step`, `handle`, `heartbeat`) allocate nothing, for a six- and
//! a four-joint arm: a counting global allocator around them, after setup.

use bravo7_core::model::{presets, Medium, Model};
use bravo7_core::sim::Integrator;
use bravo7_reach::{device, mode, packet_id as id, Packet};
use bravo7_virtual_arm::firmware::{Firmware, FirmwareOptions};

#[path = "../../../tests/support/counting_allocator.rs"]
mod counting_allocator;
use counting_allocator::allocations_during;

#[test]
fn the_counter_sees_allocations() {
    assert!(allocations_during(|| drop(std::hint::black_box(vec![1u8; 10]))) >= 1);
}

fn models() -> Vec<(Model, Integrator)> {
    let water = |m: Model| m.with_medium(Medium::fresh_water()).unwrap();
    vec![
        (water(presets::bravo7().unwrap()), Integrator::Rk4),
        (water(presets::bravo7_mk2().unwrap()), Integrator::ImplicitEuler),
        (water(presets::bravo5_mk2().unwrap()), Integrator::ImplicitEuler),
        (water(presets::alpha5().unwrap()), Integrator::ImplicitEuler),
    ]
}

#[test]
fn periods_packets_and_heartbeats_never_allocate_for_six_or_four_joints() {
    for (model, integrator) in models() {
        let options = FirmwareOptions { integrator: Some(integrator), ..FirmwareOptions::default() };
        let mut arm = Firmware::new(&model, &options).unwrap();
        let last = arm.last_device();
        // Every kind of traffic a period sees, built before counting.
        let mut packets = Vec::new();
        for d in 0x01..=0x07u8 {
            // On a four-joint arm 0x06 and 0x07 are unknown devices: counted, still no allocation.
            packets.push(Packet::new(d, id::REQUEST, &[id::POSITION, id::VELOCITY, id::CURRENT, id::MODE, id::HARDWARE_STATUS]).unwrap());
            packets.push(Packet::from_floats(d, id::VELOCITY, &[0.01]).unwrap());
            packets.push(Packet::new(d, id::HEARTBEAT_PACKETS, &[id::POSITION, id::CURRENT]).unwrap());
            packets.push(Packet::new(d, id::HEARTBEAT_FREQUENCY, &[250]).unwrap());
        }
        packets.push(Packet::new(device::ALL, id::REQUEST, &[id::POSITION, id::MODE]).unwrap());
        packets.push(Packet::new(device::COMPUTER, id::REQUEST, &[id::KM_END_POS]).unwrap());
        packets.push(Packet::from_floats(device::COMPUTER, id::KM_END_VEL, &[5.0, 0.0, -5.0, 0.0, 0.0, 0.01]).unwrap());
        packets.push(Packet::new(0x42, id::POSITION, &[0; 4]).unwrap());
        // The workspace packets: taken, refused (flat box, NaN radius), read back, ignored; on a
        // four-joint arm all unsupported.
        packets.push(Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_1, &[100.0, 100.0, 100.0, 200.0, 200.0, 200.0]).unwrap());
        packets.push(Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_2, &[100.0, 100.0, 100.0, 100.0, 200.0, 200.0]).unwrap());
        packets.push(Packet::from_floats(device::COMPUTER, id::CYLINDER_OBSTACLE_1, &[0.0, 0.0, 0.0, 0.0, 0.0, 100.0, f32::NAN]).unwrap());
        packets.push(Packet::from_floats(device::ALL, id::CYLINDER_OBSTACLE_2, &[0.0, 0.0, 0.0, 0.0, 0.0, 100.0, 50.0]).unwrap());
        let mut workspace_ids = id::BOX_OBSTACLES.to_vec();
        workspace_ids.extend(id::CYLINDER_OBSTACLES);
        workspace_ids.extend([id::COLLISION_FLAG, id::COLLISION_COORDINATES]);
        packets.push(Packet::new(device::COMPUTER, id::REQUEST, &workspace_ids).unwrap());
        packets.push(Packet::new(device::COMPUTER, id::COLLISION_FLAG, &[0, 0, 0]).unwrap());
        let hold = Packet::new(device::ALL, id::MODE, &[mode::POSITION_HOLD]).unwrap();
        let mut replies = 0usize;
        let mut beats = 0usize;
        let count = allocations_during(|| {
            for k in 0..200 {
                for p in &packets {
                    arm.handle(p, &mut |_| replies += 1);
                }
                if k % 50 == 49 {
                    arm.handle(&hold, &mut |_| replies += 1);
                }
                arm.step().unwrap();
                arm.heartbeat(&mut |_| beats += 1);
            }
        });
        assert_eq!(count, 0, "{}: {count} allocations in 200 periods", model.name());
        // The traffic was real: answers, kinematic periods and heartbeats from every axis present.
        let c = arm.counters();
        assert!(
            replies > 200 * 5 * (last as usize) && beats >= 200 / 4 * 2 * last as usize,
            "{}: {replies} replies, {beats} beats",
            model.name()
        );
        let unknown_per_period = if last == 0x07 { 1 } else { 1 + 4 * (0x07 - last as u64) };
        assert_eq!(c.unknown_device, 200 * unknown_per_period, "{}: {c:?}", model.name());
        if arm.supports_workspace() {
            assert!(arm.obstacles().boxes[0].is_some() && arm.obstacles().cylinders[1].is_some(), "{}", model.name());
            assert_eq!((c.unsupported, c.ignored), (0, 200), "{}: {c:?}", model.name());
        } else {
            assert_eq!(c.unsupported, 200 * 6, "{}: {c:?}", model.name());
        }
    }
}

#[test]
fn the_enforcement_allocates_nothing_while_it_holds_the_arm_at_obstacles_and_itself() {
    // bravo7 at a ready posture, eight obstacles set (one in joint 1's sweep, the others about),
    // joint 1 driven into the box and joint 3 folding: steps refused, held, and let go.
    let model = presets::bravo7().unwrap().with_medium(Medium::fresh_water()).unwrap();
    let ready = vec![-3.1, 1.6, 1.6, 0.0, 1.6, 0.0];
    let options = FirmwareOptions { noise: false, start: Some(ready.clone()), ..FirmwareOptions::default() };
    let mut arm = Firmware::new(&model, &options).unwrap();
    let mut q = ready.clone();
    q[0] += 0.3;
    let c = bravo7_core::kinematics::forward_kinematics(&model, &mut bravo7_core::Data::new(&model), &q).unwrap().translation.vector * 1e3;
    let (x, y, z) = (c.x as f32, c.y as f32, c.z as f32);
    let mut packets =
        vec![Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_1, &[x - 40.0, y - 40.0, z - 40.0, x + 40.0, y + 40.0, z + 40.0])
            .unwrap()];
    for k in 1..4 {
        let s = 100.0 * k as f32;
        packets.push(Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLES[k], &[-s, -s, -600.0, s, s, -550.0]).unwrap());
    }
    for k in 0..4 {
        let s = 150.0 * (k + 1) as f32;
        packets
            .push(Packet::from_floats(device::COMPUTER, id::CYLINDER_OBSTACLES[k], &[s, -300.0, -400.0, s, 300.0, -400.0, 30.0]).unwrap());
    }
    let sign = model.encoder().unwrap().sign.clone();
    let into_box = Packet::from_floats(0x07, id::VELOCITY, &[(sign[0] * 0.3) as f32]).unwrap();
    let away = Packet::from_floats(0x07, id::VELOCITY, &[(-sign[0] * 0.3) as f32]).unwrap();
    let fold = Packet::from_floats(0x05, id::VELOCITY, &[(-sign[2] * 0.5) as f32]).unwrap();
    let request = Packet::new(device::COMPUTER, id::REQUEST, &[id::COLLISION_FLAG, id::COLLISION_COORDINATES]).unwrap();
    let mut replies = 0usize;
    let count = allocations_during(|| {
        for p in &packets {
            arm.handle(p, &mut |_| replies += 1);
        }
        for k in 0..6000 {
            match k {
                0 => arm.handle(&into_box, &mut |_| {}),
                2500 => arm.handle(&away, &mut |_| {}),
                3500 => arm.handle(&fold, &mut |_| {}),
                _ => {}
            }
            if k % 100 == 0 {
                arm.handle(&request, &mut |_| replies += 1);
            }
            arm.step().unwrap();
        }
    });
    assert_eq!(count, 0, "{count} allocations in 6000 periods of the enforcement");
    // It did work: steps refused (the box, then the folding forearm held), every obstacle checked.
    assert!(arm.refused_steps() > 1, "{} refused steps", arm.refused_steps());
    assert_ne!(arm.collision().kind, bravo7_virtual_arm::firmware::CollisionKind::None);
    assert_eq!(
        arm.checked_pairs().1,
        8 * model
            .collision_geometry()
            .objects()
            .iter()
            .filter(|o| !matches!(o.frame, bravo7_core::model::Frame::Base | bravo7_core::model::Frame::World))
            .count()
    );
    assert_eq!(replies, 2 * 60);
}
