//! The dynamic environment of a model — medium, payload, joint friction, rotor inertia,
//! hydrodynamic coefficients — and the per-joint parameters the algorithms read, derived from them.
//!
//! # Hydrodynamic model (documented approximation)
//! Each body with a [`Hydrodynamics`] description is a circular cylinder of length `L` and radius
//! `r` along an axis through a centre point (for the manufacturer's presets: along its DH segment,
//! centred at its centre of buoyancy, `r = √(V / πL)` from its displaced volume `V`).
//! - **Drag** on the velocity relative to the current, by strip theory with 2-point Gauss–Legendre
//!   quadrature along the axis: per unit length `−(c_lin v_n + ½ ρ C_D · 2r · |v_n| v_n)` normal to the
//!   axis; along it, pressure drag on the end face `−½ ρ C_ax π r² |v_a| v_a`.
//! - **Added mass**, strip theory: `C_a ρ π r² L` in the two directions normal to the axis, none
//!   along it (slender body), `C_a ρ π r² L³ / 12` for rotations about the two normal axes, none about
//!   the axis (circular section). It is folded into the body's spatial inertia and acts on the
//!   acceleration and on the velocity relative to the fluid (Kirchhoff's equations in the frame that
//!   moves with the uniform current).
//! - Default coefficients, for a circular cylinder: `C_D = 1.2` in cross-flow at subcritical Reynolds
//!   numbers (Hoerner, *Fluid-Dynamic Drag*, 1965, ch. 3; White, *Fluid Mechanics*, Fig. 7.16);
//!   `C_ax = 0.82`, a flat-ended cylinder of length/diameter ≈ 2–4 in axial flow (Hoerner, ch. 3);
//!   `C_a = 1` for a circular section in potential flow (Newman, *Marine Hydrodynamics*, 1977, §4.13);
//!   `c_lin = 0` (no textbook value applies to the arm; identified values can be set per body).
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

use crate::error::{invalid, Result};
use crate::model::Inertia;
use crate::spatial::RigidInertia;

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
    fn validate(&self) -> Result<()> {
        if !(self.density.is_finite() && self.density >= 0.0) {
            return Err(invalid("medium density", format!("must be finite and >= 0 kg/m³, got {}", self.density)));
        }
        if !self.gravity.iter().chain(self.current.iter()).all(|v| v.is_finite()) {
            return Err(invalid("medium", format!("gravity and current must be finite, got {:?} and {:?}", self.gravity.as_slice(), self.current.as_slice())));
        }
        Ok(())
    }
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

impl JointFriction {
    /// No friction.
    pub const NONE: JointFriction = JointFriction { coulomb: 0.0, viscous: 0.0, smoothing_velocity: 0.01 };

    /// The friction torque at joint velocity `qd`.
    #[inline(always)]
    pub fn torque(&self, qd: f64) -> f64 {
        // tanh is a libm call: skip it for the (common) frictionless joint.
        let coulomb = if self.coulomb == 0.0 { 0.0 } else { self.coulomb * (qd / self.smoothing_velocity).tanh() };
        coulomb + self.viscous * qd
    }

    /// `∂τ_f/∂q̇` at joint velocity `qd`: `B + (F_c / v_s) (1 − tanh²(q̇ / v_s))`, N·m·s/rad. The
    /// smooth Coulomb term is steep near rest (`F_c / v_s`), which is what makes friction stiff.
    #[inline]
    pub fn damping(&self, qd: f64) -> f64 {
        let coulomb = if self.coulomb == 0.0 {
            0.0
        } else {
            let t = (qd / self.smoothing_velocity).tanh();
            self.coulomb / self.smoothing_velocity * (1.0 - t * t)
        };
        coulomb + self.viscous
    }
}

/// Hydrodynamic description of one body as a cylinder, in the body's link frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hydrodynamics {
    /// Centre of the cylinder, m.
    pub center: Vector3<f64>,
    /// Direction of its axis (normalised when used).
    pub axis: Vector3<f64>,
    /// Length, m.
    pub length: f64,
    /// Radius, m.
    pub radius: f64,
    /// Quadratic drag coefficient normal to the axis, `C_D` (default 1.2).
    pub drag_normal: f64,
    /// Quadratic drag coefficient along the axis on the end face, `C_ax` (default 0.82).
    pub drag_axial: f64,
    /// Linear drag per unit length normal to the axis, `c_lin`, N·s/m² (default 0).
    pub drag_linear: f64,
    /// Added-mass coefficient of the section, `C_a` (default 1).
    pub added_mass: f64,
}

