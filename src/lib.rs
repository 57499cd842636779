//! `bravo7`: the Rust entry point of the bravo7 toolkit. It re-exports [`bravo7_core`]; see its
//! documentation for the architecture and conventions.
pub use bravo7_core::*;
