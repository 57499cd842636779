//! The joints' servo loops (position, velocity, current: `Axis::servo`) and the base computer's
//! Cartesian velocity demand, as the simulator's controller.

use bravo7_core::jacobian::{tool_jacobian, JacobianFrame};
use bravo7_core::model::Model;
use bravo7_core::sim::Controller;
use bravo7_core::{Data, Result};
use bravo7_reach::mode;
use nalgebra::{Matrix6, Vector6};

use super::{MAX_JOINTS, PERIOD};
use crate::axis::Axis;

/// Servo time constants (ours; the arm's gains are not published): velocity loop 20 ms, its
/// integral 100 ms, position loop 200 ms.
pub const VELOCITY_TIME_CONSTANT: f64 = 0.02;
/// See [`VELOCITY_TIME_CONSTANT`].
pub const INTEGRAL_TIME_CONSTANT: f64 = 0.1;
/// See [`VELOCITY_TIME_CONSTANT`].
pub const POSITION_TIME_CONSTANT: f64 = 0.2;

/// The joints' servos and the base computer's kinematic velocity demand: the simulator's
/// controller. Fixed-size arrays, the first `n` entries used: nothing allocates per period.
pub(super) struct Joints {
    /// One per joint (`n`), built once.
    pub(super) axes: Vec<Axis>,
    pub(super) sign: [f64; MAX_JOINTS],
    pub(super) offset: [f64; MAX_JOINTS],
    /// Cartesian velocity demand `[linear; angular]`, m/s and rad/s, in the base frame or (local)
    /// the tool frame.
    pub(super) twist: Vector6<f64>,
    pub(super) local: bool,
}

impl Joints {
    pub(super) fn reading(&self, i: usize, q: f64) -> f64 {
        self.sign[i] * (q - self.offset[i])
    }
}

impl Controller for Joints {
    fn torque(&mut self, model: &Model, data: &mut Data, _t: f64, q: &[f64], v: &[f64], tau: &mut [f64]) -> Result<()> {
        if self.axes.iter().any(|a| matches!(a.mode, mode::KINEMATIC_VELOCITY | mode::KINEMATIC_VELOCITY_END_EFFECTOR)) {
            // q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ twist: damped least squares, λ = 0.01. J (6 × n) padded with
            // zero columns to 6 × 6 gives the same q̇ for the n joints and zeros beyond.
            let jacobian = tool_jacobian(model, data, q, JacobianFrame::World)?;
            let mut j = Matrix6::zeros();
            j.columns_mut(0, jacobian.ncols()).copy_from(jacobian);
            let twist = if self.local {
                let r = data.tool_pose().rotation.matrix();
                let (lin, ang) = (r * self.twist.fixed_rows::<3>(0), r * self.twist.fixed_rows::<3>(3));
                Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
            } else {
                self.twist
            };
            let damped = j * j.transpose() + Matrix6::identity() * 1e-4;
            let qd = match damped.cholesky() {
                Some(c) => j.transpose() * c.solve(&twist),
                None => Vector6::zeros(),
            };
            for (i, axis) in self.axes.iter_mut().enumerate() {
                if matches!(axis.mode, mode::KINEMATIC_VELOCITY | mode::KINEMATIC_VELOCITY_END_EFFECTOR) {
                    axis.velocity_demand = self.sign[i] * qd[i];
                }
            }
        }
        for i in 0..self.axes.len() {
            let x = self.reading(i, q[i]);
            tau[i] = self.sign[i] * self.axes[i].servo(x, self.sign[i] * v[i], PERIOD);
        }
        Ok(())
    }
}
