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

mod actuator;
mod body;
mod builder;
pub(crate) mod chain;
pub(crate) mod derived;
pub mod dh;
mod encoder;
pub mod environment;
pub mod geometry;
pub mod inertia;
mod joint;
pub mod mjcf_export;
pub mod presets;
pub mod transform;
pub mod urdf;
pub mod urdf_export;

use nalgebra::IsometryMatrix3;
use serde::{Deserialize, Serialize};

pub use actuator::Actuator;
pub use body::{Body, Hydrodynamics, HydrodynamicsChange};
pub use builder::ModelBuilder;
pub use encoder::EncoderMap;
pub use environment::{Environment, JointFriction, Medium, Payload, GRAVITY, MAX_MAGNITUDE};
pub use geometry::{CollisionGeometry, CollisionObject};
pub use inertia::Inertia;
pub use joint::{Joint, JointKind, JointLimits, JointSpec, MAX_DOF};

use crate::error::{invalid, Result};
use derived::DynamicsCache;

/// A [`Model`] as stored (serde), before it is validated: the same fields, read as they are.
#[derive(Deserialize)]
struct StoredModel {
    name: String,
    joints: Vec<Joint>,
    base: IsometryMatrix3<f64>,
    chain: chain::Chain,
    link_offsets: Vec<IsometryMatrix3<f64>>,
    tool_offset: IsometryMatrix3<f64>,
    bodies: Vec<Body>,
    encoder: Option<EncoderMap>,
    actuators: Option<Vec<Actuator>>,
    dh_table: Option<dh::DhTable>,
    environment: Environment,
    collision: CollisionGeometry,
}

impl TryFrom<StoredModel> for Model {
    type Error = crate::error::Error;

    fn try_from(m: StoredModel) -> Result<Model> {
        Model {
            name: m.name,
            joints: m.joints,
            base: m.base,
            chain: m.chain,
            link_offsets: m.link_offsets,
            tool_offset: m.tool_offset,
            bodies: m.bodies,
            encoder: m.encoder,
            actuators: m.actuators,
            dh_table: m.dh_table,
            environment: m.environment,
            collision: m.collision,
            dynamics: DynamicsCache::default(),
        }
        .validated()
    }
}

/// A [`Model`] as stored before models carried their actuators (format 1 of the Python binding's
/// pickles): the same fields but `actuators`. It converts (validated) into a model without them.
#[derive(Deserialize)]
pub struct StoredModelWithoutActuators {
    name: String,
    joints: Vec<Joint>,
    base: IsometryMatrix3<f64>,
    chain: chain::Chain,
    link_offsets: Vec<IsometryMatrix3<f64>>,
    tool_offset: IsometryMatrix3<f64>,
    bodies: Vec<Body>,
    encoder: Option<EncoderMap>,
    dh_table: Option<dh::DhTable>,
    environment: Environment,
}

impl TryFrom<StoredModelWithoutActuators> for Model {
    type Error = crate::error::Error;

    fn try_from(m: StoredModelWithoutActuators) -> Result<Model> {
        StoredModelWithoutGeometry {
            name: m.name,
            joints: m.joints,
            base: m.base,
            chain: m.chain,
            link_offsets: m.link_offsets,
            tool_offset: m.tool_offset,
            bodies: m.bodies,
            encoder: m.encoder,
            actuators: None,
            dh_table: m.dh_table,
            environment: m.environment,
        }
        .try_into()
    }
}

/// A [`Model`] as stored before models carried their collision geometry (format 2 of the Python
/// binding's pickles): the same fields but `collision`. It converts (validated) into a model
/// without collision objects.
#[derive(Deserialize)]
pub struct StoredModelWithoutGeometry {
    name: String,
    joints: Vec<Joint>,
    base: IsometryMatrix3<f64>,
    chain: chain::Chain,
    link_offsets: Vec<IsometryMatrix3<f64>>,
    tool_offset: IsometryMatrix3<f64>,
    bodies: Vec<Body>,
    encoder: Option<EncoderMap>,
    actuators: Option<Vec<Actuator>>,
    dh_table: Option<dh::DhTable>,
    environment: Environment,
}

impl TryFrom<StoredModelWithoutGeometry> for Model {
    type Error = crate::error::Error;

