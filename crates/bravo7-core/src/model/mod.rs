//! The robot model: an immutable serial chain of joints with the bodies they move.
//!
//! # Frames
//! - **world**: the frame everything is returned in. The model's `base` transform places
//! - **frame {0}** (the base frame: DH frame 0, or the URDF base link) in it.
//! - **link frame {i}**, `i = 1..=dof`: the frame moved by joint `i` as the model's description names it
//!   (standard DH: the DH frame at the end of row `i`; modified DH: the frame of row `i`; URDF: the
//!   child link of joint `i`).
//! - **tool frame**: a fixed transform after the last link frame (DH tool row, URDF tip link).
//!
//! Internally every joint moves about (or along) the local `+z` axis of its *joint frame*: a frame fixed
//! to the link, aligned so that the motion is `Rz(q)` or `Tz(q)`. The model stores, per joint, the
//! placement of its joint frame in the previous joint frame, and the fixed offset from the joint frame
//! to the link frame. That keeps the hot loops free of branches on conventions.
//!
//! # Joint variables
//! `q[i]` is the document's variable of joint `i`: for a DH row, `θ = q + offset` (revolute) or
//! `d = q + offset` (prismatic); for a URDF joint, the URDF position. The arm's own encoder readings may
//! use another zero and sign, described by an [`EncoderMap`].

pub(crate) mod chain;
pub mod dh;
pub mod inertia;
pub mod presets;
pub mod urdf;
pub mod urdf_export;

use nalgebra::{IsometryMatrix3, Rotation3, Unit, Vector3};
use serde::{Deserialize, Serialize};

use crate::dynamics::params::{self, DynamicsCache, Environment, Hydrodynamics, JointFriction, Medium, Payload};
use crate::error::{invalid, Error, Result};
pub use inertia::Inertia;

/// The most joints a model may have. Workspaces grow with the square of the dof (mass matrices) and
/// every serial arm of this field has fewer than a dozen joints: a larger chain is a malformed input,
/// refused before anything is sized for it.
pub const MAX_DOF: usize = 64;

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum JointKind {
    /// Rotation about the joint axis; `q` in rad.
    Revolute,
    /// Translation along the joint axis; `q` in m.
    Prismatic,
}

/// Limits of one joint, SI: position rad or m, velocity rad/s or m/s, effort N·m or N.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lowest position (`-inf` for none).
    pub lower: f64,
    /// Highest position (`+inf` for none).
    pub upper: f64,
    /// Largest speed magnitude (`+inf` for none).
    pub velocity: f64,
    /// Largest torque or force magnitude (`+inf` for none).
    pub effort: f64,
}

impl JointLimits {
    /// No limits at all.
    pub const NONE: JointLimits =
        JointLimits { lower: f64::NEG_INFINITY, upper: f64::INFINITY, velocity: f64::INFINITY, effort: f64::INFINITY };

    /// The interval random configurations are drawn from: the position limits, with −π / +π where a
    /// limit is infinite.
    pub fn sampling_range(&self) -> (f64, f64) {
        let lo = if self.lower.is_finite() { self.lower } else { -std::f64::consts::PI };
        let hi = if self.upper.is_finite() { self.upper } else { std::f64::consts::PI };
        (lo, hi)
    }

    /// The middle of the position limits, or 0 where a limit is infinite.
    pub fn mid(&self) -> f64 {
        if self.lower.is_finite() && self.upper.is_finite() {
            0.5 * (self.lower + self.upper)
        } else {
            0.0
        }
    }
}

/// A joint of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Unique name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// True when the joint turns without end stops (URDF `continuous`): positions wrap.
    pub continuous: bool,
    /// Position, velocity and effort limits.
    pub limits: JointLimits,
}

/// A rigid body: its mass properties and buoyancy data, fixed to a link frame or to the base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Body {
    /// Name (the document's link number or the URDF link name).
    pub name: String,
    /// Index of the joint whose link frame carries the body, or `None` for the fixed base (frame {0}).
    pub joint: Option<usize>,
    /// Mass, COM and inertia about the COM, expressed in that link frame (or frame {0}).
    pub inertia: Inertia,
    /// Displaced volume, m³ (0 when unknown).
    pub volume: f64,
    /// Centre of buoyancy in the same frame, m.
    pub center_of_buoyancy: Vector3<f64>,
    /// Drag and added-mass description (a cylinder, same frame); `None`: the body has neither.
    pub hydrodynamics: Option<Hydrodynamics>,
}

