//! `Shape`, `PairDistance` and `signed_distance`: the collision geometry of bravo7-core.

use bravo7_core::clearance;
use bravo7_core::collision::{self, Shape};
use bravo7_core::model::{CollisionGeometry, CollisionObject, Frame, Model};
use nalgebra::IsometryMatrix3;
use numpy::{PyArray1, PyUntypedArrayMethods};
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

    /// The distance Jacobian of every checked collision pair at ``q``: shape ``(P, dof)`` for ``q`` of
    /// shape ``(dof,)``, ``(N, P, dof)`` for ``(N, dof)``; row ``p`` is ``∂d_p/∂q`` (m/rad) of pair ``p``
    /// of ``checked_collision_pairs``, ``normalᵀ (J_j(point_b) − J_i(point_a))`` as
    /// ``collision_distance_jacobian``. Batches release the GIL (``threads=``, ``out=`` as for ``fk``).
    #[pyo3(signature = (q, *, threads=None, out=None))]
    fn collision_distance_jacobians<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let pairs = clearance::checked_pair_count(&self.model());
        self.map_configurations(py, threads, out, [("q", q)], &[pairs, self.dof], |model, data, x, out| {
            let mut distances = vec![0.0; pairs];
            clearance::pair_distance_jacobians(model, data, x[0], &mut distances, out)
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

/// `obj`'s repr, for an error message.
fn shown(obj: &Bound<'_, PyAny>) -> String {
    obj.repr().map_or_else(|_| "an object without a repr".to_owned(), |r| r.to_string())
}

/// A collision object named by its index in ``collision_objects`` or by its name.
fn object_index(model: &Model, object: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    let geometry = model.collision_geometry();
    if let Ok(name) = object.extract::<String>() {
        return geometry.index_of(&name).ok_or_else(|| {
            ArgumentError::new_err(format!("{what}: expected the name of a collision object, got {name:?}, which is none"))
        });
    }
    match object.extract::<usize>() {
        Ok(k) if k < geometry.len() => Ok(k),
        _ => Err(ArgumentError::new_err(format!(
            "{what}: expected an object index below {} or an object's name, got {}",
            geometry.len(),
            shown(object)
        ))),
    }
}

/// `placement`, or the identity when `None`.
fn placement_or_identity(placement: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<IsometryMatrix3<f64>> {
    placement.map_or(Ok(IsometryMatrix3::identity()), |p| transform(p, what))
}

impl crate::robot::Robot {
    /// `edit` (allow or disallow) of the pair of objects `a` and `b`, named by index or name.
    fn edit_pair(
        &self,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        edit: fn(&mut CollisionGeometry, usize, usize) -> bravo7_core::Result<()>,
    ) -> PyResult<()> {
        let model = self.model();
        let (i, j) = (object_index(&model, a, "a")?, object_index(&model, b, "b")?);
        self.update(|model| {
            let mut geometry = model.collision_geometry().clone();
            edit(&mut geometry, i, j)?;
            model.with_collision_geometry(geometry)
        })
    }
}

#[pymethods]
impl crate::robot::Robot {
    /// Adds a collision object: ``shape`` (a ``Shape``) on ``frame`` (the index or name ``frame_pose``
    /// takes: 0 or ``"base"``, ``k`` link frame ``k`` or the name of joint ``k`` or of a body on it,
    /// ``dof + 1`` or ``"tool"``; or ``"world"`` for an obstacle) at
    /// ``placement`` (4 × 4, frame ← shape, m; default identity). ``name`` must be new. With
    /// ``allow_adjacent`` (default) its pairs with objects on its own body or a neighbouring one are
    /// allowed, the presets' rule (world objects: with the base and the other world objects, never
    /// with link 1 onward); otherwise all its pairs are checked. Returns its index in
    /// ``collision_objects``.
    #[pyo3(signature = (name, shape, frame, placement=None, *, allow_adjacent=true))]
    fn add_collision_object(
        &self,
        name: &str,
        shape: &PyShape,
        frame: &Bound<'_, PyAny>,
        placement: Option<&Bound<'_, PyAny>>,
        allow_adjacent: bool,
    ) -> PyResult<usize> {
        let frame = crate::kinematics::frame_arg(&self.model(), frame, "frame", true)?;
        let placement = placement_or_identity(placement, "placement")?;
        let object = CollisionObject { name: name.to_owned(), frame, placement, shape: shape.shape };
        let mut index = 0;
        self.update(|model| {
            let mut geometry = model.collision_geometry().clone();
            index = geometry.add(object)?;
            if allow_adjacent {
                geometry.allow_same_and_adjacent_frames_of(index);
            }
            model.with_collision_geometry(geometry)
        })?;
        Ok(index)
    }

    /// Adds an obstacle in the world: ``add_collision_object(name, shape, "world", pose)`` with
    /// ``pose`` (4 × 4, world ← shape, m; default identity). It is checked against every link of the
    /// arm (link frame 1 onward, the tool) and not against the base or other world objects, which
    /// never move relative to it. Returns its index.
    #[pyo3(signature = (name, shape, pose=None))]
    fn add_obstacle(&self, name: &str, shape: &PyShape, pose: Option<&Bound<'_, PyAny>>) -> PyResult<usize> {
        let placement = placement_or_identity(pose, "pose")?;
        let object = CollisionObject { name: name.to_owned(), frame: Frame::World, placement, shape: shape.shape };
        let mut index = 0;
        self.update(|model| {
            let mut geometry = model.collision_geometry().clone();
            index = geometry.add(object)?;
            geometry.allow_same_and_adjacent_frames_of(index);
            model.with_collision_geometry(geometry)
        })?;
        Ok(index)
    }

    /// Removes the collision object called ``name`` (its allowed pairs go; the objects after it move
    /// down by one index).
    fn remove_collision_object(&self, name: &str) -> PyResult<()> {
        self.update(|model| {
            let mut geometry = model.collision_geometry().clone();
            geometry.remove(name)?;
            model.with_collision_geometry(geometry)
        })
    }

    /// Moves the collision object called ``name`` onto ``frame`` (as for ``add_collision_object``) at
    /// ``placement`` (4 × 4, frame ← shape, m; default identity): a camera clamped to a link, a tool
    /// held in the jaws. Its allowed pairs are kept as they were.
    #[pyo3(signature = (name, frame, placement=None))]
    fn attach_collision_object(&self, name: &str, frame: &Bound<'_, PyAny>, placement: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let frame = crate::kinematics::frame_arg(&self.model(), frame, "frame", true)?;
        let placement = placement_or_identity(placement, "placement")?;
        self.update(|model| {
            let mut geometry = model.collision_geometry().clone();
            geometry.attach(name, frame, placement)?;
            model.with_collision_geometry(geometry)
        })
    }

    /// Stops checking the pair of collision objects ``a`` and ``b`` (indices into
    /// ``collision_objects`` or names, either order).
    fn allow_collision_pair(&self, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<()> {
        self.edit_pair(a, b, CollisionGeometry::allow)
    }

    /// Checks the pair of collision objects ``a`` and ``b`` again (indices or names, either order).
    fn disallow_collision_pair(&self, a: &Bound<'_, PyAny>, b: &Bound<'_, PyAny>) -> PyResult<()> {
        self.edit_pair(a, b, CollisionGeometry::disallow)
    }

    /// True when some checked collision pair is closer than ``margin`` (m, default 0: overlapping) at
    /// ``q``: a ``bool`` for ``q`` of shape ``(dof,)``, a bool array ``(N,)`` for ``(N, dof)`` (the GIL
    /// released, ``threads=`` as for ``fk``).
    #[pyo3(signature = (q, margin=0.0, *, threads=None))]
    fn in_collision<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::reals::margin)] margin: f64,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let flags = self.map_configurations(py, threads, None, [("q", q)], &[1], |model, data, x, out| {
            out[0] = if clearance::in_collision(model, data, x[0], margin)? { 1.0 } else { 0.0 };
            Ok(())
        })?;
        let flags = flags.call_method1("astype", ("bool",))?;
        if flags.getattr("shape")?.extract::<Vec<usize>>()? == [1] {
            return flags.get_item(0)?.call_method0("item");
        }
        flags.call_method1("reshape", ((-1i64,),))
    }

    /// The first sample of the path ``qs`` (shape ``(N, dof)``) at which a checked collision pair is
    /// closer than ``margin`` (m, default 0): ``(sample, i, j, PairDistance)`` with the closest pair
    /// there, or ``None`` when every sample keeps the margin. Only the samples are checked, not the
    /// motion between them: sample so that nothing moves more than the margin between two.
    #[pyo3(signature = (qs, margin=0.0))]
    fn check_path(
        &self,
        py: Python<'_>,
        qs: &Bound<'_, PyAny>,
        #[pyo3(from_py_with = crate::convert::reals::margin)] margin: f64,
    ) -> PyResult<Option<(usize, usize, usize, PairDistance)>> {
        let a = crate::convert::as_array(qs, "qs")?;
        let shape = a.shape().to_vec();
        if shape.len() != 2 || shape[1] != self.dof {
            return Err(crate::errors::ShapeError::new_err(format!(
                "qs: expected shape (N, {}), got {}",
                self.dof,
                crate::convert::fmt_shape(&shape)
            )));
        }
        let view = crate::convert::read(&a, "qs")?;
        let path = crate::convert::slice(&view);
        if let Some(k) = path.iter().position(|v| !v.is_finite()) {
            return Err(crate::errors::NonFiniteError::new_err(format!(
                "qs: element [{}, {}] is {}, expected a finite number",
                k / self.dof,
                k % self.dof,
                path[k]
            )));
        }
        let found = py.detach(|| self.with_workspace(|model, data| clearance::check_path(model, data, path, margin))).map_err(core)?;
        Ok(found.map(|c| {
            let d = c.pair.distance;
            (c.sample, c.pair.first, c.pair.second, PairDistance { distance: d.distance, result: d })
        }))
    }
}
