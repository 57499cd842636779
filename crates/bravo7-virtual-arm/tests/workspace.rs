//! The workspace restrictions (protocol v1.12.5 §5.4, §5.5) as the virtual firmware stores and
//! answers them (their enforcement: keepout.rs): obstacles set and read back in mm, malformed ones
//! refused whole, the collision status on the wire, the four-joint arms without them, and the state
//! file.

mod common;

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use bravo7_core::model::{presets, Model};
use bravo7_reach::{device, packet_id as id, Packet, MAX_FRAME};
use bravo7_virtual_arm::firmware::{BoxObstacle, Collision, CollisionKind, CylinderObstacle, Firmware, FirmwareOptions, Obstacles};
use bravo7_virtual_arm::{state, ServerOptions, VirtualArm};
use common::{request, send};

fn quiet() -> FirmwareOptions {
    FirmwareOptions { noise: false, ..FirmwareOptions::default() }
}

/// Box `k`'s packet values, mm (distinct per slot; corners in either order).
fn box_mm(k: usize) -> [f32; 6] {
    let s = k as f32;
    [300.0 + s, -120.5 - s, -250.25, 450.125, 80.0 + 2.0 * s, -10.0 - s]
}

/// Cylinder `k`'s packet values, mm: two end centres and a radius.
fn cylinder_mm(k: usize) -> [f32; 7] {
    let s = k as f32;
    [-200.0 - s, 35.5, -400.0, -200.0 - s, 35.5, -100.0 + s, 42.75 + s]
}

fn floats_of(p: &Packet) -> Vec<f32> {
    let mut v = [0f32; 15];
    let n = p.floats(&mut v);
    v[..n].to_vec()
}

/// The one reply to a REQUEST of `packet` from the base computer.
fn read_back(arm: &mut Firmware, packet: u8) -> Packet {
    let replies = request(arm, device::COMPUTER, &[packet]);
    assert_eq!(replies.len(), 1, "{packet:#04x}: one reply");
    assert_eq!((replies[0].device_id, replies[0].packet_id), (device::COMPUTER, packet));
    replies[0]
}

fn set_all(arm: &mut Firmware) {
    for k in 0..4 {
        assert!(send(arm, Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLES[k], &box_mm(k)).unwrap()).is_empty());
        assert!(send(arm, Packet::from_floats(device::COMPUTER, id::CYLINDER_OBSTACLES[k], &cylinder_mm(k)).unwrap()).is_empty());
    }
}