/// Maps the arm's own joint readings (encoders, the Reach protocol) to the model's `q` and back:
/// `q[i] = sign[i] · reading[i] + offset[i]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EncoderMap {
    /// `+1` or `-1` per joint.
    pub sign: Vec<f64>,
    /// Offset per joint, rad (or m).
    pub offset: Vec<f64>,
}

impl EncoderMap {
    /// Model variables from arm readings. Both slices have the model's dof.
    pub fn to_model(&self, reading: &[f64], q: &mut [f64]) -> Result<()> {
        crate::error::check_vector("reading", reading, self.sign.len())?;
        if q.len() != self.sign.len() {
            return Err(Error::SizeMismatch { what: "q", expected: self.sign.len(), got: q.len() });
        }
        for i in 0..q.len() {
            q[i] = self.sign[i] * reading[i] + self.offset[i];
        }
        Ok(())
    }

    /// Arm readings from model variables (the inverse of [`EncoderMap::to_model`]).
    pub fn to_reading(&self, q: &[f64], reading: &mut [f64]) -> Result<()> {
        crate::error::check_vector("q", q, self.sign.len())?;
        if reading.len() != self.sign.len() {
            return Err(Error::SizeMismatch { what: "reading", expected: self.sign.len(), got: reading.len() });
        }
        for i in 0..q.len() {
            reading[i] = self.sign[i] * (q[i] - self.offset[i]);
        }
        Ok(())
    }
}

/// A named frame of the model, for [`crate::Data::frame_pose`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// Frame {0}, fixed to the base.
    Base,
    /// Link frame {i+1}: the frame moved by joint `i` (0-based joint index).
    Link(usize),
    /// The tool frame.
    Tool,
}

/// An immutable, validated robot model. Build it with [`ModelBuilder`], [`dh::DhTable`],
/// [`urdf::from_urdf_str`] or a preset in [`presets`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    name: String,
    joints: Vec<Joint>,
    /// world ← frame {0}.
    base: IsometryMatrix3<f64>,
    /// The joint placements in the reduced form the kinematic loops run on.
    chain: chain::Chain,
    /// Per joint: joint frame ← link frame.
    link_offsets: Vec<IsometryMatrix3<f64>>,
    /// Last joint frame ← tool frame.
    tool_offset: IsometryMatrix3<f64>,
    bodies: Vec<Body>,
    encoder: Option<EncoderMap>,
    /// The DH table the model was built from, if any (for display and export).
    dh_table: Option<dh::DhTable>,
    /// Medium, payload, friction, armature.
    environment: Environment,
    /// Per-joint dynamic parameters derived from the bodies and the environment.
    dynamics: DynamicsCache,
}

