//! Random kinematic chains for the dynamics' tests: what the presets do not have (prismatic joints,
//! general and nearly parallel placements, a cylinder in any direction).

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Unit, Vector3};

use crate::model::{presets, Body, Hydrodynamics, Inertia, JointFriction, JointKind, JointLimits, JointSpec, Model, ModelBuilder, Payload};
use crate::random::Rng;

/// A random chain with generic, parallel and nearly parallel axes, prismatic joints, and a body
/// on every joint.
pub(crate) fn random_chain(rng: &mut Rng, n: usize) -> Model {
    let mut b = ModelBuilder::new("random");
    for i in 0..n {
        let axis = Unit::new_normalize(Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)));
        let rotation = match i % 3 {
            0 => Rotation3::from_axis_angle(&axis, rng.uniform(-3.0, 3.0)),
            1 => Rotation3::from_axis_angle(&Vector3::x_axis(), 1e-6), // nearly parallel: general placement
            _ => Rotation3::identity(),                                // parallel
        };
        let origin = IsometryMatrix3::from_parts(
            Translation3::new(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3)),
            rotation,
        );
        let kind = if i % 4 == 3 { JointKind::Prismatic } else { JointKind::Revolute };
        let spec = JointSpec { name: format!("j{i}"), kind, axis: Vector3::z(), continuous: false, limits: JointLimits::NONE };
        b = b.joint(spec, origin, IsometryMatrix3::identity());
        let com = Vector3::new(rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1));
        let inertia = Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.04));
        b = b.body(Body {
            name: format!("b{i}"),
            joint: Some(i),
            inertia: Inertia::new(rng.uniform(0.5, 2.0), com, inertia),
            volume: 0.0,
            center_of_buoyancy: com,
            // A cylinder in any direction (used in a fluid only).
            hydrodynamics: Some(Hydrodynamics::cylinder(
                Vector3::new(rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2)),
                Vector3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)),
                rng.uniform(0.05, 0.5),
                rng.uniform(0.01, 0.08),
            )),
        });
    }
    b.build().unwrap()
}

/// Every preset, then random chains of 1 to 8 joints drawn from `rng`: the models the joint-frame
/// algorithms are compared with the world-coordinate ones on.
pub(crate) fn presets_and_random_chains(rng: &mut Rng) -> Vec<Model> {
    let mut models: Vec<Model> = presets::PRESET_NAMES.iter().map(|n| presets::by_name(n).unwrap().unwrap()).collect();
    for n in 1..=8 {
        models.push(random_chain(rng, n));
    }
    models
}

/// A payload with volume (so buoyant) and its centre of buoyancy off its COM, for the tests in a fluid.
pub(crate) fn wet_payload() -> Payload {
    Payload {
        inertia: Inertia::new(0.5, Vector3::new(0.02, 0.0, 0.03), Matrix3::from_diagonal(&Vector3::new(1e-3, 2e-3, 1.5e-3))),
        volume: 4e-4,
        center_of_buoyancy: Vector3::new(0.02, 0.0, 0.02),
    }
}

/// `model` with the same smooth Coulomb (`coulomb` N·m, knee `smoothing_velocity` rad/s) and viscous
/// (`viscous` N·m·s/rad) friction on every joint: the derivative tests' friction.
pub(crate) fn with_friction(model: &Model, coulomb: f64, viscous: f64, smoothing_velocity: f64) -> Model {
    model.clone().with_friction(vec![JointFriction { coulomb, viscous, smoothing_velocity }; model.dof()]).unwrap()
}
