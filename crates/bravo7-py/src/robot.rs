//! The `Robot` class: a model plus its workspace, with NumPy in and out.
//!
//! The methods are grouped by topic in the modules `build`, `kinematics`, `dynamics`,
//! `environment`, `ik` and `sim` (one `#[pymethods]` block each); this module holds the class, its
//! locking, the batch machinery they share, the model's description and pickling.

use std::ops::ControlFlow;
use std::sync::{Arc, Mutex, RwLock};
use std::time::Duration;

use bravo7_core::batch::{for_each_item, for_each_item_watched, runs_threaded, BatchStop};
use bravo7_core::ik::IkWorkspace;
use bravo7_core::model::dh::{DhConvention, RowKind};
use bravo7_core::model::Model;
use bravo7_core::Data;
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use crate::convert::{as_array, batch_shape, slice, Batch, MAX_RESULT_ELEMENTS};
use crate::errors::{core, to_py, ModelError, ShapeError};

pub(crate) type Array1<'py> = Bound<'py, PyArray1<f64>>;

/// Batch rows computed in the calling thread between two checks for Ctrl-C (a few milliseconds of
/// the slowest kernel).
const BATCH_CHUNK: usize = 4096;

/// Batch results of at least this many values are made by `numpy.empty` (~1 µs) instead of a
/// zeroed vector (its zero-fill, in the calling thread, costs ~10 ns per 4 × 4 pose).
const UNFILLED_RESULT_MIN_VALUES: usize = 1 << 15;

/// A single call's result of at most this many values is computed on the stack (a 4 × 4 pose, a
/// 6 × 6 Jacobian or mass matrix), a larger one (`fk_all`, the regressor) in a vector.
const SINGLE_RESULT_ON_STACK: usize = 64;

/// How often the calling thread of a threaded batch takes the GIL back to check for Ctrl-C while
/// the workers run (rarely enough that other Python threads barely notice).
const SIGNAL_CHECK_INTERVAL: Duration = Duration::from_millis(50);

/// Batches of at least this many items run on every core when `threads` is not given; smaller
/// ones in the calling thread (starting threads costs tens of µs, more than small batches take).
pub(crate) const AUTO_THREADS_MIN_ITEMS: usize = 2048;

/// The threads a batch of `items` runs on: `threads` if given (0: every core), else every core
/// from [`AUTO_THREADS_MIN_ITEMS`] items on and one below. Results do not depend on it.
pub(crate) fn batch_threads(threads: Option<usize>, items: usize) -> usize {
    let cores = || std::thread::available_parallelism().map_or(1, |n| n.get());
    match threads {
        Some(0) => cores(),
        Some(t) => t,
        None if items >= AUTO_THREADS_MIN_ITEMS => cores(),
        None => 1,
    }
}

/// What `__reduce__` returns: the rebuilding function and its arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (Bound<'py, PyBytes>, Vec<String>));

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
    slot: Mutex<Slot>,
    /// Fixed for the robot's life (setters never change the chain).
    pub(crate) dof: usize,
    notes: Vec<String>,
}

struct Slot {
    model: Arc<Model>,
    data: Data,
    ik: IkWorkspace,
}

impl Robot {
    pub(crate) fn new(model: Model, notes: Vec<String>) -> Self {
        let model = Arc::new(model);
        let slot = Mutex::new(Slot { model: model.clone(), data: Data::new(&model), ik: IkWorkspace::new(&model) });
        Robot { dof: model.dof(), model: RwLock::new(model), slot, notes }
    }

