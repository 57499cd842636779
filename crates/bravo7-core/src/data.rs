//! The workspace of the algorithms: every buffer they need, sized once from a [`Model`].

use nalgebra::{DMatrix, DVector, IsometryMatrix3, Matrix6, Matrix6xX, Vector3, Vector6};

use crate::spatial::RigidInertia;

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
    /// Buffers of the dynamics algorithms.
    pub(crate) dyn_: DynamicsData,
}

/// Per-joint buffers of the dynamics algorithms (world coordinates) and their results.
#[derive(Debug, Clone)]
pub(crate) struct DynamicsData {
    pub s: Vec<Vector6<f64>>,
    pub rigid: Vec<RigidInertia>,
    pub buoyancy_moment: Vec<Vector3<f64>>,
    /// Local placements of joint frame i in frame i−1 (rotation, origin), for the local-frame CRBA.
    pub xr: Vec<nalgebra::Matrix3<f64>>,
    pub xp: Vec<Vector3<f64>>,
    pub v: Vec<Vector6<f64>>,
    pub f: Vec<Vector6<f64>>,
    pub c: Vec<Vector6<f64>>,
    pub ia: Vec<Matrix6<f64>>,
    pub u_vec: Vec<Vector6<f64>>,
    pub d: Vec<f64>,
    pub u: Vec<f64>,
    pub tau: DVector<f64>,
    pub qdd: DVector<f64>,
    /// Always zero (`dof` long): the acceleration of `nonlinear_effects`.
    pub zeros: DVector<f64>,
    pub gravity: DVector<f64>,
    pub mass: DMatrix<f64>,
    pub coriolis: DMatrix<f64>,
}

impl DynamicsData {
    fn new(n: usize) -> Self {
        DynamicsData {
            s: vec![Vector6::zeros(); n],
            rigid: vec![RigidInertia::ZERO; n],
            buoyancy_moment: vec![Vector3::zeros(); n],
            xr: vec![nalgebra::Matrix3::identity(); n],
            xp: vec![Vector3::zeros(); n],
            v: vec![Vector6::zeros(); n],
            f: vec![Vector6::zeros(); n],
            c: vec![Vector6::zeros(); n],
            ia: vec![Matrix6::zeros(); n],
            u_vec: vec![Vector6::zeros(); n],
            d: vec![0.0; n],
            u: vec![0.0; n],
            tau: DVector::zeros(n),
            qdd: DVector::zeros(n),
            zeros: DVector::zeros(n),
            gravity: DVector::zeros(n),
            mass: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
        }
    }
}

impl Data {
    /// A workspace sized for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.dof();
        Data {
            joint_frames: vec![IsometryMatrix3::identity(); n],
            tool: IsometryMatrix3::identity(),
            jacobian: Matrix6xX::zeros(n),
            dyn_: DynamicsData::new(n),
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
