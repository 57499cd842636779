//! Dynamics methods of `Robot`: RNEA, ABA, mass and Coriolis matrices, gravity, energy.

use bravo7_core::dynamics;
use bravo7_core::model::Model;
use bravo7_core::Data;
use numpy::PyArrayDyn;
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::convert::slice;
use crate::robot::Robot;

/// A core call `(model, data, q, qd, x) -> (dof,)` (RNEA, ABA) and its form with external wrenches.
type StateFn = for<'d> fn(&Model, &'d mut Data, &[f64], &[f64], &[f64]) -> bravo7_core::Result<&'d nalgebra::DVector<f64>>;
type StateWrenchFn =
    for<'d> fn(&Model, &'d mut Data, &[f64], &[f64], &[f64], &[nalgebra::Vector6<f64>]) -> bravo7_core::Result<&'d nalgebra::DVector<f64>>;

impl Robot {
    /// A joint-space call on `(q, qd, x)` returning a `(dof,)` vector, with optional external wrenches
    /// `(dof + 1, 6)` per state (RNEA and ABA).
    #[allow(clippy::too_many_arguments)] // the inputs, the two options and the two kernels
    fn state_call<'py>(
        &self,
        py: Python<'py>,
        inputs: [(&str, &Bound<'py, PyAny>); 3],
        f_ext: Option<&Bound<'py, PyAny>>,
        threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
        plain: StateFn,
        with_wrenches: StateWrenchFn,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        match f_ext {
            None => self.map_configurations(py, threads, out, inputs, &[n], |m, d, x, out| {
                out.copy_from_slice(plain(m, d, x[0], x[1], x[2])?.as_slice());
                Ok(())
            }),
            Some(w) => {
                let [a, b, c] = inputs.map(|(name, obj)| (name, obj, [n, 0]));
                self.map_items(py, threads, out, [a, b, c, ("f_ext", w, [n + 1, 6])], &[n], |m, d, x, out| {
                    out.copy_from_slice(with_wrenches(m, d, x[0], x[1], x[2], &wrenches(x[3]))?.as_slice());
                    Ok(())
                })
            }
        }
    }
}

#[pymethods]
impl Robot {
    /// Inverse dynamics (RNEA): joint torques ``(dof,)`` (N·m) for ``q``, ``qd``, ``qdd`` (rad, rad/s,
    /// rad/s²), or ``(N, dof)`` for ``(N, dof)`` inputs, with the robot's medium (gravity, buoyancy,
    /// drag, added mass, current), payload, friction and armature. ``f_ext``: optional external
    /// wrenches on the arm, shape ``(dof + 1, 6)`` (or ``(N, dof + 1, 6)``), rows ``[force; torque]``
    /// (N, N·m) in world axes: rows 0..dof−1 at the origins of link frames 1..dof, the last at the
    /// tool origin.
    #[pyo3(signature = (q, qd, qdd, f_ext=None, *, threads=None, out=None))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn rnea<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        qdd: &Bound<'py, PyAny>,
        f_ext: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.state_call(py, [("q", q), ("qd", qd), ("qdd", qdd)], f_ext, threads, out, dynamics::rnea, dynamics::rnea_with_wrenches)
    }

    /// Forward dynamics (ABA): joint accelerations ``(dof,)`` (rad/s²) for ``q``, ``qd`` and joint
    /// torques ``tau``; ``f_ext`` as for ``rnea``. Batches ``(N, dof)`` release the GIL.
    #[pyo3(signature = (q, qd, tau, f_ext=None, *, threads=None, out=None))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn aba<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        f_ext: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.state_call(py, [("q", q), ("qd", qd), ("tau", tau)], f_ext, threads, out, dynamics::aba, dynamics::aba_with_wrenches)
    }

    /// Alias of ``aba``.
    #[pyo3(signature = (q, qd, tau, f_ext=None, *, threads=None, out=None))]
    #[allow(clippy::too_many_arguments)] // Python's keyword arguments
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        tau: &Bound<'py, PyAny>,
        f_ext: Option<&Bound<'py, PyAny>>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.aba(py, q, qd, tau, f_ext, threads, out)
    }

    /// Joint-space mass matrix ``(dof, dof)`` (or ``(N, dof, dof)``), symmetric, kg·m², including
    /// added mass and armature.
    #[pyo3(signature = (q, *, threads=None, out=None))]
    fn mass_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, threads, out, [("q", q)], &[n, n], |m, d, x, out| {
            // Symmetric: column-major storage is also row-major.
            out.copy_from_slice(dynamics::mass_matrix(m, d, x[0])?.as_slice());
            Ok(())
        })
    }

    /// Coriolis matrix ``C(q, qd)`` ``(dof, dof)`` of the conservative dynamics (no current, drag or
    /// friction): ``C @ qd`` is the velocity-product torque and ``dM/dt − 2C`` is skew-symmetric.
    #[pyo3(signature = (q, qd, *, threads=None, out=None))]
    fn coriolis_matrix<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, threads, out, [("q", q), ("qd", qd)], &[n, n], |m, d, x, out| {
            let c = dynamics::coriolis_matrix(m, d, x[0], x[1])?;
            crate::convert::write_row_major(c, out, c.ncols(), 0);
            Ok(())
        })
    }

    /// Holding torque against gravity and buoyancy ``g(q)``, ``(dof,)`` N·m (``rnea(q, 0, 0)`` in still
    /// water).
    #[pyo3(signature = (q, *, threads=None, out=None))]
    fn gravity_torque<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, threads, out, [("q", q)], &[n], |m, d, x, out| {
            out.copy_from_slice(dynamics::gravity_torque(m, d, x[0])?.as_slice());
            Ok(())
        })
    }

    /// ``rnea(q, qd, 0)``: Coriolis, centrifugal, gravity, buoyancy, drag and friction torques, ``(dof,)``.
    #[pyo3(signature = (q, qd, *, threads=None, out=None))]
    fn nonlinear_effects<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let n = self.dof;
        self.map_configurations(py, threads, out, [("q", q), ("qd", qd)], &[n], |m, d, x, out| {
            out.copy_from_slice(dynamics::nonlinear_effects(m, d, x[0], x[1])?.as_slice());
            Ok(())
        })
    }

    /// Kinetic and potential (gravity + buoyancy) energy, J: a tuple of two floats, or of two ``(N,)``
    /// arrays for a batch.
    #[pyo3(signature = (q, qd, *, threads=None))]
    fn energy<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let both = self.map_configurations(py, threads, None, [("q", q), ("qd", qd)], &[2], |m, d, x, out| {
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
    #[pyo3(signature = (q, qd, *, threads=None, out=None))]
    fn tool_acceleration_bias<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.map_configurations(py, threads, out, [("q", q), ("qd", qd)], &[6], |m, d, x, out| {
            out.copy_from_slice(bravo7_core::jacobian::tool_acceleration_bias(m, d, x[0], x[1])?.as_slice());
            Ok(())
        })
    }
}

/// The wrenches of a row-major `(dof + 1, 6)` slice.
pub(crate) fn wrenches(flat: &[f64]) -> Vec<nalgebra::Vector6<f64>> {
    flat.chunks_exact(6).map(nalgebra::Vector6::from_column_slice).collect()
}
