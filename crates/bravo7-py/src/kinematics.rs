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

    /// World pose of frame ``i`` at ``q`` (4 × 4, world ← frame, m): an index (0 the base frame,
    /// 1..dof link frame ``i``, dof + 1 the tool) or a name — ``"base"``, ``"tool"``, a joint's name
    /// (``joint_names``: the link frame the joint moves), a body's name (``bodies``: the link frame
    /// that holds it) or ``"frame0"``..``"frame{dof}"`` (the URDF export's frame links).
    fn frame_pose<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>, i: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let model = self.model();
        let n = model.dof();
        let q = vector(q, "q", n)?;
        let frame = frame_arg(&model, i, "i", false)?;
        let pose = self
            .with_workspace(|model, data| -> bravo7_core::Result<_> {
                forward_kinematics(model, data, &q)?;
                Ok(data.frame_pose(model, frame))
            })
            .map_err(core)?;
        Ok(pose_array(py, &pose))
    }
}

/// A frame named from Python, argument `what`: an index (0 the base, ``k`` link frame ``k``,
/// ``dof + 1`` the tool) or a name: ``"base"``, ``"tool"``, a joint's name (the link frame it
/// moves), a body's name (the link frame holding it, the base for a fixed body), ``"frame{k}"``, and
/// ``"world"`` where `world` allows it. An unknown name is an error that lists the names.
pub(crate) fn frame_arg(model: &Model, obj: &Bound<'_, PyAny>, what: &str, world: bool) -> PyResult<Frame> {
    let n = model.dof();
    let expected = format!("a frame index 0..={}{}", n + 1, if world { ", \"world\"" } else { "" });
    if let Ok(name) = obj.extract::<String>() {
        return frame_by_name(model, &name, world).ok_or_else(|| {
            let names: Vec<String> = frame_names(model, world).into_iter().map(|(k, _)| format!("{k:?}")).collect();
            ArgumentError::new_err(format!(
                "{what}: expected {expected} or a frame's name ({}), got {name:?}, which is none",
                names.join(", ")
            ))
        });
    }
    let type_name = || obj.get_type().name().map(|t| t.to_string()).unwrap_or_else(|_| "?".into());
    if obj.is_instance_of::<pyo3::types::PyBool>() || !obj.hasattr("__index__")? {
        return Err(ArgumentError::new_err(format!("{what}: expected {expected} or a frame's name (str), got {}", type_name())));
    }
    let index: i128 = obj.call_method0("__index__")?.extract().map_err(|_| {
        ArgumentError::new_err(format!(
            "{what}: expected {expected} or a frame's name, got {}",
            obj.str().map(|s| s.to_string()).unwrap_or_default()
        ))
    })?;
    match index {
        0 => Ok(Frame::Base),
        i if i >= 1 && i <= n as i128 => Ok(Frame::Link(i as usize - 1)),
        i if i == n as i128 + 1 => Ok(Frame::Tool),
        i => Err(ArgumentError::new_err(format!("{what}: expected {expected} or a frame's name, got {i}"))),
    }
}

/// Every name a frame answers to, with its frame, in the order the error lists them.
fn frame_names(model: &Model, world: bool) -> Vec<(String, Frame)> {
    let n = model.dof();
    let mut names = vec![("base".to_string(), Frame::Base)];
    names.extend(model.joints().iter().enumerate().map(|(k, j)| (j.name.clone(), Frame::Link(k))));
    names.extend(model.bodies().iter().map(|b| (b.name.clone(), b.joint.map_or(Frame::Base, Frame::Link))));
    names.extend((0..=n).map(|k| (format!("frame{k}"), if k == 0 { Frame::Base } else { Frame::Link(k - 1) })));
    names.push(("tool".to_string(), Frame::Tool));
    if world {
        names.push(("world".to_string(), Frame::World));
    }
    names
}

fn frame_by_name(model: &Model, name: &str, world: bool) -> Option<Frame> {
    frame_names(model, world).into_iter().find(|(k, _)| k == name).map(|(_, f)| f)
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