    fn try_from(m: StoredModelWithoutGeometry) -> Result<Model> {
        let dof = m.joints.len();
        StoredModel {
            name: m.name,
            joints: m.joints,
            base: m.base,
            chain: m.chain,
            link_offsets: m.link_offsets,
            tool_offset: m.tool_offset,
            bodies: m.bodies,
            encoder: m.encoder,
            actuators: m.actuators,
            dh_table: m.dh_table,
            environment: m.environment,
            collision: CollisionGeometry::new(dof),
        }
        .try_into()
    }
}

/// A named frame of the model, for [`crate::Data::frame_pose`] (and the frame a
/// [`CollisionObject`] rides on).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Frame {
    /// Frame {0}, fixed to the base.
    Base,
    /// Link frame {i+1}: the frame moved by joint `i` (0-based joint index).
    Link(usize),
    /// The tool frame.
    Tool,
    /// The world frame itself (identity pose): what a [`CollisionObject`] that is an obstacle in the
    /// arm's surroundings (a tank wall, the floor, a frame box) rides on. Fixed, as the base is.
    World,
}

/// An immutable, validated robot model. Build it with [`ModelBuilder`], [`dh::DhTable`],
/// [`urdf::from_urdf_str`] or a preset in [`presets`]. Deserialising one (serde) validates it and
/// rebuilds its derived parameters, so a model read from anywhere is as checked as a built one.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "StoredModel")]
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
    /// The arm's actuators (motor and gearbox per joint), when its document gives them.
    actuators: Option<Vec<Actuator>>,
    /// The DH table the model was built from, if any (for display and export).
    dh_table: Option<dh::DhTable>,
    /// Medium, payload, friction, armature.
    environment: Environment,
    /// The solids on the model's frames and the pairs never checked (empty unless given).
    collision: CollisionGeometry,
    /// Per-joint dynamic parameters derived from the bodies and the environment: not serialised,
    /// rebuilt by [`Model::validated`] after loading.
    #[serde(skip)]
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
    /// The arm's actuators, one per joint (base to tip), when the model describes a real arm whose
    /// document gives them (the presets); `None` for a DH table or URDF without them.
    pub fn actuators(&self) -> Option<&[Actuator]> {
        self.actuators.as_deref()
    }
    /// Joint torque per motor current of each joint, N·m/A ([`Actuator::torque_per_amp`]), when the
    /// model has actuators (allocates).
    pub fn torque_per_amp(&self) -> Option<Vec<f64>> {
        self.actuators.as_ref().map(|a| a.iter().map(Actuator::torque_per_amp).collect())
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

    /// The model in another environment (validated); its dynamic parameters are re-derived. A model
    /// never changes once built: this consumes it and returns the new one (clone first to keep both).
    /// A `Data` made for the old model serves the new one (same dof).
    pub fn with_environment(mut self, environment: Environment) -> Result<Self> {
        environment.validate(self.dof())?;
        self.environment = environment;
        self.rederive();
        Ok(self)
    }

    /// The model in another medium (air, fresh water, sea water, any density; gravity; current).
    pub fn with_medium(self, medium: Medium) -> Result<Self> {
        let environment = Environment { medium, ..self.environment.clone() };
        self.with_environment(environment)
    }

    /// The model holding `payload` at the tool (`None`: no payload).
    pub fn with_payload(self, payload: Option<Payload>) -> Result<Self> {
        let environment = Environment { payload, ..self.environment.clone() };
        self.with_environment(environment)
    }

    /// The model with every joint's friction replaced (`dof` entries).
    pub fn with_friction(self, friction: Vec<JointFriction>) -> Result<Self> {
        let environment = Environment { friction, ..self.environment.clone() };
        self.with_environment(environment)
    }

    /// The model with friction switched on or off (the parameters are kept).
    pub fn with_friction_enabled(self, enabled: bool) -> Result<Self> {
        let environment = Environment { friction_enabled: enabled, ..self.environment.clone() };
        self.with_environment(environment)
    }

    /// The model with every joint's armature (rotor inertia reflected to the joint) replaced, kg·m².
    pub fn with_armature(self, armature: Vec<f64>) -> Result<Self> {
        let environment = Environment { armature, ..self.environment.clone() };
        self.with_environment(environment)
    }

    /// The model with the armature switched on or off (the values are kept).
    pub fn with_armature_enabled(self, enabled: bool) -> Result<Self> {
        let environment = Environment { armature_enabled: enabled, ..self.environment.clone() };
        self.with_environment(environment)
    }

    /// The model with body `index`'s hydrodynamic description replaced (`None`: removed), given in
    /// the body's link frame.
    pub fn with_hydrodynamics(mut self, index: usize, hydrodynamics: Option<Hydrodynamics>) -> Result<Self> {
        if index >= self.bodies.len() {
            return Err(invalid("body index", format!("must be < {} (the number of bodies), got {index}", self.bodies.len())));
        }
        if let Some(h) = &hydrodynamics {
            h.validate(&format!("body {} hydrodynamics", self.bodies[index].name))?;
        }
        self.bodies[index].hydrodynamics = hydrodynamics;
        self.rederive();
        Ok(self)
    }

    fn rederive(&mut self) {
        let bodies: Vec<_> = self.bodies.iter().filter_map(|b| b.joint.map(|j| (j, self.link_offsets[j], b))).collect();
        self.dynamics = derived::derive(self.joints.len(), &bodies, &self.tool_offset, &self.environment);
    }

    /// A copy of the model with other bodies (validated; the dynamics re-derived). Each body's
    /// `joint` must be a joint of this model (or `None` for the base).
    pub fn with_bodies(mut self, bodies: Vec<Body>) -> Result<Self> {
        self.bodies = bodies;
        self.validated()
    }

    /// The model as a URDF document: kinematics, limits, inertials and the collision objects on the
    /// arm's frames (see [`urdf_export`]).
    pub fn to_urdf(&self) -> String {
        urdf_export::to_urdf(self)
    }

    /// The allowed collision pairs as an SRDF document for the links of [`Model::to_urdf`], as far as
    /// SRDF's link pairs hold them exactly (see [`urdf_export::to_srdf`]).
    pub fn to_srdf(&self) -> String {
        urdf_export::to_srdf(self)
    }

    /// The model as an MJCF (MuJoCo XML) document: kinematics, limits, inertials, armature, joint
    /// friction, motors, gravity, buoyancy and the drag cylinders as MuJoCo fluid geoms, SI units,
    /// world axes for the medium (see [`mjcf_export`] and docs/mujoco.md).
    pub fn to_mjcf(&self) -> String {
        mjcf_export::to_mjcf(self)
    }

    /// A copy of the model with another name.
    pub fn with_name(mut self, name: impl Into<String>) -> Self {
        self.name = name.into();
        self
    }

    /// A copy of the model with the given encoder map (validated).
    pub fn with_encoder(mut self, map: EncoderMap) -> Result<Self> {
        encoder::validate_encoder(&map, self.dof())?;
        self.encoder = Some(map);
        Ok(self)
    }

    /// A copy of the model with the given actuators (validated: one per joint, positive and finite);
    /// `None` removes them.
    pub fn with_actuators(mut self, actuators: Option<Vec<Actuator>>) -> Result<Self> {
        if let Some(a) = &actuators {
            actuator::validate_actuators(a, self.dof())?;
        }
        self.actuators = actuators;
        Ok(self)
    }

    /// The collision objects on the model's frames and the allowed pairs (empty for a model built
    /// from a DH table; a URDF's `<collision>` primitives for one read from URDF; the presets carry
    /// the manufacturer's URDF primitives).
    pub fn collision_geometry(&self) -> &CollisionGeometry {
        &self.collision
    }

    /// A copy of the model with other collision geometry, validated against the model's frames
    /// (the geometry must be for `dof` joints, see [`CollisionGeometry::new`]).
    pub fn with_collision_geometry(mut self, geometry: CollisionGeometry) -> Result<Self> {
        geometry.validate_for(self.dof())?;
        self.collision = geometry;
        Ok(self)
    }

    /// Checks that `q` has `dof` finite entries.
    pub fn check_q(&self, what: &'static str, q: &[f64]) -> Result<()> {
        crate::error::check_vector(what, q, self.dof())
    }

    /// The same model with its parts validated again and its dynamic parameters re-derived (used
    /// after deserialisation).
    pub fn validated(mut self) -> Result<Self> {
        builder::validate_parts(&self)?;
        self.collision.validate_for(self.dof())?;
        // Models stored before the rule: a revolute joint without end stops is continuous.
        for j in &mut self.joints {
            j.continuous |= Joint::turns_without_end(j.kind, &j.limits);
        }
        self.rederive();
        Ok(self)
    }
}
