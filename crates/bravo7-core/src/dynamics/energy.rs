//! Kinetic and potential energy of a state, for energy-based validation.

use nalgebra::Vector6;

use super::fluid::added_times;
use super::world::{check, setup, BodyInertia};
use crate::data::Data;
use crate::error::Result;
use crate::model::Model;

/// Kinetic and potential energy, J.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Energy {
    /// `½ q̇ᵀ M(q) q̇`: the bodies, their added mass (on the velocity relative to the current) and the
    /// armature.
    pub kinetic: f64,
    /// Gravity and buoyancy: `Σ (−mᵢ g·cᵢ + ρVᵢ g·bᵢ)` with world COMs `cᵢ` and centres of buoyancy `bᵢ`.
    pub potential: f64,
}

impl Energy {
    /// Kinetic plus potential, J.
    pub fn total(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// The energy of state `(q, v)`. No allocation.
pub fn energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> Result<Energy> {
    check(model, "qd", v)?;
    setup(model, data, q, BodyInertia::Rigid)?;
    let dyn_ = model.dynamics();
    let (g, c) = (dyn_.gravity, dyn_.current);
    let current = Vector6::new(c.x, c.y, c.z, 0.0, 0.0, 0.0);
    let (mut kinetic, mut potential) = (0.0, 0.0);
    let mut vel = Vector6::zeros();
    for i in 0..model.dof() {
        vel += data.dyn_.s[i] * v[i];
        let dd = &data.dyn_;
        let jd = &dyn_.joints[i];
        kinetic += 0.5 * (vel.dot(&dd.inertia[i].mul(&vel)) + jd.armature * v[i] * v[i]);
        potential -= g.dot(&dd.inertia[i].h);
        if dyn_.water {
            let vr = vel - current;
            kinetic += 0.5 * vr.dot(&added_times(model, data, i, &vr));
            potential += g.dot(&dd.buoyancy_moment[i]);
        }
    }
    crate::error::check_result("energy", "q, qd", &[kinetic, potential])?;
    Ok(Energy { kinetic, potential })
}
