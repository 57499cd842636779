//! Inverse kinematics methods of `Robot` and the `IkResult` class.

use bravo7_core::ik;
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::convert::{as_array, batch_shape, slice, transform, vector, Batch};
use crate::errors::{core, ShapeError};
use crate::robot::{Array1, Robot};

#[pymethods]
impl Robot {
    /// Inverse kinematics of the tool frame: ``q`` such that ``fk(q)`` reaches ``target`` (a 4 × 4 rigid
    /// transform, world ← tool, m) on the masked task axes, from ``q0`` (default: mid-range of the
    /// limits). ``mask`` and ``weights``: 6 values for ``[x, y, z, rx, ry, rz]`` in world axes.
    /// Returns an ``IkResult`` (``q``, ``converged``, ``iterations``, ``restarts``, ``pos_err`` m,
    /// ``rot_err`` rad); an unreachable target gives ``converged=False`` and the best ``q`` found.
    /// When the attempt from ``q0`` fails, restarts continue until ``candidates`` solutions are found
    /// and the one nearest ``q0`` is returned. ``seed`` shifts the restarts' sequence, which also
    /// depends on the target's bits: the same target gives the same answer in any call or batch.
    /// ``clearance`` (m): converged only if every checked collision pair (``checked_collision_pairs``:
    /// the arm's self pairs and the obstacles) keeps at least that distance; the steps are corrected
    /// by the distance Jacobians of the closest pairs to keep it (docs/ik.md). A target inside an
    /// obstacle is then never converged. The GIL is released while solving.
    // The option defaults are the core's `IkOptions::default()`; the text signature (a literal, so
    // that `help()` and `inspect` show the values) repeats them, and python/tests/test_ik_defaults.py
    // checks it and the stubs against the core. The same for `ik_batch` and `ik_all`.
    #[pyo3(
        signature = (target, q0=None, *, position_tolerance=default_options().position_tolerance, orientation_tolerance=default_options().orientation_tolerance, max_iterations=default_options().max_iterations, max_restarts=default_options().max_restarts, candidates=default_options().candidates, mask=None, weights=None, seed=default_options().seed, clearance=None),
        text_signature = "($self, target, q0=None, *, position_tolerance=1e-6, orientation_tolerance=1e-6, max_iterations=100, max_restarts=50, candidates=2, mask=None, weights=None, seed=0, clearance=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn ik(
        &self,
        py: Python<'_>,
        target: &Bound<'_, PyAny>,
        q0: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::reals::position_tolerance)] position_tolerance: f64,
        #[pyo3(from_py_with = crate::convert::reals::orientation_tolerance)] orientation_tolerance: f64,
        #[pyo3(from_py_with = crate::convert::counts::max_iterations)] max_iterations: usize,
        #[pyo3(from_py_with = crate::convert::counts::max_restarts)] max_restarts: usize,
        #[pyo3(from_py_with = crate::convert::counts::candidates)] candidates: usize,
        mask: Option<Vec<bool>>,
        weights: Option<&Bound<'_, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::seed)] seed: u64,
        #[pyo3(from_py_with = crate::convert::reals::opt::clearance)] clearance: Option<f64>,
    ) -> PyResult<IkResult> {
        let model = self.model();
        let n = self.dof;
        let target = transform(target, "target")?;
        let q0 = match q0 {
            Some(q) => vector(q, "q0", n)?,
            None => model.mid_range(),
        };
        let options = ik::IkOptions {
            candidates,
            ..ik_options(position_tolerance, orientation_tolerance, max_iterations, max_restarts, mask, weights, seed, clearance)?
        };
        let mut q = vec![0.0; n];
        let report = py.detach(|| self.with_workspace(|m, ws| ik::solve(m, ws, &target, &q0, &mut q, &options))).map_err(core)?;
        Ok(IkResult {
            q,
            converged: report.converged,
            iterations: report.iterations,
            restarts: report.restarts,
            pos_err: report.position_error,
            rot_err: report.orientation_error,
        })
    }

    /// IK for ``targets`` of shape ``(N, 4, 4)``: returns ``(q, converged, pos_err, rot_err)`` with shapes
    /// ``(N, dof)``, ``(N,)``, ``(N,)``, ``(N,)``. ``q0``: ``(dof,)`` for all or ``(N, dof)``; default
    /// mid-range. ``warm_start=True`` starts each target from the previous solution (a trajectory, solved
    /// in order); otherwise the targets are spread over ``threads`` threads (0: all cores). Every target
    /// is solved with the same options (its restarts depend on the target and ``seed`` only), so
    /// ``ik_batch(T)[k]`` equals ``ik(T[k])`` bit for bit, whatever the thread count. ``clearance`` as
    /// for ``ik``. The GIL is released.
    #[pyo3(
        signature = (targets, q0=None, *, warm_start=false, threads=0, position_tolerance=default_options().position_tolerance, orientation_tolerance=default_options().orientation_tolerance, max_iterations=default_options().max_iterations, max_restarts=default_options().max_restarts, candidates=default_options().candidates, mask=None, weights=None, seed=default_options().seed, clearance=None),
        text_signature = "($self, targets, q0=None, *, warm_start=False, threads=0, position_tolerance=1e-6, orientation_tolerance=1e-6, max_iterations=100, max_restarts=50, candidates=2, mask=None, weights=None, seed=0, clearance=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn ik_batch<'py>(
        &self,
        py: Python<'py>,
        targets: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        warm_start: bool,
        #[pyo3(from_py_with = crate::convert::counts::threads)] threads: usize,
        #[pyo3(from_py_with = crate::convert::reals::position_tolerance)] position_tolerance: f64,
        #[pyo3(from_py_with = crate::convert::reals::orientation_tolerance)] orientation_tolerance: f64,
        #[pyo3(from_py_with = crate::convert::counts::max_iterations)] max_iterations: usize,
        #[pyo3(from_py_with = crate::convert::counts::max_restarts)] max_restarts: usize,
        #[pyo3(from_py_with = crate::convert::counts::candidates)] candidates: usize,
        mask: Option<Vec<bool>>,
        weights: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::seed)] seed: u64,
        #[pyo3(from_py_with = crate::convert::reals::opt::clearance)] clearance: Option<f64>,
    ) -> PyResult<IkBatch<'py>> {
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
                        let r = crate::convert::read(&a, "q0")?;
                        let flat = slice(&r);
                        // Checked here, before the batch is solved in chunks, so that a bad entry
                        // is named by its place in the whole array.
                        if let Some(i) = flat.iter().position(|x| !x.is_finite()) {
                            return Err(crate::errors::NonFiniteError::new_err(format!(
                                "q0: element [{}, {}] is {}, expected a finite number",
                                i / n,
                                i % n,
                                flat[i]
                            )));
                        }
                        flat.to_vec()
                    }
                    Batch::Many(m) => return Err(ShapeError::new_err(format!("q0: expected ({n},) or ({count}, {n}), got ({m}, {n})"))),
                }
            }
        };
        let options = ik::IkOptions {
            candidates,
            ..ik_options(position_tolerance, orientation_tolerance, max_iterations, max_restarts, mask, weights, seed, clearance)?
        };
        let mut q = vec![0.0; count * n];
        let empty = ik::IkReport { converged: false, iterations: 0, restarts: 0, position_error: 0.0, orientation_error: 0.0 };
        let mut reports = vec![empty; count];
        // Chunks with the GIL released and Ctrl-C checked between them. A target's answer depends on
        // it and its guess only (warm-started: the previous target's solution), so chunking changes nothing.
        for first in (0..count).step_by(IK_CHUNK) {
            let last = (first + IK_CHUNK).min(count);
            let start: Vec<f64> = match (warm_start, first) {
                (true, f) if f > 0 => q[(f - 1) * n..f * n].to_vec(),
                _ if q0.len() == n => q0.clone(),
                _ => q0[first * n..last * n].to_vec(),
            };
            let (qs, rs) = (&mut q[first * n..last * n], &mut reports[first..last]);
            py.detach(|| ik::solve_batch(&model, &targets[first..last], &start, warm_start, &options, threads, qs, rs))
                .map_err(|e| core(renumber_target(e, first)))?;
            py.check_signals()?;
        }
        let q = PyArray1::from_vec(py, q).reshape([count, n])?;
        let converged = PyArray1::from_vec(py, reports.iter().map(|r| r.converged).collect::<Vec<bool>>());
        let pos = PyArray1::from_vec(py, reports.iter().map(|r| r.position_error).collect::<Vec<f64>>());
        let rot = PyArray1::from_vec(py, reports.iter().map(|r| r.orientation_error).collect::<Vec<f64>>());
        Ok((q.into_any(), converged, pos, rot))
    }

    /// The distinct solutions for one ``target`` (elbow up/down, wrist flips, ...): ``attempts`` solves
    /// from seeded random configurations (the first from ``q0``), kept when converged and more than
    /// ``min_distance`` (rad, largest joint difference) from the others; shape ``(M, dof)``, nearest to
    /// ``q0`` first. ``clearance`` (m) as for ``ik``: only solutions that keep it are returned.
    #[pyo3(
        signature = (target, q0=None, *, attempts=100, min_distance=1e-3, position_tolerance=default_options().position_tolerance, orientation_tolerance=default_options().orientation_tolerance, max_iterations=default_options().max_iterations, mask=None, weights=None, seed=default_options().seed, clearance=None),
        text_signature = "($self, target, q0=None, *, attempts=100, min_distance=1e-3, position_tolerance=1e-6, orientation_tolerance=1e-6, max_iterations=100, mask=None, weights=None, seed=0, clearance=None)"
    )]
    #[allow(clippy::too_many_arguments)]
    fn ik_all<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::attempts)] attempts: usize,
        #[pyo3(from_py_with = crate::convert::reals::min_distance)] min_distance: f64,
        #[pyo3(from_py_with = crate::convert::reals::position_tolerance)] position_tolerance: f64,
        #[pyo3(from_py_with = crate::convert::reals::orientation_tolerance)] orientation_tolerance: f64,
        #[pyo3(from_py_with = crate::convert::counts::max_iterations)] max_iterations: usize,
        mask: Option<Vec<bool>>,
        weights: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::seed)] seed: u64,
        #[pyo3(from_py_with = crate::convert::reals::opt::clearance)] clearance: Option<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let model = self.model();
        let n = self.dof;
        let target = transform(target, "target")?;
        let q0 = match q0 {
            Some(q) => vector(q, "q0", n)?,
            None => model.mid_range(),
        };
        let options = ik_options(position_tolerance, orientation_tolerance, max_iterations, 0, mask, weights, seed, clearance)?;
        let sols = py
            .detach(|| self.with_workspace(|m, ws| ik::solve_all(m, ws, &target, &q0, attempts, min_distance, &options)))
            .map_err(core)?;
        let flat: Vec<f64> = sols.iter().flatten().copied().collect();
        Ok(PyArray1::from_vec(py, flat).reshape([sols.len(), n])?.into_any())
    }

    /// The IK keywords' defaults as the core gives them (``IkOptions::default()``), a dict keyed by
    /// the keyword names, for the tests that check the stubs and text signatures against them.
    #[staticmethod]
    #[pyo3(name = "_ik_defaults")]
    fn ik_defaults(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
        let d = default_options();
        let out = pyo3::types::PyDict::new(py);
        out.set_item("position_tolerance", d.position_tolerance)?;
        out.set_item("orientation_tolerance", d.orientation_tolerance)?;
        out.set_item("max_iterations", d.max_iterations)?;
        out.set_item("max_restarts", d.max_restarts)?;
        out.set_item("candidates", d.candidates)?;
        out.set_item("mask", d.mask.to_vec())?;
        out.set_item("weights", d.weights.to_vec())?;
        out.set_item("seed", d.seed)?;
        out.set_item("clearance", d.clearance)?;
        Ok(out)
    }
}

