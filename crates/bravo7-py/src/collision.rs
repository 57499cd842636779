//! `Shape`, `PairDistance` and `signed_distance`: the collision geometry of bravo7-core.

use bravo7_core::clearance;
use bravo7_core::collision::{self, Shape};
use numpy::PyArray1;
use pyo3::prelude::*;

use crate::convert::{transform, vector};
use crate::errors::{core, ArgumentError};

/// A solid in its own frame (SI units): ``Shape.sphere(radius)``, ``Shape.capsule(radius, length)``
/// (length without the caps), ``Shape.cylinder(radius, length)`` (full length), ``Shape.box(size)``
/// (full side lengths), ``Shape.half_space()`` (the solid z <= 0) and ``Shape.tank_wall(radius)`` (the
/// solid outside the cylinder of ``radius`` about z). Axes along z, centred on the frame's origin.
#[pyclass(module = "bravo7._bravo7", name = "Shape", frozen)]
pub struct PyShape {
    shape: Shape,
}

/// The core's error, with the Python spelling of the constructor.
fn named(e: bravo7_core::Error) -> PyErr {
    match e {
        bravo7_core::Error::InvalidArgument { what, reason } => {
            ArgumentError::new_err(format!("{}: {reason}", what.replace("Shape::cuboid", "Shape.box").replace("Shape::", "Shape.")))
        }
        other => core(other),
    }
}

#[pymethods]
impl PyShape {
    /// A ball of ``radius`` m.
    #[staticmethod]
    fn sphere(radius: f64) -> PyResult<Self> {
        Ok(PyShape { shape: Shape::sphere(radius).map_err(named)? })
    }

    /// A capsule of ``radius`` m around a segment of ``length`` m along z (caps excluded).
    #[staticmethod]
    fn capsule(radius: f64, length: f64) -> PyResult<Self> {
        Ok(PyShape { shape: Shape::capsule(radius, length).map_err(named)? })
    }

    /// A solid cylinder of ``radius`` m and full ``length`` m along z.
    #[staticmethod]
    fn cylinder(radius: f64, length: f64) -> PyResult<Self> {
        Ok(PyShape { shape: Shape::cylinder(radius, length).map_err(named)? })
    }

    /// A box of full side lengths ``size`` (3 values, m).
    #[staticmethod]
    #[pyo3(name = "box")]
    fn cuboid(size: &Bound<'_, PyAny>) -> PyResult<Self> {
        let s = vector(size, "size", 3)?;
        Ok(PyShape { shape: Shape::cuboid([s[0], s[1], s[2]]).map_err(named)? })
    }

    /// The half-space z <= 0 of its frame (a floor, a flat wall): free space is +z.
    #[staticmethod]
    fn half_space() -> PyResult<Self> {
        Ok(PyShape { shape: Shape::half_space().map_err(named)? })
    }

    /// A round tank's wall: the solid outside the cylinder of ``radius`` m about z.
    #[staticmethod]
    fn tank_wall(radius: f64) -> PyResult<Self> {
        Ok(PyShape { shape: Shape::tank_wall(radius).map_err(named)? })
    }

    /// The constructor's name: ``"sphere"``, ``"capsule"``, ``"cylinder"``, ``"box"``,
    /// ``"half_space"`` or ``"tank_wall"``.
    #[getter]
    fn kind(&self) -> &'static str {
        self.shape.kind()
    }

    fn __repr__(&self) -> String {
        match self.shape {
            Shape::Sphere { radius } => format!("Shape.sphere(radius={radius})"),
            Shape::Capsule { radius, length } => format!("Shape.capsule(radius={radius}, length={length})"),
            Shape::Cylinder { radius, length } => format!("Shape.cylinder(radius={radius}, length={length})"),
            Shape::Cuboid { size } => format!("Shape.box(size=[{}, {}, {}])", size.x, size.y, size.z),
            Shape::HalfSpace => "Shape.half_space()".to_string(),
            Shape::TankWall { radius } => format!("Shape.tank_wall(radius={radius})"),
        }
    }
}

/// The signed distance between two shapes (see ``signed_distance``).
#[pyclass(module = "bravo7._bravo7", frozen)]
pub struct PairDistance {
    /// Signed distance, m: negative when the solids overlap (minus the penetration depth).
    #[pyo3(get)]
    distance: f64,
    result: collision::PairDistance,
}

