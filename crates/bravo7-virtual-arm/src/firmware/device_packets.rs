//! What an axis device (the jaws or a joint) does with a packet, and the readings it answers with.

use bravo7_reach::{device, mode, packet_id as id, Packet};

use super::noise::{self, gaussian, quantise};
use super::options::Drop;
use super::{identity, Firmware, STATUS_COMMS_CRC_ERROR};
use crate::axis::{ignores_control, Axis};

impl<'m> Firmware<'m> {
    /// The axis of a device this arm has (callers check: 0x01..=`n + 1`).
    pub(super) fn axis_mut(&mut self, device_id: u8) -> &mut Axis {
        match device::device_joint(self.n, device_id) {
            Some(i) => &mut self.joints.axes[i],
            None => &mut self.jaws.axis,
        }
    }

    /// The device's position (rad or m, device zero and sign) and velocity, true values.
    pub(super) fn state(&self, device_id: u8) -> (f64, f64) {
        if device_id == device::JAWS {
            return (self.jaws.x, self.jaws.v);
        }
        let i = device::device_joint(self.n, device_id).expect("a joint device of this arm");
        (self.joints.reading(i, self.sim.q()[i]), self.joints.sign[i] * self.sim.v()[i])
    }

    pub(super) fn axis_packet(&mut self, device_id: u8, packet: &Packet, reply: &mut dyn FnMut(Packet)) -> std::result::Result<(), Drop> {
        // Packet units: mm and mm/s for the jaws, mA for current.
        let scale = if device_id == device::JAWS { 1e-3 } else { 1.0 };
        let data = packet.data();
        match packet.packet_id {
            id::REQUEST => self.answer(device_id, data, reply, Self::axis_reading),
            id::MODE => {
                let [m] = data else { return Err(Drop::BadPayload) };
                if !matches!(
                    *m,
                    mode::STANDBY
                        | mode::DISABLE
                        | mode::POSITION
                        | mode::VELOCITY
                        | mode::CURRENT
                        | mode::INDEXED_RELATIVE_POSITION
                        | mode::POSITION_HOLD
                        | mode::PASSIVE
                ) {
                    return Err(Drop::BadPayload);
                }
                let (x, _) = self.state(device_id);
                self.axis_mut(device_id).set_mode(*m, x);
                self.counters.commands += 1;
                Ok(())
            }
            id::POSITION | id::VELOCITY | id::CURRENT | id::RELATIVE_POSITION | id::INDEXED_POSITION => {
                let value = one_float(data)?;
                let (x, _) = self.state(device_id);
                let axis = self.axis_mut(device_id);
                if ignores_control(axis.mode) {
                    return Err(Drop::Ignored);
                }
                match packet.packet_id {
                    id::VELOCITY => {
                        axis.set_mode(mode::VELOCITY, x);
                        axis.velocity_demand = (value * scale).clamp(axis.velocity_limits[0], axis.velocity_limits[1]);
                    }
                    id::CURRENT => {
                        axis.set_mode(mode::CURRENT, x);
                        axis.current_demand = (value * 1e-3).clamp(axis.current_limits[0], axis.current_limits[1]);
                    }
                    _ => {
                        let target = match packet.packet_id {
                            id::POSITION => value * scale,
                            id::RELATIVE_POSITION => x + value * scale,
                            _ => (if axis.mode == mode::INDEXED_RELATIVE_POSITION { axis.index } else { x }) + value * scale,
                        };
                        let [lo, hi] = axis.position_limits;
                        if !(lo <= target && target <= hi) {
                            return Err(Drop::OutOfLimits);
                        }
                        let new_mode =
                            if packet.packet_id == id::INDEXED_POSITION { mode::INDEXED_RELATIVE_POSITION } else { mode::POSITION };
                        axis.set_mode(new_mode, x);
                        axis.position_demand = target;
                    }
                }
                self.counters.commands += 1;
                Ok(())
            }
            id::POSITION_LIMITS | id::VELOCITY_LIMITS | id::CURRENT_LIMITS => {
                let [max, min] = floats::<2>(data)?;
                let unit = if packet.packet_id == id::CURRENT_LIMITS { 1e-3 } else { scale };
                let limits = [min * unit, max * unit];
                let axis = self.axis_mut(device_id);
                let accepted = match packet.packet_id {
                    id::POSITION_LIMITS => axis.set_position_limits(limits),
                    id::VELOCITY_LIMITS => axis.set_velocity_limits(limits),
                    _ => axis.set_current_limits(limits),
                };
                if !accepted {
                    return Err(Drop::BadPayload);
                }
                self.counters.commands += 1;
                Ok(())
            }
            id::HEARTBEAT_PACKETS => {
                if data.is_empty() || data.len() > 10 {
                    return Err(Drop::BadPayload);
                }
                let t = self.sim.time();
                let axis = self.axis_mut(device_id);
                axis.heartbeat_ids = [0; 10];
                axis.heartbeat_ids[..data.len()].copy_from_slice(data);
                axis.next_heartbeat = t;
                self.counters.commands += 1;
                Ok(())
            }
            id::HEARTBEAT_FREQUENCY => {
                let [hz] = data else { return Err(Drop::BadPayload) };
                let t = self.sim.time();
                let axis = self.axis_mut(device_id);
                axis.heartbeat_hz = *hz;
                axis.next_heartbeat = t;
                self.counters.commands += 1;
                Ok(())
            }
            id::SAVE => {
                if data != [0] {
                    return Err(Drop::BadPayload);
                }
                self.counters.commands += 1;
                Ok(())
            }
            _ => Err(Drop::UnknownPacket),
        }
    }

