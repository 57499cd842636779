//! The derivatives of the dynamics as `Robot` methods: RNEA's and ABA's, `M⁻¹`, `∂g/∂q`, and the
//! linearisation of one simulator step. Each computes its matrices into one array per call (one
//! item of a batch) and returns views of it, so `out=` is one array as for every other call.

use bravo7_core::dynamics;
use bravo7_core::model::Model;
use bravo7_core::sim::{step_derivatives, Integrator};
use bravo7_core::Data;
use nalgebra::DMatrix;
use pyo3::prelude::*;
use pyo3::types::{PyEllipsis, PySlice, PyTuple};

use crate::convert::write_row_major;
use crate::robot::Robot;

/// The three `(…, dof, dof)` views `all[..., k, :, :]` of a `(…, 3, dof, dof)` result.
fn three_views<'py>(py: Python<'py>, all: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyTuple>> {
    let full = PySlice::full(py);
    let views = (0..3).map(|k| all.get_item((PyEllipsis::get(py), k, full.clone(), full.clone()))).collect::<PyResult<Vec<_>>>()?;
    PyTuple::new(py, views)
}

/// A triple kernel: one state's inputs, and the three `dof × dof` matrices it yields (borrowed
/// from the workspace) handed to `emit`.
type TripleKernel = fn(&Model, &mut Data, &[f64], &[f64], &[f64], &mut dyn FnMut([&DMatrix<f64>; 3])) -> bravo7_core::Result<()>;

/// A single state's three matrices as three new arrays, when every input is 1-D and no `out` is
/// given (`None` otherwise: the batch path then runs): no views to make, no write borrows to
/// register.
fn single_triple<'py>(
    robot: &Robot,
    py: Python<'py>,
    inputs: [(&str, &Bound<'py, PyAny>); 3],
    out: Option<&Bound<'py, PyAny>>,
    kernel: TripleKernel,
) -> PyResult<Option<Bound<'py, PyTuple>>> {
    if out.is_some() {
        return Ok(None);
    }
    let n = robot.dof;
    let mut values: [Vec<f64>; 3] = Default::default();
    for (k, (name, obj)) in inputs.iter().enumerate() {
        let a = crate::convert::as_array(obj, name)?;
        let shape = numpy::PyUntypedArrayMethods::shape(&a);
        if shape.len() != 1 {
            return Ok(None);
        }
        if shape != [n] {
            return Err(crate::errors::ShapeError::new_err(format!(
                "{name}: expected shape ({n},), got {}",
                crate::convert::fmt_shape(shape)
            )));
        }
        let read = crate::convert::read(&a, name)?;
        values[k] = crate::convert::slice(&read).to_vec();
        crate::convert::finite(&values[k], name)?;
    }
    // Row-major, the three one after the other; copied into three new NumPy-allocated arrays
    // (an array that owned a Rust vector costs a capsule object each: ~400 ns, measured).
    let mut values_out = vec![0.0; 3 * n * n];
    robot
        .with_workspace(|model, data: &mut Data| {
            kernel(model, data, &values[0], &values[1], &values[2], &mut |ms| {
                for (k, m) in ms.into_iter().enumerate() {
                    write_row_major(m, &mut values_out[k * n * n..], n, 0);
                }
            })
        })
        .map_err(|e| crate::errors::to_py(e, None))?;
    let arrays = values_out.chunks_exact(n * n).map(|m| {
        let square = numpy::ndarray::ArrayView2::from_shape((n, n), m).expect("n × n values were written");
        numpy::PyArray2::from_array(py, &square).into_any()
    });
    PyTuple::new(py, arrays).map(Some)
}

fn rnea_triple(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    emit: &mut dyn FnMut([&DMatrix<f64>; 3]),
) -> bravo7_core::Result<()> {
    let r = dynamics::rnea_derivatives(m, d, q, v, a)?;
    emit([r.dtau_dq, r.dtau_dv, r.mass]);
    Ok(())
}

fn aba_triple(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    emit: &mut dyn FnMut([&DMatrix<f64>; 3]),
) -> bravo7_core::Result<()> {
    let r = dynamics::aba_derivatives(m, d, q, v, tau)?;
    emit([r.dqdd_dq, r.dqdd_dv, r.minv]);
    Ok(())
}

/// A triple kernel with external wrenches (`dof + 1` of them, world axes).
type WrenchTripleKernel =
    fn(&Model, &mut Data, &[f64], &[f64], &[f64], &[nalgebra::Vector6<f64>], &mut dyn FnMut([&DMatrix<f64>; 3])) -> bravo7_core::Result<()>;

fn rnea_wrench_triple(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: &[nalgebra::Vector6<f64>],
    emit: &mut dyn FnMut([&DMatrix<f64>; 3]),
) -> bravo7_core::Result<()> {
    let r = dynamics::rnea_derivatives_with_wrenches(m, d, q, v, a, fext)?;
    emit([r.dtau_dq, r.dtau_dv, r.mass]);
    Ok(())
}

