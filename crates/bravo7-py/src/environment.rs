//! The environment methods of `Robot`: medium, payload, friction, armature, hydrodynamics. Each
//! swaps in a new model (the core's models never change once built).

use bravo7_core::model::{HydrodynamicsChange, Inertia, JointFriction, Medium, Payload};
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{as_array, opt_vector, slice, vector};
use crate::errors::{core, ArgumentError, ShapeError};
use crate::robot::Robot;

#[pymethods]
impl Robot {
    /// Sets the medium: ``"air"`` (default; no buoyancy, drag or added mass), ``"fresh_water"``
    /// (1000 kg/m³), ``"sea_water"`` (1025 kg/m³), or ``density=`` (kg/m³); ``gravity`` (m/s², world,
    /// default (0, 0, −9.81)) and a uniform ``current`` (m/s, world, default 0).
    #[pyo3(signature = (medium=None, *, density=None, gravity=None, current=None))]
    fn set_medium(
        &self,
        medium: Option<&str>,
        #[pyo3(from_py_with = crate::convert::reals::opt::density)] density: Option<f64>,
        gravity: Option<&Bound<'_, PyAny>>,
        current: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let mut m = match (medium, density) {
            (Some(_), Some(_)) => return Err(ArgumentError::new_err("medium, density: give a medium name or a density, not both")),
            (Some("air"), None) => Medium::air(),
            (Some("fresh_water"), None) => Medium::fresh_water(),
            (Some("sea_water"), None) => Medium::sea_water(),
            (Some(other), None) => {
                return Err(ArgumentError::new_err(format!("medium: expected \"air\", \"fresh_water\" or \"sea_water\", got {other:?}")))
            }
            (None, Some(rho)) => Medium::with_density(rho),
            (None, None) => self.model().environment().medium,
        };
        if let Some(g) = gravity {
            m.gravity = Vector3::from_vec(vector(g, "gravity", 3)?);
        }
        if let Some(c) = current {
            m.current = Vector3::from_vec(vector(c, "current", 3)?);
        }
        self.update(|model| model.with_medium(m))
    }

