//! The `Robot` class: a model plus its workspace, with NumPy in and out.
//!
//! The methods are grouped by topic in the modules `build`, `kinematics`, `dynamics`,
//! `environment`, `ik` and `sim` (one `#[pymethods]` block each); this module holds the class and
//! its locking. The batch machinery they share is in `batch_calls`, the model's description in
//! `describe`, pickling in `pickle`.

use std::sync::{Arc, Mutex, RwLock};

use bravo7_core::ik::IkWorkspace;
use bravo7_core::model::Model;
use bravo7_core::Data;
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::errors::core;

pub(crate) type Array1<'py> = Bound<'py, PyArray1<f64>>;

/// A serial manipulator model with its workspace.
///
/// Build one with ``Robot.thesis()``, ``Robot.bravo7()`` (the default model), ``Robot.bravo7_mk2()``,
/// ``Robot.preset(name)``, ``Robot.from_dh(...)`` or ``Robot.from_urdf(...)``. Units are SI (m, rad);
/// poses are 4 × 4 homogeneous ``world ← frame`` matrices; Jacobian rows are [linear; angular].
/// Its chain is fixed; its environment (medium, payload, friction, armature, hydrodynamics) changes
/// through the ``set_*`` methods (``copy()`` gives an independent robot; a call already running keeps
/// the environment it started with). Thread-safe; pickles to an equal Robot, environment included.
#[pyclass(module = "bravo7._bravo7", frozen)]
pub struct Robot {
    /// The model; setters (medium, payload, friction, ...) swap in a modified copy, so a call in
    /// progress keeps the model it started with.
    model: RwLock<Arc<Model>>,
    /// The model again with the workspace, behind one lock: a call takes a single uncontended lock.
    pub(crate) slot: Mutex<Slot>,
    /// Fixed for the robot's life (setters never change the chain).
    pub(crate) dof: usize,
    pub(crate) notes: Vec<String>,
}

pub(crate) struct Slot {
    pub(crate) model: Arc<Model>,
    pub(crate) data: Data,
    pub(crate) ik: IkWorkspace,
}

impl Robot {
    pub(crate) fn new(model: Model, notes: Vec<String>) -> Self {
        let model = Arc::new(model);
        let slot = Mutex::new(Slot { model: model.clone(), data: Data::new(&model), ik: IkWorkspace::new(&model) });
        Robot { dof: model.dof(), model: RwLock::new(model), slot, notes }
    }

    /// The current model.
    pub(crate) fn model(&self) -> Arc<Model> {
        self.model.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Replaces the model by `f` of a copy of it (the workspace keeps its size: dof is fixed).
    pub(crate) fn update(&self, f: impl FnOnce(Model) -> bravo7_core::Result<Model>) -> PyResult<()> {
        let mut guard = self.model.write().unwrap_or_else(|e| e.into_inner());
        let m = Arc::new(f(Model::clone(&guard)).map_err(core)?);
        *guard = m.clone();
        self.slot.lock().unwrap_or_else(|e| e.into_inner()).model = m;
        Ok(())
    }

    /// Runs `f` with the model and this robot's workspace of kind `W` (the dynamics' [`Data`] or
    /// the [`IkWorkspace`]); a fresh one when another thread holds it.
    pub(crate) fn with_workspace<W: Workspace, T>(&self, f: impl FnOnce(&Model, &mut W) -> T) -> T {
        match self.slot.try_lock() {
            Ok(mut slot) => {
                let (model, workspace) = W::in_slot(&mut slot);
                f(model, workspace)
            }
            Err(_) => {
                let model = self.model();
                let mut fresh = W::new(&model);
                f(&model, &mut fresh)
            }
        }
    }
}

/// A workspace the robot keeps one of: found in its slot, or made afresh for a model.
pub(crate) trait Workspace: Sized {
    /// The slot's model and its workspace of this kind.
    fn in_slot(slot: &mut Slot) -> (&Model, &mut Self);
    /// A new one sized for `model`.
    fn new(model: &Model) -> Self;
}

impl Workspace for Data {
    fn in_slot(slot: &mut Slot) -> (&Model, &mut Self) {
        (&slot.model, &mut slot.data)
    }
    fn new(model: &Model) -> Self {
        Data::new(model)
    }
}

impl Workspace for IkWorkspace {
    fn in_slot(slot: &mut Slot) -> (&Model, &mut Self) {
        (&slot.model, &mut slot.ik)
    }
    fn new(model: &Model) -> Self {
        IkWorkspace::new(model)
    }
}

#[pymethods]
impl Robot {
    /// An independent copy (its own medium, payload and friction settings).
    fn copy(&self) -> Self {
        Robot::new(Model::clone(&self.model()), self.notes.clone())
    }

    fn __repr__(&self) -> String {
        let model = self.model();
        let medium = model.environment().medium;
        // The medium in every repr: a Robot is in air until set_medium, while the virtual arm and
        // the scenarios put theirs in fresh water (issue 26).
        let mut fluid = match medium.density {
            0.0 => "'air'".to_owned(),
            d if d == bravo7_core::model::Medium::fresh_water().density => "'fresh_water'".to_owned(),
            d if d == bravo7_core::model::Medium::sea_water().density => "'sea_water'".to_owned(),
            d => format!("{d} kg/m³"),
        };
        if medium.current.norm() > 0.0 {
            fluid += &format!(", current={:?} m/s", medium.current.as_slice());
        }
        format!(
            "Robot(name={:?}, dof={}, joints={:?}, bodies={}, mass={:.3} kg, medium={fluid})",
            model.name(),
            model.dof(),
            model.joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
            model.bodies().len(),
            model.total_mass()
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<Robot>() {
            Ok(o) => *self.model() == *o.get().model(),
            Err(_) => false,
        }
    }
}
