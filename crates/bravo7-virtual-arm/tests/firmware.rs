//! The firmware without a wire: packets in, packets out, the physics stepped by hand.

mod common;

use bravo7_core::kinematics::forward_kinematics;
use bravo7_core::model::{presets, Medium, Model};
use bravo7_core::random::Rng;
use bravo7_core::Data;
use bravo7_reach::kinematic::pose_to_end_pos;
use bravo7_reach::{device, mode, packet_id as id, Packet, MAX_FRAME};
use bravo7_virtual_arm::firmware::{Firmware, FirmwareOptions};
use common::{read_float, request, run, send};

fn water_model() -> Model {
    presets::bravo7().unwrap().with_medium(Medium::fresh_water()).unwrap()
}

/// A well-conditioned posture of `bravo7` (Jacobian singular values 1.96 … 0.09), arm forward.
const READY: [f64; 6] = [-3.1, 1.6, 1.6, 0.0, 1.6, 0.0];

fn quiet() -> FirmwareOptions {
    FirmwareOptions { noise: false, start: Some(READY.to_vec()), ..FirmwareOptions::default() }
}

#[test]
fn every_device_answers_a_broadcast_request_with_its_own_id_and_reading() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    let replies = request(&mut arm, device::ALL, &[id::POSITION, id::VELOCITY]);
    // Seven axis devices, two packets each; the computer has neither.
    assert_eq!(replies.len(), 14);
    let map = model.encoder().unwrap();
    for (i, &d) in device::JOINTS.iter().enumerate() {
        let p = replies.iter().find(|p| p.device_id == d && p.packet_id == id::POSITION).unwrap();
        let mut v = [0f32; 1];
        p.floats(&mut v);
        // The reading is the encoder map's inverse of the true q (written out here, not called).
        let expected = map.sign[i] * (arm.q()[i] - map.offset[i]);
        assert!((v[0] as f64 - expected).abs() < 1e-6, "device {d:#x}: {} vs {expected}", v[0]);
    }
    assert_eq!(arm.counters().unknown_packet, 0);
}

#[test]
fn standby_holds_the_arm_in_water_and_a_position_command_is_reached() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    let start = arm.q().to_vec();
    run(&mut arm, 2.0);
    let drift = arm.q().iter().zip(&start).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(drift < 5e-3, "standby drifted {drift} rad");
    // Device 0x05 (joint 3) to 0.4 rad beyond where it is, in its own reading.
    let now = read_float(&mut arm, 0x05, id::POSITION);
    let target = now + 0.4;
    assert!(send(&mut arm, Packet::from_floats(0x05, id::POSITION, &[target as f32]).unwrap()).is_empty());
    assert_eq!(arm.axis(0x05).unwrap().mode, mode::POSITION, "a control packet switches the mode");
    run(&mut arm, 3.0);
    let reached = read_float(&mut arm, 0x05, id::POSITION);
    assert!((reached - target).abs() < 1e-3, "reached {reached}, target {target}");
    assert!(arm.v()[2].abs() < 1e-3);
}

#[test]
fn positions_beyond_the_limits_are_ignored_and_velocities_and_currents_clamped() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    let [lo, hi] = arm.axis(0x06).unwrap().position_limits;
    send(&mut arm, Packet::from_floats(0x06, id::POSITION, &[(hi + 0.5) as f32]).unwrap());
    assert_eq!(arm.counters().out_of_limits, 1);
    assert_eq!(arm.axis(0x06).unwrap().mode, mode::STANDBY, "an ignored demand does not change the mode");
    // Narrower limits over the wire, [max, min]; wider than the factory ones are cut to them.
    send(&mut arm, Packet::from_floats(0x06, id::POSITION_LIMITS, &[(hi + 10.0) as f32, (lo + 0.2) as f32]).unwrap());
    let limits = arm.axis(0x06).unwrap().position_limits;
    assert!((limits[0] - (lo + 0.2)).abs() < 1e-6 && limits[1] == hi, "{limits:?}");
    send(&mut arm, Packet::from_floats(0x06, id::VELOCITY_LIMITS, &[0.1, -0.1]).unwrap());
    send(&mut arm, Packet::from_floats(0x06, id::VELOCITY, &[5.0]).unwrap());
    assert!((arm.axis(0x06).unwrap().velocity_demand - 0.1).abs() < 1e-7);
    send(&mut arm, Packet::from_floats(0x06, id::CURRENT_LIMITS, &[500.0, -500.0]).unwrap());
    send(&mut arm, Packet::from_floats(0x06, id::CURRENT, &[-9000.0]).unwrap());
    assert!((arm.axis(0x06).unwrap().current_demand + 0.5).abs() < 1e-7);
    let replies = request(&mut arm, 0x06, &[id::CURRENT_LIMITS]);
    let mut v = [0f32; 2];
    replies[0].floats(&mut v);
    assert_eq!(v, [500.0, -500.0]);
}