    /// The medium: a dict with ``density`` (kg/m³), ``gravity`` and ``current`` (world, m/s², m/s).
    #[getter]
    fn medium<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let m = self.model().environment().medium;
        let d = PyDict::new(py);
        d.set_item("density", m.density)?;
        d.set_item("gravity", PyArray1::from_slice(py, m.gravity.as_slice()))?;
        d.set_item("current", PyArray1::from_slice(py, m.current.as_slice()))?;
        Ok(d)
    }

    /// Sets the payload held at the tool: ``mass`` (kg), ``com`` (m, tool frame), ``inertia`` (3 × 3
    /// about the COM, tool axes, kg·m², default 0), ``volume`` (m³, default 0) and
    /// ``center_of_buoyancy`` (m, tool frame, default the COM). The robot's model is replaced by one
    /// holding the payload.
    #[pyo3(signature = (mass, com=None, inertia=None, volume=0.0, center_of_buoyancy=None))]
    fn set_payload(
        &self,
        #[pyo3(from_py_with = crate::convert::reals::mass)] mass: f64,
        com: Option<&Bound<'_, PyAny>>,
        inertia: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::reals::volume)] volume: f64,
        center_of_buoyancy: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let com = com.map(|c| vector(c, "com", 3)).transpose()?.map_or(Vector3::zeros(), Vector3::from_vec);
        let tensor = match inertia {
            None => nalgebra::Matrix3::zeros(),
            Some(i) => {
                let a = as_array(i, "inertia")?;
                if a.shape() != [3, 3] {
                    return Err(ShapeError::new_err(format!(
                        "inertia: expected shape (3, 3), got {}",
                        crate::convert::fmt_shape(a.shape())
                    )));
                }
                let r = crate::convert::read(&a, "inertia")?;
                nalgebra::Matrix3::from_row_slice(slice(&r))
            }
        };
        let cob = center_of_buoyancy.map(|c| vector(c, "center_of_buoyancy", 3)).transpose()?.map_or(com, Vector3::from_vec);
        let payload = Payload { inertia: Inertia::new(mass, com, tensor), volume, center_of_buoyancy: cob };
        self.update(|model| model.with_payload(Some(payload)))
    }

    /// Removes the payload.
    fn clear_payload(&self) -> PyResult<()> {
        self.update(|model| model.with_payload(None))
    }

    /// The payload as a dict (``mass``, ``com``, ``inertia``, ``volume``, ``center_of_buoyancy``), or None.
    #[getter]
    fn payload<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some(p) = self.model().environment().payload else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item("mass", p.inertia.mass)?;
        d.set_item("com", PyArray1::from_slice(py, p.inertia.com.as_slice()))?;
        let rows: Vec<Vec<f64>> = (0..3).map(|r| (0..3).map(|c| p.inertia.inertia_com[(r, c)]).collect()).collect();
        d.set_item("inertia", PyArray2::from_vec2(py, &rows)?)?;
        d.set_item("volume", p.volume)?;
        d.set_item("center_of_buoyancy", PyArray1::from_slice(py, p.center_of_buoyancy.as_slice()))?;
        Ok(Some(d))
    }

    /// Sets every joint's friction: ``coulomb`` (N·m), ``viscous`` (N·m·s/rad), ``smoothing_velocity``
    /// (rad/s; the Coulomb term is ``coulomb · tanh(qd / smoothing_velocity)``), each ``(dof,)``.
    #[pyo3(signature = (coulomb, viscous, smoothing_velocity=None))]
    fn set_friction(
        &self,
        coulomb: &Bound<'_, PyAny>,
        viscous: &Bound<'_, PyAny>,
        smoothing_velocity: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let n = self.dof;
        let c = vector(coulomb, "coulomb", n)?;
        let v = vector(viscous, "viscous", n)?;
        let s = opt_vector(smoothing_velocity, "smoothing_velocity", n)?.unwrap_or_else(|| vec![JointFriction::NONE.smoothing_velocity; n]);
        let friction = (0..n).map(|i| JointFriction { coulomb: c[i], viscous: v[i], smoothing_velocity: s[i] }).collect();
        self.update(|model| model.with_friction(friction))
    }

    /// Switches joint friction on or off (its parameters are kept).
    fn set_friction_enabled(&self, enabled: bool) -> PyResult<()> {
        self.update(|model| model.with_friction_enabled(enabled))
    }

    /// Joint friction as a dict of ``(dof,)`` arrays ``coulomb``, ``viscous``, ``smoothing_velocity``,
    /// and ``enabled``.
    #[getter]
    fn friction<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let model = self.model();
        let env = model.environment();
        let d = PyDict::new(py);
        d.set_item("coulomb", PyArray1::from_vec(py, env.friction.iter().map(|f| f.coulomb).collect()))?;
        d.set_item("viscous", PyArray1::from_vec(py, env.friction.iter().map(|f| f.viscous).collect()))?;
        d.set_item("smoothing_velocity", PyArray1::from_vec(py, env.friction.iter().map(|f| f.smoothing_velocity).collect()))?;
        d.set_item("enabled", env.friction_enabled)?;
        Ok(d)
    }

    /// Overrides body ``index``'s hydrodynamic cylinder (see ``bodies`` for the current values; link
    /// frame, m): any of ``center``, ``axis``, ``length``, ``radius`` and the coefficients
    /// ``drag_normal`` (C_D), ``drag_axial`` (C_ax), ``drag_linear`` (N·s/m²), ``added_mass`` (C_a).
    /// A body without one gets a cylinder from the given values (``center``, ``axis``, ``length``
    /// and ``radius`` are then required). ``remove=True`` takes the body's drag and added mass away.
    #[pyo3(signature = (index, *, center=None, axis=None, length=None, radius=None, drag_normal=None, drag_axial=None, drag_linear=None, added_mass=None, remove=false))]
    #[allow(clippy::too_many_arguments)]
    fn set_hydrodynamics(
        &self,
        #[pyo3(from_py_with = crate::convert::counts::index)] index: usize,
        center: Option<&Bound<'_, PyAny>>,
        axis: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::reals::opt::length)] length: Option<f64>,
        #[pyo3(from_py_with = crate::convert::reals::opt::radius)] radius: Option<f64>,
        #[pyo3(from_py_with = crate::convert::reals::opt::drag_normal)] drag_normal: Option<f64>,
        #[pyo3(from_py_with = crate::convert::reals::opt::drag_axial)] drag_axial: Option<f64>,
        #[pyo3(from_py_with = crate::convert::reals::opt::drag_linear)] drag_linear: Option<f64>,
        #[pyo3(from_py_with = crate::convert::reals::opt::added_mass)] added_mass: Option<f64>,
        remove: bool,
    ) -> PyResult<()> {
        let model = self.model();
        let Some(body) = model.bodies().get(index) else {
            return Err(ArgumentError::new_err(format!("index: expected a body index in 0..{}, got {index}", model.bodies().len())));
        };
        if remove {
            return self.update(|m| m.with_hydrodynamics(index, None));
        }
        let change = HydrodynamicsChange {
            center: center.map(|c| vector(c, "center", 3)).transpose()?.map(Vector3::from_vec),
            axis: axis.map(|c| vector(c, "axis", 3)).transpose()?.map(Vector3::from_vec),
            length,
            radius,
            drag_normal,
            drag_axial,
            drag_linear,
            added_mass,
        };
        let h = change.applied_to(body.hydrodynamics).map_err(core)?;
        self.update(|m| m.with_hydrodynamics(index, Some(h)))
    }

    /// Sets every joint's armature (rotor inertia reflected to the joint), ``(dof,)`` kg·m².
    fn set_armature(&self, armature: &Bound<'_, PyAny>) -> PyResult<()> {
        let a = vector(armature, "armature", self.model().dof())?;
        self.update(|model| model.with_armature(a))
    }

    /// The armature, ``(dof,)`` kg·m².
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().environment().armature.clone())
    }
}