#[pymethods]
impl PairDistance {
    /// The witness point on a's surface, world frame, m (a new (3,) array).
    #[getter]
    fn point_a<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.result.point_a.as_slice())
    }

    /// The witness point on b's surface, world frame, m.
    #[getter]
    fn point_b<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.result.point_b.as_slice())
    }

    /// Unit normal from a towards b, world frame: ``point_b - point_a == distance * normal``.
    #[getter]
    fn normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.result.normal.as_slice())
    }

    fn __repr__(&self) -> String {
        let v = |x: &nalgebra::Vector3<f64>| format!("[{}, {}, {}]", x.x, x.y, x.z);
        format!(
            "PairDistance(distance={}, point_a={}, point_b={}, normal={})",
            self.distance,
            v(&self.result.point_a),
            v(&self.result.point_b),
            v(&self.result.normal)
        )
    }
}

/// The signed distance between shape ``a`` at ``pose_a`` and shape ``b`` at ``pose_b`` (4 x 4 rigid
/// transforms, world <- shape frame, m): a ``PairDistance`` with ``distance`` (m, negative when the
/// solids overlap), ``point_a`` and ``point_b`` (witness points on the surfaces) and ``normal`` (unit,
/// from a towards b, with ``point_b - point_a == distance * normal``; the distance changes at
/// ``normal · (v_b - v_a)`` for the velocities of the witness points). Two unbounded shapes (half-spaces,
/// tank walls) are an error.
#[pyfunction]
pub fn signed_distance(a: &PyShape, pose_a: &Bound<'_, PyAny>, b: &PyShape, pose_b: &Bound<'_, PyAny>) -> PyResult<PairDistance> {
    let pa = transform(pose_a, "pose_a")?;
    let pb = transform(pose_b, "pose_b")?;
    let result = collision::signed_distance(&a.shape, &pa, &b.shape, &pb).map_err(core)?;
    Ok(PairDistance { distance: result.distance, result })
}

#[pymethods]
impl crate::robot::Robot {
    /// The object pairs whose distances ``collision_distances`` returns, in its order: every pair
    /// ``(i, j)``, ``i < j``, of ``collision_objects`` that ``allowed_collision_pairs`` does not hold.
    #[getter]
    fn checked_collision_pairs(&self) -> Vec<(usize, usize)> {
        self.model().collision_geometry().checked_pairs().collect()
    }

    /// Signed distances (m, negative when two objects overlap) of every checked collision pair at
    /// ``q``: shape ``(P,)`` for ``q`` of shape ``(dof,)``, ``(N, P)`` for ``(N, dof)``, with
    /// ``P = len(checked_collision_pairs)`` in that order. Batches release the GIL (``threads=`` as
    /// for ``fk``); ``out=`` takes a float64 array of the result's shape.
    #[pyo3(signature = (q, *, threads=None, out=None))]
    fn collision_distances<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pairs = clearance::checked_pair_count(&self.model());
        self.map_configurations(py, threads, out, [("q", q)], &[pairs], |model, data, x, out| {
            clearance::pair_distance_values(model, data, x[0], out)
        })
    }

    /// The closest checked collision pair at ``q`` (shape ``(dof,)``): ``(i, j, PairDistance)`` with
    /// object indices ``i < j`` into ``collision_objects`` and their distance, witness points and
    /// normal (from ``i`` towards ``j``, world frame); ``None`` when no pair is checked.
    fn closest_collision_pair(&self, q: &Bound<'_, PyAny>) -> PyResult<Option<(usize, usize, PairDistance)>> {
        let q = vector(q, "q", self.dof)?;
        let found = self.with_workspace(|model, data| clearance::closest_pair(model, data, &q)).map_err(core)?;
        Ok(found.map(|c| (c.first, c.second, PairDistance { distance: c.distance.distance, result: c.distance })))
    }

    /// The signed distance of collision objects ``i`` and ``j`` (indices into ``collision_objects``,
    /// any two different ones) at ``q`` and its Jacobian: ``(PairDistance, J)`` with ``J`` of shape
    /// ``(dof,)`` (m/rad, m/m for prismatic joints), ``J = normalᵀ (J_j(point_b) − J_i(point_a))``
    /// from the witness points' world linear-velocity Jacobians: ``d(distance)/dt = J · qd``.
    fn collision_distance_jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        i: usize,
        j: usize,
    ) -> PyResult<(PairDistance, Bound<'py, PyArray1<f64>>)> {
        let q = vector(q, "q", self.dof)?;
        let mut row = vec![0.0; self.dof];
        let d = self.with_workspace(|model, data| clearance::pair_distance_jacobian(model, data, &q, i, j, &mut row)).map_err(core)?;
        Ok((PairDistance { distance: d.distance, result: d }, PyArray1::from_vec(py, row)))
    }
}