#[test]
fn velocity_mode_stops_at_a_position_limit_set_over_the_wire() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    let now = read_float(&mut arm, 0x04, id::POSITION);
    let [lo, _] = arm.axis(0x04).unwrap().position_limits;
    send(&mut arm, Packet::from_floats(0x04, id::POSITION_LIMITS, &[(now + 0.2) as f32, lo as f32]).unwrap());
    send(&mut arm, Packet::from_floats(0x04, id::VELOCITY, &[0.5]).unwrap());
    run(&mut arm, 2.0);
    let x = read_float(&mut arm, 0x04, id::POSITION);
    assert!(x > now + 0.15 && x < now + 0.2 + 0.02, "stopped at {x}, limit {}", now + 0.2);
}

#[test]
fn current_mode_applies_torque_constant_times_gear_ratio() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    send(&mut arm, Packet::from_floats(0x02, id::CURRENT, &[100.0]).unwrap());
    arm.step().unwrap();
    // Joint 6 (device 0x02): 0.1 A × 0.209 N·m/A × 120, times the encoder sign.
    let sign = model.encoder().unwrap().sign[5];
    assert!((arm.torque()[5] - sign * 0.1 * 0.209 * 120.0).abs() < 1e-9, "{}", arm.torque()[5]);
    let current = read_float(&mut arm, 0x02, id::CURRENT);
    assert!((current - 100.0).abs() < 1e-3);
}

#[test]
fn disable_ignores_control_packets_and_mode_leaves_it() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    send(&mut arm, Packet::new(0x03, id::MODE, &[mode::DISABLE]).unwrap());
    send(&mut arm, Packet::from_floats(0x03, id::VELOCITY, &[0.3]).unwrap());
    assert_eq!(arm.counters().ignored, 1);
    assert_eq!(arm.axis(0x03).unwrap().mode, mode::DISABLE);
    send(&mut arm, Packet::new(0x03, id::MODE, &[mode::POSITION]).unwrap());
    assert_eq!(arm.axis(0x03).unwrap().mode, mode::POSITION);
}

#[test]
fn heartbeat_streams_the_set_packets_at_the_set_rate() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    send(&mut arm, Packet::new(0x03, id::HEARTBEAT_PACKETS, &[id::POSITION, id::CURRENT, 0, 0, 0, 0, 0, 0, 0, 0]).unwrap());
    send(&mut arm, Packet::new(0x03, id::HEARTBEAT_FREQUENCY, &[100]).unwrap());
    let mut beats = Vec::new();
    for _ in 0..1000 {
        arm.step().unwrap();
        arm.heartbeat(&mut |p| beats.push(p));
    }
    let positions = beats.iter().filter(|p| p.packet_id == id::POSITION && p.device_id == 0x03).count();
    let currents = beats.iter().filter(|p| p.packet_id == id::CURRENT).count();
    assert!((99..=101).contains(&positions), "{positions} POSITION packets in 1 s at 100 Hz");
    assert_eq!(positions, currents);
    assert_eq!(beats.len(), positions + currents);
}

#[test]
fn bad_payloads_are_counted_never_acted_on() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    send(&mut arm, Packet::from_floats(0x02, id::POSITION, &[f32::NAN]).unwrap());
    send(&mut arm, Packet::from_floats(0x02, id::VELOCITY, &[f32::INFINITY]).unwrap());
    send(&mut arm, Packet::new(0x02, id::POSITION, &[1, 2, 3]).unwrap());
    send(&mut arm, Packet::new(0x02, id::MODE, &[0x77]).unwrap());
    send(&mut arm, Packet::new(0x02, 0xEE, &[]).unwrap());
    send(&mut arm, Packet::new(0x42, id::POSITION, &[0; 4]).unwrap());
    send(&mut arm, Packet::new(0x02, id::REQUEST, &[]).unwrap());
    send(&mut arm, Packet::new(0x02, id::REQUEST, &[id::POSITION; 11]).unwrap());
    let c = arm.counters();
    assert_eq!((c.non_finite, c.bad_payload, c.unknown_packet, c.unknown_device, c.commands), (2, 4, 1, 1, 0), "{c:?}");
    assert!(arm.axis(0x02).unwrap().mode == mode::STANDBY);
}

