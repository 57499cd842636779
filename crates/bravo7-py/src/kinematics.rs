//! Kinematics methods of `Robot`: forward kinematics, Jacobians, frames, encoder maps.

use bravo7_core::jacobian::{tool_jacobian, JacobianFrame};
use bravo7_core::kinematics::{all_frame_poses_flat, forward_kinematics, frame_count, write_homogeneous};
use bravo7_core::model::Model;
use bravo7_core::Frame;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;

use crate::convert::vector;
use crate::errors::{core, ArgumentError, ModelError};
use crate::robot::Robot;

#[pymethods]
impl Robot {
    /// Tool pose for ``q``: ``(4, 4)`` for ``q`` of shape ``(dof,)``, ``(N, 4, 4)`` for ``(N, dof)``
    /// (world ← tool, m). Batches release the GIL.
    #[pyo3(signature = (q, *, threads=None, out=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        self.map_configurations(py, threads, out, [("q", q)], &[4, 4], |model, data, x, out| {
            write_homogeneous(forward_kinematics(model, data, x[0])?, out);
            Ok(())
        })
    }

    /// World poses of every frame for ``q``: ``(dof + 2, 4, 4)`` (or ``(N, dof + 2, 4, 4)``), in the
    /// order frame {0} (base), link frames {1}..{dof}, tool.
    #[pyo3(signature = (q, *, threads=None, out=None))]
    fn fk_all<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let frames = frame_count(&self.model());
        self.map_configurations(py, threads, out, [("q", q)], &[frames, 4, 4], |model, data, x, out| {
            all_frame_poses_flat(model, data, x[0], out)
        })
    }

    /// Geometric Jacobian of the tool frame, rows [linear; angular]: ``(6, dof)`` for ``q`` of shape
    /// ``(dof,)``, ``(N, 6, dof)`` for ``(N, dof)``. ``frame="world"``: world axes at the tool origin
    /// (jacob0, LOCAL_WORLD_ALIGNED); ``frame="tool"``: tool axes (jacobe, LOCAL).
    #[pyo3(signature = (q, frame="world", *, threads=None, out=None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        frame: &str,
        #[pyo3(from_py_with = crate::convert::counts::threads_opt)] threads: Option<usize>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let frame = parse_frame(frame)?;
        let n = self.dof;
        self.map_configurations(py, threads, out, [("q", q)], &[6, n], |model, data, x, out| {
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

    /// World pose of link frame ``i`` (1..dof), 0 for the base frame, or dof + 1 for the tool, at ``q``.
    fn frame_pose<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        #[pyo3(from_py_with = crate::convert::counts::i)] i: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let model = self.model();
        let n = model.dof();
        let q = vector(q, "q", n)?;
        let frame = match i {
            0 => Frame::Base,
            i if i <= n => Frame::Link(i - 1),
            i if i == n + 1 => Frame::Tool,
            _ => return Err(ArgumentError::new_err(format!("i: expected a frame index in 0..={}, got {i}", n + 1))),
        };
        let pose = self
            .with_workspace(|model, data| -> bravo7_core::Result<_> {
                forward_kinematics(model, data, &q)?;
                Ok(data.frame_pose(model, frame))
            })
            .map_err(core)?;
        Ok(pose_array(py, &pose))
    }
}

fn parse_frame(frame: &str) -> PyResult<JacobianFrame> {
    match frame {
        "world" => Ok(JacobianFrame::World),
        "tool" => Ok(JacobianFrame::Tool),
        other => Err(ArgumentError::new_err(format!("frame: expected \"world\" or \"tool\", got {other:?}"))),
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
    PyArray1::from_slice(py, &buf).reshape([4, 4]).expect("16 values make a 4 × 4 array")
}

/// The model's encoder map, or an error naming the model.
fn encoder_map(model: &Model) -> PyResult<&bravo7_core::model::EncoderMap> {
    model.encoder().ok_or_else(|| ModelError::new_err(format!("model {:?} has no encoder map", model.name())))
}