impl Model {
    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// Number of joints (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.joints.len()
    }
    /// The joints, base to tip.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Lower position limits, rad or m (allocates; not for hot loops).
    pub fn lower(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.lower).collect()
    }
    /// Upper position limits, rad or m (allocates; not for hot loops).
    pub fn upper(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.upper).collect()
    }
    /// The bodies (may be empty for a purely kinematic model).
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Writes a configuration drawn uniformly from each joint's [`JointLimits::sampling_range`] into
    /// `q` (`dof` values), one draw per joint in order. No allocation.
    pub fn random_configuration(&self, rng: &mut crate::random::Rng, q: &mut [f64]) {
        for (qi, j) in q.iter_mut().zip(&self.joints) {
            let (lo, hi) = j.limits.sampling_range();
            *qi = rng.uniform(lo, hi);
        }
    }

    /// The middle of every joint's limits ([`JointLimits::mid`]), rad or m (allocates).
    pub fn mid_range(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.limits.mid()).collect()
    }

    /// Sum of the body masses, kg.
    pub fn total_mass(&self) -> f64 {
        self.bodies.iter().fold(0.0, |total, b| total + b.inertia.mass)
    }
    /// The map from the arm's own readings to `q`, when the model describes a real arm.
    pub fn encoder(&self) -> Option<&EncoderMap> {
        self.encoder.as_ref()
    }
    /// The DH table the model was built from, when it was built from one.
    pub fn dh_table(&self) -> Option<&dh::DhTable> {
        self.dh_table.as_ref()
    }
    /// world ← frame {0}.
    pub fn base(&self) -> &IsometryMatrix3<f64> {
        &self.base
    }
    /// Joint frame `i` ← link frame `i+1` (fixed).
    pub fn link_offset(&self, joint: usize) -> &IsometryMatrix3<f64> {
        &self.link_offsets[joint]
    }
    /// Last joint frame ← tool frame (fixed).
    pub fn tool_offset(&self) -> &IsometryMatrix3<f64> {
        &self.tool_offset
    }
    pub(crate) fn chain(&self) -> &chain::Chain {
        &self.chain
    }
    /// The frame that holds body `body`'s data, relative to the joint frame (identity-free lookup
    /// for later algorithms): joint frame ← body frame.
    pub fn body_frame_in_joint_frame(&self, body: &Body) -> IsometryMatrix3<f64> {
        match body.joint {
            Some(j) => self.link_offsets[j],
            None => IsometryMatrix3::identity(),
        }
    }

    /// The dynamic environment: medium, payload, friction, armature.
    pub fn environment(&self) -> &Environment {
        &self.environment
    }

    pub(crate) fn dynamics(&self) -> &DynamicsCache {
        &self.dynamics
    }

    /// Replaces the whole environment (validated); the model's dynamic parameters are re-derived,
    /// nothing is reallocated in any `Data`.
    pub fn set_environment(&mut self, environment: Environment) -> Result<()> {
        environment.validate(self.dof())?;
        self.environment = environment;
        self.rederive();
        Ok(())
    }

    /// Sets the medium (air, fresh water, sea water, any density; gravity; current).
    pub fn set_medium(&mut self, medium: Medium) -> Result<()> {
        self.set_environment(Environment { medium, ..self.environment.clone() })
    }

    /// Sets (or with `None` removes) the payload held at the tool.
    pub fn set_payload(&mut self, payload: Option<Payload>) -> Result<()> {
        self.set_environment(Environment { payload, ..self.environment.clone() })
    }

    /// Sets every joint's friction (`dof` entries).
    pub fn set_friction(&mut self, friction: Vec<JointFriction>) -> Result<()> {
        self.set_environment(Environment { friction, ..self.environment.clone() })
    }

    /// Switches friction on or off (the parameters are kept).
    pub fn set_friction_enabled(&mut self, enabled: bool) -> Result<()> {
        self.set_environment(Environment { friction_enabled: enabled, ..self.environment.clone() })
    }

    /// Sets every joint's armature (rotor inertia reflected to the joint), kg·m².
    pub fn set_armature(&mut self, armature: Vec<f64>) -> Result<()> {
        self.set_environment(Environment { armature, ..self.environment.clone() })
    }

    /// Switches the armature on or off (the values are kept).
    pub fn set_armature_enabled(&mut self, enabled: bool) -> Result<()> {
        self.set_environment(Environment { armature_enabled: enabled, ..self.environment.clone() })
    }

    /// Sets (or removes) body `index`'s hydrodynamic description, in its link frame.
    pub fn set_hydrodynamics(&mut self, index: usize, hydrodynamics: Option<Hydrodynamics>) -> Result<()> {
        if index >= self.bodies.len() {
            return Err(Error::SizeMismatch { what: "body index (must be < number of bodies)", expected: self.bodies.len(), got: index });
        }
        if let Some(h) = &hydrodynamics {
            h.validate(&format!("body {} hydrodynamics", self.bodies[index].name))?;
        }
        self.bodies[index].hydrodynamics = hydrodynamics;
        self.rederive();
        Ok(())
    }

    fn rederive(&mut self) {
        let bodies: Vec<_> = self
            .bodies
            .iter()
            .filter_map(|b| b.joint.map(|j| (j, self.link_offsets[j], b)))
            .collect();
        self.dynamics = params::derive(self.joints.len(), &bodies, &self.tool_offset, &self.environment);
    }

    /// The model as a URDF document: kinematics, limits, inertials (see [`urdf_export`]).
    pub fn to_urdf(&self) -> String {
        urdf_export::to_urdf(self)
    }

    /// A copy of the model with another name.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// A copy of the model with the given encoder map (validated).
    pub fn with_encoder(mut self, map: EncoderMap) -> Result<Self> {
        validate_encoder(&map, self.dof())?;
        self.encoder = Some(map);
        Ok(self)
    }

    /// Checks that `q` has `dof` finite entries.
    pub fn check_q(&self, what: &'static str, q: &[f64]) -> Result<()> {
        crate::error::check_vector(what, q, self.dof())
    }

    /// The same model with its parts validated again and its dynamic parameters re-derived (used
    /// after deserialisation).
    pub fn validated(mut self) -> Result<Self> {
        validate_parts(&self)?;
        self.rederive();
        Ok(self)
    }
}

