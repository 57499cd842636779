//! The bodies a model's joints move: mass properties, buoyancy, and the hydrodynamic cylinder each
//! body presents to the water.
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

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::Inertia;
use crate::error::{invalid, Result};

/// A rigid body: its mass properties and buoyancy data, fixed to a link frame or to the base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Name (the document's link number or the URDF link name).
    pub name: String,
    /// Index of the joint whose link frame carries the body, or `None` for the fixed base (frame {0}).
    pub joint: Option<usize>,
    /// Mass, COM and inertia about the COM, expressed in that link frame (or frame {0}). Mass 0 with
    /// a zero tensor is a massless shell (its volume and cylinder still count): what an identified
    /// model makes of every body but the first on a joint.
    pub inertia: Inertia,
    /// Displaced volume, m³ (0 when unknown).
    pub volume: f64,
    /// Centre of buoyancy in the same frame, m.
    pub center_of_buoyancy: Vector3<f64>,
    /// Drag and added-mass description (a cylinder, same frame); `None`: the body has neither.
    pub hydrodynamics: Option<Hydrodynamics>,
}

impl Body {
    /// Whether the body is a massless shell: mass exactly 0 and a zero inertia tensor.
    pub fn is_massless(&self) -> bool {
        self.inertia.mass == 0.0 && self.inertia.inertia_com == nalgebra::Matrix3::zeros()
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

/// Changes to a body's hydrodynamic cylinder: each `Some` replaces that value (link frame, SI).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HydrodynamicsChange {
    /// Centre of the cylinder, m.
    pub center: Option<Vector3<f64>>,
    /// Direction of its axis.
    pub axis: Option<Vector3<f64>>,
    /// Length, m.
    pub length: Option<f64>,
    /// Radius, m.
    pub radius: Option<f64>,
    /// `C_D` normal to the axis.
    pub drag_normal: Option<f64>,
    /// `C_ax` on the end face.
    pub drag_axial: Option<f64>,
    /// Linear drag per unit length, N·s/m².
    pub drag_linear: Option<f64>,
    /// `C_a` of the section.
    pub added_mass: Option<f64>,
}

impl HydrodynamicsChange {
    /// The cylinder `current` with these changes; a body without one (`None`) gets a new cylinder
    /// with the textbook coefficients, for which `center`, `axis`, `length` and `radius` are needed.
    /// The result is validated.
    pub fn applied_to(&self, current: Option<Hydrodynamics>) -> Result<Hydrodynamics> {
        let mut h = match (current, self.center, self.axis, self.length, self.radius) {
            (Some(h), ..) => h,
            (None, Some(c), Some(a), Some(l), Some(r)) => Hydrodynamics::cylinder(c, a, l, r),
            (None, ..) => {
                return Err(crate::error::bad_argument(
                    "center, axis, length, radius",
                    "the body has no hydrodynamic cylinder yet: give center, axis, length and radius",
                ))
            }
        };
        h.center = self.center.unwrap_or(h.center);
        h.axis = self.axis.unwrap_or(h.axis);
        h.length = self.length.unwrap_or(h.length);
        h.radius = self.radius.unwrap_or(h.radius);
        h.drag_normal = self.drag_normal.unwrap_or(h.drag_normal);
        h.drag_axial = self.drag_axial.unwrap_or(h.drag_axial);
        h.drag_linear = self.drag_linear.unwrap_or(h.drag_linear);
        h.added_mass = self.added_mass.unwrap_or(h.added_mass);
        h.validate("hydrodynamics")?;
        Ok(h)
    }
}