/// Targets solved between two checks for Ctrl-C (tens of milliseconds at the slowest).
const IK_CHUNK: usize = 256;

/// A chunk's error about `targets[k]` renamed to the whole batch's index `first + k`.
fn renumber_target(e: bravo7_core::Error, first: usize) -> bravo7_core::Error {
    match e {
        bravo7_core::Error::InvalidArgument { what, reason } => {
            let renamed = what
                .strip_prefix("targets[")
                .and_then(|rest| rest.strip_suffix(']'))
                .and_then(|k| k.parse::<usize>().ok())
                .map_or(what.clone(), |k| format!("targets[{}]", first + k));
            bravo7_core::Error::InvalidArgument { what: renamed, reason }
        }
        other => other,
    }
}

/// What `ik_batch` returns: solutions, flags, position and orientation errors.
type IkBatch<'py> = (Bound<'py, PyAny>, Bound<'py, PyArray1<bool>>, Array1<'py>, Array1<'py>);

/// Solver options from the Python keywords.
#[allow(clippy::too_many_arguments)]
fn ik_options(
    position_tolerance: f64,
    orientation_tolerance: f64,
    max_iterations: usize,
    max_restarts: usize,
    mask: Option<Vec<bool>>,
    weights: Option<&Bound<'_, PyAny>>,
    seed: u64,
    clearance: Option<f64>,
) -> PyResult<ik::IkOptions> {
    let defaults = default_options();
    let mask = match mask {
        None => defaults.mask,
        Some(m) => m.try_into().map_err(|m: Vec<bool>| ShapeError::new_err(format!("mask: expected 6 values, got {}", m.len())))?,
    };
    let weights: [f64; 6] = match weights {
        None => defaults.weights,
        Some(w) => vector(w, "weights", 6)?.try_into().expect("checked length"),
    };
    Ok(ik::IkOptions {
        position_tolerance,
        orientation_tolerance,
        max_iterations,
        max_restarts,
        mask,
        weights,
        seed,
        clearance,
        ..defaults
    })
}

/// The one source of the IK keywords' defaults: the core's.
fn default_options() -> ik::IkOptions {
    ik::IkOptions::default()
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
        format!(
            "IkResult(converged={}, iterations={}, restarts={}, pos_err={:.3e}, rot_err={:.3e}, q={:?})",
            if self.converged { "True" } else { "False" },
            self.iterations,
            self.restarts,
            self.pos_err,
            self.rot_err,
            self.q
        )
    }
}
