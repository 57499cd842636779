#![doc = include_str!("../README.md")]
//!
//! ---
//! The `bravo7` crate re-exports [`bravo7_core`]: see its documentation for the architecture.
pub use bravo7_core::*;