fn aba_wrench_triple(
    m: &Model,
    d: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: &[nalgebra::Vector6<f64>],
    emit: &mut dyn FnMut([&DMatrix<f64>; 3]),
) -> bravo7_core::Result<()> {
    let r = dynamics::aba_derivatives_with_wrenches(m, d, q, v, tau, fext)?;
    emit([r.dqdd_dq, r.dqdd_dv, r.minv]);
    Ok(())
}

/// The integrator of `step_derivatives` by name, `"auto"` as `simulate` resolves it.
fn step_integrator(model: &Model, name: &str) -> PyResult<Integrator> {
    if name == "auto" {
        return Ok(Integrator::for_model(model));
    }
    crate::sim::parse_integrator(name, 1e-8, 1e-10)
}

impl Robot {
    /// A batch (or a single state into `out`) of a triple kernel: one `(…, 3, dof, dof)` array, and
    /// the tuple of its three views.
    fn triple_batch<'py>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
        inputs: [(&str, &Bound<'py, PyAny>); 3],
        kernel: TripleKernel,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.dof;
        let all = self.map_configurations(py, threads, out, inputs, &[3, n, n], |m, d, x, out| {
            kernel(m, d, x[0], x[1], x[2], &mut |ms| {
                for (k, matrix) in ms.into_iter().enumerate() {
                    write_row_major(matrix, &mut out[k * n * n..], n, 0);
                }
            })
        })?;
        three_views(py, &all)
    }

    /// [`Robot::triple_batch`] with external wrenches `f_ext`, `(dof + 1, 6)` per state, checked as
    /// `rnea`'s: one `(…, 3, dof, dof)` array (for a single state too) and its three views.
    fn wrench_triple_batch<'py>(
        &self,
        py: Python<'py>,
        threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
        inputs: [(&str, &Bound<'py, PyAny>); 3],
        f_ext: &Bound<'py, PyAny>,
        kernel: WrenchTripleKernel,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.dof;
        let [a, b, c] = inputs.map(|(name, obj)| (name, obj, [n, 0]));
        let all = self.map_items(py, threads, out, [a, b, c, ("f_ext", f_ext, [n + 1, 6])], &[3, n, n], |m, d, x, out| {
            kernel(m, d, x[0], x[1], x[2], &crate::dynamics::wrenches(x[3]), &mut |ms| {
                for (k, matrix) in ms.into_iter().enumerate() {
                    write_row_major(matrix, &mut out[k * n * n..], n, 0);
                }
            })
        })?;
        three_views(py, &all)
    }
}

#[pymethods]
impl Robot {
    /// Derivatives of inverse dynamics: ``(dtau_dq, dtau_dqd, M)``, each ``(dof, dof)`` (or
    /// ``(N, dof, dof)`` for ``(N, dof)`` inputs), for positions ``q``, velocities ``qd`` and
    /// accelerations ``qdd`` (rad, rad/s, rad/s²). ``dtau_dq[i, k] = ∂τ_i/∂q_k`` (N·m/rad), as
    /// Pinocchio's ``computeRNEADerivatives``; ``M = ∂τ/∂q̈`` is the mass matrix. Everything the
    /// robot's ``rnea`` contains is differentiated: gravity, buoyancy, added mass, drag in a current,
    /// the payload, friction and armature. ``f_ext``: optional external wrenches as for ``rnea``,
    /// ``(dof + 1, 6)`` (or ``(N, dof + 1, 6)``), rows ``[force; torque]`` (N, N·m) in world axes at
    /// the origins of link frames 1..dof and the tool, differentiated as held constant in WORLD axes
    /// while their points move with the arm (``dtau_dq`` gains ``−(∂J/∂q)ᵀ f``; Pinocchio's ``fext``
    /// is held in the joint's local frame instead, see docs/dynamics.md). ``out``: one float64
    /// array of shape ``(3, dof, dof)`` (or ``(N, 3, dof, dof)``); the three results are views of it
    /// (with ``f_ext``, for a single state too).
    #[pyo3(signature = (q, qd, qdd, f_ext=None, *, threads=None, out=None))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn rnea_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        f_ext: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let inputs = [("q", q), ("qd", qd), ("qdd", qdd)];
        if let Some(w) = f_ext {
            return self.wrench_triple_batch(py, threads, out, inputs, w, rnea_wrench_triple);
        }
        if let Some(single) = single_triple(self, py, inputs, out, rnea_triple)? {
            return Ok(single);
        }
        self.triple_batch(py, threads, out, inputs, rnea_triple)
    }

    /// Derivatives of forward dynamics: ``(dqdd_dq, dqdd_dqd, Minv)``, each ``(dof, dof)`` (or
    /// ``(N, dof, dof)``), for ``q``, ``qd`` and joint torques ``tau``: ``∂q̈/∂q`` (1/s²), ``∂q̈/∂q̇``
    /// (1/s) and ``∂q̈/∂τ = M⁻¹``, as Pinocchio's ``computeABADerivatives``, with everything
    /// ``rnea_derivatives`` differentiates. ``f_ext`` (external wrenches, held constant in world
    /// axes) and ``out`` as for ``rnea_derivatives``; with ``f_ext`` the state is
    /// ``q̈ = aba(q, qd, tau, f_ext)``.
    #[pyo3(signature = (q, qd, tau, f_ext=None, *, threads=None, out=None))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn aba_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        f_ext: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let inputs = [("q", q), ("qd", qd), ("tau", tau)];
        if let Some(w) = f_ext {
            return self.wrench_triple_batch(py, threads, out, inputs, w, aba_wrench_triple);
        }
        if let Some(single) = single_triple(self, py, inputs, out, aba_triple)? {
            return Ok(single);
        }
        self.triple_batch(py, threads, out, inputs, aba_triple)
    }

