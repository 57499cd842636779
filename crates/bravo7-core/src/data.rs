//! The workspace of the algorithms: every buffer they need, sized once from a [`Model`].

use nalgebra::{IsometryMatrix3, Matrix6xX};

use crate::error::{Error, Result};
use crate::model::{Frame, Model};

/// Mutable workspace for one [`Model`]. Create it once (this allocates), then reuse it: no algorithm
/// allocates on a `Data`. One `Data` per thread.
#[derive(Debug, Clone)]
pub struct Data {
    /// World pose of each joint frame after the last forward-kinematics call (world ← joint frame `i`).
    pub(crate) joint_frames: Vec<IsometryMatrix3<f64>>,
    /// World pose of the tool frame after the last forward-kinematics call.
    pub(crate) tool: IsometryMatrix3<f64>,
    /// The last Jacobian computed (6 × dof, rows [linear; angular]).
    pub(crate) jacobian: Matrix6xX<f64>,
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Data {
            joint_frames: vec![IsometryMatrix3::identity(); n],
            tool: IsometryMatrix3::identity(),
            jacobian: Matrix6xX::zeros(n),
        }
    }

    /// Number of joints this workspace is sized for.
    pub fn dof(&self) -> usize {
        self.joint_frames.len()
    }

    /// Errors unless this workspace was made for a model with `model`'s dof.
    #[inline]
    pub(crate) fn check_model(&self, model: &Model) -> Result<()> {
        if self.dof() != model.dof() {
            return Err(Error::SizeMismatch { what: "data (workspace for another model)", expected: model.dof(), got: self.dof() });
        }
        Ok(())
    }

    /// World pose of the tool frame computed by the last forward-kinematics or Jacobian call.
    pub fn tool_pose(&self) -> &IsometryMatrix3<f64> {
        &self.tool
    }

    /// World pose of a frame after the last forward-kinematics or Jacobian call (world ← frame).
    /// `Frame::Link(i)` takes a 0-based joint index `i < dof` and returns link frame {i+1}.
    ///
    /// # Panics
    /// If `Frame::Link(i)` has `i >= dof`.
    pub fn frame_pose(&self, model: &Model, frame: Frame) -> IsometryMatrix3<f64> {
        match frame {
            Frame::Base => *model.base(),
            Frame::Link(i) => self.joint_frames[i] * model.link_offset(i),
            Frame::Tool => self.tool,
        }
    }

    /// World pose of joint frame `i` (where joint `i` moves about or along its local `+z`).
    pub fn joint_frame(&self, i: usize) -> &IsometryMatrix3<f64> {
        &self.joint_frames[i]
    }

    /// The last Jacobian computed (6 × dof).
    pub fn jacobian(&self) -> &Matrix6xX<f64> {
        &self.jacobian
    }
}
