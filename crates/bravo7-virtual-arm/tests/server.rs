//! The virtual arm on the wire, loopback only (127.0.0.1 and a pseudo-terminal), every loop bounded.

use std::io::{Read, Write};
use std::net::UdpSocket;
use std::time::{Duration, Instant};

use bravo7_core::model::{presets, Medium};
use bravo7_reach::{packet_id as id, FrameReader, Packet, MAX_FRAME};
use bravo7_virtual_arm::{FirmwareOptions, Serial, ServerOptions, VirtualArm};

const READY: [f64; 6] = [-3.1, 1.6, 1.6, 0.0, 1.6, 0.0];

fn start(server: ServerOptions) -> VirtualArm {
    let model = presets::bravo7().unwrap().with_medium(Medium::fresh_water()).unwrap();
    let firmware = FirmwareOptions { start: Some(READY.to_vec()), ..FirmwareOptions::default() };
    VirtualArm::start(model, firmware, server).unwrap()
}

fn frame(p: &Packet) -> Vec<u8> {
    let mut out = [0u8; MAX_FRAME];
    let n = p.encode(&mut out);
    out[..n].to_vec()
}

/// 4 clients × 5000 requests/s for 5 s (20,000 packets/s), while every axis streams a 100 Hz
/// heartbeat of VELOCITY and CURRENT to every client: each client gets exactly its answers, and
/// the physics keeps real time.
#[test]
fn a_flood_from_four_clients_is_answered_in_full_and_the_physics_keeps_time() {
    let mut arm = start(ServerOptions { udp: Some("127.0.0.1:0".parse().unwrap()), ..ServerOptions::default() });
    let addr = arm.udp_addr().unwrap();
    const CLIENTS: usize = 4;
    const SECONDS: u64 = 5;
    const PER_MS: usize = 5;
    let clients: Vec<_> = (0..CLIENTS)
        .map(|c| {
            std::thread::spawn(move || {
                let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
                socket.set_nonblocking(true).unwrap();
                if c == 0 {
                    for d in 0x01..=0x07u8 {
                        socket
                            .send_to(&frame(&Packet::new(d, id::HEARTBEAT_PACKETS, &[id::VELOCITY, id::CURRENT]).unwrap()), addr)
                            .unwrap();
                        socket.send_to(&frame(&Packet::new(d, id::HEARTBEAT_FREQUENCY, &[100]).unwrap()), addr).unwrap();
                    }
                }
                let (mut sent, mut answers, mut beats) = (0u64, 0u64, 0u64);
                let mut buffer = [0u8; 256];
                let began = Instant::now();
                let mut tick = 0u64;
                // Bounded: SECONDS of sending, then at most half a second to drain.
                while began.elapsed() < Duration::from_secs(SECONDS) + Duration::from_millis(500) {
                    let sending = began.elapsed() < Duration::from_secs(SECONDS);
                    if sending && began.elapsed() >= Duration::from_millis(tick) {
                        for k in 0..PER_MS {
                            let d = 0x01 + ((sent as usize + k) % 7) as u8;
                            socket.send_to(&frame(&Packet::new(d, id::REQUEST, &[id::POSITION]).unwrap()), addr).unwrap();
                        }
                        sent += PER_MS as u64;
                        tick += 1;
                    }
                    let mut got_any = false;
                    while let Ok(n) = socket.recv(&mut buffer) {
                        got_any = true;
                        match Packet::decode(&buffer[..n]).unwrap().packet_id {
                            id::POSITION => answers += 1,
                            _ => beats += 1,
                        }
                    }
                    if !got_any {
                        std::thread::sleep(Duration::from_micros(100));
                    }
                }
                (sent, answers, beats)
            })
        })
        .collect();
    let results: Vec<(u64, u64, u64)> = clients.into_iter().map(|c| c.join().unwrap()).collect();
    let status = arm.stop().unwrap();
    eprintln!("flood: {results:?}; {status:?}");
    for (c, (sent, answers, beats)) in results.iter().enumerate() {
        assert!(*sent >= 20_000, "client {c} sent only {sent} in {SECONDS} s");
        assert_eq!(answers, sent, "client {c}: every request answered");
        // 7 devices × 2 packets × 100 Hz, for most of the run, to every client.
        assert!(*beats > 7 * 2 * 100 * (SECONDS - 1), "client {c}: {beats} heartbeat packets");
    }
    assert_eq!(status.counters.dropped(), 0);
    assert!((status.real_time_factor - 1.0).abs() < 0.01, "real-time factor {}", status.real_time_factor);
    assert!(status.resyncs == 0, "the loop fell {} times more than 100 ms behind", status.resyncs);
    // Busy for less than its period (how much less is measured in the benchmark, not asserted:
    // it is mostly the loopback's system calls and differs between machines).
    assert!(status.margin() > 1.0, "busy {} s per 1 ms period", status.busy_per_period);
}