    /// The inverse of the mass matrix (with added mass and armature), ``(dof, dof)`` or
    /// ``(N, dof, dof)``, symmetric.
    #[pyo3(signature = (q, *, threads=None, out=None))]
    fn minverse<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, threads, out, [("q", q)], &[n, n], |m, d, x, out| {
            write_row_major(dynamics::minverse(m, d, x[0])?, out, n, 0);
            Ok(())
        })
    }

    /// ``∂g/∂q`` of the holding torque ``gravity_torque`` (gravity and buoyancy, still water),
    /// ``(dof, dof)`` or ``(N, dof, dof)``, symmetric (N·m/rad).
    #[pyo3(signature = (q, *, threads=None, out=None))]
    fn gravity_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, threads, out, [("q", q)], &[n, n], |m, d, x, out| {
            write_row_major(dynamics::gravity_derivatives(m, d, x[0])?, out, n, 0);
            Ok(())
        })
    }

    /// ``∂v/∂q`` of the tool's spatial velocity ``v = J(q) qd`` (rows ``[linear; angular]``, world
    /// axes at the tool origin: ``jacobian(q)``'s frame), ``(6, dof)`` or ``(N, 6, dof)``; with
    /// ``∂v/∂qd = jacobian(q)``: the pair Pinocchio's ``getFrameVelocityDerivatives`` gives in
    /// ``LOCAL_WORLD_ALIGNED``.
    #[pyo3(signature = (q, qd, *, threads=None, out=None))]
    fn tool_velocity_derivative<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, threads, out, [("q", q), ("qd", qd)], &[6, n], |m, d, x, out| {
            write_row_major(bravo7_core::jacobian::tool_velocity_derivative(m, d, x[0], x[1])?, out, n, 0);
            Ok(())
        })
    }

    /// One simulator step and its linearisation, for MPC and iLQR: ``(x_next, A, B)`` for the state
    /// ``x = [q; qd]`` after ``dt`` seconds with the torque ``tau`` held, integrated as ``simulate``
    /// does (before torque saturation and end stops, which are not smooth), ``A = ∂x⁺/∂x``
    /// ``(2 dof, 2 dof)`` and ``B = ∂x⁺/∂τ`` ``(2 dof, dof)``, rows and columns ordered ``[q; qd]``
    /// (with a leading ``N`` for ``(N, dof)`` inputs). ``integrator``: ``"auto"`` (as ``simulate``),
    /// ``"rk4"``, ``"semi_implicit_euler"`` or ``"implicit_euler"``. ``out``: one float64 array of
    /// shape ``(2 dof, 1 + 3 dof)`` (or ``(N, 2 dof, 1 + 3 dof)``): column 0 ``x_next``, then ``A``,
    /// then ``B``; the results are views of it.
    #[pyo3(signature = (q, qd, tau, dt, *, integrator="auto", threads=None, out=None))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn step_derivatives<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        dt: f64,
        integrator: &str,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let n = self.dof;
        let chosen = step_integrator(&self.model(), integrator)?;
        let width = 1 + 3 * n;
        let all = self.map_configurations(py, threads, out, [("q", q), ("qd", qd), ("tau", tau)], &[2 * n, width], |m, d, x, out| {
            step_item(m, d, x, dt, chosen, out)
        })?;
        let full = PySlice::full(py);
        let ellipsis = PyEllipsis::get(py);
        let next = all.get_item((ellipsis, full.clone(), 0))?;
        let a = all.get_item((ellipsis, full.clone(), PySlice::new(py, 1, (1 + 2 * n) as isize, 1)))?;
        let b = all.get_item((ellipsis, full, PySlice::new(py, (1 + 2 * n) as isize, width as isize, 1)))?;
        PyTuple::new(py, [next, a, b])
    }
}

/// One state's `[x_next | A | B]`, row-major `(2 dof, 1 + 3 dof)`.
fn step_item(model: &Model, data: &mut Data, x: &[&[f64]; 3], dt: f64, integrator: Integrator, out: &mut [f64]) -> bravo7_core::Result<()> {
    let n = model.dof();
    let width = 1 + 3 * n;
    let s = step_derivatives(model, data, x[0], x[1], x[2], dt, integrator)?;
    for r in 0..2 * n {
        out[r * width] = s.next[r];
    }
    write_row_major(s.a, out, width, 1);
    write_row_major(s.b, out, width, 1 + 2 * n);
    Ok(())
}
