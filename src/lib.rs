#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]
//!
//! ---
//! The `bravo7` crate re-exports [`bravo7_core`]: see its documentation for the architecture.
pub use bravo7_core::*;