#[test]
fn a_million_bad_frames_are_counted_and_move_nothing() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    let mut twin = Firmware::new(&model, &quiet()).unwrap();
    let mut rng = Rng::new(10);
    let mut bad = 0u64;
    let mut frame = [0u8; MAX_FRAME];
    for k in 0..1_000_000u32 {
        // A valid command frame, then mutated: a flipped bit, a cut, a stray byte or noise.
        let packet = Packet::from_floats(0x02 + (k % 6) as u8, id::POSITION, &[rng.uniform(-3.0, 3.0) as f32]).unwrap();
        let n = packet.encode(&mut frame);
        let mut bytes = frame[..n].to_vec();
        match rng.next_u64() % 4 {
            0 => {
                let i = (rng.next_u64() as usize) % (n - 1);
                bytes[i] ^= 1 << (rng.next_u64() % 8);
            }
            1 => bytes.truncate(1 + (rng.next_u64() as usize) % (n - 2)),
            2 => bytes.insert((rng.next_u64() as usize) % (n - 1), 1 + (rng.next_u64() % 255) as u8),
            _ => bytes.iter_mut().for_each(|b| *b = (rng.next_u64() % 255 + 1) as u8),
        }
        match Packet::decode(&bytes) {
            Ok(p) => {
                // A mutation that still decodes must be exactly another valid packet: skip it.
                let mut again = [0u8; MAX_FRAME];
                let m = p.encode(&mut again);
                assert_eq!(&again[..m - 1], bytes.strip_suffix(&[0]).unwrap_or(&bytes));
            }
            Err(e) => {
                arm.reject(e);
                bad += 1;
            }
        }
        if k % 1000 == 0 {
            arm.step().unwrap();
            twin.step().unwrap();
        }
    }
    let c = arm.counters();
    assert_eq!(c.crc_errors + c.cobs_errors + c.malformed, bad);
    assert!(bad > 990_000, "{bad} of a million mutated frames were bad");
    assert_eq!(arm.q(), twin.q(), "bad frames moved the arm");
    // The COMMS CRC ERROR flag is up.
    let status = request(&mut arm, 0x02, &[id::HARDWARE_STATUS]);
    assert_eq!(status[0].data()[0] & 0x08, 0x08);
}

#[test]
fn a_kinematic_position_command_reaches_the_pose_within_a_millimetre() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    // A pose the arm can reach: FK of a posture near the start.
    let goal_q: Vec<f64> = arm.q().iter().enumerate().map(|(i, q)| q + [0.3, -0.2, 0.25, 0.2, -0.3, 0.4][i]).collect();
    let mut data = Data::new(&model);
    let goal = *forward_kinematics(&model, &mut data, &goal_q).unwrap();
    let target = pose_to_end_pos(&goal);
    let floats: Vec<f32> = target.iter().map(|&v| v as f32).collect();
    send(&mut arm, Packet::from_floats(device::COMPUTER, id::KM_END_POS, &floats).unwrap());
    assert_eq!(arm.counters().commands, 1, "{:?}", arm.counters());
    assert_eq!(arm.computer_mode(), mode::KINEMATIC_POSITION);
    run(&mut arm, 5.0);
    let reached = *forward_kinematics(&model, &mut data, arm.q()).unwrap();
    let error = (reached.translation.vector - goal.translation.vector).norm();
    assert!(error < 1e-3, "{error} m from the pose");
    // The computer reports the pose in the same packet layout.
    let replies = request(&mut arm, device::COMPUTER, &[id::KM_END_POS]);
    let mut v = [0f32; 6];
    replies[0].floats(&mut v);
    assert!((v[0] as f64 - goal.translation.x * 1e3).abs() < 1.0);
}

#[test]
fn a_kinematic_velocity_command_moves_the_tool_along_it() {
    let model = water_model();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    let mut data = Data::new(&model);
    let before = forward_kinematics(&model, &mut data, arm.q()).unwrap().translation.vector;
    // 20 mm/s along base z, no rotation, for 1 s.
    send(&mut arm, Packet::from_floats(device::COMPUTER, id::KM_END_VEL, &[0.0, 0.0, 20.0, 0.0, 0.0, 0.0]).unwrap());
    run(&mut arm, 1.0);
    let after = forward_kinematics(&model, &mut data, arm.q()).unwrap().translation.vector;
    let moved = after - before;
    assert!((moved.z - 0.02).abs() < 4e-3 && moved.x.abs() < 2e-3 && moved.y.abs() < 2e-3, "{moved:?}");
}