impl Hydrodynamics {
    /// A cylinder with the default (textbook) coefficients.
    pub fn cylinder(center: Vector3<f64>, axis: Vector3<f64>, length: f64, radius: f64) -> Self {
        Hydrodynamics { center, axis, length, radius, drag_normal: 1.2, drag_axial: 0.82, drag_linear: 0.0, added_mass: 1.0 }
    }

    /// The same description in another frame (`a_from_b` maps the current frame's coordinates).
    pub fn expressed_in(&self, a_from_b: &nalgebra::IsometryMatrix3<f64>) -> Self {
        Hydrodynamics { center: (a_from_b * nalgebra::Point3::from(self.center)).coords, axis: a_from_b.rotation * self.axis, ..*self }
    }

    pub(crate) fn validate(&self, what: &str) -> Result<()> {
        let values = [self.length, self.radius, self.drag_normal, self.drag_axial, self.drag_linear, self.added_mass];
        if !values.iter().all(|v| v.is_finite() && *v >= 0.0) || !self.center.iter().all(|v| v.is_finite()) {
            return Err(invalid(what, format!("hydrodynamic parameters must be finite and >= 0, got {self:?}")));
        }
        if !(self.axis.norm() > 1e-12) || !self.axis.iter().all(|v| v.is_finite()) {
            return Err(invalid(what, format!("hydrodynamic axis must be a non-zero vector, got {:?}", self.axis.as_slice())));
        }
        Ok(())
    }
}

/// One body's hydrodynamic cylinder, in its joint frame, with the coefficients the algorithms use.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct Cylinder {
    pub joint: usize,
    pub center: Vector3<f64>,
    /// Unit axis.
    pub axis: Vector3<f64>,
    /// Distance of the two drag quadrature points from the centre, ±L/(2√3).
    pub gauss_offset: f64,
    /// Added mass normal to the axis, kg: `C_a ρ π r² L`.
    pub added_mass: f64,
    /// Added inertia about the normal axes through the centre, kg·m²: `C_a ρ π r² L³ / 12`.
    pub added_inertia: f64,
    /// Per quadrature point (half the length each): linear normal drag, N·s/m.
    pub linear: f64,
    /// Per quadrature point: quadratic normal drag, N·s²/m².
    pub quadratic_normal: f64,
    /// Per quadrature point: half the end-face drag, N·s²/m².
    pub quadratic_axial: f64,
}

/// Per-joint parameters of the dynamics, in joint frames, derived from the model and its environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct JointDynamics {
    /// Rigid inertia of every body on the joint (and the payload on the last), joint frame.
    pub rigid_mass: f64,
    pub rigid_h: Vector3<f64>,
    pub rigid_i: Matrix3<f64>,
    /// ρ · Σ V (kg) and ρ · Σ V b (kg·m), joint frame.
    pub buoyancy_mass: f64,
    pub buoyancy_moment: Vector3<f64>,
    pub friction: JointFriction,
    pub armature: f64,
}

impl JointDynamics {
    pub fn rigid(&self) -> RigidInertia {
        RigidInertia { mass: self.rigid_mass, h: self.rigid_h, i_o: self.rigid_i }
    }
}

/// Everything the dynamics algorithms read, derived once per change of environment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(crate) struct DynamicsCache {
    pub joints: Vec<JointDynamics>,
    /// Hydrodynamic cylinders sorted by joint; `cylinder_ranges[j]` is joint `j`'s slice of them.
    pub cylinders: Vec<Cylinder>,
    pub cylinder_ranges: Vec<(usize, usize)>,
    /// Whether the medium is a fluid (density > 0).
    pub water: bool,
    pub gravity: Vector3<f64>,
    pub current: Vector3<f64>,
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
        Environment { medium: Medium::air(), payload: None, friction: vec![JointFriction::NONE; dof], friction_enabled: true, armature: vec![0.0; dof], armature_enabled: true }
    }

    pub(crate) fn validate(&self, dof: usize) -> Result<()> {
        self.medium.validate()?;
        if self.friction.len() != dof || self.armature.len() != dof {
            return Err(invalid("environment", format!("friction and armature need {dof} entries, got {} and {}", self.friction.len(), self.armature.len())));
        }
        for (i, f) in self.friction.iter().enumerate() {
            if !(f.coulomb.is_finite() && f.coulomb >= 0.0 && f.viscous.is_finite() && f.viscous >= 0.0 && f.smoothing_velocity.is_finite() && f.smoothing_velocity > 0.0) {
                return Err(invalid(format!("joint {} friction", i + 1), format!("needs coulomb >= 0, viscous >= 0, smoothing_velocity > 0 (all finite), got {f:?}")));
            }
        }
        for (i, a) in self.armature.iter().enumerate() {
            if !(a.is_finite() && *a >= 0.0) {
                return Err(invalid(format!("joint {} armature", i + 1), format!("must be finite and >= 0, got {a}")));
            }
        }
        if let Some(p) = &self.payload {
            // A payload may be a point mass (zero tensor), so check it as a mass, not as a body.
            let ok = p.inertia.mass.is_finite() && p.inertia.mass >= 0.0 && p.volume.is_finite() && p.volume >= 0.0
                && p.inertia.com.iter().chain(p.center_of_buoyancy.iter()).all(|v| v.is_finite())
                && p.inertia.inertia_com.iter().all(|v| v.is_finite());
            if !ok {
                return Err(invalid("payload", format!("mass and volume must be finite and >= 0, positions finite, got {p:?}")));
            }
            let i = &p.inertia.inertia_com;
            if (i - i.transpose()).amax() > 1e-12 || i.symmetric_eigenvalues().min() < -1e-12 {
                return Err(invalid("payload", format!("inertia about the COM must be symmetric positive semi-definite, got {i}")));
            }
        }
        Ok(())
    }
}

