//! The `Robot` class: a model plus its workspace, with NumPy in and out.

use std::sync::{Arc, Mutex, RwLock};

use bravo7_core::jacobian::{tool_jacobian, JacobianFrame};
use bravo7_core::kinematics::{all_frame_poses_flat, forward_kinematics, frame_count, write_homogeneous};
use bravo7_core::model::dh::{DhConvention, DhRow, DhTable, RowKind};
use bravo7_core::dynamics::{self, params::{Hydrodynamics, JointFriction, Medium, Payload}};
use bravo7_core::ik;
use bravo7_core::model::{presets, urdf, Inertia, JointLimits, Model};
use nalgebra::Vector3;
use bravo7_core::{Data, Frame};
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};

use crate::convert::{any_vector, as_array, batch_shape, slice, transform, vector, Batch};
use crate::errors::{core, to_py, ModelError, ShapeError};

type Array1<'py> = Bound<'py, PyArray1<f64>>;
/// A core call `(model, data, q, qd, x) -> (dof,)` (RNEA, ABA) and its form with external wrenches.
type StateFn = for<'d> fn(&Model, &'d mut Data, &[f64], &[f64], &[f64]) -> bravo7_core::Result<&'d nalgebra::DVector<f64>>;
type StateWrenchFn = for<'d> fn(&Model, &'d mut Data, &[f64], &[f64], &[f64], &[nalgebra::Vector6<f64>]) -> bravo7_core::Result<&'d nalgebra::DVector<f64>>;
/// What `__reduce__` returns: the rebuilding function and its arguments.
type Reduced<'py> = (Bound<'py, PyAny>, (Bound<'py, PyBytes>, Vec<String>));

/// A serial manipulator model with its workspace.
///
/// Build one with ``Robot.thesis()``, ``Robot.bravo7()`` (the default model), ``Robot.bravo7_mk2()``,
/// ``Robot.preset(name)``, ``Robot.from_dh(...)`` or ``Robot.from_urdf(...)``. Units are SI (m, rad);
/// poses are 4 × 4 homogeneous ``world ← frame`` matrices; Jacobian rows are [linear; angular].
/// Its chain is fixed; its environment (medium, payload, friction, armature, hydrodynamics) changes
/// in place through the ``set_*`` methods (``copy()`` gives an independent robot). Thread-safe; pickles
/// to an equal Robot, environment included.
#[pyclass(module = "bravo7._bravo7", frozen)]
pub struct Robot {
    /// The model; setters (medium, payload, friction, ...) swap in a modified copy, so a call in
    /// progress keeps the model it started with.
    model: RwLock<Arc<Model>>,
    /// The model again with the workspace, behind one lock: a call takes a single uncontended lock.
    slot: Mutex<Slot>,
    /// Fixed for the robot's life (setters never change the chain).
    dof: usize,
    notes: Vec<String>,
}

struct Slot {
    model: Arc<Model>,
    data: Data,
}

impl Robot {
    fn new(model: Model, notes: Vec<String>) -> Self {
        let model = Arc::new(model);
        let slot = Mutex::new(Slot { model: model.clone(), data: Data::new(&model) });
        Robot { dof: model.dof(), model: RwLock::new(model), slot, notes }
    }

    /// The current model (for the other classes of the binding).
    pub(crate) fn current_model(&self) -> Arc<Model> {
        self.model()
    }

    /// The current model.
    fn model(&self) -> Arc<Model> {
        self.model.read().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Replaces the model by `f` applied to a copy of it (the workspace keeps its size: dof is fixed).
    fn update(&self, f: impl FnOnce(&mut Model) -> bravo7_core::Result<()>) -> PyResult<()> {
        let mut guard = self.model.write().unwrap_or_else(|e| e.into_inner());
        let mut m = Model::clone(&guard);
        f(&mut m).map_err(core)?;
        let m = Arc::new(m);
        *guard = m.clone();
        self.slot.lock().unwrap_or_else(|e| e.into_inner()).model = m;
        Ok(())
    }

    /// A joint-space call on `(q, qd, x)` returning a `(dof,)` vector, with optional external wrenches
    /// `(dof + 1, 6)` per state (RNEA and ABA).
    fn state_call<'py>(&self, py: Python<'py>, inputs: [(&str, &Bound<'py, PyAny>); 3], f_ext: Option<&Bound<'py, PyAny>>, plain: StateFn, with_wrenches: StateWrenchFn) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        match f_ext {
            None => self.map_configurations(py, inputs, &[n], |m, d, x, out| {
                out.copy_from_slice(plain(m, d, x[0], x[1], x[2])?.as_slice());
                Ok(())
            }),
            Some(w) => {
                let [a, b, c] = inputs.map(|(name, obj)| (name, obj, [n, 0]));
                self.map_items(py, [a, b, c, ("f_ext", w, [n + 1, 6])], &[n], |m, d, x, out| {
                    out.copy_from_slice(with_wrenches(m, d, x[0], x[1], x[2], &wrenches(x[3]))?.as_slice());
                    Ok(())
                })
            }
        }
    }

    /// Runs `f` with the model and this robot's workspace; a fresh workspace when another thread
    /// holds it.
    fn with_model_data<T>(&self, f: impl FnOnce(&Model, &mut Data) -> T) -> T {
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
    fn map_configurations<'py, const K: usize, F>(&self, py: Python<'py>, inputs: [(&str, &Bound<'py, PyAny>); K], item_shape: &[usize], kernel: F) -> PyResult<Bound<'py, PyAny>>
    where
        F: Fn(&Model, &mut Data, &[&[f64]; K], &mut [f64]) -> bravo7_core::Result<()> + Sync,
    {
        let n = self.dof;
        self.map_items(py, inputs.map(|(name, obj)| (name, obj, [n, 0])), item_shape, kernel)
    }

    /// [`Robot::map_configurations`] with an item shape per input: `[d, 0]` for a `(d,)` vector per
    /// configuration, `[r, c]` for an `(r, c)` matrix.
    fn map_items<'py, const K: usize, F>(&self, py: Python<'py>, inputs: [(&str, &Bound<'py, PyAny>, [usize; 2]); K], item_shape: &[usize], kernel: F) -> PyResult<Bound<'py, PyAny>>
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
                return Err(ShapeError::new_err(format!("{name}: expected the same shape as {first}, got {}", crate::convert::fmt_shape(a.shape()))));
            }
            rows = Some(this);
            views[k] = Some(a.readonly());
        }
        let slices: [&[f64]; K] = std::array::from_fn(|k| slice(views[k].as_ref().expect("every input was read")));
        let rows = rows.flatten();
        let dims = match rows {
            None => item_shape.to_vec(),
            Some(m) => [&[m][..], item_shape].concat(),
        };
        let out = PyArrayDyn::<f64>::zeros(py, dims, false);
        // SAFETY: `out` is new and C-contiguous; no Python code can see it until we return it.
        let buf = unsafe { out.as_slice_mut() }.expect("a new array is contiguous");
        match rows {
            None => self.with_model_data(|model, data| kernel(model, data, &slices, buf)).map_err(|e| to_py(e, None))?,
            Some(_) => {
                let item = item_shape.iter().product::<usize>().max(1);
                py.detach(|| {
                    self.with_model_data(|model, data| {
                        for (row, o) in buf.chunks_exact_mut(item).enumerate() {
                            let x: [&[f64]; K] = std::array::from_fn(|k| &slices[k][row * lengths[k]..(row + 1) * lengths[k]]);
                            kernel(model, data, &x, o).map_err(|e| (row, e))?;
                        }
                        Ok(())
                    })
                })
                .map_err(|(row, e)| to_py(e, Some(row)))?
            }
        }
        Ok(out.into_any())
    }


}

fn parse_frame(frame: &str) -> PyResult<JacobianFrame> {
    match frame {
        "world" => Ok(JacobianFrame::World),
        "tool" => Ok(JacobianFrame::Tool),
        other => Err(crate::errors::Bravo7Error::new_err(format!("frame: expected \"world\" or \"tool\", got {other:?}"))),
    }
}

/// The wrenches of a row-major `(dof + 1, 6)` slice.
fn wrenches(flat: &[f64]) -> Vec<nalgebra::Vector6<f64>> {
    flat.chunks_exact(6).map(nalgebra::Vector6::from_column_slice).collect()
}

/// Writes a square (column-major) matrix row-major into `out`.
fn write_square(m: &nalgebra::DMatrix<f64>, out: &mut [f64]) {
    let n = m.nrows();
    for r in 0..n {
        for c in 0..n {
            out[r * n + c] = m[(r, c)];
        }
    }
}

/// Writes a (column-major) nalgebra matrix row-major into `out`.
fn write_row_major(m: &nalgebra::Matrix6xX<f64>, out: &mut [f64]) {
    let cols = m.ncols();
    for r in 0..6 {
        for c in 0..cols {
            out[r * cols + c] = m[(r, c)];
        }
    }
}

fn pose_array<'py>(py: Python<'py>, pose: &nalgebra::IsometryMatrix3<f64>) -> Bound<'py, PyArray2<f64>> {
    let mut buf = [0.0; 16];
    write_homogeneous(pose, &mut buf);
    let out = PyArray2::<f64>::zeros(py, [4, 4], false);
    // SAFETY: `out` is a new, C-contiguous array that nothing else references yet.
    unsafe { out.as_slice_mut() }.expect("new array is contiguous").copy_from_slice(&buf);
    out
}

fn opt_vector(obj: Option<&Bound<'_, PyAny>>, what: &str, len: usize) -> PyResult<Option<Vec<f64>>> {
    obj.map(|o| vector(o, what, len)).transpose()
}

/// Like `vector`, but infinities are allowed (limits).
fn opt_limits(obj: Option<&Bound<'_, PyAny>>, what: &str, len: usize) -> PyResult<Option<Vec<f64>>> {
    let Some(o) = obj else { return Ok(None) };
    let v = any_vector(o, what)?;
    if v.len() != len {
        return Err(ShapeError::new_err(format!("{what}: expected shape ({len},), got ({},)", v.len())));
    }
    if let Some(i) = v.iter().position(|x| x.is_nan()) {
        return Err(crate::errors::NonFiniteError::new_err(format!("{what}: element [{i}] is NaN")));
    }
    Ok(Some(v))
}

#[pymethods]
impl Robot {
    /// The thesis's model (Table 6.2 and Appendix D), in SI, to reproduce its published numbers.
    #[staticmethod]
    fn thesis() -> PyResult<Self> {
        Ok(Robot::new(presets::thesis().map_err(core)?, vec![]))
    }

    /// The Reach Bravo 7 from the manufacturer's 2020 document (the default, physically faithful model).
    #[staticmethod]
    fn bravo7() -> PyResult<Self> {
        Ok(Robot::new(presets::bravo7().map_err(core)?, vec![]))
    }

    /// The Reach Bravo 7 MK2 from the manufacturer's 2022 (V2.0) document.
    #[staticmethod]
    fn bravo7_mk2() -> PyResult<Self> {
        Ok(Robot::new(presets::bravo7_mk2().map_err(core)?, vec![]))
    }

    /// A preset by name: "thesis", "bravo7" or "bravo7_mk2".
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        match presets::by_name(name) {
            Some(m) => Ok(Robot::new(m.map_err(core)?, vec![])),
            None => Err(ModelError::new_err(format!("name: expected one of {:?}, got {name:?}", presets::PRESET_NAMES))),
        }
    }

    /// A model from a DH table. Arrays have one entry per row (m, rad):
    ///
    /// - ``d``, ``a``, ``alpha``: the row parameters; ``offset``: θ offset of revolute rows, d offset
    ///   of prismatic rows, the constant θ of fixed rows (default 0);
    /// - ``joint_types``: a string or list of "R" (revolute), "P" (prismatic), "F" (fixed), default all "R";
    /// - ``convention``: "standard" (distal: Rz(θ) Tz(d) Tx(a) Rx(α)) or "modified" (Craig: Rx(α) Tx(a) Rz(θ) Tz(d));
    /// - ``base``, ``tool``: 4 × 4 transforms world ← frame 0 and last frame ← tool (default identity);
    /// - ``joint_names``, ``lower``, ``upper``, ``velocity_limit``, ``effort_limit``: one per moving
    ///   row (limits default to none, i.e. ±inf).
    #[staticmethod]
    #[pyo3(signature = (d, a, alpha, offset=None, joint_types=None, convention="standard", base=None, tool=None, joint_names=None, lower=None, upper=None, velocity_limit=None, effort_limit=None, name="dh"))]
    #[allow(clippy::too_many_arguments)]
    fn from_dh(
        d: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        alpha: &Bound<'_, PyAny>,
        offset: Option<&Bound<'_, PyAny>>,
        joint_types: Option<&Bound<'_, PyAny>>,
        convention: &str,
        base: Option<&Bound<'_, PyAny>>,
        tool: Option<&Bound<'_, PyAny>>,
        joint_names: Option<Vec<String>>,
        lower: Option<&Bound<'_, PyAny>>,
        upper: Option<&Bound<'_, PyAny>>,
        velocity_limit: Option<&Bound<'_, PyAny>>,
        effort_limit: Option<&Bound<'_, PyAny>>,
        name: &str,
    ) -> PyResult<Self> {
        let d = any_vector(d, "d")?;
        let rows = d.len();
        crate::convert::finite(&d, "d")?;
        let a = vector(a, "a", rows)?;
        let alpha = vector(alpha, "alpha", rows)?;
        let offset = opt_vector(offset, "offset", rows)?.unwrap_or_else(|| vec![0.0; rows]);
        let kinds: Vec<RowKind> = match joint_types {
            None => vec![RowKind::Revolute; rows],
            Some(t) => {
                let letters: Vec<String> = match t.extract::<String>() {
                    Ok(s) => s.chars().map(String::from).collect(),
                    Err(_) => t.extract::<Vec<String>>()?,
                };
                if letters.len() != rows {
                    return Err(ShapeError::new_err(format!("joint_types: expected {rows} entries, got {}", letters.len())));
                }
                letters
                    .iter()
                    .map(|l| match l.to_ascii_uppercase().as_str() {
                        "R" => Ok(RowKind::Revolute),
                        "P" => Ok(RowKind::Prismatic),
                        "F" => Ok(RowKind::Fixed),
                        other => Err(ModelError::new_err(format!("joint_types: expected \"R\", \"P\" or \"F\", got {other:?}"))),
                    })
                    .collect::<PyResult<_>>()?
            }
        };
        let convention = match convention {
            "standard" => DhConvention::Standard,
            "modified" => DhConvention::Modified,
            other => return Err(ModelError::new_err(format!("convention: expected \"standard\" or \"modified\", got {other:?}"))),
        };
        let table_rows = (0..rows)
            .map(|i| match kinds[i] {
                RowKind::Revolute => DhRow::revolute(d[i], offset[i], a[i], alpha[i]),
                RowKind::Prismatic => DhRow { d: d[i] + offset[i], ..DhRow::prismatic(0.0, 0.0, a[i], alpha[i]) },
                RowKind::Fixed => DhRow::fixed(d[i], offset[i], a[i], alpha[i]),
            })
            .collect();
        let mut table = DhTable::new(name, convention, table_rows);
        let moving = table.dof();
        if let Some(b) = base {
            table.base = transform(b, "base")?;
        }
        if let Some(t) = tool {
            table.tool = transform(t, "tool")?;
        }
        table.joint_names = joint_names;
        let lo = opt_limits(lower, "lower", moving)?;
        let hi = opt_limits(upper, "upper", moving)?;
        let ve = opt_limits(velocity_limit, "velocity_limit", moving)?;
        let ef = opt_limits(effort_limit, "effort_limit", moving)?;
        if lo.is_some() || hi.is_some() || ve.is_some() || ef.is_some() {
            let pick = |v: &Option<Vec<f64>>, i: usize, default: f64| v.as_ref().map_or(default, |v| v[i]);
            table.limits = Some(
                (0..moving)
                    .map(|i| JointLimits {
                        lower: pick(&lo, i, f64::NEG_INFINITY),
                        upper: pick(&hi, i, f64::INFINITY),
                        velocity: pick(&ve, i, f64::INFINITY),
                        effort: pick(&ef, i, f64::INFINITY),
                    })
                    .collect(),
            );
        }
        Ok(Robot::new(table.build().map_err(core)?, vec![]))
    }

    /// A model from URDF: ``source`` is a file path or the XML text itself. ``base_link`` defaults to
    /// the root link, ``tip_link`` (the tool frame) to the only leaf below the base. What the reader
    /// had to interpret is listed in ``import_notes``.
    #[staticmethod]
    #[pyo3(signature = (source, base_link=None, tip_link=None))]
    fn from_urdf(py: Python<'_>, source: &Bound<'_, PyAny>, base_link: Option<&str>, tip_link: Option<&str>) -> PyResult<Self> {
        let text: String = if let Ok(s) = source.extract::<String>() {
            s
        } else {
            // os.PathLike
            let fspath = py.import("os")?.getattr("fspath")?.call1((source,))?;
            fspath.extract::<String>()?
        };
        let import = if text.trim_start().starts_with('<') {
            urdf::import_urdf_str(&text, base_link, tip_link)
        } else {
            urdf::import_urdf_file(&text, base_link, tip_link)
        }
        .map_err(core)?;
        Ok(Robot::new(import.model, import.notes))
    }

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
        d.set_item("convention", match t.convention {
            DhConvention::Standard => "standard",
            DhConvention::Modified => "modified",
        })?;
        d.set_item("d", PyArray1::from_vec(py, t.rows.iter().map(|r| r.d).collect()))?;
        d.set_item("theta", PyArray1::from_vec(py, t.rows.iter().map(|r| r.theta).collect()))?;
        d.set_item("a", PyArray1::from_vec(py, t.rows.iter().map(|r| r.a).collect()))?;
        d.set_item("alpha", PyArray1::from_vec(py, t.rows.iter().map(|r| r.alpha).collect()))?;
        let kinds: String = t.rows.iter().map(|r| match r.kind {
            RowKind::Revolute => 'R',
            RowKind::Prismatic => 'P',
            RowKind::Fixed => 'F',
        }).collect();
        d.set_item("joint_types", kinds)?;
        Ok(Some(d))
    }

    /// Notes from the URDF reader (empty for other models).
    #[getter]
    fn import_notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// Tool pose for ``q``: ``(4, 4)`` for ``q`` of shape ``(dof,)``, ``(N, 4, 4)`` for ``(N, dof)``
    /// (world ← tool, m). Batches release the GIL.
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.map_configurations(py, [("q", q)], &[4, 4], |model, data, x, out| {
            write_homogeneous(forward_kinematics(model, data, x[0])?, out);
            Ok(())
        })
    }

    /// World poses of every frame for ``q``: ``(dof + 2, 4, 4)`` (or ``(N, dof + 2, 4, 4)``), in the
    /// order frame {0} (base), link frames {1}..{dof}, tool.
    fn fk_all<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let frames = frame_count(&self.model());
        self.map_configurations(py, [("q", q)], &[frames, 4, 4], |model, data, x, out| {
            all_frame_poses_flat(model, data, x[0], out)
        })
    }

    /// Geometric Jacobian of the tool frame, rows [linear; angular]: ``(6, dof)`` for ``q`` of shape
    /// ``(dof,)``, ``(N, 6, dof)`` for ``(N, dof)``. ``frame="world"``: world axes at the tool origin
    /// (jacob0, LOCAL_WORLD_ALIGNED); ``frame="tool"``: tool axes (jacobe, LOCAL).
    #[pyo3(signature = (q, frame="world"))]
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, frame: &str) -> PyResult<Bound<'py, PyAny>> {
        let frame = parse_frame(frame)?;
        let n = self.dof;
        self.map_configurations(py, [("q", q)], &[6, n], |model, data, x, out| {
            write_row_major(tool_jacobian(model, data, x[0], frame)?, out);
            Ok(())
        })
    }

    /// Model joint variables from the arm's own readings (encoders, Reach protocol), shape (dof,):
    /// ``q = sign · reading + offset`` (see ``encoder_map``).
    fn encoder_to_q<'py>(&self, py: Python<'py>, reading: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let model = self.model();
        let map = encoder_map(&model)?;
        let r = vector(reading, "reading", self.dof)?;
        let mut q = vec![0.0; r.len()];
        map.to_model(&r, &mut q).map_err(core)?;
        Ok(PyArray1::from_vec(py, q))
    }

    /// The arm's own readings for model variables ``q`` (inverse of ``encoder_to_q``).
    fn q_to_encoder<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let model = self.model();
        let map = encoder_map(&model)?;
        let q = vector(q, "q", self.dof)?;
        let mut r = vec![0.0; q.len()];
        map.to_reading(&q, &mut r).map_err(core)?;
        Ok(PyArray1::from_vec(py, r))
    }

    /// The encoder map as ``(sign, offset)`` arrays, or None.
    #[getter]
    fn encoder_map<'py>(&self, py: Python<'py>) -> Option<(Array1<'py>, Array1<'py>)> {
        self.model().encoder().map(|m| (PyArray1::from_slice(py, &m.sign), PyArray1::from_slice(py, &m.offset)))
    }

    /// World pose of link frame ``i`` (1..dof), 0 for the base frame, or dof + 1 for the tool, at ``q``.
    fn frame_pose<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, i: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let model = self.model();
        let n = model.dof();
        let q = vector(q, "q", n)?;
        let frame = match i {
            0 => Frame::Base,
            i if i <= n => Frame::Link(i - 1),
            i if i == n + 1 => Frame::Tool,
            _ => return Err(ShapeError::new_err(format!("i: expected a frame index in 0..={}, got {i}", n + 1))),
        };
        let pose = self.with_model_data(|model, data| -> bravo7_core::Result<_> {
            forward_kinematics(model, data, &q)?;
            Ok(data.frame_pose(model, frame))
        }).map_err(core)?;
        Ok(pose_array(py, &pose))
    }

    // ---- dynamics -------------------------------------------------------------------------------

    /// Inverse dynamics (RNEA): joint torques ``(dof,)`` (N·m) for ``q``, ``qd``, ``qdd`` (rad, rad/s,
    /// rad/s²), or ``(N, dof)`` for ``(N, dof)`` inputs, with the robot's medium (gravity, buoyancy,
    /// drag, added mass, current), payload, friction and armature. ``f_ext``: optional external
    /// wrenches on the arm, shape ``(dof + 1, 6)`` (or ``(N, dof + 1, 6)``), rows ``[force; torque]``
    /// (N, N·m) in world axes: rows 0..dof−1 at the origins of link frames 1..dof, the last at the
    /// tool origin.
    #[pyo3(signature = (q, qd, qdd, f_ext=None))]
    fn rnea<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>, qdd: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        self.state_call(py, [("q", q), ("qd", qd), ("qdd", qdd)], f_ext, dynamics::rnea, dynamics::rnea_with_wrenches)
    }

    /// Forward dynamics (ABA): joint accelerations ``(dof,)`` (rad/s²) for ``q``, ``qd`` and joint
    /// torques ``tau``; ``f_ext`` as for ``rnea``. Batches ``(N, dof)`` release the GIL.
    #[pyo3(signature = (q, qd, tau, f_ext=None))]
    fn aba<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        self.state_call(py, [("q", q), ("qd", qd), ("tau", tau)], f_ext, dynamics::aba, dynamics::aba_with_wrenches)
    }

    /// Alias of ``aba``.
    #[pyo3(signature = (q, qd, tau, f_ext=None))]
    fn forward_dynamics<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>, tau: &Bound<'py, PyAny>, f_ext: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyAny>> {
        self.aba(py, q, qd, tau, f_ext)
    }

    /// Joint-space mass matrix ``(dof, dof)`` (or ``(N, dof, dof)``), symmetric, kg·m², including
    /// added mass and armature.
    fn mass_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, [("q", q)], &[n, n], |m, d, x, out| {
            // Symmetric: column-major storage is also row-major.
            out.copy_from_slice(dynamics::mass_matrix(m, d, x[0])?.as_slice());
            Ok(())
        })
    }

    /// Coriolis matrix ``C(q, qd)`` ``(dof, dof)`` of the conservative dynamics (no current, drag or
    /// friction): ``C @ qd`` is the velocity-product torque and ``dM/dt − 2C`` is skew-symmetric.
    fn coriolis_matrix<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, [("q", q), ("qd", qd)], &[n, n], |m, d, x, out| {
            write_square(dynamics::coriolis_matrix(m, d, x[0], x[1])?, out);
            Ok(())
        })
    }

    /// Holding torque against gravity and buoyancy ``g(q)``, ``(dof,)`` N·m (``rnea(q, 0, 0)`` in still
    /// water).
    fn gravity_torque<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, [("q", q)], &[n], |m, d, x, out| {
            out.copy_from_slice(dynamics::gravity_torque(m, d, x[0])?.as_slice());
            Ok(())
        })
    }

    /// ``rnea(q, qd, 0)``: Coriolis, centrifugal, gravity, buoyancy, drag and friction torques, ``(dof,)``.
    fn nonlinear_effects<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, [("q", q), ("qd", qd)], &[n], |m, d, x, out| {
            out.copy_from_slice(dynamics::nonlinear_effects(m, d, x[0], x[1])?.as_slice());
            Ok(())
        })
    }

    /// Kinetic and potential (gravity + buoyancy) energy, J: a tuple of two floats, or of two ``(N,)``
    /// arrays for a batch.
    fn energy<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let both = self.map_configurations(py, [("q", q), ("qd", qd)], &[2], |m, d, x, out| {
            let e = dynamics::energy(m, d, x[0], x[1])?;
            out.copy_from_slice(&[e.kinetic, e.potential]);
            Ok(())
        })?;
        let both = both.cast_into::<PyArrayDyn<f64>>()?;
        if both.ndim() == 1 {
            let e = both.readonly();
            let e = slice(&e);
            return Ok((e[0].into_pyobject(py)?.into_any(), e[1].into_pyobject(py)?.into_any()));
        }
        let ellipsis = py.eval(c"...", None, None)?;
        let kinetic = both.get_item((ellipsis.clone(), 0))?;
        let potential = both.get_item((ellipsis, 1))?;
        Ok((kinetic, potential))
    }

    /// ``J̇ qd``: the tool's acceleration at zero joint acceleration, ``(6,)`` rows [linear; angular] in
    /// world axes at the tool origin (m/s², rad/s²); no gravity.
    fn tool_acceleration_bias<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, qd: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        self.map_configurations(py, [("q", q), ("qd", qd)], &[6], |m, d, x, out| {
            out.copy_from_slice(dynamics::tool_acceleration_bias(m, d, x[0], x[1])?.as_slice());
            Ok(())
        })
    }

    // ---- environment ----------------------------------------------------------------------------

    /// Sets the medium: ``"air"`` (default; no buoyancy, drag or added mass), ``"fresh_water"``
    /// (1000 kg/m³), ``"sea_water"`` (1025 kg/m³), or ``density=`` (kg/m³); ``gravity`` (m/s², world,
    /// default (0, 0, −9.81)) and a uniform ``current`` (m/s, world, default 0).
    #[pyo3(signature = (medium=None, *, density=None, gravity=None, current=None))]
    fn set_medium(&self, medium: Option<&str>, density: Option<f64>, gravity: Option<&Bound<'_, PyAny>>, current: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let mut m = match (medium, density) {
            (Some(_), Some(_)) => return Err(ModelError::new_err("set_medium: give a medium name or a density, not both")),
            (Some("air"), None) => Medium::air(),
            (Some("fresh_water"), None) => Medium::fresh_water(),
            (Some("sea_water"), None) => Medium::sea_water(),
            (Some(other), None) => return Err(ModelError::new_err(format!("medium: expected \"air\", \"fresh_water\" or \"sea_water\", got {other:?}"))),
            (None, Some(rho)) => Medium::with_density(rho),
            (None, None) => self.model().environment().medium,
        };
        if let Some(g) = gravity {
            m.gravity = Vector3::from_vec(vector(g, "gravity", 3)?);
        }
        if let Some(c) = current {
            m.current = Vector3::from_vec(vector(c, "current", 3)?);
        }
        self.update(|model| model.set_medium(m))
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
    /// ``center_of_buoyancy`` (m, tool frame, default the COM). Changes the model in place.
    #[pyo3(signature = (mass, com=None, inertia=None, volume=0.0, center_of_buoyancy=None))]
    fn set_payload(&self, mass: f64, com: Option<&Bound<'_, PyAny>>, inertia: Option<&Bound<'_, PyAny>>, volume: f64, center_of_buoyancy: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let com = com.map(|c| vector(c, "com", 3)).transpose()?.map_or(Vector3::zeros(), Vector3::from_vec);
        let tensor = match inertia {
            None => nalgebra::Matrix3::zeros(),
            Some(i) => {
                let a = as_array(i, "inertia")?;
                if a.shape() != [3, 3] {
                    return Err(ShapeError::new_err(format!("inertia: expected shape (3, 3), got {}", crate::convert::fmt_shape(a.shape()))));
                }
                let r = a.readonly();
                nalgebra::Matrix3::from_row_slice(slice(&r))
            }
        };
        let cob = center_of_buoyancy.map(|c| vector(c, "center_of_buoyancy", 3)).transpose()?.map_or(com, Vector3::from_vec);
        let payload = Payload { inertia: Inertia::new(mass, com, tensor), volume, center_of_buoyancy: cob };
        self.update(|model| model.set_payload(Some(payload)))
    }

    /// Removes the payload.
    fn clear_payload(&self) -> PyResult<()> {
        self.update(|model| model.set_payload(None))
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
    fn set_friction(&self, coulomb: &Bound<'_, PyAny>, viscous: &Bound<'_, PyAny>, smoothing_velocity: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let n = self.dof;
        let c = vector(coulomb, "coulomb", n)?;
        let v = vector(viscous, "viscous", n)?;
        let s = opt_vector(smoothing_velocity, "smoothing_velocity", n)?.unwrap_or_else(|| vec![JointFriction::NONE.smoothing_velocity; n]);
        let friction = (0..n).map(|i| JointFriction { coulomb: c[i], viscous: v[i], smoothing_velocity: s[i] }).collect();
        self.update(|model| model.set_friction(friction))
    }

    /// Switches joint friction on or off (its parameters are kept).
    fn set_friction_enabled(&self, enabled: bool) -> PyResult<()> {
        self.update(|model| model.set_friction_enabled(enabled))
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
    fn set_hydrodynamics(&self, index: usize, center: Option<&Bound<'_, PyAny>>, axis: Option<&Bound<'_, PyAny>>, length: Option<f64>, radius: Option<f64>, drag_normal: Option<f64>, drag_axial: Option<f64>, drag_linear: Option<f64>, added_mass: Option<f64>, remove: bool) -> PyResult<()> {
        let model = self.model();
        let Some(body) = model.bodies().get(index) else {
            return Err(ShapeError::new_err(format!("index: expected a body index in 0..{}, got {index}", model.bodies().len())));
        };
        if remove {
            return self.update(|m| m.set_hydrodynamics(index, None));
        }
        let center = center.map(|c| vector(c, "center", 3)).transpose()?.map(Vector3::from_vec);
        let axis = axis.map(|c| vector(c, "axis", 3)).transpose()?.map(Vector3::from_vec);
        let mut h = match (body.hydrodynamics, center, axis, length, radius) {
            (Some(h), ..) => h,
            (None, Some(c), Some(a), Some(l), Some(r)) => Hydrodynamics::cylinder(c, a, l, r),
            (None, ..) => return Err(ModelError::new_err(format!("body {index} has no hydrodynamic cylinder: give center, axis, length and radius"))),
        };
        if let Some(c) = center { h.center = c; }
        if let Some(a) = axis { h.axis = a; }
        if let Some(l) = length { h.length = l; }
        if let Some(r) = radius { h.radius = r; }
        if let Some(x) = drag_normal { h.drag_normal = x; }
        if let Some(x) = drag_axial { h.drag_axial = x; }
        if let Some(x) = drag_linear { h.drag_linear = x; }
        if let Some(x) = added_mass { h.added_mass = x; }
        self.update(|m| m.set_hydrodynamics(index, Some(h)))
    }

    /// Inverse kinematics of the tool frame: ``q`` such that ``fk(q)`` reaches ``target`` (a 4 × 4 rigid
    /// transform, world ← tool, m) on the masked task axes, from ``q0`` (default: mid-range of the
    /// limits). ``mask`` and ``weights``: 6 values for ``[x, y, z, rx, ry, rz]`` in world axes.
    /// Returns an ``IkResult`` (``q``, ``converged``, ``iterations``, ``restarts``, ``pos_err`` m,
    /// ``rot_err`` rad); an unreachable target gives ``converged=False`` and the best ``q`` found.
    /// When the attempt from ``q0`` fails, restarts continue until ``candidates`` solutions are found
    /// and the one nearest ``q0`` is returned. The GIL is released while solving.
    #[pyo3(signature = (target, q0=None, *, position_tolerance=1e-6, orientation_tolerance=1e-6, max_iterations=100, max_restarts=50, candidates=2, mask=None, weights=None, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik(&self, py: Python<'_>, target: &Bound<'_, PyAny>, q0: Option<&Bound<'_, PyAny>>, position_tolerance: f64, orientation_tolerance: f64, max_iterations: usize, max_restarts: usize, candidates: usize, mask: Option<Vec<bool>>, weights: Option<&Bound<'_, PyAny>>, seed: u64) -> PyResult<IkResult> {
        let model = self.model();
        let n = self.dof;
        let target = transform(target, "target")?;
        let q0 = match q0 {
            Some(q) => vector(q, "q0", n)?,
            None => model.mid_range(),
        };
        let options = ik::IkOptions { candidates, ..ik_options(position_tolerance, orientation_tolerance, max_iterations, max_restarts, mask, weights, seed)? };
        let mut q = vec![0.0; n];
        let report = py.detach(|| self.with_model_data(|m, d| ik::solve(m, d, &target, &q0, &mut q, &options))).map_err(core)?;
        Ok(IkResult { q, converged: report.converged, iterations: report.iterations, restarts: report.restarts, pos_err: report.position_error, rot_err: report.orientation_error })
    }

    /// IK for ``targets`` of shape ``(N, 4, 4)``: returns ``(q, converged, pos_err, rot_err)`` with shapes
    /// ``(N, dof)``, ``(N,)``, ``(N,)``, ``(N,)``. ``q0``: ``(dof,)`` for all or ``(N, dof)``; default
    /// mid-range. ``warm_start=True`` starts each target from the previous solution (a trajectory, solved
    /// in order); otherwise the targets are spread over ``threads`` threads (0: all cores). Target k uses
    /// seed ``seed + k``, so results do not depend on the number of threads. The GIL is released.
    #[pyo3(signature = (targets, q0=None, *, warm_start=false, threads=0, position_tolerance=1e-6, orientation_tolerance=1e-6, max_iterations=100, max_restarts=50, candidates=2, mask=None, weights=None, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik_batch<'py>(&self, py: Python<'py>, targets: &Bound<'py, PyAny>, q0: Option<&Bound<'py, PyAny>>, warm_start: bool, threads: usize, position_tolerance: f64, orientation_tolerance: f64, max_iterations: usize, max_restarts: usize, candidates: usize, mask: Option<Vec<bool>>, weights: Option<&Bound<'py, PyAny>>, seed: u64) -> PyResult<IkBatch<'py>> {
        let model = self.model();
        let n = self.dof;
        let targets = crate::convert::transforms(targets, "targets")?;
        let count = targets.len();
        let q0 = match q0 {
            None => model.mid_range(),
            Some(q) => {
                let a = as_array(q, "q0")?;
                match batch_shape(a.shape(), &[n], "q0")? {
                    Batch::Single => vector(q, "q0", n)?,
                    Batch::Many(m) if m == count => {
                        let r = a.readonly();
                        slice(&r).to_vec()
                    }
                    Batch::Many(m) => return Err(ShapeError::new_err(format!("q0: expected ({n},) or ({count}, {n}), got ({m}, {n})"))),
                }
            }
        };
        let options = ik::IkOptions { candidates, ..ik_options(position_tolerance, orientation_tolerance, max_iterations, max_restarts, mask, weights, seed)? };
        let mut q = vec![0.0; count * n];
        let empty = ik::IkReport { converged: false, iterations: 0, restarts: 0, position_error: 0.0, orientation_error: 0.0 };
        let mut reports = vec![empty; count];
        py.detach(|| ik::solve_batch(&model, &targets, &q0, warm_start, &options, threads, &mut q, &mut reports)).map_err(core)?;
        let q = PyArray1::from_vec(py, q).reshape([count, n])?;
        let converged = PyArray1::from_vec(py, reports.iter().map(|r| r.converged).collect::<Vec<bool>>());
        let pos = PyArray1::from_vec(py, reports.iter().map(|r| r.position_error).collect::<Vec<f64>>());
        let rot = PyArray1::from_vec(py, reports.iter().map(|r| r.orientation_error).collect::<Vec<f64>>());
        Ok((q.into_any(), converged, pos, rot))
    }

    /// The distinct solutions for one ``target`` (elbow up/down, wrist flips, ...): ``attempts`` solves
    /// from seeded random configurations (the first from ``q0``), kept when converged and more than
    /// ``min_distance`` (rad, largest joint difference) from the others; shape ``(M, dof)``, nearest to
    /// ``q0`` first.
    #[pyo3(signature = (target, q0=None, *, attempts=100, min_distance=1e-3, position_tolerance=1e-6, orientation_tolerance=1e-6, max_iterations=100, mask=None, weights=None, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik_all<'py>(&self, py: Python<'py>, target: &Bound<'py, PyAny>, q0: Option<&Bound<'py, PyAny>>, attempts: usize, min_distance: f64, position_tolerance: f64, orientation_tolerance: f64, max_iterations: usize, mask: Option<Vec<bool>>, weights: Option<&Bound<'py, PyAny>>, seed: u64) -> PyResult<Bound<'py, PyAny>> {
        let model = self.model();
        let n = self.dof;
        let target = transform(target, "target")?;
        let q0 = match q0 {
            Some(q) => vector(q, "q0", n)?,
            None => model.mid_range(),
        };
        let options = ik_options(position_tolerance, orientation_tolerance, max_iterations, 0, mask, weights, seed)?;
        let sols = py.detach(|| self.with_model_data(|m, d| ik::solve_all(m, d, &target, &q0, attempts, min_distance, &options))).map_err(core)?;
        let flat: Vec<f64> = sols.iter().flatten().copied().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([sols.len(), n])?.into_any())
    }

    /// Simulates from ``q0``, ``qd0`` (``(dof,)`` rad, rad/s) for ``t_end`` seconds and returns a
    /// ``Simulation`` sampled every ``dt`` (s): ``t``, ``q``, ``qd``, ``tau`` (and ``energy`` in J
    /// with ``energy=True``); it unpacks as ``t, q, qd, tau``.
    ///
    /// ``controller``: ``None`` (zero torque), a built-in controller (``ConstantTorque``,
    /// ``PDGravity``, ``ComputedTorque``, ``JointImpedance``: the loop runs in Rust with the GIL
    /// released), or a callable ``f(t, q, qd) -> tau`` (called once per period, and once more at the
    /// final state for the last row of ``tau``, with the GIL held: about 2 µs per call on top). The
    /// torque is held over each period of ``dt``; the last sample is at ``round(t_end / dt) · dt``.
    /// ``integrator``: ``"rk4"``, ``"semi_implicit_euler"``, ``"implicit_euler"`` (implicit in the
    /// joint friction: for ``bravo7_mk2``'s stiff actuator friction) or ``"dormand_prince"``
    /// (adaptive, with ``rtol`` and ``atol``). ``joint_limits``: ``"hard_stop"`` (inelastic end stops; ``q0`` must be
    /// within the limits) or ``"ignore"``. ``saturate`` clips torques to the effort limits (counted in
    /// ``saturated_periods``). A non-finite state or a joint faster than ``max_speed`` raises
    /// ``DivergenceError`` with the time.
    #[pyo3(signature = (q0, qd0, t_end, *, dt=1e-3, controller=None, integrator="rk4", rtol=1e-8, atol=1e-10, joint_limits="hard_stop", saturate=true, max_speed=1e3, energy=false))]
    #[allow(clippy::too_many_arguments)]
    fn simulate(&self, py: Python<'_>, q0: &Bound<'_, PyAny>, qd0: &Bound<'_, PyAny>, t_end: f64, dt: f64, controller: Option<&Bound<'_, PyAny>>, integrator: &str, rtol: f64, atol: f64, joint_limits: &str, saturate: bool, max_speed: f64, energy: bool) -> PyResult<crate::sim::Simulation> {
        let model = self.model();
        let n = self.dof;
        let (q0, qd0) = (vector(q0, "q0", n)?, vector(qd0, "qd0", n)?);
        let options = crate::sim::options(dt, integrator, rtol, atol, joint_limits, saturate, max_speed, energy)?;
        let result = crate::sim::run(py, &model, &q0, &qd0, t_end, controller, &options)?;
        Ok(crate::sim::Simulation { result, dof: n })
    }

    /// A straight line of the tool from its pose at ``q_start`` to ``goal`` (4 × 4, world ← tool) in
    /// ``duration`` seconds, orientation turning about one fixed axis, both with a quintic time
    /// scaling (at rest at both ends), solved by IK warm-started sample to sample every ``dt``.
    /// Returns a ``SampledPath``; raises ``TrajectoryError`` naming the sample where the line leaves
    /// the workspace or the limits, passes a singularity (smallest singular value of the Jacobian
    /// below ``min_singular_value``) or needs a joint beyond its velocity limit.
    #[pyo3(signature = (q_start, goal, duration, *, dt=1e-3, min_singular_value=1e-3, position_tolerance=1e-6, orientation_tolerance=1e-6))]
    #[allow(clippy::too_many_arguments)]
    fn cartesian_line(&self, py: Python<'_>, q_start: &Bound<'_, PyAny>, goal: &Bound<'_, PyAny>, duration: f64, dt: f64, min_singular_value: f64, position_tolerance: f64, orientation_tolerance: f64) -> PyResult<crate::sim::SampledPath> {
        let model = self.model();
        let q_start = vector(q_start, "q_start", self.dof)?;
        let goal = transform(goal, "goal")?;
        let ik = ik::IkOptions { position_tolerance, orientation_tolerance, ..Default::default() };
        let options = bravo7_core::sim::LineOptions { dt, min_singular_value, ik };
        let inner = py.detach(|| {
            let mut data = Data::new(&model);
            bravo7_core::sim::cartesian_line(&model, &mut data, &q_start, &goal, duration, &options)
        }).map_err(core)?;
        Ok(crate::sim::SampledPath { inner })
    }

    /// Sets every joint's armature (rotor inertia reflected to the joint), ``(dof,)`` kg·m².
    fn set_armature(&self, armature: &Bound<'_, PyAny>) -> PyResult<()> {
        let a = vector(armature, "armature", self.model().dof())?;
        self.update(|model| model.set_armature(a))
    }

    /// The armature, ``(dof,)`` kg·m².
    #[getter]
    fn armature<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.model().environment().armature.clone())
    }

    /// The model as URDF text: kinematics, limits and inertials in URDF's conventions (inertia about
    /// the COM, standard product signs), with links ``base_link``, ``link1..``, ``frame0..`` and ``tool``.
    /// Buoyancy, drag and friction have no URDF element and are not written.
    fn to_urdf(&self) -> String {
        self.model().to_urdf()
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
        let bytes = bincode::serialize(&*self.model()).map_err(|e| ModelError::new_err(format!("cannot serialise the model: {e}")))?;
        let rebuild = py.import("bravo7._bravo7")?.getattr("_robot_from_bytes")?;
        Ok((rebuild, (PyBytes::new(py, &bytes), self.notes.clone())))
    }
}