#[test]
fn obstacles_are_stored_in_metres_and_read_back_as_sent_in_mm() {
    let model = presets::bravo7().unwrap();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    assert!(arm.supports_workspace() && arm.obstacles().is_empty());
    // Unset slots read back as zeros.
    assert_eq!(floats_of(&read_back(&mut arm, id::BOX_OBSTACLE_3)), vec![0.0; 6]);
    assert_eq!(floats_of(&read_back(&mut arm, id::CYLINDER_OBSTACLE_2)), vec![0.0; 7]);
    set_all(&mut arm);
    let c = arm.counters();
    assert_eq!((c.commands, c.dropped()), (8, 0), "{c:?}");
    assert_eq!(arm.obstacle_changes(), 8);
    for k in 0..4 {
        // The packet reads back bit for bit as it was sent.
        assert_eq!(floats_of(&read_back(&mut arm, id::BOX_OBSTACLES[k])), box_mm(k).to_vec(), "box {}", k + 1);
        assert_eq!(floats_of(&read_back(&mut arm, id::CYLINDER_OBSTACLES[k])), cylinder_mm(k).to_vec(), "cylinder {}", k + 1);
        // Stored in metres: each value / 1000 (written out here, not the firmware's conversion).
        let b = arm.obstacles().boxes[k].expect("box set");
        let mm = box_mm(k);
        for (j, v) in b.corners.iter().flatten().enumerate() {
            assert!((v - mm[j] as f64 / 1000.0).abs() < 1e-15, "box {} value {j}: {v} m vs {} mm", k + 1, mm[j]);
        }
        let cyl = arm.obstacles().cylinders[k].expect("cylinder set");
        let mm = cylinder_mm(k);
        let values: Vec<f64> = cyl.ends.iter().flatten().copied().chain([cyl.radius]).collect();
        for (j, v) in values.iter().enumerate() {
            assert!((v - mm[j] as f64 / 1000.0).abs() < 1e-15, "cylinder {} value {j}: {v} m vs {} mm", k + 1, mm[j]);
        }
    }
    // Eight obstacles and the two collision packets in one REQUEST: ten replies, in order.
    let mut ids = id::BOX_OBSTACLES.to_vec();
    ids.extend(id::CYLINDER_OBSTACLES);
    ids.extend([id::COLLISION_FLAG, id::COLLISION_COORDINATES]);
    let replies = request(&mut arm, device::COMPUTER, &ids);
    assert_eq!(replies.iter().map(|p| p.packet_id).collect::<Vec<_>>(), ids);
    // Sent to every device (0xFF), the computer takes it and the axes do not count it as unknown.
    let before = arm.counters();
    send(&mut arm, Packet::from_floats(device::ALL, id::BOX_OBSTACLE_2, &box_mm(7)).unwrap());
    assert_eq!(floats_of(&read_back(&mut arm, id::BOX_OBSTACLE_2)), box_mm(7).to_vec());
    assert_eq!(arm.counters().dropped(), before.dropped());
    // An axis device does not take them.
    send(&mut arm, Packet::from_floats(0x03, id::BOX_OBSTACLE_2, &box_mm(1)).unwrap());
    assert_eq!(arm.counters().unknown_packet, before.unknown_packet + 1);
    assert_eq!(floats_of(&read_back(&mut arm, id::BOX_OBSTACLE_2)), box_mm(7).to_vec());
}

#[test]
fn all_zeros_clears_a_slot() {
    let model = presets::bravo7().unwrap();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    set_all(&mut arm);
    send(&mut arm, Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_2, &[0.0; 6]).unwrap());
    send(&mut arm, Packet::from_floats(device::COMPUTER, id::CYLINDER_OBSTACLE_4, &[0.0; 7]).unwrap());
    assert!(arm.obstacles().boxes[1].is_none() && arm.obstacles().cylinders[3].is_none());
    assert!(arm.obstacles().boxes[0].is_some() && arm.obstacles().cylinders[2].is_some(), "the other slots stay");
    assert_eq!(floats_of(&read_back(&mut arm, id::BOX_OBSTACLE_2)), vec![0.0; 6]);
    assert_eq!(floats_of(&read_back(&mut arm, id::CYLINDER_OBSTACLE_4)), vec![0.0; 7]);
    assert_eq!(arm.counters().dropped(), 0);
}

