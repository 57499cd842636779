//! # bravo7-reach
//!
//! The Reach serial protocol (Reach System communication protocol v1.12.5) as bravo7 speaks it: the
//! packet codec ([`Packet`], [`FrameReader`], [`crc8`]; COBS framing, CRC-8, no allocation) and the
//! protocol's ids ([`packet_id`], [`mode`], [`device`]), and the pose of the kinematic position
//! packet ([`kinematic`]). It knows nothing of kinematics or dynamics:
//! the virtual arm (`bravo7-virtual-arm`) and the Python binding use it; the core (`bravo7-core`)
//! does not. What a current means as a torque is the model's (its actuators), not the protocol's.
//!
//! ```
//! use bravo7_reach::{packet_id, device, Packet, MAX_FRAME};
//! let packet = Packet::from_floats(device::WRIST_ROTATE, packet_id::POSITION, &[1.5]).unwrap();
//! let mut frame = [0u8; MAX_FRAME];
//! let n = packet.encode(&mut frame);
//! assert_eq!(Packet::decode(&frame[..n]).unwrap(), packet);
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]

mod codec;
mod ids;
pub mod kinematic;

pub use codec::{crc8, FrameError, FrameReader, Packet, CRC8_REACH, MAX_DATA, MAX_FRAME, MAX_LENGTH};
pub use ids::{device, mode, packet_id};
