//! Joint-torque controllers: the [`Controller`] trait and the built-in laws.
//!
//! The built-in laws compute with the model they are given at each call: the plant's own (the model
//! passed to the simulation, with its medium, payload and friction) — perfect model knowledge — or,
//! wrapped in [`WithModel`], a model of their own (a payload the controller does not know about,
//! air instead of water, no friction, ...).
//! Errors `e = q_r − q` of continuous joints are wrapped to [−π, π).

use crate::data::Data;
use crate::dynamics::{gravity_torque, rnea};
use crate::error::{bad_argument, check_vector, Result};
use crate::model::Model;

use super::trajectory::Reference;

/// Anything that gives joint torques from time and state. Called once per control period.
pub trait Controller {
    /// Writes the commanded torques `tau` (dof, N·m or N) at time `t` (s) for positions `q` and
    /// velocities `v`. `data` is free for dynamics calls.
    fn torque(&mut self, model: &Model, data: &mut Data, t: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<()>;
}

/// The built-in control laws. Gains are per joint (diagonal matrices).
#[derive(Debug, Clone, PartialEq)]
pub enum ControlLaw {
    /// `τ = τ₀`, open loop.
    Constant {
        /// The torque, dof.
        torque: Vec<f64>,
    },
    /// `τ = g(q) + Kp e + Kd ė`: PD with gravity compensation (`g` holds buoyancy in a fluid).
    PdGravity {
        /// Proportional gains, N·m/rad.
        kp: Vec<f64>,
        /// Derivative gains, N·m·s/rad.
        kd: Vec<f64>,
    },
    /// `τ = M(q) (q̈_r + Kp e + Kd ė) + h(q, q̇)`, computed by one RNEA call: the error obeys
    /// `ë + Kd ė + Kp e = 0` joint by joint when the model is exact.
    ComputedTorque {
        /// Proportional gains, 1/s².
        kp: Vec<f64>,
        /// Derivative gains, 1/s.
        kd: Vec<f64>,
    },
    /// `τ = M(q) q̈_r + h(q, q̇) + K e + D ė`: joint-space impedance that keeps the arm's own inertia
    /// (no force sensing needed); the error obeys `M ë + D ė + K e = −τ_ext` (an external joint
    /// torque pushes `q` away from `q_r` against the stiffness).
    Impedance {
        /// Stiffness, N·m/rad.
        stiffness: Vec<f64>,
        /// Damping, N·m·s/rad.
        damping: Vec<f64>,
    },
}

/// A built-in law following a [`Reference`], with its buffers (no allocation per call).
#[derive(Debug, Clone)]
pub struct JointController {
    law: ControlLaw,
    reference: Reference,
    q_r: Vec<f64>,
    v_r: Vec<f64>,
    a_r: Vec<f64>,
    command: Vec<f64>,
}

impl JointController {
    /// Checks the gains (dof values, finite, ≥ 0) and the reference's size against `model`.
    pub fn new(model: &Model, law: ControlLaw, reference: Reference) -> Result<Self> {
        let n = model.dof();
        let gains: [(&'static str, &[f64]); 2] = match &law {
            ControlLaw::Constant { torque } => [("torque", torque), ("torque", torque)],
            ControlLaw::PdGravity { kp, kd } | ControlLaw::ComputedTorque { kp, kd } => [("kp", kp), ("kd", kd)],
            ControlLaw::Impedance { stiffness, damping } => [("stiffness", stiffness), ("damping", damping)],
        };
        for (what, g) in gains {
            check_vector(what, g, n)?;
            if what != "torque" && g.iter().any(|x| *x < 0.0) {
                return Err(bad_argument(what, format!("expected gains ≥ 0, got {g:?}")));
            }
        }
        if reference.dof() != n {
            return Err(bad_argument("reference", format!("expected {n} joints, got {}", reference.dof())));
        }
        Ok(JointController { law, reference, q_r: vec![0.0; n], v_r: vec![0.0; n], a_r: vec![0.0; n], command: vec![0.0; n] })
    }

    /// An open-loop constant torque.
    pub fn constant(model: &Model, torque: Vec<f64>) -> Result<Self> {
        let hold = Reference::Hold(vec![0.0; model.dof()]);
        JointController::new(model, ControlLaw::Constant { torque }, hold)
    }

    /// The law.
    pub fn law(&self) -> &ControlLaw {
        &self.law
    }

    /// The reference.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }
}

/// `q_r − q`, wrapped to [−π, π) for continuous joints.
fn position_error(model: &Model, q_r: f64, q: f64, joint: usize) -> f64 {
    let e = q_r - q;
    if model.joints()[joint].continuous {
        let tau = std::f64::consts::TAU;
        e - tau * ((e + std::f64::consts::PI) / tau).floor()
    } else {
        e
    }
}

impl Controller for JointController {
    fn torque(&mut self, model: &Model, data: &mut Data, t: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<()> {
        let n = model.dof();
        if let ControlLaw::Constant { torque } = &self.law {
            tau.copy_from_slice(torque);
            return Ok(());
        }
        self.reference.sample(t, &mut self.q_r, &mut self.v_r, &mut self.a_r);
        match &self.law {
            ControlLaw::Constant { .. } => unreachable!("handled above"),
            ControlLaw::PdGravity { kp, kd } => {
                let g = gravity_torque(model, data, q)?;
                for i in 0..n {
                    tau[i] = g[i] + kp[i] * position_error(model, self.q_r[i], q[i], i) + kd[i] * (self.v_r[i] - v[i]);
                }
            }
            ControlLaw::ComputedTorque { kp, kd } => {
                for i in 0..n {
                    self.command[i] = self.a_r[i] + kp[i] * position_error(model, self.q_r[i], q[i], i) + kd[i] * (self.v_r[i] - v[i]);
                }
                tau.copy_from_slice(rnea(model, data, q, v, &self.command)?.as_slice());
            }
            ControlLaw::Impedance { stiffness, damping } => {
                let ff = rnea(model, data, q, v, &self.a_r)?;
                for i in 0..n {
                    tau[i] = ff[i] + stiffness[i] * position_error(model, self.q_r[i], q[i], i) + damping[i] * (self.v_r[i] - v[i]);
                }
            }
        }
        Ok(())
    }
}

/// A controller that computes on its own model instead of the plant's: model mismatch, as in
/// practice (a payload the controller does not know about, a nominal model without buoyancy, ...).
#[derive(Debug, Clone)]
pub struct WithModel<C> {
    model: Model,
    data: Data,
    inner: C,
}

impl<C: Controller> WithModel<C> {
    /// `inner` computing with `model` (same number of joints as the plant it will drive).
    pub fn new(model: Model, inner: C) -> Self {
        let data = Data::new(&model);
        WithModel { model, data, inner }
    }

    /// `inner` computing with `model`, to drive `plant`: an error unless both have the same joints.
    pub fn for_plant(plant: &Model, model: Model, inner: C) -> Result<Self> {
        if model.dof() != plant.dof() {
            return Err(bad_argument("controller's model", format!("expected {} joints (the plant's), got {}", plant.dof(), model.dof())));
        }
        Ok(WithModel::new(model, inner))
    }

    /// The controller's model.
    pub fn model(&self) -> &Model {
        &self.model
    }
}

impl<C: Controller> Controller for WithModel<C> {
    fn torque(&mut self, plant: &Model, _data: &mut Data, t: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<()> {
        if plant.dof() != self.model.dof() {
            return Err(bad_argument("controller model", format!("has {} joints, the plant {}", self.model.dof(), plant.dof())));
        }
        self.inner.torque(&self.model, &mut self.data, t, q, v, tau)
    }
}
