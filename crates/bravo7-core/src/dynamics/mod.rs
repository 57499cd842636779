//! Rigid-body dynamics in air and under water: RNEA, CRBA, Coriolis, gravity, ABA, energy, and the
//! regressor that writes them as linear in the parameters (one algorithm per file; the water's
//! forces in `fluid`, the shared world-frame setup in `world`).
//!
//! The algorithms run in world coordinates (see [`crate::spatial`]) on the joint frames computed by
//! forward kinematics — the mass matrix and RNEA in the joint frames along the DH-reduced
//! placements (`placements.rs`) — and never allocate. Besides the rigid bodies they include what the model's
//! [`crate::model::Environment`] describes: buoyancy, drag and added mass in a fluid, a payload at the tool,
//! joint friction and armature.
//!
//! Equation of motion, with `M` including added mass and armature:
//! `M(q) q̈ + C(q, q̇) q̇ + g(q) + τ_drag(q, q̇) + τ_friction(q̇) = τ + Σ Jᵢᵀ f_ext,i`,
//! where `g` holds gravity and buoyancy (it is the torque that holds the arm still),
//! [`nonlinear_effects`] is everything but `M q̈`, and `C` is the Coriolis matrix of the conservative
//! part (no current, no drag, no friction), with `Ṁ − 2C` skew-symmetric.

mod aba;
pub(crate) mod crba;
pub(crate) mod derivatives;
mod energy;
mod fluid;
mod gravity;
mod placements;
pub mod regressor;
mod rnea;
#[cfg(test)]
pub(crate) mod test_chains;
mod world;

pub use aba::{aba, aba_with_wrenches};
pub use crba::{coriolis_matrix, mass_matrix};
pub use derivatives::{
    aba_derivatives, aba_derivatives_with_wrenches, gravity_derivatives, minverse, rnea_derivatives, rnea_derivatives_with_wrenches,
    AbaDerivatives, RneaDerivatives,
};
pub use energy::{energy, Energy};
pub use gravity::gravity_torque;
pub use regressor::{parameter_count, parameter_layout, parameters, regressor, regressor_row_major, with_parameters};
pub use rnea::{nonlinear_effects, rnea, rnea_with_wrenches};

use crate::data::Data;
use crate::model::derived::JointDynamics;
use crate::spatial::RigidInertia;

/// Runs `f` with the workspace's zero vector (`dof` long) lent out beside the workspace: the
/// velocities or accelerations of the calls evaluated at rest. Taking an empty `DVector` allocates
/// nothing.
#[inline]
pub(crate) fn with_zeros<T>(data: &mut Data, f: impl FnOnce(&mut Data, &[f64]) -> T) -> T {
    let zeros = std::mem::take(&mut data.dyn_.zeros);
    let result = f(data, zeros.as_slice());
    data.dyn_.zeros = zeros;
    result
}

/// The rigid inertia of everything a joint carries, in its joint frame.
#[inline(always)]
pub(crate) fn rigid_inertia(joint: &JointDynamics) -> RigidInertia {
    RigidInertia { mass: joint.rigid_mass, h: joint.rigid_h, i_o: joint.rigid_i }
}

/// The rigid inertia plus the rigid (rod) part of the added mass of everything a joint carries, in
/// its joint frame (see `JointDynamics::inertial_mass`).
#[inline(always)]
pub(crate) fn inertial_inertia(joint: &JointDynamics) -> RigidInertia {
    RigidInertia { mass: joint.inertial_mass, h: joint.inertial_h, i_o: joint.inertial_i }
}
