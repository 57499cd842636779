//! The four-joint arms (Bravo 5, Alpha 5) behind the firmware: devices 0x01 (jaws) and 0x02..0x05,
//! joint `i` on device `5 − i`; 0x06 and 0x07 are devices these arms do not have.

mod common;

use bravo7_core::jacobian::{tool_jacobian, JacobianFrame};
use bravo7_core::model::{presets, EncoderMap, Medium, Model};
use bravo7_core::sim::Integrator;
use bravo7_core::Data;
use bravo7_reach::{device, mode, packet_id as id, Packet};
use bravo7_virtual_arm::firmware::{Firmware, FirmwareOptions};
use common::{read_float, run, send};
use nalgebra::{DMatrix, DVector};

/// The four-joint presets, in water, with the actuator table each must get, written out from the
/// documents here (not read from the presets): Bravo 5 V2.0 Table 12, Alpha V7 Table 4.
fn arms() -> Vec<(Model, [f64; 4])> {
    vec![
        (presets::bravo5_mk2().unwrap().with_medium(Medium::fresh_water()).unwrap(), [26.64, 26.64, 25.8, 25.08]),
        (
            presets::alpha5().unwrap().with_medium(Medium::fresh_water()).unwrap(),
            [0.0134 * 1754.4, 0.0134 * 1754.4, 0.0134 * 1754.4, 0.0271 * 340.4],
        ),
    ]
}

/// Exact readings; the default integrator (implicit Euler for both presets, whose joint friction RK4
/// cannot take at 1 kHz: the core's rule, checked below).
fn quiet() -> FirmwareOptions {
    FirmwareOptions { noise: false, ..FirmwareOptions::default() }
}

#[test]
fn the_four_joint_arms_boot_hold_their_posture_and_answer_on_devices_1_to_5() {
    for (model, _) in arms() {
        let name = model.name().to_string();
        let mut arm = Firmware::new(&model, &quiet()).unwrap();
        assert_eq!((arm.dof(), arm.last_device()), (4, 0x05), "{name}");
        let start = arm.q().to_vec();
        run(&mut arm, 2.0);
        let drift = arm.q().iter().zip(&start).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(drift < 5e-3, "{name}: standby drifted {drift} rad");
        // Each joint device reports its joint: device 5 − i is joint i, reading = sign (q − offset).
        let map = model.encoder().unwrap();
        for (i, d) in [(0usize, 0x05u8), (1, 0x04), (2, 0x03), (3, 0x02)] {
            let expected = map.sign[i] * (arm.q()[i] - map.offset[i]);
            let got = read_float(&mut arm, d, id::POSITION);
            assert!((got - expected).abs() < 1e-6, "{name} device {d:#04x}: {got} vs joint {i}'s {expected}");
        }
        assert_eq!(read_float(&mut arm, device::JAWS, id::POSITION), 0.0, "{name}: jaws closed, mm");
        assert!(arm.axis(0x06).is_none() && arm.axis(0x07).is_none(), "{name}");
        assert_eq!(arm.counters().dropped(), 0, "{name}: {:?}", arm.counters());
    }
}

