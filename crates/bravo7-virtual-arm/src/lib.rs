//! # bravo7-virtual-arm
//!
//! A virtual Reach arm (the Bravo 7, and any arm of 1 to 6 joints with an encoder map and an
//! actuator table: the Bravo 5, the Alpha 5): bravo7's dynamics (in air or water) behind the Reach
//! serial protocol, so that client code — ours, or a third party's such as pybravo — is tested
//! without the arm.
//!
//! - [`axis`]: one axis device's mode, demands, limits and servo loop (device units, SI).
//! - [`firmware`]: the `n + 1` axis devices, the base computer and the physics; packets in, packets
//!   out, one 1 ms period at a time. No I/O: testable without a socket.
//! - [`server`]: the firmware on the wall clock, over UDP and a serial line (or a pseudo-terminal).
//! - [`state`]: the state file that keeps the obstacles across a restart.
//!
//! The protocol's codec and ids are `bravo7_reach`. Everything the firmware does that the
//! documents do not say (gains, the jaws' model, noise, standby) is written in docs/virtual-arm.md.
#![deny(missing_docs)]
#![forbid(unsafe_code)]
// `!(x <= y)` is how this crate rejects NaN along with out-of-order values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod axis;
pub mod firmware;
pub mod server;
pub mod state;

pub use firmware::{Counters, Firmware, FirmwareOptions, JawModel, PERIOD};
pub use server::{Serial, ServerOptions, Status, Trace, VirtualArm};
