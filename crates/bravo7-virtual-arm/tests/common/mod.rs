//! Helpers shared by the firmware tests (`firmware.rs`, `family.rs`): packets in, replies out, the
//! physics stepped by hand. Not every test file uses every helper.
#![allow(dead_code)]

use bravo7_reach::{packet_id as id, Packet};
use bravo7_virtual_arm::firmware::Firmware;

/// Every reply to `packet`.
pub fn send(arm: &mut Firmware, packet: Packet) -> Vec<Packet> {
    let mut out = Vec::new();
    arm.handle(&packet, &mut |p| out.push(p));
    out
}

/// Every reply to a REQUEST of `ids` from `device_id`.
pub fn request(arm: &mut Firmware, device_id: u8, ids: &[u8]) -> Vec<Packet> {
    send(arm, Packet::new(device_id, id::REQUEST, ids).unwrap())
}

/// The one float `device_id` answers to a REQUEST of `packet`, checked to come from that device.
pub fn read_float(arm: &mut Firmware, device_id: u8, packet: u8) -> f64 {
    let replies = request(arm, device_id, &[packet]);
    assert_eq!(replies.len(), 1, "device {device_id:#04x}: one reply to one id");
    assert_eq!((replies[0].device_id, replies[0].packet_id), (device_id, packet));
    let mut v = [0f32; 1];
    assert_eq!(replies[0].floats(&mut v), 1);
    v[0] as f64
}

/// `seconds` of 1 ms periods.
pub fn run(arm: &mut Firmware, seconds: f64) {
    for _ in 0..(seconds * 1000.0).round() as usize {
        arm.step().unwrap();
    }
}