/// Joint friction off: with the documents' Coulomb friction (9.5 N·m on the Bravo 5's joints, 6.6 N·m
/// on the Alpha's) the servo of docs/virtual-arm.md hunts about a position target by tens of mrad
/// for seconds (so does `bravo7_mk2`'s base joint: sent to 0.30 rad from 0.10, it reads 0.34 after 2 s, 0.28 after
/// 6 s), which is the servo's tuning, not the device map this checks.
#[test]
fn a_position_command_to_each_device_moves_its_joint_only() {
    for (model, _) in arms() {
        let model = model.with_friction_enabled(false).unwrap();
        let name = model.name().to_string();
        for (joint, d) in [(0usize, 0x05u8), (1, 0x04), (2, 0x03), (3, 0x02)] {
            let mut arm = Firmware::new(&model, &quiet()).unwrap();
            let start = arm.q().to_vec();
            let target = read_float(&mut arm, d, id::POSITION) + 0.2;
            assert!(send(&mut arm, Packet::from_floats(d, id::POSITION, &[target as f32]).unwrap()).is_empty());
            assert_eq!(arm.axis(d).unwrap().mode, mode::POSITION, "{name}");
            run(&mut arm, 3.0);
            let reached = read_float(&mut arm, d, id::POSITION);
            assert!((reached - target).abs() < 2e-3, "{name} device {d:#04x}: reached {reached}, target {target}");
            for (k, (q, q0)) in arm.q().iter().zip(&start).enumerate() {
                let moved = (q - q0).abs();
                if k == joint {
                    assert!((moved - 0.2).abs() < 2e-3, "{name} device {d:#04x}: joint {k} moved {moved}");
                } else {
                    assert!(moved < 5e-3, "{name} device {d:#04x}: joint {k} (not its joint) moved {moved}");
                }
            }
            assert_eq!(arm.counters().commands, 1);
        }
    }
}

#[test]
fn devices_6_and_7_are_unknown_devices_and_move_nothing() {
    for (model, _) in arms() {
        let name = model.name().to_string();
        let mut arm = Firmware::new(&model, &quiet()).unwrap();
        let mut twin = Firmware::new(&model, &quiet()).unwrap();
        for d in [0x06u8, 0x07] {
            assert!(send(&mut arm, Packet::from_floats(d, id::POSITION, &[0.5]).unwrap()).is_empty());
            assert!(send(&mut arm, Packet::from_floats(d, id::VELOCITY, &[0.3]).unwrap()).is_empty());
            assert!(send(&mut arm, Packet::new(d, id::REQUEST, &[id::POSITION]).unwrap()).is_empty(), "{name}: {d:#04x} answered");
            assert!(send(&mut arm, Packet::new(d, id::MODE, &[mode::VELOCITY]).unwrap()).is_empty());
        }
        let c = arm.counters();
        // As any other id the arm lacks (e.g. 0x0D, 0x42): counted once per packet, nothing else.
        assert_eq!((c.packets, c.unknown_device, c.commands, c.dropped()), (8, 8, 0, 8), "{name}: {c:?}");
        for _ in 0..500 {
            arm.step().unwrap();
            twin.step().unwrap();
        }
        assert_eq!(arm.q(), twin.q(), "{name}: a packet to a missing device moved the arm");
        for d in 0x01..=0x05u8 {
            assert_eq!(arm.axis(d).unwrap().mode, mode::STANDBY, "{name} device {d:#04x}");
        }
    }
}

#[test]
fn device_all_reaches_the_five_axes_present_and_the_computer() {
    for (model, _) in arms() {
        let name = model.name().to_string();
        let mut arm = Firmware::new(&model, &quiet()).unwrap();
        let replies = send(&mut arm, Packet::new(device::ALL, id::REQUEST, &[id::POSITION, id::MODE]).unwrap());
        // Five axes × two ids, and the computer's MODE.
        let mut from: Vec<(u8, u8)> = replies.iter().map(|p| (p.device_id, p.packet_id)).collect();
        from.sort();
        let mut expected: Vec<(u8, u8)> = (0x01..=0x05u8).flat_map(|d| [(d, id::MODE), (d, id::POSITION)]).collect();
        expected.push((device::COMPUTER, id::MODE));
        expected.sort();
        assert_eq!(from, expected, "{name}");
        send(&mut arm, Packet::new(device::ALL, id::MODE, &[mode::POSITION_HOLD]).unwrap());
        for d in 0x01..=0x05u8 {
            assert_eq!(arm.axis(d).unwrap().mode, mode::POSITION_HOLD, "{name} device {d:#04x}");
        }
        let c = arm.counters();
        // Each device that took the MODE counts a command: five axes and the computer.
        assert_eq!((c.unknown_device, c.unknown_packet, c.commands), (0, 0, 6), "{name}: {c:?}");
    }
}

