//! A joint's actuator: the motor's torque constant and the gearbox between motor and joint, as the
//! manufacturer's actuator tables give them. What the arm's firmware reports as a motor current, a
//! model turns into a joint torque with them (`τ = K_t · G · i`, an ideal gearbox: the documents give
//! no efficiency at a load).

use serde::{Deserialize, Serialize};

use crate::error::{invalid, Result};

/// One joint's actuator (motor and gearbox).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Actuator {
    /// The motor's torque constant `K_t`, N·m/A at the motor shaft.
    pub torque_constant: f64,
    /// Gear ratio `G` (motor turns per joint turn), dimensionless.
    pub gear_ratio: f64,
}

impl Actuator {
    /// Joint torque per motor current, N·m/A: `K_t · G` (an ideal gearbox).
    pub fn torque_per_amp(&self) -> f64 {
        self.torque_constant * self.gear_ratio
    }
}

/// Checks an arm's actuators: one per joint (`dof`), each constant and ratio positive and finite.
pub(crate) fn validate_actuators(actuators: &[Actuator], dof: usize) -> Result<()> {
    if actuators.len() != dof {
        return Err(invalid("actuators", format!("expected {dof} (one per joint), got {}", actuators.len())));
    }
    for (j, a) in actuators.iter().enumerate() {
        for (what, value) in [("torque constant", a.torque_constant), ("gear ratio", a.gear_ratio)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid("actuators", format!("joint {j}'s {what} must be positive and finite, got {value}")));
            }
        }
    }
    Ok(())
}
