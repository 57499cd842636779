//! The virtual arm's firmware: for a model of `n` joints (1 ≤ n ≤ 6), `n + 1` axis devices (0x01 the
//! jaws, 0x02..=`n + 1` the model's joints `n`..1: joint `i`, 0-based, is device `n + 1 − i`; on a
//! Bravo 7 0x02..0x07, on a Bravo 5 or an Alpha 5 0x02..0x05), the base computer (0x0E, kinematic
//! modes) and the physics, one 1 ms period at a time. No I/O:
//! packets come in through [`Firmware::handle`], replies and heartbeats go out through a closure, so
//! the whole behaviour is testable without a socket (the server, `server.rs`, adds the wire and the
//! wall clock).
//!
//! Conventions: packets carry the arm's own readings (rad in the device's zero and sign, mm for the
//! jaws, mA); the model's `q` is `sign · reading + offset` (its encoder map). Kinematic packets are
//! in the model's base (world) frame and its tool frame, mm and rad; the pose's angles are
//! `R = Rz(yaw) · Ry(pitch) · Rx(roll)` (extrinsic roll, pitch, yaw, as the manufacturer's SDK reads
//! the document's "extrinsic" `[Y, P, R]`).
//!
//! The firmware in files: `options` (what a caller sets, and the traffic counters), `servo` (the
//! joints' servo loops and the base computer's velocity demand: the simulator's controller),
//! `jaws` (the jaws' own model), `noise` (the readings' noise and quanta), `identity` (the
//! constants the arm reports), `device_packets` (what an axis device does with a packet and what
//! it answers), `computer` (the base computer's kinematic packets), `workspace` (the base
//! computer's obstacles and collision status, stored and answered), `keepout` (their enforcement,
//! and self-collision's, in the period); this file holds the firmware
//! itself: its state, its period and its heartbeats, and the dispatch of a packet to a device.

mod computer;
mod device_packets;
pub mod identity;
mod jaws;
pub mod keepout;
pub mod noise;
mod options;
mod servo;
pub mod workspace;

pub use jaws::JawModel;
pub use options::{Counters, FirmwareOptions};
pub use servo::{INTEGRAL_TIME_CONSTANT, POSITION_TIME_CONSTANT, VELOCITY_TIME_CONSTANT};
pub use workspace::{BoxObstacle, Collision, CollisionKind, CylinderObstacle, Obstacles};

use bravo7_core::dynamics::{gravity_torque, mass_matrix};
use bravo7_core::ik::IkWorkspace;
use bravo7_core::model::{presets, Model};
use bravo7_core::random::Rng;
use bravo7_core::sim::{Integrator, LimitMode, SimOptions, Simulator};
use bravo7_core::{Data, Error, Result};
use bravo7_reach::{device, mode, packet_id as id, FrameError, Packet};

use crate::axis::{is_position_mode, is_velocity_mode};
use keepout::Keepout;

use nalgebra::Vector6;

use crate::axis::{Axis, Factory, Gains};
use jaws::Jaws;
use options::Drop;
use servo::Joints;

/// The physics and control period, s (the arm's 1 kHz loop).
pub const PERIOD: f64 = 1e-3;

/// The most joints the firmware drives: devices 0x02..=0x07.
pub const MAX_JOINTS: usize = device::MAX_JOINTS;

/// A virtual Reach arm's firmware and physics (see the module docs).
pub struct Firmware<'m> {
    model: &'m Model,
    /// Joints, `n`: the axis devices are 0x01..=`n + 1`.
    n: usize,
    sim: Simulator<'m>,
    joints: Joints,
    jaws: Jaws,
    computer_mode: u8,
    ik: IkWorkspace,
    ik_q: Vec<f64>,
    kinematics: Data,
    rng: Rng,
    noise: bool,
    counters: Counters,
    /// A CRC error since HARDWARE_STATUS was last read (the COMMS CRC ERROR flag).
    crc_flag: bool,
    next_status: f64,
    /// The workspace restrictions' obstacles (stored, answered and enforced by `keepout`).
    obstacles: Obstacles,
    /// Writes of `obstacles` so far (the server saves its state file when this changes).
    obstacle_changes: u64,
    /// What COLLISION FLAG / COORDINATES report: set by the enforcement (`keepout`).
    collision: Collision,
    /// The workspace restrictions' enforcement (None on an arm without them).
    keepout: Option<Keepout>,
}

/// Byte A of HARDWARE_STATUS: COMMS CRC ERROR.
pub const STATUS_COMMS_CRC_ERROR: u8 = 0x08;