    /// Answers a REQUEST's ids with `reading`; an id the device cannot send is counted (once).
    pub(super) fn answer(
        &mut self,
        device_id: u8,
        ids: &[u8],
        reply: &mut dyn FnMut(Packet),
        reading: fn(&mut Self, u8, u8) -> Option<Packet>,
    ) -> std::result::Result<(), Drop> {
        if ids.is_empty() || ids.len() > 10 {
            return Err(Drop::BadPayload);
        }
        let mut unknown = false;
        for &packet in ids {
            match reading(self, device_id, packet) {
                Some(p) => reply(p),
                None => unknown = true,
            }
        }
        if unknown {
            Err(Drop::UnknownPacket)
        } else {
            Ok(())
        }
    }

    /// The packet an axis device sends for `packet` (a reading), or None if it has none.
    pub(super) fn axis_reading(&mut self, device_id: u8, packet: u8) -> Option<Packet> {
        let jaws = device_id == device::JAWS;
        let axis = self.axis(device_id)?.clone();
        let (x, v) = self.state(device_id);
        let noise = self.noise;
        let float = |value: f64| Packet::from_floats(device_id, packet, &[value as f32]).ok();
        let (unit, rate_unit) = if jaws { (1e3, 1e3) } else { (1.0, 1.0) };
        match packet {
            id::MODE => Packet::new(device_id, packet, &[axis.mode]).ok(),
            id::POSITION | id::INDEXED_POSITION | id::VELOCITY | id::CURRENT | id::TORQUE => {
                let value = match packet {
                    id::POSITION | id::INDEXED_POSITION => {
                        let base = if packet == id::INDEXED_POSITION { axis.index } else { 0.0 };
                        let x = if noise {
                            let (quantum, sigma) =
                                if jaws { (noise::JAW_QUANTUM, 0.0) } else { (noise::POSITION_QUANTUM, noise::POSITION_SIGMA) };
                            quantise(x + sigma * gaussian(&mut self.rng), quantum)
                        } else {
                            x
                        };
                        (x - base) * unit
                    }
                    id::VELOCITY => {
                        let sigma = if jaws { noise::VELOCITY_SIGMA * 1e-3 } else { noise::VELOCITY_SIGMA };
                        (if noise { v + sigma * gaussian(&mut self.rng) } else { v }) * rate_unit
                    }
                    id::CURRENT => {
                        let i = axis.current();
                        1e3 * if noise { quantise(i + noise::CURRENT_SIGMA * gaussian(&mut self.rng), noise::CURRENT_QUANTUM) } else { i }
                    }
                    _ => axis.effort,
                };
                float(value)
            }
            id::POSITION_LIMITS | id::VELOCITY_LIMITS | id::CURRENT_LIMITS => {
                let (range, u) = match packet {
                    id::POSITION_LIMITS => (axis.position_limits, unit),
                    id::VELOCITY_LIMITS => (axis.velocity_limits, rate_unit),
                    _ => (axis.current_limits, 1e3),
                };
                Packet::from_floats(device_id, packet, &[(range[1] * u) as f32, (range[0] * u) as f32]).ok()
            }
            id::HEARTBEAT_PACKETS => Packet::new(device_id, packet, &axis.heartbeat_ids).ok(),
            id::HEARTBEAT_FREQUENCY => Packet::new(device_id, packet, &[axis.heartbeat_hz]).ok(),
            id::HARDWARE_STATUS => {
                let a = if self.crc_flag { STATUS_COMMS_CRC_ERROR } else { 0 };
                Packet::new(device_id, packet, &[a, 0, 0, 0]).ok()
            }
            _ => self.identity_reading(device_id, packet),
        }
    }

    /// SERIAL_NUMBER, MODEL_NUMBER, SOFTWARE_VERSION and the housekeeping readings, which every
    /// device sends.
    pub(super) fn identity_reading(&mut self, device_id: u8, packet: u8) -> Option<Packet> {
        let jitter = if self.noise { 0.05 * gaussian(&mut self.rng) as f32 } else { 0.0 };
        let value = match packet {
            id::SOFTWARE_VERSION => return Packet::new(device_id, packet, &identity::SOFTWARE_VERSION).ok(),
            id::SERIAL_NUMBER => identity::SERIAL_NUMBER,
            id::MODEL_NUMBER => identity::MODEL_NUMBER,
            id::TEMPERATURE => identity::TEMPERATURE + jitter,
            id::VOLTAGE => identity::VOLTAGE + jitter,
            id::HUMIDITY => identity::HUMIDITY,
            id::PRESSURE => identity::PRESSURE,
            _ => return None,
        };
        Packet::from_floats(device_id, packet, &[value]).ok()
    }
}

pub(super) fn floats<const N: usize>(data: &[u8]) -> std::result::Result<[f64; N], Drop> {
    if data.len() != 4 * N {
        return Err(Drop::BadPayload);
    }
    let mut out = [0.0; N];
    for (o, chunk) in out.iter_mut().zip(data.chunks_exact(4)) {
        let v = f32::from_le_bytes([chunk[0], chunk[1], chunk[2], chunk[3]]);
        if !v.is_finite() {
            return Err(Drop::NonFinite);
        }
        *o = v as f64;
    }
    Ok(out)
}

pub(super) fn one_float(data: &[u8]) -> std::result::Result<f64, Drop> {
    floats::<1>(data).map(|[v]| v)
}