/// The model's encoder map, or an error naming the model.
fn encoder_map(model: &Model) -> PyResult<&bravo7_core::model::EncoderMap> {
    model.encoder().ok_or_else(|| ModelError::new_err(format!("model {:?} has no encoder map", model.name())))
}

/// What `ik_batch` returns: solutions, flags, position and orientation errors.
type IkBatch<'py> = (Bound<'py, PyAny>, Bound<'py, PyArray1<bool>>, Array1<'py>, Array1<'py>);

/// Solver options from the Python keywords.
fn ik_options(position_tolerance: f64, orientation_tolerance: f64, max_iterations: usize, max_restarts: usize, mask: Option<Vec<bool>>, weights: Option<&Bound<'_, PyAny>>, seed: u64) -> PyResult<ik::IkOptions> {
    let mask = match mask {
        None => [true; 6],
        Some(m) => m.try_into().map_err(|m: Vec<bool>| ShapeError::new_err(format!("mask: expected 6 values, got {}", m.len())))?,
    };
    let weights: [f64; 6] = match weights {
        None => [1.0; 6],
        Some(w) => vector(w, "weights", 6)?.try_into().expect("checked length"),
    };
    Ok(ik::IkOptions { position_tolerance, orientation_tolerance, max_iterations, max_restarts, mask, weights, seed, ..Default::default() })
}

