//! The Reach protocol codec against the protocol document's own example frame, the CRC's check
//! value, and a million random and mutated frames.

use bravo7_core::random::Rng;
use bravo7_reach::{crc8, FrameError, FrameReader, Packet, MAX_DATA, MAX_FRAME};

/// Section 2, Table 1 of the communication protocol v1.12.5: the example frame, POSITION (0x03) of
/// device 0x01 holding the float 4.123.
const DOCUMENT_EXAMPLE: [u8; 10] = [0x09, 0x9E, 0xEF, 0x83, 0x40, 0x03, 0x01, 0x08, 0xB8, 0x00];

#[test]
fn the_documents_example_frame_decodes_and_encodes_back() {
    let packet = Packet::decode(&DOCUMENT_EXAMPLE).unwrap();
    assert_eq!((packet.device_id, packet.packet_id), (0x01, 0x03));
    assert_eq!(packet.data(), &[0x9E, 0xEF, 0x83, 0x40]);
    let mut value = [0.0f32; 1];
    assert_eq!(packet.floats(&mut value), 1);
    assert!((value[0] - 4.123).abs() < 1e-6, "{}", value[0]);
    let mut frame = [0u8; MAX_FRAME];
    let n = Packet::from_floats(0x01, 0x03, &[4.123]).unwrap().encode(&mut frame);
    assert_eq!(&frame[..n], &DOCUMENT_EXAMPLE);
}

#[test]
fn the_crc_is_the_documents() {
    // The CRC-8 catalogue's check value for these parameters ("123456789"), and the example frame's
    // CRC byte over its decoded bytes.
    assert_eq!(crc8(b"123456789"), 0x7B);
    assert_eq!(crc8(&[0x9E, 0xEF, 0x83, 0x40, 0x03, 0x01, 0x08]), 0xB8);
    // A bitwise reflected CRC written out here (poly 0x4D reflected = 0xB2) agrees on random bytes;
    // with the register starting at 0xFF (the document's other page) the example would not check.
    let reference = |bytes: &[u8], init: u8| {
        let mut c = init;
        for &b in bytes {
            c ^= b;
            for _ in 0..8 {
                c = if c & 1 != 0 { (c >> 1) ^ 0xB2 } else { c >> 1 };
            }
        }
        c ^ 0xFF
    };
    let mut rng = Rng::new(90);
    for len in 0..200 {
        let bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        assert_eq!(crc8(&bytes), reference(&bytes, 0x00));
    }
    assert_ne!(reference(&[0x9E, 0xEF, 0x83, 0x40, 0x03, 0x01, 0x08], 0xFF), 0xB8);
}

#[test]
fn random_packets_round_trip_and_frames_have_no_zero_inside() {
    let mut rng = Rng::new(91);
    let mut frame = [0u8; MAX_FRAME];
    for _ in 0..20_000 {
        let len = (rng.next_u64() % (MAX_DATA as u64 + 1)) as usize;
        let data: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        let packet = Packet::new(rng.next_u64() as u8, rng.next_u64() as u8, &data).unwrap();
        let n = packet.encode(&mut frame);
        assert!(n <= MAX_FRAME && frame[n - 1] == 0 && !frame[..n - 1].contains(&0));
        assert_eq!(n, len + 4 + 2, "one COBS byte and the terminator");
        assert_eq!(Packet::decode(&frame[..n]).unwrap(), packet);
    }
    assert_eq!(Packet::new(1, 2, &[0; MAX_DATA + 1]).unwrap_err(), FrameError::TooMuchData(MAX_DATA + 1));
}

#[test]
fn a_million_random_and_mutated_frames_never_panic_and_every_bad_one_is_an_error() {
    let mut rng = Rng::new(92);
    let mut frame = [0u8; MAX_FRAME];
    // Per kind of frame: (frames, accepted).
    let mut tally = [(0usize, 0usize); 4];
    const FRAMES: usize = 1_000_000;
    for k in 0..FRAMES {
        let len = (rng.next_u64() % (MAX_DATA as u64 + 1)) as usize;
        let data: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
        let good = Packet::new(rng.next_u64() as u8, rng.next_u64() as u8, &data).unwrap();
        let n = good.encode(&mut frame);
        let mut bytes = frame[..n].to_vec();
        let kind = k % 4;
        let mut still_valid = false;
        match kind {
            // Random bytes of a random length (up to twice a frame).
            0 => bytes = (0..rng.next_u64() % (2 * MAX_FRAME as u64)).map(|_| rng.next_u64() as u8).collect(),
            // One byte changed.
            1 => {
                let i = (rng.next_u64() as usize) % n;
                bytes[i] ^= 1 + (rng.next_u64() % 255) as u8;
            }
            // Truncated or extended: only the frame itself, with or without its terminator, is valid.
            2 => {
                let keep = (rng.next_u64() as usize) % (n + 8);
                bytes.resize(keep, 1 + (rng.next_u64() % 255) as u8);
                still_valid = keep == n || keep == n - 1;
            }
            // Valid.
            _ => still_valid = true,
        }
        tally[kind].0 += 1;
        match Packet::decode(&bytes) {
            Ok(p) => {
                tally[kind].1 += 1;
                // Whatever is accepted re-encodes to the same bytes: a checked packet, not noise.
                let m = p.encode(&mut frame);
                let body = bytes.strip_suffix(&[0]).unwrap_or(&bytes);
                assert_eq!(&frame[..m - 1], body, "frame {k}");
                if kind >= 2 {
                    assert!(still_valid, "frame {k}: a cut or extended frame was accepted");
                }
            }
            Err(e) => assert!(!still_valid, "frame {k}: a valid frame was refused: {e}"),
        }
    }
    assert_eq!(tally.iter().map(|t| t.0).sum::<usize>(), FRAMES);
    // Noise and single changed bytes pass only when they happen to keep COBS, length and CRC (the
    // CRC alone lets 1 in 256 through).
    for kind in [0, 1] {
        let (frames, accepted) = tally[kind];
        assert!(accepted * 200 < frames, "kind {kind}: {accepted} of {frames} accepted");
    }
    assert_eq!(tally[3].1, tally[3].0);
}