#[test]
fn a_malformed_obstacle_is_refused_whole_and_counted() {
    let model = presets::bravo7().unwrap();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    set_all(&mut arm);
    let kept = *arm.obstacles();
    let (b, c) = (box_mm(9), cylinder_mm(9)); // valid values, different from what is set
    let with = |mut v: Vec<f32>, j: usize, x: f32| {
        v[j] = x;
        v
    };
    let bytes = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    // (what, packet id, data, the counter it must land in)
    let cases: Vec<(&str, u8, Vec<u8>, &str)> = vec![
        ("box of 5 floats", id::BOX_OBSTACLE_1, bytes(&b[..5]), "bad_payload"),
        ("box of 7 floats", id::BOX_OBSTACLE_1, bytes(&c), "bad_payload"),
        ("box of 25 bytes", id::BOX_OBSTACLE_1, [bytes(&b), vec![1]].concat(), "bad_payload"),
        ("empty box", id::BOX_OBSTACLE_1, vec![], "bad_payload"),
        ("cylinder of 6 floats", id::CYLINDER_OBSTACLE_1, bytes(&b), "bad_payload"),
        ("cylinder of 8 floats", id::CYLINDER_OBSTACLE_1, bytes(&[c.to_vec(), vec![1.0]].concat()), "bad_payload"),
        ("box with a NaN last", id::BOX_OBSTACLE_2, bytes(&with(b.to_vec(), 5, f32::NAN)), "non_finite"),
        ("box with an infinity first", id::BOX_OBSTACLE_2, bytes(&with(b.to_vec(), 0, f32::NEG_INFINITY)), "non_finite"),
        ("cylinder with a NaN radius", id::CYLINDER_OBSTACLE_2, bytes(&with(c.to_vec(), 6, f32::NAN)), "non_finite"),
        ("cylinder with an infinite end", id::CYLINDER_OBSTACLE_2, bytes(&with(c.to_vec(), 4, f32::INFINITY)), "non_finite"),
        ("box flat in x", id::BOX_OBSTACLE_3, bytes(&with(b.to_vec(), 3, b[0])), "bad_payload"),
        ("box flat in y", id::BOX_OBSTACLE_3, bytes(&with(b.to_vec(), 4, b[1])), "bad_payload"),
        ("box flat in z", id::BOX_OBSTACLE_3, bytes(&with(b.to_vec(), 5, b[2])), "bad_payload"),
        ("box a point", id::BOX_OBSTACLE_3, bytes(&[5.0, 6.0, 7.0, 5.0, 6.0, 7.0]), "bad_payload"),
        ("cylinder with coincident ends", id::CYLINDER_OBSTACLE_3, bytes(&[10.0, 20.0, 30.0, 10.0, 20.0, 30.0, 40.0]), "bad_payload"),
        ("cylinder of radius 0", id::CYLINDER_OBSTACLE_3, bytes(&with(c.to_vec(), 6, 0.0)), "bad_payload"),
        ("cylinder of radius -1 mm", id::CYLINDER_OBSTACLE_3, bytes(&with(c.to_vec(), 6, -1.0)), "bad_payload"),
        ("cylinder of zero size but a radius", id::CYLINDER_OBSTACLE_3, bytes(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 5.0]), "bad_payload"),
        ("box corner 11 km away", id::BOX_OBSTACLE_4, bytes(&with(b.to_vec(), 1, 1.1e7)), "bad_payload"),
        ("cylinder radius 11 km", id::CYLINDER_OBSTACLE_4, bytes(&with(c.to_vec(), 6, 1.1e7)), "bad_payload"),
    ];
    for (what, packet, data, counter) in cases {
        let before = arm.counters();
        let changes = arm.obstacle_changes();
        let replies = send(&mut arm, Packet::new(device::COMPUTER, packet, &data).unwrap());
        let after = arm.counters();
        assert!(replies.is_empty(), "{what}: no reply");
        assert_eq!(*arm.obstacles(), kept, "{what}: nothing changed");
        assert_eq!(arm.obstacle_changes(), changes, "{what}: not written");
        assert_eq!(after.commands, before.commands, "{what}: not a command");
        let (bad, non_finite) = (after.bad_payload - before.bad_payload, after.non_finite - before.non_finite);
        let expected = if counter == "bad_payload" { (1, 0) } else { (0, 1) };
        assert_eq!((bad, non_finite), expected, "{what}: counted as {counter}");
        assert_eq!(after.dropped(), before.dropped() + 1, "{what}: counted once");
    }
    // What was set still reads back as it was sent.
    for k in 0..4 {
        assert_eq!(floats_of(&read_back(&mut arm, id::BOX_OBSTACLES[k])), box_mm(k).to_vec());
        assert_eq!(floats_of(&read_back(&mut arm, id::CYLINDER_OBSTACLES[k])), cylinder_mm(k).to_vec());
    }
}