    /// The current model (for the other classes of the binding).
    pub(crate) fn current_model(&self) -> Arc<Model> {
        self.model()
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

    /// Runs `f` with the model and this robot's IK workspace; a fresh one when another thread holds it.
    pub(crate) fn with_model_ik<T>(&self, f: impl FnOnce(&Model, &mut IkWorkspace) -> T) -> T {
        match self.slot.try_lock() {
            Ok(mut slot) => {
                let slot = &mut *slot;
                f(&slot.model, &mut slot.ik)
            }
            Err(_) => {
                let model = self.model();
                let mut ws = IkWorkspace::new(&model);
                f(&model, &mut ws)
            }
        }
    }

    /// Runs `f` with the model and this robot's workspace; a fresh workspace when another thread
    /// holds it.
    pub(crate) fn with_model_data<T>(&self, f: impl FnOnce(&Model, &mut Data) -> T) -> T {
        match self.slot.try_lock() {
            Ok(mut slot) => {
                let slot = &mut *slot;
                f(&slot.model, &mut slot.data)
            }
            Err(_) => {
                let model = self.model();
                let mut data = Data::new(&model);
                f(&model, &mut data)
            }
        }
    }

    /// Runs `kernel` on one configuration or on each of a batch. Every input must have shape
    /// `(dof,)` (then the result has shape `item_shape`) or all the same `(N, dof)` (then
    /// `(N, *item_shape)`, computed with the GIL released). `kernel` gets one slice per input and the
    /// item's output slice (row-major `item_shape`). `K` inputs, fixed per call site, so that a single
    /// call allocates nothing but its result.
    pub(crate) fn map_configurations<'py, const K: usize, F>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
        inputs: [(&str, &Bound<'py, PyAny>); K],
        item_shape: &[usize],
        kernel: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Model, &mut Data, &[&[f64]; K], &mut [f64]) -> bravo7_core::Result<()> + Sync,
    {
        let n = self.dof;
        self.map_items(py, threads, out, inputs.map(|(name, obj)| (name, obj, [n, 0])), item_shape, kernel)
    }

    /// [`Robot::map_configurations`] with an item shape per input: `[d, 0]` for a `(d,)` vector per
    /// configuration, `[r, c]` for an `(r, c)` matrix.
    pub(crate) fn map_items<'py, const K: usize, F>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
        inputs: [(&str, &Bound<'py, PyAny>, [usize; 2]); K],
        item_shape: &[usize],
        kernel: F,
    ) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Model, &mut Data, &[&[f64]; K], &mut [f64]) -> bravo7_core::Result<()> + Sync,
    {
        let mut views: [Option<PyReadonlyArrayDyn<'py, f64>>; K] = std::array::from_fn(|_| None);
        let mut lengths = [0usize; K];
        let mut rows: Option<Option<usize>> = None; // None: not seen yet; Some(None): single; Some(Some(m)): batch of m
        for (k, (name, obj, item)) in inputs.iter().enumerate() {
            let a = as_array(obj, name)?;
            let item: &[usize] = if item[1] == 0 { &item[..1] } else { &item[..] };
            lengths[k] = item.iter().product();
            let this = match batch_shape(a.shape(), item, name)? {
                Batch::Single => None,
                Batch::Many(m) => Some(m),
            };
            if rows.is_some_and(|r| r != this) {
                let first = inputs[0].0;
                return Err(ShapeError::new_err(format!(
                    "{name}: expected the same shape as {first}, got {}",
                    crate::convert::fmt_shape(a.shape())
                )));
            }
            rows = Some(this);
            views[k] = Some(crate::convert::read(&a, name)?);
        }
        let slices: [&[f64]; K] = std::array::from_fn(|k| slice(views[k].as_ref().expect("every input was read")));
        let rows = rows.flatten();
        let dims = match rows {
            None => item_shape.to_vec(),
            Some(m) => [&[m][..], item_shape].concat(),
        };
        let total = dims.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d)).filter(|&t| t <= MAX_RESULT_ELEMENTS).ok_or_else(|| {
            crate::errors::ArgumentError::new_err(format!(
                "{}: a batch this large needs a result of shape {dims:?}, more than {MAX_RESULT_ELEMENTS} values",
                inputs[0].0
            ))
        })?;
        // The result goes into `out` when given (checked: float64, this shape, C-contiguous,
        // writeable, not one of the inputs), else into a new array: a large batch's from
        // `numpy.empty` (every kernel writes all of its item; no zero-fill in this thread), a small
        // batch's zeroed, and a single call's copied from this stack once computed (no write borrow
        // to register: ~50 ns). Each is made in its final shape (a vector handed over and reshaped
        // costs two more Python objects: ~190 ns a single call, measured).
        let fresh = match (out, rows) {
            (Some(_), _) | (None, None) => None,
            (None, Some(_)) if total >= UNFILLED_RESULT_MIN_VALUES => Some(crate::convert::empty_array(py, &dims)?),
            (None, Some(_)) => Some(PyArrayDyn::<f64>::zeros(py, dims.as_slice(), false)),
        };
        let mut view = match (out, &fresh) {
            (Some(o), _) => Some(writable_out(o, &dims)?),
            (None, Some(new)) => Some(new.readwrite()),
            (None, None) => None,
        };
        let mut stack = [0.0; SINGLE_RESULT_ON_STACK];
        let mut heap;
        let buf: &mut [f64] = match view.as_mut() {
            Some(v) => v.as_slice_mut().expect("writable_out checks C-contiguity; a new array is contiguous"),
            None if total <= SINGLE_RESULT_ON_STACK => &mut stack[..total],
            None => {
                heap = vec![0.0; total];
                &mut heap
            }
        };
        match rows {
            None => self.with_model_data(|model, data| kernel(model, data, &slices, buf)).map_err(|e| to_py(e, None))?,
            Some(m) => {
                let item = item_shape.iter().product::<usize>().max(1);
                // One model for the whole batch, even if the environment is changed meanwhile: the
                // robot's workspace is used only while it still belongs to that model.
                let model = self.model();
                let threads = batch_threads(threads, m);
                let kernel = |m: &Model, d: &mut Data, row: usize, o: &mut [f64]| {
                    let x: [&[f64]; K] = std::array::from_fn(|k| &slices[k][row * lengths[k]..(row + 1) * lengths[k]]);
                    kernel(m, d, &x, o)
                };
                if runs_threaded(threads, m, item) {
                    // The workers run with the GIL released; the calling thread takes it back every
                    // SIGNAL_CHECK_INTERVAL to run Python's signal handlers, so that Ctrl-C stops a
                    // long batch.
                    let watched = py.detach(|| {
                        for_each_item_watched(&model, 0, m, item, buf, threads, kernel, SIGNAL_CHECK_INTERVAL, || {
                            Python::attach(|py| py.check_signals()).map_or_else(ControlFlow::Break, ControlFlow::Continue)
                        })
                    });
                    match watched {
                        Ok(()) => {}
                        Err(BatchStop::Failed(row, e)) => return Err(to_py(e, Some(row))),
                        Err(BatchStop::Cancelled(interrupt)) => return Err(interrupt),
                    }
                } else {
                    // In the calling thread, on the robot's workspace, in chunks with the GIL
                    // released, and Python's signal handlers run between them.
                    let mut own: Option<Data> = None;
                    for first in (0..m).step_by(BATCH_CHUNK) {
                        let last = (first + BATCH_CHUNK).min(m);
                        let chunk = &mut buf[first * item..last * item];
                        py.detach(|| {
                            let mut run = |data: &mut Data| for_each_item(&model, data, first, last - first, item, chunk, 1, kernel);
                            match self.slot.try_lock() {
                                Ok(mut slot) if Arc::ptr_eq(&slot.model, &model) => run(&mut slot.data),
                                _ => run(own.get_or_insert_with(|| Data::new(&model))),
                            }
                        })
                        .map_err(|(row, e)| to_py(e, Some(row)))?;
                        py.check_signals()?;
                    }
                }
            }
        }
        let result = match (out, fresh) {
            (Some(o), _) => o.clone(),
            (None, Some(new)) => new.into_any(),
            (None, None) => single_result(py, &dims, buf),
        };
        drop(view); // release the write borrow before handing the array back
        Ok(result)
    }
}

/// A new array of shape `dims` (one to three axes: a single call's result) holding `values`. Fixed
/// dimensions: ndarray's dynamic ones cost ~40 ns more a call here.
fn single_result<'py>(py: Python<'py>, dims: &[usize], values: &[f64]) -> Bound<'py, PyAny> {
    use numpy::ndarray::ArrayView;
    let shape = "a single call's dims hold its values";
    match *dims {
        [_] => PyArray1::from_slice(py, values).into_any(),
        [a, b] => PyArray2::from_array(py, &ArrayView::from_shape((a, b), values).expect(shape)).into_any(),
        [a, b, c] => numpy::PyArray3::from_array(py, &ArrayView::from_shape((a, b, c), values).expect(shape)).into_any(),
        _ => PyArrayDyn::from_array(py, &ArrayView::from_shape(dims, values).expect(shape)).into_any(),
    }
}