#[test]
fn a_stream_splits_into_frames_across_reads_and_drops_oversized_ones() {
    let mut frames = Vec::new();
    let mut buffer = [0u8; MAX_FRAME];
    for (device, value) in [(1u8, 0.5f32), (2, -1.25), (7, 3.0)] {
        let n = Packet::from_floats(device, 0x03, &[value]).unwrap().encode(&mut buffer);
        frames.extend_from_slice(&buffer[..n]);
    }
    // Three packets in one datagram, fed in two reads split inside the second packet, with an
    // oversized run of non-zero bytes in between.
    let mut stream = frames[..15].to_vec();
    stream.extend(std::iter::repeat_n(0x55u8, 3 * MAX_FRAME));
    stream.push(0);
    stream.extend_from_slice(&frames[15..]);
    let mut reader = FrameReader::default();
    let mut got = Vec::new();
    let (a, b) = stream.split_at(7);
    for part in [a, b] {
        reader.feed(part, |f| got.push(Packet::decode(f)));
    }
    assert_eq!(reader.oversized, 1);
    let ok: Vec<_> = got.iter().filter_map(|r| r.as_ref().ok()).map(|p| p.device_id).collect();
    // The second packet was cut by the oversized run: its halves are refused, the others read.
    assert_eq!(ok, vec![1, 7]);
}

#[test]
fn the_device_map_of_an_arm_of_n_joints_is_the_jaws_then_wrist_to_base() {
    use bravo7_reach::device::{device_joint, joint_device, JOINTS, MAX_JOINTS};
    // The Bravo 7's table, and the Bravo 5's and the Alpha 5's 0x05..0x02, written out.
    assert_eq!((0..6).map(|i| joint_device(6, i).unwrap()).collect::<Vec<_>>(), JOINTS.to_vec());
    assert_eq!((0..4).map(|i| joint_device(4, i).unwrap()).collect::<Vec<_>>(), vec![0x05, 0x04, 0x03, 0x02]);
    assert_eq!(joint_device(1, 0), Some(0x02));
    assert_eq!((joint_device(4, 4), joint_device(7, 0)), (None, None));
    for n in 1..=MAX_JOINTS {
        for i in 0..n {
            assert_eq!(device_joint(n, joint_device(n, i).unwrap()), Some(i));
        }
        // The jaws are no joint; above n + 1 is no device of this arm.
        assert_eq!((device_joint(n, 0x01), device_joint(n, n as u8 + 2), device_joint(n, 0x00)), (None, None, None));
    }
    assert_eq!((device_joint(4, 0x06), device_joint(4, 0x07), device_joint(4, 0x05)), (None, None, Some(0)));
}

/// KM_END_POS's angles against nalgebra's own roll-pitch-yaw rotation (`from_euler_angles(roll,
/// pitch, yaw)` is `Rz(yaw) Ry(pitch) Rx(roll)`), and the round trip on random poses away from the
/// pitch singularity.
#[test]
fn the_kinematic_packets_pose_is_extrinsic_roll_pitch_yaw() {
    use bravo7_reach::kinematic::{end_pos_to_pose, pose_to_end_pos};
    use nalgebra::{IsometryMatrix3, Rotation3, Translation3};
    let mut rng = Rng::new(11);
    for _ in 0..1000 {
        let (roll, pitch, yaw) = (rng.uniform(-3.1, 3.1), rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1));
        let (x, y, z) = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        let pose = IsometryMatrix3::from_parts(Translation3::new(x, y, z), Rotation3::from_euler_angles(roll, pitch, yaw));
        let packet = pose_to_end_pos(&pose);
        let expected = [x * 1e3, y * 1e3, z * 1e3, yaw, pitch, roll];
        for (k, (got, want)) in packet.iter().zip(&expected).enumerate() {
            assert!((got - want).abs() < 1e-9, "element {k}: {got} against {want}");
        }
        let back = end_pos_to_pose(&packet);
        assert!((back.to_homogeneous() - pose.to_homogeneous()).amax() < 1e-12);
    }
}
