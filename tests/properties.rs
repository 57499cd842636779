//! Property tests of the dynamics on random serial arms (proptest): random DH tables of 1..=8
//! revolute and prismatic joints, standard or modified, a body on every joint with a random mass,
//! COM and physically valid inertia (`R diag(I₁, I₂, I₃) Rᵀ`, principal moments satisfying the
//! triangle inequality), random states — in air and in fresh water (buoyancy, added mass, drag).
//!
//! Identities checked on each case, none of them with values the code under test produced:
//! - `aba(q, v, rnea(q, v, a)) = a`;
//! - `M(q)` from `mass_matrix` is symmetric positive definite and its columns are
//!   `rnea(q, 0, eᵢ) − rnea(q, 0, 0)`;
//! - `Ṁ − 2C` is skew-symmetric, `Ṁ` by central differences along `v`;
//! - power balance along the motion `aba` gives: `dE/dt = vᵀτ` without drag (so `dE/dt = 0` at
//!   `τ = 0`), `dE/dt = −vᵀτ_drag ≤ 0` at `τ = 0` in water with drag, `E` from `energy`, `dE/dt` by
//!   fourth-order central differences over steps of 1e-4 s.
//!
//! The runs are seeded (the same cases every run); the case counts keep the file under 30 s in
//! the dev profile.

