//! The dynamic environment of a model: the medium (air, water, gravity, current), a payload at the
//! tool, joint friction and rotor inertia (armature). These describe the model; the dynamics
//! algorithms read what `model::derived` computes from them.
//!
//! # Buoyancy
//! `−ρ V g` at each body's centre of buoyancy, `ρ` the medium's density (0 in air: buoyancy, drag and
//! added mass vanish).
//!
//! # Joint friction and rotor inertia
//! `τ_f = F_c · tanh(q̇ / v_s) + B · q̇` (smooth Coulomb plus viscous, joint side), and `J_a q̈` for the
//! rotor inertia reflected through the gear (armature). For `bravo7_mk2` from V2.0 Table 6, assuming a
//! rigid, lossless gear of ratio `G = 120`: `F_c = G · F_motor = 120 × 79 N·mm = 9.48 N·m` and
//! `B = G² · B_motor = 14400 × 1.43 N·mm·s/rad = 20.59 N·m·s/rad` (the table's unit "Ns/mm" is read as
//! N·mm per rad/s at the motor: with it, 79 N·mm at 0.222 N·m/A is the 0.36 A no-load current a
//! current–velocity fit gives). The table lists no rotor inertia, so the armature is 0 unless set.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::Inertia;
use crate::error::{invalid, Result};

/// Standard gravity used by default, m/s² (the thesis's value).
pub const GRAVITY: f64 = 9.81;

/// The fluid the arm works in, and the gravity it works under.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Medium {
    /// Density, kg/m³ (0 for air: its buoyancy, drag and added mass are neglected).
    pub density: f64,
    /// Gravity vector in world axes, m/s².
    pub gravity: Vector3<f64>,
    /// Uniform, steady current velocity in world axes, m/s.
    pub current: Vector3<f64>,
}

impl Medium {
    /// Air: no buoyancy, drag or added mass; gravity (0, 0, −9.81) m/s².
    pub fn air() -> Self {
        Medium { density: 0.0, gravity: Vector3::new(0.0, 0.0, -GRAVITY), current: Vector3::zeros() }
    }
    /// Fresh water, 1000 kg/m³ (smolt tanks).
    pub fn fresh_water() -> Self {
        Medium { density: 1000.0, ..Self::air() }
    }
    /// Sea water, 1025 kg/m³.
    pub fn sea_water() -> Self {
        Medium { density: 1025.0, ..Self::air() }
    }
    /// A fluid of the given density, kg/m³.
    pub fn with_density(density: f64) -> Self {
        Medium { density, ..Self::air() }
    }
    pub(crate) fn validate(&self) -> Result<()> {
        check_magnitude("medium density", "kg/m³", &[self.density], true)?;
        check_magnitude("medium gravity", "m/s²", self.gravity.as_slice(), false)?;
        check_magnitude("medium current", "m/s", self.current.as_slice(), false)
    }
}

/// The largest magnitude any environment value may have (in its SI unit). No arm, payload or sea
/// comes near it, and below it every product the dynamics forms stays finite: larger values are
/// refused when set rather than turned into NaN torques later.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Checks that every value is finite with `|x| <= MAX_MAGNITUDE` (and `>= 0` when `non_negative`).
pub(crate) fn check_magnitude(what: &str, unit: &str, values: &[f64], non_negative: bool) -> Result<()> {
    for &x in values {
        if !(x.is_finite() && x.abs() <= MAX_MAGNITUDE) || (non_negative && x < 0.0) {
            let sign = if non_negative { ">= 0 and " } else { "" };
            return Err(invalid(
                what,
                format!("must be finite, {sign}at most {MAX_MAGNITUDE:e} {unit} in magnitude (MAX_MAGNITUDE), got {x}"),
            ));
        }
    }
    Ok(())
}

impl Default for Medium {
    fn default() -> Self {
        Medium::air()
    }
}

