//! The joint references of the simulation classes: ``Quintic`` and ``SampledPath`` (and a
//! configuration to hold), read from Python for the built-in controllers.

use bravo7_core::sim::{self, Reference};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::convert::{any_vector, as_array, finite, matrix, vector};
use crate::errors::{core, InputTypeError};

type Array<'py> = Bound<'py, PyAny>;

/// A quintic point-to-point motion in joint space: from ``start`` at t = 0 to ``goal`` at
/// ``t = duration`` (s), at rest at both ends, held at ``goal`` afterwards.
#[pyclass(module = "bravo7._bravo7", frozen)]
#[derive(Clone)]
pub struct Quintic {
    pub(crate) inner: sim::Quintic,
}

#[pymethods]
impl Quintic {
    #[new]
    fn new(start: &Bound<'_, PyAny>, goal: &Bound<'_, PyAny>, duration: f64) -> PyResult<Self> {
        let start = any_vector(start, "start")?;
        finite(&start, "start")?;
        let goal = vector(goal, "goal", start.len())?;
        Ok(Quintic { inner: sim::Quintic::new(start, goal, duration).map_err(core)? })
    }

    /// The shortest quintic from ``start`` to ``goal`` whose peak joint speeds stay within
    /// ``speed_fraction`` of ``robot``'s velocity limits.
    #[staticmethod]
    #[pyo3(signature = (robot, start, goal, speed_fraction=0.5))]
    fn time_scaled(robot: &crate::robot::Robot, start: &Bound<'_, PyAny>, goal: &Bound<'_, PyAny>, speed_fraction: f64) -> PyResult<Self> {
        let model = robot.model();
        let n = model.dof();
        let (start, goal) = (vector(start, "start", n)?, vector(goal, "goal", n)?);
        Ok(Quintic { inner: sim::Quintic::time_scaled(&model, start, goal, speed_fraction).map_err(core)? })
    }

    /// Duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// Start configuration, ``(dof,)``.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.start)
    }

    /// Goal configuration, ``(dof,)``.
    #[getter]
    fn goal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.goal)
    }

    /// ``(q, qd, qdd)`` at time ``t`` (s), each ``(dof,)``.
    fn sample<'py>(&self, py: Python<'py>, #[pyo3(from_py_with = crate::convert::reals::t)] t: f64) -> PyResult<Bound<'py, PyTuple>> {
        sample(py, &Reference::Quintic(self.inner.clone()), t)
    }

    fn __repr__(&self) -> String {
        format!("Quintic(duration={:.4}, start={:?}, goal={:?})", self.inner.duration, self.inner.start, self.inner.goal)
    }
}

/// A joint path sampled every ``dt`` seconds: positions ``q``, velocities ``qd`` and accelerations
/// ``qdd``, linear in between samples. ``Robot.cartesian_line`` gives exact derivatives (through the
/// Jacobian); ``SampledPath(q, dt)`` from positions alone takes them by central differences.
#[pyclass(module = "bravo7._bravo7", frozen)]
#[derive(Clone)]
pub struct SampledPath {
    pub(crate) inner: sim::SampledPath,
}

#[pymethods]
impl SampledPath {
    /// A path from positions ``q`` of shape ``(samples, dof)`` every ``dt`` seconds.
    #[new]
    fn new(q: &Bound<'_, PyAny>, dt: f64) -> PyResult<Self> {
        let a = as_array(q, "q")?;
        let shape = numpy::PyUntypedArrayMethods::shape(&a).to_vec();
        if shape.len() != 2 {
            return Err(crate::errors::ShapeError::new_err(format!(
                "q: expected shape (samples, dof), got {}",
                crate::convert::fmt_shape(&shape)
            )));
        }
        let r = crate::convert::read(&a, "q")?;
        let flat = crate::convert::slice(&r).to_vec();
        Ok(SampledPath { inner: sim::SampledPath::from_positions(shape[1], dt, flat).map_err(core)? })
    }

    /// Sample spacing, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }

    /// Duration, s.
    #[getter]
    fn duration(&self) -> f64 {
        Reference::Sampled(self.inner.clone()).duration()
    }

    /// Sample times, ``(samples,)`` s.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, (0..self.inner.samples()).map(|k| k as f64 * self.inner.dt).collect())
    }

    /// Positions, ``(samples, dof)``.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Array<'py>> {
        matrix(py, &self.inner.q, self.inner.dof())
    }

    /// Velocities, ``(samples, dof)``.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Array<'py>> {
        matrix(py, &self.inner.v, self.inner.dof())
    }

    /// Accelerations, ``(samples, dof)``.
    #[getter]
    fn qdd<'py>(&self, py: Python<'py>) -> PyResult<Array<'py>> {
        matrix(py, &self.inner.a, self.inner.dof())
    }

    /// ``(q, qd, qdd)`` at time ``t`` (s), each ``(dof,)``.
    fn sample<'py>(&self, py: Python<'py>, #[pyo3(from_py_with = crate::convert::reals::t)] t: f64) -> PyResult<Bound<'py, PyTuple>> {
        sample(py, &Reference::Sampled(self.inner.clone()), t)
    }

    fn __len__(&self) -> usize {
        self.inner.samples()
    }

    fn __repr__(&self) -> String {
        format!("SampledPath(samples={}, dt={}, dof={})", self.inner.samples(), self.inner.dt, self.inner.dof())
    }
}

fn sample<'py>(py: Python<'py>, r: &Reference, t: f64) -> PyResult<Bound<'py, PyTuple>> {
    if !t.is_finite() {
        return Err(crate::errors::NonFiniteError::new_err(format!("t: expected a finite time, s, got {t}")));
    }
    let n = r.dof();
    let (mut q, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    r.sample(t, &mut q, &mut v, &mut a);
    PyTuple::new(py, [PyArray1::from_vec(py, q), PyArray1::from_vec(py, v), PyArray1::from_vec(py, a)])
}

/// A reference from Python: a ``Quintic``, a ``SampledPath`` or a configuration to hold.
pub(crate) fn reference(obj: &Bound<'_, PyAny>) -> PyResult<Reference> {
    if let Ok(q) = obj.cast::<Quintic>() {
        return Ok(Reference::Quintic(q.get().inner.clone()));
    }
    if let Ok(p) = obj.cast::<SampledPath>() {
        return Ok(Reference::Sampled(p.get().inner.clone()));
    }
    let q = any_vector(obj, "reference").map_err(|_| {
        InputTypeError::new_err(format!(
            "reference: expected a Quintic, a SampledPath or a configuration (dof,), got {}",
            obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        ))
    })?;
    finite(&q, "reference")?;
    Ok(Reference::Hold(q))
}