use bravo7::dynamics::{aba, coriolis_matrix, energy, gravity_torque, mass_matrix, rnea};
use bravo7::kinematics::forward_kinematics;
use bravo7::model::dh::{DhConvention, DhRow, DhTable};
use bravo7::model::{Body, Inertia};
use bravo7::model::{Hydrodynamics, Medium};
use bravo7::{Data, Model};
use nalgebra::{DVector, Matrix3, Rotation3, Unit, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Cases per property (each case is one random arm and one random state, in every medium the
/// property is checked in). The four properties run in about 5 s in the dev profile on the project's
/// 2-core machine.
const CASES: u32 = 20_000;

fn config() -> Config {
    Config { cases: CASES, rng_seed: RngSeed::Fixed(0xB7A7_0007), failure_persistence: None, max_shrink_iters: 2000, ..Config::default() }
}

#[derive(Debug, Clone)]
struct Row {
    d: f64,
    theta: f64,
    a: f64,
    alpha: f64,
    prismatic: bool,
}

#[derive(Debug, Clone)]
struct BodySpec {
    mass: f64,
    com: [f64; 3],
    /// Principal moments, kg·m² (the triangle inequality holds strictly).
    principal: [f64; 3],
    /// Principal axes: a rotation by `angle` about `axis`.
    axis: [f64; 3],
    angle: f64,
    /// Displaced volume as a fraction of the body's own volume of water (0.2..1.5: sinks or floats).
    buoyancy: f64,
    center_of_buoyancy: [f64; 3],
    /// Cylinder of the hydrodynamics: axis, length, radius.
    cylinder: ([f64; 3], f64, f64),
}

#[derive(Debug, Clone)]
struct Arm {
    modified: bool,
    rows: Vec<Row>,
    bodies: Vec<BodySpec>,
}

#[derive(Debug, Clone)]
struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    tau: Vec<f64>,
}

fn vec3(range: f64) -> impl Strategy<Value = [f64; 3]> {
    [-range..range, -range..range, -range..range]
}

fn row() -> impl Strategy<Value = Row> {
    use std::f64::consts::PI;
    (-0.4..0.4f64, -PI..PI, -0.4..0.4f64, -PI..PI, proptest::bool::weighted(0.25)).prop_map(|(d, theta, a, alpha, prismatic)| Row {
        d,
        theta,
        a,
        alpha,
        prismatic,
    })
}

fn body() -> impl Strategy<Value = BodySpec> {
    (
        0.1..5.0f64,
        vec3(0.2),
        (1e-3..0.1f64, 1e-3..0.1f64, 0.05..0.95f64),
        vec3(1.0),
        -3.2..3.2f64,
        0.2..1.5f64,
        vec3(0.2),
        (vec3(1.0), 0.05..0.5f64, 0.01..0.08f64),
    )
        .prop_map(|(mass, com, (i1, i2, t), axis, angle, buoyancy, center_of_buoyancy, cylinder)| {
            // I₃ strictly between |I₁ − I₂| and I₁ + I₂: all three triangle inequalities hold.
            let i3 = (i1 - i2).abs() + t * 2.0 * i1.min(i2);
            BodySpec { mass, com, principal: [i1, i2, i3], axis, angle, buoyancy, center_of_buoyancy, cylinder }
        })
}

fn arm_and_state() -> impl Strategy<Value = (Arm, State)> {
    (1usize..=8).prop_flat_map(|n| {
        let arm = (any::<bool>(), proptest::collection::vec(row(), n), proptest::collection::vec(body(), n))
            .prop_map(|(modified, rows, bodies)| Arm { modified, rows, bodies });
        let state = (
            proptest::collection::vec(-3.0..3.0f64, n),
            proptest::collection::vec(-2.0..2.0f64, n),
            proptest::collection::vec(-5.0..5.0f64, n),
            proptest::collection::vec(-10.0..10.0f64, n),
        );
        (arm, state).prop_map(|(arm, (q, v, a, tau))| {
            // Prismatic positions within ±0.5 m.
            let q = q.iter().zip(&arm.rows).map(|(&x, r)| if r.prismatic { x / 6.0 } else { x }).collect();
            (arm, State { q, v, a, tau })
        })
    })
}

#[derive(Clone, Copy, PartialEq, Debug)]
enum Fluid {
    Air,
    /// Fresh water, buoyancy and added mass, no drag: conservative.
    Water,
    /// Fresh water with the default drag coefficients.
    WaterWithDrag,
}

fn unit(v: [f64; 3]) -> Unit<Vector3<f64>> {
    let v = Vector3::from(v);
    if v.norm() < 1e-3 {
        Vector3::z_axis()
    } else {
        Unit::new_normalize(v)
    }
}

fn build(arm: &Arm, medium: Fluid) -> Model {
    let rows = arm
        .rows
        .iter()
        .map(|r| if r.prismatic { DhRow::prismatic(r.d, r.theta, r.a, r.alpha) } else { DhRow::revolute(r.d, r.theta, r.a, r.alpha) })
        .collect();
    let convention = if arm.modified { DhConvention::Modified } else { DhConvention::Standard };
    let mut b = DhTable::new("random arm", convention, rows).builder().unwrap();
    let wet = medium != Fluid::Air;
    for (i, s) in arm.bodies.iter().enumerate() {
        let r = Rotation3::from_axis_angle(&unit(s.axis), s.angle);
        let tensor = r.matrix() * Matrix3::from_diagonal(&Vector3::from(s.principal)) * r.matrix().transpose();
        let (axis, length, radius) = s.cylinder;
        let hydrodynamics = wet.then(|| {
            let h = Hydrodynamics::cylinder(Vector3::from(s.com), unit(axis).into_inner(), length, radius);
            if medium == Fluid::Water {
                Hydrodynamics { drag_normal: 0.0, drag_axial: 0.0, drag_linear: 0.0, ..h }
            } else {
                Hydrodynamics { drag_linear: 2.0, ..h }
            }
        });
        b = b.body(Body {
            name: format!("body{i}"),
            joint: Some(i),
            inertia: Inertia::new(s.mass, Vector3::from(s.com), tensor),
            volume: if wet { s.buoyancy * s.mass / 1000.0 } else { 0.0 },
            center_of_buoyancy: Vector3::from(s.center_of_buoyancy),
            hydrodynamics,
        });
    }
    let mut model = b.build().unwrap();
    if wet {
        model = model.with_medium(Medium::fresh_water()).unwrap();
    }
    model
}

fn dv(x: &[f64]) -> DVector<f64> {
    DVector::from_column_slice(x)
}

/// The size of the torques of a state, N·m, what their rounding errors are relative to: the weight
/// and buoyancy (at most 1.5 times the weight) and the velocity-product forces of the whole mass at
/// the arm's reach, and `|M| |a|`.
fn torque_scale(model: &Model, data: &mut Data, q: &[f64], v: &[f64], a: &[f64]) -> f64 {
    forward_kinematics(model, data, q).unwrap();
    // Joint frames' origins plus the largest COM offset (0.2 √3 m).
    let reach = (0..model.dof()).map(|i| data.joint_frame(i).translation.vector.norm()).fold(0.0, f64::max) + 0.35;
    let speed = dv(v).amax();
    let m = mass_matrix(model, data, q).unwrap().amax();
    model.total_mass() * (2.5 * 9.81 + speed * speed * reach) * reach + m * dv(a).amax() * model.dof() as f64
}

fn check_aba_inverts_rnea(arm: &Arm, s: &State, medium: Fluid) -> Result<(), TestCaseError> {
    let model = build(arm, medium);
    let mut data = Data::new(&model);
    let tau = rnea(&model, &mut data, &s.q, &s.v, &s.a).unwrap().clone();
    let qdd = aba(&model, &mut data, &s.q, &s.v, tau.as_slice()).unwrap().clone();
    let m = mass_matrix(&model, &mut data, &s.q).unwrap().clone();
    // An ill-conditioned M amplifies the rounding errors of the torques into q̈: compare in torque
    // space, M (q̈ − a), against the torques' own size.
    let error = (&qdd - dv(&s.a)).amax();
    let residual = (&m * (&qdd - dv(&s.a))).amax();
    let tolerance = 1e-13 * torque_scale(&model, &mut data, &s.q, &s.v, &s.a);
    prop_assert!(
        residual <= tolerance,
        "{medium:?}: |M (aba(rnea(a)) − a)| = {residual:e} > {tolerance:e} (|aba(rnea(a)) − a| = {error:e})"
    );
    Ok(())
}

fn check_mass_matrix(arm: &Arm, s: &State, medium: Fluid) -> Result<(), TestCaseError> {
    let model = build(arm, medium);
    let n = model.dof();
    let mut data = Data::new(&model);
    let m = mass_matrix(&model, &mut data, &s.q).unwrap().clone();
    prop_assert!((&m - m.transpose()).amax() == 0.0, "{medium:?}: M is not symmetric");
    prop_assert!(m.clone().cholesky().is_some(), "{medium:?}: M is not positive definite: {m}");
    let zero = vec![0.0; n];
    let base = rnea(&model, &mut data, &s.q, &zero, &zero).unwrap().clone();
    for i in 0..n {
        let mut e = zero.clone();
        e[i] = 1.0;
        let column = rnea(&model, &mut data, &s.q, &zero, &e).unwrap() - &base;
        let error = (m.column(i) - &column).amax();
        let tolerance = 1e-13 * torque_scale(&model, &mut data, &s.q, &zero, &e);
        prop_assert!(
            error <= tolerance,
            "{medium:?}: column {i} of M differs from rnea(q, 0, e_{i}) − rnea(q, 0, 0) by {error:e} > {tolerance:e}"
        );
    }
    Ok(())
}

/// Step of the finite differences, s: with the fourth-order stencil below its truncation error is
/// about h⁴ (1e-16 relative) and its rounding error about 1e-12 of the differenced value.
const H: f64 = 1e-4;

/// `f'(0)` by the fourth-order central difference `(8 (f(h) − f(−h)) − (f(2h) − f(−2h))) / 12h`.
fn derivative<T>(mut f: impl FnMut(f64) -> T) -> T
where
    T: std::ops::Sub<Output = T> + std::ops::Mul<f64, Output = T>,
{
    let (p1, m1, p2, m2) = (f(H), f(-H), f(2.0 * H), f(-2.0 * H));
    ((p1 - m1) * 8.0 - (p2 - m2)) * (1.0 / (12.0 * H))
}

fn check_skew(arm: &Arm, s: &State, medium: Fluid) -> Result<(), TestCaseError> {
    let model = build(arm, medium);
    let mut data = Data::new(&model);
    let m_dot = derivative(|t| {
        let q: Vec<f64> = s.q.iter().zip(&s.v).map(|(q, v)| q + t * v).collect();
        mass_matrix(&model, &mut data, &q).unwrap().clone()
    });
    let m = mass_matrix(&model, &mut data, &s.q).unwrap().amax();
    let c = coriolis_matrix(&model, &mut data, &s.q, &s.v).unwrap().clone();
    let n_mat = &m_dot - &c * 2.0;
    let asymmetry = (&n_mat + n_mat.transpose()).amax();
    // Relative to Ṁ and C, plus the rounding error of differencing M.
    let tolerance = 1e-7 * m_dot.amax().max(c.amax()) + 1e-9 * m;
    prop_assert!(
        asymmetry <= tolerance,
        "{medium:?}: |(Ṁ − 2C) + (Ṁ − 2C)ᵀ| = {asymmetry:e} > {tolerance:e} (|Ṁ| {:e}, |C| {:e}, |M| {m:e})",
        m_dot.amax(),
        c.amax()
    );
    Ok(())
}

/// `dE/dt` along the motion from `(q, v)` with accelerations `qdd`, by finite differences, and the
/// size of the energies differenced.
fn energy_rate(model: &Model, data: &mut Data, s: &State, qdd: &DVector<f64>) -> (f64, f64) {
    let mut size: f64 = 0.0;
    let rate = derivative(|t| {
        let q: Vec<f64> = s.q.iter().zip(&s.v).map(|(q, v)| q + t * v).collect();
        let v: Vec<f64> = s.v.iter().zip(qdd.iter()).map(|(v, a)| v + t * a).collect();
        let e = energy(model, data, &q, &v).unwrap();
        size = size.max(e.kinetic.abs() + e.potential.abs());
        e.total()
    });
    (rate, size)
}

/// What the error of the energy rate is relative to: the size of the power terms of the state,
/// `|v|·(|g(q)| + |M q̈|)`, and the rounding error of differencing energies of size `energy`.
fn rate_tolerance(model: &Model, data: &mut Data, s: &State, qdd: &DVector<f64>, energy: f64) -> f64 {
    let g = gravity_torque(model, data, &s.q).unwrap().clone();
    let m = mass_matrix(model, data, &s.q).unwrap().clone();
    1e-7 * dv(&s.v).norm() * (g.norm() + (m * qdd).norm()) + 1e-9 * energy
}

fn check_power_balance(arm: &Arm, s: &State, medium: Fluid) -> Result<(), TestCaseError> {
    let model = build(arm, medium);
    let mut data = Data::new(&model);
    let v = dv(&s.v);
    match medium {
        Fluid::Air | Fluid::Water => {
            // Free motion (τ = 0): the energy is constant; driven (random τ): it changes by vᵀτ.
            for tau in [vec![0.0; s.tau.len()], s.tau.clone()] {
                let qdd = aba(&model, &mut data, &s.q, &s.v, &tau).unwrap().clone();
                let (rate, size) = energy_rate(&model, &mut data, s, &qdd);
                let power = v.dot(&dv(&tau));
                let tolerance = rate_tolerance(&model, &mut data, s, &qdd, size);
                prop_assert!((rate - power).abs() <= tolerance, "{medium:?}: dE/dt = {rate:e}, vᵀτ = {power:e} (tolerance {tolerance:e})");
            }
        }
        Fluid::WaterWithDrag => {
            // Free motion in water with drag: the energy only falls, by the power drag takes.
            let zero = vec![0.0; s.tau.len()];
            let qdd = aba(&model, &mut data, &s.q, &s.v, &zero).unwrap().clone();
            let (rate, size) = energy_rate(&model, &mut data, s, &qdd);
            let tolerance = rate_tolerance(&model, &mut data, s, &qdd, size);
            let lossless = build(arm, Fluid::Water);
            let mut data_lossless = Data::new(&lossless);
            let drag_torque = rnea(&model, &mut data, &s.q, &s.v, qdd.as_slice()).unwrap()
                - rnea(&lossless, &mut data_lossless, &s.q, &s.v, qdd.as_slice()).unwrap();
            let drag_power = v.dot(&drag_torque);
            prop_assert!(drag_power >= 0.0, "drag delivers power: vᵀτ_drag = {drag_power:e}");
            prop_assert!(rate <= tolerance, "dE/dt = {rate:e} > 0 in free motion with drag");
            prop_assert!(
                (rate + drag_power).abs() <= tolerance,
                "dE/dt = {rate:e}, −vᵀτ_drag = {:e} (tolerance {tolerance:e})",
                -drag_power
            );
        }
    }
    Ok(())
}

const MEDIA: [Fluid; 3] = [Fluid::Air, Fluid::Water, Fluid::WaterWithDrag];

proptest! {
    #![proptest_config(config())]

    #[test]
    fn aba_inverts_rnea((arm, state) in arm_and_state()) {
        for medium in MEDIA {
            check_aba_inverts_rnea(&arm, &state, medium)?;
        }
    }

    #[test]
    fn mass_matrix_is_spd_and_the_rnea_columns((arm, state) in arm_and_state()) {
        for medium in MEDIA {
            check_mass_matrix(&arm, &state, medium)?;
        }
    }

    #[test]
    fn mdot_minus_2c_is_skew_symmetric((arm, state) in arm_and_state()) {
        // C is the Coriolis matrix of the conservative dynamics: no drag.
        for medium in [Fluid::Air, Fluid::Water] {
            check_skew(&arm, &state, medium)?;
        }
    }

    #[test]
    fn energy_changes_by_the_power_put_in((arm, state) in arm_and_state()) {
        for medium in MEDIA {
            check_power_balance(&arm, &state, medium)?;
        }
    }
}