/// Description of a moving joint given to the [`ModelBuilder`].
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// Unique name.
    pub name: String,
    /// Revolute or prismatic.
    pub kind: JointKind,
    /// Axis of motion in the frame where the joint sits (need not be unit; must be non-zero).
    pub axis: Vector3<f64>,
    /// Continuous (wrapping) joint.
    pub continuous: bool,
    /// Limits.
    pub limits: JointLimits,
}

/// Builds a [`Model`] from a chain of fixed transforms and joints, base to tip.
///
/// ```
/// use bravo7_core::model::{JointKind, JointLimits, JointSpec, ModelBuilder};
/// use nalgebra::{IsometryMatrix3, Translation3, Vector3};
/// let joint = |name: &str| JointSpec {
///     name: name.into(), kind: JointKind::Revolute, axis: Vector3::z(),
///     continuous: false, limits: JointLimits { lower: -3.0, upper: 3.0, velocity: 1.0, effort: 10.0 },
/// };
/// let link = IsometryMatrix3::from_parts(Translation3::new(0.5, 0.0, 0.0), Default::default());
/// let model = ModelBuilder::new("planar 2R")
///     .joint(joint("j1"), IsometryMatrix3::identity(), link)
///     .joint(joint("j2"), IsometryMatrix3::identity(), link)
///     .build()
///     .unwrap();
/// assert_eq!(model.dof(), 2);
/// ```
#[derive(Debug, Clone)]
pub struct ModelBuilder {
    name: String,
    base: IsometryMatrix3<f64>,
    pending: IsometryMatrix3<f64>,
    joints: Vec<Joint>,
    placements: Vec<IsometryMatrix3<f64>>,
    link_offsets: Vec<IsometryMatrix3<f64>>,
    tool: IsometryMatrix3<f64>,
    bodies: Vec<Body>,
    encoder: Option<EncoderMap>,
    dh_table: Option<dh::DhTable>,
    friction: Option<Vec<JointFriction>>,
    problems: Vec<Error>,
    joints_over_limit: usize,
}

impl ModelBuilder {
    /// An empty chain whose frame {0} is the world frame.
    pub fn new(name: impl Into<String>) -> Self {
        ModelBuilder {
            name: name.into(),
            base: IsometryMatrix3::identity(),
            pending: IsometryMatrix3::identity(),
            joints: Vec::new(),
            placements: Vec::new(),
            link_offsets: Vec::new(),
            tool: IsometryMatrix3::identity(),
            bodies: Vec::new(),
            encoder: None,
            dh_table: None,
            friction: None,
            problems: Vec::new(),
            joints_over_limit: 0,
        }
    }

    /// Places frame {0} in the world (world ← frame {0}). Call before adding segments.
    pub fn base(mut self, world_from_base: IsometryMatrix3<f64>) -> Self {
        if !self.joints.is_empty() || self.pending != self.base {
            self.problems.push(invalid("base", "the base must be set before any segment"));
        }
        self.base = world_from_base;
        self.pending = world_from_base;
        self
    }

    /// Appends a fixed transform (e.g. a fixed DH row or URDF fixed joint).
    pub fn fixed(mut self, transform: IsometryMatrix3<f64>) -> Self {
        self.pending *= transform;
        self
    }