/// `out` as the destination of a result of shape `dims`: a float64 NumPy array of that shape,
/// C-contiguous and writeable, not borrowed by anyone (in particular not one of the call's inputs).
fn writable_out<'py>(out: &Bound<'py, PyAny>, dims: &[usize]) -> PyResult<numpy::PyReadwriteArrayDyn<'py, f64>> {
    let type_name = || out.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    let Ok(array) = out.cast::<numpy::PyArrayDyn<f64>>() else {
        if let Ok(other) = out.cast::<numpy::PyUntypedArray>() {
            let dtype = other.dtype().str().map(|s| s.to_string()).unwrap_or_default();
            return Err(crate::errors::InputTypeError::new_err(format!("out: expected a float64 array, got an array of dtype {dtype}")));
        }
        return Err(crate::errors::InputTypeError::new_err(format!("out: expected a NumPy float64 array, got {}", type_name())));
    };
    if array.shape() != dims {
        return Err(ShapeError::new_err(format!(
            "out: expected shape {}, got {}",
            crate::convert::fmt_shape(dims),
            crate::convert::fmt_shape(array.shape())
        )));
    }
    if !array.is_c_contiguous() {
        return Err(crate::errors::ArgumentError::new_err(
            "out: expected a C-contiguous array, got a non-contiguous one (a view with strides)",
        ));
    }
    array.try_readwrite().map_err(|e| match e {
        numpy::BorrowError::NotWriteable => crate::errors::ArgumentError::new_err("out: expected a writeable array, got a read-only one"),
        _ => crate::errors::ArgumentError::new_err("out: must not share memory with one of the call's inputs (it is being read)"),
    })
}

