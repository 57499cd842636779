//! The base computer (device 0x0E): its modes and kinematic demands (a pose solved by IK, a
//! Cartesian velocity), and its readings; the workspace packets go to `workspace`.

use bravo7_core::ik::{self, IkOptions};
use bravo7_core::kinematics::forward_kinematics;
use bravo7_reach::kinematic::{end_pos_to_pose, pose_to_end_pos};
use bravo7_reach::{device, mode, packet_id as id, Packet};
use nalgebra::Vector6;

use super::device_packets::floats;
use super::options::Drop;
use super::workspace::is_workspace_packet;
use super::Firmware;
use crate::axis::ignores_control;

impl<'m> Firmware<'m> {
    /// The base computer: kinematic modes and packets.
    pub(super) fn computer_packet(&mut self, packet: &Packet, reply: &mut dyn FnMut(Packet)) -> std::result::Result<(), Drop> {
        let data = packet.data();
        match packet.packet_id {
            id::REQUEST => {
                let answered = self.answer(device::COMPUTER, data, reply, Self::computer_reading);
                // A workspace id asked of an arm without workspace restrictions is unsupported.
                if answered == Err(Drop::UnknownPacket) && !self.supports_workspace() && data.iter().any(|&p| is_workspace_packet(p)) {
                    Err(Drop::Unsupported)
                } else {
                    answered
                }
            }
            p if is_workspace_packet(p) => self.workspace_packet(packet),
            id::MODE => {
                let [m] = data else { return Err(Drop::BadPayload) };
                let joint_mode = match *m {
                    mode::KINEMATIC_POSITION | mode::KINEMATIC_VELOCITY | mode::KINEMATIC_VELOCITY_END_EFFECTOR => *m,
                    mode::STANDBY | mode::DISABLE | mode::POSITION_HOLD | mode::PASSIVE => *m,
                    _ => return Err(Drop::BadPayload),
                };
                self.set_joint_modes(joint_mode);
                if matches!(joint_mode, mode::KINEMATIC_VELOCITY | mode::KINEMATIC_VELOCITY_END_EFFECTOR) {
                    self.joints.twist = Vector6::zeros();
                    self.joints.local = joint_mode == mode::KINEMATIC_VELOCITY_END_EFFECTOR;
                }
                self.computer_mode = *m;
                self.counters.commands += 1;
                Ok(())
            }
            id::KM_END_POS => {
                let end_pos = floats::<6>(data)?;
                if self.joints.axes.iter().any(|a| ignores_control(a.mode)) {
                    return Err(Drop::Ignored);
                }
                let target = end_pos_to_pose(&end_pos);
                let options = IkOptions { max_restarts: 4, candidates: 1, ..IkOptions::default() };
                let report =
                    ik::solve(self.model, &mut self.ik, &target, self.sim.q(), &mut self.ik_q, &options).map_err(|_| Drop::Unreachable)?;
                let within = self.model.joints().iter().zip(&self.ik_q).all(|(j, q)| j.limits.lower <= *q && *q <= j.limits.upper);
                if !report.converged || !within {
                    return Err(Drop::Unreachable);
                }
                self.set_joint_modes(mode::KINEMATIC_POSITION);
                for i in 0..self.n {
                    let demand = self.joints.reading(i, self.ik_q[i]);
                    self.joints.axes[i].position_demand = demand;
                }
                self.computer_mode = mode::KINEMATIC_POSITION;
                self.counters.commands += 1;
                Ok(())
            }
            id::KM_END_VEL | id::KM_END_VEL_LOCAL => {
                // [x, y, z] mm/s, then the rotation rates in the order [rz, ry, rx], rad/s.
                let [x, y, z, rz, ry, rx] = floats::<6>(data)?;
                if self.joints.axes.iter().any(|a| ignores_control(a.mode)) {
                    return Err(Drop::Ignored);
                }
                let local = packet.packet_id == id::KM_END_VEL_LOCAL;
                let m = if local { mode::KINEMATIC_VELOCITY_END_EFFECTOR } else { mode::KINEMATIC_VELOCITY };
                self.set_joint_modes(m);
                self.computer_mode = m;
                self.joints.twist = Vector6::new(x * 1e-3, y * 1e-3, z * 1e-3, rx, ry, rz);
                self.joints.local = local;
                self.counters.commands += 1;
                Ok(())
            }
            _ => Err(Drop::UnknownPacket),
        }
    }

    pub(super) fn set_joint_modes(&mut self, m: u8) {
        for i in 0..self.n {
            let x = self.joints.reading(i, self.sim.q()[i]);
            self.joints.axes[i].set_mode(m, x);
        }
    }

    pub(super) fn computer_reading(&mut self, device_id: u8, packet: u8) -> Option<Packet> {
        match packet {
            id::MODE => Packet::new(device_id, packet, &[self.computer_mode]).ok(),
            id::KM_END_POS => {
                let pose = *forward_kinematics(self.model, &mut self.kinematics, self.sim.q()).ok()?;
                let [x, y, z, yaw, pitch, roll] = pose_to_end_pos(&pose);
                Packet::from_floats(device_id, packet, &[x as f32, y as f32, z as f32, yaw as f32, pitch as f32, roll as f32]).ok()
            }
            p if is_workspace_packet(p) => self.workspace_reading(device_id, p),
            _ => self.identity_reading(device_id, packet),
        }
    }
}