    /// Appends a joint: the fixed transform `pre`, the joint's motion, then the fixed transform `post`.
    /// The joint's link frame is the frame after `post`.
    pub fn joint(mut self, spec: JointSpec, pre: IsometryMatrix3<f64>, post: IsometryMatrix3<f64>) -> Self {
        if self.joints.len() >= MAX_DOF {
            // Reported once, at build; further joints are counted, not stored.
            self.joints_over_limit += 1;
            return self;
        }
        let norm = spec.axis.norm();
        if !(norm.is_finite() && norm > 1e-12) {
            self.problems.push(invalid(format!("joint {} axis", spec.name), format!("must be a non-zero finite vector, got {:?}", spec.axis.as_slice())));
            return self;
        }
        let align = align_z_with(&Unit::new_normalize(spec.axis));
        let align_iso = IsometryMatrix3::from_parts(Default::default(), align);
        self.placements.push(self.pending * pre * align_iso);
        let offset = align_iso.inverse() * post;
        self.link_offsets.push(offset);
        self.pending = offset;
        self.joints.push(Joint { name: spec.name, kind: spec.kind, continuous: spec.continuous, limits: spec.limits });
        self
    }

    /// Sets the tool frame as a fixed transform after everything appended so far (last link frame ←
    /// tool frame, composed with any fixed segments appended after the last joint).
    pub fn tool(mut self, transform: IsometryMatrix3<f64>) -> Self {
        self.tool = transform;
        self
    }

    /// Adds a body; its data are expressed in the link frame of `body.joint` (or frame {0}).
    pub fn body(mut self, body: Body) -> Self {
        self.bodies.push(body);
        self
    }

    /// Sets the encoder map.
    pub fn encoder(mut self, map: EncoderMap) -> Self {
        self.encoder = Some(map);
        self
    }

    /// Sets the joints' friction (one entry per joint, checked at build).
    pub fn friction(mut self, friction: Vec<JointFriction>) -> Self {
        self.friction = Some(friction);
        self
    }

    /// Records the DH table the chain was built from (kept by the model for display and export).
    pub fn dh_table(mut self, table: dh::DhTable) -> Self {
        self.dh_table = Some(table);
        self
    }

    /// Number of joints appended so far.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Validates and builds the model.
    pub fn build(mut self) -> Result<Model> {
        if self.joints_over_limit > 0 {
            let given = MAX_DOF + self.joints_over_limit;
            return Err(invalid("chain", format!("a model has at most {MAX_DOF} moving joints (MAX_DOF), got {given}")));
        }
        if let Some(p) = self.problems.into_iter().next() {
            return Err(p);
        }
        if self.joints.is_empty() {
            return Err(invalid("chain", "a model needs at least one moving joint"));
        }
        for (i, p) in self.placements.iter().chain(&self.link_offsets).enumerate() {
            validate_transform(&format!("segment {i}"), p)?;
        }
        let (chain, link_offsets, tool_offset) = chain::reduce(&self.placements, &self.link_offsets, &(self.pending * self.tool))?;
        let n = self.joints.len();
        let mut environment = Environment::new(n);
        if let Some(f) = self.friction {
            environment.friction = f;
        }
        let mut model = Model {
            name: self.name,
            joints: std::mem::take(&mut self.joints),
            base: self.base,
            chain,
            link_offsets,
            tool_offset,
            bodies: self.bodies,
            encoder: self.encoder,
            dh_table: self.dh_table,
            environment,
            dynamics: params::derive(0, &[], &IsometryMatrix3::identity(), &Environment::new(0)),
        };
        validate_parts(&model)?;
        model.rederive();
        Ok(model)
    }
}

/// A rotation taking `+z` onto `axis`, exact for the six signed coordinate axes.
fn align_z_with(axis: &Unit<Vector3<f64>>) -> Rotation3<f64> {
    use std::f64::consts::{FRAC_PI_2, PI};
    let a = axis.into_inner();
    let exact = [
        (Vector3::z(), Rotation3::identity()),
        (-Vector3::z(), Rotation3::from_axis_angle(&Vector3::x_axis(), PI)),
        (Vector3::x(), Rotation3::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2)),
        (-Vector3::x(), Rotation3::from_axis_angle(&Vector3::y_axis(), -FRAC_PI_2)),
        (Vector3::y(), Rotation3::from_axis_angle(&Vector3::x_axis(), -FRAC_PI_2)),
        (-Vector3::y(), Rotation3::from_axis_angle(&Vector3::x_axis(), FRAC_PI_2)),
    ];
    for (v, r) in exact {
        if (a - v).norm() < 1e-15 {
            return r;
        }
    }
    // Not antiparallel to z here (that case is exact above), so rotation_between exists.
    Rotation3::rotation_between(&Vector3::z(), &a).unwrap_or_else(Rotation3::identity)
}