#[pymethods]
impl Robot {
    /// Model name.
    #[getter]
    fn name(&self) -> String {
        self.model().name().to_string()
    }

    /// Number of joints.
    #[getter]
    fn dof(&self) -> usize {
        self.model().dof()
    }

    /// Joint names, base to tip.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model().joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Lower position limits, shape (dof,), rad or m (-inf where none).
    #[getter]
    fn lower<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().lower())
    }

    /// Upper position limits, shape (dof,), rad or m (+inf where none).
    #[getter]
    fn upper<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().upper())
    }

    /// Speed limits, shape (dof,), rad/s or m/s (+inf where none).
    #[getter]
    fn velocity_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().joints().iter().map(|j| j.limits.velocity).collect())
    }

    /// Torque or force limits, shape (dof,), N·m or N (+inf where none).
    #[getter]
    fn effort_limit<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().joints().iter().map(|j| j.limits.effort).collect())
    }

    /// Which joints are continuous (wrap around), shape (dof,).
    #[getter]
    fn continuous(&self) -> Vec<bool> {
        self.model().joints().iter().map(|j| j.continuous).collect()
    }

    /// Total mass of the bodies, kg.
    #[getter]
    fn total_mass(&self) -> f64 {
        self.model().total_mass()
    }

    /// The bodies: a list of dicts with ``name``, ``joint`` (0-based index of the joint whose link frame
    /// holds it, or None for the fixed base), ``mass`` (kg), ``com`` (m, in that link frame),
    /// ``inertia`` (3 × 3 about the COM, kg·m², standard signs), ``volume`` (m³),
    /// ``center_of_buoyancy`` (m).
    #[getter]
    fn bodies<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for b in self.model().bodies() {
            let d = PyDict::new(py);
            d.set_item("name", &b.name)?;
            d.set_item("joint", b.joint)?;
            d.set_item("mass", b.inertia.mass)?;
            d.set_item("com", PyArray1::from_slice(py, b.inertia.com.as_slice()))?;
            let i = b.inertia.inertia_com;
            let rows: Vec<Vec<f64>> = (0..3).map(|r| (0..3).map(|c| i[(r, c)]).collect()).collect();
            d.set_item("inertia", PyArray2::from_vec2(py, &rows)?)?;
            d.set_item("volume", b.volume)?;
            d.set_item("center_of_buoyancy", PyArray1::from_slice(py, b.center_of_buoyancy.as_slice()))?;
            match &b.hydrodynamics {
                None => d.set_item("hydrodynamics", py.None())?,
                Some(h) => {
                    let hd = PyDict::new(py);
                    hd.set_item("center", PyArray1::from_slice(py, h.center.as_slice()))?;
                    hd.set_item("axis", PyArray1::from_slice(py, h.axis.as_slice()))?;
                    hd.set_item("length", h.length)?;
                    hd.set_item("radius", h.radius)?;
                    hd.set_item("drag_normal", h.drag_normal)?;
                    hd.set_item("drag_axial", h.drag_axial)?;
                    hd.set_item("drag_linear", h.drag_linear)?;
                    hd.set_item("added_mass", h.added_mass)?;
                    d.set_item("hydrodynamics", hd)?;
                }
            }
            list.append(d)?;
        }
        Ok(list)
    }

    /// The DH table the model was built from (None for URDF models): a dict with ``convention`` and
    /// arrays ``d``, ``theta`` (offset or constant angle), ``a``, ``alpha`` (m, rad) and ``joint_types``.
    #[getter]
    fn dh_table<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let model = self.model();
        let Some(t) = model.dh_table() else { return Ok(None) };
        let d = PyDict::new(py);
        d.set_item(
            "convention",
            match t.convention {
                DhConvention::Standard => "standard",
                DhConvention::Modified => "modified",
            },
        )?;
        d.set_item("d", PyArray1::from_vec(py, t.rows.iter().map(|r| r.d).collect()))?;
        d.set_item("theta", PyArray1::from_vec(py, t.rows.iter().map(|r| r.theta).collect()))?;
        d.set_item("a", PyArray1::from_vec(py, t.rows.iter().map(|r| r.a).collect()))?;
        d.set_item("alpha", PyArray1::from_vec(py, t.rows.iter().map(|r| r.alpha).collect()))?;
        let kinds: String = t
            .rows
            .iter()
            .map(|r| match r.kind {
                RowKind::Revolute => 'R',
                RowKind::Prismatic => 'P',
                RowKind::Fixed => 'F',
            })
            .collect();
        d.set_item("joint_types", kinds)?;
        Ok(Some(d))
    }

    /// Notes from the URDF reader (empty for other models).
    #[getter]
    fn import_notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// The encoder map as ``(sign, offset)`` arrays, or None.
    #[getter]
    fn encoder_map<'py>(&self, py: Python<'py>) -> Option<(Array1<'py>, Array1<'py>)> {
        self.model().encoder().map(|m| (PyArray1::from_slice(py, &m.sign), PyArray1::from_slice(py, &m.offset)))
    }

    /// The model as URDF text: kinematics, limits and inertials in URDF's conventions (inertia about
    /// the COM, standard product signs), with links ``base_link``, ``link1..``, ``frame0..`` and ``tool``.
    /// Buoyancy, drag and friction have no URDF element and are not written.
    fn to_urdf(&self) -> String {
        self.model().to_urdf()
    }

    /// The model as MJCF (MuJoCo XML) text, for ``mujoco.MjModel.from_xml_string``: a body
    /// ``link{i}`` per joint in the joint's frame (z along its axis) with its hinge or slide joint and
    /// the combined inertial of its bodies (the payload on the last), ``range`` from the limits,
    /// ``armature``, ``damping`` = viscous friction, ``frictionloss`` = Coulomb friction (MuJoCo's is a
    /// hard, constraint-based dry friction, not bravo7's smooth tanh), a ``<motor>`` per joint with
    /// ``ctrlrange`` ±effort limit, sites ``frame0..`` and ``tool``, and ``<option>`` with the medium's
    /// gravity, density and current (``wind``), SI units, world axes. In water, buoyancy is exact
    /// (a ``gravcomp`` body at each joint's centre of buoyancy); drag and added mass become MuJoCo's
    /// ellipsoid fluid model on the drag cylinders, which is not bravo7's (see docs/mujoco.md).
    fn to_mjcf(&self) -> String {
        self.model().to_mjcf()
    }

    /// An independent copy (its own medium, payload and friction settings).
    fn copy(&self) -> Self {
        Robot::new(Model::clone(&self.model()), self.notes.clone())
    }

    fn __repr__(&self) -> String {
        format!(
            "Robot(name={:?}, dof={}, joints={:?}, bodies={}, mass={:.3} kg)",
            self.model().name(),
            self.model().dof(),
            self.model().joints().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
            self.model().bodies().len(),
            self.model().total_mass()
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<Robot>() {
            Ok(o) => *self.model() == *o.get().model(),
            Err(_) => false,
        }
    }

    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Reduced<'py>> {
        let mut bytes = PICKLE_MAGIC.to_vec();
        bytes.extend(postcard::to_stdvec(&*self.model()).map_err(|e| ModelError::new_err(format!("cannot serialise the model: {e}")))?);
        let rebuild = py.import("bravo7._bravo7")?.getattr("_robot_from_bytes")?;
        Ok((rebuild, (PyBytes::new(py, &bytes), self.notes.clone())))
    }
}

