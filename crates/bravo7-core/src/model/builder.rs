//! [`ModelBuilder`]: a chain of fixed transforms and joints, base to tip, into a validated [`Model`];
//! and the validation every model passes, however it was made (built, imported or deserialised).

use nalgebra::{IsometryMatrix3, Rotation3, Unit, Vector3};

use super::encoder::validate_encoder;
use super::transform::{self, MAX_BASE_TRANSLATION, MAX_TRANSLATION};
use super::{chain, derived, dh, Body, EncoderMap, Environment, Joint, JointFriction, JointSpec, Model, MAX_DOF};
use crate::error::{invalid, Error, Result};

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
            self.problems.push(invalid(
                format!("joint {} axis", spec.name),
                format!("must be a non-zero finite vector, got {:?}", spec.axis.as_slice()),
            ));
            return self;
        }
        let align = align_z_with(&Unit::new_normalize(spec.axis));
        let align_iso = IsometryMatrix3::from_parts(Default::default(), align);
        self.placements.push(self.pending * pre * align_iso);
        let offset = align_iso.inverse() * post;
        self.link_offsets.push(offset);
        self.pending = offset;
        let continuous = spec.continuous || Joint::turns_without_end(spec.kind, &spec.limits);
        self.joints.push(Joint { name: spec.name, kind: spec.kind, continuous, limits: spec.limits });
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
            // Segment 0 holds the base.
            if i == 0 {
                validate_world_transform("segment 0 (with the base)", p)?;
            } else {
                validate_transform(&format!("segment {i}"), p)?;
            }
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
            actuators: None,
            dh_table: self.dh_table,
            environment,
            collision: super::CollisionGeometry::new(n),
            dynamics: derived::DynamicsCache::default(),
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

pub(crate) fn validate_transform(what: &str, t: &IsometryMatrix3<f64>) -> Result<()> {
    check_transform(what, t, MAX_TRANSLATION, "MAX_TRANSLATION")
}

/// [`validate_transform`] for what places the model in the world (its base, its first joint).
fn validate_world_transform(what: &str, t: &IsometryMatrix3<f64>) -> Result<()> {
    check_transform(what, t, MAX_BASE_TRANSLATION, "MAX_BASE_TRANSLATION")
}

fn check_transform(what: &str, t: &IsometryMatrix3<f64>, limit: f64, name: &str) -> Result<()> {
    transform::check(t, limit, name).map_err(|message| invalid(what, message))
}

pub(crate) fn validate_parts(m: &Model) -> Result<()> {
    let n = m.joints.len();
    if n == 0 || n > MAX_DOF {
        return Err(invalid("chain", format!("a model has 1 to {MAX_DOF} moving joints (MAX_DOF), got {n}")));
    }
    if m.chain.steps.len() != n || m.link_offsets.len() != n {
        return Err(invalid("chain", "placements and link offsets must have one entry per joint"));
    }
    validate_world_transform("first joint placement", &m.chain.first)?;
    validate_world_transform("base", &m.base)?;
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
            return Err(invalid(
                what,
                format!("velocity and effort limits must be > 0 (use inf for none), got {} and {}", l.velocity, l.effort),
            ));
        }
    }
    for b in &m.bodies {
        let what = format!("body {}", b.name);
        if let Some(j) = b.joint {
            if j >= n {
                return Err(invalid(what, format!("is attached to joint index {j}, but the model has {n} joints")));
            }
        }
        if !b.is_massless() {
            b.inertia.validate(&what)?;
        }
        // Finite but absurd values (a tampered file or pickle) would overflow the dynamics.
        use super::environment::check_magnitude;
        check_magnitude(&format!("{what} mass"), "kg", &[b.inertia.mass], true)?;
        check_magnitude(&format!("{what} com"), "m", b.inertia.com.as_slice(), false)?;
        check_magnitude(&format!("{what} inertia"), "kg·m²", b.inertia.inertia_com.as_slice(), false)?;
        check_magnitude(&format!("{what} volume"), "m³", &[b.volume], true)?;
        check_magnitude(&format!("{what} centre of buoyancy"), "m", b.center_of_buoyancy.as_slice(), false)?;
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
    if let Some(actuators) = &m.actuators {
        super::actuator::validate_actuators(actuators, n)?;
    }
    for b in &m.bodies {
        if let Some(h) = &b.hydrodynamics {
            h.validate(&format!("body {} hydrodynamics", b.name))?;
        }
    }
    m.environment.validate(n)
}