fn validate_encoder(map: &EncoderMap, dof: usize) -> Result<()> {
    if map.sign.len() != dof || map.offset.len() != dof {
        return Err(invalid(
            "encoder map",
            format!("needs {dof} signs and offsets, got {} and {}", map.sign.len(), map.offset.len()),
        ));
    }
    for (i, (&s, &o)) in map.sign.iter().zip(&map.offset).enumerate() {
        if s != 1.0 && s != -1.0 {
            return Err(invalid(format!("encoder map joint {}", i + 1), format!("sign must be +1 or -1, got {s}")));
        }
        if !o.is_finite() {
            return Err(invalid(format!("encoder map joint {}", i + 1), format!("offset must be finite, got {o}")));
        }
    }
    Ok(())
}

fn validate_transform(what: &str, t: &IsometryMatrix3<f64>) -> Result<()> {
    let r = t.rotation.matrix();
    if !(r.iter().all(|v| v.is_finite()) && t.translation.vector.iter().all(|v| v.is_finite())) {
        return Err(invalid(what, format!("transform has non-finite entries: {}", t.to_homogeneous())));
    }
    let err = (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max();
    if err > 1e-9 || r.determinant() < 0.0 {
        return Err(invalid(what, format!("rotation is not orthonormal and right-handed (|RᵀR − I| = {err:e})")));
    }
    Ok(())
}

fn validate_parts(m: &Model) -> Result<()> {
    let n = m.joints.len();
    if m.chain.steps.len() != n || m.link_offsets.len() != n {
        return Err(invalid("chain", "placements and link offsets must have one entry per joint"));
    }
    validate_transform("first joint placement", &m.chain.first)?;
    validate_transform("base", &m.base)?;
    validate_transform("tool", &m.tool_offset)?;
    for (i, j) in m.joints.iter().enumerate() {
        let what = format!("joint {} ({})", i + 1, j.name);
        if j.name.is_empty() {
            return Err(invalid(what, "joint names must not be empty"));
        }
        if m.joints[..i].iter().any(|o| o.name == j.name) {
            return Err(invalid(what, "joint names must be unique"));
        }
        let s = &m.chain.steps[i];
        if let chain::Placement::General(k) = s.placement {
            if k >= m.chain.general.len() {
                return Err(invalid(format!("{what} placement"), "refers to a missing general placement"));
            }
        }
        validate_transform(&format!("{what} placement"), &m.chain.placement(i))?;
        if !s.theta_offset.is_finite() {
            return Err(invalid(format!("{what} placement"), format!("invalid reduced placement {s:?}")));
        }
        validate_transform(&format!("{what} link offset"), &m.link_offsets[i])?;
        let l = &j.limits;
        if l.lower.is_nan() || l.upper.is_nan() || l.lower > l.upper {
            return Err(invalid(what, format!("position limits must satisfy lower <= upper, got [{}, {}]", l.lower, l.upper)));
        }
        if l.lower == f64::INFINITY || l.upper == f64::NEG_INFINITY {
            return Err(invalid(what, format!("position limits [{}, {}] leave no admissible position", l.lower, l.upper)));
        }
        if !(l.velocity > 0.0) || !(l.effort > 0.0) {
            return Err(invalid(what, format!("velocity and effort limits must be > 0 (use inf for none), got {} and {}", l.velocity, l.effort)));
        }
    }
    for b in &m.bodies {
        let what = format!("body {}", b.name);
        if let Some(j) = b.joint {
            if j >= n {
                return Err(invalid(what, format!("is attached to joint index {j}, but the model has {n} joints")));
            }
        }
        b.inertia.validate(&what)?;
        if !(b.volume.is_finite() && b.volume >= 0.0) {
            return Err(invalid(what, format!("volume must be finite and >= 0 m³, got {}", b.volume)));
        }
        if !b.center_of_buoyancy.iter().all(|v| v.is_finite()) {
            return Err(invalid(what, "centre of buoyancy must be finite"));
        }
    }
    if let Some(map) = &m.encoder {
        validate_encoder(map, n)?;
    }
    for b in &m.bodies {
        if let Some(h) = &b.hydrodynamics {
            h.validate(&format!("body {} hydrodynamics", b.name))?;
        }
    }
    m.environment.validate(n)
}
