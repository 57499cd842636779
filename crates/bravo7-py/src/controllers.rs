//! The built-in controller classes (``ConstantTorque``, ``PDGravity``, ``ComputedTorque``,
//! ``JointImpedance``): their gains and reference, turned into the core's controllers when a
//! simulation starts.

use bravo7_core::model::Model;
use bravo7_core::sim::{ControlLaw, JointController, Reference};
use pyo3::prelude::*;
use pyo3::PyClassInitializer;

use crate::convert::{any_vector, finite};
use crate::errors::core;

/// Gains: one value for every joint, or one per joint.
fn gains(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    let v = match obj.extract::<f64>() {
        Ok(x) => vec![x],
        Err(_) => any_vector(obj, what)?,
    };
    finite(&v, what)?;
    Ok(v)
}

/// What a built-in controller holds until a simulation gives it a model.
#[derive(Clone)]
enum Law {
    Constant(Vec<f64>),
    Pd(Vec<f64>, Vec<f64>, Reference),
    Computed(Vec<f64>, Vec<f64>, Reference),
    Impedance(Vec<f64>, Vec<f64>, Reference),
}

/// A built-in controller (``ConstantTorque``, ``PDGravity``, ``ComputedTorque``, ``JointImpedance``);
/// its law runs in Rust inside ``Robot.simulate``.
#[pyclass(module = "bravo7._bravo7", frozen, subclass)]
pub struct BuiltinController {
    law: Law,
    /// The robot whose model the law computes with, when not the plant's own.
    model: Option<Py<crate::robot::Robot>>,
}

impl BuiltinController {
    fn with(law: Law, model: Option<Bound<'_, crate::robot::Robot>>) -> Self {
        BuiltinController { law, model: model.map(Bound::unbind) }
    }

    /// The model the law computes with: its own robot's (read now), or `None` for the plant's.
    pub(crate) fn own_model(&self, py: Python<'_>) -> Option<std::sync::Arc<Model>> {
        self.model.as_ref().map(|r| r.bind(py).get().model())
    }

    /// The core controller for `model` (gains broadcast from one value; sizes checked by name).
    pub(crate) fn build(&self, model: &Model) -> PyResult<JointController> {
        let n = model.dof();
        let widen = |g: &Vec<f64>| if g.len() == 1 { vec![g[0]; n] } else { g.clone() };
        let (law, reference) = match &self.law {
            Law::Constant(t) => return JointController::constant(model, widen(t)).map_err(core),
            Law::Pd(kp, kd, r) => (ControlLaw::PdGravity { kp: widen(kp), kd: widen(kd) }, r.clone()),
            Law::Computed(kp, kd, r) => (ControlLaw::ComputedTorque { kp: widen(kp), kd: widen(kd) }, r.clone()),
            Law::Impedance(k, d, r) => (ControlLaw::Impedance { stiffness: widen(k), damping: widen(d) }, r.clone()),
        };
        JointController::new(model, law, reference).map_err(core)
    }
}

#[pymethods]
impl BuiltinController {
    fn __repr__(&self) -> String {
        match &self.law {
            Law::Constant(t) => format!("ConstantTorque(torque={t:?})"),
            Law::Pd(kp, kd, _) => format!("PDGravity(kp={kp:?}, kd={kd:?})"),
            Law::Computed(kp, kd, _) => format!("ComputedTorque(kp={kp:?}, kd={kd:?})"),
            Law::Impedance(k, d, _) => format!("JointImpedance(stiffness={k:?}, damping={d:?})"),
        }
    }
}

/// Open loop: ``τ = torque`` (N·m, one value or ``(dof,)``).
#[pyclass(module = "bravo7._bravo7", frozen, extends = BuiltinController)]
pub struct ConstantTorque;

#[pymethods]
impl ConstantTorque {
    #[new]
    fn new(torque: &Bound<'_, PyAny>) -> PyResult<PyClassInitializer<Self>> {
        Ok(PyClassInitializer::from(BuiltinController::with(Law::Constant(gains(torque, "torque")?), None)).add_subclass(ConstantTorque))
    }
}

/// PD with gravity (and, in a fluid, buoyancy) compensation: ``τ = g(q) + kp e + kd ė`` with
/// ``e = q_r − q``; ``kp`` N·m/rad, ``kd`` N·m·s/rad (one value or ``(dof,)``). ``model``: a ``Robot``
/// whose model the law computes with (read when the simulation starts) instead of the plant's own —
/// model mismatch, e.g. a payload the controller does not know about. The same for every law below.
#[pyclass(module = "bravo7._bravo7", frozen, extends = BuiltinController)]
pub struct PDGravity;

#[pymethods]
impl PDGravity {
    #[new]
    #[pyo3(signature = (kp, kd, reference, *, model=None))]
    fn new(
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        model: Option<Bound<'_, crate::robot::Robot>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let law = Law::Pd(gains(kp, "kp")?, gains(kd, "kd")?, crate::references::reference(reference)?);
        Ok(PyClassInitializer::from(BuiltinController::with(law, model)).add_subclass(PDGravity))
    }
}

/// Computed torque: ``τ = M(q)(q̈_r + kp e + kd ė) + h(q, q̇)``; ``kp`` 1/s², ``kd`` 1/s.
#[pyclass(module = "bravo7._bravo7", frozen, extends = BuiltinController)]
pub struct ComputedTorque;

#[pymethods]
impl ComputedTorque {
    #[new]
    #[pyo3(signature = (kp, kd, reference, *, model=None))]
    fn new(
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        model: Option<Bound<'_, crate::robot::Robot>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let law = Law::Computed(gains(kp, "kp")?, gains(kd, "kd")?, crate::references::reference(reference)?);
        Ok(PyClassInitializer::from(BuiltinController::with(law, model)).add_subclass(ComputedTorque))
    }
}

/// Joint-space impedance keeping the arm's own inertia: ``τ = M(q) q̈_r + h(q, q̇) + K e + D ė``;
/// ``stiffness`` N·m/rad, ``damping`` N·m·s/rad.
#[pyclass(module = "bravo7._bravo7", frozen, extends = BuiltinController)]
pub struct JointImpedance;

#[pymethods]
impl JointImpedance {
    #[new]
    #[pyo3(signature = (stiffness, damping, reference, *, model=None))]
    fn new(
        stiffness: &Bound<'_, PyAny>,
        damping: &Bound<'_, PyAny>,
        reference: &Bound<'_, PyAny>,
        model: Option<Bound<'_, crate::robot::Robot>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let law = Law::Impedance(gains(stiffness, "stiffness")?, gains(damping, "damping")?, crate::references::reference(reference)?);
        Ok(PyClassInitializer::from(BuiltinController::with(law, model)).add_subclass(JointImpedance))
    }
}