/// A payload held at the tool: mass properties and displaced volume, in tool-frame coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Payload {
    /// Mass (kg), COM (m, tool frame) and inertia about the COM (kg·m², tool axes).
    pub inertia: Inertia,
    /// Displaced volume, m³.
    pub volume: f64,
    /// Centre of buoyancy, m, tool frame.
    pub center_of_buoyancy: Vector3<f64>,
}

impl Payload {
    /// A point mass at `com` (tool frame) displacing no fluid.
    pub fn point_mass(mass: f64, com: Vector3<f64>) -> Self {
        Payload { inertia: Inertia::new(mass, com, Matrix3::zeros()), volume: 0.0, center_of_buoyancy: com }
    }
}

/// Friction of one joint, joint side: `F_c · tanh(q̇ / v_s) + B · q̇`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointFriction {
    /// Coulomb friction torque `F_c`, N·m (N for prismatic joints).
    pub coulomb: f64,
    /// Viscous coefficient `B`, N·m·s/rad (N·s/m).
    pub viscous: f64,
    /// Velocity scale `v_s` of the smooth sign, rad/s (m/s): `tanh(q̇ / v_s)`.
    pub smoothing_velocity: f64,
}

/// `tanh(x)`, the smooth sign of the Coulomb term, with the libm call skipped where it is ±1 in
/// `f64` anyway (`1 − tanh(19.1) ≈ 5e-17`, below half an ulp of 1): the same values, faster for a
/// joint that is moving.
#[inline(always)]
pub fn smooth_sign(x: f64) -> f64 {
    if x.abs() >= 19.1 {
        x.signum()
    } else {
        x.tanh()
    }
}

impl JointFriction {
    /// No friction.
    pub const NONE: JointFriction = JointFriction { coulomb: 0.0, viscous: 0.0, smoothing_velocity: 0.01 };

    /// The friction torque at joint velocity `qd`.
    #[inline(always)]
    pub fn torque(&self, qd: f64) -> f64 {
        // tanh is a libm call: skip it for the (common) frictionless joint.
        let coulomb = if self.coulomb == 0.0 { 0.0 } else { self.coulomb * smooth_sign(qd / self.smoothing_velocity) };
        coulomb + self.viscous * qd
    }

    /// `∂τ_f/∂q̇` at joint velocity `qd`: `B + (F_c / v_s) (1 − tanh²(q̇ / v_s))`, N·m·s/rad. The
    /// smooth Coulomb term is steep near rest (`F_c / v_s`), which is what makes friction stiff.
    #[inline]
    pub fn damping(&self, qd: f64) -> f64 {
        let coulomb = if self.coulomb == 0.0 {
            0.0
        } else {
            let t = smooth_sign(qd / self.smoothing_velocity);
            self.coulomb / self.smoothing_velocity * (1.0 - t * t)
        };
        coulomb + self.viscous
    }

    /// `∂²τ_f/∂q̇²` at joint velocity `qd`: `−2 (F_c / v_s²) tanh(q̇ / v_s) (1 − tanh²(q̇ / v_s))`,
    /// N·m·s²/rad² (the viscous term is linear): the derivative of [`Self::damping`], for the
    /// linearisation of a friction-implicit step.
    #[inline]
    pub fn damping_slope(&self, qd: f64) -> f64 {
        if self.coulomb == 0.0 {
            return 0.0;
        }
        let t = smooth_sign(qd / self.smoothing_velocity);
        -2.0 * self.coulomb / (self.smoothing_velocity * self.smoothing_velocity) * t * (1.0 - t * t)
    }
}

/// The user-settable dynamic environment of a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Environment {
    /// Medium (air by default).
    pub medium: Medium,
    /// Payload at the tool (none by default).
    pub payload: Option<Payload>,
    /// Per-joint friction (from the document where it gives one, else none).
    pub friction: Vec<JointFriction>,
    /// Whether friction is applied.
    pub friction_enabled: bool,
    /// Per-joint rotor inertia reflected to the joint (armature), kg·m² (kg).
    pub armature: Vec<f64>,
    /// Whether the armature is applied.
    pub armature_enabled: bool,
}