/// The outcome of ``Robot.ik``.
#[pyclass(module = "bravo7._bravo7", frozen)]
pub struct IkResult {
    q: Vec<f64>,
    /// True when the masked errors are within the tolerances.
    #[pyo3(get)]
    converged: bool,
    /// Iterations over all attempts.
    #[pyo3(get)]
    iterations: usize,
    /// Restarts used.
    #[pyo3(get)]
    restarts: usize,
    /// Masked position error, m.
    #[pyo3(get)]
    pos_err: f64,
    /// Masked orientation error, rad.
    #[pyo3(get)]
    rot_err: f64,
}

#[pymethods]
impl IkResult {
    /// The solution (or the best configuration found), shape (dof,), rad or m.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.q)
    }

    fn __repr__(&self) -> String {
        format!("IkResult(converged={}, iterations={}, restarts={}, pos_err={:.3e}, rot_err={:.3e}, q={:?})", if self.converged { "True" } else { "False" }, self.iterations, self.restarts, self.pos_err, self.rot_err, self.q)
    }
}

/// Rebuilds a pickled Robot (validating the model again).
#[pyfunction]
pub fn _robot_from_bytes(data: &[u8], notes: Vec<String>) -> PyResult<Robot> {
    let model: Model = bincode::deserialize(data).map_err(|e| ModelError::new_err(format!("malformed pickled model: {e}")))?;
    Ok(Robot::new(model.validated().map_err(core)?, notes))
}
