//! # bravo7-core
//!
//! Kinematics and dynamics of serial manipulators — first of all the Reach Bravo 7 underwater arm
//! and its family — in pure Rust on nalgebra, with no heap allocation in any hot call.
//!
//! ## Architecture (floors that only import downward: `scripts/check_layers.py`)
//! - [`error`], [`math`], [`random`]: errors, small linear algebra, the seeded generator.
//! - [`collision`]: collision shapes and the signed distance between any two (closed forms,
//!   GJK, EPA), with witness points and normal.
//! - [`model`]: the immutable [`Model`] (joints, placements, bodies, limits, actuators,
//!   environment), built from DH tables ([`model::dh`]), URDF ([`model::urdf`]) or the shipped
//!   presets ([`model::presets`]); URDF and MJCF export.
//! - [`spatial`]: spatial (6-D) motion and force algebra, `[linear; angular]`.
//! - [`Data`] ([`data`]) and [`batch`]: the workspace of one model, sized once and reused by every
//!   call; batch drivers over many states.
//! - [`kinematics`] and [`jacobian`]: forward kinematics, Jacobians and `J̇ q̇`.
//! - [`dynamics`]: RNEA, CRBA, ABA, gravity, Coriolis, energy, in air or under water (buoyancy,
//!   drag, added mass, currents) with joint friction and armature; the regressor.
//! - [`clearance`]: the signed distances of the arm's checked collision pairs at a configuration,
//!   the closest pair and a pair's distance Jacobian.
//! - [`ik`]: inverse kinematics (damped least squares with joint limits and restarts).
//! - [`sim`]: integrators, controllers, trajectories, the simulation loop.
//!
//! The Reach serial protocol is not here: it is the crate `bravo7-reach`, used by the virtual arm
//! and the Python binding.
//!
//! ## Conventions (kept everywhere)
//! - SI units: m, kg, s, rad, N, N·m. Documents' mm, kg·mm² and litres are converted once, in the
//!   presets.
//! - Poses are `world ← frame` transforms ([`nalgebra::IsometryMatrix3`]); as arrays, row-major 4 × 4
//!   homogeneous matrices.
//! - Spatial vectors and Jacobian rows are `[linear; angular]`.
//! - Joint variables are the describing document's variables: `θ = q + offset` for DH rows.
//! - Frame order of "all frames" results: frame {0} (base), link frames {1}..{dof}, tool.
//!
//! ```
//! use bravo7_core::{kinematics, model::presets, Data};
//! let model = presets::thesis().unwrap();
//! let mut data = Data::new(&model);
//! let q = [0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0];
//! let tool = kinematics::forward_kinematics(&model, &mut data, &q).unwrap();
//! // The thesis's Appendix G target: (0.2468, 0, 0.7061) m.
//! assert!((tool.translation.vector - nalgebra::Vector3::new(0.2468, 0.0, 0.7061)).norm() < 1e-12);
//! ```
#![deny(missing_docs)]
#![forbid(unsafe_code)]
// `!(x < limit)` is how this crate rejects NaN along with out-of-range values.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// The recursive algorithms index several per-joint arrays by the joint number, as the literature does.
#![allow(clippy::needless_range_loop)]

pub mod batch;
pub mod clearance;
pub mod collision;
pub mod data;
pub mod dynamics;
pub mod error;
pub mod ik;
pub mod jacobian;
pub mod kinematics;
pub(crate) mod lanes;
pub mod math;
pub mod model;
pub mod optimize;
pub mod random;
pub mod sim;
pub mod spatial;

pub use data::Data;
pub use error::{Error, Result};
pub use jacobian::JacobianFrame;
pub use model::{Frame, Model};