#[test]
fn heartbeats_come_from_the_devices_present_only() {
    for (model, _) in arms() {
        let name = model.name().to_string();
        let mut arm = Firmware::new(&model, &quiet()).unwrap();
        send(&mut arm, Packet::new(device::ALL, id::HEARTBEAT_PACKETS, &[id::POSITION, id::CURRENT]).unwrap());
        send(&mut arm, Packet::new(device::ALL, id::HEARTBEAT_FREQUENCY, &[50]).unwrap());
        let mut beats = Vec::new();
        for _ in 0..1000 {
            arm.step().unwrap();
            arm.heartbeat(&mut |p| beats.push(p));
        }
        for d in 0x01..=0x05u8 {
            let n = beats.iter().filter(|p| p.device_id == d && p.packet_id == id::POSITION).count();
            assert!((49..=51).contains(&n), "{name} device {d:#04x}: {n} POSITION beats in 1 s at 50 Hz");
        }
        let strays: Vec<_> = beats.iter().filter(|p| !(0x01..=0x05).contains(&p.device_id)).collect();
        assert!(strays.is_empty(), "{name}: heartbeats from devices it lacks: {strays:?}");
        assert_eq!(beats.len() as u64, arm.counters().sent);
    }
}

#[test]
fn current_mode_applies_each_arms_torque_per_amp() {
    for (model, per_amp) in arms() {
        let name = model.name().to_string();
        let map = model.encoder().unwrap().clone();
        for (joint, d) in [(0usize, 0x05u8), (3, 0x02)] {
            let mut arm = Firmware::new(&model, &quiet()).unwrap();
            send(&mut arm, Packet::from_floats(d, id::CURRENT, &[100.0]).unwrap());
            arm.step().unwrap();
            let expected = map.sign[joint] * 0.1 * per_amp[joint];
            assert!(
                (arm.torque()[joint] - expected).abs() < 1e-9,
                "{name} device {d:#04x}: {} N·m, expected {expected}",
                arm.torque()[joint]
            );
            assert!((read_float(&mut arm, d, id::CURRENT) - 100.0).abs() < 1e-3);
        }
    }
}

/// The padded 6 × 6 damped least squares gives the four joints what the 6 × 4 one does,
/// `q̇ = (JᵀJ + λ²I)⁻¹ Jᵀ twist` (the push-through identity), computed here on J itself.
#[test]
fn a_kinematic_velocity_demand_on_four_joints_is_the_damped_least_squares_of_their_jacobian() {
    for (model, _) in arms() {
        let name = model.name().to_string();
        let mut arm = Firmware::new(&model, &quiet()).unwrap();
        let q0 = arm.q().to_vec();
        let twist = [0.0, 0.0, 20.0, 0.1, 0.0, -0.05]; // mm/s, then rz, ry, rx rad/s
        send(&mut arm, Packet::from_floats(device::COMPUTER, id::KM_END_VEL, &twist).unwrap());
        assert_eq!(arm.computer_mode(), mode::KINEMATIC_VELOCITY, "{name}");
        arm.step().unwrap();
        let mut data = Data::new(&model);
        let j = tool_jacobian(&model, &mut data, &q0, JacobianFrame::World).unwrap();
        let j = DMatrix::from_column_slice(6, 4, j.as_slice());
        let t = DVector::from_column_slice(&[0.0, 0.0, 0.02, -0.05, 0.0, 0.1]);
        let qd = (j.transpose() * &j + DMatrix::identity(4, 4) * 1e-4).lu().solve(&(j.transpose() * t)).unwrap();
        let sign = &model.encoder().unwrap().sign;
        for (i, d) in [(0usize, 0x05u8), (1, 0x04), (2, 0x03), (3, 0x02)] {
            let demand = arm.axis(d).unwrap().velocity_demand;
            let expected = sign[i] * qd[i];
            assert!((demand - expected).abs() < 1e-6, "{name} joint {i}: demand {demand}, expected {expected}");
        }
    }
}

