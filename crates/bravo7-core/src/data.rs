//! The workspace of the algorithms: every buffer they need, sized once from a [`Model`].

use nalgebra::{DMatrix, DVector, IsometryMatrix3, Matrix6, Matrix6xX, Vector3, Vector6};

use crate::lanes::PairForce;
use crate::spatial::RigidInertia;

use crate::error::{Error, Result};
use crate::model::derived::LANES;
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
    /// `∂(J q̇)/∂q` of `jacobian::tool_velocity_derivative`.
    pub(crate) velocity_derivative: Matrix6xX<f64>,
    /// Buffers of the dynamics algorithms.
    pub(crate) dyn_: DynamicsData,
    /// Buffers and results of the dynamics' derivatives.
    pub(crate) deriv: DerivativeData,
}

/// One body's motion in its own joint frame, as RNEA in the joint frames carries it: angular and
/// linear velocity (`w`, `lin`, of the frame origin), angular and linear acceleration (`dw`, `dlin`,
/// with gravity as the base acceleration `[−g; 0]`), and the free vectors gravity `g` and current
/// `cur` in the frame's axes. Also the type of their derivatives (the recursion is linear in it);
/// its operations are in `dynamics::derivatives`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct BodyMotion {
    pub w: Vector3<f64>,
    pub lin: Vector3<f64>,
    pub dw: Vector3<f64>,
    pub dlin: Vector3<f64>,
    pub g: Vector3<f64>,
    pub cur: Vector3<f64>,
}

/// What a cylinder's derivatives need of its nominal motion: the normal velocity at its centre
/// (`vn`), `ω × u`, the normal velocities at the Gauss points and the drag's slopes there
/// (`dynamics::derivatives::drag_slope`), `m_a α` and the axial drag's slope. Computed once by the nominal pass (two
/// square roots and divisions), read by every sweep that reaches the cylinder's body.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct CylinderNominal {
    pub vn: Vector3<f64>,
    pub wu: Vector3<f64>,
    pub n_plus: Vector3<f64>,
    pub n_minus: Vector3<f64>,
    pub slope_plus: Vector3<f64>,
    pub slope_minus: Vector3<f64>,
    pub scale_plus: f64,
    pub scale_minus: f64,
    pub m_along: f64,
    pub axial: f64,
}

/// Buffers and results of `dynamics::derivatives` and `sim::step_derivatives`: the nominal pass's
/// body motions and forces (joint frames), the derivative matrices (`dof × dof`), and the step's
/// linearisation (`2 dof` rows).
#[derive(Debug, Clone)]
pub(crate) struct DerivativeData {
    pub pre: Vec<BodyMotion>,
    pub post: Vec<BodyMotion>,
    /// The force each joint carries (its subtree's), in its frame.
    pub total: Vec<Vector6<f64>>,
    /// `I v` of each body in the nominal pass (its inertia with the rods, its velocity).
    pub iv: Vec<Vector6<f64>>,
    /// One sweep's derivatives of the bodies' forces, by `q_k` and by `q̇_k`.
    pub df: Vec<PairForce>,
    /// Each cylinder's nominal velocities and drag slopes (`cylinder_capacity` of them).
    pub cylinders: Vec<CylinderNominal>,
    /// Joint `i`'s axis (motion subspace) in frame `k`, at `[k dof + i]` for `i ≤ k`.
    pub axes: Vec<Vector6<f64>>,
    pub column: Vec<f64>,
    /// A Cholesky factor, `dof × dof` row-major.
    pub factor: Vec<f64>,
    pub dtau_dq: DMatrix<f64>,
    pub dtau_dv: DMatrix<f64>,
    pub minv: DMatrix<f64>,
    pub dqdd_dq: DMatrix<f64>,
    pub dqdd_dv: DMatrix<f64>,
    /// The step's `A = ∂x⁺/∂x` (`2 dof × 2 dof`) and `B = ∂x⁺/∂τ` (`2 dof × dof`).
    pub step_a: DMatrix<f64>,
    pub step_b: DMatrix<f64>,
    /// Scratch of the step's chain rule, `2 dof × 3 dof` each.
    pub chain: [DMatrix<f64>; 3],
    /// The state `[q; q̇]` after the step, and a stage's state and derivative (`2 dof`).
    pub next: DVector<f64>,
    pub stage: Vec<f64>,
    pub slope: Vec<f64>,
}