#[test]
fn the_collision_status_says_no_collision_at_boot_and_reaches_the_wire_as_set() {
    let model = presets::bravo7().unwrap();
    let mut arm = Firmware::new(&model, &quiet()).unwrap();
    set_all(&mut arm);
    let flag = read_back(&mut arm, id::COLLISION_FLAG);
    assert_eq!(flag.data(), &[0, 0, 0], "none, no actuators, no obstacle");
    assert_eq!(floats_of(&read_back(&mut arm, id::COLLISION_COORDINATES)), vec![0.0; 3]);
    // What the enforcement sets reaches the wire: type, count, obstacle id, mm.
    arm.set_collision(Collision { kind: CollisionKind::Obstacle, actuators: 2, obstacle: id::BOX_OBSTACLE_3, point: [0.25, -0.125, 0.5] });
    assert_eq!(read_back(&mut arm, id::COLLISION_FLAG).data(), &[3, 2, 0xA7]);
    assert_eq!(floats_of(&read_back(&mut arm, id::COLLISION_COORDINATES)), vec![250.0, -125.0, 500.0]);
    arm.set_collision(Collision { kind: CollisionKind::SelfCollision, ..Collision::NONE });
    assert_eq!(read_back(&mut arm, id::COLLISION_FLAG).data(), &[2, 0, 0]);
    // "Transmit: command will be ignored."
    let before = arm.counters();
    send(&mut arm, Packet::new(device::COMPUTER, id::COLLISION_FLAG, &[0, 0, 0]).unwrap());
    send(&mut arm, Packet::from_floats(device::COMPUTER, id::COLLISION_COORDINATES, &[1.0, 2.0, 3.0]).unwrap());
    assert_eq!(arm.counters().ignored, before.ignored + 2);
    assert_eq!(arm.collision().kind, CollisionKind::SelfCollision);
}

#[test]
fn arms_of_four_joints_have_no_workspace_restrictions() {
    for model in [presets::bravo5_mk2().unwrap(), presets::alpha5().unwrap()] {
        let name = model.name().to_string();
        let mut arm = Firmware::new(&model, &quiet()).unwrap();
        assert!(!arm.supports_workspace(), "{name}");
        for target in [device::COMPUTER, device::ALL] {
            let before = arm.counters();
            assert!(send(&mut arm, Packet::from_floats(target, id::BOX_OBSTACLE_1, &box_mm(0)).unwrap()).is_empty());
            assert!(send(&mut arm, Packet::from_floats(target, id::CYLINDER_OBSTACLE_4, &cylinder_mm(0)).unwrap()).is_empty());
            let replies = request(&mut arm, target, &[id::BOX_OBSTACLE_1, id::COLLISION_FLAG, id::COLLISION_COORDINATES]);
            assert!(replies.is_empty(), "{name} to {target:#04x}: nothing answered, got {replies:?}");
            let after = arm.counters();
            assert_eq!(after.unsupported, before.unsupported + 3, "{name} to {target:#04x}: {after:?}");
            assert_eq!((after.unknown_packet, after.commands), (before.unknown_packet, before.commands), "{name} to {target:#04x}");
        }
        assert!(arm.obstacles().is_empty() && arm.obstacle_changes() == 0, "{name}: nothing stored");
        // Nor from a state file.
        let mut one = Obstacles::default();
        one.boxes[0] = Some(BoxObstacle::new([0.1, 0.1, 0.1], [0.2, 0.2, 0.2]).unwrap());
        let error = arm.set_obstacles(one).unwrap_err();
        assert!(error.contains("4 joints") && error.contains("no workspace restrictions"), "{name}: {error}");
        assert!(arm.set_obstacles(Obstacles::default()).is_ok(), "{name}: none is fine");
    }
}