impl<'m> Firmware<'m> {
    /// The firmware of `model` (1 to 6 joints with an encoder map: a Reach arm's model, e.g. the
    /// Bravo 7, Bravo 5 or Alpha 5 presets), at rest at the start posture in standby. The joints'
    /// torque per amp is [`FirmwareOptions::torque_per_amp`], else the model's actuators'
    /// ([`Model::torque_per_amp`]); a model with neither is an error.
    pub fn new(model: &'m Model, options: &FirmwareOptions) -> Result<Self> {
        let n = model.dof();
        if !(1..=MAX_JOINTS).contains(&n) {
            return Err(Error::InvalidArgument {
                what: "model".into(),
                reason: format!("expected 1 to {MAX_JOINTS} joints (devices 0x02..=0x07), got {n}"),
            });
        }
        let Some(encoder) = model.encoder() else {
            return Err(Error::InvalidArgument {
                what: "model".into(),
                reason: "has no encoder map: the arm's readings cannot be related to q".into(),
            });
        };
        let per_amp: Vec<f64> = match (&options.torque_per_amp, model.torque_per_amp()) {
            (Some(k), _) => k.clone(),
            (None, Some(k)) => k,
            (None, None) => {
                return Err(Error::InvalidArgument {
                    what: "torque_per_amp".into(),
                    reason: format!(
                        "expected a joint torque per motor current (N·m/A, one per joint) for model {:?}, which carries no actuators (the presets {:?} do)",
                        model.name(),
                        presets::PRESET_NAMES
                    ),
                })
            }
        };
        if per_amp.len() != n || !per_amp.iter().all(|k| k.is_finite() && *k > 0.0) {
            return Err(Error::InvalidArgument {
                what: "torque_per_amp".into(),
                reason: format!("expected {n} positive finite values (N·m/A), got {per_amp:?}"),
            });
        }
        let start: Vec<f64> = match &options.start {
            Some(q) => q.clone(),
            None => {
                model.joints().iter().map(|j| 0f64.clamp(j.limits.lower + 0.1, (j.limits.upper - 0.1).max(j.limits.lower + 0.1))).collect()
            }
        };
        let sim_options = SimOptions {
            dt: PERIOD,
            integrator: options.integrator.unwrap_or_else(|| Integrator::for_model(model)),
            limits: LimitMode::HardStop,
            ..SimOptions::default()
        };
        let sim = Simulator::new(model, &start, &vec![0.0; n], sim_options)?;
        let mut data = Data::new(model);
        let inertia: Vec<f64> = {
            let m = mass_matrix(model, &mut data, &start)?;
            (0..n).map(|i| m[(i, i)]).collect()
        };
        // The arm boots holding its posture: each integral starts at the gravity (and buoyancy)
        // torque there, so the first period does not drop the arm.
        let holding: Vec<f64> = gravity_torque(model, &mut data, &start)?.iter().copied().collect();
        let mut sign = [0.0; MAX_JOINTS];
        let mut offset = [0.0; MAX_JOINTS];
        let mut axes = Vec::with_capacity(n);
        for (i, joint) in model.joints().iter().enumerate() {
            (sign[i], offset[i]) = (encoder.sign[i], encoder.offset[i]);
            let to_reading = |q: f64| sign[i] * (q - offset[i]);
            let (a, b) = (to_reading(joint.limits.lower), to_reading(joint.limits.upper));
            let speed = joint.limits.velocity;
            let amps = joint.limits.effort / per_amp[i];
            let factory = Factory { position: [a.min(b), a.max(b)], velocity: [-speed, speed], current: [-amps, amps] };
            let kv = inertia[i] / VELOCITY_TIME_CONSTANT;
            let gains = Gains { kp: 1.0 / POSITION_TIME_CONSTANT, kv, ki: kv / INTEGRAL_TIME_CONSTANT };
            let mut axis = Axis::new(to_reading(start[i]), factory, gains, per_amp[i], joint.limits.effort);
            axis.integral = sign[i] * holding[i] / gains.ki;
            axes.push(axis);
        }
        let keepout = if workspace::supports_workspace(n) { Some(Keepout::new(model, &mut data, &start)?) } else { None };
        let jm = options.jaws;
        let jaw_kv = jm.mass / VELOCITY_TIME_CONSTANT;
        let jaw_factory = Factory {
            position: [0.0, jm.stroke],
            velocity: [-jm.speed_limit, jm.speed_limit],
            current: [-jm.force_limit / jm.force_per_amp, jm.force_limit / jm.force_per_amp],
        };
        let jaw_gains = Gains { kp: 1.0 / POSITION_TIME_CONSTANT, kv: jaw_kv, ki: jaw_kv / INTEGRAL_TIME_CONSTANT };
        let jaws = Jaws { axis: Axis::new(0.0, jaw_factory, jaw_gains, jm.force_per_amp, jm.force_limit), model: jm, x: 0.0, v: 0.0 };
        Ok(Firmware {
            model,
            n,
            sim,
            joints: Joints { axes, sign, offset, twist: Vector6::zeros(), local: false },
            jaws,
            computer_mode: mode::STANDBY,
            ik: IkWorkspace::new(model),
            ik_q: vec![0.0; n],
            kinematics: data,
            rng: Rng::new(options.seed),
            noise: options.noise,
            counters: Counters::default(),
            crc_flag: false,
            next_status: 0.0,
            obstacles: Obstacles::default(),
            obstacle_changes: 0,
            collision: Collision::NONE,
            keepout,
        })
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Joint positions, model `q` (rad), the true state (no noise).
    pub fn q(&self) -> &[f64] {
        self.sim.q()
    }

    /// Joint velocities, rad/s.
    pub fn v(&self) -> &[f64] {
        self.sim.v()
    }

    /// Joint torques applied over the last period, model sign, N·m.
    pub fn torque(&self) -> &[f64] {
        self.sim.torque()
    }

    /// The jaws' opening (m) and its rate (m/s).
    pub fn jaws(&self) -> (f64, f64) {
        (self.jaws.x, self.jaws.v)
    }

    /// The jaws' force over the last period, N.
    pub fn jaw_force(&self) -> f64 {
        self.jaws.axis.effort
    }

    /// Joints, `n`.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// The last axis device, `n + 1` (the base joint's): the axis devices are 0x01..=this.
    pub fn last_device(&self) -> u8 {
        self.n as u8 + 1
    }

    /// The axis of a device (0x01 the jaws, 0x02..=`n + 1` the joints), or None for one this arm
    /// does not have.
    pub fn axis(&self, device_id: u8) -> Option<&Axis> {
        if device_id == device::JAWS {
            return Some(&self.jaws.axis);
        }
        device::device_joint(self.n, device_id).map(|i| &self.joints.axes[i])
    }

    /// The base computer's mode.
    pub fn computer_mode(&self) -> u8 {
        self.computer_mode
    }

    /// What happened to traffic so far.
    pub fn counters(&self) -> Counters {
        self.counters
    }

    /// Counts a frame that did not decode (nothing else happens: never a motion).
    pub fn reject(&mut self, error: FrameError) {
        match error {
            FrameError::Crc { .. } => {
                self.counters.crc_errors += 1;
                self.crc_flag = true;
            }
            FrameError::Cobs => self.counters.cobs_errors += 1,
            _ => self.counters.malformed += 1,
        }
    }

    /// Counts frames a stream reader dropped for being longer than a packet.
    pub fn reject_oversized(&mut self, count: u64) {
        self.counters.malformed += count;
    }

    /// Advances one period: the servo loops, the arm's dynamics (the step refused, the joints held,
    /// where it would break a workspace restriction: `keepout`), the jaws. No allocation.
    pub fn step(&mut self) -> Result<()> {
        self.arm_step()?;
        self.jaws.step();
        Ok(())
    }

    /// The joints' period, with the workspace restrictions in the modes that have them.
    fn arm_step(&mut self) -> Result<()> {
        let checked = self.joints.axes.iter().all(|a| is_position_mode(a.mode) || is_velocity_mode(a.mode));
        let Some(keepout) = self.keepout.as_mut() else {
            return self.sim.step(&mut self.joints);
        };
        if !checked {
            self.collision = keepout.unchecked();
            return self.sim.step(&mut self.joints);
        }
        if keepout.is_stale() {
            keepout.reset_floors(self.model, &mut self.kinematics, self.sim.q())?;
        }
        let n = self.n;
        let mut q_old = [0.0; MAX_JOINTS];
        q_old[..n].copy_from_slice(self.sim.q());
        self.sim.step(&mut self.joints)?;
        // Where the servos' reference velocities (at q_old, the demands as this step left them)
        // would take the joints in one period.
        let mut q_intent = [0.0; MAX_JOINTS];
        for i in 0..n {
            let x = self.joints.reading(i, q_old[i]);
            q_intent[i] = q_old[i] + PERIOD * self.joints.sign[i] * self.joints.axes[i].reference_velocity(x);
        }
        match keepout.check(self.model, &mut self.kinematics, &q_old[..n], self.sim.q(), &q_intent[..n])? {
            Some(collision) => {
                // Refused: back where it was, at rest, and held there: each position demand at the
                // joint's position, each velocity demand (and the Cartesian twist) zero, each servo's
                // integral at the effort that holds the arm there (gravity and buoyancy). The arm
                // stays until a new demand; one that leads away acts at once.
                self.sim.set_state(&q_old[..n], &[0.0; MAX_JOINTS][..n])?;
                let holding = gravity_torque(self.model, &mut self.kinematics, &q_old[..n])?;
                for (i, axis) in self.joints.axes.iter_mut().enumerate() {
                    axis.integral = self.joints.sign[i] * holding[i] / axis.gains.ki;
                    if is_position_mode(axis.mode) {
                        axis.position_demand = self.joints.sign[i] * (q_old[i] - self.joints.offset[i]);
                    } else {
                        axis.velocity_demand = 0.0;
                    }
                }
                self.joints.twist = Vector6::zeros();
                self.collision = collision;
            }
            None if keepout.clears() => self.collision = Collision::NONE,
            None => {}
        }
        Ok(())
    }

    /// Emits the packets due this period: each axis's heartbeat, and HARDWARE_STATUS from every axis
    /// at 1 Hz while a flag is set (as the arm does).
    pub fn heartbeat(&mut self, emit: &mut dyn FnMut(Packet)) {
        let t = self.sim.time();
        for device_id in 0x01..=self.last_device() {
            let axis = self.axis(device_id).expect("an axis device");
            if axis.heartbeat_hz == 0 || t + 1e-9 < axis.next_heartbeat {
                continue;
            }
            let (ids, hz) = (axis.heartbeat_ids, axis.heartbeat_hz);
            for &packet in ids.iter().filter(|&&p| p != 0) {
                if let Some(p) = self.axis_reading(device_id, packet) {
                    self.counters.sent += 1;
                    emit(p);
                }
            }
            let axis = self.axis_mut(device_id);
            axis.next_heartbeat += 1.0 / hz as f64;
            if axis.next_heartbeat < t {
                axis.next_heartbeat = t + 1.0 / hz as f64;
            }
        }
        if self.crc_flag && t + 1e-9 >= self.next_status {
            self.next_status = t + 1.0;
            for device_id in 0x01..=self.last_device() {
                if let Some(p) = self.axis_reading(device_id, id::HARDWARE_STATUS) {
                    self.counters.sent += 1;
                    emit(p);
                }
            }
        }
    }

    /// Acts on one valid packet; replies (answers to REQUEST) go to `reply`.
    pub fn handle(&mut self, packet: &Packet, reply: &mut dyn FnMut(Packet)) {
        self.counters.packets += 1;
        let mut sent = 0u64;
        let mut counted = |p: Packet| {
            sent += 1;
            reply(p)
        };
        let outcome = match packet.device_id {
            device::ALL => {
                // Every device present acts (the n + 1 axes, then the computer); one error is counted
                // once, and an id only some devices know is no error as long as one of them took it.
                let mut results = [Ok(()); MAX_JOINTS + 2];
                let axes = self.n + 1;
                for (k, device_id) in (0x01..=self.last_device()).enumerate() {
                    results[k] = self.axis_packet(device_id, packet, &mut counted);
                }
                results[axes] = self.computer_packet(packet, &mut counted);
                let results = &results[..axes + 1];
                if results.iter().any(|r| r.is_ok()) {
                    Ok(())
                } else if results.contains(&Err(Drop::Unsupported)) {
                    // A workspace packet on an arm without them: what it is, not "unknown".
                    Err(Drop::Unsupported)
                } else {
                    results[0]
                }
            }
            d if d == device::JAWS || device::device_joint(self.n, d).is_some() => self.axis_packet(d, packet, &mut counted),
            device::COMPUTER => self.computer_packet(packet, &mut counted),
            _ => {
                self.counters.unknown_device += 1;
                Ok(())
            }
        };
        self.counters.sent += sent;
        match outcome {
            Ok(()) => {}
            Err(Drop::UnknownPacket) => self.counters.unknown_packet += 1,
            Err(Drop::BadPayload) => self.counters.bad_payload += 1,
            Err(Drop::NonFinite) => self.counters.non_finite += 1,
            Err(Drop::OutOfLimits) => self.counters.out_of_limits += 1,
            Err(Drop::Ignored) => self.counters.ignored += 1,
            Err(Drop::Unreachable) => self.counters.unreachable += 1,
            Err(Drop::Unsupported) => self.counters.unsupported += 1,
        }
    }
}