impl DerivativeData {
    fn new(n: usize, cylinders: usize) -> Self {
        let square = || DMatrix::zeros(n, n);
        DerivativeData {
            pre: vec![BodyMotion::default(); n],
            post: vec![BodyMotion::default(); n],
            total: vec![Vector6::zeros(); n],
            iv: vec![Vector6::zeros(); n],
            df: vec![PairForce::default(); n],
            axes: vec![Vector6::zeros(); n * n],
            cylinders: vec![CylinderNominal::default(); cylinders],
            column: vec![0.0; n],
            factor: vec![0.0; n * n],
            dtau_dq: square(),
            dtau_dv: square(),
            minv: square(),
            dqdd_dq: square(),
            dqdd_dv: square(),
            step_a: DMatrix::zeros(2 * n, 2 * n),
            step_b: DMatrix::zeros(2 * n, n),
            chain: std::array::from_fn(|_| DMatrix::zeros(2 * n, 3 * n)),
            next: DVector::zeros(2 * n),
            stage: vec![0.0; 2 * n],
            slope: vec![0.0; 2 * n],
        }
    }
}

/// Per-joint buffers of the dynamics algorithms (world coordinates) and their results.
#[derive(Debug, Clone)]
pub(crate) struct DynamicsData {
    pub s: Vec<Vector6<f64>>,
    /// Each body's inertia in world coordinates, as `dynamics::world::setup` was asked: the rigid
    /// inertia, or the rigid inertia with its cylinders' rods (the rigid part of their added mass).
    pub inertia: Vec<RigidInertia>,
    /// In a fluid, after a rigid setup: `ρ Σ V b` of each body, world (kg·m).
    pub buoyancy_moment: Vec<Vector3<f64>>,
    /// In a fluid, after a setup with rods: the lift moment (`JointDynamics::lift_moment`) and, in a
    /// current, the rods' first moment (`JointDynamics::rod_h`), world (kg·m).
    pub lift_moment: Vec<Vector3<f64>>,
    pub rod_moment: Vec<Vector3<f64>>,
    /// The hydrodynamic cylinders' world geometry and motion, [`LANES`] cylinders a group in model
    /// order (`DynamicsCache::cylinder_groups`), for `dynamics::fluid`.
    pub cylinder_lanes: Vec<CylinderLanes>,
    /// How many cylinders the workspace was made for (`DynamicsCache::cylinder_capacity`).
    pub cylinder_room: usize,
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

/// A group of cylinders' world centres `c` and unit axes `u` (written by the dynamics' setup), their
/// bodies' spatial velocities relative to the current `v` and the accelerations their added mass
/// responds to `x` (written by the forward passes), coordinate by coordinate: `[coordinate][lane]`.
/// Kept in the workspace so that each is written where it is computed, long before the fluid's
/// forces read whole lanes at once.
#[derive(Debug, Clone, Default)]
pub(crate) struct CylinderLanes {
    pub c: [[f64; LANES]; 3],
    pub u: [[f64; LANES]; 3],
    pub v: [[f64; LANES]; 6],
    pub x: [[f64; LANES]; 6],
}

impl DynamicsData {
    fn new(n: usize, cylinders: usize) -> Self {
        DynamicsData {
            s: vec![Vector6::zeros(); n],
            inertia: vec![RigidInertia::ZERO; n],
            buoyancy_moment: vec![Vector3::zeros(); n],
            lift_moment: vec![Vector3::zeros(); n],
            rod_moment: vec![Vector3::zeros(); n],
            cylinder_lanes: vec![CylinderLanes::default(); cylinders.div_ceil(LANES)],
            cylinder_room: cylinders,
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
            velocity_derivative: Matrix6xX::zeros(n),
            dyn_: DynamicsData::new(n, model.dynamics().cylinder_capacity),
            deriv: DerivativeData::new(n, model.dynamics().cylinder_capacity),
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

    /// Errors unless this workspace has room for `model`'s hydrodynamic cylinders (what the
    /// dynamics keep per cylinder in a fluid): a workspace made for the same arm always has, in any
    /// medium; one made for a model with fewer bodies may not.
    #[inline]
    pub(crate) fn check_cylinders(&self, model: &Model) -> Result<()> {
        let cylinders = model.dynamics().cylinders.len();
        if self.dyn_.cylinder_room < cylinders {
            return Err(Error::SizeMismatch {
                what: "data (workspace for a model with fewer hydrodynamic cylinders)",
                expected: cylinders,
                got: self.dyn_.cylinder_room,
            });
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
            Frame::World => IsometryMatrix3::identity(),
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
