//! What a caller sets on a virtual arm, and what the firmware counts of its traffic.

use bravo7_core::sim::Integrator;

use super::JawModel;

/// Options of a virtual arm.
#[derive(Debug, Clone, PartialEq)]
pub struct FirmwareOptions {
    /// Noise and quantisation on readings (default true).
    pub noise: bool,
    /// Seed of the noise.
    pub seed: u64,
    /// The physics integrator (default None: the model's, [`Integrator::for_model`] — implicit Euler
    /// for a model with joint friction, RK4 otherwise).
    pub integrator: Option<Integrator>,
    /// Start posture, model `q` (default: each joint at 0, moved 0.1 rad inside its limits).
    pub start: Option<Vec<f64>>,
    /// The jaws.
    pub jaws: JawModel,
    /// Joint torque per motor current, N·m/A, one per joint, base to wrist (default None: the
    /// model's actuators, [`bravo7_core::model::Model::torque_per_amp`]; a model without them,
    /// e.g. from a URDF, needs one here).
    pub torque_per_amp: Option<Vec<f64>>,
}

impl Default for FirmwareOptions {
    fn default() -> Self {
        FirmwareOptions { noise: true, seed: 0, integrator: None, start: None, jaws: JawModel::default(), torque_per_amp: None }
    }
}

/// What happened to incoming traffic.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counters {
    /// Valid packets received.
    pub packets: u64,
    /// Packets sent (replies, heartbeats, status).
    pub sent: u64,
    /// Commands applied.
    pub commands: u64,
    /// Frames dropped for a CRC mismatch.
    pub crc_errors: u64,
    /// Frames dropped for broken COBS.
    pub cobs_errors: u64,
    /// Frames dropped for their size or length field (or longer than a packet can be).
    pub malformed: u64,
    /// Packets for a device the arm does not have.
    pub unknown_device: u64,
    /// Packet ids the addressed device neither takes nor sends.
    pub unknown_packet: u64,
    /// Payloads of the wrong size or an unsupported value (e.g. a mode).
    pub bad_payload: u64,
    /// Payloads with NaN or infinite floats.
    pub non_finite: u64,
    /// Position demands outside the position limits (ignored, as the document says).
    pub out_of_limits: u64,
    /// Control packets in disable or passive mode (ignored).
    pub ignored: u64,
    /// Kinematic position targets the inverse kinematics could not reach within the limits.
    pub unreachable: u64,
    /// Packets of a feature this arm does not have (workspace restrictions on an arm of fewer
    /// than five joints).
    pub unsupported: u64,
}

impl Counters {
    /// Every packet or frame dropped for what it was.
    pub fn dropped(&self) -> u64 {
        self.crc_errors
            + self.cobs_errors
            + self.malformed
            + self.unknown_device
            + self.unknown_packet
            + self.bad_payload
            + self.non_finite
            + self.out_of_limits
            + self.ignored
            + self.unreachable
            + self.unsupported
    }
}

/// Why a packet was not acted on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Drop {
    UnknownPacket,
    BadPayload,
    NonFinite,
    OutOfLimits,
    Ignored,
    Unreachable,
    Unsupported,
}