/// What a pickled model's bytes start with: the format's name and version. The rest is the model
/// in postcard (a maintained serde format); the derived dynamic parameters are not in it and are
/// rebuilt, and the model is validated again, on load.
const PICKLE_MAGIC: &[u8] = b"bravo7-model/1\n";

/// Rebuilds a pickled Robot (validating the model again). `data` is the pickled payload (bytes,
/// bytearray or memoryview).
#[pyfunction]
pub fn _robot_from_bytes(data: &Bound<'_, PyAny>, notes: &Bound<'_, PyAny>) -> PyResult<Robot> {
    let notes: Vec<String> =
        if notes.is_instance_of::<pyo3::types::PyString>() { None } else { notes.extract().ok() }.ok_or_else(|| {
            crate::errors::InputTypeError::new_err(format!(
                "notes: expected a list of str, got {}",
                notes.get_type().name().map(|n| n.to_string()).unwrap_or_default()
            ))
        })?;
    let bytes: Vec<u8> = if let Ok(b) = data.cast::<PyBytes>() {
        b.as_bytes().to_vec()
    } else if data.is_instance_of::<pyo3::types::PyByteArray>() || data.is_instance_of::<pyo3::types::PyMemoryView>() {
        // Buffers only: `bytes(n)` of an int would allocate n bytes.
        data.py().import("builtins")?.getattr("bytes")?.call1((data,))?.extract::<Vec<u8>>()?
    } else {
        return Err(crate::errors::InputTypeError::new_err(format!(
            "data: expected the bytes of a pickled Robot (bytes, bytearray or memoryview), got {}",
            data.get_type().name().map(|n| n.to_string()).unwrap_or_default()
        )));
    };
    let Some(body) = bytes.strip_prefix(PICKLE_MAGIC) else {
        return Err(ModelError::new_err("data: not a pickled bravo7 Robot of this version (its header is missing or different)"));
    };
    let (model, rest): (Model, &[u8]) =
        postcard::take_from_bytes(body).map_err(|e| ModelError::new_err(format!("data: malformed pickled model: {e}")))?;
    if !rest.is_empty() {
        return Err(ModelError::new_err(format!("data: malformed pickled model: {} bytes after its end", rest.len())));
    }
    Ok(Robot::new(model.validated().map_err(core)?, notes))
}