impl Environment {
    /// Air, no payload, no friction or armature, for `dof` joints.
    pub fn new(dof: usize) -> Self {
        Environment {
            medium: Medium::air(),
            payload: None,
            friction: vec![JointFriction::NONE; dof],
            friction_enabled: true,
            armature: vec![0.0; dof],
            armature_enabled: true,
        }
    }

    pub(crate) fn validate(&self, dof: usize) -> Result<()> {
        self.medium.validate()?;
        if self.friction.len() != dof || self.armature.len() != dof {
            return Err(invalid(
                "environment",
                format!("friction and armature need {dof} entries, got {} and {}", self.friction.len(), self.armature.len()),
            ));
        }
        for (i, f) in self.friction.iter().enumerate() {
            let joint = i + 1;
            check_magnitude(&format!("joint {joint} friction coulomb"), "N·m", &[f.coulomb], true)?;
            check_magnitude(&format!("joint {joint} friction viscous"), "N·m·s/rad", &[f.viscous], true)?;
            check_magnitude(&format!("joint {joint} friction smoothing_velocity"), "rad/s", &[f.smoothing_velocity], true)?;
            // Its inverse is the friction's slope at rest: bounded like every other value.
            if !(f.smoothing_velocity >= 1.0 / MAX_MAGNITUDE) {
                return Err(invalid(
                    format!("joint {joint} friction smoothing_velocity"),
                    format!("must be at least {:e} rad/s (1 / MAX_MAGNITUDE), got {}", 1.0 / MAX_MAGNITUDE, f.smoothing_velocity),
                ));
            }
        }
        for (i, a) in self.armature.iter().enumerate() {
            check_magnitude(&format!("joint {} armature", i + 1), "kg·m²", &[*a], true)?;
        }
        if let Some(p) = &self.payload {
            // A payload may be a point mass (zero tensor), so check it as a mass, not as a body.
            check_magnitude("payload mass", "kg", &[p.inertia.mass], true)?;
            check_magnitude("payload volume", "m³", &[p.volume], true)?;
            check_magnitude("payload com", "m", p.inertia.com.as_slice(), false)?;
            check_magnitude("payload center_of_buoyancy", "m", p.center_of_buoyancy.as_slice(), false)?;
            check_magnitude("payload inertia", "kg·m²", p.inertia.inertia_com.as_slice(), false)?;
            let i = &p.inertia.inertia_com;
            let e = i.symmetric_eigenvalues();
            if (i - i.transpose()).amax() > 1e-12 || e.min() < -1e-12 {
                return Err(invalid("payload", format!("inertia about the COM must be symmetric positive semi-definite, got {i}")));
            }
            // Every real body's principal moments satisfy the triangle inequality (a point mass's
            // zeros and a thin rod's (0, I, I) included); a tensor that breaks it is no body.
            let mut m = [e[0], e[1], e[2]];
            m.sort_by(f64::total_cmp);
            let tolerance = 1e-9 * m[2].abs() + 1e-12;
            if m[0] + m[1] < m[2] - tolerance {
                return Err(invalid(
                    "payload",
                    format!(
                        "inertia's principal moments [{:e}, {:e}, {:e}] kg·m² violate the triangle inequality (I1 + I2 >= I3): no body has them",
                        m[0], m[1], m[2]
                    ),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::smooth_sign;

    #[test]
    fn the_smooth_sign_is_tanh_exactly() {
        for k in 0..20_000 {
            let x = (k as f64 - 10_000.0) * 0.0037;
            assert_eq!(smooth_sign(x), x.tanh(), "{x}");
        }
        assert_eq!(smooth_sign(f64::INFINITY), 1.0);
        assert_eq!(smooth_sign(-1e300), -1.0);
        assert!(smooth_sign(f64::NAN).is_nan());
    }
}