#[test]
fn garbage_on_the_wire_is_counted_and_moves_nothing() {
    let mut arm = start(ServerOptions { udp: Some("127.0.0.1:0".parse().unwrap()), ..ServerOptions::default() });
    let addr = arm.udp_addr().unwrap();
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_read_timeout(Some(Duration::from_millis(500))).unwrap();
    let mut good = frame(&Packet::from_floats(0x05, id::POSITION, &[2.5]).unwrap());
    let n = good.len();
    good[n - 2] ^= 0x01; // the CRC byte (last before the terminator) no longer matches
    socket.send_to(&good, addr).unwrap();
    socket.send_to(&[0x05, 0x01, 0x00, 0x02, 0x00], addr).unwrap(); // two frames too short
    socket.send_to(&[0xFF; 200], addr).unwrap(); // oversized
    socket.send_to(&frame(&Packet::from_floats(0x05, id::POSITION, &[f32::NAN]).unwrap()), addr).unwrap();
    // Then a request, answered: the arm still listens, and still holds its posture.
    socket.send_to(&frame(&Packet::new(0x05, id::REQUEST, &[id::POSITION, id::MODE]).unwrap()), addr).unwrap();
    let mut buffer = [0u8; 256];
    let (mut position, mut status_flags) = (None, None);
    // The CRC error raises COMMS CRC ERROR, which the arm reports unasked (1 Hz) besides the answers.
    for _ in 0..10 {
        let n = socket.recv(&mut buffer).unwrap();
        let reply = Packet::decode(&buffer[..n]).unwrap();
        match reply.packet_id {
            id::POSITION => {
                let mut v = [0f32; 1];
                reply.floats(&mut v);
                position = Some(v[0] as f64);
            }
            id::HARDWARE_STATUS => status_flags = Some(reply.data()[0]),
            _ => {}
        }
        if position.is_some() && status_flags.is_some() {
            break;
        }
    }
    assert!((position.unwrap() - READY[2]).abs() < 2e-3, "{position:?}");
    assert_eq!(status_flags, Some(0x08), "COMMS CRC ERROR");
    let status = arm.stop().unwrap();
    let c = status.counters;
    assert_eq!((c.crc_errors, c.cobs_errors, c.malformed, c.non_finite, c.commands), (1, 0, 3, 1, 0), "{c:?}");
}

/// The virtual arm on a pseudo-terminal, a client on its other end.
#[test]
fn the_arm_answers_and_moves_over_a_serial_line() {
    let mut arm = start(ServerOptions { serial: Some(Serial::Pty), ..ServerOptions::default() });
    let path = arm.serial_path().unwrap().to_string();
    let mut port = serialport::new(&path, 115_200).timeout(Duration::from_millis(20)).open().unwrap();
    let mut reader = FrameReader::default();
    let mut read_position = |port: &mut Box<dyn serialport::SerialPort>, d: u8| -> f32 {
        port.write_all(&frame(&Packet::new(d, id::REQUEST, &[id::POSITION]).unwrap())).unwrap();
        let began = Instant::now();
        let mut found = None;
        let mut buffer = [0u8; 256];
        while found.is_none() && began.elapsed() < Duration::from_secs(2) {
            if let Ok(n) = port.read(&mut buffer) {
                reader.feed(&buffer[..n], |f| {
                    let p = Packet::decode(f).unwrap();
                    if p.device_id == d && p.packet_id == id::POSITION {
                        let mut v = [0f32; 1];
                        p.floats(&mut v);
                        found = Some(v[0]);
                    }
                });
            }
        }
        found.expect("a POSITION reply within 2 s")
    };
    let before = read_position(&mut port, 0x03);
    port.write_all(&frame(&Packet::from_floats(0x03, id::POSITION, &[before + 0.2]).unwrap())).unwrap();
    std::thread::sleep(Duration::from_millis(2500));
    let after = read_position(&mut port, 0x03);
    assert!((after - (before + 0.2)).abs() < 2e-3, "{before} → {after}");
    let status = arm.stop().unwrap();
    assert_eq!(status.counters.commands, 1);
    assert_eq!(status.counters.dropped(), 0);
}

/// A virtual Alpha 5 over UDP: devices 0x01..0x05 answer, 0x06 and 0x07 are unknown devices; the
/// loop keeps real time.
#[test]
fn a_virtual_alpha_answers_on_its_five_devices_only() {
    let model = presets::alpha5().unwrap().with_medium(Medium::fresh_water()).unwrap();
    let firmware = FirmwareOptions { noise: false, ..FirmwareOptions::default() };
    let mut arm =
        VirtualArm::start(model, firmware, ServerOptions { udp: Some("127.0.0.1:0".parse().unwrap()), ..ServerOptions::default() })
            .unwrap();
    let addr = arm.udp_addr().unwrap();
    let socket = UdpSocket::bind("127.0.0.1:0").unwrap();
    socket.set_read_timeout(Some(Duration::from_millis(200))).unwrap();
    for d in 0x01..=0x07u8 {
        socket.send_to(&frame(&Packet::new(d, id::REQUEST, &[id::POSITION]).unwrap()), addr).unwrap();
    }
    let mut from = Vec::new();
    let mut buffer = [0u8; 256];
    // Bounded: stops at the first 200 ms without a datagram (or after 20).
    for _ in 0..20 {
        let Ok(n) = socket.recv(&mut buffer) else { break };
        let p = Packet::decode(&buffer[..n]).unwrap();
        assert_eq!(p.packet_id, id::POSITION);
        from.push(p.device_id);
    }
    from.sort();
    assert_eq!(from, vec![0x01, 0x02, 0x03, 0x04, 0x05]);
    std::thread::sleep(Duration::from_millis(1000));
    let status = arm.stop().unwrap();
    eprintln!("alpha5: {status:?}");
    assert_eq!((status.counters.unknown_device, status.counters.dropped()), (2, 2), "{:?}", status.counters);
    assert!((status.real_time_factor - 1.0).abs() < 0.01, "real-time factor {}", status.real_time_factor);
}