#[test]
fn a_model_without_an_actuator_table_needs_one_and_a_wrong_one_is_named() {
    let urdf = "<robot name='two'><link name='base'/><link name='l1'><inertial><mass value='1'/><inertia ixx='0.01' ixy='0' ixz='0' iyy='0.01' iyz='0' izz='0.01'/></inertial></link>\
        <link name='l2'><inertial><origin xyz='0.1 0 0'/><mass value='0.5'/><inertia ixx='0.01' ixy='0' ixz='0' iyy='0.01' iyz='0' izz='0.01'/></inertial></link>\
        <joint name='j1' type='revolute'><parent link='base'/><child link='l1'/><axis xyz='0 0 1'/><limit lower='-3' upper='3' effort='10' velocity='1'/></joint>\
        <joint name='j2' type='revolute'><parent link='l1'/><child link='l2'/><origin xyz='0.2 0 0'/><axis xyz='0 1 0'/><limit lower='-3' upper='3' effort='10' velocity='1'/></joint></robot>";
    let model = bravo7_core::model::urdf::from_urdf_str(urdf, None, None)
        .unwrap()
        .with_encoder(EncoderMap { sign: vec![1.0, 1.0], offset: vec![0.0, 0.0] })
        .unwrap();
    let error = Firmware::new(&model, &quiet()).err().expect("no table for a URDF model").to_string();
    assert!(error.contains("torque_per_amp") && error.contains("\"two\"") && error.contains("alpha5"), "{error}");
    let wrong = FirmwareOptions { torque_per_amp: Some(vec![10.0; 3]), ..quiet() };
    let error = Firmware::new(&model, &wrong).err().expect("three values for two joints").to_string();
    assert!(error.contains("torque_per_amp") && error.contains("expected 2") && error.contains("[10.0, 10.0, 10.0]"), "{error}");
    let given = FirmwareOptions { torque_per_amp: Some(vec![10.0, 4.0]), ..quiet() };
    let mut arm = Firmware::new(&model, &given).unwrap();
    assert_eq!((arm.dof(), arm.last_device()), (2, 0x03));
    // Device 0x03 is joint 0, 0x02 joint 1; 0x04 is unknown.
    send(&mut arm, Packet::from_floats(0x02, id::CURRENT, &[100.0]).unwrap());
    send(&mut arm, Packet::from_floats(0x04, id::CURRENT, &[100.0]).unwrap());
    arm.step().unwrap();
    assert!((arm.torque()[1] - 0.4).abs() < 1e-9, "{:?}", arm.torque());
    assert_eq!(arm.axis(0x03).unwrap().mode, mode::STANDBY, "joint 0 untouched");
    assert_eq!(arm.counters().unknown_device, 1);
}

/// The firmware's default integrator is the core's rule for the model (implicit Euler for these
/// arms' joint friction): 200 ms at rest stay at rest. On the Bravo 5, whose viscous friction
/// (120² × 1.43 N·mm·s/rad, V2.0 Table 12) is the stiff part, RK4 asked for by hand diverges; the
/// Alpha 5's friction is Coulomb only, which RK4 may survive in standby, so it is not asked there.
#[test]
fn the_default_integrator_is_the_models_and_holds_where_rk4_diverges() {
    for (model, _) in arms() {
        let name = model.name().to_string();
        assert_eq!(Integrator::for_model(&model), Integrator::ImplicitEuler, "{name}");
        let mut arm = Firmware::new(&model, &quiet()).unwrap();
        let start = arm.q().to_vec();
        for _ in 0..200 {
            arm.step().unwrap();
        }
        let moved = arm.q().iter().zip(&start).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(moved < 1e-2, "{name}: moved {moved} rad in standby");
        if name == "bravo5_mk2" {
            let explicit = FirmwareOptions { integrator: Some(Integrator::Rk4), ..quiet() };
            let mut arm = Firmware::new(&model, &explicit).unwrap();
            let diverged = (0..200).any(|_| arm.step().is_err() || arm.q().iter().any(|x| !x.is_finite()));
            assert!(diverged, "{name}: RK4 held at 1 kHz, so the stiffness this test relies on is gone");
        }
    }
}