/// Builds the per-joint parameters. `bodies` are (joint, joint ← body data frame, body).
pub(crate) fn derive(
    dof: usize,
    bodies: &[(usize, nalgebra::IsometryMatrix3<f64>, &crate::model::Body)],
    payload_frame: &nalgebra::IsometryMatrix3<f64>,
    env: &Environment,
) -> DynamicsCache {
    let rho = env.medium.density;
    let mut joints: Vec<JointDynamics> = (0..dof)
        .map(|i| JointDynamics {
            rigid_mass: 0.0,
            rigid_h: Vector3::zeros(),
            rigid_i: Matrix3::zeros(),
            buoyancy_mass: 0.0,
            buoyancy_moment: Vector3::zeros(),
            friction: if env.friction_enabled { env.friction[i] } else { JointFriction::NONE },
            armature: if env.armature_enabled { env.armature[i] } else { 0.0 },
        })
        .collect();
    let mut cylinders = Vec::new();
    fn add_mass(joints: &mut [JointDynamics], rho: f64, j: usize, inertia: &Inertia, volume: f64, cob: &Vector3<f64>, x: &nalgebra::IsometryMatrix3<f64>) {
        let local = inertia.expressed_in(x);
        let r = RigidInertia::from_com(local.mass, &local.com, &local.inertia_com);
        let jd = &mut joints[j];
        jd.rigid_mass += r.mass;
        jd.rigid_h += r.h;
        jd.rigid_i += r.i_o;
        let b = x * nalgebra::Point3::from(*cob);
        jd.buoyancy_mass += rho * volume;
        jd.buoyancy_moment += b.coords * (rho * volume);
    }
    for (j, x, body) in bodies {
        add_mass(&mut joints, rho, *j, &body.inertia, body.volume, &body.center_of_buoyancy, x);
        if rho > 0.0 {
            if let Some(h) = &body.hydrodynamics {
                let h = h.expressed_in(x);
                let (r, l) = (h.radius, h.length);
                let section = std::f64::consts::PI * r * r;
                cylinders.push(Cylinder {
                    joint: *j,
                    center: h.center,
                    axis: h.axis.normalize(),
                    gauss_offset: l / (2.0 * 3f64.sqrt()),
                    added_mass: h.added_mass * rho * section * l,
                    added_inertia: h.added_mass * rho * section * l.powi(3) / 12.0,
                    linear: h.drag_linear * l / 2.0,
                    quadratic_normal: 0.5 * rho * h.drag_normal * 2.0 * r * l / 2.0,
                    quadratic_axial: 0.5 * 0.5 * rho * h.drag_axial * section,
                });
            }
        }
    }
    if let Some(p) = &env.payload {
        add_mass(&mut joints, rho, dof - 1, &p.inertia, p.volume, &p.center_of_buoyancy, payload_frame);
    }
    cylinders.sort_by_key(|c| c.joint);
    let cylinder_ranges = (0..dof).map(|j| (cylinders.partition_point(|c| c.joint < j), cylinders.partition_point(|c| c.joint <= j))).collect();
    DynamicsCache { joints, cylinders, cylinder_ranges, water: rho > 0.0, gravity: env.medium.gravity, current: env.medium.current }
}