fn some_obstacles() -> Obstacles {
    let mut o = Obstacles::default();
    o.boxes[0] = Some(BoxObstacle::new([0.3, -0.1, -0.2], [0.5, 0.1, 0.0]).unwrap());
    o.boxes[3] = Some(BoxObstacle::new([-1.0, -1.0, -0.6], [1.0, 1.0, -0.5]).unwrap());
    o.cylinders[1] = Some(CylinderObstacle::new([0.0, 0.0, -0.3], [0.1, 0.2, -0.1], 0.05).unwrap());
    // Values with long binary expansions: the file must give back the same f64.
    o.cylinders[2] = Some(CylinderObstacle::new([0.1 + 0.2, 1.0 / 3.0, -2.0 / 7.0], [0.7, 1e-3, 5e-5], 0.042).unwrap());
    o
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("bravo7-workspace-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn the_state_file_round_trips_and_is_written_atomically() {
    let dir = scratch("roundtrip");
    let path = dir.join("arm.json");
    let obstacles = some_obstacles();
    state::save(&path, &obstacles).unwrap();
    assert_eq!(state::load(&path).unwrap(), obstacles, "the same f64 back");
    // Only the file: the temporary beside it was renamed over it.
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, vec![std::ffi::OsString::from("arm.json")]);
    // A file that does not exist yet: no obstacles (a first run).
    assert!(state::load(&dir.join("new.json")).unwrap().is_empty());
    // A moved obstacle is a different file.
    let mut moved = obstacles;
    moved.cylinders[1].as_mut().unwrap().radius = 0.06;
    state::save(&path, &moved).unwrap();
    assert_ne!(state::load(&path).unwrap(), obstacles);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_malformed_state_file_is_an_error_naming_the_file_and_the_fault() {
    let dir = scratch("malformed");
    let good = state::to_text(&some_obstacles());
    let cases: Vec<(&str, String, &str)> = vec![
        ("empty", String::new(), "not a state file"),
        ("not JSON", "obstacles: none".into(), "not a state file"),
        ("cut short", good[..good.len() / 2].to_string(), "not a state file"),
        ("another format", good.replace("bravo7-virtual-arm-state", "something-else"), "format"),
        ("another version", good.replace("\"version\": 1", "\"version\": 2"), "version"),
        ("millimetres", good.replace("\"units\": \"m\"", "\"units\": \"mm\""), "units"),
        ("an unknown field", good.replacen("\"version\"", "\"colour\": 1, \"version\"", 1), "unknown field"),
        ("a missing field", good.replacen("\"units\": \"m\",", "", 1), "missing field"),
        ("three box slots", good.replacen("null,", "", 1), "invalid length"),
        ("a radius of 0", good.replace("0.042", "0.0"), "cylinder_obstacles[2]: radius"),
        ("a flat box", good.replace("-0.6", "-0.5"), "box_obstacles[3]"),
        ("a string for a coordinate", good.replace("0.042", "\"0.042\""), "not a state file"),
    ];
    for (what, text, fault) in cases {
        assert_ne!(text, good, "{what}: the case must change the file");
        let path = dir.join("arm.json");
        std::fs::write(&path, &text).unwrap();
        let error = state::load(&path).unwrap_err();
        assert!(error.contains(&path.display().to_string()), "{what}: names the file: {error}");
        assert!(error.contains(fault), "{what}: says {fault:?}: {error}");
        // The virtual arm refuses to start on it, with the same message.
        let options = ServerOptions { udp: Some("127.0.0.1:0".parse().unwrap()), state: Some(path.clone()), ..ServerOptions::default() };
        let refused = VirtualArm::start(presets::bravo7().unwrap(), quiet(), options).err().expect("refused");
        assert!(refused.contains(&path.display().to_string()) && refused.contains(fault), "{what}: {refused}");
    }
    // Obstacles kept by a Bravo 7 are no state for an Alpha 5.
    let path = dir.join("bravo7.json");
    state::save(&path, &some_obstacles()).unwrap();
    let options = ServerOptions { udp: Some("127.0.0.1:0".parse().unwrap()), state: Some(path.clone()), ..ServerOptions::default() };
    let refused = VirtualArm::start(presets::alpha5().unwrap(), quiet(), options).err().expect("refused");
    assert!(refused.contains("bravo7.json") && refused.contains("no workspace restrictions"), "{refused}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Sends `packet` to the arm at `to` and returns the replies that arrive within 0.5 s (at most `want`).
fn exchange(socket: &UdpSocket, to: std::net::SocketAddr, packet: Packet, want: usize) -> Vec<Packet> {
    let mut frame = [0u8; MAX_FRAME];
    let n = packet.encode(&mut frame);
    socket.send_to(&frame[..n], to).unwrap();
    let mut got = Vec::new();
    let deadline = Instant::now() + Duration::from_millis(500);
    let mut buffer = [0u8; 256];
    while got.len() < want && Instant::now() < deadline {
        if let Ok((len, _)) = socket.recv_from(&mut buffer) {
            got.push(Packet::decode(&buffer[..len]).unwrap());
        }
    }
    got
}

fn start(model: Model, path: &std::path::Path) -> VirtualArm {
    let options = ServerOptions { udp: Some("127.0.0.1:0".parse().unwrap()), state: Some(path.to_path_buf()), ..ServerOptions::default() };
    VirtualArm::start(model, quiet(), options).unwrap()
}

#[test]
fn obstacles_set_over_the_wire_are_kept_across_a_restart() {
    let dir = scratch("restart");
    let path = dir.join("arm.json");
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    let mut arm = start(presets::bravo7().unwrap(), &path);
    let to = arm.udp_addr().unwrap();
    assert!(!path.exists(), "nothing written before an obstacle is set");
    exchange(&socket, to, Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_2, &box_mm(1)).unwrap(), 0);
    exchange(&socket, to, Packet::from_floats(device::COMPUTER, id::CYLINDER_OBSTACLE_3, &cylinder_mm(2)).unwrap(), 0);
    // A refused one changes nothing in the file either.
    exchange(&socket, to, Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_1, &[1.0, 2.0, 3.0, 1.0, 5.0, 6.0]).unwrap(), 0);
    let replies = exchange(&socket, to, Packet::new(device::COMPUTER, id::REQUEST, &[id::BOX_OBSTACLE_2]).unwrap(), 1);
    assert_eq!(replies.len(), 1);
    let status = arm.stop().unwrap();
    assert_eq!((status.counters.commands, status.counters.bad_payload, status.state_errors), (2, 1, 0), "{status:?}");
    let kept = state::load(&path).unwrap();
    assert!(kept.boxes[0].is_none() && kept.boxes[1].is_some() && kept.cylinders[2].is_some());
    assert_eq!(kept.boxes.iter().flatten().count() + kept.cylinders.iter().flatten().count(), 2);
    // A new arm on the same file answers them as they were sent.
    let mut again = start(presets::bravo7().unwrap(), &path);
    let to = again.udp_addr().unwrap();
    let ids = [id::BOX_OBSTACLE_1, id::BOX_OBSTACLE_2, id::CYLINDER_OBSTACLE_3];
    let replies = exchange(&socket, to, Packet::new(device::COMPUTER, id::REQUEST, &ids).unwrap(), 3);
    assert_eq!(replies.iter().map(|p| p.packet_id).collect::<Vec<_>>(), ids);
    assert_eq!(floats_of(&replies[0]), vec![0.0; 6]);
    assert_eq!(floats_of(&replies[1]), box_mm(1).to_vec());
    assert_eq!(floats_of(&replies[2]), cylinder_mm(2).to_vec());
    // Clearing is kept too.
    exchange(&socket, to, Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_2, &[0.0; 6]).unwrap(), 0);
    exchange(&socket, to, Packet::new(device::COMPUTER, id::REQUEST, &[id::BOX_OBSTACLE_2]).unwrap(), 1);
    again.stop().unwrap();
    let kept = state::load(&path).unwrap();
    assert!(kept.boxes[1].is_none() && kept.cylinders[2].is_some());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_state_file_that_cannot_be_written_is_counted_and_the_obstacle_stays_set() {
    let dir = scratch("unwritable");
    // A folder that does not exist: nothing to load (a first run), and every write fails.
    let path = dir.join("missing").join("arm.json");
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_read_timeout(Some(Duration::from_millis(20))).unwrap();
    let mut arm = start(presets::bravo7().unwrap(), &path);
    let to = arm.udp_addr().unwrap();
    exchange(&socket, to, Packet::from_floats(device::COMPUTER, id::BOX_OBSTACLE_4, &box_mm(3)).unwrap(), 0);
    let replies = exchange(&socket, to, Packet::new(device::COMPUTER, id::REQUEST, &[id::BOX_OBSTACLE_4]).unwrap(), 1);
    assert_eq!(replies.len(), 1);
    assert_eq!(floats_of(&replies[0]), box_mm(3).to_vec(), "set in the running arm");
    let status = arm.stop().unwrap();
    assert_eq!((status.state_errors, status.counters.commands), (1, 1), "{status:?}");
    assert!(!path.exists() && !dir.join("missing").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
